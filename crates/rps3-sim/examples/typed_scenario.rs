//! A run built with the typed API, then one of the thesis's tables.
//!
//! Run: `cargo run --release -p rps3-sim --example typed_scenario`
use rps3_sim::scenario::{LawKind, Scenario};
use rps3_sim::sim::IaeAccumulator;
use rps3_sim::study::Table;
use rps3_sim::trajectory::ThesisTrajectory;

fn main() -> Result<(), rps3_core::Error> {
    // CCPM on trajectory 2 with the thesis's gains, a 1 µm scale and a command one period late.
    let mut s = Scenario::thesis_run(ThesisTrajectory::Trajectory2, LawKind::Ccpm);
    s.sensor.resolution = Some(1e-6);
    s.actuation.delay = 1;
    let mut iae = IaeAccumulator::new();
    s.run(&mut iae)?;
    let m = iae.summary().iae;
    println!(
        "CCPM, 1 µm scale, one period late: true contour IAE z {:.3e} m, α+β {:.3e} rad",
        m.path_distance_z, m.path_distance_ab
    );

    // Table 3.2 as the study runs it: trajectory 2, CCS against CCPM.
    println!("\nTable 3.2 (IAE: tracking z mm, tracking α+β rad, contour estimate α+β rad, true contour α+β rad)");
    for &law in Table::T3_2.laws() {
        let mut iae = IaeAccumulator::new();
        Table::T3_2.scenario(law)?.run(&mut iae)?;
        let m = iae.summary().iae;
        println!(
            "{:>12}  {:.4}  {:.4}  {:.3e}  {:.3e}",
            law.name(),
            m.tracking_z * 1e3,
            m.tracking_ab,
            m.contour_ab,
            m.path_distance_ab
        );
    }
    Ok(())
}
