//! The exact 3-RPS model with parasitic motion.
//!
//! The thesis's model moves the platform centre along z only and ignores the
//! revolute base joints. On the real 3-RPS each base joint is a revolute
//! joint whose axis `uᵢ` ([`Machine::revolute_axis`]) lies in the base plane
//! (tangent to the base circle by design; a calibration identifies the built
//! machine's), so the leg — and its ball joint — stays in the plane through
//! `bᵢ` normal to `uᵢ`:
//!
//! `gᵢ = uᵢ · (t + R aᵢ − bᵢ) = 0`,  i = 1, 2, 3,
//!
//! with `t = (x, y, z)` and the full orientation of (2.5),
//! `R = R_z(γ) R_y(β) R_x(α)`. For given independent coordinates
//! `q = (z, α, β)` the three constraints fix the dependent, parasitic
//! coordinates `s = (x, y, γ)`; they are solved by Newton's method from
//! `s = 0` (the exact answer at zero tilt).
//!
//! The length Jacobian with respect to `q` goes through the constraint
//! solution (implicit function theorem):
//! `dl/dq = ∂l/∂q + ∂l/∂s · ds/dq`, `ds/dq = −(∂g/∂s)⁻¹ ∂g/∂q`.
//! Forward kinematics is the same Newton-Raphson on `q` as for the thesis
//! model ([`super::forward_kinematics`]), with this model's lengths and Jacobian.
//!
//! A convention-free check: for tangent axes the parasitic displacement has
//! magnitude `|(x, y)| = (h/2)(1 − cos α cos β)`, h the platform joint radius.
//!
//! The parasitic motion: the platform centre moves sideways by `(h/2)(1 − cos α cos β)` (tangent axes):
//!
//! ```
//! use rps3_core::kinematics::{exact::ExactModel, Pose};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let (a, b) = (0.1, -0.05);
//! let full = ExactModel::default().solve(&m, &Pose::new(0.27, a, b))?;
//! let h = m.platform_joint[0].norm();
//! let sideways = full.position.xy().norm();
//! assert!((sideways - 0.5 * h * (1.0 - f64::cos(a) * f64::cos(b))).abs() < 1e-12);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{KinematicModel, LegLengths, Pose};
use crate::error::{ensure_finite, Error, Result};
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::{Matrix3, RowVector3, Vector3};

/// The exact 3-RPS kinematic model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactModel {
    /// Constraint residual tolerance of the inner Newton solve (m).
    pub tolerance: f64,
    /// Iteration cap of the inner solve.
    pub max_iterations: u32,
}

impl Default for ExactModel {
    fn default() -> Self {
        Self {
            tolerance: 1e-15,
            max_iterations: 30,
        }
    }
}

/// Full pose of the exact model at independent coordinates `q`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullPose<T: Real = f64> {
    /// Platform centre `t = (x, y, z)`, m.
    pub position: Vector3<T>,
    /// `(α, β, γ)`, rad: `R = R_z(γ) R_y(β) R_x(α)`.
    pub orientation: Vector3<T>,
    /// The rotation matrix.
    pub rotation: Matrix3<T>,
    /// Largest constraint residual `|gᵢ|` at the solution, m.
    pub residual: T,
    /// Inner Newton iterations used.
    pub iterations: u32,
}

impl<T: Real> FullPose<T> {
    /// `(x, y, z, α, β, γ)`.
    pub fn as_array(&self) -> [T; 6] {
        let (p, o) = (self.position, self.orientation);
        [p.x, p.y, p.z, o.x, o.y, o.z]
    }

    /// A point fixed to the platform at `offset` (platform coordinates), in base coordinates.
    pub fn point(&self, offset: &Vector3<T>) -> Vector3<T> {
        self.position + self.rotation * offset
    }
}

fn rx<T: Real>(a: T) -> Matrix3<T> {
    let (s, c) = a.sincos();
    let (o, i) = (T::zero(), T::one());
    Matrix3::new(i, o, o, o, c, -s, o, s, c)
}

fn ry<T: Real>(b: T) -> Matrix3<T> {
    let (s, c) = b.sincos();
    let (o, i) = (T::zero(), T::one());
    Matrix3::new(c, o, s, o, i, o, -s, o, c)
}

fn rz<T: Real>(g: T) -> Matrix3<T> {
    let (s, c) = g.sincos();
    let (o, i) = (T::zero(), T::one());
    Matrix3::new(c, -s, o, s, c, o, o, o, i)
}

/// Per-leg quantities at a full pose: ball-joint position derivatives.
struct Partials<T: Real> {
    /// `∂Sᵢ/∂(z, α, β)` as columns.
    dq: [Matrix3<T>; 3],
    /// `∂Sᵢ/∂(x, y, γ)` as columns.
    ds: [Matrix3<T>; 3],
    /// Leg vectors `Sᵢ − bᵢ`.
    leg: [Vector3<T>; 3],
}

impl ExactModel {
    /// The machine's three revolute axes ([`Machine::revolute_axis`]),
    /// normalized (a zero axis stays zero).
    fn axes<T: Real>(machine: &Machine<T>) -> [Vector3<T>; 3] {
        machine.revolute_axis.map(|u| {
            let n = u.norm();
            if n > T::zero() {
                u / n
            } else {
                u
            }
        })
    }

    /// The inner solve's tolerance in `T`: the setting, raised to the scalar's resolution.
    fn tolerance<T: Real>(&self) -> T {
        T::of(self.tolerance).max(T::resolution(T::of(0.35)))
    }

    fn partials<T: Real>(machine: &Machine<T>, q: &Pose<T>, s: &Vector3<T>) -> Partials<T> {
        let (a, b, g) = (q[1], q[2], s[2]);
        let (mx, my, mz) = (rx(a), ry(b), rz(g));
        let r = mz * my * mx;
        let t = Vector3::new(s.x, s.y, q.z());
        let ex = Vector3::<T>::x().cross_matrix();
        let ey = Vector3::<T>::y().cross_matrix();
        let ez = Vector3::<T>::z().cross_matrix();
        let d_alpha = mz * my * mx * ex;
        let d_beta = mz * my * ey * mx;
        let d_gamma = ez * r;
        let leg = |ai: Vector3<T>, bi: &Vector3<T>| {
            (
                t + r * ai - bi,
                Matrix3::from_columns(&[Vector3::z(), d_alpha * ai, d_beta * ai]),
                Matrix3::from_columns(&[Vector3::x(), Vector3::y(), d_gamma * ai]),
            )
        };
        let (a, b) = (&machine.platform_joint, &machine.base_joint);
        let [p1, p2, p3] = [leg(a[0], &b[0]), leg(a[1], &b[1]), leg(a[2], &b[2])];
        Partials {
            dq: [p1.1, p2.1, p3.1],
            ds: [p1.2, p2.2, p3.2],
            leg: [p1.0, p2.0, p3.0],
        }
    }

    /// Solve the constraints for the parasitic coordinates at `q`.
    /// Errors: non-finite `q`, a singular constraint Jacobian, no convergence.
    pub fn solve<T: Real>(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<FullPose<T>> {
        ensure_finite(q, "pose")?;
        let u = Self::axes(machine);
        let mut s = Vector3::zeros();
        let mut iterations = 0;
        loop {
            let p = Self::partials(machine, q, &s);
            let g = Vector3::new(
                u[0].dot(&p.leg[0]),
                u[1].dot(&p.leg[1]),
                u[2].dot(&p.leg[2]),
            );
            let residual = g.amax();
            if !residual.is_finite() {
                return Err(Error::Diverged {
                    iterations,
                    residual: residual.to_f64(),
                });
            }
            let tolerance = self.tolerance::<T>();
            if residual <= tolerance || (iterations > 0 && iterations >= self.max_iterations) {
                if residual > T::of(1e3) * tolerance.max(T::of(1e-15)) {
                    return Err(Error::NotConverged {
                        iterations,
                        residual: residual.to_f64(),
                    });
                }
                let rotation = rz(s.z) * ry(q.beta()) * rx(q.alpha());
                return Ok(FullPose {
                    position: Vector3::new(s.x, s.y, q.z()),
                    orientation: Vector3::new(q.alpha(), q.beta(), s.z),
                    rotation,
                    residual,
                    iterations,
                });
            }
            let row = |ui: &Vector3<T>, ds: &Matrix3<T>| {
                RowVector3::new(
                    ui.dot(&ds.column(0)),
                    ui.dot(&ds.column(1)),
                    ui.dot(&ds.column(2)),
                )
            };
            let gs = Matrix3::from_rows(&[
                row(&u[0], &p.ds[0]),
                row(&u[1], &p.ds[1]),
                row(&u[2], &p.ds[2]),
            ]);
            // Closed-form 3×3 inverse (cofactors): no LU, no panic path.
            let step = gs
                .try_inverse()
                .map(|inv| inv * g)
                .ok_or_else(|| Error::Singular {
                    determinant: gs.determinant().to_f64(),
                })?;
            s -= step;
            iterations += 1;
        }
    }

    /// Full pose `(x, y, z, α, β, γ)` at `q`.
    pub fn full_pose<T: Real>(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<FullPose<T>> {
        self.solve(machine, q)
    }

    /// Leg lengths and exact `dl/dq` at `q`.
    pub fn try_lengths_and_jacobian<T: Real>(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
    ) -> Result<(LegLengths<T>, Matrix3<T>)> {
        let fp = self.solve(machine, q)?;
        let s = Vector3::new(fp.position.x, fp.position.y, fp.orientation.z);
        let p = Self::partials(machine, q, &s);
        let u = Self::axes(machine);
        // One leg's length and rows of ∂l/∂q, ∂l/∂s, ∂g/∂q, ∂g/∂s.
        let leg = |leg: &Vector3<T>, dq: &Matrix3<T>, ds: &Matrix3<T>, ui: &Vector3<T>| {
            let l = leg.norm();
            let n = if l > T::zero() {
                leg / l
            } else {
                Vector3::zeros()
            };
            let rows = (
                n.transpose() * dq,
                n.transpose() * ds,
                ui.transpose() * dq,
                ui.transpose() * ds,
            );
            (l, rows)
        };
        let [(l1, r1), (l2, r2), (l3, r3)] = [
            leg(&p.leg[0], &p.dq[0], &p.ds[0], &u[0]),
            leg(&p.leg[1], &p.dq[1], &p.ds[1], &u[1]),
            leg(&p.leg[2], &p.dq[2], &p.ds[2], &u[2]),
        ];
        let lengths = Vector3::new(l1, l2, l3);
        let lq = Matrix3::from_rows(&[r1.0, r2.0, r3.0]);
        let ls = Matrix3::from_rows(&[r1.1, r2.1, r3.1]);
        let gq = Matrix3::from_rows(&[r1.2, r2.2, r3.2]);
        let gs = Matrix3::from_rows(&[r1.3, r2.3, r3.3]);
        let ds_dq = gs
            .try_inverse()
            .map(|inv| inv * gq)
            .ok_or_else(|| Error::Singular {
                determinant: gs.determinant().to_f64(),
            })?;
        let jacobian = lq - ls * ds_dq;
        if !(lengths.iter().chain(jacobian.iter()).all(|x| x.is_finite())) {
            return Err(Error::NonFinite {
                input: "exact-model lengths",
            });
        }
        Ok((LegLengths::from_vector(lengths), jacobian))
    }
}

impl<T: Real> KinematicModel<T> for ExactModel {
    fn lengths(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<LegLengths<T>> {
        Ok(self.try_lengths_and_jacobian(machine, q)?.0)
    }

    fn jacobian(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<Matrix3<T>> {
        Ok(self.try_lengths_and_jacobian(machine, q)?.1)
    }

    fn lengths_and_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
    ) -> Result<(LegLengths<T>, Matrix3<T>)> {
        self.try_lengths_and_jacobian(machine, q)
    }
}

/// Either kinematic model, chosen at run time (the Python layer's `model=`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyModel {
    /// The thesis's model (default everywhere).
    Thesis(super::ThesisModel),
    /// The exact 3-RPS model.
    Exact(ExactModel),
}

impl Default for AnyModel {
    fn default() -> Self {
        AnyModel::Thesis(super::ThesisModel)
    }
}

impl AnyModel {
    /// Full pose `(x, y, z, α, β, γ)` of either model (the thesis model's
    /// parasitic part is zero).
    pub fn full_pose<T: Real>(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<FullPose<T>> {
        match self {
            AnyModel::Exact(e) => e.full_pose(machine, q),
            AnyModel::Thesis(_) => {
                let [x, y, z, alpha, beta, gamma] = self.full_coordinates(machine, q)?;
                Ok(FullPose {
                    position: Vector3::new(x, y, z),
                    orientation: Vector3::new(alpha, beta, gamma),
                    rotation: super::inverse::rotation(alpha, beta),
                    residual: T::zero(),
                    iterations: 0,
                })
            }
        }
    }

    /// The coordinates `(x, y, z, α, β, γ)` of [`AnyModel::full_pose`]
    /// without its rotation matrix (which the thesis model's zero parasitic
    /// part would otherwise compute only for it).
    pub fn full_coordinates<T: Real>(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<[T; 6]> {
        match self {
            AnyModel::Exact(e) => Ok(e.full_pose(machine, q)?.as_array()),
            AnyModel::Thesis(_) => {
                ensure_finite(q, "pose")?;
                Ok([T::zero(), T::zero(), q[0], q[1], q[2], T::zero()])
            }
        }
    }
}

impl<T: Real> KinematicModel<T> for AnyModel {
    #[inline]
    fn lengths(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<LegLengths<T>> {
        match self {
            AnyModel::Thesis(m) => m.lengths(machine, q),
            AnyModel::Exact(m) => m.lengths(machine, q),
        }
    }

    #[inline]
    fn jacobian(&self, machine: &Machine<T>, q: &Pose<T>) -> Result<Matrix3<T>> {
        match self {
            AnyModel::Thesis(m) => m.jacobian(machine, q),
            AnyModel::Exact(m) => m.jacobian(machine, q),
        }
    }

    #[inline]
    fn lengths_and_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
    ) -> Result<(LegLengths<T>, Matrix3<T>)> {
        match self {
            AnyModel::Thesis(m) => m.lengths_and_jacobian(machine, q),
            AnyModel::Exact(m) => KinematicModel::<T>::lengths_and_jacobian(m, machine, q),
        }
    }

    #[inline]
    fn lengths_then_jacobian(
        &self,
        machine: &Machine<T>,
        q: &Pose<T>,
        wanted: &mut dyn FnMut(&LegLengths<T>) -> bool,
    ) -> Result<(LegLengths<T>, Option<Matrix3<T>>)> {
        match self {
            AnyModel::Thesis(m) => m.lengths_then_jacobian(machine, q, wanted),
            AnyModel::Exact(m) => m.lengths_then_jacobian(machine, q, wanted),
        }
    }

    #[inline]
    fn step_remainder(&self, machine: &Machine<T>, lengths: &LegLengths<T>, step: T) -> Option<T> {
        match self {
            AnyModel::Thesis(m) => m.step_remainder(machine, lengths, step),
            AnyModel::Exact(m) => m.step_remainder(machine, lengths, step),
        }
    }
}
