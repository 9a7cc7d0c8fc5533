//! The names of the values a run is built from, each listed once: the
//! controllers ([`LawKind`], with their [`Family`]), the drives, models and
//! plants, and — for the firmware crate's types, which carry no names of
//! their own — trajectories, precisions, precompensations, stop targets,
//! contour directions and Jacobians, all through [`Named`]. The settings
//! ([`crate::settings`]) read and write values by these names.
//!
//! Every name a user types maps to one value and back:
//!
//! ```
//! use rps3_sim::names::{LawKind, Named};
//! for law in LawKind::ALL {
//!     assert_eq!(LawKind::from_name(law.name()), Some(law));
//! }
//! assert_eq!(LawKind::from_name("ccpm"), Some(LawKind::Ccpm));
//! assert_eq!(LawKind::from_name("cpm"), None);
//! ```

use core::fmt;
use core::marker::PhantomData;
use core::str::FromStr;
use rps3_core::control::{
    ContourDirection, ForceLaw, ForceStopTarget, PositionLaw, Precompensation,
};
use rps3_core::error::{Error, Result};
use rps3_core::kinematics::exact::{AnyModel, ExactModel};
use rps3_core::kinematics::{JacobianForm, ThesisModel};
use rps3_core::scalar::Precision;
use rps3_core::trajectory::ThesisTrajectory;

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
    /// The thesis's CCPM as written ([`rps3_core::control::PositionConfig::as_thesis_ccpm`]).
    CcpmThesis,
    /// Computed torque (3.45).
    Fc,
    /// Computed torque + CCS (Fig. 3.23).
    FcCcs,
    /// Computed torque + CCPM (Fig. 3.24), this project's version.
    FcCcpm,
    /// Computed torque + CCS as the thesis's Table 3.8/3.10 numbers read:
    /// no reference-rate feed-forward ([`rps3_core::control::ForceConfig::reference_feedforward`]).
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

impl Family {
    /// "position", "force" or "hybrid".
    pub const fn name(self) -> &'static str {
        match self {
            Family::Position => "position",
            Family::Force => "force",
            Family::Hybrid => "hybrid",
        }
    }
}

impl LawKind {
    /// All twelve, in the order of the Python API's `CONTROLLERS`.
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
        <Self as Named>::from_name(s).ok_or(Error::UnknownName { kind: "controller" })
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
        <Self as Named>::from_name(s).ok_or(Error::UnknownName { kind: "drive" })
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
        <Self as Named>::from_name(s).ok_or(Error::UnknownName { kind: "model" })
    }
}

/// A value with a name in the settings: its names, listed once.
pub trait Named: Sized + Copy + PartialEq + 'static {
    /// What the names name ("controller", "plant", …).
    const KIND: &'static str;
    /// Every value, in the order the names are listed.
    const ALL: &'static [Self];
    /// Its name.
    fn name(self) -> &'static str;
    /// The value of `name`, if it is one.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.name() == name)
    }
}

impl Named for LawKind {
    const KIND: &'static str = "controller";
    const ALL: &'static [Self] = &LawKind::ALL;
    fn name(self) -> &'static str {
        LawKind::name(self)
    }
}

impl Named for DriveKind {
    const KIND: &'static str = "drive";
    const ALL: &'static [Self] = &[DriveKind::Ideal, DriveKind::Motor];
    fn name(self) -> &'static str {
        DriveKind::name(self)
    }
}

impl Named for ModelKind {
    const KIND: &'static str = "model";
    const ALL: &'static [Self] = &[ModelKind::Thesis, ModelKind::Exact];
    fn name(self) -> &'static str {
        ModelKind::name(self)
    }
}

impl Named for ThesisTrajectory {
    const KIND: &'static str = "trajectory";
    const ALL: &'static [Self] = &ThesisTrajectory::ALL;
    fn name(self) -> &'static str {
        match self {
            Self::WorkspaceSample => "workspace_sample",
            Self::Trajectory1 => "trajectory1",
            Self::Trajectory2 => "trajectory2",
            Self::Trajectory3 => "trajectory3",
            Self::Trajectory4 => "trajectory4",
            Self::FastCircle => "fast_circle",
            Self::Line => "line",
            Self::Spiral => "spiral",
            Self::Corner => "corner",
            Self::Validation => "validation",
        }
    }
}

impl Named for Precision {
    const KIND: &'static str = "precision";
    const ALL: &'static [Self] = &[Precision::F64, Precision::F32];
    fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

impl Named for Precompensation {
    const KIND: &'static str = "precompensation";
    const ALL: &'static [Self] = &[Precompensation::Pose, Precompensation::LegEuler];
    fn name(self) -> &'static str {
        match self {
            Precompensation::Pose => "pose",
            Precompensation::LegEuler => "leg_euler",
        }
    }
}

impl Named for ForceStopTarget {
    const KIND: &'static str = "stop target";
    const ALL: &'static [Self] = &[ForceStopTarget::Gravity, ForceStopTarget::Zero];
    fn name(self) -> &'static str {
        match self {
            ForceStopTarget::Gravity => "gravity",
            ForceStopTarget::Zero => "zero",
        }
    }
}

impl Named for ContourDirection {
    const KIND: &'static str = "contour direction";
    const ALL: &'static [Self] = &[
        ContourDirection::Thesis,
        ContourDirection::Reference,
        ContourDirection::Geometric,
    ];
    fn name(self) -> &'static str {
        match self {
            ContourDirection::Thesis => "thesis",
            ContourDirection::Reference => "reference",
            ContourDirection::Geometric => "geometric",
        }
    }
}

impl Named for JacobianForm {
    const KIND: &'static str = "jacobian";
    const ALL: &'static [Self] = &[JacobianForm::Exact, JacobianForm::Thesis];
    fn name(self) -> &'static str {
        match self {
            JacobianForm::Exact => "exact",
            JacobianForm::Thesis => "thesis",
        }
    }
}

/// The plant of a position law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlantKind {
    /// The identified ARX legs (3.26).
    Arx,
    /// The machine's identified drive chain (the thesis's rig): card pulse
    /// trains and position-mode drives.
    Rig,
    /// The machine's velocity-mode drives (its `[velocity_drive]`), fed the
    /// planned leg rate plus the law's correction.
    Velocity,
}

impl Named for PlantKind {
    const KIND: &'static str = "plant";
    const ALL: &'static [Self] = &[PlantKind::Arx, PlantKind::Rig, PlantKind::Velocity];
    fn name(self) -> &'static str {
        match self {
            PlantKind::Arx => "arx",
            PlantKind::Rig => "rig",
            PlantKind::Velocity => "velocity",
        }
    }
}

/// The names of `T`, for messages: "'a', 'b' or 'c'".
pub(crate) struct NameList<T>(pub(crate) PhantomData<T>);

impl<T: Named> fmt::Display for NameList<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = T::ALL.len();
        for (i, v) in T::ALL.iter().enumerate() {
            let sep = match (i, n - i) {
                (0, _) => "",
                (_, 1) => " or ",
                _ => ", ",
            };
            write!(f, "{sep}'{}'", v.name())?;
        }
        Ok(())
    }
}
