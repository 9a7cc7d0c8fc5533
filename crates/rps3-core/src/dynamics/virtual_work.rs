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

use super::{ActuatorForces, Wrench};
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::{link_jacobians, LegGeometry, PlatformMotion, Pose};
use crate::machine::Machine;
use nalgebra::{Matrix3, Vector3, Vector6};

/// Generalized force on `q` the actuators must supply, `τ_q = J_lᵀ f`, for
/// motion `(q, q̇, q̈)` with gravity `gravity` and an external wrench.
/// No input checks; used by [`inverse_dynamics`] and the dynamic model.
pub fn generalized_actuator_force(
    machine: &Machine,
    q: &Pose,
    qd: &Vector3<f64>,
    qdd: &Vector3<f64>,
    gravity: &Vector3<f64>,
    wrench: &Wrench,
) -> (Vector3<f64>, Matrix3<f64>) {
    let geo = LegGeometry::at(machine, q);
    let jac = link_jacobians(machine, &geo, q[2]);
    let tau = actuator_force_at(machine, q, qd, qdd, gravity, wrench, &geo, &jac);
    (tau, jac.platform)
}

/// [`generalized_actuator_force`] on a geometry and link Jacobians already
/// at hand (the dynamic model needs them for its mass matrix too).
#[allow(clippy::too_many_arguments)]
fn actuator_force_at(
    machine: &Machine,
    q: &Pose,
    qd: &Vector3<f64>,
    qdd: &Vector3<f64>,
    gravity: &Vector3<f64>,
    wrench: &Wrench,
    geo: &LegGeometry,
    jac: &crate::kinematics::LinkJacobians,
) -> Vector3<f64> {
    let mass = &machine.mass;
    let p = PlatformMotion::at(q, qd, qdd);

    // Platform resultant (2.63) and its generalized force J_Pᵀ F_P.
    let inertia = geo.rotation * mass.platform_inertia * geo.rotation.transpose();
    let f_hat = wrench.force + gravity * mass.platform_mass - p.acceleration * mass.platform_mass;
    let n_hat = wrench.moment
        - inertia * p.angular_acceleration
        - p.angular_velocity.cross(&(inertia * p.angular_velocity));
    let (sb, cb) = geo.sin_cos_beta(); // no second sin/cos
    let e = crate::kinematics::jacobian::angular_velocity_map_of(sb, cb);
    let mut applied = Wrench {
        force: f_hat,
        moment: n_hat,
    }
    .generalized_with(&e);

    let transverse = |i: f64| Matrix3::from_diagonal(&Vector3::new(i, i, 0.0));
    let i_d = transverse(mass.lower_inertia);
    let i_u = transverse(mass.upper_inertia);
    let (r_d, r_u) = (mass.lower_com, mass.upper_com);
    for i in 0..3 {
        let ir = jac.leg_frame[i];
        let l = geo.length[i];
        let sd = ir * (p.velocity + p.angular_velocity.cross(&geo.arm[i]));
        let sdd = ir
            * (p.acceleration
                + p.angular_acceleration.cross(&geo.arm[i])
                + p.angular_velocity
                    .cross(&p.angular_velocity.cross(&geo.arm[i])));
        let l2 = l * l;
        let tangential2 = sd.x * sd.x + sd.y * sd.y;
        let w = Vector3::new(-sd.y, sd.x, 0.0) / l; // (2.50)
        let alpha = Vector3::new(
            -l * sdd.y + 2.0 * sd.z * sd.y,
            l * sdd.x - 2.0 * sd.z * sd.x,
            0.0,
        ) / l2; // (2.52)
        let a_d = Vector3::new(
            l * sdd.x - 2.0 * sd.z * sd.x,
            l * sdd.y - 2.0 * sd.z * sd.y,
            -tangential2,
        ) * (r_d / l2); // (2.54)
        let a_u = Vector3::new(
            l * (l - r_u) * sdd.x + 2.0 * r_u * sd.z * sd.x,
            l * (l - r_u) * sdd.y + 2.0 * r_u * sd.z * sd.y,
            l2 * sdd.z + r_u * tangential2,
        ) / l2; // (2.54)
        let g_leg = ir * gravity;
        let lower = stack(
            &((g_leg - a_d) * mass.lower_mass),
            &(-(i_d * alpha) - w.cross(&(i_d * w))),
        ); // (2.64)
        let upper = stack(
            &((g_leg - a_u) * mass.upper_mass),
            &(-(i_u * alpha) - w.cross(&(i_u * w))),
        ); // (2.65)
        applied += jac.lower[i].transpose() * lower + jac.upper[i].transpose() * upper;
    }
    // (2.68): J_lᵀ f + applied = 0.
    -applied
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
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
pub fn inverse_dynamics(
    machine: &Machine,
    q: &Pose,
    qd: &Vector3<f64>,
    qdd: &Vector3<f64>,
    wrench: &Wrench,
) -> Result<ActuatorForces> {
    ensure_finite(q, "pose")?;
    ensure_finite(qd, "velocity")?;
    ensure_finite(qdd, "acceleration")?;
    if !wrench.is_finite() {
        return Err(Error::NonFinite { input: "wrench" });
    }
    let (workspace, j) = generalized_actuator_force(machine, q, qd, qdd, &machine.gravity, wrench);
    crate::kinematics::jacobian::check_regular(&j)?;
    match j.transpose().lu().solve(&workspace) {
        Some(leg) if leg.iter().all(|x| x.is_finite()) => Ok(ActuatorForces { leg, workspace }),
        _ => Err(Error::Singular {
            determinant: j.determinant(),
        }),
    }
}

/// The terms of `τ_q = C q̈ + D + E` straight from the link Jacobians
/// (2.58)–(2.62): the virtual-work sum (2.68) is linear in `q̈` and in `g`,
/// so `C = Σ Jᵀ M J` over the seven bodies, `E = −Σ J_vᵀ m g`, and `D` is one
/// pass at `q̈ = 0` without gravity. Returns `(C, D, E, ∂l/∂q)`.
pub fn model_terms(
    machine: &Machine,
    q: &Pose,
    qd: &Vector3<f64>,
) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>, Matrix3<f64>) {
    let mass = &machine.mass;
    let g = machine.gravity;
    let geo = LegGeometry::at(machine, q);
    let jac = link_jacobians(machine, &geo, q[2]);
    let e_map = crate::kinematics::angular_velocity_map(q[2]);
    let inertia = geo.rotation * mass.platform_inertia * geo.rotation.transpose();
    // Platform: v = e_z ż, ω = E(β) q̇.
    let mut c = e_map.transpose() * inertia * e_map;
    c[(0, 0)] += mass.platform_mass;
    let mut e = Vector3::new(-mass.platform_mass * g.z, 0.0, 0.0);
    for i in 0..3 {
        let g_leg = jac.leg_frame[i] * g;
        for (link, m_link, i_link) in [
            (&jac.lower[i], mass.lower_mass, mass.lower_inertia),
            (&jac.upper[i], mass.upper_mass, mass.upper_inertia),
        ] {
            let jv = link.fixed_rows::<3>(0);
            let jw = link.fixed_rows::<3>(3);
            c += jv.transpose() * jv * m_link + jw.transpose() * jw * i_link;
            e -= jv.transpose() * g_leg * m_link;
        }
    }
    let zero = Vector3::zeros();
    let d = actuator_force_at(machine, q, qd, &zero, &zero, &Wrench::zero(), &geo, &jac);
    (c, d, e, jac.platform)
}
