//! The FMI 2.0 Co-Simulation C ABI: all 34 `fmi2*` functions, modelled on the
//! Reference-FMUs' `fmi2Functions.c`. Every export goes through [`enter`], which
//! catches panics (→ `fmi2Fatal`), checks the instance pointer and the state mask
//! of the function, and only then runs the body, which delegates to a [`Model`].
//!
//! Error policy (FMI 2.0 §2.1.3): a call in the wrong state returns `fmi2Error`
//! with "Illegal call sequence" and changes nothing. Any other error (invalid
//! value reference, NaN/Inf, non-positive step, model error) returns `fmi2Error`
//! and puts the instance in the *error* state, from which `fmi2Get*`,
//! `fmi2SetFMUstate`, `fmi2Reset` and `fmi2FreeInstance` are allowed.

use crate::model::{Causality, Model, Ty, Variability, LOG_CATEGORIES};
use crate::Kind;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

// ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ----

/// `fmi2Component`.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`.
pub type Fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (a C `int`, not a Rust `bool`).
pub type Fmi2Boolean = c_int;
/// `fmi2String`.
pub type Fmi2String = *const c_char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;
/// `fmi2Status`: a C enum without negative values, which GCC and Clang give
/// the type `unsigned int`.
pub type Fmi2Status = c_uint;
/// `fmi2Type`.
pub type Fmi2Type = c_uint;
/// `fmi2StatusKind`.
pub type Fmi2StatusKind = c_uint;

/// `fmi2OK`.
pub const OK: Fmi2Status = 0;
/// `fmi2Warning`.
pub const WARNING: Fmi2Status = 1;
/// `fmi2Discard`.
pub const DISCARD: Fmi2Status = 2;
/// `fmi2Error`.
pub const ERROR: Fmi2Status = 3;
/// `fmi2Fatal`.
pub const FATAL: Fmi2Status = 4;

const CO_SIMULATION: Fmi2Type = 1;
const DO_STEP_STATUS: Fmi2StatusKind = 0;
const PENDING_STATUS: Fmi2StatusKind = 1;
const LAST_SUCCESSFUL_TIME: Fmi2StatusKind = 2;
const TERMINATED: Fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: the message is a printf format.
pub type Fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        Fmi2ComponentEnvironment,
        Fmi2String,
        Fmi2Status,
        Fmi2String,
        Fmi2String,
        ...
    ),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    /// Logger (required).
    pub logger: Fmi2CallbackLogger,
    /// `allocateMemory` (unused: `canNotUseMemoryManagementFunctions`).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (unused: no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2Status)>,
    /// Passed back to the logger.
    pub component_environment: Fmi2ComponentEnvironment,
}

// ---- state machine (bit per state, as in Reference-FMUs) ----

const START_AND_END: u32 = 1 << 0;
const INSTANTIATED: u32 = 1 << 1;
const INITIALIZATION_MODE: u32 = 1 << 2;
const STEP_COMPLETE: u32 = 1 << 5;
const STEP_IN_PROGRESS: u32 = 1 << 6;
const STEP_FAILED: u32 = 1 << 7;
const STEP_CANCELED: u32 = 1 << 8;
const TERMINATED_STATE: u32 = 1 << 9;
const ERROR_STATE: u32 = 1 << 10;

const ALL: u32 = INSTANTIATED
    | INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_IN_PROGRESS
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE
    | ERROR_STATE;
const M_SET_DEBUG_LOGGING: u32 = ALL;
const M_FREE_INSTANCE: u32 = ALL;
const M_SETUP_EXPERIMENT: u32 = INSTANTIATED;
const M_ENTER_INIT: u32 = INSTANTIATED;
const M_EXIT_INIT: u32 = INITIALIZATION_MODE;
const M_TERMINATE: u32 = STEP_COMPLETE | STEP_FAILED;
const M_RESET: u32 = ALL;
const M_GET: u32 = INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE
    | ERROR_STATE;
const M_SET: u32 = INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE;
const M_GET_FMU_STATE: u32 = INSTANTIATED
    | INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE;
const M_SET_FMU_STATE: u32 = M_GET_FMU_STATE | ERROR_STATE;
const M_FREE_FMU_STATE: u32 = ALL;
const M_SERIALIZE: u32 = ALL;
const M_DIRECTIONAL: u32 = INITIALIZATION_MODE
    | STEP_COMPLETE
    | STEP_FAILED
    | STEP_CANCELED
    | TERMINATED_STATE
    | ERROR_STATE;
const M_SET_INPUT_DERIVATIVES: u32 = INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE;
const M_GET_OUTPUT_DERIVATIVES: u32 =
    STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED_STATE | ERROR_STATE;
const M_DO_STEP: u32 = STEP_COMPLETE;
const M_CANCEL_STEP: u32 = STEP_IN_PROGRESS;
const M_GET_STATUS: u32 = STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | TERMINATED_STATE;

fn state_name(s: u32) -> &'static str {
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

/// Relative tolerance of communication points (`|t_master − t| ≤ tol·max(1, |t|)`).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// One FMU instance. No global state: everything lives here.
pub struct Instance {
    name: CString,
    logger: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    logging_on: bool,
    categories: Vec<bool>,
    state: u32,
    kind: Kind,
    model: Box<dyn Model>,
    /// Per value reference, what `fmi2Get*`/`fmi2Set*` check, derived once from the
    /// model's table: the hot path then reads two bytes, not a `Var`, per value.
    access: Vec<Access>,
    time: f64,
    start_time: f64,
    status_string: CString,
}

/// Compact per-variable facts for the get/set checks.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Access {
    ty: Ty,
    settable: Settable,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Settable {
    /// Inputs and tunable parameters.
    Always,
    /// Fixed parameters: only before initialisation ends.
    BeforeInit,
    /// Outputs.
    Never,
}

impl Access {
    fn of(v: &crate::model::Var) -> Access {
        let settable = match (v.causality, v.variability) {
            (Causality::Output, _) => Settable::Never,
            (Causality::Parameter, Variability::Fixed) => Settable::BeforeInit,
            _ => Settable::Always,
        };
        Access { ty: v.ty, settable }
    }
}

const SNAPSHOT_MAGIC: [u8; 8] = *b"CMNPFMU1";

/// A saved FMU state: the machine state, times and the model's bytes.
struct Snapshot {
    magic: [u8; 8],
    kind: u32,
    state: u32,
    time: f64,
    start_time: f64,
    model: Vec<u8>,
}

impl Snapshot {
    fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(40 + self.model.len());
        b.extend_from_slice(&self.magic);
        b.extend_from_slice(&self.kind.to_le_bytes());
        b.extend_from_slice(&self.state.to_le_bytes());
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.start_time.to_le_bytes());
        b.extend_from_slice(&(self.model.len() as u64).to_le_bytes());
        b.extend_from_slice(&self.model);
        b
    }
    fn from_bytes(b: &[u8]) -> Option<Snapshot> {
        let magic: [u8; 8] = b.get(0..8)?.try_into().ok()?;
        if magic != SNAPSHOT_MAGIC {
            return None;
        }
        let u32_at = |o: usize| Some(u32::from_le_bytes(b.get(o..o + 4)?.try_into().ok()?));
        let f64_at = |o: usize| Some(f64::from_le_bytes(b.get(o..o + 8)?.try_into().ok()?));
        let len = u64::from_le_bytes(b.get(32..40)?.try_into().ok()?) as usize;
        let model = b.get(40..40usize.checked_add(len)?)?.to_vec();
        if b.len() != 40 + len {
            return None;
        }
        Some(Snapshot {
            magic,
            kind: u32_at(8)?,
            state: u32_at(12)?,
            time: f64_at(16)?,
            start_time: f64_at(24)?,
            model,
        })
    }
}

impl Instance {
    /// Sends a message to the master's logger (`%` escaped: it is a printf format).
    fn log(&self, status: Fmi2Status, category: usize, msg: &str) {
        let important = status >= ERROR;
        let enabled = self.logging_on && self.categories.get(category).copied().unwrap_or(false);
        if !(important || enabled) {
            return;
        }
        let Some(logger) = self.logger else { return };
        let text = CString::new(msg.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
        let cat = CString::new(LOG_CATEGORIES[category].0).unwrap_or_default();
        // SAFETY: the logger was non-null at instantiation and the master
        // guarantees it stays valid for the instance's life; all strings are
        // NUL-terminated and outlive the call; no variadic arguments are passed
        // and the format contains no conversion (every `%` is doubled).
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                text.as_ptr(),
            )
        };
    }

    /// Logs an error, enters the error state, returns `fmi2Error`.
    fn fail(&mut self, f: &str, msg: &str) -> Fmi2Status {
        self.log(ERROR, 0, &format!("{f}: {msg}"));
        self.state = ERROR_STATE;
        ERROR
    }

    /// Logs an error without changing the state (unsupported optional feature).
    fn refuse(&self, f: &str, msg: &str) -> Fmi2Status {
        self.log(ERROR, 0, &format!("{f}: {msg}"));
        ERROR
    }

    fn event(&self, msg: &str) {
        self.log(OK, 2, msg);
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            magic: SNAPSHOT_MAGIC,
            kind: self.kind as u32,
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            model: self.model.save(),
        }
    }

    #[inline]
    fn check_vr(&mut self, f: &str, vr: Fmi2ValueReference, ty: Ty) -> Result<usize, Fmi2Status> {
        let idx = vr as usize;
        match self.access.get(idx) {
            Some(a) if a.ty == ty => Ok(idx),
            _ => Err(self.invalid_vr(f, vr, ty)),
        }
    }

    #[cold]
    fn invalid_vr(&mut self, f: &str, vr: Fmi2ValueReference, ty: Ty) -> Fmi2Status {
        self.fail(f, &format!("invalid {ty:?} value reference {vr}"))
    }

    /// May variable `idx` be set in the current state?
    #[inline]
    fn check_settable(&mut self, f: &str, idx: usize) -> Result<(), Fmi2Status> {
        let ok = match self.access.get(idx).map(|a| a.settable) {
            Some(Settable::Always) => true,
            Some(Settable::BeforeInit) => self.state & (INSTANTIATED | INITIALIZATION_MODE) != 0,
            Some(Settable::Never) | None => false,
        };
        if ok {
            Ok(())
        } else {
            Err(self.not_settable(f, idx))
        }
    }

    #[cold]
    fn not_settable(&mut self, f: &str, idx: usize) -> Fmi2Status {
        let msg = match self.model.table().get(idx) {
            Some(v) => format!(
                "variable {} ({:?}, {:?}) cannot be set in state {}",
                v.name,
                v.causality,
                v.variability,
                state_name(self.state)
            ),
            None => format!("invalid value reference {idx}"),
        };
        self.fail(f, &msg)
    }
}

/// The one place that checks instance pointer and state, catches panics and runs
/// the body of an export.
fn enter(
    c: Fmi2Component,
    f: &'static str,
    mask: u32,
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
        if inst.state & mask == 0 {
            inst.log(
                ERROR,
                0,
                &format!(
                    "{f}: Illegal call sequence: not allowed in state {}",
                    state_name(inst.state)
                ),
            );
            return ERROR;
        }
        inst.log(OK, 3, f);
        body(inst)
    }));
    r.unwrap_or(FATAL)
}

/// Checked slice from a C array: `None` when `n > 0` and the pointer is NULL.
///
/// # Safety
/// A non-null `p` must point to `n` valid elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null, and the caller (the master) promises n elements.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// A non-null `p` must point to `n` valid, writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: as for `slice`, and the master owns the buffer exclusively.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn cstr(p: Fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: FMI strings are NUL-terminated and valid during the call.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

// ---- inquire platform and version, logging ----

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
    enter(c, "fmi2SetDebugLogging", M_SET_DEBUG_LOGGING, |inst| {
        let on = logging_on != 0;
        // SAFETY: the master passes n_categories strings.
        let Some(cats) = (unsafe { slice(categories, n_categories) }) else {
            return inst.refuse("fmi2SetDebugLogging", "categories is NULL");
        };
        inst.logging_on = on;
        if cats.is_empty() {
            inst.categories.iter_mut().for_each(|x| *x = on);
            return OK;
        }
        for &p in cats {
            let name = cstr(p).unwrap_or_default();
            match LOG_CATEGORIES.iter().position(|(n, _)| *n == name) {
                Some(i) => inst.categories[i] = on,
                None => {
                    return inst.refuse(
                        "fmi2SetDebugLogging",
                        &format!("unknown log category \"{name}\""),
                    )
                }
            }
        }
        OK
    })
}

// ---- creation and destruction ----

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
        let Some(logger) = cb.logger else {
            return std::ptr::null_mut();
        };
        let name = cstr(instance_name).unwrap_or_default();
        let env = cb.component_environment;
        let say = |msg: &str| {
            let n = CString::new(name.replace('\0', " ")).unwrap_or_default();
            let m = CString::new(msg.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
            // SAFETY: see Instance::log.
            unsafe {
                logger(
                    env,
                    n.as_ptr(),
                    ERROR,
                    c"logStatusError".as_ptr(),
                    m.as_ptr(),
                )
            };
        };
        if instance_name.is_null() || name.is_empty() {
            say("fmi2Instantiate: instanceName must be a non-empty string");
            return std::ptr::null_mut();
        }
        if fmu_type != CO_SIMULATION {
            say("fmi2Instantiate: only Co-Simulation (fmi2CoSimulation) is supported");
            return std::ptr::null_mut();
        }
        let Some(guid) = cstr(fmu_guid) else {
            say("fmi2Instantiate: fmuGUID is NULL");
            return std::ptr::null_mut();
        };
        let location = cstr(fmu_resource_location);
        let loaded = match crate::resources::load_fleet(location.as_deref()) {
            Ok(l) => l,
            Err(e) => {
                say(&format!("fmi2Instantiate: {e}"));
                return std::ptr::null_mut();
            }
        };
        let mut found = None;
        let mut expected = Vec::new();
        for kind in [Kind::Controller, Kind::Plant] {
            match crate::build(kind, &loaded.fleet, &loaded.text) {
                Ok((model, g)) => {
                    if g == guid {
                        found = Some((kind, model));
                        break;
                    }
                    expected.push(format!("{g} ({})", kind.identifier()));
                }
                Err(e) => {
                    say(&format!("fmi2Instantiate: {e}"));
                    return std::ptr::null_mut();
                }
            }
        }
        let Some((kind, model)) = found else {
            say(&format!(
                "fmi2Instantiate: wrong GUID {guid}; this binary with fleet {} expects {}",
                loaded.path.display(),
                expected.join(" or ")
            ));
            return std::ptr::null_mut();
        };
        let inst = Box::new(Instance {
            name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
            logger: Some(logger),
            env,
            logging_on: logging_on != 0,
            categories: vec![logging_on != 0; LOG_CATEGORIES.len()],
            state: INSTANTIATED,
            kind,
            access: model.table().iter().map(Access::of).collect(),
            model,
            time: 0.0,
            start_time: 0.0,
            status_string: CString::default(),
        });
        inst.event(&format!(
            "fmi2Instantiate: {} instance from {}",
            kind.identifier(),
            loaded.path.display()
        ));
        Box::into_raw(inst) as Fmi2Component
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// Frees an instance (NULL is ignored).
///
/// # Safety
/// FMI 2.0 calling conventions; `c` is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let st = enter(c, "fmi2FreeInstance", M_FREE_INSTANCE, |_| OK);
    if st == OK {
        let _ = catch_unwind(|| {
            // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and the
            // master does not use it after this call.
            drop(unsafe { Box::from_raw(c as *mut Instance) });
        });
    }
}

// ---- initialisation, termination, reset ----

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
    enter(c, "fmi2SetupExperiment", M_SETUP_EXPERIMENT, |inst| {
        if !start_time.is_finite() {
            return inst.fail("fmi2SetupExperiment", "startTime must be finite");
        }
        if stop_time_defined != 0 && (stop_time.is_nan() || stop_time < start_time) {
            return inst.fail("fmi2SetupExperiment", "stopTime < startTime");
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
    enter(c, "fmi2EnterInitializationMode", M_ENTER_INIT, |inst| {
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
    enter(c, "fmi2ExitInitializationMode", M_EXIT_INIT, |inst| {
        let t = inst.time;
        if let Err(e) = inst.model.exit_initialization(t) {
            return inst.fail("fmi2ExitInitializationMode", &e.to_string());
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
    enter(c, "fmi2Terminate", M_TERMINATE, |inst| {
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
    enter(c, "fmi2Reset", M_RESET, |inst| {
        inst.model.reset();
        inst.time = 0.0;
        inst.start_time = 0.0;
        inst.state = INSTANTIATED;
        inst.event("reset: entered Instantiated");
        OK
    })
}

// ---- get and set values ----

/// Reads reals (outputs of the controller are computed from the current inputs).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    enter(c, "fmi2GetReal", M_GET, |inst| {
        const F: &str = "fmi2GetReal";
        // SAFETY: the master passes nvr references and room for nvr values.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return inst.fail(F, "vr or value is NULL with nvr > 0");
        };
        for r in vrs {
            if let Err(s) = inst.check_vr(F, *r, Ty::Real) {
                return s;
            }
        }
        let t = inst.time;
        match inst.model.get_reals(vrs, vals, t) {
            Ok(()) => OK,
            Err(e) => inst.fail(F, &e.to_string()),
        }
    })
}

/// Reads integers.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Integer,
) -> Fmi2Status {
    enter(c, "fmi2GetInteger", M_GET, |inst| {
        const F: &str = "fmi2GetInteger";
        // SAFETY: as in fmi2GetReal.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return inst.fail(F, "vr or value is NULL with nvr > 0");
        };
        for (r, out) in vrs.iter().zip(vals.iter_mut()) {
            let idx = match inst.check_vr(F, *r, Ty::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match inst.model.get_integer(idx) {
                Ok(v) => *out = v,
                Err(e) => return inst.fail(F, &e.to_string()),
            }
        }
        OK
    })
}

fn no_vars(inst: &mut Instance, f: &str, nvr: usize, vr_null: bool, val_null: bool) -> Fmi2Status {
    if nvr == 0 {
        OK
    } else if vr_null || val_null {
        inst.fail(f, "vr or value is NULL with nvr > 0")
    } else {
        inst.fail(
            f,
            "the model has no variable of this type (invalid value reference)",
        )
    }
}

/// Reads booleans (the models have none: only `nvr == 0` succeeds).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    enter(c, "fmi2GetBoolean", M_GET, |inst| {
        no_vars(inst, "fmi2GetBoolean", nvr, vr.is_null(), value.is_null())
    })
}

/// Reads strings (none).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    enter(c, "fmi2GetString", M_GET, |inst| {
        no_vars(inst, "fmi2GetString", nvr, vr.is_null(), value.is_null())
    })
}

/// Writes reals: inputs, tunable parameters, fixed parameters before the end of
/// initialisation. NaN/Inf values are refused and not stored.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Fmi2Status {
    enter(c, "fmi2SetReal", M_SET, |inst| {
        const F: &str = "fmi2SetReal";
        // SAFETY: the master passes nvr references and nvr values.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return inst.fail(F, "vr or value is NULL with nvr > 0");
        };
        for (r, v) in vrs.iter().zip(vals) {
            let idx = match inst.check_vr(F, *r, Ty::Real) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if let Err(s) = inst.check_settable(F, idx) {
                return s;
            }
            if !v.is_finite() {
                let msg = format!(
                    "non-finite value {v} for {} refused (not stored)",
                    inst.model.table()[idx].name
                );
                return inst.fail(F, &msg);
            }
            if let Err(e) = inst.model.set_real(idx, *v) {
                let msg = format!("{}: {e}", inst.model.table()[idx].name);
                return inst.fail(F, &msg);
            }
        }
        OK
    })
}

/// Writes integers (the plant's `substeps`).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Integer,
) -> Fmi2Status {
    enter(c, "fmi2SetInteger", M_SET, |inst| {
        const F: &str = "fmi2SetInteger";
        // SAFETY: as in fmi2SetReal.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return inst.fail(F, "vr or value is NULL with nvr > 0");
        };
        for (r, v) in vrs.iter().zip(vals) {
            let idx = match inst.check_vr(F, *r, Ty::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if let Err(s) = inst.check_settable(F, idx) {
                return s;
            }
            if let Err(e) = inst.model.set_integer(idx, *v) {
                return inst.fail(F, &e.to_string());
            }
        }
        OK
    })
}

/// Writes booleans (none).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    enter(c, "fmi2SetBoolean", M_SET, |inst| {
        no_vars(inst, "fmi2SetBoolean", nvr, vr.is_null(), value.is_null())
    })
}

/// Writes strings (none).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    enter(c, "fmi2SetString", M_SET, |inst| {
        no_vars(inst, "fmi2SetString", nvr, vr.is_null(), value.is_null())
    })
}

// ---- FMU state ----

/// Saves the state into `*state` (allocating it when `*state` is NULL).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FMUstate) -> Fmi2Status {
    enter(c, "fmi2GetFMUstate", M_GET_FMU_STATE, |inst| {
        if state.is_null() {
            return inst.fail("fmi2GetFMUstate", "FMUstate is NULL");
        }
        let snap = inst.snapshot();
        // SAFETY: `state` is a valid pointer to the master's FMUstate variable;
        // a non-null value there is a Snapshot this instance handed out before.
        unsafe {
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(snap)) as Fmi2FMUstate;
            } else {
                *(*state as *mut Snapshot) = snap;
            }
        }
        OK
    })
}

/// Restores a saved state.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FMUstate) -> Fmi2Status {
    enter(c, "fmi2SetFMUstate", M_SET_FMU_STATE, |inst| {
        const F: &str = "fmi2SetFMUstate";
        if state.is_null() {
            return inst.refuse(F, "FMUstate is NULL");
        }
        // SAFETY: a non-null FMUstate is a Snapshot from fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate that has not been freed.
        let snap = unsafe { &*(state as *const Snapshot) };
        if snap.magic != SNAPSHOT_MAGIC || snap.kind != inst.kind as u32 {
            return inst.refuse(F, "not an FMU state of this model");
        }
        if let Err(e) = inst.model.restore(&snap.model) {
            return inst.refuse(F, &e.to_string());
        }
        inst.state = snap.state;
        inst.time = snap.time;
        inst.start_time = snap.start_time;
        inst.event(&format!("state restored at t = {}", inst.time));
        OK
    })
}

/// Frees a saved state and sets `*state` to NULL.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FMUstate,
) -> Fmi2Status {
    enter(c, "fmi2FreeFMUstate", M_FREE_FMU_STATE, |_| {
        // SAFETY: `state` points to the master's FMUstate variable holding a
        // Snapshot we allocated (or NULL); it is not used after being freed.
        unsafe {
            if !state.is_null() && !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Snapshot));
                *state = std::ptr::null_mut();
            }
        }
        OK
    })
}

/// Size of the serialised state.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FMUstate,
    size: *mut usize,
) -> Fmi2Status {
    enter(c, "fmi2SerializedFMUstateSize", M_SERIALIZE, |inst| {
        if state.is_null() || size.is_null() {
            return inst.refuse("fmi2SerializedFMUstateSize", "FMUstate or size is NULL");
        }
        // SAFETY: see fmi2SetFMUstate; `size` is the master's variable.
        unsafe { *size = (*(state as *const Snapshot)).to_bytes().len() };
        OK
    })
}

/// Serialises a state into the master's buffer.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FMUstate,
    serialized_state: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    enter(c, "fmi2SerializeFMUstate", M_SERIALIZE, |inst| {
        const F: &str = "fmi2SerializeFMUstate";
        if state.is_null() {
            return inst.refuse(F, "FMUstate is NULL");
        }
        // SAFETY: see fmi2SetFMUstate.
        let bytes = unsafe { &*(state as *const Snapshot) }.to_bytes();
        if size < bytes.len() {
            return inst.refuse(
                F,
                &format!("buffer of {size} bytes, {} needed", bytes.len()),
            );
        }
        // SAFETY: the master's buffer holds `size` ≥ bytes.len() bytes.
        let Some(buf) = (unsafe { slice_mut(serialized_state as *mut u8, bytes.len()) }) else {
            return inst.refuse(F, "buffer is NULL");
        };
        buf.copy_from_slice(&bytes);
        OK
    })
}

/// Rebuilds a state from bytes into `*state` (allocated when NULL).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    serialized_state: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FMUstate,
) -> Fmi2Status {
    enter(c, "fmi2DeSerializeFMUstate", M_SERIALIZE, |inst| {
        const F: &str = "fmi2DeSerializeFMUstate";
        // SAFETY: the master passes `size` bytes.
        let Some(bytes) = (unsafe { slice(serialized_state as *const u8, size) }) else {
            return inst.refuse(F, "serializedState is NULL");
        };
        if state.is_null() {
            return inst.refuse(F, "FMUstate is NULL");
        }
        let Some(snap) = Snapshot::from_bytes(bytes) else {
            return inst.refuse(F, "not a serialized FMU state of comanip-fmu");
        };
        if snap.kind != inst.kind as u32 {
            return inst.refuse(F, "serialized state of the other model");
        }
        // SAFETY: as in fmi2GetFMUstate.
        unsafe {
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(snap)) as Fmi2FMUstate;
            } else {
                *(*state as *mut Snapshot) = snap;
            }
        }
        OK
    })
}

// ---- optional features not provided ----

/// Not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _v_unknown_ref: *const Fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    enter(c, "fmi2GetDirectionalDerivative", M_DIRECTIONAL, |inst| {
        inst.refuse(
            "fmi2GetDirectionalDerivative",
            "directional derivatives are not provided",
        )
    })
}

/// Not provided (`canInterpolateInputs="false"`).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    enter(
        c,
        "fmi2SetRealInputDerivatives",
        M_SET_INPUT_DERIVATIVES,
        |inst| {
            inst.refuse(
                "fmi2SetRealInputDerivatives",
                "input derivatives are not supported (canInterpolateInputs=false)",
            )
        },
    )
}

/// Not provided (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    enter(
        c,
        "fmi2GetRealOutputDerivatives",
        M_GET_OUTPUT_DERIVATIVES,
        |inst| {
            inst.refuse(
                "fmi2GetRealOutputDerivatives",
                "output derivatives are not provided (maxOutputDerivativeOrder=0)",
            )
        },
    )
}

// ---- stepping ----

/// One communication step from `current` (must match the FMU's time within
/// [`TIME_TOLERANCE`]) by `h` > 0; variable step sizes are allowed.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current: Fmi2Real,
    h: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2Status {
    enter(c, "fmi2DoStep", M_DO_STEP, |inst| {
        const F: &str = "fmi2DoStep";
        if h.is_nan() || h <= 0.0 || !h.is_finite() {
            return inst.fail(
                F,
                &format!("communicationStepSize must be finite and > 0, got {h}"),
            );
        }
        if !current.is_finite()
            || (current - inst.time).abs() > TIME_TOLERANCE * inst.time.abs().max(1.0)
        {
            let msg = format!(
                "currentCommunicationPoint {current} differs from the FMU's time {}",
                inst.time
            );
            return inst.fail(F, &msg);
        }
        if let Err(e) = inst.model.do_step(current, h) {
            return inst.fail(F, &e.to_string());
        }
        inst.time = current + h;
        OK
    })
}

/// Steps are synchronous: never in progress, so this is an illegal call.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    enter(c, "fmi2CancelStep", M_CANCEL_STEP, |_| OK)
}

/// `fmi2DoStepStatus` → fmi2OK (steps are synchronous); others unsupported.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    value: *mut Fmi2Status,
) -> Fmi2Status {
    enter(c, "fmi2GetStatus", M_GET_STATUS, |inst| {
        if value.is_null() {
            return inst.refuse("fmi2GetStatus", "value is NULL");
        }
        match s {
            DO_STEP_STATUS => {
                // SAFETY: non-null pointer to the master's variable.
                unsafe { *value = OK };
                OK
            }
            _ => inst.refuse(
                "fmi2GetStatus",
                &format!("status kind {s} not available (no asynchronous steps)"),
            ),
        }
    })
}

/// `fmi2LastSuccessfulTime` → the FMU's time.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    enter(c, "fmi2GetRealStatus", M_GET_STATUS, |inst| {
        if value.is_null() {
            return inst.refuse("fmi2GetRealStatus", "value is NULL");
        }
        match s {
            LAST_SUCCESSFUL_TIME => {
                // SAFETY: non-null pointer to the master's variable.
                unsafe { *value = inst.time };
                OK
            }
            _ => inst.refuse(
                "fmi2GetRealStatus",
                &format!("status kind {s} not available"),
            ),
        }
    })
}

/// No integer status is defined by FMI 2.0.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    _value: *mut Fmi2Integer,
) -> Fmi2Status {
    enter(c, "fmi2GetIntegerStatus", M_GET_STATUS, |inst| {
        inst.refuse(
            "fmi2GetIntegerStatus",
            &format!("status kind {s} not available"),
        )
    })
}

/// `fmi2Terminated` → fmi2False (the models never ask to stop).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    enter(c, "fmi2GetBooleanStatus", M_GET_STATUS, |inst| {
        if value.is_null() {
            return inst.refuse("fmi2GetBooleanStatus", "value is NULL");
        }
        match s {
            TERMINATED => {
                // SAFETY: non-null pointer to the master's variable.
                unsafe { *value = 0 };
                OK
            }
            _ => inst.refuse(
                "fmi2GetBooleanStatus",
                &format!("status kind {s} not available"),
            ),
        }
    })
}

/// `fmi2PendingStatus` → "" (nothing pending).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    value: *mut Fmi2String,
) -> Fmi2Status {
    enter(c, "fmi2GetStringStatus", M_GET_STATUS, |inst| {
        if value.is_null() {
            return inst.refuse("fmi2GetStringStatus", "value is NULL");
        }
        match s {
            PENDING_STATUS => {
                inst.status_string = CString::default();
                // SAFETY: non-null pointer to the master's variable; the string
                // lives in the instance until the next call.
                unsafe { *value = inst.status_string.as_ptr() };
                OK
            }
            _ => inst.refuse(
                "fmi2GetStringStatus",
                &format!("status kind {s} not available"),
            ),
        }
    })
}

#[allow(dead_code)]
const _UNUSED: [Fmi2Status; 2] = [WARNING, DISCARD];
