/*
 * firmware/port/linux/ctl_run.h - the Linux controller process's run state (bin/controller,
 * main.c) and its output files (ctl_files.c). The per-period rules (freshness, watchdog, held
 * step, clear) are firmware/app/cycle.h; this is what the Linux port adds around them: the link,
 * timing capture and the streamed records.
 *
 * Files in the run folder. ctl.csv and timing.csv are streamed (msgs/host/recorder.h): the loop
 * puts each cycle's record into a ring allocated and touched before the loop, a writer thread
 * writes the rows every 100 ms once a record is final (its answer had CTL_GRACE cycles to
 * arrive), so nothing is allocated or written on the 1 kHz path, memory is bounded whatever the
 * duration, and after kill -9 at most the last ~200 ms of rows are missing. timing-meta.json is
 * written before the loop, controller-stats.json and controller.log at the end (also after
 * SIGINT/SIGTERM):
 *   timing.csv, timing-meta.json   docs/timing-format.md (+ columns cmd_seq, state_seq, fresh)
 *   ctl.csv                        per cycle: t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,
 *                                  qd2_rad_s,u1,u2,mode1,mode2,fault (the app's columns of the
 *                                  harness log, same formats), then cycle,state_seq,fresh,missed
 *   controller-stats.json          counters: cycles, overruns, skipped, watchdog, link E2E, app err
 *   controller.log                 warnings (SCHED_FIFO/mlockall refused, ...) and the summary
 */
#ifndef FIRMWARE_PORT_LINUX_CTL_RUN_H
#define FIRMWARE_PORT_LINUX_CTL_RUN_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/app/app.h"
#include "firmware/app/cycle.h"
#include "msgs/host/proc.h"
#include "msgs/host/recorder.h"
#include "msgs/link/link.h"

/* One executed cycle: the runtime's record and the port's timing of it. */
typedef struct {
    cycle_rec_t a;
    int64_t t_sched_ns, wake_latency_ns, compute_ns, state_age_ns;
    int64_t rtt_ns, up_ns, sim_ns, down_ns;   /* -1: no answer measured */
    uint64_t t_cmd_send_ns;
    uint32_t skipped;        /* periods skipped before this cycle (late wake-up) */
    uint8_t overrun;
} ctl_rec_t;

typedef struct {
    proc_opts_t o;
    double startup_timeout_s;
    app_t app;
    cycle_t cyc;
    link_t link;
    recorder_t rec;          /* ctl.csv + timing.csv */
    ctl_rec_t scratch;       /* a cycle's record when the recorder has no slot (dropped) */
    size_t n;                /* records committed (the next record's index) */
    uint64_t no_answer;      /* records without a measured round trip (counted by the writer) */
    cycle_rec_t last_rec;    /* the last cycle's record (progress line) */
    int files_quiet;         /* the recording failed (reported): the end files try without a word */
    size_t n_periods;        /* the run's length in periods, 0: unbounded */
    uint32_t seq0;           /* app seq of cycle 0 */
    wire_cmd_t last_cmd;     /* the last command sent (a lockstep re-send repeats it) */
    uint64_t answers_in_cycle; /* realtime: commands whose answer arrived within their cycle */
    uint64_t overruns, skipped_total, resends, states_rx;
    uint64_t bad_stamps;     /* answers whose peer stamps give a negative leg (not trusted) */
    /* send errors (e.g. ENETDOWN while a CAN interface is down): counted in link.send_errors,
     * warned once per run of consecutive failures */
    uint64_t send_fail_runs;
    uint64_t send_fail_len;
    proc_rt_t rt;
    char scenario_name[128];
    char start_utc[32];
    double loadavg_start[3]; /* /proc/loadavg when the files were opened (timing-meta.json) */
    char out_buf[512];
    char ctl_header[512];    /* ctl.csv's header (the joints of the app's configuration) */
    uint64_t t_start_ns;
    link_inject_t inj;       /* command-side fault injection */
    int inj_on;
} ctl_t;

#define CTL_RING 16384u    /* records in the ring: 16 s at 1 kHz */
#define CTL_GRACE 100u     /* cycles a record's round trip may still be filled in (100 ms) */

/* Opens the streamed files (ctl.csv, timing.csv) and writes timing-meta.json. Returns 0, or 2
 * after one line. */
int ctl_open_files(ctl_t *c);

/* Drains and closes the streamed files, then writes controller-stats.json and controller.log.
 * Returns 0, or -1 after one line per failure (a recording that stopped on a full disk was
 * reported when it stopped; the files written after it are then not retried). */
int ctl_close_files(ctl_t *c);

/* The record of this cycle: a ring slot, or c->scratch when the recorder has none (ring full or
 * recording stopped: counted by the recorder; the cycle still runs). ctl_record_end commits it. */
ctl_rec_t *ctl_record_begin(ctl_t *c);
void ctl_record_end(ctl_t *c, ctl_rec_t *r);

/* A state st received at rx_ns fills in the round trip of the cycle whose command it answers
 * (first answer only, within CTL_GRACE cycles). Every answer's peer stamps are judged: a negative
 * leg, or a stamp outside the run (before its start, or after the state arrived), is not trusted:
 * c->bad_stamps counts it, and a first answer's legs stay -1. */
void ctl_record_answer(ctl_t *c, const wire_state_t *st, uint64_t rx_ns);

/* ROBOT_TIMING of one real-time cycle (docs/wire.md), sent after its answer window. */
void ctl_publish_timing(ctl_t *c, const ctl_rec_t *r, uint64_t wake_ns);
/* ROBOT_STATUS heartbeat (every 100 ms of the real-time loop). */
void ctl_heartbeat(ctl_t *c);
/* The progress line on stderr (1 s on a terminal, else 5 s), unless --quiet. */
void ctl_progress(ctl_t *c, int tty, uint64_t *next_ns, uint64_t t_now);

#endif /* FIRMWARE_PORT_LINUX_CTL_RUN_H */
