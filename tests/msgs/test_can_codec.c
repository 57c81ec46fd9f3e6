/*
 * tests/msgs/test_can_codec.c - wire_cmd_t / wire_state_t <-> CAN frames (msgs/robot.dbc).
 *
 * Round trips of every frame type at signal extremes, one frame byte layout pinned by hand from
 * the DBC, the u scaling/rounding bound, the unwrapping of the narrow fields, and E2E through the
 * codec (repeat, corruption, loss). Bounds are stated next to each assertion.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <float.h>
#include <cmocka.h>

#include "msgs/can_codec.h"
#include "robot.h" /* the generated decoder of msgs/robot.dbc, for its scale */

#define LSB 0.001f /* DBC scale of U */

/* Rounding bound of u: half an LSB from rounding to the DBC grid, plus 3 float ulps of |u| (one
 * each for u / scale, the +0.5 before truncation, and raw * scale at decode). */
static float u_bound(float u)
{
    return 0.5f * LSB + 3.0f * fabsf(u) * FLT_EPSILON;
}

static void cmd_trip(can_codec_cmd_tx_t *tx, can_codec_cmd_rx_t *rx, const wire_cmd_t *in,
                     uint64_t rx_ns, wire_cmd_t *out, e2e_status_t *st)
{
    can_codec_frame_t f[CAN_CODEC_CMD_FRAMES];
    can_codec_cmd_encode(tx, in, f);
    assert_int_equal(can_codec_cmd_put(rx, &f[0], rx_ns, out, st), can_codec_incomplete);
    assert_int_equal(can_codec_cmd_put(rx, &f[1], rx_ns, out, st), can_codec_complete);
}

/* JOINT0_CMD bytes worked out by hand from the DBC bit positions (little-endian signals):
 * mode 2 at bit 12, flags 1 at bit 14, seq 0x1234 at 16, u = 1.0 -> raw 1000 = 0x0003E8 at 32,
 * t_send_us & 0xFF = 0xCD at 56; counter 0; CRC over [0x21, 0x00, bytes 1..7]. */
static void test_cmd_layout(void **state)
{
    can_codec_cmd_tx_t tx;
    can_codec_frame_t f[2];
    wire_cmd_t c;
    const uint8_t expect[8] = {0, 0x60, 0x34, 0x12, 0xE8, 0x03, 0x00, 0xCD};
    uint8_t crc_in[9] = {0x21, 0x00};
    uint8_t crc2_in[8];
    can_codec_cmd_tx_t tx1;
    (void)state;
    memset(&c, 0, sizeof c);
    c.seq = 0x71234u;
    c.t_send_ns = 0xABCDull * 1000u + 999u;
    c.mode[0] = wire_mode_torque;
    c.u[0] = 1.0f;
    c.flags = WIRE_CMD_FLAG_CLEAR_FAULT;
    can_codec_cmd_tx_init(&tx);
    can_codec_cmd_encode(&tx, &c, f);
    assert_int_equal(f[0].id, 0x21);
    assert_int_equal(f[1].id, 0x41);
    assert_int_equal(f[0].dlc, 8);
    assert_memory_equal(&f[0].data[1], &expect[1], 7u);
    /* default Profile 2: CRC-8H2F over bytes 1..7, then the id's low byte */
    memcpy(crc2_in, &expect[1], 7u);
    crc2_in[7] = 0x21;
    assert_int_equal(f[0].data[0], e2e_crc8_h2f(crc2_in, 8u));
    assert_int_equal(f[1].data[7], 0xAB); /* the high byte of the 16-bit stamp rides on joint 1 */
    /* Profile 1 on request: the same payload, CRC-8 J1850 over (id lo, id hi, bytes 1..7) */
    assert_int_equal(can_codec_cmd_tx_init_profile(&tx1, e2e_profile_01), 0);
    can_codec_cmd_encode(&tx1, &c, f);
    assert_memory_equal(&f[0].data[1], &expect[1], 7u);
    memcpy(&crc_in[2], &expect[1], 7u);
    assert_int_equal(f[0].data[0], e2e_crc8_j1850(crc_in, 9u));
    assert_int_equal(can_codec_cmd_tx_init_profile(&tx1, (e2e_profile_t)9), -1);
}

/* u decoded from its raw int24 is the float nearest raw / 1000, rounded once: checked against
 * strtof of the decimal text "raw/1000" (C's correctly rounded conversion, independent of the
 * codec's arithmetic) for every raw in +-2^17 around 0 and around the rating 8000 N m and the
 * int24 limits. The DBC's scale is 0.001 (its generated decoder gives 1000 raw = 1.0f). The
 * clamp of the torque laws, u = 8000, comes back as exactly 8000 (a plant rated 8000 N m would
 * otherwise refuse it: the generated (float)raw * 0.001f gives 8000.0005). */
static void test_u_decoded_rounded_once(void **state)
{
    static const int32_t centres[] = {0, 8000000, -8000000, 8388607 - 131072, -8388608 + 131072};
    char text[32];
    (void)state;
    assert_true(fabsf(robot_joint0_cmd_u_decode(1000) - 1.0f) <= 0.0f);
    for (size_t c = 0u; c < sizeof centres / sizeof centres[0]; c++) {
        for (int32_t d = -131072; d <= 131072; d++) {
            const int32_t raw = centres[c] + d;
            const int32_t mag = raw < 0 ? -raw : raw;
            (void)snprintf(text, sizeof text, "%s%ld.%03ld", raw < 0 ? "-" : "", (long)(mag / 1000),
                           (long)(mag % 1000));
            const float want = strtof(text, NULL), got = can_codec_raw_to_u(raw);
            if (memcmp(&want, &got, sizeof want) != 0) {
                fail_msg("raw %ld: decoded %.9g, want %.9g (%s)", (long)raw, (double)got,
                         (double)want, text);
            }
        }
    }
    can_codec_err_t err = {0};
    assert_true(fabsf(can_codec_raw_to_u(can_codec_u_to_raw(&err, 8000.0f)) - 8000.0f) <= 0.0f);
    assert_true(fabsf(can_codec_raw_to_u(can_codec_u_to_raw(&err, -8000.0f)) + 8000.0f) <= 0.0f);
}

static void test_cmd_round_trip_extremes(void **state)
{
    static const float us[] = {0.0f, 0.0004f, -0.0004f, 0.0006f, -0.0006f, 1.2345f, -1.2345f,
                               0.001f, 999.9995f, -4095.5f, 8388.606f, -8388.606f,
                               8388.607f, -8388.607f};
    can_codec_cmd_tx_t tx;
    can_codec_cmd_rx_t rx;
    unsigned i;
    (void)state;
    can_codec_cmd_tx_init(&tx);
    assert_int_equal(can_codec_cmd_rx_init(&rx, CAN_CODEC_MAX_DELTA_DEFAULT), 0);
    for (i = 0u; i < sizeof us / sizeof us[0]; i++) {
        wire_cmd_t in, out;
        e2e_status_t st;
        unsigned j;
        memset(&in, 0, sizeof in);
        in.seq = i;
        in.t_send_ns = 5000000000000ull + 123456789ull * i;
        in.mode[0] = (uint8_t)(i % 4u);
        in.mode[1] = (uint8_t)(3u - i % 4u);
        in.u[0] = us[i];
        in.u[1] = -us[i];
        in.flags = (uint8_t)(i % 4u);
        /* Received 250 us after sending (the stamp extension needs < 65.5 ms). */
        cmd_trip(&tx, &rx, &in, in.t_send_ns + 250000u, &out, &st);
        assert_int_equal(st, i == 0u ? e2e_status_initial : e2e_status_ok);
        assert_int_equal(out.seq, in.seq);                              /* exact */
        assert_true(out.t_send_ns == in.t_send_ns / 1000u * 1000u);    /* exact: us truncation */
        assert_int_equal(out.flags, in.flags);
        for (j = 0u; j < 2u; j++) {
            assert_int_equal(out.mode[j], in.mode[j]);
            if (!(fabsf(out.u[j] - in.u[j]) <= u_bound(in.u[j]))) {
                fail_msg("u=%.7g decoded %.7g, bound %.3g", (double)in.u[j], (double)out.u[j],
                         (double)u_bound(in.u[j]));
            }
        }
    }
    assert_int_equal(tx.err.saturated, 0u);
    assert_int_equal(tx.err.bad_field, 0u);
}

/* Out-of-range inputs saturate and count, they never wrap. */
static void test_cmd_saturation(void **state)
{
    can_codec_cmd_tx_t tx;
    can_codec_cmd_rx_t rx;
    wire_cmd_t in, out;
    e2e_status_t st;
    (void)state;
    can_codec_cmd_tx_init(&tx);
    (void)can_codec_cmd_rx_init(&rx, 3u);
    memset(&in, 0, sizeof in);
    in.u[0] = 1.0e7f;
    in.u[1] = -INFINITY;
    in.mode[0] = 9u;
    in.flags = 0xFFu;
    cmd_trip(&tx, &rx, &in, 1000000u, &out, &st);
    assert_true(fabsf(out.u[0] - WIRE_U_MAX) <= u_bound(WIRE_U_MAX));
    assert_true(fabsf(out.u[1] + WIRE_U_MAX) <= u_bound(WIRE_U_MAX));
    assert_int_equal(out.mode[0], wire_mode_off);
    assert_int_equal(out.flags, WIRE_CMD_FLAGS_MASK);
    assert_int_equal(tx.err.saturated, 2u);
    assert_int_equal(tx.err.bad_field, 2u); /* mode 9 and flags 0xFC */
    in.u[0] = NAN;
    in.u[1] = 0.0f;
    cmd_trip(&tx, &rx, &in, 2000000u, &out, &st);
    assert_true(fabsf(out.u[0]) <= 0.0f); /* NaN is sent as raw 0: exactly 0 */
    assert_int_equal(tx.err.saturated, 3u);
}

/* seq unwraps across the 16-bit and the 32-bit boundaries; exact. */
static void test_cmd_seq_unwrap(void **state)
{
    static const uint32_t seqs[] = {0xFFFDu, 0xFFFEu, 0xFFFFu, 0x10000u, 0x10001u};
    can_codec_cmd_tx_t tx;
    can_codec_cmd_rx_t rx;
    wire_cmd_t in, out;
    e2e_status_t st;
    unsigned i;
    (void)state;
    can_codec_cmd_tx_init(&tx);
    (void)can_codec_cmd_rx_init(&rx, 3u);
    memset(&in, 0, sizeof in);
    for (i = 0u; i < 5u; i++) {
        in.seq = seqs[i];
        cmd_trip(&tx, &rx, &in, 1000u, &out, &st);
        assert_true(out.seq == seqs[i]);
    }
    assert_true(can_codec_extend_u16(0x0001u, 0xFFFFFFFFu) == 1u);     /* 32-bit wrap forward */
    assert_true(can_codec_extend_u16(0xFFFFu, 0x00000001u) == 0xFFFFFFFFu);
    assert_true(can_codec_extend_u16(0x8000u, 0u) == 0x8000u);           /* tie goes forward */
    assert_int_equal(can_codec_extend_s16(10, INT32_MAX - 5), INT32_MAX); /* +16 would overflow: saturates */
    assert_int_equal(can_codec_extend_s16(-32768, 2147483600), 2147450880); /* nearest, 32720 back */
    assert_int_equal(can_codec_extend_s16(5, -3), 5);
    assert_int_equal(can_codec_extend_s16(-30000, 30000), 35536);        /* 30000 + 5536 */
}

/* Stamp extension: exact to the microsecond below 65.536 ms of delay, and the documented
 * failure at exactly 65.536 ms (it aliases to zero delay). */
static void test_stamp_extension(void **state)
{
    uint64_t t = 7777777777777ull;
    uint16_t s = (uint16_t)((t / 1000u) & 0xFFFFu);
    (void)state;
    assert_true(can_codec_extend_us16(s, t) == t / 1000u * 1000u);
    assert_true(can_codec_extend_us16(s, t + 65535000u) == t / 1000u * 1000u);
    assert_true(can_codec_extend_us16(s, t / 1000u * 1000u + 65536000u) ==
                t / 1000u * 1000u + 65536000u);
    assert_true(can_codec_extend_us16(100u, 50000u) == 0u); /* before time 0: clamps to 0 */
}

static void state_frames(can_codec_state_tx_t *tx, const wire_state_t *in, can_codec_frame_t f[4])
{
    can_codec_state_encode(tx, in, f);
}

static void test_state_round_trip_extremes(void **state)
{
    can_codec_state_tx_t tx;
    can_codec_state_rx_t rx;
    unsigned i, k;
    int32_t incr = 32767, wheel = -32767; /* first values must fit int16 (documented) */
    (void)state;
    can_codec_state_tx_init(&tx);
    assert_int_equal(can_codec_state_rx_init(&rx, 3u), 0);
    for (i = 0u; i < 6u; i++) {
        wire_state_t in, out;
        can_codec_frame_t f[4];
        e2e_status_t st = e2e_status_wrong_crc;
        can_codec_result_t r = can_codec_incomplete;
        memset(&in, 0, sizeof in);
        memset(&out, 0, sizeof out);
        in.cmd_seq = 0xFFFEu + i;               /* crosses the 16-bit boundary */
        in.t_send_ns = 9000000000000ull + 1000003ull * i;
        /* plant delay: the largest that travels (65535 us) on odd states, small on even ones */
        in.t_cmd_rx_ns = in.t_send_ns - (i % 2u ? 65535000u : 1000u * i + 7u);
        in.enc_gray[0] = (uint16_t)(i % 2u ? 0xFFFFu : 0u);
        in.enc_gray[1] = (uint16_t)(0x5555u + i);
        /* Steps of +-30000 counts per state (< 32768): recovered exactly across int16 limits. */
        in.enc_incr_counts[0] = incr;
        in.enc_incr_counts[1] = -incr;
        in.wheel_counts[0] = wheel;
        in.wheel_counts[1] = -wheel;
        in.force_raw[0] = (int16_t)(i % 2u ? 32767 : -32768);
        in.force_raw[1] = (int16_t)(i % 2u ? -32768 : 32767);
        in.status = (uint16_t)(i % 2u ? 0xFFu : 0x1Fu);
        state_frames(&tx, &in, f);
        /* Feed AUX before ENC on odd states: order within one state must not matter. */
        for (k = 0u; k < 4u; k++) {
            unsigned idx = i % 2u ? 3u - k : k;
            r = can_codec_state_put(&rx, &f[idx], in.t_send_ns + 400000u, &out, &st);
            assert_int_equal(r, k == 3u ? can_codec_complete : can_codec_incomplete);
        }
        assert_int_equal(st, i == 0u ? e2e_status_initial : e2e_status_ok);
        assert_int_equal(out.seq, i);            /* receiver-numbered */
        assert_true(out.cmd_seq == in.cmd_seq);
        assert_true(out.t_send_ns == in.t_send_ns / 1000u * 1000u); /* exact to the us */
        /* t_cmd_rx = t_send - delay, both truncated to us: within 1 us of the truth. */
        assert_true(out.t_cmd_rx_ns <= in.t_cmd_rx_ns + 1000u && out.t_cmd_rx_ns + 1000u >= in.t_cmd_rx_ns);
        assert_int_equal(out.enc_gray[0], in.enc_gray[0]);
        assert_int_equal(out.enc_gray[1], in.enc_gray[1]);
        assert_int_equal(out.enc_incr_counts[0], in.enc_incr_counts[0]);
        assert_int_equal(out.enc_incr_counts[1], in.enc_incr_counts[1]);
        assert_int_equal(out.wheel_counts[0], in.wheel_counts[0]);
        assert_int_equal(out.wheel_counts[1], in.wheel_counts[1]);
        assert_int_equal(out.force_raw[0], in.force_raw[0]);
        assert_int_equal(out.force_raw[1], in.force_raw[1]);
        assert_int_equal(out.status, in.status);
        incr += 30000;
        wheel -= 30000;
    }
    assert_int_equal(tx.err.bad_field, 0u);
    assert_int_equal(tx.err.saturated, 0u);
}

/* The controller seeds the cmd_seq reference, so a state answering seq 0x123456 decodes right
 * even as the first one received. */
static void test_state_seq_ref(void **state)
{
    can_codec_state_tx_t tx;
    can_codec_state_rx_t rx;
    wire_state_t in, out;
    can_codec_frame_t f[4];
    unsigned k;
    (void)state;
    memset(&in, 0, sizeof in);
    in.cmd_seq = 0x123456u;
    in.t_send_ns = in.t_cmd_rx_ns = 1000000000u;
    can_codec_state_tx_init(&tx);
    (void)can_codec_state_rx_init(&rx, 3u);
    can_codec_state_rx_set_cmd_seq_ref(&rx, 0x123457u);
    can_codec_state_encode(&tx, &in, f);
    for (k = 0u; k < 4u; k++) {
        (void)can_codec_state_put(&rx, &f[k], in.t_send_ns, &out, NULL);
    }
    assert_true(out.cmd_seq == 0x123456u);
    assert_true(tx.err.bad_field == 0u);
}

/* E2E through the codec: a repeated frame and a corrupted frame are rejected with their status;
 * a lost frame discards its partial command and the next one is ok_some_lost. */
static void test_cmd_e2e_faults(void **state)
{
    can_codec_cmd_tx_t tx;
    can_codec_cmd_rx_t rx;
    can_codec_frame_t f[2], g[2];
    wire_cmd_t in, out;
    e2e_status_t st;
    (void)state;
    memset(&in, 0, sizeof in);
    can_codec_cmd_tx_init(&tx);
    (void)can_codec_cmd_rx_init(&rx, 3u);
    can_codec_cmd_encode(&tx, &in, f);
    assert_int_equal(can_codec_cmd_put(&rx, &f[0], 0u, &out, &st), can_codec_incomplete);
    assert_int_equal(can_codec_cmd_put(&rx, &f[0], 0u, &out, &st), can_codec_rejected);
    assert_int_equal(st, e2e_status_repeated);
    g[1] = f[1];
    g[1].data[4] ^= 0x01u;
    assert_int_equal(can_codec_cmd_put(&rx, &g[1], 0u, &out, &st), can_codec_rejected);
    assert_int_equal(st, e2e_status_wrong_crc);
    assert_int_equal(can_codec_cmd_put(&rx, &f[1], 0u, &out, &st), can_codec_complete);
    assert_int_equal(st, e2e_status_initial);
    /* seq 1: joint 0's frame lost. */
    in.seq = 1u;
    can_codec_cmd_encode(&tx, &in, f);
    assert_int_equal(can_codec_cmd_put(&rx, &f[1], 0u, &out, &st), can_codec_incomplete);
    in.seq = 2u;
    can_codec_cmd_encode(&tx, &in, f);
    assert_int_equal(can_codec_cmd_put(&rx, &f[0], 0u, &out, &st), can_codec_incomplete);
    assert_int_equal(rx.err.incomplete, 1u);
    assert_int_equal(can_codec_cmd_put(&rx, &f[1], 0u, &out, &st), can_codec_complete);
    assert_int_equal(st, e2e_status_ok_some_lost);
    assert_int_equal(out.seq, 2u);
    assert_int_equal(rx.err.rejected, 2u);
    /* A state frame is not ours. */
    f[0].id = 0x29u;
    assert_int_equal(can_codec_cmd_put(&rx, &f[0], 0u, &out, &st), can_codec_not_ours);
    assert_true(can_codec_is_cmd_id(0x41u) && !can_codec_is_cmd_id(0x49u));
    assert_true(can_codec_is_state_id(0x4Au) && !can_codec_is_state_id(0x21u));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cmd_layout),
        cmocka_unit_test(test_u_decoded_rounded_once),
        cmocka_unit_test(test_cmd_round_trip_extremes),
        cmocka_unit_test(test_cmd_saturation),
        cmocka_unit_test(test_cmd_seq_unwrap),
        cmocka_unit_test(test_stamp_extension),
        cmocka_unit_test(test_state_round_trip_extremes),
        cmocka_unit_test(test_state_seq_ref),
        cmocka_unit_test(test_cmd_e2e_faults),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
