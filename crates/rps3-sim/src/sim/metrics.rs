//! Error metrics of a run, streaming (no buffers).
//!
//! IAE exactly as the thesis defines it (§3.4): `IAE = (1/N) Σ |ε(i)|`, the
//! mean absolute error; for (α, β) the sum of the two means; the leg columns
//! sum the three legs' means. The same convention (sum over the grouped
//! coordinates) gives the max and RMS variants, which the thesis lacks.
//! Values are SI (m, rad); [`IaeColumns::in_thesis_units`] gives mm and rad
//! as the thesis prints them. Cycles in the fault state are not counted.
//! Beside the thesis's columns, the true contour error: the mean distance of
//! the true pose from the path ([`crate::trajectory::path_distance`]), where
//! the simulator computes it ([`super::SimulationOptions::path_metrics`]),
//! over the cycles whose true pose was solved (`CycleRecord::pose_true_valid`;
//! a failed solve holds the last pose, which is not a measurement of that
//! cycle): [`IaeSummary::path_samples`] counts them.
//!
//! The IAE of a run, with the true distance to the path (`path_metrics`):
//!
//! ```
//! use rps3_core::control::{PositionController, PositionLaw};
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::presets;
//! use rps3_sim::sim::{ArxPlant, IaeAccumulator, SimulationOptions, Simulator};
//! use rps3_sim::trajectory::ThesisTrajectory;
//! let m = Machine::thesis();
//! let ctrl = PositionController::new(ThesisModel, presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM))?;
//! let options = SimulationOptions { dt: 0.01, path_metrics: true, ..Default::default() };
//! let mut sim = Simulator::new(&m, ThesisModel, ctrl, ArxPlant::thesis(0.01)?, ThesisTrajectory::Trajectory2, options)?;
//! let mut iae = IaeAccumulator::new();
//! sim.run(&mut iae);
//! let s = iae.summary();
//! assert_eq!((s.samples, s.path_samples), (701, 701));
//! assert!(s.iae.path_distance_ab > 0.0 && s.iae.path_distance_ab <= s.iae.tracking_ab);
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::simulator::CycleRecord;
use super::sink::Sink;

/// One value per thesis column.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IaeColumns {
    /// Workspace tracking error, z.
    pub tracking_z: f64,
    /// Workspace tracking error, α + β.
    pub tracking_ab: f64,
    /// Workspace contour error, z.
    pub contour_z: f64,
    /// Workspace contour error, α + β.
    pub contour_ab: f64,
    /// Leg position error, legs 1 + 2 + 3.
    pub leg_position: f64,
    /// Leg contour error, legs 1 + 2 + 3.
    pub leg_contour: f64,
    /// True contour error, z: distance of the true z from the path's z (not a thesis column).
    pub path_distance_z: f64,
    /// True contour error, (α, β): distance from the path's (α, β) curve (not a thesis column).
    pub path_distance_ab: f64,
}

impl IaeColumns {
    /// Lengths in mm (z and leg columns), angles in rad: the thesis's units.
    pub fn in_thesis_units(&self) -> Self {
        Self {
            tracking_z: self.tracking_z * 1e3,
            tracking_ab: self.tracking_ab,
            contour_z: self.contour_z * 1e3,
            contour_ab: self.contour_ab,
            leg_position: self.leg_position * 1e3,
            leg_contour: self.leg_contour * 1e3,
            path_distance_z: self.path_distance_z * 1e3,
            path_distance_ab: self.path_distance_ab,
        }
    }
}

/// Mean (the IAE), max and RMS of each column.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IaeSummary {
    /// Mean absolute error (the thesis's IAE).
    pub iae: IaeColumns,
    /// Largest absolute error.
    pub max: IaeColumns,
    /// Root mean square.
    pub rms: IaeColumns,
    /// Cycles counted.
    pub samples: u64,
    /// Cycles the true contour columns count: those with a solved true pose.
    pub path_samples: u64,
}

const COLUMNS: usize = 14;

/// Accumulates the metrics over the records it is fed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IaeAccumulator {
    n: u64,
    path_n: u64,
    sum_abs: [f64; COLUMNS],
    sum_sq: [f64; COLUMNS],
    max: [f64; COLUMNS],
}

impl Default for IaeAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl IaeAccumulator {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            n: 0,
            path_n: 0,
            sum_abs: [0.0; COLUMNS],
            sum_sq: [0.0; COLUMNS],
            max: [0.0; COLUMNS],
        }
    }

    /// Add one record's errors.
    #[inline(always)]
    pub fn add(&mut self, r: &CycleRecord) {
        if r.fault.is_some() {
            return;
        }
        let (t, c, l, k) = (
            &r.tracking_error,
            &r.contour_error,
            &r.leg_position_error,
            &r.leg_contour_error,
        );
        // An unsolved cycle's distances, and a non-finite one, add nothing
        // (as a zero does: the sums and the max stay).
        let path = |d: f64| {
            if r.pose_true_valid && d.is_finite() {
                d
            } else {
                0.0
            }
        };
        let a = [
            t.x.abs(),
            t.y.abs(),
            t.z.abs(),
            c.x.abs(),
            c.y.abs(),
            c.z.abs(),
            l.x.abs(),
            l.y.abs(),
            l.z.abs(),
            k.x.abs(),
            k.y.abs(),
            k.z.abs(),
            path(r.path_distance_z),
            path(r.path_distance_ab),
        ];
        // Column by column, `max` as a comparison (a NaN error leaves the max
        // as `f64::max` does): one index over four arrays of one constant
        // length compiles to fewer instructions than a zip of four iterators
        // or `f64::max`.
        #[allow(clippy::needless_range_loop)]
        for i in 0..COLUMNS {
            self.sum_abs[i] += a[i];
            self.sum_sq[i] += a[i] * a[i];
            self.max[i] = if a[i] > self.max[i] {
                a[i]
            } else {
                self.max[i]
            };
        }
        if r.pose_true_valid {
            self.path_n += 1;
        }
        self.n += 1;
    }

    /// The metrics so far (zeros before any record).
    pub fn summary(&self) -> IaeSummary {
        // The true contour columns (12, 13) over their own cycles.
        let n = |c: usize| {
            if c >= 12 {
                self.path_n.max(1) as f64
            } else {
                self.n.max(1) as f64
            }
        };
        let mean: [f64; COLUMNS] = core::array::from_fn(|c| self.sum_abs[c] / n(c));
        let rms: [f64; COLUMNS] = core::array::from_fn(|c| libm::sqrt(self.sum_sq[c] / n(c)));
        let group = |x: &[f64; COLUMNS]| IaeColumns {
            tracking_z: x[0],
            tracking_ab: x[1] + x[2],
            contour_z: x[3],
            contour_ab: x[4] + x[5],
            leg_position: x[6] + x[7] + x[8],
            leg_contour: x[9] + x[10] + x[11],
            path_distance_z: x[12],
            path_distance_ab: x[13],
        };
        IaeSummary {
            iae: group(&mean),
            max: group(&self.max),
            rms: group(&rms),
            samples: self.n,
            path_samples: self.path_n,
        }
    }
}

impl Sink for IaeAccumulator {
    // Inlined into the run loop: the record's fields the sums do not read
    // are then never built.
    #[inline(always)]
    fn record(&mut self, record: &CycleRecord) -> bool {
        self.add(record);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cycle whose true pose was not solved holds the last pose: its path
    /// distance is no measurement, so the true contour columns skip it (and
    /// count the cycles they cover) while the thesis's columns do not.
    #[test]
    fn unsolved_true_poses_are_not_counted_in_the_true_contour_columns() {
        let mut acc = IaeAccumulator::new();
        let solved = CycleRecord {
            pose_true_valid: true,
            path_distance_ab: 1e-3,
            tracking_error: nalgebra::Vector3::new(0.0, 2e-3, 0.0),
            ..CycleRecord::default()
        };
        let held = CycleRecord {
            pose_true_valid: false,
            path_distance_ab: 5.0,
            ..solved
        };
        for r in [solved, held, solved] {
            acc.add(&r);
        }
        let s = acc.summary();
        assert_eq!((s.samples, s.path_samples), (3, 2));
        assert!((s.iae.path_distance_ab - 1e-3).abs() < 1e-18);
        assert!((s.max.path_distance_ab - 1e-3).abs() < 1e-18);
        assert!((s.iae.tracking_ab - 2e-3).abs() < 1e-18);
    }
}
