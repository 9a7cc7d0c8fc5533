//! The immutable machine description: geometry, joint layout, limits, masses,
//! inertias and gravity (thesis §2.1, Table 2.1, §2.6).
//!
//! Everything else in the crate borrows a [`Machine`]; nothing mutates it. The
//! thesis works in mm, kg, s; its constants are converted to SI here, once.
//!
//! Symbol map (thesis → field):
//! `b_i` → [`Machine::base_joint`], `a_i` → [`Machine::platform_joint`],
//! `m_p`, `I_p` → [`MassProperties::platform_mass`], [`MassProperties::platform_inertia`],
//! `m_iu`, `I_u` → upper link, `m_id`, `I_d` → lower link,
//! `r_id` (universal joint → lower-link centre of mass), `r_iu` (ball joint →
//! upper-link centre of mass), `G` → [`Machine::gravity`].
//!
//! The thesis's machine in SI units, and a copy in f32 for a single-precision MCU:
//!
//! ```
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! assert!((m.base_joint[0].norm() - 0.150).abs() < 1e-12);     // base joint radius 150 mm
//! assert!((m.platform_joint[0].norm() - 0.105).abs() < 1e-12); // platform joint radius 105 mm
//! assert!(m.limits.stroke.min < m.limits.stroke.max);
//! let m32: Machine<f32> = m.cast();
//! assert!((m32.platform_joint[0].norm() - 0.105).abs() < 1e-6);
//! ```

use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// Joint angles θᵢ about z of the three legs, thesis Fig. 2.3: −90°, 30°, 150°.
pub const THESIS_JOINT_ANGLES_DEG: [f64; 3] = [-90.0, 30.0, 150.0];
/// Base (universal) joint circle radius, 150 mm (thesis §2.1), in m.
pub const THESIS_BASE_RADIUS: f64 = 0.150;
/// Platform (ball) joint circle radius, 105 mm (thesis §2.1), in m.
pub const THESIS_PLATFORM_RADIUS: f64 = 0.105;

/// Closed interval `[min, max]` with a unit documented where it is used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range<T: Real = f64> {
    /// Lower bound.
    pub min: T,
    /// Upper bound.
    pub max: T,
}

impl<T: Real> Range<T> {
    /// A range from its bounds.
    pub const fn new(min: T, max: T) -> Self {
        Self { min, max }
    }

    /// Whether `x` lies strictly inside (the thesis states the limits as strict).
    pub fn contains(&self, x: T) -> bool {
        x > self.min && x < self.max
    }

    /// Whether `x` lies inside or on the bounds.
    pub fn contains_closed(&self, x: T) -> bool {
        x >= self.min && x <= self.max
    }

    /// The same range in another scalar.
    pub fn cast<U: Real>(&self) -> Range<U> {
        Range::new(crate::scalar::cast(self.min), crate::scalar::cast(self.max))
    }
}

/// Stroke and total-orientation-workspace (TOW) limits (thesis §2.6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits<T: Real = f64> {
    /// Leg stroke, m (thesis: 250 < lᵢ < 315 mm): the drives' travel, which
    /// bounds each leg's reading (its length less [`Machine::leg_offset`]).
    pub stroke: Range<T>,
    /// Platform height range of the TOW, m (thesis: 246 < z < 310 mm).
    pub z: Range<T>,
    /// Rotation about x, rad (|α| < 0.38).
    pub alpha: Range<T>,
    /// Rotation about y, rad (|β| < 0.38).
    pub beta: Range<T>,
}

impl<T: Real> Limits<T> {
    /// The same limits in another scalar.
    pub fn cast<U: Real>(&self) -> Limits<U> {
        Limits {
            stroke: self.stroke.cast(),
            z: self.z.cast(),
            alpha: self.alpha.cast(),
            beta: self.beta.cast(),
        }
    }
}

/// Masses (kg) and inertias (kg·m²) of the moving bodies (thesis Table 2.1).
///
/// The platform inertia is given in platform coordinates (body frame) about its
/// centre of mass, which sits at the platform centre `t`. The links are slender
/// and do not spin about their own axis, so only their transverse inertia matters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties<T: Real = f64> {
    /// Platform mass `m_p`, kg.
    pub platform_mass: T,
    /// Platform inertia about its centre of mass in platform coordinates, kg·m².
    pub platform_inertia: Matrix3<T>,
    /// Upper (sliding) link mass `m_iu`, kg.
    pub upper_mass: T,
    /// Upper link transverse inertia about its centre of mass `I_u`, kg·m².
    pub upper_inertia: T,
    /// Lower (cylinder) link mass `m_id`, kg.
    pub lower_mass: T,
    /// Lower link transverse inertia about its centre of mass `I_d`, kg·m².
    pub lower_inertia: T,
    /// Distance universal joint → lower-link centre of mass `r_id`, m.
    pub lower_com: T,
    /// Distance ball joint → upper-link centre of mass `r_iu`, m.
    pub upper_com: T,
}

impl<T: Real> MassProperties<T> {
    /// The same properties in another scalar.
    pub fn cast<U: Real>(&self) -> MassProperties<U> {
        let c = crate::scalar::cast::<T, U>;
        MassProperties {
            platform_mass: c(self.platform_mass),
            platform_inertia: self.platform_inertia.map(c),
            upper_mass: c(self.upper_mass),
            upper_inertia: c(self.upper_inertia),
            lower_mass: c(self.lower_mass),
            lower_inertia: c(self.lower_inertia),
            lower_com: c(self.lower_com),
            upper_com: c(self.upper_com),
        }
    }
}

/// Rated speed of the thesis's Panasonic MINAS 50 W-class servo motors,
/// 3000 rpm, in rad/s (catalogue value of that class; the thesis names the
/// drives but prints no speed).
pub const MOTOR_RATED_SPEED: f64 = 3000.0 * 2.0 * core::f64::consts::PI / 60.0;
/// Ball-screw lead per motor radian, 0.637 mm/rad (thesis §3.5, K_R), in m/rad.
pub const SCREW_LEAD: f64 = 0.637e-3;

/// Motion limits a planner needs, in leg space and in pose space.
///
/// The leg speed limit is the motor's rated speed through the ball screw,
/// `MOTOR_RATED_SPEED · SCREW_LEAD` ≈ 0.200 m/s. Acceleration and jerk are
/// this project's choice: 0.5 m/s² and 10 m/s³ per leg, 0.05 m/s, 0.5 m/s²
/// and 10 m/s³ in z, 1.5 rad/s, 5 rad/s² and 100 rad/s³ in α and β — every
/// thesis trajectory with a smooth velocity stays inside them (the sharp
/// corner's velocity step is, by its definition, outside any finite
/// acceleration limit; tested in rps3-sim's `tests/machine_file.rs`). The
/// pose jerks give every acceleration the legs' own rise time, `a / j` =
/// 50 ms, so that a pose-bound move and a leg-bound one ramp alike. The
/// G-code planner holds all of them on every sample (`rps3 plan` measures
/// them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimits {
    /// Largest leg speed, m/s.
    pub leg_speed: f64,
    /// Largest leg acceleration, m/s².
    pub leg_acceleration: f64,
    /// Largest leg jerk, m/s³.
    pub leg_jerk: f64,
    /// Largest platform speed along z, m/s.
    pub z_speed: f64,
    /// Largest tilt rate of α and of β, rad/s.
    pub tilt_speed: f64,
    /// Largest z acceleration, m/s².
    pub z_acceleration: f64,
    /// Largest α, β acceleration, rad/s².
    pub tilt_acceleration: f64,
    /// Largest z jerk, m/s³.
    pub z_jerk: f64,
    /// Largest α, β jerk, rad/s³.
    pub tilt_jerk: f64,
}

impl MotionLimits {
    /// The thesis machine's limits (see the type's docs for where they come from).
    pub const fn thesis() -> Self {
        Self {
            leg_speed: MOTOR_RATED_SPEED * SCREW_LEAD,
            leg_acceleration: 0.5,
            leg_jerk: 10.0,
            z_speed: 0.05,
            tilt_speed: 1.5,
            z_acceleration: 0.5,
            tilt_acceleration: 5.0,
            z_jerk: 10.0,
            tilt_jerk: 100.0,
        }
    }

    /// Whether every limit is finite and positive.
    pub fn is_valid(&self) -> bool {
        [
            self.leg_speed,
            self.leg_acceleration,
            self.leg_jerk,
            self.z_speed,
            self.tilt_speed,
            self.z_acceleration,
            self.tilt_acceleration,
            self.z_jerk,
            self.tilt_jerk,
        ]
        .iter()
        .all(|x| x.is_finite() && *x > 0.0)
    }
}

/// The machine: constant parameters of the 3RPS mechanism.
///
/// Build the thesis's instance with [`Machine::thesis`]; change any field of a
/// copy to study another machine (all fields are public and plain data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Machine<T: Real = f64> {
    /// Base joint positions `bᵢ` in base coordinates, m (columns are legs 1..3).
    pub base_joint: [Vector3<T>; 3],
    /// Platform joint positions `aᵢ` in platform coordinates, m.
    pub platform_joint: [Vector3<T>; 3],
    /// Stroke and workspace limits.
    pub limits: Limits<T>,
    /// Masses and inertias.
    pub mass: MassProperties<T>,
    /// Gravity acceleration vector in base coordinates, m/s² (thesis: 9.8 along −z).
    pub gravity: Vector3<T>,
    /// Motion limits for planning.
    pub motion: MotionLimits,
    /// Direction of each base joint's revolute axis `uᵢ`, base coordinates
    /// (unit; the exact model's constraint `uᵢ·(t + R aᵢ − bᵢ) = 0`). By
    /// design tangent to the base circle ([`Machine::tangent_axes`]); a
    /// calibration identifies the built machine's.
    pub revolute_axis: [Vector3<T>; 3],
    /// Leg length offsets, m: what each leg's reading (its encoder's zero,
    /// the drive's position) lacks of the joint-to-joint length,
    /// `length = reading + offset`. Controllers add them to the measured
    /// legs and take them off a position drive's command, once, at the
    /// drive boundary ([`Machine::length_of_reading`],
    /// [`Machine::reading_of_length`]); kinematics and dynamics work in
    /// lengths. Zero by design; a calibration identifies them. A LinuxCNC
    /// machine homed with `HOME_OFFSET` set so that the joint position at
    /// home *is* the leg length has already applied them: keep them zero
    /// there, or they count twice.
    pub leg_offset: [T; 3],
}

impl<T: Real> Machine<T> {
    /// The same machine in another scalar: every constant rounded once from
    /// its value here (build it in f64, then cast, so that f32 constants are
    /// the correctly rounded f64 ones).
    pub fn cast<U: Real>(&self) -> Machine<U> {
        let v = crate::scalar::cast_vector::<T, U>;
        Machine {
            base_joint: [
                v(&self.base_joint[0]),
                v(&self.base_joint[1]),
                v(&self.base_joint[2]),
            ],
            platform_joint: [
                v(&self.platform_joint[0]),
                v(&self.platform_joint[1]),
                v(&self.platform_joint[2]),
            ],
            limits: self.limits.cast(),
            mass: self.mass.cast(),
            gravity: v(&self.gravity),
            motion: self.motion,
            revolute_axis: [
                v(&self.revolute_axis[0]),
                v(&self.revolute_axis[1]),
                v(&self.revolute_axis[2]),
            ],
            leg_offset: self.leg_offset.map(crate::scalar::cast::<T, U>),
        }
    }

    /// Revolute axes tangent to the base circle at each joint,
    /// `e_z × bᵢ/|bᵢ|` (the 3-RPS design; a joint at the centre gets a zero
    /// axis, which the exact model refuses as singular).
    pub fn tangent_axes(base_joint: &[Vector3<T>; 3]) -> [Vector3<T>; 3] {
        base_joint.map(|b| {
            let u = Vector3::z().cross(&b);
            let n = u.norm();
            if n > T::zero() {
                u / n
            } else {
                u
            }
        })
    }

    /// The leg lengths of leg readings: `reading + offset`, m.
    pub fn length_of_reading(
        &self,
        reading: &crate::kinematics::LegLengths<T>,
    ) -> crate::kinematics::LegLengths<T> {
        *reading + Vector3::from(self.leg_offset)
    }

    /// The leg readings of leg lengths: `length − offset`, m.
    pub fn reading_of_length(
        &self,
        length: &crate::kinematics::LegLengths<T>,
    ) -> crate::kinematics::LegLengths<T> {
        *length - Vector3::from(self.leg_offset)
    }

    /// A pose in the middle of the workspace, (z mid-range, 0, 0): a safe
    /// default start and forward-kinematics guess.
    pub fn home_pose(&self) -> crate::kinematics::Pose<T> {
        let half = T::of(0.5);
        crate::kinematics::Pose::new(
            half * (self.limits.z.min + self.limits.z.max),
            T::zero(),
            T::zero(),
        )
    }
}

impl Machine {
    /// The thesis's machine: joint circles 150/105 mm at −90°, 30°, 150°,
    /// stroke 250–315 mm, TOW 246–310 mm and |α|, |β| < 0.38 rad, Table 2.1
    /// masses, g = 9.8 m/s².
    pub fn thesis() -> Self {
        let on_circle = |radius: f64| {
            THESIS_JOINT_ANGLES_DEG.map(|deg| {
                let (s, c) = libm::sincos(deg.to_radians());
                Vector3::new(radius * c, radius * s, 0.0)
            })
        };
        let base_joint = on_circle(THESIS_BASE_RADIUS);
        Self {
            base_joint,
            revolute_axis: Machine::tangent_axes(&base_joint),
            leg_offset: [0.0; 3],
            platform_joint: on_circle(THESIS_PLATFORM_RADIUS),
            limits: Limits {
                stroke: Range::new(0.250, 0.315),
                z: Range::new(0.246, 0.310),
                alpha: Range::new(-0.38, 0.38),
                beta: Range::new(-0.38, 0.38),
            },
            mass: MassProperties {
                platform_mass: 1.44,
                platform_inertia: Matrix3::from_diagonal_element(0.02086),
                upper_mass: 0.838,
                upper_inertia: 9.43e-5,
                lower_mass: 0.985,
                lower_inertia: 1.108e-4,
                lower_com: 0.110,
                upper_com: 0.045,
            },
            gravity: Vector3::new(0.0, 0.0, -9.8),
            motion: MotionLimits::thesis(),
        }
    }
}

impl Machine {
    /// The same machine carrying a payload of `mass` (kg) with inertia
    /// `inertia` (kg·m², platform axes) at the platform centre — the usual
    /// way to build a plant that differs from the controller's model.
    pub fn with_payload(mut self, mass: f64, inertia: Matrix3<f64>) -> Self {
        self.mass.platform_mass += mass;
        self.mass.platform_inertia += inertia;
        self
    }
}

impl Default for Machine {
    fn default() -> Self {
        Self::thesis()
    }
}
