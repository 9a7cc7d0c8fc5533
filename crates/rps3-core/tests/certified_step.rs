//! The certified Newton step of forward kinematics: the thesis model's step
//! remainder is a true bound of the lengths' second-order Taylor remainder,
//! and a step accepted by it is the pose the evaluating iteration returns,
//! with a residual within the tolerance.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
mod common;

use common::{random_feasible_pose, random_vec, rng};
use rps3_core::kinematics::exact::{AnyModel, ExactModel};
use rps3_core::kinematics::{
    forward_kinematics, forward_step_certified, leg_lengths, length_jacobian, ForwardOptions,
    KinematicModel, Pose, ThesisModel,
};
use rps3_core::Machine;

/// `|l(q + Δ) − l(q) − J(q)·Δ|` never exceeds the model's remainder bound
/// for `|Δ|`, over random poses and directions at step sizes where rounding
/// is far below the remainder; and the bound is not loose by orders of
/// magnitude (within 100× of the worst remainder seen).
#[test]
fn the_thesis_models_step_remainder_bounds_the_taylor_remainder() {
    let m = Machine::thesis();
    let mut r = rng(41);
    for &size in &[1e-3, 1e-2, 5e-2] {
        let mut worst: f64 = 0.0;
        let mut bound_seen = f64::INFINITY;
        for _ in 0..2000 {
            let q = random_feasible_pose(&m, &mut r);
            let d = random_vec(&mut r, [1.0, 1.0, 1.0]);
            let d = d / d.norm() * size;
            let l0 = leg_lengths(&m, &q);
            let l1 = leg_lengths(&m, &Pose::from_vector(q.to_vector() + d));
            let j = length_jacobian(&m, &q);
            let remainder = (l1.to_vector() - l0.to_vector() - j * d).norm();
            let bound = ThesisModel.step_remainder(&m, &l0, size).unwrap();
            assert!(
                remainder <= bound,
                "|Δ| = {size}: remainder {remainder:e} above the bound {bound:e} at {q:?}"
            );
            worst = worst.max(remainder / bound);
            bound_seen = bound_seen.min(bound);
        }
        assert!(
            worst > 0.01,
            "|Δ| = {size}: bound loose by {:.0}×",
            1.0 / worst
        );
        assert!(bound_seen.is_finite());
    }
}

/// From guesses 1e-10 … 1e-8 off the solution the step is accepted: the
/// pose equals forward kinematics' from the same guess (to rounding), and
/// the residual recomputed there is within the tolerance and the bound.
/// From 1e-4 off (a servo's plain warm start) it is refused.
#[test]
fn a_certified_step_is_forward_kinematics_answer_and_is_refused_far_off() {
    let m = Machine::thesis();
    let opts = ForwardOptions {
        check_stroke: false,
        ..ForwardOptions::default()
    };
    let mut r = rng(42);
    let (mut accepted, mut tries) = (0, 0);
    for k in 0..500 {
        let q = random_feasible_pose(&m, &mut r);
        let l = leg_lengths(&m, &q);
        let off = [1e-10, 1e-9, 1e-8][k % 3];
        let d = random_vec(&mut r, [1.0, 1.0, 1.0]);
        let guess = Pose::from_vector(q.to_vector() + d / d.norm() * off);
        tries += 1;
        let Some(s) = forward_step_certified(&ThesisModel, &m, &l, &guess, opts.tolerance).unwrap()
        else {
            continue;
        };
        accepted += 1;
        let full = forward_kinematics(&ThesisModel, &m, &l, &guess, &opts).unwrap();
        assert!(
            (s.pose - full.pose).norm() <= 1e-15,
            "{:?} vs {:?}",
            s.pose,
            full.pose
        );
        let residual = (leg_lengths(&m, &s.pose).to_vector() - l.to_vector()).norm();
        assert!(residual <= opts.tolerance, "residual {residual:e}");
        assert!(residual <= s.residual + 4.0 * f64::EPSILON * l.amax());
        assert_eq!(s.iterations, 1);
        let far = Pose::from_vector(q.to_vector() + d / d.norm() * 1e-4);
        assert_eq!(
            forward_step_certified(&ThesisModel, &m, &l, &far, opts.tolerance).unwrap(),
            None
        );
    }
    assert!(accepted * 10 >= tries * 9, "accepted {accepted} of {tries}");
}

/// No bound, no certificate: the exact model, a zero tolerance, and f32
/// (whose iterate's own rounding exceeds half its tolerance).
#[test]
fn no_certificate_without_a_bound_or_in_f32() {
    let m = Machine::thesis();
    let q = Pose::new(0.27, 0.05, -0.03);
    let guess = Pose::new(0.27 + 1e-10, 0.05, -0.03);
    let exact = AnyModel::Exact(ExactModel::default());
    let l = exact.lengths(&m, &q).unwrap();
    assert_eq!(
        forward_step_certified(&exact, &m, &l, &guess, 1e-14).unwrap(),
        None
    );
    let l = leg_lengths(&m, &q);
    assert_eq!(
        forward_step_certified(&ThesisModel, &m, &l, &guess, 0.0).unwrap(),
        None
    );
    assert!(forward_step_certified(&ThesisModel, &m, &l, &guess, 1e-14)
        .unwrap()
        .is_some());
    let m32: Machine<f32> = m.cast();
    let q32 = Pose::new(0.27f32, 0.05, -0.03);
    let l32 = leg_lengths(&m32, &q32);
    let tol = ForwardOptions::<f32>::default().tolerance;
    assert_eq!(
        forward_step_certified(&ThesisModel, &m32, &l32, &q32, tol).unwrap(),
        None
    );
}
