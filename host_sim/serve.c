/* serve.c - `host_sim serve`, the simulator process (see serve.h). */
#include "host_sim/serve.h"

#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "host_sim/cmd_latch.h"
#include "host_sim/log.h"
#include "host_sim/plant.h"
#include "host_sim/plant_wire.h"
#include "host_sim/scenario.h"
#include "host_sim/sensors.h"
#include "msgs/e2e.h"
#include "msgs/host/proc.h"
#include "msgs/host/recorder.h"
#include "msgs/host/rt.h"
#include "msgs/link/link.h"
#include "msgs/link/link_canopen.h"

#define PERIOD_NS 1000000ULL
#define RING_ROWS 16384u         /* plant.csv rows in the recorder's ring: 16 s at 1 kHz */
#define INJECT_TAIL_PERIODS 50u  /* no injection in the last periods of a --duration run */
#define LOCKSTEP_RESEND_NS 50000000ULL

/* Signal flag: a handler can reach nothing else. */
static volatile sig_atomic_t g_stop;
static void on_stop(int sig)
{
    (void)sig;
    g_stop = 1;
}


/* Fault injection happens in the link's send path (msgs/link/link_inject.h); serve owns the
 * injector and says per state whether an event may start. */
typedef struct {
    int on;
    link_inject_t li;
} inject_t;

typedef struct {
    proc_opts_t o;
    proc_rt_t rt;
    scenario_t sc;
    plant_t plant;
    link_t link;
    recorder_t rec;             /* plant.csv, streamed (msgs/host/recorder.h) */
    char header[LOG_ROW_MAX];
    wire_state_t state;
    /* command bookkeeping: the newest command, the watchdog and their counters */
    cmd_latch_t latch;
    uint64_t cmd_rx_ns;         /* link receive time of the newest command */
    uint64_t late_wakeups, extra_steps;
    uint64_t states_sent, send_errors;
    /* the echo check (a second plant): the link's foreign_states at the last state, the periods
     * WIRE_STATE_FOREIGN is still held, the states sent with it */
    uint32_t foreign_seen, foreign_hold;
    uint64_t foreign_flagged;
    inject_t inj;
    uint64_t period, n_periods;
} serve_t;

#define PROG "host_sim serve"

/* ------------------------------------------------------------------ options */
static int parse_sopts(int argc, char **argv, proc_opts_t *o)
{
    const proc_desc_t d = {
        .prog = PROG,
        .sends = "states",
        .inject_key = "state_inject",
        .out_default = ".",
        .duration_default = "lockstep: the scenario's duration_s;\n"
                            "                            realtime: until SIGINT/SIGTERM",
        .watchdog_help = "safe the plant after N periods without a command,\n"
                         "                            1..10000 (default 3)",
        .mode_help = "realtime (own 1 kHz clock, default) or lockstep (one period per\n"
                     "                            command, deterministic)",
        .link_help = "                            or canopen+socketcan://IFNAME or\n"
                     "                            canopen+slcan://tcp:HOST:PORT|unix:PATH|DEVICE: the\n"
                     "                            plant as CiA 402 drives, ?nodes=A,B (default 1,2),\n"
                     "                            a command per SYNC (docs/canopen.md)\n",
        .footer = "Exit: 0 ok, 1 runtime error, 2 bad usage/scenario/link.\n"};
    const int rc = proc_parse_opts(argc, argv, &d, o);
    if (rc == 0 && o->out_dir == NULL) {
        o->out_dir = ".";
    }
    return rc;
}

/* ------------------------------------------------------------------ helpers */
/* plant.csv row of a recorded plant_sensors_t (the recorder's writer thread). */
static size_t format_row(void *user, unsigned k, const void *rec, size_t index, char *buf, size_t n)
{
    (void)user;
    (void)k;
    (void)index;
    return log_format_row(rec, buf, n);
}

static void record_row(serve_t *s, const plant_sensors_t *sens)
{
    plant_sensors_t *slot = recorder_next(&s->rec); /* NULL: ring full or disk full, counted */
    if (slot != NULL) {
        *slot = *sens;
        recorder_commit(&s->rec);
    }
}

/* ------------------------------------------------------------------ sending */
static void send_state(serve_t *s, int may_inject)
{
    s->state.t_send_ns = link_now_ns();
    s->states_sent++;
    s->inj.li.may_inject = may_inject; /* read by the link's injector (if attached) */
    if (link_send_state(&s->link, &s->state) != link_ok) {
        s->send_errors++;
    }
}

/* Senses the plant, fills and sends the next state answering the newest command. */
static void sense_and_send(serve_t *s, int may_inject, uint16_t status)
{
    plant_sensors_t sens;
    plant_sense(&s->plant, &sens);
    record_row(s, &sens);
    plant_wire_state(&s->plant, &sens, &s->state); /* the harness's mapping (plant_wire.h) */
    /* seq = plant period index: the log row of this state has t_s = seq * T_s (realtime catch-up
     * steps make it jump; receivers use the E2E counter, not seq, to detect losses) */
    s->state.seq = (uint32_t)s->period;
    s->state.cmd_seq = cmd_latch_answer_seq(&s->latch);
    s->state.t_cmd_rx_ns = cmd_latch_have_cmd(&s->latch) ? s->cmd_rx_ns : 0u;
    /* a state on our channel that we did not send (the link's echo check): flagged in our states
     * for WIRE_FOREIGN_HOLD periods after the last one, so the controller latches its fault */
    const uint32_t fs = link_get_stats(&s->link)->foreign_states;
    if (fs != s->foreign_seen) {
        s->foreign_seen = fs;
        s->foreign_hold = WIRE_FOREIGN_HOLD;
    }
    if (s->foreign_hold > 0u) {
        s->foreign_hold--;
        status = (uint16_t)(status | WIRE_STATE_FOREIGN);
        s->foreign_flagged++;
    }
    s->state.status = status;
    send_state(s, may_inject);
}

/* ------------------------------------------------------------------ loops */
static int loop_lockstep(serve_t *s)
{
    plant_input_t in;
    uint64_t last_send = link_now_ns();
    cmd_latch_init(&s->latch, s->o.watchdog_periods);
    sense_and_send(s, 0, 0u);
    while (!g_stop && (s->n_periods == 0u || s->period < s->n_periods)) {
        wire_cmd_t c;
        link_rx_info_t info;
        const link_result_t r = link_recv_cmd(&s->link, &c, 20000, &info);
        if (r == link_error) {
            fputs(PROG ": link receive error\n", stderr);
            return 1;
        }
        if (r == link_timeout) {
            /* state 0 until the first command: the controller may not have been listening yet.
             * Afterwards the controller re-sends a command whose answer it lacks (and a re-sent
             * state here would make its stale-state count depend on timing). */
            if (!cmd_latch_have_cmd(&s->latch) && link_now_ns() - last_send >= LOCKSTEP_RESEND_NS) {
                send_state(s, 0);
                last_send = link_now_ns();
            }
            continue;
        }
        const cmd_latch_offer_t o = cmd_latch_offer(&s->latch, &c);
        if (o == cmd_latch_repeated) {
            send_state(s, 0); /* the controller lost our answer: send it again, don't step */
            last_send = link_now_ns();
            continue;
        }
        if (o == cmd_latch_stale) {
            /* a late (delayed) command that passed E2E (its 4-bit counter wrapped: a delay of
             * 12..14 messages): never applied, never answered */
            continue;
        }
        s->cmd_rx_ns = info.rx_ns;
        const uint16_t status = cmd_latch_apply(&s->latch, &s->plant, &in);
        plant_step(&s->plant, &in);
        s->period++;
        if (s->n_periods != 0u && s->period == s->n_periods) {
            break; /* the harness's last period: stepped, not sensed */
        }
        sense_and_send(s, s->n_periods == 0u || s->period + INJECT_TAIL_PERIODS < s->n_periods, status);
        last_send = link_now_ns();
    }
    return 0;
}

static int loop_realtime(serve_t *s)
{
    plant_input_t in;
    const int tty = isatty(STDERR_FILENO);
    uint64_t next = link_now_ns() + PERIOD_NS, next_progress = 0;
    cmd_latch_init(&s->latch, s->o.watchdog_periods);
    while (!g_stop && (s->n_periods == 0u || s->period < s->n_periods)) {
        if (rt_sleep_until(next) == EINTR) {
            continue;
        }
        for (;;) { /* every command received since the last period */
            wire_cmd_t c;
            link_rx_info_t info;
            const link_result_t r = link_recv_cmd(&s->link, &c, 0, &info);
            if (r == link_timeout) {
                break;
            }
            if (r != link_ok) {
                fputs(PROG ": link receive error\n", stderr);
                return 1;
            }
            if (cmd_latch_offer(&s->latch, &c) == cmd_latch_new) {
                s->cmd_rx_ns = info.rx_ns;
            }
        }
        /* CiA 402 drives hold the arm (their brake) until the master's first SYNC: the start-up
         * by SDO takes tens of periods here (a drive answers once per period), and the arm hanging
         * free meanwhile would start every run far from its reference; in lockstep the plant does
         * not step without SYNC either (docs/canopen.md) */
        if (link_is_canopen(&s->link) && !cmd_latch_have_cmd(&s->latch)) {
            next += PERIOD_NS;
            continue;
        }
        /* late wake-up: the plant's physics still advance every period that passed, and the
         * watchdog counts them all (the catch-up steps reuse this wake-up's input) */
        const uint64_t t = link_now_ns();
        uint64_t behind = t > next + PERIOD_NS ? (t - next) / PERIOD_NS : 0u;
        if (behind > 0u) {
            s->late_wakeups++;
        }
        const uint32_t elapsed = behind < UINT32_MAX - 1u ? (uint32_t)behind + 1u : UINT32_MAX;
        const uint16_t status = cmd_latch_step(&s->latch, elapsed, &s->plant, &in);
        const int safe = cmd_latch_is_safe(&s->latch);
        for (; behind > 0u && (s->n_periods == 0u || s->period + 1u < s->n_periods); --behind) {
            plant_sensors_t sens;
            plant_step(&s->plant, &in);
            plant_sense(&s->plant, &sens);
            record_row(s, &sens);
            s->period++;
            s->extra_steps++;
            next += PERIOD_NS;
        }
        plant_step(&s->plant, &in);
        s->period++;
        const int may_inject = cmd_latch_have_cmd(&s->latch) && !safe &&
                               (s->n_periods == 0u || s->period + INJECT_TAIL_PERIODS < s->n_periods);
        sense_and_send(s, may_inject, status);
        next += PERIOD_NS;
        if (!s->o.quiet && t >= next_progress) {
            next_progress = t + (tty ? 1000000000u : 5000000000u);
            fprintf(stderr, "%shost_sim serve: t %.1f s, commands %" PRIu64 ", %s%s", tty ? "\r" : "",
                    (double)s->period * 1e-3, cmd_latch_counts(&s->latch)->received,
                    safe ? "SAFE (no commands)" : "running", tty ? "        " : "\n");
        }
    }
    if (tty && !s->o.quiet) {
        fputc('\n', stderr);
    }
    return 0;
}

/* ------------------------------------------------------------------ output */
static int write_stats(const serve_t *s)
{
    char path[1200];
    (void)snprintf(path, sizeof path, "%s/sim-stats.json", s->o.out_dir);
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    const link_stats_t *ls = link_get_stats(&s->link);
    const cmd_latch_counts_t *lc = cmd_latch_counts(&s->latch);
    fprintf(f, "{\"mode\": \"%s\", \"periods\": %" PRIu64 ", \"log_rows\": %" PRIu64
               ", \"log_rows_dropped\": %" PRIu64 ", \"recording_failed\": %s"
               ", \"commands_received\": %" PRIu64 ", \"commands_repeated\": %" PRIu64
               ", \"commands_stale\": %" PRIu64 ", \"states_sent\": %" PRIu64 ", \"send_errors\": %" PRIu64 ",\n",
            s->o.lockstep ? "lockstep" : "realtime", s->period, s->rec.written, s->rec.dropped,
            s->rec.failed ? "true" : "false", lc->received,
            lc->repeated, lc->stale, s->states_sent, s->send_errors);
    fprintf(f, " \"safe_events\": %" PRIu64 ", \"safe_periods\": %" PRIu64 ", \"late_wakeups\": %" PRIu64
               ", \"extra_steps\": %" PRIu64 ",\n",
            lc->safe_events, lc->safe_periods, s->late_wakeups, s->extra_steps);
    fprintf(f, " \"link\": {\"sent\": %u, \"received\": %u, \"rejected\": %u, \"wrong_joints\": %u, "
               "\"e2e\": {", (unsigned)ls->sent, (unsigned)ls->received, (unsigned)ls->rejected,
            (unsigned)ls->wrong_joints);
    for (int k = 0; k < E2E_STATUS_COUNT; ++k) {
        fprintf(f, "%s\"%s\": %u", k ? ", " : "", e2e_status_name((e2e_status_t)k), (unsigned)ls->e2e[k]);
    }
    fprintf(f, "}, \"rx_errors\": %u, \"undecodable\": %u, \"wrong_length\": %u},\n \"inject\": ",
            (unsigned)ls->rx_errors, (unsigned)ls->undecodable, (unsigned)ls->wrong_length);
    link_inject_write_json(f, s->inj.on ? &s->inj.li : NULL, link_unit_is_frame(&s->link));
    fputs(",\n ", f);
    proc_rt_write_json(f, &s->rt);
    fputs(",\n ", f);
    proc_sets_write_json(f, &s->o.sets);
    fputs(",\n \"plant_err\": {", f);
    fprintf(f, "\"bad_input_mode\": %u, \"bad_input_value\": %u, \"non_finite\": %u, "
               "\"cmd_rejected\": %u, \"saturated\": %u, \"current_limited\": %u},\n",
            (unsigned)s->plant.err.bad_input_mode, (unsigned)s->plant.err.bad_input_value,
            (unsigned)s->plant.err.non_finite, (unsigned)s->plant.err.cmd_rejected,
            (unsigned)s->plant.err.saturated, (unsigned)s->plant.err.current_limited);
    fprintf(f, " \"rating\": {\"supply_v\": %.9g, \"current_limit_a\": %.9g, \"slew_v_per_s\": %.9g, "
               "\"torque_limit_nm\": %.9g, \"cmd_limit\": %.9g},\n",
            s->plant.cfg.rating.supply_v, s->plant.cfg.rating.current_limit_a,
            s->plant.cfg.rating.slew_v_per_s, s->plant.cfg.rating.torque_limit_nm,
            s->plant.cfg.cmd_limit);
    /* [plan] workspace: the smallest true clearance of the run (null: no workspace) */
    if (s->plant.cfg.obst.robot != obst_robot_none && isfinite(s->plant.clearance_min_m)) {
        fprintf(f, " \"clearance_min_m\": %.9g,\n", s->plant.clearance_min_m);
    } else {
        fputs(" \"clearance_min_m\": null,\n", f);
    }
    fprintf(f, " \"commands_jumped\": %" PRIu64 ", \"commands_interleaved\": %" PRIu64
               ", \"link_security\": {\"stale_seq\": %u, \"interleaved\": %u, \"bad_mac\": %u"
               ", \"foreign_states\": %u, \"flagged_states\": %" PRIu64 "}",
            lc->jumps, lc->interleaved, (unsigned)ls->stale_seq, (unsigned)ls->interleaved,
            (unsigned)ls->bad_mac, (unsigned)ls->foreign_states, s->foreign_flagged);
    if (link_is_canopen(&s->link)) { /* the drives' counters (docs/canopen.md) */
        fputs(",\n \"canopen\": ", f);
        link_canopen_write_json(f, &s->link);
    }
    fputs("}\n", f);
    return fclose(f) == 0 ? 0 : -1;
}

/* Scenario, plant, run folder, link, injection, log and its buffer. Returns 0 or an exit status. */
static int setup(serve_t *s, char *path, size_t path_len)
{
    char err[512];
    if (scenario_load_sets(s->o.scenario, &s->o.sets, &s->sc, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    if (plant_init(&s->plant, &s->sc.plant) != 0) {
        fprintf(stderr, PROG ": %s: plant_init rejected the plant configuration\n", s->o.scenario);
        return 2;
    }
    const double dur = s->o.have_duration ? s->o.duration_s : (s->o.lockstep ? s->sc.duration_s : 0.0);
    s->n_periods = (uint64_t)proc_periods(dur);
    if (fabs(s->sc.plant.period_s - PROC_PERIOD_S) > 1e-12) {
        fprintf(stderr, PROG ": %s: serve runs at 1 kHz; [sim] period_s must be 0.001\n", s->o.scenario);
        return 2;
    }
    if (proc_make_out_dir(PROG, s->o.out_dir) != 0) {
        return 2;
    }
    /* the joint count is the plant kind's (the controller's must agree: msgs/link/link.h) */
    if (link_open_joints(&s->link, s->o.link_url, link_role_plant,
                         (unsigned)plant_kind_joints(s->sc.plant.kind), err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    if (s->sc.plant.camera.enabled && !link_carries_images(&s->link)) { /* no state would go out */
        fprintf(stderr, PROG ": %s: %s cannot carry the camera's image (%d points on every state: "
                        "a %s link has no room for it); use lcm://\n", s->o.scenario,
                s->o.link_url, s->sc.plant.camera.n_points, link_transport(&s->link));
        link_close(&s->link);
        return 2;
    }
    /* [faults] of the scenario (msgs/link/link_faults.h); an option overrides its key */
    int from_file = 0;
    const int a = link_faults_attach(&s->link, &s->inj.li, &s->o.inj, &s->sc.faults,
                                     &s->sc.faults.state_inject, "state_inject", s->o.link_url,
                                     &from_file, err, sizeof err);
    if (a < 0) {
        fprintf(stderr, PROG ": %s%s%s\n", from_file ? s->o.scenario : "", from_file ? ": " : "",
                err);
        return 2;
    }
    s->inj.on = a == 1;
    (void)snprintf(path, path_len, "%s/plant.csv", s->o.out_dir);
    const size_t hl = log_header_cfg(&s->sc.plant, s->header, sizeof s->header - 1u);
    s->header[hl] = '\n';
    s->header[hl + 1u] = '\0';
    const recorder_cfg_t rc = {.prog = PROG, .rec_size = sizeof(plant_sensors_t),
                               .capacity = RING_ROWS, .grace = 0u, .n_files = 1u,
                               .paths = {path}, .headers = {s->header}, .format = format_row};
    if (recorder_open(&s->rec, &rc, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    return 0;
}

int serve_main(int argc, char **argv)
{
    static serve_t s; /* large (plant + buffers): static storage, one per process */
    char path[1200];
    memset(&s, 0, sizeof s);
    int rc = parse_sopts(argc, argv, &s.o);
    if (rc != 0) {
        return rc < 0 ? 0 : rc;
    }
    rc = setup(&s, path, sizeof path);
    if (rc != 0) {
        link_close(&s.link);
        return rc;
    }
    rt_on_stop_signals(on_stop);
    proc_rt_setup(&s.rt, PROG, s.o.lockstep ? 0 : s.o.priority, s.o.cpu); /* lockstep: no clock */

    rc = s.o.lockstep ? loop_lockstep(&s) : loop_realtime(&s);
    if (s.inj.on && link_flush_inject(&s.link) != 0) { /* held at the end: sent, not reordered */
        s.send_errors++;
    }
    if (recorder_close(&s.rec) != 0) { /* its one line was printed when it failed */
        rc = rc ? rc : 1;
    }
    if (write_stats(&s) != 0) {
        rc = rc ? rc : 1;
    }
    if (!s.o.quiet) {
        fprintf(stderr, PROG ": %" PRIu64 " periods, %" PRIu64 " commands, %" PRIu64
                        " states, safe events %" PRIu64 "%s -> %s\n",
                s.period, cmd_latch_counts(&s.latch)->received, s.states_sent,
                cmd_latch_counts(&s.latch)->safe_events, g_stop ? " (stopped by signal)" : "",
                s.o.out_dir);
    }
    link_close(&s.link);
    return rc;
}
