/* Minimal Cortex-M4F start-up for firmware_main.c under QEMU (mps2-an386):
 * vector table, FPU enable, then newlib's semihosting crt0 (`_start`, from
 * --specs=rdimon.specs) which zeroes .bss, opens the semihosting stdio, runs main
 * and exits QEMU with main's status. A fault (e.g. the Rust library's panic
 * handler trapping) exits QEMU with status 3. */
#include <stdint.h>

extern void _start(void);
extern uint32_t _estack;

static void semihost_exit(uint32_t code)
{
    /* SYS_EXIT_EXTENDED (0x20): block = {ADP_Stopped_ApplicationExit, code}. */
    uint32_t block[2] = {0x20026u, code};
    register uint32_t r0 __asm__("r0") = 0x20u;
    register uint32_t *r1 __asm__("r1") = block;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    for (;;) {
    }
}

void Reset_Handler(void)
{
    /* CPACR: full access to CP10/CP11 (the FPU) before any float code runs. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    _start();
    semihost_exit(0);
}

void Fault_Handler(void) { semihost_exit(3); }

#define H(f) ((uintptr_t)(f))
__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[16] = {
    (uintptr_t)&_estack, H(Reset_Handler), H(Fault_Handler), H(Fault_Handler), H(Fault_Handler),
    H(Fault_Handler), H(Fault_Handler), 0, 0, 0, 0, H(Fault_Handler), H(Fault_Handler), 0,
    H(Fault_Handler), H(Fault_Handler),
};
