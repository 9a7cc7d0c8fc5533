//! The MCAP recorder: one JSON message per channel per control cycle,
//! JSON-schema channels, timestamps from simulation time, a metadata record
//! with the machine, controller, gains and trajectory, and Foxglove's
//! `foxglove.FrameTransform` (base → platform) and `foxglove.SceneUpdate`
//! (base and platform triangles, two link bodies per leg) for the 3-D panel.
//!
//! Errors (unwritable path, disk full) are kept and reported by
//! [`McapRecorder::finish`]; the sink asks the simulator to stop at the first
//! one. A run that stops on a controller fault is finished normally, so the
//! file is complete and valid up to the fault.
//!
//! A file that is not MCAP is refused by the reader:
//!
//! ```
//! use rps3_sim::record::mcap::validate;
//! assert!(validate(b"not an mcap file").is_err());
//! ```

use super::json;
use crate::sim::{CycleRecord, Sink};
use ::mcap::records::{MessageHeader, Metadata};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rps3_core::kinematics::LegGeometry;
use rps3_core::machine::Machine;
use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;
use std::string::{String, ToString};
use std::vec::Vec;

/// A recorder failure, with the path or operation it concerns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordError {
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RecordError {}

fn err(context: &str, e: impl fmt::Display) -> RecordError {
    RecordError {
        message: std::format!("{context}: {e}"),
    }
}

/// What the metadata record says about the run.
#[derive(Clone, Debug)]
pub struct RunInfo<'a> {
    /// The machine (its parameters are written out).
    pub machine: &'a Machine,
    /// Controller name.
    pub controller: &'a str,
    /// Trajectory name.
    pub trajectory: &'a str,
    /// Control period, s.
    pub dt: f64,
    /// Gains, options and user metadata as one JSON object, written verbatim
    /// under the metadata key "run".
    pub run_json: &'a str,
    /// Whether to log actuator and contact forces.
    pub forces: bool,
    /// Extra key/value pairs for the metadata record.
    pub extra: &'a [(&'a str, &'a str)],
}

/// Every topic the recorder writes, with its schema name.
pub const TOPICS: [(&str, &str); 20] = [
    ("/pose/desired", "rps3.Pose"),
    ("/pose/actual", "rps3.Pose"),
    ("/legs/reference", "rps3.LegVector"),
    ("/legs/target", "rps3.LegVector"),
    ("/legs/measured", "rps3.LegVector"),
    ("/legs/true", "rps3.LegVector"),
    ("/command", "rps3.LegVector"),
    ("/error/tracking", "rps3.PoseError"),
    ("/error/contour", "rps3.PoseError"),
    ("/error/leg_position", "rps3.LegVector"),
    ("/error/leg_contour", "rps3.LegVector"),
    ("/status", "rps3.Status"),
    ("/tf", "foxglove.FrameTransform"),
    ("/scene", "foxglove.SceneUpdate"),
    ("/forces", "rps3.LegVector"),
    ("/contact", "rps3.Contact"),
    ("/contact/desired", "rps3.Contact"),
    ("/velocity/desired", "rps3.Pose"),
    ("/pose/true", "rps3.Pose"),
    ("/error/path", "rps3.PoseError"),
];

const NUMBER: &str = "{\"type\":\"number\"}";

fn object_schema(title: &str, description: &str, fields: &[(&str, &str)]) -> String {
    let mut s = String::new();
    s.push_str(
        "{\"$schema\":\"http://json-schema.org/draft-07/schema#\",\"type\":\"object\",\"title\":",
    );
    json::string(&mut s, title);
    s.push_str(",\"description\":");
    json::string(&mut s, description);
    s.push_str(",\"properties\":{");
    for (i, (name, ty)) in fields.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        json::string(&mut s, name);
        s.push(':');
        s.push_str(ty);
    }
    s.push_str("}}");
    s
}

fn schema(name: &str) -> String {
    let time = "{\"type\":\"object\",\"properties\":{\"sec\":{\"type\":\"integer\"},\"nsec\":{\"type\":\"integer\"}}}";
    let vec3 = "{\"type\":\"object\",\"properties\":{\"x\":{\"type\":\"number\"},\"y\":{\"type\":\"number\"},\"z\":{\"type\":\"number\"}}}";
    let quat = "{\"type\":\"object\",\"properties\":{\"x\":{\"type\":\"number\"},\"y\":{\"type\":\"number\"},\"z\":{\"type\":\"number\"},\"w\":{\"type\":\"number\"}}}";
    let color = "{\"type\":\"object\",\"properties\":{\"r\":{\"type\":\"number\"},\"g\":{\"type\":\"number\"},\"b\":{\"type\":\"number\"},\"a\":{\"type\":\"number\"}}}";
    match name {
        "rps3.Pose" => object_schema(
            name,
            "Pose q = (z [m], alpha [rad], beta [rad]) at simulation time t [s]",
            &[("t", NUMBER), ("z", NUMBER), ("alpha", NUMBER), ("beta", NUMBER)],
        ),
        "rps3.PoseError" => object_schema(
            name,
            "Error in pose coordinates: z [m], alpha [rad], beta [rad]",
            &[("t", NUMBER), ("z", NUMBER), ("alpha", NUMBER), ("beta", NUMBER)],
        ),
        "rps3.LegVector" => object_schema(
            name,
            "One value per leg (lengths and errors in m, forces in N, commands in control units)",
            &[("t", NUMBER), ("leg1", NUMBER), ("leg2", NUMBER), ("leg3", NUMBER)],
        ),
        "rps3.Contact" => object_schema(
            name,
            "Contact force on the environment in pose coordinates (N along z, N·m about alpha, beta)",
            &[("t", NUMBER), ("z", NUMBER), ("alpha", NUMBER), ("beta", NUMBER)],
        ),
        "rps3.Status" => object_schema(
            name,
            "Controller state of one cycle",
            &[
                ("t", NUMBER),
                ("cycle", "{\"type\":\"integer\"}"),
                ("fault", "{\"type\":\"boolean\"}"),
                ("cause", "{\"type\":\"string\"}"),
                ("message", "{\"type\":\"string\"}"),
                ("saturated", "{\"type\":\"boolean\"}"),
                ("fk_iterations", "{\"type\":\"integer\"}"),
            ],
        ),
        "foxglove.FrameTransform" => object_schema(
            name,
            "A transform between two reference frames in 3D space",
            &[
                ("timestamp", time),
                ("parent_frame_id", "{\"type\":\"string\"}"),
                ("child_frame_id", "{\"type\":\"string\"}"),
                ("translation", vec3),
                ("rotation", quat),
            ],
        ),
        _ => {
            // foxglove.SceneUpdate with the primitives used here.
            let pose = std::format!("{{\"type\":\"object\",\"properties\":{{\"position\":{vec3},\"orientation\":{quat}}}}}");
            let points = std::format!("{{\"type\":\"array\",\"items\":{vec3}}}");
            let line = std::format!(
                "{{\"type\":\"object\",\"properties\":{{\"type\":{{\"type\":\"integer\"}},\"pose\":{pose},\"thickness\":{NUMBER},\"scale_invariant\":{{\"type\":\"boolean\"}},\"points\":{points},\"color\":{color},\"colors\":{{\"type\":\"array\"}},\"indices\":{{\"type\":\"array\"}}}}}}"
            );
            let tri = std::format!(
                "{{\"type\":\"object\",\"properties\":{{\"pose\":{pose},\"points\":{points},\"color\":{color},\"colors\":{{\"type\":\"array\"}},\"indices\":{{\"type\":\"array\"}}}}}}"
            );
            let cyl = std::format!(
                "{{\"type\":\"object\",\"properties\":{{\"pose\":{pose},\"size\":{vec3},\"bottom_scale\":{NUMBER},\"top_scale\":{NUMBER},\"color\":{color}}}}}"
            );
            let entity = std::format!(
                "{{\"type\":\"object\",\"properties\":{{\"timestamp\":{time},\"frame_id\":{{\"type\":\"string\"}},\"id\":{{\"type\":\"string\"}},\"lifetime\":{time},\"frame_locked\":{{\"type\":\"boolean\"}},\"metadata\":{{\"type\":\"array\"}},\"arrows\":{{\"type\":\"array\"}},\"cubes\":{{\"type\":\"array\"}},\"spheres\":{{\"type\":\"array\"}},\"cylinders\":{{\"type\":\"array\",\"items\":{cyl}}},\"lines\":{{\"type\":\"array\",\"items\":{line}}},\"triangles\":{{\"type\":\"array\",\"items\":{tri}}},\"texts\":{{\"type\":\"array\"}},\"models\":{{\"type\":\"array\"}}}}}}"
            );
            let deletions = "{\"type\":\"array\"}".to_string();
            let entities = std::format!("{{\"type\":\"array\",\"items\":{entity}}}");
            object_schema(
                "foxglove.SceneUpdate",
                "An update to the entities displayed in a 3D scene",
                &[("deletions", &deletions), ("entities", &entities)],
            )
        }
    }
}

/// Writes a run to MCAP. See the module docs.
pub struct McapRecorder<W: Write + Seek> {
    writer: Option<::mcap::Writer<W>>,
    channels: BTreeMap<&'static str, u16>,
    buffer: String,
    error: Option<RecordError>,
    machine: Machine,
    forces: bool,
    scene_every: u64,
    sequence: u32,
}

impl McapRecorder<BufWriter<File>> {
    /// Create (or truncate) the file at `path`. Errors name the path.
    pub fn create(path: &Path, info: &RunInfo<'_>) -> Result<Self, RecordError> {
        let file = File::create(path)
            .map_err(|e| err(&std::format!("cannot create {}", path.display()), e))?;
        Self::new(BufWriter::new(file), info)
    }
}

impl<W: Write + Seek> McapRecorder<W> {
    /// A recorder writing to `w`: schemas, channels and the metadata record.
    pub fn new(w: W, info: &RunInfo<'_>) -> Result<Self, RecordError> {
        let options = ::mcap::WriteOptions::new()
            .compression(Some(::mcap::Compression::Lz4))
            .profile("rps3");
        let mut writer = options.create(w).map_err(|e| err("mcap header", e))?;
        let mut channels = BTreeMap::new();
        let mut schemas: BTreeMap<&str, u16> = BTreeMap::new();
        for (topic, schema_name) in TOPICS {
            if !info.forces && (topic.starts_with("/forces") || topic.starts_with("/contact")) {
                continue;
            }
            let sid = match schemas.get(schema_name) {
                Some(id) => *id,
                None => {
                    let id = writer
                        .add_schema(schema_name, "jsonschema", schema(schema_name).as_bytes())
                        .map_err(|e| err("mcap schema", e))?;
                    schemas.insert(schema_name, id);
                    id
                }
            };
            let cid = writer
                .add_channel(sid, topic, "json", &BTreeMap::new())
                .map_err(|e| err("mcap channel", e))?;
            channels.insert(topic, cid);
        }
        let mut meta = BTreeMap::new();
        meta.insert("controller".to_string(), info.controller.to_string());
        meta.insert("trajectory".to_string(), info.trajectory.to_string());
        meta.insert("dt".to_string(), std::format!("{:?}", info.dt));
        meta.insert("run".to_string(), info.run_json.to_string());
        meta.insert("machine".to_string(), machine_json(info.machine));
        meta.insert(
            "units".to_string(),
            "SI: m, rad, s, N; commands in control units for position laws".to_string(),
        );
        for (k, v) in info.extra {
            meta.insert((*k).to_string(), (*v).to_string());
        }
        writer
            .write_metadata(&Metadata {
                name: "rps3".to_string(),
                metadata: meta,
            })
            .map_err(|e| err("mcap metadata", e))?;
        // The 3-D scene at no more than 20 Hz keeps files small.
        let scene_every = (0.05 / info.dt - 1e-9).ceil().max(1.0) as u64;
        Ok(Self {
            writer: Some(writer),
            channels,
            buffer: String::with_capacity(4096),
            error: None,
            machine: *info.machine,
            forces: info.forces,
            scene_every,
            sequence: 0,
        })
    }

    /// The first write error, if any.
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// Write the summary and footer. Returns the first error of the run, if any.
    pub fn finish(self) -> Result<(), RecordError> {
        self.finish_into_inner().map(|_| ())
    }

    /// [`McapRecorder::finish`], then flush and hand back the stream.
    pub fn finish_into_inner(mut self) -> Result<W, RecordError> {
        let mut w = self
            .writer
            .take()
            .ok_or_else(|| err("mcap finish", "already finished"))?;
        let finished = w.finish().map(|_| ()).map_err(|e| err("mcap finish", e));
        let mut inner = w.into_inner();
        let flushed = inner.flush().map_err(|e| err("mcap flush", e));
        match self.error.take() {
            Some(e) => Err(e),
            None => finished.and(flushed).map(|_| inner),
        }
    }

    fn write(&mut self, topic: &str, t: f64) -> Result<(), RecordError> {
        let (Some(w), Some(cid)) = (self.writer.as_mut(), self.channels.get(topic)) else {
            return Ok(());
        };
        let ns = (t.max(0.0) * 1e9).round() as u64;
        self.sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: *cid,
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, self.buffer.as_bytes())
            .map_err(|e| err(&std::format!("mcap write {topic}"), e))
    }

    fn pose(&mut self, topic: &str, t: f64, v: &Vector3<f64>) -> Result<(), RecordError> {
        self.vector(topic, t, v, ["z", "alpha", "beta"])
    }

    fn legs(&mut self, topic: &str, t: f64, v: &Vector3<f64>) -> Result<(), RecordError> {
        self.vector(topic, t, v, ["leg1", "leg2", "leg3"])
    }

    fn vector(
        &mut self,
        topic: &str,
        t: f64,
        v: &Vector3<f64>,
        names: [&str; 3],
    ) -> Result<(), RecordError> {
        self.buffer.clear();
        self.buffer.push_str("{\"t\":");
        json::num(&mut self.buffer, t);
        for k in 0..3 {
            self.buffer.push_str(",\"");
            self.buffer.push_str(names[k]);
            self.buffer.push_str("\":");
            json::num(&mut self.buffer, v[k]);
        }
        self.buffer.push('}');
        self.write(topic, t)
    }

    fn status(&mut self, r: &CycleRecord) -> Result<(), RecordError> {
        let b = &mut self.buffer;
        b.clear();
        b.push_str("{\"t\":");
        json::num(b, r.t);
        b.push_str(&std::format!(
            ",\"cycle\":{},\"fault\":{},\"cause\":",
            r.index,
            r.fault.is_some()
        ));
        json::string(b, r.fault.map(|f| f.cause.name()).unwrap_or(""));
        b.push_str(",\"message\":");
        json::string(b, &r.fault.map(|f| f.error.to_string()).unwrap_or_default());
        b.push_str(&std::format!(
            ",\"saturated\":{},\"fk_iterations\":{}}}",
            r.saturated,
            r.fk_iterations
        ));
        self.write("/status", r.t)
    }

    fn transform(&mut self, r: &CycleRecord) -> Result<(), RecordError> {
        let geo = LegGeometry::at(&self.machine, &r.pose_actual);
        let q =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(geo.rotation));
        let b = &mut self.buffer;
        b.clear();
        b.push_str("{\"timestamp\":");
        json::time(b, r.t);
        b.push_str(
            ",\"parent_frame_id\":\"base\",\"child_frame_id\":\"platform\",\"translation\":",
        );
        json::xyz(b, &geo.centre);
        b.push_str(",\"rotation\":");
        json::quaternion(b, &q);
        b.push('}');
        self.write("/tf", r.t)
    }

    fn scene(&mut self, r: &CycleRecord) -> Result<(), RecordError> {
        let m = self.machine;
        let geo = LegGeometry::at(&m, &r.pose_actual);
        let b = &mut self.buffer;
        b.clear();
        b.push_str("{\"deletions\":[],\"entities\":[");
        let polygon = |b: &mut String,
                       id: &str,
                       frame: &str,
                       pts: &[Vector3<f64>; 3],
                       rgb: [f64; 3],
                       locked: bool| {
            b.push_str("{\"timestamp\":");
            json::time(b, r.t);
            b.push_str(",\"frame_id\":");
            json::string(b, frame);
            b.push_str(",\"id\":");
            json::string(b, id);
            b.push_str(",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":");
            b.push_str(if locked { "true" } else { "false" });
            b.push_str(",\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\"cylinders\":[],\"texts\":[],\"models\":[]");
            let identity = "{\"position\":{\"x\":0,\"y\":0,\"z\":0},\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}";
            b.push_str(",\"lines\":[{\"type\":1,\"pose\":");
            b.push_str(identity);
            b.push_str(",\"thickness\":0.004,\"scale_invariant\":false,\"points\":");
            json::points(b, pts);
            b.push_str(&std::format!(
                ",\"color\":{{\"r\":{},\"g\":{},\"b\":{},\"a\":1}},\"colors\":[],\"indices\":[]}}]",
                rgb[0],
                rgb[1],
                rgb[2]
            ));
            b.push_str(",\"triangles\":[{\"pose\":");
            b.push_str(identity);
            b.push_str(",\"points\":");
            json::points(b, pts);
            b.push_str(&std::format!(
                ",\"color\":{{\"r\":{},\"g\":{},\"b\":{},\"a\":0.35}},\"colors\":[],\"indices\":[]}}]}}",
                rgb[0], rgb[1], rgb[2]
            ));
        };
        polygon(b, "base", "base", &m.base_joint, [0.45, 0.45, 0.5], false);
        b.push(',');
        polygon(
            b,
            "platform",
            "platform",
            &m.platform_joint,
            [0.2, 0.45, 0.9],
            true,
        );
        // Legs: the lower link (cylinder) from the base joint, the upper link
        // (piston) ending at the ball joint; lengths as drawn, not to mass scale.
        b.push_str(",{\"timestamp\":");
        json::time(b, r.t);
        b.push_str(",\"frame_id\":\"base\",\"id\":\"legs\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\"lines\":[],\"triangles\":[],\"texts\":[],\"models\":[],\"cylinders\":[");
        let lower_len = 0.6 * m.limits.stroke.min;
        let upper_len = 0.6 * m.limits.stroke.min;
        let legs = (geo.unit.iter().zip(&m.base_joint)).zip(geo.ball_joints());
        for (i, ((&n, base), ball)) in legs.enumerate() {
            let q = UnitQuaternion::rotation_between(&Vector3::z(), &n)
                .unwrap_or_else(UnitQuaternion::identity);
            let bodies = [
                (
                    base + n * (lower_len / 2.0),
                    lower_len,
                    0.032,
                    [0.85, 0.55, 0.2],
                ),
                (
                    ball - n * (upper_len / 2.0),
                    upper_len,
                    0.018,
                    [0.8, 0.8, 0.82],
                ),
            ];
            for (k, (centre, len, dia, rgb)) in bodies.iter().enumerate() {
                if i + k > 0 {
                    b.push(',');
                }
                b.push_str("{\"pose\":{\"position\":");
                json::xyz(b, centre);
                b.push_str(",\"orientation\":");
                json::quaternion(b, &q);
                b.push_str("},\"size\":");
                json::xyz(b, &Vector3::new(*dia, *dia, *len));
                b.push_str(&std::format!(
                    ",\"bottom_scale\":1,\"top_scale\":1,\"color\":{{\"r\":{},\"g\":{},\"b\":{},\"a\":1}}}}",
                    rgb[0], rgb[1], rgb[2]
                ));
            }
        }
        b.push_str("]}]}");
        self.write("/scene", r.t)
    }

    fn record_all(&mut self, r: &CycleRecord) -> Result<(), RecordError> {
        let t = r.t;
        self.pose("/pose/desired", t, r.pose_desired.as_vector())?;
        self.pose("/velocity/desired", t, &r.velocity_desired)?;
        self.pose("/pose/actual", t, r.pose_actual.as_vector())?;
        self.legs("/legs/reference", t, r.lengths_reference.as_vector())?;
        self.legs("/legs/target", t, r.lengths_target.as_vector())?;
        self.legs("/legs/measured", t, r.lengths.as_vector())?;
        self.legs("/legs/true", t, r.lengths_true.as_vector())?;
        self.legs("/command", t, &r.command)?;
        self.pose("/error/tracking", t, &r.tracking_error)?;
        self.pose("/error/contour", t, &r.contour_error)?;
        self.legs("/error/leg_position", t, &r.leg_position_error)?;
        self.legs("/error/leg_contour", t, &r.leg_contour_error)?;
        // The true pose and contour error (nearest path point minus the true
        // pose), where this cycle has them (path metrics on, and a pose for
        // the true lengths).
        if r.pose_true_valid {
            self.pose("/pose/true", t, r.pose_true.as_vector())?;
            self.pose("/error/path", t, &r.path_error)?;
        }
        if self.forces {
            self.legs("/forces", t, &r.forces)?;
            self.pose("/contact", t, &r.contact_force)?;
            self.pose("/contact/desired", t, &r.contact_force_desired)?;
        }
        self.status(r)?;
        self.transform(r)?;
        if r.index.is_multiple_of(self.scene_every) || r.fault.is_some() {
            self.scene(r)?;
        }
        Ok(())
    }
}

impl<W: Write + Seek> Sink for McapRecorder<W> {
    fn record(&mut self, record: &CycleRecord) -> bool {
        if self.error.is_some() {
            return false;
        }
        match self.record_all(record) {
            Ok(()) => true,
            Err(e) => {
                self.error = Some(e);
                false
            }
        }
    }
}

/// Whether `bytes` are a complete, valid MCAP file: magic, footer and
/// summary readable and every message decodable. Returns the message count.
/// What an I/O error path uses to decide whether a partial log can be kept.
pub fn validate(bytes: &[u8]) -> Result<u64, RecordError> {
    let summary = ::mcap::Summary::read(bytes).map_err(|e| err("mcap summary", e))?;
    if summary.is_none() {
        return Err(err("mcap summary", "missing"));
    }
    let mut n = 0;
    for m in ::mcap::MessageStream::new(bytes).map_err(|e| err("mcap", e))? {
        m.map_err(|e| err("mcap message", e))?;
        n += 1;
    }
    Ok(n)
}

fn machine_json(m: &Machine) -> String {
    let mut s = String::from("{");
    let field = |s: &mut String, name: &str, values: &[f64]| {
        if s.len() > 1 {
            s.push(',');
        }
        json::string(s, name);
        s.push(':');
        if values.len() == 1 {
            json::num(s, values[0]);
        } else {
            s.push('[');
            for (i, v) in values.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                json::num(s, *v);
            }
            s.push(']');
        }
    };
    let flat =
        |v: &[Vector3<f64>; 3]| -> Vec<f64> { v.iter().flat_map(|x| [x.x, x.y, x.z]).collect() };
    field(&mut s, "base_joints", &flat(&m.base_joint));
    field(&mut s, "platform_joints", &flat(&m.platform_joint));
    let l = &m.limits;
    field(&mut s, "stroke", &[l.stroke.min, l.stroke.max]);
    field(&mut s, "z_range", &[l.z.min, l.z.max]);
    field(&mut s, "alpha_range", &[l.alpha.min, l.alpha.max]);
    field(&mut s, "beta_range", &[l.beta.min, l.beta.max]);
    let ms = &m.mass;
    field(&mut s, "platform_mass", &[ms.platform_mass]);
    let i = ms.platform_inertia;
    field(
        &mut s,
        "platform_inertia",
        &[i[(0, 0)], i[(1, 1)], i[(2, 2)]],
    );
    field(&mut s, "upper_mass", &[ms.upper_mass]);
    field(&mut s, "upper_inertia", &[ms.upper_inertia]);
    field(&mut s, "lower_mass", &[ms.lower_mass]);
    field(&mut s, "lower_inertia", &[ms.lower_inertia]);
    field(&mut s, "lower_com", &[ms.lower_com]);
    field(&mut s, "upper_com", &[ms.upper_com]);
    field(&mut s, "gravity", &[m.gravity.x, m.gravity.y, m.gravity.z]);
    s.push('}');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;
    use crate::sim::{ArxPlant, SimulationOptions, Simulator};
    use crate::trajectory::ThesisTrajectory;
    use rps3_core::control::{PositionController, PositionLaw};
    use rps3_core::kinematics::ThesisModel;
    use std::io::Cursor;

    /// What every test's log says about its run.
    fn info(m: &Machine) -> RunInfo<'_> {
        RunInfo {
            machine: m,
            controller: "ccs",
            trajectory: "trajectory2",
            dt: 0.01,
            run_json: "{}",
            forces: false,
            extra: &[],
        }
    }

    /// The CCS run on trajectory 2 (T = 10 ms) every test records.
    fn run_ccs<S: crate::sim::Sink + ?Sized>(m: &Machine, sink: &mut S) -> crate::sim::RunSummary {
        let c = PositionController::new(
            ThesisModel,
            presets::position_config(PositionLaw::Ccs, presets::TABLE_3_1_CCS),
        )
        .unwrap();
        let mut sim = Simulator::new(
            m,
            ThesisModel,
            c,
            ArxPlant::thesis(0.01).unwrap(),
            ThesisTrajectory::Trajectory2,
            SimulationOptions::default(),
        )
        .unwrap();
        sim.run(sink)
    }

    #[test]
    fn writes_a_complete_file_in_memory() {
        let m = Machine::thesis();
        let info = info(&m);
        let mut rec = McapRecorder::new(Cursor::new(Vec::new()), &info).unwrap();
        let s = run_ccs(&m, &mut rec);
        assert_eq!(s.cycles, 701);
        assert!(rec.error().is_none());
        rec.finish().unwrap();
        // Schemas are valid JSON objects by construction: every brace closes.
        for (_, name) in TOPICS {
            let s = schema(name);
            assert_eq!(s.matches('{').count(), s.matches('}').count(), "{name}");
        }
    }

    /// A writer that fails (like a full disk) once `room` bytes are written.
    struct FullDisk {
        inner: Cursor<Vec<u8>>,
        room: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let left = self.room.saturating_sub(self.inner.position() as usize);
            if left == 0 {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::StorageFull,
                    "disk full",
                ));
            }
            let n = buf.len().min(left);
            self.inner.write(&buf[..n])
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FullDisk {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    #[test]
    fn a_full_disk_is_an_error_and_validate_tells_a_broken_file() {
        let m = Machine::thesis();
        let info = info(&m);
        for room in [2_000, 60_000, 200_000] {
            let disk = FullDisk {
                inner: Cursor::new(Vec::new()),
                room,
            };
            let mut rec = match McapRecorder::new(disk, &info) {
                Ok(r) => r,
                Err(_) => continue, // full before the header: nothing written
            };
            let s = run_ccs(&m, &mut rec);
            // The recorder stops the run at the write error (or the error
            // surfaces when the footer cannot be written); what it leaves is
            // not a valid file, which validate says.
            let finished = rec.finish();
            assert!(finished.is_err(), "room {room}: {} cycles", s.cycles);
        }
        // validate: a complete file passes, any truncation of it fails.
        let mut rec = McapRecorder::new(Cursor::new(Vec::new()), &info).unwrap();
        run_ccs(&m, &mut rec);
        let bytes = rec.finish_into_inner().unwrap().into_inner();
        assert!(validate(&bytes).unwrap() > 701);
        for cut in [8, bytes.len() / 2, bytes.len() - 1] {
            assert!(validate(&bytes[..cut]).is_err(), "cut at {cut}");
        }
    }

    #[test]
    fn unwritable_path_is_a_named_error() {
        let m = Machine::thesis();
        let info = RunInfo {
            machine: &m,
            controller: "ccs",
            trajectory: "t",
            dt: 0.01,
            run_json: "{}",
            forces: false,
            extra: &[],
        };
        let e = McapRecorder::create(Path::new("/nonexistent-dir/x.mcap"), &info)
            .err()
            .unwrap();
        assert!(e.message.contains("/nonexistent-dir/x.mcap"));
    }
}
