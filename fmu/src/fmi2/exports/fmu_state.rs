//! Getting, setting and serialising the FMU state (FMI 2.0 §2.1.8); the format
//! is in `fmi2::snapshot`. Bad arguments are refused without leaving the state.

use crate::fmi2::snapshot::Snapshot;
use crate::fmi2::state::{enter, fun};
use crate::fmi2::types::*;

/// Saves the state into `*state` (allocating it when `*state` is NULL).
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FMUstate) -> Fmi2Status {
    enter(c, fun::fmi2GetFMUstate, |inst| {
        if state.is_null() {
            return inst.fail("FMUstate is NULL");
        }
        let snap = inst.snapshot();
        // SAFETY: a non-null `state` is the master's FMUstate variable.
        unsafe { inst.put(state, snap) }
    })
}

/// Restores a saved state.
///
/// # Safety
/// FMI 2.0 calling conventions.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FMUstate) -> Fmi2Status {
    enter(c, fun::fmi2SetFMUstate, |inst| {
        if state.is_null() {
            return inst.refuse("FMUstate is NULL");
        }
        inst.restore_saved(state)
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
    enter(c, fun::fmi2FreeFMUstate, |inst| {
        // SAFETY: a non-null `state` that is not one of the instance's states is
        // the master's FMUstate variable.
        unsafe { inst.free_saved(state) }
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
    enter(c, fun::fmi2SerializedFMUstateSize, |inst| {
        if state.is_null() || size.is_null() {
            return inst.refuse("FMUstate or size is NULL");
        }
        let Some(n) = inst.saved(state).map(|s| s.to_bytes().len()) else {
            return inst.refuse("FMUstate is not an FMU state of this instance");
        };
        // SAFETY: `size` is the master's (non-null) variable.
        unsafe { *size = n };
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
    enter(c, fun::fmi2SerializeFMUstate, |inst| {
        if state.is_null() {
            return inst.refuse("FMUstate is NULL");
        }
        let Some(bytes) = inst.saved(state).map(Snapshot::to_bytes) else {
            return inst.refuse("FMUstate is not an FMU state of this instance");
        };
        if size < bytes.len() {
            return inst.refuse(format_args!(
                "buffer of {size} bytes, {} needed",
                bytes.len()
            ));
        }
        // SAFETY: the master's buffer holds `size` ≥ bytes.len() bytes.
        let Some(buf) = (unsafe { slice_mut(serialized_state as *mut u8, bytes.len()) }) else {
            return inst.refuse("buffer is NULL");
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
    enter(c, fun::fmi2DeSerializeFMUstate, |inst| {
        // SAFETY: the master passes `size` bytes.
        let Some(bytes) = (unsafe { slice(serialized_state as *const u8, size) }) else {
            return inst.refuse("serializedState is NULL");
        };
        if state.is_null() {
            return inst.refuse("FMUstate is NULL");
        }
        let Some(snap) = Snapshot::from_bytes(bytes) else {
            return inst.refuse("not a serialized FMU state of comanip-fmu");
        };
        if !snap.is_of(inst.kind.code()) {
            return inst.refuse("serialized state of the other model");
        }
        // SAFETY: as in fmi2GetFMUstate.
        unsafe { inst.put(state, snap) }
    })
}
