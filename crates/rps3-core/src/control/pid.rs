//! Incremental discrete PID, thesis (4.2):
//!
//! `Uₙ = Uₙ₋₁ + k_p(eₙ − eₙ₋₁) + k_i eₙ T + (k_d/T)(eₙ − 2eₙ₋₁ + eₙ₋₂)`
//!
//! with what a machinist expects of a servo PID (names after LinuxCNC's `pid`
//! component): `max_error` clamps the error, `deadband` zeroes small errors,
//! `max_output` limits the output with anti-windup, `ff1` feeds the reference
//! velocity forward (added to the output, not accumulated), and `enable`/`reset`.
//!
//! Started from rest, (4.2) sums to the positional form
//! `Uₙ = k_p eₙ + k_i T Σe + (k_d/T)(eₙ − eₙ₋₁)`; the state keeps its integral
//! term `k_i T Σe` apart, so anti-windup acts on the integrator alone: at the
//! output limit the integral is backed off until the output sits on the limit
//! (and the caller's final clamp can take more back with [`IncrementalPid::unwind`]),
//! while the proportional and derivative terms stay what they are. Clamping
//! the stored output of the incremental form instead would also discard the
//! P and D increments, and the next cycle's derivative reversal would throw
//! the output to the other side.
//!
//! State is three numbers and two flags; the struct is `Copy`.
//!
//! The incremental PID: a constant error grows the output by `k_i·e·dt` a cycle once the proportional part is in:
//!
//! ```
//! use rps3_core::control::{IncrementalPid, PidGains};
//! let gains = PidGains::new(2.0, 10.0, 0.0);
//! let mut pid = IncrementalPid::new();
//! let dt = 1e-3;
//! let u1 = pid.step(&gains, 0.5, 0.0, dt);
//! let u2 = pid.step(&gains, 0.5, 0.0, dt);
//! assert!((u2 - u1 - 10.0 * 0.5 * dt).abs() < 1e-12);
//! ```

use crate::scalar::{impl_cast, Real};

/// PID gains and limits. Units: output per unit error (k_p), per unit error
/// and second (k_i), per unit error rate (k_d, s); `ff1` output per unit
/// reference velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains<T: Real = f64> {
    /// Proportional gain k_p.
    pub kp: T,
    /// Integral gain k_i (per second).
    pub ki: T,
    /// Derivative gain k_d (seconds).
    pub kd: T,
    /// Velocity feed-forward gain.
    pub ff1: T,
    /// Largest magnitude of the output (> 0; ∞ for none).
    pub max_output: T,
    /// Largest magnitude of the error used (> 0; ∞ for none).
    pub max_error: T,
    /// Errors within this count as zero, errors beyond it count that much
    /// less (≥ 0): LinuxCNC `pid`'s deadband, continuous at its edge, so
    /// that an error crossing it gives no step of `k_p·deadband`. Applied
    /// after the `max_error` clamp, as `pid` does.
    pub deadband: T,
}

impl PidGains {
    /// P, I, D gains without limits, deadband or feed-forward (in f64, as
    /// every setting is made; `cast` gives another scalar's).
    pub const fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Self {
            kp,
            ki,
            kd,
            ff1: 0.0,
            max_output: f64::INFINITY,
            max_error: f64::INFINITY,
            deadband: 0.0,
        }
    }
}

impl<T: Real> PidGains<T> {
    /// The same controller with its output expressed in a unit `s` times
    /// smaller: every output-side gain and the output limit times `s`, the
    /// error-side limits (`max_error`, `deadband`) unchanged. E.g. gains in a
    /// drive's command units per m, times `s` m per unit, act in m per m.
    pub fn with_output_scale(self, s: T) -> Self {
        let mut g = self.scaled(s);
        g.max_output *= s;
        g
    }

    /// The same gains with an output limit.
    pub const fn with_max_output(mut self, max_output: T) -> Self {
        self.max_output = max_output;
        self
    }

    /// All gains scaled by `k` (limits unchanged); used to convert the
    /// thesis's per-mm gains to per-m (an error-unit change; for an
    /// output-unit change see [`Self::with_output_scale`]).
    pub fn scaled(mut self, k: T) -> Self {
        self.kp *= k;
        self.ki *= k;
        self.kd *= k;
        self.ff1 *= k;
        self
    }

    /// Whether gains are finite and limits admissible.
    pub fn is_valid(&self) -> bool {
        [self.kp, self.ki, self.kd, self.ff1]
            .iter()
            .all(|x| x.is_finite())
            && self.max_output > T::zero()
            && self.max_error > T::zero()
            && self.deadband >= T::zero()
            && self.deadband.is_finite()
    }
}

impl_cast!(PidGains {
    kp: scalar,
    ki: scalar,
    kd: scalar,
    ff1: scalar,
    max_output: scalar,
    max_error: scalar,
    deadband: scalar,
});

/// State of one incremental PID.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IncrementalPid<T: Real = f64> {
    /// Last output `Uₙ₋₁` (without feed-forward), after the output limit.
    pub output: T,
    /// Integral term `k_i T Σe` (after anti-windup).
    pub integral: T,
    /// Previous error `eₙ₋₁`.
    pub e1: T,
    /// Whether the last output was limited.
    pub saturated: bool,
    /// Disabled controllers output zero and keep their state cleared.
    pub disabled: bool,
}

impl<T: Real> IncrementalPid<T> {
    /// A fresh, enabled controller.
    pub fn new() -> Self {
        Self {
            output: T::zero(),
            integral: T::zero(),
            e1: T::zero(),
            saturated: false,
            disabled: false,
        }
    }

    /// Clear the state (output, error history, saturation).
    pub fn reset(&mut self) {
        let disabled = self.disabled;
        *self = Self::new();
        self.disabled = disabled;
    }

    /// Enable or disable; disabling resets.
    pub fn enable(&mut self, on: bool) {
        if !on {
            self.reset();
        }
        self.disabled = !on;
    }

    /// One step with error `error`, reference velocity `velocity` (for `ff1`)
    /// and period `dt` (s, > 0). Non-finite inputs leave the state unchanged
    /// and return the previous output, so the result is always finite.
    pub fn step(&mut self, gains: &PidGains<T>, error: T, velocity: T, dt: T) -> T {
        if self.disabled {
            return T::zero();
        }
        if !(error.is_finite() && velocity.is_finite() && dt.is_finite() && dt > T::zero()) {
            return self.output;
        }
        let clamped = error.clamp(-gains.max_error, gains.max_error);
        let e = if clamped > gains.deadband {
            clamped - gains.deadband
        } else if clamped < -gains.deadband {
            clamped + gains.deadband
        } else {
            T::zero()
        };
        let proportional = gains.kp * e;
        let integral = self.integral + gains.ki * e * dt;
        let derivative = gains.kd / dt * (e - self.e1);
        let limit = gains.max_output;
        let u = proportional + integral + derivative;
        if u.abs() <= limit {
            self.integral = integral;
            self.output = u;
            self.saturated = false;
        } else if !u.is_nan() {
            // Anti-windup: back the integral off by what the limit cut.
            let clamped = u.clamp(-limit, limit);
            self.integral = integral;
            self.output = u;
            self.unwind(u - clamped);
            self.output = clamped;
            self.saturated = true;
        }
        self.e1 = e;
        let out = self.output + gains.ff1 * velocity;
        if out.abs() <= limit {
            out
        } else {
            self.saturated = true;
            out.clamp(-limit, limit)
        }
    }

    /// Back-calculation from a clamp: take up to `amount` (output units,
    /// the part of the output the clamp cut) out of the integral, and out of
    /// the last output. Only windup is removed: the integral is backed off
    /// towards zero and never past it, since what P and D alone put beyond
    /// the limit is not stored anywhere.
    pub fn unwind(&mut self, amount: T) {
        if !amount.is_finite() {
            return;
        }
        let cut = if amount > T::zero() && self.integral > T::zero() {
            amount.min(self.integral)
        } else if amount < T::zero() && self.integral < T::zero() {
            amount.max(self.integral)
        } else {
            T::zero()
        };
        self.integral -= cut;
        self.output -= cut;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sequence worked by hand from (4.2) with k_p = 2, k_i = 10, k_d = 0.1, T = 0.1.
    #[test]
    fn follows_the_hand_worked_incremental_form() {
        let g = PidGains::new(2.0, 10.0, 0.1);
        let mut pid = IncrementalPid::new();
        // e = 1: U = 0 + 2·1 + 10·1·0.1 + 1·(1) = 4
        assert!((pid.step(&g, 1.0, 0.0, 0.1) - 4.0).abs() < 1e-12);
        // e = 1: U = 4 + 0 + 1 + 1·(1 − 2) = 4
        assert!((pid.step(&g, 1.0, 0.0, 0.1) - 4.0).abs() < 1e-12);
        // e = 0.5: U = 4 + 2·(−0.5) + 0.5 + 1·(0.5 − 2 + 1) = 3
        assert!((pid.step(&g, 0.5, 0.0, 0.1) - 3.0).abs() < 1e-12);
        // e = 0: U = 3 − 1 + 0 + (0 − 1 + 1) = 2
        assert!((pid.step(&g, 0.0, 0.0, 0.1) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn saturates_and_holds_the_integrator() {
        let g = PidGains::new(1.0, 10.0, 0.0).with_max_output(5.0);
        let mut pid = IncrementalPid::new();
        for _ in 0..100 {
            assert!(pid.step(&g, 2.0, 0.0, 0.1) <= 5.0);
        }
        assert!(pid.saturated);
        assert_eq!(pid.output, 5.0);
        // Error reverses: the output leaves saturation at once (no wound-up integral).
        let u = pid.step(&g, -2.0, 0.0, 0.1);
        assert!(u < 5.0 - 3.9, "{u}");
    }

    #[test]
    fn deadband_clamp_feedforward_enable() {
        let mut g = PidGains::new(1.0, 0.0, 0.0);
        g.deadband = 0.1;
        g.max_error = 1.0;
        g.ff1 = 2.0;
        let mut pid = IncrementalPid::new();
        assert_eq!(pid.step(&g, 0.05, 0.0, 0.01), 0.0);
        assert_eq!(pid.step(&g, -0.1, 0.0, 0.01), 0.0);
        // Clamped to max_error, then the deadband taken off (LinuxCNC pid's order).
        assert_eq!(pid.step(&g, 7.0, 0.0, 0.01), 0.9);
        assert_eq!(pid.step(&g, 7.0, 0.5, 0.01), 1.9);
        assert_eq!(pid.step(&g, f64::NAN, 0.0, 0.01), 0.9);
        pid.enable(false);
        assert_eq!(pid.step(&g, 7.0, 0.0, 0.01), 0.0);
        pid.enable(true);
        assert!((pid.step(&g, -0.5, 0.0, 0.01) + 0.4).abs() < 1e-15);
        // Continuous at the edge: just past it, just past zero.
        pid.reset();
        assert!(pid.step(&g, 0.1 + 1e-9, 0.0, 0.01).abs() < 2e-9);
        assert!(g.is_valid());
        assert!(!PidGains::new(f64::NAN, 0.0, 0.0).is_valid());
    }
}
