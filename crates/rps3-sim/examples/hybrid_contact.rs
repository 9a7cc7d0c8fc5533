//! Hybrid position/force control pressing on an elastic surface while the
//! platform tilts around trajectory 2's circle.
//!
//! Run: `cargo run --release -p rps3-sim --example hybrid_contact`
use rps3_core::control::{ForceProfile, HybridConfig, HybridController, HybridGains};
use rps3_core::dynamics::ContactSurface;
use rps3_core::kinematics::{pose_z_axis, ThesisModel};
use rps3_core::Machine;
use rps3_sim::sim::{
    CycleRecord, RigidBodyPlant, RigidPlantOptions, SimulationOptions, Simulator, SliceSink,
};
use rps3_sim::trajectory::{ThesisTrajectory, Trajectory};

fn main() -> Result<(), rps3_core::Error> {
    let machine = Machine::thesis();
    let trajectory = ThesisTrajectory::Trajectory2;
    // A surface touching the platform at the start, 20 kN/m, normal along +z.
    let surface = ContactSurface::new(pose_z_axis(), trajectory.sample(0.0).q, 2e4)?;
    let mut plant = RigidPlantOptions::ideal(machine);
    plant.contact = Some(surface);
    let config = HybridConfig::new(
        HybridGains::default(),
        pose_z_axis(),
        ForceProfile::Ramp {
            force: 20.0,
            duration: 0.5,
        },
    );
    let controller = HybridController::new(ThesisModel, config)?;
    let mut sim = Simulator::new(
        &machine,
        ThesisModel,
        controller,
        RigidBodyPlant::new(plant)?,
        trajectory,
        SimulationOptions::default(),
    )?;
    let mut buffer = vec![CycleRecord::default(); sim.cycles() as usize];
    let mut sink = SliceSink::new(&mut buffer);
    let summary = sim.run(&mut sink);
    println!("{} cycles, fault: {:?}", summary.cycles, summary.fault);
    println!("   t (s)   force (N)  desired (N)   z error (mm)  α error (rad)  β error (rad)");
    for r in sink.records().iter().step_by(50) {
        println!(
            "{:8.2} {:11.3} {:12.3} {:14.4} {:14.2e} {:14.2e}",
            r.t,
            r.contact_force.x,
            r.contact_force_desired.x,
            r.tracking_error.x * 1e3,
            r.tracking_error.y,
            r.tracking_error.z
        );
    }
    Ok(())
}
