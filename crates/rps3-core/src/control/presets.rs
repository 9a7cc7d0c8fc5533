//! The thesis's gain tables, converted to SI once.
//!
//! The thesis's PID and contour-PI gains act on errors in mm; here errors are
//! in m, so they are multiplied by [`PER_MM`] = 1000. Precompensation gains
//! map a contour error to a velocity (1/s, 1/s²) and carry over unchanged.
//! The PID tables of chapter 4 (4.4, 4.5) were tuned on the rig for the
//! uncoupled loop.

use super::force::{ForceGains, ForceLaw};
use super::pid::PidGains;
use super::position::ContourGains;
use crate::trajectory::ThesisTrajectory;

/// Conversion of a per-mm gain to per-m.
pub const PER_MM: f64 = 1000.0;
/// Default command limit, control units.
pub const MAX_COMMAND: f64 = 1000.0;

const fn table(p: [f64; 3], c: [f64; 2], pre: [f64; 2]) -> ContourGains {
    ContourGains {
        position: PidGains::new(p[0] * PER_MM, p[1] * PER_MM, p[2] * PER_MM)
            .with_max_output(MAX_COMMAND),
        contour: PidGains::new(c[0] * PER_MM, c[1] * PER_MM, 0.0).with_max_output(MAX_COMMAND),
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

/// Name of a position-law preset table, e.g. "3.1".
pub fn table_name(trajectory: ThesisTrajectory, law: super::PositionLaw) -> &'static str {
    use super::PositionLaw::*;
    use ThesisTrajectory::*;
    match (trajectory, law) {
        (Line, Uncoupled | OpenLoop) => "4.5",
        (_, Uncoupled | OpenLoop) => "4.4",
        (Trajectory4, _) => "3.3",
        (Corner, _) => "3.5",
        (Spiral, _) => "4.11",
        _ => "3.1",
    }
}

/// The thesis's gains for a trajectory and law: the table it used for that
/// trajectory, or Table 3.1 (the circle) for trajectories it gave no table.
pub fn position_preset(trajectory: ThesisTrajectory, law: super::PositionLaw) -> ContourGains {
    use super::PositionLaw::*;
    match (table_name(trajectory, law), law) {
        ("4.5", _) => TABLE_4_5_PID,
        ("4.4", _) => TABLE_4_4_PID,
        ("3.3", Ccpm) => TABLE_3_3_CCPM,
        ("3.3", _) => TABLE_3_3_CCS,
        ("3.5", Ccpm) => TABLE_3_5_CCPM,
        ("3.5", _) => TABLE_3_5_CCS,
        ("4.11", Ccpm) => TABLE_4_11_CCPM,
        ("4.11", _) => TABLE_4_11_CCS,
        (_, Ccpm) => TABLE_3_1_CCPM,
        _ => TABLE_3_1_CCS,
    }
}

const fn force_table(pd: [f64; 2], c: [f64; 2], pre: [f64; 2]) -> ForceGains {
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
pub const TABLE_3_7_FC_CCS: ForceGains = force_table([180.0, 80.0], [60.0, 40.0], [0.0, 0.0]);
/// Table 3.7, trajectory 2, FC+CCPM: precompensation PI 35/20.
pub const TABLE_3_7_FC_CCPM: ForceGains = force_table([180.0, 80.0], [60.0, 40.0], [35.0, 20.0]);
/// Table 3.9, trajectory 4, FC+CCS: PD 260/90, contour PI 40/30.
pub const TABLE_3_9_FC_CCS: ForceGains = force_table([260.0, 90.0], [40.0, 30.0], [0.0, 0.0]);
/// Table 3.9, trajectory 4, FC+CCPM: precompensation PI 4.2/0.08.
pub const TABLE_3_9_FC_CCPM: ForceGains = force_table([260.0, 90.0], [40.0, 30.0], [4.2, 0.08]);

/// The thesis's force-control gains for a trajectory and law (Table 3.9 for
/// trajectory 4, Table 3.7 otherwise; plain FC uses the table's PD only).
pub fn force_preset(trajectory: ThesisTrajectory, law: ForceLaw) -> ForceGains {
    let (ccs, ccpm) = match trajectory {
        ThesisTrajectory::Trajectory4 => (TABLE_3_9_FC_CCS, TABLE_3_9_FC_CCPM),
        _ => (TABLE_3_7_FC_CCS, TABLE_3_7_FC_CCPM),
    };
    match law {
        ForceLaw::Fc => force_table([ccs.kp, ccs.kv], [0.0, 0.0], [0.0, 0.0]),
        ForceLaw::FcCcs => ccs,
        ForceLaw::FcCcpm => ccpm,
    }
}

/// Name of the force-control table used for a trajectory.
pub fn force_table_name(trajectory: ThesisTrajectory) -> &'static str {
    match trajectory {
        ThesisTrajectory::Trajectory4 => "3.9",
        _ => "3.7",
    }
}
