//! The fault state. A controller that meets a non-finite or out-of-stroke
//! measurement, a forward-kinematics failure, a reference outside the limits
//! or a non-finite intermediate result enters its fault state in the same
//! cycle, reports the [`Fault`], and outputs its safe command — the last good
//! command, held — until it is explicitly reset.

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

/// The fault latch every controller carries: the latched fault and the last
/// good command, which is the safe command held while the fault stands.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultLatch {
    /// The latched fault, if any.
    pub fault: Option<Fault>,
    /// The last good command.
    pub command: nalgebra::Vector3<f64>,
}

impl FaultLatch {
    /// Clear the fault; `safe` is the command held if the first cycle faults.
    pub fn reset(&mut self, safe: nalgebra::Vector3<f64>) {
        *self = Self {
            fault: None,
            command: safe,
        };
    }

    /// The fault-state output (held command) if a fault is latched.
    pub fn held(&self, pose: crate::kinematics::Pose) -> Option<super::StepOutput> {
        self.fault
            .map(|f| self.output(f, super::Diagnostics::empty(pose)))
    }

    /// Latch `fault` and return the fault-state output.
    pub fn trip(&mut self, fault: Fault, diagnostics: super::Diagnostics) -> super::StepOutput {
        self.fault = Some(fault);
        self.output(fault, diagnostics)
    }

    /// Record a good command and return it as this cycle's output.
    pub fn accept(
        &mut self,
        command: nalgebra::Vector3<f64>,
        saturated: bool,
        diagnostics: super::Diagnostics,
    ) -> super::StepOutput {
        self.command = command;
        super::StepOutput {
            command,
            fault: None,
            saturated,
            diagnostics,
        }
    }

    fn output(&self, fault: Fault, diagnostics: super::Diagnostics) -> super::StepOutput {
        super::StepOutput {
            command: self.command,
            fault: Some(fault),
            saturated: false,
            diagnostics,
        }
    }
}
