//! The exported entry points, `double` and `float` flavours. Each is a thin wrapper
//! around the generic implementation in the crate root; the pointer casts are
//! sound because `comanip_controller*_t` is at least as large and aligned as the
//! state (compile-time asserts in the crate root), and every entry point checks
//! the storage's alignment (and `comanip_init*` its size) before using it.
#![allow(clippy::missing_safety_doc)]

use crate::*;

/// Fills `*fleet` with the defaults (double flavour): no robots, robust mode,
/// midpoint weighting, tangent theta, hold at the origin, k1 = 0.5, k2 = 1,
/// k3 = 0.5, k4 = 1, the robust parameters' defaults and a 0.1 s watchdog.
/// Returns `COMANIP_NULL_POINTER` if `fleet` is NULL.
#[no_mangle]
pub unsafe extern "C" fn comanip_fleet_defaults(fleet: *mut comanip_fleet_t) -> comanip_status {
    // SAFETY: NULL or writable (caller contract).
    unsafe { write_fleet_defaults(fleet) }
}

/// Sets an arm's robust-mode targets from its other fields (double flavour):
/// `q_nominal = q0` and `reach` = the horizontal reach at `q_nominal`.
/// Returns `COMANIP_NULL_POINTER` if `arm` is NULL.
#[no_mangle]
pub unsafe extern "C" fn comanip_arm_defaults(arm: *mut comanip_arm_t) -> comanip_status {
    // SAFETY: NULL or a valid, writable arm (caller contract).
    unsafe { arm_defaults_at(arm) }
}

/// Validates `*fleet` and initialises the controller in the caller's storage
/// `*ctl` of `size` bytes (double flavour); pass `sizeof *ctl` (or the size of the
/// buffer `ctl` points into). On success the controller is armed, with no output
/// yet. Every failure first marks the storage uninitialised (every later call
/// returns `COMANIP_NOT_INITIALIZED`; only the first 4 bytes are written, and
/// only if `size >= 4`), then returns the first problem, checked in order: NULL
/// `ctl` (`COMANIP_NULL_POINTER`), an address that is not a multiple of
/// `COMANIP_STORAGE_ALIGN` (`COMANIP_BAD_ALIGNMENT`), `size < sizeof(comanip_controller_t)`
/// (`COMANIP_BAD_STORAGE_SIZE`), NULL `fleet`, then the fleet's own errors. Nothing
/// is ever written past `size` bytes. `*fleet` is copied; it need not outlive the call.
#[no_mangle]
pub unsafe extern "C" fn comanip_init(
    ctl: *mut comanip_controller_t,
    size: usize,
    fleet: *const comanip_fleet_t,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `size` bytes.
    unsafe {
        init(
            ctl.cast::<State<f64>>(),
            size,
            size_of::<comanip_controller_t>(),
            fleet,
        )
    }
}

/// Runs one control period at time `t` (s, `double` in both flavours; see "Time
/// base" in the file comment) (double flavour).
///
/// `meas` holds exactly `n_meas = n_robots` measurements (fleet order); `cmd` has
/// room for `n_cmd >= n_robots` commands (the two arrays and the controller do not
/// overlap; the step reads and writes them in place). On `COMANIP_OK` the first
/// `n_robots` commands are written. On any error the first `min(n_cmd,
/// COMANIP_MAX_ROBOTS)` commands are set to zero velocities (a stopped fleet), the
/// status says why,
/// and the controller latches HALTED: every later step returns `COMANIP_HALTED`
/// with zero commands until `comanip_rearm`. Checks, in order: NULL `ctl`,
/// uninitialised storage, halted, NULL `meas`/`cmd`, lengths, non-finite `t`,
/// `t` earlier than the previous successful step (`COMANIP_TIME_BACKWARDS`;
/// equal is allowed), per measurement: non-finite timestamp, timestamp later
/// than `t`, `t - timestamp > max_measurement_age` (`COMANIP_STALE_MEASUREMENT`),
/// timestamp earlier than the robot's previous one (`COMANIP_OLDER_MEASUREMENT`;
/// equal is allowed), a move beyond the jump limits (`COMANIP_IMPLAUSIBLE_JUMP`,
/// off unless `comanip_set_jump_limits`; a non-finite pose or joint there is
/// `COMANIP_NON_FINITE`); then the control law's own errors, the first of them
/// a non-finite pose or joint (`COMANIP_NON_FINITE`). Trajectory `EXTERNAL` needs
/// `comanip_step_external` (else `COMANIP_REFERENCE`).
#[no_mangle]
pub unsafe extern "C" fn comanip_step(
    ctl: *mut comanip_controller_t,
    t: f64,
    meas: *const comanip_measurement_t,
    n_meas: usize,
    cmd: *mut comanip_command_t,
    n_cmd: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares the lengths.
    unsafe { step(ctl.cast::<State<f64>>(), t, meas, n_meas, None, cmd, n_cmd) }
}

/// As `comanip_step`, for trajectory `EXTERNAL` (double flavour): the desired
/// formation `zeta_d` and its time derivative `zeta_d_dot` (each `n_zeta = 3M`
/// values, see `comanip_n_zeta`) replace the planner for this step.
/// A reference given to a fleet with another trajectory kind is refused
/// (`COMANIP_REFERENCE`), with the same safe-stop semantics as every error.
#[no_mangle]
pub unsafe extern "C" fn comanip_step_external(
    ctl: *mut comanip_controller_t,
    t: f64,
    meas: *const comanip_measurement_t,
    n_meas: usize,
    zeta_d: *const f64,
    zeta_d_dot: *const f64,
    n_zeta: usize,
    cmd: *mut comanip_command_t,
    n_cmd: usize,
) -> comanip_status {
    let r = RefArgs {
        zeta_d,
        zeta_d_dot,
        n_zeta,
    };
    // SAFETY: see the module documentation; the caller declares the lengths.
    unsafe {
        step(
            ctl.cast::<State<f64>>(),
            t,
            meas,
            n_meas,
            Some(&r),
            cmd,
            n_cmd,
        )
    }
}

/// Sets the trajectory's start time `t_start` (s, on the step time's clock) (double
/// flavour): from now on the planner is evaluated at `t - t_start` (and holds its
/// start point, `t - t_start` taken as 0, before `t_start`). `comanip_init` sets 0.
/// Start a trajectory at the current time to keep `t - t_start` small (the float
/// flavour evaluates it as `float`; see "Time base" in the file comment).
/// `COMANIP_BAD_ARGUMENT` for a non-finite `t_start`, `COMANIP_NULL_POINTER` /
/// `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not halt.
#[no_mangle]
pub unsafe extern "C" fn comanip_set_trajectory_start(
    ctl: *mut comanip_controller_t,
    t_start: f64,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { set_trajectory_start(ctl.cast::<State<f64>>(), t_start) }
}

/// Sets the plausibility limits (double flavour): a step fails with
/// `COMANIP_IMPLAUSIBLE_JUMP` (and halts) when, since the previous successful step,
/// a robot's platform moved more than `max_position` (m, horizontal distance), or
/// its yaw (wrapped) or any joint more than `max_angle` (rad). `INFINITY` turns a
/// limit off (the default after init). The first step after init or rearm, and
/// the first one after the limits are turned on, is not checked: no earlier state
/// is kept while the check is off. `COMANIP_BAD_ARGUMENT` (limits unchanged)
/// unless both are > 0 (NaN refused); `COMANIP_NULL_POINTER` /
/// `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not
/// halt.
#[no_mangle]
pub unsafe extern "C" fn comanip_set_jump_limits(
    ctl: *mut comanip_controller_t,
    max_position: f64,
    max_angle: f64,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { set_jump_limits(ctl.cast::<State<f64>>(), max_position, max_angle) }
}

/// Clears a latched halt (double flavour): the next step runs normally. Also
/// forgets the last step time (a restarted clock is accepted) and the last
/// outputs. Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` /
/// `COMANIP_NOT_INITIALIZED`.
#[no_mangle]
pub unsafe extern "C" fn comanip_rearm(ctl: *mut comanip_controller_t) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { rearm(ctl.cast::<State<f64>>()) }
}

/// The error that latched the controller halted, or `COMANIP_OK` when it is
/// armed (double flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`
/// for bad storage.
#[no_mangle]
pub unsafe extern "C" fn comanip_halt_reason(ctl: *const comanip_controller_t) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { halt_reason(ctl.cast::<State<f64>>()) }
}

/// Length 3M of zeta for this fleet (M = number of end-effectors), or 0 for a
/// NULL or uninitialised controller (double flavour).
#[no_mangle]
pub unsafe extern "C" fn comanip_n_zeta(ctl: *const comanip_controller_t) -> usize {
    // SAFETY: see the module documentation.
    unsafe { n_zeta(ctl.cast::<State<f64>>()) }
}

/// Copies the measured formation zeta = f(h) of the last successful step into `out[0..3M]` (double flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_zeta(
    ctl: *const comanip_controller_t,
    out: *mut f64,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f64>>(), Field::Zeta, out, len) }
}

/// Copies the desired formation zeta_d of the last successful step into `out[0..3M]` (double flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_zeta_d(
    ctl: *const comanip_controller_t,
    out: *mut f64,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f64>>(), Field::ZetaD, out, len) }
}

/// Copies the formation error zeta_d - zeta (angles wrapped to (-pi, pi]) of the last successful step into `out[0..3M]` (double flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_error(
    ctl: *const comanip_controller_t,
    out: *mut f64,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f64>>(), Field::Error, out, len) }
}

/// Copies the measured end-effector positions h (x, y, z per end-effector, m) of the last successful step into `out[0..3M]` (double flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_ee(
    ctl: *const comanip_controller_t,
    out: *mut f64,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f64>>(), Field::Ee, out, len) }
}

/// Writes the Lyapunov function V = 1/2 |zeta_d - zeta|^2 of the last successful
/// step to `*v` (double flavour); `COMANIP_NO_DATA` (and 0) if there is none.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_lyapunov(
    ctl: *const comanip_controller_t,
    v: *mut f64,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { get_scalars(ctl.cast::<State<f64>>(), v, ptr::null_mut()) }
}

/// Writes the `COMANIP_FLAG_*` conditions of the last successful step to
/// `*flags` (double flavour); `COMANIP_NO_DATA` (and 0) if there is none.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_flags(
    ctl: *const comanip_controller_t,
    flags: *mut u32,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { get_scalars(ctl.cast::<State<f64>>(), ptr::null_mut(), flags) }
}

/// Writes each robot's `COMANIP_FLAG_*` conditions of the last successful step to
/// `flags[0..n_robots]` (double flavour): which limits its command met. 0 and
/// `COMANIP_NO_DATA` if there is no successful step; `COMANIP_BUFFER_TOO_SMALL` (after
/// writing `n` entries) if `n` is below the fleet's robot count.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_robot_flags(
    ctl: *const comanip_controller_t,
    flags: *mut u32,
    n: usize,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { get_robot_flags(ctl.cast::<State<f64>>(), flags, n) }
}

/// Fills `*fleet` with the defaults (float flavour): no robots, robust mode,
/// midpoint weighting, tangent theta, hold at the origin, k1 = 0.5, k2 = 1,
/// k3 = 0.5, k4 = 1, the robust parameters' defaults and a 0.1 s watchdog.
/// Returns `COMANIP_NULL_POINTER` if `fleet` is NULL.
#[no_mangle]
pub unsafe extern "C" fn comanip_fleet_defaults_f(fleet: *mut comanip_fleet_f_t) -> comanip_status {
    // SAFETY: NULL or writable (caller contract).
    unsafe { write_fleet_defaults(fleet) }
}

/// Sets an arm's robust-mode targets from its other fields (float flavour):
/// `q_nominal = q0` and `reach` = the horizontal reach at `q_nominal`.
/// Returns `COMANIP_NULL_POINTER` if `arm` is NULL.
#[no_mangle]
pub unsafe extern "C" fn comanip_arm_defaults_f(arm: *mut comanip_arm_f_t) -> comanip_status {
    // SAFETY: NULL or a valid, writable arm (caller contract).
    unsafe { arm_defaults_at(arm) }
}

/// Validates `*fleet` and initialises the controller in the caller's storage
/// `*ctl` of `size` bytes (float flavour); pass `sizeof *ctl` (or the size of the
/// buffer `ctl` points into). On success the controller is armed, with no output
/// yet. Every failure first marks the storage uninitialised (every later call
/// returns `COMANIP_NOT_INITIALIZED`; only the first 4 bytes are written, and
/// only if `size >= 4`), then returns the first problem, checked in order: NULL
/// `ctl` (`COMANIP_NULL_POINTER`), an address that is not a multiple of
/// `COMANIP_STORAGE_ALIGN` (`COMANIP_BAD_ALIGNMENT`), `size < sizeof(comanip_controller_f_t)`
/// (`COMANIP_BAD_STORAGE_SIZE`), NULL `fleet`, then the fleet's own errors. Nothing
/// is ever written past `size` bytes. `*fleet` is copied; it need not outlive the call.
#[no_mangle]
pub unsafe extern "C" fn comanip_init_f(
    ctl: *mut comanip_controller_f_t,
    size: usize,
    fleet: *const comanip_fleet_f_t,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `size` bytes.
    unsafe {
        init(
            ctl.cast::<State<f32>>(),
            size,
            size_of::<comanip_controller_f_t>(),
            fleet,
        )
    }
}

/// Runs one control period at time `t` (s, `double` in both flavours; see "Time
/// base" in the file comment) (float flavour).
///
/// `meas` holds exactly `n_meas = n_robots` measurements (fleet order); `cmd` has
/// room for `n_cmd >= n_robots` commands (the two arrays and the controller do not
/// overlap; the step reads and writes them in place). On `COMANIP_OK` the first
/// `n_robots` commands are written. On any error the first `min(n_cmd,
/// COMANIP_MAX_ROBOTS)` commands are set to zero velocities (a stopped fleet), the
/// status says why,
/// and the controller latches HALTED: every later step returns `COMANIP_HALTED`
/// with zero commands until `comanip_rearm`. Checks, in order: NULL `ctl`,
/// uninitialised storage, halted, NULL `meas`/`cmd`, lengths, non-finite `t`,
/// `t` earlier than the previous successful step (`COMANIP_TIME_BACKWARDS`;
/// equal is allowed), per measurement: non-finite timestamp, timestamp later
/// than `t`, `t - timestamp > max_measurement_age` (`COMANIP_STALE_MEASUREMENT`),
/// timestamp earlier than the robot's previous one (`COMANIP_OLDER_MEASUREMENT`;
/// equal is allowed), a move beyond the jump limits (`COMANIP_IMPLAUSIBLE_JUMP`,
/// off unless `comanip_set_jump_limits`; a non-finite pose or joint there is
/// `COMANIP_NON_FINITE`); then the control law's own errors, the first of them
/// a non-finite pose or joint (`COMANIP_NON_FINITE`). Trajectory `EXTERNAL` needs
/// `comanip_step_external` (else `COMANIP_REFERENCE`).
#[no_mangle]
pub unsafe extern "C" fn comanip_step_f(
    ctl: *mut comanip_controller_f_t,
    t: f64,
    meas: *const comanip_measurement_f_t,
    n_meas: usize,
    cmd: *mut comanip_command_f_t,
    n_cmd: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares the lengths.
    unsafe { step(ctl.cast::<State<f32>>(), t, meas, n_meas, None, cmd, n_cmd) }
}

/// As `comanip_step_f`, for trajectory `EXTERNAL` (float flavour): the desired
/// formation `zeta_d` and its time derivative `zeta_d_dot` (each `n_zeta = 3M`
/// values, see `comanip_n_zeta_f`) replace the planner for this step.
/// A reference given to a fleet with another trajectory kind is refused
/// (`COMANIP_REFERENCE`), with the same safe-stop semantics as every error.
#[no_mangle]
pub unsafe extern "C" fn comanip_step_external_f(
    ctl: *mut comanip_controller_f_t,
    t: f64,
    meas: *const comanip_measurement_f_t,
    n_meas: usize,
    zeta_d: *const f32,
    zeta_d_dot: *const f32,
    n_zeta: usize,
    cmd: *mut comanip_command_f_t,
    n_cmd: usize,
) -> comanip_status {
    let r = RefArgs {
        zeta_d,
        zeta_d_dot,
        n_zeta,
    };
    // SAFETY: see the module documentation; the caller declares the lengths.
    unsafe {
        step(
            ctl.cast::<State<f32>>(),
            t,
            meas,
            n_meas,
            Some(&r),
            cmd,
            n_cmd,
        )
    }
}

/// Sets the trajectory's start time `t_start` (s, on the step time's clock) (float
/// flavour): from now on the planner is evaluated at `t - t_start` (and holds its
/// start point, `t - t_start` taken as 0, before `t_start`). `comanip_init_f` sets 0.
/// Start a trajectory at the current time to keep `t - t_start` small (the float
/// flavour evaluates it as `float`; see "Time base" in the file comment).
/// `COMANIP_BAD_ARGUMENT` for a non-finite `t_start`, `COMANIP_NULL_POINTER` /
/// `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not halt.
#[no_mangle]
pub unsafe extern "C" fn comanip_set_trajectory_start_f(
    ctl: *mut comanip_controller_f_t,
    t_start: f64,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { set_trajectory_start(ctl.cast::<State<f32>>(), t_start) }
}

/// Sets the plausibility limits (float flavour): a step fails with
/// `COMANIP_IMPLAUSIBLE_JUMP` (and halts) when, since the previous successful step,
/// a robot's platform moved more than `max_position` (m, horizontal distance), or
/// its yaw (wrapped) or any joint more than `max_angle` (rad). `INFINITY` turns a
/// limit off (the default after init). The first step after init or rearm, and
/// the first one after the limits are turned on, is not checked: no earlier state
/// is kept while the check is off. `COMANIP_BAD_ARGUMENT` (limits unchanged)
/// unless both are > 0 (NaN refused); `COMANIP_NULL_POINTER` /
/// `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not
/// halt.
#[no_mangle]
pub unsafe extern "C" fn comanip_set_jump_limits_f(
    ctl: *mut comanip_controller_f_t,
    max_position: f32,
    max_angle: f32,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { set_jump_limits(ctl.cast::<State<f32>>(), max_position, max_angle) }
}

/// Clears a latched halt (float flavour): the next step runs normally. Also
/// forgets the last step time (a restarted clock is accepted) and the last
/// outputs. Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` /
/// `COMANIP_NOT_INITIALIZED`.
#[no_mangle]
pub unsafe extern "C" fn comanip_rearm_f(ctl: *mut comanip_controller_f_t) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { rearm(ctl.cast::<State<f32>>()) }
}

/// The error that latched the controller halted, or `COMANIP_OK` when it is
/// armed (float flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`
/// for bad storage.
#[no_mangle]
pub unsafe extern "C" fn comanip_halt_reason_f(
    ctl: *const comanip_controller_f_t,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { halt_reason(ctl.cast::<State<f32>>()) }
}

/// Length 3M of zeta for this fleet (M = number of end-effectors), or 0 for a
/// NULL or uninitialised controller (float flavour).
#[no_mangle]
pub unsafe extern "C" fn comanip_n_zeta_f(ctl: *const comanip_controller_f_t) -> usize {
    // SAFETY: see the module documentation.
    unsafe { n_zeta(ctl.cast::<State<f32>>()) }
}

/// Copies the measured formation zeta = f(h) of the last successful step into `out[0..3M]` (float flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_zeta_f(
    ctl: *const comanip_controller_f_t,
    out: *mut f32,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f32>>(), Field::Zeta, out, len) }
}

/// Copies the desired formation zeta_d of the last successful step into `out[0..3M]` (float flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_zeta_d_f(
    ctl: *const comanip_controller_f_t,
    out: *mut f32,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f32>>(), Field::ZetaD, out, len) }
}

/// Copies the formation error zeta_d - zeta (angles wrapped to (-pi, pi]) of the last successful step into `out[0..3M]` (float flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_error_f(
    ctl: *const comanip_controller_f_t,
    out: *mut f32,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f32>>(), Field::Error, out, len) }
}

/// Copies the measured end-effector positions h (x, y, z per end-effector, m) of the last successful step into `out[0..3M]` (float flavour).
/// `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
/// `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
/// (zeros written) if no step succeeded since init, rearm or the last error.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_ee_f(
    ctl: *const comanip_controller_f_t,
    out: *mut f32,
    len: usize,
) -> comanip_status {
    // SAFETY: see the module documentation; the caller declares `len`.
    unsafe { get_vec(ctl.cast::<State<f32>>(), Field::Ee, out, len) }
}

/// Writes the Lyapunov function V = 1/2 |zeta_d - zeta|^2 of the last successful
/// step to `*v` (float flavour); `COMANIP_NO_DATA` (and 0) if there is none.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_lyapunov_f(
    ctl: *const comanip_controller_f_t,
    v: *mut f32,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { get_scalars(ctl.cast::<State<f32>>(), v, ptr::null_mut()) }
}

/// Writes the `COMANIP_FLAG_*` conditions of the last successful step to
/// `*flags` (float flavour); `COMANIP_NO_DATA` (and 0) if there is none.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_flags_f(
    ctl: *const comanip_controller_f_t,
    flags: *mut u32,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { get_scalars(ctl.cast::<State<f32>>(), ptr::null_mut(), flags) }
}

/// Writes each robot's `COMANIP_FLAG_*` conditions of the last successful step to
/// `flags[0..n_robots]` (float flavour): which limits its command met. 0 and
/// `COMANIP_NO_DATA` if there is no successful step; `COMANIP_BUFFER_TOO_SMALL` (after
/// writing `n` entries) if `n` is below the fleet's robot count.
#[no_mangle]
pub unsafe extern "C" fn comanip_get_robot_flags_f(
    ctl: *const comanip_controller_f_t,
    flags: *mut u32,
    n: usize,
) -> comanip_status {
    // SAFETY: see the module documentation.
    unsafe { get_robot_flags(ctl.cast::<State<f32>>(), flags, n) }
}
