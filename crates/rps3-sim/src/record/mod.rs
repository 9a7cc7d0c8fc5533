//! Run logs (feature `std`): [`mcap::McapRecorder`] writes the records of a
//! run to an MCAP file that Foxglove opens — the machine in the 3-D panel
//! and every error series ready to plot. The recorder is a
//! [`crate::sim::Sink`]; the control loop itself stays allocation-free.
//!
//! A run recorded as MCAP in memory, then read back and checked:
//!
//! ```
//! use rps3_core::control::{PositionController, PositionLaw};
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::presets;
//! use rps3_sim::sim::{ArxPlant, SimulationOptions, Simulator};
//! use rps3_sim::trajectory::ThesisTrajectory;
//! let m = Machine::thesis();
//! let ctrl = PositionController::new(ThesisModel, presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM))?;
//! let options = SimulationOptions { dt: 0.01, ..Default::default() };
//! let mut sim = Simulator::new(&m, ThesisModel, ctrl, ArxPlant::thesis(0.01)?, ThesisTrajectory::Trajectory2, options)?;
//! use rps3_sim::record::{mcap::validate, McapRecorder, RunInfo};
//! let info = RunInfo { machine: &m, controller: "ccpm", trajectory: "trajectory2", dt: 0.01, run_json: "{}", forces: false, extra: &[] };
//! let mut log = McapRecorder::new(std::io::Cursor::new(Vec::new()), &info)?;
//! let summary = sim.run(&mut log);
//! let bytes = log.finish_into_inner()?.into_inner();
//! assert!(validate(&bytes)? >= summary.cycles);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod json;
pub mod mcap;

pub use self::mcap::{McapRecorder, RecordError, RunInfo, TOPICS};
