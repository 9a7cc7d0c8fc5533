//! The true contour error: the distance from a pose to the reference *path*
//! (not the thesis's rate-based estimate (3.13), which lags with
//! backward-difference rates and which a controller can drive to zero while
//! the platform is still off the path).
//!
//! Two separate minima over the part of the path within ±[`WINDOW`] s of
//! the reference time (clamped to the trajectory):
//!
//! * **(α, β)**: the Euclidean distance from the actual `(α, β)` to the
//!   reference `(α, β)` curve, rad;
//! * **z**: the distance from the actual z to the set of z values the path
//!   takes in the window, m — an interval, so a path standing still in z gives
//!   the whole z error.
//!
//! # Search: branch and bound on proven bounds
//!
//! Both minima are global over the window, whatever the path does in it (a
//! circle's second lap, a figure-eight crossing itself, a retraced segment).
//! The search keeps the least distance `d*` of any path point it has
//! evaluated — an upper bound of the minimum — and discards a time interval
//! `[c − w, c + w]` only when it can *prove* no point in it is closer than
//! `d* − TOLERANCE`, from the trajectory's [`RateBounds`] over that interval
//! (speed `V`, acceleration `A` of the (α, β) curve) and one sample at a
//! point `c` of it (its middle, or where the search starts) with every point
//! within `w` of `c` (`e = p(c) − a`, `ṗ(c)`):
//!
//! 1. **first order** (any path with speed ≤ V): `|p(s) − a| ≥ |e| − V·w`;
//! 2. **second order** (velocity continuous on the interval): with
//!    `g(s) = ½|p(s) − a|²`, `|g''| = |ṗ·ṗ + (p − a)·p̈| ≤ M = V² + (|e| + V·w)·A`,
//!    so `g(s) ≥ g(c) − |g'(c)|·w − ½M·w²` (Taylor with remainder).
//!
//! An interval neither bound discards is, if `g` is provably convex on it —
//! `g'' ≥ (|ṗ(c)| − A·w)² − (|e| + V·w)·A > 0`, since `|ṗ(s)| ≥ |ṗ(c)| − A·w`
//! and `|p(s) − a| ≤ |e| + V·w` — searched by safeguarded Newton on
//! `g' = (p − a)·ṗ`, which has one root there (or none: the minimum is at an
//! end); otherwise it is halved. A bound's kink (a velocity jump, a sharp
//! corner) splits the interval there first. Every discard is a proof, so the
//! result is within `TOLERANCE` of the window's minimum; the intervals left
//! are those where the minimum can be, so the work is logarithmic in the
//! window over the distance's scale wherever the path is not near-equidistant
//! from the pose.
//!
//! The z interval's ends are the same search for `min z` and `max z`, with
//! `|z(s) − z(c)| ≤ V_z·w`, the second-order bound, and monotony where
//! `|ż(c)| > A_z·w`.
//!
//! A trajectory without bounds ([`RateBounds::UNKNOWN`]) — and a search that
//! has spent [`BUDGET`] samples, which a pose equidistant from a long arc (the
//! centre of a circle) can cost — is searched by a dense scan every
//! [`SCAN_STEP`] s with every local minimum of the scan refined by golden
//! section: exact for paths that do not turn back within a scan step.
//!
//! # Incremental search
//!
//! [`PathIndex`] holds the path cut into cells once (the centre, tangent and
//! bounds of each, its exact z range); a cycle then discards whole cells
//! without sampling them — by `|centre − a| − V·w`, or by the distance to
//! the tangent segment less `½A·w²` — and starts from the previous cycle's
//! nearest time ([`PathTrack`]). What a full pass over the window's cells
//! proves (a lower bound of the distance from that cycle's pose to the cells
//! away from the nearest point) carries to later cycles through the triangle
//! inequality, so most cycles bound a handful of cells and sample the path
//! once: from a start extrapolated from the last two nearest times, Newton's
//! first step ends within the tolerance of the minimum, which a local bound
//! of `g''` proves without sampling there (`Nearest::certified_step`). The
//! answer is the same windowed minimum — each discard still a proof.
//!
//! Never NaN: a non-finite pose gives an infinite distance. Allocation-free,
//! recursion depth at most [`MAX_DEPTH`].
//!
//! A pose 1 mrad off the circle of trajectory 2 is 1 mrad from its path, wherever along it the reference is:
//!
//! ```
//! use rps3_core::kinematics::Pose;
//! use rps3_core::trajectory::{path_distance, ThesisTrajectory, Trajectory};
//! let t = ThesisTrajectory::Trajectory2;
//! let on = t.sample(3.0).q;
//! let radial = nalgebra::Vector2::new(on.alpha(), on.beta()).normalize() * 1e-3;
//! let off = Pose::new(on.z(), on.alpha() + radial.x, on.beta() + radial.y);
//! let d = path_distance(&t, 3.1, &off); // the reference 0.1 s ahead
//! assert!((d.ab - 1e-3).abs() < 1e-6 && d.z == 0.0);
//! ```

use super::{RateBounds, Trajectory, TrajectorySample};
use crate::kinematics::Pose;
use nalgebra::Vector2;

/// Half-width of the search window around the reference time, s.
pub const WINDOW: f64 = 1.0;
/// How far above the window's minimum a reported distance may be, m or rad.
pub const TOLERANCE: f64 = 1e-13;
/// Step of the dense scan for a trajectory without rate bounds, s.
pub const SCAN_STEP: f64 = 5e-4;
/// Samples one search may spend on branch and bound before it scans the
/// rest densely.
pub const BUDGET: u32 = 4096;
/// Most halvings of the window (2 s / 2⁴⁴ ≈ 1e-13 s).
pub const MAX_DEPTH: u32 = 44;
/// Time resolution of the refinements, s.
const TIME_TOLERANCE: f64 = 1e-13;
/// A Newton step below this ends the iteration (after one more sample), s.
const NEWTON_STOP: f64 = 1e-9;
/// Relative margin on the trajectory's bounds, for their rounding.
const MARGIN: f64 = 1.0 + 1e-9;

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

impl PathDistance {
    fn infinite(t: f64) -> Self {
        Self {
            z: f64::INFINITY,
            ab: f64::INFINITY,
            error_z: 0.0,
            error_ab: Vector2::zeros(),
            time_ab: t,
        }
    }
}

fn ab(sample: &TrajectorySample) -> Vector2<f64> {
    Vector2::new(sample.q.alpha(), sample.q.beta())
}

/// What a Newton step needs of its start `x`: `p(x) − a` and its norm,
/// `ṗ(x)` and its norm, `g'(x)`.
type Probe = ((Vector2<f64>, f64), (Vector2<f64>, f64), f64);

/// The nearest (α, β) point search: its best point so far and its spending.
struct Nearest<'a, T: ?Sized> {
    traj: &'a T,
    actual: Vector2<f64>,
    best: f64,
    time: f64,
    point: Vector2<f64>,
    samples: u32,
}

impl<'a, T: Trajectory + ?Sized> Nearest<'a, T> {
    fn new(traj: &'a T, actual: Vector2<f64>, t: f64) -> Self {
        Self {
            traj,
            actual,
            best: f64::INFINITY,
            time: t,
            point: actual,
            samples: 0,
        }
    }

    /// Sample at `s` and keep it if nearer; the sample, `p(s) − a` and
    /// its norm.
    fn eval(&mut self, s: f64) -> (TrajectorySample, Vector2<f64>, f64) {
        self.samples = self.samples.saturating_add(1);
        let sample = self.traj.sample(s);
        let p = ab(&sample);
        let e = p - self.actual;
        let d = e.norm();
        if d < self.best {
            self.best = d;
            self.time = s;
            self.point = p;
        }
        (sample, e, d)
    }

    /// Whether an interval whose points are all at least `bound` away can
    /// be discarded.
    fn beaten(&self, bound: f64) -> bool {
        bound >= self.best - TOLERANCE
    }

    /// [`Nearest::beaten`] for `bound − |moved|` (a bound proven from a
    /// pose `moved` away, by the triangle inequality), without the square root.
    fn beaten_after(&self, bound: f64, moved: Vector2<f64>) -> bool {
        let slack = bound - (self.best - TOLERANCE);
        slack >= 0.0 && moved.norm_squared() <= slack * slack
    }

    /// Search `[t0, t1]` (bounds `rb` valid there), nearest `hint` first.
    fn search(&mut self, t0: f64, t1: f64, rb: RateBounds, hint: f64, depth: u32) {
        if self.best <= TOLERANCE {
            return;
        }
        if t1 - t0 <= TIME_TOLERANCE {
            self.eval(t0);
            self.eval(t1);
            return;
        }
        if !rb.known_ab() || self.samples >= BUDGET {
            self.scan(t0, t1);
            return;
        }
        let rb = within(self.traj, rb, t0, t1);
        if let Some(k) = rb.kink {
            if depth < MAX_DEPTH {
                self.halves(t0, k, t1, hint, depth);
                return;
            }
        }
        let w = 0.5 * (t1 - t0);
        let c = t0 + w;
        // The bounds expand about one sample: the hint on the first call
        // (where the minimum usually is, and where Newton then starts), the
        // middle below; `reach` is the farthest point of the interval from it.
        let x = if depth == 0 && hint > t0 && hint < t1 {
            hint
        } else {
            c
        };
        let reach = (x - t0).max(t1 - x);
        let (sample, e, dx) = self.eval(x);
        let (v, acc) = (rb.speed_ab * MARGIN, rb.accel_ab * MARGIN);
        if self.beaten(dx - v * reach) {
            return;
        }
        if rb.kink.is_none() {
            let g1 = e.dot(&Vector2::new(sample.qd.y, sample.qd.z));
            let m = v * v + (dx + v * reach) * acc;
            let g_low = 0.5 * dx * dx - libm::fabs(g1) * reach - 0.5 * m * reach * reach;
            let floor = self.best - TOLERANCE;
            if g_low > 0.0 && 2.0 * g_low >= floor * floor {
                return;
            }
            // (Rates are finite and far from overflow: no need for hypot.)
            let rate = libm::sqrt(sample.qd.y * sample.qd.y + sample.qd.z * sample.qd.z);
            if let Some(curvature) = convexity(dx, rate, reach, (v, acc)) {
                self.newton(t0, t1, x, (sample, e, dx, rate), curvature, (v, acc));
                return;
            }
        }
        if depth >= MAX_DEPTH {
            self.eval(t0);
            self.eval(t1);
            return;
        }
        self.halves(t0, c, t1, hint, depth);
    }

    /// Search `[t0, m]` and `[m, t1]`, the one holding `hint` first, each
    /// with its own (tighter) bounds.
    fn halves(&mut self, t0: f64, m: f64, t1: f64, hint: f64, depth: u32) {
        let order = if hint >= m {
            [(m, t1), (t0, m)]
        } else {
            [(t0, m), (m, t1)]
        };
        for (a, b) in order {
            let rb = self.traj.rate_bounds(a, b);
            self.search(a, b, rb, hint, depth + 1);
        }
    }

    /// The minimum of a `g` proven convex on `[t0, t1]` (`g'' ≥ curvature`):
    /// Newton on `g'`, kept inside the bracket its signs give. The first step
    /// takes `g''` from the sample's acceleration, later ones the secant of
    /// `g'` (a trajectory's acceleration may be an interpolation; the secant
    /// is `g''` somewhere between, so never below `curvature`), and a bracket
    /// that fails to shrink is halved. Rates are taken just inside the ends
    /// (at a kink the sample at the end itself is the other piece's); an end
    /// the iteration reaches with `g'` pointing out is the minimum. A step
    /// whose end [`Nearest::certified_step`] proves within the tolerance of
    /// the minimum ends it without sampling there. `first`: the sample at
    /// `start`, `p − a`, its norm and the speed `|ṗ|` there; `(v, acc)`: the
    /// interval's speed and acceleration bounds.
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &mut self,
        t0: f64,
        t1: f64,
        start: f64,
        first: (TrajectorySample, Vector2<f64>, f64, f64),
        curvature: f64,
        (v, acc): (f64, f64),
    ) {
        let (in0, in1) = interior(t0, t1);
        let (mut lo, mut hi) = (in0, in1);
        let (mut lo_known, mut hi_known) = (false, false);
        let mut x = start.clamp(in0, in1);
        // The caller's sample serves the first step if it is where it starts.
        let mut given = (x == start).then_some(first);
        let mut previous: Option<(f64, f64)> = None;
        let mut checked_width = hi - lo;
        for iteration in 0..160u32 {
            let (sample, e, d, speed) = match given.take() {
                Some(f) => f,
                None => {
                    let (sample, e, d) = self.eval(x);
                    (sample, e, d, f64::NAN)
                }
            };
            let rate = Vector2::new(sample.qd.y, sample.qd.z);
            let g1 = e.dot(&rate);
            if g1 == 0.0 {
                return;
            }
            if g1 > 0.0 {
                if x <= in0 {
                    self.eval(t0);
                    return;
                }
                (hi, hi_known) = (x, true);
            } else {
                if x >= in1 {
                    self.eval(t1);
                    return;
                }
                (lo, lo_known) = (x, true);
            }
            let analytic = second_derivative(e, rate, &sample);
            let slope = match previous {
                // The sample's acceleration while the secant confirms it
                // (quadratic convergence); the secant where it does not.
                Some((xp, gp)) if xp != x => {
                    let secant = (g1 - gp) / (x - xp);
                    if libm::fabs(analytic - secant) <= 0.1 * libm::fabs(secant) {
                        analytic
                    } else {
                        secant
                    }
                }
                _ => analytic,
            };
            previous = Some((x, g1));
            let step = g1 / slope.max(curvature);
            let speed = if speed.is_nan() { rate.norm() } else { speed };
            let probe = ((e, d), (rate, speed), g1);
            if self.step_certified(x, step, (in0, in1), probe, curvature, (v, acc)) {
                return;
            }
            // A step this small leaves (superlinear convergence) an error of
            // its square's order: the distance moves by V·1e-18 s at most.
            // (Checked before the bracket: near the root g' is rounding,
            // and a step that rounds to nothing is not out of the bracket.)
            if libm::fabs(step) <= NEWTON_STOP {
                // The step would lower g = ½d² by ½·g''·step², the distance
                // by that over d: below a tenth of the tolerance, the sample
                // there is not needed.
                let gain = 0.5 * slope.max(curvature) * step * step;
                let last = (x - step).max(in0).min(in1);
                if last != x && gain > 0.1 * TOLERANCE * d {
                    self.eval(last);
                }
                return;
            }
            let mut next = x - step;
            if next <= lo {
                next = if lo_known { 0.5 * (lo + hi) } else { in0 };
            } else if next >= hi {
                next = if hi_known { 0.5 * (lo + hi) } else { in1 };
            }
            if iteration % 3 == 2 {
                if lo_known && hi_known && hi - lo > 0.25 * checked_width {
                    next = 0.5 * (lo + hi);
                }
                checked_width = hi - lo;
            }
            if libm::fabs(next - x) <= TIME_TOLERANCE || hi - lo <= TIME_TOLERANCE {
                self.eval(next);
                return;
            }
            x = next;
        }
    }

    /// The first Newton step from `x`, where most servo cycles end: when
    /// the bounds `rb` of `[t0, t1]` prove `g` convex there and
    /// [`Nearest::step_certified`] proves the step's end within the
    /// tolerance of its minimum, that minimum is kept and `true` returned —
    /// what [`Nearest::search`] finds on the interval from the same start
    /// (its discards cannot fire on the first sample), without its
    /// bookkeeping. `false`: not proven; `x`'s sample is kept, and
    /// [`Nearest::search`] of the interval finds its minimum.
    fn first_step(&mut self, t0: f64, t1: f64, rb: RateBounds, x: f64) -> bool {
        if rb.kink.is_some() || !rb.known_ab() {
            return false;
        }
        let (in0, in1) = interior(t0, t1);
        if !(x > in0 && x < in1) {
            return false;
        }
        let (sample, e, dx) = self.eval(x);
        let bounds = (rb.speed_ab * MARGIN, rb.accel_ab * MARGIN);
        let rate = Vector2::new(sample.qd.y, sample.qd.z);
        let speed = rate.norm();
        let Some(curvature) = convexity(dx, speed, (x - t0).max(t1 - x), bounds) else {
            return false;
        };
        let g1 = e.dot(&rate);
        if g1 == 0.0 {
            // Convex with g' = 0: `x` is the minimum.
            return true;
        }
        let slope = second_derivative(e, rate, &sample);
        let step = g1 / slope.max(curvature);
        let probe = ((e, dx), (rate, speed), g1);
        self.step_certified(x, step, (in0, in1), probe, curvature, bounds)
    }

    /// Whether Newton's step `step` from `x` inside `(in0, in1)` (`probe`:
    /// `p(x) − a` and its norm, `ṗ(x)` and its norm, `g'(x)`) is proven to
    /// end within the tolerance of the minimum of a `g` convex on the
    /// interval (`g'' ≥ curvature`): its end and the root's reach
    /// `|g'(x)|/curvature` inside the interval, and
    /// [`Nearest::certified_step`]'s bound; if so the end is kept.
    fn step_certified(
        &mut self,
        x: f64,
        step: f64,
        (in0, in1): (f64, f64),
        (e, rate, g1): Probe,
        curvature: f64,
        bounds: (f64, f64),
    ) -> bool {
        let end = x - step;
        if !(end > in0 && end < in1) {
            return false;
        }
        let reach = libm::fabs(g1) / curvature;
        x - reach > in0
            && x + reach < in1
            && self.certified_step(end, e, rate, g1, step, reach, bounds)
    }

    /// Whether the Newton step `step` from `x` (`e = p(x) − a` and `|e|`,
    /// `rate = ṗ(x)` and `|ṗ(x)|`, `g1 = g'(x)`) ends within the tolerance of the minimum of a
    /// `g` proven convex on an interval holding `x ± reach` (`reach =
    /// |g'(x)|/g''_min`, so the minimum `x*` lies within it); if so, the
    /// step's end is kept as the nearest point, unsampled.
    ///
    /// With `ρ = max(reach, |step|)`, on `[x − ρ, x + ρ]` `g'' ≥ m = (|ṗ(x)|
    /// − A·ρ)² − (|e| + V·ρ)·A`, so `g(x*) ≥ g(x) − g'(x)²/(2m)`: the minimum
    /// distance is at least `d_lo = √(|e|² − g'(x)²/m)`. The end's point is
    /// `p(x) − ṗ(x)·step` to within `½A·step²` (Taylor), so its distance is
    /// at most `d_up = |e − ṗ(x)·step| + ½A·step²`, which is kept. Accepted
    /// when `d_up − d_lo` is within half the tolerance: a step from a servo
    /// cycle's extrapolated start (~1e-7 s off) passes, and the sample
    /// Newton would take there is saved. (Squared: `d_lo ≥ d_up − ½tol`
    /// is `m·(|e|² − (d_up − ½tol)²) ≥ g'(x)²` where `d_up > ½tol`, without
    /// `d_lo`'s square root and division.)
    #[allow(clippy::too_many_arguments)]
    fn certified_step(
        &mut self,
        end: f64,
        (e, dx): (Vector2<f64>, f64),
        (rate, rate_norm): (Vector2<f64>, f64),
        g1: f64,
        step: f64,
        reach: f64,
        (v, acc): (f64, f64),
    ) -> bool {
        let rho = reach.max(libm::fabs(step));
        let speed = rate_norm - acc * rho;
        let m = speed * speed - (dx + v * rho) * acc;
        if !(speed > 0.0 && m > 0.0) {
            return false;
        }
        let moved = e - rate * step;
        let high = moved.norm() + 0.5 * acc * step * step;
        let floor = high - 0.5 * TOLERANCE;
        // NaN anywhere fails both comparisons.
        if !(floor <= 0.0 || m * (dx * dx - floor * floor) >= g1 * g1) {
            return false;
        }
        if high < self.best {
            self.best = high;
            self.time = end;
            self.point = self.actual + moved;
        }
        true
    }

    /// Dense scan of `[t0, t1]` with every local minimum refined.
    fn scan(&mut self, t0: f64, t1: f64) {
        let (traj, actual) = (self.traj, self.actual);
        let value = move |s: f64| (ab(&traj.sample(s)) - actual).norm();
        dense_scan(t0, t1, &mut |s| self.eval(s).2, &value);
    }
}

/// Where Newton's iterates on `[t0, t1]` stay: just inside the ends (at a
/// kink the sample at the end itself is the other piece's).
#[inline]
fn interior(t0: f64, t1: f64) -> (f64, f64) {
    let mid = 0.5 * (t0 + t1);
    (
        (t0 + 2.0 * TIME_TOLERANCE).min(mid),
        (t1 - 2.0 * TIME_TOLERANCE).max(mid),
    )
}

/// `g'' = ṗ·ṗ + (p − a)·p̈` at a sample (`e = p − a`, `rate = ṗ`).
#[inline]
fn second_derivative(e: Vector2<f64>, rate: Vector2<f64>, sample: &TrajectorySample) -> f64 {
    rate.dot(&rate) + e.dot(&Vector2::new(sample.qdd.y, sample.qdd.z))
}

/// The least `g''` on an interval whose points are all within `reach` of a
/// sample at distance `dx` from the pose and speed `rate` (`|ṗ|`) there,
/// under speed and acceleration bounds `(v, acc)`, if it is positive (`g`
/// then convex there): `(|ṗ| − A·reach)² − (|e| + V·reach)·A`, since
/// `|ṗ(s)| ≥ |ṗ| − A·reach` and `|p(s) − a| ≤ |e| + V·reach`.
fn convexity(dx: f64, rate: f64, reach: f64, (v, acc): (f64, f64)) -> Option<f64> {
    let speed = rate - acc * reach;
    let curvature = speed * speed - (dx + v * reach) * acc;
    (speed > 0.0 && curvature > 0.0).then_some(curvature)
}

/// `rb`, bounds of an interval holding `[t0, t1]`, for `[t0, t1]` itself:
/// with `kink` inside it or `None`. A wider interval's bounds name its first
/// kink, which may lie outside this one while a later one lies inside: then
/// the trajectory is asked again.
fn within<T: Trajectory + ?Sized>(traj: &T, rb: RateBounds, t0: f64, t1: f64) -> RateBounds {
    let rb = match rb.kink {
        Some(k) if !(k > t0 && k < t1) => traj.rate_bounds(t0, t1),
        _ => rb,
    };
    RateBounds {
        kink: rb.kink.filter(|&k| k > t0 && k < t1),
        ..rb
    }
}

/// The dense scan of `[t0, t1]`, every [`SCAN_STEP`] s, with every local
/// minimum of the scan refined by golden section on `value`: `keep` samples
/// (and records) at each grid point and at each refined minimum.
fn dense_scan(t0: f64, t1: f64, keep: &mut impl FnMut(f64) -> f64, value: &impl Fn(f64) -> f64) {
    let n = libm::ceil((t1 - t0) / SCAN_STEP).clamp(1.0, 1e7) as u32;
    let h = (t1 - t0) / f64::from(n);
    let at = |k: u32| if k >= n { t1 } else { t0 + f64::from(k) * h };
    let (mut before, mut here) = (f64::INFINITY, keep(t0));
    for k in 0..=n {
        let next = if k < n {
            keep(at(k + 1))
        } else {
            f64::INFINITY
        };
        // A plateau's first sample only: a path standing still is one
        // minimum, not thousands.
        if here < before && here <= next {
            let (a, b) = (at(k.saturating_sub(1)), at((k + 1).min(n)));
            keep(golden(a, b, &mut |s| value(s)));
        }
        before = here;
        here = next;
    }
}

/// Golden-section minimum of `f` on `[a, b]`.
fn golden(mut a: f64, mut b: f64, f: &mut impl FnMut(f64) -> f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_8;
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    let mut guard = 0;
    while b - a > TIME_TOLERANCE && guard < 200 {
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

/// The least of `sign·z(s)` over an interval: the same branch and bound in
/// one dimension (`sign` = 1 for the lowest z, −1 for the highest).
struct Extreme<'a, T: ?Sized> {
    traj: &'a T,
    sign: f64,
    best: f64,
    time: f64,
    samples: u32,
}

impl<'a, T: Trajectory + ?Sized> Extreme<'a, T> {
    fn new(traj: &'a T, sign: f64) -> Self {
        Self {
            traj,
            sign,
            best: f64::INFINITY,
            time: 0.0,
            samples: 0,
        }
    }

    fn eval(&mut self, s: f64) -> TrajectorySample {
        self.samples = self.samples.saturating_add(1);
        let sample = self.traj.sample(s);
        let f = self.sign * sample.q.z();
        if f < self.best {
            self.best = f;
            self.time = s;
        }
        sample
    }

    fn search(&mut self, t0: f64, t1: f64, rb: RateBounds, depth: u32) {
        if t1 - t0 <= TIME_TOLERANCE {
            self.eval(t0);
            self.eval(t1);
            return;
        }
        if !rb.known_z() || self.samples >= BUDGET {
            self.scan(t0, t1);
            return;
        }
        let rb = within(self.traj, rb, t0, t1);
        if let Some(k) = rb.kink {
            if depth < MAX_DEPTH {
                self.halves(t0, k, t1, depth);
                return;
            }
        }
        let w = 0.5 * (t1 - t0);
        let c = t0 + w;
        let sample = self.eval(c);
        let (v, acc) = (rb.speed_z * MARGIN, rb.accel_z * MARGIN);
        let (f, f1) = (self.sign * sample.q.z(), self.sign * sample.qd.x);
        if f - v * w >= self.best - TOLERANCE {
            return;
        }
        if rb.kink.is_none() {
            if f - libm::fabs(f1) * w - 0.5 * acc * w * w >= self.best - TOLERANCE {
                return;
            }
            // Monotone: the least value is at an end.
            if libm::fabs(f1) - acc * w > 0.0 {
                self.eval(if f1 > 0.0 { t0 } else { t1 });
                return;
            }
        }
        if depth >= MAX_DEPTH {
            self.eval(t0);
            self.eval(t1);
            return;
        }
        self.halves(t0, c, t1, depth);
    }

    fn halves(&mut self, t0: f64, m: f64, t1: f64, depth: u32) {
        for (a, b) in [(t0, m), (m, t1)] {
            let rb = self.traj.rate_bounds(a, b);
            self.search(a, b, rb, depth + 1);
        }
    }

    fn scan(&mut self, t0: f64, t1: f64) {
        let (traj, sign) = (self.traj, self.sign);
        let value = move |s: f64| sign * traj.sample(s).q.z();
        dense_scan(t0, t1, &mut |s| sign * self.eval(s).q.z(), &value);
    }
}

/// The exact least or greatest z of `[t0, t1]` and where: `(z, time)`.
fn z_extreme<T: Trajectory + ?Sized>(
    traj: &T,
    t0: f64,
    t1: f64,
    rb: RateBounds,
    sign: f64,
) -> (f64, f64) {
    let mut x = Extreme::new(traj, sign);
    x.search(t0, t1, rb, 0);
    (sign * x.best, x.time)
}

/// The window `[lo, hi]` around `t`, or `None` for a non-finite pose or
/// trajectory.
fn window<T: Trajectory + ?Sized>(traj: &T, t: f64, actual: &Pose) -> Option<(f64, f64, f64)> {
    let duration = traj.duration();
    if !actual.is_finite() || !duration.is_finite() {
        return None;
    }
    let t = if t.is_finite() {
        t.clamp(0.0, duration)
    } else {
        0.0
    };
    Some((t, (t - WINDOW).max(0.0), (t + WINDOW).min(duration)))
}

fn assemble(
    actual: &Pose,
    nearest: Vector2<f64>,
    time_ab: f64,
    zmin: f64,
    zmax: f64,
) -> PathDistance {
    let z = actual.z();
    // max/min, not clamp: never a panic, whatever the bounds.
    let nearest_z = z.max(zmin).min(zmax);
    let a = Vector2::new(actual.alpha(), actual.beta());
    PathDistance {
        z: libm::fabs(nearest_z - z),
        ab: (nearest - a).norm(),
        error_z: nearest_z - z,
        error_ab: nearest - a,
        time_ab,
    }
}

/// The z interval of the window, exact where the actual z lies outside what
/// `known` (z values of the window already seen) spans: `(zmin, zmax)`.
fn z_range<T: Trajectory + ?Sized>(
    traj: &T,
    z: f64,
    known: (f64, f64),
    mut exact: impl FnMut(&T, f64) -> f64,
) -> (f64, f64) {
    let (lo, hi) = known;
    if z < lo {
        (exact(traj, 1.0).min(lo), hi)
    } else if z > hi {
        (lo, exact(traj, -1.0).max(hi))
    } else {
        (lo, hi)
    }
}

/// The distance from `actual` to the path of `trajectory` near time `t`: the
/// minima over the window, each within [`TOLERANCE`].
pub fn path_distance<T: Trajectory + ?Sized>(
    trajectory: &T,
    t: f64,
    actual: &Pose,
) -> PathDistance {
    let Some((t, lo, hi)) = window(trajectory, t, actual) else {
        return PathDistance::infinite(t);
    };
    let rb = trajectory.rate_bounds(lo, hi);
    let a = Vector2::new(actual.alpha(), actual.beta());
    let mut near = Nearest::new(trajectory, a, t);
    near.search(lo, hi, rb, t, 0);
    let nearest = near.point;
    let (z_lo, z_hi) = (trajectory.sample(lo).q.z(), trajectory.sample(hi).q.z());
    let known = (z_lo.min(z_hi), z_lo.max(z_hi));
    let (zmin, zmax) = z_range(trajectory, actual.z(), known, |traj, sign| {
        z_extreme(traj, lo, hi, rb, sign).0
    });
    assemble(actual, nearest, near.time, zmin, zmax)
}

/// One cell of a [`PathIndex`]: what the search needs of `[t0, t1]` without
/// sampling it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathCell {
    /// Start, s.
    pub t0: f64,
    /// End, s.
    pub t1: f64,
    /// The (α, β) point at the cell's middle.
    pub centre: Vector2<f64>,
    /// No point of the cell is farther from `centre` than this, rad.
    pub radius: f64,
    /// The (α, β) rate at the middle, rad/s.
    pub tangent: Vector2<f64>,
    /// No point of the cell is farther than this from the tangent segment
    /// `centre + tangent·u`, `|u| ≤ (t1 − t0)/2` (Taylor: `A·u²/2`; infinite
    /// across a kink), rad.
    pub bend: f64,
    /// The least z of the cell, m, and its time, s.
    pub zmin: (f64, f64),
    /// The greatest z of the cell, m, and its time, s.
    pub zmax: (f64, f64),
    /// The trajectory's rate bounds over the cell.
    pub bounds: RateBounds,
    /// Whether the velocity is continuous from the previous cell into this
    /// one (no kink at `t0`).
    pub joins_previous: bool,
    /// In the first cell of each [`GROUP`] of cells (`k` a multiple of it,
    /// the last group whole or not at all): no point of the group's cells
    /// is farther than `group_radius` from `group_centre`, rad; elsewhere
    /// infinite. A full pass discards a far group by it without loading
    /// its other cells.
    pub group_centre: Vector2<f64>,
    /// See [`PathCell::group_centre`], rad.
    pub group_radius: f64,
}

impl PathCell {
    /// The cell `[t0, t1]` of `trajectory`.
    pub fn new<T: Trajectory + ?Sized>(trajectory: &T, t0: f64, t1: f64) -> Self {
        let bounds = trajectory.rate_bounds(t0, t1);
        let c = 0.5 * (t0 + t1);
        let half = 0.5 * (t1 - t0);
        let (radius, bend) = if bounds.known_ab() {
            (
                bounds.speed_ab * MARGIN * half,
                if bounds.kink.is_none() {
                    0.5 * bounds.accel_ab * MARGIN * half * half
                } else {
                    f64::INFINITY
                },
            )
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        let middle = trajectory.sample(c);
        // A z standing still (speed bound zero) is the middle's all over the
        // cell: where the searches put both extremes, unless a kink splits
        // the cell first.
        let still = bounds.known_z() && bounds.speed_z == 0.0 && bounds.kink.is_none();
        let (zmin, zmax) = if still {
            ((middle.q.z(), c), (middle.q.z(), c))
        } else {
            (
                z_extreme(trajectory, t0, t1, bounds, 1.0),
                z_extreme(trajectory, t0, t1, bounds, -1.0),
            )
        };
        Self {
            t0,
            t1,
            centre: ab(&middle),
            radius,
            tangent: Vector2::new(middle.qd.y, middle.qd.z),
            bend,
            zmin,
            zmax,
            bounds,
            joins_previous: false,
            group_centre: ab(&middle),
            group_radius: f64::INFINITY,
        }
    }

    /// Whether every point of this cell's group ([`PathCell::group_centre`])
    /// is at least `d` from `a`: then each of its cells is
    /// [`PathCell::beyond`] `d`, and bounds no lower than `d`
    /// ([`PathCell::bound_within`] keeps a cap ≤ `d`), as `|a − cₖ| ≥
    /// |a − c| − |cₖ − c| ≥ d + rₖ`.
    #[inline]
    fn group_beyond(&self, a: Vector2<f64>, d: f64) -> bool {
        let first = d + self.group_radius;
        first <= 0.0 || (a - self.group_centre).norm_squared() >= first * first
    }

    /// Whether every point of the cell is at least `d` from `a` — what
    /// [`PathCell::lower_bound`] `≥ d` says, without its square roots.
    pub fn beyond(&self, a: Vector2<f64>, d: f64) -> bool {
        let e = a - self.centre;
        let first = d + self.radius;
        if first <= 0.0 || e.norm_squared() >= first * first {
            return true;
        }
        if self.bend.is_infinite() {
            return false;
        }
        let second = d + self.bend;
        second <= 0.0 || self.off_tangent(e).norm_squared() >= second * second
    }

    /// `e = a − centre` less its nearest point on the tangent segment
    /// `tangent·u`, `|u| ≤ (t1 − t0)/2`.
    fn off_tangent(&self, e: Vector2<f64>) -> Vector2<f64> {
        let half = 0.5 * (self.t1 - self.t0);
        let tt = self.tangent.norm_squared();
        let u = if tt > 0.0 {
            (e.dot(&self.tangent) / tt).max(-half).min(half)
        } else {
            0.0
        };
        e - self.tangent * u
    }

    /// `min(cap, lower_bound(a))`, without square roots where the centre's
    /// squared distance already shows `lower_bound(a) ≥ cap` (a full pass
    /// keeps only the least bound, which most cells cannot lower).
    pub fn bound_within(&self, a: Vector2<f64>, cap: f64) -> f64 {
        let reach = cap + self.radius;
        if reach > 0.0 && (a - self.centre).norm_squared() >= reach * reach {
            return cap;
        }
        cap.min(self.lower_bound(a))
    }

    /// A lower bound of the distance from `a` to every point of the cell:
    /// the better of the centre's (`|centre − a| − radius`) and the tangent
    /// segment's (its distance to `a` less `bend`), rad.
    pub fn lower_bound(&self, a: Vector2<f64>) -> f64 {
        let e = a - self.centre;
        let first = e.norm() - self.radius;
        if self.bend.is_infinite() {
            return first;
        }
        first.max(self.off_tangent(e).norm() - self.bend)
    }
}

/// A trajectory cut into cells of equal width `[k·width, (k+1)·width]`
/// (the last one ends at the duration), for the incremental search.
#[derive(Clone, Copy, Debug)]
pub struct PathIndex<'a> {
    cells: &'a [PathCell],
    width: f64,
    /// Cells per second, `1/width`.
    rate: f64,
}

impl<'a> PathIndex<'a> {
    /// An index over `cells`, filled by [`PathIndex::fill`] with `width`.
    pub fn new(cells: &'a [PathCell], width: f64) -> Self {
        Self {
            cells,
            width,
            rate: 1.0 / width,
        }
    }

    /// How many cells of `width` a trajectory of `duration` needs.
    pub fn cell_count(duration: f64, width: f64) -> usize {
        if duration.is_finite() && width > 0.0 {
            (libm::ceil(duration / width) as usize).max(1)
        } else {
            1
        }
    }

    /// Fill `cells` for `trajectory` (as many as it holds, normally
    /// [`PathIndex::cell_count`]).
    pub fn fill<T: Trajectory + ?Sized>(trajectory: &T, width: f64, cells: &mut [PathCell]) {
        let duration = trajectory.duration();
        let n = cells.len();
        let mut previous: Option<f64> = None;
        for (k, cell) in cells.iter_mut().enumerate() {
            let t0 = k as f64 * width;
            let t1 = if k + 1 == n {
                duration
            } else {
                ((k + 1) as f64 * width).min(duration)
            };
            *cell = PathCell::new(trajectory, t0, t1);
            // No kink between the two cells' middles: none at their boundary.
            let middle = 0.5 * (t0 + t1);
            cell.joins_previous = match previous {
                Some(p) => trajectory.rate_bounds(p, middle).kink.is_none(),
                None => true,
            };
            previous = Some(middle);
        }
        // Each whole group's centre (its middle cell's) and radius, with a
        // relative margin for the rounding of the distances.
        for group in cells.chunks_exact_mut(GROUP) {
            let Some(centre) = group.get(GROUP / 2).map(|c| c.centre) else {
                continue;
            };
            let radius = group.iter().fold(0.0, |r: f64, cell| {
                r.max((cell.centre - centre).norm() + cell.radius)
            });
            if let Some(head) = group.first_mut() {
                head.group_centre = centre;
                head.group_radius = radius * MARGIN;
            }
        }
    }

    /// The cell holding time `s` (the first or last for a time outside).
    fn cell_of(&self, s: f64) -> usize {
        // Truncation is the floor for s ≥ 0 (and saturates); a product
        // rounded across a boundary is moved to the cell whose span, as
        // [`PathIndex::fill`] computes it, holds `s`: a multiplication, not
        // a division, no load of the cell, and i64 conversions (one
        // instruction each, where usize's take several).
        let last = self.cells.len().saturating_sub(1) as i64;
        let k = if s > 0.0 { (s * self.rate) as i64 } else { 0 }.min(last);
        let start = k as f64 * self.width;
        let k = if k > 0 && s < start {
            k - 1
        } else if k < last && s > (k + 1) as f64 * self.width {
            k + 1
        } else {
            k
        };
        usize::try_from(k).unwrap_or(0)
    }

    /// [`PathIndex::cell_of`] for a time that moves little from cycle to
    /// cycle: `cached`, the last answer, while `s` lies strictly inside
    /// that cell (the one cell holding it, so `cell_of`'s answer too), else
    /// `cell_of`, kept in `cached`.
    #[inline]
    fn cell_near(&self, s: f64, cached: &mut usize) -> usize {
        match self.cells.get(*cached) {
            Some(cell) if s > cell.t0 && s < cell.t1 => *cached,
            _ => {
                *cached = self.cell_of(s);
                *cached
            }
        }
    }

    /// Bounds over cells `first..=last` clipped to `[c0, c1]`: the cells'
    /// own where they join without a kink inside the clipped span, else the
    /// trajectory's.
    fn union_bounds<T: Trajectory + ?Sized>(
        &self,
        trajectory: &T,
        first: usize,
        last: usize,
        c0: f64,
        c1: f64,
    ) -> RateBounds {
        let mut rb = RateBounds::STILL;
        for (k, cell) in self.cells.iter().enumerate().take(last + 1).skip(first) {
            if cell.bounds.kink.is_some() || (k > first && !cell.joins_previous) {
                return trajectory.rate_bounds(c0, c1);
            }
            rb = rb.max(cell.bounds);
        }
        rb
    }

    /// [`path_distance`]'s answer, from the cells; `hint` is where to start
    /// (the previous cycle's `time_ab`). `trajectory` must be the one the
    /// cells were filled from. A run calls [`PathIndex::track`] instead,
    /// which keeps what one cycle proved for the next.
    pub fn distance<T: Trajectory + ?Sized>(
        &self,
        trajectory: &T,
        t: f64,
        actual: &Pose,
        hint: f64,
    ) -> PathDistance {
        let mut track = PathTrack::new();
        track.hint = hint;
        track.previous_hint = hint;
        self.track(trajectory, t, actual, &mut track)
    }

    /// [`PathIndex::distance`] for consecutive cycles of a run: `track`
    /// carries the last nearest time and a proven lower bound of the
    /// distance from a reference pose to the cells away from the nearest
    /// point.
    ///
    /// The cell holding the last nearest time and its two neighbours are
    /// searched as one interval first (usually one convex basin, so a few
    /// Newton steps), which gives `d*`. Every other cell of the window must
    /// then be discarded or searched. A full pass bounds each cell by its
    /// centre and radius, `|centre − a| − radius` (a whole [`GROUP`] of
    /// cells at once by the group's, where that is no less than both `d*`
    /// and the least bound so far: its cells would change neither), and keeps the least
    /// bound `L` of those more than [`HOLE`] cells from the basin, over the
    /// window and [`AHEAD`] cells past it, at the pose `a₀` of that pass.
    /// A later cycle's pose `a` is then at least `L − |a − a₀|` from all of
    /// them (triangle inequality), so while that exceeds its own `d*` and
    /// its window lies inside them, only the cells near the basin are
    /// bounded one by one; otherwise the pass is made again.
    pub fn track<T: Trajectory + ?Sized>(
        &self,
        trajectory: &T,
        t: f64,
        actual: &Pose,
        track: &mut PathTrack,
    ) -> PathDistance {
        let Some((t, lo, hi)) = window(trajectory, t, actual) else {
            track.valid = false;
            return PathDistance::infinite(t);
        };
        if self.cells.is_empty() {
            return path_distance(trajectory, t, actual);
        }
        let a = Vector2::new(actual.alpha(), actual.beta());
        // Start where the nearest point is heading: the last nearest time
        // moved on by its last step (one Newton step fewer at a servo rate).
        let last_time = track.hint;
        let ahead = track.hint + (track.hint - track.previous_hint);
        let hint = if ahead.is_finite() {
            ahead.max(lo).min(hi)
        } else if track.hint.is_finite() {
            track.hint.max(lo).min(hi)
        } else {
            t
        };
        let mut near = Nearest::new(trajectory, a, hint);
        let first = self.cell_near(lo, &mut track.cells.0);
        let last = self.cell_near(hi, &mut track.cells.1);
        let start = self.cell_near(hint, &mut track.cells.2);
        let (b0, b1) = (start.saturating_sub(1).max(first), (start + 1).min(last));
        let clip = |cell: &PathCell| (cell.t0.max(lo), cell.t1.min(hi));
        if let (Some(p), Some(q)) = (self.cells.get(b0), self.cells.get(b1)) {
            let (c0, c1) = (p.t0.max(lo), q.t1.min(hi));
            // The basin's bounds change only with its cells (or its clipping).
            let key = (b0, b1, c0, c1);
            if track.basin != key {
                track.basin = key;
                track.basin_bounds = self.union_bounds(trajectory, b0, b1, c0, c1);
            }
            if !near.first_step(c0, c1, track.basin_bounds, hint) {
                near.search(c0, c1, track.basin_bounds, hint, 0);
            }
        }
        let visit = |near: &mut Nearest<'_, T>, cell: &PathCell| {
            if !cell.beyond(a, near.best - TOLERANCE) {
                let (c0, c1) = clip(cell);
                near.search(c0, c1, cell.bounds, hint, 0);
            }
        };
        let kept = track.valid
            && track.cover.0 <= first
            && track.cover.1 >= last
            && near.beaten_after(track.bound, a - track.reference);
        if kept {
            // Only the cells the bound leaves out — and not those either
            // while their own bound, from the cycle that last visited the
            // same set, still proves them beaten (triangle inequality).
            let (h0, h1) = (track.hole.0.max(first), track.hole.1.min(last));
            let key = (h0, h1, b0, b1);
            let carried = track.near_cells == key
                && near.beaten_after(track.near_bound, a - track.near_reference);
            if !carried {
                let before = self.cells.get(h0..b0.max(h0).min(h1 + 1));
                let after = self.cells.get((b1 + 1).max(h0)..h1 + 1);
                let mut bound = f64::INFINITY;
                for cell in before.into_iter().chain(after).flatten() {
                    visit(&mut near, cell);
                    bound = cell.bound_within(a, bound);
                }
                (track.near_cells, track.near_reference, track.near_bound) = (key, a, bound);
            }
        } else {
            let hole = (b0.saturating_sub(HOLE), b1 + HOLE);
            let end = (last + AHEAD).min(self.cells.len() - 1);
            let mut bound = f64::INFINITY;
            // Outward from the basin: the cells nearest it in time are
            // usually the nearest in (α, β), so the least bound and `d*` come
            // first and most cells after them are discarded by their centre
            // alone (in time order half of them lowered the bound in turn,
            // each with its square roots, in one chain). The least bound is
            // the same in any order.
            // A whole group at least as far as both the best point and the
            // least bound so far changes neither: it is passed over by its
            // head ([`PathCell::group_beyond`]).
            let cell_at = |k: usize, near: &mut Nearest<'_, T>, bound: &mut f64| {
                if let Some(cell) = self.cells.get(k) {
                    if k <= last {
                        visit(near, cell);
                    }
                    if k < hole.0 || k > hole.1 {
                        *bound = cell.bound_within(a, *bound);
                    }
                }
            };
            let far = |head: usize, near: &Nearest<'_, T>, bound: f64| {
                self.cells
                    .get(head)
                    .is_some_and(|g| g.group_beyond(a, bound.max(near.best - TOLERANCE)))
            };
            let mut k = b0;
            while k > first {
                if k % GROUP == 0 && k - GROUP >= first && far(k - GROUP, &near, bound) {
                    k -= GROUP;
                } else {
                    k -= 1;
                    cell_at(k, &mut near, &mut bound);
                }
            }
            let mut k = b1 + 1;
            while k <= end {
                if k % GROUP == 0 && k + GROUP - 1 <= end && far(k, &near, bound) {
                    k += GROUP;
                } else {
                    cell_at(k, &mut near, &mut bound);
                    k += 1;
                }
            }
            *track = PathTrack {
                reference: a,
                bound,
                cover: (first, end),
                hole,
                valid: true,
                passes: track.passes + 1,
                ..*track
            };
        }
        track.previous_hint = last_time;
        track.hint = near.time;
        track.samples += u64::from(near.samples);
        let (zmin, zmax) = self.z_window(trajectory, actual.z(), lo, hi, first, last, track);
        assemble(actual, near.point, near.time, zmin, zmax)
    }

    /// The z interval of the window (exact where the actual z is outside
    /// it): the cells wholly inside (kept in `track` while the window's
    /// cells are the same), and the two cut ones.
    #[allow(clippy::too_many_arguments)]
    fn z_window<T: Trajectory + ?Sized>(
        &self,
        trajectory: &T,
        z: f64,
        lo: f64,
        hi: f64,
        first: usize,
        last: usize,
        track: &mut PathTrack,
    ) -> (f64, f64) {
        if track.z_cells != (first, last) {
            // The inner cells are `first + 1 .. last`. A window that slid
            // forward keeps its extremes while the cells holding them are
            // still inside, and adds the cells that came in; else all again.
            let (f, l) = track.z_cells;
            let (at_min, at_max) = track.z_at;
            let slid = f != usize::MAX
                && first >= f
                && last >= l
                && track.z_inner.0 <= track.z_inner.1
                && at_min > first
                && at_max > first;
            let (mut inner, mut at, from) = if slid {
                (track.z_inner, track.z_at, l.max(first + 1))
            } else {
                ((f64::INFINITY, f64::NEG_INFINITY), (0, 0), first + 1)
            };
            if let Some(cells) = self.cells.get(from..last.max(from)) {
                // Ties go to the later cell, which stays inside longest: a
                // path standing still in z slides without a rescan.
                for (k, cell) in (from..).zip(cells) {
                    if cell.zmin.0 <= inner.0 {
                        (inner.0, at.0) = (cell.zmin.0, k);
                    }
                    if cell.zmax.0 >= inner.1 {
                        (inner.1, at.1) = (cell.zmax.0, k);
                    }
                }
            }
            track.z_cells = (first, last);
            track.z_inner = inner;
            track.z_at = at;
        }
        let mut known = track.z_inner;
        if known.0 > known.1 {
            // Too short a window for inner cells: one z it takes.
            let z = trajectory.sample(lo).q.z();
            known = (z, z);
        }
        let ends = [
            self.cells.get(first),
            self.cells.get(last).filter(|_| last != first),
        ];
        let clip = |cell: &PathCell| (cell.t0.max(lo), cell.t1.min(hi));
        let held = |cell: &PathCell, sign: f64| {
            let (c0, c1) = clip(cell);
            let x = if sign > 0.0 { cell.zmin } else { cell.zmax };
            // A cell whose z stands still holds its z wherever it is cut.
            (cell.bounds.speed_z == 0.0 || x.1 >= c0 && x.1 <= c1).then_some(x.0)
        };
        for cell in ends.iter().flatten() {
            if let Some(z) = held(cell, 1.0) {
                known.0 = known.0.min(z);
            }
            if let Some(z) = held(cell, -1.0) {
                known.1 = known.1.max(z);
            }
        }
        if z >= known.0 && z <= known.1 {
            return known;
        }
        let sign = if z < known.0 { 1.0 } else { -1.0 };
        let mut best = if sign > 0.0 { known.0 } else { known.1 };
        for cell in ends.iter().flatten() {
            let extreme = match held(cell, sign) {
                Some(z) => z,
                None => {
                    let (c0, c1) = clip(cell);
                    z_extreme(trajectory, c0, c1, cell.bounds, sign).0
                }
            };
            best = if sign > 0.0 {
                best.min(extreme)
            } else {
                best.max(extreme)
            };
        }
        if sign > 0.0 {
            (best, known.1)
        } else {
            (known.0, best)
        }
    }
}

/// Cells of a group a full pass of [`PathIndex::track`] can pass over
/// whole ([`PathCell::group_centre`]).
pub const GROUP: usize = 8;
/// Cells on each side of the basin that [`PathIndex::track`] bounds one by
/// one rather than through its kept bound.
pub const HOLE: usize = 2;
/// Cells past the window a full pass of [`PathIndex::track`] bounds too, so
/// its bound serves while the window slides.
pub const AHEAD: usize = 5;

/// What [`PathIndex::track`] carries from one cycle to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathTrack {
    /// The last nearest time, s: where the next search starts.
    pub hint: f64,
    /// The nearest time before it, s.
    pub previous_hint: f64,
    /// Full passes over the window's cells so far (the rest of the cycles
    /// kept the bound).
    pub passes: u64,
    /// Trajectory samples the (α, β) searches have taken so far (the z
    /// interval's aside).
    pub samples: u64,
    /// The last cells of the window's ends and of the hint
    /// ([`PathIndex::cell_near`]).
    cells: (usize, usize, usize),
    /// The (α, β) pose of the last full pass.
    reference: Vector2<f64>,
    /// No point of the cells `cover` outside `hole` is nearer to
    /// `reference` than this, rad.
    bound: f64,
    cover: (usize, usize),
    hole: (usize, usize),
    valid: bool,
    /// The window's cells whose inner z range is kept, and that range.
    z_cells: (usize, usize),
    z_inner: (f64, f64),
    /// The cells holding `z_inner`'s least and greatest z.
    z_at: (usize, usize),
    /// The basin's cells and clipped span, and their rate bounds.
    basin: (usize, usize, f64, f64),
    basin_bounds: RateBounds,
    /// The hole's cells bounded one by one (window-clipped hole, basin), the
    /// pose they were bounded from, and no point of them nearer to it than
    /// `near_bound`, rad: while the same cells are left out and the pose has
    /// moved less than the margin, they need no visit.
    near_cells: (usize, usize, usize, usize),
    near_reference: Vector2<f64>,
    near_bound: f64,
}

impl PathTrack {
    /// Nothing carried: the first cycle makes a full pass.
    pub fn new() -> Self {
        Self {
            hint: 0.0,
            previous_hint: 0.0,
            passes: 0,
            samples: 0,
            cells: (usize::MAX, usize::MAX, usize::MAX),
            reference: Vector2::zeros(),
            bound: f64::NEG_INFINITY,
            cover: (0, 0),
            hole: (0, 0),
            valid: false,
            z_cells: (usize::MAX, usize::MAX),
            z_inner: (f64::INFINITY, f64::NEG_INFINITY),
            z_at: (0, 0),
            basin: (usize::MAX, usize::MAX, f64::NAN, f64::NAN),
            basin_bounds: RateBounds::UNKNOWN,
            near_cells: (usize::MAX, usize::MAX, usize::MAX, usize::MAX),
            near_reference: Vector2::zeros(),
            near_bound: f64::NEG_INFINITY,
        }
    }
}

impl Default for PathTrack {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::ThesisTrajectory;

    /// `cell_of` multiplies by the cell rate, whose rounding can put a time
    /// at a boundary in the neighbouring cell: the cell it returns always
    /// holds the time (as `fill` computes the spans), for widths whose
    /// reciprocal is not exact, at every boundary and one ulp either side.
    #[test]
    fn the_cell_of_a_time_holds_it() {
        let t = ThesisTrajectory::Trajectory2;
        let blank = PathCell::new(&t, 0.0, 0.0);
        let mut storage = [blank; 1500];
        for width in [0.02, 0.03, 0.007, 0.1 / 3.0] {
            let n = PathIndex::cell_count(t.duration(), width);
            let Some(cells) = storage.get_mut(..n) else {
                panic!("{n} cells");
            };
            PathIndex::fill(&t, width, cells);
            let index = PathIndex::new(cells, width);
            for k in 0..=n {
                let boundary = k as f64 * width;
                for s in [boundary.next_down(), boundary, boundary.next_up()] {
                    let cell = &cells[index.cell_of(s)];
                    let inside = s >= cell.t0 && s <= cell.t1;
                    let outside = (s < 0.0 && cell.t0 == 0.0)
                        || (s > t.duration() && cell.t1 == t.duration());
                    assert!(
                        inside || outside,
                        "width {width}: {s} in [{}, {}]",
                        cell.t0,
                        cell.t1
                    );
                }
            }
        }
    }

    /// A cell's z extremes are the searches' (a cell whose z stands still
    /// takes them from its middle sample without searching).
    #[test]
    fn a_cells_z_extremes_are_the_searches() {
        let width = 0.02;
        for t in ThesisTrajectory::ALL {
            let n = PathIndex::cell_count(t.duration(), width);
            for k in 0..n {
                let (t0, t1) = (k as f64 * width, ((k + 1) as f64 * width).min(t.duration()));
                let cell = PathCell::new(&t, t0, t1);
                let rb = t.rate_bounds(t0, t1);
                assert_eq!(cell.zmin, z_extreme(&t, t0, t1, rb, 1.0), "{t:?} cell {k}");
                assert_eq!(cell.zmax, z_extreme(&t, t0, t1, rb, -1.0), "{t:?} cell {k}");
            }
        }
    }

    /// A group's radius bounds the distance from its centre of every point
    /// of its cells (sampled densely), so a full pass may pass a far group
    /// over; a group cut short at the end of the cells has none.
    #[test]
    fn a_group_holds_every_point_of_its_cells() {
        let width = 0.02;
        for t in ThesisTrajectory::ALL {
            let blank = PathCell::new(&t, 0.0, 0.0);
            let n = PathIndex::cell_count(t.duration(), width);
            let mut cells = [blank; 1024];
            let Some(cells) = cells.get_mut(..n) else {
                panic!("{n} cells");
            };
            PathIndex::fill(&t, width, cells);
            let mut groups = 0;
            for (k, head) in cells.iter().enumerate() {
                let whole = k % GROUP == 0 && k + GROUP <= n;
                if !whole {
                    assert!(head.group_radius.is_infinite(), "{t:?} cell {k}");
                    continue;
                }
                // Finite where its cells' radii are.
                let known = cells[k..k + GROUP].iter().all(|c| c.radius.is_finite());
                assert_eq!(head.group_radius.is_finite(), known, "{t:?} group {k}");
                groups += 1;
                let (t0, t1) = (head.t0, cells[k + GROUP - 1].t1);
                for i in 0..=400 {
                    let s = t0 + (t1 - t0) * i as f64 / 400.0;
                    let d = (ab(&t.sample(s)) - head.group_centre).norm();
                    assert!(d <= head.group_radius, "{t:?} group {k} at {s}: {d}");
                }
            }
            assert_eq!(groups, n / GROUP);
        }
    }
}
