//! `rps3._rps3._simulate`: one closed-loop run. Python keyword arguments
//! become a core [`Scenario`] (names, validation and wiring are the core's);
//! the run goes with the GIL released and Ctrl-C checked every few hundred
//! cycles; the records come back as numpy arrays.

use crate::errors::to_py;
use crate::machine::PyMachine;
use crate::settings::PySettings;
use crate::trajectory::PyTrajectory;
use nalgebra::Vector3;
use numpy::ndarray::Array2;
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

/// One array of a run as the run writes it: each cycle's values appended
/// to the buffer that becomes the numpy array (moved, not copied).
enum Buffer {
    /// Row-major floats, `width` per cycle.
    Float {
        data: Vec<f64>,
        width: usize,
    },
    Flag(Vec<bool>),
    Count(Vec<u32>),
}

impl Buffer {
    fn into_py<'py>(self, py: Python<'py>, rows: usize) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Buffer::Float { data, width: 1 } => data.into_pyarray(py).into_any(),
            Buffer::Float { data, width } => Array2::from_shape_vec((rows, width), data)
                .map_err(|e| crate::errors::Rps3Error::new_err(format!("run arrays: {e}")))?
                .into_pyarray(py)
                .into_any(),
            Buffer::Flag(v) => v.into_pyarray(py).into_any(),
            Buffer::Count(v) => v.into_pyarray(py).into_any(),
        })
    }
}

/// The true full pose `(x, y, z, α, β, γ)` of each cycle's true pose under
/// the truth model, and whether it is that cycle's: where forward
/// kinematics of the true lengths failed (or the full pose cannot be
/// formed) the row repeats the last valid one (before any: the desired
/// pose's) and the mask is false, so the array stays finite and says so.
struct FullPoses {
    machine: Machine,
    truth: AnyModel,
    last: Option<[f64; 6]>,
    rows: Vec<f64>,
    valid: Vec<bool>,
}

impl FullPoses {
    fn push(&mut self, r: &CycleRecord) {
        let full = |q| self.truth.full_coordinates(&self.machine, q).ok();
        let this = r.pose_true_valid.then(|| full(&r.pose_true)).flatten();
        let row = match (this, self.last) {
            (Some(p), _) => p,
            (None, Some(p)) => p,
            (None, None) => full(&r.pose_desired).unwrap_or([0.0; 6]),
        };
        self.last = Some(row);
        self.rows.extend_from_slice(&row);
        self.valid.push(this.is_some());
    }
}

/// A run's IAE metrics and the cycle its fault arose in, from its records
/// (what `simulate` and every `sweep` row report).
pub struct Tally {
    pub iae: IaeAccumulator,
    /// `(t, index)` of the first record with a fault, and of the last record.
    fault_at: Option<(f64, u64)>,
    last_at: Option<(f64, u64)>,
}

impl Tally {
    pub fn new() -> Self {
        Self {
            iae: IaeAccumulator::new(),
            fault_at: None,
            last_at: None,
        }
    }

    pub fn add(&mut self, r: &CycleRecord) {
        self.iae.add(r);
        let at = (r.t, r.index);
        if r.fault.is_some() && self.fault_at.is_none() {
            self.fault_at = Some(at);
        }
        self.last_at = Some(at);
    }

    /// `(t, index)` of the cycle a fault arose in (a run may go on with its
    /// safe stop): the first faulted record, else the last one.
    pub fn fault_cycle(&self) -> (f64, u64) {
        self.fault_at.or(self.last_at).unwrap_or((0.0, 0))
    }
}

/// Writes every cycle's values straight into the arrays Python receives
/// (the columns of [`COLUMNS`] a run has), keeps the IAE metrics and the
/// fault's cycle, and checks for Ctrl-C.
pub struct Recorder {
    /// The buffer of each of [`COLUMNS`] the run has, by its index there.
    columns: [Option<Buffer>; COLUMNS.len()],
    full_poses: Option<FullPoses>,
    tally: Tally,
    rows: usize,
    pub interrupt: crate::interrupt::Interrupt,
}

impl Recorder {
    /// The columns a run of `s` has, each with room for its most cycles.
    pub fn new<T: rps3_sim::trajectory::Trajectory>(s: &Scenario<T>) -> Self {
        let cycles = usize::try_from(s.cycles()).unwrap_or(0).saturating_add(1);
        let columns = COLUMNS.map(|(_, _, has, column)| {
            let present = match has {
                Has::All => true,
                Has::Forces => s.has_forces(),
                Has::Path => s.path_metrics,
            };
            let float = |width: usize| Buffer::Float {
                data: Vec::with_capacity(cycles * width),
                width,
            };
            match column {
                _ if !present => None,
                Column::Scalar => Some(float(1)),
                Column::Pair => Some(float(2)),
                Column::Vector => Some(float(3)),
                Column::Flag => Some(Buffer::Flag(Vec::with_capacity(cycles))),
                Column::Count => Some(Buffer::Count(Vec::with_capacity(cycles))),
                Column::Derived => None,
            }
        });
        let full_poses = s.path_metrics.then(|| FullPoses {
            machine: s.true_machine.unwrap_or(s.machine),
            truth: s.truth,
            last: None,
            rows: Vec::with_capacity(cycles * 6),
            valid: Vec::with_capacity(cycles),
        });
        Self {
            columns,
            full_poses,
            tally: Tally::new(),
            rows: 0,
            // A cycle is about a microsecond (milliseconds with a fine
            // max_step): the clock every 16.
            interrupt: crate::interrupt::Interrupt::new(16),
        }
    }
}

impl Sink for Recorder {
    fn record(&mut self, record: &CycleRecord) -> bool {
        write_columns(record, &mut self.columns);
        if let Some(p) = &mut self.full_poses {
            p.push(record);
        }
        self.tally.add(record);
        self.rows += 1;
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
/// its `[rig]` drive chain), the plant built as `true_machine` when one is
/// given (the truth then defaults to its model): the trajectory names
/// itself when it is a thesis one, so its table is the default preset.
pub fn scenario(
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
    true_machine: Option<&PyMachine>,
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
        rps3_sim::scenario::Drives {
            rig: machine.rig,
            velocity: machine.velocity_drive,
        },
    )
    .map_err(|e| match (e, s.dt) {
        // The core's range check, with the range and the value in the message.
        (Error::InvalidParameter { name: "dt" }, Some(dt)) => crate::errors::argument(format!(
            "dt must be finite and lie in [{MIN_DT}, {MAX_DT}] s, got {dt} s"
        )),
        (e, _) => to_py(e, Some("simulation")),
    })
    .and_then(|mut sc| {
        if let Some(t) = true_machine {
            sc.true_machine = Some(t.inner);
            if s.truth.is_none() {
                sc.truth = t.model;
            }
            sc.validate().map_err(|e| to_py(e, Some("simulation")))?;
        }
        Ok(sc)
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
#[pyo3(signature = (machine, trajectory, settings, true_machine=None))]
pub fn _check_scenario<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
    true_machine: Option<PyRef<'py, PyMachine>>,
) -> PyResult<(u64, Bound<'py, PyDict>)> {
    let s = scenario(machine, trajectory, settings, true_machine.as_deref())?;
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
#[pyo3(signature = (machine, trajectory, settings, mcap=None, metadata=None, max_cycles=u64::MAX, true_machine=None))]
#[allow(clippy::too_many_arguments)]
pub fn _simulate<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
    mcap: Option<String>,
    metadata: Option<String>,
    max_cycles: u64,
    true_machine: Option<PyRef<'py, PyMachine>>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario(machine, trajectory, settings, true_machine.as_deref())?;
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
        let mut rec = Recorder::new(&s);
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
    let d = run_dict(py, rec, &summary, s.path_metrics)?;
    d.set_item("truth", crate::machine::model_name(&s.truth))?;
    Ok(d)
}

/// The shape of one array of a run.
#[derive(Clone, Copy, PartialEq)]
enum Column {
    /// (N,) floats.
    Scalar,
    /// (N, 3) floats.
    Vector,
    /// (N, 2) floats.
    Pair,
    /// (N,) bools.
    Flag,
    /// (N,) counts.
    Count,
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

/// One cycle's value of an array, appended to its buffer.
trait Value {
    fn append(self, buffer: &mut Buffer);
}

impl Value for f64 {
    #[inline]
    fn append(self, buffer: &mut Buffer) {
        if let Buffer::Float { data, .. } = buffer {
            data.push(self);
        }
    }
}

impl Value for [f64; 2] {
    #[inline]
    fn append(self, buffer: &mut Buffer) {
        if let Buffer::Float { data, .. } = buffer {
            data.extend_from_slice(&self);
        }
    }
}

impl Value for Vector3<f64> {
    #[inline]
    fn append(self, buffer: &mut Buffer) {
        if let Buffer::Float { data, .. } = buffer {
            data.extend_from_slice(self.as_slice());
        }
    }
}

impl Value for bool {
    #[inline]
    fn append(self, buffer: &mut Buffer) {
        if let Buffer::Flag(v) = buffer {
            v.push(self);
        }
    }
}

impl Value for u32 {
    #[inline]
    fn append(self, buffer: &mut Buffer) {
        if let Buffer::Count(v) = buffer {
            v.push(self);
        }
    }
}

impl Value for () {
    #[inline]
    fn append(self, _: &mut Buffer) {}
}

/// The one list of a run's arrays, written once: [`COLUMNS`] (name, what it
/// holds, which runs have it, its shape) and `write_columns`, which appends
/// a record's value of each array the run has. Each value's expression is
/// compiled in place, where a table of function pointers made every array
/// of every cycle an indirect call.
macro_rules! run_columns {
    ($( ($name:literal, $doc:literal, $has:ident, $shape:ident(|$x:ident| $value:expr)), )*) => {
        /// Every array of a run: name, what it holds (SI), which runs have
        /// it, and its shape. `rps3.Run` takes its arrays from it
        /// (`rps3._rps3.RUN_ARRAYS`).
        const COLUMNS: [(&str, &str, Has, Column); [$($name),*].len()] =
            [$(($name, $doc, Has::$has, Column::$shape)),*];

        /// Append `record`'s values to the buffers (by [`COLUMNS`]' index;
        /// `None`: an array this run has not).
        #[inline]
        fn write_columns(record: &CycleRecord, buffers: &mut [Option<Buffer>; COLUMNS.len()]) {
            let mut slots = buffers.iter_mut();
            $(
                if let Some(Some(buffer)) = slots.next() {
                    let $x = record;
                    Value::append($value, buffer);
                }
            )*
        }
    };
}

run_columns! {
        ("t", "time, s (N,)", All, Scalar(|x| x.t)),
        ("pose_desired", "desired pose q_d (z, α, β)", All, Vector(|x| x.pose_desired.to_vector())),
        ("velocity_desired", "desired rate q̇_d", All, Vector(|x| x.velocity_desired)),
        ("pose_actual", "pose from forward kinematics of the measured lengths", All, Vector(|x| x.pose_actual.to_vector())),
        ("pose_true", "true full pose (x, y, z, α, β, γ) of the plant's lengths under the truth model (N, 6)", Path, Derived(|_x| ())),
        ("pose_true_valid", "whether pose_true is its cycle's: false where forward kinematics of the true lengths failed (the row repeats the last valid pose) (N,)", Path, Derived(|_x| ())),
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
}

/// The names and descriptions of a run's arrays, in order.
pub fn run_arrays() -> Vec<(&'static str, &'static str)> {
    COLUMNS.iter().map(|(n, d, _, _)| (*n, *d)).collect()
}

/// The dict `rps3.Run` is made from: the recorded arrays, the fault and
/// the IAE metrics.
fn run_dict<'py>(
    py: Python<'py>,
    rec: Recorder,
    summary: &RunSummary,
    path_metrics: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows = rec.rows;
    for ((name, ..), buffer) in COLUMNS.iter().zip(rec.columns) {
        if let Some(buffer) = buffer {
            d.set_item(name, buffer.into_py(py, rows)?)?;
        }
    }
    if let Some(p) = rec.full_poses {
        let rows6 = Buffer::Float {
            data: p.rows,
            width: 6,
        };
        d.set_item("pose_true", rows6.into_py(py, rows)?)?;
        d.set_item("pose_true_valid", Buffer::Flag(p.valid).into_py(py, rows)?)?;
    }
    match summary.fault {
        None => d.set_item("fault", py.None())?,
        Some(f) => {
            let fd = PyDict::new(py);
            fd.set_item("cause", f.cause.name())?;
            fd.set_item("message", f.error.to_string())?;
            // The cycle the fault arose in (a run may go on with its safe stop).
            let (t, index) = rec.tally.fault_cycle();
            fd.set_item("time", t)?;
            fd.set_item("index", index)?;
            d.set_item("fault", fd)?;
        }
    }
    let s = rec.tally.iae.summary();
    d.set_item("metrics", metrics_dict(py, &s, path_metrics)?)?;
    d.set_item("metric_cycles", s.samples)?;
    if path_metrics {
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
