/* qemu_harness.h — what the measuring programs of examples/c/mcu share on QEMU's
 * mps2-an386 (Cortex-M4F): semihosting output and file reads from the host's
 * working directory and the fixture's little-endian values, the SysTick counter (under `-icount shift=0` it ticks every 40
 * instructions: 25 MHz core clock) and stack painting below the caller's frame. */
#ifndef COMANIP_QEMU_HARNESS_H
#define COMANIP_QEMU_HARNESS_H

#include <stdint.h>
#include <string.h>

/* ---- semihosting ---- */
static inline int32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

static inline void out(const char *s) { semihost(0x04u, s); /* SYS_WRITE0 */ }

/* Prints `key value\n` (key up to 40 characters). */
static inline void out_kv(const char *key, uint64_t v)
{
    char buf[64];
    char digits[21];
    int n = 0, i = 0;
    do {
        digits[n++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v && n < 20);
    while (*key && i < 40) buf[i++] = *key++;
    buf[i++] = ' ';
    while (n) buf[i++] = digits[--n];
    buf[i++] = '\n';
    buf[i] = '\0';
    out(buf);
}

/* Opens `name` for binary reading; a negative handle on failure. */
static inline int32_t file_open(const char *name)
{
    uint32_t block[3] = {(uint32_t)(uintptr_t)name, 1u /* "rb" */, (uint32_t)strlen(name)};
    return semihost(0x01u, block);
}

/* Reads exactly `len` bytes; 1 on success. */
static inline int file_read(int32_t fd, void *buf, uint32_t len)
{
    uint32_t block[3] = {(uint32_t)fd, (uint32_t)(uintptr_t)buf, len};
    return semihost(0x06u, block) == 0; /* returns the bytes not read */
}

static inline void file_close(int32_t fd)
{
    uint32_t block[1] = {(uint32_t)fd};
    semihost(0x02u, block);
}

/* Fixture values (little-endian on the host and the target). */
static inline double get_f64(const uint8_t *p)
{
    double x;
    memcpy(&x, p, 8);
    return x;
}

static inline uint32_t get_u32(const uint8_t *p)
{
    uint32_t x;
    memcpy(&x, p, 4);
    return x;
}

/* ---- SysTick ---- */
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static inline uint32_t now(void) { return SYST_CVR; }
/* Ticks from `a` to `b` of the 24-bit down-counter. */
static inline uint32_t elapsed(uint32_t a, uint32_t b) { return (a - b) & 0x00FFFFFFu; }

/* ---- stack painting below the caller's frame ---- */
#define PAINT_BYTES (32u * 1024u)
#define PATTERN 0xCCCCCCCCu
static uintptr_t paint_top; /* the frame the last paint() started below */

static __attribute__((noinline, unused)) uintptr_t sp_now(void)
{
    uintptr_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

/* Paints PAINT_BYTES of stack below the caller's frame. */
static __attribute__((noinline, unused)) void paint(void)
{
    uintptr_t p;
    paint_top = sp_now() & ~(uintptr_t)7u;
    for (p = paint_top - 64u; p > paint_top - PAINT_BYTES; p -= 4u) *(volatile uint32_t *)p = PATTERN;
}

/* Deepest word overwritten since paint(), in bytes below its frame. */
static __attribute__((noinline, unused)) uint32_t stack_depth(void)
{
    uintptr_t p = paint_top - PAINT_BYTES + 4u;
    while (p < paint_top - 64u && *(volatile uint32_t *)p == PATTERN) p += 4u;
    return (uint32_t)(paint_top - p);
}

#endif
