//! Maximum error of the f32-native math (`comanip_core::fastmath`) against `f64`
//! `libm` evaluated at the same `f32` input, over each function's domain, and the
//! bounds documented in `fastmath.rs` / `docs/BENCHMARKS.md`.
//!
//! Run with `--nocapture` to print the measured table.

use comanip_core::fastmath as fm;

/// One ulp of the exact result `e` in f32 (spacing of f32 at |e|, min-normal floor).
fn ulp(e: f64) -> f64 {
    let a = e.abs().max(f64::from(f32::MIN_POSITIVE));
    let exp = a.log2().floor();
    2f64.powf(exp - 23.0)
}

#[derive(Default)]
struct Err {
    ulp: f64,
    abs: f64,
    at: f32,
}

impl Err {
    fn add(&mut self, x: f32, got: f32, want: f64) {
        if want.is_nan() {
            assert!(got.is_nan(), "x = {x:e}: got {got:e}, want NaN");
            return;
        }
        if want.is_infinite() {
            assert_eq!(f64::from(got), want, "x = {x:e}");
            return;
        }
        let d = (f64::from(got) - want).abs();
        let u = d / ulp(want);
        if u > self.ulp {
            self.ulp = u;
            self.at = x;
        }
        self.abs = self.abs.max(d);
    }
}

/// Deterministic inputs: a uniform grid over [lo, hi] plus log-spaced magnitudes.
fn inputs(lo: f32, hi: f32, n: usize) -> impl Iterator<Item = f32> {
    let grid = (0..=n).map(move |i| lo + (hi - lo) * (i as f32 / n as f32));
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let rand = (0..n).map(move |_| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let u = (s >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * u
    });
    grid.chain(rand)
}

fn report(name: &str, domain: &str, e: &Err, bound_ulp: f64, bound_abs: f64) {
    println!(
        "| {name} | {domain} | {:.2} ulp (at {:e}) | {:.1e} |",
        e.ulp, e.at, e.abs
    );
    assert!(
        e.ulp <= bound_ulp,
        "{name}: {:.2} ulp at {:e} > {bound_ulp}",
        e.ulp,
        e.at
    );
    assert!(
        e.abs <= bound_abs,
        "{name}: abs {:e} > {bound_abs:e}",
        e.abs
    );
}

const N: usize = 400_000;

#[test]
fn sin_cos_error() {
    let (mut es, mut ec, mut esn, mut ecn) = (
        Err::default(),
        Err::default(),
        Err::default(),
        Err::default(),
    );
    for x in inputs(-8192.0, 8192.0, N).chain(inputs(-7.0, 7.0, N)) {
        let (s, c) = fm::sin_cos(x);
        assert_eq!(s.to_bits(), fm::sin(x).to_bits());
        assert_eq!(c.to_bits(), fm::cos(x).to_bits());
        let (ws, wc) = (libm::sin(f64::from(x)), libm::cos(f64::from(x)));
        es.add(x, s, ws);
        ec.add(x, c, wc);
        // Relative error only where the result is not tiny (near zeros of sin/cos
        // the absolute error of the reduced argument dominates).
        if ws.abs() >= 1.0 / 64.0 {
            esn.add(x, s, ws);
        }
        if wc.abs() >= 1.0 / 64.0 {
            ecn.add(x, c, wc);
        }
    }
    report("sin", "|x| ≤ 8192, |sin| ≥ 2⁻⁶", &esn, 2.0, 1e-7);
    report("cos", "|x| ≤ 8192, |cos| ≥ 2⁻⁶", &ecn, 2.0, 1e-7);
    report("sin", "|x| ≤ 8192 (abs. error)", &es, f64::INFINITY, 1e-7);
    report("cos", "|x| ≤ 8192 (abs. error)", &ec, f64::INFINITY, 1e-7);
    assert!(fm::sin(f32::NAN).is_nan() && fm::cos(f32::INFINITY).is_nan());
    assert_eq!(fm::sin(0.0), 0.0);
    assert_eq!(fm::cos(0.0), 1.0);
}

#[test]
fn tan_error() {
    let mut e = Err::default();
    // The controller takes tan of steering angles, |δ| < π/2.
    for x in inputs(-1.5, 1.5, N).chain(inputs(-1.57, 1.57, N)) {
        e.add(x, fm::tan(x), libm::tan(f64::from(x)));
    }
    report("tan", "|x| ≤ 1.57", &e, 3.0, f64::INFINITY);
    // Over |x| ≤ 8192 the relative error is bounded where |tan| is not huge
    // (near the poles the absolute error of the reduced argument is amplified).
    let mut e = Err::default();
    for x in inputs(-8192.0, 8192.0, N) {
        let w = libm::tan(f64::from(x));
        if (1.0 / 64.0..=64.0).contains(&w.abs()) {
            e.add(x, fm::tan(x), w);
        }
    }
    report(
        "tan",
        "|x| ≤ 8192, 2⁻⁶ ≤ |tan| ≤ 64",
        &e,
        3.0,
        f64::INFINITY,
    );
}

#[test]
fn atan_atan2_error() {
    let mut e = Err::default();
    for x in inputs(-10.0, 10.0, N).chain(inputs(-1e6, 1e6, N)) {
        e.add(x, fm::atan(x), libm::atan(f64::from(x)));
    }
    for x in [f32::MAX, -f32::MAX, 1e-30, f32::INFINITY, f32::NEG_INFINITY] {
        e.add(x, fm::atan(x), libm::atan(f64::from(x)));
    }
    report("atan", "all f32", &e, 2.0, 2e-7);

    let mut e2 = Err::default();
    let ys: Vec<f32> = inputs(-3.0, 3.0, 600)
        .chain(inputs(-1e6, 1e6, 200))
        .collect();
    for &y in &ys {
        for &x in &ys {
            e2.add(y, fm::atan2(y, x), libm::atan2(f64::from(y), f64::from(x)));
        }
    }
    let sp = [0.0f32, -0.0, 1.0, -1.0, f32::INFINITY, f32::NEG_INFINITY];
    for &y in &sp {
        for &x in &sp {
            let (g, w) = (fm::atan2(y, x), libm::atan2(f64::from(y), f64::from(x)));
            // Signed zeros and the quadrant constants (within the rounding of π).
            assert!(
                (f64::from(g) - w).abs() <= 1.5e-7,
                "atan2({y}, {x}) = {g:e}"
            );
            assert_eq!(
                g.is_sign_negative(),
                w.is_sign_negative(),
                "atan2({y}, {x})"
            );
        }
    }
    report("atan2", "|y|, |x| ≤ 1e6", &e2, 3.5, 3e-7);
}

#[test]
fn tanh_error() {
    let mut e = Err::default();
    for x in inputs(-12.0, 12.0, N).chain(inputs(-1.0, 1.0, N)) {
        e.add(x, fm::tanh(x), libm::tanh(f64::from(x)));
    }
    for x in [
        1e-30f32,
        -1e-30,
        1e30,
        -1e30,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ] {
        e.add(x, fm::tanh(x), libm::tanh(f64::from(x)));
    }
    report("tanh", "all f32", &e, 3.0, 2e-7);
}

#[test]
fn sqrt_hypot_error() {
    let mut e = Err::default();
    let mut xs: Vec<f32> = inputs(0.0, 10.0, N).collect();
    // Log-spaced over the whole positive range, subnormals included.
    let mut b = 1u32;
    while b < 0x7f80_0000 {
        xs.push(f32::from_bits(b));
        b += 0x0000_1f3d;
    }
    for &x in &xs {
        e.add(x, fm::sqrt(x), libm::sqrt(f64::from(x)));
    }
    assert!(fm::sqrt(-1.0).is_nan());
    assert_eq!(fm::sqrt(0.0).to_bits(), 0.0f32.to_bits());
    assert_eq!(fm::sqrt(-0.0).to_bits(), (-0.0f32).to_bits());
    assert_eq!(fm::sqrt(f32::INFINITY), f32::INFINITY);
    report("sqrt", "all f32 ≥ 0", &e, 0.5, f64::INFINITY);

    let mut eh = Err::default();
    let vs: Vec<f32> = inputs(-5.0, 5.0, 700)
        .chain([1e30, -1e30, 1e-30, 3e-39, 1e20, 1e-20])
        .collect();
    for &x in &vs {
        for &y in &vs {
            eh.add(x, fm::hypot(x, y), libm::hypot(f64::from(x), f64::from(y)));
        }
    }
    report("hypot", "|x|, |y| ≤ 1e30", &eh, 2.0, f64::INFINITY);
}

#[test]
fn floor_exact() {
    for x in inputs(-1e7, 1e7, N).chain(inputs(-3.0, 3.0, N)).chain([
        0.0,
        -0.0,
        -0.5,
        0.5,
        -1.0,
        8_388_607.5,
        -8_388_607.5,
        1e30,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ]) {
        assert_eq!(
            fm::floor(x).to_bits(),
            libm::floorf(x).to_bits(),
            "floor({x})"
        );
    }
    assert!(fm::floor(f32::NAN).is_nan());
}
