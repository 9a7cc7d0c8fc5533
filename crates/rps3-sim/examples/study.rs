//! A first look at the machine from Rust: the thesis's kinematics example,
//! forward kinematics, both dynamics formulations and the workspace.
//!
//! Run: `cargo run --release -p rps3-sim --example study`
use core::f64::consts::PI;
use nalgebra::Vector3;
use rps3_core::dynamics::{newton_euler, virtual_work, Wrench};
use rps3_core::kinematics::{self, KinematicModel, Pose, ThesisModel};
use rps3_core::Machine;
use rps3_sim::settings::Named;

fn main() -> Result<(), rps3_core::Error> {
    let m = Machine::thesis();
    let q = Pose::new(0.270, PI / 18.0, PI / 20.0);
    let legs = kinematics::inverse_kinematics(&m, &q)?;
    println!(
        "IK at (270 mm, π/18, π/20): lengths {:.2?} mm (thesis: 256.28, 268.6, 297.07)",
        (legs.length.to_vector() * 1e3).as_slice()
    );
    let guess = Pose::new(0.280, PI / 22.0, PI / 22.0);
    let fk = ThesisModel.forward(&m, &legs.length, &guess, &Default::default())?;
    println!(
        "FK from (280 mm, π/22, π/22): {} iterations, residual {:.1e} m, pose error {:.1e}",
        fk.iterations,
        fk.residual,
        (fk.pose - q).amax()
    );
    let (qd, qdd) = (Vector3::new(0.005, 0.2, -0.1), Vector3::new(0.0, -0.5, 0.3));
    let ne = newton_euler::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero())?;
    let vw = virtual_work::inverse_dynamics(&m, &q, &qd, &qdd, &Wrench::zero())?;
    println!("actuator forces  Newton-Euler {:.6?} N", ne.leg.as_slice());
    println!("                 virtual work {:.6?} N", vw.leg.as_slice());
    println!("\nworkspace (Fig. 2.22): z range in mm over α (rows) and β (columns)");
    for ia in -3..=3 {
        let a = 0.1 * ia as f64;
        let row: Vec<String> = (-3..=3)
            .map(|ib| match kinematics::z_range(&m, a, 0.1 * ib as f64) {
                Some(r) => format!("{:5.1}-{:5.1}", r.min * 1e3, r.max * 1e3),
                None => "     --    ".to_string(),
            })
            .collect();
        println!("α={a:+.1} {}", row.join(" "));
    }
    contour_tables()?;
    Ok(())
}

/// Tables 3.2, 3.4, 3.6: each table's runs as the core's `study` defines
/// them (a `Scenario` per controller), beside the thesis's printed numbers.
fn contour_tables() -> Result<(), rps3_core::Error> {
    use rps3_sim::sim::IaeAccumulator;
    use rps3_sim::study::Table;
    for table in [Table::T3_2, Table::T3_4, Table::T3_6] {
        println!(
            "\nTable {} ({}): IAE in mm and rad, ours / thesis",
            table.key(),
            table.trajectory().name()
        );
        println!(
            "{:6} {:>21} {:>21} {:>21} {:>21} {:>17} {:>17}",
            "", "track z", "track αβ", "contour z", "contour αβ", "legs", "leg contour"
        );
        for &law in table.laws() {
            let mut acc = IaeAccumulator::new();
            table.scenario(law)?.run(&mut acc)?;
            let r = acc.summary().iae.in_thesis_units();
            let ours = [
                r.tracking_z,
                r.tracking_ab,
                r.contour_z,
                r.contour_ab,
                r.leg_position,
                r.leg_contour,
            ];
            let thesis = table.thesis_values(law).unwrap_or(&[]);
            let cells: Vec<String> = ours
                .iter()
                .zip(thesis)
                .map(|(o, t)| format!("{o:9.3e}/{t:9.3e}"))
                .collect();
            println!("{:6} {}", law.name(), cells.join(" "));
        }
    }
    Ok(())
}
