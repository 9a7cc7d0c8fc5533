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

use crate::kinematics::{with_kinematics, Rps3Legs, Rps3Pose};
use crate::pool::Pool;
use crate::status::{code, RPS3_E_FAULT, RPS3_E_INVALID, RPS3_OK};
use rps3_core::control::fault::FaultCause;
use rps3_core::control::pid::PidGains;
use rps3_core::control::{ContourGains, JointFed, PositionController, PositionLaw};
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

/// A controller and the reference it recovers from joint commands.
#[derive(Clone, Copy, Debug)]
pub struct JointFedController {
    inner: JointFed<PositionController<AnyModel>, AnyModel>,
    /// The identified legs' m per control unit: the command's conversion.
    metres_per_unit: f64,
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
        })
    }

    /// Start at rest: measured lengths `measured`, commanded `commanded`.
    pub fn reset(&mut self, measured: &Rps3Legs, commanded: &Rps3Legs) -> Result<(), i32> {
        self.inner
            .reset(&measured.legs(), &commanded.legs())
            .map_err(|e| code(&e))
    }

    /// One cycle.
    pub fn cycle(&mut self, commanded: &Rps3Legs, measured: &Rps3Legs) -> Rps3Cycle {
        let out = self.inner.cycle(&commanded.legs(), &measured.legs());
        let d = out.diagnostics;
        Rps3Cycle {
            status: if out.fault.is_some() {
                RPS3_E_FAULT
            } else {
                RPS3_OK
            },
            fault: out.fault.map_or(0, |f| fault_code(f.cause)),
            saturated: i32::from(out.saturated),
            fk_iterations: d.fk_iterations,
            command: (out.command / self.metres_per_unit).into(),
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

/// Change the gains without a reset (bumpless for the proportional terms;
/// the integrators keep their sums). Errors: non-finite or negative gains.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_controller_set_gains(handle: i32, gains: Rps3Gains) -> i32 {
    let g = gains.gains();
    let mut all = gains
        .position
        .iter()
        .chain(&gains.contour)
        .chain(&gains.precompensation);
    if !(g.is_valid() && all.all(|x| x.is_finite() && *x >= 0.0)) {
        return RPS3_E_INVALID;
    }
    // In the laws' own units, as rps3_controller_open converts them.
    let g = g.with_output_scale(metres_per_control_unit());
    match CONTROLLERS.with(handle, |c| c.inner.controller_mut().law.gains = g) {
        Ok(()) => RPS3_OK,
        Err(e) => e,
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
}
