//! `rps3._rps3.Trajectory`: the thesis's trajectories and user trajectories
//! (samples, waypoints), owned here and viewed through the core's borrowing
//! types when sampled or simulated.

use crate::convert::{pose_rows, rows, to_array2};
use crate::errors::{py_err, to_py};
use crate::machine::PyMachine;
use nalgebra::Vector3;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rps3_core::Error;
use rps3_sim::settings::Named;
use rps3_sim::trajectory::{
    check_steps, first_violation_between, OwnedTrajectory, ThesisTrajectory, Trajectory,
};

/// The trajectory data: the core's owned trajectory.
pub type Kind = OwnedTrajectory;

/// A reference trajectory in pose space.
#[pyclass(subclass, frozen, module = "rps3._rps3", name = "Trajectory")]
#[derive(Clone, Debug)]
pub struct PyTrajectory {
    pub kind: Kind,
    pub name: String,
}

impl PyTrajectory {
    /// Run `f` with a core view of this trajectory.
    pub fn with<R>(&self, f: impl FnOnce(&(dyn Trajectory + Sync)) -> R) -> Result<R, Error> {
        Ok(f(&self.kind))
    }

    /// The thesis trajectory this is, if any.
    pub fn thesis(&self) -> Option<ThesisTrajectory> {
        self.kind.thesis()
    }
}

fn vec3(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vector3<f64>> {
    let v = a.as_array();
    if v.len() != 3 {
        return Err(crate::errors::argument(format!(
            "{name} must have shape (3,)"
        )));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

#[pymethods]
impl PyTrajectory {
    #[staticmethod]
    fn _thesis(name: &str) -> PyResult<Self> {
        match ThesisTrajectory::from_name(name) {
            Some(t) => Ok(Self {
                kind: Kind::Thesis(t),
                name: name.to_string(),
            }),
            None => {
                let names: Vec<&str> = ThesisTrajectory::ALL.iter().map(|t| t.name()).collect();
                Err(crate::errors::argument(format!(
                    "unknown trajectory {name:?}; known: {}",
                    names.join(", ")
                )))
            }
        }
    }

    #[staticmethod]
    fn _from_samples(
        t: PyReadonlyArray1<'_, f64>,
        q: PyReadonlyArray2<'_, f64>,
        qd: PyReadonlyArray2<'_, f64>,
        qdd: PyReadonlyArray2<'_, f64>,
        name: String,
    ) -> PyResult<Self> {
        let t: Vec<f64> = t.as_array().to_vec();
        let (q, qd, qdd) = (pose_rows("q", &q)?, rows("qd", &qd)?, rows("qdd", &qdd)?);
        Ok(Self {
            kind: OwnedTrajectory::samples(t, q, qd, qdd).map_err(py_err)?,
            name,
        })
    }

    #[staticmethod]
    fn _from_waypoints(
        points: PyReadonlyArray2<'_, f64>,
        feed: PyReadonlyArray1<'_, f64>,
        name: String,
    ) -> PyResult<Self> {
        let points = pose_rows("points", &points)?;
        let feed = vec3("feed", &feed)?;
        Ok(Self {
            kind: OwnedTrajectory::waypoints(points, feed).map_err(py_err)?,
            name,
        })
    }

    /// Plan a G-code program (see `rps3_sim::trajectory::planned`); the
    /// result is a samples trajectory. The GIL is released while planning.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (text, machine, start, tool_length, sample_period, exact_stop, name, max_samples, jerk_limit))]
    fn _from_gcode(
        py: Python<'_>,
        text: &str,
        machine: &PyMachine,
        start: (f64, f64, f64),
        tool_length: f64,
        sample_period: f64,
        exact_stop: bool,
        name: String,
        max_samples: usize,
        jerk_limit: bool,
    ) -> PyResult<Self> {
        use rps3_core::kinematics::Pose;
        use rps3_sim::gcode::PathMode;
        use rps3_sim::trajectory::{PlanOptions, PlannedTrajectory};
        let options = PlanOptions {
            start: Pose::new(start.0, start.1, start.2),
            path: if exact_stop {
                PathMode::ExactStop
            } else {
                PathMode::Blend(f64::INFINITY)
            },
            tool_length,
            sample_period,
            max_samples,
            jerk_limit,
        };
        let (m, model) = (machine.inner, machine.model);
        let planned = py
            .detach(|| PlannedTrajectory::from_gcode(text, &m, &model, &options))
            .map_err(|e| crate::errors::gcode_err(py, e))?;
        let (t, q, qd, qdd) = planned.into_samples();
        Ok(Self {
            kind: OwnedTrajectory::samples(t, q, qd, qdd).map_err(py_err)?,
            name,
        })
    }

    /// This trajectory as G93 blocks every `step` s (see
    /// `rps3_sim::trajectory::to_gcode`).
    fn _to_gcode(
        &self,
        py: Python<'_>,
        machine: &PyMachine,
        step: f64,
        tolerance_mm: f64,
    ) -> PyResult<String> {
        let (m, model) = (machine.inner, machine.model);
        let kind = &self.kind;
        let name = self.name.clone();
        py.detach(|| rps3_sim::trajectory::to_gcode(kind, &model, &m, step, tolerance_mm, &name))
            .map_err(|e| to_py(e, Some("to_gcode")))
    }

    /// What rebuilds this trajectory (for pickling): ("thesis", name),
    /// ("samples", t, q, qd, qdd, name) or ("waypoints", points, feed, name).
    fn _state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        use pyo3::IntoPyObjectExt;
        let items: Vec<Py<PyAny>> = match &self.kind {
            OwnedTrajectory::Thesis(t) => {
                vec!["thesis".into_py_any(py)?, t.name().into_py_any(py)?]
            }
            OwnedTrajectory::Samples { t, q, qd, qdd } => vec![
                "samples".into_py_any(py)?,
                numpy::ndarray::Array1::from(t.clone())
                    .into_pyarray(py)
                    .into_py_any(py)?,
                to_array2(py, q).into_py_any(py)?,
                to_array2(py, qd).into_py_any(py)?,
                to_array2(py, qdd).into_py_any(py)?,
                self.name.clone().into_py_any(py)?,
            ],
            OwnedTrajectory::Waypoints { points, feed, .. } => vec![
                "waypoints".into_py_any(py)?,
                to_array2(py, points).into_py_any(py)?,
                numpy::ndarray::Array1::from(vec![feed[0], feed[1], feed[2]])
                    .into_pyarray(py)
                    .into_py_any(py)?,
                self.name.clone().into_py_any(py)?,
            ],
        };
        pyo3::types::PyTuple::new(py, items)
    }

    /// Name ("trajectory2", or the name given to a user trajectory).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Duration, s.
    #[getter]
    fn duration(&self) -> PyResult<f64> {
        self.with(|t| t.duration()).map_err(py_err)
    }

    #[allow(clippy::type_complexity)]
    fn _sample<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let times = t.as_array().to_vec();
        let kind = &self.kind;
        let s = crate::interrupt::batch(py, times.len(), 16, "t", |i| {
            rps3_core::bounds::finite_result(&[times[i]], "t")?;
            let x = kind.sample(times[i]);
            let values = x.q.iter().chain(x.qd.iter()).chain(x.qdd.iter());
            rps3_core::bounds::finite_result(values, "trajectory sample")?;
            Ok(x)
        })?;
        let q: Vec<_> = s.iter().map(|x| x.q).collect();
        let qd: Vec<_> = s.iter().map(|x| x.qd).collect();
        let qdd: Vec<_> = s.iter().map(|x| x.qdd).collect();
        Ok((to_array2(py, &q), to_array2(py, &qd), to_array2(py, &qdd)))
    }

    /// First limit violation as a dict (time, kind, leg/coordinate, message), or None.
    fn _check<'py>(
        &self,
        py: Python<'py>,
        machine: &PyMachine,
        dt: f64,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        // Scanned in pieces with the GIL released, so Ctrl-C stops a long check.
        let (kind, model, m) = (&self.kind, machine.model, machine.inner);
        let steps = check_steps(kind, dt).map_err(|e| to_py(e, Some("check")))?;
        const PIECE: u64 = 1024;
        let pieces = steps.div_ceil(PIECE) as usize;
        let mut found = None;
        crate::interrupt::batch(py, pieces, 1, "check", |k| {
            if found.is_none() {
                let from = k as u64 * PIECE;
                found =
                    first_violation_between(kind, &model, &m, dt, from, (from + PIECE).min(steps))?;
            }
            Ok(())
        })?;
        let v = found;
        match v {
            None => Ok(None),
            Some(v) => {
                let d = PyDict::new(py);
                d.set_item("time", v.time)?;
                d.set_item("message", v.error.to_string())?;
                match v.error {
                    Error::StrokeLimit {
                        leg,
                        length,
                        bound,
                        limit,
                    } => {
                        d.set_item("kind", "stroke")?;
                        d.set_item("leg", leg)?;
                        d.set_item("value", length)?;
                        d.set_item("bound", bound.to_string())?;
                        d.set_item("limit", limit)?;
                    }
                    Error::WorkspaceLimit {
                        coordinate,
                        value,
                        bound,
                        limit,
                    } => {
                        d.set_item("kind", "workspace")?;
                        d.set_item("coordinate", coordinate.name())?;
                        d.set_item("value", value)?;
                        d.set_item("bound", bound.to_string())?;
                        d.set_item("limit", limit)?;
                    }
                    _ => d.set_item("kind", "non_finite")?,
                }
                Ok(Some(d))
            }
        }
    }

    fn __repr__(&self) -> String {
        let d = self.with(|t| t.duration()).unwrap_or(f64::NAN);
        format!("Trajectory({:?}, duration={d} s)", self.name)
    }
}

/// Distance (N,) from each point (N, 3) to the polyline `path` (M, 3): over
/// segments within `window` of the point's own index, or all of them.
#[pyfunction]
#[pyo3(signature = (points, path, window=None))]
pub fn _polyline_distance<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    path: PyReadonlyArray2<'py, f64>,
    window: Option<usize>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let (p, q) = (rows("points", &points)?, rows("path", &path)?);
    if q.is_empty() {
        return Err(crate::errors::argument("path must have at least one point"));
    }
    let index = rps3_sim::trajectory::PolylineIndex::new(&q);
    let d = crate::interrupt::batch(py, p.len(), 1, "point", |i| {
        let (from, to) = match window {
            Some(w) => (i.saturating_sub(w), i.saturating_add(w)),
            None => (0, q.len()),
        };
        Ok(index.distance(&p[i], from, to))
    })?;
    Ok(numpy::ndarray::Array1::from(d).into_pyarray(py))
}
