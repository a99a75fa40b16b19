//! KDL-style variable damping of the robust mode (DESIGN §4.5): when the smallest
//! singular value σ_min of J W^-½ falls below the threshold ε, the solve adds
//! `λ² = (1 − (σ_min/ε)²) λ_max²` to the diagonal of J W⁻¹ Jᵀ.

use crate::linalg::{eigenvalues_above, min_eigenvalue};
use crate::scalar::Real;
use nalgebra::SMatrix;

/// λ² for `a = J W⁻¹ Jᵀ` (whose eigenvalues are the σ² of J W^-½, R ≤ C), threshold
/// `eps` = ε and `lambda_max` = λ_max; `None` when no damping is needed (σ_min ≥ ε,
/// or λ² would be 0).
pub fn lambda2<T: Real, const R: usize>(a: &SMatrix<T, R, R>, eps: T, lambda_max: T) -> Option<T> {
    let eps2 = eps * eps;
    // Only the comparison of σ_min² with ε² matters when it is certainly above ε²
    // (the usual case), which a cheap LDLᵀ test proves without the Jacobi iteration.
    let smin2 = if eigenvalues_above(a, eps2) {
        eps2
    } else {
        min_eigenvalue(a).max_of(T::ZERO)
    };
    if smin2 < eps2 {
        let lam2 = (T::ONE - smin2 / eps2) * lambda_max * lambda_max;
        if lam2 > T::ZERO {
            return Some(lam2);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kdl_formula() {
        // σ² = diag entries: σ_min = 0.03 < ε = 0.05 → λ² = (1 − 0.36) · 0.1².
        let a = SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(0.0009, 1.0, 2.0));
        let l = lambda2(&a, 0.05, 0.1).unwrap();
        assert!((l - 0.64 * 0.01).abs() < 1e-15, "{l}");
        // σ_min exactly 0: λ² = λ_max².
        let z = SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(0.0, 1.0, 2.0));
        assert!((lambda2(&z, 0.05, 0.1).unwrap() - 0.01).abs() < 1e-15);
        // σ_min ≥ ε, or λ_max = 0: no damping.
        let big = SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(0.003, 1.0, 2.0));
        assert_eq!(lambda2(&big, 0.05, 0.1), None);
        assert_eq!(lambda2(&a, 0.05, 0.0), None);
    }
}
