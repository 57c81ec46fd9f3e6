/* msgs/canopen/co_drive.c - one CiA 402 drive in CST; see co_drive.h. */
#include "msgs/canopen/co_drive.h"

#include <stddef.h>
#include <string.h>

#include "msgs/canopen/co_drive_od.h"

/* co_drive_t.comm_errors: the communication errors active now */
#define CE_HEARTBEAT 0x01u
#define CE_RPDO_TIMEOUT 0x02u
#define CE_PDO_LENGTH 0x04u
#define CE_SYNC_LENGTH 0x08u

#define IDX_RPDO_COM 0x1400u
#define IDX_RPDO_MAP 0x1600u
#define IDX_TPDO_COM 0x1800u
#define IDX_TPDO_MAP 0x1A00u

/* ------------------------------------------------------------------ small helpers */
static void send(co_drive_t *self, const co_frame_t *f)
{
    if (self->io.send(self->io.ctx, f) != 0) {
        self->counts.send_errors++;
    }
}

static int faulted(const co_drive_t *self)
{
    return self->state == co402_fault || self->state == co402_fault_reaction;
}

static int talks(const co_drive_t *self) /* SDO, SYNC, EMCY: pre-operational and operational */
{
    return self->nmt == co_nmt_preop || self->nmt == co_nmt_operational;
}

static void update_error_register(co_drive_t *self)
{
    uint8_t reg = 0u;
    if (self->comm_errors != 0u) {
        reg |= CO_ERR_REG_COMM;
    }
    if (reg != 0u || faulted(self) || self->v.error_code != 0u) {
        reg |= CO_ERR_REG_GENERIC;
    }
    self->v.error_register = reg;
}

static void update_statusword(co_drive_t *self)
{
    uint16_t sw = co402_statusword((co402_state_t)self->state);
    if (self->comm_errors != 0u && !faulted(self)) {
        sw |= CO402_SW_WARNING;
    }
    if (self->limit_active && self->state == co402_enabled) {
        sw |= CO402_SW_LIMIT;
    }
    if (self->out.torque_on && self->state == co402_enabled) {
        sw |= CO402_SW_CST_FOLLOW;
    }
    self->v.statusword = sw;
}

static void emcy(co_drive_t *self, uint16_t code, uint32_t info)
{
    co_frame_t f;
    update_error_register(self);
    if (!talks(self) || (self->v.cob_emcy & CO_COB_INVALID) != 0u) {
        return;
    }
    co_frame_emcy(&f, self->v.cob_emcy, code, self->v.error_register, info);
    send(self, &f);
    self->counts.emcy_sent++;
}

/* The EMCY "no error" once nothing is left: no communication error and not in fault. */
static void maybe_no_error(co_drive_t *self)
{
    if (self->comm_errors == 0u && !faulted(self)) {
        emcy(self, CO_EMCY_NO_ERROR, 0u);
    }
}

/* ------------------------------------------------------------------ the state machine */
static void enter(co_drive_t *self, co402_state_t next, uint8_t transition)
{
    if (transition != 0u && transition < CO402_N_TRANSITIONS) {
        self->counts.transitions[transition]++;
    }
    if (next != (co402_state_t)self->state &&
        (next == co402_quick_stop || next == co402_fault_reaction)) {
        self->settle_from_us = self->now_us;
        self->settle_armed = 0u; /* it lasts until the end of the next cycle's SYNC */
    }
    self->state = (uint8_t)next;
    update_error_register(self);
    update_statusword(self);
}

static void command(co_drive_t *self, co402_cmd_t c)
{
    uint8_t t = 0u;
    const co402_state_t was = (co402_state_t)self->state;
    const co402_state_t next = co402_next(was, c, self->v.quick_stop_option, &t);
    if (t == 4u && was == co402_ready) {
        self->counts.transitions[3]++; /* switch on + enable operation: 3 on the way */
    }
    enter(self, next, t);
    if (t == 15u) {
        self->v.error_code = 0u;
        self->fault_reset_pending = 1u;
        self->counts.fault_resets++;
        update_error_register(self);
        maybe_no_error(self);
    }
}

static void settle(co_drive_t *self)
{
    uint8_t t = 0u;
    const co402_state_t next = co402_settle((co402_state_t)self->state,
                                            self->v.quick_stop_option, &t);
    if (t != 0u) {
        enter(self, next, t);
    }
}

/* A drive fault with error code `code`: fault reaction active (13), 0x603F, the EMCY. */
static void drive_fault(co_drive_t *self, uint16_t code, uint32_t info)
{
    uint8_t t = 0u;
    const co402_state_t next = co402_on_fault((co402_state_t)self->state, &t);
    if (t != 0u) {
        self->counts.faults++;
    }
    self->v.error_code = code;
    enter(self, next, t);
    emcy(self, code, info);
}

/* ------------------------------------------------------------------ PDO helpers */
static void rpdo_forget(co_drive_t *self, unsigned k)
{
    self->rpdo[k].pending = 0u;
    self->rpdo[k].fresh = 0u;
    self->rpdo[k].seen = 0u;
    self->rpdo[k].age_us = 0u;
}

static void pdo_runtime_reset(co_drive_t *self)
{
    unsigned k;
    for (k = 0u; k < CO_DRIVE_N_RPDO; k++) {
        rpdo_forget(self, k);
        self->rpdo[k].timed_out = 0u;
    }
    for (k = 0u; k < CO_DRIVE_N_TPDO; k++) {
        self->tpdo[k].count = 0u;
        self->tpdo[k].due = 0u;
        self->tpdo[k].next_us = 0u;
    }
}

/* Bytes of a mapping (its first n entries; each entry's low byte is its bits). */
static uint32_t map_bytes(const co_drive_pdo_map_t *m)
{
    uint32_t bits = 0u;
    unsigned i;
    for (i = 0u; i < m->n && i < CO_DRIVE_MAP_MAX; i++) {
        bits += m->entry[i] & 0xFFu;
    }
    return bits / 8u;
}

/* The entry a mapping word names, when it may be mapped in that direction (rx: an RPDO) with its
 * full size; else NULL. */
static const co_od_entry_t *mapped_entry(const co_drive_t *self, uint32_t m, int rx)
{
    uint32_t abort = 0u;
    const co_od_entry_t *e = co_od_find(&self->od, (uint16_t)(m >> 16),
                                        (uint8_t)((m >> 8) & 0xFFu), &abort);
    if (e == NULL || (e->flags & CO_OD_PDO) == 0u ||
        (e->flags & (rx ? CO_OD_WRITE : CO_OD_READ)) == 0u ||
        co_type_size(e->type) * 8u != (m & 0xFFu)) {
        return NULL;
    }
    return e;
}

static void rpdo_apply(co_drive_t *self, unsigned k)
{
    const co_drive_pdo_map_t *m = &self->v.rpdo_map[k];
    uint32_t off = 0u;
    unsigned i;
    for (i = 0u; i < m->n; i++) {
        const co_od_entry_t *e = mapped_entry(self, m->entry[i], 1);
        const uint32_t n = (m->entry[i] & 0xFFu) / 8u;
        if (e == NULL || off + n > 8u || co_od_write(&self->od, e, self->rpdo[k].data + off, n) != 0u) {
            self->counts.rpdo_values_refused++;
        }
        off += n;
    }
    self->rpdo[k].pending = 0u;
}

static void tpdo_send(co_drive_t *self, unsigned k)
{
    const co_drive_pdo_map_t *m = &self->v.tpdo_map[k];
    co_frame_t f;
    uint32_t off = 0u;
    unsigned i;
    memset(&f, 0, sizeof f);
    for (i = 0u; i < m->n; i++) {
        const co_od_entry_t *e = mapped_entry(self, m->entry[i], 0);
        uint32_t n = 0u;
        if (e == NULL || co_od_read(&self->od, e, f.data + off, 8u - off, &n) != 0u) {
            n = (m->entry[i] & 0xFFu) / 8u; /* cannot happen once mapped: zeros */
        }
        off += n;
    }
    f.id = self->v.tpdo_com[k].cob & CO_COB_ID_MASK;
    f.dlc = (uint8_t)(off <= 8u ? off : 8u);
    send(self, &f);
    self->counts.tpdos_sent++;
}

/* ------------------------------------------------------------------ communication errors */
static void comm_error_clear(co_drive_t *self, uint8_t bit)
{
    if ((self->comm_errors & bit) == 0u) {
        return;
    }
    self->comm_errors = (uint8_t)(self->comm_errors & ~bit);
    update_error_register(self);
    update_statusword(self);
    maybe_no_error(self);
}

/* An error of an event (a wrong length): its EMCY once while it lasts. */
static void comm_error_event(co_drive_t *self, uint8_t bit, uint16_t code, uint32_t info)
{
    if ((self->comm_errors & bit) != 0u) {
        return;
    }
    self->comm_errors |= bit;
    update_statusword(self);
    emcy(self, code, info);
}

static void set_nmt(co_drive_t *self, co_nmt_state_t s)
{
    if (self->nmt == co_nmt_operational && s != co_nmt_operational) {
        unsigned k;
        for (k = 0u; k < CO_DRIVE_N_RPDO; k++) {
            rpdo_forget(self, k); /* deadline monitoring restarts at the next first RPDO */
        }
        for (k = 0u; k < CO_DRIVE_N_TPDO; k++) {
            self->tpdo[k].due = 0u;
        }
    }
    if (s == co_nmt_stopped) {
        co_sdo_server_abandon(&self->sdo);
    }
    self->nmt = (uint8_t)s;
}

/* A lost communication (heartbeat, RPDO deadline): the error, the 0x6007 reaction, the EMCY
 * (sent before a 0x1029 stop silences it), then the 0x1029 reaction. */
static void comm_loss(co_drive_t *self, uint8_t bit, uint16_t code, uint32_t info)
{
    self->comm_errors |= bit;
    self->counts.comm_reactions++;
    self->reaction_pending = 1u;
    switch (self->v.abort_option) {
    case 1: {
        uint8_t t = 0u;
        const co402_state_t next = co402_on_fault((co402_state_t)self->state, &t);
        if (t != 0u) {
            self->counts.faults++;
        }
        self->v.error_code = code;
        enter(self, next, t);
        break;
    }
    case 2:
        command(self, co402_cmd_disable_voltage);
        break;
    case 3:
        command(self, co402_cmd_quick_stop);
        break;
    default:
        break;
    }
    update_statusword(self);
    emcy(self, code, info);
    if (self->v.error_behaviour == 0u && self->nmt == co_nmt_operational) {
        set_nmt(self, co_nmt_preop);
    } else if (self->v.error_behaviour == 2u) {
        set_nmt(self, co_nmt_stopped);
    }
}

/* ------------------------------------------------------------------ init, boot, resets */
static void reset_comm(co_drive_t *self)
{
    unsigned k;
    co_od_reset(&self->od, 0x1000u, 0x1FFFu, self->node_id);
    co_sdo_server_abandon(&self->sdo);
    pdo_runtime_reset(self);
    for (k = 0u; k < CO_DRIVE_N_HB_CONSUMERS; k++) {
        self->hbc[k].seen = 0u;
        self->hbc[k].lost = 0u;
    }
    self->comm_errors = 0u;
    self->sync_last = 0u;
    update_error_register(self);
    update_statusword(self);
}

static void boot_up(co_drive_t *self)
{
    co_frame_t f;
    self->nmt = co_nmt_initialising;
    co_frame_heartbeat(&f, self->node_id, co_nmt_initialising);
    send(self, &f);
    self->counts.boot_ups++;
    self->nmt = co_nmt_preop;
    self->hb_next_us = self->now_us + (uint64_t)self->v.hb_producer_ms * 1000u;
}

static void reset_node(co_drive_t *self)
{
    co_od_reset(&self->od, 0x2000u, 0xFFFFu, self->node_id);
    self->state = co402_not_ready;
    self->counts.transitions[0]++;
    self->plant_fault = 0u;
    self->fault_reset_pending = 0u;
    self->limit_active = 0u;
    memset(&self->out, 0, sizeof self->out);
    reset_comm(self);
    settle(self); /* transition 1: not ready -> switch on disabled */
}

int co_drive_init(co_drive_t *self, uint8_t node_id, const co_drive_io_t *io)
{
    uint16_t n = 0u;
    const co_od_entry_t *t = co_drive_od_table(&n);
    memset(self, 0, sizeof *self);
    if (node_id < CO_NODE_ID_MIN || node_id > CO_NODE_ID_MAX ||
        co_od_check(t, n, sizeof self->v) != 0u) {
        return -1;
    }
    self->node_id = node_id;
    self->io = *io;
    self->od.entries = t;
    self->od.n = n;
    self->od.node_id = node_id;
    self->od.vars = (uint8_t *)&self->v;
    self->od.app = self;
    co_sdo_server_init(&self->sdo, 0u);
    self->nmt = co_nmt_initialising;
    self->state = co402_not_ready;
    return 0;
}

void co_drive_boot(co_drive_t *self, uint64_t now_us)
{
    self->now_us = now_us;
    reset_node(self);
    boot_up(self);
}

/* ------------------------------------------------------------------ receiving */
static void rx_nmt(co_drive_t *self, const co_frame_t *f)
{
    if (f->dlc != 2u) {
        self->counts.nmt_bad++;
        return;
    }
    if (f->data[1] != 0u && f->data[1] != self->node_id) {
        self->counts.nmt_other_node++;
        return;
    }
    switch (f->data[0]) {
    case co_nmt_cs_start:
        set_nmt(self, co_nmt_operational);
        break;
    case co_nmt_cs_stop:
        set_nmt(self, co_nmt_stopped);
        break;
    case co_nmt_cs_preop:
        set_nmt(self, co_nmt_preop);
        break;
    case co_nmt_cs_reset_node:
        reset_node(self);
        boot_up(self);
        break;
    case co_nmt_cs_reset_comm:
        reset_comm(self);
        boot_up(self);
        break;
    default:
        self->counts.nmt_bad++;
        return;
    }
    self->counts.nmt_commands++;
}

static void rx_sdo(co_drive_t *self, const co_frame_t *f)
{
    co_frame_t r;
    memset(&r, 0, sizeof r);
    if (co_sdo_server_request(&self->sdo, &self->od, f->data, f->dlc, self->now_us, r.data)) {
        r.id = CO_COB_TSDO + self->node_id;
        r.dlc = 8u;
        send(self, &r);
    }
}

/* The heartbeat error ends once no watched node is lost. */
static void heartbeat_back(co_drive_t *self)
{
    unsigned k;
    for (k = 0u; k < CO_DRIVE_N_HB_CONSUMERS; k++) {
        if (self->hbc[k].lost) {
            return;
        }
    }
    comm_error_clear(self, CE_HEARTBEAT);
}

static int rx_heartbeat(co_drive_t *self, const co_frame_t *f)
{
    const uint32_t node = f->id - CO_COB_HEARTBEAT;
    unsigned k;
    int watched = 0;
    for (k = 0u; k < CO_DRIVE_N_HB_CONSUMERS; k++) {
        const uint32_t c = self->v.hb_consumer[k];
        if (((c >> 16) & 0xFFu) != node || (c & 0xFFFFu) == 0u) {
            continue;
        }
        watched = 1;
        self->hbc[k].last_us = self->now_us;
        self->hbc[k].seen = 1u;
        self->hbc[k].lost = 0u;
    }
    if (!watched) {
        return 0;
    }
    self->counts.hb_received++;
    heartbeat_back(self);
    return 1;
}

/* The RPDO whose valid COB-ID is id, or N (none). */
static unsigned rpdo_of(const co_drive_t *self, uint32_t id)
{
    unsigned k;
    for (k = 0u; k < CO_DRIVE_N_RPDO; k++) {
        const uint32_t cob = self->v.rpdo_com[k].cob;
        if ((cob & CO_COB_INVALID) == 0u && (cob & CO_COB_ID_MASK) == id) {
            return k;
        }
    }
    return CO_DRIVE_N_RPDO;
}

static void rx_rpdo(co_drive_t *self, unsigned k, const co_frame_t *f)
{
    const uint32_t want = map_bytes(&self->v.rpdo_map[k]);
    unsigned j;
    if (self->nmt != co_nmt_operational) {
        self->counts.rpdo_not_operational++;
        return;
    }
    if (f->dlc != want) {
        self->counts.rpdo_bad_len++;
        comm_error_event(self, CE_PDO_LENGTH,
                         f->dlc < want ? CO_EMCY_PDO_LENGTH : CO_EMCY_PDO_LENGTH_EXC,
                         (f->id << 8) | f->dlc);
        return;
    }
    self->counts.rpdos++;
    memcpy(self->rpdo[k].data, f->data, 8u);
    self->rpdo[k].pending = 1u;
    self->rpdo[k].fresh = 1u;
    self->rpdo[k].seen = 1u;
    self->rpdo[k].age_us = 0u;
    if (self->v.rpdo_com[k].type >= 254u) {
        rpdo_apply(self, k); /* asynchronous: written at once */
    }
    comm_error_clear(self, CE_PDO_LENGTH);
    if (self->rpdo[k].timed_out) {
        self->rpdo[k].timed_out = 0u;
        for (j = 0u; j < CO_DRIVE_N_RPDO; j++) {
            if (self->rpdo[j].timed_out) {
                return;
            }
        }
        comm_error_clear(self, CE_RPDO_TIMEOUT);
    }
}

/* The drive's cycle clock step: the interpolation period 0x60C2, value x 10^index s, that is
 * value x 10^(index + 6) us (index -6..0). */
static uint64_t cycle_us(const co_drive_t *self)
{
    static const uint32_t pow10[7] = {1u, 10u, 100u, 1000u, 10000u, 100000u, 1000000u};
    const int e = self->v.ip_index + 6;
    return (uint64_t)self->v.ip_value * pow10[e < 0 ? 0 : (e > 6 ? 6 : e)];
}

static void deadlines(co_drive_t *self)
{
    const uint64_t step = cycle_us(self);
    unsigned k;
    for (k = 0u; k < CO_DRIVE_N_RPDO; k++) {
        const uint64_t limit = (uint64_t)self->v.rpdo_com[k].event_ms * 1000u;
        if ((self->v.rpdo_com[k].cob & CO_COB_INVALID) != 0u || limit == 0u ||
            !self->rpdo[k].seen) {
            continue;
        }
        if (self->rpdo[k].fresh) {
            self->rpdo[k].fresh = 0u;
            self->rpdo[k].age_us = 0u;
            continue;
        }
        self->rpdo[k].age_us += step;
        if (self->rpdo[k].age_us >= limit && !self->rpdo[k].timed_out) {
            self->rpdo[k].timed_out = 1u;
            self->counts.rpdo_timeouts++;
            comm_loss(self, CE_RPDO_TIMEOUT, CO_EMCY_RPDO_TIMEOUT, self->v.rpdo_com[k].cob);
        }
    }
}

/* The cycle's output from the state after this SYNC's RPDOs and deadlines. */
static void fix_output(co_drive_t *self)
{
    const int on = self->nmt == co_nmt_operational && self->state == co402_enabled &&
                   self->v.mode_display == CO_DRIVE_MODE_CST &&
                   (self->v.controlword & CO402_CW_HALT) == 0u;
    const int32_t lim = (int32_t)self->v.max_torque;
    int32_t t = self->v.target_torque;
    self->limit_active = 0u;
    if (t > lim || t < -lim) {
        t = t > lim ? lim : -lim;
        self->limit_active = (uint8_t)on;
    }
    self->out.torque_on = (uint8_t)on;
    self->out.torque_permille = (int16_t)(on ? t : 0);
    self->out.rated_torque_mnm = self->v.rated_torque_mnm;
    self->v.torque_actual = self->out.torque_permille;
    if (self->reaction_pending) {
        self->reaction_pending = 0u;
        self->counts.reaction_cycle = self->counts.syncs + self->counts.syncs_stopped;
    }
    update_statusword(self);
}

static co_drive_rx_t rx_sync(co_drive_t *self, const co_frame_t *f)
{
    const uint8_t want = self->v.sync_overflow != 0u ? 1u : 0u;
    unsigned k;
    if (f->dlc != want) {
        self->counts.sync_bad_len++;
        comm_error_event(self, CE_SYNC_LENGTH, CO_EMCY_SYNC_LENGTH, f->dlc);
        return co_drive_rx_sync_refused;
    }
    if (want) {
        const uint8_t c = f->data[0], o = self->v.sync_overflow;
        if (c == 0u || c > o) {
            self->counts.sync_bad_counter++;
            return co_drive_rx_sync_refused;
        }
        if (self->sync_last != 0u && c == self->sync_last) {
            self->counts.sync_repeated++;
            return co_drive_rx_sync_refused;
        }
        if (self->sync_last != 0u && c != (self->sync_last == o ? 1u : self->sync_last + 1u)) {
            self->counts.sync_counter_jumps++;
        }
        self->sync_last = c;
    }
    comm_error_clear(self, CE_SYNC_LENGTH);
    if (self->nmt == co_nmt_stopped) {
        self->counts.syncs_stopped++;
        fix_output(self);
        return co_drive_rx_sync;
    }
    self->counts.syncs++;
    self->last_sync_us = self->now_us;
    if (self->settle_armed) {
        settle(self); /* the quick stop or fault reaction of an earlier cycle has ended */
    }
    for (k = 0u; k < CO_DRIVE_N_RPDO; k++) {
        if (self->rpdo[k].pending && self->v.rpdo_com[k].type <= 240u) {
            rpdo_apply(self, k);
        }
    }
    deadlines(self);
    fix_output(self);
    self->settle_armed = 1u;
    for (k = 0u; k < CO_DRIVE_N_TPDO; k++) {
        const uint8_t type = self->v.tpdo_com[k].type;
        if (self->nmt != co_nmt_operational || (self->v.tpdo_com[k].cob & CO_COB_INVALID) != 0u ||
            type == 0u || type > 240u) {
            continue;
        }
        if (++self->tpdo[k].count >= type) {
            self->tpdo[k].count = 0u;
            self->tpdo[k].due = 1u;
        }
    }
    return co_drive_rx_sync;
}

co_drive_rx_t co_drive_rx(co_drive_t *self, const co_frame_t *f, uint64_t now_us)
{
    unsigned k;
    self->counts.frames++;
    co_drive_tick(self, now_us);
    if (f->id == CO_COB_NMT) {
        rx_nmt(self, f);
        return co_drive_rx_other;
    }
    if (f->id > CO_COB_HEARTBEAT && f->id <= CO_COB_HEARTBEAT + CO_NODE_ID_MAX &&
        rx_heartbeat(self, f)) {
        return co_drive_rx_other;
    }
    if (f->id == (self->v.cob_sync & CO_COB_ID_MASK) && (talks(self) || self->nmt == co_nmt_stopped)) {
        return rx_sync(self, f);
    }
    if (!talks(self)) {
        self->counts.not_ours++;
        return co_drive_rx_other;
    }
    if (f->id == CO_COB_RSDO + self->node_id) {
        rx_sdo(self, f);
        return co_drive_rx_other;
    }
    k = rpdo_of(self, f->id);
    if (k < CO_DRIVE_N_RPDO) {
        rx_rpdo(self, k, f);
        return co_drive_rx_other;
    }
    self->counts.not_ours++;
    return co_drive_rx_other;
}

/* ------------------------------------------------------------------ time */
void co_drive_tick(co_drive_t *self, uint64_t now_us)
{
    unsigned k;
    uint8_t resp[8];
    if (now_us > self->now_us) {
        self->now_us = now_us;
    }
    now_us = self->now_us;
    if (self->v.hb_producer_ms != 0u && now_us >= self->hb_next_us &&
        self->nmt != co_nmt_initialising) {
        const uint64_t period = (uint64_t)self->v.hb_producer_ms * 1000u;
        co_frame_t f;
        co_frame_heartbeat(&f, self->node_id, self->nmt);
        send(self, &f);
        self->counts.heartbeats_sent++;
        self->hb_next_us += period;
        if (self->hb_next_us <= now_us) {
            self->hb_next_us = now_us + period; /* far behind: no burst */
        }
    }
    for (k = 0u; k < CO_DRIVE_N_HB_CONSUMERS; k++) {
        const uint32_t c = self->v.hb_consumer[k];
        const uint64_t limit = (uint64_t)(c & 0xFFFFu) * 1000u;
        if (limit == 0u || ((c >> 16) & 0xFFu) == 0u || !self->hbc[k].seen || self->hbc[k].lost ||
            now_us - self->hbc[k].last_us < limit) {
            continue;
        }
        self->hbc[k].lost = 1u;
        self->counts.hb_timeouts++;
        comm_loss(self, CE_HEARTBEAT, CO_EMCY_HEARTBEAT, (c >> 16) & 0xFFu);
    }
    if (talks(self) && co_sdo_server_tick(&self->sdo, now_us, resp)) {
        co_frame_t f;
        f.id = CO_COB_TSDO + self->node_id;
        f.dlc = 8u;
        memcpy(f.data, resp, 8u);
        send(self, &f);
    }
    if ((self->state == co402_quick_stop || self->state == co402_fault_reaction) &&
        now_us - self->settle_from_us >= CO_DRIVE_SETTLE_US) {
        settle(self);
    }
    for (k = 0u; k < CO_DRIVE_N_TPDO; k++) {
        const co_drive_pdo_com_t *c = &self->v.tpdo_com[k];
        if (self->nmt != co_nmt_operational || (c->cob & CO_COB_INVALID) != 0u || c->type < 254u ||
            c->event_ms == 0u || now_us < self->tpdo[k].next_us) {
            continue;
        }
        self->tpdo[k].next_us = now_us + (uint64_t)c->event_ms * 1000u;
        tpdo_send(self, k);
    }
}

void co_drive_set_actual(co_drive_t *self, int32_t position, int32_t velocity, int plant_fault)
{
    self->v.position = position;
    self->v.velocity = velocity;
    if (plant_fault && !self->plant_fault) {
        drive_fault(self, CO_EMCY_HARDWARE, 0u);
    }
    self->plant_fault = (uint8_t)(plant_fault != 0);
}

void co_drive_set_additional(co_drive_t *self, int32_t position)
{
    self->v.additional_position = position;
}

void co_drive_send_tpdos(co_drive_t *self, uint64_t now_us)
{
    unsigned k;
    co_drive_tick(self, now_us);
    for (k = 0u; k < CO_DRIVE_N_TPDO; k++) {
        if (self->tpdo[k].due) {
            self->tpdo[k].due = 0u;
            if (self->nmt == co_nmt_operational) {
                tpdo_send(self, k);
            }
        }
    }
}

void co_drive_output(co_drive_t *self, co_drive_output_t *out)
{
    *out = self->out;
    out->fault_reset = self->fault_reset_pending;
    self->fault_reset_pending = 0u;
}

co_nmt_state_t co_drive_nmt(const co_drive_t *self)
{
    return (co_nmt_state_t)self->nmt;
}

co402_state_t co_drive_state(const co_drive_t *self)
{
    return (co402_state_t)self->state;
}

const co_drive_vars_t *co_drive_vars(const co_drive_t *self)
{
    return &self->v;
}

const co_drive_counts_t *co_drive_counts(const co_drive_t *self)
{
    return &self->counts;
}

const co_sdo_server_counts_t *co_drive_sdo_counts(const co_drive_t *self)
{
    return co_sdo_server_counts(&self->sdo);
}

/* ------------------------------------------------------------------ write hooks */
/* A COB-ID a PDO may take: 11 bits, none of CiA 301's restricted ids. */
static int cob_usable(uint32_t id)
{
    return !(id <= 0x07Fu || (id >= 0x101u && id <= 0x180u) || (id >= 0x581u && id <= 0x5FFu) ||
             (id >= 0x601u && id <= 0x67Fu) || (id >= 0x6E0u && id <= 0x6FFu) || id >= 0x701u);
}

uint32_t co_drive_hook_cob_sync(void *app, const co_od_entry_t *e, const uint8_t *d, uint32_t n)
{
    const uint32_t v = co_get_u32(d);
    co_drive_t *self = app;
    (void)e;
    (void)n;
    /* this drive consumes SYNC, never produces it (bit 30), standard ids only (bit 29) */
    if ((v & (CO_COB_NO_RTR | CO_COB_EXT)) != 0u || (v & CO_COB_ID_MASK) == 0u ||
        (v & 0x1FFFF800u) != 0u) {
        return CO_SDO_AB_VALUE;
    }
    self->sync_last = 0u;
    return 0u;
}

uint32_t co_drive_hook_cob_emcy(void *app, const co_od_entry_t *e, const uint8_t *d, uint32_t n)
{
    const uint32_t v = co_get_u32(d);
    (void)app;
    (void)e;
    (void)n;
    return ((v & (CO_COB_NO_RTR | CO_COB_EXT | 0x1FFFF800u)) != 0u || (v & CO_COB_ID_MASK) == 0u)
               ? CO_SDO_AB_VALUE : 0u;
}

uint32_t co_drive_hook_hb_consumer(void *app, const co_od_entry_t *e, const uint8_t *d,
                                   uint32_t n)
{
    co_drive_t *self = app;
    const unsigned k = (unsigned)e->sub - 1u;
    (void)d;
    (void)n;
    if (k >= CO_DRIVE_N_HB_CONSUMERS) {
        return CO_SDO_AB_NO_SUB;
    }
    self->hbc[k].seen = 0u; /* monitoring restarts at the node's next heartbeat */
    self->hbc[k].lost = 0u;
    heartbeat_back(self);
    return 0u;
}

uint32_t co_drive_hook_hb_producer(void *app, const co_od_entry_t *e, const uint8_t *d,
                                   uint32_t n)
{
    co_drive_t *self = app;
    (void)e;
    (void)n;
    self->hb_next_us = self->now_us + (uint64_t)co_get_u16(d) * 1000u;
    return 0u;
}

uint32_t co_drive_hook_sync_overflow(void *app, const co_od_entry_t *e, const uint8_t *d,
                                     uint32_t n)
{
    co_drive_t *self = app;
    (void)e;
    (void)n;
    if (d[0] == 1u) { /* 0: no counter; 2..240: the counter's largest value */
        return CO_SDO_AB_VALUE;
    }
    self->sync_last = 0u;
    return 0u;
}

/* Which PDO an entry of 0x1400.. / 0x1600.. / 0x1800.. / 0x1A00.. belongs to: *rx, *k; the
 * caller's entry is always one of the table's PDO entries. */
static void pdo_of(const co_od_entry_t *e, int *rx, unsigned *k)
{
    *rx = e->index < IDX_TPDO_COM;
    *k = (unsigned)(e->index & 0x00FFu);
}

uint32_t co_drive_hook_pdo_com(void *app, const co_od_entry_t *e, const uint8_t *d, uint32_t n)
{
    co_drive_t *self = app;
    int rx;
    unsigned k;
    co_drive_pdo_com_t *c;
    (void)n;
    pdo_of(e, &rx, &k);
    c = rx ? &self->v.rpdo_com[k] : &self->v.tpdo_com[k];
    if (self->nmt != co_nmt_preop) {
        return CO_SDO_AB_STATE;
    }
    if (e->sub == 1u) {
        const uint32_t v = co_get_u32(d), id = v & CO_COB_ID_MASK;
        if ((v & (CO_COB_EXT | 0x1FFFF800u)) != 0u || (!rx && (v & CO_COB_NO_RTR) == 0u) ||
            !cob_usable(id)) {
            return CO_SDO_AB_VALUE; /* 29-bit ids, RTR on a TPDO, a restricted id */
        }
        if ((c->cob & CO_COB_INVALID) == 0u && (v & CO_COB_INVALID) == 0u &&
            id != (c->cob & CO_COB_ID_MASK)) {
            return CO_SDO_AB_VALUE; /* the id of a valid PDO changes only while it is off */
        }
        if (rx) {
            rpdo_forget(self, k);
            self->rpdo[k].timed_out = 0u;
        } else {
            self->tpdo[k].count = 0u;
            self->tpdo[k].due = 0u;
        }
        return 0u;
    }
    if (e->sub == 2u) {
        /* RPDO: 0..240 synchronous, 254/255 asynchronous; TPDO: 1..240 every n-th SYNC, 254/255
         * on the event timer (0 acyclic and 252/253 on remote request are not supported) */
        const uint8_t t = d[0];
        if ((t > 240u && t < 254u) || (!rx && t == 0u)) {
            return CO_SDO_AB_VALUE;
        }
    }
    return 0u;
}

uint32_t co_drive_hook_pdo_map(void *app, const co_od_entry_t *e, const uint8_t *d, uint32_t n)
{
    co_drive_t *self = app;
    int rx;
    unsigned k, i;
    const co_drive_pdo_map_t *m;
    const co_drive_pdo_com_t *c;
    (void)n;
    pdo_of(e, &rx, &k);
    m = rx ? &self->v.rpdo_map[k] : &self->v.tpdo_map[k];
    c = rx ? &self->v.rpdo_com[k] : &self->v.tpdo_com[k];
    if (self->nmt != co_nmt_preop || (c->cob & CO_COB_INVALID) == 0u) {
        return CO_SDO_AB_STATE; /* pre-operational, and the PDO not valid */
    }
    if (e->sub != 0u) {
        const uint32_t v = co_get_u32(d);
        if (m->n != 0u) {
            return CO_SDO_AB_STATE; /* entries change while the count is 0 */
        }
        return v == 0u || mapped_entry(self, v, rx) != NULL ? 0u : CO_SDO_AB_NO_MAP;
    }
    {
        uint32_t bits = 0u;
        for (i = 0u; i < d[0]; i++) {
            if (mapped_entry(self, m->entry[i], rx) == NULL) {
                return CO_SDO_AB_NO_MAP;
            }
            bits += m->entry[i] & 0xFFu;
        }
        return bits <= 64u ? 0u : CO_SDO_AB_MAP_LEN;
    }
}

uint32_t co_drive_hook_sim_fault(void *app, const co_od_entry_t *e, const uint8_t *d, uint32_t n)
{
    co_drive_t *self = app;
    const uint16_t code = co_get_u16(d);
    (void)e;
    (void)n;
    if (code == 0u) {
        return CO_SDO_AB_VALUE;
    }
    drive_fault(self, code, 0u);
    return 0u;
}

uint32_t co_drive_hook_controlword(void *app, const co_od_entry_t *e, const uint8_t *d,
                                   uint32_t n)
{
    co_drive_t *self = app;
    const uint16_t cw = co_get_u16(d), prev = self->v.controlword;
    (void)e;
    (void)n;
    self->v.controlword = cw;
    command(self, co402_decode(cw, prev));
    return CO_OD_HOOK_STORED;
}

uint32_t co_drive_hook_mode(void *app, const co_od_entry_t *e, const uint8_t *d, uint32_t n)
{
    co_drive_t *self = app;
    const int8_t mode = (int8_t)(d[0] < 0x80u ? (int)d[0] : (int)d[0] - 0x100);
    (void)e;
    (void)n;
    if (mode != 0 && mode != CO_DRIVE_MODE_CST) {
        return CO_SDO_AB_VALUE; /* no mode, or cyclic synchronous torque */
    }
    self->v.mode = mode;
    self->v.mode_display = mode;
    update_statusword(self);
    return CO_OD_HOOK_STORED;
}
