/*
 * tools/benchmarks/bench_traj.c - x86-64 instructions of one sample of each trajectory generator
 * (firmware/core/traj.h; the cases of tools/benchmarks/traj_cases.h). Not a CMocka test:
 * robot-bench bench runs it (the trajstep/x86 rows) as
 *   valgrind --tool=callgrind --dump-before=bench_traj_mark --callgrind-out-file=F bench_traj
 * main calls bench_traj_mark() right before and right after each measurement, so callgrind's
 * dump F.(2k+2) holds measurement k alone (F.1 is the start-up, the odd ones the set-up between
 * two measurements, F the end); after the last one main prints, one line per measurement in
 * order, "bench_traj NAME STAT calls=N" (STAT: sweep, worst, or null for the empty functions).
 * A measurement is N calls of one eval from one loop; the same loop calling an empty function
 * of the same prototype (one instruction, `ret`: naked) is measured too, so instructions per
 * sample = (Ir(eval) - Ir(null)) / N + 1, from entry to return, as the board's figure
 * (tools/pil/bench_traj.c). Without valgrind it runs the same calls and prints the same lines
 * (a smoke run). Exit status 0, 1 when a generator's init fails.
 */
#include <stdio.h>

#include "firmware/core/traj.h"
#include "tools/benchmarks/traj_cases.h"

#define N_CALLS TRAJ_CASES_CALLS

void bench_traj_mark(void);
/* Not static and not inlined: callgrind's --dump-before names it. */
__attribute__((noinline)) void bench_traj_mark(void)
{
    __asm__ volatile("");
}

__attribute__((naked, noinline)) static traj_point_f32_t null_1d(const void *self, float t_s)
{
    (void)self;
    (void)t_s;
    __asm__ volatile("ret");
}

__attribute__((naked, noinline)) static void null_cart(const void *self, float t_s,
                                                       traj_cart_f32_t *out)
{
    (void)self;
    (void)t_s;
    (void)out;
    __asm__ volatile("ret");
}

static traj_cases_t cases;
static volatile traj_point_f32_t sink_1d;
static traj_cart_f32_t sink_cart;
static const char *labels[64];
static unsigned n_labels;

#define MEASURE(LABEL, CALL)                                                                       \
    do {                                                                                           \
        bench_traj_mark();                                                                         \
        for (unsigned k = 0u; k < N_CALLS; k++) {                                                  \
            CALL;                                                                                  \
        }                                                                                          \
        bench_traj_mark();                                                                         \
        labels[n_labels++] = (LABEL);                                                              \
    } while (0)

/* Both measurements of one generator: the sweep over [T0, T1], then the worst case at TW. */
#define X1(NAME, FN, G, T0, T1, GW, TW)                                                            \
    traj_cases_times(T0, T1, t, N_CALLS);                                                          \
    traj_cases_times(TW, TW, tw, N_CALLS);                                                         \
    MEASURE(#NAME " sweep", sink_1d = FN(G, t[k]));                                                \
    MEASURE(#NAME " worst", sink_1d = FN(GW, tw[k]));
#define XC(NAME, FN, G, T0, T1, GW, TW)                                                            \
    traj_cases_times(T0, T1, t, N_CALLS);                                                          \
    traj_cases_times(TW, TW, tw, N_CALLS);                                                         \
    MEASURE(#NAME " sweep", FN(G, t[k], &sink_cart));                                              \
    MEASURE(#NAME " worst", FN(GW, tw[k], &sink_cart));

int main(void)
{
    static float t[N_CALLS];
    static float tw[N_CALLS];
    if (traj_cases_init(&cases) != 0) {
        fputs("bench_traj: a generator's init failed\n", stderr);
        return 1;
    }
    traj_cases_times(0.0f, 2.0f, t, N_CALLS);
    MEASURE("null_1d null", sink_1d = null_1d(&cases, t[k]));
    MEASURE("null_cart null", null_cart(&cases, t[k], &sink_cart));
    TRAJ_CASES(X1, XC, (&cases))
#undef X1
#undef XC
    for (unsigned i = 0u; i < n_labels; i++) {
        printf("bench_traj %s calls=%u\n", labels[i], N_CALLS);
    }
    return 0;
}
