//! The closed loop, one control period per step.
//!
//! Cycle k at `t = k·T`: sample the reference, measure the plant through the
//! sensor, run the controller, push its command through the delay line (the
//! thesis's rig lagged by whole periods), advance the plant one period, and
//! emit a [`CycleRecord`]. The run stops at the end of the trajectory, when
//! the sink asks to stop, or after a fault: at once by default, or after
//! [`SimulationOptions::after_fault`] seconds of the controller's safe stop.
//!
//! One control period `dt` runs everything. The sensor may be read only every
//! [`SimulationOptions::read_every`] periods (the reading is held in between)
//! and the actuator may take a new command only every
//! [`SimulationOptions::update_every`] periods (the last one is held: a
//! zero-order hold), as on a rig whose card read positions every 10 ms and
//! took points every 0.1 s. A controller built for another period is refused.
//!
//! One cycle at a time: each record holds the reference, the measurement and the command of its cycle.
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
//! let first = sim.step().unwrap();
//! assert_eq!((first.index, first.t), (0, 0.0));
//! let second = sim.step().unwrap();
//! assert!((second.t - 0.01).abs() < 1e-15);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::plant::Plant;
use super::sensor::Sensor;
use super::sink::Sink;
use crate::trajectory::{path_distance, PathIndex, PathTrack, Trajectory};
use nalgebra::Vector3;
use rps3_core::control::{Controller, Fault, FaultCause, Measurement};
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::{
    checked_lengths, forward_step_certified, ForwardOptions, KinematicModel, LegLengths, Pose,
};
use rps3_core::machine::Machine;

/// Longest command delay, in control periods.
pub const MAX_DELAY: usize = 16;

/// Settings of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationOptions {
    /// Control period T, s (default 0.01 s; down to 1e-4 s).
    pub dt: f64,
    /// The leg-length sensor.
    pub sensor: Sensor,
    /// Command delay in whole periods, 0..=[`MAX_DELAY`].
    pub delay: usize,
    /// The sensor is read every this many periods (≥ 1).
    pub read_every: u32,
    /// The actuator takes a new command every this many periods (≥ 1).
    pub update_every: u32,
    /// Seconds the run goes on after a fault, so the safe stop is seen (0: stop at once).
    pub after_fault: f64,
    /// Compute the true pose and its distance to the path every cycle
    /// (`CycleRecord::pose_true`, `path_distance_*`, `path_error`): a forward
    /// kinematics solve and a nearest-point search a cycle, a share of the
    /// run the criterion group `run_7s_1khz` measures (`ccpm_arx_metrics`
    /// against `ccpm_arx`, benches/REPORT.md), so off by default here for raw
    /// speed; a [`crate::Scenario`] turns it on unless `path_metrics = false`
    /// (and gives the search its cells, [`Simulator::set_path_index`]).
    pub path_metrics: bool,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            dt: 0.01,
            sensor: Sensor::ideal(),
            delay: 0,
            read_every: 1,
            update_every: 1,
            after_fault: 0.0,
            path_metrics: false,
        }
    }
}

impl SimulationOptions {
    /// Errors naming the first inadmissible setting.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt >= 1e-5) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        if self.delay > MAX_DELAY {
            return Err(Error::InvalidParameter { name: "delay" });
        }
        if self.read_every == 0 {
            return Err(Error::InvalidParameter { name: "read_every" });
        }
        if self.update_every == 0 {
            return Err(Error::InvalidParameter {
                name: "update_every",
            });
        }
        if !(self.after_fault.is_finite() && self.after_fault >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "after_fault",
            });
        }
        self.sensor.validate()
    }
}

/// Everything about one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRecord {
    /// Cycle index.
    pub index: u64,
    /// Time, s.
    pub t: f64,
    /// Desired pose `q_d`.
    pub pose_desired: Pose,
    /// Desired rate `q̇_d`.
    pub velocity_desired: Vector3<f64>,
    /// Pose from forward kinematics of the measurement.
    pub pose_actual: Pose,
    /// `IK(q_d)`, m.
    pub lengths_reference: LegLengths,
    /// Reference the position loop follows (CCPM: `L_f`), m.
    pub lengths_target: LegLengths,
    /// Measured leg readings (the lengths less the machine's leg offsets), m.
    pub lengths: LegLengths,
    /// True lengths, m.
    pub lengths_true: LegLengths,
    /// True pose: forward kinematics of the true lengths under the truth
    /// model (zero unless `path_metrics`). Where that fails
    /// (`pose_true_valid` false: lengths no platform can take, which
    /// independent legs can reach), the last pose it found.
    pub pose_true: Pose,
    /// Whether forward kinematics of this cycle's true lengths succeeded
    /// (false without `path_metrics`): `pose_true` and the path columns
    /// describe this cycle only where it is true.
    pub pose_true_valid: bool,
    /// True contour error, z: distance of the true z from the path's z values, m.
    pub path_distance_z: f64,
    /// True contour error, (α, β): distance from the path's (α, β) curve, rad.
    pub path_distance_ab: f64,
    /// Nearest path point minus the true pose, (z, α, β).
    pub path_error: Vector3<f64>,
    /// Command sent this cycle (before the delay line), in the drive's own
    /// unit ([`Plant::drive_command`]: control units, pulses or N).
    pub command: Vector3<f64>,
    /// Command the actuator applied this cycle (after the delay line and the
    /// update-period hold), in the drive's unit.
    pub command_applied: Vector3<f64>,
    /// Tracking error `q_d − q_a`.
    pub tracking_error: Vector3<f64>,
    /// Contour error `(E_rz, E_orα, E_orβ)`.
    pub contour_error: Vector3<f64>,
    /// Leg position error `IK(q_d) − L`, m.
    pub leg_position_error: Vector3<f64>,
    /// Leg contour error (3.14), m.
    pub leg_contour_error: Vector3<f64>,
    /// Actuator forces, N (zero where the plant has none; see `has_forces`).
    pub forces: Vector3<f64>,
    /// Whether `forces` holds plant forces.
    pub has_forces: bool,
    /// Contact force on the environment (pose coordinates), zero without contact model.
    pub contact_force: Vector3<f64>,
    /// Desired contact force (hybrid control), zero otherwise.
    pub contact_force_desired: Vector3<f64>,
    /// Whether the command was limited this cycle.
    pub saturated: bool,
    /// Forward-kinematics iterations.
    pub fk_iterations: u32,
    /// The fault, when this cycle is in the fault state.
    pub fault: Option<Fault>,
}

impl Default for CycleRecord {
    fn default() -> Self {
        let z = Vector3::zeros();
        Self {
            index: 0,
            t: 0.0,
            pose_desired: Pose::default(),
            velocity_desired: z,
            pose_actual: Pose::default(),
            lengths_reference: LegLengths::default(),
            lengths_target: LegLengths::default(),
            lengths: LegLengths::default(),
            lengths_true: LegLengths::default(),
            pose_true: Pose::default(),
            pose_true_valid: false,
            path_distance_z: 0.0,
            path_distance_ab: 0.0,
            path_error: z,
            command: z,
            command_applied: z,
            tracking_error: z,
            contour_error: z,
            leg_position_error: z,
            leg_contour_error: z,
            forces: z,
            has_forces: false,
            contact_force: z,
            contact_force_desired: z,
            saturated: false,
            fk_iterations: 0,
            fault: None,
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSummary {
    /// Cycles recorded.
    pub cycles: u64,
    /// The fault that stopped it, if any.
    pub fault: Option<Fault>,
    /// Whether the sink stopped it.
    pub stopped_by_sink: bool,
}

/// A closed-loop simulation. Borrows the machine; owns small `Copy` parts.
#[derive(Clone, Copy, Debug)]
pub struct Simulator<'m, K: KinematicModel, C: Controller, P: Plant, T: Trajectory> {
    machine: &'m Machine,
    /// The built machine the plant, the sensor and the truth are (default:
    /// the controller's `machine`).
    true_machine: &'m Machine,
    /// The controller (inspect its state between steps).
    pub controller: C,
    /// The plant.
    pub plant: P,
    trajectory: T,
    model: K,
    options: SimulationOptions,
    sensor: Sensor,
    index: u64,
    cycles: u64,
    delay_line: [Vector3<f64>; MAX_DELAY],
    fault: Option<Fault>,
    /// Cycles left after a fault before the run ends.
    stop_left: u64,
    measured: LegLengths,
    applied: Vector3<f64>,
    truth: Option<AnyModel>,
    pose_true: Pose,
    /// The true poses one and two cycles before `pose_true` (None after a
    /// failed solve): with them the next solve starts from the quadratic
    /// extrapolation, close enough at a servo rate that its one Newton step
    /// proves itself converged ([`forward_step_certified`]).
    pose_true_before: Option<Pose>,
    pose_true_earlier: Option<Pose>,
    path_index: Option<PathIndex<'m>>,
    /// What the path metric's search carries from one cycle to the next.
    path_track: PathTrack,
}

impl<'m, K: KinematicModel, C: Controller, P: Plant, T: Trajectory> Simulator<'m, K, C, P, T> {
    /// A simulation at rest at the trajectory's start. Errors: invalid
    /// options, a controller built for another period, a trajectory of
    /// non-positive or non-finite duration, a start pose outside the limits
    /// (named by the error).
    pub fn new(
        machine: &'m Machine,
        model: K,
        controller: C,
        plant: P,
        trajectory: T,
        options: SimulationOptions,
    ) -> Result<Self> {
        options.validate()?;
        let period = controller.period();
        if libm::fabs(period - options.dt).is_nan()
            || libm::fabs(period - options.dt) > 1e-12 * options.dt
        {
            return Err(Error::InvalidParameter {
                name: "controller period (differs from the simulation's dt)",
            });
        }
        let duration = trajectory.duration();
        if !(duration.is_finite() && duration > 0.0) {
            return Err(Error::InvalidParameter {
                name: "trajectory duration",
            });
        }
        let cycles = libm::floor(duration / options.dt + 1e-9) as u64 + 1;
        let mut sim = Self {
            machine,
            true_machine: machine,
            controller,
            plant,
            trajectory,
            model,
            options,
            sensor: options.sensor,
            index: 0,
            cycles,
            delay_line: [Vector3::zeros(); MAX_DELAY],
            fault: None,
            stop_left: 0,
            measured: LegLengths::default(),
            applied: Vector3::zeros(),
            truth: None,
            pose_true: Pose::default(),
            pose_true_before: None,
            pose_true_earlier: None,
            path_index: None,
            path_track: PathTrack::new(),
        };
        sim.reset()?;
        Ok(sim)
    }

    /// Back to the start (controller, plant, sensor noise, delay line).
    pub fn reset(&mut self) -> Result<()> {
        let start = self.trajectory.sample(0.0).q;
        let lengths = checked_lengths(&self.model, self.machine, &start)?;
        let readings = self.machine.reading_of_length(&lengths);
        self.controller.reset(self.machine, &start, &readings);
        let (true_lengths, true_start) = if self.true_machine == self.machine {
            (lengths, start)
        } else {
            // The built machine stands where the controller put it: at the
            // readings it commanded for the start, through the built
            // machine's own offsets and geometry.
            let true_lengths = self.true_machine.length_of_reading(&readings);
            (true_lengths, self.true_pose(&true_lengths, &start)?)
        };
        self.plant
            .reset(self.true_machine, &true_start, &true_lengths);
        self.sensor = self.options.sensor;
        self.index = 0;
        self.delay_line = [Vector3::zeros(); MAX_DELAY];
        self.fault = None;
        self.stop_left = 0;
        self.measured = readings;
        self.applied = Vector3::zeros();
        self.pose_true = true_start;
        self.pose_true_before = None;
        self.pose_true_earlier = None;
        self.path_track = PathTrack::new();
        Ok(())
    }

    /// The built machine the plant is, the drives read and the truth model
    /// solves for the true pose (its geometry and leg offsets), apart from
    /// the machine the controller believes in; then back to the start,
    /// where the built machine stands at the readings the controller
    /// commanded for the trajectory's start. Set the truth model
    /// ([`Simulator::set_truth`]) first. Errors: forward kinematics of the
    /// built machine fails at the start.
    pub fn set_true_machine(&mut self, true_machine: &'m Machine) -> Result<()> {
        self.true_machine = true_machine;
        self.reset()
    }

    /// The built machine's pose at its true leg lengths `lengths`, solved
    /// by the truth model (default: the simulator's) from `guess`.
    fn true_pose(&self, lengths: &LegLengths, guess: &Pose) -> Result<Pose> {
        let opts = ForwardOptions {
            check_stroke: false,
            ..ForwardOptions::default()
        };
        // The thesis model by its own type: its kinematics inline here.
        match &self.truth {
            Some(AnyModel::Thesis(t)) => self.solve_true_pose(t, lengths, guess, &opts),
            Some(t) => self.solve_true_pose(t, lengths, guess, &opts),
            None => self.solve_true_pose(&self.model, lengths, guess, &opts),
        }
    }

    /// [`Simulator::true_pose`] by `truth`.
    #[inline]
    fn solve_true_pose<M: KinematicModel + ?Sized>(
        &self,
        truth: &M,
        lengths: &LegLengths,
        guess: &Pose,
        opts: &ForwardOptions,
    ) -> Result<Pose> {
        // One evaluation where the guess is close enough for the proof.
        let certified =
            forward_step_certified(truth, self.true_machine, lengths, guess, opts.tolerance);
        if let Ok(Some(solution)) = certified {
            return Ok(solution.pose);
        }
        Ok(truth.forward(self.true_machine, lengths, guess, opts)?.pose)
    }

    /// The model that turns the plant's true lengths into the true pose
    /// (default: the simulator's model).
    pub fn set_truth(&mut self, truth: AnyModel) {
        self.truth = Some(truth);
    }

    /// Cells of this run's trajectory ([`PathIndex`]), for the incremental
    /// search of the path metric; without them each cycle searches the
    /// window from scratch (the same answer, slower).
    pub fn set_path_index(&mut self, index: PathIndex<'m>) {
        self.path_index = Some(index);
    }

    /// Number of cycles a full run has.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Whether the run is over (end of trajectory, or a fault and its
    /// after-fault time spent).
    pub fn finished(&self) -> bool {
        self.index >= self.cycles || (self.fault.is_some() && self.stop_left == 0)
    }

    /// One control period; `None` once finished.
    // Inlined into `run`: a sink that reads little of the record (the
    // benchmarks' null sink) then leaves most of it unbuilt.
    #[inline(always)]
    pub fn step(&mut self) -> Option<CycleRecord> {
        if self.finished() {
            return None;
        }
        let dt = self.options.dt;
        let t = self.index as f64 * dt;
        let reference = self.trajectory.sample(t);
        let lengths_true = self.plant.lengths();
        let every = u64::from(self.options.read_every);
        if self.index.is_multiple_of(every) {
            // The drives read the lengths less the built machine's leg offsets.
            self.measured = self
                .sensor
                .measure(&self.true_machine.reading_of_length(&lengths_true));
        }
        let measured = self.measured;
        let measurement = Measurement {
            lengths: measured,
            contact_force: self.plant.contact_force(),
        };
        let out = self
            .controller
            .step_on_path(self.machine, &self.trajectory, t, &measurement);
        // Delay line: the command computed now is applied `delay` periods later.
        let delayed = if self.options.delay == 0 {
            out.command
        } else {
            let d = self.options.delay;
            let slot = (self.index as usize) % d;
            let old = self.delay_line[slot];
            self.delay_line[slot] = out.command;
            old
        };
        // Zero-order hold: a new command only every `update_every` periods.
        if self
            .index
            .is_multiple_of(u64::from(self.options.update_every))
        {
            self.applied = delayed;
        }
        let applied = self.applied;
        let mut fault = out.fault;
        let mut plant_failed = false;
        if let Err(error) = self.plant.step(self.true_machine, &applied, dt) {
            plant_failed = true;
            fault = Some(Fault {
                cause: FaultCause::Plant,
                error,
            });
        }
        if self.fault.is_none() {
            if fault.is_some() {
                // First fault: the safe stop runs for `after_fault` s, unless
                // the plant itself failed.
                self.fault = fault;
                self.stop_left = if plant_failed {
                    0
                } else {
                    libm::floor(self.options.after_fault / dt + 1e-9) as u64
                };
            }
        } else {
            self.stop_left = if plant_failed {
                0
            } else {
                self.stop_left.saturating_sub(1)
            };
        }
        let (mut path_z, mut path_ab, mut path_error) = (0.0, 0.0, Vector3::zeros());
        let mut pose_true_valid = false;
        if self.options.path_metrics {
            // The independent measure: the plant's true lengths through the
            // truth model, warm-started; a failed solve keeps the last pose.
            // Started from the last three poses' quadratic extrapolation (or
            // the last two's linear one), else from the last pose.
            let now = self.pose_true.to_vector();
            let guess = match (self.pose_true_before, self.pose_true_earlier) {
                (Some(before), Some(earlier)) => {
                    Pose::from_vector((now - before.to_vector()) * 3.0 + earlier.to_vector())
                }
                (Some(before), None) => Pose::from_vector(now * 2.0 - before.to_vector()),
                _ => self.pose_true,
            };
            let solved =
                self.true_pose(&lengths_true, &guess)
                    .or_else(|e| match self.pose_true_before {
                        // Retry from the last pose only if that is not where it started.
                        Some(_) => self.true_pose(&lengths_true, &self.pose_true),
                        None => Err(e),
                    });
            if let Ok(pose) = solved {
                self.pose_true_earlier = self.pose_true_before;
                self.pose_true_before = Some(self.pose_true);
                self.pose_true = pose;
                pose_true_valid = true;
            } else {
                self.pose_true_before = None;
                self.pose_true_earlier = None;
            }
            let d = match &self.path_index {
                Some(index) => {
                    index.track(&self.trajectory, t, &self.pose_true, &mut self.path_track)
                }
                None => path_distance(&self.trajectory, t, &self.pose_true),
            };
            path_z = d.z;
            path_ab = d.ab;
            path_error = Vector3::new(d.error_z, d.error_ab.x, d.error_ab.y);
        }
        let d = out.diagnostics;
        let forces = self.plant.forces();
        let record = CycleRecord {
            index: self.index,
            t,
            pose_desired: reference.q,
            velocity_desired: reference.qd,
            pose_actual: d.pose,
            lengths_reference: d.lengths_reference,
            lengths_target: d.lengths_target,
            lengths: measured,
            lengths_true,
            pose_true: self.pose_true,
            pose_true_valid,
            path_distance_z: path_z,
            path_distance_ab: path_ab,
            path_error,
            command: self.plant.drive_command(&out.command),
            command_applied: self.plant.drive_command(&applied),
            tracking_error: d.error.tracking,
            contour_error: d.error.contour,
            leg_position_error: d.leg_position_error,
            leg_contour_error: d.leg_contour_error,
            forces: forces.unwrap_or_else(Vector3::zeros),
            has_forces: forces.is_some(),
            contact_force: measurement.contact_force.unwrap_or_else(Vector3::zeros),
            contact_force_desired: d.contact_force_desired,
            saturated: out.saturated || self.plant.saturated(),
            fk_iterations: d.fk_iterations,
            fault,
        };
        self.index += 1;
        Some(record)
    }

    /// Run to the end (or the first fault) into `sink`.
    pub fn run<S: Sink + ?Sized>(&mut self, sink: &mut S) -> RunSummary {
        let mut cycles = 0;
        while let Some(record) = self.step() {
            cycles += 1;
            if !sink.record(&record) {
                return RunSummary {
                    cycles,
                    fault: self.fault,
                    stopped_by_sink: true,
                };
            }
        }
        RunSummary {
            cycles,
            fault: self.fault,
            stopped_by_sink: false,
        }
    }
}
