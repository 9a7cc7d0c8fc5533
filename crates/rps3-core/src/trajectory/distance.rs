//! The true contour error: the distance from a pose to the reference *path*
//! (not the thesis's rate-based estimate (3.13), which lags with
//! backward-difference rates and which a controller can drive to zero while
//! the platform is still off the path).
//!
//! Two separate searches over the part of the path within ±[`WINDOW`] s of
//! the reference time (clamped to the trajectory):
//!
//! * **(α, β)**: the Euclidean distance from the actual `(α, β)` to the
//!   reference `(α, β)` curve, rad;
//! * **z**: the distance from the actual z to the set of z values the path
//!   takes in the window, m — an interval, so a path standing still in z gives
//!   the whole z error.
//!
//! Method, for any [`Trajectory`]: one coarse scan every [`SCAN_STEP`] s finds
//! the best sample of each search; a golden-section search on the bracket around it refines
//! the parameter to 1e-13 s, and where the curve is smooth one Newton step on
//! `d²(s)` with the trajectory's analytic rate and acceleration polishes it.
//! The distance is stationary at its minimum, so a parameter error of 1e-13 s
//! costs nothing measurable in the distance; at a corner the minimum sits at
//! the vertex, which the golden section brackets exactly. Never NaN: a
//! non-finite pose gives an infinite distance. Allocation-free.

use super::Trajectory;
use crate::kinematics::Pose;
use nalgebra::Vector2;

/// Half-width of the search window around the reference time, s.
pub const WINDOW: f64 = 1.0;
/// Coarse scan step, s.
pub const SCAN_STEP: f64 = 0.005;
/// Parameter tolerance of the refinement, s.
const TOLERANCE: f64 = 1e-13;

/// The distance from a pose to the reference path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathDistance {
    /// Distance of the actual z from the z values of the path, m.
    pub z: f64,
    /// Distance of the actual (α, β) from the (α, β) curve, rad.
    pub ab: f64,
    /// The nearest path z minus the actual z, m.
    pub error_z: f64,
    /// The nearest path (α, β) minus the actual (α, β), rad.
    pub error_ab: Vector2<f64>,
    /// Trajectory time of the nearest (α, β) point, s.
    pub time_ab: f64,
}

fn ab_of<T: Trajectory + ?Sized>(traj: &T, s: f64) -> Vector2<f64> {
    let q = traj.sample(s).q;
    Vector2::new(q.alpha(), q.beta())
}

/// Golden-section minimum of `f` on `[a, b]`.
fn golden(mut a: f64, mut b: f64, f: &mut impl FnMut(f64) -> f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_8;
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    let mut guard = 0;
    while b - a > TOLERANCE && guard < 200 {
        guard += 1;
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - R * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + R * (b - a);
            fd = f(d);
        }
    }
    if fc <= fd {
        c
    } else {
        d
    }
}

/// The scan grid of `[lo, hi]`: points and spacing.
fn grid(lo: f64, hi: f64) -> (usize, f64) {
    let n = libm::ceil((hi - lo) / SCAN_STEP).max(1.0) as usize;
    (n, (hi - lo) / n as f64)
}

/// Refine the minimum of `f` found at grid point `best_k` by golden section
/// on the bracket around it; the window's ends are candidates too (the golden
/// section never evaluates a bracket's end exactly). Returns the parameter.
fn refine(lo: f64, hi: f64, h: f64, best_k: usize, f: &mut impl FnMut(f64) -> f64) -> f64 {
    let a = lo + best_k.saturating_sub(1) as f64 * h;
    let b = (lo + (best_k + 1) as f64 * h).min(hi);
    let s = golden(a, b, f);
    [s, lo, hi]
        .into_iter()
        .fold((s, f64::INFINITY), |(bs, bv), x| {
            let v = f(x);
            if v < bv {
                (x, v)
            } else {
                (bs, bv)
            }
        })
        .0
}

/// The distance from `actual` to the path of `trajectory` near time `t`.
pub fn path_distance<T: Trajectory + ?Sized>(
    trajectory: &T,
    t: f64,
    actual: &Pose,
) -> PathDistance {
    let duration = trajectory.duration();
    if !actual.is_finite() || !duration.is_finite() {
        return PathDistance {
            z: f64::INFINITY,
            ab: f64::INFINITY,
            error_z: 0.0,
            error_ab: Vector2::zeros(),
            time_ab: t,
        };
    }
    let t = if t.is_finite() {
        t.clamp(0.0, duration)
    } else {
        0.0
    };
    let lo = (t - WINDOW).max(0.0);
    let hi = (t + WINDOW).min(duration);
    let a = Vector2::new(actual.alpha(), actual.beta());
    // One scan of the window serves all three searches: nearest (α, β),
    // lowest and highest z.
    let (n, h) = grid(lo, hi);
    let (mut k_ab, mut k_zmin, mut k_zmax) = (0, 0, 0);
    let (mut best_ab, mut zlo, mut zhi) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..=n {
        let q = trajectory.sample(lo + k as f64 * h).q;
        let d = (Vector2::new(q.alpha(), q.beta()) - a).norm_squared();
        if d < best_ab {
            best_ab = d;
            k_ab = k;
        }
        if q.z() < zlo {
            zlo = q.z();
            k_zmin = k;
        }
        if q.z() > zhi {
            zhi = q.z();
            k_zmax = k;
        }
    }
    let mut d2 = |s: f64| (ab_of(trajectory, s) - a).norm_squared();
    let mut s = refine(lo, hi, h, k_ab, &mut d2);
    // Newton polish where the curve is smooth: d²'(s) = 2 e·ṗ, d²'' = 2(ṗ·ṗ + e·p̈).
    let sample = trajectory.sample(s);
    let e = Vector2::new(sample.q.alpha(), sample.q.beta()) - a;
    let v = Vector2::new(sample.qd.y, sample.qd.z);
    let acc = Vector2::new(sample.qdd.y, sample.qdd.z);
    let (g, hess) = (e.dot(&v), v.dot(&v) + e.dot(&acc));
    if hess > 0.0 {
        let step = g / hess;
        let polished = (s - step).clamp(lo, hi);
        if libm::fabs(step) < 10.0 * SCAN_STEP && d2(polished) < d2(s) {
            s = polished;
        }
    }
    let nearest = ab_of(trajectory, s);
    let z = actual.z();
    let z_of = |x: f64| trajectory.sample(x).q.z();
    let s_min = refine(lo, hi, h, k_zmin, &mut |x| z_of(x));
    let s_max = refine(lo, hi, h, k_zmax, &mut |x| -z_of(x));
    let (zmin, zmax) = (z_of(s_min), z_of(s_max));
    let nearest_z = z.clamp(zmin, zmax);
    PathDistance {
        z: libm::fabs(nearest_z - z),
        ab: (nearest - a).norm(),
        error_z: nearest_z - z,
        error_ab: nearest - a,
        time_ab: s,
    }
}
