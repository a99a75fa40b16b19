//! What the controller takes and gives besides states: the external reference of the
//! `external` trajectory (DESIGN §5) and everything one step produces (DESIGN §4).

use crate::config::{MAX_EE, MAX_ROBOTS, MAX_ZETA};
use crate::formation::{Points, Zeta};
use crate::robot::RobotCommand;
use crate::scalar::Real;
use crate::status::Status;
use core::mem::MaybeUninit;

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
    /// Velocity commands per robot: a step writes the fleet's `n_robots` entries (every
    /// field finite: a command that would not be is an error) and leaves the ones past
    /// them as they were (zero from [`Output::zero`]); an error zeroes them all.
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
    /// Conditions met in the step (every robot's, and the formation's).
    pub status: Status,
    /// Conditions met by each robot's command (DAMPED, STEER_CLAMPED, LIMITED,
    /// JOINT_LIMITED, ACCEL_LIMITED).
    pub robot_status: [Status; MAX_ROBOTS],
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
            robot_status: [Status::default(); MAX_ROBOTS],
        }
    }
}

/// Where a controller step writes the robots' commands: into its [`Output`]
/// ([`IntoOutput`], what [`Controller::step`](crate::Controller::step) does), or into
/// the caller's own slots, written in place (`[MaybeUninit<C>]` for any `C` made from
/// a [`RobotCommand`]: the C API's caller-provided command array).
pub trait CommandSink<T> {
    /// Writes robot `i`'s command (0-based, fleet order); `out` is the step's output.
    fn put(&mut self, out: &mut Output<T>, i: usize, cmd: RobotCommand<T>);
    /// After a failed step, whose `out.commands` are already zero: the commands of
    /// the fleet's `n` robots are zero.
    fn stop(&mut self, out: &mut Output<T>, n: usize);
}

/// The commands go to [`Output::commands`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntoOutput;

impl<T> CommandSink<T> for IntoOutput {
    fn put(&mut self, out: &mut Output<T>, i: usize, cmd: RobotCommand<T>) {
        if let Some(c) = out.commands.get_mut(i) {
            *c = cmd;
        }
    }
    fn stop(&mut self, _out: &mut Output<T>, _n: usize) {}
}

/// The commands go to the slots, converted: robot `i`'s to slot `i` (none past the
/// slots' end); [`Output::commands`] is left as it was.
///
/// ```
/// use comanip_core::output::{CommandSink, Output};
/// use comanip_core::RobotCommand;
/// use core::mem::MaybeUninit;
///
/// let mut slots = [MaybeUninit::<RobotCommand<f64>>::uninit(); 2];
/// let mut out = Output::zero();
/// let mut cmd = RobotCommand::zero();
/// cmd.u = 0.5;
/// slots[..].put(&mut out, 1, cmd);
/// // SAFETY: slot 1 was written just above.
/// assert_eq!(unsafe { slots[1].assume_init() }.u, 0.5);
/// assert_eq!(out.commands[1].u, 0.0);
/// ```
impl<T: Real, C: From<RobotCommand<T>>> CommandSink<T> for [MaybeUninit<C>] {
    fn put(&mut self, _out: &mut Output<T>, i: usize, cmd: RobotCommand<T>) {
        if let Some(c) = self.get_mut(i) {
            c.write(cmd.into());
        }
    }
    fn stop(&mut self, _out: &mut Output<T>, n: usize) {
        for c in self.iter_mut().take(n) {
            c.write(RobotCommand::zero().into());
        }
    }
}
