//! Workspace of the thesis model (§2.6, Fig. 2.22): for a tilt (α, β), the
//! platform heights z that keep every leg in its stroke and z in the TOW.
//!
//! For fixed (α, β), `lᵢ(z)² = (z + c_{i,z})² + ρᵢ²` with `cᵢ = qᵢ − bᵢ` and
//! `ρᵢ` its horizontal length, so each stroke limit gives z in closed form
//! (platform above the base, `z + c_{i,z} > 0`). The answer is exact, not a
//! grid search.
//!
//! The reachable z range narrows as the platform tilts:
//!
//! ```
//! use rps3_core::kinematics::z_range;
//! use rps3_core::Machine;
//! let m = Machine::thesis();
//! let level = z_range(&m, 0.0, 0.0).unwrap();
//! let tilted = z_range(&m, 0.2, 0.0).unwrap();
//! assert!(level.min < level.max && tilted.max - tilted.min < level.max - level.min);
//! assert!(z_range(&m, 1.5, 0.0).is_none()); // beyond the tilt range
//! ```

use super::inverse::rotation;
use crate::machine::Machine;
use crate::scalar::Real;

/// A closed interval of reachable platform heights, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZRange<T: Real = f64> {
    /// Lowest reachable z, m.
    pub min: T,
    /// Highest reachable z, m.
    pub max: T,
}

/// The z range reachable at tilt `(alpha, beta)` under the stroke and TOW
/// limits (bounds included), or `None` if no z is (tilt outside the TOW,
/// non-finite input, or the legs cannot reach).
pub fn z_range<T: Real>(machine: &Machine<T>, alpha: T, beta: T) -> Option<ZRange<T>> {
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
    for ((a, b), &offset) in machine
        .platform_joint
        .iter()
        .zip(&machine.base_joint)
        .zip(&machine.leg_offset)
    {
        // The stroke bounds the reading: the length less the leg's offset.
        let (lmin, lmax) = (lim.stroke.min + offset, lim.stroke.max + offset);
        let c = r * a - b;
        let rho2 = c.x * c.x + c.y * c.y;
        if lmax * lmax < rho2 {
            return None;
        }
        // Above the base: z + c_z ≥ 0; the shortest leg there is ρ.
        let z_low = if lmin * lmin > rho2 {
            (lmin * lmin - rho2).sqrt() - c.z
        } else {
            -c.z
        };
        let z_high = (lmax * lmax - rho2).sqrt() - c.z;
        lo = lo.max(z_low);
        hi = hi.min(z_high);
    }
    if lo <= hi {
        Some(ZRange { min: lo, max: hi })
    } else {
        None
    }
}
