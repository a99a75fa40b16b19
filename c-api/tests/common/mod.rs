//! Helpers of the C API's integration tests.
#![allow(dead_code, clippy::unwrap_used)]
use comanip_capi::comanip_measurement;
use comanip_core::{FleetConfig, Plant, Real};
use std::path::Path;

/// The reference fleet `name` (`examples/fleets/{name}.toml`), f64.
pub fn config(name: &str) -> FleetConfig<f64> {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    ::comanip_fleet::load(&::comanip_fleet::reference_fleet_path(root, name))
        .unwrap()
        .config
}

/// The plant's robot states as C measurements taken at `t`, s.
pub fn measurements<T: Real>(plant: &Plant<T>, t: f64) -> Vec<comanip_measurement<T>> {
    plant
        .states()
        .iter()
        .map(|s| comanip_measurement {
            timestamp: t,
            pose: s.pose,
            q: s.q,
        })
        .collect()
}
