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
//!
//! Every thesis trajectory by name, with its duration:
//!
//! ```
//! use rps3_core::trajectory::{ThesisTrajectory, Trajectory};
//! for t in ThesisTrajectory::ALL {
//!     assert!(t.duration() > 0.0 && t.sample(t.duration()).q.z() > 0.0, "{t:?}");
//! }
//! ```

use super::{clamp_time, RateBounds, Trajectory, TrajectorySample};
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

/// `z(t) = z0 + z1·t + z2·t²`.
#[derive(Clone, Copy)]
struct Height {
    z0: f64,
    z1: f64,
    z2: f64,
}

/// The (α, β) curve.
#[derive(Clone, Copy)]
enum Tilt {
    Still,
    /// `v·t` from the origin.
    Line(f64, f64),
    /// `(r cos ωt, r sin ωt)`.
    Circle {
        r: f64,
        w: f64,
    },
    /// `(k t cos ωt, k t sin ωt)`.
    Spiral {
        k: f64,
        w: f64,
    },
    /// (−0.2, 0) → (0, 0.2) → (0.2, 0), 3.5 s per segment.
    Corner,
}

const CORNER_AT: f64 = 3.5;
const CORNER_SPEED: f64 = 0.2 / CORNER_AT;

impl ThesisTrajectory {
    /// The table's row: the one definition both the samples and their rate
    /// bounds come from.
    fn shape(&self) -> (Height, Tilt) {
        let still = |z0| Height {
            z0,
            z1: 0.0,
            z2: 0.0,
        };
        let circle = Tilt::Circle {
            r: 0.2,
            w: 2.0 * PI / 7.0,
        };
        match self {
            Self::WorkspaceSample => (
                Height {
                    z0: 0.260,
                    z1: 0.005,
                    z2: 0.0,
                },
                Tilt::Line(0.05, 0.02),
            ),
            Self::Trajectory1 => (
                Height {
                    z0: 0.250,
                    z1: 0.0,
                    z2: 0.001,
                },
                Tilt::Still,
            ),
            Self::Trajectory2 | Self::Validation => (still(0.270), circle),
            Self::Trajectory3 => (
                Height {
                    z0: 0.260,
                    z1: 0.005,
                    z2: 0.0,
                },
                circle,
            ),
            Self::Trajectory4 => (
                Height {
                    z0: 0.260,
                    z1: 0.003,
                    z2: 0.0,
                },
                Tilt::Spiral {
                    k: PI / 180.0,
                    w: 1.0,
                },
            ),
            Self::FastCircle => (
                still(0.270),
                Tilt::Circle {
                    r: 0.2,
                    w: 2.0 * PI / 3.0,
                },
            ),
            Self::Line => (
                Height {
                    z0: 0.255,
                    z1: 0.0,
                    z2: 0.0005,
                },
                Tilt::Still,
            ),
            Self::Spiral => (
                still(0.270),
                Tilt::Spiral {
                    k: 0.03,
                    w: PI / 2.0,
                },
            ),
            Self::Corner => (still(0.270), Tilt::Corner),
        }
    }
}

impl Height {
    fn at(&self, t: f64) -> [f64; 3] {
        [
            self.z0 + self.z1 * t + self.z2 * t * t,
            self.z1 + (2.0 * self.z2) * t,
            2.0 * self.z2,
        ]
    }
}

impl Tilt {
    /// `(α, β)` and its first two derivatives at `t`.
    fn at(&self, t: f64) -> [(f64, f64); 3] {
        match *self {
            Self::Still => [(0.0, 0.0); 3],
            Self::Line(a, b) => [(a * t, b * t), (a, b), (0.0, 0.0)],
            Self::Circle { r, w } => {
                let (s, c) = libm::sincos(w * t);
                [
                    (r * c, r * s),
                    (-r * w * s, r * w * c),
                    (-r * w * w * c, -r * w * w * s),
                ]
            }
            Self::Spiral { k, w } => {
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
            Self::Corner => {
                let v = CORNER_SPEED;
                if t < CORNER_AT {
                    [(-0.2 + v * t, v * t), (v, v), (0.0, 0.0)]
                } else {
                    let s = t - CORNER_AT;
                    [(v * s, 0.2 - v * s), (v, -v), (0.0, 0.0)]
                }
            }
        }
    }

    /// Bounds of speed and acceleration on `[0, t_max]`, and a kink in
    /// `(t0, t1)`.
    fn bounds(&self, t0: f64, t1: f64) -> (f64, f64, Option<f64>) {
        match *self {
            Self::Still => (0.0, 0.0, None),
            Self::Line(a, b) => (libm::hypot(a, b), 0.0, None),
            Self::Circle { r, w } => (r * w, r * w * w, None),
            // |ṗ| = k√(1 + ω²t²), |p̈| = kω√(4 + ω²t²): increasing in t ≥ 0.
            Self::Spiral { k, w } => (
                k * libm::sqrt(1.0 + w * w * t1 * t1),
                k * w * libm::sqrt(4.0 + w * w * t1 * t1),
                None,
            ),
            Self::Corner => (
                CORNER_SPEED * core::f64::consts::SQRT_2,
                0.0,
                (t0 < CORNER_AT && CORNER_AT < t1).then_some(CORNER_AT),
            ),
        }
    }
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
        let (height, tilt) = self.shape();
        assemble(height.at(t), tilt.at(t))
    }

    fn rate_bounds(&self, t0: f64, t1: f64) -> RateBounds {
        let d = self.duration();
        let (a, b) = (clamp_time(t0.min(t1), d), clamp_time(t0.max(t1), d));
        let (height, tilt) = self.shape();
        let (speed_ab, accel_ab, kink) = tilt.bounds(a, b);
        // t ≥ 0, so |ż| = |z1 + 2 z2 t| is largest at the later end.
        RateBounds {
            speed_ab,
            accel_ab,
            speed_z: libm::fabs(height.z1) + 2.0 * libm::fabs(height.z2) * b,
            accel_z: 2.0 * libm::fabs(height.z2),
            kink,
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
