//! Robot layer (DESIGN §2, paper eqs. 1–2): platform motion, 4-DOF arm forward
//! kinematics with any mount point, the fleet's forward kinematics, and the analytic
//! end-effector Jacobian.

use crate::config::{ArmConfig, FleetConfig, RobotConfig, JOINTS, MAX_ARMS, MAX_EE};
use crate::kinds::Platform;
use crate::scalar::{all_finite, Real};

/// Maximum number of velocity inputs of one robot: 3 platform inputs + 2 × 4 joints.
pub const MAX_INPUTS: usize = 3 + MAX_ARMS * JOINTS;

/// Measured (or simulated) state of one robot. Laid out as in C (`pose`, then `q`), so
/// that a C struct holding the same two arrays in that order can be viewed as one.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState<T> {
    /// Platform pose `(x, y, ψ)`: m, m, rad.
    pub pose: [T; 3],
    /// Joints `q1..q4` of each arm, rad (rows past the robot's arm count unused).
    pub q: [[T; JOINTS]; MAX_ARMS],
}

/// Velocity command of one robot (DESIGN §2, §7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotCommand<T> {
    /// Forward speed `u`, m/s.
    pub u: T,
    /// Lateral speed `u_lat`, m/s (omnidirectional only, else 0).
    pub u_lat: T,
    /// Yaw rate `ω`, rad/s. For car-like robots: the yaw rate `u tan δ / L` that `delta` realises.
    pub omega: T,
    /// Steering angle `δ`, rad (car-like only, else 0).
    pub delta: T,
    /// Joint rates `q̇1..q̇4` of each arm, rad/s.
    pub dq: [[T; JOINTS]; MAX_ARMS],
}

impl<T: Real> RobotState<T> {
    /// All zeros.
    pub fn zero() -> Self {
        RobotState {
            pose: [T::ZERO; 3],
            q: [[T::ZERO; JOINTS]; MAX_ARMS],
        }
    }
    /// The initial state of a configured robot (pose0, q0).
    pub fn initial(cfg: &RobotConfig<T>) -> Self {
        let mut s = Self::zero();
        s.pose = cfg.pose0;
        for (q, arm) in s.q.iter_mut().zip(cfg.arms()) {
            *q = arm.q0;
        }
        s
    }
    /// True when the pose and the joints of the robot's arms are all finite.
    pub fn is_finite(&self, n_arms: usize) -> bool {
        let q = self.q.get(..n_arms).unwrap_or(&self.q);
        all_finite(core::slice::from_ref(&self.pose)) && all_finite(q)
    }
}

/// A robot state is a view of itself: the controller's steps take a slice of anything
/// that holds one (`&[S]` with `S: AsRef<RobotState<T>>`), e.g. a measurement with its
/// timestamp, read in place.
impl<T> AsRef<RobotState<T>> for RobotState<T> {
    fn as_ref(&self) -> &RobotState<T> {
        self
    }
}

impl<T: Real> RobotCommand<T> {
    /// A stopped robot.
    pub fn zero() -> Self {
        RobotCommand {
            u: T::ZERO,
            u_lat: T::ZERO,
            omega: T::ZERO,
            delta: T::ZERO,
            dq: [[T::ZERO; JOINTS]; MAX_ARMS],
        }
    }
    /// True when every field is finite.
    pub fn is_finite(&self) -> bool {
        all_finite(&[[self.u, self.u_lat, self.omega, self.delta]]) && all_finite(&self.dq)
    }
}

/// Horizontal reach `r` of an arm (DESIGN §2), m.
pub fn arm_reach<T: Real>(links: &[T; 4], q: &[T; 4]) -> T {
    let [_, l2, l3, l4] = *links;
    let [_, q2, q3, q4] = *q;
    l2 * Real::cos(q2) + l3 * Real::cos(q2 + q3) + l4 * Real::cos(q2 + q3 + q4)
}

/// Forward kinematics of one arm with its partial derivatives.
#[derive(Clone, Copy, Debug)]
pub struct ArmKinematics<T> {
    /// End-effector position `h = (hx, hy, hz)`, m.
    pub h: [T; 3],
    /// Mount point in the world `p = (px, py)`, m.
    pub mount: [T; 2],
    /// Horizontal reach `r`, m.
    pub r: T,
    /// `∂r/∂q2, ∂r/∂q3, ∂r/∂q4`, m/rad.
    pub dr: [T; 3],
    /// `∂za/∂q2, ∂za/∂q3, ∂za/∂q4`, m/rad.
    pub dz: [T; 3],
    /// `sin ψ, cos ψ`.
    pub s_psi: [T; 2],
    /// `sin(ψ+q1), cos(ψ+q1)`.
    pub s_psiq: [T; 2],
}

/// Evaluates the forward kinematics of every end-effector of the fleet, robot by
/// robot and arm by arm (DESIGN §1 numbering), from the robots' `states` (one per robot,
/// anything that holds a [`RobotState`]). Returns the number written (M, or fewer when
/// `states` has fewer robots).
pub fn fleet_kinematics<T: Real, S: AsRef<RobotState<T>>>(
    cfg: &FleetConfig<T>,
    states: &[S],
    kin: &mut [Option<ArmKinematics<T>>; MAX_EE],
) -> usize {
    let mut e = 0;
    for (r, s) in cfg.robots().iter().zip(states) {
        let s = s.as_ref();
        for (arm, q) in r.arms().iter().zip(s.q.iter()) {
            if let Some(slot) = kin.get_mut(e) {
                *slot = Some(arm_kinematics(r.height, arm, &s.pose, q));
            }
            e += 1;
        }
    }
    e
}

/// Forward kinematics of one arm on a platform at `pose` (paper eq. 1, DESIGN §2).
/// Inlined into the fleet's and a robot's controller alike (see
/// [`crate::kinematic::RobotTask::new`]).
#[inline(always)]
pub fn arm_kinematics<T: Real>(
    height: T,
    arm: &ArmConfig<T>,
    pose: &[T; 3],
    q: &[T; JOINTS],
) -> ArmKinematics<T> {
    let [x, y, psi] = *pose;
    let [q1, q2, q3, q4] = *q;
    let [l1, l2, l3, l4] = arm.links;
    let [mx, my] = arm.mount;
    let (s2, c2) = Real::sin_cos(q2);
    let (s23, c23) = Real::sin_cos(q2 + q3);
    let (s234, c234) = Real::sin_cos(q2 + q3 + q4);
    let (sp, cp) = Real::sin_cos(psi);
    let (spq, cpq) = Real::sin_cos(psi + q1);
    let r = l2 * c2 + l3 * c23 + l4 * c234;
    let za = l1 + l2 * s2 + l3 * s23 + l4 * s234;
    let px = x + mx * cp - my * sp;
    let py = y + mx * sp + my * cp;
    ArmKinematics {
        h: [px + r * cpq, py + r * spq, height + za],
        mount: [px, py],
        r,
        dr: [
            -(l2 * s2 + l3 * s23 + l4 * s234),
            -(l3 * s23 + l4 * s234),
            -(l4 * s234),
        ],
        dz: [
            l2 * c2 + l3 * c23 + l4 * c234,
            l3 * c23 + l4 * c234,
            l4 * c234,
        ],
        s_psi: [sp, cp],
        s_psiq: [spq, cpq],
    }
}

impl<T: Real> ArmKinematics<T> {
    /// The 3 × [`MAX_INPUTS`] Jacobian columns `∂h/∂v` of this end-effector for a robot
    /// of kind `platform` when this arm is arm `arm_index` (DESIGN §2 column list).
    /// Columns: platform inputs first (`u, ω` or `u, u_lat, ω`), then 4 joints per arm;
    /// the other arm's joint columns are zero.
    pub fn jacobian(
        &self,
        platform: Platform,
        arm: &ArmConfig<T>,
        arm_index: usize,
    ) -> [[T; 3]; MAX_INPUTS] {
        core::array::from_fn(|c| {
            let input = Input::of(platform, arm_index, c);
            input.map_or([T::ZERO; 3], |i| self.column(arm, i))
        })
    }

    /// The nonzero columns of [`ArmKinematics::jacobian`], each given to `put` with its
    /// input index: the platform's, then this arm's four joints (the caller's
    /// matrix keeps the other arm's zeros, and no 3 × `MAX_INPUTS` copy is made).
    pub fn jacobian_columns(
        &self,
        platform: Platform,
        arm: &ArmConfig<T>,
        arm_index: usize,
        mut put: impl FnMut(usize, [T; 3]),
    ) {
        put(0, self.column(arm, Input::U));
        let mut c = 1;
        if platform == Platform::Omnidirectional {
            put(c, self.column(arm, Input::ULat));
            c += 1;
        }
        put(c, self.column(arm, Input::Omega));
        let start = platform.inputs() + JOINTS * arm_index;
        for k in 0..JOINTS {
            put(start + k, self.column(arm, Input::Joint(k)));
        }
    }

    /// The Jacobian column `∂h/∂v` of `input` (a joint's past the arm's fourth: zero).
    /// Inlined: its callers name the input, and only that column's terms remain.
    #[inline(always)]
    pub(crate) fn column(&self, arm: &ArmConfig<T>, input: Input) -> [T; 3] {
        let z = T::ZERO;
        let [sp, cp] = self.s_psi;
        let [spq, cpq] = self.s_psiq;
        let r = self.r;
        match input {
            Input::U => [cp, sp, z],
            Input::ULat => [-sp, cp, z],
            Input::Omega => {
                let [mx, my] = arm.mount;
                [
                    -(mx * sp + my * cp) - r * spq,
                    (mx * cp - my * sp) + r * cpq,
                    z,
                ]
            }
            Input::Joint(0) => [-r * spq, r * cpq, z],
            Input::Joint(k) => match (self.dr.get(k - 1), self.dz.get(k - 1)) {
                (Some(&dr), Some(&dz)) => [cpq * dr, spq * dr, dz],
                _ => [z; 3],
            },
        }
    }
}

/// The input a Jacobian column belongs to, as seen from one arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Input {
    /// Forward speed.
    U,
    /// Lateral speed (omnidirectional platforms).
    ULat,
    /// Yaw rate (a car-like platform's too, before it becomes a steering angle).
    Omega,
    /// This arm's joint `k` (0-based).
    Joint(usize),
}

impl Input {
    /// Input `c` (0-based, the command vector's order) of a robot of kind `platform`
    /// as seen from its arm `arm_index`: `None` for the other arm's joints and past
    /// the robot's inputs.
    pub(crate) fn of(platform: Platform, arm_index: usize, c: usize) -> Option<Self> {
        let p = platform.inputs();
        match c {
            0 => Some(Input::U),
            _ if c + 1 < p => Some(Input::ULat),
            _ if c + 1 == p => Some(Input::Omega),
            _ => match c.checked_sub(p + JOINTS * arm_index) {
                Some(k) if k < JOINTS => Some(Input::Joint(k)),
                _ => None,
            },
        }
    }
}

/// Time derivative of a robot's state under a command (DESIGN §2 motion table):
/// unicycle `(u, ω)`, omnidirectional `(u, u_lat, ω)`, car-like `(u, δ)` with
/// `ψ̇ = u tan δ / L` (δ limited to ±δmax, the steering stop); joints `q̇`.
pub fn state_derivative<T: Real>(
    cfg: &RobotConfig<T>,
    state: &RobotState<T>,
    cmd: &RobotCommand<T>,
) -> RobotState<T> {
    let (sp, cp) = Real::sin_cos(state.pose[2]);
    let (dx, dy, dpsi) = match cfg.platform {
        Platform::Unicycle => (cmd.u * cp, cmd.u * sp, cmd.omega),
        Platform::Omnidirectional => (
            cmd.u * cp - cmd.u_lat * sp,
            cmd.u * sp + cmd.u_lat * cp,
            cmd.omega,
        ),
        Platform::CarLike => {
            let delta = cmd.delta.clamp_abs(cfg.max_steer);
            (
                cmd.u * cp,
                cmd.u * sp,
                cmd.u * Real::tan(delta) / cfg.wheelbase,
            )
        }
    };
    let mut d = RobotState::zero();
    d.pose = [dx, dy, dpsi];
    for (dq, c) in d.q.iter_mut().zip(cmd.dq.iter()).take(cfg.n_arms) {
        *dq = *c;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> ArmConfig<f64> {
        ArmConfig::new([0.2, -0.1], [0.1, 0.35, 0.3, 0.15], [0.0, 0.6, -0.9, 0.3])
    }

    fn robot(platform: Platform) -> RobotConfig<f64> {
        let mut r = RobotConfig::new(platform, 0.3, [0.0; 3], arm());
        r.wheelbase = 0.5;
        r.max_steer = 0.4;
        r
    }

    /// The one-arm solve builds its Jacobian from `Input::of` and `column`, the two-arm
    /// solve from `jacobian_columns`: the same columns, bit for bit, each where it
    /// belongs, and every other column zero.
    #[test]
    fn jacobian_columns_are_the_jacobians_nonzero_columns() {
        let (a, q) = (arm(), [0.4, 0.6, -0.9, 0.3]);
        let k = arm_kinematics(0.3, &a, &[0.5, -0.2, 0.8], &q);
        for platform in [
            Platform::Unicycle,
            Platform::CarLike,
            Platform::Omnidirectional,
        ] {
            for arm_index in 0..MAX_ARMS {
                let mut cols = [[f64::NAN; 3]; MAX_INPUTS];
                let mut puts = 0;
                k.jacobian_columns(platform, &a, arm_index, |c, col| {
                    cols[c] = col;
                    puts += 1;
                });
                assert_eq!(puts, platform.inputs() + JOINTS);
                let full = k.jacobian(platform, &a, arm_index);
                for (c, (put, want)) in cols.iter().zip(&full).enumerate() {
                    let input = Input::of(platform, arm_index, c);
                    match input {
                        Some(_) => assert_eq!(put, want, "{platform:?} arm {arm_index} column {c}"),
                        None => assert!(put[0].is_nan() && *want == [0.0; 3], "column {c}"),
                    }
                }
            }
        }
    }

    #[test]
    fn reach_is_the_horizontal_distance_from_mount_to_end_effector() {
        let a = arm();
        for q in [
            [0.3, 0.6, -0.9, 0.3],
            [-1.0, 1.2, 0.4, -0.7],
            [2.0, -0.3, -1.5, 2.5],
        ] {
            let pose = [0.4, -0.2, 0.9];
            let k = arm_kinematics(0.3, &a, &pose, &q);
            let r = arm_reach(&a.links, &q);
            assert_eq!(k.r, r);
            let dist = f64::hypot(k.h[0] - k.mount[0], k.h[1] - k.mount[1]);
            assert!((dist - r.abs()).abs() < 1e-15, "{dist} vs {r}");
            // and the arm's direction is ψ + q1 (r signed)
            let dir = f64::atan2((k.h[1] - k.mount[1]) * r, (k.h[0] - k.mount[0]) * r);
            assert!((Real::wrap_angle(dir - pose[2] - q[0])).abs() < 1e-12);
            // height: mount height + l1 + vertical chain
            let z = 0.3
                + 0.1
                + 0.35 * q[1].sin()
                + 0.3 * (q[1] + q[2]).sin()
                + 0.15 * (q[1] + q[2] + q[3]).sin();
            assert!((k.h[2] - z).abs() < 1e-15);
        }
    }

    #[test]
    fn state_derivative_of_each_platform() {
        let mut st = RobotState::zero();
        st.pose = [1.0, 2.0, 0.7];
        let mut c = RobotCommand::zero();
        (c.u, c.u_lat, c.omega, c.delta) = (0.8, 0.3, -0.4, 0.2);
        c.dq = [[0.1, 0.2, 0.3, 0.4], [0.5, 0.6, 0.7, 0.8]];
        let (s, co) = (0.7f64.sin(), 0.7f64.cos());
        let d = state_derivative(&robot(Platform::Unicycle), &st, &c);
        assert_eq!(d.pose, [0.8 * co, 0.8 * s, -0.4]);
        assert_eq!(d.q[0], c.dq[0]);
        assert_eq!(d.q[1], [0.0; 4], "one arm: the second arm's rows stay zero");
        let d = state_derivative(&robot(Platform::Omnidirectional), &st, &c);
        assert_eq!(d.pose, [0.8 * co - 0.3 * s, 0.8 * s + 0.3 * co, -0.4]);
        let car = robot(Platform::CarLike);
        let d = state_derivative(&car, &st, &c);
        // x, y move along the heading at u (u_lat and ω ignored), ψ̇ = u tan δ / L
        assert_eq!(d.pose, [0.8 * co, 0.8 * s, 0.8 * 0.2f64.tan() / 0.5]);
        // δ beyond the stop acts as the stop
        c.delta = -1.0;
        let d = state_derivative(&car, &st, &c);
        assert_eq!(d.pose[2], 0.8 * (-0.4f64).tan() / 0.5);
        let mut two = robot(Platform::Unicycle);
        two.n_arms = 2;
        two.arms[1] = arm();
        assert_eq!(state_derivative(&two, &st, &c).q, c.dq);
    }

    #[test]
    fn finiteness_counts_only_the_robots_arms() {
        let mut st = RobotState::<f64>::zero();
        st.q[1][2] = f64::NAN;
        assert!(st.is_finite(1) && !st.is_finite(2));
        st.pose[1] = f64::INFINITY;
        assert!(!st.is_finite(1));
        let mut c = RobotCommand::<f64>::zero();
        assert!(c.is_finite());
        c.delta = f64::NAN;
        assert!(!c.is_finite());
        c.delta = 0.0;
        c.dq[1][3] = f64::NEG_INFINITY;
        assert!(!c.is_finite());
    }

    #[test]
    fn initial_state_and_fleet_kinematics() {
        let mut cfg = FleetConfig::<f64>::empty();
        let mut a = robot(Platform::Unicycle);
        a.pose0 = [1.0, 2.0, 0.5];
        a.n_arms = 2;
        a.arms[1] = ArmConfig::new([0.0, 0.3], [0.1, 0.3, 0.3, 0.1], [0.5, 0.1, 0.2, 0.3]);
        let b = robot(Platform::Omnidirectional);
        cfg.push_robot(a).unwrap();
        cfg.push_robot(b).unwrap();
        let s0 = RobotState::initial(&a);
        assert_eq!(s0.pose, [1.0, 2.0, 0.5]);
        assert_eq!(s0.q, [a.arms[0].q0, a.arms[1].q0]);
        let states = [s0, RobotState::initial(&b)];
        let mut kin = [None; MAX_EE];
        assert_eq!(fleet_kinematics(&cfg, &states, &mut kin), 3);
        let want = arm_kinematics(0.3, &a.arms[1], &s0.pose, &s0.q[1]).h;
        assert_eq!(kin[1].unwrap().h, want);
        assert!(kin[3].is_none());
        assert_eq!(fleet_kinematics(&cfg, &states[..1], &mut kin), 2);
    }
}
