/*
 * firmware/port/mps2_an386/board.h - the board layer of the bare-metal image for QEMU's
 * `-M mps2-an386` (Arm MPS2 with the AN386 FPGA image: Cortex-M4 with FPU, CMSDK peripherals,
 * 25 MHz system clock): SysTick, two CMSDK APB UARTs, semihosting. The only code of the image that
 * touches registers (with startup.c). Register layouts are written from the Cortex-M4 generic
 * user guide (SysTick, SCB, NVIC) and the Cortex-M System Design Kit TRM (APB UART); the addresses
 * and interrupt lines are the AN386's (UART0 0x40004000, RX IRQ 0, TX IRQ 1; UART1 0x40005000).
 * QEMU's `-M mps2-an385` (AN385: Cortex-M3 without FPU) has the same map, UARTs and SysTick: the
 * same sources build for it with -mcpu=cortex-m3 -mfloat-abi=soft (make BOARD=an385).
 *
 * UART0 is the SLCAN link (interrupt driven: the RX interrupt fills a receive ring, the TX
 * interrupt drains a transmit ring); UART1 is the record channel (polled transmit only; QEMU's
 * `-serial` second argument). The rings are the image's file-scope mutable state: an interrupt
 * handler reaches nothing else. Each ring has one writer per index (RX: ISR writes head, main
 * reads tail; TX: main writes head, ISR writes tail), so no lock is needed beyond a 32-bit
 * aligned index store, which is atomic on the M3 and M4.
 *
 * Time: SysTick counts the processor clock (25 MHz: 25000 per 1 ms tick) and interrupts at 1 kHz;
 * board_ms() is the tick count. Under `qemu -icount shift=0` the virtual clock advances 1 ns per
 * executed instruction, so 1 SysTick count = 40 instructions (board_insn_now()).
 */
#ifndef FIRMWARE_PORT_MPS2_AN386_BOARD_H
#define FIRMWARE_PORT_MPS2_AN386_BOARD_H

#include <stddef.h>
#include <stdint.h>

#define BOARD_CPU_HZ 25000000u      /* QEMU's mps2 SYSCLK */
#define BOARD_TICK_HZ 1000u          /* SysTick rate: the control period */
#define BOARD_UART_BAUD 115200u      /* BAUDDIV = 25 MHz / baud (QEMU does not pace the bytes) */
/* Ring sizes from what one period carries: a state is 4 frame lines of 22 characters (88 bytes
 * in), a command 2 (44 bytes out). The main loop drains the receive ring at every wake-up, so it
 * needs the bytes that arrive during one step and its send; it holds 2.9 periods of states. A
 * full transmit ring makes board_tx wait (counted: tx_waits); it holds 1.45 periods of commands. */
#define BOARD_RX_RING 256u           /* bytes, a power of two */
#define BOARD_TX_RING 64u            /* bytes, a power of two */

/* Counters of the UART driver (since board_init; saturating). */
typedef struct {
    uint32_t rx_bytes;
    uint32_t rx_dropped;     /* received with the receive ring full (the byte is lost) */
    uint32_t rx_overrun;     /* the UART's own overrun flag (a byte lost before the ISR ran) */
    uint32_t tx_bytes;
    uint32_t tx_waits;       /* board_tx calls that waited for room in the transmit ring */
} board_uart_stats_t;

/* Clocks, UARTs, SysTick and interrupts on. Cannot fail. */
void board_init(void);

/* Milliseconds since board_init (SysTick interrupts). */
uint32_t board_ms(void);

/* A 64-bit count of processor clocks since board_init (SysTick: ms * 25000 + the current count's
 * progress). Exact to one clock; under -icount shift=0 one clock is 40 instructions. */
uint64_t board_clocks(void);

/* For short intervals (the instruction count of one control step): the SysTick counter now, and
 * the clocks from stamp a to a later stamp b, exact when less than one tick (1 ms) passed
 * between them: the counter's reload between them is undone from the two readings alone.
 * board_clocks() pairs the tick count with the counter, and the two can disagree by one tick when
 * the counter reloaded but its interrupt was not taken yet (QEMU takes interrupts between
 * translated blocks), so a difference of two board_clocks() readings can be off by +-1 ms. */
uint32_t board_stamp(void);
uint32_t board_stamp_clocks(uint32_t a, uint32_t b);

/* Sleeps until the next interrupt (WFI). In the metered image (PIL_METER 1) it also keeps the
 * meter's account of the clocks awake (board_meter_take). */
void board_wait(void);

/* The metered image (PIL_METER 1: build/pil/<scenario>-meter.elf, meter.h): clocks spent in each
 * interrupt handler's body (SysTick counter readings at its entry and exit), their entries, and
 * the sleeps. Every figure comes from differences of two counter readings less than one tick
 * apart, exact to one clock as board_stamp_clocks (the 1 ms tick count is never used: QEMU can
 * show the counter reloaded before the tick's interrupt is pending). Sums modulo 2^32 (readers
 * take differences over less than 2^32 clocks, 171 s). The image without it has none of this. */
#ifndef PIL_METER
#define PIL_METER 0
#endif
enum { board_isr_uart_rx, board_isr_uart_tx, board_isr_tick, board_isr_n };
typedef struct {
    uint32_t isr[board_isr_n];     /* clocks in the handlers' bodies */
    uint32_t isr_entries[board_isr_n];
    uint32_t isr_total;            /* the sum of isr[] */
    uint32_t isr_asleep;           /* the part of isr_total spent inside board_wait's sleeps */
    uint32_t sleeps;               /* board_wait calls */
    uint32_t origin;               /* the counter at the last take or wake-up */
    uint32_t carried;              /* clocks awake between the last take and the last sleep */
} board_meter_t;

/* One take (interrupts masked): the clocks awake since the last take (the sleeps' time out, the
 * handlers that ran while awake in), and isr_total, isr_asleep at that instant. The first take
 * starts the account. Each interval awake must be shorter than one tick (1 ms). */
typedef struct {
    uint32_t awake, isr_total, isr_asleep;
} board_meter_now_t;
void board_meter_take(board_meter_now_t *t);

const board_meter_t *board_meter(void);

/* Next received byte of UART0 into *b: 1, or 0 when the ring is empty. Never blocks. */
int board_rx(uint8_t *b);

/* Queues n bytes for UART0; waits (WFI) while the transmit ring is full. */
void board_tx(const void *p, size_t n);

/* Waits until UART0's transmit ring is empty and its last byte is sent. */
void board_tx_flush(void);

/* Writes n bytes to UART1 (polled; the record channel). */
void board_rec(const void *p, size_t n);

const board_uart_stats_t *board_uart_stats(void);

/* Stack use: the highest bytes of the stack region ever written, from the paint that startup.c
 * laid before main (0xDEADBEEF words). */
size_t board_stack_peak(void);
size_t board_stack_size(void);

/* The semihosting command line (QEMU: -semihosting-config ...,arg=A,arg=B gives "A B") into buf
 * (n bytes, NUL-terminated). Returns its length, 0 when there is none. */
size_t board_cmdline(char *buf, size_t n);

/* Ends the emulation with exit status code (semihosting SYS_EXIT_EXTENDED; QEMU needs
 * -semihosting-config enable=on,target=native). Without a debugger host it stops the core. */
void board_exit(int code) __attribute__((noreturn));

#endif /* FIRMWARE_PORT_MPS2_AN386_BOARD_H */
