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

use comanip_core::robot::arm_reach;
use comanip_core::{
    ArmConfig, ControlMode, Controller, Error, FleetConfig, Output, Platform, Real, Reference,
    RobotCommand, RobotConfig, RobotState, RobustParams, ThetaMode, Trajectory, Weighting,
};
use core::ffi::c_char;
use core::mem::{align_of, size_of};
use core::ptr;

mod impls;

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
pub const COMANIP_CONTROLLER_WORDS: usize = 1472;
/// Size in 8-byte words of the storage of a `float` controller.
pub const COMANIP_CONTROLLER_F_WORDS: usize = 768;

/// Status flag (`comanip_get_flags`): variable damping engaged for some robot (robust mode).
pub const COMANIP_FLAG_DAMPED: u32 = 1;
/// Status flag: a car-like robot's yaw rate or steering angle was clamped.
pub const COMANIP_FLAG_STEER_CLAMPED: u32 = 2;
/// Status flag: some robot's command was scaled down to its velocity limits (robust mode).
pub const COMANIP_FLAG_LIMITED: u32 = 4;
/// Status flag: the measured formation is near a rank loss of the inverse formation Jacobian.
pub const COMANIP_FLAG_NEAR_SINGULAR: u32 = 8;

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
    // The caller-provided storage must hold the controller state.
    assert!(size_of::<State<f64>>() <= size_of::<comanip_controller_t>());
    assert!(align_of::<State<f64>>() <= align_of::<comanip_controller_t>());
    assert!(size_of::<State<f32>>() <= size_of::<comanip_controller_f_t>());
    assert!(align_of::<State<f32>>() <= align_of::<comanip_controller_f_t>());
};

/// Result of every API call. `COMANIP_OK` is 0; every other value is an error.
/// A step that returns an error has written zero velocities to every command and
/// latched the controller HALTED (see `comanip_step`).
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
    /// Paper mode only: a robot's Jacobian is singular (the undamped law is undefined).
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
}

use comanip_status as S;

/// Platform kinds (`comanip_robot_t.platform`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum comanip_platform {
    /// Differential drive: commands `u`, `omega`.
    COMANIP_PLATFORM_UNICYCLE = 0,
    /// Ackermann steering (rear-axle reference): commands `u`, `delta` (and the yaw rate `omega`).
    COMANIP_PLATFORM_CAR_LIKE = 1,
    /// Holonomic: commands `u`, `u_lat`, `omega`.
    COMANIP_PLATFORM_OMNIDIRECTIONAL = 2,
}

/// Trajectory kinds of the point of interest (`comanip_trajectory_t.kind`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum comanip_trajectory_kind {
    /// `P_d = center`.
    COMANIP_TRAJECTORY_HOLD = 0,
    /// `P_d = center + velocity * t`.
    COMANIP_TRAJECTORY_LINE = 1,
    /// `P_d = center + radius [cos wt, sin wt, 0]`, `w = 2 pi / period`.
    COMANIP_TRAJECTORY_CIRCLE = 2,
    /// Gerono lemniscate `P_d = center + [R sin wt, R sin wt cos wt, 0]`.
    COMANIP_TRAJECTORY_FIGURE_EIGHT = 3,
    /// zeta_d and its derivative come from `comanip_step_external` at every step.
    COMANIP_TRAJECTORY_EXTERNAL = 4,
}

/// Formation chain weighting (`comanip_formation_t.weighting`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum comanip_weighting {
    /// alpha_k = 1/2 (the paper's midpoint).
    COMANIP_WEIGHTING_MIDPOINT = 0,
    /// alpha_k = 1/(k+1): the point of interest is the centroid of the end-effectors.
    COMANIP_WEIGHTING_CENTROID = 1,
}

/// How the desired theta_k are produced (`comanip_formation_t.theta`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum comanip_theta_mode {
    /// theta_k = shape theta_k.
    COMANIP_THETA_FIXED = 0,
    /// theta_k = path heading + shape theta_k.
    COMANIP_THETA_TANGENT = 1,
}

/// Control modes (`comanip_fleet_t.mode`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum comanip_mode {
    /// The law exactly as the paper writes it (W = I, no damping, no null-space terms).
    COMANIP_MODE_PAPER = 0,
    /// Weights, variable damping, null-space terms, car-like clamp-and-resolve, limits.
    COMANIP_MODE_ROBUST = 1,
}

/// One 4-DOF arm. `q_nominal` and `reach` are robust-mode targets;
/// `comanip_arm_defaults` sets them from `q0` and `links`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_arm<T> {
    /// Mount point (mx, my) in the platform frame, m.
    pub mount: [T; 2],
    /// Link lengths l1..l4, m (l1 vertical).
    pub links: [T; 4],
    /// Initial joints q1..q4, rad (used by simulated plants).
    pub q0: [T; 4],
    /// Nominal posture of the robust mode's joint-centring term, rad.
    pub q_nominal: [T; 4],
    /// Nominal horizontal reach from the mount point (robust mode's base term), m.
    pub reach: T,
}

/// One mobile manipulator.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_robot<T> {
    /// Platform kind, a `comanip_platform` value.
    pub platform: u32,
    /// Number of arms, 1 or 2.
    pub n_arms: u32,
    /// Height of the arm bases above the ground (h_alt), m.
    pub height: T,
    /// Initial platform pose (x, y, psi), m, m, rad (used by simulated plants).
    pub pose0: [T; 3],
    /// Car-like wheelbase L, m (ignored for other platforms).
    pub wheelbase: T,
    /// Car-like steering limit, rad, in (0, pi/2) (ignored for other platforms).
    pub max_steer: T,
    /// Arms; entries past `n_arms` are ignored.
    pub arms: [comanip_arm<T>; COMANIP_MAX_ARMS],
}

/// Desired trajectory of the point of interest.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_trajectory<T> {
    /// A `comanip_trajectory_kind` value.
    pub kind: u32,
    /// Center (hold, circle, figure-eight) or start point (line), m.
    pub center: [T; 3],
    /// Line velocity, m/s (line only).
    pub velocity: [T; 3],
    /// Radius R, m (circle, figure-eight).
    pub radius: T,
    /// Seconds per lap (circle, figure-eight).
    pub period: T,
}

/// Desired formation shape and chain weighting.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_formation<T> {
    /// A `comanip_weighting` value.
    pub weighting: u32,
    /// A `comanip_theta_mode` value.
    pub theta: u32,
    /// (d_k, theta_k or theta offset, phi_k) for k = 1..M-1 (m, rad, rad).
    pub shape: [[T; 3]; COMANIP_MAX_SHAPES],
}

/// Gains of the formation law (k1, k2 per zeta component) and the kinematic law
/// (k3, k4 per axis x, y, z); all >= 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_gains<T> {
    /// K1 per zeta component (first 3M used).
    pub k1: [T; COMANIP_MAX_ZETA],
    /// K2 per zeta component (first 3M used).
    pub k2: [T; COMANIP_MAX_ZETA],
    /// k3 per axis x, y, z, m/s.
    pub k3: [T; 3],
    /// k4 per axis x, y, z, 1/m.
    pub k4: [T; 3],
}

/// Robust-mode parameters (ignored in paper mode); defaults in brackets.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_robust<T> {
    /// Weight of each platform input [5].
    pub platform_weight: T,
    /// Weight of each joint [1].
    pub joint_weight: T,
    /// Damping starts when sigma_min(J W^-1/2) is below this [0.05].
    pub damping_threshold: T,
    /// Damping at sigma_min = 0 [0.05].
    pub damping_max: T,
    /// Joint-centring gain, 1/s [1].
    pub posture_gain: T,
    /// Base heading gain, 1/s [2].
    pub base_heading_gain: T,
    /// Base reach gain, 1/s [1].
    pub base_reach_gain: T,
    /// Platform speed limit, m/s [1.5].
    pub max_speed: T,
    /// Platform yaw-rate limit, rad/s [3].
    pub max_yaw_rate: T,
    /// Joint rate limit, rad/s [3].
    pub max_joint_rate: T,
}

/// The whole fleet configuration. Start from `comanip_fleet_defaults`, then fill
/// the robots and the scenario.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_fleet<T> {
    /// Number of robots, 1..`COMANIP_MAX_ROBOTS`.
    pub n_robots: u32,
    /// A `comanip_mode` value [robust].
    pub mode: u32,
    /// Robots; entries past `n_robots` are ignored.
    pub robots: [comanip_robot<T>; COMANIP_MAX_ROBOTS],
    /// Desired formation [midpoint, tangent, zero shapes].
    pub formation: comanip_formation<T>,
    /// Desired trajectory [hold at the origin].
    pub trajectory: comanip_trajectory<T>,
    /// Gains [k1 0.5, k2 1, k3 0.5, k4 1].
    pub gains: comanip_gains<T>,
    /// Robust-mode parameters.
    pub robust: comanip_robust<T>,
    /// Watchdog: a measurement older than this (step time minus its timestamp), s,
    /// halts the controller; must be > 0, INFINITY disables it [0.1].
    pub max_measurement_age: T,
}

/// The measured state of one robot with the time it was taken.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_measurement<T> {
    /// Time the measurement was taken, s (same clock as the step time).
    pub timestamp: T,
    /// Platform pose (x, y, psi), m, m, rad.
    pub pose: [T; 3],
    /// Joints q1..q4 of each arm, rad (rows past the robot's arm count ignored).
    pub q: [[T; COMANIP_JOINTS]; COMANIP_MAX_ARMS],
}

/// Velocity command of one robot. All zero means stopped.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct comanip_command<T> {
    /// Forward speed u, m/s.
    pub u: T,
    /// Lateral speed, m/s (omnidirectional only, else 0).
    pub u_lat: T,
    /// Yaw rate, rad/s (car-like: the rate that `delta` realises).
    pub omega: T,
    /// Steering angle, rad (car-like only, else 0).
    pub delta: T,
    /// Joint rates of each arm, rad/s.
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

/// `double` arm.
pub type comanip_arm_t = comanip_arm<f64>;
/// `float` arm.
pub type comanip_arm_f_t = comanip_arm<f32>;
/// `double` robot.
pub type comanip_robot_t = comanip_robot<f64>;
/// `float` robot.
pub type comanip_robot_f_t = comanip_robot<f32>;
/// `double` trajectory.
pub type comanip_trajectory_t = comanip_trajectory<f64>;
/// `float` trajectory.
pub type comanip_trajectory_f_t = comanip_trajectory<f32>;
/// `double` formation.
pub type comanip_formation_t = comanip_formation<f64>;
/// `float` formation.
pub type comanip_formation_f_t = comanip_formation<f32>;
/// `double` gains.
pub type comanip_gains_t = comanip_gains<f64>;
/// `float` gains.
pub type comanip_gains_f_t = comanip_gains<f32>;
/// `double` robust-mode parameters.
pub type comanip_robust_t = comanip_robust<f64>;
/// `float` robust-mode parameters.
pub type comanip_robust_f_t = comanip_robust<f32>;
/// `double` fleet.
pub type comanip_fleet_t = comanip_fleet<f64>;
/// `float` fleet.
pub type comanip_fleet_f_t = comanip_fleet<f32>;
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
    /// Time of the last successful step.
    last_t: T,
    /// Watchdog age, s.
    max_age: T,
    ctl: Controller<T>,
    out: Output<T>,
    /// Scratch copy of the last measurements (kept here, not on the stack, so a
    /// step does not zero-fill a 16-robot array each period).
    meas: [RobotState<T>; COMANIP_MAX_ROBOTS],
}

fn kind<K: Copy>(v: u32, table: &[K]) -> Result<K, comanip_status> {
    table.get(v as usize).copied().ok_or(S::COMANIP_BAD_KIND)
}

fn config_error(e: comanip_core::ConfigError) -> comanip_status {
    use comanip_core::ConfigError as E;
    match e {
        E::NoRobots => S::COMANIP_NO_ROBOTS,
        E::TooManyRobots => S::COMANIP_TOO_MANY_ROBOTS,
        E::ArmCount { .. } => S::COMANIP_BAD_ARM_COUNT,
        E::TooFewEndEffectors => S::COMANIP_TOO_FEW_EE,
        E::TooManyEndEffectors => S::COMANIP_TOO_MANY_EE,
        E::NonFinite { .. } => S::COMANIP_CONFIG_NON_FINITE,
        E::NegativeHeight { .. } => S::COMANIP_BAD_HEIGHT,
        E::LinkLength { .. } => S::COMANIP_BAD_LINKS,
        E::NegativeReach { .. } => S::COMANIP_BAD_REACH,
        E::Wheelbase { .. } => S::COMANIP_BAD_WHEELBASE,
        E::MaxSteer { .. } => S::COMANIP_BAD_MAX_STEER,
        E::Shape { .. } => S::COMANIP_BAD_SHAPE,
        E::Gain => S::COMANIP_BAD_GAIN,
        E::Trajectory => S::COMANIP_BAD_TRAJECTORY,
        E::Robust => S::COMANIP_BAD_ROBUST,
    }
}

fn step_error(e: Error) -> comanip_status {
    match e {
        Error::NonFinite => S::COMANIP_NON_FINITE,
        Error::FormationUndefined { .. } => S::COMANIP_FORMATION_UNDEFINED,
        Error::Singular { .. } => S::COMANIP_SINGULAR,
        Error::Reference => S::COMANIP_REFERENCE,
        Error::StepSize => S::COMANIP_PANIC,
    }
}

/// The core's configuration from the C description, checked.
pub fn to_config<T: Real>(f: &comanip_fleet<T>) -> Result<FleetConfig<T>, comanip_status> {
    let n = f.n_robots as usize;
    if n == 0 {
        return Err(S::COMANIP_NO_ROBOTS);
    }
    let robots = f.robots.get(..n).ok_or(S::COMANIP_TOO_MANY_ROBOTS)?;
    let mut cfg = FleetConfig::<T>::empty();
    use ControlMode as M;
    cfg.mode = kind(f.mode, &[M::Paper, M::Robust])?;
    for r in robots {
        use Platform as P;
        let n_arms = r.n_arms as usize;
        if n_arms == 0 || n_arms > COMANIP_MAX_ARMS {
            return Err(S::COMANIP_BAD_ARM_COUNT);
        }
        let arm = |a: &comanip_arm<T>| ArmConfig {
            mount: a.mount,
            links: a.links,
            q0: a.q0,
            q_nominal: a.q_nominal,
            reach: a.reach,
        };
        let robot = RobotConfig {
            platform: kind(r.platform, &[P::Unicycle, P::CarLike, P::Omnidirectional])?,
            height: r.height,
            pose0: r.pose0,
            wheelbase: r.wheelbase,
            max_steer: r.max_steer,
            n_arms,
            arms: r.arms.each_ref().map(arm),
        };
        cfg.push_robot(robot).map_err(config_error)?;
    }
    cfg.formation.weighting = kind(
        f.formation.weighting,
        &[Weighting::Midpoint, Weighting::Centroid],
    )?;
    cfg.formation.theta = kind(f.formation.theta, &[ThetaMode::Fixed, ThetaMode::Tangent])?;
    cfg.formation.shape = f.formation.shape;
    let t = &f.trajectory;
    let (center, velocity, radius, period) = (t.center, t.velocity, t.radius, t.period);
    cfg.trajectory = match t.kind {
        0 => Trajectory::Hold { center },
        1 => Trajectory::Line { center, velocity },
        2 => Trajectory::Circle {
            center,
            radius,
            period,
        },
        3 => Trajectory::FigureEight {
            center,
            radius,
            period,
        },
        4 => Trajectory::External,
        _ => return Err(S::COMANIP_BAD_KIND),
    };
    let g = &f.gains;
    cfg.gains.k1 = g.k1;
    cfg.gains.k2 = g.k2;
    cfg.gains.k3 = g.k3;
    cfg.gains.k4 = g.k4;
    let p = &f.robust;
    cfg.robust = RobustParams {
        platform_weight: p.platform_weight,
        joint_weight: p.joint_weight,
        damping_threshold: p.damping_threshold,
        damping_max: p.damping_max,
        posture_gain: p.posture_gain,
        base_heading_gain: p.base_heading_gain,
        base_reach_gain: p.base_reach_gain,
        max_speed: p.max_speed,
        max_yaw_rate: p.max_yaw_rate,
        max_joint_rate: p.max_joint_rate,
    };
    cfg.validate().map_err(config_error)?;
    if !(f.max_measurement_age > T::ZERO) {
        return Err(S::COMANIP_BAD_WATCHDOG);
    }
    Ok(cfg)
}

/// The C description of a core configuration (used by `comanip_fleet_defaults` and tests).
pub fn from_config<T: Real>(cfg: &FleetConfig<T>, max_measurement_age: T) -> comanip_fleet<T> {
    let arm = |a: &ArmConfig<T>| comanip_arm {
        mount: a.mount,
        links: a.links,
        q0: a.q0,
        q_nominal: a.q_nominal,
        reach: a.reach,
    };
    let robot = |r: &RobotConfig<T>| comanip_robot {
        platform: r.platform as u32,
        n_arms: r.n_arms as u32,
        height: r.height,
        pose0: r.pose0,
        wheelbase: r.wheelbase,
        max_steer: r.max_steer,
        arms: r.arms.each_ref().map(arm),
    };
    let z3 = [T::ZERO; 3];
    let (kind, center, velocity, radius, period) = match cfg.trajectory {
        Trajectory::Hold { center } => (0, center, z3, T::ZERO, T::ONE),
        Trajectory::Line { center, velocity } => (1, center, velocity, T::ZERO, T::ONE),
        Trajectory::Circle {
            center,
            radius,
            period,
        } => (2, center, z3, radius, period),
        Trajectory::FigureEight {
            center,
            radius,
            period,
        } => (3, center, z3, radius, period),
        Trajectory::External => (4, z3, z3, T::ZERO, T::ONE),
    };
    let p = &cfg.robust;
    comanip_fleet {
        n_robots: cfg.n_robots as u32,
        mode: cfg.mode as u32,
        robots: cfg.robots.each_ref().map(robot),
        formation: comanip_formation {
            weighting: cfg.formation.weighting as u32,
            theta: cfg.formation.theta as u32,
            shape: cfg.formation.shape,
        },
        trajectory: comanip_trajectory {
            kind,
            center,
            velocity,
            radius,
            period,
        },
        gains: comanip_gains {
            k1: cfg.gains.k1,
            k2: cfg.gains.k2,
            k3: cfg.gains.k3,
            k4: cfg.gains.k4,
        },
        robust: comanip_robust {
            platform_weight: p.platform_weight,
            joint_weight: p.joint_weight,
            damping_threshold: p.damping_threshold,
            damping_max: p.damping_max,
            posture_gain: p.posture_gain,
            base_heading_gain: p.base_heading_gain,
            base_reach_gain: p.base_reach_gain,
            max_speed: p.max_speed,
            max_yaw_rate: p.max_yaw_rate,
            max_joint_rate: p.max_joint_rate,
        },
        max_measurement_age,
    }
}

/// Runs `f`; in std builds a panic becomes `COMANIP_PANIC` after `on_panic` ran.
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
/// bytes, aligned for `State<T>` (guaranteed by the `comanip_controller*_t` types).
unsafe fn state<'a, T: Flavour>(ctl: *mut State<T>) -> Result<&'a mut State<T>, comanip_status> {
    if ctl.is_null() {
        return Err(S::COMANIP_NULL_POINTER);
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

pub(crate) fn fleet_defaults<T: Real>() -> comanip_fleet<T> {
    from_config(&FleetConfig::<T>::empty(), T::of(0.1))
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
    unsafe { fleet.write(fleet_defaults()) };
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
    a.q_nominal = a.q0;
    a.reach = arm_reach(&a.links, &a.q_nominal);
}

/// # Safety
/// `ctl` NULL or valid storage for `State<T>`; `fleet` NULL or a valid fleet.
pub(crate) unsafe fn init<T: Flavour>(
    ctl: *mut State<T>,
    fleet: *const comanip_fleet<T>,
) -> comanip_status {
    if ctl.is_null() || fleet.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    guarded(
        || {
            // SAFETY: ctl is non-NULL storage for State<T> (see the function contract).
            unsafe { ptr::addr_of_mut!((*ctl).magic).write(0) };
            // SAFETY: fleet is non-NULL and points to a readable fleet.
            let f = unsafe { &*fleet };
            let cfg = match to_config(f) {
                Ok(c) => c,
                Err(s) => return s,
            };
            let controller = match Controller::new(cfg) {
                Ok(c) => c,
                Err(e) => return config_error(e),
            };
            // Field by field, in place: no second copy of the state on the stack.
            // SAFETY: storage is large and aligned enough (compile-time asserts above);
            // every field is written before `magic` marks the state initialised.
            unsafe {
                ptr::addr_of_mut!((*ctl).halt).write(S::COMANIP_OK);
                ptr::addr_of_mut!((*ctl).have_output).write(false);
                ptr::addr_of_mut!((*ctl).have_t).write(false);
                ptr::addr_of_mut!((*ctl).last_t).write(T::ZERO);
                ptr::addr_of_mut!((*ctl).max_age).write(f.max_measurement_age);
                ptr::addr_of_mut!((*ctl).ctl).write(controller);
                ptr::addr_of_mut!((*ctl).out).write(Output::zero());
                ptr::addr_of_mut!((*ctl).meas).write([RobotState::zero(); COMANIP_MAX_ROBOTS]);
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

/// # Safety
/// Pointers NULL or valid for the lengths given with them.
pub(crate) unsafe fn step<T: Flavour>(
    ctl: *mut State<T>,
    t: T,
    meas: *const comanip_measurement<T>,
    n_meas: usize,
    reference: Option<RefArgs<T>>,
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
    t: T,
    meas: *const comanip_measurement<T>,
    n_meas: usize,
    reference: Option<RefArgs<T>>,
    cmd: *mut comanip_command<T>,
    n_cmd: usize,
) -> comanip_status {
    if st.halt != S::COMANIP_OK {
        return S::COMANIP_HALTED;
    }
    if cmd.is_null() || meas.is_null() {
        return S::COMANIP_NULL_POINTER;
    }
    // Borrowed, not copied: the configuration is ~6 KB (f64) and this is the hot path.
    let cfg = st.ctl.config();
    let n = cfg.n_robots;
    if n_meas != n || n_cmd < n {
        return S::COMANIP_BAD_LENGTH;
    }
    if !Real::is_finite(t) {
        return S::COMANIP_NON_FINITE;
    }
    if st.have_t && t < st.last_t {
        return S::COMANIP_TIME_BACKWARDS;
    }
    for (i, (s, rc)) in st.meas.iter_mut().zip(cfg.robots()).enumerate() {
        // SAFETY: i < n = n_meas, the caller declared n_meas readable entries.
        let m = unsafe { meas.add(i).read() };
        s.pose = m.pose;
        s.q = m.q;
        if !Real::is_finite(m.timestamp) || !s.is_finite(rc.n_arms) {
            return S::COMANIP_NON_FINITE;
        }
        if m.timestamp > t {
            return S::COMANIP_TIMESTAMP_AHEAD;
        }
        if t - m.timestamp > st.max_age {
            return S::COMANIP_STALE_MEASUREMENT;
        }
    }
    let external = matches!(cfg.trajectory, Trajectory::External);
    let rf_store;
    let rf = match (external, reference) {
        (false, None) => None,
        (true, Some(r)) => {
            let mut rf = Reference::zero();
            if r.zeta_d.is_null() || r.zeta_d_dot.is_null() {
                return S::COMANIP_NULL_POINTER;
            }
            if r.n_zeta != cfg.n_zeta() {
                return S::COMANIP_BAD_LENGTH;
            }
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
                return S::COMANIP_NON_FINITE;
            }
            rf_store = rf;
            Some(&rf_store)
        }
        _ => return S::COMANIP_REFERENCE,
    };
    let states = st.meas.get(..n).unwrap_or(&[]);
    if let Err(e) = st.ctl.step(t, states, rf, &mut st.out) {
        return step_error(e);
    }
    let cmds = st.out.commands.get(..n).unwrap_or(&[]);
    if !cmds.iter().all(RobotCommand::is_finite) {
        return S::COMANIP_NON_FINITE;
    }
    for (i, &c) in cmds.iter().enumerate() {
        // SAFETY: i < n <= n_cmd, the caller declared n_cmd writable entries.
        unsafe { cmd.add(i).write(c.into()) };
    }
    st.have_output = true;
    st.have_t = true;
    st.last_t = t;
    S::COMANIP_OK
}

/// # Safety
/// `ctl` NULL or valid storage.
pub(crate) unsafe fn rearm<T: Flavour>(ctl: *mut State<T>) -> comanip_status {
    // SAFETY: contract of this function.
    match unsafe { state(ctl) } {
        Ok(st) => {
            st.halt = S::COMANIP_OK;
            st.have_t = false;
            st.have_output = false;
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
        13 => c"singular Jacobian (paper mode)",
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

    #[test]
    fn status_texts_are_distinct() {
        for a in 0..=31 {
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
        // Keep the slack reasonable: the header's sizes should not waste much RAM.
        assert!(size_of::<State<f64>>() + 1200 > size_of::<comanip_controller_t>());
        assert!(size_of::<State<f32>>() + 1200 > size_of::<comanip_controller_f_t>());
    }
}
