//! FMU states: what `fmi2GetFMUstate` saves (machine state, times, the model's
//! bytes), its serialised byte format, restoring it, and the boxes the master
//! holds as `fmi2FMUstate`.
//!
//! Format (little-endian): magic `CMNPFMU1` (8 bytes), model kind (u32), machine
//! state (u32), time (f64), start time (f64), model length n (u64), n model bytes.

use super::state::Instance;
use super::types::{Fmi2FMUstate, Fmi2Status, OK};

const MAGIC: [u8; 8] = *b"CMNPFMU1";
/// Bytes before the model's bytes.
const HEADER: usize = 40;

/// A saved FMU state: the machine state, times and the model's bytes.
pub(crate) struct Snapshot {
    magic: [u8; 8],
    kind: u32,
    state: u32,
    time: f64,
    start_time: f64,
    model: Vec<u8>,
}

impl Snapshot {
    /// The serialised form.
    pub(crate) fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(HEADER + self.model.len());
        b.extend_from_slice(&self.magic);
        b.extend_from_slice(&self.kind.to_le_bytes());
        b.extend_from_slice(&self.state.to_le_bytes());
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.start_time.to_le_bytes());
        b.extend_from_slice(&(self.model.len() as u64).to_le_bytes());
        b.extend_from_slice(&self.model);
        b
    }

    /// Inverse of [`Snapshot::to_bytes`]; `None` unless `b` is exactly one
    /// serialised state of comanip-fmu.
    pub(crate) fn from_bytes(b: &[u8]) -> Option<Snapshot> {
        let magic: [u8; 8] = b.get(0..8)?.try_into().ok()?;
        if magic != MAGIC {
            return None;
        }
        let u32_at = |o: usize| Some(u32::from_le_bytes(b.get(o..o + 4)?.try_into().ok()?));
        let f64_at = |o: usize| Some(f64::from_le_bytes(b.get(o..o + 8)?.try_into().ok()?));
        let len = u64::from_le_bytes(b.get(32..HEADER)?.try_into().ok()?) as usize;
        let model = b.get(HEADER..HEADER.checked_add(len)?)?.to_vec();
        if b.len() != HEADER + len {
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

    /// Whether this is a state of model `kind` (a `Kind::code`).
    pub(crate) fn is_of(&self, kind: u32) -> bool {
        self.kind == kind
    }
}

impl Instance {
    /// The current FMU state.
    pub(crate) fn snapshot(&self) -> Snapshot {
        Snapshot {
            magic: MAGIC,
            kind: self.kind.code(),
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            model: self.model.save(),
        }
    }

    /// `fmi2SetFMUstate`: restores `snap`; a state of the other model, or one
    /// the model refuses, changes nothing.
    pub(crate) fn restore(&mut self, snap: &Snapshot) -> Fmi2Status {
        if snap.magic != MAGIC || !snap.is_of(self.kind.code()) {
            return self.refuse("not an FMU state of this model");
        }
        if let Err(e) = self.model.restore(&snap.model) {
            return self.refuse(e);
        }
        self.state = snap.state;
        self.time = snap.time;
        self.start_time = snap.start_time;
        self.event(&format!("state restored at t = {}", self.time));
        OK
    }
}

/// Stores `snap` in the master's FMU-state variable: a new box when it is NULL,
/// else over the snapshot it holds.
///
/// # Safety
/// `state` is valid and writable; a non-null `*state` is a box from this module
/// that has not been freed.
pub(crate) unsafe fn put(state: *mut Fmi2FMUstate, snap: Snapshot) {
    // SAFETY: see the function's contract.
    unsafe {
        if (*state).is_null() {
            *state = Box::into_raw(Box::new(snap)) as Fmi2FMUstate;
        } else {
            *(*state as *mut Snapshot) = snap;
        }
    }
}

/// The snapshot behind a non-null FMU state.
///
/// # Safety
/// `state` is a box from [`put`] that has not been freed, and outlives `'a`.
pub(crate) unsafe fn get<'a>(state: Fmi2FMUstate) -> &'a Snapshot {
    // SAFETY: see the function's contract.
    unsafe { &*(state as *const Snapshot) }
}

/// Frees the snapshot in the master's FMU-state variable and sets it to NULL
/// (NULL pointers are ignored).
///
/// # Safety
/// A non-null `state` is valid and writable; a non-null `*state` is a box from
/// [`put`] that is not used afterwards.
pub(crate) unsafe fn free(state: *mut Fmi2FMUstate) {
    // SAFETY: see the function's contract.
    unsafe {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Snapshot));
            *state = std::ptr::null_mut();
        }
    }
}
