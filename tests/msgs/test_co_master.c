/*
 * tests/msgs/test_co_master.c - the CANopen master (msgs/canopen/co_master.h) against two CiA 402
 * drives (msgs/canopen/co_drive.h, nodes 1 and 2) in process: one bus (a FIFO every frame goes
 * through in order, each frame offered to every node but its sender), the test's microsecond
 * clock in 100 us steps, a SYNC every 1 ms from the enable phase on, the drives' TPDOs sent right
 * after each SYNC they take (the plant's step is instant here). A tamper hook may drop or replace
 * a drive's SDO answer, drop a node's frames, or drop the master's RPDOs.
 *
 * Bounds, and why: the time is the test's and both sides are deterministic, so every count below
 * is exact; a timeout is judged to the clock step (100 us): it fires at its stated time, not
 * before it and at most one step after. The start-up's SYNC count comes from the CiA 402 table
 * (co_402.h): shutdown (disabled -> ready), enable operation (ready -> enabled), and the SYNC on
 * which the master sees both drives enabled: 3. The expected objects are those docs/canopen.md
 * gives for the master's layout, not read back from the master's table.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "msgs/canopen/co.h"
#include "msgs/canopen/co_drive.h"
#include "msgs/canopen/co_master.h"

#define QN 256u       /* frames in flight at most */
#define LOGN 8192u    /* the master's frames, in order */
#define STEP_US 100u
#define NODE_M 0u     /* sender index of the master; drives 1, 2 */

typedef struct fx_s fx_t;

typedef struct {
    fx_t *fx;
    unsigned who;
} port_t;

struct fx_s {
    co_master_t m;
    co_master_cfg_t cfg;
    co_drive_t d[2];
    port_t port[3];
    co_frame_t q[QN];
    unsigned qfrom[QN];
    unsigned qh, qt;
    co_frame_t log[LOGN]; /* what the master sent */
    uint64_t log_us[LOGN];
    unsigned nlog;
    uint64_t now;
    uint64_t next_sync;
    /* tamper */
    uint16_t sdo_index;   /* a drive's answer for this object ... */
    uint8_t sdo_sub;
    int sdo_mode;         /* 0 none, 1 dropped, 2 replaced by sdo_repl */
    uint8_t sdo_repl[8];
    unsigned mute;        /* frames of this sender (1, 2) are lost; 0 none */
    int drop_rpdo;        /* the master's RPDOs to node 1 are lost */
    int32_t pos[2];
};

static int port_send(void *ctx, const co_frame_t *f)
{
    port_t *p = ctx;
    fx_t *x = p->fx;
    if (p->who == NODE_M && x->nlog < LOGN) {
        x->log_us[x->nlog] = x->now;
        x->log[x->nlog++] = *f;
    }
    assert_true(x->qt - x->qh < QN);
    x->q[x->qt % QN] = *f;
    x->qfrom[x->qt % QN] = p->who;
    x->qt++;
    return 0;
}

static void init_fx(fx_t *x, const co_master_cfg_t *cfg)
{
    co_master_io_t mio;
    co_drive_io_t dio;
    unsigned k;
    for (k = 0u; k < 3u; k++) {
        x->port[k].fx = x;
        x->port[k].who = k;
    }
    x->cfg = *cfg;
    mio.send = port_send;
    mio.ctx = &x->port[0];
    assert_int_equal(co_master_init(&x->m, cfg, &mio), 0);
    for (k = 0u; k < 2u; k++) {
        dio.send = port_send;
        dio.ctx = &x->port[k + 1u];
        assert_int_equal(co_drive_init(&x->d[k], (uint8_t)(k + 1u), &dio), 0);
    }
    x->now = 5000000u;
}

static void default_cfg(co_master_cfg_t *c)
{
    co_master_cfg_default(c);
    c->n_drives = 2u;
    c->node[0] = 1u;
    c->node[1] = 2u;
}

static int setup(void **state)
{
    static fx_t fx; /* one test at a time: reinitialised by every setup */
    co_master_cfg_t c;
    memset(&fx, 0, sizeof fx);
    default_cfg(&c);
    init_fx(&fx, &c);
    *state = &fx;
    return 0;
}

/* A drive's SDO answer as the tamper hook leaves it: 1 deliver f (maybe changed), 0 drop it. */
static int tamper_sdo(fx_t *x, co_frame_t *f)
{
    if (x->sdo_mode == 0 || co_get_u16(f->data + 1) != x->sdo_index || f->data[3] != x->sdo_sub) {
        return 1;
    }
    if (x->sdo_mode == 1) {
        return 0;
    }
    memcpy(f->data, x->sdo_repl, 8u);
    return 1;
}

/* Delivers every queued frame (and those the deliveries queue) to every node but its sender. */
static void pump(fx_t *x)
{
    while (x->qh != x->qt) {
        co_frame_t f = x->q[x->qh % QN];
        const unsigned from = x->qfrom[x->qh % QN];
        unsigned k;
        x->qh++;
        if (x->mute != 0u && from == x->mute) {
            continue;
        }
        if (from != NODE_M && (f.id & 0x780u) == CO_COB_TSDO && !tamper_sdo(x, &f)) {
            continue;
        }
        if (from != NODE_M) {
            co_master_rx(&x->m, &f, x->now);
        }
        for (k = 0u; k < 2u; k++) {
            if (from == k + 1u) {
                continue;
            }
            if (x->drop_rpdo && k == 0u && f.id == CO_COB_RPDO1 + 1u) {
                continue;
            }
            if (co_drive_rx(&x->d[k], &f, x->now) == co_drive_rx_sync) {
                co_drive_set_actual(&x->d[k], x->pos[k], 0, 0);
                co_drive_set_additional(&x->d[k], 1000 + x->pos[k]);
                co_drive_send_tpdos(&x->d[k], x->now);
            }
        }
    }
}

/* One clock step: ticks, the SYNC when due (enabling, running), the bus. */
static void step(fx_t *x)
{
    const co_master_phase_t p = co_master_phase(&x->m);
    x->now += STEP_US;
    co_master_tick(&x->m, x->now);
    co_drive_tick(&x->d[0], x->now);
    co_drive_tick(&x->d[1], x->now);
    if ((p == co_master_enabling || p == co_master_running) && x->now >= x->next_sync) {
        (void)co_master_sync(&x->m, x->now);
        x->next_sync = x->now + x->cfg.period_us;
    }
    pump(x);
}

/* Steps until the phase is p or failed, at most max_us. Returns the phase. */
static co_master_phase_t run_until(fx_t *x, co_master_phase_t p, uint64_t max_us)
{
    const uint64_t end = x->now + max_us;
    while (x->now < end && co_master_phase(&x->m) != p && co_master_phase(&x->m) != co_master_failed) {
        step(x);
    }
    return co_master_phase(&x->m);
}

static void boot_drives(fx_t *x)
{
    co_drive_boot(&x->d[0], x->now);
    co_drive_boot(&x->d[1], x->now);
}

/* Power-on of both drives, the master's start, the bus. */
static void begin(fx_t *x)
{
    boot_drives(x);
    co_master_start(&x->m, x->now);
    pump(x);
}

static void start_up(fx_t *x)
{
    begin(x);
    assert_int_equal(run_until(x, co_master_running, 100000u), co_master_running);
}

static unsigned find_log(const fx_t *x, uint32_t id, int byte0, unsigned from)
{
    unsigned i;
    for (i = from; i < x->nlog; i++) {
        if (x->log[i].id == id && (byte0 < 0 || x->log[i].data[0] == (uint8_t)byte0)) {
            return i;
        }
    }
    return LOGN;
}

static int64_t od_value(co_drive_t *d, uint16_t index, uint8_t sub)
{
    uint32_t ab = 0u;
    const co_od_entry_t *e = co_od_find(&d->od, index, sub, &ab);
    assert_non_null(e);
    return co_od_get(&d->od, e);
}

/* ------------------------------------------------------------------ start-up */
static void startup_order_and_objects(void **state)
{
    fx_t *x = *state;
    unsigned k, i, last_sdo[2] = {0u, 0u}, start[2], sync1;
    const uint64_t t0 = x->now;
    start_up(x);
    /* the order: NMT reset communication to both, SDOs, NMT start after each drive's last SDO,
     * the first SYNC after both starts */
    assert_int_equal(x->log[0].id, CO_COB_NMT); /* the master's first frames */
    assert_int_equal(x->log[0].data[0], co_nmt_cs_reset_comm);
    assert_int_equal(x->log[0].data[1], 1u);
    assert_int_equal(x->log[1].id, CO_COB_NMT);
    assert_int_equal(x->log[1].data[0], co_nmt_cs_reset_comm);
    assert_int_equal(x->log[1].data[1], 2u);
    for (i = 0u; i < x->nlog; i++) {
        for (k = 0u; k < 2u; k++) {
            if (x->log[i].id == CO_COB_RSDO + k + 1u) {
                last_sdo[k] = i;
            }
        }
    }
    for (k = 0u; k < 2u; k++) {
        start[k] = LOGN;
        for (i = 0u; i < x->nlog && start[k] == LOGN; i++) {
            if (x->log[i].id == CO_COB_NMT && x->log[i].data[0] == co_nmt_cs_start &&
                x->log[i].data[1] == k + 1u) {
                start[k] = i;
            }
        }
        assert_true(start[k] != LOGN && start[k] > last_sdo[k]);
        assert_int_equal(co_drive_nmt(&x->d[k]), co_nmt_operational);
        assert_int_equal(co_drive_state(&x->d[k]), co402_enabled);
    }
    sync1 = find_log(x, CO_COB_SYNC, -1, 0u);
    assert_true(sync1 > start[0] && sync1 > start[1]);
    /* 3 SYNCs (the header's reason) and no SDO failure */
    assert_int_equal(co_master_counts(&x->m)->syncs, 3u);
    assert_int_equal(co_master_counts(&x->m)->sdo_aborts, 0u);
    /* the SDO steps: 4 reads + 12 writes + 7 + 8 + 7 mapping writes per drive; one restart of
     * the list per drive at most (each drive booted twice: power-on and the reset) */
    assert_true(co_master_counts(&x->m)->sdo_requests >= 2u * 38u &&
                co_master_counts(&x->m)->sdo_requests <= 2u * 39u);
    /* the start-up's time: 3 SYNC periods after the last SDO, at most one step more each */
    assert_true(co_master_startup_us(&x->m) <= 3u * (x->cfg.period_us + STEP_US));
    assert_true(x->now - t0 < 10000u);
    for (k = 0u; k < 2u; k++) {
        co_drive_t *d = &x->d[k];
        const co_drive_vars_t *v = co_drive_vars(d);
        assert_int_equal(od_value(d, 0x6060u, 0u), 10);
        assert_int_equal(od_value(d, 0x1017u, 0u), x->cfg.drive_hb_ms);
        assert_int_equal(od_value(d, 0x1016u, 1u), (127 << 16) | x->cfg.drive_hb_consumer_ms);
        assert_int_equal(od_value(d, 0x6007u, 0u), 1);
        assert_int_equal(od_value(d, 0x6072u, 0u), x->cfg.max_torque_permille);
        assert_int_equal(od_value(d, 0x6076u, 0u), x->cfg.rated_torque_mnm);
        assert_int_equal(od_value(d, 0x60C2u, 1u), 1);
        assert_int_equal(od_value(d, 0x60C2u, 2u), -3);
        assert_int_equal(od_value(d, 0x1400u, 5u), x->cfg.rpdo_deadline_ms);
        /* docs/canopen.md's layout */
        assert_int_equal(v->rpdo_com[0].cob, 0x200u + k + 1u);
        assert_int_equal(v->rpdo_map[0].n, 2u);
        assert_int_equal(v->rpdo_map[0].entry[0], 0x60400010u);
        assert_int_equal(v->rpdo_map[0].entry[1], 0x60710010u);
        assert_int_equal(v->tpdo_com[0].cob, 0x40000180u + k + 1u);
        assert_int_equal(v->tpdo_map[0].n, 3u);
        assert_int_equal(v->tpdo_map[0].entry[2], 0x60640020u);
        assert_int_equal(v->tpdo_com[1].cob, 0x40000280u + k + 1u);
        assert_int_equal(v->tpdo_map[1].n, 2u);
        assert_int_equal(v->tpdo_map[1].entry[0], 0x606C0020u);
        assert_int_equal(v->tpdo_map[1].entry[1], 0x60E40120u);
    }
}

static void cyclic_torque_and_feedback(void **state)
{
    fx_t *x = *state;
    co_drive_output_t o;
    const co_master_drive_t *d;
    start_up(x);
    x->pos[0] = -123456;
    x->pos[1] = 77;
    co_master_set_torque(&x->m, 0u, 1234);
    co_master_set_torque(&x->m, 1u, -5);
    assert_int_equal(co_master_sync(&x->m, x->now), 1);
    assert_false(co_master_cycle_complete(&x->m)); /* before the bus carried the TPDOs */
    pump(x);
    assert_true(co_master_cycle_complete(&x->m));
    co_drive_output(&x->d[0], &o);
    assert_int_equal(o.torque_on, 1u);
    assert_int_equal(o.torque_permille, 1234);
    co_drive_output(&x->d[1], &o);
    assert_int_equal(o.torque_permille, -5);
    d = co_master_drive(&x->m, 0u);
    assert_int_equal(d->position, -123456);
    assert_int_equal(d->additional, 1000 - 123456);
    assert_int_equal(co_master_drive(&x->m, 1u)->position, 77);
    assert_int_equal(co402_state_of(d->statusword), co402_enabled);
    assert_int_equal(co_master_faults(&x->m), 0u);
}

/* The bench's command and state through the master: u N m -> round(u x 10^6 / 0x6076)
 * thousandths (0x6076 = 200 N m, the default, so u x 5: 12.5, exact in binary, -> 62.5 -> 63, the
 * tie away from zero; -0.04 -> -0.2 -> 0; 7000 -> 35000, limited at 32767 and counted), a voltage
 * mode 0 and counted; the state's words are the TPDO values (0x6064; 0x60E4's count as its Gray
 * word g = b ^ (b >> 1)). Exact. */
static void wire_command_and_state(void **state)
{
    fx_t *x = *state;
    wire_cmd_t c;
    wire_state_t s;
    uint32_t sat = 0u, nt = 0u;
    co_drive_output_t o;
    start_up(x);
    memset(&c, 0, sizeof c);
    c.mode[0] = (uint8_t)wire_mode_torque;
    c.u[0] = 12.5f;
    c.mode[1] = (uint8_t)wire_mode_torque;
    c.u[1] = -0.04f;
    co_master_set_command(&x->m, &c, &sat, &nt);
    x->pos[0] = 4096;
    x->pos[1] = -7;
    assert_int_equal(co_master_sync(&x->m, x->now), 1);
    pump(x);
    co_drive_output(&x->d[0], &o);
    assert_int_equal(o.torque_permille, 63);
    co_drive_output(&x->d[1], &o);
    assert_int_equal(o.torque_permille, 0);
    assert_int_equal(sat + nt, 0u);
    co_master_get_state(&x->m, &s);
    assert_int_equal(s.n_joints, 2u);
    assert_int_equal(s.enc_incr_counts[0], 4096);
    assert_int_equal(s.enc_incr_counts[1], -7);
    assert_int_equal(s.enc_gray[0], (1000 + 4096) ^ ((1000 + 4096) >> 1)); /* pump's 0x60E4 */
    assert_int_equal(s.enc_gray[1], (993 ^ (993 >> 1)) & 0xFFFF);
    assert_int_equal(s.status, 0u);
    c.u[0] = 7000.0f;             /* 35000 thousandths: limited */
    c.mode[1] = (uint8_t)wire_mode_voltage;
    c.u[1] = 3.0f;
    co_master_set_command(&x->m, &c, &sat, &nt);
    assert_int_equal(co_master_sync(&x->m, x->now), 1);
    pump(x);
    co_drive_output(&x->d[0], &o);
    assert_int_equal(o.torque_permille, 32767);
    co_drive_output(&x->d[1], &o);
    assert_int_equal(o.torque_permille, 0);
    assert_int_equal(sat, 1u);
    assert_int_equal(nt, 1u);
}

/* ------------------------------------------------------------------ refusals */
static void expect_fail(fx_t *x, co_master_fail_t what, uint16_t index, uint8_t sub,
                        uint32_t value)
{
    const co_master_failure_t *fl;
    begin(x);
    assert_int_equal(run_until(x, co_master_running, 3000000u), co_master_failed);
    fl = co_master_failure(&x->m);
    assert_int_equal(fl->what, what);
    assert_int_equal(fl->node, 1u);
    assert_int_equal(fl->drive, 0u);
    assert_int_equal(fl->index, index);
    assert_int_equal(fl->sub, sub);
    assert_int_equal(fl->value, value);
    assert_int_equal(co_master_counts(&x->m)->failures, 1u);
    assert_int_equal(co_master_counts(&x->m)->fail_kind[what], 1u);
    assert_int_equal(find_log(x, CO_COB_SYNC, -1, 0u), LOGN); /* never started */
}

static void replace_answer(fx_t *x, uint16_t index, uint8_t sub, uint8_t b0, uint32_t v)
{
    x->sdo_index = index;
    x->sdo_sub = sub;
    x->sdo_mode = 2;
    x->sdo_repl[0] = b0;
    co_put_u16(x->sdo_repl + 1, index);
    x->sdo_repl[3] = sub;
    co_put_u32(x->sdo_repl + 4, v);
}

static void identity_refused(void **state)
{
    fx_t *x = *state;
    co_master_cfg_t c;
    default_cfg(&c);
    c.product_code = 0x403u; /* the drive is 0x402 */
    init_fx(x, &c);
    expect_fail(x, co_master_fail_identity, 0x1018u, 2u, 0x402u);
    assert_int_equal(co_drive_sdo_counts(&x->d[0])->downloads, 0u); /* nothing written */
}

static void device_type_refused(void **state)
{
    fx_t *x = *state;
    replace_answer(x, 0x1000u, 0u, 0x43u, 0x00020191u); /* a CiA 401 device */
    expect_fail(x, co_master_fail_device_type, 0x1000u, 0u, 0x00020191u);
}

static void no_cst_refused(void **state)
{
    fx_t *x = *state;
    replace_answer(x, 0x6502u, 0u, 0x43u, 0x00000100u); /* CSV only */
    expect_fail(x, co_master_fail_no_cst, 0x6502u, 0u, 0x00000100u);
}

static void abort_refused(void **state)
{
    fx_t *x = *state;
    replace_answer(x, 0x6060u, 0u, 0x80u, CO_SDO_AB_VALUE);
    expect_fail(x, co_master_fail_sdo_abort, 0x6060u, 0u, CO_SDO_AB_VALUE);
    assert_int_equal(co_master_counts(&x->m)->sdo_aborts, 1u);
}

static void wrong_answer_refused(void **state)
{
    fx_t *x = *state;
    replace_answer(x, 0x6072u, 0u, 0x43u, 0u); /* an upload answer to a download */
    expect_fail(x, co_master_fail_sdo_answer, 0x6072u, 0u, 0x43u);
    assert_int_equal(co_master_counts(&x->m)->sdo_bad_answers, 1u);
}

static void segmented_upload_refused(void **state)
{
    fx_t *x = *state;
    unsigned i;
    replace_answer(x, 0x1018u, 1u, 0x41u, 4u); /* segmented, size 4 */
    expect_fail(x, co_master_fail_sdo_answer, 0x1018u, 1u, 0x41u);
    /* the master ended the server's transfer with an abort */
    i = find_log(x, CO_COB_RSDO + 1u, 0x80, 0u);
    assert_true(i != LOGN);
    assert_int_equal(co_get_u32(x->log[i].data + 4), CO_SDO_AB_COMMAND);
}

static void sdo_timeout(void **state)
{
    fx_t *x = *state;
    unsigned req, ab;
    x->sdo_index = 0x6076u;
    x->sdo_mode = 1;
    expect_fail(x, co_master_fail_sdo_timeout, 0x6076u, 0u, 0u);
    req = find_log(x, CO_COB_RSDO + 1u, 0x23, 0u);
    while (req != LOGN && co_get_u16(x->log[req].data + 1) != 0x6076u) {
        req = find_log(x, CO_COB_RSDO + 1u, 0x23, req + 1u);
    }
    ab = find_log(x, CO_COB_RSDO + 1u, 0x80, 0u);
    assert_true(req != LOGN && ab != LOGN);
    assert_int_equal(co_get_u32(x->log[ab].data + 4), CO_SDO_AB_TIMEOUT);
    /* at its time: not before 500 ms, at most one step after */
    assert_true(x->log_us[ab] - x->log_us[req] >= x->cfg.sdo_timeout_us);
    assert_true(x->log_us[ab] - x->log_us[req] <= x->cfg.sdo_timeout_us + STEP_US);
    assert_int_equal(co_master_counts(&x->m)->sdo_timeouts, 1u);
}

static void boot_timeout(void **state)
{
    fx_t *x = *state;
    const uint64_t t0 = x->now;
    const co_master_failure_t *fl;
    x->mute = 2u; /* node 2 never heard */
    begin(x);
    assert_int_equal(run_until(x, co_master_running, 5000000u), co_master_failed);
    fl = co_master_failure(&x->m);
    assert_int_equal(fl->what, co_master_fail_boot_timeout);
    assert_int_equal(fl->node, 2u);
    assert_int_equal(fl->drive, 1u);
    assert_true(x->now - t0 >= x->cfg.boot_timeout_us);
    assert_true(x->now - t0 <= x->cfg.boot_timeout_us + STEP_US);
    assert_int_equal(co_master_counts(&x->m)->sdo_requests, 0u); /* no SDO before both booted */
    {   /* the reset again to node 2 only, every 0.5 s of the 2 s: at 0, 0.5, 1, 1.5 s */
        unsigned i, to[3] = {0u, 0u, 0u};
        for (i = 0u; i < x->nlog; i++) {
            if (x->log[i].id == CO_COB_NMT && x->log[i].data[0] == co_nmt_cs_reset_comm) {
                to[x->log[i].data[1] <= 2u ? x->log[i].data[1] : 0u]++;
            }
        }
        assert_int_equal(to[1], 1u);
        assert_int_equal(to[2], x->cfg.boot_timeout_us / CO_MASTER_BOOT_RETRY_US);
    }
}

static void enable_timeout(void **state)
{
    fx_t *x = *state;
    const co_master_failure_t *fl;
    uint64_t t_start;
    unsigned i;
    x->drop_rpdo = 1; /* node 1 never gets a controlword: it stays switch on disabled */
    begin(x);
    assert_int_equal(run_until(x, co_master_enabling, 100000u), co_master_enabling);
    i = find_log(x, CO_COB_NMT, co_nmt_cs_start, 0u);
    t_start = x->log_us[i];
    assert_int_equal(run_until(x, co_master_running, 3000000u), co_master_failed);
    fl = co_master_failure(&x->m);
    assert_int_equal(fl->what, co_master_fail_enable_timeout);
    assert_int_equal(fl->node, 1u);
    assert_int_equal(fl->value, 0x0240u); /* switch on disabled + remote (co_402.h) */
    assert_true(x->now - t_start >= x->cfg.enable_timeout_us);
    assert_true(x->now - t_start <= x->cfg.enable_timeout_us + STEP_US);
}

static void config_refused(void **state)
{
    fx_t *x = *state;
    co_master_cfg_t c;
    co_master_io_t io = {port_send, &x->port[0]};
    default_cfg(&c);
    c.node[1] = 1u; /* two drives on one id */
    assert_int_equal(co_master_init(&x->m, &c, &io), -1);
    assert_int_equal(co_master_failure(&x->m)->what, co_master_fail_config);
    assert_int_equal(co_master_failure(&x->m)->drive, 1u);
    default_cfg(&c);
    c.node[0] = c.master_node;
    assert_int_equal(co_master_init(&x->m, &c, &io), -1);
    assert_int_equal(co_master_failure(&x->m)->drive, 0u);
    default_cfg(&c);
    c.period_us = 1500u; /* not whole ms: 0x60C2 is in ms here */
    assert_int_equal(co_master_init(&x->m, &c, &io), -1);
    assert_int_equal(co_master_failure(&x->m)->drive, CO_MASTER_MAX_DRIVES);
    default_cfg(&c);
    c.drive_hb_timeout_ms = c.drive_hb_ms; /* would time out between two heartbeats */
    assert_int_equal(co_master_init(&x->m, &c, &io), -1);
    co_master_start(&x->m, 0u);
    assert_int_equal(x->qt, 0u); /* a refused master sends nothing */
}

/* ------------------------------------------------------------------ faults */
static void heartbeat_loss(void **state)
{
    fx_t *x = *state;
    uint64_t last_hb = 0u;
    start_up(x);
    assert_int_equal(run_until(x, co_master_failed, 30000u), co_master_running); /* heartbeats run */
    last_hb = co_master_drive(&x->m, 0u)->hb_last_us;
    assert_true(last_hb != 0u);
    x->mute = 1u;
    while (co_master_faults(&x->m) == 0u && x->now < last_hb + 200000u) {
        step(x);
    }
    assert_int_equal(co_master_drive(&x->m, 0u)->faults & CO_MASTER_F_HEARTBEAT,
                     CO_MASTER_F_HEARTBEAT);
    assert_int_equal(co_master_drive(&x->m, 1u)->faults, 0u);
    assert_true(x->now >= last_hb + x->cfg.drive_hb_timeout_ms * 1000u);
    assert_true(x->now <= last_hb + x->cfg.drive_hb_timeout_ms * 1000u + STEP_US);
    assert_int_equal(co_master_counts(&x->m)->hb_timeouts, 1u);
    assert_int_equal(co_master_counts(&x->m)->fault_events, 1u);
    assert_int_equal(co_master_phase(&x->m), co_master_running); /* a run's fault: no failure */
}

static void simulated_fault(fx_t *x, uint16_t code)
{
    uint32_t ab = 0u;
    uint8_t b[2];
    const co_od_entry_t *e = co_od_find(&x->d[0].od, 0x2000u, 0u, &ab);
    assert_non_null(e);
    co_put_u16(b, code);
    assert_int_equal(co_od_write(&x->d[0].od, e, b, 2u), 0u);
}

static void emcy_fault_latch_and_reset(void **state)
{
    fx_t *x = *state;
    unsigned k, i0;
    start_up(x);
    simulated_fault(x, 0x2310u);
    pump(x); /* the EMCY */
    assert_int_equal(co_master_drive(&x->m, 0u)->faults, CO_MASTER_F_EMCY);
    assert_int_equal(co_master_drive(&x->m, 0u)->last_emcy, 0x2310u);
    for (k = 0u; k < 3u; k++) { /* fault reaction active, then fault, in the TPDOs */
        assert_int_equal(co_master_sync(&x->m, x->now), 1);
        pump(x);
    }
    assert_int_equal(co_master_drive(&x->m, 0u)->faults, CO_MASTER_F_EMCY | CO_MASTER_F_FAULT);
    assert_int_equal(co_master_counts(&x->m)->fault_events, 2u); /* one per bit */
    assert_int_equal(co_master_drive(&x->m, 1u)->faults, 0u);
    /* without a clear the master never resets the drive: 20 more SYNCs, still in fault */
    for (k = 0u; k < 20u; k++) {
        assert_int_equal(co_master_sync(&x->m, x->now), 1);
        pump(x);
    }
    assert_int_equal(co_drive_state(&x->d[0]), co402_fault);
    assert_int_equal(co_master_counts(&x->m)->fault_resets, 0u);
    assert_int_equal(co_master_counts(&x->m)->fault_events, 2u); /* latched: no new event */
    /* the clear: 0x80 at the next SYNC, then shutdown and enable operation (3 SYNCs, as at
     * start-up, the first being the reset) */
    i0 = x->nlog;
    co_master_clear_faults(&x->m);
    assert_int_equal(co_master_faults(&x->m), 0u);
    for (k = 0u; k < 3u; k++) {
        assert_int_equal(co_master_sync(&x->m, x->now), 1);
        pump(x);
    }
    k = find_log(x, CO_COB_RPDO1 + 1u, -1, i0);
    assert_true(k != LOGN);
    assert_int_equal(co_get_u16(x->log[k].data), 0x0080u);
    assert_int_equal(co_get_u16(x->log[find_log(x, CO_COB_RPDO1 + 1u, -1, k + 1u)].data), 0x0006u);
    assert_int_equal(co_drive_state(&x->d[0]), co402_enabled);
    assert_int_equal(co_drive_counts(&x->d[0])->fault_resets, 1u);
    assert_int_equal(co_master_counts(&x->m)->fault_resets, 1u);
    assert_int_equal(co_master_faults(&x->m), 0u); /* the EMCY 0x0000 of the reset latches nothing */
    assert_int_equal(co_master_counts(&x->m)->emcy_resets, 1u);
}

static void fault_during_startup_fails(void **state)
{
    fx_t *x = *state;
    begin(x);
    assert_int_equal(run_until(x, co_master_enabling, 100000u), co_master_enabling);
    simulated_fault(x, 0x2310u);
    pump(x);
    assert_int_equal(co_master_phase(&x->m), co_master_failed);
    assert_int_equal(co_master_failure(&x->m)->what, co_master_fail_fault);
    assert_int_equal(co_master_failure(&x->m)->value, CO_MASTER_F_EMCY);
}

/* A drive already in fault when the master starts (a fault from before: NMT reset communication
 * leaves the 402 state) takes one fault reset while enabling, and the start-up ends running:
 * 2 SYNCs more than from switch on disabled (the reset, then the drive's TPDO of switch on
 * disabled), 5 in all; no fault event (a fault the master found, not one it saw happen). */
static void drive_in_fault_before_start_is_reset(void **state)
{
    fx_t *x = *state;
    boot_drives(x);
    simulated_fault(x, 0x2310u);
    pump(x);
    co_master_start(&x->m, x->now);
    pump(x);
    assert_int_equal(run_until(x, co_master_running, 100000u), co_master_running);
    assert_int_equal(co_drive_counts(&x->d[0])->fault_resets, 1u);
    assert_int_equal(co_master_counts(&x->m)->fault_resets, 1u);
    assert_int_equal(co_master_counts(&x->m)->fault_events, 0u);
    assert_int_equal(co_master_counts(&x->m)->syncs, 5u);
    assert_int_equal(co_drive_state(&x->d[0]), co402_enabled);
}

/* A clear while no drive is in fault leaves no fault reset pending: a fault after it latches and
 * stays (20 SYNCs, no 0x80). */
static void clear_without_fault_arms_no_reset(void **state)
{
    fx_t *x = *state;
    unsigned k;
    start_up(x);
    co_master_clear_faults(&x->m);
    for (k = 0u; k < 3u; k++) {
        assert_int_equal(co_master_sync(&x->m, x->now), 1);
        pump(x);
    }
    simulated_fault(x, 0x2310u);
    for (k = 0u; k < 20u; k++) {
        assert_int_equal(co_master_sync(&x->m, x->now), 1);
        pump(x);
    }
    assert_int_equal(co_drive_state(&x->d[0]), co402_fault);
    assert_int_equal(co_master_counts(&x->m)->fault_resets, 0u);
    assert_int_equal(co_master_drive(&x->m, 0u)->faults, CO_MASTER_F_EMCY | CO_MASTER_F_FAULT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(startup_order_and_objects, setup),
        cmocka_unit_test_setup(cyclic_torque_and_feedback, setup),
        cmocka_unit_test_setup(wire_command_and_state, setup),
        cmocka_unit_test_setup(identity_refused, setup),
        cmocka_unit_test_setup(device_type_refused, setup),
        cmocka_unit_test_setup(no_cst_refused, setup),
        cmocka_unit_test_setup(abort_refused, setup),
        cmocka_unit_test_setup(wrong_answer_refused, setup),
        cmocka_unit_test_setup(segmented_upload_refused, setup),
        cmocka_unit_test_setup(sdo_timeout, setup),
        cmocka_unit_test_setup(boot_timeout, setup),
        cmocka_unit_test_setup(enable_timeout, setup),
        cmocka_unit_test_setup(config_refused, setup),
        cmocka_unit_test_setup(heartbeat_loss, setup),
        cmocka_unit_test_setup(emcy_fault_latch_and_reset, setup),
        cmocka_unit_test_setup(fault_during_startup_fails, setup),
        cmocka_unit_test_setup(drive_in_fault_before_start_is_reset, setup),
        cmocka_unit_test_setup(clear_without_fault_arms_no_reset, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
