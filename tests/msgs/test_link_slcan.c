/*
 * tests/msgs/test_link_slcan.c - the slcan:// backend (msgs/link/link_slcan.c) over a pty, a Unix
 * socket and TCP on 127.0.0.1, with this test as the other end of the byte stream; two joints in
 * the classic frames, four in CAN FD 'b' lines.
 *
 * The far end decodes and encodes with the codecs directly (msgs/slcan.h, msgs/can_codec.h), so a
 * message that crosses equals what those codecs make of it; the set-up lines are the ones link.h
 * names. Bounds are exact (counts of lines and messages) except the receive stamp, which must lie
 * between the write of the frame and the return of the receive call (the definition of "stamped
 * at read time"), and the timeout, which must not end before its time.
 */
#define _XOPEN_SOURCE 700 /* posix_openpt, grantpt, unlockpt, ptsname */
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmocka.h>

#include "msgs/can_codec.h"
#include "msgs/can_fd_codec.h"
#include "msgs/link/link.h"
#include "msgs/slcan.h"

#define SETUP "C\rS8\rO\r"

/* Reads from fd until want bytes came or 2 s passed; returns the count. */
static size_t read_n(int fd, char *buf, size_t want)
{
    size_t got = 0u;
    const uint64_t until = link_now_ns() + 2000000000u;
    while (got < want && link_now_ns() < until) {
        struct pollfd p = {fd, POLLIN, 0};
        if (poll(&p, 1, 100) > 0) {
            const ssize_t r = read(fd, buf + got, want - got);
            if (r > 0) {
                got += (size_t)r;
            }
        }
    }
    return got;
}

static void write_str(int fd, const char *s, size_t n)
{
    assert_int_equal(write(fd, s, n), (ssize_t)n);
}

/* A pty pair: *master for this test, the slave's path for the link. */
static int open_pty(char *path, size_t n)
{
    const int m = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(m >= 0);
    assert_int_equal(grantpt(m), 0);
    assert_int_equal(unlockpt(m), 0);
    assert_non_null(ptsname(m));
    (void)snprintf(path, n, "slcan://%s", ptsname(m));
    return m;
}

/* A state with distinct fields. */
static wire_state_t some_state(void)
{
    wire_state_t s;
    memset(&s, 0, sizeof s);
    s.n_joints = WIRE_N_JOINTS; /* the link's count (link_open: 2) */
    s.cmd_seq = 5u;
    s.enc_gray[0] = 0x1234u;
    s.enc_gray[1] = 0x0FEDu;
    s.enc_incr_counts[0] = -7;
    s.enc_incr_counts[1] = 300;
    s.wheel_counts[0] = 11;
    s.force_raw[1] = -250;
    s.t_send_ns = link_now_ns();
    s.t_cmd_rx_ns = s.t_send_ns;
    return s;
}

/* The command's SLCAN lines as a plant would receive them (profile 2), into buf; the length. */
static size_t cmd_lines(can_codec_cmd_tx_t *tx, const wire_cmd_t *c, char *buf, size_t n)
{
    can_codec_frame_t f[CAN_CODEC_CMD_FRAMES];
    size_t len = 0u;
    can_codec_cmd_encode(tx, c, f);
    for (unsigned k = 0u; k < CAN_CODEC_CMD_FRAMES; k++) {
        const size_t w = slcan_encode(&f[k], buf + len, n - len);
        assert_true(w > 0u);
        len += w;
    }
    return len;
}

/* Plant over a pty: the set-up lines first; a state goes out as 4 lines that decode to it; a
 * command with garbage before, between and after its frames comes through, the garbage counted
 * in rx_errors (exactly the malformed lines: the adapter answers '\r', "z", '\a' are not). */
static void test_pty_plant(void **state)
{
    char url[128], buf[512];
    link_t l;
    char err[256];
    (void)state;
    const int m = open_pty(url, sizeof url);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), 0);
    assert_string_equal(link_transport(&l), "slcan");
    assert_int_equal(link_seq_from_sender(&l), 0);
    assert_int_equal(link_unit_is_frame(&l), 1);
    assert_int_equal(read_n(m, buf, strlen(SETUP)), strlen(SETUP));
    assert_memory_equal(buf, SETUP, strlen(SETUP));

    /* a state: 4 lines, each 21 + '\r' characters, decoding to the state */
    const wire_state_t s = some_state();
    assert_int_equal(link_send_state(&l, &s), link_ok);
    assert_int_equal(read_n(m, buf, 4u * SLCAN_FRAME_CHARS), 4u * SLCAN_FRAME_CHARS);
    {
        slcan_rx_t rx;
        can_codec_state_rx_t srx;
        wire_state_t got;
        int done = 0;
        slcan_rx_init(&rx);
        (void)can_codec_state_rx_init(&srx, CAN_CODEC_MAX_DELTA_DEFAULT);
        can_codec_state_rx_set_cmd_seq_ref(&srx, 5u);
        for (unsigned i = 0u; i < 4u * SLCAN_FRAME_CHARS; i++) {
            can_codec_frame_t f;
            if (slcan_rx_put(&rx, (uint8_t)buf[i], &f) == slcan_ev_frame) {
                done = can_codec_state_put(&srx, &f, link_now_ns(), &got, NULL) == can_codec_complete;
            }
        }
        assert_int_equal(rx.err.frames, 4u);
        assert_true(done);
        assert_int_equal(got.cmd_seq, 5u);
        assert_int_equal(got.enc_gray[0], 0x1234u);
        assert_int_equal(got.enc_gray[1], 0x0FEDu);
        assert_int_equal(got.enc_incr_counts[0], -7);
        assert_int_equal(got.enc_incr_counts[1], 300);
        assert_int_equal(got.force_raw[1], -250);
    }

    /* a command wrapped in garbage: 4 malformed lines (overlong, bad hex, bad char, unknown) */
    {
        can_codec_cmd_tx_t tx;
        wire_cmd_t c, got;
        link_rx_info_t info;
        char lines[64];
        memset(&c, 0, sizeof c);
        c.seq = 9u;
        c.mode[0] = wire_mode_torque;
        c.u[0] = 1.5f;
        c.u[1] = -0.25f;
        can_codec_cmd_tx_init(&tx);
        const size_t n = cmd_lines(&tx, &c, lines, sizeof lines);
        const size_t half = n / 2u; /* the first frame line */
        const char pre[] = "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA\rt02G8\r\r\a";
        const char mid[] = "t021\x81\rz\r";
        /* an FD line (a peer of another count) on this two-joint link: dropped, an rx error */
        const char post[] = "Q\rb0C4C000000000000000000000000000000000000000000000000\r";
        const uint64_t t0 = link_now_ns();
        c.t_send_ns = t0;
        write_str(m, pre, sizeof pre - 1u);
        write_str(m, lines, half);
        write_str(m, mid, sizeof mid - 1u);
        write_str(m, lines + half, n - half);
        write_str(m, post, sizeof post - 1u);
        assert_int_equal(link_recv_cmd(&l, &got, 1000000, &info), link_ok);
        const uint64_t t1 = link_now_ns();
        assert_int_equal(got.seq, 9u);
        assert_true(got.u[0] > 1.4995f && got.u[0] < 1.5005f);   /* 0.001 DBC grid */
        assert_true(got.u[1] > -0.2505f && got.u[1] < -0.2495f);
        assert_true(info.rx_ns >= t0 && info.rx_ns <= t1);
        assert_int_equal(link_get_stats(&l)->received, 1u);
        /* "Q" after the command is parsed by the next receive */
        assert_int_equal(link_recv_cmd(&l, &got, 20000, &info), link_timeout);
        assert_int_equal(link_get_stats(&l)->rx_errors, 5u);
        assert_int_equal(link_get_stats(&l)->rejected, 0u);
    }

    /* the peer closes: receives time out (a silent bus), they do not fail */
    (void)close(m);
    {
        wire_cmd_t got;
        const uint64_t t0 = link_now_ns();
        assert_int_equal(link_recv_cmd(&l, &got, 30000, NULL), link_timeout);
        assert_true(link_now_ns() - t0 >= 30000000u);
        assert_int_equal(link_recv_cmd(&l, &got, 0, NULL), link_timeout);
    }
    link_close(&l);
}

/* Four joints, plant over a pty set to 2 Mbaud: a state goes out as ONE 'b' line of 5 + 2 x 48 + 1 = 102
 * characters (STATE_N4 is 48 bytes, docs/wire.md) that the FD codec decodes to it; a command of
 * four joints comes in as a 'd' line (python-can writes 'd' without bit rate switch) among a
 * classic frame line of the two-joint command (not ours: ignored, no error), a CAN FD command of
 * three joints with a valid CRC (counted in wrong_joints) and one malformed FD line (an rx
 * error), and is delivered with its four joints. */
static void test_pty_plant_fd(void **state)
{
    char url[128], buf[512], err[256];
    link_t l;
    (void)state;
    const int m = open_pty(url, sizeof url);
    strcat(url, "?baud=2000000"); /* 4 joints need 1.56 Mbit/s: a 2 Mbaud line carries them */
    assert_int_equal(link_open_joints(&l, url, link_role_plant, 4u, err, sizeof err), 0);
    assert_int_equal(read_n(m, buf, strlen(SETUP)), strlen(SETUP));

    wire_state_t s = some_state();
    s.n_joints = 4u;
    s.enc_gray[3] = 0x7777u;
    s.enc_incr_counts[2] = -1234;
    assert_int_equal(link_send_state(&l, &s), link_ok);
    assert_int_equal(read_n(m, buf, 102u), 102u);
    assert_int_equal(buf[0], 'b');
    assert_int_equal(buf[101], '\r');
    {
        slcan_rx_t rx;
        can_fd_rx_t srx;
        wire_state_t got;
        unsigned i;
        slcan_ev_t ev = slcan_ev_none;
        slcan_rx_init(&rx);
        assert_int_equal(can_fd_state_rx_init(&srx, 4u, e2e_profile_02, CAN_CODEC_MAX_DELTA_DEFAULT), 0);
        can_fd_state_rx_set_cmd_seq_ref(&srx, 5u);
        for (i = 0u; i < 102u; i++) {
            ev = slcan_rx_put(&rx, (uint8_t)buf[i], NULL);
        }
        assert_int_equal(ev, slcan_ev_fd_frame);
        assert_int_equal(slcan_rx_fd_brs(&rx), 1);
        assert_int_equal(slcan_rx_fd(&rx)->len, 48u);
        assert_int_equal(can_fd_state_put(&srx, slcan_rx_fd(&rx), link_now_ns(), &got, NULL),
                         can_codec_complete);
        assert_int_equal(got.n_joints, 4u);
        assert_int_equal(got.cmd_seq, 5u);
        assert_int_equal(got.enc_gray[3], 0x7777u);
        assert_int_equal(got.enc_incr_counts[2], -1234);
    }
    {
        can_fd_tx_t tx4, tx3;
        can_codec_cmd_tx_t tx2;
        can_fd_frame_t f4, f3;
        wire_cmd_t c, got;
        link_rx_info_t info;
        char line[SLCAN_FD_FRAME_CHARS + 1u];
        memset(&c, 0, sizeof c);
        c.n_joints = 3u;
        c.seq = 41u;
        (void)can_fd_cmd_tx_init(&tx3, 3u, e2e_profile_02);
        can_fd_cmd_encode(&tx3, &c, &f3);
        write_str(m, line, slcan_encode_fd(&f3, 1, line, sizeof line));
        c.n_joints = WIRE_N_JOINTS;
        can_codec_cmd_tx_init(&tx2);
        write_str(m, buf, cmd_lines(&tx2, &c, buf, sizeof buf));
        write_str(m, "b0C49001122\r", 12u);
        c.n_joints = 4u;
        c.seq = 42u;
        c.mode[3] = wire_mode_velocity;
        c.u[3] = -0.125f;
        (void)can_fd_cmd_tx_init(&tx4, 4u, e2e_profile_02);
        can_fd_cmd_encode(&tx4, &c, &f4);
        write_str(m, line, slcan_encode_fd(&f4, 0, line, sizeof line));
        assert_int_equal(line[0], 'd');
        assert_int_equal(link_recv_cmd(&l, &got, 1000000, &info), link_ok);
        assert_int_equal(got.n_joints, 4u);
        assert_int_equal(got.seq, 42u);
        assert_int_equal(got.mode[3], wire_mode_velocity);
        assert_true(got.u[3] > -0.1255f && got.u[3] < -0.1245f); /* 0.001 DBC grid */
        assert_int_equal(link_get_stats(&l)->wrong_joints, 1u);
        assert_int_equal(link_get_stats(&l)->rx_errors, 1u);
        assert_int_equal(link_get_stats(&l)->received, 1u);
    }
    link_close(&l);
    (void)close(m);
}

/* Controller over a Unix socket (the link connects, this test accepts): commands go out as 2 lines
 * that a Profile 1 receiver completes and a Profile 2 receiver rejects (URL ?e2e=1). */
static void test_unix_controller_e2e1(void **state)
{
    char path[108], url[160], buf[256], err[256];
    struct sockaddr_un sa;
    link_t l;
    (void)state;
    (void)snprintf(path, sizeof path, "/tmp/test_link_slcan.%d.sock", (int)getpid());
    (void)unlink(path);
    const int lfd = socket(AF_UNIX, SOCK_STREAM, 0);
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    memcpy(sa.sun_path, path, strlen(path) + 1u);
    assert_int_equal(bind(lfd, (struct sockaddr *)&sa, sizeof sa), 0);
    assert_int_equal(listen(lfd, 1), 0);
    (void)snprintf(url, sizeof url, "slcan://unix:%s?e2e=1&wait_s=2", path);
    assert_int_equal(link_open(&l, url, link_role_controller, err, sizeof err), 0);
    const int fd = accept(lfd, NULL, NULL);
    assert_true(fd >= 0);
    assert_int_equal(read_n(fd, buf, strlen(SETUP)), strlen(SETUP));

    wire_cmd_t c;
    memset(&c, 0, sizeof c);
    c.n_joints = WIRE_N_JOINTS;
    c.seq = 3u;
    c.mode[1] = wire_mode_torque;
    c.u[1] = 2.0f;
    assert_int_equal(link_send_cmd(&l, &c), link_ok);
    assert_int_equal(read_n(fd, buf, 2u * SLCAN_FRAME_CHARS), 2u * SLCAN_FRAME_CHARS);
    {
        slcan_rx_t rx;
        can_codec_cmd_rx_t p1, p2;
        wire_cmd_t got;
        can_codec_result_t r1 = can_codec_rejected, r2 = can_codec_complete;
        slcan_rx_init(&rx);
        (void)can_codec_cmd_rx_init_profile(&p1, e2e_profile_01, CAN_CODEC_MAX_DELTA_DEFAULT);
        (void)can_codec_cmd_rx_init_profile(&p2, e2e_profile_02, CAN_CODEC_MAX_DELTA_DEFAULT);
        for (unsigned i = 0u; i < 2u * SLCAN_FRAME_CHARS; i++) {
            can_codec_frame_t f;
            if (slcan_rx_put(&rx, (uint8_t)buf[i], &f) == slcan_ev_frame) {
                r1 = can_codec_cmd_put(&p1, &f, link_now_ns(), &got, NULL);
                r2 = can_codec_cmd_put(&p2, &f, link_now_ns(), &got, NULL);
                assert_int_equal(r2, can_codec_rejected);
            }
        }
        assert_int_equal(r1, can_codec_complete);
        assert_int_equal(got.seq, 3u);
    }
    link_close(&l);
    (void)close(fd);
    (void)close(lfd);
    (void)unlink(path);
}

/* TCP: the link connects to a listening port (the connection completes into the backlog); with
 * nothing listening and wait_s=0 it fails with one line naming the endpoint. */
static void test_tcp_connect(void **state)
{
    struct sockaddr_in sa;
    socklen_t len = sizeof sa;
    char url[96], err[256], buf[16];
    link_t l;
    (void)state;
    const int lfd = socket(AF_INET, SOCK_STREAM, 0);
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(bind(lfd, (struct sockaddr *)&sa, sizeof sa), 0);
    assert_int_equal(listen(lfd, 1), 0);
    assert_int_equal(getsockname(lfd, (struct sockaddr *)&sa, &len), 0);
    const unsigned port = ntohs(sa.sin_port);
    (void)snprintf(url, sizeof url, "slcan://tcp:127.0.0.1:%u", port);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), 0);
    const int fd = accept(lfd, NULL, NULL);
    assert_int_equal(read_n(fd, buf, strlen(SETUP)), strlen(SETUP));
    assert_memory_equal(buf, SETUP, strlen(SETUP));
    link_close(&l);
    (void)close(fd);
    (void)close(lfd); /* nothing listens on port now */
    (void)snprintf(url, sizeof url, "slcan://tcp:127.0.0.1:%u?wait_s=0", port);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), -1);
    char want[128];
    (void)snprintf(want, sizeof want, "slcan: cannot connect to tcp:127.0.0.1:%u within 0 s: %s",
                   port, strerror(ECONNREFUSED));
    assert_string_equal(err, want);
    assert_string_equal(link_transport(&l), "none");
}

/* URL errors: one line each, naming the URL and the forms; the link stays not open. */
static void test_url_errors(void **state)
{
    static const struct {
        const char *url, *why;
    } cases[] = {
        {"slcan://", "no endpoint"},
        {"slcan://tcp:", "no endpoint"},
        {"slcan://?e2e=1", "no endpoint"},
        {"slcan://tcp:localhost", "no port"},
        {"slcan://tcp:127.0.0.1:1?foo=1", "unknown option 'foo=1'"},
        {"slcan://tcp:127.0.0.1:1?e2e=3", "unknown option 'e2e=3'"},
        {"slcan://tcp:127.0.0.1:1?e2e=1&wait_s=x", "unknown option 'wait_s=x'"},
        {"slcan:///dev/null?listen=1", "listen=1 is for tcp: and unix:"},
        {"slcan:///dev/null?baud=12345", "unknown option 'baud=12345'"},
        {"slcan://tcp:127.0.0.1:1?baud=115200", "baud= is for a DEVICE"},
    };
    char err[320], want[320];
    link_t l;
    (void)state;
    for (unsigned k = 0u; k < sizeof cases / sizeof cases[0]; k++) {
        assert_int_equal(link_open(&l, cases[k].url, link_role_plant, err, sizeof err), -1);
        (void)snprintf(want, sizeof want,
                       "slcan: %s in '%s' (use slcan://tcp:HOST:PORT, slcan://unix:PATH or "
                       "slcan://DEVICE, options ?e2e=1|2&listen=1&wait_s=N&baud=B)",
                       cases[k].why, cases[k].url);
        assert_string_equal(err, want);
        assert_string_equal(link_transport(&l), "none");
    }
    assert_int_equal(link_open(&l, "slcan://tcp:127.0.0.1:70000", link_role_plant, err, sizeof err), -1);
    assert_string_equal(err, "slcan: bad port in tcp:127.0.0.1:70000 (want 1..65535)");
    assert_int_equal(link_open(&l, "slcan://tcp:example.org:5", link_role_plant, err, sizeof err), -1);
    assert_string_equal(err, "slcan: tcp:example.org:5: HOST must be a numeric IPv4 or IPv6 address "
                             "or localhost");
    assert_int_equal(link_open(&l, "slcan:///nonexistent/tty", link_role_plant, err, sizeof err), -1);
    assert_string_equal(err, "slcan: cannot open /nonexistent/tty: No such file or directory");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pty_plant),
        cmocka_unit_test(test_pty_plant_fd),
        cmocka_unit_test(test_unix_controller_e2e1),
        cmocka_unit_test(test_tcp_connect),
        cmocka_unit_test(test_url_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
