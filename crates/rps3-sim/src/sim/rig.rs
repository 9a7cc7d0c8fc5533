//! The rig as it was (thesis §4.1, §4.4): what a leg-length command went
//! through on the thesis's machine, as a [`Plant`].
//!
//! * **The card** (ADLINK PCI-8134): the PC hands it one target per leg every
//!   command period (the thesis: points were sent every 0.1 s), in whole
//!   pulses (1 pulse = 1 µm of leg). The card emits the difference to the
//!   pulses already sent as a pulse train spread evenly over the next period,
//!   at most `max_pulse_rate` pulses/s (2.4 Mpps); a difference the period
//!   cannot carry at that rate is sent at the limit, the rest carried into the
//!   next period, and the plant reports itself saturated.
//! * **The drives** (Panasonic MINAS, position mode): each leg follows its
//!   pulse count through a pure delay and a second-order position loop,
//!   `ÿ = ω²(r(t − τ) − y) − 2ζω ẏ` — the smallest structure with a delay
//!   (Table 4.1's delay times), an overshoot and oscillation (its leg 2) and
//!   the unity gain of a position-mode servo; per-leg `τ`, `ω`, `ζ`.
//!   Integrated exactly for a piecewise-constant pulse count over substeps of
//!   at most [`RigParameters::substep`].
//!
//! The scale (1 µm, read no faster than every 10 ms) is the sensor's part
//! (`quantization`, `read_period`). What the controller's command means
//! here: a leg target, m from the start length, which the card takes in
//! whole pulses (the command over `pulse`; in a scenario the card is fed
//! the planned points beside the law's correction, [`super::CardFeed`], so
//! the correction is an offset on the next commanded position).
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_sim::actuator::{RigCard, RigLeg, RigParameters};
//! use rps3_core::kinematics::{LegLengths, Pose};
//! use rps3_sim::sim::{Plant, RigPlant};
//! use rps3_core::Machine;
//!
//! let leg = RigLeg { delay: 1e-3, frequency: 250.0, damping: 0.8 };
//! let params = RigParameters { legs: [leg; 3], card: RigCard::thesis(), substep: 1e-3 };
//! let machine = Machine::thesis();
//! let start = LegLengths::new(0.28, 0.28, 0.28);
//! let mut rig = RigPlant::new(params, 0.01)?; // the controller's period, s
//! rig.reset(&machine, &Pose::default(), &start);
//! // Command leg 1 to 100.4 µm past its start: the card takes whole pulses
//! // (1 µm) at its next 0.1 s target and spreads them over the period.
//! for _ in 0..30 {
//!     rig.step(&machine, &Vector3::new(100.4e-6, 0.0, 0.0), 0.01)?;
//! }
//! let moved = rig.lengths()[0] - start[0];
//! assert!((moved - 100e-6).abs() < 1e-8, "{moved}");
//! assert!(!rig.saturated());
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::plant::Plant;
pub use crate::actuator::rig::{RigCard, RigLeg, RigParameters};
use nalgebra::{Matrix2, Vector2, Vector3};
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::{LegLengths, Pose};
use rps3_core::machine::Machine;

/// Longest drive delay the plant holds, in substeps.
pub const MAX_DELAY_SUBSTEPS: usize = 1024;

/// The rig's legs as a plant.
#[derive(Clone, Debug)]
pub struct RigPlant {
    params: RigParameters,
    dt: f64,
    substeps: u32,
    h: f64,
    phi: [Matrix2<f64>; 3],
    gamma: [Vector2<f64>; 3],
    /// Each drive's delay in substeps: whole part and fraction (the command
    /// is interpolated between the two substeps it falls between).
    delay: [usize; 3],
    delay_fraction: [f64; 3],
    state: [Vector2<f64>; 3],
    start: LegLengths,
    /// Plant time since reset, in substeps.
    tick: u64,
    /// Substeps per command period.
    period_ticks: u64,
    /// Pulses emitted so far (the drives' commanded position).
    emitted: [i64; 3],
    /// Pulses emitted when the current train began, and its target.
    train_from: [i64; 3],
    target: [i64; 3],
    /// Pulses per substep of the current train (signed, fractional).
    per_tick: [f64; 3],
    train_tick: u64,
    saturated: bool,
    /// Commanded positions of the last `MAX_DELAY_SUBSTEPS` substeps (pulses).
    history: [[i64; 3]; MAX_DELAY_SUBSTEPS],
}

impl RigPlant {
    /// The rig at control period `dt`. Errors: invalid parameters, a
    /// command period that is not a whole number of substeps, a delay longer
    /// than the plant holds.
    pub fn new(params: RigParameters, dt: f64) -> Result<Self> {
        params.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        // Substeps that divide both the control and the command period.
        let substeps = libm::ceil(dt / params.substep - 1e-9).max(1.0) as u32;
        let h = dt / f64::from(substeps);
        let period_ticks = libm::round(params.card.command_period / h);
        if period_ticks < 1.0
            || (period_ticks * h - params.card.command_period).abs()
                > 1e-9 * params.card.command_period.max(1.0)
        {
            return Err(Error::InvalidParameter {
                name: "rig command_period (a whole number of integration substeps of dt)",
            });
        }
        let mut phi = [Matrix2::zeros(); 3];
        let mut gamma = [Vector2::zeros(); 3];
        let mut delay = [0usize; 3];
        let mut delay_fraction = [0.0; 3];
        for i in 0..3 {
            let (p, g) = params.legs[i]
                .discretize(h)
                .ok_or(Error::InvalidParameter {
                    name: "rig leg dynamics (matrix exponential failed)",
                })?;
            phi[i] = p;
            gamma[i] = g;
            let d = params.legs[i].delay / h;
            if d + 1.0 >= MAX_DELAY_SUBSTEPS as f64 {
                return Err(Error::InvalidParameter {
                    name: "rig leg delay (longer than the plant holds at this substep)",
                });
            }
            delay[i] = libm::floor(d) as usize;
            delay_fraction[i] = d - libm::floor(d);
        }
        Ok(Self {
            params,
            dt,
            substeps,
            h,
            phi,
            gamma,
            delay,
            delay_fraction,
            state: [Vector2::zeros(); 3],
            start: LegLengths::default(),
            tick: 0,
            period_ticks: period_ticks as u64,
            emitted: [0; 3],
            train_from: [0; 3],
            target: [0; 3],
            per_tick: [0.0; 3],
            train_tick: 0,
            saturated: false,
            history: [[0; 3]; MAX_DELAY_SUBSTEPS],
        })
    }

    /// The parameters.
    pub fn parameters(&self) -> &RigParameters {
        &self.params
    }

    /// Pulses the card has emitted per leg since reset (the drives' command).
    pub fn emitted(&self) -> [i64; 3] {
        self.emitted
    }

    /// The card's current target per leg, pulses from the start length.
    pub fn target(&self) -> [i64; 3] {
        self.target
    }

    /// Take a new target (at a command-period boundary).
    fn new_train(&mut self, command: &Vector3<f64>) {
        let c = &self.params.card;
        // Per substep at most this many pulses (the rate limit).
        let limit = c.max_pulse_rate * self.h;
        self.saturated = false;
        for i in 0..3 {
            // Whole pulses; a command beyond i64 is clamped (never reached in practice).
            let t = libm::round(command[i].clamp(-9.0e15, 9.0e15)) as i64;
            self.target[i] = t;
            self.train_from[i] = self.emitted[i];
            let wanted = (t - self.emitted[i]) as f64 / self.period_ticks as f64;
            if wanted.abs() > limit {
                self.saturated = true;
            }
            self.per_tick[i] = wanted.clamp(-limit, limit);
        }
        self.train_tick = self.tick;
    }
}

impl Plant for RigPlant {
    fn reset(&mut self, _machine: &Machine, _start: &Pose, start_lengths: &LegLengths) {
        self.state = [Vector2::zeros(); 3];
        self.start = *start_lengths;
        self.tick = 0;
        self.emitted = [0; 3];
        self.train_from = [0; 3];
        self.target = [0; 3];
        self.per_tick = [0.0; 3];
        self.train_tick = 0;
        self.saturated = false;
        self.history = [[0; 3]; MAX_DELAY_SUBSTEPS];
    }

    fn lengths(&self) -> LegLengths {
        LegLengths::new(
            self.start[0] + self.state[0].x,
            self.start[1] + self.state[1].x,
            self.start[2] + self.state[2].x,
        )
    }

    fn drive_command(&self, command: &Vector3<f64>) -> Vector3<f64> {
        command / self.params.card.pulse
    }

    fn step(&mut self, _machine: &Machine, command: &Vector3<f64>, dt: f64) -> Result<()> {
        if (dt - self.dt).abs() > 1e-12 * dt.abs().max(1.0) {
            return Err(Error::InvalidParameter {
                name: "dt (the rig plant was built for another period)",
            });
        }
        if !command.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinite {
                input: "rig command",
            });
        }
        let pulse = self.params.card.pulse;
        let target = self.drive_command(command);
        for _ in 0..self.substeps {
            if self.tick.is_multiple_of(self.period_ticks) {
                self.new_train(&target);
            }
            self.tick += 1;
            // The train so far, in whole pulses, never past its target.
            let n = (self.tick - self.train_tick) as f64;
            for i in 0..3 {
                let sent = libm::trunc(self.per_tick[i] * n) as i64;
                let from = self.train_from[i];
                let to = self.target[i];
                let e = from + sent;
                self.emitted[i] = if to >= from { e.min(to) } else { e.max(to) };
            }
            let slot = (self.tick as usize) % MAX_DELAY_SUBSTEPS;
            self.history[slot] = self.emitted;
            let tick = self.tick as usize;
            for i in 0..3 {
                // The command `delay` ago, between two substeps' values;
                // before the run began the drive saw the start (0).
                let history = &self.history;
                let at = |back: usize| -> f64 {
                    if tick < back {
                        0.0
                    } else {
                        let slot = (tick + MAX_DELAY_SUBSTEPS - back) % MAX_DELAY_SUBSTEPS;
                        history[slot][i] as f64
                    }
                };
                let (d, f) = (self.delay[i], self.delay_fraction[i]);
                let r = if f > 0.0 {
                    (1.0 - f) * at(d) + f * at(d + 1)
                } else {
                    at(d)
                };
                let next = self.phi[i] * self.state[i] + self.gamma[i] * (r * pulse);
                if !next.iter().all(|x| x.is_finite()) {
                    return Err(Error::NonFinite {
                        input: "rig drive state",
                    });
                }
                self.state[i] = next;
            }
        }
        Ok(())
    }

    /// Whether the latest target could not be reached within its command
    /// period at the card's largest pulse rate.
    fn saturated(&self) -> bool {
        self.saturated
    }
}
