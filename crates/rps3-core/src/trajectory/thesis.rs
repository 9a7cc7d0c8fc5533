//! The thesis's trajectories, with the analytic derivatives it gives.
//!
//! | variant | z (m) | α, β (rad) | duration |
//! |---|---|---|---|
//! | `WorkspaceSample` (§2.2) | 0.260 + 0.005t | 0.05t, 0.02t | 5 s |
//! | `Trajectory1` | 0.250 + 0.001t² | 0, 0 | 7 s |
//! | `Trajectory2` (circle) | 0.270 | 0.2 cos(2πt/7), 0.2 sin(2πt/7) | 7 s |
//! | `Trajectory3` | 0.260 + 0.005t | as trajectory 2 | 7 s |
//! | `Trajectory4` (spiral) | 0.260 + 0.003t | (π/180)t cos t, (π/180)t sin t | 7 s |
//! | `FastCircle` (§4.2) | 0.270 | 0.2 cos(2πt/3), 0.2 sin(2πt/3) | 3 s |
//! | `Line` (§4.2) | 0.255 + 0.0005t² | 0, 0 | 7 s |
//! | `Spiral` (§4.4) | 0.270 | 0.03t cos(πt/2), 0.03t sin(πt/2) | 7 s |
//! | `Corner` (§3.4) | 0.270 | (−0.2, 0) → (0, 0.2) → (0.2, 0), 3.5 s per segment | 7 s |
//! | `Validation` (§4.4) | as trajectory 2 | as trajectory 2 | 14 s |
//!
//! The sharp corner's exact figure (Fig. 3.17) is not recoverable from the
//! text; the row above is this project's definition (constant velocity per
//! segment, the velocity jumps at the corner). Trajectory 3 starts outside the
//! stroke (see `rps3_sim::trajectory::feasibility`).

use super::{clamp_time, Trajectory, TrajectorySample};
use core::f64::consts::PI;
use nalgebra::Vector3;

/// One of the thesis's ten trajectories.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ThesisTrajectory {
    /// §2.2 workspace sample, 5 s.
    WorkspaceSample,
    /// Trajectory 1: vertical parabola, 7 s.
    Trajectory1,
    /// Trajectory 2: tilt circle of 0.2 rad, 7 s.
    Trajectory2,
    /// Trajectory 3: rising tilt circle, 7 s (infeasible near t = 0).
    Trajectory3,
    /// Trajectory 4: rising tilt spiral, 7 s.
    Trajectory4,
    /// §4.2 fast circle, 3 s.
    FastCircle,
    /// §4.2 straight line in z, 7 s.
    Line,
    /// §4.4 spiral, 7 s.
    Spiral,
    /// §3.4 sharp corner, 7 s.
    Corner,
    /// §4.4 validation: trajectory 2 twice, 14 s.
    Validation,
}

impl ThesisTrajectory {
    /// All ten, in the order of SPEC's table.
    pub const ALL: [ThesisTrajectory; 10] = [
        Self::WorkspaceSample,
        Self::Trajectory1,
        Self::Trajectory2,
        Self::Trajectory3,
        Self::Trajectory4,
        Self::FastCircle,
        Self::Line,
        Self::Spiral,
        Self::Corner,
        Self::Validation,
    ];
}

/// Circle `(r cos ωt, r sin ωt)` with derivatives, as (α, β) triples.
fn circle(r: f64, w: f64, t: f64) -> [(f64, f64); 3] {
    let (s, c) = libm::sincos(w * t);
    [
        (r * c, r * s),
        (-r * w * s, r * w * c),
        (-r * w * w * c, -r * w * w * s),
    ]
}

/// Spiral `(k t cos ωt, k t sin ωt)` with derivatives.
fn spiral(k: f64, w: f64, t: f64) -> [(f64, f64); 3] {
    let (s, c) = libm::sincos(w * t);
    [
        (k * t * c, k * t * s),
        (k * (c - w * t * s), k * (s + w * t * c)),
        (
            k * (-2.0 * w * s - w * w * t * c),
            k * (2.0 * w * c - w * w * t * s),
        ),
    ]
}

fn assemble(z: [f64; 3], ab: [(f64, f64); 3]) -> TrajectorySample {
    TrajectorySample {
        q: crate::kinematics::Pose::new(z[0], ab[0].0, ab[0].1),
        qd: Vector3::new(z[1], ab[1].0, ab[1].1),
        qdd: Vector3::new(z[2], ab[2].0, ab[2].1),
    }
}

impl Trajectory for ThesisTrajectory {
    fn duration(&self) -> f64 {
        match self {
            Self::WorkspaceSample => 5.0,
            Self::FastCircle => 3.0,
            Self::Validation => 14.0,
            _ => 7.0,
        }
    }

    fn sample(&self, t: f64) -> TrajectorySample {
        let t = clamp_time(t, self.duration());
        let still = [(0.0, 0.0); 3];
        match self {
            Self::WorkspaceSample => assemble(
                [0.260 + 0.005 * t, 0.005, 0.0],
                [(0.05 * t, 0.02 * t), (0.05, 0.02), (0.0, 0.0)],
            ),
            Self::Trajectory1 => assemble([0.250 + 0.001 * t * t, 0.002 * t, 0.002], still),
            Self::Trajectory2 | Self::Validation => {
                assemble([0.270, 0.0, 0.0], circle(0.2, 2.0 * PI / 7.0, t))
            }
            Self::Trajectory3 => assemble(
                [0.260 + 0.005 * t, 0.005, 0.0],
                circle(0.2, 2.0 * PI / 7.0, t),
            ),
            Self::Trajectory4 => {
                assemble([0.260 + 0.003 * t, 0.003, 0.0], spiral(PI / 180.0, 1.0, t))
            }
            Self::FastCircle => assemble([0.270, 0.0, 0.0], circle(0.2, 2.0 * PI / 3.0, t)),
            Self::Line => assemble([0.255 + 0.0005 * t * t, 0.001 * t, 0.001], still),
            Self::Spiral => assemble([0.270, 0.0, 0.0], spiral(0.03, PI / 2.0, t)),
            Self::Corner => {
                let v = 0.2 / 3.5;
                let ab = if t < 3.5 {
                    [(-0.2 + v * t, v * t), (v, v), (0.0, 0.0)]
                } else {
                    let s = t - 3.5;
                    [(v * s, 0.2 - v * s), (v, -v), (0.0, 0.0)]
                };
                assemble([0.270, 0.0, 0.0], ab)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Velocities and accelerations are the derivatives of the poses.
    #[test]
    fn derivatives_are_consistent() {
        let h = 1e-6;
        for traj in ThesisTrajectory::ALL {
            let mut t = 0.013;
            while t < traj.duration() - 0.01 {
                if (t - 3.5).abs() < 0.01 && traj == ThesisTrajectory::Corner {
                    t += 0.1;
                    continue;
                }
                let (a, b, c) = (traj.sample(t - h), traj.sample(t), traj.sample(t + h));
                assert!(
                    ((c.q - a.q) / (2.0 * h) - b.qd).amax() < 1e-7,
                    "{traj:?} at {t}"
                );
                assert!(
                    ((c.qd - a.qd) / (2.0 * h) - b.qdd).amax() < 1e-6,
                    "{traj:?} at {t}"
                );
                t += 0.1;
            }
        }
    }
}
