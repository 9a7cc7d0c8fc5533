//! The machine description file (`std`): every constant of a
//! [`MachineDescription`] — the [`Machine`] and, if identified, its drive
//! chain — in one TOML document, grouped and commented with units;
//! `machines/thesis.toml` is [`Machine::thesis`] written out with the
//! thesis rig's identified `[rig]` group.
//!
//! Groups: `[geometry]` (joint positions, m), `[limits]` (stroke, TOW),
//! `[inertia]` (masses, inertias, centres of mass, gravity), `[motion]`
//! (leg and pose-rate limits for planning), and, optionally,
//! `[calibration]` (the built machine's revolute axes and leg offsets, where
//! they are not the design's: tangent axes, no offsets), `[rig]` (the
//! thesis's rig: card and drive parameters, identified by
//! `python/rps3/rig.py`). The writer emits floats in
//! shortest round-trip form, so `read(write(m)) == m` exactly. The reader
//! names the key at fault: a missing key, a value of the wrong shape, an
//! unknown key (a typo is an error, not a silently ignored line), or a value
//! the machine cannot have. The no_std core never parses this: consumers
//! without `std` (a controller, the LinuxCNC module) get the numbers.
//!
//! A machine description written out and read back is the same machine:
//!
//! ```
//! use rps3_core::Machine;
//! use rps3_sim::machine_file::{from_toml, to_toml, MachineDescription};
//! let d = MachineDescription::from(Machine::thesis());
//! let again = from_toml(&to_toml(&d)).unwrap();
//! assert_eq!(again.machine, d.machine);
//! assert!(from_toml("not a [machine").is_err());
//! ```

use crate::actuator::{RigCard, RigLeg, RigParameters, VelocityDriveParameters};
use nalgebra::{Matrix3, Vector3};
use rps3_core::machine::{Limits, Machine, MassProperties, MotionLimits, Range};
use std::fmt::Write as _;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

/// A bad machine file: the key at fault and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct MachineFileError {
    /// Dotted key, e.g. `limits.stroke` (empty for a TOML syntax error).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl core::fmt::Display for MachineFileError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.key.is_empty() {
            write!(f, "machine file: {}", self.message)
        } else {
            write!(f, "machine file: {}: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for MachineFileError {}

/// What a machine description file holds: the mechanism (the firmware
/// core's [`Machine`]) and, where it was identified from measurements, its
/// drive chain (the `[rig]` group; a plant's business, not the controller's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MachineDescription {
    /// The mechanism: geometry, limits, inertia, motion limits.
    pub machine: Machine,
    /// The drive chain (card and position-mode drives), or `None`.
    pub rig: Option<RigParameters>,
    /// Velocity-mode drives (the `[velocity_drive]` group), or `None`.
    pub velocity_drive: Option<VelocityDriveParameters>,
}

impl From<Machine> for MachineDescription {
    /// A machine with no identified drive chain.
    fn from(machine: Machine) -> Self {
        Self {
            machine,
            rig: None,
            velocity_drive: None,
        }
    }
}

fn err(key: &str, message: impl Into<String>) -> MachineFileError {
    MachineFileError {
        key: key.to_string(),
        message: message.into(),
    }
}

/// `{:?}` of an f64 is its shortest round-trip form ("0.15", "-9.8", "1e-5").
fn num(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E', 'n', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

fn range(r: &Range) -> String {
    format!("[{}, {}]", num(r.min), num(r.max))
}

/// The machine as a TOML document with units.
pub fn to_toml(description: &MachineDescription) -> String {
    let m = &description.machine;
    let mut s = String::new();
    let g = &m.mass;
    let l = &m.limits;
    let mo = &m.motion;
    let joints =
        |j: &[Vector3<f64>; 3]| format!("[{}, {}, {}]", vec3(&j[0]), vec3(&j[1]), vec3(&j[2]));
    let i = &g.platform_inertia;
    let rows = format!(
        "[{}, {}, {}]",
        vec3(&Vector3::new(i[(0, 0)], i[(0, 1)], i[(0, 2)])),
        vec3(&Vector3::new(i[(1, 0)], i[(1, 1)], i[(1, 2)])),
        vec3(&Vector3::new(i[(2, 0)], i[(2, 1)], i[(2, 2)]))
    );
    let _ = write!(
        s,
        "# rps3 machine description. SI units: m, rad, s, kg, N.\n\
         # Poses are q = (z, alpha, beta); legs 1, 2, 3.\n\n\
         [geometry]\n\
         # Base (revolute/universal) joint positions b_i in base coordinates, m.\n\
         # Thesis: radius 150 mm at -90, 30, 150 deg.\n\
         base_joints = {}\n\
         # Platform (ball) joint positions a_i in platform coordinates, m.\n\
         # Thesis: radius 105 mm at -90, 30, 150 deg.\n\
         platform_joints = {}\n\n\
         [limits]\n\
         # Leg stroke, m (strict limits, thesis 250-315 mm).\n\
         stroke = {}\n\
         # Total orientation workspace: platform height z, m; alpha, beta, rad.\n\
         z = {}\n\
         alpha = {}\n\
         beta = {}\n\n\
         [inertia]\n\
         # Platform mass, kg, and inertia about its centre (platform axes), kg m^2.\n\
         platform_mass = {}\n\
         platform_inertia = {}\n\
         # Upper (sliding) link: mass, kg; transverse inertia, kg m^2; ball joint to centre of mass, m.\n\
         upper_mass = {}\n\
         upper_inertia = {}\n\
         upper_com = {}\n\
         # Lower (cylinder) link: mass, kg; transverse inertia, kg m^2; base joint to centre of mass, m.\n\
         lower_mass = {}\n\
         lower_inertia = {}\n\
         lower_com = {}\n\
         # Gravity in base coordinates, m/s^2.\n\
         gravity = {}\n\n\
         [motion]\n\
         # Leg limits: speed (motor rated speed x screw lead), m/s; acceleration, m/s^2; jerk, m/s^3.\n\
         leg_speed = {}\n\
         leg_acceleration = {}\n\
         leg_jerk = {}\n\
         # Pose-rate limits: z, m/s, m/s^2 and m/s^3; alpha and beta, rad/s, rad/s^2 and rad/s^3.\n\
         z_speed = {}\n\
         z_acceleration = {}\n\
         z_jerk = {}\n\
         tilt_speed = {}\n\
         tilt_acceleration = {}\n\
         tilt_jerk = {}\n",
        joints(&m.base_joint),
        joints(&m.platform_joint),
        range(&l.stroke),
        range(&l.z),
        range(&l.alpha),
        range(&l.beta),
        num(g.platform_mass),
        rows,
        num(g.upper_mass),
        num(g.upper_inertia),
        num(g.upper_com),
        num(g.lower_mass),
        num(g.lower_inertia),
        num(g.lower_com),
        vec3(&m.gravity),
        num(mo.leg_speed),
        num(mo.leg_acceleration),
        num(mo.leg_jerk),
        num(mo.z_speed),
        num(mo.z_acceleration),
        num(mo.z_jerk),
        num(mo.tilt_speed),
        num(mo.tilt_acceleration),
        num(mo.tilt_jerk),
    );
    // The calibration group only where the machine is not its design (axes
    // tangent to the base circle, no offsets): a drawing's file stays as it was.
    if m.revolute_axis != Machine::tangent_axes(&m.base_joint) || m.leg_offset != [0.0; 3] {
        let o = &m.leg_offset;
        let _ = write!(
            s,
            "\n[calibration]\n\
             # Identified geometry of the built machine (rps3 calibrate).\n\
             # Revolute axis directions u_i of the base joints, base coordinates, unit.\n\
             revolute_axes = {}\n\
             # Leg length offsets, m: joint-to-joint length = leg reading + offset.\n\
             # Zero where LinuxCNC's HOME_OFFSET already makes the joint position the length.\n\
             leg_offsets = [{}, {}, {}]\n",
            joints(&m.revolute_axis),
            num(o[0]),
            num(o[1]),
            num(o[2]),
        );
    }
    if let Some(r) = &description.rig {
        let legs = |f: fn(&RigLeg) -> f64| {
            format!(
                "[{}, {}, {}]",
                num(f(&r.legs[0])),
                num(f(&r.legs[1])),
                num(f(&r.legs[2]))
            )
        };
        let _ = write!(
            s,
            "\n[rig]\n\
             # The drive chain of the thesis's rig (4.1), identified by python/rps3/rig.py from\n\
             # Table 4.1 and the open-loop row of Tables 4.2/4.3. Card: a new target every\n\
             # command_period s, spread as a pulse train of pulse m per pulse, at most\n\
             # max_pulse_rate pulses/s; the PC's planned points every point_period s, each\n\
             # reached one period later (0: no separate point feed).\n\
             command_period = {}\n\
             point_period = {}\n\
             pulse = {}\n\
             max_pulse_rate = {}\n\
             # Position-mode drives, legs 1-3: pure delay, s; natural frequency, rad/s; damping ratio.\n\
             delay = {}\n\
             frequency = {}\n\
             damping = {}\n\
             # Largest integration substep of the plant, s.\n\
             substep = {}\n",
            num(r.card.command_period),
            num(r.card.point_period),
            num(r.card.pulse),
            num(r.card.max_pulse_rate),
            legs(|l| l.delay),
            legs(|l| l.frequency),
            legs(|l| l.damping),
            num(r.substep),
        );
    }
    if let Some(v) = &description.velocity_drive {
        let t = v.time_constant;
        let _ = write!(
            s,
            "\n[velocity_drive]\n\
             # Velocity-mode leg drives (a servo amplifier fed a velocity command, LinuxCNC's\n\
             # output=velocity wiring): each leg's first-order velocity loop, time constant, s;\n\
             # the drives' velocity limit, m/s.\n\
             time_constant = [{}, {}, {}]\n\
             max_velocity = {}\n",
            num(t[0]),
            num(t[1]),
            num(t[2]),
            num(v.max_velocity),
        );
    }
    s
}

struct Group<'a> {
    name: &'static str,
    table: &'a toml::Table,
    used: Vec<&'static str>,
}

impl<'a> Group<'a> {
    fn new(doc: &'a toml::Table, name: &'static str) -> Result<Self, MachineFileError> {
        match doc.get(name) {
            Some(toml::Value::Table(table)) => Ok(Self {
                name,
                table,
                used: Vec::new(),
            }),
            Some(_) => Err(err(name, "must be a table ([group])")),
            None => Err(err(name, "missing group")),
        }
    }

    fn key(&self, key: &str) -> String {
        format!("{}.{key}", self.name)
    }

    fn value(&mut self, key: &'static str) -> Result<&'a toml::Value, MachineFileError> {
        self.used.push(key);
        self.table
            .get(key)
            .ok_or_else(|| err(&self.key(key), "missing key"))
    }

    fn number(&mut self, key: &'static str) -> Result<f64, MachineFileError> {
        let k = self.key(key);
        as_number(self.value(key)?, &k)
    }

    fn positive(&mut self, key: &'static str) -> Result<f64, MachineFileError> {
        let k = self.key(key);
        let x = self.number(key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(err(&k, format!("must be positive, got {x}")))
        }
    }

    fn numbers(&mut self, key: &'static str, n: usize) -> Result<Vec<f64>, MachineFileError> {
        let k = self.key(key);
        as_numbers(self.value(key)?, &k, n)
    }

    fn vector(&mut self, key: &'static str) -> Result<Vector3<f64>, MachineFileError> {
        let v = self.numbers(key, 3)?;
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    fn vectors(&mut self, key: &'static str) -> Result<[Vector3<f64>; 3], MachineFileError> {
        let k = self.key(key);
        let rows = match self.value(key)? {
            toml::Value::Array(a) if a.len() == 3 => a,
            _ => return Err(err(&k, "must be 3 arrays of 3 numbers")),
        };
        let mut out = [Vector3::zeros(); 3];
        for (i, r) in rows.iter().enumerate() {
            let v = as_numbers(r, &format!("{k}[{i}]"), 3)?;
            out[i] = Vector3::new(v[0], v[1], v[2]);
        }
        Ok(out)
    }

    fn range(&mut self, key: &'static str) -> Result<Range, MachineFileError> {
        let k = self.key(key);
        let v = self.numbers(key, 2)?;
        if v[0] < v[1] {
            Ok(Range::new(v[0], v[1]))
        } else {
            Err(err(&k, "must be [min, max] with min < max"))
        }
    }

    fn finish(self) -> Result<(), MachineFileError> {
        match self.table.keys().find(|k| !self.used.contains(&k.as_str())) {
            Some(k) => Err(err(&self.key(k), "unknown key")),
            None => Ok(()),
        }
    }
}

fn as_number(v: &toml::Value, key: &str) -> Result<f64, MachineFileError> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        _ => return Err(err(key, "must be a number")),
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(err(key, "must be finite"))
    }
}

fn as_numbers(v: &toml::Value, key: &str, n: usize) -> Result<Vec<f64>, MachineFileError> {
    match v {
        toml::Value::Array(a) if a.len() == n => a.iter().map(|x| as_number(x, key)).collect(),
        _ => Err(err(key, format!("must be an array of {n} numbers"))),
    }
}

/// Parse a machine description. Errors name the key at fault.
pub fn from_toml(text: &str) -> Result<MachineDescription, MachineFileError> {
    let doc: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err("", e.message().to_string()))?;
    const GROUPS: [&str; 7] = [
        "geometry",
        "limits",
        "inertia",
        "motion",
        "calibration",
        "rig",
        "velocity_drive",
    ];
    if let Some(k) = doc.keys().find(|k| !GROUPS.contains(&k.as_str())) {
        return Err(err(k, "unknown group"));
    }
    let mut g = Group::new(&doc, "geometry")?;
    let base_joint = g.vectors("base_joints")?;
    let platform_joint = g.vectors("platform_joints")?;
    g.finish()?;
    let mut l = Group::new(&doc, "limits")?;
    let limits = Limits {
        stroke: l.range("stroke")?,
        z: l.range("z")?,
        alpha: l.range("alpha")?,
        beta: l.range("beta")?,
    };
    if limits.stroke.min <= 0.0 {
        return Err(err("limits.stroke", "lengths must be positive"));
    }
    l.finish()?;
    let mut i = Group::new(&doc, "inertia")?;
    let platform_mass = i.positive("platform_mass")?;
    let r = i.vectors("platform_inertia")?;
    let rows = Matrix3::from_rows(&[r[0].transpose(), r[1].transpose(), r[2].transpose()]);
    if (rows - rows.transpose()).amax() > 0.0 || rows.symmetric_eigenvalues().min() <= 0.0 {
        return Err(err(
            "inertia.platform_inertia",
            "must be symmetric positive definite",
        ));
    }
    let mass = MassProperties {
        platform_mass,
        platform_inertia: rows,
        upper_mass: i.positive("upper_mass")?,
        upper_inertia: i.positive("upper_inertia")?,
        upper_com: i.number("upper_com")?,
        lower_mass: i.positive("lower_mass")?,
        lower_inertia: i.positive("lower_inertia")?,
        lower_com: i.number("lower_com")?,
    };
    let gravity = i.vector("gravity")?;
    i.finish()?;
    let mut mo = Group::new(&doc, "motion")?;
    let motion = MotionLimits {
        leg_speed: mo.positive("leg_speed")?,
        leg_acceleration: mo.positive("leg_acceleration")?,
        leg_jerk: mo.positive("leg_jerk")?,
        z_speed: mo.positive("z_speed")?,
        z_acceleration: mo.positive("z_acceleration")?,
        tilt_speed: mo.positive("tilt_speed")?,
        tilt_acceleration: mo.positive("tilt_acceleration")?,
        z_jerk: mo.positive("z_jerk")?,
        tilt_jerk: mo.positive("tilt_jerk")?,
    };
    mo.finish()?;
    let (revolute_axis, leg_offset) = match doc.get("calibration") {
        None => (Machine::tangent_axes(&base_joint), [0.0; 3]),
        Some(_) => {
            let mut c = Group::new(&doc, "calibration")?;
            let axes = c.vectors("revolute_axes")?;
            if let Some(u) = axes
                .iter()
                .find(|u| (u.norm() - 1.0).abs() > rps3_core::bounds::AXIS_NORM_TOLERANCE)
            {
                return Err(err(
                    "calibration.revolute_axes",
                    format!("each must be a unit vector, got norm {}", u.norm()),
                ));
            }
            let k = c.key("leg_offsets");
            let o = c.numbers("leg_offsets", 3)?;
            if let Some(x) = o
                .iter()
                .find(|x| x.is_nan() || x.abs() >= limits.stroke.min)
            {
                return Err(err(
                    &k,
                    format!("each must be shorter than the stroke's start, got {x} m"),
                ));
            }
            c.finish()?;
            (axes, [o[0], o[1], o[2]])
        }
    };
    let rig = match doc.get("rig") {
        None => None,
        Some(_) => Some(rig_group(&doc)?),
    };
    let velocity_drive = match doc.get("velocity_drive") {
        None => None,
        Some(_) => Some(velocity_drive_group(&doc)?),
    };
    let machine = Machine {
        base_joint,
        platform_joint,
        limits,
        mass,
        gravity,
        motion,
        revolute_axis,
        leg_offset,
    };
    // Scale and consistency (the bounds module is the one place they live).
    machine.validate().map_err(|e| err("", e.to_string()))?;
    Ok(MachineDescription {
        machine,
        rig,
        velocity_drive,
    })
}

/// `description` with the `[rig]` values `values` (by the file's names)
/// over its own, read back as a file is (so an error names its key, and a
/// description without a rig needs every value).
pub fn with_rig_values(
    description: &MachineDescription,
    values: toml::Table,
) -> Result<MachineDescription, MachineFileError> {
    let mut doc: toml::Table = to_toml(description)
        .parse()
        .map_err(|e: toml::de::Error| err("", e.message().to_string()))?;
    let rig = doc
        .entry("rig")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(rig) = rig {
        rig.extend(values);
    }
    from_toml(&doc.to_string())
}

/// The `[rig]` group; every value checked where it is read, so an error names its key.
fn rig_group(doc: &toml::Table) -> Result<RigParameters, MachineFileError> {
    let mut r = Group::new(doc, "rig")?;
    let point_period = r.number("point_period")?;
    if !(0.0..=10.0).contains(&point_period) {
        return Err(err(
            "rig.point_period",
            format!("must lie in [0, 10] s, got {point_period}"),
        ));
    }
    let card = RigCard {
        command_period: r.positive("command_period")?,
        point_period,
        pulse: r.positive("pulse")?,
        max_pulse_rate: r.positive("max_pulse_rate")?,
    };
    let per_leg = |r: &mut Group<'_>,
                   key: &'static str,
                   lo: f64,
                   hi: f64|
     -> Result<[f64; 3], MachineFileError> {
        let k = r.key(key);
        let v = r.numbers(key, 3)?;
        match v.iter().find(|x| !(**x >= lo && **x <= hi)) {
            Some(x) => Err(err(&k, format!("each must lie in [{lo}, {hi}], got {x}"))),
            None => Ok([v[0], v[1], v[2]]),
        }
    };
    let delay = per_leg(&mut r, "delay", 0.0, 1.0)?;
    let frequency = per_leg(&mut r, "frequency", 1e-3, 1e5)?;
    let damping = per_leg(&mut r, "damping", 0.0, 100.0)?;
    let substep = r.positive("substep")?;
    r.finish()?;
    let legs = [0, 1, 2].map(|i| RigLeg {
        delay: delay[i],
        frequency: frequency[i],
        damping: damping[i],
    });
    let p = RigParameters {
        legs,
        card,
        substep,
    };
    p.validate().map_err(|e| err("rig", e.to_string()))?;
    Ok(p)
}

/// The `[velocity_drive]` group.
fn velocity_drive_group(doc: &toml::Table) -> Result<VelocityDriveParameters, MachineFileError> {
    let mut g = Group::new(doc, "velocity_drive")?;
    let k = g.key("time_constant");
    let t = g.numbers("time_constant", 3)?;
    if let Some(x) = t.iter().find(|x| !(**x > 0.0 && **x <= 10.0)) {
        return Err(err(&k, format!("each must lie in (0, 10] s, got {x}")));
    }
    let p = VelocityDriveParameters {
        time_constant: [t[0], t[1], t[2]],
        max_velocity: g.positive("max_velocity")?,
    };
    g.finish()?;
    p.validate()
        .map_err(|e| err("velocity_drive", e.to_string()))?;
    Ok(p)
}

/// Read a machine description file.
pub fn read(path: &std::path::Path) -> Result<MachineDescription, MachineFileError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| err("", format!("cannot read {}: {e}", path.display())))?;
    from_toml(&text)
}

/// Write a machine description file.
pub fn write(
    description: &MachineDescription,
    path: &std::path::Path,
) -> Result<(), MachineFileError> {
    std::fs::write(path, to_toml(description))
        .map_err(|e| err("", format!("cannot write {}: {e}", path.display())))
}
