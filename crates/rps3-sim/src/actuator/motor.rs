//! Motor and ball-screw actuator model, thesis (3.27)–(3.43).
//!
//! Armature (3.27)–(3.29): `L_a di/dt + R_a i + K_m θ̇ = e_a`, `T = K_t i`.
//! Rotor and screw (3.34), (3.38)–(3.40): `J θ̈ + C θ̇ = T − (K_R/η) P` with
//! the axial screw force `P = K_n (K_R θ − x) + c_n (K_R θ̇ − ẋ)` on the upper
//! link (`x`: leg displacement). `K_R = L/2π` is the screw lead per radian:
//! the thesis's 0.637 is in mm/rad (a 4 mm lead), 6.37e-4 m/rad here.
//! `c_n` is a small feed damping, not in the thesis, that keeps the stiff
//! screw mode from ringing forever in simulation.
//!
//! The drive is in torque mode: a force command `f` becomes the current
//! demand `i* = K_R f/(η K_t)` (the static inverse of (3.38)) and the voltage
//! `e_a = R_a i* + K_m θ̇` (back-EMF feed-forward), limited to `±max_voltage`.
//! The armature and rotor dynamics and the screw compliance then stand
//! between the command and the force the leg feels.
//!
//! The holding state balances a static axial force: no current or rate changes there.
//!
//! ```
//! use rps3_sim::actuator::MotorScrewParams;
//! let p = MotorScrewParams::default();
//! let hold = p.holding(50.0);
//! let voltage = p.resistance * hold.current; // no back-EMF at rest
//! let d = p.derivative(&hold, voltage, 50.0);
//! assert!(d.current.abs() < 1e-9 && d.rate.abs() < 1e-9);
//! ```

use nalgebra::Vector3;

/// Motor, screw and drive constants (SI). Defaults: K_R = 0.637 mm/rad and
/// η = 0.9 from the thesis; the rest are typical of the Panasonic MINAS
/// 50 W class servo the thesis names (rated torque 0.16 N·m, rotor inertia
/// ≈ 2.5e-6 kg·m² with coupling and screw), not values the thesis prints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorScrewParams {
    /// Armature resistance R_a, Ω.
    pub resistance: f64,
    /// Armature inductance L_a, H.
    pub inductance: f64,
    /// Torque constant K_t, N·m/A.
    pub torque_constant: f64,
    /// Back-EMF constant K_m, V·s/rad.
    pub back_emf_constant: f64,
    /// Rotor plus screw inertia J, kg·m².
    pub rotor_inertia: f64,
    /// Rotor viscous friction C, N·m·s/rad.
    pub rotor_friction: f64,
    /// Screw lead per radian K_R, m/rad (thesis: 0.637 mm/rad).
    pub lead: f64,
    /// Screw efficiency η (thesis: 0.9).
    pub efficiency: f64,
    /// Feed stiffness K_n between screw and upper link, N/m.
    pub stiffness: f64,
    /// Feed damping c_n, N·s/m.
    pub damping: f64,
    /// Drive voltage limit, V.
    pub max_voltage: f64,
}

impl MotorScrewParams {
    /// The documented defaults.
    pub const fn thesis() -> Self {
        Self {
            resistance: 4.0,
            inductance: 4e-3,
            torque_constant: 0.14,
            back_emf_constant: 0.14,
            rotor_inertia: 2.5e-6,
            rotor_friction: 1e-5,
            lead: 0.637e-3,
            efficiency: 0.9,
            stiffness: 2e6,
            damping: 2e3,
            max_voltage: 48.0,
        }
    }

    /// Whether every constant is finite and positive (friction and damping ≥ 0).
    pub fn is_valid(&self) -> bool {
        let positive = [
            self.resistance,
            self.inductance,
            self.torque_constant,
            self.back_emf_constant,
            self.rotor_inertia,
            self.lead,
            self.efficiency,
            self.stiffness,
            self.max_voltage,
        ];
        positive.iter().all(|x| x.is_finite() && *x > 0.0)
            && self.rotor_friction >= 0.0
            && self.damping >= 0.0
            && self.efficiency <= 1.0
    }

    /// Axial screw force for motor angle/rate and leg displacement/rate, N.
    pub fn screw_force(&self, motor: &MotorState, x: f64, xd: f64) -> f64 {
        self.stiffness * (self.lead * motor.angle - x)
            + self.damping * (self.lead * motor.rate - xd)
    }

    /// Armature voltage the torque-mode drive applies for force command `f`.
    pub fn drive_voltage(&self, f: f64, motor: &MotorState) -> f64 {
        let current = self.lead * f / (self.efficiency * self.torque_constant);
        (self.resistance * current + self.back_emf_constant * motor.rate)
            .clamp(-self.max_voltage, self.max_voltage)
    }

    /// Time derivative of the motor state under voltage `voltage` and screw force `p`.
    pub fn derivative(&self, motor: &MotorState, voltage: f64, p: f64) -> MotorState {
        let di = (voltage - self.resistance * motor.current - self.back_emf_constant * motor.rate)
            / self.inductance;
        let torque = self.torque_constant * motor.current;
        let dw = (torque - self.rotor_friction * motor.rate - self.lead / self.efficiency * p)
            / self.rotor_inertia;
        MotorState {
            current: di,
            angle: motor.rate,
            rate: dw,
        }
    }

    /// The motor state that holds a static axial force `p` at zero displacement.
    pub fn holding(&self, p: f64) -> MotorState {
        MotorState {
            current: self.lead * p / (self.efficiency * self.torque_constant),
            angle: p / (self.stiffness * self.lead),
            rate: 0.0,
        }
    }
}

impl Default for MotorScrewParams {
    fn default() -> Self {
        Self::thesis()
    }
}

/// Electrical and mechanical state of one motor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorState {
    /// Armature current i, A.
    pub current: f64,
    /// Motor angle θ from the start, rad.
    pub angle: f64,
    /// Motor rate θ̇, rad/s.
    pub rate: f64,
}

impl MotorState {
    /// `self + k·d`, for the integrator.
    pub fn add_scaled(&self, d: &MotorState, k: f64) -> Self {
        Self {
            current: self.current + k * d.current,
            angle: self.angle + k * d.angle,
            rate: self.rate + k * d.rate,
        }
    }

    /// Whether all fields are finite.
    pub fn is_finite(&self) -> bool {
        self.current.is_finite() && self.angle.is_finite() && self.rate.is_finite()
    }

    /// As a vector (current, angle, rate).
    pub fn as_vector(&self) -> Vector3<f64> {
        Vector3::new(self.current, self.angle, self.rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Static check of (3.38): a held force needs current K_R P/(η K_t), and the
    /// derivative at the holding state is zero.
    #[test]
    fn holding_state_is_an_equilibrium() {
        let p = MotorScrewParams::thesis();
        let m = p.holding(30.0);
        assert!((p.screw_force(&m, 0.0, 0.0) - 30.0).abs() < 1e-9);
        let v = p.drive_voltage(30.0, &m);
        let d = p.derivative(&m, v, 30.0);
        assert!(d.current.abs() < 1e-9 && d.rate.abs() < 1e-6 && d.angle == 0.0);
        assert!(p.is_valid());
        assert!((p.lead - 0.637e-3).abs() < 1e-15 && p.efficiency == 0.9);
    }
}
