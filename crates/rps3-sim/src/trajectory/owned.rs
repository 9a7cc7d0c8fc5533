//! Trajectories that own their data (`std`): the thesis's, samples and
//! waypoints behind one `Send + Clone` type, validated once when built and
//! sampled through the borrowing views of [`super::samples`] and
//! [`super::waypoints`] without re-validation.
//!
//! A trajectory that owns its data, from waypoints at a feed per coordinate:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::Pose;
//! use rps3_sim::trajectory::{OwnedTrajectory, Trajectory};
//! let points = vec![Pose::new(0.27, 0.0, 0.0), Pose::new(0.28, 0.0, 0.0)];
//! let t = OwnedTrajectory::waypoints(points, Vector3::new(0.01, 0.1, 0.1))?;
//! assert!(t.duration() >= 1.0); // 10 mm at 10 mm/s
//! assert!((t.sample(t.duration()).q.z() - 0.28).abs() < 1e-12);
//! assert!(t.thesis().is_none());
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{
    RateBounds, SampledTrajectory, ThesisTrajectory, Trajectory, TrajectorySample,
    WaypointTrajectory,
};
use nalgebra::Vector3;
use rps3_core::error::Result;
use rps3_core::kinematics::Pose;
use std::vec::Vec;

/// A trajectory owning its samples or waypoints.
#[derive(Clone, Debug, PartialEq)]
pub enum OwnedTrajectory {
    /// One of the thesis's trajectories.
    Thesis(ThesisTrajectory),
    /// Samples `(t, q, q̇, q̈)` (see [`SampledTrajectory`]).
    Samples {
        /// Times, s, strictly increasing.
        t: Vec<f64>,
        /// Poses.
        q: Vec<Pose>,
        /// Rates.
        qd: Vec<Vector3<f64>>,
        /// Accelerations.
        qdd: Vec<Vector3<f64>>,
    },
    /// Straight lines between waypoints at a feed (see [`WaypointTrajectory`]).
    Waypoints {
        /// The waypoints.
        points: Vec<Pose>,
        /// Feed per coordinate (m/s, rad/s, rad/s).
        feed: Vector3<f64>,
        /// Total time, s.
        duration: f64,
    },
}

impl OwnedTrajectory {
    /// Owned samples; the same errors as [`SampledTrajectory::new`].
    pub fn samples(
        t: Vec<f64>,
        q: Vec<Pose>,
        qd: Vec<Vector3<f64>>,
        qdd: Vec<Vector3<f64>>,
    ) -> Result<Self> {
        SampledTrajectory::new(&t, &q, &qd, &qdd)?;
        Ok(Self::Samples { t, q, qd, qdd })
    }

    /// Owned waypoints; the same errors as [`WaypointTrajectory::new`].
    pub fn waypoints(points: Vec<Pose>, feed: Vector3<f64>) -> Result<Self> {
        let duration = WaypointTrajectory::new(&points, feed)?.total_time();
        Ok(Self::Waypoints {
            points,
            feed,
            duration,
        })
    }

    /// The thesis trajectory this is, if it is one.
    pub fn thesis(&self) -> Option<ThesisTrajectory> {
        match self {
            Self::Thesis(t) => Some(*t),
            _ => None,
        }
    }
}

impl From<ThesisTrajectory> for OwnedTrajectory {
    fn from(t: ThesisTrajectory) -> Self {
        Self::Thesis(t)
    }
}

impl Trajectory for OwnedTrajectory {
    fn duration(&self) -> f64 {
        match self {
            Self::Thesis(t) => t.duration(),
            Self::Samples { t, q, qd, qdd } => {
                SampledTrajectory::from_validated(t, q, qd, qdd).duration()
            }
            Self::Waypoints { duration, .. } => *duration,
        }
    }

    fn sample(&self, time: f64) -> TrajectorySample {
        match self {
            Self::Thesis(t) => t.sample(time),
            Self::Samples { t, q, qd, qdd } => {
                SampledTrajectory::from_validated(t, q, qd, qdd).sample(time)
            }
            Self::Waypoints {
                points,
                feed,
                duration,
            } => WaypointTrajectory::from_validated(points, *feed, *duration).sample(time),
        }
    }

    fn rate_bounds(&self, t0: f64, t1: f64) -> RateBounds {
        match self {
            Self::Thesis(t) => t.rate_bounds(t0, t1),
            Self::Samples { t, q, qd, qdd } => {
                SampledTrajectory::from_validated(t, q, qd, qdd).rate_bounds(t0, t1)
            }
            Self::Waypoints {
                points,
                feed,
                duration,
            } => WaypointTrajectory::from_validated(points, *feed, *duration).rate_bounds(t0, t1),
        }
    }
}
