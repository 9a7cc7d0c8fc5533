//! What a value is: a [`Pose`] `(z, α, β)` and [`LegLengths`] `(l₁, l₂, l₃)`
//! are distinct types, so one cannot be passed where the other is expected
//! and `.x` never silently means z. nalgebra is inside: `as_vector()` gives
//! the `Vector3<f64>`, and differences and rates are plain `Vector3<f64>`
//! (a pose minus a pose is a pose-space difference, not a pose).
//!
//! Indexing follows the documented order (pose: 0 = z, 1 = α, 2 = β; legs:
//! 0 = leg 1) for loops; prefer the named accessors elsewhere.
//!
//! Lengths where a pose is expected do not compile:
//!
//! ```compile_fail
//! use rps3_core::{Machine, kinematics::{leg_lengths, LegLengths}};
//! let l = LegLengths::new(0.28, 0.28, 0.28);
//! let _ = leg_lengths(&Machine::thesis(), &l);
//! ```
//!
//! and neither does a bare vector:
//!
//! ```compile_fail
//! use rps3_core::{Machine, kinematics::leg_lengths};
//! let _ = leg_lengths(&Machine::thesis(), &nalgebra::Vector3::new(0.27, 0.0, 0.0));
//! ```

use core::ops::{Add, AddAssign, Index, Sub, SubAssign};
use nalgebra::Vector3;

/// Pose `q = (z, α, β)`: platform height z in m, rotations α (about x) and
/// β (about y) in rad.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose(Vector3<f64>);

/// Leg lengths `(l₁, l₂, l₃)`, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegLengths(Vector3<f64>);

impl Pose {
    /// The pose `(z, α, β)`.
    #[inline]
    pub const fn new(z: f64, alpha: f64, beta: f64) -> Self {
        Self(Vector3::new(z, alpha, beta))
    }

    /// A pose from a pose-space vector `(z, α, β)`.
    #[inline]
    pub const fn from_vector(v: Vector3<f64>) -> Self {
        Self(v)
    }

    /// Platform height z, m.
    #[inline]
    pub fn z(&self) -> f64 {
        // z is the first component of q = (z, α, β): exactly the confusion
        // this type exists to hide.
        self.0[0]
    }

    /// Rotation about x, α, rad.
    #[inline]
    pub fn alpha(&self) -> f64 {
        self.0[1]
    }

    /// Rotation about y, β, rad.
    #[inline]
    pub fn beta(&self) -> f64 {
        self.0[2]
    }
}

impl LegLengths {
    /// Lengths of legs 1, 2, 3, m.
    #[inline]
    pub const fn new(l1: f64, l2: f64, l3: f64) -> Self {
        Self(Vector3::new(l1, l2, l3))
    }

    /// Lengths from a leg-space vector.
    #[inline]
    pub const fn from_vector(v: Vector3<f64>) -> Self {
        Self(v)
    }

    /// Length of leg `leg` (1, 2 or 3), m; `None` for another number.
    #[inline]
    pub fn leg(&self, leg: usize) -> Option<f64> {
        match leg {
            1..=3 => Some(self.0[leg - 1]),
            _ => None,
        }
    }

    /// Each length mapped by `f`.
    #[inline]
    pub fn map(&self, f: impl FnMut(f64) -> f64) -> Self {
        Self(self.0.map(f))
    }
}

macro_rules! vector_newtype {
    ($t:ident) => {
        impl $t {
            /// The underlying vector.
            #[inline]
            pub const fn as_vector(&self) -> &Vector3<f64> {
                &self.0
            }

            /// The underlying vector, by value.
            #[inline]
            pub const fn to_vector(self) -> Vector3<f64> {
                self.0
            }

            /// The three components in order.
            #[inline]
            pub fn iter(&self) -> impl Iterator<Item = &f64> {
                self.0.iter()
            }

            /// Whether every component is finite.
            #[inline]
            pub fn is_finite(&self) -> bool {
                self.0.iter().all(|x| x.is_finite())
            }

            /// Largest absolute component.
            #[inline]
            pub fn amax(&self) -> f64 {
                self.0.amax()
            }

            /// The components as an array.
            #[inline]
            pub fn as_array(&self) -> [f64; 3] {
                [self.0.x, self.0.y, self.0.z]
            }
        }

        impl Index<usize> for $t {
            type Output = f64;
            #[inline]
            fn index(&self, i: usize) -> &f64 {
                &self.0[i]
            }
        }

        impl<'a> IntoIterator for &'a $t {
            type Item = &'a f64;
            type IntoIter = core::slice::Iter<'a, f64>;
            #[inline]
            fn into_iter(self) -> Self::IntoIter {
                self.0.as_slice().iter()
            }
        }

        impl From<$t> for Vector3<f64> {
            #[inline]
            fn from(v: $t) -> Self {
                v.0
            }
        }

        impl Add<Vector3<f64>> for $t {
            type Output = $t;
            #[inline]
            fn add(self, d: Vector3<f64>) -> $t {
                $t(self.0 + d)
            }
        }

        impl Add<&Vector3<f64>> for &$t {
            type Output = $t;
            #[inline]
            fn add(self, d: &Vector3<f64>) -> $t {
                $t(self.0 + d)
            }
        }

        impl Sub<Vector3<f64>> for $t {
            type Output = $t;
            #[inline]
            fn sub(self, d: Vector3<f64>) -> $t {
                $t(self.0 - d)
            }
        }

        impl AddAssign<Vector3<f64>> for $t {
            #[inline]
            fn add_assign(&mut self, d: Vector3<f64>) {
                self.0 += d;
            }
        }

        impl SubAssign<Vector3<f64>> for $t {
            #[inline]
            fn sub_assign(&mut self, d: Vector3<f64>) {
                self.0 -= d;
            }
        }

        /// The difference of two values: a vector, not a value of the type.
        impl Sub for $t {
            type Output = Vector3<f64>;
            #[inline]
            fn sub(self, o: $t) -> Vector3<f64> {
                self.0 - o.0
            }
        }

        impl Sub<&$t> for &$t {
            type Output = Vector3<f64>;
            #[inline]
            fn sub(self, o: &$t) -> Vector3<f64> {
                self.0 - o.0
            }
        }

        impl Sub<$t> for &$t {
            type Output = Vector3<f64>;
            #[inline]
            fn sub(self, o: $t) -> Vector3<f64> {
                self.0 - o.0
            }
        }

        impl Sub<&$t> for $t {
            type Output = Vector3<f64>;
            #[inline]
            fn sub(self, o: &$t) -> Vector3<f64> {
                self.0 - o.0
            }
        }
    };
}

vector_newtype!(Pose);
vector_newtype!(LegLengths);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_accessors_and_differences() {
        let q = Pose::new(0.27, 0.1, -0.2);
        assert_eq!((q.z(), q.alpha(), q.beta()), (0.27, 0.1, -0.2));
        let d: Vector3<f64> = q - Pose::new(0.26, 0.0, 0.0);
        assert!((d - Vector3::new(0.01, 0.1, -0.2)).amax() < 1e-15);
        let l = LegLengths::new(0.25, 0.26, 0.27);
        assert_eq!(l.leg(3), Some(0.27));
        assert_eq!(l.leg(0), None);
        assert_eq!(
            l + Vector3::new(0.01, 0.0, 0.0),
            LegLengths::new(0.26, 0.26, 0.27)
        );
    }
}
