//! f32-native elementary functions for the `f32` implementation of [`Real`](crate::Real).
//!
//! `libm`'s `sinf`/`cosf`/`tanf`/`atanf` evaluate in `f64` internally, which a
//! single-precision FPU (Cortex-M4F) does in software at ~1,100 instructions a call.
//! These versions use only `f32` additions, multiplications, divisions, square roots
//! (all four correctly rounded by IEEE 754), comparisons and integer/bit conversions,
//! written as plain Rust with no fused multiply-add, so every IEEE-754 target (x86_64,
//! Cortex-M4F/M3/M0, RISC-V) computes the same bits.
//!
//! Polynomials are the Cephes single-precision minimax sets (S. L. Moshier), with
//! Cody–Waite range reduction. Maximum errors against `f64` `libm` of the `f32`
//! input, measured by `controller-core/tests/fastmath.rs` (1 ulp = one unit in the
//! last place of the exact result; "abs" = absolute error):
//!
//! | function | domain measured | measured max error | bound asserted |
//! |---|---|---|---|
//! | [`sin`], [`cos`], [`sin_cos`] | \|x\| ≤ 8192, \|result\| ≥ 2⁻⁶ | 1.49 ulp | 2 ulp |
//! | [`sin`], [`cos`], [`sin_cos`] | \|x\| ≤ 8192 (absolute) | 7.8e-8 | 1e-7 |
//! | [`tan`] | \|x\| ≤ 1.57 | 2.37 ulp | 3 ulp |
//! | [`tan`] | \|x\| ≤ 8192, 2⁻⁶ ≤ \|tan\| ≤ 64 | 2.56 ulp | 3 ulp |
//! | [`atan`] | all f32 | 1.89 ulp (1.4e-7 abs) | 2 ulp |
//! | [`atan2`] | \|y\|, \|x\| ≤ 1e6 | 3.09 ulp (2.7e-7 abs) | 3.5 ulp, 3e-7 |
//! | [`tanh`] | all f32 | 1.32 ulp (7.9e-8 abs) | 3 ulp |
//! | [`sqrt`] | all f32 ≥ 0, subnormals included | 0.50 ulp (correctly rounded) | 0.5 ulp |
//! | [`hypot`] | \|x\|, \|y\| ≤ 1e30 | 1.17 ulp | 2 ulp |
//! | [`floor`] | all f32 | exact (bit-equal to `libm::floorf`) | exact |
//!
//! The table in `docs/BENCHMARKS.md` holds the measured figures. Beyond |x| = 8192
//! the trigonometric reduction loses accuracy gradually (results stay in [−1, 1] and
//! deterministic); the controller's angles are wrapped or small.

// The coefficients are written with the digits they were published with; each
// literal denotes the f32 nearest to it, as a shorter spelling would.
#![allow(clippy::excessive_precision)]

use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// π/2 split in three parts for Cody–Waite reduction (`k·P1` exact for |k| < 2¹⁶).
const P1: f32 = 1.570_312_5;
const P2: f32 = 4.837_513e-4;
const P3: f32 = 7.549_79e-8;

/// Below this magnitude the reduction's `k` is 0 (`|x · 2/π| + 0.5 < 1` with room for
/// rounding), so `r = x` exactly: the common case of a joint angle or an angle
/// difference takes no reduction arithmetic.
const NO_REDUCTION: f32 = 0.78;
const _: () = assert!(NO_REDUCTION < FRAC_PI_4);

/// Reduces `x` to `r ∈ [−π/4, π/4]` and the quadrant `k mod 4`; `None` for ±∞ and
/// NaN (tested only past the short cut).
#[inline(always)]
fn reduce(x: f32) -> Option<(f32, i32)> {
    if abs(x) < NO_REDUCTION {
        return Some((x, 0)); // k = 0: ((x − 0·P1) − 0·P2) − 0·P3 is x, bit for bit
    }
    if !x.is_finite() {
        return None;
    }
    Some(cody_waite(x))
}

/// The Cody–Waite reduction proper of [`reduce`].
#[inline(always)]
fn cody_waite(x: f32) -> (f32, i32) {
    let h = if x < 0.0 { -0.5 } else { 0.5 };
    let k = (x * core::f32::consts::FRAC_2_PI + h) as i32;
    let kf = k as f32;
    let r = ((x - kf * P1) - kf * P2) - kf * P3;
    (r, k & 3)
}

/// sin on [−π/4, π/4].
#[inline(always)]
fn sin_poly(r: f32) -> f32 {
    let z = r * r;
    ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r
}

/// cos on [−π/4, π/4].
#[inline(always)]
fn cos_poly(r: f32) -> f32 {
    let z = r * r;
    ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0
}

/// Sine and cosine of `x` (rad) from one range reduction.
pub fn sin_cos(x: f32) -> (f32, f32) {
    let Some((r, q)) = reduce(x) else {
        return (f32::NAN, f32::NAN);
    };
    let s = sin_poly(r);
    let c = cos_poly(r);
    match q {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Sine of `x` (rad).
pub fn sin(x: f32) -> f32 {
    let Some((r, q)) = reduce(x) else {
        return f32::NAN;
    };
    match q {
        0 => sin_poly(r),
        1 => cos_poly(r),
        2 => -sin_poly(r),
        _ => -cos_poly(r),
    }
}

/// Cosine of `x` (rad).
pub fn cos(x: f32) -> f32 {
    let Some((r, q)) = reduce(x) else {
        return f32::NAN;
    };
    match q {
        0 => cos_poly(r),
        1 => -sin_poly(r),
        2 => -cos_poly(r),
        _ => sin_poly(r),
    }
}

/// Tangent of `x` (rad).
pub fn tan(x: f32) -> f32 {
    let Some((r, q)) = reduce(x) else {
        return f32::NAN;
    };
    let z = r * r;
    let t = if z > 1.0e-8 {
        (((((9.385_402e-3 * z + 3.119_922_3e-3) * z + 2.443_013_5e-2) * z + 5.341_128e-2) * z
            + 1.333_88e-1)
            * z
            + 3.333_315_7e-1)
            * z
            * r
            + r
    } else {
        r
    };
    if q & 1 == 1 {
        -1.0 / t
    } else {
        t
    }
}

/// Arc tangent, rad in [−π/2, π/2].
pub fn atan(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    let y = atan_of_magnitude(abs(x));
    if x < 0.0 {
        -y
    } else {
        y
    }
}

/// [`atan`] of `a ≥ 0` (not NaN).
#[inline(always)]
fn atan_of_magnitude(a: f32) -> f32 {
    // Small arguments first (atan2's quotients are at most 1).
    let (base, t) = if a <= 0.414_213_57 {
        (0.0, a)
    } else if a <= 2.414_213_5 {
        (FRAC_PI_4, (a - 1.0) / (a + 1.0))
    } else {
        (FRAC_PI_2, -1.0 / a)
    };
    let z = t * t;
    base + ((((8.053_744_5e-2 * z - 1.387_768_5e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1)
        * z
        * t
        + t)
}

/// Four-quadrant arc tangent of `y / x`, rad in [−π, π] (IEEE signed-zero and
/// infinity conventions as C's `atan2f`).
pub fn atan2(y: f32, x: f32) -> f32 {
    // The common case first: both finite and non-zero (an integer compare each).
    let (ax, ay) = (abs(x), abs(y));
    let finite_nonzero = |a: f32| a.to_bits().wrapping_sub(1) < f32::MAX.to_bits();
    if finite_nonzero(ax) && finite_nonzero(ay) {
        // The quotients are positive (or +0 after underflow), so `atan`'s NaN test
        // and sign are not needed.
        let t = if ay <= ax {
            atan_of_magnitude(ay / ax)
        } else {
            FRAC_PI_2 - atan_of_magnitude(ax / ay)
        };
        let t = if x.is_sign_negative() { PI - t } else { t };
        return if y.is_sign_negative() { -t } else { t };
    }
    atan2_special(y, x)
}

/// [`atan2`] where its short cut does not apply: a NaN, a zero or an infinite
/// argument (for two finite non-zero arguments the short cut is the whole answer).
fn atan2_special(y: f32, x: f32) -> f32 {
    if x.is_nan() || y.is_nan() {
        return x + y;
    }
    let sy = if y.is_sign_negative() { -1.0 } else { 1.0 };
    let ax = abs(x);
    let ay = abs(y);
    let xneg = x.is_sign_negative();
    if ay == 0.0 {
        return if xneg { sy * PI } else { y };
    }
    if ax == 0.0 {
        return sy * FRAC_PI_2;
    }
    // Both non-zero and not NaN, so at least one is infinite.
    let t = match (ax == f32::INFINITY, ay == f32::INFINITY) {
        (true, true) => FRAC_PI_4,
        (true, false) => 0.0,
        _ => FRAC_PI_2,
    };
    let t = if xneg {
        if ax == f32::INFINITY && ay == f32::INFINITY {
            3.0 * FRAC_PI_4
        } else {
            PI - t
        }
    } else {
        t
    };
    sy * t
}

/// `e^x` for |x| ≤ 88 (callers here pass |x| ≤ 18).
#[inline(always)]
fn exp_small(x: f32) -> f32 {
    let h = if x < 0.0 { -0.5 } else { 0.5 };
    let n = (x * core::f32::consts::LOG2_E + h) as i32;
    let nf = n as f32;
    let r = (x - nf * 0.693_359_4) - nf * -2.121_944_4e-4;
    let z = r * r;
    let p = (((((1.987_569_1e-4 * r + 1.398_2e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 5.000_000_1e-1)
        * z
        + r
        + 1.0;
    // 2^n as bits: n ∈ [−127, 127] here, so the biased exponent is in range.
    let e = ((n + 127).clamp(1, 254) as u32) << 23;
    p * f32::from_bits(e)
}

/// Hyperbolic tangent.
pub fn tanh(x: f32) -> f32 {
    let a = abs(x);
    // Small arguments (the usual case) first; NaN fails every test and is returned.
    let y = if a < 0.625 {
        let z = a * a;
        ((((-5.704_988_7e-3 * z + 2.063_908_9e-2) * z - 5.373_971_6e-2) * z + 1.333_144_2e-1) * z
            - 3.333_328_2e-1)
            * z
            * a
            + a
    } else if a < 9.0 {
        1.0 - 2.0 / (exp_small(2.0 * a) + 1.0)
    } else if a >= 9.0 {
        1.0
    } else {
        return x;
    };
    if x < 0.0 {
        -y
    } else {
        y
    }
}

/// Square root, correctly rounded (NaN for negative input, `−0` for `−0`): IEEE 754's
/// basic operation, the same bits on every target ([`comanip_vsqrt::sqrt`]: the FPU's
/// instruction on an Arm hard-float target, `libm::sqrtf` elsewhere).
#[inline]
pub fn sqrt(x: f32) -> f32 {
    comanip_vsqrt::sqrt(x)
}

/// The open interval of `x² + y²` in which [`hypot`] returns `sqrt(x² + y²)` at once:
/// the larger magnitude is then in (2.2e-18, 3.2e17), inside the range that
/// `hypot_general` also computes as `sqrt(a² + b²)` (and `x·x` is `|x|·|x|`, bit for
/// bit).
const HYPOT_DIRECT: (f32, f32) = (1.0e-35, 1.0e35);

/// `sqrt(x² + y²)` without undue overflow or underflow.
pub fn hypot(x: f32, y: f32) -> f32 {
    let s = x * x + y * y;
    if s > HYPOT_DIRECT.0 && s < HYPOT_DIRECT.1 {
        return sqrt(s);
    }
    hypot_general(x, y)
}

/// [`hypot`] for any `x`, `y`: infinities, NaN, zero, and a scaled sum beyond
/// [1e-18, 1e18].
fn hypot_general(x: f32, y: f32) -> f32 {
    let a = abs(x);
    let b = abs(y);
    if a == f32::INFINITY || b == f32::INFINITY {
        return f32::INFINITY;
    }
    if a.is_nan() || b.is_nan() {
        return a + b;
    }
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == 0.0 {
        return 0.0;
    }
    if !(1.0e-18..=1.0e18).contains(&hi) {
        let r = lo / hi;
        hi * sqrt(1.0 + r * r)
    } else {
        sqrt(a * a + b * b)
    }
}

/// Absolute value (clears the sign bit).
#[inline(always)]
pub fn abs(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & 0x7fff_ffff)
}

/// Largest integer not above `x` (exact; `±0`, NaN, ±∞ and integers ≥ 2²³ unchanged).
pub fn floor(x: f32) -> f32 {
    if !(abs(x) < 8_388_608.0) || x == 0.0 {
        return x;
    }
    let i = (x as i32) as f32;
    if i > x {
        i - 1.0
    } else {
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The short cut of [`reduce`] is the reduction's own result: f32s of magnitude
    /// below [`NO_REDUCTION`] (one bit pattern in 251, from the subnormals up, and the
    /// 4096 just below it, both signs) reduce to themselves in quadrant 0.
    #[test]
    fn no_reduction_below_the_threshold_is_exact() {
        let top = NO_REDUCTION.to_bits();
        for bits in (0..top).step_by(251).chain(top - 4096..top) {
            for x in [f32::from_bits(bits), -f32::from_bits(bits)] {
                let (r, k) = cody_waite(x);
                assert_eq!((r.to_bits(), k), (x.to_bits(), 0), "{x:e}");
            }
        }
        // Just above π/4 the quadrant is 1: the short cut stops short of it.
        assert_eq!(cody_waite(FRAC_PI_4 + 1e-6).1, 1);
    }

    /// [`hypot`]'s short cut gives [`hypot_general`]'s bits: pairs of every ratio at
    /// magnitudes across the short cut's whole range and around both of its ends.
    #[test]
    fn hypot_short_cut_is_the_general_path() {
        let mut n = 0;
        for e in -70..=62 {
            for m in 0..64 {
                let hi = (1.0f32 + m as f32 / 64.0) * 2.0f32.powi(e);
                for r in [0.0f32, 1e-9, 1e-4, 0.1, 0.37, 0.5, 0.9, 0.999_999, 1.0] {
                    for (x, y) in [(hi, hi * r), (-hi * r, hi), (-hi, -hi * r)] {
                        let s = x * x + y * y;
                        if s > HYPOT_DIRECT.0 && s < HYPOT_DIRECT.1 {
                            n += 1;
                        }
                        assert_eq!(
                            hypot(x, y).to_bits(),
                            hypot_general(x, y).to_bits(),
                            "{x:e} {y:e}"
                        );
                    }
                }
            }
        }
        assert!(n > 10_000, "{n} pairs took the short cut");
    }

    /// `atan2` as it was before its short cut: the tests' oracle for the short cut's bits.
    fn atan2_before_short_cut(y: f32, x: f32) -> f32 {
        if x.is_nan() || y.is_nan() {
            return x + y;
        }
        let sy = if y.is_sign_negative() { -1.0 } else { 1.0 };
        let ax = abs(x);
        let ay = abs(y);
        let xneg = x.is_sign_negative();
        if ay == 0.0 {
            return if xneg { sy * PI } else { y };
        }
        if ax == 0.0 {
            return sy * FRAC_PI_2;
        }
        let t = if ax == f32::INFINITY {
            if ay == f32::INFINITY {
                FRAC_PI_4
            } else {
                0.0
            }
        } else if ay == f32::INFINITY {
            FRAC_PI_2
        } else if ay <= ax {
            atan(ay / ax)
        } else {
            FRAC_PI_2 - atan(ax / ay)
        };
        let t = if xneg {
            if ax == f32::INFINITY && ay == f32::INFINITY {
                3.0 * FRAC_PI_4
            } else {
                PI - t
            }
        } else {
            t
        };
        sy * t
    }

    /// [`atan2`] (its short cut and [`atan2_special`]) gives the bits it gave before
    /// the short cut, in every quadrant, at magnitudes from the subnormals to the
    /// largest finite f32 and their ratios, and at the special values.
    #[test]
    fn atan2_gives_the_bits_it_gave_before_the_short_cut() {
        let mags = (-149..=127)
            .flat_map(|e| [1.0f32, 1.37, 1.999_9].map(|m| m * 2.0f32.powi(e)))
            .chain([f32::MAX, f32::MIN_POSITIVE, 1e-45]);
        let mags: std::vec::Vec<f32> = mags.filter(|m| m.is_finite() && *m > 0.0).collect();
        for &a in &mags {
            for &b in mags.iter().step_by(5) {
                for (y, x) in [(a, b), (-a, b), (a, -b), (-a, -b)] {
                    assert_eq!(
                        atan2(y, x).to_bits(),
                        atan2_before_short_cut(y, x).to_bits(),
                        "{y:e} {x:e}"
                    );
                }
            }
        }
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (f32::INFINITY, 2.0),
            (-f32::INFINITY, -2.0),
            (3.0, f32::INFINITY),
            (-3.0, -f32::INFINITY),
            (f32::INFINITY, f32::INFINITY),
            (f32::INFINITY, -f32::INFINITY),
            (-f32::INFINITY, -f32::INFINITY),
            (0.0, -0.0),
            (-0.0, 0.0),
            (0.0, f32::INFINITY),
            (-0.0, -f32::INFINITY),
            (f32::INFINITY, 0.0),
            (1.0, f32::NAN),
        ] {
            assert_eq!(
                atan2(y, x).to_bits(),
                atan2_before_short_cut(y, x).to_bits(),
                "{y:e} {x:e}"
            );
        }
    }

    /// The branches of [`tanh`] in their new order still meet at the same places, and
    /// the special values come out as before: NaN, and ±1 for ±∞ and large arguments.
    #[test]
    fn tanh_special_values_and_branch_edges() {
        assert!(tanh(f32::NAN).is_nan());
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
        assert_eq!(tanh(9.0), 1.0);
        assert_eq!(tanh(-1e30), -1.0);
        // 0.625 itself belongs to the exponential branch, as before the reordering
        let at = 1.0 - 2.0 / (exp_small(1.25) + 1.0);
        assert_eq!(tanh(0.625).to_bits(), at.to_bits());
        assert_eq!(
            tanh(9.0f32.next_down()),
            1.0 - 2.0 / (exp_small(2.0 * 9.0f32.next_down()) + 1.0)
        );
        edges_match(tanh, libm::tanh, &[0.625, 9.0], 2e-7);
    }

    /// `f` at each edge and its two neighbours, both signs: within `tol` of the f64
    /// `reference` and odd.
    fn edges_match(f: fn(f32) -> f32, reference: fn(f64) -> f64, edges: &[f32], tol: f64) {
        for &a in edges {
            for x in [a.next_down(), a, a.next_up()] {
                let want = reference(f64::from(x));
                assert!((f64::from(f(x)) - want).abs() < tol, "{x}");
                assert_eq!(f(-x), -f(x), "{x}");
            }
        }
    }

    /// [`atan`]'s branch edges, tested small-first: each side agrees with libm.
    #[test]
    fn atan_branch_edges() {
        edges_match(atan, libm::atan, &[0.414_213_57, 2.414_213_5], 2.5e-7);
    }

    #[test]
    fn hypot_edges() {
        assert_eq!(hypot(f32::INFINITY, f32::NAN), f32::INFINITY);
        assert!(hypot(f32::NAN, 1.0).is_nan());
        assert_eq!(hypot(0.0, -0.0).to_bits(), 0);
        assert_eq!(hypot(3e30, 4e30), 5e30);
        assert_eq!(hypot(3e-30, 4e-30), 5e-30);
    }
}
