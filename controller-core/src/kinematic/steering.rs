//! Car-like steering (DESIGN §2, §4.4, §4.5): the solve gives a unicycle's `(u, ω)`;
//! the steering angle `δ = atan(L ω / u)` realises ω within ±δmax. The robust mode
//! first clamps ω to what the steering can realise at the commanded speed,
//! `|ω| ≤ |u| tan δmax / L`, and re-solves the other inputs for what the clamp refused.

use super::solve::Problem;
use crate::config::RobotConfig;
use crate::linalg::{at, put};
use crate::robot::RobotCommand;
use crate::scalar::Real;
use crate::status::Status;
use nalgebra::SVector;

/// Index of ω in a car-like (or unicycle) robot's velocity vector `[u, ω, q̇…]`.
const OMEGA: usize = 1;

/// `(δ, ω)` for a car-like robot asked for `(u, ω)`: `δ = clamp(atan(L ω / u), ±δmax)`,
/// `sign(ω) δmax` at `u = 0`; ω becomes the yaw rate `u tan δ / L` that δ realises.
/// Sets [`Status::STEER_CLAMPED`] when the clamp was active.
pub fn steer<T: Real>(rc: &RobotConfig<T>, u: T, omega: T, status: &mut Status) -> (T, T) {
    let (l, dmax) = (rc.wheelbase, rc.max_steer);
    let raw = if u != T::ZERO {
        Real::atan(l * omega / u)
    } else {
        omega.signum0() * dmax
    };
    if raw.abs() > dmax + T::EPSILON * dmax {
        status.set(Status::STEER_CLAMPED);
    }
    let delta = raw.clamp_abs(dmax);
    (delta, u * Real::tan(delta) / l)
}

/// The robust mode's yaw clamp: if the solution `v` of `problem` asks for more yaw
/// rate than the steering realises at its speed, ω is clamped and fixed in the
/// problem ([`Problem::fix`]: its Jacobian column times the clamped ω moved to the
/// right-hand side, its ν entry zeroed), the other inputs are re-solved, and the
/// clamped ω is bounded again by the re-solved speed. `None` if the re-solve fails.
pub fn clamp_yaw<T: Real, const R: usize, const C: usize>(
    rc: &RobotConfig<T>,
    problem: &mut Problem<T, R, C>,
    v: SVector<T, C>,
    status: &mut Status,
) -> Option<SVector<T, C>> {
    let bound = |u: T| u.abs() * Real::tan(rc.max_steer) / rc.wheelbase;
    let omega = at(&v, OMEGA, 0);
    let lim = bound(at(&v, 0, 0));
    if !(omega.abs() > lim) {
        return Some(v);
    }
    status.set(Status::STEER_CLAMPED);
    let omega_c = omega.clamp_abs(lim);
    problem.fix(OMEGA, omega_c);
    let (mut v2, damped) = problem.solve()?;
    if damped {
        status.set(Status::DAMPED);
    }
    let omega2 = omega_c.clamp_abs(bound(at(&v2, 0, 0)));
    put(&mut v2, OMEGA, 0, omega2);
    if let Some(f) = problem.fixed.get_mut(OMEGA) {
        *f = Some(omega2);
    }
    Some(v2)
}

/// The robust mode's steering-rate limit: `|δ − δ_prev| ≤ max_steer_rate · dt`,
/// keeping `|δ| ≤ δmax` and, where that window allows, the realised yaw rate
/// `ω = u tan δ / L` within the yaw-rate limit `yaw_limit`; ω then follows the
/// limited δ. Sets [`Status::ACCEL_LIMITED`] when it changed δ.
pub fn limit_steer_rate<T: Real>(
    rc: &RobotConfig<T>,
    prev: &RobotCommand<T>,
    dt: T,
    yaw_limit: T,
    cmd: &mut RobotCommand<T>,
    status: &mut Status,
) {
    let step = rc.max_steer_rate * dt;
    let (mut lo, mut hi) = (
        (prev.delta - step).max_of(-rc.max_steer),
        (prev.delta + step).min_of(rc.max_steer),
    );
    if cmd.u != T::ZERO {
        let dy = Real::atan(rc.wheelbase * yaw_limit / cmd.u.abs());
        if lo.max_of(-dy) <= hi.min_of(dy) {
            (lo, hi) = (lo.max_of(-dy), hi.min_of(dy));
        }
    }
    let delta = cmd.delta.max_of(lo).min_of(hi);
    if delta != cmd.delta {
        status.set(Status::ACCEL_LIMITED);
        cmd.delta = delta;
        cmd.omega = cmd.u * Real::tan(delta) / rc.wheelbase;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;
    use crate::kinds::Platform;
    use nalgebra::{SMatrix, SVector};

    fn car() -> RobotConfig<f64> {
        let mut r = RobotConfig::new(
            Platform::CarLike,
            0.3,
            [0.0; 3],
            ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]),
        );
        r.wheelbase = 0.5;
        r.max_steer = 0.4;
        r
    }

    #[test]
    fn steer_realises_the_yaw_rate_within_the_limit() {
        let rc = car();
        let mut st = Status::default();
        // within the limit: δ = atan(L ω / u), ω unchanged, no flag
        let (d, w) = steer(&rc, 1.5, 0.4, &mut st);
        assert!((d - f64::atan(0.5 * 0.4 / 1.5)).abs() < 1e-15);
        assert!((w - 0.4).abs() < 1e-15, "{w}");
        assert!(!st.has(Status::STEER_CLAMPED));
        // reversing: δ of the opposite sign realises the same ω
        let (d, w) = steer(&rc, -1.5, 0.4, &mut st);
        assert!(d < 0.0 && (w - 0.4).abs() < 1e-15);
        assert!(!st.has(Status::STEER_CLAMPED));
        // beyond the limit: δ = ±δmax, ω = u tan δmax / L, flag set
        let (d, w) = steer(&rc, 0.5, -3.0, &mut st);
        assert_eq!(d, -0.4);
        assert!((w - 0.5 * f64::tan(-0.4) / 0.5).abs() < 1e-15);
        assert!(st.has(Status::STEER_CLAMPED));
    }

    #[test]
    fn steer_at_zero_speed_turns_the_wheels_to_the_stop() {
        let rc = car();
        for (omega, want) in [(0.7, 0.4), (-0.7, -0.4), (0.0, 0.0)] {
            let mut st = Status::default();
            let (d, w) = steer(&rc, 0.0, omega, &mut st);
            assert_eq!(d, want, "ω = {omega}");
            assert_eq!(w, 0.0, "no yaw rate without speed");
            // exactly at the stop: not beyond it, no clamp reported
            assert!(!st.has(Status::STEER_CLAMPED));
        }
    }

    #[test]
    fn steer_reports_a_clamp_beyond_rounding_only() {
        let rc = car(); // L = 0.5, δmax = 0.4
        let (dmax, tol) = (0.4f64, f64::EPSILON * 0.4);
        let mut beyond = false;
        let mut x = dmax;
        for _ in 0..12 {
            x = f64::from_bits(x.to_bits() + 1);
            let omega = f64::tan(x) / 0.5; // u = 1: δ = atan(L ω)
            let raw: f64 = Real::atan(0.5 * omega);
            let mut st = Status::default();
            let (d, _) = steer(&rc, 1.0, omega, &mut st);
            assert_eq!(d, dmax);
            if raw > dmax + 2.0 * tol && raw < dmax + 0.5 * f64::EPSILON / dmax {
                assert!(st.has(Status::STEER_CLAMPED), "{raw} beyond the stop");
                beyond = true;
            }
        }
        assert!(beyond, "no case a few ulps beyond the stop");
    }

    /// A 1-row problem whose task only ω and u can realise: `[0.3 1 | 0.5]`.
    fn problem() -> Problem<f64, 1, 3> {
        Problem::new(
            SMatrix::<f64, 1, 3>::new(0.3, 1.0, 0.5),
            SVector::<f64, 1>::new(2.0),
            SVector::<f64, 3>::new(1.0, 1.0, 1.0),
            SVector::<f64, 3>::zeros(),
            None,
        )
    }

    #[test]
    fn yaw_clamp_only_when_beyond_the_steering_bound() {
        let rc = car();
        let bound = |u: f64| u.abs() * f64::tan(0.4) / 0.5;
        // within: unchanged, no flag, nothing fixed
        let mut p = problem();
        let v = SVector::<f64, 3>::new(1.0, 0.5 * bound(1.0), 0.2);
        let mut st = Status::default();
        assert_eq!(clamp_yaw(&rc, &mut p, v, &mut st).unwrap(), v);
        assert!(!st.has(Status::STEER_CLAMPED) && p.fixed == [None; 3]);
        // exactly at the bound: not clamped either
        let v = SVector::<f64, 3>::new(1.0, bound(1.0), 0.2);
        assert_eq!(clamp_yaw(&rc, &mut p, v, &mut st).unwrap(), v);
        assert!(!st.has(Status::STEER_CLAMPED) && p.fixed == [None; 3]);
        // beyond: ω clamped to the bound at the re-solved speed, the others re-solved
        // for the task with ω fixed
        let mut p = problem();
        let (v, _) = p.solve().unwrap();
        assert!(v[1].abs() > bound(v[0]));
        let mut st = Status::default();
        let v2 = clamp_yaw(&rc, &mut p, v, &mut st).unwrap();
        assert!(st.has(Status::STEER_CLAMPED) && !st.has(Status::DAMPED));
        // ω at the bound of the first solve's speed (the re-solved one is faster)
        let omega_c = bound(v[0]).copysign(v[1]);
        assert_eq!(v2[1], omega_c);
        assert!(v2[1].abs() <= bound(v2[0]));
        assert_eq!(p.fixed[1], Some(v2[1]));
        // u and the joint realise what the clamp refused: minimum-norm solve of
        // 0.3 u + 0.5 q = 2 − ω_c
        let rest = 2.0 - omega_c;
        let (u, q) = (0.3 * rest / 0.34, 0.5 * rest / 0.34);
        assert!(
            (v2[0] - u).abs() < 1e-12 && (v2[2] - q).abs() < 1e-12,
            "{v2}"
        );
    }

    #[test]
    fn yaw_clamp_reports_damping_of_the_re_solve() {
        let rc = car();
        let mut p = problem();
        p.damping = Some((10.0, 0.5)); // σ_min < ε always: damped
        let (v, damped) = p.solve().unwrap();
        assert!(damped);
        let mut st = Status::default();
        clamp_yaw(&rc, &mut p, v, &mut st).unwrap();
        assert!(st.has(Status::DAMPED) && st.has(Status::STEER_CLAMPED));
    }

    #[test]
    fn steer_rate_limit_moves_delta_by_at_most_the_rate_times_dt() {
        let mut rc = car();
        rc.max_steer_rate = 2.0; // 0.02 rad per 10 ms
        let mut prev = RobotCommand::zero();
        prev.delta = 0.1;
        let mut cmd = RobotCommand::zero();
        cmd.u = 1.0;
        cmd.delta = 0.3;
        let mut st = Status::default();
        limit_steer_rate(&rc, &prev, 0.01, 100.0, &mut cmd, &mut st);
        assert!((cmd.delta - 0.12).abs() < 1e-15, "{}", cmd.delta);
        assert!((cmd.omega - f64::tan(0.12) / 0.5).abs() < 1e-15);
        assert!(st.has(Status::ACCEL_LIMITED));
        // downwards as well
        cmd.delta = -0.3;
        limit_steer_rate(&rc, &prev, 0.01, 100.0, &mut cmd, &mut st);
        assert!((cmd.delta - 0.08).abs() < 1e-15, "{}", cmd.delta);
        // within the window: untouched, no flag
        let mut st = Status::default();
        cmd.delta = 0.11;
        cmd.omega = 7.0;
        limit_steer_rate(&rc, &prev, 0.01, 100.0, &mut cmd, &mut st);
        assert_eq!((cmd.delta, cmd.omega), (0.11, 7.0));
        assert!(!st.has(Status::ACCEL_LIMITED));
    }

    #[test]
    fn steer_rate_limit_keeps_the_yaw_rate_limit_and_the_stop() {
        let mut rc = car();
        rc.max_steer_rate = f64::INFINITY;
        let prev = RobotCommand::zero();
        let mut cmd = RobotCommand::zero();
        cmd.u = -2.0;
        cmd.delta = 0.39;
        let mut st = Status::default();
        // yaw limit 1 rad/s at |u| = 2: |δ| ≤ atan(0.5 · 1 / 2)
        limit_steer_rate(&rc, &prev, 0.01, 1.0, &mut cmd, &mut st);
        let dy = f64::atan(0.25);
        assert!((cmd.delta - dy).abs() < 1e-15, "{}", cmd.delta);
        assert!((cmd.omega.abs() - 1.0).abs() < 1e-12, "{}", cmd.omega);
        assert!(st.has(Status::ACCEL_LIMITED));
        // the yaw window does not overlap the rate window: the rate window wins
        rc.max_steer_rate = 1.0;
        let mut prev = RobotCommand::zero();
        prev.delta = 0.38;
        cmd.delta = 0.1;
        limit_steer_rate(&rc, &prev, 0.01, 1.0, &mut cmd, &mut st);
        assert!((cmd.delta - 0.37).abs() < 1e-15, "{}", cmd.delta);
        // the yaw window cuts only the lower end of the rate window [−0.4, 0.1]
        rc.max_steer_rate = 25.0;
        prev.delta = -0.15;
        cmd.delta = -0.39;
        limit_steer_rate(&rc, &prev, 0.01, 1.0, &mut cmd, &mut st);
        assert!((cmd.delta + dy).abs() < 1e-15, "{}", cmd.delta);
        // at zero speed only the rate window and the stop count
        rc.max_steer_rate = 1.0;
        prev.delta = 0.395;
        cmd.u = 0.0;
        cmd.delta = 0.5;
        limit_steer_rate(&rc, &prev, 0.01, 1.0, &mut cmd, &mut st);
        assert_eq!(cmd.delta, 0.4);
        assert_eq!(cmd.omega, 0.0);
    }
}
