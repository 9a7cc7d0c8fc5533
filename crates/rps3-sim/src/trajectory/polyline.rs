//! The distance from a point to a recorded polyline (a run's desired tool
//! path, a measured series): a nearest-segment search with a bounding box
//! per block of segments. A metric over recorded data, so it lives here and
//! not in the firmware core, whose [`path_distance`](super::path_distance)
//! searches an analytic trajectory allocation-free.
//!
//! The distance from a point to a polyline's segments:
//!
//! ```
//! use nalgebra::Vector3;
//! use rps3_sim::trajectory::PolylineIndex;
//! let path = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(1.0, 1.0, 0.0)];
//! let index = PolylineIndex::new(&path);
//! assert!((index.distance(&Vector3::new(0.5, 0.2, 0.0), 0, 2) - 0.2).abs() < 1e-12);
//! assert!((index.distance(&Vector3::new(1.3, 0.5, 0.0), 0, 2) - 0.3).abs() < 1e-12);
//! ```

use nalgebra::Vector3;
use std::vec::Vec;

/// Squared distance from `p` to the segment `a`–`b`.
fn segment_distance_squared(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let den = ab.norm_squared();
    let s = if den > 0.0 {
        ((p - a).dot(&ab) / den).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm_squared()
}

/// Segments per bounding box of a [`PolylineIndex`].
const BLOCK: usize = 64;

/// A polyline with a bounding box per `BLOCK` (64) segments, for nearest-point
/// queries that skip every block farther than the best segment found so far.
/// For a series sampled on the path's own time base (a run's tool tip
/// against its desired tool path) the best segment is found near the
/// sample's index, so a query costs about `window / 64` box tests plus a few
/// blocks, where scanning every segment cost O(N) per sample.
#[derive(Clone, Debug)]
pub struct PolylineIndex<'a> {
    path: &'a [Vector3<f64>],
    boxes: Vec<(Vector3<f64>, Vector3<f64>)>,
}

impl<'a> PolylineIndex<'a> {
    /// Index `path` (at least one point).
    pub fn new(path: &'a [Vector3<f64>]) -> Self {
        let segments = path.len().saturating_sub(1);
        let boxes = (0..segments.div_ceil(BLOCK))
            .map(|b| {
                let pts = &path[b * BLOCK..=((b + 1) * BLOCK).min(segments)];
                let lo = pts.iter().fold(pts[0], |m, p| m.inf(p));
                let hi = pts.iter().fold(pts[0], |m, p| m.sup(p));
                (lo, hi)
            })
            .collect();
        Self { path, boxes }
    }

    /// Distance from `point` to the polyline over segments `from..to`
    /// (segment `j` joins points `j` and `j + 1`; clamped to the path); the
    /// distance to the single point of a one-point path; infinite for an
    /// empty range. Exact: a block is skipped only when its box is farther
    /// than a segment already found.
    pub fn distance(&self, point: &Vector3<f64>, from: usize, to: usize) -> f64 {
        let path = self.path;
        if path.len() == 1 {
            return (point - path[0]).norm();
        }
        let to = to.min(path.len() - 1);
        if from >= to {
            return f64::INFINITY;
        }
        let mut best = f64::INFINITY;
        let scan = |lo: usize, hi: usize, best: &mut f64| {
            for j in lo.max(from)..hi.min(to) {
                *best = best.min(segment_distance_squared(point, &path[j], &path[j + 1]));
            }
        };
        // Seed with the block in the middle of the range (the sample's own time).
        let mid = (from + to) / 2 / BLOCK;
        scan(mid * BLOCK, (mid + 1) * BLOCK, &mut best);
        for b in from / BLOCK..to.div_ceil(BLOCK) {
            if b == mid {
                continue;
            }
            let (lo, hi) = &self.boxes[b];
            let gap = (lo - point).sup(&(point - hi)).sup(&Vector3::zeros());
            if gap.norm_squared() < best {
                scan(b * BLOCK, (b + 1) * BLOCK, &mut best);
            }
        }
        libm::sqrt(best)
    }
}
