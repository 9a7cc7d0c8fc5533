//! Hybrid (parallel) position/force control in the workspace, thesis
//! (3.46)–(3.54), and its combination with CCS (Fig. 3.32).
//!
//! Task-space model (3.46): `f_e = C(r) r̈ + D(r, ṙ) + E(r) + F`, `F` the
//! force the platform exerts on the environment, `f_e = (∂l/∂q)ᵀ τ`.
//! Control (3.50)–(3.53):
//!
//! `f_e = Ĉ M_d⁻¹ f̃ + D̂ + Ê + F̂`, `f̃ = f̃_p + f̃_f`,
//! `f̃_p = M_d r̈_d + k_v ė_p + k_p e_p [+ k_cp E_c + k_ci ∫E_c]`,
//! `f̃_f = k_w e_f + k_i ∫e_f dt`,
//!
//! with `e_p = r_d − r`, `e_f = f_d − F̂`, `f_d = f_d(t) n_c` the desired contact
//! force along the surface normal and `F̂` the measured contact force. In the
//! free directions only the position PD acts; along the normal the force PI
//! wins at steady state (its integral can only stop moving when `e_f = 0`),
//! which is the parallel regulator's zero steady-state force error (3.58).
//! The bracket is the CCS term of Fig. 3.32: the workspace contour error
//! through a PI.
//!
//! The thesis prints no gain table for hybrid control; [`HybridGains::default`]
//! is this project's choice, documented there. Loss of contact (desired force
//! but no measured force) is reported, not a fault. After a fault the law
//! drops its force loop and withdraws along the normal under its position PD
//! ([`super::servo`]).
//!
//! A hybrid controller pressing 10 N along the pose's z axis; the force profile is a function of time:
//!
//! ```
//! use rps3_core::control::{ForceProfile, HybridConfig, HybridController, HybridGains};
//! use rps3_core::kinematics::{pose_z_axis, ThesisModel};
//! let ramp = ForceProfile::Ramp { force: 10.0, duration: 0.5 };
//! assert_eq!(ramp.at(0.25), 5.0);
//! let config = HybridConfig::new(HybridGains::default(), pose_z_axis(), ForceProfile::Constant(10.0));
//! let ctrl = HybridController::new(ThesisModel, config)?;
//! # let _ = ctrl;
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::contour::ContourOptions;
use super::fault::{Fault, FaultCause};
use super::force::{ramp_stop, MAX_FORCE};
use super::servo::{Law, LawCommand, LawInput, SafeStop, Servo, ServoConfig, StopInput};
use super::Diagnostics;
use crate::dynamics::task_space_model;
use crate::error::{Error, Result};
use crate::kinematics::jacobian::solve_transposed;
use crate::kinematics::{ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::scalar::{impl_cast, Real};
use nalgebra::{Matrix3, Vector3};

/// A desired contact-force magnitude over time (N along the surface normal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForceProfile<T: Real = f64> {
    /// Constant force, N.
    Constant(T),
    /// Linear ramp from 0 to `force` over `duration` s, then constant.
    Ramp {
        /// Final force, N.
        force: T,
        /// Ramp time, s (> 0).
        duration: T,
    },
    /// 0 until `time`, then `force`.
    Step {
        /// Force after the step, N.
        force: T,
        /// Step time, s.
        time: T,
    },
}

impl<T: Real> ForceProfile<T> {
    /// Desired force at time `t`, N.
    pub fn at(&self, t: T) -> T {
        match *self {
            ForceProfile::Constant(f) => f,
            ForceProfile::Ramp { force, duration } => {
                if duration > T::zero() {
                    force * (t / duration).clamp(T::zero(), T::one())
                } else {
                    force
                }
            }
            ForceProfile::Step { force, time } => {
                if t >= time {
                    force
                } else {
                    T::zero()
                }
            }
        }
    }

    /// The same profile in another scalar.
    pub fn cast<U: Real>(&self) -> ForceProfile<U> {
        let c = crate::scalar::cast::<T, U>;
        match *self {
            ForceProfile::Constant(f) => ForceProfile::Constant(c(f)),
            ForceProfile::Ramp { force, duration } => ForceProfile::Ramp {
                force: c(force),
                duration: c(duration),
            },
            ForceProfile::Step { force, time } => ForceProfile::Step {
                force: c(force),
                time: c(time),
            },
        }
    }

    fn is_valid(&self) -> bool {
        match *self {
            ForceProfile::Constant(f) => f.is_finite(),
            ForceProfile::Ramp { force, duration } => {
                force.is_finite() && duration.is_finite() && duration > T::zero()
            }
            ForceProfile::Step { force, time } => force.is_finite() && time.is_finite(),
        }
    }
}

/// Gains of the hybrid regulator (task space, per coordinate z, α, β).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridGains<T: Real = f64> {
    /// Desired inertia `M_d` (diagonal), kg and kg·m².
    pub md: Vector3<T>,
    /// Position gain `k_p` (N/m, N·m/rad).
    pub kp: Vector3<T>,
    /// Velocity gain `k_v` (N·s/m, N·m·s/rad).
    pub kv: Vector3<T>,
    /// Force proportional gain `k_w` (unitless).
    pub kw: T,
    /// Force integral gain `k_i`, 1/s.
    pub ki: T,
    /// CCS contour PI proportional gain (as `k_p`), Fig. 3.32.
    pub contour_p: Vector3<T>,
    /// CCS contour PI integral gain, per s.
    pub contour_i: Vector3<T>,
}

impl<T: Real> Default for HybridGains<T> {
    /// This project's gains (the thesis prints none): with unit desired
    /// inertia the free directions get `s² + 40 s + 400` (ω = 20 rad/s,
    /// ζ = 1); along a normal of stiffness k_f the loop (3.58) is
    /// `s³ + 40 s² + (400 + k_w k_f) s + k_i k_f`, which by Routh-Hurwitz is
    /// stable for every k_f when `40 k_w > k_i`: the defaults `k_w = 0.05`,
    /// `k_i = 1 /s` (continuous time; at T = 10 ms keep `k_w k_f ≲ 5000`).
    fn default() -> Self {
        Self {
            md: Vector3::new(T::one(), T::one(), T::one()),
            kp: Vector3::new(T::of(400.0), T::of(400.0), T::of(400.0)),
            kv: Vector3::new(T::of(40.0), T::of(40.0), T::of(40.0)),
            kw: T::of(0.05),
            ki: T::one(),
            contour_p: Vector3::zeros(),
            contour_i: Vector3::zeros(),
        }
    }
}

impl_cast!(HybridGains {
    md: vector,
    kp: vector,
    kv: vector,
    kw: scalar,
    ki: scalar,
    contour_p: vector,
    contour_i: vector,
});

/// Configuration of a hybrid controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridConfig<T: Real = f64> {
    /// Gains; set the contour gains for hybrid + CCS (Fig. 3.32).
    pub gains: HybridGains<T>,
    /// Contact normal in pose coordinates (unit), pointing into the environment.
    pub normal: Vector3<T>,
    /// Desired contact force along the normal.
    pub force: ForceProfile<T>,
    /// Control period, s.
    pub dt: T,
    /// Leg force limit, N (the final clamp).
    pub max_force: T,
    /// Contour-error thresholds.
    pub contour: ContourOptions<T>,
    /// Forward-kinematics settings (servo default: cap 8).
    pub forward: ForwardOptions<T>,
    /// Safe stop after a fault (withdraw along the normal).
    pub safe_stop: SafeStop<T>,
    /// Back-calculation gain of the anti-windup, `[0, 1]`.
    pub anti_windup: T,
}

impl HybridConfig {
    /// Hybrid control pressing along `normal` with `force`; T = 0.01 s, 500 N
    /// limit (in f64; `cast` gives another scalar's).
    pub fn new(gains: HybridGains, normal: Vector3<f64>, force: ForceProfile) -> Self {
        let servo = ServoConfig::new(0.01, MAX_FORCE);
        Self {
            gains,
            normal,
            force,
            dt: servo.dt,
            max_force: servo.max_command,
            contour: servo.contour,
            forward: servo.forward,
            safe_stop: servo.safe_stop,
            anti_windup: servo.anti_windup,
        }
    }
}

impl_cast!(HybridConfig {
    gains: cast,
    normal: vector,
    force: cast,
    dt: scalar,
    max_force: scalar,
    contour: cast,
    forward: cast,
    safe_stop: cast,
    anti_windup: scalar,
});

impl<T: Real> HybridConfig<T> {
    /// The shared part.
    pub fn servo(&self) -> ServoConfig<T> {
        ServoConfig {
            dt: self.dt,
            max_command: self.max_force,
            forward: self.forward,
            contour: self.contour,
            safe_stop: self.safe_stop,
            anti_windup: self.anti_windup,
        }
    }

    /// Errors: invalid period, limit, gains, normal or profile.
    pub fn validate(&self) -> Result<()> {
        self.servo().validate()?;
        HybridControl::new(self).validate()
    }
}

/// Hybrid position/force control (± CCS) as a [`Law`]: gains and state.
#[derive(Clone, Copy, Debug)]
pub struct HybridControl<T: Real = f64> {
    /// Gains.
    pub gains: HybridGains<T>,
    /// Contact normal (unit, pose coordinates).
    pub normal: Vector3<T>,
    /// Desired force profile.
    pub force: ForceProfile<T>,
    force_integral: Vector3<T>,
    contour_integral: Vector3<T>,
    /// Whether the last cycle wanted contact but measured none.
    pub contact_lost: bool,
}

impl<T: Real> HybridControl<T> {
    /// The law part of `config`, in its initial state.
    pub fn new(config: &HybridConfig<T>) -> Self {
        Self {
            gains: config.gains,
            normal: config.normal,
            force: config.force,
            force_integral: Vector3::zeros(),
            contour_integral: Vector3::zeros(),
            contact_lost: false,
        }
    }

    fn uses_contour(&self) -> bool {
        self.gains.contour_p != Vector3::zeros() || self.gains.contour_i != Vector3::zeros()
    }
}

impl<T: Real> Law<T> for HybridControl<T> {
    fn name(&self) -> &'static str {
        if self.uses_contour() {
            "hybrid_ccs"
        } else {
            "hybrid"
        }
    }

    fn validate(&self) -> Result<()> {
        let g = &self.gains;
        let vectors = [g.md, g.kp, g.kv, g.contour_p, g.contour_i];
        let finite = vectors.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && g.kw.is_finite()
            && g.ki.is_finite();
        if !finite || !g.md.iter().all(|x| *x > T::zero()) {
            return Err(Error::InvalidParameter { name: "gains" });
        }
        let n = self.normal.norm();
        if !(n.is_finite() && (n - T::one()).abs() < T::of(1e-9)) {
            return Err(Error::InvalidParameter {
                name: "normal (must be a unit vector)",
            });
        }
        if !self.force.is_valid() {
            return Err(Error::InvalidParameter {
                name: "force profile",
            });
        }
        Ok(())
    }

    fn reset<K: KinematicModel<T>>(
        &mut self,
        _model: &K,
        _machine: &Machine<T>,
        _start: &Pose<T>,
        _start_lengths: &LegLengths<T>,
    ) {
        self.force_integral = Vector3::zeros();
        self.contour_integral = Vector3::zeros();
        self.contact_lost = false;
    }

    fn initial_command(&self, machine: &Machine<T>, start: &Pose<T>) -> Vector3<T> {
        super::force::stop_force(machine, start, super::ForceStopTarget::Gravity)
    }

    fn command<K: KinematicModel<T>>(
        &mut self,
        input: &LawInput<'_, K, T>,
        diag: &mut Diagnostics<T>,
    ) -> core::result::Result<LawCommand<T>, Fault> {
        let (machine, reference, dt) = (input.machine, input.reference, input.dt);
        let est = input.front.estimate;
        let r = est.pose;
        let err = input.front.error;
        let contact = input
            .measurement
            .contact_force
            .unwrap_or_else(Vector3::zeros);
        if !contact.iter().all(|x| x.is_finite()) {
            return Err(Fault {
                cause: FaultCause::Measurement,
                error: Error::NonFinite {
                    input: "contact force",
                },
            });
        }
        let g = self.gains;
        let f_desired = self.normal * self.force.at(input.time);
        diag.contact_force_desired = f_desired;
        self.contact_lost = f_desired.norm() > T::zero() && contact.norm() == T::zero();
        // (3.52) position part, with the CCS contour PI of Fig. 3.32.
        let e_p = reference.q - r;
        let e_v = reference.qd - est.pose_rate;
        self.contour_integral += err.contour * dt;
        let f_p = g.md.component_mul(&reference.qdd)
            + g.kv.component_mul(&e_v)
            + g.kp.component_mul(&e_p)
            + g.contour_p.component_mul(&err.contour)
            + g.contour_i.component_mul(&self.contour_integral);
        // (3.53) force part.
        let e_f = f_desired - contact;
        self.force_integral += e_f * dt;
        let f_f = e_f * g.kw + self.force_integral * g.ki;
        // (3.50) with the model at the measured pose.
        let model = task_space_model(machine, &r, &est.pose_rate).map_err(|error| Fault {
            cause: FaultCause::Command,
            error,
        })?;
        let md_inv = Matrix3::from_diagonal(&g.md.map(|x| T::one() / x));
        let f_e = model.c * (md_inv * (f_p + f_f)) + model.d + model.e + contact;
        // Jᵀ τ = F_e by the closed-form adjugate (refuses a singular or
        // non-finite solve).
        let tau = solve_transposed(&model.jacobian, &f_e).map_err(|error| Fault {
            cause: FaultCause::Command,
            error,
        })?;
        Ok(LawCommand {
            command: tau,
            saturated: false,
        })
    }

    fn unwind(&mut self, machine: &Machine<T>, pose: &Pose<T>, excess: &Vector3<T>, gain: T) {
        // τ excess → f̃ excess (M_d C⁻¹ Jᵀ, C and J depend on q only); the
        // force integral's part is taken back.
        if self.gains.ki == T::zero() {
            return;
        }
        let Ok(model) = task_space_model(machine, pose, &Vector3::zeros()) else {
            return;
        };
        let Some(ci) = model.c.try_inverse() else {
            return;
        };
        let jt = model.jacobian.transpose();
        let df = Matrix3::from_diagonal(&self.gains.md) * (ci * (jt * excess));
        if df.iter().all(|x| x.is_finite()) {
            // Only along the normal does the force integral act at steady state.
            let along = self.normal * self.normal.dot(&df);
            self.force_integral -= along * (gain / self.gains.ki);
        }
    }

    fn safe_stop<K: KinematicModel<T>>(&mut self, input: &StopInput<'_, K, T>) -> Vector3<T> {
        let Some(est) = input.estimate else {
            return ramp_stop(input);
        };
        // Withdraw: the position PD moves the platform from the fault pose
        // back along −normal; the force loop is off, the contact force is
        // still compensated while it lasts.
        let g = self.gains;
        let s = input.stop.fraction(input.since_fault);
        let target = input.hold_pose - self.normal * (input.stop.withdraw_distance * s);
        let f_p = g.kv.component_mul(&(-est.pose_rate)) + g.kp.component_mul(&(target - est.pose));
        let contact = input
            .measurement
            .contact_force
            .filter(|c| c.iter().all(|x| x.is_finite()))
            .unwrap_or_else(Vector3::zeros);
        let Ok(model) = task_space_model(input.machine, &est.pose, &est.pose_rate) else {
            return ramp_stop(input);
        };
        let md_inv = Matrix3::from_diagonal(&g.md.map(|x| T::one() / x));
        let f_e = model.c * (md_inv * f_p) + model.d + model.e + contact;
        solve_transposed(&model.jacobian, &f_e).unwrap_or_else(|_| ramp_stop(input))
    }
}

/// A hybrid controller: [`HybridControl`] in the [`Servo`] skeleton.
pub type HybridController<K, T = f64> = Servo<HybridControl<T>, K, T>;

impl<T: Real, K: KinematicModel<T>> Servo<HybridControl<T>, K, T> {
    /// A controller in its initial state. Errors: invalid configuration.
    pub fn new(model: K, config: HybridConfig<T>) -> Result<Self> {
        Servo::from_parts(model, HybridControl::new(&config), config.servo())
    }
}
