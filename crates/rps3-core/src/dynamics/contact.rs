//! The compliant contact model, thesis (3.55)–(3.58).
//!
//! A frictionless elastic surface in pose space: normal `n_c` (unit), rest
//! point `r_o`, stiffness `k_f`, `K_f = k_f n_c n_cᵀ`. The environment lies on
//! the side `n_c` points to; with penetration `δ = n_c·(r − r_o) > 0` the
//! machine presses on it with `f = K_f (r − r_o) = k_f δ n_c` (3.55), and
//! feels `−f`. Away from the surface (`δ ≤ 0`) there is no force: contact is
//! one-sided. As in the thesis, `r = (z, α, β)`, so for a normal with α or β
//! components the force has N·m parts; the common case is `n_c = e_z`.
//!
//! A stiff surface under the platform pushes back in proportion to the penetration:
//!
//! ```
//! use rps3_core::dynamics::ContactSurface;
//! use rps3_core::kinematics::{pose_z_axis, Pose};
//! let surface: ContactSurface = ContactSurface::new(pose_z_axis(), Pose::new(0.27, 0.0, 0.0), 2e4)?;
//! let away = Pose::new(0.26, 0.0, 0.0);
//! assert!(surface.penetration(&away) < 0.0 && surface.force(&away).norm() == 0.0);
//! let f = surface.force(&Pose::new(0.2701, 0.0, 0.0));
//! assert!((f.norm() - 2e4 * 1e-4).abs() < 1e-6);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::kinematics::Pose;
use crate::scalar::Real;
use nalgebra::Vector3;

/// An elastic surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSurface<T: Real = f64> {
    /// Unit normal `n_c` in pose coordinates, pointing into the environment.
    pub normal: Vector3<T>,
    /// Rest (undeformed) point `r_o`.
    pub rest: Pose<T>,
    /// Stiffness `k_f` (N/m along z).
    pub stiffness: T,
}

impl<T: Real> ContactSurface<T> {
    /// A surface; the normal is normalized. Errors: non-finite values, a zero
    /// normal, non-positive stiffness.
    pub fn new(normal: Vector3<T>, rest: Pose<T>, stiffness: T) -> Result<Self> {
        let finite =
            normal.iter().chain(rest.iter()).all(|x| x.is_finite()) && stiffness.is_finite();
        if !finite {
            return Err(Error::NonFinite {
                input: "contact surface",
            });
        }
        let n = normal.norm();
        if n <= T::zero() {
            return Err(Error::InvalidParameter {
                name: "contact normal",
            });
        }
        if stiffness <= T::zero() {
            return Err(Error::InvalidParameter {
                name: "contact stiffness",
            });
        }
        Ok(Self {
            normal: normal / n,
            rest,
            stiffness,
        })
    }

    /// Penetration `δ = n_c·(r − r_o)` (negative: free).
    pub fn penetration(&self, r: &Pose<T>) -> T {
        self.normal.dot(&(r - self.rest))
    }

    /// Force the machine exerts on the environment at `r` (zero when free).
    pub fn force(&self, r: &Pose<T>) -> Vector3<T> {
        let d = self.penetration(r);
        if d > T::zero() {
            self.normal * (self.stiffness * d)
        } else {
            Vector3::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hooke_law_along_the_normal_and_one_sided() {
        let s = ContactSurface::new(Vector3::new(2.0, 0.0, 0.0), Pose::new(0.27, 0.0, 0.0), 1e4)
            .unwrap();
        let f = s.force(&Pose::new(0.271, 0.1, -0.1));
        assert!((f - Vector3::new(10.0, 0.0, 0.0)).amax() < 1e-9);
        assert_eq!(s.force(&Pose::new(0.269, 0.0, 0.0)), Vector3::zeros());
        assert!(ContactSurface::new(Vector3::zeros(), Pose::default(), 1.0).is_err());
        assert!(ContactSurface::new(Vector3::z(), Pose::default(), -1.0).is_err());
    }
}
