//! Derivatives (not provided, FMI 2.0 §2.1.9), stepping and status (§4.2).

use crate::fmi2::state::{enter, fun, Instance};
use crate::fmi2::types::*;
use std::ffi::CString;

/// Relative tolerance of communication points (`|t_master − t| ≤ tol·max(1, |t|)`).
pub const TIME_TOLERANCE: f64 = 1e-9;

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
    enter(c, fun::fmi2GetDirectionalDerivative, |inst| {
        inst.refuse("directional derivatives are not provided")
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
    enter(c, fun::fmi2SetRealInputDerivatives, |inst| {
        inst.refuse("input derivatives are not supported (canInterpolateInputs=false)")
    })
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
    enter(c, fun::fmi2GetRealOutputDerivatives, |inst| {
        inst.refuse("output derivatives are not provided (maxOutputDerivativeOrder=0)")
    })
}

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
    enter(c, fun::fmi2DoStep, |inst| {
        // `h` is > 0 and finite: its bits, unsigned, lie strictly between those of
        // +0 and +∞ (one comparison; the float tests become a 20-instruction class
        // test).
        if h.to_bits().wrapping_sub(1) >= f64::INFINITY.to_bits() - 1 {
            return inst.fail(format_args!(
                "communicationStepSize must be finite and > 0, got {h}"
            ));
        }
        if !current.is_finite()
            || (current - inst.time).abs() > TIME_TOLERANCE * inst.time.abs().max(1.0)
        {
            let msg = format!(
                "currentCommunicationPoint {current} differs from the FMU's time {}",
                inst.time
            );
            return inst.fail(msg);
        }
        // The step commits the evaluation at the FMU's own time: the one whose outputs
        // the master read (a master's `k·h` may differ from it in the last bit).
        if let Err(e) = inst.model.do_step(inst.time, h) {
            return inst.fail(e);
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
    enter(c, fun::fmi2CancelStep, |_| OK)
}

/// The body of the `fmi2Get*Status` functions: `*value = get(inst)` for status
/// kind `kind`; a NULL `value` or any other kind `s` is refused (`note` is
/// appended to that message).
///
/// # Safety
/// A non-null `value` is the master's writable variable.
unsafe fn status<T>(
    inst: &mut Instance,
    s: Fmi2StatusKind,
    value: *mut T,
    kind: Fmi2StatusKind,
    note: &str,
    get: impl FnOnce(&mut Instance) -> T,
) -> Fmi2Status {
    if value.is_null() {
        return inst.refuse("value is NULL");
    }
    if s != kind {
        return inst.refuse(format_args!("status kind {s} not available{note}"));
    }
    let v = get(inst);
    // SAFETY: non-null pointer to the master's variable.
    unsafe { *value = v };
    OK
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
    enter(c, fun::fmi2GetStatus, |inst| {
        // SAFETY: `value` is the master's variable.
        unsafe {
            status(
                inst,
                s,
                value,
                DO_STEP_STATUS,
                " (no asynchronous steps)",
                |_| OK,
            )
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
    enter(c, fun::fmi2GetRealStatus, |inst| {
        // SAFETY: `value` is the master's variable.
        unsafe { status(inst, s, value, LAST_SUCCESSFUL_TIME, "", |i| i.time) }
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
    enter(c, fun::fmi2GetIntegerStatus, |inst| {
        inst.refuse(format_args!("status kind {s} not available"))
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
    enter(c, fun::fmi2GetBooleanStatus, |inst| {
        // SAFETY: `value` is the master's variable.
        unsafe { status(inst, s, value, TERMINATED, "", |_| 0) }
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
    enter(c, fun::fmi2GetStringStatus, |inst| {
        // SAFETY: `value` is the master's variable; the string lives in the
        // instance until the next call.
        unsafe {
            status(inst, s, value, PENDING_STATUS, "", |i| {
                i.status_string = CString::default();
                i.status_string.as_ptr()
            })
        }
    })
}
