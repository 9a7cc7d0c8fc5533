//! Planned trajectories from G-code (`std`): moves from [`crate::gcode`]
//! become one trajectory under the machine's [`MotionLimits`] in pose space
//! **and in leg space**.
//!
//! Each move is a straight line in `(z, α, β)`, `q = q₀ + u·Δq`, its path
//! parameter `u ∈ [0, 1]` measured at the tool point [`PlanOptions::tool_length`]
//! below the platform centre (path length `|W Δq|`, `W = diag(1, d, d)`:
//! the tool point's displacement for small tilts). A move's speed limit is
//! the smallest of the programmed feed (`1/T_nominal`), each pose
//! coordinate's speed limit and each leg's through the exact Jacobian
//! (`|J(q(u))·Δq|·u̇ ≤ v_leg` on 17 points of the move, and `u̇²·|l''(u)|`
//! within a tenth of the leg acceleration limit); its acceleration the
//! smallest of the pose acceleration limits and what each leg's leaves
//! beside its curvature term `l''(u)·u̇²`. Rapids (`G0`) go as fast as
//! these limits allow.
//!
//! **Look-ahead.** Under `G64` consecutive moves meet at a junction speed
//! instead of stopping. The corner is blended by superposition (as
//! LinuxCNC's parabolic blend): over the blend time τ the ending move's rate
//! ramps linearly to zero while the next one's ramps up from zero, so the
//! velocity turns linearly from `v·ê₁` to `v·ê₂` and the tool point runs on a
//! parabola that leaves the corner by at most `τ·v·|W e|/8`, `e = ê₂ − ê₁`
//! (pose rate per unit path speed). The least τ that keeps the change of
//! velocity `v·e/τ` within every pose coordinate's acceleration limit and,
//! through the exact Jacobian at the corner, a share of every leg's, is
//! `τ = c·v`; the tolerance `P` then bounds `v (c·v + T) |W e| ≤ 8P` (`T`
//! the smoothing time below, 0 without it), and each ramp (`c·v²/2` of
//! path) takes at most a quarter of its move. Collinear moves (`e = 0`)
//! need no blend: they meet at the smaller of their speed limits. Then one
//! backward and one forward pass over the whole program (the look-ahead
//! window is the program: a move's entry speed is whatever its own length
//! and everything after it allow, so no shorter window is exact) bound each
//! junction by what the move between can reach, in closed form:
//! `v² (1 + a·c) ≤ v_other² + 2a (L − r_other)` with `r` the other end's ramp.
//! Each move then runs the fastest profile from its entry to its exit speed:
//! ramp, trapezoid, ramp. `G61`, dwells (`G4`) and the program's ends stop.
//!
//! **Jerk** ([`PlanOptions::jerk_limit`], default on). The trapezoids'
//! acceleration jumps, so their jerk is unbounded. The plan is therefore laid
//! out as above with every acceleration limit capped at `jerk · T` and then
//! smoothed by a centred moving average of its samples over `T = m·dt`
//! (`m` odd; the start and end poses held before and after). A moving
//! average is linear, so in pose space it keeps every speed and acceleration
//! bound (each smoothed value is a mean of values within it), and its third
//! difference telescopes: the smoothed jerk at a sample is exactly
//! `(a(k + m) − a(k)) / T`, the change of the unsmoothed acceleration over
//! `T`, at most `jerk · T / T` wherever the acceleration does not flip sign
//! within `T` — so each profile that speeds up and slows down again
//! cruises at least `T` between, and a move that stops waits `T` before the
//! next motion (the average then never mixes two moves across a stop: `G61`
//! corners stay exact and dwells keep their length). This is the S-curve
//! of a jerk-limited move (for one rest-to-rest move, the time-optimal
//! profile when `T` is its acceleration-over-jerk time), reached for any
//! program in one pass. `T` itself is chosen per program: the fastest plan
//! over a geometric ladder of `T` from one sample to the longest
//! acceleration-over-jerk time of the limits, refined around its best rung
//! (a short `T` caps the accelerations low, a long one rounds the blends
//! and, through `P`, slows them).
//!
//! Every sample is then checked (and this, not the argument above, is the
//! guarantee, since the legs are nonlinear in the pose): the stroke and TOW
//! (a failure names the line of the move); each pose coordinate's and each
//! leg's speed, acceleration and jerk as the first, second and third
//! differences of the samples over the sample period (the legs through the
//! model's inverse kinematics of each sample), and the pose rates the
//! samples carry; and the tool point within `P` of the programmed moves.
//! A blend that breaks a limit falls back to an exact stop, a move that
//! still breaks one is slowed, and planning fails naming the line if that
//! does not converge.
//!
//! A G-code program planned for the machine, and the plan written back out as G-code:
//!
//! ```
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::trajectory::{to_gcode, PlanOptions, PlannedTrajectory, Trajectory};
//! let m = Machine::thesis();
//! let plan = PlannedTrajectory::from_gcode("G21 G1 Z280 F300\nA5\n", &m, &ThesisModel, &PlanOptions::default())?;
//! let end = plan.sample(plan.duration()).q;
//! assert!((end.z() - 0.280).abs() < 1e-9 && (end.alpha() - 5f64.to_radians()).abs() < 1e-9);
//! let text = to_gcode(&plan, &ThesisModel, &m, 0.05, 0.01, "plan").unwrap();
//! assert!(text.contains("G93"));
//! # Ok::<(), rps3_sim::gcode::GcodeError>(())
//! ```

use super::{SampledTrajectory, Trajectory, TrajectorySample};
use crate::gcode::{
    interpret, GcodeError, GcodeErrorKind, GcodeMove, MoveKind, PathMode, ProgramStart,
};
use nalgebra::{Matrix3, Vector3};
use rps3_core::error::Error;
use rps3_core::kinematics::{checked_lengths, KinematicModel, Pose};
use rps3_core::machine::{Machine, MotionLimits};
use std::vec;
use std::vec::Vec;

/// Planner settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOptions {
    /// Where the machine is when the program starts (default: z = 0.270 m,
    /// α = β = 0, the centre of the thesis's trajectories).
    pub start: Pose,
    /// Path mode before the program sets one (default LinuxCNC's: G64
    /// without P).
    pub path: PathMode,
    /// Tool length below the platform centre, m, at which `G64 P` applies to
    /// tilts (default 0.1 m).
    pub tool_length: f64,
    /// Sample period of the planned trajectory, s (default 1 ms).
    pub sample_period: f64,
    /// Most samples the plan may hold (default 5 000 000, ≈ 0.5 GB); a longer
    /// program at this sample period is refused before any is stored.
    pub max_samples: usize,
    /// Keep every pose coordinate's and every leg's jerk within the
    /// machine's limits (default true): the jerk-free plan is smoothed by a
    /// moving average of the smoothing time (see the module docs); false
    /// plans trapezoids, whose jerk is unbounded.
    pub jerk_limit: bool,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            start: Pose::new(0.270, 0.0, 0.0),
            path: PathMode::Blend(f64::INFINITY),
            tool_length: 0.1,
            sample_period: 1e-3,
            max_samples: 5_000_000,
            jerk_limit: true,
        }
    }
}

/// One planned move: where it lies in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedMove {
    /// The G-code move.
    pub source: GcodeMove,
    /// Start time, s.
    pub start_time: f64,
    /// Duration, s.
    pub duration: f64,
    /// Peak rate of the path parameter, 1/s.
    pub peak_rate: f64,
    /// Overlap with the next move (the blend), s; 0 for an exact stop.
    pub blend: f64,
}

/// A trajectory planned from a program: samples `(t, q, q̇, q̈)` every
/// [`PlanOptions::sample_period`] (interpolated between as
/// [`SampledTrajectory`]), with the moves they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedTrajectory {
    t: Vec<f64>,
    q: Vec<Pose>,
    qd: Vec<Vector3<f64>>,
    qdd: Vec<Vector3<f64>>,
    line: Vec<u32>,
    moves: Vec<PlannedMove>,
    smoothing: f64,
}

/// Profile of one move's path parameter `u` from 0 to 1: its rate ramps
/// linearly from 0 to `w_in` over `ramp_in` (the blend with the move before,
/// which ramps down from its own junction rate over the same time), runs a
/// trapezoid from `w_in` through at most `w_peak` to `w_out` at `accel`,
/// and ramps linearly from `w_out` to 0 over `ramp_out` (the blend with the
/// next). Rest to rest, without ramps, it is the plain trapezoid.
#[derive(Clone, Copy, Debug)]
struct Profile {
    ramp_in: f64,
    w_in: f64,
    accel: f64,
    w_peak: f64,
    t_up: f64,
    t_cruise: f64,
    t_down: f64,
    w_out: f64,
    ramp_out: f64,
    duration: f64,
}

impl Profile {
    /// The fastest profile with these ends, `w_max` and `accel` (`u` per s,
    /// per s²). The ramps must leave room (`w_in·ramp_in + w_out·ramp_out ≤ 2`)
    /// and the ends be reachable from each other in what is left; the
    /// look-ahead guarantees both, and rounding is absorbed here.
    ///
    /// A profile that speeds up and slows down again cruises at least
    /// `min_cruise` s between (the smoothing time: its moving average then
    /// never sees the acceleration flip sign at once, which would double
    /// the jerk).
    fn new(
        ramp_in: f64,
        w_in: f64,
        w_out: f64,
        ramp_out: f64,
        w_max: f64,
        accel: f64,
        min_cruise: f64,
    ) -> Self {
        let middle = (1.0 - 0.5 * (w_in * ramp_in + w_out * ramp_out)).max(0.0);
        // The peak rate w with w²/a − (w_in² + w_out²)/(2a) + w·τ = middle.
        let (at, c) = (
            accel * min_cruise,
            accel * middle + 0.5 * (w_in * w_in + w_out * w_out),
        );
        let mut w_peak = 2.0 * c / (at + libm::sqrt(at * at + 4.0 * c));
        if !w_peak.is_finite() {
            w_peak = 0.0;
        }
        w_peak = w_peak.min(w_max).max(w_in).max(w_out);
        let t_up = (w_peak - w_in) / accel;
        let t_down = (w_peak - w_out) / accel;
        let ramps =
            (w_peak * w_peak - w_in * w_in + w_peak * w_peak - w_out * w_out) / (2.0 * accel);
        let t_cruise = if w_peak > 0.0 {
            ((middle - ramps) / w_peak).max(0.0)
        } else {
            0.0
        };
        Self {
            ramp_in,
            w_in,
            accel,
            w_peak,
            t_up,
            t_cruise,
            t_down,
            w_out,
            ramp_out,
            duration: ramp_in + t_up + t_cruise + t_down + ramp_out,
        }
    }

    fn dwell(seconds: f64) -> Self {
        Self {
            ramp_in: 0.0,
            w_in: 0.0,
            accel: 0.0,
            w_peak: 0.0,
            t_up: 0.0,
            t_cruise: 0.0,
            t_down: 0.0,
            w_out: 0.0,
            ramp_out: 0.0,
            duration: seconds,
        }
    }

    /// (u, u̇, ü) at time τ since the start.
    fn at(&self, tau: f64) -> (f64, f64, f64) {
        if self.w_peak == 0.0 || tau <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if tau >= self.duration {
            return (1.0, 0.0, 0.0);
        }
        let (a, wi, wp, wo) = (self.accel, self.w_in, self.w_peak, self.w_out);
        let mut s = tau;
        if s < self.ramp_in {
            let j = wi / self.ramp_in;
            return (0.5 * j * s * s, j * s, j);
        }
        s -= self.ramp_in;
        let mut u = 0.5 * wi * self.ramp_in;
        if s < self.t_up {
            return (u + wi * s + 0.5 * a * s * s, wi + a * s, a);
        }
        s -= self.t_up;
        u += 0.5 * (wi + wp) * self.t_up;
        if s < self.t_cruise {
            return (u + wp * s, wp, 0.0);
        }
        s -= self.t_cruise;
        u += wp * self.t_cruise;
        if s < self.t_down {
            return (u + wp * s - 0.5 * a * s * s, wp - a * s, -a);
        }
        s -= self.t_down;
        u += 0.5 * (wp + wo) * self.t_down;
        let j = if self.ramp_out > 0.0 {
            wo / self.ramp_out
        } else {
            0.0
        };
        ((u + wo * s - 0.5 * j * s * s).min(1.0), wo - j * s, -j)
    }
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    mv: GcodeMove,
    dq: Vector3<f64>,
    rate: f64,
    accel: f64,
    profile: Profile,
    start: f64,
    blend: f64,
    blend_allowed: bool,
}

/// Share of the legs' acceleration limit a blend's change of velocity may
/// use; the rest is kept for the curvature term `l''(u)·u̇²`, which each
/// move's top rate holds within [`CURVATURE_SHARE`] of the limit (a move's
/// own acceleration gets what its curvature term leaves, computed per move;
/// a move's own acceleration never overlaps a blend). The pose coordinates
/// are linear in `u` on a move and in a blend, so their limits are used
/// whole. Smoothed, a blend's acceleration also meets its neighbours' in the
/// moving average, so it keeps more room.
const ACCEL_SHARE: f64 = (1.0 - CURVATURE_SHARE) * SPEED_MARGIN;
const SMOOTHED_ACCEL_SHARE: f64 = 0.75;
const CURVATURE_SHARE: f64 = 0.1;
const SPEED_MARGIN: f64 = 0.98;
const POINTS: usize = 17;
/// Attempts of one plan (each slows the moves whose samples broke a limit).
const ATTEMPTS: usize = 24;
/// Rungs of the smoothing time's ladder, and refinements around its best.
const LADDER: usize = 6;
const REFINEMENTS: usize = 2;
/// Largest half-width of the smoothing window, samples.
const MAX_HALF_WIDTH: usize = 100_000;

fn limit_of(lim: &MotionLimits) -> ([f64; 3], [f64; 3]) {
    (
        [lim.z_speed, lim.tilt_speed, lim.tilt_speed],
        [
            lim.z_acceleration,
            lim.tilt_acceleration,
            lim.tilt_acceleration,
        ],
    )
}

fn jerk_of(lim: &MotionLimits) -> [f64; 3] {
    [lim.z_jerk, lim.tilt_jerk, lim.tilt_jerk]
}

/// Share of `jerk · T` the jerk-free plan's accelerations may use under a
/// smoothing time `T`, so that rounding cannot push the smoothed jerk
/// (acceleration change over `T`, divided by `T`) past its limit.
const JERK_MARGIN: f64 = 1.0 - 1e-5;

/// The acceleration limits the jerk-free plan is laid out under: the
/// machine's, capped at `jerk · T` for a smoothing time `T > 0` (one
/// acceleration phase's change, spread over `T` by the moving average, is
/// then within the jerk limit).
#[derive(Clone, Copy, Debug)]
struct Caps {
    pose_accel: [f64; 3],
    leg_accel: f64,
    /// The share of `leg_accel` a blend may use.
    blend_share: f64,
    /// The smoothing time `T`, s (0: no smoothing).
    smoothing: f64,
}

impl Caps {
    fn new(lim: &MotionLimits, smoothing: f64) -> Self {
        let (_, amax) = limit_of(lim);
        if smoothing <= 0.0 {
            return Self {
                pose_accel: amax,
                leg_accel: lim.leg_acceleration,
                blend_share: ACCEL_SHARE,
                smoothing: 0.0,
            };
        }
        let jerk = jerk_of(lim);
        let mut pose_accel = amax;
        for i in 0..3 {
            pose_accel[i] = amax[i].min(JERK_MARGIN * jerk[i] * smoothing);
        }
        Self {
            pose_accel,
            leg_accel: lim
                .leg_acceleration
                .min(JERK_MARGIN * lim.leg_jerk * smoothing),
            blend_share: SMOOTHED_ACCEL_SHARE,
            smoothing,
        }
    }
}

/// Largest path rate and acceleration of a straight move under the limits
/// (accelerations as `caps` allow).
fn move_limits<K: KinematicModel + ?Sized>(
    model: &K,
    machine: &Machine,
    mv: &GcodeMove,
    dq: &Vector3<f64>,
    caps: &Caps,
) -> Result<(f64, f64), Error> {
    let lim = &machine.motion;
    let (vmax, _) = limit_of(lim);
    let amax = caps.pose_accel;
    let mut rate = match mv.kind {
        MoveKind::Feed { duration } if duration > 0.0 => 1.0 / duration,
        _ => f64::INFINITY,
    };
    let mut accel = f64::INFINITY;
    for i in 0..3 {
        let d = dq[i].abs();
        if d > 0.0 {
            rate = rate.min(SPEED_MARGIN * vmax[i] / d);
            accel = accel.min(amax[i] / d);
        }
    }
    let start = mv.start.to_vector();
    let mut first: [Vector3<f64>; POINTS] = [Vector3::zeros(); POINTS];
    for (k, slot) in first.iter_mut().enumerate() {
        let u = k as f64 / (POINTS - 1) as f64;
        let q = Pose::from_vector(start + dq * u);
        let j: Matrix3<f64> = model.jacobian(machine, &q)?;
        *slot = j * dq;
    }
    let h = 1.0 / (POINTS - 1) as f64;
    let mut second: [Vector3<f64>; POINTS] = [Vector3::zeros(); POINTS];
    for k in 0..POINTS {
        let l1 = first[k];
        let (a, b) = (k.saturating_sub(1), (k + 1).min(POINTS - 1));
        let l2 = (first[b] - first[a]) / (h * (b - a) as f64);
        second[k] = l2;
        for i in 0..3 {
            if l1[i].abs() > 0.0 {
                rate = rate.min(SPEED_MARGIN * lim.leg_speed / l1[i].abs());
            }
            if l2[i].abs() > 0.0 {
                rate = rate.min(libm::sqrt(CURVATURE_SHARE * caps.leg_accel / l2[i].abs()));
            }
        }
    }
    // A leg's acceleration is l'(u)·ü + l''(u)·u̇²: the tangential term gets
    // what the curvature term leaves at the move's top rate.
    for k in 0..POINTS {
        for i in 0..3 {
            let (l1, l2) = (first[k][i].abs(), second[k][i].abs());
            if l1 > 0.0 {
                let room = SPEED_MARGIN * caps.leg_accel - l2 * rate * rate;
                accel = accel.min(room.max(0.0) / l1);
            }
        }
    }
    Ok((rate, accel))
}

/// Moves to slow before the next attempt (and whether the failed sample was
/// in a blend, which then becomes a stop).
type Offenders = Vec<(usize, bool)>;

/// The jerk-free plan's samples, with the first active move of each.
struct Raw {
    t: Vec<f64>,
    q: Vec<Vector3<f64>>,
    qd: Vec<Vector3<f64>>,
    qdd: Vec<Vector3<f64>>,
    active: Vec<u32>,
}

/// A sliding window's sums of `(q − q₀, q̇, q̈)`, compensated (Neumaier) so
/// that a million slides leave no drift the third differences would see.
#[derive(Default)]
struct Window {
    sum: [f64; 9],
    carry: [f64; 9],
}

impl Window {
    fn slide(&mut self, x: [f64; 9]) {
        for (i, v) in x.into_iter().enumerate() {
            let s = self.sum[i] + v;
            self.carry[i] += if self.sum[i].abs() >= v.abs() {
                (self.sum[i] - s) + v
            } else {
                (v - s) + self.sum[i]
            };
            self.sum[i] = s;
        }
    }

    fn pack(q: &Vector3<f64>, qd: &Vector3<f64>, qdd: &Vector3<f64>, sign: f64) -> [f64; 9] {
        [
            sign * q.x,
            sign * q.y,
            sign * q.z,
            sign * qd.x,
            sign * qd.y,
            sign * qd.z,
            sign * qdd.x,
            sign * qdd.y,
            sign * qdd.z,
        ]
    }

    fn add(&mut self, q: &Vector3<f64>, qd: &Vector3<f64>, qdd: &Vector3<f64>) {
        self.slide(Self::pack(q, qd, qdd, 1.0));
    }

    fn remove(&mut self, q: &Vector3<f64>, qd: &Vector3<f64>, qdd: &Vector3<f64>) {
        self.slide(Self::pack(q, qd, qdd, -1.0));
    }

    fn mean(&self, width: usize) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let w = width as f64;
        let v = |i: usize| (self.sum[i] + self.carry[i]) / w;
        (
            Vector3::new(v(0), v(1), v(2)),
            Vector3::new(v(3), v(4), v(5)),
            Vector3::new(v(6), v(7), v(8)),
        )
    }
}

/// The `order`-th backward difference of the newest entries (`x[0]` newest).
fn difference(x: &[Vector3<f64>; 4], order: usize) -> Vector3<f64> {
    match order {
        1 => x[0] - x[1],
        2 => x[0] - x[1] * 2.0 + x[2],
        _ => x[0] - x[1] * 3.0 + x[2] * 3.0 - x[3],
    }
}

/// Distance from `q` to the segment `a`–`b` at the tool point's metric
/// `W = diag(1, d, d)`.
fn segment_distance(q: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>, tool: f64) -> f64 {
    let p = weighted(&(q - a), tool);
    let d = weighted(&(b - a), tool);
    let dd = d.dot(&d);
    let u = if dd > 0.0 {
        (p.dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - d * u).norm()
}

fn weighted(v: &Vector3<f64>, tool: f64) -> Vector3<f64> {
    Vector3::new(v.x, v.y * tool, v.z * tool)
}

fn fail(mv: &GcodeMove, kind: GcodeErrorKind) -> GcodeError {
    GcodeError {
        line: mv.line,
        column: mv.column,
        kind,
    }
}

impl PlannedTrajectory {
    /// Read and plan a program for `machine` (limits from `machine.motion`,
    /// stroke and TOW from its geometry) with `model`'s kinematics.
    ///
    /// Errors ([`GcodeError`], naming line and column): any error of
    /// [`crate::gcode::interpret`]; a planned sample outside the stroke or TOW
    /// ([`GcodeErrorKind::Limit`]); limits that cannot be met
    /// ([`GcodeErrorKind::Unplannable`]); a bad option (reported at line 1).
    pub fn from_gcode<K: KinematicModel + ?Sized>(
        src: &str,
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
    ) -> Result<Self, GcodeError> {
        let bad_option = |name| options_error(Error::InvalidParameter { name });
        if !(options.sample_period.is_finite() && options.sample_period >= 1e-5) {
            return Err(bad_option("sample_period (≥ 1e-5 s)"));
        }
        if !(0.0..=rps3_core::bounds::MAX_LENGTH).contains(&options.tool_length) {
            return Err(bad_option("tool_length (0 … 1000 m)"));
        }
        let start = ProgramStart {
            pose: options.start,
            path: options.path,
        };
        checked_lengths(model, machine, &options.start).map_err(options_error)?;
        let mut moves: Vec<GcodeMove> = Vec::new();
        interpret(src, &start, |m| {
            moves.push(*m);
            Ok(())
        })?;
        let mut segments = Vec::with_capacity(moves.len());
        for (k, mv) in moves.iter().enumerate() {
            let dq = mv.end.to_vector() - mv.start.to_vector();
            // The endpoints first: a target outside the limits is named as such.
            checked_lengths(model, machine, &mv.end)
                .map_err(|e| fail(mv, GcodeErrorKind::Limit(e)))?;
            let next_blends = moves
                .get(k + 1)
                .is_some_and(|n| !matches!(n.kind, MoveKind::Dwell { .. }))
                && matches!(mv.path, PathMode::Blend(t) if t > 0.0)
                && !matches!(mv.kind, MoveKind::Dwell { .. });
            segments.push(Segment {
                mv: *mv,
                dq,
                rate: 0.0,
                accel: 0.0,
                profile: Profile::dwell(0.0),
                start: 0.0,
                blend: 0.0,
                blend_allowed: next_blends,
            });
        }
        let unplannable = || fail(&moves[0], GcodeErrorKind::Unplannable);
        if !options.jerk_limit {
            return Self::plan(&segments, machine, model, options, 0, f64::INFINITY)?
                .ok_or_else(unplannable);
        }
        // The smoothing time: the fastest plan over half-widths from one
        // sample to the longest acceleration-over-jerk time (beyond which
        // the acceleration limits bind whatever T is), a geometric ladder
        // refined around its best rung.
        let lim = &machine.motion;
        let (_, amax) = limit_of(lim);
        let jerk = jerk_of(lim);
        let mut longest = lim.leg_acceleration / lim.leg_jerk;
        for i in 0..3 {
            longest = longest.max(amax[i] / jerk[i]);
        }
        let dt = options.sample_period;
        let top = ((longest / dt - 1.0) / 2.0).ceil();
        let h_hi = if top.is_finite() && top >= 1.0 {
            (top as usize).min(MAX_HALF_WIDTH)
        } else {
            1
        };
        let mut tried: Vec<(usize, f64)> = Vec::new();
        let mut best: Option<Self> = None;
        let mut attempt = |h: usize, tried: &mut Vec<(usize, f64)>| -> Result<(), GcodeError> {
            if tried.iter().any(|&(x, _)| x == h) {
                return Ok(());
            }
            let bound = best.as_ref().map_or(f64::INFINITY, |b| b.duration());
            let plan = Self::plan(&segments, machine, model, options, h, bound)?;
            let time = plan.as_ref().map_or(f64::INFINITY, |p| p.duration());
            tried.push((h, time));
            if best.as_ref().is_none_or(|b| time < b.duration()) {
                if let Some(p) = plan {
                    best = Some(p);
                }
            }
            Ok(())
        };
        let rungs = LADDER.min(h_hi);
        // From the longest down: a good plan early prunes the slow ones.
        for r in (0..rungs).rev() {
            let x = if rungs > 1 {
                r as f64 / (rungs - 1) as f64
            } else {
                0.0
            };
            attempt(libm::round(libm::pow(h_hi as f64, x)) as usize, &mut tried)?;
        }
        for _ in 0..REFINEMENTS {
            tried.sort_by_key(|a| a.0);
            let Some(i) = tried
                .iter()
                .enumerate()
                .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
                .map(|(i, _)| i)
            else {
                break;
            };
            let h = tried[i].0;
            let below = i.checked_sub(1).map(|j| tried[j].0);
            let above = tried.get(i + 1).map(|x| x.0);
            for other in [below, above].into_iter().flatten() {
                let mid = libm::round(libm::sqrt((h * other) as f64)) as usize;
                attempt(mid, &mut tried)?;
            }
        }
        best.ok_or_else(unplannable)
    }

    /// Lay out, sample and check (smoothed over `2h + 1` samples, none for
    /// `h = 0`), slowing the moves whose samples break a limit, until every
    /// sample holds; `None` if that does not converge, or once the plan
    /// cannot end before `bound` s (slowing only lengthens it).
    fn plan<K: KinematicModel + ?Sized>(
        template: &[Segment],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
        h: usize,
        bound: f64,
    ) -> Result<Option<Self>, GcodeError> {
        let mut segments = template.to_vec();
        let mut slow = vec![1.0_f64; segments.len()];
        let smoothing = if h > 0 {
            (2 * h + 1) as f64 * options.sample_period
        } else {
            0.0
        };
        let caps = Caps::new(&machine.motion, smoothing);
        for _attempt in 0..ATTEMPTS {
            Self::lay_out(&mut segments, &slow, machine, model, options, &caps)?;
            let last = segments
                .last()
                .map_or(0.0, |s| s.start + s.profile.duration);
            if last + 2.0 * h as f64 * options.sample_period >= bound {
                return Ok(None);
            }
            let offenders = match Self::sample_raw(&segments, machine, model, options, h)? {
                Ok(raw) => match Self::smooth(raw, &segments, machine, model, options, h)? {
                    Ok(planned) => return Ok(Some(planned)),
                    Err(o) => o,
                },
                Err(o) => o,
            };
            for (k, in_blend) in offenders {
                if in_blend && segments[k].blend_allowed {
                    segments[k].blend_allowed = false;
                } else {
                    slow[k] *= 0.8;
                }
            }
        }
        Ok(None)
    }

    /// The look-ahead: each junction's path speed (at the tool point's
    /// metric) and blend time, then each move's profile between them.
    fn lay_out<K: KinematicModel + ?Sized>(
        segments: &mut [Segment],
        slow: &[f64],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
        caps: &Caps,
    ) -> Result<(), GcodeError> {
        let n = segments.len();
        let tool = options.tool_length;
        // Per move: its length at the tool point, its path speed and
        // acceleration limits (the limits' rate and acceleration of u times
        // the length); 0 for dwells and moves that go nowhere.
        let mut length = vec![0.0_f64; n];
        let mut v_max = vec![0.0_f64; n];
        let mut a_max = vec![0.0_f64; n];
        for k in 0..n {
            let s = &mut segments[k];
            if matches!(s.mv.kind, MoveKind::Dwell { .. }) || s.dq.iter().all(|x| *x == 0.0) {
                continue;
            }
            let (rate, accel) = move_limits(model, machine, &s.mv, &s.dq, caps)
                .map_err(|e| fail(&s.mv, GcodeErrorKind::Limit(e)))?;
            if !(rate.is_finite() && accel.is_finite() && rate > 0.0 && accel > 0.0) {
                return Err(fail(&s.mv, GcodeErrorKind::Unplannable));
            }
            s.rate = rate * slow[k];
            s.accel = accel * slow[k] * slow[k];
            // A move of the tilts alone with no tool length still needs a
            // path length: its u runs at the tilt metric of 1 m.
            let l = weighted(&s.dq, tool).norm();
            length[k] = if l > 0.0 {
                l
            } else {
                weighted(&s.dq, 1.0).norm()
            };
            v_max[k] = s.rate * length[k];
            a_max[k] = s.accel * length[k];
        }
        // Junction k joins move k - 1 to move k (0 and n: the program's
        // ends). `c[k]`: the blend time per unit junction speed, the least
        // that keeps the change of velocity within the acceleration limits
        // of every pose coordinate and, through the exact Jacobian at the
        // corner, of every leg.
        let amax = caps.pose_accel;
        let smoothing = caps.smoothing;
        let mut v = vec![0.0_f64; n + 1];
        let mut c = vec![0.0_f64; n + 1];
        for k in 1..n {
            let (a, b) = (&segments[k - 1], &segments[k]);
            if !a.blend_allowed || length[k - 1] == 0.0 || length[k] == 0.0 {
                continue;
            }
            let e = b.dq / length[k] - a.dq / length[k - 1];
            let j = model
                .jacobian(machine, &a.mv.end)
                .map_err(|err| fail(&a.mv, GcodeErrorKind::Limit(err)))?;
            let le = j * e;
            let mut ck: f64 = 0.0;
            for i in 0..3 {
                ck = ck.max(e[i].abs() / amax[i]);
                ck = ck.max(le[i].abs() / (caps.blend_share * caps.leg_accel));
            }
            let mut vj = v_max[k - 1].min(v_max[k]);
            if ck > 0.0 {
                // The blend is a parabola: over time τ at speed v it leaves
                // the corner by at most τ·|W e|·v / 8 (W: the tool point's
                // metric); the smoothing's moving average over T spreads the
                // turn over τ + T, so the tolerance P bounds
                // v (c v + T) |W e| / 8 (v² c |W e| / 8 without smoothing);
                // and each ramp, v² c / 2 of path, takes at most a quarter
                // of its move.
                let tol = match a.mv.path {
                    PathMode::Blend(p) => p,
                    PathMode::ExactStop => 0.0,
                };
                let we = weighted(&e, tool).norm();
                if we > 0.0 && tol.is_finite() {
                    // The positive root of c·we·v² + T·we·v − 8P = 0.
                    let (qa, qb) = (ck * we, smoothing * we);
                    let root = 2.0 * 8.0 * tol / (qb + libm::sqrt(qb * qb + 4.0 * qa * 8.0 * tol));
                    vj = vj.min(root);
                }
                vj = vj.min(libm::sqrt(0.5 * length[k - 1].min(length[k]) / ck));
            }
            v[k] = vj;
            c[k] = ck;
        }
        // Backward then forward: a move of path length L and acceleration a
        // must reach its exit speed from its entry speed in what its two
        // ramps leave (v_in² c_in / 2 and v_out² c_out / 2 of path), which is
        // closed form in the unknown end: v² (1 + a c) ≤ v_other² + 2 a (L − r_other).
        for k in (0..n).rev() {
            if length[k] == 0.0 {
                v[k] = 0.0;
                v[k + 1] = 0.0;
                continue;
            }
            let r_out = 0.5 * v[k + 1] * v[k + 1] * c[k + 1];
            let reach = (v[k + 1] * v[k + 1] + 2.0 * a_max[k] * (length[k] - r_out)).max(0.0)
                / (1.0 + a_max[k] * c[k]);
            v[k] = v[k].min(libm::sqrt(reach));
        }
        for k in 0..n {
            if length[k] == 0.0 {
                continue;
            }
            let r_in = 0.5 * v[k] * v[k] * c[k];
            let reach = (v[k] * v[k] + 2.0 * a_max[k] * (length[k] - r_in)).max(0.0)
                / (1.0 + a_max[k] * c[k + 1]);
            v[k + 1] = v[k + 1].min(libm::sqrt(reach));
        }
        // Under smoothing a move that stops waits T before the next motion
        // (so the moving average never mixes the two moves: the corner
        // stays exact, a dwell keeps its length, and the machine stands
        // still at the stop).
        let mut motion_after = vec![false; n + 1];
        for k in (0..n).rev() {
            motion_after[k] = motion_after[k + 1] || length[k] > 0.0;
        }
        let mut t = 0.0;
        for k in 0..n {
            let s = &mut segments[k];
            s.start = t;
            s.profile = if let MoveKind::Dwell { seconds } = s.mv.kind {
                Profile::dwell(seconds)
            } else if length[k] == 0.0 {
                Profile::dwell(0.0)
            } else {
                let l = length[k];
                Profile::new(
                    v[k] * c[k],
                    v[k] / l,
                    v[k + 1] / l,
                    v[k + 1] * c[k + 1],
                    s.rate,
                    s.accel,
                    smoothing,
                )
            };
            s.blend = if length[k] == 0.0 {
                0.0
            } else {
                s.profile.ramp_out
            };
            t += s.profile.duration - s.blend;
            if smoothing > 0.0 && length[k] > 0.0 && v[k + 1] == 0.0 && motion_after[k + 1] {
                t += smoothing;
            }
        }
        Ok(())
    }

    /// Sample the laid-out (jerk-free) moves every sample period and check
    /// every sample against the stroke, the TOW and the speed and
    /// acceleration limits; `Ok(Err(offenders))` names the moves whose
    /// samples broke a speed or acceleration limit (and whether in a blend).
    /// `smoothing`: the grid runs on uniformly past the end (for the moving
    /// average, which needs `h` more samples of the end pose each side).
    #[allow(clippy::type_complexity)]
    fn sample_raw<K: KinematicModel + ?Sized>(
        segments: &[Segment],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
        h: usize,
    ) -> Result<Result<Raw, Offenders>, GcodeError> {
        let n = segments.len();
        let last = &segments[n - 1];
        let end = last.start + last.profile.duration;
        let dt = options.sample_period;
        let steps = (end / dt).ceil().max(1.0);
        let total = steps + 2.0 * h as f64;
        if total.is_nan() || total >= options.max_samples as f64 {
            return Err(fail(
                &last.mv,
                GcodeErrorKind::Limit(Error::BufferTooSmall {
                    buffer: "planned samples (PlanOptions::max_samples)",
                    needed: if total < usize::MAX as f64 {
                        total as usize + 1
                    } else {
                        usize::MAX
                    },
                }),
            ));
        }
        let steps = steps as usize;
        let origin = segments[0].mv.start.to_vector();
        let (vmax, amax) = limit_of(&machine.motion);
        let lim = &machine.motion;
        let tol = 1.0 + 1e-9;
        let mut raw = Raw {
            t: Vec::with_capacity(steps + 1),
            q: Vec::with_capacity(steps + 1),
            qd: Vec::with_capacity(steps + 1),
            qdd: Vec::with_capacity(steps + 1),
            active: Vec::with_capacity(steps + 1),
        };
        let mut offenders: Offenders = Vec::new();
        let mut first = 0usize;
        // Σ Δq of the moves before `first`, which have finished.
        let mut done = origin;
        let mut prev_leg_rate: Option<Vector3<f64>> = None;
        for step in 0..=steps {
            let t = if h > 0 {
                step as f64 * dt
            } else {
                (step as f64 * dt).min(end)
            };
            while first + 1 < n && segments[first].start + segments[first].profile.duration < t {
                done += segments[first].dq;
                first += 1;
            }
            let mut q = done;
            let (mut qd, mut qdd) = (Vector3::zeros(), Vector3::zeros());
            let mut active = first;
            let mut count = 0;
            for (k, s) in segments.iter().enumerate().skip(first) {
                if s.start > t {
                    break;
                }
                let (u, ud, udd) = s.profile.at(t - s.start);
                q += s.dq * u;
                qd += s.dq * ud;
                qdd += s.dq * udd;
                if t <= s.start + s.profile.duration {
                    if count == 0 {
                        active = k;
                    }
                    count += 1;
                }
            }
            let in_blend = count > 1;
            let pose = Pose::from_vector(q);
            let mv = &segments[active].mv;
            checked_lengths(model, machine, &pose)
                .map_err(|e| fail(mv, GcodeErrorKind::Limit(e)))?;
            let mut bad = false;
            for i in 0..3 {
                if qd[i].abs() > vmax[i] * tol || qdd[i].abs() > amax[i] * tol {
                    bad = true;
                }
            }
            let j = model
                .jacobian(machine, &pose)
                .map_err(|e| fail(mv, GcodeErrorKind::Limit(e)))?;
            let leg_rate = j * qd;
            if leg_rate.amax() > lim.leg_speed * tol {
                bad = true;
            }
            if let Some(prev) = prev_leg_rate {
                // Leg acceleration over one sample (a mean: the profile's
                // acceleration is piecewise constant).
                if step > 0 && ((leg_rate - prev) / dt).amax() > lim.leg_acceleration * tol {
                    bad = true;
                }
            }
            if bad && offenders.last().map(|o| o.0) != Some(active) {
                offenders.push((active, in_blend));
            }
            prev_leg_rate = Some(leg_rate);
            if raw.t.last().is_some_and(|last| t <= *last) {
                continue;
            }
            raw.t.push(t);
            raw.q.push(q);
            raw.qd.push(qd);
            raw.qdd.push(qdd);
            raw.active.push(active as u32);
        }
        if !offenders.is_empty() {
            return Ok(Err(offenders));
        }
        if raw.t.len() < 2 {
            // A program of zero-length moves: stand still for one sample.
            let (q, a) = (raw.q.first().copied().unwrap_or(origin), n as u32 - 1);
            raw.t = vec![0.0, dt];
            raw.q = vec![q, q];
            raw.qd = vec![Vector3::zeros(); 2];
            raw.qdd = vec![Vector3::zeros(); 2];
            raw.active = vec![a, a];
        }
        Ok(Ok(raw))
    }

    /// The trajectory from the jerk-free samples: as they are (`h = 0`), or
    /// their centred moving average over `m = 2h + 1` samples (the start and
    /// end poses held before and after), checked sample by sample — the
    /// stroke and TOW; each pose coordinate's and each leg's speed,
    /// acceleration and jerk as first, second and third differences over
    /// the sample period (the legs by inverse kinematics of each sample);
    /// and the tool point within `P` of the programmed moves.
    /// `Ok(Err(offenders))` names the moves a failed sample's window holds.
    #[allow(clippy::type_complexity)]
    fn smooth<K: KinematicModel + ?Sized>(
        raw: Raw,
        segments: &[Segment],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
        h: usize,
    ) -> Result<Result<Self, Offenders>, GcodeError> {
        let dt = options.sample_period;
        let n = segments.len();
        let last_raw = raw.t.len() - 1;
        let width = 2 * h + 1;
        let samples = last_raw + 1 + 2 * h;
        let origin = raw.q[0];
        let mut out = Self {
            t: Vec::with_capacity(samples),
            q: Vec::with_capacity(samples),
            qd: Vec::with_capacity(samples),
            qdd: Vec::with_capacity(samples),
            line: Vec::with_capacity(samples),
            moves: Vec::with_capacity(n),
            smoothing: if h > 0 { width as f64 * dt } else { 0.0 },
        };
        // The window of output k: raw samples k − 2h ..= k, held at the ends.
        // Unsmoothed (h = 0) the samples are the raw ones, whose stroke, TOW
        // and limits the raw pass has checked: only the tolerance is left.
        let smoothed = h > 0;
        let at = |j: isize| -> usize { j.clamp(0, last_raw as isize) as usize };
        let mut window = Window::default();
        if smoothed {
            for j in -(2 * h as isize)..=0 {
                let r = at(j);
                window.add(&(raw.q[r] - origin), &raw.qd[r], &raw.qdd[r]);
            }
        }
        let (vmax, amax) = limit_of(&machine.motion);
        let lim = &machine.motion;
        let tol = 1.0 + 1e-9;
        let scale = [1.0, 1.0 / dt, 1.0 / (dt * dt), 1.0 / (dt * dt * dt)];
        let pose_limits = [vmax, amax, jerk_of(lim)];
        let leg_limits = [lim.leg_speed, lim.leg_acceleration, lim.leg_jerk];
        let tool = options.tool_length;
        let mut offenders: Offenders = Vec::new();
        // The last three poses and leg lengths, for the differences.
        let mut poses: [Vector3<f64>; 4] = [Vector3::zeros(); 4];
        let mut legs: [Vector3<f64>; 4] = [Vector3::zeros(); 4];
        for k in 0..samples {
            if smoothed && k > 0 {
                let (enter, leave) = (at(k as isize), at(k as isize - 2 * h as isize - 1));
                window.add(&(raw.q[enter] - origin), &raw.qd[enter], &raw.qdd[enter]);
                window.remove(&(raw.q[leave] - origin), &raw.qd[leave], &raw.qdd[leave]);
            }
            let (q, qd, qdd) = if smoothed {
                let (dq, qd, qdd) = window.mean(width);
                (origin + dq, qd, qdd)
            } else {
                let r = at(k as isize);
                (raw.q[r], raw.qd[r], raw.qdd[r])
            };
            let centre = at(k as isize - h as isize);
            let active = raw.active[centre] as usize;
            let mv = &segments[active.min(n - 1)].mv;
            let pose = Pose::from_vector(q);
            // The moves this sample's window (and its differences') hold.
            let lo = raw.active[at(k as isize - 2 * h as isize - 3)] as usize;
            let hi = (raw.active[at(k as isize)] as usize + 1).min(n - 1);
            let mut bad = false;
            if smoothed {
                let l = checked_lengths(model, machine, &pose)
                    .map_err(|e| fail(mv, GcodeErrorKind::Limit(e)))?;
                poses.rotate_right(1);
                legs.rotate_right(1);
                poses[0] = q;
                legs[0] = l.to_vector();
                for i in 0..3 {
                    if qd[i].abs() > vmax[i] * tol || qdd[i].abs() > amax[i] * tol {
                        bad = true;
                    }
                }
                for order in 1..=k.min(3) {
                    let (p, g) = (difference(&poses, order), difference(&legs, order));
                    let slack = if order == 3 { 1.0 } else { tol };
                    for i in 0..3 {
                        if (p[i] * scale[order]).abs() > pose_limits[order - 1][i] * slack
                            || (g[i] * scale[order]).abs() > leg_limits[order - 1] * slack
                        {
                            bad = true;
                        }
                    }
                }
            }
            // Within P of the programmed moves (at the planner's tool-point
            // metric): of the junctions the window spans, the largest P.
            let mut allowed: f64 = 0.0;
            for s in segments.get(lo..hi).into_iter().flatten() {
                if s.blend > 0.0 {
                    if let PathMode::Blend(p) = s.mv.path {
                        allowed = allowed.max(p);
                    }
                }
            }
            if allowed.is_finite() {
                let mut nearest = f64::INFINITY;
                for s in segments.get(lo..=hi).into_iter().flatten() {
                    let (a, b) = (s.mv.start.to_vector(), s.mv.end.to_vector());
                    nearest = nearest.min(segment_distance(&q, &a, &b, tool));
                }
                if nearest > allowed * tol + 1e-12 {
                    bad = true;
                }
            }
            if bad {
                for a in lo..=hi {
                    if offenders.last().map(|o| o.0) < Some(a) {
                        offenders.push((a, false));
                    }
                }
            }
            out.t.push(if smoothed { k as f64 * dt } else { raw.t[k] });
            out.q.push(pose);
            out.qd.push(qd);
            out.qdd.push(qdd);
            out.line.push(mv.line);
        }
        if !offenders.is_empty() {
            return Ok(Err(offenders));
        }
        let spread = 2.0 * h as f64 * dt;
        out.moves = segments
            .iter()
            .map(|s| PlannedMove {
                source: s.mv,
                start_time: s.start,
                duration: s.profile.duration + spread,
                peak_rate: s.profile.w_peak,
                blend: if s.blend > 0.0 { s.blend + spread } else { 0.0 },
            })
            .collect();
        Ok(Ok(out))
    }

    /// The smoothing time the plan was smoothed over, s (0: not smoothed,
    /// [`PlanOptions::jerk_limit`] false).
    pub fn smoothing_time(&self) -> f64 {
        self.smoothing
    }

    /// The moves, in program order, with their times.
    pub fn moves(&self) -> &[PlannedMove] {
        &self.moves
    }

    /// Sample times, s.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The source line of each sample (the first active move's).
    pub fn lines(&self) -> &[u32] {
        &self.line
    }

    /// The samples `(t, q, q̇, q̈)`, moved out (for an
    /// [`super::OwnedTrajectory::Samples`]).
    #[allow(clippy::type_complexity)]
    pub fn into_samples(self) -> (Vec<f64>, Vec<Pose>, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        (self.t, self.q, self.qd, self.qdd)
    }

    fn view(&self) -> SampledTrajectory<'_> {
        SampledTrajectory::from_validated(&self.t, &self.q, &self.qd, &self.qdd)
    }
}

/// An error of the options or the start pose, reported at line 1.
fn options_error(e: Error) -> GcodeError {
    GcodeError {
        line: 1,
        column: 1,
        kind: GcodeErrorKind::Limit(e),
    }
}

impl Trajectory for PlannedTrajectory {
    fn duration(&self) -> f64 {
        self.view().duration()
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        self.view().sample(t)
    }
    fn rate_bounds(&self, t0: f64, t1: f64) -> rps3_core::trajectory::RateBounds {
        self.view().rate_bounds(t0, t1)
    }
}

/// Write `trajectory` as a G-code program of `G93` inverse-time blocks, one
/// per `step` seconds (mm and degrees, 6 decimals), so a CNC runs it at the
/// trajectory's own speed: `G21 G90`, a `G0` to the start, `G64 P` with the
/// chord tolerance `tolerance_mm`, the `G1` blocks, `G94 M2`.
///
/// Errors: `step` not positive or giving over 10⁶ blocks; a trajectory that
/// leaves the stroke or TOW (the first violation, as
/// [`super::first_violation`] finds it at `step / 4`).
pub fn to_gcode<T: Trajectory + ?Sized, K: KinematicModel + ?Sized>(
    trajectory: &T,
    model: &K,
    machine: &Machine,
    step: f64,
    tolerance_mm: f64,
    title: &str,
) -> Result<std::string::String, Error> {
    use core::fmt::Write;
    let duration = trajectory.duration();
    if !(step.is_finite() && step > 0.0 && duration.is_finite()) || duration / step > 1e6 {
        return Err(Error::InvalidParameter {
            name: "step (positive, at most 1e6 blocks)",
        });
    }
    if !(0.0..=rps3_core::bounds::MAX_LENGTH * 1e3).contains(&tolerance_mm) {
        return Err(Error::InvalidParameter {
            name: "tolerance (0 … 1e6 mm)",
        });
    }
    if let Some(v) = super::first_violation(trajectory, model, machine, step / 4.0)? {
        return Err(v.error);
    }
    let deg = 180.0 / core::f64::consts::PI;
    let word = |q: &Pose| {
        std::format!(
            "Z{:.6} A{:.6} B{:.6}",
            q.z() * 1e3,
            q.alpha() * deg,
            q.beta() * deg
        )
    };
    let mut out = std::string::String::new();
    let clean: std::string::String = title
        .chars()
        .map(|c| {
            if c == '(' || c == ')' || c == '\n' {
                ' '
            } else {
                c
            }
        })
        .collect();
    let n = (duration / step).ceil() as usize;
    let _ = writeln!(out, "%");
    let _ = writeln!(out, "(rps3: {clean}, {n} G93 blocks of {step} s)");
    let _ = writeln!(out, "G21 G90 G94 G64 P{tolerance_mm}");
    let _ = writeln!(out, "G0 {}", word(&trajectory.sample(0.0).q));
    let _ = writeln!(out, "G93");
    let mut previous = 0.0;
    for k in 1..=n {
        let t = (k as f64 * step).min(duration);
        let minutes = (t - previous) / 60.0;
        previous = t;
        if minutes <= 0.0 {
            continue;
        }
        let _ = writeln!(
            out,
            "G1 {} F{:.9}",
            word(&trajectory.sample(t).q),
            1.0 / minutes
        );
    }
    let _ = writeln!(out, "G94");
    let _ = writeln!(out, "M2");
    let _ = writeln!(out, "%");
    Ok(out)
}
