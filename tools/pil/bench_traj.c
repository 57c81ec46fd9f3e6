/* bench_traj: executed instructions of one sample (_eval) of each trajectory generator on the
 * board (firmware/port/mps2_an386: QEMU -M mps2-an386 or -M mps2-an385 with -icount shift=0, where
 * one SysTick clock is 40 executed instructions). robot-bench bench runs it (`make bench`, the
 * trajstep/ rows; `make bench-check`). The generators, their data and the two measurements of
 * each (sweep: the manual's data over its motion; worst: the costliest sample) are
 * tools/benchmarks/traj_cases.h's, the same calls as the x86 figure
 * (tools/benchmarks/bench_traj.c).
 * Method (as tools/pil/bench_pid.c): N calls over a table of times, the fewest clocks over R
 * repetitions (an interrupt taken inside a repetition only adds); the same loop calling an empty
 * function of the same prototype (one instruction, `bx lr`: naked) is subtracted, and that one
 * instruction added back: the instructions of one sample from its entry to its return. Loops of N
 * calls stay below one SysTick period (25000 clocks; the soft-float M3's arc: ~3000 instructions
 * a sample, 15000 clocks), so board_stamp_clocks is exact.
 * Output on UART0, one line per measurement: "bench_traj NAME STAT calls=N clocks=C
 * null_clocks=C0 reps=R" (STAT: sweep or worst), then "bench_traj end"; exit status 0, 1 when a
 * generator's init fails. */
#include <stdint.h>

#include "firmware/core/traj.h"
#include "firmware/port/mps2_an386/board.h"
#include "tools/pil/bench_board.h"
#include "tools/benchmarks/traj_cases.h"

#define N_CALLS TRAJ_CASES_CALLS
#define N_REPS 5u

int main(void);

__attribute__((naked, noinline)) static traj_point_f32_t null_1d(const void *self, float t_s)
{
    (void)self;
    (void)t_s;
    __asm__ volatile("bx lr");
}

__attribute__((naked, noinline)) static void null_cart(const void *self, float t_s,
                                                       traj_cart_f32_t *out)
{
    (void)self;
    (void)t_s;
    (void)out;
    __asm__ volatile("bx lr");
}

static void report(const char *name, uint32_t clocks, uint32_t null_clocks)
{
    bench_report("bench_traj", name, N_CALLS, clocks, null_clocks, N_REPS);
    bench_put("\n");
}

/* The fewest clocks of N_REPS repetitions of N_CALLS evaluations of CALL (k: the call index). */
#define MEASURE(out, CALL) BENCH_MEASURE(out, N_CALLS, N_REPS, CALL)

static traj_cases_t cases;
static volatile traj_point_f32_t sink_1d;
static traj_cart_f32_t sink_cart;
static float t[N_CALLS];
static float tw[N_CALLS];

int main(void)
{
    uint32_t n0 = 0u;
    uint32_t n1 = 0u;
    uint32_t c0 = 0u;
    uint32_t c1 = 0u;
    board_init();
    if (traj_cases_init(&cases) != 0) {
        bench_put("bench_traj init failed\n");
        board_tx_flush();
        return 1;
    }
    traj_cases_times(0.0f, 2.0f, t, N_CALLS);
    MEASURE(n0, sink_1d = null_1d(&cases, t[k]));
    MEASURE(c0, null_cart(&cases, t[k], &sink_cart));
/* Both measurements of one generator: the sweep over [T0, T1], then the worst case at TW. */
#define X1(NAME, FN, G, T0, T1, GW, TW)                                                            \
    traj_cases_times(T0, T1, t, N_CALLS);                                                          \
    traj_cases_times(TW, TW, tw, N_CALLS);                                                         \
    MEASURE(n1, sink_1d = FN(G, t[k]));                                                            \
    report(#NAME " sweep", n1, n0);                                                                \
    MEASURE(n1, sink_1d = FN(GW, tw[k]));                                                          \
    report(#NAME " worst", n1, n0);
#define XC(NAME, FN, G, T0, T1, GW, TW)                                                            \
    traj_cases_times(T0, T1, t, N_CALLS);                                                          \
    traj_cases_times(TW, TW, tw, N_CALLS);                                                         \
    MEASURE(c1, FN(G, t[k], &sink_cart));                                                          \
    report(#NAME " sweep", c1, c0);                                                                \
    MEASURE(c1, FN(GW, tw[k], &sink_cart));                                                        \
    report(#NAME " worst", c1, c0);
    TRAJ_CASES(X1, XC, (&cases))
#undef X1
#undef XC
    bench_put("bench_traj end\n");
    board_tx_flush();
    return 0;
}
