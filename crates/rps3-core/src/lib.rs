#![doc = include_str!("../README.md")]
//!
//! ## Units and conventions
//!
//! * SI everywhere: m, rad, s, kg, N. The thesis's mm-based constants are
//!   converted once, in [`machine`].
//! * Pose `q = (z, α, β)` as a [`kinematics::Pose`] (named accessors `z()`,
//!   `alpha()`, `beta()`; nalgebra inside): platform centre at
//!   `t = (0, 0, z)`, orientation `R = R_y(β)·R_x(α)` (thesis (2.5), θ = 0).
//!   Rates, accelerations and differences of poses are `Vector3<f64>`.
//! * Leg i = 1, 2, 3 at θᵢ = −90°, 30°, 150°; leg lengths as
//!   [`kinematics::LegLengths`]; leg rates and errors are `Vector3<f64>`.
//! * The Jacobian is the exact `∂l/∂q`, including the Euler-rate map
//!   `ω = α̇(cos β, 0, −sin β) + β̇(0, 1, 0)`; the thesis's (2.20) is its
//!   β = 0 special case (see [`kinematics::jacobian`]).
//! * Actuator forces are along the legs, positive extending.
//!
//! ## Thesis map
//!
//! | thesis | module |
//! |---|---|
//! | §2.1, Table 2.1 | [`machine`] |
//! | scale bounds of every input | [`bounds`] |
//! | (2.5)–(2.6) | [`kinematics::inverse`] |
//! | (2.7)–(2.13) | [`kinematics::motion`] |
//! | (2.14)–(2.20), (2.55)–(2.62) | [`kinematics::jacobian`] |
//! | (2.21)–(2.26) | [`kinematics::forward`] |
//! | §2.6, Fig. 2.22 | [`kinematics::workspace`] |
//! | (2.27)–(2.43) | [`dynamics::newton_euler`] |
//! | (2.44)–(2.74) | [`dynamics::virtual_work`] |
//! | (3.44), (3.46)–(3.49) | [`dynamics::model`] |
//! | (4.2) | [`control::pid`] |
//! | (3.1)–(3.14) | [`control::contour`] |
//! | Fig. 3.3, 3.4, 4.16, (3.15)–(3.24) | [`control::position`] |
//! | §2.2, §3.4, §4.2–4.4 trajectories | [`trajectory`] |
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// No panicking index on the firmware path (the unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

#[cfg(feature = "std")]
extern crate std;

pub mod bounds;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod kinematics;
pub mod machine;
pub mod scalar;
pub mod trajectory;

pub use error::{Bound, Error, PoseCoordinate, Result};
pub use machine::Machine;
pub use scalar::Real;
