//! Runs N control cycles of one law, as `benches/control.rs` times them
//! (trajectory 2 at t = 0.5 s, estimator warm, the same measurement each
//! cycle), for instruction counting: `benches/instructions.sh` runs it under
//! callgrind with N = 0 and N = 20000 and reports instructions per cycle — a
//! count that, unlike time, does not depend on what else the machine runs.
//!
//! Run: `cargo run --release -p rps3-sim --example cycle_count -- ccpm 1000`
use nalgebra::Vector3;
use rps3_core::control::{
    ComputedTorqueController, Controller, ForceConfig, ForceLaw, ForceProfile, HybridConfig,
    HybridController, HybridGains, Measurement, PositionController, PositionLaw,
};
use rps3_core::kinematics::{leg_lengths, pose_z_axis, ThesisModel};
use rps3_core::{Error, Machine};
use rps3_sim::presets;
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};
use std::hint::black_box;

fn cycles<C: Controller + Copy>(mut ctrl: C, n: usize) -> f64 {
    let m = Machine::thesis();
    let t = ThesisTrajectory::Trajectory2;
    let (r0, r1) = (t.sample(0.5), t.sample(0.51));
    let l0 = leg_lengths(&m, &r0.q);
    let l1 = leg_lengths(&m, &(r1.q - Vector3::new(1e-6, 2e-4, 1e-4)));
    ctrl.reset(&m, &r0.q, &l0);
    let first = Measurement {
        lengths: l0,
        contact_force: Some(Vector3::zeros()),
    };
    ctrl.step(&m, &r0, &first);
    let meas = Measurement {
        lengths: l1,
        contact_force: Some(Vector3::new(5.0, 0.0, 0.0)),
    };
    let mut sum = 0.0;
    for _ in 0..n {
        let mut k = black_box(ctrl);
        sum += black_box(k.step(&m, &r1, &meas)).command[0];
    }
    sum
}

fn dynamics(which: &str, n: usize) -> f64 {
    use rps3_core::dynamics::{forward_dynamics, newton_euler, virtual_work, Wrench};
    let m = Machine::thesis();
    let s = ThesisTrajectory::Trajectory2.sample(0.5);
    let w = Wrench::zero();
    let f = Vector3::new(10.0, 12.0, 9.0);
    let mut sum = 0.0;
    for _ in 0..n {
        let (q, qd, qdd) = black_box((s.q, s.qd, s.qdd));
        sum += match which {
            "virtual_work" => {
                virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &w).map(|a| a.leg[0])
            }
            "newton_euler" => {
                newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &w).map(|a| a.leg[0])
            }
            _ => forward_dynamics(&m, &q, &qd, &f, &w).map(|a| a[0]),
        }
        .unwrap_or(0.0);
    }
    sum
}

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    let law = args.get(1).map(String::as_str).unwrap_or("ccpm");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let t = ThesisTrajectory::Trajectory2;
    let position = |law| {
        PositionController::new(
            ThesisModel,
            presets::position_config(law, presets::position_preset(t, law)),
        )
    };
    let force = |law| {
        ComputedTorqueController::new(
            ThesisModel,
            ForceConfig::new(law, presets::force_preset(t, law)),
        )
    };
    let sum = match law {
        "open_loop" => cycles(position(PositionLaw::OpenLoop)?, n),
        "pid" => cycles(position(PositionLaw::Uncoupled)?, n),
        "ccs" => cycles(position(PositionLaw::Ccs)?, n),
        "ccpm" => cycles(position(PositionLaw::Ccpm)?, n),
        "fc_ccs" => cycles(force(ForceLaw::FcCcs)?, n),
        "fc_ccpm" => cycles(force(ForceLaw::FcCcpm)?, n),
        "hybrid" => {
            let cfg = HybridConfig::new(
                HybridGains::default(),
                pose_z_axis(),
                ForceProfile::Constant(10.0),
            );
            cycles(HybridController::new(ThesisModel, cfg)?, n)
        }
        // The dynamics, one call each, at the state the dynamics benchmarks use.
        "virtual_work" | "newton_euler" | "forward_dynamics" => dynamics(law, n),
        // (InvalidParameter: an error every version of the core has.)
        _ => {
            return Err(Error::InvalidParameter {
                name: "law (open_loop, pid, ccs, ccpm, fc_ccs, fc_ccpm, hybrid)",
            })
        }
    };
    println!("{sum}");
    Ok(())
}
