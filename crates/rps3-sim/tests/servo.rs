//! The controller skeleton's safety behaviour: anti-windup from the final
//! clamp, the safe stop of each law family, the CCPM target kept inside the
//! stroke, the servo FK cap, one control period, and a `saturated` flag that
//! reflects every clamp.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rps3_core::control::{
    ComputedTorqueController, Controller, FaultCause, ForceConfig, ForceLaw, ForceProfile,
    ForceStopTarget, HybridConfig, HybridController, HybridGains, Measurement, PositionController,
    PositionLaw,
};
use rps3_core::dynamics::{joint_space_model, ContactSurface};
use rps3_core::kinematics::{leg_lengths, pose_z_axis, ForwardOptions, Pose, ThesisModel};
use rps3_core::{Error, Machine};
use rps3_sim::presets;
use rps3_sim::sim::{
    ArxPlant, CycleRecord, RigidBodyPlant, RigidPlantOptions, Sensor, SimulationOptions, Simulator,
    SliceSink,
};
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory, TrajectorySample};

/// Rest at `start` until `at`, then a step to `start + step` (held).
#[derive(Clone, Copy)]
struct Step {
    start: Pose,
    step: Vector3<f64>,
    at: f64,
    duration: f64,
}

impl Trajectory for Step {
    fn duration(&self) -> f64 {
        self.duration
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        let q = if t >= self.at {
            self.start + self.step
        } else {
            self.start
        };
        TrajectorySample {
            q,
            qd: Vector3::zeros(),
            qdd: Vector3::zeros(),
        }
    }
}

/// Trajectory 2 until `at`, then a reference outside the TOW (z = 0.5 m):
/// the controller faults mid-run.
#[derive(Clone, Copy)]
struct FaultsAt {
    at: f64,
}

impl Trajectory for FaultsAt {
    fn duration(&self) -> f64 {
        3.0
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        let mut s = ThesisTrajectory::Trajectory2.sample(t);
        if t >= self.at {
            s.q = Pose::new(0.5, s.q[1], s.q[2]);
        }
        s
    }
}

fn run<C: Controller, P: rps3_sim::sim::Plant, T: Trajectory>(
    c: C,
    plant: P,
    traj: T,
    options: SimulationOptions,
) -> Vec<CycleRecord> {
    let m = Machine::thesis();
    let mut sim = Simulator::new(&m, ThesisModel, c, plant, traj, options).unwrap();
    let mut buf = vec![CycleRecord::default(); sim.cycles() as usize + 1];
    let mut sink = SliceSink::new(&mut buf);
    sim.run(&mut sink);
    sink.records().to_vec()
}

/// Overshoot of leg 1 over its final target after a saturating 5 mm step.
fn step_overshoot(anti_windup: f64) -> (f64, usize) {
    let start = Pose::new(0.27, 0.0, 0.0);
    let traj = Step {
        start,
        step: Vector3::new(0.005, 0.0, 0.0),
        at: 0.05,
        duration: 3.0,
    };
    let mut cfg = presets::position_config(PositionLaw::Uncoupled, presets::TABLE_3_1_CCS);
    cfg.max_command = 150.0 * rps3_sim::actuator::metres_per_control_unit(); // 150 units
    cfg.anti_windup = anti_windup;
    let c = PositionController::new(ThesisModel, cfg).unwrap();
    let records = run(
        c,
        ArxPlant::thesis(0.01).unwrap(),
        traj,
        SimulationOptions::default(),
    );
    let target = records.last().unwrap().lengths_reference[0];
    let overshoot = records
        .iter()
        .map(|r| r.lengths_true[0] - target)
        .fold(f64::MIN, f64::max);
    let saturated = records.iter().filter(|r| r.saturated).count();
    (overshoot, saturated)
}

#[test]
fn back_calculation_cuts_the_overshoot_of_a_saturating_step() {
    let (with, sat_with) = step_overshoot(1.0);
    let (without, sat_without) = step_overshoot(0.0);
    // The step saturates the actuator for a while in both runs.
    assert!(sat_with > 5 && sat_without > 5, "{sat_with} {sat_without}");
    assert!(
        with < 0.5 * without,
        "overshoot with anti-windup {with:e} m, without {without:e} m"
    );
    assert!(with >= 0.0 && without > 1e-4);
}

#[test]
fn position_laws_hold_the_measured_position_after_a_fault() {
    let fault_at = 1.0;
    for law in [PositionLaw::Uncoupled, PositionLaw::Ccs, PositionLaw::Ccpm] {
        let gains = if law == PositionLaw::Ccpm {
            presets::TABLE_3_1_CCPM
        } else {
            presets::TABLE_3_1_CCS
        };
        let c = PositionController::new(ThesisModel, presets::position_config(law, gains)).unwrap();
        let records = run(
            c,
            ArxPlant::thesis(0.01).unwrap(),
            FaultsAt { at: fault_at },
            SimulationOptions {
                after_fault: 1.5,
                ..Default::default()
            },
        );
        let k = records.iter().position(|r| r.fault.is_some()).unwrap();
        assert_eq!(records[k].fault.unwrap().cause, FaultCause::Reference);
        assert!((records[k].t - fault_at).abs() < 1e-9);
        assert_eq!(records.len(), k + 1 + 150, "runs 1.5 s after the fault");
        let hold = records[k].lengths;
        let moving = (records[k].lengths - records[k - 1].lengths).amax();
        assert!(moving > 1e-5, "the machine moves when the fault hits");
        let last = records.last().unwrap();
        // Stopped at the held position (the ARX legs are slow: the PID brings
        // them back within a few µm of where they were at the fault).
        assert!(
            (last.lengths_true - hold).amax() < 5e-5,
            "{law:?}: {:e}",
            (last.lengths_true - hold).amax()
        );
        // Not a stale command: the stop commands change and end near rest.
        let stop: Vec<_> = records[k..].iter().map(|r| r.command).collect();
        assert!(stop.windows(2).any(|w| w[0] != w[1]));
        assert!(records[k..].iter().all(|r| r.fault.is_some()));
    }
}

#[test]
fn force_laws_ramp_to_the_gravity_forces_or_to_zero() {
    let m = Machine::thesis();
    for target in [ForceStopTarget::Gravity, ForceStopTarget::Zero] {
        let law = ForceLaw::FcCcs;
        let mut cfg = ForceConfig::new(
            law,
            presets::force_preset(ThesisTrajectory::Trajectory2, law),
        );
        cfg.safe_stop.ramp_time = 0.2;
        cfg.safe_stop.force_target = target;
        let c = ComputedTorqueController::new(ThesisModel, cfg).unwrap();
        let plant = RigidBodyPlant::new(RigidPlantOptions::ideal(m)).unwrap();
        let records = run(
            c,
            plant,
            FaultsAt { at: 1.0 },
            SimulationOptions {
                after_fault: 0.5,
                ..Default::default()
            },
        );
        let k = records.iter().position(|r| r.fault.is_some()).unwrap();
        let before = records[k - 1].command;
        let hold_pose = records[k].pose_actual;
        let goal = match target {
            ForceStopTarget::Gravity => {
                joint_space_model(&m, &hold_pose, &Vector3::zeros())
                    .unwrap()
                    .g
            }
            ForceStopTarget::Zero => Vector3::zeros(),
        };
        assert!(
            (goal - before).amax() > 1e-3,
            "the last command is not already the goal"
        );
        // The fault cycle holds the last good command, then a linear ramp of
        // 20 periods reaches the goal and stays there.
        assert_eq!(records[k].command, before);
        for (n, r) in records[k..].iter().enumerate() {
            let s = (n as f64 / 20.0).min(1.0);
            let expected = before + (goal - before) * s;
            assert!(
                (r.command - expected).amax() < 1e-9,
                "cycle {n}: {} vs {}",
                r.command,
                expected
            );
        }
        assert!((records.last().unwrap().command - goal).amax() < 1e-9);
    }
}

#[test]
fn hybrid_laws_withdraw_from_the_contact_after_a_fault() {
    let m = Machine::thesis();
    let start = ThesisTrajectory::Trajectory2.sample(0.0).q;
    let mut po = RigidPlantOptions::ideal(m);
    po.contact = Some(ContactSurface::new(pose_z_axis(), start, 2e4).unwrap());
    let mut cfg = HybridConfig::new(
        HybridGains::default(),
        pose_z_axis(),
        ForceProfile::Ramp {
            force: 20.0,
            duration: 0.5,
        },
    );
    cfg.safe_stop.withdraw_distance = 2e-3;
    cfg.safe_stop.ramp_time = 0.2;
    let c = HybridController::new(ThesisModel, cfg).unwrap();
    let records = run(
        c,
        RigidBodyPlant::new(po).unwrap(),
        FaultsAt { at: 1.5 },
        SimulationOptions {
            after_fault: 1.0,
            ..Default::default()
        },
    );
    let k = records.iter().position(|r| r.fault.is_some()).unwrap();
    // Pressing with ~20 N at the fault.
    assert!(
        (records[k - 1].contact_force[0] - 20.0).abs() < 2.0,
        "{}",
        records[k - 1].contact_force
    );
    let last = records.last().unwrap();
    assert_eq!(last.contact_force, Vector3::zeros(), "off the surface");
    // Withdrawn by about the set distance below the fault pose.
    let dz = records[k].pose_actual[0] - last.pose_actual[0];
    assert!((dz - 2e-3).abs() < 5e-4, "withdrew {dz:e} m");
}

#[test]
fn the_ccpm_target_is_kept_inside_the_stroke() {
    let m = Machine::thesis();
    // A reference with its longest leg 0.5 mm short of the stroke's end.
    let (mut lo, mut hi) = (0.0, -0.38);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if leg_lengths(&m, &Pose::new(0.29, mid, 0.0)).amax() < 0.3145 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let alpha = 0.5 * (lo + hi);
    let q = Pose::new(0.29, alpha, 0.0);
    assert!((leg_lengths(&m, &q).amax() - 0.3145).abs() < 1e-6);
    let mut gains = presets::TABLE_3_1_CCPM;
    gains.precompensation_p = 3000.0;
    let cfg = presets::position_config(PositionLaw::Ccpm, gains);
    let mut c = PositionController::new(ThesisModel, cfg).unwrap();
    c.reset(&m, &q, &leg_lengths(&m, &q));
    // Moving along β, measured 10 mrad short of α: the precompensation pushes
    // α further out (more negative), past the stroke.
    let reference = TrajectorySample {
        q,
        qd: Vector3::new(0.0, 0.0, 0.2),
        qdd: Vector3::zeros(),
    };
    let behind = Pose::new(0.29, alpha + 0.01, 0.0);
    let mut clamped = false;
    for _ in 0..3 {
        let out = c.step(
            &m,
            &reference,
            &Measurement::lengths(leg_lengths(&m, &behind)),
        );
        assert!(out.fault.is_none());
        let target = out.diagnostics.lengths_target;
        assert!(target.amax() <= m.limits.stroke.max);
        clamped |= target.iter().any(|x| *x == m.limits.stroke.max);
        assert!(out.saturated);
    }
    assert!(
        clamped,
        "the target reached the stroke and was clamped there"
    );
}

#[test]
fn servo_fk_cap_is_single_digit_and_reaching_it_faults() {
    let cfg = presets::position_config(PositionLaw::Ccs, presets::TABLE_3_1_CCS);
    assert!(cfg.forward.max_iterations < 10);
    assert_eq!(cfg.forward, ForwardOptions::servo());
    // Generous default for cold starts.
    assert!(ForwardOptions::<f64>::default().max_iterations >= 100);
    // A measurement 5 mm from the warm start needs more than the cap of 2.
    let m = Machine::thesis();
    let mut cfg = cfg;
    cfg.forward.max_iterations = 2;
    let mut c = PositionController::new(ThesisModel, cfg).unwrap();
    let q = Pose::new(0.27, 0.1, 0.0);
    c.reset(&m, &q, &leg_lengths(&m, &q));
    let far = leg_lengths(&m, &Pose::new(0.275, -0.2, 0.2));
    let r = ThesisTrajectory::Trajectory2.sample(0.0);
    let out = c.step(&m, &r, &Measurement::lengths(far));
    assert!(matches!(
        out.fault.map(|f| (f.cause, f.error)),
        Some((
            FaultCause::ForwardKinematics,
            Error::NotConverged { iterations: 2, .. }
        ))
    ));
}

#[test]
fn one_control_period_and_integer_read_and_update_periods() {
    let m = Machine::thesis();
    let cfg = presets::position_config(PositionLaw::Ccs, presets::TABLE_3_1_CCS); // dt = 0.01
    let c = PositionController::new(ThesisModel, cfg).unwrap();
    let options = SimulationOptions {
        dt: 0.001,
        ..Default::default()
    };
    let refused = Simulator::new(
        &m,
        ThesisModel,
        c,
        ArxPlant::thesis(0.001).unwrap(),
        ThesisTrajectory::Trajectory2,
        options,
    );
    assert!(matches!(
        refused.err(),
        Some(Error::InvalidParameter { .. })
    ));
    // Read every 2 periods, a new command every 10.
    let records = run(
        c,
        ArxPlant::thesis(0.01).unwrap(),
        ThesisTrajectory::Trajectory2,
        SimulationOptions {
            read_every: 2,
            update_every: 4,
            sensor: Sensor::new(Some(1e-6), 0.0, 0),
            ..Default::default()
        },
    );
    assert!(records.last().unwrap().fault.is_none());
    for pair in records.chunks(2).filter(|c| c.len() == 2) {
        assert_eq!(pair[0].lengths, pair[1].lengths);
    }
    for block in records.chunks(4) {
        assert!(block
            .iter()
            .all(|r| r.command_applied == block[0].command_applied));
        assert_eq!(block[0].command_applied, block[0].command);
    }
    // The controller still runs every period.
    assert!(
        records
            .windows(2)
            .filter(|w| w[0].command != w[1].command)
            .count()
            > 300
    );
    let bad = SimulationOptions {
        update_every: 0,
        ..Default::default()
    };
    assert!(bad.validate().is_err());
}

#[test]
fn saturated_flags_every_clamped_cycle() {
    // Table 4.4's PID on the ARX legs under the rig-like stand-in (study::RIG) saturates most of the time.
    let law = PositionLaw::Uncoupled;
    let cfg = presets::position_config(
        law,
        presets::position_preset(ThesisTrajectory::Trajectory2, law),
    );
    // The records carry the command in the legs' control units; the clamp
    // acts in m (the limit over the legs' m per unit, to the last bits).
    let limit = presets::MAX_COMMAND * (1.0 - 1e-12);
    let c = PositionController::new(ThesisModel, cfg).unwrap();
    let tf = rps3_sim::actuator::LegTransferFunction::thesis();
    let plant = ArxPlant::new([tf, tf.slowed(2.0), tf], 0.01).unwrap();
    let records = run(
        c,
        plant,
        ThesisTrajectory::Trajectory2,
        SimulationOptions {
            sensor: Sensor::new(Some(1e-6), 1e-6, 4),
            delay: 1,
            ..Default::default()
        },
    );
    let at_limit = records.iter().filter(|r| r.command.amax() >= limit).count();
    let flagged = records.iter().filter(|r| r.saturated).count();
    assert!(at_limit > 100, "{at_limit}");
    assert_eq!(flagged, at_limit);
    assert!(records
        .iter()
        .all(|r| r.saturated == (r.command.amax() >= limit)));
}

/// CCPM with trajectory 2's table on the identified legs, at period `dt`.
fn trajectory2_ccpm(dt: f64) -> rps3_core::control::PositionConfig {
    let t = ThesisTrajectory::Trajectory2;
    let mut c = presets::position_config(
        PositionLaw::Ccpm,
        presets::position_preset(t, PositionLaw::Ccpm),
    );
    c.dt = dt;
    c
}

/// Fed the leg lengths of a trajectory as joint commands, the adapter's
/// reference is the trajectory's pose (forward kinematics inverts the
/// commands' inverse kinematics) and its rate the backward difference of it,
/// so the law commands exactly what it commands pose-fed with that
/// reference, in either scalar.
#[test]
fn a_joint_fed_law_follows_the_pose_of_its_commands() {
    use rps3_core::control::JointFed;
    use rps3_core::kinematics::KinematicModel;
    use rps3_core::Real;
    /// `tolerance`: how far the commands' pose may be from the trajectory's
    /// (forward kinematics' resolution in `T`).
    fn check<T: Real>(tolerance: f64) {
        let m64 = Machine::thesis();
        let machine: Machine<T> = m64.cast();
        let t = ThesisTrajectory::Trajectory2;
        let dt = 1e-3;
        let config = || trajectory2_ccpm(dt).cast::<T>();
        let law = PositionController::new(ThesisModel, config()).unwrap();
        let forward = law.config.forward;
        let mut fed = JointFed::new(machine, ThesisModel, law, T::of(dt), forward);
        let mut posed = PositionController::new(ThesisModel, config()).unwrap();
        let lag = Vector3::new(1e-6, 2e-5, 1e-5);
        let legs = |q: &Pose| leg_lengths(&m64, q).cast::<T>();
        let start = t.sample(0.0).q;
        fed.reset(&legs(&start), &legs(&start)).unwrap();
        // Started where the adapter starts: the measured lengths' pose.
        let cold = ForwardOptions {
            check_stroke: false,
            ..ForwardOptions::default()
        };
        let home = machine.home_pose();
        let start_pose = ThesisModel
            .forward(&machine, &legs(&start), &home, &cold)
            .unwrap()
            .pose;
        posed.reset(&machine, &start_pose, &legs(&start));
        // The adapter's own start reference: the commands' pose.
        let (mut previous, mut rate) = (fed.reference(), Vector3::<T>::zeros());
        for k in 1..200 {
            let r = t.sample(f64::from(k) * dt);
            let (commanded, measured) = (legs(&r.q), legs(&(r.q - lag)));
            let a = fed.cycle(&commanded, &measured);
            // The reference the adapter made: the commands' pose, within the
            // forward kinematics' resolution of the trajectory's own.
            let reference = fed.reference();
            let off = (reference.cast::<f64>() - r.q).amax();
            assert!(off < tolerance, "cycle {k}: reference off by {off:e}");
            let qd = (reference - previous) / T::of(dt);
            let sample = TrajectorySample {
                q: reference,
                qd,
                qdd: (qd - rate) / T::of(dt),
            };
            (previous, rate) = (reference, qd);
            let b = posed.step(&machine, &sample, &Measurement::lengths(measured));
            assert!(a.fault.is_none() && b.fault.is_none());
            assert_eq!(a.command, b.command, "cycle {k}");
        }
    }
    check::<f64>(1e-12);
    check::<f32>(1e-6);
}

/// Fed the planner's pose itself, a joint-fed law runs exactly the law on
/// that pose and its backward differences (no forward kinematics between),
/// and lands within forward kinematics' resolution of the same law fed the
/// joint commands of those poses; a non-finite pose faults it.
#[test]
fn a_pose_fed_law_runs_the_law_on_the_poses_differences() {
    use rps3_core::control::JointFed;
    use rps3_core::kinematics::KinematicModel;
    let m = Machine::thesis();
    let t = ThesisTrajectory::Trajectory2;
    let dt = 1e-3;
    let law = || PositionController::new(ThesisModel, trajectory2_ccpm(dt)).unwrap();
    let forward = law().config.forward;
    let mut by_pose = JointFed::new(m, ThesisModel, law(), dt, forward);
    let mut by_legs = JointFed::new(m, ThesisModel, law(), dt, forward);
    let mut direct = law();
    let lag = Vector3::new(1e-6, 2e-5, 1e-5);
    let legs = |q: &Pose| leg_lengths(&m, q);
    let start = t.sample(0.0).q;
    by_pose.reset_pose(&legs(&start), &start).unwrap();
    by_legs.reset(&legs(&start), &legs(&start)).unwrap();
    let cold = ForwardOptions {
        check_stroke: false,
        ..ForwardOptions::default()
    };
    let start_pose = ThesisModel
        .forward(&m, &legs(&start), &start, &cold)
        .unwrap()
        .pose;
    direct.reset(&m, &start_pose, &legs(&start));
    let (mut previous, mut rate) = (start, Vector3::zeros());
    let mut worst: f64 = 0.0;
    for k in 1..300 {
        let r = t.sample(f64::from(k) * dt);
        let measured = legs(&(r.q - lag));
        let a = by_pose.cycle_pose(&r.q, &measured);
        assert_eq!(by_pose.reference(), r.q);
        let qd = (r.q - previous) / dt;
        let sample = TrajectorySample {
            q: r.q,
            qd,
            qdd: (qd - rate) / dt,
        };
        (previous, rate) = (r.q, qd);
        let b = direct.step(&m, &sample, &Measurement::lengths(measured));
        assert!(a.fault.is_none() && b.fault.is_none());
        assert_eq!(a.command, b.command, "cycle {k}");
        let c = by_legs.cycle(&legs(&r.q), &measured);
        worst = worst.max((a.command - c.command).amax());
    }
    // Forward kinematics resolves the commands' pose to ~1e-14.
    assert!(
        worst < 1e-12,
        "pose-fed and joint-fed commands differ by {worst:e} m"
    );
    let nan = Pose::new(f64::NAN, 0.0, 0.0);
    let faulted = by_pose.cycle_pose(&nan, &legs(&start));
    assert!(faulted.fault.is_some());
    assert!(by_pose.reset_pose(&legs(&start), &nan).is_err());
}

/// A position law's command is a leg displacement, m: open loop on the
/// identified legs commands the reference's displacement from the start,
/// and the legs (type 0, DC gain `metres_per_control_unit`) settle on it.
/// The run records the command in the legs' own control units.
#[test]
fn a_position_command_is_the_displacement_the_legs_settle_on() {
    let start = Pose::new(0.27, 0.0, 0.0);
    let traj = Step {
        start,
        step: Vector3::new(0.004, 0.05, -0.03),
        at: 0.05,
        duration: 30.0, // the legs' slow pole: τ ≈ 1.75 s
    };
    let law = PositionLaw::OpenLoop;
    let cfg = presets::position_config(law, presets::TABLE_3_1_CCS);
    let mut c = PositionController::new(ThesisModel, cfg).unwrap();
    let m = Machine::thesis();
    let l0 = leg_lengths(&m, &start);
    let target = leg_lengths(&m, &traj.sample(1.0).q);
    c.reset(&m, &start, &l0);
    let out = c.step(&m, &traj.sample(1.0), &Measurement::lengths(l0));
    // The command is the displacement itself, in m.
    assert!(
        (out.command - (target - l0)).amax() < 1e-15,
        "{}",
        out.command
    );
    let records = run(
        PositionController::new(ThesisModel, cfg).unwrap(),
        ArxPlant::thesis(0.01).unwrap(),
        traj,
        SimulationOptions::default(),
    );
    let last = records.last().unwrap();
    let moved = last.lengths_true - l0;
    assert!(
        (moved - (target - l0)).amax() < 1e-9,
        "settled {moved}, commanded {}",
        target - l0
    );
    // Recorded in control units: the displacement over the DC gain.
    let units = (target - l0) / rps3_sim::actuator::metres_per_control_unit();
    assert!((last.command - units).amax() < 1e-9 * units.amax());
}

/// Gains in a drive's unit and the laws' own m per m are one conversion:
/// `with_output_scale` by the drive's metres per unit, undone by its inverse.
#[test]
fn gains_convert_by_the_drive_unit_and_back() {
    let g = presets::TABLE_3_3_CCPM;
    let s = rps3_sim::actuator::metres_per_control_unit();
    let si = g.with_output_scale(s);
    assert!((si.position.kp - g.position.kp * s).abs() <= 1e-15 * si.position.kp);
    assert_eq!(si.precompensation_p, g.precompensation_p);
    let back = si.with_output_scale(1.0 / s);
    for (a, b) in [
        (back.position.kp, g.position.kp),
        (back.position.ki, g.position.ki),
        (back.position.kd, g.position.kd),
        (back.contour.kp, g.contour.kp),
        (back.contour.ki, g.contour.ki),
    ] {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
    }
}

/// The README states the identified legs' metres per control unit; it is
/// the code's (3 significant digits).
#[test]
fn the_readme_states_the_legs_metres_per_unit() {
    let readme = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"));
    let stated = format!(
        "{:.2e} m per unit",
        rps3_sim::actuator::metres_per_control_unit()
    );
    assert!(readme.contains(&stated), "README lacks {stated:?}");
}
