/* firmware/port/mps2_an386/board.c - SysTick, the CMSDK APB UARTs and semihosting of the AN386
 * (board.h). */
#include "firmware/port/mps2_an386/board.h"

#define REG(a) (*(volatile uint32_t *)(uintptr_t)(a))

/* SysTick and NVIC (Cortex-M4 generic user guide 4.2, 4.4) */
#define SYST_CSR REG(0xE000E010u)
#define SYST_RVR REG(0xE000E014u)
#define SYST_CVR REG(0xE000E018u)
#define SYST_CSR_ENABLE 0x1u
#define SYST_CSR_TICKINT 0x2u
#define SYST_CSR_CLKSOURCE 0x4u /* processor clock */
#define NVIC_ISER0 REG(0xE000E100u)
#define NVIC_IPR_BASE 0xE000E400u
#define SCB_SHPR3 REG(0xE000ED20u)

/* CMSDK APB UART (Cortex-M System Design Kit TRM, APB UART): offsets from the base */
#define UART0_BASE 0x40004000u
#define UART1_BASE 0x40005000u
#define UART_DATA(b) REG((b) + 0x000u)
#define UART_STATE(b) REG((b) + 0x004u)
#define UART_CTRL(b) REG((b) + 0x008u)
#define UART_INTSTATUS(b) REG((b) + 0x00Cu) /* read: status; write 1: clear */
#define UART_BAUDDIV(b) REG((b) + 0x010u)
#define UART_STATE_TXFULL 0x1u
#define UART_STATE_RXFULL 0x2u
#define UART_STATE_TXOVR 0x4u
#define UART_STATE_RXOVR 0x8u
#define UART_CTRL_TXEN 0x1u
#define UART_CTRL_RXEN 0x2u
#define UART_CTRL_TXINT 0x4u
#define UART_CTRL_RXINT 0x8u
#define UART_INT_TX 0x1u
#define UART_INT_RX 0x2u
#define UART0_RX_IRQ 0u
#define UART0_TX_IRQ 1u

#define TICK_LOAD (BOARD_CPU_HZ / BOARD_TICK_HZ)
#define STACK_PAINT 0xDEADBEEFu

/* The interrupt handlers' state: the image's only file-scope mutable variables (board.h). */
static volatile uint32_t g_ms;
static uint8_t g_rx[BOARD_RX_RING];
static volatile uint32_t g_rx_head; /* written by the RX ISR */
static volatile uint32_t g_rx_tail; /* written by the main loop */
static uint8_t g_tx[BOARD_TX_RING];
static volatile uint32_t g_tx_head; /* written by the main loop */
static volatile uint32_t g_tx_tail; /* written by the TX ISR */
static volatile uint32_t g_tx_busy; /* a byte is in the UART's transmit buffer */
static volatile board_uart_stats_t g_stats;
#if PIL_METER
static volatile board_meter_t g_meter; /* written by the handlers and board_wait */
#endif

extern uint32_t _sstack[], _estack[]; /* the stack region (mps2_an386.ld) */

static void irq_off(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
}
static void irq_on(void)
{
    __asm__ volatile("cpsie i" ::: "memory");
}

static void sat_inc(volatile uint32_t *c)
{
    if (*c != UINT32_MAX) {
        *c = *c + 1u;
    }
}

#if PIL_METER
/* A metered handler's body: its clocks (the counter at entry and exit; a handler is far shorter
 * than a tick) into g_meter. */
static void isr_end(unsigned k, uint32_t t0)
{
    const uint32_t d = board_stamp_clocks(t0, SYST_CVR);
    g_meter.isr[k] = g_meter.isr[k] + d;
    g_meter.isr_total = g_meter.isr_total + d;
    g_meter.isr_entries[k] = g_meter.isr_entries[k] + 1u;
}
#define ISR_BEGIN const uint32_t t0 = SYST_CVR
#define ISR_END(k) isr_end((k), t0)
#else
#define ISR_BEGIN (void)0
#define ISR_END(k) (void)0
#endif

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    ISR_BEGIN;
    g_ms = g_ms + 1u;
    ISR_END(board_isr_tick);
}

static void uart0_rx_body(void)
{
    UART_INTSTATUS(UART0_BASE) = UART_INT_RX;
    if (UART_STATE(UART0_BASE) & UART_STATE_RXOVR) {
        UART_STATE(UART0_BASE) = UART_STATE_RXOVR;
        sat_inc(&g_stats.rx_overrun);
    }
    while (UART_STATE(UART0_BASE) & UART_STATE_RXFULL) {
        const uint8_t b = (uint8_t)UART_DATA(UART0_BASE);
        const uint32_t h = g_rx_head;
        if (h - g_rx_tail >= BOARD_RX_RING) {
            sat_inc(&g_stats.rx_dropped);
            continue;
        }
        g_rx[h & (BOARD_RX_RING - 1u)] = b;
        g_rx_head = h + 1u;
        sat_inc(&g_stats.rx_bytes);
    }
}

void uart0_rx_handler(void);
void uart0_rx_handler(void)
{
    ISR_BEGIN;
    uart0_rx_body();
    ISR_END(board_isr_uart_rx);
}

static void uart0_tx_body(void)
{
    UART_INTSTATUS(UART0_BASE) = UART_INT_TX;
    const uint32_t t = g_tx_tail;
    if (t != g_tx_head && !(UART_STATE(UART0_BASE) & UART_STATE_TXFULL)) {
        UART_DATA(UART0_BASE) = g_tx[t & (BOARD_TX_RING - 1u)];
        g_tx_tail = t + 1u;
        sat_inc(&g_stats.tx_bytes);
    } else if (t == g_tx_head) {
        g_tx_busy = 0u;
    }
}

void uart0_tx_handler(void);
void uart0_tx_handler(void)
{
    ISR_BEGIN;
    uart0_tx_body();
    ISR_END(board_isr_uart_tx);
}

void board_init(void)
{
    UART_BAUDDIV(UART0_BASE) = BOARD_CPU_HZ / BOARD_UART_BAUD;
    UART_CTRL(UART0_BASE) = UART_CTRL_TXEN | UART_CTRL_RXEN | UART_CTRL_TXINT | UART_CTRL_RXINT;
    UART_BAUDDIV(UART1_BASE) = BOARD_CPU_HZ / BOARD_UART_BAUD;
    UART_CTRL(UART1_BASE) = UART_CTRL_TXEN;
    /* UART interrupts above SysTick's priority does not matter here: neither preempts for long */
    REG(NVIC_IPR_BASE) = 0x80808080u;
    NVIC_ISER0 = (1u << UART0_RX_IRQ) | (1u << UART0_TX_IRQ);
    SCB_SHPR3 = (SCB_SHPR3 & 0x00FFFFFFu) | 0x40000000u;
    SYST_RVR = TICK_LOAD - 1u;
    SYST_CVR = 0u;
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_TICKINT | SYST_CSR_CLKSOURCE;
    irq_on();
}

uint32_t board_ms(void)
{
    return g_ms;
}

uint64_t board_clocks(void)
{
    uint32_t m1, v, m2;
    do {
        m1 = g_ms;
        v = SYST_CVR;
        m2 = g_ms;
    } while (m1 != m2);
    return (uint64_t)m1 * TICK_LOAD + (uint64_t)(TICK_LOAD - 1u - v);
}

uint32_t board_stamp(void)
{
    return SYST_CVR;
}

uint32_t board_stamp_clocks(uint32_t a, uint32_t b)
{
    return b <= a ? a - b : a + TICK_LOAD - b; /* counts down; reloads TICK_LOAD - 1 after 0 */
}

static void wfi(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

#if !PIL_METER
void board_wait(void)
{
    wfi();
}
#else
static uint32_t primask_off(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask" : "=r"(primask));
    irq_off();
    return primask;
}

static void primask_restore(uint32_t primask)
{
    if ((primask & 1u) == 0u) {
        irq_on();
    }
}

/* The sleep's own span is no one's: the clocks awake up to it are carried to the next take, the
 * handlers inside it are counted apart (isr_asleep), and the account resumes at the wake-up. */
void board_wait(void)
{
    uint32_t pm = primask_off();
    const uint32_t s0 = SYST_CVR;
    const uint32_t i0 = g_meter.isr_total;
    g_meter.carried = g_meter.carried + board_stamp_clocks(g_meter.origin, s0);
    primask_restore(pm);
    wfi();
    pm = primask_off();
    g_meter.origin = SYST_CVR;
    g_meter.isr_asleep = g_meter.isr_asleep + (g_meter.isr_total - i0);
    g_meter.sleeps = g_meter.sleeps + 1u;
    primask_restore(pm);
}

void board_meter_take(board_meter_now_t *t)
{
    const uint32_t pm = primask_off();
    const uint32_t now = SYST_CVR;
    t->awake = g_meter.carried + board_stamp_clocks(g_meter.origin, now);
    g_meter.carried = 0u;
    g_meter.origin = now;
    t->isr_total = g_meter.isr_total;
    t->isr_asleep = g_meter.isr_asleep;
    primask_restore(pm);
}

const board_meter_t *board_meter(void)
{
    return (const board_meter_t *)&g_meter;
}
#endif /* PIL_METER */

int board_rx(uint8_t *b)
{
    const uint32_t t = g_rx_tail;
    if (t == g_rx_head) {
        return 0;
    }
    *b = g_rx[t & (BOARD_RX_RING - 1u)];
    g_rx_tail = t + 1u;
    return 1;
}

void board_tx(const void *p, size_t n)
{
    const uint8_t *s = p;
    for (size_t i = 0u; i < n; ++i) {
        int waited = 0;
        for (;;) {
            irq_off();
            if (!g_tx_busy && !(UART_STATE(UART0_BASE) & UART_STATE_TXFULL)) {
                g_tx_busy = 1u;
                UART_DATA(UART0_BASE) = s[i];
                sat_inc(&g_stats.tx_bytes);
                break;
            }
            if (g_tx_head - g_tx_tail < BOARD_TX_RING) {
                g_tx[g_tx_head & (BOARD_TX_RING - 1u)] = s[i];
                g_tx_head = g_tx_head + 1u;
                break;
            }
            irq_on();
            if (!waited) {
                sat_inc(&g_stats.tx_waits);
                waited = 1;
            }
            board_wait();
        }
        irq_on();
    }
}

void board_tx_flush(void)
{
    while (g_tx_busy) {
        board_wait();
    }
}

void board_rec(const void *p, size_t n)
{
    const uint8_t *s = p;
    for (size_t i = 0u; i < n; ++i) {
        while (UART_STATE(UART1_BASE) & UART_STATE_TXFULL) {
        }
        UART_DATA(UART1_BASE) = s[i];
    }
}

const board_uart_stats_t *board_uart_stats(void)
{
    return (const board_uart_stats_t *)&g_stats;
}

size_t board_stack_peak(void)
{
    const uint32_t *w = _sstack;
    while (w < _estack && *w == STACK_PAINT) {
        ++w;
    }
    return (size_t)((uintptr_t)_estack - (uintptr_t)w);
}

size_t board_stack_size(void)
{
    return (size_t)((uintptr_t)_estack - (uintptr_t)_sstack);
}

/* Semihosting (Arm semihosting v2): BKPT 0xAB with the operation in r0 and its argument in r1. */
#define SYS_GET_CMDLINE 0x15u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

size_t board_cmdline(char *buf, size_t n)
{
    if (n == 0u) {
        return 0u;
    }
    uint32_t block[2] = {(uint32_t)(uintptr_t)buf, (uint32_t)n};
    if (semihost(SYS_GET_CMDLINE, block) != 0u || block[1] >= n) {
        buf[0] = '\0';
        return 0u;
    }
    buf[block[1]] = '\0';
    return block[1];
}

void board_exit(int code)
{
    board_tx_flush();
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
    (void)semihost(SYS_EXIT_EXTENDED, block);
    for (;;) {
        irq_off();
        board_wait();
    }
}
