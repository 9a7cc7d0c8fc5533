//! The plant interface and the ARX leg plant.
//!
//! A [`Plant`] takes one command per control period and reports the true leg
//! lengths. The ARX plant runs the identified leg model (3.26), ZOH-discretized
//! at the control period, per leg, in deviation coordinates: each leg's output
//! is its displacement from the start length. The rigid-body plant of force
//! control (and a real drive) implement the same trait.
//!
//! The identified legs extend under a positive command:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::{leg_lengths, Pose};
//! use rps3_core::Machine;
//! use rps3_sim::sim::{ArxPlant, Plant};
//! let m = Machine::thesis();
//! let q = Pose::new(0.27, 0.0, 0.0);
//! let mut plant = ArxPlant::thesis(1e-3)?;
//! plant.reset(&m, &q, &leg_lengths(&m, &q));
//! for _ in 0..100 {
//!     plant.step(&m, &Vector3::new(1e-3, 0.0, -1e-3), 1e-3)?;
//! }
//! let moved = plant.lengths().to_vector() - leg_lengths(&m, &q).to_vector();
//! assert!(moved.x > 0.0 && moved.y.abs() < 1e-15 && moved.z < 0.0);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::actuator::{metres_per_control_unit, DiscreteLeg, LegTransferFunction};
use nalgebra::Vector3;
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::machine::Machine;

/// What the simulator drives.
pub trait Plant {
    /// Put the plant at rest at pose `start` with leg lengths `start_lengths`.
    fn reset(&mut self, machine: &Machine, start: &Pose, start_lengths: &LegLengths);
    /// True leg lengths now, m.
    fn lengths(&self) -> LegLengths;
    /// Advance one control period `dt` under `command`. Errors: a non-finite
    /// state (the simulator faults the run).
    fn step(&mut self, machine: &Machine, command: &Vector3<f64>, dt: f64) -> Result<()>;
    /// `command` in the drive's own input unit, the one conversion the
    /// plant's drive model makes (the identified legs' control units, the
    /// rig card's pulses); the identity where the command is already it
    /// (forces, N). What a run records as its command.
    fn drive_command(&self, command: &Vector3<f64>) -> Vector3<f64> {
        *command
    }
    /// Actuator forces, N, where the plant has them.
    fn forces(&self) -> Option<Vector3<f64>> {
        None
    }
    /// Contact force on the environment in pose coordinates, where the plant
    /// models contact.
    fn contact_force(&self) -> Option<Vector3<f64>> {
        None
    }
    /// Whether one of the plant's own limits acted in the last step (the
    /// rig's card pulse rate); the run's `saturated` flag includes it.
    fn saturated(&self) -> bool {
        false
    }
}

/// Three ARX legs (3.26), each with its own transfer function, driven by a
/// leg displacement command (m), which the legs take as control units:
/// the command over [`metres_per_control_unit`].
#[derive(Clone, Copy, Debug)]
pub struct ArxPlant {
    /// The legs' transfer functions (kept to re-discretize on a new period).
    pub legs: [LegTransferFunction; 3],
    discrete: [DiscreteLeg; 3],
    state: [Vector3<f64>; 3],
    start: LegLengths,
    metres_per_unit: f64,
}

impl ArxPlant {
    /// Legs with transfer functions `legs`, discretized at period `dt`.
    /// Errors: invalid `dt` or coefficients.
    pub fn new(legs: [LegTransferFunction; 3], dt: f64) -> Result<Self> {
        let discrete = [
            legs[0].discretize(dt)?,
            legs[1].discretize(dt)?,
            legs[2].discretize(dt)?,
        ];
        Ok(Self {
            legs,
            discrete,
            state: [Vector3::zeros(); 3],
            start: LegLengths::default(),
            metres_per_unit: metres_per_control_unit(),
        })
    }

    /// Three identical thesis legs (3.26) at period `dt`.
    pub fn thesis(dt: f64) -> Result<Self> {
        Self::new([LegTransferFunction::thesis(); 3], dt)
    }

    /// The discretized legs.
    pub fn discrete(&self) -> &[DiscreteLeg; 3] {
        &self.discrete
    }

    /// One period with the legs' own input, control units `u` (what a C host
    /// driving the identified legs sends; [`Plant::step`] converts a
    /// displacement command into it).
    pub fn step_control_units(&mut self, u: &Vector3<f64>, dt: f64) -> Result<()> {
        if (dt - self.discrete[0].dt).abs() > 1e-12 * dt.abs().max(1.0) {
            return Err(Error::InvalidParameter {
                name: "dt (plant was discretized at another period)",
            });
        }
        for i in 0..3 {
            let next = self.discrete[i].step(&self.state[i], u[i]);
            if !next.iter().all(|x| x.is_finite()) {
                return Err(Error::NonFinite {
                    input: "plant state",
                });
            }
            self.state[i] = next;
        }
        Ok(())
    }
}

impl Plant for ArxPlant {
    fn reset(&mut self, _machine: &Machine, _start: &Pose, start_lengths: &LegLengths) {
        self.state = [Vector3::zeros(); 3];
        self.start = *start_lengths;
    }

    fn drive_command(&self, command: &Vector3<f64>) -> Vector3<f64> {
        command / self.metres_per_unit
    }

    fn lengths(&self) -> LegLengths {
        LegLengths::new(
            self.start[0] + self.discrete[0].output(&self.state[0]),
            self.start[1] + self.discrete[1].output(&self.state[1]),
            self.start[2] + self.discrete[2].output(&self.state[2]),
        )
    }

    fn step(&mut self, _machine: &Machine, command: &Vector3<f64>, dt: f64) -> Result<()> {
        self.step_control_units(&self.drive_command(command), dt)
    }
}
