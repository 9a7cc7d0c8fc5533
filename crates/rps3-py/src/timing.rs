//! Helpers for the study: the Table 2.2 timing of both inverse-dynamics
//! formulations, and the ZOH leg model (for the scipy cross-check).

use crate::errors::py_err;
use crate::machine::PyMachine;
use crate::trajectory::PyTrajectory;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use rps3_core::dynamics::{newton_euler, virtual_work, Wrench};
use rps3_sim::actuator::LegTransferFunction;

use std::time::Instant;

/// Seconds for one pass of each formulation over the trajectory sampled every
/// `dt`, median of `repeats` passes: `(newton_euler, virtual_work, samples)`.
/// Informative only; the criterion benchmarks are the measurement of record.
#[pyfunction]
pub fn _time_dynamics(
    py: Python<'_>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    dt: f64,
    repeats: usize,
) -> PyResult<(f64, f64, usize)> {
    if !(dt.is_finite() && dt > 0.0) || repeats == 0 {
        return Err(crate::errors::Rps3Error::new_err(
            "dt must be positive and repeats at least 1",
        ));
    }
    let m = machine.inner;
    let samples = trajectory
        .with(|t| {
            let n = (t.duration() / dt).floor() as usize + 1;
            (0..n).map(|k| t.sample(k as f64 * dt)).collect::<Vec<_>>()
        })
        .map_err(py_err)?;
    let (ne, vw) = py.detach(|| {
        let w = Wrench::zero();
        let time = |vw: bool| {
            let mut passes: Vec<f64> = (0..repeats)
                .map(|_| {
                    let start = Instant::now();
                    let mut sink = 0.0;
                    for s in &samples {
                        let f = if vw {
                            virtual_work::inverse_dynamics(&m, &s.q, &s.qd, &s.qdd, &w)
                        } else {
                            newton_euler::inverse_dynamics(&m, &s.q, &s.qd, &s.qdd, &w)
                        };
                        sink += f.map(|f| f.leg.x).unwrap_or(0.0);
                    }
                    std::hint::black_box(sink);
                    start.elapsed().as_secs_f64()
                })
                .collect();
            passes.sort_by(|a, b| a.total_cmp(b));
            passes[passes.len() / 2]
        };
        (time(false), time(true))
    });
    Ok((ne, vw, samples.len()))
}

/// The ZOH-discretized thesis leg model at period `dt`: `(A_d, B_d, C)`.
#[allow(clippy::type_complexity)]
#[pyfunction]
pub fn _leg_model_zoh<'py>(
    py: Python<'py>,
    dt: f64,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let d = LegTransferFunction::thesis()
        .discretize(dt)
        .map_err(py_err)?;
    let a = crate::convert::matrix(&d.ad);
    let b = Array1::from(vec![d.bd[0], d.bd[1], d.bd[2]]);
    let c = Array1::from(vec![d.c[0], d.c[1], d.c[2]]);
    Ok((a.into_pyarray(py), b.into_pyarray(py), c.into_pyarray(py)))
}
