//! The rig plant's mechanics (not its agreement with the thesis, which is the
//! report's job): whole pulses, the card's rate limit and command period,
//! the saturation flag, the drives' delay and unity gain, and the machine
//! file's `[rig]` group refusing bad values by key.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::Machine;
use rps3_sim::actuator::{RigCard, RigLeg, RigParameters};
use rps3_sim::machine_file::{from_toml, to_toml, MachineDescription};
use rps3_sim::scenario::{LawKind, Scenario};
use rps3_sim::settings::{GainSettings, PerAxis, PlantKind, RunSettings};
use rps3_sim::sim::{NullSink, Plant, RigPlant};
use rps3_sim::trajectory::ThesisTrajectory;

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
    // Commands are leg targets in m; the card takes them in 1 µm pulses.
    let u = Vector3::new(12345.6, -700.2, 3.0) * 1e-6;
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
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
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
    let u = Vector3::new(1e6, 10.0, -10.0) * 1e-6;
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
    q.step(&m, &Vector3::new(0.2, 0.0, 0.0), 1e-2).unwrap();
    assert!(!q.saturated());
}

#[test]
fn the_drives_wait_their_delay_then_settle_on_the_target() {
    let m = Machine::thesis();
    let mut p = plant(1e-3, 0.05);
    let u = Vector3::new(1e-3, 1e-3, 1e-3); // 1 mm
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
    let m = MachineDescription {
        machine: Machine::thesis(),
        rig: Some(params(0.012)),
        velocity_drive: None,
    };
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
    assert_eq!(
        from_toml(&to_toml(&Machine::thesis().into())).unwrap().rig,
        None
    );
}

/// `law` on trajectory 2 with `plant = "rig"` (the given settings over it)
/// on the thesis machine with the drive chain `rig`.
fn on_rig(
    law: LawKind,
    settings: RunSettings,
    rig: Option<RigParameters>,
) -> rps3_core::Result<Scenario<ThesisTrajectory>> {
    let t = ThesisTrajectory::Trajectory2;
    let s = RunSettings {
        controller: Some(law),
        trajectory: Some(t),
        plant: Some(PlantKind::Rig),
        ..RunSettings::NONE
    }
    .merged(&settings);
    Scenario::from_settings(
        t,
        &s,
        Machine::thesis(),
        rps3_core::kinematics::exact::AnyModel::Thesis(rps3_core::kinematics::ThesisModel),
        rig,
    )
}

#[test]
fn plant_rig_needs_a_machine_with_a_rig_and_refuses_arx_options() {
    let law = LawKind::OpenLoop;
    assert!(on_rig(law, RunSettings::NONE, None).is_err());
    let s = on_rig(law, RunSettings::NONE, Some(params(0.0))).unwrap();
    assert!(rps3_sim::settings::file::from_assignments(["plant=hydraulic"]).is_err());
    let slow = RunSettings {
        leg_slowdown: Some(PerAxis::Each([1.0, 2.0, 1.0])),
        ..RunSettings::NONE
    };
    assert!(on_rig(law, slow, Some(params(0.0))).is_err());
    let summary = s.run(&mut NullSink).unwrap();
    assert!(summary.fault.is_none(), "{:?}", summary.fault);
}

/// With a point period the open loop feeds the planned points one period
/// late: the legs lag the reference by that period, whatever the card's own
/// (here fast) command period — the card moves to each point itself, so the
/// law's command runs one command period ahead of the feed.
#[test]
fn the_point_feed_lags_the_reference_by_one_point_period() {
    use rps3_core::kinematics::leg_lengths;
    use rps3_sim::sim::SliceSink;
    use rps3_sim::trajectory::Trajectory;
    let mut p = params(0.0);
    p.legs = [RigLeg {
        delay: 0.0,
        frequency: 2000.0,
        damping: 1.0,
    }; 3];
    p.card.command_period = 0.01;
    p.card.point_period = 0.1;
    let s = on_rig(LawKind::OpenLoop, RunSettings::NONE, Some(p)).unwrap();
    let mut records = vec![rps3_sim::sim::CycleRecord::default(); 700];
    let mut sink = SliceSink::new(&mut records);
    s.run(&mut sink).unwrap();
    let traj = ThesisTrajectory::Trajectory2;
    let m = s.machine;
    // At each point time t_j (after the first) the legs are where the
    // reference was at t_j − 0.1 s (linear interpolation is exact there), to
    // the drive's ~1 ms lag (legs move up to ~18 mm/s here, so a 10 ms
    // error in the lag shows as ~0.18 mm).
    let gap = |lag: f64| {
        (2..69)
            .map(|j| {
                let r = &records[j * 10];
                let then = leg_lengths(&m, &traj.sample(r.t - lag).q);
                (r.lengths_true.as_vector() - then.as_vector()).amax()
            })
            .fold(0.0_f64, f64::max)
    };
    let worst = gap(0.1);
    let (early, late) = (gap(0.09), gap(0.11));
    assert!(
        worst < 0.1 * early.min(late),
        "{worst} vs {early}, {late} m"
    );
}

/// CCPM on the rig: by default the card gets the planned trajectory and the
/// control signal only, so with the position PID and the contour PI at zero
/// the precompensation has no way to the legs and the run is the open loop's;
/// `feed_precompensation` sends the precompensated target to the card as well.
#[test]
fn ccpm_precompensation_reaches_the_card_only_through_the_pid_unless_fed() {
    let run = |law: LawKind, fed: Option<bool>| {
        let zero = Some(PerAxis::All(0.0));
        let settings = RunSettings {
            gains: (law == LawKind::Ccpm).then_some(GainSettings {
                kp: zero,
                ki: zero,
                kd: zero,
                contour_kp: zero,
                contour_ki: zero,
                ..GainSettings::NONE
            }),
            feed_precompensation: fed,
            ..RunSettings::NONE
        };
        let s = on_rig(law, settings, Some(params(0.0))).unwrap();
        let mut records = vec![rps3_sim::sim::CycleRecord::default(); 701];
        let mut sink = rps3_sim::sim::SliceSink::new(&mut records);
        s.run(&mut sink).unwrap();
        records
    };
    let open = run(LawKind::OpenLoop, None);
    let through_pid = run(LawKind::Ccpm, None);
    let fed = run(LawKind::Ccpm, Some(true));
    let gap = |a: &[rps3_sim::sim::CycleRecord], b: &[rps3_sim::sim::CycleRecord]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x.lengths_true.as_vector() - y.lengths_true.as_vector()).amax())
            .fold(0.0_f64, f64::max)
    };
    assert!(gap(&open, &through_pid) < 1e-12);
    // Fed, the precompensation moves the legs (K_v = 25/s on trajectory 2).
    assert!(gap(&open, &fed) > 1e-5, "{}", gap(&open, &fed));
    // Refused where it means nothing.
    let fed = RunSettings {
        feed_precompensation: Some(true),
        ..RunSettings::NONE
    };
    assert!(on_rig(LawKind::Ccs, fed, Some(params(0.0))).is_err());
    let arx = RunSettings {
        plant: Some(PlantKind::Arx),
        ..fed
    };
    assert!(
        on_rig(LawKind::Ccpm, arx, Some(params(0.0))).is_err(),
        "ARX plant: not applicable"
    );
}
