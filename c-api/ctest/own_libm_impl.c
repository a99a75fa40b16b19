/* A stand-in "libm" for own_libm.c: sinf and sqrtf that count their calls and mark
 * their results (+1000), archived into its own library and linked after the
 * comanip staticlib. The values come from the double functions sin and sqrt. */
#include <math.h>

extern int own_sinf_calls, own_sqrtf_calls; /* in the program (own_libm.c) */

float sinf(float x)
{
    ++own_sinf_calls;
    return (float)sin((double)x) + 1000.0f;
}

float sqrtf(float x)
{
    ++own_sqrtf_calls;
    return (float)sqrt((double)x) + 1000.0f;
}
