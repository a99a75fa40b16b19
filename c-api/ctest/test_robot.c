/* C test of the robot-MCU API (comanip_robot_*, DESIGN §12.7). Built and run by
 * `cargo xtask test capi` (also under valgrind) as
 *
 *     test_robot robot_fixture_f64.bin robot_fixture_f32.bin
 *
 * The fixtures (xtask/src/capi_robot.rs) hold, for one robot of the `limits` fleet,
 * every step of a native Rust decentralized run (coordinator at 20 Hz, silent from
 * 1.5 s to 2.5 s): the measurement, the reference message the Rust coordinator
 * encoded, and the Rust RobotController's command and flags. This program replays
 * them through comanip_robot_step (both flavours) and requires the same bits; it
 * re-encodes every message with its own encoder (written from the byte table of
 * controller-core/src/wire.rs) and requires the Rust coordinator's bytes; then it
 * sends corrupted and refused messages (each with its status, the step running on),
 * and checks the latch, NULL pointers, short buffers, bad storage and indices.
 * limits_fleet.h is generated next to the fixtures. Exit status 0 when every check
 * passed. */
#include "comanip.h"
#include "limits_fleet.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

/* ---- wire format, written from the byte table (independent of the library) ---- */

static uint32_t crc32_ieee(const uint8_t *p, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    int b;
    for (i = 0; i < n; ++i) {
        crc ^= p[i];
        for (b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    int i;
    for (i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_f64(uint8_t *p, double x)
{
    uint64_t v;
    int i;
    memcpy(&v, &x, 8);
    for (i = 0; i < 8; ++i) p[i] = (uint8_t)(v >> (8 * i));
}

static double get_f64(const uint8_t *p)
{
    uint64_t v = 0;
    double x;
    int i;
    for (i = 7; i >= 0; --i) v = v << 8 | p[i];
    memcpy(&x, &v, 8);
    return x;
}

/* A reference message: robot, arms, seq, t, h_d[2][3], hdot_ref[2][3]. */
typedef struct {
    unsigned robot, n_arms;
    uint32_t seq;
    double t, h_d[2][3], hdot[2][3];
} reference_t;

static void reseal(uint8_t *b, size_t len)
{
    put_u32(b + len - 4, crc32_ieee(b, len - 4));
}

static void encode_reference_c(const reference_t *r, uint8_t b[COMANIP_REFERENCE_LEN])
{
    int a, c;
    memset(b, 0, COMANIP_REFERENCE_LEN);
    b[0] = 0x43;
    b[1] = 0x4D;
    b[2] = 1; /* version */
    b[3] = 2; /* kind: reference */
    b[4] = (uint8_t)r->robot;
    b[5] = (uint8_t)r->n_arms;
    put_u32(b + 8, r->seq);
    put_f64(b + 12, r->t);
    for (a = 0; a < 2; ++a)
        for (c = 0; c < 3; ++c) {
            put_f64(b + 20 + 8 * (3 * a + c), (unsigned)a < r->n_arms ? r->h_d[a][c] : 0.0);
            put_f64(b + 68 + 8 * (3 * a + c), (unsigned)a < r->n_arms ? r->hdot[a][c] : 0.0);
        }
    reseal(b, COMANIP_REFERENCE_LEN);
}

static void decode_reference_c(const uint8_t *b, reference_t *r)
{
    int a, c;
    r->robot = b[4];
    r->n_arms = b[5];
    r->seq = get_u32(b + 8);
    r->t = get_f64(b + 12);
    for (a = 0; a < 2; ++a)
        for (c = 0; c < 3; ++c) {
            r->h_d[a][c] = get_f64(b + 20 + 8 * (3 * a + c));
            r->hdot[a][c] = get_f64(b + 68 + 8 * (3 * a + c));
        }
}

/* ---- fixture ---- */

typedef struct {
    double t;
    double meas[12];
    uint32_t msg_len, flags;
    uint8_t msg[COMANIP_REFERENCE_LEN];
    double cmd[12];
} record_t;

typedef struct {
    unsigned robot, steps, bits;
    record_t *rec;
} fixture_t;

static int load_fixture(const char *path, fixture_t *f)
{
    FILE *fp = fopen(path, "rb");
    uint8_t head[16], rb[8 * 13 + 8 + COMANIP_REFERENCE_LEN + 8 * 12];
    unsigned k;
    int i, ok = 0;
    if (!fp) return 0;
    if (fread(head, 1, 16, fp) == 16 && memcmp(head, "CMRF", 4) == 0) {
        f->robot = get_u32(head + 4);
        f->steps = get_u32(head + 8);
        f->bits = get_u32(head + 12);
        f->rec = calloc(f->steps, sizeof *f->rec);
        ok = f->rec != NULL;
        for (k = 0; ok && k < f->steps; ++k) {
            record_t *r = &f->rec[k];
            const uint8_t *p = rb;
            if (fread(rb, 1, sizeof rb, fp) != sizeof rb) {
                ok = 0;
                break;
            }
            r->t = get_f64(p);
            p += 8;
            for (i = 0; i < 12; ++i, p += 8) r->meas[i] = get_f64(p);
            r->msg_len = get_u32(p);
            r->flags = get_u32(p + 4);
            memcpy(r->msg, p + 8, COMANIP_REFERENCE_LEN);
            p += 8 + COMANIP_REFERENCE_LEN;
            for (i = 0; i < 12; ++i, p += 8) r->cmd[i] = get_f64(p);
        }
    }
    fclose(fp);
    return ok;
}

static void to_meas(const record_t *r, comanip_measurement_t *m)
{
    int a, j;
    m->timestamp = r->meas[0];
    for (j = 0; j < 3; ++j) m->pose[j] = r->meas[1 + j];
    for (a = 0; a < 2; ++a)
        for (j = 0; j < 4; ++j) m->q[a][j] = r->meas[4 + 4 * a + j];
}

static void to_meas_f(const record_t *r, comanip_measurement_f_t *m)
{
    int a, j;
    m->timestamp = (float)r->meas[0];
    for (j = 0; j < 3; ++j) m->pose[j] = (float)r->meas[1 + j];
    for (a = 0; a < 2; ++a)
        for (j = 0; j < 4; ++j) m->q[a][j] = (float)r->meas[4 + 4 * a + j];
}

static int cmd_equals(const comanip_command_t *c, const double *want)
{
    int a, j, ok = c->u == want[0] && c->u_lat == want[1] && c->omega == want[2] &&
                   c->delta == want[3];
    for (a = 0; a < 2; ++a)
        for (j = 0; j < 4; ++j) ok = ok && c->dq[a][j] == want[4 + 4 * a + j];
    return ok;
}

static int cmd_equals_f(const comanip_command_f_t *c, const double *want)
{
    int a, j, ok = (double)c->u == want[0] && (double)c->u_lat == want[1] &&
                   (double)c->omega == want[2] && (double)c->delta == want[3];
    for (a = 0; a < 2; ++a)
        for (j = 0; j < 4; ++j) ok = ok && (double)c->dq[a][j] == want[4 + 4 * a + j];
    return ok;
}

static int cmd_zero(const comanip_command_t *c)
{
    static const comanip_command_t z;
    return memcmp(c, &z, sizeof z) == 0;
}

static void poison(comanip_command_t *c)
{
    memset(c, 0xff, sizeof *c); /* NaN everywhere */
}

static comanip_robot_controller_t ctl, twin;
static comanip_robot_controller_f_t ctl_f;
static comanip_robot_setup_t setup;
static comanip_robot_setup_f_t setup_f;

static void make_setups(void)
{
    comanip_fleet_t f;
    comanip_fleet_f_t ff;
    unsigned i, a, j;
    limits_fleet(&f);
    EXPECT(comanip_robot_setup_from_fleet(&setup, &f, FIXTURE_ROBOT), COMANIP_OK);
    CHECK(setup.robot_index == FIXTURE_ROBOT && setup.robot.n_arms == f.robots[1].n_arms);
    EXPECT(comanip_robot_setup_from_fleet(&setup, &f, f.n_robots), COMANIP_NO_SUCH_ROBOT);
    EXPECT(comanip_robot_setup_from_fleet(NULL, &f, 0), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_setup_from_fleet(&setup, NULL, 0), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_setup_from_fleet(&setup, &f, FIXTURE_ROBOT), COMANIP_OK);
    /* The float setup: the fleet's values rounded to float (as FleetConfig::cast). */
    comanip_fleet_defaults_f(&ff);
    comanip_robot_setup_defaults_f(&setup_f);
    setup_f.robot_index = setup.robot_index;
    {
        const comanip_robot_t *r = &setup.robot;
        comanip_robot_f_t *o = &setup_f.robot;
        o->n_arms = r->n_arms;
        o->platform = r->platform;
        o->height = (float)r->height;
        for (i = 0; i < 3; ++i) o->pose0[i] = (float)r->pose0[i];
        o->wheelbase = (float)r->wheelbase;
        o->max_steer = (float)r->max_steer;
        o->max_speed = (float)r->max_speed;
        o->max_yaw_rate = (float)r->max_yaw_rate;
        o->max_accel = (float)r->max_accel;
        o->max_yaw_accel = (float)r->max_yaw_accel;
        o->max_steer_rate = (float)r->max_steer_rate;
        for (a = 0; a < COMANIP_MAX_ARMS; ++a) {
            const comanip_arm_t *x = &r->arms[a];
            comanip_arm_f_t *y = &o->arms[a];
            for (j = 0; j < 2; ++j) y->mount[j] = (float)x->mount[j];
            for (j = 0; j < 4; ++j) {
                y->links[j] = (float)x->links[j];
                y->q0[j] = (float)x->q0[j];
                y->q_nominal[j] = (float)x->q_nominal[j];
                y->q_min[j] = (float)x->q_min[j];
                y->q_max[j] = (float)x->q_max[j];
                y->dq_max[j] = (float)x->dq_max[j];
                y->ddq_max[j] = (float)x->ddq_max[j];
            }
            y->reach = (float)x->reach;
        }
    }
    for (i = 0; i < 3; ++i) {
        setup_f.gains.k3[i] = (float)setup.gains.k3[i];
        setup_f.gains.k4[i] = (float)setup.gains.k4[i];
    }
    {
        const comanip_control_t *c = &setup.control;
        comanip_control_f_t *o = &setup_f.control;
        o->mode = c->mode;
        o->platform_weight = (float)c->platform_weight;
        o->joint_weight = (float)c->joint_weight;
        o->damping_threshold = (float)c->damping_threshold;
        o->damping_max = (float)c->damping_max;
        o->posture_gain = (float)c->posture_gain;
        o->base_heading_gain = (float)c->base_heading_gain;
        o->base_reach_gain = (float)c->base_reach_gain;
        o->dual_arm_gain = (float)c->dual_arm_gain;
        o->limit_gain = (float)c->limit_gain;
        o->limit_margin = (float)c->limit_margin;
        o->max_speed = (float)c->max_speed;
        o->max_yaw_rate = (float)c->max_yaw_rate;
        o->max_joint_rate = (float)c->max_joint_rate;
        o->reference_timeout = (float)c->reference_timeout;
        o->max_measurement_age = (float)c->max_measurement_age;
    }
    setup_f.simulation.step = (float)setup.simulation.step;
    setup_f.simulation.duration = (float)setup.simulation.duration;
}

/* Replays the double fixture; checks bits, flags, reports, and the silence. */
static void replay(const fixture_t *fx)
{
    unsigned k, n_msgs = 0, stale_steps = 0, recovered = 0;
    double prev_speed = INFINITY;
    uint32_t last_report_seq = 0;
    CHECK(fx->bits == 64 && fx->robot == FIXTURE_ROBOT);
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &setup), COMANIP_OK);
    for (k = 0; k < fx->steps; ++k) {
        const record_t *r = &fx->rec[k];
        comanip_measurement_t m;
        comanip_command_t c;
        uint32_t flags = 0;
        uint8_t rep[COMANIP_REPORT_LEN];
        to_meas(r, &m);
        poison(&c);
        if (r->msg_len) {
            reference_t ref;
            uint8_t mine[COMANIP_REFERENCE_LEN];
            decode_reference_c(r->msg, &ref);
            encode_reference_c(&ref, mine);
            CHECK(memcmp(mine, r->msg, COMANIP_REFERENCE_LEN) == 0); /* C = Rust encoder */
            CHECK(ref.robot == FIXTURE_ROBOT);
            ++n_msgs;
        }
        EXPECT(comanip_robot_step(&ctl, r->t, &m, r->msg_len ? r->msg : NULL, r->msg_len, &c),
               COMANIP_OK);
        CHECK(cmd_equals(&c, r->cmd));
        EXPECT(comanip_robot_get_flags(&ctl, &flags), COMANIP_OK);
        CHECK(flags == r->flags);
        if (flags & COMANIP_FLAG_REFERENCE_STALE) {
            double speed = fabs(c.u) + fabs(c.omega);
            if (k > 10) {
                ++stale_steps;
                CHECK(speed <= prev_speed); /* stopping: never faster */
            }
            prev_speed = speed;
        } else {
            if (stale_steps > 0) recovered = 1;
            prev_speed = INFINITY;
        }
        /* The report: layout, robot, sequence, the measurement time, the CRC. */
        EXPECT(comanip_robot_report(&ctl, rep, sizeof rep), COMANIP_OK);
        CHECK(rep[0] == 0x43 && rep[1] == 0x4D && rep[2] == 1 && rep[3] == 1);
        CHECK(rep[4] == FIXTURE_ROBOT && rep[5] == setup.robot.n_arms && rep[6] == 0);
        CHECK(get_u32(rep + 8) == last_report_seq + 1);
        last_report_seq = get_u32(rep + 8);
        CHECK(get_f64(rep + 12) == m.timestamp);
        CHECK(isfinite(get_f64(rep + 20)) && get_f64(rep + 44) == 0.0); /* 1 arm */
        CHECK(get_u32(rep + 68) == crc32_ieee(rep, 68));
    }
    /* 1 s of silence against a 0.25 s timeout: stopped, then resumed. */
    CHECK(stale_steps > 50 && recovered);
    CHECK(prev_speed == INFINITY); /* fresh at the end */
    CHECK(n_msgs > 50);
    printf("test_robot: double flavour: %u steps, %u messages, %u stale steps: commands and "
           "flags equal the Rust RobotController bit for bit\n",
           fx->steps, n_msgs, stale_steps);
}

static void replay_f(const fixture_t *fx)
{
    unsigned k, equal = 0;
    CHECK(fx->bits == 32);
    EXPECT(comanip_robot_init_f(&ctl_f, sizeof ctl_f, &setup_f), COMANIP_OK);
    for (k = 0; k < fx->steps; ++k) {
        const record_t *r = &fx->rec[k];
        comanip_measurement_f_t m;
        comanip_command_f_t c;
        uint32_t flags = 0;
        to_meas_f(r, &m);
        EXPECT(comanip_robot_step_f(&ctl_f, (float)r->t, &m, r->msg_len ? r->msg : NULL,
                                    r->msg_len, &c),
               COMANIP_OK);
        EXPECT(comanip_robot_get_flags_f(&ctl_f, &flags), COMANIP_OK);
        if (cmd_equals_f(&c, r->cmd) && flags == r->flags) ++equal;
    }
    CHECK(equal == fx->steps);
    printf("test_robot: float flavour: %u of %u steps equal the Rust RobotController<f32> "
           "bit for bit\n",
           equal, fx->steps);
}

/* Steps `ctl` with `msg` and `twin` without; both must give the same command. */
static void refused(const comanip_measurement_t *m, double t, const uint8_t *msg, size_t len,
                    comanip_status want)
{
    comanip_command_t a, b;
    poison(&a);
    poison(&b);
    EXPECT(comanip_robot_step(&ctl, t, m, msg, len, &a), want);
    EXPECT(comanip_robot_step(&twin, t, m, NULL, 0, &b), COMANIP_OK);
    CHECK(memcmp(&a, &b, sizeof a) == 0 && !cmd_zero(&a));
    EXPECT(comanip_robot_halt_reason(&ctl), COMANIP_OK); /* not latched */
}

static void test_messages(const fixture_t *fx)
{
    const record_t *r0 = &fx->rec[0];
    comanip_measurement_t m;
    reference_t ref;
    uint8_t good[COMANIP_REFERENCE_LEN], b[COMANIP_REFERENCE_LEN + 1];
    double t = 0.0;
    int i;
    CHECK(r0->msg_len == COMANIP_REFERENCE_LEN);
    decode_reference_c(r0->msg, &ref);
    memcpy(good, r0->msg, sizeof good);
    to_meas(r0, &m);
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &setup), COMANIP_OK);
    EXPECT(comanip_robot_init(&twin, sizeof twin, &setup), COMANIP_OK);
    {
        comanip_command_t a, c2;
        EXPECT(comanip_robot_step(&ctl, t, &m, good, sizeof good, &a), COMANIP_OK);
        EXPECT(comanip_robot_step(&twin, t, &m, good, sizeof good, &c2), COMANIP_OK);
    }
    ref.seq += 1; /* newer: every corruption below is otherwise acceptable */
    /* 2 ms apart: the ~50 refusals below stay within the 0.25 s reference timeout. */
#define NEXT() (t += 0.002, m.timestamp = t)
    NEXT();
    encode_reference_c(&ref, b);
    refused(&m, t, b, COMANIP_REFERENCE_LEN - 1, COMANIP_BAD_MESSAGE_LENGTH);
    NEXT();
    b[COMANIP_REFERENCE_LEN] = 0;
    refused(&m, t, b, COMANIP_REFERENCE_LEN + 1, COMANIP_BAD_MESSAGE_LENGTH);
    NEXT();
    refused(&m, t, b, COMANIP_REPORT_LEN, COMANIP_BAD_MESSAGE_LENGTH);
    for (i = 0; i < (int)COMANIP_REFERENCE_LEN * 8; i += 37) { /* single bit flips */
        NEXT();
        encode_reference_c(&ref, b);
        b[i / 8] ^= (uint8_t)(1u << (i % 8));
        refused(&m, t, b, COMANIP_REFERENCE_LEN,
                i < 16 ? COMANIP_BAD_MAGIC : COMANIP_BAD_CHECKSUM);
    }
#define RESEALED(edit, want)                                                           \
    do {                                                                               \
        NEXT();                                                                        \
        encode_reference_c(&ref, b);                                                   \
        edit;                                                                          \
        reseal(b, COMANIP_REFERENCE_LEN);                                              \
        refused(&m, t, b, COMANIP_REFERENCE_LEN, want);                                \
    } while (0)
    RESEALED(b[0] = 'X', COMANIP_BAD_MAGIC);
    RESEALED(b[2] = 2, COMANIP_BAD_VERSION);
    RESEALED(b[3] = 1, COMANIP_BAD_MESSAGE_KIND);
    RESEALED(b[3] = 7, COMANIP_BAD_MESSAGE_KIND);
    RESEALED(b[5] = 3, COMANIP_BAD_MESSAGE_LAYOUT);
    RESEALED(b[5] = 0, COMANIP_BAD_MESSAGE_LAYOUT);
    RESEALED(b[7] = 1, COMANIP_BAD_MESSAGE_LAYOUT);
    RESEALED(put_f64(b + 44, 1.0), COMANIP_BAD_MESSAGE_LAYOUT); /* absent arm 2 */
    RESEALED(put_f64(b + 28, NAN), COMANIP_MESSAGE_NON_FINITE);
    RESEALED(put_f64(b + 12, INFINITY), COMANIP_MESSAGE_NON_FINITE);
    RESEALED(b[4] = FIXTURE_ROBOT + 1, COMANIP_WRONG_ROBOT);
    RESEALED(b[5] = 2, COMANIP_WRONG_ROBOT); /* a 1-arm robot */
    RESEALED((put_u32(b + 8, ref.seq - 1), put_f64(b + 20, 9.0)),
             COMANIP_STALE_REFERENCE); /* the current number, other content */
    RESEALED(put_u32(b + 8, 0), COMANIP_STALE_REFERENCE);
    RESEALED(put_f64(b + 12, -1.0), COMANIP_STALE_REFERENCE); /* earlier time */
    /* The current message again: ignored. */
    NEXT();
    refused(&m, t, good, sizeof good, COMANIP_OK);
    /* A float controller refuses what a float cannot hold. */
    {
        comanip_measurement_f_t mf;
        comanip_command_f_t cf;
        to_meas_f(r0, &mf);
        EXPECT(comanip_robot_init_f(&ctl_f, sizeof ctl_f, &setup_f), COMANIP_OK);
        encode_reference_c(&ref, b);
        put_f64(b + 68, 1e300);
        reseal(b, COMANIP_REFERENCE_LEN);
        EXPECT(comanip_robot_step_f(&ctl_f, 0.0f, &mf, b, COMANIP_REFERENCE_LEN, &cf),
               COMANIP_MESSAGE_NON_FINITE);
        EXPECT(comanip_robot_halt_reason_f(&ctl_f), COMANIP_OK);
    }
    /* A newer good message is accepted: the two controllers now differ. */
    {
        comanip_command_t a, c2;
        NEXT();
        ref.h_d[0][0] += 0.5;
        encode_reference_c(&ref, b);
        EXPECT(comanip_robot_step(&ctl, t, &m, b, COMANIP_REFERENCE_LEN, &a), COMANIP_OK);
        EXPECT(comanip_robot_step(&twin, t, &m, NULL, 0, &c2), COMANIP_OK);
        CHECK(memcmp(&a, &c2, sizeof a) != 0);
    }
}

static void test_errors(const fixture_t *fx)
{
    const record_t *r0 = &fx->rec[0];
    comanip_measurement_t m;
    comanip_command_t c;
    uint32_t flags = 1;
    double age = 0.0;
    uint8_t rep[COMANIP_REPORT_LEN + 8];
    static union {
        comanip_robot_controller_t c;
        unsigned char bytes[sizeof(comanip_robot_controller_t) + 16];
    } raw;
    comanip_robot_setup_t s = setup;
    to_meas(r0, &m);

    /* Init: NULL, storage, index, this robot's values. */
    EXPECT(comanip_robot_init(NULL, sizeof ctl, &setup), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, NULL), COMANIP_NULL_POINTER);
    memset(&ctl, 0, sizeof ctl);
    EXPECT(comanip_robot_init(&ctl, sizeof ctl - 8, &setup), COMANIP_BAD_STORAGE);
    EXPECT(comanip_robot_init((comanip_robot_controller_t *)(void *)(raw.bytes + 4),
                              sizeof ctl, &setup),
           COMANIP_BAD_STORAGE);
    EXPECT(comanip_robot_rearm(&ctl), COMANIP_NOT_INITIALIZED); /* untouched: zero */
    EXPECT(comanip_robot_step(&ctl, 0.0, &m, NULL, 0, &c), COMANIP_NOT_INITIALIZED);
    s.robot_index = COMANIP_MAX_ROBOTS;
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &s), COMANIP_NO_SUCH_ROBOT);
    s = setup;
    s.robot.n_arms = 0;
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &s), COMANIP_BAD_ARM_COUNT);
    s = setup;
    s.robot.platform = 9;
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &s), COMANIP_BAD_KIND);
    s = setup;
    s.control.reference_timeout = NAN;
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &s), COMANIP_BAD_ROBUST);
    s = setup;
    s.control.max_measurement_age = 0.0;
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &s), COMANIP_BAD_WATCHDOG);
    EXPECT(comanip_robot_halt_reason(&ctl), COMANIP_NOT_INITIALIZED); /* failed init */
    s = setup;
    s.gains.k1[0] = -1.0; /* the formation gains are not the robot's */
    EXPECT(comanip_robot_init(&ctl, sizeof ctl, &s), COMANIP_OK);
    EXPECT(comanip_robot_init(&raw.c, sizeof raw.c, &setup), COMANIP_OK); /* aligned */

    /* Getters before a step, NULL arguments, short buffers. */
    EXPECT(comanip_robot_report(&ctl, rep, sizeof rep), COMANIP_NO_DATA);
    EXPECT(comanip_robot_get_flags(&ctl, &flags), COMANIP_NO_DATA);
    CHECK(flags == 0);
    EXPECT(comanip_robot_get_reference_age(&ctl, &age), COMANIP_NO_DATA);
    CHECK(isinf(age));
    EXPECT(comanip_robot_report(&ctl, NULL, sizeof rep), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_report(NULL, rep, sizeof rep), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_get_flags(&ctl, NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_get_reference_age(NULL, &age), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_setup_defaults(NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_step(NULL, 0.0, &m, NULL, 0, &c), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_rearm(NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_halt_reason(NULL), COMANIP_NULL_POINTER);

    /* Without a reference: at rest, flagged, age infinite. */
    poison(&c);
    EXPECT(comanip_robot_step(&ctl, 0.0, &m, NULL, 0, &c), COMANIP_OK);
    CHECK(cmd_zero(&c));
    EXPECT(comanip_robot_get_flags(&ctl, &flags), COMANIP_OK);
    CHECK(flags & COMANIP_FLAG_REFERENCE_STALE);
    EXPECT(comanip_robot_get_reference_age(&ctl, &age), COMANIP_OK);
    CHECK(isinf(age));
    EXPECT(comanip_robot_report(&ctl, rep, COMANIP_REPORT_LEN - 1), COMANIP_BUFFER_TOO_SMALL);
    EXPECT(comanip_robot_report(&ctl, rep, sizeof rep), COMANIP_OK);
    EXPECT(comanip_robot_step(&ctl, 0.0, &m, r0->msg, r0->msg_len, &c), COMANIP_OK);
    EXPECT(comanip_robot_get_reference_age(&ctl, &age), COMANIP_OK);
    CHECK(age == 0.0);

    /* Errors latch: zero command, HALTED until rearm. */
#define LATCH(call, code)                                                              \
    do {                                                                               \
        poison(&c);                                                                    \
        EXPECT(call, code);                                                            \
        CHECK(cmd_zero(&c));                                                           \
        poison(&c);                                                                    \
        EXPECT(comanip_robot_step(&ctl, 5.0, &m, NULL, 0, &c), COMANIP_HALTED);        \
        CHECK(cmd_zero(&c));                                                           \
        EXPECT(comanip_robot_halt_reason(&ctl), code);                                 \
        EXPECT(comanip_robot_report(&ctl, rep, sizeof rep), COMANIP_NO_DATA);          \
        EXPECT(comanip_robot_rearm(&ctl), COMANIP_OK);                                 \
    } while (0)
    m.timestamp = 1.0;
    EXPECT(comanip_robot_step(&ctl, 1.0, &m, NULL, 0, &c), COMANIP_OK);
    LATCH(comanip_robot_step(&ctl, 0.5, &m, NULL, 0, &c), COMANIP_TIME_BACKWARDS);
    LATCH(comanip_robot_step(&ctl, 1.0 + 0.2, &m, NULL, 0, &c), COMANIP_STALE_MEASUREMENT);
    LATCH(comanip_robot_step(&ctl, 0.9, &m, NULL, 0, &c), COMANIP_TIMESTAMP_AHEAD);
    LATCH(comanip_robot_step(&ctl, NAN, &m, NULL, 0, &c), COMANIP_NON_FINITE);
    LATCH(comanip_robot_step(&ctl, 1.0, NULL, NULL, 0, &c), COMANIP_NULL_POINTER);
    LATCH(comanip_robot_step(&ctl, 1.0, &m, NULL, COMANIP_REFERENCE_LEN, &c),
          COMANIP_NULL_POINTER);
    m.q[0][1] = INFINITY;
    LATCH(comanip_robot_step(&ctl, 1.0, &m, NULL, 0, &c), COMANIP_NON_FINITE);
    to_meas(r0, &m);
    m.timestamp = 1.0;
    EXPECT(comanip_robot_step(&ctl, 1.0, &m, NULL, 0, NULL), COMANIP_NULL_POINTER);
    EXPECT(comanip_robot_rearm(&ctl), COMANIP_OK);
    /* After a rearm the reference is forgotten: at rest until the next message. */
    EXPECT(comanip_robot_step(&ctl, 1.0, &m, NULL, 0, &c), COMANIP_OK);
    CHECK(cmd_zero(&c));
    /* Flavours do not mix. */
    EXPECT(comanip_robot_rearm_f((comanip_robot_controller_f_t *)(void *)&ctl),
           COMANIP_NOT_INITIALIZED);
}

static void test_strings(void)
{
    int a;
    for (a = COMANIP_BAD_MESSAGE_LENGTH; a <= COMANIP_BAD_STORAGE; ++a)
        CHECK(strcmp(comanip_status_str(a), "unknown status code") != 0);
    CHECK(COMANIP_BAD_STORAGE == COMANIP_N_STATUS - 1);
    CHECK(sizeof(comanip_robot_controller_t) == 8 * COMANIP_ROBOT_CONTROLLER_WORDS);
    CHECK(sizeof(comanip_robot_controller_f_t) == 8 * COMANIP_ROBOT_CONTROLLER_F_WORDS);
}

int main(int argc, char **argv)
{
    fixture_t f64 = {0, 0, 0, NULL}, f32 = {0, 0, 0, NULL};
    int code, missing = 0;
    if (argc != 3 || !load_fixture(argv[1], &f64) || !load_fixture(argv[2], &f32)) {
        fprintf(stderr, "usage: test_robot robot_fixture_f64.bin robot_fixture_f32.bin\n");
        return 2;
    }
    test_strings();
    make_setups();
    replay(&f64);
    replay_f(&f32);
    test_messages(&f64);
    test_errors(&f64);
    /* Every robot-API status code must have been produced. */
    for (code = COMANIP_BAD_MESSAGE_LENGTH; code <= COMANIP_BAD_STORAGE; ++code) {
        if (!seen[code]) {
            fprintf(stderr, "status %d (%s) never produced\n", code, comanip_status_str(code));
            ++missing;
        }
    }
    CHECK(missing == 0);
    free(f64.rec);
    free(f32.rec);
    printf("test_robot: %d checks, %d failures; all %d robot-API status codes produced\n",
           checks, failures, COMANIP_BAD_STORAGE - COMANIP_BAD_MESSAGE_LENGTH + 1 - missing);
    return failures == 0 ? 0 : 1;
}
