//! The fault state. A controller that meets a non-finite or out-of-stroke
//! measurement, a forward-kinematics failure, a reference outside the limits
//! or a non-finite intermediate result enters its fault state in the same
//! cycle, reports the [`Fault`], and runs its law's safe stop (see
//! [`super::servo`]) until it is explicitly reset.
//!
//! A controller's fault says where it arose and carries the typed error:
//!
//! ```
//! use rps3_core::control::{Fault, FaultCause};
//! use rps3_core::Error;
//! let f = Fault { cause: FaultCause::Measurement, error: Error::NonFinite { input: "lengths" } };
//! assert_eq!(f.cause.name(), "measurement");
//! ```

use crate::error::Error;

/// Where the fault arose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultCause {
    /// Measured leg lengths non-finite or outside the stroke.
    Measurement,
    /// Forward kinematics failed (diverged, singular, not converged).
    ForwardKinematics,
    /// The reference pose is non-finite or outside the stroke/TOW limits.
    Reference,
    /// A computed command was non-finite.
    Command,
    /// The plant or its integrator failed (simulation only).
    Plant,
}

impl FaultCause {
    /// Short name for logs.
    pub const fn name(self) -> &'static str {
        match self {
            FaultCause::Measurement => "measurement",
            FaultCause::ForwardKinematics => "forward_kinematics",
            FaultCause::Reference => "reference",
            FaultCause::Command => "command",
            FaultCause::Plant => "plant",
        }
    }
}

/// A latched fault: its cause and the error that names what is at fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// Where it arose.
    pub cause: FaultCause,
    /// The typed error (leg, limit, coordinate, iterations…).
    pub error: Error,
}
