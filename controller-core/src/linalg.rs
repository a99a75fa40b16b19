//! Small fixed-size linear algebra without panics: element access through `get`,
//! Cholesky solve of an SPD system and the smallest eigenvalue of a symmetric matrix
//! by cyclic Jacobi rotations. nalgebra's LU is not used (its asserts link panic code).

use crate::scalar::Real;
use nalgebra::{SMatrix, SVector};

/// Element `(i, j)` of `m`, or 0 outside (never happens for in-range loops).
#[inline(always)]
pub fn at<T: Real, const R: usize, const C: usize>(m: &SMatrix<T, R, C>, i: usize, j: usize) -> T {
    m.get((i, j)).copied().unwrap_or(T::ZERO)
}

/// Sets element `(i, j)` of `m` (ignored outside).
#[inline(always)]
pub fn put<T: Real, const R: usize, const C: usize>(
    m: &mut SMatrix<T, R, C>,
    i: usize,
    j: usize,
    v: T,
) {
    if let Some(x) = m.get_mut((i, j)) {
        *x = v;
    }
}

/// Relative pivot tolerance of [`cholesky`], in units of machine epsilon.
const PIVOT_TOLERANCE: f64 = 64.0;

/// Adds `dv` to element `(i, j)` of `m` (ignored outside).
#[inline(always)]
pub fn add_at<T: Real, const R: usize, const C: usize>(
    m: &mut SMatrix<T, R, C>,
    i: usize,
    j: usize,
    dv: T,
) {
    if let Some(x) = m.get_mut((i, j)) {
        *x += dv;
    }
}

/// Lower Cholesky factor of a symmetric positive-definite matrix; `None` if a
/// pivot is not above `64 ε · max(diag)` (the matrix is singular or indefinite to
/// working precision).
pub fn cholesky<T: Real, const N: usize>(a: &SMatrix<T, N, N>) -> Option<SMatrix<T, N, N>> {
    // Started as a copy (inline loads and stores; a zero fill is a memset call on an
    // MCU): the lower triangle is overwritten below, the upper one zeroed.
    let mut l = *a;
    let mut scale = T::ZERO;
    for j in 0..N {
        scale = scale.max_of(at(a, j, j).abs());
    }
    let tiny = T::of(PIVOT_TOLERANCE) * T::EPSILON * scale;
    for j in 0..N {
        let mut d = at(a, j, j);
        for k in 0..j {
            let ljk = at(&l, j, k);
            d -= ljk * ljk;
        }
        // No finiteness test: d ≤ a(j, j), and an infinite diagonal makes `tiny` +∞.
        if !(d > tiny) {
            return None;
        }
        let ljj = Real::sqrt(d);
        put(&mut l, j, j, ljj);
        for i in (j + 1)..N {
            let mut s = at(a, i, j);
            for k in 0..j {
                s -= at(&l, i, k) * at(&l, j, k);
            }
            put(&mut l, i, j, s / ljj);
            put(&mut l, j, i, T::ZERO);
        }
    }
    Some(l)
}

/// Solves `L Lᵀ x = b` given the Cholesky factor `L`.
pub fn cholesky_solve<T: Real, const N: usize>(
    l: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
) -> SVector<T, N> {
    let mut y = *b;
    for i in 0..N {
        let mut s = y.get(i).copied().unwrap_or(T::ZERO);
        for k in 0..i {
            s -= at(l, i, k) * y.get(k).copied().unwrap_or(T::ZERO);
        }
        if let Some(yi) = y.get_mut(i) {
            *yi = s / at(l, i, i);
        }
    }
    for i in (0..N).rev() {
        let mut s = y.get(i).copied().unwrap_or(T::ZERO);
        for k in (i + 1)..N {
            s -= at(l, k, i) * y.get(k).copied().unwrap_or(T::ZERO);
        }
        if let Some(yi) = y.get_mut(i) {
            *yi = s / at(l, i, i);
        }
    }
    y
}

/// `a bᵀ` for a product that is symmetric in exact arithmetic (`a = J W`, `b = J`
/// with W diagonal): the lower triangle and the diagonal summed in column order from
/// the first product, as nalgebra's `a * b.transpose()` does (same bits there), and
/// the upper triangle their mirror, so the result is exactly symmetric and costs
/// R (R + 1) / 2 dot products instead of R². Inlined: its callers' solves are
/// measured cheaper with it in line (firmware, both modes).
#[inline(always)]
pub fn mul_abt_symmetric<T: Real, const R: usize, const C: usize>(
    a: &SMatrix<T, R, C>,
    b: &SMatrix<T, R, C>,
) -> SMatrix<T, R, R> {
    // Every entry is written below; the zeros only give the storage a value.
    let mut m = SMatrix::<T, R, R>::repeat(T::ZERO);
    for j in 0..R {
        for i in j..R {
            let mut s = at(a, i, 0) * at(b, j, 0);
            for k in 1..C {
                s = at(a, i, k) * at(b, j, k) + s;
            }
            put(&mut m, i, j, s);
            put(&mut m, j, i, s);
        }
    }
    m
}

/// `aᵀ y`, summed in row order from the first product, as nalgebra's
/// `a.transpose() * y` does (same bits).
pub fn mul_atv<T: Real, const R: usize, const C: usize>(
    a: &SMatrix<T, R, C>,
    y: &SVector<T, R>,
) -> SVector<T, C> {
    SVector::<T, C>::from_fn(|i, _| {
        let mut s = at(a, 0, i) * at(y, 0, 0);
        for k in 1..R {
            s = at(a, k, i) * at(y, k, 0) + s;
        }
        s
    })
}

/// `a x`, summed in column order from the first product, as nalgebra's `a * x`
/// does (same bits).
pub fn mul_av<T: Real, const R: usize, const C: usize>(
    a: &SMatrix<T, R, C>,
    x: &SVector<T, C>,
) -> SVector<T, R> {
    SVector::<T, R>::from_fn(|i, _| {
        let mut s = at(a, i, 0) * at(x, 0, 0);
        for k in 1..C {
            s = at(a, i, k) * at(x, k, 0) + s;
        }
        s
    })
}

/// True when the symmetric matrix `a` is certainly positive definite with smallest
/// eigenvalue above `s`: the LDLᵀ factorisation of `a − (s + margin) I` has only
/// positive pivots, with `margin = s/1024 + 1024 ε trace(a)`, larger than the
/// rounding error of both this test and [`min_eigenvalue`]. So when it returns
/// true, [`min_eigenvalue`]`(a) ≥ s` as well, and a caller that only compares the
/// eigenvalue with `s` can skip the Jacobi iteration (~20 square roots for 3×3).
pub fn eigenvalues_above<T: Real, const N: usize>(a: &SMatrix<T, N, N>, s: T) -> bool {
    let mut trace = T::ZERO;
    for i in 0..N {
        trace += at(a, i, i).abs();
    }
    let shift = s + s / T::of(1024.0) + T::of(1024.0) * T::EPSILON * trace;
    // LDLᵀ: l(i, j) for i > j, d(j) on the diagonal, each written before it is read
    // (the copy of `a` only gives the storage a value without a memset call).
    let mut l = *a;
    let mut largest = T::ZERO;
    for j in 0..N {
        let mut d = at(a, j, j) - shift;
        for k in 0..j {
            let ljk = at(&l, j, k);
            d -= ljk * ljk * at(&l, k, k);
        }
        if !(d > T::ZERO) {
            return false;
        }
        largest = largest.max_of(d);
        put(&mut l, j, j, d);
        for i in (j + 1)..N {
            let mut x = at(a, i, j);
            for k in 0..j {
                x -= at(&l, i, k) * at(&l, j, k) * at(&l, k, k);
            }
            put(&mut l, i, j, x / d);
        }
    }
    // Every pivot positive, and none +∞: one finiteness test for all pivots. Tested
    // with each pivot, LLVM fuses it with `d > 0` into an integer class test, which
    // costs an FPU target ~19 instructions a pivot.
    Real::is_finite(largest)
}

/// Number of cyclic Jacobi sweeps (quadratic convergence: ample for N ≤ 6).
const JACOBI_SWEEPS: usize = 8;

/// Smallest eigenvalue of a symmetric matrix by cyclic Jacobi rotations
/// (at most `JACOBI_SWEEPS` sweeps, stopping once the off-diagonal sum is at most
/// `ε_mach` times the diagonal's: by Weyl's inequality the diagonal is then within
/// that of the eigenvalues, the rounding error of the matrix's own entries). Each
/// rotation (`rotate`) zeroes its pair exactly and updates only the entries it
/// changes (DESIGN §9.4).
pub fn min_eigenvalue<T: Real, const N: usize>(a: &SMatrix<T, N, N>) -> T {
    let mut m = *a;
    for _ in 0..JACOBI_SWEEPS {
        let mut off = T::ZERO;
        let mut diag = T::ZERO;
        for p in 0..N {
            diag += at(&m, p, p).abs();
            for q in (p + 1)..N {
                off += at(&m, p, q).abs();
            }
        }
        if !(off > T::EPSILON * diag) {
            break;
        }
        if N == 3 {
            // one arm's 3 × 3 system: the sweep with constant indices, unrolled
            rotate(&mut m, 0, 1);
            rotate(&mut m, 0, 2);
            rotate(&mut m, 1, 2);
        } else {
            for p in 0..N {
                for q in (p + 1)..N {
                    rotate(&mut m, p, q);
                }
            }
        }
    }
    let mut lo = at(&m, 0, 0);
    for i in 1..N {
        lo = lo.min_of(at(&m, i, i));
    }
    lo
}

/// The Jacobi rotation of symmetric `m` that zeroes its entry `(p, q)`, `p < q`:
/// `t = tan φ` the smaller root of `t² + 2θt − 1 = 0`, θ = (m_qq − m_pp) / 2m_pq;
/// m_pp −= t m_pq, m_qq += t m_pq, and for every other row r
/// `m_rp −= s (m_rq + τ m_rp)`, `m_rq += s (m_rp − τ m_rq)` with `τ = s / (1 + c)`
/// (both triangles written).
#[inline(always)]
fn rotate<T: Real, const N: usize>(m: &mut SMatrix<T, N, N>, p: usize, q: usize) {
    let apq = at(m, p, q);
    if apq == T::ZERO {
        return;
    }
    let theta = (at(m, q, q) - at(m, p, p)) / (T::TWO * apq);
    let t = if theta.abs() > T::of(1e15) {
        T::HALF / theta
    } else {
        let sgn = if theta < T::ZERO { -T::ONE } else { T::ONE };
        sgn / (theta.abs() + Real::sqrt(theta * theta + T::ONE))
    };
    let c = T::ONE / Real::sqrt(t * t + T::ONE);
    let s = t * c;
    let tau = s / (T::ONE + c);
    add_at(m, p, p, -(t * apq));
    add_at(m, q, q, t * apq);
    put(m, p, q, T::ZERO);
    put(m, q, p, T::ZERO);
    for r in 0..N {
        if r == p || r == q {
            continue;
        }
        let g = at(m, r, p);
        let h = at(m, r, q);
        let rp = g - s * (h + g * tau);
        let rq = h + s * (g - h * tau);
        put(m, r, p, rp);
        put(m, p, r, rp);
        put(m, r, q, rq);
        put(m, q, r, rq);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, Matrix6, Vector3};

    #[test]
    fn cholesky_solves_spd() {
        let a = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let b = Vector3::new(1.0, -2.0, 0.5);
        let l = cholesky(&a).expect("spd");
        let x = cholesky_solve(&l, &b);
        assert!((a * x - b).norm() < 1e-12);
        let singular = Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(cholesky(&singular).is_none());
        // non-finite entries are refused (an infinite diagonal through the tolerance)
        for (i, j, x) in [
            (1, 1, f64::INFINITY),
            (2, 0, f64::INFINITY),
            (2, 2, f64::NAN),
            (1, 0, f64::NAN),
        ] {
            let mut m = a;
            m[(i, j)] = x;
            m[(j, i)] = x;
            assert!(cholesky(&m).is_none(), "{m}");
        }
    }

    #[test]
    fn jacobi_min_eigenvalue_matches_characteristic() {
        // Eigenvalues of a rotated diag(0.01, 2, 5, 1, 3, 7).
        let d = Matrix6::from_diagonal(&nalgebra::Vector6::new(0.01, 2.0, 5.0, 1.0, 3.0, 7.0));
        let mut q = Matrix6::<f64>::identity();
        for (i, j, ang) in [(0, 1, 0.3), (2, 4, 1.1), (1, 5, -0.7), (3, 0, 0.4)] {
            let mut g = Matrix6::<f64>::identity();
            g[(i, i)] = f64::cos(ang);
            g[(j, j)] = f64::cos(ang);
            g[(i, j)] = -f64::sin(ang);
            g[(j, i)] = f64::sin(ang);
            q *= g;
        }
        let a = q * d * q.transpose();
        assert!((min_eigenvalue(&a) - 0.01).abs() < 1e-12);
        let a3 = Matrix3::new(2.0, -1.0, 0.0, -1.0, 2.0, -1.0, 0.0, -1.0, 2.0);
        let want = 2.0 - f64::sqrt(2.0);
        assert!((min_eigenvalue(&a3) - want).abs() < 1e-12);
    }

    /// A rotated diagonal matrix with eigenvalues `d` (Givens rotations `rot`).
    fn rotated<const N: usize>(d: [f64; N], rot: &[(usize, usize, f64)]) -> SMatrix<f64, N, N> {
        let mut q = SMatrix::<f64, N, N>::identity();
        for &(i, j, ang) in rot {
            let mut g = SMatrix::<f64, N, N>::identity();
            g[(i, i)] = f64::cos(ang);
            g[(j, j)] = f64::cos(ang);
            g[(i, j)] = -f64::sin(ang);
            g[(j, i)] = f64::sin(ang);
            q *= g;
        }
        q * SMatrix::<f64, N, N>::from_diagonal(&SVector::<f64, N>::from(d)) * q.transpose()
    }

    #[test]
    fn products_match_nalgebra_bit_for_bit() {
        let a = SMatrix::<f64, 3, 5>::from_fn(|i, j| f64::sin(1.0 + i as f64 * 5.0 + j as f64));
        let b = SMatrix::<f64, 3, 5>::from_fn(|i, j| f64::cos(0.3 * i as f64 - j as f64));
        let y = SVector::<f64, 3>::new(0.7, -1.3, 2.1);
        let x = SVector::<f64, 5>::new(0.1, 0.2, -0.3, 0.4, -0.5);
        let (sym, full) = (mul_abt_symmetric(&a, &b), a * b.transpose());
        for i in 0..3 {
            for j in 0..3 {
                let want = if i >= j { full[(i, j)] } else { full[(j, i)] };
                assert_eq!(sym[(i, j)].to_bits(), want.to_bits(), "({i}, {j})");
            }
        }
        assert_eq!(mul_atv(&a, &y), a.transpose() * y);
        assert_eq!(mul_av(&a, &x), a * x);
    }

    #[test]
    fn element_access_outside_is_ignored() {
        let mut m = Matrix3::<f64>::identity();
        assert_eq!(at(&m, 3, 0), 0.0);
        put(&mut m, 0, 3, 5.0);
        add_at(&mut m, 3, 3, 5.0);
        assert_eq!(m, Matrix3::identity());
        put(&mut m, 1, 2, 5.0);
        add_at(&mut m, 1, 2, 0.5);
        assert_eq!(m[(1, 2)], 5.5);
    }

    #[test]
    fn cholesky_factor_is_lower_and_reproduces_the_matrix() {
        let a = rotated(
            [0.3, 1.0, 4.0, 2.0],
            &[(0, 1, 0.4), (2, 3, -0.9), (1, 3, 0.2)],
        );
        let l = cholesky(&a).unwrap();
        for i in 0..4 {
            assert!(l[(i, i)] > 0.0);
            for j in (i + 1)..4 {
                assert_eq!(l[(i, j)], 0.0, "upper entry ({i}, {j})");
            }
        }
        assert!((l * l.transpose() - a).norm() < 1e-14);
        let b = SVector::<f64, 4>::new(1.0, -2.0, 0.5, 3.0);
        let x = cholesky_solve(&l, &b);
        let want = a.try_inverse().unwrap() * b;
        assert!((x - want).norm() < 1e-13 * want.norm(), "{x} vs {want}");
    }

    #[test]
    fn cholesky_of_a_diagonal_is_its_square_root_to_the_bit() {
        let d = nalgebra::Vector4::new(2.0, 3.0, 7.0, 13.0);
        let l = cholesky(&SMatrix::<f64, 4, 4>::from_diagonal(&d)).unwrap();
        for i in 0..4 {
            assert_eq!(l[(i, i)], d[i].sqrt(), "pivot {i}");
        }
    }

    #[test]
    fn cholesky_pivot_tolerance_is_64_eps_of_the_largest_diagonal() {
        let tol = 64.0 * f64::EPSILON * 4.0;
        let with = |p: f64| Matrix3::from_diagonal(&Vector3::new(4.0, 1.0, p));
        assert!(cholesky(&with(1.01 * tol)).is_some());
        assert!(cholesky(&with(0.99 * tol)).is_none());
        assert!(cholesky(&with(-1.0)).is_none(), "indefinite");
        assert!(cholesky(&with(f64::NAN)).is_none());
        assert!(cholesky(&with(f64::INFINITY)).is_none());
        // the pivot after elimination counts, not the diagonal entry
        let a = Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0 + 1e-3, 0.0, 0.0, 0.0, 1.0);
        let l = cholesky(&a).unwrap();
        assert!((l[(1, 1)] - f64::sqrt(1e-3)).abs() < 1e-12);
    }

    #[test]
    fn eigenvalues_above_agrees_with_the_eigenvalues() {
        let rot = [(0, 1, 0.3), (1, 2, 1.1), (0, 2, -0.5)];
        for lo in [1e-4, 0.01, 0.5] {
            let a = rotated([lo, 2.0, 5.0], &rot);
            assert!(eigenvalues_above(&a, 0.99 * lo), "λ_min = {lo}");
            assert!(
                !eigenvalues_above(&a, lo),
                "λ_min = {lo} is not above itself"
            );
            assert!(!eigenvalues_above(&a, 1.01 * lo));
            // and min_eigenvalue agrees to the precision the margin assumes
            let m = min_eigenvalue(&a);
            assert!((m - lo).abs() < 64.0 * f64::EPSILON * 7.0, "{m} vs {lo}");
        }
        // the margin includes 1024 ε trace(a): a positive λ_min below it is not "above 0"
        let tiny = rotated([1e-13, 1.0, 2.0], &rot);
        assert!(!eigenvalues_above(&tiny, 0.0));
        assert!(eigenvalues_above(&rotated([1e-11, 1.0, 2.0], &rot), 0.0));
        let indefinite = rotated([-0.1, 2.0, 5.0], &rot);
        assert!(!eigenvalues_above(&indefinite, 0.0));
        assert!(!eigenvalues_above(&Matrix3::from_element(f64::NAN), 0.0));
        // a pivot of +∞ (here from s = −∞) is refused like a NaN one
        assert!(!eigenvalues_above(
            &Matrix3::<f64>::identity(),
            f64::NEG_INFINITY
        ));
        assert!(eigenvalues_above(&Matrix3::<f64>::identity(), -1e300));
        // an off-diagonal entry decides (positive diagonal, negative eigenvalue)
        let a = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(!eigenvalues_above(&a, 0.0));
        let b = Matrix3::new(2.0, 1.0, 0.5, 1.0, 2.0, 1.0, 0.5, 1.0, 2.0);
        let bmin = b.symmetric_eigenvalues().min();
        assert!(eigenvalues_above(&b, 0.99 * bmin) && !eigenvalues_above(&b, 1.001 * bmin));
    }

    /// One rotation is the orthogonal similarity Gᵀ M G that zeroes its pair
    /// (independent: the rotation matrix built from the same angle and multiplied
    /// out by nalgebra), and leaves the matrix exactly symmetric.
    #[test]
    fn a_rotation_is_the_similarity_that_zeroes_its_pair() {
        let m0 = rotated(
            [0.3, 2.0, 5.0, 1.5],
            &[(0, 2, 0.4), (1, 3, -0.9), (0, 3, 1.3)],
        );
        for (p, q) in [(0, 1), (0, 3), (2, 3)] {
            let mut m = m0;
            rotate(&mut m, p, q);
            assert_eq!(m[(p, q)], 0.0);
            assert_eq!(m, m.transpose(), "exactly symmetric");
            let theta = (m0[(q, q)] - m0[(p, p)]) / (2.0 * m0[(p, q)]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
            let mut g = SMatrix::<f64, 4, 4>::identity();
            g[(p, p)] = c;
            g[(q, q)] = c;
            g[(p, q)] = s;
            g[(q, p)] = -s;
            let want = g.transpose() * m0 * g;
            assert!((m - want).abs().max() < 1e-15 * 8.0, "{m} vs {want}");
        }
        // a zero pair is left as it is
        let mut d = SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(1.0, 2.0, 3.0));
        rotate(&mut d, 0, 2);
        assert_eq!(
            d,
            SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(1.0, 2.0, 3.0))
        );
    }

    /// In f32, the controller's scalar on an MCU: the smallest eigenvalue of
    /// near-singular 3 × 3 and 6 × 6 systems `J Jᵀ` within a few ε_f32 of their trace
    /// (independent: nalgebra's eigenvalues of the same f32 entries in f64).
    #[test]
    fn min_eigenvalue_in_f32_is_within_rounding_of_the_trace() {
        fn check<const N: usize>(seed: f64, eig: fn(&SMatrix<f64, N, N>) -> f64) {
            for k in 0..40 {
                let x = seed + k as f64;
                let mut j = SMatrix::<f64, N, 8>::from_fn(|r, c| {
                    f64::sin(x + 0.7 * ((r + 1) * (c + 1)) as f64) * 0.4
                });
                // the first row nearly the second: σ_min ≪ σ_max
                for c in 0..8 {
                    j[(0, c)] = j[(1, c)] * (1.0 + 0.03 * f64::cos(x))
                        + 0.01 * f64::sin(1.3 * x + 0.7 * c as f64 + 0.5);
                }
                let a32: SMatrix<f32, N, N> = (j * j.transpose()).map(|v| v as f32);
                let a64 = a32.map(f64::from);
                let got = f64::from(min_eigenvalue(&a32));
                let want = eig(&a64);
                let tol = 4.0 * f64::from(f32::EPSILON) * a64.trace();
                assert!(
                    (got - want).abs() <= tol,
                    "N = {N}, {got} vs {want} (tol {tol})"
                );
            }
        }
        check::<3>(0.0, |a| a.symmetric_eigenvalues().min());
        check::<6>(100.0, |a| a.symmetric_eigenvalues().min());
    }

    /// Scaling a matrix by a power of two scales every step of the iteration exactly,
    /// its stopping test included (relative to the diagonal): the eigenvalue scales
    /// bit for bit.
    #[test]
    fn min_eigenvalue_scales_exactly_with_the_matrix() {
        let rot = [(0, 3, 0.7), (1, 4, -1.2), (2, 5, 0.1), (0, 5, 0.9)];
        let a = rotated([0.25, 9.0, 4.0, 1.0, 16.0, 0.3], &rot);
        let a3 = rotated([1e-3, 2.0, 5.0], &[(0, 1, 0.3), (1, 2, 1.1), (0, 2, -0.5)]);
        for k in [-300, -60, 60, 300] {
            let f = 2f64.powi(k);
            assert_eq!(min_eigenvalue(&(a * f)), min_eigenvalue(&a) * f, "2^{k}");
            assert_eq!(min_eigenvalue(&(a3 * f)), min_eigenvalue(&a3) * f, "2^{k}");
        }
    }

    #[test]
    fn min_eigenvalue_precision() {
        // small eigenvalues next to large ones, clusters, and a nearly diagonal matrix
        // (the θ > 1e15 branch of the rotation)
        let cases: [[f64; 6]; 3] = [
            [1e-8, 3.0, 3.0 + 1e-9, 7.0, 0.5, 2.0],
            [2.0, 2.0, 2.0, 2.0, 2.0, 1.999_999],
            [0.25, 9.0, 4.0, 1.0, 16.0, 0.3],
        ];
        let rot = [
            (0, 3, 0.7),
            (1, 4, -1.2),
            (2, 5, 0.1),
            (0, 5, 0.9),
            (3, 4, 2.0),
        ];
        for d in cases {
            let a = rotated(d, &rot);
            let want = d.iter().copied().fold(f64::INFINITY, f64::min);
            let got = min_eigenvalue(&a);
            let exact = a.symmetric_eigenvalues().min();
            assert!((got - want).abs() < 1e-14 * 16.0, "{got} vs {want}");
            assert!(
                (got - exact).abs() < 1e-14 * 16.0,
                "{got} vs nalgebra {exact}"
            );
        }
        let near_diag = Matrix3::new(1.0, 1e-16, 0.0, 1e-16, 3.0, 2e-16, 0.0, 2e-16, 0.5);
        assert!((min_eigenvalue(&near_diag) - 0.5).abs() < 1e-15);
        let m = Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.5);
        assert!(
            (min_eigenvalue(&m) - 1.0).abs() < 1e-15,
            "{}",
            min_eigenvalue(&m)
        );
    }

    #[test]
    fn a_pivot_exactly_at_the_tolerance_is_refused() {
        // cholesky: the tolerance 64 ε × the largest diagonal entry (1 here) is exclusive
        let tol = 64.0 * f64::EPSILON;
        let at_tol = Matrix2::new(1.0, 0.0, 0.0, tol);
        assert!(cholesky(&at_tol).is_none());
        assert!(cholesky(&Matrix2::new(1.0, 0.0, 0.0, 2.0 * tol)).is_some());
        // eigenvalues_above: with s = 1024 and trace 2⁴², the shift s + s/1024 +
        // 1024 ε trace is 1026 exactly, so an eigenvalue 1026 leaves a zero pivot
        let (big, lo) = (2f64.powi(42) - 1026.0, 1026.0);
        let a = Matrix2::new(big, 0.0, 0.0, lo);
        assert!(!eigenvalues_above(&a, 1024.0));
        assert!(eigenvalues_above(
            &Matrix2::new(big, 0.0, 0.0, lo + 1e-9),
            1024.0
        ));
    }
}
