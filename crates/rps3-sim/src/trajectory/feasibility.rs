//! Feasibility of a whole trajectory against the stroke and TOW limits: the
//! first violation, with its time and the leg or coordinate at fault.
//!
//! Checking a trajectory samples it every `dt` up to and including its end:
//!
//! ```
//! use rps3_sim::trajectory::{check_steps, ThesisTrajectory};
//! assert_eq!(check_steps(&ThesisTrajectory::Trajectory2, 0.01)?, 701);
//! assert!(check_steps(&ThesisTrajectory::Trajectory2, 0.0).is_err());
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::Trajectory;
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::{checked_lengths, KinematicModel};
use rps3_core::machine::Machine;

/// The first limit violation found along a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// Time of the first violating sample, s.
    pub time: f64,
    /// What is violated: [`Error::StrokeLimit`] (names the leg),
    /// [`Error::WorkspaceLimit`] (names the coordinate) or [`Error::NonFinite`].
    pub error: Error,
}

/// Sample `trajectory` every `dt` seconds (and at its end) and return the
/// first violation, or `None` if every sample is inside the limits.
/// Errors: non-positive or non-finite `dt`.
pub fn first_violation<T: Trajectory + ?Sized, K: KinematicModel + ?Sized>(
    trajectory: &T,
    model: &K,
    machine: &Machine,
    dt: f64,
) -> Result<Option<Violation>> {
    let steps = check_steps(trajectory, dt)?;
    first_violation_between(trajectory, model, machine, dt, 0, steps)
}

/// How many sample steps [`first_violation`] takes at period `dt`: samples
/// are `k·dt` for `k` in `0..check_steps` (the last clamped to the duration).
/// Errors: a non-positive `dt`, or one so small that the count overflows.
pub fn check_steps<T: Trajectory + ?Sized>(trajectory: &T, dt: f64) -> Result<u64> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidParameter { name: "dt" });
    }
    let steps = libm::ceil(trajectory.duration() / dt) + 1.0;
    if steps.is_nan() || steps >= u64::MAX as f64 {
        return Err(Error::InvalidParameter {
            name: "dt (too small for the duration)",
        });
    }
    Ok(steps as u64)
}

/// [`first_violation`] over sample steps `from..to` only: a caller that must
/// stay interruptible scans a long trajectory in pieces.
pub fn first_violation_between<T: Trajectory + ?Sized, K: KinematicModel + ?Sized>(
    trajectory: &T,
    model: &K,
    machine: &Machine,
    dt: f64,
    from: u64,
    to: u64,
) -> Result<Option<Violation>> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidParameter { name: "dt" });
    }
    let duration = trajectory.duration();
    for k in from..to {
        let time = (k as f64 * dt).min(duration);
        let q = trajectory.sample(time).q;
        if let Err(error) = checked_lengths(model, machine, &q) {
            return Ok(Some(Violation { time, error }));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::ThesisTrajectory;
    use rps3_core::kinematics::ThesisModel;

    #[test]
    fn trajectory3_leaves_the_stroke_at_the_start_and_others_do_not() {
        let m = Machine::thesis();
        let v = first_violation(&ThesisTrajectory::Trajectory3, &ThesisModel, &m, 1e-3)
            .unwrap()
            .unwrap();
        assert!(v.time < 0.5, "{v:?}");
        assert!(
            matches!(
                v.error,
                Error::StrokeLimit {
                    bound: rps3_core::Bound::Min,
                    ..
                }
            ),
            "{v:?}"
        );
        for t in [
            ThesisTrajectory::Trajectory2,
            ThesisTrajectory::Trajectory4,
            ThesisTrajectory::Corner,
            ThesisTrajectory::Spiral,
            ThesisTrajectory::Validation,
        ] {
            assert_eq!(
                first_violation(&t, &ThesisModel, &m, 1e-3).unwrap(),
                None,
                "{t:?}"
            );
        }
        assert!(first_violation(&ThesisTrajectory::Trajectory2, &ThesisModel, &m, 0.0).is_err());
    }
}
