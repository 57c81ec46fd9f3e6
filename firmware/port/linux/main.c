/*
 * firmware/port/linux/main.c - the controller process (build/bin/controller): the Linux shell
 * around the cycle runtime (firmware/app/cycle.h: freshness, watchdog, held step, clear) and the
 * control application (app.h). Only what is Linux is here: options (msgs/host/proc.h, shared
 * with `host_sim serve`, plus --startup-timeout S), scheduling, the link (msgs/link/link.h),
 * timing capture; the files are ctl_files.c (ctl_run.h lists them).
 *
 * Modes:
 *   realtime  1 ms period from clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME). Each cycle offers
 *             the states received since the last one to the runtime, steps it, sends the
 *             command, then receives until the answer arrives or the next deadline minus
 *             ANSWER_MARGIN_NS (a fieldbus master's answer window: rtt_ns measures the stack,
 *             not the period); a state taken there counts for the next cycle. A cycle that ends
 *             after the next deadline skips the periods already passed (no catch-up burst): the
 *             trajectory follows the clock and the watchdog counts them.
 *   lockstep  no clock: cycle k steps with the answer to command k-1, sends command k and waits
 *             for its answer, re-sending every LOCKSTEP_RESEND_MS; each such wait is one period
 *             without a fresh state (cycle_idle), so N waits latch the watchdog and stop the
 *             run. Deterministic: equals the in-process harness bit for bit.
 * Watchdog N: --watchdog-periods, else the scenario's [controller] watchdog_periods, else 3.
 * SIGUSR1 is the explicit clear. Command-side fault injection (--inject ..., or [faults]
 * cmd_inject ...) may start an event only after INJECT_HEAD_PERIODS and before the last
 * INJECT_TAIL_PERIODS of a --duration run, never on a lockstep re-send (docs/faults.md).
 * Exit status: 0 run completed, 1 runtime failure (no state at start-up, link error, watchdog in
 * lockstep, a file not written), 2 bad usage, scenario or link (one line on stderr).
 */
#include <errno.h>
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "firmware/port/linux/ctl_run.h"
#include "firmware/port/host/ctl_scenario.h"
#include "msgs/host/rt.h"

#define PERIOD_NS 1000000ULL          /* 1 kHz: APP_TS_S */
#define LOCKSTEP_RESEND_MS 100        /* lockstep: resend the command after this wait */
#define ANSWER_MARGIN_NS 200000ULL    /* realtime: stop waiting for the answer this long before
                                         the next deadline */
#define INJECT_HEAD_PERIODS 10u
#define INJECT_TAIL_PERIODS 50u
#define PROG "controller"

/* Signal flags: the only file-scope mutable state of the port (a handler reaches nothing else). */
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

/* ------------------------------------------------------------------ options */
static int extra_opt(void *user, int code, const char *arg)
{
    ctl_t *c = user;
    char *end;
    const double v = strtod(arg, &end);
    if (code != 'T' || end == arg || *end != '\0' || !(v >= 0.01 && v <= 3600.0)) {
        fprintf(stderr, PROG ": --startup-timeout: expected seconds in [0.01, 3600], got '%s'\n", arg);
        return 2;
    }
    c->startup_timeout_s = v;
    return 0;
}

static int parse_opts(int argc, char **argv, ctl_t *c)
{
    static const struct option extra[] = {{"startup-timeout", required_argument, NULL, 'T'},
                                          {NULL, 0, NULL, 0}};
    const proc_desc_t d = {
        .prog = PROG,
        .sends = "commands",
        .inject_key = "cmd_inject",
        .out_default = "out/<scenario>-<UTC time>",
        .duration_default = "the scenario's [sim] duration_s;\n"
                            "                            0 = until SIGINT/SIGTERM",
        .watchdog_help = "FAULT after N periods without a fresh valid state, 1..10000\n"
                         "                            (default: the scenario's [controller]\n"
                         "                            watchdog_periods, else 3)",
        .mode_help = "realtime (1 kHz clock, default) or lockstep (one cycle per\n"
                     "                            state, deterministic)",
        .extra = extra,
        .extra_usage = "      --startup-timeout S   wait this long for the first state (default 5)\n",
        .footer = "Signals: SIGINT/SIGTERM stop cleanly (files still written), SIGUSR1 clears a "
                  "latched fault.\nExit: 0 ok, 1 runtime failure, 2 bad usage/scenario/link.\n",
        .extra_opt = extra_opt,
        .user = c};
    c->startup_timeout_s = 5.0;
    return proc_parse_opts(argc, argv, &d, &c->o);
}

/* ------------------------------------------------------------------ per-state bookkeeping */
/* A received state: the timing of the cycle whose command it answers (ctl_record_answer), then
 * the runtime's freshness. Returns 1 when it is fresh. */
static int take_state(ctl_t *c, const wire_state_t *st, const link_rx_info_t *info)
{
    c->states_rx++;
    ctl_record_answer(c, st, info->rx_ns);
    return cycle_offer_state(&c->cyc, st) == state_fresh_yes;
}

/* Drains every state queued in the link. Returns 0, or -1 on a link error. */
static int drain_states(ctl_t *c)
{
    for (;;) {
        wire_state_t st;
        link_rx_info_t info;
        const link_result_t r = link_recv_state(&c->link, &st, 0, &info);
        if (r == link_timeout) {
            return 0;
        }
        if (r != link_ok) {
            return -1;
        }
        (void)take_state(c, &st, &info);
    }
}

/* Realtime: after sending command cmd_seq, keep receiving until its answer arrives or until_ns.
 * Returns 1 answered, 0 time up, -1 link error. */
static int await_answer(ctl_t *c, uint32_t cmd_seq, uint64_t until_ns)
{
    for (;;) {
        const uint64_t t = link_now_ns();
        if (t >= until_ns || g_stop) {
            return 0;
        }
        wire_state_t st;
        link_rx_info_t info;
        const link_result_t r = link_recv_state(&c->link, &st, (int64_t)((until_ns - t) / 1000u), &info);
        if (r == link_timeout) {
            continue; /* re-checks the time (a timeout can end early) */
        }
        if (r != link_ok) {
            return -1;
        }
        (void)take_state(c, &st, &info);
        if (st.cmd_seq == cmd_seq) {
            c->answers_in_cycle++;
            return 1;
        }
    }
}

/* Sends cmd (stamped now, through the injector if one is attached); a failure is counted by the
 * link, the first of a run of failures warns with the reason, the first success after says how
 * long the run was. */
static void send_cmd(ctl_t *c, wire_cmd_t *cmd, int may_inject)
{
    char m[200];
    cmd->t_send_ns = link_now_ns();
    c->inj.may_inject = may_inject;
    const int failed = link_send_cmd(&c->link, cmd) != link_ok;
    const int err_no = errno;
    if (failed && c->send_fail_len++ == 0u) {
        c->send_fail_runs++;
        (void)snprintf(m, sizeof m, "command send failed (%s); failures counted in link.send_errors",
                       strerror(err_no));
        proc_warn(&c->rt, PROG, m);
    } else if (!failed && c->send_fail_len > 0u) {
        (void)snprintf(m, sizeof m, "command sends resumed after %" PRIu64 " failed", c->send_fail_len);
        proc_warn(&c->rt, PROG, m);
        c->send_fail_len = 0u;
    }
}

/* One control period: the runtime's step, the command sent, the record's application part. */
static void control_and_send(ctl_t *c, ctl_rec_t *r, uint32_t period, uint32_t elapsed)
{
    const cycle_in_t in = {period, elapsed, (uint8_t)(g_clear != 0)};
    g_clear = 0;
    const wire_state_t *s = cycle_state(&c->cyc);
    r->state_age_ns = s != NULL ? (int64_t)(link_now_ns() - s->t_send_ns) : -1;
    const link_stats_t *ls = link_get_stats(&c->link);
    (void)cycle_foreign_cmds(&c->cyc, &c->app, ls->foreign_cmds);
    /* Conflicting states only: a state stream interleaved with ours (seq_guard's interleaved) is
     * also what a genuine state delayed past newer ones looks like (link injection, a slow
     * path), so it is counted and reported, not latched; a second plant's own stream is caught
     * by the simulator's echo check (WIRE_STATE_FOREIGN) and, when it takes our seqs, here. */
    (void)cycle_foreign_states(&c->cyc, &c->app, ls->conflicting_states);
    (void)cycle_drive_faults(&c->cyc, &c->app, ls->drive_faults); /* canopen+: docs/canopen.md */
    cycle_step(&c->cyc, &c->app, &in, &c->last_cmd, &r->a);
    r->rtt_ns = r->up_ns = r->sim_ns = r->down_ns = -1;
    send_cmd(c, &c->last_cmd,
             period >= INJECT_HEAD_PERIODS &&
                 (c->n_periods == 0u || (size_t)period + INJECT_TAIL_PERIODS < c->n_periods));
    r->t_cmd_send_ns = c->last_cmd.t_send_ns;
}

/* Waits for the first state (the simulator may start after us). 0, -1 timeout, -2 link error. */
static int wait_first_state(ctl_t *c)
{
    const uint64_t deadline = link_now_ns() + (uint64_t)(c->startup_timeout_s * 1e9);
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
static int link_fail(void)
{
    fputs(PROG ": link receive error\n", stderr);
    return 1;
}

static int loop_realtime(ctl_t *c)
{
    const int tty = isatty(STDERR_FILENO);
    uint64_t next_progress = 0, next_hb = 0, period = 0;
    uint32_t skip = 0;
    const uint64_t t0 = link_now_ns() + PERIOD_NS;
    uint64_t next = t0;
    while (!g_stop && (c->n_periods == 0u || period < c->n_periods)) {
        if (rt_sleep_until(next) == EINTR) {
            continue;
        }
        const uint64_t wake = link_now_ns();
        ctl_rec_t *r = ctl_record_begin(c);
        r->t_sched_ns = (int64_t)(next - t0);
        r->wake_latency_ns = (int64_t)(wake - next);
        r->skipped = skip;
        if (drain_states(c) != 0) {
            return link_fail();
        }
        control_and_send(c, r, (uint32_t)period, 1u + skip);
        const uint64_t t_end = link_now_ns();
        r->compute_ns = (int64_t)(t_end - wake);
        r->overrun = (uint8_t)(t_end > next + PERIOD_NS);
        c->overruns += r->overrun;
        ctl_record_end(c, r);
        /* the answer window (after c->n++, so take_state can fill this cycle's rtt) */
        if (t_end + ANSWER_MARGIN_NS < next + PERIOD_NS &&
            await_answer(c, r->a.cmd_seq, next + PERIOD_NS - ANSWER_MARGIN_NS) < 0) {
            return link_fail();
        }
        ctl_publish_timing(c, r, wake);
        if (t_end >= next_hb) {
            ctl_heartbeat(c);
            next_hb = t_end + 100000000u;
        }
        ctl_progress(c, tty, &next_progress, t_end);
        next += PERIOD_NS;
        period++;
        skip = 0;
        if (t_end > next) { /* late: skip the periods whose start has passed, no burst */
            uint64_t m = (t_end - next) / PERIOD_NS;
            if (c->n_periods != 0u && period + m > c->n_periods) {
                m = c->n_periods - period; /* not past the end: cycles + skipped = the run */
            }
            next += m * PERIOD_NS;
            period += m;
            skip = (uint32_t)m;
            c->skipped_total += m;
        }
    }
    return 0;
}

/* Lockstep: waits for the state answering command cmd_seq, re-sending the command every
 * LOCKSTEP_RESEND_MS (from the send: states that are not the answer do not restart it). Returns
 * 0 answered or stopped, 1 watchdog or link error. */
static int lockstep_wait(ctl_t *c, uint32_t cmd_seq)
{
    uint64_t resend_at = link_now_ns() + (uint64_t)LOCKSTEP_RESEND_MS * 1000000u;
    unsigned waits = 0;
    for (;;) {
        wire_state_t st;
        link_rx_info_t info;
        const uint64_t t_now = link_now_ns();
        const link_result_t lr = t_now >= resend_at
                                     ? link_timeout
                                     : link_recv_state(&c->link, &st, (int64_t)((resend_at - t_now) / 1000u), &info);
        if (g_stop) {
            return 0;
        }
        if (lr == link_error) {
            return link_fail();
        }
        if (lr == link_ok) {
            (void)take_state(c, &st, &info);
            if (st.cmd_seq == cmd_seq) {
                return 0;
            }
            continue; /* a late copy of an older state */
        }
        if (link_now_ns() < resend_at) {
            continue; /* the receive timeout ended early */
        }
        waits++;
        if (cycle_idle(&c->cyc, &c->app, 1u)) {
            fprintf(stderr, PROG ": FAULT: no state answering command %u within %u x %d ms "
                            "(watchdog); stopping the lockstep run\n",
                    (unsigned)cmd_seq, waits, LOCKSTEP_RESEND_MS);
            return 1;
        }
        c->resends++;
        send_cmd(c, &c->last_cmd, 0);
        resend_at = link_now_ns() + (uint64_t)LOCKSTEP_RESEND_MS * 1000000u;
    }
}

static int loop_lockstep(ctl_t *c)
{
    const int tty = isatty(STDERR_FILENO);
    uint64_t next_progress = 0;
    for (uint32_t k = 0; !g_stop && (c->n_periods == 0u || k < c->n_periods); ++k) {
        ctl_rec_t *r = ctl_record_begin(c);
        const uint64_t wake = link_now_ns();
        r->t_sched_ns = (int64_t)k * (int64_t)PERIOD_NS; /* virtual schedule: no clock */
        control_and_send(c, r, k, 1u);
        r->compute_ns = (int64_t)(link_now_ns() - wake);
        ctl_record_end(c, r);
        ctl_progress(c, tty, &next_progress, link_now_ns());
        if (c->n_periods != 0u && k + 1u == c->n_periods) {
            break; /* the last command needs no answer (as the harness's last period) */
        }
        if (lockstep_wait(c, r->a.cmd_seq) != 0) {
            return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------ set-up and main */
/* Scenario, app, runtime, run folder, link, injection, records. Returns 0 or an exit status. */
static int setup(ctl_t *c)
{
    char err[512];
    app_config_t cfg;
    ctl_scenario_port_t port;
    if (ctl_scenario_load_sets(c->o.scenario, &c->o.sets, &cfg, &port, err, sizeof err) !=
        ctl_scenario_ok) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    if (app_init(&c->app, &cfg) != app_ok) {
        fprintf(stderr, PROG ": %s: app_init rejected the configuration\n", c->o.scenario);
        return 2;
    }
    proc_scenario_name(c->o.scenario, c->scenario_name, sizeof c->scenario_name);
    if (!c->o.have_duration) {
        c->o.duration_s = port.duration_s;
    }
    const time_t t = time(NULL);
    struct tm tmv;
    gmtime_r(&t, &tmv);
    (void)strftime(c->start_utc, sizeof c->start_utc, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    if (c->o.out_dir == NULL) {
        if (proc_default_out_dir(PROG, c->scenario_name, c->out_buf, sizeof c->out_buf) != 0) {
            return 2;
        }
        c->o.out_dir = c->out_buf;
    } else if (proc_make_out_dir(PROG, c->o.out_dir) != 0) {
        return 2;
    }
    /* the joint count is the configuration's (the plant's must agree: msgs/link/link.h) */
    if (link_open_joints(&c->link, c->o.link_url, link_role_controller, c->app.cfg.n_joints, err,
                         sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    const cycle_cfg_t cc = {c->o.have_watchdog ? c->o.watchdog_periods
                            : port.watchdog_periods > 0u ? port.watchdog_periods : 3u,
                            (uint8_t)link_seq_from_sender(&c->link)};
    cycle_init(&c->cyc, &cc);
    int from_file = 0;
    const int a = link_faults_attach(&c->link, &c->inj, &c->o.inj, &port.faults, &port.faults.cmd_inject,
                                     "cmd_inject", c->o.link_url, &from_file, err, sizeof err);
    if (a < 0) {
        fprintf(stderr, PROG ": %s%s%s\n", from_file ? c->o.scenario : "", from_file ? ": " : "",
                err);
        return 2;
    }
    c->inj_on = a == 1;
    /* the recorder's ring: allocated and touched now, before mlockall pins it */
    c->n_periods = proc_periods(c->o.duration_s);
    return ctl_open_files(c);
    return 0;
}

/* Runs the loop of the mode after the first state. Returns the exit status. */
static int run(ctl_t *c)
{
    c->t_start_ns = link_now_ns();
    const int first = wait_first_state(c);
    if (first == -2) {
        fputs(PROG ": link receive error while waiting for the first state\n", stderr);
        return 1;
    }
    if (first != 0 && !g_stop) {
        const uint32_t bad = link_get_stats(&c->link)->bad_mac;
        if (bad != 0u) { /* states came, none with our tag: another key (or none) at the other end */
            fprintf(stderr, PROG ": no state from the simulator within %.1f s on %s: %u refused for "
                            "a wrong MAC (do both ends use the same #auth= key?)\n",
                    c->startup_timeout_s, c->o.link_url, (unsigned)bad);
        } else {
            fprintf(stderr, PROG ": no state from the simulator within %.1f s on %s "
                            "(is `host_sim serve` running on the same link?)\n",
                    c->startup_timeout_s, c->o.link_url);
        }
        return 1;
    }
    if (g_stop) {
        return 0;
    }
    c->seq0 = c->app.seq;
    c->t_start_ns = link_now_ns();
    const int rc = c->o.lockstep ? loop_lockstep(c) : loop_realtime(c);
    /* late answers of the last cycles (realtime): a short drain */
    for (const uint64_t until = link_now_ns() + 20000000u; !c->o.lockstep && c->n > 0u &&
                                                          link_now_ns() < until;) {
        wire_state_t st;
        link_rx_info_t info;
        if (link_recv_state(&c->link, &st, 5000, &info) == link_ok) {
            (void)take_state(c, &st, &info);
        }
    }
    return rc;
}

int main(int argc, char **argv)
{
    static ctl_t c; /* large (app + bookkeeping): static storage, one per process */
    int rc = parse_opts(argc, argv, &c);
    if (rc != 0) {
        return rc < 0 ? 0 : rc;
    }
    rc = setup(&c);
    if (rc != 0) {
        (void)recorder_close(&c.rec);
        link_close(&c.link);
        return rc;
    }
    rt_on_stop_signals(on_stop);
    rt_on_signal(SIGUSR1, on_clear);
    proc_rt_setup(&c.rt, PROG, c.o.priority, c.o.cpu);
    rc = run(&c);
    if (c.inj_on && link_flush_inject(&c.link) != 0) { /* held at the end: sent, not counted */
        proc_warn(&c.rt, PROG, "injection: the command held at the end could not be sent");
    }
    const int wrc = ctl_close_files(&c);
    if (!c.o.quiet) {
        fprintf(stderr, PROG ": %zu cycles, overruns %" PRIu64 ", skipped %" PRIu64
                        ", watchdog events %u, fault 0x%x%s -> %s\n",
                c.n, c.overruns, c.skipped_total, (unsigned)c.cyc.err.watchdog_events,
                (unsigned)c.app.fault_bits, g_stop ? " (stopped by signal)" : "", c.o.out_dir);
    }
    link_close(&c.link);
    return (wrc != 0 && rc == 0) ? 1 : rc;
}
