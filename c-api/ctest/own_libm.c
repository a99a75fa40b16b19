/* The C program's own libm stays its own: a C program that links the comanip
 * staticlib and then a math library (here `own_libm_impl.c`, archived and linked
 * after the staticlib, as -lm is) gets that library's sinf and sqrtf, never copies
 * from inside the staticlib (whose Rust runtime carries weak libm symbols). Built
 * and run by `cargo xtask test capi` on the host and on QEMU's Cortex-M4F.
 * Exit status 0 when the program's own functions ran. */
#include "comanip.h"

#include <math.h>
#include <stdio.h>

/* Counted by own_libm_impl.c. Defined here, not there: nothing but a call of sinf or
 * sqrtf may pull that archive member into the link. */
int own_sinf_calls, own_sqrtf_calls;

static comanip_controller_f_t ctl;

int main(void)
{
    comanip_fleet_f_t f;
    volatile float x = 0.5f, y = 2.0f;
    float s, r;
    int i;
    /* Use the library first, so that whatever it carries is linked in. */
    comanip_fleet_defaults_f(&f);
    f.n_robots = 2;
    for (i = 0; i < 2; ++i) {
        f.robots[i].n_arms = 1;
        f.robots[i].pose0[1] = i == 0 ? -0.6f : 0.6f;
        f.robots[i].arms[0].links[1] = 0.35f;
        f.robots[i].arms[0].q0[1] = 0.6f;
        comanip_arm_defaults_f(&f.robots[i].arms[0]);
    }
    f.formation.shape[0][0] = 1.2f;
    if (comanip_init_f(&ctl, sizeof ctl, &f) != COMANIP_OK) return 2;
    s = sinf(x);
    r = sqrtf(y);
    printf("own_libm: sinf called %d time(s) (%g), sqrtf %d time(s) (%g)\n", own_sinf_calls,
           (double)s, own_sqrtf_calls, (double)r);
    /* The own versions mark their results: sin(x) + 1000, sqrt(y) + 1000. */
    return own_sinf_calls == 1 && own_sqrtf_calls == 1 && s > 1000.0f && r > 1000.0f ? 0 : 1;
}
