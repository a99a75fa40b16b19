//! Fleet files (DESIGN §6): TOML → the core's fixed-size [`FleetConfig`], read and
//! checked through the schema's parameter table (every key, default and range is a
//! row of `comanip_core::config`), with errors that name the key and what is wrong;
//! the native closed loop (controller + RK4 plant, zero-order hold, DESIGN §4.7); and
//! closed-loop CSV files whose columns are the FMU variable names.
//!
//! ```
//! let fleet = comanip_fleet::parse(r#"
//!     [formation]
//!     shape = [[1.2, 1.5708, 0.0]]
//!     [[robot]]
//!     platform = "unicycle"
//!       [[robot.arm]]
//!       links = [0.1, 0.35, 0.3, 0.1]
//!     [[robot]]
//!     platform = "omnidirectional"
//!     pose = [0.0, 1.2, 0.0]
//!       [[robot.arm]]
//!       links = [0.1, 0.35, 0.3, 0.1]
//! "#)?;
//! assert_eq!(fleet.config.n_ee(), 2);
//! assert_eq!(fleet.config.gains.k1[0], 0.5); // the schema default
//!
//! let err = comanip_fleet::parse("[[robot]]\nplatform = \"hovercraft\"").unwrap_err();
//! assert_eq!(err.key, "robot[1].platform");
//! # Ok::<(), comanip_fleet::FleetError>(())
//! ```

#![deny(missing_docs)]

mod csv;
pub mod generated;
mod load;
mod reference;
mod sim;
mod warnings;

pub use csv::{csv_header, csv_row, csv_signals, signal_value, write_csv};
pub use reference::{reference_fleet_path, REFERENCE_FLEETS};
pub use sim::{sample_time, simulate, simulate_config, Sample, SampleOf, SimError};

use comanip_core::{FleetConfig, ParamId};
use std::fmt;
use std::path::Path;

/// A loaded fleet file.
#[derive(Clone, Debug)]
pub struct Fleet {
    /// `name` (default: the file stem, or `"fleet"`).
    pub name: String,
    /// Robot names in file order.
    pub robot_names: Vec<String>,
    /// The core's configuration (simulation settings included).
    pub config: FleetConfig<f64>,
    /// Rows that may be one number for every component (`k1 = 0.5`) but which the
    /// file gave per component (`k1 = [...]`).
    pub listed: Vec<ParamId>,
    /// Non-fatal findings: unknown keys, keys a platform does not use, paths a
    /// car-like robot cannot follow.
    pub warnings: Vec<String>,
}

impl Fleet {
    /// Control period Δt, s (`[simulation] step`).
    pub fn step(&self) -> f64 {
        self.config.simulation.step
    }
    /// Default simulated duration, s (`[simulation] duration`).
    pub fn duration(&self) -> f64 {
        self.config.simulation.duration
    }
    /// True when row `id` may be one number for every component and the file gave
    /// it so (or not at all): the FMU then exposes one variable for all components.
    pub fn is_broadcast(&self, id: ParamId) -> bool {
        id.row().shape.broadcasts() && !self.listed.contains(&id)
    }
}

/// A fleet file that cannot be used: the key (a TOML path) and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetError {
    /// Offending key, e.g. `robot[2].arm[1].links`; empty for syntax errors.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for FleetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for FleetError {}

/// Reads and parses a fleet file; the name defaults to the file stem.
pub fn load(path: &Path) -> Result<Fleet, FleetError> {
    let text = std::fs::read_to_string(path).map_err(|e| FleetError {
        key: String::new(),
        message: format!("cannot read {}: {e}", path.display()),
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fleet".into());
    load::parse_named(&text, &stem)
}

/// Parses fleet-file text.
pub fn parse(text: &str) -> Result<Fleet, FleetError> {
    load::parse_named(text, "fleet")
}
