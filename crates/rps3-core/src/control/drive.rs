//! The drive interface: how a position law's command `u` reaches a leg drive
//! (SPEC "Drive commands"). The law is the same for every drive; what
//! changes is what its command means and the unit its gains are in:
//!
//! * [`DriveMode::Displacement`]: `u` itself, a leg displacement (m), what
//!   the identified legs (3.26) take once their own conversion (m per
//!   control unit, the `scale`) turns it into control units;
//! * [`DriveMode::Position`]: `l_d + u`, the planned leg length (the
//!   reference's inverse kinematics) plus the law's correction, m, for a
//!   position-mode drive (step/dir through a step generator, a pulse card
//!   as the thesis's PCI-8134 received it, §4.4);
//! * [`DriveMode::Velocity`]: `FF0·l_d + FF1·l̇_d + FF2·l̈_d + u`, m/s, for a
//!   velocity-mode drive: the rate and acceleration of the planned leg by
//!   backward differences over the period, as LinuxCNC's `pid` takes them of
//!   its command (from rest at a reset, where `pid` starts from a zero
//!   previous command).
//!
//! Then `scale · command + offset` in the drive's unit (steps, volts,
//! control units), clamped to `±max_output` (0: no clamp, as `pid`'s
//! `maxoutput`). The law's own clamp and its anti-windup act on `u` before
//! the feed-forward, so an integrator never winds up on the drive's clamp.
//!
//! A position-mode drive gets the planned leg plus the law's correction:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::control::{DriveMode, DriveOutput, DriveSettings};
//! use rps3_core::kinematics::LegLengths;
//! let mut drive: DriveOutput = DriveOutput::new(DriveSettings::new(DriveMode::Position));
//! let planned = LegLengths::new(0.281, 0.280, 0.279);
//! let p = drive.command(&Vector3::new(1e-6, 0.0, -1e-6), &planned, 1e-3);
//! assert!((p - Vector3::new(0.281001, 0.280, 0.278999)).norm() < 1e-15);
//! ```

use crate::kinematics::LegLengths;
use crate::scalar::Real;
use nalgebra::Vector3;

/// What a position law's command means to the drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveMode {
    /// A leg displacement, m (the identified legs' input before their unit).
    Displacement,
    /// A leg position, m: the planned leg plus the correction.
    Position,
    /// A leg velocity, m/s: the planned leg's feed-forward plus the correction.
    Velocity,
}

/// How the command is expressed for one kind of drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveSettings<T: Real = f64> {
    /// What the command means.
    pub mode: DriveMode,
    /// `[FF0, FF1, FF2]` of the planned leg (velocity mode; 1/s, 1, s).
    pub feedforward: [T; 3],
    /// Drive units per m (displacement, position) or per m/s (velocity).
    pub scale: T,
    /// Drive units added after the scale.
    pub offset: T,
    /// Clamp of the output, drive units (0: none).
    pub max_output: T,
}

impl<T: Real> DriveSettings<T> {
    /// `mode` with unit scale, no feed-forward, offset or clamp.
    pub fn new(mode: DriveMode) -> Self {
        Self {
            mode,
            feedforward: [T::zero(); 3],
            scale: T::one(),
            offset: T::zero(),
            max_output: T::zero(),
        }
    }

    /// Whether every number is finite and the clamp is not negative.
    pub fn is_valid(&self) -> bool {
        self.feedforward.iter().all(|x| x.is_finite())
            && self.scale.is_finite()
            && self.offset.is_finite()
            && self.max_output.is_finite()
            && self.max_output >= T::zero()
    }
}

/// A drive interface in use: its settings and the planned leg's last
/// length and rate (the feed-forward's differences).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveOutput<T: Real = f64> {
    /// The settings.
    pub settings: DriveSettings<T>,
    previous: Option<(Vector3<T>, Vector3<T>)>,
}

impl<T: Real> DriveOutput<T> {
    /// At rest.
    pub fn new(settings: DriveSettings<T>) -> Self {
        Self {
            settings,
            previous: None,
        }
    }

    /// Back at rest: the next command's differences start from zero.
    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// The drive's command for the law's `u` (m, or m/s in velocity mode)
    /// with the planned legs `planned` (m) this period of `dt` s. Finite
    /// inputs give a finite output.
    pub fn command(&mut self, u: &Vector3<T>, planned: &LegLengths<T>, dt: T) -> Vector3<T> {
        let s = self.settings;
        let l = planned.to_vector();
        let (rate, acceleration) = match self.previous {
            Some((l0, r0)) => {
                let rate = (l - l0) / dt;
                (rate, (rate - r0) / dt)
            }
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        self.previous = Some((l, rate));
        let command = match s.mode {
            DriveMode::Displacement => *u,
            DriveMode::Position => l + u,
            DriveMode::Velocity => {
                let [ff0, ff1, ff2] = s.feedforward;
                l * ff0 + rate * ff1 + acceleration * ff2 + u
            }
        };
        command.map(|c| {
            let out = s.scale * c + s.offset;
            if s.max_output > T::zero() {
                out.clamp(-s.max_output, s.max_output)
            } else {
                out
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_mode_expresses_the_same_correction_for_its_drive() {
        let planned: [LegLengths<f64>; 2] = [
            LegLengths::new(0.3, 0.31, 0.29),
            LegLengths::new(0.301, 0.309, 0.2905),
        ];
        let u: Vector3<f64> = Vector3::new(1e-4, -2e-4, 0.0);
        let dt = 1e-3;
        let mut d = DriveOutput::new(DriveSettings::new(DriveMode::Displacement));
        assert_eq!(d.command(&u, &planned[0], dt), u);
        let mut p = DriveOutput::new(DriveSettings {
            scale: 1e6,
            ..DriveSettings::new(DriveMode::Position)
        });
        let steps = p.command(&u, &planned[1], dt);
        assert!((steps.x - 301_100.0).abs() < 1e-6 && (steps.y - 308_800.0).abs() < 1e-6);
        let mut v = DriveOutput::new(DriveSettings {
            feedforward: [0.0, 1.0, 0.0],
            max_output: 0.8,
            ..DriveSettings::new(DriveMode::Velocity)
        });
        // From rest: no rate yet; then the planned legs' rate plus u, clamped.
        assert_eq!(v.command(&u, &planned[0], dt), u);
        let w = v.command(&u, &planned[1], dt);
        assert_eq!((w.x, w.y), (0.8, -0.8), "{w:?}");
        assert!((w.z - 0.5).abs() < 1e-9, "{w:?}");
        v.reset();
        assert_eq!(v.command(&u, &planned[1], dt), u);
        assert!(!DriveSettings::<f64> {
            max_output: -1.0,
            ..DriveSettings::new(DriveMode::Velocity)
        }
        .is_valid());
    }
}
