/*
 * tools/benchmarks/bench_step.c - cost of one control step (app_step) of the controller a scenario
 * configures. Not a CMocka test (no test_ prefix): robot-bench bench builds and runs it.
 *
 *   bench_step --scenario F [--steps N] [--zero] [--no-timing]
 *   bench_step --list      every kind x arithmetic of the law table (app_ctl_available), one
 *                          "kind=NAME arith=f32|q16_16" line each, in kind order
 *
 * 1. Records N closed-loop periods with the in-process harness (tools/harness/harness.h: plant +
 *    app, deterministic), keeping the wire_state_t each app_step saw.
 * 2. Replays those N states through a fresh app (app_init on the same configuration): the same
 *    inputs in the same order, so the same state sequence and branches as in the closed loop.
 *    The replay is bench_replay(), the function to count with
 *      valgrind --tool=callgrind --toggle-collect=bench_replay bench_step ... --no-timing
 *    (instructions inside it only; run with two N and take the difference over the step count).
 * 3. Unless --no-timing: the replay again, each app_step between two clock_gettime(MONOTONIC)
 *    calls; prints the median and p99 of (step time - median timer overhead), ns. The timer
 *    overhead (median of back-to-back clock_gettime pairs) is printed too.
 * --zero: replace the scenario's law by app_ctl_zero (the step's fixed cost: decoding, trajectory,
 *    clamps) after loading.
 *
 * Output: one line of key=value pairs:
 *   kind=ct_ff arith=q16_16 steps=N timer_ns=T median_ns=M p99_ns=P
 * Exit status: 0 ok, 1 runtime failure, 2 usage or scenario error (one line on stderr).
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/app/app.h"
#include "tools/harness/harness.h"

/* Not static and not inlined: callgrind's --toggle-collect names it. */
void bench_replay(app_t *app, const wire_state_t *states, long n, wire_cmd_t *cmd);
void bench_replay(app_t *app, const wire_state_t *states, long n, wire_cmd_t *cmd)
{
    long k;
    for (k = 0; k < n; ++k) {
        app_step(app, &states[k], states[k].seq, cmd);
    }
}

static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + (long long)ts.tv_nsec;
}

static int cmp_ll(const void *a, const void *b)
{
    const long long x = *(const long long *)a, y = *(const long long *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

static harness_t h; /* large: static storage (host code) */
static app_t app;

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"scenario", required_argument, NULL, 's'},
                                         {"steps", required_argument, NULL, 'n'},
                                         {"zero", no_argument, NULL, 'z'},
                                         {"no-timing", no_argument, NULL, 't'},
                                         {"list", no_argument, NULL, 'l'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    const char *path = NULL;
    long n = 2000, k;
    int zero = 0, timing = 1, c;
    char err[512];
    wire_state_t *states;
    long long *dt;
    app_config_t cfg;
    wire_cmd_t cmd;
    long long timer_ns;
    while ((c = getopt_long(argc, argv, "s:n:ztlh", opts, NULL)) != -1) {
        switch (c) {
        case 's': path = optarg; break;
        case 'n': n = strtol(optarg, NULL, 10); break;
        case 'z': zero = 1; break;
        case 't': timing = 0; break;
        case 'l':
            for (int kind = 0; kind < (int)app_ctl_count; ++kind) {
                for (int ar = 0; ar <= 1; ++ar) {
                    if (app_ctl_available((app_ctl_kind_t)kind, (app_arith_t)ar)) {
                        printf("kind=%s arith=%s\n", app_ctl_name((app_ctl_kind_t)kind),
                               ar ? "q16_16" : "f32");
                    }
                }
            }
            return 0;
        default:
            fputs("usage: bench_step --scenario F [--steps N] [--zero] [--no-timing] | --list\n",
                  c == 'h' ? stdout : stderr);
            return c == 'h' ? 0 : 2;
        }
    }
    if (path == NULL || n < 1 || n > 10000000) {
        fputs("bench_step: --scenario F required, --steps in 1..1e7\n", stderr);
        return 2;
    }
    if (harness_load(&h, path, err, sizeof err) != 0) {
        fprintf(stderr, "bench_step: %s\n", err);
        return 2;
    }
    cfg = h.app.cfg;
    if (zero) {
        const plant_config_t pc = h.plant.cfg;
        cfg.ctl = app_ctl_zero;
        if (harness_init(&h, &pc, &cfg) != 0) {
            fputs("bench_step: app_init refused the zero law\n", stderr);
            return 2;
        }
    }
    states = malloc((size_t)n * sizeof *states);
    dt = malloc((size_t)n * sizeof *dt);
    if (states == NULL || dt == NULL) {
        fputs("bench_step: out of memory\n", stderr);
        return 1;
    }
    for (k = 0; k < n; ++k) {
        harness_step(&h);
        states[k] = h.state;
    }
    if (app_init(&app, &cfg) != app_ok) {
        fputs("bench_step: app_init failed on the replay copy\n", stderr);
        return 1;
    }
    bench_replay(&app, states, n, &cmd);
    printf("kind=%s arith=%s steps=%ld", app_ctl_name(cfg.ctl),
           cfg.arith == app_arith_q16_16 ? "q16_16" : "f32", n);
    if (timing) {
        for (k = 0; k < n; ++k) {
            const long long t0 = now_ns();
            dt[k] = now_ns() - t0;
        }
        qsort(dt, (size_t)n, sizeof *dt, cmp_ll);
        timer_ns = dt[n / 2];
        app_reset(&app);
        for (k = 0; k < n; ++k) {
            const long long t0 = now_ns();
            app_step(&app, &states[k], states[k].seq, &cmd);
            dt[k] = now_ns() - t0 - timer_ns;
        }
        qsort(dt, (size_t)n, sizeof *dt, cmp_ll);
        printf(" timer_ns=%lld median_ns=%lld p99_ns=%lld", timer_ns, dt[n / 2],
               dt[(n * 99) / 100]);
    }
    printf("\n");
    free(states);
    free(dt);
    return 0;
}
