//! The weighted damped least-squares solve of eq. 8 (DESIGN §4.3, §4.5):
//! `v = J^# rhs + (I − J^# J) ν` with `J^# = W⁻¹Jᵀ(J W⁻¹ Jᵀ + λ²I)⁻¹`.

use super::damping;
use crate::linalg::{
    add_at, at, cholesky, cholesky_solve, mul_abt_symmetric, mul_atv, mul_av, put,
};
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector};

/// One robot's weighted least-squares problem of eq. 8: `R` task rows (3 per arm),
/// `C` velocity inputs.
#[derive(Clone, Copy, Debug)]
pub struct Problem<T, const R: usize, const C: usize> {
    /// The robot's Jacobian J.
    pub j: SMatrix<T, R, C>,
    /// The task velocity (right-hand side), m/s.
    pub rhs: SVector<T, R>,
    /// Diagonal of W⁻¹.
    pub w_inv: SVector<T, C>,
    /// Null-space objective ν.
    pub nu: SVector<T, C>,
    /// `Some((ε, λ_max))`: variable damping.
    pub damping: Option<(T, T)>,
    /// Inputs held at a value (a clamp or a limit refused the solve's value): their
    /// columns are out of `j`, their effect is in `rhs`.
    pub fixed: [Option<T>; C],
}

impl<T: Real, const R: usize, const C: usize> Problem<T, R, C> {
    /// A problem with no input fixed.
    pub fn new(
        j: SMatrix<T, R, C>,
        rhs: SVector<T, R>,
        w_inv: SVector<T, C>,
        nu: SVector<T, C>,
        damping: Option<(T, T)>,
    ) -> Self {
        Problem {
            j,
            rhs,
            w_inv,
            nu,
            damping,
            fixed: [None; C],
        }
    }

    /// [`weighted_solve`] of this problem, the fixed inputs at their values.
    pub fn solve(&self) -> Option<(SVector<T, C>, bool)> {
        let (mut v, damped) =
            weighted_solve(&self.j, &self.w_inv, &self.rhs, &self.nu, self.damping)?;
        for (c, x) in self.fixed.iter().enumerate() {
            if let Some(x) = x {
                put(&mut v, c, 0, *x);
            }
        }
        Some((v, damped))
    }

    /// Holds input `c` at `x`: its column times `x` moves to the right-hand side, the
    /// column and its ν entry are zeroed, and later solves re-solve the other inputs
    /// for what the new value refuses.
    pub fn fix(&mut self, c: usize, x: T) {
        for r in 0..R {
            let jr = at(&self.j, r, c);
            if let Some(b) = self.rhs.get_mut(r) {
                *b -= jr * x;
            }
            put(&mut self.j, r, c, T::ZERO);
        }
        if let Some(n) = self.nu.get_mut(c) {
            *n = T::ZERO;
        }
        if let Some(f) = self.fixed.get_mut(c) {
            *f = Some(x);
        }
    }
}

/// The undamped least-squares solve `v = Jᵀ(J Jᵀ)⁻¹ rhs` (eq. 8 in paper mode:
/// W = I, ν = 0, no damping): [`weighted_solve`]'s result bit for bit, without its
/// unit weights and zero objective. `None` if `J Jᵀ` is singular.
pub fn least_squares<T: Real, const R: usize, const C: usize>(
    j: &SMatrix<T, R, C>,
    rhs: &SVector<T, R>,
) -> Option<SVector<T, C>> {
    let l = cholesky(&mul_abt_symmetric(j, j))?;
    Some(mul_atv(j, &cholesky_solve(&l, rhs)))
}

/// `v = J^# rhs + (I − J^# J) ν` with `J^# = W⁻¹Jᵀ(J W⁻¹ Jᵀ + λ²I)⁻¹`, evaluated as
/// `ν + J^# (rhs − J ν)` (one factorisation, one solve). `damping = Some((ε, λ_max))` enables variable damping ([`damping::lambda2`]).
/// Returns the velocity and whether damping engaged; `None` if the system is
/// singular (only possible without damping: with it, λ² is raised just above the
/// Cholesky pivot tolerance instead, so the robust mode never fails).
pub fn weighted_solve<T: Real, const R: usize, const C: usize>(
    j: &SMatrix<T, R, C>,
    w_inv: &SVector<T, C>,
    rhs: &SVector<T, R>,
    nu: &SVector<T, C>,
    damping: Option<(T, T)>,
) -> Option<(SVector<T, C>, bool)> {
    let jw = SMatrix::<T, R, C>::from_fn(|r, c| at(j, r, c) * at(w_inv, c, 0));
    let mut a: SMatrix<T, R, R> = mul_abt_symmetric(&jw, j);
    let mut damped = false;
    if let Some(lam2) = damping.and_then(|(eps, lmax)| damping::lambda2(&a, eps, lmax)) {
        damped = true;
        for r in 0..R {
            add_at(&mut a, r, r, lam2);
        }
    }
    let l = match cholesky(&a) {
        Some(l) => l,
        None if damping.is_some() => {
            // λ_max too small for the scalar's precision (f32 with damping_max ≲ 1e-3,
            // or damping_max = 0) at a singular J: raise λ² just above Cholesky's pivot
            // tolerance instead of failing (found by the property tests).
            let mut scale = T::ZERO;
            for r in 0..R {
                scale = scale.max_of(at(&a, r, r).abs());
            }
            let floor = T::of(1024.0) * T::EPSILON * scale.max_of(T::EPSILON);
            for r in 0..R {
                add_at(&mut a, r, r, floor);
            }
            damped = true;
            cholesky(&a)?
        }
        None => return None,
    };
    let v: SVector<T, C> = if nu.iter().any(|x| *x != T::ZERO) {
        // J^# rhs + (I − J^# J) ν = ν + J^# (rhs − J ν): one solve instead of two
        let jn: SVector<T, R> = mul_av(j, nu);
        nu + mul_atv(&jw, &cholesky_solve(&l, &(rhs - jn)))
    } else {
        mul_atv(&jw, &cholesky_solve(&l, rhs))
    };
    Some((v, damped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2x3, Vector2, Vector3};

    fn j() -> Matrix2x3<f64> {
        Matrix2x3::new(1.0, 0.5, -0.2, 0.0, 1.0, 0.3)
    }

    #[test]
    fn undamped_solve_realises_the_task_and_projects_nu() {
        let (w, rhs, nu) = (
            Vector3::new(0.2, 1.0, 0.5),
            Vector2::new(0.3, -0.1),
            Vector3::new(1.0, -2.0, 0.5),
        );
        let (v, damped) = weighted_solve(&j(), &w, &rhs, &nu, None).unwrap();
        assert!(!damped);
        // J v = rhs exactly: the null-space term adds nothing to the task.
        assert!((j() * v - rhs).norm() < 1e-14);
        // v − ν lies in the range of W⁻¹Jᵀ (the projection removed ν's task part):
        // the weighted-minimum-norm condition, checked via the 3×3 normal equations.
        let d = v - nu;
        let wjt = Matrix2x3::from_fn(|r, c| j()[(r, c)] * w[c]).transpose();
        let coef = (wjt.transpose() * wjt).try_inverse().unwrap() * wjt.transpose() * d;
        assert!((wjt * coef - d).norm() < 1e-13);
    }

    #[test]
    fn damping_trades_accuracy_for_a_smaller_step() {
        let (w, rhs, zero) = (
            Vector3::new(1.0, 1.0, 1.0),
            Vector2::new(0.3, -0.1),
            Vector3::zeros(),
        );
        // Scaled J: σ_min tiny, so damping (ε = 1, λ_max = 0.5) engages.
        let js = j() * 1e-3;
        let (v, damped) = weighted_solve(&js, &w, &rhs, &zero, Some((1.0, 0.5))).unwrap();
        assert!(damped);
        // Independent: v = Jᵀ(J Jᵀ + λ² I)⁻¹ rhs with λ² from the KDL formula.
        let a = js * js.transpose();
        let smin2 = a.symmetric_eigenvalues().min();
        let lam2 = (1.0 - smin2) * 0.25;
        let expect = js.transpose()
            * (a + nalgebra::Matrix2::identity() * lam2)
                .try_inverse()
                .unwrap()
            * rhs;
        assert!(
            (v - expect).norm() < 1e-12 * expect.norm().max(1.0),
            "{v} vs {expect}"
        );
    }

    /// The paper mode's solve is the weighted solve with unit weights, ν = 0 and no
    /// damping, bit for bit, and the minimum-norm solution of the task (independent:
    /// nalgebra's pseudo-inverse).
    #[test]
    fn least_squares_is_the_unweighted_solve() {
        let ones = Vector3::repeat(1.0);
        for (a, b) in [(0.3, -0.1), (-2.0, 7.5), (1e-9, 3e8), (0.0, -0.0)] {
            let rhs = Vector2::new(a, b);
            let v = least_squares(&j(), &rhs).unwrap();
            let (w, damped) = weighted_solve(&j(), &ones, &rhs, &Vector3::zeros(), None).unwrap();
            assert_eq!(v.map(f64::to_bits), w.map(f64::to_bits), "{rhs}");
            assert!(!damped);
            let pinv = j().pseudo_inverse(1e-15).unwrap() * rhs;
            assert!(
                (v - pinv).norm() <= 1e-14 * (1.0 + pinv.norm()),
                "{v} vs {pinv}"
            );
        }
    }

    #[test]
    fn singular_without_damping_is_none() {
        let js = Matrix2x3::new(1.0, 0.0, 0.0, 2.0, 0.0, 0.0);
        let w = Vector3::new(1.0, 1.0, 1.0);
        assert!(
            weighted_solve(&js, &w, &Vector2::new(1.0, 1.0), &Vector3::zeros(), None).is_none()
        );
        assert!(least_squares(&js, &Vector2::new(1.0, 1.0)).is_none());
        // λ_max = 0 at a singular J: λ² is raised just above the pivot tolerance, so
        // the result is the least-squares one, v₁ = (1·1 + 2·1)/5, flagged as damped (to
        // ~ε/λ² ≈ 1e-4: the part of the target outside J's range is divided by λ²)
        let (v, damped) = weighted_solve(
            &js,
            &w,
            &Vector2::new(1.0, 1.0),
            &Vector3::zeros(),
            Some((0.05, 0.0)),
        )
        .unwrap();
        assert!(damped);
        assert!(
            (v[0] - 0.6).abs() < 1e-3 && v[1] == 0.0 && v[2] == 0.0,
            "{v}"
        );
        // the floor scales with J W⁻¹ Jᵀ: a 1000× larger J still solves, v 1000× smaller
        let big = js * 1000.0;
        let rhs = Vector2::new(1.0, 1.0);
        let (v, damped) =
            weighted_solve(&big, &w, &rhs, &Vector3::zeros(), Some((0.05, 0.0))).unwrap();
        assert!(damped && (v[0] - 0.6e-3).abs() < 1e-6, "{v}");
    }
}
