//! Helpers shared by the integration tests.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may panic
#![allow(dead_code)]

use nalgebra::Vector3;
use rand::{rngs::StdRng, Rng, SeedableRng};
use rps3_core::{
    kinematics::{inverse_kinematics, Pose},
    Machine,
};

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A uniformly random pose that passes the checked inverse kinematics.
pub fn random_feasible_pose(m: &Machine, rng: &mut StdRng) -> Pose {
    loop {
        let q = Pose::new(
            rng.random_range(m.limits.z.min..m.limits.z.max),
            rng.random_range(m.limits.alpha.min..m.limits.alpha.max),
            rng.random_range(m.limits.beta.min..m.limits.beta.max),
        );
        if inverse_kinematics(m, &q).is_ok() {
            return q;
        }
    }
}

pub fn random_vec(rng: &mut StdRng, scale: [f64; 3]) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(-scale[0]..scale[0]),
        rng.random_range(-scale[1]..scale[1]),
        rng.random_range(-scale[2]..scale[2]),
    )
}
