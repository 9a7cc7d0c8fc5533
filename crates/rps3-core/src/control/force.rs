//! Computed-torque force control (3.44)–(3.45), alone and combined with CCS
//! (Fig. 3.23) and CCPM (Fig. 3.24).
//!
//! In joint (leg) space, with the joint-space model of the controller's
//! machine at the measured pose:
//!
//! `f = A(ä_cmd) + B + G`, `a_cmd = l̈_d + K_v(l̇_d − l̇) + K_p(l_d − l) [+ K_cp E_rL + K_ci ∫E_rL]`
//!
//! * FC: the bracket is absent — the thesis's (3.45).
//! * FC+CCS: the leg contour error (3.14) enters through a PI into the
//!   acceleration command.
//! * FC+CCPM: additionally the reference is precompensated in pose space as in
//!   [`super::position`] (accumulators kept normal to the path):
//!   `q_f = q_d + ∫V_c`, `V_c = K_v E_c + K_i ∫E_c`, and
//!   `l_d = IK(q_f)`, `l̇_d = J(q_f)(q̇_d + V_c)`,
//!   `l̈_d = J(q_f) q̈_d + J̇(q_f) q̇_f`.
//!
//! Gains act on accelerations (1/s², 1/s, 1/s³): unit-free, so the thesis's
//! Tables 3.7 and 3.9 carry over as printed. The command is the three leg
//! forces in N, limited to `±max_force` (saturation is reported).

use super::contour::ContourOptions;
use super::estimator::PoseEstimator;
use super::fault::{Fault, FaultCause, FaultLatch};
use super::{Controller, Measurement, StepOutput};
use crate::dynamics::joint_space_model;
use crate::error::{Error, Result};
use crate::kinematics::{leg_motion, ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::trajectory::TrajectorySample;
use nalgebra::Vector3;

/// Which force law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ForceLaw {
    /// Computed torque (3.45).
    Fc,
    /// Computed torque with cross-coupled contour PI (Fig. 3.23).
    FcCcs,
    /// Computed torque with cross-coupled precompensation (Fig. 3.24).
    FcCcpm,
}

impl ForceLaw {
    /// Name used by the Python API.
    pub const fn name(self) -> &'static str {
        match self {
            ForceLaw::Fc => "fc",
            ForceLaw::FcCcs => "fc_ccs",
            ForceLaw::FcCcpm => "fc_ccpm",
        }
    }
}

/// Gains of the computed-torque laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceGains {
    /// Position gain K_p, 1/s².
    pub kp: f64,
    /// Velocity gain K_v, 1/s.
    pub kv: f64,
    /// Contour PI proportional gain, 1/s².
    pub contour_p: f64,
    /// Contour PI integral gain, 1/s³.
    pub contour_i: f64,
    /// Precompensation K_v, 1/s.
    pub precompensation_p: f64,
    /// Precompensation K_i, 1/s².
    pub precompensation_i: f64,
}

/// Configuration of a computed-torque controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceConfig {
    /// The law.
    pub law: ForceLaw,
    /// Gains.
    pub gains: ForceGains,
    /// Control period, s.
    pub dt: f64,
    /// Leg force limit, N.
    pub max_force: f64,
    /// Contour-error thresholds.
    pub contour: ContourOptions,
    /// Forward-kinematics settings.
    pub forward: ForwardOptions,
}

impl ForceConfig {
    /// Defaults: T = 0.01 s, force limit 500 N.
    pub fn new(law: ForceLaw, gains: ForceGains) -> Self {
        Self {
            law,
            gains,
            dt: 0.01,
            max_force: 500.0,
            contour: ContourOptions::default(),
            forward: ForwardOptions::default(),
        }
    }

    /// Errors: non-positive period or limit, non-finite gains.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::InvalidParameter { name: "dt" });
        }
        if self.max_force.is_nan() || self.max_force <= 0.0 {
            return Err(Error::InvalidParameter { name: "max_force" });
        }
        let g = &self.gains;
        let gains = [
            g.kp,
            g.kv,
            g.contour_p,
            g.contour_i,
            g.precompensation_p,
            g.precompensation_i,
        ];
        if !gains.iter().all(|x| x.is_finite()) {
            return Err(Error::InvalidParameter { name: "gains" });
        }
        Ok(())
    }
}

/// A computed-torque controller.
#[derive(Clone, Copy, Debug)]
pub struct ComputedTorqueController<K: KinematicModel> {
    /// Constant configuration.
    pub config: ForceConfig,
    /// The kinematic model.
    pub model: K,
    estimator: PoseEstimator,
    leg_contour_integral: LegLengths,
    contour_integral: Pose,
    precompensation: Pose,
    latch: FaultLatch,
}

impl<K: KinematicModel> ComputedTorqueController<K> {
    /// A controller in its initial state. Errors: invalid configuration.
    pub fn new(model: K, config: ForceConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            model,
            estimator: PoseEstimator::new(Vector3::zeros(), Vector3::zeros()),
            leg_contour_integral: Vector3::zeros(),
            contour_integral: Vector3::zeros(),
            precompensation: Vector3::zeros(),
            latch: FaultLatch::default(),
        })
    }
}

impl<K: KinematicModel> Controller for ComputedTorqueController<K> {
    fn reset(&mut self, machine: &Machine, start: &Pose, start_lengths: &LegLengths) {
        self.estimator = PoseEstimator::new(*start, *start_lengths);
        self.leg_contour_integral = Vector3::zeros();
        self.contour_integral = Vector3::zeros();
        self.precompensation = Vector3::zeros();
        // Safe command before the first cycle: hold the machine against gravity.
        let z = Vector3::zeros();
        self.latch.reset(
            joint_space_model(machine, start, &z)
                .map(|m| m.g)
                .unwrap_or(z),
        );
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
        let qa = est.pose;
        let l_ref = front.reference_lengths;
        let err = front.error;
        let e_rl = front.diagnostics.leg_contour_error;
        let mut diag = front.diagnostics;
        let g = &cfg.gains;
        // Reference in leg space (precompensated for FC+CCPM).
        let mut qf = reference.q;
        let mut qf_rate = reference.qd;
        if cfg.law == ForceLaw::FcCcpm {
            self.contour_integral = err.normal_part(&(self.contour_integral + err.contour * dt));
            let v = err.contour * g.precompensation_p + self.contour_integral * g.precompensation_i;
            self.precompensation = err.normal_part(&(self.precompensation + v * dt));
            qf += self.precompensation;
            qf_rate += v;
        }
        let lm = leg_motion(machine, &qf, &qf_rate, &reference.qdd);
        let ld = if cfg.law == ForceLaw::FcCcpm {
            lm.geometry.length
        } else {
            l_ref
        };
        diag.lengths_target = ld;
        let mut a_cmd = lm.length_acceleration
            + (lm.length_rate - est.length_rate) * g.kv
            + (ld - measured) * g.kp;
        if cfg.law != ForceLaw::Fc {
            self.leg_contour_integral += e_rl * dt;
            a_cmd += e_rl * g.contour_p + self.leg_contour_integral * g.contour_i;
        }
        let model = match joint_space_model(machine, &qa, &est.pose_rate) {
            Ok(m) => m,
            Err(error) => {
                let fault = Fault {
                    cause: FaultCause::Command,
                    error,
                };
                return self.latch.trip(fault, diag);
            }
        };
        let f = model.a * a_cmd + model.b + model.g;
        if !f.iter().all(|x| x.is_finite()) {
            let fault = Fault {
                cause: FaultCause::Command,
                error: Error::NonFinite {
                    input: "force command",
                },
            };
            return self.latch.trip(fault, diag);
        }
        let limit = cfg.max_force;
        let saturated = f.amax() > limit;
        let f = f.map(|x| x.clamp(-limit, limit));
        self.latch.accept(f, saturated, diag)
    }
}
