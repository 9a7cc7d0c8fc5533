//! The measurement half of every control cycle, shared by all laws: check
//! the measured lengths, forward kinematics warm-started from the last pose,
//! pose rate by backward difference. A failure comes back as the [`Fault`]
//! the controller must enter.

use super::fault::{Fault, FaultCause};
use crate::kinematics::{check_lengths, ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use nalgebra::Vector3;

/// Pose estimate carried from cycle to cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseEstimator {
    /// Last pose (the next warm start).
    pub pose: Pose,
    /// Last leg lengths.
    pub lengths: LegLengths,
    /// Cycles since reset.
    pub cycles: u64,
}

/// One cycle's estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Pose from forward kinematics.
    pub pose: Pose,
    /// Pose rate by backward difference (zero in the first cycle).
    pub pose_rate: Pose,
    /// Leg rates by backward difference, m/s.
    pub length_rate: LegLengths,
    /// Forward-kinematics iterations.
    pub iterations: u32,
}

impl PoseEstimator {
    /// At rest at `pose` with `lengths`.
    pub fn new(pose: Pose, lengths: LegLengths) -> Self {
        Self {
            pose,
            lengths,
            cycles: 0,
        }
    }

    /// Check `measured`, solve forward kinematics, difference for rates.
    /// The estimator only advances on success.
    pub fn update<K: KinematicModel + ?Sized>(
        &mut self,
        model: &K,
        machine: &Machine,
        measured: &LegLengths,
        options: &ForwardOptions,
        dt: f64,
    ) -> Result<Estimate, Fault> {
        check_lengths(machine, measured).map_err(|error| Fault {
            cause: FaultCause::Measurement,
            error,
        })?;
        let fk = model
            .forward(machine, measured, &self.pose, options)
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
        self.cycles += 1;
        Ok(Estimate {
            pose: fk.pose,
            pose_rate,
            length_rate,
            iterations: fk.iterations,
        })
    }
}
