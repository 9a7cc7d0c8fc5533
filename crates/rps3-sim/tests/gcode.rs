//! G-code in: the interpreter's modal state and errors, the planner's
//! durations and limits, and the writer's round trip.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use rps3_core::kinematics::{KinematicModel, Pose, ThesisModel};
use rps3_core::Machine;
use rps3_sim::gcode::{interpret, GcodeErrorKind, GcodeMove, MoveKind, PathMode, ProgramStart};
use rps3_sim::trajectory::{
    to_gcode, PlanOptions, PlannedTrajectory, ThesisTrajectory, Trajectory,
};

const DEG: f64 = core::f64::consts::PI / 180.0;

fn start() -> ProgramStart {
    ProgramStart {
        pose: Pose::new(0.27, 0.0, 0.0),
        path: PathMode::ExactStop,
    }
}

fn moves(src: &str) -> Vec<GcodeMove> {
    let mut v = Vec::new();
    interpret(src, &start(), |m| {
        v.push(*m);
        Ok(())
    })
    .unwrap();
    v
}

fn feed_duration(m: &GcodeMove) -> f64 {
    match m.kind {
        MoveKind::Feed { duration } => duration,
        other => panic!("{other:?}"),
    }
}

#[test]
fn feeds_follow_linuxcnc() {
    // G94 mm: 10 mm of z at 120 mm/min = 5 s, A coordinated with it.
    let m = moves("G21 G90 G94 G1 Z280 A5 F120\n");
    assert!((feed_duration(&m[0]) - 5.0).abs() < 1e-12);
    assert!((m[0].end.alpha() - 5.0 * DEG).abs() < 1e-15);
    // A pure A/B move: F in degrees per minute along √(ΔA² + ΔB²) = 5°.
    let m = moves("G1 A3 B4 F60\n");
    assert!((feed_duration(&m[0]) - 5.0).abs() < 1e-12);
    // Inch and incremental: 0.1 in = 2.54 mm at 1 in/min = 6 s.
    let m = moves("G20 G91 G1 Z0.1 F1\nZ0.1\n");
    assert!((feed_duration(&m[0]) - 6.0).abs() < 1e-12);
    assert!((m[1].end.z() - (0.27 + 2.0 * 2.54e-3)).abs() < 1e-15);
    // G93: each G1 takes 1/F minutes, whatever its length.
    let m = moves("G93 G1 Z275 F30\nG1 A10 F6\n");
    assert!((feed_duration(&m[0]) - 2.0).abs() < 1e-12);
    assert!((feed_duration(&m[1]) - 10.0).abs() < 1e-12);
    // Dwell, rapid, path modes, and M2 ends the program.
    let m = moves("N10 G0 Z275 (rapid)\nG4 P0.5 ; wait\nG64 P0.02 G1 A1 F10\nM2\nG1 A50\n");
    assert_eq!(m.len(), 3);
    assert_eq!(m[0].kind, MoveKind::Rapid);
    assert_eq!(m[1].kind, MoveKind::Dwell { seconds: 0.5 });
    assert_eq!(m[2].path, PathMode::Blend(0.02e-3));
    assert_eq!((m[1].line, m[2].line), (2, 3));
}

fn error(src: &str) -> (u32, u32, GcodeErrorKind) {
    let mut reached = 0;
    let e = interpret(src, &start(), |_| {
        reached += 1;
        Ok(())
    })
    .unwrap_err();
    (e.line, e.column, e.kind)
}

#[test]
fn bad_programs_name_line_and_column() {
    assert_eq!(
        error("G1 Z280 F100\nG1 X5\n"),
        (2, 4, GcodeErrorKind::UnsupportedWord { letter: 'X' })
    );
    assert_eq!(
        error("G2 Z1 A1\n"),
        (
            1,
            1,
            GcodeErrorKind::UnsupportedCode {
                letter: 'G',
                number: 20
            }
        )
    );
    assert_eq!(
        error("G93\nG1 Z275\n").2,
        GcodeErrorKind::MissingInverseTimeFeed
    );
    assert_eq!(error("G1 Z275\n").2, GcodeErrorKind::MissingFeed);
    assert_eq!(error("Z275\n").2, GcodeErrorKind::NoMotionMode);
    assert_eq!(error("G0 G1 Z275\n").2, GcodeErrorKind::ModalConflict);
    assert_eq!(
        error("G1 Z275 Z276 F1\n").2,
        GcodeErrorKind::RepeatedWord { letter: 'Z' }
    );
    assert!(matches!(
        error("G1 Z#1 F1\n").2,
        GcodeErrorKind::BadNumber | GcodeErrorKind::Syntax { .. }
    ));
    assert_eq!(error("G1.23 Z1\n").2, GcodeErrorKind::BadNumber);
    assert_eq!(error("G1 Z275 F0\n").2, GcodeErrorKind::NonPositiveFeed);
    assert_eq!(error("G4\n").2, GcodeErrorKind::BadDwell);
    assert_eq!(
        error("M3\n").2,
        GcodeErrorKind::UnsupportedCode {
            letter: 'M',
            number: 30
        }
    );
    assert_eq!(error("").2, GcodeErrorKind::EmptyProgram);
    assert_eq!(
        error("(only a comment)\n%\n").2,
        GcodeErrorKind::EmptyProgram
    );
    // Columns count characters, not bytes.
    assert_eq!(error("(αβ) G1 Y1\n").1, 9);
    // Nothing after the error reaches the sink.
    let mut seen = 0;
    let _ = interpret("G1 Z275 F60\nG1 X1\nG1 Z276\n", &start(), |_| {
        seen += 1;
        Ok(())
    });
    assert_eq!(seen, 1);
}

#[test]
fn refusals_linuxcnc_raises_name_line_and_column() {
    // Under G93 every G1 needs its own F: the second line's G1 has none (an
    // earlier F does not carry over), nor does a modal G1's axis-only line.
    assert_eq!(
        error("G21 G90 G93 G1 Z275 F30\nG1 A5\n"),
        (2, 1, GcodeErrorKind::MissingInverseTimeFeed)
    );
    assert_eq!(
        error("G93 G1 Z275 F30\nA5\n"),
        (2, 1, GcodeErrorKind::MissingInverseTimeFeed)
    );
    // Back under G94 the modal feed serves again.
    assert_eq!(moves("G93 G1 Z275 F30\nG94 G1 A5 F60\nA6\n").len(), 3);
    // A P no code of its line uses, and a Q without G64, at their columns.
    assert_eq!(
        error("G1 Z275 F300 P5\n"),
        (1, 14, GcodeErrorKind::UnusedWord { letter: 'P' })
    );
    assert_eq!(
        error("G1 Z275 F300\nG0 A1 Q0.1\n"),
        (2, 7, GcodeErrorKind::UnusedWord { letter: 'Q' })
    );
    assert_eq!(
        error("G4 P1 Q1\n"),
        (1, 7, GcodeErrorKind::UnusedWord { letter: 'Q' })
    );
    // The codes that use them take them; negative tolerances are refused.
    assert_eq!(moves("G4 P0.5\nG64 P0.01 Q0.005 G1 Z271 F60\n").len(), 2);
    assert_eq!(error("G64 P0.01 Q-1\n").2, GcodeErrorKind::BadTolerance);
    let e = interpret("G1 Z275 F300 P5\n", &start(), |_| Ok(())).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 1, column 14: P word with no G4 or G64 on its line to use it"
    );
}

#[test]
fn g64_q_merges_collinear_z_moves_as_linuxcncs_naive_cam() {
    let z = |m: &GcodeMove| m.end.z();
    // Three z moves in one direction at one feed become one move to the
    // last end, at the same feed (3 mm at 60 mm/min: 3 s); the A move after
    // them is its own.
    let m = moves("G21 G94 G64 P0.01 Q0.01\nG1 Z271 F60\nG1 Z272\nG1 Z273\nG1 A1\n");
    assert_eq!(m.len(), 2);
    assert!((z(&m[0]) - 0.273).abs() < 1e-15);
    assert!((feed_duration(&m[0]) - 3.0).abs() < 1e-12);
    assert_eq!(m[0].line, 4); // reported at the chain's last block, as LinuxCNC
                              // G64 P alone: P is the tolerance for both (LinuxCNC's convert_control_mode).
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nZ272\nZ273\n").len(), 1);
    // Nothing merges under G61, with G64 alone, or without a tolerance.
    for head in ["G61", "G64", "G64 P0 Q0"] {
        assert_eq!(
            moves(&format!("{head}\nG1 Z271 F60\nZ272\nZ273\n")).len(),
            3,
            "{head}"
        );
    }
    // A point coming back within Q of the merged segment joins it; one
    // coming back further ends the chain.
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nZ272\nZ271.995\n").len(), 1);
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nZ272\nZ271.9\n").len(), 2);
    // A feed change, a rapid, a dwell and an A/B move each end the chain.
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nZ272 F120\n").len(), 2);
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nG0 Z272\nG1 Z273\n").len(), 3);
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nG4 P0\nG1 Z272\n").len(), 3);
    assert_eq!(moves("G64 P0.01\nG1 Z271 F60\nZ272 A1\nZ273 A1\n").len(), 3);
    // Under G93 the rate is each block's own: equal blocks in equal times
    // merge, halving the time of one does not.
    assert_eq!(moves("G64 P0.01 G93\nG1 Z271 F60\nZ272 F60\n").len(), 1);
    assert_eq!(moves("G64 P0.01 G93\nG1 Z271 F60\nZ272 F120\n").len(), 2);
    // At most 100 links (LinuxCNC's), so 150 collinear blocks make two moves
    // of 101 and 49 blocks; the total time is the feed's.
    let mut src = String::from("G64 P0.01\nG1 Z270.1 F60\n");
    for k in 2..=150 {
        src.push_str(&format!("Z{:.1}\n", 270.0 + 0.1 * k as f64));
    }
    let m = moves(&src);
    assert_eq!(m.len(), 2);
    assert!((z(&m[0]) - 0.2801).abs() < 1e-12);
    let total: f64 = m.iter().map(feed_duration).sum();
    assert!((total - 15.0).abs() < 1e-9, "{total}");
}

fn leg_rates(p: &PlannedTrajectory, m: &Machine) -> f64 {
    let mut worst: f64 = 0.0;
    for &t in p.times() {
        let s = p.sample(t);
        let j = ThesisModel.jacobian(m, &s.q).unwrap();
        worst = worst.max((j * s.qd).amax());
    }
    worst
}

#[test]
fn planned_moves_meet_leg_limits_and_feeds() {
    let m = Machine::thesis();
    let opts = PlanOptions {
        path: PathMode::ExactStop,
        ..PlanOptions::default()
    };
    // A slow z move cruises at its feed: 6 mm/min = 0.1 mm/s.
    let p = PlannedTrajectory::from_gcode("G1 Z271 F6\n", &m, &ThesisModel, &opts).unwrap();
    let peak = p
        .times()
        .iter()
        .map(|&t| p.sample(t).qd.x)
        .fold(0.0, f64::max);
    assert!((peak - 1e-4).abs() < 1e-12, "{peak}");
    assert!(p.duration() >= 10.0 && p.duration() < 10.01);
    // A fast tilt program: the legs, not the feed, set the speed (on
    // trapezoids they reach it; jerk-limited, the moves are too short to).
    let src = "G0 Z280\nG1 A10 F100000\nB10\nA-10\nB-10\n";
    let trapezoids = PlanOptions {
        jerk_limit: false,
        ..opts
    };
    let p = PlannedTrajectory::from_gcode(src, &m, &ThesisModel, &trapezoids).unwrap();
    let worst = leg_rates(&p, &m);
    assert!(worst <= m.motion.leg_speed * (1.0 + 1e-9), "{worst}");
    assert!(worst > 0.5 * m.motion.leg_speed, "{worst}");
    let p = PlannedTrajectory::from_gcode(src, &m, &ThesisModel, &opts).unwrap();
    let worst = leg_rates(&p, &m);
    assert!(worst <= m.motion.leg_speed * (1.0 + 1e-9), "{worst}");
    // Out of the stroke: refused naming the line.
    let e = PlannedTrajectory::from_gcode("G1 A5 F100\nG1 Z400\n", &m, &ThesisModel, &opts)
        .unwrap_err();
    assert_eq!(e.line, 2);
    assert!(matches!(e.kind, GcodeErrorKind::Limit(_)), "{e}");
}

#[test]
fn blending_stays_within_the_tolerance_and_saves_time() {
    let m = Machine::thesis();
    let src = |mode: &str| format!("{mode}\nG1 A10 F600\nB10\nA0\nB0\n");
    let opts = PlanOptions::default();
    let stop = PlannedTrajectory::from_gcode(&src("G61"), &m, &ThesisModel, &opts).unwrap();
    let tol_mm = 0.05;
    let blend =
        PlannedTrajectory::from_gcode(&src(&format!("G64 P{tol_mm}")), &m, &ThesisModel, &opts)
            .unwrap();
    assert!(blend.duration() < stop.duration());
    // Deviation of the tool point (0.1 m below) from the square's edges.
    let d = opts.tool_length;
    let corners = [
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 10.0),
        (0.0, 10.0),
        (0.0, 0.0),
    ];
    let mut worst: f64 = 0.0;
    for &t in blend.times() {
        let q = blend.sample(t).q;
        let p = (q.alpha() / DEG, q.beta() / DEG);
        let dist = corners
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let s =
                    (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                ((p.0 - a.0 - s * dx).powi(2) + (p.1 - a.1 - s * dy).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(dist * DEG * d);
    }
    assert!(worst <= tol_mm * 1e-3 * (1.0 + 1e-6), "{worst}");
    assert!(
        worst > 0.2 * tol_mm * 1e-3,
        "blends use the tolerance: {worst}"
    );
}

#[test]
fn a_thesis_trajectory_written_and_planned_back_follows_the_original() {
    let m = Machine::thesis();
    let t2 = ThesisTrajectory::Trajectory2;
    let text = to_gcode(&t2, &ThesisModel, &m, 0.05, 0.01, "trajectory2").unwrap();
    let opts = PlanOptions {
        start: t2.sample(0.0).q,
        ..PlanOptions::default()
    };
    let p = PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &opts).unwrap();
    // The planned path stays near the circle (chord sag + tolerance at the tool).
    let mut worst: f64 = 0.0;
    for &t in p.times() {
        let q = p.sample(t).q;
        let r = (q.alpha().powi(2) + q.beta().powi(2)).sqrt();
        worst = worst.max((r - 0.2).abs() * 0.1);
    }
    assert!(
        worst < 0.01e-3 + 0.2 * (0.05f64 * 0.9).powi(2) / 8.0 * 0.1 + 1e-9,
        "{worst}"
    );
    // With look-ahead the chain of short blocks runs at the programmed feed:
    // never faster, and within 1 % (from rest and back to rest), whatever
    // the blocks' length; jerk-limited, within 1 % plus what a jerk-limited
    // start from rest to the feed and stop cost, 2·√(v/j) per end (v the
    // fastest tilt rate of the programmed trajectory, j the tilt jerk limit).
    let v = (0..=7000)
        .map(|k| t2.sample(k as f64 * 1e-3).qd)
        .map(|qd| qd.y.abs().max(qd.z.abs()))
        .fold(0.0, f64::max);
    let allowance = 2.0 * 2.0 * (v / m.motion.tilt_jerk).sqrt();
    for jerk_limit in [false, true] {
        let opts = PlanOptions { jerk_limit, ..opts };
        for step in [0.1, 0.05, 0.01] {
            let text = to_gcode(&t2, &ThesisModel, &m, step, 0.01, "trajectory2").unwrap();
            let p = PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &opts).unwrap();
            let (planned, programmed) = (p.duration(), t2.duration());
            let allowed = 1.01 * programmed + if jerk_limit { allowance } else { 0.0 };
            assert!(planned >= programmed - 1e-9, "{step}: {planned}");
            assert!(
                planned <= allowed,
                "{step} {jerk_limit}: {planned} > {allowed}"
            );
        }
    }
    // Trajectory 3 leaves the stroke: refused with its violation.
    assert!(to_gcode(
        &ThesisTrajectory::Trajectory3,
        &ThesisModel,
        &m,
        0.05,
        0.01,
        "t3"
    )
    .is_err());
}

#[test]
fn a_chain_of_collinear_blocks_is_one_move() {
    // Blocks of 0.1 mm in Z at 600 mm/min: with look-ahead the chain runs at
    // the programmed feed between its ends (200 more blocks take their 2 s
    // more, to the little the legs' limits differ at the farther end) and no slower than the one 20 mm move it makes (each
    // block's own limits are at least that move's).
    let m = Machine::thesis();
    let mut text = std::string::String::from("G21 G91 G64\nG1 Z0.1 F600\n");
    for _ in 1..200 {
        text.push_str("G1 Z0.1\n");
    }
    let opts = PlanOptions::default();
    let p = PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &opts).unwrap();
    // G64 without P or Q merges nothing.
    assert_eq!(p.moves().len(), 200);
    let longer = std::format!("{text}{}", "G1 Z0.1\n".repeat(200));
    let q = PlannedTrajectory::from_gcode(&longer, &m, &ThesisModel, &opts).unwrap();
    assert!(
        (q.duration() - p.duration() - 2.0).abs() < 1e-4,
        "{} {}",
        q.duration(),
        p.duration()
    );
    let one =
        PlannedTrajectory::from_gcode("G21 G91\nG1 Z20 F600\n", &m, &ThesisModel, &opts).unwrap();
    assert!(p.duration() <= one.duration() + 1e-9 && p.duration() > 2.0);
    // The same chain under G61 stops at every block: slower by far.
    let stopped =
        PlannedTrajectory::from_gcode(&text.replace("G64", "G61"), &m, &ThesisModel, &opts)
            .unwrap();
    assert!(stopped.duration() > 2.0 * p.duration());
}

#[test]
fn every_move_of_a_long_program_names_its_own_line() {
    // Moves are located from the last one's place (linear in the program);
    // each still names its own line, after comments with multi-byte text.
    let m = Machine::thesis();
    let t2 = ThesisTrajectory::Trajectory2;
    let text = to_gcode(&t2, &ThesisModel, &m, 0.01, 0.01, "trajectory2 (α, β)").unwrap();
    let text = text.replacen("G93\n", "G93 (inverse time: α, β in °)\n", 1);
    let expected: Vec<u32> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("G0 ") || l.starts_with("G1 "))
        .map(|(i, _)| i as u32 + 1)
        .collect();
    let start = ProgramStart {
        pose: t2.sample(0.0).q,
        path: PathMode::ExactStop,
    };
    let mut lines = Vec::new();
    interpret(&text, &start, |mv| {
        lines.push((mv.line, mv.column));
        Ok(())
    })
    .unwrap();
    assert_eq!(lines.len(), expected.len());
    for ((line, column), want) in lines.iter().zip(&expected) {
        assert_eq!((*line, *column), (*want, 1));
    }
}
