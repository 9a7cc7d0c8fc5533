//! Reference trajectories beyond the thesis's: user samples, waypoints,
//! planned G-code moves, and the feasibility checks run before a run.
//!
//! The interface ([`Trajectory`], [`TrajectorySample`]), the thesis's paths
//! ([`ThesisTrajectory`]) and the distance to a path ([`path_distance`]) are
//! the firmware crate's, re-exported here so that one path names them all.
//!
//! * [`samples`]: user trajectories from samples (t, q, q̇, q̈).
//! * [`waypoints`]: straight lines between waypoints at a feed rate.
//! * [`feasibility`]: the first stroke or TOW violation along a trajectory.
//! * `planned` (std): G-code moves planned into a trajectory.
//! * `polyline` (std): the distance to a recorded polyline ([`PolylineIndex`]).
//! * `owned` (std): [`OwnedTrajectory`], any of the above owning its data
//!   (what a [`crate::scenario::Scenario`] carries across threads).
//!
//! The thesis's trajectory 3 leaves the stroke near its start; trajectory 2 stays inside:
//!
//! ```
//! use rps3_core::kinematics::ThesisModel;
//! use rps3_core::Machine;
//! use rps3_sim::trajectory::{first_violation, ThesisTrajectory};
//! let m = Machine::thesis();
//! assert!(first_violation(&ThesisTrajectory::Trajectory2, &ThesisModel, &m, 0.01)?.is_none());
//! let v = first_violation(&ThesisTrajectory::Trajectory3, &ThesisModel, &m, 0.01)?.unwrap();
//! assert!(v.time < 1.0);
//! # Ok::<(), rps3_core::Error>(())
//! ```

pub use rps3_core::trajectory::*;

pub mod feasibility;
#[cfg(feature = "std")]
pub mod owned;
#[cfg(feature = "std")]
pub mod planned;
#[cfg(feature = "std")]
pub mod polyline;
pub mod samples;
pub mod waypoints;

pub use feasibility::{check_steps, first_violation, first_violation_between, Violation};
#[cfg(feature = "std")]
pub use owned::OwnedTrajectory;
#[cfg(feature = "std")]
pub use planned::{to_gcode, PlanOptions, PlannedMove, PlannedTrajectory};
#[cfg(feature = "std")]
pub use polyline::PolylineIndex;
pub use samples::SampledTrajectory;
pub use waypoints::WaypointTrajectory;
