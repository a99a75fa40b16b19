//! Short paths in front of `libm` for the `f64` implementation of [`Real`](crate::Real),
//! for the two functions whose general algorithm dominates the host step's `libm`
//! time although the controller's arguments almost always fall in an easy range
//! (DESIGN §9.6):
//!
//! - [`tanh`]: the eq. 7 and eq. 8 saturations take small errors. Below |x| = 0.625
//!   a rational function in x² (the Cephes double-precision set, S. L. Moshier)
//!   replaces `libm`'s `expm1` and division; elsewhere `libm::tanh`.
//! - [`hypot`]: `sqrt(x² + y²)` at once where neither square can overflow or lose
//!   precision to underflow; elsewhere `libm::hypot`.
//!
//! Plain `f64` arithmetic without fused multiply-add, so every IEEE-754 target
//! computes the same bits. Measured by the tests below against `libm` (itself within
//! 1 ulp of the exact result): `tanh` at most 1 ulp apart, `hypot` at most 1 ulp
//! apart (`cargo test -p comanip-core --lib f64math -- --nocapture` prints both).

// The coefficients are written with the digits they were published with.
#![allow(clippy::excessive_precision)]

/// Below this magnitude [`tanh`] is the rational approximation.
const TANH_RATIONAL: f64 = 0.625;

/// Numerator of `(tanh(x) − x) / x³` as a polynomial in `z = x²`, highest power first.
const TANH_P: [f64; 3] = [
    -9.643_991_794_250_522_386_28e-1,
    -9.928_772_310_019_185_865_64e1,
    -1.614_687_684_417_084_479_52e3,
];

/// Its denominator, monic: `z³ + Q[0] z² + Q[1] z + Q[2]`.
const TANH_Q: [f64; 3] = [
    1.128_116_784_916_329_314_02e2,
    2.235_488_390_601_004_485_83e3,
    4.844_063_053_251_254_860_48e3,
];

/// Hyperbolic tangent. `x + x³ P(x²)/Q(x²)` for 0 < |x| < 0.625; `libm::tanh`
/// for the rest (±0, larger magnitudes, ±∞ and NaN).
#[inline]
pub fn tanh(x: f64) -> f64 {
    let z = x * x;
    // NaN fails the test; ±0 keeps its sign through libm.
    if z < TANH_RATIONAL * TANH_RATIONAL && z != 0.0 {
        let [p0, p1, p2] = TANH_P;
        let [q0, q1, q2] = TANH_Q;
        let p = (p0 * z + p1) * z + p2;
        let q = ((z + q0) * z + q1) * z + q2;
        x + x * z * (p / q)
    } else {
        libm::tanh(x)
    }
}

/// The open interval of `x² + y²` in which [`hypot`] returns `sqrt(x² + y²)` at once:
/// the larger magnitude is then in (1e-145, 1e145), so neither square overflows and
/// a square that underflows is below the other's rounding error.
const HYPOT_DIRECT: (f64, f64) = (1.0e-290, 1.0e290);

/// `sqrt(x² + y²)` without undue overflow or underflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    let s = x * x + y * y;
    if s > HYPOT_DIRECT.0 && s < HYPOT_DIRECT.1 {
        libm::sqrt(s)
    } else {
        libm::hypot(x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double-double number `hi + lo` (|lo| ≤ ulp(hi)/2): about 106 bits, the
    /// independent reference of these tests.
    #[derive(Clone, Copy)]
    struct Dd(f64, f64);

    impl Dd {
        fn of(x: f64) -> Dd {
            Dd(x, 0.0)
        }
        /// Error-free sum of two doubles (Knuth).
        fn sum(a: f64, b: f64) -> Dd {
            let s = a + b;
            let v = s - a;
            Dd(s, (a - (s - v)) + (b - v))
        }
        fn add(self, b: Dd) -> Dd {
            let s = Dd::sum(self.0, b.0);
            Dd::sum(s.0, s.1 + self.1 + b.1)
        }
        /// Product, the exact `a·b` of the leading parts by a fused multiply-add.
        fn mul(self, b: Dd) -> Dd {
            let p = self.0 * b.0;
            let e = self.0.mul_add(b.0, -p);
            Dd::sum(p, e + self.0 * b.1 + self.1 * b.0)
        }
        fn div(self, b: Dd) -> Dd {
            let q = self.0 / b.0;
            let r = self.add(b.mul(Dd::of(-q)));
            Dd::sum(q, r.0 / b.0)
        }
        fn sqrt(self) -> Dd {
            let s = self.0.sqrt();
            let r = self.add(Dd::of(s).mul(Dd::of(-s)));
            Dd::sum(s, r.0 / (2.0 * s))
        }
    }

    /// tanh(x) = sinh(x) / cosh(x), both by their power series in double-double
    /// (|x| ≤ 1: the 30th term is below 1e-32 of the sum).
    fn tanh_exact(x: f64) -> f64 {
        let (mut term, mut sinh, mut cosh) = (Dd::of(1.0), Dd::of(0.0), Dd::of(1.0));
        for n in 1..=30u32 {
            term = term.mul(Dd::of(x)).div(Dd::of(f64::from(n)));
            if n % 2 == 1 {
                sinh = sinh.add(term);
            } else {
                cosh = cosh.add(term);
            }
        }
        let t = sinh.div(cosh);
        t.0 + t.1
    }

    fn hypot_exact(x: f64, y: f64) -> f64 {
        let s = Dd::of(x)
            .mul(Dd::of(x))
            .add(Dd::of(y).mul(Dd::of(y)))
            .sqrt();
        s.0 + s.1
    }

    /// `|got − want|` in units of the last place of `want`.
    fn ulps(got: f64, want: f64) -> f64 {
        let spacing = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
        (got - want).abs() / spacing.max(f64::MIN_POSITIVE)
    }

    /// `n` points spread over [lo, hi] (both included), the ends' neighbours too.
    fn grid(lo: f64, hi: f64, n: u32) -> impl Iterator<Item = f64> {
        let ends = [lo, hi, lo.next_up(), hi.next_down()];
        (0..=n)
            .map(move |i| lo + (hi - lo) * f64::from(i) / f64::from(n))
            .chain(ends)
    }

    /// Pseudo-random doubles of either sign with magnitudes from 1e-150 to 1e150.
    fn spread(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let m = (seed >> 11) as f64 / (1u64 << 53) as f64;
            let e = ((seed & 0x3ff) as f64 / 1023.0 - 0.5) * 300.0;
            let s = if seed & 0x400 == 0 { 1.0 } else { -1.0 };
            s * (0.5 + m) * libm::pow(10.0, e)
        }
    }

    #[test]
    fn tanh_is_within_one_ulp_of_exact() {
        let (mut ours, mut theirs) = ((0.0, 0.0), 0.0f64);
        for x in grid(-0.625, 0.625, 200_000).chain(grid(1e-300, 1e-3, 5_000)) {
            let exact = tanh_exact(x);
            let u = ulps(tanh(x), exact);
            if u > ours.0 {
                ours = (u, x);
            }
            theirs = theirs.max(ulps(libm::tanh(x), exact));
        }
        std::println!(
            "tanh: {:.2} ulp at x = {:e} (libm::tanh {theirs:.2} ulp)",
            ours.0,
            ours.1
        );
        assert!(ours.0 <= 1.0, "{ours:?}");
    }

    #[test]
    fn tanh_special_values_and_edge() {
        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert_eq!(tanh(5e-324), 5e-324);
        // At and past the edge libm answers; just below it the rational does.
        assert_eq!(tanh(TANH_RATIONAL), libm::tanh(TANH_RATIONAL));
        assert_eq!(tanh(0.9), libm::tanh(0.9));
        let below = TANH_RATIONAL.next_down();
        assert!(ulps(tanh(below), tanh_exact(below)) <= 1.0);
        assert_eq!(tanh(-below), -tanh(below));
    }

    #[test]
    fn hypot_is_within_one_ulp_of_exact() {
        let (mut ours, mut theirs) = ((0.0, 0.0, 0.0), 0.0f64);
        let mut next = spread(0x9e37_79b9_7f4a_7c15);
        for _ in 0..200_000 {
            let (x, y) = (next(), next());
            let exact = hypot_exact(x, y);
            let u = ulps(hypot(x, y), exact);
            if u > ours.0 {
                ours = (u, x, y);
            }
            theirs = theirs.max(ulps(libm::hypot(x, y), exact));
        }
        std::println!(
            "hypot: {:.2} ulp at ({:e}, {:e}) (libm::hypot {theirs:.2} ulp)",
            ours.0,
            ours.1,
            ours.2
        );
        assert!(ours.0 <= 1.0, "{ours:?}");
    }

    #[test]
    fn hypot_extremes_go_to_libm() {
        for (x, y) in [
            (1e200, 1e200),
            (-1e300, 3.0),
            (1e-200, 1e-200),
            (5e-324, 0.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (f64::INFINITY, f64::NAN),
            (f64::NAN, 1.0),
            (f64::MAX, f64::MAX),
        ] {
            let (got, want) = (hypot(x, y), libm::hypot(x, y));
            assert!(got.to_bits() == want.to_bits() || got.is_nan() && want.is_nan());
        }
        assert_eq!(hypot(3.0, -4.0), 5.0);
        assert_eq!(hypot(1e-140, 1e-140), libm::sqrt(2e-280));
    }
}
