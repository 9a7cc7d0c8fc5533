//! One typed description of a closed-loop run: [`Scenario`].
//!
//! A scenario owns everything a run needs — machine, the controller's and the
//! truth's kinematic models, trajectory, law and gains, plant, sensor,
//! actuation, the one control period `dt`, contact, safe stop — and runs
//! itself into any [`Sink`] with [`Scenario::run`]. It is the composition root
//! for Rust users, for the front ends (Python keywords, scenario files and
//! the command line all give a [`RunSettings`], which
//! [`Scenario::from_settings`] turns into a scenario in one fixed order) and
//! for the study ([`crate::study`]).
//!
//! Validation happens once, in [`Scenario::validate`], with the crate's
//! typed errors. Settings that do not apply to the chosen law or plant are
//! refused ([`Error::NotApplicable`]), never ignored.
//!
//! ```
//! use rps3_sim::scenario::{LawKind, Scenario};
//! use rps3_sim::sim::IaeAccumulator;
//! use rps3_sim::trajectory::ThesisTrajectory;
//!
//! let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
//! s.sensor.resolution = Some(1e-6);
//! let mut iae = IaeAccumulator::new();
//! let summary = s.run(&mut iae)?;
//! assert!(summary.fault.is_none());
//! assert!(iae.summary().iae.contour_ab < 1e-4);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::actuator::{
    metres_per_control_unit, LegTransferFunction, MotorScrewParams, RigParameters,
};
use crate::names::PlantKind;
pub use crate::names::{DriveKind, Family, LawKind, ModelKind};
use crate::presets;
use crate::settings::{GainSettings, PerAxis, RunSettings};
use crate::sim::{
    ArxPlant, Card, CardFeedOptions, Fed, Feed, InPrecision, RigPlant, RigidBodyPlant,
    RigidPlantOptions, RunSummary, Sensor, SimulationOptions, Simulator, Sink, Velocity,
    VelocityPlant,
};
#[cfg(feature = "std")]
use crate::trajectory::{PathCell, PathIndex};
use crate::trajectory::{ThesisTrajectory, Trajectory};
use nalgebra::{Matrix3, Vector3};
use rps3_core::control::{
    ComputedTorqueController, ContourDirection, ContourGains, ContourOptions, Controller,
    ForceConfig, ForceGains, ForceLaw, ForceProfile, HybridConfig, HybridController, HybridGains,
    PositionConfig, PositionController, PositionLaw, Precompensation, SafeStop, ServoConfig,
};
use rps3_core::dynamics::ContactSurface;
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::{
    pose_z_axis, ForwardOptions, JacobianForm, KinematicModel, ThesisModel,
};
use rps3_core::machine::Machine;
use rps3_core::scalar::Precision;
#[cfg(feature = "std")]
use std::{vec, vec::Vec};

/// Shortest control period a scenario accepts, s.
pub const MIN_DT: f64 = 1e-4;
/// Longest control period a scenario accepts, s.
pub const MAX_DT: f64 = 0.1;

/// Largest magnitude of any numeric option or gain (SI): far above every
/// meaningful setting (gains per metre ~1e5, stiffnesses ~1e8 N/m), far
/// below where products of settings overflow.
pub const MAX_SETTING: f64 = 1e12;

/// The law and its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawSpec {
    /// Open loop, PID, CCS, CCPM.
    Position {
        /// The law.
        law: PositionLaw,
        /// Gains in the drive's unit per m (control units, or pulses on the
        /// rig), as the thesis printed them (per mm × 1000).
        gains: ContourGains,
        /// CCPM integration.
        precompensation: Precompensation,
        /// CCPM: project the accumulators normal to the path.
        projection: bool,
        /// CCPM leg-space integration: which Jacobian.
        jacobian: JacobianForm,
    },
    /// FC, FC+CCS, FC+CCPM.
    Force {
        /// The law.
        law: ForceLaw,
        /// Gains.
        gains: ForceGains,
        /// FC+CCPM: project the accumulators normal to the path.
        projection: bool,
        /// Feed the reference leg rate and acceleration forward.
        feedforward: bool,
    },
    /// Hybrid ± CCS.
    Hybrid {
        /// Gains.
        gains: HybridGains,
    },
}

impl LawSpec {
    /// Every gain zero (hybrid md too: a run then needs it given).
    pub fn zero_gains(&mut self) {
        match self {
            LawSpec::Position { gains, .. } => {
                for pid in [&mut gains.position, &mut gains.contour] {
                    (pid.kp, pid.ki, pid.kd, pid.ff1) = (0.0, 0.0, 0.0, 0.0);
                }
                (gains.precompensation_p, gains.precompensation_i) = (0.0, 0.0);
            }
            LawSpec::Force { gains, .. } => {
                *gains = ForceGains {
                    kp: 0.0,
                    kv: 0.0,
                    contour_p: 0.0,
                    contour_i: 0.0,
                    precompensation_p: 0.0,
                    precompensation_i: 0.0,
                };
            }
            LawSpec::Hybrid { gains } => {
                let z = Vector3::zeros();
                *gains = HybridGains {
                    md: z,
                    kp: z,
                    kv: z,
                    kw: 0.0,
                    ki: 0.0,
                    contour_p: z,
                    contour_i: z,
                };
            }
        }
    }
}

/// The plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantSpec {
    /// The identified ARX legs (3.26), each with its own transfer function.
    Arx {
        /// Per-leg transfer functions (the thesis's, possibly slowed).
        legs: [LegTransferFunction; 3],
    },
    /// The thesis's rig: card pulse trains and position-mode drives
    /// ([`crate::sim::RigPlant`]), with the machine's identified parameters.
    Rig {
        /// The drive chain.
        params: crate::actuator::RigParameters,
    },
    /// Velocity-mode drives ([`crate::sim::VelocityPlant`]) fed through
    /// [`crate::sim::VelocityFeed`]: the gains are per m of leg error in m/s.
    Velocity {
        /// The drives.
        params: crate::actuator::VelocityDriveParameters,
    },
    /// The rigid-body plant.
    Rigid {
        /// The drive.
        drive: DriveKind,
        /// Payload at the platform centre, kg (the controller does not know it).
        payload_mass: f64,
        /// Payload inertia (diagonal), kg·m².
        payload_inertia: f64,
        /// Viscous leg friction, N·s/m.
        leg_friction: f64,
        /// Largest integrator step, s (None: the drive's default).
        max_step: Option<f64>,
    },
}

/// The leg-length sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSpec {
    /// Quantization step, m (None: ideal).
    pub resolution: Option<f64>,
    /// Gaussian noise, m.
    pub noise_std: f64,
    /// Noise seed.
    pub seed: u64,
    /// Read every this many control periods.
    pub read_every: u32,
}

/// How commands reach the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuation {
    /// Command delay, whole control periods.
    pub delay: usize,
    /// A new command every this many control periods (held in between).
    pub update_every: u32,
}

/// The environment of the hybrid laws: a compliant surface normal to z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSpec {
    /// Surface stiffness, N/m.
    pub stiffness: f64,
    /// Surface height above the start z, m.
    pub offset: f64,
    /// Desired contact force, N.
    pub force: f64,
    /// Ramp time of the desired force, s (0: a constant force).
    pub ramp: f64,
}

impl Default for ContactSpec {
    /// 2e4 N/m at the start height, 20 N ramped in over 0.5 s.
    fn default() -> Self {
        Self {
            stiffness: 2e4,
            offset: 0.0,
            force: 20.0,
            ramp: 0.5,
        }
    }
}

/// Build a controller with `$new(model, config)` in the scenario's
/// precision (f32: the config cast once, the controller inside
/// [`InPrecision`]), optionally wrapped in f64 by `$wrap` (a closure, pasted
/// into each arm so that it takes that arm's controller type), and run it
/// on `$plant`.
macro_rules! in_precision {
    ($s:ident, $new:path, $model:expr, $cfg:expr, $plant:expr, $options:expr, $sink:expr) => {
        in_precision!($s, $new, $model, $cfg, $plant, $options, $sink, |c| c)
    };
    ($s:ident, $new:path, $model:expr, $cfg:expr, $plant:expr, $options:expr, $sink:expr, $wrap:expr) => {
        match $s.precision {
            Precision::F64 => {
                let c = ($wrap)($new($model, $cfg)?);
                $s.simulate($model, c, $plant, $options, $sink)
            }
            Precision::F32 => {
                let c = InPrecision::new($new($model, $cfg.cast::<f32>())?, &$s.machine, $s.dt)?;
                $s.simulate($model, ($wrap)(c), $plant, $options, $sink)
            }
        }
    };
}

/// One closed-loop run, described completely.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario<T> {
    /// The machine (the controller's model and the plant's, unless a payload differs).
    pub machine: Machine,
    /// The built machine, when it is not the drawing the controller
    /// believes in: the plant, the drives' readings (its leg offsets) and
    /// the truth model's true pose are its; it starts where the
    /// controller's start readings put it. `None`: `machine` (its payload
    /// aside). Position laws only: the rigid-body plant's dynamics are the
    /// thesis model's, of `machine`.
    pub true_machine: Option<Machine>,
    /// The kinematic model the controller believes in.
    pub model: AnyModel,
    /// The model that turns the plant's true lengths into the true pose.
    pub truth: AnyModel,
    /// The reference.
    pub trajectory: T,
    /// Which law (its name and family; [`Scenario::validate`] refuses a
    /// `law` of another).
    pub law_kind: LawKind,
    /// The law's configuration and gains.
    pub law: LawSpec,
    /// The thesis trajectory whose table the gains started from (`None`:
    /// gains given whole).
    pub preset: Option<ThesisTrajectory>,
    /// Final command clamp: position laws in the drive's unit (control
    /// units of the identified legs, the card's pulses), force and hybrid
    /// laws in N. `None`: the plant's default ([`Scenario::command_limit`]).
    pub command_limit: Option<f64>,
    /// The plant.
    pub plant: PlantSpec,
    /// The sensor.
    pub sensor: SensorSpec,
    /// The actuation.
    pub actuation: Actuation,
    /// The one control period, s.
    pub dt: f64,
    /// The controller's forward-kinematics settings (servo default).
    pub forward: ForwardOptions,
    /// Safe stop after a fault.
    pub safe_stop: SafeStop,
    /// Back-calculation gain of the anti-windup, `[0, 1]`.
    pub anti_windup: f64,
    /// Seconds a run goes on after a fault (the safe stop); 0: it ends there.
    pub after_fault: f64,
    /// Where the contour error's path direction comes from.
    pub contour_direction: ContourDirection,
    /// Tell CCPM the command delay (its precompensation then limits its
    /// bandwidth to it, [`PositionConfig::told_delay`]).
    pub tell_delay: bool,
    /// CCPM on the rig plant: feed the precompensated target to the card,
    /// not only the reference ([`CardFeedOptions::precompensation`]).
    pub feed_precompensation: bool,
    /// The environment (hybrid laws only).
    pub contact: Option<ContactSpec>,
    /// The controller's arithmetic (the plant and metrics stay f64).
    pub precision: Precision,
    /// Compute the true contour metric each cycle
    /// ([`SimulationOptions::path_metrics`]; default true).
    pub path_metrics: bool,
}

/// A machine's drives beside its mechanism (its description file's `[rig]`
/// and `[velocity_drive]`), which the plants of `plant='rig'` and
/// `plant='velocity'` need.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Drives {
    /// The identified drive chain of the thesis's rig.
    pub rig: Option<RigParameters>,
    /// Velocity-mode drives.
    pub velocity: Option<crate::actuator::VelocityDriveParameters>,
}

impl From<Option<RigParameters>> for Drives {
    fn from(rig: Option<RigParameters>) -> Self {
        Self {
            rig,
            velocity: None,
        }
    }
}

/// The command clamp with `plant="rig"`, pulses: commands are leg targets,
/// so the clamp is far beyond any stroke (1 m at 1 µm per pulse).
pub const RIG_MAX_COMMAND: f64 = 1e6;

impl Scenario<ThesisTrajectory> {
    /// A run of `law` on a thesis trajectory with the thesis's gains for it.
    pub fn thesis_run(trajectory: ThesisTrajectory, law: LawKind) -> Self {
        Scenario::new(trajectory, law, trajectory)
    }
}

impl<T: Trajectory> Scenario<T> {
    /// A run of `law` on `trajectory` with the thesis machine and model, the
    /// gains of the table the thesis used for `table_trajectory` (user
    /// trajectories: the circle's, trajectory 2), T = 10 ms, an ideal sensor,
    /// no delay, the plant of the law's family (ARX legs; rigid body with an
    /// ideal drive; plus the default contact for hybrid laws).
    pub fn new(trajectory: T, law: LawKind, table_trajectory: ThesisTrajectory) -> Self {
        let tf = LegTransferFunction::thesis();
        let arx = PlantSpec::Arx { legs: [tf; 3] };
        let rigid = PlantSpec::Rigid {
            drive: DriveKind::Ideal,
            payload_mass: 0.0,
            payload_inertia: 0.0,
            leg_friction: 0.0,
            max_step: None,
        };
        let (spec, plant, contact) = match law.family() {
            Family::Position => {
                let pl = law.position_law().unwrap_or(PositionLaw::Ccs);
                let thesis = law == LawKind::CcpmThesis;
                let spec = LawSpec::Position {
                    law: pl,
                    gains: presets::position_preset(table_trajectory, pl),
                    precompensation: if thesis {
                        Precompensation::LegEuler
                    } else {
                        Precompensation::Pose
                    },
                    projection: !thesis,
                    jacobian: if thesis {
                        JacobianForm::Thesis
                    } else {
                        JacobianForm::Exact
                    },
                };
                (spec, arx, None)
            }
            Family::Force => {
                let fl = law.force_law().unwrap_or(ForceLaw::Fc);
                let spec = LawSpec::Force {
                    law: fl,
                    gains: presets::force_preset(table_trajectory, fl),
                    projection: law != LawKind::FcCcpmThesis,
                    feedforward: !matches!(law, LawKind::FcCcsThesis | LawKind::FcCcpmThesis),
                };
                (spec, rigid, None)
            }
            Family::Hybrid => {
                let spec = LawSpec::Hybrid {
                    gains: presets::hybrid_preset(law == LawKind::HybridCcs),
                };
                (spec, rigid, Some(ContactSpec::default()))
            }
        };
        let thesis = AnyModel::Thesis(ThesisModel);
        Self {
            machine: Machine::thesis(),
            true_machine: None,
            model: thesis,
            truth: thesis,
            trajectory,
            law_kind: law,
            law: spec,
            preset: Some(table_trajectory),
            command_limit: None,
            plant,
            sensor: SensorSpec {
                resolution: None,
                noise_std: 0.0,
                seed: 0,
                read_every: 1,
            },
            actuation: Actuation {
                delay: 0,
                update_every: 1,
            },
            dt: 0.01,
            forward: ForwardOptions::servo(),
            safe_stop: SafeStop::default(),
            anti_windup: 1.0,
            after_fault: 0.0,
            contour_direction: ContourDirection::Thesis,
            tell_delay: false,
            feed_precompensation: false,
            contact,
            precision: Precision::F64,
            path_metrics: true,
        }
    }

    /// The same scenario with another trajectory.
    pub fn with_trajectory<U>(self, trajectory: U) -> Scenario<U> {
        Scenario {
            machine: self.machine,
            true_machine: self.true_machine,
            model: self.model,
            truth: self.truth,
            trajectory,
            law_kind: self.law_kind,
            law: self.law,
            preset: self.preset,
            command_limit: self.command_limit,
            plant: self.plant,
            sensor: self.sensor,
            actuation: self.actuation,
            dt: self.dt,
            forward: self.forward,
            safe_stop: self.safe_stop,
            anti_windup: self.anti_windup,
            after_fault: self.after_fault,
            contour_direction: self.contour_direction,
            tell_delay: self.tell_delay,
            feed_precompensation: self.feed_precompensation,
            contact: self.contact,
            precision: self.precision,
            path_metrics: self.path_metrics,
        }
    }

    fn family(&self) -> Family {
        self.law_kind.family()
    }

    fn only(&self, option: &'static str, families: &[Family]) -> Result<()> {
        if families.contains(&self.family()) {
            Ok(())
        } else {
            Err(self.not_applicable(option))
        }
    }

    /// `option` does not apply to this scenario's law.
    fn not_applicable(&self, option: &'static str) -> Error {
        Error::NotApplicable {
            option,
            law: self.law_kind.name(),
        }
    }

    /// A period given in seconds as a whole number of control periods.
    fn periods(&self, option: &'static str, seconds: f64) -> Result<u32> {
        let n = libm::round(seconds / self.dt);
        if !(n >= 1.0 && n <= u32::MAX as f64) || libm::fabs(n * self.dt - seconds) > 1e-9 * seconds
        {
            return Err(Error::InvalidParameter { name: option });
        }
        Ok(n as u32)
    }

    fn rigid_mut(&mut self, option: &'static str) -> Result<&mut PlantSpec> {
        match &mut self.plant {
            p @ PlantSpec::Rigid { .. } => Ok(p),
            PlantSpec::Arx { .. } | PlantSpec::Rig { .. } | PlantSpec::Velocity { .. } => {
                Err(Error::NotApplicable {
                    option,
                    law: self.law_kind.name(),
                })
            }
        }
    }

    fn contact_mut(&mut self, option: &'static str) -> Result<&mut ContactSpec> {
        let law = self.law_kind.name();
        self.contact
            .as_mut()
            .ok_or(Error::NotApplicable { option, law })
    }

    /// Set the control period, s (in `[MIN_DT, MAX_DT]`). Counts of periods
    /// ([`SensorSpec::read_every`], [`Actuation::update_every`]) stay counts.
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        if !(dt.is_finite() && (MIN_DT..=MAX_DT).contains(&dt)) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        self.dt = dt;
        Ok(())
    }

    /// The scenario `settings` describe on `trajectory`, on `machine` with
    /// its kinematic model `model` and its drives `drives` (an identified
    /// rig, which `plant='rig'` needs, velocity drives for `plant='velocity'`;
    /// an `Option<RigParameters>` converts). `settings.trajectory` names the thesis
    /// trajectory `trajectory` is, if it is one: its table's gains are the
    /// default preset; another trajectory has none, and needs `preset` or
    /// `gains` (given without a preset, the gains not given are zero).
    ///
    /// The settings apply in one fixed order (period, models, sensor,
    /// actuation, plant and what acts on it, law options, limits, gains),
    /// so the result does not depend on the order they were written in;
    /// then the whole is [`Scenario::validate`]d. Errors name the setting:
    /// out of range, of the wrong kind, or not applicable to the law or
    /// its plant.
    pub fn from_settings(
        trajectory: T,
        settings: &RunSettings,
        machine: Machine,
        model: AnyModel,
        drives: impl Into<Drives>,
    ) -> Result<Self> {
        let law = settings.controller.ok_or(Error::InvalidParameter {
            name: "controller (missing)",
        })?;
        let table = settings.preset.or(settings.trajectory);
        // Open loop has no gains to take from a table.
        if table.is_none() && settings.gains.is_none() && law != LawKind::OpenLoop {
            return Err(Error::InvalidParameter {
                name: "gains (a user or G-code trajectory has no thesis table to take them from: \
                       give gains=, or preset= a thesis trajectory whose table's gains to use, \
                       e.g. preset='trajectory2')",
            });
        }
        let mut s = Scenario::new(
            trajectory,
            law,
            table.unwrap_or(ThesisTrajectory::Trajectory2),
        );
        if table.is_none() {
            s.law.zero_gains();
            s.preset = None;
        }
        s.machine = machine;
        s.model = model;
        s.apply(settings, drives.into())?;
        s.validate()?;
        Ok(s)
    }

    /// Apply every setting `s` gives, in the one order [`Scenario::from_settings`] documents.
    fn apply(&mut self, s: &RunSettings, drives: Drives) -> Result<()> {
        use Family::*;
        if let Some(dt) = s.dt {
            self.set_dt(dt)?;
        }
        if let Some(m) = s.model {
            self.model = m.model();
        }
        self.truth = match s.truth {
            Some(t) => t.model(),
            None => self.model,
        };
        if let Some(p) = s.precision {
            self.precision = p;
        }
        if let Some(x) = s.quantization {
            // 0 is the ideal sensor (no quantization), as None is.
            let x = non_negative("quantization", x)?;
            self.sensor.resolution = (x > 0.0).then_some(x);
        }
        if let Some(x) = s.noise_std {
            self.sensor.noise_std = non_negative("noise_std", x)?;
        }
        if let Some(x) = s.seed {
            self.sensor.seed = x;
        }
        if let Some(x) = s.read_period {
            self.sensor.read_every = self.periods("read_period", positive("read_period", x)?)?;
        }
        if let Some(d) = s.delay {
            if d as usize > crate::sim::simulator::MAX_DELAY {
                return Err(Error::InvalidParameter { name: "delay" });
            }
            self.actuation.delay = d as usize;
        }
        if let Some(x) = s.update_period {
            self.actuation.update_every =
                self.periods("update_period", positive("update_period", x)?)?;
        }
        if let Some(x) = s.fk_tolerance {
            self.forward.tolerance = non_negative("fk_tolerance", x)?;
        }
        if let Some(n) = s.fk_max_iterations {
            if !(1..=10_000).contains(&n) {
                return Err(Error::InvalidParameter {
                    name: "fk_max_iterations",
                });
            }
            self.forward.max_iterations = n;
        }
        if let Some(x) = s.after_fault {
            self.after_fault = non_negative("after_fault", x)?;
        }
        if let Some(k) = s.anti_windup {
            if !(0.0..=1.0).contains(&k) {
                return Err(Error::InvalidParameter {
                    name: "anti_windup",
                });
            }
            self.anti_windup = k;
        }
        if let Some(d) = s.contour_direction {
            self.contour_direction = d;
        }
        if let Some(b) = s.path_metrics {
            self.path_metrics = b;
        }
        if let Some(kind) = s.plant {
            self.only("plant", &[Position])?;
            self.plant = match kind {
                PlantKind::Arx => PlantSpec::Arx {
                    legs: [LegTransferFunction::thesis(); 3],
                },
                PlantKind::Rig => PlantSpec::Rig {
                    params: drives.rig.ok_or(Error::NotApplicable {
                        option: "plant='rig' (the machine's description has no [rig] group)",
                        law: self.law_kind.name(),
                    })?,
                },
                PlantKind::Velocity => PlantSpec::Velocity {
                    params: drives.velocity.ok_or(Error::NotApplicable {
                        option: "plant='velocity' (the machine's description has no [velocity_drive] group)",
                        law: self.law_kind.name(),
                    })?,
                },
            };
        }
        if let Some(f) = s.leg_slowdown {
            self.only("leg_slowdown", &[Position])?;
            if !matches!(self.plant, PlantSpec::Arx { .. }) {
                return Err(Error::NotApplicable {
                    option: "leg_slowdown (ARX legs only, not plant='rig' or 'velocity')",
                    law: self.law_kind.name(),
                });
            }
            let f = f.values();
            for x in f {
                positive("leg_slowdown", x)?;
            }
            let tf = LegTransferFunction::thesis();
            self.plant = PlantSpec::Arx {
                legs: [tf.slowed(f[0]), tf.slowed(f[1]), tf.slowed(f[2])],
            };
        }
        let ccpm = matches!(
            self.law,
            LawSpec::Position {
                law: PositionLaw::Ccpm,
                ..
            }
        );
        if let Some(p) = s.precompensation {
            if let LawSpec::Position {
                law: PositionLaw::Ccpm,
                precompensation,
                ..
            } = &mut self.law
            {
                *precompensation = p;
            } else {
                return Err(self.not_applicable("precompensation"));
            }
        }
        if let Some(j) = s.jacobian {
            match &mut self.law {
                LawSpec::Position {
                    law: PositionLaw::Ccpm,
                    precompensation: Precompensation::LegEuler,
                    jacobian,
                    ..
                } => *jacobian = j,
                LawSpec::Position {
                    law: PositionLaw::Ccpm,
                    ..
                } => {
                    return Err(self.not_applicable(
                        "jacobian (it acts only with precompensation='leg_euler')",
                    ))
                }
                _ => return Err(self.not_applicable("jacobian")),
            }
        }
        if let Some(b) = s.tell_delay {
            if !ccpm {
                return Err(self.not_applicable("tell_delay"));
            }
            self.tell_delay = b;
        }
        if let Some(b) = s.feed_precompensation {
            if !ccpm {
                return Err(self.not_applicable("feed_precompensation"));
            }
            self.feed_precompensation = b;
        }
        if let Some(b) = s.projection {
            match &mut self.law {
                LawSpec::Position {
                    law: PositionLaw::Ccpm,
                    projection,
                    ..
                }
                | LawSpec::Force {
                    law: ForceLaw::FcCcpm,
                    projection,
                    ..
                } => *projection = b,
                _ => return Err(self.not_applicable("projection")),
            }
        }
        if let Some(b) = s.feedforward {
            match &mut self.law {
                LawSpec::Force { feedforward, .. } => *feedforward = b,
                _ => return Err(self.not_applicable("feedforward")),
            }
        }
        if let Some(x) = s.max_command {
            self.only("max_command", &[Position])?;
            self.command_limit = Some(positive("max_command", x)?);
        }
        if let Some(x) = s.max_force {
            self.only("max_force", &[Force, Hybrid])?;
            self.command_limit = Some(positive("max_force", x)?);
        }
        if let Some(d) = s.drive {
            if let PlantSpec::Rigid { drive, .. } = self.rigid_mut("drive")? {
                *drive = d;
            }
        }
        if let Some(x) = s.payload_mass {
            let x = non_negative("payload_mass", x)?;
            if let PlantSpec::Rigid { payload_mass, .. } = self.rigid_mut("payload_mass")? {
                *payload_mass = x;
            }
        }
        if let Some(x) = s.payload_inertia {
            let x = non_negative("payload_inertia", x)?;
            if let PlantSpec::Rigid {
                payload_inertia, ..
            } = self.rigid_mut("payload_inertia")?
            {
                *payload_inertia = x;
            }
        }
        if let Some(x) = s.leg_friction {
            let x = non_negative("leg_friction", x)?;
            if let PlantSpec::Rigid { leg_friction, .. } = self.rigid_mut("leg_friction")? {
                *leg_friction = x;
            }
        }
        if let Some(x) = s.max_step {
            let x = positive("max_step", x)?;
            if let PlantSpec::Rigid { max_step, .. } = self.rigid_mut("max_step")? {
                *max_step = Some(x);
            }
        }
        if let Some(x) = s.stop_ramp {
            self.only("stop_ramp", &[Force, Hybrid])?;
            self.safe_stop.ramp_time = non_negative("stop_ramp", x)?;
        }
        if let Some(t) = s.stop_target {
            self.only("stop_target", &[Force, Hybrid])?;
            self.safe_stop.force_target = t;
        }
        if let Some(x) = s.withdraw {
            self.only("withdraw", &[Hybrid])?;
            self.safe_stop.withdraw_distance = non_negative("withdraw", x)?;
        }
        if let Some(x) = s.contact_stiffness {
            let x = positive("contact_stiffness", x)?;
            self.contact_mut("contact_stiffness")?.stiffness = x;
        }
        if let Some(x) = s.contact_force {
            let x = finite("contact_force", x)?;
            self.contact_mut("contact_force")?.force = x;
        }
        if let Some(x) = s.force_ramp {
            let x = non_negative("force_ramp", x)?;
            self.contact_mut("force_ramp")?.ramp = x;
        }
        if let Some(x) = s.contact_offset {
            let x = finite("contact_offset", x)?;
            self.contact_mut("contact_offset")?.offset = x;
        }
        if let Some(g) = &s.gains {
            self.apply_gains(g)?;
        }
        Ok(())
    }

    /// Set the gains `g` gives (names the law's family does not take are refused).
    pub fn apply_gains(&mut self, g: &GainSettings) -> Result<()> {
        let law = self.law_kind.name();
        let refuse = |option: &'static str, v: Option<PerAxis>| match v {
            Some(_) => Err(Error::NotApplicable { option, law }),
            None => Ok(()),
        };
        match &mut self.law {
            LawSpec::Position { gains, .. } => {
                refuse("kv", g.kv)?;
                refuse("kw", g.kw)?;
                refuse("md", g.md)?;
                set_scalar(&mut gains.position.kp, "kp", g.kp)?;
                set_scalar(&mut gains.position.ki, "ki", g.ki)?;
                set_scalar(&mut gains.position.kd, "kd", g.kd)?;
                set_scalar(&mut gains.position.ff1, "ff1", g.ff1)?;
                set_scalar(&mut gains.contour.kp, "contour_kp", g.contour_kp)?;
                set_scalar(&mut gains.contour.ki, "contour_ki", g.contour_ki)?;
                set_scalar(&mut gains.precompensation_p, "precomp_kp", g.precomp_kp)?;
                set_scalar(&mut gains.precompensation_i, "precomp_ki", g.precomp_ki)?;
            }
            LawSpec::Force { gains, .. } => {
                refuse("ki", g.ki)?;
                refuse("kd", g.kd)?;
                refuse("ff1", g.ff1)?;
                refuse("kw", g.kw)?;
                refuse("md", g.md)?;
                set_scalar(&mut gains.kp, "kp", g.kp)?;
                set_scalar(&mut gains.kv, "kv", g.kv)?;
                set_scalar(&mut gains.contour_p, "contour_kp", g.contour_kp)?;
                set_scalar(&mut gains.contour_i, "contour_ki", g.contour_ki)?;
                set_scalar(&mut gains.precompensation_p, "precomp_kp", g.precomp_kp)?;
                set_scalar(&mut gains.precompensation_i, "precomp_ki", g.precomp_ki)?;
            }
            LawSpec::Hybrid { gains } => {
                refuse("kd", g.kd)?;
                refuse("ff1", g.ff1)?;
                refuse("precomp_kp", g.precomp_kp)?;
                refuse("precomp_ki", g.precomp_ki)?;
                set_vector(&mut gains.md, "md", g.md)?;
                set_vector(&mut gains.kp, "kp", g.kp)?;
                set_vector(&mut gains.kv, "kv", g.kv)?;
                set_scalar(&mut gains.kw, "kw", g.kw)?;
                set_scalar(&mut gains.ki, "ki", g.ki)?;
                set_vector(&mut gains.contour_p, "contour_kp", g.contour_kp)?;
                set_vector(&mut gains.contour_i, "contour_ki", g.contour_ki)?;
            }
        }
        Ok(())
    }

    /// Every gain of the law, in the units the scenario uses (the drive's
    /// unit per m for position laws).
    pub fn gain_settings(&self) -> GainSettings {
        let all = |x: f64| Some(PerAxis::All(x));
        let each = |v: Vector3<f64>| Some(PerAxis::Each([v[0], v[1], v[2]]));
        match &self.law {
            LawSpec::Position { gains: g, .. } => GainSettings {
                kp: all(g.position.kp),
                ki: all(g.position.ki),
                kd: all(g.position.kd),
                ff1: all(g.position.ff1),
                contour_kp: all(g.contour.kp),
                contour_ki: all(g.contour.ki),
                precomp_kp: all(g.precompensation_p),
                precomp_ki: all(g.precompensation_i),
                ..GainSettings::NONE
            },
            LawSpec::Force { gains: g, .. } => GainSettings {
                kp: all(g.kp),
                kv: all(g.kv),
                contour_kp: all(g.contour_p),
                contour_ki: all(g.contour_i),
                precomp_kp: all(g.precompensation_p),
                precomp_ki: all(g.precompensation_i),
                ..GainSettings::NONE
            },
            LawSpec::Hybrid { gains: g } => GainSettings {
                md: each(g.md),
                kp: each(g.kp),
                kv: each(g.kv),
                kw: all(g.kw),
                ki: all(g.ki),
                contour_kp: each(g.contour_p),
                contour_ki: each(g.contour_i),
                ..GainSettings::NONE
            },
        }
    }

    /// The command clamp in force: [`Scenario::command_limit`]'s value or
    /// the plant's default (the identified legs' [`presets::MAX_COMMAND`],
    /// the rig's [`RIG_MAX_COMMAND`], the velocity drives' velocity limit, the rigid plant's
    /// [`rps3_core::control::force::MAX_FORCE`]).
    pub fn command_limit(&self) -> f64 {
        self.command_limit.unwrap_or(match self.plant {
            PlantSpec::Arx { .. } => presets::MAX_COMMAND,
            PlantSpec::Rig { .. } => RIG_MAX_COMMAND,
            PlantSpec::Velocity { params } => params.max_velocity,
            PlantSpec::Rigid { .. } => rps3_core::control::force::MAX_FORCE,
        })
    }

    /// The contour thresholds the controller uses: above the sensor's rate
    /// noise ([`ContourOptions::for_sensor`]).
    pub fn contour_options(&self) -> ContourOptions {
        let rho = self.machine.platform_joint[0].norm();
        ContourOptions {
            direction: self.contour_direction,
            ..ContourOptions::for_sensor(
                self.sensor.resolution.unwrap_or(0.0),
                self.sensor.noise_std,
                self.dt,
                rho,
            )
        }
    }

    /// The simulator's settings.
    pub fn simulation_options(&self) -> SimulationOptions {
        SimulationOptions {
            dt: self.dt,
            sensor: Sensor::new(
                self.sensor.resolution,
                self.sensor.noise_std,
                self.sensor.seed,
            ),
            delay: self.actuation.delay,
            read_every: self.sensor.read_every,
            update_every: self.actuation.update_every,
            after_fault: self.after_fault,
            path_metrics: self.path_metrics,
        }
    }

    /// The most records a run of this scenario produces: every control
    /// period of the trajectory plus the safe stop after a fault. What a
    /// caller sizes its buffers (and its memory limits) by.
    pub fn cycles(&self) -> u64 {
        let per = |t: f64| libm::floor(t / self.dt + 1e-9);
        let n = per(self.trajectory.duration()) + 1.0 + per(self.after_fault);
        if n.is_finite() && n < u64::MAX as f64 {
            n as u64
        } else {
            u64::MAX
        }
    }

    /// Errors naming the first inadmissible setting.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && (MIN_DT..=MAX_DT).contains(&self.dt)) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        self.simulation_options().validate()?;
        if let Some(m) = &self.true_machine {
            m.validate()?;
            if matches!(self.plant, PlantSpec::Rigid { .. }) {
                return Err(Error::NotApplicable {
                    option: "true_machine (position laws' plants only: the rigid-body plant's \
                             dynamics are the thesis model's)",
                    law: self.law_kind.name(),
                });
            }
        }
        let duration = self.trajectory.duration();
        if !(duration.is_finite() && duration > 0.0) {
            return Err(Error::InvalidParameter {
                name: "trajectory duration",
            });
        }
        for (x, input) in [
            (duration, "trajectory duration"),
            (self.after_fault, "after_fault"),
        ] {
            if x.is_nan() || x > rps3_core::bounds::MAX_DURATION {
                return Err(Error::OutOfScale {
                    input,
                    bound: rps3_core::bounds::MAX_DURATION,
                });
            }
        }
        if let PlantSpec::Rigid {
            max_step: Some(h), ..
        } = self.plant
        {
            if h < self.dt / crate::sim::rigid::MAX_SUBSTEPS as f64 {
                return Err(Error::InvalidParameter {
                    name: "max_step (at least dt / 10000: one period may take at most 10000 integrator steps)",
                });
            }
        }
        if self.family() != Family::Position && !matches!(self.model, AnyModel::Thesis(_)) {
            return Err(Error::NotApplicable {
                option: "model (force and hybrid laws use the thesis model's dynamics)",
                law: self.law_kind.name(),
            });
        }
        match (self.family(), &self.plant) {
            (
                Family::Position,
                PlantSpec::Arx { .. } | PlantSpec::Rig { .. } | PlantSpec::Velocity { .. },
            ) => {}
            (Family::Force | Family::Hybrid, PlantSpec::Rigid { .. }) => {}
            _ => {
                return Err(Error::NotApplicable {
                    option: "plant",
                    law: self.law_kind.name(),
                })
            }
        }
        let consistent = match (&self.law, self.family()) {
            (LawSpec::Position { law, .. }, Family::Position) => {
                Some(*law) == self.law_kind.position_law()
            }
            (LawSpec::Force { law, .. }, Family::Force) => Some(*law) == self.law_kind.force_law(),
            (LawSpec::Hybrid { gains }, Family::Hybrid) => gains.md.iter().all(|m| *m > 0.0),
            _ => false,
        };
        if !consistent {
            return Err(Error::InvalidParameter {
                name: "law (not a configuration of law_kind's law, or a hybrid md not > 0)",
            });
        }
        if let Some(limit) = self.command_limit {
            positive("command_limit", limit)?;
        }
        if self.feed_precompensation && !matches!(self.plant, PlantSpec::Rig { .. }) {
            return Err(Error::NotApplicable {
                option: "feed_precompensation (it acts only with plant='rig')",
                law: self.law_kind.name(),
            });
        }
        if (self.family() == Family::Hybrid) != self.contact.is_some() {
            return Err(Error::NotApplicable {
                option: "contact",
                law: self.law_kind.name(),
            });
        }
        if let Some(c) = &self.contact {
            let ok = [c.stiffness, c.offset, c.force, c.ramp]
                .iter()
                .all(|x| x.is_finite())
                && c.stiffness > 0.0
                && c.ramp >= 0.0;
            if !ok {
                return Err(Error::InvalidParameter { name: "contact" });
            }
        }
        Ok(())
    }

    fn rigid_options(&self) -> Result<RigidPlantOptions> {
        let PlantSpec::Rigid {
            drive,
            payload_mass,
            payload_inertia,
            leg_friction,
            max_step,
        } = self.plant
        else {
            return Err(Error::NotApplicable {
                option: "plant",
                law: self.law_kind.name(),
            });
        };
        let m = self.machine;
        let mut o = match drive {
            DriveKind::Ideal => RigidPlantOptions::ideal(m),
            DriveKind::Motor => RigidPlantOptions::motor(m, MotorScrewParams::thesis()),
        };
        o.machine = m.with_payload(
            payload_mass,
            Matrix3::from_diagonal_element(payload_inertia),
        );
        o.leg_friction = leg_friction;
        if let Some(h) = max_step {
            o.max_step = h;
        }
        if let Some(c) = &self.contact {
            let start = self.trajectory.sample(0.0).q;
            let rest = start + pose_z_axis() * c.offset;
            o.contact = Some(ContactSurface::new(pose_z_axis(), rest, c.stiffness)?);
        }
        Ok(o)
    }

    /// What [`Scenario::run`] checks before its first cycle, without running:
    /// the settings, and the trajectory's start inside the limits.
    pub fn check_start(&self) -> Result<()> {
        self.validate()?;
        let start = self.trajectory.sample(0.0).q;
        rps3_core::kinematics::checked_lengths(&self.model, &self.machine, &start).map(|_| ())
    }

    /// Run the scenario into `sink`. Errors (before any cycle): invalid
    /// settings, a start outside the limits.
    pub fn run<S: Sink + ?Sized>(&self, sink: &mut S) -> Result<RunSummary> {
        self.validate()?;
        let options = self.simulation_options();
        let contour = self.contour_options();
        match self.law {
            LawSpec::Position {
                law,
                gains,
                precompensation,
                projection,
                jacobian,
            } => {
                // Gains and limit are in the drive's unit (control units of
                // the identified legs, the card's pulses); the drive's
                // metres per unit make them the laws' own (m per m, m).
                let s = match self.plant {
                    PlantSpec::Rig { params } => params.card.pulse,
                    PlantSpec::Velocity { .. } => 1.0,
                    _ => metres_per_control_unit(),
                };
                let servo = ServoConfig::new(self.dt, self.command_limit() * s);
                let mut cfg = PositionConfig::new(law, gains.with_output_scale(s), servo);
                cfg.contour = contour;
                cfg.forward = self.forward;
                cfg.precompensation = precompensation;
                cfg.projection = projection;
                cfg.jacobian = jacobian;
                cfg.told_delay = if self.tell_delay {
                    self.actuation.delay as u32
                } else {
                    0
                };
                cfg.safe_stop = self.safe_stop;
                cfg.anti_windup = self.anti_windup;
                match self.plant {
                    PlantSpec::Rig { params } => {
                        // The card takes leg targets: the PC feeds it the
                        // planned points, and the feedback laws' output is
                        // an offset on them. The card moves to each point
                        // itself; only the law's corrections wait a command
                        // period.
                        let card = CardFeedOptions {
                            point_period: params.card.point_period,
                            lead: if params.card.point_period > 0.0 {
                                params.card.command_period
                            } else {
                                0.0
                            },
                            precompensation: self.feed_precompensation,
                            open_loop: law == PositionLaw::OpenLoop,
                        };
                        let plant = RigPlant::new(params, self.dt)?;
                        self.run_fed(cfg, Card::new(card, self.dt), plant, options, sink)
                    }
                    PlantSpec::Arx { legs } => {
                        self.run_position(cfg, ArxPlant::new(legs, self.dt)?, options, sink)
                    }
                    PlantSpec::Velocity { params } => {
                        let plant = VelocityPlant::new(params)?;
                        self.run_fed(cfg, Velocity::new(), plant, options, sink)
                    }
                    PlantSpec::Rigid { .. } => Err(Error::NotApplicable {
                        option: "plant",
                        law: self.law_kind.name(),
                    }),
                }
            }
            LawSpec::Force {
                law,
                gains,
                projection,
                feedforward,
            } => {
                let mut cfg = ForceConfig::new(law, gains);
                cfg.projection = projection;
                cfg.reference_feedforward = feedforward;
                cfg.dt = self.dt;
                cfg.max_force = self.command_limit();
                cfg.contour = contour;
                cfg.forward = self.forward;
                cfg.safe_stop = self.safe_stop;
                cfg.anti_windup = self.anti_windup;
                let plant = RigidBodyPlant::new(self.rigid_options()?)?;
                in_precision!(
                    self,
                    ComputedTorqueController::new,
                    ThesisModel,
                    cfg,
                    plant,
                    options,
                    sink
                )
            }
            LawSpec::Hybrid { gains } => {
                let c = self.contact.unwrap_or_default();
                let profile = if c.ramp > 0.0 {
                    ForceProfile::Ramp {
                        force: c.force,
                        duration: c.ramp,
                    }
                } else {
                    ForceProfile::Constant(c.force)
                };
                let mut cfg = HybridConfig::new(gains, pose_z_axis(), profile);
                cfg.dt = self.dt;
                cfg.max_force = self.command_limit();
                cfg.contour = contour;
                cfg.forward = self.forward;
                cfg.safe_stop = self.safe_stop;
                cfg.anti_windup = self.anti_windup;
                let plant = RigidBodyPlant::new(self.rigid_options()?)?;
                in_precision!(
                    self,
                    HybridController::new,
                    ThesisModel,
                    cfg,
                    plant,
                    options,
                    sink
                )
            }
        }
    }

    /// A position law's loop on either of its plants.
    fn run_position<P: crate::sim::Plant, S: Sink + ?Sized>(
        &self,
        cfg: PositionConfig,
        plant: P,
        options: SimulationOptions,
        sink: &mut S,
    ) -> Result<RunSummary> {
        // The thesis model by its own type, as the bare benchmark builds it:
        // its kinematics inline into the law's cycle, not behind a match.
        match self.model {
            AnyModel::Thesis(m) => {
                in_precision!(self, PositionController::new, m, cfg, plant, options, sink)
            }
            m => in_precision!(self, PositionController::new, m, cfg, plant, options, sink),
        }
    }

    /// A position law whose drives take its command through `feed` (the
    /// rig's card fed the planned points, [`CardFeed`]; velocity drives,
    /// [`VelocityFeed`]), the feed in f64 as a PC or a drive interface
    /// runs it, around the law in its precision.
    fn run_fed<F: Feed + Copy, P: crate::sim::Plant, S: Sink + ?Sized>(
        &self,
        cfg: PositionConfig,
        feed: F,
        plant: P,
        options: SimulationOptions,
        sink: &mut S,
    ) -> Result<RunSummary> {
        in_precision!(
            self,
            PositionController::new,
            self.model,
            cfg,
            plant,
            options,
            sink,
            |c| Fed::with(c, feed)
        )
    }

    /// One run of controller `c` (built for this scenario) on `plant`.
    fn simulate<K, C, P, S>(
        &self,
        model: K,
        c: C,
        plant: P,
        options: SimulationOptions,
        sink: &mut S,
    ) -> Result<RunSummary>
    where
        K: KinematicModel,
        C: Controller,
        P: crate::sim::Plant,
        S: Sink + ?Sized,
    {
        let mut sim = Simulator::new(&self.machine, model, c, plant, &self.trajectory, options)?;
        sim.set_truth(self.truth);
        if let Some(m) = &self.true_machine {
            sim.set_true_machine(m)?;
        }
        // Without std (no heap for the cells) each cycle searches afresh.
        #[cfg(feature = "std")]
        let cells = if options.path_metrics {
            path_cells(&self.trajectory)
        } else {
            Vec::new()
        };
        #[cfg(feature = "std")]
        if !cells.is_empty() {
            sim.set_path_index(PathIndex::new(&cells, PATH_CELL_WIDTH));
        }
        Ok(sim.run(sink))
    }

    /// Whether the plant reports actuator forces (the rigid-body plant does).
    pub fn has_forces(&self) -> bool {
        matches!(self.plant, PlantSpec::Rigid { .. })
    }
}

/// Width of the path metric's cells, s: 100 to a ±1 s window, each a
/// fraction of a degree of the thesis's circles.
pub const PATH_CELL_WIDTH: f64 = 0.02;

/// The cells of `trajectory` for [`PathIndex`] (`std`).
#[cfg(feature = "std")]
pub fn path_cells<T: Trajectory + ?Sized>(trajectory: &T) -> Vec<PathCell> {
    let n = PathIndex::cell_count(trajectory.duration(), PATH_CELL_WIDTH);
    let blank = PathCell::new(trajectory, 0.0, 0.0);
    let mut cells = vec![blank; n];
    PathIndex::fill(trajectory, PATH_CELL_WIDTH, &mut cells);
    cells
}

/// `x`, finite and within [`MAX_SETTING`].
fn finite(name: &'static str, x: f64) -> Result<f64> {
    rps3_core::bounds::within(&[x], MAX_SETTING, name)?;
    Ok(x)
}

/// `x`, finite, within [`MAX_SETTING`] and ≥ 0 (a negative gain turns
/// feedback into positive feedback: never what a caller means).
fn non_negative(name: &'static str, x: f64) -> Result<f64> {
    if finite(name, x)? >= 0.0 {
        Ok(x)
    } else {
        Err(Error::InvalidParameter { name })
    }
}

/// `x`, finite, within [`MAX_SETTING`] and > 0.
fn positive(name: &'static str, x: f64) -> Result<f64> {
    if finite(name, x)? > 0.0 {
        Ok(x)
    } else {
        Err(Error::InvalidParameter { name })
    }
}

/// Set a scalar gain from one number (three are refused).
fn set_scalar(gain: &mut f64, name: &'static str, v: Option<PerAxis>) -> Result<()> {
    match v {
        None => Ok(()),
        Some(PerAxis::All(x)) => {
            *gain = non_negative(name, x)?;
            Ok(())
        }
        Some(PerAxis::Each(_)) => Err(Error::WrongValue {
            option: name,
            expected: "one number",
        }),
    }
}

/// Set a per-axis gain (z, α, β) from one number or three.
fn set_vector(gain: &mut Vector3<f64>, name: &'static str, v: Option<PerAxis>) -> Result<()> {
    if let Some(v) = v {
        let [a, b, c] = v.values();
        *gain = Vector3::new(
            non_negative(name, a)?,
            non_negative(name, b)?,
            non_negative(name, c)?,
        );
    }
    Ok(())
}
