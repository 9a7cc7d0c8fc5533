//! Straight lines between waypoints in pose space at a feed rate.
//!
//! The feed rate is a per-coordinate speed limit `(ż, α̇, β̇)` (m/s, rad/s,
//! rad/s), the form the thesis gives its corner trajectory's feed
//! (`v = (0, 0.1, 0.1)`). Each segment takes the time its slowest coordinate
//! needs, `max_k |Δq_k| / feed_k`, and is run at constant velocity (the
//! velocity jumps at a waypoint, as at a sharp corner).
//!
//! Straight moves between waypoints, each coordinate at most at its feed:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::Pose;
//! use rps3_sim::trajectory::{Trajectory, WaypointTrajectory};
//! let points = [Pose::new(0.27, 0.0, 0.0), Pose::new(0.27, 0.1, 0.0), Pose::new(0.28, 0.1, 0.0)];
//! let t = WaypointTrajectory::new(&points, Vector3::new(0.01, 0.1, 0.1))?;
//! assert!(t.total_time() >= 2.0);
//! for k in 0..=100 {
//!     let s = t.sample(t.duration() * f64::from(k) / 100.0);
//!     assert!(s.qd.x.abs() <= 0.01 + 1e-12 && s.qd.y.abs() <= 0.1 + 1e-12);
//! }
//! assert!(WaypointTrajectory::new(&points[..1], Vector3::new(0.01, 0.1, 0.1)).is_err());
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{clamp_time, RateBounds, Trajectory, TrajectorySample};
use nalgebra::Vector3;
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::Pose;

/// A piecewise-linear trajectory through borrowed waypoints.
#[derive(Clone, Copy, Debug)]
pub struct WaypointTrajectory<'a> {
    points: &'a [Pose],
    feed: Vector3<f64>,
    duration: f64,
}

impl<'a> WaypointTrajectory<'a> {
    /// Validate and wrap. Errors: fewer than two waypoints, non-finite values,
    /// a feed component that is not positive and finite, a path of zero length.
    pub fn new(points: &'a [Pose], feed: Vector3<f64>) -> Result<Self> {
        if points.len() < 2 {
            return Err(Error::TooFewSamples {
                input: "waypoints",
                len: points.len(),
                needed: 2,
            });
        }
        for p in points {
            rps3_core::bounds::pose(p, "waypoints")?;
        }
        if !feed.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(Error::InvalidParameter {
                name: "feed rate (each component must be positive)",
            });
        }
        let mut duration = 0.0;
        for w in points.windows(2) {
            duration += segment_time(&w[0], &w[1], &feed);
        }
        if duration <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "waypoints (path has zero length)",
            });
        }
        // A feed tiny enough to make the duration overflow (or run for weeks)
        // describes no machining: refuse it rather than plan forever.
        if duration.is_nan() || duration > rps3_core::bounds::MAX_DURATION {
            return Err(Error::OutOfScale {
                input: "waypoint duration (distance / feed)",
                bound: rps3_core::bounds::MAX_DURATION,
            });
        }
        Ok(Self {
            points,
            feed,
            duration,
        })
    }

    /// Its duration, s.
    pub fn total_time(&self) -> f64 {
        self.duration
    }

    /// Wrap waypoints already validated by [`WaypointTrajectory::new`].
    #[cfg(feature = "std")]
    pub(crate) const fn from_validated(
        points: &'a [Pose],
        feed: Vector3<f64>,
        duration: f64,
    ) -> Self {
        Self {
            points,
            feed,
            duration,
        }
    }
}

fn segment_time(a: &Pose, b: &Pose, feed: &Vector3<f64>) -> f64 {
    (b - a).abs().component_div(feed).max()
}

impl Trajectory for WaypointTrajectory<'_> {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn sample(&self, t: f64) -> TrajectorySample {
        let mut t = clamp_time(t, self.duration);
        let last = self.points.len() - 2;
        for (k, w) in self.points.windows(2).enumerate() {
            let dt = segment_time(&w[0], &w[1], &self.feed);
            if t <= dt || k == last {
                let (qd, s) = if dt > 0.0 {
                    ((w[1] - w[0]) / dt, t.min(dt))
                } else {
                    (Vector3::zeros(), 0.0)
                };
                return TrajectorySample {
                    q: w[0] + qd * s,
                    qd,
                    qdd: Vector3::zeros(),
                };
            }
            t -= dt;
        }
        // Unreachable for a validated path (at least one segment); hold the end.
        TrajectorySample {
            q: self.points[self.points.len() - 1],
            qd: Vector3::zeros(),
            qdd: Vector3::zeros(),
        }
    }

    /// Each segment's constant speed; the velocity jumps at a waypoint.
    fn rate_bounds(&self, t0: f64, t1: f64) -> RateBounds {
        let (a, b) = (
            clamp_time(t0.min(t1), self.duration),
            clamp_time(t0.max(t1), self.duration),
        );
        let mut out = RateBounds::STILL;
        let mut start = 0.0;
        for w in self.points.windows(2) {
            let dt = segment_time(&w[0], &w[1], &self.feed);
            let end = start + dt;
            if end >= a && dt > 0.0 {
                let dq = (w[1] - w[0]) / dt;
                out = out.max(RateBounds {
                    speed_ab: libm::hypot(dq.y, dq.z),
                    accel_ab: 0.0,
                    speed_z: dq.x.abs(),
                    accel_z: 0.0,
                    kink: None,
                });
            }
            if end > a && end < b && out.kink.is_none() {
                out.kink = Some(end);
            }
            if end >= b {
                break;
            }
            start = end;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_from_waypoints_matches_feed() {
        let p = [
            Pose::new(0.27, -0.2, 0.0),
            Pose::new(0.27, 0.0, 0.2),
            Pose::new(0.27, 0.2, 0.0),
        ];
        let feed = Vector3::new(0.01, 0.1, 0.1);
        let w = WaypointTrajectory::new(&p, feed).unwrap();
        assert!((w.duration() - 4.0).abs() < 1e-12);
        let s = w.sample(1.0);
        assert!((s.q - Pose::new(0.27, -0.1, 0.1)).amax() < 1e-12);
        assert!((s.qd - Vector3::new(0.0, 0.1, 0.1)).amax() < 1e-12);
        let e = w.sample(10.0);
        assert!((e.q - p[2]).amax() < 1e-12);
        assert!(WaypointTrajectory::new(&p[..1], feed).is_err());
        assert!(WaypointTrajectory::new(&p, Vector3::new(0.0, 0.1, 0.1)).is_err());
        assert!(WaypointTrajectory::new(&[p[0], p[0]], feed).is_err());
    }
}
