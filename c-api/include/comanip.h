/**
 * @file comanip.h
 * @brief C API of comanip: coordinated control of heterogeneous mobile manipulators.
 *
 * Two flavours with the same names: `double` (no suffix) and `float` (suffix `_f`,
 * types `*_f_t`). Nothing allocates: the controller lives in caller storage
 * (`comanip_controller_t`, `comanip_controller_f_t`).
 *
 * The configuration mirrors the fleet file: a C field path is the file's key path
 * (`fleet.control.max_speed` is `[control] max_speed`, `fleet.robots[i].arms[j].links`
 * is `[[robot.arm]] links`); each field's comment gives its unit, key and default.
 *
 * Example (compiled and run by `cargo xtask test capi`): two unicycles holding a bar.
 * @code
 * #include "comanip.h"
 *
 * int main(void)
 * {
 *     static comanip_controller_t ctl; // caller storage, no allocation
 *     comanip_fleet_t fleet;
 *     comanip_measurement_t meas[2];
 *     comanip_command_t cmd[2];
 *     int i, k;
 *     comanip_fleet_defaults(&fleet); // robust mode, default gains, hold at the origin
 *     fleet.n_robots = 2;
 *     for (i = 0; i < 2; ++i) {
 *         comanip_robot_t *r = &fleet.robots[i];
 *         r->platform = COMANIP_PLATFORM_UNICYCLE;
 *         r->n_arms = 1;
 *         r->height = 0.3;
 *         r->pose0[1] = i == 0 ? -0.6 : 0.6;
 *         r->pose0[2] = 1.5708;
 *         r->arms[0].mount[0] = 0.2;
 *         r->arms[0].links[0] = 0.1;
 *         r->arms[0].links[1] = 0.35;
 *         r->arms[0].links[2] = 0.3;
 *         r->arms[0].links[3] = 0.1;
 *         r->arms[0].q0[1] = 0.6;
 *         r->arms[0].q0[2] = -0.9;
 *         r->arms[0].q0[3] = 0.3;
 *         comanip_arm_defaults(&r->arms[0]); // q_nominal = q0, reach at q0
 *     }
 *     fleet.formation.shape[0][0] = 1.2; // bar length d, m
 *     fleet.formation.shape[0][1] = 1.5708; // its heading theta, rad
 *     fleet.trajectory.center[2] = 0.55; // carrying height, m
 *     if (comanip_init(&ctl, sizeof ctl, &fleet) != COMANIP_OK) return 1;
 *     for (k = 0; k < 100; ++k) { // 1 s at 100 Hz
 *         double t = 0.01 * k;
 *         for (i = 0; i < 2; ++i) { // measured (here: the initial) state, time-stamped
 *             meas[i].timestamp = t;
 *             meas[i].pose[0] = fleet.robots[i].pose0[0];
 *             meas[i].pose[1] = fleet.robots[i].pose0[1];
 *             meas[i].pose[2] = fleet.robots[i].pose0[2];
 *             meas[i].q[0][0] = 0.0;
 *             meas[i].q[0][1] = 0.6;
 *             meas[i].q[0][2] = -0.9;
 *             meas[i].q[0][3] = 0.3;
 *         }
 *         if (comanip_step(&ctl, t, meas, 2, cmd, 2) != COMANIP_OK) return 2; // cmd is zero
 *         // apply cmd[i].u, cmd[i].omega, cmd[i].dq[0][0..3] to robot i
 *     }
 *     return cmd[0].u == cmd[0].u ? 0 : 3; // finite commands
 * }
 * @endcode
 *
 * Safe stop: on any error a step writes zero velocities to the commands, returns
 * the reason and latches the controller HALTED; later steps return COMANIP_HALTED
 * (commands still zero) until comanip_rearm(). comanip_halt_reason() tells which
 * error latched it. A measurement older than `max_measurement_age` (the watchdog),
 * NaN/Inf values, out-of-range kinds, too many robots, time going backwards each
 * have their own status code; comanip_status_str() gives a message.
 *
 * Frames, signs and units (SI: m, s, rad; angles in rad, counter-clockwise positive seen
 * from above):
 * - World frame: x, y horizontal, z up. A platform pose is (x, y, psi): position of the
 *   platform's reference point, m, and yaw psi, the angle from the world x axis to the
 *   platform's forward axis.
 * - Platform frame: x forward (along psi), y to the left, z up. An arm's `mount` is
 *   (forward, left) in it, m.
 * - Commands (`comanip_command_t`): `u` forward speed along the platform's x axis, m/s
 *   (negative: reversing); `u_lat` lateral speed along its y axis, to the left, m/s
 *   (omnidirectional only, else 0); `omega` yaw rate d(psi)/dt, rad/s, counter-clockwise
 *   (to the left) positive; `delta` front-wheel steering angle, rad, positive steering to
 *   the left, with omega = u tan(delta) / wheelbase (car-like only, else 0); `dq` joint
 *   rates dq/dt, rad/s, with the joints' signs. The world velocity of the reference point
 *   is (u cos psi - u_lat sin psi, u sin psi + u_lat cos psi).
 * - Joints: q1 yaw of the arm about the vertical axis at its mount, relative to the
 *   platform's forward axis, counter-clockwise positive; q2, q3, q4 pitch of links 2..4,
 *   each relative to the previous link (q2 to the horizontal), positive raising the
 *   link's tip. Links: l1 vertical from the mount (on top of the platform `height`),
 *   l2..l4 in the arm's vertical plane. The end-effector is
 *   h = (mount + r (cos(psi+q1), sin(psi+q1)), height + l1 + l2 s2 + l3 s23 + l4 s234)
 *   with r = l2 c2 + l3 c23 + l4 c234 (s23 = sin(q2+q3), ...), world frame, m.
 * - Formation zeta (3M values): the formation point P = (x, y, z), m (weighted between
 *   the end-effectors, `weighting`), then per chained pair of end-effectors A -> B the
 *   shape (d, theta, phi) of B - A: d = |B - A|, m; theta = atan2(dy, dx), the pair's
 *   heading in the horizontal plane from the world x axis, counter-clockwise, in
 *   (-pi, pi]; phi = atan2(dz, hypot(dx, dy)), the elevation of B above A, in
 *   (-pi/2, pi/2). `formation.shape[k]` gives (d, theta, phi) of pair k; the `theta` mode
 *   says whether theta is held fixed or follows the path's tangent.
 *
 * Time base: the step time `t` and every measurement timestamp are `double` seconds in
 * both flavours, on one monotonic clock of any origin (e.g. a 64-bit microsecond counter
 * times 1e-6). The library forms every time difference in double: the watchdog age
 * `t - timestamp`, the order checks, the period since the last step and the trajectory
 * time `tau = t - t_start` (comanip_set_trajectory_start, default 0; `tau` is 0 before
 * t_start). At uptime t double resolves ulp(t) = 2^-52 t: 2 ns at 1e7 s (116 days), 7 ns
 * after a year, 0.2 us after 30 years. Only the differences are rounded to the flavour's
 * scalar: the period to float's 6e-8 relative, and `tau`, which a float controller
 * resolves to 2^-23 tau: 1.2 us at 10 s, 0.12 ms at 1000 s, 1.9 ms at 16384 s (4.6 h).
 * So uptime costs no precision; a float-flavour trajectory that runs for hours should be
 * restarted from time to time (a hold trajectory does not depend on `tau`). A float
 * controller started at t0 = 1e7 s with t_start = t0 gives the same commands as one
 * started at 0 (bit-identical for a period exact in binary, e.g. 1/128 s; within 6e-8
 * at 100 Hz; `c-api/tests/time_base.rs`).
 *
 * Storage and alignment: a controller lives in caller storage of `sizeof` its type
 * (comanip_controller_t / comanip_controller_f_t), at an address that is a multiple of
 * COMANIP_STORAGE_ALIGN (8); pass the size to comanip_init. Misaligned or short storage is
 * refused with a status, never written past its size.
 *
 * Thread and interrupt safety: the library has no global or static mutable state; all of
 * a controller's state is in its storage. Calls on different controllers are independent
 * and may run at the same time (threads, or interrupts of different priorities). Calls
 * on one controller must not overlap: use it from one thread or interrupt context, or
 * guard it (a mutex, or disabling the interrupt). The arrays a call is given
 * (measurements, commands, references) are read and written in place during the call:
 * nothing else may write them until it returns. No call blocks, allocates, or touches
 * hardware; an interrupt handler that steps a float controller uses the FPU, so the
 * interrupted code's FPU registers must be saved (Cortex-M4F lazy stacking, on by default,
 * does it). comanip_status_str returns static strings. Host builds catch Rust panics at
 * the boundary (COMANIP_PANIC); MCU builds (no_std) trap on a panic (udf, HardFault).
 *
 * Decentralized deployment (one controller per robot MCU, fed by a formation
 * coordinator over a network): comanip_robot_init() with that robot's
 * comanip_robot_setup_t only, comanip_robot_step() with the robot's measurement and the
 * newest reference message (COMANIP_REFERENCE_LEN bytes, little-endian, CRC-32; NULL/0
 * for none), comanip_robot_report() for the end-effector report message
 * (COMANIP_REPORT_LEN bytes). A refused message returns its status (40..48) but is no
 * error of the step: the command is written, nothing latches. Past
 * `control.reference_timeout` without a fresh reference the robot is brought to rest
 * (COMANIP_FLAG_REFERENCE_STALE). Units: s, m, rad; positions in the world frame. A
 * robot controller follows the same storage, alignment and thread rules as above.
 */


#ifndef COMANIP_H
#define COMANIP_H

/* Generated by cbindgen from c-api/src; do not edit (cargo xtask capi-header). */

#include <stddef.h>
#include <stdint.h>

/**
 * Maximum number of robots in one fleet.
 */
#define COMANIP_MAX_ROBOTS 16

/**
 * Maximum number of arms on one robot.
 */
#define COMANIP_MAX_ARMS 2

/**
 * Joints per arm (4-DOF anthropomorphic arm: q1 yaw, q2..q4 pitch).
 */
#define COMANIP_JOINTS 4

/**
 * Maximum number of end-effectors M in one fleet.
 */
#define COMANIP_MAX_EE 16

/**
 * Maximum length 3M of the formation vector zeta.
 */
#define COMANIP_MAX_ZETA 48

/**
 * Maximum number of formation shape triples (M - 1).
 */
#define COMANIP_MAX_SHAPES 15

/**
 * Size in 8-byte words of the storage of a `double` controller.
 */
#define COMANIP_CONTROLLER_WORDS 2752

/**
 * Size in 8-byte words of the storage of a `float` controller.
 */
#define COMANIP_CONTROLLER_F_WORDS 1440

/**
 * Number of status codes: every `comanip_status` is in `0..COMANIP_N_STATUS`.
 */
#define COMANIP_N_STATUS 51

/**
 * Required alignment, bytes, of controller storage (`comanip_controller_t`,
 * `comanip_controller_f_t`): the address must be a multiple of it. A `static`
 * or automatic variable of those types, and `malloc`, satisfy it.
 */
#define COMANIP_STORAGE_ALIGN 8

/**
 * Stack bound, bytes, of `comanip_init` on Cortex-M4F. Init builds and checks
 * the fleet's configuration (the full 16-robot capacity: about 11 KB in double,
 * 5.5 KB in float) on the stack before the controller is constructed in the
 * storage, so it needs more stack than a step. Once, at start-up.
 */
#define COMANIP_STACK_INIT 16384

/**
 * As [`COMANIP_STACK_INIT`], for `comanip_init_f`.
 */
#define COMANIP_STACK_INIT_F 14336

/**
 * Stack bound, bytes, of `comanip_step` and `comanip_step_external` on
 * Cortex-M4F, over a battery that reaches damping, clamps, limits and every input
 * error.
 */
#define COMANIP_STACK_STEP 12288

/**
 * As [`COMANIP_STACK_STEP`], for `comanip_step_f` and `comanip_step_external_f`.
 */
#define COMANIP_STACK_STEP_F 6144

/**
 * Stack bound, bytes, of `comanip_robot_init` on Cortex-M4F: like the fleet's init
 * it checks the robot's setup as a fleet-sized configuration on the stack (the
 * storage itself holds only that robot's). Once, at start-up.
 */
#define COMANIP_STACK_ROBOT_INIT 20480

/**
 * As [`COMANIP_STACK_ROBOT_INIT`], for `comanip_robot_init_f`.
 */
#define COMANIP_STACK_ROBOT_INIT_F 12288

/**
 * Stack bound, bytes, of `comanip_robot_step` on Cortex-M4F, a reference message
 * included.
 */
#define COMANIP_STACK_ROBOT_STEP 7168

/**
 * As [`COMANIP_STACK_ROBOT_STEP`], for `comanip_robot_step_f`.
 */
#define COMANIP_STACK_ROBOT_STEP_F 3072

/**
 * Stack bound, bytes, of every other double-flavour or flavour-free entry point
 * on Cortex-M4F (defaults, setup, getters, re-arm, report, setters).
 */
#define COMANIP_STACK_SMALL 6144

/**
 * As [`COMANIP_STACK_SMALL`], for the float flavour's.
 */
#define COMANIP_STACK_SMALL_F 3072

/**
 * Status flag (`comanip_get_flags`): variable damping engaged for some robot (robust mode).
 */
#define COMANIP_FLAG_DAMPED 1

/**
 * Status flag: a car-like robot's yaw rate or steering angle was clamped.
 */
#define COMANIP_FLAG_STEER_CLAMPED 2

/**
 * Status flag: some robot's command was scaled down to its velocity limits (robust mode).
 */
#define COMANIP_FLAG_LIMITED 4

/**
 * Status flag: the measured formation is near a rank loss of the inverse formation Jacobian.
 */
#define COMANIP_FLAG_NEAR_SINGULAR 8

/**
 * Status flag: some joint was held at its range bound (or braking bound) and the other
 * inputs re-solved (robust mode).
 */
#define COMANIP_FLAG_JOINT_LIMITED 16

/**
 * Status flag: some command's change over the period was limited by an acceleration,
 * yaw-acceleration, joint-acceleration or steering-rate limit (robust mode).
 */
#define COMANIP_FLAG_ACCEL_LIMITED 32

/**
 * Length of a reference message (coordinator → robot), bytes.
 */
#define COMANIP_REFERENCE_LEN 120

/**
 * Length of an end-effector report message (robot → coordinator), bytes.
 */
#define COMANIP_REPORT_LEN 72

/**
 * Status flag (`comanip_robot_get_flags`): the robot controller has no reference
 * younger than `control.reference_timeout` (none yet, or the coordinator went
 * silent) and is bringing its robot to rest.
 */
#define COMANIP_FLAG_REFERENCE_STALE 64

/**
 * Size in 8-byte words of the storage of a `double` robot controller.
 */
#define COMANIP_ROBOT_CONTROLLER_WORDS 288

/**
 * Size in 8-byte words of the storage of a `float` robot controller.
 */
#define COMANIP_ROBOT_CONTROLLER_F_WORDS 152

/**
 * Result of every API call. `COMANIP_OK` is 0; every other value is an error.
 * A step that returns an error has written zero velocities to every command and
 * latched the controller HALTED (see `comanip_step`). Exception: the message
 * statuses `COMANIP_BAD_MESSAGE_LENGTH` ..= `COMANIP_STALE_REFERENCE` of
 * `comanip_robot_step` say that a reference message was refused while the step
 * itself ran (command written, nothing latched).
 */
enum comanip_status
#if defined(__cplusplus) || __STDC_VERSION__ >= 202311L
  : int32_t
#endif // defined(__cplusplus) || __STDC_VERSION__ >= 202311L
 {
    /**
     * Success.
     */
    COMANIP_OK = 0,
    /**
     * The controller is latched halted by an earlier error; call `comanip_rearm`.
     */
    COMANIP_HALTED = 1,
    /**
     * A required pointer argument is NULL.
     */
    COMANIP_NULL_POINTER = 2,
    /**
     * The controller storage was not initialised by a successful `comanip_init`.
     */
    COMANIP_NOT_INITIALIZED = 3,
    /**
     * A NaN or infinite time, measurement or reference (or a non-finite command).
     */
    COMANIP_NON_FINITE = 4,
    /**
     * Watchdog: a measurement is older than `max_measurement_age`.
     */
    COMANIP_STALE_MEASUREMENT = 5,
    /**
     * A measurement timestamp is later than the step time.
     */
    COMANIP_TIMESTAMP_AHEAD = 6,
    /**
     * The step time is earlier than the previous step's.
     */
    COMANIP_TIME_BACKWARDS = 7,
    /**
     * An array length argument does not match the fleet (measurements, commands, zeta).
     */
    COMANIP_BAD_LENGTH = 8,
    /**
     * A getter's buffer is shorter than the data.
     */
    COMANIP_BUFFER_TOO_SMALL = 9,
    /**
     * A getter was called before a successful step (or after an error).
     */
    COMANIP_NO_DATA = 10,
    /**
     * Trajectory `EXTERNAL` stepped without a reference, or a reference given for another kind.
     */
    COMANIP_REFERENCE = 11,
    /**
     * The formation is undefined: two chained end-effectors are stacked vertically.
     */
    COMANIP_FORMATION_UNDEFINED = 12,
    /**
     * A robot has no finite command: its Jacobian is singular in paper mode (the
     * undamped law is undefined), or its solve or command overflows.
     */
    COMANIP_SINGULAR = 13,
    /**
     * Configuration: a platform, trajectory, weighting, theta or mode kind is out of range.
     */
    COMANIP_BAD_KIND = 14,
    /**
     * Configuration: `n_robots` is 0.
     */
    COMANIP_NO_ROBOTS = 15,
    /**
     * Configuration: `n_robots` exceeds `COMANIP_MAX_ROBOTS`.
     */
    COMANIP_TOO_MANY_ROBOTS = 16,
    /**
     * Configuration: a robot has 0 or more than `COMANIP_MAX_ARMS` arms.
     */
    COMANIP_BAD_ARM_COUNT = 17,
    /**
     * Configuration: fewer than 2 end-effectors in the fleet.
     */
    COMANIP_TOO_FEW_EE = 18,
    /**
     * Configuration: more than `COMANIP_MAX_EE` end-effectors.
     */
    COMANIP_TOO_MANY_EE = 19,
    /**
     * Configuration: a NaN or infinite robot or arm value.
     */
    COMANIP_CONFIG_NON_FINITE = 20,
    /**
     * Configuration: negative platform height.
     */
    COMANIP_BAD_HEIGHT = 21,
    /**
     * Configuration: a negative or non-finite link length, or l2 + l3 + l4 = 0.
     */
    COMANIP_BAD_LINKS = 22,
    /**
     * Configuration: negative nominal reach.
     */
    COMANIP_BAD_REACH = 23,
    /**
     * Configuration: car-like wheelbase not > 0.
     */
    COMANIP_BAD_WHEELBASE = 24,
    /**
     * Configuration: car-like steering limit not in (0, pi/2).
     */
    COMANIP_BAD_MAX_STEER = 25,
    /**
     * Configuration: a shape triple has d <= 0, |phi| >= pi/2 or a non-finite value.
     */
    COMANIP_BAD_SHAPE = 26,
    /**
     * Configuration: a negative or non-finite gain.
     */
    COMANIP_BAD_GAIN = 27,
    /**
     * Configuration: non-finite trajectory value, negative radius or period not > 0.
     */
    COMANIP_BAD_TRAJECTORY = 28,
    /**
     * Configuration: a robust-mode parameter out of range.
     */
    COMANIP_BAD_ROBUST = 29,
    /**
     * Configuration: `max_measurement_age` is NaN or not > 0.
     */
    COMANIP_BAD_WATCHDOG = 30,
    /**
     * Internal error: a panic was caught at the API boundary (host builds only).
     */
    COMANIP_PANIC = 31,
    /**
     * Configuration: a `simulation` value (control period, duration), or a time
     * step, that is not finite and > 0.
     */
    COMANIP_BAD_SIMULATION = 32,
    /**
     * Configuration: a limit out of range (negative speed or acceleration limit,
     * `q_min > q_max`, a NaN bound) or an initial joint outside its range.
     */
    COMANIP_BAD_LIMITS = 33,
    /**
     * `comanip_init`: the storage size passed is smaller than the flavour's
     * `sizeof(comanip_controller_t)` / `sizeof(comanip_controller_f_t)`; nothing
     * past the given size was written.
     */
    COMANIP_BAD_STORAGE_SIZE = 34,
    /**
     * The controller storage address is not a multiple of `COMANIP_STORAGE_ALIGN`.
     */
    COMANIP_BAD_ALIGNMENT = 35,
    /**
     * A measurement's timestamp is earlier than the same robot's measurement of the
     * previous successful step (measurements out of order).
     */
    COMANIP_OLDER_MEASUREMENT = 36,
    /**
     * Plausibility check (`comanip_set_jump_limits`): a robot's position, yaw or a
     * joint moved more than its limit since the previous successful step.
     */
    COMANIP_IMPLAUSIBLE_JUMP = 37,
    /**
     * A setter's argument is out of range (a NaN or non-positive jump limit, a
     * non-finite trajectory start time).
     */
    COMANIP_BAD_ARGUMENT = 38,
    /**
     * Configuration: a robot's shape (its platform's inputs and its arm count) is
     * not one this library was built with (its `shape-*` cargo features).
     */
    COMANIP_SHAPE_NOT_BUILT = 39,
    /**
     * Message: a reference message is not `COMANIP_REFERENCE_LEN` bytes long.
     */
    COMANIP_BAD_MESSAGE_LENGTH = 40,
    /**
     * Message: does not start with the magic bytes "CM" (not a comanip message).
     */
    COMANIP_BAD_MAGIC = 41,
    /**
     * Message: another layout version than this library's.
     */
    COMANIP_BAD_VERSION = 42,
    /**
     * Message: not a reference (e.g. a report, or an unknown kind byte).
     */
    COMANIP_BAD_MESSAGE_KIND = 43,
    /**
     * Message: the CRC-32 does not match (corrupted in transit).
     */
    COMANIP_BAD_CHECKSUM = 44,
    /**
     * Message: arm count not 1 or 2, non-zero reserved bytes, or non-zero entries of
     * an absent end-effector.
     */
    COMANIP_BAD_MESSAGE_LAYOUT = 45,
    /**
     * Message: a NaN or infinite number (or one the `float` flavour cannot hold).
     */
    COMANIP_MESSAGE_NON_FINITE = 46,
    /**
     * Message: a reference for another robot index or arm count than this robot's.
     */
    COMANIP_WRONG_ROBOT = 47,
    /**
     * Message: a reference not newer than the current one (sequence number not
     * above it, or an earlier time): out of order or replayed; the current one is kept.
     */
    COMANIP_STALE_REFERENCE = 48,
    /**
     * Configuration: a robot index that is not in the fleet (or not below
     * `COMANIP_MAX_ROBOTS`).
     */
    COMANIP_NO_SUCH_ROBOT = 49,
    /**
     * Robot controller storage smaller than `comanip_robot_controller*_t` or misaligned.
     */
    COMANIP_BAD_STORAGE = 50,
};
#ifndef __cplusplus
#if __STDC_VERSION__ >= 202311L
typedef enum comanip_status comanip_status;
#else
typedef int32_t comanip_status;
#endif // __STDC_VERSION__ >= 202311L
#endif // __cplusplus

/**
 * Platform kind (`platform` values).
 */
enum comanip_platform
#if defined(__cplusplus) || __STDC_VERSION__ >= 202311L
  : uint32_t
#endif // defined(__cplusplus) || __STDC_VERSION__ >= 202311L
 {
    /**
     * `unicycle`: Differential drive: inputs `u` (m/s), `ω` (rad/s).
     */
    COMANIP_PLATFORM_UNICYCLE = 0,
    /**
     * `car-like`: Ackermann steering (rear-axle reference): inputs `u` (m/s), `δ` (rad).
     */
    COMANIP_PLATFORM_CAR_LIKE = 1,
    /**
     * `omnidirectional`: Holonomic: inputs `u`, `u_lat` (m/s), `ω` (rad/s).
     */
    COMANIP_PLATFORM_OMNIDIRECTIONAL = 2,
};
#ifndef __cplusplus
#if __STDC_VERSION__ >= 202311L
typedef enum comanip_platform comanip_platform;
#else
typedef uint32_t comanip_platform;
#endif // __STDC_VERSION__ >= 202311L
#endif // __cplusplus

/**
 * Trajectory kind of the point of interest (`kind` values).
 */
enum comanip_trajectory_kind
#if defined(__cplusplus) || __STDC_VERSION__ >= 202311L
  : uint32_t
#endif // defined(__cplusplus) || __STDC_VERSION__ >= 202311L
 {
    /**
     * `hold`: `P_d = center`.
     */
    COMANIP_TRAJECTORY_HOLD = 0,
    /**
     * `line`: `P_d = center + velocity·t`.
     */
    COMANIP_TRAJECTORY_LINE = 1,
    /**
     * `circle`: `P_d = center + R [cos wt, sin wt, 0]`, `w = 2π/period`.
     */
    COMANIP_TRAJECTORY_CIRCLE = 2,
    /**
     * `figure-eight`: Gerono lemniscate `P_d = center + [R sin wt, R sin wt cos wt, 0]`.
     */
    COMANIP_TRAJECTORY_FIGURE_EIGHT = 3,
    /**
     * `external`: ζ_d and ζ̇_d are supplied by the caller at every step.
     */
    COMANIP_TRAJECTORY_EXTERNAL = 4,
};
#ifndef __cplusplus
#if __STDC_VERSION__ >= 202311L
typedef enum comanip_trajectory_kind comanip_trajectory_kind;
#else
typedef uint32_t comanip_trajectory_kind;
#endif // __STDC_VERSION__ >= 202311L
#endif // __cplusplus

/**
 * Weighting of the formation chain: midpoint (alpha = 1/2) or centroid (alpha_k = 1/(k+1)) (`weighting` values).
 */
enum comanip_weighting
#if defined(__cplusplus) || __STDC_VERSION__ >= 202311L
  : uint32_t
#endif // defined(__cplusplus) || __STDC_VERSION__ >= 202311L
 {
    /**
     * `midpoint`: α_k = ½ (the paper's midpoint).
     */
    COMANIP_WEIGHTING_MIDPOINT = 0,
    /**
     * `centroid`: α_k = 1/(k+1): the point of interest is the centroid of all end-effectors.
     */
    COMANIP_WEIGHTING_CENTROID = 1,
};
#ifndef __cplusplus
#if __STDC_VERSION__ >= 202311L
typedef enum comanip_weighting comanip_weighting;
#else
typedef uint32_t comanip_weighting;
#endif // __STDC_VERSION__ >= 202311L
#endif // __cplusplus

/**
 * Desired theta_k: fixed (the shape's theta_k) or tangent (path heading + shape theta_k) (`theta` values).
 */
enum comanip_theta_mode
#if defined(__cplusplus) || __STDC_VERSION__ >= 202311L
  : uint32_t
#endif // defined(__cplusplus) || __STDC_VERSION__ >= 202311L
 {
    /**
     * `fixed`: θ_k = shape θ_k.
     */
    COMANIP_THETA_FIXED = 0,
    /**
     * `tangent`: θ_k = path heading χ + shape θ_k.
     */
    COMANIP_THETA_TANGENT = 1,
};
#ifndef __cplusplus
#if __STDC_VERSION__ >= 202311L
typedef enum comanip_theta_mode comanip_theta_mode;
#else
typedef uint32_t comanip_theta_mode;
#endif // __STDC_VERSION__ >= 202311L
#endif // __cplusplus

/**
 * Control mode: paper (the law as published) or robust (`mode` values).
 */
enum comanip_mode
#if defined(__cplusplus) || __STDC_VERSION__ >= 202311L
  : uint32_t
#endif // defined(__cplusplus) || __STDC_VERSION__ >= 202311L
 {
    /**
     * `paper`: The law as the paper writes it: W = I, λ = 0, ν = 0, steering clamped after the solve.
     */
    COMANIP_MODE_PAPER = 0,
    /**
     * `robust`: Weights, variable damping, null-space terms, car-like clamp-and-resolve, limits.
     */
    COMANIP_MODE_ROBUST = 1,
};
#ifndef __cplusplus
#if __STDC_VERSION__ >= 202311L
typedef enum comanip_mode comanip_mode;
#else
typedef uint32_t comanip_mode;
#endif // __STDC_VERSION__ >= 202311L
#endif // __cplusplus

/**
 * One 4-DOF arm (`[[robot.arm]]`): q1 yaw, q2..q4 pitch.
 */
typedef struct {
    /**
     * Mount point (mx, my) of the arm in the platform frame (x forward, y left), m. Fleet key `robot.arm.mount`; default 0.
     */
    double mount[2];
    /**
     * Link lengths l1 (vertical) .. l4, m. Fleet key `robot.arm.links`; default required.
     */
    double links[4];
    /**
     * Initial joints q1 (yaw) .. q4 of the plant, rad. Fleet key `robot.arm.q`; default 0.
     */
    double q0[4];
    /**
     * Robust mode: nominal posture of the joint-centring term, rad. Fleet key `robot.arm.q_nominal`; default = q.
     */
    double q_nominal[4];
    /**
     * Robust mode: lower bound of each joint q1..q4, rad (-inf: none). Fleet key `robot.arm.q_min`; default -inf.
     */
    double q_min[4];
    /**
     * Robust mode: upper bound of each joint q1..q4, rad (inf: none). Fleet key `robot.arm.q_max`; default inf.
     */
    double q_max[4];
    /**
     * Robust mode: rate limit |dq| of each joint, rad/s (inf: the control section's max_joint_rate applies). Fleet key `robot.arm.dq_max`; default inf.
     */
    double dq_max[4];
    /**
     * Robust mode: acceleration limit |d dq/dt| of each joint, rad/s^2 (inf: none). Fleet key `robot.arm.ddq_max`; default inf.
     */
    double ddq_max[4];
    /**
     * Robust mode: nominal horizontal reach from the mount point of the base-follows-end-effector term, m. Fleet key `robot.arm.reach`; default the reach at q_nominal.
     */
    double reach;
} comanip_arm_f64;

/**
 * One mobile manipulator (`[[robot]]`).
 */
typedef struct {
    /**
     * Number of arms, 1 or 2.
     */
    uint32_t n_arms;
    /**
     * Platform kind. A `comanip_platform` value. Fleet key `robot.platform`; default required.
     */
    uint32_t platform;
    /**
     * Height h_alt of the arm bases above the ground, m. Fleet key `robot.height`; default 0.
     */
    double height;
    /**
     * Initial platform pose (x m, y m, psi rad) of the plant. Fleet key `robot.pose`; default 0.
     */
    double pose0[3];
    /**
     * Car-like wheelbase L (rear axle to front axle), m. Fleet key `robot.wheelbase`; default required.
     */
    double wheelbase;
    /**
     * Car-like steering limit delta_max, rad, in (0, pi/2). Fleet key `robot.max_steer`; default required.
     */
    double max_steer;
    /**
     * Robust mode: speed limit |u|, |u_lat| of this robot, m/s (inf: the control section's max_speed applies). Fleet key `robot.max_speed`; default inf.
     */
    double max_speed;
    /**
     * Robust mode: yaw-rate limit |omega| of this robot, rad/s (inf: the control section's max_yaw_rate applies). Fleet key `robot.max_yaw_rate`; default inf.
     */
    double max_yaw_rate;
    /**
     * Robust mode: acceleration limit |du/dt|, |du_lat/dt| of the platform, m/s^2 (inf: none). Fleet key `robot.max_accel`; default inf.
     */
    double max_accel;
    /**
     * Robust mode: yaw acceleration limit |d omega/dt| of the platform, rad/s^2 (inf: none). Fleet key `robot.max_yaw_accel`; default inf.
     */
    double max_yaw_accel;
    /**
     * Robust mode: steering-rate limit |d delta/dt| of a car-like platform, rad/s (inf: none). Fleet key `robot.max_steer_rate`; default inf.
     */
    double max_steer_rate;
    /**
     * Arms; entries past `n_arms` are ignored.
     */
    comanip_arm_f64 arms[COMANIP_MAX_ARMS];
} comanip_robot_f64;

/**
 * Desired trajectory of the point of interest (`[trajectory]`).
 */
typedef struct {
    /**
     * Trajectory kind of the point of interest. A `comanip_trajectory_kind` value. Fleet key `trajectory.kind`; default hold.
     */
    uint32_t kind;
    /**
     * Center (hold, circle, figure-eight) or start point (line) of the point of interest, m; its z is the carrying height. Fleet key `trajectory.center`; default 0.
     */
    double center[3];
    /**
     * Velocity of the point of interest on a line, m/s. Fleet key `trajectory.velocity`; default 0.
     */
    double velocity[3];
    /**
     * Radius R of the circle or figure-eight, m. Fleet key `trajectory.radius`; default 1.
     */
    double radius;
    /**
     * Time per lap of the circle or figure-eight, s. Fleet key `trajectory.period`; default 60.
     */
    double period;
} comanip_trajectory_f64;

/**
 * Desired formation shape and chain weighting (`[formation]`).
 */
typedef struct {
    /**
     * Weighting of the formation chain: midpoint (alpha = 1/2) or centroid (alpha_k = 1/(k+1)). A `comanip_weighting` value. Fleet key `formation.weighting`; default midpoint.
     */
    uint32_t weighting;
    /**
     * Desired theta_k: fixed (the shape's theta_k) or tangent (path heading + shape theta_k). A `comanip_theta_mode` value. Fleet key `formation.theta`; default tangent.
     */
    uint32_t theta;
    /**
     * Desired shape (d_k m, theta_k or theta offset rad, phi_k rad) for k = 1..M-1. Fleet key `formation.shape`; default required.
     */
    double shape[COMANIP_MAX_SHAPES][3];
} comanip_formation_f64;

/**
 * Gains of the formation law (k1, k2 per zeta component) and the kinematic law (k3, k4 per axis x, y, z); all >= 0 (`[gains]`).
 */
typedef struct {
    /**
     * K1 of the formation law: cap of the corrective formation velocity, per zeta component. Fleet key `gains.k1`; default 0.5.
     */
    double k1[COMANIP_MAX_ZETA];
    /**
     * K2 of the formation law: slope of the formation correction, per zeta component. Fleet key `gains.k2`; default 1.
     */
    double k2[COMANIP_MAX_ZETA];
    /**
     * k3 of the kinematic law: cap of the end-effector position correction, per axis x, y, z. Fleet key `gains.k3`; default 0.5.
     */
    double k3[3];
    /**
     * k4 of the kinematic law: slope of the end-effector position correction, per axis x, y, z. Fleet key `gains.k4`; default 1.
     */
    double k4[3];
} comanip_gains_f64;

/**
 * Control mode, robust-mode parameters and the watchdog (`[control]`).
 */
typedef struct {
    /**
     * Control mode: paper (the law as published) or robust. A `comanip_mode` value. Fleet key `control.mode`; default robust.
     */
    uint32_t mode;
    /**
     * Robust mode: weight of each platform input in W. Fleet key `control.platform_weight`; default 5.
     */
    double platform_weight;
    /**
     * Robust mode: weight of each joint in W. Fleet key `control.joint_weight`; default 1.
     */
    double joint_weight;
    /**
     * Robust mode: epsilon, damping starts when sigma_min(J W^-1/2) < epsilon. Fleet key `control.damping_threshold`; default 0.05.
     */
    double damping_threshold;
    /**
     * Robust mode: lambda_max, the damping at sigma_min = 0. Fleet key `control.damping_max`; default 0.05.
     */
    double damping_max;
    /**
     * Robust mode: gain of the joint-centring term nu_q = k (q_nominal - q), 1/s. Fleet key `control.posture_gain`; default 1.
     */
    double posture_gain;
    /**
     * Robust mode: gain of the base-follows-end-effector heading term nu_omega = k a, 1/s. Fleet key `control.base_heading_gain`; default 2.
     */
    double base_heading_gain;
    /**
     * Robust mode: gain of the base-follows-end-effector reach term, 1/s. Fleet key `control.base_reach_gain`; default 1.
     */
    double base_reach_gain;
    /**
     * Robust mode: gain of the dual-arm term that keeps the end-effector pair parallel to the mount pair, 1/s. Fleet key `control.dual_arm_gain`; default = base_heading_gain.
     */
    double dual_arm_gain;
    /**
     * Robust mode: gain of the null-space term that moves a joint back from within limit_margin of a range bound, 1/s. Fleet key `control.limit_gain`; default 2.
     */
    double limit_gain;
    /**
     * Robust mode: distance from a joint's range bound within which the null-space term moves it back, rad. Fleet key `control.limit_margin`; default 0.1.
     */
    double limit_margin;
    /**
     * Robust mode: platform speed limit |u|, |u_lat|, m/s. Fleet key `control.max_speed`; default 1.5.
     */
    double max_speed;
    /**
     * Robust mode: platform yaw-rate limit |omega|, rad/s. Fleet key `control.max_yaw_rate`; default 3.
     */
    double max_yaw_rate;
    /**
     * Robust mode: joint-rate limit |dq|, rad/s. Fleet key `control.max_joint_rate`; default 3.
     */
    double max_joint_rate;
    /**
     * Decentralized: a robot controller whose newest formation reference is older than this brings its robot to a stop until a fresh one arrives, s (inf: never). Fleet key `control.reference_timeout`; default 0.25.
     */
    double reference_timeout;
    /**
     * C API watchdog: a measurement older than this (step time minus its timestamp) halts the controller, s (inf: off). Fleet key `control.max_measurement_age`; default 0.1.
     */
    double max_measurement_age;
} comanip_control_f64;

/**
 * Control period and duration of a simulated loop (`[simulation]`).
 */
typedef struct {
    /**
     * Control period Delta t of the closed loop (the FMUs' default step), s. Fleet key `simulation.step`; default 0.01.
     */
    double step;
    /**
     * Simulated duration of the closed loop (the FMUs' default stop time), s. Fleet key `simulation.duration`; default 3 laps, at least 60 s.
     */
    double duration;
} comanip_simulation_f64;

/**
 * The whole fleet configuration: start from `comanip_fleet_defaults`, then fill
 * the robots and the scenario. Field paths are the fleet file's key paths.
 */
typedef struct {
    /**
     * Number of robots, 1..`COMANIP_MAX_ROBOTS`.
     */
    uint32_t n_robots;
    /**
     * Robots; entries past `n_robots` are ignored.
     */
    comanip_robot_f64 robots[COMANIP_MAX_ROBOTS];
    /**
     * Desired trajectory of the point of interest (`[trajectory]`).
     */
    comanip_trajectory_f64 trajectory;
    /**
     * Desired formation shape and chain weighting (`[formation]`).
     */
    comanip_formation_f64 formation;
    /**
     * Gains of the formation law (k1, k2 per zeta component) and the kinematic law (k3, k4 per axis x, y, z); all >= 0 (`[gains]`).
     */
    comanip_gains_f64 gains;
    /**
     * Control mode, robust-mode parameters and the watchdog (`[control]`).
     */
    comanip_control_f64 control;
    /**
     * Control period and duration of a simulated loop (`[simulation]`).
     */
    comanip_simulation_f64 simulation;
} comanip_fleet_f64;

/**
 * `double` fleet.
 */
typedef comanip_fleet_f64 comanip_fleet_t;

/**
 * `double` arm.
 */
typedef comanip_arm_f64 comanip_arm_t;

/**
 * Caller-provided storage of a `double` controller (no allocation anywhere).
 * Contents are private; initialise with `comanip_init` before any other use.
 * It may be copied with memcpy (the state holds no pointers).
 */
typedef struct {
    /**
     * Private.
     */
    uint64_t opaque[COMANIP_CONTROLLER_WORDS];
} comanip_controller_t;

/**
 * The measured state of one robot with the time it was taken.
 */
typedef struct {
    /**
     * Time the measurement was taken, s, on the step time's clock; `double` in both
     * flavours (see "Time base" in the file comment).
     */
    double timestamp;
    /**
     * Platform pose (x, y, psi) in the world frame: m, m, and the yaw from the world
     * x axis to the platform's forward axis, rad, counter-clockwise positive.
     */
    double pose[3];
    /**
     * Joints q1..q4 of each arm, rad: q1 arm yaw relative to the platform's forward
     * axis, counter-clockwise positive; q2..q4 link pitches, positive raising the
     * tip (rows past the robot's arm count ignored).
     */
    double q[COMANIP_MAX_ARMS][COMANIP_JOINTS];
} comanip_measurement_f64;

/**
 * `double` measurement.
 */
typedef comanip_measurement_f64 comanip_measurement_t;

/**
 * Velocity command of one robot. All zero means stopped.
 */
typedef struct {
    /**
     * Forward speed u along the platform's forward (x) axis, m/s; negative reverses.
     */
    double u;
    /**
     * Lateral speed along the platform's y axis, positive to the left, m/s
     * (omnidirectional only, else 0).
     */
    double u_lat;
    /**
     * Yaw rate d(psi)/dt, rad/s, counter-clockwise (to the left) positive
     * (car-like: the rate u tan(delta) / wheelbase that `delta` realises).
     */
    double omega;
    /**
     * Steering angle, rad, positive steering to the left (car-like only, else 0).
     */
    double delta;
    /**
     * Joint rates dq/dt of each arm, rad/s, with the joints' signs.
     */
    double dq[COMANIP_MAX_ARMS][COMANIP_JOINTS];
} comanip_command_f64;

/**
 * `double` command.
 */
typedef comanip_command_f64 comanip_command_t;

/**
 * One 4-DOF arm (`[[robot.arm]]`): q1 yaw, q2..q4 pitch.
 */
typedef struct {
    /**
     * Mount point (mx, my) of the arm in the platform frame (x forward, y left), m. Fleet key `robot.arm.mount`; default 0.
     */
    float mount[2];
    /**
     * Link lengths l1 (vertical) .. l4, m. Fleet key `robot.arm.links`; default required.
     */
    float links[4];
    /**
     * Initial joints q1 (yaw) .. q4 of the plant, rad. Fleet key `robot.arm.q`; default 0.
     */
    float q0[4];
    /**
     * Robust mode: nominal posture of the joint-centring term, rad. Fleet key `robot.arm.q_nominal`; default = q.
     */
    float q_nominal[4];
    /**
     * Robust mode: lower bound of each joint q1..q4, rad (-inf: none). Fleet key `robot.arm.q_min`; default -inf.
     */
    float q_min[4];
    /**
     * Robust mode: upper bound of each joint q1..q4, rad (inf: none). Fleet key `robot.arm.q_max`; default inf.
     */
    float q_max[4];
    /**
     * Robust mode: rate limit |dq| of each joint, rad/s (inf: the control section's max_joint_rate applies). Fleet key `robot.arm.dq_max`; default inf.
     */
    float dq_max[4];
    /**
     * Robust mode: acceleration limit |d dq/dt| of each joint, rad/s^2 (inf: none). Fleet key `robot.arm.ddq_max`; default inf.
     */
    float ddq_max[4];
    /**
     * Robust mode: nominal horizontal reach from the mount point of the base-follows-end-effector term, m. Fleet key `robot.arm.reach`; default the reach at q_nominal.
     */
    float reach;
} comanip_arm_f32;

/**
 * One mobile manipulator (`[[robot]]`).
 */
typedef struct {
    /**
     * Number of arms, 1 or 2.
     */
    uint32_t n_arms;
    /**
     * Platform kind. A `comanip_platform` value. Fleet key `robot.platform`; default required.
     */
    uint32_t platform;
    /**
     * Height h_alt of the arm bases above the ground, m. Fleet key `robot.height`; default 0.
     */
    float height;
    /**
     * Initial platform pose (x m, y m, psi rad) of the plant. Fleet key `robot.pose`; default 0.
     */
    float pose0[3];
    /**
     * Car-like wheelbase L (rear axle to front axle), m. Fleet key `robot.wheelbase`; default required.
     */
    float wheelbase;
    /**
     * Car-like steering limit delta_max, rad, in (0, pi/2). Fleet key `robot.max_steer`; default required.
     */
    float max_steer;
    /**
     * Robust mode: speed limit |u|, |u_lat| of this robot, m/s (inf: the control section's max_speed applies). Fleet key `robot.max_speed`; default inf.
     */
    float max_speed;
    /**
     * Robust mode: yaw-rate limit |omega| of this robot, rad/s (inf: the control section's max_yaw_rate applies). Fleet key `robot.max_yaw_rate`; default inf.
     */
    float max_yaw_rate;
    /**
     * Robust mode: acceleration limit |du/dt|, |du_lat/dt| of the platform, m/s^2 (inf: none). Fleet key `robot.max_accel`; default inf.
     */
    float max_accel;
    /**
     * Robust mode: yaw acceleration limit |d omega/dt| of the platform, rad/s^2 (inf: none). Fleet key `robot.max_yaw_accel`; default inf.
     */
    float max_yaw_accel;
    /**
     * Robust mode: steering-rate limit |d delta/dt| of a car-like platform, rad/s (inf: none). Fleet key `robot.max_steer_rate`; default inf.
     */
    float max_steer_rate;
    /**
     * Arms; entries past `n_arms` are ignored.
     */
    comanip_arm_f32 arms[COMANIP_MAX_ARMS];
} comanip_robot_f32;

/**
 * Desired trajectory of the point of interest (`[trajectory]`).
 */
typedef struct {
    /**
     * Trajectory kind of the point of interest. A `comanip_trajectory_kind` value. Fleet key `trajectory.kind`; default hold.
     */
    uint32_t kind;
    /**
     * Center (hold, circle, figure-eight) or start point (line) of the point of interest, m; its z is the carrying height. Fleet key `trajectory.center`; default 0.
     */
    float center[3];
    /**
     * Velocity of the point of interest on a line, m/s. Fleet key `trajectory.velocity`; default 0.
     */
    float velocity[3];
    /**
     * Radius R of the circle or figure-eight, m. Fleet key `trajectory.radius`; default 1.
     */
    float radius;
    /**
     * Time per lap of the circle or figure-eight, s. Fleet key `trajectory.period`; default 60.
     */
    float period;
} comanip_trajectory_f32;

/**
 * Desired formation shape and chain weighting (`[formation]`).
 */
typedef struct {
    /**
     * Weighting of the formation chain: midpoint (alpha = 1/2) or centroid (alpha_k = 1/(k+1)). A `comanip_weighting` value. Fleet key `formation.weighting`; default midpoint.
     */
    uint32_t weighting;
    /**
     * Desired theta_k: fixed (the shape's theta_k) or tangent (path heading + shape theta_k). A `comanip_theta_mode` value. Fleet key `formation.theta`; default tangent.
     */
    uint32_t theta;
    /**
     * Desired shape (d_k m, theta_k or theta offset rad, phi_k rad) for k = 1..M-1. Fleet key `formation.shape`; default required.
     */
    float shape[COMANIP_MAX_SHAPES][3];
} comanip_formation_f32;

/**
 * Gains of the formation law (k1, k2 per zeta component) and the kinematic law (k3, k4 per axis x, y, z); all >= 0 (`[gains]`).
 */
typedef struct {
    /**
     * K1 of the formation law: cap of the corrective formation velocity, per zeta component. Fleet key `gains.k1`; default 0.5.
     */
    float k1[COMANIP_MAX_ZETA];
    /**
     * K2 of the formation law: slope of the formation correction, per zeta component. Fleet key `gains.k2`; default 1.
     */
    float k2[COMANIP_MAX_ZETA];
    /**
     * k3 of the kinematic law: cap of the end-effector position correction, per axis x, y, z. Fleet key `gains.k3`; default 0.5.
     */
    float k3[3];
    /**
     * k4 of the kinematic law: slope of the end-effector position correction, per axis x, y, z. Fleet key `gains.k4`; default 1.
     */
    float k4[3];
} comanip_gains_f32;

/**
 * Control mode, robust-mode parameters and the watchdog (`[control]`).
 */
typedef struct {
    /**
     * Control mode: paper (the law as published) or robust. A `comanip_mode` value. Fleet key `control.mode`; default robust.
     */
    uint32_t mode;
    /**
     * Robust mode: weight of each platform input in W. Fleet key `control.platform_weight`; default 5.
     */
    float platform_weight;
    /**
     * Robust mode: weight of each joint in W. Fleet key `control.joint_weight`; default 1.
     */
    float joint_weight;
    /**
     * Robust mode: epsilon, damping starts when sigma_min(J W^-1/2) < epsilon. Fleet key `control.damping_threshold`; default 0.05.
     */
    float damping_threshold;
    /**
     * Robust mode: lambda_max, the damping at sigma_min = 0. Fleet key `control.damping_max`; default 0.05.
     */
    float damping_max;
    /**
     * Robust mode: gain of the joint-centring term nu_q = k (q_nominal - q), 1/s. Fleet key `control.posture_gain`; default 1.
     */
    float posture_gain;
    /**
     * Robust mode: gain of the base-follows-end-effector heading term nu_omega = k a, 1/s. Fleet key `control.base_heading_gain`; default 2.
     */
    float base_heading_gain;
    /**
     * Robust mode: gain of the base-follows-end-effector reach term, 1/s. Fleet key `control.base_reach_gain`; default 1.
     */
    float base_reach_gain;
    /**
     * Robust mode: gain of the dual-arm term that keeps the end-effector pair parallel to the mount pair, 1/s. Fleet key `control.dual_arm_gain`; default = base_heading_gain.
     */
    float dual_arm_gain;
    /**
     * Robust mode: gain of the null-space term that moves a joint back from within limit_margin of a range bound, 1/s. Fleet key `control.limit_gain`; default 2.
     */
    float limit_gain;
    /**
     * Robust mode: distance from a joint's range bound within which the null-space term moves it back, rad. Fleet key `control.limit_margin`; default 0.1.
     */
    float limit_margin;
    /**
     * Robust mode: platform speed limit |u|, |u_lat|, m/s. Fleet key `control.max_speed`; default 1.5.
     */
    float max_speed;
    /**
     * Robust mode: platform yaw-rate limit |omega|, rad/s. Fleet key `control.max_yaw_rate`; default 3.
     */
    float max_yaw_rate;
    /**
     * Robust mode: joint-rate limit |dq|, rad/s. Fleet key `control.max_joint_rate`; default 3.
     */
    float max_joint_rate;
    /**
     * Decentralized: a robot controller whose newest formation reference is older than this brings its robot to a stop until a fresh one arrives, s (inf: never). Fleet key `control.reference_timeout`; default 0.25.
     */
    float reference_timeout;
    /**
     * C API watchdog: a measurement older than this (step time minus its timestamp) halts the controller, s (inf: off). Fleet key `control.max_measurement_age`; default 0.1.
     */
    float max_measurement_age;
} comanip_control_f32;

/**
 * Control period and duration of a simulated loop (`[simulation]`).
 */
typedef struct {
    /**
     * Control period Delta t of the closed loop (the FMUs' default step), s. Fleet key `simulation.step`; default 0.01.
     */
    float step;
    /**
     * Simulated duration of the closed loop (the FMUs' default stop time), s. Fleet key `simulation.duration`; default 3 laps, at least 60 s.
     */
    float duration;
} comanip_simulation_f32;

/**
 * The whole fleet configuration: start from `comanip_fleet_defaults`, then fill
 * the robots and the scenario. Field paths are the fleet file's key paths.
 */
typedef struct {
    /**
     * Number of robots, 1..`COMANIP_MAX_ROBOTS`.
     */
    uint32_t n_robots;
    /**
     * Robots; entries past `n_robots` are ignored.
     */
    comanip_robot_f32 robots[COMANIP_MAX_ROBOTS];
    /**
     * Desired trajectory of the point of interest (`[trajectory]`).
     */
    comanip_trajectory_f32 trajectory;
    /**
     * Desired formation shape and chain weighting (`[formation]`).
     */
    comanip_formation_f32 formation;
    /**
     * Gains of the formation law (k1, k2 per zeta component) and the kinematic law (k3, k4 per axis x, y, z); all >= 0 (`[gains]`).
     */
    comanip_gains_f32 gains;
    /**
     * Control mode, robust-mode parameters and the watchdog (`[control]`).
     */
    comanip_control_f32 control;
    /**
     * Control period and duration of a simulated loop (`[simulation]`).
     */
    comanip_simulation_f32 simulation;
} comanip_fleet_f32;

/**
 * `float` fleet.
 */
typedef comanip_fleet_f32 comanip_fleet_f_t;

/**
 * `float` arm.
 */
typedef comanip_arm_f32 comanip_arm_f_t;

/**
 * Caller-provided storage of a `float` controller; see `comanip_controller_t`.
 */
typedef struct {
    /**
     * Private.
     */
    uint64_t opaque[COMANIP_CONTROLLER_F_WORDS];
} comanip_controller_f_t;

/**
 * The measured state of one robot with the time it was taken.
 */
typedef struct {
    /**
     * Time the measurement was taken, s, on the step time's clock; `double` in both
     * flavours (see "Time base" in the file comment).
     */
    double timestamp;
    /**
     * Platform pose (x, y, psi) in the world frame: m, m, and the yaw from the world
     * x axis to the platform's forward axis, rad, counter-clockwise positive.
     */
    float pose[3];
    /**
     * Joints q1..q4 of each arm, rad: q1 arm yaw relative to the platform's forward
     * axis, counter-clockwise positive; q2..q4 link pitches, positive raising the
     * tip (rows past the robot's arm count ignored).
     */
    float q[COMANIP_MAX_ARMS][COMANIP_JOINTS];
} comanip_measurement_f32;

/**
 * `float` measurement.
 */
typedef comanip_measurement_f32 comanip_measurement_f_t;

/**
 * Velocity command of one robot. All zero means stopped.
 */
typedef struct {
    /**
     * Forward speed u along the platform's forward (x) axis, m/s; negative reverses.
     */
    float u;
    /**
     * Lateral speed along the platform's y axis, positive to the left, m/s
     * (omnidirectional only, else 0).
     */
    float u_lat;
    /**
     * Yaw rate d(psi)/dt, rad/s, counter-clockwise (to the left) positive
     * (car-like: the rate u tan(delta) / wheelbase that `delta` realises).
     */
    float omega;
    /**
     * Steering angle, rad, positive steering to the left (car-like only, else 0).
     */
    float delta;
    /**
     * Joint rates dq/dt of each arm, rad/s, with the joints' signs.
     */
    float dq[COMANIP_MAX_ARMS][COMANIP_JOINTS];
} comanip_command_f32;

/**
 * `float` command.
 */
typedef comanip_command_f32 comanip_command_f_t;

/**
 * The configuration of one robot's controller: that robot's rows and the
 * fleet-wide sections its kinematic law uses, nothing of the other robots. Fill it
 * with `comanip_robot_setup_defaults` and then the robot, or take it from a whole
 * fleet with `comanip_robot_setup_from_fleet`.
 */
typedef struct {
    /**
     * 0-based index of this robot in the fleet, `0..COMANIP_MAX_ROBOTS`: the
     * robot byte of the messages it accepts and sends.
     */
    uint32_t robot_index;
    /**
     * This robot: platform, arms, limits.
     */
    comanip_robot_f64 robot;
    /**
     * Gains; only k3 and k4 (the kinematic law) are used, k1 and k2 are ignored.
     */
    comanip_gains_f64 gains;
    /**
     * Mode, robust-mode parameters, `reference_timeout` and the watchdog age
     * `max_measurement_age`.
     */
    comanip_control_f64 control;
    /**
     * `step`: the nominal control period, s (the time step of the first step after
     * init or rearm); `duration` is checked (> 0) but unused.
     */
    comanip_simulation_f64 simulation;
} comanip_robot_setup_f64;

/**
 * `double` robot setup.
 */
typedef comanip_robot_setup_f64 comanip_robot_setup_t;

/**
 * Caller-provided storage of a `double` robot controller (no allocation anywhere).
 * Contents are private; initialise with `comanip_robot_init` before any other use.
 * It may be copied with memcpy (the state holds no pointers).
 */
typedef struct {
    /**
     * Private.
     */
    uint64_t opaque[COMANIP_ROBOT_CONTROLLER_WORDS];
} comanip_robot_controller_t;

/**
 * The configuration of one robot's controller: that robot's rows and the
 * fleet-wide sections its kinematic law uses, nothing of the other robots. Fill it
 * with `comanip_robot_setup_defaults` and then the robot, or take it from a whole
 * fleet with `comanip_robot_setup_from_fleet`.
 */
typedef struct {
    /**
     * 0-based index of this robot in the fleet, `0..COMANIP_MAX_ROBOTS`: the
     * robot byte of the messages it accepts and sends.
     */
    uint32_t robot_index;
    /**
     * This robot: platform, arms, limits.
     */
    comanip_robot_f32 robot;
    /**
     * Gains; only k3 and k4 (the kinematic law) are used, k1 and k2 are ignored.
     */
    comanip_gains_f32 gains;
    /**
     * Mode, robust-mode parameters, `reference_timeout` and the watchdog age
     * `max_measurement_age`.
     */
    comanip_control_f32 control;
    /**
     * `step`: the nominal control period, s (the time step of the first step after
     * init or rearm); `duration` is checked (> 0) but unused.
     */
    comanip_simulation_f32 simulation;
} comanip_robot_setup_f32;

/**
 * `float` robot setup.
 */
typedef comanip_robot_setup_f32 comanip_robot_setup_f_t;

/**
 * Caller-provided storage of a `float` robot controller; see
 * `comanip_robot_controller_t`.
 */
typedef struct {
    /**
     * Private.
     */
    uint64_t opaque[COMANIP_ROBOT_CONTROLLER_F_WORDS];
} comanip_robot_controller_f_t;

/**
 * `double` robot.
 */
typedef comanip_robot_f64 comanip_robot_t;

/**
 * `double` trajectory.
 */
typedef comanip_trajectory_f64 comanip_trajectory_t;

/**
 * `double` formation.
 */
typedef comanip_formation_f64 comanip_formation_t;

/**
 * `double` gains.
 */
typedef comanip_gains_f64 comanip_gains_t;

/**
 * `double` control.
 */
typedef comanip_control_f64 comanip_control_t;

/**
 * `double` simulation.
 */
typedef comanip_simulation_f64 comanip_simulation_t;

/**
 * `float` robot.
 */
typedef comanip_robot_f32 comanip_robot_f_t;

/**
 * `float` trajectory.
 */
typedef comanip_trajectory_f32 comanip_trajectory_f_t;

/**
 * `float` formation.
 */
typedef comanip_formation_f32 comanip_formation_f_t;

/**
 * `float` gains.
 */
typedef comanip_gains_f32 comanip_gains_f_t;

/**
 * `float` control.
 */
typedef comanip_control_f32 comanip_control_f_t;

/**
 * `float` simulation.
 */
typedef comanip_simulation_f32 comanip_simulation_f_t;

#ifdef __cplusplus
extern "C" {
#endif // __cplusplus

/**
 * Returns a static, NUL-terminated English description of a status code
 * (any value; unknown codes give "unknown status code"). Never NULL.
 */
const char *comanip_status_str(int32_t status);

/**
 * Fills `*fleet` with the defaults (double flavour): no robots, robust mode,
 * midpoint weighting, tangent theta, hold at the origin, k1 = 0.5, k2 = 1,
 * k3 = 0.5, k4 = 1, the robust parameters' defaults and a 0.1 s watchdog.
 * Returns `COMANIP_NULL_POINTER` if `fleet` is NULL.
 */
comanip_status comanip_fleet_defaults(comanip_fleet_t *fleet);

/**
 * Sets an arm's robust-mode targets from its other fields (double flavour):
 * `q_nominal = q0` and `reach` = the horizontal reach at `q_nominal`.
 * Returns `COMANIP_NULL_POINTER` if `arm` is NULL.
 */
comanip_status comanip_arm_defaults(comanip_arm_t *arm);

/**
 * Validates `*fleet` and initialises the controller in the caller's storage
 * `*ctl` of `size` bytes (double flavour); pass `sizeof *ctl` (or the size of the
 * buffer `ctl` points into). On success the controller is armed, with no output
 * yet. Every failure first marks the storage uninitialised (every later call
 * returns `COMANIP_NOT_INITIALIZED`; only the first 4 bytes are written, and
 * only if `size >= 4`), then returns the first problem, checked in order: NULL
 * `ctl` (`COMANIP_NULL_POINTER`), an address that is not a multiple of
 * `COMANIP_STORAGE_ALIGN` (`COMANIP_BAD_ALIGNMENT`), `size < sizeof(comanip_controller_t)`
 * (`COMANIP_BAD_STORAGE_SIZE`), NULL `fleet`, then the fleet's own errors. Nothing
 * is ever written past `size` bytes. `*fleet` is copied; it need not outlive the call.
 */
comanip_status comanip_init(comanip_controller_t *ctl, size_t size, const comanip_fleet_t *fleet);

/**
 * Runs one control period at time `t` (s, `double` in both flavours; see "Time
 * base" in the file comment) (double flavour).
 *
 * `meas` holds exactly `n_meas = n_robots` measurements (fleet order); `cmd` has
 * room for `n_cmd >= n_robots` commands (the two arrays and the controller do not
 * overlap; the step reads and writes them in place). On `COMANIP_OK` the first
 * `n_robots` commands are written. On any error the first `min(n_cmd,
 * COMANIP_MAX_ROBOTS)` commands are set to zero velocities (a stopped fleet), the
 * status says why,
 * and the controller latches HALTED: every later step returns `COMANIP_HALTED`
 * with zero commands until `comanip_rearm`. Checks, in order: NULL `ctl`,
 * uninitialised storage, halted, NULL `meas`/`cmd`, lengths, non-finite `t`,
 * `t` earlier than the previous successful step (`COMANIP_TIME_BACKWARDS`;
 * equal is allowed), per measurement: non-finite timestamp, timestamp later
 * than `t`, `t - timestamp > max_measurement_age` (`COMANIP_STALE_MEASUREMENT`),
 * timestamp earlier than the robot's previous one (`COMANIP_OLDER_MEASUREMENT`;
 * equal is allowed), a move beyond the jump limits (`COMANIP_IMPLAUSIBLE_JUMP`,
 * off unless `comanip_set_jump_limits`; a non-finite pose or joint there is
 * `COMANIP_NON_FINITE`); then the control law's own errors, the first of them
 * a non-finite pose or joint (`COMANIP_NON_FINITE`). Trajectory `EXTERNAL` needs
 * `comanip_step_external` (else `COMANIP_REFERENCE`).
 */
comanip_status comanip_step(comanip_controller_t *ctl,
                            double t,
                            const comanip_measurement_t *meas,
                            size_t n_meas,
                            comanip_command_t *cmd,
                            size_t n_cmd);

/**
 * As `comanip_step`, for trajectory `EXTERNAL` (double flavour): the desired
 * formation `zeta_d` and its time derivative `zeta_d_dot` (each `n_zeta = 3M`
 * values, see `comanip_n_zeta`) replace the planner for this step.
 * A reference given to a fleet with another trajectory kind is refused
 * (`COMANIP_REFERENCE`), with the same safe-stop semantics as every error.
 */
comanip_status comanip_step_external(comanip_controller_t *ctl,
                                     double t,
                                     const comanip_measurement_t *meas,
                                     size_t n_meas,
                                     const double *zeta_d,
                                     const double *zeta_d_dot,
                                     size_t n_zeta,
                                     comanip_command_t *cmd,
                                     size_t n_cmd);

/**
 * Sets the trajectory's start time `t_start` (s, on the step time's clock) (double
 * flavour): from now on the planner is evaluated at `t - t_start` (and holds its
 * start point, `t - t_start` taken as 0, before `t_start`). `comanip_init` sets 0.
 * Start a trajectory at the current time to keep `t - t_start` small (the float
 * flavour evaluates it as `float`; see "Time base" in the file comment).
 * `COMANIP_BAD_ARGUMENT` for a non-finite `t_start`, `COMANIP_NULL_POINTER` /
 * `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not halt.
 */
comanip_status comanip_set_trajectory_start(comanip_controller_t *ctl, double t_start);

/**
 * Sets the plausibility limits (double flavour): a step fails with
 * `COMANIP_IMPLAUSIBLE_JUMP` (and halts) when, since the previous successful step,
 * a robot's platform moved more than `max_position` (m, horizontal distance), or
 * its yaw (wrapped) or any joint more than `max_angle` (rad). `INFINITY` turns a
 * limit off (the default after init). The first step after init or rearm, and
 * the first one after the limits are turned on, is not checked: no earlier state
 * is kept while the check is off. `COMANIP_BAD_ARGUMENT` (limits unchanged)
 * unless both are > 0 (NaN refused); `COMANIP_NULL_POINTER` /
 * `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not
 * halt.
 */
comanip_status comanip_set_jump_limits(comanip_controller_t *ctl,
                                       double max_position,
                                       double max_angle);

/**
 * Clears a latched halt (double flavour): the next step runs normally. Also
 * forgets the last step time (a restarted clock is accepted) and the last
 * outputs. Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` /
 * `COMANIP_NOT_INITIALIZED`.
 */
comanip_status comanip_rearm(comanip_controller_t *ctl);

/**
 * The error that latched the controller halted, or `COMANIP_OK` when it is
 * armed (double flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`
 * for bad storage.
 */
comanip_status comanip_halt_reason(const comanip_controller_t *ctl);

/**
 * Length 3M of zeta for this fleet (M = number of end-effectors), or 0 for a
 * NULL or uninitialised controller (double flavour).
 */
size_t comanip_n_zeta(const comanip_controller_t *ctl);

/**
 * Copies the measured formation zeta = f(h) of the last successful step into `out[0..3M]` (double flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_zeta(const comanip_controller_t *ctl,
                                double *out,
                                size_t len);

/**
 * Copies the desired formation zeta_d of the last successful step into `out[0..3M]` (double flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_zeta_d(const comanip_controller_t *ctl,
                                  double *out,
                                  size_t len);

/**
 * Copies the formation error zeta_d - zeta (angles wrapped to (-pi, pi]) of the last successful step into `out[0..3M]` (double flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_error(const comanip_controller_t *ctl,
                                 double *out,
                                 size_t len);

/**
 * Copies the measured end-effector positions h (x, y, z per end-effector, m) of the last successful step into `out[0..3M]` (double flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_ee(const comanip_controller_t *ctl,
                              double *out,
                              size_t len);

/**
 * Writes the Lyapunov function V = 1/2 |zeta_d - zeta|^2 of the last successful
 * step to `*v` (double flavour); `COMANIP_NO_DATA` (and 0) if there is none.
 */
comanip_status comanip_get_lyapunov(const comanip_controller_t *ctl, double *v);

/**
 * Writes the `COMANIP_FLAG_*` conditions of the last successful step to
 * `*flags` (double flavour); `COMANIP_NO_DATA` (and 0) if there is none.
 */
comanip_status comanip_get_flags(const comanip_controller_t *ctl, uint32_t *flags);

/**
 * Writes each robot's `COMANIP_FLAG_*` conditions of the last successful step to
 * `flags[0..n_robots]` (double flavour): which limits its command met. 0 and
 * `COMANIP_NO_DATA` if there is no successful step; `COMANIP_BUFFER_TOO_SMALL` (after
 * writing `n` entries) if `n` is below the fleet's robot count.
 */
comanip_status comanip_get_robot_flags(const comanip_controller_t *ctl, uint32_t *flags, size_t n);

/**
 * Fills `*fleet` with the defaults (float flavour): no robots, robust mode,
 * midpoint weighting, tangent theta, hold at the origin, k1 = 0.5, k2 = 1,
 * k3 = 0.5, k4 = 1, the robust parameters' defaults and a 0.1 s watchdog.
 * Returns `COMANIP_NULL_POINTER` if `fleet` is NULL.
 */
comanip_status comanip_fleet_defaults_f(comanip_fleet_f_t *fleet);

/**
 * Sets an arm's robust-mode targets from its other fields (float flavour):
 * `q_nominal = q0` and `reach` = the horizontal reach at `q_nominal`.
 * Returns `COMANIP_NULL_POINTER` if `arm` is NULL.
 */
comanip_status comanip_arm_defaults_f(comanip_arm_f_t *arm);

/**
 * Validates `*fleet` and initialises the controller in the caller's storage
 * `*ctl` of `size` bytes (float flavour); pass `sizeof *ctl` (or the size of the
 * buffer `ctl` points into). On success the controller is armed, with no output
 * yet. Every failure first marks the storage uninitialised (every later call
 * returns `COMANIP_NOT_INITIALIZED`; only the first 4 bytes are written, and
 * only if `size >= 4`), then returns the first problem, checked in order: NULL
 * `ctl` (`COMANIP_NULL_POINTER`), an address that is not a multiple of
 * `COMANIP_STORAGE_ALIGN` (`COMANIP_BAD_ALIGNMENT`), `size < sizeof(comanip_controller_f_t)`
 * (`COMANIP_BAD_STORAGE_SIZE`), NULL `fleet`, then the fleet's own errors. Nothing
 * is ever written past `size` bytes. `*fleet` is copied; it need not outlive the call.
 */
comanip_status comanip_init_f(comanip_controller_f_t *ctl,
                              size_t size,
                              const comanip_fleet_f_t *fleet);

/**
 * Runs one control period at time `t` (s, `double` in both flavours; see "Time
 * base" in the file comment) (float flavour).
 *
 * `meas` holds exactly `n_meas = n_robots` measurements (fleet order); `cmd` has
 * room for `n_cmd >= n_robots` commands (the two arrays and the controller do not
 * overlap; the step reads and writes them in place). On `COMANIP_OK` the first
 * `n_robots` commands are written. On any error the first `min(n_cmd,
 * COMANIP_MAX_ROBOTS)` commands are set to zero velocities (a stopped fleet), the
 * status says why,
 * and the controller latches HALTED: every later step returns `COMANIP_HALTED`
 * with zero commands until `comanip_rearm`. Checks, in order: NULL `ctl`,
 * uninitialised storage, halted, NULL `meas`/`cmd`, lengths, non-finite `t`,
 * `t` earlier than the previous successful step (`COMANIP_TIME_BACKWARDS`;
 * equal is allowed), per measurement: non-finite timestamp, timestamp later
 * than `t`, `t - timestamp > max_measurement_age` (`COMANIP_STALE_MEASUREMENT`),
 * timestamp earlier than the robot's previous one (`COMANIP_OLDER_MEASUREMENT`;
 * equal is allowed), a move beyond the jump limits (`COMANIP_IMPLAUSIBLE_JUMP`,
 * off unless `comanip_set_jump_limits`; a non-finite pose or joint there is
 * `COMANIP_NON_FINITE`); then the control law's own errors, the first of them
 * a non-finite pose or joint (`COMANIP_NON_FINITE`). Trajectory `EXTERNAL` needs
 * `comanip_step_external` (else `COMANIP_REFERENCE`).
 */
comanip_status comanip_step_f(comanip_controller_f_t *ctl,
                              double t,
                              const comanip_measurement_f_t *meas,
                              size_t n_meas,
                              comanip_command_f_t *cmd,
                              size_t n_cmd);

/**
 * As `comanip_step_f`, for trajectory `EXTERNAL` (float flavour): the desired
 * formation `zeta_d` and its time derivative `zeta_d_dot` (each `n_zeta = 3M`
 * values, see `comanip_n_zeta_f`) replace the planner for this step.
 * A reference given to a fleet with another trajectory kind is refused
 * (`COMANIP_REFERENCE`), with the same safe-stop semantics as every error.
 */
comanip_status comanip_step_external_f(comanip_controller_f_t *ctl,
                                       double t,
                                       const comanip_measurement_f_t *meas,
                                       size_t n_meas,
                                       const float *zeta_d,
                                       const float *zeta_d_dot,
                                       size_t n_zeta,
                                       comanip_command_f_t *cmd,
                                       size_t n_cmd);

/**
 * Sets the trajectory's start time `t_start` (s, on the step time's clock) (float
 * flavour): from now on the planner is evaluated at `t - t_start` (and holds its
 * start point, `t - t_start` taken as 0, before `t_start`). `comanip_init_f` sets 0.
 * Start a trajectory at the current time to keep `t - t_start` small (the float
 * flavour evaluates it as `float`; see "Time base" in the file comment).
 * `COMANIP_BAD_ARGUMENT` for a non-finite `t_start`, `COMANIP_NULL_POINTER` /
 * `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not halt.
 */
comanip_status comanip_set_trajectory_start_f(comanip_controller_f_t *ctl, double t_start);

/**
 * Sets the plausibility limits (float flavour): a step fails with
 * `COMANIP_IMPLAUSIBLE_JUMP` (and halts) when, since the previous successful step,
 * a robot's platform moved more than `max_position` (m, horizontal distance), or
 * its yaw (wrapped) or any joint more than `max_angle` (rad). `INFINITY` turns a
 * limit off (the default after init). The first step after init or rearm, and
 * the first one after the limits are turned on, is not checked: no earlier state
 * is kept while the check is off. `COMANIP_BAD_ARGUMENT` (limits unchanged)
 * unless both are > 0 (NaN refused); `COMANIP_NULL_POINTER` /
 * `COMANIP_NOT_INITIALIZED` / `COMANIP_BAD_ALIGNMENT` for bad storage. Does not
 * halt.
 */
comanip_status comanip_set_jump_limits_f(comanip_controller_f_t *ctl,
                                         float max_position,
                                         float max_angle);

/**
 * Clears a latched halt (float flavour): the next step runs normally. Also
 * forgets the last step time (a restarted clock is accepted) and the last
 * outputs. Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` /
 * `COMANIP_NOT_INITIALIZED`.
 */
comanip_status comanip_rearm_f(comanip_controller_f_t *ctl);

/**
 * The error that latched the controller halted, or `COMANIP_OK` when it is
 * armed (float flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`
 * for bad storage.
 */
comanip_status comanip_halt_reason_f(const comanip_controller_f_t *ctl);

/**
 * Length 3M of zeta for this fleet (M = number of end-effectors), or 0 for a
 * NULL or uninitialised controller (float flavour).
 */
size_t comanip_n_zeta_f(const comanip_controller_f_t *ctl);

/**
 * Copies the measured formation zeta = f(h) of the last successful step into `out[0..3M]` (float flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_zeta_f(const comanip_controller_f_t *ctl,
                                  float *out,
                                  size_t len);

/**
 * Copies the desired formation zeta_d of the last successful step into `out[0..3M]` (float flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_zeta_d_f(const comanip_controller_f_t *ctl,
                                    float *out,
                                    size_t len);

/**
 * Copies the formation error zeta_d - zeta (angles wrapped to (-pi, pi]) of the last successful step into `out[0..3M]` (float flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_error_f(const comanip_controller_f_t *ctl,
                                   float *out,
                                   size_t len);

/**
 * Copies the measured end-effector positions h (x, y, z per end-effector, m) of the last successful step into `out[0..3M]` (float flavour).
 * `len` is the capacity of `out`. Returns `COMANIP_BUFFER_TOO_SMALL` if
 * `len < 3M` (the first `len` values are still written), `COMANIP_NO_DATA`
 * (zeros written) if no step succeeded since init, rearm or the last error.
 */
comanip_status comanip_get_ee_f(const comanip_controller_f_t *ctl,
                                float *out,
                                size_t len);

/**
 * Writes the Lyapunov function V = 1/2 |zeta_d - zeta|^2 of the last successful
 * step to `*v` (float flavour); `COMANIP_NO_DATA` (and 0) if there is none.
 */
comanip_status comanip_get_lyapunov_f(const comanip_controller_f_t *ctl, float *v);

/**
 * Writes the `COMANIP_FLAG_*` conditions of the last successful step to
 * `*flags` (float flavour); `COMANIP_NO_DATA` (and 0) if there is none.
 */
comanip_status comanip_get_flags_f(const comanip_controller_f_t *ctl, uint32_t *flags);

/**
 * Writes each robot's `COMANIP_FLAG_*` conditions of the last successful step to
 * `flags[0..n_robots]` (float flavour): which limits its command met. 0 and
 * `COMANIP_NO_DATA` if there is no successful step; `COMANIP_BUFFER_TOO_SMALL` (after
 * writing `n` entries) if `n` is below the fleet's robot count.
 */
comanip_status comanip_get_robot_flags_f(const comanip_controller_f_t *ctl,
                                         uint32_t *flags,
                                         size_t n);

/**
 * Fills `*setup` with the defaults (double flavour): robot index 0, an empty robot
 * (no arms: set `robot` before `comanip_robot_init`), the gains, `[control]`
 * and `[simulation]` defaults of `comanip_fleet_defaults` (robust mode,
 * `reference_timeout` 0.25 s, watchdog 0.1 s, period 0.01 s).
 * Returns `COMANIP_NULL_POINTER` if `setup` is NULL.
 */
comanip_status comanip_robot_setup_defaults(comanip_robot_setup_t *setup);

/**
 * Copies robot `robot` (0-based) of `*fleet` and the fleet's gains, `[control]` and
 * `[simulation]` into `*setup` (double flavour): the configuration that robot's own
 * controller needs (a fleet's firmware image can hold one description of the whole
 * fleet). Nothing is validated here (`comanip_robot_init` does).
 * `COMANIP_NULL_POINTER`, or `COMANIP_NO_SUCH_ROBOT` if `robot >= fleet->n_robots`.
 */
comanip_status comanip_robot_setup_from_fleet(comanip_robot_setup_t *setup,
                                              const comanip_fleet_t *fleet,
                                              uint32_t robot);

/**
 * Validates `*setup` and initialises one robot's controller in the caller's
 * storage `*ctl` of `storage_size` bytes (pass `sizeof *ctl`) (double flavour).
 * Only this robot's rows (platform, arms, limits) and k3, k4, `[control]` and
 * `[simulation]` are used and checked, with the fleet API's statuses.
 * On success the controller is armed, without a reference (it holds its robot at
 * rest, flag `COMANIP_FLAG_REFERENCE_STALE`, until the first reference message).
 * Fails with `COMANIP_BAD_STORAGE` (storage untouched) if `storage_size` is below
 * `sizeof(comanip_robot_controller_t)` or `ctl` is misaligned,
 * `COMANIP_NO_SUCH_ROBOT` if `robot_index >= COMANIP_MAX_ROBOTS`. On every failure
 * but `COMANIP_BAD_STORAGE` the storage is marked uninitialised (later calls return
 * `COMANIP_NOT_INITIALIZED`). `*setup` is copied.
 */
comanip_status comanip_robot_init(comanip_robot_controller_t *ctl,
                                  size_t storage_size,
                                  const comanip_robot_setup_t *setup);

/**
 * One control period of this robot at time `t` (s) (double flavour).
 *
 * `meas`: this robot's measured state with its timestamp (same clock as `t`).
 * `msg`, `msg_len`: the newest reference message received since the previous
 * step (`COMANIP_REFERENCE_LEN` bytes, wire format), or `NULL`/0 for none. The
 * message is decoded and offered to the controller, which keeps the newest
 * reference: a message for another robot or arm count, not newer than the current
 * reference (sequence number not above, or time earlier), or malformed, is
 * refused; an exact repeat of the current one is ignored (`COMANIP_OK`). Between
 * references the controller extrapolates the newest one; when it is older than
 * `control.reference_timeout` it brings the robot to rest within its acceleration
 * limits and sets `COMANIP_FLAG_REFERENCE_STALE`.
 *
 * Returns `COMANIP_OK`: `*cmd` written. A refused message is not an error of the
 * step: the step runs on the previous reference, `*cmd` is written, nothing is
 * latched, and the message's status is returned (`COMANIP_BAD_MESSAGE_LENGTH`,
 * `_BAD_MAGIC`, `_BAD_VERSION`, `_BAD_MESSAGE_KIND`, `_BAD_CHECKSUM`,
 * `_BAD_MESSAGE_LAYOUT`, `_MESSAGE_NON_FINITE`, `_WRONG_ROBOT`,
 * `_STALE_REFERENCE`). Any other status is an error, as in `comanip_step`:
 * `*cmd` is zero (robot stopped) and the controller latches HALTED until
 * `comanip_robot_rearm` (the message, if any, is not accepted). Checks, in
 * order: NULL `ctl`, uninitialised, halted, NULL `meas`/`cmd` (or `msg` with
 * `msg_len > 0`), non-finite `t`, `t` earlier than the previous successful step
 * (`COMANIP_TIME_BACKWARDS`), the measurement (non-finite, timestamp after `t`,
 * older than `max_measurement_age`, earlier than the previous successful step's
 * measurement: `COMANIP_OLDER_MEASUREMENT`), the message, the control law.
 */
comanip_status comanip_robot_step(comanip_robot_controller_t *ctl,
                                  double t,
                                  const comanip_measurement_t *meas,
                                  const uint8_t *msg,
                                  size_t msg_len,
                                  comanip_command_t *cmd);

/**
 * Clears a latched halt (double flavour): the next step runs normally. Also forgets
 * the last step time (a restarted clock is accepted), the last outputs and the
 * reference: the robot stays at rest (`COMANIP_FLAG_REFERENCE_STALE`) until the
 * next reference message, and accepts any sequence number then.
 * Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`.
 */
comanip_status comanip_robot_rearm(comanip_robot_controller_t *ctl);

/**
 * The error that latched the robot controller halted, or `COMANIP_OK` when it is
 * armed (double flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED` for
 * bad storage.
 */
comanip_status comanip_robot_halt_reason(const comanip_robot_controller_t *ctl);

/**
 * Writes the end-effector report message of the last successful step into
 * `buf[0..COMANIP_REPORT_LEN]` (double flavour), for the coordinator: this robot's
 * index and arm count, sequence number 1 for the first successful step after init
 * (+1 per successful step, counting on after a rearm), the measurement's timestamp
 * (s) and the measured end-effector positions h (forward kinematics of the
 * measurement, m, inertial frame). `len` is the capacity of `buf`:
 * `COMANIP_BUFFER_TOO_SMALL` (nothing written) below `COMANIP_REPORT_LEN`;
 * `COMANIP_NO_DATA` (nothing written) without a successful step since init,
 * rearm or the last error.
 */
comanip_status comanip_robot_report(const comanip_robot_controller_t *ctl,
                                    uint8_t *buf,
                                    size_t len);

/**
 * Writes the `COMANIP_FLAG_*` conditions of the last successful step to `*flags`
 * (double flavour): the limits the command met and `COMANIP_FLAG_REFERENCE_STALE`
 * (no fresh reference: stopping or stopped). `COMANIP_NO_DATA` (and 0) if there
 * is no successful step since init, rearm or the last error.
 */
comanip_status comanip_robot_get_flags(const comanip_robot_controller_t *ctl, uint32_t *flags);

/**
 * Writes the age t - t_ref (s) of the reference the last successful step used to
 * `*age` (double flavour): INFINITY before the first reference. `COMANIP_NO_DATA`
 * (and INFINITY) if there is no successful step since init, rearm or the last error.
 */
comanip_status comanip_robot_get_reference_age(const comanip_robot_controller_t *ctl, double *age);

/**
 * Fills `*setup` with the defaults (float flavour): robot index 0, an empty robot
 * (no arms: set `robot` before `comanip_robot_init_f`), the gains, `[control]`
 * and `[simulation]` defaults of `comanip_fleet_defaults_f` (robust mode,
 * `reference_timeout` 0.25 s, watchdog 0.1 s, period 0.01 s).
 * Returns `COMANIP_NULL_POINTER` if `setup` is NULL.
 */
comanip_status comanip_robot_setup_defaults_f(comanip_robot_setup_f_t *setup);

/**
 * Copies robot `robot` (0-based) of `*fleet` and the fleet's gains, `[control]` and
 * `[simulation]` into `*setup` (float flavour): the configuration that robot's own
 * controller needs (a fleet's firmware image can hold one description of the whole
 * fleet). Nothing is validated here (`comanip_robot_init_f` does).
 * `COMANIP_NULL_POINTER`, or `COMANIP_NO_SUCH_ROBOT` if `robot >= fleet->n_robots`.
 */
comanip_status comanip_robot_setup_from_fleet_f(comanip_robot_setup_f_t *setup,
                                                const comanip_fleet_f_t *fleet,
                                                uint32_t robot);

/**
 * Validates `*setup` and initialises one robot's controller in the caller's
 * storage `*ctl` of `storage_size` bytes (pass `sizeof *ctl`) (float flavour).
 * Only this robot's rows (platform, arms, limits) and k3, k4, `[control]` and
 * `[simulation]` are used and checked, with the fleet API's statuses.
 * On success the controller is armed, without a reference (it holds its robot at
 * rest, flag `COMANIP_FLAG_REFERENCE_STALE`, until the first reference message).
 * Fails with `COMANIP_BAD_STORAGE` (storage untouched) if `storage_size` is below
 * `sizeof(comanip_robot_controller_f_t)` or `ctl` is misaligned,
 * `COMANIP_NO_SUCH_ROBOT` if `robot_index >= COMANIP_MAX_ROBOTS`. On every failure
 * but `COMANIP_BAD_STORAGE` the storage is marked uninitialised (later calls return
 * `COMANIP_NOT_INITIALIZED`). `*setup` is copied.
 */
comanip_status comanip_robot_init_f(comanip_robot_controller_f_t *ctl,
                                    size_t storage_size,
                                    const comanip_robot_setup_f_t *setup);

/**
 * One control period of this robot at time `t` (s) (float flavour).
 *
 * `meas`: this robot's measured state with its timestamp (same clock as `t`).
 * `msg`, `msg_len`: the newest reference message received since the previous
 * step (`COMANIP_REFERENCE_LEN` bytes, wire format), or `NULL`/0 for none. The
 * message is decoded and offered to the controller, which keeps the newest
 * reference: a message for another robot or arm count, not newer than the current
 * reference (sequence number not above, or time earlier), or malformed, is
 * refused; an exact repeat of the current one is ignored (`COMANIP_OK`). Between
 * references the controller extrapolates the newest one; when it is older than
 * `control.reference_timeout` it brings the robot to rest within its acceleration
 * limits and sets `COMANIP_FLAG_REFERENCE_STALE`.
 *
 * Returns `COMANIP_OK`: `*cmd` written. A refused message is not an error of the
 * step: the step runs on the previous reference, `*cmd` is written, nothing is
 * latched, and the message's status is returned (`COMANIP_BAD_MESSAGE_LENGTH`,
 * `_BAD_MAGIC`, `_BAD_VERSION`, `_BAD_MESSAGE_KIND`, `_BAD_CHECKSUM`,
 * `_BAD_MESSAGE_LAYOUT`, `_MESSAGE_NON_FINITE`, `_WRONG_ROBOT`,
 * `_STALE_REFERENCE`). Any other status is an error, as in `comanip_step_f`:
 * `*cmd` is zero (robot stopped) and the controller latches HALTED until
 * `comanip_robot_rearm_f` (the message, if any, is not accepted). Checks, in
 * order: NULL `ctl`, uninitialised, halted, NULL `meas`/`cmd` (or `msg` with
 * `msg_len > 0`), non-finite `t`, `t` earlier than the previous successful step
 * (`COMANIP_TIME_BACKWARDS`), the measurement (non-finite, timestamp after `t`,
 * older than `max_measurement_age`, earlier than the previous successful step's
 * measurement: `COMANIP_OLDER_MEASUREMENT`), the message, the control law.
 */
comanip_status comanip_robot_step_f(comanip_robot_controller_f_t *ctl,
                                    double t,
                                    const comanip_measurement_f_t *meas,
                                    const uint8_t *msg,
                                    size_t msg_len,
                                    comanip_command_f_t *cmd);

/**
 * Clears a latched halt (float flavour): the next step runs normally. Also forgets
 * the last step time (a restarted clock is accepted), the last outputs and the
 * reference: the robot stays at rest (`COMANIP_FLAG_REFERENCE_STALE`) until the
 * next reference message, and accepts any sequence number then.
 * Returns `COMANIP_OK`, or `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED`.
 */
comanip_status comanip_robot_rearm_f(comanip_robot_controller_f_t *ctl);

/**
 * The error that latched the robot controller halted, or `COMANIP_OK` when it is
 * armed (float flavour); `COMANIP_NULL_POINTER` / `COMANIP_NOT_INITIALIZED` for
 * bad storage.
 */
comanip_status comanip_robot_halt_reason_f(const comanip_robot_controller_f_t *ctl);

/**
 * Writes the end-effector report message of the last successful step into
 * `buf[0..COMANIP_REPORT_LEN]` (float flavour), for the coordinator: this robot's
 * index and arm count, sequence number 1 for the first successful step after init
 * (+1 per successful step, counting on after a rearm), the measurement's timestamp
 * (s) and the measured end-effector positions h (forward kinematics of the
 * measurement, m, inertial frame). `len` is the capacity of `buf`:
 * `COMANIP_BUFFER_TOO_SMALL` (nothing written) below `COMANIP_REPORT_LEN`;
 * `COMANIP_NO_DATA` (nothing written) without a successful step since init,
 * rearm or the last error.
 */
comanip_status comanip_robot_report_f(const comanip_robot_controller_f_t *ctl,
                                      uint8_t *buf,
                                      size_t len);

/**
 * Writes the `COMANIP_FLAG_*` conditions of the last successful step to `*flags`
 * (float flavour): the limits the command met and `COMANIP_FLAG_REFERENCE_STALE`
 * (no fresh reference: stopping or stopped). `COMANIP_NO_DATA` (and 0) if there
 * is no successful step since init, rearm or the last error.
 */
comanip_status comanip_robot_get_flags_f(const comanip_robot_controller_f_t *ctl, uint32_t *flags);

/**
 * Writes the age t - t_ref (s) of the reference the last successful step used to
 * `*age` (float flavour): INFINITY before the first reference. `COMANIP_NO_DATA`
 * (and INFINITY) if there is no successful step since init, rearm or the last error.
 */
comanip_status comanip_robot_get_reference_age_f(const comanip_robot_controller_f_t *ctl,
                                                 float *age);

#ifdef __cplusplus
}  // extern "C"
#endif  // __cplusplus

#endif  /* COMANIP_H */
