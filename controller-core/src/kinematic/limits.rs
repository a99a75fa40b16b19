//! The robust mode's limits (DESIGN §4.5.5): joint ranges, velocity and
//! acceleration limits of one robot for one control period.
//!
//! 1. **Joint ranges** ([`joint_ranges`]): a joint whose rate would carry it past a
//!    bound within the period — or faster than it can brake before the bound, given
//!    its acceleration limit — is held at the largest admissible rate and the other
//!    inputs are re-solved for what that refuses (like the car-like yaw clamp).
//! 2. **Velocity limits** ([`scale_to_limits`]): one common factor per robot scales
//!    `v` so that every input is within its limit, keeping the direction of `v`.
//! 3. **Acceleration limits** ([`limit_change`]): one common factor per robot scales
//!    the change from the previous command, so that no input changes by more than its
//!    limit times the period, keeping the direction of the change.
//! 4. A last clamp ([`clamp_to_window`]) keeps every input within all its bounds to
//!    the last bit.

use super::solve::Problem;
use crate::config::{ControlConfig, RobotConfig, JOINTS, MAX_ARMS};
use crate::linalg::{at, put};
use crate::robot::{RobotCommand, RobotState, MAX_INPUTS};
use crate::scalar::Real;
use crate::status::Status;
use nalgebra::SVector;

/// One period's bounds on each input of a robot's velocity vector
/// `v = [v_p; q̇_arm1; q̇_arm2]` (m/s, rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window<T> {
    /// Velocity limit: `|v_c| ≤ speed[c]`.
    pub speed: [T; MAX_INPUTS],
    /// Joint-range bounds (`None`: the robot has no joint range, and the range passes
    /// are skipped).
    pub range: Option<Ranges<T>>,
    /// Acceleration limits (`None`: the robot has none, and the change pass is
    /// skipped).
    pub change: Option<Changes<T>>,
}

/// A robot's joint-range bounds for one period: `lo[c] ≤ v_c ≤ hi[c]` (m/s, rad/s;
/// ∓∞ for platform inputs and unbounded joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ranges<T> {
    /// Lower bounds.
    pub lo: [T; MAX_INPUTS],
    /// Upper bounds.
    pub hi: [T; MAX_INPUTS],
}

/// A robot's acceleration limits for one period: `|v_c − prev[c]| ≤ max[c]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Changes<T> {
    /// The previous command, as a velocity vector.
    pub prev: [T; MAX_INPUTS],
    /// Largest change from `prev`: acceleration limit × period (∞: none).
    pub max: [T; MAX_INPUTS],
}

/// The velocity vector `[u, (u_lat,) ω, q̇…]` of a robot's command, zero past the
/// robot's inputs: one array literal per platform and arm count (no zero fill and
/// scatter on every step).
pub fn vector_of<T: Real>(rc: &RobotConfig<T>, cmd: &RobotCommand<T>) -> [T; MAX_INPUTS] {
    let z = T::ZERO;
    let (u, l, w) = (cmd.u, cmd.u_lat, cmd.omega);
    let [a, b] = &cmd.dq;
    match (rc.platform.inputs() == 3, rc.n_arms.min(MAX_ARMS)) {
        (true, 2) => [u, l, w, a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]],
        (true, 1) => [u, l, w, a[0], a[1], a[2], a[3], z, z, z, z],
        (true, _) => [u, l, w, z, z, z, z, z, z, z, z],
        (false, 2) => [u, w, a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], z],
        (false, 1) => [u, w, a[0], a[1], a[2], a[3], z, z, z, z, z],
        (false, _) => [u, w, z, z, z, z, z, z, z, z, z],
    }
}

/// The largest speed towards a bound `d` away (m or rad) from which braking by `a·dt`
/// each period of `dt` still stops before it (∞ `a`: `d/dt`, no overshoot within the
/// period). Braking from `v` covers `dt·Σ_{j=0..n} (v − j·a·dt)`, `n = ⌊v/(a·dt)⌋`;
/// the speed whose braking distance is exactly `d` is found in closed form, so that
/// a joint commanded at this bound can always decelerate at its limit and stop on
/// the bound: one period later the bound is exactly `a·dt` lower.
fn braking_speed<T: Real>(d: T, a: T, dt: T) -> T {
    if !Real::is_finite(a) || !Real::is_finite(d) {
        return d / dt;
    }
    let ad = a * dt;
    // distance in units of a·dt²; n(n+1)/2 ≤ big_d < (n+1)(n+2)/2
    let big_d = d / (ad * dt);
    let n = ((Real::sqrt(T::of(8.0) * big_d + T::ONE) - T::ONE) * T::HALF).floor();
    ad * (big_d / (n + T::ONE) + T::HALF * n)
}

/// The rate bounds `[lo, hi]` of a joint at `q` with range `[q_min, q_max]` and
/// acceleration limit `a` for one period `dt`: no rate it cannot brake from before the
/// bound (which includes no overshoot within the period); outside its range, no rate
/// outwards.
fn joint_rate_bounds<T: Real>(q: T, q_min: T, q_max: T, a: T, dt: T) -> (T, T) {
    let bound = |d: T| {
        if d > T::ZERO {
            braking_speed(d, a, dt)
        } else {
            T::ZERO
        }
    };
    (-bound(q - q_min), bound(q_max - q))
}

/// The platform's speed limit (|u|, |u_lat|, m/s) and yaw-rate limit (|ω|, rad/s):
/// the robot's own, else the fleet's `[control]` ones.
pub fn platform_speed_limits<T: Real>(control: &ControlConfig<T>, rc: &RobotConfig<T>) -> (T, T) {
    (
        own_or_fleet(rc.max_speed, control.max_speed),
        own_or_fleet(rc.max_yaw_rate, control.max_yaw_rate),
    )
}

/// A robot's own limit `own` where it sets one (finite), else the fleet's `fleet`.
fn own_or_fleet<T: Real>(own: T, fleet: T) -> T {
    if Real::is_finite(own) {
        own
    } else {
        fleet
    }
}

/// A robot's velocity limits and which of its limit passes apply, from its
/// configuration and the fleet's `[control]` limits only: a controller computes them
/// once ([`Rates::of`], again on a retune) instead of every period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rates<T> {
    /// Velocity limit of each input of `v = [v_p; q̇_arm1; q̇_arm2]` (m/s, rad/s; ∞
    /// past the robot's inputs): the robot's own, else the fleet's.
    pub speed: [T; MAX_INPUTS],
    /// [`RobotConfig::has_joint_ranges`]: the joint-range passes apply.
    pub ranged: bool,
    /// [`RobotConfig::has_accel_limits`]: the acceleration-limit pass applies.
    pub changing: bool,
}

impl<T: Real> Rates<T> {
    /// The rates of robot `rc` under the fleet's `[control]` limits `control`.
    ///
    /// ```
    /// use comanip_core::kinematic::limits::Rates;
    /// use comanip_core::{ArmConfig, ControlConfig, Platform, RobotConfig};
    ///
    /// let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
    /// let mut rc = RobotConfig::new(Platform::Unicycle, 0.3, [0.0; 3], arm);
    /// rc.max_speed = 0.5; // the robot's own; the others are the fleet's
    /// let r = Rates::of(&ControlConfig::<f64>::default(), &rc);
    /// assert_eq!(&r.speed[..6], &[0.5, 3.0, 3.0, 3.0, 3.0, 3.0]);
    /// assert!(r.speed[6].is_infinite() && !r.ranged && !r.changing);
    /// ```
    pub fn of(control: &ControlConfig<T>, rc: &RobotConfig<T>) -> Self {
        let mut speed = [T::of(f64::INFINITY); MAX_INPUTS];
        let p = rc.platform.inputs();
        let (max_speed, max_yaw_rate) = platform_speed_limits(control, rc);
        for c in 0..p {
            put_at(
                &mut speed,
                c,
                if c == p - 1 { max_yaw_rate } else { max_speed },
            );
        }
        for (a, arm) in rc.arms().iter().enumerate() {
            for (k, dq_max) in arm.dq_max.iter().enumerate() {
                put_at(
                    &mut speed,
                    p + JOINTS * a + k,
                    own_or_fleet(*dq_max, control.max_joint_rate),
                );
            }
        }
        Rates {
            speed,
            ranged: rc.has_joint_ranges(),
            changing: rc.has_accel_limits(),
        }
    }
}

impl<T: Real> Window<T> {
    /// The bounds of robot `rc`, whose [`Rates`] are `rates`, at state `st` for a period
    /// `dt` (s) after command `prev`: [`Window::of_speeds`], then [`Window::limit`].
    pub fn new(
        rates: &Rates<T>,
        rc: &RobotConfig<T>,
        st: &RobotState<T>,
        prev: &RobotCommand<T>,
        dt: T,
    ) -> Self {
        let mut w = Self::of_speeds(rates);
        w.limit(rates, rc, st, prev, dt);
        w
    }

    /// The speed limits of `rates` only. With [`Window::limit`] on the caller's own
    /// variable, the window is built where it is used, not copied there (≈ 230 B per
    /// robot and step on an MCU).
    pub fn of_speeds(rates: &Rates<T>) -> Self {
        Window {
            speed: rates.speed,
            range: None,
            change: None,
        }
    }

    /// Sets the joint ranges and acceleration limits of robot `rc` at state `st` for a
    /// period `dt` (s) after command `prev`, for a robot that has them ([`Rates`]), on a
    /// [`Window::of_speeds`] window of the same `rates`. Each is built where it is kept.
    pub fn limit(
        &mut self,
        rates: &Rates<T>,
        rc: &RobotConfig<T>,
        st: &RobotState<T>,
        prev: &RobotCommand<T>,
        dt: T,
    ) {
        if rates.ranged {
            self.range.insert(Ranges::open()).bound_joints(rc, st, dt);
        }
        if rates.changing {
            self.change
                .insert(Changes::unlimited(vector_of(rc, prev)))
                .limit(rc, dt);
        }
    }

    fn get(v: &[T; MAX_INPUTS], c: usize) -> T {
        v.get(c).copied().unwrap_or(T::ZERO)
    }

    /// The tightest bounds on input `c`: velocity, range and change limits together.
    /// When they do not overlap (a state outside the braking envelope), the range wins
    /// over the change limit: a joint never moves past its range.
    pub fn bounds(&self, c: usize) -> (T, T) {
        let s = Self::get(&self.speed, c);
        let (mut lo, mut hi) = (-s, s);
        if let Some(r) = &self.range {
            lo = lo.max_of(Self::get(&r.lo, c));
            hi = hi.min_of(Self::get(&r.hi, c));
        }
        if let Some(ch) = &self.change {
            let (pv, dc) = (Self::get(&ch.prev, c), Self::get(&ch.max, c));
            let (clo, chi) = (lo.max_of(pv - dc), hi.min_of(pv + dc));
            if clo <= chi {
                return (clo, chi);
            }
        }
        (lo, hi)
    }
}

impl<T: Real> Ranges<T> {
    /// Bounds that bound nothing (∓∞).
    pub fn open() -> Self {
        let inf = T::of(f64::INFINITY);
        Ranges {
            lo: [-inf; MAX_INPUTS],
            hi: [inf; MAX_INPUTS],
        }
    }

    /// Sets the bounds of every joint of robot `rc` at state `st` for a period `dt` (s).
    fn bound_joints(&mut self, rc: &RobotConfig<T>, st: &RobotState<T>, dt: T) {
        let p = rc.platform.inputs();
        for (a, (arm, q)) in rc.arms().iter().zip(st.q.iter()).enumerate() {
            for k in 0..JOINTS {
                let c = p + JOINTS * a + k;
                let g = |v: &[T; JOINTS]| v.get(k).copied().unwrap_or(T::ZERO);
                let (lo, hi) =
                    joint_rate_bounds(g(q), g(&arm.q_min), g(&arm.q_max), g(&arm.ddq_max), dt);
                put_at(&mut self.lo, c, lo);
                put_at(&mut self.hi, c, hi);
            }
        }
    }
}

impl<T: Real> Changes<T> {
    /// No limit (∞) on the change from the velocity vector `prev`.
    pub fn unlimited(prev: [T; MAX_INPUTS]) -> Self {
        Changes {
            prev,
            max: [T::of(f64::INFINITY); MAX_INPUTS],
        }
    }

    /// Sets every input's limit: robot `rc`'s acceleration limit times the period `dt`
    /// (s).
    fn limit(&mut self, rc: &RobotConfig<T>, dt: T) {
        let p = rc.platform.inputs();
        for c in 0..p {
            let accel = if c == p - 1 {
                rc.max_yaw_accel
            } else {
                rc.max_accel
            };
            put_at(&mut self.max, c, accel * dt);
        }
        for (a, arm) in rc.arms().iter().enumerate() {
            for (k, ddq) in arm.ddq_max.iter().enumerate() {
                put_at(&mut self.max, p + JOINTS * a + k, *ddq * dt);
            }
        }
    }
}

fn put_at<T: Copy>(v: &mut [T], c: usize, x: T) {
    if let Some(y) = v.get_mut(c) {
        *y = x;
    }
}

/// Joint ranges: holds every joint whose rate leaves its range bounds at the nearest
/// bound, re-solves the other inputs for what that refuses, and repeats until no free
/// joint leaves its bounds. Sets [`Status::JOINT_LIMITED`] when a joint was held.
/// `None` if a re-solve fails.
pub fn joint_ranges<T: Real, const R: usize, const C: usize>(
    window: &Window<T>,
    platform_inputs: usize,
    problem: &mut Problem<T, R, C>,
    mut v: SVector<T, C>,
    status: &mut Status,
) -> Option<SVector<T, C>> {
    let Some(range) = &window.range else {
        return Some(v);
    };
    for _ in platform_inputs..C {
        let mut held = false;
        for c in platform_inputs..C {
            if problem.fixed.get(c).is_some_and(Option::is_some) {
                continue;
            }
            let lo = Window::get(&range.lo, c);
            let hi = Window::get(&range.hi, c);
            let x = at(&v, c, 0);
            if x < lo || x > hi {
                problem.fix(c, x.max_of(lo).min_of(hi));
                held = true;
            }
        }
        if !held {
            break;
        }
        status.set(Status::JOINT_LIMITED);
        v = problem.solve()?.0;
    }
    Some(v)
}

/// The rate passes on a solve's `v` after [`joint_ranges`]: [`scale_to_limits`],
/// [`limit_change`], then [`clamp_to_window`] — which is skipped when the window has
/// velocity limits only and `v` was not scaled: every input is then within them
/// exactly, and the clamp would keep every bit (a NaN too).
pub fn limit_rates<T: Real, const C: usize>(
    window: &Window<T>,
    v: &mut SVector<T, C>,
    status: &mut Status,
) {
    let scaled = scale_to_limits(window, v, status);
    limit_change(window, v, status);
    if scaled || window.range.is_some() || window.change.is_some() {
        clamp_to_window(window, v, status);
    }
}

/// Velocity limits: scales `v` by the largest factor ≤ 1 that keeps every input
/// within its velocity limit (`window.speed`); sets [`Status::LIMITED`] and returns
/// true when it scaled.
pub fn scale_to_limits<T: Real, const C: usize>(
    window: &Window<T>,
    v: &mut SVector<T, C>,
    status: &mut Status,
) -> bool {
    let mut s = T::ONE;
    for c in 0..C {
        let lim = Window::get(&window.speed, c);
        let x = at(v, c, 0).abs();
        if x * s > lim {
            s = lim / x;
        }
    }
    if s < T::ONE {
        status.set(Status::LIMITED);
        *v *= s;
        return true;
    }
    false
}

/// Acceleration limits: `v ← prev + s (v − prev)` with the largest `s ≤ 1` that keeps
/// every input's change within `window.change`; sets [`Status::ACCEL_LIMITED`].
pub fn limit_change<T: Real, const C: usize>(
    window: &Window<T>,
    v: &mut SVector<T, C>,
    status: &mut Status,
) {
    let Some(change) = &window.change else {
        return;
    };
    let mut s = T::ONE;
    for c in 0..C {
        let lim = Window::get(&change.max, c);
        let d = (at(v, c, 0) - Window::get(&change.prev, c)).abs();
        if d * s > lim {
            s = lim / d;
        }
    }
    if s < T::ONE {
        status.set(Status::ACCEL_LIMITED);
        for c in 0..C {
            let pv = Window::get(&change.prev, c);
            put(v, c, 0, pv + s * (at(v, c, 0) - pv));
        }
    }
}

/// The last clamp: every input within all its bounds ([`Window::bounds`]), which the
/// scalings above meet up to rounding (and the range also when the change limit
/// cannot: a state outside the braking envelope). Sets the flag of the limit that
/// moved a value beyond rounding.
pub fn clamp_to_window<T: Real, const C: usize>(
    window: &Window<T>,
    v: &mut SVector<T, C>,
    status: &mut Status,
) {
    for c in 0..C {
        let (lo, hi) = window.bounds(c);
        let x = at(v, c, 0);
        let y = x.max_of(lo).min_of(hi);
        if y != x {
            let tol = T::of(64.0) * T::EPSILON * (T::ONE + x.abs());
            if (y - x).abs() > tol {
                let on_range = window
                    .range
                    .as_ref()
                    .is_some_and(|r| y == Window::get(&r.lo, c) || y == Window::get(&r.hi, c));
                status.set(if on_range {
                    Status::JOINT_LIMITED
                } else if y.abs() == Window::get(&window.speed, c) {
                    Status::LIMITED
                } else {
                    Status::ACCEL_LIMITED
                });
            }
            put(v, c, 0, y);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;
    use crate::kinds::Platform;

    /// The window of robot `rc` in its initial state after command `prev`, for a 10 ms
    /// period.
    fn after(
        c: &ControlConfig<f64>,
        rc: &RobotConfig<f64>,
        prev: &RobotCommand<f64>,
    ) -> Window<f64> {
        Window::new(&Rates::of(c, rc), rc, &RobotState::initial(rc), prev, 0.01)
    }

    /// [`after`] a zero command: at rest.
    fn at_rest(c: &ControlConfig<f64>, rc: &RobotConfig<f64>) -> Window<f64> {
        after(c, rc, &RobotCommand::zero())
    }

    /// `clamp_to_window` of a vector whose only non-zero input is q̇1 = `x`.
    fn clamp_q1(w: &Window<f64>, x: f64) -> (f64, Status) {
        let mut v = SVector::<f64, 6>::zeros();
        v[3] = x;
        let mut st = Status::default();
        clamp_to_window(w, &mut v, &mut st);
        (v[3], st)
    }

    fn robot() -> RobotConfig<f64> {
        RobotConfig::new(
            Platform::Unicycle,
            0.3,
            [0.0; 3],
            ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]),
        )
    }

    #[test]
    fn one_factor_keeps_the_direction() {
        let c = ControlConfig::<f64>::default(); // 1.5 m/s, 3 rad/s, 3 rad/s
        let rc = robot();
        let w = at_rest(&c, &rc);
        let mut st = Status::default();
        let mut v = SVector::<f64, 6>::from_column_slice(&[3.0, 1.0, 0.5, 6.0, 0.0, -1.0]);
        let before = v;
        assert!(scale_to_limits(&w, &mut v, &mut st));
        assert!(st.has(Status::LIMITED));
        // u = 3 needs 0.5, dq1 = 6 needs 0.5: the common factor is 0.5.
        assert!((v - before * 0.5).norm() < 1e-15);
        let mut st = Status::default();
        let mut at_limits = SVector::<f64, 6>::from_column_slice(&[1.5, 3.0, 0.0, 3.0, 0.0, 0.0]);
        assert!(!scale_to_limits(&w, &mut at_limits, &mut st));
        assert!(
            !st.has(Status::LIMITED),
            "at the limits exactly: no scaling"
        );
    }

    #[test]
    fn per_robot_and_per_joint_limits_override_the_fleet_ones() {
        let c = ControlConfig::<f64>::default();
        let mut rc = robot();
        rc.max_speed = 0.5;
        rc.arms[0].dq_max = [1.0, 2.0, 4.0, 8.0];
        let w = at_rest(&c, &rc);
        assert_eq!(&w.speed[..6], &[0.5, 3.0, 1.0, 2.0, 4.0, 8.0]);
    }

    #[test]
    fn braking_speed_stops_exactly_at_the_bound() {
        // Command v, then brake by a·dt each period until stopped: the distance covered
        // equals d (to rounding), and one period later the bound is a·dt lower.
        let (a, dt) = (4.0, 0.01);
        for d in [1e-6, 0.0004, 0.001, 0.05, 0.3, 2.0] {
            let v0 = braking_speed(d, a, dt);
            assert!(v0 <= d / dt + 1e-12, "no overshoot within one period");
            let (mut v, mut x) = (v0, 0.0);
            while v > 0.0 {
                x += v * dt;
                v -= a * dt;
            }
            assert!((x - d).abs() <= 1e-12 * (1.0 + d), "d = {d}: travelled {x}");
            let next = braking_speed(d - v0 * dt, a, dt);
            assert!(
                v0 < a * dt || (next - (v0 - a * dt)).abs() < 1e-9,
                "d = {d}"
            );
        }
        assert_eq!(braking_speed(0.1, f64::INFINITY, dt), 0.1 / dt);
    }

    #[test]
    fn joint_bounds_stop_at_the_range() {
        let (lo, hi) = joint_rate_bounds(0.9, -1.0, 1.0, f64::INFINITY, 0.01);
        assert!((hi - 10.0).abs() < 1e-9 && (lo + 190.0).abs() < 1e-9);
        // outside the range: no rate further out, any rate back in
        let (lo, hi) = joint_rate_bounds(1.2, -1.0, 1.0, 2.0, 0.01);
        assert_eq!(hi, 0.0);
        assert!(lo < 0.0);
        // infinite range: unbounded
        let (lo, hi) = joint_rate_bounds(0.0, f64::NEG_INFINITY, f64::INFINITY, 2.0, 0.01);
        assert!(lo.is_infinite() && hi.is_infinite());
    }

    #[test]
    fn change_is_limited_by_one_factor() {
        let c = ControlConfig::<f64>::default();
        let mut rc = robot();
        rc.max_accel = 1.0; // 0.01 m/s per 10 ms
        let mut prev = RobotCommand::zero();
        prev.u = 0.2;
        let w = after(&c, &rc, &prev);
        let mut v = SVector::<f64, 6>::from_column_slice(&[0.3, 0.05, 0.0, 0.0, 0.0, 0.0]);
        let mut st = Status::default();
        limit_change(&w, &mut v, &mut st);
        assert!(st.has(Status::ACCEL_LIMITED));
        // Δu = 0.1 needs s = 0.1; ω follows with the same factor.
        assert!((v[0] - 0.21).abs() < 1e-15 && (v[1] - 0.005).abs() < 1e-15);
        let mut st = Status::default();
        let mut slow = SVector::<f64, 6>::from_column_slice(&[0.205, 0.0, 0.0, 0.0, 0.0, 0.0]);
        limit_change(&w, &mut slow, &mut st);
        assert!(!st.has(Status::ACCEL_LIMITED) && slow[0] == 0.205);
    }

    #[test]
    fn bounds_apply_a_single_kind_of_limit() {
        let c = ControlConfig::<f64>::default(); // joint speed limit 3 rad/s
        let st = RobotState::initial(&robot());
        // only a joint range (q1 = 0.0 with q_max 0.01: at most 1 rad/s for 10 ms)
        let mut rc = robot();
        rc.arms[0].q_max[0] = 0.01;
        let w = Window::new(&Rates::of(&c, &rc), &rc, &st, &RobotCommand::zero(), 0.01);
        assert!(w.range.is_some() && w.change.is_none());
        let (lo, hi) = w.bounds(2);
        assert_eq!(lo, -3.0);
        assert!((hi - 1.0).abs() < 1e-12, "{hi}");
        // only an acceleration limit (2 rad/s² from rest: ±0.02 rad/s for 10 ms)
        let mut rc = robot();
        rc.arms[0].ddq_max[0] = 2.0;
        let w = Window::new(&Rates::of(&c, &rc), &rc, &st, &RobotCommand::zero(), 0.01);
        assert!(w.range.is_none() && w.change.is_some());
        assert_eq!(w.bounds(2), (-0.02, 0.02));
    }

    #[test]
    fn vector_of_places_each_input() {
        let mut c = RobotCommand::<f64>::zero();
        (c.u, c.u_lat, c.omega, c.delta) = (1.0, 2.0, 3.0, 4.0);
        c.dq = [[5.0, 6.0, 7.0, 8.0], [9.0, 10.0, 11.0, 12.0]];
        let mut rc = robot();
        assert_eq!(
            &vector_of(&rc, &c)[..7],
            &[1.0, 3.0, 5.0, 6.0, 7.0, 8.0, 0.0]
        );
        rc.platform = Platform::Omnidirectional;
        rc.n_arms = 2;
        let want = [1.0, 2.0, 3.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
        assert_eq!(vector_of(&rc, &c), want);
    }

    #[test]
    fn window_of_the_platform_and_the_joints() {
        let c = ControlConfig::<f64> {
            max_speed: 1.0,
            max_yaw_rate: 2.0,
            ..Default::default()
        };
        let mut rc = robot();
        rc.platform = Platform::Omnidirectional;
        rc.max_accel = 4.0;
        rc.max_yaw_accel = 8.0;
        rc.max_yaw_rate = 1.5;
        rc.arms[0].ddq_max = [10.0, 20.0, 30.0, 40.0];
        rc.arms[0].q_min = [-1.0; 4];
        rc.arms[0].q_max = [1.0; 4];
        let mut prev = RobotCommand::zero();
        prev.omega = 0.5;
        let w = after(&c, &rc, &prev);
        assert_eq!(&w.speed[..3], &[1.0, 1.0, 1.5]);
        let (change, range) = (w.change.unwrap(), w.range.unwrap());
        assert_eq!(&change.max[..7], &[0.04, 0.04, 0.08, 0.1, 0.2, 0.3, 0.4]);
        assert_eq!(change.prev[2], 0.5);
        assert_eq!(&range.lo[..3], &[f64::NEG_INFINITY; 3]);
        // q2 = 0.6 of [-1, 1] with 20 rad/s²: braking speeds towards each bound
        assert_eq!(range.hi[4], braking_speed(0.4, 20.0, 0.01));
        assert_eq!(range.lo[4], -braking_speed(1.6, 20.0, 0.01));
        assert_eq!(platform_speed_limits(&c, &rc), (1.0, 1.5));
    }

    #[test]
    fn bounds_intersect_and_the_range_wins_when_they_do_not() {
        let c = ControlConfig::<f64>::default();
        let rc = robot();
        let mut w = at_rest(&c, &rc);
        w.speed[2] = 2.0;
        let mut range = Ranges::open();
        (range.lo[2], range.hi[2]) = (-0.5, 1.0);
        w.range = Some(range);
        let mut change = Changes::unlimited([0.0; MAX_INPUTS]);
        (change.prev[2], change.max[2]) = (0.2, 0.1);
        w.change = Some(change);
        assert_eq!(w.bounds(2), (0.1, 0.30000000000000004));
        change.prev[2] = 3.0; // the change window [2.9, 3.1] misses the range
        w.change = Some(change);
        assert_eq!(w.bounds(2), (-0.5, 1.0));
        (change.prev[2], change.max[2]) = (0.5, 0.0); // an empty change window of one point is kept
        w.change = Some(change);
        assert_eq!(w.bounds(2), (0.5, 0.5));
        // the change window alone, and neither
        w.range = None;
        assert_eq!(w.bounds(2), (0.5, 0.5));
        w.change = None;
        assert_eq!(w.bounds(2), (-2.0, 2.0));
    }

    #[test]
    fn joint_ranges_hold_a_joint_and_re_solve_the_others() {
        let c = ControlConfig::<f64>::default();
        let rc = robot();
        let mut w = at_rest(&c, &rc);
        // one task row served by u and the joints; joint 3 (input 3) bounded above
        let j = nalgebra::SMatrix::<f64, 1, 6>::new(1.0, 0.0, 0.0, 2.0, 0.0, 1.0);
        let mut p = Problem::new(
            j,
            nalgebra::SVector::<f64, 1>::new(6.0),
            SVector::<f64, 6>::repeat(1.0),
            SVector::<f64, 6>::zeros(),
            None,
        );
        let (v, _) = p.solve().unwrap();
        let mut st = Status::default();
        assert!(w.range.is_none(), "the robot has no joint range");
        let mut range = Ranges::open(); // set by hand below
        w.range = Some(range);
        assert_eq!(joint_ranges(&w, 2, &mut p, v, &mut st).unwrap(), v);
        assert!(!st.has(Status::JOINT_LIMITED), "no bound: nothing held");
        // exactly at its bounds: not held either
        let mut at_bound = range;
        (at_bound.hi[3], at_bound.lo[5]) = (v[3], v[5]);
        w.range = Some(at_bound);
        assert_eq!(joint_ranges(&w, 2, &mut p, v, &mut st).unwrap(), v);
        assert!(!st.has(Status::JOINT_LIMITED) && p.fixed == [None; 6]);
        range.hi[3] = 0.5;
        w.range = Some(range);
        let mut p2 = p;
        let v2 = joint_ranges(&w, 2, &mut p2, v, &mut st).unwrap();
        assert!(st.has(Status::JOINT_LIMITED));
        assert_eq!(v2[3], 0.5);
        assert_eq!(p2.fixed[3], Some(0.5));
        // the others realise the rest: u + q̇4 = 6 − 2·0.5, minimum norm
        assert!(
            (v2[0] - 2.5).abs() < 1e-12 && (v2[5] - 2.5).abs() < 1e-12,
            "{v2}"
        );
        // a platform input is never held by a joint range
        range.hi[0] = 0.1;
        w.range = Some(range);
        let mut p3 = p;
        let v3 = joint_ranges(&w, 2, &mut p3, v, &mut st).unwrap();
        assert!(v3[0] > 0.1 && p3.fixed[0].is_none());
        // below the lower bound too
        range = Ranges::open();
        range.lo[5] = 2.0;
        w.range = Some(range);
        let mut p4 = p;
        let v4 = joint_ranges(&w, 2, &mut p4, v, &mut st).unwrap();
        assert_eq!(v4[5], 2.0);
    }

    #[test]
    fn clamp_to_window_names_the_limit_that_moved_a_value() {
        let c = ControlConfig::<f64>::default();
        let rc = robot();
        let mut w0 = at_rest(&c, &rc);
        // both kinds present, their entries set by hand below
        (w0.range, w0.change) = (
            Some(Ranges::open()),
            Some(Changes::unlimited([0.0; MAX_INPUTS])),
        );
        // within: untouched, no flag
        let (y, st) = clamp_q1(&w0, 2.0);
        assert_eq!((y, st), (2.0, Status::default()));
        // beyond the speed limit 3: LIMITED
        let (y, st) = clamp_q1(&w0, 3.5);
        assert_eq!(y, 3.0);
        assert_eq!(st, Status(Status::LIMITED));
        // beyond a range bound: JOINT_LIMITED
        let mut w = w0;
        let mut range = Ranges::open();
        range.hi[3] = 1.0;
        w.range = Some(range);
        assert_eq!(clamp_q1(&w, 1.5), (1.0, Status(Status::JOINT_LIMITED)));
        // beyond the change window: ACCEL_LIMITED
        let mut w = w0;
        let mut change = Changes::unlimited([0.0; MAX_INPUTS]);
        change.max[3] = 0.5;
        w.change = Some(change);
        assert_eq!(clamp_q1(&w, -0.8), (-0.5, Status(Status::ACCEL_LIMITED)));
        // by rounding only: clamped, not reported
        let (y, st) = clamp_q1(&w0, 3.0 + 4.0 * f64::EPSILON);
        assert_eq!((y, st), (3.0, Status::default()));
    }

    #[test]
    fn without_ranges_and_accel_limits_the_passes_are_skipped_with_the_same_result() {
        let c = ControlConfig::<f64>::default();
        let mut rc = robot();
        let st = RobotState::initial(&rc);
        let prev = RobotCommand::zero();
        let fast = Window::new(&Rates::of(&c, &rc), &rc, &st, &prev, 0.01);
        assert!(fast.range.is_none() && fast.change.is_none());
        // the general formulas give ∓∞ bounds: the passes run and change nothing
        let mut full = fast;
        full.range
            .insert(Ranges::open())
            .bound_joints(&rc, &st, 0.01);
        full.change
            .insert(Changes::unlimited([0.0; MAX_INPUTS]))
            .limit(&rc, 0.01);
        assert_eq!(full.range, Some(Ranges::open()));
        assert_eq!(full.change, Some(Changes::unlimited([0.0; MAX_INPUTS])));
        // and the same clamped velocity, flags included
        for x in [-7.0, -3.0, -0.4, 0.0, 2.9, 3.0, 3.5, 9.0] {
            let v0 = SVector::<f64, 6>::from_column_slice(&[x, -x, 0.5 * x, x, 0.1, -x]);
            let (mut a, mut b) = (v0, v0);
            let (mut sa, mut sb) = (Status::default(), Status::default());
            for (w, v, st) in [(&fast, &mut a, &mut sa), (&full, &mut b, &mut sb)] {
                limit_rates(w, v, st);
            }
            assert_eq!((a, sa), (b, sb), "x = {x}");
        }
        // a finite bound of either kind turns its pass on
        rc.arms[0].q_max[2] = 0.0;
        assert!(Window::new(&Rates::of(&c, &rc), &rc, &st, &prev, 0.01)
            .range
            .is_some());
        rc.max_yaw_accel = 2.0;
        assert!(Window::new(&Rates::of(&c, &rc), &rc, &st, &prev, 0.01)
            .change
            .is_some());
        rc.max_yaw_accel = f64::INFINITY;
        rc.arms[0].ddq_max[3] = 4.0;
        assert!(Window::new(&Rates::of(&c, &rc), &rc, &st, &prev, 0.01)
            .change
            .is_some());
    }

    #[test]
    fn a_later_input_within_its_limit_keeps_the_binding_factor() {
        let c = ControlConfig::<f64>::default(); // u 1.5 m/s, ω 3 rad/s
        let mut rc = robot();
        (rc.max_accel, rc.max_yaw_accel) = (1.0, 100.0); // per 10 ms: 0.01 m/s, 1 rad/s
        let w = at_rest(&c, &rc);
        // u binds (factor 0.5); ω, under its limit after scaling, must not change it
        let mut st = Status::default();
        let mut v = SVector::<f64, 6>::from_column_slice(&[3.0, 2.9, 0.0, 0.0, 0.0, 0.0]);
        scale_to_limits(&w, &mut v, &mut st);
        assert_eq!((v[0], v[1], st), (1.5, 1.45, Status(Status::LIMITED)));
        let mut st = Status::default();
        let mut v = SVector::<f64, 6>::from_column_slice(&[0.02, 0.95, 0.0, 0.0, 0.0, 0.0]);
        limit_change(&w, &mut v, &mut st);
        assert_eq!(
            (v[0], v[1], st),
            (0.01, 0.475, Status(Status::ACCEL_LIMITED))
        );
    }

    /// A scaling or a change limit can round a value one ulp past its bound: the rate
    /// passes clamp it back, also for a window with velocity limits only. Unscaled,
    /// such a window keeps `v` as it is, a NaN included.
    #[test]
    fn the_rate_passes_end_within_the_bounds_to_the_last_bit() {
        let c = ControlConfig::<f64>::default(); // u 1.5 m/s
        let rc = robot();
        let w = at_rest(&c, &rc);
        assert!(w.range.is_none() && w.change.is_none());
        // 1.5 / x · x rounds to 1.5 + 2⁻⁵², which the clamp puts back on 1.5
        let x = 9.936619003496553;
        assert!(x * (1.5 / x) > 1.5);
        let mut v = SVector::<f64, 6>::from_column_slice(&[x, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut st = Status::default();
        limit_rates(&w, &mut v, &mut st);
        assert_eq!((v[0], st), (1.5, Status(Status::LIMITED)));
        // prev + s (v − prev) with s = dc / (v − prev) rounds above prev + dc
        let (pv, dc, x) = (0.011, 0.05, 1.398); // within the speed limit
        assert!(pv + dc / (x - pv) * (x - pv) > pv + dc);
        let mut w = at_rest(&c, &rc);
        let mut change = Changes::unlimited([0.0; MAX_INPUTS]);
        (change.prev[0], change.max[0]) = (pv, dc);
        w.change = Some(change);
        let mut v = SVector::<f64, 6>::from_column_slice(&[x, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut st = Status::default();
        limit_rates(&w, &mut v, &mut st);
        assert_eq!((v[0], st), (pv + dc, Status(Status::ACCEL_LIMITED)));
        // a NaN within a speed-only window stays (the solve's finiteness test fails it)
        let w = at_rest(&c, &rc);
        let mut v = SVector::<f64, 6>::from_column_slice(&[f64::NAN, 0.5, 0.0, 0.0, 0.0, -0.0]);
        let mut st = Status::default();
        limit_rates(&w, &mut v, &mut st);
        assert!(v[0].is_nan() && v[1] == 0.5 && v[5].is_sign_negative() && st == Status::default());
    }

    #[test]
    fn the_clamp_tolerance_grows_with_the_value() {
        let c = ControlConfig::<f64>::default();
        let rc = robot();
        let mut w = at_rest(&c, &rc);
        w.speed[3] = 1e4;
        // 64 ε (1 + |x|): at 0 a move of 1e-16 is rounding, at 1000 one of 1e-12
        let mut range = Ranges::open();
        range.lo[3] = 1e-16;
        w.range = Some(range);
        assert_eq!(clamp_q1(&w, 0.0), (1e-16, Status::default()));
        (range.lo[3], range.hi[3]) = (f64::NEG_INFINITY, 1000.0 - 1e-12);
        w.range = Some(range);
        assert_eq!(clamp_q1(&w, 1000.0), (1000.0 - 1e-12, Status::default()));
        // and a move beyond it is reported
        assert_eq!(
            clamp_q1(&w, 1000.0 + 1e-9),
            (1000.0 - 1e-12, Status(Status::JOINT_LIMITED))
        );
    }

    #[test]
    fn the_second_arm_has_its_own_joint_ranges() {
        let c = ControlConfig::<f64>::default();
        let mut rc = robot();
        rc.n_arms = 2;
        rc.arms[1] = rc.arms[0];
        rc.arms[1].q_max[2] = rc.arms[1].q0[2] + 0.001;
        rc.arms[1].ddq_max = [20.0; 4];
        let w = at_rest(&c, &rc);
        // inputs [u, ω, arm 1 q̇1..q̇4, arm 2 q̇1..q̇4]: only arm 2's q3 is bounded
        let d = rc.arms[1].q_max[2] - rc.arms[1].q0[2];
        let range = w.range.unwrap();
        assert_eq!(range.hi[2 + 4 + 2], braking_speed(d, 20.0, 0.01));
        assert_eq!(range.hi[2 + 2], f64::INFINITY);
        assert_eq!(range.lo[2 + 4 + 2], f64::NEG_INFINITY);
    }
}
