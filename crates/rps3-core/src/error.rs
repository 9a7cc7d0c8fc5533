//! Typed errors shared by every module. Each variant names what is at fault
//! (the leg, the limit, the pose coordinate or the input) so that a caller,
//! or the Python layer, can report it without guessing.
//!
//! An error names what is at fault: here the leg whose length is not positive.
//!
//! ```
//! use rps3_core::kinematics::{forward_kinematics, ForwardOptions, LegLengths, ThesisModel};
//! use rps3_core::{Error, Machine};
//! let m = Machine::thesis();
//! let bad = LegLengths::new(0.28, -0.1, 0.28);
//! let e = forward_kinematics(&ThesisModel, &m, &bad, &m.home_pose(), &ForwardOptions::default());
//! assert!(matches!(e, Err(Error::NonPositiveLength { leg: 2, .. })));
//! assert!(e.unwrap_err().to_string().contains("leg 2"));
//! ```

use core::fmt;

/// Which bound of a range was crossed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// Value at or below the minimum.
    Min,
    /// Value at or above the maximum.
    Max,
}

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Bound::Min => "minimum",
            Bound::Max => "maximum",
        })
    }
}

/// A coordinate of the pose `q = (z, α, β)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseCoordinate {
    /// Platform height z, m.
    Z,
    /// Rotation about x, α, rad.
    Alpha,
    /// Rotation about y, β, rad.
    Beta,
}

impl PoseCoordinate {
    /// The coordinate's index in `q`.
    pub const fn index(self) -> usize {
        match self {
            PoseCoordinate::Z => 0,
            PoseCoordinate::Alpha => 1,
            PoseCoordinate::Beta => 2,
        }
    }

    /// Name as used in documentation: "z", "alpha", "beta".
    pub const fn name(self) -> &'static str {
        match self {
            PoseCoordinate::Z => "z",
            PoseCoordinate::Alpha => "alpha",
            PoseCoordinate::Beta => "beta",
        }
    }
}

/// Every error the core returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// An input contained NaN or ±∞; `input` names it (e.g. "pose", "lengths").
    NonFinite {
        /// The argument or quantity at fault.
        input: &'static str,
    },
    /// Leg `leg` (1-based) has a length outside the stroke range.
    StrokeLimit {
        /// Leg number 1..=3.
        leg: usize,
        /// The offending length, m.
        length: f64,
        /// Which end of the stroke.
        bound: Bound,
        /// The limit that was crossed, m.
        limit: f64,
    },
    /// A pose coordinate lies outside the total orientation workspace (TOW).
    WorkspaceLimit {
        /// The coordinate at fault.
        coordinate: PoseCoordinate,
        /// Its value (m or rad).
        value: f64,
        /// Which end of the range.
        bound: Bound,
        /// The limit that was crossed.
        limit: f64,
    },
    /// A leg length that must be positive was not.
    NonPositiveLength {
        /// Leg number 1..=3.
        leg: usize,
        /// The offending length, m.
        length: f64,
    },
    /// The Jacobian is singular (or too ill-conditioned to invert) here.
    Singular {
        /// Its determinant.
        determinant: f64,
    },
    /// Newton-Raphson's residual grew or its step left the plausible region.
    Diverged {
        /// Iterations done when it was stopped.
        iterations: u32,
        /// Residual norm at that point, m.
        residual: f64,
    },
    /// Newton-Raphson did not reach the tolerance within the iteration cap.
    NotConverged {
        /// Iterations done (the cap).
        iterations: u32,
        /// Residual norm reached, m.
        residual: f64,
    },
    /// A parameter is out of its admissible range (e.g. a non-positive time step).
    InvalidParameter {
        /// The parameter at fault.
        name: &'static str,
    },
    /// A sequence (trajectory samples, waypoints) is empty or too short.
    TooFewSamples {
        /// Which sequence.
        input: &'static str,
        /// How many were given.
        len: usize,
        /// How many are needed.
        needed: usize,
    },
    /// Times or arc parameters are not strictly increasing at `index`.
    NonMonotonic {
        /// Which sequence.
        input: &'static str,
        /// First index whose value does not exceed its predecessor's.
        index: usize,
    },
    /// A name (of a controller, trajectory, drive, model, …) is not one of
    /// the known ones; `kind` says which list.
    UnknownName {
        /// What was being named: "controller", "trajectory", "drive", …
        kind: &'static str,
    },
    /// An option or gain that exists but does not apply to the chosen law or plant.
    NotApplicable {
        /// The option.
        option: &'static str,
        /// The law it was given with.
        law: &'static str,
    },
    /// An option's value has the wrong kind (a number where a name is needed…).
    WrongValue {
        /// The option.
        option: &'static str,
        /// What it takes.
        expected: &'static str,
    },
    /// An input is finite but beyond the physical scale this machine's
    /// models mean anything at (see [`crate::bounds`]).
    OutOfScale {
        /// The argument or parameter at fault.
        input: &'static str,
        /// The bound its magnitude exceeds (SI units of the input).
        bound: f64,
    },
    /// A caller-provided buffer is too small.
    BufferTooSmall {
        /// Which buffer.
        buffer: &'static str,
        /// Needed length.
        needed: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { input } => write!(f, "{input} contains a non-finite value"),
            Error::StrokeLimit {
                leg,
                length,
                bound,
                limit,
            } => write!(
                f,
                "leg {leg} length {:.6} m beyond the stroke {bound} {:.6} m",
                length, limit
            ),
            Error::WorkspaceLimit {
                coordinate,
                value,
                bound,
                limit,
            } => write!(
                f,
                "pose coordinate {} = {:.6} beyond the workspace {bound} {:.6}",
                coordinate.name(),
                value,
                limit
            ),
            Error::NonPositiveLength { leg, length } => {
                write!(f, "leg {leg} length {length} m is not positive")
            }
            Error::Singular { determinant } => {
                write!(f, "singular configuration (Jacobian determinant {determinant:e})")
            }
            Error::Diverged {
                iterations,
                residual,
            } => write!(
                f,
                "forward kinematics diverged after {iterations} iterations (residual {residual:e} m)"
            ),
            Error::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "forward kinematics did not converge in {iterations} iterations (residual {residual:e} m)"
            ),
            Error::InvalidParameter { name } => write!(f, "invalid parameter: {name}"),
            Error::TooFewSamples { input, len, needed } => {
                write!(f, "{input} has {len} samples, at least {needed} needed")
            }
            Error::NonMonotonic { input, index } => {
                write!(f, "{input} is not strictly increasing at index {index}")
            }
            Error::UnknownName { kind } => write!(f, "unknown {kind} name"),
            Error::NotApplicable { option, law } => {
                write!(f, "option {option} does not apply to controller {law}")
            }
            Error::WrongValue { option, expected } => {
                write!(f, "option {option} takes {expected}")
            }
            Error::OutOfScale { input, bound } => write!(
                f,
                "{input} is beyond the physical scale bound {bound:e} (SI units; see rps3_core::bounds)"
            ),
            Error::BufferTooSmall { buffer, needed } => {
                write!(f, "buffer {buffer} too small, {needed} entries needed")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

/// Shorthand for results of this crate.
pub type Result<T> = core::result::Result<T, Error>;

/// `Err(NonFinite)` unless every entry of `v` is finite. Branch-free on the
/// common path (it runs in every kinematics call): `x·0` is 0 for finite `x`
/// and NaN otherwise, so one comparison checks them all.
#[inline]
pub(crate) fn ensure_finite<'a, T: crate::scalar::Real>(
    v: impl IntoIterator<Item = &'a T>,
    input: &'static str,
) -> Result<()> {
    if v.into_iter().fold(T::zero(), |acc, x| acc + *x * T::zero()) == T::zero() {
        Ok(())
    } else {
        Err(Error::NonFinite { input })
    }
}
