/* tools/pil/bench_board.h - what the board's benchmark programs (tools/pil/bench_pid.c,
 * tools/pil/bench_traj.c) share: writing their result lines on UART0 and the measurement loop.
 * Header only; include after firmware/port/mps2_an386/board.h. */
#ifndef TOOLS_PIL_BENCH_BOARD_H
#define TOOLS_PIL_BENCH_BOARD_H

#include <stdint.h>

#include "firmware/port/mps2_an386/board.h"

static inline void bench_put(const char *s)
{
    unsigned n = 0u;
    while (s[n] != '\0') {
        n++;
    }
    board_tx(s, n);
}

static inline void bench_put_u32(uint32_t v)
{
    char b[11];
    unsigned i = sizeof b;
    do {
        b[--i] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u);
    board_tx(&b[i], sizeof b - i);
}

/* "PROG NAME calls=N clocks=C null_clocks=C0 reps=R" (no end of line: a program may add fields). */
static inline void bench_report(const char *prog, const char *name, uint32_t calls,
                                uint32_t clocks, uint32_t null_clocks, uint32_t reps)
{
    bench_put(prog);
    bench_put(" ");
    bench_put(name);
    bench_put(" calls=");
    bench_put_u32(calls);
    bench_put(" clocks=");
    bench_put_u32(clocks);
    bench_put(" null_clocks=");
    bench_put_u32(null_clocks);
    bench_put(" reps=");
    bench_put_u32(reps);
}

static inline uint32_t bench_less(uint32_t best, uint32_t c)
{
    return (c < best) ? c : best;
}

/* The fewest clocks of N_REPS repetitions of N_CALLS executions of the statement STMT (k: the
 * call index), into out: an interrupt taken inside a repetition only adds. */
#define BENCH_MEASURE(out, N_CALLS, N_REPS, STMT)                                                  \
    do {                                                                                           \
        uint32_t best_ = UINT32_MAX;                                                               \
        for (unsigned r_ = 0u; r_ < (N_REPS); r_++) {                                              \
            const uint32_t t0_ = board_stamp();                                                    \
            for (unsigned k = 0u; k < (N_CALLS); k++) {                                            \
                STMT;                                                                              \
            }                                                                                      \
            best_ = bench_less(best_, board_stamp_clocks(t0_, board_stamp()));                     \
        }                                                                                          \
        (out) = best_;                                                                             \
    } while (0)

#endif /* TOOLS_PIL_BENCH_BOARD_H */
