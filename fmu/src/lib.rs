//! FMI 2.0 Co-Simulation FMUs of comanip: the controller and the plant (DESIGN §7),
//! and the decentralized deployment's coordinator, robot controllers and network
//! (DESIGN §12).
//!
//! One shared library serves every model: the packager copies it into
//! `controller.fmu` as `binaries/linux64/controller.so`, into `plant.fmu` as
//! `binaries/linux64/plant.so`, and so on. At `fmi2Instantiate` it loads
//! `resources/fleet.toml`, builds the variable tables and their GUIDs, and the
//! GUID the master passes selects the model (any other GUID is refused).
//!
//! - [`fmi2`]: the C ABI (34 functions, state machine, panics → `fmi2Fatal`);
//! - [`model`]: the variable table, the [`model::Model`] trait, XML and GUID;
//! - [`error`]: [`error::ModelError`], what the models refuse and why;
//! - [`controller`], [`plant`]: the centralized pair; [`coordinator`], [`robot`],
//!   [`network`]: the decentralized models; [`resources`]: finding the fleet.

#![deny(missing_docs)]
// Index loops mirror the variable tables' structure (robot, arm, joint).
#![allow(clippy::needless_range_loop)]

pub mod controller;
pub mod coordinator;
pub mod error;
pub mod fmi2;
pub mod model;
pub mod network;
pub mod plant;
pub mod resources;
pub mod robot;
pub mod table;

use comanip_fleet::Fleet;
use error::ModelError;
use model::{Header, Model};

/// Which model: the centralized pair (controller, plant) or a piece of the
/// decentralized deployment (coordinator, one robot controller per robot, network;
/// DESIGN §12.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The controller FMU.
    Controller,
    /// The plant FMU.
    Plant,
    /// The formation coordinator FMU (task planning and eq. 7).
    Coordinator,
    /// The controller FMU of one robot (eq. 8), 0-based robot index.
    Robot(usize),
    /// The network FMU between coordinator and robots (delay, loss).
    Network,
}

impl Kind {
    /// Every model of a fleet with `n_robots` robots, in packaging order.
    pub fn all(n_robots: usize) -> Vec<Kind> {
        let mut v = vec![Kind::Controller, Kind::Plant, Kind::Coordinator];
        v.extend((0..n_robots).map(Kind::Robot));
        v.push(Kind::Network);
        v
    }
    /// The `modelIdentifier` (and binary name): `controller`, `plant`,
    /// `coordinator`, `robot-1` …, `network`.
    pub fn identifier(self) -> String {
        match self {
            Kind::Controller => "controller".into(),
            Kind::Plant => "plant".into(),
            Kind::Coordinator => "coordinator".into(),
            Kind::Robot(i) => format!("robot-{}", i + 1),
            Kind::Network => "network".into(),
        }
    }
    /// One-line description (`modelDescription.xml` `description`).
    pub fn description(self) -> String {
        match self {
            Kind::Controller => "comanip cooperative formation controller (planner, formation law eq. 7, kinematic law eq. 8)".into(),
            Kind::Plant => "comanip kinematic plant: mobile manipulators integrated with RK4".into(),
            Kind::Coordinator => "comanip formation coordinator (planner, formation law eq. 7): references for the robots' controllers".into(),
            Kind::Robot(i) => format!("comanip controller of robot {} (kinematic law eq. 8 from formation references; stops when they are stale)", i + 1),
            Kind::Network => "comanip network model between coordinator and robots: per-message delay and seeded loss".into(),
        }
    }
    /// The model's number in saved FMU states.
    pub fn code(self) -> u32 {
        match self {
            Kind::Controller => 1,
            Kind::Plant => 2,
            Kind::Coordinator => 3,
            Kind::Network => 4,
            Kind::Robot(i) => 16 + i as u32,
        }
    }
}

fn header<'a>(
    names: &'a (String, String),
    fleet: &Fleet,
    generated: Option<&'a str>,
) -> Header<'a> {
    Header {
        model_identifier: &names.0,
        description: &names.1,
        stop_time: fleet.duration(),
        step_size: fleet.step(),
        generated,
    }
}

/// The model of `kind` for a fleet, and its GUID.
pub fn build(
    kind: Kind,
    fleet: &Fleet,
    text: &str,
) -> Result<(Box<dyn Model>, String), ModelError> {
    let m: Box<dyn Model> = match kind {
        Kind::Controller => Box::new(controller::ControllerModel::new(fleet)?),
        Kind::Plant => Box::new(plant::PlantModel::new(fleet)?),
        Kind::Coordinator => Box::new(coordinator::CoordinatorModel::new(fleet)?),
        Kind::Robot(i) => Box::new(robot::RobotModel::new(fleet, i)?),
        Kind::Network => Box::new(network::NetworkModel::new(fleet)?),
    };
    let names = (kind.identifier(), kind.description());
    let g = model::guid(&header(&names, fleet, None), m.table(), text);
    Ok((m, g))
}

/// `modelDescription.xml` of `kind` for the fleet-file text `text`, with
/// `generationDateAndTime` = `generated` (ISO 8601) when given.
pub fn model_description(
    kind: Kind,
    text: &str,
    generated: Option<&str>,
) -> Result<String, String> {
    let fleet = comanip_fleet::parse(text).map_err(|e| e.to_string())?;
    let (m, g) = build(kind, &fleet, text).map_err(|e| e.to_string())?;
    let names = (kind.identifier(), kind.description());
    Ok(model::model_description(
        &header(&names, &fleet, generated),
        m.table(),
        &g,
    ))
}
