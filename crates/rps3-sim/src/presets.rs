//! The thesis's gain tables, converted to SI once.
//!
//! The thesis's PID and contour-PI gains act on errors in mm; here errors are
//! in m, so they are multiplied by [`PER_MM`] = 1000. The tables keep the
//! thesis's output unit, the drive's (control units of the identified legs,
//! pulses on the rig): a plant's drive converts them into the laws' own m
//! per m ([`position_config`], the scenario). Precompensation gains
//! map a contour error to a velocity (1/s, 1/s²) and carry over unchanged.
//! The PID tables of chapter 4 (4.4, 4.5) were tuned on the rig for the
//! uncoupled loop.
//!
//! The thesis's tables of gains, as the laws take them (per m: the printed per-mm gains × 1000):
//!
//! ```
//! use rps3_sim::presets::{PER_MM, TABLE_3_1_CCPM, TABLE_3_1_CCS};
//! assert_eq!(TABLE_3_1_CCPM.position.kp, 80.0 * PER_MM);
//! assert_eq!(TABLE_3_1_CCS.precompensation_p, 0.0); // CCS has no precompensation
//! assert!(TABLE_3_1_CCPM.precompensation_p > 0.0);
//! ```

use crate::actuator::metres_per_control_unit;
use crate::trajectory::ThesisTrajectory;
use rps3_core::control::{
    ContourGains, ForceGains, ForceLaw, HybridGains, PidGains, PositionConfig, PositionLaw,
    ServoConfig,
};

/// Conversion of a per-mm gain to per-m.
pub const PER_MM: f64 = 1000.0;
/// Default command limit, control units.
pub const MAX_COMMAND: f64 = 1000.0;
/// The thesis's control period, s (the PCI-8134 card's, §4.1).
pub const THESIS_PERIOD: f64 = 0.01;

/// A position-law configuration for the identified ARX legs with `gains` in
/// their control units per m (as this module's tables are), the thesis's
/// defaults: T = 0.01 s, command limit [`MAX_COMMAND`] control units. Both
/// convert once into the laws' own units (m of displacement) by the legs'
/// [`metres_per_control_unit`] (see [`PositionConfig::new`] for the rest).
pub fn position_config(law: PositionLaw, gains: ContourGains) -> PositionConfig {
    let s = metres_per_control_unit();
    PositionConfig::new(
        law,
        gains.with_output_scale(s),
        ServoConfig::new(THESIS_PERIOD, MAX_COMMAND * s),
    )
}

// No separate PID output limits: the controller's final clamp
// (`max_command`) is the only one, with back-calculation anti-windup.
const fn table(p: [f64; 3], c: [f64; 2], pre: [f64; 2]) -> ContourGains {
    ContourGains {
        position: PidGains::new(p[0] * PER_MM, p[1] * PER_MM, p[2] * PER_MM),
        contour: PidGains::new(c[0] * PER_MM, c[1] * PER_MM, 0.0),
        precompensation_p: pre[0],
        precompensation_i: pre[1],
    }
}

/// Table 3.1, trajectory 2, CCS: PID 80/60/0.5, contour PI 80/40.
pub const TABLE_3_1_CCS: ContourGains = table([80.0, 60.0, 0.5], [80.0, 40.0], [0.0, 0.0]);
/// Table 3.1, trajectory 2, CCPM: as CCS plus precompensation PI 25/15.
pub const TABLE_3_1_CCPM: ContourGains = table([80.0, 60.0, 0.5], [80.0, 40.0], [25.0, 15.0]);
/// Table 3.3, trajectory 4, CCS: PID 80/120/1.5, contour PI 80/90.
pub const TABLE_3_3_CCS: ContourGains = table([80.0, 120.0, 1.5], [80.0, 90.0], [0.0, 0.0]);
/// Table 3.3, trajectory 4, CCPM: precompensation PI 20/10.
pub const TABLE_3_3_CCPM: ContourGains = table([80.0, 120.0, 1.5], [80.0, 90.0], [20.0, 10.0]);
/// Table 3.5, sharp corner, CCS: PID 60/70/0.8, contour PI 70/85.
pub const TABLE_3_5_CCS: ContourGains = table([60.0, 70.0, 0.8], [70.0, 85.0], [0.0, 0.0]);
/// Table 3.5, sharp corner, CCPM: precompensation PI 20/13.
pub const TABLE_3_5_CCPM: ContourGains = table([60.0, 70.0, 0.8], [70.0, 85.0], [20.0, 13.0]);
/// Table 4.4, trajectory 2 on the rig, uncoupled PID 250/370/45.
pub const TABLE_4_4_PID: ContourGains = table([250.0, 370.0, 45.0], [0.0, 0.0], [0.0, 0.0]);
/// Table 4.5, straight line on the rig, uncoupled PID 300/400/5.
pub const TABLE_4_5_PID: ContourGains = table([300.0, 400.0, 5.0], [0.0, 0.0], [0.0, 0.0]);
/// Table 4.11, spiral on the rig, CCS: PID 60/30/0.8, contour PI 10/5.
pub const TABLE_4_11_CCS: ContourGains = table([60.0, 30.0, 0.8], [10.0, 5.0], [0.0, 0.0]);
/// Table 4.11, spiral on the rig, CCPM: PID 60/60/0.8, contour PI 10/5, precompensation 0.5/0.3.
pub const TABLE_4_11_CCPM: ContourGains = table([60.0, 60.0, 0.8], [10.0, 5.0], [0.5, 0.3]);

/// A gain table of the thesis (or this project's defaults where it printed none).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GainTable {
    /// Table 3.1, trajectory 2 (and every trajectory without a table of its own).
    T3_1,
    /// Table 3.3, trajectory 4.
    T3_3,
    /// Table 3.5, sharp corner.
    T3_5,
    /// Table 3.7, force control on trajectory 2 (and others).
    T3_7,
    /// Table 3.9, force control on trajectory 4.
    T3_9,
    /// Table 4.4, uncoupled PID on trajectory 2 on the rig.
    T4_4,
    /// Table 4.5, uncoupled PID on the straight line on the rig.
    T4_5,
    /// Table 4.11, the spiral on the rig.
    T4_11,
    /// Hybrid control: this project's defaults ([`hybrid_preset`]).
    Hybrid,
}

impl GainTable {
    /// The table's number as printed, e.g. "3.1".
    pub const fn name(self) -> &'static str {
        match self {
            Self::T3_1 => "3.1",
            Self::T3_3 => "3.3",
            Self::T3_5 => "3.5",
            Self::T3_7 => "3.7",
            Self::T3_9 => "3.9",
            Self::T4_4 => "4.4",
            Self::T4_5 => "4.5",
            Self::T4_11 => "4.11",
            Self::Hybrid => "none (project defaults)",
        }
    }
}

/// The position-law table the thesis used for a trajectory and law.
pub fn position_table(trajectory: ThesisTrajectory, law: PositionLaw) -> GainTable {
    use PositionLaw::*;
    use ThesisTrajectory::*;
    match (trajectory, law) {
        (Line, Uncoupled | OpenLoop) => GainTable::T4_5,
        (_, Uncoupled | OpenLoop) => GainTable::T4_4,
        (Trajectory4, _) => GainTable::T3_3,
        (Corner, _) => GainTable::T3_5,
        (Spiral, _) => GainTable::T4_11,
        _ => GainTable::T3_1,
    }
}

/// Name of a position-law preset table, e.g. "3.1".
pub fn table_name(trajectory: ThesisTrajectory, law: PositionLaw) -> &'static str {
    position_table(trajectory, law).name()
}

/// The thesis's gains for a trajectory and law: the table it used for that
/// trajectory, or Table 3.1 (the circle) for trajectories it gave no table.
pub fn position_preset(trajectory: ThesisTrajectory, law: PositionLaw) -> ContourGains {
    let ccpm = law == PositionLaw::Ccpm;
    match position_table(trajectory, law) {
        GainTable::T4_5 => TABLE_4_5_PID,
        GainTable::T4_4 => TABLE_4_4_PID,
        GainTable::T3_3 if ccpm => TABLE_3_3_CCPM,
        GainTable::T3_3 => TABLE_3_3_CCS,
        GainTable::T3_5 if ccpm => TABLE_3_5_CCPM,
        GainTable::T3_5 => TABLE_3_5_CCS,
        GainTable::T4_11 if ccpm => TABLE_4_11_CCPM,
        GainTable::T4_11 => TABLE_4_11_CCS,
        _ if ccpm => TABLE_3_1_CCPM,
        _ => TABLE_3_1_CCS,
    }
}

/// Hybrid gains: [`HybridGains::default`]; with CCS (Fig. 3.32) a
/// contour PI of 200 N·m/rad and 100 N·m/(rad·s) on α and β (this project's
/// choice; the thesis prints no hybrid table).
pub fn hybrid_preset(ccs: bool) -> HybridGains {
    let mut g = HybridGains::default();
    if ccs {
        g.contour_p = nalgebra::Vector3::new(0.0, 200.0, 200.0);
        g.contour_i = nalgebra::Vector3::new(0.0, 100.0, 100.0);
    }
    g
}

const fn force_gains(pd: [f64; 2], c: [f64; 2], pre: [f64; 2]) -> ForceGains {
    ForceGains {
        kp: pd[0],
        kv: pd[1],
        contour_p: c[0],
        contour_i: c[1],
        precompensation_p: pre[0],
        precompensation_i: pre[1],
    }
}

/// Table 3.7, trajectory 2, FC+CCS: PD 180/80, contour PI 60/40.
pub const TABLE_3_7_FC_CCS: ForceGains = force_gains([180.0, 80.0], [60.0, 40.0], [0.0, 0.0]);
/// Table 3.7, trajectory 2, FC+CCPM: precompensation PI 35/20.
pub const TABLE_3_7_FC_CCPM: ForceGains = force_gains([180.0, 80.0], [60.0, 40.0], [35.0, 20.0]);
/// Table 3.9, trajectory 4, FC+CCS: PD 260/90, contour PI 40/30.
pub const TABLE_3_9_FC_CCS: ForceGains = force_gains([260.0, 90.0], [40.0, 30.0], [0.0, 0.0]);
/// Table 3.9, trajectory 4, FC+CCPM: precompensation PI 4.2/0.08.
pub const TABLE_3_9_FC_CCPM: ForceGains = force_gains([260.0, 90.0], [40.0, 30.0], [4.2, 0.08]);

/// The thesis's force-control gains for a trajectory and law (Table 3.9 for
/// trajectory 4, Table 3.7 otherwise; plain FC uses the table's PD only).
pub fn force_preset(trajectory: ThesisTrajectory, law: ForceLaw) -> ForceGains {
    let (ccs, ccpm) = match force_table(trajectory) {
        GainTable::T3_9 => (TABLE_3_9_FC_CCS, TABLE_3_9_FC_CCPM),
        _ => (TABLE_3_7_FC_CCS, TABLE_3_7_FC_CCPM),
    };
    match law {
        ForceLaw::Fc => force_gains([ccs.kp, ccs.kv], [0.0, 0.0], [0.0, 0.0]),
        ForceLaw::FcCcs => ccs,
        ForceLaw::FcCcpm => ccpm,
    }
}

/// The force-control table used for a trajectory.
pub fn force_table(trajectory: ThesisTrajectory) -> GainTable {
    match trajectory {
        ThesisTrajectory::Trajectory4 => GainTable::T3_9,
        _ => GainTable::T3_7,
    }
}

/// Name of the force-control table used for a trajectory.
pub fn force_table_name(trajectory: ThesisTrajectory) -> &'static str {
    force_table(trajectory).name()
}
