//! The rig's drive chain as parameters (thesis §4.1): the motion card's
//! pulse trains and each leg's position-mode drive — what the machine
//! description file's `[rig]` group holds and [`crate::sim::RigPlant`] runs.
//! Identified from the thesis's own measurements (Table 4.1, the open-loop
//! row of Tables 4.2/4.3) by `python/rps3/rig.py`.
//!
//! The rig's card as the thesis describes it: a target every 0.1 s, in 1 µm pulses:
//!
//! ```
//! use rps3_sim::actuator::RigCard;
//! let card = RigCard::thesis();
//! assert_eq!((card.command_period, card.pulse), (0.1, 1e-6));
//! ```

use nalgebra::{Matrix2, Vector2};
use rps3_core::error::{Error, Result};

/// One leg's drive in position mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigLeg {
    /// Pure delay τ, s.
    pub delay: f64,
    /// Natural frequency ω of the position loop, rad/s.
    pub frequency: f64,
    /// Damping ratio ζ.
    pub damping: f64,
}

/// The motion card, and how the PC fed it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigCard {
    /// The card takes a new target every this many seconds.
    pub command_period: f64,
    /// The PC's planned points come every this many seconds, each reached
    /// one period later (the feed between points a pulse train); the
    /// controller's correction goes to the card at its own rate. 0: no point
    /// structure (the reference goes to the card with the correction).
    pub point_period: f64,
    /// Leg travel of one pulse, m.
    pub pulse: f64,
    /// Largest pulse rate, pulses/s.
    pub max_pulse_rate: f64,
}

impl RigCard {
    /// The thesis's card as one reading of it: every command through a 0.1 s
    /// target period, no separate point feed; 1 µm pulses, 2.4 Mpps.
    pub const fn thesis() -> Self {
        Self {
            command_period: 0.1,
            point_period: 0.0,
            pulse: 1e-6,
            max_pulse_rate: 2.4e6,
        }
    }
}

/// The rig's drive chain: card and three drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigParameters {
    /// Legs 1, 2, 3.
    pub legs: [RigLeg; 3],
    /// The card.
    pub card: RigCard,
    /// Largest integration substep, s.
    pub substep: f64,
}

impl RigParameters {
    /// Errors naming the first setting the plant cannot run.
    pub fn validate(&self) -> Result<()> {
        let ok = |x: f64, lo: f64, hi: f64| x.is_finite() && x >= lo && x <= hi;
        for leg in &self.legs {
            if !ok(leg.delay, 0.0, 1.0) {
                return Err(Error::InvalidParameter {
                    name: "rig leg delay (0 … 1 s)",
                });
            }
            if !(ok(leg.frequency, 0.0, 1e5) && leg.frequency > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "rig leg frequency (> 0, ≤ 1e5 rad/s)",
                });
            }
            if !ok(leg.damping, 0.0, 100.0) {
                return Err(Error::InvalidParameter {
                    name: "rig leg damping (0 … 100)",
                });
            }
        }
        let c = &self.card;
        if !ok(c.point_period, 0.0, 10.0) {
            return Err(Error::InvalidParameter {
                name: "rig point_period (0 … 10 s)",
            });
        }
        if !(ok(c.command_period, 1e-4, 10.0)
            && ok(c.pulse, 1e-9, 1e-3)
            && c.max_pulse_rate.is_finite()
            && c.max_pulse_rate > 0.0)
        {
            return Err(Error::InvalidParameter {
                name:
                    "rig card (command_period 1e-4 … 10 s, pulse 1e-9 … 1e-3 m, max_pulse_rate > 0)",
            });
        }
        if !(ok(self.substep, 1e-6, 0.1) && self.substep > 0.0) {
            return Err(Error::InvalidParameter {
                name: "rig substep (1e-6 … 0.1 s)",
            });
        }
        Ok(())
    }
}

impl RigLeg {
    /// The exact discretization of `ÿ = ω²(r − y) − 2ζω ẏ` over `h` for a
    /// constant `r`: `x⁺ = Φ x + Γ r`, `x = (y, ẏ)`.
    pub fn discretize(&self, h: f64) -> Option<(Matrix2<f64>, Vector2<f64>)> {
        let w = self.frequency;
        let z = self.damping;
        // Van Loan: exp([[A, B], [0, 0]] h) with A = [[0, 1], [−ω², −2ζω]], B = (0, ω²).
        let m = nalgebra::Matrix3::new(
            0.0,
            h,
            0.0,
            -w * w * h,
            -2.0 * z * w * h,
            w * w * h,
            0.0,
            0.0,
            0.0,
        );
        let e = crate::actuator::expm::expm(&m)?;
        let phi = Matrix2::new(e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]);
        let gamma = Vector2::new(e[(0, 2)], e[(1, 2)]);
        Some((phi, gamma))
    }
}
