/*
 * tools/faults/loop_campaign.c - closed-loop fault injection (docs/faults.md, promises 2-5).
 *
 *   loop_campaign [--scenario F] [--loss-scenario F] [--trials N] [--loss-runs N] [--hold-s S]
 *                 [--seed S]
 *
 * The in-process loop of tools/harness (plant host_sim/plant.h + app firmware/app/app.h), stepped
 * here period by period so that the state delivered to the app can be lost or altered. Around
 * app_step runs the controller's own runtime, firmware/app/cycle.h, as every port drives it:
 *   - a delivered state is offered to it and kept only if fresh (state_fresh.h: over LCM its seq
 *     is newer; over CAN it answers a newer command, or the same one with a newer stamp); a lost
 *     or stale state leaves the app held (app_step_held);
 *   - its watchdog: N periods without a fresh state latch APP_FAULT_WATCHDOG before that
 *     period's app_step (default N = 3);
 *   - clear = the runtime's explicit clear (the controller's SIGUSR1).
 * and the simulator's command path, host_sim/cmd_latch.h stepped once per period as serve's
 * realtime loop steps it: a lost command leaves the last received one applied (zero-order hold
 * continues); after N periods without a command the input is zero (safe, not latched) until the
 * next one; the state it sends answers the last command it received (its cmd_seq).
 * Loss per transport (loss experiments): LCM, one message = one frame: lost with p; CAN, a state
 * is CAN_CODEC_STATE_FRAMES frames and a command CAN_CODEC_CMD_FRAMES, each frame lost with p
 * independently, the message lost if any frame is.
 * Deterministic (seeded splitmix64). Every period of every run checks that the command leaving
 * the app is finite and within +-u_max of its joint (promise 4); violations are counted.
 *
 * Experiments (each prints "key value" lines for robot-bench faults):
 *   watchdog   N in {3, 10}: trials with the state stream cut at a random time (after random 5 %
 *              loss before the cut): periods from the last valid state to the first all-zero
 *              output with APP_FAULT_WATCHDOG; worst case over the trials.
 *   loss       --loss-scenario (default scenarios/p8_11_loss5.ini, its [controller]
 *              watchdog_periods = N_sel): 5 % i.i.d. frame loss in BOTH directions, per transport
 *              (LCM, CAN), N = 3 and N = N_sel (and 0 % as the reference): RMS / max tracking
 *              error, watchdog trips; plus a long hold run per transport (--hold-s) counting the
 *              would-trip events (the miss run reaching N = 3, 5, N_sel; the watchdog never
 *              latches there) and the simulator's (commands) against the analytic rates
 *              (trip_rate below), and the watchdog experiment with N_sel under CAN loss.
 *   nonfinite  NaN / +inf written into the law's integrator state at a random period (a soft
 *              error): the output must stay finite; NaN -> APP_FAULT_NONFINITE latched and
 *              counted; +inf -> whatever the PI does with it, counted (fault or saturation).
 *   encoder    impossible jump (Gray word bit 14 flipped for one period), stuck word (frozen for
 *              200 ms while the arm moves), random words: jump -> APP_FAULT_ENCODER counted;
 *              stuck -> APP_FAULT_ENC_XCHECK (absolute vs incremental cross-check, app.h):
 *              periods from the freeze to the latch (worst, best) and the largest tracking
 *              error of the stuck joint until then.
 *   plant      NaN, +inf, 1e30 V and 8388.607 V (CAN-saturated) commands through the
 *              simulator's command path (plant_wire_input): rejected, counted (cmd_rejected),
 *              plant safed (zero input) for that period, plant state stays finite.
 *   latch      an encoder fault at 1.0 s, valid states after it: output stays zero until
 *              app_clear_fault() at 2.0 s, then the loop tracks again (error at 3.5 s).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/app/app.h"
#include "firmware/core/gray.h"
#include "host_sim/cmd_latch.h"
#include "host_sim/plant.h"
#include "firmware/port/host/ctl_scenario.h"
#include "firmware/app/cycle.h"
#include "host_sim/plant_wire.h"
#include "msgs/can_codec.h"
#include "msgs/wire.h"
#include "tests/common/test_rng.h"
#include "tools/harness/harness.h"

/* What the injector does to period k's state (or command) before delivery. */
typedef enum { st_deliver = 0, st_lose = 1 } deliver_t;

/* The link being modelled: the freshness rule (state_fresh.h) and frames per message. */
typedef enum { tr_lcm = 0, tr_can = 1 } transport_t;
static const char *const tr_name[2] = {"lcm", "can"};
static unsigned state_frames(transport_t t)
{
    return t == tr_can ? (unsigned)CAN_CODEC_STATE_FRAMES : 1u;
}
static unsigned cmd_frames(transport_t t)
{
    return t == tr_can ? (unsigned)CAN_CODEC_CMD_FRAMES : 1u;
}

typedef struct {
    harness_t h;                /* plant + app (harness_load); its own step is not used */
    unsigned wd_periods;        /* N (the runtime's: h.cyc) */
    uint32_t k;                 /* period */
    int64_t last_fresh_k;       /* last period with a fresh state */
    int64_t wd_trip_k;          /* first period with the watchdog latched, -1 */
    int64_t zero_k;             /* first period with zero output after the watchdog, -1 */
    transport_t tr;             /* the freshness rule of the runtime: set with loop_transport */
    cmd_latch_t sim;            /* the simulator's command path; N: serve's --watchdog-periods */
    /* checks of every period */
    uint64_t periods, nonfinite_out, over_limit_out;
    double sum_sq_e[APP_N_JOINTS], max_abs_e[APP_N_JOINTS];
    uint64_t stats_n;
    double last_e[APP_N_JOINTS];
} loop_t;

/* The link modelled: the runtime's freshness rule (LCM: seq from the sender; CAN: not) and N.
 * Before the first period only (it restarts the runtime). */
static void loop_transport(loop_t *L, transport_t tr)
{
    const cycle_cfg_t cc = {L->wd_periods, (uint8_t)(tr == tr_lcm)};
    L->tr = tr;
    cycle_init(&L->h.cyc, &cc);
}

static int loop_init(loop_t *L, const char *scenario, unsigned wd_periods)
{
    char err[256];
    memset(L, 0, sizeof *L);
    if (harness_load(&L->h, scenario, err, sizeof err) != 0) {
        fprintf(stderr, "loop_campaign: %s\n", err);
        return -1;
    }
    L->wd_periods = wd_periods;
    cmd_latch_init(&L->sim, wd_periods); /* make run / robot-bench run give both processes the same N */
    L->last_fresh_k = -1;
    L->wd_trip_k = -1;
    L->zero_k = -1;
    loop_transport(L, tr_lcm);
    return 0;
}

/* The raw state of this period, as harness_step builds it. */
static void sense(loop_t *L, wire_state_t *s)
{
    plant_sense(&L->h.plant, &L->h.sens);
    memset(s, 0, sizeof *s);
    s->seq = L->k;
    s->cmd_seq = cmd_latch_answer_seq(&L->sim); /* CMD_LATCH_NO_SEQ before any */
    s->t_send_ns = (uint64_t)L->k * 1000000u; /* serve stamps every state it sends */
    plant_wire_state(&L->h.plant, &L->h.sens, s); /* the simulator's mapping (plant_wire.h) */
}

/* One period with state s (already altered by the caller) delivered or lost (d), and the
 * command of this period delivered to the simulator or lost (dc). */
static void loop_step2(loop_t *L, const wire_state_t *s, deliver_t d, deliver_t dc, int clear)
{
    app_t *a = &L->h.app;
    /* the controller's runtime (firmware/app/cycle.h), as the port drives it */
    if (d == st_deliver && cycle_offer_state(&L->h.cyc, s) == state_fresh_yes) {
        L->last_fresh_k = L->k;
    }
    const cycle_in_t cin = {L->k, 1u, (uint8_t)clear};
    cycle_rec_t rec;
    cycle_step(&L->h.cyc, a, &cin, &L->h.cmd, &rec);
    if (rec.tripped && L->wd_trip_k < 0) {
        L->wd_trip_k = L->k;
    }
    const wire_cmd_t *c = &L->h.cmd;
    int all_zero = 1;
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        if (!isfinite(c->u[j])) {
            L->nonfinite_out++;
        } else if (fabsf(c->u[j]) > a->cfg.servo[j].u_max) {
            L->over_limit_out++;
        }
        all_zero &= (fabsf(c->u[j]) <= 0.0f || c->mode[j] == (uint8_t)wire_mode_off);
    }
    if (all_zero && (a->fault_bits & APP_FAULT_WATCHDOG) != 0u && L->zero_k < 0) {
        L->zero_k = L->k;
    }
    L->periods++;
    /* tracking error against the plant's true angle (harness.h definition) */
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const double e = (double)a->mon.q_d_rad[j] - L->h.sens.truth.q_rad[j];
        L->last_e[j] = e;
        L->sum_sq_e[j] += e * e;
        if (fabs(e) > L->max_abs_e[j]) {
            L->max_abs_e[j] = fabs(e);
        }
    }
    L->stats_n++;
    /* host_sim serve (realtime): newest command, else hold the last; safe after N */
    if (dc == st_deliver) {
        (void)cmd_latch_offer(&L->sim, c);
    }
    plant_input_t in;
    (void)cmd_latch_step(&L->sim, 1u, &L->h.plant, &in); /* with plant_wire_input's range check */
    plant_step(&L->h.plant, &in);
    L->k++;
}

static void loop_step(loop_t *L, const wire_state_t *s, deliver_t d, int clear)
{
    loop_step2(L, s, d, st_deliver, clear);
}

/* A message of n frames, each lost with probability p (all n drawn: a fixed number of draws per
 * message keeps the random stream aligned across transports). */
static deliver_t lose_frames(test_rng_t *r, double p, unsigned n)
{
    int lost = 0;
    for (unsigned i = 0; i < n; ++i) {
        lost |= test_rng_unit(r) < p;
    }
    return lost ? st_lose : st_deliver;
}

static double rms(const loop_t *L, unsigned j)
{
    return L->stats_n > 0u ? sqrt(L->sum_sq_e[j] / (double)L->stats_n) : 0.0;
}

/* Totals of the promise-4 check over every run. */
static uint64_t g_periods, g_nonfinite, g_over;
static void account(const loop_t *L)
{
    g_periods += L->periods;
    g_nonfinite += L->nonfinite_out;
    g_over += L->over_limit_out;
}

/* ------------------------------------------------------------------ the analytic trip rate */
/* Stationary per-period rate of would-trip events (a run of periods without a fresh state
 * reaching n), the reference the long hold is compared with; independent of the loop above.
 * Every state that arrives is fresh (state_fresh.h: over LCM its seq is newer; over CAN its
 * cmd_seq is newer, or it answers the same command again with a newer send stamp, as after a
 * lost command), so the runs are those of i.i.d. state losses: q_s^n (1 - q_s). (Before the
 * send-stamp rule a CAN state answering a lost command was stale, which needed a Markov chain
 * of both directions and tripped ~1.8 times as often.) */
static double trip_rate(double q_s, unsigned n)
{
    return pow(q_s, (double)n) * (1.0 - q_s);
}

/* The link of one loss experiment. */
typedef struct {
    transport_t tr;
    double p;   /* per-frame loss probability, both directions */
} lossy_t;

/* Draws this period's state and command fates for the link (no loss in period 0, as before). */
static void draw_loss(const lossy_t *lk, uint32_t k, test_rng_t *r, deliver_t *ds, deliver_t *dc)
{
    *ds = lose_frames(r, lk->p, state_frames(lk->tr));
    *dc = lose_frames(r, lk->p, cmd_frames(lk->tr));
    if (k == 0u) {
        *ds = st_deliver;
        *dc = st_deliver;
    }
}

/* ------------------------------------------------------------------ experiments */
/* lk NULL: the state stream is cut, no loss before (N <= 3) or 5 % state loss before (N > 3,
 * as before); lk given: that link's loss in both directions before the cut. */
static int exp_watchdog(const char *sc, unsigned n_wd, unsigned trials, test_rng_t *r,
                        const lossy_t *lk)
{
    static loop_t L;
    int64_t worst = -1, best = INT64_MAX;
    unsigned tripped = 0, early = 0;
    for (unsigned t = 0; t < trials; ++t) {
        if (loop_init(&L, sc, n_wd) != 0) {
            return -1;
        }
        loop_transport(&L, lk ? lk->tr : tr_lcm);
        const uint32_t cut = 300u + (uint32_t)(test_rng_next(r) % 1700u); /* 0.3 .. 2.0 s */
        const uint32_t end = cut + n_wd + 200u;
        for (uint32_t k = 0; k < end; ++k) {
            wire_state_t s;
            sense(&L, &s);
            deliver_t d = st_deliver, dc = st_deliver;
            if (lk != NULL) {
                draw_loss(lk, k, r, &d, &dc);
            } else if (k > 10u && test_rng_unit(r) < 0.05 && n_wd > 3u) {
                d = st_lose; /* random 5 % loss before the cut (N = 10: never trips on it) */
            }
            if (k >= cut) {
                d = st_lose;
            }
            loop_step2(&L, &s, d, dc, 0);
        }
        account(&L);
        if (L.wd_trip_k >= 0 && L.wd_trip_k < (int64_t)cut) {
            early++; /* tripped before the cut: not this experiment's event */
            continue;
        }
        if (L.zero_k < 0) {
            continue; /* never zero: counted as a failure by robot-bench faults (worst = -1) */
        }
        tripped++;
        const int64_t lat = L.zero_k - L.last_fresh_k;
        worst = lat > worst ? lat : worst;
        best = lat < best ? lat : best;
    }
    printf("watchdog n %u trials %u zeroed %u early %u worst_periods %lld best_periods %lld "
           "link %s p %.3f\n",
           n_wd, trials, tripped, early, (long long)worst, (long long)(best == INT64_MAX ? -1 : best),
           lk ? tr_name[lk->tr] : "state_cut", lk ? lk->p : 0.0);
    return 0;
}

/* The 8.11 run (the scenario's [sim] duration) under loss in both directions: RMS and max
 * tracking error averaged over the runs that did not trip (a tripped run's error is that of a
 * stopped arm, not of the loop under loss), trips, and the measured loss fractions. */
static int exp_loss(const char *sc, const lossy_t *lk, unsigned n_wd, unsigned runs,
                    test_rng_t *r)
{
    static loop_t L;
    double rms_sum[APP_N_JOINTS] = {0, 0}, max_e[APP_N_JOINTS] = {0, 0};
    double settled = 0.0; /* max |e| of both joints over the last 0.5 s (at rest after the motion) */
    unsigned trips = 0, ok_runs = 0;
    uint64_t n_all = 0, st_lost = 0, cmd_lost = 0, stale = 0, sim_safe = 0;
    for (unsigned t = 0; t < runs; ++t) {
        if (loop_init(&L, sc, n_wd) != 0) {
            return -1;
        }
        loop_transport(&L, lk->tr);
        const uint32_t n = (uint32_t)lround(L.h.duration_s / (double)APP_TS_S);
        for (uint32_t k = 0; k < n; ++k) {
            wire_state_t s;
            sense(&L, &s);
            deliver_t d, dc;
            draw_loss(lk, k, r, &d, &dc);
            st_lost += d == st_lose;
            cmd_lost += dc == st_lose;
            loop_step2(&L, &s, d, dc, 0);
            if (k + 500u >= n && L.wd_trip_k < 0) {
                for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
                    settled = fabs(L.last_e[j]) > settled ? fabs(L.last_e[j]) : settled;
                }
            }
        }
        account(&L);
        n_all += n;
        stale += L.h.cyc.err.stale_states;
        sim_safe += cmd_latch_counts(&L.sim)->safe_periods;
        if (L.wd_trip_k >= 0) {
            trips++;
            continue;
        }
        ok_runs++;
        for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
            rms_sum[j] += rms(&L, j);
            max_e[j] = L.max_abs_e[j] > max_e[j] ? L.max_abs_e[j] : max_e[j];
        }
    }
    printf("loss transport %s p %.3f n %u runs %u tripped_runs %u rms1 %.6g rms2 %.6g max1 %.6g "
           "max2 %.6g settled_max %.6g state_lost_frac %.4f cmd_lost_frac %.4f stale_frac %.4f "
           "sim_safe_periods %llu\n",
           tr_name[lk->tr], lk->p, n_wd, runs, trips, ok_runs ? rms_sum[0] / ok_runs : -1.0,
           ok_runs ? rms_sum[1] / ok_runs : -1.0, max_e[0], max_e[1], settled,
           (double)st_lost / (double)n_all, (double)cmd_lost / (double)n_all,
           (double)stale / (double)n_all, (unsigned long long)(sim_safe > runs ? sim_safe - runs : 0u));
    return 0;
}

/* Long hold under loss: would-trip events of the controller (its miss run reaching 3, 5 and
 * n_sel; the watchdog itself never latches here, N huge) and of the simulator (its command-less
 * run reaching 3 and n_sel; its own watchdog at n_sel, as configured), against the analytic
 * rates (trip_rate) times the number of periods. */
static int exp_trip_rate(const char *sc, const lossy_t *lk, unsigned n_sel, double seconds,
                         test_rng_t *r)
{
    static loop_t L;
    /* N the largest the runtime takes: 10 s without a state, at 5 % loss never (0.05^10000) */
    if (loop_init(&L, sc, CYCLE_WATCHDOG_MAX) != 0) {
        return -1;
    }
    loop_transport(&L, lk->tr);
    cmd_latch_init(&L.sim, n_sel);
    const unsigned thr[3] = {3u, 5u, n_sel};
    uint32_t ev[3] = {0, 0, 0}, sim_ev[2] = {0, 0}, max_run = 0, sim_max_run = 0;
    const uint32_t n = (uint32_t)lround(seconds / (double)APP_TS_S);
    for (uint32_t k = 0; k < n; ++k) {
        wire_state_t s;
        sense(&L, &s);
        deliver_t d, dc;
        draw_loss(lk, k, r, &d, &dc);
        loop_step2(&L, &s, d, dc, 0);
        for (unsigned i = 0; i < 3u; ++i) {
            ev[i] += L.h.cyc.missed == thr[i]; /* missed grows by 1: equals thr once per run */
        }
        const uint32_t sim_run = cmd_latch_periods_without_new(&L.sim);
        sim_ev[0] += sim_run == 3u;
        sim_ev[1] += sim_run == n_sel;
        max_run = L.h.cyc.missed > max_run ? L.h.cyc.missed : max_run;
        sim_max_run = sim_run > sim_max_run ? sim_run : sim_max_run;
    }
    account(&L);
    const double q_s = 1.0 - pow(1.0 - lk->p, (double)state_frames(lk->tr));
    const double q_c = 1.0 - pow(1.0 - lk->p, (double)cmd_frames(lk->tr));
    double ex[3];
    for (unsigned i = 0; i < 3u; ++i) {
        ex[i] = trip_rate(q_s, thr[i]) * (double)n;
    }
    const double sim_r3 = pow(q_c, 3.0) * (1.0 - q_c), sim_rs = pow(q_c, (double)n_sel) * (1.0 - q_c);
    /* events_n3 / expected_n3 keep the keys of the earlier state-only line */
    printf("trip_rate transport %s p %.3f seconds %.0f periods %u q_state %.5f q_cmd %.5f "
           "events_n3 %u expected_n3 %.4g iid_n3 %.4g events_n5 %u expected_n5 %.4g "
           "n_sel %u events_nsel %u expected_nsel %.4g rate_nsel_per_h %.4g max_run %u "
           "sim_events_n3 %u sim_expected_n3 %.4g sim_events_nsel %u sim_expected_nsel %.4g "
           "sim_rate_nsel_per_h %.4g sim_max_run %u rms1 %.6g rms2 %.6g\n",
           tr_name[lk->tr], lk->p, seconds, n, q_s, q_c, ev[0], ex[0],
           pow(q_s, 3.0) * (1.0 - q_s) * (double)n, ev[1], ex[1], n_sel, ev[2], ex[2],
           ex[2] / (double)n * 3.6e6, max_run, sim_ev[0], sim_r3 * (double)n, sim_ev[1],
           sim_rs * (double)n, sim_rs * 3.6e6, sim_max_run, rms(&L, 0), rms(&L, 1));
    return 0;
}

static int exp_nonfinite(const char *sc, unsigned trials, test_rng_t *r)
{
    static loop_t L;
    unsigned n[2] = {0, 0}, latched[2] = {0, 0}, counted[2] = {0, 0}, sat[2] = {0, 0};
    for (unsigned t = 0; t < trials; ++t) {
        if (loop_init(&L, sc, 3u) != 0) {
            return -1;
        }
        const uint32_t at = 200u + (uint32_t)(test_rng_next(r) % 2000u);
        const unsigned is_inf = t % 2u;
        const float bad = is_inf ? INFINITY : NAN;
        const unsigned j = (t / 2u) % APP_N_JOINTS;
        const uint32_t end = at + 100u;
        uint32_t nf_before = 0, sat_before = 0;
        for (uint32_t k = 0; k < end; ++k) {
            wire_state_t s;
            sense(&L, &s);
            if (k == at) {
                nf_before = L.h.app.err.nonfinite;
                sat_before = L.h.app.cs.f[j].pi.err.sat_output + L.h.app.cs.f[j].pi.err.sat_integral;
                L.h.app.cs.f[j].pi.integ = bad; /* soft error in the law's integrator */
            }
            loop_step(&L, &s, st_deliver, 0);
        }
        account(&L);
        n[is_inf]++;
        latched[is_inf] += (L.h.app.fault_bits & APP_FAULT_NONFINITE) != 0u ? 1u : 0u;
        counted[is_inf] += L.h.app.err.nonfinite > nf_before ? 1u : 0u;
        /* +inf: the PI's output clamp turns it into u_max and its anti-windup clamps the
         * integrator back into range: a counted saturation instead of a fault. */
        sat[is_inf] += (L.h.app.cs.f[j].pi.err.sat_output + L.h.app.cs.f[j].pi.err.sat_integral >
                        sat_before) ? 1u : 0u;
    }
    printf("nonfinite nan_trials %u nan_latched %u nan_counted %u inf_trials %u inf_latched %u "
           "inf_counted %u inf_saturation_counted %u\n",
           n[0], latched[0], counted[0], n[1], latched[1], counted[1], sat[1]);
    return 0;
}

static int exp_encoder(const char *sc, unsigned trials, test_rng_t *r)
{
    static loop_t L;
    unsigned jump_latched = 0, stuck_latched = 0, random_latched = 0, per[3] = {0, 0, 0};
    double stuck_max_e = 0.0;      /* max |e| of the stuck joint from the freeze to the latch */
    int64_t stuck_worst = -1, stuck_best = INT64_MAX; /* periods from the freeze to the latch */
    for (unsigned t = 0; t < trials; ++t) {
        const unsigned kind = t % 3u; /* 0 jump, 1 stuck, 2 random words */
        per[kind]++;
        if (loop_init(&L, sc, 3u) != 0) {
            return -1;
        }
        const uint32_t at = 600u + (uint32_t)(test_rng_next(r) % 800u); /* during the motion */
        const unsigned j = (unsigned)(test_rng_next(r) % APP_N_JOINTS);
        uint16_t frozen = 0;
        uint32_t jumps_before = 0;
        int64_t xcheck_k = -1;
        double e_until = 0.0;
        for (uint32_t k = 0; k < 2500u; ++k) {
            wire_state_t s;
            sense(&L, &s);
            if (k == at) {
                frozen = s.enc_gray[j];
                jumps_before = L.h.app.err.enc_jump;
            }
            if (kind == 0u && k == at) {
                /* impossible jump: the count moves by 4097..32768 counts (> max_jump_counts 4096
                 * of the scenario) in one period. (A flipped Gray bit is not always a big jump:
                 * Gray bit i flips binary bits i..0, a change that can be as small as 1 count.) */
                const uint32_t cnt = gray_to_bin_u32(s.enc_gray[j], 16u);
                const uint32_t step = 4097u + (uint32_t)(test_rng_next(r) % (32768u - 4097u + 1u));
                s.enc_gray[j] = (uint16_t)gray_from_bin_u32((cnt + step) & 0xFFFFu, 16u);
            } else if (kind == 1u && k >= at && k < at + 200u) {
                s.enc_gray[j] = frozen;
            } else if (kind == 2u && k >= at && k < at + 20u) {
                s.enc_gray[j] = (uint16_t)test_rng_next(r);
            }
            loop_step(&L, &s, st_deliver, 0);
            if (kind == 1u && k >= at && xcheck_k < 0) {
                e_until = fabs(L.last_e[j]) > e_until ? fabs(L.last_e[j]) : e_until;
                if ((L.h.app.fault_bits & APP_FAULT_ENC_XCHECK) != 0u) {
                    xcheck_k = (int64_t)k;
                }
            }
        }
        account(&L);
        const unsigned lat = (L.h.app.fault_bits & APP_FAULT_ENCODER) != 0u &&
                        L.h.app.err.enc_jump > jumps_before ? 1u : 0u;
        if (kind == 0u) {
            jump_latched += lat;
        } else if (kind == 1u) {
            /* caught by the cross-check during the 200 ms freeze (app.h app_xcheck_t) */
            if (xcheck_k >= 0 && xcheck_k < (int64_t)at + 200) {
                stuck_latched++;
                const int64_t d = xcheck_k - (int64_t)at;
                stuck_worst = d > stuck_worst ? d : stuck_worst;
                stuck_best = d < stuck_best ? d : stuck_best;
            }
            stuck_max_e = e_until > stuck_max_e ? e_until : stuck_max_e;
        } else {
            random_latched += lat;
        }
    }
    printf("encoder jump_trials %u jump_latched %u random_trials %u random_latched %u "
           "stuck_trials %u stuck_latched %u stuck_max_e %.6g stuck_worst_periods %lld "
           "stuck_best_periods %lld xcheck_m %u xcheck_tol_rad %.6g\n",
           per[0], jump_latched, per[2], random_latched, per[1], stuck_latched, stuck_max_e,
           (long long)stuck_worst, (long long)(stuck_best == INT64_MAX ? -1 : stuck_best),
           (unsigned)L.h.app.sense[0].xcheck_m, (double)L.h.app.sense[0].xcheck_tol_rad);
    return 0;
}

/* Bad commands through the simulator's command path (plant_wire_input, as serve and the harness
 * call it): NaN, +inf, 1e30 V (LCM carries it unchanged) and 8388.607 V (what the CAN codec
 * saturates 1e30 to), on one joint at period 50 of a 1 V hold. Rejected = counted once in
 * err.cmd_rejected; safed = the plant's held input of that period is 0 on both joints. */
static int exp_plant(const char *sc)
{
    static loop_t L;
    const float bad[4] = {NAN, INFINITY, 1e30f, WIRE_U_MAX};
    unsigned rejected = 0, safed = 0, finite = 0;
    uint64_t over = 0;
    for (unsigned t = 0; t < 4u; ++t) {
        if (loop_init(&L, sc, 3u) != 0) {
            return -1;
        }
        const uint32_t before = L.h.plant.err.cmd_rejected;
        for (uint32_t k = 0; k < 100u; ++k) {
            wire_cmd_t c;
            memset(&c, 0, sizeof c);
            for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
                c.mode[j] = (uint8_t)wire_mode_voltage;
                c.u[j] = 1.0f;
            }
            if (k == 50u) {
                c.u[t % APP_N_JOINTS] = bad[t];
            }
            plant_input_t in;
            (void)plant_wire_input(&L.h.plant, &c, &in);
            plant_step(&L.h.plant, &in);
            if (k == 50u) {
                safed += fabs(L.h.plant.u[0]) <= 0.0 && fabs(L.h.plant.u[1]) <= 0.0;
            }
        }
        plant_sense(&L.h.plant, &L.h.sens);
        rejected += L.h.plant.err.cmd_rejected == before + 1u;
        finite += isfinite(L.h.sens.truth.q_rad[0]) && isfinite(L.h.sens.truth.q_rad[1]);
        over += L.h.plant.err.non_finite;
    }
    printf("plant bad_inputs 4 rejected %u safed %u state_finite %u non_finite_resets %llu\n",
           rejected, safed, finite, (unsigned long long)over);
    return 0;
}

static int exp_latch(const char *sc)
{
    static loop_t L;
    if (loop_init(&L, sc, 3u) != 0) {
        return -1;
    }
    uint32_t zero_while_latched = 0, latched_periods = 0, nonzero_after = 0;
    double e_at_clear = 0.0;
    for (uint32_t k = 0; k < 5000u; ++k) {
        wire_state_t s;
        sense(&L, &s);
        if (k == 1000u) { /* half a turn in one period: an impossible jump */
            s.enc_gray[0] = (uint16_t)gray_from_bin_u32((gray_to_bin_u32(s.enc_gray[0], 16u) + 32768u) & 0xFFFFu, 16u);
        }
        const int clear = (k == 2000u);
        if (clear) {
            e_at_clear = fabs(L.last_e[0]) > fabs(L.last_e[1]) ? fabs(L.last_e[0]) : fabs(L.last_e[1]);
        }
        loop_step(&L, &s, st_deliver, clear);
        if (k > 1000u && k < 2000u) {
            latched_periods += (L.h.app.fault_bits & APP_FAULT_ENCODER) != 0u;
            zero_while_latched += fabsf(L.h.cmd.u[0]) <= 0.0f && fabsf(L.h.cmd.u[1]) <= 0.0f;
        }
        if (k >= 2000u) {
            nonzero_after += fabsf(L.h.cmd.u[0]) > 0.0f || fabsf(L.h.cmd.u[1]) > 0.0f;
        }
    }
    account(&L);
    const double e_end = fabs(L.last_e[0]) > fabs(L.last_e[1]) ? fabs(L.last_e[0]) : fabs(L.last_e[1]);
    printf("latch fault_at 1000 clear_at 2000 latched_periods %u of 999 zero_periods %u of 999 "
           "fault_after_clear 0x%x nonzero_after_clear %u of 3000 e_at_clear %.6g e_end %.6g "
           "enc_jump_count %u fault_periods_count %u\n",
           latched_periods, zero_while_latched, (unsigned)L.h.app.fault_bits, nonzero_after,
           e_at_clear, e_end, (unsigned)L.h.app.err.enc_jump, (unsigned)L.h.app.err.fault_periods);
    return 0;
}

int main(int argc, char **argv)
{
    const char *sc = "scenarios/p8_11_gains_b.ini";
    const char *sc_loss = "scenarios/p8_11_loss5.ini";
    double loss_p = 0.05;
    unsigned trials = 200, loss_runs = 40;
    double hold_s = 600.0;
    uint64_t seed = 7;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--scenario") == 0 && i + 1 < argc) {
            sc = argv[++i];
        } else if (strcmp(argv[i], "--loss-scenario") == 0 && i + 1 < argc) {
            sc_loss = argv[++i];
        } else if (strcmp(argv[i], "--loss-p") == 0 && i + 1 < argc) {
            loss_p = strtod(argv[++i], NULL);
        } else if (strcmp(argv[i], "--trials") == 0 && i + 1 < argc) {
            trials = (unsigned)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--loss-runs") == 0 && i + 1 < argc) {
            loss_runs = (unsigned)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--hold-s") == 0 && i + 1 < argc) {
            hold_s = strtod(argv[++i], NULL);
        } else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
            seed = strtoull(argv[++i], NULL, 10);
        } else {
            fprintf(stderr, "usage: loop_campaign [--scenario F] [--loss-scenario F] [--loss-p P] "
                            "[--trials N] [--loss-runs N] [--hold-s S] [--seed S]\n");
            return 2;
        }
    }
    if (trials < 3u || loss_runs < 1u || !(loss_p >= 0.0 && loss_p < 1.0)) {
        fprintf(stderr, "loop_campaign: --trials >= 3, --loss-runs >= 1, 0 <= --loss-p < 1\n");
        return 2;
    }
    test_rng_t r = {seed};
    printf("loop_campaign scenario %s seed %llu\n", sc, (unsigned long long)seed);
    /* N_sel: the loss scenario's [controller] watchdog_periods (the controller's own reading) */
    unsigned n_sel = 3u;
    {
        app_config_t cfg;
        ctl_scenario_port_t port;
        char err[256];
        if (ctl_scenario_load_port(sc_loss, &cfg, &port, err, sizeof err) != ctl_scenario_ok) {
            fprintf(stderr, "loop_campaign: %s\n", err);
            return 2;
        }
        n_sel = port.watchdog_periods > 0u ? port.watchdog_periods : 3u;
    }
    printf("loss_scenario file %s watchdog_periods %u p %.3f\n", sc_loss, n_sel, loss_p);
    if (exp_watchdog(sc, 3u, trials, &r, NULL) || exp_watchdog(sc, 10u, trials, &r, NULL)) {
        return 1;
    }
    for (unsigned t = 0; t < 2u; ++t) {
        const lossy_t clean = {(transport_t)t, 0.0}, lossy = {(transport_t)t, loss_p};
        if (exp_loss(sc_loss, &clean, n_sel, 1u, &r) || exp_loss(sc_loss, &lossy, 3u, loss_runs, &r) ||
            exp_loss(sc_loss, &lossy, n_sel, loss_runs, &r) ||
            exp_trip_rate(sc_loss, &lossy, n_sel, hold_s, &r)) {
            return 1;
        }
    }
    {
        const lossy_t can_loss = {tr_can, loss_p};
        if (exp_watchdog(sc_loss, n_sel, trials, &r, &can_loss)) {
            return 1;
        }
    }
    if (exp_nonfinite(sc, trials, &r) || exp_encoder(sc, trials, &r) || exp_plant(sc) ||
        exp_latch(sc)) {
        return 1;
    }
    printf("every_period periods %llu nonfinite_out %llu over_limit_out %llu\n",
           (unsigned long long)g_periods, (unsigned long long)g_nonfinite,
           (unsigned long long)g_over);
    return 0;
}
