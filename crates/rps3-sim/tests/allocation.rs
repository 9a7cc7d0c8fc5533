//! A counting global allocator proves the per-call functions never touch the heap.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    // Per thread, so tests running in parallel do not count each other.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: defers to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by `f` on this thread.
pub fn allocations_in<F: FnOnce()>(f: F) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

use nalgebra::Vector3;
use rps3_core::dynamics::{
    forward_dynamics, joint_space_model, newton_euler, virtual_work, Wrench,
};
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{
    condition_number, forward_kinematics, inverse_kinematics, leg_lengths, leg_motion,
    length_jacobian, z_range, ForwardOptions, ThesisModel,
};
use rps3_core::Machine;

#[test]
fn kinematics_and_dynamics_do_not_allocate() {
    let m = Machine::thesis();
    let mut sink = 0.0;
    let n = allocations_in(|| {
        for k in 0..1000 {
            let s = k as f64 * 1e-3;
            let q = Pose::new(0.27 + 0.01 * s, 0.2 * s, -0.1 * s);
            let qd = Vector3::new(0.01, 0.1, 0.2);
            let qdd = Vector3::new(0.1, 1.0, -1.0);
            let legs = inverse_kinematics(&m, &q)
                .map(|g| g.length)
                .unwrap_or_default();
            let j = length_jacobian(&m, &q);
            sink += condition_number(&j);
            let fk = forward_kinematics(
                &ThesisModel,
                &m,
                &legs,
                &m.home_pose(),
                &ForwardOptions::default(),
            );
            sink += fk.map(|s| s.pose.z()).unwrap_or(0.0);
            let ne = newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero());
            let vw = virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero());
            sink += ne.map(|f| f.leg.x).unwrap_or(0.0) + vw.map(|f| f.leg.x).unwrap_or(0.0);
            sink += forward_dynamics(&m, &q, &qd, legs.as_vector(), &Wrench::zero())
                .map(|a| a.x)
                .unwrap_or(0.0);
            sink += joint_space_model(&m, &q, &qd).map(|a| a.g.x).unwrap_or(0.0);
            sink += leg_motion(&m, &q, &qd, &qdd).length_rate.x + leg_lengths(&m, &q)[0];
            sink += z_range(&m, q.alpha(), q.beta())
                .map(|r| r.min)
                .unwrap_or(0.0);
            // Error paths must not allocate either.
            let _ = inverse_kinematics(&m, &Pose::new(f64::NAN, 0.0, 0.0));
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} heap allocations");
}

#[test]
fn ten_thousand_control_steps_of_every_law_do_not_allocate() {
    use rps3_core::control::{PositionController, PositionLaw};
    use rps3_sim::presets;
    use rps3_sim::sim::{ArxPlant, IaeAccumulator, Sensor, SimulationOptions, Simulator};
    use rps3_sim::trajectory::ThesisTrajectory;
    let m = Machine::thesis();
    for law in [
        PositionLaw::OpenLoop,
        PositionLaw::Uncoupled,
        PositionLaw::Ccs,
        PositionLaw::Ccpm,
    ] {
        let mut cfg = presets::position_config(law, presets::TABLE_3_1_CCPM);
        cfg.dt = 0.001;
        let c = PositionController::new(ThesisModel, cfg).unwrap();
        let plant = ArxPlant::thesis(0.001).unwrap();
        let options = SimulationOptions {
            dt: 0.001,
            sensor: Sensor::new(Some(1e-6), 1e-6, 3),
            delay: 1,
            read_every: 2,
            update_every: 2,
            ..Default::default()
        };
        let mut sim = Simulator::new(
            &m,
            ThesisModel,
            c,
            plant,
            ThesisTrajectory::Validation,
            options,
        )
        .unwrap();
        let mut acc = IaeAccumulator::new();
        let n = allocations_in(|| {
            let s = sim.run(&mut acc);
            assert!(s.cycles >= 10_000 && s.fault.is_none());
        });
        assert_eq!(n, 0, "{law:?}: {n} heap allocations");
    }
}

#[test]
fn ten_thousand_force_and_hybrid_steps_do_not_allocate() {
    use rps3_core::control::{
        ComputedTorqueController, ForceConfig, ForceLaw, ForceProfile, HybridConfig,
        HybridController, HybridGains,
    };
    use rps3_core::dynamics::ContactSurface;
    use rps3_core::kinematics::pose_z_axis;
    use rps3_sim::presets;
    use rps3_sim::sim::{
        IaeAccumulator, RigidBodyPlant, RigidPlantOptions, SimulationOptions, Simulator,
    };
    use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};
    let m = Machine::thesis();
    let traj = ThesisTrajectory::Validation;
    let options = SimulationOptions {
        dt: 0.001,
        ..Default::default()
    };
    let mut po = RigidPlantOptions::ideal(m);
    po.max_step = 1e-3;
    for law in [ForceLaw::Fc, ForceLaw::FcCcs, ForceLaw::FcCcpm] {
        let mut cfg = ForceConfig::new(law, presets::TABLE_3_7_FC_CCPM);
        cfg.dt = 0.001;
        let c = ComputedTorqueController::new(ThesisModel, cfg).unwrap();
        let mut sim = Simulator::new(
            &m,
            ThesisModel,
            c,
            RigidBodyPlant::new(po).unwrap(),
            traj,
            options,
        )
        .unwrap();
        let mut acc = IaeAccumulator::new();
        let n = allocations_in(|| {
            let s = sim.run(&mut acc);
            assert!(s.cycles >= 10_000 && s.fault.is_none(), "{s:?}");
        });
        assert_eq!(n, 0, "{law:?}");
    }
    let mut contact = po;
    contact.contact = Some(ContactSurface::new(pose_z_axis(), traj.sample(0.0).q, 2e4).unwrap());
    let mut cfg = HybridConfig::new(
        HybridGains::default(),
        pose_z_axis(),
        ForceProfile::Constant(10.0),
    );
    cfg.dt = 0.001;
    let c = HybridController::new(ThesisModel, cfg).unwrap();
    let mut sim = Simulator::new(
        &m,
        ThesisModel,
        c,
        RigidBodyPlant::new(contact).unwrap(),
        traj,
        options,
    )
    .unwrap();
    let mut acc = IaeAccumulator::new();
    let n = allocations_in(|| {
        let s = sim.run(&mut acc);
        assert!(s.cycles >= 10_000 && s.fault.is_none(), "{s:?}");
    });
    assert_eq!(n, 0, "hybrid");
}

#[test]
fn exact_model_does_not_allocate() {
    use rps3_core::kinematics::exact::ExactModel;
    use rps3_core::kinematics::KinematicModel;
    let m = Machine::thesis();
    let e = ExactModel::default();
    let mut sink = 0.0;
    let n = allocations_in(|| {
        for k in 0..1000 {
            let s = k as f64 * 1e-3;
            let q = Pose::new(0.27 + 0.01 * s, 0.2 * s, -0.1 * s);
            let l = e.lengths(&m, &q).unwrap();
            sink += e.jacobian(&m, &q).unwrap()[(0, 1)]
                + e.full_pose(&m, &q).map(|p| p.position.x).unwrap_or(0.0);
            sink += forward_kinematics(&e, &m, &l, &m.home_pose(), &ForwardOptions::default())
                .map(|s| s.pose.z())
                .unwrap_or(0.0);
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0);
}

/// What a scenario run allocates before its first cycle: the path metric's
/// cells ([`rps3_sim::scenario::path_cells`]), one vector; the cycles
/// allocate nothing (the same count for a run twice as long).
const SETUP_ALLOCATIONS: usize = 1;

/// The shipped thesis machine, its identified `[rig]` drives included.
fn shipped_machine() -> rps3_sim::machine_file::MachineDescription {
    let text = include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../machines/thesis.toml"
    ));
    let machine = rps3_sim::machine_file::from_toml(text).unwrap();
    assert!(machine.rig.is_some());
    machine
}

/// The rig plant (card, pulse trains, drives) under every position law the
/// report runs on it, the thesis's CCPM included, set up as the Python layer
/// does (`rps3.rig.OPTIONS`): past the path metric's cells, allocated once
/// before the first cycle, the whole run, sensor and controller included,
/// never touches the heap — a run of 7 s and one of 14 s allocate alike.
#[test]
fn every_position_law_on_the_rig_plant_does_not_allocate() {
    use rps3_sim::scenario::{LawKind, PlantSpec, Scenario};
    use rps3_sim::sim::NullSink;
    use rps3_sim::trajectory::ThesisTrajectory;
    let machine = shipped_machine();
    for law in [
        LawKind::OpenLoop,
        LawKind::Pid,
        LawKind::Ccs,
        LawKind::Ccpm,
        LawKind::CcpmThesis,
    ] {
        let mut s = Scenario::thesis_run(ThesisTrajectory::Validation, law);
        s.machine = machine.machine;
        s.plant = PlantSpec::Rig {
            params: machine.rig.unwrap(),
        };
        s.sensor.resolution = Some(1e-6);
        let n = allocations_in(|| {
            let summary = s.run(&mut NullSink).unwrap();
            assert!(summary.cycles > 100, "{law:?}: {} cycles", summary.cycles);
        });
        assert_eq!(
            n, SETUP_ALLOCATIONS,
            "{law:?} on the rig plant: {n} heap allocations"
        );
        let mut half = s.clone();
        half.trajectory = ThesisTrajectory::Trajectory2;
        let short = allocations_in(|| {
            half.run(&mut NullSink).unwrap();
        });
        assert_eq!(short, n, "{law:?}: a shorter run allocates the same");
    }
}

/// The fault path: Table 4.4's PID on the rig plant rings until a leg leaves
/// its stroke (the report's 4.6 run); the latch, the fault record and a
/// second of safe stop after it make no heap allocation either.
#[test]
fn a_latched_fault_and_the_safe_stop_after_it_do_not_allocate() {
    use rps3_sim::scenario::{LawKind, PlantSpec, Scenario};
    use rps3_sim::sim::NullSink;
    use rps3_sim::trajectory::ThesisTrajectory;
    let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Pid);
    let shipped = shipped_machine();
    s.machine = shipped.machine;
    s.plant = PlantSpec::Rig {
        params: shipped.rig.unwrap(),
    };
    s.sensor.resolution = Some(1e-6);
    // Without a safe-stop record the run ends at the fault.
    let to_fault = s.run(&mut NullSink).unwrap();
    assert!(
        to_fault.fault.is_some(),
        "Table 4.4's PID on the rig plant faults"
    );
    s.after_fault = 1.0;
    let mut summary = None;
    let n = allocations_in(|| summary = Some(s.run(&mut NullSink).unwrap()));
    let summary = summary.unwrap();
    assert_eq!(summary.fault, to_fault.fault);
    // It went on for the second of safe stop after the fault.
    let extra = (summary.cycles - to_fault.cycles) as f64 * s.dt;
    assert!((extra - 1.0).abs() < 0.015, "{extra} s after the fault");
    assert_eq!(n, SETUP_ALLOCATIONS, "{n} heap allocations");
}
