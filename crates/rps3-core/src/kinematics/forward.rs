//! Forward kinematics by Newton-Raphson, thesis (2.21)–(2.26):
//! `q₍ₙ₊₁₎ = q₍ₙ₎ − (∂l/∂q)⁻¹·(l(q₍ₙ₎) − l_given)`.
//!
//! Works for any [`KinematicModel`]. The thesis iterates on the pose step;
//! here convergence is judged on the length residual `|l(q) − l_given|`
//! (Euclidean norm, m), which is what the measurement constrains. Servo use
//! warm-starts from the previous cycle's pose and converges in one or two
//! iterations.
//!
//! **Precision.** The same code runs in f32 and f64. An f32 length at 0.3 m
//! is resolved to ~3e-8 m and its residual is rounding below a few ulps.
//! The options' defaults are per scalar ([`ForwardOptions::servo`]: 1e-14 m
//! in f64, one ulp of 0.35 m, 4.2e-8 m, in f32, which a residual reaches
//! only now and then), and an iteration that stops making progress at the
//! scalar's rounding floor (residual within [`ForwardOptions::floor`] and
//! not halved by the last step, or still there at the cap) has converged:
//! at the floor a further step only reshuffles rounding, and faulting there
//! would fault a sound measurement. A zero tolerance asks for an exact zero
//! and gets no floor rule (the iteration then runs to the cap).
//!
//! Warm-started from the last pose, a servo cycle's solve takes one or two iterations:
//!
//! ```
//! use rps3_core::kinematics::{forward_kinematics, leg_lengths, ForwardOptions, Pose, ThesisModel};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let (last, now) = (Pose::new(0.27, 0.1, -0.05), Pose::new(0.27, 0.1002, -0.0501));
//! let sol = forward_kinematics(&ThesisModel, &m, &leg_lengths(&m, &now), &last, &ForwardOptions::servo())?;
//! assert!(sol.iterations <= 2 && (sol.pose - now).norm() < 1e-12);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{KinematicModel, LegLengths, Pose};
use crate::error::{ensure_finite, Error, Result};
use crate::kinematics::check_lengths;
use crate::machine::Machine;
use crate::scalar::{cast, Real};
use nalgebra::Vector3;

/// Newton-Raphson settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardOptions<T: Real = f64> {
    /// Converged when the length residual norm is at most this, m. The pose
    /// error is about `‖(∂l/∂q)⁻¹‖·tolerance` (≈ 50× in the thesis workspace),
    /// so the f64 default 1e-14 m gives poses to ~1e-12; the floating-point
    /// floor of the residual is ~1e-16 m in f64, ~1e-7 m in f32.
    pub tolerance: T,
    /// Iteration cap (LinuxCNC's genhexkins uses 120).
    pub max_iterations: u32,
    /// Reject measured lengths outside the stroke before iterating.
    pub check_stroke: bool,
    /// Diverged when the residual exceeds this multiple of the starting residual.
    pub divergence_factor: T,
    /// Singular when `|det ∂l/∂q|` falls below this (m²/rad² scale; the
    /// thesis machine has |det| ≈ 1e-2 in its workspace).
    pub min_determinant: T,
}

/// The default tolerance, m: 1e-14 in f64; in a coarser scalar one ulp of
/// the longest leg a machine tool of this size has (0.35 m; f32: 4.2e-8 m),
/// below which only the floor rule stops the iteration.
fn default_tolerance<T: Real>() -> T {
    T::of(1e-14).max(T::epsilon() * T::of(0.35))
}

impl<T: Real> Default for ForwardOptions<T> {
    fn default() -> Self {
        Self {
            tolerance: default_tolerance(),
            max_iterations: 120,
            check_stroke: true,
            divergence_factor: T::of(1e3),
            min_determinant: T::of(super::jacobian::MIN_DETERMINANT),
        }
    }
}

impl<T: Real> ForwardOptions<T> {
    /// The same options in another scalar; a tolerance below one ulp of
    /// 0.35 m there is raised to that (f32: 4.2e-8 m; f64: 7.8e-17 m).
    pub fn cast<U: Real>(&self) -> ForwardOptions<U> {
        ForwardOptions {
            tolerance: cast::<T, U>(self.tolerance).max(U::epsilon() * U::of(0.35)),
            max_iterations: self.max_iterations,
            check_stroke: self.check_stroke,
            divergence_factor: cast(self.divergence_factor),
            min_determinant: cast(self.min_determinant),
        }
    }

    /// The rounding floor of the length residual at leg length `scale`, m:
    /// sixteen ulps (f64: 1.1e-15 m, f32: 5.7e-7 m at 0.3 m). A residual
    /// inside it that the last step did not halve is as converged as the
    /// scalar allows.
    pub fn floor(scale: T) -> T {
        T::of(4.0) * T::resolution(scale)
    }

    /// Servo settings: the defaults with an iteration cap of 8. A warm start
    /// from the previous cycle needs one or two iterations, so the cap bounds
    /// the worst-case cycle without ever acting in normal operation; reaching
    /// it is a fault ([`Error::NotConverged`]). Cold starts (a Python user's
    /// `forward_kinematics`) keep the generous default of 120.
    pub fn servo() -> Self {
        Self {
            max_iterations: 8,
            ..Self::default()
        }
    }
}

/// A converged forward-kinematics solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardSolution<T: Real = f64> {
    /// The pose `(z, α, β)`.
    pub pose: Pose<T>,
    /// Newton-Raphson updates taken (0 if the guess already satisfied the tolerance).
    pub iterations: u32,
    /// Final length residual norm, m.
    pub residual: T,
}

/// Whether an iterate is still a pose the mechanism could have: platform
/// above the base and tilts below 90°. Anything else means the iteration ran off.
fn plausible<T: Real>(q: &Pose<T>) -> bool {
    q.iter().all(|x| x.is_finite())
        && q[0] > T::zero()
        && q[1].abs() < T::frac_pi_2()
        && q[2].abs() < T::frac_pi_2()
}

/// `x` in (−π, π].
fn wrap_angle<T: Real>(x: T) -> T {
    let (pi, tau) = (T::pi(), T::two_pi());
    if x > -pi && x <= pi {
        return x; // every warm start from a plausible pose
    }
    let r = x - tau * ((x + pi) / tau).floor();
    // floor puts exactly π at −π; keep the half-open interval's upper end.
    if r <= -pi {
        r + tau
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
pub fn forward_kinematics<T: Real, K: KinematicModel<T> + ?Sized>(
    model: &K,
    machine: &Machine<T>,
    lengths: &LegLengths<T>,
    guess: &Pose<T>,
    options: &ForwardOptions<T>,
) -> Result<ForwardSolution<T>> {
    ensure_finite(lengths, "lengths")?;
    ensure_finite(guess, "guess")?;
    let zero = T::zero();
    if !(options.tolerance >= zero && options.tolerance.is_finite()) {
        return Err(Error::InvalidParameter { name: "tolerance" });
    }
    let factor_ok = options.divergence_factor.is_finite() && options.divergence_factor > T::one();
    let determinant_ok = options.min_determinant >= zero; // false for NaN
    if !factor_ok || !determinant_ok {
        return Err(Error::InvalidParameter {
            name: "divergence_factor/min_determinant",
        });
    }
    for i in 0..3 {
        if lengths[i] <= zero {
            return Err(Error::NonPositiveLength {
                leg: i + 1,
                length: lengths[i].to_f64(),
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
    let floor = ForwardOptions::floor(lengths.amax());
    let half = T::of(0.5);
    let mut first_residual = T::zero();
    let mut previous_residual = T::zero();
    let mut iterations = 0;
    loop {
        let mut r = Vector3::zeros();
        let mut residual = T::zero();
        let mut converged = false;
        // The Jacobian only where another step follows.
        let (_, j) = model.lengths_then_jacobian(machine, &q, &mut |current| {
            r = current - lengths;
            residual = r.norm();
            // (A zero tolerance asks for an exact zero: no floor rule, the
            // iteration runs to the cap — how the worst case is measured.)
            let at_floor = iterations > 0 && residual <= floor && options.tolerance > T::zero();
            let stalled =
                residual > half * previous_residual || iterations >= options.max_iterations;
            converged = residual <= options.tolerance || (at_floor && stalled);
            residual.is_finite() && !converged && iterations < options.max_iterations
        })?;
        // Errors carry f64; converted only on their (cold) paths.
        if !residual.is_finite() {
            return Err(Error::Diverged {
                iterations,
                residual: residual.to_f64(),
            });
        }
        if converged {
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
                residual: residual.to_f64(),
            });
        }
        if iterations >= options.max_iterations {
            return Err(Error::NotConverged {
                iterations,
                residual: residual.to_f64(),
            });
        }
        let Some(j) = j else {
            return Err(Error::Diverged {
                iterations,
                residual: residual.to_f64(),
            });
        };
        let determinant = j.determinant();
        let singular = || Error::Singular {
            determinant: determinant.to_f64(),
        };
        let regular = determinant.abs() > options.min_determinant; // false for NaN
        if !regular {
            return Err(singular());
        }
        // Closed-form 3×3 inverse (cofactors): cheaper than LU here.
        let step = match j.try_inverse() {
            Some(inv) => inv * r,
            None => return Err(singular()),
        };
        q -= step;
        previous_residual = residual;
        iterations += 1;
        if !plausible(&q) {
            return Err(Error::Diverged {
                iterations,
                residual: residual.to_f64(),
            });
        }
    }
}

/// One Newton step of [`forward_kinematics`] from `guess`, accepted without
/// evaluating the lengths after it when the step's remainder proves the
/// residual there within half of `tolerance`: `Ok(Some(solution))` (one
/// iteration; its `residual` the proven bound), or `Ok(None)` when the
/// model gives no [`KinematicModel::step_remainder`] or the step is too long
/// for the proof (then call [`forward_kinematics`]). A guess within ~1e-8
/// of the solution (a quadratic extrapolation of the last poses at a servo
/// rate) passes: one evaluation instead of two. The pose is the one
/// [`forward_kinematics`] returns from that guess after one step.
///
/// After the step, `l(q − Δ) − L = (r − J·Δ) + remainder`: the first term is
/// the linear solve's error, computed (with its own rounding,
/// `4ε·(|r| + |J|·|Δ|)`, entrywise 1-norms), the second the model's remainder;
/// and the stored iterate differs from `q − Δ` by rounding (`2ε·|J|·(|q| +
/// |Δ|)` in lengths). Half the tolerance leaves room for the rounding of the
/// evaluation this replaces, so the pose is the one that evaluation would
/// have accepted. (In f32 the iterate's own rounding exceeds that: the
/// answer is always `None`.)
///
/// Errors: those of the model's evaluation at `guess`.
pub fn forward_step_certified<T: Real, K: KinematicModel<T> + ?Sized>(
    model: &K,
    machine: &Machine<T>,
    lengths: &LegLengths<T>,
    guess: &Pose<T>,
    tolerance: T,
) -> Result<Option<ForwardSolution<T>>> {
    if !(tolerance > T::zero() && tolerance.is_finite()) {
        return Ok(None);
    }
    let q = Pose::new(
        guess.z(),
        wrap_angle(guess.alpha()),
        wrap_angle(guess.beta()),
    );
    let (current, j) = model.lengths_and_jacobian(machine, &q)?;
    let r: Vector3<T> = current - lengths;
    let Some(inverse) = j.try_inverse() else {
        return Ok(None);
    };
    let step = inverse * r;
    // A remainder is at least `½·step²/lᵢ` on every leg (its `|vᵢ'|²/lᵢ`
    // term): a longer step cannot be certified.
    let size2 = step.norm_squared();
    if size2.is_nan() || size2 > tolerance * current.amax() {
        return Ok(None);
    }
    // Entrywise 1-norms: upper bounds of the Euclidean (and Frobenius)
    // norms, with no square root in the step's chain of operations.
    let one = |v: &Vector3<T>| v.x.abs() + v.y.abs() + v.z.abs();
    let size = one(&step);
    let Some(remainder) = model.step_remainder(machine, &current, size) else {
        return Ok(None);
    };
    let scale = j.iter().fold(T::zero(), |s, x| s + x.abs());
    let linear = one(&(r - j * step));
    let rounding = linear
        + T::epsilon()
            * (T::of(4.0) * (one(&r) + scale * size)
                + T::of(2.0) * scale * (one(&q.to_vector()) + size));
    let bound = remainder + rounding;
    let mut pose = q;
    pose -= step;
    Ok(
        (bound <= T::of(0.5) * tolerance && plausible(&pose)).then_some(ForwardSolution {
            pose,
            iterations: 1,
            residual: bound,
        }),
    )
}
