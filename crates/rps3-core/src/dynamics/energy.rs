//! Kinetic and potential energy of the platform and the six link bodies.
//!
//! Used to check the dynamics (`Σ fᵢ l̇ᵢ + external power = dE/dt`) and to
//! monitor the simulator's integrator. Link centre-of-mass velocities:
//! `v_id = r_id ṅᵢ`, `v_iu = l̇ᵢ nᵢ + (lᵢ − r_iu) ṅᵢ`, `ṅᵢ = wᵢ × nᵢ`.
//!
//! At rest only the potential energy is left, and raising the platform raises it:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::dynamics::total_energy;
//! use rps3_core::kinematics::Pose;
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let low = total_energy(&m, &Pose::new(0.26, 0.0, 0.0), &Vector3::zeros());
//! let high = total_energy(&m, &Pose::new(0.28, 0.0, 0.0), &Vector3::zeros());
//! assert_eq!(low.kinetic, 0.0);
//! assert!(high.potential > low.potential);
//! ```

use crate::kinematics::{leg_motion, Pose};
use crate::machine::Machine;
use nalgebra::Vector3;

/// Energy split, J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy {
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Gravitational potential energy (zero at the base plane), J.
    pub potential: f64,
}

impl Energy {
    /// Kinetic plus potential, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// Energy of the machine at pose `q` with rates `qd`.
pub fn total_energy(machine: &Machine, q: &Pose, qd: &Vector3<f64>) -> Energy {
    let mass = &machine.mass;
    let motion = leg_motion(machine, q, qd, &Vector3::zeros());
    let geo = &motion.geometry;
    let p = &motion.platform;
    let g = machine.gravity;
    let inertia = geo.rotation * mass.platform_inertia * geo.rotation.transpose();
    let mut kinetic = 0.5 * mass.platform_mass * p.velocity.norm_squared()
        + 0.5 * p.angular_velocity.dot(&(inertia * p.angular_velocity));
    let mut potential = -mass.platform_mass * g.dot(&geo.centre);
    let legs = (geo.unit.iter().zip(geo.length.iter()))
        .zip(
            motion
                .angular_velocity
                .iter()
                .zip(motion.length_rate.iter()),
        )
        .zip(&machine.base_joint);
    for (((&n, &l), (w, &ld)), b) in legs {
        let n_dot = w.cross(&n);
        let v_d = n_dot * mass.lower_com;
        let v_u = n * ld + n_dot * (l - mass.upper_com);
        kinetic += 0.5 * mass.lower_mass * v_d.norm_squared()
            + 0.5 * mass.upper_mass * v_u.norm_squared()
            + 0.5 * (mass.lower_inertia + mass.upper_inertia) * w.norm_squared();
        potential -= mass.lower_mass * g.dot(&(b + n * mass.lower_com));
        potential -= mass.upper_mass * g.dot(&(b + n * (l - mass.upper_com)));
    }
    Energy { kinetic, potential }
}
