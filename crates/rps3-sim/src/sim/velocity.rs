//! Velocity-mode drives in the loop: [`VelocityPlant`], three legs each
//! behind a first-order velocity loop ([`VelocityDriveParameters`]), driven
//! by a leg velocity (m/s); and [`VelocityFeed`], which turns a position
//! law's command into that velocity through the core's drive interface
//! ([`rps3_core::control::drive`]: the planned leg's rate fed forward plus
//! the law's correction) — what rps3ccpm's `output=velocity` sends a drive.
//!
//! The loop is integrated exactly over each period for the held command
//! (zero-order hold): with `a = e^{−T/τ}`, `v ← v_c + (v − v_c)·a` and
//! `x ← x + v_c·T + (v − v_c)·τ·(1 − a)`.
//!
//! Velocity-mode drives follow a velocity command, never faster than their limit:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::{leg_lengths, Pose};
//! use rps3_core::Machine;
//! use rps3_sim::actuator::VelocityDriveParameters;
//! use rps3_sim::sim::{Plant, VelocityPlant};
//! let m = Machine::thesis();
//! let q = Pose::new(0.27, 0.0, 0.0);
//! let mut plant = VelocityPlant::new(VelocityDriveParameters { time_constant: [0.01; 3], max_velocity: 0.05 })?;
//! plant.reset(&m, &q, &leg_lengths(&m, &q));
//! for _ in 0..200 {
//!     plant.step(&m, &Vector3::new(0.01, 1.0, 0.0), 1e-3)?;
//! }
//! let v = plant.velocity();
//! assert!((v.x - 0.01).abs() < 1e-6 && v.y <= 0.05 + 1e-12);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::feed::{Fed, Feed};
use crate::actuator::VelocityDriveParameters;
use crate::sim::plant::Plant;
use nalgebra::Vector3;
use rps3_core::control::{Controller, DriveMode, DriveOutput, DriveSettings, StepOutput};
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::machine::Machine;

/// Three legs behind velocity-mode drives; the command is each leg's
/// velocity, m/s.
#[derive(Clone, Copy, Debug)]
pub struct VelocityPlant {
    params: VelocityDriveParameters,
    start: LegLengths,
    /// Displacement from the start, m, and velocity, m/s, per leg.
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    saturated: bool,
}

impl VelocityPlant {
    /// The drives of `params` (checked), at rest.
    pub fn new(params: VelocityDriveParameters) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            start: LegLengths::default(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            saturated: false,
        })
    }

    /// Each leg's velocity now, m/s.
    pub fn velocity(&self) -> Vector3<f64> {
        self.velocity
    }
}

impl Plant for VelocityPlant {
    fn reset(&mut self, _machine: &Machine, _start: &Pose, start_lengths: &LegLengths) {
        self.start = *start_lengths;
        self.position = Vector3::zeros();
        self.velocity = Vector3::zeros();
        self.saturated = false;
    }

    fn lengths(&self) -> LegLengths {
        LegLengths::from_vector(self.start.to_vector() + self.position)
    }

    fn step(&mut self, _machine: &Machine, command: &Vector3<f64>, dt: f64) -> Result<()> {
        if !(command.iter().all(|x| x.is_finite()) && dt.is_finite() && dt > 0.0) {
            return Err(Error::NonFinite {
                input: "velocity drive command",
            });
        }
        let limit = self.params.max_velocity;
        self.saturated = command.iter().any(|c| c.abs() > limit);
        for i in 0..3 {
            let tau = self.params.time_constant[i];
            let vc = command[i].clamp(-limit, limit);
            let a = libm::exp(-dt / tau);
            let v = self.velocity[i];
            self.position[i] += vc * dt + (v - vc) * tau * (1.0 - a);
            self.velocity[i] = vc + (v - vc) * a;
        }
        Ok(())
    }

    fn saturated(&self) -> bool {
        self.saturated
    }
}

/// A position controller whose command a velocity-mode drive receives: the
/// planned leg's rate (FF1 = 1, as a velocity loop needs) plus the law's
/// correction, m/s. A faulted law's command becomes zero velocity: the
/// drives stop where they are.
pub type VelocityFeed<C> = Fed<C, Velocity>;

impl<C: Controller> VelocityFeed<C> {
    /// Feed `inner` (an f64 position controller whose gains are per m of leg
    /// error in m/s).
    pub fn new(inner: C) -> Self {
        Fed::with(inner, Velocity::new())
    }
}

/// The velocity feed: the core's drive interface in velocity mode.
#[derive(Clone, Copy, Debug)]
pub struct Velocity {
    output: DriveOutput,
}

impl Velocity {
    /// At rest.
    pub fn new() -> Self {
        Self {
            output: DriveOutput::new(Self::settings()),
        }
    }

    /// The drive interface: velocity, `[FF0, FF1, FF2] = [0, 1, 0]`, m/s.
    pub fn settings() -> DriveSettings {
        DriveSettings {
            feedforward: [0.0, 1.0, 0.0],
            ..DriveSettings::new(DriveMode::Velocity)
        }
    }
}

impl Default for Velocity {
    fn default() -> Self {
        Self::new()
    }
}

impl Feed for Velocity {
    fn reset(&mut self, _start_lengths: &LegLengths) {
        self.output.reset();
    }

    fn fed(&mut self, mut out: StepOutput, dt: f64) -> StepOutput {
        if out.fault.is_some() {
            out.command = Vector3::zeros();
            return out;
        }
        out.command = self
            .output
            .command(&out.command, &out.diagnostics.lengths_reference, dt);
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn a_held_velocity_command_is_the_first_order_step_response() {
        let params = VelocityDriveParameters {
            time_constant: [0.01, 0.02, 0.005],
            max_velocity: 0.05,
        };
        let mut p = VelocityPlant::new(params).unwrap();
        let m = Machine::thesis();
        let start = LegLengths::new(0.27, 0.28, 0.29);
        p.reset(&m, &m.home_pose(), &start);
        let vc = Vector3::new(0.01, -0.02, 0.5);
        let dt = 1e-3;
        for _ in 0..100 {
            p.step(&m, &vc, dt).unwrap();
        }
        assert!(p.saturated(), "leg 3 asked past the limit");
        let t = 0.1;
        for i in 0..3 {
            let (tau, v) = (params.time_constant[i], vc[i].clamp(-0.05, 0.05));
            // x(t) = v·(t − τ(1 − e^{−t/τ})), v(t) = v(1 − e^{−t/τ}).
            let x = v * (t - tau * (1.0 - (-t / tau).exp()));
            assert!((p.lengths()[i] - start[i] - x).abs() < 1e-15, "leg {i}");
            assert!((p.velocity()[i] - v * (1.0 - (-t / tau).exp())).abs() < 1e-15);
        }
        assert!(p.step(&m, &Vector3::new(f64::NAN, 0.0, 0.0), dt).is_err());
        assert!(VelocityPlant::new(VelocityDriveParameters {
            max_velocity: 0.0,
            ..params
        })
        .is_err());
    }
}
