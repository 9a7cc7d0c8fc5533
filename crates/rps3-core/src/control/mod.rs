//! Discrete control laws (thesis §2.7, §3.1–3.4, §4.2–4.4).
//!
//! * [`pid`]: incremental PID (4.2) with limits and anti-windup.
//! * [`contour`]: contour error (3.1)–(3.13) and leg contour error (3.14).
//! * [`position`]: the position controllers — open loop, uncoupled PID
//!   (Fig. 4.16), cross-coupled control CCS (Fig. 3.3) and cross-coupled
//!   precompensation CCPM (Fig. 3.4, (3.15)–(3.24)).
//! * [`force`]: computed-torque force control (3.44)–(3.45) with CCS and CCPM
//!   (Fig. 3.23, 3.24).
//! * [`hybrid`]: hybrid position/force control (3.46)–(3.58), with CCS (Fig. 3.32).
//! * [`servo`]: the skeleton every law runs in ([`Servo`] over a [`Law`]):
//!   estimator, fault latch, final clamp with anti-windup, safe stop.
//! * [`estimator`]: the measurement half of every cycle (checks, FK, rates).
//! * [`joint_fed`]: a law run from joint (leg-length) commands, with its machine.
//! * [`drive`]: how a position law's command reaches a leg drive
//!   (displacement, position or velocity).
//! * [`fault`]: the fault state every controller reports.
//!
//! A controller is a small `Copy` struct: configuration plus state. Its
//! [`Controller::step`] is a fixed-size, allocation-free function of the
//! reference and the measured leg lengths that always returns a finite,
//! bounded command.
//!
//! A PID position controller, one cycle: reset at the start pose, then a measurement 1 µm short on every leg asks the legs to extend.
//!
//! ```
//! use rps3_core::control::{Controller, ContourGains, Measurement, PidGains, PositionConfig, PositionController, PositionLaw, ServoConfig};
//! use rps3_core::kinematics::{leg_lengths, LegLengths, ThesisModel};
//! use rps3_core::trajectory::{ThesisTrajectory, Trajectory};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let pid = PidGains::new(80.0, 0.0, 0.0);
//! let gains = ContourGains { position: pid, contour: pid, precompensation_p: 0.0, precompensation_i: 0.0 };
//! let config = PositionConfig::new(PositionLaw::Uncoupled, gains, ServoConfig::new(1e-3, 1.0));
//! let mut ctrl = PositionController::new(ThesisModel, config)?;
//! let reference = ThesisTrajectory::Trajectory2.sample(0.0);
//! let start = leg_lengths(&m, &reference.q);
//! ctrl.reset(&m, &reference.q, &start);
//! let short = LegLengths::from_vector(start.to_vector().add_scalar(-1e-6));
//! let out = ctrl.step(&m, &reference, &Measurement { lengths: short, contact_force: None });
//! assert!(out.fault.is_none() && out.command.iter().all(|&u| u > 0.0));
//! # Ok::<(), rps3_core::Error>(())
//! ```

pub mod contour;
pub mod drive;
pub mod estimator;
pub mod fault;
pub mod force;
pub mod hybrid;
pub mod joint_fed;
pub mod pid;
pub mod position;
pub mod servo;

pub use contour::{
    contour_error, leg_contour_error, ContourDirection, ContourError, ContourOptions,
};
pub use drive::{DriveMode, DriveOutput, DriveSettings};
pub use estimator::reference_lengths;
pub use fault::{Fault, FaultCause};
pub use force::{ComputedTorqueController, ForceConfig, ForceGains, ForceLaw};
pub use hybrid::{ForceProfile, HybridConfig, HybridController, HybridGains};
pub use joint_fed::JointFed;
pub use pid::{IncrementalPid, PidGains};
pub use position::{
    ContourGains, PositionConfig, PositionController, PositionLaw, Precompensation,
};
pub use servo::{ForceStopTarget, Law, SafeStop, Servo, ServoConfig};

use crate::kinematics::{LegLengths, Pose};
use crate::machine::Machine;
use crate::scalar::{impl_cast, Real};
use crate::trajectory::TrajectorySample;
use nalgebra::Vector3;

/// What a controller reports besides its command, for logging and metrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics<T: Real = f64> {
    /// Pose estimated from the measurement by forward kinematics.
    pub pose: Pose<T>,
    /// Its rate, by backward difference, m/s and rad/s.
    pub pose_rate: Vector3<T>,
    /// Tracking and contour error.
    pub error: ContourError<T>,
    /// Leg lengths of the desired pose, `IK(q_d)`, m.
    pub lengths_reference: LegLengths<T>,
    /// The leg reference the position loop follows (CCPM: precompensated `L_f`), m.
    pub lengths_target: LegLengths<T>,
    /// Leg position error `IK(q_d) − L`, m.
    pub leg_position_error: Vector3<T>,
    /// Leg contour error (3.14), m.
    pub leg_contour_error: Vector3<T>,
    /// Forward-kinematics iterations this cycle.
    pub fk_iterations: u32,
    /// Desired contact force (hybrid laws), pose coordinates.
    pub contact_force_desired: Vector3<T>,
}

impl<T: Real> Diagnostics<T> {
    /// Diagnostics of a cycle that could not be evaluated (all zero but the pose).
    pub fn empty(pose: Pose<T>) -> Self {
        let z = Vector3::zeros();
        Self {
            pose,
            pose_rate: z,
            error: ContourError {
                tracking: z,
                contour: z,
                path_direction_defined: false,
                orientation_direction_defined: false,
                path_direction: z,
                orientation_direction: z,
            },
            lengths_reference: LegLengths::default(),
            lengths_target: LegLengths::default(),
            leg_position_error: z,
            leg_contour_error: z,
            fk_iterations: 0,
            contact_force_desired: z,
        }
    }
}

impl_cast!(Diagnostics {
    pose: cast,
    pose_rate: vector,
    error: cast,
    lengths_reference: cast,
    lengths_target: cast,
    leg_position_error: vector,
    leg_contour_error: vector,
    fk_iterations: copy,
    contact_force_desired: vector,
});

/// Result of one control cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutput<T: Real = f64> {
    /// Command to the three legs, a physical drive command: position laws a
    /// leg displacement from the lengths at reset, m; force and hybrid laws
    /// a leg force, N. Always finite and within the configured limit.
    pub command: Vector3<T>,
    /// Set when the controller is in its fault state.
    pub fault: Option<Fault>,
    /// Whether the command was limited this cycle (force saturation for force laws).
    pub saturated: bool,
    /// Values computed on the way.
    pub diagnostics: Diagnostics<T>,
}

impl_cast!(StepOutput {
    command: vector,
    fault: copy,
    saturated: copy,
    diagnostics: cast,
});

/// What the controller is given each cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<T: Real = f64> {
    /// Leg readings, m: what the drives measure, the leg lengths less
    /// [`Machine::leg_offset`] (the lengths themselves while the offsets
    /// are zero, the design's).
    pub lengths: LegLengths<T>,
    /// Measured contact force on the environment, generalized in pose
    /// coordinates (N for z, N·m for α, β), where a force sensor exists.
    pub contact_force: Option<Vector3<T>>,
}

impl<T: Real> Measurement<T> {
    /// Leg lengths only.
    pub const fn lengths(lengths: LegLengths<T>) -> Self {
        Self {
            lengths,
            contact_force: None,
        }
    }

    /// The same measurement in another scalar (what an f32 controller reads).
    pub fn cast<U: Real>(&self) -> Measurement<U> {
        Measurement {
            lengths: self.lengths.cast(),
            contact_force: self.contact_force.as_ref().map(crate::scalar::cast_vector),
        }
    }
}

/// A discrete controller of the machine.
pub trait Controller<T: Real = f64> {
    /// Prepare for a run that starts at rest at pose `start` with leg
    /// readings `start_readings` (as [`Measurement::lengths`]); clears any fault.
    fn reset(&mut self, machine: &Machine<T>, start: &Pose<T>, start_readings: &LegLengths<T>);
    /// One cycle: reference at this instant and the measurement.
    fn step(
        &mut self,
        machine: &Machine<T>,
        reference: &TrajectorySample<T>,
        measurement: &Measurement<T>,
    ) -> StepOutput<T>;
    /// One cycle with the whole path at hand, `t` the reference time: what
    /// a controller that measures its contour error geometrically needs
    /// ([`ContourDirection::Geometric`]). Default: [`Controller::step`] on the
    /// sample at `t`.
    fn step_on_path(
        &mut self,
        machine: &Machine<T>,
        path: &dyn crate::trajectory::Trajectory,
        t: f64,
        measurement: &Measurement<T>,
    ) -> StepOutput<T> {
        self.step(machine, &path.sample(t).cast(), measurement)
    }
    /// The current fault, if any.
    fn fault(&self) -> Option<Fault>;
    /// The control period the controller was built for, s. A simulator or
    /// scenario with another period refuses it. (f64 in every scalar: it
    /// is configuration, compared against the simulator's.)
    fn period(&self) -> f64;
}
