/*
 * tools/vm/harness_can.c - bin/harness_can: the in-process closed loop of tools/harness/harness.h
 * with the CAN codec (msgs/can_codec.h) between the two sides, as a reference for the lockstep
 * run over a real CAN bus (tests/integration/test_can_vm_run.sh).
 *
 *   harness_can --scenario F [--duration S] [--log OUT.csv] [--plant-log PLANT.csv] [--quiet]
 *
 * One period k is harness_step() with two extra hops, the ones link_socketcan.c makes around the
 * bus: the state is encoded into its 4 frames (can_codec_state_encode) and assembled again by a
 * state receiver seeded with the last command's seq (can_codec_state_put), and the command is
 * encoded into its 2 frames and assembled by a command receiver (can_codec_cmd_put). So the plant
 * sees u rounded to 0.001 and saturated to +-WIRE_U_MAX (the DBC's int24 scale), and the app sees
 * the 16-bit counters unwrapped, exactly as over CAN; nothing is lost on this in-memory "bus".
 * Time stamps are synthetic (period k sends and receives at (k + 1) ms): no app output depends
 * on them.
 *
 * Output: --log writes the first 18 harness columns (t_s .. fault of harness.h, same formats; u is
 * the app's output before the codec, as the controller's ctl.csv logs it), --plant-log one host_sim/log.h row per period
 * (the sensors read at the start of period k, before the app runs). The summary is harness's,
 * plus the codec's counters and the largest |u applied - u computed| per joint.
 *
 * Exit status: 0 run completed; 1 a latched app fault or non-finite output, or a frame rejected or
 * a message not completed by the codec (cannot happen without a bug: nothing is lost here);
 * 2 usage or scenario error.
 */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host_sim/log.h"
#include "host_sim/plant_wire.h"
#include "msgs/can_codec.h"
#include "tools/harness/harness.h"

#define T_PERIOD_NS 1000000u
/* The columns of the harness log that step_can writes (the first 18 of tools/harness/harness.h). */
#define LOG_HEADER                                                                                 \
    "t_s,q_d1_rad,q_d2_rad,q1_rad,q2_rad,e1_rad,e2_rad,qm1_rad,qm2_rad,qd1_rad_s,qd2_rad_s,u1,u2," \
    "mode1,mode2,tau1_nm,tau2_nm,fault"

typedef struct {
    can_codec_state_tx_t state_tx;
    can_codec_state_rx_t state_rx;
    can_codec_cmd_tx_t cmd_tx;
    can_codec_cmd_rx_t cmd_rx;
    wire_cmd_t cmd_plant;            /* the command as the plant decoded it */
    uint32_t lost;                   /* messages the codec did not deliver */
    double max_abs_du[APP_N_JOINTS]; /* max |u decoded - u sent| */
} can_hop_t;

/* The state of period k through ENC0, ENC1, AUX0, AUX1 and back. */
static void state_hop(can_hop_t *c, const wire_state_t *in, uint32_t last_cmd_seq, int have_cmd,
                      uint64_t t_ns, wire_state_t *out)
{
    can_codec_frame_t fr[CAN_CODEC_STATE_FRAMES];
    can_codec_state_encode(&c->state_tx, in, fr);
    if (have_cmd) {
        can_codec_state_rx_set_cmd_seq_ref(&c->state_rx, last_cmd_seq);
    }
    int done = 0;
    for (unsigned i = 0; i < CAN_CODEC_STATE_FRAMES; ++i) {
        if (can_codec_state_put(&c->state_rx, &fr[i], t_ns, out, NULL) == can_codec_complete) {
            done = 1;
        }
    }
    if (!done) {
        c->lost++;
        *out = *in;
    }
}

/* The command through JOINT0_CMD, JOINT1_CMD and back. */
static void cmd_hop(can_hop_t *c, const wire_cmd_t *in, uint64_t t_ns)
{
    can_codec_frame_t fr[CAN_CODEC_CMD_FRAMES];
    can_codec_cmd_encode(&c->cmd_tx, in, fr);
    int done = 0;
    for (unsigned i = 0; i < CAN_CODEC_CMD_FRAMES; ++i) {
        if (can_codec_cmd_put(&c->cmd_rx, &fr[i], t_ns, &c->cmd_plant, NULL) == can_codec_complete) {
            done = 1;
        }
    }
    if (!done) {
        c->lost++;
        c->cmd_plant = *in;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const double du = fabs((double)c->cmd_plant.u[j] - (double)in->u[j]);
        if (du > c->max_abs_du[j]) {
            c->max_abs_du[j] = du;
        }
    }
}

/* harness_step (tools/harness/harness.c) with the two hops; same statistics and log row. */
static void step_can(harness_t *h, can_hop_t *c, simlog_t *plog)
{
    const uint64_t t_ns = ((uint64_t)h->cycle + 1u) * T_PERIOD_NS;
    plant_sense(&h->plant, &h->sens);
    if (plog != NULL) {
        (void)log_row(plog, &h->sens);
    }
    wire_state_t s = {0};
    s.seq = h->cycle;
    s.cmd_seq = h->cmd.seq;
    s.t_send_ns = t_ns;
    s.t_cmd_rx_ns = t_ns;
    plant_wire_state(&h->plant, &h->sens, &s); /* the simulator's mapping (plant_wire.h) */
    state_hop(c, &s, h->cmd.seq, h->cycle > 0u, t_ns, &h->state);
    (void)cycle_offer_state(&h->cyc, &h->state); /* the controller's runtime, as on the bus */
    const cycle_in_t cin = {h->cycle, 1u, 0u};
    cycle_step(&h->cyc, &h->app, &cin, &h->cmd, NULL);
    h->cmd.t_send_ns = t_ns;
    cmd_hop(c, &h->cmd, t_ns);

    plant_input_t in;
    (void)plant_wire_input(&h->plant, &c->cmd_plant, &in); /* serve's path, range check included */
    const app_monitor_t *m = &h->app.mon;
    double e[APP_MAX_JOINTS] = {0.0};
    harness_track(h, e); /* the statistics of harness_step, on the app's u before the codec */
    if (h->log != NULL) {
        fprintf(h->log, "%.3f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%u,"
                        "%.9g,%.9g,%u\n",
                (double)h->cycle * 1e-3, (double)m->q_d_rad[0], (double)m->q_d_rad[1],
                h->sens.truth.q_rad[0], h->sens.truth.q_rad[1], e[0], e[1], (double)m->q_rad[0],
                (double)m->q_rad[1], (double)m->qd_rad_s[0], (double)m->qd_rad_s[1],
                (double)h->cmd.u[0], (double)h->cmd.u[1], (unsigned)h->cmd.mode[0],
                (unsigned)h->cmd.mode[1], h->sens.truth.tau_nm[0], h->sens.truth.tau_nm[1],
                (unsigned)h->app.fault_bits);
    }
    plant_step(&h->plant, &in);
    h->cycle++;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: harness_can --scenario FILE [--duration S] [--log OUT.csv]\n"
               "                   [--plant-log PLANT.csv] [--quiet]\n"
               "The in-process loop with every state and command through the CAN codec.\n"
               "Exit: 0 ok, 1 fault/non-finite output/codec loss, 2 usage or scenario error.\n");
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"scenario", required_argument, NULL, 's'}, {"log", required_argument, NULL, 'l'},
        {"plant-log", required_argument, NULL, 'p'}, {"duration", required_argument, NULL, 'd'},
        {"quiet", no_argument, NULL, 'q'},           {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *scenario = NULL, *log_path = NULL, *plant_path = NULL;
    double duration = -1.0;
    int quiet = 0, ch;
    while ((ch = getopt_long(argc, argv, "s:l:p:d:qh", opts, NULL)) != -1) {
        switch (ch) {
        case 's': scenario = optarg; break;
        case 'l': log_path = optarg; break;
        case 'p': plant_path = optarg; break;
        case 'd': {
            char *end = NULL;
            duration = strtod(optarg, &end);
            if (end == optarg || *end != '\0' || !(duration > 0.0) || duration > 1e6) {
                fprintf(stderr, "harness_can: --duration: expected seconds in (0, 1e6], got '%s'\n",
                        optarg);
                return 2;
            }
            break;
        }
        case 'q': quiet = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (scenario == NULL || optind != argc) {
        usage(stderr);
        return 2;
    }
    static harness_t h; /* large: plant + app; one per process */
    static can_hop_t c;
    char err[512];
    if (harness_load(&h, scenario, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    const cycle_cfg_t cc = {CYCLE_WATCHDOG_DEFAULT, 0u}; /* CAN: the receiver numbers states */
    cycle_init(&h.cyc, &cc);
    can_codec_state_tx_init(&c.state_tx);
    can_codec_cmd_tx_init(&c.cmd_tx);
    if (can_codec_state_rx_init(&c.state_rx, CAN_CODEC_MAX_DELTA_DEFAULT) != 0 ||
        can_codec_cmd_rx_init(&c.cmd_rx, CAN_CODEC_MAX_DELTA_DEFAULT) != 0) {
        fprintf(stderr, "harness_can: codec init failed\n");
        return 2;
    }
    FILE *log = NULL;
    if (log_path != NULL) {
        log = fopen(log_path, "w");
        if (log == NULL) {
            fprintf(stderr, "harness_can: cannot write %s\n", log_path);
            return 2;
        }
        h.log = log;
        fputs(LOG_HEADER "\n", log);
    }
    simlog_t plog;
    if (plant_path != NULL && log_open(&plog, plant_path, &h.plant.cfg) != 0) {
        fprintf(stderr, "harness_can: cannot write %s\n", plant_path);
        return 2;
    }
    const long n = lround((duration > 0.0 ? duration : h.duration_s) / (double)APP_TS_S);
    for (long k = 0; k < n; ++k) {
        step_can(&h, &c, plant_path != NULL ? &plog : NULL);
    }
    int io_fail = 0;
    if (log != NULL && fclose(log) != 0) {
        io_fail = 1;
    }
    if (plant_path != NULL && log_close(&plog) != 0) {
        io_fail = 1;
    }
    if (io_fail) {
        fprintf(stderr, "harness_can: error writing a log\n");
        return 2;
    }
    const uint32_t rejected = c.state_rx.err.rejected + c.cmd_rx.err.rejected;
    if (!quiet) {
        harness_print_summary(&h, stdout);
        printf("codec: saturated %u, bad_field %u, rejected %u, lost %u; max |u_can - u| %.6g %.6g\n",
               (unsigned)(c.cmd_tx.err.saturated + c.state_tx.err.saturated),
               (unsigned)(c.cmd_tx.err.bad_field + c.state_tx.err.bad_field), (unsigned)rejected,
               (unsigned)c.lost, c.max_abs_du[0], c.max_abs_du[1]);
    }
    if (c.lost != 0u || rejected != 0u) {
        return 1;
    }
    return (h.app.err.fault_periods != 0u || h.app.err.nonfinite != 0u) ? 1 : 0;
}
