//! The `f64` elementary functions of [`Real`](crate::Real) that dominate the host
//! step, written for the arguments the controller gives them, with `libm` behind
//! each for the rest (DESIGN §9.6). `libm`'s general algorithms spent about 40 % of
//! the f64 step's instructions:
//!
//! - [`sin_cos`] (the forward maps' joint and heading angles, the planner):
//!   Cody–Waite reduction by π/2 in three parts for |x| ≤ 1e6, none below π/4, then
//!   the Cephes double-precision kernels (S. L. Moshier) sharing x²; `libm::sincos`
//!   beyond and for ±∞ and NaN.
//! - [`atan2`] and [`atan`] (formation angles, headings): the angle of the smaller
//!   over the larger magnitude by the Cephes rational, then its octant with π/2 and
//!   π in two parts; `libm::atan2` for infinities, NaN and (0, 0).
//! - [`tanh`] (the eq. 7 and eq. 8 saturations): below |x| = 0.625 (small errors,
//!   the tracking regime) the Cephes rational in x² instead of `expm1` and a
//!   division; up to 19.1 `1 − 2/(e^{2|x|} + 1)` with an exponential of its own (a
//!   reduction by ln 2 and the Taylor series to degree 13); ±1 beyond.
//! - [`hypot`]: `sqrt(x² + y²)` at once where neither square can overflow or lose
//!   precision to underflow; elsewhere `libm::hypot`.
//!
//! Plain `f64` arithmetic without fused multiply-add, so every IEEE-754 target
//! computes the same bits. Errors measured by the tests below against double-double
//! references, in ulps of the correctly rounded result (`cargo test -p comanip-core
//! --lib f64math -- --nocapture` prints them next to `libm`'s):
//!
//! | function | domain measured | measured | asserted | `libm` |
//! |---|---|---|---|---|
//! | [`sin_cos`] | \|x\| ≤ 1e4, zeros of sin and cos included | 1 ulp | 1 ulp | 1 ulp |
//! | [`atan2`] | magnitudes 1e-150…1e150, and the unit square | 2 ulp | 2 ulp | 1 ulp |
//! | [`tanh`] | \|x\| < 0.625 / 0.625 ≤ \|x\| ≤ 20 | 1 ulp / 1 ulp | 1 ulp / 2 ulp | 2 ulp / 1 ulp |
//! | `e^v` of [`tanh`] | 0 ≤ v ≤ 40 | 1 ulp | 1 ulp | – |
//! | [`hypot`] | magnitudes 1e-150…1e150 | 1 ulp | 1 ulp | 1 ulp |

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

/// Hyperbolic tangent: `x + x³ P(x²)/Q(x²)` for 0 < |x| < 0.625, `1 − 2/(e^{2|x|} + 1)`
/// with the sign of `x` at and above (±1 from |x| = 19.1 on, where that is the
/// correctly rounded result, and for ±∞); ±0 and NaN are returned as they are.
#[inline]
pub fn tanh(x: f64) -> f64 {
    let z = x * x;
    if z < TANH_RATIONAL * TANH_RATIONAL {
        if z == 0.0 {
            return x; // ±0 keeps its sign (and x² of a subnormal may round to 0)
        }
        let [p0, p1, p2] = TANH_P;
        let [q0, q1, q2] = TANH_Q;
        let p = (p0 * z + p1) * z + p2;
        let q = ((z + q0) * z + q1) * z + q2;
        x + x * z * (p / q)
    } else if z >= TANH_RATIONAL * TANH_RATIONAL {
        let a = libm::fabs(x);
        let y = if a < TANH_ONE {
            1.0 - 2.0 / (exp_moderate(2.0 * a) + 1.0)
        } else {
            1.0
        };
        if x < 0.0 {
            -y
        } else {
            y
        }
    } else {
        x // NaN
    }
}

/// From this magnitude on tanh rounds to ±1: `2 e^{−2|x|}` is below half an ulp of 1.
const TANH_ONE: f64 = 19.1;

/// ln 2 in two parts: the first has 32 significant bits, so `k·LN2[0]` is exact for
/// the |k| < 2²⁰ of [`exp_moderate`].
const LN2: [f64; 2] = [
    6.931_471_803_691_238_164_90e-1,
    1.908_214_929_270_587_700_02e-10,
];

/// `1/n!` for n = 13 down to 2: the Taylor series of `e^r` past `1 + r`.
const EXP_TAYLOR: [f64; 12] = [
    1.0 / 6_227_020_800.0,
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
];

/// `e^v` for 0 ≤ v ≤ 40 (what [`tanh`] needs): `v = k ln 2 + r` with |r| ≤ ln 2 / 2,
/// the Taylor series of `e^r` to degree 13 (its remainder below 1e-17 of the sum),
/// times 2^k from the exponent bits.
#[inline(always)]
fn exp_moderate(v: f64) -> f64 {
    let shifted = v * core::f64::consts::LOG2_E + ROUND;
    let k = shifted - ROUND;
    let r = (v - k * LN2[0]) - k * LN2[1];
    let [first, rest @ ..] = &EXP_TAYLOR;
    let p = rest.iter().fold(*first, |acc, &c| acc * r + c);
    let e = 1.0 + (r + r * r * p);
    // 0 ≤ k ≤ 58, the last bits of `shifted`: 2^k is normal, biased exponent k + 1023.
    let k = shifted.to_bits().wrapping_sub(ROUND.to_bits());
    e * f64::from_bits((k + 1023) << 52)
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

/// π/2 in three parts for Cody–Waite reduction: the first two have 31 and 28
/// significant bits, so `k·P1` and `k·P2` are exact for |k| < 2²²; with the third
/// they carry π/2 to about 110 bits.
const PIO2: [f64; 3] = [
    1.570_796_326_734_125_614_17e0,
    6.077_100_506_303_965_976_60e-11,
    2.022_266_248_795_950_631_54e-21,
];

/// Below this magnitude [`sin_cos`] reduces nothing (k = 0).
const NO_REDUCTION: f64 = core::f64::consts::FRAC_PI_4;

/// Below this magnitude `sin x` rounds to `x` and `cos x` to 1 (x²/6 < 2⁻⁵⁵).
const TINY: f64 = 1.0e-9;

/// Up to this magnitude [`sin_cos`] reduces by [`PIO2`] (k < 2²⁰); beyond, `libm`.
const REDUCTION_LIMIT: f64 = 1.0e6;

/// `1.5 · 2⁵²`: added to and taken from a number of magnitude below 2⁵¹, it rounds
/// it to the nearest integer (ties to even).
const ROUND: f64 = 6_755_399_441_055_744.0;

/// Odd sine coefficients: `sin r ≈ r + r³ S(r²)`, highest power first (Cephes).
const SIN: [f64; 6] = [
    1.589_623_015_765_465_680_60e-10,
    -2.505_074_776_285_780_728_66e-8,
    2.755_731_362_138_572_452_13e-6,
    -1.984_126_982_958_953_859_96e-4,
    8.333_333_333_322_118_588_78e-3,
    -1.666_666_666_666_663_072_95e-1,
];

/// Even cosine coefficients: `cos r ≈ 1 − r²/2 + r⁴ C(r²)`, highest power first
/// (Cephes).
const COS: [f64; 6] = [
    -1.135_853_652_138_768_173_00e-11,
    2.087_570_084_197_473_167_78e-9,
    -2.755_731_417_929_673_881_12e-7,
    2.480_158_728_885_170_453_48e-5,
    -1.388_888_888_887_305_641_16e-3,
    4.166_666_666_666_659_292_18e-2,
];

/// `c[0] z⁵ + … + c[5]` by Horner's rule.
#[inline(always)]
fn horner(c: &[f64; 6], z: f64) -> f64 {
    let [c0, c1, c2, c3, c4, c5] = *c;
    ((((c0 * z + c1) * z + c2) * z + c3) * z + c4) * z + c5
}

/// sin r and cos r for |r| ≤ π/4 (a little beyond, from rounding). The cosine keeps
/// the rounding error of `1 − r²/2`, which would otherwise dominate.
#[inline(always)]
fn kernels(r: f64) -> (f64, f64) {
    let z = r * r;
    let s = r + r * z * horner(&SIN, z);
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * z * horner(&COS, z));
    (s, c)
}

/// [`kernels`] at `r + tail` (|tail| ≪ ulp(r)), to first order in the tail:
/// `sin r + tail·cos r` and `cos r − tail·sin r`.
#[inline(always)]
fn kernels_with_tail(r: f64, tail: f64) -> (f64, f64) {
    let z = r * r;
    let hz = 0.5 * z;
    let s = r + (r * z * horner(&SIN, z) + tail * (1.0 - hz));
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + (z * z * horner(&COS, z) - r * tail));
    (s, c)
}

/// `(sin x, cos x)`: Cody–Waite reduction to |r| ≤ π/4 by π/2 in three parts for |x| ≤ 1e6
/// (none below π/4), the Cephes kernels, and the quadrant; `libm::sincos` beyond
/// (and for ±∞ and NaN).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = libm::fabs(x);
    if a < NO_REDUCTION {
        // ±0 and the tiniest arguments are their own sine (the kernel gives +0 for −0).
        return if a < TINY { (x, 1.0) } else { kernels(x) };
    }
    if !(a <= REDUCTION_LIMIT) {
        return libm::sincos(x);
    }
    let shifted = x * core::f64::consts::FRAC_2_PI + ROUND;
    let k = shifted - ROUND;
    let [p1, p2, p3] = PIO2;
    // r + tail = x − k π/2: `x − k·P1` is exact (Sterbenz), the next difference's
    // rounding error is kept in the tail, and so is the third part.
    let t = x - k * p1;
    let w = k * p2;
    let r = t - w;
    let tail = ((t - r) - w) - k * p3;
    let (s, c) = kernels_with_tail(r, tail);
    // The last bits of `shifted` are k's two's complement (1.5·2⁵² is a multiple
    // of 4): the quadrant without a conversion.
    match shifted.to_bits() & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `atan t` for 0 ≤ t ≤ 1 (Cephes: `t + t³ P(t²)/Q(t²)` below 0.66, around π/4
/// through `(t − 1)/(t + 1)` above).
#[inline(always)]
fn atan_unit(t: f64) -> f64 {
    let (base, lo, u) = if t > 0.66 {
        (
            FRAC_PI_4_PARTS[0],
            FRAC_PI_4_PARTS[1],
            (t - 1.0) / (t + 1.0),
        )
    } else {
        (0.0, 0.0, t)
    };
    let z = u * u;
    let p = ATAN_P.iter().fold(0.0, |acc, &k| acc * z + k);
    let q = ATAN_Q.iter().fold(1.0, |acc, &k| acc * z + k);
    base + ((u + u * (z * p / q)) + lo)
}

/// Numerator of `(atan u − u)/u³` in `z = u²`, highest power first (Cephes).
const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904_122_785e-1,
    -1.615_753_718_733_365_076_637e1,
    -7.500_855_792_314_704_667_340e1,
    -1.228_866_684_490_136_173_410e2,
    -6.485_021_904_942_025_371_773e1,
];

/// Its denominator, monic: `z⁵ + Q[0] z⁴ + … + Q[4]`.
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306_297_962e1,
    1.650_270_098_316_988_542_046e2,
    4.328_810_604_912_902_668_951e2,
    4.853_903_996_359_136_964_868e2,
    1.945_506_571_482_613_964_425e2,
];

/// π/4, π/2 and π as a double and the rest (`hi + lo` to about 107 bits).
const FRAC_PI_4_PARTS: [f64; 2] = [core::f64::consts::FRAC_PI_4, 3.061_616_997_868_383e-17];
const FRAC_PI_2_PARTS: [f64; 2] = [core::f64::consts::FRAC_PI_2, 6.123_233_995_736_766e-17];
const PI_PARTS: [f64; 2] = [core::f64::consts::PI, 1.224_646_799_147_353_2e-16];

/// Arc tangent, rad: `atan2(x, 1)`, so ±π/2 for ±∞ and NaN for NaN (through
/// `libm::atan2`).
#[inline]
pub fn atan(x: f64) -> f64 {
    atan2(x, 1.0)
}

/// `atan2(y, x)`, rad in [−π, π]: the angle of `|y|/|x|` or `|x|/|y|` (whichever is
/// at most 1) by the Cephes kernel, moved to its octant with π/2 and π in two parts;
/// `libm::atan2` where a magnitude is infinite or NaN or both are zero.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (libm::fabs(x), libm::fabs(y));
    let finite = ax < f64::INFINITY && ay < f64::INFINITY;
    if !(finite && (ax > 0.0 || ay > 0.0)) {
        return libm::atan2(y, x);
    }
    let steep = ay > ax;
    let t = if steep { ax / ay } else { ay / ax };
    let mut a = atan_unit(t);
    if steep {
        a = (FRAC_PI_2_PARTS[0] - a) + FRAC_PI_2_PARTS[1];
    }
    if x < 0.0 {
        a = (PI_PARTS[0] - a) + PI_PARTS[1];
    }
    if y.is_sign_negative() {
        -a
    } else {
        a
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
        fn neg(self) -> Dd {
            Dd(-self.0, -self.1)
        }
        fn sqrt(self) -> Dd {
            let s = self.0.sqrt();
            let r = self.add(Dd::of(s).mul(Dd::of(-s)));
            Dd::sum(s, r.0 / (2.0 * s))
        }
    }

    /// tanh(x) = sinh(x) / cosh(x), both by their power series in double-double
    /// (|x| ≤ 20: the 130th term is below 1e-32 of the sum; odd in x).
    fn tanh_exact(x: f64) -> f64 {
        let a = x.abs();
        let (mut term, mut sinh, mut cosh) = (Dd::of(1.0), Dd::of(0.0), Dd::of(1.0));
        for n in 1..=130u32 {
            term = term.mul(Dd::of(a)).div(Dd::of(f64::from(n)));
            if n % 2 == 1 {
                sinh = sinh.add(term);
            } else {
                cosh = cosh.add(term);
            }
        }
        let t = sinh.div(cosh);
        (t.0 + t.1).copysign(x)
    }

    /// `(sin x, cos x)` in double-double: x reduced by π/2 in three parts (to about
    /// 160 bits; not the constant under test), then the power series at r.
    fn sin_cos_exact(x: f64) -> (Dd, Dd) {
        const HALF_PI: [f64; 3] = [
            core::f64::consts::FRAC_PI_2,
            6.123233995736766e-17,
            -1.4973849048591698e-33,
        ];
        let k = (x / HALF_PI[0]).round();
        let mut r = Dd::of(x);
        for part in HALF_PI {
            r = r.add(Dd::of(k).mul(Dd::of(-part)));
        }
        let (mut term, mut sin, mut cos) = (Dd::of(1.0), Dd::of(0.0), Dd::of(1.0));
        for n in 1..=40u32 {
            term = term.mul(r).div(Dd::of(f64::from(n)));
            let signed = if n % 4 < 2 { term } else { term.neg() };
            if n % 2 == 1 {
                sin = sin.add(signed);
            } else {
                cos = cos.add(signed);
            }
        }
        match (k as i64).rem_euclid(4) {
            0 => (sin, cos),
            1 => (cos, sin.neg()),
            2 => (sin.neg(), cos.neg()),
            _ => (cos.neg(), sin),
        }
    }

    /// `atan2(y, x)`: libm's angle θ₀, corrected by one Newton step on
    /// `y cos θ − x sin θ = 0` in double-double (its error is below 1e-30).
    fn atan2_exact(y: f64, x: f64) -> f64 {
        let t0 = libm::atan2(y, x);
        let (s, c) = sin_cos_exact(t0);
        let (x, y) = (Dd::of(x), Dd::of(y));
        let num = y.mul(c).add(x.mul(s).neg());
        let den = x.mul(c).add(y.mul(s));
        let d = num.div(den);
        let t = Dd::of(t0).add(d);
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

    /// e^v in double-double by its power series (0 ≤ v ≤ 40: 160 terms).
    fn exp_exact(v: f64) -> f64 {
        let (mut term, mut sum) = (Dd::of(1.0), Dd::of(1.0));
        for n in 1..=160u32 {
            term = term.mul(Dd::of(v)).div(Dd::of(f64::from(n)));
            sum = sum.add(term);
        }
        sum.0 + sum.1
    }

    /// The worst error of `ours` over `points` against `exact`, in ulps, where it is,
    /// and the worst of `theirs` (`libm`) on the same points; printed, and `ours`
    /// asserted within `bound`. Each function gives its results as an array. Returns
    /// the share of points at which a result of `ours` is not the correctly rounded
    /// one (more than half an ulp off).
    fn check<P: Copy + core::fmt::Debug, const N: usize>(
        what: &str,
        points: impl Iterator<Item = P>,
        ours: impl Fn(P) -> [f64; N],
        theirs: impl Fn(P) -> [f64; N],
        exact: impl Fn(P) -> [f64; N],
        bound: f64,
    ) -> f64 {
        let (mut worst, mut at, mut libm_worst) = (0.0f64, None, 0.0f64);
        let (mut n, mut misrounded) = (0u32, 0u32);
        for p in points {
            let e = exact(p);
            let err = |got: [f64; N]| (0..N).map(|i| ulps(got[i], e[i])).fold(0.0, f64::max);
            let u = err(ours(p));
            if u > worst {
                (worst, at) = (u, Some(p));
            }
            n += 1;
            misrounded += u32::from(u > 0.5);
            libm_worst = libm_worst.max(err(theirs(p)));
        }
        let share = f64::from(misrounded) / f64::from(n.max(1));
        std::println!(
            "{what}: {worst:.2} ulp at {at:?} (libm {libm_worst:.2} ulp), {share:.4} misrounded"
        );
        assert!(worst <= bound, "{what}: {worst} ulp at {at:?}");
        share
    }

    #[test]
    fn exp_moderate_is_within_one_ulp_of_exact() {
        let points = grid(0.0, 40.0, 100_000);
        let (ours, theirs) = (|v| [exp_moderate(v)], |v| [libm::exp(v)]);
        check(
            "exp (tanh's)",
            points,
            ours,
            theirs,
            |v| [exp_exact(v)],
            1.0,
        );
        assert_eq!(exp_moderate(0.0), 1.0);
    }

    #[test]
    fn tanh_is_within_one_ulp_of_exact_below_the_edge_two_above() {
        let small = grid(-0.625, 0.625, 100_000).chain(grid(1e-300, 1e-3, 5_000));
        let large = grid(0.625, 20.0, 100_000).chain(grid(-20.0, -0.625, 20_000));
        let (ours, theirs, exact) = (|x| [tanh(x)], |x| [libm::tanh(x)], |x| [tanh_exact(x)]);
        let small = small.filter(|x: &f64| x.abs() < TANH_RATIONAL);
        check("tanh, |x| < 0.625", small, ours, theirs, exact, 1.0);
        check("tanh, 0.625 ≤ |x| ≤ 20", large, ours, theirs, exact, 2.0);
    }

    #[test]
    fn tanh_special_values_and_edge() {
        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert_eq!(tanh(5e-324), 5e-324);
        assert_eq!(tanh(19.5), 1.0);
        // The first ±1 is the correctly rounded result, and the last below it too.
        assert_eq!(tanh(TANH_ONE), 1.0);
        assert_eq!(tanh(TANH_ONE.next_down()), tanh_exact(TANH_ONE.next_down()));
        assert_eq!(tanh(-400.0), -1.0);
        assert_eq!(tanh(f64::MAX), 1.0);
        // At the edge the exponential form answers (the rational differs there).
        let edge = 1.0 - 2.0 / (exp_moderate(2.0 * TANH_RATIONAL) + 1.0);
        assert_eq!(tanh(TANH_RATIONAL).to_bits(), edge.to_bits());
        let z = TANH_RATIONAL * TANH_RATIONAL;
        let p = (TANH_P[0] * z + TANH_P[1]) * z + TANH_P[2];
        let q = ((z + TANH_Q[0]) * z + TANH_Q[1]) * z + TANH_Q[2];
        assert_ne!(edge, TANH_RATIONAL + TANH_RATIONAL * z * (p / q));
        // The two sides of the edge, and odd on both.
        for x in [TANH_RATIONAL.next_down(), TANH_RATIONAL] {
            assert!(ulps(tanh(x), tanh_exact(x)) <= 2.0, "{x}");
            assert_eq!(tanh(-x), -tanh(x));
        }
    }

    #[test]
    fn sin_cos_is_within_one_ulp_of_exact() {
        let near_zeros = (-6..=6).flat_map(|k| {
            let m = f64::from(k) * core::f64::consts::FRAC_PI_2;
            [m, m.next_up(), m.next_down(), m + 1e-9, m - 1e-7]
        });
        let xs = grid(-10.0, 10.0, 200_000)
            .chain(grid(1e-12, 1e-6, 2_000))
            .chain(grid(-1e4, 1e4, 20_000))
            .chain(near_zeros);
        let exact = |x| {
            let (s, c) = sin_cos_exact(x);
            [s.0 + s.1, c.0 + c.1]
        };
        let (ours, theirs) = (|x| sin_cos(x).into(), |x| libm::sincos(x).into());
        let share = check("sin_cos, |x| ≤ 1e4", xs, ours, theirs, exact, 1.0);
        // Most results are correctly rounded, not merely within 1 ulp (measured 6.4 %
        // of the pairs are not): a kernel that loses the compensation of `1 − z/2`
        // keeps within 1 ulp but misrounds 15 %.
        assert!(share < 0.1, "sin_cos: {share} misrounded");
    }

    #[test]
    fn sin_cos_special_values_and_far_arguments() {
        for x in [0.0, -0.0, 5e-324, -1e-300, 1e-10] {
            let (s, c) = sin_cos(x);
            assert_eq!((s.to_bits(), c), (x.to_bits(), 1.0), "{x}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        // Past the reduction's limit libm answers, and both agree near it.
        for x in [1e6, 1e6f64.next_up(), -3e7, 1e300] {
            assert_eq!(sin_cos(x), libm::sincos(x), "{x}");
        }
        let x = 1e6f64.next_down();
        let ((s, c), (ls, lc)) = (sin_cos(x), libm::sincos(x));
        assert!(ulps(s, ls) <= 1.0 && ulps(c, lc) <= 1.0);
    }

    #[test]
    fn atan2_is_within_two_ulp_of_exact() {
        let mut next = spread(0x2545_f491_4f6c_dd1d);
        let unit = grid(-1.0, 1.0, 600).collect::<std::vec::Vec<_>>();
        let pairs = (0..100_000)
            .map(|_| (next(), next()))
            .chain(unit.iter().flat_map(|&y| unit.iter().map(move |&x| (y, x))))
            .filter(|&(y, x)| x != 0.0 || y != 0.0);
        let ours = |(y, x)| [atan2(y, x)];
        let theirs = |(y, x)| [libm::atan2(y, x)];
        check(
            "atan2",
            pairs,
            ours,
            theirs,
            |(y, x)| [atan2_exact(y, x)],
            2.0,
        );
        let (ours, theirs, exact) = (
            |x| [atan(x)],
            |x| [libm::atan(x)],
            |x| [atan2_exact(x, 1.0)],
        );
        check("atan", grid(-50.0, 50.0, 100_000), ours, theirs, exact, 2.0);
        // On the kernel's own interval most results are correctly rounded (measured,
        // 5.3 % are not): subtracting π/4's low part instead of adding it keeps within
        // 2 ulp but misrounds 21 %.
        let share = check(
            "atan, [0, 1]",
            grid(0.0, 1.0, 100_000),
            ours,
            theirs,
            exact,
            2.0,
        );
        assert!(share < 0.1, "atan: {share} misrounded");
    }

    #[test]
    fn atan2_signs_zeros_and_infinities_as_libm() {
        let v = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-300,
            -2.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for y in v {
            for x in v {
                let (got, want) = (atan2(y, x), libm::atan2(y, x));
                let close = got.to_bits() == want.to_bits() || ulps(got, want) <= 1.0;
                assert!(
                    close && got.is_sign_negative() == want.is_sign_negative(),
                    "{y} {x}"
                );
            }
        }
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
        assert_eq!(atan(f64::INFINITY), core::f64::consts::FRAC_PI_2);
        assert_eq!(atan(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(atan(f64::NAN).is_nan());
    }

    #[test]
    fn hypot_is_within_one_ulp_of_exact() {
        let mut next = spread(0x9e37_79b9_7f4a_7c15);
        let pairs = (0..200_000).map(|_| (next(), next()));
        let (ours, theirs) = (|(x, y)| [hypot(x, y)], |(x, y)| [libm::hypot(x, y)]);
        check(
            "hypot",
            pairs,
            ours,
            theirs,
            |(x, y)| [hypot_exact(x, y)],
            1.0,
        );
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

    /// On the diagonals |y| = |x| the angle is ±π/4 or ±3π/4, correctly rounded (as
    /// `libm::atan2` gives them): the steep branch would compute π/2 − π/4 instead.
    #[test]
    fn atan2_on_the_diagonals_is_an_odd_multiple_of_a_quarter_pi() {
        let three_quarters = 2.356_194_490_192_345;
        for y in grid(1e-3, 1e3, 20_000).chain([f64::MIN_POSITIVE, 1e300]) {
            for (yy, xx, want) in [
                (y, y, core::f64::consts::FRAC_PI_4),
                (-y, y, -core::f64::consts::FRAC_PI_4),
                (y, -y, three_quarters),
                (-y, -y, -three_quarters),
            ] {
                assert_eq!(atan2(yy, xx).to_bits(), want.to_bits(), "({yy:e}, {xx:e})");
                assert_eq!(libm::atan2(yy, xx).to_bits(), want.to_bits());
            }
        }
    }

    /// Inside its open interval `hypot` is `sqrt(x² + y²)` bit for bit, which on
    /// these points rounds differently from `libm::hypot` now and then, so a wrong
    /// interval shows; on its ends it is `libm::hypot`, on pairs whose `x² + y²` is
    /// an end exactly and whose two results differ (found by a search, kept as bits).
    #[test]
    fn hypot_is_the_plain_formula_inside_its_interval_only() {
        let mut next = spread(0x2545_f491_4f6c_dd1d);
        let (mut inside, mut differ) = (0, 0);
        for _ in 0..20_000 {
            let (x, y) = (next(), next());
            let s = x * x + y * y;
            if !(s > 1e-280 && s < 1e280) {
                continue;
            }
            inside += 1;
            assert_eq!(
                hypot(x, y).to_bits(),
                libm::sqrt(s).to_bits(),
                "{x:e}, {y:e}"
            );
            differ += usize::from(libm::hypot(x, y) != libm::sqrt(s));
        }
        assert!(
            inside > 10_000 && differ > 100,
            "{inside} inside, {differ} differ"
        );
        for (x, y, end) in [
            (0x21d3_f446_860d_3935, 0x218f_f779_fd32_9cba, HYPOT_DIRECT.0),
            (0x5e09_a058_088c_c0dd, 0x5d90_66ac_2d5d_aec4, HYPOT_DIRECT.1),
        ] {
            let (x, y) = (f64::from_bits(x), f64::from_bits(y));
            assert_eq!(x * x + y * y, end);
            assert_ne!(libm::sqrt(end), libm::hypot(x, y));
            assert_eq!(hypot(x, y).to_bits(), libm::hypot(x, y).to_bits());
        }
    }
}
