/* firmware/port/mps2_an386/startup.c - reset and the vector table of the image: .data copied from
 * its load address, .bss zeroed, the stack painted (board_stack_peak), the FPU enabled (CPACR
 * CP10/CP11 full access) when the image is built for it (hard-float Cortex-M4F; the soft-float
 * Cortex-M3 build for mps2-an385 has no FPU and skips it), then main(). A fault or an unexpected
 * interrupt ends the emulation with exit status 3 (semihosting). */
#include <stdint.h>

#include "firmware/port/mps2_an386/board.h"

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define STACK_PAINT 0xDEADBEEFu
#define N_IRQ 32 /* QEMU's AN386 NVIC */
#define EXIT_FAULT 3

/* mps2_an386.ld */
extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _sstack[], _estack[];

int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void);
void uart0_rx_handler(void);
void uart0_tx_handler(void);

void Default_Handler(void)
{
    board_exit(EXIT_FAULT);
}

void Reset_Handler(void)
{
    for (uint32_t *s = _sidata, *d = _sdata; d < _edata;) {
        *d++ = *s++;
    }
    for (uint32_t *d = _sbss; d < _ebss;) {
        *d++ = 0u;
    }
    /* paint the stack below the reset handler's own frame (64 bytes of margin) */
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t *d = _sstack; d < sp - 16; ++d) {
        *d = STACK_PAINT;
    }
#if defined(__ARM_FP)
    SCB_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    board_exit(main());
}

typedef void (*vector_t)(void);
/* The table the core reads at reset (VTOR = 0): the initial stack pointer, then the handlers. */
typedef struct {
    uint32_t *sp;
    vector_t handler[15 + N_IRQ];
} vector_table_t;

#define D Default_Handler
#define D8 D, D, D, D, D, D, D, D
__attribute__((section(".isr_vector"), used)) static const vector_table_t vectors = {
    _estack,
    {
        Reset_Handler, D, D, D, D, D, /* reset, NMI, HardFault, MemManage, BusFault, UsageFault */
        D, D, D, D,                   /* reserved */
        D, D, D, D,                   /* SVCall, DebugMon, reserved, PendSV */
        SysTick_Handler,
        uart0_rx_handler, uart0_tx_handler, D, D, D, D, D, D, /* IRQ 0-7 */
        D8, D8, D8,                                           /* IRQ 8-31 */
    },
};
