//! The machine description file: exact round trip, the shipped file is the
//! thesis machine, bad files name the key, and the motion limits hold on the
//! thesis's trajectories.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
use nalgebra::{Matrix3, Vector3};
use rps3_core::kinematics::leg_lengths;
use rps3_core::Machine;
use rps3_sim::machine_file::{from_toml, read, to_toml, MachineDescription};
use rps3_sim::settings::Named;
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};
use std::path::Path;

const SHIPPED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../python/rps3/machines/thesis.toml"
);

/// The shipped file is the thesis machine plus the rig parameters
/// `python/rps3/rig.py` identified (`[rig]`, which `Machine::thesis()` has
/// no copy of: the file is their one home).
#[test]
fn the_shipped_file_is_the_thesis_machine() {
    let shipped = read(Path::new(SHIPPED)).unwrap();
    if std::env::var("RPS3_WRITE_MACHINE_FILE").is_ok() {
        let m = MachineDescription {
            machine: Machine::thesis(),
            rig: shipped.rig,
            velocity_drive: shipped.velocity_drive,
        };
        std::fs::write(SHIPPED, to_toml(&m)).unwrap();
    }
    let m = read(Path::new(SHIPPED)).unwrap();
    assert!(m.rig.is_some(), "the shipped file has the identified [rig]");
    assert_eq!(m.machine, Machine::thesis());
    // The repository's machines/thesis.toml is the same file.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../machines/thesis.toml");
    assert_eq!(read(Path::new(root)).unwrap(), m);
    assert_eq!(to_toml(&m), std::fs::read_to_string(SHIPPED).unwrap());
}

#[test]
fn round_trip_is_exact_for_any_machine() {
    let mut m =
        Machine::thesis().with_payload(0.123456789, Matrix3::from_diagonal_element(1.0 / 3.0));
    m.base_joint[1] = Vector3::new(0.1 / 7.0, -0.2, 1e-17);
    m.gravity = Vector3::new(0.0, 0.1, -9.80665);
    m.motion.leg_jerk = 12.345678901234567;
    let text = to_toml(&m.into());
    assert_eq!(from_toml(&text).unwrap(), m.into());
    assert_eq!(to_toml(&from_toml(&text).unwrap()), text);
}

/// A calibrated machine (axes off the design's tangents, leg offsets)
/// writes a `[calibration]` group and reads back exactly; the design's
/// machine writes none.
#[test]
fn calibration_round_trips_and_is_refused_by_key() {
    let mut m = Machine::thesis();
    assert!(!to_toml(&m.into()).contains("[calibration]"));
    m.revolute_axis[2] = Vector3::new(0.49, 0.87, 0.01).normalize();
    m.leg_offset = [2e-4, -1.5e-4, 1.0 / 3.0 * 1e-4];
    let text = to_toml(&m.into());
    assert!(text.contains("\n[calibration]\n"));
    assert_eq!(from_toml(&text).unwrap().machine, m);
    assert_eq!(to_toml(&from_toml(&text).unwrap()), text);
    let offsets = "leg_offsets = [0.0002, -0.00015, 3.3333333333333335e-5]";
    assert!(text.contains(offsets), "{text}");
    for (edit, key) in [
        (
            text.replace(offsets, "leg_offsets = [0.0002, -0.00015]"),
            "calibration.leg_offsets",
        ),
        (
            text.replace(offsets, "leg_offsets = [0.3, 0.0, 0.0]"),
            "calibration.leg_offsets",
        ),
        (
            text.replace("revolute_axes = [[", "revolute_axes = [[2.0, "),
            "calibration.revolute_axes[0]",
        ),
        (
            text.replace(offsets, &format!("{offsets}\nleg_zero = 1.0")),
            "calibration.leg_zero",
        ),
    ] {
        let e = from_toml(&edit).unwrap_err();
        assert_eq!(e.key, key, "{e}");
    }
    // Axes are directions: a non-unit one is refused, by key.
    let mut u = m;
    u.revolute_axis[0] *= 1.001;
    let e = from_toml(&to_toml(&u.into())).unwrap_err();
    assert_eq!(e.key, "calibration.revolute_axes", "{e}");
}

#[test]
fn bad_files_name_the_key() {
    let good = to_toml(&Machine::thesis().into());
    for (edit, key) in [
        (
            good.replace("upper_mass = 0.838", "upper_mass = -1.0"),
            "inertia.upper_mass",
        ),
        (
            good.replace("upper_mass = 0.838\n", ""),
            "inertia.upper_mass",
        ),
        (
            good.replace("stroke = [0.25, 0.315]", "stroke = [0.315, 0.25]"),
            "limits.stroke",
        ),
        (
            good.replace("stroke = [0.25, 0.315]", "stroke = [0.25]"),
            "limits.stroke",
        ),
        (good.replace("leg_speed =", "leg_sped ="), "motion.leg_sped"),
        (
            good.replace("z = [0.246, 0.31]", "z = \"high\""),
            "limits.z",
        ),
        (good.replace("[motion]", "[motoin]"), "motoin"),
    ] {
        let e = from_toml(&edit).unwrap_err();
        assert!(
            e.key == key || (key == "motion.leg_sped" && e.key.starts_with("motion")),
            "{key}: {e}"
        );
        assert!(e.to_string().contains(&e.key));
    }
    assert!(from_toml("not toml [").unwrap_err().key.is_empty());
}

#[test]
fn thesis_trajectories_respect_the_motion_limits() {
    let m = Machine::thesis();
    let lim = m.motion;
    assert!((lim.leg_speed - 0.2001).abs() < 1e-3);
    let h = 1e-3;
    for t in ThesisTrajectory::ALL {
        if t == ThesisTrajectory::Corner {
            continue; // a velocity step by definition
        }
        let n = (t.duration() / h) as usize;
        let l: Vec<Vector3<f64>> = (0..=n)
            .map(|k| leg_lengths(&m, &t.sample(k as f64 * h).q).to_vector())
            .collect();
        for k in 2..l.len() - 1 {
            let v = (l[k] - l[k - 1]) / h;
            let a = (l[k + 1] - 2.0 * l[k] + l[k - 1]) / (h * h);
            let j = (l[k + 1] - 3.0 * l[k] + 3.0 * l[k - 1] - l[k - 2]) / (h * h * h);
            assert!(v.amax() < lim.leg_speed, "{} speed {}", t.name(), v.amax());
            assert!(
                a.amax() < lim.leg_acceleration,
                "{} accel {}",
                t.name(),
                a.amax()
            );
            assert!(j.amax() < lim.leg_jerk, "{} jerk {}", t.name(), j.amax());
            let s = t.sample(k as f64 * h);
            assert!(
                s.qd[0].abs() < lim.z_speed && s.qd[1].abs().max(s.qd[2].abs()) < lim.tilt_speed
            );
            assert!(s.qdd[0].abs() < lim.z_acceleration);
            assert!(s.qdd[1].abs().max(s.qdd[2].abs()) < lim.tilt_acceleration);
            let (before, after) = (t.sample((k - 1) as f64 * h), t.sample((k + 1) as f64 * h));
            let jerk = (after.qdd - before.qdd) / (2.0 * h);
            assert!(
                jerk[0].abs() < lim.z_jerk,
                "{} z jerk {}",
                t.name(),
                jerk[0]
            );
            assert!(jerk[1].abs().max(jerk[2].abs()) < lim.tilt_jerk);
        }
    }
}

#[test]
fn the_velocity_drive_group_is_read_checked_and_optional() {
    let shipped = read(Path::new(SHIPPED)).unwrap();
    let v = shipped
        .velocity_drive
        .expect("the shipped file has [velocity_drive]");
    assert_eq!(v.time_constant, [0.005; 3]);
    let text = to_toml(&shipped);
    for (from, to, key) in [
        (
            "time_constant = [0.005, 0.005, 0.005]",
            "time_constant = [0.005, 0.0, 0.005]",
            "velocity_drive.time_constant",
        ),
        (
            "time_constant = [0.005, 0.005, 0.005]",
            "time_constant = [0.005, 0.005]",
            "velocity_drive.time_constant",
        ),
        (
            "max_velocity = 0.25",
            "max_velocity = -1.0",
            "velocity_drive.max_velocity",
        ),
        (
            "max_velocity = 0.25",
            "max_velocity = 0.25\nslew = 3.0",
            "velocity_drive.slew",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let e = from_toml(&text.replace(from, to)).unwrap_err();
        assert_eq!(e.key, key, "{to}: {e}");
    }
    // Without the group, a machine has no velocity drives.
    let without = MachineDescription {
        velocity_drive: None,
        ..shipped
    };
    assert_eq!(from_toml(&to_toml(&without)).unwrap().velocity_drive, None);
}
