/*
 * tests/fuzz/fuzz_slcan.c - libFuzzer target: a byte stream -> the SLCAN line receiver of
 * msgs/slcan.h (slcan_rx_put), byte by byte, every byte value allowed.
 *
 * Input: the raw bytes, fed in order (no framing of the input: the stream is the input).
 *
 * Invariants (abort on violation), each checked against this file's own view of the stream (the
 * bytes of the current line since the last '\r', '\n' left out), not against the parser's state:
 *   - the counters never decrease, and after every byte lines = frames + fd_frames + too_long +
 *     bad_char + bad_hex + bad_len + unknown + ext_or_rtr + cmds + acks (each line counts in one
 *     class);
 *     lines = the number of '\r' fed, naks = the number of slcan_ev_nak returned;
 *   - an event other than none comes only from '\r' (frame, fd frame, cmd, ack) or '\a' (nak), a nak only
 *     when '\a' starts a line, and never for a line longer than SLCAN_LINE_MAX or holding a byte
 *     outside 0x20..0x7E (then exactly too_long or bad_char rises, in that order of precedence);
 *   - a delivered frame has id <= 0x7FF and dlc <= 8, and slcan_encode of it gives exactly the
 *     line's text in upper case plus '\r' (so nothing of the line was lost or invented), and a
 *     second receiver fed that encoding delivers the same frame;
 *   - a delivered CAN FD frame came from a line starting 'd' or 'b' (slcan_rx_fd_brs says which),
 *     has id <= 0x7FF and one of the 16 CAN FD lengths, its bytes after the length 0, and
 *     slcan_encode_fd of it gives exactly the line's text (hex in upper case) plus '\r', which a
 *     second receiver delivers as the same FD frame;
 *   - a delivered command's slcan_rx_line is exactly the line's text;
 *   - an ack is a line "", "z" or "Z".
 */
#include <string.h>

#include "msgs/slcan.h"
#include "tests/fuzz/fuzz_common.h"

#define VIEW_MAX 160u /* this file's copy of the line: enough to see it pass SLCAN_LINE_MAX */

typedef struct {
    char text[VIEW_MAX];
    size_t len;      /* characters of the line ('\n' excluded), may exceed VIEW_MAX */
    int bad;         /* a byte outside 0x20..0x7E (other than '\n') */
} view_t;

static uint32_t sum10(const slcan_err_t *e)
{
    return e->frames + e->fd_frames + e->too_long + e->bad_char + e->bad_hex + e->bad_len +
           e->unknown + e->ext_or_rtr + e->cmds + e->acks;
}

static char upper(char c)
{
    return c >= 'a' && c <= 'f' ? (char)(c - 'a' + 'A') : c;
}

/* The line's text, hex in upper case, first character as it is, against an encoding. */
static void check_text(const view_t *v, const char *buf, size_t n)
{
    size_t i;
    FUZZ_CHECK(n == v->len + 1u && v->len > 0u, "encoding has the line's length");
    FUZZ_CHECK(buf[0] == v->text[0], "encoding has the line's kind");
    for (i = 1u; i < v->len; i++) {
        FUZZ_CHECK(buf[i] == upper(v->text[i]), "encoding is the line in upper case");
    }
}

static void check_frame(const view_t *v, const can_codec_frame_t *f)
{
    char buf[SLCAN_FRAME_CHARS + 1u];
    size_t n, i;
    slcan_rx_t rx2;
    can_codec_frame_t g;
    slcan_ev_t ev = slcan_ev_none;
    FUZZ_CHECK(f->id <= 0x7FFu && f->dlc <= 8u, "frame id and dlc in range");
    n = slcan_encode(f, buf, sizeof buf);
    check_text(v, buf, n);
    slcan_rx_init(&rx2);
    memset(&g, 0, sizeof g);
    for (i = 0u; i < n; i++) {
        ev = slcan_rx_put(&rx2, (uint8_t)buf[i], &g);
    }
    FUZZ_CHECK(ev == slcan_ev_frame && g.id == f->id && g.dlc == f->dlc &&
                   memcmp(g.data, f->data, f->dlc) == 0,
               "re-encoded frame parses to the same frame");
}

static void check_fd_frame(const view_t *v, const slcan_rx_t *rx)
{
    static const unsigned lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    const can_fd_frame_t *f = slcan_rx_fd(rx);
    char buf[SLCAN_FD_FRAME_CHARS + 1u];
    slcan_rx_t rx2;
    slcan_ev_t ev = slcan_ev_none;
    size_t n, i;
    int len_ok = 0;
    for (i = 0u; i < 16u; i++) {
        len_ok |= lens[i] == f->len;
    }
    FUZZ_CHECK(f->id <= 0x7FFu && len_ok, "FD frame id and length in range");
    FUZZ_CHECK((v->text[0] == 'b') == (slcan_rx_fd_brs(rx) == 1) &&
                   (v->text[0] == 'b' || v->text[0] == 'd'),
               "an FD frame comes from a 'b' (brs) or 'd' line");
    for (i = f->len; i < CAN_FD_MAX_LEN; i++) {
        FUZZ_CHECK(f->data[i] == 0u, "FD bytes after the length are 0");
    }
    n = slcan_encode_fd(f, slcan_rx_fd_brs(rx), buf, sizeof buf);
    check_text(v, buf, n);
    slcan_rx_init(&rx2);
    for (i = 0u; i < n; i++) {
        ev = slcan_rx_put(&rx2, (uint8_t)buf[i], NULL);
    }
    FUZZ_CHECK(ev == slcan_ev_fd_frame && slcan_rx_fd(&rx2)->id == f->id &&
                   slcan_rx_fd(&rx2)->len == f->len &&
                   memcmp(slcan_rx_fd(&rx2)->data, f->data, CAN_FD_MAX_LEN) == 0 &&
                   slcan_rx_fd_brs(&rx2) == slcan_rx_fd_brs(rx),
               "re-encoded FD frame parses to the same frame");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    slcan_rx_t rx;
    view_t v;
    uint32_t n_cr = 0u, n_nak = 0u;
    slcan_err_t prev;
    size_t i;
    FUZZ_SELFTEST(data, size);
    slcan_rx_init(&rx);
    memset(&v, 0, sizeof v);
    prev = rx.err;
    for (i = 0u; i < size; i++) {
        const uint8_t b = data[i];
        const int at_start = v.len == 0u && !v.bad;
        can_codec_frame_t f;
        slcan_ev_t ev;
        memset(&f, 0, sizeof f);
        ev = slcan_rx_put(&rx, b, &f);
        if (b == '\r') {
            n_cr++;
            if (v.len > SLCAN_LINE_MAX) {
                FUZZ_CHECK(ev == slcan_ev_none && rx.err.too_long == prev.too_long + 1u,
                           "an overlong line counts as too_long");
            } else if (v.bad) {
                FUZZ_CHECK(ev == slcan_ev_none && rx.err.bad_char == prev.bad_char + 1u,
                           "a line with a bad byte counts as bad_char");
            }
            if (ev == slcan_ev_frame) {
                check_frame(&v, &f);
            } else if (ev == slcan_ev_fd_frame) {
                check_fd_frame(&v, &rx);
            } else if (ev == slcan_ev_cmd) {
                FUZZ_CHECK(v.len <= SLCAN_LINE_MAX && strlen(slcan_rx_line(&rx)) == v.len &&
                               memcmp(slcan_rx_line(&rx), v.text, v.len) == 0,
                           "slcan_rx_line is the command line");
            } else if (ev == slcan_ev_ack) {
                FUZZ_CHECK(v.len == 0u || (v.len == 1u && (v.text[0] == 'z' || v.text[0] == 'Z')),
                           "an ack is '\\r' alone, z or Z");
            } else {
                FUZZ_CHECK(ev == slcan_ev_none, "'\\r' gives frame, fd frame, cmd, ack or none");
            }
            memset(&v, 0, sizeof v);
        } else if (b == '\n') {
            FUZZ_CHECK(ev == slcan_ev_none, "'\\n' is ignored");
        } else if (ev == slcan_ev_nak) {
            n_nak++;
            FUZZ_CHECK(b == '\a' && at_start, "a nak is '\\a' at a line start");
        } else {
            FUZZ_CHECK(ev == slcan_ev_none, "only '\\r' and '\\a' complete something");
            FUZZ_CHECK(!(b == '\a' && at_start), "'\\a' at a line start is a nak");
            if (v.len < VIEW_MAX) {
                v.text[v.len] = (char)b;
            }
            v.len++;
            if (b < 0x20u || b > 0x7Eu) {
                v.bad = 1;
            }
        }
        FUZZ_CHECK(rx.err.lines == n_cr && rx.err.naks == n_nak, "lines and naks counted");
        FUZZ_CHECK(sum10(&rx.err) == rx.err.lines, "each line in exactly one class");
        FUZZ_CHECK(rx.err.frames >= prev.frames && rx.err.too_long >= prev.too_long &&
                       rx.err.bad_char >= prev.bad_char && rx.err.bad_hex >= prev.bad_hex &&
                       rx.err.bad_len >= prev.bad_len && rx.err.unknown >= prev.unknown &&
                       rx.err.ext_or_rtr >= prev.ext_or_rtr && rx.err.cmds >= prev.cmds &&
                       rx.err.acks >= prev.acks && rx.err.fd_frames >= prev.fd_frames,
                   "counters never decrease");
        prev = rx.err;
    }
    return 0;
}
