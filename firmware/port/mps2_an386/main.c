/*
 * firmware/port/mps2_an386/main.c - the bare-metal controller image for QEMU `-M mps2-an386`
 * (processor in the loop): the shell around the cycle runtime (firmware/app/cycle.h) and the
 * control application (app.h), the same two modules the Linux controller drives
 * (firmware/port/linux/main.c, the reference shell), with the CAN frames of msgs/can_codec.h
 * (E2E Profile 2) carried as SLCAN lines (msgs/slcan.h) on UART0: two joints in the classic
 * frames ('t' lines), 1, 3 or 4 joints (the scenario's n_joints) in one CAN FD frame per message
 * (msgs/can_fd_codec.h, a 'b' line each way), as the Linux controller's slcan:// link.
 *
 * Configuration: pil_config_get (generated from the scenario at build time, pil_config.h).
 * Options: the semihosting command line (QEMU -semihosting-config ...,arg=...), words
 *   mode=lockstep|systick   (default lockstep)
 *   periods=N               run length in periods (default: the scenario's [sim] duration_s;
 *                           0: until the watchdog stops the run)
 *   watchdog=N              watchdog periods (default: the scenario's, else 3)
 *   profile=canopen         the CANopen master (msgs/canopen/co_master.h) to two CiA 402
 *                           drives, nodes 1 and 2 (`host_sim serve --link canopen+slcan://...`),
 *                           instead of the bench's own frames; lockstep only (docs/canopen.md).
 *                           The start-up (NMT reset, SDO configuration, NMT start, the enable
 *                           sequence) runs before the first cycle, on the SysTick clock; a
 *                           failure ends the run (exit 1, the S line's co_fail, co_node,
 *                           co_index, co_value); a drive's fault event latches APP_FAULT_DRIVE
 *                           (cycle_drive_faults), as in the Linux controller.
 *   rated_nm=R              with profile=canopen: the 0x6076 the master writes, N m (default
 *                           200; 1..100000, as the Linux link's rated_nm=)
 *
 * Modes:
 *   lockstep  cycle k steps with the state that answers command k-1, sends command k and waits
 *             for its answer (the 4 state frames, or the one FD frame), re-sending the command every
 *             LOCKSTEP_RESEND_MS of SysTick time; each such wait is one period without a fresh
 *             state for the watchdog (cycle_idle), so N waits latch it and stop the run (exit 1),
 *             as the Linux controller's lockstep. Deterministic: the judged mode.
 *   systick   the period is the 1 kHz SysTick interrupt, as on a board: each tick offers every
 *             state received since the last one, steps, sends. A tick that starts after the next
 *             one is due counts a deadline miss and skips the periods already passed (the period
 *             index and the watchdog count them). Under emulation these misses measure QEMU and the
 *             host, not the controller: reported, labelled so, never judged.
 *
 * The UART speaks to an SLCAN host as an adapter would: O, C, Sn, sxxyy, V, v, N, F, Z0, M, m, X
 * are answered ('\r' OK, '\a' error; V "V1013", v "v1013", N "N0001", F "F00"); the bus is open
 * from reset (an adapter in auto-start mode), C closes it (frames then dropped and counted), O
 * opens it. Received frames: the state ids of the image's joint count (can_codec_is_state_id, or
 * the FD STATE frame of its count) go to the state receiver, others are counted and dropped
 * (not_ours; a valid FD state of another count: wrong_joints); malformed lines are counted by the
 * SLCAN receiver.
 *
 * Records (UART1, the second -serial of QEMU; one ASCII line each, '\n'-terminated, hex fields):
 *   I key=value ...    start: scenario, mode, periods, watchdog (and joints=N when N is not 2)
 *   R p c s m f F d0 d1 q0 q1 v0 v1 u0 u1 m0 m1 k   one per cycle (cycle_rec_t): period, cmd_seq,
 *                      state_seq, missed, fault_bits, flags (fresh 1, held 2, tripped 4, cleared
 *                      8), the float bits of q_d, q, qd, u per joint, the modes, and k = processor
 *                      clocks of cycle_step (SysTick, board_stamp; the readings' own cost removed).
 *                      Per joint: two joints for 1 or 2 (joint 2 of 1 zero, as the Linux
 *                      controller's ctl.csv), N for N > 2, and then, before k, the task-space view
 *                      of the CLIK laws (the float bits of x_d, x(q_k), e, APP_TASK_MAX each, and
 *                      of the obstacle distance, then the status), as ctl.csv's columns
 *   S key=value ...    end: every counter (cycle, codec, SLCAN, UART), the stack peak, the status
 *   M key=value ...    end, in the metered image only (PIL_METER, meter.h; before the S lines):
 *                      mcu_<part>=clocks and mcu_<part>_visits of each part and handler from the
 *                      first cycle to the end, mcu_whole (that span less its sleeps), mcu_sleeps,
 *                      mcu_cal_clocks / mcu_cal_marks (one mark's cost); the R lines unchanged
 * robot-bench pil-records turns them into ctl.csv (the Linux controller's columns and formats) and
 * pil-stats.json.
 *
 * Exit status (semihosting): 0 run completed; 1 no state within STARTUP_TIMEOUT_MS, or the
 * watchdog in lockstep; 3 a fault exception (startup.c).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "firmware/app/app.h"
#include "firmware/app/cycle.h"
#include "firmware/port/mps2_an386/board.h"
#include "firmware/port/mps2_an386/meter.h"
#include "firmware/port/mps2_an386/pil_config.h"
#include "msgs/can_codec.h"
#include "msgs/can_fd_codec.h"
#include "msgs/canopen/co_master.h"
#include "msgs/slcan.h"

#define LOCKSTEP_RESEND_MS 100u   /* as the Linux controller's lockstep */
#define STARTUP_TIMEOUT_MS 30000u /* no state within this: exit 1 */
#define NS_PER_CLOCK (1000000000u / BOARD_CPU_HZ)
/* The CAN FD frames of 1, 3, 4 joints: linked in an image whose application drives more than two
 * joints; the joint-laws-only image (APP_MAX_JOINTS 2, app_laws.h) stays without the FD codec
 * and refuses a one-joint configuration at start (exit 1). */
#define PIL_FD (APP_MAX_JOINTS > APP_N_JOINTS)

/* Everything the loop owns: the one mutable struct of the port's main (static storage). */
typedef struct {
    app_t app;
    cycle_t cyc;
    pil_port_cfg_t port;
    slcan_rx_t slcan;
    can_codec_state_rx_t state_rx;
    can_codec_cmd_tx_t cmd_tx;
    can_fd_rx_t fd_state_rx;     /* n_joints other than 2: the CAN FD frames */
    can_fd_tx_t fd_cmd_tx;
    uint8_t fd;                  /* 1: the joint count travels in CAN FD frames */
    wire_cmd_t last_cmd;
    uint8_t lockstep;
    uint8_t bus_open;
    uint8_t have_sent;
    uint32_t n_periods;
    uint32_t watchdog;
    uint32_t answer_of;          /* lockstep: the cmd_seq whose answer arrived (pump) */
    uint8_t answered;
    /* counters */
    uint32_t states_rx, rejected, not_ours, wrong_joints, closed_drops, cmd_bad, resends;
    uint32_t deadline_misses, skipped, cycles;
    uint32_t clk_overhead;       /* clocks of two back-to-back board_stamp readings */
    uint64_t clk_sum;
    uint32_t clk_min, clk_max;
    /* profile=canopen */
    uint8_t canopen;
    uint8_t co_synced, co_delivered; /* a SYNC went out; its state was offered */
    uint32_t co_sync_no;         /* the SYNC's number: the state's seq */
    uint64_t co_sync_ns, co_rx_ns;
    co_master_t co;
#if PIL_METER
    meter_t meter;               /* the period by part (meter.h) */
#endif
} pil_t;

/* The meter of the metered image; without it, none (meter.h's marks are then empty). */
#if PIL_METER
#define METER(s) (&(s)->meter)
#else
#define METER(s) ((meter_t *)NULL)
#endif

static pil_t g; /* the port's one struct of mutable state (an ISR never touches it) */

/* ------------------------------------------------------------------ text without stdio */
/* A record line is written to UART1 in chunks of sizeof b (the polled UART takes them as they
 * come; a whole-line buffer would be 200 bytes of stack in the loop's deepest chain). */
typedef struct {
    char b[16];
    size_t n;
} line_t;

static void put_c(line_t *l, char c)
{
    if (l->n == sizeof l->b) {
        board_rec(l->b, l->n);
        l->n = 0u;
    }
    l->b[l->n++] = c;
}

static void put_s(line_t *l, const char *s)
{
    while (*s != '\0') {
        put_c(l, *s++);
    }
}

static void put_hex(line_t *l, uint32_t v)
{
    static const char hx[] = "0123456789abcdef";
    char t[8];
    unsigned k = 0u;
    do {
        t[k++] = hx[v & 0xFu];
        v >>= 4;
    } while (v != 0u);
    while (k > 0u) {
        put_c(l, t[--k]);
    }
}

static void put_dec(line_t *l, uint64_t v)
{
    char t[20];
    unsigned k = 0u;
    do {
        t[k++] = (char)('0' + (char)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    while (k > 0u) {
        put_c(l, t[--k]);
    }
}

static void put_kv(line_t *l, const char *k, uint64_t v)
{
    put_s(l, " ");
    put_s(l, k);
    put_s(l, "=");
    put_dec(l, v);
}

static void put_f(line_t *l, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    put_s(l, " ");
    put_hex(l, u);
}

static void rec_end(line_t *l)
{
    put_c(l, '\n');
    board_rec(l->b, l->n);
    l->n = 0u;
}

/* ------------------------------------------------------------------ options */
/* Value of "key=N" in the command line, else dflt. */
static uint32_t opt_u32(const char *cmd, const char *key, uint32_t dflt)
{
    const size_t kn = strlen(key);
    for (const char *p = cmd; *p != '\0'; ++p) {
        if ((p == cmd || p[-1] == ' ') && strncmp(p, key, kn) == 0 && p[kn] == '=') {
            uint32_t v = 0u;
            const char *d = p + kn + 1;
            if (*d < '0' || *d > '9') {
                return dflt;
            }
            for (; *d >= '0' && *d <= '9'; ++d) {
                v = v * 10u + (uint32_t)(*d - '0');
            }
            return v;
        }
    }
    return dflt;
}

/* ------------------------------------------------------------------ the wire */
static uint64_t now_ns(void)
{
    return board_clocks() * NS_PER_CLOCK;
}

static void tx_str(const char *s)
{
    board_tx(s, strlen(s));
}

/* An adapter command line (without '\r'): its answer. */
static void adapter_cmd(pil_t *s, const char *l)
{
    const char *ok = "\r";
    switch (l[0]) {
    case 'O': s->bus_open = 1u; break;
    case 'C': s->bus_open = 0u; break;
    case 'S': ok = (l[1] >= '0' && l[1] <= '8' && l[2] == '\0') ? "\r" : "\a"; break;
    case 'V': ok = "V1013\r"; break;
    case 'v': ok = "v1013\r"; break;
    case 'N': ok = "N0001\r"; break;
    case 'F': ok = "F00\r"; break;
    case 'Z': ok = strcmp(l, "Z0") == 0 ? "\r" : "\a"; break; /* no time stamps */
    case 's': case 'M': case 'm': case 'X': break;
    default: ok = "\a"; break;
    }
    if (ok[0] == '\a') {
        s->cmd_bad++;
    }
    tx_str(ok);
}

/* The master's clock: the tick count, us (monotonic; board_clocks may step back by a tick). */
static uint64_t co_now_us(void)
{
    return (uint64_t)board_ms() * 1000u;
}

/* The master's frames as SLCAN lines (co_master_io_t). */
static int co_send(void *ctx, const co_frame_t *f)
{
    pil_t *s = ctx;
    char buf[SLCAN_FRAME_CHARS + 1u];
    if (!s->bus_open) {
        s->closed_drops++;
        return -1;
    }
    const meter_part_t prev = meter_to(METER(s), meter_slcan_tx);
    board_tx(buf, slcan_encode(f, buf, sizeof buf));
    (void)meter_to(METER(s), prev);
    return 0;
}

/* A SYNC (and the RPDOs before it) of the master. */
static void co_sync(pil_t *s)
{
    (void)co_master_sync(&s->co, co_now_us());
    s->co_sync_no = co_master_counts(&s->co)->syncs;
    s->co_sync_ns = now_ns();
    s->co_synced = co_master_phase(&s->co) == co_master_running; /* its TPDOs: a state */
    s->co_delivered = 0u;
}

/* Every drive's TPDOs of the last SYNC in: the state, offered once (as the Linux link's). */
static void co_offer_state(pil_t *s)
{
    wire_state_t st;
    if (!s->co_synced || s->co_delivered || !co_master_cycle_complete(&s->co)) {
        return;
    }
    s->co_delivered = 1u;
    co_master_get_state(&s->co, &st);
    st.seq = s->co_sync_no;
    st.cmd_seq = s->have_sent ? s->last_cmd.seq : UINT32_MAX;
    st.t_cmd_rx_ns = s->co_sync_ns;
    st.t_send_ns = s->co_rx_ns;
    s->states_rx++;
    (void)cycle_offer_state(&s->cyc, &st);
    if (s->have_sent) {
        s->answered = 1u;
        s->answer_of = st.cmd_seq;
    }
}

/* The command of n_joints other than 2: one CAN FD frame, one 'b' line (bit rate switch, as the
 * Linux link sends it). noinline: its line buffer stays out of send_cmd's frame. */
static __attribute__((noinline)) void send_cmd_fd(pil_t *s)
{
    can_fd_frame_t f;
    char buf[SLCAN_FD_FRAME_CHARS + 1u];
    can_fd_cmd_encode(&s->fd_cmd_tx, &s->last_cmd, &f);
    s->have_sent = 1u;
    if (!s->bus_open) {
        s->closed_drops++;
        return;
    }
    (void)meter_to(METER(s), meter_slcan_tx);
    board_tx(buf, slcan_encode_fd(&f, 1, buf, sizeof buf));
}

static void send_cmd_parts(pil_t *s)
{
    can_codec_frame_t f[CAN_CODEC_CMD_FRAMES];
    if (s->canopen) {
        uint32_t sat = 0u, nt = 0u;
        s->last_cmd.t_send_ns = now_ns();
        co_master_set_command(&s->co, &s->last_cmd, &sat, &nt);
        s->have_sent = 1u;
        co_sync(s);
        return;
    }
    char buf[SLCAN_FRAME_CHARS + 1u];
    s->last_cmd.t_send_ns = now_ns();
    if (PIL_FD && s->fd) {
        send_cmd_fd(s);
        return;
    }
    can_codec_cmd_encode(&s->cmd_tx, &s->last_cmd, f);
    s->have_sent = 1u;
    if (!s->bus_open) {
        s->closed_drops++;
        return;
    }
    (void)meter_to(METER(s), meter_slcan_tx);
    for (unsigned k = 0u; k < CAN_CODEC_CMD_FRAMES; ++k) {
        const size_t n = slcan_encode(&f[k], buf, sizeof buf);
        board_tx(buf, n);
    }
}

/* The command out: its encoding (can_tx), its lines (slcan_tx), then the part that called. */
static void send_cmd(pil_t *s)
{
    const meter_part_t prev = meter_to(METER(s), meter_can_tx);
    send_cmd_parts(s);
    (void)meter_to(METER(s), prev);
}

/* A state received (either codec): offered to the cycle runtime; the lockstep's
 * answer when it answers the last command. */
static void take_state(pil_t *s, const wire_state_t *st)
{
    s->states_rx++;
    (void)cycle_offer_state(&s->cyc, st);
    if (s->have_sent && st->cmd_seq == s->last_cmd.seq) {
        s->answered = 1u;
        s->answer_of = st->cmd_seq;
    }
}

/* One received frame. */
static void take_frame(pil_t *s, const can_codec_frame_t *f)
{
    if (!s->bus_open) {
        s->closed_drops++;
        return;
    }
    if (s->canopen) {
        co_master_rx(&s->co, f, co_now_us());
        s->co_rx_ns = now_ns();
        co_offer_state(s);
        return;
    }
    if (s->fd || !can_codec_is_state_id(f->id)) {
        s->not_ours++;
        return;
    }
    /* As link_socketcan.c: the 16-bit cmd_seq unwrapped against the last command sent (before
     * the first: UINT32_MAX, the "no command yet" of the simulator's first state). */
    can_codec_state_rx_set_cmd_seq_ref(&s->state_rx, s->have_sent ? s->last_cmd.seq : UINT32_MAX);
    wire_state_t st;
    const can_codec_result_t r = can_codec_state_put(&s->state_rx, f, now_ns(), &st, NULL);
    if (r == can_codec_rejected) {
        s->rejected++;
    } else if (r == can_codec_complete) {
        take_state(s, &st);
    }
}

/* One received CAN FD frame (the link_frames.c rules of an FD link). */
static void take_fd_frame(pil_t *s, const can_fd_frame_t *f)
{
    if (!s->bus_open) {
        s->closed_drops++;
        return;
    }
    if (!s->fd || s->canopen) {
        s->not_ours++;
        return;
    }
    can_fd_state_rx_set_cmd_seq_ref(&s->fd_state_rx, s->have_sent ? s->last_cmd.seq : UINT32_MAX);
    wire_state_t st;
    const can_codec_result_t r = can_fd_state_put(&s->fd_state_rx, f, now_ns(), &st, NULL);
    if (r == can_codec_rejected) {
        s->rejected++;
    } else if (r == can_codec_other_count) {
        s->wrong_joints++;
    } else if (r == can_codec_not_ours) {
        s->not_ours++;
    } else if (r == can_codec_complete) {
        take_state(s, &st);
    }
}

/* Every byte received so far through the SLCAN receiver. Never blocks. */
static void pump(pil_t *s)
{
    uint8_t b;
    const meter_part_t prev = meter_part(METER(s));
    if (s->canopen) { /* the master's time: its heartbeat, timeouts, the enable SYNCs */
        (void)meter_to(METER(s), meter_can_rx);
        co_master_tick(&s->co, co_now_us());
        if (co_master_enable_sync_due(&s->co, co_now_us())) {
            co_sync(s);
        }
        (void)meter_to(METER(s), prev);
    }
    if (!board_rx(&b)) {
        return; /* nothing received: the caller's part (no mark) */
    }
    (void)meter_to(METER(s), meter_slcan_rx);
    do {
        can_codec_frame_t f;
        const slcan_ev_t ev = slcan_rx_put(&s->slcan, b, &f);
        if (ev == slcan_ev_frame) {
            (void)meter_to(METER(s), meter_can_rx);
            take_frame(s, &f);
            (void)meter_to(METER(s), meter_slcan_rx);
        } else if (PIL_FD && ev == slcan_ev_fd_frame) {
            (void)meter_to(METER(s), meter_can_rx);
            take_fd_frame(s, slcan_rx_fd(&s->slcan));
            (void)meter_to(METER(s), meter_slcan_rx);
        } else if (ev == slcan_ev_cmd) {
            adapter_cmd(s, slcan_rx_line(&s->slcan));
        }
    } while (board_rx(&b));
    (void)meter_to(METER(s), prev);
}

/* ------------------------------------------------------------------ one period */
static void record(const cycle_rec_t *r, uint32_t clocks)
{
    line_t l;
    l.n = 0u;
    put_s(&l, "R ");
    put_hex(&l, r->period);
    const uint32_t ints[5] = {r->cmd_seq, r->state_seq, r->missed, r->fault_bits,
                              (uint32_t)(r->fresh | (r->held << 1) | (r->tripped << 2) |
                                         (r->cleared << 3))};
    for (unsigned k = 0u; k < 5u; ++k) {
        put_s(&l, " ");
        put_hex(&l, ints[k]);
    }
    /* two joints for 1 and 2 (as ctl.csv), else the app's count */
    const unsigned nj = r->n_joints > APP_N_JOINTS && r->n_joints <= APP_MAX_JOINTS ? r->n_joints
                                                                                    : APP_N_JOINTS;
    const float *const arr[4] = {r->q_d_rad, r->q_rad, r->qd_rad_s, r->u};
    for (unsigned a = 0u; a < 4u; ++a) {
        for (unsigned j = 0u; j < nj; ++j) {
            put_f(&l, arr[a][j]);
        }
    }
    for (unsigned j = 0u; j < nj; ++j) {
        put_s(&l, " ");
        put_hex(&l, r->mode[j]);
    }
    if (nj > APP_N_JOINTS) { /* the task-space view, as ctl.csv's x_d, x_c, e_c, dist, status */
        const float *const task[3] = {r->task_d, r->task, r->task_e};
        for (unsigned a = 0u; a < 3u; ++a) {
            for (unsigned i = 0u; i < APP_TASK_MAX; ++i) {
                put_f(&l, task[a][i]);
            }
        }
        put_f(&l, r->task_dist_m);
        put_s(&l, " ");
        put_hex(&l, r->task_status);
    }
    put_s(&l, " ");
    put_hex(&l, clocks);
    rec_end(&l);
}

static void control_and_send(pil_t *s, uint32_t period, uint32_t elapsed)
{
    const cycle_in_t in = {period, elapsed, 0u};
    cycle_rec_t r;
    const meter_part_t prev = meter_to(METER(s), meter_cycle);
    if (s->canopen) { /* a drive's fault event latches the controller (cycle.h) */
        (void)cycle_drive_faults(&s->cyc, &s->app, co_master_counts(&s->co)->fault_events);
    }
    const uint32_t t0 = board_stamp();
    cycle_step(&s->cyc, &s->app, &in, &s->last_cmd, &r);
    const uint32_t d = board_stamp_clocks(t0, board_stamp());
    const uint32_t clk = d > s->clk_overhead ? d - s->clk_overhead : 0u;
    s->clk_sum += clk;
    s->clk_min = clk < s->clk_min ? clk : s->clk_min;
    s->clk_max = clk > s->clk_max ? clk : s->clk_max;
    s->answered = 0u;
    send_cmd(s);
    s->cycles++;
    (void)meter_to(METER(s), meter_records);
    record(&r, clk);
    (void)meter_to(METER(s), prev);
}

/* ------------------------------------------------------------------ the loops */
/* Waits for the first state. 0, or -1 after STARTUP_TIMEOUT_MS. */
static int wait_first_state(pil_t *s)
{
    const uint32_t t0 = board_ms();
    while (s->cyc.err.states_offered == 0u) {
        if (board_ms() - t0 >= STARTUP_TIMEOUT_MS ||
            (s->canopen && co_master_phase(&s->co) == co_master_failed)) {
            return -1;
        }
        pump(s);
        board_wait();
    }
    return 0;
}

/* Lockstep: waits for the answer to the last command, re-sending it every LOCKSTEP_RESEND_MS.
 * 0 answered, 1 the watchdog latched. */
static int lockstep_wait(pil_t *s)
{
    uint32_t sent_ms = board_ms();
    for (;;) {
        pump(s);
        if (s->answered) {
            return 0;
        }
        if (board_ms() - sent_ms >= LOCKSTEP_RESEND_MS) {
            if (cycle_idle(&s->cyc, &s->app, 1u)) {
                return 1;
            }
            s->resends++;
            send_cmd(s);
            sent_ms = board_ms();
        }
        board_wait(); /* the next byte or tick */
    }
}

static int loop_lockstep(pil_t *s)
{
    meter_start(METER(s), meter_wait);
    for (uint32_t k = 0u; s->n_periods == 0u || k < s->n_periods; ++k) {
        control_and_send(s, k, 1u);
        if (s->n_periods != 0u && k + 1u == s->n_periods) {
            break; /* the last command needs no answer (as the harness's last period) */
        }
        if (lockstep_wait(s) != 0) {
            return 1;
        }
    }
    return 0;
}

static int loop_systick(pil_t *s)
{
    uint32_t period = 0u, skip = 0u;
    uint32_t next = board_ms() + 1u;
    meter_start(METER(s), meter_wait);
    while (s->n_periods == 0u || period < s->n_periods) {
        while ((int32_t)(board_ms() - next) < 0) {
            pump(s);
            board_wait();
        }
        pump(s);
        control_and_send(s, period, 1u + skip);
        if (s->cyc.err.watchdog_events > 0u && s->n_periods == 0u) {
            return 1; /* unbounded run: the watchdog ends it */
        }
        next += 1u;
        period += 1u;
        skip = 0u;
        const uint32_t now = board_ms();
        if ((int32_t)(now - next) > 0) { /* late: skip the periods whose start has passed */
            const uint32_t m = now - next;
            s->deadline_misses++;
            next += m;
            period += m;
            skip = m;
            s->skipped += m;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------ start and end */
static void banner(const pil_t *s)
{
    line_t l;
    l.n = 0u;
    put_s(&l, "I scenario=");
    put_s(&l, pil_scenario_name);
    put_s(&l, s->lockstep ? " mode=lockstep" : " mode=systick");
    put_s(&l, s->canopen ? " profile=canopen" : " profile=bench");
    put_kv(&l, "periods", s->n_periods);
    put_kv(&l, "watchdog", s->watchdog);
    if (s->app.cfg.n_joints != APP_N_JOINTS) {
        put_kv(&l, "joints", s->app.cfg.n_joints);
    }
    put_kv(&l, "ctl", (uint64_t)s->app.cfg.ctl);
    put_kv(&l, "arith", (uint64_t)s->app.cfg.arith);
    put_kv(&l, "clk_overhead", s->clk_overhead);
    put_kv(&l, "cpu_hz", BOARD_CPU_HZ);
    rec_end(&l);
}

static void summary(const pil_t *s, int status)
{
    const board_uart_stats_t *u = board_uart_stats();
    const slcan_err_t *e = &s->slcan.err;
    line_t l;
    l.n = 0u;
    put_s(&l, "S");
    put_kv(&l, "status", (uint64_t)status);
    put_kv(&l, "cycles", s->cycles);
    put_kv(&l, "states_rx", s->states_rx);
    put_kv(&l, "fresh", s->cyc.err.fresh_states);
    put_kv(&l, "stale", s->cyc.err.stale_states);
    put_kv(&l, "held", s->cyc.err.held_steps);
    put_kv(&l, "watchdog_events", s->cyc.err.watchdog_events);
    put_kv(&l, "fault_bits", s->app.fault_bits);
    put_kv(&l, "e2e_rejected", s->rejected);
    put_kv(&l, "resends", s->resends);
    rec_end(&l);
    put_s(&l, "S");
    put_kv(&l, "deadline_misses", s->deadline_misses);
    put_kv(&l, "skipped", s->skipped);
    put_kv(&l, "not_ours", s->not_ours);
    if (s->fd) {
        put_kv(&l, "wrong_joints", s->wrong_joints);
    }
    put_kv(&l, "closed_drops", s->closed_drops);
    put_kv(&l, "adapter_errors", s->cmd_bad);
    put_kv(&l, "clk_sum", s->clk_sum);
    put_kv(&l, "clk_min", s->cycles > 0u ? s->clk_min : 0u);
    put_kv(&l, "clk_max", s->clk_max);
    put_kv(&l, "stack_peak", board_stack_peak());
    put_kv(&l, "stack_size", board_stack_size());
    rec_end(&l);
    put_s(&l, "S");
    put_kv(&l, "slcan_lines", e->lines);
    put_kv(&l, "slcan_frames", e->frames);
    put_kv(&l, "slcan_too_long", e->too_long);
    put_kv(&l, "slcan_bad_char", e->bad_char);
    put_kv(&l, "slcan_bad_hex", e->bad_hex);
    put_kv(&l, "slcan_bad_len", e->bad_len);
    put_kv(&l, "slcan_unknown", e->unknown);
    put_kv(&l, "slcan_ext_or_rtr", e->ext_or_rtr);
    put_kv(&l, "slcan_cmds", e->cmds);
    rec_end(&l);
    put_s(&l, "S");
    put_kv(&l, "slcan_acks", e->acks);
    put_kv(&l, "slcan_naks", e->naks);
    if (s->fd) {
        put_kv(&l, "slcan_fd_frames", e->fd_frames);
    }
    rec_end(&l);
    put_s(&l, "S");
    put_kv(&l, "uart_rx_bytes", u->rx_bytes);
    put_kv(&l, "uart_rx_dropped", u->rx_dropped);
    put_kv(&l, "uart_rx_overrun", u->rx_overrun);
    put_kv(&l, "uart_tx_bytes", u->tx_bytes);
    put_kv(&l, "uart_tx_waits", u->tx_waits);
    put_kv(&l, "app_u_sat", s->app.err.u_sat);
    put_kv(&l, "app_q_overflow", s->app.err.q_overflow);
    put_kv(&l, "app_nonfinite", s->app.err.nonfinite);
    if (s->canopen) {
        const co_master_counts_t *c = co_master_counts(&s->co);
        const co_master_failure_t *fl = co_master_failure(&s->co);
        rec_end(&l);
        put_s(&l, "S");
        put_kv(&l, "co_phase", (uint64_t)co_master_phase(&s->co));
        put_kv(&l, "co_startup_us", co_master_startup_us(&s->co));
        put_kv(&l, "co_fail", fl->what);
        put_kv(&l, "co_node", fl->node);
        put_kv(&l, "co_index", fl->index);
        put_kv(&l, "co_value", fl->value);
        put_kv(&l, "co_syncs", c->syncs);
        put_kv(&l, "co_rpdos", c->rpdos);
        put_kv(&l, "co_tpdos", c->tpdos);
        put_kv(&l, "co_sdo_requests", c->sdo_requests);
        put_kv(&l, "co_heartbeats", c->heartbeats);
        put_kv(&l, "co_fault_events", c->fault_events);
        put_kv(&l, "co_faults", co_master_faults(&s->co));
    }
    put_s(&l, " end=1");
    rec_end(&l);
}

#if PIL_METER
/* One part's M line: "M mcu_<name>=clocks mcu_<name>_visits=n". */
static void meter_line(line_t *l, const char *name, uint64_t clocks, uint32_t visits)
{
    put_s(l, "M mcu_");
    put_s(l, name);
    put_s(l, "=");
    put_dec(l, clocks);
    put_s(l, " mcu_");
    put_s(l, name);
    put_s(l, "_visits=");
    put_dec(l, visits);
    rec_end(l);
}

/* The M lines (meter.h); the span ends here, after the last period. */
static void meter_report(pil_t *s)
{
    meter_span_t sp;
    line_t l;
    l.n = 0u;
    meter_stop(&s->meter, &sp);
    put_s(&l, "M");
    put_kv(&l, "mcu_periods", s->cycles);
    put_kv(&l, "mcu_whole", sp.whole);
    put_kv(&l, "mcu_sleeps", sp.sleeps);
    put_kv(&l, "mcu_cal_clocks", s->meter.cal_clocks);
    put_kv(&l, "mcu_cal_marks", METER_CAL_MARKS);
    rec_end(&l);
    for (unsigned p = 0u; p < (unsigned)meter_n_parts; ++p) {
        meter_line(&l, meter_part_name((meter_part_t)p), s->meter.clocks[p], s->meter.visits[p]);
    }
    for (unsigned k = 0u; k < board_isr_n; ++k) {
        meter_line(&l, meter_isr_name(k), sp.isr[k], sp.isr_entries[k]);
    }
}
#endif

/* Options, configuration and init. noinline: its frame (the configuration, app_config_t, and the
 * command line: most of the start-up's stack) is released before the loop runs, so the stack
 * peak is the larger of the two chains, not their sum. 1 when the application initialised. */
static __attribute__((noinline)) int setup(pil_t *s)
{
    char cmd[128];
    app_config_t cfg;
    (void)board_cmdline(cmd, sizeof cmd);
    pil_config_get(&cfg, &s->port);
    s->lockstep = strstr(cmd, "mode=systick") == NULL;
    s->canopen = strstr(cmd, "profile=canopen") != NULL;
    s->n_periods = opt_u32(cmd, "periods", s->port.n_periods);
    s->watchdog = opt_u32(cmd, "watchdog", s->port.watchdog_periods > 0u ? s->port.watchdog_periods
                                                                          : CYCLE_WATCHDOG_DEFAULT);
    s->bus_open = 1u;
    s->clk_min = UINT32_MAX;
    meter_init(METER(s));
    {
        const uint32_t a = board_stamp();
        s->clk_overhead = board_stamp_clocks(a, board_stamp());
    }
    const int init_ok = app_init(&s->app, &cfg) == app_ok;
    const cycle_cfg_t cc = {s->watchdog, 0u}; /* CAN freshness: the receiver numbers states */
    cycle_init(&s->cyc, &cc);
    slcan_rx_init(&s->slcan);
    can_codec_cmd_tx_init(&s->cmd_tx);
    (void)can_codec_state_rx_init(&s->state_rx, CAN_CODEC_MAX_DELTA_DEFAULT);
    s->fd = (uint8_t)(cfg.n_joints != APP_N_JOINTS);
    if (s->fd &&
        (!PIL_FD || can_fd_cmd_tx_init(&s->fd_cmd_tx, cfg.n_joints, CAN_CODEC_E2E_DEFAULT) != 0 ||
         can_fd_state_rx_init(&s->fd_state_rx, cfg.n_joints, CAN_CODEC_E2E_DEFAULT,
                              CAN_CODEC_MAX_DELTA_DEFAULT) != 0)) {
        return 0;
    }
    s->watchdog = s->cyc.cfg.watchdog_periods;
    if (s->canopen) {
        if (cfg.n_joints != APP_N_JOINTS) {
            return 0; /* two CiA 402 drives */
        }
        co_master_cfg_t mc;
        const co_master_io_t io = {co_send, s};
        co_master_cfg_default(&mc);
        mc.n_drives = 2u;
        mc.node[0] = 1u;
        mc.node[1] = 2u;
        /* the heartbeats cross clocks here: the image's is QEMU's virtual time (-icount), the
         * drives' the host's; 2 s each way instead of 50 ms (a lost peer is still caught) */
        mc.drive_hb_consumer_ms = 2000u;
        mc.drive_hb_timeout_ms = 2000u;
        {
            const uint32_t rated_nm = opt_u32(cmd, "rated_nm", mc.rated_torque_mnm / 1000u);
            mc.rated_torque_mnm = rated_nm <= 100000u ? rated_nm * 1000u : 0u; /* 0: refused */
        }
        if (!s->lockstep || co_master_init(&s->co, &mc, &io) != 0) {
            return 0; /* the CANopen master runs in lockstep only */
        }
        co_master_start(&s->co, co_now_us());
    }
    return init_ok;
}

int main(void)
{
    pil_t *s = &g;
    board_init();
    const int init_ok = setup(s);
    banner(s);
    int status = 1;
    if (init_ok && wait_first_state(s) == 0) {
        status = s->lockstep ? loop_lockstep(s) : loop_systick(s);
    }
#if PIL_METER
    meter_report(s);
#endif
    board_tx_flush();
    summary(s, status);
    return status;
}
