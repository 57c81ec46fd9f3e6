/* msgs/link/link_canopen.c - the CANopen backend of link.h: the plant as CiA 402 drives in cyclic
 * synchronous torque mode, one node per joint (msgs/canopen/co_drive.h), over the frames of
 * socketcan:// or slcan:// (link_frames.h), without the bench's codec or E2E:
 *   canopen+socketcan://IFNAME[?nodes=A,B]
 *   canopen+slcan://tcp:HOST:PORT|unix:PATH|DEVICE[?nodes=A,B&listen=1&wait_s=N]
 * (link.h has the forms, docs/canopen.md the profile). The plant's role: the drives; the
 * controller's role: the CANopen master (msgs/canopen/co_master.h), whose start-up runs inside the
 * first receives. */
#include "msgs/link/link_canopen.h"

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/canopen/co_drive.h"
#include "msgs/canopen/co_master.h"
#include "msgs/link/link_frames.h"

#define CO_LINK_SLICE_US 1000 /* longest wait for a frame before the drives' clocks are ticked */
#define CO_LINK_NODES_DEFAULT_0 1u
#define CO_LINK_NODES_DEFAULT_1 2u

/* plant: a run of SYNCs whose TPDOs were sampled at consecutive plant periods, SYNC number
 * sync0 + i at period period0 + i for i < n (the report pairs the controller's rows, numbered by
 * SYNC, with plant.csv's by it) */
typedef struct {
    uint32_t sync0, period0, n;
} co_sync_run_t;

typedef struct {
    link_t inner;                       /* the frame transport, opened in the link's role */
    co_drive_t drive[WIRE_N_JOINTS];    /* plant: joint j is node nodes[j] */
    co_master_t master;                 /* controller: drive j is node nodes[j] */
    int failed_said;                    /* controller: the start-up's failure line was printed */
    uint32_t last_cmd_seq;              /* controller: the command of the last SYNC */
    uint64_t sync_ns;                   /* ... when that SYNC went out */
    int synced, delivered;              /* a SYNC went out; its state was returned */
    uint64_t last_rx_ns;                /* the newest TPDO's arrival */
    uint32_t sync_no;                   /* controller: the master's SYNCs so far, the last one's
                                           number (the state's seq) */
    uint8_t nodes[WIRE_N_JOINTS];
    uint32_t cmd_seq;                   /* commands yielded (one per SYNC cycle) */
    int32_t last_pos[WIRE_N_JOINTS];
    uint32_t last_state_seq;
    int have_pos;
    co_sync_run_t *runs;                /* plant: the SYNC -> period runs so far (heap, grown) */
    size_t n_runs, cap_runs;
    uint32_t runs_lost;                 /* plant: samples not recorded (no memory) */
    link_canopen_counts_t counts;
} co_link_t;

/* A drive's frames go straight to the transport; a failure counts in the link's send_errors. */
static int drive_send(void *ctx, const co_frame_t *f)
{
    link_t *self = ctx;
    co_link_t *im = self->impl;
    if (link_frames_write_raw(&im->inner, f) != 0) {
        self->stats.send_errors++;
        return -1;
    }
    im->counts.frames_sent++;
    return 0;
}

/* "nodes=A,B" (up to '&' or the end): two distinct node ids 1..127. 0, or -1. */
static int parse_nodes(const char *o, uint8_t nodes[WIRE_N_JOINTS])
{
    char *end = NULL;
    const unsigned long a = strtoul(o, &end, 10);
    unsigned long b;
    if (end == o || *end != ',') {
        return -1;
    }
    o = end + 1;
    b = strtoul(o, &end, 10);
    if (end == o || (*end != '\0' && *end != '&') || a < CO_NODE_ID_MIN || a > CO_NODE_ID_MAX ||
        b < CO_NODE_ID_MIN || b > CO_NODE_ID_MAX || a == b) {
        return -1;
    }
    nodes[0] = (uint8_t)a;
    nodes[1] = (uint8_t)b;
    return 0;
}

/* Splits url_rest (socketcan://... or slcan://..., with a query) into the transport's URL without
 * this backend's options (into buf) and the node ids. 0, or -1 with err. */
/* The master's URL options (0: not given, co_master_cfg_default's). */
typedef struct {
    uint32_t rated_mnm;     /* rated_nm=R: 0x6076 */
    uint16_t hb_timeout_ms; /* hb_timeout_ms=T: the heartbeat watch both ways (master, 0x1016) */
} co_link_opts_t;

/* "KEY=V" of a master option: V in [lo, hi] (up to '&' or the end) into *v. 0, or -1. */
static int master_opt(const char *v, double lo, double hi, double *out)
{
    char *end = NULL;
    const double x = strtod(v, &end);
    if (end == v || (*end != '\0' && *end != '&') || !(x >= lo && x <= hi)) {
        return -1;
    }
    *out = x;
    return 0;
}

static int parse_url(const char *url_rest, char *buf, size_t n, uint8_t nodes[WIRE_N_JOINTS],
                     co_link_opts_t *mo, char *err, size_t err_len)
{
    const char *q = strchr(url_rest, '?');
    size_t len = q != NULL ? (size_t)(q - url_rest) : strlen(url_rest);
    nodes[0] = CO_LINK_NODES_DEFAULT_0;
    nodes[1] = CO_LINK_NODES_DEFAULT_1;
    mo->rated_mnm = 0u; /* not given */
    mo->hb_timeout_ms = 0u;
    if (len + 1u > n) {
        (void)snprintf(err, err_len, "canopen: URL too long: canopen+%s", url_rest);
        return -1;
    }
    memcpy(buf, url_rest, len);
    buf[len] = '\0';
    while (q != NULL) {
        const char *o = q + 1;
        const size_t k = strcspn(o, "&");
        if (strncmp(o, "nodes=", 6u) == 0) {
            if (parse_nodes(o + 6, nodes) != 0) {
                (void)snprintf(err, err_len, "canopen: bad '%.*s' in 'canopen+%s' (want nodes=A,B: "
                               "two different node ids 1..127, joint 0 then joint 1)",
                               (int)(k < 40u ? k : 40u), o, url_rest);
                return -1;
            }
        } else if (strncmp(o, "rated_nm=", 9u) == 0 || strncmp(o, "hb_timeout_ms=", 14u) == 0) {
            const int rated = o[0] == 'r';
            double v = 0.0;
            if (master_opt(o + (rated ? 9 : 14), rated ? 0.001 : 11.0, rated ? 100000.0 : 65535.0,
                           &v) != 0) {
                (void)snprintf(err, err_len, "canopen: bad '%.*s' in 'canopen+%s' (want %s)",
                               (int)(k < 40u ? k : 40u), o, url_rest,
                               rated ? "rated_nm=N: 0x6076 in N m, 0.001..100000"
                                     : "hb_timeout_ms=T: 11..65535, over the drives' 10 ms heartbeat");
                return -1;
            }
            if (rated) {
                mo->rated_mnm = (uint32_t)(v * 1000.0 + 0.5);
            } else {
                mo->hb_timeout_ms = (uint16_t)v;
            }
        } else if (strncmp(o, "e2e=", 4u) == 0) {
            (void)snprintf(err, err_len, "canopen: '%.*s' in 'canopen+%s': CANopen frames carry no "
                           "E2E (docs/canopen.md says what protects them)", (int)(k < 40u ? k : 40u),
                           o, url_rest);
            return -1;
        } else if (len + 1u + k + 1u <= n) { /* the transport's own option */
            buf[len++] = strchr(buf, '?') != NULL ? '&' : '?';
            memcpy(buf + len, o, k);
            len += k;
            buf[len] = '\0';
        }
        q = strchr(o, '&');
    }
    return 0;
}

/* The master's frames go straight to the transport, as the drives' (drive_send). */
static int master_send(void *ctx, const co_frame_t *f)
{
    return drive_send(ctx, f);
}

/* The controller's master: drive j is node nodes[j], the defaults of co_master_cfg_default
 * (period 1 ms = APP_TS_S, docs/canopen.md "The master"). 0, or -1 with err. */
static int master_init(link_t *self, co_link_t *im, const co_link_opts_t *mo, char *err,
                       size_t err_len)
{
    co_master_cfg_t cfg;
    co_master_io_t io;
    unsigned j;
    co_master_cfg_default(&cfg);
    cfg.n_drives = WIRE_N_JOINTS;
    if (mo->rated_mnm != 0u) { /* else co_master_cfg_default's 200 N m */
        cfg.rated_torque_mnm = mo->rated_mnm;
    }
    if (mo->hb_timeout_ms != 0u) { /* else 50 ms, both ways */
        cfg.drive_hb_timeout_ms = mo->hb_timeout_ms;
        cfg.drive_hb_consumer_ms = mo->hb_timeout_ms;
    }
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        cfg.node[j] = im->nodes[j];
    }
    io.send = master_send;
    io.ctx = self;
    if (co_master_init(&im->master, &cfg, &io) != 0) {
        (void)snprintf(err, err_len, "canopen: the master refuses nodes %u,%u (distinct ids 1..127, "
                       "not the master's own %u)", (unsigned)im->nodes[0], (unsigned)im->nodes[1],
                       (unsigned)cfg.master_node);
        return -1;
    }
    return 0;
}

static int open_link(link_t *self, const char *url_rest, char *err, size_t err_len)
{
    char inner_url[512];
    co_link_t *im;
    co_drive_io_t io;
    int rc;
    unsigned j;
    uint8_t nodes[WIRE_N_JOINTS];
    co_link_opts_t mo;
    if (parse_url(url_rest, inner_url, sizeof inner_url, nodes, &mo, err, err_len) != 0) {
        return -1;
    }
    if (self->role == link_role_plant && (mo.rated_mnm != 0u || mo.hb_timeout_ms != 0u)) {
        (void)snprintf(err, err_len, "canopen: rated_nm= and hb_timeout_ms= in 'canopen+%s' are the "
                       "master's: the controller writes 0x6076 by SDO and watches the heartbeats",
                       url_rest);
        return -1;
    }
    if (self->n_joints != (uint8_t)WIRE_N_JOINTS) {
        (void)snprintf(err, err_len, "canopen: %u joints: this profile has %u drives (nodes=A,B)",
                       (unsigned)self->n_joints, (unsigned)WIRE_N_JOINTS);
        return -1;
    }
    im = calloc(1u, sizeof *im);
    if (im == NULL) {
        (void)snprintf(err, err_len, "canopen: out of memory");
        return -1;
    }
    im->inner.role = self->role;
    im->inner.n_joints = (uint8_t)WIRE_N_JOINTS;
    io.send = drive_send;
    io.ctx = self;
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        im->nodes[j] = nodes[j];
        if (self->role == link_role_plant &&
            co_drive_init(&im->drive[j], nodes[j], &io) != 0) { /* the node ids are checked */
            (void)snprintf(err, err_len, "canopen: the drive's dictionary table is refused by "
                           "co_od_check (msgs/canopen/co_drive_od.c)");
            free(im);
            return -1;
        }
    }
    if (self->role == link_role_controller && master_init(self, im, &mo, err, err_len) != 0) {
        free(im);
        return -1;
    }
    if (strncmp(inner_url, "slcan://", 8u) == 0) {
        rc = link_ops_slcan.open(&im->inner, inner_url + 8, err, err_len);
        im->inner.ops = &link_ops_slcan;
    } else if (strncmp(inner_url, "socketcan://", 12u) == 0) {
        rc = link_socketcan_open_any_id(&im->inner, inner_url + 12, err, err_len);
        im->inner.ops = &link_ops_socketcan;
    } else {
        (void)snprintf(err, err_len, "canopen: unknown transport in 'canopen+%s' (use "
                       "canopen+socketcan://IFNAME or canopen+slcan://tcp:HOST:PORT|unix:PATH|DEVICE)",
                       url_rest);
        rc = -1;
    }
    if (rc != 0) {
        free(im);
        return -1;
    }
    self->impl = im;
    if (self->role == link_role_controller) { /* the start-up runs in the receives */
        co_master_start(&im->master, link_now_ns() / 1000u);
        return 0;
    }
    for (j = 0u; j < WIRE_N_JOINTS; j++) { /* on the bus: the boot-up frames */
        co_drive_boot(&im->drive[j], link_now_ns() / 1000u);
    }
    return 0;
}

static void tick_all(co_link_t *im)
{
    const uint64_t now_us = link_now_ns() / 1000u;
    unsigned j;
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        co_drive_tick(&im->drive[j], now_us);
    }
}

/* The command of a cycle: joint j in torque mode with drive j's output, or off. */
static void make_cmd(co_link_t *im, uint64_t rx_ns, wire_cmd_t *msg)
{
    unsigned j;
    memset(msg, 0, sizeof *msg);
    msg->seq = im->cmd_seq++;
    msg->t_send_ns = rx_ns; /* CANopen carries no send stamp: the SYNC's arrival */
    msg->n_joints = (uint8_t)WIRE_N_JOINTS;
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        co_drive_output_t o;
        co_drive_output(&im->drive[j], &o);
        if (o.torque_on) {
            msg->mode[j] = (uint8_t)wire_mode_torque;
            msg->u[j] = (float)((double)o.torque_permille * (double)o.rated_torque_mnm * 1e-6);
        } else {
            msg->mode[j] = (uint8_t)wire_mode_off;
        }
        if (o.fault_reset) {
            msg->flags |= WIRE_CMD_FLAG_CLEAR_FAULT;
        }
    }
}

/* The next frame within at most CO_LINK_SLICE_US and the caller's deadline (timeout_us < 0:
 * none): link_ok with *f, link_timeout when the slice passed without one (the caller ticks its
 * nodes and judges its deadline), link_error. */
static link_result_t next_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_codec_frame_t *f, uint64_t *rx_ns)
{
    co_link_t *im = self->impl;
    const uint64_t now = link_now_ns();
    int64_t slice = CO_LINK_SLICE_US;
    link_result_t lr;
    if (timeout_us >= 0) {
        const int64_t left = now >= deadline ? 0 : (int64_t)((deadline - now) / 1000u);
        slice = left < slice ? left : slice;
    }
    lr = link_frames_read_raw(&im->inner, slice, now + (uint64_t)slice * 1000u, f, rx_ns);
    self->stats.rx_errors = im->inner.stats.rx_errors;
    self->stats.bus_errors = im->inner.stats.bus_errors;
    if (lr == link_ok) {
        im->counts.frames_received++;
    }
    return lr;
}

/* The end of the caller's wait: 1 when timeout_us >= 0 and deadline has passed. */
static int past(int64_t timeout_us, uint64_t deadline)
{
    return timeout_us >= 0 && link_now_ns() >= deadline;
}

/* Frames to the drives until a SYNC every drive takes as a cycle; ticks them between frames. */
static link_result_t recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us,
                              link_rx_info_t *info)
{
    co_link_t *im = self->impl;
    const uint64_t deadline = timeout_us >= 0 ? link_now_ns() + (uint64_t)timeout_us * 1000u : 0u;
    for (;;) {
        can_codec_frame_t f;
        uint64_t rx_ns = 0u;
        unsigned j, syncs = 0u, refused = 0u;
        const link_result_t lr = next_frame(self, timeout_us, deadline, &f, &rx_ns);
        if (lr == link_error) {
            return link_error;
        }
        if (lr == link_timeout) {
            tick_all(im);
            if (past(timeout_us, deadline)) {
                return link_timeout;
            }
            continue;
        }
        for (j = 0u; j < WIRE_N_JOINTS; j++) {
            const co_drive_rx_t r = co_drive_rx(&im->drive[j], &f, rx_ns / 1000u);
            syncs += r == co_drive_rx_sync;
            refused += r == co_drive_rx_sync_refused;
        }
        if (syncs == WIRE_N_JOINTS) {
            make_cmd(im, rx_ns, msg);
            info->rx_ns = rx_ns;
            info->e2e = e2e_status_ok;
            info->rejected = 0u;
            self->stats.received++;
            im->counts.cycles++;
            return link_ok;
        }
        if (syncs + refused != 0u) {
            im->counts.syncs_not_cycles++; /* refused by a drive: no step of the plant */
        }
    }
}

/* The difference of two free-running int32 counters, wrap-safe (two's complement). */
static int64_t counter_diff(int32_t a, int32_t b)
{
    const uint32_t w = (uint32_t)a - (uint32_t)b;
    return w <= (uint32_t)INT32_MAX ? (int64_t)w : -(int64_t)(~w) - 1;
}

static int32_t sat_i32(int64_t v)
{
    return (int32_t)(v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : v));
}

/* SYNC number sync (drive 0's SYNCs so far, the master's numbering on a bus that lost none)
 * answered with the state of plant period period: extends the last run or starts one. */
static void note_sync_period(co_link_t *im, uint32_t sync, uint32_t period)
{
    co_sync_run_t *r = im->n_runs ? &im->runs[im->n_runs - 1u] : NULL;
    if (r != NULL && sync - r->sync0 == r->n && period - r->period0 == r->n) {
        r->n++;
        return;
    }
    if (im->n_runs == im->cap_runs) {
        const size_t cap = im->cap_runs ? 2u * im->cap_runs : 64u;
        co_sync_run_t *p = realloc(im->runs, cap * sizeof *p);
        if (p == NULL) {
            im->runs_lost++;
            return;
        }
        im->runs = p;
        im->cap_runs = cap;
    }
    im->runs[im->n_runs].sync0 = sync;
    im->runs[im->n_runs].period0 = period;
    im->runs[im->n_runs].n = 1u;
    im->n_runs++;
}

/* The state sampled: the drives' actual values (0x6064 the motor-side incremental counts, 0x606C
 * their change per period times 1000 per second) and the TPDOs due. */
static link_result_t send_state(link_t *self, const wire_state_t *state)
{
    co_link_t *im = self->impl;
    const uint64_t now_us = link_now_ns() / 1000u;
    const uint32_t periods = im->have_pos ? state->seq - im->last_state_seq : 0u;
    uint32_t tpdos = 0u, errors0 = self->stats.send_errors;
    unsigned j;
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        const int32_t pos = state->enc_incr_counts[j];
        const int64_t d = periods != 0u ? counter_diff(pos, im->last_pos[j]) : 0;
        const int32_t vel = sat_i32(periods != 0u ? d * 1000 / (int64_t)periods : 0);
        const uint32_t sent0 = co_drive_counts(&im->drive[j])->tpdos_sent;
        co_drive_set_actual(&im->drive[j], pos, vel, (state->status & WIRE_STATE_FAULT) != 0u);
        /* the joint's absolute encoder as its count (a drive reports positions, not Gray
         * words); the master's side takes the word back (co_master_get_state) */
        co_drive_set_additional(&im->drive[j], (int32_t)co_gray16_to_count(state->enc_gray[j]));
        co_drive_send_tpdos(&im->drive[j], now_us);
        tpdos += co_drive_counts(&im->drive[j])->tpdos_sent - sent0;
        im->last_pos[j] = pos;
    }
    im->last_state_seq = state->seq;
    im->have_pos = 1;
    if (self->stats.send_errors != errors0) {
        return link_error;
    }
    if (tpdos != 0u) {
        self->stats.sent++; /* a state answered on the bus */
        note_sync_period(im, co_drive_counts(&im->drive[0])->syncs, state->seq);
    }
    return link_ok;
}

/* ------------------------------------------------------------------ the controller's master */
/* The master's start-up failure as one line on stderr, once (the receive then fails). */
static void say_failure(co_link_t *im)
{
    const co_master_failure_t *fl = co_master_failure(&im->master);
    const co_master_cfg_t *c = &im->master.cfg;
    if (im->failed_said) {
        return;
    }
    im->failed_said = 1;
    fprintf(stderr, "canopen: start-up failed: %s, node %u (joint %u)",
            co_master_fail_name((co_master_fail_t)fl->what), (unsigned)fl->node,
            (unsigned)fl->drive);
    if (fl->index != 0u) {
        fprintf(stderr, ", object 0x%04X sub %u", (unsigned)fl->index, (unsigned)fl->sub);
    }
    switch ((co_master_fail_t)fl->what) {
    case co_master_fail_boot_timeout:
        fprintf(stderr, ": no boot-up within %.1f s of the NMT reset\n", c->boot_timeout_us * 1e-6);
        break;
    case co_master_fail_sdo_timeout:
        fprintf(stderr, ": no SDO answer within %.1f s\n", c->sdo_timeout_us * 1e-6);
        break;
    case co_master_fail_enable_timeout:
        fprintf(stderr, ": not operation enabled within %.1f s of NMT start (statusword 0x%04X)\n",
                c->enable_timeout_us * 1e-6, (unsigned)fl->value);
        break;
    case co_master_fail_fault:
        fprintf(stderr, ": fault bits 0x%02X (1 statusword fault, 2 EMCY 0x%04X, 4 heartbeat "
                        "lost, 8 left operational)\n",
                (unsigned)fl->value, (unsigned)im->master.d[fl->drive].last_emcy);
        break;
    default:
        fprintf(stderr, ": 0x%08X\n", (unsigned)fl->value);
        break;
    }
}

/* A command: the drives' target torques (a joint in another mode than torque: 0, counted), a
 * clear's fault reset, then the RPDOs and the SYNC. Before the start-up ends: link_error. */
static link_result_t send_cmd(link_t *self, const wire_cmd_t *cmd)
{
    co_link_t *im = self->impl;
    const uint64_t now = link_now_ns();
    const uint32_t errors0 = self->stats.send_errors;
    if (co_master_phase(&im->master) != co_master_running) {
        im->counts.cmds_refused++;
        return link_error;
    }
    co_master_set_command(&im->master, cmd, &self->stats.saturated, &im->counts.not_torque);
    (void)co_master_sync(&im->master, now / 1000u);
    im->sync_no = co_master_counts(&im->master)->syncs;
    im->last_cmd_seq = cmd->seq;
    im->sync_ns = now;
    im->synced = 1;
    im->delivered = 0;
    if (self->stats.send_errors != errors0) {
        return link_error;
    }
    self->stats.sent++;
    return link_ok;
}

/* The state of the last SYNC's TPDOs: seq the SYNC's number (from 1), 0x6064 the motor-side
 * increments, 0x60E4 sub 1 the joint's
 * absolute count (as its Gray word), WIRE_STATE_FAULT while a drive's fault is latched. */
static void make_state(co_link_t *im, wire_state_t *st)
{
    co_master_get_state(&im->master, st);
    st->seq = im->sync_no; /* the SYNC's number: in lockstep the plant's period */
    st->cmd_seq = im->last_cmd_seq;
    st->t_cmd_rx_ns = im->sync_ns;
    st->t_send_ns = im->last_rx_ns;
}

/* Frames to the master until every drive's TPDOs of the last SYNC are in. While the start-up
 * runs (co_master.h; its own timeouts bound it), the enable phase SYNCs when
 * co_master_enable_sync_due. */
static link_result_t recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us,
                                link_rx_info_t *info)
{
    co_link_t *im = self->impl;
    co_master_t *m = &im->master;
    const uint64_t deadline = timeout_us >= 0 ? link_now_ns() + (uint64_t)timeout_us * 1000u : 0u;
    for (;;) {
        can_codec_frame_t f;
        uint64_t rx_ns = 0u;
        link_result_t lr;
        const co_master_phase_t ph = co_master_phase(m);
        if (ph == co_master_failed) {
            say_failure(im);
            return link_error;
        }
        if (co_master_enable_sync_due(m, link_now_ns() / 1000u)) {
            im->sync_ns = link_now_ns();
            (void)co_master_sync(m, im->sync_ns / 1000u);
            im->sync_no = co_master_counts(m)->syncs;
            im->synced = co_master_phase(m) == co_master_running; /* its TPDOs: the first state */
            im->delivered = 0;
        }
        if (im->synced && !im->delivered && co_master_cycle_complete(m)) {
            make_state(im, msg);
            im->delivered = 1;
            info->rx_ns = im->last_rx_ns;
            info->e2e = e2e_status_ok;
            info->rejected = 0u;
            self->stats.received++;
            return link_ok;
        }
        lr = next_frame(self, timeout_us, deadline, &f, &rx_ns);
        if (lr == link_error) {
            return link_error;
        }
        if (lr == link_ok) {
            co_master_rx(m, &f, rx_ns / 1000u);
            im->last_rx_ns = rx_ns;
        } else {
            co_master_tick(m, link_now_ns() / 1000u);
        }
        if (im->counts.fault_events != co_master_counts(m)->fault_events) {
            im->counts.fault_events = co_master_counts(m)->fault_events;
            self->stats.drive_faults = im->counts.fault_events;
        }
        if (lr == link_timeout && past(timeout_us, deadline)) {
            return link_timeout;
        }
    }
}

static int no_flush(link_t *self)
{
    (void)self;
    return 0;
}

static void close_link(link_t *self)
{
    co_link_t *im = self->impl;
    if (im == NULL) {
        return;
    }
    if (self->role == link_role_controller && co_master_phase(&im->master) == co_master_running) {
        unsigned j; /* the drives to pre-operational: off from their next SYNC */
        for (j = 0u; j < WIRE_N_JOINTS; j++) {
            co_frame_t f;
            co_frame_nmt(&f, (uint8_t)co_nmt_cs_preop, im->nodes[j]);
            (void)drive_send(self, &f);
        }
    }
    link_close(&im->inner);
    free(im->runs);
    free(im);
}

int link_is_canopen(const link_t *self)
{
    return self->ops == &link_ops_canopen;
}

static const char *nmt_name(co_nmt_state_t s)
{
    switch (s) {
    case co_nmt_stopped:
        return "stopped";
    case co_nmt_operational:
        return "operational";
    case co_nmt_preop:
        return "pre-operational";
    default:
        return "initialising";
    }
}

static const char *const state_names[CO402_N_STATES] = {
    "not ready to switch on", "switch on disabled", "ready to switch on", "switched on",
    "operation enabled", "quick stop active", "fault reaction active", "fault"};

/* Every uint32_t counter of co_drive_counts_t but the transitions, by name. */
#define DC(f) {#f, offsetof(co_drive_counts_t, f)}
static const struct {
    const char *name;
    size_t off;
} drive_counters[] = {
    DC(frames), DC(not_ours), DC(nmt_commands), DC(nmt_other_node), DC(nmt_bad), DC(boot_ups),
    DC(heartbeats_sent), DC(syncs), DC(syncs_stopped), DC(sync_bad_len), DC(sync_repeated),
    DC(sync_bad_counter), DC(sync_counter_jumps), DC(rpdos), DC(rpdo_bad_len),
    DC(rpdo_not_operational), DC(rpdo_values_refused), DC(rpdo_timeouts), DC(tpdos_sent),
    DC(hb_received), DC(hb_timeouts), DC(comm_reactions), DC(reaction_cycle), DC(emcy_sent), DC(faults),
    DC(fault_resets), DC(send_errors)};

static void write_drive_json(FILE *f, const co_drive_t *d)
{
    const co_drive_counts_t *c = co_drive_counts(d);
    const co_sdo_server_counts_t *sc = co_drive_sdo_counts(d);
    const co_drive_vars_t *v = co_drive_vars(d);
    unsigned k;
    fprintf(f, "{\"node\": %u, \"nmt\": \"%s\", \"state\": \"%s\", \"statusword\": %u, "
               "\"error_code\": %u, \"error_register\": %u",
            (unsigned)d->node_id, nmt_name(co_drive_nmt(d)), state_names[co_drive_state(d)],
            (unsigned)v->statusword, (unsigned)v->error_code, (unsigned)v->error_register);
    for (k = 0u; k < sizeof drive_counters / sizeof drive_counters[0]; k++) {
        uint32_t x;
        memcpy(&x, (const unsigned char *)c + drive_counters[k].off, sizeof x);
        fprintf(f, ", \"%s\": %u", drive_counters[k].name, (unsigned)x);
    }
    fputs(", \"transitions\": [", f);
    for (k = 0u; k < CO402_N_TRANSITIONS; k++) {
        fprintf(f, "%s%u", k ? ", " : "", (unsigned)c->transitions[k]);
    }
    fprintf(f, "], \"sdo\": {\"requests\": %u, \"uploads\": %u, \"downloads\": %u, "
               "\"segmented\": %u, \"aborts_sent\": %u, \"client_aborts\": %u, \"bad_dlc\": %u, "
               "\"abandoned\": %u, \"aborts\": {",
            (unsigned)sc->requests, (unsigned)sc->uploads, (unsigned)sc->downloads,
            (unsigned)sc->segmented, (unsigned)sc->aborts_sent, (unsigned)sc->client_aborts,
            (unsigned)sc->bad_dlc, (unsigned)sc->abandoned);
    for (k = 0u; k < CO_SDO_AB_KINDS; k++) {
        fprintf(f, "%s\"0x%08X\": %u", k ? ", " : "", (unsigned)co_sdo_abort_code(k),
                (unsigned)sc->abort_kind[k]);
    }
    fprintf(f, ", \"other\": %u}}}", (unsigned)sc->abort_kind[CO_SDO_AB_KINDS]);
}

/* Every uint32_t counter of co_master_counts_t but the failure kinds, by name. */
#define MC(f) {#f, offsetof(co_master_counts_t, f)}
static const struct {
    const char *name;
    size_t off;
} master_counters[] = {
    MC(frames), MC(not_ours), MC(frames_sent), MC(send_errors), MC(boot_ups), MC(heartbeats),
    MC(hb_timeouts), MC(sdo_requests), MC(sdo_aborts), MC(sdo_timeouts), MC(sdo_bad_answers),
    MC(syncs), MC(rpdos), MC(tpdos), MC(tpdo_bad_len), MC(emcy), MC(emcy_resets),
    MC(fault_events), MC(fault_resets), MC(clears), MC(failures)};

static const char *const phase_names[] = {"idle", "booting", "configuring", "enabling", "running",
                                          "failed"};

/* The controller's "canopen" object: the master (link_canopen.h). */
static void write_master_json(FILE *f, const co_link_t *im)
{
    const co_master_t *m = &im->master;
    const co_master_counts_t *c = co_master_counts(m);
    unsigned k;
    fprintf(f, "{\"role\": \"master\", \"nodes\": [%u, %u], \"phase\": \"%s\", "
               "\"startup_us\": %llu, \"failure\": \"%s\", \"frames_received\": %u, "
               "\"frames_sent\": %u, \"cmds_refused\": %u, \"not_torque\": %u",
            (unsigned)im->nodes[0], (unsigned)im->nodes[1], phase_names[co_master_phase(m)],
            (unsigned long long)co_master_startup_us(m),
            co_master_fail_name((co_master_fail_t)co_master_failure(m)->what),
            (unsigned)im->counts.frames_received, (unsigned)im->counts.frames_sent,
            (unsigned)im->counts.cmds_refused, (unsigned)im->counts.not_torque);
    for (k = 0u; k < sizeof master_counters / sizeof master_counters[0]; k++) {
        uint32_t x;
        memcpy(&x, (const unsigned char *)c + master_counters[k].off, sizeof x);
        fprintf(f, ", \"%s\": %u", master_counters[k].name, (unsigned)x);
    }
    fputs(", \"drives\": [", f);
    for (k = 0u; k < WIRE_N_JOINTS; k++) {
        const co_master_drive_t *d = co_master_drive(m, k);
        fprintf(f, "%s{\"node\": %u, \"nmt\": \"%s\", \"state\": \"%s\", \"statusword\": %u, "
                   "\"faults\": %u, \"last_emcy\": %u}",
                k ? ", " : "", (unsigned)d->node, nmt_name((co_nmt_state_t)d->nmt),
                state_names[co402_state_of(d->statusword)], (unsigned)d->statusword,
                (unsigned)d->faults, (unsigned)d->last_emcy);
    }
    fputs("]}", f);
}

void link_canopen_write_json(FILE *f, const link_t *self)
{
    const co_link_t *im;
    unsigned j;
    if (!link_is_canopen(self)) {
        return;
    }
    im = self->impl;
    if (self->role == link_role_controller) {
        write_master_json(f, im);
        return;
    }
    fprintf(f, "{\"nodes\": [%u, %u], \"frames_received\": %u, \"frames_sent\": %u, "
               "\"cycles\": %u, \"syncs_not_cycles\": %u, \"drives\": [",
            (unsigned)im->nodes[0], (unsigned)im->nodes[1], (unsigned)im->counts.frames_received,
            (unsigned)im->counts.frames_sent, (unsigned)im->counts.cycles,
            (unsigned)im->counts.syncs_not_cycles);
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        fputs(j ? ",\n   " : "\n   ", f);
        write_drive_json(f, &im->drive[j]);
    }
    fprintf(f, "],\n  \"sync_periods_lost\": %u, \"sync_periods\": [", (unsigned)im->runs_lost);
    for (j = 0u; j < im->n_runs; j++) {
        fprintf(f, "%s[%u, %u, %u]", j ? ", " : "", (unsigned)im->runs[j].sync0,
                (unsigned)im->runs[j].period0, (unsigned)im->runs[j].n);
    }
    fputs("]}", f);
}

/* seq_from_sender 0: the link numbers the commands (one per SYNC cycle); no injection
 * (no_inject: the drives send their own frames). */
const link_ops_t link_ops_canopen = {
    .scheme = "canopen+",
    .url_arg = "socketcan://IFNAME|slcan://tcp:HOST:PORT|unix:PATH|DEVICE",
    .transport = "canopen",
    .seq_from_sender = 0,
    .unit_is_frame = 0,
    .no_inject = 1,
    .open = open_link,
    .send_cmd = send_cmd,
    .send_state = send_state,
    .send_status = NULL,
    .send_timing = NULL,
    .recv_cmd = recv_cmd,
    .recv_state = recv_state,
    .flush_inject = no_flush,
    .close = close_link,
};
