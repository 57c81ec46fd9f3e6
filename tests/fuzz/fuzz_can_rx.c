/*
 * tests/fuzz/fuzz_can_rx.c - libFuzzer target: received CAN frames -> msgs/can_codec.h decoders
 * (both the plant's command receiver and the controller's state receiver, E2E Profile 2 as the
 * codec's default) and the E2E Profile 1 and 2 checks of msgs/e2e.h.
 *
 * Input: [rx_ns u64][max_delta u8][seq_ref u8 + u32], then frames until the input ends:
 *   [id sel u16][dlc u8][data 8 bytes][dt_us u16]
 * id sel with bit 15 set picks one of the six frame ids of msgs/robot.dbc (bits 0..2), otherwise
 * bits 0..10 are the raw 11-bit id. dlc is used raw (0..255, a malformed frame). The receive time
 * advances by dt_us per frame. Every frame is fed to both receivers.
 *
 * Invariants (abort on violation):
 *   - not_ours exactly for ids outside the receiver's set (taken from the DBC's CAN_CODEC_ID
 *     layout), and then the receiver state is byte-identical;
 *   - a frame whose Profile 2 CRC-8H2F (computed here bit by bit, independently of e2e.c) does
 *     not match, or whose dlc is outside 2..8, is rejected by the codecs with wrong_crc; the
 *     Profile 1 check alone says wrong_crc iff this file's CRC-8 J1850 does not match or the
 *     counter is 15, the Profile 2 check alone iff its CRC-8H2F does not match; a frame
 *     with a dlc other than 8 is never accepted; the E2E status equals that of a shadow e2e_rx_t
 *     fed this file's own CRC verdict (a completing frame reports the worst status of its
 *     message's frames, so there it is at least as severe), and a frame is accepted iff that
 *     status is usable;
 *   - err.rejected / err.complete count exactly the rejected / completed results;
 *   - a completed command: mode <= 3, flags <= 3, each u is exactly the float nearest raw / 1000
 *     (strtof of its decimal text, rounded once: can_codec_raw_to_u) of the
 *     int24 of that joint's last accepted frame (so finite and |u| <= 8388.608), seq mod 2^16 and
 *     the 16-bit send stamp equal the frames', t_send_ns <= rx_ns and rx_ns - t_send_ns < 65.536 ms
 *     (the documented reach of the 16-bit stamp), t_send_ns a whole microsecond;
 *   - a completed state: status <= 0xFF, the Gray words, forces, incremental/wheel counts mod 2^16
 *     and cmd_seq mod 2^16 equal the fields of the accepted frames, t_cmd_rx_ns <= t_send_ns <= rx_ns,
 *     and successive incremental counts differ by at most 32768 (nearest unwrapping) unless
 *     saturated at the int32 limits;
 *   - e2e_p01_check and e2e_p02_check on an exact-length heap copy of the data never read past
 *     it (ASan).
 */
#include <string.h>

#include "msgs/can_codec.h"
#include "msgs/e2e.h"
#include "tests/fuzz/fuzz_common.h"

static const uint32_t known_ids[6] = {
    CAN_CODEC_ID(1u, CAN_CODEC_CMD_CMD), CAN_CODEC_ID(2u, CAN_CODEC_CMD_CMD),
    CAN_CODEC_ID(1u, CAN_CODEC_CMD_ENC), CAN_CODEC_ID(2u, CAN_CODEC_CMD_ENC),
    CAN_CODEC_ID(1u, CAN_CODEC_CMD_AUX), CAN_CODEC_ID(2u, CAN_CODEC_CMD_AUX)};

/* CRC-8 (poly: 0x1D SAE J1850, 0x2F AUTOSAR 8H2F; init 0xFF, xor-out 0xFF), one bit at a time. */
static uint8_t ref_crc8(const uint8_t *d, size_t n, unsigned poly)
{
    unsigned crc = 0xFFu;
    size_t i;
    int b;
    for (i = 0u; i < n; i++) {
        crc ^= d[i];
        for (b = 0; b < 8; b++) {
            crc = (crc & 0x80u) != 0u ? ((crc << 1) ^ poly) & 0xFFu : (crc << 1) & 0xFFu;
        }
    }
    return (uint8_t)(crc ^ 0xFFu);
}

/* Profile 1 CRC verdict of this file: dlc 2..8, CRC over (id lo, id hi, data[1..dlc-1]). */
static int ref_p01_crc_ok(uint32_t id, const uint8_t *data, unsigned dlc)
{
    uint8_t buf[10];
    if (dlc < 2u || dlc > 8u) {
        return 0;
    }
    buf[0] = (uint8_t)(id & 0xFFu);
    buf[1] = (uint8_t)((id >> 8) & 0xFFu);
    memcpy(buf + 2, data + 1, dlc - 1u);
    return ref_crc8(buf, dlc + 1u, 0x1Du) == data[0];
}

/* Profile 2 CRC verdict of this file: dlc 2..8, CRC over (data[1..dlc-1], id lo). */
static int ref_p02_crc_ok(uint32_t id, const uint8_t *data, unsigned dlc)
{
    uint8_t buf[8];
    if (dlc < 2u || dlc > 8u) {
        return 0;
    }
    memcpy(buf, data + 1, dlc - 1u);
    buf[dlc - 1u] = (uint8_t)(id & 0xFFu);
    return ref_crc8(buf, dlc, 0x2Fu) == data[0];
}

static uint16_t le16(const uint8_t *p)
{
    return (uint16_t)((unsigned)p[0] | ((unsigned)p[1] << 8));
}
static int32_t s16(uint16_t u)
{
    return u >= 0x8000u ? (int32_t)u - 65536 : (int32_t)u;
}
static int32_t s24(const uint8_t *p)
{
    const uint32_t u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16);
    return u >= 0x800000u ? (int32_t)u - 16777216 : (int32_t)u;
}

static uint32_t f32_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

typedef struct {
    can_codec_cmd_rx_t cmd;
    can_codec_state_rx_t state;
    e2e_rx_t shadow[6];
    uint32_t cmd_rej, cmd_done, st_rej, st_done;
    uint8_t last[6][8]; /* data of the last accepted frame per id */
    int have_state;
    wire_state_t prev_state;
} ctx_t;

/* Severity of the usable statuses: a completed message reports the worst of its frames. */
static int rank(e2e_status_t st)
{
    return st == e2e_status_ok ? 0 : (st == e2e_status_initial ? 1 : 2);
}

static int id_index(uint32_t id)
{
    int k;
    for (k = 0; k < 6; k++) {
        if (known_ids[k] == id) {
            return k;
        }
    }
    return -1;
}

static void check_cmd(const ctx_t *c, const wire_cmd_t *o, uint64_t rx_ns)
{
    const uint8_t *f0 = c->last[0];
    const uint8_t *f1 = c->last[1];
    const unsigned stamp = (unsigned)f0[7] | ((unsigned)f1[7] << 8);
    unsigned j;
    for (j = 0u; j < 2u; j++) {
        const uint8_t *f = c->last[j];
        FUZZ_CHECK(o->mode[j] <= 3u, "mode is a wire_mode_t");
        FUZZ_CHECK(o->mode[j] == ((f[1] >> 4) & 3u), "mode from bits 12..13");
        FUZZ_CHECK(f32_bits(o->u[j]) == f32_bits(fuzz_dec_u(s24(f + 4))), "u = raw int24 / 1000, rounded once");
        FUZZ_CHECK(o->u[j] <= 8388.608f && o->u[j] >= -8388.608f, "|u| within the DBC range");
    }
    FUZZ_CHECK(o->flags <= 3u, "flags within WIRE_CMD_FLAGS_MASK");
    FUZZ_CHECK(o->flags == (((f0[1] >> 6) | (f1[1] >> 6)) & 3u), "flags are the OR of both frames");
    FUZZ_CHECK((o->seq & 0xFFFFu) == le16(f0 + 2) && le16(f0 + 2) == le16(f1 + 2), "seq mod 2^16");
    FUZZ_CHECK(o->t_send_ns % 1000u == 0u, "t_send on a whole microsecond");
    if (rx_ns >= 65536000u) {
        FUZZ_CHECK(((o->t_send_ns / 1000u) & 0xFFFFu) == stamp, "16-bit send stamp kept");
    }
    FUZZ_CHECK(o->t_send_ns <= rx_ns && rx_ns - o->t_send_ns < 65536000u + 1000u,
               "send time within the 16-bit stamp's reach before rx");
}

static void check_state(ctx_t *c, const wire_state_t *o, uint64_t rx_ns)
{
    unsigned j;
    FUZZ_CHECK(o->status <= 0xFFu, "status: 8 bits travel");
    FUZZ_CHECK(o->status == (((unsigned)c->last[2][1] >> 4) | (((unsigned)c->last[3][1] >> 4) << 4)),
               "status nibbles of both ENC frames");
    FUZZ_CHECK((o->cmd_seq & 0xFFFFu) == le16(c->last[2] + 2) && le16(c->last[2] + 2) == le16(c->last[3] + 2),
               "cmd_seq mod 2^16 of the ENC frames");
    FUZZ_CHECK(((unsigned)c->last[4][1] >> 4) == (o->cmd_seq & 0xFu) &&
                   ((unsigned)c->last[5][1] >> 4) == (o->cmd_seq & 0xFu),
               "AUX frames carry the same cmd_seq low nibble");
    for (j = 0u; j < 2u; j++) {
        FUZZ_CHECK(o->enc_gray[j] == le16(c->last[2 + j] + 4), "Gray word as sent");
        FUZZ_CHECK(o->force_raw[j] == (int16_t)s16(le16(c->last[4 + j] + 4)), "force as sent");
        FUZZ_CHECK(((uint32_t)o->enc_incr_counts[j] & 0xFFFFu) == le16(c->last[2 + j] + 6) ||
                       o->enc_incr_counts[j] == INT32_MAX || o->enc_incr_counts[j] == INT32_MIN,
                   "incremental counts mod 2^16 (or saturated)");
        FUZZ_CHECK(((uint32_t)o->wheel_counts[j] & 0xFFFFu) == le16(c->last[4 + j] + 2) ||
                       o->wheel_counts[j] == INT32_MAX || o->wheel_counts[j] == INT32_MIN,
                   "wheel counts mod 2^16 (or saturated)");
        if (c->have_state) {
            const int64_t d = (int64_t)o->enc_incr_counts[j] - (int64_t)c->prev_state.enc_incr_counts[j];
            FUZZ_CHECK((d <= 32768 && d >= -32768) || o->enc_incr_counts[j] == INT32_MAX ||
                           o->enc_incr_counts[j] == INT32_MIN,
                       "incremental counts unwrapped to the nearest value");
        }
    }
    FUZZ_CHECK(o->t_cmd_rx_ns <= o->t_send_ns && o->t_send_ns <= rx_ns, "t_cmd_rx <= t_send <= rx");
    c->prev_state = *o;
    c->have_state = 1;
}

static void feed(ctx_t *c, const can_codec_frame_t *fr, uint64_t rx_ns)
{
    const int k = id_index(fr->id);
    const int crc_ok = ref_p02_crc_ok(fr->id, fr->data, fr->dlc);
    e2e_status_t want = e2e_status_wrong_crc;
    e2e_status_t st = (e2e_status_t)99;
    can_codec_result_t r;
    wire_cmd_t oc;
    wire_state_t os;

    /* the E2E check alone, on a heap copy of exactly the bytes a frame of this dlc carries */
    {
        const size_t n = fr->dlc <= 8u ? fr->dlc : 8u;
        uint8_t *h = malloc(n > 0u ? n : 1u);
        e2e_rx_t rx;
        FUZZ_CHECK(h != NULL, "malloc");
        memcpy(h, fr->data, n);
        (void)e2e_rx_init(&rx, (uint16_t)fr->id, 14u);
        st = e2e_p01_check(&rx, h, fr->dlc);
        FUZZ_CHECK((st == e2e_status_wrong_crc) ==
                       !(ref_p01_crc_ok(fr->id, fr->data, fr->dlc) && (fr->data[1] & 0xFu) != 15u),
                   "e2e_p01_check: wrong_crc iff this file's CRC/counter verdict fails");
        (void)e2e_rx_init_profile(&rx, e2e_profile_02, (uint16_t)fr->id, 15u);
        st = e2e_p02_check(&rx, h, fr->dlc);
        FUZZ_CHECK((st == e2e_status_wrong_crc) == !crc_ok,
                   "e2e_p02_check: wrong_crc iff this file's CRC verdict fails");
        free(h);
    }

    if (k >= 0) {
        want = e2e_rx_update(&c->shadow[k], crc_ok, (uint8_t)(fr->data[1] & 0xFu));
    }

    {
        can_codec_cmd_rx_t before = c->cmd;
        st = (e2e_status_t)99;
        r = can_codec_cmd_put(&c->cmd, fr, rx_ns, &oc, &st);
        if (k != 0 && k != 1) {
            FUZZ_CHECK(r == can_codec_not_ours, "cmd rx: foreign id is not_ours");
            FUZZ_CHECK(memcmp(&before, &c->cmd, sizeof before) == 0, "cmd rx: not_ours changes nothing");
        } else {
            FUZZ_CHECK(r != can_codec_not_ours, "cmd rx: its own id is decoded");
            FUZZ_CHECK(st == want || (r == can_codec_complete && rank(st) >= rank(want)),
                       "cmd rx: E2E status as the shadow receiver (complete: the worst of its frames)");
            if (fr->dlc != 8u || !e2e_status_usable(want)) {
                FUZZ_CHECK(r == can_codec_rejected, "cmd rx: bad dlc or unusable E2E -> rejected");
                c->cmd_rej++;
            } else {
                memcpy(c->last[k], fr->data, 8u);
                if (r == can_codec_complete) {
                    c->cmd_done++;
                    FUZZ_CHECK(e2e_status_usable(st), "cmd rx: complete status usable");
                    check_cmd(c, &oc, rx_ns);
                } else {
                    FUZZ_CHECK(r == can_codec_incomplete, "cmd rx: accepted -> incomplete or complete");
                }
            }
        }
        FUZZ_CHECK(c->cmd.err.rejected == c->cmd_rej && c->cmd.err.complete == c->cmd_done,
                   "cmd rx: err counters count the results");
    }
    {
        can_codec_state_rx_t before = c->state;
        st = (e2e_status_t)99;
        r = can_codec_state_put(&c->state, fr, rx_ns, &os, &st);
        if (k < 2) {
            FUZZ_CHECK(r == can_codec_not_ours, "state rx: foreign id is not_ours");
            FUZZ_CHECK(memcmp(&before, &c->state, sizeof before) == 0, "state rx: not_ours changes nothing");
        } else {
            FUZZ_CHECK(r != can_codec_not_ours, "state rx: its own id is decoded");
            FUZZ_CHECK(st == want || (r == can_codec_complete && rank(st) >= rank(want)),
                       "state rx: E2E status as the shadow receiver (complete: the worst of its frames)");
            if (fr->dlc != 8u || !e2e_status_usable(want)) {
                FUZZ_CHECK(r == can_codec_rejected, "state rx: bad dlc or unusable E2E -> rejected");
                c->st_rej++;
            } else {
                memcpy(c->last[k], fr->data, 8u);
                if (r == can_codec_complete) {
                    c->st_done++;
                    FUZZ_CHECK(e2e_status_usable(st), "state rx: complete status usable");
                    check_state(c, &os, rx_ns);
                } else {
                    FUZZ_CHECK(r == can_codec_incomplete, "state rx: accepted -> incomplete or complete");
                }
            }
        }
        FUZZ_CHECK(c->state.err.rejected == c->st_rej && c->state.err.complete == c->st_done,
                   "state rx: err counters count the results");
    }
    FUZZ_CHECK(can_codec_is_cmd_id(fr->id) == (k == 0 || k == 1), "is_cmd_id");
    FUZZ_CHECK(can_codec_is_state_id(fr->id) == (k >= 2), "is_state_id");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static ctx_t c; /* large; zeroed below on every input */
    fuzz_in_t in;
    uint64_t rx_ns;
    uint8_t max_delta;
    int k;
    FUZZ_SELFTEST(data, size);
    memset(&c, 0, sizeof c);
    in.p = data;
    in.n = size;
    rx_ns = fuzz_u64(&in) >> 1; /* < 2^63: room for the per-frame steps below */
    max_delta = fuzz_u8(&in);
    {
        const int want_ok = max_delta >= 1u && max_delta <= 15u; /* Profile 2: counter mod 16 */
        FUZZ_CHECK((can_codec_cmd_rx_init(&c.cmd, max_delta) == 0) == want_ok, "cmd rx init range");
        FUZZ_CHECK((can_codec_state_rx_init(&c.state, max_delta) == 0) == want_ok, "state rx init range");
        for (k = 0; k < 6; k++) {
            (void)e2e_rx_init_profile(&c.shadow[k], e2e_profile_02, (uint16_t)known_ids[k], max_delta);
        }
    }
    if ((fuzz_u8(&in) & 1u) != 0u) {
        can_codec_state_rx_set_cmd_seq_ref(&c.state, fuzz_u32(&in));
    } else {
        (void)fuzz_u32(&in);
    }
    while (in.n > 0u) {
        can_codec_frame_t fr;
        const uint16_t sel = fuzz_u16(&in);
        unsigned i;
        fr.id = (sel & 0x8000u) != 0u ? known_ids[(sel & 7u) % 6u] : (uint32_t)(sel & 0x7FFu);
        fr.dlc = fuzz_u8(&in);
        for (i = 0u; i < 8u; i++) {
            fr.data[i] = fuzz_u8(&in);
        }
        rx_ns += (uint64_t)fuzz_u16(&in) * 1000u;
        feed(&c, &fr, rx_ns);
    }
    return 0;
}
