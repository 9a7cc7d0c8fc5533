//! f32 against f64: the one generic firmware path in both precisions. The
//! f64 result is the reference; each test states the bound f32 must hold.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
#[path = "../../rps3-core/tests/common/mod.rs"]
mod common;

use common::{random_feasible_pose, rng};
use nalgebra::Vector3;
use rps3_core::kinematics::{
    exact::ExactModel, forward_kinematics, inverse_kinematics, leg_lengths, length_jacobian,
    ForwardOptions, KinematicModel, LegLengths, Pose, ThesisModel,
};
use rps3_core::Machine;

/// Every pose of a 13³ grid over the total orientation workspace whose legs
/// are inside the stroke (the workspace of Fig. 2.22).
fn workspace_grid(m: &Machine) -> Vec<Pose> {
    let n = 13;
    let at = |k: usize, r: &rps3_core::machine::Range| {
        r.min + (r.max - r.min) * (k as f64 + 0.5) / n as f64
    };
    let mut out = Vec::new();
    for iz in 0..n {
        for ia in 0..n {
            for ib in 0..n {
                let q = Pose::new(
                    at(iz, &m.limits.z),
                    at(ia, &m.limits.alpha),
                    at(ib, &m.limits.beta),
                );
                if inverse_kinematics(m, &q).is_ok() {
                    out.push(q);
                }
            }
        }
    }
    out
}

/// Per-cycle motions a warm start sees: a 1 kHz and a 10 ms servo on the
/// fastest thesis paths (z 5 mm/s, tilts 0.2 rad/s), both directions.
fn warm_offsets() -> [Vector3<f64>; 4] {
    [
        Vector3::new(5e-6, 2e-4, -2e-4),
        Vector3::new(-5e-6, -2e-4, 2e-4),
        Vector3::new(5e-5, 2e-3, 2e-3),
        Vector3::new(-5e-5, -2e-3, -2e-3),
    ]
}

#[test]
fn f32_forward_kinematics_agrees_with_f64_over_the_workspace_grid() {
    let m64 = Machine::thesis();
    let m32: Machine<f32> = m64.cast();
    let grid = workspace_grid(&m64);
    assert!(grid.len() > 500, "{} grid poses", grid.len());
    let (mut worst_z, mut worst_angle, mut most_iterations) = (0.0f64, 0.0f64, 0);
    for q in &grid {
        let l64 = leg_lengths(&m64, q);
        let l32: LegLengths<f32> = l64.cast();
        for d in warm_offsets() {
            let guess = *q - d;
            let exact =
                forward_kinematics(&ThesisModel, &m64, &l64, &guess, &ForwardOptions::servo())
                    .unwrap();
            let sol = forward_kinematics(
                &ThesisModel,
                &m32,
                &l32,
                &guess.cast(),
                &ForwardOptions::servo(),
            )
            .unwrap_or_else(|e| panic!("f32 FK at {q:?} from {guess:?}: {e}"));
            let p: Pose = sol.pose.cast();
            worst_z = worst_z.max((p.z() - exact.pose.z()).abs());
            worst_angle = worst_angle
                .max((p.alpha() - exact.pose.alpha()).abs())
                .max((p.beta() - exact.pose.beta()).abs());
            most_iterations = most_iterations.max(sol.iterations);
        }
    }
    eprintln!(
        "f32 FK, {} poses x 4 warm starts: z within {worst_z:e} m, angles {worst_angle:e} rad, \
         at most {most_iterations} iterations",
        grid.len()
    );
    assert!(worst_z <= 1e-7, "z off by {worst_z:e} m");
    assert!(worst_angle <= 1e-6, "angle off by {worst_angle:e} rad");
    // The cap (8) never acts: a warm start converges in a few steps.
    assert!(most_iterations <= 4, "{most_iterations} iterations");
}

#[test]
fn f32_forward_kinematics_stops_at_the_rounding_floor_instead_of_the_cap() {
    // Lengths of an exact pose, f32 guess equal to it: the residual is
    // rounding only; FK must accept it (0 or 1 steps), not step to the cap.
    let m64 = Machine::thesis();
    let m32: Machine<f32> = m64.cast();
    let mut r = rng(32);
    for _ in 0..200 {
        let q = random_feasible_pose(&m64, &mut r);
        let l32: LegLengths<f32> = leg_lengths(&m64, &q).cast();
        let sol = forward_kinematics(
            &ThesisModel,
            &m32,
            &l32,
            &q.cast(),
            &ForwardOptions::servo(),
        )
        .unwrap();
        assert!(sol.iterations <= 2, "{} iterations", sol.iterations);
    }
    // The servo tolerance is one ulp of 0.35 m in f32, 1e-14 m in f64.
    assert_eq!(
        ForwardOptions::<f32>::servo().tolerance,
        f32::EPSILON * 0.35
    );
    assert_eq!(ForwardOptions::<f64>::servo().tolerance, 1e-14);
}

#[test]
fn f32_inverse_kinematics_and_jacobian_track_f64() {
    let m64 = Machine::thesis();
    let m32: Machine<f32> = m64.cast();
    let mut r = rng(33);
    for _ in 0..500 {
        let q = random_feasible_pose(&m64, &mut r);
        let q32: Pose<f32> = q.cast();
        let l64 = leg_lengths(&m64, &q);
        let l32: LegLengths = leg_lengths(&m32, &q32).cast();
        // Lengths: a few ulps of 0.3 m in f32 (ulp 3e-8 m).
        assert!((l32 - l64).amax() < 1e-7, "{:e}", (l32 - l64).amax());
        let j64 = length_jacobian(&m64, &q);
        let j32 = length_jacobian(&m32, &q32).map(f64::from);
        assert!(
            (j32 - j64).amax() < 1e-6 * j64.amax(),
            "{:e}",
            (j32 - j64).amax()
        );
    }
}

#[test]
fn f32_exact_model_tracks_f64() {
    let m64 = Machine::thesis();
    let m32: Machine<f32> = m64.cast();
    let model = ExactModel::default();
    let mut r = rng(34);
    for _ in 0..100 {
        let q = random_feasible_pose(&m64, &mut r);
        let (l64, _) = model.lengths_and_jacobian(&m64, &q).unwrap();
        let (l32, _) = model.lengths_and_jacobian(&m32, &q.cast()).unwrap();
        let l32: LegLengths = l32.cast();
        assert!((l32 - l64).amax() < 2e-7, "{:e}", (l32 - l64).amax());
        let guess = q - Vector3::new(1e-5, 1e-3, -1e-3);
        let fk = model
            .forward(&m32, &l64.cast(), &guess.cast(), &ForwardOptions::servo())
            .unwrap();
        let p: Pose = fk.pose.cast();
        assert!((p - q).amax() < 2e-6, "{:e}", (p - q).amax());
    }
}

#[test]
fn f32_sine_and_cosine_are_within_one_ulp_of_one_of_f64() {
    use rps3_core::scalar::sin_cos_f32;
    let mut worst = 0.0f64;
    // Dense over the poses' range, sparser out to the API's angle bound.
    let xs = (-200_000..=200_000)
        .map(|k| k as f64 * 1e-5)
        .chain((-100_000..=100_000).map(|k| k as f64 * 1e-2));
    for x in xs {
        let x32 = x as f32;
        let (s, c) = sin_cos_f32(x32);
        let (s64, c64) = libm::sincos(f64::from(x32));
        worst = worst
            .max((f64::from(s) - s64).abs())
            .max((f64::from(c) - c64).abs());
    }
    eprintln!("sin_cos_f32: largest error {worst:e}");
    assert!(worst <= f64::from(f32::EPSILON), "{worst:e}");
    assert!(sin_cos_f32(f32::NAN).0.is_nan() && sin_cos_f32(f32::INFINITY).1.is_nan());
    assert!(sin_cos_f32(2e4).0.is_nan());
    assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
}

/// Leg position and true-contour IAE (z, (α, β)) of one scenario run in
/// `precision`, ideal sensor.
fn iaes(
    trajectory: rps3_sim::trajectory::ThesisTrajectory,
    law: rps3_sim::scenario::LawKind,
    dt: f64,
    precision: &str,
) -> [f64; 3] {
    use rps3_sim::scenario::Scenario;
    use rps3_sim::sim::IaeAccumulator;
    let mut s = Scenario::thesis_run(trajectory, law);
    s.set_dt(dt).unwrap();
    s.precision =
        <rps3_core::scalar::Precision as rps3_sim::settings::Named>::from_name(precision).unwrap();
    let mut acc = IaeAccumulator::new();
    let summary = s.run(&mut acc).unwrap();
    assert!(
        summary.fault.is_none(),
        "{law:?} on {trajectory:?} at {dt} s in {precision}: {:?}",
        summary.fault
    );
    let iae = acc.summary().iae;
    [iae.leg_position, iae.path_distance_z, iae.path_distance_ab]
}

/// The f32 controller inside the f64 plant against the f64 controller, on
/// trajectories 2, 4 and the corner at T = 1 ms and 10 ms, for every
/// position law and the force laws, judged on what the plant did (leg
/// position error, true distance to the path), not the controllers' own
/// estimates:
///
/// Differences below what an f32 controller resolves at all — four f32
/// ulps of a 0.35 m leg, 1.7e-7 m, and of a 0.38 rad tilt, 1.2e-7 rad —
/// count as agreement (trajectory 4's true z distance is ~1e-12 m: the
/// spiral's z passes every height, so there is nothing to compare).
///
/// * leg position IAE within 2 % everywhere;
/// * true contour IAE in (α, β) within 2 % (the closest call is CCPM on
///   trajectory 4 at 1 ms, whose difference is inside the floor: its V̄ is the direction of `q̇_a + q̇_d`, and `q̇_a`, a backward
///   difference of f32 poses resolved to ~5e-7 rad, carries ~5e-4 rad/s of
///   noise at 1 kHz);
/// * true contour IAE in z within 2 % where z moves (trajectory 4); where
///   the path's z is constant (trajectory 2, the corner) (3.5) switches at a
///   z rate of 1e-9 m/s: f64 resolves the controller's own sub-nanometre z
///   drift per cycle and keeps V̄ (the z contour estimate is then zero), f32
///   reads z to 3e-8 m, sees no z motion in many cycles and falls back to
///   the whole z error, which it then corrects — there f32 must be no worse
///   than f64 (2 %), not equal.
#[test]
fn f32_controllers_track_f64_controllers() {
    use rps3_sim::scenario::LawKind;
    use rps3_sim::trajectory::ThesisTrajectory as Tr;
    let laws = [
        LawKind::Pid,
        LawKind::Ccs,
        LawKind::Ccpm,
        LawKind::Fc,
        LawKind::FcCcs,
        LawKind::FcCcpm,
    ];
    let mut failures = Vec::new();
    let mut worst = [0.0f64; 3];
    for trajectory in [Tr::Trajectory2, Tr::Trajectory4, Tr::Corner] {
        for law in laws {
            for dt in [1e-3, 1e-2] {
                let a = iaes(trajectory, law, dt, "f64");
                let b = iaes(trajectory, law, dt, "f32");
                let floor = [
                    4.0 * f64::from(f32::EPSILON) * 0.35,
                    4.0 * f64::from(f32::EPSILON) * 0.35,
                    4.0 * f64::from(f32::EPSILON) * 0.38,
                ];
                // The difference beyond the floor, relative to the f64 IAE.
                let rel = |k: usize| {
                    let d = b[k] - a[k];
                    if d.abs() <= floor[k] {
                        0.0
                    } else {
                        d / a[k]
                    }
                };
                let z_constant = trajectory != Tr::Trajectory4;
                let checks = [
                    ("leg position", rel(0).abs() <= 0.02),
                    (
                        "true contour z",
                        if z_constant {
                            rel(1) <= 0.02
                        } else {
                            rel(1).abs() <= 0.02
                        },
                    ),
                    ("true contour ab", rel(2).abs() <= 0.02),
                ];
                for (k, (column, ok)) in checks.iter().enumerate() {
                    if k != 1 || !z_constant {
                        worst[k] = worst[k].max(rel(k).abs());
                    }
                    if !ok {
                        failures.push(format!(
                            "{law:?} {trajectory:?} {dt} s {column}: f64 {:e}, f32 {:e}",
                            a[k], b[k]
                        ));
                    }
                }
            }
        }
    }
    eprintln!(
        "f32 vs f64 controllers, largest relative IAE difference: leg position {:.2} %, \
         true contour z where z moves {:.2} %, (alpha, beta) {:.2} %",
        100.0 * worst[0],
        100.0 * worst[1],
        100.0 * worst[2]
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Both inverse-dynamics formulations and forward dynamics in f32 against
/// f64 over random states in the workspace: the leg forces within 1e-5 of
/// their largest magnitude, the accelerations within 1e-4 of theirs (forward
/// dynamics solves with the mass matrix, whose conditioning the f32 rounding
/// of the inverse's forces passes through).
#[test]
fn f32_dynamics_track_f64() {
    use common::random_vec;
    use rps3_core::dynamics::{forward_dynamics, newton_euler, virtual_work, Wrench};
    let m64 = Machine::thesis();
    let m32: Machine<f32> = m64.cast();
    let mut r = rng(35);
    let (mut worst_ne, mut worst_vw, mut worst_fd) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..500 {
        let q = random_feasible_pose(&m64, &mut r);
        let qd = random_vec(&mut r, [0.05, 0.5, 0.5]);
        let qdd = random_vec(&mut r, [0.5, 5.0, 5.0]);
        let cast = |v: &Vector3<f64>| v.map(|x| x as f32);
        let (q32, qd32, qdd32) = (q.cast::<f32>(), cast(&qd), cast(&qdd));
        let ne64 = newton_euler::inverse_dynamics(&m64, &q, &qd, &qdd, &Wrench::zero()).unwrap();
        let vw64 = virtual_work::inverse_dynamics(&m64, &q, &qd, &qdd, &Wrench::zero()).unwrap();
        let ne32 =
            newton_euler::inverse_dynamics(&m32, &q32, &qd32, &qdd32, &Wrench::zero()).unwrap();
        let vw32 =
            virtual_work::inverse_dynamics(&m32, &q32, &qd32, &qdd32, &Wrench::zero()).unwrap();
        let scale = ne64.leg.amax().max(1.0);
        worst_ne = worst_ne.max((ne32.leg.map(f64::from) - ne64.leg).amax() / scale);
        worst_vw = worst_vw.max((vw32.leg.map(f64::from) - vw64.leg).amax() / scale);
        let fd64 = forward_dynamics(&m64, &q, &qd, &ne64.leg, &Wrench::zero()).unwrap();
        let fd32 = forward_dynamics(&m32, &q32, &qd32, &ne32.leg, &Wrench::zero()).unwrap();
        // Forward dynamics of the inverse's forces gives back q̈ (in either scalar).
        worst_fd = worst_fd.max((fd32.map(f64::from) - fd64).amax() / qdd.amax().max(1.0));
    }
    eprintln!("f32 dynamics: Newton-Euler {worst_ne:e}, virtual work {worst_vw:e}, forward {worst_fd:e} (relative)");
    assert!(worst_ne <= 1e-5 && worst_vw <= 1e-5 && worst_fd <= 1e-4);
}

/// Differences of near-equal lengths: the leg contour error
/// `IK(q_a + E_c) − L` (3.14) subtracts two ~0.3 m lengths to get a few µm.
/// In f32 its error is absolute, a few ulps of the lengths (ulp 3e-8 m at
/// 0.3 m) — 30× below the 1 µm scale the measurement already carries — not
/// relative to the small difference; no reformulation is needed for it.
#[test]
fn f32_leg_contour_error_carries_an_absolute_error_of_a_few_length_ulps() {
    use rps3_core::control::leg_contour_error;
    let m64 = Machine::thesis();
    let m32: Machine<f32> = m64.cast();
    let mut r = rng(41);
    let ulp = f64::from(f32::EPSILON) * 0.35;
    let mut worst: f64 = 0.0;
    for k in 0..2000 {
        let q = random_feasible_pose(&m64, &mut r);
        // Contour errors of 1–10 µm (rad at the 0.1 m arm), measured lengths
        // a few µm off the pose's own.
        let s = 1e-6 * (1.0 + (k % 10) as f64);
        let e_c = Vector3::new(s, -0.5 * s * 10.0, 0.3 * s * 10.0);
        let measured = leg_lengths(&m64, &q).map(|l| l + 2e-6);
        let e64 = leg_contour_error(&ThesisModel, &m64, &q, &e_c, &measured).unwrap();
        let e32 = leg_contour_error(
            &ThesisModel,
            &m32,
            &q.cast(),
            &e_c.map(|x| x as f32),
            &measured.cast(),
        )
        .unwrap()
        .map(f64::from);
        worst = worst.max((e32 - e64).amax());
    }
    assert!(worst < 4.0 * ulp, "{worst:e} m against ulp {ulp:e} m");
}

/// Integrators: the PID's integral in f32 sums increments of ~1e-6 into a
/// value of ~1e-3; each sum rounds by half an ulp of the integral. Fed the
/// same error sequence open loop (no feedback to correct it: the worst
/// case) for 100 000 cycles, 100 s at 1 kHz, f32 stays within a tenth of a
/// µm of f64 — below the scale's resolution, so a plain sum suffices (a
/// closed loop also removes the drift it sees).
#[test]
fn f32_integrators_drift_below_the_scale_resolution_over_100_s() {
    use rps3_core::control::{IncrementalPid, PidGains};
    let s = rps3_sim::actuator::metres_per_control_unit();
    let g64 = rps3_sim::presets::TABLE_3_1_CCS
        .position
        .with_output_scale(s);
    let g32: PidGains<f32> = g64.cast();
    let (mut p64, mut p32) = (IncrementalPid::<f64>::new(), IncrementalPid::<f32>::new());
    let mut r = rng(43);
    let mut worst: f64 = 0.0;
    for k in 0..100_000 {
        // A µm-scale error with a slow bias, as a tracking error has.
        let e = 2e-6 * (k as f64 * 1e-3).sin() + rand::Rng::random_range(&mut r, -1e-6..1e-6);
        let u64 = p64.step(&g64, e, 0.0, 1e-3);
        let u32 = p32.step(&g32, e as f32, 0.0, 1e-3);
        worst = worst.max((f64::from(u32) - u64).abs());
    }
    assert!(worst < 1e-7, "{worst:e} m");
}
