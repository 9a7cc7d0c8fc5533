//! Closed-loop behaviour of the position laws on the ARX leg plant.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rps3_core::control::{
    Controller, FaultCause, Measurement, PositionConfig, PositionController, PositionLaw,
    Precompensation,
};
use rps3_core::kinematics::LegLengths;
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{leg_lengths, ForwardOptions, ThesisModel};
use rps3_core::{Error, Machine};
use rps3_sim::actuator::LegTransferFunction;
use rps3_sim::presets;
use rps3_sim::sim::{
    ArxPlant, IaeAccumulator, IaeSummary, Sensor, SimulationOptions, Simulator, SliceSink,
};
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};

fn run(
    traj: ThesisTrajectory,
    law: PositionLaw,
    config: impl Fn(&mut PositionConfig),
    options: SimulationOptions,
) -> IaeSummary {
    let m = Machine::thesis();
    let mut cfg = presets::position_config(law, presets::position_preset(traj, law));
    cfg.dt = options.dt;
    config(&mut cfg);
    let c = PositionController::new(ThesisModel, cfg).unwrap();
    let plant = ArxPlant::thesis(options.dt).unwrap();
    let mut sim = Simulator::new(&m, ThesisModel, c, plant, traj, options).unwrap();
    let mut acc = IaeAccumulator::new();
    let s = sim.run(&mut acc);
    assert!(s.fault.is_none(), "{traj:?} {law:?}: {:?}", s.fault);
    assert_eq!(s.cycles, sim.cycles());
    acc.summary()
}

/// The thesis's claim, measured on the true distance of the true pose from
/// the path (not on the controller's own contour estimate, which a law can
/// drive to zero off the path): with its gains, CCPM cuts the orientation
/// contour IAE to under a quarter of CCS's without materially worsening
/// tracking.
#[test]
fn ccpm_cuts_orientation_contour_error_below_ccs() {
    let options = SimulationOptions {
        path_metrics: true,
        ..SimulationOptions::default()
    };
    for traj in [
        ThesisTrajectory::Trajectory2,
        ThesisTrajectory::Trajectory4,
        ThesisTrajectory::Corner,
    ] {
        let ccs = run(traj, PositionLaw::Ccs, |_| {}, options);
        let ccpm = run(traj, PositionLaw::Ccpm, |_| {}, options);
        assert!(ccs.path_samples > 0 && ccs.iae.path_distance_ab > 0.0);
        let ratio = ccpm.iae.path_distance_ab / ccs.iae.path_distance_ab;
        println!("{traj:?}: CCPM/CCS true orientation contour IAE = {ratio:.3}");
        assert!(ratio < 0.25, "{traj:?}: ratio {ratio}");
        assert!(
            ccpm.iae.tracking_ab <= 1.05 * ccs.iae.tracking_ab,
            "{traj:?}"
        );
        assert!(ccpm.iae.tracking_z <= 1.10 * ccs.iae.tracking_z, "{traj:?}");
        assert!(ccpm.iae.leg_contour < ccs.iae.leg_contour, "{traj:?}");
    }
}

/// Feedback beats open loop, and the contour loop reduces the contour error
/// of the uncoupled PID with the same position gains.
#[test]
fn feedback_and_cross_coupling_reduce_errors() {
    let traj = ThesisTrajectory::Trajectory2;
    let open = run(
        traj,
        PositionLaw::OpenLoop,
        |_| {},
        SimulationOptions::default(),
    );
    let ccs = run(traj, PositionLaw::Ccs, |_| {}, SimulationOptions::default());
    let uncoupled_same_gains = run(
        traj,
        PositionLaw::Uncoupled,
        |c| c.gains = presets::TABLE_3_1_CCS,
        SimulationOptions::default(),
    );
    assert!(ccs.iae.leg_position < 0.2 * open.iae.leg_position);
    assert!(ccs.iae.contour_ab < uncoupled_same_gains.iae.contour_ab);
}

/// The literal (3.22) leg-space integration leaks the orientation correction
/// into z; the pose-space integration does not.
#[test]
fn pose_space_precompensation_avoids_leg_space_drift() {
    let traj = ThesisTrajectory::Trajectory2;
    let pose = run(
        traj,
        PositionLaw::Ccpm,
        |_| {},
        SimulationOptions::default(),
    );
    let euler = run(
        traj,
        PositionLaw::Ccpm,
        |c| c.precompensation = Precompensation::LegEuler,
        SimulationOptions::default(),
    );
    assert!(
        pose.iae.tracking_z < 0.5 * euler.iae.tracking_z,
        "{} vs {}",
        pose.iae.tracking_z,
        euler.iae.tracking_z
    );
}

#[test]
fn experiment_options_run_and_are_repeatable() {
    let traj = ThesisTrajectory::Trajectory2;
    let noisy = SimulationOptions {
        sensor: Sensor::new(Some(1e-6), 2e-6, 7),
        delay: 2,
        ..Default::default()
    };
    let a = run(traj, PositionLaw::Ccs, |_| {}, noisy);
    let b = run(traj, PositionLaw::Ccs, |_| {}, noisy);
    assert_eq!(a, b);
    let clean = run(traj, PositionLaw::Ccs, |_| {}, SimulationOptions::default());
    assert!(a.iae.leg_position > clean.iae.leg_position);
    // 1 kHz control.
    let fast = run(
        traj,
        PositionLaw::Ccs,
        |_| {},
        SimulationOptions {
            dt: 0.001,
            ..Default::default()
        },
    );
    assert!(fast.iae.leg_position.is_finite());
}

#[test]
fn a_slower_leg_lags_more() {
    let m = Machine::thesis();
    let traj = ThesisTrajectory::Trajectory2;
    let law = PositionLaw::Ccs;
    let tf = LegTransferFunction::thesis();
    let plant = ArxPlant::new([tf, tf.slowed(3.0), tf], 0.01).unwrap();
    let c = PositionController::new(
        ThesisModel,
        presets::position_config(law, presets::TABLE_3_1_CCS),
    )
    .unwrap();
    let mut sim = Simulator::new(
        &m,
        ThesisModel,
        c,
        plant,
        traj,
        SimulationOptions::default(),
    )
    .unwrap();
    let mut buf = vec![Default::default(); 800];
    let mut sink = SliceSink::new(&mut buf);
    sim.run(&mut sink);
    let mean = |i: usize| {
        sink.records()
            .iter()
            .map(|r| r.leg_position_error[i].abs())
            .sum::<f64>()
            / sink.len() as f64
    };
    assert!(mean(1) > 1.2 * mean(0) && mean(1) > 1.2 * mean(2));
}

fn controller(law: PositionLaw) -> PositionController<ThesisModel> {
    let m = Machine::thesis();
    let mut c = PositionController::new(
        ThesisModel,
        presets::position_config(law, presets::TABLE_3_1_CCPM),
    )
    .unwrap();
    let start = ThesisTrajectory::Trajectory2.sample(0.0).q;
    c.reset(&m, &start, &leg_lengths(&m, &start));
    c
}

#[test]
fn every_fault_path_reaches_the_fault_state_with_a_safe_command() {
    let m = Machine::thesis();
    let r0 = ThesisTrajectory::Trajectory2.sample(0.0);
    let good = leg_lengths(&m, &r0.q);
    for law in [
        PositionLaw::OpenLoop,
        PositionLaw::Uncoupled,
        PositionLaw::Ccs,
        PositionLaw::Ccpm,
    ] {
        // Non-finite, out-of-stroke measurements.
        for (bad, cause) in [
            (
                LegLengths::new(f64::NAN, good[1], good[2]),
                FaultCause::Measurement,
            ),
            (
                LegLengths::new(good[0], 0.4, good[2]),
                FaultCause::Measurement,
            ),
            (
                LegLengths::new(good[0], good[1], f64::INFINITY),
                FaultCause::Measurement,
            ),
        ] {
            let mut c = controller(law);
            let r1 = ThesisTrajectory::Trajectory2.sample(0.01);
            let ok = c.step(&m, &r1, &Measurement::lengths(good));
            assert!(ok.fault.is_none());
            let out = c.step(&m, &r1, &Measurement::lengths(bad));
            assert_eq!(out.fault.map(|f| f.cause), Some(cause), "{law:?}");
            if law != PositionLaw::OpenLoop {
                // The fault cycle has no usable feedback: the last good command.
                assert_eq!(out.command, ok.command, "holds the last good command");
            }
            // Latched until reset, even with good data.
            assert!(c.step(&m, &r1, &Measurement::lengths(good)).fault.is_some());
            c.reset(&m, &r0.q, &good);
            assert!(c.step(&m, &r0, &Measurement::lengths(good)).fault.is_none());
        }
        // Reference outside the limits.
        let mut c = controller(law);
        let mut bad_ref = r0;
        bad_ref.q = Pose::new(0.5, bad_ref.q.alpha(), bad_ref.q.beta());
        let out = c.step(&m, &bad_ref, &Measurement::lengths(good));
        assert!(matches!(
            out.fault.map(|f| (f.cause, f.error)),
            Some((FaultCause::Reference, Error::WorkspaceLimit { .. }))
        ));
        assert!(out.command.iter().all(|x| x.is_finite()));
        let mut nan_ref = r0;
        nan_ref.qd.y = f64::NAN;
        let mut c = controller(law);
        assert_eq!(
            c.step(&m, &nan_ref, &Measurement::lengths(good))
                .fault
                .map(|f| f.cause),
            Some(FaultCause::Reference)
        );
        // Forward kinematics failure: the iteration cap reached is a fault
        // (one iteration allowed, measurement 1 mm off the warm start).
        let mut cfg = presets::position_config(law, presets::TABLE_3_1_CCS);
        cfg.forward = ForwardOptions {
            max_iterations: 1,
            ..Default::default()
        };
        let mut c = PositionController::new(ThesisModel, cfg).unwrap();
        c.reset(&m, &r0.q, &good);
        let out = c.step(
            &m,
            &r0,
            &Measurement::lengths(good + Vector3::new(1e-3, 0.0, 0.0)),
        );
        assert!(matches!(
            out.fault.map(|f| (f.cause, f.error)),
            Some((FaultCause::ForwardKinematics, Error::NotConverged { .. }))
        ));
    }
    // Invalid configuration.
    let mut cfg = presets::position_config(PositionLaw::Ccs, presets::TABLE_3_1_CCS);
    cfg.dt = 0.0;
    assert!(PositionController::new(ThesisModel, cfg).is_err());
    cfg.dt = 0.01;
    cfg.gains.position.kp = f64::NAN;
    assert!(PositionController::new(ThesisModel, cfg).is_err());
}

#[test]
fn commands_stay_finite_and_bounded_under_garbage_measurements() {
    let m = Machine::thesis();
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for law in [PositionLaw::Uncoupled, PositionLaw::Ccs, PositionLaw::Ccpm] {
        let mut c = controller(law);
        for k in 0..2000 {
            let r = ThesisTrajectory::Trajectory2.sample(k as f64 * 0.01);
            let l = LegLengths::new(
                0.24 + 0.08 * next(),
                0.24 + 0.08 * next(),
                0.24 + 0.08 * next(),
            );
            let out = c.step(&m, &r, &Measurement::lengths(l));
            assert!(out
                .command
                .iter()
                .all(|x| x.is_finite() && x.abs() <= 1000.0));
            if out.fault.is_some() {
                c.reset(&m, &r.q, &leg_lengths(&m, &r.q));
            }
        }
    }
}

#[test]
fn infeasible_start_is_a_typed_error() {
    let m = Machine::thesis();
    let c = PositionController::new(
        ThesisModel,
        presets::position_config(PositionLaw::Ccs, presets::TABLE_3_1_CCS),
    )
    .unwrap();
    let r = Simulator::new(
        &m,
        ThesisModel,
        c,
        ArxPlant::thesis(0.01).unwrap(),
        ThesisTrajectory::Trajectory3,
        SimulationOptions::default(),
    );
    assert!(matches!(r.err(), Some(Error::StrokeLimit { .. })));
    let r = Simulator::new(
        &m,
        ThesisModel,
        c,
        ArxPlant::thesis(0.01).unwrap(),
        ThesisTrajectory::Trajectory2,
        SimulationOptions {
            dt: -1.0,
            ..Default::default()
        },
    );
    assert!(matches!(r.err(), Some(Error::InvalidParameter { .. })));
}

/// The precompensation is a contour correction only: over two laps of the
/// circle its contour error does not grow from the first lap to the second.
#[test]
fn ccpm_does_not_drift_over_two_laps() {
    let m = Machine::thesis();
    let law = PositionLaw::Ccpm;
    let c = PositionController::new(
        ThesisModel,
        presets::position_config(law, presets::TABLE_3_1_CCPM),
    )
    .unwrap();
    let traj = ThesisTrajectory::Validation;
    let mut sim = Simulator::new(
        &m,
        ThesisModel,
        c,
        ArxPlant::thesis(0.01).unwrap(),
        traj,
        SimulationOptions::default(),
    )
    .unwrap();
    let mut buf = vec![Default::default(); sim.cycles() as usize];
    let mut sink = SliceSink::new(&mut buf);
    sim.run(&mut sink);
    let lap = |from: f64, to: f64| {
        let r: Vec<_> = sink
            .records()
            .iter()
            .filter(|r| r.t >= from && r.t < to)
            .collect();
        r.iter()
            .map(|r| r.contour_error.y.abs() + r.contour_error.z.abs())
            .sum::<f64>()
            / r.len() as f64
    };
    let (first, second) = (lap(1.0, 7.0), lap(8.0, 14.0));
    assert!(second <= first, "lap 2 {second:e} > lap 1 {first:e}");
}
