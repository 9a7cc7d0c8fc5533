//! Actuator models (thesis §3.3, §3.5.1).
//!
//! * [`leg`]: the identified leg model L(s) (3.26) from control signal to leg
//!   displacement, discretized exactly by zero-order hold.
//! * [`expm`](mod@expm): a `no_std` matrix exponential for fixed-size matrices, which the
//!   zero-order hold needs (nalgebra's own needs `std`).
//! * [`motor`]: the motor and ball-screw model (3.27)–(3.43) for force control.
//! * [`rig`]: the rig's card and position-mode drives (§4.1), as parameters.
//! * [`velocity`]: velocity-mode drives (a first-order velocity loop), as parameters.
//!
//! The identified leg (3.26) settles at its DC gain per control unit:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_sim::actuator::{metres_per_control_unit, LegTransferFunction};
//! let leg = LegTransferFunction::thesis().discretize(1e-3)?;
//! let mut x = Vector3::zeros();
//! for _ in 0..50_000 {
//!     x = leg.step(&x, 1.0); // one control unit, 50 s
//! }
//! let gain = metres_per_control_unit();
//! assert!((leg.output(&x) - gain).abs() < 1e-9 * gain);
//! # Ok::<(), rps3_core::Error>(())
//! ```

pub mod expm;
pub mod leg;
pub mod motor;
pub mod rig;
pub mod velocity;

pub use expm::expm;
pub use leg::{metres_per_control_unit, DiscreteLeg, LegTransferFunction};
pub use motor::{MotorScrewParams, MotorState};
pub use rig::{RigCard, RigLeg, RigParameters};
pub use velocity::VelocityDriveParameters;
