//! The typed scenario: names parse in one place, options that do not apply
//! are refused, the study's tables build and run, and a scenario run equals
//! the same run wired by hand.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use rps3_core::control::{PositionController, PositionLaw};
use rps3_core::kinematics::ThesisModel;
use rps3_core::{Error, Machine};
use rps3_sim::presets;
use rps3_sim::scenario::{DriveKind, LawKind, ModelKind, OptionValue, Scenario};
use rps3_sim::sim::{ArxPlant, IaeAccumulator, SimulationOptions, Simulator};
use rps3_sim::study::Table;
use rps3_sim::trajectory::ThesisTrajectory;

#[test]
fn names_parse_in_one_place_and_round_trip() {
    for law in LawKind::ALL {
        assert_eq!(law.name().parse::<LawKind>().unwrap(), law);
    }
    for t in ThesisTrajectory::ALL {
        assert_eq!(t.name().parse::<ThesisTrajectory>().unwrap(), t);
    }
    assert_eq!("motor".parse::<DriveKind>().unwrap(), DriveKind::Motor);
    assert_eq!("exact".parse::<ModelKind>().unwrap(), ModelKind::Exact);
    assert_eq!(
        "ccpx".parse::<LawKind>(),
        Err(Error::UnknownName { kind: "controller" })
    );
}

#[test]
fn options_that_do_not_apply_are_refused() {
    let mut ccs = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccs);
    for (key, value) in [
        ("drive", OptionValue::Text("motor")),
        ("max_force", OptionValue::Number(100.0)),
        ("contact_force", OptionValue::Number(10.0)),
        ("precompensation", OptionValue::Text("leg_euler")),
        ("withdraw", OptionValue::Number(1e-3)),
        ("feedforward", OptionValue::Flag(false)),
        ("projection", OptionValue::Flag(false)),
    ] {
        assert!(
            matches!(ccs.set_option(key, value), Err(Error::NotApplicable { .. })),
            "{key}"
        );
    }
    assert_eq!(
        ccs.set_option("bogus", 1.0.into()),
        Err(Error::UnknownOption)
    );
    assert!(matches!(
        ccs.set_option("quantization", "fine".into()),
        Err(Error::WrongValue { .. })
    ));
    assert!(ccs.set_option("quantization", (-1.0).into()).is_err());
    // Periods must be whole multiples of dt.
    assert!(ccs.set_option("read_period", 0.015.into()).is_err());
    ccs.set_option("read_period", 0.02.into()).unwrap();
    assert_eq!(ccs.sensor.read_every, 2);
    let mut fc = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Fc);
    assert!(matches!(
        fc.set_option("leg_slowdown", OptionValue::Numbers(&[1.0, 2.0, 1.0])),
        Err(Error::NotApplicable { .. })
    ));
    assert!(matches!(
        fc.set_gain("ff1", 1.0.into()),
        Err(Error::UnknownOption)
    ));
    // Projection is a CCPM switch; feed-forward a computed-torque one.
    assert!(matches!(
        fc.set_option("projection", OptionValue::Flag(false)),
        Err(Error::NotApplicable { .. })
    ));
    fc.set_option("feedforward", OptionValue::Flag(false))
        .unwrap();
    let mut fc_ccpm = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::FcCcpm);
    fc_ccpm
        .set_option("projection", OptionValue::Flag(false))
        .unwrap();
    fc.set_option("drive", "motor".into()).unwrap();
    // Force laws refuse the exact model (their dynamics are the thesis model's).
    fc.set_option("model", "exact".into()).unwrap();
    assert!(matches!(fc.validate(), Err(Error::NotApplicable { .. })));
    let mut dt = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
    assert!(dt.set_dt(1.0).is_err());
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
    let mut b = IaeAccumulator::new();
    sim.run(&mut b);
    assert_eq!(a.summary(), b.summary());
}

#[test]
fn every_table_of_the_study_builds_and_runs_without_fault() {
    for table in Table::ALL {
        for &law in table.laws() {
            let s = table.scenario(law).unwrap();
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
            assert!(summary.fault.is_none(), "{} {}", table.key(), law.name());
            assert!(summary.cycles > 100);
        }
    }
    assert_eq!(Table::from_key("3.8-ideal"), Some(Table::T3_8Ideal));
    // Chapter 4 runs carry the rig-like options.
    let s = Table::T4_8.scenario(LawKind::Ccpm).unwrap();
    assert_eq!(s.sensor.resolution, Some(1e-6));
    assert_eq!(s.actuation.delay, 1);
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
        s.set_option("contour_direction", "geometric".into())
            .unwrap();
        let mut w = Worst(0.0, 0);
        let summary = s.run(&mut w).unwrap();
        assert!(summary.fault.is_none());
        assert!(w.1 > 600 && w.0 < 1e-9, "{law:?}: {}", w.0);
    }
}
