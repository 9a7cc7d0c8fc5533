//! `rps3._rps3.Machine`: the immutable machine and the vectorized kinematics
//! and dynamics calls. The pure-Python `rps3.Machine` subclasses it and adds
//! input checking, shapes and docstrings.

use crate::convert::{length_rows, pose_rows, rows, to_array2};
use crate::errors::py_err;
use crate::interrupt::batch;
use nalgebra::{Matrix3, Vector3};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rps3_core::bounds;
use rps3_core::dynamics::{self, newton_euler, virtual_work, Wrench};
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{self, ForwardOptions, KinematicModel};
use rps3_core::machine::{Range, THESIS_JOINT_ANGLES_DEG};
use rps3_core::Machine;
use rps3_sim::actuator::RigParameters;
use rps3_sim::machine_file::MachineDescription;
use rps3_sim::scenario::ModelKind;

/// The machine's constant parameters (SI).
#[pyclass(subclass, frozen, module = "rps3._rps3", name = "Machine")]
#[derive(Clone)]
pub struct PyMachine {
    pub inner: Machine,
    /// The drive chain identified for it (the description file's `[rig]`), if any.
    pub rig: Option<RigParameters>,
    /// Its velocity-mode drives (the description file's `[velocity_drive]`), if any.
    pub velocity_drive: Option<rps3_sim::actuator::VelocityDriveParameters>,
    /// The kinematic model (thesis by default; "exact" adds parasitic motion).
    pub model: AnyModel,
}

/// A model by name (the core's `ModelKind`; default the thesis's).
pub fn model_by_name(name: Option<&str>) -> PyResult<AnyModel> {
    let name = name.unwrap_or("thesis");
    name.parse::<ModelKind>()
        .map(ModelKind::model)
        .map_err(|_| {
            crate::errors::argument(format!("model must be 'thesis' or 'exact', got {name:?}"))
        })
}

/// The model's name.
pub fn model_name(m: &AnyModel) -> &'static str {
    ModelKind::of(m).name()
}

fn range(name: &str, v: Option<(f64, f64)>, default: Range) -> PyResult<Range> {
    match v {
        None => Ok(default),
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => Ok(Range::new(lo, hi)),
        Some(_) => Err(crate::errors::argument(format!(
            "{name} must be a finite (min, max) with min < max"
        ))),
    }
}

fn positive(name: &str, v: Option<f64>, default: f64) -> PyResult<f64> {
    match v {
        None => Ok(default),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(crate::errors::argument(format!(
            "{name} must be positive and finite, got {x}"
        ))),
    }
}

/// A machine parameter's error, in the keyword's words.
fn to_py_named(e: rps3_core::Error) -> PyErr {
    crate::errors::to_py(e, Some("machine parameter"))
}

/// A dynamic state within the scale bounds: pose and pose rates.
fn state_in_scale(q: &Pose, qd: &Vector3<f64>) -> Result<(), rps3_core::Error> {
    bounds::pose(q, "q")?;
    bounds::rate(qd, "qd")
}

impl PyMachine {
    /// What its description file holds.
    pub fn description(&self) -> MachineDescription {
        MachineDescription {
            machine: self.inner,
            rig: self.rig,
            velocity_drive: self.velocity_drive,
        }
    }

    /// The dynamics are the thesis model's: refuse them on an exact machine
    /// rather than silently mixing models.
    fn thesis_dynamics(&self) -> PyResult<()> {
        match self.model {
            AnyModel::Thesis(_) => Ok(()),
            AnyModel::Exact(_) => Err(crate::errors::ArgumentError::new_err(
                "the dynamics are the thesis model's (platform centre on the z axis); this machine has \
                 model='exact': use rps3.Machine.thesis() (model='thesis') for dynamics",
            )),
        }
    }
}

#[pymethods]
impl PyMachine {
    /// Write this machine's description file.
    fn _to_file(&self, path: std::path::PathBuf) -> PyResult<()> {
        rps3_sim::machine_file::write(&self.description(), &path)
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
    }

    /// This machine's description as TOML text.
    fn _to_toml(&self) -> String {
        rps3_sim::machine_file::to_toml(&self.description())
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
            && self.rig == other.rig
            && self.velocity_drive == other.velocity_drive
            && self.model == other.model
    }

    #[new]
    #[pyo3(signature = (*, base_radius=None, platform_radius=None, joint_angles=None, stroke=None,
        z_range=None, alpha_range=None, beta_range=None, platform_mass=None, platform_inertia=None,
        upper_mass=None, upper_inertia=None, lower_mass=None, lower_inertia=None, lower_com=None,
        upper_com=None, gravity=None, model=None, description=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        base_radius: Option<f64>,
        platform_radius: Option<f64>,
        joint_angles: Option<(f64, f64, f64)>,
        stroke: Option<(f64, f64)>,
        z_range: Option<(f64, f64)>,
        alpha_range: Option<(f64, f64)>,
        beta_range: Option<(f64, f64)>,
        platform_mass: Option<f64>,
        platform_inertia: Option<(f64, f64, f64)>,
        upper_mass: Option<f64>,
        upper_inertia: Option<f64>,
        lower_mass: Option<f64>,
        lower_inertia: Option<f64>,
        lower_com: Option<f64>,
        upper_com: Option<f64>,
        gravity: Option<f64>,
        model: Option<&str>,
        description: Option<&str>,
    ) -> PyResult<Self> {
        let model = model_by_name(model)?;
        if let Some(text) = description {
            // A machine description (TOML); no other parameter may be given.
            let given = [
                base_radius,
                platform_radius,
                platform_mass,
                upper_mass,
                upper_inertia,
            ]
            .iter()
            .chain([lower_mass, lower_inertia, lower_com, upper_com, gravity].iter())
            .any(|x| x.is_some())
                || joint_angles.is_some()
                || stroke.is_some()
                || z_range.is_some()
                || alpha_range.is_some()
                || beta_range.is_some()
                || platform_inertia.is_some();
            if given {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "description= takes no other machine parameter",
                ));
            }
            let d = rps3_sim::machine_file::from_toml(text)
                .map_err(|e| crate::errors::argument(format!("description: {e}")))?;
            return Ok(Self {
                inner: d.machine,
                rig: d.rig,
                velocity_drive: d.velocity_drive,
                model,
            });
        }
        let mut m = Machine::thesis();
        let rb = positive(
            "base_radius",
            base_radius,
            rps3_core::machine::THESIS_BASE_RADIUS,
        )?;
        let rp = positive(
            "platform_radius",
            platform_radius,
            rps3_core::machine::THESIS_PLATFORM_RADIUS,
        )?;
        let angles = joint_angles.unwrap_or((
            THESIS_JOINT_ANGLES_DEG[0],
            THESIS_JOINT_ANGLES_DEG[1],
            THESIS_JOINT_ANGLES_DEG[2],
        ));
        let angles = [angles.0, angles.1, angles.2];
        if !angles.iter().all(|a| a.is_finite()) {
            return Err(crate::errors::argument(
                "joint_angles must be finite (degrees)",
            ));
        }
        for (i, deg) in angles.iter().enumerate() {
            let (s, c) = deg.to_radians().sin_cos();
            m.base_joint[i] = Vector3::new(rb * c, rb * s, 0.0);
            m.platform_joint[i] = Vector3::new(rp * c, rp * s, 0.0);
        }
        m.revolute_axis = Machine::tangent_axes(&m.base_joint);
        m.limits.stroke = range("stroke", stroke, m.limits.stroke)?;
        m.limits.z = range("z_range", z_range, m.limits.z)?;
        m.limits.alpha = range("alpha_range", alpha_range, m.limits.alpha)?;
        m.limits.beta = range("beta_range", beta_range, m.limits.beta)?;
        let ms = &mut m.mass;
        ms.platform_mass = positive("platform_mass", platform_mass, ms.platform_mass)?;
        if let Some((a, b, c)) = platform_inertia {
            for (n, x) in [("Ixx", a), ("Iyy", b), ("Izz", c)] {
                positive(&format!("platform_inertia {n}"), Some(x), 1.0)?;
            }
            ms.platform_inertia = Matrix3::from_diagonal(&Vector3::new(a, b, c));
        }
        ms.upper_mass = positive("upper_mass", upper_mass, ms.upper_mass)?;
        ms.upper_inertia = positive("upper_inertia", upper_inertia, ms.upper_inertia)?;
        ms.lower_mass = positive("lower_mass", lower_mass, ms.lower_mass)?;
        ms.lower_inertia = positive("lower_inertia", lower_inertia, ms.lower_inertia)?;
        ms.lower_com = positive("lower_com", lower_com, ms.lower_com)?;
        ms.upper_com = positive("upper_com", upper_com, ms.upper_com)?;
        if let Some(g) = gravity {
            if !g.is_finite() || g < 0.0 {
                return Err(crate::errors::argument(
                    "gravity must be finite and non-negative (m/s², along -z)",
                ));
            }
            m.gravity = Vector3::new(0.0, 0.0, -g);
        }
        m.validate().map_err(to_py_named)?;
        Ok(Self {
            inner: m,
            rig: None,
            velocity_drive: None,
            model,
        })
    }

    /// All parameters as a dict (SI units).
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.inner;
        let d = PyDict::new(py);
        d.set_item("base_radius", m.base_joint[0].xy().norm())?;
        d.set_item("platform_radius", m.platform_joint[0].xy().norm())?;
        let ang: Vec<f64> = m
            .base_joint
            .iter()
            .map(|b| b.y.atan2(b.x).to_degrees())
            .collect();
        d.set_item("joint_angles", (ang[0], ang[1], ang[2]))?;
        let l = &m.limits;
        d.set_item("stroke", (l.stroke.min, l.stroke.max))?;
        d.set_item("z_range", (l.z.min, l.z.max))?;
        d.set_item("alpha_range", (l.alpha.min, l.alpha.max))?;
        d.set_item("beta_range", (l.beta.min, l.beta.max))?;
        let s = &m.mass;
        d.set_item("platform_mass", s.platform_mass)?;
        let i = s.platform_inertia;
        d.set_item("platform_inertia", (i[(0, 0)], i[(1, 1)], i[(2, 2)]))?;
        d.set_item("upper_mass", s.upper_mass)?;
        d.set_item("upper_inertia", s.upper_inertia)?;
        d.set_item("lower_mass", s.lower_mass)?;
        d.set_item("lower_inertia", s.lower_inertia)?;
        d.set_item("lower_com", s.lower_com)?;
        d.set_item("upper_com", s.upper_com)?;
        d.set_item("gravity", -m.gravity.z)?;
        let mo = &m.motion;
        let motion = PyDict::new(py);
        for (k, v) in [
            ("leg_speed", mo.leg_speed),
            ("leg_acceleration", mo.leg_acceleration),
            ("leg_jerk", mo.leg_jerk),
            ("z_speed", mo.z_speed),
            ("z_acceleration", mo.z_acceleration),
            ("tilt_speed", mo.tilt_speed),
            ("tilt_acceleration", mo.tilt_acceleration),
            ("z_jerk", mo.z_jerk),
            ("tilt_jerk", mo.tilt_jerk),
        ] {
            motion.set_item(k, v)?;
        }
        d.set_item("motion", motion)?;
        match &self.rig {
            None => d.set_item("rig", py.None())?,
            Some(r) => {
                let rig = PyDict::new(py);
                let per_leg = |f: fn(&rps3_sim::actuator::RigLeg) -> f64| {
                    [f(&r.legs[0]), f(&r.legs[1]), f(&r.legs[2])]
                };
                rig.set_item("command_period", r.card.command_period)?;
                rig.set_item("point_period", r.card.point_period)?;
                rig.set_item("pulse", r.card.pulse)?;
                rig.set_item("max_pulse_rate", r.card.max_pulse_rate)?;
                rig.set_item("delay", per_leg(|l| l.delay))?;
                rig.set_item("frequency", per_leg(|l| l.frequency))?;
                rig.set_item("damping", per_leg(|l| l.damping))?;
                rig.set_item("substep", r.substep)?;
                d.set_item("rig", rig)?;
            }
        }
        match &self.velocity_drive {
            None => d.set_item("velocity_drive", py.None())?,
            Some(v) => {
                let vd = PyDict::new(py);
                vd.set_item("time_constant", v.time_constant)?;
                vd.set_item("max_velocity", v.max_velocity)?;
                d.set_item("velocity_drive", vd)?;
            }
        }
        d.set_item("model", model_name(&self.model))?;
        Ok(d)
    }

    /// The middle of the workspace, (z_mid, 0, 0) (the core's home pose).
    fn home_pose<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        let q = self.inner.home_pose().to_vector();
        numpy::PyArray1::from_vec(py, vec![q[0], q[1], q[2]])
    }

    /// This machine with the identified drive chain `rig` (a dict with the
    /// keys of `parameters()["rig"]`; keys left out keep this machine's
    /// values, and a machine without one needs them all) — or without one
    /// (`rig=None`). Checked as a description file's `[rig]` group is.
    #[pyo3(signature = (rig=None))]
    fn _with_rig(&self, rig: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let Some(d) = rig else {
            return Ok(Self {
                rig: None,
                ..self.clone()
            });
        };
        let values: toml::Table = pythonize::depythonize(d.as_any())
            .map_err(|e| crate::errors::argument(format!("with_rig: {e}")))?;
        let described = rps3_sim::machine_file::with_rig_values(&self.description(), values)
            .map_err(|e| crate::errors::argument(format!("with_rig: {e}")))?;
        Ok(Self {
            rig: described.rig,
            ..self.clone()
        })
    }

    /// Base joint positions, (3, 3), rows are legs, m.
    #[getter]
    fn base_joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, &self.inner.base_joint)
    }

    /// Platform joint positions in platform coordinates, (3, 3), m.
    #[getter]
    fn platform_joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, &self.inner.platform_joint)
    }

    /// Revolute axis directions of the base joints, (3, 3), rows are legs,
    /// unit, base coordinates (tangent to the base circle by design).
    #[getter]
    fn revolute_axes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array2(py, &self.inner.revolute_axis)
    }

    /// Leg length offsets, (3,), m: a leg's length is its reading plus its
    /// offset (zero by design).
    #[getter]
    fn leg_offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.leg_offset.to_vec())
    }

    /// This machine with other joint positions, revolute axes or leg
    /// offsets (each `None`: kept; axes that were tangent to the base
    /// circle stay tangent to new base joints), checked as a description
    /// file's groups are.
    #[pyo3(signature = (base_joints=None, platform_joints=None, revolute_axes=None, leg_offsets=None))]
    fn _with_geometry(
        &self,
        base_joints: Option<PyReadonlyArray2<'_, f64>>,
        platform_joints: Option<PyReadonlyArray2<'_, f64>>,
        revolute_axes: Option<PyReadonlyArray2<'_, f64>>,
        leg_offsets: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Self> {
        let three = |name: &str, a: &PyReadonlyArray2<'_, f64>| -> PyResult<[Vector3<f64>; 3]> {
            let r = crate::convert::rows(name, a)?;
            match r.as_slice() {
                [a, b, c] => Ok([*a, *b, *c]),
                _ => Err(crate::errors::argument(format!(
                    "{name} must have shape (3, 3)"
                ))),
            }
        };
        let mut m = self.inner;
        let tangent = m.revolute_axis == Machine::tangent_axes(&m.base_joint);
        if let Some(b) = &base_joints {
            m.base_joint = three("base_joints", b)?;
            if tangent {
                m.revolute_axis = Machine::tangent_axes(&m.base_joint);
            }
        }
        if let Some(p) = &platform_joints {
            m.platform_joint = three("platform_joints", p)?;
        }
        if let Some(u) = &revolute_axes {
            m.revolute_axis = three("revolute_axes", u)?;
        }
        if let Some(o) = &leg_offsets {
            match o.as_slice() {
                Ok([a, b, c]) => m.leg_offset = [*a, *b, *c],
                _ => return Err(crate::errors::argument("leg_offsets must have shape (3,)")),
            }
        }
        m.validate().map_err(to_py_named)?;
        Ok(Self {
            inner: m,
            ..self.clone()
        })
    }

    fn _ik<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        check: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let view = q.as_array();
        if view.ncols() != 3 {
            return Err(crate::errors::argument(format!(
                "q must have shape (N, 3), got {:?}",
                view.shape()
            )));
        }
        let owned;
        let input = match q.as_slice() {
            Ok(s) => s,
            Err(_) => {
                owned = view.iter().copied().collect::<Vec<f64>>();
                &owned
            }
        };
        let (m, model) = (self.inner, self.model);
        let out = crate::interrupt::rows_into(py, input, 3, 3, "pose", |r, o| {
            let p = Pose::new(r[0], r[1], r[2]);
            bounds::pose(&p, "q")?;
            let l = if check {
                kinematics::checked_lengths(&model, &m, &p)?
            } else {
                model.lengths(&m, &p)?
            };
            // (The model already refuses non-finite lengths.)
            o.copy_from_slice(l.to_vector().as_slice());
            Ok(())
        })?;
        let n = out.len() / 3;
        numpy::PyArray1::from_vec(py, out).reshape([n, 3])
    }

    fn _jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let poses = pose_rows("q", &q)?;
        let (m, model) = (self.inner, self.model);
        let js: Vec<Matrix3<f64>> = batch(py, poses.len(), 16, "pose", |i| {
            bounds::pose(&poses[i], "q")?;
            let j = model.jacobian(&m, &poses[i])?;
            bounds::finite_result(j.iter(), "jacobian")?;
            Ok(j)
        })?;
        let a = Array3::<f64>::from_shape_fn((js.len(), 3, 3), |(n, r, c)| js[n][(r, c)]);
        Ok(a.into_pyarray(py))
    }

    #[allow(clippy::type_complexity)]
    fn _fk<'py>(
        &self,
        py: Python<'py>,
        lengths: PyReadonlyArray2<'py, f64>,
        guess: PyReadonlyArray2<'py, f64>,
        tol: f64,
        max_iter: u32,
        check_stroke: bool,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let ls = length_rows("lengths", &lengths)?;
        // One start for the first row (each later row starts from the
        // solution before it), or one start per row.
        let g = guess.as_array();
        if g.ncols() != 3 || (g.nrows() != 1 && g.nrows() != ls.len()) {
            return Err(crate::errors::argument(
                "guess must have shape (3,) or (N, 3) with N the rows of lengths",
            ));
        }
        let starts: Vec<Pose> = g
            .rows()
            .into_iter()
            .map(|r| Pose::new(r[0], r[1], r[2]))
            .collect();
        for q in &starts {
            bounds::pose(q, "guess").map_err(py_err)?;
        }
        let per_row = starts.len() == ls.len() && ls.len() > 1;
        let mut q = starts.first().copied().unwrap_or_default();
        let (m, model) = (self.inner, self.model);
        let options = ForwardOptions {
            tolerance: tol,
            max_iterations: max_iter,
            check_stroke,
            ..Default::default()
        };
        // One poll per solve: a solve of many iterations is microseconds.
        let out = batch(py, ls.len(), 1, "lengths", |i| {
            bounds::lengths(&ls[i], "lengths")?;
            if per_row {
                q = starts[i];
            }
            let s = model.forward(&m, &ls[i], &q, &options)?;
            q = s.pose;
            Ok(s)
        })?;
        Ok((
            to_array2(py, &out.iter().map(|s| s.pose).collect::<Vec<_>>()),
            Array1::from(out.iter().map(|s| s.iterations).collect::<Vec<_>>()).into_pyarray(py),
            Array1::from(out.iter().map(|s| s.residual).collect::<Vec<_>>()).into_pyarray(py),
        ))
    }

    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (q, qd, qdd, method, wrench=None))]
    fn _inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qd: PyReadonlyArray2<'py, f64>,
        qdd: PyReadonlyArray2<'py, f64>,
        method: &str,
        wrench: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        self.thesis_dynamics()?;
        let (q, qd, qdd) = (pose_rows("q", &q)?, rows("qd", &qd)?, rows("qdd", &qdd)?);
        if qd.len() != q.len() || qdd.len() != q.len() {
            return Err(crate::errors::argument(
                "q, qd and qdd must have the same number of rows",
            ));
        }
        let wrenches: Vec<Wrench> = match wrench {
            None => vec![Wrench::zero(); q.len()],
            Some(w) => {
                let v = w.as_array();
                if v.ncols() != 6 || v.nrows() != q.len() {
                    return Err(crate::errors::argument(
                        "wrench must have shape (6,) or (N, 6): force (N) then moment (N·m)",
                    ));
                }
                v.rows()
                    .into_iter()
                    .map(|r| Wrench {
                        force: Vector3::new(r[0], r[1], r[2]),
                        moment: Vector3::new(r[3], r[4], r[5]),
                    })
                    .collect()
            }
        };
        let f = match method {
            "virtual_work" => virtual_work::inverse_dynamics,
            "newton_euler" => newton_euler::inverse_dynamics,
            other => {
                return Err(crate::errors::argument(format!(
                    "unknown method {other:?}: use 'virtual_work' or 'newton_euler'"
                )))
            }
        };
        let m = self.inner;
        let v = batch(py, q.len(), 4, "state", |i| {
            state_in_scale(&q[i], &qd[i])?;
            bounds::acceleration(&qdd[i], "qdd")?;
            bounds::force(&wrenches[i].force, "wrench")?;
            bounds::force(&wrenches[i].moment, "wrench")?;
            let a = f(&m, &q[i], &qd[i], &qdd[i], &wrenches[i])?;
            bounds::finite_result(a.leg.iter().chain(a.workspace.iter()), "actuator forces")?;
            Ok(a)
        })?;
        let legs: Vec<_> = v.iter().map(|a| a.leg).collect();
        let ws: Vec<_> = v.iter().map(|a| a.workspace).collect();
        Ok((to_array2(py, &legs), to_array2(py, &ws)))
    }

    fn _forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qd: PyReadonlyArray2<'py, f64>,
        forces: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.thesis_dynamics()?;
        let (q, qd, f) = (
            pose_rows("q", &q)?,
            rows("qd", &qd)?,
            rows("forces", &forces)?,
        );
        if qd.len() != q.len() || f.len() != q.len() {
            return Err(crate::errors::argument(
                "q, qd and forces must have the same number of rows",
            ));
        }
        let m = self.inner;
        let v = batch(py, q.len(), 4, "state", |i| {
            state_in_scale(&q[i], &qd[i])?;
            bounds::force(&f[i], "forces")?;
            let a = dynamics::forward_dynamics(&m, &q[i], &qd[i], &f[i], &Wrench::zero())?;
            bounds::finite_result(a.iter(), "pose accelerations")?;
            Ok(a)
        })?;
        Ok(to_array2(py, &v))
    }

    fn _energy<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qd: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.thesis_dynamics()?;
        let (q, qd) = (pose_rows("q", &q)?, rows("qd", &qd)?);
        if qd.len() != q.len() {
            return Err(crate::errors::argument(
                "q and qd must have the same number of rows",
            ));
        }
        let m = self.inner;
        let v = batch(py, q.len(), 4, "state", |i| {
            state_in_scale(&q[i], &qd[i])?;
            let e = dynamics::total_energy(&m, &q[i], &qd[i]);
            bounds::finite_result(&[e.kinetic, e.potential], "energy")?;
            Ok([e.kinetic, e.potential])
        })?;
        Ok(crate::convert::to_array2_rows(py, &v, 2))
    }

    /// (A, B, G, C, D, E) at one state.
    #[allow(clippy::type_complexity)]
    fn _dynamic_model<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.thesis_dynamics()?;
        let v = |a: &PyReadonlyArray1<'py, f64>, n: &str| -> PyResult<Vector3<f64>> {
            let x = a.as_array();
            if x.len() != 3 {
                return Err(crate::errors::argument(format!("{n} must have shape (3,)")));
            }
            Ok(Vector3::new(x[0], x[1], x[2]))
        };
        let (q, qd) = (Pose::from_vector(v(&q, "q")?), v(&qd, "qd")?);
        state_in_scale(&q, &qd).map_err(py_err)?;
        let js = dynamics::joint_space_model(&self.inner, &q, &qd).map_err(py_err)?;
        let ts = dynamics::task_space_model(&self.inner, &q, &qd).map_err(py_err)?;
        let values = js.a.iter().chain(js.b.iter()).chain(js.g.iter());
        let values = values
            .chain(ts.c.iter())
            .chain(ts.d.iter())
            .chain(ts.e.iter());
        bounds::finite_result(values, "dynamic model").map_err(py_err)?;
        let mat = |m: &Matrix3<f64>| crate::convert::matrix(m).into_pyarray(py);
        let vec = |x: &Vector3<f64>| Array1::from(vec![x[0], x[1], x[2]]).into_pyarray(py);
        let d = PyDict::new(py);
        d.set_item("A", mat(&js.a))?;
        d.set_item("B", vec(&js.b))?;
        d.set_item("G", vec(&js.g))?;
        d.set_item("C", mat(&ts.c))?;
        d.set_item("D", vec(&ts.d))?;
        d.set_item("E", vec(&ts.e))?;
        d.set_item("jacobian", mat(&ts.jacobian))?;
        Ok(d)
    }

    #[allow(clippy::type_complexity)]
    fn _workspace<'py>(
        &self,
        py: Python<'py>,
        alphas: PyReadonlyArray1<'py, f64>,
        betas: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        // The grid's size is checked against rps3.limits by the Python layer.
        let (a, b) = (alphas.as_array().to_vec(), betas.as_array().to_vec());
        let m = self.inner;
        let (na, nb) = (a.len(), b.len());
        let n = na.checked_mul(nb).ok_or_else(|| {
            crate::errors::ResourceLimitError::new_err("workspace grid: too many points")
        })?;
        let cells = batch(py, n, 4, "grid point", |k| {
            let (x, y) = (a[k / nb.max(1)], b[k % nb.max(1)]);
            bounds::within(&[x], bounds::MAX_ANGLE, "alphas")?;
            bounds::within(&[y], bounds::MAX_ANGLE, "betas")?;
            Ok(kinematics::z_range(&m, x, y))
        })?;
        let lo = Array2::from_shape_fn((na, nb), |(i, j)| {
            cells[i * nb + j].map(|r| r.min).unwrap_or(f64::NAN)
        });
        let hi = Array2::from_shape_fn((na, nb), |(i, j)| {
            cells[i * nb + j].map(|r| r.max).unwrap_or(f64::NAN)
        });
        Ok((lo.into_pyarray(py), hi.into_pyarray(py)))
    }

    /// Full poses (N, 6): (x, y, z, alpha, beta, gamma) of the model at q.
    fn _full_pose<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let poses = pose_rows("q", &q)?;
        let (m, model) = (self.inner, self.model);
        let v = batch(py, poses.len(), 4, "pose", |i| {
            bounds::pose(&poses[i], "q")?;
            let fp = model.full_pose(&m, &poses[i])?.as_array();
            bounds::finite_result(fp.iter(), "full pose")?;
            Ok(fp)
        })?;
        Ok(crate::convert::to_array2_rows(py, &v, 6))
    }

    /// Points fixed to the platform at `offset` (platform axes, m) for full poses (N, 6).
    #[staticmethod]
    fn _platform_points<'py>(
        py: Python<'py>,
        full: PyReadonlyArray2<'py, f64>,
        offset: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = full.as_array();
        let o = offset.as_array();
        if f.ncols() != 6 || o.len() != 3 {
            return Err(crate::errors::argument(
                "full poses must be (N, 6) and offset (3,)",
            ));
        }
        let off = Vector3::new(o[0], o[1], o[2]);
        bounds::within(off.iter(), bounds::MAX_LENGTH, "offset").map_err(py_err)?;
        let full: Vec<[f64; 6]> = f
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
            .collect();
        let pts = batch(py, full.len(), 16, "full_pose row", |i| {
            let r = &full[i];
            bounds::within(&r[..3], bounds::MAX_LENGTH, "full_pose")?;
            bounds::within(&r[3..], bounds::MAX_ANGLE, "full_pose")?;
            let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), r[5])
                * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), r[4])
                * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), r[3]);
            Ok(Vector3::new(r[0], r[1], r[2]) + rot * off)
        })?;
        Ok(to_array2(py, &pts))
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Machine(model={:?}, base_radius={:.4}, platform_radius={:.4}, platform_mass={}, stroke=({}, {}))",
            model_name(&self.model),
            m.base_joint[0].xy().norm(),
            m.platform_joint[0].xy().norm(),
            m.mass.platform_mass,
            m.limits.stroke.min,
            m.limits.stroke.max
        )
    }
}
