//! Dynamics of the thesis model (thesis §2.4–2.5, §3.5–3.6).
//!
//! * [`newton_euler`]: inverse dynamics by body-by-body force and moment
//!   balances, (2.27)–(2.43).
//! * [`virtual_work`]: inverse dynamics by virtual work with the link
//!   Jacobians, (2.44)–(2.74).
//! * [`model`]: the joint-space model `f = A(q)q̈ + B(q,q̇) + G(q)` (3.44), the
//!   task-space model `F = C(r)r̈ + D(r,ṙ) + E(r)` (3.46)–(3.49) and forward
//!   dynamics (accelerations from actuator forces).
//! * [`contact`]: the compliant contact model (3.55)–(3.58).
//! * [`energy`]: kinetic and potential energy of the seven bodies, for
//!   physics checks and the simulator's energy monitor.
//!
//! The two inverse-dynamics formulations are deliberately independent code
//! paths that share only the kinematics; their agreement, the energy balance
//! `Σ fᵢ l̇ᵢ = dE/dt` and the static balance against gravity are the tests.
//!
//! Bodies: the platform (mass at its centre `t`), and per leg a lower link
//! (centre of mass `r_id` from the base joint) and an upper link (centre of
//! mass `r_iu` from the ball joint), both turning with the leg's angular
//! velocity `wᵢ ⊥ nᵢ` (slender links, no spin). The platform is held on the
//! (z, α, β) manifold by workless constraints (the thesis model); actuator
//! force `fᵢ` (N) acts along `nᵢ`, positive extending the leg.
//!
//! Units: forces N, moments N·m, workspace forces (N, N·m, N·m).
//!
//! Newton-Euler and virtual work, two separate derivations, give the same leg forces:
//!
//! ```
//! use rps3_core::dynamics::{newton_euler, virtual_work, Wrench};
//! use rps3_core::trajectory::{ThesisTrajectory, Trajectory};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let s = ThesisTrajectory::Trajectory2.sample(0.5);
//! let ne = newton_euler::inverse_dynamics(&m, &s.q, &s.qd, &s.qdd, &Wrench::zero())?;
//! let vw = virtual_work::inverse_dynamics(&m, &s.q, &s.qd, &s.qdd, &Wrench::zero())?;
//! assert!((ne.leg - vw.leg).norm() < 1e-9 * ne.leg.norm());
//! # Ok::<(), rps3_core::Error>(())
//! ```

pub mod contact;
pub mod energy;
pub mod model;
pub mod newton_euler;
pub mod virtual_work;

use crate::scalar::Real;
use nalgebra::Vector3;

pub use contact::ContactSurface;
pub use energy::{total_energy, Energy};
pub use model::{
    forward_dynamics, joint_space_model, task_space_model, JointSpaceModel, TaskSpaceModel,
};

/// An external wrench on the platform, in base axes, about the platform centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench<T: Real = f64> {
    /// Force, N.
    pub force: Vector3<T>,
    /// Moment about the platform centre, N·m.
    pub moment: Vector3<T>,
}

impl<T: Real> Wrench<T> {
    /// No external load.
    pub fn zero() -> Self {
        Self {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
        }
    }

    /// Whether force and moment are finite.
    pub fn is_finite(&self) -> bool {
        self.force
            .iter()
            .chain(self.moment.iter())
            .all(|x| x.is_finite())
    }

    /// Generalized force of the wrench on `q = (z, α, β)`: `J_Pᵀ·(f, n)`,
    /// with the platform twist `(ṫ, ω) = (e_z ż, E(β) q̇)`.
    pub fn generalized(&self, beta: T) -> Vector3<T> {
        self.generalized_with(&crate::kinematics::angular_velocity_map(beta))
    }

    /// [`Wrench::generalized`] with the Euler-rate map `E(β)` at hand.
    pub fn generalized_with(&self, e: &nalgebra::Matrix3<T>) -> Vector3<T> {
        let mut g = e.transpose() * self.moment;
        g.x += self.force.z;
        g
    }
}

/// Result of an inverse-dynamics call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorForces<T: Real = f64> {
    /// Actuator force along each leg, N (positive extends the leg).
    pub leg: Vector3<T>,
    /// Workspace force `(f_z, τ_α, τ_β) = (∂l/∂q)ᵀ·f` (2.42), N and N·m.
    pub workspace: Vector3<T>,
}
