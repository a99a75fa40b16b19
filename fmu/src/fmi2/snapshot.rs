//! FMU states: what `fmi2GetFMUstate` saves (machine state, times, the model's
//! bytes), its serialised byte format, restoring it, and the states the master
//! holds as `fmi2FMUstate`: boxes the instance owns (freed at the latest with the
//! instance), handed out by address and looked up by address, never dereferenced.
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

impl Instance {
    /// The position in [`Instance::states`] of the FMU state `p`, if this
    /// instance handed it out and has not freed it (compared by address; `p` is
    /// never dereferenced).
    fn state_index(&self, p: Fmi2FMUstate) -> Option<usize> {
        let p = p as *const Snapshot;
        self.states.iter().position(|b| std::ptr::eq(&**b, p))
    }

    /// The FMU state `p` if this instance handed it out and has not freed it.
    pub(crate) fn saved(&self, p: Fmi2FMUstate) -> Option<&Snapshot> {
        self.state_index(p).map(|i| &*self.states[i])
    }

    /// `fmi2SetFMUstate` of the FMU state `p`; one this instance did not hand
    /// out (or freed) is refused before it is read.
    pub(crate) fn restore_saved(&mut self, p: Fmi2FMUstate) -> Fmi2Status {
        let Some(i) = self.state_index(p) else {
            return self.refuse(NOT_OURS);
        };
        let snap = self.states.swap_remove(i);
        let st = self.restore(&snap);
        self.states.push(snap);
        st
    }

    /// Stores `snap` in the master's FMU-state variable `var`: a new state when
    /// it holds NULL, else over the state it holds; any other non-null value is
    /// refused (nothing is written through it).
    ///
    /// # Safety
    /// `var` is non-null, valid and writable (the master's variable).
    pub(crate) unsafe fn put(&mut self, var: *mut Fmi2FMUstate, snap: Snapshot) -> Fmi2Status {
        // SAFETY: see the function's contract.
        let held = unsafe { *var };
        if held.is_null() {
            let b = Box::new(snap);
            let p = (&*b as *const Snapshot).cast_mut() as Fmi2FMUstate;
            self.states.push(b);
            // SAFETY: see the function's contract.
            unsafe { *var = p };
            return OK;
        }
        match self.state_index(held) {
            Some(i) => {
                *self.states[i] = snap;
                OK
            }
            None => self.refuse(format_args!("*FMUstate is not NULL and {NOT_OURS}")),
        }
    }

    /// `fmi2FreeFMUstate`: frees the state in the master's variable `var` and
    /// sets the variable to NULL (a NULL `var` or `*var` is a no-op). The state
    /// itself passed in place of `var` (a master bug: the Reference-FMUs'
    /// fmusim v0.0.39 does this when it saves or restores a state file) is
    /// refused before `var` is read, as is a `*var` this instance did not hand out.
    ///
    /// # Safety
    /// A non-null `var` that is not one of this instance's states is valid and
    /// writable (the master's variable).
    pub(crate) unsafe fn free_saved(&mut self, var: *mut Fmi2FMUstate) -> Fmi2Status {
        if var.is_null() {
            return OK;
        }
        if self.state_index(var as Fmi2FMUstate).is_some() {
            return self.refuse(
                "got an FMU state instead of the address of the variable holding it; the state is kept",
            );
        }
        // SAFETY: see the function's contract.
        let held = unsafe { *var };
        if held.is_null() {
            return OK;
        }
        let Some(i) = self.state_index(held) else {
            return self.refuse(format_args!("*FMUstate {NOT_OURS}"));
        };
        drop(self.states.swap_remove(i));
        // SAFETY: see the function's contract.
        unsafe { *var = std::ptr::null_mut() };
        OK
    }
}

/// Why an FMU-state argument is refused.
const NOT_OURS: &str = "is not an FMU state of this instance (never handed out, or freed)";
