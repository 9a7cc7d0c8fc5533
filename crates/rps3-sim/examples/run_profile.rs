//! Runs the closed loop of the criterion group `run_7s_1khz` N times, for
//! instruction counting (`benches/metric_profile.sh` runs it under
//! callgrind): `bare` is `ccpm_arx` (trajectory 2, CCPM, the ARX legs at
//! 1 kHz into the null sink), `metrics` is `ccpm_arx_metrics` (the scenario
//! `simulate("trajectory2", "ccpm", dt=1e-3)` describes, into the IAE
//! accumulator, the true contour metric included) and `off` the same
//! scenario with `path_metrics = false`.
//!
//! Run: `cargo run --release -p rps3-sim --example run_profile -- metrics 3`
use rps3_core::control::{PositionController, PositionLaw};
use rps3_core::kinematics::ThesisModel;
use rps3_core::{Error, Machine};
use rps3_sim::presets;
use rps3_sim::scenario::{LawKind, Scenario};
use rps3_sim::sim::{ArxPlant, IaeAccumulator, NullSink, SimulationOptions, Simulator};
use rps3_sim::trajectory::ThesisTrajectory;
use std::hint::black_box;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("metrics");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let dt = 1e-3;
    let t = ThesisTrajectory::Trajectory2;
    let mut scenario = Scenario::thesis_run(t, LawKind::Ccpm);
    scenario.set_dt(dt)?;
    let mut cycles = 0;
    match mode {
        "bare" => {
            let m = Machine::thesis();
            let mut cfg = presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM);
            cfg.dt = dt;
            let ctrl = PositionController::new(ThesisModel, cfg)?;
            let plant = ArxPlant::thesis(dt)?;
            let options = SimulationOptions {
                dt,
                ..Default::default()
            };
            for _ in 0..n {
                let mut sim = Simulator::new(&m, ThesisModel, ctrl, plant, t, options)?;
                cycles += black_box(sim.run(&mut NullSink)).cycles;
            }
        }
        "metrics" | "off" => {
            scenario.path_metrics = mode == "metrics";
            for _ in 0..n {
                let mut iae = IaeAccumulator::new();
                cycles += scenario.run(&mut iae)?.cycles;
                black_box(iae.summary());
            }
        }
        // (InvalidParameter: an error every version of the core has.)
        _ => {
            return Err(Error::InvalidParameter {
                name: "mode (bare, metrics, off)",
            })
        }
    }
    println!("{cycles}");
    Ok(())
}
