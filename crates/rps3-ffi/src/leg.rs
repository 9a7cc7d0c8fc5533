//! Simulated leg drives through the C ABI — what the `rps3leg` HAL
//! component runs so a loop closes without hardware, the models
//! `rps3.simulate` runs: the identified legs (3.26), rps3-sim's
//! [`ArxPlant`] discretized exactly (zero-order hold) at the host's period
//! and fed in its control units ([`ArxPlant::step_control_units`]);
//! velocity-mode drives, its [`VelocityPlant`] fed leg velocities, m/s; or
//! position-mode drives fed a step count, its [`RigPlant`]'s drives (delay
//! and second-order position loop) behind a pulse train that spreads each
//! period's steps evenly over it (the card at the host's period).
//!
//! The identified legs as a C-callable plant, stepped with a command:
//!
//! ```
//! use rps3_ffi::kinematics::{Rps3Legs, Rps3Vector};
//! use rps3_ffi::leg::*;
//! use rps3_ffi::status::RPS3_OK;
//! let start = Rps3Legs { length: [0.28; 3] };
//! let legs = rps3_legs_open(1e-3, start, Rps3Vector { v: [1.0; 3] });
//! assert!(legs >= 0);
//! let mut state = rps3_legs_step(legs, Rps3Vector { v: [100.0, 0.0, 0.0] });
//! for _ in 0..99 {
//!     state = rps3_legs_step(legs, Rps3Vector { v: [100.0, 0.0, 0.0] });
//! }
//! assert_eq!(state.status, RPS3_OK);
//! assert!(state.legs.length[0] > 0.28 && state.legs.length[1] == 0.28);
//! assert_eq!(rps3_legs_close(legs), RPS3_OK);
//! ```

use crate::kinematics::{Rps3Legs, Rps3Vector};
use crate::pool::Pool;
use crate::status::{code, RPS3_E_INVALID, RPS3_OK};
use nalgebra::Vector3;
use rps3_core::kinematics::Pose;
use rps3_core::Machine;
use rps3_sim::actuator::{
    LegTransferFunction, RigCard, RigLeg, RigParameters, VelocityDriveParameters,
};
use rps3_sim::sim::{ArxPlant, Plant, RigPlant, VelocityPlant};

/// How many leg-model handles can be open at once.
pub const LEG_SLOTS: usize = 8;

/// Result of [`rps3_legs_step`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3LegState {
    /// [`RPS3_OK`] or an error code (the state is then unchanged).
    pub status: i32,
    /// Leg lengths after the step, m.
    pub legs: Rps3Legs,
}

// A pool slot holds any model in place (no heap to box the larger ones).
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
enum Model {
    Arx(ArxPlant),
    Velocity(VelocityPlant),
    Position(RigPlant),
}

struct Legs {
    model: Model,
    dt: f64,
}

impl Legs {
    fn lengths(&self) -> rps3_core::kinematics::LegLengths {
        match &self.model {
            Model::Arx(p) => p.lengths(),
            Model::Velocity(p) => p.lengths(),
            Model::Position(p) => p.lengths(),
        }
    }

    fn step(&mut self, command: &Vector3<f64>) -> rps3_core::Result<()> {
        match &mut self.model {
            Model::Arx(p) => p.step_control_units(command, self.dt),
            Model::Velocity(p) => p.step(&Machine::thesis(), command, self.dt),
            Model::Position(p) => p.step(&Machine::thesis(), command, self.dt),
        }
    }
}

static LEGS: Pool<Legs, LEG_SLOTS> = Pool::new();

/// A handle to `built` (or its error's code), at rest at `start`.
fn open_at_rest<P: Plant>(
    built: rps3_core::Result<P>,
    start: &Rps3Legs,
    period: f64,
    wrap: fn(P) -> Model,
) -> i32 {
    match built {
        Ok(mut plant) => {
            plant.reset(&Machine::thesis(), &Pose::default(), &start.legs());
            LEGS.open(Legs {
                model: wrap(plant),
                dt: period,
            })
        }
        Err(e) => code(&e),
    }
}

/// Open three thesis legs (3.26) at period `period` (s), at rest at `start`:
/// a handle (≥ 0) or an error. `slowdown[i]` ≥ 1 makes leg i that many times
/// slower (1, 1, 1: the identified legs).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_legs_open(period: f64, start: Rps3Legs, slowdown: Rps3Vector) -> i32 {
    let slowdown = slowdown.v;
    if !(start.length.iter().all(|l| l.is_finite() && *l > 0.0)
        && slowdown
            .iter()
            .all(|s| s.is_finite() && *s >= 1.0 && *s <= 1e3)
        && period.is_finite()
        && period > 0.0
        && period <= 1.0)
    {
        return RPS3_E_INVALID;
    }
    let tf = LegTransferFunction::thesis();
    let legs = slowdown.map(|s| tf.slowed(s));
    open_at_rest(ArxPlant::new(legs, period), &start, period, Model::Arx)
}

/// Open three velocity-mode drives at period `period` (s), at rest at
/// `start`: each leg's first-order velocity loop with time constant
/// `time_constant[i]` (s), velocity limit `max_velocity` (m/s); stepped
/// with leg velocities, m/s. A handle (≥ 0) or an error.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_velocity_legs_open(
    period: f64,
    start: Rps3Legs,
    time_constant: Rps3Vector,
    max_velocity: f64,
) -> i32 {
    if !(start.length.iter().all(|l| l.is_finite() && *l > 0.0)
        && period.is_finite()
        && period > 0.0
        && period <= 1.0)
    {
        return RPS3_E_INVALID;
    }
    let params = VelocityDriveParameters {
        time_constant: time_constant.v,
        max_velocity,
    };
    open_at_rest(VelocityPlant::new(params), &start, period, Model::Velocity)
}

/// Substeps of a period the position drives integrate over (the step
/// train within the period is resolved this finely).
pub const POSITION_SUBSTEPS: f64 = 10.0;

/// Open three position-mode drives at period `period` (s), at rest at
/// `start`: leg i follows its commanded position through a pure delay
/// `delay[i]` (s) and a second-order loop of natural frequency
/// `frequency[i]` (rad/s) and damping `damping[i]` (the rig's drives,
/// `RigPlant`); stepped with the commanded position, m from `start`, which
/// the drive takes in whole steps of `step` m, each period's new steps
/// spread evenly over the period (what a step generator emitted in it). A
/// handle (≥ 0) or an error.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_position_legs_open(
    period: f64,
    start: Rps3Legs,
    delay: Rps3Vector,
    frequency: Rps3Vector,
    damping: Rps3Vector,
    step: f64,
) -> i32 {
    if !(start.length.iter().all(|l| l.is_finite() && *l > 0.0)
        && period.is_finite()
        && (1e-4..=1.0).contains(&period))
    {
        return RPS3_E_INVALID;
    }
    let (d, w, z) = (delay.v, frequency.v, damping.v);
    let legs = [0, 1, 2].map(|i| RigLeg {
        delay: d.get(i).copied().unwrap_or_default(),
        frequency: w.get(i).copied().unwrap_or_default(),
        damping: z.get(i).copied().unwrap_or_default(),
    });
    let params = RigParameters {
        legs,
        // No rate limit here: the step generator before the drive has it.
        card: RigCard {
            command_period: period,
            point_period: 0.0,
            pulse: step,
            max_pulse_rate: 1e12,
        },
        substep: period / POSITION_SUBSTEPS,
    };
    open_at_rest(
        RigPlant::new(params, period),
        &start,
        period,
        Model::Position,
    )
}

/// Advance one period under drive commands `command` (control units; m/s
/// for velocity drives; m from the start for position drives); the
/// lengths after it. A non-finite command is
/// refused (state unchanged).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_legs_step(handle: i32, command: Rps3Vector) -> Rps3LegState {
    let command = command.v;
    if !command.iter().all(|u| u.is_finite()) {
        return Rps3LegState {
            status: RPS3_E_INVALID,
            ..Default::default()
        };
    }
    let r = LEGS.with(handle, |l| {
        // Restored if the step fails (a host simulation: the copy is cheap).
        let before = l.model.clone();
        match l.step(&Vector3::from(command)) {
            Ok(()) => Ok(l.lengths()),
            Err(e) => {
                l.model = before;
                Err(code(&e))
            }
        }
    });
    match r {
        Ok(Ok(lengths)) => Rps3LegState {
            status: RPS3_OK,
            legs: Rps3Legs::of(&lengths),
        },
        Ok(Err(status)) | Err(status) => Rps3LegState {
            status,
            ..Default::default()
        },
    }
}

/// The legs' lengths now, m.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_legs_lengths(handle: i32) -> Rps3LegState {
    match LEGS.with(handle, |l| l.lengths()) {
        Ok(lengths) => Rps3LegState {
            status: RPS3_OK,
            legs: Rps3Legs::of(&lengths),
        },
        Err(status) => Rps3LegState {
            status,
            ..Default::default()
        },
    }
}

/// Close a leg-model handle.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_legs_close(handle: i32) -> i32 {
    LEGS.close(handle)
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::status::RPS3_E_HANDLE;

    #[test]
    fn legs_follow_the_core_plant_and_refuse_bad_input() {
        let start = Rps3Legs {
            length: [0.28, 0.28, 0.28],
        };
        let h = rps3_legs_open(1e-3, start, Rps3Vector { v: [1.0; 3] });
        assert!(h >= 0);
        let mut core = ArxPlant::thesis(1e-3).unwrap_or_else(|e| panic!("{e}"));
        core.reset(&Machine::thesis(), &Pose::default(), &start.legs());
        for n in 0..500 {
            let u = [10.0, -5.0, (n as f64 * 0.01).sin()];
            let s = rps3_legs_step(h, Rps3Vector { v: u });
            assert_eq!(s.status, RPS3_OK);
            core.step_control_units(&Vector3::from(u), 1e-3)
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.legs.length, core.lengths().as_array());
        }
        // DC gain 0.457 mm/u: after 0.5 s of 10 u leg 1 has moved out.
        assert!(rps3_legs_lengths(h).legs.length[0] > 0.28 + 1e-3);
        let before = rps3_legs_lengths(h);
        assert_eq!(
            rps3_legs_step(
                h,
                Rps3Vector {
                    v: [f64::NAN, 0.0, 0.0]
                }
            )
            .status,
            RPS3_E_INVALID
        );
        assert_eq!(rps3_legs_lengths(h), before);
        assert_eq!(rps3_legs_close(h), RPS3_OK);
        assert_eq!(
            rps3_legs_step(h, Rps3Vector { v: [0.0; 3] }).status,
            RPS3_E_HANDLE
        );
        assert_eq!(
            rps3_legs_open(0.0, start, Rps3Vector { v: [1.0; 3] }),
            RPS3_E_INVALID
        );
        assert_eq!(
            rps3_legs_open(1e-3, start, Rps3Vector { v: [0.5, 1.0, 1.0] }),
            RPS3_E_INVALID
        );
    }

    #[test]
    fn velocity_legs_follow_the_core_plant_and_refuse_bad_settings() {
        let start = Rps3Legs {
            length: [0.28, 0.29, 0.27],
        };
        let tau = Rps3Vector {
            v: [0.005, 0.01, 0.002],
        };
        let h = rps3_velocity_legs_open(1e-3, start, tau, 0.25);
        assert!(h >= 0);
        let params = VelocityDriveParameters {
            time_constant: tau.v,
            max_velocity: 0.25,
        };
        let mut core = VelocityPlant::new(params).unwrap_or_else(|e| panic!("{e}"));
        let m = Machine::thesis();
        core.reset(&m, &Pose::default(), &start.legs());
        for n in 0..300 {
            let v = [0.01, -0.02, (n as f64 * 0.02).sin() * 0.3];
            let s = rps3_legs_step(h, Rps3Vector { v });
            assert_eq!(s.status, RPS3_OK);
            core.step(&m, &Vector3::from(v), 1e-3)
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.legs.length, core.lengths().as_array());
        }
        assert!((rps3_legs_lengths(h).legs.length[0] - 0.283).abs() < 1e-4);
        assert_eq!(rps3_legs_close(h), RPS3_OK);
        let bad = Rps3Vector {
            v: [0.005, 0.0, 0.005],
        };
        assert_eq!(
            rps3_velocity_legs_open(1e-3, start, bad, 0.25),
            RPS3_E_INVALID
        );
        assert_eq!(
            rps3_velocity_legs_open(1e-3, start, tau, -1.0),
            RPS3_E_INVALID
        );
    }

    #[test]
    fn position_legs_follow_the_rig_plant_and_refuse_bad_settings() {
        let start = Rps3Legs {
            length: [0.28, 0.29, 0.27],
        };
        let delay = Rps3Vector {
            v: [2.5e-4, 4.5e-4, 2.3e-3],
        };
        let frequency = Rps3Vector {
            v: [247.0, 257.0, 154.0],
        };
        let damping = Rps3Vector {
            v: [0.71, 0.80, 0.89],
        };
        let h = rps3_position_legs_open(1e-3, start, delay, frequency, damping, 1e-6);
        assert!(h >= 0);
        let leg = |i: usize| RigLeg {
            delay: delay.v[i],
            frequency: frequency.v[i],
            damping: damping.v[i],
        };
        let card = RigCard {
            command_period: 1e-3,
            point_period: 0.0,
            pulse: 1e-6,
            max_pulse_rate: 1e12,
        };
        let params = RigParameters {
            legs: [leg(0), leg(1), leg(2)],
            card,
            substep: 1e-4,
        };
        let mut core = RigPlant::new(params, 1e-3).unwrap_or_else(|e| panic!("{e}"));
        let m = Machine::thesis();
        core.reset(&m, &Pose::default(), &start.legs());
        for n in 0..300 {
            // A step count (whole µm) ramping out on leg 1, a sine on leg 3.
            let steps = [
                n as f64 * 20.0,
                -100.0,
                ((n as f64 * 0.05).sin() * 500.0).round(),
            ];
            let c = steps.map(|s| s * 1e-6);
            let s = rps3_legs_step(h, Rps3Vector { v: c });
            assert_eq!(s.status, RPS3_OK);
            core.step(&m, &Vector3::from(c), 1e-3)
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.legs.length, core.lengths().as_array());
        }
        // A position loop of unit gain: leg 2 settles at its 100 steps.
        assert!((rps3_legs_lengths(h).legs.length[1] - (0.29 - 100e-6)).abs() < 1e-9);
        assert_eq!(rps3_legs_close(h), RPS3_OK);
        let bad = Rps3Vector {
            v: [247.0, 0.0, 154.0],
        };
        assert_eq!(
            rps3_position_legs_open(1e-3, start, delay, bad, damping, 1e-6),
            RPS3_E_INVALID
        );
        assert_eq!(
            rps3_position_legs_open(1e-3, start, delay, frequency, damping, 0.0),
            RPS3_E_INVALID
        );
    }
}
