//! A law run from joint commands: what a drive, a CNC's motion planner
//! (LinuxCNC's joint commands) or a PLC hands a controller is a leg position
//! per leg and period, not a pose with its rates. [`JointFed`] holds the
//! machine and the controller, turns each cycle's commanded leg readings
//! (joint positions: the lengths less [`Machine::leg_offset`]) into the
//! reference pose by forward kinematics (warm-started from the last one) and
//! its rate and acceleration by backward differences, and steps the law.
//!
//! Commands no pose has (forward kinematics fails) hand the law a reference
//! it refuses, so that its fault latch and safe stop take over; the
//! differences are one and two periods late by construction (the price of a
//! reference known only as positions).
//!
//! A host that has the planner's pose itself (LinuxCNC's `axis.L.pos-cmd`,
//! ahead of the interpolated joint commands) feeds it with
//! [`JointFed::cycle_pose`]: no forward kinematics, the same differences.
//! Why backward differences for the rate: the planner publishes positions
//! only (motion exports no axis velocity outside teleop), a central
//! difference needs the next period's position (a period of delay on the
//! whole reference, which is what the pose feed removes), and the backward
//! difference of a planner's piecewise-polynomial position is its exact mean
//! rate over the last period — the rate half a period late, where the joint
//! commands' pose is two periods late in position itself.
//!
//! Fed joint commands (as LinuxCNC's motion gives them), the controller recovers the reference pose by forward kinematics:
//!
//! ```
//! use rps3_core::control::{ContourGains, JointFed, PidGains, PositionConfig, PositionController, PositionLaw, ServoConfig};
//! use rps3_core::kinematics::{leg_lengths, ForwardOptions, Pose, ThesisModel};
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let pid = PidGains::new(80.0, 0.0, 0.0);
//! let gains = ContourGains { position: pid, contour: pid, precompensation_p: 0.0, precompensation_i: 0.0 };
//! let config = PositionConfig::new(PositionLaw::Uncoupled, gains, ServoConfig::new(1e-3, 1.0));
//! let ctrl = PositionController::new(ThesisModel, config)?;
//! let mut fed = JointFed::new(m, ThesisModel, ctrl, 1e-3, ForwardOptions::servo());
//! let q = Pose::new(0.27, 0.02, -0.01);
//! let l = leg_lengths(&m, &q);
//! fed.reset(&l, &l)?;
//! let out = fed.cycle(&l, &l);
//! assert!(out.fault.is_none() && (fed.reference() - q).norm() < 1e-12);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::{Controller, Measurement, StepOutput};
use crate::error::Result;
use crate::kinematics::{ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::scalar::Real;
use crate::trajectory::TrajectorySample;
use nalgebra::Vector3;

/// A controller fed leg-length commands, with its machine and model.
#[derive(Clone, Copy, Debug)]
pub struct JointFed<C, K, T: Real = f64> {
    machine: Machine<T>,
    model: K,
    controller: C,
    dt: T,
    forward: ForwardOptions<T>,
    /// The last reference pose and rate (the backward differences start here).
    reference: Pose<T>,
    rate: Vector3<T>,
}

impl<T: Real, K: KinematicModel<T>, C: Controller<T>> JointFed<C, K, T> {
    /// `controller` on `machine` and `model`, one cycle every `dt` s (its
    /// period); the commands' forward kinematics use `forward` (the servo's
    /// options). It starts at the home pose: call [`JointFed::reset`] first.
    pub fn new(
        machine: Machine<T>,
        model: K,
        controller: C,
        dt: T,
        forward: ForwardOptions<T>,
    ) -> Self {
        let home = machine.home_pose();
        Self {
            machine,
            model,
            controller,
            dt,
            forward,
            reference: home,
            rate: Vector3::zeros(),
        }
    }

    /// The machine.
    pub fn machine(&self) -> &Machine<T> {
        &self.machine
    }

    /// The controller inside.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller inside, to change its settings between cycles.
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// The control period, s.
    pub fn period(&self) -> T {
        self.dt
    }

    /// The reference pose of the last cycle (from the commands).
    pub fn reference(&self) -> Pose<T> {
        self.reference
    }

    /// Forward kinematics of leg readings `legs` from a cold start: the
    /// generous default cap, no stroke check (the servo checks the
    /// measurement itself).
    fn cold(&self, legs: &LegLengths<T>, guess: &Pose<T>) -> Result<Pose<T>> {
        let options = ForwardOptions {
            check_stroke: false,
            ..ForwardOptions::default()
        };
        let lengths = self.machine.length_of_reading(legs);
        self.model
            .forward(&self.machine, &lengths, guess, &options)
            .map(|s| s.pose)
    }

    /// Start at rest with the legs measured at `measured` and commanded to
    /// `commanded`. Errors: forward kinematics of either fails.
    pub fn reset(&mut self, measured: &LegLengths<T>, commanded: &LegLengths<T>) -> Result<()> {
        let start = self.cold(measured, &self.machine.home_pose())?;
        let reference = self.cold(commanded, &start)?;
        self.controller.reset(&self.machine, &start, measured);
        self.reference = reference;
        self.rate = Vector3::zeros();
        Ok(())
    }

    /// Start at rest with the legs measured at `measured` and the pose
    /// commanded to `commanded` ([`JointFed::cycle_pose`]'s reset). Errors:
    /// forward kinematics of the measurement fails, or `commanded` is not finite.
    pub fn reset_pose(&mut self, measured: &LegLengths<T>, commanded: &Pose<T>) -> Result<()> {
        crate::error::ensure_finite(commanded, "commanded pose")?;
        let start = self.cold(measured, commanded)?;
        self.controller.reset(&self.machine, &start, measured);
        self.reference = *commanded;
        self.rate = Vector3::zeros();
        Ok(())
    }

    /// One cycle: the legs commanded to `commanded`, measured at `measured`.
    pub fn cycle(&mut self, commanded: &LegLengths<T>, measured: &LegLengths<T>) -> StepOutput<T> {
        let lengths = self.machine.length_of_reading(commanded);
        let solved = self
            .model
            .forward(&self.machine, &lengths, &self.reference, &self.forward);
        self.step(solved.ok().map(|s| s.pose), measured)
    }

    /// One cycle fed the commanded pose itself (a planner's world command),
    /// measured at `measured`: [`JointFed::cycle`] without its forward
    /// kinematics. A non-finite pose is a reference the servo refuses.
    pub fn cycle_pose(&mut self, commanded: &Pose<T>, measured: &LegLengths<T>) -> StepOutput<T> {
        let finite = commanded.iter().all(|x| x.is_finite());
        self.step(finite.then_some(*commanded), measured)
    }

    /// The law's step on reference pose `pose` (None: none could be formed)
    /// with its backward differences.
    fn step(&mut self, pose: Option<Pose<T>>, measured: &LegLengths<T>) -> StepOutput<T> {
        let sample = match pose {
            Some(q) => {
                let rate = (q - self.reference) / self.dt;
                let acceleration = (rate - self.rate) / self.dt;
                self.reference = q;
                self.rate = rate;
                TrajectorySample {
                    q,
                    qd: rate,
                    qdd: acceleration,
                }
            }
            // No pose: a reference the servo refuses.
            None => {
                let nan = T::of(f64::NAN);
                TrajectorySample {
                    q: Pose::new(nan, nan, nan),
                    qd: Vector3::zeros(),
                    qdd: Vector3::zeros(),
                }
            }
        };
        self.controller
            .step(&self.machine, &sample, &Measurement::lengths(*measured))
    }
}
