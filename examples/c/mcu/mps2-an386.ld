/* Linker script for a Cortex-M4F board with the memory map of QEMU's mps2-an386:
 * 4 MiB flash-like code memory at 0x0, 4 MiB RAM at 0x2000_0000 (for a real part, set
 * the two LENGTHs, and ORIGINs, to its flash and RAM). Code, read-only data and the
 * initial values of .data (load address _sidata) are in FLASH; .data (_sdata.._edata)
 * and .bss (_sbss.._ebss) in RAM, copied and zeroed by startup.c; the heap (newlib's
 * sbrk) starts at `end`; the stack starts at the top of RAM (_estack) and grows down. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
    .text : { *(.text*) *(.glue_7*) *(.eh_frame*) KEEP(*(.init)) KEEP(*(.fini)) } > FLASH
    .rodata : { *(.rodata*) } > FLASH
    .ARM.exidx : { __exidx_start = .; *(.ARM.exidx*) __exidx_end = .; } > FLASH
    .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array)) PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
    .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(.init_array*)) PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
    .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(.fini_array*)) PROVIDE_HIDDEN(__fini_array_end = .); } > FLASH
    .data : ALIGN(4) { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
    _sidata = LOADADDR(.data);
    .bss (NOLOAD) : ALIGN(4) { _sbss = .; __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(8); _ebss = .; __bss_end__ = .; } > RAM
    end = .;
    __end__ = .;
    _estack = ORIGIN(RAM) + LENGTH(RAM);
    __stack = _estack;
}
