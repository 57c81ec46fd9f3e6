/*
 * firmware/port/linux/main.c - the controller process (build/bin/controller).
 *
 * The OS side of the controller: scheduling, the link to the simulator (msgs/link/link.h), the
 * watchdog, timing records and logs. The control law itself is firmware/app (app_step), which
 * makes no OS call; this file owns the one app_t.
 *
 *   controller --scenario F [--link URL] [--mode lockstep|realtime] [--duration S] [--out DIR]
 *              [--watchdog-periods N] [--priority P] [--startup-timeout S] [--quiet]
 *              [--inject SPEC] [--inject-seed N] [--inject-delay N]
 *
 * Modes:
 *   realtime  period from clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), 1 ms. Each cycle drains
 *             every state received since the last one, steps the app with the newest, sends the
 *             command, then keeps receiving until the state answering that command arrives or
 *             the next deadline minus ANSWER_MARGIN_NS (0.2 ms) is reached (a fieldbus master's
 *             answer window: rtt_ns measures the stack, not the period), and sleeps to the next
 *             deadline; a state taken in the window is used by the next cycle. When a cycle ends after the next deadline, the whole periods already
 *             passed are skipped (no burst of catch-up cycles); the app's trajectory time still
 *             follows the clock (cycle argument = period index including skipped periods).
 *   lockstep  no clock: cycle k steps the app with the state that answers command k-1, sends
 *             command k and waits for its answer (re-sending the command every
 *             LOCKSTEP_RESEND_MS while waiting). Deterministic: equals the in-process harness.
 *
 * Watchdog: only a fresh state that passed E2E in the link layer feeds it (state_fresh.h: its
 * cmd_seq not older than the newest accepted, and over LCM its seq newer; over CAN, where the
 * receiver numbers the states, cmd_seq strictly newer; never beyond the last command sent).
 * Stale ones are counted (controller-stats.json stale_states). No such state for N periods (--watchdog-periods, default 3; in lockstep N
 * resend intervals) -> app_watchdog_expired(): zero output, latched until SIGUSR1 (the explicit
 * clear: app_clear_fault). Lockstep stops after a watchdog fault (nothing to wait for).
 *
 * Files written into --out at exit (also after SIGINT/SIGTERM), from buffers allocated and
 * touched before the loop starts (nothing is allocated or written on the 1 kHz path):
 *   timing.csv, timing-meta.json   docs/timing-format.md (+ columns cmd_seq, state_seq, fresh)
 *   ctl.csv                        per cycle: t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,
 *                                  qd2_rad_s,u1,u2,mode1,mode2,fault (the app's columns of the
 *                                  harness log, same formats), then cycle,state_seq,fresh,missed
 *   controller-stats.json          counters: cycles, overruns, skipped, watchdog, link E2E, app err
 *   controller.log                 warnings (SCHED_FIFO/mlockall refused, ...) and the summary
 *
 * Fault injection on the commands sent (--inject SPEC, --inject-seed N, --inject-delay N, or the
 * scenario's [faults] cmd_inject / inject_seed / inject_delay_msgs; msgs/link/link_inject.h): the
 * link's injector, told per command whether an event may start (not in the first 10 periods nor
 * the last 50 of a --duration run; never on a lockstep re-send). controller-stats.json "inject"
 * has the counts, in the shape of sim-stats.json's. docs/faults.md "Over the bus".
 *
 * Exit status: 0 run completed, 1 runtime failure (no state at start-up, link error, watchdog in
 * lockstep), 2 bad usage, bad scenario or link that cannot open (one line on stderr).
 */
#include <errno.h>
#include <getopt.h>
#include <ini.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "firmware/app/app.h"
#include "firmware/port/linux/ctl_scenario.h"
#include "firmware/port/linux/state_fresh.h"
#include "msgs/host/cli.h"
#include "msgs/host/rt.h"
#include "msgs/link/link.h"

#define PERIOD_NS 1000000LL          /* 1 kHz: APP_TS_S */
#define MAX_UNBOUNDED_S 600          /* record capacity when no --duration is given */
#define LOCKSTEP_RESEND_MS 100       /* lockstep: resend the command after this wait */
#define ANSWER_MARGIN_NS 200000LL    /* realtime: stop waiting for the answer this long before the
                                        next deadline (back in clock_nanosleep in time) */
#define NO_SEQ UINT32_MAX
/* Command-side injection (--inject): as host_sim serve's on the states, an event may start only
 * after the first periods (the plant has its first command, its E2E receiver a reference) and
 * not in the last periods of a --duration run (a held unit still goes out and every loss is
 * re-sent before the end); after each event the cooldown's clean commands (link_faults.h). */
#define INJECT_HEAD_PERIODS 10u
#define INJECT_TAIL_PERIODS 50u

/* Signal flags: the only file-scope mutable state of the port, because a signal handler can
 * reach nothing else (async-signal-safe: sig_atomic_t stores only). */
static volatile sig_atomic_t g_stop;
static volatile sig_atomic_t g_clear;

static void on_stop(int sig)
{
    (void)sig;
    g_stop = 1;
}
static void on_clear(int sig)
{
    (void)sig;
    g_clear = 1;
}

typedef enum { mode_realtime = 0, mode_lockstep = 1 } run_mode_t;

typedef struct {
    const char *scenario;
    const char *link_url;
    const char *out_dir;
    run_mode_t mode;
    double duration_s;       /* <= 0: until stopped */
    int have_duration;
    unsigned watchdog_periods;
    int have_watchdog;       /* --watchdog-periods given: overrides the scenario's key */
    int priority;            /* 0: do not ask for SCHED_FIFO */
    double startup_timeout_s;
    int quiet;
    /* fault injection on the commands sent (msgs/link/link_inject.h); each overrides the
     * scenario's [faults] key (cmd_inject, inject_seed, inject_delay_msgs) */
    link_faults_opt_t inj;   /* --inject, --inject-seed, --inject-delay, --inject-cooldown */
    double inject_p[LINK_INJ_KINDS]; /* --inject SPEC (inj.p points here when given) */
} opts_t;

/* One executed cycle. */
typedef struct {
    int64_t t_sched_ns, wake_latency_ns, compute_ns, state_age_ns;
    int64_t rtt_ns, up_ns, sim_ns, down_ns;
    uint64_t t_cmd_send_ns;
    uint32_t period;         /* app cycle (trajectory time / T_s) */
    uint32_t cmd_seq, state_seq, skipped, missed, fault;
    uint8_t overrun, fresh, mode[APP_N_JOINTS];
    float q_d[APP_N_JOINTS], qm[APP_N_JOINTS], qd[APP_N_JOINTS], u[APP_N_JOINTS];
} rec_t;

typedef struct {
    opts_t o;
    app_t app;
    link_t link;
    rec_t *rec;
    size_t cap, n;
    size_t dropped_records;
    uint32_t seq0;           /* app seq of cycle 0 */
    /* state bookkeeping */
    wire_state_t state;      /* newest usable state */
    int have_state;
    int state_unused;        /* c->state not yet given to app_step (else: app_step_held) */
    int state_before_cmd;    /* the newest state was accepted before any command was sent */
    uint32_t last_used_seq;
    int have_sent;           /* a command was sent: last_cmd_sent is valid */
    uint32_t last_cmd_sent;  /* seq of the last command sent (state_fresh.h future check) */
    uint64_t stale_states;   /* states that passed E2E but were not fresh (state_fresh.h) */
    uint64_t future_states;  /* ... of which answered a command not sent yet */
    uint32_t missed;         /* periods since the last fresh state */
    int pending_fresh;       /* realtime: a fresh state was taken while waiting for an answer */
    uint64_t answers_in_cycle; /* realtime: commands whose answer arrived within their cycle */
    /* counters */
    uint64_t overruns, skipped_total, resends, watchdog_events, clears, states_rx;
    int64_t watchdog_cycle;  /* first cycle with the watchdog fault, -1 none */
    int64_t last_fresh_cycle_before_wd;
    int sched_fifo, mlocked;
    /* send errors (e.g. ENETDOWN while a CAN interface is down): counted in link.send_errors,
     * warned once per run of consecutive failures (no stdio on every failed 1 kHz cycle) */
    uint64_t send_fail_runs;  /* runs of consecutive failed command sends */
    uint64_t send_fail_len;   /* length of the current run, 0: the last send succeeded */
    char warn[4][256];
    unsigned n_warn;
    FILE *logf;
    char scenario_name[128];
    char start_utc[32];
    uint64_t t_start_ns;
    /* command-side fault injection: the link's injector, fed may_inject per command */
    link_inject_t inj;
    int inj_on;
    size_t n_periods;        /* the run's length in periods, 0: unbounded */
} ctl_t;

static const char usage_text[] =
    "usage: controller --scenario F [options]\n"
    "  -s, --scenario F          scenario INI (controller sections, docs/scenario-format.md)\n"
    "  -l, --link URL            lcm://PROVIDER (default lcm://" LINK_DEFAULT_LCM_URL ")\n"
    "                            or socketcan://IFNAME (e.g. socketcan://vcan0)\n"
    "  -m, --mode M              realtime (1 kHz clock, default) or lockstep (one cycle per\n"
    "                            state, deterministic)\n"
    "  -d, --duration S          run length, s (default: the scenario's [sim] duration_s;\n"
    "                            0 = until SIGINT/SIGTERM)\n"
    "  -o, --out DIR             run folder (default out/<scenario>-<UTC time>)\n"
    "  -w, --watchdog-periods N  FAULT after N periods without a fresh valid state (default:\n"
    "                            the scenario's [controller] watchdog_periods, else 3)\n"
    "  -p, --priority P          SCHED_FIFO priority, 1..99, 0 = don't ask (default 80)\n"
    "      --startup-timeout S   wait this long for the first state (default 5)\n"
    "  -i, --inject SPEC         fault injection on the commands sent, e.g.\n"
    "                            corrupt:0.01,drop:0.01,repeat:0.01,reorder:0.01,delay:0.01;\n"
    "                            socketcan:// also truncate:P,unknown_id:P,wrong_node:P (per\n"
    "                            frame); default: the scenario's [faults] cmd_inject\n"
    "      --inject-seed N       injection PRNG seed (default: [faults] inject_seed, else 1)\n"
    "      --inject-delay N      delay: sent after N newer commands, 2..30 (default:\n"
    "                            [faults] inject_delay_msgs, else 3)\n"
    "      --inject-cooldown N   clean commands after each event, 0..1000; 0: independent\n"
    "                            events, e.g. i.i.d. drop (default: [faults] inject_cooldown,\n"
    "                            else 4)\n"
    "  -q, --quiet               no progress line\n"
    "  -h, --help                this text\n"
    "Signals: SIGINT/SIGTERM stop cleanly (files still written), SIGUSR1 clears a latched fault.\n"
    "Exit: 0 ok, 1 runtime failure, 2 bad usage/scenario/link.\n";

/* ------------------------------------------------------------------ helpers */
static void warnf(ctl_t *c, const char *msg)
{
    fprintf(stderr, "controller: warning: %s\n", msg);
    if (c->n_warn < 4u) {
        (void)snprintf(c->warn[c->n_warn], sizeof c->warn[0], "%s", msg);
        c->n_warn++;
    }
}

/* After each command send: a failure is counted by the link (link.send_errors); the first of a
 * run warns with the reason, the first success after it says how long the run was. */
static void send_outcome(ctl_t *c, int failed, int err_no)
{
    char m[200];
    if (failed) {
        if (c->send_fail_len++ == 0u) {
            c->send_fail_runs++;
            (void)snprintf(m, sizeof m, "command send failed (%s); failures counted in link.send_errors",
                           strerror(err_no));
            warnf(c, m);
        }
    } else if (c->send_fail_len > 0u) {
        (void)snprintf(m, sizeof m, "command sends resumed after %" PRIu64 " failed", c->send_fail_len);
        warnf(c, m);
        c->send_fail_len = 0u;
    }
}

static int mkdir_p(const char *path)
{
    char buf[1024];
    size_t len = strlen(path);
    if (len == 0u || len >= sizeof buf) {
        return -1;
    }
    memcpy(buf, path, len + 1u);
    for (size_t i = 1; i <= len; ++i) {
        if (buf[i] == '/' || buf[i] == '\0') {
            const char saved = buf[i];
            buf[i] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
                return -1;
            }
            buf[i] = saved;
        }
    }
    return 0;
}

/* [sim] duration_s of the scenario (the plant's section, read here only for the default run
 * length; the firmware never sees it). */
static int dur_handler(void *user, const char *section, const char *name, const char *value)
{
    if (strcmp(section, "sim") == 0 && strcmp(name, "duration_s") == 0) {
        char *end;
        const double v = strtod(value, &end);
        if (end != value && v >= 0.0) {
            *(double *)user = v;
        }
    }
    return 1;
}

static int parse_double(const char *s, double lo, double hi, double *out)
{
    char *end;
    const double v = strtod(s, &end);
    if (end == s || *end != '\0' || !(v >= lo && v <= hi)) {
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_opts(int argc, char **argv, opts_t *o)
{
    static const struct option lo[] = {
        {"scenario", required_argument, NULL, 's'},  {"link", required_argument, NULL, 'l'},
        {"mode", required_argument, NULL, 'm'},      {"duration", required_argument, NULL, 'd'},
        {"out", required_argument, NULL, 'o'},       {"watchdog-periods", required_argument, NULL, 'w'},
        {"priority", required_argument, NULL, 'p'},  {"startup-timeout", required_argument, NULL, 'T'},
        {"inject", required_argument, NULL, 'i'},    {"inject-seed", required_argument, NULL, 'S'},
        {"inject-delay", required_argument, NULL, 'D'}, {"inject-cooldown", required_argument, NULL, 'C'},
        {"quiet", no_argument, NULL, 'q'},           {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    int ch;
    double v;
    memset(o, 0, sizeof *o);
    o->link_url = "lcm://" LINK_DEFAULT_LCM_URL;
    o->watchdog_periods = 3u;
    o->priority = 80;
    o->startup_timeout_s = 5.0;
    opterr = 0;
    while ((ch = getopt_long(argc, argv, ":s:l:m:d:o:w:p:i:qh", lo, NULL)) != -1) {
        switch (ch) {
        case 's': o->scenario = optarg; break;
        case 'l': o->link_url = optarg; break;
        case 'm':
            if (strcmp(optarg, "realtime") == 0) {
                o->mode = mode_realtime;
            } else if (strcmp(optarg, "lockstep") == 0) {
                o->mode = mode_lockstep;
            } else {
                fprintf(stderr, "controller: --mode: expected realtime or lockstep, got '%s'\n", optarg);
                return 2;
            }
            break;
        case 'd':
            if (parse_double(optarg, 0.0, 86400.0, &o->duration_s) != 0) {
                fprintf(stderr, "controller: --duration: expected seconds in [0, 86400], got '%s'\n",
                        optarg);
                return 2;
            }
            o->have_duration = 1;
            break;
        case 'o': o->out_dir = optarg; break;
        case 'w':
            if (parse_double(optarg, 1.0, 10000.0, &v) != 0 || floor(v) < v) {
                fprintf(stderr, "controller: --watchdog-periods: expected an integer in 1..10000, got '%s'\n",
                        optarg);
                return 2;
            }
            o->watchdog_periods = (unsigned)v;
            o->have_watchdog = 1;
            break;
        case 'p':
            if (parse_double(optarg, 0.0, 99.0, &v) != 0 || floor(v) < v) {
                fprintf(stderr, "controller: --priority: expected an integer in 0..99, got '%s'\n", optarg);
                return 2;
            }
            o->priority = (int)v;
            break;
        case 'T':
            if (parse_double(optarg, 0.01, 3600.0, &o->startup_timeout_s) != 0) {
                fprintf(stderr, "controller: --startup-timeout: expected seconds in [0.01, 3600], got '%s'\n",
                        optarg);
                return 2;
            }
            break;
        case 'i': /* LINK_FAULTS_GETOPT_CODES: parsed as the scenario's [faults] keys */
        case 'S':
        case 'D':
        case 'C':
            if (link_faults_getopt(&o->inj, o->inject_p, ch, optarg, "controller", "inject-seed") != 0) {
                return 2;
            }
            break;
        case 'q': o->quiet = 1; break;
        case 'h': fputs(usage_text, stdout); return -1;
        default: cli_opt_error(stderr, "controller", ch, optopt, argv, optind); return 2;
        }
    }
    return cli_args_end(stderr, "controller", argc, argv, optind, o->scenario);
}

/* ------------------------------------------------------------------ per-state bookkeeping */
/* A received state: fill the timing of the cycle whose command it answers (first answer only),
 * and keep it if it is newer than the newest so far. Returns 1 when it is fresh. */
static int take_state(ctl_t *c, const wire_state_t *st, const link_rx_info_t *info)
{
    c->states_rx++;
    if (st->cmd_seq != NO_SEQ) {
        const uint32_t j = st->cmd_seq - c->seq0;
        if ((size_t)j < c->n && c->rec[j].cmd_seq == st->cmd_seq && c->rec[j].rtt_ns < 0) {
            rec_t *r = &c->rec[j];
            r->rtt_ns = (int64_t)(info->rx_ns - r->t_cmd_send_ns);
            r->up_ns = (int64_t)(st->t_cmd_rx_ns - r->t_cmd_send_ns);
            r->sim_ns = (int64_t)(st->t_send_ns - st->t_cmd_rx_ns);
            r->down_ns = (int64_t)(info->rx_ns - st->t_send_ns);
        }
    }
    /* fresh: firmware/port/linux/state_fresh.h (cmd_seq newer; over LCM also seq newer). Over CAN
     * the receiver numbers the states itself, so only cmd_seq tells a delayed state. */
    /* A state taken before the first command answers no command: its cmd_seq (no command yet;
     * over CAN a 16-bit value extended against nothing) says nothing, so the first answer after
     * sending is judged as if no state had been accepted. */
    const state_fresh_t f = state_fresh_check(c->have_state && !c->state_before_cmd, &c->state, st,
                                              c->link.kind != link_kind_socketcan, c->have_sent,
                                              c->last_cmd_sent);
    if (f == state_fresh_yes) {
        c->state = *st;
        c->have_state = 1;
        c->state_unused = 1;
        c->state_before_cmd = !c->have_sent;
        return 1;
    }
    c->stale_states++;
    c->future_states += (f == state_fresh_future_cmd) ? 1u : 0u;
    return 0;
}

/* Drains every state queued in the link. Returns 1 if a fresh one arrived, -1 on link error. */
static int drain_states(ctl_t *c)
{
    int fresh = c->pending_fresh; /* taken in the previous cycle's answer window */
    c->pending_fresh = 0;
    for (;;) {
        wire_state_t st;
        link_rx_info_t info;
        const link_result_t r = link_recv_state(&c->link, &st, 0, &info);
        if (r == link_timeout) {
            return fresh;
        }
        if (r != link_ok) {
            return -1;
        }
        if (take_state(c, &st, &info)) {
            fresh = 1;
        }
    }
}

/* Realtime: after sending command cmd_seq, keep receiving (as a fieldbus master waits for the
 * answer within its cycle) until the state answering it arrives or until_ns. Every state goes
 * through take_state (its arrival time makes rtt/down of the cycle it answers); a fresh one is
 * used by the NEXT cycle's app_step, as a state drained at the next wake-up would be, so the
 * control sequence is unchanged. Returns 1 answered, 0 time up, -1 link error. */
static int await_answer(ctl_t *c, uint32_t cmd_seq, uint64_t until_ns)
{
    for (;;) {
        const uint64_t t = link_now_ns();
        if (t >= until_ns || g_stop) {
            return 0;
        }
        wire_state_t st;
        link_rx_info_t info;
        const link_result_t r =
            link_recv_state(&c->link, &st, (int64_t)((until_ns - t) / 1000u), &info);
        if (r == link_timeout) {
            continue; /* re-checks the time (a timeout can end early) */
        }
        if (r != link_ok) {
            return -1;
        }
        if (take_state(c, &st, &info)) {
            c->pending_fresh = 1;
        }
        if (st.cmd_seq == cmd_seq) {
            c->answers_in_cycle++;
            return 1;
        }
    }
}

static void watchdog_account(ctl_t *c, int fresh, uint32_t periods, rec_t *r)
{
    if (fresh) {
        c->missed = 0u;
    } else {
        c->missed = (c->missed > UINT32_MAX - periods) ? UINT32_MAX : c->missed + periods;
    }
    if (c->missed >= c->o.watchdog_periods && (c->app.fault_bits & APP_FAULT_WATCHDOG) == 0u) {
        app_watchdog_expired(&c->app);
        c->watchdog_events++;
        if (c->watchdog_cycle < 0) {
            c->watchdog_cycle = (int64_t)c->n;
        }
    }
    r->missed = c->missed;
}

/* Steps the app and sends the command; fills the app columns of r. */
static int control_and_send(ctl_t *c, rec_t *r, uint32_t period)
{
    wire_cmd_t cmd;
    if (g_clear) {
        g_clear = 0;
        app_clear_fault(&c->app);
        c->missed = 0u;
        c->clears++;
        c->state_unused = c->have_state; /* the app restarts from the held state (bumpless) */
    }
    const uint64_t t_use = link_now_ns();
    r->state_age_ns = c->have_state ? (int64_t)(t_use - c->state.t_send_ns) : -1;
    r->state_seq = c->have_state ? c->state.seq : NO_SEQ;
    /* A state already used by an earlier period is not stepped on again: app_step_held keeps
     * the app's last q and qd (velocity held, not zero; firmware/app/app.h). */
    if (c->state_unused || !c->have_state) {
        app_step(&c->app, c->have_state ? &c->state : NULL, period, &cmd);
        c->state_unused = 0;
    } else {
        app_step_held(&c->app, period, &cmd);
    }
    c->last_used_seq = r->state_seq;
    r->period = period;
    r->cmd_seq = cmd.seq;
    r->fault = c->app.fault_bits;
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        r->q_d[j] = c->app.mon.q_d_rad[j];
        r->qm[j] = c->app.mon.q_rad[j];
        r->qd[j] = c->app.mon.qd_rad_s[j];
        r->u[j] = cmd.u[j];
        r->mode[j] = cmd.mode[j];
    }
    cmd.t_send_ns = link_now_ns();
    r->t_cmd_send_ns = cmd.t_send_ns;
    r->rtt_ns = r->up_ns = r->sim_ns = r->down_ns = -1;
    c->have_sent = 1;
    c->last_cmd_sent = cmd.seq;
    /* read by the link's injector if one is attached (lockstep re-sends: never) */
    c->inj.may_inject = period >= INJECT_HEAD_PERIODS &&
                        (c->n_periods == 0u || (size_t)period + INJECT_TAIL_PERIODS < c->n_periods);
    return link_send_cmd(&c->link, &cmd) == link_ok ? 0 : -1;
}

/* int64 ns -> the wire's uint32 ns, saturated; a negative value (-1: unknown) -> UINT32_MAX. */
static uint32_t ns_u32(int64_t v)
{
    return v < 0 ? UINT32_MAX : (v > (int64_t)UINT32_MAX ? UINT32_MAX : (uint32_t)v);
}

/* ROBOT_TIMING (docs/wire.md): one record per real-time cycle, sent after the answer window so
 * its round trip is known; lcm-logger captures it next to commands and states. */
static void publish_timing(ctl_t *c, const rec_t *r, uint64_t wake_ns)
{
    wire_timing_t t;
    memset(&t, 0, sizeof t);
    t.seq = r->period;
    t.cmd_seq = r->cmd_seq;
    t.t_wake_ns = wake_ns;
    t.wake_latency_ns = ns_u32(r->wake_latency_ns);
    t.compute_ns = ns_u32(r->compute_ns);
    t.rtt_ns = ns_u32(r->rtt_ns);
    (void)link_send_timing(&c->link, &t);
}

static void heartbeat(ctl_t *c)
{
    const link_stats_t *ls = link_get_stats(&c->link);
    wire_status_t s;
    memset(&s, 0, sizeof s);
    s.seq = (uint32_t)(c->n / 100u);
    s.t_send_ns = link_now_ns();
    s.mode = (uint8_t)(c->o.mode == mode_realtime ? 1u : 2u);
    s.fault_bits = c->app.fault_bits;
    s.rx_count = ls->received;
    s.rx_errors = ls->rejected;
    s.deadline_misses = (uint32_t)c->overruns;
    (void)link_send_status(&c->link, &s);
}

static void progress(ctl_t *c, int tty, uint64_t *next_ns, uint64_t t_now)
{
    if (c->o.quiet || t_now < *next_ns) {
        return;
    }
    *next_ns = t_now + (tty ? 1000000000u : 5000000000u);
    const double el = (double)(t_now - c->t_start_ns) * 1e-9;
    const rec_t *r = c->n > 0u ? &c->rec[c->n - 1u] : NULL;
    fprintf(stderr, "%scontroller: %.1f s, %zu cycles, overruns %" PRIu64 ", skipped %" PRIu64
            ", fault 0x%x, e1 %.4f e2 %.4f rad%s",
            tty ? "\r" : "", el, c->n, c->overruns, c->skipped_total, (unsigned)c->app.fault_bits,
            r ? (double)(r->q_d[0] - r->qm[0]) : 0.0, r ? (double)(r->q_d[1] - r->qm[1]) : 0.0,
            tty ? "   " : "\n");
    fflush(stderr);
}

/* Waits for the first usable state (the simulator may start after us). */
static int wait_first_state(ctl_t *c)
{
    const uint64_t deadline = link_now_ns() + (uint64_t)(c->o.startup_timeout_s * 1e9);
    while (!g_stop) {
        const uint64_t t = link_now_ns();
        if (t >= deadline) {
            return -1;
        }
        wire_state_t st;
        link_rx_info_t info;
        const int64_t left_us = (int64_t)((deadline - t) / 1000u);
        const link_result_t r = link_recv_state(&c->link, &st, left_us > 50000 ? 50000 : left_us, &info);
        if (r == link_ok) {
            (void)take_state(c, &st, &info);
            return 0;
        }
        if (r == link_error) {
            return -2;
        }
    }
    return -1;
}

/* ------------------------------------------------------------------ the loops */
static int loop_realtime(ctl_t *c, size_t n_periods)
{
    const int tty = isatty(STDERR_FILENO);
    uint64_t next_progress = 0, next_hb = 0;
    uint32_t pending_skip = 0;
    uint64_t period = 0;
    const uint64_t t0 = link_now_ns() + (uint64_t)PERIOD_NS;
    uint64_t next = t0;
    while (!g_stop && (n_periods == 0u || period < n_periods)) {
        if (rt_sleep_until(next) == EINTR) {
            continue;
        }
        const uint64_t wake = link_now_ns();
        rec_t scratch;
        rec_t *r = c->n < c->cap ? &c->rec[c->n] : &scratch;
        memset(r, 0, sizeof *r);
        r->t_sched_ns = (int64_t)(next - t0);
        r->wake_latency_ns = (int64_t)(wake - next);
        r->skipped = pending_skip;
        const int fresh = drain_states(c);
        if (fresh < 0) {
            fputs("controller: link receive error\n", stderr);
            return 1;
        }
        r->fresh = (uint8_t)fresh;
        watchdog_account(c, fresh, 1u + pending_skip, r);
        {
            const int failed = control_and_send(c, r, (uint32_t)period) != 0;
            send_outcome(c, failed, errno);
        }
        const uint64_t t_end = link_now_ns();
        r->compute_ns = (int64_t)(t_end - wake);
        r->overrun = (uint8_t)(t_end > next + (uint64_t)PERIOD_NS);
        c->overruns += r->overrun;
        if (r == &scratch) {
            c->dropped_records++;
        } else {
            c->n++;
        }
        /* The answer window: until the next deadline minus a margin (after c->n++, so that
         * take_state can fill this cycle's rtt). Not a compute cost: after compute_ns. */
        if (t_end + (uint64_t)ANSWER_MARGIN_NS < next + (uint64_t)PERIOD_NS &&
            await_answer(c, r->cmd_seq, next + (uint64_t)(PERIOD_NS - ANSWER_MARGIN_NS)) < 0) {
            fputs("controller: link receive error\n", stderr);
            return 1;
        }
        publish_timing(c, r, wake);
        if (t_end >= next_hb) {
            heartbeat(c);
            next_hb = t_end + 100000000u;
        }
        progress(c, tty, &next_progress, t_end);
        next += (uint64_t)PERIOD_NS;
        period++;
        pending_skip = 0;
        if (t_end > next) {
            /* Late: skip the periods whose start has passed instead of bursting. */
            const uint64_t m = (t_end - next) / (uint64_t)PERIOD_NS;
            if (m > 0u) {
                next += m * (uint64_t)PERIOD_NS;
                period += m;
                pending_skip = (uint32_t)m;
                c->skipped_total += m;
            }
        }
    }
    if (tty && !c->o.quiet) {
        fputc('\n', stderr);
    }
    return 0;
}

static int loop_lockstep(ctl_t *c, size_t n_periods)
{
    const int tty = isatty(STDERR_FILENO);
    uint64_t next_progress = 0;
    for (uint32_t k = 0; !g_stop && (n_periods == 0u || k < n_periods); ++k) {
        if (c->n >= c->cap) {
            c->dropped_records++;
            break;
        }
        rec_t *r = &c->rec[c->n];
        memset(r, 0, sizeof *r);
        const uint64_t wake = link_now_ns();
        r->t_sched_ns = (int64_t)k * PERIOD_NS; /* virtual schedule: lockstep has no clock */
        r->wake_latency_ns = 0;
        r->fresh = (uint8_t)(k == 0u || (int32_t)(c->state.seq - c->last_used_seq) > 0);
        watchdog_account(c, r->fresh, 1u, r);
        {
            const int failed = control_and_send(c, r, k) != 0;
            send_outcome(c, failed, errno);
        }
        r->compute_ns = (int64_t)(link_now_ns() - wake);
        c->n++;
        progress(c, tty, &next_progress, link_now_ns());
        if (n_periods != 0u && k + 1u == n_periods) {
            break; /* the last command needs no answer (as the harness's last period) */
        }
        /* Wait for the state answering this command; resend while waiting. The resend interval
         * runs from the send: states that are not the answer (a late copy, the simulator's
         * re-sent state) do not restart it, or a lost command would never be re-sent. */
        unsigned waits = 0;
        uint64_t resend_at = link_now_ns() + (uint64_t)LOCKSTEP_RESEND_MS * 1000000u;
        for (;;) {
            wire_state_t st;
            link_rx_info_t info;
            const uint64_t t_now = link_now_ns();
            const link_result_t lr =
                t_now >= resend_at ? link_timeout
                                   : link_recv_state(&c->link, &st, (int64_t)((resend_at - t_now) / 1000u), &info);
            if (g_stop) {
                break;
            }
            if (lr == link_error) {
                fputs("controller: link receive error\n", stderr);
                return 1;
            }
            if (lr == link_ok) {
                (void)take_state(c, &st, &info);
                if (st.cmd_seq == r->cmd_seq) {
                    break; /* the answer (newer seq than the state used: take_state kept it) */
                }
                continue; /* a late copy of an older state */
            }
            if (link_now_ns() < resend_at) {
                continue; /* the receive timeout ended early */
            }
            /* timeout: one missed lockstep period */
            if (++waits >= c->o.watchdog_periods) {
                app_watchdog_expired(&c->app);
                c->watchdog_events++;
                c->watchdog_cycle = (int64_t)c->n;
                fprintf(stderr, "controller: FAULT: no state answering command %u within %u x %d ms "
                                "(watchdog); stopping the lockstep run\n",
                        (unsigned)r->cmd_seq, waits, LOCKSTEP_RESEND_MS);
                return 1;
            }
            c->resends++;
            wire_cmd_t again;
            memset(&again, 0, sizeof again);
            again.seq = r->cmd_seq;
            again.mode[0] = r->mode[0];
            again.mode[1] = r->mode[1];
            again.u[0] = r->u[0];
            again.u[1] = r->u[1];
            again.flags = (uint8_t)(r->fault != 0u ? WIRE_CMD_FLAG_BRAKE : 0u);
            again.t_send_ns = link_now_ns();
            c->inj.may_inject = 0;
            (void)link_send_cmd(&c->link, &again);
            resend_at = link_now_ns() + (uint64_t)LOCKSTEP_RESEND_MS * 1000000u;
        }
    }
    if (tty && !c->o.quiet) {
        fputc('\n', stderr);
    }
    return 0;
}

/* ------------------------------------------------------------------ output files */
static FILE *open_out(const ctl_t *c, const char *name)
{
    char path[1200];
    (void)snprintf(path, sizeof path, "%s/%s", c->o.out_dir, name);
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        fprintf(stderr, "controller: cannot write %s: %s\n", path, strerror(errno));
    }
    return f;
}

static int write_timing(const ctl_t *c)
{
    FILE *f = open_out(c, "timing.csv");
    if (f == NULL) {
        return -1;
    }
    fputs("cycle,t_sched_ns,wake_latency_ns,compute_ns,state_age_ns,rtt_ns,up_ns,sim_ns,down_ns,"
          "overrun,skipped,cmd_seq,state_seq,fresh\n",
          f);
    for (size_t k = 0; k < c->n; ++k) {
        const rec_t *r = &c->rec[k];
        fprintf(f, "%zu,%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64
                   ",%" PRId64 ",%" PRId64 ",%u,%u,%u,%" PRId64 ",%u\n",
                k, r->t_sched_ns, r->wake_latency_ns, r->compute_ns, r->state_age_ns, r->rtt_ns,
                r->up_ns, r->sim_ns, r->down_ns, (unsigned)r->overrun, (unsigned)r->skipped,
                (unsigned)r->cmd_seq, r->state_seq == NO_SEQ ? (int64_t)-1 : (int64_t)r->state_seq,
                (unsigned)r->fresh);
    }
    return fclose(f) == 0 ? 0 : -1;
}

static int write_ctl_csv(const ctl_t *c)
{
    FILE *f = open_out(c, "ctl.csv");
    if (f == NULL) {
        return -1;
    }
    fputs("t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,qd2_rad_s,u1,u2,mode1,mode2,fault,"
          "cycle,state_seq,fresh,missed\n",
          f);
    for (size_t k = 0; k < c->n; ++k) {
        const rec_t *r = &c->rec[k];
        /* Same expressions and formats as the harness log (tests/harness/harness.c). */
        fprintf(f, "%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%u,%u,%zu,%" PRId64 ",%u,%u\n",
                (double)r->period * 1e-3, (double)r->q_d[0], (double)r->q_d[1], (double)r->qm[0],
                (double)r->qm[1], (double)r->qd[0], (double)r->qd[1], (double)r->u[0],
                (double)r->u[1], (unsigned)r->mode[0], (unsigned)r->mode[1], (unsigned)r->fault, k,
                r->state_seq == NO_SEQ ? (int64_t)-1 : (int64_t)r->state_seq, (unsigned)r->fresh,
                (unsigned)r->missed);
    }
    return fclose(f) == 0 ? 0 : -1;
}

static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s != '\0'; ++s) {
        if (*s == '"' || *s == '\\') {
            fputc('\\', f);
            fputc(*s, f);
        } else if ((unsigned char)*s < 0x20u) {
            fprintf(f, "\\u%04x", (unsigned)(unsigned char)*s);
        } else {
            fputc(*s, f);
        }
    }
    fputc('"', f);
}

static int preempt_rt(const struct utsname *u)
{
    FILE *f = fopen("/sys/kernel/realtime", "r");
    int v = 0;
    if (f != NULL) {
        if (fscanf(f, "%d", &v) != 1) {
            v = 0;
        }
        fclose(f);
    }
    return v == 1 || strstr(u->version, "PREEMPT_RT") != NULL;
}

static int write_meta(const ctl_t *c)
{
    FILE *f = open_out(c, "timing-meta.json");
    if (f == NULL) {
        return -1;
    }
    struct utsname u;
    double la[3] = {0.0, 0.0, 0.0};
    if (uname(&u) != 0) {
        memset(&u, 0, sizeof u);
    }
    FILE *lf = fopen("/proc/loadavg", "r");
    if (lf != NULL) {
        if (fscanf(lf, "%lf %lf %lf", &la[0], &la[1], &la[2]) != 3) {
            la[0] = la[1] = la[2] = 0.0;
        }
        fclose(lf);
    }
    const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    fprintf(f, "{\"period_ns\": %lld, \"priority\": %d, \"sched_fifo\": %s, \"mlockall\": %s, ",
            PERIOD_NS, c->o.priority, c->sched_fifo ? "true" : "false", c->mlocked ? "true" : "false");
    fputs("\"transport\": ", f);
    json_str(f, c->link.kind == link_kind_socketcan ? "can" : "lcm");
    fputs(", \"kernel\": ", f);
    json_str(f, u.release);
    fprintf(f, ", \"preempt_rt\": %s, \"cpus\": %ld, \"loadavg\": [%.2f, %.2f, %.2f], ",
            preempt_rt(&u) ? "true" : "false", cpus > 0 ? cpus : 1L, la[0], la[1], la[2]);
    fputs("\"scenario\": ", f);
    json_str(f, c->scenario_name);
    fputs(", \"start_utc\": ", f);
    json_str(f, c->start_utc);
    fputs(", \"mode\": ", f);
    json_str(f, c->o.mode == mode_realtime ? "realtime" : "lockstep");
    fputs(", \"link\": ", f);
    json_str(f, c->o.link_url);
    fprintf(f, ", \"watchdog_periods\": %u}\n", c->o.watchdog_periods);
    return fclose(f) == 0 ? 0 : -1;
}

static int write_stats(const ctl_t *c)
{
    FILE *f = open_out(c, "controller-stats.json");
    if (f == NULL) {
        return -1;
    }
    const link_stats_t *ls = link_get_stats(&c->link);
    const app_err_t *e = &c->app.err;
    uint64_t no_answer = 0;
    for (size_t k = 0; k < c->n; ++k) {
        no_answer += c->rec[k].rtt_ns < 0 ? 1u : 0u;
    }
    fprintf(f, "{\"cycles\": %zu, \"dropped_records\": %zu, \"overruns\": %" PRIu64
               ", \"skipped_periods\": %" PRIu64 ", \"lockstep_resends\": %" PRIu64
               ", \"states_received\": %" PRIu64 ", \"cycles_without_answer\": %" PRIu64 ",\n",
            c->n, c->dropped_records, c->overruns, c->skipped_total, c->resends, c->states_rx,
            no_answer);
    fprintf(f, " \"stale_states\": %" PRIu64 ", \"future_cmd_states\": %" PRIu64
               ", \"answers_in_cycle\": %" PRIu64 ",\n",
            c->stale_states, c->future_states, c->answers_in_cycle);
    fprintf(f, " \"watchdog_events\": %" PRIu64 ", \"watchdog_cycle\": %" PRId64
               ", \"fault_clears\": %" PRIu64 ", \"fault_bits\": %u,\n",
            c->watchdog_events, c->watchdog_cycle, c->clears, (unsigned)c->app.fault_bits);
    fprintf(f, " \"send_failure_runs\": %" PRIu64 ",\n", c->send_fail_runs);
    fputs(" \"inject\": ", f); /* the commands sent: same shape as sim-stats.json's (states) */
    link_inject_write_json(f, c->inj_on ? &c->inj : NULL, c->link.kind == link_kind_socketcan);
    fputs(",\n", f);
    fprintf(f, " \"link\": {\"sent\": %u, \"send_errors\": %u, \"received\": %u, \"rejected\": %u, "
               "\"incomplete\": %u, \"bus_errors\": %u, \"saturated\": %u, \"rx_errors\": %u, \"e2e\": {",
            (unsigned)ls->sent, (unsigned)ls->send_errors, (unsigned)ls->received,
            (unsigned)ls->rejected, (unsigned)ls->incomplete, (unsigned)ls->bus_errors,
            (unsigned)ls->saturated, (unsigned)ls->rx_errors);
    for (int s = 0; s < E2E_STATUS_COUNT; ++s) {
        fprintf(f, "%s\"%s\": %u", s ? ", " : "", e2e_status_name((e2e_status_t)s),
                (unsigned)ls->e2e[s]);
    }
    fprintf(f, "}},\n \"app\": {\"u_sat\": %u, \"integ_hold\": %u, \"nonfinite\": %u, \"enc_jump\": %u, "
               "\"fault_periods\": %u, \"watchdog\": %u, \"q_overflow\": %u, \"enc_xcheck\": %u},\n",
            (unsigned)e->u_sat, (unsigned)e->integ_hold, (unsigned)e->nonfinite,
            (unsigned)e->enc_jump, (unsigned)e->fault_periods, (unsigned)e->watchdog,
            (unsigned)e->q_overflow, (unsigned)e->enc_xcheck);
    fprintf(f, " \"sched_fifo\": %s, \"mlockall\": %s, \"warnings\": [",
            c->sched_fifo ? "true" : "false", c->mlocked ? "true" : "false");
    for (unsigned i = 0; i < c->n_warn; ++i) {
        if (i) {
            fputs(", ", f);
        }
        json_str(f, c->warn[i]);
    }
    fputs("]}\n", f);
    return fclose(f) == 0 ? 0 : -1;
}

static void write_log(ctl_t *c)
{
    FILE *f = open_out(c, "controller.log");
    if (f == NULL) {
        return;
    }
    fprintf(f, "controller: scenario %s, controller %s, mode %s, link %s, start %s\n", c->o.scenario,
            app_ctl_name(c->app.cfg.ctl), c->o.mode == mode_realtime ? "realtime" : "lockstep",
            c->o.link_url, c->start_utc);
    fprintf(f, "SCHED_FIFO priority %d: %s; mlockall: %s\n", c->o.priority,
            c->sched_fifo ? "granted" : "NOT granted", c->mlocked ? "granted" : "NOT granted");
    for (unsigned i = 0; i < c->n_warn; ++i) {
        fprintf(f, "warning: %s\n", c->warn[i]);
    }
    fprintf(f, "cycles %zu, overruns %" PRIu64 ", skipped periods %" PRIu64 ", watchdog events %" PRIu64
               " (first at cycle %" PRId64 "), fault bits 0x%x, lockstep resends %" PRIu64 "\n",
            c->n, c->overruns, c->skipped_total, c->watchdog_events, c->watchdog_cycle,
            (unsigned)c->app.fault_bits, c->resends);
    fclose(f);
}

/* ------------------------------------------------------------------ main */
static void setup_rt(ctl_t *c)
{
    char msg[256];
    rt_grant_t g;
    rt_setup(c->o.priority, &g);
    c->mlocked = g.mlock_granted;
    c->sched_fifo = g.fifo_granted;
    if (!g.mlock_granted) {
        (void)snprintf(msg, sizeof msg, "mlockall refused (%s): page faults may add latency",
                       strerror(g.mlock_errno));
        warnf(c, msg);
    }
    if (g.fifo_errno != 0) {
        (void)snprintf(msg, sizeof msg, "SCHED_FIFO priority %d refused (%s): running SCHED_OTHER",
                       c->o.priority, strerror(g.fifo_errno));
        warnf(c, msg);
    }
}

int main(int argc, char **argv)
{
    static ctl_t c; /* large (app + bookkeeping): static storage, one per process */
    char err[512];
    int rc = parse_opts(argc, argv, &c.o);
    if (rc != 0) {
        return rc < 0 ? 0 : rc;
    }
    c.watchdog_cycle = -1;
    c.last_fresh_cycle_before_wd = -1;

    /* scenario -> app config */
    app_config_t cfg;
    ctl_scenario_port_t port;
    if (ctl_scenario_load_port(c.o.scenario, &cfg, &port, err, sizeof err) != ctl_scenario_ok) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    if (!c.o.have_watchdog && port.watchdog_periods > 0u) {
        c.o.watchdog_periods = port.watchdog_periods; /* [controller] watchdog_periods */
    }
    if (app_init(&c.app, &cfg) != app_ok) {
        fprintf(stderr, "%s: app_init rejected the configuration\n", c.o.scenario);
        return 2;
    }
    {
        const char *b = strrchr(c.o.scenario, '/');
        b = b ? b + 1 : c.o.scenario;
        (void)snprintf(c.scenario_name, sizeof c.scenario_name, "%s", b);
        char *dot = strrchr(c.scenario_name, '.');
        if (dot != NULL && strcmp(dot, ".ini") == 0) {
            *dot = '\0';
        }
    }
    if (!c.o.have_duration) {
        double d = 0.0;
        (void)ini_parse(c.o.scenario, dur_handler, &d);
        c.o.duration_s = d;
    }
    {
        const time_t t = time(NULL);
        struct tm tmv;
        gmtime_r(&t, &tmv);
        (void)strftime(c.start_utc, sizeof c.start_utc, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    }
    static char default_out[512];
    if (c.o.out_dir == NULL) {
        char stamp[32];
        const time_t t = time(NULL);
        struct tm tmv;
        gmtime_r(&t, &tmv);
        (void)strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tmv);
        (void)snprintf(default_out, sizeof default_out, "out/%s-%s", c.scenario_name, stamp);
        c.o.out_dir = default_out;
    }
    if (mkdir_p(c.o.out_dir) != 0) {
        fprintf(stderr, "controller: cannot create %s: %s\n", c.o.out_dir, strerror(errno));
        return 2;
    }

    /* link */
    if (link_open(&c.link, c.o.link_url, link_role_controller, err, sizeof err) != 0) {
        fprintf(stderr, "controller: %s\n", err);
        return 2;
    }
    /* command-side injection: the options, else the scenario's [faults] (link_faults.h) */
    {
        int from_file = 0;
        const int a = link_faults_attach(&c.link, &c.inj, &c.o.inj, &port.faults, &port.faults.cmd_inject,
                                         "cmd_inject", c.o.link_url, &from_file, err, sizeof err);
        if (a < 0) {
            fprintf(stderr, "%s: %s\n", from_file ? c.o.scenario : "controller", err);
            link_close(&c.link);
            return 2;
        }
        c.inj_on = a == 1;
    }

    /* records: allocated and touched now, before mlockall pins them and the loop starts */
    const size_t n_periods = (size_t)llround(c.o.duration_s / (double)APP_TS_S);
    c.n_periods = n_periods;
    c.cap = n_periods > 0u ? n_periods + 16u : (size_t)MAX_UNBOUNDED_S * 1000u;
    c.rec = calloc(c.cap, sizeof *c.rec);
    if (c.rec == NULL) {
        fprintf(stderr, "controller: cannot allocate %zu records\n", c.cap);
        link_close(&c.link);
        return 1;
    }
    memset(c.rec, 0, c.cap * sizeof *c.rec);

    rt_on_stop_signals(on_stop);
    rt_on_signal(SIGUSR1, on_clear);

    setup_rt(&c);

    c.t_start_ns = link_now_ns();
    rc = 0;
    const int first = wait_first_state(&c);
    if (first == -2) {
        fputs("controller: link receive error while waiting for the first state\n", stderr);
        rc = 1;
    } else if (first != 0 && !g_stop) {
        fprintf(stderr, "controller: no state from the simulator within %.1f s on %s "
                        "(is `host_sim serve` running on the same link?)\n",
                c.o.startup_timeout_s, c.o.link_url);
        rc = 1;
    } else if (!g_stop) {
        c.seq0 = c.app.seq;
        c.t_start_ns = link_now_ns();
        rc = c.o.mode == mode_realtime ? loop_realtime(&c, n_periods) : loop_lockstep(&c, n_periods);
    }
    /* Late answers of the last cycles (realtime): a short drain, then the files. */
    if (c.o.mode == mode_realtime && c.n > 0u) {
        const uint64_t until = link_now_ns() + 20000000u;
        while (link_now_ns() < until) {
            wire_state_t st;
            link_rx_info_t info;
            if (link_recv_state(&c.link, &st, 5000, &info) == link_ok) {
                (void)take_state(&c, &st, &info);
            }
        }
    }
    if (c.inj_on && link_flush_inject(&c.link) != 0) { /* held at the end: sent, not counted */
        warnf(&c, "injection: the command held at the end could not be sent");
    }
    int wrc = 0;
    wrc |= write_timing(&c);
    wrc |= write_ctl_csv(&c);
    wrc |= write_meta(&c);
    wrc |= write_stats(&c);
    write_log(&c);
    if (!c.o.quiet) {
        fprintf(stderr, "controller: %zu cycles, overruns %" PRIu64 ", skipped %" PRIu64
                        ", watchdog events %" PRIu64 ", fault 0x%x%s -> %s\n",
                c.n, c.overruns, c.skipped_total, c.watchdog_events, (unsigned)c.app.fault_bits,
                g_stop ? " (stopped by signal)" : "", c.o.out_dir);
    }
    link_close(&c.link);
    free(c.rec);
    if (wrc != 0 && rc == 0) {
        rc = 1;
    }
    return rc;
}
