//! The FMI 2.0 state machine, one bit per state as in the Reference-FMUs; the
//! allowed-state mask of every exported function next to its name ([`fun`]);
//! the [`Instance`]; and [`enter`], the one place that checks the instance
//! pointer and the state mask, catches panics and logs the call.

use super::access::Access;
use super::snapshot::Snapshot;
use super::types::{
    Fmi2CallbackLogger, Fmi2Component, Fmi2ComponentEnvironment, Fmi2Status, ERROR, FATAL, OK,
};
use crate::model::{Model, LOG_CATEGORIES};
use crate::Kind;
use std::ffi::{CStr, CString};
use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};

pub(crate) const START_AND_END: u32 = 1 << 0;
pub(crate) const INSTANTIATED: u32 = 1 << 1;
pub(crate) const INITIALIZATION_MODE: u32 = 1 << 2;
pub(crate) const STEP_COMPLETE: u32 = 1 << 5;
pub(crate) const STEP_IN_PROGRESS: u32 = 1 << 6;
pub(crate) const STEP_FAILED: u32 = 1 << 7;
pub(crate) const STEP_CANCELED: u32 = 1 << 8;
pub(crate) const TERMINATED_STATE: u32 = 1 << 9;
pub(crate) const ERROR_STATE: u32 = 1 << 10;

/// Every state an instance can be in.
const ALL: u32 = INSTANTIATED
    | INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_IN_PROGRESS
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE
    | ERROR_STATE;
/// Where values may be read (and directional derivatives asked for).
const GET: u32 = INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE
    | ERROR_STATE;
/// Where values (and input derivatives) may be written.
const SET: u32 = INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE;
/// Where the FMU state may be saved.
const GET_FMU_STATE: u32 = INSTANTIATED
    | INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE;
/// Where the `fmi2Get*Status` functions may be called.
const STATUS: u32 = STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | TERMINATED_STATE;

/// An exported function as the state machine sees it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fun {
    /// The function's name, which prefixes its log messages.
    pub(crate) name: &'static str,
    /// The states in which it may be called.
    pub(crate) mask: u32,
}

/// Defines one [`Fun`] constant per exported function, named like the function;
/// its `name` is `stringify!` of that identifier, so each function is named once.
macro_rules! functions {
    ($($f:ident: $mask:expr,)*) => {
        /// The name and allowed-state mask of every exported function that has an
        /// instance or creates one (FMI 2.0 CS state table; `fmi2GetTypesPlatform`
        /// and `fmi2GetVersion` need neither).
        #[allow(non_upper_case_globals)]
        pub(crate) mod fun {
            use super::*;
            $(
                #[doc = concat!("`", stringify!($f), "`.")]
                pub(crate) const $f: Fun = Fun { name: stringify!($f), mask: $mask };
            )*
        }
    };
}

functions! {
    fmi2Instantiate: START_AND_END,
    fmi2SetDebugLogging: ALL,
    fmi2FreeInstance: ALL,
    fmi2SetupExperiment: INSTANTIATED,
    fmi2EnterInitializationMode: INSTANTIATED,
    fmi2ExitInitializationMode: INITIALIZATION_MODE,
    fmi2Terminate: STEP_COMPLETE | STEP_FAILED,
    fmi2Reset: ALL,
    fmi2GetReal: GET,
    fmi2GetInteger: GET,
    fmi2GetBoolean: GET,
    fmi2GetString: GET,
    fmi2SetReal: SET,
    fmi2SetInteger: SET,
    fmi2SetBoolean: SET,
    fmi2SetString: SET,
    fmi2GetFMUstate: GET_FMU_STATE,
    fmi2SetFMUstate: GET_FMU_STATE | ERROR_STATE,
    fmi2FreeFMUstate: ALL,
    fmi2SerializedFMUstateSize: ALL,
    fmi2SerializeFMUstate: ALL,
    fmi2DeSerializeFMUstate: ALL,
    fmi2GetDirectionalDerivative: GET,
    fmi2SetRealInputDerivatives: SET,
    fmi2GetRealOutputDerivatives:
        STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED_STATE | ERROR_STATE,
    fmi2DoStep: STEP_COMPLETE,
    fmi2CancelStep: STEP_IN_PROGRESS,
    fmi2GetStatus: STATUS,
    fmi2GetRealStatus: STATUS,
    fmi2GetIntegerStatus: STATUS,
    fmi2GetBooleanStatus: STATUS,
    fmi2GetStringStatus: STATUS,
}

/// The name of a state, for messages.
pub(crate) fn state_name(s: u32) -> &'static str {
    match s {
        START_AND_END => "StartAndEnd",
        INSTANTIATED => "Instantiated",
        INITIALIZATION_MODE => "InitializationMode",
        STEP_COMPLETE => "StepComplete",
        STEP_IN_PROGRESS => "StepInProgress",
        STEP_FAILED => "StepFailed",
        STEP_CANCELED => "StepCanceled",
        TERMINATED_STATE => "Terminated",
        ERROR_STATE => "Error",
        _ => "?",
    }
}

/// Log category `logStatusError` (index into [`LOG_CATEGORIES`]).
pub(crate) const CAT_ERROR: usize = 0;
/// Log category `logEvents`.
const CAT_EVENTS: usize = 2;
/// Log category `logCalls`.
const CAT_CALLS: usize = 3;

/// One FMU instance. No global state: everything lives here.
pub struct Instance {
    pub(crate) name: CString,
    pub(crate) logger: Fmi2CallbackLogger,
    pub(crate) env: Fmi2ComponentEnvironment,
    pub(crate) logging_on: bool,
    pub(crate) categories: Vec<bool>,
    pub(crate) state: u32,
    pub(crate) kind: Kind,
    pub(crate) model: Box<dyn Model>,
    /// Per value reference, what `fmi2Get*`/`fmi2Set*` check, derived once from the
    /// model's table: the hot path then reads two bytes, not a `Var`, per value.
    pub(crate) access: Vec<Access>,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) status_string: CString,
    /// The name of the function [`enter`] is running, for its error messages.
    pub(crate) call: &'static str,
    /// The FMU states handed out (`fmi2GetFMUstate`, `fmi2DeSerializeFMUstate`)
    /// and not yet freed; an `fmi2FMUstate` is the address of one of them.
    /// Boxed: a handle must keep its address while the list grows or shrinks.
    #[allow(clippy::vec_box)]
    pub(crate) states: Vec<Box<Snapshot>>,
}

/// Sends a message to a master's logger: `%` doubled (the message is a printf
/// format), NULs replaced by spaces.
pub(crate) fn emit(
    logger: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    name: &CStr,
    status: Fmi2Status,
    category: usize,
    msg: &str,
) {
    let Some(logger) = logger else { return };
    let text = CString::new(msg.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
    let cat = CString::new(LOG_CATEGORIES[category].0).unwrap_or_default();
    // SAFETY: the logger was non-null at instantiation and the master
    // guarantees it stays valid for the instance's life; all strings are
    // NUL-terminated and outlive the call; no variadic arguments are passed
    // and the format contains no conversion (every `%` is doubled).
    unsafe { logger(env, name.as_ptr(), status, cat.as_ptr(), text.as_ptr()) };
}

impl Instance {
    /// Sends a message to the master's logger if it is an error or its category
    /// is enabled.
    pub(crate) fn log(&self, status: Fmi2Status, category: usize, msg: &str) {
        let important = status >= ERROR;
        let enabled = self.logging_on && self.categories.get(category).copied().unwrap_or(false);
        if important || enabled {
            emit(self.logger, self.env, &self.name, status, category, msg);
        }
    }

    /// Logs an error of the running function, enters the error state, returns
    /// `fmi2Error`.
    pub(crate) fn fail(&mut self, msg: impl fmt::Display) -> Fmi2Status {
        self.log(ERROR, CAT_ERROR, &format!("{}: {msg}", self.call));
        self.state = ERROR_STATE;
        ERROR
    }

    /// Logs an error of the running function without changing the state (an
    /// unsupported optional feature or a bad FMU-state argument).
    pub(crate) fn refuse(&self, msg: impl fmt::Display) -> Fmi2Status {
        self.log(ERROR, CAT_ERROR, &format!("{}: {msg}", self.call));
        ERROR
    }

    /// Logs a state transition (category `logEvents`).
    pub(crate) fn event(&self, msg: &str) {
        self.log(OK, CAT_EVENTS, msg);
    }
}

/// The one place that checks instance pointer and state, catches panics and runs
/// the body of an export. A call in a state outside `f.mask` changes nothing and
/// returns `fmi2Error`; a panic returns `fmi2Fatal` after logging it. Inlined into
/// each export (each has its own copy anyway, one per body): a call would build the
/// body's captures and `f` in memory.
#[inline(always)]
pub(crate) fn enter(
    c: Fmi2Component,
    f: Fun,
    body: impl FnOnce(&mut Instance) -> Fmi2Status,
) -> Fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a non-null component is the pointer `fmi2Instantiate` returned
        // (Box::into_raw of an Instance), valid until `fmi2FreeInstance`; the FMI
        // standard forbids concurrent calls on one instance, so the &mut is unique.
        let inst = unsafe { &mut *(c as *mut Instance) };
        if inst.state & f.mask == 0 {
            let msg = format!(
                "{}: Illegal call sequence: not allowed in state {}",
                f.name,
                state_name(inst.state)
            );
            inst.log(ERROR, CAT_ERROR, &msg);
            return ERROR;
        }
        inst.call = f.name;
        inst.log(OK, CAT_CALLS, f.name);
        body(inst)
    }));
    r.unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .copied()
            .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
            .unwrap_or("panic");
        // SAFETY: as above; the body's &mut ended with the unwind, and the
        // fields the logger reads (name, logger, environment, categories) are
        // only written at instantiation and by fmi2SetDebugLogging, which
        // cannot panic while writing them.
        let inst = unsafe { &*(c as *const Instance) };
        let msg = format!("{}: internal error: {what}", f.name);
        inst.log(FATAL, CAT_ERROR, &msg);
        FATAL
    })
}
