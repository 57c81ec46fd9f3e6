/* bench_clik: executed instructions of one closed-loop inverse kinematics step (clik_step_f32,
 * firmware/core/clik.h) on the board (firmware/port/mps2_an386: QEMU -M mps2-an386 or -M
 * mps2-an385 with -icount shift=0, where one SysTick clock is 40 executed instructions), in each
 * case of Problems 3.21 and 3.22 on the set-up of docs/kinematics.md (tests/common/clik_setup.h),
 * the same calls as the x86 figure (tools/benchmarks/bench_clik.c). robot-bench bench runs it
 * (`make bench`, the clikstep/m4f and clikstep/m3 rows; `make bench-check`).
 * Method: a measurement is the 4000 periods of one run from q(0), in chunks of CHUNK steps; each
 * chunk runs N_REPS times from the same saved block state (the block is a plain struct, copied),
 * the fewest clocks kept (an interrupt taken inside a repetition only adds), then the block goes
 * on from the state after it. The same chunks calling an empty function of clik_step_f32's
 * prototype (one instruction, `bx lr`: naked) are subtracted and that one instruction added
 * back: the instructions of one step from its entry to its return, the mean over the run. A chunk
 * stays below one SysTick period (25000 clocks = 1e6 instructions; the soft-float M3's 3.21 step
 * is near 2e4 instructions: 10 steps, 2e5), so board_stamp_clocks is exact.
 * Output on UART0, one line per measurement: "bench_clik NAME sweep calls=N clocks=C
 * null_clocks=C0 reps=R", then "bench_clik end"; exit status 0, 1 when a set-up fails. */
#include <stdint.h>

#include "firmware/core/clik.h"
#include "firmware/port/mps2_an386/board.h"
#include "tests/common/clik_setup.h"
#include "tools/pil/bench_board.h"

#define N_CALLS SETUP_STEPS
#define CHUNK 10u
#define N_REPS 3u

int main(void);

__attribute__((naked, noinline)) static clik_status_t null_step(clik_f32_t *self,
                                                                const float *x_d,
                                                                const float *xdot_d,
                                                                clik_out_f32_t *out)
{
    (void)self;
    (void)x_d;
    (void)xdot_d;
    (void)out;
    __asm__ volatile("bx lr");
}

typedef clik_status_t (*step_fn)(clik_f32_t *, const float *, const float *, clik_out_f32_t *);

static float xd[N_CALLS][4];
static float xdd[N_CALLS][4];
static clik_out_f32_t sink;
static volatile clik_status_t st;
static clik_f32_t blk, saved;

/* The clocks of the run's N_CALLS steps of fn, the fewest of N_REPS per chunk summed; -1 (as
 * UINT32_MAX) when the set-up fails. */
static uint32_t measure(setup_case_t c, step_fn fn)
{
    if (setup_init(&blk, c) != clik_ok) {
        return UINT32_MAX;
    }
    for (unsigned k = 0u; k < N_CALLS; k++) {
        setup_desired(c, (float)k * SETUP_DT_S, xd[k], xdd[k]);
    }
    uint32_t total = 0u;
    for (unsigned k0 = 0u; k0 < N_CALLS; k0 += CHUNK) {
        saved = blk;
        uint32_t best = UINT32_MAX;
        for (unsigned r = 0u; r < N_REPS; r++) {
            blk = saved;
            const uint32_t t0 = board_stamp();
            for (unsigned k = k0; k < k0 + CHUNK && k < N_CALLS; k++) {
                st = fn(&blk, xd[k], xdd[k], &sink);
            }
            best = bench_less(best, board_stamp_clocks(t0, board_stamp()));
        }
        total += best;
    }
    return total;
}

int main(void)
{
    board_init();
    const uint32_t null_clocks = measure(setup_321_free, null_step);
    if (null_clocks == UINT32_MAX) {
        bench_put("bench_clik init failed\n");
        board_tx_flush();
        return 1;
    }
    for (unsigned c = 0u; c < (unsigned)setup_count; c++) {
        const uint32_t clocks = measure((setup_case_t)c, clik_step_f32);
        if (clocks == UINT32_MAX) {
            bench_put("bench_clik init failed\n");
            board_tx_flush();
            return 1;
        }
        bench_put("bench_clik ");
        bench_put(SETUP_NAMES[c]);
        bench_put(" sweep calls=");
        bench_put_u32(N_CALLS);
        bench_put(" clocks=");
        bench_put_u32(clocks);
        bench_put(" null_clocks=");
        bench_put_u32(null_clocks);
        bench_put(" reps=");
        bench_put_u32(N_REPS);
        bench_put("\n");
    }
    bench_put("bench_clik end\n");
    board_tx_flush();
    return 0;
}
