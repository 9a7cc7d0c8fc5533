//! Run a scenario file: the settings of one run in TOML, by the names the
//! Python keywords and `rps3 simulate --set` use, on the shipped thesis
//! machine (its identified drive chain included, for `plant = "rig"`).
//!
//! Run: `cargo run --release -p rps3-sim --example scenario_file [-- FILE]`
//! (default: `examples/scenarios/ccpm_optical_scale.toml`).
use rps3_core::kinematics::exact::AnyModel;
use rps3_core::kinematics::ThesisModel;
use rps3_sim::machine_file;
use rps3_sim::scenario::Scenario;
use rps3_sim::settings::{file, Named};
use rps3_sim::sim::IaeAccumulator;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| format!("{ROOT}/examples/scenarios/ccpm_optical_scale.toml"));
    let settings = file::from_toml(&std::fs::read_to_string(&path)?)?;
    let trajectory = settings
        .trajectory
        .ok_or("the scenario file names no trajectory")?;
    let machine = machine_file::read(format!("{ROOT}/machines/thesis.toml").as_ref())?;
    let model = AnyModel::Thesis(ThesisModel);
    let s = Scenario::from_settings(trajectory, &settings, machine.machine, model, machine.rig)?;
    let mut iae = IaeAccumulator::new();
    let summary = s.run(&mut iae)?;
    let m = iae.summary().iae;
    println!(
        "{path}: {} on {} for {} cycles",
        s.law_kind.name(),
        trajectory.name(),
        summary.cycles
    );
    println!(
        "  IAE tracking z {:.3e} m, α+β {:.3e} rad; true contour z {:.3e} m, α+β {:.3e} rad",
        m.tracking_z, m.tracking_ab, m.path_distance_z, m.path_distance_ab
    );
    if let Some(f) = summary.fault {
        println!("  fault: {}", f.error);
    }
    Ok(())
}
