//! Kinematics of the 3RPS machine (thesis §2.2–2.3, §2.6).
//!
//! * [`inverse`]: pose → leg vectors, lengths, unit vectors (2.5)–(2.6), with a
//!   checked form against the stroke and TOW limits.
//! * [`jacobian`]: the exact length Jacobian dl/dq with the Euler-rate map,
//!   its determinant and condition number, and the platform and link
//!   Jacobians of (2.55)–(2.62).
//! * [`motion`]: ball-joint and leg velocity/acceleration kinematics (2.7)–(2.13).
//! * [`forward`]: Newton-Raphson forward kinematics (2.21)–(2.26).
//! * [`workspace`]: the z range reachable for each (α, β) (2.6, Fig. 2.22).
//! * [`types`]: [`Pose`] and [`LegLengths`], distinct types over nalgebra.
//! * [`exact`]: the exact 3-RPS model with parasitic x, y, γ motion, behind
//!   the same [`KinematicModel`] interface.
//!
//! Controllers and the simulator only need "pose → lengths, Jacobian, forward
//! kinematics"; they see it through [`KinematicModel`], so another mechanism
//! model can take the thesis model's place without touching them.
//!
//! Pose `q = (z, α, β)`: z in m, α and β in rad; the platform centre is at
//! `t = (0, 0, z)` and its orientation is `R = R_y(β)·R_x(α)` (thesis (2.5)
//! with the z-rotation θ = 0).
//!
//! Inverse kinematics, and forward kinematics back from the lengths, for either model:
//!
//! ```
//! use rps3_core::kinematics::{exact::{AnyModel, ExactModel}, ForwardOptions, KinematicModel, Pose};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let q = Pose::new(0.27, 0.1, -0.05);
//! for model in [AnyModel::default(), AnyModel::Exact(ExactModel::default())] {
//!     let l = model.lengths(&m, &q)?;
//!     let back = model.forward(&m, &l, &m.home_pose(), &ForwardOptions::default())?;
//!     assert!((back.pose - q).norm() < 1e-12);
//! }
//! # Ok::<(), rps3_core::Error>(())
//! ```

pub mod exact;
pub mod forward;
pub mod inverse;
pub mod jacobian;
pub mod motion;
pub mod types;
pub mod workspace;

pub use forward::{forward_kinematics, forward_step_certified, ForwardOptions, ForwardSolution};
pub use inverse::{check_lengths, check_pose, inverse_kinematics, leg_lengths, LegGeometry};
pub use jacobian::{
    angular_velocity_map, condition_number, length_jacobian, link_jacobians,
    thesis_length_jacobian, JacobianForm, LinkJacobians,
};
pub use motion::{leg_motion, LegMotion, PlatformMotion};
pub use workspace::{z_range, ZRange};

use crate::error::ensure_finite;
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

pub use types::{LegLengths, Pose};

/// The unit vector of the z coordinate in pose space, `(1, 0, 0)`: a
/// pose-space direction (in `q = (z, α, β)` z is the *first* component).
pub fn pose_z_axis<T: Real>() -> Vector3<T> {
    Vector3::x()
}

/// What controllers and simulators need of a mechanism model.
///
/// The model carries no state of its own beyond its parameters; the
/// [`Machine`] is passed in so that one model value serves many machines.
///
/// Every method is fallible: a model that cannot evaluate a pose (the exact
/// model's constraint solve fails, an input is non-finite, the result
/// overflows) says so with a typed error; no NaN is ever returned as a value.
pub trait KinematicModel<T: Real = f64> {
    /// Leg lengths at pose `q`, m (pure geometry, no limit checks).
    /// Errors: non-finite `q` or result, a failed model solve.
    fn lengths(&self, machine: &Machine<T>, q: &Pose<T>) -> crate::Result<LegLengths<T>>;

    /// Exact Jacobian `∂l/∂q` at `q` (rows: legs; columns: z, α, β).
    fn jacobian(&self, machine: &Machine<T>, q: &Pose<T>) -> crate::Result<Matrix3<T>>;

    /// Both at once; models override it to share the geometry (forward
    /// kinematics needs both every iteration).
    fn lengths_and_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
    ) -> crate::Result<(LegLengths<T>, Matrix3<T>)> {
        Ok((self.lengths(machine, q)?, self.jacobian(machine, q)?))
    }

    /// Leg lengths at `q`, and the Jacobian there only if `wanted(&lengths)`
    /// says so. Forward kinematics needs the Jacobian only for another Newton
    /// step, so the converged iterate skips it; models that share work
    /// between the two (the thesis model's leg geometry) override this.
    fn lengths_then_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
        wanted: &mut dyn FnMut(&LegLengths<T>) -> bool,
    ) -> crate::Result<(LegLengths<T>, Option<Matrix3<T>>)> {
        let l = self.lengths(machine, q)?;
        if wanted(&l) {
            Ok((l, Some(self.jacobian(machine, q)?)))
        } else {
            Ok((l, None))
        }
    }

    /// A bound of the lengths' second-order remainder along a step from
    /// `q`: `|l(q + Δ) − l(q) − J(q)·Δ|` (Euclidean over the legs) for every
    /// `Δ` with `|Δ| ≤ step` (one Euclidean norm over z in m and the angles
    /// in rad), given `lengths = l(q)`; `None` where the model knows none
    /// (the default). [`forward_step_certified`] accepts a Newton step whose
    /// remainder alone proves convergence without evaluating the lengths
    /// there once more.
    fn step_remainder(&self, machine: &Machine<T>, lengths: &LegLengths<T>, step: T) -> Option<T> {
        let _ = (machine, lengths, step);
        None
    }

    /// Forward kinematics: the pose with leg lengths `lengths`, by
    /// Newton-Raphson from `guess` (see [`forward_kinematics`]).
    fn forward(
        &self,
        machine: &Machine<T>,
        lengths: &LegLengths<T>,
        guess: &Pose<T>,
        options: &ForwardOptions<T>,
    ) -> crate::Result<ForwardSolution<T>> {
        forward_kinematics(self, machine, lengths, guess, options)
    }
}

/// Checked inverse kinematics for any model: `Ok(lengths)` if `q` is finite,
/// inside the TOW, and every leg inside its stroke; otherwise the first fault.
pub fn checked_lengths<T: Real, K: KinematicModel<T> + ?Sized>(
    model: &K,
    machine: &Machine<T>,
    q: &Pose<T>,
) -> crate::Result<LegLengths<T>> {
    check_pose(machine, q)?;
    let lengths = model.lengths(machine, q)?;
    check_lengths(machine, &lengths)?;
    Ok(lengths)
}

/// The thesis's model: the platform centre moves along z only and the
/// orientation is `R_y(β)·R_x(α)`; parasitic x, y, γ motion is neglected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ThesisModel;

impl ThesisModel {
    /// `f` of the leg geometry at a finite pose with finite lengths, without
    /// its unit vectors (`f` calls [`LegGeometry::fill_units`] when it needs
    /// a Jacobian). Finite pose and lengths make a finite Jacobian (its rows
    /// are unit vectors, or zero, against bounded arms), so nothing else
    /// needs a check. (A closure, not a returned geometry: the geometry is
    /// large and stays where it is.)
    #[inline]
    fn with_checked_geometry<T: Real, R>(
        machine: &Machine<T>,
        q: &Pose<T>,
        f: impl FnOnce(&mut LegGeometry<T>) -> R,
    ) -> crate::Result<R> {
        ensure_finite(q, "pose")?;
        let mut geometry = LegGeometry::without_units(machine, q);
        ensure_finite(&geometry.length, "lengths")?;
        Ok(f(&mut geometry))
    }
}

/// The Jacobian of a geometry from [`LegGeometry::without_units`].
#[inline]
fn jacobian_of<T: Real>(g: &mut LegGeometry<T>) -> Matrix3<T> {
    g.fill_units();
    jacobian::length_jacobian_of(g)
}

impl<T: Real> KinematicModel<T> for ThesisModel {
    #[inline]
    fn lengths(&self, machine: &Machine<T>, q: &Pose<T>) -> crate::Result<LegLengths<T>> {
        Self::with_checked_geometry(machine, q, |g| g.length)
    }

    #[inline]
    fn jacobian(&self, machine: &Machine<T>, q: &Pose<T>) -> crate::Result<Matrix3<T>> {
        Self::with_checked_geometry(machine, q, jacobian_of)
    }

    #[inline]
    fn lengths_and_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
    ) -> crate::Result<(LegLengths<T>, Matrix3<T>)> {
        Self::with_checked_geometry(machine, q, |g| (g.length, jacobian_of(g)))
    }

    #[inline]
    fn lengths_then_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
        wanted: &mut dyn FnMut(&LegLengths<T>) -> bool,
    ) -> crate::Result<(LegLengths<T>, Option<Matrix3<T>>)> {
        // The units (for the Jacobian) only when another step follows.
        Self::with_checked_geometry(machine, q, |g| {
            let j = wanted(&g.length).then(|| jacobian_of(g));
            (g.length, j)
        })
    }

    /// Along a unit direction `d` of `(z, α, β)` the leg vector
    /// `vᵢ = R(α, β)·aᵢ + z·e_z − bᵢ` (2.6) has `|vᵢ'| ≤ |d_z| + a(|d_α| + |d_β|)
    /// ≤ g = √(1 + 2a²)` and `|vᵢ''| ≤ a(|d_α| + |d_β|)² ≤ 2a`, `a` the largest
    /// `|aᵢ|` (each factor of `R = R_y(β)·R_x(α)` and of its derivatives has
    /// operator norm 1), so `lᵢ = |vᵢ|` has `lᵢ'' ≤ |vᵢ''| + |vᵢ'|²/lᵢ`, with
    /// `lᵢ ≥ min l(q) − g·step` along the step; Taylor's remainder is
    /// `½·lᵢ''·step²` per leg, `√3` times that over the three. With `x =
    /// g·step/min l ≤ ½` (else `None`), `1/(min l − g·step) ≤ (1 + 2x)/min l`:
    /// the one division is of the lengths alone, which a caller has before
    /// the step (it then leaves the step's chain of dependent operations).
    fn step_remainder(&self, machine: &Machine<T>, lengths: &LegLengths<T>, step: T) -> Option<T> {
        let [a1, a2, a3] = machine.platform_joint.map(|a| a.norm_squared());
        let a2max = a1.max(a2).max(a3);
        let g2 = T::one() + T::of(2.0) * a2max;
        let inverse = T::one() / lengths.amin();
        let x = g2.sqrt() * step * inverse;
        if !(inverse > T::zero() && x <= T::of(0.5)) {
            return None;
        }
        let m = g2 * inverse * (T::one() + T::of(2.0) * x) + T::of(2.0) * a2max.sqrt();
        Some(T::of(0.5 * 1.732_050_807_568_877_2) * m * step * step)
    }
}
