//! Kinematic control layer, paper eq. 8 (DESIGN §4.3), robot by robot: the
//! end-effector task of each arm, its solve in `paper` mode (W = I, λ = 0, ν = 0,
//! steering clamped after the solve) or `robust` mode (DESIGN §4.5), and the robot's
//! command. A dual-arm robot solves its two end-effectors together (6 rows).
//!
//! The robust mode's parts are submodules: [`weights`] (W), [`solve`] (the weighted
//! damped least-squares solve with its null-space projection), [`damping`] (KDL-style
//! variable damping), [`null_space`] (the objective ν), [`steering`] (car-like
//! steering and the yaw clamp with re-solve), [`limits`] (direction-keeping velocity
//! limits). [`shapes`] names the solves a controller carries code for.

pub mod damping;
pub mod limits;
pub mod null_space;
pub mod shapes;
pub mod solve;
pub mod steering;
pub mod weights;

use crate::config::{ControlConfig, Gains, RobotConfig, JOINTS, MAX_ARMS};
use crate::error::Error;
use crate::formation::Vec3;
use crate::kinds::{ControlMode, Platform};
use crate::linalg::put;
use crate::robot::{ArmKinematics, Input, RobotCommand, RobotState, MAX_INPUTS};
use crate::scalar::{all_finite, Real};
use crate::status::Status;
use nalgebra::{SMatrix, SVector};

/// The kinematic law's inputs for one robot: its measured state, the forward
/// kinematics of its arms and each arm's end-effector task velocity.
pub struct RobotTask<'a, T> {
    /// The robot's configuration.
    pub config: &'a RobotConfig<T>,
    /// Its measured state.
    pub state: &'a RobotState<T>,
    /// Forward kinematics of each active arm, in arm order (a `None` or missing
    /// entry contributes no Jacobian rows).
    pub kins: &'a [Option<ArmKinematics<T>>],
    /// Task velocity of each arm's end-effector, `ḣ_ref + k3 tanh(k4 (h_d − h))`, m/s.
    pub target: [Vec3<T>; MAX_ARMS],
    /// The robot's previous command (the acceleration limits act on the change).
    pub prev: &'a RobotCommand<T>,
    /// The control period this command holds for, s.
    pub dt: T,
    /// What the robust mode needs of the robot's configuration ([`Prepared::of`]).
    pub prepared: &'a Prepared<T>,
}

/// What eq. 8's robust mode needs of a robot that depends only on its configuration
/// and the fleet's `[control]` section: computed once by a controller (on creation and
/// on a retune) instead of every period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prepared<T> {
    /// The robot's nominal virtual arm (the null-space objective's base-follows term).
    pub nominal: null_space::Nominal<T>,
    /// Its velocity limits and which limit passes apply.
    pub rates: limits::Rates<T>,
}

impl<T: Real> Prepared<T> {
    /// Of robot `rc` under the fleet's `[control]` section `control`.
    pub fn of(control: &ControlConfig<T>, rc: &RobotConfig<T>) -> Self {
        Prepared {
            nominal: null_space::Nominal::of(rc),
            rates: limits::Rates::of(control, rc),
        }
    }
}

impl<'a, T: Real> RobotTask<'a, T> {
    /// The task of a robot whose arms have kinematics `kins` and references
    /// `h_d`, `ḣ_ref` (per arm, m and m/s): target = [`task_velocity`] per arm.
    /// `prepared` is [`Prepared::of`] the robot's configuration.
    ///
    /// Inlined, as [`finish_command`] and [`crate::robot::arm_kinematics`]: the fleet's
    /// and a robot's controller both call them, and a library with both (the C API)
    /// would otherwise call them out of line on every robot's step.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn new(
        config: &'a RobotConfig<T>,
        state: &'a RobotState<T>,
        kins: &'a [Option<ArmKinematics<T>>],
        reference: (&[Vec3<T>], &[Vec3<T>]),
        gains: &Gains<T>,
        prev: &'a RobotCommand<T>,
        dt: T,
        prepared: &'a Prepared<T>,
    ) -> Self {
        let mut target = [[T::ZERO; 3]; MAX_ARMS];
        for (a, tg) in target.iter_mut().enumerate().take(config.n_arms) {
            if let (Some(Some(k)), Some(hd), Some(xr)) =
                (kins.get(a), reference.0.get(a), reference.1.get(a))
            {
                *tg = task_velocity(gains, &k.h, hd, xr);
            }
        }
        RobotTask {
            config,
            state,
            kins,
            target,
            prev,
            dt,
            prepared,
        }
    }
}

/// The task velocity of one end-effector (eq. 8's bracket): `ḣ_ref + k3 tanh(k4 h̃)`
/// with `h̃ = h_d − h`, per axis.
pub fn task_velocity<T: Real>(
    gains: &Gains<T>,
    h: &Vec3<T>,
    h_d: &Vec3<T>,
    xdot_ref: &Vec3<T>,
) -> Vec3<T> {
    let mut t = [T::ZERO; 3];
    for (ax, t_ax) in t.iter_mut().enumerate() {
        let g = |v: &[T]| v.get(ax).copied().unwrap_or(T::ZERO);
        let h_err = g(h_d) - g(h);
        *t_ax = g(xdot_ref) + g(&gains.k3) * Real::tanh(g(&gains.k4) * h_err);
    }
    t
}

/// Eq. 8 for robot `i`: its velocity command (every field finite), flags set in
/// `status`. Errors with [`Error::Singular`] when the paper-mode (undamped) system is
/// singular or the command is not finite. `SHAPES` ([`shapes`]) are the solves
/// compiled in: a robot none of them serves ([`shapes::solve_for`]), which a
/// controller's construction refuses ([`shapes::check`]), gets the error too. Not
/// inlined: one copy serves every robot of the step's loop (inlined, it costs
/// instructions as well as flash).
#[inline(never)]
pub fn robot_command<T: Real, const SHAPES: u8>(
    control: &ControlConfig<T>,
    i: usize,
    task: &RobotTask<'_, T>,
    status: &mut Status,
) -> Result<RobotCommand<T>, Error> {
    let rc = task.config;
    // The solve `shapes::solve_for` names, matched with the inputs and arms: each
    // solve's copy then knows the arm count, and the 3 × 6 and 6 × 10 ones the
    // platform's two inputs. `SHAPES & shape` first: a constant test, which leaves a
    // solve not carried out of the binary at every opt-level (through `solve_for`
    // alone, "z" linked all four).
    let serves = |shape: u8| {
        SHAPES & shape != 0 && shapes::solve_for(SHAPES, rc.platform, rc.n_arms) == shape
    };
    let v = match (rc.platform.inputs(), rc.n_arms) {
        (2, 1) if serves(shapes::TWO_INPUTS_ONE_ARM) => {
            solve_robot::<T, 3, 6>(control, task, status)
        }
        (_, 1) if serves(shapes::THREE_INPUTS_ONE_ARM) => {
            solve_robot::<T, 3, 7>(control, task, status)
        }
        (2, 2) if serves(shapes::TWO_INPUTS_TWO_ARMS) => {
            solve_robot::<T, 6, 10>(control, task, status)
        }
        (_, 2) if serves(shapes::THREE_INPUTS_TWO_ARMS) => {
            solve_robot::<T, 6, 11>(control, task, status)
        }
        _ => None,
    }
    .ok_or(Error::Singular { robot: i })?;
    let cmd = finish_command(control, rc, &v, task.prev, task.dt, status);
    // `v` is finite and δ bounded: only a car-like robot's ω = u tan δ / L can overflow.
    if Real::is_finite(cmd.omega) {
        Ok(cmd)
    } else {
        Err(Error::Singular { robot: i })
    }
}

/// The command of a velocity vector `v = [v_p; q̇…]`: a car-like platform's `(u, ω)`
/// becomes `(u, δ)`, and in robust mode δ's change from `prev` is rate-limited over the
/// period `dt` (DESIGN §4.5.5).
#[inline(always)]
pub fn finish_command<T: Real>(
    control: &ControlConfig<T>,
    rc: &RobotConfig<T>,
    v: &[T; MAX_INPUTS],
    prev: &RobotCommand<T>,
    dt: T,
    status: &mut Status,
) -> RobotCommand<T> {
    let mut cmd = command_of(rc, v, status);
    if control.mode == ControlMode::Robust && rc.platform == Platform::CarLike {
        let (_, yaw_limit) = limits::platform_speed_limits(control, rc);
        steering::limit_steer_rate(rc, prev, dt, yaw_limit, &mut cmd, status);
    }
    cmd
}

/// The robot's command from its velocity vector `v = [v_p; q̇_arm1; q̇_arm2]`; a
/// car-like platform's `(u, ω)` becomes `(u, δ)` (DESIGN §2).
/// Inlined into [`finish_command`]'s callers (see [`RobotTask::new`]).
#[inline(always)]
fn command_of<T: Real>(
    rc: &RobotConfig<T>,
    v: &[T; MAX_INPUTS],
    status: &mut Status,
) -> RobotCommand<T> {
    let x = |k: usize| v.get(k).copied().unwrap_or(T::ZERO);
    let mut cmd = RobotCommand::zero();
    cmd.u = x(0);
    match rc.platform {
        Platform::Unicycle => cmd.omega = x(1),
        Platform::Omnidirectional => {
            cmd.u_lat = x(1);
            cmd.omega = x(2);
        }
        Platform::CarLike => {
            (cmd.delta, cmd.omega) = steering::steer(rc, cmd.u, x(1), status);
        }
    }
    let p = rc.platform.inputs();
    for (a, dq) in cmd.dq.iter_mut().enumerate().take(rc.n_arms) {
        for (k, q) in dq.iter_mut().enumerate() {
            *q = x(p + JOINTS * a + k);
        }
    }
    cmd
}

/// The robot's Jacobian `J` (`R` = 3 rows per arm, `C` inputs; eq. 8) as far as it is
/// built by value: arm `a`'s rows `3a..3a + 3` hold its end-effector's columns
/// ([`ArmKinematics::jacobian`]), zero for an arm without kinematics. A one-arm robot's
/// `J` is all its arm's columns: it is built entry by entry, each column computed once
/// for its three rows, with no zero fill first. A two-arm robot's has the other arm's
/// joint columns zero: it is zero here, and [`two_arm_columns`] writes its arms'
/// columns in place. Inlined into both modes' solves: returned out of line, it is
/// copied (84 B per robot and step on an MCU).
#[inline(always)]
fn task_jacobian<T: Real, const R: usize, const C: usize>(
    task: &RobotTask<'_, T>,
) -> SMatrix<T, R, C> {
    let rc = task.config;
    if R != 3 {
        return SMatrix::zeros();
    }
    let (Some(Some(k)), Some(arm)) = (task.kins.first(), rc.arms().first()) else {
        return SMatrix::zeros();
    };
    let platform = rc.platform;
    let column = |c| Input::of(platform, 0, c).map(|i| k.column(arm, i));
    let mut last: Option<(usize, [T; 3])> = None;
    SMatrix::from_fn(|r, c| {
        let col = match last {
            Some((lc, col)) if lc == c => col,
            _ => column(c).unwrap_or([T::ZERO; 3]),
        };
        last = Some((c, col));
        col.get(r).copied().unwrap_or(T::ZERO)
    })
}

/// Writes a two-arm robot's arm columns into its zero [`task_jacobian`] `j`.
fn two_arm_columns<T: Real, const R: usize, const C: usize>(
    task: &RobotTask<'_, T>,
    j: &mut SMatrix<T, R, C>,
) {
    let rc = task.config;
    for (a, (k, arm)) in task.kins.iter().zip(rc.arms()).enumerate() {
        if let Some(k) = k {
            k.jacobian_columns(rc.platform, arm, a, |c, col| {
                for (ax, x) in col.into_iter().enumerate() {
                    put(j, 3 * a + ax, c, x);
                }
            });
        }
    }
}

/// The robot's task vector (eq. 8's right-hand side: its end-effectors' targets, 3 per
/// arm).
fn task_rhs<T: Real, const R: usize>(task: &RobotTask<'_, T>) -> SVector<T, R> {
    SVector::from_fn(|r, _| {
        let target = task.target.get(r / 3);
        target
            .and_then(|t| t.get(r % 3))
            .copied()
            .unwrap_or(T::ZERO)
    })
}

/// Solves eq. 8 for one robot. Returns the robot's velocity vector (first `C`
/// entries) or `None` when the undamped system is singular or the result not finite.
/// Paper mode: W = I, ν = 0, no damping ([`solve::least_squares`]); robust mode: the
/// weights ([`weights::w_inv`]), the null-space objective ([`null_space::objective`])
/// and variable damping, solved by [`robust_solve`].
fn solve_robot<T: Real, const R: usize, const C: usize>(
    control: &ControlConfig<T>,
    task: &RobotTask<'_, T>,
    status: &mut Status,
) -> Option<[T; MAX_INPUTS]> {
    let v: SVector<T, C> = match control.mode {
        ControlMode::Paper => {
            let mut j = task_jacobian::<T, R, C>(task);
            if R != 3 {
                two_arm_columns(task, &mut j);
            }
            solve::least_squares(&j, &task_rhs(task))?
        }
        ControlMode::Robust => robust_solve::<T, R, C>(control, task, status)?,
    };
    // The robot's C inputs only (the rest of `out` is zero).
    if !all_finite(&v.data.0) {
        return None;
    }
    let mut out = [T::ZERO; MAX_INPUTS];
    for (o, x) in out.iter_mut().zip(v.iter()) {
        *o = *x;
    }
    Some(out)
}

/// The robust mode's solve (DESIGN §4.5): the problem with its weights, damping and
/// null-space objective, its solve, the car-like yaw clamp with re-solve, the joint
/// ranges with re-solve, then the velocity and acceleration limits.
fn robust_solve<T: Real, const R: usize, const C: usize>(
    control: &ControlConfig<T>,
    task: &RobotTask<'_, T>,
    status: &mut Status,
) -> Option<SVector<T, C>> {
    // W⁻¹ and ν built once in place.
    let mut problem = solve::Problem::<T, R, C>::new(
        task_jacobian(task),
        task_rhs(task),
        weights::w_inv::<T, C>(task.config.platform.inputs(), control),
        null_space::objective::<T, C>(
            control,
            task.config,
            task.state,
            task.kins,
            &task.prepared.nominal,
            task.prepared.rates.ranged,
        ),
        Some((control.damping_threshold, control.damping_max)),
    );
    if R != 3 {
        two_arm_columns(task, &mut problem.j);
    }
    let rc = task.config;
    let p = rc.platform.inputs();
    let (mut v, damped) = problem.solve()?;
    if damped {
        status.set(Status::DAMPED);
    }
    if rc.platform == Platform::CarLike {
        v = steering::clamp_yaw(rc, &mut problem, v, status)?;
    }
    let rates = &task.prepared.rates;
    let mut window = limits::Window::of_speeds(rates);
    window.limit(rates, rc, task.state, task.prev, task.dt);
    v = limits::joint_ranges(&window, p, &mut problem, v, status)?;
    limits::limit_rates(&window, &mut v, status);
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ArmConfig, FleetConfig};

    /// The steering's change is rate-limited in robust mode and for a car-like
    /// platform only; paper mode and the other platforms keep the solve's command.
    #[test]
    fn only_a_robust_car_has_its_steering_rate_limited() {
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut car = RobotConfig::new(Platform::CarLike, 0.3, [0.0; 3], arm);
        (car.wheelbase, car.max_steer, car.max_steer_rate) = (0.5, 0.6, 1.0);
        let mut control = FleetConfig::<f64>::empty().control;
        let mut v = [0.0; MAX_INPUTS];
        (v[0], v[1]) = (0.5, 0.4); // u, ω: δ = atan(L ω / u) = atan(0.4) ≈ 0.38 rad
        let (prev, dt) = (RobotCommand::zero(), 0.01);
        control.mode = ControlMode::Robust;
        let mut status = Status::default();
        let c = finish_command(&control, &car, &v, &prev, dt, &mut status);
        // from δ = 0 at 1 rad/s for 0.01 s, and ω = u tan δ / L to match
        assert!((c.delta - 0.01).abs() < 1e-15, "{c:?}");
        assert!(
            (c.omega - 0.5 * f64::tan(0.01) / 0.5).abs() < 1e-15,
            "{c:?}"
        );
        assert!(status.has(Status::ACCEL_LIMITED));
        control.mode = ControlMode::Paper;
        let mut status = Status::default();
        let c = finish_command(&control, &car, &v, &prev, dt, &mut status);
        assert!((c.delta - f64::atan(0.4)).abs() < 1e-15, "{c:?}");
        assert!(!status.has(Status::ACCEL_LIMITED));
        control.mode = ControlMode::Robust;
        let uni = RobotConfig::new(Platform::Unicycle, 0.3, [0.0; 3], arm);
        let c = finish_command(&control, &uni, &v, &prev, dt, &mut status);
        assert_eq!((c.u, c.omega, c.delta), (0.5, 0.4, 0.0));
        assert!(!status.has(Status::ACCEL_LIMITED));
    }
}
