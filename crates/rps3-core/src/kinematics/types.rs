//! What a value is: a [`Pose`] `(z, α, β)` and [`LegLengths`] `(l₁, l₂, l₃)`
//! are distinct types, so one cannot be passed where the other is expected
//! and `.x` never silently means z. nalgebra is inside: `as_vector()` gives
//! the `Vector3<T>` (`T` the scalar, f64 by default), and differences and
//! rates are plain `Vector3<T>`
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
//!
//! A pose minus a pose is a difference in pose space, and the accessors name the coordinates:
//!
//! ```
//! use rps3_core::kinematics::{LegLengths, Pose};
//! let (a, b): (Pose, Pose) = (Pose::new(0.28, 0.1, 0.0), Pose::new(0.27, 0.1, -0.05));
//! let d = a - b;                       // nalgebra::Vector3<f64>, z first
//! assert!((d.x - 0.01).abs() < 1e-15 && (d.z - 0.05).abs() < 1e-15);
//! assert_eq!((a.z(), a.alpha(), a.beta()), (0.28, 0.1, 0.0));
//! let l = LegLengths::new(0.28, 0.27, 0.29);
//! assert_eq!((l.amin(), l.amax()), (0.27, 0.29));
//! ```

use crate::scalar::Real;
use core::ops::{Add, AddAssign, Index, Sub, SubAssign};
use nalgebra::Vector3;

/// Pose `q = (z, α, β)`: platform height z in m, rotations α (about x) and
/// β (about y) in rad.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose<T: Real = f64>(Vector3<T>);

/// Leg lengths `(l₁, l₂, l₃)`, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegLengths<T: Real = f64>(Vector3<T>);

impl<T: Real> Pose<T> {
    /// The pose `(z, α, β)`.
    #[inline]
    pub const fn new(z: T, alpha: T, beta: T) -> Self {
        Self(Vector3::new(z, alpha, beta))
    }

    /// A pose from a pose-space vector `(z, α, β)`.
    #[inline]
    pub const fn from_vector(v: Vector3<T>) -> Self {
        Self(v)
    }

    /// Platform height z, m.
    #[inline]
    #[allow(clippy::misnamed_getters)] // z is stored first, in the vector's x
    pub fn z(&self) -> T {
        // z is the first component of q = (z, α, β): exactly the confusion
        // this type exists to hide.
        self.0.x
    }

    /// Rotation about x, α, rad.
    #[inline]
    pub fn alpha(&self) -> T {
        self.0.y
    }

    /// Rotation about y, β, rad.
    #[inline]
    pub fn beta(&self) -> T {
        self.0.z
    }
}

impl<T: Real> LegLengths<T> {
    /// Lengths of legs 1, 2, 3, m.
    #[inline]
    pub const fn new(l1: T, l2: T, l3: T) -> Self {
        Self(Vector3::new(l1, l2, l3))
    }

    /// Lengths from a leg-space vector.
    #[inline]
    pub const fn from_vector(v: Vector3<T>) -> Self {
        Self(v)
    }

    /// Length of leg `leg` (1, 2 or 3), m; `None` for another number.
    #[inline]
    pub fn leg(&self, leg: usize) -> Option<T> {
        match leg {
            1..=3 => self.0.get(leg - 1).copied(),
            _ => None,
        }
    }

    /// Each length mapped by `f`.
    #[inline]
    pub fn map(&self, f: impl FnMut(T) -> T) -> Self {
        Self(self.0.map(f))
    }
}

macro_rules! vector_newtype {
    ($t:ident) => {
        impl<T: Real> $t<T> {
            /// The same value in another scalar (rounded once).
            #[inline]
            pub fn cast<U: Real>(&self) -> $t<U> {
                $t(crate::scalar::cast_vector(&self.0))
            }

            /// The underlying vector.
            #[inline]
            pub const fn as_vector(&self) -> &Vector3<T> {
                &self.0
            }

            /// The underlying vector, by value.
            #[inline]
            pub const fn to_vector(self) -> Vector3<T> {
                self.0
            }

            /// The three components in order.
            #[inline]
            pub fn iter(&self) -> impl Iterator<Item = &T> {
                self.0.iter()
            }

            /// Whether every component is finite.
            #[inline]
            pub fn is_finite(&self) -> bool {
                self.0.iter().all(|x| x.is_finite())
            }

            /// Largest absolute component.
            #[inline]
            pub fn amax(&self) -> T {
                self.0.amax()
            }

            /// Smallest absolute component.
            #[inline]
            pub fn amin(&self) -> T {
                self.0.amin()
            }

            /// The components as an array.
            #[inline]
            pub fn as_array(&self) -> [T; 3] {
                [self.0.x, self.0.y, self.0.z]
            }
        }

        impl<T: Real> Index<usize> for $t<T> {
            type Output = T;
            #[inline]
            // Indexing panics past 2 by the trait's contract, as nalgebra's
            // does; the laws index only inside their three-leg loops.
            #[allow(clippy::indexing_slicing)]
            fn index(&self, i: usize) -> &T {
                &self.0[i]
            }
        }

        impl<'a, T: Real> IntoIterator for &'a $t<T> {
            type Item = &'a T;
            type IntoIter = core::slice::Iter<'a, T>;
            #[inline]
            fn into_iter(self) -> Self::IntoIter {
                self.0.as_slice().iter()
            }
        }

        impl<T: Real> From<$t<T>> for Vector3<T> {
            #[inline]
            fn from(v: $t<T>) -> Self {
                v.0
            }
        }

        impl<T: Real> Add<Vector3<T>> for $t<T> {
            type Output = $t<T>;
            #[inline]
            fn add(self, d: Vector3<T>) -> $t<T> {
                $t(self.0 + d)
            }
        }

        impl<T: Real> Add<&Vector3<T>> for &$t<T> {
            type Output = $t<T>;
            #[inline]
            fn add(self, d: &Vector3<T>) -> $t<T> {
                $t(self.0 + d)
            }
        }

        impl<T: Real> Sub<Vector3<T>> for $t<T> {
            type Output = $t<T>;
            #[inline]
            fn sub(self, d: Vector3<T>) -> $t<T> {
                $t(self.0 - d)
            }
        }

        impl<T: Real> AddAssign<Vector3<T>> for $t<T> {
            #[inline]
            fn add_assign(&mut self, d: Vector3<T>) {
                self.0 += d;
            }
        }

        impl<T: Real> SubAssign<Vector3<T>> for $t<T> {
            #[inline]
            fn sub_assign(&mut self, d: Vector3<T>) {
                self.0 -= d;
            }
        }

        /// The difference of two values: a vector, not a value of the type.
        impl<T: Real> Sub for $t<T> {
            type Output = Vector3<T>;
            #[inline]
            fn sub(self, o: $t<T>) -> Vector3<T> {
                self.0 - o.0
            }
        }

        impl<T: Real> Sub<&$t<T>> for &$t<T> {
            type Output = Vector3<T>;
            #[inline]
            fn sub(self, o: &$t<T>) -> Vector3<T> {
                self.0 - o.0
            }
        }

        impl<T: Real> Sub<$t<T>> for &$t<T> {
            type Output = Vector3<T>;
            #[inline]
            fn sub(self, o: $t<T>) -> Vector3<T> {
                self.0 - o.0
            }
        }

        impl<T: Real> Sub<&$t<T>> for $t<T> {
            type Output = Vector3<T>;
            #[inline]
            fn sub(self, o: &$t<T>) -> Vector3<T> {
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
