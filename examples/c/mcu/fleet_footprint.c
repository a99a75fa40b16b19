/* fleet_footprint.c — the fleet C API on QEMU's Cortex-M4F board mps2-an386:
 * `cargo xtask footprint` builds it with the thumbv7em-none-eabihf staticlib and
 * runs it once per fleet of its battery (xtask/src/capi_fleet.rs).
 *
 * Input (semihosting, from the host's working directory): `fleet.bin`, written by
 * the host from the Rust core: per step a segment number, the expected status, the
 * step time, every robot's measurement and, when the status is COMANIP_OK, the
 * commands and flags of the Rust `Controller<f32>` (called directly, with the C
 * API's period and re-arm rules). Each step is replayed through comanip_step_f; its
 * status, commands and flags must equal those bit for bit. After an error the
 * controller is re-armed (comanip_rearm_f, outside the timed region).
 *
 * Output (semihosting, `key value` lines): per segment `segK_steps`, `segK_sum`,
 * `segK_min`, `segK_max` (SysTick ticks around comanip_step_f only), `ticks_base`
 * (empty timed region, per step), `mismatches`, then `stack_NAME` for every entry
 * point (worst depth below the caller's frame, bytes, by painting; a step's over
 * the whole battery, in both flavours) with `bound_NAME`, the header's COMANIP_STACK_*
 * bound it is held to, `storage_f` / `storage_d`, `status ok|fail`. A depth above its
 * bound is a failure. Under
 * `-icount shift=0` SysTick ticks every 40 instructions (25 MHz core clock). */
#include "comanip.h"
#include "fleet_setup.h" /* generated: fleet_setup_f, fleet_setup_d, robot_message */
#include "qemu_harness.h"

#include <stdint.h>
#include <string.h>

static int within_bounds = 1;

/* Prints `stack_NAME depth` and fails the run when the depth exceeds `bound`. */
static void stack_report(const char *name, uint32_t bound)
{
    char key[48] = "stack_";
    char bound_key[48] = "bound_";
    uint32_t d = stack_depth();
    strncat(key, name, sizeof key - 7u);
    strncat(bound_key, name, sizeof bound_key - 7u);
    out_kv(key, d);
    out_kv(bound_key, bound);
    if (d > bound) {
        out_kv("stack_over_bound", d);
        within_bounds = 0;
    }
}

/* Paints, runs `call`, reports its stack against `bound`. */
#define STACK(name, bound, call) \
    do {                         \
        paint();                 \
        (void)(call);            \
        stack_report(name, bound); \
    } while (0)

/* ---- fixture ---- */
#define MAX_N 16u
#define MEAS_VALUES 12u
#define CMD_VALUES 12u
#define SEGMENTS 4u

static comanip_controller_f_t ctl_f;
static comanip_controller_t ctl_d;
static comanip_fleet_f_t fleet_f;
static comanip_fleet_t fleet_d;
static comanip_robot_controller_f_t robot_f;
static comanip_robot_controller_t robot_d;
static comanip_robot_setup_f_t setup_f;
static comanip_robot_setup_t setup_d;
static uint8_t rec[8u + 8u + MAX_N * (8u * MEAS_VALUES + 8u + 8u * CMD_VALUES)];
static comanip_measurement_f_t meas_f[MAX_N];
static comanip_measurement_t meas_d[MAX_N];
static comanip_command_f_t cmd_f[MAX_N];
static comanip_command_t cmd_d[MAX_N];
static uint32_t n_robots, n_steps;

static uint32_t rec_len(void) { return 16u + n_robots * (8u * MEAS_VALUES + 8u + 8u * CMD_VALUES); }

/* The measurements of the record in `rec` into both flavours' arrays. */
static void unpack_measurements(void)
{
    uint32_t r, i, j;
    for (r = 0; r < n_robots; ++r) {
        const uint8_t *p = rec + 16u + 8u * MEAS_VALUES * r;
        meas_f[r].timestamp = meas_d[r].timestamp = get_f64(p);
        for (i = 0; i < 3; ++i) {
            meas_d[r].pose[i] = get_f64(p + 8 + 8 * i);
            meas_f[r].pose[i] = (float)meas_d[r].pose[i];
        }
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 4; ++j) {
                meas_d[r].q[i][j] = get_f64(p + 32 + 8 * (4 * i + j));
                meas_f[r].q[i][j] = (float)meas_d[r].q[i][j];
            }
    }
}

/* 1 if the float commands and flags equal the record's expected ones. */
static int same_as_expected(void)
{
    const uint8_t *flags = rec + 16u + 8u * MEAS_VALUES * n_robots;
    const uint8_t *c = flags + 8u * n_robots;
    uint32_t got[MAX_N];
    uint32_t r, i, j;
    if (comanip_get_robot_flags_f(&ctl_f, got, n_robots) != COMANIP_OK) return 0;
    for (r = 0; r < n_robots; ++r, c += 8u * CMD_VALUES) {
        const comanip_command_f_t *k = &cmd_f[r];
        int same = (double)k->u == get_f64(c) && (double)k->u_lat == get_f64(c + 8) &&
                   (double)k->omega == get_f64(c + 16) && (double)k->delta == get_f64(c + 24) &&
                   got[r] == get_u32(flags + 8u * r);
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 4; ++j) same = same && (double)k->dq[i][j] == get_f64(c + 32 + 8 * (4 * i + j));
        if (!same) return 0;
    }
    return 1;
}

/* The battery through the float flavour: timed, compared. 1 on success. */
static int battery_float(int32_t fd)
{
    uint64_t sum[SEGMENTS] = {0}, base = 0;
    uint32_t cnt[SEGMENTS] = {0}, lo[SEGMENTS], hi[SEGMENTS] = {0};
    uint32_t k, s, mismatches = 0;
    int ok = 1;
    static const char *const names[SEGMENTS] = {"seg0_", "seg1_", "seg2_", "seg3_"};
    for (s = 0; s < SEGMENTS; ++s) lo[s] = 0xFFFFFFFFu;
    paint();
    for (k = 0; ok && k < n_steps; ++k) {
        uint32_t seg, want, a, b, d;
        comanip_status st;
        if (!file_read(fd, rec, rec_len())) {
            ok = 0;
            break;
        }
        seg = get_u32(rec);
        want = get_u32(rec + 4);
        unpack_measurements();
        a = now();
        b = now();
        base += elapsed(a, b);
        a = now();
        st = comanip_step_f(&ctl_f, get_f64(rec + 8), meas_f, n_robots, cmd_f, n_robots);
        b = now();
        d = elapsed(a, b);
        if (seg < SEGMENTS) {
            sum[seg] += d;
            ++cnt[seg];
            if (d < lo[seg]) lo[seg] = d;
            if (d > hi[seg]) hi[seg] = d;
        }
        if ((uint32_t)st != want || (st == COMANIP_OK && !same_as_expected())) ++mismatches;
        if (st != COMANIP_OK && comanip_rearm_f(&ctl_f) != COMANIP_OK) ok = 0;
    }
    stack_report("step_f", COMANIP_STACK_STEP_F);
    for (s = 0; s < SEGMENTS; ++s) {
        char key[16];
        strcpy(key, names[s]);
        strcat(key, "steps");
        out_kv(key, cnt[s]);
        strcpy(key, names[s]);
        strcat(key, "sum");
        out_kv(key, sum[s]);
        strcpy(key, names[s]);
        strcat(key, "min");
        out_kv(key, cnt[s] ? lo[s] : 0u);
        strcpy(key, names[s]);
        strcat(key, "max");
        out_kv(key, hi[s]);
    }
    out_kv("ticks_base", n_steps ? base / n_steps : 0u);
    out_kv("mismatches", mismatches);
    return ok && k == n_steps && mismatches == 0;
}

/* The battery through the double flavour: statuses only (its commands are the f64
 * law's), for the step's stack. 1 on success. */
static int battery_double(int32_t fd)
{
    uint32_t k;
    int ok = 1;
    paint();
    for (k = 0; ok && k < n_steps; ++k) {
        comanip_status st;
        uint32_t want;
        if (!file_read(fd, rec, rec_len())) return 0;
        want = get_u32(rec + 4);
        unpack_measurements();
        st = comanip_step(&ctl_d, get_f64(rec + 8), meas_d, n_robots, cmd_d, n_robots);
        /* an input error is the same in both flavours; the law may differ */
        if (want != COMANIP_OK && (uint32_t)st != want) ok = 0;
        if (st != COMANIP_OK && comanip_rearm(&ctl_d) != COMANIP_OK) ok = 0;
    }
    stack_report("step", COMANIP_STACK_STEP);
    return ok;
}

/* Opens the fixture and reads its header. */
static int32_t open_fixture(void)
{
    uint8_t head[16];
    int32_t fd = file_open("fleet.bin");
    if (fd < 0 || !file_read(fd, head, 16) || memcmp(head, "CMFF", 4) != 0 || get_u32(head + 12) != 32u)
        return -1;
    n_robots = get_u32(head + 4);
    n_steps = get_u32(head + 8);
    return n_robots >= 1u && n_robots <= MAX_N ? fd : -1;
}

/* The small entry points of the fleet API, after the battery (the controllers hold
 * the battery's last output). */
static void small_fleet_calls(void)
{
    float vf[3u * 2u * MAX_N], lf;
    double vd[3u * 2u * MAX_N], ld;
    uint32_t fl[MAX_N];
    const size_t nz = sizeof vf / sizeof vf[0];
    STACK("fleet_defaults_f", COMANIP_STACK_SMALL_F, comanip_fleet_defaults_f(&fleet_f));
    STACK("fleet_defaults", COMANIP_STACK_SMALL, comanip_fleet_defaults(&fleet_d));
    STACK("arm_defaults_f", COMANIP_STACK_SMALL_F, comanip_arm_defaults_f(&fleet_f.robots[0].arms[0]));
    STACK("arm_defaults", COMANIP_STACK_SMALL, comanip_arm_defaults(&fleet_d.robots[0].arms[0]));
    STACK("status_str", COMANIP_STACK_SMALL, comanip_status_str(COMANIP_HALTED));
    STACK("set_trajectory_start_f", COMANIP_STACK_SMALL_F, comanip_set_trajectory_start_f(&ctl_f, 0.0));
    STACK("set_trajectory_start", COMANIP_STACK_SMALL, comanip_set_trajectory_start(&ctl_d, 0.0));
    STACK("set_jump_limits_f", COMANIP_STACK_SMALL_F, comanip_set_jump_limits_f(&ctl_f, 1.0f, 1.0f));
    STACK("set_jump_limits", COMANIP_STACK_SMALL, comanip_set_jump_limits(&ctl_d, 1.0, 1.0));
    STACK("halt_reason_f", COMANIP_STACK_SMALL_F, comanip_halt_reason_f(&ctl_f));
    STACK("halt_reason", COMANIP_STACK_SMALL, comanip_halt_reason(&ctl_d));
    STACK("n_zeta_f", COMANIP_STACK_SMALL_F, comanip_n_zeta_f(&ctl_f));
    STACK("n_zeta", COMANIP_STACK_SMALL, comanip_n_zeta(&ctl_d));
    STACK("get_zeta_f", COMANIP_STACK_SMALL_F, comanip_get_zeta_f(&ctl_f, vf, nz));
    STACK("get_zeta", COMANIP_STACK_SMALL, comanip_get_zeta(&ctl_d, vd, nz));
    STACK("get_zeta_d_f", COMANIP_STACK_SMALL_F, comanip_get_zeta_d_f(&ctl_f, vf, nz));
    STACK("get_zeta_d", COMANIP_STACK_SMALL, comanip_get_zeta_d(&ctl_d, vd, nz));
    STACK("get_error_f", COMANIP_STACK_SMALL_F, comanip_get_error_f(&ctl_f, vf, nz));
    STACK("get_error", COMANIP_STACK_SMALL, comanip_get_error(&ctl_d, vd, nz));
    STACK("get_ee_f", COMANIP_STACK_SMALL_F, comanip_get_ee_f(&ctl_f, vf, nz));
    STACK("get_ee", COMANIP_STACK_SMALL, comanip_get_ee(&ctl_d, vd, nz));
    STACK("get_lyapunov_f", COMANIP_STACK_SMALL_F, comanip_get_lyapunov_f(&ctl_f, &lf));
    STACK("get_lyapunov", COMANIP_STACK_SMALL, comanip_get_lyapunov(&ctl_d, &ld));
    STACK("get_flags_f", COMANIP_STACK_SMALL_F, comanip_get_flags_f(&ctl_f, fl));
    STACK("get_flags", COMANIP_STACK_SMALL, comanip_get_flags(&ctl_d, fl));
    STACK("get_robot_flags_f", COMANIP_STACK_SMALL_F, comanip_get_robot_flags_f(&ctl_f, fl, MAX_N));
    STACK("get_robot_flags", COMANIP_STACK_SMALL, comanip_get_robot_flags(&ctl_d, fl, MAX_N));
    STACK("rearm_f", COMANIP_STACK_SMALL_F, comanip_rearm_f(&ctl_f));
    STACK("rearm", COMANIP_STACK_SMALL, comanip_rearm(&ctl_d));
}

/* comanip_step_external[_f] once each: the controllers re-initialised for the
 * fleet with trajectory EXTERNAL, the reference the last ones held (its rate 0). */
static int external_steps(void)
{
    float zf[3u * 2u * MAX_N], zf_dot[3u * 2u * MAX_N] = {0};
    double zd[3u * 2u * MAX_N], zd_dot[3u * 2u * MAX_N] = {0};
    const size_t nz = comanip_n_zeta_f(&ctl_f);
    const double t = meas_d[0].timestamp;
    int ok = comanip_get_zeta_d_f(&ctl_f, zf, nz) == COMANIP_OK &&
             comanip_get_zeta_d(&ctl_d, zd, nz) == COMANIP_OK;
    fleet_setup_f(&fleet_f);
    fleet_setup_d(&fleet_d);
    fleet_f.trajectory.kind = COMANIP_TRAJECTORY_EXTERNAL;
    fleet_d.trajectory.kind = COMANIP_TRAJECTORY_EXTERNAL;
    ok = ok && comanip_init_f(&ctl_f, sizeof ctl_f, &fleet_f) == COMANIP_OK &&
         comanip_init(&ctl_d, sizeof ctl_d, &fleet_d) == COMANIP_OK;
    STACK("step_external_f", COMANIP_STACK_STEP_F,
          ok &= comanip_step_external_f(&ctl_f, t, meas_f, n_robots, zf, zf_dot, nz, cmd_f, n_robots) ==
                COMANIP_OK);
    STACK("step_external", COMANIP_STACK_STEP,
          ok &= comanip_step_external(&ctl_d, t, meas_d, n_robots, zd, zd_dot, nz, cmd_d, n_robots) ==
                COMANIP_OK);
    return ok;
}

/* Every entry point of the robot-MCU API once, robot 0 of the fleet, with the
 * reference message the host's coordinator made for it from the first record. */
static int robot_calls(void)
{
    uint8_t report[COMANIP_REPORT_LEN];
    uint32_t fl;
    float age_f;
    double age;
    int ok = 1;
    const double t = meas_d[0].timestamp;
    fleet_setup_f(&fleet_f); /* small_fleet_calls reset them to the defaults */
    fleet_setup_d(&fleet_d);
    STACK("robot_setup_defaults_f", COMANIP_STACK_SMALL_F, comanip_robot_setup_defaults_f(&setup_f));
    STACK("robot_setup_defaults", COMANIP_STACK_SMALL, comanip_robot_setup_defaults(&setup_d));
    STACK("robot_setup_from_fleet_f", COMANIP_STACK_SMALL_F,
          ok &= comanip_robot_setup_from_fleet_f(&setup_f, &fleet_f, 0u) == COMANIP_OK);
    STACK("robot_setup_from_fleet", COMANIP_STACK_SMALL,
          ok &= comanip_robot_setup_from_fleet(&setup_d, &fleet_d, 0u) == COMANIP_OK);
    STACK("robot_init_f", COMANIP_STACK_ROBOT_INIT_F,
          ok &= comanip_robot_init_f(&robot_f, sizeof robot_f, &setup_f) == COMANIP_OK);
    STACK("robot_init", COMANIP_STACK_ROBOT_INIT,
          ok &= comanip_robot_init(&robot_d, sizeof robot_d, &setup_d) == COMANIP_OK);
    STACK("robot_step_f", COMANIP_STACK_ROBOT_STEP_F,
          ok &= comanip_robot_step_f(&robot_f, t, &meas_f[0], robot_message, sizeof robot_message,
                                     &cmd_f[0]) == COMANIP_OK);
    STACK("robot_step", COMANIP_STACK_ROBOT_STEP,
          ok &= comanip_robot_step(&robot_d, t, &meas_d[0], robot_message, sizeof robot_message,
                                   &cmd_d[0]) == COMANIP_OK);
    STACK("robot_report_f", COMANIP_STACK_SMALL_F,
          ok &= comanip_robot_report_f(&robot_f, report, sizeof report) == COMANIP_OK);
    STACK("robot_report", COMANIP_STACK_SMALL,
          ok &= comanip_robot_report(&robot_d, report, sizeof report) == COMANIP_OK);
    STACK("robot_get_flags_f", COMANIP_STACK_SMALL_F, comanip_robot_get_flags_f(&robot_f, &fl));
    STACK("robot_get_flags", COMANIP_STACK_SMALL, comanip_robot_get_flags(&robot_d, &fl));
    STACK("robot_get_reference_age_f", COMANIP_STACK_SMALL_F,
          comanip_robot_get_reference_age_f(&robot_f, &age_f));
    STACK("robot_get_reference_age", COMANIP_STACK_SMALL,
          comanip_robot_get_reference_age(&robot_d, &age));
    STACK("robot_halt_reason_f", COMANIP_STACK_SMALL_F, comanip_robot_halt_reason_f(&robot_f));
    STACK("robot_halt_reason", COMANIP_STACK_SMALL, comanip_robot_halt_reason(&robot_d));
    STACK("robot_rearm_f", COMANIP_STACK_SMALL_F, comanip_robot_rearm_f(&robot_f));
    STACK("robot_rearm", COMANIP_STACK_SMALL, comanip_robot_rearm(&robot_d));
    return ok;
}

int main(void)
{
    int ok = 1;
    int32_t fd;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enable, core clock */

    fleet_setup_f(&fleet_f);
    fleet_setup_d(&fleet_d);
    STACK("init_f", COMANIP_STACK_INIT_F, ok &= comanip_init_f(&ctl_f, sizeof ctl_f, &fleet_f) == COMANIP_OK);
    STACK("init", COMANIP_STACK_INIT, ok &= comanip_init(&ctl_d, sizeof ctl_d, &fleet_d) == COMANIP_OK);

    fd = open_fixture();
    ok = ok && fd >= 0 && battery_float(fd);
    if (fd >= 0) file_close(fd);
    fd = open_fixture();
    ok = ok && fd >= 0 && battery_double(fd);
    if (fd >= 0) {
        file_close(fd);
        fd = open_fixture();
        ok = ok && fd >= 0 && file_read(fd, rec, rec_len());
        unpack_measurements();
        if (fd >= 0) file_close(fd);
    }
    ok = ok && external_steps();
    small_fleet_calls();
    ok = ok && robot_calls();
    out_kv("storage_f", sizeof ctl_f);
    out_kv("storage_d", sizeof ctl_d);
    out(ok && within_bounds ? "status ok\n" : "status fail\n");
    return ok && within_bounds ? 0 : 1;
}
