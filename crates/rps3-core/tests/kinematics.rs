//! Kinematics properties: thesis example, FK∘IK, Jacobians against finite
//! differences, acceleration against differentiated velocity, workspace.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
mod common;

use common::{random_feasible_pose, random_vec, rng};
use core::f64::consts::PI;
use nalgebra::Vector3;
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{
    self, angular_velocity_map, condition_number, forward_kinematics, inverse_kinematics,
    jacobian::{ball_joint_jacobian, length_jacobian_from},
    leg_lengths, leg_motion, length_jacobian, link_jacobians, z_range, ForwardOptions,
    KinematicModel, LegGeometry, ThesisModel,
};
use rps3_core::Machine;

#[test]
fn ik_matches_thesis_forward_kinematics_example() {
    let m = Machine::thesis();
    let l = leg_lengths(&m, &Pose::new(0.270, PI / 18.0, PI / 20.0)).to_vector() * 1000.0;
    // Thesis §2.3 prints (256.28, 268.6, 297.07) mm: agree to its printed digits.
    let printed = [256.28, 268.60, 297.07];
    for i in 0..3 {
        assert!(
            (l[i] - printed[i]).abs() < 0.005,
            "leg {}: {} mm",
            i + 1,
            l[i]
        );
    }
}

#[test]
fn fk_from_thesis_guess_converges_in_at_most_four_iterations() {
    let m = Machine::thesis();
    let q = Pose::new(0.270, PI / 18.0, PI / 20.0);
    let l = leg_lengths(&m, &q);
    let guess = Pose::new(0.280, PI / 22.0, PI / 22.0);
    let sol = forward_kinematics(&ThesisModel, &m, &l, &guess, &ForwardOptions::default()).unwrap();
    assert!(sol.iterations <= 4, "{} iterations", sol.iterations);
    assert!((sol.pose - q).amax() < 1e-12);
    assert!(sol.residual <= 1e-14);
}

#[test]
fn fk_inverts_ik_over_the_workspace_grid() {
    let m = Machine::thesis();
    let n = 13;
    let mut worst: f64 = 0.0;
    let mut count = 0;
    let mut max_iter = 0;
    for iz in 0..n {
        for ia in 0..n {
            for ib in 0..n {
                let f = |k: usize, r: &rps3_core::machine::Range| {
                    r.min + (r.max - r.min) * (k as f64 + 0.5) / n as f64
                };
                let q = Pose::new(
                    f(iz, &m.limits.z),
                    f(ia, &m.limits.alpha),
                    f(ib, &m.limits.beta),
                );
                let Ok(legs) = inverse_kinematics(&m, &q) else {
                    continue;
                };
                let sol = ThesisModel
                    .forward(&m, &legs.length, &m.home_pose(), &ForwardOptions::default())
                    .unwrap();
                worst = worst.max((sol.pose - q).amax());
                max_iter = max_iter.max(sol.iterations);
                count += 1;
            }
        }
    }
    assert!(count > 200, "only {count} feasible grid points");
    assert!(worst <= 1e-12, "worst round-trip error {worst:e}");
    println!("FK∘IK: {count} feasible points, worst error {worst:e}, at most {max_iter} iterations from home");
}

#[test]
fn warm_started_fk_converges_in_one_or_two_iterations() {
    let m = Machine::thesis();
    let mut r = rng(7);
    for _ in 0..200 {
        let q = random_feasible_pose(&m, &mut r);
        let guess = q + random_vec(&mut r, [1e-5, 1e-4, 1e-4]);
        let sol = forward_kinematics(
            &ThesisModel,
            &m,
            &leg_lengths(&m, &q),
            &guess,
            &ForwardOptions::default(),
        )
        .unwrap();
        assert!(sol.iterations <= 2);
        assert!((sol.pose - q).amax() < 1e-12);
    }
}

#[test]
fn jacobian_equals_central_differences_of_ik() {
    let m = Machine::thesis();
    let mut r = rng(1);
    let h = 1e-6;
    for _ in 0..500 {
        let q = random_feasible_pose(&m, &mut r);
        let j = length_jacobian(&m, &q);
        for k in 0..3 {
            let mut dq = Vector3::zeros();
            dq[k] = h;
            let fd = (leg_lengths(&m, &(q + dq)) - leg_lengths(&m, &(q - dq))) / (2.0 * h);
            assert!((j.column(k) - fd).amax() < 1e-9, "column {k} at {q:?}");
        }
    }
}

#[test]
fn thesis_jacobian_2_20_is_the_beta_zero_case() {
    let m = Machine::thesis();
    let thesis_form = |q: &Pose| {
        let g = LegGeometry::at(&m, q);
        let mut j = nalgebra::Matrix3::zeros();
        for i in 0..3 {
            let c = g.arm[i].cross(&g.unit[i]);
            j[(i, 0)] = g.unit[i].z;
            j[(i, 1)] = c.x;
            j[(i, 2)] = c.y;
        }
        j
    };
    let flat = Pose::new(0.27, 0.2, 0.0);
    assert!((thesis_form(&flat) - length_jacobian(&m, &flat)).amax() < 1e-15);
    let tilted = Pose::new(0.27, 0.2, 0.3);
    assert!((thesis_form(&tilted) - length_jacobian(&m, &tilted)).amax() > 1e-3);
    // The named (2.20) the thesis's CCPM uses is this form at every pose.
    for q in [flat, tilted, Pose::new(0.29, -0.3, -0.25)] {
        assert!(
            (thesis_form(&q) - rps3_core::kinematics::thesis_length_jacobian(&m, &q)).amax()
                < 1e-15
        );
    }
}

#[test]
fn acceleration_kinematics_equal_derivatives_of_velocity_kinematics() {
    let m = Machine::thesis();
    let mut r = rng(2);
    let h = 1e-6;
    for _ in 0..200 {
        let q = random_feasible_pose(&m, &mut r);
        let qd = random_vec(&mut r, [0.02, 0.5, 0.5]);
        let qdd = random_vec(&mut r, [0.2, 5.0, 5.0]);
        // State along q(t) = q + qd t + qdd t²/2.
        let at = |t: f64| {
            leg_motion(
                &m,
                &(q + qd * t + qdd * (t * t / 2.0)),
                &(qd + qdd * t),
                &qdd,
            )
        };
        let (mm, m0, mp) = (at(-h), at(0.0), at(h));
        let d = |a: Vector3<f64>, b: Vector3<f64>| (b - a) / (2.0 * h);
        assert!((d(mm.length_rate, mp.length_rate) - m0.length_acceleration).amax() < 1e-6);
        assert!(
            (d(
                mm.geometry.length.to_vector(),
                mp.geometry.length.to_vector()
            ) - m0.length_rate)
                .amax()
                < 1e-8
        );
        let p = |x: &rps3_core::kinematics::LegMotion| x.platform.angular_velocity;
        assert!((d(p(&mm), p(&mp)) - m0.platform.angular_acceleration).amax() < 1e-6);
        for i in 0..3 {
            assert!(
                (d(mm.ball_velocity[i], mp.ball_velocity[i]) - m0.ball_acceleration[i]).amax()
                    < 1e-6
            );
            assert!(
                (d(mm.angular_velocity[i], mp.angular_velocity[i]) - m0.angular_acceleration[i])
                    .amax()
                    < 1e-5
            );
            // Legs do not spin.
            assert!(m0.angular_velocity[i].dot(&m0.geometry.unit[i]).abs() < 1e-12);
            // n × S derivative check: ṅ = w × n.
            let nd = d(mm.geometry.unit[i], mp.geometry.unit[i]);
            assert!((nd - m0.angular_velocity[i].cross(&m0.geometry.unit[i])).amax() < 1e-7);
        }
        // The platform angular velocity is that of R: [ω]× = Ṙ Rᵀ.
        let rot = |x: &rps3_core::kinematics::LegMotion| x.geometry.rotation;
        let rdot = (rot(&mp) - rot(&mm)) / (2.0 * h);
        let w = (rdot * rot(&m0).transpose()).transpose();
        let skew = Vector3::new(
            w[(2, 1)] - w[(1, 2)],
            w[(0, 2)] - w[(2, 0)],
            w[(1, 0)] - w[(0, 1)],
        ) * -0.5;
        assert!((skew - m0.platform.angular_velocity).amax() < 1e-8);
    }
}

#[test]
fn link_jacobians_reproduce_link_velocities() {
    let m = Machine::thesis();
    let mut r = rng(3);
    for _ in 0..100 {
        let q = random_feasible_pose(&m, &mut r);
        let qd = random_vec(&mut r, [0.02, 0.5, 0.5]);
        let mo = leg_motion(&m, &q, &qd, &Vector3::zeros());
        let lj = link_jacobians(&m, &mo.geometry, q[2]);
        assert!((lj.platform - length_jacobian(&m, &q)).amax() < 1e-14);
        for i in 0..3 {
            let ir = lj.leg_frame[i];
            // Leg frame z axis is the leg.
            assert!((ir * mo.geometry.unit[i] - Vector3::z()).amax() < 1e-14);
            let n = mo.geometry.unit[i];
            let w = mo.angular_velocity[i];
            let v_d = w.cross(&n) * m.mass.lower_com;
            let v_u =
                n * mo.length_rate[i] + w.cross(&n) * (mo.geometry.length[i] - m.mass.upper_com);
            let lower = lj.lower[i] * qd;
            let upper = lj.upper[i] * qd;
            assert!((lower.fixed_rows::<3>(0) - ir * v_d).amax() < 1e-13);
            assert!((lower.fixed_rows::<3>(3) - ir * w).amax() < 1e-12);
            assert!((upper.fixed_rows::<3>(0) - ir * v_u).amax() < 1e-13);
            assert!(
                (ball_joint_jacobian(&mo.geometry.arm[i], q[2]) * qd - mo.ball_velocity[i]).amax()
                    < 1e-15
            );
        }
        let _ = length_jacobian_from(&mo.geometry, q[2]);
        let _ = angular_velocity_map(q[2]);
    }
}

#[test]
fn jacobian_is_well_conditioned_in_the_workspace() {
    let m = Machine::thesis();
    let mut r = rng(4);
    for _ in 0..200 {
        let q = random_feasible_pose(&m, &mut r);
        let j = length_jacobian(&m, &q);
        assert!(j.determinant().abs() > 1e-3);
        let c = condition_number(&j);
        assert!((1.0..100.0).contains(&c), "cond {c}");
    }
    assert_eq!(
        condition_number(&nalgebra::Matrix3::<f64>::zeros()),
        f64::INFINITY
    );
}

#[test]
fn workspace_bounds_are_tight() {
    // The drawing, and a machine whose encoder zeros are off (the stroke
    // bounds the readings, the lengths less the offsets).
    let offset = Machine {
        leg_offset: [3e-3, -4e-3, 1e-2],
        ..Machine::thesis()
    };
    for m in [Machine::thesis(), offset] {
        let mut reachable = 0;
        for ia in 0..15 {
            for ib in 0..15 {
                let a = -0.37 + 0.74 * ia as f64 / 14.0;
                let b = -0.37 + 0.74 * ib as f64 / 14.0;
                let Some(zr) = z_range(&m, a, b) else {
                    continue;
                };
                reachable += 1;
                assert!(zr.min <= zr.max);
                // Inside: every leg in stroke; just outside: some limit violated.
                for frac in [0.0, 0.5, 1.0] {
                    let z = zr.min + frac * (zr.max - zr.min);
                    let r = m.reading_of_length(&leg_lengths(&m, &Pose::new(z, a, b)));
                    assert!(r
                        .iter()
                        .all(|x| *x >= m.limits.stroke.min - 1e-12
                            && *x <= m.limits.stroke.max + 1e-12));
                }
                for z in [zr.min - 1e-6, zr.max + 1e-6] {
                    let r = m.reading_of_length(&leg_lengths(&m, &Pose::new(z, a, b)));
                    let in_stroke = r.iter().all(|x| m.limits.stroke.contains_closed(*x));
                    assert!(!in_stroke || !m.limits.z.contains_closed(z));
                }
            }
        }
        assert!(reachable > 100);
        assert!(z_range(&m, 0.5, 0.0).is_none());
        assert!(z_range(&m, f64::NAN, 0.0).is_none());
    }
    let _ = kinematics::check_pose::<f64>;
}
