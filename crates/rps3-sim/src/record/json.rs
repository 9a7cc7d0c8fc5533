//! Minimal JSON writing into a reused buffer (the messages are flat records
//! of numbers; a serializer crate would add nothing but a dependency).

use core::fmt::Write;
use std::string::String;

/// A finite number as JSON (shortest round-trip form); `null` otherwise.
pub fn num(out: &mut String, x: f64) {
    if x.is_finite() {
        let _ = write!(out, "{x:?}");
    } else {
        out.push_str("null");
    }
}

/// A JSON string literal with the necessary escapes.
pub fn string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// `{"x":..,"y":..,"z":..}` for a point or vector.
pub fn xyz(out: &mut String, v: &nalgebra::Vector3<f64>) {
    out.push_str("{\"x\":");
    num(out, v.x);
    out.push_str(",\"y\":");
    num(out, v.y);
    out.push_str(",\"z\":");
    num(out, v.z);
    out.push('}');
}

/// Foxglove time `{"sec":..,"nsec":..}` from seconds.
pub fn time(out: &mut String, t: f64) {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    let _ = write!(
        out,
        "{{\"sec\":{},\"nsec\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    );
}

/// `[{"x":..},...]` for a list of points.
pub fn points(out: &mut String, pts: &[nalgebra::Vector3<f64>]) {
    out.push('[');
    for (i, p) in pts.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        xyz(out, p);
    }
    out.push(']');
}

/// `{"x":..,"y":..,"z":..,"w":..}` for a unit quaternion.
pub fn quaternion(out: &mut String, q: &nalgebra::UnitQuaternion<f64>) {
    out.push_str("{\"x\":");
    num(out, q.i);
    out.push_str(",\"y\":");
    num(out, q.j);
    out.push_str(",\"z\":");
    num(out, q.k);
    out.push_str(",\"w\":");
    num(out, q.w);
    out.push('}');
}
