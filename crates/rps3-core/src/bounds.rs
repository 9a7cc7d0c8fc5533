//! Scale bounds: the magnitudes beyond which this machine's physics means
//! nothing, and the checks that refuse such inputs up front.
//!
//! The servo-cycle functions only check finiteness (a controller never sees
//! a 1 km leg); the API boundaries — the Python bindings, the description
//! file, a scenario — check scale too, so that every answer is either finite
//! and meaningful or an [`Error::OutOfScale`] naming the input. The bounds are
//! generous (a machine tool is metres, not kilometres) and chosen so that
//! products the models form — `m·v²`, `I·ω²`, `F·l` — stay far inside `f64`.
//!
//! A pose a machine tool can have passes; one a kilometre up is refused, by name:
//!
//! ```
//! use rps3_core::{bounds, kinematics::Pose, Error, Machine};
//! bounds::pose(&Pose::new(0.27, 0.1, -0.05), "pose")?;
//! let far = bounds::pose(&Pose::new(2e3, 0.0, 0.0), "pose");
//! assert!(matches!(far, Err(Error::OutOfScale { input: "pose", .. })));
//! Machine::thesis().validate()?;
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::{LegLengths, Pose};
use crate::machine::Machine;
use nalgebra::Vector3;

/// Largest length, position or z, m.
pub const MAX_LENGTH: f64 = 1e3;
/// Largest angle α, β (or a joint angle), rad. Beyond ±π/2 the 3RPS has no
/// pose; the bound only keeps trigonometry exact.
pub const MAX_ANGLE: f64 = 1e3;
/// Largest linear (m/s) or angular (rad/s) rate.
pub const MAX_RATE: f64 = 1e3;
/// Largest linear (m/s²) or angular (rad/s²) acceleration.
pub const MAX_ACCELERATION: f64 = 1e6;
/// Largest force (N) or moment (N·m).
pub const MAX_FORCE: f64 = 1e9;
/// Largest mass, kg.
pub const MAX_MASS: f64 = 1e6;
/// Largest inertia, kg·m².
pub const MAX_INERTIA: f64 = 1e6;
/// Largest gravity magnitude, m/s².
pub const MAX_GRAVITY: f64 = 1e3;
/// Largest trajectory duration, s (about 11.6 days).
pub const MAX_DURATION: f64 = 1e6;
/// Smallest admissible joint spacing, m: a millimetre, far below any
/// machine's. Each joint triangle's sides are at least this, and its area at
/// least this squared (three joints on a line leave the platform undetermined).
pub const MIN_LENGTH: f64 = 1e-3;
/// How far a revolute axis's norm may be from 1 (they are directions; a
/// file's 16 printed digits keep a unit vector within ~1e-15 of it).
pub const AXIS_NORM_TOLERANCE: f64 = 1e-9;
/// Smallest admissible mass, kg (a gram).
pub const MIN_MASS: f64 = 1e-3;
/// Smallest admissible moment of inertia, kg·m² (a gram at a millimetre
/// is 1e-9; the thesis's links have ~1e-4).
pub const MIN_INERTIA: f64 = 1e-9;

/// `Err(OutOfScale)` unless every entry is finite and `|x| ≤ bound`.
pub fn within<'a>(
    v: impl IntoIterator<Item = &'a f64> + Clone,
    bound: f64,
    input: &'static str,
) -> Result<()> {
    ensure_finite(v.clone(), input)?;
    if v.into_iter().all(|x| x.abs() <= bound) {
        Ok(())
    } else {
        Err(Error::OutOfScale { input, bound })
    }
}

/// A pose: |z| ≤ [`MAX_LENGTH`], |α|, |β| ≤ [`MAX_ANGLE`].
pub fn pose(q: &Pose, input: &'static str) -> Result<()> {
    within(&[q.z()], MAX_LENGTH, input)?;
    within(&[q.alpha(), q.beta()], MAX_ANGLE, input)
}

/// Leg lengths (or any lengths, positions): |x| ≤ [`MAX_LENGTH`].
pub fn lengths(l: &LegLengths, input: &'static str) -> Result<()> {
    within(l.to_vector().as_slice(), MAX_LENGTH, input)
}

/// Rates (pose or leg), each ≤ [`MAX_RATE`].
pub fn rate(v: &Vector3<f64>, input: &'static str) -> Result<()> {
    within(v.iter(), MAX_RATE, input)
}

/// Accelerations (pose or leg), each ≤ [`MAX_ACCELERATION`].
pub fn acceleration(v: &Vector3<f64>, input: &'static str) -> Result<()> {
    within(v.iter(), MAX_ACCELERATION, input)
}

/// Forces or moments, each ≤ [`MAX_FORCE`].
pub fn force(v: &Vector3<f64>, input: &'static str) -> Result<()> {
    within(v.iter(), MAX_FORCE, input)
}

/// `Err(NonFinite)` naming `input` unless every entry of a result is finite:
/// the last line of defence behind the scale bounds.
pub fn finite_result<'a>(v: impl IntoIterator<Item = &'a f64>, input: &'static str) -> Result<()> {
    ensure_finite(v, input)
}

impl Machine {
    /// Errors naming the first parameter that is non-finite, out of scale
    /// (see [`crate::bounds`]) or inadmissible: joint positions within
    /// [`MAX_LENGTH`], each joint triangle a triangle (sides at least
    /// [`MIN_LENGTH`], area at least its square), stroke at least
    /// [`MIN_LENGTH`], every range `min < max`, tilt ranges inside ±π/2,
    /// masses at least [`MIN_MASS`] and inertias at least [`MIN_INERTIA`]
    /// (platform inertia symmetric positive definite), centre-of-mass
    /// distances non-negative, gravity at most [`MAX_GRAVITY`], motion limits
    /// positive and in scale.
    pub fn validate(&self) -> Result<()> {
        for (joints, name) in [
            (&self.base_joint, "base joints"),
            (&self.platform_joint, "platform joints"),
        ] {
            for j in joints.iter() {
                within(j.iter(), MAX_LENGTH, name)?;
            }
            let [a, b, c] = joints;
            let sides = [(b - a).norm(), (c - b).norm(), (a - c).norm()];
            let area2 = (b - a).cross(&(c - a)).norm();
            if sides.iter().any(|s| *s < MIN_LENGTH) || area2 < MIN_LENGTH * MIN_LENGTH {
                return Err(Error::InvalidParameter { name });
            }
        }
        let l = &self.limits;
        let ranges = [
            (l.stroke, MAX_LENGTH, "stroke"),
            (l.z, MAX_LENGTH, "z range"),
            (l.alpha, core::f64::consts::FRAC_PI_2, "alpha range"),
            (l.beta, core::f64::consts::FRAC_PI_2, "beta range"),
        ];
        for (r, bound, name) in ranges {
            within(&[r.min, r.max], bound, name)?;
            if r.min >= r.max {
                return Err(Error::InvalidParameter { name });
            }
        }
        if l.stroke.min < MIN_LENGTH {
            return Err(Error::InvalidParameter { name: "stroke" });
        }
        let m = &self.mass;
        let at_least = |x: f64, min: f64, max: f64, name: &'static str| -> Result<()> {
            within(&[x], max, name)?;
            if x >= min {
                Ok(())
            } else {
                Err(Error::InvalidParameter { name })
            }
        };
        at_least(m.platform_mass, MIN_MASS, MAX_MASS, "platform mass")?;
        at_least(m.upper_mass, MIN_MASS, MAX_MASS, "upper mass")?;
        at_least(m.lower_mass, MIN_MASS, MAX_MASS, "lower mass")?;
        at_least(m.upper_inertia, MIN_INERTIA, MAX_INERTIA, "upper inertia")?;
        at_least(m.lower_inertia, MIN_INERTIA, MAX_INERTIA, "lower inertia")?;
        within(m.platform_inertia.iter(), MAX_INERTIA, "platform inertia")?;
        let i = m.platform_inertia;
        if (i - i.transpose()).amax() > 0.0 || i.symmetric_eigenvalues().min() < MIN_INERTIA {
            return Err(Error::InvalidParameter {
                name: "platform inertia",
            });
        }
        for (x, name) in [(m.lower_com, "lower com"), (m.upper_com, "upper com")] {
            within(&[x], MAX_LENGTH, name)?;
            if x < 0.0 {
                return Err(Error::InvalidParameter { name });
            }
        }
        within(self.gravity.iter(), MAX_GRAVITY, "gravity")?;
        for u in &self.revolute_axis {
            within(u.iter(), 2.0, "revolute axes")?;
            if libm::fabs(u.norm() - 1.0) > AXIS_NORM_TOLERANCE {
                return Err(Error::InvalidParameter {
                    name: "revolute axes",
                });
            }
        }
        within(&self.leg_offset, l.stroke.min, "leg offsets")?;
        let mo = &self.motion;
        let positive =
            |x: f64, bound: f64, name: &'static str| at_least(x, f64::MIN_POSITIVE, bound, name);
        positive(mo.leg_speed, MAX_RATE, "leg speed")?;
        positive(mo.z_speed, MAX_RATE, "z speed")?;
        positive(mo.tilt_speed, MAX_RATE, "tilt speed")?;
        positive(mo.leg_acceleration, MAX_ACCELERATION, "leg acceleration")?;
        positive(mo.z_acceleration, MAX_ACCELERATION, "z acceleration")?;
        positive(mo.tilt_acceleration, MAX_ACCELERATION, "tilt acceleration")?;
        positive(mo.leg_jerk, MAX_ACCELERATION * 1e3, "leg jerk")?;
        positive(mo.z_jerk, MAX_ACCELERATION * 1e3, "z jerk")?;
        positive(mo.tilt_jerk, MAX_ACCELERATION * 1e3, "tilt jerk")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_machine_is_valid() {
        assert_eq!(Machine::thesis().validate(), Ok(()));
    }

    #[test]
    fn out_of_scale_parameters_are_named() {
        let mut m = Machine::thesis();
        m.base_joint[0].x = 1e300;
        assert_eq!(
            m.validate(),
            Err(Error::OutOfScale {
                input: "base joints",
                bound: MAX_LENGTH
            })
        );
        let mut m = Machine::thesis();
        m.mass.upper_mass = -1.0;
        assert_eq!(
            m.validate(),
            Err(Error::InvalidParameter { name: "upper mass" })
        );
        let mut m = Machine::thesis();
        m.limits.alpha.max = 2.0;
        assert!(matches!(
            m.validate(),
            Err(Error::OutOfScale {
                input: "alpha range",
                ..
            })
        ));
    }

    #[test]
    fn degenerate_machines_are_refused_with_the_field_named() {
        let refused = |edit: &dyn Fn(&mut Machine), name: &'static str| {
            let mut m = Machine::thesis();
            edit(&mut m);
            assert_eq!(
                m.validate(),
                Err(Error::InvalidParameter { name }),
                "{name}"
            );
        };
        // A point platform, coincident base joints, joints on a line.
        refused(
            &|m| m.platform_joint = [Vector3::zeros(); 3],
            "platform joints",
        );
        refused(&|m| m.base_joint[1] = m.base_joint[0], "base joints");
        refused(
            &|m| {
                m.base_joint = [
                    Vector3::new(-0.1, 0.0, 0.0),
                    Vector3::new(0.0, 0.0, 0.0),
                    Vector3::new(0.1, 0.0, 0.0),
                ]
            },
            "base joints",
        );
        // A platform of a microgram, links of no inertia, a zero stroke.
        refused(&|m| m.mass.platform_mass = 1e-9, "platform mass");
        refused(&|m| m.mass.upper_inertia = 1e-15, "upper inertia");
        refused(&|m| m.limits.stroke.min = 0.0, "stroke");
        // The smallest admissible values pass.
        let mut m = Machine::thesis();
        m.mass.lower_mass = MIN_MASS;
        m.mass.lower_inertia = MIN_INERTIA;
        assert_eq!(m.validate(), Ok(()));
    }

    #[test]
    fn pose_bounds() {
        assert!(pose(&Pose::new(0.27, 0.1, 0.0), "q").is_ok());
        assert_eq!(
            pose(&Pose::new(1e200, 0.0, 0.0), "q"),
            Err(Error::OutOfScale {
                input: "q",
                bound: MAX_LENGTH
            })
        );
        assert_eq!(
            pose(&Pose::new(f64::NAN, 0.0, 0.0), "q"),
            Err(Error::NonFinite { input: "q" })
        );
    }
}
