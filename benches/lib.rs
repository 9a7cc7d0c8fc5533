//! Shared fixtures of the criterion benchmarks (`cargo bench -p rps3-benches`;
//! `python3 benches/report.py` turns the results into `benches/REPORT.md`).

use rps3_sim::trajectory::{ThesisTrajectory, Trajectory, TrajectorySample};

/// Samples of a thesis trajectory every `dt` seconds.
pub fn samples(t: ThesisTrajectory, dt: f64) -> Vec<TrajectorySample> {
    let n = (t.duration() / dt).floor() as usize + 1;
    (0..n).map(|k| t.sample(k as f64 * dt)).collect()
}
