//! The identified leg model (3.26) and its exact zero-order-hold discretization.
//!
//! `L(s) = (0.1479 s² + 3.161 s + 297.8) / (s³ + 18.79 s² + 1142 s + 651.2)`
//! maps the drive's control signal (the thesis's command unit, "u") to the
//! leg displacement from its start length. The thesis's output is in mm; here
//! the numerator is scaled by 1e-3 once so the output is in m. The DC gain is
//! 0.457 mm/u (4.57e-4 m/u): a type-0 plant, which is why the thesis needs the
//! integral terms.
//!
//! Realization: controllable canonical form
//! `ẋ = A x + B u`, `y = C x` with `x = (x₁, ẋ₁, ẍ₁)`; discretization:
//! `exp([[A, B], [0, 0]]·T) = [[A_d, B_d], [0, 1]]` (Van Loan), exact for a
//! piecewise-constant input.
//!
//! The thesis's leg transfer function, its DC gain in m per control unit:
//!
//! ```
//! use rps3_sim::actuator::{metres_per_control_unit, LegTransferFunction};
//! let leg = LegTransferFunction::thesis();
//! assert!((leg.dc_gain() - metres_per_control_unit()).abs() < 1e-15);
//! assert!((metres_per_control_unit() - 297.8 / 651.2 * 1e-3).abs() < 1e-15);
//! ```

use super::expm::expm;
use nalgebra::{Matrix3, Matrix4, RowVector3, Vector3};
use rps3_core::error::{Error, Result};

/// Thesis (3.26) numerator in mm/u: `b₂ s² + b₁ s + b₀`.
pub const THESIS_NUMERATOR_MM: [f64; 3] = [0.1479, 3.161, 297.8];
/// Thesis (3.26) monic denominator: `s³ + a₂ s² + a₁ s + a₀`.
pub const THESIS_DENOMINATOR: [f64; 3] = [18.79, 1142.0, 651.2];

/// A strictly proper third-order transfer function
/// `(b₂ s² + b₁ s + b₀)/(s³ + a₂ s² + a₁ s + a₀)`, output in m per control unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegTransferFunction {
    /// `[b₂, b₁, b₀]`, m/u.
    pub numerator: [f64; 3],
    /// `[a₂, a₁, a₀]`.
    pub denominator: [f64; 3],
}

/// The identified legs' drive conversion: metres of settled leg displacement
/// per control unit, the DC gain of (3.26). A position law's command (a leg
/// displacement, m) divided by it is the control signal these legs take; the
/// thesis's gains (control units per mm) times it are the laws' own.
pub fn metres_per_control_unit() -> f64 {
    LegTransferFunction::thesis().dc_gain()
}

impl LegTransferFunction {
    /// The thesis's identified leg (3.26), output in m.
    pub fn thesis() -> Self {
        let n = THESIS_NUMERATOR_MM;
        Self {
            numerator: [n[0] * 1e-3, n[1] * 1e-3, n[2] * 1e-3],
            denominator: THESIS_DENOMINATOR,
        }
    }

    /// The same leg `factor` times slower (s → s·factor, DC gain kept): a way
    /// to model a leg that settles slower, like the thesis's leg 2 (Table 4.1).
    pub fn slowed(&self, factor: f64) -> Self {
        let [b2, b1, b0] = self.numerator;
        let [a2, a1, a0] = self.denominator;
        let k = factor;
        // Divide num and den by k³ after substituting s → k s.
        Self {
            numerator: [b2 / k, b1 / (k * k), b0 / (k * k * k)],
            denominator: [a2 / k, a1 / (k * k), a0 / (k * k * k)],
        }
    }

    /// Steady-state gain `b₀/a₀`, m/u.
    pub fn dc_gain(&self) -> f64 {
        self.numerator[2] / self.denominator[2]
    }

    /// Continuous state-space matrices (A, B, C) in controllable canonical form.
    pub fn state_space(&self) -> (Matrix3<f64>, Vector3<f64>, RowVector3<f64>) {
        let [a2, a1, a0] = self.denominator;
        let [b2, b1, b0] = self.numerator;
        let a = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -a0, -a1, -a2);
        (a, Vector3::new(0.0, 0.0, 1.0), RowVector3::new(b0, b1, b2))
    }

    /// Exact zero-order-hold discretization at period `dt` (s).
    /// Errors: non-positive or non-finite `dt`, non-finite coefficients.
    pub fn discretize(&self, dt: f64) -> Result<DiscreteLeg> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        let finite = self
            .numerator
            .iter()
            .chain(self.denominator.iter())
            .all(|x| x.is_finite());
        if !finite {
            return Err(Error::NonFinite {
                input: "transfer function",
            });
        }
        let (a, b, c) = self.state_space();
        let mut m = Matrix4::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(a * dt));
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(b * dt));
        let e = expm(&m).ok_or(Error::NonFinite {
            input: "transfer function",
        })?;
        Ok(DiscreteLeg {
            ad: e.fixed_view::<3, 3>(0, 0).into_owned(),
            bd: e.fixed_view::<3, 1>(0, 3).into_owned(),
            c,
            dt,
        })
    }
}

impl Default for LegTransferFunction {
    fn default() -> Self {
        Self::thesis()
    }
}

/// The discretized leg: `x[k+1] = A_d x[k] + B_d u[k]`, `y[k] = C x[k]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteLeg {
    /// State transition `A_d = e^{A T}`.
    pub ad: Matrix3<f64>,
    /// Input matrix `B_d = ∫₀ᵀ e^{A τ} dτ · B`.
    pub bd: Vector3<f64>,
    /// Output row `C` (m per state unit).
    pub c: RowVector3<f64>,
    /// Period T, s.
    pub dt: f64,
}

impl DiscreteLeg {
    /// Displacement (m) of the leg in state `x`.
    pub fn output(&self, x: &Vector3<f64>) -> f64 {
        (self.c * x)[0]
    }

    /// Next state under control `u` held over one period.
    pub fn step(&self, x: &Vector3<f64>, u: f64) -> Vector3<f64> {
        self.ad * x + self.bd * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ZOH is exact: compare with a fine RK4 integration of the continuous model
    /// under a piecewise-constant input.
    #[test]
    fn zoh_matches_fine_step_integration() {
        let tf = LegTransferFunction::thesis();
        let (a, b, _) = tf.state_space();
        for dt in [0.01, 0.001, 0.05] {
            let d = tf.discretize(dt).unwrap();
            let mut xd = Vector3::zeros();
            let mut xc = Vector3::zeros();
            let sub = 2000;
            let h = dt / sub as f64;
            for k in 0..40 {
                let u = ((k * 7919) % 13) as f64 - 6.0;
                xd = d.step(&xd, u);
                for _ in 0..sub {
                    let f = |x: &Vector3<f64>| a * x + b * u;
                    let k1 = f(&xc);
                    let k2 = f(&(xc + k1 * (h / 2.0)));
                    let k3 = f(&(xc + k2 * (h / 2.0)));
                    let k4 = f(&(xc + k3 * h));
                    xc += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
                }
                assert!(
                    (d.output(&xd) - d.output(&xc)).abs()
                        < 1e-10 * (1.0 + d.output(&xc).abs()) * 1e3
                );
            }
        }
    }

    #[test]
    fn step_response_settles_at_dc_gain() {
        let tf = LegTransferFunction::thesis();
        assert!((tf.dc_gain() - 297.8e-3 / 651.2).abs() < 1e-15);
        let d = tf.discretize(0.01).unwrap();
        let mut x = Vector3::zeros();
        for _ in 0..3000 {
            x = d.step(&x, 1.0);
        }
        assert!((d.output(&x) - tf.dc_gain()).abs() < 1e-9);
        let slow = tf.slowed(2.0);
        assert!((slow.dc_gain() - tf.dc_gain()).abs() < 1e-15);
    }

    #[test]
    fn bad_period_is_rejected() {
        let tf = LegTransferFunction::thesis();
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
            assert_eq!(
                tf.discretize(dt),
                Err(Error::InvalidParameter { name: "dt" })
            );
        }
    }
}
