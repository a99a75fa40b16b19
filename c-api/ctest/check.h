/* The C tests' check counters and macros (test_capi.c, test_robot.c): CHECK counts a
 * condition, EXPECT a status and records in seen[] which codes were produced. Each test
 * program includes it once. */
#ifndef COMANIP_CTEST_CHECK_H
#define COMANIP_CTEST_CHECK_H

#include <stdio.h>

static int failures = 0;
static int checks = 0;
static int seen[64];

#define CHECK(cond)                                                                    \
    do {                                                                               \
        ++checks;                                                                      \
        if (!(cond)) {                                                                 \
            ++failures;                                                                \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);   \
        }                                                                              \
    } while (0)

/* Checks a status and records that the code was produced. */
#define EXPECT(call, code)                                                             \
    do {                                                                               \
        comanip_status s_ = (call);                                                    \
        ++checks;                                                                      \
        if (s_ >= 0 && s_ < 64) seen[s_] = 1;                                          \
        if (s_ != (code)) {                                                            \
            ++failures;                                                                \
            fprintf(stderr, "%s:%d: %s = %d (%s), expected %s\n", __FILE__, __LINE__,  \
                    #call, (int)s_, comanip_status_str(s_), #code);                    \
        }                                                                              \
    } while (0)

#endif
