//! FMI 2.0 C types (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), status
//! constants, the callback struct, and the checked conversions of the raw
//! pointers a master passes.

use std::ffi::{c_char, c_int, c_uint, c_void, CStr};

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

/// `fmi2CoSimulation`.
pub(crate) const CO_SIMULATION: Fmi2Type = 1;
/// `fmi2DoStepStatus`.
pub(crate) const DO_STEP_STATUS: Fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub(crate) const PENDING_STATUS: Fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub(crate) const LAST_SUCCESSFUL_TIME: Fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub(crate) const TERMINATED: Fmi2StatusKind = 3;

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

/// Checked slice from a C array: `None` when `n > 0` and the pointer is NULL.
///
/// # Safety
/// A non-null `p` must point to `n` valid elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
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
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: as for `slice`, and the master owns the buffer exclusively.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// An FMI string as Rust text (invalid UTF-8 replaced); `None` for NULL.
///
/// # Safety
/// A non-null `p` must be a NUL-terminated string valid during the call.
pub(crate) unsafe fn cstr(p: Fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated (FMI strings), see above.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}
