//! Matrix exponential by scaling and squaring with a diagonal Padé(6, 6)
//! approximant (Moler & Van Loan, "Nineteen dubious ways…", method 3), for
//! fixed-size matrices and without `std`.
//!
//! The matrix is scaled by 2⁻ˢ so that its ∞-norm is at most 1/2, where the
//! Padé(6,6) error is below 1e-16 relative, and the result squared s times.
//!
//! The matrix exponential of a rotation generator is the rotation:
//!
//! ```
//! use nalgebra::Matrix2;
//! use rps3_sim::actuator::expm;
//! let t = 0.3;
//! let e = expm(&Matrix2::new(0.0, -t, t, 0.0)).unwrap();
//! assert!((e - Matrix2::new(t.cos(), -t.sin(), t.sin(), t.cos())).norm() < 1e-14);
//! ```

use nalgebra::{Const, DimMin, SMatrix};

/// Padé(6,6) coefficients cₖ = (12−k)!·6! / (12!·k!·(6−k)!).
const PADE6: [f64; 7] = [
    1.0,
    0.5,
    5.0 / 44.0,
    1.0 / 66.0,
    1.0 / 792.0,
    1.0 / 15840.0,
    1.0 / 665280.0,
];

/// `e^A` for a square fixed-size matrix. Returns `None` if `A` has a
/// non-finite entry or the Padé denominator is singular (not for finite A
/// after scaling, but never assumed).
pub fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    let norm = (0..N)
        .map(|i| a.row(i).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 1100 {
        scale *= 0.5;
        squarings += 1;
    }
    let x = a * scale;
    let id = SMatrix::<f64, N, N>::identity();
    let mut power = id;
    let mut num = id;
    let mut den = id;
    for (k, c) in PADE6.iter().enumerate().skip(1) {
        power *= x;
        num += power * *c;
        den += power * if k % 2 == 0 { *c } else { -*c };
    }
    let mut result = den.lu().solve(&num)?;
    for _ in 0..squarings {
        result = result * result;
    }
    if result.iter().all(|x| x.is_finite()) {
        Some(result)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3};

    #[test]
    fn rotation_generator_exponentiates_to_rotation() {
        let th = 2.5_f64;
        let a = Matrix2::new(0.0, -th, th, 0.0);
        let e = expm(&a).unwrap();
        let r = Matrix2::new(th.cos(), -th.sin(), th.sin(), th.cos());
        assert!((e - r).amax() < 1e-14);
    }

    #[test]
    fn nilpotent_and_diagonal_cases_are_exact() {
        let n = Matrix3::new(0.0, 1.0, 2.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0);
        let e = expm(&n).unwrap();
        // I + N + N²/2
        let expected = Matrix3::identity() + n + n * n * 0.5;
        assert!((e - expected).amax() < 1e-14);
        let d = Matrix3::from_diagonal(&nalgebra::Vector3::new(-30.0, 0.1, 5.0));
        let e = expm(&d).unwrap();
        for (i, v) in [-30.0_f64, 0.1, 5.0].iter().enumerate() {
            assert!((e[(i, i)] - v.exp()).abs() < 1e-13 * v.exp());
        }
        assert!(expm(&Matrix2::new(f64::NAN, 0.0, 0.0, 0.0)).is_none());
    }
}
