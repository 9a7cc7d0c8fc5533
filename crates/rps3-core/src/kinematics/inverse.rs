//! Inverse kinematics of the thesis model, (2.5)–(2.6):
//! `qᵢ = R·aᵢ`, `Lᵢ = qᵢ + t − bᵢ`, `lᵢ = |Lᵢ|`, `nᵢ = Lᵢ/lᵢ`,
//! with `t = (0, 0, z)` and `R = R_y(β)·R_x(α)`.
//!
//! [`inverse_kinematics`] is the checked form (stroke and TOW limits, typed
//! error naming the leg or coordinate); [`LegGeometry::at`] and
//! [`leg_lengths`] are pure geometry.
//!
//! The thesis's §2.3 pose: its legs, checked against the stroke and TOW:
//!
//! ```
//! use core::f64::consts::PI;
//! use rps3_core::kinematics::{inverse_kinematics, Pose};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let g = inverse_kinematics(&m, &Pose::new(0.270, PI / 18.0, PI / 20.0))?;
//! let mm = g.length.to_vector() * 1e3;
//! assert!((mm.x - 256.28).abs() < 0.005 && (mm.y - 268.60).abs() < 0.005 && (mm.z - 297.07).abs() < 0.005);
//! assert!(inverse_kinematics(&m, &Pose::new(0.5, 0.0, 0.0)).is_err()); // beyond the stroke
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{LegLengths, Pose};
use crate::error::{ensure_finite, Bound, Error, PoseCoordinate, Result};
use crate::machine::{Machine, Range};
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// Platform orientation `R = R_y(β)·R_x(α)` (thesis (2.2)–(2.5), θ = 0).
pub fn rotation<T: Real>(alpha: T, beta: T) -> Matrix3<T> {
    let (sa, ca) = alpha.sincos();
    let (sb, cb) = beta.sincos();
    // R_y(β)·R_x(α) multiplied out.
    Matrix3::new(
        cb,
        sb * sa,
        sb * ca,
        T::zero(),
        ca,
        -sa,
        -sb,
        cb * sa,
        cb * ca,
    )
}

/// Leg geometry at one pose: everything (2.6) defines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegGeometry<T: Real = f64> {
    /// Platform orientation R.
    pub rotation: Matrix3<T>,
    /// Platform centre `t = (0, 0, z)`, m.
    pub centre: Vector3<T>,
    /// Ball joints relative to the platform centre in base axes, `qᵢ = R·aᵢ`, m.
    pub arm: [Vector3<T>; 3],
    /// Leg vectors `Lᵢ = qᵢ + t − bᵢ`, m.
    pub leg: [Vector3<T>; 3],
    /// Leg lengths `lᵢ`, m.
    pub length: LegLengths<T>,
    /// Leg unit vectors `nᵢ` (base joint → ball joint).
    pub unit: [Vector3<T>; 3],
}

impl<T: Real> LegGeometry<T> {
    /// Geometry at pose `q` without any check. A leg of zero length (not
    /// reachable by any real machine) gets a zero unit vector, never NaN.
    pub fn at(machine: &Machine<T>, q: &Pose<T>) -> Self {
        let mut g = Self::without_units(machine, q);
        g.fill_units();
        g
    }

    /// [`LegGeometry::at`] with `unit` left zero: all a caller that wants
    /// only the lengths needs (the units' three divisions per leg are a
    /// sizeable part of an inverse kinematics). [`LegGeometry::fill_units`]
    /// completes it to exactly what `at` gives.
    pub fn without_units(machine: &Machine<T>, q: &Pose<T>) -> Self {
        let rotation = rotation(q.alpha(), q.beta());
        let centre = Vector3::new(T::zero(), T::zero(), q.z());
        let leg = |a: &Vector3<T>, b: &Vector3<T>| {
            let arm = rotation * a;
            let leg = arm + centre - b;
            (arm, leg, leg.norm())
        };
        let (a, b) = (&machine.platform_joint, &machine.base_joint);
        let [l1, l2, l3] = [leg(&a[0], &b[0]), leg(&a[1], &b[1]), leg(&a[2], &b[2])];
        let (arm, leg) = ([l1.0, l2.0, l3.0], [l1.1, l2.1, l3.1]);
        let length = Vector3::new(l1.2, l2.2, l3.2);
        Self {
            rotation,
            centre,
            arm,
            leg,
            length: LegLengths::from_vector(length),
            unit: [Vector3::zeros(); 3],
        }
    }

    /// The unit leg vectors of a geometry from [`LegGeometry::without_units`].
    pub fn fill_units(&mut self) {
        // One division, three multiplies (a division costs several).
        let unit = |leg: &Vector3<T>, l: T, unit: &mut Vector3<T>| {
            if l > T::zero() {
                *unit = leg * (T::one() / l);
            }
        };
        let (l, [u1, u2, u3]) = (self.length.to_vector(), &mut self.unit);
        unit(&self.leg[0], l.x, u1);
        unit(&self.leg[1], l.y, u2);
        unit(&self.leg[2], l.z, u3);
    }

    /// `(sin β, cos β)` of the pose, read from the rotation
    /// (`R₂₀ = −sin β`, `R₀₀ = cos β`, exactly as [`rotation`] wrote them):
    /// what a Jacobian or the Euler-rate map needs, without computing them again.
    pub fn sin_cos_beta(&self) -> (T, T) {
        (-self.rotation.m31, self.rotation.m11)
    }

    /// Ball-joint positions `Sᵢ = t + qᵢ` (2.7) of legs 1, 2, 3, m.
    pub fn ball_joints(&self) -> [Vector3<T>; 3] {
        self.arm.map(|a| self.centre + a)
    }
}

/// Leg lengths at `q` (pure geometry, no checks), m.
pub fn leg_lengths<T: Real>(machine: &Machine<T>, q: &Pose<T>) -> LegLengths<T> {
    LegGeometry::without_units(machine, q).length
}

fn range_violation<T: Real>(r: &Range<T>, x: T) -> Option<(Bound, f64)> {
    if x <= r.min {
        Some((Bound::Min, r.min.to_f64()))
    } else if x >= r.max {
        Some((Bound::Max, r.max.to_f64()))
    } else {
        None
    }
}

/// `Ok` if `q` is finite and inside the total orientation workspace (TOW,
/// strict limits as in the thesis); otherwise the first coordinate at fault.
pub fn check_pose<T: Real>(machine: &Machine<T>, q: &Pose<T>) -> Result<()> {
    ensure_finite(q, "pose")?;
    let l = &machine.limits;
    let ranges = [
        (PoseCoordinate::Z, &l.z),
        (PoseCoordinate::Alpha, &l.alpha),
        (PoseCoordinate::Beta, &l.beta),
    ];
    for (coordinate, range) in ranges {
        let value = q[coordinate.index()];
        if let Some((bound, limit)) = range_violation(range, value) {
            return Err(Error::WorkspaceLimit {
                coordinate,
                value: value.to_f64(),
                bound,
                limit,
            });
        }
    }
    Ok(())
}

/// `Ok` if every length is finite and its reading (the length less the
/// machine's leg offset: the stroke is the drive's travel, which its reading
/// measures) strictly inside the stroke; otherwise the first leg at fault,
/// with its reading.
pub fn check_lengths<T: Real>(machine: &Machine<T>, lengths: &LegLengths<T>) -> Result<()> {
    ensure_finite(lengths, "lengths")?;
    let readings = machine.reading_of_length(lengths);
    for (i, &l) in readings.iter().enumerate() {
        if let Some((bound, limit)) = range_violation(&machine.limits.stroke, l) {
            return Err(Error::StrokeLimit {
                leg: i + 1,
                length: l.to_f64(),
                bound,
                limit,
            });
        }
    }
    Ok(())
}

/// Checked inverse kinematics: the leg geometry at `q`, or a typed error if
/// `q` is non-finite, outside the TOW, or needs a leg outside its stroke.
///
/// ```
/// use rps3_core::{Machine, kinematics::{inverse_kinematics, Pose}};
/// let m = Machine::thesis();
/// let q = Pose::new(0.270, core::f64::consts::PI / 18.0, core::f64::consts::PI / 20.0);
/// let legs = inverse_kinematics(&m, &q)?;
/// // The thesis's forward-kinematics example: (256.28, 268.60, 297.07) mm.
/// assert!((legs.length[0] - 0.25628).abs() < 5e-6);
/// # Ok::<(), rps3_core::Error>(())
/// ```
pub fn inverse_kinematics<T: Real>(machine: &Machine<T>, q: &Pose<T>) -> Result<LegGeometry<T>> {
    check_pose(machine, q)?;
    let geometry = LegGeometry::at(machine, q);
    check_lengths(machine, &geometry.length)?;
    Ok(geometry)
}
