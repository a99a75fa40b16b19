//! # comanip-core
//!
//! Coordinated, cooperative control of n ≥ 2 heterogeneous mobile manipulators
//! carrying one object (Molina & Ortiz), as corrected in `docs/DESIGN.md`.
//! `no_std`, no allocation, fixed capacity ([`MAX_ROBOTS`], [`MAX_EE`]), generic over
//! the scalar ([`Real`]: `f32` for MCUs, `f64` for simulation), and panic-free:
//! every bad input is an [`Error`] or [`ConfigError`].
//!
//! The modules mirror the paper's layers, one place per equation:
//!
//! | layer | module | equations |
//! |---|---|---|
//! | task planning | [`planning`] | DESIGN §5 |
//! | formation control | [`formation`] | f, f⁻¹, J_F⁻¹ (paper eqs. 3–4), the formation law eq. 7; DESIGN §3, §4.2 |
//! | kinematic control | [`kinematic`] | eq. 8 in both modes, robust parts as submodules; DESIGN §4.3–4.5 |
//! | robot | [`robot`], [`plant`] | eqs. 1–2, fleet forward kinematics, platform motion, RK4; DESIGN §2 |
//! | the step | [`control`] | the layers composed; DESIGN §4 |
//! | decentralized | [`coordinator`], [`robot_controller`], [`wire`] | eq. 7 on a coordinator, eq. 8 on each robot, their messages; DESIGN §12 |
//!
//! The configuration is declared once, as the parameter table of [`config`] (see
//! [`schema`]); the signals (FMU variables, CSV columns) are the table of [`signals`].
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(
    test,
    allow(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

#[cfg(test)]
extern crate std;

pub mod config;
pub mod control;
pub mod coordinator;
pub mod defaults;
pub mod digest;
pub mod error;
pub mod f64math;
pub mod fastmath;
pub mod fields;
pub mod formation;
pub mod kinds;
pub mod kinematic;
pub mod linalg;
pub mod output;
pub mod planning;
pub mod plant;
pub mod robot;
pub mod robot_controller;
pub mod scalar;
pub mod schema;
pub mod signals;
pub mod status;
pub mod wire;

#[cfg(test)]
#[path = "tests/decentralized.rs"]
mod decentralized_tests;
#[cfg(test)]
#[path = "tests/numpy_golden.rs"]
mod numpy_golden;

pub use config::{
    ArmConfig, At, ConfigError, ControlConfig, FleetConfig, FormationConfig, Gains, ParamId,
    RobotConfig, SimulationConfig, Trajectory, JOINTS, MAX_ARMS, MAX_EE, MAX_ROBOTS, MAX_SHAPES,
    MAX_ZETA, PARAMS, RULES,
};
pub use control::{Controller, History};
pub use coordinator::Coordinator;
pub use error::Error;
pub use kinds::{ControlMode, Platform, ThetaMode, TrajectoryKind, Weighting};
pub use output::{Output, Reference};
pub use plant::Plant;
pub use robot::{RobotCommand, RobotState, MAX_INPUTS};
pub use robot_controller::{
    ReferenceError, RobotController, RobotMemory, RobotOutput, RobotReference,
};
pub use scalar::Real;
pub use status::Status;
