//! Forward kinematics by Newton-Raphson, thesis (2.21)–(2.26):
//! `q₍ₙ₊₁₎ = q₍ₙ₎ − (∂l/∂q)⁻¹·(l(q₍ₙ₎) − l_given)`.
//!
//! Works for any [`KinematicModel`]. The thesis iterates on the pose step;
//! here convergence is judged on the length residual `|l(q) − l_given|`
//! (Euclidean norm, m), which is what the measurement constrains. Servo use
//! warm-starts from the previous cycle's pose and converges in one or two
//! iterations.

use super::{KinematicModel, LegLengths, Pose};
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::check_lengths;
use crate::machine::Machine;
use nalgebra::Vector3;

/// Newton-Raphson settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardOptions {
    /// Converged when the length residual norm is at most this, m. The pose
    /// error is about `‖(∂l/∂q)⁻¹‖·tolerance` (≈ 50× in the thesis workspace),
    /// so the default 1e-14 m gives poses to ~1e-12; the floating-point floor
    /// of the residual is ~1e-16 m.
    pub tolerance: f64,
    /// Iteration cap (LinuxCNC's genhexkins uses 120).
    pub max_iterations: u32,
    /// Reject measured lengths outside the stroke before iterating.
    pub check_stroke: bool,
    /// Diverged when the residual exceeds this multiple of the starting residual.
    pub divergence_factor: f64,
    /// Singular when `|det ∂l/∂q|` falls below this (m²/rad² scale; the
    /// thesis machine has |det| ≈ 1e-2 in its workspace).
    pub min_determinant: f64,
}

impl Default for ForwardOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-14,
            max_iterations: 120,
            check_stroke: true,
            divergence_factor: 1e3,
            min_determinant: super::jacobian::MIN_DETERMINANT,
        }
    }
}

impl ForwardOptions {
    /// Servo settings: the defaults with an iteration cap of 8. A warm start
    /// from the previous cycle needs one or two iterations, so the cap bounds
    /// the worst-case cycle without ever acting in normal operation; reaching
    /// it is a fault ([`Error::NotConverged`]). Cold starts (a Python user's
    /// `forward_kinematics`) keep the generous default of 120.
    pub const fn servo() -> Self {
        Self {
            tolerance: 1e-14,
            max_iterations: 8,
            check_stroke: true,
            divergence_factor: 1e3,
            min_determinant: super::jacobian::MIN_DETERMINANT,
        }
    }
}

/// A converged forward-kinematics solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardSolution {
    /// The pose `(z, α, β)`.
    pub pose: Pose,
    /// Newton-Raphson updates taken (0 if the guess already satisfied the tolerance).
    pub iterations: u32,
    /// Final length residual norm, m.
    pub residual: f64,
}

/// Whether an iterate is still a pose the mechanism could have: platform
/// above the base and tilts below 90°. Anything else means the iteration ran off.
fn plausible(q: &Pose) -> bool {
    q.iter().all(|x| x.is_finite())
        && q[0] > 0.0
        && q[1].abs() < core::f64::consts::FRAC_PI_2
        && q[2].abs() < core::f64::consts::FRAC_PI_2
}

/// `x` in (−π, π].
fn wrap_angle(x: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    if x > -PI && x <= PI {
        return x; // every warm start from a plausible pose
    }
    let r = x - TAU * libm::floor((x + PI) / TAU);
    // floor puts exactly π at −π; keep the half-open interval's upper end.
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// Solve `model.lengths(q) = lengths` for `q` by Newton-Raphson from `guess`.
///
/// Errors: [`Error::NonFinite`] (lengths, guess, options),
/// [`Error::NonPositiveLength`], [`Error::StrokeLimit`] (when
/// `options.check_stroke`), [`Error::Singular`], [`Error::Diverged`],
/// [`Error::NotConverged`]. A success always carries a finite pose.
///
/// ```
/// use rps3_core::{Machine, kinematics::{forward_kinematics, leg_lengths, ForwardOptions, Pose, ThesisModel}};
/// let m = Machine::thesis();
/// let q = Pose::new(0.27, 0.1, -0.05);
/// let l = leg_lengths(&m, &q);
/// let sol = forward_kinematics(&ThesisModel, &m, &l, &m.home_pose(), &ForwardOptions::default())?;
/// assert!((sol.pose - q).norm() < 1e-12);
/// # Ok::<(), rps3_core::Error>(())
/// ```
pub fn forward_kinematics<K: KinematicModel + ?Sized>(
    model: &K,
    machine: &Machine,
    lengths: &LegLengths,
    guess: &Pose,
    options: &ForwardOptions,
) -> Result<ForwardSolution> {
    ensure_finite(lengths, "lengths")?;
    ensure_finite(guess, "guess")?;
    if !(options.tolerance >= 0.0 && options.tolerance.is_finite()) {
        return Err(Error::InvalidParameter { name: "tolerance" });
    }
    let factor_ok = options.divergence_factor.is_finite() && options.divergence_factor > 1.0;
    if !factor_ok || options.min_determinant.is_nan() || options.min_determinant < 0.0 {
        return Err(Error::InvalidParameter {
            name: "divergence_factor/min_determinant",
        });
    }
    for i in 0..3 {
        if lengths[i] <= 0.0 {
            return Err(Error::NonPositiveLength {
                leg: i + 1,
                length: lengths[i],
            });
        }
    }
    if options.check_stroke {
        check_lengths(machine, lengths)?;
    }
    // Angles are 2π-periodic: start from the guess's principal angles so that
    // the solution is in (−π/2, π/2) like every plausible iterate, never α + 2π.
    let mut q = Pose::new(
        guess.z(),
        wrap_angle(guess.alpha()),
        wrap_angle(guess.beta()),
    );
    let mut first_residual = f64::NAN;
    let mut iterations = 0;
    loop {
        let mut r = Vector3::zeros();
        let mut residual = f64::NAN;
        // The Jacobian only where another step follows.
        let (_, j) = model.lengths_then_jacobian(machine, &q, &mut |current| {
            r = current - lengths;
            residual = r.norm();
            residual.is_finite()
                && residual > options.tolerance
                && iterations < options.max_iterations
        })?;
        if !residual.is_finite() {
            return Err(Error::Diverged {
                iterations,
                residual,
            });
        }
        if residual <= options.tolerance {
            return Ok(ForwardSolution {
                pose: q,
                iterations,
                residual,
            });
        }
        if iterations == 0 {
            first_residual = residual;
        } else if residual > options.divergence_factor * first_residual {
            return Err(Error::Diverged {
                iterations,
                residual,
            });
        }
        if iterations >= options.max_iterations {
            return Err(Error::NotConverged {
                iterations,
                residual,
            });
        }
        let Some(j) = j else {
            return Err(Error::Diverged {
                iterations,
                residual,
            });
        };
        let determinant = j.determinant();
        if determinant.is_nan() || determinant.abs() <= options.min_determinant {
            return Err(Error::Singular { determinant });
        }
        // Closed-form 3×3 inverse (cofactors): cheaper than LU here.
        let step = match j.try_inverse() {
            Some(inv) => inv * r,
            None => return Err(Error::Singular { determinant }),
        };
        q -= step;
        iterations += 1;
        if !plausible(&q) {
            return Err(Error::Diverged {
                iterations,
                residual,
            });
        }
    }
}
