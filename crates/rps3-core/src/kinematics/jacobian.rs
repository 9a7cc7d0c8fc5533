//! Jacobians of the thesis model (2.14)–(2.20), (2.55)–(2.62).
//!
//! The exact length Jacobian `J = ∂l/∂q` follows from `l̇ᵢ = nᵢ·Ṡᵢ` with
//! `Ṡᵢ = ṫ + ω × qᵢ` (2.8), (2.10) and the Euler-rate map of
//! `R = R_y(β)·R_x(α)`:
//!
//! `ω = α̇·(cos β, 0, −sin β) + β̇·(0, 1, 0)`,
//!
//! so row i is `(n_{i,z}, (qᵢ×nᵢ)·(cos β, 0, −sin β), (qᵢ×nᵢ)_y)`.
//! The thesis's (2.20) takes `ω = (α̇, β̇, 0)`, i.e. its rows are
//! `(n_{i,z}, (qᵢ×nᵢ)_x, (qᵢ×nᵢ)_y)`: that is the β = 0 special case of the
//! exact Jacobian, and the error grows like `1 − cos β` (and `sin β` in z).
//! Note also that the thesis calls the *inverse* of `∂l/∂q` "J"; here
//! [`length_jacobian`] is `∂l/∂q` itself and the thesis's J is its inverse.
//!
//! The link Jacobians of (2.55)–(2.62) are given in each leg's own frame
//! (z along the leg, (2.44)); they map `q̇` to the link twists used by the
//! virtual-work dynamics.
//!
//! The exact Jacobian against a central difference of the lengths:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::{leg_lengths, length_jacobian, Pose};
//! use rps3_core::Machine;
//! let (m, q) = (Machine::thesis(), Pose::new(0.27, 0.1, -0.05));
//! let j = length_jacobian(&m, &q);
//! let h = 1e-6;
//! for c in 0..3 {
//!     let d = Vector3::ith(c, h);
//!     let plus = leg_lengths(&m, &Pose::from_vector(q.to_vector() + d)).to_vector();
//!     let minus = leg_lengths(&m, &Pose::from_vector(q.to_vector() - d)).to_vector();
//!     assert!(((plus - minus) / (2.0 * h) - j.column(c)).norm() < 1e-8);
//! }
//! ```

use super::inverse::LegGeometry;
use super::Pose;
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::{Matrix3, Matrix6x3, RowVector3, Vector3};

/// Below this `|det ∂l/∂q|` the configuration counts as singular (the
/// thesis machine has |det| ≈ 1e-2 in its workspace; units m²/rad²).
pub const MIN_DETERMINANT: f64 = 1e-9;

/// `Err(Singular)` when `|det j|` is below [`MIN_DETERMINANT`] or not finite.
pub fn check_regular<T: Real>(j: &Matrix3<T>) -> crate::Result<()> {
    let determinant = j.determinant();
    if determinant.is_finite() && determinant.abs() > T::of(MIN_DETERMINANT) {
        Ok(())
    } else {
        Err(crate::Error::Singular {
            determinant: determinant.to_f64(),
        })
    }
}

/// The statics map inverted: `x` with `jᵀ x = b` (leg forces from a
/// generalized force on `q`). `Err(Singular)` as [`check_regular`]; the
/// solve is the adjugate of `jᵀ` (closed form for 3×3: one determinant,
/// three cross products), and a non-finite result is refused too.
pub fn solve_transposed<T: Real>(j: &Matrix3<T>, b: &Vector3<T>) -> crate::Result<Vector3<T>> {
    // Rows of jᵀ are the columns of j; (jᵀ)⁻¹ has columns c₁×c₂, c₂×c₀, c₀×c₁ over det.
    let (c0, c1, c2) = (j.column(0), j.column(1), j.column(2));
    let (k0, k1, k2) = (c1.cross(&c2), c2.cross(&c0), c0.cross(&c1));
    let determinant = c0.dot(&k0);
    let singular = || crate::Error::Singular {
        determinant: determinant.to_f64(),
    };
    if !(determinant.is_finite() && determinant.abs() > T::of(MIN_DETERMINANT)) {
        return Err(singular());
    }
    let x = (k0 * b.x + k1 * b.y + k2 * b.z) / determinant;
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(singular())
    }
}

/// The Euler-rate map `E(β)`: `ω = E·q̇` for `q̇ = (ż, α̇, β̇)` (first column zero).
pub fn angular_velocity_map<T: Real>(beta: T) -> Matrix3<T> {
    let (sb, cb) = beta.sincos();
    angular_velocity_map_of(sb, cb)
}

/// [`angular_velocity_map`] from `sin β`, `cos β` already at hand.
pub fn angular_velocity_map_of<T: Real>(sb: T, cb: T) -> Matrix3<T> {
    let (o, i) = (T::zero(), T::one());
    Matrix3::new(o, cb, o, o, o, i, o, -sb, o)
}

/// `∂Ṡᵢ/∂q̇`: ball-joint velocity per unit pose rate (columns z, α, β) of
/// the leg whose arm is `arm` (`qᵢ = R·aᵢ`, [`LegGeometry::arm`]).
pub fn ball_joint_jacobian<T: Real>(arm: &Vector3<T>, beta: T) -> Matrix3<T> {
    ball_joint_jacobian_with(arm, &angular_velocity_map(beta))
}

/// [`ball_joint_jacobian`] with the Euler-rate map `E(β)` already at hand.
#[inline]
pub fn ball_joint_jacobian_with<T: Real>(arm: &Vector3<T>, e: &Matrix3<T>) -> Matrix3<T> {
    // Ṡ = ṫ + ω × q = e_z ż − [q]× E q̇
    let mut js = -arm.cross_matrix() * e;
    js.m31 += T::one();
    js
}

/// Exact `∂l/∂q` from precomputed geometry at a pose with tilt `beta`.
pub fn length_jacobian_from<T: Real>(geometry: &LegGeometry<T>, beta: T) -> Matrix3<T> {
    let (sb, cb) = beta.sincos();
    jacobian_with(geometry, sb, cb)
}

/// The rows `(n_z, (a × n)·(cos β, 0, −sin β), (a × n)_y)` of each leg.
fn jacobian_with<T: Real>(geometry: &LegGeometry<T>, sb: T, cb: T) -> Matrix3<T> {
    let row = |n: &Vector3<T>, arm: &Vector3<T>| {
        let m = arm.cross(n);
        RowVector3::new(n.z, m.x * cb - m.z * sb, m.y)
    };
    let (n, a) = (&geometry.unit, &geometry.arm);
    Matrix3::from_rows(&[row(&n[0], &a[0]), row(&n[1], &a[1]), row(&n[2], &a[2])])
}

/// [`length_jacobian_from`] at the geometry's own β, its sine and cosine read
/// from the rotation ([`LegGeometry::sin_cos_beta`]) rather than computed again.
pub fn length_jacobian_of<T: Real>(geometry: &LegGeometry<T>) -> Matrix3<T> {
    let (sb, cb) = geometry.sin_cos_beta();
    jacobian_with(geometry, sb, cb)
}

/// Exact `∂l/∂q` at pose `q` (rows: legs; columns: z, α, β).
///
/// ```
/// use rps3_core::{Machine, kinematics::{length_jacobian, leg_lengths, Pose}};
/// use nalgebra::Vector3;
/// let m = Machine::thesis();
/// let q = Pose::new(0.27, 0.1, -0.2);
/// let dq = Vector3::new(0.0, 0.0, 1e-6);
/// let fd = (leg_lengths(&m, &(q + dq)) - leg_lengths(&m, &(q - dq))) / 2e-6;
/// assert!((length_jacobian(&m, &q).column(2) - fd).norm() < 1e-8);
/// ```
pub fn length_jacobian<T: Real>(machine: &Machine<T>, q: &Pose<T>) -> Matrix3<T> {
    length_jacobian_of(&LegGeometry::at(machine, q))
}

/// The thesis's Jacobian (2.20) at `q`: rows `(n_z, (qᵢ × nᵢ)_x, (qᵢ × nᵢ)_y)`
/// — the exact Jacobian's β = 0 form, which treats `(α̇, β̇)` as the
/// angular velocity's x and y components. Kept so the thesis's CCPM can run
/// as written (`ccpm_thesis`); it differs from [`length_jacobian`] by
/// `O(|β|)` in the α column.
pub fn thesis_length_jacobian<T: Real>(machine: &Machine<T>, q: &Pose<T>) -> Matrix3<T> {
    length_jacobian_from(&LegGeometry::at(machine, q), T::zero())
}

/// Which length Jacobian a law uses where it maps pose rates to leg rates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JacobianForm {
    /// The exact `∂l/∂q` of the controller's model ([`length_jacobian`] for the thesis model).
    Exact,
    /// The thesis's (2.20) ([`thesis_length_jacobian`]).
    Thesis,
}

/// 2-norm condition number of a 3×3 matrix (σ_max/σ_min); ∞ when singular.
pub fn condition_number<T: Real>(j: &Matrix3<T>) -> T {
    let sv = j.singular_values();
    let max = sv.max();
    let min = sv.min();
    if min > T::zero() && min.is_finite() {
        max / min
    } else {
        T::of(f64::INFINITY)
    }
}

/// Rotation from base axes to leg `i`'s frame, `ⁱR` of (2.44)–(2.46): the leg
/// frame's z axis is `nᵢ = (cos φ sin θ, sin φ sin θ, cos θ)` (2.45).
///
/// The angles are not needed explicitly: `cos θ = n_z`, `sin θ = |n_xy|`,
/// `(cos φ, sin φ) = n_xy/|n_xy|` (φ = 0 for a vertical leg).
pub fn leg_frame<T: Real>(unit: &Vector3<T>) -> Matrix3<T> {
    let ct = unit.z;
    let st = (unit.x * unit.x + unit.y * unit.y).sqrt();
    let (cp, sp) = if st > T::zero() {
        (unit.x / st, unit.y / st)
    } else {
        (T::one(), T::zero())
    };
    // Columns of (2.44) are the leg axes in base coordinates; ⁱR is its transpose.
    Matrix3::new(
        cp * ct,
        -sp,
        cp * st,
        sp * ct,
        cp,
        sp * st,
        -st,
        T::zero(),
        ct,
    )
    .transpose()
}

/// The link Jacobians of (2.55)–(2.62) at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkJacobians<T: Real = f64> {
    /// `ⁱR`: base axes → leg frame, per leg.
    pub leg_frame: [Matrix3<T>; 3],
    /// `ⁱJᵢ = ⁱR·∂Ṡᵢ/∂q̇` (2.55)–(2.56): ball-joint velocity in the leg frame.
    pub ball: [Matrix3<T>; 3],
    /// Platform Jacobian `J_p` (2.58)–(2.59): rows `ⁱJ_{i,z}`; equals `∂l/∂q`.
    pub platform: Matrix3<T>,
    /// Lower link twist `(ⁱv_id, ⁱwᵢ)` per unit `q̇`, leg frame (2.60)–(2.62).
    pub lower: [Matrix6x3<T>; 3],
    /// Upper link twist `(ⁱv_iu, ⁱwᵢ)` per unit `q̇`, leg frame (2.60)–(2.62).
    pub upper: [Matrix6x3<T>; 3],
}

/// Link Jacobians (2.55)–(2.62) from geometry at a pose with tilt `beta`.
///
/// The thesis's (2.60) prints `lᵢ ⁱJ_{i,y}` in the third row of `ⁱv_iu`; the
/// derivation (2.53) gives `lᵢ ⁱJ_{i,z}`, used here.
#[inline]
pub fn link_jacobians<T: Real>(
    machine: &Machine<T>,
    geometry: &LegGeometry<T>,
    beta: T,
) -> LinkJacobians<T> {
    let r_d = machine.mass.lower_com;
    let r_u = machine.mass.upper_com;
    let e = angular_velocity_map(beta); // once for the three legs
    let leg = |n: &Vector3<T>, arm: &Vector3<T>, l: T| {
        let ir = leg_frame(n);
        let ij = ir * ball_joint_jacobian_with(arm, &e);
        let jx = ij.row(0);
        let jy = ij.row(1);
        let jz = ij.row(2);
        let mut lower = Matrix6x3::zeros();
        let mut upper = Matrix6x3::zeros();
        // ⁱw = (−J_y, J_x, 0)/l  (2.50), (2.60)
        let wx = -jy / l;
        let wy = jx / l;
        lower.set_row(0, &(jx * (r_d / l)));
        lower.set_row(1, &(jy * (r_d / l)));
        lower.set_row(3, &wx);
        lower.set_row(4, &wy);
        upper.set_row(0, &(jx * ((l - r_u) / l)));
        upper.set_row(1, &(jy * ((l - r_u) / l)));
        upper.set_row(2, &jz);
        upper.set_row(3, &wx);
        upper.set_row(4, &wy);
        (ir, ij, jz.into_owned(), lower, upper)
    };
    let (n, a, l) = (&geometry.unit, &geometry.arm, geometry.length.as_vector());
    let [l1, l2, l3] = [
        leg(&n[0], &a[0], l.x),
        leg(&n[1], &a[1], l.y),
        leg(&n[2], &a[2], l.z),
    ];
    LinkJacobians {
        leg_frame: [l1.0, l2.0, l3.0],
        ball: [l1.1, l2.1, l3.1],
        platform: Matrix3::from_rows(&[l1.2, l2.2, l3.2]),
        lower: [l1.3, l2.3, l3.3],
        upper: [l1.4, l2.4, l3.4],
    }
}
