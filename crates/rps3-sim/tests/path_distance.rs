//! The true distance to the path (`trajectory::path_distance` and the
//! incremental `PathIndex`): on paths whose nearest point is known in closed
//! form, and against a reference that finds the window's global minimum by
//! construction — on every shipped trajectory, in runs under every law, on
//! G-code programs and on random paths that come back near themselves.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic

use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use rps3_core::kinematics::{Pose, ThesisModel};
use rps3_core::Machine;
use rps3_sim::scenario::{path_cells, LawKind, Scenario, PATH_CELL_WIDTH};
use rps3_sim::sim::{CycleRecord, Sink};
use rps3_sim::trajectory::{
    clamp_time, path_distance, OwnedTrajectory, PathIndex, PlanOptions, PlannedTrajectory,
    RateBounds, ThesisTrajectory, Trajectory, TrajectorySample, WaypointTrajectory,
};

#[test]
fn circle_distance_is_the_radial_offset() {
    // Trajectory 2: (α, β) on a circle of radius 0.2 about the origin, z = 0.27.
    let t = ThesisTrajectory::Trajectory2;
    for (k, (r, zoff)) in [(0.19, 1e-4), (0.2, 0.0), (0.215, -3e-5), (0.2003, 2e-6)]
        .into_iter()
        .enumerate()
    {
        let time = 1.3 + 0.7 * k as f64;
        let phase = 2.0 * core::f64::consts::PI * (time + 0.05) / 7.0;
        let q = Pose::new(0.27 + zoff, r * libm::cos(phase), r * libm::sin(phase));
        let d = path_distance(&t, time, &q);
        assert!(
            (d.ab - libm::fabs(r - 0.2)).abs() < 1e-12,
            "{} vs {}",
            d.ab,
            (r - 0.2f64).abs()
        );
        // z stands still: the whole z error is the distance.
        assert!((d.z - libm::fabs(zoff)).abs() < 1e-15);
        assert!((d.error_z + zoff).abs() < 1e-15);
    }
}

#[test]
fn corner_distance_is_exact_on_both_segments_and_at_the_vertex() {
    let p = [
        Pose::new(0.27, -0.2, 0.0),
        Pose::new(0.27, 0.0, 0.2),
        Pose::new(0.27, 0.2, 0.0),
    ];
    let w = WaypointTrajectory::new(&p, nalgebra::Vector3::new(0.01, 0.1, 0.1)).unwrap();
    // Segment 1 runs along (1, 1)/√2 from (−0.2, 0): a point offset along
    // the normal (−1, 1)/√2 by 0.01 is at distance 0.01.
    let n = Vector2::new(-1.0, 1.0) / 2f64.sqrt();
    let on = Vector2::new(-0.1, 0.1) + n * 0.01;
    let d = path_distance(&w, 1.0, &Pose::new(0.27, on.x, on.y));
    assert!((d.ab - 0.01).abs() < 1e-12, "{}", d.ab);
    // Outside the vertex (0, 0.2): the nearest point is the vertex itself.
    let d = path_distance(&w, 2.0, &Pose::new(0.27, 0.0, 0.23));
    assert!((d.ab - 0.03).abs() < 1e-12, "{}", d.ab);
    assert!((d.error_ab - Vector2::new(0.0, -0.03)).norm() < 1e-12);
    // Non-finite pose: infinite, not NaN.
    let d = path_distance(&w, 1.0, &Pose::new(f64::NAN, 0.0, 0.0));
    assert!(d.ab.is_infinite() && d.z.is_infinite());
}

#[test]
fn z_distance_is_to_the_interval_of_z_the_window_covers() {
    // Trajectory 4 rises 3 mm/s: within ±1 s of t = 3 it covers
    // z ∈ [0.266, 0.272]; a point inside is on the path in z.
    let t = ThesisTrajectory::Trajectory4;
    let q = t.sample(3.0).q;
    let inside = Pose::new(0.2705, q.alpha(), q.beta());
    assert!(path_distance(&t, 3.0, &inside).z < 1e-15);
    let above = Pose::new(0.273, q.alpha(), q.beta());
    assert!((path_distance(&t, 3.0, &above).z - 0.001).abs() < 1e-12);
}

/// Golden-section minimum of `f` on `[a, b]` to 1e-13 s.
fn golden(mut a: f64, mut b: f64, f: &impl Fn(f64) -> f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_8;
    for _ in 0..200 {
        let (c, e) = (b - R * (b - a), a + R * (b - a));
        if f(c) < f(e) {
            b = e;
        } else {
            a = c;
        }
        if b - a < 1e-13 {
            break;
        }
    }
    f(0.5 * (a + b))
}

/// The least of `f` over `[lo, hi]` by construction: a dense scan (0.5 ms)
/// and a golden-section refinement of every local minimum of the scan (not
/// only of the best sample), the least of them and of the samples kept.
/// Samples only: it uses neither the trajectory's rates nor its bounds.
fn dense_minimum(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = (((hi - lo) / 5e-4).ceil() as usize).max(2);
    let s_of = |i: usize| lo + (hi - lo) * i as f64 / n as f64;
    let d: Vec<f64> = (0..=n).map(|i| f(s_of(i))).collect();
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let left = if i == 0 { f64::INFINITY } else { d[i - 1] };
        let right = if i == n { f64::INFINITY } else { d[i + 1] };
        best = best.min(d[i]);
        // A plateau (a path standing still) is refined once, at its start.
        if d[i] < left && d[i] <= right {
            let (a, b) = (s_of(i.saturating_sub(1)), s_of((i + 1).min(n)));
            best = best.min(golden(a, b, &f));
        }
    }
    best
}

/// The windowed definition, by construction: `(ab, z)` distances.
fn reference<T: Trajectory + ?Sized>(traj: &T, t: f64, pose: &Pose) -> (f64, f64) {
    let t = t.clamp(0.0, traj.duration());
    let (lo, hi) = ((t - 1.0).max(0.0), (t + 1.0).min(traj.duration()));
    let x = Vector2::new(pose.alpha(), pose.beta());
    let ab = dense_minimum(lo, hi, |s| {
        let q = traj.sample(s).q;
        (Vector2::new(q.alpha(), q.beta()) - x).norm()
    });
    let zmin = dense_minimum(lo, hi, |s| traj.sample(s).q.z());
    let zmax = -dense_minimum(lo, hi, |s| -traj.sample(s).q.z());
    (ab, (pose.z() - pose.z().clamp(zmin, zmax)).abs())
}

/// A fast figure-eight in (α, β): the path crosses itself every 0.75 s,
/// inside the ±1 s window.
struct FigureEight;

const EIGHT: (f64, f64) = (0.15, 2.0 * core::f64::consts::PI / 1.5);

impl Trajectory for FigureEight {
    fn duration(&self) -> f64 {
        6.0
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        let t = clamp_time(t, 6.0);
        let (a, w) = EIGHT;
        let (s1, c1) = libm::sincos(w * t);
        let (s2, c2) = libm::sincos(2.0 * w * t);
        TrajectorySample {
            q: Pose::new(0.27, a * s1, 0.5 * a * s2),
            qd: Vector3::new(0.0, a * w * c1, a * w * c2),
            qdd: Vector3::new(0.0, -a * w * w * s1, -2.0 * a * w * w * s2),
        }
    }
    fn rate_bounds(&self, _: f64, _: f64) -> RateBounds {
        let (a, w) = EIGHT;
        RateBounds {
            speed_ab: a * w * 2f64.sqrt(),
            accel_ab: a * w * w * 5f64.sqrt(),
            ..RateBounds::STILL
        }
    }
}

/// A trajectory that gives no rate bounds (the search's dense fallback).
struct Unbounded<T>(T);

impl<T: Trajectory> Trajectory for Unbounded<T> {
    fn duration(&self) -> f64 {
        self.0.duration()
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        self.0.sample(t)
    }
}

/// Both searches against the reference at poses lagging the reference by
/// `lag` s and offset by up to `offset` (rad and m), every `step` s; the
/// incremental one warm-started from its previous answer. Returns the
/// cycles checked.
fn agree<T: Trajectory + ?Sized>(traj: &T, name: &str, step: f64, lag: f64, offset: f64) -> usize {
    let cells = path_cells(traj);
    let index = PathIndex::new(&cells, PATH_CELL_WIDTH);
    let n = (traj.duration() / step) as usize;
    let mut hint = 0.0;
    for k in 0..=n {
        let t = k as f64 * step;
        let q = traj.sample(t - lag).q;
        let pose = Pose::new(
            q.z() + offset * libm::sin(7.0 * t),
            q.alpha() + offset * libm::cos(3.0 * t),
            q.beta() + offset * libm::sin(5.0 * t),
        );
        let (ab, z) = reference(traj, t, &pose);
        let once = path_distance(traj, t, &pose);
        let inc = index.distance(traj, t, &pose, hint);
        hint = inc.time_ab;
        for (what, got) in [("path_distance", once), ("PathIndex", inc)] {
            assert!(
                (got.ab - ab).abs() <= 1e-12 && (got.z - z).abs() <= 1e-12,
                "{name} {what} at t = {t}: ab {} vs {ab}, z {} vs {z}",
                got.ab,
                got.z
            );
        }
        // The reported nearest point is a path point at that distance.
        let p = traj.sample(inc.time_ab).q;
        let e = Vector2::new(p.alpha() - pose.alpha(), p.beta() - pose.beta());
        assert!((e.norm() - inc.ab).abs() <= 1e-12, "{name} at {t}");
    }
    n + 1
}

#[test]
fn both_searches_find_the_windowed_minimum_on_every_thesis_trajectory() {
    let mut cycles = 0;
    for traj in ThesisTrajectory::ALL {
        let name = rps3_sim::settings::Named::name(traj);
        for (lag, offset) in [(0.03, 1e-3), (0.0, 0.0), (0.2, 2e-2), (-0.05, 1e-5)] {
            cycles += agree(&traj, name, 0.01, lag, offset);
        }
    }
    println!("{cycles} poses agree with the reference");
}

#[test]
fn crossings_and_paths_without_bounds_find_the_windowed_minimum() {
    for (lag, offset) in [(0.03, 1e-3), (0.1, 5e-3), (0.0, 0.05)] {
        agree(&FigureEight, "figure-eight", 0.01, lag, offset);
        agree(
            &Unbounded(FigureEight),
            "figure-eight, no bounds",
            0.01,
            lag,
            offset,
        );
        agree(
            &Unbounded(ThesisTrajectory::Corner),
            "corner, no bounds",
            0.05,
            lag,
            offset,
        );
    }
}

#[test]
fn the_pose_at_a_circles_centre_is_its_radius_away() {
    // Every point of the window is equidistant: the worst case of the
    // bounds, which the budget and the dense scan finish.
    let t = ThesisTrajectory::Trajectory2;
    let cells = path_cells(&t);
    let index = PathIndex::new(&cells, PATH_CELL_WIDTH);
    for time in [0.0, 2.0, 6.5] {
        let centre = Pose::new(0.27, 0.0, 0.0);
        for d in [
            path_distance(&t, time, &centre),
            index.distance(&t, time, &centre, time),
        ] {
            assert!((d.ab - 0.2).abs() < 1e-12, "{}", d.ab);
        }
    }
}

/// Every record of a run: the metric it recorded against the reference at
/// the recorded true pose.
fn run_agrees<T: Trajectory + Clone>(traj: T, name: &str, law: LawKind, dt: f64) -> usize {
    struct Check<'a, T> {
        traj: &'a T,
        checked: usize,
        name: &'a str,
    }
    impl<T: Trajectory> Sink for Check<'_, T> {
        fn record(&mut self, r: &CycleRecord) -> bool {
            if r.pose_true_valid {
                let (ab, z) = reference(self.traj, r.t, &r.pose_true);
                assert!(
                    (r.path_distance_ab - ab).abs() <= 1e-12
                        && (r.path_distance_z - z).abs() <= 1e-12,
                    "{} at {}: ab {} vs {ab}, z {} vs {z}",
                    self.name,
                    r.t,
                    r.path_distance_ab,
                    r.path_distance_z
                );
                self.checked += 1;
            }
            true
        }
    }
    let mut s = Scenario::new(traj.clone(), law, ThesisTrajectory::Trajectory2);
    if s.set_dt(dt).is_err() {
        return 0;
    }
    let label = format!("{name} {law:?} T = {dt}");
    let mut check = Check {
        traj: &traj,
        checked: 0,
        name: &label,
    };
    // Trajectory 3 starts outside the stroke: refused, nothing to check.
    let _ = s.run(&mut check);
    check.checked
}

#[test]
fn runs_under_every_law_record_the_windowed_minimum() {
    let mut checked = 0;
    for law in LawKind::ALL {
        for traj in ThesisTrajectory::ALL {
            checked += run_agrees(traj, rps3_sim::settings::Named::name(traj), law, 0.01);
        }
        checked += run_agrees(ThesisTrajectory::Corner, "corner", law, 0.001);
    }
    for traj in ThesisTrajectory::ALL {
        checked += run_agrees(
            traj,
            rps3_sim::settings::Named::name(traj),
            LawKind::Ccpm,
            0.001,
        );
    }
    println!("{checked} recorded cycles agree with the reference");
    assert!(checked > 100_000, "{checked}");
}

#[test]
fn gcode_programs_and_a_retraced_segment_record_the_windowed_minimum() {
    let m = Machine::thesis();
    let opts = PlanOptions::default();
    let circle = rps3_sim::trajectory::to_gcode(
        &ThesisTrajectory::Trajectory2,
        &ThesisModel,
        &m,
        0.05,
        0.01,
        "trajectory2",
    )
    .unwrap();
    // Out and back along one segment, twice, then a corner and back: the
    // path retraces itself inside the window.
    let retrace = "G21 G90 G94 G61\nG0 Z270 A0 B0\nG1 A4 B2 F2000\nG1 A0 B0\n\
                   G1 A4 B2\nG1 A0 B0\nG1 Z272 A-3 F3000\nG1 Z270 A0\nM2\n";
    let mut checked = 0;
    for (name, src) in [
        ("trajectory2.ngc", circle.as_str()),
        ("retrace.ngc", retrace),
    ] {
        let plan = PlannedTrajectory::from_gcode(src, &m, &ThesisModel, &opts).unwrap();
        let (t, q, qd, qdd) = plan.into_samples();
        let traj = OwnedTrajectory::samples(t, q, qd, qdd).unwrap();
        for (lag, offset) in [(0.03, 1e-3), (0.3, 1e-2)] {
            checked += agree(&traj, name, 0.01, lag, offset);
        }
        for law in [LawKind::Ccpm, LawKind::Pid, LawKind::FcCcpm] {
            for dt in [0.01, 0.001] {
                checked += run_agrees(traj.clone(), name, law, dt);
            }
        }
    }
    println!("{checked} G-code cycles agree with the reference");
}

/// A random path that comes back near itself: waypoints that revisit
/// earlier ones, or samples of a random smooth curve with loops.
fn random_path() -> impl Strategy<Value = OwnedTrajectory> {
    let point = (-0.1f64..0.1, -0.1f64..0.1, -0.005f64..0.005);
    let waypoints = (
        proptest::collection::vec(point.clone(), 2..8),
        proptest::collection::vec(0usize..8, 0..4),
        0.05f64..0.5,
    )
        .prop_filter_map("a path of some length", |(pts, back, feed)| {
            let mut poses: Vec<Pose> = pts
                .iter()
                .map(|&(a, b, z)| Pose::new(0.27 + z, a, b))
                .collect();
            // Retrace: go back to earlier waypoints.
            for k in back {
                let p = poses[k % poses.len()];
                poses.push(p);
            }
            OwnedTrajectory::waypoints(poses, Vector3::new(0.01, feed, feed)).ok()
        });
    let loops = (
        proptest::collection::vec((-0.1f64..0.1, 0.5f64..6.0, 0.0f64..6.3), 1..4),
        -0.003f64..0.003,
        prop_oneof![Just(0.001), Just(0.013), Just(0.1)],
    )
        .prop_filter_map("samples", |(terms, zrate, step)| {
            // Σ a·(cos, sin)(ωt + φ) with several frequencies: loops,
            // cusps and near-crossings.
            let n = (3.0f64 / step) as usize + 1;
            let f = |t: f64| {
                let mut q = Vector3::new(0.27 + zrate * t * (3.0 - t), 0.0, 0.0);
                let mut v = Vector3::new(zrate * (3.0 - 2.0 * t), 0.0, 0.0);
                for &(a, w, ph) in &terms {
                    let (s, c) = libm::sincos(w * t + ph);
                    q += Vector3::new(0.0, a * c, a * s);
                    v += Vector3::new(0.0, -a * w * s, a * w * c);
                }
                (Pose::from_vector(q), v)
            };
            let t: Vec<f64> = (0..n).map(|k| k as f64 * step).collect();
            let (q, qd): (Vec<Pose>, Vec<Vector3<f64>>) = t.iter().map(|&x| f(x)).unzip();
            OwnedTrajectory::samples(t, q, qd, vec![Vector3::zeros(); n]).ok()
        });
    prop_oneof![waypoints, loops]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_paths_and_poses_find_the_windowed_minimum(
        traj in random_path(),
        poses in proptest::collection::vec((0.0f64..1.0, -0.12f64..0.12, -0.12f64..0.12, -0.01f64..0.01), 1..12),
    ) {
        let cells = path_cells(&traj);
        let index = PathIndex::new(&cells, PATH_CELL_WIDTH);
        let mut hint = 0.0;
        for (u, a, b, z) in poses {
            let t = u * traj.duration();
            let pose = Pose::new(0.27 + z, a, b);
            let (ab, dz) = reference(&traj, t, &pose);
            let once = path_distance(&traj, t, &pose);
            let inc = index.distance(&traj, t, &pose, hint);
            hint = inc.time_ab;
            prop_assert!((once.ab - ab).abs() <= 1e-12 && (once.z - dz).abs() <= 1e-12,
                "path_distance at {}: {:?} vs ({}, {})", t, once, ab, dz);
            prop_assert!((inc.ab - ab).abs() <= 1e-12 && (inc.z - dz).abs() <= 1e-12,
                "PathIndex at {}: {:?} vs ({}, {})", t, inc, ab, dz);
        }
    }
}

/// The rate bounds hold: no sampled speed or acceleration exceeds them, on
/// every shipped kind of trajectory.
#[test]
fn rate_bounds_bound_the_sampled_rates() {
    let m = Machine::thesis();
    let plan = PlannedTrajectory::from_gcode(
        "G21 G90 G0 Z270\nG1 A5 B3 F3000\nG1 Z275 A-2 B0\nM2\n",
        &m,
        &ThesisModel,
        &PlanOptions::default(),
    )
    .unwrap();
    let waypoints = OwnedTrajectory::waypoints(
        vec![
            Pose::new(0.27, -0.1, 0.0),
            Pose::new(0.271, 0.0, 0.1),
            Pose::new(0.27, 0.1, 0.0),
        ],
        Vector3::new(0.01, 0.1, 0.1),
    )
    .unwrap();
    let mut trajs: Vec<(String, Box<dyn Trajectory>)> = ThesisTrajectory::ALL
        .iter()
        .map(|t| (format!("{t:?}"), Box::new(*t) as Box<dyn Trajectory>))
        .collect();
    trajs.push(("planned".into(), Box::new(plan)));
    trajs.push(("waypoints".into(), Box::new(waypoints)));
    for (name, traj) in &trajs {
        let d = traj.duration();
        for k in 0..40 {
            let (t0, t1) = (d * k as f64 / 40.0, d * (k + 1) as f64 / 40.0);
            let rb = traj.rate_bounds(t0, t1);
            let h = 1e-5;
            let mut s = t0 + h;
            while s < t1 - h {
                if rb.kink.is_some_and(|k| (s - k).abs() < 2.0 * h) {
                    s += h;
                    continue;
                }
                let (a, b, c) = (traj.sample(s - h).q, traj.sample(s).q, traj.sample(s + h).q);
                let v = (c - a) / (2.0 * h);
                let acc = (c.to_vector() - 2.0 * b.to_vector() + a.to_vector()) / (h * h);
                let slack = 1e-6;
                assert!(
                    v.y.hypot(v.z) <= rb.speed_ab * (1.0 + 1e-6) + slack,
                    "{name} speed at {s}"
                );
                assert!(
                    v.x.abs() <= rb.speed_z * (1.0 + 1e-6) + slack,
                    "{name} z speed at {s}"
                );
                // Knots of samples: the second difference straddles a jump of
                // the (bounded) second derivative.
                assert!(
                    acc.y.hypot(acc.z) <= rb.accel_ab * (1.0 + 1e-3) + 1e-3,
                    "{name} accel at {s}"
                );
                assert!(
                    acc.x.abs() <= rb.accel_z * (1.0 + 1e-3) + 1e-3,
                    "{name} z accel at {s}"
                );
                s += (t1 - t0) / 97.0;
            }
        }
    }
}

/// The incremental search is incremental: along a run's poses a full pass
/// over the window's cells is rare (the kept bound serves the rest), the
/// path is sampled about once a cycle, and its answers are the fresh
/// search's.
#[test]
fn a_run_mostly_keeps_its_bound() {
    use rps3_sim::trajectory::PathTrack;
    for traj in [
        ThesisTrajectory::Trajectory2,
        ThesisTrajectory::Spiral,
        ThesisTrajectory::Corner,
    ] {
        let cells = path_cells(&traj);
        let index = PathIndex::new(&cells, PATH_CELL_WIDTH);
        let mut track = PathTrack::new();
        let n = 7000;
        for k in 0..=n {
            let t = k as f64 * 1e-3;
            let q = traj.sample(t - 0.02).q;
            let pose = Pose::new(q.z(), q.alpha() + 2e-4 * libm::sin(3.0 * t), q.beta());
            let kept = index.track(&traj, t, &pose, &mut track);
            let fresh = path_distance(&traj, t, &pose);
            assert!((kept.ab - fresh.ab).abs() <= 1e-12 && (kept.z - fresh.z).abs() <= 1e-12);
        }
        println!(
            "{traj:?}: {} full passes, {} samples in {} cycles",
            track.passes,
            track.samples,
            n + 1
        );
        assert!(track.passes * 20 < n, "{traj:?}: {} passes", track.passes);
        // Newton's first step certified unsampled: about one sample a cycle.
        assert!(
            track.samples * 10 < 12 * n,
            "{traj:?}: {} samples",
            track.samples
        );
    }
}
