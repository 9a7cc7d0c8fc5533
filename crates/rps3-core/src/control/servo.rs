//! The controller skeleton every law runs in: one estimator, one fault latch,
//! one final clamp with anti-windup, one safe stop.
//!
//! A cycle of [`Servo`]:
//! 1. if a fault is latched, run the law's [`Law::safe_stop`] (see below);
//! 2. the shared front half ([`PoseEstimator::front`]): measurement checks,
//!    forward kinematics warm-started from the last pose, the checked reference
//!    `IK(q_d)`, tracking and contour error (3.13), leg contour error (3.14);
//! 3. the law's [`Law::command`] from that one estimate;
//! 4. the final clamp `|uᵢ| ≤ max_command`; the part cut off, `u − sat(u)`, is
//!    handed back to the law ([`Law::unwind`]), which removes
//!    `anti_windup · (u − sat(u))` from its integrators (back-calculation with
//!    tracking time `T_t = T/anti_windup`), so an integrator cannot wind up
//!    while the actuator is saturated;
//! 5. `saturated` reports every clamp: the law's own (PID output limits, the
//!    CCPM target held inside the stroke) and the final one.
//!
//! Any failure in 2–4 (a measurement outside the stroke, forward kinematics
//! failing — including the iteration cap, which is small for servo use —, a
//! reference outside the limits, a non-finite command) latches a [`Fault`]
//! until [`Controller::reset`]. From then on the law's safe stop runs, never a
//! stale command held forever:
//!
//! * position laws hold the measured position at the fault (their position PID
//!   on `L_hold − L`, the contour terms folded into it bumplessly);
//! * force laws ramp from the last command to the gravity-holding forces
//!   `G(q_fault)` (or to zero, [`ForceStopTarget`]) over [`SafeStop::ramp_time`];
//! * hybrid laws drop the force loop and withdraw from the contact along the
//!   surface normal by [`SafeStop::withdraw_distance`] over the ramp time,
//!   under their position PD.
//!
//! A safe-stop cycle whose measurement is itself unusable uses no feedback:
//! position laws hold the last command, force and hybrid laws follow the ramp.
//!
//! **Worst-case cycle.** The estimator's forward kinematics is capped at
//! [`ForwardOptions::servo`]`().max_iterations` (8) Newton steps; a warm start
//! needs one or two. Reaching the cap is a fault, so no cycle costs more than
//! eight Newton steps (each a lengths + Jacobian evaluation and a 3×3
//! inverse, ~0.1 µs for the thesis model on the benchmark machine: ≲ 1 µs of FK
//! on top of the law; see `benches/REPORT.md`).
//!
//! The skeleton's settings: the period and the one clamp of the command; a nonsensical period is refused when the controller is built.
//!
//! ```
//! use rps3_core::control::{ContourGains, PidGains, PositionConfig, PositionController, PositionLaw, ServoConfig};
//! use rps3_core::kinematics::ThesisModel;
//! let pid = PidGains::new(80.0, 0.0, 0.0);
//! let gains = ContourGains { position: pid, contour: pid, precompensation_p: 0.0, precompensation_i: 0.0 };
//! let bad = PositionConfig::new(PositionLaw::Uncoupled, gains, ServoConfig::new(-1e-3, 1.0));
//! assert!(PositionController::new(ThesisModel, bad).is_err());
//! ```

use super::contour::{ContourDirection, ContourOptions};
use super::estimator::{CycleFront, Estimate, PoseEstimator};
use super::fault::Fault;
use super::{Controller, Diagnostics, Measurement, StepOutput};
use crate::error::{Error, Result};
use crate::kinematics::{ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::scalar::{impl_cast, Real};
use crate::trajectory::TrajectorySample;
use nalgebra::Vector3;

/// What a force law ramps to when it stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ForceStopTarget {
    /// The forces that hold the platform against gravity at the fault pose.
    Gravity,
    /// Zero force (drives off).
    Zero,
}

/// How a law stops after a fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafeStop<T: Real = f64> {
    /// Ramp time of force laws and withdraw time of hybrid laws, s (≥ 0; 0: at once).
    pub ramp_time: T,
    /// Where force laws ramp to.
    pub force_target: ForceStopTarget,
    /// How far hybrid laws withdraw along the contact normal, pose units (m for z).
    pub withdraw_distance: T,
}

impl<T: Real> Default for SafeStop<T> {
    /// 0.2 s ramp to the gravity-holding forces; withdraw 2 mm.
    fn default() -> Self {
        Self {
            ramp_time: T::of(0.2),
            force_target: ForceStopTarget::Gravity,
            withdraw_distance: T::of(2e-3),
        }
    }
}

impl<T: Real> SafeStop<T> {
    /// Whether the settings are admissible.
    pub fn is_valid(&self) -> bool {
        self.ramp_time.is_finite()
            && self.ramp_time >= T::zero()
            && self.withdraw_distance.is_finite()
            && self.withdraw_distance >= T::zero()
    }

    /// Ramp fraction in `[0, 1]` after `since` s.
    pub fn fraction(&self, since: T) -> T {
        if self.ramp_time > T::zero() {
            (since / self.ramp_time).clamp(T::zero(), T::one())
        } else {
            T::one()
        }
    }
}

impl_cast!(SafeStop {
    ramp_time: scalar,
    force_target: copy,
    withdraw_distance: scalar,
});

/// What every law shares: period, final clamp, estimator and stop settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoConfig<T: Real = f64> {
    /// Control period T, s.
    pub dt: T,
    /// Final clamp of every command component (m of leg displacement for the
    /// position laws, N for the force laws).
    pub max_command: T,
    /// Forward-kinematics settings of the estimator (servo default: cap 8).
    pub forward: ForwardOptions<T>,
    /// Contour-error thresholds.
    pub contour: ContourOptions<T>,
    /// Safe stop after a fault.
    pub safe_stop: SafeStop<T>,
    /// Back-calculation gain in `[0, 1]`: the fraction of the clamp excess
    /// removed from the law's integrators per cycle (1: integrators held
    /// exactly at the limit; 0: no anti-windup).
    pub anti_windup: T,
}

impl<T: Real> ServoConfig<T> {
    /// Period `dt`, limit `max_command`, servo FK, default contour
    /// thresholds and safe stop, full back-calculation.
    pub fn new(dt: T, max_command: T) -> Self {
        Self {
            dt,
            max_command,
            forward: ForwardOptions::servo(),
            contour: ContourOptions::default(),
            safe_stop: SafeStop::default(),
            anti_windup: T::one(),
        }
    }

    /// Errors naming the first inadmissible setting.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > T::zero()) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        if self.max_command.is_nan() || self.max_command <= T::zero() {
            return Err(Error::InvalidParameter {
                name: "max_command",
            });
        }
        if !self.contour.is_valid() {
            return Err(Error::InvalidParameter {
                name: "contour thresholds",
            });
        }
        if !self.safe_stop.is_valid() {
            return Err(Error::InvalidParameter { name: "safe_stop" });
        }
        if !(T::zero()..=T::one()).contains(&self.anti_windup) {
            return Err(Error::InvalidParameter {
                name: "anti_windup",
            });
        }
        if self.forward.max_iterations == 0 {
            return Err(Error::InvalidParameter {
                name: "fk_max_iterations",
            });
        }
        Ok(())
    }
}

impl_cast!(ServoConfig {
    dt: scalar,
    max_command: scalar,
    forward: cast,
    contour: cast,
    safe_stop: cast,
    anti_windup: scalar,
});

/// One cycle as a law sees it.
#[derive(Clone, Copy, Debug)]
pub struct LawInput<'a, K, T: Real = f64> {
    /// The controller's kinematic model.
    pub model: &'a K,
    /// The machine.
    pub machine: &'a Machine<T>,
    /// The reference at this instant.
    pub reference: &'a TrajectorySample<T>,
    /// The measurement.
    pub measurement: &'a Measurement<T>,
    /// The shared front half: estimate, checked `IK(q_d)`, errors.
    pub front: &'a CycleFront<T>,
    /// Control period, s.
    pub dt: T,
    /// Time since reset, s (cycles × T).
    pub time: T,
    /// The contour-error settings of the cycle.
    pub contour: &'a ContourOptions<T>,
}

/// A law's command before the final clamp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawCommand<T: Real = f64> {
    /// The command.
    pub command: Vector3<T>,
    /// Whether one of the law's own limits acted this cycle.
    pub saturated: bool,
}

/// A safe-stop cycle as a law sees it.
#[derive(Clone, Copy, Debug)]
pub struct StopInput<'a, K, T: Real = f64> {
    /// The controller's kinematic model.
    pub model: &'a K,
    /// The machine.
    pub machine: &'a Machine<T>,
    /// This cycle's estimate, when the measurement could be used.
    pub estimate: Option<&'a Estimate<T>>,
    /// This cycle's measurement.
    pub measurement: &'a Measurement<T>,
    /// Time since the fault, s.
    pub since_fault: T,
    /// The last command before the fault.
    pub fault_command: Vector3<T>,
    /// Pose estimate at the fault.
    pub hold_pose: Pose<T>,
    /// Measured lengths at the fault (the last good ones).
    pub hold_lengths: LegLengths<T>,
    /// Control period, s.
    pub dt: T,
    /// The stop settings.
    pub stop: &'a SafeStop<T>,
}

/// A control law: computes its command from one cycle's estimate. The
/// estimator, fault latch, clamp and stop sequencing live in [`Servo`].
pub trait Law<T: Real = f64> {
    /// Name used by the Python API and logs ("ccpm", "fc_ccs", …).
    fn name(&self) -> &'static str;
    /// Errors: inadmissible gains or settings.
    fn validate(&self) -> Result<()>;
    /// Clear the law's state for a run starting at rest at `start`.
    fn reset<K: KinematicModel<T>>(
        &mut self,
        model: &K,
        machine: &Machine<T>,
        start: &Pose<T>,
        start_lengths: &LegLengths<T>,
    );
    /// The command held if the very first cycle faults (force laws: gravity).
    fn initial_command(&self, _machine: &Machine<T>, _start: &Pose<T>) -> Vector3<T> {
        Vector3::zeros()
    }
    /// This cycle's command (before the final clamp); may write diagnostics.
    fn command<K: KinematicModel<T>>(
        &mut self,
        input: &LawInput<'_, K, T>,
        diagnostics: &mut Diagnostics<T>,
    ) -> core::result::Result<LawCommand<T>, Fault>;
    /// Back-calculation: remove `gain · excess` (command units, `u − sat(u)`)
    /// from the integrators that produced it; `pose` is this cycle's estimate
    /// (laws whose map back goes through the dynamics evaluate it there, so
    /// nothing is cached on the common, unsaturated path).
    fn unwind(&mut self, machine: &Machine<T>, pose: &Pose<T>, excess: &Vector3<T>, gain: T);
    /// Called once when a fault is latched, before the first stop cycle.
    fn enter_safe_stop(&mut self) {}
    /// The safe-stop command of one cycle after a fault.
    fn safe_stop<K: KinematicModel<T>>(&mut self, input: &StopInput<'_, K, T>) -> Vector3<T>;
}

/// A controller: a [`Law`] inside the shared skeleton, with the kinematic
/// model it believes in.
#[derive(Clone, Copy, Debug)]
pub struct Servo<L, K, T: Real = f64> {
    /// The law (configuration and state).
    pub law: L,
    /// The kinematic model.
    pub model: K,
    /// Shared settings.
    pub config: ServoConfig<T>,
    estimator: PoseEstimator<T>,
    fault: Option<Fault>,
    /// The last good command; after a fault, the command the stop starts from.
    last_command: Vector3<T>,
    hold_pose: Pose<T>,
    hold_lengths: LegLengths<T>,
    stop_cycles: u64,
}

impl<T: Real, L: Law<T>, K: KinematicModel<T>> Servo<L, K, T> {
    /// A controller in its initial state. Errors: invalid law or settings.
    pub fn from_parts(model: K, law: L, config: ServoConfig<T>) -> Result<Self> {
        config.validate()?;
        law.validate()?;
        let z = Vector3::zeros();
        Ok(Self {
            law,
            model,
            config,
            estimator: PoseEstimator::new(Pose::default(), LegLengths::default()),
            fault: None,
            last_command: z,
            hold_pose: Pose::default(),
            hold_lengths: LegLengths::default(),
            stop_cycles: 0,
        })
    }

    /// Latch `fault` and return this cycle's output (the first stop cycle,
    /// without feedback: the measurement may be what failed).
    #[cold]
    fn trip(&mut self, machine: &Machine<T>, fault: Fault, diag: Diagnostics<T>) -> StepOutput<T> {
        self.fault = Some(fault);
        self.hold_pose = self.estimator.pose;
        self.hold_lengths = self.estimator.lengths;
        self.stop_cycles = 0;
        self.law.enter_safe_stop();
        let measurement = Measurement::lengths(self.hold_lengths);
        self.stop_output(machine, None, &measurement, fault, diag)
    }

    fn stop_output(
        &mut self,
        machine: &Machine<T>,
        estimate: Option<&Estimate<T>>,
        measurement: &Measurement<T>,
        fault: Fault,
        diagnostics: Diagnostics<T>,
    ) -> StepOutput<T> {
        let cfg = self.config;
        let input = StopInput {
            model: &self.model,
            machine,
            estimate,
            measurement,
            since_fault: T::of_count(self.stop_cycles) * cfg.dt,
            fault_command: self.last_command,
            hold_pose: self.hold_pose,
            hold_lengths: self.hold_lengths,
            dt: cfg.dt,
            stop: &cfg.safe_stop,
        };
        let mut u = self.law.safe_stop(&input);
        if !u.iter().all(|x| x.is_finite()) {
            u = self.last_command;
        }
        // `last_command` stays the command at the fault: the stop's start.
        let (u, saturated) = self.clamp(machine, u);
        StepOutput {
            command: u,
            fault: Some(fault),
            saturated,
            diagnostics,
        }
    }

    /// The final clamp and back-calculation.
    fn clamp(&mut self, machine: &Machine<T>, u: Vector3<T>) -> (Vector3<T>, bool) {
        let limit = self.config.max_command;
        let clamped = u.map(|x| x.clamp(-limit, limit));
        let excess = u - clamped;
        let saturated = excess != Vector3::zeros();
        if saturated && self.config.anti_windup > T::zero() {
            let pose = self.estimator.pose;
            self.law
                .unwind(machine, &pose, &excess, self.config.anti_windup);
        }
        (clamped, saturated)
    }

    /// One cycle after a fault: the safe stop, with feedback when the
    /// measurement is usable.
    #[cold]
    fn stop_cycle(
        &mut self,
        machine: &Machine<T>,
        measurement: &Measurement<T>,
        fault: Fault,
    ) -> StepOutput<T> {
        let cfg = self.config;
        self.stop_cycles += 1;
        let previous = self.estimator.pose;
        let estimate = self
            .estimator
            .update(
                &self.model,
                machine,
                &measurement.lengths,
                &cfg.forward,
                cfg.dt,
            )
            .ok();
        let mut diag = Diagnostics::empty(estimate.map(|e| e.pose).unwrap_or(previous));
        if let Some(e) = &estimate {
            diag.pose_rate = e.pose_rate;
            diag.fk_iterations = e.iterations;
        }
        diag.lengths_target = self.hold_lengths;
        self.stop_output(machine, estimate.as_ref(), measurement, fault, diag)
    }

    /// Cycles whose measurement was estimated since reset.
    pub fn cycles(&self) -> u64 {
        self.estimator.cycles
    }
}

impl<T: Real, L: Law<T>, K: KinematicModel<T>> Controller<T> for Servo<L, K, T> {
    fn reset(&mut self, machine: &Machine<T>, start: &Pose<T>, start_readings: &LegLengths<T>) {
        let start_lengths = &machine.length_of_reading(start_readings);
        self.estimator = PoseEstimator::new(*start, *start_lengths);
        self.law.reset(&self.model, machine, start, start_lengths);
        self.fault = None;
        self.last_command = self.law.initial_command(machine, start);
        self.hold_pose = *start;
        self.hold_lengths = *start_lengths;
        self.stop_cycles = 0;
    }

    fn fault(&self) -> Option<Fault> {
        self.fault
    }

    fn period(&self) -> f64 {
        self.config.dt.to_f64()
    }

    fn step(
        &mut self,
        machine: &Machine<T>,
        reference: &TrajectorySample<T>,
        measurement: &Measurement<T>,
    ) -> StepOutput<T> {
        self.cycle(machine, reference, None, measurement)
    }

    fn step_on_path(
        &mut self,
        machine: &Machine<T>,
        path: &dyn crate::trajectory::Trajectory,
        t: f64,
        measurement: &Measurement<T>,
    ) -> StepOutput<T> {
        let reference = path.sample(t).cast();
        self.cycle(machine, &reference, Some((path, t)), measurement)
    }
}

impl<T: Real, L: Law<T>, K: KinematicModel<T>> Servo<L, K, T> {
    /// One cycle; with the path when the caller has it.
    fn cycle(
        &mut self,
        machine: &Machine<T>,
        reference: &TrajectorySample<T>,
        path: Option<(&dyn crate::trajectory::Trajectory, f64)>,
        measurement: &Measurement<T>,
    ) -> StepOutput<T> {
        // Readings become lengths here, once ([`Machine::leg_offset`]).
        let measurement = &Measurement {
            lengths: machine.length_of_reading(&measurement.lengths),
            ..*measurement
        };
        let dt = self.config.dt;
        if let Some(fault) = self.fault {
            return self.stop_cycle(machine, measurement, fault);
        }
        // Built in place and returned: the diagnostics are never copied.
        let mut out = StepOutput {
            command: Vector3::zeros(),
            fault: None,
            saturated: false,
            diagnostics: Diagnostics::empty(self.estimator.pose),
        };
        // Cycles are counted by the estimator: this is cycle `cycles` (from 0).
        let time = T::of_count(self.estimator.cycles) * dt;
        let mut front = match self.estimator.front(
            &self.model,
            machine,
            reference,
            &measurement.lengths,
            &self.config.forward,
            &self.config.contour,
            dt,
            &mut out.diagnostics,
        ) {
            Ok(f) => f,
            Err(fault) => return self.trip(machine, fault, out.diagnostics),
        };
        if let (Some((path, t)), ContourDirection::Geometric) =
            (path, self.config.contour.direction)
        {
            if let Err(fault) = self.geometric_contour(
                machine,
                path,
                t,
                measurement,
                &mut front,
                &mut out.diagnostics,
            ) {
                return self.trip(machine, fault, out.diagnostics);
            }
        }
        let input = LawInput {
            model: &self.model,
            machine,
            reference,
            measurement,
            front: &front,
            dt,
            time,
            contour: &self.config.contour,
        };
        let law = match self.law.command(&input, &mut out.diagnostics) {
            Ok(o) => o,
            Err(fault) => return self.trip(machine, fault, out.diagnostics),
        };
        if !law.command.iter().all(|x| x.is_finite()) {
            let fault = Fault {
                cause: super::FaultCause::Command,
                error: Error::NonFinite { input: "command" },
            };
            return self.trip(machine, fault, out.diagnostics);
        }
        let (u, clamped) = self.clamp(machine, law.command);
        self.last_command = u;
        out.command = u;
        out.saturated = clamped || law.saturated;
        out
    }
    /// Replace the thesis's estimate by the geometric contour error: the
    /// vector from the estimated pose to the nearest path point, V̄ the path's
    /// tangent there (normalized; zero where the path stands still).
    fn geometric_contour(
        &self,
        machine: &Machine<T>,
        path: &dyn crate::trajectory::Trajectory,
        t: f64,
        measurement: &Measurement<T>,
        front: &mut CycleFront<T>,
        diag: &mut Diagnostics<T>,
    ) -> core::result::Result<(), Fault> {
        let pose = front.estimate.pose;
        // The path is the caller's, in f64: the search runs there.
        let d = crate::trajectory::path_distance(path, t, &pose.cast());
        let contour = Vector3::new(d.error_z, d.error_ab.x, d.error_ab.y).map(T::of);
        if !contour.iter().all(|x| x.is_finite()) {
            return Ok(());
        }
        let tangent = path.sample(d.time_ab).qd.map(T::of);
        let ab = Vector3::new(tangent.y, tangent.z, T::zero());
        let min = &self.config.contour;
        let e = &mut front.error;
        e.contour = contour;
        e.orientation_direction = if ab.norm() > min.min_speed_orientation {
            ab.normalize()
        } else {
            Vector3::zeros()
        };
        e.path_direction = if tangent.x.abs() > min.min_speed_path {
            Vector3::new(T::zero(), T::zero(), T::one().copysign(tangent.x))
        } else {
            Vector3::zeros()
        };
        e.orientation_direction_defined = e.orientation_direction != Vector3::zeros();
        e.path_direction_defined = e.path_direction != Vector3::zeros();
        front.leg_contour_error = super::contour::leg_contour_error(
            &self.model,
            machine,
            &pose,
            &contour,
            &measurement.lengths,
        )
        .map_err(|error| Fault {
            cause: super::FaultCause::Command,
            error,
        })?;
        diag.error = front.error;
        diag.leg_contour_error = front.leg_contour_error;
        Ok(())
    }
}
