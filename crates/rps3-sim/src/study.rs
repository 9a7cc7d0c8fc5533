//! The thesis's simulation study: which runs make each table, and the values
//! the thesis printed — the one place those numbers live (the Python report,
//! the Rust example and the benchmark report read them from here).
//!
//! Printed values are in the thesis's units: IAE in mm for z and legs, rad
//! for α, β (columns: tracking z, tracking α+β, contour z, contour α+β, legs,
//! leg contour; force tables stop after contour α+β; Tables 4.6–4.7 give the
//! three legs' IAE, mm). They are what the study compares with, never what a
//! test asserts about this library's output.
//!
//! Each of the thesis's tables by its key, with the trajectory its runs follow:
//!
//! ```
//! use rps3_sim::study::Table;
//! use rps3_sim::trajectory::ThesisTrajectory;
//! let t = Table::from_key("3.2").unwrap();
//! assert_eq!(t.trajectory(), ThesisTrajectory::Trajectory2);
//! assert!(Table::from_key("9.9").is_none());
//! ```

use crate::scenario::{DriveKind, LawKind, Scenario};
use crate::settings::{PerAxis, RunSettings};
use crate::trajectory::ThesisTrajectory;
use rps3_core::error::Result;
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::ThesisModel;
use rps3_core::Machine;

/// Options that make a run on the ARX legs "rig-like": 1 µm scale, 1 µm
/// noise (seed 4), one period of command delay, leg 2 twice as slow
/// (Table 4.1's leg 2 oscillates most). This project's first stand-in for the
/// rig, kept as sensor options; chapter 4's tables run the identified rig
/// model instead ([`RIG_PLANT`]).
pub const RIG: RunSettings = RunSettings {
    quantization: Some(1e-6),
    noise_std: Some(1e-6),
    seed: Some(4),
    delay: Some(1),
    leg_slowdown: Some(PerAxis::Each([1.0, 2.0, 1.0])),
    ..RunSettings::NONE
};

/// Chapter 4's runs: the machine's identified drive chain (`plant = "rig"`,
/// [`crate::sim::RigPlant`]: the card's targets in pulses, position-mode
/// drives) and the rig's 1 µm optical scale read every 10 ms.
pub const RIG_PLANT: RunSettings = RunSettings {
    plant: Some(crate::settings::PlantKind::Rig),
    quantization: Some(1e-6),
    read_period: Some(0.01),
    ..RunSettings::NONE
};

const MOTOR: RunSettings = RunSettings {
    drive: Some(DriveKind::Motor),
    ..RunSettings::NONE
};

const MISMATCH: RunSettings = RunSettings {
    payload_mass: Some(0.1),
    payload_inertia: Some(5e-4),
    leg_friction: Some(5.0),
    ..RunSettings::NONE
};

/// The columns of the thesis's position-law tables, in the order
/// [`Table::thesis_values`] gives them (force tables stop after the fourth;
/// Tables 4.6–4.7 give the three legs instead).
pub const COLUMNS: [&str; 6] = [
    "tracking_z",
    "tracking_ab",
    "contour_z",
    "contour_ab",
    "leg_position",
    "leg_contour",
];

/// A table of the thesis's study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Table {
    /// Table 3.2: trajectory 2, CCS vs CCPM.
    T3_2,
    /// Table 3.4: trajectory 4, CCS vs CCPM.
    T3_4,
    /// Table 3.6: sharp corner, CCS vs CCPM.
    T3_6,
    /// Table 3.8: trajectory 2, force control (motor drive).
    T3_8,
    /// Table 3.10: trajectory 4, force control (motor drive).
    T3_10,
    /// This project's companion of 3.8: ideal drive, plant heavier than the model.
    T3_8Ideal,
    /// Table 4.6: open loop vs PID, trajectory 2, on the rig model.
    T4_6,
    /// Table 4.7: open loop vs PID, straight line, on the rig model.
    T4_7,
    /// Table 4.8: trajectory 2, CCS vs CCPM, on the rig model.
    T4_8,
    /// Table 4.9: trajectory 4, CCS vs CCPM, on the rig model.
    T4_9,
    /// Table 4.10: sharp corner, CCS vs CCPM, on the rig model.
    T4_10,
    /// Table 4.12: spiral, CCS vs CCPM, on the rig model.
    T4_12,
    /// Table 4.13: validation (two laps), CCS vs CCPM, on the rig model.
    T4_13,
}

impl Table {
    /// Every table, in the report's order.
    pub const ALL: [Table; 13] = [
        Self::T3_2,
        Self::T3_4,
        Self::T3_6,
        Self::T3_8,
        Self::T3_10,
        Self::T3_8Ideal,
        Self::T4_6,
        Self::T4_7,
        Self::T4_8,
        Self::T4_9,
        Self::T4_10,
        Self::T4_12,
        Self::T4_13,
    ];

    /// Its key as the report prints it: "3.2", …, "3.8-ideal".
    pub const fn key(self) -> &'static str {
        match self {
            Self::T3_2 => "3.2",
            Self::T3_4 => "3.4",
            Self::T3_6 => "3.6",
            Self::T3_8 => "3.8",
            Self::T3_10 => "3.10",
            Self::T3_8Ideal => "3.8-ideal",
            Self::T4_6 => "4.6",
            Self::T4_7 => "4.7",
            Self::T4_8 => "4.8",
            Self::T4_9 => "4.9",
            Self::T4_10 => "4.10",
            Self::T4_12 => "4.12",
            Self::T4_13 => "4.13",
        }
    }

    /// The table with key `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.key() == key)
    }

    /// The trajectory its runs follow.
    pub const fn trajectory(self) -> ThesisTrajectory {
        use ThesisTrajectory::*;
        match self {
            Self::T3_2 | Self::T3_8 | Self::T3_8Ideal | Self::T4_6 | Self::T4_8 => Trajectory2,
            Self::T3_4 | Self::T3_10 | Self::T4_9 => Trajectory4,
            Self::T3_6 | Self::T4_10 => Corner,
            Self::T4_7 => Line,
            Self::T4_12 => Spiral,
            Self::T4_13 => Validation,
        }
    }

    /// The controllers it compares.
    pub const fn laws(self) -> &'static [LawKind] {
        use LawKind::*;
        match self {
            Self::T3_8 | Self::T3_10 => &[Fc, FcCcs, FcCcpm, FcCcsThesis, FcCcpmThesis],
            Self::T3_8Ideal => &[Fc, FcCcs, FcCcpm],
            Self::T4_6 | Self::T4_7 => &[OpenLoop, Pid],
            _ => &[Ccs, Ccpm, CcpmThesis],
        }
    }

    /// The settings its runs use besides the defaults (the trajectory and
    /// the law are [`Table::settings`]'s).
    pub const fn options(self) -> RunSettings {
        match self {
            Self::T3_2 | Self::T3_4 | Self::T3_6 => RunSettings::NONE,
            Self::T3_8 | Self::T3_10 => MOTOR,
            Self::T3_8Ideal => MISMATCH,
            _ => RIG_PLANT,
        }
    }

    /// Every setting of its run of `law`: trajectory, controller and options.
    pub const fn settings(self, law: LawKind) -> RunSettings {
        RunSettings {
            trajectory: Some(self.trajectory()),
            controller: Some(law),
            ..self.options()
        }
    }

    /// Whether the thesis's numbers come from the rig (chapter 4) rather than simulation.
    pub const fn measured_on_rig(self) -> bool {
        matches!(
            self,
            Self::T4_6
                | Self::T4_7
                | Self::T4_8
                | Self::T4_9
                | Self::T4_10
                | Self::T4_12
                | Self::T4_13
        )
    }

    /// The run of `law` for this table, on the thesis machine without a drive chain: chapter 4's tables,
    /// which run on the rig model, need [`Table::scenario_on`] with one.
    pub fn scenario(self, law: LawKind) -> Result<Scenario<ThesisTrajectory>> {
        self.scenario_on(law, Machine::thesis(), None)
    }

    /// The run of `law` for this table on `machine` with its identified drive
    /// chain `rig` (the shipped `machines/thesis.toml`'s `[rig]` for the
    /// thesis's rig): exactly the run the report makes.
    pub fn scenario_on(
        self,
        law: LawKind,
        machine: Machine,
        rig: Option<crate::actuator::RigParameters>,
    ) -> Result<Scenario<ThesisTrajectory>> {
        Scenario::from_settings(
            self.trajectory(),
            &self.settings(law),
            machine,
            AnyModel::Thesis(ThesisModel),
            rig,
        )
    }

    /// The values the thesis printed for `law` in this table (see the module
    /// docs for units and columns), if it printed any.
    pub const fn thesis_values(self, law: LawKind) -> Option<&'static [f64]> {
        use LawKind::*;
        Some(match (self, law) {
            (Self::T3_2, Ccs) => &[0.0013, 0.0096, 5.704e-6, 5.106e-4, 1.4697, 0.0772],
            (Self::T3_2, Ccpm) => &[0.0013, 0.0073, 5.7944e-6, 2.8084e-4, 1.4863, 0.0426],
            (Self::T3_4, Ccs) => &[0.0629, 0.0025, 1.248e-5, 4.657e-4, 0.43, 0.0772],
            (Self::T3_4, Ccpm) => &[0.0635, 0.0021, 1.1811e-5, 1.956e-4, 0.4524, 0.0304],
            (Self::T3_6, Ccs) => &[8.4988e-4, 0.0036, 1.2359e-6, 2.3021e-4, 0.4892, 0.0351],
            (Self::T3_6, Ccpm) => &[8.4417e-4, 0.0035, 1.1986e-6, 1.0773e-4, 0.5019, 0.0175],
            (Self::T3_8, FcCcs) => &[0.5317, 0.0865, 0.0102, 0.0152],
            (Self::T3_8, FcCcpm) => &[0.5137, 0.0934, 0.0184, 0.0054],
            (Self::T3_10, FcCcs) => &[0.4843, 0.0217, 6.6913e-4, 0.0024],
            (Self::T3_10, FcCcpm) => &[0.4825, 0.0277, 6.6263e-4, 0.0014],
            (Self::T4_6, OpenLoop) => &[1.1717, 1.1901, 1.1733],
            (Self::T4_6, Pid) => &[0.6311, 0.686, 0.6704],
            (Self::T4_7, OpenLoop) => &[0.343, 0.4, 0.34],
            (Self::T4_7, Pid) => &[0.142, 0.152, 0.142],
            (Self::T4_8, Ccs) => &[0.037326, 0.020889, 2.7e-8, 0.0026498, 3.2247, 6.2458],
            (Self::T4_8, Ccpm) => &[0.033585, 0.013257, 3e-8, 0.0017019, 2.0485, 2.2471],
            (Self::T4_9, Ccs) => &[0.1905, 0.0071266, 1.2e-9, 0.0012953, 1.2721, 1.928],
            (Self::T4_9, Ccpm) => &[0.18945, 0.0049557, 1.1e-9, 0.0010713, 0.94861, 1.285],
            (Self::T4_10, Ccs) => &[0.011934, 0.0082209, 4.33e-10, 0.0010897, 1.1415, 2.4547],
            (Self::T4_10, Ccpm) => &[0.013032, 0.0051493, 2.3e-10, 0.0005801, 0.7006, 0.63756],
            (Self::T4_12, Ccs) => &[0.17659, 0.022514, 3.33e-10, 0.0053944, 3.5047, 3.8985],
            (Self::T4_12, Ccpm) => &[0.094731, 0.02124, 2.6e-10, 0.0036894, 3.2998, 3.1963],
            (Self::T4_13, Ccs) => &[0.038978, 0.021193, 1.3e-6, 0.0025128, 3.2696, 6.9528],
            (Self::T4_13, Ccpm) => &[0.033402, 0.023059, 2.78e-7, 0.0014145, 3.5559, 2.8153],
            _ => return None,
        })
    }
}

/// Table 4.1: each leg's measured open-loop step response on the rig, legs
/// 1, 2, 3: (maximum overshoot %, delay time s, rise time s, settling time s).
pub const TABLE_4_1: [[f64; 4]; 3] = [
    [0.0035, 0.1, 0.2, 0.1],
    [0.0286, 0.08, 0.16, 5.5],
    [0.0028, 0.25, 0.5, 4.2],
];

/// Table 4.2: open-loop leg IAE on the rig, mm, legs 1–3: trajectory 2, and
/// the fast circle (`FastCircle`, α̇ = β̇ = 0.54 rad/s peak, 3 s).
pub const TABLE_4_2: [(ThesisTrajectory, [f64; 3]); 2] = [
    (ThesisTrajectory::Trajectory2, [1.1717, 1.1901, 1.1733]),
    (ThesisTrajectory::FastCircle, [2.6845, 2.7548, 2.6904]),
];

/// Table 4.3: open-loop workspace IAE on the rig of the same runs: tracking
/// z (mm), tracking α+β (rad).
pub const TABLE_4_3: [(ThesisTrajectory, [f64; 2]); 2] = [
    (ThesisTrajectory::Trajectory2, [0.029485, 0.022876]),
    (ThesisTrajectory::FastCircle, [0.061032, 0.052411]),
];

/// Table 2.2: the thesis's MATLAB inverse-dynamics times, s, per
/// trajectory: (trajectory, Newton-Euler, virtual work).
pub const TABLE_2_2: [(ThesisTrajectory, f64, f64); 4] = [
    (ThesisTrajectory::Trajectory1, 0.9690, 0.5620),
    (ThesisTrajectory::Trajectory2, 1.1250, 0.5940),
    (ThesisTrajectory::Trajectory3, 1.3600, 0.7500),
    (ThesisTrajectory::Trajectory4, 1.0160, 0.5620),
];
