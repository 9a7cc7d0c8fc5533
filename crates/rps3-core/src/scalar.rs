//! The scalar the firmware path computes in: [`Real`], implemented for `f32`
//! (what a Cortex-M4F's single-precision FPU runs) and `f64` (the reference).
//!
//! Every type of the firmware path takes its scalar as a parameter that
//! defaults to `f64` (`Pose<T = f64>`, `Machine<T = f64>`, …), so f64 code
//! names no parameter at all. Constants are written once in f64 and rounded
//! once into the scalar ([`Real::of`]); settings are converted once, at
//! construction, with the types' `cast` methods.
//!
//! An f32 CCPM controller, from the thesis's f64 machine and gains set in f64
//! (Table 3.1's gains, printed per mm in the identified legs' control units,
//! in the laws' own m of commanded displacement per m: ×1000 per m, ×4.57e-4
//! m of settled displacement per unit), at 1 kHz:
//!
//! ```
//! use rps3_core::{Machine, control::{Controller, ContourGains, Measurement, PidGains, PositionConfig, PositionController, PositionLaw, ServoConfig}};
//! use rps3_core::{kinematics::{leg_lengths, ThesisModel}, trajectory::{ThesisTrajectory, Trajectory}};
//! let machine: Machine<f32> = Machine::thesis().cast(); // constants rounded once
//! let per_mm_in_units = 1000.0 * 4.57e-4;
//! let gains = ContourGains {
//!     position: PidGains::new(80.0, 60.0, 0.5).scaled(per_mm_in_units),
//!     contour: PidGains::new(80.0, 40.0, 0.0).scaled(per_mm_in_units),
//!     precompensation_p: 25.0,
//!     precompensation_i: 15.0,
//! };
//! let servo = ServoConfig::new(1e-3, 0.457); // at most 0.457 m (1000 units)
//! let config = PositionConfig::new(PositionLaw::Ccpm, gains, servo).cast::<f32>();
//! let mut ccpm = PositionController::new(ThesisModel, config)?;
//! let reference = ThesisTrajectory::Trajectory2.sample(0.0).cast::<f32>();
//! let lengths = leg_lengths(&machine, &reference.q);
//! ccpm.reset(&machine, &reference.q, &lengths);
//! let out = ccpm.step(&machine, &reference, &Measurement::lengths(lengths));
//! assert!(out.fault.is_none() && out.command.iter().all(|u| u.is_finite()));
//! # Ok::<(), rps3_core::Error>(())
//! ```
//!
//! Where f32 needs care, the scalar says how small a thing can be resolved:
//! [`Real::resolution`] scales tolerances (a forward-kinematics tolerance of
//! 1e-14 m is below an f32 ulp at 0.3 m, ~3e-8 m).

use core::fmt::Debug;
use nalgebra::RealField;

/// A real scalar of the firmware path: nalgebra's `RealField` (its
/// arithmetic and `libm` functions), copyable, and convertible from the f64
/// constants and settings it is given.
pub trait Real: RealField + Copy + Default + Debug + 'static {
    /// `x` rounded to this scalar (a constant or a setting, converted once).
    fn of(x: f64) -> Self;
    /// The value as f64 (exact for f32 and f64): errors and logs carry f64.
    fn to_f64(self) -> f64;
    /// A count (of cycles) as this scalar, converted directly (`n as f32`:
    /// through f64 that is software on a single-precision FPU).
    fn of_count(n: u64) -> Self;
    /// Machine epsilon of the scalar (f32: 1.19e-7, f64: 2.22e-16).
    fn epsilon() -> Self;
    /// Whether the value is NaN.
    fn is_nan(self) -> bool;
    /// `(sin x, cos x)` as the firmware path computes them: f64 by `libm`'s
    /// `sincos` (whatever nalgebra's `sin_cos` resolves to in a build with
    /// `std`, the answer stays the same on every target); f32 by
    /// [`sin_cos_f32`], in f32 throughout (`libm`'s `sinf`/`cosf` work in
    /// f64 inside: on a single-precision FPU that is software).
    fn sincos(self) -> (Self, Self);
    /// `√(x² + y²)`: f64 by `libm`'s `hypot`; f32 directly (its arguments
    /// here are rates, far from overflow).
    fn norm2(self, y: Self) -> Self;
    /// The smallest length residual worth asking for at magnitude `scale`
    /// (m): a few ulps of `scale`. Tolerances below it are raised to it.
    fn resolution(scale: Self) -> Self {
        Self::of(4.0) * Self::epsilon() * scale.abs()
    }
}

impl Real for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn of_count(n: u64) -> Self {
        n as f64
    }
    #[inline(always)]
    fn epsilon() -> Self {
        f64::EPSILON
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline(always)]
    fn norm2(self, y: Self) -> Self {
        libm::hypot(self, y)
    }
}

impl Real for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn of_count(n: u64) -> Self {
        n as f32
    }
    #[inline(always)]
    fn epsilon() -> Self {
        f32::EPSILON
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        sin_cos_f32(self)
    }
    #[inline(always)]
    fn norm2(self, y: Self) -> Self {
        nalgebra::ComplexField::sqrt(self * self + y * y)
    }
}

/// `π/2` in three parts for Cody–Waite reduction: the first two have few
/// significant bits, so `k·PIO2_1` and `k·PIO2_2` are exact for `|k| < 2¹⁶`.
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
/// Beyond this `|x|` (rad) the reduction would lose its exactness; such an
/// angle is no pose of any machine here (the API bounds angles to 1e3 rad).
const SIN_COS_MAX: f32 = 1.0e4;

/// `(sin x, cos x)` in pure f32: `x = k·π/2 + r`, `|r| ≤ π/4`, by
/// three-part Cody–Waite reduction, then the minimax polynomials of Cephes'
/// `sinf`/`cosf` on `r` and the quadrant's signs. Its error against
/// f64 over `|x| ≤ 1e3` stays within one f32 ulp of 1, 1.2e-7 absolute
/// (tested, `tests/precision.rs`). About 40 single-precision instructions on a
/// Cortex-M4F. Non-finite `x` and `|x| > 1e4` give NaN.
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let in_range = x.abs() <= SIN_COS_MAX; // false for NaN
    if !in_range {
        return (f32::NAN, f32::NAN);
    }
    // Nearest quadrant (round half away from zero; `as` truncates).
    let k = (x * core::f32::consts::FRAC_2_PI + 0.5f32.copysign(x)) as i32;
    let kf = k as f32;
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    let z = r * r;
    let sin = r + r * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let cos = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    match k & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// Which scalar a controller computes in, chosen at run time (a scenario's
/// `precision`; the plant and the metrics are f64 either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Precision {
    /// f64: the reference.
    #[default]
    F64,
    /// f32: what a single-precision FPU (Cortex-M4F) runs.
    F32,
}

/// `x` in another scalar (rounded once; exact into a wider one).
#[inline]
pub fn cast<T: Real, U: Real>(x: T) -> U {
    U::of(x.to_f64())
}

/// A `Vector3` in another scalar, component by component.
#[inline]
pub fn cast_vector<T: Real, U: Real>(v: &nalgebra::Vector3<T>) -> nalgebra::Vector3<U> {
    v.map(cast)
}

/// `cast::<U>()` for a struct generic over the scalar: each field named with
/// how it converts — `scalar` (rounded once), `vector` (each component),
/// `cast` (its own `cast`), `copy` (no number in it).
macro_rules! impl_cast {
    ($ty:ident { $($field:ident: $kind:ident),* $(,)? }) => {
        impl<T: $crate::scalar::Real> $ty<T> {
            /// The same value in another scalar (every number rounded once).
            pub fn cast<U: $crate::scalar::Real>(&self) -> $ty<U> {
                $ty { $($field: impl_cast!(@$kind self.$field),)* }
            }
        }
    };
    (@scalar $e:expr) => { $crate::scalar::cast($e) };
    (@vector $e:expr) => { $crate::scalar::cast_vector(&$e) };
    (@cast $e:expr) => { $e.cast() };
    (@copy $e:expr) => { $e };
}
pub(crate) use impl_cast;
