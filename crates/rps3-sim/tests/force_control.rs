//! Force control and hybrid control on the rigid-body plant.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::{Matrix3, Vector3};
use rps3_core::control::{
    ComputedTorqueController, Controller, FaultCause, ForceConfig, ForceLaw, ForceProfile,
    HybridConfig, HybridController, HybridGains, Measurement,
};
use rps3_core::dynamics::ContactSurface;
use rps3_core::kinematics::LegLengths;
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{leg_lengths, pose_z_axis, ThesisModel};
use rps3_core::Machine;
use rps3_sim::actuator::MotorScrewParams;
use rps3_sim::presets;
use rps3_sim::sim::{
    CycleRecord, IaeAccumulator, IaeSummary, Plant, RigidBodyPlant, RigidPlantOptions,
    SimulationOptions, Simulator, SliceSink,
};
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};

fn run_fc(
    traj: ThesisTrajectory,
    law: ForceLaw,
    plant: RigidPlantOptions,
    dt: f64,
) -> (IaeSummary, Vec<CycleRecord>) {
    let m = Machine::thesis();
    let mut cfg = ForceConfig::new(law, presets::force_preset(traj, law));
    cfg.dt = dt;
    let c = ComputedTorqueController::new(ThesisModel, cfg).unwrap();
    let plant = RigidBodyPlant::new(plant).unwrap();
    let mut sim = Simulator::new(
        &m,
        ThesisModel,
        c,
        plant,
        traj,
        SimulationOptions {
            dt,
            ..Default::default()
        },
    )
    .unwrap();
    let mut buf = vec![CycleRecord::default(); sim.cycles() as usize];
    let mut sink = SliceSink::new(&mut buf);
    let s = sim.run(&mut sink);
    assert!(s.fault.is_none(), "{law:?}: {:?}", s.fault);
    let mut acc = IaeAccumulator::new();
    sink.records().iter().for_each(|r| acc.add(r));
    (acc.summary(), sink.records().to_vec())
}

fn late_max_error(records: &[CycleRecord], after: f64) -> f64 {
    records
        .iter()
        .filter(|r| r.t >= after)
        .map(|r| r.tracking_error.amax())
        .fold(0.0, f64::max)
}

/// With a perfect model the only errors are the start transient (the plant
/// starts at rest, the reference does not) decaying with the designed error
/// dynamics, and the sampled-data error, which shrinks with the period.
#[test]
fn computed_torque_with_a_perfect_model_converges_and_its_error_shrinks_with_the_period() {
    let m = Machine::thesis();
    let traj = ThesisTrajectory::Trajectory2;
    let (_, coarse) = run_fc(traj, ForceLaw::Fc, RigidPlantOptions::ideal(m), 0.004);
    let (_, fine) = run_fc(traj, ForceLaw::Fc, RigidPlantOptions::ideal(m), 0.001);
    let early = coarse
        .iter()
        .filter(|r| r.t < 1.0)
        .map(|r| r.tracking_error.amax())
        .fold(0.0, f64::max);
    let (late_c, late_f) = (late_max_error(&coarse, 5.0), late_max_error(&fine, 5.0));
    println!("perfect model: early {early:e}, late {late_c:e} (T = 4 ms), {late_f:e} (T = 1 ms)");
    assert!(late_c < 0.2 * early, "the transient decays");
    assert!(late_f < 0.5 * late_c, "the error shrinks with the period");
}

fn mismatched(m: Machine) -> RigidPlantOptions {
    let mut p = RigidPlantOptions::ideal(m.with_payload(0.1, Matrix3::from_diagonal_element(5e-4)));
    p.leg_friction = 5.0;
    p
}

#[test]
fn with_mismatch_errors_stay_bounded_and_contour_terms_cut_the_contour_error() {
    let m = Machine::thesis();
    for traj in [ThesisTrajectory::Trajectory2, ThesisTrajectory::Trajectory4] {
        let (fc, _) = run_fc(traj, ForceLaw::Fc, mismatched(m), 0.01);
        let (ccs, rec) = run_fc(traj, ForceLaw::FcCcs, mismatched(m), 0.01);
        let (ccpm, _) = run_fc(traj, ForceLaw::FcCcpm, mismatched(m), 0.01);
        assert!(rec
            .iter()
            .all(|r| r.tracking_error.x.abs() < 3e-3 && r.tracking_error.y.abs() < 0.02));
        assert!(ccs.iae.contour_ab < fc.iae.contour_ab, "{traj:?}");
        let ratio = ccpm.iae.contour_ab / ccs.iae.contour_ab;
        println!("{traj:?}: FC+CCPM/FC+CCS orientation contour IAE {ratio:.3}");
        assert!(ratio < 0.8, "{traj:?}: {ratio}");
    }
}

#[test]
fn motor_and_ball_screw_drive_runs_and_lags_the_ideal_drive() {
    let m = Machine::thesis();
    let traj = ThesisTrajectory::Trajectory2;
    let (ideal, _) = run_fc(traj, ForceLaw::FcCcs, RigidPlantOptions::ideal(m), 0.01);
    let (motor, rec) = run_fc(
        traj,
        ForceLaw::FcCcs,
        RigidPlantOptions::motor(m, MotorScrewParams::thesis()),
        0.01,
    );
    assert!(motor.iae.tracking_ab > ideal.iae.tracking_ab);
    assert!(rec
        .iter()
        .all(|r| r.has_forces && r.forces.iter().all(|f| f.is_finite())));
}

/// Free fall without friction or drive force: energy is conserved up to the
/// integrator's error, which falls like h⁴ for RK4.
#[test]
fn plant_integrator_conserves_energy_to_fourth_order() {
    let m = Machine::thesis();
    let drift = |max_step: f64| {
        let mut o = RigidPlantOptions::ideal(m);
        o.max_step = max_step;
        let mut p = RigidBodyPlant::new(o).unwrap();
        let q0 = Pose::new(0.28, 0.05, -0.05);
        p.reset(&m, &q0, &leg_lengths(&m, &q0));
        p.state.qd = Vector3::new(0.05, 1.0, -1.5);
        let e0 = p.energy();
        let mut worst: f64 = 0.0;
        for _ in 0..20 {
            p.step(&m, &Vector3::zeros(), 0.005).unwrap();
            worst = worst.max((p.energy() - e0).abs());
        }
        worst
    };
    let (coarse, fine) = (drift(2.5e-3), drift(1.25e-3));
    println!(
        "energy drift {coarse:e} J → {fine:e} J (ratio {:.1})",
        coarse / fine
    );
    assert!(fine < 1e-6);
    // Halving the step divides a fourth-order error by 16 (12: order ≥ 3.6).
    assert!(coarse / fine > 12.0, "order below 4: {}", coarse / fine);
}

fn hybrid_run(stiffness: f64, force: f64, contour: bool) -> Vec<CycleRecord> {
    let m = Machine::thesis();
    let traj = ThesisTrajectory::Trajectory2;
    let start = traj.sample(0.0).q;
    let mut po = RigidPlantOptions::ideal(m);
    po.contact = Some(ContactSurface::new(pose_z_axis(), start, stiffness).unwrap());
    let plant = RigidBodyPlant::new(po).unwrap();
    let mut gains = HybridGains::default();
    if contour {
        gains.contour_p = Vector3::new(0.0, 200.0, 200.0);
        gains.contour_i = Vector3::new(0.0, 100.0, 100.0);
    }
    let cfg = HybridConfig::new(
        gains,
        pose_z_axis(),
        ForceProfile::Ramp {
            force,
            duration: 0.5,
        },
    );
    let c = HybridController::new(ThesisModel, cfg).unwrap();
    let mut sim = Simulator::new(
        &m,
        ThesisModel,
        c,
        plant,
        traj,
        SimulationOptions::default(),
    )
    .unwrap();
    let mut buf = vec![CycleRecord::default(); sim.cycles() as usize];
    let mut sink = SliceSink::new(&mut buf);
    let s = sim.run(&mut sink);
    assert!(s.fault.is_none(), "{:?}", s.fault);
    sink.records().to_vec()
}

#[test]
fn hybrid_control_presses_with_zero_steady_state_force_error_while_tracking() {
    for stiffness in [2e4, 1e5] {
        let rec = hybrid_run(stiffness, 20.0, false);
        let last = rec.last().unwrap();
        let e_f = (last.contact_force_desired - last.contact_force).x;
        assert!(
            e_f.abs() < 0.01 * 20.0,
            "k_f {stiffness}: force error {e_f}"
        );
        // Penetration = force / stiffness, so z sits beyond the path.
        assert!((-last.tracking_error.x - 20.0 / stiffness).abs() < 1e-5);
        // Free directions track.
        assert!(rec
            .iter()
            .skip(100)
            .all(|r| r.tracking_error.y.abs() < 1e-3 && r.tracking_error.z.abs() < 1e-3));
        // Settling: the first time after which the force error stays within 2%.
        let settle = rec
            .iter()
            .rev()
            .find(|r| ((r.contact_force_desired - r.contact_force).x).abs() > 0.02 * 20.0)
            .map(|r| r.t)
            .unwrap_or(0.0);
        println!(
            "k_f = {stiffness:e} N/m: force settles within 2% after {settle:.2} s (ramp 0.5 s)"
        );
        assert!(settle < 3.0);
    }
}

#[test]
fn hybrid_with_ccs_reduces_the_orientation_contour_error() {
    let contour = |rec: &[CycleRecord]| {
        rec.iter()
            .map(|r| r.contour_error.y.abs() + r.contour_error.z.abs())
            .sum::<f64>()
    };
    let plain = hybrid_run(2e4, 20.0, false);
    let ccs = hybrid_run(2e4, 20.0, true);
    assert!(contour(&ccs) < contour(&plain));
}

#[test]
fn force_law_faults_and_saturation_are_reported() {
    let m = Machine::thesis();
    let r0 = ThesisTrajectory::Trajectory2.sample(0.0);
    let good = leg_lengths(&m, &r0.q);
    for law in [ForceLaw::Fc, ForceLaw::FcCcs, ForceLaw::FcCcpm] {
        let mut c = ComputedTorqueController::new(
            ThesisModel,
            ForceConfig::new(law, presets::TABLE_3_7_FC_CCPM),
        )
        .unwrap();
        c.reset(&m, &r0.q, &good);
        let ok = c.step(&m, &r0, &Measurement::lengths(good));
        assert!(ok.fault.is_none());
        let bad = c.step(
            &m,
            &r0,
            &Measurement::lengths(LegLengths::new(f64::NAN, 0.28, 0.28)),
        );
        assert_eq!(bad.fault.map(|f| f.cause), Some(FaultCause::Measurement));
        assert_eq!(bad.command, ok.command);
        let mut cfg = ForceConfig::new(law, presets::TABLE_3_7_FC_CCS);
        cfg.max_force = 1.0;
        let mut c = ComputedTorqueController::new(ThesisModel, cfg).unwrap();
        c.reset(&m, &r0.q, &good);
        let out = c.step(&m, &r0, &Measurement::lengths(good));
        assert!(out.saturated && out.command.amax() <= 1.0);
        let mut far = r0;
        far.q = Pose::new(0.4, far.q.alpha(), far.q.beta());
        let mut c = ComputedTorqueController::new(
            ThesisModel,
            ForceConfig::new(law, presets::TABLE_3_7_FC_CCS),
        )
        .unwrap();
        c.reset(&m, &r0.q, &good);
        assert_eq!(
            c.step(&m, &far, &Measurement::lengths(good))
                .fault
                .map(|f| f.cause),
            Some(FaultCause::Reference)
        );
    }
    let cfg = HybridConfig::new(
        HybridGains::default(),
        pose_z_axis(),
        ForceProfile::Constant(10.0),
    );
    let mut h = HybridController::new(ThesisModel, cfg).unwrap();
    h.reset(&m, &r0.q, &good);
    let free = h.step(
        &m,
        &r0,
        &Measurement {
            lengths: good,
            contact_force: Some(Vector3::zeros()),
        },
    );
    assert!(
        free.fault.is_none() && h.law.contact_lost,
        "loss of contact is reported"
    );
    let nan = h.step(
        &m,
        &r0,
        &Measurement {
            lengths: good,
            contact_force: Some(Vector3::new(f64::NAN, 0.0, 0.0)),
        },
    );
    assert_eq!(nan.fault.map(|f| f.cause), Some(FaultCause::Measurement));
    let bad = HybridConfig::new(
        HybridGains::default(),
        Vector3::new(2.0, 0.0, 0.0),
        ForceProfile::Constant(10.0),
    );
    assert!(HybridController::new(ThesisModel, bad).is_err());
}
