//! Newton-Euler inverse dynamics, thesis (2.27)–(2.43), in base axes.
//!
//! Per leg (2.27)–(2.34): the link accelerations
//! `a_iu = (lᵢ − r_iu)n̈ᵢ + 2 l̇ᵢ ṅᵢ + l̈ᵢ nᵢ` and `a_id = r_id n̈ᵢ`, with
//! `n̈ᵢ = αᵢ×nᵢ + wᵢ×(wᵢ×nᵢ)`, give the moment balance of the whole leg about
//! its base joint, `lᵢ nᵢ × Fᵢ = Nᵢ` with
//! `Nᵢ = m_iu(lᵢ − r_iu)nᵢ×(a_iu − G) + m_id r_id nᵢ×(a_id − G) + (I_u + I_d)αᵢ`.
//! Its transverse part fixes the ball-joint force component normal to the
//! leg, `Fᵢⁿ = Nᵢ×nᵢ/lᵢ` (2.34). The universal-joint moment `Mᵢ = mᵢcᵢ` of
//! (2.31)–(2.33) vanishes for slender links: `Nᵢ·nᵢ = 0` because every term of
//! `Nᵢ` is normal to `nᵢ`. The thesis's `(I_u+I_d)wᵢ×wᵢ` is zero as written;
//! the correct gyroscopic term `wᵢ×(I wᵢ)` is also zero here (`wᵢ ⊥ nᵢ`, equal
//! transverse inertias).
//!
//! Platform (2.36)–(2.39): the Newton and Euler equations of the platform,
//! with the legs' forces `−Fᵢ` at the ball joints and `I_p ω̇ + ω×(I_p ω)`
//! (not the thesis's `I_p w×w`), projected on the platform's admissible
//! motions `(e_z; E(β))` so that the workless constraint wrench drops out.
//! The unknown axial components `sᵢ = Fᵢ·nᵢ` then solve
//! `(∂l/∂q)ᵀ s = J_Pᵀ C` ((2.38) with the exact Jacobian), and the axial
//! balance of the upper link gives the actuator force
//! `fᵢ = m_iu(a_iu − G)·nᵢ − sᵢ` (2.40)–(2.41).
//!
//! Holding the platform still takes positive (extending) leg forces against gravity:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::dynamics::{newton_euler::inverse_dynamics, Wrench};
//! use rps3_core::kinematics::Pose;
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let still = Vector3::zeros();
//! let f = inverse_dynamics(&m, &Pose::new(0.27, 0.0, 0.0), &still, &still, &Wrench::zero())?;
//! assert!(f.leg.iter().all(|&x| x > 0.0));
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{ActuatorForces, Wrench};
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::jacobian::{angular_velocity_map_of, length_jacobian_of};
use crate::kinematics::{leg_motion, Pose};
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::Vector3;

/// Actuator forces for motion `(q, q̇, q̈)` under an external platform wrench,
/// by Newton-Euler. Errors: non-finite input, singular Jacobian.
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
    let mass = &machine.mass;
    let g = machine.gravity;
    let motion = leg_motion(machine, q, qd, qdd);
    let geo = &motion.geometry;

    // One leg (2.27)–(2.34): its normal force on the platform and the upper
    // link's axial inertia and gravity force, from its unit nᵢ, length lᵢ,
    // angular velocity and acceleration, length rate and acceleration.
    let leg = |n: Vector3<T>, l: T, w: &Vector3<T>, alpha: &Vector3<T>, ld: T, ldd: T| {
        let n_dot = w.cross(&n);
        let n_ddot = alpha.cross(&n) + w.cross(&n_dot);
        let d_u = l - mass.upper_com;
        let d_d = mass.lower_com;
        let a_u = n_ddot * d_u + n_dot * (T::of(2.0) * ld) + n * ldd; // (2.27)
        let a_d = n_ddot * d_d; // (2.28)
        let moment = n.cross(&(a_u - g)) * (mass.upper_mass * d_u)
            + n.cross(&(a_d - g)) * (mass.lower_mass * d_d)
            + alpha * (mass.upper_inertia + mass.lower_inertia); // (2.30)
                                                                 // (2.34) with Mᵢ = 0, and the upper link's axial force.
        (moment.cross(&n) / l, mass.upper_mass * (a_u - g).dot(&n))
    };
    let (u, l, ld, ldd) = (
        &geo.unit,
        geo.length.as_vector(),
        &motion.length_rate,
        &motion.length_acceleration,
    );
    let (w, a) = (&motion.angular_velocity, &motion.angular_acceleration);
    let [f1, f2, f3] = [
        leg(u[0], l.x, &w[0], &a[0], ld.x, ldd.x),
        leg(u[1], l.y, &w[1], &a[1], ld.y, ldd.y),
        leg(u[2], l.z, &w[2], &a[2], ld.z, ldd.z),
    ];
    let normal_force = [f1.0, f2.0, f3.0];
    let upper_axial = Vector3::new(f1.1, f2.1, f3.1);

    // Platform Newton-Euler (2.36)–(2.37); C of (2.39) with the exact gyroscopic term.
    let p = &motion.platform;
    let inertia = geo.rotation * mass.platform_inertia * geo.rotation.transpose();
    let mut force = (g - p.acceleration) * mass.platform_mass + wrench.force;
    let mut moment = wrench.moment
        - inertia * p.angular_acceleration
        - p.angular_velocity.cross(&(inertia * p.angular_velocity));
    for (arm, f_n) in geo.arm.iter().zip(normal_force.iter()) {
        force -= f_n;
        moment -= arm.cross(f_n);
    }
    // Project on admissible motions (z translation, E(β) rotations).
    let (sb, cb) = geo.sin_cos_beta(); // no second sin/cos
    let e = angular_velocity_map_of(sb, cb);
    let mut projected = e.transpose() * moment;
    projected.x += force.z;

    let j = length_jacobian_of(geo);
    let axial = crate::kinematics::jacobian::solve_transposed(&j, &projected)?;
    let leg = upper_axial - axial; // (2.40)–(2.41)
    Ok(ActuatorForces {
        leg,
        workspace: j.transpose() * leg,
    })
}
