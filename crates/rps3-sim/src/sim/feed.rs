//! A controller whose output reaches its drive chain through a feed: the
//! feed's business, not the controller's ([`Fed`] wraps any f64 position
//! controller). [`super::CardFeed`] adds the planned points the thesis's
//! card took; [`super::VelocityFeed`] turns the command into a leg velocity.
//!
//! A fed controller is a controller: the same period, its output passed through the feed:
//!
//! ```
//! use rps3_core::control::{PositionController, PositionLaw};
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::presets;
//! let m = Machine::thesis();
//! let ctrl = PositionController::new(ThesisModel, presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM))?;
//! use rps3_core::control::Controller;
//! use rps3_sim::sim::VelocityFeed;
//! let fed = VelocityFeed::new(ctrl);
//! assert_eq!(fed.period(), 0.01);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::trajectory::{Trajectory, TrajectorySample};
use rps3_core::control::{Controller, Fault, Measurement, StepOutput};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::machine::Machine;

/// What a feed does to a controller's output on its way to the drive.
pub trait Feed {
    /// Back at rest, the legs at `start_lengths`.
    fn reset(&mut self, start_lengths: &LegLengths);
    /// The law's output `out` as the drive receives it (a period of `dt` s).
    fn fed(&mut self, out: StepOutput, dt: f64) -> StepOutput;
}

/// Controller `inner` fed through `feed`.
#[derive(Clone, Copy, Debug)]
pub struct Fed<C, F> {
    inner: C,
    feed: F,
}

impl<C, F> Fed<C, F> {
    /// `inner` through `feed`.
    pub fn with(inner: C, feed: F) -> Self {
        Self { inner, feed }
    }
}

impl<C: Controller, F: Feed> Controller for Fed<C, F> {
    fn reset(&mut self, machine: &Machine, start: &Pose, start_lengths: &LegLengths) {
        self.inner.reset(machine, start, start_lengths);
        self.feed.reset(start_lengths);
    }

    fn step(
        &mut self,
        machine: &Machine,
        reference: &TrajectorySample,
        measurement: &Measurement,
    ) -> StepOutput {
        let out = self.inner.step(machine, reference, measurement);
        self.feed.fed(out, self.inner.period())
    }

    fn step_on_path(
        &mut self,
        machine: &Machine,
        path: &dyn Trajectory,
        t: f64,
        measurement: &Measurement,
    ) -> StepOutput {
        let out = self.inner.step_on_path(machine, path, t, measurement);
        self.feed.fed(out, self.inner.period())
    }

    fn fault(&self) -> Option<Fault> {
        self.inner.fault()
    }

    fn period(&self) -> f64 {
        self.inner.period()
    }
}
