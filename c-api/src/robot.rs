//! The C API of one robot's own controller in the decentralized deployment
//! (DESIGN §12, §12.7): the kinematic law (eq. 8) of that robot only, fed with the
//! formation coordinator's reference messages (wire format, DESIGN §12.6) and
//! producing the robot's end-effector report message for the coordinator.
//!
//! Same conventions as the fleet API: `double` and `float` flavours over one generic
//! implementation, caller storage (`comanip_robot_controller*_t`), the safe-stop latch
//! and the measurement watchdog. The one addition: a refused reference message is not
//! an error of the step (the network may corrupt, reorder or repeat messages); the
//! step still runs on the reference it has, writes the command and returns the
//! message's status (codes `COMANIP_BAD_MESSAGE_LENGTH` ..= `COMANIP_STALE_REFERENCE`),
//! without latching.
#![allow(clippy::missing_safety_doc)]

use crate::*;
use comanip_core::wire::{self, EeReport, WireError};
use comanip_core::{
    ControlConfig, Gains, ReferenceError, RobotConfig, RobotController, RobotOutput,
    SimulationConfig, Status,
};

/// Length of a reference message (coordinator → robot), bytes.
pub const COMANIP_REFERENCE_LEN: usize = 120;
/// Length of an end-effector report message (robot → coordinator), bytes.
pub const COMANIP_REPORT_LEN: usize = 72;
/// Status flag (`comanip_robot_get_flags`): the robot controller has no reference
/// younger than `control.reference_timeout` (none yet, or the coordinator went
/// silent) and is bringing its robot to rest.
pub const COMANIP_FLAG_REFERENCE_STALE: u32 = 64;
/// Size in 8-byte words of the storage of a `double` robot controller.
pub const COMANIP_ROBOT_CONTROLLER_WORDS: usize = 288;
/// Size in 8-byte words of the storage of a `float` robot controller.
pub const COMANIP_ROBOT_CONTROLLER_F_WORDS: usize = 152;

/// Caller-provided storage of a `double` robot controller (no allocation anywhere).
/// Contents are private; initialise with `comanip_robot_init` before any other use.
/// It may be copied with memcpy (the state holds no pointers).
#[repr(C)]
pub struct comanip_robot_controller_t {
    /// Private.
    pub opaque: [u64; COMANIP_ROBOT_CONTROLLER_WORDS],
}

/// Caller-provided storage of a `float` robot controller; see
/// `comanip_robot_controller_t`.
#[repr(C)]
pub struct comanip_robot_controller_f_t {
    /// Private.
    pub opaque: [u64; COMANIP_ROBOT_CONTROLLER_F_WORDS],
}

/// The configuration of one robot's controller: that robot's rows and the
/// fleet-wide sections its kinematic law uses, nothing of the other robots. Fill it
/// with `comanip_robot_setup_defaults` and then the robot, or take it from a whole
/// fleet with `comanip_robot_setup_from_fleet`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_robot_setup<T> {
    /// 0-based index of this robot in the fleet, `0..COMANIP_MAX_ROBOTS`: the
    /// robot byte of the messages it accepts and sends.
    pub robot_index: u32,
    /// This robot: platform, arms, limits.
    pub robot: comanip_robot<T>,
    /// Gains; only k3 and k4 (the kinematic law) are used, k1 and k2 are ignored.
    pub gains: comanip_gains<T>,
    /// Mode, robust-mode parameters, `reference_timeout` and the watchdog age
    /// `max_measurement_age`.
    pub control: comanip_control<T>,
    /// `step`: the nominal control period, s (the time step of the first step after
    /// init or rearm); `duration` is checked (> 0) but unused.
    pub simulation: comanip_simulation<T>,
}

/// `double` robot setup.
pub type comanip_robot_setup_t = comanip_robot_setup<f64>;
/// `float` robot setup.
pub type comanip_robot_setup_f_t = comanip_robot_setup<f32>;

/// The scalar types of the robot flavours.
pub(crate) trait RobotFlavour: Real {
    /// Marks storage initialised as a robot controller of this flavour.
    const ROBOT_MAGIC: u32;
    /// Size of the flavour's storage type, bytes.
    const STORAGE: usize;
}
impl RobotFlavour for f64 {
    const ROBOT_MAGIC: u32 = 0x636d_7236;
    const STORAGE: usize = size_of::<comanip_robot_controller_t>();
}
impl RobotFlavour for f32 {
    const ROBOT_MAGIC: u32 = 0x636d_7233;
    const STORAGE: usize = size_of::<comanip_robot_controller_f_t>();
}

/// What lives in the caller's robot-controller storage.
#[repr(C)]
pub(crate) struct RobotSlot<T> {
    /// `T::ROBOT_MAGIC` once initialised (first field: read before anything else).
    magic: u32,
    /// The error that latched the halt, or `COMANIP_OK` when armed.
    halt: comanip_status,
    /// The last successful step's outputs are in `out`.
    have_output: bool,
    /// A step time has been accepted since init / rearm.
    have_t: bool,
    /// Sequence number of the report of the last successful step (1 for the first).
    report_seq: u32,
    /// 0-based robot index (of the messages).
    robot: u32,
    /// Time of the last successful step (s, double in both flavours, as the fleet
    /// API), with its order key.
    last: clock::Stamp,
    /// Timestamp of the last successful step's measurement, s.
    meas_t: f64,
    /// Watchdog age, s.
    max_age: f64,
    ctl: RobotController<T, SHAPES>,
    out: RobotOutput<T>,
}

const _: () = {
    assert!(COMANIP_REFERENCE_LEN == wire::REFERENCE_LEN);
    assert!(COMANIP_REPORT_LEN == wire::REPORT_LEN);
    assert!(COMANIP_FLAG_REFERENCE_STALE == Status::REFERENCE_STALE as u32);
    // The caller-provided storage must hold the robot controller state.
    assert!(size_of::<RobotSlot<f64>>() <= size_of::<comanip_robot_controller_t>());
    assert!(align_of::<RobotSlot<f64>>() <= align_of::<comanip_robot_controller_t>());
    assert!(size_of::<RobotSlot<f32>>() <= size_of::<comanip_robot_controller_f_t>());
    assert!(align_of::<RobotSlot<f32>>() <= align_of::<comanip_robot_controller_f_t>());
};

/// The status of a message the wire decoder refused.
fn wire_status(e: WireError) -> comanip_status {
    match e {
        WireError::Length => S::COMANIP_BAD_MESSAGE_LENGTH,
        WireError::Magic => S::COMANIP_BAD_MAGIC,
        WireError::Version => S::COMANIP_BAD_VERSION,
        WireError::Kind => S::COMANIP_BAD_MESSAGE_KIND,
        WireError::Checksum => S::COMANIP_BAD_CHECKSUM,
        WireError::Layout => S::COMANIP_BAD_MESSAGE_LAYOUT,
        WireError::NonFinite => S::COMANIP_MESSAGE_NON_FINITE,
    }
}

/// The status of a decoded reference the robot controller refused.
fn reference_status(e: ReferenceError) -> comanip_status {
    match e {
        ReferenceError::WrongRobot => S::COMANIP_WRONG_ROBOT,
        ReferenceError::Stale => S::COMANIP_STALE_REFERENCE,
        ReferenceError::NonFinite => S::COMANIP_MESSAGE_NON_FINITE,
    }
}

/// A message status: the message was refused, the step itself ran (not latched).
pub(crate) fn is_message_status(s: comanip_status) -> bool {
    (S::COMANIP_BAD_MESSAGE_LENGTH as i32..=S::COMANIP_STALE_REFERENCE as i32).contains(&(s as i32))
}

/// The robot's controller from its setup: a fleet holding only this robot at its
/// index (the other entries are never read), validated for it.
#[inline(never)]
fn controller_of<T: Real>(
    s: &comanip_robot_setup<T>,
) -> Result<RobotController<T, SHAPES>, comanip_status> {
    let i = s.robot_index as usize;
    let mut slot = core::mem::MaybeUninit::uninit();
    let cfg = crate::empty_in_place::<T>(&mut slot);
    let r = cfg.robots.get_mut(i).ok_or(S::COMANIP_NO_SUCH_ROBOT)?;
    config::robot_to_core(&s.robot, r)?;
    cfg.n_robots = i + 1;
    config::gains_to_core(&s.gains, &mut cfg.gains)?;
    config::control_to_core(&s.control, &mut cfg.control)?;
    config::simulation_to_core(&s.simulation, &mut cfg.simulation)?;
    RobotController::with_shapes(cfg, i).map_err(config_error)
}

/// # Safety
/// `setup` NULL or writable.
pub(crate) unsafe fn setup_defaults<T: Real>(setup: *mut comanip_robot_setup<T>) -> comanip_status {
    if setup.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // Section by section (the schema defaults `FleetConfig::empty` uses), without a
    // fleet-sized temporary on the stack.
    let s = comanip_robot_setup {
        robot_index: 0,
        robot: config::robot_from_core(&RobotConfig::<T>::default()),
        gains: config::gains_from_core(&Gains::<T>::default()),
        control: config::control_from_core(&ControlConfig::<T>::default()),
        simulation: config::simulation_from_core(&SimulationConfig::<T>::default()),
    };
    // SAFETY: non-NULL and writable (contract).
    unsafe { setup.write(s) };
    S::COMANIP_OK
}

/// # Safety
/// `setup` NULL or writable; `fleet` NULL or a readable fleet.
pub(crate) unsafe fn setup_from_fleet<T: Real>(
    setup: *mut comanip_robot_setup<T>,
    fleet: *const comanip_fleet<T>,
    robot: u32,
) -> comanip_status {
    if setup.is_null() || fleet.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: non-NULL and readable (contract).
    let f = unsafe { &*fleet };
    if robot >= f.n_robots {
        return S::COMANIP_NO_SUCH_ROBOT;
    }
    let Some(r) = f.robots.get(robot as usize) else {
        return S::COMANIP_NO_SUCH_ROBOT;
    };
    let s = comanip_robot_setup {
        robot_index: robot,
        robot: *r,
        gains: f.gains,
        control: f.control,
        simulation: f.simulation,
    };
    // SAFETY: non-NULL and writable (contract).
    unsafe { setup.write(s) };
    S::COMANIP_OK
}

/// # Safety
/// `ctl` NULL or valid storage for `RobotSlot<T>` of `storage_size` bytes; `setup`
/// NULL or readable.
pub(crate) unsafe fn robot_init<T: RobotFlavour>(
    ctl: *mut RobotSlot<T>,
    storage_size: usize,
    setup: *const comanip_robot_setup<T>,
) -> comanip_status {
    if ctl.is_null() || setup.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    if storage_size < T::STORAGE {
        return S::COMANIP_BAD_STORAGE;
    }
    if !ctl.is_aligned() {
        return S::COMANIP_BAD_STORAGE;
    }
    guarded(
        || {
            // SAFETY: ctl is non-NULL, large and aligned enough (checked above).
            unsafe { ptr::addr_of_mut!((*ctl).magic).write(0) };
            // SAFETY: setup is non-NULL and readable (contract).
            let s = unsafe { &*setup };
            let controller = match controller_of(s) {
                Ok(c) => c,
                Err(e) => return e,
            };
            // SAFETY: as above; every field is written before `magic` marks the state
            // initialised.
            unsafe {
                ptr::addr_of_mut!((*ctl).halt).write(S::COMANIP_OK);
                ptr::addr_of_mut!((*ctl).have_output).write(false);
                ptr::addr_of_mut!((*ctl).have_t).write(false);
                ptr::addr_of_mut!((*ctl).report_seq).write(0);
                ptr::addr_of_mut!((*ctl).robot).write(s.robot_index);
                ptr::addr_of_mut!((*ctl).last).write(clock::Stamp::of(0.0));
                ptr::addr_of_mut!((*ctl).meas_t).write(0.0);
                ptr::addr_of_mut!((*ctl).max_age).write(s.control.max_measurement_age.to_f64());
                ptr::addr_of_mut!((*ctl).ctl).write(controller);
                ptr::addr_of_mut!((*ctl).out).write(RobotOutput::zero());
                ptr::addr_of_mut!((*ctl).magic).write(T::ROBOT_MAGIC);
            }
            S::COMANIP_OK
        },
        || (),
    )
}

/// The state behind `ctl` if it is non-NULL and initialised for flavour `T`.
///
/// # Safety
/// `ctl` is NULL or points to writable storage of at least `size_of::<RobotSlot<T>>()`
/// bytes, aligned for it (guaranteed by the `comanip_robot_controller*_t` types).
unsafe fn slot<'a, T: RobotFlavour>(
    ctl: *mut RobotSlot<T>,
) -> Result<&'a mut RobotSlot<T>, comanip_status> {
    if ctl.is_null() {
        return Err(S::COMANIP_NULL_POINTER);
    }
    // SAFETY: `magic` is the first field of a repr(C) struct in storage the caller
    // owns; any bit pattern is a valid u32.
    let magic = unsafe { ptr::addr_of!((*ctl).magic).read() };
    if magic != T::ROBOT_MAGIC {
        return Err(S::COMANIP_NOT_INITIALIZED);
    }
    // SAFETY: magic is only written by a successful init, which wrote the whole slot.
    Ok(unsafe { &mut *ctl })
}

/// # Safety
/// `ctl` NULL or valid storage; `meas` NULL or readable; `msg` NULL or valid for
/// `msg_len` reads; `cmd` NULL or writable.
pub(crate) unsafe fn robot_step<T: RobotFlavour>(
    ctl: *mut RobotSlot<T>,
    t: f64,
    meas: *const comanip_measurement<T>,
    msg: *const u8,
    msg_len: usize,
    cmd: *mut comanip_command<T>,
) -> comanip_status {
    guarded(
        || {
            // SAFETY: contract of this function.
            let st = match unsafe { slot(ctl) } {
                Ok(st) => st,
                Err(s) => {
                    // SAFETY: contract of this function.
                    unsafe { zero_commands(cmd, 1) };
                    return s;
                }
            };
            // SAFETY: contract of this function.
            let r = unsafe { step_checked(st, t, meas, msg, msg_len, cmd) };
            if r != S::COMANIP_OK && !is_message_status(r) {
                // SAFETY: contract of this function.
                unsafe { zero_commands(cmd, 1) };
                st.have_output = false;
                if st.halt == S::COMANIP_OK {
                    st.halt = r;
                }
            }
            r
        },
        || {
            // SAFETY: contract of this function.
            unsafe { zero_commands(cmd, 1) };
            // SAFETY: contract of this function.
            if let Ok(st) = unsafe { slot(ctl) } {
                st.have_output = false;
                st.halt = S::COMANIP_PANIC;
            }
        },
    )
}

/// The robot's state from a checked measurement, or the watchdog's verdict.
fn measured<T: Real>(
    st: &RobotSlot<T>,
    clock: &StepClock,
    m: &comanip_measurement<T>,
) -> Result<RobotState<T>, comanip_status> {
    let s = RobotState {
        pose: m.pose,
        q: m.q,
    };
    if !s.is_finite(st.ctl.config().n_arms) {
        return Err(S::COMANIP_NON_FINITE);
    }
    let previous = match st.have_t {
        true => clock::order_key(st.meas_t),
        false => clock::NO_PREVIOUS,
    };
    clock.check(m.timestamp, previous, &mut None)?;
    Ok(s)
}

/// Offers a reference message to the controller: `COMANIP_OK` when accepted or an
/// exact repeat of the current reference (ignored), else why it was refused.
///
/// # Safety
/// `msg` non-NULL and valid for `msg_len` reads.
unsafe fn offer<T: Real>(
    ctl: &mut RobotController<T, SHAPES>,
    msg: *const u8,
    msg_len: usize,
) -> comanip_status {
    if msg_len != COMANIP_REFERENCE_LEN {
        return S::COMANIP_BAD_MESSAGE_LENGTH;
    }
    let mut buf = [0u8; COMANIP_REFERENCE_LEN];
    // SAFETY: msg is valid for msg_len = buf.len() reads (contract); buf is local.
    unsafe { ptr::copy_nonoverlapping(msg, buf.as_mut_ptr(), buf.len()) };
    let r = match wire::decode_reference::<T>(&buf) {
        Ok(r) => r,
        Err(e) => return wire_status(e),
    };
    if ctl.reference() == Some(&r) {
        return S::COMANIP_OK;
    }
    match ctl.accept(&r) {
        Ok(()) => S::COMANIP_OK,
        Err(e) => reference_status(e),
    }
}

/// # Safety
/// As [`robot_step`].
unsafe fn step_checked<T: RobotFlavour>(
    st: &mut RobotSlot<T>,
    t: f64,
    meas: *const comanip_measurement<T>,
    msg: *const u8,
    msg_len: usize,
    cmd: *mut comanip_command<T>,
) -> comanip_status {
    if st.halt != S::COMANIP_OK {
        return S::COMANIP_HALTED;
    }
    if cmd.is_null() || meas.is_null() || (msg.is_null() && msg_len != 0) {
        return S::COMANIP_NULL_POINTER;
    }
    let clock = match StepClock::new(t, st.have_t.then_some(st.last), st.max_age) {
        Ok(c) => c,
        Err(e) => return e,
    };
    // SAFETY: meas is non-NULL and readable (contract).
    let m = unsafe { meas.read() };
    let state = match measured(st, &clock, &m) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let message = if msg_len == 0 {
        S::COMANIP_OK
    } else {
        // SAFETY: msg is non-NULL (checked) and valid for msg_len reads (contract).
        unsafe { offer(&mut st.ctl, msg, msg_len) }
    };
    // The robot controller's own clock is the flavour's scalar (DESIGN §12.7).
    if let Err(e) = st.ctl.step(T::of(t), &state, &mut st.out) {
        return step_error(e);
    }
    if !st.out.command.is_finite() {
        return S::COMANIP_NON_FINITE;
    }
    // SAFETY: cmd is non-NULL and writable (contract).
    unsafe { cmd.write(st.out.command.into()) };
    st.have_output = true;
    st.have_t = true;
    st.last = clock.stamp();
    st.meas_t = m.timestamp;
    st.report_seq = st.report_seq.wrapping_add(1);
    message
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn robot_rearm<T: RobotFlavour>(ctl: *mut RobotSlot<T>) -> comanip_status {
    // SAFETY: contract of this function.
    match unsafe { slot(ctl) } {
        Ok(st) => {
            st.halt = S::COMANIP_OK;
            st.have_t = false;
            st.have_output = false;
            // The robot was stopped and the clock may restart: rest, no reference.
            st.ctl.reset();
            S::COMANIP_OK
        }
        Err(s) => s,
    }
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn robot_halt_reason<T: RobotFlavour>(
    ctl: *const RobotSlot<T>,
) -> comanip_status {
    // SAFETY: contract; `slot` only reads through the pointer here.
    match unsafe { slot(ctl.cast_mut()) } {
        Ok(st) => st.halt,
        Err(s) => s,
    }
}

/// # Safety
/// `ctl` NULL or valid storage; `buf` NULL or valid for `len` writes.
pub(crate) unsafe fn robot_report<T: RobotFlavour>(
    ctl: *const RobotSlot<T>,
    buf: *mut u8,
    len: usize,
) -> comanip_status {
    if buf.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: contract.
    let st = match unsafe { slot(ctl.cast_mut()) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    if len < COMANIP_REPORT_LEN {
        return S::COMANIP_BUFFER_TOO_SMALL;
    }
    if !st.have_output {
        return S::COMANIP_NO_DATA;
    }
    let cfg = st.ctl.config();
    let rep = EeReport {
        robot: st.robot as usize,
        n_arms: cfg.n_arms,
        seq: st.report_seq,
        t: T::of(st.meas_t),
        h: st.out.ee,
    };
    let b = wire::encode_report(&rep);
    // SAFETY: buf is valid for len >= b.len() writes (contract, checked).
    unsafe { ptr::copy_nonoverlapping(b.as_ptr(), buf, b.len()) };
    S::COMANIP_OK
}

/// # Safety
/// `ctl` NULL or valid storage; `flags`, `age` NULL or writable.
pub(crate) unsafe fn robot_get<T: RobotFlavour>(
    ctl: *const RobotSlot<T>,
    flags: *mut u32,
    age: *mut T,
) -> comanip_status {
    if flags.is_null() && age.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: contract.
    let st = match unsafe { slot(ctl.cast_mut()) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    let (f, a) = if st.have_output {
        (u32::from(st.out.status.0), st.out.reference_age)
    } else {
        (0, T::of(f64::INFINITY))
    };
    // SAFETY: each pointer is NULL or writable (contract).
    unsafe {
        if !flags.is_null() {
            flags.write(f);
        }
        if !age.is_null() {
            age.write(a);
        }
    }
    if st.have_output {
        S::COMANIP_OK
    } else {
        S::COMANIP_NO_DATA
    }
}

/// Fills `*setup` with the defaults (double flavour): robot index 0, an empty robot
/// (no arms: set `robot` before `comanip_robot_init`), the gains, `[control]`
/// and `[simulation]` defaults of `comanip_fleet_defaults` (robust mode,
/// `reference_timeout` 0.25 s, watchdog 0.1 s, period 0.01 s).
/// Returns `COMANIP_NULL_POINTER` if `setup` is NULL.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_setup_defaults(
    setup: *mut comanip_robot_setup_t,
) -> comanip_status {
    // SAFETY: NULL or writable (caller contract).
    unsafe { setup_defaults(setup) }
}

/// Copies robot `robot` (0-based) of `*fleet` and the fleet's gains, `[control]` and
/// `[simulation]` into `*setup` (double flavour): the configuration that robot's own
/// controller needs (a fleet's firmware image can hold one description of the whole
/// fleet). Nothing is validated here (`comanip_robot_init` does).
/// `COMANIP_NULL_POINTER`, or `COMANIP_NO_SUCH_ROBOT` if `robot >= fleet->n_robots`.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_setup_from_fleet(
    setup: *mut comanip_robot_setup_t,
    fleet: *const comanip_fleet_t,
    robot: u32,
) -> comanip_status {
    // SAFETY: NULL or valid (caller contract).
    unsafe { setup_from_fleet(setup, fleet, robot) }
}

/// Validates `*setup` and initialises one robot's controller in the caller's
/// storage `*ctl` of `storage_size` bytes (pass `sizeof *ctl`) (double flavour).
/// Only this robot's rows (platform, arms, limits) and k3, k4, `[control]` and
/// `[simulation]` are used and checked, with the fleet API's statuses.
/// On success the controller is armed, without a reference (it holds its robot at
/// rest, flag `COMANIP_FLAG_REFERENCE_STALE`, until the first reference message).
/// Fails with `COMANIP_BAD_STORAGE` (storage untouched) if `storage_size` is below
/// `sizeof(comanip_robot_controller_t)` or `ctl` is misaligned,
/// `COMANIP_NO_SUCH_ROBOT` if `robot_index >= COMANIP_MAX_ROBOTS`. On every failure
/// but `COMANIP_BAD_STORAGE` the storage is marked uninitialised (later calls return
/// `COMANIP_NOT_INITIALIZED`). `*setup` is copied.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_init(
    ctl: *mut comanip_robot_controller_t,
    storage_size: usize,
    setup: *const comanip_robot_setup_t,
) -> comanip_status {
    // SAFETY: the caller declares `storage_size` bytes at `ctl`; checked before use.
    unsafe { robot_init(ctl.cast::<RobotSlot<f64>>(), storage_size, setup) }
}

/// One control period of this robot at time `t` (s) (double flavour).
///
/// `meas`: this robot's measured state with its timestamp (same clock as `t`).
/// `msg`, `msg_len`: the newest reference message received since the previous
/// step (`COMANIP_REFERENCE_LEN` bytes, wire format), or `NULL`/0 for none. The
/// message is decoded and offered to the controller, which keeps the newest
/// reference: a message for another robot or arm count, not newer than the current
/// reference (sequence number not above, or time earlier), or malformed, is
/// refused; an exact repeat of the current one is ignored (`COMANIP_OK`). Between
/// references the controller extrapolates the newest one; when it is older than
/// `control.reference_timeout` it brings the robot to rest within its acceleration
/// limits and sets `COMANIP_FLAG_REFERENCE_STALE`.
///
/// Returns `COMANIP_OK`: `*cmd` written. A refused message is not an error of the
/// step: the step runs on the previous reference, `*cmd` is written, nothing is
/// latched, and the message's status is returned (`COMANIP_BAD_MESSAGE_LENGTH`,
/// `_BAD_MAGIC`, `_BAD_VERSION`, `_BAD_MESSAGE_KIND`, `_BAD_CHECKSUM`,
/// `_BAD_MESSAGE_LAYOUT`, `_MESSAGE_NON_FINITE`, `_WRONG_ROBOT`,
/// `_STALE_REFERENCE`). Any other status is an error, as in `comanip_step`:
/// `*cmd` is zero (robot stopped) and the controller latches HALTED until
/// `comanip_robot_rearm` (the message, if any, is not accepted). Checks, in
/// order: NULL `ctl`, uninitialised, halted, NULL `meas`/`cmd` (or `msg` with
/// `msg_len > 0`), non-finite `t`, `t` earlier than the previous successful step
/// (`COMANIP_TIME_BACKWARDS`), the measurement (non-finite, timestamp after `t`,
/// older than `max_measurement_age`, earlier than the previous successful step's
/// measurement: `COMANIP_OLDER_MEASUREMENT`), the message, the control law.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_step(
    ctl: *mut comanip_robot_controller_t,
    t: f64,
    meas: *const comanip_measurement_t,
    msg: *const u8,
    msg_len: usize,
    cmd: *mut comanip_command_t,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation; the caller declares `msg_len`.
    unsafe { robot_step(ctl.cast::<RobotSlot<f64>>(), t, meas, msg, msg_len, cmd) }
}

/// Clears a latched halt (double flavour): the next step runs normally. Also forgets
/// the last step time (a restarted clock is accepted), the last outputs and the
/// reference: the robot stays at rest (`COMANIP_FLAG_REFERENCE_STALE`) until the
/// next reference message, and accepts any sequence number then.
/// Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_rearm(
    ctl: *mut comanip_robot_controller_t,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_rearm(ctl.cast::<RobotSlot<f64>>()) }
}

/// The error that latched the robot controller halted, or `COMANIP_OK` when it is
/// armed (double flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED` for
/// bad storage.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_halt_reason(
    ctl: *const comanip_robot_controller_t,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_halt_reason(ctl.cast::<RobotSlot<f64>>()) }
}

/// Writes the end-effector report message of the last successful step into
/// `buf[0..COMANIP_REPORT_LEN]` (double flavour), for the coordinator: this robot's
/// index and arm count, sequence number 1 for the first successful step after init
/// (+1 per successful step, counting on after a rearm), the measurement's timestamp
/// (s) and the measured end-effector positions h (forward kinematics of the
/// measurement, m, inertial frame). `len` is the capacity of `buf`:
/// `COMANIP_BUFFER_TOO_SMALL` (nothing written) below `COMANIP_REPORT_LEN`;
/// `COMANIP_NO_DATA` (nothing written) without a successful step since init,
/// rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_report(
    ctl: *const comanip_robot_controller_t,
    buf: *mut u8,
    len: usize,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation; the caller declares `len`.
    unsafe { robot_report(ctl.cast::<RobotSlot<f64>>(), buf, len) }
}

/// Writes the `COMANIP_FLAG_*` conditions of the last successful step to `*flags`
/// (double flavour): the limits the command met and `COMANIP_FLAG_REFERENCE_STALE`
/// (no fresh reference: stopping or stopped). `COMANIP_NO_DATA` (and 0) if there
/// is no successful step since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_get_flags(
    ctl: *const comanip_robot_controller_t,
    flags: *mut u32,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_get(ctl.cast::<RobotSlot<f64>>(), flags, ptr::null_mut()) }
}

/// Writes the age t - t_ref (s) of the reference the last successful step used to
/// `*age` (double flavour): INFINITY before the first reference. `COMANIP_NO_DATA`
/// (and INFINITY) if there is no successful step since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_get_reference_age(
    ctl: *const comanip_robot_controller_t,
    age: *mut f64,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_get(ctl.cast::<RobotSlot<f64>>(), ptr::null_mut(), age) }
}

/// Fills `*setup` with the defaults (float flavour): robot index 0, an empty robot
/// (no arms: set `robot` before `comanip_robot_init_f`), the gains, `[control]`
/// and `[simulation]` defaults of `comanip_fleet_defaults_f` (robust mode,
/// `reference_timeout` 0.25 s, watchdog 0.1 s, period 0.01 s).
/// Returns `COMANIP_NULL_POINTER` if `setup` is NULL.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_setup_defaults_f(
    setup: *mut comanip_robot_setup_f_t,
) -> comanip_status {
    // SAFETY: NULL or writable (caller contract).
    unsafe { setup_defaults(setup) }
}

/// Copies robot `robot` (0-based) of `*fleet` and the fleet's gains, `[control]` and
/// `[simulation]` into `*setup` (float flavour): the configuration that robot's own
/// controller needs (a fleet's firmware image can hold one description of the whole
/// fleet). Nothing is validated here (`comanip_robot_init_f` does).
/// `COMANIP_NULL_POINTER`, or `COMANIP_NO_SUCH_ROBOT` if `robot >= fleet->n_robots`.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_setup_from_fleet_f(
    setup: *mut comanip_robot_setup_f_t,
    fleet: *const comanip_fleet_f_t,
    robot: u32,
) -> comanip_status {
    // SAFETY: NULL or valid (caller contract).
    unsafe { setup_from_fleet(setup, fleet, robot) }
}

/// Validates `*setup` and initialises one robot's controller in the caller's
/// storage `*ctl` of `storage_size` bytes (pass `sizeof *ctl`) (float flavour).
/// Only this robot's rows (platform, arms, limits) and k3, k4, `[control]` and
/// `[simulation]` are used and checked, with the fleet API's statuses.
/// On success the controller is armed, without a reference (it holds its robot at
/// rest, flag `COMANIP_FLAG_REFERENCE_STALE`, until the first reference message).
/// Fails with `COMANIP_BAD_STORAGE` (storage untouched) if `storage_size` is below
/// `sizeof(comanip_robot_controller_f_t)` or `ctl` is misaligned,
/// `COMANIP_NO_SUCH_ROBOT` if `robot_index >= COMANIP_MAX_ROBOTS`. On every failure
/// but `COMANIP_BAD_STORAGE` the storage is marked uninitialised (later calls return
/// `COMANIP_NOT_INITIALIZED`). `*setup` is copied.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_init_f(
    ctl: *mut comanip_robot_controller_f_t,
    storage_size: usize,
    setup: *const comanip_robot_setup_f_t,
) -> comanip_status {
    // SAFETY: the caller declares `storage_size` bytes at `ctl`; checked before use.
    unsafe { robot_init(ctl.cast::<RobotSlot<f32>>(), storage_size, setup) }
}

/// One control period of this robot at time `t` (s) (float flavour).
///
/// `meas`: this robot's measured state with its timestamp (same clock as `t`).
/// `msg`, `msg_len`: the newest reference message received since the previous
/// step (`COMANIP_REFERENCE_LEN` bytes, wire format), or `NULL`/0 for none. The
/// message is decoded and offered to the controller, which keeps the newest
/// reference: a message for another robot or arm count, not newer than the current
/// reference (sequence number not above, or time earlier), or malformed, is
/// refused; an exact repeat of the current one is ignored (`COMANIP_OK`). Between
/// references the controller extrapolates the newest one; when it is older than
/// `control.reference_timeout` it brings the robot to rest within its acceleration
/// limits and sets `COMANIP_FLAG_REFERENCE_STALE`.
///
/// Returns `COMANIP_OK`: `*cmd` written. A refused message is not an error of the
/// step: the step runs on the previous reference, `*cmd` is written, nothing is
/// latched, and the message's status is returned (`COMANIP_BAD_MESSAGE_LENGTH`,
/// `_BAD_MAGIC`, `_BAD_VERSION`, `_BAD_MESSAGE_KIND`, `_BAD_CHECKSUM`,
/// `_BAD_MESSAGE_LAYOUT`, `_MESSAGE_NON_FINITE`, `_WRONG_ROBOT`,
/// `_STALE_REFERENCE`). Any other status is an error, as in `comanip_step_f`:
/// `*cmd` is zero (robot stopped) and the controller latches HALTED until
/// `comanip_robot_rearm_f` (the message, if any, is not accepted). Checks, in
/// order: NULL `ctl`, uninitialised, halted, NULL `meas`/`cmd` (or `msg` with
/// `msg_len > 0`), non-finite `t`, `t` earlier than the previous successful step
/// (`COMANIP_TIME_BACKWARDS`), the measurement (non-finite, timestamp after `t`,
/// older than `max_measurement_age`, earlier than the previous successful step's
/// measurement: `COMANIP_OLDER_MEASUREMENT`), the message, the control law.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_step_f(
    ctl: *mut comanip_robot_controller_f_t,
    t: f64,
    meas: *const comanip_measurement_f_t,
    msg: *const u8,
    msg_len: usize,
    cmd: *mut comanip_command_f_t,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation; the caller declares `msg_len`.
    unsafe { robot_step(ctl.cast::<RobotSlot<f32>>(), t, meas, msg, msg_len, cmd) }
}

/// Clears a latched halt (float flavour): the next step runs normally. Also forgets
/// the last step time (a restarted clock is accepted), the last outputs and the
/// reference: the robot stays at rest (`COMANIP_FLAG_REFERENCE_STALE`) until the
/// next reference message, and accepts any sequence number then.
/// Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_rearm_f(
    ctl: *mut comanip_robot_controller_f_t,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_rearm(ctl.cast::<RobotSlot<f32>>()) }
}

/// The error that latched the robot controller halted, or `COMANIP_OK` when it is
/// armed (float flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED` for
/// bad storage.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_halt_reason_f(
    ctl: *const comanip_robot_controller_f_t,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_halt_reason(ctl.cast::<RobotSlot<f32>>()) }
}

/// Writes the end-effector report message of the last successful step into
/// `buf[0..COMANIP_REPORT_LEN]` (float flavour), for the coordinator: this robot's
/// index and arm count, sequence number 1 for the first successful step after init
/// (+1 per successful step, counting on after a rearm), the measurement's timestamp
/// (s) and the measured end-effector positions h (forward kinematics of the
/// measurement, m, inertial frame). `len` is the capacity of `buf`:
/// `COMANIP_BUFFER_TOO_SMALL` (nothing written) below `COMANIP_REPORT_LEN`;
/// `COMANIP_NO_DATA` (nothing written) without a successful step since init,
/// rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_report_f(
    ctl: *const comanip_robot_controller_f_t,
    buf: *mut u8,
    len: usize,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation; the caller declares `len`.
    unsafe { robot_report(ctl.cast::<RobotSlot<f32>>(), buf, len) }
}

/// Writes the `COMANIP_FLAG_*` conditions of the last successful step to `*flags`
/// (float flavour): the limits the command met and `COMANIP_FLAG_REFERENCE_STALE`
/// (no fresh reference: stopping or stopped). `COMANIP_NO_DATA` (and 0) if there
/// is no successful step since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_get_flags_f(
    ctl: *const comanip_robot_controller_f_t,
    flags: *mut u32,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_get(ctl.cast::<RobotSlot<f32>>(), flags, ptr::null_mut()) }
}

/// Writes the age t - t_ref (s) of the reference the last successful step used to
/// `*age` (float flavour): INFINITY before the first reference. `COMANIP_NO_DATA`
/// (and INFINITY) if there is no successful step since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_robot_get_reference_age_f(
    ctl: *const comanip_robot_controller_f_t,
    age: *mut f32,
) -> comanip_status {
    // SAFETY: see the fleet API's module documentation.
    unsafe { robot_get(ctl.cast::<RobotSlot<f32>>(), ptr::null_mut(), age) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn storage_sizes() {
        std::println!(
            "RobotSlot<f64> {} B in {} B, RobotSlot<f32> {} B in {} B",
            size_of::<RobotSlot<f64>>(),
            f64::STORAGE,
            size_of::<RobotSlot<f32>>(),
            f32::STORAGE
        );
        // The header's sizes should not waste RAM on a robot's MCU.
        assert!(size_of::<RobotSlot<f64>>() + 128 > f64::STORAGE);
        assert!(size_of::<RobotSlot<f32>>() + 128 > f32::STORAGE);
    }

    #[test]
    fn empty_in_place_is_the_empty_fleet() {
        let mut a = core::mem::MaybeUninit::uninit();
        assert_eq!(*empty_in_place::<f64>(&mut a), FleetConfig::<f64>::empty());
        let mut b = core::mem::MaybeUninit::uninit();
        assert_eq!(*empty_in_place::<f32>(&mut b), FleetConfig::<f32>::empty());
    }

    #[test]
    fn message_statuses_are_the_refusals() {
        let wire = [
            WireError::Length,
            WireError::Magic,
            WireError::Version,
            WireError::Kind,
            WireError::Checksum,
            WireError::Layout,
            WireError::NonFinite,
        ]
        .map(wire_status);
        let reference = [
            ReferenceError::WrongRobot,
            ReferenceError::Stale,
            ReferenceError::NonFinite,
        ]
        .map(reference_status);
        for s in wire.iter().chain(&reference) {
            assert!(is_message_status(*s), "{s:?}");
        }
        assert!(!is_message_status(S::COMANIP_OK));
        assert!(!is_message_status(S::COMANIP_NO_SUCH_ROBOT));
        assert!(!is_message_status(S::COMANIP_BAD_LIMITS));
    }
}
