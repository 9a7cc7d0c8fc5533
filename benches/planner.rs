//! The planner's cost: trajectory 2 as 700 G93 blocks of 0.01 s
//! (jerk-limited, the default, and trapezoids), and a 100 000-block program
//! of 0.01 s blocks (1 000 s; 1 ms samples, 1 000 001 of them plus the
//! smoothing window, so `max_samples` must be above that: the default
//! 5 000 000 is). The benchmark ids carry the block count, which
//! benches/report.py divides by.
use criterion::{criterion_group, criterion_main, Criterion};
use rps3_core::kinematics::ThesisModel;
use rps3_core::Machine;
use rps3_sim::trajectory::{
    to_gcode, PlanOptions, PlannedTrajectory, ThesisTrajectory, Trajectory,
};
use std::fmt::Write;
use std::time::Duration;

fn long_program(blocks: usize) -> String {
    // Trajectory 2's circle, lap after lap, as blocks of 0.01 s.
    let t2 = ThesisTrajectory::Trajectory2;
    let mut text = String::from("G21 G90 G93 G64 P0.01\n");
    for k in 1..=blocks {
        let q = t2.sample((k as f64 * 0.01) % t2.duration()).q;
        let _ = writeln!(
            text,
            "G1 Z{:.6} A{:.6} B{:.6} F6000",
            q.z() * 1e3,
            q.alpha().to_degrees(),
            q.beta().to_degrees()
        );
    }
    text
}

fn plans(c: &mut Criterion) {
    let m = Machine::thesis();
    let t2 = ThesisTrajectory::Trajectory2;
    let mut g = c.benchmark_group("plan");
    g.sample_size(10);
    let opts = PlanOptions {
        start: t2.sample(0.0).q,
        ..PlanOptions::default()
    };
    if let Ok(text) = to_gcode(&t2, &ThesisModel, &m, 0.01, 0.01, "trajectory2") {
        let blocks = text.matches("G1 ").count();
        for (label, jerk_limit) in [("jerk_limited", true), ("trapezoids", false)] {
            let o = PlanOptions { jerk_limit, ..opts };
            g.bench_function(format!("blocks_{blocks}_{label}"), |b| {
                b.iter(|| {
                    PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &o).map(|p| p.duration())
                })
            });
        }
    }
    let blocks = 100_000;
    let text = long_program(blocks);
    g.measurement_time(Duration::from_secs(60));
    for (label, jerk_limit) in [("jerk_limited", true), ("trapezoids", false)] {
        let o = PlanOptions { jerk_limit, ..opts };
        g.bench_function(format!("blocks_{blocks}_{label}"), |b| {
            b.iter(|| {
                PlannedTrajectory::from_gcode(&text, &m, &ThesisModel, &o).map(|p| p.duration())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, plans);
criterion_main!(benches);
