//! Random-input tests of the core's public functions (issue 16): whatever
//! the input — random bit patterns, huge, tiny, NaN, ±∞ — every call returns
//! a finite answer or a typed error, and never panics (a panic fails the test).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic

use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rps3_core::bounds;
use rps3_core::dynamics::{self, newton_euler, virtual_work, Wrench};
use rps3_core::kinematics::{ForwardOptions, KinematicModel, LegLengths, Pose};
use rps3_core::{Error, Machine};
use rps3_sim::gcode::{interpret, PathMode, ProgramStart};
use rps3_sim::scenario::{LawKind, Scenario};
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory, WaypointTrajectory};

/// A number drawn from the cases that break code: anything from random bits
/// (NaN, ±∞, subnormals included) to plausible machine values.
fn nasty(rng: &mut StdRng) -> f64 {
    match rng.random_range(0..6) {
        0 => f64::from_bits(rng.random()),
        1 => [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
        ][rng.random_range(0..8)],
        2 => rng.random_range(-1e300..1e300),
        3 => rng.random_range(-1e3..1e3),
        _ => rng.random_range(-0.5..0.5) + if rng.random() { 0.27 } else { 0.0 },
    }
}

fn v3(rng: &mut StdRng) -> Vector3<f64> {
    Vector3::new(nasty(rng), nasty(rng), nasty(rng))
}

/// Plausible values only (half the dynamics cases: the in-scale region).
fn sane3(rng: &mut StdRng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.random_range(-1e3..1e3) * if rng.random() { 1e-3 } else { 1.0 })
}

fn finite(v: impl IntoIterator<Item = f64>) -> bool {
    v.into_iter().all(f64::is_finite)
}

#[test]
fn kinematics_are_finite_or_an_error() {
    let m = Machine::thesis();
    let mut rng = StdRng::seed_from_u64(16);
    for model in [
        rps3_sim::scenario::ModelKind::Thesis.model(),
        rps3_sim::scenario::ModelKind::Exact.model(),
    ] {
        for _ in 0..20_000 {
            let q = Pose::from_vector(v3(&mut rng));
            if let Ok(l) = model.lengths(&m, &q) {
                assert!(finite(l.iter().copied()), "{q:?} → {l:?}");
            }
            if bounds::pose(&q, "q").is_ok() {
                if let Ok(j) = model.jacobian(&m, &q) {
                    assert!(finite(j.iter().copied()), "{q:?}");
                }
            }
            let l = LegLengths::from_vector(v3(&mut rng));
            let guess = Pose::from_vector(v3(&mut rng));
            if let Ok(s) = model.forward(&m, &l, &guess, &ForwardOptions::default()) {
                assert!(finite(s.pose.iter().copied()) && s.residual.is_finite());
                assert!(
                    s.pose.alpha().abs() < 1.6 && s.pose.beta().abs() < 1.6,
                    "{s:?}"
                );
            }
        }
    }
}

#[test]
fn dynamics_in_scale_are_finite_or_an_error() {
    let m = Machine::thesis();
    let mut rng = StdRng::seed_from_u64(61);
    let mut in_scale = 0;
    for i in 0..50_000 {
        let draw = |rng: &mut StdRng| if i % 2 == 0 { sane3(rng) } else { v3(rng) };
        let (q, qd, qdd, f) = (
            Pose::from_vector(draw(&mut rng)),
            draw(&mut rng),
            draw(&mut rng),
            draw(&mut rng),
        );
        let ok = bounds::pose(&q, "q").is_ok()
            && bounds::rate(&qd, "qd").is_ok()
            && bounds::acceleration(&qdd, "qdd").is_ok()
            && bounds::force(&f, "f").is_ok();
        if !ok {
            continue;
        }
        in_scale += 1;
        let e = dynamics::total_energy(&m, &q, &qd);
        // Energy is defined wherever the pose is (no inversion involved).
        assert!(
            e.kinetic.is_finite() && e.potential.is_finite(),
            "{q:?} {qd:?}"
        );
        let w = Wrench {
            force: f,
            moment: f,
        };
        let solutions = [
            virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &w),
            newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &w),
        ];
        for a in solutions.iter().flatten() {
            assert!(
                finite(a.leg.iter().chain(a.workspace.iter()).copied()),
                "{q:?}"
            );
        }
        if let Ok(a) = dynamics::forward_dynamics(&m, &q, &qd, &f, &Wrench::zero()) {
            assert!(finite(a.iter().copied()), "{q:?} {qd:?} {f:?}");
        }
    }
    assert!(
        in_scale > 1_000,
        "the generator must reach the in-scale region ({in_scale})"
    );
}

#[test]
fn machines_are_valid_or_refused_and_valid_ones_round_trip() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut valid = 0;
    for _ in 0..5_000 {
        let mut m = Machine::thesis();
        match rng.random_range(0..8) {
            0 => m.base_joint[rng.random_range(0..3)].x = nasty(&mut rng),
            1 => m.limits.stroke.max = nasty(&mut rng),
            2 => m.limits.alpha.min = nasty(&mut rng),
            3 => m.mass.platform_mass = nasty(&mut rng),
            4 => m.mass.lower_com = nasty(&mut rng),
            5 => m.gravity.z = nasty(&mut rng),
            6 => m.motion.leg_speed = nasty(&mut rng),
            _ => m.mass.platform_inertia[(0, 0)] = nasty(&mut rng),
        }
        if m.validate().is_ok() {
            valid += 1;
            let back =
                rps3_sim::machine_file::from_toml(&rps3_sim::machine_file::to_toml(&m.into()))
                    .unwrap();
            assert_eq!(back, m.into());
        } else {
            assert!(
                rps3_sim::machine_file::from_toml(&rps3_sim::machine_file::to_toml(&m.into()))
                    .is_err()
            );
        }
    }
    assert!(valid > 100);
}

#[test]
fn waypoint_durations_are_bounded() {
    let mut rng = StdRng::seed_from_u64(3);
    let pts = [Pose::new(0.27, 0.0, 0.0), Pose::new(0.28, 0.05, -0.05)];
    for _ in 0..20_000 {
        let feed = Vector3::repeat(nasty(&mut rng).abs());
        if let Ok(w) = WaypointTrajectory::new(&pts, feed) {
            assert!(
                w.duration() > 0.0 && w.duration() <= bounds::MAX_DURATION,
                "{feed:?}"
            );
        }
    }
}

#[test]
fn scenario_settings_are_taken_or_refused_and_a_valid_scenario_is_bounded() {
    use rps3_core::kinematics::exact::AnyModel;
    use rps3_core::kinematics::ThesisModel;
    use rps3_sim::settings::{file, gain_names, setting_names};
    let mut rng = StdRng::seed_from_u64(11);
    let names = setting_names();
    let gains = gain_names();
    let mut built = 0;
    for i in 0..20_000 {
        let law = LawKind::ALL[i % LawKind::ALL.len()];
        let value = |rng: &mut StdRng| -> toml::Value {
            let xs = [nasty(rng), nasty(rng), nasty(rng)];
            match rng.random_range(0..5) {
                0 => toml::Value::Float(xs[0]),
                1 => toml::Value::Integer(rng.random_range(-5..2_000_000)),
                2 => toml::Value::Array(xs.iter().map(|x| toml::Value::Float(*x)).collect()),
                3 => toml::Value::Boolean(rng.random()),
                _ => toml::Value::String(
                    [
                        "ideal",
                        "motor",
                        "pose",
                        "leg_euler",
                        "thesis",
                        "exact",
                        "zero",
                        "",
                        "rig",
                        "arx",
                    ][rng.random_range(0..10)]
                    .into(),
                ),
            }
        };
        let mut table = toml::Table::new();
        for _ in 0..3 {
            let name = names[rng.random_range(0..names.len())];
            if !matches!(name, "controller" | "trajectory" | "gains") {
                table.insert(name.into(), value(&mut rng));
            }
        }
        if rng.random() {
            let mut g = toml::Table::new();
            g.insert(
                gains[rng.random_range(0..gains.len())].into(),
                value(&mut rng),
            );
            table.insert("gains".into(), toml::Value::Table(g));
        }
        let Ok(mut settings) = file::from_table(table) else {
            continue;
        };
        settings.controller = Some(law);
        settings.trajectory = Some(ThesisTrajectory::Trajectory2);
        if let Ok(s) = Scenario::from_settings(
            ThesisTrajectory::Trajectory2,
            &settings,
            rps3_core::Machine::thesis(),
            AnyModel::Thesis(ThesisModel),
            None,
        ) {
            built += 1;
            let n = s.cycles();
            assert!((1..1_000_000_000_000).contains(&n), "{n}");
        }
    }
    assert!(built > 20, "{built} of the random scenarios were valid");
}

#[test]
fn gcode_soup_is_read_or_refused() {
    let mut rng = StdRng::seed_from_u64(12);
    let start = ProgramStart {
        pose: Pose::new(0.27, 0.0, 0.0),
        path: PathMode::ExactStop,
    };
    let alphabet: Vec<char> = "GMZABFPNXT0123456789.-+ ;()%\n\t#[]=eEéλ\u{0}"
        .chars()
        .collect();
    let seeds = [
        "G21 G90 G1 Z271 A2 B-1 F100\nG4 P0.5\nM2\n",
        "G93 G1 Z270 F6\nG64 P0.01 A1\n",
    ];
    for i in 0..20_000 {
        let text: String = if i % 2 == 0 {
            (0..rng.random_range(0..80))
                .map(|_| alphabet[rng.random_range(0..alphabet.len())])
                .collect()
        } else {
            // A valid program with one character changed.
            let mut c: Vec<char> = seeds[i % 4 / 2].chars().collect();
            let k = rng.random_range(0..c.len());
            c[k] = alphabet[rng.random_range(0..alphabet.len())];
            c.into_iter().collect()
        };
        let r = interpret(&text, &start, |m| {
            assert!(finite(m.end.iter().copied()), "{text:?}");
            Ok(())
        });
        if let Err(e) = r {
            assert!(e.line >= 1 && e.column >= 1, "{text:?}: {e}");
        }
    }
}

#[test]
fn out_of_scale_inputs_are_named() {
    assert_eq!(
        bounds::pose(&Pose::new(0.27, 1e200, 0.0), "guess"),
        Err(Error::OutOfScale {
            input: "guess",
            bound: bounds::MAX_ANGLE
        })
    );
    assert!(ThesisTrajectory::Trajectory2.duration() < bounds::MAX_DURATION);
}

#[test]
fn the_polyline_index_is_exact() {
    use rps3_sim::trajectory::PolylineIndex;
    let mut rng = StdRng::seed_from_u64(5);
    for n in [1usize, 2, 63, 64, 65, 300] {
        // A wandering path, repeated points included (zero-length segments).
        let mut path = vec![Vector3::zeros()];
        for _ in 1..n {
            let last = *path.last().unwrap();
            let step = if rng.random_bool(0.1) {
                Vector3::zeros()
            } else {
                sane3(&mut rng) * 1e-3
            };
            path.push(last + step);
        }
        let index = PolylineIndex::new(&path);
        for _ in 0..200 {
            let p = sane3(&mut rng) * 1e-3;
            let (from, to) = (rng.random_range(0..n + 2), rng.random_range(0..n + 70));
            let brute = if n == 1 {
                (p - path[0]).norm()
            } else {
                (from..to.min(n - 1))
                    .map(|j| {
                        let (a, b) = (path[j], path[j + 1]);
                        let ab = b - a;
                        let s = if ab.norm_squared() > 0.0 {
                            ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                        } else {
                            0.0
                        };
                        (p - (a + ab * s)).norm()
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let d = index.distance(&p, from, to);
            assert!(
                d == brute || (d - brute).abs() <= 1e-15 * brute.max(1.0),
                "n {n} {from}..{to}: {d} vs {brute}"
            );
        }
    }
}
