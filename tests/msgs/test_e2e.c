/*
 * tests/msgs/test_e2e.c - CRC-8 J1850 / CRC-8H2F / CRC-32 check values, error detection of every
 * CAN frame type (Profile 2: every 1-, 2- and 3-bit error, exhaustively; Profile 1: every 1- and
 * 2-bit error, and the 3-bit errors it misses, which made Profile 2 the default), and the
 * counter classification of both profiles including counter wrap.
 *
 * These are exact (integer) properties: every assertion is an equality, the bound is "exact".
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "msgs/can_codec.h"
#include "msgs/e2e.h"
#include "tests/common/crc32_ref.h"
#include "tests/common/test_rng.h"

static const uint8_t check_str[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};

/* Published check values of the catalogue (reveng CRC-8/SAE-J1850 and CRC-32/ISO-HDLC). */
static void test_check_values(void **state)
{
    (void)state;
    assert_int_equal(e2e_crc8_j1850(check_str, sizeof check_str), 0x4B);
    assert_int_equal(e2e_crc8_h2f(check_str, sizeof check_str), 0xDF); /* reveng CRC-8/AUTOSAR */
    assert_true(e2e_crc32(check_str, sizeof check_str) == 0xCBF43926u);
    /* Empty input: the register stays at init, init ^ xorout = 0. */
    assert_int_equal(e2e_crc8_j1850(check_str, 0u), 0x00);
    assert_int_equal(e2e_crc8_h2f(check_str, 0u), 0x00);
}

/* The table-driven e2e_crc32 equals the bit-wise definition (crc32_ref) on 2000 pseudo-random
 * buffers of every length 0..300 (xorshift64, fixed seed: repeatable), on every single-byte
 * input (each table entry is reached once from init ^ b), and at every start offset (no
 * alignment assumption). Exact. */
static void test_crc32_table_equals_bitwise(void **state)
{
    uint8_t buf[300];
    uint64_t x = 0x2545F4914F6CDD1Dull;
    unsigned k, i;
    (void)state;
    for (k = 0u; k < 2000u; k++) {
        const size_t n = k % (sizeof buf + 1u);
        for (i = 0u; i < n; i++) {
            buf[i] = (uint8_t)(test_xs64_next(&x) >> 56);
        }
        const size_t m = n > 7u ? n - 7u : 0u;
        assert_true(e2e_crc32(buf, n) == crc32_ref(buf, n, n));
        assert_true(e2e_crc32(buf + (k % 7u), m) == crc32_ref(buf + (k % 7u), m, m));
    }
    for (i = 0u; i < 256u; i++) {
        const uint8_t b = (uint8_t)i;
        assert_true(e2e_crc32(&b, 1u) == crc32_ref(&b, 1u, 1u));
    }
    assert_true(e2e_crc32(check_str, 0u) == 0u);
}

/* The P02 CRC must equal the plain CRC-8H2F over [bytes 1..7, DataIDList[counter] = id lo]. */
static void test_p02_crc_definition(void **state)
{
    e2e_tx_t tx;
    uint8_t frame[8] = {0, 0xA0, 1, 2, 3, 4, 5, 6};
    uint8_t buf[8];
    unsigned c;
    (void)state;
    assert_int_equal(e2e_tx_init_profile(&tx, e2e_profile_02, 0x0249u), 0);
    for (c = 0u; c < 20u; c++) {
        assert_int_equal(e2e_p02_protect(&tx, frame, 8u), 0);
        assert_int_equal(frame[1], 0xA0u | (c % 16u)); /* counter mod 16, high nibble kept */
        memcpy(buf, &frame[1], 7u);
        buf[7] = 0x49;
        assert_int_equal(frame[0], e2e_crc8_h2f(buf, sizeof buf));
        assert_true(e2e_frame_crc_ok(e2e_profile_02, 0x0249u, frame, 8u));
    }
    /* Length bounds and profile mismatch: frame untouched, counter not advanced. */
    assert_int_equal(e2e_p02_protect(&tx, frame, 1u), -1);
    assert_int_equal(e2e_p02_protect(&tx, frame, 9u), -1);
    assert_int_equal(e2e_p01_protect(&tx, frame, 8u), -1);
    assert_int_equal(tx.counter, 20u % 16u);
    assert_false(e2e_frame_crc_ok(e2e_profile_02, 0x0249u, frame, 9u));
    assert_false(e2e_frame_crc_ok((e2e_profile_t)3, 0x0249u, frame, 8u));
}

/* The P01 CRC must equal the plain J1850 CRC over [id lo, id hi, bytes 1..7] (the documented
 * definition), computed here through the public one-shot function. */
static void test_p01_crc_definition(void **state)
{
    e2e_tx_t tx;
    uint8_t frame[8] = {0, 0xA0, 1, 2, 3, 4, 5, 6};
    uint8_t buf[9];
    (void)state;
    e2e_tx_init(&tx, 0x0249u);
    assert_int_equal(e2e_p01_protect(&tx, frame, 8u), 0);
    assert_int_equal(frame[1], 0xA0); /* counter 0 in the low nibble, high nibble kept */
    buf[0] = 0x49;
    buf[1] = 0x02;
    memcpy(&buf[2], &frame[1], 7u);
    assert_int_equal(frame[0], e2e_crc8_j1850(buf, sizeof buf));
    /* Length bounds: outside [2, 8] the frame is untouched and the counter not advanced. */
    assert_int_equal(e2e_p01_protect(&tx, frame, 1u), -1);
    assert_int_equal(e2e_p01_protect(&tx, frame, 9u), -1);
    assert_int_equal(tx.counter, 1u);
}

/* One protected frame of every type the codec emits, with a non-trivial payload. */
static void make_frames(can_codec_frame_t frames[6], e2e_profile_t profile)
{
    can_codec_cmd_tx_t ctx;
    can_codec_state_tx_t stx;
    wire_cmd_t cmd;
    wire_state_t st;
    memset(&cmd, 0, sizeof cmd);
    memset(&st, 0, sizeof st);
    cmd.seq = 0x12345u;
    cmd.t_send_ns = 123456789012ull;
    cmd.mode[0] = wire_mode_torque;
    cmd.mode[1] = wire_mode_voltage;
    cmd.u[0] = -123.456f;
    cmd.u[1] = 7.5f;
    cmd.flags = WIRE_CMD_FLAG_BRAKE;
    st.cmd_seq = 0x12345u;
    st.t_cmd_rx_ns = 123456800000ull;
    st.t_send_ns = 123456900000ull;
    st.enc_gray[0] = 0xBEEFu;
    st.enc_gray[1] = 0x0001u;
    st.enc_incr_counts[0] = -5;
    st.enc_incr_counts[1] = 40000;
    st.wheel_counts[0] = 17;
    st.wheel_counts[1] = -17;
    st.force_raw[0] = -300;
    st.force_raw[1] = 2047;
    st.status = 0x11u;
    assert_int_equal(can_codec_cmd_tx_init_profile(&ctx, profile), 0);
    assert_int_equal(can_codec_state_tx_init_profile(&stx, profile), 0);
    can_codec_cmd_encode(&ctx, &cmd, &frames[0]);
    can_codec_state_encode(&stx, &st, &frames[2]);
}

static uint8_t max_delta_default(void)
{
    return (uint8_t)CAN_CODEC_MAX_DELTA_DEFAULT;
}

/* Number of error patterns of weight w (1..3) over the 64 bits of frame d that a fresh receiver
 * rx0 still accepts (any status but wrong_crc). */
static unsigned accepted_patterns(const e2e_rx_t *rx0, const uint8_t *d0, unsigned w)
{
    unsigned i, k, m, n = 0u;
    for (i = 0u; i < 64u; i++) {
        for (k = (w >= 2u ? i + 1u : 64u); k < (w >= 2u ? 64u : 65u); k++) {
            for (m = (w >= 3u ? k + 1u : 64u); m < (w >= 3u ? 64u : 65u); m++) {
                e2e_rx_t rx = *rx0;
                uint8_t d[8];
                memcpy(d, d0, 8u);
                d[i / 8u] = (uint8_t)(d[i / 8u] ^ (1u << (i % 8u)));
                if (k < 64u) {
                    d[k / 8u] = (uint8_t)(d[k / 8u] ^ (1u << (k % 8u)));
                }
                if (m < 64u) {
                    d[m / 8u] = (uint8_t)(d[m / 8u] ^ (1u << (m % 8u)));
                }
                n += e2e_check(&rx, d, 8u) != e2e_status_wrong_crc;
            }
        }
    }
    return n;
}

/* Profile 2, exhaustive over the 64 bit positions of each 8-byte frame (CRC byte included): all
 * 64 single, 2016 double and 41664 triple flips must be classified wrong_crc, for the frame as
 * sent with counter 0 and with counter 15 (the data id list is constant, so the code is linear
 * and the payload cannot matter; two counters check that). 0x12F = (x + 1) * a primitive
 * degree-7 polynomial: odd weights always, doubles within 127 bits: a miss is a bug. */
static void test_p02_bit_errors_detected(void **state)
{
    can_codec_frame_t frames[6];
    unsigned f, pass;
    (void)state;
    for (pass = 0u; pass < 2u; pass++) {
        make_frames(frames, e2e_profile_02);
        for (f = 0u; f < 6u; f++) {
            e2e_rx_t rx0, rx;
            e2e_tx_t tx;
            if (pass == 1u) { /* re-protect with counter 15 */
                (void)e2e_tx_init_profile(&tx, e2e_profile_02, (uint16_t)frames[f].id);
                tx.counter = 15u;
                assert_int_equal(e2e_p02_protect(&tx, frames[f].data, 8u), 0);
                assert_int_equal(frames[f].data[1] & 0x0Fu, 15u);
            }
            assert_int_equal(e2e_rx_init_profile(&rx0, e2e_profile_02, (uint16_t)frames[f].id,
                                                 max_delta_default()), 0);
            rx = rx0;
            assert_int_equal(e2e_check(&rx, frames[f].data, 8u), e2e_status_initial);
            assert_int_equal(accepted_patterns(&rx0, frames[f].data, 1u), 0u);
            assert_int_equal(accepted_patterns(&rx0, frames[f].data, 2u), 0u);
            assert_int_equal(accepted_patterns(&rx0, frames[f].data, 3u), 0u);
        }
    }
}

/* Profile 1: every single and double flip detected (J1850's 0x11D is primitive, period 255, so
 * every double error in a codeword of 9 + 1 bytes is detectable). Triple flips: J1850 has a
 * weight-3 multiple spanning 22 bits, so some pass; this is the documented limit that made
 * Profile 2 the default (make faults measures the count). The test fails if none passes, i.e.
 * if the documentation's reason were wrong. */
static void test_p01_bit_errors(void **state)
{
    can_codec_frame_t frames[6];
    unsigned f, triple = 0u;
    (void)state;
    make_frames(frames, e2e_profile_01);
    for (f = 0u; f < 6u; f++) {
        e2e_rx_t rx0, rx;
        assert_int_equal(e2e_rx_init(&rx0, (uint16_t)frames[f].id, max_delta_default()), 0);
        rx = rx0;
        assert_int_equal(e2e_p01_check(&rx, frames[f].data, 8u), e2e_status_initial);
        assert_int_equal(accepted_patterns(&rx0, frames[f].data, 1u), 0u);
        assert_int_equal(accepted_patterns(&rx0, frames[f].data, 2u), 0u);
        triple += accepted_patterns(&rx0, frames[f].data, 3u);
    }
    print_message("Profile 1: %u of %u triple flips accepted over 6 frames\n", triple, 6u * 41664u);
    assert_true(triple > 0u);
}

/* The data id is implicit: a frame checked under any other frame's id must fail its CRC, in both
 * profiles. Profile 2 uses only the id's low byte, so the DBC's ids must differ in it. */
static void test_wrong_data_id_detected(void **state)
{
    can_codec_frame_t frames[6];
    unsigned f, g, p;
    (void)state;
    for (p = 1u; p <= 2u; p++) {
        make_frames(frames, (e2e_profile_t)p);
        for (f = 0u; f < 6u; f++) {
            for (g = 0u; g < 6u; g++) {
                e2e_rx_t rx;
                (void)e2e_rx_init_profile(&rx, (e2e_profile_t)p, (uint16_t)frames[g].id,
                                          max_delta_default());
                assert_int_equal(e2e_check(&rx, frames[f].data, 8u),
                                 f == g ? e2e_status_initial : e2e_status_wrong_crc);
                if (f != g) {
                    assert_true((frames[f].id & 0xFFu) != (frames[g].id & 0xFFu));
                }
            }
        }
    }
}

/* A receiver of one profile rejects the other profile's frames: they are not interchangeable. */
static void test_profile_mismatch(void **state)
{
    can_codec_frame_t p1[6], p2[6];
    unsigned f;
    (void)state;
    make_frames(p1, e2e_profile_01);
    make_frames(p2, e2e_profile_02);
    for (f = 0u; f < 6u; f++) {
        e2e_rx_t r1, r2;
        (void)e2e_rx_init_profile(&r1, e2e_profile_01, (uint16_t)p1[f].id, 3u);
        (void)e2e_rx_init_profile(&r2, e2e_profile_02, (uint16_t)p2[f].id, 3u);
        assert_int_equal(e2e_check(&r1, p2[f].data, 8u), e2e_status_wrong_crc);
        assert_int_equal(e2e_check(&r2, p1[f].data, 8u), e2e_status_wrong_crc);
        /* the explicit check of the other profile is refused on a receiver */
        assert_int_equal(e2e_p02_check(&r1, p2[f].data, 8u), e2e_status_wrong_crc);
        assert_int_equal(e2e_p01_check(&r2, p1[f].data, 8u), e2e_status_wrong_crc);
    }
}

/* Sends frames with the given counters (protecting each with the right CRC) and checks the
 * classification of each, one step at a time. */
static e2e_status_t send_counter(e2e_rx_t *rx, e2e_tx_t *tx, uint8_t counter)
{
    uint8_t d[8] = {0, 0x50, 9, 8, 7, 6, 5, 4};
    tx->counter = counter;
    (void)e2e_p01_protect(tx, d, 8u);
    return e2e_p01_check(rx, d, 8u);
}

static void test_counter_classification(void **state)
{
    e2e_rx_t rx;
    e2e_tx_t tx;
    uint8_t d[8] = {0, 0, 1, 2, 3, 4, 5, 6};
    (void)state;
    e2e_tx_init(&tx, 0x21u);
    assert_int_equal(e2e_rx_init(&rx, 0x21u, 3u), 0);
    assert_int_equal(send_counter(&rx, &tx, 5u), e2e_status_initial);
    assert_int_equal(send_counter(&rx, &tx, 6u), e2e_status_ok);
    assert_int_equal(send_counter(&rx, &tx, 6u), e2e_status_repeated);
    assert_int_equal(send_counter(&rx, &tx, 8u), e2e_status_ok_some_lost); /* delta 2: 1 lost */
    assert_int_equal(send_counter(&rx, &tx, 11u), e2e_status_ok_some_lost); /* delta 3 = max */
    assert_int_equal(rx.lost, 3u);                                  /* 1 + 2 frames inferred lost */
    /* A frame from the past (delta 14) is dropped and becomes the candidate; the reference stays,
     * so the next in-order frame is ok (with the old immediate re-synchronisation it was lost). */
    assert_int_equal(send_counter(&rx, &tx, 10u), e2e_status_wrong_sequence);
    assert_int_equal(send_counter(&rx, &tx, 12u), e2e_status_ok);
    /* 4 lost (delta 5 > max): dropped as the candidate, the next one continues it: re-synchronised */
    assert_int_equal(send_counter(&rx, &tx, 1u), e2e_status_wrong_sequence);
    assert_int_equal(send_counter(&rx, &tx, 2u), e2e_status_ok_some_lost);
    assert_int_equal(send_counter(&rx, &tx, 3u), e2e_status_ok);
    /* Wrap: 14 -> 0 is one step (mod 15), 11 -> 14 three and 14 -> 1 two. */
    assert_int_equal(send_counter(&rx, &tx, 14u), e2e_status_wrong_sequence); /* delta 11 */
    assert_int_equal(send_counter(&rx, &tx, 0u), e2e_status_ok_some_lost);    /* confirms 14 */
    assert_int_equal(send_counter(&rx, &tx, 11u), e2e_status_wrong_sequence);
    assert_int_equal(send_counter(&rx, &tx, 14u), e2e_status_ok_some_lost);   /* confirms 11 */
    assert_int_equal(send_counter(&rx, &tx, 1u), e2e_status_ok_some_lost);    /* 14 -> 1: 1 lost */
    /* A CRC error does not move the reference: the next in-order frame is ok. */
    tx.counter = 2u;
    (void)e2e_p01_protect(&tx, d, 8u);
    d[5] ^= 0x10u;
    assert_int_equal(e2e_p01_check(&rx, d, 8u), e2e_status_wrong_crc);
    assert_int_equal(send_counter(&rx, &tx, 2u), e2e_status_ok);
    /* Counter 15 never comes from a correct sender: classified wrong_crc even with a good CRC. */
    assert_int_equal(e2e_rx_update(&rx, 1, 15u), e2e_status_wrong_crc);
    /* Bad length is wrong_crc too. */
    assert_int_equal(e2e_p01_check(&rx, d, 9u), e2e_status_wrong_crc);
    /* Reset: the next frame is initial again, counts are kept. */
    e2e_rx_reset(&rx);
    assert_int_equal(send_counter(&rx, &tx, 7u), e2e_status_initial);
    assert_int_equal(rx.count[e2e_status_initial], 2u);
    assert_int_equal(rx.count[e2e_status_ok], 4u);
    assert_int_equal(rx.count[e2e_status_repeated], 1u);
    assert_int_equal(rx.count[e2e_status_ok_some_lost], 6u);
    assert_int_equal(rx.count[e2e_status_wrong_sequence], 4u);
    assert_int_equal(rx.count[e2e_status_wrong_crc], 3u);
}

/* A sender's counter sequence is 0..14, 0.. and every step is ok at the receiver. */
static void test_sender_wraps_mod_15(void **state)
{
    e2e_rx_t rx;
    e2e_tx_t tx;
    unsigned i;
    (void)state;
    e2e_tx_init(&tx, 0x41u);
    (void)e2e_rx_init(&rx, 0x41u, 1u);
    for (i = 0u; i < 100u; i++) {
        uint8_t d[8] = {0, 0, 0, 0, 0, 0, 0, (uint8_t)i};
        (void)e2e_p01_protect(&tx, d, 8u);
        assert_int_equal(d[1] & 0x0Fu, i % 15u);
        assert_int_equal(e2e_p01_check(&rx, d, 8u), i == 0u ? e2e_status_initial : e2e_status_ok);
    }
}

/* Profile 2: counters 0..15, 15 -> 0 is one step, every value is legal. */
static void test_p02_counter_mod_16(void **state)
{
    e2e_rx_t rx;
    e2e_tx_t tx;
    unsigned i;
    (void)state;
    (void)e2e_tx_init_profile(&tx, e2e_profile_02, 0x41u);
    (void)e2e_rx_init_profile(&rx, e2e_profile_02, 0x41u, 3u);
    for (i = 0u; i < 100u; i++) {
        uint8_t d[8] = {0, 0, 0, 0, 0, 0, 0, (uint8_t)i};
        assert_int_equal(e2e_protect(&tx, d, 8u), 0);
        assert_int_equal(d[1] & 0x0Fu, i % 16u);
        assert_int_equal(e2e_check(&rx, d, 8u), i == 0u ? e2e_status_initial : e2e_status_ok);
    }
    /* last was 99 % 16 = 3: 5 is delta 2 (ok_some_lost), 4 then delta 15 (wrong_sequence) */
    assert_int_equal(e2e_rx_update(&rx, 1, 5u), e2e_status_ok_some_lost);
    assert_int_equal(e2e_rx_update(&rx, 1, 4u), e2e_status_wrong_sequence);
    assert_int_equal(e2e_rx_update(&rx, 1, 6u), e2e_status_ok);              /* reference kept */
    assert_int_equal(e2e_rx_update(&rx, 1, 15u), e2e_status_wrong_sequence); /* delta 9 */
    assert_int_equal(e2e_rx_update(&rx, 1, 0u), e2e_status_ok_some_lost);    /* 15 -> 0 confirms */
    assert_int_equal(e2e_rx_update(&rx, 1, 16u), e2e_status_wrong_crc);      /* not a counter */
    assert_int_equal(e2e_counter_mod(e2e_profile_01), 15u);
    assert_int_equal(e2e_counter_mod(e2e_profile_02), 16u);
    assert_int_equal(e2e_counter_mod((e2e_profile_t)0), 0u);
}

/* Issue 27, part 2: one well-formed forged CAN frame (Profile 2, valid CRC, a counter outside the
 * window) used to make the receiver re-synchronise on it, so the next genuine frame was
 * wrong_sequence and dropped: one forged frame, one genuine frame lost. Now the reference is tried
 * first and the forged counter is only a candidate: every genuine frame is used. All counts are
 * exact (a deterministic sequence). */
static void test_forged_frame_costs_no_genuine(void **state)
{
    e2e_rx_t rx;
    e2e_tx_t tx, forger;
    uint8_t d[8], f[8];
    unsigned k;
    (void)state;
    (void)e2e_tx_init_profile(&tx, e2e_profile_02, 0x21u);
    (void)e2e_tx_init_profile(&forger, e2e_profile_02, 0x21u);
    (void)e2e_rx_init_profile(&rx, e2e_profile_02, 0x21u, 3u);
    for (k = 0u; k < 3u; k++) { /* genuine 0, 1, 2 */
        memset(d, (int)k, sizeof d);
        assert_int_equal(e2e_protect(&tx, d, 8u), 0);
        assert_int_equal(e2e_check(&rx, d, 8u), k == 0u ? e2e_status_initial : e2e_status_ok);
    }
    /* the forged frame: counter 10 (delta 8 > 3), its CRC valid for this data id */
    memset(f, 0xA5, sizeof f);
    forger.counter = 10u;
    assert_int_equal(e2e_protect(&forger, f, 8u), 0);
    assert_int_equal(e2e_frame_crc_ok(e2e_profile_02, 0x21u, f, 8u), 1);
    assert_int_equal(e2e_check(&rx, f, 8u), e2e_status_wrong_sequence);
    /* genuine 3 (was wrong_sequence: delta 9 from the forged 10) and 4: both ok */
    for (k = 3u; k < 5u; k++) {
        memset(d, (int)k, sizeof d);
        assert_int_equal(e2e_protect(&tx, d, 8u), 0);
        assert_int_equal(e2e_check(&rx, d, 8u), e2e_status_ok);
    }
    assert_int_equal(rx.count[e2e_status_ok], 4u);
    assert_int_equal(rx.count[e2e_status_wrong_sequence], 1u);
    /* A forged frame inside the window (the next counter, first): taken, it cannot be told apart
     * by CRC and counter; the genuine one then repeats its counter with other bytes: a conflict
     * (a second sender), while a true duplicate (the same bytes again) is a plain repeat. */
    memset(f, 0x5A, sizeof f);
    forger.counter = tx.counter;
    assert_int_equal(e2e_protect(&forger, f, 8u), 0);
    assert_int_equal(e2e_check(&rx, f, 8u), e2e_status_ok);
    memset(d, 5, sizeof d);
    assert_int_equal(e2e_protect(&tx, d, 8u), 0);
    assert_int_equal(e2e_check(&rx, d, 8u), e2e_status_repeated);
    assert_int_equal(rx.conflicts, 1u);
    memset(d, 6, sizeof d);
    assert_int_equal(e2e_protect(&tx, d, 8u), 0);
    assert_int_equal(e2e_check(&rx, d, 8u), e2e_status_ok);
    assert_int_equal(e2e_check(&rx, d, 8u), e2e_status_repeated); /* the same bytes twice */
    assert_int_equal(rx.conflicts, 1u);
    /* A genuine restart (the sender begins again at 12): the first frame is the candidate, the
     * second confirms it, the third is ok: one frame dropped, as before the change. */
    tx.counter = 12u;
    for (k = 0u; k < 3u; k++) {
        memset(d, (int)(20u + k), sizeof d);
        assert_int_equal(e2e_protect(&tx, d, 8u), 0);
        assert_int_equal(e2e_check(&rx, d, 8u), k == 0u   ? e2e_status_wrong_sequence
                                                : k == 1u ? e2e_status_ok_some_lost
                                                          : e2e_status_ok);
    }
}

static void test_config_errors(void **state)
{
    e2e_rx_t rx;
    (void)state;
    assert_int_equal(e2e_rx_init(&rx, 1u, 0u), -1);
    assert_int_equal(rx.max_delta_counter, 1u);
    assert_int_equal(e2e_rx_init(&rx, 1u, 15u), -1);
    assert_int_equal(e2e_rx_init(&rx, 1u, 14u), 0);
    assert_int_equal(e2e_rx_init_profile(&rx, e2e_profile_02, 1u, 15u), 0);
    assert_int_equal(e2e_rx_init_profile(&rx, e2e_profile_02, 1u, 16u), -1);
    assert_int_equal(rx.max_delta_counter, 1u);
    assert_int_equal(e2e_rx_init_profile(&rx, (e2e_profile_t)7, 1u, 3u), -1);
    assert_int_equal(rx.profile, (uint8_t)e2e_profile_01);
    {
        e2e_tx_t tx;
        assert_int_equal(e2e_tx_init_profile(&tx, (e2e_profile_t)0, 1u), -1);
        assert_int_equal(tx.profile, (uint8_t)e2e_profile_01);
    }
    assert_string_equal(e2e_status_name(e2e_status_ok_some_lost), "ok_some_lost");
    assert_true(e2e_status_usable(e2e_status_initial));
    assert_false(e2e_status_usable(e2e_status_repeated));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check_values),
        cmocka_unit_test(test_p01_crc_definition),
        cmocka_unit_test(test_p02_crc_definition),
        cmocka_unit_test(test_p02_bit_errors_detected),
        cmocka_unit_test(test_p01_bit_errors),
        cmocka_unit_test(test_wrong_data_id_detected),
        cmocka_unit_test(test_profile_mismatch),
        cmocka_unit_test(test_counter_classification),
        cmocka_unit_test(test_sender_wraps_mod_15),
        cmocka_unit_test(test_p02_counter_mod_16),
        cmocka_unit_test(test_forged_frame_costs_no_genuine),
        cmocka_unit_test(test_config_errors),
        cmocka_unit_test(test_crc32_table_equals_bitwise),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
