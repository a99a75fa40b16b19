//! # comanip-capi
//!
//! The C API of `comanip-core` for robot firmware and C/C++ hosts. The header
//! `include/comanip.h` is generated from this file by `cargo xtask capi-header`
//! (cbindgen); `cargo xtask test` fails if the committed header is stale.
//!
//! Every function exists in a `double` flavour (`comanip_step`) and a `float`
//! flavour (`comanip_step_f`), both thin wrappers around one generic
//! implementation over [`comanip_core::Real`].
//!
//! `no_std`, no allocator. With the default feature `std` (host builds) every entry
//! point catches panics (`catch_unwind`) and reports `COMANIP_PANIC`; without it
//! (`--no-default-features`, e.g. `thumbv7em-none-eabihf`) panics abort: on
//! `target_os = "none"` the library carries a `#[panic_handler]` that executes a
//! permanently undefined instruction (HardFault on Cortex-M), unless the feature
//! `external-panic-handler` is on because the final Rust binary brings its own.
#![no_std]
#![deny(missing_docs)]
#![allow(non_camel_case_types)]

#[cfg(feature = "std")]
extern crate std;

use comanip_core::{
    ArmConfig, ConfigError, Controller, Error, FleetConfig, Output, ParamId, Real, Reference,
    RobotCommand, RobotState, TrajectoryKind,
};
use core::ffi::c_char;
use core::mem::{self, align_of, size_of, MaybeUninit};
use core::ptr;
use core::slice;

use clock::{difference, order_key, StepClock};

mod clock;
mod config;
mod impls;
mod robot;

pub use config::*;
pub use robot::*;

/// Maximum number of robots in one fleet.
pub const COMANIP_MAX_ROBOTS: usize = 16;
/// Maximum number of arms on one robot.
pub const COMANIP_MAX_ARMS: usize = 2;
/// Joints per arm (4-DOF anthropomorphic arm: q1 yaw, q2..q4 pitch).
pub const COMANIP_JOINTS: usize = 4;
/// Maximum number of end-effectors M in one fleet.
pub const COMANIP_MAX_EE: usize = 16;
/// Maximum length 3M of the formation vector zeta.
pub const COMANIP_MAX_ZETA: usize = 48;
/// Maximum number of formation shape triples (M - 1).
pub const COMANIP_MAX_SHAPES: usize = 15;
/// Size in 8-byte words of the storage of a `double` controller.
pub const COMANIP_CONTROLLER_WORDS: usize = 2752;
/// Size in 8-byte words of the storage of a `float` controller.
pub const COMANIP_CONTROLLER_F_WORDS: usize = 1440;

/// The robot shapes this build has solves for (`comanip_core::kinematic::shapes`):
/// the crate's `shape-*` features (DESIGN §11.7).
const SHAPES: u8 = {
    use comanip_core::kinematic::shapes as s;
    const fn on(feature: bool, bit: u8) -> u8 {
        if feature {
            bit
        } else {
            0
        }
    }
    on(cfg!(feature = "shape-3x6"), s::TWO_INPUTS_ONE_ARM)
        | on(cfg!(feature = "shape-3x7"), s::THREE_INPUTS_ONE_ARM)
        | on(cfg!(feature = "shape-6x10"), s::TWO_INPUTS_TWO_ARMS)
        | on(cfg!(feature = "shape-6x11"), s::THREE_INPUTS_TWO_ARMS)
};
#[cfg(not(any(
    feature = "shape-3x6",
    feature = "shape-3x7",
    feature = "shape-6x10",
    feature = "shape-6x11"
)))]
compile_error!(
    "comanip-capi: no robot shape: enable `all-shapes` (a default feature) or a \
     `shape-*` feature (shape-3x6, shape-3x7, shape-6x10, shape-6x11)"
);

/// Number of status codes: every `comanip_status` is in `0..COMANIP_N_STATUS`.
pub const COMANIP_N_STATUS: i32 = 51;
/// Required alignment, bytes, of controller storage (`comanip_controller_t`,
/// `comanip_controller_f_t`): the address must be a multiple of it. A `static`
/// or automatic variable of those types, and `malloc`, satisfy it.
pub const COMANIP_STORAGE_ALIGN: usize = 8;

// Stack bounds of the entry points (DESIGN §11.6): `cargo xtask footprint` paints
// the stack around every entry point on the Cortex-M4F (thumbv7em-none-eabihf, the
// firmware's release profile) and fails when one needs more than its bound; the
// measured depths are in docs/BENCHMARKS.md.

/// Stack bound, bytes, of `comanip_init` on Cortex-M4F. Init builds and checks
/// the fleet's configuration (the full 16-robot capacity: about 11 KB in double,
/// 5.5 KB in float) on the stack before the controller is constructed in the
/// storage, so it needs more stack than a step. Once, at start-up.
pub const COMANIP_STACK_INIT: usize = 16384;
/// As [`COMANIP_STACK_INIT`], for `comanip_init_f`.
pub const COMANIP_STACK_INIT_F: usize = 14336;
/// Stack bound, bytes, of `comanip_step` and `comanip_step_external` on
/// Cortex-M4F, over a battery that reaches damping, clamps, limits and every input
/// error.
pub const COMANIP_STACK_STEP: usize = 12288;
/// As [`COMANIP_STACK_STEP`], for `comanip_step_f` and `comanip_step_external_f`.
pub const COMANIP_STACK_STEP_F: usize = 6144;
/// Stack bound, bytes, of `comanip_robot_init` on Cortex-M4F: like the fleet's init
/// it checks the robot's setup as a fleet-sized configuration on the stack (the
/// storage itself holds only that robot's). Once, at start-up.
pub const COMANIP_STACK_ROBOT_INIT: usize = 20480;
/// As [`COMANIP_STACK_ROBOT_INIT`], for `comanip_robot_init_f`.
pub const COMANIP_STACK_ROBOT_INIT_F: usize = 12288;
/// Stack bound, bytes, of `comanip_robot_step` on Cortex-M4F, a reference message
/// included.
pub const COMANIP_STACK_ROBOT_STEP: usize = 7168;
/// As [`COMANIP_STACK_ROBOT_STEP`], for `comanip_robot_step_f`.
pub const COMANIP_STACK_ROBOT_STEP_F: usize = 3072;
/// Stack bound, bytes, of every other double-flavour or flavour-free entry point
/// on Cortex-M4F (defaults, setup, getters, re-arm, report, setters).
pub const COMANIP_STACK_SMALL: usize = 6144;
/// As [`COMANIP_STACK_SMALL`], for the float flavour's.
pub const COMANIP_STACK_SMALL_F: usize = 3072;
const STORAGE_ALIGN: usize = COMANIP_STORAGE_ALIGN;

/// Status flag (`comanip_get_flags`): variable damping engaged for some robot (robust mode).
pub const COMANIP_FLAG_DAMPED: u32 = 1;
/// Status flag: a car-like robot's yaw rate or steering angle was clamped.
pub const COMANIP_FLAG_STEER_CLAMPED: u32 = 2;
/// Status flag: some robot's command was scaled down to its velocity limits (robust mode).
pub const COMANIP_FLAG_LIMITED: u32 = 4;
/// Status flag: the measured formation is near a rank loss of the inverse formation Jacobian.
pub const COMANIP_FLAG_NEAR_SINGULAR: u32 = 8;
/// Status flag: some joint was held at its range bound (or braking bound) and the other
/// inputs re-solved (robust mode).
pub const COMANIP_FLAG_JOINT_LIMITED: u32 = 16;
/// Status flag: some command's change over the period was limited by an acceleration,
/// yaw-acceleration, joint-acceleration or steering-rate limit (robust mode).
pub const COMANIP_FLAG_ACCEL_LIMITED: u32 = 32;

const _: () = {
    assert!(COMANIP_MAX_ROBOTS == comanip_core::MAX_ROBOTS);
    assert!(COMANIP_MAX_ARMS == comanip_core::MAX_ARMS);
    assert!(COMANIP_JOINTS == comanip_core::JOINTS);
    assert!(COMANIP_MAX_EE == comanip_core::MAX_EE);
    assert!(COMANIP_MAX_ZETA == comanip_core::MAX_ZETA);
    assert!(COMANIP_MAX_SHAPES == comanip_core::MAX_SHAPES);
    assert!(COMANIP_FLAG_DAMPED == comanip_core::Status::DAMPED as u32);
    assert!(COMANIP_FLAG_STEER_CLAMPED == comanip_core::Status::STEER_CLAMPED as u32);
    assert!(COMANIP_FLAG_LIMITED == comanip_core::Status::LIMITED as u32);
    assert!(COMANIP_FLAG_NEAR_SINGULAR == comanip_core::Status::NEAR_SINGULAR as u32);
    assert!(COMANIP_FLAG_JOINT_LIMITED == comanip_core::Status::JOINT_LIMITED as u32);
    assert!(COMANIP_FLAG_ACCEL_LIMITED == comanip_core::Status::ACCEL_LIMITED as u32);
    // The caller-provided storage must hold the controller state.
    assert!(size_of::<State<f64>>() <= size_of::<comanip_controller_t>());
    assert!(align_of::<State<f64>>() <= align_of::<comanip_controller_t>());
    assert!(size_of::<State<f32>>() <= size_of::<comanip_controller_f_t>());
    assert!(align_of::<State<f32>>() <= align_of::<comanip_controller_f_t>());
    assert!(align_of::<State<f64>>() <= COMANIP_STORAGE_ALIGN);
    assert!(align_of::<State<f32>>() <= COMANIP_STORAGE_ALIGN);
};

/// Result of every API call. `COMANIP_OK` is 0; every other value is an error.
/// A step that returns an error has written zero velocities to every command and
/// latched the controller HALTED (see `comanip_step`). Exception: the message
/// statuses `COMANIP_BAD_MESSAGE_LENGTH` ..= `COMANIP_STALE_REFERENCE` of
/// `comanip_robot_step` say that a reference message was refused while the step
/// itself ran (command written, nothing latched).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum comanip_status {
    /// Success.
    COMANIP_OK = 0,
    /// The controller is latched halted by an earlier error; call `comanip_rearm`.
    COMANIP_HALTED = 1,
    /// A required pointer argument is NULL.
    COMANIP_NULL_POINTER = 2,
    /// The controller storage was not initialised by a successful `comanip_init`.
    COMANIP_NOT_INITIALIZED = 3,
    /// A NaN or infinite time, measurement or reference (or a non-finite command).
    COMANIP_NON_FINITE = 4,
    /// Watchdog: a measurement is older than `max_measurement_age`.
    COMANIP_STALE_MEASUREMENT = 5,
    /// A measurement timestamp is later than the step time.
    COMANIP_TIMESTAMP_AHEAD = 6,
    /// The step time is earlier than the previous step's.
    COMANIP_TIME_BACKWARDS = 7,
    /// An array length argument does not match the fleet (measurements, commands, zeta).
    COMANIP_BAD_LENGTH = 8,
    /// A getter's buffer is shorter than the data.
    COMANIP_BUFFER_TOO_SMALL = 9,
    /// A getter was called before a successful step (or after an error).
    COMANIP_NO_DATA = 10,
    /// Trajectory `EXTERNAL` stepped without a reference, or a reference given for another kind.
    COMANIP_REFERENCE = 11,
    /// The formation is undefined: two chained end-effectors are stacked vertically.
    COMANIP_FORMATION_UNDEFINED = 12,
    /// A robot has no finite command: its Jacobian is singular in paper mode (the
    /// undamped law is undefined), or its solve or command overflows.
    COMANIP_SINGULAR = 13,
    /// Configuration: a platform, trajectory, weighting, theta or mode kind is out of range.
    COMANIP_BAD_KIND = 14,
    /// Configuration: `n_robots` is 0.
    COMANIP_NO_ROBOTS = 15,
    /// Configuration: `n_robots` exceeds `COMANIP_MAX_ROBOTS`.
    COMANIP_TOO_MANY_ROBOTS = 16,
    /// Configuration: a robot has 0 or more than `COMANIP_MAX_ARMS` arms.
    COMANIP_BAD_ARM_COUNT = 17,
    /// Configuration: fewer than 2 end-effectors in the fleet.
    COMANIP_TOO_FEW_EE = 18,
    /// Configuration: more than `COMANIP_MAX_EE` end-effectors.
    COMANIP_TOO_MANY_EE = 19,
    /// Configuration: a NaN or infinite robot or arm value.
    COMANIP_CONFIG_NON_FINITE = 20,
    /// Configuration: negative platform height.
    COMANIP_BAD_HEIGHT = 21,
    /// Configuration: a negative or non-finite link length, or l2 + l3 + l4 = 0.
    COMANIP_BAD_LINKS = 22,
    /// Configuration: negative nominal reach.
    COMANIP_BAD_REACH = 23,
    /// Configuration: car-like wheelbase not > 0.
    COMANIP_BAD_WHEELBASE = 24,
    /// Configuration: car-like steering limit not in (0, pi/2).
    COMANIP_BAD_MAX_STEER = 25,
    /// Configuration: a shape triple has d <= 0, |phi| >= pi/2 or a non-finite value.
    COMANIP_BAD_SHAPE = 26,
    /// Configuration: a negative or non-finite gain.
    COMANIP_BAD_GAIN = 27,
    /// Configuration: non-finite trajectory value, negative radius or period not > 0.
    COMANIP_BAD_TRAJECTORY = 28,
    /// Configuration: a robust-mode parameter out of range.
    COMANIP_BAD_ROBUST = 29,
    /// Configuration: `max_measurement_age` is NaN or not > 0.
    COMANIP_BAD_WATCHDOG = 30,
    /// Internal error: a panic was caught at the API boundary (host builds only).
    COMANIP_PANIC = 31,
    /// Configuration: a `simulation` value (control period, duration), or a time
    /// step, that is not finite and > 0.
    COMANIP_BAD_SIMULATION = 32,
    /// Configuration: a limit out of range (negative speed or acceleration limit,
    /// `q_min > q_max`, a NaN bound) or an initial joint outside its range.
    COMANIP_BAD_LIMITS = 33,
    /// `comanip_init`: the storage size passed is smaller than the flavour's
    /// `sizeof(comanip_controller_t)` / `sizeof(comanip_controller_f_t)`; nothing
    /// past the given size was written.
    COMANIP_BAD_STORAGE_SIZE = 34,
    /// The controller storage address is not a multiple of `COMANIP_STORAGE_ALIGN`.
    COMANIP_BAD_ALIGNMENT = 35,
    /// A measurement's timestamp is earlier than the same robot's measurement of the
    /// previous successful step (measurements out of order).
    COMANIP_OLDER_MEASUREMENT = 36,
    /// Plausibility check (`comanip_set_jump_limits`): a robot's position, yaw or a
    /// joint moved more than its limit since the previous successful step.
    COMANIP_IMPLAUSIBLE_JUMP = 37,
    /// A setter's argument is out of range (a NaN or non-positive jump limit, a
    /// non-finite trajectory start time).
    COMANIP_BAD_ARGUMENT = 38,
    /// Configuration: a robot's shape (its platform's inputs and its arm count) is
    /// not one this library was built with (its `shape-*` cargo features).
    COMANIP_SHAPE_NOT_BUILT = 39,
    /// Message: a reference message is not `COMANIP_REFERENCE_LEN` bytes long.
    COMANIP_BAD_MESSAGE_LENGTH = 40,
    /// Message: does not start with the magic bytes "CM" (not a comanip message).
    COMANIP_BAD_MAGIC = 41,
    /// Message: another layout version than this library's.
    COMANIP_BAD_VERSION = 42,
    /// Message: not a reference (e.g. a report, or an unknown kind byte).
    COMANIP_BAD_MESSAGE_KIND = 43,
    /// Message: the CRC-32 does not match (corrupted in transit).
    COMANIP_BAD_CHECKSUM = 44,
    /// Message: arm count not 1 or 2, non-zero reserved bytes, or non-zero entries of
    /// an absent end-effector.
    COMANIP_BAD_MESSAGE_LAYOUT = 45,
    /// Message: a NaN or infinite number (or one the `float` flavour cannot hold).
    COMANIP_MESSAGE_NON_FINITE = 46,
    /// Message: a reference for another robot index or arm count than this robot's.
    COMANIP_WRONG_ROBOT = 47,
    /// Message: a reference not newer than the current one (sequence number not
    /// above it, or an earlier time): out of order or replayed; the current one is kept.
    COMANIP_STALE_REFERENCE = 48,
    /// Configuration: a robot index that is not in the fleet (or not below
    /// `COMANIP_MAX_ROBOTS`).
    COMANIP_NO_SUCH_ROBOT = 49,
    /// Robot controller storage smaller than `comanip_robot_controller*_t` or misaligned.
    COMANIP_BAD_STORAGE = 50,
}

use comanip_status as S;

/// The measured state of one robot with the time it was taken.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_measurement<T> {
    /// Time the measurement was taken, s, on the step time's clock; `double` in both
    /// flavours (see "Time base" in the file comment).
    pub timestamp: f64,
    /// Platform pose (x, y, psi) in the world frame: m, m, and the yaw from the world
    /// x axis to the platform's forward axis, rad, counter-clockwise positive.
    pub pose: [T; 3],
    /// Joints q1..q4 of each arm, rad: q1 arm yaw relative to the platform's forward
    /// axis, counter-clockwise positive; q2..q4 link pitches, positive raising the
    /// tip (rows past the robot's arm count ignored).
    pub q: [[T; COMANIP_JOINTS]; COMANIP_MAX_ARMS],
}

/// A measurement's robot state, read in place: `pose` and `q` follow each other in
/// `comanip_measurement` as in the `repr(C)` [`RobotState`] (asserted below).
impl<T> AsRef<RobotState<T>> for comanip_measurement<T> {
    fn as_ref(&self) -> &RobotState<T> {
        let at = mem::offset_of!(comanip_measurement<T>, pose);
        // SAFETY: `at` is within `*self`, and from there `*self` holds a valid
        // `RobotState<T>` (same fields, same order, same offsets: asserted below), aligned
        // as `pose`, an array of `T`; the pointer comes from the whole `self`, and the
        // reference it gives lives as long as `self`.
        unsafe {
            &*ptr::from_ref(self)
                .cast::<u8>()
                .add(at)
                .cast::<RobotState<T>>()
        }
    }
}

// The layout `AsRef<RobotState<T>> for comanip_measurement<T>` relies on, in both
// flavours: from `pose` on, a measurement is laid out as a `RobotState`.
const _: () = {
    macro_rules! view {
        ($t:ty) => {
            let at = mem::offset_of!(comanip_measurement<$t>, pose);
            assert!(mem::offset_of!(RobotState<$t>, pose) == 0);
            assert!(
                mem::offset_of!(comanip_measurement<$t>, q) - at
                    == mem::offset_of!(RobotState<$t>, q)
            );
            assert!(
                at + mem::size_of::<RobotState<$t>>() <= mem::size_of::<comanip_measurement<$t>>()
            );
            assert!(at % mem::align_of::<RobotState<$t>>() == 0);
        };
    }
    view!(f32);
    view!(f64);
};

/// Velocity command of one robot. All zero means stopped.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_command<T> {
    /// Forward speed u along the platform's forward (x) axis, m/s; negative reverses.
    pub u: T,
    /// Lateral speed along the platform's y axis, positive to the left, m/s
    /// (omnidirectional only, else 0).
    pub u_lat: T,
    /// Yaw rate d(psi)/dt, rad/s, counter-clockwise (to the left) positive
    /// (car-like: the rate u tan(delta) / wheelbase that `delta` realises).
    pub omega: T,
    /// Steering angle, rad, positive steering to the left (car-like only, else 0).
    pub delta: T,
    /// Joint rates dq/dt of each arm, rad/s, with the joints' signs.
    pub dq: [[T; COMANIP_JOINTS]; COMANIP_MAX_ARMS],
}

impl<T> From<RobotCommand<T>> for comanip_command<T> {
    /// The core's command in the C layout (same fields, same units).
    fn from(c: RobotCommand<T>) -> Self {
        comanip_command {
            u: c.u,
            u_lat: c.u_lat,
            omega: c.omega,
            delta: c.delta,
            dq: c.dq,
        }
    }
}

impl<T> From<comanip_command<T>> for RobotCommand<T> {
    /// The C command as the core's (same fields, same units).
    fn from(c: comanip_command<T>) -> Self {
        RobotCommand {
            u: c.u,
            u_lat: c.u_lat,
            omega: c.omega,
            delta: c.delta,
            dq: c.dq,
        }
    }
}

/// `double` measurement.
pub type comanip_measurement_t = comanip_measurement<f64>;
/// `float` measurement.
pub type comanip_measurement_f_t = comanip_measurement<f32>;
/// `double` command.
pub type comanip_command_t = comanip_command<f64>;
/// `float` command.
pub type comanip_command_f_t = comanip_command<f32>;

/// Caller-provided storage of a `double` controller (no allocation anywhere).
/// Contents are private; initialise with `comanip_init` before any other use.
/// It may be copied with memcpy (the state holds no pointers).
#[repr(C)]
pub struct comanip_controller_t {
    /// Private.
    pub opaque: [u64; COMANIP_CONTROLLER_WORDS],
}

/// Caller-provided storage of a `float` controller; see `comanip_controller_t`.
#[repr(C)]
pub struct comanip_controller_f_t {
    /// Private.
    pub opaque: [u64; COMANIP_CONTROLLER_F_WORDS],
}

/// The scalar types of the two flavours.
pub(crate) trait Flavour: Real {
    /// Marks storage initialised for this flavour.
    const MAGIC: u32;
}
impl Flavour for f64 {
    const MAGIC: u32 = 0x636d_6436;
}
impl Flavour for f32 {
    const MAGIC: u32 = 0x636d_6633;
}

/// What lives in the caller's storage.
#[repr(C)]
pub(crate) struct State<T> {
    /// `T::MAGIC` once initialised (first field: read before anything else).
    magic: u32,
    /// The error that latched the halt, or `COMANIP_OK` when armed.
    halt: comanip_status,
    /// The last successful step's outputs are in `out`.
    have_output: bool,
    /// A step time has been accepted since init / rearm.
    have_t: bool,
    /// Time of the last successful step (s), with its order key.
    last: clock::Stamp,
    /// Watchdog age, s.
    max_age: f64,
    /// Trajectory start time, s: the core sees `t - t_start` (clamped at 0).
    t_start: f64,
    /// Each robot's measurement timestamp of the last accepted measurement, as its
    /// `clock::order_key`; `clock::NO_PREVIOUS` after init and rearm (every error
    /// halts, and only a rearm ends the halt).
    last_ts_key: [i64; COMANIP_MAX_ROBOTS],
    /// Plausibility limits between successive steps: position (m) and angle (rad,
    /// yaw and joints); infinite: off.
    max_jump: [T; 2],
    /// Some `max_jump` is finite (the check costs nothing while off).
    jump_check: bool,
    ctl: Controller<T, SHAPES>,
    out: Output<T>,
    /// The robots' states of the last successful step, for the jump check: copied
    /// only while it is on (the step itself reads the caller's measurements in place).
    meas: [RobotState<T>; COMANIP_MAX_ROBOTS],
    /// `meas` holds the last successful step's states (the check was on then).
    have_meas: bool,
}

fn config_error(e: ConfigError) -> comanip_status {
    use comanip_core::schema::Section;
    use ConfigError as E;
    match e {
        E::NoRobots => S::COMANIP_NO_ROBOTS,
        E::TooManyRobots => S::COMANIP_TOO_MANY_ROBOTS,
        E::NoSuchRobot { .. } => S::COMANIP_NO_SUCH_ROBOT,
        E::ArmCount { .. } => S::COMANIP_BAD_ARM_COUNT,
        E::TooFewEndEffectors => S::COMANIP_TOO_FEW_EE,
        E::TooManyEndEffectors => S::COMANIP_TOO_MANY_EE,
        E::NoReach { .. } => S::COMANIP_BAD_LINKS,
        E::ShapeNotBuilt { .. } => S::COMANIP_SHAPE_NOT_BUILT,
        E::JointRange { .. } | E::InitialJoint { .. } => S::COMANIP_BAD_LIMITS,
        E::Value { at, .. } => match (at.param, at.param.rule().section) {
            (ParamId::MaxMeasurementAge, _) => S::COMANIP_BAD_WATCHDOG,
            (ParamId::Links, _) => S::COMANIP_BAD_LINKS,
            (ParamId::Wheelbase, _) => S::COMANIP_BAD_WHEELBASE,
            (ParamId::MaxSteer, _) => S::COMANIP_BAD_MAX_STEER,
            (ParamId::FormationShape, _) => S::COMANIP_BAD_SHAPE,
            (
                ParamId::RobotMaxSpeed
                | ParamId::RobotMaxYawRate
                | ParamId::MaxAccel
                | ParamId::MaxYawAccel
                | ParamId::MaxSteerRate
                | ParamId::QMin
                | ParamId::QMax
                | ParamId::DqMax
                | ParamId::DdqMax,
                _,
            ) => S::COMANIP_BAD_LIMITS,
            (_, Section::Gains) => S::COMANIP_BAD_GAIN,
            (_, Section::Trajectory) => S::COMANIP_BAD_TRAJECTORY,
            (_, Section::Control) => S::COMANIP_BAD_ROBUST,
            (_, Section::Simulation) => S::COMANIP_BAD_SIMULATION,
            _ if e.is_non_finite() => S::COMANIP_CONFIG_NON_FINITE,
            (ParamId::Height, _) => S::COMANIP_BAD_HEIGHT,
            (ParamId::Reach, _) => S::COMANIP_BAD_REACH,
            _ => S::COMANIP_CONFIG_NON_FINITE,
        },
    }
}

/// The status of a core step's error.
fn step_error(e: Error) -> comanip_status {
    match e {
        Error::NonFinite => S::COMANIP_NON_FINITE,
        Error::FormationUndefined { .. } => S::COMANIP_FORMATION_UNDEFINED,
        Error::Singular { .. } => S::COMANIP_SINGULAR,
        Error::Reference => S::COMANIP_REFERENCE,
        Error::StepSize => S::COMANIP_BAD_SIMULATION,
        Error::Count { .. } | Error::NoSuchRobot { .. } => S::COMANIP_BAD_LENGTH,
    }
}

/// [`step_error`] for the fleet's step, out of line and cold: the step's success path
/// then tests the result once instead of dispatching on it with the errors. (The
/// robot step keeps `step_error` inlined: out of line there, its library grew by
/// ≈ 830 B.)
#[cold]
#[inline(never)]
fn step_failed(e: Error) -> comanip_status {
    step_error(e)
}

/// The core's configuration from the C description, checked by the schema
/// (`FleetConfig::validate`).
pub fn to_config<T: Real>(f: &comanip_fleet<T>) -> Result<FleetConfig<T>, comanip_status> {
    let cfg = config::to_core(f)?;
    cfg.validate().map_err(config_error)?;
    Ok(cfg)
}

/// The C description of a core configuration (used by `comanip_fleet_defaults` and tests).
pub fn from_config<T: Real>(cfg: &FleetConfig<T>) -> comanip_fleet<T> {
    config::from_core(cfg)
}

/// Runs `f`; in std builds a panic becomes `COMANIP_PANIC` after `on_panic` ran.
/// Inlined: a call spills the closure's captures (the step's arguments) to the stack.
#[inline(always)]
fn guarded<F: FnOnce() -> comanip_status>(f: F, on_panic: impl FnOnce()) -> comanip_status {
    #[cfg(feature = "std")]
    {
        match std::panic::catch_unwind(core::panic::AssertUnwindSafe(f)) {
            Ok(s) => s,
            Err(_) => {
                // The closure only touches caller memory through checked pointers;
                // zeroing the commands again is what the contract promises.
                let _ = std::panic::catch_unwind(core::panic::AssertUnwindSafe(on_panic));
                S::COMANIP_PANIC
            }
        }
    }
    #[cfg(not(feature = "std"))]
    {
        let _ = on_panic;
        f()
    }
}

/// The state behind `ctl` if it is non-NULL and initialised for flavour `T`.
///
/// # Safety
/// `ctl` is NULL or points to writable storage of at least `size_of::<State<T>>()`
/// bytes (guaranteed by the `comanip_controller*_t` types); the alignment is checked.
unsafe fn state<'a, T: Flavour>(ctl: *mut State<T>) -> Result<&'a mut State<T>, comanip_status> {
    if ctl.is_null() {
        return Err(S::COMANIP_NULL_POINTER);
    }
    if (ctl as usize) % STORAGE_ALIGN != 0 {
        return Err(S::COMANIP_BAD_ALIGNMENT);
    }
    // SAFETY: `magic` is the first field of a repr(C) struct in storage the caller
    // owns; reading it as a plain u32 is valid for any bit pattern.
    let magic = unsafe { ptr::addr_of!((*ctl).magic).read() };
    if magic != T::MAGIC {
        return Err(S::COMANIP_NOT_INITIALIZED);
    }
    // SAFETY: magic is only written by a successful init, which wrote the whole State.
    Ok(unsafe { &mut *ctl })
}

/// Writes zero commands to `cmd[..min(n_cmd, COMANIP_MAX_ROBOTS)]`.
///
/// # Safety
/// `cmd` is NULL or valid for `n_cmd` writes.
unsafe fn zero_commands<T: Real>(cmd: *mut comanip_command<T>, n_cmd: usize) {
    if cmd.is_null() {
        return;
    }
    let zero = comanip_command::from(RobotCommand::<T>::zero());
    for i in 0..n_cmd.min(COMANIP_MAX_ROBOTS) {
        // SAFETY: i < n_cmd, and the caller declared n_cmd writable entries.
        unsafe { cmd.add(i).write(zero) };
    }
}

/// `FleetConfig::empty()` written in place: the same values, without the
/// constructor's fleet-sized temporary on the stack (an MCU's init stack).
pub(crate) fn empty_in_place<T: Real>(
    slot: &mut MaybeUninit<FleetConfig<T>>,
) -> &mut FleetConfig<T> {
    let p = slot.as_mut_ptr();
    // SAFETY: `p` points to (uninitialised) storage for a FleetConfig; every field is
    // written through raw pointers before the reference is made, and the array is
    // written element by element inside its bounds.
    unsafe {
        ptr::addr_of_mut!((*p).n_robots).write(0);
        let robots = ptr::addr_of_mut!((*p).robots).cast::<comanip_core::RobotConfig<T>>();
        for k in 0..COMANIP_MAX_ROBOTS {
            robots.add(k).write(comanip_core::RobotConfig::default());
        }
        ptr::addr_of_mut!((*p).trajectory).write(Default::default());
        ptr::addr_of_mut!((*p).formation).write(Default::default());
        ptr::addr_of_mut!((*p).gains).write(comanip_core::Gains::default());
        ptr::addr_of_mut!((*p).control).write(comanip_core::ControlConfig::default());
        ptr::addr_of_mut!((*p).simulation).write(comanip_core::SimulationConfig::default());
        slot.assume_init_mut()
    }
}

/// `from_config(&FleetConfig::empty())` written section by section through `fleet`,
/// without a fleet-sized temporary on the stack.
///
/// # Safety
/// `fleet` is non-NULL and valid for a write of a `comanip_fleet<T>`.
unsafe fn write_defaults_in_place<T: Real>(fleet: *mut comanip_fleet<T>) {
    let robot = config::robot_from_core(&comanip_core::RobotConfig::<T>::default());
    // SAFETY: `fleet` is valid for writes (contract); every field is written through
    // raw pointers, the array element by element inside its bounds.
    unsafe {
        ptr::addr_of_mut!((*fleet).n_robots).write(0);
        let robots = ptr::addr_of_mut!((*fleet).robots).cast::<comanip_robot<T>>();
        for k in 0..COMANIP_MAX_ROBOTS {
            robots.add(k).write(robot);
        }
        ptr::addr_of_mut!((*fleet).trajectory).write(config::trajectory_from_core(
            &comanip_core::Trajectory::<T>::default(),
        ));
        ptr::addr_of_mut!((*fleet).formation).write(config::formation_from_core(
            &comanip_core::FormationConfig::<T>::default(),
        ));
        ptr::addr_of_mut!((*fleet).gains)
            .write(config::gains_from_core(&comanip_core::Gains::<T>::default()));
        ptr::addr_of_mut!((*fleet).control).write(config::control_from_core(
            &comanip_core::ControlConfig::<T>::default(),
        ));
        ptr::addr_of_mut!((*fleet).simulation).write(config::simulation_from_core(
            &comanip_core::SimulationConfig::<T>::default(),
        ));
    }
}

/// `comanip_fleet_defaults[_f]`: writes the defaults through a possibly NULL pointer.
///
/// # Safety
/// `fleet` is NULL or valid for a write.
pub(crate) unsafe fn write_fleet_defaults<T: Real>(fleet: *mut comanip_fleet<T>) -> comanip_status {
    if fleet.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: non-NULL, and the caller passes a writable fleet.
    unsafe { write_defaults_in_place(fleet) };
    S::COMANIP_OK
}

/// `comanip_arm_defaults[_f]` through a possibly NULL pointer.
///
/// # Safety
/// `arm` is NULL or valid for reads and writes.
pub(crate) unsafe fn arm_defaults_at<T: Real>(arm: *mut comanip_arm<T>) -> comanip_status {
    // SAFETY: NULL or a valid, writable arm (caller contract).
    match unsafe { arm.as_mut() } {
        Some(a) => {
            arm_defaults(a);
            S::COMANIP_OK
        }
        None => S::COMANIP_NULL_POINTER,
    }
}

pub(crate) fn arm_defaults<T: Real>(a: &mut comanip_arm<T>) {
    let core = ArmConfig::new(a.mount, a.links, a.q0);
    a.q_nominal = core.q_nominal;
    a.reach = core.reach;
}

/// Checks the caller's storage for `State<T>`: non-NULL, aligned to
/// `COMANIP_STORAGE_ALIGN`, and `size` bytes at least `storage_size` (`sizeof` of
/// the flavour's `comanip_controller*_t`).
fn check_storage<T>(ctl: *mut State<T>, size: usize, storage_size: usize) -> comanip_status {
    if ctl.is_null() {
        S::COMANIP_NULL_POINTER
    } else if (ctl as usize) % STORAGE_ALIGN != 0 {
        S::COMANIP_BAD_ALIGNMENT
    } else if size < storage_size {
        S::COMANIP_BAD_STORAGE_SIZE
    } else {
        S::COMANIP_OK
    }
}

/// # Safety
/// `ctl` NULL or valid for `size` bytes of writes; `fleet` NULL or a valid fleet.
pub(crate) unsafe fn init<T: Flavour>(
    ctl: *mut State<T>,
    size: usize,
    storage_size: usize,
    fleet: *const comanip_fleet<T>,
) -> comanip_status {
    if !ctl.is_null() && size >= size_of::<u32>() {
        // First of all, whatever follows: the storage is no controller any more.
        // Unaligned, byte-wise: the alignment is checked only after this.
        // SAFETY: the caller declared `size >= 4` writable bytes at `ctl`.
        unsafe { ctl.cast::<[u8; 4]>().write_unaligned([0; 4]) };
    }
    let s = check_storage(ctl, size, storage_size);
    if s != S::COMANIP_OK {
        return s;
    }
    if fleet.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    guarded(
        || {
            // SAFETY: fleet is non-NULL and points to a readable fleet.
            let f = unsafe { &*fleet };
            // The configuration is built in place (no fleet-sized temporaries).
            let mut cfg_slot = MaybeUninit::uninit();
            let cfg = empty_in_place::<T>(&mut cfg_slot);
            if let Err(s) = config::to_core_in(f, cfg) {
                return s;
            }
            // `with_shapes_in` validates too; this first call is kept for the stack: without
            // it `comanip_init` measured 16,332 B of stack instead of 16,212 (bound 16,384;
            // docs/BENCHMARKS.md, the fleet C API on the M4F).
            if let Err(e) = cfg.validate() {
                return config_error(e);
            }
            // The controller is built in its field (`with_shapes_in`): no `Result<Controller>`
            // on the stack; on error the field is left as it was (and `magic` is 0).
            // SAFETY: the storage is large and aligned enough (checked above against
            // the storage type, which holds `State<T>`: compile-time asserts); a
            // `MaybeUninit<Controller<T, _>>` has the layout of `Controller<T, _>`.
            let slot = unsafe {
                &mut *ptr::addr_of_mut!((*ctl).ctl).cast::<MaybeUninit<Controller<T, SHAPES>>>()
            };
            if let Err(e) = Controller::with_shapes_in(slot, cfg) {
                return config_error(e);
            }
            // Field by field, in place: no second copy of the state on the stack.
            // SAFETY: as above; every field is written before `magic` marks the
            // state initialised.
            unsafe {
                ptr::addr_of_mut!((*ctl).halt).write(S::COMANIP_OK);
                ptr::addr_of_mut!((*ctl).have_output).write(false);
                ptr::addr_of_mut!((*ctl).have_t).write(false);
                ptr::addr_of_mut!((*ctl).last).write(clock::Stamp::of(0.0));
                ptr::addr_of_mut!((*ctl).max_age).write(f.control.max_measurement_age.to_f64());
                ptr::addr_of_mut!((*ctl).t_start).write(0.0);
                ptr::addr_of_mut!((*ctl).last_ts_key)
                    .write([clock::NO_PREVIOUS; COMANIP_MAX_ROBOTS]);
                ptr::addr_of_mut!((*ctl).max_jump).write([T::of(f64::INFINITY); 2]);
                ptr::addr_of_mut!((*ctl).jump_check).write(false);
                ptr::addr_of_mut!((*ctl).out).write(Output::zero());
                ptr::addr_of_mut!((*ctl).meas).write([RobotState::zero(); COMANIP_MAX_ROBOTS]);
                ptr::addr_of_mut!((*ctl).have_meas).write(false);
                ptr::addr_of_mut!((*ctl).magic).write(T::MAGIC);
            }
            S::COMANIP_OK
        },
        || (),
    )
}

/// An external reference as passed by C.
pub(crate) struct RefArgs<T> {
    pub zeta_d: *const T,
    pub zeta_d_dot: *const T,
    pub n_zeta: usize,
}

/// One fleet step with its checks and safe stop, for every `comanip_step*` entry
/// point. Out of line, with its arguments in registers (the reference behind a
/// pointer): an entry point calls it and keeps nothing across the call.
///
/// # Safety
/// Pointers NULL or valid for the lengths given with them.
#[inline(never)]
pub(crate) unsafe fn step<T: Flavour>(
    ctl: *mut State<T>,
    t: f64,
    meas: *const comanip_measurement<T>,
    n_meas: usize,
    reference: Option<&RefArgs<T>>,
    cmd: *mut comanip_command<T>,
    n_cmd: usize,
) -> comanip_status {
    guarded(
        || {
            // SAFETY: contract of this function.
            let st = match unsafe { state(ctl) } {
                Ok(st) => st,
                Err(s) => {
                    // SAFETY: contract of this function.
                    unsafe { zero_commands(cmd, n_cmd) };
                    return s;
                }
            };
            // SAFETY: contract of this function.
            let r = unsafe { step_checked(st, t, meas, n_meas, reference, cmd, n_cmd) };
            if r != S::COMANIP_OK {
                // SAFETY: contract of this function.
                unsafe { zero_commands(cmd, n_cmd) };
                st.have_output = false;
                if st.halt == S::COMANIP_OK {
                    st.halt = r;
                }
            }
            r
        },
        || {
            // SAFETY: contract of this function.
            unsafe { zero_commands(cmd, n_cmd) };
            // SAFETY: contract of this function.
            if let Ok(st) = unsafe { state(ctl) } {
                st.have_output = false;
                st.halt = S::COMANIP_PANIC;
            }
        },
    )
}

/// # Safety
/// As [`step`].
unsafe fn step_checked<T: Flavour>(
    st: &mut State<T>,
    t: f64,
    meas: *const comanip_measurement<T>,
    n_meas: usize,
    reference: Option<&RefArgs<T>>,
    cmd: *mut comanip_command<T>,
    n_cmd: usize,
) -> comanip_status {
    if st.halt != S::COMANIP_OK {
        return S::COMANIP_HALTED;
    }
    if cmd.is_null() || meas.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    let n = st.ctl.config().n_robots;
    if n_meas != n || n_cmd < n {
        return S::COMANIP_BAD_LENGTH;
    }
    let clock = match StepClock::new(t, st.have_t.then_some(st.last), st.max_age) {
        Ok(c) => c,
        Err(e) => return e,
    };
    // SAFETY: meas is non-NULL, aligned and valid for n = n_meas reads (contract),
    // and the caller does not write it during the call.
    let meas = unsafe { slice::from_raw_parts(meas, n) };
    if let Err(e) = check_measurements(st, &clock, meas) {
        return e;
    }
    let rf_store;
    // SAFETY: the reference's pointers are valid for their lengths (contract).
    let rf = match unsafe { external_reference(st.ctl.config(), reference) } {
        Ok(Some(r)) => {
            rf_store = r;
            Some(&rf_store)
        }
        Ok(None) => None,
        Err(e) => return e,
    };
    let cfg = st.ctl.config();
    // Differences in double, then the flavour's scalar: exact for any uptime.
    let since_start = match st.t_start.to_bits() {
        0 => t, // t − (+0) is t, bit for bit
        _ => difference(t, st.t_start),
    };
    let tau = T::of(if order_key(since_start) > 0 {
        since_start
    } else {
        0.0
    });
    let dt = clock.since_last().map_or(cfg.simulation.step, T::of);
    // SAFETY: cmd is non-NULL, aligned and valid for n <= n_cmd writes (contract);
    // MaybeUninit: the caller's array need not be initialised.
    let slots =
        unsafe { slice::from_raw_parts_mut(cmd.cast::<MaybeUninit<comanip_command<T>>>(), n) };
    // The core writes the commands to the caller's array, and only finite ones
    // (`Output::commands`).
    if let Err(e) = st
        .ctl
        .step_with_period_into(tau, dt, meas, rf, &mut st.out, slots)
    {
        return step_failed(e);
    }
    if st.jump_check {
        for (s, m) in st.meas.iter_mut().zip(meas) {
            *s = *m.as_ref();
        }
    }
    st.have_meas = st.jump_check;
    st.have_output = true;
    st.have_t = true;
    st.last = clock.stamp();
    S::COMANIP_OK
}

/// Checks the fleet's measurements `meas` (one per robot): each one's timestamp
/// (`clock`, which also gives the key kept for the next step's check) and, when on,
/// its move since the previous successful step. Non-finite poses and joints are left
/// to the core's step, which refuses them (`COMANIP_NON_FINITE`).
#[inline(always)]
fn check_measurements<T: Flavour>(
    st: &mut State<T>,
    clock: &StepClock,
    meas: &[comanip_measurement<T>],
) -> Result<(), comanip_status> {
    let keys = st.last_ts_key.iter_mut();
    let mut threshold = None;
    if !(st.have_t && st.have_meas && st.jump_check) {
        for (m, key) in meas.iter().zip(keys) {
            *key = clock.check(m.timestamp, *key, &mut threshold)?;
        }
        return Ok(());
    }
    let cfg = st.ctl.config();
    for (i, ((m, key), last)) in meas.iter().zip(keys).zip(&st.meas).enumerate() {
        *key = clock.check(m.timestamp, *key, &mut threshold)?;
        let next = m.as_ref();
        let n_arms = cfg.robots().get(i).map_or(0, |r| r.n_arms);
        if jumped(last, next, n_arms, st.max_jump) {
            return Err(match next.is_finite(n_arms) {
                true => S::COMANIP_IMPLAUSIBLE_JUMP,
                false => S::COMANIP_NON_FINITE,
            });
        }
    }
    Ok(())
}

/// The reference of a step: required (and read, checked) for trajectory
/// `EXTERNAL`, refused for every other trajectory.
///
/// # Safety
/// The reference's pointers NULL or valid for `n_zeta` reads.
unsafe fn external_reference<T: Real>(
    cfg: &FleetConfig<T>,
    reference: Option<&RefArgs<T>>,
) -> Result<Option<Reference<T>>, comanip_status> {
    let external = cfg.trajectory.kind == TrajectoryKind::External;
    let r = match (external, reference) {
        (false, None) => return Ok(None),
        (true, Some(r)) => r,
        _ => return Err(S::COMANIP_REFERENCE),
    };
    if r.zeta_d.is_null() || r.zeta_d_dot.is_null() {
        return Err(S::COMANIP_NULL_POINTER);
    }
    if r.n_zeta != cfg.n_zeta() {
        return Err(S::COMANIP_BAD_LENGTH);
    }
    let mut rf = Reference::zero();
    for i in 0..r.n_zeta {
        // SAFETY: i < n_zeta, the caller declared n_zeta readable entries.
        let (a, b) = unsafe { (r.zeta_d.add(i).read(), r.zeta_d_dot.add(i).read()) };
        if let (Some(x), Some(y)) = (rf.zeta_d.get_mut(i), rf.zeta_d_dot.get_mut(i)) {
            *x = a;
            *y = b;
        }
    }
    if !rf
        .zeta_d
        .iter()
        .chain(&rf.zeta_d_dot)
        .all(|x| Real::is_finite(*x))
    {
        return Err(S::COMANIP_NON_FINITE);
    }
    Ok(Some(rf))
}

/// Whether robot state `b` moved more than the limits `[position (m), angle (rad)]`
/// from `a`: the platform's horizontal distance, its yaw (wrapped to (-pi, pi]) or
/// any joint of its `n_arms` arms.
fn jumped<T: Real>(a: &RobotState<T>, b: &RobotState<T>, n_arms: usize, max: [T; 2]) -> bool {
    let [[xa, ya, pa], [xb, yb, pb]] = [a.pose, b.pose];
    let (dx, dy, dpsi) = (xb - xa, yb - ya, pb - pa);
    let over = |d: T| !(d.abs() <= max[1]);
    !(dx.hypot(dy) <= max[0])
        || over(dpsi.wrap_angle())
        || a.q
            .iter()
            .zip(&b.q)
            .take(n_arms)
            .any(|(qa, qb)| qa.iter().zip(qb).any(|(x, y)| over(*y - *x)))
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn set_trajectory_start<T: Flavour>(
    ctl: *mut State<T>,
    t_start: f64,
) -> comanip_status {
    // SAFETY: contract of this function.
    match unsafe { state(ctl) } {
        Ok(_) if !t_start.is_finite() => S::COMANIP_BAD_ARGUMENT,
        Ok(st) => {
            st.t_start = t_start;
            S::COMANIP_OK
        }
        Err(s) => s,
    }
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn set_jump_limits<T: Flavour>(
    ctl: *mut State<T>,
    max_position: T,
    max_angle: T,
) -> comanip_status {
    // SAFETY: contract of this function.
    match unsafe { state(ctl) } {
        Ok(st) => {
            // Infinity (off) is allowed; NaN and non-positive values are not.
            if max_position > T::ZERO && max_angle > T::ZERO {
                st.max_jump = [max_position, max_angle];
                st.jump_check = Real::is_finite(max_position) || Real::is_finite(max_angle);
                S::COMANIP_OK
            } else {
                S::COMANIP_BAD_ARGUMENT
            }
        }
        Err(s) => s,
    }
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn rearm<T: Flavour>(ctl: *mut State<T>) -> comanip_status {
    // SAFETY: contract of this function.
    match unsafe { state(ctl) } {
        Ok(st) => {
            st.halt = S::COMANIP_OK;
            st.have_t = false;
            st.last_ts_key = [clock::NO_PREVIOUS; COMANIP_MAX_ROBOTS];
            st.have_output = false;
            // The robots were stopped: the acceleration limits start again from rest.
            st.ctl.reset();
            S::COMANIP_OK
        }
        Err(s) => s,
    }
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn halt_reason<T: Flavour>(ctl: *const State<T>) -> comanip_status {
    // SAFETY: contract; `state` only reads through the pointer here.
    match unsafe { state(ctl.cast_mut()) } {
        Ok(st) => st.halt,
        Err(s) => s,
    }
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn n_zeta<T: Flavour>(ctl: *const State<T>) -> usize {
    // SAFETY: contract.
    match unsafe { state(ctl.cast_mut()) } {
        Ok(st) => st.ctl.config().n_zeta(),
        Err(_) => 0,
    }
}

/// Which output a vector getter copies.
#[derive(Clone, Copy)]
pub(crate) enum Field {
    Zeta,
    ZetaD,
    Error,
    Ee,
}

/// # Safety
/// `ctl` NULL or valid storage; `out` NULL or valid for `len` writes.
pub(crate) unsafe fn get_vec<T: Flavour>(
    ctl: *const State<T>,
    field: Field,
    out: *mut T,
    len: usize,
) -> comanip_status {
    if out.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: contract.
    let st = match unsafe { state(ctl.cast_mut()) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    let n = st.ctl.config().n_zeta();
    let mut buf = [T::ZERO; COMANIP_MAX_ZETA];
    if st.have_output {
        match field {
            Field::Zeta => buf = st.out.zeta,
            Field::ZetaD => buf = st.out.zeta_d,
            Field::Error => buf = st.out.error,
            Field::Ee => {
                for (b, x) in buf.iter_mut().zip(st.out.ee.iter().flatten()) {
                    *b = *x;
                }
            }
        }
    }
    for (i, x) in buf.iter().enumerate().take(n.min(len)) {
        // SAFETY: i < len, the caller declared len writable entries.
        unsafe { out.add(i).write(*x) };
    }
    if len < n {
        S::COMANIP_BUFFER_TOO_SMALL
    } else if !st.have_output {
        S::COMANIP_NO_DATA
    } else {
        S::COMANIP_OK
    }
}

/// # Safety
/// `ctl` NULL or valid storage; `v`, `flags` NULL or writable.
pub(crate) unsafe fn get_scalars<T: Flavour>(
    ctl: *const State<T>,
    v: *mut T,
    flags: *mut u32,
) -> comanip_status {
    if v.is_null() && flags.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: contract.
    let st = match unsafe { state(ctl.cast_mut()) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    let (lyap, fl) = if st.have_output {
        (st.out.lyapunov, u32::from(st.out.status.0))
    } else {
        (T::ZERO, 0)
    };
    // SAFETY: each pointer is NULL or writable (contract).
    unsafe {
        if !v.is_null() {
            v.write(lyap);
        }
        if !flags.is_null() {
            flags.write(fl);
        }
    }
    if st.have_output {
        S::COMANIP_OK
    } else {
        S::COMANIP_NO_DATA
    }
}

/// # Safety
/// `ctl` NULL or valid storage; `flags` NULL or valid for `n` writes.
pub(crate) unsafe fn get_robot_flags<T: Flavour>(
    ctl: *const State<T>,
    flags: *mut u32,
    n: usize,
) -> comanip_status {
    if flags.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // SAFETY: contract.
    let st = match unsafe { state(ctl.cast_mut()) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    let nr = st.ctl.config().n_robots;
    for i in 0..n.min(nr) {
        let f = match (st.have_output, st.out.robot_status.get(i)) {
            (true, Some(s)) => u32::from(s.0),
            _ => 0,
        };
        // SAFETY: i < n, the caller declared n writable entries.
        unsafe { flags.add(i).write(f) };
    }
    if n < nr {
        S::COMANIP_BUFFER_TOO_SMALL
    } else if !st.have_output {
        S::COMANIP_NO_DATA
    } else {
        S::COMANIP_OK
    }
}

/// The text of a status code.
pub(crate) fn status_text(s: i32) -> &'static core::ffi::CStr {
    match s {
        0 => c"ok",
        1 => c"controller halted by an earlier error; call comanip_rearm",
        2 => c"NULL pointer argument",
        3 => c"controller not initialised (comanip_init)",
        4 => c"NaN or infinite time, measurement or reference",
        5 => c"watchdog: measurement older than max_measurement_age",
        6 => c"measurement timestamp later than the step time",
        7 => c"step time earlier than the previous step",
        8 => c"array length does not match the fleet",
        9 => c"buffer too small",
        10 => c"no data: no successful step since init, rearm or the last error",
        11 => c"external reference missing, or given for a non-external trajectory",
        12 => c"formation undefined: end-effectors stacked vertically",
        13 => c"singular Jacobian (paper mode) or non-finite command",
        14 => c"platform, trajectory, weighting, theta or mode kind out of range",
        15 => c"the fleet has no robot",
        16 => c"more than COMANIP_MAX_ROBOTS robots",
        17 => c"a robot needs 1 or 2 arms",
        18 => c"at least 2 end-effectors required",
        19 => c"more than COMANIP_MAX_EE end-effectors",
        20 => c"non-finite configuration value",
        21 => c"negative platform height",
        22 => c"link lengths must be finite and >= 0 with l2+l3+l4 > 0",
        23 => c"negative nominal reach",
        24 => c"car-like wheelbase must be > 0",
        25 => c"car-like max_steer must be in (0, pi/2)",
        26 => c"shape: need d > 0, |phi| < pi/2, finite values",
        27 => c"gains must be finite and >= 0",
        28 => c"trajectory: finite values, radius >= 0 and period > 0 required",
        29 => c"robust-mode parameter out of range",
        30 => c"max_measurement_age must be > 0 (INFINITY disables the watchdog)",
        31 => c"internal error (panic caught at the API boundary)",
        32 => c"simulation step and duration (and time steps) must be finite and > 0",
        33 => c"limits: bounds in order, limits > 0, initial joints within their range",
        34 => c"storage size smaller than sizeof(comanip_controller_t) (or _f_t)",
        35 => c"storage address not a multiple of COMANIP_STORAGE_ALIGN (8)",
        36 => c"measurement older than the same robot's previous one (out of order)",
        37 => c"implausible jump of a position, yaw or joint since the previous step",
        38 => c"argument out of range (jump limit not > 0, non-finite start time)",
        39 => c"a robot's shape (platform, arm count) is not one this library was built with",
        40 => c"reference message refused: wrong length (COMANIP_REFERENCE_LEN bytes)",
        41 => c"reference message refused: not a comanip message (magic)",
        42 => c"reference message refused: unknown layout version",
        43 => c"reference message refused: not a reference message (kind)",
        44 => c"reference message refused: checksum mismatch (corrupted)",
        45 => c"reference message refused: malformed (arm count, reserved bytes, absent arm)",
        46 => c"reference message refused: non-finite number",
        47 => c"reference message refused: for another robot or arm count",
        48 => c"reference message refused: not newer than the current reference",
        49 => c"no such robot: index not in the fleet",
        50 => c"robot controller storage too small or misaligned",
        _ => c"unknown status code",
    }
}

/// Returns a static, NUL-terminated English description of a status code
/// (any value; unknown codes give "unknown status code"). Never NULL.
#[no_mangle]
pub extern "C" fn comanip_status_str(status: i32) -> *const c_char {
    status_text(status).as_ptr()
}

pub use impls::*;

#[cfg(all(
    target_os = "none",
    not(feature = "std"),
    not(feature = "external-panic-handler")
))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // panic = abort: trap so that the firmware's fault handler (and watchdog) take over.
    loop {
        #[cfg(target_arch = "arm")]
        // SAFETY: `udf` raises a fault; it has no memory effects.
        unsafe {
            core::arch::asm!("udf #0")
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view_is_the_fields<T: Real>() {
        let mut m = comanip_measurement::<T> {
            timestamp: 7.5,
            pose: [T::of(1.0), T::of(-2.0), T::of(0.5)],
            q: [[T::ZERO; COMANIP_JOINTS]; COMANIP_MAX_ARMS],
        };
        for (k, q) in m.q.iter_mut().flatten().enumerate() {
            *q = T::of(0.1 * k as f64 + 0.05);
        }
        let view: &RobotState<T> = m.as_ref();
        assert_eq!((view.pose, view.q), (m.pose, m.q));
        assert!(core::ptr::eq(&view.pose, &m.pose) && core::ptr::eq(&view.q, &m.q));
    }

    #[test]
    fn a_measurement_is_viewed_as_its_robot_state_in_place() {
        view_is_the_fields::<f32>();
        view_is_the_fields::<f64>();
    }

    #[test]
    fn status_texts_are_distinct() {
        assert_eq!(status_text(COMANIP_N_STATUS), c"unknown status code");
        for a in 0..COMANIP_N_STATUS {
            assert_ne!(status_text(a), c"unknown status code");
            for b in 0..a {
                assert_ne!(status_text(a), status_text(b));
            }
        }
    }

    #[test]
    fn panic_is_caught() {
        let mut zeroed = false;
        let s = guarded(|| panic!("boom"), || zeroed = true);
        assert_eq!(s, S::COMANIP_PANIC);
        assert!(zeroed);
    }

    #[test]
    fn storage_sizes() {
        std::println!(
            "State<f64> {} B, State<f32> {} B",
            size_of::<State<f64>>(),
            size_of::<State<f32>>()
        );
        // Keep the slack reasonable: the header's sizes should not waste much RAM.
        assert!(size_of::<State<f64>>() + 1200 > size_of::<comanip_controller_t>());
        assert!(size_of::<State<f32>>() + 1200 > size_of::<comanip_controller_f_t>());
    }
}
