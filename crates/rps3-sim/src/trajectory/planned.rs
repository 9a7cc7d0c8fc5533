//! Planned trajectories from G-code (`std`): moves from [`crate::gcode`]
//! become one trajectory under the machine's [`MotionLimits`] in pose space
//! **and in leg space**.
//!
//! Each move is a straight line in `(z, α, β)`, `q = q₀ + u·Δq`, run on a
//! trapezoidal profile of its path parameter `u ∈ [0, 1]`. Its peak rate is
//! the smallest of: the programmed feed (`1/T_nominal`), each pose
//! coordinate's speed limit, and each leg's speed limit through the exact
//! Jacobian (`|J(q(u))·Δq|·u̇ ≤ v_leg` on 17 points of the move); its
//! acceleration the smallest of the pose and leg acceleration limits, with a
//! share of the leg acceleration kept for the curvature term `l''(u)·u̇²`.
//! Rapids (`G0`) go as fast as these limits allow.
//!
//! `G61` stops at every corner. `G64 P` blends a move into the next by
//! overlapping the end of one profile with the start of the next
//! (superposition, as LinuxCNC's parabolic blend): the overlap is the longest
//! whose deviation from the programmed corner stays within `P`. P is a
//! length; it applies to the tool point at [`PlanOptions::tool_length`] below
//! the platform centre, whose displacement for small tilts is
//! `√(Δz² + (d·Δα)² + (d·Δβ)²)` — the metric the deviation is measured in.
//! Dwells (`G4`) stop before and after.
//!
//! Every sample is then checked against the stroke and TOW (a failure names
//! the line of the move) and against the speed and acceleration limits; a
//! blend that breaks a limit falls back to an exact stop, a move that still
//! breaks one is slowed, and planning fails naming the line if that does not
//! converge. Jerk is not limited (trapezoids; S-curves are future work).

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
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            start: Pose::new(0.270, 0.0, 0.0),
            path: PathMode::Blend(f64::INFINITY),
            tool_length: 0.1,
            sample_period: 1e-3,
            max_samples: 5_000_000,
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
}

/// Profile of one move's path parameter: trapezoid (or triangle) from 0 to 1.
#[derive(Clone, Copy, Debug)]
struct Profile {
    rate: f64,
    accel: f64,
    t_acc: f64,
    duration: f64,
}

impl Profile {
    fn new(rate: f64, accel: f64) -> Self {
        if rate * rate / accel >= 1.0 {
            let rate = libm::sqrt(accel);
            let t_acc = rate / accel;
            Self {
                rate,
                accel,
                t_acc,
                duration: 2.0 * t_acc,
            }
        } else {
            Self {
                rate,
                accel,
                t_acc: rate / accel,
                duration: 1.0 / rate + rate / accel,
            }
        }
    }

    fn dwell(seconds: f64) -> Self {
        Self {
            rate: 0.0,
            accel: 0.0,
            t_acc: 0.0,
            duration: seconds,
        }
    }

    /// (u, u̇, ü) at time τ since the start.
    fn at(&self, tau: f64) -> (f64, f64, f64) {
        if self.rate == 0.0 || tau <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if tau >= self.duration {
            return (1.0, 0.0, 0.0);
        }
        let (v, a, ta, d) = (self.rate, self.accel, self.t_acc, self.duration);
        if tau < ta {
            (0.5 * a * tau * tau, a * tau, a)
        } else if tau <= d - ta {
            (0.5 * a * ta * ta + v * (tau - ta), v, 0.0)
        } else {
            let r = d - tau;
            (1.0 - 0.5 * a * r * r, a * r, -a)
        }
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

/// Share of the acceleration limits each move's tangential acceleration may
/// use: two blended moves add theirs in the overlap; the rest is kept for the
/// curvature term of the legs.
const ACCEL_SHARE_BLENDED: f64 = 0.45;
const ACCEL_SHARE_STOPPED: f64 = 0.75;
const CURVATURE_SHARE: f64 = 0.1;
const SPEED_MARGIN: f64 = 0.98;
const POINTS: usize = 17;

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

/// Largest path rate and acceleration of a straight move under the limits.
fn move_limits<K: KinematicModel + ?Sized>(
    model: &K,
    machine: &Machine,
    mv: &GcodeMove,
    dq: &Vector3<f64>,
    share: f64,
) -> Result<(f64, f64), Error> {
    let lim = &machine.motion;
    let (vmax, amax) = limit_of(lim);
    let mut rate = match mv.kind {
        MoveKind::Feed { duration } if duration > 0.0 => 1.0 / duration,
        _ => f64::INFINITY,
    };
    let mut accel = f64::INFINITY;
    for i in 0..3 {
        let d = dq[i].abs();
        if d > 0.0 {
            rate = rate.min(SPEED_MARGIN * vmax[i] / d);
            accel = accel.min(share * amax[i] / d);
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
    for k in 0..POINTS {
        let l1 = first[k];
        let (a, b) = (k.saturating_sub(1), (k + 1).min(POINTS - 1));
        let l2 = (first[b] - first[a]) / (h * (b - a) as f64);
        for i in 0..3 {
            if l1[i].abs() > 0.0 {
                rate = rate.min(SPEED_MARGIN * lim.leg_speed / l1[i].abs());
                accel = accel.min(share * lim.leg_acceleration / l1[i].abs());
            }
            if l2[i].abs() > 0.0 {
                rate = rate.min(libm::sqrt(
                    CURVATURE_SHARE * lim.leg_acceleration / l2[i].abs(),
                ));
            }
        }
    }
    Ok((rate, accel))
}

fn weighted(v: &Vector3<f64>, tool: f64) -> Vector3<f64> {
    Vector3::new(v.x, v.y * tool, v.z * tool)
}

fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let n = ab.norm_squared();
    let s = if n > 0.0 {
        ((p - a).dot(&ab) / n).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

/// Largest deviation from the corner of two moves blended over `tau`.
fn blend_deviation(a: &Segment, b: &Segment, tau: f64, tool: f64) -> f64 {
    let corner = weighted(&a.mv.end.to_vector(), tool);
    let (wa, wb) = (weighted(&a.dq, tool), weighted(&b.dq, tool));
    let (p0, p2) = (corner - wa, corner + wb);
    let mut worst: f64 = 0.0;
    for k in 0..=32 {
        let s = tau * k as f64 / 32.0;
        let (ua, _, _) = a.profile.at(a.profile.duration - tau + s);
        let (ub, _, _) = b.profile.at(s);
        let p = corner - wa * (1.0 - ua) + wb * ub;
        let d = distance_to_segment(&p, &p0, &corner).min(distance_to_segment(&p, &corner, &p2));
        worst = worst.max(d);
    }
    worst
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
        let mut slow = vec![1.0_f64; segments.len()];
        for _attempt in 0..24 {
            Self::lay_out(&mut segments, &slow, machine, model, options)?;
            match Self::sample(&segments, machine, model, options)? {
                Ok(planned) => return Ok(planned),
                Err((k, in_blend)) => {
                    if in_blend && segments[k].blend_allowed {
                        segments[k].blend_allowed = false;
                    } else {
                        slow[k] *= 0.8;
                    }
                }
            }
        }
        Err(fail(&moves[0], GcodeErrorKind::Unplannable))
    }

    fn lay_out<K: KinematicModel + ?Sized>(
        segments: &mut [Segment],
        slow: &[f64],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
    ) -> Result<(), GcodeError> {
        let n = segments.len();
        for k in 0..n {
            let blended = segments[k].blend_allowed || (k > 0 && segments[k - 1].blend_allowed);
            let share = if blended {
                ACCEL_SHARE_BLENDED
            } else {
                ACCEL_SHARE_STOPPED
            };
            let s = &mut segments[k];
            if let MoveKind::Dwell { seconds } = s.mv.kind {
                s.profile = Profile::dwell(seconds);
                continue;
            }
            if s.dq.iter().all(|x| *x == 0.0) {
                s.profile = Profile::dwell(0.0);
                continue;
            }
            let (rate, accel) = move_limits(model, machine, &s.mv, &s.dq, share)
                .map_err(|e| fail(&s.mv, GcodeErrorKind::Limit(e)))?;
            if !(rate.is_finite() && accel.is_finite() && rate > 0.0 && accel > 0.0) {
                return Err(fail(&s.mv, GcodeErrorKind::Unplannable));
            }
            s.rate = rate * slow[k];
            s.accel = accel * slow[k] * slow[k];
            s.profile = Profile::new(s.rate, s.accel);
        }
        let mut t = 0.0;
        for k in 0..n {
            segments[k].start = t;
            let mut tau = 0.0;
            if k + 1 < n && segments[k].blend_allowed {
                let (a, b) = (&segments[k], &segments[k + 1]);
                let longest = a.profile.t_acc.min(b.profile.t_acc);
                let tol = match a.mv.path {
                    PathMode::Blend(tol) => tol,
                    PathMode::ExactStop => 0.0,
                };
                if longest > 0.0 && a.profile.rate > 0.0 && b.profile.rate > 0.0 {
                    if blend_deviation(a, b, longest, options.tool_length) <= tol {
                        tau = longest;
                    } else {
                        let (mut lo, mut hi) = (0.0, longest);
                        for _ in 0..40 {
                            let mid = 0.5 * (lo + hi);
                            if blend_deviation(a, b, mid, options.tool_length) <= tol {
                                lo = mid;
                            } else {
                                hi = mid;
                            }
                        }
                        tau = lo;
                    }
                }
            }
            segments[k].blend = tau;
            t += segments[k].profile.duration - tau;
        }
        Ok(())
    }

    /// Sample the laid-out moves and check every sample; `Ok(Err((k, in
    /// blend)))` names the move whose sample broke a speed or acceleration
    /// limit.
    #[allow(clippy::type_complexity)]
    fn sample<K: KinematicModel + ?Sized>(
        segments: &[Segment],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
    ) -> Result<Result<Self, (usize, bool)>, GcodeError> {
        let n = segments.len();
        let last = &segments[n - 1];
        let end = last.start + last.profile.duration;
        let dt = options.sample_period;
        let steps = (end / dt).ceil().max(1.0);
        if steps.is_nan() || steps >= options.max_samples as f64 {
            return Err(fail(
                &last.mv,
                GcodeErrorKind::Limit(Error::BufferTooSmall {
                    buffer: "planned samples (PlanOptions::max_samples)",
                    needed: if steps < usize::MAX as f64 {
                        steps as usize + 1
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
        let mut out = Self {
            t: Vec::with_capacity(steps + 1),
            q: Vec::with_capacity(steps + 1),
            qd: Vec::with_capacity(steps + 1),
            qdd: Vec::with_capacity(steps + 1),
            line: Vec::with_capacity(steps + 1),
            moves: Vec::with_capacity(n),
        };
        let mut first = 0usize;
        // Σ Δq of the moves before `first`, which have finished.
        let mut done = origin;
        let mut prev_leg_rate: Option<Vector3<f64>> = None;
        for step in 0..=steps {
            let t = (step as f64 * dt).min(end);
            while first + 1 < n && segments[first].start + segments[first].profile.duration < t {
                done += segments[first].dq;
                first += 1;
            }
            let mut q = done;
            let (mut qd, mut qdd) = (Vector3::zeros(), Vector3::zeros());
            let mut active = first;
            let mut in_blend = false;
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
            if count > 1 {
                in_blend = true;
            }
            let pose = Pose::from_vector(q);
            let mv = &segments[active].mv;
            checked_lengths(model, machine, &pose)
                .map_err(|e| fail(mv, GcodeErrorKind::Limit(e)))?;
            for i in 0..3 {
                if qd[i].abs() > vmax[i] * tol || qdd[i].abs() > amax[i] * tol {
                    return Ok(Err((active, in_blend)));
                }
            }
            let j = model
                .jacobian(machine, &pose)
                .map_err(|e| fail(mv, GcodeErrorKind::Limit(e)))?;
            let leg_rate = j * qd;
            if leg_rate.amax() > lim.leg_speed * tol {
                return Ok(Err((active, in_blend)));
            }
            if let Some(prev) = prev_leg_rate {
                // Leg acceleration over one sample (a mean: the profile's
                // acceleration is piecewise constant).
                if step > 0 && ((leg_rate - prev) / dt).amax() > lim.leg_acceleration * tol {
                    return Ok(Err((active, in_blend)));
                }
            }
            prev_leg_rate = Some(leg_rate);
            if out.t.last().is_some_and(|last| t <= *last) {
                continue;
            }
            out.t.push(t);
            out.q.push(pose);
            out.qd.push(qd);
            out.qdd.push(qdd);
            out.line.push(mv.line);
        }
        if out.t.len() < 2 {
            // A program of zero-length moves: stand still for one sample.
            let (q, l) = (
                out.q.first().copied().unwrap_or(Pose::from_vector(origin)),
                last.mv.line,
            );
            out.t = vec![0.0, dt];
            out.q = vec![q, q];
            out.qd = vec![Vector3::zeros(); 2];
            out.qdd = vec![Vector3::zeros(); 2];
            out.line = vec![l, l];
        }
        out.moves = segments
            .iter()
            .map(|s| PlannedMove {
                source: s.mv,
                start_time: s.start,
                duration: s.profile.duration,
                peak_rate: s.profile.rate,
                blend: s.blend,
            })
            .collect();
        Ok(Ok(out))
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
