/* host.c — the `paper-3` scenario (unicycle, car-like, omnidirectional) in closed
 * loop: the comanip controller (C API, double flavour) drives a kinematic plant
 * written here in C (DESIGN §2 motion table, one RK4 step per control period with the
 * commands held, as the core's Plant does). Prints CSV to stdout, one row per
 * control instant t_k = k dt, k = 0..N:
 *
 *   t, V, then per robot x, y, psi, q1..q4 (per arm),
 *   then per robot u, u_lat, omega, delta, dq1..dq4 (per arm)
 *
 * The fleet comes from paper3_fleet.h, generated from examples/fleets/paper-3.toml
 * by `cargo xtask capi-header`; `cargo xtask test` compares this output with the
 * native Rust loop (comanip_fleet::simulate) to 1e-12.
 *
 * Build: gcc -std=c99 -O2 -Ic-api/include examples/c/host.c \
 *            target/release/libcomanip_capi.a -lgcc_s -lutil -lrt -lpthread -lm -ldl -o host
 */
#include "comanip.h"
#include "paper3_fleet.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/** State of one robot: platform pose and the joints of both arm slots. */
typedef struct {
    double pose[3];
    double q[COMANIP_MAX_ARMS][COMANIP_JOINTS];
} state_t;

static double clamp_abs(double x, double limit)
{
    double y = limit < x ? limit : x;
    return y < -limit ? -limit : y;
}

/* Time derivative of a robot's state under a command (zero-order hold). */
static state_t derivative(const comanip_robot_t *r, const state_t *s, const comanip_command_t *c)
{
    state_t d;
    double sp = sin(s->pose[2]), cp = cos(s->pose[2]);
    unsigned a;
    memset(&d, 0, sizeof d);
    switch (r->platform) {
    case COMANIP_PLATFORM_UNICYCLE:
        d.pose[0] = c->u * cp;
        d.pose[1] = c->u * sp;
        d.pose[2] = c->omega;
        break;
    case COMANIP_PLATFORM_OMNIDIRECTIONAL:
        d.pose[0] = c->u * cp - c->u_lat * sp;
        d.pose[1] = c->u * sp + c->u_lat * cp;
        d.pose[2] = c->omega;
        break;
    default: { /* car-like: the plant takes u and the steering angle (steering stop) */
        double delta = clamp_abs(c->delta, r->max_steer);
        d.pose[0] = c->u * cp;
        d.pose[1] = c->u * sp;
        d.pose[2] = c->u * tan(delta) / r->wheelbase;
    } break;
    }
    for (a = 0; a < r->n_arms; ++a) memcpy(d.q[a], c->dq[a], sizeof d.q[a]);
    return d;
}

static state_t axpy(const state_t *s, double k, const state_t *d)
{
    state_t o = *s;
    int i, a;
    for (i = 0; i < 3; ++i) o.pose[i] += k * d->pose[i];
    for (a = 0; a < COMANIP_MAX_ARMS; ++a)
        for (i = 0; i < COMANIP_JOINTS; ++i) o.q[a][i] += k * d->q[a][i];
    return o;
}

/* One classical Runge-Kutta step of length h. */
static void rk4(const comanip_robot_t *r, state_t *s, const comanip_command_t *c, double h)
{
    double half = 0.5 * h;
    state_t k1 = derivative(r, s, c), t1 = axpy(s, half, &k1);
    state_t k2 = derivative(r, &t1, c), t2 = axpy(s, half, &k2);
    state_t k3 = derivative(r, &t2, c), t3 = axpy(s, h, &k3);
    state_t k4 = derivative(r, &t3, c);
    int i, a;
    for (i = 0; i < 3; ++i)
        s->pose[i] += (k1.pose[i] + 2.0 * k2.pose[i] + 2.0 * k3.pose[i] + k4.pose[i]) * h / 6.0;
    for (a = 0; a < COMANIP_MAX_ARMS; ++a)
        for (i = 0; i < COMANIP_JOINTS; ++i)
            s->q[a][i] +=
                (k1.q[a][i] + 2.0 * k2.q[a][i] + 2.0 * k3.q[a][i] + k4.q[a][i]) * h / 6.0;
}

int main(void)
{
    static comanip_controller_t ctl; /* caller-provided storage, no allocation */
    comanip_fleet_t fleet;
    state_t x[COMANIP_MAX_ROBOTS];
    comanip_measurement_t meas[COMANIP_MAX_ROBOTS];
    comanip_command_t cmd[COMANIP_MAX_ROBOTS];
    unsigned n, i, a, j;
    long k;
    comanip_status s;

    paper3_fleet(&fleet);
    s = comanip_init(&ctl, sizeof ctl, &fleet);
    if (s != COMANIP_OK) {
        fprintf(stderr, "comanip_init: %s\n", comanip_status_str(s));
        return 1;
    }
    n = fleet.n_robots;
    memset(x, 0, sizeof x);
    for (i = 0; i < n; ++i) {
        memcpy(x[i].pose, fleet.robots[i].pose0, sizeof x[i].pose);
        for (a = 0; a < fleet.robots[i].n_arms; ++a)
            memcpy(x[i].q[a], fleet.robots[i].arms[a].q0, sizeof x[i].q[a]);
    }
    for (k = 0; k <= PAPER3_N_STEPS; ++k) {
        double t = (double)k * PAPER3_STEP, v = 0.0;
        memset(meas, 0, sizeof meas);
        for (i = 0; i < n; ++i) {
            meas[i].timestamp = t;
            memcpy(meas[i].pose, x[i].pose, sizeof meas[i].pose);
            memcpy(meas[i].q, x[i].q, sizeof meas[i].q);
        }
        s = comanip_step(&ctl, t, meas, n, cmd, COMANIP_MAX_ROBOTS);
        if (s != COMANIP_OK) {
            fprintf(stderr, "t = %.3f: comanip_step: %s\n", t, comanip_status_str(s));
            return 1;
        }
        comanip_get_lyapunov(&ctl, &v);
        printf("%.17g,%.17g", t, v);
        for (i = 0; i < n; ++i) {
            printf(",%.17g,%.17g,%.17g", x[i].pose[0], x[i].pose[1], x[i].pose[2]);
            for (a = 0; a < fleet.robots[i].n_arms; ++a)
                for (j = 0; j < COMANIP_JOINTS; ++j) printf(",%.17g", x[i].q[a][j]);
        }
        for (i = 0; i < n; ++i) {
            printf(",%.17g,%.17g,%.17g,%.17g", cmd[i].u, cmd[i].u_lat, cmd[i].omega, cmd[i].delta);
            for (a = 0; a < fleet.robots[i].n_arms; ++a)
                for (j = 0; j < COMANIP_JOINTS; ++j) printf(",%.17g", cmd[i].dq[a][j]);
        }
        printf("\n");
        if (k < PAPER3_N_STEPS)
            for (i = 0; i < n; ++i) rk4(&fleet.robots[i], &x[i], &cmd[i], PAPER3_STEP);
    }
    return 0;
}
