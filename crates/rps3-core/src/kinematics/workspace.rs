//! Workspace of the thesis model (§2.6, Fig. 2.22): for a tilt (α, β), the
//! platform heights z that keep every leg in its stroke and z in the TOW.
//!
//! For fixed (α, β), `lᵢ(z)² = (z + c_{i,z})² + ρᵢ²` with `cᵢ = qᵢ − bᵢ` and
//! `ρᵢ` its horizontal length, so each stroke limit gives z in closed form
//! (platform above the base, `z + c_{i,z} > 0`). The answer is exact, not a
//! grid search.

use super::inverse::rotation;
use crate::machine::Machine;

/// A closed interval of reachable platform heights, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZRange {
    /// Lowest reachable z, m.
    pub min: f64,
    /// Highest reachable z, m.
    pub max: f64,
}

/// The z range reachable at tilt `(alpha, beta)` under the stroke and TOW
/// limits (bounds included), or `None` if no z is (tilt outside the TOW,
/// non-finite input, or the legs cannot reach).
pub fn z_range(machine: &Machine, alpha: f64, beta: f64) -> Option<ZRange> {
    let lim = &machine.limits;
    if !alpha.is_finite() || !beta.is_finite() {
        return None;
    }
    if !lim.alpha.contains_closed(alpha) || !lim.beta.contains_closed(beta) {
        return None;
    }
    let r = rotation(alpha, beta);
    let mut lo = lim.z.min;
    let mut hi = lim.z.max;
    let (lmin, lmax) = (lim.stroke.min, lim.stroke.max);
    for i in 0..3 {
        let c = r * machine.platform_joint[i] - machine.base_joint[i];
        let rho2 = c.x * c.x + c.y * c.y;
        if lmax * lmax < rho2 {
            return None;
        }
        // Above the base: z + c_z ≥ 0; the shortest leg there is ρ.
        let z_low = if lmin * lmin > rho2 {
            libm::sqrt(lmin * lmin - rho2) - c.z
        } else {
            -c.z
        };
        let z_high = libm::sqrt(lmax * lmax - rho2) - c.z;
        lo = lo.max(z_low);
        hi = hi.min(z_high);
    }
    if lo <= hi {
        Some(ZRange { min: lo, max: hi })
    } else {
        None
    }
}
