//! The rigid-body plant for force control: the machine's forward dynamics
//! driven by the three actuator forces, integrated by classical RK4 at a
//! step finer than the control period, the state checked for finiteness at
//! every step.
//!
//! The plant has its own [`Machine`], so it can differ from the controller's
//! model (payload, inertia: [`Machine::with_payload`]), plus viscous leg
//! friction the controller does not know. Between command and leg force sits
//! either an ideal drive (force = command) or the motor and ball-screw model
//! of (3.27)–(3.43). An optional [`ContactSurface`] adds the environment.
//!
//! The rigid-body plant starts at rest where it is put:
//!
//! ```
//! use rps3_core::kinematics::{leg_lengths, Pose};
//! use rps3_core::Machine;
//! use rps3_sim::sim::{Plant, RigidBodyPlant, RigidPlantOptions};
//! let m = Machine::thesis();
//! let q = Pose::new(0.27, 0.05, 0.0);
//! let mut plant = RigidBodyPlant::new(RigidPlantOptions::ideal(m))?;
//! plant.reset(&m, &q, &leg_lengths(&m, &q));
//! assert!((plant.lengths().to_vector() - leg_lengths(&m, &q).to_vector()).norm() < 1e-12);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::plant::Plant;
use crate::actuator::{MotorScrewParams, MotorState};
use nalgebra::Vector3;
use rps3_core::dynamics::{task_space_model, ContactSurface};
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::{leg_lengths, length_jacobian, LegLengths, Pose};
use rps3_core::machine::Machine;

/// What turns the force command into the leg force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// Leg force equals the command, N.
    Ideal,
    /// Torque-mode drive, motor and ball screw (3.27)–(3.43).
    MotorScrew(MotorScrewParams),
}

/// Settings of the rigid-body plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidPlantOptions {
    /// The plant's true machine (masses may differ from the controller's).
    pub machine: Machine,
    /// The drive.
    pub drive: Drive,
    /// Viscous friction on each leg, N·s/m (the controller's model has none).
    pub leg_friction: f64,
    /// Largest RK4 step, s; each control period is split into equal steps no
    /// longer than this (ideal drive: 2.5 ms; motor drive: 0.1 ms, below the
    /// screw and armature time constants).
    pub max_step: f64,
    /// The environment, if any.
    pub contact: Option<ContactSurface>,
}

impl RigidPlantOptions {
    /// An ideal-drive plant identical to `machine`, 10 RK4 steps per period.
    pub fn ideal(machine: Machine) -> Self {
        Self {
            machine,
            drive: Drive::Ideal,
            leg_friction: 0.0,
            max_step: 2.5e-3,
            contact: None,
        }
    }

    /// A plant identical to `machine` driven through the motor and ball-screw
    /// model, 0.1 ms RK4 steps.
    pub fn motor(machine: Machine, params: MotorScrewParams) -> Self {
        Self {
            drive: Drive::MotorScrew(params),
            max_step: 1e-4,
            ..Self::ideal(machine)
        }
    }
}

/// Plant state: pose, rate and the three motors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidState {
    /// Pose q.
    pub q: Pose,
    /// Rate q̇.
    pub qd: Vector3<f64>,
    /// Motor states (unused with the ideal drive).
    pub motors: [MotorState; 3],
}

/// Time derivative of a [`RigidState`]: `(q̇, q̈, motor rates)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RigidDerivative {
    qd: Vector3<f64>,
    qdd: Vector3<f64>,
    motors: [MotorState; 3],
}

impl RigidState {
    fn add_scaled(&self, d: &RigidDerivative, k: f64) -> Self {
        Self {
            q: self.q + d.qd * k,
            qd: self.qd + d.qdd * k,
            motors: [
                self.motors[0].add_scaled(&d.motors[0], k),
                self.motors[1].add_scaled(&d.motors[1], k),
                self.motors[2].add_scaled(&d.motors[2], k),
            ],
        }
    }

    fn is_finite(&self) -> bool {
        self.q.iter().chain(self.qd.iter()).all(|x| x.is_finite())
            && self.motors.iter().all(|m| m.is_finite())
    }
}

/// The rigid-body plant.
#[derive(Clone, Copy, Debug)]
pub struct RigidBodyPlant {
    /// Settings.
    pub options: RigidPlantOptions,
    /// Current state.
    pub state: RigidState,
    start_lengths: LegLengths,
    force: Vector3<f64>,
}

/// Most RK4 steps one control period may take: `max_step ≥ dt / MAX_SUBSTEPS`.
pub const MAX_SUBSTEPS: u32 = 10_000;

impl RigidBodyPlant {
    /// A plant at rest at the machine's home pose. Errors: zero substeps,
    /// invalid motor constants, negative or non-finite friction.
    pub fn new(options: RigidPlantOptions) -> Result<Self> {
        if !(options.max_step.is_finite() && options.max_step > 0.0) {
            return Err(Error::InvalidParameter { name: "max_step" });
        }
        if let Drive::MotorScrew(p) = options.drive {
            if !p.is_valid() {
                return Err(Error::InvalidParameter {
                    name: "motor parameters",
                });
            }
        }
        if !(options.leg_friction.is_finite() && options.leg_friction >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "leg_friction",
            });
        }
        let q = options.machine.home_pose();
        Ok(Self {
            options,
            state: RigidState {
                q,
                qd: Vector3::zeros(),
                motors: [MotorState::default(); 3],
            },
            start_lengths: leg_lengths(&options.machine, &q),
            force: Vector3::zeros(),
        })
    }

    /// Leg forces acting in state `s` under `command`.
    fn leg_force(
        &self,
        s: &RigidState,
        command: &Vector3<f64>,
        lengths: &LegLengths,
        rates: &Vector3<f64>,
    ) -> Vector3<f64> {
        let drive = match self.options.drive {
            Drive::Ideal => *command,
            Drive::MotorScrew(p) => Vector3::from_fn(|i, _| {
                p.screw_force(&s.motors[i], lengths[i] - self.start_lengths[i], rates[i])
            }),
        };
        drive - rates * self.options.leg_friction
    }

    fn derivative(
        &self,
        s: &RigidState,
        command: &Vector3<f64>,
    ) -> Result<(RigidDerivative, Vector3<f64>)> {
        let m = &self.options.machine;
        let model = task_space_model(m, &s.q, &s.qd)?;
        let lengths = model.lengths;
        let rates = model.jacobian * s.qd;
        let force = self.leg_force(s, command, &lengths, &rates);
        let contact = self
            .options
            .contact
            .map(|c| -c.force(&s.q))
            .unwrap_or_else(Vector3::zeros);
        let qdd = model.acceleration_generalized(&force, &contact)?;
        let mut motors = [MotorState::default(); 3];
        if let Drive::MotorScrew(p) = self.options.drive {
            for i in 0..3 {
                let screw =
                    p.screw_force(&s.motors[i], lengths[i] - self.start_lengths[i], rates[i]);
                let v = p.drive_voltage(command[i], &s.motors[i]);
                motors[i] = p.derivative(&s.motors[i], v, screw);
            }
        }
        Ok((
            RigidDerivative {
                qd: s.qd,
                qdd,
                motors,
            },
            force,
        ))
    }

    /// Kinetic plus potential energy of the plant's machine, J.
    pub fn energy(&self) -> f64 {
        rps3_core::dynamics::total_energy(&self.options.machine, &self.state.q, &self.state.qd)
            .total()
    }
}

impl Plant for RigidBodyPlant {
    fn reset(&mut self, _machine: &Machine, start: &Pose, _start_lengths: &LegLengths) {
        let m = &self.options.machine;
        self.start_lengths = leg_lengths(m, start);
        let mut motors = [MotorState::default(); 3];
        // Start in static equilibrium: the motors already hold the machine's weight.
        let holding = rps3_core::dynamics::virtual_work::inverse_dynamics(
            m,
            start,
            &Vector3::zeros(),
            &Vector3::zeros(),
            &rps3_core::dynamics::Wrench::zero(),
        )
        .map(|f| f.leg)
        .unwrap_or_else(|_| Vector3::zeros());
        if let Drive::MotorScrew(p) = self.options.drive {
            for i in 0..3 {
                motors[i] = p.holding(holding[i]);
            }
        }
        self.state = RigidState {
            q: *start,
            qd: Vector3::zeros(),
            motors,
        };
        self.force = holding;
    }

    fn lengths(&self) -> LegLengths {
        leg_lengths(&self.options.machine, &self.state.q)
    }

    fn step(&mut self, _machine: &Machine, command: &Vector3<f64>, dt: f64) -> Result<()> {
        if !command.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinite { input: "command" });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        let substeps = libm::ceil(dt / self.options.max_step - 1e-9).max(1.0);
        // A bounded cycle: a step so small that one period needs more than
        // MAX_SUBSTEPS integrator steps is refused, not run for hours.
        if substeps > MAX_SUBSTEPS as f64 {
            return Err(Error::InvalidParameter {
                name: "max_step (more than MAX_SUBSTEPS integrator steps per period)",
            });
        }
        let substeps = substeps as u32;
        let h = dt / substeps as f64;
        for _ in 0..substeps {
            let s = self.state;
            let (k1, f1) = self.derivative(&s, command)?;
            let (k2, _) = self.derivative(&s.add_scaled(&k1, h / 2.0), command)?;
            let (k3, _) = self.derivative(&s.add_scaled(&k2, h / 2.0), command)?;
            let (k4, _) = self.derivative(&s.add_scaled(&k3, h), command)?;
            let next = s
                .add_scaled(&k1, h / 6.0)
                .add_scaled(&k2, h / 3.0)
                .add_scaled(&k3, h / 3.0)
                .add_scaled(&k4, h / 6.0);
            if !next.is_finite() {
                return Err(Error::NonFinite {
                    input: "plant state",
                });
            }
            self.state = next;
            self.force = f1;
        }
        Ok(())
    }

    fn forces(&self) -> Option<Vector3<f64>> {
        Some(self.force)
    }

    fn contact_force(&self) -> Option<Vector3<f64>> {
        self.options.contact.map(|c| c.force(&self.state.q))
    }
}

/// Leg rates of the plant state (for diagnostics), m/s.
pub fn leg_rates(machine: &Machine, state: &RigidState) -> Vector3<f64> {
    length_jacobian(machine, &state.q) * state.qd
}
