/*
 * tests/msgs/test_can_fd_image.c - the camera's image (wire_state_t.img) in the CAN FD state
 * frames: STATE_V<n> and STATE_AV<n> (msgs/can_fd_codec.h, msgs/robot_fd.dbc).
 *
 * The layout pinned by hand from the DBC's bit positions, the CRC recomputed from its definition
 * (CRC-8H2F over bytes 1..len-1 then the data id, the frame's id), round trips of every count with
 * the bound derived below, statuses and frame numbers exact, what the frame cannot carry sent as
 * outside and counted, malformed and short frames refused and counted, the authenticated variant,
 * and a mixed stream of frames with and without an image from one sender.
 *
 * The bound of a coordinate's round trip: the codec sends round(x 2^15) (ties away from zero) and
 * the receiver takes raw 2^-15. x 2^15 and raw 2^-15 are exact in float (a power of two, no
 * overflow or underflow for x in [-1, 1)), so the only error is the rounding's: at most half an
 * LSB, 2^-16 = 1.53e-5, with no float ulps on top. 1 - 2^-16 rounds to 2^15 and is clamped to
 * 32767: its error is then 2^-16 too.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>

#include "msgs/can_fd_codec.h"

#define HALF_LSB (1.0f / 65536.0f) /* half of the 2^-15 quantum: the bound, derived above */

static const unsigned counts[3] = {1u, 3u, 4u};

/* A toy MAC (the codec holds no cryptography: any function of the bytes does): FNV-1a, 64 bits. */
static void toy_mac(const void *key, const uint8_t *msg, size_t n, uint8_t out[CAN_FD_MAC_LEN])
{
    uint64_t h = 1469598103934665603u ^ (uint64_t)*(const uint8_t *)key;
    size_t i;
    for (i = 0u; i < n; i++) {
        h = (h ^ msg[i]) * 1099511628211u;
    }
    for (i = 0u; i < CAN_FD_MAC_LEN; i++) {
        out[i] = (uint8_t)(h >> (8u * i));
    }
}

static const uint8_t key_a = 1u, key_b = 2u;
static const can_fd_mac_t mac_a = {toy_mac, &key_a};
static const can_fd_mac_t mac_b = {toy_mac, &key_b};

static uint32_t rng = 12345u;
static float rand_xy(void) /* uniform in [-1, 1) */
{
    rng = rng * 1664525u + 1013904223u;
    return (float)(int32_t)(rng >> 8) / 8388608.0f - 1.0f;
}

static void make_state(wire_state_t *s, unsigned n, uint8_t n_points)
{
    unsigned j;
    memset(s, 0, sizeof *s);
    s->n_joints = (uint8_t)n;
    s->cmd_seq = 77u;
    s->t_send_ns = 5000000u;
    s->t_cmd_rx_ns = 4990000u;
    s->status = 0x21u;
    s->wheel_counts[0] = 11;
    s->wheel_counts[1] = -12;
    s->force_raw[0] = 300;
    s->force_raw[1] = -301;
    for (j = 0u; j < n; j++) {
        s->enc_gray[j] = (uint16_t)(0x1234u + 0x1111u * j);
        s->enc_incr_counts[j] = (int32_t)(100 * j) - 150;
    }
    s->img.n_points = n_points;
    s->img.frame = 0xA1B2C3D4u;
    for (j = 0u; j < n_points && j < WIRE_MAX_POINTS; j++) {
        s->img.pt_status[j] = WIRE_PT_OK;
        s->img.xy[j][0] = rand_xy();
        s->img.xy[j][1] = rand_xy();
    }
}

/* CRC-8H2F of Profile 2 from its definition: bytes 1..len-1, then DataIDList[counter], which for
 * our data ids (< 0x100) is the id's low byte (e2e.h). */
static uint8_t crc_h2f(const can_fd_frame_t *f, unsigned len)
{
    uint8_t buf[CAN_FD_MAX_LEN + 1u];
    memcpy(buf, &f->data[1], len - 1u);
    buf[len - 1u] = e2e_p02_data_id((uint16_t)f->id, (uint8_t)(f->data[1] & 0x0Fu));
    return e2e_crc8_h2f(buf, len);
}

/* Ids and lengths: 0xD8 + n and 0xF8 + n; the smallest CAN FD length of 39 + 4 n bytes (+ 6 of
 * MAC): 48, 64, 64 and 64 for every authenticated one; no camera frame for 2 joints (the classic
 * frames); the data ids (low bytes) differ from every other FD frame's. */
static void test_ids_and_lengths(void **state)
{
    static const unsigned plain_len[5] = {0u, 48u, 0u, 64u, 64u};
    unsigned n;
    (void)state;
    for (n = 0u; n <= 5u; n++) {
        const int has = n == 1u || n == 3u || n == 4u;
        assert_int_equal(can_fd_image_state_id(n, 0), has ? 0xD8u + n : 0u);
        assert_int_equal(can_fd_image_state_id(n, 1), has ? 0xF8u + n : 0u);
        assert_int_equal(can_fd_image_state_len(n, 0), n <= 4u ? plain_len[n] : 0u);
        assert_int_equal(can_fd_image_state_len(n, 1), has ? 64u : 0u);
        if (has) {
            assert_int_equal(can_fd_state_count_of(0xD8u + n), n);
            assert_int_equal(can_fd_auth_state_count_of(0xF8u + n), n);
            assert_int_equal(can_fd_cmd_count_of(0xD8u + n), 0u);
            assert_true(can_fd_is_image_state(0xD8u + n) && can_fd_is_image_state(0xF8u + n));
            assert_false(can_fd_is_image_state(can_fd_state_id(n)));
            assert_true(0xD8u + n != can_fd_state_id(n) && 0xD8u + n != can_fd_cmd_id(n));
        }
    }
}

/* The layout of STATE_V4, byte by byte from the DBC's bit positions (fd_dbc.py: N_POINTS at bit
 * 136, PT_STATUS_i at 144 + 2 i, FRAME at 152, X_i at 184 + 32 i, Y_i at 200 + 32 i, the joints
 * from byte 39), and its CRC. */
static void test_layout(void **state)
{
    can_fd_tx_t tx;
    can_fd_frame_t f;
    wire_state_t s;
    unsigned j;
    (void)state;
    assert_int_equal(can_fd_state_tx_init(&tx, 4u, e2e_profile_02), 0);
    make_state(&s, 4u, 3u);
    s.img.xy[0][0] = 0.5f;            /* 16384 = 0x4000 */
    s.img.xy[0][1] = -0.25f;          /* -8192 = 0xE000 */
    s.img.xy[1][0] = 3.0f / 65536.0f; /* 1.5 LSB: a tie, away from zero: 2 */
    s.img.xy[1][1] = -1.0f;           /* -32768 = 0x8000 */
    s.img.pt_status[2] = WIRE_PT_BEHIND;
    s.img.xy[2][0] = 0.0f;
    s.img.xy[2][1] = 0.0f;
    can_fd_state_encode(&tx, &s, &f);
    assert_int_equal(f.id, 0xDCu);
    assert_int_equal(f.len, 64u);
    assert_int_equal(f.data[2], 0x21u);               /* STATUS: the header as STATE_N4's */
    assert_int_equal(f.data[3] | (f.data[4] << 8), 77u);
    assert_int_equal(f.data[17], 3u);                 /* N_POINTS */
    assert_int_equal(f.data[18], WIRE_PT_BEHIND << 4); /* statuses ok, ok, behind, 0 */
    assert_int_equal(f.data[19], 0xD4u);
    assert_int_equal(f.data[22], 0xA1u);
    assert_int_equal(f.data[23], 0x00u);
    assert_int_equal(f.data[24], 0x40u);
    assert_int_equal(f.data[25], 0x00u);
    assert_int_equal(f.data[26], 0xE0u);
    assert_int_equal(f.data[27], 0x02u);
    assert_int_equal(f.data[28], 0x00u);
    assert_int_equal(f.data[29], 0x00u);
    assert_int_equal(f.data[30], 0x80u);
    for (j = 31u; j < 39u; j++) {
        assert_int_equal(f.data[j], 0u); /* the behind point and the absent fourth: no numbers */
    }
    for (j = 0u; j < 4u; j++) {
        assert_int_equal(f.data[39u + 4u * j] | (f.data[40u + 4u * j] << 8), s.enc_gray[j]);
    }
    for (j = 55u; j < 64u; j++) {
        assert_int_equal(f.data[j], 0u);
    }
    assert_int_equal(f.data[0], crc_h2f(&f, 64u));
    assert_true(can_fd_frame_crc_ok(e2e_profile_02, &f));
    assert_int_equal(tx.err.saturated + tx.err.bad_field, 0u);
}

/* Round trips of every count, plain and authenticated: statuses and frame exact, coordinates
 * within HALF_LSB (derived at the top), every other field as the same state sent without an
 * image (STATE_N / STATE_A), which is byte for byte the frame a state without points gives. */
static void round_trip(unsigned n, const can_fd_mac_t *mac)
{
    can_fd_tx_t tx, tx_plain;
    can_fd_rx_t rx, rx_plain;
    unsigned k;
    assert_int_equal(can_fd_state_tx_init_auth(&tx, n, e2e_profile_02, mac), 0);
    assert_int_equal(can_fd_state_tx_init_auth(&tx_plain, n, e2e_profile_02, mac), 0);
    assert_int_equal(can_fd_state_rx_init_auth(&rx, n, e2e_profile_02, 1u, mac), 0);
    assert_int_equal(can_fd_state_rx_init_auth(&rx_plain, n, e2e_profile_02, 1u, mac), 0);
    for (k = 0u; k < 500u; k++) {
        wire_state_t s, s0, out, out0;
        can_fd_frame_t f, f0;
        unsigned i;
        make_state(&s, n, (uint8_t)(1u + k % 4u));
        s.cmd_seq = 77u + k;
        s.img.frame = k;
        if (k % 7u == 3u) {
            s.img.pt_status[k % s.img.n_points] = (uint8_t)(1u + k % 2u);
            s.img.xy[k % s.img.n_points][0] = 0.0f;
            s.img.xy[k % s.img.n_points][1] = 0.0f;
        }
        s0 = s;
        memset(&s0.img, 0, sizeof s0.img);
        can_fd_state_encode(&tx, &s, &f);
        can_fd_state_encode(&tx_plain, &s0, &f0);
        assert_int_equal(f.id, can_fd_image_state_id(n, mac != NULL));
        assert_int_equal(f0.id, mac != NULL ? can_fd_auth_state_id(n) : can_fd_state_id(n));
        assert_int_equal(can_fd_state_put(&rx, &f, 6000000u, &out, NULL), can_codec_complete);
        assert_int_equal(can_fd_state_put(&rx_plain, &f0, 6000000u, &out0, NULL), can_codec_complete);
        assert_int_equal(out.img.n_points, s.img.n_points);
        assert_int_equal(out.img.frame, k);
        for (i = 0u; i < WIRE_MAX_POINTS; i++) {
            assert_int_equal(out.img.pt_status[i], s.img.pt_status[i]);
            assert_true(fabsf(out.img.xy[i][0] - s.img.xy[i][0]) <= HALF_LSB);
            assert_true(fabsf(out.img.xy[i][1] - s.img.xy[i][1]) <= HALF_LSB);
        }
        assert_int_equal(out0.img.n_points, 0u);
        memset(&out.img, 0, sizeof out.img);
        assert_memory_equal(&out, &out0, sizeof out);
    }
    assert_int_equal(tx.err.saturated + tx.err.bad_field + rx.err.rejected + rx.bad_mac, 0u);
    assert_int_equal(rx.e2e.count[e2e_status_ok] + rx.e2e.count[e2e_status_initial], 500u);
}

static void test_round_trip(void **state)
{
    unsigned c;
    (void)state;
    for (c = 0u; c < 3u; c++) {
        round_trip(counts[c], NULL);
        round_trip(counts[c], &mac_a);
    }
}

/* The extremes: -1 exact, 1 - 2^-15 exact, 1 - 2^-16 within HALF_LSB (clamped); 1, 1.5, NaN and
 * infinity cannot be carried: outside with 0, counted in saturated; a status 3: outside, counted in
 * bad_field; 5 points: the first 4, counted. */
static void test_what_cannot_be_carried(void **state)
{
    can_fd_tx_t tx;
    can_fd_rx_t rx;
    can_fd_frame_t f;
    wire_state_t s, out;
    (void)state;
    assert_int_equal(can_fd_state_tx_init(&tx, 4u, e2e_profile_02), 0);
    assert_int_equal(can_fd_state_rx_init(&rx, 4u, e2e_profile_02, 15u), 0);
    make_state(&s, 4u, 4u);
    s.img.xy[0][0] = -1.0f;
    s.img.xy[0][1] = 1.0f - 1.0f / 32768.0f;
    s.img.xy[1][0] = 1.0f - 1.0f / 65536.0f;
    s.img.xy[1][1] = 0.0f;
    s.img.xy[2][0] = 1.0f;
    s.img.xy[3][1] = NAN;
    can_fd_state_encode(&tx, &s, &f);
    assert_int_equal(tx.err.saturated, 2u);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_complete);
    assert_true(out.img.xy[0][0] >= -1.0f && out.img.xy[0][0] <= -1.0f);
    assert_true(out.img.xy[0][1] >= s.img.xy[0][1] && out.img.xy[0][1] <= s.img.xy[0][1]);
    assert_true(fabsf(out.img.xy[1][0] - s.img.xy[1][0]) <= HALF_LSB);
    assert_int_equal(out.img.pt_status[0], WIRE_PT_OK);
    assert_int_equal(out.img.pt_status[1], WIRE_PT_OK);
    assert_int_equal(out.img.pt_status[2], WIRE_PT_OUTSIDE);
    assert_int_equal(out.img.pt_status[3], WIRE_PT_OUTSIDE);
    assert_true(fabsf(out.img.xy[2][0]) + fabsf(out.img.xy[2][1]) + fabsf(out.img.xy[3][0]) +
                    fabsf(out.img.xy[3][1]) <= 0.0f);
    make_state(&s, 4u, 4u);
    s.img.xy[0][0] = INFINITY;
    s.img.pt_status[1] = 3u;
    can_fd_state_encode(&tx, &s, &f);
    assert_int_equal(tx.err.saturated, 3u);
    assert_int_equal(tx.err.bad_field, 1u);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_complete);
    assert_int_equal(out.img.pt_status[0], WIRE_PT_OUTSIDE);
    assert_int_equal(out.img.pt_status[1], WIRE_PT_OUTSIDE);
    make_state(&s, 4u, 4u);
    s.img.n_points = 5u;
    can_fd_state_encode(&tx, &s, &f);
    assert_int_equal(tx.err.bad_field, 2u);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_complete);
    assert_int_equal(out.img.n_points, 4u);
}

/* Re-seal f after an edit (the CRC from its definition), so that only the edit is judged. */
static void reseal(can_fd_frame_t *f)
{
    f->data[0] = crc_h2f(f, f->len);
}

/* Malformed frames, each refused and counted exactly once: short (the STATE_N4 length under the
 * STATE_V4 id), a flipped bit (CRC), and with a valid CRC an image no sender of ours sends
 * (6 points, a status 3, a status beyond n_points, a coordinate on a point behind the camera,
 * a coordinate beyond n_points). */
static void test_malformed_refused(void **state)
{
    can_fd_tx_t tx;
    can_fd_rx_t rx;
    can_fd_frame_t good, f;
    wire_state_t s, out;
    unsigned k, crc0, bad0, rej0;
    e2e_status_t st;
    (void)state;
    assert_int_equal(can_fd_state_tx_init(&tx, 4u, e2e_profile_02), 0);
    assert_int_equal(can_fd_state_rx_init(&rx, 4u, e2e_profile_02, 15u), 0);
    make_state(&s, 4u, 2u);
    s.img.pt_status[1] = WIRE_PT_BEHIND;
    s.img.xy[1][0] = 0.0f;
    s.img.xy[1][1] = 0.0f;
    for (k = 0u; k < 8u; k++) {
        can_fd_state_encode(&tx, &s, &good);
        f = good;
        crc0 = rx.e2e.count[e2e_status_wrong_crc];
        bad0 = rx.err.bad_field;
        rej0 = rx.err.rejected;
        switch (k) {
        case 0u: f.len = 48u; break;
        case 1u: f.data[30] ^= 0x10u; break;
        case 2u: f.data[17] = 6u; reseal(&f); break;
        case 3u: f.data[18] = 0x03u; reseal(&f); break;            /* point 0: status 3 */
        case 4u: f.data[18] = (uint8_t)(f.data[18] | 0x40u); reseal(&f); break; /* point 3 */
        case 5u: f.data[27] = 1u; reseal(&f); break;               /* X of point 1 (behind) */
        case 6u: f.data[35] = 1u; reseal(&f); break;               /* X of point 3 (absent) */
        default: break;                                             /* the good frame */
        }
        assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, &st), k < 7u ? can_codec_rejected
                                                                          : can_codec_complete);
        assert_int_equal(rx.err.rejected - rej0, k < 7u ? 1u : 0u);
        assert_int_equal(rx.e2e.count[e2e_status_wrong_crc] - crc0, k < 2u ? 1u : 0u);
        assert_int_equal(rx.err.bad_field - bad0, k >= 2u && k < 7u ? 1u : 0u);
    }
    assert_int_equal(out.img.n_points, 2u);
    assert_int_equal(out.img.pt_status[1], WIRE_PT_BEHIND);
}

/* One sender's frames with and without an image are one counter sequence: alternating, every
 * one is delivered in order with status ok (max delta 1: a gap would show), the image only on
 * those that carry it; and a camera frame of another count is counted as such. */
static void test_mixed_stream_and_other_count(void **state)
{
    can_fd_tx_t tx, tx3;
    can_fd_rx_t rx;
    can_fd_frame_t f;
    wire_state_t s, out;
    unsigned k;
    e2e_status_t st;
    (void)state;
    assert_int_equal(can_fd_state_tx_init(&tx, 4u, e2e_profile_02), 0);
    assert_int_equal(can_fd_state_tx_init(&tx3, 3u, e2e_profile_02), 0);
    assert_int_equal(can_fd_state_rx_init(&rx, 4u, e2e_profile_02, 1u), 0);
    for (k = 0u; k < 40u; k++) {
        make_state(&s, 4u, (uint8_t)(k % 2u == 0u ? 2u : 0u));
        can_fd_state_encode(&tx, &s, &f);
        assert_int_equal(f.id, k % 2u == 0u ? 0xDCu : 0xD4u);
        assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, &st), can_codec_complete);
        assert_int_equal(st, k == 0u ? e2e_status_initial : e2e_status_ok);
        assert_int_equal(out.img.n_points, k % 2u == 0u ? 2u : 0u);
    }
    make_state(&s, 3u, 2u);
    can_fd_state_encode(&tx3, &s, &f);
    assert_int_equal(f.id, 0xDBu);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_other_count);
    assert_int_equal(rx.other_count, 1u);
}

/* Authenticated: a wrong key's STATE_AV4, and a plain STATE_V4 (no MAC), are bad_mac and touch
 * no E2E state; the key's own is delivered. */
static void test_authenticated(void **state)
{
    can_fd_tx_t tx_a, tx_b, tx_plain;
    can_fd_rx_t rx;
    can_fd_frame_t f;
    wire_state_t s, out;
    (void)state;
    assert_int_equal(can_fd_state_tx_init_auth(&tx_a, 4u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_state_tx_init_auth(&tx_b, 4u, e2e_profile_02, &mac_b), 0);
    assert_int_equal(can_fd_state_tx_init(&tx_plain, 4u, e2e_profile_02), 0);
    assert_int_equal(can_fd_state_rx_init_auth(&rx, 4u, e2e_profile_02, 15u, &mac_a), 0);
    can_fd_state_rx_set_cmd_seq_ref(&rx, 77u);
    make_state(&s, 4u, 2u);
    can_fd_state_encode(&tx_b, &s, &f);
    assert_int_equal(f.id, 0xFCu);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_bad_mac);
    can_fd_state_encode(&tx_plain, &s, &f);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_bad_mac);
    assert_int_equal(rx.bad_mac, 2u);
    assert_int_equal(rx.e2e.count[e2e_status_initial] + rx.e2e.count[e2e_status_ok], 0u);
    can_fd_state_encode(&tx_a, &s, &f);
    assert_true(can_fd_tag_ok(&mac_a, &f, 77u));
    assert_false(can_fd_tag_ok(&mac_b, &f, 77u));
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &out, NULL), can_codec_complete);
    assert_int_equal(out.img.n_points, 2u);
}

/* The bus time of a camera period is that of its two frames (can_fd_frame_ns, recounted field
 * by field in test_can_fd_codec.c): CMD_N4 24 + STATE_V4 64 bytes; CMD_A4 32 + STATE_AV4 64. */
static void test_bus_time(void **state)
{
    (void)state;
    assert_int_equal(can_fd_image_period_ns(4u, 0, 0), can_fd_frame_ns(24u, 0) + can_fd_frame_ns(64u, 0));
    assert_int_equal(can_fd_image_period_ns(4u, 1, 1), can_fd_frame_ns(32u, 1) + can_fd_frame_ns(64u, 1));
    assert_int_equal(can_fd_image_period_ns(1u, 0, 1), can_fd_frame_ns(12u, 1) + can_fd_frame_ns(48u, 1));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ids_and_lengths),
        cmocka_unit_test(test_layout),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_what_cannot_be_carried),
        cmocka_unit_test(test_malformed_refused),
        cmocka_unit_test(test_mixed_stream_and_other_count),
        cmocka_unit_test(test_authenticated),
        cmocka_unit_test(test_bus_time),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
