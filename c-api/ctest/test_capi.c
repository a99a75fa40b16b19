/* C test of the comanip C API: every status code a C caller can meet, the
 * safe-stop latch (zero commands until re-armed), the watchdog, getters and
 * both flavours. Built and run by `cargo xtask test` (also under valgrind).
 * Exit status 0 when every check passed. */
#include "comanip.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#define N 2

static comanip_controller_t ctl;
static comanip_controller_f_t ctl_f;

/* Two single-arm robots (unicycle + omnidirectional) carrying a bar on a circle. */
static void make_fleet(comanip_fleet_t *f)
{
    int i;
    comanip_fleet_defaults(f);
    f->n_robots = N;
    for (i = 0; i < N; ++i) {
        comanip_robot_t *r = &f->robots[i];
        comanip_arm_t *a = &r->arms[0];
        r->platform = i == 0 ? COMANIP_PLATFORM_UNICYCLE : COMANIP_PLATFORM_OMNIDIRECTIONAL;
        r->n_arms = 1;
        r->height = 0.3;
        r->pose0[0] = 0.0;
        r->pose0[1] = i == 0 ? -0.6 : 0.6;
        r->pose0[2] = 1.5708;
        a->mount[0] = 0.2;
        a->mount[1] = 0.0;
        a->links[0] = 0.10;
        a->links[1] = 0.35;
        a->links[2] = 0.30;
        a->links[3] = 0.10;
        a->q0[0] = 0.0;
        a->q0[1] = 0.6;
        a->q0[2] = -0.9;
        a->q0[3] = 0.3;
        comanip_arm_defaults(a);
    }
    f->formation.shape[0][0] = 1.2;
    f->formation.shape[0][1] = 1.5708;
    f->formation.shape[0][2] = 0.0;
    f->trajectory.kind = COMANIP_TRAJECTORY_CIRCLE;
    f->trajectory.center[2] = 0.55;
    f->trajectory.radius = 2.0;
    f->trajectory.period = 60.0;
}

/* Measurements at the fleet's initial state, taken at `ts`. */
static void measure(const comanip_fleet_t *f, double ts, comanip_measurement_t *m)
{
    int i;
    memset(m, 0, sizeof(*m) * N);
    for (i = 0; i < N; ++i) {
        m[i].timestamp = ts;
        memcpy(m[i].pose, f->robots[i].pose0, sizeof m[i].pose);
        memcpy(m[i].q[0], f->robots[i].arms[0].q0, sizeof m[i].q[0]);
    }
}

static void poison(comanip_command_t *c, int n)
{
    int i, k;
    for (i = 0; i < n; ++i) {
        double *p = &c[i].u;
        for (k = 0; k < (int)(sizeof(comanip_command_t) / sizeof(double)); ++k) p[k] = 123.0;
    }
}

static int all_zero(const comanip_command_t *c, int n)
{
    int i, k;
    for (i = 0; i < n; ++i) {
        const double *p = &c[i].u;
        for (k = 0; k < (int)(sizeof(comanip_command_t) / sizeof(double)); ++k)
            if (p[k] != 0.0) return 0;
    }
    return 1;
}

static int any_nonzero(const comanip_command_t *c, int n) { return !all_zero(c, n); }

/* Expects `init` to refuse a fleet modified by the caller with `code`. */
#define EXPECT_INIT(modify, code)                                                      \
    do {                                                                               \
        comanip_fleet_t g_;                                                            \
        comanip_fleet_t *f = &g_;                                                      \
        make_fleet(f);                                                                 \
        modify;                                                                        \
        EXPECT(comanip_init(&ctl, sizeof ctl, f), code);                              \
    } while (0)

/* Every refused init, on a controller that was armed before, leaves it uninitialised. */
static void expect_init_disarms(comanip_status got, comanip_status code,
                                const comanip_fleet_t *f, comanip_measurement_t *m)
{
    comanip_command_t c[N];
    ++checks;
    if (got >= 0 && got < 64) seen[got] = 1;
    if (got != code) {
        ++failures;
        fprintf(stderr, "init: got %d (%s), expected %d (%s)\n", (int)got,
                comanip_status_str(got), (int)code, comanip_status_str(code));
    }
    poison(c, N);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_NOT_INITIALIZED);
    CHECK(all_zero(c, N));
    EXPECT(comanip_halt_reason(&ctl), COMANIP_NOT_INITIALIZED);
    EXPECT(comanip_init(&ctl, sizeof ctl, f), COMANIP_OK); /* armed again for the next case */
}

/* Storage size and alignment: an error status, never a write past the buffer. */
static void test_init_storage(const comanip_fleet_t *f, comanip_measurement_t *m)
{
    static comanip_controller_t big; /* aligned storage to carve misaligned views from */
    comanip_command_t c[N];
    unsigned char *tiny;
    comanip_controller_t *small;
    size_t off;

    /* An armed controller: NULL fleet, short size and bad fleets all disarm it. */
    EXPECT(comanip_init(&ctl, sizeof ctl, f), COMANIP_OK);
    expect_init_disarms(comanip_init(&ctl, sizeof ctl, NULL), COMANIP_NULL_POINTER, f, m);
    expect_init_disarms(comanip_init(&ctl, sizeof ctl - 1, f), COMANIP_BAD_STORAGE_SIZE, f, m);
    expect_init_disarms(comanip_init(&ctl, 4, f), COMANIP_BAD_STORAGE_SIZE, f, m);
    {
        comanip_fleet_t g = *f;
        g.n_robots = 0;
        expect_init_disarms(comanip_init(&ctl, sizeof ctl, &g), COMANIP_NO_ROBOTS, f, m);
    }
    /* Sizes 0..3: nothing can be written, not even the mark (valgrind checks it). */
    EXPECT(comanip_init(&ctl, 0, f), COMANIP_BAD_STORAGE_SIZE);
    tiny = (unsigned char *)malloc(1);
    CHECK(tiny != NULL);
    EXPECT(comanip_init((comanip_controller_t *)(void *)tiny, 1, f), COMANIP_BAD_STORAGE_SIZE);
    free(tiny);
    /* A heap buffer one byte short: refused, no write past it (valgrind checks it). */
    small = (comanip_controller_t *)malloc(sizeof(comanip_controller_t) - 1);
    CHECK(small != NULL);
    EXPECT(comanip_init(small, sizeof(comanip_controller_t) - 1, f), COMANIP_BAD_STORAGE_SIZE);
    poison(c, N);
    EXPECT(comanip_step(small, 0.0, m, N, c, N), COMANIP_NOT_INITIALIZED);
    CHECK(all_zero(c, N));
    free(small);
    /* Every misaligned address is refused by init and by every other call. */
    EXPECT(comanip_init(&big, sizeof big, f), COMANIP_OK);
    for (off = 1; off < COMANIP_STORAGE_ALIGN; ++off) {
        comanip_controller_t *mis = (comanip_controller_t *)(void *)((unsigned char *)&big + off);
        comanip_controller_f_t *mis_f = (comanip_controller_f_t *)(void *)mis;
        EXPECT(comanip_init(mis, sizeof big - off, f), COMANIP_BAD_ALIGNMENT);
        poison(c, N);
        EXPECT(comanip_step(mis, 0.0, m, N, c, N), COMANIP_BAD_ALIGNMENT);
        CHECK(all_zero(c, N));
        EXPECT(comanip_rearm(mis), COMANIP_BAD_ALIGNMENT);
        EXPECT(comanip_halt_reason(mis), COMANIP_BAD_ALIGNMENT);
        CHECK(comanip_n_zeta(mis) == 0);
        EXPECT(comanip_rearm_f(mis_f), COMANIP_BAD_ALIGNMENT);
    }
    /* The misaligned inits wrote their mark over big's first bytes: not armed any more. */
    EXPECT(comanip_halt_reason(&big), COMANIP_NOT_INITIALIZED);
    EXPECT(comanip_init(&big, sizeof big, f), COMANIP_OK);
    EXPECT(comanip_halt_reason(&big), COMANIP_OK);
}

static void test_init(void)
{
    comanip_fleet_t f;
    comanip_measurement_t m[N];
    comanip_command_t c[N];
    int i;

    make_fleet(&f);
    EXPECT(comanip_fleet_defaults(NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_arm_defaults(NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_init(NULL, sizeof ctl, &f), COMANIP_NULL_POINTER);
    EXPECT(comanip_init(&ctl, sizeof ctl, NULL), COMANIP_NULL_POINTER);

    /* Zeroed storage is not an initialised controller. */
    memset(&ctl, 0, sizeof ctl);
    measure(&f, 0.0, m);
    poison(c, N);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_NOT_INITIALIZED);
    CHECK(all_zero(c, N));
    EXPECT(comanip_rearm(&ctl), COMANIP_NOT_INITIALIZED);
    EXPECT(comanip_halt_reason(&ctl), COMANIP_NOT_INITIALIZED);
    CHECK(comanip_n_zeta(&ctl) == 0);
    CHECK(comanip_n_zeta(NULL) == 0);

    EXPECT_INIT(f->n_robots = 0, COMANIP_NO_ROBOTS);
    EXPECT_INIT(f->n_robots = COMANIP_MAX_ROBOTS + 1, COMANIP_TOO_MANY_ROBOTS);
    EXPECT_INIT(f->robots[1].platform = 3, COMANIP_BAD_KIND);
    EXPECT_INIT(f->control.mode = 2, COMANIP_BAD_KIND);
    EXPECT_INIT(f->trajectory.kind = 5, COMANIP_BAD_KIND);
    EXPECT_INIT(f->formation.weighting = 2, COMANIP_BAD_KIND);
    EXPECT_INIT(f->formation.theta = 0xffffffffu, COMANIP_BAD_KIND);
    EXPECT_INIT(f->robots[0].n_arms = 0, COMANIP_BAD_ARM_COUNT);
    EXPECT_INIT(f->robots[0].n_arms = 3, COMANIP_BAD_ARM_COUNT);
    EXPECT_INIT(f->n_robots = 1, COMANIP_TOO_FEW_EE);
    EXPECT_INIT(
        {
            for (i = 0; i < 9; ++i) {
                f->robots[i] = f->robots[i % 2];
                f->robots[i].n_arms = 2;
                f->robots[i].arms[1] = f->robots[i].arms[0];
                f->robots[i].arms[1].mount[1] = 0.3;
            }
            f->n_robots = 9;
            for (i = 0; i < 17; ++i) f->formation.shape[i < 15 ? i : 14][0] = 1.0;
        },
        COMANIP_TOO_MANY_EE);
    EXPECT_INIT(f->robots[0].pose0[1] = NAN, COMANIP_CONFIG_NON_FINITE);
    EXPECT_INIT(f->robots[1].arms[0].q0[2] = INFINITY, COMANIP_CONFIG_NON_FINITE);
    EXPECT_INIT(f->robots[0].height = -0.1, COMANIP_BAD_HEIGHT);
    EXPECT_INIT(f->robots[0].arms[0].links[1] = -0.35, COMANIP_BAD_LINKS);
    EXPECT_INIT(f->robots[0].arms[0].reach = -1.0, COMANIP_BAD_REACH);
    EXPECT_INIT(f->robots[0].arms[0].q_min[1] = 1.0, COMANIP_BAD_LIMITS); /* above q0 */
    EXPECT_INIT(
        {
            f->robots[1].platform = COMANIP_PLATFORM_CAR_LIKE;
            f->robots[1].wheelbase = 0.0;
            f->robots[1].max_steer = 0.6;
        },
        COMANIP_BAD_WHEELBASE);
    EXPECT_INIT(
        {
            f->robots[1].platform = COMANIP_PLATFORM_CAR_LIKE;
            f->robots[1].wheelbase = 0.5;
            f->robots[1].max_steer = 1.6;
        },
        COMANIP_BAD_MAX_STEER);
    EXPECT_INIT(f->formation.shape[0][0] = 0.0, COMANIP_BAD_SHAPE);
    EXPECT_INIT(f->formation.shape[0][2] = 1.6, COMANIP_BAD_SHAPE);
    EXPECT_INIT(f->gains.k1[3] = -0.5, COMANIP_BAD_GAIN);
    EXPECT_INIT(f->gains.k4[2] = NAN, COMANIP_BAD_GAIN);
    EXPECT_INIT(f->trajectory.period = 0.0, COMANIP_BAD_TRAJECTORY);
    EXPECT_INIT(f->trajectory.radius = -1.0, COMANIP_BAD_TRAJECTORY);
    EXPECT_INIT(f->control.max_speed = 0.0, COMANIP_BAD_ROBUST);
    EXPECT_INIT(f->simulation.step = 0.0, COMANIP_BAD_SIMULATION);
    EXPECT_INIT(f->control.max_measurement_age = 0.0, COMANIP_BAD_WATCHDOG);
    EXPECT_INIT(f->control.max_measurement_age = NAN, COMANIP_BAD_WATCHDOG);
    EXPECT_INIT(f->control.max_measurement_age = INFINITY, COMANIP_OK);
    EXPECT_INIT(f->robots[0].arms[0].q_max[1] = 0.55, COMANIP_BAD_LIMITS); /* q0[1] = 0.6 */

    /* A refused init leaves the storage uninitialised. */
    EXPECT_INIT(f->n_robots = 0, COMANIP_NO_ROBOTS);
    poison(c, N);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_NOT_INITIALIZED);
    CHECK(all_zero(c, N));
    test_init_storage(&f, m);
}

/* Runs `bad` (a step call that must fail with `code`) on a freshly armed controller,
 * then checks: commands zero, latched HALTED with zero commands, halt reason, and a
 * normal step after re-arming. */
static void expect_latch(comanip_status got, comanip_status code, comanip_command_t *c,
                         int check_zero, double t_next)
{
    comanip_fleet_t f;
    comanip_measurement_t m[N];
    ++checks;
    if (got >= 0 && got < 64) seen[got] = 1;
    if (got != code) {
        ++failures;
        fprintf(stderr, "latch: got %d (%s), expected %d (%s)\n", (int)got,
                comanip_status_str(got), (int)code, comanip_status_str(code));
    }
    if (check_zero) CHECK(all_zero(c, N));
    make_fleet(&f);
    measure(&f, t_next, m);
    poison(c, N);
    EXPECT(comanip_step(&ctl, t_next, m, N, c, N), COMANIP_HALTED);
    CHECK(all_zero(c, N));
    EXPECT(comanip_halt_reason(&ctl), code);
    {
        double z[6];
        EXPECT(comanip_get_zeta(&ctl, z, 6), COMANIP_NO_DATA);
    }
    EXPECT(comanip_rearm(&ctl), COMANIP_OK);
    EXPECT(comanip_halt_reason(&ctl), COMANIP_OK);
    poison(c, N);
    EXPECT(comanip_step(&ctl, t_next, m, N, c, N), COMANIP_OK);
    CHECK(any_nonzero(c, N));
}

/* Out-of-order measurements and the plausibility limits on jumps between steps. */
static void test_order_and_jumps(const comanip_fleet_t *f)
{
    comanip_measurement_t m[N];
    comanip_command_t c[N];

    /* A measurement older than the robot's previous one; equal is fine. */
    measure(f, 4.0, m);
    EXPECT(comanip_step(&ctl, 4.0, m, N, c, N), COMANIP_OK);
    EXPECT(comanip_step(&ctl, 4.02, m, N, c, N), COMANIP_OK); /* same sample again */
    m[1].timestamp = 3.99; /* within the watchdog, but older than 4.0 */
    poison(c, N);
    expect_latch(comanip_step(&ctl, 4.04, m, N, c, N), COMANIP_OLDER_MEASUREMENT, c, 1, 4.04);

    /* Bad limits are refused, the limits stay off. */
    EXPECT(comanip_set_jump_limits(&ctl, 0.0, 0.5), COMANIP_BAD_ARGUMENT);
    EXPECT(comanip_set_jump_limits(&ctl, 0.5, NAN), COMANIP_BAD_ARGUMENT);
    EXPECT(comanip_set_jump_limits(&ctl, -1.0, 0.5), COMANIP_BAD_ARGUMENT);
    EXPECT(comanip_set_jump_limits(NULL, 0.5, 0.5), COMANIP_NULL_POINTER);
    EXPECT(comanip_set_trajectory_start(&ctl, NAN), COMANIP_BAD_ARGUMENT);
    EXPECT(comanip_set_trajectory_start(&ctl, INFINITY), COMANIP_BAD_ARGUMENT);
    EXPECT(comanip_halt_reason(&ctl), COMANIP_OK); /* setters never halt */
    measure(f, 4.1, m);
    m[0].pose[0] += 5.0; /* 5 m jump, limits off: accepted */
    EXPECT(comanip_step(&ctl, 4.1, m, N, c, N), COMANIP_OK);

    /* Limits on: 0.5 m, 0.3 rad. The first step after turning them on is not checked
     * (no earlier state is kept while they are off): still 5 m off, accepted. */
    EXPECT(comanip_set_jump_limits(&ctl, 0.5, 0.3), COMANIP_OK);
    measure(f, 4.15, m);
    m[0].pose[0] += 5.0;
    EXPECT(comanip_step(&ctl, 4.15, m, N, c, N), COMANIP_OK);
    measure(f, 4.2, m);
    poison(c, N); /* back by 5 m */
    expect_latch(comanip_step(&ctl, 4.2, m, N, c, N), COMANIP_IMPLAUSIBLE_JUMP, c, 1, 4.2);
    /* (the re-armed step at 4.2 was not checked: it is the first after rearm) */
    measure(f, 4.3, m);
    m[1].pose[0] += 0.3;
    m[1].pose[1] += 0.3; /* 0.42 m: plausible */
    m[0].q[0][2] += 0.29;
    EXPECT(comanip_step(&ctl, 4.3, m, N, c, N), COMANIP_OK);
    m[1].pose[1] += 0.4; /* 0.4 m more in y: plausible */
    m[0].timestamp = m[1].timestamp = 4.4;
    EXPECT(comanip_step(&ctl, 4.4, m, N, c, N), COMANIP_OK);
    m[0].q[0][2] -= 0.31; /* a joint by 0.31 rad */
    m[0].timestamp = m[1].timestamp = 4.5;
    poison(c, N);
    expect_latch(comanip_step(&ctl, 4.5, m, N, c, N), COMANIP_IMPLAUSIBLE_JUMP, c, 1, 4.5);
    measure(f, 4.6, m);
    m[1].pose[2] += 0.31; /* the yaw by 0.31 rad */
    poison(c, N);
    expect_latch(comanip_step(&ctl, 4.6, m, N, c, N), COMANIP_IMPLAUSIBLE_JUMP, c, 1, 4.6);
    measure(f, 4.7, m);
    m[0].pose[2] += 2.0 * 3.14159265358979 - 0.1; /* the same heading less 0.1 rad */
    EXPECT(comanip_step(&ctl, 4.7, m, N, c, N), COMANIP_OK);
    measure(f, 4.8, m);
    m[1].q[0][1] = NAN; /* a non-finite joint with the jump check on: NON_FINITE, not a jump */
    poison(c, N);
    expect_latch(comanip_step(&ctl, 4.8, m, N, c, N), COMANIP_NON_FINITE, c, 1, 4.8);
    measure(f, 4.9, m);
    m[0].pose[1] = -INFINITY;
    poison(c, N);
    expect_latch(comanip_step(&ctl, 4.9, m, N, c, N), COMANIP_NON_FINITE, c, 1, 4.9);
    EXPECT(comanip_set_jump_limits(&ctl, INFINITY, INFINITY), COMANIP_OK); /* off again */
}

static void test_step(void)
{
    comanip_fleet_t f;
    comanip_measurement_t m[N];
    comanip_command_t c[N];
    double z[COMANIP_MAX_ZETA], zd[6], e[6], ee[6], v = -1.0;
    uint32_t flags = 99;
    size_t k;

    make_fleet(&f);
    EXPECT(comanip_init(&ctl, sizeof ctl, &f), COMANIP_OK);
    EXPECT(comanip_halt_reason(&ctl), COMANIP_OK);
    CHECK(comanip_n_zeta(&ctl) == 6);
    EXPECT(comanip_get_zeta(&ctl, z, 6), COMANIP_NO_DATA);
    EXPECT(comanip_get_lyapunov(&ctl, &v), COMANIP_NO_DATA);
    CHECK(v == 0.0);

    measure(&f, 0.0, m);
    poison(c, N);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_OK);
    CHECK(any_nonzero(c, N));
    CHECK(c[0].u_lat == 0.0 && c[0].delta == 0.0); /* unicycle */
    CHECK(c[1].delta == 0.0);                      /* omnidirectional */
    EXPECT(comanip_get_zeta(&ctl, z, COMANIP_MAX_ZETA), COMANIP_OK);
    EXPECT(comanip_get_zeta_d(&ctl, zd, 6), COMANIP_OK);
    EXPECT(comanip_get_error(&ctl, e, 6), COMANIP_OK);
    EXPECT(comanip_get_ee(&ctl, ee, 6), COMANIP_OK);
    EXPECT(comanip_get_lyapunov(&ctl, &v), COMANIP_OK);
    EXPECT(comanip_get_flags(&ctl, &flags), COMANIP_OK);
    CHECK(flags < 16);
    {
        double vv = 0.0;
        for (k = 0; k < 6; ++k) vv += 0.5 * e[k] * e[k];
        CHECK(fabs(vv - v) <= 1e-12 * (1.0 + v));
        CHECK(v > 0.0); /* starts off the formation */
        CHECK(fabs(zd[0] - 2.0) < 1e-9); /* circle at t = 0: P_d = (R, 0, z) */
    }
    EXPECT(comanip_get_zeta(&ctl, z, 5), COMANIP_BUFFER_TOO_SMALL);
    EXPECT(comanip_get_zeta(&ctl, NULL, 6), COMANIP_NULL_POINTER);
    EXPECT(comanip_get_lyapunov(&ctl, NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_get_flags(NULL, &flags), COMANIP_NULL_POINTER);
    EXPECT(comanip_get_ee(NULL, ee, 6), COMANIP_NULL_POINTER);

    /* Same time again is allowed. */
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_OK);

    /* Each step error: zero commands, latched until re-armed. */
    measure(&f, 1.0, m);
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.0, NULL, N, c, N), COMANIP_NULL_POINTER, c, 1, 1.0);
    expect_latch(comanip_step(&ctl, 1.0, m, N, NULL, N), COMANIP_NULL_POINTER, c, 0, 1.0);
    poison(c, N);
    EXPECT(comanip_step(NULL, 1.0, m, N, c, N), COMANIP_NULL_POINTER);
    CHECK(all_zero(c, N));

    measure(&f, 1.0, m);
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.0, m, N - 1, c, N), COMANIP_BAD_LENGTH, c, 1, 1.0);
    poison(c, N);
    {
        comanip_status s = comanip_step(&ctl, 1.0, m, N, c, N - 1);
        CHECK(all_zero(c, N - 1) && c[N - 1].u == 123.0); /* only n_cmd entries touched */
        expect_latch(s, COMANIP_BAD_LENGTH, c, 0, 1.0);
    }

    poison(c, N);
    expect_latch(comanip_step(&ctl, NAN, m, N, c, N), COMANIP_NON_FINITE, c, 1, 1.0);
    poison(c, N);
    expect_latch(comanip_step(&ctl, INFINITY, m, N, c, N), COMANIP_NON_FINITE, c, 1, 1.0);
    m[1].pose[2] = NAN;
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.0, m, N, c, N), COMANIP_NON_FINITE, c, 1, 1.0);
    measure(&f, 1.0, m);
    m[0].q[0][3] = -INFINITY;
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.0, m, N, c, N), COMANIP_NON_FINITE, c, 1, 1.0);
    measure(&f, 1.0, m);
    m[0].q[1][3] = NAN; /* unused arm row: ignored */
    EXPECT(comanip_step(&ctl, 1.0, m, N, c, N), COMANIP_OK);
    measure(&f, NAN, m);
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.0, m, N, c, N), COMANIP_NON_FINITE, c, 1, 1.0);

    /* Watchdog: default max age 0.1 s. */
    measure(&f, 1.0, m);
    EXPECT(comanip_step(&ctl, 1.0625, m, N, c, N), COMANIP_OK); /* 62.5 ms old: ok */
    measure(&f, 1.25, m);
    m[1].timestamp = 1.1875;
    EXPECT(comanip_step(&ctl, 1.25, m, N, c, N), COMANIP_OK); /* one robot 62.5 ms old: ok */
    m[1].timestamp = 1.0;
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.25, m, N, c, N), COMANIP_STALE_MEASUREMENT, c, 1, 1.0);
    measure(&f, 1.5, m);
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.0, m, N, c, N), COMANIP_TIMESTAMP_AHEAD, c, 1, 1.0);

    /* Time going backwards (re-arming forgets the last time). */
    measure(&f, 2.0, m);
    EXPECT(comanip_step(&ctl, 2.0, m, N, c, N), COMANIP_OK);
    measure(&f, 1.5, m);
    poison(c, N);
    expect_latch(comanip_step(&ctl, 1.5, m, N, c, N), COMANIP_TIME_BACKWARDS, c, 1, 1.5);

    /* External reference given to a planned trajectory. */
    measure(&f, 2.0, m);
    poison(c, N);
    expect_latch(comanip_step_external(&ctl, 2.0, m, N, zd, zd, 6, c, N), COMANIP_REFERENCE, c,
                 1, 2.0);

    /* Formation undefined: both end-effectors at the same place. */
    measure(&f, 3.0, m);
    m[1] = m[0];
    poison(c, N);
    expect_latch(comanip_step(&ctl, 3.0, m, N, c, N), COMANIP_FORMATION_UNDEFINED, c, 1, 3.0);

    test_order_and_jumps(&f);
}

static void test_external_and_paper(void)
{
    comanip_fleet_t f;
    comanip_measurement_t m[N];
    comanip_command_t c[N];
    double zd[6] = {0.0, 0.0, 0.55, 1.2, 1.5708, 0.0}, zdd[6] = {0};

    make_fleet(&f);
    f.trajectory.kind = COMANIP_TRAJECTORY_EXTERNAL;
    EXPECT(comanip_init(&ctl, sizeof ctl, &f), COMANIP_OK);
    measure(&f, 0.0, m);
    poison(c, N);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_REFERENCE);
    CHECK(all_zero(c, N));
    EXPECT(comanip_rearm(&ctl), COMANIP_OK);
    EXPECT(comanip_step_external(&ctl, 0.0, m, N, zd, zdd, 6, c, N), COMANIP_OK);
    CHECK(any_nonzero(c, N));
    {
        double got[6];
        int k;
        EXPECT(comanip_get_zeta_d(&ctl, got, 6), COMANIP_OK);
        for (k = 0; k < 6; ++k) CHECK(got[k] == zd[k]);
    }
    poison(c, N);
    EXPECT(comanip_step_external(&ctl, 0.0, m, N, zd, zdd, 5, c, N), COMANIP_BAD_LENGTH);
    CHECK(all_zero(c, N));
    EXPECT(comanip_rearm(&ctl), COMANIP_OK);
    EXPECT(comanip_step_external(&ctl, 0.0, m, N, NULL, zdd, 6, c, N), COMANIP_NULL_POINTER);
    EXPECT(comanip_rearm(&ctl), COMANIP_OK);
    zdd[4] = NAN;
    poison(c, N);
    EXPECT(comanip_step_external(&ctl, 0.0, m, N, zd, zdd, 6, c, N), COMANIP_NON_FINITE);
    CHECK(all_zero(c, N));
    EXPECT(comanip_halt_reason(&ctl), COMANIP_NON_FINITE);

    /* Paper mode: an arm pointing straight up has a rank-2 Jacobian. */
    make_fleet(&f);
    f.control.mode = COMANIP_MODE_PAPER;
    EXPECT(comanip_init(&ctl, sizeof ctl, &f), COMANIP_OK);
    measure(&f, 0.0, m);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_OK);
    m[0].q[0][1] = 1.5707963267948966;
    m[0].q[0][2] = 0.0;
    m[0].q[0][3] = 0.0;
    poison(c, N);
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_SINGULAR);
    CHECK(all_zero(c, N));
}

/* The float flavour runs the same checks' essentials and tracks the double one. */
static void test_float(void)
{
    comanip_fleet_t f;
    comanip_fleet_f_t g;
    comanip_measurement_t m[N];
    comanip_measurement_f_t mf[N];
    comanip_command_t c[N];
    comanip_command_f_t cf[N];
    int i, k, a;

    make_fleet(&f);
    EXPECT(comanip_fleet_defaults_f(&g), COMANIP_OK);
    g.n_robots = f.n_robots;
    g.control.mode = f.control.mode;
    for (i = 0; i < N; ++i) {
        g.robots[i].platform = f.robots[i].platform;
        g.robots[i].n_arms = f.robots[i].n_arms;
        g.robots[i].height = (float)f.robots[i].height;
        for (k = 0; k < 3; ++k) g.robots[i].pose0[k] = (float)f.robots[i].pose0[k];
        for (k = 0; k < 2; ++k) g.robots[i].arms[0].mount[k] = (float)f.robots[i].arms[0].mount[k];
        for (k = 0; k < 4; ++k) {
            g.robots[i].arms[0].links[k] = (float)f.robots[i].arms[0].links[k];
            g.robots[i].arms[0].q0[k] = (float)f.robots[i].arms[0].q0[k];
        }
        EXPECT(comanip_arm_defaults_f(&g.robots[i].arms[0]), COMANIP_OK);
    }
    for (k = 0; k < 3; ++k) g.formation.shape[0][k] = (float)f.formation.shape[0][k];
    g.trajectory.kind = f.trajectory.kind;
    g.trajectory.center[2] = 0.55f;
    g.trajectory.radius = 2.0f;
    g.trajectory.period = 60.0f;
    EXPECT(comanip_init_f(&ctl_f, sizeof ctl_f, &g), COMANIP_OK);
    EXPECT(comanip_init(&ctl, sizeof ctl, &f), COMANIP_OK);
    CHECK(comanip_n_zeta_f(&ctl_f) == 6);

    measure(&f, 0.0, m);
    memset(mf, 0, sizeof mf);
    for (i = 0; i < N; ++i) {
        mf[i].timestamp = 0.0;
        for (k = 0; k < 3; ++k) mf[i].pose[k] = (float)m[i].pose[k];
        for (a = 0; a < 2; ++a)
            for (k = 0; k < 4; ++k) mf[i].q[a][k] = (float)m[i].q[a][k];
    }
    EXPECT(comanip_step(&ctl, 0.0, m, N, c, N), COMANIP_OK);
    EXPECT(comanip_step_f(&ctl_f, 0.0, mf, N, cf, N), COMANIP_OK);
    for (i = 0; i < N; ++i) {
        CHECK(fabs(c[i].u - cf[i].u) < 1e-4);
        CHECK(fabs(c[i].omega - cf[i].omega) < 1e-4);
        for (k = 0; k < 4; ++k) CHECK(fabs(c[i].dq[0][k] - cf[i].dq[0][k]) < 1e-4);
    }
    {
        float zf[6], vf;
        uint32_t fl;
        EXPECT(comanip_get_zeta_f(&ctl_f, zf, 6), COMANIP_OK);
        EXPECT(comanip_get_zeta_d_f(&ctl_f, zf, 6), COMANIP_OK);
        EXPECT(comanip_get_error_f(&ctl_f, zf, 6), COMANIP_OK);
        EXPECT(comanip_get_ee_f(&ctl_f, zf, 6), COMANIP_OK);
        EXPECT(comanip_get_lyapunov_f(&ctl_f, &vf), COMANIP_OK);
        EXPECT(comanip_get_flags_f(&ctl_f, &fl), COMANIP_OK);
    }
    /* Watchdog in float; latch; re-arm. */
    mf[0].timestamp = 0.0;
    mf[1].timestamp = 0.0;
    EXPECT(comanip_step_f(&ctl_f, 0.5, mf, N, cf, N), COMANIP_STALE_MEASUREMENT);
    for (i = 0; i < N; ++i) CHECK(cf[i].u == 0.0f && cf[i].omega == 0.0f && cf[i].dq[0][1] == 0.0f);
    EXPECT(comanip_step_f(&ctl_f, 0.0, mf, N, cf, N), COMANIP_HALTED);
    EXPECT(comanip_halt_reason_f(&ctl_f), COMANIP_STALE_MEASUREMENT);
    EXPECT(comanip_rearm_f(&ctl_f), COMANIP_OK);
    EXPECT(comanip_step_f(&ctl_f, 0.0, mf, N, cf, N), COMANIP_OK);
    {
        float zd[6] = {0};
        EXPECT(comanip_step_external_f(&ctl_f, 0.0, mf, N, zd, zd, 6, cf, N), COMANIP_REFERENCE);
    }
}

/* COMANIP_SHAPE_NOT_BUILT comes only from a library built without some shape
 * (c-api/tests/shapes.rs, run by `cargo xtask test capi`); this one has them all. */
static int elsewhere_only(int a)
{
    return a == COMANIP_SHAPE_NOT_BUILT;
}

/* The robot-controller API's codes: produced by test_robot.c. */
static int robot_code(int a)
{
    return a >= COMANIP_BAD_MESSAGE_LENGTH && a <= COMANIP_BAD_STORAGE;
}

static void test_strings(void)
{
    int a, b;
    for (a = 0; a < COMANIP_N_STATUS; ++a) {
        const char *s = comanip_status_str(a);
        CHECK(s != NULL && s[0] != '\0');
        CHECK(strcmp(s, "unknown status code") != 0);
        for (b = 0; b < a; ++b) CHECK(strcmp(s, comanip_status_str(b)) != 0);
    }
    CHECK(strcmp(comanip_status_str(-1), "unknown status code") == 0);
    CHECK(strcmp(comanip_status_str(COMANIP_N_STATUS), "unknown status code") == 0);
    CHECK(sizeof(comanip_controller_t) == 8 * COMANIP_CONTROLLER_WORDS);
    CHECK(sizeof(comanip_controller_f_t) == 8 * COMANIP_CONTROLLER_F_WORDS);
}

int main(void)
{
    int code, missing = 0, elsewhere = 0;
    test_strings();
    test_init();
    test_step();
    test_external_and_paper();
    test_float();
    /* Every status code except COMANIP_PANIC (a caught Rust panic, which valid or
     * invalid input cannot cause; covered by the crate's Rust unit test) and
     * COMANIP_HALTED (seen via expect_latch) must have been produced. */
    seen[COMANIP_PANIC] = 1;
    for (code = 0; code < COMANIP_N_STATUS; ++code) {
        if (elsewhere_only(code) || robot_code(code)) {
            ++elsewhere; /* produced by test_robot.c or c-api/tests/shapes.rs */
            continue;
        }
        if (!seen[code]) {
            fprintf(stderr, "status %d (%s) never produced\n", code, comanip_status_str(code));
            ++missing;
        }
    }
    CHECK(missing == 0);
    printf("test_capi: %d checks, %d failures; %d of the %d status codes produced by C calls "
           "(COMANIP_PANIC only by the Rust unit test; %d reserved or robot-API codes: "
           "test_robot)\n",
           checks, failures, COMANIP_N_STATUS - 1 - missing - elsewhere, COMANIP_N_STATUS,
           elsewhere);
    return failures == 0 ? 0 : 1;
}
