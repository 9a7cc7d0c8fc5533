//! Virtual-work inverse dynamics with link Jacobians, thesis (2.44)–(2.74).
//!
//! Each leg is described in its own frame `ⁱR` (2.44)–(2.46), z along the leg.
//! From the ball-joint velocity and acceleration in that frame, `ⁱṠᵢ`, `ⁱS̈ᵢ`:
//! leg angular velocity (2.50), angular acceleration (2.52) and the link
//! centre-of-mass accelerations (2.54) (the thesis's third rows print `S`
//! where `Ṡ` is meant). The resultant forces of (2.63)–(2.65) — applied plus
//! d'Alembert inertia forces, with the gyroscopic term `w × (I w)` in place of
//! the thesis's `w × w` — are mapped to the pose coordinates by the platform
//! and link Jacobians (2.58)–(2.62), and the principle of virtual work
//! (2.66)–(2.68),
//!
//! `J_lᵀ f + J_Pᵀ F_P + Σᵢ (ⁱJ_idᵀ ⁱF_id + ⁱJ_iuᵀ ⁱF_iu) = 0`,
//!
//! gives the actuator forces `f` (2.69)–(2.74). `J_P` here is the platform
//! twist Jacobian `(ṫ, ω) = (e_z ż, E(β) q̇)` and `J_l = ∂l/∂q` is the
//! thesis's platform Jacobian (2.59).
//!
//! **The link terms, with the Jacobians' zeros taken out.** Every row of the
//! link Jacobians (2.60)–(2.62) is a multiple of a row of the leg's
//! ball-joint Jacobian `ⁱJᵢ = (J_x; J_y; J_z)`: lower `(r_d J_x, r_d J_y, 0,
//! −J_y, J_x, 0)/l`, upper `((l−r_u) J_x/l, (l−r_u) J_y/l, J_z, −J_y/l,
//! J_x/l, 0)`. So `ⁱJ_idᵀ ⁱF_id + ⁱJ_iuᵀ ⁱF_iu = ⁱJᵢᵀ c` with three
//! scalars `c` — the same sum (2.68), 9 products per leg instead of 36. And
//! the links' gyroscopic terms `w × (I w)` vanish: their inertia is
//! transverse-isotropic and `ⁱw` has no axial part, so `I w ∥ w`.
//!
//! A downward push on the platform adds to the leg forces by the transposed Jacobian's solve:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::dynamics::{virtual_work::inverse_dynamics, Wrench};
//! use rps3_core::kinematics::Pose;
//! use rps3_core::Machine;
//! let (m, q, still) = (Machine::thesis(), Pose::new(0.27, 0.0, 0.0), Vector3::zeros());
//! let free = inverse_dynamics(&m, &q, &still, &still, &Wrench::zero())?;
//! let push = Wrench { force: Vector3::new(0.0, 0.0, -30.0), moment: Vector3::zeros() };
//! let loaded = inverse_dynamics(&m, &q, &still, &still, &push)?;
//! assert!(((loaded.workspace - free.workspace).x - 30.0).abs() < 1e-9); // f_z carries the push
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{ActuatorForces, Wrench};
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::jacobian::{ball_joint_jacobian_with, leg_frame};
use crate::kinematics::{LegGeometry, LegLengths, PlatformMotion, Pose};
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// Generalized force on `q` the actuators must supply, `τ_q = J_lᵀ f`, for
/// motion `(q, q̇, q̈)` with gravity `gravity` and an external wrench.
/// No input checks; used by [`inverse_dynamics`] and the dynamic model.
pub fn generalized_actuator_force<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
    qdd: &Vector3<T>,
    gravity: &Vector3<T>,
    wrench: &Wrench<T>,
) -> (Vector3<T>, Matrix3<T>) {
    let geo = LegGeometry::at(machine, q);
    let mut legs = [(Matrix3::zeros(), Matrix3::zeros()); 3];
    let mut platform = Matrix3::zeros();
    leg_jacobians(&geo, &mut legs, &mut platform);
    let tau = actuator_force_at(machine, q, qd, qdd, gravity, wrench, &geo, &legs);
    (tau, platform)
}

/// Each leg's frame `ⁱR` (2.44)–(2.46) and ball-joint Jacobian in it `ⁱJᵢ`
/// (2.55)–(2.56) into `legs`, and the platform Jacobian (2.59) — their third
/// rows, `∂l/∂q` — into `platform` (written in place: the caller's arrays,
/// no copies of the six matrices).
#[inline(always)]
fn leg_jacobians<T: Real>(
    geo: &LegGeometry<T>,
    legs: &mut [(Matrix3<T>, Matrix3<T>); 3],
    platform: &mut Matrix3<T>,
) {
    let (sb, cb) = geo.sin_cos_beta();
    let e = crate::kinematics::jacobian::angular_velocity_map_of(sb, cb);
    let (n, a) = (&geo.unit, &geo.arm);
    let [l1, l2, l3] = &mut *legs;
    for (leg, n, arm) in [(l1, &n[0], &a[0]), (l2, &n[1], &a[1]), (l3, &n[2], &a[2])] {
        let ir = leg_frame(n);
        *leg = (ir, ir * ball_joint_jacobian_with(arm, &e));
    }
    let [(_, j1), (_, j2), (_, j3)] = legs;
    *platform = Matrix3::from_rows(&[
        j1.row(2).into_owned(),
        j2.row(2).into_owned(),
        j3.row(2).into_owned(),
    ]);
}

/// [`generalized_actuator_force`] on a geometry and each leg's frame `ⁱR` and
/// ball-joint Jacobian `ⁱJᵢ` already at hand ([`leg_jacobians`]; the dynamic
/// model needs them for its mass matrix too).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn actuator_force_at<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
    qdd: &Vector3<T>,
    gravity: &Vector3<T>,
    wrench: &Wrench<T>,
    geo: &LegGeometry<T>,
    legs: &[(Matrix3<T>, Matrix3<T>); 3],
) -> Vector3<T> {
    let mass = &machine.mass;
    let p = PlatformMotion::at(q, qd, qdd);

    // Platform resultant (2.63) and its generalized force J_Pᵀ F_P.
    // R I Rᵀ applied to each vector (cheaper than forming it for two).
    let (r, i_p) = (&geo.rotation, &mass.platform_inertia);
    let inertia = |v: &Vector3<T>| r * (i_p * (r.tr_mul(v)));
    let f_hat = wrench.force + gravity * mass.platform_mass - p.acceleration * mass.platform_mass;
    let n_hat = wrench.moment
        - inertia(&p.angular_acceleration)
        - p.angular_velocity.cross(&inertia(&p.angular_velocity));
    let (sb, cb) = geo.sin_cos_beta(); // no second sin/cos
    let e = crate::kinematics::jacobian::angular_velocity_map_of(sb, cb);
    let mut applied = Wrench {
        force: f_hat,
        moment: n_hat,
    }
    .generalized_with(&e);

    let (r_d, r_u) = (mass.lower_com, mass.upper_com);
    let inertia_links = mass.lower_inertia + mass.upper_inertia;
    // Each leg's frame, Jacobian, length and arm, in a fixed array (the
    // three-trip loop unrolls as the indexed one did).
    let (l, a) = (geo.length.as_vector(), &geo.arm);
    for ((ir, ij), l, arm) in [
        (&legs[0], l.x, &a[0]),
        (&legs[1], l.y, &a[1]),
        (&legs[2], l.z, &a[2]),
    ] {
        let sd = ij * qd; // ball-joint velocity in the leg frame, ⁱJᵢ q̇ (2.55)
        let sdd = ir
            * (p.acceleration
                + p.angular_acceleration.cross(arm)
                + p.angular_velocity.cross(&p.angular_velocity.cross(arm)));
        // One division per leg: the rest multiply by 1/l (divisions are slow).
        let inv_l = T::one() / l;
        let inv_l2 = inv_l * inv_l;
        let tangential2 = sd.x * sd.x + sd.y * sd.y;
        // l·S̈ − 2Ṡ_z Ṡ (x, y): the shared part of (2.52) and (2.54).
        let kx = l * sdd.x - T::of(2.0) * sd.z * sd.x;
        let ky = l * sdd.y - T::of(2.0) * sd.z * sd.y;
        let alpha = Vector3::new(-ky, kx, T::zero()) * inv_l2; // (2.52)
        let a_d = Vector3::new(kx, ky, -tangential2) * (r_d * inv_l2); // (2.54)
        let a_u = Vector3::new(
            (l - r_u) * sdd.x * inv_l + T::of(2.0) * r_u * sd.z * sd.x * inv_l2,
            (l - r_u) * sdd.y * inv_l + T::of(2.0) * r_u * sd.z * sd.y * inv_l2,
            sdd.z + r_u * tangential2 * inv_l2,
        ); // (2.54)
        let g_leg = ir * gravity;
        let f_d = (g_leg - a_d) * mass.lower_mass; // (2.64), force
        let f_u = (g_leg - a_u) * mass.upper_mass; // (2.65), force
                                                   // Moments −I α of both links (2.64)–(2.65), projected with the
                                                   // rotation rows (−J_y, J_x)/l of the links' twist.
        let c = Vector3::new(
            (r_d * f_d.x + (l - r_u) * f_u.x - inertia_links * alpha.y) * inv_l,
            (r_d * f_d.y + (l - r_u) * f_u.y + inertia_links * alpha.x) * inv_l,
            f_u.z,
        );
        applied += ij.transpose() * c;
    }
    // (2.68): J_lᵀ f + applied = 0.
    -applied
}

/// Actuator forces for motion `(q, q̇, q̈)` under an external platform wrench,
/// by virtual work. Errors: non-finite input, singular Jacobian.
///
/// ```
/// use rps3_core::{Machine, dynamics::{virtual_work, newton_euler, Wrench}, kinematics::Pose};
/// use nalgebra::Vector3;
/// let m = Machine::thesis();
/// let q = Pose::new(0.27, 0.1, 0.05);
/// let (qd, qdd) = (Vector3::new(0.01, 0.2, -0.1), Vector3::new(0.1, -1.0, 0.5));
/// let vw = virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero())?;
/// let ne = newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero())?;
/// assert!((vw.leg - ne.leg).norm() < 1e-9 * vw.leg.norm());
/// # Ok::<(), rps3_core::Error>(())
/// ```
pub fn inverse_dynamics<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
    qdd: &Vector3<T>,
    wrench: &Wrench<T>,
) -> Result<ActuatorForces<T>> {
    ensure_finite(q, "pose")?;
    ensure_finite(qd, "velocity")?;
    ensure_finite(qdd, "acceleration")?;
    if !wrench.is_finite() {
        return Err(Error::NonFinite { input: "wrench" });
    }
    let (workspace, j) = generalized_actuator_force(machine, q, qd, qdd, &machine.gravity, wrench);
    let leg = crate::kinematics::jacobian::solve_transposed(&j, &workspace)?;
    Ok(ActuatorForces { leg, workspace })
}

/// `(C, D, E, ∂l/∂q, l)` of [`model_terms`].
pub type ModelTerms<T> = (
    Matrix3<T>,
    Vector3<T>,
    Vector3<T>,
    Matrix3<T>,
    LegLengths<T>,
);

/// The terms of `τ_q = C q̈ + D + E` straight from the link Jacobians
/// (2.58)–(2.62): the virtual-work sum (2.68) is linear in `q̈` and in `g`,
/// so `C = Σ Jᵀ M J` over the seven bodies, `E = −Σ J_vᵀ m g`, and `D` is one
/// pass at `q̈ = 0` without gravity. With the link Jacobians' rows written
/// through `ⁱJᵢ` (module docs), a leg's two links add
/// `ⁱJᵢᵀ diag(s, s, m_u) ⁱJᵢ` to `C`, `s = m_d r_d²/l² + m_u (l − r_u)²/l² +
/// (I_d + I_u)/l²`. Returns `(C, D, E, ∂l/∂q, l)`.
pub fn model_terms<T: Real>(machine: &Machine<T>, q: &Pose<T>, qd: &Vector3<T>) -> ModelTerms<T> {
    let mass = &machine.mass;
    let g = machine.gravity;
    let geo = LegGeometry::at(machine, q);
    let mut legs = [(Matrix3::zeros(), Matrix3::zeros()); 3];
    let mut platform = Matrix3::zeros();
    leg_jacobians(&geo, &mut legs, &mut platform);
    let (sb, cb) = geo.sin_cos_beta();
    let e_map = crate::kinematics::jacobian::angular_velocity_map_of(sb, cb);
    let inertia = geo.rotation * mass.platform_inertia * geo.rotation.transpose();
    // Platform: v = e_z ż, ω = E(β) q̇.
    let mut c = e_map.transpose() * inertia * e_map;
    c.m11 += mass.platform_mass;
    let mut e = Vector3::new(-mass.platform_mass * g.z, T::zero(), T::zero());
    let (r_d, r_u) = (mass.lower_com, mass.upper_com);
    let (m_d, m_u) = (mass.lower_mass, mass.upper_mass);
    let inertia_links = mass.lower_inertia + mass.upper_inertia;
    let l = geo.length.as_vector();
    for ((ir, ij), l) in [(&legs[0], l.x), (&legs[1], l.y), (&legs[2], l.z)] {
        let l2 = l * l;
        let s = (m_d * r_d * r_d + m_u * (l - r_u) * (l - r_u) + inertia_links) / l2;
        c += ij.transpose() * Matrix3::from_diagonal(&Vector3::new(s, s, m_u)) * ij;
        let g_leg = ir * g;
        let k = (m_d * r_d + m_u * (l - r_u)) / l;
        e -= ij.transpose() * Vector3::new(k * g_leg.x, k * g_leg.y, m_u * g_leg.z);
    }
    let zero = Vector3::zeros();
    let d = actuator_force_at(machine, q, qd, &zero, &zero, &Wrench::zero(), &geo, &legs);
    (c, d, e, platform, geo.length)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::link_jacobians;

    /// The compact link terms are the full link-Jacobian sums (2.60)–(2.62):
    /// the mass matrix `Σ Jᵀ M J` over the seven bodies built from the 6×3
    /// Jacobians equals `model_terms`' `ⁱJᵢᵀ diag(s, s, m_u) ⁱJᵢ` form, and so
    /// does the gravity term.
    #[test]
    fn compact_link_terms_equal_the_full_link_jacobian_sums() {
        let m = Machine::thesis();
        for q in [
            Pose::new(0.27, 0.1, -0.05),
            Pose::new(0.29, -0.2, 0.15),
            Pose::new(0.255, 0.0, 0.3),
        ] {
            let geo = LegGeometry::at(&m, &q);
            let jac = link_jacobians(&m, &geo, q.beta());
            let e_map = crate::kinematics::angular_velocity_map(q.beta());
            let inertia = geo.rotation * m.mass.platform_inertia * geo.rotation.transpose();
            let mut c = e_map.transpose() * inertia * e_map;
            c[(0, 0)] += m.mass.platform_mass;
            let mut e = Vector3::new(-m.mass.platform_mass * m.gravity.z, 0.0, 0.0);
            for i in 0..3 {
                let g_leg = jac.leg_frame[i] * m.gravity;
                for (link, mass, inertia) in [
                    (&jac.lower[i], m.mass.lower_mass, m.mass.lower_inertia),
                    (&jac.upper[i], m.mass.upper_mass, m.mass.upper_inertia),
                ] {
                    let jv = link.fixed_rows::<3>(0);
                    let jw = link.fixed_rows::<3>(3);
                    c += jv.transpose() * jv * mass + jw.transpose() * jw * inertia;
                    e -= jv.transpose() * g_leg * mass;
                }
            }
            let (c2, _, e2, j, _) = model_terms(&m, &q, &Vector3::zeros());
            assert!((c - c2).amax() < 1e-14 * c.amax(), "{c} vs {c2}");
            assert!((e - e2).amax() < 1e-12 * e.amax(), "{e} vs {e2}");
            assert_eq!(j, jac.platform);
        }
    }
}
