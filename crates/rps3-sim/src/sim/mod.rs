//! Closed-loop simulation (thesis §3.4, §4.2–4.4).
//!
//! `trajectory → controller → (command delay) → plant → sensor → controller`,
//! one control period per [`Simulator::step`], allocation-free. A run writes
//! one [`CycleRecord`] per cycle into a [`Sink`]: the no-op [`NullSink`], a
//! caller-provided [`SliceSink`], the streaming [`metrics::IaeAccumulator`],
//! or anything a `std` user or the Python crate writes.
//!
//! * [`plant`]: the plant interface and the ARX leg plant (3.26).
//! * [`rig`]: the thesis's rig: card pulse trains and position-mode drives.
//! * [`card`]: what the PC fed the rig's card beside the law's output.
//! * [`feed`]: a controller whose output reaches its drives through a feed.
//! * [`rigid`]: the rigid-body plant with ideal or motor/ball-screw drive and contact.
//! * [`velocity`]: velocity-mode drives, and the feed of a position law's command to them.
//! * [`sensor`]: optical-scale quantization and seeded measurement noise.
//! * [`simulator`]: the loop.
//! * [`metrics`]: IAE as the thesis defines it, plus max and RMS.
//!
//! Trajectory 2 under CCPM at the thesis's 10 ms on the identified legs (Table 3.1's gains):
//!
//! ```
//! use rps3_core::control::{PositionController, PositionLaw};
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::presets;
//! use rps3_sim::sim::{ArxPlant, SimulationOptions, Simulator};
//! use rps3_sim::trajectory::ThesisTrajectory;
//! let m = Machine::thesis();
//! let ctrl = PositionController::new(ThesisModel, presets::position_config(PositionLaw::Ccpm, presets::TABLE_3_1_CCPM))?;
//! let options = SimulationOptions { dt: 0.01, ..Default::default() };
//! let mut sim = Simulator::new(&m, ThesisModel, ctrl, ArxPlant::thesis(0.01)?, ThesisTrajectory::Trajectory2, options)?;
//! let summary = sim.run(&mut rps3_sim::sim::NullSink);
//! assert_eq!(summary.cycles, 701);
//! assert!(summary.fault.is_none());
//! # Ok::<(), rps3_core::Error>(())
//! ```

pub mod card;
pub mod feed;
pub mod metrics;
pub mod plant;
pub mod precision;
pub mod rig;
pub mod rigid;
pub mod sensor;
pub mod simulator;
pub mod sink;
pub mod velocity;

pub use card::{Card, CardFeed, CardFeedOptions};
pub use feed::{Fed, Feed};
pub use metrics::{IaeAccumulator, IaeSummary};
pub use plant::{ArxPlant, Plant};
pub use precision::InPrecision;
pub use rig::RigPlant;
pub use rigid::{Drive, RigidBodyPlant, RigidPlantOptions};
pub use sensor::{Sensor, SplitMix64};
pub use simulator::{CycleRecord, RunSummary, SimulationOptions, Simulator};
pub use sink::{NullSink, Sink, SliceSink};
pub use velocity::{Velocity, VelocityFeed, VelocityPlant};
