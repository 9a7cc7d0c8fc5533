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
//! but no measured force) is reported, not a fault.

use super::contour::ContourOptions;
use super::estimator::PoseEstimator;
use super::fault::{Fault, FaultCause, FaultLatch};
use super::{Controller, Measurement, StepOutput};
use crate::dynamics::task_space_model;
use crate::error::{Error, Result};
use crate::kinematics::{ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::trajectory::TrajectorySample;
use nalgebra::{Matrix3, Vector3};

/// A desired contact-force magnitude over time (N along the surface normal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForceProfile {
    /// Constant force, N.
    Constant(f64),
    /// Linear ramp from 0 to `force` over `duration` s, then constant.
    Ramp {
        /// Final force, N.
        force: f64,
        /// Ramp time, s (> 0).
        duration: f64,
    },
    /// 0 until `time`, then `force`.
    Step {
        /// Force after the step, N.
        force: f64,
        /// Step time, s.
        time: f64,
    },
}

impl ForceProfile {
    /// Desired force at time `t`, N.
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            ForceProfile::Constant(f) => f,
            ForceProfile::Ramp { force, duration } => {
                if duration > 0.0 {
                    force * (t / duration).clamp(0.0, 1.0)
                } else {
                    force
                }
            }
            ForceProfile::Step { force, time } => {
                if t >= time {
                    force
                } else {
                    0.0
                }
            }
        }
    }

    fn is_valid(&self) -> bool {
        match *self {
            ForceProfile::Constant(f) => f.is_finite(),
            ForceProfile::Ramp { force, duration } => {
                force.is_finite() && duration.is_finite() && duration > 0.0
            }
            ForceProfile::Step { force, time } => force.is_finite() && time.is_finite(),
        }
    }
}

/// Gains of the hybrid regulator (task space, per coordinate z, α, β).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridGains {
    /// Desired inertia `M_d` (diagonal), kg and kg·m².
    pub md: Vector3<f64>,
    /// Position gain `k_p` (N/m, N·m/rad).
    pub kp: Vector3<f64>,
    /// Velocity gain `k_v` (N·s/m, N·m·s/rad).
    pub kv: Vector3<f64>,
    /// Force proportional gain `k_w` (unitless).
    pub kw: f64,
    /// Force integral gain `k_i`, 1/s.
    pub ki: f64,
    /// CCS contour PI proportional gain (as `k_p`), Fig. 3.32.
    pub contour_p: Vector3<f64>,
    /// CCS contour PI integral gain, per s.
    pub contour_i: Vector3<f64>,
}

impl Default for HybridGains {
    /// This project's gains (the thesis prints none): with unit desired
    /// inertia the free directions get `s² + 40 s + 400` (ω = 20 rad/s,
    /// ζ = 1); along a normal of stiffness k_f the loop (3.58) is
    /// `s³ + 40 s² + (400 + k_w k_f) s + k_i k_f`, which by Routh-Hurwitz is
    /// stable for every k_f when `40 k_w > k_i`: the defaults `k_w = 0.05`,
    /// `k_i = 1 /s` (continuous time; at T = 10 ms keep `k_w k_f ≲ 5000`).
    fn default() -> Self {
        Self {
            md: Vector3::new(1.0, 1.0, 1.0),
            kp: Vector3::new(400.0, 400.0, 400.0),
            kv: Vector3::new(40.0, 40.0, 40.0),
            kw: 0.05,
            ki: 1.0,
            contour_p: Vector3::zeros(),
            contour_i: Vector3::zeros(),
        }
    }
}

/// Configuration of a hybrid controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridConfig {
    /// Gains; set the contour gains for hybrid + CCS (Fig. 3.32).
    pub gains: HybridGains,
    /// Contact normal in pose coordinates (unit), pointing into the environment.
    pub normal: Vector3<f64>,
    /// Desired contact force along the normal.
    pub force: ForceProfile,
    /// Control period, s.
    pub dt: f64,
    /// Leg force limit, N.
    pub max_force: f64,
    /// Contour-error thresholds.
    pub contour: ContourOptions,
    /// Forward-kinematics settings.
    pub forward: ForwardOptions,
}

impl HybridConfig {
    /// Hybrid control pressing along `normal` with `force`; T = 0.01 s, 500 N limit.
    pub fn new(gains: HybridGains, normal: Vector3<f64>, force: ForceProfile) -> Self {
        Self {
            gains,
            normal,
            force,
            dt: 0.01,
            max_force: 500.0,
            contour: ContourOptions::default(),
            forward: ForwardOptions::default(),
        }
    }

    /// Errors: invalid period, limit, gains, normal or profile.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        if self.max_force.is_nan() || self.max_force <= 0.0 {
            return Err(Error::InvalidParameter { name: "max_force" });
        }
        let g = &self.gains;
        let vectors = [g.md, g.kp, g.kv, g.contour_p, g.contour_i];
        let finite = vectors.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && g.kw.is_finite()
            && g.ki.is_finite();
        if !finite || !g.md.iter().all(|x| *x > 0.0) {
            return Err(Error::InvalidParameter { name: "gains" });
        }
        let n = self.normal.norm();
        if !(n.is_finite() && (n - 1.0).abs() < 1e-9) {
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
}

/// A hybrid position/force controller.
#[derive(Clone, Copy, Debug)]
pub struct HybridController<K: KinematicModel> {
    /// Constant configuration.
    pub config: HybridConfig,
    /// The kinematic model.
    pub model: K,
    estimator: PoseEstimator,
    force_integral: Vector3<f64>,
    contour_integral: Vector3<f64>,
    cycles: u64,
    latch: FaultLatch,
    /// Whether the last cycle wanted contact but measured none.
    pub contact_lost: bool,
}

impl<K: KinematicModel> HybridController<K> {
    /// A controller in its initial state. Errors: invalid configuration.
    pub fn new(model: K, config: HybridConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            model,
            estimator: PoseEstimator::new(Vector3::zeros(), Vector3::zeros()),
            force_integral: Vector3::zeros(),
            contour_integral: Vector3::zeros(),
            cycles: 0,
            latch: FaultLatch::default(),
            contact_lost: false,
        })
    }
}

impl<K: KinematicModel> Controller for HybridController<K> {
    fn reset(&mut self, machine: &Machine, start: &Pose, start_lengths: &LegLengths) {
        self.estimator = PoseEstimator::new(*start, *start_lengths);
        self.force_integral = Vector3::zeros();
        self.contour_integral = Vector3::zeros();
        self.cycles = 0;
        let z = Vector3::zeros();
        let safe = crate::dynamics::joint_space_model(machine, start, &z).map(|m| m.g);
        self.latch.reset(safe.unwrap_or(z));
        self.contact_lost = false;
    }

    fn fault(&self) -> Option<Fault> {
        self.latch.fault
    }

    fn step(
        &mut self,
        machine: &Machine,
        reference: &TrajectorySample,
        measurement: &Measurement,
    ) -> StepOutput {
        let previous = self.estimator.pose;
        if let Some(out) = self.latch.held(previous) {
            return out;
        }
        let cfg = self.config;
        let dt = cfg.dt;
        let measured = &measurement.lengths;
        let front = match self.estimator.front(
            &self.model,
            machine,
            reference,
            measured,
            &cfg.forward,
            &cfg.contour,
            dt,
        ) {
            Ok(f) => f,
            Err((fault, diag)) => return self.latch.trip(fault, diag),
        };
        let est = front.estimate;
        let r = est.pose;
        let err = front.error;
        let mut diag = front.diagnostics;
        let contact = measurement.contact_force.unwrap_or_else(Vector3::zeros);
        if !contact.iter().all(|x| x.is_finite()) {
            let fault = Fault {
                cause: FaultCause::Measurement,
                error: Error::NonFinite {
                    input: "contact force",
                },
            };
            return self.latch.trip(fault, diag);
        }
        let g = &cfg.gains;
        let t = self.cycles as f64 * dt;
        let f_desired = cfg.normal * cfg.force.at(t);
        diag.contact_force_desired = f_desired;
        self.contact_lost = f_desired.norm() > 0.0 && contact.norm() == 0.0;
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
        let model = match task_space_model(machine, &r, &est.pose_rate) {
            Ok(m) => m,
            Err(error) => {
                let fault = Fault {
                    cause: FaultCause::Command,
                    error,
                };
                return self.latch.trip(fault, diag);
            }
        };
        let md_inv = Matrix3::from_diagonal(&g.md.map(|x| 1.0 / x));
        let f_e = model.c * (md_inv * (f_p + f_f)) + model.d + model.e + contact;
        let tau = model.jacobian.transpose().lu().solve(&f_e);
        let tau = match tau {
            Some(t) if t.iter().all(|x| x.is_finite()) => t,
            _ => {
                let fault = Fault {
                    cause: FaultCause::Command,
                    error: Error::Singular {
                        determinant: model.jacobian.determinant(),
                    },
                };
                return self.latch.trip(fault, diag);
            }
        };
        let limit = cfg.max_force;
        let saturated = tau.amax() > limit;
        let tau = tau.map(|x| x.clamp(-limit, limit));
        self.cycles += 1;
        self.latch.accept(tau, saturated, diag)
    }
}
