//! The FMI 2.0 Co-Simulation C ABI: all 34 `fmi2*` functions, modelled on the
//! Reference-FMUs' `fmi2Functions.c` and split by concern:
//!
//! - `types`: the C types, status constants and callback struct;
//! - `state`: the state machine, the allowed-state mask of every function next
//!   to its name (`state::fun`), the [`Instance`] and `state::enter`, the one
//!   place that checks the instance pointer and the state, catches panics
//!   (→ `fmi2Fatal`, logged) and logs the call;
//! - `instantiate`: the arguments of `fmi2Instantiate`, the fleet and the GUID;
//! - `access`: per-value-reference checks and the get/set loops;
//! - `snapshot`: FMU states and their byte format;
//! - `exports`: the `extern "C"` functions, which read the master's pointers
//!   and delegate to the modules above and to a [`Model`](crate::model::Model).
//!
//! Error policy (FMI 2.0 §2.1.3): a call in the wrong state returns `fmi2Error`
//! with "Illegal call sequence" and changes nothing. Any other error (invalid
//! value reference, NaN/Inf, non-positive step, model error) returns `fmi2Error`
//! and puts the instance in the *error* state, from which `fmi2Get*`,
//! `fmi2SetFMUstate`, `fmi2Reset` and `fmi2FreeInstance` are allowed.

mod access;
mod exports;
mod instantiate;
mod snapshot;
mod state;
#[cfg(test)]
mod tests;
mod types;

pub use exports::*;
pub use state::Instance;
pub use types::{
    Fmi2Boolean, Fmi2Byte, Fmi2CallbackFunctions, Fmi2CallbackLogger, Fmi2Component,
    Fmi2ComponentEnvironment, Fmi2FMUstate, Fmi2Integer, Fmi2Real, Fmi2Status, Fmi2StatusKind,
    Fmi2String, Fmi2Type, Fmi2ValueReference, DISCARD, ERROR, FATAL, OK, WARNING,
};
