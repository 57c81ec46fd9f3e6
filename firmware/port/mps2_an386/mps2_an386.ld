/* firmware/port/mps2_an386/mps2_an386.ld - the image's memory map on QEMU's mps2-an386 (AN386):
 * code in ZBT SSRAM1 (4 MB at 0x00000000, where the core fetches its vector table at reset),
 * data in ZBT SSRAM2/3 (4 MB at 0x20000000). FLASH and RAM name the roles a microcontroller gives
 * them: text + rodata + the .data image are the "flash" figure, data + bss + stack the "RAM". */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}

PIL_STACK_SIZE = DEFINED(PIL_STACK_SIZE) ? PIL_STACK_SIZE : 8K;
ENTRY(Reset_Handler)

SECTIONS
{
    .text : {
        KEEP(*(.isr_vector))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : {
        . = ALIGN(4);
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH
    .bss (NOLOAD) : {
        . = ALIGN(4);
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM
    .stack (NOLOAD) : {
        . = ALIGN(8);
        _sstack = .;
        . = . + PIL_STACK_SIZE;
        . = ALIGN(8);
        _estack = .;
    } > RAM
    /DISCARD/ : { *(.init) *(.fini) }
}
