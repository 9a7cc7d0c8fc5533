//! The position controller's cycle through the C ABI, fed the way a CNC
//! feeds a servo loop: each period, the three legs' position commands (what
//! LinuxCNC's motion controller puts on `joint.N.motor-pos-cmd`) and their
//! measured positions.
//!
//! The laws are the core's ([`rps3_core::control::position`]): uncoupled
//! PID (4.2)/Fig. 4.16, CCS Fig. 3.3, CCPM Fig. 3.4 with (3.21)–(3.24). They
//! need the reference as a pose with its rate; a CNC gives joint commands,
//! so the reference is recovered here: `q_d = FK(commanded)` warm-started
//! from the last `q_d`, `q̇_d` and `q̈_d` by backward differences over the
//! period. (A study that replays the same poses through `rps3.simulate` with
//! the same differences sees the same reference, sample for sample.)
//!
//! A CCPM controller with the thesis's Table 3.1 gains, one cycle on the legs it was reset to:
//!
//! ```
//! use rps3_ffi::controller::*;
//! use rps3_ffi::kinematics::*;
//! use rps3_ffi::status::RPS3_OK;
//! let k = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
//! let config = Rps3ControllerConfig { law: RPS3_LAW_CCPM, period: 1e-3, max_command: 1.0, gains: rps3_thesis_gains(RPS3_LAW_CCPM) };
//! let c = rps3_controller_open(k, config);
//! assert!(c >= 0);
//! let legs = rps3_inverse(k, Rps3Pose { z: 0.27, alpha: 0.0, beta: 0.0 }).legs;
//! assert_eq!(rps3_controller_reset(c, legs, legs), RPS3_OK);
//! let cycle = rps3_controller_cycle(c, legs, legs);
//! assert_eq!((cycle.status, cycle.fault), (RPS3_OK, 0));
//! assert!(cycle.command.iter().all(|u| u.abs() < 1e-9)); // on target: nothing to correct
//! assert_eq!(rps3_controller_close(c), RPS3_OK);
//! ```

use crate::kinematics::{with_kinematics, Rps3Legs, Rps3Pose};
use crate::pool::Pool;
use crate::status::{code, RPS3_E_FAULT, RPS3_E_INVALID, RPS3_OK};
use rps3_core::control::fault::FaultCause;
use rps3_core::control::pid::PidGains;
use rps3_core::control::{
    ContourGains, DriveMode, DriveOutput, DriveSettings, JointFed, PositionController, PositionLaw,
};
use rps3_core::kinematics::exact::AnyModel;
use rps3_sim::actuator::metres_per_control_unit;
use rps3_sim::presets;

/// Law code: uncoupled PID per leg (Fig. 4.16).
pub const RPS3_LAW_PID: i32 = 0;
/// Law code: cross-coupled control (Fig. 3.3).
pub const RPS3_LAW_CCS: i32 = 1;
/// Law code: cross-coupled precompensation (Fig. 3.4).
pub const RPS3_LAW_CCPM: i32 = 2;

/// How many controller handles can be open at once.
pub const CONTROLLER_SLOTS: usize = 8;

/// Gains of the position laws, SI: errors in m.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Gains {
    /// Leg position PID `[k_p, k_i, k_d]`, control units per m (per m·s, per m/s).
    pub position: [f64; 3],
    /// Leg contour PI `[k_p, k_i]` (CCS, CCPM), control units per m.
    pub contour: [f64; 2],
    /// CCPM precompensation `[K_v, K_i]`, 1/s and 1/s².
    pub precompensation: [f64; 2],
}

impl Rps3Gains {
    fn of(g: &ContourGains) -> Self {
        Self {
            position: [g.position.kp, g.position.ki, g.position.kd],
            contour: [g.contour.kp, g.contour.ki],
            precompensation: [g.precompensation_p, g.precompensation_i],
        }
    }
    fn gains(&self) -> ContourGains {
        let [kp, ki, kd] = self.position;
        let [cp, ci] = self.contour;
        ContourGains {
            position: PidGains::new(kp, ki, kd),
            contour: PidGains::new(cp, ci, 0.0),
            precompensation_p: self.precompensation[0],
            precompensation_i: self.precompensation[1],
        }
    }
}

/// Settings of [`rps3_controller_open`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rps3ControllerConfig {
    /// `RPS3_LAW_*`.
    pub law: i32,
    /// Control period, s (LinuxCNC's servo period).
    pub period: f64,
    /// Final clamp of each leg's command, control units.
    pub max_command: f64,
    /// The gains.
    pub gains: Rps3Gains,
}

/// Output mode: the identified legs' control units (3.26), today's default.
pub const RPS3_OUTPUT_CONTROL: i32 = 0;
/// Output mode: each leg's commanded position, m (a position-mode drive:
/// step/dir through a step generator, a pulse card).
pub const RPS3_OUTPUT_POSITION: i32 = 1;
/// Output mode: each leg's commanded velocity, m/s (a velocity-mode drive:
/// ±10 V through a PWM generator or an analog card).
pub const RPS3_OUTPUT_VELOCITY: i32 = 2;

/// How the law's command is expressed for the drive
/// ([`rps3_controller_set_drive`]): the core's drive interface
/// ([`rps3_core::control::drive`]) with control units for its displacement
/// (`u` over the identified legs' m per control unit), and `pid`'s deadband
/// on the leg error. The law is the same in every mode; its gains and clamp
/// are in the mode's unit per m of leg error: control units (control), m
/// (position: dimensionless), m/s (velocity: 1/s).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rps3Drive {
    /// `RPS3_OUTPUT_*`.
    pub mode: i32,
    /// `[FF0, FF1, FF2]` (velocity mode; 1/s, 1, s): LinuxCNC `pid`'s.
    pub feedforward: [f64; 3],
    /// Leg position error deadband, m, with `pid`'s semantics: errors within
    /// it count as zero, errors beyond it count that much less.
    pub deadband: f64,
    /// Output scale, drive units per (m or m/s; control mode: per control unit).
    pub scale: f64,
    /// Output offset, drive units.
    pub offset: f64,
    /// Output clamp, drive units (0: none).
    pub max_output: f64,
}

impl Rps3Drive {
    /// Today's output: control units, no feed-forward, no deadband.
    pub const CONTROL: Self = Self {
        mode: RPS3_OUTPUT_CONTROL,
        feedforward: [0.0; 3],
        deadband: 0.0,
        scale: 1.0,
        offset: 0.0,
        max_output: 0.0,
    };

    /// The core's drive settings: control units are a displacement over
    /// the identified legs' m per control unit.
    fn settings(&self, metres_per_unit: f64) -> DriveSettings {
        let (mode, scale) = match self.mode {
            RPS3_OUTPUT_POSITION => (DriveMode::Position, self.scale),
            RPS3_OUTPUT_VELOCITY => (DriveMode::Velocity, self.scale),
            _ => (DriveMode::Displacement, self.scale / metres_per_unit),
        };
        DriveSettings {
            mode,
            feedforward: self.feedforward,
            scale,
            offset: self.offset,
            max_output: self.max_output,
        }
    }

    fn is_valid(&self) -> bool {
        (RPS3_OUTPUT_CONTROL..=RPS3_OUTPUT_VELOCITY).contains(&self.mode)
            && self.deadband.is_finite()
            && self.deadband >= 0.0
            && self.settings(1.0).is_valid()
    }
}

/// Result of one [`rps3_controller_cycle`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Cycle {
    /// [`RPS3_OK`]; [`RPS3_E_FAULT`] while the controller is in its fault
    /// state (the command is then the safe stop's); other codes: the call
    /// itself failed (bad handle), and `command` is zero.
    pub status: i32,
    /// Fault cause: 0 none, 1 measurement, 2 forward kinematics, 3
    /// reference, 4 command (see `RPS3_FAULT_*` in the header).
    pub fault: i32,
    /// Non-zero when a limit acted on the command this cycle.
    pub saturated: i32,
    /// Forward-kinematics iterations of the pose estimate this cycle.
    pub fk_iterations: u32,
    /// Drive command of each leg in the identified legs' control units (3.26):
    /// the law's leg displacement (m) over their DC gain, m per unit, what
    /// `rps3_leg_step` takes (always finite, within the clamp).
    pub command: [f64; 3],
    /// The reference pose recovered from the joint commands.
    pub reference: Rps3Pose,
    /// The pose estimated from the measurement.
    pub pose: Rps3Pose,
    /// Tracking error `q_d − q_a` (z, α, β), m and rad.
    pub tracking_error: [f64; 3],
    /// Contour error estimate (3.13) (z, α, β), m and rad.
    pub contour_error: [f64; 3],
    /// Leg position error `IK(q_d) − L`, m.
    pub leg_error: [f64; 3],
}

/// A controller, the reference it recovers from joint commands, and how its
/// command reaches the drive.
#[derive(Clone, Copy, Debug)]
pub struct JointFedController {
    inner: JointFed<PositionController<AnyModel>, AnyModel>,
    /// The identified legs' m per control unit: the control mode's conversion.
    metres_per_unit: f64,
    /// The gains and clamp as given (in the drive mode's unit).
    gains: Rps3Gains,
    max_command: f64,
    drive: Rps3Drive,
    /// The core's drive interface for it (SI).
    output: DriveOutput,
}

/// Fault cause: none.
pub const RPS3_FAULT_NONE: i32 = 0;
/// Fault cause: the measured lengths (non-finite, outside the stroke).
pub const RPS3_FAULT_MEASUREMENT: i32 = 1;
/// Fault cause: forward kinematics of the measurement failed.
pub const RPS3_FAULT_FORWARD_KINEMATICS: i32 = 2;
/// Fault cause: the reference (the joint commands' pose) failed.
pub const RPS3_FAULT_REFERENCE: i32 = 3;
/// Fault cause: the law's command was not finite.
pub const RPS3_FAULT_COMMAND: i32 = 4;
/// Fault cause: a plant (a simulation's; no controller cycle gives it).
pub const RPS3_FAULT_PLANT: i32 = 5;

fn fault_code(cause: FaultCause) -> i32 {
    match cause {
        FaultCause::Measurement => RPS3_FAULT_MEASUREMENT,
        FaultCause::ForwardKinematics => RPS3_FAULT_FORWARD_KINEMATICS,
        FaultCause::Reference => RPS3_FAULT_REFERENCE,
        FaultCause::Command => RPS3_FAULT_COMMAND,
        FaultCause::Plant => RPS3_FAULT_PLANT,
    }
}

impl JointFedController {
    /// A controller on the machine and model of kinematics handle `kinematics`.
    pub fn new(kinematics: i32, config: &Rps3ControllerConfig) -> Result<Self, i32> {
        let (machine, model) = with_kinematics(kinematics, |k| (k.machine, k.model))?;
        let law = match config.law {
            RPS3_LAW_PID => PositionLaw::Uncoupled,
            RPS3_LAW_CCS => PositionLaw::Ccs,
            RPS3_LAW_CCPM => PositionLaw::Ccpm,
            _ => return Err(RPS3_E_INVALID),
        };
        // Gains and clamp in the identified legs' control units, converted
        // once into the laws' own (m per m, m); the command back on output.
        let metres_per_unit = metres_per_control_unit();
        let mut pc = presets::position_config(law, config.gains.gains());
        pc.dt = config.period;
        pc.max_command = config.max_command * metres_per_unit;
        pc.validate().map_err(|e| code(&e))?;
        let controller = PositionController::new(model, pc).map_err(|e| code(&e))?;
        let forward = controller.config.forward;
        Ok(Self {
            inner: JointFed::new(machine, model, controller, config.period, forward),
            metres_per_unit,
            gains: config.gains,
            max_command: config.max_command,
            drive: Rps3Drive::CONTROL,
            output: DriveOutput::new(Rps3Drive::CONTROL.settings(metres_per_unit)),
        })
    }

    /// The laws' own unit per unit of the drive mode's: m per control unit
    /// (control), 1 (position: m; velocity: m/s).
    fn unit(&self) -> f64 {
        if self.drive.mode == RPS3_OUTPUT_CONTROL {
            self.metres_per_unit
        } else {
            1.0
        }
    }

    /// Gains (in the drive mode's unit) into the law, with the drive's deadband.
    fn apply_gains(&mut self, gains: Rps3Gains) -> Result<(), i32> {
        let g = gains.gains();
        let mut all = gains
            .position
            .iter()
            .chain(&gains.contour)
            .chain(&gains.precompensation);
        if !(g.is_valid() && all.all(|x| x.is_finite() && *x >= 0.0)) {
            return Err(RPS3_E_INVALID);
        }
        let mut g = g.with_output_scale(self.unit());
        g.position.deadband = self.drive.deadband;
        self.inner.controller_mut().law.gains = g;
        self.inner.controller_mut().config.max_command = self.max_command * self.unit();
        self.gains = gains;
        Ok(())
    }

    /// Express the command for `drive` from the next cycle on; the gains
    /// and clamp as given before are now in its unit.
    pub fn set_drive(&mut self, drive: &Rps3Drive) -> Result<(), i32> {
        if !drive.is_valid() {
            return Err(RPS3_E_INVALID);
        }
        let before = self.drive;
        self.drive = *drive;
        self.apply_gains(self.gains)
            .inspect_err(|_| self.drive = before)?;
        self.output.settings = drive.settings(self.metres_per_unit);
        Ok(())
    }

    /// Start at rest: measured lengths `measured`, commanded `commanded`.
    pub fn reset(&mut self, measured: &Rps3Legs, commanded: &Rps3Legs) -> Result<(), i32> {
        self.output.reset();
        self.inner
            .reset(&measured.legs(), &commanded.legs())
            .map_err(|e| code(&e))
    }

    /// Start at rest: measured lengths `measured`, the pose commanded to `commanded`.
    pub fn reset_pose(&mut self, measured: &Rps3Legs, commanded: &Rps3Pose) -> Result<(), i32> {
        self.output.reset();
        self.inner
            .reset_pose(&measured.legs(), &commanded.pose())
            .map_err(|e| code(&e))
    }

    /// One cycle fed joint commands.
    pub fn cycle(&mut self, commanded: &Rps3Legs, measured: &Rps3Legs) -> Rps3Cycle {
        let out = self.inner.cycle(&commanded.legs(), &measured.legs());
        self.output(&out)
    }

    /// One cycle fed the commanded pose.
    pub fn cycle_pose(&mut self, commanded: &Rps3Pose, measured: &Rps3Legs) -> Rps3Cycle {
        let out = self.inner.cycle_pose(&commanded.pose(), &measured.legs());
        self.output(&out)
    }

    fn output(&mut self, out: &rps3_core::control::StepOutput) -> Rps3Cycle {
        let d = out.diagnostics;
        let dt = self.inner.period();
        // A position drive is commanded in its readings (the planned length
        // less the leg offset); rates are the same in either.
        let planned = self.inner.machine().reading_of_length(&d.lengths_reference);
        let command = self.output.command(&out.command, &planned, dt).into();
        Rps3Cycle {
            status: if out.fault.is_some() {
                RPS3_E_FAULT
            } else {
                RPS3_OK
            },
            fault: out.fault.map_or(0, |f| fault_code(f.cause)),
            saturated: i32::from(out.saturated),
            fk_iterations: d.fk_iterations,
            command,
            reference: Rps3Pose::of(&self.inner.reference()),
            pose: Rps3Pose::of(&d.pose),
            tracking_error: d.error.tracking.into(),
            contour_error: d.error.contour.into(),
            leg_error: d.leg_position_error.into(),
        }
    }
}

static CONTROLLERS: Pool<JointFedController, CONTROLLER_SLOTS> = Pool::new();

/// The thesis's gains for `law` on trajectory 2 (Table 3.1 for CCS and
/// CCPM; its PID row for PID), SI. Unknown law: all zero.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_thesis_gains(law: i32) -> Rps3Gains {
    match law {
        RPS3_LAW_PID => {
            let mut g = presets::TABLE_3_1_CCS;
            g.contour = PidGains::new(0.0, 0.0, 0.0);
            Rps3Gains::of(&g)
        }
        RPS3_LAW_CCS => Rps3Gains::of(&presets::TABLE_3_1_CCS),
        RPS3_LAW_CCPM => Rps3Gains::of(&presets::TABLE_3_1_CCPM),
        _ => Rps3Gains::default(),
    }
}

/// Open a controller on kinematics handle `kinematics`: its handle (≥ 0)
/// or an error (`RPS3_E_INVALID` for a bad law, period, clamp or gains).
/// It starts in the reset state at the home pose; call
/// [`rps3_controller_reset`] with the first measurement before cycling.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_open(kinematics: i32, config: Rps3ControllerConfig) -> i32 {
    match JointFedController::new(kinematics, &config) {
        Ok(c) => CONTROLLERS.open(c),
        Err(e) => e,
    }
}

/// Start a run at rest (clears a fault): the legs measured at `measured`,
/// commanded to `commanded`.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_reset(
    handle: i32,
    measured: Rps3Legs,
    commanded: Rps3Legs,
) -> i32 {
    match CONTROLLERS.with(handle, |c| c.reset(&measured, &commanded)) {
        Ok(Ok(())) => RPS3_OK,
        Ok(Err(e)) | Err(e) => e,
    }
}

/// Start at rest fed poses ([`rps3_controller_cycle_pose`]): the legs
/// measured at `measured`, the pose commanded to `commanded` (m, rad).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_reset_pose(
    handle: i32,
    measured: Rps3Legs,
    commanded: Rps3Pose,
) -> i32 {
    match CONTROLLERS.with(handle, |c| c.reset_pose(&measured, &commanded)) {
        Ok(Ok(())) => RPS3_OK,
        Ok(Err(e)) | Err(e) => e,
    }
}

/// Change the gains without a reset (bumpless for the proportional terms;
/// the integrators keep their sums). Errors: non-finite or negative gains.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_set_gains(handle: i32, gains: Rps3Gains) -> i32 {
    match CONTROLLERS.with(handle, |c| c.apply_gains(gains)) {
        Ok(Ok(())) => RPS3_OK,
        Ok(Err(e)) | Err(e) => e,
    }
}

/// How the command is expressed for the drive from the next cycle on
/// ([`Rps3Drive`]; default control units). The gains and clamp given at
/// open or since are then in the mode's unit (per m of leg error). Errors:
/// an unknown mode, non-finite numbers, a negative deadband or clamp.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_set_drive(handle: i32, drive: Rps3Drive) -> i32 {
    match CONTROLLERS.with(handle, |c| c.set_drive(&drive)) {
        Ok(Ok(())) => RPS3_OK,
        Ok(Err(e)) | Err(e) => e,
    }
}

/// One control cycle: the legs' position commands and measurements, m.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_cycle(
    handle: i32,
    commanded: Rps3Legs,
    measured: Rps3Legs,
) -> Rps3Cycle {
    CONTROLLERS
        .with(handle, |c| c.cycle(&commanded, &measured))
        .unwrap_or_else(|status| Rps3Cycle {
            status,
            ..Default::default()
        })
}

/// One control cycle fed the commanded pose itself (a planner's world
/// command, m and rad: no forward kinematics of joint commands, whose
/// interpolation lags it) and the legs' measured lengths, m. A non-finite
/// pose faults the controller (cause 3, reference).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_cycle_pose(
    handle: i32,
    commanded: Rps3Pose,
    measured: Rps3Legs,
) -> Rps3Cycle {
    CONTROLLERS
        .with(handle, |c| c.cycle_pose(&commanded, &measured))
        .unwrap_or_else(|status| Rps3Cycle {
            status,
            ..Default::default()
        })
}

/// Close a controller handle.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_close(handle: i32) -> i32 {
    CONTROLLERS.close(handle)
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::kinematics::*;
    use rps3_core::kinematics::{leg_lengths, Pose};
    use rps3_core::Machine;

    fn legs(q: &Pose) -> Rps3Legs {
        Rps3Legs::of(&leg_lengths(&Machine::thesis(), q))
    }

    /// A kinematics handle, the 1 kHz configuration of `law` and its
    /// controller reset at rest at the home pose.
    fn opened(law: i32) -> (i32, Rps3ControllerConfig, i32, Pose) {
        let k = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
        let config = Rps3ControllerConfig {
            law,
            period: 1e-3,
            max_command: 1000.0,
            gains: rps3_thesis_gains(law),
        };
        let h = rps3_controller_open(k, config);
        assert!(h >= 0, "{h}");
        let home = Machine::thesis().home_pose();
        assert_eq!(rps3_controller_reset(h, legs(&home), legs(&home)), RPS3_OK);
        (k, config, h, home)
    }

    #[test]
    fn the_recovered_reference_is_the_commanded_pose_and_its_differences() {
        let (k, _, h, home) = opened(RPS3_LAW_CCPM);
        let mut previous = home;
        for n in 1..=20 {
            let q = Pose::new(home.z() + 1e-5 * n as f64, 1e-4 * n as f64, 0.0);
            let out = rps3_controller_cycle(h, legs(&q), legs(&previous));
            assert_eq!(out.status, RPS3_OK, "{out:?}");
            assert!((out.reference.pose() - q).norm() < 1e-12);
            assert!(out
                .command
                .iter()
                .all(|u| u.is_finite() && u.abs() <= 1000.0));
            previous = q;
        }
        assert_eq!(rps3_controller_close(h), RPS3_OK);
        assert_eq!(rps3_kinematics_close(k), RPS3_OK);
    }

    #[test]
    fn commands_no_pose_has_fault_the_controller_into_its_stop() {
        let (k, config, h, home) = opened(RPS3_LAW_CCS);
        let bad = Rps3Legs {
            length: [0.25, 0.25, 0.60],
        };
        let out = rps3_controller_cycle(h, bad, legs(&home));
        assert_eq!(out.status, RPS3_E_FAULT);
        assert_eq!(out.fault, 3);
        // Latched: good commands do not clear it, only a reset does.
        let again = rps3_controller_cycle(h, legs(&home), legs(&home));
        assert_eq!(again.status, RPS3_E_FAULT);
        assert!(again.command.iter().all(|u| u.is_finite()));
        assert_eq!(rps3_controller_reset(h, legs(&home), legs(&home)), RPS3_OK);
        assert_eq!(
            rps3_controller_cycle(h, legs(&home), legs(&home)).status,
            RPS3_OK
        );
        // Bad settings are refused, not clamped.
        let mut negative = rps3_thesis_gains(RPS3_LAW_CCS);
        negative.contour[1] = -1.0;
        assert_eq!(rps3_controller_set_gains(h, negative), RPS3_E_INVALID);
        let bad_law = Rps3ControllerConfig { law: 9, ..config };
        assert_eq!(rps3_controller_open(k, bad_law), RPS3_E_INVALID);
        let bad_period = Rps3ControllerConfig {
            period: 0.0,
            ..config
        };
        assert_eq!(rps3_controller_open(k, bad_period), RPS3_E_INVALID);
        assert_eq!(rps3_controller_close(h), RPS3_OK);
        assert_eq!(rps3_kinematics_close(k), RPS3_OK);
    }

    #[test]
    fn gains_set_on_an_open_controller_act_as_gains_opened_with() {
        // Every law, its thesis gains then other ones: a controller opened
        // with the thesis gains and given the others runs exactly as one
        // opened with the others, cycle for cycle.
        for law in [RPS3_LAW_PID, RPS3_LAW_CCS, RPS3_LAW_CCPM] {
            let (k, config, h, home) = opened(law);
            let mut other = config.gains;
            other.position = [50e3, 20e3, 0.2e3];
            other.contour[0] *= 0.5;
            other.precompensation[0] *= 0.5;
            let fresh = rps3_controller_open(
                k,
                Rps3ControllerConfig {
                    gains: other,
                    ..config
                },
            );
            assert!(fresh >= 0);
            assert_eq!(
                rps3_controller_reset(fresh, legs(&home), legs(&home)),
                RPS3_OK
            );
            assert_eq!(rps3_controller_set_gains(h, other), RPS3_OK);
            let mut measured = home;
            for n in 1..=50 {
                let q = Pose::new(
                    home.z() + 2e-5 * n as f64,
                    1e-4 * n as f64,
                    -5e-5 * n as f64,
                );
                let a = rps3_controller_cycle(h, legs(&q), legs(&measured));
                let b = rps3_controller_cycle(fresh, legs(&q), legs(&measured));
                assert_eq!(a.status, RPS3_OK, "{a:?}");
                assert_eq!(a.command, b.command, "law {law}, cycle {n}");
                assert_eq!(a.saturated, b.saturated);
                measured = Pose::new(q.z() - 1e-6, q.alpha(), q.beta());
            }
            assert_eq!(rps3_controller_close(fresh), RPS3_OK);
            assert_eq!(rps3_controller_close(h), RPS3_OK);
            assert_eq!(rps3_kinematics_close(k), RPS3_OK);
        }
    }

    #[test]
    fn a_controller_fed_poses_follows_them_like_one_fed_their_joint_commands() {
        let (k, _, h, home) = opened(RPS3_LAW_CCPM);
        let (_, _, by_pose, _) = opened(RPS3_LAW_CCPM);
        assert_eq!(
            rps3_controller_reset_pose(by_pose, legs(&home), Rps3Pose::of(&home)),
            RPS3_OK
        );
        let mut measured = home;
        for n in 1..=50 {
            let q = Pose::new(home.z() + 2e-5 * n as f64, 1e-4 * n as f64, 0.0);
            let a = rps3_controller_cycle(h, legs(&q), legs(&measured));
            let b = rps3_controller_cycle_pose(by_pose, Rps3Pose::of(&q), legs(&measured));
            assert_eq!((a.status, b.status), (RPS3_OK, RPS3_OK));
            assert_eq!(b.reference.pose(), q);
            for i in 0..3 {
                assert!((a.command[i] - b.command[i]).abs() < 1e-9, "{a:?} {b:?}");
            }
            measured = Pose::new(q.z() - 1e-6, q.alpha(), q.beta());
        }
        let nan = Rps3Pose {
            z: f64::NAN,
            alpha: 0.0,
            beta: 0.0,
        };
        let out = rps3_controller_cycle_pose(by_pose, nan, legs(&home));
        assert_eq!(
            (out.status, out.fault),
            (RPS3_E_FAULT, RPS3_FAULT_REFERENCE)
        );
        assert_eq!(
            rps3_controller_reset_pose(by_pose, legs(&home), nan),
            RPS3_E_INVALID
        );
        let none = rps3_controller_cycle_pose(99, nan, legs(&home));
        assert_eq!(none.status, crate::status::RPS3_E_HANDLE);
        for handle in [h, by_pose] {
            assert_eq!(rps3_controller_close(handle), RPS3_OK);
        }
        assert_eq!(rps3_kinematics_close(k), RPS3_OK);
    }

    /// A P-only uncoupled law in the drive mode's unit.
    fn p_only(law_gain: f64) -> Rps3Gains {
        Rps3Gains {
            position: [law_gain, 0.0, 0.0],
            contour: [0.0, 0.0],
            precompensation: [0.0, 0.0],
        }
    }

    #[test]
    fn a_velocity_drive_gets_the_feedforward_of_the_leg_reference_plus_the_law() {
        let (k, _, h, home) = opened(RPS3_LAW_PID);
        let drive = Rps3Drive {
            mode: RPS3_OUTPUT_VELOCITY,
            feedforward: [0.5, 1.0, 0.01],
            deadband: 2e-6,
            scale: 1e3,
            offset: 0.25,
            max_output: 0.0,
        };
        assert_eq!(rps3_controller_set_drive(h, drive), RPS3_OK);
        // 40 (m/s)/m: the gains are now per m of error in m/s.
        assert_eq!(rps3_controller_set_gains(h, p_only(40.0)), RPS3_OK);
        let dt = 1e-3;
        let mut previous: Option<([f64; 3], [f64; 3])> = None;
        for n in 1..=40 {
            let q = Pose::new(home.z() + 1e-5 * f64::from(n), 2e-4 * f64::from(n), 0.0);
            let l_d = legs(&q).length;
            let fb = legs(&Pose::new(q.z() - 3e-5, q.alpha(), q.beta())).length;
            let out = rps3_controller_cycle(h, Rps3Legs { length: l_d }, Rps3Legs { length: fb });
            assert_eq!(out.status, RPS3_OK);
            for i in 0..3 {
                let (rate, acc) = match previous {
                    Some((l, r)) => {
                        let rate = (l_d[i] - l[i]) / dt;
                        (rate, (rate - r[i]) / dt)
                    }
                    None => (0.0, 0.0),
                };
                // pid's deadband on the error, then P; the feed-forward; scale and offset.
                let e = l_d[i] - fb[i];
                let e = if e > 2e-6 {
                    e - 2e-6
                } else if e < -2e-6 {
                    e + 2e-6
                } else {
                    0.0
                };
                let want = 1e3 * (0.5 * l_d[i] + rate + 0.01 * acc + 40.0 * e) + 0.25;
                assert!(
                    (out.command[i] - want).abs() < 1e-9 * want.abs().max(1.0),
                    "{n} {i}: {} {want}",
                    out.command[i]
                );
            }
            let rate = match previous {
                Some((l, _)) => core::array::from_fn(|i| (l_d[i] - l[i]) / dt),
                None => [0.0; 3],
            };
            previous = Some((l_d, rate));
        }
        // The clamp: max_output in drive units.
        let clamped = Rps3Drive {
            max_output: 5.0,
            ..drive
        };
        assert_eq!(rps3_controller_set_drive(h, clamped), RPS3_OK);
        let out = rps3_controller_cycle(h, legs(&home), legs(&home));
        assert!(out.command.iter().all(|u| u.abs() <= 5.0));
        assert_eq!(rps3_controller_close(h), RPS3_OK);
        assert_eq!(rps3_kinematics_close(k), RPS3_OK);
    }

    #[test]
    fn a_position_drive_gets_the_planned_leg_plus_the_correction() {
        let (k, _, h, home) = opened(RPS3_LAW_PID);
        let drive = Rps3Drive {
            mode: RPS3_OUTPUT_POSITION,
            scale: 1e6, // steps of 1 µm
            ..Rps3Drive::CONTROL
        };
        assert_eq!(rps3_controller_set_drive(h, drive), RPS3_OK);
        assert_eq!(rps3_controller_set_gains(h, p_only(0.5)), RPS3_OK);
        let q = Pose::new(home.z() + 1e-4, 0.01, -0.02);
        let fb = legs(&home);
        let out = rps3_controller_cycle(h, legs(&q), fb);
        for i in 0..3 {
            let l_d = legs(&q).length[i];
            let want = 1e6 * (l_d + 0.5 * (l_d - fb.length[i]));
            assert!(
                (out.command[i] - want).abs() < 1e-6,
                "{i}: {} {want}",
                out.command[i]
            );
        }
        // Refused settings leave the drive as it was.
        for bad in [
            Rps3Drive { mode: 7, ..drive },
            Rps3Drive {
                deadband: -1.0,
                ..drive
            },
            Rps3Drive {
                max_output: f64::NAN,
                ..drive
            },
            Rps3Drive {
                feedforward: [f64::INFINITY, 0.0, 0.0],
                ..drive
            },
        ] {
            assert_eq!(rps3_controller_set_drive(h, bad), RPS3_E_INVALID);
        }
        let again = rps3_controller_cycle(h, legs(&q), fb);
        assert!((again.command[0] - out.command[0]).abs() < 1.0);
        assert_eq!(rps3_controller_close(h), RPS3_OK);
        assert_eq!(rps3_kinematics_close(k), RPS3_OK);
    }
}
