//! Errors of one controller or plant evaluation (DESIGN §10). Nothing in the core
//! panics: every bad input is an [`Error`] or a [`crate::ConfigError`].

use core::fmt;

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
    /// Robot `robot` has no finite command: J Jᵀ is singular in `paper` mode (the undamped
    /// law is undefined), or the solve or the command is not finite (an overflow).
    Singular {
        /// 0-based robot index.
        robot: usize,
    },
    /// An external reference was required (trajectory `external`) but not given,
    /// or given with the wrong length.
    Reference,
    /// A non-positive or non-finite step size.
    StepSize,
    /// A robot index past the fleet's robots.
    NoSuchRobot {
        /// The 0-based index given.
        robot: usize,
    },
    /// Fewer robot states (or commands) than the fleet has robots.
    Count {
        /// How many the fleet needs.
        expected: usize,
        /// How many were given.
        given: usize,
    },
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
                write!(
                    f,
                    "robot {}: singular Jacobian (paper mode) or non-finite command",
                    robot + 1
                )
            }
            Error::Reference => write!(f, "external reference missing or of wrong size"),
            Error::StepSize => write!(f, "step size must be finite and > 0"),
            Error::NoSuchRobot { robot } => write!(f, "there is no robot {}", robot + 1),
            Error::Count { expected, given } => {
                write!(
                    f,
                    "{given} robot states or commands given, the fleet has {expected}"
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn messages_name_the_problem_with_one_based_indices() {
        let cases = [
            (Error::NonFinite, "non-finite input"),
            (
                Error::FormationUndefined { k: 0 },
                "formation pair 1 undefined: end-effectors stacked vertically",
            ),
            (
                Error::Singular { robot: 2 },
                "robot 3: singular Jacobian (paper mode) or non-finite command",
            ),
            (
                Error::Reference,
                "external reference missing or of wrong size",
            ),
            (Error::StepSize, "step size must be finite and > 0"),
            (Error::NoSuchRobot { robot: 4 }, "there is no robot 5"),
            (
                Error::Count {
                    expected: 3,
                    given: 2,
                },
                "2 robot states or commands given, the fleet has 3",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
        }
    }
}
