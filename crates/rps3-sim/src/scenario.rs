//! One typed description of a closed-loop run: [`Scenario`].
//!
//! A scenario owns everything a run needs — machine, the controller's and the
//! truth's kinematic models, trajectory, law and gains, plant, sensor,
//! actuation, the one control period `dt`, contact, safe stop — and runs
//! itself into any [`Sink`] with [`Scenario::run`]. It is the composition root
//! for Rust users, for the Python binding (which only converts keyword
//! arguments with [`Scenario::set_option`] and [`Scenario::set_gain`]) and for
//! the study ([`crate::study`]).
//!
//! Names parse in one place ([`LawKind`], [`DriveKind`], [`ModelKind`],
//! [`ThesisTrajectory`] via `FromStr`); validation happens once, here, with
//! the crate's typed errors. Options that do not apply to the chosen law or
//! plant are refused ([`Error::NotApplicable`]), never ignored.
//!
//! ```
//! use rps3_sim::scenario::{LawKind, Scenario};
//! use rps3_sim::sim::IaeAccumulator;
//! use rps3_sim::trajectory::ThesisTrajectory;
//!
//! let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
//! s.set_option("quantization", 1e-6.into())?;
//! let mut iae = IaeAccumulator::new();
//! let summary = s.run(&mut iae)?;
//! assert!(summary.fault.is_none());
//! assert!(iae.summary().iae.contour_ab < 1e-4);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use crate::actuator::{
    metres_per_control_unit, LegTransferFunction, MotorScrewParams, RigParameters,
};
use crate::presets;
use crate::sim::{
    ArxPlant, CardFeed, CardFeedOptions, InPrecision, RigPlant, RigidBodyPlant, RigidPlantOptions,
    RunSummary, Sensor, SimulationOptions, Simulator, Sink,
};
use crate::trajectory::{ThesisTrajectory, Trajectory};
use core::str::FromStr;
use nalgebra::{Matrix3, Vector3};
use rps3_core::control::{
    ComputedTorqueController, ContourDirection, ContourGains, ContourOptions, Controller,
    ForceConfig, ForceGains, ForceLaw, ForceProfile, HybridConfig, HybridController, HybridGains,
    PositionConfig, PositionController, PositionLaw, Precompensation, SafeStop, ServoConfig,
};
use rps3_core::dynamics::ContactSurface;
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::exact::{AnyModel, ExactModel};
use rps3_core::kinematics::{
    pose_z_axis, ForwardOptions, JacobianForm, KinematicModel, ThesisModel,
};
use rps3_core::machine::Machine;
use rps3_core::scalar::Precision;

/// Shortest control period a scenario accepts, s.
pub const MIN_DT: f64 = 1e-4;
/// Longest control period a scenario accepts, s.
pub const MAX_DT: f64 = 0.1;

/// Every controller, by the name the Python API uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LawKind {
    /// Open loop on the ARX legs.
    OpenLoop,
    /// Uncoupled PID (Fig. 4.16).
    Pid,
    /// Cross-coupled control (Fig. 3.3).
    Ccs,
    /// Cross-coupled precompensation (Fig. 3.4), this project's version.
    Ccpm,
    /// The thesis's CCPM as written ([`PositionConfig::as_thesis_ccpm`]).
    CcpmThesis,
    /// Computed torque (3.45).
    Fc,
    /// Computed torque + CCS (Fig. 3.23).
    FcCcs,
    /// Computed torque + CCPM (Fig. 3.24), this project's version.
    FcCcpm,
    /// Computed torque + CCS as the thesis's Table 3.8/3.10 numbers read:
    /// no reference-rate feed-forward ([`ForceConfig::reference_feedforward`]).
    FcCcsThesis,
    /// Computed torque + CCPM as the thesis's numbers read: no reference-rate
    /// feed-forward and no normal projection.
    FcCcpmThesis,
    /// Hybrid position/force control (3.50)–(3.58).
    Hybrid,
    /// Hybrid control + CCS (Fig. 3.32).
    HybridCcs,
}

/// The three families of laws, each with its plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Family {
    /// Position laws on the ARX legs.
    Position,
    /// Computed-torque laws on the rigid-body plant.
    Force,
    /// Hybrid laws on the rigid-body plant with a contact.
    Hybrid,
}

impl LawKind {
    /// All nine, in the order of the Python API's `CONTROLLERS`.
    pub const ALL: [LawKind; 12] = [
        Self::OpenLoop,
        Self::Pid,
        Self::Ccs,
        Self::Ccpm,
        Self::CcpmThesis,
        Self::Fc,
        Self::FcCcs,
        Self::FcCcpm,
        Self::FcCcsThesis,
        Self::FcCcpmThesis,
        Self::Hybrid,
        Self::HybridCcs,
    ];

    /// Its name: "open_loop", "pid", "ccs", "ccpm", "fc", "fc_ccs", "fc_ccpm", "hybrid", "hybrid_ccs".
    pub const fn name(self) -> &'static str {
        match self {
            Self::OpenLoop => "open_loop",
            Self::Pid => "pid",
            Self::Ccs => "ccs",
            Self::Ccpm => "ccpm",
            Self::CcpmThesis => "ccpm_thesis",
            Self::Fc => "fc",
            Self::FcCcs => "fc_ccs",
            Self::FcCcpm => "fc_ccpm",
            Self::FcCcsThesis => "fc_ccs_thesis",
            Self::FcCcpmThesis => "fc_ccpm_thesis",
            Self::Hybrid => "hybrid",
            Self::HybridCcs => "hybrid_ccs",
        }
    }

    /// Its family (and so its plant).
    pub const fn family(self) -> Family {
        match self {
            Self::OpenLoop | Self::Pid | Self::Ccs | Self::Ccpm | Self::CcpmThesis => {
                Family::Position
            }
            Self::Fc | Self::FcCcs | Self::FcCcpm | Self::FcCcsThesis | Self::FcCcpmThesis => {
                Family::Force
            }
            Self::Hybrid | Self::HybridCcs => Family::Hybrid,
        }
    }

    /// The position law, for position laws.
    pub const fn position_law(self) -> Option<PositionLaw> {
        match self {
            Self::OpenLoop => Some(PositionLaw::OpenLoop),
            Self::Pid => Some(PositionLaw::Uncoupled),
            Self::Ccs => Some(PositionLaw::Ccs),
            Self::Ccpm | Self::CcpmThesis => Some(PositionLaw::Ccpm),
            _ => None,
        }
    }

    /// The force law, for computed-torque laws.
    pub const fn force_law(self) -> Option<ForceLaw> {
        match self {
            Self::Fc => Some(ForceLaw::Fc),
            Self::FcCcs | Self::FcCcsThesis => Some(ForceLaw::FcCcs),
            Self::FcCcpm | Self::FcCcpmThesis => Some(ForceLaw::FcCcpm),
            _ => None,
        }
    }
}

impl FromStr for LawKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or(Error::UnknownName { kind: "controller" })
    }
}

/// The drive between force command and leg force (rigid-body plant).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DriveKind {
    /// Leg force = command.
    Ideal,
    /// Motor and ball screw (3.27)–(3.43), thesis constants.
    Motor,
}

impl DriveKind {
    /// "ideal" or "motor".
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Motor => "motor",
        }
    }
}

impl FromStr for DriveKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "ideal" => Ok(Self::Ideal),
            "motor" => Ok(Self::Motor),
            _ => Err(Error::UnknownName { kind: "drive" }),
        }
    }
}

/// A kinematic model by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModelKind {
    /// The thesis's model.
    Thesis,
    /// The exact 3-RPS model.
    Exact,
}

impl ModelKind {
    /// "thesis" or "exact".
    pub const fn name(self) -> &'static str {
        match self {
            Self::Thesis => "thesis",
            Self::Exact => "exact",
        }
    }

    /// The model with default settings.
    pub fn model(self) -> AnyModel {
        match self {
            Self::Thesis => AnyModel::Thesis(ThesisModel),
            Self::Exact => AnyModel::Exact(ExactModel::default()),
        }
    }

    /// The kind of a model.
    pub fn of(model: &AnyModel) -> Self {
        match model {
            AnyModel::Thesis(_) => Self::Thesis,
            AnyModel::Exact(_) => Self::Exact,
        }
    }
}

impl FromStr for ModelKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "thesis" => Ok(Self::Thesis),
            "exact" => Ok(Self::Exact),
            _ => Err(Error::UnknownName { kind: "model" }),
        }
    }
}

/// A value given to [`Scenario::set_option`] or [`Scenario::set_gain`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OptionValue<'a> {
    /// A real number.
    Number(f64),
    /// An integer (counts, seeds).
    Integer(i64),
    /// A name.
    Text(&'a str),
    /// One or three numbers.
    Numbers(&'a [f64]),
    /// A switch.
    Flag(bool),
}

impl From<f64> for OptionValue<'_> {
    fn from(x: f64) -> Self {
        Self::Number(x)
    }
}

impl From<i64> for OptionValue<'_> {
    fn from(x: i64) -> Self {
        Self::Integer(x)
    }
}

impl<'a> From<&'a str> for OptionValue<'a> {
    fn from(x: &'a str) -> Self {
        Self::Text(x)
    }
}

impl<'a> From<&'a [f64]> for OptionValue<'a> {
    fn from(x: &'a [f64]) -> Self {
        Self::Numbers(x)
    }
}

impl OptionValue<'_> {
    fn number(&self, option: &'static str) -> Result<f64> {
        let x = match *self {
            Self::Number(x) => x,
            Self::Integer(i) => i as f64,
            Self::Numbers(&[x]) => x,
            _ => {
                return Err(Error::WrongValue {
                    option,
                    expected: "a number",
                })
            }
        };
        rps3_core::bounds::within(&[x], MAX_SETTING, option)?;
        Ok(x)
    }

    /// A gain: finite, non-negative, within [`MAX_SETTING`] (a negative gain
    /// turns feedback into positive feedback: never what a caller means).
    fn gain(&self, option: &'static str) -> Result<f64> {
        self.non_negative(option)
    }

    /// A gain vector: each component as [`OptionValue::gain`].
    fn gains3(&self, option: &'static str) -> Result<Vector3<f64>> {
        let v = self.vector(option)?;
        if v.iter().all(|x| *x >= 0.0) {
            Ok(v)
        } else {
            Err(Error::InvalidParameter { name: option })
        }
    }

    fn non_negative(&self, option: &'static str) -> Result<f64> {
        let x = self.number(option)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(Error::InvalidParameter { name: option })
        }
    }

    fn positive(&self, option: &'static str) -> Result<f64> {
        let x = self.number(option)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(Error::InvalidParameter { name: option })
        }
    }

    fn integer(&self, option: &'static str, min: i64, max: i64) -> Result<i64> {
        match *self {
            Self::Integer(i) if (min..=max).contains(&i) => Ok(i),
            Self::Integer(_) => Err(Error::InvalidParameter { name: option }),
            _ => Err(Error::WrongValue {
                option,
                expected: "an integer",
            }),
        }
    }

    fn flag(&self, option: &'static str) -> Result<bool> {
        match *self {
            Self::Flag(b) => Ok(b),
            _ => Err(Error::WrongValue {
                option,
                expected: "True or False",
            }),
        }
    }

    fn text(&self, option: &'static str) -> Result<&str> {
        match *self {
            Self::Text(t) => Ok(t),
            _ => Err(Error::WrongValue {
                option,
                expected: "a name",
            }),
        }
    }

    fn vector(&self, option: &'static str) -> Result<Vector3<f64>> {
        let v = match *self {
            Self::Number(x) => Vector3::repeat(x),
            Self::Integer(i) => Vector3::repeat(i as f64),
            Self::Numbers(&[x]) => Vector3::repeat(x),
            Self::Numbers(&[a, b, c]) => Vector3::new(a, b, c),
            _ => {
                return Err(Error::WrongValue {
                    option,
                    expected: "a number or 3 numbers",
                })
            }
        };
        rps3_core::bounds::within(v.iter(), MAX_SETTING, option)?;
        Ok(v)
    }
}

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
    /// The machine's drive chain as identified from measurements (the
    /// thesis's rig: card and position-mode drives), from its description's
    /// `[rig]` group ([`crate::machine_file`]); `None`: `plant="rig"` refuses.
    pub rig: Option<RigParameters>,
    /// The kinematic model the controller believes in.
    pub model: AnyModel,
    /// The model that turns the plant's true lengths into the true pose.
    pub truth: AnyModel,
    /// The reference.
    pub trajectory: T,
    /// Which law, with its gains.
    pub law_kind: LawKind,
    /// The law's configuration.
    pub law: LawSpec,
    /// Final command clamp, in the drive's unit: control units of the
    /// identified legs or the card's pulses for position laws, N otherwise.
    pub max_command: f64,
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
    /// Whether the `jacobian` option was given: it acts only with the
    /// leg-space precompensation, so [`Scenario::validate`] refuses it otherwise.
    pub jacobian_given: bool,
}

/// The command clamp with `plant="rig"`, pulses: commands are leg targets,
/// so the clamp is far beyond any stroke (1 m at 1 µm per pulse).
pub const RIG_MAX_COMMAND: f64 = 1e6;

/// Every option [`Scenario::set_option`] takes, with what it means.
pub const OPTIONS: [(&str, &str); 36] = [
    ("truth", "model for the true pose: 'thesis' or 'exact'"),
    ("quantization", "sensor resolution, m (e.g. 1e-6)"),
    ("noise_std", "sensor noise, m"),
    ("seed", "noise seed"),
    (
        "read_period",
        "sensor read period, s (integer multiple of dt)",
    ),
    ("delay", "command delay, whole periods"),
    (
        "update_period",
        "command update period, s (integer multiple of dt)",
    ),
    ("fk_tolerance", "estimator FK tolerance, m"),
    (
        "fk_max_iterations",
        "estimator FK iteration cap (servo default 8)",
    ),
    ("after_fault", "seconds to run the safe stop after a fault"),
    ("anti_windup", "back-calculation gain in [0, 1]"),
    (
        "contour_direction",
        "contour error: 'thesis' (3.3)–(3.13), 'reference' (V̄ from q̇_d) or 'geometric' (to the nearest path point)",
    ),
    (
        "leg_slowdown",
        "ARX legs: 1 or 3 time-scale factors (position laws)",
    ),
    (
        "plant",
        "position laws: 'arx' (the identified legs (3.26)) or 'rig' (the machine's [rig] drive chain: card pulse trains, position-mode drives; commands in pulses)",
    ),
    ("precompensation", "CCPM: 'pose' or 'leg_euler'"),
    (
        "projection",
        "CCPM, FC+CCPM: keep the precompensation normal to the path (True/False)",
    ),
    (
        "feedforward",
        "force laws: feed the reference leg rate and acceleration forward (True/False)",
    ),
    (
        "jacobian",
        "CCPM leg-space integration: 'exact' or 'thesis' (2.20)",
    ),
    (
        "tell_delay",
        "CCPM: tell it the command delay, so its precompensation slows to it (True/False)",
    ),
    (
        "feed_precompensation",
        "CCPM with plant='rig': feed the precompensated target to the card as well as acting through the PID (True/False; default False, the thesis's steps)",
    ),
    (
        "max_command",
        "command limit, control units (position laws)",
    ),
    ("drive", "rigid plant: 'ideal' or 'motor'"),
    ("payload_mass", "rigid plant: payload, kg"),
    ("payload_inertia", "rigid plant: payload inertia, kg·m²"),
    ("leg_friction", "rigid plant: viscous leg friction, N·s/m"),
    ("max_step", "rigid plant: largest integrator step, s"),
    ("max_force", "leg force limit, N (force and hybrid laws)"),
    ("stop_ramp", "safe stop: force ramp / withdraw time, s"),
    (
        "stop_target",
        "safe stop of force laws: 'gravity' or 'zero'",
    ),
    ("withdraw", "safe stop of hybrid laws: withdraw distance, m"),
    ("contact_stiffness", "hybrid: surface stiffness, N/m"),
    ("contact_force", "hybrid: desired force, N"),
    ("force_ramp", "hybrid: ramp time of the desired force, s"),
    ("contact_offset", "hybrid: surface above the start z, m"),
    ("model", "controller's kinematic model: 'thesis' or 'exact'"),
    (
        "precision",
        "controller arithmetic: 'f64' or 'f32' (the plant and the metrics stay f64)",
    ),
];

/// Gains each family takes by name (position gains per m).
pub const POSITION_GAINS: [&str; 8] = [
    "kp",
    "ki",
    "kd",
    "contour_kp",
    "contour_ki",
    "precomp_kp",
    "precomp_ki",
    "ff1",
];
/// Gains of the computed-torque laws.
pub const FORCE_GAINS: [&str; 6] = [
    "kp",
    "kv",
    "contour_kp",
    "contour_ki",
    "precomp_kp",
    "precomp_ki",
];
/// Gains of the hybrid laws (numbers or 3 numbers for z, α, β).
pub const HYBRID_GAINS: [&str; 7] = ["md", "kp", "kv", "kw", "ki", "contour_kp", "contour_ki"];

/// A gain value as [`Scenario::gains`] reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GainValue {
    /// A scalar gain.
    Scalar(f64),
    /// Per pose coordinate (z, α, β).
    Vector(Vector3<f64>),
}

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
        let (spec, plant, max_command, contact) = match law.family() {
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
                (spec, arx, presets::MAX_COMMAND, None)
            }
            Family::Force => {
                let fl = law.force_law().unwrap_or(ForceLaw::Fc);
                let spec = LawSpec::Force {
                    law: fl,
                    gains: presets::force_preset(table_trajectory, fl),
                    projection: law != LawKind::FcCcpmThesis,
                    feedforward: !matches!(law, LawKind::FcCcsThesis | LawKind::FcCcpmThesis),
                };
                (spec, rigid, rps3_core::control::force::MAX_FORCE, None)
            }
            Family::Hybrid => {
                let spec = LawSpec::Hybrid {
                    gains: presets::hybrid_preset(law == LawKind::HybridCcs),
                };
                let max = rps3_core::control::force::MAX_FORCE;
                (spec, rigid, max, Some(ContactSpec::default()))
            }
        };
        let thesis = AnyModel::Thesis(ThesisModel);
        Self {
            machine: Machine::thesis(),
            rig: None,
            model: thesis,
            truth: thesis,
            trajectory,
            law_kind: law,
            law: spec,
            max_command,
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
            jacobian_given: false,
        }
    }

    /// The same scenario with another trajectory.
    pub fn with_trajectory<U>(self, trajectory: U) -> Scenario<U> {
        Scenario {
            machine: self.machine,
            rig: self.rig,
            model: self.model,
            truth: self.truth,
            trajectory,
            law_kind: self.law_kind,
            law: self.law,
            max_command: self.max_command,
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
            jacobian_given: self.jacobian_given,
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

    /// Refuse `option` unless the law is CCPM.
    fn require_ccpm(&self, option: &'static str) -> Result<()> {
        match self.law {
            LawSpec::Position {
                law: PositionLaw::Ccpm,
                ..
            } => Ok(()),
            _ => Err(self.not_applicable(option)),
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
            PlantSpec::Arx { .. } | PlantSpec::Rig { .. } => Err(Error::NotApplicable {
                option,
                law: self.law_kind.name(),
            }),
        }
    }

    fn contact_mut(&mut self, option: &'static str) -> Result<&mut ContactSpec> {
        let law = self.law_kind.name();
        self.contact
            .as_mut()
            .ok_or(Error::NotApplicable { option, law })
    }

    /// Set the control period, s (in `[MIN_DT, MAX_DT]`). Set it before any
    /// option given in seconds of periods (`read_period`, `update_period`).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        if !(dt.is_finite() && (MIN_DT..=MAX_DT).contains(&dt)) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        self.dt = dt;
        Ok(())
    }

    /// Set one option by name (see [`OPTIONS`]). Errors: an unknown name, an
    /// option that does not apply to this law or plant, a value of the wrong
    /// kind or out of range.
    pub fn set_option(&mut self, key: &str, value: OptionValue<'_>) -> Result<()> {
        use Family::*;
        match key {
            "truth" => self.truth = value.text("truth")?.parse::<ModelKind>()?.model(),
            "model" => self.model = value.text("model")?.parse::<ModelKind>()?.model(),
            "precision" => self.precision = value.text("precision")?.parse::<Precision>()?,
            "quantization" => self.sensor.resolution = Some(value.positive("quantization")?),
            "noise_std" => self.sensor.noise_std = value.non_negative("noise_std")?,
            "seed" => self.sensor.seed = value.integer("seed", 0, i64::MAX)? as u64,
            "read_period" => {
                self.sensor.read_every =
                    self.periods("read_period", value.positive("read_period")?)?
            }
            "delay" => {
                let max = crate::sim::simulator::MAX_DELAY as i64;
                self.actuation.delay = value.integer("delay", 0, max)? as usize;
            }
            "update_period" => {
                self.actuation.update_every =
                    self.periods("update_period", value.positive("update_period")?)?
            }
            "fk_tolerance" => self.forward.tolerance = value.non_negative("fk_tolerance")?,
            "fk_max_iterations" => {
                self.forward.max_iterations = value.integer("fk_max_iterations", 1, 10_000)? as u32
            }
            "after_fault" => self.after_fault = value.non_negative("after_fault")?,
            "contour_direction" => {
                self.contour_direction = match value.text("contour_direction")? {
                    "thesis" => ContourDirection::Thesis,
                    "reference" => ContourDirection::Reference,
                    "geometric" => ContourDirection::Geometric,
                    _ => {
                        return Err(Error::UnknownName {
                            kind: "contour direction",
                        })
                    }
                }
            }
            "anti_windup" => {
                let k = value.non_negative("anti_windup")?;
                if k > 1.0 {
                    return Err(Error::InvalidParameter {
                        name: "anti_windup",
                    });
                }
                self.anti_windup = k;
            }
            "plant" => {
                self.only("plant", &[Position])?;
                match value.text("plant")? {
                    "arx" => {
                        self.plant = PlantSpec::Arx {
                            legs: [LegTransferFunction::thesis(); 3],
                        };
                        self.max_command = presets::MAX_COMMAND;
                    }
                    "rig" => {
                        let Some(params) = self.rig else {
                            return Err(Error::NotApplicable {
                                option:
                                    "plant='rig' (the machine's description has no [rig] group)",
                                law: self.law_kind.name(),
                            });
                        };
                        self.plant = PlantSpec::Rig { params };
                        // Commands are leg targets in pulses: no clamp short of the stroke.
                        self.max_command = RIG_MAX_COMMAND;
                    }
                    _ => {
                        return Err(Error::UnknownName {
                            kind: "plant ('arx' or 'rig')",
                        })
                    }
                }
            }
            "leg_slowdown" => {
                self.only("leg_slowdown", &[Position])?;
                if matches!(self.plant, PlantSpec::Rig { .. }) {
                    return Err(Error::NotApplicable {
                        option: "leg_slowdown (ARX legs only, not plant='rig')",
                        law: self.law_kind.name(),
                    });
                }
                let f = value.vector("leg_slowdown")?;
                if !f.iter().all(|x| *x > 0.0) {
                    return Err(Error::InvalidParameter {
                        name: "leg_slowdown",
                    });
                }
                let tf = LegTransferFunction::thesis();
                self.plant = PlantSpec::Arx {
                    legs: [tf.slowed(f[0]), tf.slowed(f[1]), tf.slowed(f[2])],
                };
            }
            "precompensation" => {
                let p = value.text("precompensation")?.parse::<Precompensation>()?;
                let refused = self.not_applicable("precompensation");
                let LawSpec::Position {
                    law: PositionLaw::Ccpm,
                    precompensation,
                    ..
                } = &mut self.law
                else {
                    return Err(refused);
                };
                *precompensation = p;
            }
            "tell_delay" => {
                self.require_ccpm("tell_delay")?;
                self.tell_delay = value.flag("tell_delay")?;
            }
            "feed_precompensation" => {
                self.require_ccpm("feed_precompensation")?;
                self.feed_precompensation = value.flag("feed_precompensation")?;
            }
            "projection" => {
                let refused = self.not_applicable("projection");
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
                    } => *projection = value.flag("projection")?,
                    _ => return Err(refused),
                }
            }
            "jacobian" => {
                let refused = self.not_applicable("jacobian");
                let LawSpec::Position {
                    law: PositionLaw::Ccpm,
                    jacobian,
                    ..
                } = &mut self.law
                else {
                    return Err(refused);
                };
                self.jacobian_given = true;
                *jacobian = match value.text("jacobian")? {
                    "exact" => JacobianForm::Exact,
                    "thesis" => JacobianForm::Thesis,
                    _ => return Err(Error::UnknownName { kind: "jacobian" }),
                };
            }
            "feedforward" => {
                let refused = self.not_applicable("feedforward");
                let LawSpec::Force { feedforward, .. } = &mut self.law else {
                    return Err(refused);
                };
                *feedforward = value.flag("feedforward")?;
            }
            "max_command" => {
                self.only("max_command", &[Position])?;
                self.max_command = value.positive("max_command")?;
            }
            "max_force" => {
                self.only("max_force", &[Force, Hybrid])?;
                self.max_command = value.positive("max_force")?;
            }
            "drive" => {
                let d = value.text("drive")?.parse::<DriveKind>()?;
                if let PlantSpec::Rigid { drive, .. } = self.rigid_mut("drive")? {
                    *drive = d;
                }
            }
            "payload_mass" => {
                let x = value.non_negative("payload_mass")?;
                if let PlantSpec::Rigid { payload_mass, .. } = self.rigid_mut("payload_mass")? {
                    *payload_mass = x;
                }
            }
            "payload_inertia" => {
                let x = value.non_negative("payload_inertia")?;
                if let PlantSpec::Rigid {
                    payload_inertia, ..
                } = self.rigid_mut("payload_inertia")?
                {
                    *payload_inertia = x;
                }
            }
            "leg_friction" => {
                let x = value.non_negative("leg_friction")?;
                if let PlantSpec::Rigid { leg_friction, .. } = self.rigid_mut("leg_friction")? {
                    *leg_friction = x;
                }
            }
            "max_step" => {
                let x = value.positive("max_step")?;
                if let PlantSpec::Rigid { max_step, .. } = self.rigid_mut("max_step")? {
                    *max_step = Some(x);
                }
            }
            "stop_ramp" => {
                self.only("stop_ramp", &[Force, Hybrid])?;
                self.safe_stop.ramp_time = value.non_negative("stop_ramp")?;
            }
            "stop_target" => {
                self.only("stop_target", &[Force, Hybrid])?;
                self.safe_stop.force_target = value.text("stop_target")?.parse()?;
            }
            "withdraw" => {
                self.only("withdraw", &[Hybrid])?;
                self.safe_stop.withdraw_distance = value.non_negative("withdraw")?;
            }
            "contact_stiffness" => {
                let x = value.positive("contact_stiffness")?;
                self.contact_mut("contact_stiffness")?.stiffness = x;
            }
            "contact_force" => {
                let x = value.number("contact_force")?;
                self.contact_mut("contact_force")?.force = x;
            }
            "force_ramp" => {
                let x = value.non_negative("force_ramp")?;
                self.contact_mut("force_ramp")?.ramp = x;
            }
            "contact_offset" => {
                let x = value.number("contact_offset")?;
                self.contact_mut("contact_offset")?.offset = x;
            }
            _ => return Err(Error::UnknownOption),
        }
        Ok(())
    }

    /// Set one gain by name ([`POSITION_GAINS`], [`FORCE_GAINS`],
    /// [`HYBRID_GAINS`] for the law's family).
    pub fn set_gain(&mut self, key: &str, value: OptionValue<'_>) -> Result<()> {
        let law = self.law_kind.name();
        let inapplicable = |option: &'static str| Error::NotApplicable { option, law };
        match &mut self.law {
            LawSpec::Position { gains, .. } => {
                let name = POSITION_GAINS
                    .into_iter()
                    .find(|n| *n == key)
                    .ok_or(Error::UnknownOption)?;
                let x = value.gain(name)?;
                match name {
                    "kp" => gains.position.kp = x,
                    "ki" => gains.position.ki = x,
                    "kd" => gains.position.kd = x,
                    "ff1" => gains.position.ff1 = x,
                    "contour_kp" => gains.contour.kp = x,
                    "contour_ki" => gains.contour.ki = x,
                    "precomp_kp" => gains.precompensation_p = x,
                    "precomp_ki" => gains.precompensation_i = x,
                    _ => return Err(inapplicable(name)),
                }
            }
            LawSpec::Force { gains, .. } => {
                let name = FORCE_GAINS
                    .into_iter()
                    .find(|n| *n == key)
                    .ok_or(Error::UnknownOption)?;
                let x = value.gain(name)?;
                match name {
                    "kp" => gains.kp = x,
                    "kv" => gains.kv = x,
                    "contour_kp" => gains.contour_p = x,
                    "contour_ki" => gains.contour_i = x,
                    "precomp_kp" => gains.precompensation_p = x,
                    "precomp_ki" => gains.precompensation_i = x,
                    _ => return Err(inapplicable(name)),
                }
            }
            LawSpec::Hybrid { gains } => {
                let name = HYBRID_GAINS
                    .into_iter()
                    .find(|n| *n == key)
                    .ok_or(Error::UnknownOption)?;
                match name {
                    "md" => {
                        gains.md = value.gains3(name)?;
                        if gains.md.iter().any(|m| *m == 0.0) {
                            return Err(Error::InvalidParameter { name });
                        }
                    }
                    "kp" => gains.kp = value.gains3(name)?,
                    "kv" => gains.kv = value.gains3(name)?,
                    "kw" => gains.kw = value.gain(name)?,
                    "ki" => gains.ki = value.gain(name)?,
                    "contour_kp" => gains.contour_p = value.gains3(name)?,
                    "contour_ki" => gains.contour_i = value.gains3(name)?,
                    _ => return Err(inapplicable(name)),
                }
            }
        }
        Ok(())
    }

    /// Every gain of the law by name, in the units the scenario uses.
    pub fn gains(&self, mut f: impl FnMut(&'static str, GainValue)) {
        use GainValue::{Scalar, Vector};
        match &self.law {
            LawSpec::Position { gains: g, .. } => {
                let values = [
                    g.position.kp,
                    g.position.ki,
                    g.position.kd,
                    g.contour.kp,
                    g.contour.ki,
                    g.precompensation_p,
                    g.precompensation_i,
                    g.position.ff1,
                ];
                POSITION_GAINS
                    .into_iter()
                    .zip(values)
                    .for_each(|(n, v)| f(n, Scalar(v)));
            }
            LawSpec::Force { gains: g, .. } => {
                let values = [
                    g.kp,
                    g.kv,
                    g.contour_p,
                    g.contour_i,
                    g.precompensation_p,
                    g.precompensation_i,
                ];
                FORCE_GAINS
                    .into_iter()
                    .zip(values)
                    .for_each(|(n, v)| f(n, Scalar(v)));
            }
            LawSpec::Hybrid { gains: g } => {
                f("md", Vector(g.md));
                f("kp", Vector(g.kp));
                f("kv", Vector(g.kv));
                f("kw", Scalar(g.kw));
                f("ki", Scalar(g.ki));
                f("contour_kp", Vector(g.contour_p));
                f("contour_ki", Vector(g.contour_i));
            }
        }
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
            path_metrics: true,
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
            (Family::Position, PlantSpec::Arx { .. } | PlantSpec::Rig { .. }) => {}
            (Family::Force | Family::Hybrid, PlantSpec::Rigid { .. }) => {}
            _ => {
                return Err(Error::NotApplicable {
                    option: "plant",
                    law: self.law_kind.name(),
                })
            }
        }
        if let LawSpec::Position {
            precompensation: Precompensation::Pose,
            ..
        } = self.law
        {
            if self.jacobian_given {
                return Err(Error::NotApplicable {
                    option: "jacobian (it acts only with precompensation='leg_euler')",
                    law: self.law_kind.name(),
                });
            }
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
                    _ => metres_per_control_unit(),
                };
                let servo = ServoConfig::new(self.dt, self.max_command * s);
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
                        self.run_on_card(cfg, card, plant, options, sink)
                    }
                    PlantSpec::Arx { legs } => {
                        self.run_position(cfg, ArxPlant::new(legs, self.dt)?, options, sink)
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
                cfg.max_force = self.max_command;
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
                cfg.max_force = self.max_command;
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
        in_precision!(
            self,
            PositionController::new,
            self.model,
            cfg,
            plant,
            options,
            sink
        )
    }

    /// A position law on the rig's card, fed the planned points
    /// ([`CardFeed`], in f64 as the PC did, around the law in its precision).
    fn run_on_card<S: Sink + ?Sized>(
        &self,
        cfg: PositionConfig,
        card: CardFeedOptions,
        plant: RigPlant,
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
            |c| CardFeed::new(c, card, self.dt)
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
        Ok(sim.run(sink))
    }

    /// Whether the plant reports actuator forces (the rigid-body plant does).
    pub fn has_forces(&self) -> bool {
        matches!(self.plant, PlantSpec::Rigid { .. })
    }
}
