//! The rig plant's mechanics (not its agreement with the thesis, which is the
//! report's job): whole pulses, the card's rate limit and command period,
//! the saturation flag, the drives' delay and unity gain, and the machine
//! file's `[rig]` group refusing bad values by key.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rps3_core::actuator::{RigCard, RigLeg, RigParameters};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::machine_file::{from_toml, to_toml};
use rps3_core::scenario::{LawKind, OptionValue, Scenario};
use rps3_core::sim::{NullSink, Plant, RigPlant};
use rps3_core::trajectory::ThesisTrajectory;
use rps3_core::Machine;

fn params(delay: f64) -> RigParameters {
    let leg = RigLeg {
        delay,
        frequency: 60.0,
        damping: 0.9,
    };
    RigParameters {
        legs: [leg; 3],
        card: RigCard::thesis(),
        substep: 1e-3,
    }
}

fn plant(dt: f64, delay: f64) -> RigPlant {
    let mut p = RigPlant::new(params(delay), dt).unwrap();
    p.reset(
        &Machine::thesis(),
        &Pose::default(),
        &LegLengths::new(0.28, 0.28, 0.28),
    );
    p
}

#[test]
fn targets_are_whole_pulses_spread_over_the_period_and_never_overshot() {
    let m = Machine::thesis();
    let mut p = plant(1e-3, 0.0);
    let u = Vector3::new(12345.6, -700.2, 3.0);
    let mut last = [0i64; 3];
    for k in 0..100 {
        p.step(&m, &u, 1e-3).unwrap();
        assert_eq!(p.target(), [12346, -700, 3]);
        let e = p.emitted();
        for i in 0..3 {
            let step = (e[i] - last[i]).abs();
            let per = (p.target()[i].abs() as f64 / 100.0).ceil() as i64;
            assert!(step <= per, "leg {i} cycle {k}: {step} pulses > {per}");
            assert!(e[i].abs() <= p.target()[i].abs());
        }
        last = e;
    }
    // The whole difference by the end of the command period, exactly.
    assert_eq!(p.emitted(), [12346, -700, 3]);
    assert!(!p.saturated());
}

#[test]
fn the_card_takes_a_new_target_only_every_command_period() {
    let m = Machine::thesis();
    let mut p = plant(1e-2, 0.0);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let mut previous = p.target();
    let mut changes = Vec::new();
    for k in 0..100 {
        let u = Vector3::new(
            rng.random_range(-5e3..5e3),
            rng.random_range(-5e3..5e3),
            0.0,
        );
        p.step(&m, &u, 1e-2).unwrap();
        if p.target() != previous {
            changes.push(k);
        }
        previous = p.target();
    }
    // Steps 0, 10, 20, … begin a 0.1 s command period at dt = 10 ms.
    assert!(changes.iter().all(|k| k % 10 == 0), "{changes:?}");
    assert_eq!(changes.len(), 10);
}

#[test]
fn a_command_beyond_the_pulse_rate_saturates_with_the_flag_set() {
    let m = Machine::thesis();
    let mut p = plant(1e-2, 0.0);
    // 1e6 pulses in 0.1 s would be 1e7 pulses/s; the card does 2.4e6.
    let u = Vector3::new(1e6, 10.0, -10.0);
    for _ in 0..10 {
        p.step(&m, &u, 1e-2).unwrap();
        assert!(p.saturated());
    }
    let sent = p.emitted()[0];
    assert!((sent - 240_000).abs() <= 1, "{sent}");
    // The rest goes on in the next period, still at the limit.
    p.step(&m, &u, 1e-2).unwrap();
    assert!(p.saturated());
    assert!(p.emitted()[0] > sent);
    // Within the rate: no flag.
    let mut q = plant(1e-2, 0.0);
    q.step(&m, &Vector3::new(2.0e5, 0.0, 0.0), 1e-2).unwrap();
    assert!(!q.saturated());
}

#[test]
fn the_drives_wait_their_delay_then_settle_on_the_target() {
    let m = Machine::thesis();
    let mut p = plant(1e-3, 0.05);
    let u = Vector3::new(1000.0, 1000.0, 1000.0); // 1 mm
    for k in 1..=3000 {
        p.step(&m, &u, 1e-3).unwrap();
        let y = p.lengths()[0] - 0.28;
        if k <= 50 {
            assert_eq!(y, 0.0, "moved at {k} ms, before its 50 ms delay");
        }
    }
    assert!((p.lengths()[0] - 0.281).abs() < 1e-9);
}

#[test]
fn the_machine_file_rig_group_round_trips_and_names_bad_keys() {
    let mut m = Machine::thesis();
    m.rig = Some(params(0.012));
    let text = to_toml(&m);
    assert!(text.contains("[rig]"));
    assert_eq!(from_toml(&text).unwrap(), m);
    for (from, to, key) in [
        (
            "damping = [0.9, 0.9, 0.9]",
            "damping = [0.9, -1.0, 0.9]",
            "rig.damping",
        ),
        (
            "delay = [0.012, 0.012, 0.012]",
            "delay = [0.012, 0.012]",
            "rig.delay",
        ),
        (
            "command_period = 0.1",
            "command_period = 0.0",
            "rig.command_period",
        ),
        ("pulse = 1e-6\n", "", "rig.pulse"),
        ("substep = 0.001", "substep = 0.001\ntypo = 1", "rig.typo"),
    ] {
        assert!(text.contains(from), "{from}");
        let e = from_toml(&text.replace(from, to)).unwrap_err();
        assert_eq!(e.key, key, "{e}");
    }
    // No [rig]: no rig parameters (the thesis machine).
    assert_eq!(from_toml(&to_toml(&Machine::thesis())).unwrap().rig, None);
}

#[test]
fn plant_rig_needs_a_machine_with_a_rig_and_refuses_arx_options() {
    let law = LawKind::OpenLoop;
    let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, law);
    assert!(s.set_option("plant", OptionValue::Text("rig")).is_err());
    s.machine.rig = Some(params(0.0));
    s.set_option("plant", OptionValue::Text("rig")).unwrap();
    assert!(s
        .set_option("plant", OptionValue::Text("hydraulic"))
        .is_err());
    assert!(s
        .set_option("leg_slowdown", OptionValue::Numbers(&[1.0, 2.0, 1.0]))
        .is_err());
    let summary = s.run(&mut NullSink).unwrap();
    assert!(summary.fault.is_none(), "{:?}", summary.fault);
}

/// With a point period the open loop feeds the planned points one period
/// late: the commanded legs lag the reference by that period, whatever the
/// card's own (here fast) period.
#[test]
fn the_point_feed_lags_the_reference_by_one_point_period() {
    use rps3_core::kinematics::leg_lengths;
    use rps3_core::sim::SliceSink;
    use rps3_core::trajectory::Trajectory;
    let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::OpenLoop);
    let mut p = params(0.0);
    p.legs = [RigLeg {
        delay: 0.0,
        frequency: 2000.0,
        damping: 1.0,
    }; 3];
    p.card.command_period = 0.01;
    p.card.point_period = 0.1;
    s.machine.rig = Some(p);
    s.set_option("plant", OptionValue::Text("rig")).unwrap();
    let mut records = vec![rps3_core::sim::CycleRecord::default(); 700];
    let mut sink = SliceSink::new(&mut records);
    s.run(&mut sink).unwrap();
    let traj = ThesisTrajectory::Trajectory2;
    let m = s.machine;
    // At each point time t_j (after the first) the legs are where the
    // reference was at t_j − 0.1 s, to the drive's lag and a few pulses.
    for j in 2..60 {
        let k = j * 10 + 10; // the card has carried the point by the next 0.01 s
        let t = records[k].t;
        let then = leg_lengths(&m, &traj.sample(t - 0.11).q);
        let err = (records[k].lengths_true.as_vector() - then.as_vector()).amax();
        assert!(err < 2e-5, "t = {t}: {err} m");
    }
}
