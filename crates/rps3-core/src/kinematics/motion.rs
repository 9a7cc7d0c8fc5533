//! Velocity and acceleration kinematics, thesis (2.7)–(2.13), in base axes.
//!
//! Platform: `ω = E(β)·q̇` (see [`super::jacobian`]) and
//! `ω̇ = E(β)·q̈ + α̇β̇·∂e_α/∂β` with `e_α = (cos β, 0, −sin β)`.
//! Ball joints: `Ṡᵢ = ṫ + ω×qᵢ` (2.8), `S̈ᵢ = ẗ + ω̇×qᵢ + ω×(ω×qᵢ)` (2.9).
//! Legs: `l̇ᵢ = nᵢ·Ṡᵢ` (2.10), `wᵢ = nᵢ×Ṡᵢ/lᵢ` (2.11),
//! `l̈ᵢ = nᵢ·S̈ᵢ + (|Ṡᵢ|² − l̇ᵢ²)/lᵢ` (2.12, with `ṅᵢ = wᵢ×nᵢ`),
//! `αᵢ = (nᵢ×S̈ᵢ − 2 l̇ᵢ wᵢ)/lᵢ` (2.13). Legs do not spin: `wᵢ·nᵢ = αᵢ·nᵢ = 0`.
//!
//! Leg rates from the pose rates are the Jacobian times them:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::kinematics::{leg_motion, length_jacobian, Pose};
//! use rps3_core::Machine;
//! let (m, q) = (Machine::thesis(), Pose::new(0.27, 0.1, -0.05));
//! let qd = Vector3::new(0.01, 0.2, -0.1);
//! let motion = leg_motion(&m, &q, &qd, &Vector3::zeros());
//! assert!((motion.length_rate - length_jacobian(&m, &q) * qd).norm() < 1e-12);
//! ```

use super::inverse::LegGeometry;
use super::jacobian::angular_velocity_map_of;
use super::Pose;
use crate::machine::Machine;
use crate::scalar::Real;
use nalgebra::Vector3;

/// Platform velocity and acceleration in base axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlatformMotion<T: Real = f64> {
    /// Centre velocity `ṫ`, m/s.
    pub velocity: Vector3<T>,
    /// Centre acceleration `ẗ`, m/s².
    pub acceleration: Vector3<T>,
    /// Angular velocity `ω`, rad/s.
    pub angular_velocity: Vector3<T>,
    /// Angular acceleration `ω̇`, rad/s².
    pub angular_acceleration: Vector3<T>,
}

impl<T: Real> PlatformMotion<T> {
    /// Platform motion for pose `q` with rates `qd` and accelerations `qdd`.
    pub fn at(q: &Pose<T>, qd: &Vector3<T>, qdd: &Vector3<T>) -> Self {
        let (sb, cb) = q.beta().sincos();
        let e = angular_velocity_map_of(sb, cb);
        let de_alpha = Vector3::new(-sb, T::zero(), -cb);
        Self {
            velocity: Vector3::new(T::zero(), T::zero(), qd.x),
            acceleration: Vector3::new(T::zero(), T::zero(), qdd.x),
            angular_velocity: e * qd,
            angular_acceleration: e * qdd + de_alpha * (qd.y * qd.z),
        }
    }
}

/// Everything (2.7)–(2.13) gives at one state `(q, q̇, q̈)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegMotion<T: Real = f64> {
    /// The leg geometry at `q`.
    pub geometry: LegGeometry<T>,
    /// The platform's motion.
    pub platform: PlatformMotion<T>,
    /// Ball-joint velocities `Ṡᵢ`, m/s.
    pub ball_velocity: [Vector3<T>; 3],
    /// Ball-joint accelerations `S̈ᵢ`, m/s².
    pub ball_acceleration: [Vector3<T>; 3],
    /// Leg axial velocities `l̇ᵢ`, m/s.
    pub length_rate: Vector3<T>,
    /// Leg axial accelerations `l̈ᵢ`, m/s².
    pub length_acceleration: Vector3<T>,
    /// Leg angular velocities `wᵢ`, rad/s.
    pub angular_velocity: [Vector3<T>; 3],
    /// Leg angular accelerations `αᵢ`, rad/s².
    pub angular_acceleration: [Vector3<T>; 3],
}

/// Velocity and acceleration kinematics of platform, ball joints and legs.
pub fn leg_motion<T: Real>(
    machine: &Machine<T>,
    q: &Pose<T>,
    qd: &Vector3<T>,
    qdd: &Vector3<T>,
) -> LegMotion<T> {
    let geometry = LegGeometry::at(machine, q);
    let platform = PlatformMotion::at(q, qd, qdd);
    let w = platform.angular_velocity;
    let wd = platform.angular_acceleration;
    // One leg's rates from its arm qᵢ, unit nᵢ and length lᵢ.
    let leg = |arm: &Vector3<T>, n: &Vector3<T>, l: T| {
        let sd = platform.velocity + w.cross(arm);
        let sdd = platform.acceleration + wd.cross(arm) + w.cross(&w.cross(arm));
        let ld = n.dot(&sd);
        let wi = n.cross(&sd) / l;
        let ldd = n.dot(&sdd) + (sd.norm_squared() - ld * ld) / l;
        let wdi = (n.cross(&sdd) - wi * (T::of(2.0) * ld)) / l;
        (sd, sdd, ld, ldd, wi, wdi)
    };
    let (g, l) = (&geometry, geometry.length.as_vector());
    let [a, b, c] = [
        leg(&g.arm[0], &g.unit[0], l.x),
        leg(&g.arm[1], &g.unit[1], l.y),
        leg(&g.arm[2], &g.unit[2], l.z),
    ];
    LegMotion {
        geometry,
        platform,
        ball_velocity: [a.0, b.0, c.0],
        ball_acceleration: [a.1, b.1, c.1],
        length_rate: Vector3::new(a.2, b.2, c.2),
        length_acceleration: Vector3::new(a.3, b.3, c.3),
        angular_velocity: [a.4, b.4, c.4],
        angular_acceleration: [a.5, b.5, c.5],
    }
}
