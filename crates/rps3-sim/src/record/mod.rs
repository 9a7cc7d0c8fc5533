//! Run logs (feature `std`): [`mcap::McapRecorder`] writes the records of a
//! run to an MCAP file that Foxglove opens — the machine in the 3-D panel
//! and every error series ready to plot. The recorder is a
//! [`crate::sim::Sink`]; the control loop itself stays allocation-free.

mod json;
pub mod mcap;

pub use self::mcap::{McapRecorder, RecordError, RunInfo, TOPICS};
