//! The dynamic model in the forms control needs (thesis §3.5–3.6).
//!
//! * Joint space (3.44): `f = A(q)·q̈ + B(q, q̇) + G(q)` with `f` the actuator
//!   forces along the legs.
//! * Task space (3.46)–(3.49): `F = C(r)·r̈ + D(r, ṙ) + E(r)` with `r = q` and
//!   `F = (∂l/∂q)ᵀ f` the workspace force (2.42).
//! * Forward dynamics: `q̈ = C⁻¹·((∂l/∂q)ᵀ f + J_Pᵀ w − D − E)`.
//!
//! All are built from the virtual-work formulation (one source of truth):
//! `C` column k is the generalized force for `q̈ = e_k` without velocity and
//! gravity, `D` the one for `q̇` alone, `E` the one for gravity alone.
//! `A = J_l⁻ᵀ C`, `B = J_l⁻ᵀ D`, `G = J_l⁻ᵀ E`.

use super::virtual_work::generalized_actuator_force;
use super::Wrench;
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::Pose;
use crate::machine::Machine;
use nalgebra::{Matrix3, Vector3};

/// Task-space model `F = C·r̈ + D + E` (3.46)–(3.49), plus `∂l/∂q` at `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSpaceModel {
    /// Mass matrix `C(r)` (symmetric positive definite), kg and kg·m units per coordinate.
    pub c: Matrix3<f64>,
    /// Velocity (Coriolis and centripetal) term `D(r, ṙ)`.
    pub d: Vector3<f64>,
    /// Gravity term `E(r)`.
    pub e: Vector3<f64>,
    /// Length Jacobian `∂l/∂q` at `r`.
    pub jacobian: Matrix3<f64>,
}

/// Joint-space model `f = A·q̈ + B + G` (3.44).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpaceModel {
    /// `A(q) = J_l⁻ᵀ C(q)`.
    pub a: Matrix3<f64>,
    /// `B(q, q̇) = J_l⁻ᵀ D(q, q̇)`, N.
    pub b: Vector3<f64>,
    /// `G(q) = J_l⁻ᵀ E(q)`, N.
    pub g: Vector3<f64>,
}

/// The task-space model at `(q, q̇)`. Errors: non-finite input.
pub fn task_space_model(machine: &Machine, q: &Pose, qd: &Pose) -> Result<TaskSpaceModel> {
    ensure_finite(q, "pose")?;
    ensure_finite(qd, "velocity")?;
    let zero = Vector3::zeros();
    let none = Wrench::zero();
    let mut c = Matrix3::zeros();
    let mut jacobian = Matrix3::zeros();
    for k in 0..3 {
        let mut unit = Vector3::zeros();
        unit[k] = 1.0;
        let (col, j) = generalized_actuator_force(machine, q, &zero, &unit, &zero, &none);
        c.set_column(k, &col);
        jacobian = j;
    }
    // Symmetrize away rounding so that Cholesky sees an exactly symmetric matrix.
    let c = (c + c.transpose()) * 0.5;
    let (d, _) = generalized_actuator_force(machine, q, qd, &zero, &zero, &none);
    let (e, _) = generalized_actuator_force(machine, q, &zero, &zero, &machine.gravity, &none);
    Ok(TaskSpaceModel { c, d, e, jacobian })
}

/// The joint-space model at `(q, q̇)`. Errors: non-finite input, singular Jacobian.
pub fn joint_space_model(machine: &Machine, q: &Pose, qd: &Pose) -> Result<JointSpaceModel> {
    let t = task_space_model(machine, q, qd)?;
    let jt = t.jacobian.transpose();
    let lu = jt.lu();
    let singular = Error::Singular {
        determinant: t.jacobian.determinant(),
    };
    let a = lu.solve(&t.c).ok_or(singular)?;
    let b = lu.solve(&t.d).ok_or(singular)?;
    let g = lu.solve(&t.e).ok_or(singular)?;
    if a.iter()
        .chain(b.iter())
        .chain(g.iter())
        .all(|x| x.is_finite())
    {
        Ok(JointSpaceModel { a, b, g })
    } else {
        Err(singular)
    }
}

impl TaskSpaceModel {
    /// Accelerations `q̈` produced by actuator forces `leg_force` (N) and an
    /// external wrench. Errors: a mass matrix that is not positive definite
    /// (reported as singular), non-finite input.
    pub fn acceleration(
        &self,
        leg_force: &Vector3<f64>,
        wrench: &Wrench,
        beta: f64,
    ) -> Result<Pose> {
        ensure_finite(leg_force, "forces")?;
        if !wrench.is_finite() {
            return Err(Error::NonFinite { input: "wrench" });
        }
        let rhs =
            self.jacobian.transpose() * leg_force + wrench.generalized(beta) - self.d - self.e;
        let chol = self.c.cholesky().ok_or(Error::Singular {
            determinant: self.c.determinant(),
        })?;
        Ok(chol.solve(&rhs))
    }
}

/// Forward dynamics: `q̈` at `(q, q̇)` under actuator forces `leg_force` (N)
/// and an external wrench.
pub fn forward_dynamics(
    machine: &Machine,
    q: &Pose,
    qd: &Pose,
    leg_force: &Vector3<f64>,
    wrench: &Wrench,
) -> Result<Pose> {
    task_space_model(machine, q, qd)?.acceleration(leg_force, wrench, q[2])
}
