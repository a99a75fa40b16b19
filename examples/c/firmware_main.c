/* firmware_main.c — the minimal shape of a robot-fleet firmware using the comanip
 * C API (float flavour: single-precision FPU MCUs such as Cortex-M4F).
 *
 *  - the fleet is described by plain C structs (no file parsing on the MCU);
 *  - the controller lives in static storage (no heap);
 *  - every control period: read the measurements with their timestamps, step,
 *    apply the commands. Any error already zeroed the commands (stopped robots) and
 *    latched the controller HALTED; the firmware decides when to re-arm.
 *
 * The board_* functions are the hardware interface. Built with
 * -DCOMANIP_BOARD_EXTERNAL they come from the board support code; otherwise
 * (as `cargo xtask test` builds it on the host) simple stand-ins below simulate two
 * robots and print a summary.
 *
 * MCU build (sketch): cargo build -p comanip-capi --release \
 *     --target thumbv7em-none-eabihf --no-default-features --features all-shapes
 *   arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
 *     -DCOMANIP_BOARD_EXTERNAL -Ic-api/include firmware_main.c board.c \
 *     target/thumbv7em-none-eabihf/release/libcomanip_capi.a -lm ...
 */
#include "comanip.h"

#include <string.h>

#define N_ROBOTS 2u
#define PERIOD_S 0.01f

/* Hardware interface. */
double board_time(void); /* s, monotonic (e.g. a 64-bit microsecond counter * 1e-6) */
void board_read(comanip_measurement_f_t *meas, unsigned n);       /* with timestamps */
void board_apply(const comanip_command_f_t *cmd, unsigned n);     /* velocity setpoints */
void board_wait_period(void);                                     /* until the next tick */
void board_report(comanip_status s, unsigned long tick);          /* log / LED */
int board_running(void);

static comanip_controller_f_t controller; /* static storage: no allocation */

/* Two single-arm robots (unicycle + omnidirectional) carrying a bar on a circle. */
static void describe_fleet(comanip_fleet_f_t *f)
{
    unsigned i;
    comanip_fleet_defaults_f(f); /* gains, robust mode, 0.1 s watchdog */
    f->n_robots = N_ROBOTS;
    for (i = 0; i < N_ROBOTS; ++i) {
        comanip_robot_f_t *r = &f->robots[i];
        comanip_arm_f_t *a = &r->arms[0];
        static const float links[4] = {0.10f, 0.35f, 0.30f, 0.10f};
        static const float q0[4] = {0.0f, 0.6f, -0.9f, 0.3f};
        r->platform = i == 0 ? COMANIP_PLATFORM_UNICYCLE : COMANIP_PLATFORM_OMNIDIRECTIONAL;
        r->n_arms = 1;
        r->height = 0.30f;
        r->pose0[0] = 0.0f;
        r->pose0[1] = i == 0 ? -0.6f : 0.6f;
        r->pose0[2] = 1.5708f;
        a->mount[0] = 0.2f;
        a->mount[1] = 0.0f;
        memcpy(a->links, links, sizeof links);
        memcpy(a->q0, q0, sizeof q0);
        comanip_arm_defaults_f(a); /* nominal posture = q0 */
    }
    f->formation.shape[0][0] = 1.2f;    /* bar length d, m */
    f->formation.shape[0][1] = 1.5708f; /* across the path */
    f->trajectory.kind = COMANIP_TRAJECTORY_CIRCLE;
    f->trajectory.center[2] = 0.55f;
    f->trajectory.radius = 2.0f;
    f->trajectory.period = 60.0f;
}

int main(void)
{
    comanip_fleet_f_t fleet;
    comanip_measurement_f_t meas[N_ROBOTS];
    comanip_command_f_t cmd[N_ROBOTS];
    unsigned long tick = 0;
    comanip_status s;

    describe_fleet(&fleet);
    s = comanip_init_f(&controller, sizeof controller, &fleet);
    if (s == COMANIP_OK) /* the trajectory starts now, whatever the uptime */
        s = comanip_set_trajectory_start_f(&controller, board_time());
    if (s == COMANIP_OK) /* a pose estimate never moves 0.2 m or 0.5 rad in one period */
        s = comanip_set_jump_limits_f(&controller, 0.2f, 0.5f);
    if (s != COMANIP_OK) {
        board_report(s, 0);
        return 1; /* configuration error: never drive */
    }
    while (board_running()) {
        board_read(meas, N_ROBOTS);
        s = comanip_step_f(&controller, board_time(), meas, N_ROBOTS, cmd, N_ROBOTS);
        board_apply(cmd, N_ROBOTS); /* zeros whenever s != COMANIP_OK */
        if (s != COMANIP_OK) {
            board_report(s, tick);
            /* Policy example: re-arm only after the cause is gone (here: a fresh
             * measurement next period). A real firmware might wait for an operator. */
            if (s == COMANIP_HALTED && comanip_halt_reason_f(&controller) ==
                                           COMANIP_STALE_MEASUREMENT)
                comanip_rearm_f(&controller);
        }
        board_wait_period();
        ++tick;
    }
    board_report(COMANIP_OK, tick);
    return 0;
}

#ifndef COMANIP_BOARD_EXTERNAL
/* Host stand-ins: two simulated robots (Euler integration), a sensor dropout at
 * tick 1000 that trips the watchdog, and a summary on stdout. */
#include <math.h>
#include <stdio.h>

static comanip_measurement_f_t sim[N_ROBOTS];
static unsigned long sim_tick;
static unsigned long halts;

double board_time(void) { return (double)sim_tick * 0.01; }

void board_read(comanip_measurement_f_t *m, unsigned n)
{
    static int started;
    unsigned i;
    if (!started) {
        comanip_fleet_f_t f;
        describe_fleet(&f);
        memset(sim, 0, sizeof sim);
        for (i = 0; i < N_ROBOTS; ++i) {
            memcpy(sim[i].pose, f.robots[i].pose0, sizeof sim[i].pose);
            memcpy(sim[i].q[0], f.robots[i].arms[0].q0, sizeof sim[i].q[0]);
        }
        started = 1;
    }
    for (i = 0; i < n; ++i) {
        /* Sensor dropout for 20 ticks: the timestamps stop advancing. */
        if (sim_tick < 1000 || sim_tick >= 1020) sim[i].timestamp = board_time();
        m[i] = sim[i];
    }
}

void board_apply(const comanip_command_f_t *c, unsigned n)
{
    unsigned i, k;
    for (i = 0; i < n; ++i) {
        float psi = sim[i].pose[2];
        sim[i].pose[0] += PERIOD_S * (c[i].u * cosf(psi) - c[i].u_lat * sinf(psi));
        sim[i].pose[1] += PERIOD_S * (c[i].u * sinf(psi) + c[i].u_lat * cosf(psi));
        sim[i].pose[2] += PERIOD_S * c[i].omega;
        for (k = 0; k < 4; ++k) sim[i].q[0][k] += PERIOD_S * c[i].dq[0][k];
    }
}

void board_wait_period(void) { ++sim_tick; }

int board_running(void) { return sim_tick < 6000; }

void board_report(comanip_status s, unsigned long tick)
{
    if (s != COMANIP_OK) {
        ++halts;
        if (halts <= 3) printf("tick %lu: %s\n", tick, comanip_status_str(s));
        return;
    }
    {
        float v = -1.0f;
        comanip_get_lyapunov_f(&controller, &v);
        printf("firmware_main: %lu ticks, %lu error periods (sensor dropout), final V = %.3g\n",
               tick, halts, (double)v);
    }
}
#endif
