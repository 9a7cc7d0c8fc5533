//! A controller computing in another scalar inside the f64 simulation, as a
//! servo MCU's f32 controller runs inside a physical machine: the sensor
//! reading and the reference are rounded into its scalar at the boundary,
//! its command and diagnostics converted back, and nothing else crosses.
//!
//! The machine is rounded once, at construction, and again at each
//! [`Controller::reset`] (the run's machine); the machine a later `step` is
//! handed is that one and is not converted again. The period is the f64 one the controller was built for, so the
//! simulator's period check compares like with like.
//!
//! The controller in f32 inside the f64 simulation, as an MCU would run it:
//!
//! ```
//! use rps3_core::control::{Controller, PositionController, PositionLaw};
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::presets;
//! use rps3_sim::sim::InPrecision;
//! let m = Machine::thesis();
//! let config = presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM).cast::<f32>();
//! let ctrl = PositionController::new(ThesisModel, config)?;
//! let f32_ctrl = InPrecision::<_, f32>::new(ctrl, &m, 0.01)?;
//! assert_eq!(f32_ctrl.period(), 0.01);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::trajectory::{Trajectory, TrajectorySample};
use rps3_core::control::{Controller, Fault, Measurement, StepOutput};
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::machine::Machine;
use rps3_core::scalar::Real;

/// `inner` (a `Controller<T>`) seen as an f64 controller.
#[derive(Clone, Copy, Debug)]
pub struct InPrecision<C, T: Real> {
    inner: C,
    machine: Machine<T>,
    period: f64,
}

impl<T: Real, C: Controller<T>> InPrecision<C, T> {
    /// Wrap `inner`, built for `machine` and the f64 period `period` (s).
    /// Errors: the inner controller's period is not `period` rounded to `T`.
    pub fn new(inner: C, machine: &Machine, period: f64) -> Result<Self> {
        let rounded = T::of(period).to_f64();
        if inner.period() != rounded {
            return Err(Error::InvalidParameter {
                name: "controller period (differs from the simulation's dt)",
            });
        }
        Ok(Self {
            inner,
            machine: machine.cast(),
            period,
        })
    }

    /// The controller inside.
    pub fn inner(&self) -> &C {
        &self.inner
    }
}

impl<T: Real, C: Controller<T>> Controller for InPrecision<C, T> {
    fn reset(&mut self, machine: &Machine, start: &Pose, start_lengths: &LegLengths) {
        self.machine = machine.cast();
        self.inner
            .reset(&self.machine, &start.cast(), &start_lengths.cast());
    }

    fn step(
        &mut self,
        _machine: &Machine,
        reference: &TrajectorySample,
        measurement: &Measurement,
    ) -> StepOutput {
        self.inner
            .step(&self.machine, &reference.cast(), &measurement.cast())
            .cast()
    }

    fn step_on_path(
        &mut self,
        _machine: &Machine,
        path: &dyn Trajectory,
        t: f64,
        measurement: &Measurement,
    ) -> StepOutput {
        self.inner
            .step_on_path(&self.machine, path, t, &measurement.cast())
            .cast()
    }

    fn fault(&self) -> Option<Fault> {
        self.inner.fault()
    }

    fn period(&self) -> f64 {
        self.period
    }
}
