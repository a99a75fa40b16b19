//! The 34 `extern "C"` functions of FMI 2.0 Co-Simulation. Each one reads the
//! master's pointers and hands over to [`enter`](super::state::enter) with its
//! [`fun`](super::state::fun) constant (name and allowed states); the work is
//! done in the modules of its concern.
//!
//! # Safety
//! Every function follows the FMI 2.0 calling conventions: a non-null
//! component is one `fmi2Instantiate` returned and not yet freed, arrays hold
//! the number of elements passed with them, strings are NUL-terminated, and no
//! two calls on one instance run at the same time.

mod cosim;
mod fmu_state;
mod lifecycle;
mod values;

pub use cosim::*;
pub use fmu_state::*;
pub use lifecycle::*;
pub use values::*;
