//! User trajectories from samples `(t, q, q̇, q̈)`: cubic Hermite
//! interpolation of the pose from `q` and `q̇` (so the velocity is its exact
//! derivative and continuous), linear interpolation of the acceleration.
//!
//! The samples are borrowed, so building one allocates nothing.
//!
//! A trajectory from samples, interpolated between them:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::Pose;
//! use rps3_sim::trajectory::{SampledTrajectory, Trajectory};
//! let t = [0.0, 1.0];
//! let q = [Pose::new(0.27, 0.0, 0.0), Pose::new(0.28, 0.0, 0.0)];
//! let qd = [Vector3::new(0.01, 0.0, 0.0); 2];
//! let qdd = [Vector3::zeros(); 2];
//! let s = SampledTrajectory::new(&t, &q, &qd, &qdd)?;
//! assert_eq!(s.duration(), 1.0);
//! assert!((s.sample(0.5).q.z() - 0.275).abs() < 1e-12);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{clamp_time, RateBounds, Trajectory, TrajectorySample};
use nalgebra::Vector3;
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::Pose;

/// A trajectory interpolating borrowed samples.
#[derive(Clone, Copy, Debug)]
pub struct SampledTrajectory<'a> {
    t: &'a [f64],
    q: &'a [Pose],
    qd: &'a [Vector3<f64>],
    qdd: &'a [Vector3<f64>],
}

impl<'a> SampledTrajectory<'a> {
    /// Validate and wrap samples. Times start anywhere but are shifted so the
    /// trajectory starts at t = 0. Errors: fewer than two samples, slices of
    /// different lengths, non-finite values, times not strictly increasing.
    pub fn new(
        t: &'a [f64],
        q: &'a [Pose],
        qd: &'a [Vector3<f64>],
        qdd: &'a [Vector3<f64>],
    ) -> Result<Self> {
        if t.len() < 2 {
            return Err(Error::TooFewSamples {
                input: "samples",
                len: t.len(),
                needed: 2,
            });
        }
        if q.len() != t.len() || qd.len() != t.len() || qdd.len() != t.len() {
            return Err(Error::InvalidParameter {
                name: "samples: t, q, qd, qdd must have the same length",
            });
        }
        if !t.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinite {
                input: "sample times",
            });
        }
        for p in q {
            rps3_core::bounds::pose(p, "sample poses")?;
        }
        for v in qd {
            rps3_core::bounds::rate(v, "sample velocities")?;
        }
        for a in qdd {
            rps3_core::bounds::acceleration(a, "sample accelerations")?;
        }
        if let Some(index) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
            return Err(Error::NonMonotonic {
                input: "sample times",
                index,
            });
        }
        let span = t[t.len() - 1] - t[0];
        if span.is_nan() || span > rps3_core::bounds::MAX_DURATION {
            return Err(Error::OutOfScale {
                input: "sample times (duration)",
                bound: rps3_core::bounds::MAX_DURATION,
            });
        }
        Ok(Self { t, q, qd, qdd })
    }

    /// Wrap samples already validated by [`SampledTrajectory::new`].
    #[cfg(feature = "std")]
    pub(crate) const fn from_validated(
        t: &'a [f64],
        q: &'a [Pose],
        qd: &'a [Vector3<f64>],
        qdd: &'a [Vector3<f64>],
    ) -> Self {
        Self { t, q, qd, qdd }
    }
}

impl Trajectory for SampledTrajectory<'_> {
    fn duration(&self) -> f64 {
        self.t[self.t.len() - 1] - self.t[0]
    }

    fn sample(&self, t: f64) -> TrajectorySample {
        let t = clamp_time(t, self.duration()) + self.t[0];
        // Last segment start not after t (binary search on sorted times).
        let k = match self.t.binary_search_by(|x| x.total_cmp(&t)) {
            Ok(i) => i.min(self.t.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.t.len() - 2),
        };
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let d00 = (6.0 * s2 - 6.0 * s) / h;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d01 = (-6.0 * s2 + 6.0 * s) / h;
        let d11 = 3.0 * s2 - 2.0 * s;
        let (q0, q1) = (self.q[k].to_vector(), self.q[k + 1].to_vector());
        let (v0, v1) = (self.qd[k], self.qd[k + 1]);
        TrajectorySample {
            q: Pose::from_vector(q0 * h00 + v0 * (h10 * h) + q1 * h01 + v1 * (h11 * h)),
            qd: q0 * d00 + v0 * d10 + q1 * d01 + v1 * d11,
            qdd: self.qdd[k] * (1.0 - s) + self.qdd[k + 1] * s,
        }
    }

    /// Per segment, from the cubic's Bézier form: the velocity is a
    /// quadratic Bézier with control points `v₀`, `3Δq/h − v₀ − v₁`, `v₁`
    /// (inside their hull), the true second derivative linear (largest at an
    /// end) — not the interpolated `qdd`. The velocity is continuous.
    fn rate_bounds(&self, t0: f64, t1: f64) -> RateBounds {
        let d = self.duration();
        let (a, b) = (
            clamp_time(t0.min(t1), d) + self.t[0],
            clamp_time(t0.max(t1), d) + self.t[0],
        );
        let first = match self.t.binary_search_by(|x| x.total_cmp(&a)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        }
        .min(self.t.len() - 2);
        let mut out = RateBounds::STILL;
        for k in first..self.t.len() - 1 {
            if self.t[k] > b {
                break;
            }
            let h = self.t[k + 1] - self.t[k];
            let dq = self.q[k + 1].to_vector() - self.q[k].to_vector();
            let (v0, v1) = (self.qd[k], self.qd[k + 1]);
            let mid = dq * (3.0 / h) - v0 - v1;
            let a0 = dq * (6.0 / (h * h)) - (v0 * 4.0 + v1 * 2.0) / h;
            let a1 = dq * (-6.0 / (h * h)) + (v0 * 2.0 + v1 * 4.0) / h;
            let ab = |v: &Vector3<f64>| libm::hypot(v.y, v.z);
            out = out.max(RateBounds {
                speed_ab: ab(&v0).max(ab(&mid)).max(ab(&v1)),
                accel_ab: ab(&a0).max(ab(&a1)),
                speed_z: v0.x.abs().max(mid.x.abs()).max(v1.x.abs()),
                accel_z: a0.x.abs().max(a1.x.abs()),
                kink: None,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn reproduces_samples_and_cubic_motion() {
        // q = c t³ is reproduced exactly by cubic Hermite.
        let c = Vector3::new(0.001, 0.01, -0.02);
        let t: [f64; 5] = [0.0, 0.3, 1.0, 1.1, 2.0];
        let q: [Pose; 5] = t.map(|x| Pose::from_vector(c * x * x * x));
        let qd: [Vector3<f64>; 5] = t.map(|x| c * 3.0 * x * x);
        let qdd: [Vector3<f64>; 5] = t.map(|x| c * 6.0 * x);
        let traj = SampledTrajectory::new(&t, &q, &qd, &qdd).unwrap();
        assert_eq!(traj.duration(), 2.0);
        for x in [0.0, 0.1, 0.3, 0.77, 1.05, 1.9, 2.0] {
            let s = traj.sample(x);
            assert!((s.q.to_vector() - c * x * x * x).amax() < 1e-15);
            assert!((s.qd - c * 3.0 * x * x).amax() < 1e-14);
        }
    }

    #[test]
    fn rejects_bad_samples() {
        let z = [Vector3::zeros(); 3];
        let p = [Pose::default(); 3];
        assert!(matches!(
            SampledTrajectory::new(&[0.0], &p[..1], &z[..1], &z[..1]),
            Err(Error::TooFewSamples { .. })
        ));
        assert!(matches!(
            SampledTrajectory::new(&[0.0, 1.0, 1.0], &p, &z, &z),
            Err(Error::NonMonotonic { index: 2, .. })
        ));
        assert!(matches!(
            SampledTrajectory::new(&[0.0, f64::NAN, 1.0], &p, &z, &z),
            Err(Error::NonFinite { .. })
        ));
        let mut bad = p;
        bad[1] = Pose::new(f64::INFINITY, 0.0, 0.0);
        assert!(matches!(
            SampledTrajectory::new(&[0.0, 0.5, 1.0], &bad, &z, &z),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            SampledTrajectory::new(&[0.0, 0.5, 1.0], &p[..2], &z, &z),
            Err(Error::InvalidParameter { .. })
        ));
    }
}
