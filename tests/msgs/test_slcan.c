/*
 * tests/msgs/test_slcan.c - the SLCAN line codec (msgs/slcan.h).
 *
 * Round trips of every dlc and the id extremes, classic and CAN FD (every one of the 16 FD DLCs,
 * with and without bit rate switch), lines written out by hand from the Lawicel format and from
 * python-can's slcan interface ('d'/'b' lines), then every malformed class of the header, each with the EXACT counters it must leave
 * (the whole slcan_err_t is compared, so a line counted twice or in the wrong class fails), '\n'
 * tolerance, the adapter command lines and answers, and a burst of 10,000 pseudo-random bytes
 * followed by a valid frame. Every bound is exact: the codec is deterministic and counts lines.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "msgs/slcan.h"

/* Feeds n bytes; returns the event of the last byte, counts the frames in *frames (may be NULL)
 * and keeps the last frame in *last. */
static slcan_ev_t feed(slcan_rx_t *rx, const char *s, size_t n, can_codec_frame_t *last,
                       unsigned *frames)
{
    slcan_ev_t ev = slcan_ev_none;
    size_t i;
    for (i = 0u; i < n; i++) {
        can_codec_frame_t f;
        ev = slcan_rx_put(rx, (uint8_t)s[i], &f);
        if (ev == slcan_ev_frame) {
            if (last != NULL) {
                *last = f;
            }
            if (frames != NULL) {
                (*frames)++;
            }
        }
    }
    return ev;
}

static slcan_ev_t feed_str(slcan_rx_t *rx, const char *s)
{
    return feed(rx, s, strlen(s), NULL, NULL);
}

static void assert_err_equal(const slcan_err_t *a, const slcan_err_t *b)
{
    assert_int_equal(a->lines, b->lines);
    assert_int_equal(a->frames, b->frames);
    assert_int_equal(a->too_long, b->too_long);
    assert_int_equal(a->bad_char, b->bad_char);
    assert_int_equal(a->bad_hex, b->bad_hex);
    assert_int_equal(a->bad_len, b->bad_len);
    assert_int_equal(a->unknown, b->unknown);
    assert_int_equal(a->ext_or_rtr, b->ext_or_rtr);
    assert_int_equal(a->cmds, b->cmds);
    assert_int_equal(a->acks, b->acks);
    assert_int_equal(a->naks, b->naks);
    assert_int_equal(a->fd_frames, b->fd_frames);
}

/* The header's invariant: every line ended by '\r' counts in exactly one of ten counters. */
static void assert_lines_partitioned(const slcan_err_t *e)
{
    const uint64_t sum = (uint64_t)e->frames + e->fd_frames + e->too_long + e->bad_char +
                         e->bad_hex + e->bad_len + e->unknown + e->ext_or_rtr + e->cmds + e->acks;
    assert_int_equal(sum, e->lines);
}

static void frames_equal(const can_codec_frame_t *a, const can_codec_frame_t *b)
{
    assert_int_equal(a->id, b->id);
    assert_int_equal(a->dlc, b->dlc);
    assert_memory_equal(a->data, b->data, a->dlc);
}

/* Every dlc 0..8 with ids 0, 1, 0x400, 0x7FE, 0x7FF: encode -> parse gives the same frame; the
 * line is 5 + 2 dlc + 1 characters ("tIIIL", the data, '\r'), never more than SLCAN_FRAME_CHARS. */
static void test_round_trip(void **state)
{
    static const uint32_t ids[] = {0u, 1u, 0x400u, 0x7FEu, 0x7FFu};
    (void)state;
    for (unsigned k = 0u; k < sizeof ids / sizeof ids[0]; k++) {
        for (uint8_t dlc = 0u; dlc <= 8u; dlc++) {
            slcan_rx_t rx;
            can_codec_frame_t f, g;
            char buf[SLCAN_FRAME_CHARS + 1u];
            unsigned n_frames = 0u;
            memset(&f, 0, sizeof f);
            f.id = ids[k];
            f.dlc = dlc;
            for (unsigned i = 0u; i < dlc; i++) {
                f.data[i] = (uint8_t)(0x5Au ^ (37u * i + 11u * k + dlc)); /* varied bytes */
            }
            if (dlc == 8u) {
                f.data[0] = 0x00u;
                f.data[7] = 0xFFu;
            }
            const size_t n = slcan_encode(&f, buf, sizeof buf);
            assert_int_equal(n, 5u + 2u * dlc + 1u);
            assert_true(n <= SLCAN_FRAME_CHARS);
            assert_int_equal(buf[n - 1u], '\r');
            assert_int_equal(buf[n], '\0');
            slcan_rx_init(&rx);
            assert_int_equal(feed(&rx, buf, n, &g, &n_frames), slcan_ev_frame);
            assert_int_equal(n_frames, 1u);
            frames_equal(&f, &g);
            assert_int_equal(rx.err.lines, 1u);
            assert_int_equal(rx.err.frames, 1u);
            assert_lines_partitioned(&rx.err);
        }
    }
}

/* One line by hand from the format: id 0x123, dlc 2, data AB 0C -> "t1232AB0C\r" (upper-case
 * hex sent); the same line in lower case parses to the same frame. */
static void test_line_by_hand(void **state)
{
    can_codec_frame_t f, g;
    slcan_rx_t rx;
    char buf[SLCAN_FRAME_CHARS + 1u];
    (void)state;
    memset(&f, 0, sizeof f);
    f.id = 0x123u;
    f.dlc = 2u;
    f.data[0] = 0xABu;
    f.data[1] = 0x0Cu;
    assert_int_equal(slcan_encode(&f, buf, sizeof buf), 10u);
    assert_string_equal(buf, "t1232AB0C\r");
    slcan_rx_init(&rx);
    assert_int_equal(feed(&rx, "t7ff2ab0c\r", 10u, &g, NULL), slcan_ev_frame);
    assert_int_equal(g.id, 0x7FFu);
    assert_int_equal(g.data[0], 0xABu);
    assert_int_equal(g.data[1], 0x0Cu);
}

/* The 16 CAN FD data lengths, by DLC (ISO 11898-1), written out here from the standard. */
static const unsigned fd_lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

/* Feeds n bytes; the event of the last byte, FD frames counted in *n_fd. */
static slcan_ev_t feed_fd(slcan_rx_t *rx, const char *s, size_t n, unsigned *n_fd)
{
    slcan_ev_t ev = slcan_ev_none;
    for (size_t i = 0u; i < n; i++) {
        ev = slcan_rx_put(rx, (uint8_t)s[i], NULL);
        *n_fd += ev == slcan_ev_fd_frame;
    }
    return ev;
}

/* Every CAN FD DLC 0..F with ids 0, 0x400, 0x7FF, with and without bit rate switch: encode ->
 * parse gives the same id, length, data and brs; the line is 5 + 2 len + 1 characters, its first
 * 'b' (brs) or 'd', its DLC digit the DLC, never more than SLCAN_FD_FRAME_CHARS; the data bytes
 * after len of the frame delivered are 0. */
static void test_fd_round_trip(void **state)
{
    static const uint32_t ids[] = {0u, 0x400u, 0x7FFu};
    static const char hex[] = "0123456789ABCDEF";
    (void)state;
    for (unsigned k = 0u; k < sizeof ids / sizeof ids[0]; k++) {
        for (unsigned dlc = 0u; dlc < 16u; dlc++) {
            for (int brs = 0; brs <= 1; brs++) {
                slcan_rx_t rx;
                can_fd_frame_t f;
                char buf[SLCAN_FD_FRAME_CHARS + 1u];
                unsigned n_fd = 0u;
                memset(&f, 0, sizeof f);
                f.id = ids[k];
                f.len = (uint8_t)fd_lens[dlc];
                for (unsigned i = 0u; i < f.len; i++) {
                    f.data[i] = (uint8_t)(0xA5u ^ (29u * i + 7u * k + dlc));
                }
                const size_t n = slcan_encode_fd(&f, brs, buf, sizeof buf);
                assert_int_equal(n, 5u + 2u * f.len + 1u);
                assert_true(n <= SLCAN_FD_FRAME_CHARS);
                assert_int_equal(buf[0], brs ? 'b' : 'd');
                assert_int_equal(buf[4], hex[dlc]);
                assert_int_equal(buf[n - 1u], '\r');
                assert_int_equal(buf[n], '\0');
                slcan_rx_init(&rx);
                memset(rx.fd.data, 0xEE, sizeof rx.fd.data); /* must be overwritten with zeros */
                assert_int_equal(feed_fd(&rx, buf, n, &n_fd), slcan_ev_fd_frame);
                assert_int_equal(n_fd, 1u);
                const can_fd_frame_t *g = slcan_rx_fd(&rx);
                assert_int_equal(g->id, f.id);
                assert_int_equal(g->len, f.len);
                assert_memory_equal(g->data, f.data, sizeof f.data);
                assert_int_equal(slcan_rx_fd_brs(&rx), brs);
                assert_int_equal(rx.err.lines, 1u);
                assert_int_equal(rx.err.fd_frames, 1u);
                assert_int_equal(rx.err.frames, 0u);
                assert_lines_partitioned(&rx.err);
            }
        }
    }
}

/* Lines as python-can 4.6.1's slcan interface writes them (its send(): "b%03X%X" + data.hex()
 * upper, the DLC digit len2dlc(len)): a 24-byte frame 0x0C4 with bit rate switch 00 01 .. 17 is
 * "b0C4C000102...17\r" (DLC C = 24 bytes); 12 bytes of AB on 0x7FF without is "d7FF9AB..AB\r".
 * The lower-case form of a line parses to the same frame (python-can reads either). */
static void test_fd_line_by_hand(void **state)
{
    can_fd_frame_t f;
    slcan_rx_t rx;
    char buf[SLCAN_FD_FRAME_CHARS + 1u];
    unsigned n_fd = 0u;
    (void)state;
    memset(&f, 0, sizeof f);
    f.id = 0x0C4u;
    f.len = 24u;
    for (unsigned i = 0u; i < 24u; i++) {
        f.data[i] = (uint8_t)i;
    }
    assert_int_equal(slcan_encode_fd(&f, 1, buf, sizeof buf), 54u);
    assert_string_equal(buf, "b0C4C000102030405060708090A0B0C0D0E0F1011121314151617\r");
    memset(&f, 0, sizeof f);
    f.id = 0x7FFu;
    f.len = 12u;
    memset(f.data, 0xAB, 12u);
    assert_int_equal(slcan_encode_fd(&f, 0, buf, sizeof buf), 30u);
    assert_string_equal(buf, "d7FF9ABABABABABABABABABABABAB\r");
    slcan_rx_init(&rx);
    assert_int_equal(feed_fd(&rx, "b0c4900112233445566778899aabb\r", 30u, &n_fd), slcan_ev_fd_frame);
    assert_int_equal(slcan_rx_fd(&rx)->id, 0x0C4u);
    assert_int_equal(slcan_rx_fd(&rx)->len, 12u);
    assert_int_equal(slcan_rx_fd(&rx)->data[11], 0xBBu);
    assert_int_equal(slcan_rx_fd_brs(&rx), 1);
    /* a classic frame between FD frames leaves the FD frame alone and counts apart */
    assert_int_equal(feed_str(&rx, "t0211AA\r"), slcan_ev_frame);
    assert_int_equal(slcan_rx_fd(&rx)->data[11], 0xBBu);
    assert_int_equal(feed_fd(&rx, "d0C10\r", 6u, &n_fd), slcan_ev_fd_frame);
    assert_int_equal(slcan_rx_fd(&rx)->len, 0u);
    assert_int_equal(slcan_rx_fd(&rx)->data[0], 0u);
    assert_int_equal(slcan_rx_fd_brs(&rx), 0);
    assert_int_equal(n_fd, 2u);
    assert_int_equal(rx.err.fd_frames, 2u);
    assert_int_equal(rx.err.frames, 1u);
    assert_lines_partitioned(&rx.err);
}

/* Characters of one period, recounted from the line format and the frame lengths of
 * docs/wire.md: 2 joints 2 + 4 classic lines of "tIIIL" + 16 hex + '\r' = 22; 1, 3, 4 joints one
 * 'b' line each way of 5 + 2 len + 1 with len (CMD, STATE) = (12, 24), (20, 32), (24, 48). */
static void test_period_chars(void **state)
{
    (void)state;
    assert_int_equal(slcan_period_chars(2u), 6u * 22u);
    assert_int_equal(slcan_period_chars(1u), (6u + 24u) + (6u + 48u));
    assert_int_equal(slcan_period_chars(3u), (6u + 40u) + (6u + 64u));
    assert_int_equal(slcan_period_chars(4u), (6u + 48u) + (6u + 96u));
    assert_int_equal(slcan_period_chars(0u), 0u);
    assert_int_equal(slcan_period_chars(5u), 0u);
    /* with #auth=: the authenticated frames' lengths (CMD_A, STATE_A) = (20, 32), (24, 32),
     * (32, 48), (32, 48) for 1..4 joints, two joints included */
    assert_int_equal(slcan_period_chars_auth(1u), (6u + 40u) + (6u + 64u));
    assert_int_equal(slcan_period_chars_auth(2u), (6u + 48u) + (6u + 64u));
    assert_int_equal(slcan_period_chars_auth(3u), (6u + 64u) + (6u + 96u));
    assert_int_equal(slcan_period_chars_auth(4u), (6u + 64u) + (6u + 96u));
    assert_int_equal(slcan_period_chars_auth(0u), 0u);
    assert_int_equal(slcan_period_chars_auth(5u), 0u);
}

/* slcan_encode_fd refuses (0, nothing written) an id above 0x7FF, every length that is no CAN FD
 * length (9..11, 13, 63, 65 and all others of 0..255 outside the table), and a buffer one byte
 * short of the line plus its NUL; the exact size works. */
static void test_fd_encode_refuses(void **state)
{
    can_fd_frame_t f;
    char buf[SLCAN_FD_FRAME_CHARS + 1u];
    (void)state;
    memset(&f, 0, sizeof f);
    memset(buf, 'x', sizeof buf);
    f.id = 0x800u;
    f.len = 8u;
    assert_int_equal(slcan_encode_fd(&f, 1, buf, sizeof buf), 0u);
    f.id = 0x7FFu;
    for (unsigned len = 0u; len < 256u; len++) {
        int is_fd = 0;
        for (unsigned d = 0u; d < 16u; d++) {
            is_fd |= fd_lens[d] == len;
        }
        f.len = (uint8_t)len;
        if (!is_fd) {
            assert_int_equal(slcan_encode_fd(&f, 1, buf, sizeof buf), 0u);
        }
    }
    assert_int_equal(buf[0], 'x');
    f.len = 64u;
    assert_int_equal(slcan_encode_fd(&f, 0, buf, SLCAN_FD_FRAME_CHARS), 0u);
    assert_int_equal(buf[0], 'x');
    assert_int_equal(slcan_encode_fd(&f, 0, buf, SLCAN_FD_FRAME_CHARS + 1u), SLCAN_FD_FRAME_CHARS);
}

/* slcan_encode refuses (0, nothing written) an id above 0x7FF, a dlc above 8 and a buffer one
 * byte short of the line plus its NUL; the exact size works. */
static void test_encode_refuses(void **state)
{
    can_codec_frame_t f;
    char buf[SLCAN_FRAME_CHARS + 1u];
    (void)state;
    memset(&f, 0, sizeof f);
    memset(buf, 'x', sizeof buf);
    f.id = 0x800u;
    f.dlc = 1u;
    assert_int_equal(slcan_encode(&f, buf, sizeof buf), 0u);
    f.id = 0x7FFu;
    f.dlc = 9u;
    assert_int_equal(slcan_encode(&f, buf, sizeof buf), 0u);
    f.dlc = 8u;
    assert_int_equal(slcan_encode(&f, buf, SLCAN_FRAME_CHARS), 0u); /* no room for the NUL */
    assert_int_equal(buf[0], 'x');
    assert_int_equal(slcan_encode(&f, buf, SLCAN_FRAME_CHARS + 1u), SLCAN_FRAME_CHARS);
    f.dlc = 0u;
    assert_int_equal(slcan_encode(&f, buf, 6u), 0u);
    assert_int_equal(slcan_encode(&f, buf, 7u), 6u);
    assert_string_equal(buf, "t7FF0\r");
}

/* One malformed class: the line (with its '\r'), the counter it must raise (a field of the
 * expected slcan_err_t), and that it delivers nothing. */
typedef struct {
    const char *line;
    size_t len; /* 0: strlen */
    size_t counter; /* offsetof(slcan_err_t, ...) */
} bad_case_t;

#define A50 "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA"
#define ERR_AT(e, off) (*(uint32_t *)(void *)((char *)(e) + (off)))

static void test_malformed_classes(void **state)
{
    static const bad_case_t cases[] = {
        /* too long (test_line_bound has the exact boundary), counted once: 150 characters */
        {A50 A50 A50 "\r", 0u, offsetof(slcan_err_t, too_long)},
        /* a long line with a bad byte too: too_long comes first */
        {"t12380011223344556677\x01\x80\x80\x80\x80\x80\x80\x80\x80\x80\x80" A50 A50 A50 "\r", 0u,
         offsetof(slcan_err_t, too_long)},
        /* bytes above 0x7E, DEL, control characters, '\a' inside a line */
        {"t1231\x80" "0\r", 0u, offsetof(slcan_err_t, bad_char)},
        {"t1231\xff\r", 0u, offsetof(slcan_err_t, bad_char)},
        {"t1230\x7f\r", 0u, offsetof(slcan_err_t, bad_char)},
        {"\x01\r", 0u, offsetof(slcan_err_t, bad_char)},
        {"t12\t30\r", 0u, offsetof(slcan_err_t, bad_char)},
        {"t1\a230\r", 0u, offsetof(slcan_err_t, bad_char)},
        {"t123\0" "0\r", 7u, offsetof(slcan_err_t, bad_char)},
        /* bad hex: in the id, the dlc, the data */
        {"t12G0\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"tx230\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"t123G00\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"t1232ABCG\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"t1238001122334455667 \r", 0u, offsetof(slcan_err_t, bad_hex)},
        /* dlc / length: too short for a head, dlc 9 and F, data one digit short / long / absent */
        {"t123\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t123900112233445566778\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t123F\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t1232ABC\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t1232ABCDE\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t1238\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"t1230AB\r", 0u, offsetof(slcan_err_t, bad_len)},
        /* id above the maximum: 0x800 and 0xFFF standard, 0x20000000 extended */
        {"t8000\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"tFFF100\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"T200000000\r", 0u, offsetof(slcan_err_t, bad_len)},
        /* extended and remote frames: well formed, never delivered (the longest legal line: 26) */
        {"T1FFFFFFF80011223344556677\r", 0u, offsetof(slcan_err_t, ext_or_rtr)},
        {"T000000000\r", 0u, offsetof(slcan_err_t, ext_or_rtr)},
        {"r1238\r", 0u, offsetof(slcan_err_t, ext_or_rtr)},
        {"R1234567G0\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"R123456780\r", 0u, offsetof(slcan_err_t, ext_or_rtr)},
        {"r12380011\r", 0u, offsetof(slcan_err_t, bad_len)}, /* remote frames carry no data */
        /* unknown commands, and commands with a wrong argument */
        {"Q\r", 0u, offsetof(slcan_err_t, unknown)},
        {"hello\r", 0u, offsetof(slcan_err_t, unknown)},
        {"S9\r", 0u, offsetof(slcan_err_t, unknown)},
        {"S\r", 0u, offsetof(slcan_err_t, unknown)},
        {"O1\r", 0u, offsetof(slcan_err_t, unknown)},
        {"s03\r", 0u, offsetof(slcan_err_t, unknown)},
        {"M0000000G\r", 0u, offsetof(slcan_err_t, unknown)},
        {"Z2\r", 0u, offsetof(slcan_err_t, unknown)},
        {"zz\r", 0u, offsetof(slcan_err_t, unknown)},
        /* CAN FD lines: the same checks, the DLC digit 0..F naming 0..8, 12, .., 64 bytes */
        {"d\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"b123\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"d12G0\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"b123G\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"b8000\r", 0u, offsetof(slcan_err_t, bad_len)},                    /* id above 0x7FF */
        {"d1239" "0011223344556677889900\r", 0u, offsetof(slcan_err_t, bad_len)}, /* 11 of 12 */
        {"d1239" "00112233445566778899001122\r", 0u, offsetof(slcan_err_t, bad_len)}, /* 13 */
        {"b1239" "001122334455667788990G\r", 0u, offsetof(slcan_err_t, bad_len)}, /* length first */
        {"b1239" "0011223344556677889900G1\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"b1231\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"bFFF0\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"D1FFFFFFF0\r", 0u, offsetof(slcan_err_t, ext_or_rtr)},               /* extended FD */
        {"B1FFFFFFF1AB\r", 0u, offsetof(slcan_err_t, ext_or_rtr)},
        {"B200000000\r", 0u, offsetof(slcan_err_t, bad_len)},
        {"D0000000G0\r", 0u, offsetof(slcan_err_t, bad_hex)},
        {"B0000000090011\r", 0u, offsetof(slcan_err_t, bad_len)},
    };
    (void)state;
    for (unsigned k = 0u; k < sizeof cases / sizeof cases[0]; k++) {
        const bad_case_t *c = &cases[k];
        const size_t n = c->len != 0u ? c->len : strlen(c->line);
        slcan_rx_t rx;
        slcan_err_t want;
        unsigned n_frames = 0u;
        slcan_rx_init(&rx);
        memset(&want, 0, sizeof want);
        ERR_AT(&want, c->counter) = 1u;
        want.lines = 1u;
        assert_int_equal(feed(&rx, c->line, n, NULL, &n_frames), slcan_ev_none);
        assert_int_equal(n_frames, 0u);
        assert_err_equal(&rx.err, &want);
        /* and the next good line comes through */
        assert_int_equal(feed_str(&rx, "t02180011223344556677\r"), slcan_ev_frame);
        assert_lines_partitioned(&rx.err);
    }
}

/* SLCAN_LINE_MAX characters are a line (here an unknown one), one more is too long; a line of
 * 5000 characters is counted once. */
static void test_line_bound(void **state)
{
    static char buf[5001];
    slcan_rx_t rx;
    (void)state;
    slcan_rx_init(&rx);
    memset(buf, 'A', sizeof buf);
    buf[SLCAN_LINE_MAX] = '\r';
    assert_int_equal(feed(&rx, buf, SLCAN_LINE_MAX + 1u, NULL, NULL), slcan_ev_none);
    assert_int_equal(rx.err.unknown, 1u);
    assert_int_equal(rx.err.too_long, 0u);
    memset(buf, 'A', sizeof buf);
    buf[SLCAN_LINE_MAX + 1u] = '\r';
    (void)feed(&rx, buf, SLCAN_LINE_MAX + 2u, NULL, NULL);
    assert_int_equal(rx.err.too_long, 1u);
    memset(buf, 'A', sizeof buf);
    buf[5000] = '\r';
    (void)feed(&rx, buf, 5001u, NULL, NULL);
    assert_int_equal(rx.err.too_long, 2u);
    assert_int_equal(rx.err.lines, 3u);
    assert_int_equal(feed_str(&rx, "t0210\r"), slcan_ev_frame);
    /* the longest legal line, an extended CAN FD frame of 64 bytes (138 characters), is a line */
    memset(buf, '0', sizeof buf);
    buf[0] = 'B';
    buf[9] = 'F';
    buf[138] = '\r';
    (void)feed(&rx, buf, 139u, NULL, NULL);
    assert_int_equal(rx.err.ext_or_rtr, 1u);
    assert_int_equal(rx.err.too_long, 2u);
}

/* '\n' anywhere is ignored: "\r\n", "\n\r" and a '\n' inside a line change nothing. */
static void test_newline_tolerance(void **state)
{
    slcan_rx_t rx;
    can_codec_frame_t g;
    unsigned n = 0u;
    (void)state;
    slcan_rx_init(&rx);
    const char s[] = "t0211AA\r\nt0211BB\n\r\n\nt02\n11CC\r";
    assert_int_equal(feed(&rx, s, sizeof s - 1u, &g, &n), slcan_ev_frame);
    assert_int_equal(n, 3u);
    assert_int_equal(g.data[0], 0xCCu);
    assert_int_equal(rx.err.lines, 3u);
    assert_int_equal(rx.err.frames, 3u);
    assert_int_equal(rx.err.acks, 0u); /* "\n\r" is no empty line: the '\n' was not counted */
}

/* Adapter commands come out as slcan_ev_cmd with their text; '\r' alone, "z", "Z" are acks,
 * '\a' at a line start a nak (not a line). */
static void test_commands_and_answers(void **state)
{
    static const char *const cmds[] = {"O", "C", "L", "S0", "S8", "s031C", "V", "v", "N", "F",
                                       "Z0", "Z1", "M00000000", "mFFFFFFFF", "X1"};
    slcan_rx_t rx;
    char line[16];
    (void)state;
    slcan_rx_init(&rx);
    assert_string_equal(slcan_rx_line(&rx), "");
    for (unsigned k = 0u; k < sizeof cmds / sizeof cmds[0]; k++) {
        const size_t n = strlen(cmds[k]);
        memcpy(line, cmds[k], n);
        line[n] = '\r';
        assert_int_equal(feed(&rx, line, n + 1u, NULL, NULL), slcan_ev_cmd);
        assert_string_equal(slcan_rx_line(&rx), cmds[k]);
    }
    assert_int_equal(rx.err.cmds, sizeof cmds / sizeof cmds[0]);
    assert_int_equal(slcan_rx_put(&rx, '\r', NULL), slcan_ev_ack);
    assert_int_equal(feed_str(&rx, "z\r"), slcan_ev_ack);
    assert_int_equal(feed_str(&rx, "Z\r"), slcan_ev_ack);
    assert_int_equal(slcan_rx_put(&rx, '\a', NULL), slcan_ev_nak);
    assert_int_equal(slcan_rx_put(&rx, '\a', NULL), slcan_ev_nak);
    assert_int_equal(rx.err.acks, 3u);
    assert_int_equal(rx.err.naks, 2u);
    assert_int_equal(rx.err.lines, sizeof cmds / sizeof cmds[0] + 3u);
    assert_lines_partitioned(&rx.err);
    /* a frame with out == NULL is counted, not written */
    assert_int_equal(feed_str(&rx, "t0210\r"), slcan_ev_frame);
    assert_int_equal(rx.err.frames, 1u);
}

/* xorshift32: reproducible noise with every byte value. */
static uint32_t next_rand(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}

/* 10,000 pseudo-random bytes (three seeds), one '\r' that ends the noise's last line, then a
 * valid frame: the frame comes through unchanged; every '\r' of the noise ended exactly one
 * line (lines = '\r' count + 2, exact), and the lines are partitioned. */
static void test_noise_then_frame(void **state)
{
    static const uint32_t seeds[] = {1u, 0xC0FFEEu, 0x9E3779B9u};
    static char noise[10000];
    (void)state;
    for (unsigned k = 0u; k < sizeof seeds / sizeof seeds[0]; k++) {
        slcan_rx_t rx;
        can_codec_frame_t f, g;
        char buf[SLCAN_FRAME_CHARS + 1u];
        uint32_t s = seeds[k], n_cr = 0u;
        slcan_ev_t ev = slcan_ev_none;
        for (unsigned i = 0u; i < sizeof noise; i++) {
            noise[i] = (char)(next_rand(&s) & 0xFFu);
            n_cr += noise[i] == '\r';
        }
        slcan_rx_init(&rx);
        (void)feed(&rx, noise, sizeof noise, NULL, NULL);
        assert_int_equal(slcan_rx_put(&rx, '\r', NULL) == slcan_ev_frame, 0);
        memset(&f, 0, sizeof f);
        f.id = 0x029u;
        f.dlc = 8u;
        memcpy(f.data, "\x12\x34\x56\x78\x9a\xbc\xde\xf0", 8u);
        const size_t n = slcan_encode(&f, buf, sizeof buf);
        for (size_t i = 0u; i < n; i++) {
            ev = slcan_rx_put(&rx, (uint8_t)buf[i], &g);
        }
        assert_int_equal(ev, slcan_ev_frame);
        frames_equal(&f, &g);
        assert_int_equal(rx.err.lines, n_cr + 2u);
        assert_lines_partitioned(&rx.err);
        {
            can_fd_frame_t h;
            char line[SLCAN_FD_FRAME_CHARS + 1u];
            unsigned n_fd = 0u;
            memset(&h, 0, sizeof h);
            h.id = 0x0D4u;
            h.len = 48u;
            memset(h.data, 0x5C, 48u);
            const size_t m = slcan_encode_fd(&h, 1, line, sizeof line);
            assert_int_equal(feed_fd(&rx, line, m, &n_fd), slcan_ev_fd_frame);
            assert_memory_equal(slcan_rx_fd(&rx)->data, h.data, sizeof h.data);
        }
        assert_true(rx.err.too_long > 0u); /* noise lines average 256 bytes: most are too long */
    }
}

/* Counters saturate at UINT32_MAX instead of wrapping. */
static void test_counters_saturate(void **state)
{
    slcan_rx_t rx;
    (void)state;
    slcan_rx_init(&rx);
    rx.err.lines = UINT32_MAX;
    rx.err.acks = UINT32_MAX;
    assert_int_equal(slcan_rx_put(&rx, '\r', NULL), slcan_ev_ack);
    assert_int_equal(rx.err.lines, UINT32_MAX);
    assert_int_equal(rx.err.acks, UINT32_MAX);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_line_by_hand),
        cmocka_unit_test(test_encode_refuses),
        cmocka_unit_test(test_fd_round_trip),
        cmocka_unit_test(test_fd_line_by_hand),
        cmocka_unit_test(test_fd_encode_refuses),
        cmocka_unit_test(test_period_chars),
        cmocka_unit_test(test_malformed_classes),
        cmocka_unit_test(test_line_bound),
        cmocka_unit_test(test_newline_tolerance),
        cmocka_unit_test(test_commands_and_answers),
        cmocka_unit_test(test_noise_then_frame),
        cmocka_unit_test(test_counters_saturate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
