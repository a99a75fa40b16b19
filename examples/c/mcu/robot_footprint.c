/* robot_footprint.c — one robot's controller through the robot-MCU C API (float
 * flavour) on QEMU's Cortex-M4F board mps2-an386: `cargo xtask footprint` builds it
 * with the thumbv7em-none-eabihf staticlib and runs it once per robot of the fleet.
 *
 * Input (semihosting, from the host's working directory): `robot.bin`, the fixture
 * xtask/src/capi_robot.rs writes for that robot from a native Rust decentralized
 * run (every step's measurement, the reference message received, the Rust
 * RobotController<f32>'s command and flags). Each step is replayed through
 * comanip_robot_step_f and its command and flags compared bit for bit.
 *
 * Output (semihosting, `key value` lines): steps, mismatches (commands or flags that
 * differ from the host's), ticks_step / ticks_step_max (SysTick ticks summed over the
 * steps / worst step, around comanip_robot_step_f only, message decoding included),
 * ticks_report (comanip_robot_report_f, summed), ticks_base (empty timed region,
 * summed), stack_init / stack_step (worst stack depth below main's frame, bytes, by
 * painting: during init with the setup on the stack / during the steps), storage
 * (sizeof the controller storage), status ok|fail (fail too when a stack depth
 * exceeds the header's COMANIP_STACK_ROBOT_*_F bound). Under `-icount shift=0` SysTick
 * ticks every 40 instructions (25 MHz core clock). */
#include "comanip.h"
#include "robot_setup.h" /* generated: robot_setup(comanip_robot_setup_f_t *) */
#include "qemu_harness.h"

#include <stdint.h>
#include <string.h>

/* ---- fixture records ---- */
#define REC_LEN (8u * 13u + 8u + COMANIP_REFERENCE_LEN + 8u * 12u)

static comanip_robot_controller_f_t ctl; /* the controller: static storage */
static uint8_t rec[REC_LEN];

static __attribute__((noinline)) comanip_status init_robot(void)
{
    comanip_robot_setup_f_t s;
    comanip_robot_setup_defaults_f(&s);
    robot_setup(&s);
    return comanip_robot_init_f(&ctl, sizeof ctl, &s);
}

int main(void)
{
    uint8_t head[16];
    int32_t fd = file_open("robot.bin");
    uint32_t steps, k, mismatches = 0, stack_init, stack_step, worst = 0;
    uint64_t t_step = 0, t_report = 0, t_base = 0;
    int ok = fd >= 0 && file_read(fd, head, 16) && memcmp(head, "CMRF", 4) == 0 &&
             get_u32(head + 12) == 32u;
    if (!ok) {
        out("status fail\n");
        return 1;
    }
    steps = get_u32(head + 8);
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enable, core clock */

    paint();
    ok = init_robot() == COMANIP_OK;
    stack_init = stack_depth();
    paint();
    for (k = 0; ok && k < steps; ++k) {
        comanip_measurement_f_t m;
        comanip_command_f_t c;
        uint8_t report[COMANIP_REPORT_LEN];
        uint32_t flags = 0, len, a, b, d;
        const uint8_t *p = rec + 8;
        int i, j;
        float t;
        if (!file_read(fd, rec, REC_LEN)) {
            ok = 0;
            break;
        }
        t = (float)get_f64(rec);
        m.timestamp = (float)get_f64(p);
        for (i = 0; i < 3; ++i) m.pose[i] = (float)get_f64(p + 8 + 8 * i);
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 4; ++j) m.q[i][j] = (float)get_f64(p + 32 + 8 * (4 * i + j));
        p = rec + 8 * 13;
        len = get_u32(p);
        a = now();
        b = now();
        t_base += elapsed(a, b);
        a = now();
        ok = comanip_robot_step_f(&ctl, t, &m, len ? p + 8 : NULL, len, &c) == COMANIP_OK;
        b = now();
        d = elapsed(a, b);
        t_step += d;
        if (d > worst) worst = d;
        a = now();
        ok = ok && comanip_robot_report_f(&ctl, report, sizeof report) == COMANIP_OK;
        b = now();
        t_report += elapsed(a, b);
        ok = ok && comanip_robot_get_flags_f(&ctl, &flags) == COMANIP_OK;
        p += 8 + COMANIP_REFERENCE_LEN;
        {
            int same = (double)c.u == get_f64(p) && (double)c.u_lat == get_f64(p + 8) &&
                       (double)c.omega == get_f64(p + 16) && (double)c.delta == get_f64(p + 24);
            for (i = 0; i < 2; ++i)
                for (j = 0; j < 4; ++j)
                    same = same && (double)c.dq[i][j] == get_f64(p + 32 + 8 * (4 * i + j));
            if (!same || flags != get_u32(rec + 8 * 13 + 4)) ++mismatches;
        }
    }
    out_kv("steps", k);
    out_kv("mismatches", mismatches);
    out_kv("ticks_step", t_step);
    out_kv("ticks_step_max", worst);
    out_kv("ticks_report", t_report);
    out_kv("ticks_base", t_base);
    stack_step = stack_depth();
    out_kv("stack_init", stack_init);
    out_kv("stack_step", stack_step);
    out_kv("storage", sizeof ctl);
    /* the header's bounds hold */
    ok = ok && stack_init <= COMANIP_STACK_ROBOT_INIT_F && stack_step <= COMANIP_STACK_ROBOT_STEP_F;
    out(ok && k == steps && mismatches == 0 ? "status ok\n" : "status fail\n");
    return ok ? 0 : 1;
}
