/* ctl_files.c - the controller process's output: files, progress line, status and timing
 * messages; see ctl_run.h. */
#include "firmware/port/linux/ctl_run.h"

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include <sys/utsname.h>
#include <unistd.h>

#include "msgs/link/link_canopen.h"

static FILE *open_out(const ctl_t *c, const char *name)
{
    char path[1200];
    (void)snprintf(path, sizeof path, "%s/%s", c->o.out_dir, name);
    FILE *f = fopen(path, "w");
    if (f == NULL && !c->files_quiet) {
        fprintf(stderr, "controller: cannot write %s: %s\n", path, strerror(errno));
    }
    return f;
}

/* Closes f; a failed write anywhere in it (ferror) or a failed close is one line. */
static int close_out(const ctl_t *c, FILE *f, const char *name)
{
    const int bad = ferror(f) != 0;
    if (fclose(f) != 0 || bad) {
        if (!c->files_quiet) {
            fprintf(stderr, "controller: error writing %s/%s\n", c->o.out_dir, name);
        }
        return -1;
    }
    return 0;
}

static int64_t seq_col(uint32_t seq)
{
    return seq == CYCLE_NO_SEQ ? (int64_t)-1 : (int64_t)seq;
}

#define CTL_CSV_HEADER                                                                         \
    "t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,qd2_rad_s,u1,u2,mode1,mode2,fault,cycle,"   \
    "state_seq,fresh,missed\n"
#define TIMING_CSV_HEADER                                                                      \
    "cycle,t_sched_ns,wake_latency_ns,compute_ns,state_age_ns,rtt_ns,up_ns,sim_ns,down_ns,"     \
    "overrun,skipped,cmd_seq,state_seq,fresh\n"

static size_t clip(int n, size_t len)
{
    return (n < 0 || (size_t)n >= len) ? 0u : (size_t)n;
}

/* One row of ctl.csv (file 0) or timing.csv (file 1); runs on the recorder's writer thread,
 * which alone touches c->no_answer until the recorder is closed. */
static size_t format_row(void *user, unsigned k, const void *rec, size_t i, char *buf, size_t len)
{
    ctl_t *c = user;
    const ctl_rec_t *r = rec;
    const cycle_rec_t *a = &r->a;
    if (k == 1u) {
        c->no_answer += r->rtt_ns < 0 ? 1u : 0u;
        return clip(snprintf(buf, len,
                             "%zu,%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64
                             ",%" PRId64 ",%" PRId64 ",%u,%u,%u,%" PRId64 ",%u\n",
                             i, r->t_sched_ns, r->wake_latency_ns, r->compute_ns, r->state_age_ns,
                             r->rtt_ns, r->up_ns, r->sim_ns, r->down_ns, (unsigned)r->overrun,
                             (unsigned)r->skipped, (unsigned)a->cmd_seq, seq_col(a->state_seq),
                             (unsigned)a->fresh),
                    len);
    }
    /* Same expressions and formats as the harness log (tools/harness/harness.c). */
    size_t at = clip(snprintf(buf, len, "%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%u,%u,%zu,%" PRId64
                                   ",%u,%u",
                         (double)a->period * 1e-3, (double)a->q_d_rad[0], (double)a->q_d_rad[1],
                         (double)a->q_rad[0], (double)a->q_rad[1], (double)a->qd_rad_s[0],
                         (double)a->qd_rad_s[1], (double)a->u[0], (double)a->u[1],
                         (unsigned)a->mode[0], (unsigned)a->mode[1], (unsigned)a->fault_bits, i,
                         seq_col(a->state_seq), (unsigned)a->fresh, (unsigned)a->missed),
                len);
    /* joints 3 .. n of a controller of more joints (ctl_header_more) */
    for (unsigned j = 2u; at > 0u && j < a->n_joints && j < APP_MAX_JOINTS; ++j) {
        const size_t m = clip(snprintf(buf + at, len - at, ",%.9g,%.9g,%.9g,%.9g,%u",
                                       (double)a->q_d_rad[j], (double)a->q_rad[j],
                                       (double)a->qd_rad_s[j], (double)a->u[j],
                                       (unsigned)a->mode[j]),
                              len - at);
        at = m > 0u ? at + m : 0u;
    }
    if (at > 0u && a->n_joints > 2u) { /* the task-space view (the CLIK laws), as the harness's */
        for (unsigned t = 0; at > 0u && t < 3u * APP_TASK_MAX; ++t) {
            const float *v = t < APP_TASK_MAX ? a->task_d : t < 2u * APP_TASK_MAX ? a->task : a->task_e;
            const size_t m = clip(snprintf(buf + at, len - at, ",%.9g", (double)v[t % APP_TASK_MAX]),
                                  len - at);
            at = m > 0u ? at + m : 0u;
        }
        const size_t m = at > 0u ? clip(snprintf(buf + at, len - at, ",%.9g,%u",
                                                 (double)a->task_dist_m, (unsigned)a->task_status),
                                        len - at)
                                 : 0u;
        at = m > 0u ? at + m : 0u;
    }
    if (at == 0u || at + 1u >= len) {
        return 0u;
    }
    buf[at] = '\n';
    buf[at + 1u] = '\0';
    return at + 1u;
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

static void read_loadavg(double la[3])
{
    la[0] = la[1] = la[2] = 0.0;
    FILE *lf = fopen("/proc/loadavg", "r");
    if (lf != NULL) {
        if (fscanf(lf, "%lf %lf %lf", &la[0], &la[1], &la[2]) != 3) {
            la[0] = la[1] = la[2] = 0.0;
        }
        fclose(lf);
    }
}

/* Written when the files open (a run killed later still has one) and again when they close,
 * after the real-time set-up: sched_fifo, mlockall and cpu_pinned are then what was granted. */
static int write_meta(const ctl_t *c)
{
    FILE *f = open_out(c, "timing-meta.json");
    if (f == NULL) {
        return -1;
    }
    struct utsname u;
    const double *la = c->loadavg_start;
    if (uname(&u) != 0) {
        memset(&u, 0, sizeof u);
    }
    const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    fprintf(f, "{\"period_ns\": %d, \"priority\": %d, \"sched_fifo\": %s, \"mlockall\": %s, ",
            1000000, c->o.priority, c->rt.g.fifo_granted ? "true" : "false",
            c->rt.g.mlock_granted ? "true" : "false");
    proc_rt_cpu_write_json(f, &c->rt);
    fputs(", \"transport\": ", f);
    proc_json_str(f, link_transport(&c->link));
    fputs(", \"kernel\": ", f);
    proc_json_str(f, u.release);
    fprintf(f, ", \"preempt_rt\": %s, \"cpus\": %ld, \"loadavg\": [%.2f, %.2f, %.2f], ",
            preempt_rt(&u) ? "true" : "false", cpus > 0 ? cpus : 1L, la[0], la[1], la[2]);
    fputs("\"scenario\": ", f);
    proc_json_str(f, c->scenario_name);
    fputs(", \"start_utc\": ", f);
    proc_json_str(f, c->start_utc);
    fputs(", \"mode\": ", f);
    proc_json_str(f, c->o.lockstep ? "lockstep" : "realtime");
    fputs(", \"link\": ", f);
    proc_json_str(f, c->o.link_url);
    fputs(", ", f);
    proc_sets_write_json(f, &c->o.sets);
    fprintf(f, ", \"watchdog_periods\": %u}\n", (unsigned)c->cyc.cfg.watchdog_periods);
    return close_out(c, f, "timing-meta.json");
}

static void write_link_json(FILE *f, const link_stats_t *ls)
{
    fprintf(f, " \"link\": {\"sent\": %u, \"send_errors\": %u, \"received\": %u, \"rejected\": %u, "
               "\"incomplete\": %u, \"bus_errors\": %u, \"saturated\": %u, \"rx_errors\": %u, "
               "\"undecodable\": %u, \"wrong_length\": %u, \"stale_seq\": %u, \"bad_mac\": %u, "
               "\"foreign_cmds\": %u, \"wrong_joints\": %u, \"e2e\": {",
            (unsigned)ls->sent, (unsigned)ls->send_errors, (unsigned)ls->received,
            (unsigned)ls->rejected, (unsigned)ls->incomplete, (unsigned)ls->bus_errors,
            (unsigned)ls->saturated, (unsigned)ls->rx_errors, (unsigned)ls->undecodable,
            (unsigned)ls->wrong_length, (unsigned)ls->stale_seq, (unsigned)ls->bad_mac,
            (unsigned)ls->foreign_cmds, (unsigned)ls->wrong_joints);
    for (int s = 0; s < E2E_STATUS_COUNT; ++s) {
        fprintf(f, "%s\"%s\": %u", s ? ", " : "", e2e_status_name((e2e_status_t)s),
                (unsigned)ls->e2e[s]);
    }
    fputs("}},\n", f);
}

static int write_stats(const ctl_t *c)
{
    FILE *f = open_out(c, "controller-stats.json");
    if (f == NULL) {
        return -1;
    }
    const app_err_t *e = &c->app.err;
    const cycle_err_t *ce = &c->cyc.err;
    fprintf(f, "{\"cycles\": %zu, \"dropped_records\": %" PRIu64 ", \"recording_failed\": %s"
               ", \"overruns\": %" PRIu64
               ", \"skipped_periods\": %" PRIu64 ", \"lockstep_resends\": %" PRIu64
               ", \"states_received\": %" PRIu64 ", \"cycles_without_answer\": %" PRIu64 ",\n",
            c->n, c->rec.dropped, c->rec.failed ? "true" : "false", c->overruns, c->skipped_total,
            c->resends, c->states_rx, c->no_answer);
    fprintf(f, " \"stale_states\": %u, \"future_cmd_states\": %u, \"answers_in_cycle\": %" PRIu64
               ", \"held_cycles\": %u, \"untrusted_stamps\": %" PRIu64 ",\n",
            (unsigned)ce->stale_states, (unsigned)ce->future_states, c->answers_in_cycle,
            (unsigned)ce->held_steps, c->bad_stamps);
    fprintf(f, " \"watchdog_events\": %u, \"watchdog_cycle\": %" PRId64
               ", \"fault_clears\": %u, \"fault_bits\": %u,\n",
            (unsigned)ce->watchdog_events, c->cyc.first_trip_step, (unsigned)ce->clears,
            (unsigned)c->app.fault_bits);
    fprintf(f, " \"send_failure_runs\": %" PRIu64 ",\n", c->send_fail_runs);
    const link_stats_t *ls = link_get_stats(&c->link);
    fprintf(f, " \"second_plant\": {\"foreign_states\": %u, \"conflicting\": %u, \"interleaved\": %u, "
               "\"plant_flagged\": %u, \"events\": %u},\n",
            (unsigned)ce->foreign_states, (unsigned)ls->conflicting_states, (unsigned)ls->interleaved,
            (unsigned)ce->plant_foreign, (unsigned)ce->second_plant_events);
    fprintf(f, " \"second_master\": {\"foreign_cmds\": %u, \"events\": %u}, \"plant_status\": "
               "{\"cmd_stale\": %u, \"brake\": %u, \"fault\": %u, \"safe_events\": %u},\n",
            (unsigned)ce->foreign_cmds, (unsigned)ce->second_master_events,
            (unsigned)ce->plant_cmd_stale, (unsigned)ce->plant_brake, (unsigned)ce->plant_fault,
            (unsigned)ce->plant_safe_events);
    fprintf(f, " \"drive_faults\": {\"events\": %u, \"latches\": %u},\n",
            (unsigned)ce->drive_faults, (unsigned)ce->drive_fault_events);
    if (link_is_canopen(&c->link)) { /* the master's counters (docs/canopen.md) */
        fputs(" \"canopen\": ", f);
        link_canopen_write_json(f, &c->link);
        fputs(",\n", f);
    }
    fputs(" \"inject\": ", f); /* the commands sent: same shape as sim-stats.json's (states) */
    link_inject_write_json(f, c->inj_on ? &c->inj : NULL, link_unit_is_frame(&c->link));
    fputs(",\n", f);
    write_link_json(f, link_get_stats(&c->link));
    fprintf(f, " \"app\": {\"u_sat\": %u, \"integ_hold\": %u, \"nonfinite\": %u, \"enc_jump\": %u, "
               "\"fault_periods\": %u, \"watchdog\": %u, \"q_overflow\": %u, \"enc_xcheck\": %u},\n ",
            (unsigned)e->u_sat, (unsigned)e->integ_hold, (unsigned)e->nonfinite,
            (unsigned)e->enc_jump, (unsigned)e->fault_periods, (unsigned)e->watchdog,
            (unsigned)e->q_overflow, (unsigned)e->enc_xcheck);
    proc_rt_write_json(f, &c->rt);
    fputs("}\n", f);
    return close_out(c, f, "controller-stats.json");
}

static int write_log(const ctl_t *c)
{
    FILE *f = open_out(c, "controller.log");
    if (f == NULL) {
        return -1;
    }
    fprintf(f, "controller: scenario %s, controller %s, mode %s, link %s, start %s\n", c->o.scenario,
            app_ctl_name(c->app.cfg.ctl), c->o.lockstep ? "lockstep" : "realtime", c->o.link_url,
            c->start_utc);
    fprintf(f, "SCHED_FIFO priority %d: %s; mlockall: %s\n", c->o.priority,
            c->rt.g.fifo_granted ? "granted" : "NOT granted",
            c->rt.g.mlock_granted ? "granted" : "NOT granted");
    for (unsigned i = 0; i < c->rt.n_warn; ++i) {
        fprintf(f, "warning: %s\n", c->rt.warn[i]);
    }
    fprintf(f, "cycles %zu, overruns %" PRIu64 ", skipped periods %" PRIu64 ", watchdog events %u"
               " (first at cycle %" PRId64 "), fault bits 0x%x, lockstep resends %" PRIu64 "\n",
            c->n, c->overruns, c->skipped_total, (unsigned)c->cyc.err.watchdog_events,
            c->cyc.first_trip_step, (unsigned)c->app.fault_bits, c->resends);
    return close_out(c, f, "controller.log");
}

/* The record of this cycle: a ring slot, or the scratch record when the recorder has none (ring
 * full or recording stopped: counted by the recorder, the cycle still runs). */
ctl_rec_t *ctl_record_begin(ctl_t *c)
{
    ctl_rec_t *r = recorder_next(&c->rec);
    if (r == NULL) {
        r = &c->scratch;
        memset(r, 0, sizeof *r);
    }
    return r;
}

void ctl_record_end(ctl_t *c, ctl_rec_t *r)
{
    c->last_rec = r->a;
    if (r != &c->scratch) {
        recorder_commit(&c->rec);
        c->n++;
    }
}

void ctl_record_answer(ctl_t *c, const wire_state_t *st, uint64_t rx_ns)
{
    const uint32_t j = st->cmd_seq - c->seq0;
    ctl_rec_t *r = st->cmd_seq != CYCLE_NO_SEQ ? recorder_slot(&c->rec, j) : NULL;
    if (r == NULL || (uint64_t)j >= c->n || r->a.cmd_seq != st->cmd_seq) {
        return; /* not a recorded cycle's command, or too late to fill in */
    }
    /* every answer's stamps are judged, not only the first's: a negative leg, or a stamp outside
     * the run, is not trusted (counted; the legs of a first answer stay -1) */
    const int64_t up = (int64_t)(st->t_cmd_rx_ns - r->t_cmd_send_ns);
    const int64_t sim = (int64_t)(st->t_send_ns - st->t_cmd_rx_ns);
    const int64_t down = (int64_t)(rx_ns - st->t_send_ns);
    const int bad = up < 0 || sim < 0 || down < 0 || st->t_cmd_rx_ns < c->t_start_ns ||
                    st->t_send_ns > rx_ns;
    c->bad_stamps += bad ? 1u : 0u;
    if (r->rtt_ns >= 0) {
        return; /* answered already */
    }
    r->rtt_ns = (int64_t)(rx_ns - r->t_cmd_send_ns);
    r->up_ns = bad ? -1 : up;
    r->sim_ns = bad ? -1 : sim;
    r->down_ns = bad ? -1 : down;
}

int ctl_open_files(ctl_t *c)
{
    char err[1400], p0[1200], p1[1200];
    (void)snprintf(p0, sizeof p0, "%s/ctl.csv", c->o.out_dir);
    (void)snprintf(p1, sizeof p1, "%s/timing.csv", c->o.out_dir);
    /* ctl.csv: the two-joint columns, then per joint 3 .. n (format_row) */
    size_t at = (size_t)snprintf(c->ctl_header, sizeof c->ctl_header, "%s",
                                 CTL_CSV_HEADER) - 1u; /* before its '\n' */
    for (unsigned j = 3u; j <= c->app.cfg.n_joints && j <= APP_MAX_JOINTS; ++j) {
        at += (size_t)snprintf(c->ctl_header + at, sizeof c->ctl_header - at,
                               ",q_d%u_rad,qm%u_rad,qd%u_rad_s,u%u,mode%u", j, j, j, j, j);
    }
    (void)snprintf(c->ctl_header + at, sizeof c->ctl_header - at, "%s\n",
                   c->app.cfg.n_joints > 2u ? ",x_d1,x_d2,x_d3,x_d4,x_c1,x_c2,x_c3,x_c4,e_c1,e_c2,"
                                              "e_c3,e_c4,dist_c_m,clik_status"
                                            : "");
    const recorder_cfg_t rc = {.prog = "controller", .rec_size = sizeof(ctl_rec_t),
                               .capacity = CTL_RING, .grace = CTL_GRACE, .n_files = 2u,
                               .paths = {p0, p1}, .headers = {c->ctl_header, TIMING_CSV_HEADER},
                               .format = format_row, .user = c};
    if (recorder_open(&c->rec, &rc, err, sizeof err) != 0) {
        fprintf(stderr, "controller: %s\n", err);
        return 2;
    }
    read_loadavg(c->loadavg_start);
    return write_meta(c) == 0 ? 0 : 2;
}

int ctl_close_files(ctl_t *c)
{
    int rc = 0;
    if (recorder_close(&c->rec) != 0) {
        rc = -1;
        c->files_quiet = 1; /* reported when it stopped; on a full disk the files below fail too */
    }
    rc |= write_stats(c);
    rc |= write_meta(c);
    rc |= write_log(c);
    return rc;
}

/* ROBOT_TIMING (docs/wire.md): one record per real-time cycle, after the answer window. */
static uint32_t ns_u32(int64_t v)
{
    return v < 0 ? UINT32_MAX : (v > (int64_t)UINT32_MAX ? UINT32_MAX : (uint32_t)v);
}
void ctl_publish_timing(ctl_t *c, const ctl_rec_t *r, uint64_t wake_ns)
{
    wire_timing_t t;
    memset(&t, 0, sizeof t);
    t.seq = r->a.period;
    t.cmd_seq = r->a.cmd_seq;
    t.t_wake_ns = wake_ns;
    t.wake_latency_ns = ns_u32(r->wake_latency_ns);
    t.compute_ns = ns_u32(r->compute_ns);
    t.rtt_ns = ns_u32(r->rtt_ns);
    (void)link_send_timing(&c->link, &t);
}

void ctl_heartbeat(ctl_t *c)
{
    const link_stats_t *ls = link_get_stats(&c->link);
    wire_status_t s;
    memset(&s, 0, sizeof s);
    s.seq = (uint32_t)(c->n / 100u);
    s.t_send_ns = link_now_ns();
    s.mode = (uint8_t)(c->o.lockstep ? 2u : 1u);
    s.fault_bits = c->app.fault_bits;
    s.rx_count = ls->received;
    s.rx_errors = ls->rejected;
    s.deadline_misses = (uint32_t)c->overruns;
    (void)link_send_status(&c->link, &s);
}

void ctl_progress(ctl_t *c, int tty, uint64_t *next_ns, uint64_t t_now)
{
    if (c->o.quiet || t_now < *next_ns) {
        return;
    }
    *next_ns = t_now + (tty ? 1000000000u : 5000000000u);
    const cycle_rec_t *r = c->n > 0u ? &c->last_rec : NULL;
    fprintf(stderr, "%s" "controller: %.1f s, %zu cycles, overruns %" PRIu64 ", skipped %" PRIu64
            ", fault 0x%x, e1 %.4f e2 %.4f rad%s",
            tty ? "\r" : "", (double)(t_now - c->t_start_ns) * 1e-9, c->n, c->overruns,
            c->skipped_total, (unsigned)c->app.fault_bits,
            r ? (double)(r->q_d_rad[0] - r->q_rad[0]) : 0.0,
            r ? (double)(r->q_d_rad[1] - r->q_rad[1]) : 0.0, tty ? "   " : "\n");
    fflush(stderr);
}
