//! The rig's card feed (thesis §4.4): what the PC sent the PCI-8134 card
//! beside the law's output. The card takes leg targets, so every cycle the
//! planned leg displacement is added to the position law's correction —
//! the planned point, taken every `point_period` and reached one period
//! later (linear in between, run `lead` ahead of the command path's
//! latency), or the reference itself with no point period; with
//! `precompensation`, CCPM's precompensated target instead of the
//! reference. Open loop on the card is the feed alone.
//!
//! This is the card's business, not the controller's: [`CardFeed`] wraps
//! any f64 position controller ([`super::feed::Fed`]), and a law that
//! faulted is left to its safe stop (the feed stops with it).
//!
//! A position controller fed to the rig's card, the card taking the planned trajectory plus its correction:
//!
//! ```
//! use rps3_core::control::{PositionController, PositionLaw};
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::presets;
//! let m = Machine::thesis();
//! let ctrl = PositionController::new(ThesisModel, presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM))?;
//! use rps3_sim::sim::{CardFeed, CardFeedOptions};
//! use rps3_core::control::Controller;
//! let options = CardFeedOptions { point_period: 0.0, lead: 0.0, precompensation: false, open_loop: false };
//! let fed = CardFeed::new(ctrl, options, 0.01);
//! assert_eq!(fed.period(), 0.01);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::feed::{Fed, Feed};
use rps3_core::control::{Controller, StepOutput};
use rps3_core::kinematics::LegLengths;

/// How the card is fed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CardFeedOptions {
    /// The PC's point period, s (0: the reference every cycle).
    pub point_period: f64,
    /// How far ahead of the point feed the law's command runs, s (the card's
    /// command period, which its own point moves do not wait).
    pub lead: f64,
    /// CCPM: feed its precompensated target, not the reference.
    pub precompensation: bool,
    /// The law is open loop: the feed is the whole command.
    pub open_loop: bool,
}

/// A position controller whose command the card receives on top of the
/// planned feed.
pub type CardFeed<C> = Fed<C, Card>;

impl<C: Controller> CardFeed<C> {
    /// Feed `inner` (an f64 position controller at period `dt`, s).
    pub fn new(inner: C, options: CardFeedOptions, dt: f64) -> Self {
        Fed::with(inner, Card::new(options, dt))
    }
}

/// The card's feed: its options and the planned points it holds.
#[derive(Clone, Copy, Debug)]
pub struct Card {
    options: CardFeedOptions,
    dt: f64,
    start: LegLengths,
    /// The last two planned points and when the newer one was taken.
    points: [LegLengths; 2],
    point_time: f64,
    cycles: u64,
}

impl Card {
    /// The feed of `options` for a controller at period `dt`, s.
    pub fn new(options: CardFeedOptions, dt: f64) -> Self {
        Self {
            options,
            dt,
            start: LegLengths::default(),
            points: [LegLengths::default(); 2],
            point_time: f64::NEG_INFINITY,
            cycles: 0,
        }
    }

    /// The fed leg lengths this cycle, from the reference lengths `l_ref`.
    fn feed(&mut self, l_ref: LegLengths) -> LegLengths {
        let period = self.options.point_period;
        if period <= 0.0 {
            return l_ref;
        }
        let time = self.cycles as f64 * self.dt;
        if time >= self.point_time + period - 1e-9 * period {
            self.points = [self.points[1], l_ref];
            self.point_time = if self.point_time.is_finite() {
                self.point_time + period
            } else {
                time
            };
        }
        let lead = self.options.lead.clamp(0.0, period);
        let s = ((time + lead - self.point_time) / period).clamp(0.0, 1.0 + lead / period);
        let [a, b] = self.points;
        a + (b.as_vector() - a.as_vector()) * s
    }
}

impl Feed for Card {
    fn reset(&mut self, start_lengths: &LegLengths) {
        self.start = *start_lengths;
        self.points = [*start_lengths; 2];
        self.point_time = f64::NEG_INFINITY;
        self.cycles = 0;
    }

    /// The law's output with the feed added (a faulted law's is its own).
    fn fed(&mut self, mut out: StepOutput, _dt: f64) -> StepOutput {
        if out.fault.is_some() {
            return out;
        }
        let d = &out.diagnostics;
        let (l_ref, target) = (d.lengths_reference, d.lengths_target);
        let feed = self.feed(l_ref);
        self.cycles += 1;
        if self.options.open_loop {
            out.command = feed - self.start;
        } else {
            let fed = if self.options.precompensation {
                feed + (target - l_ref)
            } else {
                feed
            };
            out.command += fed - self.start;
        }
        out
    }
}
