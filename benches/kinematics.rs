//! Per-call latency of inverse kinematics, the Jacobian and forward
//! kinematics (warm-started as in a servo loop, and cold).
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rps3_core::kinematics::Pose;
use rps3_core::kinematics::{
    forward_kinematics, inverse_kinematics, leg_lengths, length_jacobian, ForwardOptions,
    ThesisModel,
};
use rps3_core::Machine;
use std::hint::black_box;

fn kinematics(c: &mut Criterion) {
    let m = Machine::thesis();
    let q = Pose::new(0.27, 0.12, -0.08);
    let l = leg_lengths(&m, &q);
    let opts = ForwardOptions::default();
    let mut g = c.benchmark_group("kinematics");
    g.bench_function("inverse_kinematics_checked", |b| {
        b.iter(|| inverse_kinematics(&m, black_box(&q)))
    });
    g.bench_function("leg_lengths", |b| b.iter(|| leg_lengths(&m, black_box(&q))));
    g.bench_function("jacobian", |b| {
        b.iter(|| length_jacobian(&m, black_box(&q)))
    });
    // Warm start: last cycle's pose, one control period (10 ms) of a 0.2 rad/s tilt away.
    let warm = q - Vector3::new(0.0, 2e-3, 1e-3);
    g.bench_function("forward_kinematics_warm", |b| {
        b.iter(|| forward_kinematics(&ThesisModel, &m, black_box(&l), black_box(&warm), &opts))
    });
    let cold = m.home_pose();
    g.bench_function("forward_kinematics_cold", |b| {
        b.iter(|| forward_kinematics(&ThesisModel, &m, black_box(&l), black_box(&cold), &opts))
    });
    g.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
