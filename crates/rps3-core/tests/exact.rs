//! The exact 3-RPS model: constraints hold, the closed-form parasitic
//! magnitude, Jacobian against finite differences, FK∘IK, zero-tilt agreement.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
mod common;

use common::{random_feasible_pose, random_vec, rng};
use nalgebra::Vector3;
use rps3_core::kinematics::exact::{AnyModel, ExactModel};
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{
    forward_kinematics, leg_lengths, ForwardOptions, KinematicModel, ThesisModel,
};
use rps3_core::Machine;

#[test]
fn constraints_hold_and_the_parasitic_magnitude_is_the_closed_form() {
    let m = Machine::thesis();
    let e = ExactModel::default();
    let h = 0.105;
    let mut r = rng(21);
    let mut worst_mag: f64 = 0.0;
    for _ in 0..1000 {
        let q = random_feasible_pose(&m, &mut r);
        let fp = e.full_pose(&m, &q).unwrap();
        assert!(fp.residual <= 1e-12, "residual {}", fp.residual);
        // Each ball joint lies in its leg's plane.
        for i in 0..3 {
            let u = Vector3::z().cross(&m.base_joint[i]).normalize();
            let s = fp.point(&m.platform_joint[i]);
            assert!(u.dot(&(s - m.base_joint[i])).abs() <= 1e-12);
        }
        let mag = fp.position.xy().norm();
        let expected = h / 2.0 * (1.0 - q[1].cos() * q[2].cos());
        worst_mag = worst_mag.max((mag - expected).abs());
    }
    assert!(worst_mag < 1e-12, "closed form off by {worst_mag:e}");
}

#[test]
fn zero_tilt_agrees_with_the_thesis_model_exactly() {
    let m = Machine::thesis();
    let e = ExactModel::default();
    for z in [0.25, 0.27, 0.30] {
        let q = Pose::new(z, 0.0, 0.0);
        assert_eq!(e.lengths(&m, &q).unwrap(), leg_lengths(&m, &q));
        let fp = e.full_pose(&m, &q).unwrap();
        assert_eq!(fp.position.xy().norm(), 0.0);
        assert_eq!(fp.orientation.z, 0.0);
    }
}

#[test]
fn exact_jacobian_equals_finite_differences() {
    let m = Machine::thesis();
    let e = ExactModel::default();
    let mut r = rng(22);
    let h = 1e-6;
    for _ in 0..300 {
        let q = random_feasible_pose(&m, &mut r);
        let j = e.jacobian(&m, &q).unwrap();
        for k in 0..3 {
            let mut dq = Vector3::zeros();
            dq[k] = h;
            let fd =
                (e.lengths(&m, &(q + dq)).unwrap() - e.lengths(&m, &(q - dq)).unwrap()) / (2.0 * h);
            assert!((j.column(k) - fd).amax() < 1e-8, "column {k} at {q:?}");
        }
    }
}

#[test]
fn forward_kinematics_inverts_the_exact_model() {
    let m = Machine::thesis();
    let e = ExactModel::default();
    let mut r = rng(23);
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let q = random_feasible_pose(&m, &mut r);
        let l = e.lengths(&m, &q).unwrap();
        let opts = ForwardOptions {
            check_stroke: false,
            ..Default::default()
        };
        let sol = forward_kinematics(&e, &m, &l, &m.home_pose(), &opts).unwrap();
        worst = worst.max((sol.pose - q).amax());
        let warm = forward_kinematics(
            &e,
            &m,
            &l,
            &(q + random_vec(&mut r, [1e-5, 1e-4, 1e-4])),
            &opts,
        )
        .unwrap();
        assert!(warm.iterations <= 3);
    }
    assert!(worst < 1e-11, "{worst:e}");
}

#[test]
fn the_models_differ_by_the_parasitic_motion_and_axes_are_a_parameter() {
    let m = Machine::thesis();
    let q = Pose::new(0.27, 0.2, 0.0);
    let thesis = AnyModel::Thesis(ThesisModel);
    let exact = AnyModel::Exact(ExactModel::default());
    let d = (thesis.lengths(&m, &q).unwrap() - exact.lengths(&m, &q).unwrap()).amax();
    assert!(d > 1e-5, "a 0.2 rad tilt moves the legs by {d:e} m");
    assert_eq!(thesis.full_pose(&m, &q).unwrap().position.xy().norm(), 0.0);
    // Radial axes (not a 3-RPS) give another answer: the parameter is used.
    let radial = Machine {
        revolute_axis: m.base_joint,
        ..m
    };
    let fp = ExactModel::default().full_pose(&radial, &Pose::new(0.27, 0.1, 0.05));
    assert!(fp
        .map(|f| f.position
            != ExactModel::default()
                .full_pose(&m, &Pose::new(0.27, 0.1, 0.05))
                .unwrap()
                .position)
        .unwrap_or(true));
    assert!(ExactModel::default()
        .full_pose(&m, &Pose::new(f64::NAN, 0.0, 0.0))
        .is_err());
}

#[test]
fn full_coordinates_are_the_full_poses_coordinates_under_either_model() {
    let m = Machine::thesis();
    let mut r = rng(23);
    for model in [
        AnyModel::Thesis(ThesisModel),
        AnyModel::Exact(ExactModel::default()),
    ] {
        for _ in 0..200 {
            let q = random_feasible_pose(&m, &mut r);
            let fp = model.full_pose(&m, &q).unwrap();
            assert_eq!(model.full_coordinates(&m, &q).unwrap(), fp.as_array());
        }
        let nan = Pose::new(f64::NAN, 0.0, 0.0);
        assert!(model.full_coordinates(&m, &nan).is_err());
    }
}
