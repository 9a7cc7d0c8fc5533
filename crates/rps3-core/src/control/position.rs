//! Position controllers: open loop, uncoupled PID, CCS and CCPM.
//!
//! One cycle (Fig. 3.3, 3.4):
//! 1. check the measured lengths `L` (finite, inside the stroke);
//! 2. forward kinematics warm-started from the last pose → `q_a`, and
//!    `q̇_a` by backward difference;
//! 3. reference `q_d`, `q̇_d` → `IK(q_d)` (checked against the limits);
//! 4. tracking and contour error `E_c = (E_rz, E_orα, E_orβ)` (3.13), leg
//!    contour error `E_rL = IK(q_a + E_c) − L` (3.14);
//! 5. the law:
//!    * open loop: `u = IK(q_d) − L₀`, the reference displacement (what the
//!      thesis's rig did with pulse commands);
//!    * uncoupled PID (Fig. 4.16): `u = PID(IK(q_d) − L)`;
//!    * CCS (Fig. 3.3): `u = PID(IK(q_d) − L) + PI(E_rL)`;
//!    * CCPM (Fig. 3.4): the workspace velocity command (3.21)
//!      `V = q̇_d + K_v E_c + K_i ∫E_c dt` is mapped to leg velocities by the
//!      exact Jacobian and integrated (3.22) into the precompensated leg
//!      reference `L_f`, then `u = PID(L_f − L) + PI(E_rL)` (3.24).
//!
//! **How (3.22)–(3.23) are read.** (3.22) integrates the leg velocities
//! `L̇ = J·V`. The feed part `q̇_d` of `V` integrates exactly to `IK(q_d)`.
//! For the correction, [`Precompensation::Pose`] (default) integrates it in
//! pose space, `q_f = q_d + ∫(K_v E_c + K_i∫E_c)dt`, and takes
//! `L_f = IK(q_f)` — the exact integral of `L̇ = J(q_f)·V`, with no
//! path-dependent error; [`Precompensation::LegEuler`] is the thesis's
//! literal Euler sum `Δₙ = Δₙ₋₁ + T·J(q_a)·(K_v E_c + K_i∫E_c)`,
//! `L_f = IK(q_d) + Δ`, kept for comparison. (3.23),
//! `E_L(n) = E_L(n−1) + [L_f(n) − L_t(n)]`, read literally sums position
//! errors, which would make the PID's P gain an integrator and its I gain a
//! double integrator; its symbols are the increments of reference and
//! measurement, so `E_L(n) = L_f(n) − L_t(n)`, the feed position error, is
//! used and the PID supplies the integral.
//!
//! **Keeping the precompensation normal to the path.** Both accumulators
//! (`∫E_c` and the pose offset) are projected onto the plane normal to the
//! current average direction V̄ every cycle
//! ([`ContourError::normal_part`](super::contour::ContourError::normal_part)).
//! On a curved path a correction accumulated while the path pointed one way
//! turns, as the path turns, into a component *along* the path: a lead or
//! lag the contour error cannot observe and so never removes. Left alone it
//! drifts — on the two-lap validation circle the unprojected contour error
//! grew tenfold per lap. The projection keeps CCPM what (3.17)–(3.18) mean it
//! to be, a correction of the contour error only.
//!
//! **What makes the difference** (the report's ablation, true distance to the
//! path, CCPM/CCS at T = 10 ms): from the thesis's version (`ccpm_thesis`:
//! leg-space Euler sums, Jacobian (2.20), no projection) the exact Jacobian and
//! the pose-space integration each change the ratio by < 1%; the projection
//! takes trajectory 2 from 0.28 to 0.047 and trajectory 4 from 0.47 to 0.012,
//! and leaves the corner (straight segments, no turning) at 0.20. The
//! projection is this project's departure from the thesis.
//!
//! **Limits.** The CCPM target `L_f` is checked against the stroke every
//! cycle: a target outside is clamped to the stroke and the cycle flagged
//! `saturated` (not a fault: the precompensation only shapes the reference,
//! the reference itself was checked). The final command clamp and its
//! back-calculation anti-windup live in [`super::servo`]; the presets set no
//! separate PID output limits, so the only clamp the integrators see is the
//! actuator's.
//!
//! Units: lengths in m, so the thesis's per-mm PID gains are multiplied by
//! 1000 (see `rps3_sim::presets`); the precompensation gains are per second
//! and carry over unchanged.
//!
//! **The command** is a leg displacement, m: the leg position the drive is
//! told to reach, relative to the lengths at reset — a position-mode
//! drive's setpoint minus its start. The PID and contour gains are therefore
//! m per m (k_i per s, k_d in s). A drive that takes another unit converts
//! once, in its own model: the identified legs (3.26) take control units,
//! `u / g` with `g` their DC gain in m per unit (a displacement the leg
//! settles to), the rig's card pulses, `u / pulse`. Gains written in such
//! a unit (the thesis's tables are in control units per mm) convert with
//! [`ContourGains::with_output_scale`].
//!
//! The three position laws share one configuration; CCPM adds the precompensation gains:
//!
//! ```
//! use rps3_core::control::{ContourGains, PidGains, PositionConfig, PositionController, PositionLaw, ServoConfig};
//! use rps3_core::kinematics::ThesisModel;
//! let pid = PidGains::new(80.0, 60.0, 0.5);
//! let gains = ContourGains { position: pid, contour: pid, precompensation_p: 25.0, precompensation_i: 15.0 };
//! for law in [PositionLaw::Uncoupled, PositionLaw::Ccs, PositionLaw::Ccpm] {
//!     let config = PositionConfig::new(law, gains, ServoConfig::new(1e-3, 1.0));
//!     PositionController::new(ThesisModel, config)?;
//! }
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::contour::ContourOptions;
use super::fault::{Fault, FaultCause};
use super::pid::{IncrementalPid, PidGains};
use super::servo::{Law, LawCommand, LawInput, SafeStop, Servo, ServoConfig, StopInput};
use super::Diagnostics;
use crate::error::{Error, Result};
use crate::kinematics::{
    thesis_length_jacobian, ForwardOptions, JacobianForm, KinematicModel, LegLengths, Pose,
};
use crate::machine::Machine;
use crate::scalar::{impl_cast, Real};
use nalgebra::Vector3;

/// Which position law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PositionLaw {
    /// The reference's leg displacement from the start, no feedback.
    OpenLoop,
    /// Independent PID per leg (Fig. 4.16).
    Uncoupled,
    /// Cross-coupled control (Fig. 3.3).
    Ccs,
    /// Cross-coupled precompensation (Fig. 3.4).
    Ccpm,
}

impl PositionLaw {
    /// Name used by the Python API.
    pub const fn name(self) -> &'static str {
        match self {
            PositionLaw::OpenLoop => "open_loop",
            PositionLaw::Uncoupled => "pid",
            PositionLaw::Ccs => "ccs",
            PositionLaw::Ccpm => "ccpm",
        }
    }
}

/// How CCPM turns the workspace velocity command into the leg reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precompensation {
    /// Integrate the correction in pose space, `q_f = q_d + ∫(K_v E_c + K_i∫E_c)`,
    /// and take `L_f = IK(q_f)`: the exact integral of `L̇ = J(q_f)·V` (default).
    Pose,
    /// The thesis's (3.22) literally: `Δ += T·J(q_a)·(K_v E_c + K_i∫E_c)`,
    /// `L_f = IK(q_d) + Δ`. Path-dependent: the Jacobian changes while Δ
    /// accumulates, which leaks orientation corrections into z.
    LegEuler,
}

/// Gains of the position laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContourGains<T: Real = f64> {
    /// PID on the leg position error: m of commanded displacement per m
    /// (k_i per s, k_d in s).
    pub position: PidGains<T>,
    /// PI on the leg contour error, m per m (k_d unused by the thesis).
    pub contour: PidGains<T>,
    /// Precompensation proportional gain K_v = K_ov, 1/s.
    pub precompensation_p: T,
    /// Precompensation integral gain K_i = K_oi, 1/s².
    pub precompensation_i: T,
}

impl<T: Real> ContourGains<T> {
    /// The same gains with the command expressed in a unit `s` times smaller
    /// (the PID and contour PI's output side, see
    /// [`PidGains::with_output_scale`]; the precompensation acts on the
    /// reference, in 1/s and 1/s², and is unchanged). Gains written in a
    /// drive's command units per m, times its metres per unit, are the
    /// laws' own.
    pub fn with_output_scale(self, s: T) -> Self {
        Self {
            position: self.position.with_output_scale(s),
            contour: self.contour.with_output_scale(s),
            ..self
        }
    }

    /// Whether all gains are finite and limits admissible.
    pub fn is_valid(&self) -> bool {
        self.position.is_valid()
            && self.contour.is_valid()
            && self.precompensation_p.is_finite()
            && self.precompensation_i.is_finite()
    }
}

impl_cast!(ContourGains {
    position: cast,
    contour: cast,
    precompensation_p: scalar,
    precompensation_i: scalar,
});

/// Configuration of a position controller (constant during a run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionConfig<T: Real = f64> {
    /// The law.
    pub law: PositionLaw,
    /// Its gains.
    pub gains: ContourGains<T>,
    /// Control period T, s (thesis: 0.01 s on the PCI-8134).
    pub dt: T,
    /// Largest commanded displacement from the start lengths, m (the final
    /// clamp).
    pub max_command: T,
    /// Contour-error thresholds.
    pub contour: ContourOptions<T>,
    /// Forward-kinematics settings (servo default: cap 8).
    pub forward: ForwardOptions<T>,
    /// CCPM integration of the precompensation.
    pub precompensation: Precompensation,
    /// Safe stop after a fault (position laws hold the measured position).
    pub safe_stop: SafeStop<T>,
    /// Back-calculation gain of the anti-windup, `[0, 1]` (see [`ServoConfig`]).
    pub anti_windup: T,
    /// CCPM: keep the accumulated precompensation normal to the path (this
    /// project's change; `false` is the thesis as written).
    pub projection: bool,
    /// CCPM (leg-space integration): which Jacobian maps the correction to the legs.
    pub jacobian: JacobianForm,
    /// CCPM: a command delay the controller is told about, periods. The
    /// precompensation then keeps its bandwidth below `1/(10(d+1)T)` (K_v
    /// scaled down to it, K_i by the square of the factor): on trajectory 2
    /// at T = 10 ms it then stays bounded up to 2 periods, as CCS does, with
    /// a smaller true contour error than CCS there. 0: none. (A predictor of
    /// the contour error d periods ahead was tried first and made the margin
    /// worse.)
    pub told_delay: u32,
}

impl PositionConfig {
    /// A configuration for `law` and `gains` (in m per m, see
    /// [`ContourGains`]) with the servo settings `servo` (period, the
    /// displacement limit in m and the defaults of [`ServoConfig::new`]). The
    /// rest is this project's default: pose-space precompensation with the
    /// normal projection and the exact Jacobian, no told delay, no
    /// feed-forward. In f64, as every setting is made; `cast` gives another
    /// scalar's. Gains written for a drive's own command unit convert with
    /// [`ContourGains::with_output_scale`]; the thesis's drives (the
    /// identified ARX legs, the rig's card) are in `rps3_sim::presets`.
    pub fn new(law: PositionLaw, gains: ContourGains, servo: ServoConfig) -> Self {
        Self {
            law,
            gains,
            dt: servo.dt,
            max_command: servo.max_command,
            contour: servo.contour,
            forward: servo.forward,
            precompensation: Precompensation::Pose,
            safe_stop: servo.safe_stop,
            anti_windup: servo.anti_windup,
            projection: true,
            jacobian: JacobianForm::Exact,
            told_delay: 0,
        }
    }

    /// This configuration as the thesis wrote CCPM: (3.21)–(3.22) integrated
    /// in leg space by Euler sums with the Jacobian (2.20), no normal
    /// projection, the (3.13) estimate with backward-difference rates, (3.23)
    /// read as `E_L = L_f − L_t` (see the module docs).
    pub fn as_thesis_ccpm(self) -> Self {
        Self {
            law: PositionLaw::Ccpm,
            precompensation: Precompensation::LegEuler,
            projection: false,
            jacobian: JacobianForm::Thesis,
            ..self
        }
    }
}

impl_cast!(PositionConfig {
    law: copy,
    gains: cast,
    dt: scalar,
    max_command: scalar,
    contour: cast,
    forward: cast,
    precompensation: copy,
    safe_stop: cast,
    anti_windup: scalar,
    projection: copy,
    jacobian: copy,
    told_delay: copy,
});

impl<T: Real> PositionConfig<T> {
    /// The shared part.
    pub fn servo(&self) -> ServoConfig<T> {
        ServoConfig {
            dt: self.dt,
            max_command: self.max_command,
            forward: self.forward,
            contour: self.contour,
            safe_stop: self.safe_stop,
            anti_windup: self.anti_windup,
        }
    }

    /// Errors: non-positive period or limit, non-finite gains.
    pub fn validate(&self) -> Result<()> {
        self.servo().validate()?;
        PositionControl::new(self).validate()
    }
}

/// The position laws (open loop, PID, CCS, CCPM) as a [`Law`]: gains and state.
#[derive(Clone, Copy, Debug)]
pub struct PositionControl<T: Real = f64> {
    /// The law.
    pub law: PositionLaw,
    /// Its gains.
    pub gains: ContourGains<T>,
    /// CCPM integration.
    pub precompensation: Precompensation,
    /// CCPM: project the accumulators normal to the path.
    pub projection: bool,
    /// CCPM leg-space integration: which Jacobian.
    pub jacobian: JacobianForm,
    /// CCPM: the command delay it is told, periods.
    pub told_delay: u32,
    position_pid: [IncrementalPid<T>; 3],
    contour_pid: [IncrementalPid<T>; 3],
    start_lengths: LegLengths<T>,
    contour_integral: Vector3<T>,
    /// CCPM accumulator: pose offset (`Pose`) or leg offset (`LegEuler`).
    offset: Vector3<T>,
}

impl<T: Real> PositionControl<T> {
    /// The law part of `config`, in its initial state.
    pub fn new(config: &PositionConfig<T>) -> Self {
        Self {
            law: config.law,
            gains: config.gains,
            precompensation: config.precompensation,
            projection: config.projection,
            jacobian: config.jacobian,
            told_delay: config.told_delay,
            position_pid: [IncrementalPid::new(); 3],
            contour_pid: [IncrementalPid::new(); 3],
            start_lengths: LegLengths::default(),
            contour_integral: Vector3::zeros(),
            offset: Vector3::zeros(),
        }
    }

    fn uses_contour(&self) -> bool {
        matches!(self.law, PositionLaw::Ccs | PositionLaw::Ccpm)
    }
}

/// Clamp the lengths `target` into the stroke (which bounds the drives'
/// readings: the lengths less the leg offsets); whether it had to be.
fn clamp_to_stroke<T: Real>(machine: &Machine<T>, target: &mut LegLengths<T>) -> bool {
    let s = machine.limits.stroke;
    let reading = machine.reading_of_length(target);
    let inside = reading.map(|x| x.clamp(s.min, s.max));
    let clamped = inside != reading;
    if clamped {
        *target = machine.length_of_reading(&inside);
    }
    clamped
}

impl<T: Real> Law<T> for PositionControl<T> {
    fn name(&self) -> &'static str {
        self.law.name()
    }

    fn validate(&self) -> Result<()> {
        if !self.gains.is_valid() {
            return Err(Error::InvalidParameter { name: "gains" });
        }
        Ok(())
    }

    fn reset<K: KinematicModel<T>>(
        &mut self,
        _model: &K,
        _machine: &Machine<T>,
        _start: &Pose<T>,
        start_lengths: &LegLengths<T>,
    ) {
        self.position_pid = [IncrementalPid::new(); 3];
        self.contour_pid = [IncrementalPid::new(); 3];
        self.start_lengths = *start_lengths;
        self.contour_integral = Vector3::zeros();
        self.offset = Vector3::zeros();
    }

    fn command<K: KinematicModel<T>>(
        &mut self,
        input: &LawInput<'_, K, T>,
        diag: &mut Diagnostics<T>,
    ) -> core::result::Result<LawCommand<T>, Fault> {
        let (machine, model, reference, dt) =
            (input.machine, input.model, input.reference, input.dt);
        let front = input.front;
        let measured = &input.measurement.lengths;
        let l_ref = front.reference_lengths;
        let err = front.error;
        let e_rl = front.leg_contour_error;
        let command_fault = |error| Fault {
            cause: FaultCause::Command,
            error,
        };
        let g = self.gains;
        // The reference leg rate only feeds ff1; skip the Jacobian when it is off.
        let leg_rate_ref = if g.position.ff1 != T::zero() {
            model
                .jacobian(machine, &reference.q)
                .map_err(command_fault)?
                * reference.qd
        } else {
            Vector3::zeros()
        };
        let mut target = l_ref;
        let mut saturated = false;
        if self.law == PositionLaw::Ccpm {
            // Told a delay of d periods, the precompensation loop keeps its
            // bandwidth below 1/(10(d+1)T): K_v is scaled down to that, K_i by
            // the square of the same factor (the loop's shape kept).
            let (kv, ki) = if self.told_delay > 0 {
                let cap = T::one() / (T::of(10.0 * f64::from(self.told_delay + 1)) * dt);
                let s = if g.precompensation_p > cap {
                    cap / g.precompensation_p
                } else {
                    T::one()
                };
                (g.precompensation_p * s, g.precompensation_i * s * s)
            } else {
                (g.precompensation_p, g.precompensation_i)
            };
            let on = self.projection;
            self.contour_integral =
                err.normal_part_if(on, &(self.contour_integral + err.contour * dt));
            let correction = err.contour * kv + self.contour_integral * ki;
            match self.precompensation {
                Precompensation::Pose => {
                    self.offset = err.normal_part_if(on, &(self.offset + correction * dt));
                    target = model
                        .lengths(machine, &(reference.q + self.offset))
                        .map_err(command_fault)?;
                }
                Precompensation::LegEuler => {
                    let qa = &front.estimate.pose;
                    let j = match self.jacobian {
                        JacobianForm::Exact => {
                            model.jacobian(machine, qa).map_err(command_fault)?
                        }
                        JacobianForm::Thesis => thesis_length_jacobian(machine, qa),
                    };
                    self.offset += j * correction * dt;
                    target += self.offset;
                }
            }
            saturated |= clamp_to_stroke(machine, &mut target);
        }
        diag.lengths_target = target;
        let (law, start) = (self.law, self.start_lengths.to_vector());
        let (target, measured) = (target.to_vector(), measured.to_vector());
        let l_ref = l_ref.to_vector();
        // One leg's command, from that leg's components: three calls of
        // straight-line code, as the thesis's per-leg loops are.
        let leg = |pid: &mut IncrementalPid<T>,
                   contour_pid: &mut IncrementalPid<T>,
                   [target, measured, start, l_ref, rate, e_rl]: [T; 6]| {
            let e = target - measured;
            let u = match law {
                PositionLaw::OpenLoop => l_ref - start,
                PositionLaw::Uncoupled => pid.step(&g.position, e, rate, dt),
                PositionLaw::Ccs | PositionLaw::Ccpm => {
                    pid.step(&g.position, e, rate, dt)
                        + contour_pid.step(&g.contour, e_rl, T::zero(), dt)
                }
            };
            (u, pid.saturated || contour_pid.saturated)
        };
        let [p1, p2, p3] = &mut self.position_pid;
        let [c1, c2, c3] = &mut self.contour_pid;
        let (r, c) = (leg_rate_ref, e_rl);
        let (x, s1) = leg(p1, c1, [target.x, measured.x, start.x, l_ref.x, r.x, c.x]);
        let (y, s2) = leg(p2, c2, [target.y, measured.y, start.y, l_ref.y, r.y, c.y]);
        let (z, s3) = leg(p3, c3, [target.z, measured.z, start.z, l_ref.z, r.z, c.z]);
        saturated |= s1 || s2 || s3;
        let u = Vector3::new(x, y, z);
        Ok(LawCommand {
            command: u,
            saturated,
        })
    }

    fn unwind(&mut self, _machine: &Machine<T>, _pose: &Pose<T>, excess: &Vector3<T>, gain: T) {
        if self.law == PositionLaw::OpenLoop {
            return;
        }
        // Only integrators that exist (k_i ≠ 0) are backed off.
        let pos = self.gains.position.ki != T::zero();
        let contour = self.uses_contour() && self.gains.contour.ki != T::zero();
        if !pos && !contour {
            return;
        }
        let pids = self
            .position_pid
            .iter_mut()
            .zip(self.contour_pid.iter_mut());
        for ((pid, contour_pid), &excess_i) in pids.zip(excess.iter()) {
            let p = if pos { pid.integral.abs() } else { T::zero() };
            let c = if contour {
                contour_pid.integral.abs()
            } else {
                T::zero()
            };
            // Share the excess between the two integrators by their size.
            let share = if p + c > T::zero() {
                p / (p + c)
            } else if pos {
                T::one()
            } else {
                T::zero()
            };
            let cut = gain * excess_i;
            if pos {
                pid.unwind(cut * share);
            }
            if contour {
                contour_pid.unwind(cut * (T::one() - share));
            }
        }
    }

    fn enter_safe_stop(&mut self) {
        // Bumpless: the contour PI's last output moves into the position
        // PID's integral, which alone holds the position from here on.
        let pids = self
            .position_pid
            .iter_mut()
            .zip(self.contour_pid.iter_mut());
        for (pid, contour_pid) in pids {
            pid.integral += contour_pid.output;
            pid.output += contour_pid.output;
            *contour_pid = IncrementalPid::new();
        }
    }

    fn safe_stop<K: KinematicModel<T>>(&mut self, input: &StopInput<'_, K, T>) -> Vector3<T> {
        if self.law == PositionLaw::OpenLoop {
            // Open loop holds by commanding the held displacement.
            return input.hold_lengths - self.start_lengths;
        }
        if input.estimate.is_none() {
            return input.fault_command;
        }
        let measured = input.measurement.lengths;
        let mut gains = self.gains.position;
        gains.ff1 = T::zero();
        let mut u = Vector3::zeros();
        for (i, (u_i, pid)) in u.iter_mut().zip(self.position_pid.iter_mut()).enumerate() {
            let hold_error = input.hold_lengths[i] - measured[i];
            *u_i = pid.step(&gains, hold_error, T::zero(), input.dt);
        }
        u
    }
}

/// A position controller: [`PositionControl`] in the [`Servo`] skeleton.
pub type PositionController<K, T = f64> = Servo<PositionControl<T>, K, T>;

impl<T: Real, K: KinematicModel<T>> Servo<PositionControl<T>, K, T> {
    /// A controller in its initial state. Errors: invalid configuration.
    pub fn new(model: K, config: PositionConfig<T>) -> Result<Self> {
        Servo::from_parts(model, PositionControl::new(&config), config.servo())
    }
}
