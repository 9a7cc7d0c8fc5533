//! `rps3._rps3._simulate`: one closed-loop run of any controller, with the
//! GIL released and Ctrl-C checked every few hundred cycles; the records come
//! back as numpy arrays.

use crate::convert::to_array2;
use crate::errors::{py_err, to_py};
use crate::machine::PyMachine;
use crate::trajectory::PyTrajectory;
use nalgebra::{Matrix3, Vector3};
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rps3_core::actuator::{LegTransferFunction, MotorScrewParams};
use rps3_core::control::{
    presets, ComputedTorqueController, ContourGains, Controller, ForceConfig, ForceGains, ForceLaw,
    ForceProfile, HybridConfig, HybridController, HybridGains, PidGains, PositionConfig,
    PositionController, PositionLaw, Precompensation,
};
use rps3_core::dynamics::ContactSurface;
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::{pose_z_axis, ForwardOptions, KinematicModel, ThesisModel};
use rps3_core::record::{McapRecorder, RunInfo};
use rps3_core::sim::{
    ArxPlant, CycleRecord, IaeAccumulator, Plant, RigidBodyPlant, RigidPlantOptions, RunSummary,
    Sensor, SimulationOptions, Simulator, Sink,
};
use rps3_core::trajectory::ThesisTrajectory;
use rps3_core::Machine;
use std::path::Path;

/// Every controller name `simulate` accepts.
pub const CONTROLLERS: [&str; 9] = [
    "open_loop",
    "pid",
    "ccs",
    "ccpm",
    "fc",
    "fc_ccs",
    "fc_ccpm",
    "hybrid",
    "hybrid_ccs",
];

/// Options `simulate` accepts (keyword arguments), with their meaning.
pub const OPTIONS: [&str; 23] = [
    "truth",
    "quantization",
    "noise_std",
    "seed",
    "delay",
    "fk_tolerance",
    "fk_max_iterations",
    "leg_slowdown",
    "precompensation",
    "max_command",
    "drive",
    "payload_mass",
    "payload_inertia",
    "leg_friction",
    "max_force",
    "max_step",
    "contact_stiffness",
    "contact_force",
    "force_ramp",
    "contact_offset",
    "record_every",
    "mcap",
    "metadata",
];

/// Collects records; checks for Ctrl-C.
struct Recorder {
    records: Vec<CycleRecord>,
    interrupted: bool,
}

impl Sink for Recorder {
    fn record(&mut self, record: &CycleRecord) -> bool {
        self.records.push(*record);
        if self.records.len().is_multiple_of(256)
            && Python::attach(|py| py.check_signals()).is_err()
        {
            self.interrupted = true;
            return false;
        }
        true
    }
}

struct Opts<'a, 'py> {
    d: Option<&'a Bound<'py, PyDict>>,
}

impl<'py> Opts<'_, 'py> {
    fn get<T: for<'a> FromPyObject<'a, 'py>>(&self, key: &str) -> PyResult<Option<T>> {
        match self.d {
            None => Ok(None),
            Some(d) => match d.get_item(key)? {
                None => Ok(None),
                Some(v) if v.is_none() => Ok(None),
                Some(v) => v.extract::<T>().map(Some).map_err(|e| {
                    PyTypeError::new_err(format!("option {key}: {}", Into::<PyErr>::into(e)))
                }),
            },
        }
    }

    fn f64_or(&self, key: &str, default: f64) -> PyResult<f64> {
        let v = self.get::<f64>(key)?.unwrap_or(default);
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{key} must be finite, got {v}"
            )));
        }
        Ok(v)
    }

    fn non_negative(&self, key: &str, default: f64) -> PyResult<f64> {
        let v = self.f64_or(key, default)?;
        if v < 0.0 {
            return Err(PyValueError::new_err(format!(
                "{key} must be non-negative, got {v}"
            )));
        }
        Ok(v)
    }
}

fn position_law(name: &str) -> Option<PositionLaw> {
    Some(match name {
        "open_loop" => PositionLaw::OpenLoop,
        "pid" => PositionLaw::Uncoupled,
        "ccs" => PositionLaw::Ccs,
        "ccpm" => PositionLaw::Ccpm,
        _ => return None,
    })
}

fn force_law(name: &str) -> Option<ForceLaw> {
    Some(match name {
        "fc" => ForceLaw::Fc,
        "fc_ccs" => ForceLaw::FcCcs,
        "fc_ccpm" => ForceLaw::FcCcpm,
        _ => return None,
    })
}

/// The thesis trajectory whose table applies (user trajectories: the circle's).
fn table_trajectory(t: &PyTrajectory) -> ThesisTrajectory {
    t.thesis().unwrap_or(ThesisTrajectory::Trajectory2)
}

fn vec3_opt(v: Option<Vec<f64>>, key: &str, default: Vector3<f64>) -> PyResult<Vector3<f64>> {
    match v {
        None => Ok(default),
        Some(x) if x.len() == 1 => Ok(Vector3::new(x[0], x[0], x[0])),
        Some(x) if x.len() == 3 => Ok(Vector3::new(x[0], x[1], x[2])),
        Some(_) => Err(PyValueError::new_err(format!(
            "{key} must be a number or 3 numbers"
        ))),
    }
}

fn gains_get(g: Option<&Bound<'_, PyDict>>, key: &str, default: f64) -> PyResult<f64> {
    Opts { d: g }.f64_or(key, default)
}

fn check_keys(d: Option<&Bound<'_, PyDict>>, allowed: &[&str], what: &str) -> PyResult<()> {
    if let Some(d) = d {
        for k in d.keys() {
            let k: String = k.extract()?;
            if !allowed.contains(&k.as_str()) {
                return Err(PyTypeError::new_err(format!(
                    "unexpected {what} {k:?}; accepted: {}",
                    allowed.join(", ")
                )));
            }
        }
    }
    Ok(())
}

pub const POSITION_GAINS: [&str; 8] = [
    "kp",
    "ki",
    "kd",
    "contour_kp",
    "contour_ki",
    "precomp_kp",
    "precomp_ki",
    "ff1",
];
pub const FORCE_GAINS: [&str; 6] = [
    "kp",
    "kv",
    "contour_kp",
    "contour_ki",
    "precomp_kp",
    "precomp_ki",
];
pub const HYBRID_GAINS: [&str; 7] = ["md", "kp", "kv", "kw", "ki", "contour_kp", "contour_ki"];

fn position_gains(
    g: Option<&Bound<'_, PyDict>>,
    preset: ContourGains,
    max_command: f64,
) -> PyResult<ContourGains> {
    check_keys(g, &POSITION_GAINS, "gain")?;
    let p = preset.position;
    let c = preset.contour;
    let mut position = PidGains::new(
        gains_get(g, "kp", p.kp)?,
        gains_get(g, "ki", p.ki)?,
        gains_get(g, "kd", p.kd)?,
    )
    .with_max_output(max_command);
    position.ff1 = gains_get(g, "ff1", p.ff1)?;
    let contour = PidGains::new(
        gains_get(g, "contour_kp", c.kp)?,
        gains_get(g, "contour_ki", c.ki)?,
        0.0,
    )
    .with_max_output(max_command);
    Ok(ContourGains {
        position,
        contour,
        precompensation_p: gains_get(g, "precomp_kp", preset.precompensation_p)?,
        precompensation_i: gains_get(g, "precomp_ki", preset.precompensation_i)?,
    })
}

fn force_gains(g: Option<&Bound<'_, PyDict>>, p: ForceGains) -> PyResult<ForceGains> {
    check_keys(g, &FORCE_GAINS, "gain")?;
    Ok(ForceGains {
        kp: gains_get(g, "kp", p.kp)?,
        kv: gains_get(g, "kv", p.kv)?,
        contour_p: gains_get(g, "contour_kp", p.contour_p)?,
        contour_i: gains_get(g, "contour_ki", p.contour_i)?,
        precompensation_p: gains_get(g, "precomp_kp", p.precompensation_p)?,
        precompensation_i: gains_get(g, "precomp_ki", p.precompensation_i)?,
    })
}

/// Default hybrid gains; `hybrid_ccs` adds a contour PI on α and β.
pub fn hybrid_preset(ccs: bool) -> HybridGains {
    let mut g = HybridGains::default();
    if ccs {
        g.contour_p = Vector3::new(0.0, 200.0, 200.0);
        g.contour_i = Vector3::new(0.0, 100.0, 100.0);
    }
    g
}

fn hybrid_gains(g: Option<&Bound<'_, PyDict>>, p: HybridGains) -> PyResult<HybridGains> {
    check_keys(g, &HYBRID_GAINS, "gain")?;
    let o = Opts { d: g };
    Ok(HybridGains {
        md: vec3_opt(o.get("md")?, "md", p.md)?,
        kp: vec3_opt(o.get("kp")?, "kp", p.kp)?,
        kv: vec3_opt(o.get("kv")?, "kv", p.kv)?,
        kw: o.f64_or("kw", p.kw)?,
        ki: o.f64_or("ki", p.ki)?,
        contour_p: vec3_opt(o.get("contour_kp")?, "contour_kp", p.contour_p)?,
        contour_i: vec3_opt(o.get("contour_ki")?, "contour_ki", p.contour_i)?,
    })
}

/// The gains `simulate` uses when `gains=None`, as a dict (SI).
#[pyfunction]
pub fn _preset<'py>(
    py: Python<'py>,
    trajectory: &PyTrajectory,
    controller: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t = table_trajectory(trajectory);
    if let Some(law) = position_law(controller) {
        let g = presets::position_preset(t, law);
        d.set_item("table", presets::table_name(t, law))?;
        d.set_item("kp", g.position.kp)?;
        d.set_item("ki", g.position.ki)?;
        d.set_item("kd", g.position.kd)?;
        d.set_item("ff1", g.position.ff1)?;
        d.set_item("contour_kp", g.contour.kp)?;
        d.set_item("contour_ki", g.contour.ki)?;
        d.set_item("precomp_kp", g.precompensation_p)?;
        d.set_item("precomp_ki", g.precompensation_i)?;
    } else if let Some(law) = force_law(controller) {
        let g = presets::force_preset(t, law);
        d.set_item("table", presets::force_table_name(t))?;
        d.set_item("kp", g.kp)?;
        d.set_item("kv", g.kv)?;
        d.set_item("contour_kp", g.contour_p)?;
        d.set_item("contour_ki", g.contour_i)?;
        d.set_item("precomp_kp", g.precompensation_p)?;
        d.set_item("precomp_ki", g.precompensation_i)?;
    } else if controller == "hybrid" || controller == "hybrid_ccs" {
        let g = hybrid_preset(controller == "hybrid_ccs");
        let v = |x: Vector3<f64>| (x[0], x[1], x[2]);
        d.set_item("table", "none (project defaults)")?;
        d.set_item("md", v(g.md))?;
        d.set_item("kp", v(g.kp))?;
        d.set_item("kv", v(g.kv))?;
        d.set_item("kw", g.kw)?;
        d.set_item("ki", g.ki)?;
        d.set_item("contour_kp", v(g.contour_p))?;
        d.set_item("contour_ki", v(g.contour_i))?;
    } else {
        return Err(unknown_controller(controller));
    }
    Ok(d)
}

fn unknown_controller(name: &str) -> PyErr {
    PyValueError::new_err(format!(
        "unknown controller {name:?}; known: {}",
        CONTROLLERS.join(", ")
    ))
}

pub struct RunOutput {
    pub records: Vec<CycleRecord>,
    pub summary: RunSummary,
    pub interrupted: bool,
}

/// Where and how to log the run, if at all.
pub struct LogRequest {
    pub path: String,
    pub controller: String,
    pub run_json: String,
}

#[allow(clippy::too_many_arguments)]
fn run<C: Controller + Send, P: Plant + Send>(
    py: Python<'_>,
    machine: &Machine,
    controller: C,
    plant: P,
    trajectory: &PyTrajectory,
    options: SimulationOptions,
    log: Option<&LogRequest>,
    forces: bool,
    model: AnyModel,
) -> PyResult<RunOutput> {
    // Open the log first: an unwritable path fails before any work.
    let mut recorder = match log {
        None => None,
        Some(l) => {
            let info = RunInfo {
                machine,
                controller: &l.controller,
                trajectory: &trajectory.name,
                dt: options.dt,
                run_json: &l.run_json,
                forces,
                extra: &[],
            };
            Some(
                McapRecorder::create(Path::new(&l.path), &info)
                    .map_err(|e| PyOSError::new_err(e.message))?,
            )
        }
    };
    let result = trajectory
        .with(|t| {
            let cycles = ((t.duration() / options.dt) as usize)
                .saturating_add(2)
                .min(50_000_000);
            py.detach(|| {
                let mut sim = Simulator::new(machine, model, controller, plant, t, options)?;
                let mut rec = Recorder {
                    records: Vec::with_capacity(cycles),
                    interrupted: false,
                };
                let summary = match recorder.as_mut() {
                    Some(r) => sim.run(&mut (&mut rec, r)),
                    None => sim.run(&mut rec),
                };
                Ok::<_, rps3_core::Error>((rec, summary))
            })
        })
        .map_err(py_err)?;
    // Finish the log whatever happened, so the file is valid up to here.
    let finished = recorder.map(|r| r.finish());
    let (rec, summary) = result.map_err(|e| to_py(e, Some("simulation start")))?;
    if let Some(Err(e)) = finished {
        return Err(PyOSError::new_err(format!(
            "MCAP log {}: {}",
            log.map(|l| l.path.as_str()).unwrap_or(""),
            e.message
        )));
    }
    Ok(RunOutput {
        records: rec.records,
        summary,
        interrupted: rec.interrupted,
    })
}

/// One closed-loop run. Returns a dict of arrays (see `rps3.Run`).
#[pyfunction]
#[pyo3(signature = (machine, trajectory, controller, dt, gains=None, options=None))]
pub fn _simulate<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    controller: &str,
    dt: f64,
    gains: Option<Bound<'py, PyDict>>,
    options: Option<Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(crate::errors::Rps3Error::new_err(format!(
            "dt must be positive and finite, got {dt} s"
        )));
    }
    if !(1e-4..=0.1).contains(&dt) {
        return Err(crate::errors::Rps3Error::new_err(format!(
            "dt must lie in [1e-4, 0.1] s, got {dt} s"
        )));
    }
    check_keys(options.as_ref(), &OPTIONS, "option")?;
    let o = Opts {
        d: options.as_ref(),
    };
    let m = machine.inner;
    let quantization = o.get::<f64>("quantization")?;
    if let Some(q) = quantization {
        if !(q.is_finite() && q > 0.0) {
            return Err(PyValueError::new_err(
                "quantization must be positive (m), e.g. 1e-6",
            ));
        }
    }
    let noise = o.non_negative("noise_std", 0.0)?;
    let seed = o.get::<u64>("seed")?.unwrap_or(0);
    let delay = o.get::<usize>("delay")?.unwrap_or(0);
    if delay > rps3_core::sim::simulator::MAX_DELAY {
        return Err(PyValueError::new_err(format!(
            "delay must be at most {} periods",
            rps3_core::sim::simulator::MAX_DELAY
        )));
    }
    let sim_options = SimulationOptions {
        dt,
        sensor: Sensor::new(quantization, noise, seed),
        delay,
    };
    let forward = ForwardOptions {
        tolerance: o.non_negative("fk_tolerance", ForwardOptions::default().tolerance)?,
        max_iterations: o
            .get::<u32>("fk_max_iterations")?
            .unwrap_or(ForwardOptions::default().max_iterations),
        ..Default::default()
    };
    let table = table_trajectory(trajectory);
    let g = gains.as_ref();
    let log = match o.get::<String>("mcap")? {
        None => None,
        Some(path) => Some(LogRequest {
            path,
            controller: controller.to_string(),
            run_json: o
                .get::<String>("metadata")?
                .unwrap_or_else(|| "{}".to_string()),
        }),
    };
    let out = if let Some(law) = position_law(controller) {
        let max_command = o.f64_or("max_command", presets::MAX_COMMAND)?;
        let mut cfg = PositionConfig::new(
            law,
            position_gains(g, presets::position_preset(table, law), max_command)?,
        );
        cfg.dt = dt;
        cfg.max_command = max_command;
        cfg.forward = forward;
        cfg.precompensation = match o.get::<String>("precompensation")?.as_deref() {
            None | Some("pose") => Precompensation::Pose,
            Some("leg_euler") => Precompensation::LegEuler,
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "precompensation must be 'pose' or 'leg_euler', got {other:?}"
                )))
            }
        };
        let c = PositionController::new(machine.model, cfg).map_err(py_err)?;
        let slow = vec3_opt(
            o.get("leg_slowdown")?,
            "leg_slowdown",
            Vector3::new(1.0, 1.0, 1.0),
        )?;
        if !slow.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(PyValueError::new_err(
                "leg_slowdown factors must be positive",
            ));
        }
        let tf = LegTransferFunction::thesis();
        let plant = ArxPlant::new(
            [tf.slowed(slow[0]), tf.slowed(slow[1]), tf.slowed(slow[2])],
            dt,
        )
        .map_err(py_err)?;
        run(
            py,
            &m,
            c,
            plant,
            trajectory,
            sim_options,
            log.as_ref(),
            false,
            machine.model,
        )?
    } else {
        if !matches!(machine.model, AnyModel::Thesis(_)) {
            return Err(PyValueError::new_err(
                "force and hybrid control use the thesis model's dynamics: use a machine with model='thesis'",
            ));
        }
        let drive = o.get::<String>("drive")?;
        let mut plant_opts = match drive.as_deref() {
            None | Some("ideal") => RigidPlantOptions::ideal(m),
            Some("motor") => RigidPlantOptions::motor(m, MotorScrewParams::thesis()),
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "drive must be 'ideal' or 'motor', got {other:?}"
                )))
            }
        };
        let payload = o.non_negative("payload_mass", 0.0)?;
        let payload_i = o.non_negative("payload_inertia", 0.0)?;
        plant_opts.machine = m.with_payload(payload, Matrix3::from_diagonal_element(payload_i));
        plant_opts.leg_friction = o.non_negative("leg_friction", 0.0)?;
        if let Some(h) = o.get::<f64>("max_step")? {
            plant_opts.max_step = h;
        }
        let max_force = o.f64_or("max_force", 500.0)?;
        if let Some(law) = force_law(controller) {
            let mut cfg = ForceConfig::new(law, force_gains(g, presets::force_preset(table, law))?);
            cfg.dt = dt;
            cfg.max_force = max_force;
            cfg.forward = forward;
            let c = ComputedTorqueController::new(ThesisModel, cfg).map_err(py_err)?;
            let plant = RigidBodyPlant::new(plant_opts).map_err(py_err)?;
            run(
                py,
                &m,
                c,
                plant,
                trajectory,
                sim_options,
                log.as_ref(),
                true,
                AnyModel::Thesis(ThesisModel),
            )?
        } else if controller == "hybrid" || controller == "hybrid_ccs" {
            let start = trajectory.with(|t| t.sample(0.0).q).map_err(py_err)?;
            let offset = o.f64_or("contact_offset", 0.0)?;
            let stiffness = o.f64_or("contact_stiffness", 2e4)?;
            let rest = start + pose_z_axis() * offset;
            plant_opts.contact =
                Some(ContactSurface::new(pose_z_axis(), rest, stiffness).map_err(py_err)?);
            let force = o.f64_or("contact_force", 20.0)?;
            let ramp = o.non_negative("force_ramp", 0.5)?;
            let profile = if ramp > 0.0 {
                ForceProfile::Ramp {
                    force,
                    duration: ramp,
                }
            } else {
                ForceProfile::Constant(force)
            };
            let gains = hybrid_gains(g, hybrid_preset(controller == "hybrid_ccs"))?;
            let mut cfg = HybridConfig::new(gains, pose_z_axis(), profile);
            cfg.dt = dt;
            cfg.max_force = max_force;
            cfg.forward = forward;
            let c = HybridController::new(ThesisModel, cfg).map_err(py_err)?;
            let plant = RigidBodyPlant::new(plant_opts).map_err(py_err)?;
            run(
                py,
                &m,
                c,
                plant,
                trajectory,
                sim_options,
                log.as_ref(),
                true,
                AnyModel::Thesis(ThesisModel),
            )?
        } else {
            return Err(unknown_controller(controller));
        }
    };
    if out.interrupted {
        return Err(PyKeyboardInterrupt::new_err("simulation interrupted"));
    }
    let truth = crate::machine::model_by_name(
        o.get::<String>("truth")?
            .as_deref()
            .or(Some(crate::machine::model_name(&machine.model))),
    )?;
    let d = records_to_dict(py, &out)?;
    d.set_item(
        "pose_true",
        crate::convert::to_array2_rows(py, &true_poses(&m, &truth, &out.records), 6),
    )?;
    d.set_item("truth", crate::machine::model_name(&truth))?;
    Ok(d)
}

/// Full poses (x, y, z, α, β, γ) of the true leg lengths under `truth`, by
/// warm-started forward kinematics; a sample where it fails repeats the last
/// good pose (it never happens for lengths a plant produced from a feasible start).
fn true_poses(m: &Machine, truth: &AnyModel, records: &[CycleRecord]) -> Vec<[f64; 6]> {
    let opts = ForwardOptions {
        check_stroke: false,
        ..Default::default()
    };
    let mut guess = records
        .first()
        .map(|r| r.pose_desired)
        .unwrap_or_else(|| m.home_pose());
    let mut last = [0.0; 6];
    records
        .iter()
        .map(|r| {
            if let Ok(s) = truth.forward(m, &r.lengths_true, &guess, &opts) {
                guess = s.pose;
                if let Ok(fp) = truth.full_pose(m, &s.pose) {
                    last = fp.as_array();
                }
            }
            last
        })
        .collect()
}

pub fn records_to_dict<'py>(py: Python<'py>, out: &RunOutput) -> PyResult<Bound<'py, PyDict>> {
    let r = &out.records;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&CycleRecord) -> Vector3<f64>| {
        to_array2(py, &r.iter().map(f).collect::<Vec<_>>())
    };
    d.set_item(
        "t",
        Array1::from(r.iter().map(|x| x.t).collect::<Vec<_>>()).into_pyarray(py),
    )?;
    d.set_item("pose_desired", col(&|x| x.pose_desired))?;
    d.set_item("velocity_desired", col(&|x| x.velocity_desired))?;
    d.set_item("pose_actual", col(&|x| x.pose_actual))?;
    d.set_item("lengths_reference", col(&|x| x.lengths_reference))?;
    d.set_item("lengths_target", col(&|x| x.lengths_target))?;
    d.set_item("lengths", col(&|x| x.lengths))?;
    d.set_item("lengths_true", col(&|x| x.lengths_true))?;
    d.set_item("command", col(&|x| x.command))?;
    d.set_item("tracking_error", col(&|x| x.tracking_error))?;
    d.set_item("contour_error", col(&|x| x.contour_error))?;
    d.set_item("leg_position_error", col(&|x| x.leg_position_error))?;
    d.set_item("leg_contour_error", col(&|x| x.leg_contour_error))?;
    let has_forces = r.first().map(|x| x.has_forces).unwrap_or(false);
    if has_forces {
        d.set_item("forces", col(&|x| x.forces))?;
        d.set_item("contact_force", col(&|x| x.contact_force))?;
        d.set_item("contact_force_desired", col(&|x| x.contact_force_desired))?;
    }
    d.set_item(
        "saturated",
        Array1::from(r.iter().map(|x| x.saturated).collect::<Vec<_>>()).into_pyarray(py),
    )?;
    d.set_item(
        "fk_iterations",
        Array1::from(r.iter().map(|x| x.fk_iterations).collect::<Vec<_>>()).into_pyarray(py),
    )?;
    match out.summary.fault {
        None => d.set_item("fault", py.None())?,
        Some(f) => {
            let fd = PyDict::new(py);
            fd.set_item("cause", f.cause.name())?;
            fd.set_item("message", f.error.to_string())?;
            let last = r.last();
            fd.set_item("time", last.map(|x| x.t).unwrap_or(0.0))?;
            fd.set_item("index", last.map(|x| x.index).unwrap_or(0))?;
            d.set_item("fault", fd)?;
        }
    }
    let mut acc = IaeAccumulator::new();
    r.iter().for_each(|x| acc.add(x));
    let s = acc.summary();
    let metrics = PyDict::new(py);
    for (suffix, c) in [("", s.iae), ("_max", s.max), ("_rms", s.rms)] {
        metrics.set_item(format!("tracking_z{suffix}"), c.tracking_z)?;
        metrics.set_item(format!("tracking_ab{suffix}"), c.tracking_ab)?;
        metrics.set_item(format!("contour_z{suffix}"), c.contour_z)?;
        metrics.set_item(format!("contour_ab{suffix}"), c.contour_ab)?;
        metrics.set_item(format!("leg_position{suffix}"), c.leg_position)?;
        metrics.set_item(format!("leg_contour{suffix}"), c.leg_contour)?;
    }
    d.set_item("metrics", metrics)?;
    Ok(d)
}
