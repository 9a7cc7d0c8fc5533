//! A velocity-mode leg drive, as parameters: each leg's velocity loop is
//! first order, `v̇ = (sat(v_c) − v)/τ`, with the commanded velocity `v_c`
//! saturated at the drive's limit — the model of a servo amplifier in
//! velocity mode fed ±10 V (through LinuxCNC's `pwmgen` or an analog card),
//! whose own loop is much faster than the position loop around it.
//!
//! Velocity-mode drives are checked before a plant runs them:
//!
//! ```
//! use rps3_sim::actuator::VelocityDriveParameters;
//! let good = VelocityDriveParameters { time_constant: [0.01; 3], max_velocity: 0.05 };
//! good.validate()?;
//! let bad = VelocityDriveParameters { time_constant: [0.01, -1.0, 0.01], max_velocity: 0.05 };
//! assert!(bad.validate().is_err());
//! # Ok::<(), rps3_core::Error>(())
//! ```

use rps3_core::error::{Error, Result};

/// Three velocity-mode drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityDriveParameters {
    /// Each leg's velocity-loop time constant τ, s.
    pub time_constant: [f64; 3],
    /// The drives' velocity limit, m/s.
    pub max_velocity: f64,
}

impl VelocityDriveParameters {
    /// Errors naming the first setting the plant cannot run.
    pub fn validate(&self) -> Result<()> {
        if !self
            .time_constant
            .iter()
            .all(|t| t.is_finite() && *t > 0.0 && *t <= 10.0)
        {
            return Err(Error::InvalidParameter {
                name: "velocity drive time constant (> 0, ≤ 10 s)",
            });
        }
        if !(self.max_velocity.is_finite() && self.max_velocity > 0.0) {
            return Err(Error::InvalidParameter {
                name: "velocity drive max velocity (> 0 m/s)",
            });
        }
        Ok(())
    }
}
