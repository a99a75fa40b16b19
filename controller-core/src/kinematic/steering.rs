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
