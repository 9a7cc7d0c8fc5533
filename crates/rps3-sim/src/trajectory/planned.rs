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
//! (`|J(q(u))·Δq|·u̇ ≤ v_leg` on 17 points of the move); its acceleration the
//! smallest of the pose acceleration limits and a share of the legs', the
//! rest kept for their curvature term `l''(u)·u̇²`. Rapids (`G0`) go as fast as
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
//! through the exact Jacobian at the corner, every leg's, is `τ = c·v`; the
//! tolerance `P` then bounds `v² ≤ 8P / (c·|W e|)`, and each ramp (`c·v²/2`
//! of path) takes at most a quarter of its move. Collinear moves (`e = 0`)
//! need no blend: they meet at the smaller of their speed limits. Then one
//! backward and one forward pass over the whole program (the look-ahead
//! window is the program: a move's entry speed is whatever its own length
//! and everything after it allow, so no shorter window is exact) bound each
//! junction by what the move between can reach, in closed form:
//! `v² (1 + a·c) ≤ v_other² + 2a (L − r_other)` with `r` the other end's ramp.
//! Each move then runs the fastest profile from its entry to its exit speed:
//! ramp, trapezoid, ramp. `G61`, dwells (`G4`) and the
//! program's ends stop.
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
    fn new(ramp_in: f64, w_in: f64, w_out: f64, ramp_out: f64, w_max: f64, accel: f64) -> Self {
        let middle = (1.0 - 0.5 * (w_in * ramp_in + w_out * ramp_out)).max(0.0);
        let mut w_peak = libm::sqrt(accel * middle + 0.5 * (w_in * w_in + w_out * w_out));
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

/// Share of the legs' acceleration limit a move's tangential acceleration,
/// or a blend's change of velocity, may use (at any time one of them acts:
/// a move's own acceleration never overlaps a blend); the rest is kept for
/// the curvature term `l''(u)·u̇²`. The pose coordinates are linear in `u`
/// on a move and in a blend, so their limits are used whole.
const ACCEL_SHARE: f64 = 0.75;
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
    for k in 0..POINTS {
        let l1 = first[k];
        let (a, b) = (k.saturating_sub(1), (k + 1).min(POINTS - 1));
        let l2 = (first[b] - first[a]) / (h * (b - a) as f64);
        for i in 0..3 {
            if l1[i].abs() > 0.0 {
                rate = rate.min(SPEED_MARGIN * lim.leg_speed / l1[i].abs());
                accel = accel.min(ACCEL_SHARE * lim.leg_acceleration / l1[i].abs());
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

    /// The look-ahead: each junction's path speed (at the tool point's
    /// metric) and blend time, then each move's profile between them.
    fn lay_out<K: KinematicModel + ?Sized>(
        segments: &mut [Segment],
        slow: &[f64],
        machine: &Machine,
        model: &K,
        options: &PlanOptions,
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
            let (rate, accel) = move_limits(model, machine, &s.mv, &s.dq)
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
        let (_, amax) = limit_of(&machine.motion);
        let lim = &machine.motion;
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
                ck = ck.max(le[i].abs() / (ACCEL_SHARE * lim.leg_acceleration));
            }
            let mut vj = v_max[k - 1].min(v_max[k]);
            if ck > 0.0 {
                // The blend is a parabola: over time τ at speed v it leaves
                // the corner by at most τ·|W e|·v / 8 (W: the tool point's
                // metric), so the tolerance P bounds v² c |W e| / 8; and each
                // ramp, v² c / 2 of path, takes at most a quarter of its move.
                let tol = match a.mv.path {
                    PathMode::Blend(p) => p,
                    PathMode::ExactStop => 0.0,
                };
                let we = weighted(&e, tool).norm();
                if we > 0.0 && tol.is_finite() {
                    vj = vj.min(libm::sqrt(8.0 * tol / (we * ck)));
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
                )
            };
            s.blend = if length[k] == 0.0 {
                0.0
            } else {
                s.profile.ramp_out
            };
            t += s.profile.duration - s.blend;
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
                peak_rate: s.profile.w_peak,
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
