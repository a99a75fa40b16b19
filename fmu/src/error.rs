//! Typed errors of the models. They are `Copy`: a cached step result is
//! handed out again without allocating, and the export layer turns them into
//! log text only when it reports one.

use comanip_core::{ConfigError, Error};
use std::fmt;

/// Why a model refused a call (building it, a value, a step or an FMU state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelError {
    /// The fleet's configuration is refused by the core (building a model).
    InvalidFleet(ConfigError),
    /// The controller's step at communication time `t` (s) failed; its commands
    /// are zero.
    Controller {
        /// Communication time, s.
        t: f64,
        /// What the core reported.
        error: Error,
    },
    /// The plant's step from communication time `t` (s) failed; its state is
    /// unchanged.
    PlantStep {
        /// Communication time, s.
        t: f64,
        /// What the core reported.
        error: Error,
    },
    /// A parameter value the core refuses (not stored).
    Refused {
        /// The value passed.
        value: f64,
        /// What the core reported.
        error: ConfigError,
    },
    /// The plant's initial pose, joints or sub-steps are refused (not stored).
    InvalidInitialState(ConfigError),
    /// The variable cannot be written.
    NotSettable,
    /// The variable is not an integer.
    NotInteger,
    /// The plant's `substeps` must be ≥ 1.
    Substeps(i32),
    /// A value reference outside the table.
    InvalidValueReference(usize),
    /// The bytes of an FMU state have the wrong length.
    StateSize,
    /// The robot states of an FMU state are refused by the core.
    BadState(Error),
    /// A value outside its range (a sequence number, a network parameter).
    OutOfRange {
        /// What was set.
        name: &'static str,
        /// The value passed.
        value: f64,
    },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ModelError as E;
        match self {
            E::InvalidFleet(e) => write!(f, "invalid fleet: {e}"),
            E::Controller { t, error } => {
                write!(f, "controller at t = {t}: {error} (commands are zero)")
            }
            E::PlantStep { t, error } => write!(f, "plant step at t = {t}: {error}"),
            E::Refused { value, error } => write!(f, "value {value} refused: {error}"),
            E::InvalidInitialState(e) => write!(f, "invalid initial state: {e}"),
            E::NotSettable => write!(f, "not settable"),
            E::NotInteger => write!(f, "not an integer"),
            E::Substeps(v) => write!(f, "substeps must be >= 1, got {v}"),
            E::InvalidValueReference(vr) => write!(f, "invalid value reference {vr}"),
            E::StateSize => write!(f, "FMU state of the wrong size"),
            E::BadState(e) => write!(f, "FMU state: {e}"),
            E::OutOfRange { name, value } => write!(f, "{name} = {value} is out of range"),
        }
    }
}

impl std::error::Error for ModelError {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The messages FMU tests and masters match parts of (the former strings,
    /// with configuration errors now naming their key).
    #[test]
    fn messages_are_the_former_strings() {
        let cases = [
            (
                ModelError::Controller {
                    t: 0.25,
                    error: Error::StepSize,
                },
                "controller at t = 0.25: step size must be finite and > 0 (commands are zero)",
            ),
            (
                ModelError::PlantStep {
                    t: 1.0,
                    error: Error::NonFinite,
                },
                "plant step at t = 1: non-finite input",
            ),
            (
                ModelError::Refused {
                    value: -1.5,
                    error: ConfigError::Value {
                        at: comanip_core::At::fleet(comanip_core::ParamId::K3),
                        value: -1.5,
                    },
                },
                "value -1.5 refused: gains.k3: must be >= 0, got -1.5",
            ),
            (
                ModelError::InvalidFleet(ConfigError::NoRobots),
                "invalid fleet: robot: the fleet has no robot",
            ),
            (ModelError::Substeps(0), "substeps must be >= 1, got 0"),
            (
                ModelError::BadState(Error::NonFinite),
                "FMU state: non-finite input",
            ),
        ];
        for (err, want) in cases {
            assert_eq!(err.to_string(), want);
        }
    }
}
