//! The robust mode's null-space objective ν (DESIGN §4.5): joint centring, and a
//! platform that follows its end-effector(s). The solve projects ν into the null
//! space of the task, so it never disturbs the end-effector velocities.

use crate::config::{ControlConfig, RobotConfig, JOINTS};
use crate::kinds::Platform;
use crate::linalg::{add_at, put};
use crate::robot::{ArmKinematics, RobotState};
use crate::scalar::Real;
use nalgebra::SVector;

/// The joint-range term of ν for a joint at `q` with range `[lo, hi]`: within
/// `limit_margin` of a bound it moves the joint back at `limit_gain` times the depth
/// into the margin (rad/s), so that joints keep away from their bounds before the
/// range limit has to hold them; 0 elsewhere and for an infinite range.
pub fn bound_repulsion<T: Real>(rp: &ControlConfig<T>, q: T, lo: T, hi: T) -> T {
    let m = rp.limit_margin;
    if q > hi - m {
        -rp.limit_gain * (q - (hi - m))
    } else if q < lo + m {
        rp.limit_gain * ((lo + m) - q)
    } else {
        T::ZERO
    }
}

/// A robot's nominal virtual arm for the base-follows term of [`objective`], in the
/// platform frame: the mean of its arms' nominal end-effector places `(x, y)` (m),
/// and the bearing `b_n` (rad) and reach `ρ_n` (m) of that place from the mean mount
/// point. It depends on the configuration only (`mount`, `q_nominal[0]`, `reach`),
/// so a controller computes it once ([`Nominal::of`]) instead of every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nominal<T> {
    /// Mean nominal end-effector place, platform frame, m.
    pub x: T,
    /// As `x`, lateral, m.
    pub y: T,
    /// Its bearing `b_n` from the mean mount point, rad.
    pub bearing: T,
    /// Its distance `ρ_n` from the mean mount point, m.
    pub reach: T,
}

impl<T: Real> Nominal<T> {
    /// The nominal virtual arm of robot configuration `rc`.
    ///
    /// ```
    /// use comanip_core::{kinematic::null_space::Nominal, ArmConfig, Platform, RobotConfig};
    ///
    /// let mut arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
    /// arm.reach = 0.5;
    /// let rc = RobotConfig::new(Platform::Unicycle, 0.3, [0.0; 3], arm);
    /// let n: Nominal<f64> = Nominal::of(&rc);
    /// // straight ahead of the mount at the arm's reach
    /// assert!((n.x - 0.7).abs() < 1e-15 && n.y == 0.0 && n.bearing == 0.0);
    /// assert!((n.reach - 0.5).abs() < 1e-15);
    /// ```
    pub fn of(rc: &RobotConfig<T>) -> Self {
        let inv_n = T::ONE / T::of_usize(rc.n_arms);
        let (mut nx, mut ny, mut mx, mut my) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
        for arm in rc.arms() {
            let (sb, cb) = Real::sin_cos(arm.q_nominal[0]);
            nx += (arm.mount[0] + arm.reach * cb) * inv_n;
            ny += (arm.mount[1] + arm.reach * sb) * inv_n;
            mx += arm.mount[0] * inv_n;
            my += arm.mount[1] * inv_n;
        }
        Nominal {
            x: nx,
            y: ny,
            bearing: Real::atan2(ny - my, nx - mx),
            reach: Real::hypot(nx - mx, ny - my),
        }
    }
}

/// The robust mode's null-space objective ν (DESIGN §4.5).
///
/// - Joint ranges: [`bound_repulsion`] for every joint near a bound.
///
/// - Joint centring of q2..q4: `ν_q = k_p (q_nom − q)`.
/// - Base follows its end-effector (replacing q1 centring). The robot's arms are
///   seen as one virtual arm from the mean mount point p̄ to the mean
///   end-effector h̄ (one arm: the arm itself); its nominal bearing b_n and reach
///   ρ_n come from each arm's `q_nominal` and `reach`. With the bearing error
///   `a = wrap(atan2(h̄ − p̄) − ψ − b_n)` and the reach error
///   `e_ρ = |h̄ − p̄| − ρ_n`: unicycle and car-like platforms turn towards the arm,
///   `ν_ω = k_h a`, and drive `ν_u = k_r e_ρ cos(a + b_n)` (DESIGN §4.5's set-up for
///   `b_n = 0`); omnidirectional platforms also turn by `ν_ω = k_h a` and
///   translate by `k_r` times the offset of h̄ from its nominal place in the
///   platform frame. A dual-arm robot adds `k_d β` to `ν_ω` (`k_d` = `dual_arm_gain`), β the bearing of
///   h2 − h1 relative to that of its mounts, so that it keeps its end-effector
///   pair parallel to its mount pair.
///
/// `kins` is the forward map ([`crate::robot::arm_kinematics`]) of `st`'s arms: its
/// sin ψ, cos ψ serve the platform frame. `ranged` is
/// [`RobotConfig::has_joint_ranges`]: without a joint range the joint-range term
/// ([`bound_repulsion`]) is zero and not evaluated.
pub fn objective<T: Real, const C: usize>(
    rp: &ControlConfig<T>,
    rc: &RobotConfig<T>,
    st: &RobotState<T>,
    kins: &[Option<ArmKinematics<T>>],
    nominal: &Nominal<T>,
    ranged: bool,
) -> SVector<T, C> {
    let p = rc.platform.inputs();
    let omega_idx = p - 1;
    let mut nu = SVector::<T, C>::zeros();
    let inv_n = T::ONE / T::of_usize(rc.n_arms);
    // Means over the arms: end-effector and mount (world).
    let (mut hx, mut hy, mut px, mut py) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
    // The joints whose range term is evaluated (every joint or none).
    let bounded = if ranged { JOINTS } else { 0 };
    for (a, (arm, q)) in rc.arms().iter().zip(st.q.iter()).enumerate() {
        for k in 1..JOINTS {
            let qn = arm.q_nominal.get(k).copied().unwrap_or(T::ZERO);
            let qk = q.get(k).copied().unwrap_or(T::ZERO);
            put(
                &mut nu,
                p + JOINTS * a + k,
                0,
                rp.posture_gain * Real::wrap_angle(qn - qk),
            );
        }
        for k in 0..bounded {
            let g = |v: &[T; JOINTS]| v.get(k).copied().unwrap_or(T::ZERO);
            let push = bound_repulsion(rp, g(q), g(&arm.q_min), g(&arm.q_max));
            if push != T::ZERO {
                add_at(&mut nu, p + JOINTS * a + k, 0, push);
            }
        }
        if let Some(Some(kin)) = kins.get(a) {
            hx += kin.h[0] * inv_n;
            hy += kin.h[1] * inv_n;
            px += kin.mount[0] * inv_n;
            py += kin.mount[1] * inv_n;
        }
    }
    let (dx, dy) = (hx - px, hy - py);
    let (nx, ny, bn, rho_n) = (nominal.x, nominal.y, nominal.bearing, nominal.reach);
    let a = Real::wrap_angle(Real::atan2(dy, dx) - st.pose[2] - bn);
    add_at(&mut nu, omega_idx, 0, rp.base_heading_gain * a);
    if rc.platform == Platform::Omnidirectional {
        // Offset of h̄ from its nominal place, in the platform frame; sin ψ, cos ψ
        // as the forward map computed them.
        let (sp, cp) = match kins.first() {
            Some(Some(k)) => (k.s_psi[0], k.s_psi[1]),
            _ => Real::sin_cos(st.pose[2]),
        };
        let ex = hx - (st.pose[0] + cp * nx - sp * ny);
        let ey = hy - (st.pose[1] + sp * nx + cp * ny);
        add_at(&mut nu, 0, 0, rp.base_reach_gain * (cp * ex + sp * ey));
        add_at(&mut nu, 1, 0, rp.base_reach_gain * (-sp * ex + cp * ey));
    } else {
        let e_rho = Real::hypot(dx, dy) - rho_n;
        add_at(
            &mut nu,
            0,
            0,
            rp.base_reach_gain * e_rho * Real::cos(a + bn),
        );
    }
    if let (2, Some(Some(k1)), Some(Some(k2))) = (rc.n_arms, kins.first(), kins.get(1)) {
        let hb = Real::atan2(k2.h[1] - k1.h[1], k2.h[0] - k1.h[0]);
        let pb = Real::atan2(k2.mount[1] - k1.mount[1], k2.mount[0] - k1.mount[0]);
        add_at(
            &mut nu,
            omega_idx,
            0,
            rp.dual_arm_gain * Real::wrap_angle(hb - pb),
        );
    }
    nu
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;

    fn control() -> ControlConfig<f64> {
        ControlConfig {
            limit_margin: 0.2,
            limit_gain: 3.0,
            ..Default::default()
        }
    }

    /// [`objective`] of robot `rc` with its own nominal arm and joint-range flag.
    fn objective_of<const C: usize>(
        c: &ControlConfig<f64>,
        rc: &RobotConfig<f64>,
        st: &RobotState<f64>,
        kins: &[Option<ArmKinematics<f64>>],
    ) -> SVector<f64, C> {
        objective::<f64, C>(c, rc, st, kins, &Nominal::of(rc), rc.has_joint_ranges())
    }

    #[test]
    fn bound_repulsion_inside_the_margin_only() {
        let c = control();
        let r = |q| bound_repulsion(&c, q, -1.0, 1.0);
        assert_eq!(r(0.0), 0.0);
        assert_eq!(r(0.8), 0.0);
        assert_eq!(r(-0.8), 0.0);
        assert!((r(0.9) + 3.0 * 0.1).abs() < 1e-15, "{}", r(0.9));
        assert!((r(-0.95) - 3.0 * 0.15).abs() < 1e-15, "{}", r(-0.95));
        assert!((r(1.2) + 3.0 * 0.4).abs() < 1e-15, "beyond the bound");
        assert_eq!(
            bound_repulsion(&c, 5.0, f64::NEG_INFINITY, f64::INFINITY),
            0.0
        );
    }

    #[test]
    fn objective_adds_the_repulsion_to_the_joint_terms() {
        let c = control();
        let q0 = [0.0, 0.6, -0.9, 0.3];
        let mut rc = RobotConfig::new(
            Platform::Unicycle,
            0.3,
            [0.0; 3],
            ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], q0),
        );
        let mut st = RobotState::initial(&rc);
        st.q[0] = [0.1, 0.7, -0.9, 0.3];
        let kins = [
            Some(crate::robot::arm_kinematics(
                0.3,
                &rc.arms[0],
                &st.pose,
                &st.q[0],
            )),
            None,
        ];
        let free = objective_of::<6>(&c, &rc, &st, &kins);
        // without a joint range the term is skipped: evaluated, it adds nothing
        assert!(!rc.has_joint_ranges());
        let evaluated = objective::<f64, 6>(&c, &rc, &st, &kins, &Nominal::of(&rc), true);
        assert_eq!(free.map(f64::to_bits), evaluated.map(f64::to_bits));
        // q2 at 0.7 of a range ending at 0.8: pushed back by 3 · (0.7 − 0.6)
        rc.arms[0].q_max[1] = 0.8;
        // q1 at 0.1 of a range starting at 0: pushed up by 3 · 0.1
        rc.arms[0].q_min[0] = 0.0;
        let near = objective_of::<6>(&c, &rc, &st, &kins);
        let d = near - free;
        // inputs [u, ω, q̇1, q̇2, q̇3, q̇4]
        assert!(
            (d[2] - 0.3).abs() < 1e-15 && (d[3] + 0.3).abs() < 1e-15,
            "{d}"
        );
        assert!(
            d[0] == 0.0 && d[1] == 0.0 && d[4] == 0.0 && d[5] == 0.0,
            "{d}"
        );
        // centring of q2..q4 (not q1): ν = posture_gain (q_nominal − q)
        assert!((free[3] - c.posture_gain * (0.6 - 0.7)).abs() < 1e-15);
        assert_eq!(free[4], 0.0);
        assert_eq!(
            free[2], 0.0,
            "q1 has no centring term: the base follows instead"
        );
    }

    #[test]
    fn the_second_arm_is_repelled_at_its_own_inputs() {
        let c = control();
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut rc = RobotConfig::new(Platform::Unicycle, 0.3, [0.0; 3], arm);
        rc.n_arms = 2;
        rc.arms[1] = ArmConfig::new([0.2, 0.2], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let st = RobotState::initial(&rc);
        let kin = |a: usize| crate::robot::arm_kinematics(0.3, &rc.arms[a], &st.pose, &st.q[a]);
        let kins = [Some(kin(0)), Some(kin(1))];
        let free = objective_of::<10>(&c, &rc, &st, &kins);
        // arm 2's q3 at -0.9 with its range starting at -1.0: pushed up by 3 · 0.1
        rc.arms[1].q_min[2] = -1.0;
        let near = objective_of::<10>(&c, &rc, &st, &kins);
        let d = near - free;
        assert!((d[2 + 4 + 2] - 0.3).abs() < 1e-14, "{d}");
        assert!(
            d.iter().enumerate().all(|(i, x)| i == 8 || *x == 0.0),
            "{d}"
        );
    }

    #[test]
    fn a_sideways_nominal_arm_drives_along_its_own_bearing() {
        let c = ControlConfig {
            base_reach_gain: 2.0,
            base_heading_gain: 1.5,
            ..control()
        };
        let mut arm = ArmConfig::new([0.2, 0.1], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        (arm.q_nominal[0], arm.reach) = (0.5, 0.45);
        let rc = RobotConfig::new(Platform::Unicycle, 0.3, [0.0, 0.0, 0.3], arm);
        let mut st = RobotState::initial(&rc);
        st.q[0][0] = 0.8;
        let k = crate::robot::arm_kinematics(0.3, &rc.arms[0], &st.pose, &st.q[0]);
        let nu = objective_of::<6>(&c, &rc, &st, &[Some(k), None]);
        // the arm's bearing in the platform frame and its reach, from its kinematics
        let (dx, dy) = (k.h[0] - k.mount[0], k.h[1] - k.mount[1]);
        let bearing = dy.atan2(dx) - 0.3;
        let want_u = 2.0 * (dx.hypot(dy) - 0.45) * bearing.cos();
        let want_w = 1.5 * (bearing - 0.5);
        assert!((nu[0] - want_u).abs() < 1e-14, "{} vs {want_u}", nu[0]);
        assert!((nu[1] - want_w).abs() < 1e-14, "{} vs {want_w}", nu[1]);
        assert!(want_u.abs() > 1e-3 && want_w.abs() > 1e-3);
    }
}
