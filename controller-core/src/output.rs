//! What the controller takes and gives besides states: the external reference of the
//! `external` trajectory (DESIGN §5) and everything one step produces (DESIGN §4).

use crate::config::{MAX_EE, MAX_ROBOTS, MAX_ZETA};
use crate::formation::{Points, Zeta};
use crate::robot::RobotCommand;
use crate::scalar::Real;
use crate::status::Status;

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
