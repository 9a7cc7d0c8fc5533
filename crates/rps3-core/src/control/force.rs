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
//! * Without reference feed-forward ([`ForceConfig::reference_feedforward`]
//!   `false`): `a_cmd = −K_v l̇ + K_p(l_d − l) [+ …]` — the PD acts on the
//!   measured leg rate and neither `l̇_d` nor `l̈_d` enters. This is how the
//!   thesis's Tables 3.8/3.10 read: its α, β errors are those of the
//!   overdamped loop `K_p/(s² + K_v s + K_p)` (slow pole ≈ 2.3 rad/s with
//!   Table 3.7's gains: ≈ 0.38 rad of lag on trajectory 2), 0.9–1.6× of its
//!   printed α, β columns, where the law as (3.45) writes it is 6–8× below
//!   them. Its z columns are not reproduced by any reading (see the report).
//!   Controllers `fc_ccs_thesis` and `fc_ccpm_thesis` use it.
//! * FC+CCPM: additionally the reference is precompensated in pose space as in
//!   [`super::position`] (accumulators kept normal to the path):
//!   `q_f = q_d + ∫V_c`, `V_c = K_v E_c + K_i ∫E_c`, and
//!   `l_d = IK(q_f)`, `l̇_d = J(q_f)(q̇_d + V_c)`,
//!   `l̈_d = J(q_f) q̈_d + J̇(q_f) q̇_f`.
//!
//! Gains act on accelerations (1/s², 1/s, 1/s³): unit-free, so the thesis's
//! Tables 3.7 and 3.9 carry over as printed. The command is the three leg
//! forces in N, limited to `±max_force` (saturation is reported; the clamp
//! excess is taken back out of the contour integral, [`super::servo`]).
//! After a fault the law ramps to the gravity-holding forces (or zero).
//!
//! The FC-CCPM computed-torque law, built and checked (its gains in the laws' own units, 1/s² and 1/s):
//!
//! ```
//! use rps3_core::control::{ComputedTorqueController, ForceConfig, ForceGains, ForceLaw};
//! use rps3_core::kinematics::ThesisModel;
//! let gains = ForceGains { kp: 400.0, kv: 40.0, contour_p: 400.0, contour_i: 100.0, precompensation_p: 20.0, precompensation_i: 10.0 };
//! let config = ForceConfig::new(ForceLaw::FcCcpm, gains);
//! config.validate()?;
//! let ctrl = ComputedTorqueController::new(ThesisModel, config)?;
//! # let _ = ctrl;
//! # Ok::<(), rps3_core::Error>(())
//! ```

use super::contour::ContourOptions;
use super::fault::{Fault, FaultCause};
use super::servo::{
    ForceStopTarget, Law, LawCommand, LawInput, SafeStop, Servo, ServoConfig, StopInput,
};
use super::Diagnostics;
use crate::dynamics::joint_space_model;
use crate::error::{Error, Result};
use crate::kinematics::{leg_motion, ForwardOptions, KinematicModel, LegLengths, Pose};
use crate::machine::Machine;
use crate::scalar::{impl_cast, Real};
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
pub struct ForceGains<T: Real = f64> {
    /// Position gain K_p, 1/s².
    pub kp: T,
    /// Velocity gain K_v, 1/s.
    pub kv: T,
    /// Contour PI proportional gain, 1/s².
    pub contour_p: T,
    /// Contour PI integral gain, 1/s³.
    pub contour_i: T,
    /// Precompensation K_v, 1/s.
    pub precompensation_p: T,
    /// Precompensation K_i, 1/s².
    pub precompensation_i: T,
}

impl<T: Real> ForceGains<T> {
    /// Whether every gain is finite.
    pub fn is_valid(&self) -> bool {
        [
            self.kp,
            self.kv,
            self.contour_p,
            self.contour_i,
            self.precompensation_p,
            self.precompensation_i,
        ]
        .iter()
        .all(|x| x.is_finite())
    }
}

impl_cast!(ForceGains {
    kp: scalar,
    kv: scalar,
    contour_p: scalar,
    contour_i: scalar,
    precompensation_p: scalar,
    precompensation_i: scalar,
});

/// Default leg force limit of the force and hybrid laws, N.
pub const MAX_FORCE: f64 = 500.0;

/// Configuration of a computed-torque controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceConfig<T: Real = f64> {
    /// The law.
    pub law: ForceLaw,
    /// Gains.
    pub gains: ForceGains<T>,
    /// Control period, s.
    pub dt: T,
    /// Leg force limit, N (the final clamp).
    pub max_force: T,
    /// Contour-error thresholds.
    pub contour: ContourOptions<T>,
    /// Forward-kinematics settings (servo default: cap 8).
    pub forward: ForwardOptions<T>,
    /// Safe stop after a fault (ramp to the gravity forces by default).
    pub safe_stop: SafeStop<T>,
    /// Back-calculation gain of the anti-windup, `[0, 1]`.
    pub anti_windup: T,
    /// FC+CCPM: keep the accumulated precompensation normal to the path (this
    /// project's change; `false` is the thesis's FC+CCPM).
    pub projection: bool,
    /// Feed the reference leg rate and acceleration forward (`l̇_d` in the
    /// velocity term, `l̈_d` ahead of the PD), as (3.45) writes it. `false`
    /// is the reading under which the thesis's Tables 3.8/3.10 come out (see
    /// the module docs).
    pub reference_feedforward: bool,
}

impl ForceConfig {
    /// Defaults: T = 0.01 s, force limit 500 N (in f64; `cast` gives
    /// another scalar's).
    pub fn new(law: ForceLaw, gains: ForceGains) -> Self {
        let servo = ServoConfig::new(0.01, MAX_FORCE);
        Self {
            law,
            gains,
            dt: servo.dt,
            max_force: servo.max_command,
            contour: servo.contour,
            forward: servo.forward,
            safe_stop: servo.safe_stop,
            anti_windup: servo.anti_windup,
            projection: true,
            reference_feedforward: true,
        }
    }
}

impl_cast!(ForceConfig {
    law: copy,
    gains: cast,
    dt: scalar,
    max_force: scalar,
    contour: cast,
    forward: cast,
    safe_stop: cast,
    anti_windup: scalar,
    projection: copy,
    reference_feedforward: copy,
});

impl<T: Real> ForceConfig<T> {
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

    /// Errors: non-positive period or limit, non-finite gains.
    pub fn validate(&self) -> Result<()> {
        self.servo().validate()?;
        ComputedTorque::new(self).validate()
    }
}

/// The computed-torque laws as a [`Law`]: gains and state.
#[derive(Clone, Copy, Debug)]
pub struct ComputedTorque<T: Real = f64> {
    /// The law.
    pub law: ForceLaw,
    /// Gains.
    pub gains: ForceGains<T>,
    /// FC+CCPM: project the accumulators normal to the path.
    pub projection: bool,
    /// Feed `l̇_d`, `l̈_d` forward ([`ForceConfig::reference_feedforward`]).
    pub reference_feedforward: bool,
    leg_contour_integral: Vector3<T>,
    contour_integral: Vector3<T>,
    precompensation: Vector3<T>,
}

impl<T: Real> ComputedTorque<T> {
    /// The law part of `config`, in its initial state.
    pub fn new(config: &ForceConfig<T>) -> Self {
        Self {
            law: config.law,
            gains: config.gains,
            projection: config.projection,
            reference_feedforward: config.reference_feedforward,
            leg_contour_integral: Vector3::zeros(),
            contour_integral: Vector3::zeros(),
            precompensation: Vector3::zeros(),
        }
    }
}

/// The force a force law ramps to after a fault.
pub(crate) fn stop_force<T: Real>(
    machine: &Machine<T>,
    pose: &Pose<T>,
    target: ForceStopTarget,
) -> Vector3<T> {
    let z = Vector3::zeros();
    match target {
        ForceStopTarget::Zero => z,
        ForceStopTarget::Gravity => joint_space_model(machine, pose, &z)
            .map(|m| m.g)
            .unwrap_or(z),
    }
}

/// The force-law stop: a ramp from the last command to the stop force.
pub(crate) fn ramp_stop<T: Real, K>(input: &StopInput<'_, K, T>) -> Vector3<T> {
    let target = stop_force(input.machine, &input.hold_pose, input.stop.force_target);
    let s = input.stop.fraction(input.since_fault);
    input.fault_command + (target - input.fault_command) * s
}

impl<T: Real> Law<T> for ComputedTorque<T> {
    fn name(&self) -> &'static str {
        self.law.name()
    }

    fn validate(&self) -> Result<()> {
        if !self.gains.is_valid() {
            return Err(Error::InvalidParameter { name: "gains" });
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
        self.leg_contour_integral = Vector3::zeros();
        self.contour_integral = Vector3::zeros();
        self.precompensation = Vector3::zeros();
    }

    fn initial_command(&self, machine: &Machine<T>, start: &Pose<T>) -> Vector3<T> {
        // Hold the machine against gravity until the first good cycle.
        stop_force(machine, start, ForceStopTarget::Gravity)
    }

    fn command<K: KinematicModel<T>>(
        &mut self,
        input: &LawInput<'_, K, T>,
        diag: &mut Diagnostics<T>,
    ) -> core::result::Result<LawCommand<T>, Fault> {
        let (machine, reference, dt) = (input.machine, input.reference, input.dt);
        let front = input.front;
        let est = front.estimate;
        let measured = &input.measurement.lengths;
        let err = front.error;
        let e_rl = front.leg_contour_error;
        let g = self.gains;
        // Reference in leg space (precompensated for FC+CCPM).
        let mut qf = reference.q;
        let mut qf_rate = reference.qd;
        if self.law == ForceLaw::FcCcpm {
            let on = self.projection;
            self.contour_integral =
                err.normal_part_if(on, &(self.contour_integral + err.contour * dt));
            let v = err.contour * g.precompensation_p + self.contour_integral * g.precompensation_i;
            self.precompensation = err.normal_part_if(on, &(self.precompensation + v * dt));
            qf += self.precompensation;
            qf_rate += v;
        }
        let lm = leg_motion(machine, &qf, &qf_rate, &reference.qdd);
        let ld = if self.law == ForceLaw::FcCcpm {
            lm.geometry.length
        } else {
            front.reference_lengths
        };
        diag.lengths_target = ld;
        let (ff_rate, ff_acceleration) = if self.reference_feedforward {
            (lm.length_rate, lm.length_acceleration)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let mut a_cmd =
            ff_acceleration + (ff_rate - est.length_rate) * g.kv + (ld - measured) * g.kp;
        if self.law != ForceLaw::Fc {
            self.leg_contour_integral += e_rl * dt;
            a_cmd += e_rl * g.contour_p + self.leg_contour_integral * g.contour_i;
        }
        let model =
            joint_space_model(machine, &est.pose, &est.pose_rate).map_err(|error| Fault {
                cause: FaultCause::Command,
                error,
            })?;
        Ok(LawCommand {
            command: model.a * a_cmd + model.b + model.g,
            saturated: false,
        })
    }

    fn unwind(&mut self, machine: &Machine<T>, pose: &Pose<T>, excess: &Vector3<T>, gain: T) {
        // f = A·a + …: a force excess is an acceleration excess A⁻¹·Δf, of
        // which the contour integral's part is taken back (A depends on q only).
        if self.law == ForceLaw::Fc || self.gains.contour_i == T::zero() {
            return;
        }
        let Ok(model) = joint_space_model(machine, pose, &Vector3::zeros()) else {
            return;
        };
        if let Some(inv) = model.a.try_inverse() {
            let da = inv * excess;
            if da.iter().all(|x| x.is_finite()) {
                self.leg_contour_integral -= da * (gain / self.gains.contour_i);
            }
        }
    }

    fn safe_stop<K: KinematicModel<T>>(&mut self, input: &StopInput<'_, K, T>) -> Vector3<T> {
        ramp_stop(input)
    }
}

/// A computed-torque controller: [`ComputedTorque`] in the [`Servo`] skeleton.
pub type ComputedTorqueController<K, T = f64> = Servo<ComputedTorque<T>, K, T>;

impl<T: Real, K: KinematicModel<T>> Servo<ComputedTorque<T>, K, T> {
    /// A controller in its initial state. Errors: invalid configuration.
    pub fn new(model: K, config: ForceConfig<T>) -> Result<Self> {
        Servo::from_parts(model, ComputedTorque::new(&config), config.servo())
    }
}
