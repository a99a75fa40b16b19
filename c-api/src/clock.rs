//! The step's time checks in `double` (DESIGN §11.4) with integer arithmetic where it
//! is exact: the Cortex-M4F has a single-precision FPU only, so every `double`
//! compare or subtraction is a soft-float call of 25–65 instructions. Comparisons
//! go through [`order_key`]; the watchdog's `t − timestamp > max_age` is decided by
//! a compare whenever that is provably equivalent (see [`stale`]) and
//! computed in `double` otherwise, so the verdicts are exactly those of the plain
//! `double` expressions.

use crate::comanip_status as S;
use crate::comanip_status;

/// Whether `x` is finite: the exponent field is not all ones (no float compare).
pub(crate) fn finite(x: f64) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    x.to_bits() & EXP != EXP
}

/// `a − b` in double, out of line: on the M4F a soft-float call (≈ 75 instructions)
/// that the optimiser would otherwise compute speculatively, on every step, for
/// branches that rarely need it (it takes a float subtraction for cheap).
#[inline(never)]
pub(crate) fn difference(a: f64, b: f64) -> f64 {
    a - b
}

/// Whether the target subtracts doubles in hardware (x86, AArch64, RISC-V with D):
/// there [`later_minus_earlier`] is the plain subtraction, cheaper than its integer
/// path; elsewhere (the Cortex-M4F's single-precision FPU) a double subtraction is a
/// soft-float call.
const HARD_DOUBLE: bool = cfg!(any(
    target_arch = "x86_64",
    target_arch = "x86",
    target_arch = "aarch64",
    all(
        any(target_arch = "riscv32", target_arch = "riscv64"),
        target_feature = "d"
    ),
));

/// `a − b` for `a > b`, bit for bit the double subtraction: the subtraction itself on
/// a target with hardware doubles, else [`later_minus_earlier_bits`].
#[inline(always)]
pub(crate) fn later_minus_earlier(a: f64, b: f64) -> f64 {
    if HARD_DOUBLE {
        a - b
    } else {
        later_minus_earlier_bits(a, b)
    }
}

/// `a − b` for `a > b`, bit for bit the double subtraction, without double arithmetic
/// when both are positive normal doubles of the same binade (a step's time and the
/// previous one's, but for a crossing of a power of two): their difference is then
/// exact (Sterbenz) and is the difference of their bit patterns times the binade's
/// unit in the last place, which integer operations normalise. Anything else takes
/// [`difference`].
#[inline(always)]
fn later_minus_earlier_bits(a: f64, b: f64) -> f64 {
    const FRACTION: u64 = (1 << 52) - 1;
    let (ab, bb) = (a.to_bits(), b.to_bits());
    let e = ab >> 52; // the sign bit included: 0 only for positive a
    if e == bb >> 52 && e != 0 && e < 0x7ff && ab > bb {
        let d = ab - bb; // 0 < d < 2^52: the difference in units of 2^(e − 1075)
        let shift = u64::from(d.leading_zeros() - 11); // brings d's top bit to bit 52
        if e > shift {
            // a normal double: exponent field e − shift, fraction the rest of d
            return f64::from_bits(((e - shift) << 52) | ((d << shift) & FRACTION));
        }
    }
    difference(a, b)
}

/// The rank of a non-NaN double in the ordered doubles, with −0 and +0 equal: for
/// non-NaN `a`, `b`, `a < b` ⇔ `order_key(a) < order_key(b)` (and so for `==`, `>`).
pub(crate) fn order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    let magnitude = bits & i64::MAX;
    let sign = bits >> 63; // 0 or -1
    (magnitude ^ sign) - sign
}

/// The previous-timestamp key of a robot that has none (after init or rearm): no
/// timestamp is older.
pub(crate) const NO_PREVIOUS: i64 = i64::MIN;

/// A step time (s) with its [`order_key`], kept from one successful step for the
/// next one's check (the key computed once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Stamp {
    /// The time, s.
    pub(crate) t: f64,
    /// `order_key(t)`.
    pub(crate) key: i64,
}

impl Stamp {
    /// The stamp of a non-NaN time `t` (s).
    pub(crate) fn of(t: f64) -> Self {
        Stamp {
            t,
            key: order_key(t),
        }
    }
}

/// A step time `t` checked against the previous successful step's, with what the
/// measurements' checks share.
pub(crate) struct StepClock {
    t: f64,
    key: i64,
    max_age: f64,
    /// Timestamps whose key is at least this are fresh without a subtraction: the
    /// previous step's key when its own age `t − last_t` is within `max_age` and
    /// `last_t` is not below −0 (so the key is at least 0), else `i64::MAX` (above
    /// every finite key: no shortcut).
    fresh_from: i64,
    /// `t − last_t` when `t > last_t`.
    since_last: Option<f64>,
}

impl StepClock {
    /// Checks `t` (s): `COMANIP_NON_FINITE`, or `COMANIP_TIME_BACKWARDS` when it is
    /// earlier than `last`, the previous successful step's time ([`StepClock::stamp`];
    /// `None` after init or rearm). `max_age` (s, > 0, may be infinite) is the
    /// watchdog's age.
    #[inline(always)]
    pub(crate) fn new(t: f64, last: Option<Stamp>, max_age: f64) -> Result<Self, comanip_status> {
        if !finite(t) {
            return Err(S::COMANIP_NON_FINITE);
        }
        let key = order_key(t);
        let mut clock = StepClock {
            t,
            key,
            max_age,
            fresh_from: i64::MAX,
            since_last: None,
        };
        if let Some(Stamp {
            t: last_t,
            key: last_key,
        }) = last
        {
            if key < last_key {
                return Err(S::COMANIP_TIME_BACKWARDS);
            }
            clock.since_last = (key > last_key).then(|| later_minus_earlier(t, last_t));
            // No time since the previous step is within any `max_age` (> 0); both
            // positive, they order as their bit patterns.
            let fresh = clock
                .since_last
                .is_none_or(|since| since.to_bits() <= max_age.to_bits());
            if fresh && last_key >= 0 {
                clock.fresh_from = last_key;
            }
        }
        Ok(clock)
    }

    /// The step time with its key: the next step's `last` once this one succeeds.
    pub(crate) fn stamp(&self) -> Stamp {
        Stamp {
            t: self.t,
            key: self.key,
        }
    }

    /// The time since the previous step (s, exact to double rounding), if `t` is
    /// later than it.
    pub(crate) fn since_last(&self) -> Option<f64> {
        self.since_last
    }

    /// Checks one measurement's timestamp `ts` (s) given the [`order_key`] of the same
    /// robot's timestamp in the previous successful step ([`NO_PREVIOUS`] after init
    /// or rearm), in order: `COMANIP_NON_FINITE`, `COMANIP_TIMESTAMP_AHEAD` (`ts > t`),
    /// `COMANIP_STALE_MEASUREMENT` (`t − ts > max_age`), `COMANIP_OLDER_MEASUREMENT`
    /// (`ts < previous`). Returns the key of `ts`, the next step's `previous`.
    ///
    /// A timestamp between the previous step's time and `t`, and not older than
    /// `previous`, passes every check on its bit pattern alone: `fresh_from` is 0 or
    /// more, so a pattern at least that is a non-negative double's, whose key is the
    /// pattern, and at most `t`'s key it is finite and not ahead; at least
    /// `fresh_from` it is fresh. Every other timestamp takes [`check_in_full`].
    ///
    /// `threshold` keeps `t − max_age` for the step's other robots once a check has
    /// needed it (`None` at the start of a step), where it is a soft-float subtraction
    /// (the M4F); with hardware doubles ([`HARD_DOUBLE`]) it is one instruction, done
    /// each time.
    #[inline(always)]
    pub(crate) fn check(
        &self,
        ts: f64,
        previous: i64,
        threshold: &mut Option<f64>,
    ) -> Result<i64, comanip_status> {
        let bits = ts.to_bits() as i64;
        if bits >= self.fresh_from && bits <= self.key && bits >= previous {
            return Ok(bits);
        }
        // The fields as scalars, in registers: a call given `&self` would keep the
        // whole clock in memory for every robot's fast path too.
        check_in_full(
            self.t,
            self.max_age,
            self.fresh_from,
            ts,
            previous,
            threshold,
        )
    }
}

/// [`StepClock::check`]'s checks one by one, in their order, for the clock of step
/// time `t` with its `max_age` and `fresh_from`.
#[inline(never)]
fn check_in_full(
    t: f64,
    max_age: f64,
    fresh_from: i64,
    ts: f64,
    previous: i64,
    threshold: &mut Option<f64>,
) -> Result<i64, comanip_status> {
    if !finite(ts) {
        return Err(S::COMANIP_NON_FINITE);
    }
    let key = order_key(ts);
    if key > order_key(t) {
        return Err(S::COMANIP_TIMESTAMP_AHEAD);
    }
    if stale(t, max_age, fresh_from, ts, key, threshold) {
        return Err(S::COMANIP_STALE_MEASUREMENT);
    }
    if key < previous {
        return Err(S::COMANIP_OLDER_MEASUREMENT);
    }
    Ok(key)
}

/// `t − ts > max_age` in double for `ts ≤ t` (key `key`). Rounding is monotone, so a
/// timestamp whose key is at least `fresh_from` (no earlier than the previous step,
/// whose own age `t − last_t` is within `max_age`) is fresh; and `t − max_age` rounds
/// to a double below the next double above the exact `t − max_age`, so `ts` above
/// that rounded threshold (computed once per step without hardware doubles, kept in
/// `threshold`) is fresh too.
/// Only timestamps at or below the threshold pay for the subtraction `t − ts`.
fn stale(
    t: f64,
    max_age: f64,
    fresh_from: i64,
    ts: f64,
    key: i64,
    threshold: &mut Option<f64>,
) -> bool {
    if key >= fresh_from {
        return false;
    }
    let threshold = match HARD_DOUBLE {
        true => t - max_age,
        false => *threshold.get_or_insert_with(|| difference(t, max_age)),
    };
    key <= order_key(threshold) && difference(t, ts) > max_age
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Doubles around the interesting places: zeros, subnormals, binade edges,
    /// large uptimes, and the infinities' neighbours.
    fn samples() -> std::vec::Vec<f64> {
        let mut v = std::vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            1.0,
            0.1,
            0.25,
            2.0,
            1e7,
            86_400.0 * 365.0,
            f64::MAX,
        ];
        for x in v.clone() {
            v.extend([-x, x.next_up(), x.next_down(), x * 1.5, x + 0.1]);
        }
        v
    }

    #[test]
    fn keys_order_like_doubles() {
        let s = samples();
        for &a in &s {
            for &b in &s {
                let (ka, kb) = (order_key(a), order_key(b));
                assert_eq!(a < b, ka < kb, "{a:e} < {b:e}");
                assert_eq!(a == b, ka == kb, "{a:e} == {b:e}");
            }
        }
        assert_eq!(order_key(5e-324) - order_key(-5e-324), 2);
    }

    #[test]
    fn finite_is_is_finite() {
        for x in samples()
            .into_iter()
            .chain([f64::INFINITY, -f64::INFINITY, f64::NAN])
        {
            assert_eq!(finite(x), x.is_finite(), "{x:e}");
        }
    }

    /// The plain double expressions the clock must reproduce.
    fn reference(
        t: f64,
        last: Option<f64>,
        ts: f64,
        prev: Option<f64>,
        age: f64,
    ) -> comanip_status {
        if !t.is_finite() {
            return S::COMANIP_NON_FINITE;
        }
        if last.is_some_and(|l| t < l) {
            return S::COMANIP_TIME_BACKWARDS;
        }
        if !ts.is_finite() {
            return S::COMANIP_NON_FINITE;
        }
        if ts > t {
            return S::COMANIP_TIMESTAMP_AHEAD;
        }
        if t - ts > age {
            return S::COMANIP_STALE_MEASUREMENT;
        }
        if prev.is_some_and(|p| ts < p) {
            return S::COMANIP_OLDER_MEASUREMENT;
        }
        S::COMANIP_OK
    }

    fn clock(t: f64, last: Option<f64>, ts: f64, prev: Option<f64>, age: f64) -> comanip_status {
        let prev = prev.map_or(NO_PREVIOUS, order_key);
        match StepClock::new(t, last.map(Stamp::of), age).and_then(|c| c.check(ts, prev, &mut None))
        {
            Ok(key) => {
                assert_eq!(key, order_key(ts));
                S::COMANIP_OK
            }
            Err(e) => e,
        }
    }

    #[test]
    fn verdicts_equal_the_double_expressions() {
        let mut times = samples();
        times.extend([f64::NAN, f64::INFINITY]);
        let ages = [0.1, 0.25, 1.0, 5e-324, 1e300, f64::INFINITY];
        let mut n = 0;
        for &t in &times {
            for &age in &ages {
                // timestamps just around the watchdog's boundary, and the samples
                let edge = t - age;
                let mut ts: std::vec::Vec<f64> = times.clone();
                let mut x = edge;
                for _ in 0..4 {
                    ts.extend([x, -x]);
                    x = x.next_down();
                }
                x = edge;
                for _ in 0..4 {
                    x = x.next_up();
                    ts.push(x);
                }
                for &last in &[None, Some(t), Some(edge), Some(t.next_down()), Some(0.0)] {
                    for &s in &ts {
                        for prev in [None, Some(s), Some(s.next_up()), last] {
                            assert_eq!(
                                clock(t, last, s, prev, age),
                                reference(t, last, s, prev, age),
                                "t {t:e} last {last:?} ts {s:e} prev {prev:?} age {age:e}"
                            );
                            n += 1;
                        }
                    }
                }
            }
        }
        assert!(n > 100_000, "{n}");
    }

    #[test]
    fn later_minus_earlier_is_the_double_subtraction() {
        let mut s = samples();
        // same binades at every scale, a step's worth apart, and their crossings
        for k in -1074..1024 {
            let x = 2f64.powi(k);
            s.extend([x, x.next_up(), x.next_down(), x * 1.75, x * 1.0001]);
        }
        s.extend([1e7 + 0.01, 1e7 + 0.02, 3.0, 3.5, 4.0 - 1e-9]);
        let mut n = 0;
        for &a in &s {
            for &b in &s {
                if a > b {
                    let (got, want) = (later_minus_earlier_bits(a, b), a - b);
                    assert_eq!(got.to_bits(), want.to_bits(), "{a:e} - {b:e}");
                    n += 1;
                }
            }
        }
        assert!(n > 10_000_000, "{n}");
    }

    #[test]
    fn the_period_is_the_double_difference() {
        let c = StepClock::new(1e7 + 0.01, Some(Stamp::of(1e7)), 0.1).unwrap();
        assert_eq!(c.since_last(), Some((1e7 + 0.01) - 1e7));
        let c = StepClock::new(3.0, Some(Stamp::of(3.0)), 0.1).unwrap();
        assert_eq!(c.since_last(), None);
        assert!(StepClock::new(3.0, None, 0.1)
            .unwrap()
            .since_last()
            .is_none());
    }
}
