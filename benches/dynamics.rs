//! Newton-Euler versus virtual work: per call, and the thesis's Table 2.2
//! timing study (both formulations over trajectories 1–4 at the same
//! sampling, in one group so their ratio is measured in the same run).
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rps3_benches::samples;
use rps3_core::dynamics::{forward_dynamics, newton_euler, task_space_model, virtual_work, Wrench};
use rps3_core::kinematics::Pose;
use rps3_core::Machine;
use rps3_sim::settings::Named;
use rps3_sim::trajectory::ThesisTrajectory;
use std::hint::black_box;

fn per_call(c: &mut Criterion) {
    let m = Machine::thesis();
    let (q, qd, qdd) = (
        Pose::new(0.27, 0.12, -0.08),
        Vector3::new(0.01, 0.2, -0.1),
        Vector3::new(0.1, -1.0, 0.5),
    );
    let w = Wrench::zero();
    let mut g = c.benchmark_group("dynamics");
    g.bench_function("newton_euler", |b| {
        b.iter(|| newton_euler::inverse_dynamics(&m, black_box(&q), &qd, &qdd, &w))
    });
    g.bench_function("virtual_work", |b| {
        b.iter(|| virtual_work::inverse_dynamics(&m, black_box(&q), &qd, &qdd, &w))
    });
    g.bench_function("task_space_model", |b| {
        b.iter(|| task_space_model(&m, black_box(&q), &qd))
    });
    let f = Vector3::new(14.0, 13.0, 12.0);
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| forward_dynamics(&m, black_box(&q), &qd, &f, &w))
    });
    g.finish();
}

fn table_2_2(c: &mut Criterion) {
    let m = Machine::thesis();
    let w = Wrench::zero();
    let mut g = c.benchmark_group("table_2_2");
    for t in [
        ThesisTrajectory::Trajectory1,
        ThesisTrajectory::Trajectory2,
        ThesisTrajectory::Trajectory3,
        ThesisTrajectory::Trajectory4,
    ] {
        // 10 ms sampling, the thesis's control period: 701 samples per trajectory.
        let s = samples(t, 0.01);
        g.bench_function(format!("newton_euler/{}", t.name()), |b| {
            b.iter(|| {
                for x in &s {
                    black_box(newton_euler::inverse_dynamics(&m, &x.q, &x.qd, &x.qdd, &w).ok());
                }
            })
        });
        g.bench_function(format!("virtual_work/{}", t.name()), |b| {
            b.iter(|| {
                for x in &s {
                    black_box(virtual_work::inverse_dynamics(&m, &x.q, &x.qd, &x.qdd, &w).ok());
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, per_call, table_2_2);
criterion_main!(benches);
