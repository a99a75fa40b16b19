//! # comanip-core
//!
//! Coordinated, cooperative control of n ≥ 2 heterogeneous mobile manipulators
//! carrying one object (Molina & Ortiz), as corrected by the project's SPEC.
//! `no_std`, no allocation, fixed capacity ([`MAX_ROBOTS`], [`MAX_EE`]), generic over
//! the scalar ([`Real`]: `f32` for MCUs, `f64` for simulation), and panic-free:
//! every bad input is an [`Error`] or [`ConfigError`].
//!
//! The modules mirror the paper's layers:
//!
//! | layer | module | equations |
//! |---|---|---|
//! | task planning | [`planning`] | SPEC §5 |
//! | formation control | [`formation`], [`control::Controller::formation_law`] | paper eqs. 3, 4, 7; SPEC §3–4 |
//! | kinematic control | [`control`] | paper eq. 8; SPEC §4 |
//! | robot | [`robot`], [`plant`] | paper eqs. 1–2; SPEC §2 |
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod config;
pub mod control;
pub mod digest;
pub mod error;
pub mod fastmath;
pub mod formation;
pub mod linalg;
pub mod planning;
pub mod plant;
pub mod robot;
pub mod scalar;

pub use config::{
    ArmConfig, ControlMode, FleetConfig, FormationConfig, Gains, Platform, RobotConfig,
    RobustParams, ThetaMode, Trajectory, Weighting, JOINTS, MAX_ARMS, MAX_EE, MAX_ROBOTS,
    MAX_SHAPES, MAX_ZETA,
};
pub use control::{Controller, Output, Reference, Status};
pub use error::{ConfigError, Error};
pub use plant::Plant;
pub use robot::{RobotCommand, RobotState, MAX_INPUTS};
pub use scalar::Real;
