//! A scenario's built machine apart from the controller's: the plant, the
//! drives' readings and the true pose are the built machine's, and the
//! built machine starts where the controller's start readings put it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rps3_core::kinematics::{leg_lengths, length_jacobian};
use rps3_core::{Error, Machine};
use rps3_sim::scenario::{LawKind, Scenario};
use rps3_sim::sim::CycleRecord;
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};

struct All(Vec<CycleRecord>);

impl rps3_sim::sim::Sink for All {
    fn record(&mut self, r: &CycleRecord) -> bool {
        self.0.push(*r);
        true
    }
}

fn records<T: Trajectory>(s: &Scenario<T>) -> Vec<CycleRecord> {
    let mut all = All(Vec::new());
    let summary = s.run(&mut all).unwrap();
    assert!(summary.fault.is_none(), "{:?}", summary.fault);
    all.0
}

/// The thesis machine built with its encoders' zeros off by `offsets`.
fn with_offsets(offsets: [f64; 3]) -> Machine {
    Machine {
        leg_offset: offsets,
        ..Machine::thesis()
    }
}

const OFFSETS: [f64; 3] = [1.0e-4, -6.0e-5, 1.5e-4];

#[test]
fn the_drawing_as_built_machine_changes_nothing() {
    let s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
    let built = Scenario {
        true_machine: Some(s.machine),
        ..s.clone()
    };
    assert_eq!(records(&s), records(&built));
}

#[test]
fn the_built_machine_starts_at_the_controllers_start_readings() {
    let s = Scenario {
        true_machine: Some(with_offsets(OFFSETS)),
        ..Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm)
    };
    let first = records(&s)[0];
    let start = s.trajectory.sample(0.0).q;
    // The controller believes in zero offsets: it commanded the drawing's
    // lengths at the start as readings, which the built legs exceed by
    // their offsets.
    let commanded = leg_lengths(&s.machine, &start);
    for i in 0..3 {
        assert!((first.lengths[i] - commanded[i]).abs() < 1e-15);
        assert!((first.lengths_true[i] - commanded[i] - OFFSETS[i]).abs() < 1e-15);
    }
    assert!(first.pose_true_valid);
    assert!(
        (first.pose_true.z() - start.z()).abs() > 1e-5,
        "the built machine stands elsewhere"
    );
}

#[test]
fn the_drives_read_the_built_machines_offsets_and_the_true_pose_follows() {
    let s = Scenario {
        true_machine: Some(with_offsets(OFFSETS)),
        ..Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm)
    };
    let delta = Vector3::from(OFFSETS);
    let mut worst = 0.0_f64;
    for r in records(&s) {
        // A noise-free sensor: the reading is the built leg less its offset.
        assert!((r.lengths_true - r.lengths - delta).abs().max() < 1e-14);
        // The controller's pose solves the readings on the drawing; the true
        // pose is displaced from it by the offsets through the inverse
        // Jacobian, to first order (an independent check of the truth's
        // forward solve on the built machine).
        let j = length_jacobian(&s.machine, &r.pose_actual);
        let predicted = j.try_inverse().unwrap() * delta;
        let moved = r.pose_true.to_vector() - r.pose_actual.to_vector();
        worst = worst.max((moved - predicted).norm() / predicted.norm());
    }
    assert!(worst < 1e-3, "first-order displacement off by {worst}");
}

#[test]
fn knowing_the_built_machine_gives_back_the_drawings_contour() {
    // A controller that knows the offsets, on the machine built with them,
    // drives the same lengths as the drawing's controller on the drawing.
    let drawing = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccs);
    let built = with_offsets(OFFSETS);
    let known = Scenario {
        machine: built,
        true_machine: Some(built),
        ..drawing.clone()
    };
    let unknown = Scenario {
        true_machine: Some(built),
        ..drawing.clone()
    };
    let (a, b, c) = (records(&drawing), records(&known), records(&unknown));
    let rms = |r: &[CycleRecord]| {
        (r.iter().map(|x| x.path_distance_z.powi(2)).sum::<f64>() / r.len() as f64).sqrt()
    };
    for (x, y) in a.iter().zip(&b) {
        assert!((x.lengths_true - y.lengths_true).norm() < 1e-12);
        assert!((x.path_distance_z - y.path_distance_z).abs() < 1e-12);
        assert!((x.path_distance_ab - y.path_distance_ab).abs() < 1e-12);
    }
    // Not knowing them costs about the offsets' mean in z.
    let mean = OFFSETS.iter().sum::<f64>() / 3.0;
    assert!(
        rms(&c) > 0.5 * mean && rms(&c) > 10.0 * rms(&a),
        "{} {}",
        rms(&c),
        rms(&a)
    );
}

#[test]
fn the_rigid_plant_refuses_a_built_machine() {
    let s = Scenario {
        true_machine: Some(with_offsets(OFFSETS)),
        ..Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Fc)
    };
    assert!(matches!(
        s.run(&mut All(Vec::new())),
        Err(Error::NotApplicable { .. })
    ));
    let bad = Scenario {
        true_machine: Some(with_offsets([f64::NAN, 0.0, 0.0])),
        ..Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm)
    };
    assert!(bad.run(&mut All(Vec::new())).is_err());
}

#[test]
fn the_stroke_bounds_the_readings_in_every_law() {
    // Base joints 7 mm higher and encoder zeros 7 mm lower: the legs are
    // shorter than the drawing's stroke allows, their readings inside it.
    // Every law (CCPM's target clamp among them) must track as on the drawing.
    let mut raised = Machine::thesis();
    for b in &mut raised.base_joint {
        b.z += 7e-3;
    }
    raised.leg_offset = [-7e-3; 3];
    for law in [LawKind::Pid, LawKind::Ccs, LawKind::Ccpm] {
        let drawing = Scenario::thesis_run(ThesisTrajectory::Trajectory2, law);
        let built = Scenario {
            machine: raised,
            ..drawing.clone()
        };
        let (a, b) = (records(&drawing), records(&built));
        assert!(b
            .iter()
            .any(|r| r.lengths_true.iter().any(|&l| l < raised.limits.stroke.min)));
        let rms = |r: &[CycleRecord]| {
            (r.iter().map(|x| x.path_distance_z.powi(2)).sum::<f64>() / r.len() as f64).sqrt()
        };
        assert!(
            (rms(&b) - rms(&a)).abs() < 0.1 * rms(&a),
            "{law:?}: {} against {}",
            rms(&b),
            rms(&a)
        );
    }
}
