//! The typed scenario: names parse in one place, options that do not apply
//! are refused, the study's tables build and run, and a scenario run equals
//! the same run wired by hand.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use rps3_core::control::{PositionController, PositionLaw};
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::ThesisModel;
use rps3_core::{Error, Machine};
use rps3_sim::presets;
use rps3_sim::scenario::{DriveKind, LawKind, LawSpec, ModelKind, PlantSpec, Scenario};
use rps3_sim::settings::{self, file, GainSettings, Named, PerAxis, RunSettings};
use rps3_sim::sim::{ArxPlant, IaeAccumulator, SimulationOptions, Simulator};
use rps3_sim::study::Table;
use rps3_sim::trajectory::ThesisTrajectory;

/// The scenario a settings file's text describes on trajectory 2, for `law`.
fn from_toml(law: LawKind, text: &str) -> rps3_core::Result<Scenario<ThesisTrajectory>> {
    let t = ThesisTrajectory::Trajectory2;
    let mut s = file::from_table(text.parse().unwrap()).unwrap();
    s.controller = Some(law);
    s.trajectory = Some(t);
    // The shipped machine file: the thesis machine with its rig's drive chain.
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/../../machines/thesis.toml");
    let rig = rps3_sim::machine_file::read(shipped.as_ref()).unwrap().rig;
    Scenario::from_settings(t, &s, Machine::thesis(), AnyModel::Thesis(ThesisModel), rig)
}

#[test]
fn names_parse_in_one_place_and_round_trip() {
    fn round_trip<T: Named + core::fmt::Debug>() {
        for v in T::ALL {
            assert_eq!(T::from_name(v.name()), Some(*v));
        }
        assert_eq!(T::from_name("no such name"), None);
    }
    round_trip::<LawKind>();
    round_trip::<ThesisTrajectory>();
    round_trip::<DriveKind>();
    round_trip::<ModelKind>();
    round_trip::<rps3_sim::settings::PlantKind>();
    round_trip::<rps3_core::scalar::Precision>();
    round_trip::<rps3_core::control::Precompensation>();
    round_trip::<rps3_core::control::ForceStopTarget>();
    round_trip::<rps3_core::control::ContourDirection>();
    round_trip::<rps3_core::kinematics::JacobianForm>();
    assert_eq!(LawKind::ALL.len(), 12);
    assert_eq!(
        "ccpx".parse::<LawKind>(),
        Err(Error::UnknownName { kind: "controller" })
    );
    // The names are the settings' serde names: the list has every setting once.
    let names = settings::setting_names();
    assert!(names.contains(&"quantization") && names.contains(&"gains"));
    let mut sorted = names.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len());
    assert_eq!(settings::gain_names().len(), 11);
}

#[test]
fn unknown_names_are_refused_with_the_closest_known_one() {
    let e = settings::check_names(settings::NameKind::Setting, ["dt", "quantisation"], &[])
        .unwrap_err();
    assert_eq!((e.name, e.closest), ("quantisation", Some("quantization")));
    assert_eq!(
        e.to_string(),
        "unknown setting 'quantisation' (did you mean 'quantization'?)"
    );
    let e = settings::check_names(settings::NameKind::Gain, ["contour_kpp"], &[]).unwrap_err();
    assert_eq!(e.closest, Some("contour_kp"));
    assert_eq!(
        settings::check_names(settings::NameKind::Setting, ["zzzzzzzz"], &[])
            .unwrap_err()
            .closest,
        None
    );
    // A file refuses them too, and values of the wrong kind or unknown names of values.
    let e = file::from_toml("format = 1\nnoise_sdt = 1e-6").unwrap_err();
    assert!(e.0.contains("'noise_std'"), "{e}");
    let e = file::from_toml("format = 1\nquantization = \"fine\"").unwrap_err();
    assert!(e.0.contains("quantization"), "{e}");
    let e = file::from_toml("format = 1\ncontroller = \"ccpx\"").unwrap_err();
    assert!(e.0.contains("did you mean 'ccpm'"), "{e}");
    let e = file::from_toml("format = 1\n[gains]\nkq = 1").unwrap_err();
    assert!(e.0.contains("unknown gain 'kq'"), "{e}");
    assert!(file::from_toml("quantization = 1e-6").is_err(), "no format");
    assert!(file::from_toml("format = 2").is_err(), "a newer format");
}

#[test]
fn settings_that_do_not_apply_are_refused() {
    for setting in [
        "drive = \"motor\"",
        "max_force = 100.0",
        "contact_force = 10.0",
        "precompensation = \"leg_euler\"",
        "withdraw = 1e-3",
        "feedforward = false",
        "projection = false",
        "jacobian = \"thesis\"",
        "gains = { kv = 1.0 }",
    ] {
        assert!(
            matches!(
                from_toml(LawKind::Ccs, setting),
                Err(Error::NotApplicable { .. })
            ),
            "{setting}"
        );
    }
    // The jacobian acts only with the leg-space precompensation.
    assert!(from_toml(LawKind::Ccpm, "jacobian = \"thesis\"").is_err());
    from_toml(
        LawKind::Ccpm,
        "jacobian = \"thesis\"\nprecompensation = \"leg_euler\"",
    )
    .unwrap();
    assert!(from_toml(LawKind::Ccs, "quantization = -1.0").is_err());
    // Periods must be whole multiples of dt.
    assert!(from_toml(LawKind::Ccs, "read_period = 0.015").is_err());
    assert_eq!(
        from_toml(LawKind::Ccs, "read_period = 0.02")
            .unwrap()
            .sensor
            .read_every,
        2
    );
    for setting in [
        "leg_slowdown = [1.0, 2.0, 1.0]",
        "gains = { ff1 = 1.0 }",
        "projection = false",
    ] {
        assert!(
            matches!(
                from_toml(LawKind::Fc, setting),
                Err(Error::NotApplicable { .. })
            ),
            "{setting}"
        );
    }
    from_toml(LawKind::Fc, "feedforward = false\ndrive = \"motor\"").unwrap();
    from_toml(LawKind::FcCcpm, "projection = false").unwrap();
    // Force laws refuse the exact model (their dynamics are the thesis model's).
    assert!(matches!(
        from_toml(LawKind::Fc, "model = \"exact\""),
        Err(Error::NotApplicable { .. })
    ));
    assert!(from_toml(LawKind::Ccpm, "dt = 1.0").is_err());
    // Scalar gains take one number; hybrid ones one or three.
    assert!(from_toml(LawKind::Ccs, "gains = { kp = [1.0, 2.0, 3.0] }").is_err());
    from_toml(
        LawKind::Hybrid,
        "gains = { kp = [1.0, 2.0, 3.0], md = 2.0 }",
    )
    .unwrap();
    assert!(from_toml(LawKind::Hybrid, "gains = { md = 0.0 }").is_err());
    // A typed scenario whose law is another controller's is refused whole.
    let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccs);
    s.law_kind = LawKind::Fc;
    assert!(s.validate().is_err());
}

#[test]
fn settings_apply_in_one_order_whatever_order_they_are_written_in() {
    // Periods in seconds are counted in the final dt, before or after it.
    let a = from_toml(LawKind::Ccpm, "read_period = 0.02\ndt = 0.002").unwrap();
    let b = from_toml(LawKind::Ccpm, "dt = 0.002\nread_period = 0.02").unwrap();
    assert_eq!(a, b);
    assert_eq!((a.dt, a.sensor.read_every), (0.002, 10));
    // The ARX legs keep their slowdown whether the plant is named before or after.
    let slow = from_toml(
        LawKind::Ccpm,
        "leg_slowdown = [1.0, 2.0, 1.0]\nplant = \"arx\"",
    )
    .unwrap();
    assert_eq!(
        slow,
        from_toml(
            LawKind::Ccpm,
            "plant = \"arx\"\nleg_slowdown = [1.0, 2.0, 1.0]"
        )
        .unwrap()
    );
    let tf = rps3_sim::actuator::LegTransferFunction::thesis();
    assert!(
        matches!(slow.plant, PlantSpec::Arx { legs } if legs[1] == tf.slowed(2.0) && legs[0] == tf)
    );
    // The rig plant takes the description's rig, and its default clamp, at build time.
    let rig = from_toml(LawKind::Ccpm, "plant = \"rig\"").unwrap();
    assert!(matches!(rig.plant, PlantSpec::Rig { .. }));
    assert_eq!(rig.command_limit(), rps3_sim::scenario::RIG_MAX_COMMAND);
    assert!(from_toml(LawKind::Ccpm, "plant = \"rig\"\nleg_slowdown = 2.0").is_err());
    // max_force is the force laws' limit, max_command the position laws'.
    assert_eq!(
        from_toml(LawKind::Fc, "max_force = 100.0")
            .unwrap()
            .command_limit(),
        100.0
    );
    assert!(from_toml(LawKind::Fc, "max_command = 100.0").is_err());
}

#[test]
fn a_user_trajectory_needs_gains_or_a_named_preset() {
    use rps3_sim::trajectory::{OwnedTrajectory, Trajectory};
    let path = ThesisTrajectory::Trajectory2;
    let user = || {
        let t: Vec<f64> = (0..=700).map(|i| i as f64 * 0.01).collect();
        let s: Vec<_> = t.iter().map(|t| path.sample(*t)).collect();
        OwnedTrajectory::samples(
            t.clone(),
            s.iter().map(|s| s.q).collect(),
            s.iter().map(|s| s.qd).collect(),
            s.iter().map(|s| s.qdd).collect(),
        )
        .unwrap()
    };
    let base = RunSettings {
        controller: Some(LawKind::Ccpm),
        ..RunSettings::NONE
    };
    let build = |s: &RunSettings| {
        Scenario::from_settings(
            user(),
            s,
            Machine::thesis(),
            AnyModel::Thesis(ThesisModel),
            None,
        )
    };
    let e = build(&base).unwrap_err();
    assert!(
        e.to_string().contains("gains=") && e.to_string().contains("preset="),
        "{e}"
    );
    let preset = build(&RunSettings {
        preset: Some(path),
        ..base
    })
    .unwrap();
    assert_eq!(preset.preset, Some(path));
    assert_eq!(
        preset.law,
        Scenario::thesis_run(path, LawKind::Ccpm).law,
        "the named preset is the thesis table's"
    );
    // Gains given without a preset are the whole gains: the rest are zero.
    let given = build(&RunSettings {
        gains: Some(GainSettings {
            kp: Some(PerAxis::All(3.0)),
            ..GainSettings::NONE
        }),
        ..base
    })
    .unwrap();
    assert_eq!(given.preset, None);
    let g = given.gain_settings();
    assert_eq!(
        (g.kp, g.ki, g.precomp_kp),
        (
            Some(PerAxis::All(3.0)),
            Some(PerAxis::All(0.0)),
            Some(PerAxis::All(0.0))
        )
    );
}

#[test]
fn one_scenario_from_rust_a_file_and_assignments_runs_bit_identically() {
    use rps3_sim::sim::{CycleRecord, Sink};
    struct All(Vec<CycleRecord>);
    impl Sink for All {
        fn record(&mut self, r: &CycleRecord) -> bool {
            self.0.push(*r);
            true
        }
    }
    let run = |s: &Scenario<ThesisTrajectory>| {
        let mut all = All(Vec::new());
        s.run(&mut all).unwrap();
        all.0
    };
    // Typed, in Rust.
    let mut typed = Scenario::thesis_run(ThesisTrajectory::Trajectory4, LawKind::Ccpm);
    typed.set_dt(0.005).unwrap();
    typed.sensor.resolution = Some(1e-6);
    typed.sensor.noise_std = 2e-7;
    typed.sensor.seed = 3;
    typed.actuation.delay = 1;
    if let LawSpec::Position { gains, .. } = &mut typed.law {
        gains.contour.kp = 900.0;
    }
    // A scenario file.
    let text = "format = 1\ntrajectory = \"trajectory4\"\ncontroller = \"ccpm\"\ndt = 0.005\n\
                quantization = 1e-6\nnoise_std = 2e-7\nseed = 3\ndelay = 1\n[gains]\ncontour_kp = 900.0\n";
    let from_file = file::from_toml(text).unwrap();
    // Command-line assignments, in another order.
    let from_set = file::from_assignments([
        "gains.contour_kp=900",
        "delay=1",
        "seed=3",
        "controller=ccpm",
        "noise_std=2e-7",
        "trajectory=trajectory4",
        "quantization=1e-6",
        "dt=0.005",
    ])
    .unwrap();
    assert_eq!(
        from_set,
        RunSettings {
            format: None,
            ..from_file
        }
    );
    // The file written back reads back the same.
    assert_eq!(
        file::from_toml(&file::to_toml(&from_set).unwrap()).unwrap(),
        from_file
    );
    let build = |s: &RunSettings| {
        Scenario::from_settings(
            ThesisTrajectory::Trajectory4,
            s,
            Machine::thesis(),
            AnyModel::Thesis(ThesisModel),
            None,
        )
        .unwrap()
    };
    let reference = run(&typed);
    assert!(reference.len() > 1000);
    for s in [&from_file, &from_set] {
        let built = build(s);
        assert_eq!(built, typed);
        assert!(run(&built) == reference, "bit-identical records");
    }
}

#[test]
fn a_scenario_run_equals_the_same_run_wired_by_hand() {
    let traj = ThesisTrajectory::Trajectory4;
    let scenario = Scenario::thesis_run(traj, LawKind::Ccpm);
    let mut a = IaeAccumulator::new();
    scenario.run(&mut a).unwrap();
    let m = Machine::thesis();
    let c = PositionController::new(
        ThesisModel,
        presets::position_config(
            PositionLaw::Ccpm,
            presets::position_preset(traj, PositionLaw::Ccpm),
        ),
    )
    .unwrap();
    let mut sim = Simulator::new(
        &m,
        ThesisModel,
        c,
        ArxPlant::thesis(0.01).unwrap(),
        traj,
        SimulationOptions {
            path_metrics: true,
            ..Default::default()
        },
    )
    .unwrap();
    // Without the path metric's cells: the same minima, searched afresh each
    // cycle (equal to the search's tolerance, not bit for bit).
    let mut fresh = sim;
    let mut c = IaeAccumulator::new();
    fresh.run(&mut c);
    let cells = rps3_sim::scenario::path_cells(&traj);
    sim.set_path_index(rps3_sim::trajectory::PathIndex::new(
        &cells,
        rps3_sim::scenario::PATH_CELL_WIDTH,
    ));
    let mut b = IaeAccumulator::new();
    sim.run(&mut b);
    assert_eq!(a.summary(), b.summary());
    let (a, c) = (a.summary(), c.summary());
    assert_eq!(a.iae.tracking_ab, c.iae.tracking_ab);
    for (x, y) in [
        (a.iae.path_distance_ab, c.iae.path_distance_ab),
        (a.iae.path_distance_z, c.iae.path_distance_z),
        (a.max.path_distance_ab, c.max.path_distance_ab),
    ] {
        assert!((x - y).abs() <= 1e-12, "{x} vs {y}");
    }
}

#[test]
fn every_table_of_the_study_builds_and_runs_without_fault() {
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/../../machines/thesis.toml");
    let shipped = rps3_sim::machine_file::read(shipped.as_ref()).unwrap();
    for table in Table::ALL {
        for &law in table.laws() {
            let s = table
                .scenario_on(law, shipped.machine, shipped.rig)
                .unwrap();
            let mut acc = IaeAccumulator::new();
            let summary = s.run(&mut acc).unwrap();
            if (table, law) == (Table::T3_8, LawKind::FcCcpmThesis) {
                // The thesis's FC+CCPM reading (no feed-forward, no
                // projection): its precompensation drifts until leg 3 leaves
                // the stroke late in the run — the latch catches it.
                let fault = summary.fault.expect("leaves the stroke");
                assert!(
                    matches!(fault.error, Error::StrokeLimit { .. }),
                    "{fault:?}"
                );
                assert!(summary.cycles > 500, "{fault:?}");
                continue;
            }
            if (table, law) == (Table::T4_6, LawKind::Pid) {
                // Table 4.4's PID on the rig model rings until a leg leaves
                // its stroke (what the report's 4.6 shows).
                assert!(summary.fault.is_some());
                continue;
            }
            assert!(summary.fault.is_none(), "{} {}", table.key(), law.name());
            assert!(summary.cycles > 100);
        }
    }
    assert_eq!(Table::from_key("3.8-ideal"), Some(Table::T3_8Ideal));
    // Chapter 4 runs on the rig model, with the rig's optical scale ...
    assert!(
        Table::T4_8.scenario(LawKind::Ccpm).is_err(),
        "needs a drive chain"
    );
    let s = Table::T4_8
        .scenario_on(LawKind::Ccpm, shipped.machine, shipped.rig)
        .unwrap();
    assert!(matches!(s.plant, rps3_sim::scenario::PlantSpec::Rig { .. }));
    assert_eq!((s.sensor.resolution, s.sensor.read_every), (Some(1e-6), 1));
    // ... and so the contour thresholds of a 1 µm scale, not the ideal floor.
    assert!(s.contour_options().min_speed_orientation > 1e-3);
}

#[test]
fn the_geometric_contour_error_is_the_distance_to_the_path() {
    use rps3_sim::sim::{CycleRecord, Sink};
    struct Worst(f64, usize);
    impl Sink for Worst {
        fn record(&mut self, r: &CycleRecord) -> bool {
            // Ideal sensor: the controller's estimate is the true pose, so its
            // geometric contour error is the true path error.
            self.0 = self.0.max((r.contour_error - r.path_error).amax());
            self.1 += 1;
            true
        }
    }
    for law in [LawKind::Ccs, LawKind::Ccpm] {
        let mut s = Scenario::thesis_run(ThesisTrajectory::Corner, law);
        s.contour_direction = rps3_core::control::ContourDirection::Geometric;
        let mut w = Worst(0.0, 0);
        let summary = s.run(&mut w).unwrap();
        assert!(summary.fault.is_none());
        assert!(w.1 > 600 && w.0 < 1e-9, "{law:?}: {}", w.0);
    }
}

#[test]
fn the_shipped_example_scenario_file_reads_and_runs() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios/ccpm_optical_scale.toml"
    );
    let settings = file::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    let t = settings.trajectory.unwrap();
    let s = Scenario::from_settings(
        t,
        &settings,
        Machine::thesis(),
        AnyModel::Thesis(ThesisModel),
        None,
    )
    .unwrap();
    assert_eq!(
        (s.law_kind, s.dt, s.actuation.delay),
        (LawKind::Ccpm, 0.001, 1)
    );
    assert!(s.tell_delay);
    let mut iae = IaeAccumulator::new();
    assert!(s.run(&mut iae).unwrap().fault.is_none());
}

/// Independent legs can reach lengths no platform takes: the true pose of
/// those cycles is marked not valid (and stays finite), the cycles around
/// them valid.
#[test]
fn a_true_pose_no_platform_can_take_is_marked_not_valid() {
    use nalgebra::Vector3;
    use rps3_core::kinematics::{LegLengths, Pose};
    use rps3_sim::sim::{CycleRecord, Plant, Sink};
    struct Broken {
        arx: ArxPlant,
        cycle: u32,
    }
    impl Plant for Broken {
        fn reset(&mut self, m: &Machine, start: &Pose, lengths: &LegLengths) {
            self.arx.reset(m, start, lengths);
        }
        fn lengths(&self) -> LegLengths {
            let l = self.arx.lengths().to_vector();
            if (100..150).contains(&self.cycle) {
                // Leg 3 half a metre longer than any platform lets it be.
                LegLengths::from_vector(l + Vector3::new(0.0, 0.0, 0.5))
            } else {
                LegLengths::from_vector(l)
            }
        }
        fn step(&mut self, m: &Machine, command: &Vector3<f64>, dt: f64) -> rps3_core::Result<()> {
            self.cycle += 1;
            self.arx.step(m, command, dt)
        }
        fn drive_command(&self, command: &Vector3<f64>) -> Vector3<f64> {
            self.arx.drive_command(command)
        }
    }
    struct All(Vec<CycleRecord>);
    impl Sink for All {
        fn record(&mut self, r: &CycleRecord) -> bool {
            self.0.push(*r);
            true
        }
    }
    let traj = ThesisTrajectory::Trajectory2;
    let m = Machine::thesis();
    let c = PositionController::new(
        ThesisModel,
        presets::position_config(
            PositionLaw::Ccs,
            presets::position_preset(traj, PositionLaw::Ccs),
        ),
    )
    .unwrap();
    let plant = Broken {
        arx: ArxPlant::thesis(0.01).unwrap(),
        cycle: 0,
    };
    let options = SimulationOptions {
        path_metrics: true,
        after_fault: 1.0,
        ..Default::default()
    };
    let mut sim = Simulator::new(&m, ThesisModel, c, plant, traj, options).unwrap();
    let mut all = All(Vec::new());
    let summary = sim.run(&mut all);
    assert!(summary.fault.is_some(), "the controller sees it too");
    let r = &all.0;
    assert!(r.len() > 160, "{} records", r.len());
    let valid: Vec<bool> = r.iter().map(|x| x.pose_true_valid).collect();
    assert!(valid[..100].iter().all(|v| *v));
    assert!(valid[100..150].iter().all(|v| !*v));
    assert!(valid[150..].iter().all(|v| *v));
    assert!(r
        .iter()
        .all(|x| x.pose_true.to_vector().iter().all(|c| c.is_finite())
            && x.path_distance_ab.is_finite()));
}

/// `path_metrics = false` skips the truth metric and nothing else: the
/// control records are bit-identical, the true pose is marked not computed.
#[test]
fn path_metrics_off_changes_nothing_but_the_truth_metric() {
    use rps3_sim::sim::{CycleRecord, Sink};
    struct All(Vec<CycleRecord>);
    impl Sink for All {
        fn record(&mut self, r: &CycleRecord) -> bool {
            self.0.push(*r);
            true
        }
    }
    let on = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
    let off = from_toml(LawKind::Ccpm, "path_metrics = false").unwrap();
    assert_eq!(
        Scenario {
            path_metrics: true,
            ..off.clone()
        },
        on
    );
    let (mut a, mut b) = (All(Vec::new()), All(Vec::new()));
    on.run(&mut a).unwrap();
    off.run(&mut b).unwrap();
    assert_eq!(a.0.len(), b.0.len());
    for (x, y) in a.0.iter().zip(&b.0) {
        assert!(x.pose_true_valid && !y.pose_true_valid);
        assert_eq!((y.path_distance_z, y.path_distance_ab), (0.0, 0.0));
        let strip = |r: &CycleRecord| CycleRecord {
            pose_true: Default::default(),
            pose_true_valid: false,
            path_distance_z: 0.0,
            path_distance_ab: 0.0,
            path_error: Default::default(),
            ..*r
        };
        assert_eq!(strip(x), strip(y));
    }
}

/// Leg offsets live at the drive boundary: the simulated drives read the
/// lengths less the offsets, the controller adds them back, so a run on a
/// machine with offsets (controller and legs agreeing on them) is the run
/// without, while every recorded reading differs from its true length by
/// the offset.
#[test]
fn leg_offsets_are_taken_off_the_readings_and_added_back_once() {
    struct Readings(
        Vec<(
            rps3_core::kinematics::LegLengths,
            rps3_core::kinematics::LegLengths,
        )>,
    );
    impl rps3_sim::sim::Sink for Readings {
        fn record(&mut self, r: &rps3_sim::sim::CycleRecord) -> bool {
            self.0.push((r.lengths, r.lengths_true));
            true
        }
    }
    for law in [LawKind::Ccpm, LawKind::Ccs] {
        let plain = Scenario::thesis_run(ThesisTrajectory::Trajectory2, law);
        let mut offset = plain.clone();
        offset.machine.leg_offset = [1e-3, -2e-3, 5e-4];
        let (mut a, mut b) = (IaeAccumulator::new(), IaeAccumulator::new());
        plain.run(&mut a).unwrap();
        offset.run(&mut b).unwrap();
        let (a, b) = (a.summary(), b.summary());
        assert_eq!(a.samples, b.samples);
        for (x, y) in [
            (a.iae.path_distance_ab, b.iae.path_distance_ab),
            (a.iae.path_distance_z, b.iae.path_distance_z),
            (a.iae.contour_ab, b.iae.contour_ab),
            (a.iae.leg_position, b.iae.leg_position),
        ] {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1e-9),
                "{law:?}: {x} vs {y}"
            );
        }
        let mut rec = Readings(Vec::new());
        offset.run(&mut rec).unwrap();
        for (reading, length) in rec.0 {
            for i in 0..3 {
                let d = length[i] - reading[i] - offset.machine.leg_offset[i];
                assert!(d.abs() < 1e-15, "{law:?} leg {i}: {d:e}");
            }
        }
    }
}
