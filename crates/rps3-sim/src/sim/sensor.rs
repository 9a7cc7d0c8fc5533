//! The leg-length sensor: the optical scale (thesis §4.1, RENISHAW, 1 µm
//! resolution) as quantization, plus optional Gaussian noise from a seeded
//! generator so runs are repeatable.
//!
//! A 1 µm scale reads whole micrometres:
//!
//! ```
//! use rps3_core::kinematics::LegLengths;
//! use rps3_sim::sim::Sensor;
//! let mut scale = Sensor::new(Some(1e-6), 0.0, 1);
//! let r = scale.measure(&LegLengths::new(0.2800004, 0.2800006, 0.28));
//! for x in r.iter() {
//!     assert!((x * 1e6 - (x * 1e6).round()).abs() < 1e-6);
//! }
//! assert_eq!(Sensor::ideal().measure(&LegLengths::new(0.2800004, 0.28, 0.28)).to_vector().x, 0.2800004);
//! ```

use rps3_core::kinematics::LegLengths;

/// SplitMix64 (Steele, Lea & Flood 2014): tiny, fast, good enough for noise,
/// `no_std`, and the same sequence on every platform for a seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator from a seed.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn next_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal by Box-Muller.
    pub fn next_gaussian(&mut self) -> f64 {
        let u1 = self.next_unit();
        let u2 = self.next_unit();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2)
    }
}

/// Sensor settings and noise state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor {
    /// Scale resolution, m (None: ideal). The thesis's scale: 1e-6 m.
    pub resolution: Option<f64>,
    /// Standard deviation of additive Gaussian noise, m.
    pub noise_std: f64,
    rng: SplitMix64,
}

impl Sensor {
    /// A sensor with the given resolution, noise and seed.
    pub const fn new(resolution: Option<f64>, noise_std: f64, seed: u64) -> Self {
        Self {
            resolution,
            noise_std,
            rng: SplitMix64::new(seed),
        }
    }

    /// An ideal sensor.
    pub const fn ideal() -> Self {
        Self::new(None, 0.0, 0)
    }

    /// Errors: a non-positive or non-finite resolution, negative or
    /// non-finite noise.
    pub fn validate(&self) -> rps3_core::Result<()> {
        if let Some(r) = self.resolution {
            if !(r.is_finite() && r > 0.0) {
                return Err(rps3_core::Error::InvalidParameter {
                    name: "quantization",
                });
            }
        }
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return Err(rps3_core::Error::InvalidParameter { name: "noise_std" });
        }
        Ok(())
    }

    /// Measure true lengths.
    pub fn measure(&mut self, lengths: &LegLengths) -> LegLengths {
        let mut m = *lengths;
        if self.noise_std > 0.0 {
            let n = nalgebra::Vector3::from_fn(|_, _| self.noise_std * self.rng.next_gaussian());
            m += n;
        }
        if let Some(r) = self.resolution {
            if r > 0.0 {
                m = m.map(|x| libm::round(x / r) * r);
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantizes_to_the_resolution_and_noise_is_seeded() {
        let mut s = Sensor::new(Some(1e-6), 0.0, 0);
        let m = s.measure(&LegLengths::new(0.2800004, 0.2800006, 0.29));
        assert!((m[0] - 0.280000).abs() < 1e-12 && (m[1] - 0.280001).abs() < 1e-12);
        let mut a = Sensor::new(None, 1e-5, 42);
        let mut b = Sensor::new(None, 1e-5, 42);
        let x = LegLengths::new(0.28, 0.28, 0.28);
        assert_eq!(a.measure(&x), b.measure(&x));
        // Sample standard deviation near the setting.
        let mut g = SplitMix64::new(1);
        let n = 20000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let v = g.next_gaussian();
            s1 += v;
            s2 += v * v;
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05);
    }
}
