//! Car-like steering (DESIGN §2, §4.4, §4.5): the solve gives a unicycle's `(u, ω)`;
//! the steering angle `δ = atan(L ω / u)` realises ω within ±δmax. The robust mode
//! first clamps ω to what the steering can realise at the commanded speed,
//! `|ω| ≤ |u| tan δmax / L`, and re-solves the other inputs for what the clamp refused.

use super::solve::Problem;
use crate::config::RobotConfig;
use crate::linalg::{at, put};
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
/// rate than the steering realises at its speed, ω is clamped, removed from the
/// problem (its Jacobian column times the clamped ω moved to the right-hand side, its
/// ν entry zeroed) and the other inputs are re-solved; the clamped ω is then bounded
/// again by the re-solved speed. `None` if the re-solve fails.
pub fn clamp_yaw<T: Real, const R: usize, const C: usize>(
    rc: &RobotConfig<T>,
    problem: &Problem<T, R, C>,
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
    let mut p2 = *problem;
    for r in 0..R {
        let jr = at(&problem.j, r, OMEGA);
        if let Some(x) = p2.rhs.get_mut(r) {
            *x -= jr * omega_c;
        }
        put(&mut p2.j, r, OMEGA, T::ZERO);
    }
    if let Some(x) = p2.nu.get_mut(OMEGA) {
        *x = T::ZERO;
    }
    let (mut v2, damped) = p2.solve()?;
    if damped {
        status.set(Status::DAMPED);
    }
    let lim2 = bound(at(&v2, 0, 0));
    put(&mut v2, OMEGA, 0, omega_c.clamp_abs(lim2));
    Some(v2)
}
