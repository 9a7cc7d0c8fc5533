//! Every error path fires with the variant that names the fault.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rps3_core::dynamics::{forward_dynamics, newton_euler, virtual_work, Wrench};
use rps3_core::kinematics::LegLengths;
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{
    check_lengths, forward_kinematics, inverse_kinematics, leg_lengths, ForwardOptions, ThesisModel,
};
use rps3_core::{Bound, Error, Machine, PoseCoordinate};

#[test]
fn non_finite_inputs_are_rejected() {
    let m = Machine::thesis();
    let good = Pose::new(0.27, 0.0, 0.0);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let q = Pose::new(bad, 0.0, 0.0);
        let v = Vector3::new(bad, 0.0, 0.0);
        assert_eq!(
            inverse_kinematics(&m, &q),
            Err(Error::NonFinite { input: "pose" })
        );
        let l = LegLengths::new(0.28, bad, 0.28);
        let o = ForwardOptions::default();
        assert_eq!(
            forward_kinematics(&ThesisModel, &m, &l, &good, &o),
            Err(Error::NonFinite { input: "lengths" })
        );
        assert_eq!(
            forward_kinematics(&ThesisModel, &m, &leg_lengths(&m, &good), &q, &o),
            Err(Error::NonFinite { input: "guess" })
        );
        let z = Vector3::zeros();
        assert_eq!(
            newton_euler::inverse_dynamics(&m, &good, &v, &z, &Wrench::zero()),
            Err(Error::NonFinite { input: "velocity" })
        );
        assert_eq!(
            virtual_work::inverse_dynamics(&m, &good, &z, &v, &Wrench::zero()),
            Err(Error::NonFinite {
                input: "acceleration"
            })
        );
        let w = Wrench {
            force: v,
            moment: z,
        };
        assert_eq!(
            virtual_work::inverse_dynamics(&m, &good, &z, &z, &w),
            Err(Error::NonFinite { input: "wrench" })
        );
        assert_eq!(
            forward_dynamics(&m, &good, &z, &v, &Wrench::zero()),
            Err(Error::NonFinite { input: "forces" })
        );
    }
}

#[test]
fn out_of_limit_poses_name_the_coordinate_or_leg() {
    let m = Machine::thesis();
    match inverse_kinematics(&m, &Pose::new(0.32, 0.0, 0.0)) {
        Err(Error::WorkspaceLimit {
            coordinate: PoseCoordinate::Z,
            bound: Bound::Max,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match inverse_kinematics(&m, &Pose::new(0.27, 0.0, -0.4)) {
        Err(Error::WorkspaceLimit {
            coordinate: PoseCoordinate::Beta,
            bound: Bound::Min,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // Inside the TOW but a leg leaves the stroke: low z with a big tilt.
    match inverse_kinematics(&m, &Pose::new(0.250, 0.3, 0.0)) {
        Err(Error::StrokeLimit {
            bound: Bound::Min,
            leg,
            ..
        }) => assert!((1..=3).contains(&leg)),
        other => panic!("{other:?}"),
    }
    let e = check_lengths(&m, &LegLengths::new(0.28, 0.32, 0.28)).unwrap_err();
    assert!(matches!(
        e,
        Error::StrokeLimit {
            leg: 2,
            bound: Bound::Max,
            ..
        }
    ));
    assert!(e.to_string().contains("leg 2"));
}

#[test]
fn out_of_stroke_and_non_positive_lengths_are_rejected_by_fk() {
    let m = Machine::thesis();
    let o = ForwardOptions::default();
    let g = m.home_pose();
    assert!(matches!(
        forward_kinematics(&ThesisModel, &m, &LegLengths::new(0.2, 0.28, 0.28), &g, &o),
        Err(Error::StrokeLimit { leg: 1, .. })
    ));
    assert!(matches!(
        forward_kinematics(&ThesisModel, &m, &LegLengths::new(0.28, 0.28, -0.1), &g, &o),
        Err(Error::NonPositiveLength { leg: 3, .. })
    ));
}

#[test]
fn singular_configuration_is_reported() {
    // Platform joints at the platform centre: tilting changes no leg length.
    let mut m = Machine::thesis();
    m.platform_joint = [Vector3::zeros(); 3];
    let q = Pose::new(0.27, 0.1, 0.1);
    let z = Vector3::zeros();
    assert!(matches!(
        newton_euler::inverse_dynamics(&m, &q, &z, &z, &Wrench::zero()),
        Err(Error::Singular { .. })
    ));
    assert!(matches!(
        virtual_work::inverse_dynamics(&m, &q, &z, &z, &Wrench::zero()),
        Err(Error::Singular { .. })
    ));
    let o = ForwardOptions {
        check_stroke: false,
        ..Default::default()
    };
    let l = leg_lengths(&m, &q) + Vector3::new(1e-3, 0.0, 0.0);
    assert!(matches!(
        forward_kinematics(&ThesisModel, &m, &l, &q, &o),
        Err(Error::Singular { .. })
    ));
}

#[test]
fn divergent_or_capped_fk_is_an_error_never_a_pose() {
    let m = Machine::thesis();
    let l = inverse_kinematics(&m, &Pose::new(0.28, 0.15, -0.15))
        .unwrap()
        .length;
    let o = ForwardOptions::default();
    // A start far from any solution on the far side of a tilt.
    let r = forward_kinematics(&ThesisModel, &m, &l, &Pose::new(0.02, 1.5, -1.5), &o);
    assert!(
        matches!(r, Err(Error::Diverged { .. }) | Err(Error::Singular { .. })),
        "{r:?}"
    );
    let capped = ForwardOptions {
        max_iterations: 1,
        ..Default::default()
    };
    let r = forward_kinematics(&ThesisModel, &m, &l, &m.home_pose(), &capped);
    assert!(
        matches!(r, Err(Error::NotConverged { iterations: 1, .. })),
        "{r:?}"
    );
    let bad = ForwardOptions {
        tolerance: f64::NAN,
        ..Default::default()
    };
    assert!(matches!(
        forward_kinematics(&ThesisModel, &m, &l, &m.home_pose(), &bad),
        Err(Error::InvalidParameter { .. })
    ));
}
