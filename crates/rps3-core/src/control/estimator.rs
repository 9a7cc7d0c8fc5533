//! The measurement half of every control cycle, shared by all laws: check
//! the measured lengths, forward kinematics warm-started from the last pose
//! moved on by the last rate (a constant-velocity prediction: its residual
//! is the acceleration's `a·T²`, so Newton-Raphson usually needs one step
//! where the last pose alone needed two), pose rate by backward difference. A failure comes back as the [`Fault`]
//! the controller must enter.
//!
//! The estimator's forward kinematics of the readings, warm-started, and the pose rate by differences:
//!
//! ```
//! use rps3_core::control::estimator::PoseEstimator;
//! use rps3_core::kinematics::{leg_lengths, ForwardOptions, Pose, ThesisModel};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let (q0, q1) = (Pose::new(0.27, 0.0, 0.0), Pose::new(0.27, 1e-4, 0.0));
//! let mut est = PoseEstimator::new(q0, leg_lengths(&m, &q0));
//! let options = ForwardOptions::default();
//! let first = est.update(&ThesisModel, &m, &leg_lengths(&m, &q0), &options, 1e-3).unwrap();
//! assert_eq!(first.pose_rate, nalgebra::Vector3::zeros()); // no difference yet
//! let e = est.update(&ThesisModel, &m, &leg_lengths(&m, &q1), &options, 1e-3).unwrap();
//! assert!((e.pose - q1).norm() < 1e-12);
//! assert!((e.pose_rate.y - 0.1).abs() < 1e-6); // 1e-4 rad in 1 ms
//! ```

use super::contour::{contour_error, leg_contour_error, ContourError, ContourOptions};
use super::fault::{Fault, FaultCause};
use super::Diagnostics;
use crate::error::{Error, Result as CoreResult};
use crate::kinematics::{
    check_lengths, checked_lengths, ForwardOptions, KinematicModel, LegLengths, Pose,
};
use crate::machine::Machine;
use crate::scalar::Real;
use crate::trajectory::TrajectorySample;
use nalgebra::Vector3;

/// Pose estimate carried from cycle to cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseEstimator<T: Real = f64> {
    /// Last pose (the next warm start).
    pub pose: Pose<T>,
    /// Last leg lengths.
    pub lengths: LegLengths<T>,
    /// Last pose rate (backward difference), for the next warm start.
    pub rate: Vector3<T>,
    /// Cycles since reset.
    pub cycles: u64,
}

/// One cycle's estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<T: Real = f64> {
    /// Pose from forward kinematics.
    pub pose: Pose<T>,
    /// Pose rate by backward difference (zero in the first cycle).
    pub pose_rate: Vector3<T>,
    /// Leg rates by backward difference, m/s.
    pub length_rate: Vector3<T>,
    /// Forward-kinematics iterations.
    pub iterations: u32,
}

impl<T: Real> PoseEstimator<T> {
    /// At rest at `pose` with `lengths`.
    pub fn new(pose: Pose<T>, lengths: LegLengths<T>) -> Self {
        Self {
            pose,
            lengths,
            rate: Vector3::zeros(),
            cycles: 0,
        }
    }

    /// Check `measured`, solve forward kinematics, difference for rates.
    /// The estimator only advances on success.
    pub fn update<K: KinematicModel<T> + ?Sized>(
        &mut self,
        model: &K,
        machine: &Machine<T>,
        measured: &LegLengths<T>,
        options: &ForwardOptions<T>,
        dt: T,
    ) -> Result<Estimate<T>, Fault> {
        check_lengths(machine, measured).map_err(|error| Fault {
            cause: FaultCause::Measurement,
            error,
        })?;
        // The stroke was just checked: forward kinematics need not repeat it.
        let options = ForwardOptions {
            check_stroke: false,
            ..*options
        };
        let guess = self.pose + self.rate * dt;
        let fk = model
            .forward(machine, measured, &guess, &options)
            .map_err(|error| Fault {
                cause: FaultCause::ForwardKinematics,
                error,
            })?;
        let (pose_rate, length_rate) = if self.cycles == 0 {
            (Vector3::zeros(), Vector3::zeros())
        } else {
            ((fk.pose - self.pose) / dt, (measured - self.lengths) / dt)
        };
        self.pose = fk.pose;
        self.lengths = *measured;
        self.rate = pose_rate;
        self.cycles += 1;
        Ok(Estimate {
            pose: fk.pose,
            pose_rate,
            length_rate,
            iterations: fk.iterations,
        })
    }
}

/// What every law computes before its own part of the cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleFront<T: Real = f64> {
    /// Pose estimate and rates.
    pub estimate: Estimate<T>,
    /// Checked `IK(q_d)`, m.
    pub reference_lengths: LegLengths<T>,
    /// Tracking and contour error.
    pub error: ContourError<T>,
    /// Leg contour error (3.14), m.
    pub leg_contour_error: Vector3<T>,
}

impl<T: Real> PoseEstimator<T> {
    /// The shared front half of a control cycle: measurement checks, forward
    /// kinematics, the checked reference, tracking and contour error (3.13)
    /// and leg contour error (3.14). `diag` is filled in place as far as the
    /// cycle gets (the caller returns it, so nothing large is copied); a
    /// failure comes back as the fault to enter.
    #[allow(clippy::too_many_arguments)]
    pub fn front<K: KinematicModel<T> + ?Sized>(
        &mut self,
        model: &K,
        machine: &Machine<T>,
        reference: &TrajectorySample<T>,
        measured: &LegLengths<T>,
        forward: &ForwardOptions<T>,
        contour: &ContourOptions<T>,
        dt: T,
        diag: &mut Diagnostics<T>,
    ) -> Result<CycleFront<T>, Fault> {
        let est = self.update(model, machine, measured, forward, dt)?;
        diag.pose = est.pose;
        diag.pose_rate = est.pose_rate;
        diag.fk_iterations = est.iterations;
        let l_ref = reference_lengths(model, machine, reference).map_err(|error| Fault {
            cause: FaultCause::Reference,
            error,
        })?;
        let err = contour_error(
            &reference.q,
            &reference.qd,
            &est.pose,
            &est.pose_rate,
            contour,
        );
        diag.error = err;
        diag.lengths_reference = l_ref;
        diag.lengths_target = l_ref;
        diag.leg_position_error = l_ref - measured;
        let e_rl = leg_contour_error(model, machine, &est.pose, &err.contour, measured).map_err(
            |error| Fault {
                cause: FaultCause::Command,
                error,
            },
        )?;
        diag.leg_contour_error = e_rl;
        Ok(CycleFront {
            estimate: est,
            reference_lengths: l_ref,
            error: err,
            leg_contour_error: e_rl,
        })
    }
}

/// Leg lengths of the reference pose, checked: finite reference (pose, rate
/// and acceleration) inside the stroke and TOW limits. Shared by every law.
pub fn reference_lengths<T: Real, K: KinematicModel<T> + ?Sized>(
    model: &K,
    machine: &Machine<T>,
    reference: &TrajectorySample<T>,
) -> CoreResult<LegLengths<T>> {
    if !reference.is_finite() {
        return Err(Error::NonFinite { input: "reference" });
    }
    checked_lengths(model, machine, &reference.q)
}
