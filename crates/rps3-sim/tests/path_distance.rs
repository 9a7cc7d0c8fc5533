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
