//! `rps3._rps3._simulate`: one closed-loop run. Python keyword arguments
//! become a core [`Scenario`] (names, validation and wiring are the core's);
//! the run goes with the GIL released and Ctrl-C checked every few hundred
//! cycles; the records come back as numpy arrays.

use crate::convert::to_array2;
use crate::errors::to_py;
use crate::machine::PyMachine;
use crate::settings::PySettings;
use crate::trajectory::PyTrajectory;
use nalgebra::Vector3;
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::{Error, Machine};
use rps3_sim::presets;
use rps3_sim::record::{McapRecorder, RunInfo};
use rps3_sim::scenario::{LawKind, MAX_DT, MIN_DT};
use rps3_sim::settings::Named;
use rps3_sim::settings::RunSettings;
use rps3_sim::sim::{CycleRecord, IaeAccumulator, IaeSummary, RunSummary, Sink};
use rps3_sim::trajectory::OwnedTrajectory;
use rps3_sim::Scenario;
use std::path::PathBuf;

/// Every controller name `simulate` accepts.
pub fn controllers() -> Vec<&'static str> {
    LawKind::ALL.iter().map(|l| l.name()).collect()
}

/// Collects records; checks for Ctrl-C every few milliseconds of work.
struct Recorder {
    records: Vec<CycleRecord>,
    interrupt: crate::interrupt::Interrupt,
}

impl Sink for Recorder {
    fn record(&mut self, record: &CycleRecord) -> bool {
        self.records.push(*record);
        // A cycle is microseconds (milliseconds with a fine max_step): look
        // at the clock every cycle.
        !self.interrupt.poll()
    }
}

fn law_of(controller: &str) -> PyResult<LawKind> {
    controller.parse::<LawKind>().map_err(|_| {
        crate::errors::argument(format!(
            "unknown controller {controller:?}; known: {}",
            controllers().join(", ")
        ))
    })
}

/// What the core knows of a controller: its family ("position", "force",
/// "hybrid") and its position or force law ("pid", "ccs", "ccpm", "fc",
/// "fc_ccs", "fc_ccpm"; None for the hybrid laws).
#[pyfunction]
pub fn _law<'py>(py: Python<'py>, controller: &str) -> PyResult<Bound<'py, PyDict>> {
    let law = law_of(controller)?;
    let d = PyDict::new(py);
    d.set_item("family", law.family().name())?;
    d.set_item(
        "law",
        law.position_law()
            .map(|l| l.name())
            .or(law.force_law().map(|l| l.name())),
    )?;
    Ok(d)
}

/// The scenario of `settings` on `trajectory` and `machine` (its model and
/// its `[rig]` drive chain): the trajectory names itself when it is a
/// thesis one, so its table is the default preset.
pub fn scenario(
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
) -> PyResult<Scenario<OwnedTrajectory>> {
    let s = RunSettings {
        trajectory: trajectory.thesis(),
        ..settings.inner
    };
    Scenario::from_settings(
        trajectory.kind.clone(),
        &s,
        machine.inner,
        machine.model,
        machine.rig,
    )
    .map_err(|e| match (e, s.dt) {
        // The core's range check, with the range and the value in the message.
        (Error::InvalidParameter { name: "dt" }, Some(dt)) => crate::errors::argument(format!(
            "dt must be finite and lie in [{MIN_DT}, {MAX_DT}] s, got {dt} s"
        )),
        (e, _) => to_py(e, Some("simulation")),
    })
}

/// The gains a scenario runs with, as a dict (SI, the family's names), with
/// the table they started from under "table" ("given": none, gains= whole).
pub fn gains_dict<'py, T: rps3_sim::trajectory::Trajectory>(
    py: Python<'py>,
    s: &Scenario<T>,
) -> PyResult<Bound<'py, PyDict>> {
    let g = pythonize::pythonize(py, &s.gain_settings())
        .map_err(|e| crate::errors::argument(format!("gains: {e}")))?;
    let d = g.cast_into::<PyDict>()?;
    let table = match s.preset {
        None => "given",
        Some(t) => match (s.law_kind.position_law(), s.law_kind.force_law()) {
            (Some(p), _) => presets::position_table(t, p).name(),
            (_, Some(_)) => presets::force_table(t).name(),
            _ => presets::GainTable::Hybrid.name(),
        },
    };
    d.set_item("table", table)?;
    Ok(d)
}

/// Check a run's settings without running it (the Python `Scenario`):
/// the most records it produces and the gains it runs with.
#[pyfunction]
pub fn _check_scenario<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
) -> PyResult<(u64, Bound<'py, PyDict>)> {
    let s = scenario(machine, trajectory, settings)?;
    Ok((s.cycles(), gains_dict(py, &s)?))
}

/// The gains of the thesis's table for `trajectory` and `controller`, as a
/// dict (SI), with the table they come from.
#[pyfunction]
pub fn _preset<'py>(
    py: Python<'py>,
    trajectory: &PyTrajectory,
    controller: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let law = law_of(controller)?;
    let t = trajectory.thesis().ok_or_else(|| {
        crate::errors::argument(format!(
            "{} is not a thesis trajectory: it has no table of gains (name one, e.g. preset(\"trajectory2\", ...))",
            trajectory.name
        ))
    })?;
    gains_dict(py, &Scenario::new(t, law, t))
}

/// The IAE metrics (SI, as `Run.iae()`) of the Rust study's run of
/// `controller` for table `key` on `machine` (its drive chain for
/// chapter 4's tables): `rps3_sim::study::Table::scenario_on`, which the
/// report's tables must equal.
#[pyfunction]
pub fn _table_run<'py>(
    py: Python<'py>,
    key: &str,
    controller: &str,
    machine: &PyMachine,
) -> PyResult<Bound<'py, PyDict>> {
    let table = rps3_sim::study::Table::from_key(key)
        .ok_or_else(|| crate::errors::argument(format!("no thesis table {key:?}")))?;
    let s = table
        .scenario_on(law_of(controller)?, machine.inner, machine.rig)
        .map_err(|e| to_py(e, Some("table run")))?;
    let summary = py.detach(|| {
        let mut acc = IaeAccumulator::new();
        s.run(&mut acc).map(|_| acc.summary())
    });
    metrics_dict(
        py,
        &summary.map_err(|e| to_py(e, Some("table run")))?,
        s.path_metrics,
    )
}

/// The thesis's tables as the study runs them: key, trajectory,
/// controllers, options (as `simulate` keyword arguments) and the printed values.
#[pyfunction]
pub fn _thesis_tables(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    use rps3_sim::study::{Table, TABLE_2_2, TABLE_4_1, TABLE_4_2, TABLE_4_3};
    let out = PyList::empty(py);
    for table in Table::ALL {
        let d = PyDict::new(py);
        d.set_item("key", table.key())?;
        d.set_item("trajectory", table.trajectory().name())?;
        let laws: Vec<&str> = table.laws().iter().map(|l| l.name()).collect();
        d.set_item("controllers", laws)?;
        let opts = pythonize::pythonize(py, &table.options())
            .map_err(|e| crate::errors::argument(format!("table options: {e}")))?;
        d.set_item("options", opts)?;
        let values = PyDict::new(py);
        for law in LawKind::ALL {
            if let Some(v) = table.thesis_values(law) {
                values.set_item(law.name(), v.to_vec())?;
            }
        }
        d.set_item("thesis", values)?;
        d.set_item("measured_on_rig", table.measured_on_rig())?;
        d.set_item("columns", rps3_sim::study::COLUMNS.to_vec())?;
        out.append(d)?;
    }
    let timing = PyDict::new(py);
    for (t, ne, vw) in TABLE_2_2 {
        timing.set_item(t.name(), (ne, vw))?;
    }
    let d = PyDict::new(py);
    d.set_item("key", "2.2")?;
    d.set_item("thesis", timing)?;
    out.append(d)?;
    // The rig's calibration measurements (chapter 4's step and open-loop tables).
    let d = PyDict::new(py);
    d.set_item("key", "4.1")?;
    let legs = PyDict::new(py);
    for (i, r) in TABLE_4_1.iter().enumerate() {
        legs.set_item(format!("leg{}", i + 1), r.to_vec())?;
    }
    d.set_item("thesis", legs)?;
    out.append(d)?;
    for (key, rows) in [
        (
            "4.2",
            TABLE_4_2
                .iter()
                .map(|(t, v)| (t.name(), v.to_vec()))
                .collect::<Vec<_>>(),
        ),
        (
            "4.3",
            TABLE_4_3
                .iter()
                .map(|(t, v)| (t.name(), v.to_vec()))
                .collect::<Vec<_>>(),
        ),
    ] {
        let d = PyDict::new(py);
        d.set_item("key", key)?;
        let values = PyDict::new(py);
        for (name, v) in rows {
            values.set_item(name, v)?;
        }
        d.set_item("thesis", values)?;
        out.append(d)?;
    }
    Ok(out)
}

pub struct RunOutput {
    pub records: Vec<CycleRecord>,
    pub summary: RunSummary,
    /// Whether the run computed the true contour metric (its arrays and IAE keys).
    pub path_metrics: bool,
}

/// The MCAP log of one run: written under a temporary name beside the
/// target and renamed onto it when the run ends, so that a refused or broken
/// run never clobbers an existing file and the target is always a valid log.
struct AtomicLog {
    target: PathBuf,
    temp: PathBuf,
    recorder: Option<McapRecorder<std::io::BufWriter<std::fs::File>>>,
}

impl AtomicLog {
    /// Check the target (a regular file or nothing, in a directory that
    /// exists) and create the temporary log. Errors name the path.
    fn create(target: &str, info: &RunInfo<'_>) -> PyResult<Self> {
        let target = PathBuf::from(target);
        if let Ok(meta) = std::fs::metadata(&target) {
            if !meta.is_file() {
                return Err(crate::errors::argument(format!(
                    "mcap: {} exists and is not a regular file",
                    target.display()
                )));
            }
        }
        let name = target.file_name().ok_or_else(|| {
            crate::errors::argument(format!("mcap: {} names no file", target.display()))
        })?;
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".{}.tmp", std::process::id()));
        let temp = dir.join(temp_name);
        let recorder = McapRecorder::create(&temp, info).map_err(|e| {
            let _ = std::fs::remove_file(&temp);
            PyOSError::new_err(format!("MCAP log {}: {}", target.display(), e.message))
        })?;
        Ok(Self {
            target,
            temp,
            recorder: Some(recorder),
        })
    }

    /// Finish the log and put it in place. A write error mid-run keeps the
    /// log only if what could be written reads back as a valid MCAP.
    fn finish(mut self) -> PyResult<()> {
        let Some(recorder) = self.recorder.take() else {
            return Ok(());
        };
        let target = self.target.display().to_string();
        let outcome = recorder.finish();
        let keep = match &outcome {
            Ok(()) => true,
            Err(_) => std::fs::read(&self.temp)
                .ok()
                .is_some_and(|b| rps3_sim::record::mcap::validate(&b).is_ok()),
        };
        if keep {
            if let Err(e) = std::fs::rename(&self.temp, &self.target) {
                let _ = std::fs::remove_file(&self.temp);
                return Err(PyOSError::new_err(format!(
                    "MCAP log {target}: cannot rename into place: {e}"
                )));
            }
        } else {
            let _ = std::fs::remove_file(&self.temp);
        }
        match outcome {
            Ok(()) => Ok(()),
            Err(e) if keep => Err(PyOSError::new_err(format!(
                "MCAP log {target}: {}; the log there is valid and holds the run up to the error",
                e.message
            ))),
            Err(e) => Err(PyOSError::new_err(format!(
                "MCAP log {target}: {}; no valid log could be written (an existing file was left as it was)",
                e.message
            ))),
        }
    }
}

impl Drop for AtomicLog {
    fn drop(&mut self) {
        // Only reached without finish() on an early return: leave no temp file.
        if self.recorder.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// One closed-loop run. Returns a dict of arrays (see `rps3.Run`). Every
/// argument is checked, and the run's size against `max_cycles`, before
/// any file is touched.
#[pyfunction]
#[pyo3(signature = (machine, trajectory, settings, mcap=None, metadata=None, max_cycles=u64::MAX))]
pub fn _simulate<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
    mcap: Option<String>,
    metadata: Option<String>,
    max_cycles: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario(machine, trajectory, settings)?;
    if s.cycles() > max_cycles {
        return Err(crate::errors::ResourceLimitError::new_err(format!(
            "the run has up to {} cycles, over rps3.limits.max_cycles = {max_cycles}",
            s.cycles()
        )));
    }
    let controller = s.law_kind.name();
    let run_json = metadata.unwrap_or_else(|| "{}".to_string());
    // A start outside the limits is refused before the log is created.
    s.check_start()
        .map_err(|e| to_py(e, Some("simulation start")))?;
    let mut log = match &mcap {
        None => None,
        Some(path) => {
            let info = RunInfo {
                machine: &s.machine,
                controller,
                trajectory: &trajectory.name,
                dt: s.dt,
                run_json: &run_json,
                forces: s.has_forces(),
                extra: &[],
            };
            Some(AtomicLog::create(path, &info)?)
        }
    };
    let result = py.detach(|| {
        let mut rec = Recorder {
            records: Vec::new(),
            interrupt: crate::interrupt::Interrupt::new(1),
        };
        let summary = match log.as_mut().and_then(|l| l.recorder.as_mut()) {
            Some(r) => s.run(&mut (&mut rec, r)),
            None => s.run(&mut rec),
        };
        summary.map(|summary| (rec, summary))
    });
    // A run refused before its first cycle leaves no log (dropping it removes
    // the temporary file); one that ran — to the end, a fault or an
    // interrupt — is finished, so the target is a valid log of what ran.
    let (rec, summary) = result.map_err(|e| to_py(e, Some("simulation start")))?;
    log.map(AtomicLog::finish).unwrap_or(Ok(()))?;
    if let Some(e) = rec.interrupt.raised {
        return Err(e);
    }
    let out = RunOutput {
        records: rec.records,
        summary,
        path_metrics: s.path_metrics,
    };
    let d = records_to_dict(py, &out)?;
    if out.path_metrics {
        let (poses, valid) = true_poses(&s.machine, &s.truth, &out.records);
        d.set_item("pose_true", crate::convert::to_array2_rows(py, &poses, 6))?;
        d.set_item("pose_true_valid", Array1::from(valid).into_pyarray(py))?;
    }
    d.set_item("truth", crate::machine::model_name(&s.truth))?;
    Ok(d)
}

/// Full poses (x, y, z, α, β, γ) of the simulator's true poses under
/// `truth`, and whether each is this cycle's: where forward kinematics of
/// the true lengths failed (or the full pose cannot be formed) the row
/// repeats the last valid one (the first cycles before any: the desired
/// pose's) and the mask is false, so the array stays finite and says so.
fn true_poses(
    m: &Machine,
    truth: &AnyModel,
    records: &[CycleRecord],
) -> (Vec<[f64; 6]>, Vec<bool>) {
    let mut last = records
        .first()
        .and_then(|r| truth.full_pose(m, &r.pose_desired).ok())
        .map(|p| p.as_array())
        .unwrap_or([0.0; 6]);
    records
        .iter()
        .map(|r| {
            let full = r
                .pose_true_valid
                .then(|| truth.full_pose(m, &r.pose_true).ok())
                .flatten();
            match full {
                Some(p) => {
                    last = p.as_array();
                    (last, true)
                }
                None => (last, false),
            }
        })
        .unzip()
}

/// How one array of a run comes from its records.
enum Column {
    /// (N,) floats.
    Scalar(fn(&CycleRecord) -> f64),
    /// (N, 3) floats.
    Vector(fn(&CycleRecord) -> Vector3<f64>),
    /// (N, 2) floats.
    Pair(fn(&CycleRecord) -> [f64; 2]),
    /// (N,) bools.
    Flag(fn(&CycleRecord) -> bool),
    /// (N,) counts.
    Count(fn(&CycleRecord) -> u32),
    /// Computed from the records as a whole (the true full pose).
    Derived,
}

/// Which runs have an array.
#[derive(Clone, Copy, PartialEq)]
enum Has {
    /// Every run.
    All,
    /// Runs on a plant with leg forces.
    Forces,
    /// Runs with the true contour metric (`path_metrics`).
    Path,
}

/// Every array of a run: name, what it holds (SI), which runs have it, and
/// how it comes from the records. The one list: `rps3.Run` takes its
/// arrays from it (`rps3._rps3.RUN_ARRAYS`).
const COLUMNS: [(&str, &str, Has, Column); 23] = {
    use Column::*;
    use Has::{All, Forces, Path};
    [
        ("t", "time, s (N,)", All, Scalar(|x| x.t)),
        ("pose_desired", "desired pose q_d (z, α, β)", All, Vector(|x| x.pose_desired.to_vector())),
        ("velocity_desired", "desired rate q̇_d", All, Vector(|x| x.velocity_desired)),
        ("pose_actual", "pose from forward kinematics of the measured lengths", All, Vector(|x| x.pose_actual.to_vector())),
        ("pose_true", "true full pose (x, y, z, α, β, γ) of the plant's lengths under the truth model (N, 6)", Path, Derived),
        ("pose_true_valid", "whether pose_true is its cycle's: false where forward kinematics of the true lengths failed (the row repeats the last valid pose) (N,)", Path, Derived),
        ("lengths_reference", "IK(q_d), m", All, Vector(|x| x.lengths_reference.to_vector())),
        ("lengths_target", "lengths the loop follows (CCPM: precompensated), m", All, Vector(|x| x.lengths_target.to_vector())),
        ("lengths", "measured lengths, m", All, Vector(|x| x.lengths.to_vector())),
        ("lengths_true", "the plant's true lengths, m", All, Vector(|x| x.lengths_true.to_vector())),
        ("command", "command sent, in the drive's unit (control units, pulses or N)", All, Vector(|x| x.command)),
        ("command_applied", "command the actuator applied (after the delay line and the update-period hold)", All, Vector(|x| x.command_applied)),
        ("tracking_error", "q_d − q_a", All, Vector(|x| x.tracking_error)),
        ("contour_error", "the controller's contour error estimate (E_rz, E_orα, E_orβ)", All, Vector(|x| x.contour_error)),
        ("leg_position_error", "IK(q_d) − L, m", All, Vector(|x| x.leg_position_error)),
        ("leg_contour_error", "leg contour error (3.14), m", All, Vector(|x| x.leg_contour_error)),
        ("path_distance", "true contour error (N, 2): distance of the true pose from the reference path within ±1 s, z in m and (α, β) in rad", Path, Pair(|x| [x.path_distance_z, x.path_distance_ab])),
        ("path_error", "nearest path point minus the true pose (z, α, β)", Path, Vector(|x| x.path_error)),
        ("saturated", "whether a clamp acted (N,)", All, Flag(|x| x.saturated)),
        ("fk_iterations", "the estimator's forward-kinematics iterations (N,)", All, Count(|x| x.fk_iterations)),
        ("forces", "leg forces, N", Forces, Vector(|x| x.forces)),
        ("contact_force", "contact force in pose coordinates, N", Forces, Vector(|x| x.contact_force)),
        ("contact_force_desired", "desired contact force, N", Forces, Vector(|x| x.contact_force_desired)),
    ]
};

/// The names and descriptions of a run's arrays, in order.
pub fn run_arrays() -> Vec<(&'static str, &'static str)> {
    COLUMNS.iter().map(|(n, d, _, _)| (*n, *d)).collect()
}

/// One (N,) array of `f` over the records.
fn array1<'py, T: numpy::Element>(
    py: Python<'py>,
    r: &[CycleRecord],
    f: &fn(&CycleRecord) -> T,
) -> Bound<'py, numpy::PyArray1<T>> {
    Array1::from(r.iter().map(f).collect::<Vec<_>>()).into_pyarray(py)
}

pub fn records_to_dict<'py>(py: Python<'py>, out: &RunOutput) -> PyResult<Bound<'py, PyDict>> {
    let r = &out.records;
    let d = PyDict::new(py);
    let has_forces = r.first().map(|x| x.has_forces).unwrap_or(false);
    for (name, _, has, column) in &COLUMNS {
        let present = match has {
            Has::All => true,
            Has::Forces => has_forces,
            Has::Path => out.path_metrics,
        };
        if !present {
            continue;
        }
        match column {
            Column::Scalar(f) => d.set_item(name, array1(py, r, f))?,
            Column::Vector(f) => {
                d.set_item(name, to_array2(py, &r.iter().map(f).collect::<Vec<_>>()))?
            }
            Column::Pair(f) => {
                let mut a = numpy::ndarray::Array2::<f64>::zeros((r.len(), 2));
                for (i, x) in r.iter().enumerate() {
                    let [p, q] = f(x);
                    a[(i, 0)] = p;
                    a[(i, 1)] = q;
                }
                d.set_item(name, a.into_pyarray(py))?
            }
            Column::Flag(f) => d.set_item(name, array1(py, r, f))?,
            Column::Count(f) => d.set_item(name, array1(py, r, f))?,
            Column::Derived => {}
        }
    }
    match out.summary.fault {
        None => d.set_item("fault", py.None())?,
        Some(f) => {
            let fd = PyDict::new(py);
            fd.set_item("cause", f.cause.name())?;
            fd.set_item("message", f.error.to_string())?;
            // The cycle the fault arose in (a run may go on with its safe stop).
            let at = r.iter().find(|x| x.fault.is_some()).or(r.last());
            fd.set_item("time", at.map(|x| x.t).unwrap_or(0.0))?;
            fd.set_item("index", at.map(|x| x.index).unwrap_or(0))?;
            d.set_item("fault", fd)?;
        }
    }
    let mut acc = IaeAccumulator::new();
    r.iter().for_each(|x| acc.add(x));
    let s = acc.summary();
    d.set_item("metrics", metrics_dict(py, &s, out.path_metrics)?)?;
    d.set_item("metric_cycles", s.samples)?;
    if out.path_metrics {
        d.set_item("path_metric_cycles", s.path_samples)?;
    }
    Ok(d)
}

/// The metrics of `Run.iae()` (SI): each column, and its `_max` and `_rms`;
/// the true contour columns only where the run computed them.
pub fn metrics_dict<'py>(
    py: Python<'py>,
    s: &IaeSummary,
    path_metrics: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let metrics = PyDict::new(py);
    for (suffix, c) in [("", s.iae), ("_max", s.max), ("_rms", s.rms)] {
        metrics.set_item(format!("tracking_z{suffix}"), c.tracking_z)?;
        metrics.set_item(format!("tracking_ab{suffix}"), c.tracking_ab)?;
        metrics.set_item(format!("contour_z{suffix}"), c.contour_z)?;
        metrics.set_item(format!("contour_ab{suffix}"), c.contour_ab)?;
        metrics.set_item(format!("leg_position{suffix}"), c.leg_position)?;
        metrics.set_item(format!("leg_contour{suffix}"), c.leg_contour)?;
        if path_metrics {
            metrics.set_item(format!("path_distance_z{suffix}"), c.path_distance_z)?;
            metrics.set_item(format!("path_distance_ab{suffix}"), c.path_distance_ab)?;
        }
    }
    Ok(metrics)
}
