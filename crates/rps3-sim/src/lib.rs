#![doc = include_str!("../README.md")]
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
