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
//!    * open loop: `u = (IK(q_d) − L₀)/g₀`, the reference displacement over
//!      the leg's DC gain (what the thesis's rig did with pulse commands);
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
//! Units: lengths in m, so the thesis's per-mm PID gains are multiplied by
//! 1000 (see [`super::presets`]); the precompensation gains are per second
//! and carry over unchanged.

use super::contour::ContourOptions;
use super::estimator::PoseEstimator;
use super::fault::{Fault, FaultCause, FaultLatch};
use super::pid::{IncrementalPid, PidGains};
use super::{Controller, Measurement, StepOutput};
use crate::error::{Error, Result};
use crate::kinematics::{checked_lengths, ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::trajectory::TrajectorySample;
use nalgebra::Vector3;

/// Which position law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PositionLaw {
    /// Reference displacement over the leg's DC gain, no feedback.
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
pub struct ContourGains {
    /// PID on the leg position error (control units per m).
    pub position: PidGains,
    /// PI on the leg contour error (control units per m; k_d unused by the thesis).
    pub contour: PidGains,
    /// Precompensation proportional gain K_v = K_ov, 1/s.
    pub precompensation_p: f64,
    /// Precompensation integral gain K_i = K_oi, 1/s².
    pub precompensation_i: f64,
}

impl ContourGains {
    /// Whether all gains are finite and limits admissible.
    pub fn is_valid(&self) -> bool {
        self.position.is_valid()
            && self.contour.is_valid()
            && self.precompensation_p.is_finite()
            && self.precompensation_i.is_finite()
    }
}

/// Configuration of a position controller (constant during a run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionConfig {
    /// The law.
    pub law: PositionLaw,
    /// Its gains.
    pub gains: ContourGains,
    /// Control period T, s (thesis: 0.01 s on the PCI-8134).
    pub dt: f64,
    /// Largest command magnitude, control units (bounds every law's output).
    pub max_command: f64,
    /// Open-loop gain per leg: control units per m of displacement (the
    /// inverse DC gain of the leg model).
    pub open_loop_gain: Vector3<f64>,
    /// Contour-error thresholds.
    pub contour: ContourOptions,
    /// Forward-kinematics settings.
    pub forward: ForwardOptions,
    /// CCPM integration of the precompensation.
    pub precompensation: Precompensation,
}

impl PositionConfig {
    /// A configuration with the thesis's defaults for `law` and `gains`:
    /// T = 0.01 s, command limit 1000 u, open-loop gain 1/DC gain of (3.26).
    pub fn new(law: PositionLaw, gains: ContourGains) -> Self {
        let g = 1.0 / crate::actuator::LegTransferFunction::thesis().dc_gain();
        Self {
            law,
            gains,
            dt: 0.01,
            max_command: 1000.0,
            open_loop_gain: Vector3::new(g, g, g),
            contour: ContourOptions::default(),
            forward: ForwardOptions::default(),
            precompensation: Precompensation::Pose,
        }
    }

    /// Errors: non-positive period or limit, non-finite gains.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        if self.max_command.is_nan() || self.max_command <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "max_command",
            });
        }
        if !self.gains.is_valid() || !self.open_loop_gain.iter().all(|x| x.is_finite()) {
            return Err(Error::InvalidParameter { name: "gains" });
        }
        Ok(())
    }
}

/// A position controller: configuration, kinematic model and state.
#[derive(Clone, Copy, Debug)]
pub struct PositionController<K: KinematicModel> {
    /// Constant configuration.
    pub config: PositionConfig,
    /// The kinematic model the controller believes in.
    pub model: K,
    position_pid: [IncrementalPid; 3],
    contour_pid: [IncrementalPid; 3],
    estimator: PoseEstimator,
    start_lengths: LegLengths,
    contour_integral: Vector3<f64>,
    /// CCPM accumulator: pose offset (`Pose`) or leg offset (`LegEuler`).
    precompensation: Vector3<f64>,
    latch: FaultLatch,
}

impl<K: KinematicModel> PositionController<K> {
    /// A controller in its initial state. Errors: invalid configuration.
    pub fn new(model: K, config: PositionConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            model,
            position_pid: [IncrementalPid::new(); 3],
            contour_pid: [IncrementalPid::new(); 3],
            estimator: PoseEstimator::new(Vector3::zeros(), Vector3::zeros()),
            start_lengths: Vector3::zeros(),
            contour_integral: Vector3::zeros(),
            precompensation: Vector3::zeros(),
            latch: FaultLatch::default(),
        })
    }
}

impl<K: KinematicModel> Controller for PositionController<K> {
    fn reset(&mut self, _machine: &Machine, start: &Pose, start_lengths: &LegLengths) {
        self.position_pid = [IncrementalPid::new(); 3];
        self.contour_pid = [IncrementalPid::new(); 3];
        self.estimator = PoseEstimator::new(*start, *start_lengths);
        self.start_lengths = *start_lengths;
        self.contour_integral = Vector3::zeros();
        self.precompensation = Vector3::zeros();
        self.latch.reset(Vector3::zeros());
    }

    fn fault(&self) -> Option<Fault> {
        self.latch.fault
    }

    fn step(
        &mut self,
        machine: &Machine,
        reference: &TrajectorySample,
        measurement: &Measurement,
    ) -> StepOutput {
        let measured = &measurement.lengths;
        let previous = self.estimator.pose;
        if let Some(out) = self.latch.held(previous) {
            return out;
        }
        let cfg = self.config;
        let dt = cfg.dt;
        // 1.–4. Measurement, forward kinematics, reference, errors.
        let front = match self.estimator.front(
            &self.model,
            machine,
            reference,
            measured,
            &cfg.forward,
            &cfg.contour,
            dt,
        ) {
            Ok(f) => f,
            Err((fault, diag)) => return self.latch.trip(fault, diag),
        };
        let qa = front.estimate.pose;
        let l_ref = front.reference_lengths;
        let err = front.error;
        let e_rl = front.diagnostics.leg_contour_error;
        let mut diag = front.diagnostics;
        // 5. The law.
        let g = &cfg.gains;
        // The reference leg rate only feeds ff1; skip the Jacobian when it is off.
        let leg_rate_ref = if g.position.ff1 != 0.0 {
            self.model.jacobian(machine, &reference.q) * reference.qd
        } else {
            Vector3::zeros()
        };
        let mut target = l_ref;
        if cfg.law == PositionLaw::Ccpm {
            self.contour_integral = err.normal_part(&(self.contour_integral + err.contour * dt));
            let correction =
                err.contour * g.precompensation_p + self.contour_integral * g.precompensation_i;
            match cfg.precompensation {
                Precompensation::Pose => {
                    self.precompensation =
                        err.normal_part(&(self.precompensation + correction * dt));
                    target = self
                        .model
                        .lengths(machine, &(reference.q + self.precompensation));
                }
                Precompensation::LegEuler => {
                    let j = self.model.jacobian(machine, &qa);
                    self.precompensation += j * correction * dt;
                    target += self.precompensation;
                }
            }
        }
        diag.lengths_target = target;
        let mut u = Vector3::zeros();
        for i in 0..3 {
            let e = target[i] - measured[i];
            u[i] = match cfg.law {
                PositionLaw::OpenLoop => (l_ref[i] - self.start_lengths[i]) * cfg.open_loop_gain[i],
                PositionLaw::Uncoupled => {
                    self.position_pid[i].step(&g.position, e, leg_rate_ref[i], dt)
                }
                PositionLaw::Ccs | PositionLaw::Ccpm => {
                    self.position_pid[i].step(&g.position, e, leg_rate_ref[i], dt)
                        + self.contour_pid[i].step(&g.contour, e_rl[i], 0.0, dt)
                }
            };
        }
        if !u.iter().all(|x| x.is_finite()) {
            let fault = Fault {
                cause: FaultCause::Command,
                error: Error::NonFinite { input: "command" },
            };
            return self.latch.trip(fault, diag);
        }
        let limit = cfg.max_command;
        let saturated = u.amax() > limit;
        let u = u.map(|x| x.clamp(-limit, limit));
        self.latch.accept(u, saturated, diag)
    }
}

/// Leg lengths of the reference pose, checked: finite reference (pose and
/// rate) inside the stroke and TOW limits. Shared by every law.
pub fn reference_lengths<K: KinematicModel + ?Sized>(
    model: &K,
    machine: &Machine,
    reference: &TrajectorySample,
) -> Result<LegLengths> {
    let finite = reference
        .q
        .iter()
        .chain(reference.qd.iter())
        .chain(reference.qdd.iter())
        .all(|x| x.is_finite());
    if !finite {
        return Err(Error::NonFinite { input: "reference" });
    }
    checked_lengths(model, machine, &reference.q)
}
