//! The one scalar trait of the core.
//!
//! Every transcendental function the controller uses goes through [`Real`], never
//! through std's inherent float methods, so that a host build and a microcontroller
//! build compute the same bits. The `f64` implementation calls
//! [`f64math`](crate::f64math) (its own kernels, `libm` behind them) and `libm`; the `f32` one
//! calls the f32-native [`fastmath`](crate::fastmath) functions (plain `f32`
//! arithmetic, no `f64` inside, no FMA), fast on single-precision FPUs and
//! bit-identical on every IEEE-754 target.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar (`f32` on MCUs, `f64` in simulation) with the math the core needs.
///
/// The trait methods are named like std's so generic code reads naturally; in
/// generic code they always resolve to these implementations.
pub trait Real:
    nalgebra::Scalar
    + nalgebra::ClosedAddAssign
    + nalgebra::ClosedSubAssign
    + nalgebra::ClosedMulAssign
    + num_traits::Zero
    + num_traits::One
    + Copy
    + Debug
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 2.
    const TWO: Self;
    /// 0.5.
    const HALF: Self;
    /// π.
    const PI: Self;
    /// Machine epsilon of the type.
    const EPSILON: Self;

    /// Converts an `f64` (configuration values), rounding to nearest.
    fn of(x: f64) -> Self;
    /// Converts to `f64` (for reporting).
    fn to_f64(self) -> f64;
    /// Converts a small count.
    fn of_usize(n: usize) -> Self;

    /// Sine, rad.
    fn sin(self) -> Self;
    /// Cosine, rad.
    fn cos(self) -> Self;
    /// Sine and cosine together, rad.
    fn sin_cos(self) -> (Self, Self) {
        (Real::sin(self), Real::cos(self))
    }
    /// Tangent, rad.
    fn tan(self) -> Self;
    /// Arc tangent, rad in (−π/2, π/2).
    fn atan(self) -> Self;
    /// Four-quadrant arc tangent of `self / x`, rad in (−π, π].
    fn atan2(self, x: Self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Square root (NaN for negative input).
    fn sqrt(self) -> Self;
    /// `sqrt(self² + y²)` without undue overflow.
    fn hypot(self, y: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Largest integer not above `self`.
    fn floor(self) -> Self;
    /// True when neither NaN nor ±∞.
    fn is_finite(self) -> bool;

    /// The smaller of two values (`self` if they are equal or `other` is NaN).
    fn min_of(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
    /// The larger of two values (`self` if they are equal or `other` is NaN).
    fn max_of(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
    /// `self` limited to `[-limit, limit]` (`limit ≥ 0`).
    fn clamp_abs(self, limit: Self) -> Self {
        self.min_of(limit).max_of(-limit)
    }
    /// Sign: −1, 0 or 1.
    fn signum0(self) -> Self {
        if self > Self::ZERO {
            Self::ONE
        } else if self < Self::ZERO {
            -Self::ONE
        } else {
            Self::ZERO
        }
    }
    /// The angle wrapped to (−π, π].
    #[inline(always)]
    fn wrap_angle(self) -> Self {
        // One compare: ±π themselves go the long way, which gives π for both.
        if Real::abs(self) < Self::PI {
            return self;
        }
        wrap_angle_outside(self)
    }
}

/// [`Real::wrap_angle`] of an angle outside (−π, π) (or NaN): out of line, so that
/// each of the many inlined wraps is one compare in the code (the reduction is rare:
/// most wrapped angles are differences of angles already in range).
#[cold]
#[inline(never)]
fn wrap_angle_outside<T: Real>(x: T) -> T {
    if !Real::is_finite(x) {
        return x;
    }
    let two_pi = T::TWO * T::PI;
    // x − 2π·round(x / 2π), then fix the boundary.
    let k = Real::floor((x + T::PI) / two_pi);
    let mut w = x - two_pi * k;
    if w <= -T::PI {
        w += two_pi;
    }
    if w > T::PI {
        w -= two_pi;
    }
    w
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TWO: Self = 2.0;
    const HALF: Self = 0.5;
    const PI: Self = core::f64::consts::PI;
    const EPSILON: Self = f64::EPSILON;

    fn of(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn of_usize(n: usize) -> Self {
        n as f64
    }
    fn sin(self) -> Self {
        crate::f64math::sin_cos(self).0
    }
    fn cos(self) -> Self {
        crate::f64math::sin_cos(self).1
    }
    /// One argument reduction for both (the same bits as `sin` and `cos`).
    fn sin_cos(self) -> (Self, Self) {
        crate::f64math::sin_cos(self)
    }
    fn tan(self) -> Self {
        libm::tan(self)
    }
    fn atan(self) -> Self {
        crate::f64math::atan(self)
    }
    fn atan2(self, x: Self) -> Self {
        crate::f64math::atan2(self, x)
    }
    fn tanh(self) -> Self {
        crate::f64math::tanh(self)
    }
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    fn hypot(self, y: Self) -> Self {
        crate::f64math::hypot(self, y)
    }
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    fn floor(self) -> Self {
        libm::floor(self)
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TWO: Self = 2.0;
    const HALF: Self = 0.5;
    const PI: Self = core::f32::consts::PI;
    const EPSILON: Self = f32::EPSILON;

    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn of_usize(n: usize) -> Self {
        n as f32
    }
    fn sin(self) -> Self {
        crate::fastmath::sin(self)
    }
    fn cos(self) -> Self {
        crate::fastmath::cos(self)
    }
    fn sin_cos(self) -> (Self, Self) {
        crate::fastmath::sin_cos(self)
    }
    #[inline(never)]
    fn tan(self) -> Self {
        crate::fastmath::tan(self)
    }
    fn atan(self) -> Self {
        crate::fastmath::atan(self)
    }
    fn atan2(self, x: Self) -> Self {
        crate::fastmath::atan2(self, x)
    }
    fn tanh(self) -> Self {
        crate::fastmath::tanh(self)
    }
    fn sqrt(self) -> Self {
        crate::fastmath::sqrt(self)
    }
    fn hypot(self, y: Self) -> Self {
        crate::fastmath::hypot(self, y)
    }
    fn abs(self) -> Self {
        crate::fastmath::abs(self)
    }
    fn floor(self) -> Self {
        crate::fastmath::floor(self)
    }
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

/// Whether this target adds floats in hardware (x86, AArch64, ARM's hard-float ABI,
/// RISC-V's F extension): then [`all_finite`] adds first, otherwise (soft float, e.g.
/// the Cortex-M0) it tests each entry, as an addition there costs ≈ 60–85
/// instructions and a finiteness test a few.
const HARD_FLOAT: bool = cfg!(any(
    target_arch = "x86_64",
    target_feature = "sse2",
    target_arch = "aarch64",
    target_abi = "eabihf",
    target_feature = "f"
));

/// True when every entry of `rows` is finite. With a hardware FPU (`HARD_FLOAT`)
/// one sum first: a sum of finite values is finite unless it overflows, and a NaN or
/// an infinity makes it NaN or infinite; only a non-finite sum has the entries
/// checked one by one (an addition is one instruction, a finiteness test several).
///
/// ```
/// use comanip_core::scalar::all_finite;
///
/// assert!(all_finite(&[[1.0, -2.0], [3.0, 4.0]]));
/// assert!(all_finite(&[[f64::MAX, f64::MAX]]), "the sum overflows, the entries are finite");
/// assert!(!all_finite(&[[1.0, f64::NAN]]) && !all_finite(&[[f64::INFINITY, f64::NEG_INFINITY]]));
/// ```
pub fn all_finite<T: Real, const N: usize>(rows: &[[T; N]]) -> bool {
    let each = || rows.iter().flatten().all(|x| Real::is_finite(*x));
    if !HARD_FLOAT {
        return each();
    }
    let mut sum = T::ZERO;
    for r in rows {
        for x in r {
            sum += *x;
        }
    }
    Real::is_finite(sum) || each()
}

#[cfg(test)]
mod tests {
    use super::Real;

    /// f64 `sin_cos` gives `sin` and `cos` bit for bit: tiny, small, reduced and
    /// huge arguments of both signs, every octant, and the specials.
    #[test]
    fn f64_sin_cos_is_sin_and_cos() {
        let check = |x: f64| {
            let (s, c) = Real::sin_cos(x);
            let want = (Real::sin(x), Real::cos(x));
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "{x:e}"
            );
        };
        for x in [
            0.0,
            -0.0,
            1e-300,
            2e-8,
            1.5e-8,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
        ] {
            check(x);
        }
        let mut x = 1e-9f64;
        while x < 1e9 {
            for y in [x, -x, x * core::f64::consts::FRAC_PI_4] {
                check(y);
            }
            x *= 1.0137;
        }
        for k in -40..=40 {
            let q = f64::from(k) * core::f64::consts::FRAC_PI_4;
            for y in [q, q.next_up(), q.next_down()] {
                check(y);
            }
        }
    }

    /// Against the entry-by-entry test, for every placement of a special value.
    #[test]
    fn all_finite_is_every_entry_finite() {
        let specials = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            -f32::MAX,
            1.0,
        ];
        for a in specials {
            for b in specials {
                for c in specials {
                    let rows = [[a, 2.0], [b, c]];
                    let each = rows.iter().flatten().all(|x| x.is_finite());
                    assert_eq!(super::all_finite(&rows), each, "{rows:?}");
                }
            }
        }
        assert!(super::all_finite::<f64, 3>(&[]));
    }

    /// ±π take the long way (the short cut is `|x| < π`) and both come back as +π,
    /// as (−π, π] requires, in both flavours; the values next to them are unchanged.
    #[test]
    fn wrap_angle_at_plus_and_minus_pi() {
        let pi = core::f64::consts::PI;
        for x in [pi, -pi] {
            assert_eq!(Real::wrap_angle(x).to_bits(), pi.to_bits());
            assert_eq!(
                Real::wrap_angle(x as f32).to_bits(),
                core::f32::consts::PI.to_bits()
            );
        }
        for x in [pi.next_down(), -pi.next_down()] {
            assert_eq!(Real::wrap_angle(x), x);
        }
        let pf = core::f32::consts::PI;
        for x in [pf.next_down(), -pf.next_down()] {
            assert_eq!(Real::wrap_angle(x), x);
        }
        assert!(
            Real::wrap_angle(f64::NAN).is_nan() && Real::wrap_angle(f32::INFINITY).is_infinite()
        );
    }

    /// An angle far outside is reduced in one step, `x − 2π·⌊(x + π)/2π⌋` (one
    /// product, one subtraction), not by repeated subtractions of 2π, whose
    /// roundings accumulate.
    #[test]
    fn wrap_angle_far_is_one_reduction() {
        let two_pi = 2.0 * core::f64::consts::PI;
        for i in 0..2000 {
            let x = 10.0 + f64::from(i) * 517.3;
            for x in [x, -x] {
                let w = x - two_pi * ((x + core::f64::consts::PI) / two_pi).floor();
                if w > -core::f64::consts::PI && w <= core::f64::consts::PI {
                    assert_eq!(Real::wrap_angle(x).to_bits(), w.to_bits(), "{x}");
                }
            }
        }
        // Odd multiples of π, where the rounded reduction lands on either side of ±π
        // and the boundary fix-ups must bring it back into (−π, π], by a whole turn.
        let pi = core::f64::consts::PI;
        for k in 1..3000 {
            let mut x = f64::from(2 * k + 1) * pi;
            for _ in 0..8 {
                x = x.next_down();
            }
            for _ in 0..16 {
                for y in [x, -x] {
                    let w = Real::wrap_angle(y);
                    assert!(w > -pi && w <= pi, "{y}: {w}");
                    let turns = (y - w) / (2.0 * pi);
                    assert!(
                        (turns - turns.round()).abs() < 1e-9,
                        "{y}: {w} not y mod 2π"
                    );
                    let wf = Real::wrap_angle(y as f32);
                    assert!(
                        wf > -core::f32::consts::PI && wf <= core::f32::consts::PI,
                        "{y}: {wf}"
                    );
                }
                x = x.next_up();
            }
        }
        // f32 angles whose reduction rounds to just above π (found by scanning every
        // f32 in [3, 3000]): only the second fix-up brings them back.
        for bits in [0x447f_4121u32, 0x44ff_a5a9, 0xc504_edbc, 0xc51a_86f0] {
            let y = f32::from_bits(bits);
            let w = Real::wrap_angle(y);
            assert!(
                w > -core::f32::consts::PI && w <= core::f32::consts::PI,
                "{y}: {w}"
            );
            let turns = (f64::from(y) - f64::from(w)) / (2.0 * pi);
            assert!(
                (turns - turns.round()).abs() < 1e-4,
                "{y}: {w} not y mod 2π"
            );
        }
    }

    #[test]
    fn wrap_angle_range() {
        let pi = core::f64::consts::PI;
        for &(x, w) in &[
            (0.0, 0.0),
            (pi, pi),
            (-pi, pi),
            (3.0 * pi, pi),
            (2.5 * pi, 0.5 * pi),
            (-2.5 * pi, -0.5 * pi),
            (1e6, Real::wrap_angle(1e6_f64)),
        ] {
            let got = Real::wrap_angle(x);
            assert!((got - w).abs() < 1e-9, "wrap({x}) = {got}, want {w}");
            assert!(got > -pi && got <= pi);
            assert!((Real::sin(got) - Real::sin(x)).abs() < 1e-6);
        }
    }
}
