//! Dynamics physics: the two formulations agree, power equals the rate of
//! change of energy, statics balance gravity, forward inverts inverse dynamics.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
mod common;

use common::{random_feasible_pose, random_vec, rng};
use nalgebra::Vector3;
use rps3_core::dynamics::{
    forward_dynamics, joint_space_model, newton_euler, task_space_model, total_energy,
    virtual_work, Wrench,
};
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{leg_motion, length_jacobian};
use rps3_core::Machine;

/// A machine with a non-isotropic platform inertia, so the gyroscopic terms matter.
fn anisotropic() -> Machine {
    let mut m = Machine::thesis();
    m.mass.platform_inertia =
        nalgebra::Matrix3::new(0.03, 0.002, 0.0, 0.002, 0.015, 0.001, 0.0, 0.001, 0.02);
    m
}

#[test]
fn newton_euler_equals_virtual_work_at_random_states() {
    let mut worst: f64 = 0.0;
    for m in [Machine::thesis(), anisotropic()] {
        let mut r = rng(11);
        for _ in 0..2000 {
            let q = random_feasible_pose(&m, &mut r);
            let qd = random_vec(&mut r, [0.05, 1.0, 1.0]);
            let qdd = random_vec(&mut r, [1.0, 10.0, 10.0]);
            let w = Wrench {
                force: random_vec(&mut r, [50.0; 3]),
                moment: random_vec(&mut r, [5.0; 3]),
            };
            let ne = newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &w).unwrap();
            let vw = virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &w).unwrap();
            let rel = (ne.leg - vw.leg).amax() / vw.leg.amax().max(1.0);
            worst = worst.max(rel);
            assert!(rel < 1e-9, "relative difference {rel:e} at q={q:?}");
            assert!((ne.workspace - vw.workspace).amax() / vw.workspace.amax().max(1.0) < 1e-9);
        }
    }
    println!("largest NE-VW relative difference: {worst:e}");
}

/// Σ fᵢ l̇ᵢ + external power = dE/dt along a smooth motion.
#[test]
fn actuator_power_equals_rate_of_change_of_energy() {
    for m in [Machine::thesis(), anisotropic()] {
        let q0 = Pose::new(0.275, 0.05, -0.08);
        let amp = Vector3::new(0.01, 0.2, 0.15);
        let om = Vector3::new(2.0, 3.0, 5.0);
        let traj = |t: f64| {
            let mut dq = Vector3::zeros();
            let mut qd = Vector3::zeros();
            let mut qdd = Vector3::zeros();
            for k in 0..3 {
                dq[k] = amp[k] * (om[k] * t).sin();
                qd[k] = amp[k] * om[k] * (om[k] * t).cos();
                qdd[k] = -amp[k] * om[k] * om[k] * (om[k] * t).sin();
            }
            (q0 + dq, qd, qdd)
        };
        let wrench = Wrench {
            force: Vector3::new(3.0, -2.0, 20.0),
            moment: Vector3::new(0.5, 0.2, -0.3),
        };
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        for k in 0..50 {
            let t = 0.037 * k as f64;
            let (q, qd, qdd) = traj(t);
            let energy = |t: f64| {
                let (q, qd, _) = traj(t);
                total_energy(&m, &q, &qd).total()
            };
            let de_dt = (energy(t + h) - energy(t - h)) / (2.0 * h);
            let f = virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &wrench).unwrap();
            let motion = leg_motion(&m, &q, &qd, &qdd);
            let external = wrench.force.dot(&motion.platform.velocity)
                + wrench.moment.dot(&motion.platform.angular_velocity);
            let power = f.leg.dot(&motion.length_rate) + external;
            let scale = power.abs().max(de_dt.abs()).max(1e-3);
            worst = worst.max((power - de_dt).abs() / scale);
        }
        assert!(worst < 1e-6, "power/energy mismatch {worst:e}");
    }
}

/// Static forces: (∂l/∂q)ᵀ f = ∂V/∂q, the gradient of the potential energy.
#[test]
fn static_forces_hold_the_machine_against_gravity() {
    let m = Machine::thesis();
    let mut r = rng(5);
    let zero = Vector3::zeros();
    for _ in 0..200 {
        let q = random_feasible_pose(&m, &mut r);
        let f = newton_euler::inverse_dynamics(&m, &q, &zero, &zero, &Wrench::zero()).unwrap();
        let h = 1e-6;
        let mut grad = Vector3::zeros();
        for k in 0..3 {
            let mut dq = Vector3::zeros();
            dq[k] = h;
            grad[k] = (total_energy(&m, &(q + dq), &zero).potential
                - total_energy(&m, &(q - dq), &zero).potential)
                / (2.0 * h);
        }
        assert!((length_jacobian(&m, &q).transpose() * f.leg - grad).amax() < 1e-6);
        // The legs push the machine up against gravity.
        assert!(f.leg.iter().all(|x| *x > 0.0));
    }
    // Symmetric pose: by symmetry the three legs carry equal forces.
    let f = virtual_work::inverse_dynamics(
        &m,
        &Pose::new(0.27, 0.0, 0.0),
        &zero,
        &zero,
        &Wrench::zero(),
    )
    .unwrap();
    assert!((f.leg[0] - f.leg[1]).abs() < 1e-9 && (f.leg[1] - f.leg[2]).abs() < 1e-9);
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let m = anisotropic();
    let mut r = rng(6);
    for _ in 0..500 {
        let q = random_feasible_pose(&m, &mut r);
        let qd = random_vec(&mut r, [0.05, 1.0, 1.0]);
        let qdd = random_vec(&mut r, [1.0, 10.0, 10.0]);
        let w = Wrench {
            force: random_vec(&mut r, [20.0; 3]),
            moment: random_vec(&mut r, [2.0; 3]),
        };
        let f = newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &w).unwrap();
        let back = forward_dynamics(&m, &q, &qd, &f.leg, &w).unwrap();
        assert!(
            (back - qdd).amax() < 1e-8 * qdd.amax().max(1.0),
            "{back:?} vs {qdd:?}"
        );
        // Joint-space model reproduces the forces.
        let js = joint_space_model(&m, &q, &qd).unwrap();
        let ts = task_space_model(&m, &q, &qd).unwrap();
        let f0 = virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero()).unwrap();
        let ldd = leg_motion(&m, &q, &qd, &qdd).length_acceleration;
        assert!((js.a * ldd + js.b + js.g - f0.leg).amax() < 1e-8 * f0.leg.amax().max(1.0));
        assert!(
            (ts.c * qdd + ts.d + ts.e - f0.workspace).amax() < 1e-9 * f0.workspace.amax().max(1.0)
        );
        // Mass matrix symmetric positive definite.
        assert!(ts.c.cholesky().is_some());
    }
}
