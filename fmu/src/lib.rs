//! FMI 2.0 Co-Simulation FMUs of comanip: the controller and the plant (DESIGN §7).
//!
//! One shared library serves both models: the packager copies it into
//! `controller.fmu` as `binaries/linux64/controller.so` and into `plant.fmu` as
//! `binaries/linux64/plant.so`. At `fmi2Instantiate` it loads
//! `resources/fleet.toml`, builds both variable tables and their GUIDs, and the
//! GUID the master passes selects the model (any other GUID is refused).
//!
//! - [`fmi2`]: the C ABI (34 functions, state machine, panics → `fmi2Fatal`);
//! - [`model`]: the variable table, the [`model::Model`] trait, XML and GUID;
//! - [`error`]: [`error::ModelError`], what the models refuse and why;
//! - [`controller`], [`plant`]: the two models; [`resources`]: finding the fleet.

#![deny(missing_docs)]
// Index loops mirror the variable tables' structure (robot, arm, joint).
#![allow(clippy::needless_range_loop)]

pub mod controller;
pub mod error;
pub mod fmi2;
pub mod model;
pub mod plant;
pub mod resources;
pub mod table;

use comanip_fleet::Fleet;
use error::ModelError;
use model::{Header, Model};

/// Which of the two models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The controller FMU.
    Controller = 1,
    /// The plant FMU.
    Plant = 2,
}

impl Kind {
    /// The `modelIdentifier` (and binary name).
    pub fn identifier(self) -> &'static str {
        match self {
            Kind::Controller => "controller",
            Kind::Plant => "plant",
        }
    }
    /// One-line description (`modelDescription.xml` `description`).
    pub fn description(self) -> &'static str {
        match self {
            Kind::Controller => "comanip cooperative formation controller (planner, formation law eq. 7, kinematic law eq. 8)",
            Kind::Plant => "comanip kinematic plant: mobile manipulators integrated with RK4",
        }
    }
}

fn header<'a>(kind: Kind, fleet: &Fleet, generated: Option<&'a str>) -> Header<'a> {
    Header {
        model_identifier: kind.identifier(),
        description: kind.description(),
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
    };
    let g = model::guid(&header(kind, fleet, None), m.table(), text);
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
    Ok(model::model_description(
        &header(kind, &fleet, generated),
        m.table(),
        &g,
    ))
}
