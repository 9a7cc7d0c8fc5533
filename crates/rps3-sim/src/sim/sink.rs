//! Where cycle records go. The core ships a no-op sink and a sink over a
//! caller-provided slice; `std` users add recorders, the Python crate fills
//! numpy arrays, and [`super::IaeAccumulator`] computes metrics on the fly.
//!
//! A run into a caller's buffer, which bounds what it keeps:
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
//! use rps3_sim::sim::{CycleRecord, SliceSink};
//! let mut buffer = vec![CycleRecord::default(); 100];
//! let mut sink = SliceSink::new(&mut buffer);
//! let summary = sim.run(&mut sink);
//! assert_eq!(sink.len(), 100);
//! assert!(summary.stopped_by_sink);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::simulator::CycleRecord;

/// Receives one record per control cycle.
pub trait Sink {
    /// Take a record. Returning `false` asks the simulator to stop (e.g. a
    /// full buffer, a failed write, a user interrupt).
    fn record(&mut self, record: &CycleRecord) -> bool;
}

/// Discards everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl Sink for NullSink {
    fn record(&mut self, _record: &CycleRecord) -> bool {
        true
    }
}

/// Writes records into a caller-provided slice; stops the run when full.
#[derive(Debug)]
pub struct SliceSink<'a> {
    buffer: &'a mut [CycleRecord],
    len: usize,
}

impl<'a> SliceSink<'a> {
    /// A sink over `buffer`.
    pub fn new(buffer: &'a mut [CycleRecord]) -> Self {
        Self { buffer, len: 0 }
    }

    /// Records written so far.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing has been written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The written records.
    pub fn records(&self) -> &[CycleRecord] {
        &self.buffer[..self.len]
    }
}

impl Sink for SliceSink<'_> {
    fn record(&mut self, record: &CycleRecord) -> bool {
        match self.buffer.get_mut(self.len) {
            Some(slot) => {
                *slot = *record;
                self.len += 1;
                true
            }
            None => false,
        }
    }
}

/// Feed two sinks at once.
impl<A: Sink, B: Sink> Sink for (A, B) {
    fn record(&mut self, record: &CycleRecord) -> bool {
        let a = self.0.record(record);
        let b = self.1.record(record);
        a && b
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn record(&mut self, record: &CycleRecord) -> bool {
        (**self).record(record)
    }
}
