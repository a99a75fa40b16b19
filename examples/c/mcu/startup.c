/* Cortex-M4F start-up for firmware_main.c, as on a real board: the vector table's
 * first word puts the stack at the top of RAM (_estack, from the linker script);
 * Reset_Handler copies .data from its load address in flash (_sidata) to RAM
 * (_sdata.._edata), zeroes .bss (_sbss.._ebss), enables the FPU, runs the C
 * library's constructors and main. No C run-time start file is linked
 * (-nostartfiles). For the run under QEMU (mps2-an386) the C library's stdio goes
 * through semihosting (newlib's rdimon: --specs=rdimon.specs, initialised here);
 * on a board without a debugger, link --specs=nano.specs and retarget _write.
 * main's return value, or 3 for a fault (e.g. the Rust library's panic trap), or 4
 * if .data was not copied, ends the QEMU run as its exit status. */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(void);
extern void __libc_init_array(void);
extern void initialise_monitor_handles(void);

/* Initialised data: its value lives in flash until Reset_Handler copies it. */
static volatile uint32_t data_probe = 0x600dda7au;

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
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss; ++dst) *dst = 0;
    /* CPACR: full access to CP10/CP11 (the FPU) before any float code runs. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    if (data_probe != 0x600dda7au) semihost_exit(4);
    initialise_monitor_handles();
    __libc_init_array();
    semihost_exit((uint32_t)main());
}

void Fault_Handler(void) { semihost_exit(3); }

/* newlib's __libc_init_array calls _init (crti.o's, not linked here). */
void _init(void) {}

#define H(f) ((uintptr_t)(f))
__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[16] = {
    (uintptr_t)&_estack, H(Reset_Handler), H(Fault_Handler), H(Fault_Handler), H(Fault_Handler),
    H(Fault_Handler), H(Fault_Handler), 0, 0, 0, 0, H(Fault_Handler), H(Fault_Handler), 0,
    H(Fault_Handler), H(Fault_Handler),
};
