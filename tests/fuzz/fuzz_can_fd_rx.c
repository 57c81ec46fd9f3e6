/*
 * tests/fuzz/fuzz_can_fd_rx.c - libFuzzer target: received CAN FD frames -> the decoders of
 * msgs/can_fd_codec.h (the plant's command receiver and the controller's state receiver of one
 * joint count, E2E Profile 1 or 2).
 *
 * Input: [count sel u8][profile u8][max_delta u8][rx_ns u64], then frames until the input ends:
 *   [id sel u8][len u8][data 64 bytes][dt_us u16]
 * count sel picks 1, 3 or 4 joints; id sel with bit 7 set picks one of the nine FD ids (bits 0..3
 * mod 9: commands, states, the camera's states), otherwise the id is 0xC0 + (id sel & 0x3F)
 * (every count's ids and their neighbours).
 * len is used raw (0..255: malformed when above 64 or not the frame's length). The receive time
 * advances by dt_us per frame. Every frame is fed to both receivers.
 *
 * Invariants (abort on violation):
 *   - not_ours exactly for ids that are no FD frame of the receiver's direction, or of another
 *     count with a CRC (computed here bit by bit, independently of e2e.c) that does not match
 *     at that count's length; other_count exactly for the other counts' ids with a matching CRC;
 *     neither touches the E2E counts;
 *   - for the receiver's own id: the status equals that of a shadow e2e_rx_t fed this file's CRC
 *     verdict (wrong_crc whatever the counter for a wrong length), complete iff it is usable;
 *   - a completed command: n_joints the count, mode <= 3, flags <= 3, u exactly the float nearest
 *     the int24 of the frame times the DBC's 0.001 (rounded once: fuzz_dec_u), the joints beyond the count 0, t_send_ns <= rx_ns and
 *     within 65.536 ms of it (the 16-bit stamp's reach), the seq the frame's;
 *   - a completed state: n_joints the count, status <= 0xFF, the Gray words the frame's, the
 *     joints beyond the count 0, t_cmd_rx_ns <= t_send_ns <= rx_ns;
 *   - the camera's states (STATE_V<n>, 0xD8 + n: the joints from byte 39): complete iff usable and
 *     the image one a sender of ours sends (this file's reading of can_fd_codec.h's rules:
 *     n_points <= 4, a status <= 2 on the points, 0 and no coordinates beyond them, coordinates
 *     only on ok points), then the image the frame's: statuses, frame, each coordinate exactly
 *     its int16 times 2^-15; a plain state delivers no image.
 */
#include <string.h>

#include "msgs/can_fd_codec.h"
#include "msgs/e2e.h"
#include "tests/fuzz/fuzz_common.h"

static const unsigned counts[3] = {1u, 3u, 4u};
static const uint32_t fd_ids[9] = {0xC1u, 0xC3u, 0xC4u, 0xD1u, 0xD3u, 0xD4u, 0xD9u, 0xDBu, 0xDCu};
static const unsigned cmd_len[5] = {0u, 12u, 0u, 20u, 24u};   /* msgs/robot_fd.dbc */
static const unsigned state_len[5] = {0u, 24u, 0u, 32u, 48u};
static const unsigned image_len[5] = {0u, 48u, 0u, 64u, 64u};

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

/* This file's CRC verdict of a frame of id at length len (docs/wire.md: Profile 2 CRC-8H2F over
 * bytes 1..len-1 then the id's low byte; Profile 1 J1850 over id low, id high, bytes 1..). */
static int ref_crc_ok(int p1, uint32_t id, const uint8_t *data, unsigned frame_len, unsigned len)
{
    uint8_t buf[CAN_FD_MAX_LEN + 2u];
    if (frame_len != len || len < 2u) {
        return 0;
    }
    if (p1) {
        buf[0] = (uint8_t)(id & 0xFFu);
        buf[1] = (uint8_t)(id >> 8);
        memcpy(&buf[2], &data[1], len - 1u);
        return ref_crc8(buf, len + 1u, 0x1Du) == data[0];
    }
    memcpy(buf, &data[1], len - 1u);
    buf[len - 1u] = (uint8_t)(id & 0xFFu);
    return ref_crc8(buf, len, 0x2Fu) == data[0];
}

static int32_t int24_at(const uint8_t *d)
{
    const uint32_t v = (uint32_t)d[0] | (uint32_t)d[1] << 8 | (uint32_t)d[2] << 16;
    return v >= 0x800000u ? (int32_t)v - 0x1000000 : (int32_t)v;
}

static uint32_t e2e_sum(const e2e_rx_t *rx)
{
    uint32_t s = 0u;
    for (unsigned k = 0u; k < (unsigned)E2E_STATUS_COUNT; k++) {
        s += rx->count[k];
    }
    return s;
}

/* The id's count in its direction (base 0xC0 commands, 0xD0 states), 0 if none. */
static unsigned count_in(uint32_t id, uint32_t base)
{
    const uint32_t n = id - base;
    return id >= base && (n == 1u || n == 3u || n == 4u) ? (unsigned)n : 0u;
}

static void check_cmd(can_fd_rx_t *rx, e2e_rx_t *shadow, int p1, const can_fd_frame_t *f,
                      uint64_t rx_ns)
{
    const unsigned n = rx->n_joints, other = count_in(f->id, 0xC0u);
    const uint32_t before = e2e_sum(&rx->e2e);
    wire_cmd_t out;
    e2e_status_t st = e2e_status_ok;
    const can_codec_result_t r = can_fd_cmd_put(rx, f, rx_ns, &out, &st);
    if (other == 0u || (other != n && !ref_crc_ok(p1, f->id, f->data, f->len, cmd_len[other]))) {
        FUZZ_CHECK(r == can_codec_not_ours && e2e_sum(&rx->e2e) == before, "cmd not ours");
        return;
    }
    if (other != n) {
        FUZZ_CHECK(r == can_codec_other_count && e2e_sum(&rx->e2e) == before, "cmd other count");
        return;
    }
    {
        const int ok = ref_crc_ok(p1, f->id, f->data, f->len, cmd_len[n]);
        const e2e_status_t want = e2e_rx_update(shadow, ok, ok ? (uint8_t)(f->data[1] & 0x0Fu) : 0u);
        FUZZ_CHECK(st == want, "cmd status equals the shadow's");
        FUZZ_CHECK((r == can_codec_complete) == (e2e_status_usable(want) != 0), "cmd complete iff usable");
    }
    if (r == can_codec_complete) {
        unsigned j;
        const uint32_t seq = (uint32_t)f->data[2] | (uint32_t)f->data[3] << 8 |
                             (uint32_t)f->data[4] << 16 | (uint32_t)f->data[5] << 24;
        FUZZ_CHECK(out.n_joints == n && out.flags <= 3u && out.seq == seq, "cmd header");
        FUZZ_CHECK(out.t_send_ns <= rx_ns && rx_ns - out.t_send_ns < 65536000u, "cmd stamp reach");
        for (j = 0u; j < WIRE_MAX_JOINTS; j++) {
            if (j < n) {
                const float want = fuzz_dec_u(int24_at(&f->data[9u + 4u * j]));
                FUZZ_CHECK(out.mode[j] <= 3u, "cmd mode");
                FUZZ_CHECK(memcmp(&out.u[j], &want, sizeof want) == 0, "cmd u exact");
            } else {
                FUZZ_CHECK(out.mode[j] == 0u && !(out.u[j] > 0.0f || out.u[j] < 0.0f), "cmd rest 0");
            }
        }
    }
}

static int16_t s16_at(const uint8_t *d)
{
    const unsigned v = (unsigned)d[0] | (unsigned)d[1] << 8;
    return (int16_t)(v >= 0x8000u ? (int)v - 0x10000 : (int)v);
}

/* The image bytes 17..38 of a camera frame: 1 when a sender of ours could have sent them. */
static int ref_image_ok(const uint8_t *d)
{
    const unsigned np = d[17] & 0x07u;
    unsigned i;
    if (np > 4u) {
        return 0;
    }
    for (i = 0u; i < 4u; i++) {
        const unsigned st = (d[18] >> (2u * i)) & 0x03u;
        const int has_xy = s16_at(&d[23u + 4u * i]) != 0 || s16_at(&d[25u + 4u * i]) != 0;
        if ((i < np && st > 2u) || (i >= np && st != 0u) || ((i >= np || st != 0u) && has_xy)) {
            return 0;
        }
    }
    return 1;
}

static void check_image(const wire_state_t *out, const uint8_t *d, int camera)
{
    unsigned i;
    if (!camera) {
        FUZZ_CHECK(out->img.n_points == 0u && out->img.frame == 0u, "plain state: no image");
        return;
    }
    FUZZ_CHECK(out->img.n_points == (d[17] & 0x07u), "image points");
    FUZZ_CHECK(out->img.frame == ((uint32_t)d[19] | (uint32_t)d[20] << 8 | (uint32_t)d[21] << 16 |
                                  (uint32_t)d[22] << 24), "image frame");
    for (i = 0u; i < 4u; i++) {
        const float x = (float)s16_at(&d[23u + 4u * i]) / 32768.0f;
        const float y = (float)s16_at(&d[25u + 4u * i]) / 32768.0f;
        FUZZ_CHECK(out->img.pt_status[i] == ((d[18] >> (2u * i)) & 0x03u), "image status");
        FUZZ_CHECK(memcmp(&out->img.xy[i][0], &x, sizeof x) == 0 &&
                   memcmp(&out->img.xy[i][1], &y, sizeof y) == 0, "image xy exact");
    }
}

static void check_state(can_fd_rx_t *rx, e2e_rx_t *shadow, int p1, const can_fd_frame_t *f,
                        uint64_t rx_ns)
{
    const unsigned n = rx->n_joints, cam = count_in(f->id, 0xD8u);
    const unsigned other = cam != 0u ? cam : count_in(f->id, 0xD0u);
    const unsigned *const lens = cam != 0u ? image_len : state_len;
    const unsigned at = cam != 0u ? 39u : 17u;
    const uint32_t before = e2e_sum(&rx->e2e);
    wire_state_t out;
    e2e_status_t st = e2e_status_ok;
    const can_codec_result_t r = can_fd_state_put(rx, f, rx_ns, &out, &st);
    if (other == 0u || (other != n && !ref_crc_ok(p1, f->id, f->data, f->len, lens[other]))) {
        FUZZ_CHECK(r == can_codec_not_ours && e2e_sum(&rx->e2e) == before, "state not ours");
        return;
    }
    if (other != n) {
        FUZZ_CHECK(r == can_codec_other_count && e2e_sum(&rx->e2e) == before, "state other count");
        return;
    }
    {
        const int ok = ref_crc_ok(p1, f->id, f->data, f->len, lens[n]);
        const e2e_status_t want = e2e_rx_update(shadow, ok, ok ? (uint8_t)(f->data[1] & 0x0Fu) : 0u);
        FUZZ_CHECK(st == want, "state status equals the shadow's");
        FUZZ_CHECK((r == can_codec_complete) ==
                       (e2e_status_usable(want) != 0 && (cam == 0u || ref_image_ok(f->data))),
                   "state complete iff usable (and its image ours)");
    }
    if (r == can_codec_complete) {
        unsigned j;
        FUZZ_CHECK(out.n_joints == n && out.status <= 0xFFu, "state header");
        FUZZ_CHECK(out.t_cmd_rx_ns <= out.t_send_ns && out.t_send_ns <= rx_ns, "state stamps");
        for (j = 0u; j < WIRE_MAX_JOINTS; j++) {
            const uint16_t g = (uint16_t)(f->data[at + 4u * j] | f->data[at + 1u + 4u * j] << 8);
            FUZZ_CHECK(j < n ? out.enc_gray[j] == g : (out.enc_gray[j] == 0u && out.enc_incr_counts[j] == 0),
                       "state joints");
        }
        check_image(&out, f->data, cam != 0u);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_in_t in = {data, size};
    const unsigned n = counts[fuzz_u8(&in) % 3u];
    const int p1 = (fuzz_u8(&in) & 1u) != 0u;
    const e2e_profile_t profile = p1 ? e2e_profile_01 : e2e_profile_02;
    const uint8_t max_delta = (uint8_t)(1u + fuzz_u8(&in) % 14u);
    uint64_t rx_ns = (uint64_t)fuzz_u32(&in) | (uint64_t)fuzz_u32(&in) << 32;
    can_fd_rx_t cr, sr;
    e2e_rx_t cshadow, sshadow;
    FUZZ_CHECK(can_fd_cmd_rx_init(&cr, n, profile, max_delta) == 0, "cmd init");
    FUZZ_CHECK(can_fd_state_rx_init(&sr, n, profile, max_delta) == 0, "state init");
    (void)e2e_rx_init_profile(&cshadow, profile, (uint16_t)can_fd_cmd_id(n), max_delta);
    (void)e2e_rx_init_profile(&sshadow, profile, (uint16_t)can_fd_state_id(n), max_delta);
    rx_ns = rx_ns >> 2; /* room to advance without wrapping */
    while (in.n > 0u) {
        can_fd_frame_t f;
        const uint8_t sel = fuzz_u8(&in);
        unsigned k;
        memset(&f, 0, sizeof f);
        f.id = (sel & 0x80u) != 0u ? fd_ids[(sel & 0x0Fu) % 9u] : 0xC0u + (sel & 0x3Fu);
        f.len = fuzz_u8(&in);
        for (k = 0u; k < CAN_FD_MAX_LEN; k++) {
            f.data[k] = fuzz_u8(&in);
        }
        rx_ns += (uint64_t)fuzz_u16(&in) * 1000u;
        check_cmd(&cr, &cshadow, p1, &f, rx_ns);
        check_state(&sr, &sshadow, p1, &f, rx_ns);
    }
    return 0;
}
