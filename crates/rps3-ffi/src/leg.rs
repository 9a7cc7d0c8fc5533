//! Simulated leg drives through the C ABI — what the `rps3leg` HAL
//! component runs so a loop closes without hardware, the models
//! `rps3.simulate` runs: the identified legs (3.26), rps3-sim's
//! [`ArxPlant`] discretized exactly (zero-order hold) at the host's period
//! and fed in its control units ([`ArxPlant::step_control_units`]); or
//! velocity-mode drives, its [`VelocityPlant`] fed leg velocities, m/s.

use crate::kinematics::{Rps3Legs, Rps3Vector};
use crate::pool::Pool;
use crate::status::{code, RPS3_E_INVALID, RPS3_OK};
use nalgebra::Vector3;
use rps3_core::kinematics::Pose;
use rps3_core::Machine;
use rps3_sim::actuator::{LegTransferFunction, VelocityDriveParameters};
use rps3_sim::sim::{ArxPlant, Plant, VelocityPlant};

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

// A pool slot holds either model in place (no heap to box the larger one).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy)]
enum Model {
    Arx(ArxPlant),
    Velocity(VelocityPlant),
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
        }
    }

    fn step(&mut self, command: &Vector3<f64>) -> rps3_core::Result<()> {
        match &mut self.model {
            Model::Arx(p) => p.step_control_units(command, self.dt),
            Model::Velocity(p) => p.step(&Machine::thesis(), command, self.dt),
        }
    }
}

static LEGS: Pool<Legs, LEG_SLOTS> = Pool::new();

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
    match ArxPlant::new(legs, period) {
        Ok(mut plant) => {
            let m = Machine::thesis();
            plant.reset(&m, &Pose::default(), &start.legs());
            LEGS.open(Legs {
                model: Model::Arx(plant),
                dt: period,
            })
        }
        Err(e) => code(&e),
    }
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
    match VelocityPlant::new(params) {
        Ok(mut plant) => {
            let m = Machine::thesis();
            plant.reset(&m, &Pose::default(), &start.legs());
            LEGS.open(Legs {
                model: Model::Velocity(plant),
                dt: period,
            })
        }
        Err(e) => code(&e),
    }
}

/// Advance one period under drive commands `command` (control units; m/s
/// for velocity drives); the lengths after it. A non-finite command is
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
        let before = l.model;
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
}
