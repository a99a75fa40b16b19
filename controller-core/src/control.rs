//! Control layers (SPEC §4): the formation law (paper eq. 7) and the kinematic
//! law (paper eq. 8), in `paper` and `robust` modes.

use crate::config::{
    ControlMode, FleetConfig, Platform, RobotConfig, Trajectory, JOINTS, MAX_ARMS, MAX_EE,
    MAX_ROBOTS, MAX_ZETA,
};
use crate::error::{ConfigError, Error};
use crate::formation::{wrap_error, Formation, Points, Vec3, Zeta};
use crate::linalg::{
    add_at, at, cholesky, cholesky_solve, eigenvalues_above, min_eigenvalue, mul_abt, mul_atv,
    mul_av, put,
};
use crate::planning;
use crate::robot::{arm_kinematics, ArmKinematics, RobotCommand, RobotState, MAX_INPUTS};
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector};

/// Conditions the controller met in one step (bit flags; none of them is an error).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status(pub u8);

impl Status {
    /// Robust mode: variable damping engaged for some robot (σ_min(J W^-½) < ε).
    pub const DAMPED: u8 = 1;
    /// A car-like robot's yaw rate or steering angle was clamped.
    pub const STEER_CLAMPED: u8 = 2;
    /// Robust mode: some robot's command was scaled down to its velocity limits.
    pub const LIMITED: u8 = 4;
    /// The measured formation is near rank loss of J_F⁻¹ (d_k or |cos φ_k| < 1e-3).
    pub const NEAR_SINGULAR: u8 = 8;

    /// True when flag `bit` is set.
    pub fn has(self, bit: u8) -> bool {
        self.0 & bit != 0
    }
    fn set(&mut self, bit: u8) {
        self.0 |= bit;
    }
}

/// An external reference: ζ_d and ζ̇_d (first 3M entries), for trajectory `external`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<T> {
    /// Desired formation ζ_d (m, rad).
    pub zeta_d: Zeta<T>,
    /// Its derivative ζ̇_d (m/s, rad/s).
    pub zeta_d_dot: Zeta<T>,
}

impl<T: Real> Reference<T> {
    /// All zeros.
    pub fn zero() -> Self {
        Reference {
            zeta_d: [T::ZERO; MAX_ZETA],
            zeta_d_dot: [T::ZERO; MAX_ZETA],
        }
    }
}

/// Everything one controller step produces. After an error only `commands` is
/// meaningful (all zero: a stopped fleet).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<T> {
    /// Velocity commands per robot.
    pub commands: [RobotCommand<T>; MAX_ROBOTS],
    /// Measured end-effector positions h (forward kinematics of the state), m.
    pub ee: Points<T>,
    /// Desired end-effector positions h_d = f⁻¹(ζ_d), m.
    pub ee_d: Points<T>,
    /// Measured formation ζ = f(h).
    pub zeta: Zeta<T>,
    /// Desired formation ζ_d.
    pub zeta_d: Zeta<T>,
    /// Its derivative ζ̇_d.
    pub zeta_d_dot: Zeta<T>,
    /// Formation error ζ̃ = ζ_d − ζ, angles wrapped to (−π, π].
    pub error: Zeta<T>,
    /// Lyapunov function V = ½ ζ̃ᵀζ̃ (paper eq. 6).
    pub lyapunov: T,
    /// Conditions met in the step.
    pub status: Status,
}

impl<T: Real> Output<T> {
    /// All zeros.
    pub fn zero() -> Self {
        Output {
            commands: [RobotCommand::zero(); MAX_ROBOTS],
            ee: [[T::ZERO; 3]; MAX_EE],
            ee_d: [[T::ZERO; 3]; MAX_EE],
            zeta: [T::ZERO; MAX_ZETA],
            zeta_d: [T::ZERO; MAX_ZETA],
            zeta_d_dot: [T::ZERO; MAX_ZETA],
            error: [T::ZERO; MAX_ZETA],
            lyapunov: T::ZERO,
            status: Status::default(),
        }
    }
}

/// The multi-layer controller: planning → formation law → kinematic law.
/// Stateless between steps: `step` depends only on its arguments and the configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<T> {
    cfg: FleetConfig<T>,
    formation: Formation,
}

/// Evaluates the forward kinematics of every end-effector of the fleet.
/// Returns the number of end-effectors written.
pub fn fleet_kinematics<T: Real>(
    cfg: &FleetConfig<T>,
    states: &[RobotState<T>],
    kin: &mut [Option<ArmKinematics<T>>; MAX_EE],
) -> usize {
    let mut e = 0;
    for (r, s) in cfg.robots().iter().zip(states) {
        for (arm, q) in r.arms().iter().zip(s.q.iter()) {
            if let Some(slot) = kin.get_mut(e) {
                *slot = Some(arm_kinematics(r.height, arm, &s.pose, q));
            }
            e += 1;
        }
    }
    e
}

impl<T: Real> Controller<T> {
    /// A controller for a validated configuration.
    pub fn new(cfg: FleetConfig<T>) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Controller {
            formation: Formation {
                m: cfg.n_ee(),
                weighting: cfg.formation.weighting,
            },
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FleetConfig<T> {
        &self.cfg
    }

    /// The formation chain.
    pub fn formation(&self) -> &Formation {
        &self.formation
    }

    /// Replaces the tunable parts (gains, trajectory, formation shape, robust
    /// parameters) after validating; the geometry and mode must not change.
    /// On error the controller is unchanged.
    pub fn retune(&mut self, cfg: &FleetConfig<T>) -> Result<(), ConfigError> {
        let mut next = self.cfg;
        next.gains = cfg.gains;
        next.trajectory = cfg.trajectory;
        next.formation.shape = cfg.formation.shape;
        next.formation.theta = cfg.formation.theta;
        next.robust = cfg.robust;
        next.validate()?;
        self.cfg = next;
        Ok(())
    }

    /// ζ_d and ζ̇_d at time `t`: from the planner, or from `reference` for `external`.
    fn desired(
        &self,
        t: T,
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<(), Error> {
        let n = self.cfg.n_zeta();
        match (self.cfg.trajectory, reference) {
            (Trajectory::External, Some(r)) => {
                let zd = r.zeta_d.get(..n).ok_or(Error::Reference)?;
                let zdd = r.zeta_d_dot.get(..n).ok_or(Error::Reference)?;
                if !zd.iter().chain(zdd).all(|x| Real::is_finite(*x)) {
                    return Err(Error::NonFinite);
                }
                out.zeta_d = r.zeta_d;
                out.zeta_d_dot = r.zeta_d_dot;
                Ok(())
            }
            (Trajectory::External, None) => Err(Error::Reference),
            (traj, _) => {
                planning::desired(
                    &traj,
                    &self.cfg.formation,
                    self.formation.m,
                    t,
                    &mut out.zeta_d,
                    &mut out.zeta_d_dot,
                );
                Ok(())
            }
        }
    }

    /// Formation control layer (paper eq. 7) at measured end-effector positions `h`:
    /// fills ζ, ζ_d, ζ̇_d, ζ̃, V and h_d = f⁻¹(ζ_d) in `out`, and writes
    /// `ẋ_ref = J_F⁻¹(ζ) (ζ̇_d + K1 tanh(K2 ζ̃))` into `xdot_ref[..M]`.
    pub fn formation_law(
        &self,
        t: T,
        h: &[Vec3<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
        xdot_ref: &mut Points<T>,
    ) -> Result<Status, Error> {
        let m = self.formation.m;
        if !Real::is_finite(t) {
            return Err(Error::NonFinite);
        }
        if !h.iter().take(m).flatten().all(|x| Real::is_finite(*x)) || h.len() < m {
            return Err(Error::NonFinite);
        }
        let mut status = Status::default();
        let cond = self.formation.forward(h, &mut out.zeta)?;
        if cond.near_singular {
            status.set(Status::NEAR_SINGULAR);
        }
        self.desired(t, reference, out)?;
        let n = 3 * m;
        let mut v = T::ZERO;
        let mut xi = [T::ZERO; MAX_ZETA];
        for i in 0..n.min(MAX_ZETA) {
            let (Some(e), Some(zd), Some(z)) =
                (out.error.get_mut(i), out.zeta_d.get(i), out.zeta.get(i))
            else {
                continue;
            };
            *e = *zd - *z;
        }
        wrap_error(m, &mut out.error);
        let g = &self.cfg.gains;
        for ((((x, e), zdd), k1), k2) in xi
            .iter_mut()
            .zip(out.error.iter())
            .zip(out.zeta_d_dot.iter())
            .zip(g.k1.iter())
            .zip(g.k2.iter())
            .take(n)
        {
            v += T::HALF * *e * *e;
            *x = *zdd + *k1 * Real::tanh(*k2 * *e);
        }
        out.lyapunov = v;
        self.formation.inverse(&out.zeta_d, &mut out.ee_d);
        self.formation
            .inverse_jacobian_apply(&out.zeta, &xi, xdot_ref);
        // Finite but absurd measurements (or references) can overflow ζ̃, V or ẋ_ref,
        // f32 first: refuse them rather than report a non-finite output (issue 7).
        let finite = |p: &Points<T>| p.iter().take(m).flatten().all(|x| Real::is_finite(*x));
        if !Real::is_finite(v) || !finite(xdot_ref) || !finite(&out.ee_d) {
            return Err(Error::NonFinite);
        }
        Ok(status)
    }

    /// One control period at time `t` (s) with the measured robot `states`
    /// (at least `n_robots` entries) and, for trajectory `external`, the reference.
    /// On error every command in `out` is zero and the error says why.
    pub fn step(
        &self,
        t: T,
        states: &[RobotState<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        let r = self.step_inner(t, states, reference, out);
        match r {
            Ok(s) => {
                out.status = s;
                Ok(s)
            }
            Err(e) => {
                out.commands = [RobotCommand::zero(); MAX_ROBOTS];
                out.status = Status::default();
                Err(e)
            }
        }
    }

    fn step_inner(
        &self,
        t: T,
        states: &[RobotState<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        let cfg = &self.cfg;
        let robots = cfg.robots();
        if states.len() < robots.len() {
            return Err(Error::NonFinite);
        }
        for (r, s) in robots.iter().zip(states) {
            if !s.is_finite(r.n_arms) {
                return Err(Error::NonFinite);
            }
        }
        let mut kin: [Option<ArmKinematics<T>>; MAX_EE] = [None; MAX_EE];
        let m = fleet_kinematics(cfg, states, &mut kin);
        for (h, k) in out.ee.iter_mut().zip(kin.iter()).take(m) {
            if let Some(k) = k {
                *h = k.h;
            }
        }
        let mut xdot_ref = [[T::ZERO; 3]; MAX_EE];
        let ee = out.ee;
        let mut status = self.formation_law(t, &ee, reference, out, &mut xdot_ref)?;

        // Kinematic control layer (paper eq. 8), robot by robot.
        let g = &cfg.gains;
        let mut e = 0;
        for (i, (rc, st)) in robots.iter().zip(states).enumerate() {
            let mut target = [[T::ZERO; 3]; MAX_ARMS];
            let mut kins = [None; MAX_ARMS];
            for a in 0..rc.n_arms {
                let (Some(tg), Some(Some(k)), Some(hd), Some(xr)) = (
                    target.get_mut(a),
                    kin.get(e),
                    out.ee_d.get(e),
                    xdot_ref.get(e),
                ) else {
                    continue;
                };
                for ax in 0..3 {
                    let (Some(t_ax), Some(&k3), Some(&k4)) =
                        (tg.get_mut(ax), g.k3.get(ax), g.k4.get(ax))
                    else {
                        continue;
                    };
                    let h_err = hd.get(ax).copied().unwrap_or(T::ZERO)
                        - k.h.get(ax).copied().unwrap_or(T::ZERO);
                    *t_ax = xr.get(ax).copied().unwrap_or(T::ZERO) + k3 * Real::tanh(k4 * h_err);
                }
                if let Some(slot) = kins.get_mut(a) {
                    *slot = Some(*k);
                }
                e += 1;
            }
            let cmd = self.robot_command(i, rc, st, &kins, &target, &mut status)?;
            if let Some(c) = out.commands.get_mut(i) {
                *c = cmd;
            }
        }
        for c in out.commands.iter_mut().skip(robots.len()) {
            *c = RobotCommand::zero();
        }
        Ok(status)
    }

    fn robot_command(
        &self,
        i: usize,
        rc: &RobotConfig<T>,
        st: &RobotState<T>,
        kins: &[Option<ArmKinematics<T>>; MAX_ARMS],
        target: &[[T; 3]; MAX_ARMS],
        status: &mut Status,
    ) -> Result<RobotCommand<T>, Error> {
        let v = match (rc.platform.inputs(), rc.n_arms) {
            (2, 1) => self.solve_robot::<3, 6>(rc, st, kins, target, status),
            (3, 1) => self.solve_robot::<3, 7>(rc, st, kins, target, status),
            (2, 2) => self.solve_robot::<6, 10>(rc, st, kins, target, status),
            (3, 2) => self.solve_robot::<6, 11>(rc, st, kins, target, status),
            _ => None,
        }
        .ok_or(Error::Singular { robot: i })?;
        let mut cmd = RobotCommand::zero();
        let p = rc.platform.inputs();
        cmd.u = v.first().copied().unwrap_or(T::ZERO);
        match rc.platform {
            Platform::Unicycle => cmd.omega = v.get(1).copied().unwrap_or(T::ZERO),
            Platform::Omnidirectional => {
                cmd.u_lat = v.get(1).copied().unwrap_or(T::ZERO);
                cmd.omega = v.get(2).copied().unwrap_or(T::ZERO);
            }
            Platform::CarLike => {
                // SPEC §2/§4: δ = clamp(atan(L ω / u), ±δmax); for u = 0, sign(ω) δmax.
                let omega = v.get(1).copied().unwrap_or(T::ZERO);
                let (l, dmax) = (rc.wheelbase, rc.max_steer);
                let raw = if cmd.u != T::ZERO {
                    Real::atan(l * omega / cmd.u)
                } else {
                    omega.signum0() * dmax
                };
                if raw.abs() > dmax + T::EPSILON * dmax {
                    status.set(Status::STEER_CLAMPED);
                }
                cmd.delta = raw.clamp_abs(dmax);
                cmd.omega = cmd.u * Real::tan(cmd.delta) / l;
            }
        }
        for (a, dq) in cmd.dq.iter_mut().enumerate().take(rc.n_arms) {
            for (k, x) in dq.iter_mut().enumerate() {
                *x = v.get(p + JOINTS * a + k).copied().unwrap_or(T::ZERO);
            }
        }
        Ok(cmd)
    }

    /// Solves eq. 8 for one robot with `R` task rows (3 per arm) and `C` inputs.
    /// Returns the robot's velocity vector (first `C` entries) or `None` when the
    /// undamped system is singular.
    fn solve_robot<const R: usize, const C: usize>(
        &self,
        rc: &RobotConfig<T>,
        st: &RobotState<T>,
        kins: &[Option<ArmKinematics<T>>; MAX_ARMS],
        target: &[[T; 3]; MAX_ARMS],
        status: &mut Status,
    ) -> Option<[T; MAX_INPUTS]> {
        let mut cols = [[[T::ZERO; 3]; MAX_INPUTS]; MAX_ARMS];
        for (a, (c, k)) in cols.iter_mut().zip(kins.iter()).enumerate() {
            if let (Some(k), Some(arm)) = (k, rc.arms().get(a)) {
                *c = k.jacobian(rc.platform, arm, a);
            }
        }
        let j = SMatrix::<T, R, C>::from_fn(|r, c| {
            cols.get(r / 3)
                .and_then(|cs| cs.get(c))
                .and_then(|col| col.get(r % 3))
                .copied()
                .unwrap_or(T::ZERO)
        });
        let rhs = SVector::<T, R>::from_fn(|r, _| {
            target
                .get(r / 3)
                .and_then(|t| t.get(r % 3))
                .copied()
                .unwrap_or(T::ZERO)
        });
        let p = rc.platform.inputs();
        let omega_idx = p - 1;
        let v = match self.cfg.mode {
            ControlMode::Paper => {
                let w_inv = SVector::<T, C>::repeat(T::ONE);
                let zero = SVector::<T, C>::zeros();
                let (v, _) = weighted_solve(&j, &w_inv, &rhs, &zero, None)?;
                v
            }
            ControlMode::Robust => {
                let rp = &self.cfg.robust;
                let w_inv = SVector::<T, C>::from_fn(|c, _| {
                    if c < p {
                        T::ONE / rp.platform_weight
                    } else {
                        T::ONE / rp.joint_weight
                    }
                });
                let nu = self.null_space_objective::<C>(rc, st, kins);
                let damping = Some((rp.damping_threshold, rp.damping_max));
                let (mut v, damped) = weighted_solve(&j, &w_inv, &rhs, &nu, damping)?;
                if damped {
                    status.set(Status::DAMPED);
                }
                if rc.platform == Platform::CarLike {
                    // Clamp the yaw rate to what the steering can realise at this speed
                    // and re-solve the remaining inputs for what the clamp refused.
                    let bound = |u: T| u.abs() * Real::tan(rc.max_steer) / rc.wheelbase;
                    let omega = at(&v, omega_idx, 0);
                    let lim = bound(at(&v, 0, 0));
                    if omega.abs() > lim {
                        status.set(Status::STEER_CLAMPED);
                        let omega_c = omega.clamp_abs(lim);
                        let mut j2 = j;
                        let mut rhs2 = rhs;
                        for r in 0..R {
                            let jr = at(&j, r, omega_idx);
                            if let Some(x) = rhs2.get_mut(r) {
                                *x -= jr * omega_c;
                            }
                            put(&mut j2, r, omega_idx, T::ZERO);
                        }
                        let mut nu2 = nu;
                        if let Some(x) = nu2.get_mut(omega_idx) {
                            *x = T::ZERO;
                        }
                        let (v2, damped2) = weighted_solve(&j2, &w_inv, &rhs2, &nu2, damping)?;
                        if damped2 {
                            status.set(Status::DAMPED);
                        }
                        v = v2;
                        let lim2 = bound(at(&v, 0, 0));
                        put(&mut v, omega_idx, 0, omega_c.clamp_abs(lim2));
                    }
                }
                // Direction-keeping limits: one common scale factor for the robot.
                let mut s = T::ONE;
                for c in 0..C {
                    let lim = if c == omega_idx {
                        rp.max_yaw_rate
                    } else if c < p {
                        rp.max_speed
                    } else {
                        rp.max_joint_rate
                    };
                    let x = at(&v, c, 0).abs();
                    if x * s > lim {
                        s = lim / x;
                    }
                }
                if s < T::ONE {
                    status.set(Status::LIMITED);
                    v *= s;
                }
                v
            }
        };
        let mut outv = [T::ZERO; MAX_INPUTS];
        for (o, x) in outv.iter_mut().zip(v.iter()) {
            *o = *x;
        }
        if !outv.iter().all(|x| Real::is_finite(*x)) {
            return None;
        }
        Some(outv)
    }

    /// Robust mode's null-space objective ν (SPEC §4).
    ///
    /// - Joint centring of q2..q4: `ν_q = k_p (q_nom − q)`.
    /// - Base follows its end-effector (replacing q1 centring). The robot's arms are
    ///   seen as one virtual arm from the mean mount point p̄ to the mean
    ///   end-effector h̄ (one arm: the arm itself); its nominal bearing b_n and reach
    ///   ρ_n come from each arm's `q_nominal` and `reach`. With the bearing error
    ///   `a = wrap(atan2(h̄ − p̄) − ψ − b_n)` and the reach error
    ///   `e_ρ = |h̄ − p̄| − ρ_n`: unicycle and car-like platforms turn towards the arm,
    ///   `ν_ω = k_h a`, and drive `ν_u = k_r e_ρ cos(a + b_n)` (SPEC §4's set-up for
    ///   `b_n = 0`); omnidirectional platforms also turn by `ν_ω = k_h a` and
    ///   translate by `k_r` times the offset of h̄ from its nominal place in the
    ///   platform frame. A dual-arm robot adds `k_h β` to `ν_ω`, β the bearing of
    ///   h2 − h1 relative to that of its mounts, so that it keeps its end-effector
    ///   pair parallel to its mount pair.
    fn null_space_objective<const C: usize>(
        &self,
        rc: &RobotConfig<T>,
        st: &RobotState<T>,
        kins: &[Option<ArmKinematics<T>>; MAX_ARMS],
    ) -> SVector<T, C> {
        let rp = &self.cfg.robust;
        let p = rc.platform.inputs();
        let omega_idx = p - 1;
        let mut nu = SVector::<T, C>::zeros();
        let inv_n = T::ONE / T::of_usize(rc.n_arms);
        let (sp, cp) = Real::sin_cos(st.pose[2]);
        // Means over the arms: end-effector and mount (world), nominal end-effector
        // and mount (platform frame).
        let (mut hx, mut hy, mut px, mut py) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
        let (mut nx, mut ny, mut mx, mut my) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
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
            if let Some(Some(kin)) = kins.get(a) {
                hx += kin.h[0] * inv_n;
                hy += kin.h[1] * inv_n;
                px += kin.mount[0] * inv_n;
                py += kin.mount[1] * inv_n;
            }
            let (sb, cb) = Real::sin_cos(arm.q_nominal[0]);
            nx += (arm.mount[0] + arm.reach * cb) * inv_n;
            ny += (arm.mount[1] + arm.reach * sb) * inv_n;
            mx += arm.mount[0] * inv_n;
            my += arm.mount[1] * inv_n;
        }
        let (dx, dy) = (hx - px, hy - py);
        let bn = Real::atan2(ny - my, nx - mx);
        let rho_n = Real::hypot(nx - mx, ny - my);
        let a = Real::wrap_angle(Real::atan2(dy, dx) - st.pose[2] - bn);
        add_at(&mut nu, omega_idx, 0, rp.base_heading_gain * a);
        if rc.platform == Platform::Omnidirectional {
            // Offset of h̄ from its nominal place, in the platform frame.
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
                rp.base_heading_gain * Real::wrap_angle(hb - pb),
            );
        }
        nu
    }
}

/// `v = J^# rhs + (I − J^# J) ν` with `J^# = W⁻¹Jᵀ(J W⁻¹ Jᵀ + λ²I)⁻¹` (SPEC §4).
/// `damping = Some((ε, λ_max))` enables KDL-style variable damping
/// `λ² = (1 − (σ_min/ε)²) λ_max²` when `σ_min(J W^-½) < ε`. Returns the velocity
/// and whether damping engaged; `None` if the system is singular.
fn weighted_solve<T: Real, const R: usize, const C: usize>(
    j: &SMatrix<T, R, C>,
    w_inv: &SVector<T, C>,
    rhs: &SVector<T, R>,
    nu: &SVector<T, C>,
    damping: Option<(T, T)>,
) -> Option<(SVector<T, C>, bool)> {
    let jw = SMatrix::<T, R, C>::from_fn(|r, c| at(j, r, c) * at(w_inv, c, 0));
    let mut a: SMatrix<T, R, R> = mul_abt(&jw, j);
    let mut damped = false;
    if let Some((eps, lambda_max)) = damping {
        let eps2 = eps * eps;
        // σ_min² = smallest eigenvalue of J W⁻¹ Jᵀ (R ≤ C here). Only its
        // comparison with ε² matters when it is certainly above ε² (the usual case),
        // which a cheap LDLᵀ test proves without the Jacobi iteration.
        let smin2 = if eigenvalues_above(&a, eps2) {
            eps2
        } else {
            min_eigenvalue(&a).max_of(T::ZERO)
        };
        if smin2 < eps2 {
            let lam2 = (T::ONE - smin2 / eps2) * lambda_max * lambda_max;
            if lam2 > T::ZERO {
                damped = true;
                for r in 0..R {
                    add_at(&mut a, r, r, lam2);
                }
            }
        }
    }
    let l = match cholesky(&a) {
        Some(l) => l,
        None if damping.is_some() => {
            // λ_max too small for the scalar's precision (f32 with damping_max ≲ 1e-3,
            // or damping_max = 0) at a singular J: raise λ² just above Cholesky's pivot
            // tolerance instead of failing — robust mode never reports `Singular`
            // (issue 7, found by the property tests).
            let mut scale = T::ZERO;
            for r in 0..R {
                scale = scale.max_of(at(&a, r, r).abs());
            }
            let floor = T::of(1024.0) * T::EPSILON * scale.max_of(T::EPSILON);
            for r in 0..R {
                add_at(&mut a, r, r, floor);
            }
            damped = true;
            cholesky(&a)?
        }
        None => return None,
    };
    let y = cholesky_solve(&l, rhs);
    let mut v: SVector<T, C> = mul_atv(&jw, &y);
    if nu.iter().any(|x| *x != T::ZERO) {
        let jn: SVector<T, R> = mul_av(j, nu);
        let yn = cholesky_solve(&l, &jn);
        let proj: SVector<T, C> = mul_atv(&jw, &yn);
        v += nu - proj;
    }
    Some((v, damped))
}
