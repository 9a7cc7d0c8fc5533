//! One control cycle of every law (as a servo would run it: FK warm-started,
//! errors, law, command), and whole 7 s runs at 1 kHz with a plant.
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::Vector3;
use rps3_core::control::{
    ComputedTorqueController, Controller, ForceConfig, ForceLaw, ForceProfile, HybridConfig,
    HybridController, HybridGains, Measurement, PositionController, PositionLaw,
};
use rps3_core::dynamics::ContactSurface;
use rps3_core::kinematics::{leg_lengths, pose_z_axis, ThesisModel};
use rps3_core::Machine;
use rps3_sim::presets;
use rps3_sim::scenario::{LawKind, Scenario};
use rps3_sim::sim::{
    ArxPlant, IaeAccumulator, NullSink, RigidBodyPlant, RigidPlantOptions, SimulationOptions,
    Simulator,
};
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};
use std::hint::black_box;

/// A controller reset at t = 0.5 s of trajectory 2 and stepped once so its
/// estimator is warm; the benchmark times the next cycle.
fn bench_cycle<C: Controller + Copy>(c: &mut Criterion, name: &str, mut ctrl: C) {
    let m = Machine::thesis();
    let t = ThesisTrajectory::Trajectory2;
    let (r0, r1) = (t.sample(0.5), t.sample(0.51));
    let l0 = leg_lengths(&m, &r0.q);
    // Measured lengths slightly off the reference, as while tracking.
    let l1 = leg_lengths(&m, &(r1.q - Vector3::new(1e-6, 2e-4, 1e-4)));
    ctrl.reset(&m, &r0.q, &l0);
    ctrl.step(
        &m,
        &r0,
        &Measurement {
            lengths: l0,
            contact_force: Some(Vector3::zeros()),
        },
    );
    let meas = Measurement {
        lengths: l1,
        contact_force: Some(Vector3::new(5.0, 0.0, 0.0)),
    };
    c.bench_function(&format!("cycle/{name}"), |b| {
        b.iter_batched_ref(
            || ctrl,
            |k| black_box(k.step(&m, &r1, &meas)),
            BatchSize::SmallInput,
        )
    });
}

/// A controller at 1 kHz stepped along trajectory 2 for 0.1 s up to t = 0.5 s,
/// the measured legs a constant tracking error behind the reference: the
/// steady state of a running servo (its estimator has a rate, so forward
/// kinematics starts from the predicted pose). Times the next cycle.
fn bench_cycle_steady<C: Controller + Copy>(c: &mut Criterion, name: &str, mut ctrl: C) {
    let m = Machine::thesis();
    let t = ThesisTrajectory::Trajectory2;
    let lag = Vector3::new(1e-6, 2e-5, 1e-5);
    let at = |k: u32| {
        let r = t.sample(0.4 + f64::from(k) * 1e-3);
        let meas = Measurement {
            lengths: leg_lengths(&m, &(r.q - lag)),
            contact_force: None,
        };
        (r, meas)
    };
    let (r0, _) = at(0);
    ctrl.reset(&m, &r0.q, &leg_lengths(&m, &r0.q));
    for k in 0..100 {
        let (r, meas) = at(k);
        ctrl.step(&m, &r, &meas);
    }
    let (r, meas) = at(100);
    c.bench_function(&format!("cycle_steady_1khz/{name}"), |b| {
        b.iter_batched_ref(
            || ctrl,
            |k| black_box(k.step(&m, &r, &meas)),
            BatchSize::SmallInput,
        )
    });
}

/// The C ABI's joint-fed cycle (what LinuxCNC's rps3ccpm runs each servo
/// period): forward kinematics of the joint commands for the reference, its
/// backward differences, then the CCPM cycle — in the same steady state as
/// `cycle_steady_1khz/ccpm`.
fn bench_joint_fed(c: &mut Criterion) {
    use rps3_ffi::{
        rps3_kinematics_open, rps3_thesis_gains, rps3_thesis_geometry, JointFedController,
        Rps3ControllerConfig, Rps3Legs, RPS3_LAW_CCPM, RPS3_MODEL_THESIS,
    };
    let m = Machine::thesis();
    let t = ThesisTrajectory::Trajectory2;
    let lag = Vector3::new(1e-6, 2e-5, 1e-5);
    let legs = |q| Rps3Legs::of(&leg_lengths(&m, &q));
    let at = |k: u32| {
        let r = t.sample(0.4 + f64::from(k) * 1e-3);
        (legs(r.q), legs(r.q - lag))
    };
    let kinematics = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
    let config = Rps3ControllerConfig {
        law: RPS3_LAW_CCPM,
        period: 1e-3,
        max_command: presets::MAX_COMMAND,
        gains: rps3_thesis_gains(RPS3_LAW_CCPM),
    };
    let Ok(mut ctrl) = JointFedController::new(kinematics, &config) else {
        return;
    };
    let (cmd, _) = at(0);
    if ctrl.reset(&cmd, &cmd).is_err() {
        return;
    }
    for k in 0..100 {
        let (cmd, meas) = at(k);
        ctrl.cycle(&cmd, &meas);
    }
    let (cmd, meas) = at(100);
    c.bench_function("ffi_joint_fed_1khz/ccpm", |b| {
        b.iter_batched_ref(
            || ctrl,
            |k| black_box(k.cycle(&cmd, &meas)),
            BatchSize::SmallInput,
        )
    });
}

fn cycles(c: &mut Criterion) {
    bench_joint_fed(c);
    let t = ThesisTrajectory::Trajectory2;
    for (name, law) in [
        ("open_loop", PositionLaw::OpenLoop),
        ("pid", PositionLaw::Uncoupled),
        ("ccs", PositionLaw::Ccs),
        ("ccpm", PositionLaw::Ccpm),
    ] {
        if let Ok(ctrl) = PositionController::new(
            ThesisModel,
            presets::position_config(law, presets::position_preset(t, law)),
        ) {
            bench_cycle(c, name, ctrl);
        }
        let mut cfg = presets::position_config(law, presets::position_preset(t, law));
        cfg.dt = 1e-3;
        if let Ok(ctrl) = PositionController::new(ThesisModel, cfg) {
            bench_cycle_steady(c, name, ctrl);
        }
    }
    for (name, law) in [("fc_ccs", ForceLaw::FcCcs), ("fc_ccpm", ForceLaw::FcCcpm)] {
        if let Ok(ctrl) = ComputedTorqueController::new(
            ThesisModel,
            ForceConfig::new(law, presets::force_preset(t, law)),
        ) {
            bench_cycle(c, name, ctrl);
        }
    }
    let h = HybridConfig::new(
        HybridGains::default(),
        pose_z_axis(),
        ForceProfile::Constant(10.0),
    );
    if let Ok(ctrl) = HybridController::new(ThesisModel, h) {
        bench_cycle(c, "hybrid", ctrl);
    }
}

fn runs(c: &mut Criterion) {
    let m = Machine::thesis();
    let t = ThesisTrajectory::Trajectory2;
    let options = SimulationOptions {
        dt: 1e-3,
        ..Default::default()
    };
    let mut g = c.benchmark_group("run_7s_1khz");
    g.sample_size(20);
    let mut cfg = presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM);
    cfg.dt = 1e-3;
    if let (Ok(ctrl), Ok(plant)) = (
        PositionController::new(ThesisModel, cfg),
        ArxPlant::thesis(1e-3),
    ) {
        g.bench_function("ccpm_arx", |b| {
            b.iter(|| {
                Simulator::new(&m, ThesisModel, ctrl, plant, t, options)
                    .map(|mut s| s.run(&mut NullSink))
            })
        });
    }
    let mut fcfg = ForceConfig::new(ForceLaw::FcCcpm, presets::TABLE_3_7_FC_CCPM);
    fcfg.dt = 1e-3;
    let mut po = RigidPlantOptions::ideal(m);
    po.max_step = 1e-3;
    if let (Ok(ctrl), Ok(plant)) = (
        ComputedTorqueController::new(ThesisModel, fcfg),
        RigidBodyPlant::new(po),
    ) {
        g.bench_function("fc_ccpm_rigid", |b| {
            b.iter(|| {
                Simulator::new(&m, ThesisModel, ctrl, plant, t, options)
                    .map(|mut s| s.run(&mut NullSink))
            })
        });
    }
    po.contact = ContactSurface::new(pose_z_axis(), t.sample(0.0).q, 2e4).ok();
    let mut hcfg = HybridConfig::new(
        HybridGains::default(),
        pose_z_axis(),
        ForceProfile::Constant(10.0),
    );
    hcfg.dt = 1e-3;
    if let (Ok(ctrl), Ok(plant)) = (
        HybridController::new(ThesisModel, hcfg),
        RigidBodyPlant::new(po),
    ) {
        g.bench_function("hybrid_rigid_contact", |b| {
            b.iter(|| {
                Simulator::new(&m, ThesisModel, ctrl, plant, t, options)
                    .map(|mut s| s.run(&mut NullSink))
            })
        });
    }
    // What one sweep row does: the scenario `simulate("trajectory2", "ccpm",
    // dt=1e-3)` describes, run into the IAE accumulator (true path distance
    // included). The sweep's per-run cost is compared with this.
    let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
    if s.set_dt(1e-3).is_ok() {
        g.bench_function("ccpm_arx_metrics", |b| {
            b.iter(|| {
                let mut iae = IaeAccumulator::new();
                s.run(&mut iae).map(|_| iae.summary())
            })
        });
    }
    g.finish();
}

/// The rig plant's own cost: one 10 ms control period of `RigPlant::step`
/// (the card's pulse train, ten 1 ms substeps of the three drives) with the
/// shipped `[rig]` drives, beside `ArxPlant::step` at the same period; then
/// what `rps3.rig.predict` runs per cell — trajectory 2 (7 s) at 10 ms on the
/// rig plant into the IAE accumulator (the true path distance included, as
/// every scenario run computes it), and the same run on the ARX legs.
fn rig_runs(c: &mut Criterion) {
    use rps3_core::kinematics::LegLengths;
    use rps3_sim::machine_file::from_toml;
    use rps3_sim::sim::{Plant, RigPlant};
    let text = include_str!("../machines/thesis.toml");
    let Ok(description) = from_toml(text) else {
        return;
    };
    let (machine, Some(params)) = (description.machine, description.rig) else {
        return;
    };
    let mut g = c.benchmark_group("rig_plant_step_10ms");
    let home = LegLengths::new(0.28, 0.28, 0.28);
    // A 50 µm leg move every period, alternating, so the drives always move.
    let pulses = 50e-6 / params.card.pulse;
    if let Ok(mut p) = RigPlant::new(params, 0.01) {
        p.reset(&machine, &Default::default(), &home);
        let mut k = 0u64;
        g.bench_function("rig", |b| {
            b.iter(|| {
                k += 1;
                let u = Vector3::repeat(if k.is_multiple_of(2) { pulses } else { 0.0 });
                p.step(&machine, black_box(&u), 0.01)
            })
        });
    }
    if let Ok(mut p) = ArxPlant::thesis(0.01) {
        p.reset(&machine, &Default::default(), &home);
        let mut k = 0u64;
        g.bench_function("arx", |b| {
            b.iter(|| {
                k += 1;
                let u = Vector3::repeat(if k.is_multiple_of(2) { 1.0 } else { -1.0 });
                p.step(&machine, black_box(&u), 0.01)
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("run_rig_7s_10ms");
    g.sample_size(20);
    for (name, law, rig) in [
        ("open_loop_rig", LawKind::OpenLoop, true),
        ("ccs_rig", LawKind::Ccs, true),
        ("ccpm_thesis_rig", LawKind::CcpmThesis, true),
        ("ccpm_thesis_arx", LawKind::CcpmThesis, false),
    ] {
        let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, law);
        s.machine = machine;
        s.sensor.resolution = Some(1e-6);
        if rig {
            s.plant = rps3_sim::scenario::PlantSpec::Rig { params };
        }
        if s.validate().is_ok() {
            g.bench_function(name, |b| {
                b.iter(|| {
                    let mut iae = IaeAccumulator::new();
                    s.run(&mut iae).map(|_| iae.summary())
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, cycles, runs, rig_runs);
criterion_main!(benches);
