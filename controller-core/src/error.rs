//! Typed errors of the core. Nothing in the core panics: every bad input is one of these.

use core::fmt;

/// A configuration the controller or plant refuses ([`crate::FleetConfig::validate`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// The fleet has no robots.
    NoRobots,
    /// More robots than [`crate::MAX_ROBOTS`].
    TooManyRobots,
    /// A robot has no arm or more than [`crate::MAX_ARMS`].
    ArmCount {
        /// 0-based robot index.
        robot: usize,
    },
    /// Fewer than two end-effectors in the fleet.
    TooFewEndEffectors,
    /// More end-effectors than [`crate::MAX_EE`].
    TooManyEndEffectors,
    /// A NaN or infinite number (robot index if it belongs to a robot).
    NonFinite {
        /// 0-based robot index.
        robot: Option<usize>,
    },
    /// Negative platform height.
    NegativeHeight {
        /// 0-based robot index.
        robot: usize,
    },
    /// A negative or non-finite link length, or an arm with no horizontal links.
    LinkLength {
        /// 0-based robot index.
        robot: usize,
        /// 0-based arm index.
        arm: usize,
    },
    /// Negative nominal reach.
    NegativeReach {
        /// 0-based robot index.
        robot: usize,
        /// 0-based arm index.
        arm: usize,
    },
    /// Car-like wheelbase not positive.
    Wheelbase {
        /// 0-based robot index.
        robot: usize,
    },
    /// Car-like steering limit not in (0, π/2).
    MaxSteer {
        /// 0-based robot index.
        robot: usize,
    },
    /// Shape k (0-based) has d ≤ 0, |φ| ≥ π/2 or a non-finite value.
    Shape {
        /// 0-based shape index (k − 1).
        k: usize,
    },
    /// A negative or non-finite gain.
    Gain,
    /// A non-finite trajectory value, a negative radius or a non-positive period.
    Trajectory,
    /// A robust-mode parameter out of range (weights, threshold, limits must be > 0).
    Robust,
}

/// An error of one controller or plant evaluation. After an error the commands
/// written by the call are zero (a stopped fleet); other outputs are unspecified.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A NaN or infinite measurement, time, reference or command.
    NonFinite,
    /// The forward formation map is undefined: end-effectors of pair k (0-based)
    /// are stacked vertically (`hypot(Δx, Δy) = 0`).
    FormationUndefined {
        /// 0-based pair index (k − 1).
        k: usize,
    },
    /// `paper` mode only: J Jᵀ of robot `robot` is singular (the undamped law is undefined).
    Singular {
        /// 0-based robot index.
        robot: usize,
    },
    /// An external reference was required (trajectory `external`) but not given,
    /// or given with the wrong length.
    Reference,
    /// A non-positive or non-finite step size.
    StepSize,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ConfigError as E;
        match *self {
            E::NoRobots => write!(f, "the fleet has no robot"),
            E::TooManyRobots => write!(f, "more than {} robots", crate::MAX_ROBOTS),
            E::ArmCount { robot } => write!(f, "robot {}: 1 or 2 arms required", robot + 1),
            E::TooFewEndEffectors => write!(f, "at least 2 end-effectors required"),
            E::TooManyEndEffectors => write!(f, "more than {} end-effectors", crate::MAX_EE),
            E::NonFinite { robot: Some(r) } => write!(f, "robot {}: non-finite value", r + 1),
            E::NonFinite { robot: None } => write!(f, "non-finite value"),
            E::NegativeHeight { robot } => write!(f, "robot {}: negative height", robot + 1),
            E::LinkLength { robot, arm } => write!(
                f,
                "robot {} arm {}: link lengths must be finite and >= 0 (l2+l3+l4 > 0)",
                robot + 1,
                arm + 1
            ),
            E::NegativeReach { robot, arm } => {
                write!(f, "robot {} arm {}: negative reach", robot + 1, arm + 1)
            }
            E::Wheelbase { robot } => write!(f, "robot {}: wheelbase must be > 0", robot + 1),
            E::MaxSteer { robot } => {
                write!(f, "robot {}: max_steer must be in (0, pi/2)", robot + 1)
            }
            E::Shape { k } => write!(
                f,
                "shape {}: need d > 0, |phi| < pi/2, finite values",
                k + 1
            ),
            E::Gain => write!(f, "gains must be finite and >= 0"),
            E::Trajectory => write!(
                f,
                "trajectory: finite values, radius >= 0 and period > 0 required"
            ),
            E::Robust => write!(f, "robust-mode parameter out of range"),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite => write!(f, "non-finite input"),
            Error::FormationUndefined { k } => write!(
                f,
                "formation pair {} undefined: end-effectors stacked vertically",
                k + 1
            ),
            Error::Singular { robot } => {
                write!(f, "robot {}: singular Jacobian (paper mode)", robot + 1)
            }
            Error::Reference => write!(f, "external reference missing or of wrong size"),
            Error::StepSize => write!(f, "step size must be finite and > 0"),
        }
    }
}
