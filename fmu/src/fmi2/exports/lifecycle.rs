//! Platform and version, logging, creation and destruction, initialisation,
//! termination and reset (FMI 2.0 §2.1.4–§2.1.6).

use crate::fmi2::instantiate::{create, Request};
use crate::fmi2::state::{enter, fun, Instance, INITIALIZATION_MODE, INSTANTIATED};
use crate::fmi2::state::{STEP_COMPLETE, TERMINATED_STATE};
use crate::fmi2::types::*;
use crate::model::LOG_CATEGORIES;
use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Returns `"default"`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// Returns `"2.0"`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Switches debug logging on or off, for all or for the named categories.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    enter(c, fun::fmi2SetDebugLogging, |inst| {
        let on = logging_on != 0;
        // SAFETY: the master passes n_categories strings.
        let Some(cats) = (unsafe { slice(categories, n_categories) }) else {
            return inst.refuse("categories is NULL");
        };
        inst.logging_on = on;
        if cats.is_empty() {
            inst.categories.iter_mut().for_each(|x| *x = on);
            return OK;
        }
        for &p in cats {
            // SAFETY: each category is an FMI string.
            let name = unsafe { cstr(p) }.unwrap_or_default();
            match LOG_CATEGORIES.iter().position(|(n, _)| *n == name) {
                Some(i) => inst.categories[i] = on,
                None => return inst.refuse(format_args!("unknown log category \"{name}\"")),
            }
        }
        OK
    })
}

/// Creates an instance. NULL on a null logger, wrong type, wrong GUID or a fleet
/// that cannot be loaded (with a log message when a logger exists).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, points to the master's callback struct.
        let cb = unsafe { &*functions };
        if cb.logger.is_none() {
            return std::ptr::null_mut();
        }
        // SAFETY: the three strings are FMI strings (or NULL).
        let (name, guid, location) = unsafe {
            (
                cstr(instance_name),
                cstr(fmu_guid),
                cstr(fmu_resource_location),
            )
        };
        create(Request {
            name,
            fmu_type,
            guid,
            location,
            logger: cb.logger,
            env: cb.component_environment,
            logging_on: logging_on != 0,
        })
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// Frees an instance (NULL is ignored).
///
/// # Safety
/// FMI 2.0 calling conventions; `c` is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let st = enter(c, fun::fmi2FreeInstance, |_| OK);
    if st == OK {
        let _ = catch_unwind(|| {
            // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and the
            // master does not use it after this call.
            drop(unsafe { Box::from_raw(c as *mut Instance) });
        });
    }
}

/// Sets the start time (tolerance and stop time are accepted and ignored).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    enter(c, fun::fmi2SetupExperiment, |inst| {
        if !start_time.is_finite() {
            return inst.fail("startTime must be finite");
        }
        if stop_time_defined != 0 && (stop_time.is_nan() || stop_time < start_time) {
            return inst.fail("stopTime < startTime");
        }
        inst.start_time = start_time;
        inst.time = start_time;
        OK
    })
}

/// Instantiated → InitializationMode.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    enter(c, fun::fmi2EnterInitializationMode, |inst| {
        inst.state = INITIALIZATION_MODE;
        inst.event("entered InitializationMode");
        OK
    })
}

/// InitializationMode → StepComplete.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    enter(c, fun::fmi2ExitInitializationMode, |inst| {
        let t = inst.time;
        if let Err(e) = inst.model.exit_initialization(t) {
            return inst.fail(e);
        }
        inst.state = STEP_COMPLETE;
        inst.event("entered StepComplete");
        OK
    })
}

/// → Terminated.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    enter(c, fun::fmi2Terminate, |inst| {
        inst.state = TERMINATED_STATE;
        inst.event("entered Terminated");
        OK
    })
}

/// Back to Instantiated with the start values.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    enter(c, fun::fmi2Reset, |inst| {
        inst.model.reset();
        inst.time = 0.0;
        inst.start_time = 0.0;
        inst.state = INSTANTIATED;
        inst.event("reset: entered Instantiated");
        OK
    })
}
