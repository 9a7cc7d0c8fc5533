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
//!
//! A trajectory is sampled for its pose and its rates, which are the pose's
//! derivatives:
//!
//! ```
//! use rps3_core::trajectory::{ThesisTrajectory, Trajectory};
//! let t = ThesisTrajectory::Trajectory2;
//! assert_eq!(t.duration(), 7.0);
//! let h = 1e-6;
//! let difference = (t.sample(3.5 + h).q - t.sample(3.5 - h).q) / (2.0 * h);
//! assert!((difference - t.sample(3.5).qd).norm() < 1e-8);
//! ```

pub mod distance;
pub mod thesis;

pub use distance::{path_distance, PathCell, PathDistance, PathIndex, PathTrack};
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

    /// Whether the pose, rate and acceleration are all finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        // Each component tested on its own, without short cuts: nine tests
        // of the bits, where a chain of iterators compiled to a loop.
        let all = |v: &Vector3<T>| v.x.is_finite() & v.y.is_finite() & v.z.is_finite();
        all(&self.q.to_vector()) & all(&self.qd) & all(&self.qdd)
    }
}

/// A reference trajectory.
pub trait Trajectory {
    /// Length in time, s (positive).
    fn duration(&self) -> f64;
    /// Sample at time `t` (clamped to `[0, duration]`).
    fn sample(&self, t: f64) -> TrajectorySample;
    /// Bounds of the path's rates over `[t0, t1]` (clamped to the
    /// trajectory), which let the nearest-point search of [`distance`] rule
    /// out parts of the window without sampling them. The default,
    /// [`RateBounds::UNKNOWN`], is always right but makes that search fall
    /// back to a dense scan.
    fn rate_bounds(&self, t0: f64, t1: f64) -> RateBounds {
        let _ = (t0, t1);
        RateBounds::UNKNOWN
    }
}

/// Upper bounds of a trajectory's rates over a time interval, for the path
/// `(α(t), β(t))` and for `z(t)` separately.
///
/// The bounds hold for the curve [`Trajectory::sample`] traces (its `q`), not
/// for its reported `qdd`: where a trajectory's acceleration is an
/// interpolation (samples), the bound is of the true second derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateBounds {
    /// Bound of `|(α̇, β̇)|`, rad/s.
    pub speed_ab: f64,
    /// Bound of `|(α̈, β̈)|` wherever it exists, rad/s².
    pub accel_ab: f64,
    /// Bound of `|ż|`, m/s.
    pub speed_z: f64,
    /// Bound of `|z̈|` wherever it exists, m/s².
    pub accel_z: f64,
    /// A time strictly inside the interval where the velocity may jump (a
    /// sharp corner); the acceleration bounds then hold on either side of it
    /// only, and the search splits the interval there.
    pub kink: Option<f64>,
}

impl RateBounds {
    /// No bounds known.
    pub const UNKNOWN: Self = Self {
        speed_ab: f64::INFINITY,
        accel_ab: f64::INFINITY,
        speed_z: f64::INFINITY,
        accel_z: f64::INFINITY,
        kink: None,
    };
    /// A path standing still.
    pub const STILL: Self = Self {
        speed_ab: 0.0,
        accel_ab: 0.0,
        speed_z: 0.0,
        accel_z: 0.0,
        kink: None,
    };
    /// Whether the (α, β) bounds are finite (a search can use them).
    pub fn known_ab(&self) -> bool {
        self.speed_ab.is_finite() && self.accel_ab.is_finite()
    }
    /// Whether the z bounds are finite.
    pub fn known_z(&self) -> bool {
        self.speed_z.is_finite() && self.accel_z.is_finite()
    }
    /// The larger of two bounds, each field (bounds of two pieces give a
    /// bound of their union; the first kink is kept).
    pub fn max(self, other: Self) -> Self {
        let kink = match (self.kink, other.kink) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        Self {
            speed_ab: self.speed_ab.max(other.speed_ab),
            accel_ab: self.accel_ab.max(other.accel_ab),
            speed_z: self.speed_z.max(other.speed_z),
            accel_z: self.accel_z.max(other.accel_z),
            kink,
        }
    }
}

impl<T: Trajectory + ?Sized> Trajectory for &T {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        (**self).sample(t)
    }
    fn rate_bounds(&self, t0: f64, t1: f64) -> RateBounds {
        (**self).rate_bounds(t0, t1)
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
