//! Getting and setting values (FMI 2.0 §2.1.7); the checks and loops are in
//! `fmi2::access`.

use crate::fmi2::state::{enter, fun};
use crate::fmi2::types::*;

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
    enter(c, fun::fmi2GetReal, |inst| {
        // SAFETY: the master passes nvr references and room for nvr values.
        let (vrs, vals) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
        inst.get_reals(vrs, vals)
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
    enter(c, fun::fmi2GetInteger, |inst| {
        // SAFETY: as in fmi2GetReal.
        let (vrs, vals) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
        inst.get_integers(vrs, vals)
    })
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
    enter(c, fun::fmi2GetBoolean, |inst| {
        inst.no_vars(nvr, vr.is_null(), value.is_null())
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
    enter(c, fun::fmi2GetString, |inst| {
        inst.no_vars(nvr, vr.is_null(), value.is_null())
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
    enter(c, fun::fmi2SetReal, |inst| {
        // SAFETY: the master passes nvr references and nvr values.
        let (vrs, vals) = unsafe { (slice(vr, nvr), slice(value, nvr)) };
        inst.set_reals(vrs, vals)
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
    enter(c, fun::fmi2SetInteger, |inst| {
        // SAFETY: as in fmi2SetReal.
        let (vrs, vals) = unsafe { (slice(vr, nvr), slice(value, nvr)) };
        inst.set_integers(vrs, vals)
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
    enter(c, fun::fmi2SetBoolean, |inst| {
        inst.no_vars(nvr, vr.is_null(), value.is_null())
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
    enter(c, fun::fmi2SetString, |inst| {
        inst.no_vars(nvr, vr.is_null(), value.is_null())
    })
}
