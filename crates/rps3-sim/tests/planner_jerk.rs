//! The jerk-limited planner's promises, measured on its samples alone: every
//! pose coordinate's and every leg's speed, acceleration and jerk as first,
//! second and third differences over the sample period (legs by inverse
//! kinematics of each sample), exact `G61` corners and dwells.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::Vector3;
use rps3_core::kinematics::{leg_lengths, Pose, ThesisModel};
use rps3_core::Machine;
use rps3_sim::trajectory::{
    to_gcode, PlanOptions, PlannedTrajectory, ThesisTrajectory, Trajectory,
};

/// Worst |difference| / limit: rows pose, legs; columns speed, acceleration,
/// jerk (over samples one period apart: a trapezoid plan's last sample sits
/// at its end).
fn worst_shares(p: &PlannedTrajectory, m: &Machine, dt: f64) -> [[f64; 3]; 2] {
    let (t, q, _, _) = p.clone().into_samples();
    let pose: Vec<Vector3<f64>> = q.iter().map(|q| q.to_vector()).collect();
    let legs: Vec<Vector3<f64>> = q.iter().map(|q| leg_lengths(m, q).to_vector()).collect();
    let lim = &m.motion;
    let pose_limits = [
        Vector3::new(lim.z_speed, lim.tilt_speed, lim.tilt_speed),
        Vector3::new(
            lim.z_acceleration,
            lim.tilt_acceleration,
            lim.tilt_acceleration,
        ),
        Vector3::new(lim.z_jerk, lim.tilt_jerk, lim.tilt_jerk),
    ];
    let leg_limits = [lim.leg_speed, lim.leg_acceleration, lim.leg_jerk];
    let mut out = [[0.0_f64; 3]; 2];
    for (row, x) in [&pose, &legs].into_iter().enumerate() {
        let mut d: Vec<Vector3<f64>> = x.clone();
        for order in 0..3 {
            d = d.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
            for (k, v) in d.iter().enumerate() {
                // The difference spans samples k ..= k + order + 1.
                if (t[k + order + 1] - t[k] - (order + 1) as f64 * dt).abs() > 1e-9 {
                    continue;
                }
                for i in 0..3 {
                    let limit = if row == 0 {
                        pose_limits[order][i]
                    } else {
                        leg_limits[order]
                    };
                    out[row][order] = out[row][order].max(v[i].abs() / limit);
                }
            }
        }
    }
    out
}

fn programs() -> Vec<(&'static str, String, Pose)> {
    let t2 = ThesisTrajectory::Trajectory2;
    let m = Machine::thesis();
    let home = Pose::new(0.27, 0.0, 0.0);
    let mut chain = std::string::String::from("G21 G91 G64\nG1 Z0.1 F600\n");
    chain.push_str(&"G1 Z0.1\n".repeat(199));
    vec![
        ("square G61", "G61\nG1 A10 F600\nB10\nA0\nB0\n".into(), home),
        (
            "square G64 P0.05",
            "G64 P0.05\nG1 A10 F600\nB10\nA0\nB0\n".into(),
            home,
        ),
        (
            "fast tilts",
            "G0 Z280\nG1 A10 F100000\nB10\nA-10\nB-10\n".into(),
            home,
        ),
        (
            "trajectory 2, 0.05 s blocks",
            to_gcode(&t2, &ThesisModel, &m, 0.05, 0.01, "t2").unwrap(),
            t2.sample(0.0).q,
        ),
        (
            "moves, a dwell, a rapid",
            "G21 G90 G64 P0.01\nG1 Z275 F3000\nG4 P0.5\nG1 Z280 A3 F2000\nG0 Z270 A0 B2\nM2\n"
                .into(),
            home,
        ),
        ("200 collinear blocks", chain, home),
    ]
}

#[test]
fn jerk_limited_plans_keep_every_limit_on_every_sample() {
    let m = Machine::thesis();
    let mut trapezoid_jerk: f64 = 0.0;
    for (name, text, start) in programs() {
        for jerk_limit in [true, false] {
            let opts = PlanOptions {
                start,
                jerk_limit,
                ..PlanOptions::default()
            };
            let p = PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &opts).unwrap();
            let shares = worst_shares(&p, &m, opts.sample_period);
            if !jerk_limit {
                // Trapezoids: speeds and accelerations kept, jerk unbounded
                // (what the smoothing removes).
                for row in &shares {
                    assert!(
                        row[0] <= 1.0 + 1e-6 && row[1] <= 1.0 + 1e-6,
                        "{name}: {shares:?}"
                    );
                }
                trapezoid_jerk = trapezoid_jerk.max(shares[1][2]);
                continue;
            }
            assert!(p.smoothing_time() > 0.0, "{name}");
            for (row, what) in ["pose", "legs"].iter().enumerate() {
                for (col, q) in ["speed", "acceleration", "jerk"].iter().enumerate() {
                    assert!(
                        shares[row][col] <= 1.0 + 1e-6,
                        "{name}: {what} {q} at {} of its limit",
                        shares[row][col]
                    );
                }
            }
            // The limits are used, not merely kept: some jerk or acceleration binds.
            let used = shares
                .iter()
                .flat_map(|r| r[1..].iter())
                .fold(0.0_f64, |a, b| a.max(*b));
            assert!(used > 0.5, "{name}: {shares:?}");
        }
    }
    assert!(trapezoid_jerk > 10.0, "{trapezoid_jerk}");
}

#[test]
fn exact_stops_stay_exact_and_dwells_keep_their_length() {
    let m = Machine::thesis();
    let deg = core::f64::consts::PI / 180.0;
    let opts = PlanOptions::default();
    // G61: the smoothed path still runs on the square's edges and stands
    // still on every corner.
    let p =
        PlannedTrajectory::from_gcode("G61\nG1 A10 F600\nB10\nA0\nB0\n", &m, &ThesisModel, &opts)
            .unwrap();
    let (_, q, qd, _) = p.clone().into_samples();
    for q in &q {
        let (a, b) = (q.alpha() / deg, q.beta() / deg);
        // On an edge: a or b is 0 or 10 and the other within [0, 10].
        let edge = [a, b, a - 10.0, b - 10.0]
            .iter()
            .map(|x| x.abs())
            .fold(f64::INFINITY, f64::min);
        assert!(edge * deg * opts.tool_length < 1e-12, "{a} {b}");
        assert!(a > -1e-9 && a < 10.0 + 1e-9 && b > -1e-9 && b < 10.0 + 1e-9);
    }
    for (a, b) in [(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)] {
        let at = q.iter().zip(&qd).any(|(q, qd)| {
            (q.alpha() - a * deg).abs() < 1e-12
                && (q.beta() - b * deg).abs() < 1e-12
                && qd.norm() < 1e-12
        });
        assert!(at, "stands still at ({a}, {b})");
    }
    // A dwell: the machine stands still for its length.
    let p = PlannedTrajectory::from_gcode(
        "G21 G90 G64\nG1 Z275 F600\nG4 P0.5\nG1 Z280 F600\n",
        &m,
        &ThesisModel,
        &opts,
    )
    .unwrap();
    let (t, q, _, _) = p.clone().into_samples();
    let still: Vec<f64> = t
        .iter()
        .zip(&q)
        .filter(|(_, q)| (q.z() - 0.275).abs() < 1e-12)
        .map(|(t, _)| *t)
        .collect();
    let (first, last) = (still[0], still[still.len() - 1]);
    assert!(
        (last - first - 0.5).abs() < 1e-6,
        "stood still {} s",
        last - first
    );
}

#[test]
fn the_jerk_limit_costs_a_short_block_chain_little() {
    // Trajectory 2 as 0.1 s blocks: the smoothing time the planner picks is
    // a few tens of ms, and the jerk-limited plan is slower than the
    // trapezoids by under 0.2 s (its start and stop; the chain between
    // keeps the feed).
    let m = Machine::thesis();
    let t2 = ThesisTrajectory::Trajectory2;
    let text = to_gcode(&t2, &ThesisModel, &m, 0.1, 0.01, "t2").unwrap();
    let opts = PlanOptions {
        start: t2.sample(0.0).q,
        ..PlanOptions::default()
    };
    let chosen = PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &opts).unwrap();
    let t = chosen.smoothing_time();
    assert!(t > 2e-3 && t < 0.06, "{t}");
    let trapezoids = PlannedTrajectory::from_gcode(
        &text,
        &m,
        &ThesisModel,
        &PlanOptions {
            jerk_limit: false,
            ..opts
        },
    )
    .unwrap();
    assert!(trapezoids.duration() < chosen.duration());
    assert!(chosen.duration() - trapezoids.duration() < 0.2);
}
