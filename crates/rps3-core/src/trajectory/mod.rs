//! Reference trajectories in pose space `q = (z, α, β)` with analytic
//! velocity and acceleration (SI; t in s): what a servo follows.
//!
//! * [`Trajectory`]: the interface a controller samples each cycle.
//! * [`thesis`]: the ten trajectories of the thesis (§2.2, §2.6, §3.4, §4.2–4.4).
//! * [`distance`]: the true contour error, the distance from a pose to the path.
//!
//! User trajectories (samples, waypoints, planned G-code moves) and the
//! feasibility checks live in the simulation crate, `rps3-sim`.
//!
//! Every trajectory is sampled on `[0, duration]`; a time outside is clamped.

pub mod distance;
pub mod thesis;

pub use distance::{path_distance, PathDistance};
pub use thesis::ThesisTrajectory;

use crate::kinematics::Pose;
use crate::scalar::Real;
use nalgebra::Vector3;

/// Desired pose, velocity and acceleration at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample<T: Real = f64> {
    /// Pose `(z, α, β)`, m and rad.
    pub q: Pose<T>,
    /// Rate `(ż, α̇, β̇)`, m/s and rad/s.
    pub qd: Vector3<T>,
    /// Acceleration `(z̈, α̈, β̈)`, m/s² and rad/s².
    pub qdd: Vector3<T>,
}

impl<T: Real> TrajectorySample<T> {
    /// The same sample in another scalar (what an f32 controller is handed).
    pub fn cast<U: Real>(&self) -> TrajectorySample<U> {
        TrajectorySample {
            q: self.q.cast(),
            qd: crate::scalar::cast_vector(&self.qd),
            qdd: crate::scalar::cast_vector(&self.qdd),
        }
    }
}

/// A reference trajectory.
pub trait Trajectory {
    /// Length in time, s (positive).
    fn duration(&self) -> f64;
    /// Sample at time `t` (clamped to `[0, duration]`).
    fn sample(&self, t: f64) -> TrajectorySample;
}

impl<T: Trajectory + ?Sized> Trajectory for &T {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        (**self).sample(t)
    }
}

/// `t` clamped to `[0, duration]`; NaN maps to 0: how every [`Trajectory`]
/// treats a time outside its span.
pub fn clamp_time(t: f64, duration: f64) -> f64 {
    if t.is_nan() || t <= 0.0 {
        0.0
    } else if t >= duration {
        duration
    } else {
        t
    }
}
