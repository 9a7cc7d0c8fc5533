//! Contour error, thesis (3.1)–(3.14).
//!
//! Path part (3.1)–(3.6): `E = P_d − P_a`, average unit velocity
//! `V̄ = (Ṗ_a + Ṗ_d)/|Ṗ_a + Ṗ_d|` (3.3), contour error
//! `E_r = E − (E·V̄)V̄` (3.5): the part of the error normal to the path.
//! Orientation part (3.7)–(3.12): the same with `O = (α, β, γ)`.
//! Reduced to the machine's coordinates (3.13): `(E_rz, E_orα, E_orβ)`.
//!
//! In the thesis model the platform centre moves on the z axis only, so the
//! path is one-dimensional and, whenever it moves, `E_rz = 0` exactly: all of
//! the z error is along the path. The contour terms then act on orientation.
//!
//! **Standstill fallback.** `V̄` is undefined when `|Ṗ_a + Ṗ_d|` is below
//! the threshold of [`ContourOptions`] (derived from the sensor: [`ContourOptions::for_sensor`]) (every start from rest, every stationary
//! coordinate group such as z on trajectory 2). There the desired path is
//! locally a single point, the nearest path point to `P_a` is `P_d`, and the
//! contour error is the whole error: `V̄ = 0`, `E_r = E`. This is continuous
//! with the moving case in the limit of a path that reverses, and never NaN.
//!
//! Leg contour error by vector synthesis (3.14): `E_rL = IK(P_a + E_r) − L`,
//! the leg lengths that would put the platform on the path minus the measured.
//!
//! With the reference moving along z, an error along z is all tracking and no contour error; an error across it is contour error:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_core::control::{contour_error, ContourOptions};
//! use rps3_core::kinematics::Pose;
//! let (desired, rate) = (Pose::new(0.27, 0.0, 0.0), Vector3::new(0.01, 0.0, 0.0));
//! let options: ContourOptions = ContourOptions::default();
//! let along = contour_error(&desired, &rate, &Pose::new(0.2699, 0.0, 0.0), &rate, &options);
//! assert!(along.tracking.x > 0.0 && along.contour.x.abs() < 1e-15);
//! let across = contour_error(&desired, &rate, &Pose::new(0.27, 1e-3, 0.0), &rate, &options);
//! assert!((across.contour.y + 1e-3).abs() < 1e-15);
//! ```

use crate::kinematics::{KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::scalar::{impl_cast, Real};
use nalgebra::Vector3;

/// Thresholds of the contour-error computation.
///
/// Below a threshold the rate sum `Ṗ_a + Ṗ_d` is treated as zero and the
/// standstill fallback applies. The actual rate comes from differencing
/// measured lengths, so the threshold must sit above the rate noise of the
/// sensor, or at standstill V̄ follows quantization noise
/// ([`ContourOptions::for_sensor`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContourOptions<T: Real = f64> {
    /// Threshold on `|ż_a + ż_d|` for the path (z) part, m/s.
    pub min_speed_path: T,
    /// Threshold on `|(α̇, β̇)_a + (α̇, β̇)_d|` for the orientation part, rad/s.
    pub min_speed_orientation: T,
    /// Which rates define the path direction V̄.
    pub direction: ContourDirection,
}

/// Where the path direction V̄ of (3.3) comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ContourDirection {
    /// The thesis's `(Ṗ_a + Ṗ_d)/|Ṗ_a + Ṗ_d|`: the actual rate is a backward
    /// difference, half a period late and carrying the sensor's noise.
    #[default]
    Thesis,
    /// The reference rate alone, `Ṗ_d/|Ṗ_d|` (beyond the thesis): no lag, no
    /// measurement noise; where the reference stands still, the thesis's sum.
    Reference,
    /// Geometric (beyond the thesis): the contour error is the vector from
    /// the estimated pose to the nearest path point
    /// ([`crate::trajectory::path_distance`]), V̄ the path's tangent there.
    /// Needs the path ([`super::Controller::step_on_path`], which the
    /// simulator calls); a plain `step` falls back to the thesis's estimate.
    Geometric,
}

/// Floor of both thresholds with an ideal sensor (m/s and rad/s): rates
/// below 1e-9 are floating-point residue of forward kinematics, not motion.
pub const IDEAL_SENSOR_MIN_SPEED: f64 = 1e-9;

impl<T: Real> Default for ContourOptions<T> {
    /// The ideal-sensor floor for both parts.
    fn default() -> Self {
        Self {
            min_speed_path: T::of(IDEAL_SENSOR_MIN_SPEED),
            min_speed_orientation: T::of(IDEAL_SENSOR_MIN_SPEED),
            direction: ContourDirection::Thesis,
        }
    }
}

impl<T: Real> ContourOptions<T> {
    /// Thresholds above the rate noise of a leg sensor with `resolution`
    /// (m, quantization step; 0 for none) and Gaussian noise `noise_std` (m),
    /// differenced every `dt` s, on a platform whose joint circle has radius
    /// `platform_radius` (m):
    ///
    /// * leg-rate noise bound `ε_l = (r + 3·√2·σ)/dt` — two quantized readings
    ///   differ by up to one step `r` at rest, and the difference of two noisy
    ///   readings has standard deviation `√2·σ` (3σ bound);
    /// * z moves every leg by about `dz` (`∂l/∂z ≈ 1` near home), so the path
    ///   threshold is `2·ε_l` (the factor 2: V̄ must be dominated by motion,
    ///   not noise);
    /// * a tilt `dα` moves a ball joint by about `ρ·dα`, so the orientation
    ///   threshold is `2·ε_l/ρ`.
    ///
    /// Never below [`IDEAL_SENSOR_MIN_SPEED`]. With the thesis's 1 µm scale at
    /// T = 10 ms: 2e-4 m/s and 1.9e-3 rad/s, well below the trajectories'
    /// 0.18 rad/s tilt rate and above the standstill noise.
    pub fn for_sensor(resolution: T, noise_std: T, dt: T, platform_radius: T) -> Self {
        let r = if resolution.is_finite() && resolution > T::zero() {
            resolution
        } else {
            T::zero()
        };
        let s = if noise_std.is_finite() && noise_std > T::zero() {
            noise_std
        } else {
            T::zero()
        };
        let eps = if dt.is_finite() && dt > T::zero() {
            (r + T::of(3.0 * core::f64::consts::SQRT_2) * s) / dt
        } else {
            T::zero()
        };
        let rho = if platform_radius.is_finite() && platform_radius > T::zero() {
            platform_radius
        } else {
            T::one()
        };
        Self {
            min_speed_path: (T::of(2.0) * eps).max(T::of(IDEAL_SENSOR_MIN_SPEED)),
            min_speed_orientation: (T::of(2.0) * eps / rho).max(T::of(IDEAL_SENSOR_MIN_SPEED)),
            direction: ContourDirection::Thesis,
        }
    }

    /// Whether both thresholds are finite and non-negative.
    pub fn is_valid(&self) -> bool {
        [self.min_speed_path, self.min_speed_orientation]
            .iter()
            .all(|x| x.is_finite() && *x >= T::zero())
    }
}

impl_cast!(ContourOptions {
    min_speed_path: scalar,
    min_speed_orientation: scalar,
    direction: copy,
});

/// Tracking and contour error at one instant, in pose coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContourError<T: Real = f64> {
    /// Tracking error `q_d − q_a = (E_z, E_α, E_β)`.
    pub tracking: Vector3<T>,
    /// Contour error `(E_rz, E_orα, E_orβ)` (3.13).
    pub contour: Vector3<T>,
    /// Whether the path direction V̄ was defined (false: fallback used).
    pub path_direction_defined: bool,
    /// Whether the orientation direction V̄_o was defined.
    pub orientation_direction_defined: bool,
    /// V̄ of the path part (unit, or zero when undefined), `(x, y, z)`.
    pub path_direction: Vector3<T>,
    /// V̄_o of the orientation part (unit, or zero when undefined), `(α, β, γ)`.
    pub orientation_direction: Vector3<T>,
}

impl_cast!(ContourError {
    tracking: vector,
    contour: vector,
    path_direction_defined: copy,
    orientation_direction_defined: copy,
    path_direction: vector,
    orientation_direction: vector,
});

impl<T: Real> ContourError<T> {
    /// The part of a pose-space vector `v = (z, α, β)` normal to the path:
    /// `(I − V̄V̄ᵀ)` applied to the path and orientation parts separately
    /// (identity where a direction is undefined). CCPM keeps its accumulated
    /// precompensation in this space: a component along the path is a lead or
    /// lag that the contour error cannot see, so it would drift unobserved.
    pub fn normal_part(&self, v: &Vector3<T>) -> Vector3<T> {
        let p = Vector3::new(T::zero(), T::zero(), v.x);
        let o = Vector3::new(v.y, v.z, T::zero());
        let pn = p - self.path_direction * p.dot(&self.path_direction);
        let on = o - self.orientation_direction * o.dot(&self.orientation_direction);
        Vector3::new(pn.z, on.x, on.y)
    }

    /// [`ContourError::normal_part`] when `project`, else `v` unchanged (the
    /// CCPM accumulators with and without this project's projection).
    pub fn normal_part_if(&self, project: bool, v: &Vector3<T>) -> Vector3<T> {
        if project {
            self.normal_part(v)
        } else {
            *v
        }
    }
}

/// `E − (E·V̄)V̄` with `V̄` from `rate_sum`, or `E` at standstill (3.5), (3.11).
/// Returns the contour vector and V̄ (zero when undefined).
pub fn normal_component<T: Real>(
    error: &Vector3<T>,
    rate_sum: &Vector3<T>,
    min_speed: T,
) -> (Vector3<T>, Vector3<T>) {
    let speed = rate_sum.norm();
    if speed.is_finite() && speed > min_speed {
        let v = rate_sum / speed;
        (error - v * error.dot(&v), v)
    } else {
        (*error, Vector3::zeros())
    }
}

/// Contour error of the thesis model, whose path is `P = (0, 0, z)` and
/// orientation `O = (α, β, 0)`.
pub fn contour_error<T: Real>(
    desired: &Pose<T>,
    desired_rate: &Vector3<T>,
    actual: &Pose<T>,
    actual_rate: &Vector3<T>,
    options: &ContourOptions<T>,
) -> ContourError<T> {
    let tracking = desired - actual;
    let e_path = Vector3::new(T::zero(), T::zero(), tracking.x);
    let e_or = Vector3::new(tracking.y, tracking.z, T::zero());
    let mut rate = desired_rate + actual_rate;
    if options.direction == ContourDirection::Reference {
        // The desired rate alone, per part, where it is defined.
        if desired_rate.x.abs() > options.min_speed_path {
            rate.x = desired_rate.x;
        }
        if desired_rate.y.norm2(desired_rate.z) > options.min_speed_orientation {
            rate.y = desired_rate.y;
            rate.z = desired_rate.z;
        }
    }
    let v_path = Vector3::new(T::zero(), T::zero(), rate.x);
    let v_or = Vector3::new(rate.y, rate.z, T::zero());
    let (er, vp) = normal_component(&e_path, &v_path, options.min_speed_path);
    let (eo, vo) = normal_component(&e_or, &v_or, options.min_speed_orientation);
    ContourError {
        tracking,
        contour: Vector3::new(er.z, eo.x, eo.y),
        path_direction_defined: vp != Vector3::zeros(),
        orientation_direction_defined: vo != Vector3::zeros(),
        path_direction: vp,
        orientation_direction: vo,
    }
}

/// Leg contour error (3.14): `model.lengths(q_a + E_r) − measured`.
pub fn leg_contour_error<T: Real, K: KinematicModel<T> + ?Sized>(
    model: &K,
    machine: &Machine<T>,
    actual: &Pose<T>,
    contour: &Vector3<T>,
    measured: &LegLengths<T>,
) -> crate::Result<Vector3<T>> {
    Ok(model.lengths(machine, &(actual + contour))? - measured)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[allow(unused_imports)]
    use crate::kinematics::Pose;
    use crate::kinematics::{leg_lengths, ThesisModel};

    #[test]
    fn zero_on_the_path_and_orthogonal_to_the_direction() {
        let o = ContourOptions::<f64>::default();
        let q = Pose::new(0.27, 0.1, 0.2);
        let v = Vector3::new(0.0, 0.3, -0.1);
        let c = contour_error(&q, &v, &q, &v, &o);
        assert_eq!(c.contour, Vector3::zeros());
        // A lag along the path gives no orientation contour error.
        let lagging = q - v * 0.01;
        let c = contour_error(&q, &v, &lagging, &v, &o);
        assert!(c.contour.amax() < 1e-15);
        assert!(c.tracking.amax() > 1e-3);
        // A general error: the contour part is orthogonal to V̄ and no longer than E.
        let actual = q + Vector3::new(1e-4, 0.002, 0.003);
        let c = contour_error(&q, &v, &actual, &(v * 0.9), &o);
        let vbar = Vector3::new(v.y, v.z, 0.0).normalize();
        let eo = Vector3::new(c.contour.y, c.contour.z, 0.0);
        assert!(eo.dot(&vbar).abs() < 1e-16);
        assert!(eo.norm() <= Vector3::new(c.tracking.y, c.tracking.z, 0.0).norm());
        // z moves: the 1-D path part vanishes.
        let vz = Vector3::new(0.003, 0.3, -0.1);
        let c = contour_error(&q, &vz, &actual, &vz, &o);
        assert_eq!(c.contour.x, 0.0);
        assert!(c.path_direction_defined);
    }

    #[test]
    fn standstill_falls_back_to_the_whole_error() {
        let o = ContourOptions::<f64>::default();
        let q = Pose::new(0.27, 0.0, 0.0);
        let a = q + Vector3::new(1e-5, 1e-3, -2e-3);
        let z = Vector3::zeros();
        let c = contour_error(&q, &z, &a, &z, &o);
        assert!(!c.path_direction_defined && !c.orientation_direction_defined);
        assert_eq!(c.contour, c.tracking);
        assert!(c.contour.iter().all(|x| x.is_finite()));
        // Opposite rates cancelling: still finite.
        let v = Vector3::new(0.01, 0.1, 0.1);
        let c = contour_error(&q, &v, &a, &(-v), &o);
        assert!(c.contour.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn reference_direction_ignores_the_lagging_actual_rate() {
        let q = Pose::new(0.27, 0.1, 0.2);
        let v = Vector3::new(0.0, 0.3, -0.1);
        let actual = q + Vector3::new(0.0, 0.004, -0.003);
        // A late, noisy actual rate tilts the thesis's V̄ …
        let lagging = Vector3::new(0.0, 0.25, -0.02);
        let thesis = ContourOptions::<f64>::default();
        let reference = ContourOptions {
            direction: ContourDirection::Reference,
            ..thesis
        };
        let ct = contour_error(&q, &v, &actual, &lagging, &thesis);
        let cr = contour_error(&q, &v, &actual, &lagging, &reference);
        // … the reference direction keeps the contour error normal to q̇_d.
        let dir = Vector3::new(v.y, v.z, 0.0).normalize();
        let er = Vector3::new(cr.contour.y, cr.contour.z, 0.0);
        let et = Vector3::new(ct.contour.y, ct.contour.z, 0.0);
        assert!(er.dot(&dir).abs() < 1e-16);
        assert!(et.dot(&dir).abs() > 1e-5);
        // At a standing reference it falls back to the thesis's sum.
        let z = Vector3::zeros();
        let fallback = contour_error(&q, &z, &actual, &lagging, &reference);
        assert_eq!(fallback, contour_error(&q, &z, &actual, &lagging, &thesis));
    }

    #[test]
    fn sensor_thresholds_sit_above_quantization_rate_noise() {
        let m = Machine::thesis();
        let (r, dt) = (1e-6, 0.01);
        let o = ContourOptions::<f64>::for_sensor(r, 0.0, dt, 0.105);
        assert!((o.min_speed_path - 2e-4).abs() < 1e-12);
        // Rest at a pose, measurements quantized: the pose rate from
        // differencing two quantized readings one step apart stays below.
        let q = Pose::new(0.27, 0.05, -0.03);
        let l = leg_lengths(&m, &q);
        let quant = |x: f64| libm::round(x / r) * r;
        let l0 = l.map(quant);
        let mut worst: f64 = 0.0;
        for k in 0..8 {
            let d = Vector3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64) * r;
            let j = crate::kinematics::length_jacobian(&m, &q);
            let rate = j.try_inverse().unwrap() * (d / dt);
            let o_rate = Vector3::new(rate.y, rate.z, 0.0).norm();
            worst = worst.max(o_rate / o.min_speed_orientation);
            assert!(rate.x.abs() < o.min_speed_path, "{rate}");
        }
        assert!(worst < 1.0, "{worst}");
        let _ = l0;
        // Ideal sensor: the floor.
        let ideal = ContourOptions::for_sensor(0.0, 0.0, dt, 0.105);
        assert_eq!(ideal, ContourOptions::<f64>::default());
        // A trajectory's tilt rate (0.18 rad/s on trajectory 2) is far above.
        assert!(o.min_speed_orientation < 0.01);
    }

    #[test]
    fn leg_contour_error_is_ik_of_the_corrected_pose_minus_measured() {
        let m = Machine::thesis();
        let qa = Pose::new(0.27, 0.05, -0.02);
        let ec = Vector3::new(0.0, 1e-3, 2e-3);
        let measured = leg_lengths(&m, &qa);
        let e = leg_contour_error(&ThesisModel, &m, &qa, &ec, &measured).unwrap();
        assert!((e - (leg_lengths(&m, &(qa + ec)) - measured)).amax() < 1e-17);
        // To first order it is J·E_r.
        let j = crate::kinematics::length_jacobian(&m, &qa);
        assert!((e - j * ec).amax() < 0.02 * (j * ec).amax());
        assert_eq!(
            leg_contour_error(&ThesisModel, &m, &qa, &Vector3::zeros(), &measured).unwrap(),
            Vector3::zeros()
        );
    }
}
