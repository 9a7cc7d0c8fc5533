//! # rps3-sim
//!
//! Everything around the firmware core `rps3-core` that a servo MCU does not
//! run: the plants the controllers are simulated against, the closed-loop
//! simulator and its metrics, one run described completely (a [`Scenario`]),
//! the thesis's gain presets and study, the G-code planner and user
//! trajectories, the machine description file and the run recorders.
//!
//! The plants and the simulator loop are `no_std` and allocation-free (the
//! C ABI's ARX leg links them); the recorders, the machine file, the planner
//! and owned trajectories need `std` (default feature).
//!
//! ## Thesis map
//!
//! | thesis | module |
//! |---|---|
//! | (3.26) | [`actuator::leg`] |
//! | (3.27)–(3.43) | [`actuator::motor`] |
//! | §4.1, §4.4 the rig (card, drives) | [`actuator::rig`], [`sim::rig`] |
//! | Tables 3.1, 3.3, 3.5, 4.4, 4.5, 4.11 | [`presets`] |
//! | §3.4 IAE, closed loop | [`sim`] |
//! | one run, described completely | [`scenario`] |
//! | Tables 2.2, 3.2–3.10, 4.6–4.13 (runs and printed values) | [`study`] |
//!
//! ## Example
//!
//! ```
//! use rps3_sim::{scenario::LawKind, sim::IaeAccumulator, trajectory::ThesisTrajectory, Scenario};
//!
//! // Trajectory 2 under CCPM with Table 3.1's gains on the identified legs.
//! let s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
//! let mut iae = IaeAccumulator::new();
//! let summary = s.run(&mut iae)?;
//! assert!(summary.fault.is_none() && iae.summary().iae.contour_ab.is_finite());
//! # Ok::<(), rps3_core::Error>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod actuator;
pub mod gcode;
#[cfg(feature = "std")]
pub mod machine_file;
pub mod names;
pub mod presets;
#[cfg(feature = "std")]
pub mod record;
pub mod scenario;
pub mod settings;
pub mod sim;
pub mod study;
pub mod trajectory;

pub use scenario::Scenario;
