/* bench_pid: executed instructions of one PID step on the board (firmware/port/mps2_an386: QEMU
 * -M mps2-an386 or -M mps2-an385 with -icount shift=0, where one SysTick clock is 40 executed
 * instructions). robot-bench bench runs it (`make bench`, the pidstep/ rows; `make bench-check`).
 *
 * Side by side, in one run, each measured the same way:
 *   incr_q31      the incremental (velocity-form) PID y[n] = y[n-1] + A0 x[n] + A1 x[n-1]
 *                 + A2 x[n-2] with a 64-bit accumulator shifted right by 31 and no saturation,
 *                 as CMSIS-DSP documents its arm_pid_q31 (written here from that equation): the
 *                 comparator with every feature off (no clamp, no anti-windup, wrap-around).
 *   q16_16_off    pid_q16_16_step as PI with the features that can be off, off: kd = 0, no
 *                 anti-windup, limits at the Q16.16 range (what stays: the saturating error and
 *                 integrator, the rounding, the counters), the gains of Problem 8.4.
 *   q16_16_full   pid_q16_16_step_ff with all of them on: filtered derivative, clamp at +-20,
 *                 conditional integration, feedforward; the inputs keep it inside the limits
 *                 (the path of every unsaturated period; sat= on its line says so).
 *   q16_16_sat    the full configuration with every call in the clamp (sp - y = 30 units, kp e =
 *                 60 > 20: the output clamped and the integrator stopped on every call): the
 *                 saturated path's cost.
 *   f32_off, f32_full, f32_sat  pid_f32_step and pid_f32_step_ff with the same configurations.
 * Method: N calls over a fixed input table, the fewest clocks over R repetitions (an interrupt
 * taken inside a repetition only adds); the same loop calling an empty function of the same
 * prototype (one instruction, `bx lr`: naked) is subtracted, and that one instruction added back:
 * the figure is the instructions the step executes from its entry to its return, the count that
 * a QEMU exec trace of one call gives. Loops of N calls stay below one SysTick period (25000
 * clocks), so board_stamp_clocks is exact.
 * Output on UART0, one line per variant: "bench_pid NAME calls=N clocks=C null_clocks=C0 reps=R
 * sat=S" (S: calls of all R repetitions whose output was clamped), then "bench_pid end"; exit status 0. */
#include <stdint.h>

#include "firmware/core/pid.h"
#include "firmware/port/mps2_an386/board.h"
#include "tools/pil/bench_board.h"

#define N_CALLS 200u
#define N_REPS 5u

int main(void);

typedef struct {
    int32_t a0, a1, a2; /* Q1.31 */
    int32_t x1, x2, y1; /* x[n-1], x[n-2], y[n-1] */
} incr_q31_t;

__attribute__((noinline)) static int32_t incr_q31_step(incr_q31_t *s, int32_t x)
{
    int64_t acc = (int64_t)s->a0 * x;
    acc += (int64_t)s->a1 * s->x1;
    acc += (int64_t)s->a2 * s->x2;
    /* the documented form's wrap-around: GCC (this file is GCC-only) shifts a negative value
     * arithmetically and converts to int32 modulo 2^32 */
    const int32_t out = (int32_t)((uint32_t)(int32_t)(acc >> 31) + (uint32_t)s->y1);
    s->x2 = s->x1;
    s->x1 = x;
    s->y1 = out;
    return out;
}

/* The empty functions: exactly one instruction each. */
__attribute__((naked, noinline)) static int32_t null_incr(incr_q31_t *s, int32_t x)
{
    (void)s;
    (void)x;
    __asm__ volatile("bx lr");
}
__attribute__((naked, noinline)) static q16_16_t null_q(pid_q16_16_t *s, q16_16_t sp, q16_16_t y)
{
    (void)s;
    (void)sp;
    (void)y;
    __asm__ volatile("bx lr");
}
__attribute__((naked, noinline)) static q16_16_t null_q_ff(pid_q16_16_t *s, q16_16_t sp, q16_16_t y,
                                                           q16_16_t ff)
{
    (void)s;
    (void)sp;
    (void)y;
    (void)ff;
    __asm__ volatile("bx lr");
}
__attribute__((naked, noinline)) static float null_f(pid_f32_t *s, float sp, float y)
{
    (void)s;
    (void)sp;
    (void)y;
    __asm__ volatile("bx lr");
}
__attribute__((naked, noinline)) static float null_f_ff(pid_f32_t *s, float sp, float y, float ff)
{
    (void)s;
    (void)sp;
    (void)y;
    (void)ff;
    __asm__ volatile("bx lr");
}

static void report(const char *name, uint32_t clocks, uint32_t null_clocks, uint32_t sat)
{
    bench_report("bench_pid", name, N_CALLS, clocks, null_clocks, N_REPS);
    bench_put(" sat=");
    bench_put_u32(sat);
    bench_put("\n");
}

/* The fewest clocks of N_REPS repetitions of N_CALLS evaluations of CALL (k: the call index). */
#define MEASURE(out, CALL) BENCH_MEASURE(out, N_CALLS, N_REPS, sink = (CALL))

int main(void)
{
    board_init();
    volatile int32_t sink_i = 0;
    volatile float sink_f = 0.0f;
    q16_16_t e[N_CALLS], sp[N_CALLS], y[N_CALLS];
    float e_f[N_CALLS], sp_f[N_CALLS], y_f[N_CALLS];
    uint32_t x = 12345u;
    for (unsigned k = 0u; k < N_CALLS; k++) {
        x = x * 1103515245u + 12345u; /* a fixed LCG: the same table every run */
        const int32_t r = (int32_t)(x >> 1) - (int32_t)0x40000000;
        e[k] = r / 4096;         /* |e| < 2^18 in Q16.16: 4 units (no saturation, 8.4's gains) */
        sp[k] = r / 16384;       /* |sp| < 1 unit */
        y[k] = (r % 65536) / 2;  /* |y| < 0.5 unit, a fresh value each call (the derivative) */
        e_f[k] = (float)e[k] / 65536.0f;
        sp_f[k] = (float)sp[k] / 65536.0f;
        y_f[k] = (float)y[k] / 65536.0f;
    }
    const q16_16_t ff = 1000;
    const float ff_f = (float)ff / 65536.0f;
    const q16_16_t sp_sat = 30 * 65536; /* |y| < 0.5: e > 29.5, kp e > 59 > u_max = 20 */
    const float sp_sat_f = 30.0f;
    /* Problem 8.4's PI (K = 0.0013, T = 72 s: kp = 0.0936, ki = 0.0013), every feature off */
    const pid_cfg_t off = {0.0936f, 0.0013f, 0.0f, 0.0f, 1e-3f, -32768.0f, 32767.0f, false};
    const pid_cfg_t full = {2.0f, 10.0f, 0.05f, 0.01f, 1e-3f, -20.0f, 20.0f, true};
    incr_q31_t c = {1 << 28, -(1 << 27), 1 << 20, 0, 0, 0};
    pid_q16_16_t q;
    pid_f32_t f;
    uint32_t n0 = 0u, n1 = 0u;
/* One line: INIT (a pid_status_t: the configuration), then the empty call and the step. */
#define VARIANT(NAME, INIT, NULL_CALL, CALL, SAT)                                                  \
    do {                                                                                           \
        if ((INIT) != pid_status_ok) {                                                             \
            return 1;                                                                              \
        }                                                                                          \
        MEASURE(n0, NULL_CALL);                                                                    \
        MEASURE(n1, CALL);                                                                         \
        report(NAME, n1, n0, SAT);                                                                 \
    } while (0)
#define sink sink_i
    VARIANT("incr_q31", pid_status_ok, null_incr(&c, e[k]), incr_q31_step(&c, e[k]), 0u);
    VARIANT("q16_16_off", pid_q16_16_init(&q, &off), null_q(&q, e[k], 0), pid_q16_16_step(&q, e[k], 0),
            q.err.sat_output);
    VARIANT("q16_16_full", pid_q16_16_init(&q, &full), null_q_ff(&q, sp[k], y[k], ff),
            pid_q16_16_step_ff(&q, sp[k], y[k], ff), q.err.sat_output);
    VARIANT("q16_16_sat", pid_q16_16_init(&q, &full), null_q_ff(&q, sp_sat, y[k], ff),
            pid_q16_16_step_ff(&q, sp_sat, y[k], ff), q.err.sat_output);
#undef sink
#define sink sink_f
    VARIANT("f32_off", pid_f32_init(&f, &off), null_f(&f, e_f[k], 0.0f), pid_f32_step(&f, e_f[k], 0.0f),
            f.err.sat_output);
    VARIANT("f32_full", pid_f32_init(&f, &full), null_f_ff(&f, sp_f[k], y_f[k], ff_f),
            pid_f32_step_ff(&f, sp_f[k], y_f[k], ff_f), f.err.sat_output);
    VARIANT("f32_sat", pid_f32_init(&f, &full), null_f_ff(&f, sp_sat_f, y_f[k], ff_f),
            pid_f32_step_ff(&f, sp_sat_f, y_f[k], ff_f), f.err.sat_output);
#undef sink
    (void)sink_i; /* read once: the stores above are the calls' uses */
    (void)sink_f;
    bench_put("bench_pid end\n");
    board_tx_flush();
    return 0;
}
