/* msgs/canopen/co_master.c - the CANopen master of the CiA 402 profile; see co_master.h. */
#include "msgs/canopen/co_master.h"

#include <stddef.h>
#include <string.h>

#define DEVICE_TYPE_402 0x0192u
#define SUPPORTED_CST 0x00000200u
#define CW_SHUTDOWN 0x0006u
#define CW_ENABLE 0x000Fu
#define CW_FAULT_RESET 0x0080u
#define MODE_CST 10u

/* What an SDO step does with its object. */
enum {
    OP_WRITE = 0,      /* expedited download of len bytes of the step's value */
    OP_DEVTYPE,        /* read, check the low word 0x0192 */
    OP_VENDOR,         /* read, check cfg.vendor_id */
    OP_PRODUCT,        /* read, check cfg.product_code */
    OP_CST             /* read, check bit 9 */
};

/* Where a write's value comes from. */
enum {
    V_K = 0,           /* k itself */
    V_NODE,            /* k + the node id (COB-IDs) */
    V_HB_PRODUCER,
    V_HB_CONSUMER,
    V_MAX_TORQUE,
    V_RATED,
    V_IP_VALUE,
    V_SYNC_OVF,
    V_RPDO_DEADLINE
};

typedef struct {
    uint16_t index;
    uint8_t sub;
    uint8_t len;  /* bytes: 1, 2 or 4 */
    uint8_t op;
    uint8_t val;
    uint32_t k;
} step_t;

#define W(i, s, n, v, k) {i, s, n, OP_WRITE, v, k}
#define R(i, s, op) {i, s, 4u, op, V_K, 0u}

/* One drive's configuration, in this order (co_master.h, docs/canopen.md). */
static const step_t steps[CO_MASTER_N_STEPS] = {
    R(0x1000u, 0u, OP_DEVTYPE), R(0x1018u, 1u, OP_VENDOR), R(0x1018u, 2u, OP_PRODUCT),
    R(0x6502u, 0u, OP_CST),
    W(0x6060u, 0u, 1u, V_K, MODE_CST), W(0x1017u, 0u, 2u, V_HB_PRODUCER, 0u),
    W(0x1016u, 1u, 4u, V_HB_CONSUMER, 0u), W(0x6007u, 0u, 2u, V_K, 1u),
    W(0x1029u, 1u, 1u, V_K, 0u), W(0x605Au, 0u, 2u, V_K, 2u),
    W(0x6072u, 0u, 2u, V_MAX_TORQUE, 0u), W(0x6076u, 0u, 4u, V_RATED, 0u),
    W(0x60C2u, 1u, 1u, V_IP_VALUE, 0u), W(0x60C2u, 2u, 1u, V_K, 0xFDu /* -3: ms */),
    W(0x1019u, 0u, 1u, V_SYNC_OVF, 0u), W(0x1400u, 5u, 2u, V_RPDO_DEADLINE, 0u),
    /* RPDO1: controlword, target torque */
    W(0x1400u, 1u, 4u, V_NODE, CO_COB_INVALID | CO_COB_RPDO1), W(0x1600u, 0u, 1u, V_K, 0u),
    W(0x1600u, 1u, 4u, V_K, 0x60400010u), W(0x1600u, 2u, 4u, V_K, 0x60710010u),
    W(0x1600u, 0u, 1u, V_K, 2u), W(0x1400u, 2u, 1u, V_K, 1u),
    W(0x1400u, 1u, 4u, V_NODE, CO_COB_RPDO1),
    /* TPDO1: statusword, torque actual, position actual */
    W(0x1800u, 1u, 4u, V_NODE, CO_COB_INVALID | CO_COB_NO_RTR | CO_COB_TPDO1),
    W(0x1A00u, 0u, 1u, V_K, 0u), W(0x1A00u, 1u, 4u, V_K, 0x60410010u),
    W(0x1A00u, 2u, 4u, V_K, 0x60770010u), W(0x1A00u, 3u, 4u, V_K, 0x60640020u),
    W(0x1A00u, 0u, 1u, V_K, 3u), W(0x1800u, 2u, 1u, V_K, 1u),
    W(0x1800u, 1u, 4u, V_NODE, CO_COB_NO_RTR | CO_COB_TPDO1),
    /* TPDO2: velocity actual, additional position actual (the joint's absolute encoder) */
    W(0x1801u, 1u, 4u, V_NODE, CO_COB_INVALID | CO_COB_NO_RTR | (CO_COB_TPDO1 + CO_COB_PDO_STEP)),
    W(0x1A01u, 0u, 1u, V_K, 0u), W(0x1A01u, 1u, 4u, V_K, 0x606C0020u),
    W(0x1A01u, 2u, 4u, V_K, 0x60E40120u), W(0x1A01u, 0u, 1u, V_K, 2u),
    W(0x1801u, 2u, 1u, V_K, 1u),
    W(0x1801u, 1u, 4u, V_NODE, CO_COB_NO_RTR | (CO_COB_TPDO1 + CO_COB_PDO_STEP)),
};

static const char *const fail_names[CO_MASTER_N_FAILS] = {
    "no failure",       "boot-up timeout",  "SDO timeout",       "SDO abort",
    "wrong SDO answer", "not a CiA 402 drive (0x1000)", "wrong identity (0x1018)",
    "no cyclic synchronous torque (0x6502 bit 9)", "enable timeout", "drive fault",
    "configuration refused"};

void co_master_cfg_default(co_master_cfg_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->master_node = 127u;
    cfg->period_us = 1000u;
    cfg->master_hb_ms = 10u;
    cfg->drive_hb_consumer_ms = 50u;
    cfg->drive_hb_ms = 10u;
    cfg->drive_hb_timeout_ms = 50u;
    cfg->rpdo_deadline_ms = 20u;
    cfg->sync_overflow = 0u;
    cfg->vendor_id = 0u;
    cfg->product_code = 0x402u;
    cfg->max_torque_permille = 32767u;
    cfg->rated_torque_mnm = 200000u;
    cfg->boot_timeout_us = 2000000u;
    cfg->sdo_timeout_us = 500000u;
    cfg->enable_timeout_us = 1000000u;
}

static int node_ok(uint8_t n)
{
    return n >= CO_NODE_ID_MIN && n <= CO_NODE_ID_MAX;
}

/* The first bad drive's position, CO_MASTER_MAX_DRIVES for a fault that is not a drive's, or
 * CO_MASTER_MAX_DRIVES + 1 when cfg is usable. */
static unsigned cfg_check(const co_master_cfg_t *c)
{
    unsigned k, i;
    if (c->n_drives < 1u || c->n_drives > CO_MASTER_MAX_DRIVES || !node_ok(c->master_node) ||
        c->period_us < 1000u || c->period_us > 255000u || c->period_us % 1000u != 0u ||
        c->master_hb_ms == 0u || c->drive_hb_ms == 0u ||
        (c->drive_hb_consumer_ms != 0u && c->drive_hb_consumer_ms <= c->master_hb_ms) ||
        c->drive_hb_timeout_ms <= c->drive_hb_ms || c->sync_overflow == 1u ||
        c->sync_overflow > 240u || c->max_torque_permille > 32767u || c->rated_torque_mnm < 1u ||
        c->rated_torque_mnm > 100000000u || c->boot_timeout_us == 0u || c->sdo_timeout_us == 0u ||
        c->enable_timeout_us == 0u) {
        return CO_MASTER_MAX_DRIVES;
    }
    for (k = 0u; k < c->n_drives; k++) {
        if (!node_ok(c->node[k]) || c->node[k] == c->master_node) {
            return k;
        }
        for (i = 0u; i < k; i++) {
            if (c->node[i] == c->node[k]) {
                return k;
            }
        }
    }
    return CO_MASTER_MAX_DRIVES + 1u;
}

int co_master_init(co_master_t *self, const co_master_cfg_t *cfg, const co_master_io_t *io)
{
    const unsigned bad = cfg_check(cfg);
    unsigned k;
    memset(self, 0, sizeof *self);
    self->cfg = *cfg;
    self->io = *io;
    if (bad <= CO_MASTER_MAX_DRIVES) {
        self->fail.what = (uint8_t)co_master_fail_config;
        self->fail.drive = (uint8_t)bad;
        self->fail.node = bad < CO_MASTER_MAX_DRIVES ? cfg->node[bad] : 0u;
        self->phase = (uint8_t)co_master_failed;
        return -1;
    }
    for (k = 0u; k < cfg->n_drives; k++) {
        self->d[k].node = cfg->node[k];
    }
    return 0;
}

static void send(co_master_t *self, const co_frame_t *f)
{
    if (self->io.send(self->io.ctx, f) != 0) {
        self->counts.send_errors++;
    } else {
        self->counts.frames_sent++;
    }
}

static void enter(co_master_t *self, co_master_phase_t p)
{
    self->phase = (uint8_t)p;
    self->phase_us = self->now_us;
}

static void fail(co_master_t *self, co_master_fail_t what, unsigned k, uint16_t index,
                 uint8_t sub, uint32_t value)
{
    if (self->phase == (uint8_t)co_master_failed) {
        return;
    }
    self->fail.what = (uint8_t)what;
    self->fail.drive = (uint8_t)k;
    self->fail.node = k < CO_MASTER_MAX_DRIVES ? self->d[k].node : 0u;
    self->fail.index = index;
    self->fail.sub = sub;
    self->fail.value = value;
    self->counts.failures++;
    self->counts.fail_kind[what]++;
    enter(self, co_master_failed);
}

static void send_nmt(co_master_t *self, uint8_t cs, uint8_t node)
{
    co_frame_t f;
    co_frame_nmt(&f, cs, node);
    send(self, &f);
}

void co_master_start(co_master_t *self, uint64_t now_us)
{
    unsigned k;
    if (self->fail.what == (uint8_t)co_master_fail_config) {
        return;
    }
    self->now_us = now_us;
    self->start_us = now_us;
    self->running_us = 0u;
    self->hb_next_us = now_us;
    self->sync_counter = 0u;
    memset(&self->fail, 0, sizeof self->fail);
    for (k = 0u; k < self->cfg.n_drives; k++) {
        const uint8_t node = self->d[k].node;
        memset(&self->d[k], 0, sizeof self->d[k]);
        self->d[k].node = node;
    }
    enter(self, co_master_booting);
    self->reset_us = now_us;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        send_nmt(self, (uint8_t)co_nmt_cs_reset_comm, self->d[k].node);
    }
}

/* Booting: the NMT reset again to every node whose boot-up has not come, every
 * CO_MASTER_BOOT_RETRY_US. */
static void boot_retry(co_master_t *self)
{
    unsigned k;
    if (self->now_us - self->reset_us < CO_MASTER_BOOT_RETRY_US) {
        return;
    }
    self->reset_us = self->now_us;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        if (!self->d[k].booted) {
            send_nmt(self, (uint8_t)co_nmt_cs_reset_comm, self->d[k].node);
        }
    }
}

/* Latches fault bits of drive k; a bit new to the latch is one event. During start-up a fault
 * event ends it. */
static void latch(co_master_t *self, unsigned k, uint8_t bits)
{
    const uint8_t fresh = (uint8_t)(bits & ~self->d[k].faults);
    if (fresh == 0u) {
        return;
    }
    self->d[k].faults |= fresh;
    self->counts.fault_events++;
    if (self->phase == (uint8_t)co_master_configuring ||
        self->phase == (uint8_t)co_master_enabling) {
        fail(self, co_master_fail_fault, k, 0u, 0u, self->d[k].faults);
    }
}

/* ------------------------------------------------------------------ SDO client */
static uint32_t step_value(const co_master_t *self, unsigned k, const step_t *s)
{
    const co_master_cfg_t *c = &self->cfg;
    switch (s->val) {
    case V_NODE:
        return s->k + self->d[k].node;
    case V_HB_PRODUCER:
        return c->drive_hb_ms;
    case V_HB_CONSUMER:
        return c->drive_hb_consumer_ms == 0u
                   ? 0u
                   : ((uint32_t)c->master_node << 16) | c->drive_hb_consumer_ms;
    case V_MAX_TORQUE:
        return c->max_torque_permille;
    case V_RATED:
        return c->rated_torque_mnm;
    case V_IP_VALUE:
        return c->period_us / 1000u;
    case V_SYNC_OVF:
        return c->sync_overflow;
    case V_RPDO_DEADLINE:
        return c->rpdo_deadline_ms;
    default:
        return s->k;
    }
}

static void sdo_send_step(co_master_t *self, unsigned k)
{
    const step_t *s = &steps[self->d[k].step];
    co_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = CO_COB_RSDO + self->d[k].node;
    f.dlc = 8u;
    if (s->op == OP_WRITE) {
        /* initiate download, expedited, size indicated: n = 4 - len unused bytes */
        f.data[0] = (uint8_t)((CO_SDO_CCS_DN_INIT << 5) | ((4u - s->len) << 2) | 0x03u);
        co_put_u32(f.data + 4, step_value(self, k, s));
    } else {
        f.data[0] = (uint8_t)(CO_SDO_CCS_UP_INIT << 5);
    }
    co_put_u16(f.data + 1, s->index);
    f.data[3] = s->sub;
    self->d[k].sdo_busy = 1u;
    self->d[k].sdo_sent_us = self->now_us;
    self->counts.sdo_requests++;
    send(self, &f);
}

/* Every drive configured: NMT start, then the enable sequence. */
static void all_configured(co_master_t *self)
{
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        if (!self->d[k].configured) {
            return;
        }
    }
    for (k = 0u; k < self->cfg.n_drives; k++) {
        send_nmt(self, (uint8_t)co_nmt_cs_start, self->d[k].node);
        self->d[k].start_pending = 1u;
        self->d[k].start_us = self->now_us;
        self->d[k].reset_req = 1u; /* a drive found in fault takes one reset */
    }
    enter(self, co_master_enabling);
}

/* The next step of drive k, or the end of its list. */
static void sdo_next(co_master_t *self, unsigned k)
{
    co_master_drive_t *d = &self->d[k];
    if (d->restart) {
        d->restart = 0u;
        d->step = 0u;
    }
    if (d->step >= CO_MASTER_N_STEPS) {
        d->configured = 1u;
        all_configured(self);
        return;
    }
    sdo_send_step(self, k);
}

/* Checks a value read against the step's expectation. 0 ok, else the failure kind. */
static co_master_fail_t read_check(const co_master_t *self, const step_t *s, uint32_t v)
{
    switch (s->op) {
    case OP_DEVTYPE:
        return (v & 0xFFFFu) == DEVICE_TYPE_402 ? co_master_fail_none : co_master_fail_device_type;
    case OP_VENDOR:
        return v == self->cfg.vendor_id ? co_master_fail_none : co_master_fail_identity;
    case OP_PRODUCT:
        return v == self->cfg.product_code ? co_master_fail_none : co_master_fail_identity;
    case OP_CST:
        return (v & SUPPORTED_CST) != 0u ? co_master_fail_none : co_master_fail_no_cst;
    default:
        return co_master_fail_none;
    }
}

/* An SDO answer (0x580 + node) to drive k's request. */
static void sdo_answer(co_master_t *self, unsigned k, const co_frame_t *f)
{
    co_master_drive_t *d = &self->d[k];
    const step_t *s = &steps[d->step < CO_MASTER_N_STEPS ? d->step : 0u];
    const uint8_t cmd = f->data[0];
    co_master_fail_t why = co_master_fail_none;
    uint32_t value = 0u;
    if (self->phase != (uint8_t)co_master_configuring || !d->sdo_busy) {
        self->counts.not_ours++;
        return; /* no request out: nothing to answer */
    }
    d->sdo_busy = 0u;
    if (d->restart) {
        sdo_next(self, k); /* the answer of the list before the boot-up: the list again */
        return;
    }
    if (f->dlc != 8u || co_get_u16(f->data + 1) != s->index || f->data[3] != s->sub) {
        self->counts.sdo_bad_answers++;
        why = co_master_fail_sdo_answer;
        value = cmd;
    } else if ((cmd >> 5) == CO_SDO_CS_ABORT) {
        self->counts.sdo_aborts++;
        why = co_master_fail_sdo_abort;
        value = co_get_u32(f->data + 4);
    } else if (s->op == OP_WRITE) {
        if (cmd != (uint8_t)(CO_SDO_SCS_DN_INIT << 5)) {
            self->counts.sdo_bad_answers++;
            why = co_master_fail_sdo_answer;
            value = cmd;
        }
    } else if ((cmd >> 5) != CO_SDO_SCS_UP_INIT || (cmd & 0x02u) == 0u) {
        /* not an upload answer, or a segmented one: this client reads 1..4 byte objects only */
        self->counts.sdo_bad_answers++;
        why = co_master_fail_sdo_answer;
        value = cmd;
        if ((cmd >> 5) == CO_SDO_SCS_UP_INIT) {
            co_frame_t a; /* end the server's segmented transfer */
            co_frame_sdo_abort(&a, CO_COB_RSDO + d->node, s->index, s->sub, CO_SDO_AB_COMMAND);
            send(self, &a);
        }
    } else {
        const unsigned n = (cmd & 0x01u) != 0u ? 4u - ((cmd >> 2) & 0x03u) : 4u;
        uint8_t b[4] = {0u, 0u, 0u, 0u};
        memcpy(b, f->data + 4, n);
        value = co_get_u32(b);
        why = read_check(self, s, value);
    }
    if (why != co_master_fail_none) {
        fail(self, why, k, s->index, s->sub, value);
        return;
    }
    d->step++;
    sdo_next(self, k);
}

/* ------------------------------------------------------------------ frames */
static int drive_of(const co_master_t *self, uint32_t node)
{
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        if (self->d[k].node == node) {
            return (int)k;
        }
    }
    return -1;
}

static void all_booted(co_master_t *self)
{
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        if (!self->d[k].booted) {
            return;
        }
    }
    enter(self, co_master_configuring);
    for (k = 0u; k < self->cfg.n_drives; k++) {
        sdo_next(self, k);
    }
}

static void heartbeat(co_master_t *self, unsigned k, const co_frame_t *f)
{
    co_master_drive_t *d = &self->d[k];
    const uint8_t st = f->data[0] & 0x7Fu;
    if (f->dlc != 1u) {
        self->counts.not_ours++;
        return;
    }
    if (st == (uint8_t)co_nmt_initialising) {
        self->counts.boot_ups++;
        d->hb_seen = 0u; /* a booting node has no heartbeat yet */
        d->nmt = st;
        if (self->phase == (uint8_t)co_master_booting) {
            d->booted = 1u;
            all_booted(self);
        } else if (self->phase == (uint8_t)co_master_configuring) {
            d->configured = 0u;
            if (d->sdo_busy) {
                d->restart = 1u; /* restart when the answer is in (or timed out) */
            } else {
                d->step = 0u;
                sdo_next(self, k);
            }
        } else if (self->phase >= (uint8_t)co_master_enabling) {
            latch(self, k, CO_MASTER_F_NMT);
        }
        return;
    }
    self->counts.heartbeats++;
    d->hb_seen = 1u;
    d->hb_last_us = self->now_us;
    d->nmt = st;
    if (st == (uint8_t)co_nmt_operational) {
        d->start_pending = 0u;
    } else if (self->phase == (uint8_t)co_master_running && !d->need_start &&
               (!d->start_pending ||
                self->now_us - d->start_us >= (uint64_t)self->cfg.drive_hb_timeout_ms * 1000u)) {
        latch(self, k, CO_MASTER_F_NMT); /* not a heartbeat sent before our NMT start arrived */
    }
}

static void emcy(co_master_t *self, unsigned k, const co_frame_t *f)
{
    const uint16_t code = f->dlc >= 2u ? co_get_u16(f->data) : 0u;
    if (f->dlc != 8u) {
        self->counts.not_ours++;
        return;
    }
    if (code == CO_EMCY_NO_ERROR) {
        self->counts.emcy_resets++;
        return;
    }
    self->counts.emcy++;
    self->d[k].last_emcy = code;
    latch(self, k, CO_MASTER_F_EMCY);
}

static void tpdo(co_master_t *self, unsigned k, int second, const co_frame_t *f)
{
    co_master_drive_t *d = &self->d[k];
    if (f->dlc != 8u) {
        self->counts.tpdo_bad_len++;
        return;
    }
    self->counts.tpdos++;
    if (second) {
        d->velocity = (int32_t)co_get_u32(f->data);
        d->additional = (int32_t)co_get_u32(f->data + 4);
        d->tpdo2 = 1u;
        return;
    }
    d->statusword = co_get_u16(f->data);
    d->torque_actual = (int16_t)co_get_u16(f->data + 2);
    d->position = (int32_t)co_get_u32(f->data + 4);
    d->tpdo1 = 1u;
    {   /* while enabling, a drive found in fault takes its one reset (controlword) instead */
        const co402_state_t s = co402_state_of(d->statusword);
        if ((s == co402_fault || s == co402_fault_reaction) &&
            self->phase == (uint8_t)co_master_running) {
            latch(self, k, CO_MASTER_F_FAULT);
        }
    }
}

void co_master_rx(co_master_t *self, const co_frame_t *f, uint64_t now_us)
{
    const uint32_t id = f->id & CO_COB_ID_MASK, fn = id & 0x780u, node = id & 0x7Fu;
    int k;
    co_master_tick(self, now_us);
    self->counts.frames++;
    k = node != 0u ? drive_of(self, node) : -1;
    if (k < 0 || self->phase == (uint8_t)co_master_idle) {
        self->counts.not_ours++;
        return;
    }
    switch (fn) {
    case CO_COB_HEARTBEAT:
        heartbeat(self, (unsigned)k, f);
        break;
    case CO_COB_EMCY:
        emcy(self, (unsigned)k, f);
        break;
    case CO_COB_TSDO:
        sdo_answer(self, (unsigned)k, f);
        break;
    case CO_COB_TPDO1:
        tpdo(self, (unsigned)k, 0, f);
        break;
    case CO_COB_TPDO1 + CO_COB_PDO_STEP:
        tpdo(self, (unsigned)k, 1, f);
        break;
    default:
        self->counts.not_ours++;
        break;
    }
}

/* ------------------------------------------------------------------ time */
void co_master_tick(co_master_t *self, uint64_t now_us)
{
    const co_master_phase_t p = (co_master_phase_t)self->phase;
    unsigned k;
    if (now_us > self->now_us) {
        self->now_us = now_us;
    }
    if (p == co_master_idle || p == co_master_failed) {
        return;
    }
    if (self->now_us >= self->hb_next_us) {
        co_frame_t f;
        co_frame_heartbeat(&f, self->cfg.master_node, (uint8_t)co_nmt_operational);
        send(self, &f);
        self->hb_next_us = self->now_us + (uint64_t)self->cfg.master_hb_ms * 1000u;
    }
    for (k = 0u; k < self->cfg.n_drives && self->phase != (uint8_t)co_master_failed; k++) {
        co_master_drive_t *d = &self->d[k];
        if (p == co_master_booting && !d->booted &&
            self->now_us - self->start_us >= self->cfg.boot_timeout_us) {
            fail(self, co_master_fail_boot_timeout, k, 0u, 0u, 0u);
        } else if (p == co_master_configuring && d->sdo_busy &&
                   self->now_us - d->sdo_sent_us >= self->cfg.sdo_timeout_us) {
            const step_t *s = &steps[d->step];
            co_frame_t a;
            self->counts.sdo_timeouts++;
            d->sdo_busy = 0u;
            co_frame_sdo_abort(&a, CO_COB_RSDO + d->node, s->index, s->sub, CO_SDO_AB_TIMEOUT);
            send(self, &a);
            fail(self, co_master_fail_sdo_timeout, k, s->index, s->sub, 0u);
        } else if (p == co_master_enabling &&
                   self->now_us - self->phase_us >= self->cfg.enable_timeout_us &&
                   co402_state_of(d->statusword) != co402_enabled) {
            fail(self, co_master_fail_enable_timeout, k, 0x6041u, 0u, d->statusword);
        }
        if (d->hb_seen && (p == co_master_enabling || p == co_master_running ||
                           p == co_master_configuring) &&
            self->now_us - d->hb_last_us >= (uint64_t)self->cfg.drive_hb_timeout_ms * 1000u) {
            self->counts.hb_timeouts++;
            d->hb_seen = 0u; /* one event per loss; monitoring restarts at its next heartbeat */
            latch(self, k, CO_MASTER_F_HEARTBEAT);
        }
    }
    if (self->phase == (uint8_t)co_master_booting) {
        boot_retry(self); /* after the timeout's check: none at the timeout itself */
    }
}

/* ------------------------------------------------------------------ the cycle */
/* The controlword drive d needs now, from its last statusword. */
static uint16_t controlword(co_master_t *self, co_master_drive_t *d)
{
    switch (co402_state_of(d->statusword)) {
    case co402_fault:
    case co402_fault_reaction:
        if (d->reset_req && (d->controlword & CW_FAULT_RESET) == 0u) {
            d->reset_req = 0u;
            self->counts.fault_resets++;
            return CW_FAULT_RESET;
        }
        return CW_SHUTDOWN; /* bit 7 low: the next reset is an edge again */
    case co402_disabled:
    case co402_not_ready:
        return CW_SHUTDOWN;
    case co402_enabled:
        d->reset_req = 0u; /* no fault to reset: a later one waits for a clear */
        return CW_ENABLE;
    default:
        return CW_ENABLE; /* ready, switched on; quick stop settles by itself */
    }
}

static int all_enabled(const co_master_t *self)
{
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        if (co402_state_of(self->d[k].statusword) != co402_enabled || !self->d[k].tpdo1) {
            return 0;
        }
    }
    return 1;
}

void co_master_set_torque(co_master_t *self, unsigned k, int16_t permille)
{
    if (k < self->cfg.n_drives) {
        self->d[k].target = permille;
    }
}

int co_master_sync(co_master_t *self, uint64_t now_us)
{
    co_frame_t f;
    unsigned k;
    co_master_tick(self, now_us);
    if (self->phase == (uint8_t)co_master_enabling && all_enabled(self)) {
        enter(self, co_master_running);
        self->running_us = self->now_us;
        for (k = 0u; k < self->cfg.n_drives; k++) {
            self->d[k].reset_req = 0u; /* from now on only a clear resets a fault */
        }
    }
    if (self->phase != (uint8_t)co_master_enabling && self->phase != (uint8_t)co_master_running) {
        return 0;
    }
    for (k = 0u; k < self->cfg.n_drives; k++) {
        co_master_drive_t *d = &self->d[k];
        if (d->need_start) {
            d->need_start = 0u;
            d->start_pending = 1u;
            d->start_us = self->now_us;
            send_nmt(self, (uint8_t)co_nmt_cs_start, d->node);
        }
        d->controlword = controlword(self, d);
        memset(&f, 0, sizeof f);
        f.id = CO_COB_RPDO1 + d->node;
        f.dlc = 4u;
        co_put_u16(f.data, d->controlword);
        co_put_u16(f.data + 2, (uint16_t)(self->phase == (uint8_t)co_master_running ? d->target : 0));
        self->counts.rpdos++;
        send(self, &f);
        d->tpdo1 = 0u;
        d->tpdo2 = 0u;
    }
    memset(&f, 0, sizeof f);
    f.id = CO_COB_SYNC;
    if (self->cfg.sync_overflow >= 2u) {
        self->sync_counter = (uint8_t)(self->sync_counter >= self->cfg.sync_overflow
                                           ? 1u : self->sync_counter + 1u);
        f.dlc = 1u;
        f.data[0] = self->sync_counter;
    }
    self->counts.syncs++;
    self->sync_us = self->now_us;
    send(self, &f);
    return 1;
}

int co_master_enable_sync_due(const co_master_t *self, uint64_t now_us)
{
    const uint64_t dt = now_us > self->sync_us ? now_us - self->sync_us : 0u;
    if (self->phase != (uint8_t)co_master_enabling || dt < self->cfg.period_us) {
        return 0;
    }
    return co_master_cycle_complete(self) || dt >= CO_MASTER_ENABLE_WAIT_US;
}

int co_master_cycle_complete(const co_master_t *self)
{
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        if (!self->d[k].tpdo1 || !self->d[k].tpdo2) {
            return 0;
        }
    }
    return 1;
}

void co_master_clear_faults(co_master_t *self)
{
    unsigned k;
    self->counts.clears++;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        co_master_drive_t *d = &self->d[k];
        if ((d->faults & (CO_MASTER_F_NMT | CO_MASTER_F_HEARTBEAT)) != 0u ||
            d->nmt != (uint8_t)co_nmt_operational) {
            d->need_start = 1u;
        }
        d->faults = 0u;
        d->reset_req = 1u;
    }
}

co_master_phase_t co_master_phase(const co_master_t *self)
{
    return (co_master_phase_t)self->phase;
}

const co_master_drive_t *co_master_drive(const co_master_t *self, unsigned k)
{
    return k < self->cfg.n_drives ? &self->d[k] : NULL;
}

const co_master_failure_t *co_master_failure(const co_master_t *self)
{
    return &self->fail;
}

const co_master_counts_t *co_master_counts(const co_master_t *self)
{
    return &self->counts;
}

uint8_t co_master_faults(const co_master_t *self)
{
    uint8_t b = 0u;
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        b |= self->d[k].faults;
    }
    return b;
}

uint64_t co_master_startup_us(const co_master_t *self)
{
    return self->phase == (uint8_t)co_master_running ? self->running_us - self->start_us : 0u;
}

/* Thousandths of the rated torque for u N m, rounded to nearest, limited to +-max. */
static int16_t permille(const co_master_cfg_t *c, float u, uint32_t *saturated)
{
    const double p = (double)u * 1e6 / (double)c->rated_torque_mnm;
    const double lim = (double)c->max_torque_permille;
    if (!(p <= lim && p >= -lim)) { /* NaN too: limited */
        (*saturated)++;
        return (int16_t)(p > 0.0 ? (int)c->max_torque_permille : -(int)c->max_torque_permille);
    }
    return (int16_t)(p < 0.0 ? p - 0.5 : p + 0.5);
}

void co_master_set_command(co_master_t *self, const wire_cmd_t *cmd, uint32_t *saturated,
                           uint32_t *not_torque)
{
    unsigned k;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        int16_t p = 0;
        if (cmd->mode[k] == (uint8_t)wire_mode_torque) {
            p = permille(&self->cfg, cmd->u[k], saturated);
        } else if (cmd->mode[k] != (uint8_t)wire_mode_off) {
            (*not_torque)++;
        }
        self->d[k].target = p;
    }
    if ((cmd->flags & WIRE_CMD_FLAG_CLEAR_FAULT) != 0u) {
        co_master_clear_faults(self);
    }
}

void co_master_get_state(const co_master_t *self, wire_state_t *st)
{
    unsigned k;
    memset(st, 0, sizeof *st);
    st->n_joints = self->cfg.n_drives;
    for (k = 0u; k < self->cfg.n_drives; k++) {
        st->enc_incr_counts[k] = self->d[k].position;
        st->enc_gray[k] = co_count_to_gray16((uint32_t)self->d[k].additional);
    }
    if (co_master_faults(self) != 0u) {
        st->status |= WIRE_STATE_FAULT;
    }
}

const char *co_master_fail_name(co_master_fail_t what)
{
    return (unsigned)what < CO_MASTER_N_FAILS ? fail_names[what] : "unknown failure";
}
