//! The true distance to the path (`trajectory::path_distance`) on paths
//! whose nearest point is known in closed form.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic

use nalgebra::Vector2;
use rps3_core::kinematics::Pose;
use rps3_sim::trajectory::{path_distance, ThesisTrajectory, Trajectory, WaypointTrajectory};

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

/// A reference for the windowed definition that finds the window's global
/// minimum by construction: a dense scan (0.5 ms) of the ±1 s window, and a
/// golden-section refinement of every local minimum of the scan (not only of
/// the best sample), the least of them kept. (α, β) only.
fn reference_ab<T: Trajectory>(traj: &T, t: f64, x: Vector2<f64>) -> f64 {
    let (lo, hi) = ((t - 1.0).max(0.0), (t + 1.0).min(traj.duration()));
    let n = (((hi - lo) / 5e-4).ceil() as usize).max(2);
    let at = |s: f64| {
        let q = traj.sample(s).q;
        (Vector2::new(q.alpha(), q.beta()) - x).norm()
    };
    let s_of = |i: usize| lo + (hi - lo) * i as f64 / n as f64;
    let d: Vec<f64> = (0..=n).map(|i| at(s_of(i))).collect();
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let left = if i == 0 { f64::INFINITY } else { d[i - 1] };
        let right = if i == n { f64::INFINITY } else { d[i + 1] };
        if d[i] <= left && d[i] <= right {
            let (mut a, mut b) = (s_of(i.saturating_sub(1)), s_of((i + 1).min(n)));
            for _ in 0..200 {
                let (c, e) = (
                    b - 0.618_033_988_749_894_8 * (b - a),
                    a + 0.618_033_988_749_894_8 * (b - a),
                );
                if at(c) < at(e) {
                    b = e;
                } else {
                    a = c;
                }
                if b - a < 1e-13 {
                    break;
                }
            }
            best = best.min(at(0.5 * (a + b))).min(d[i]);
        }
    }
    best
}

/// A fast figure-eight in (α, β): the path crosses itself every 0.75 s,
/// inside the ±1 s window.
struct FigureEight;

impl Trajectory for FigureEight {
    fn duration(&self) -> f64 {
        6.0
    }
    fn sample(&self, t: f64) -> rps3_core::trajectory::TrajectorySample {
        let t = rps3_core::trajectory::clamp_time(t, 6.0);
        let (a, w) = (0.15, 2.0 * core::f64::consts::PI / 1.5);
        let (s1, c1) = libm::sincos(w * t);
        let (s2, c2) = libm::sincos(2.0 * w * t);
        rps3_core::trajectory::TrajectorySample {
            q: Pose::new(0.27, a * s1, 0.5 * a * s2),
            qd: nalgebra::Vector3::new(0.0, a * w * c1, a * w * c2),
            qdd: nalgebra::Vector3::new(0.0, -a * w * w * s1, -2.0 * a * w * w * s2),
        }
    }
}

/// The scan never reports less than the window's global minimum (it
/// measures to a path point of the window). On the thesis's trajectories,
/// which do not come back near themselves within ±1 s, it finds the minimum
/// on every cycle; on a figure-eight that crosses itself inside the window
/// its bracket can hold the other branch's local minimum instead: those
/// cycles are counted and printed.
#[test]
fn the_scan_is_never_below_the_global_minimum_and_its_misses_are_counted() {
    fn misses<T: Trajectory>(traj: &T, name: &str) -> usize {
        let mut count = 0;
        let mut worst: (f64, f64, f64) = (0.0, 0.0, 0.0);
        let n = (traj.duration() / 0.01) as usize;
        for k in 0..=n {
            let t = k as f64 * 0.01;
            // A lagging, offset pose, as a controller's.
            let q = traj.sample(t - 0.03).q;
            let off = 1e-3 * Vector2::new(libm::cos(3.0 * t), libm::sin(5.0 * t));
            let x = Vector2::new(q.alpha(), q.beta()) + off;
            let today = path_distance(traj, t, &Pose::new(q.z(), x.x, x.y)).ab;
            let reference = reference_ab(traj, t, x);
            assert!(
                reference <= today + 1e-12,
                "{name} at {t}: {reference} > {today}"
            );
            if today > reference + 1e-9 {
                count += 1;
                if today - reference > worst.1 - worst.2 {
                    worst = (t, today, reference);
                }
            }
        }
        println!(
            "{name}: {count} of {} cycles above the global minimum (worst at t = {} s: {:.3e} against {:.3e} rad)",
            n + 1,
            worst.0,
            worst.1,
            worst.2
        );
        count
    }
    let eight = misses(&FigureEight, "figure-eight");
    let thesis: usize = ThesisTrajectory::ALL
        .iter()
        .map(|t| misses(t, rps3_sim::settings::Named::name(*t)))
        .sum();
    println!("figure-eight misses {eight}, thesis trajectories {thesis}");
    assert_eq!(thesis, 0);
}
