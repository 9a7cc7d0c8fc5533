//! The dynamic model in the forms control needs (thesis §3.5–3.6).
//!
//! * Joint space (3.44): `f = A·l̈ + B + G` with `f` the actuator forces and
//!   `l̈` the leg accelerations (the thesis's joint coordinates are the leg
//!   lengths): `A = J_l⁻ᵀ C J_l⁻¹`, `B = J_l⁻ᵀ(D − C J_l⁻¹ J̇_l q̇)`,
//!   `G = J_l⁻ᵀ E` — (3.47)–(3.49) read backwards.
//! * Task space (3.46)–(3.49): `F = C(r)·r̈ + D(r, ṙ) + E(r)` with `r = q` and
//!   `F = (∂l/∂q)ᵀ f` the workspace force (2.42).
//! * Forward dynamics: `q̈ = C⁻¹·((∂l/∂q)ᵀ f + J_Pᵀ w − D − E)`.
//!
//! All are built from the virtual-work formulation (one source of truth):
//! [`super::virtual_work::model_terms`] splits its sum (2.68) by linearity
//! into the mass matrix `C`, the velocity term `D` and the gravity term `E`.
//!
//! Forward dynamics inverts inverse dynamics: the forces that hold an acceleration produce it.
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::dynamics::{forward_dynamics, newton_euler::inverse_dynamics, Wrench};
//! use rps3_core::kinematics::Pose;
//! use rps3_core::Machine;
//! let (m, q) = (Machine::thesis(), Pose::new(0.27, 0.05, -0.02));
//! let (qd, qdd) = (Vector3::new(0.01, 0.1, 0.0), Vector3::new(0.0, 0.5, -0.3));
//! let f = inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero())?;
//! let back = forward_dynamics(&m, &q, &qd, &f.leg, &Wrench::zero())?;
//! assert!((back - qdd).norm() < 1e-9);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::virtual_work::model_terms;
use super::Wrench;
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::{leg_motion, Pose};
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// Task-space model `F = C·r̈ + D + E` (3.46)–(3.49), plus `∂l/∂q` at `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSpaceModel<T: Real = f64> {
    /// Mass matrix `C(r)` (symmetric positive definite), kg and kg·m units per coordinate.
    pub c: Matrix3<T>,
    /// Velocity (Coriolis and centripetal) term `D(r, ṙ)`.
    pub d: Vector3<T>,
    /// Gravity term `E(r)`.
    pub e: Vector3<T>,
    /// Length Jacobian `∂l/∂q` at `r`.
    pub jacobian: Matrix3<T>,
    /// Leg lengths at `r`, m (the geometry the model was built on).
    pub lengths: crate::kinematics::LegLengths<T>,
}

/// Joint-space model `f = A·l̈ + B + G` (3.44), joint coordinates = leg lengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpaceModel<T: Real = f64> {
    /// `A = J_l⁻ᵀ C J_l⁻¹`, kg.
    pub a: Matrix3<T>,
    /// `B = J_l⁻ᵀ (D − C J_l⁻¹ J̇_l q̇)`, N.
    pub b: Vector3<T>,
    /// `G = J_l⁻ᵀ E`, N.
    pub g: Vector3<T>,
}

/// The task-space model at `(q, q̇)`. Errors: non-finite input.
pub fn task_space_model<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
) -> Result<TaskSpaceModel<T>> {
    ensure_finite(q, "pose")?;
    ensure_finite(qd, "velocity")?;
    let (c, d, e, jacobian, lengths) = model_terms(machine, q, qd);
    // Symmetrize away rounding so that Cholesky sees an exactly symmetric matrix.
    let c = (c + c.transpose()) * T::of(0.5);
    Ok(TaskSpaceModel {
        c,
        d,
        e,
        jacobian,
        lengths,
    })
}

/// The joint-space model at `(q, q̇)`. Errors: non-finite input, singular Jacobian.
pub fn joint_space_model<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
) -> Result<JointSpaceModel<T>> {
    let t = task_space_model(machine, q, qd)?;
    crate::kinematics::jacobian::check_regular(&t.jacobian)?;
    let singular = || Error::Singular {
        determinant: t.jacobian.determinant().to_f64(),
    };
    let j_inv = t.jacobian.try_inverse().ok_or_else(singular)?;
    let j_inv_t = j_inv.transpose();
    // J̇_l q̇ is the leg acceleration at zero pose acceleration.
    let jdot_qd = leg_motion(machine, q, qd, &Vector3::zeros()).length_acceleration;
    let a = j_inv_t * t.c * j_inv;
    let b = j_inv_t * (t.d - t.c * (j_inv * jdot_qd));
    let g = j_inv_t * t.e;
    if a.iter()
        .chain(b.iter())
        .chain(g.iter())
        .all(|x| x.is_finite())
    {
        Ok(JointSpaceModel { a, b, g })
    } else {
        Err(singular())
    }
}

impl<T: Real> TaskSpaceModel<T> {
    /// Accelerations `q̈` produced by actuator forces `leg_force` (N) and an
    /// external wrench. Errors: a mass matrix that is not positive definite
    /// (reported as singular), non-finite input.
    pub fn acceleration(
        &self,
        leg_force: &Vector3<T>,
        wrench: &Wrench<T>,
        beta: T,
    ) -> Result<Vector3<T>> {
        if !wrench.is_finite() {
            return Err(Error::NonFinite { input: "wrench" });
        }
        self.acceleration_generalized(leg_force, &wrench.generalized(beta))
    }

    /// Accelerations under actuator forces and an external generalized force
    /// on `q` (e.g. a contact modelled in pose space, (3.55)).
    pub fn acceleration_generalized(
        &self,
        leg_force: &Vector3<T>,
        external: &Vector3<T>,
    ) -> Result<Vector3<T>> {
        ensure_finite(leg_force, "forces")?;
        ensure_finite(external, "external force")?;
        let rhs = self.jacobian.transpose() * leg_force + external - self.d - self.e;
        let chol = self.c.cholesky().ok_or_else(|| Error::Singular {
            determinant: self.c.determinant().to_f64(),
        })?;
        Ok(chol.solve(&rhs))
    }
}

/// Forward dynamics: `q̈` at `(q, q̇)` under actuator forces `leg_force` (N)
/// and an external wrench.
pub fn forward_dynamics<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
    leg_force: &Vector3<T>,
    wrench: &Wrench<T>,
) -> Result<Vector3<T>> {
    task_space_model(machine, q, qd)?.acceleration(leg_force, wrench, q.beta())
}
