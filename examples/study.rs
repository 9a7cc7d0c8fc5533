//! A first look at the machine from Rust: the thesis's kinematics example,
//! forward kinematics, both dynamics formulations and the workspace.
//!
//! Run: `cargo run --release -p rps3-core --example study`
use core::f64::consts::PI;
use nalgebra::Vector3;
use rps3_core::dynamics::{newton_euler, virtual_work, Wrench};
use rps3_core::kinematics::{self, KinematicModel, ThesisModel};
use rps3_core::Machine;

fn main() -> Result<(), rps3_core::Error> {
    let m = Machine::thesis();
    let q = Vector3::new(0.270, PI / 18.0, PI / 20.0);
    let legs = kinematics::inverse_kinematics(&m, &q)?;
    println!(
        "IK at (270 mm, π/18, π/20): lengths {:.2?} mm (thesis: 256.28, 268.6, 297.07)",
        (legs.length * 1e3).as_slice()
    );
    let guess = Vector3::new(0.280, PI / 22.0, PI / 22.0);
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

/// Tables 3.2, 3.4, 3.6: CCS and CCPM with the thesis's gains, beside its numbers.
fn contour_tables() -> Result<(), rps3_core::Error> {
    use rps3_core::control::{presets, PositionConfig, PositionController, PositionLaw};
    use rps3_core::sim::{ArxPlant, IaeAccumulator, SimulationOptions, Simulator};
    use rps3_core::trajectory::ThesisTrajectory;
    let m = Machine::thesis();
    // The thesis's printed IAE (mm, rad): z, αβ tracking; z, αβ contour; legs; leg contour.
    let thesis: [(&str, ThesisTrajectory, [[f64; 6]; 2]); 3] = [
        (
            "3.2",
            ThesisTrajectory::Trajectory2,
            [
                [0.0013, 0.0096, 5.704e-6, 5.106e-4, 1.4697, 0.0772],
                [0.0013, 0.0073, 5.7944e-6, 2.8084e-4, 1.4863, 0.0426],
            ],
        ),
        (
            "3.4",
            ThesisTrajectory::Trajectory4,
            [
                [0.0629, 0.0025, 1.248e-5, 4.657e-4, 0.43, 0.0772],
                [0.0635, 0.0021, 1.1811e-5, 1.956e-4, 0.4524, 0.0304],
            ],
        ),
        (
            "3.6",
            ThesisTrajectory::Corner,
            [
                [8.4988e-4, 0.0036, 1.2359e-6, 2.3021e-4, 0.4892, 0.0351],
                [8.4417e-4, 0.0035, 1.1986e-6, 1.0773e-4, 0.5019, 0.0175],
            ],
        ),
    ];
    for (table, traj, rows) in thesis {
        println!(
            "\nTable {table} ({}): IAE in mm and rad, ours / thesis",
            traj.name()
        );
        println!(
            "{:6} {:>21} {:>21} {:>21} {:>21} {:>17} {:>17}",
            "", "track z", "track αβ", "contour z", "contour αβ", "legs", "leg contour"
        );
        for (law, row) in [PositionLaw::Ccs, PositionLaw::Ccpm].into_iter().zip(rows) {
            let c = PositionController::new(
                ThesisModel,
                PositionConfig::new(law, presets::position_preset(traj, law)),
            )?;
            let mut sim = Simulator::new(
                &m,
                ThesisModel,
                c,
                ArxPlant::thesis(0.01)?,
                traj,
                SimulationOptions::default(),
            )?;
            let mut acc = IaeAccumulator::new();
            sim.run(&mut acc);
            let r = acc.summary().iae.in_thesis_units();
            let ours = [
                r.tracking_z,
                r.tracking_ab,
                r.contour_z,
                r.contour_ab,
                r.leg_position,
                r.leg_contour,
            ];
            let cells: Vec<String> = ours
                .iter()
                .zip(row)
                .map(|(o, t)| format!("{o:9.3e}/{t:9.3e}"))
                .collect();
            println!("{:6} {}", law.name(), cells.join(" "));
        }
    }
    Ok(())
}
