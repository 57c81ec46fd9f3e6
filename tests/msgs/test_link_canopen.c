/*
 * tests/msgs/test_link_canopen.c - the canopen+ backend of link.h (msgs/link/link_canopen.c) over
 * a pty: canopen+slcan://PTY?nodes=3,4, with this test as the master at the other end, writing
 * and reading the SLCAN lines (msgs/slcan.h) by hand.
 *
 * Checked, every bound exact (lines and values; the drives are deterministic): the URL refusals
 * (one line each), the boot-up of both nodes after the adapter set-up, an SDO answer, that a SYNC
 * yields one command per cycle (off until operation enabled, then torque mode with u = 0x6071 x
 * 0x6076 / 10^6 N m), the TPDOs a state sends (statusword, torque actual, 0x6064 = the state's
 * incremental counts, 0x606C = their change x 1000 per period), a SYNC one drive refuses (no
 * command, counted), a receive that times out without a SYNC, not before its time, and the
 * "canopen" JSON.
 */
#define _XOPEN_SOURCE 700 /* posix_openpt, grantpt, unlockpt, ptsname */
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "msgs/link/link.h"
#include "msgs/link/link_canopen.h"

typedef struct {
    int m;            /* the pty's master: this test */
    char url[256];
    link_t l;
    char buf[4096];   /* bytes read from the link, not consumed yet */
    size_t n;
} fx_t;

static int setup(void **state)
{
    static fx_t f; /* one test at a time: reinitialised by every setup */
    char err[256];
    memset(&f, 0, sizeof f);
    f.m = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(f.m >= 0);
    assert_int_equal(grantpt(f.m), 0);
    assert_int_equal(unlockpt(f.m), 0);
    (void)snprintf(f.url, sizeof f.url, "canopen+slcan://%s?nodes=3,4", ptsname(f.m));
    assert_int_equal(link_open(&f.l, f.url, link_role_plant, err, sizeof err), 0);
    *state = &f;
    return 0;
}

static int teardown(void **state)
{
    fx_t *f = *state;
    link_close(&f->l);
    (void)close(f->m);
    return 0;
}

static void put(fx_t *f, const char *line)
{
    const size_t n = strlen(line);
    assert_int_equal(write(f->m, line, n), (ssize_t)n);
}

/* The next line the link wrote (without '\r'), waiting up to 2 s while calling recv (the link
 * processes frames and answers inside a receive). */
static const char *next_line(fx_t *f, char *line, size_t cap)
{
    const uint64_t until = link_now_ns() + 2000000000u;
    for (;;) {
        char *cr = memchr(f->buf, '\r', f->n);
        if (cr != NULL) {
            const size_t k = (size_t)(cr - f->buf);
            assert_true(k < cap);
            memcpy(line, f->buf, k);
            line[k] = '\0';
            memmove(f->buf, cr + 1, f->n - k - 1u);
            f->n -= k + 1u;
            return line;
        }
        assert_true(link_now_ns() < until);
        {
            struct pollfd p = {f->m, POLLIN, 0};
            wire_cmd_t c;
            if (poll(&p, 1, 10) > 0) {
                const ssize_t r = read(f->m, f->buf + f->n, sizeof f->buf - f->n);
                if (r > 0) {
                    f->n += (size_t)r;
                }
            } else {
                assert_int_equal(link_recv_cmd(&f->l, &c, 0, NULL), link_timeout);
            }
        }
    }
}

static void expect_line(fx_t *f, const char *want)
{
    char line[64];
    assert_string_equal(next_line(f, line, sizeof line), want);
}

/* Writes a SYNC and returns what the receive made of it (2 s at most). */
static link_result_t sync_cmd(fx_t *f, const char *sync_line, wire_cmd_t *c)
{
    put(f, sync_line);
    return link_recv_cmd(&f->l, c, 2000000, NULL);
}

static void url_refusals(void **state)
{
    static const struct {
        const char *url;
        const char *part;
    } bad[] = {
        {"canopen+tcp://x", "canopen: unknown transport in 'canopen+tcp://x'"},
        {"canopen+slcan://tcp:127.0.0.1:1?nodes=1", "bad 'nodes=1'"},
        {"canopen+slcan://tcp:127.0.0.1:1?nodes=2,2", "two different node ids 1..127"},
        {"canopen+slcan://tcp:127.0.0.1:1?nodes=0,2", "bad 'nodes=0,2'"},
        {"canopen+slcan://tcp:127.0.0.1:1?nodes=1,128", "bad 'nodes=1,128'"},
        {"canopen+socketcan://vcan0?e2e=1", "CANopen frames carry no E2E"},
        {"canopen+slcan://tcp:127.0.0.1:1?wait_s=0&bogus=1", "slcan: unknown option 'bogus=1'"},
    };
    char err[512];
    link_t l;
    size_t k;
    (void)state;
    for (k = 0u; k < sizeof bad / sizeof bad[0]; k++) {
        assert_int_equal(link_open(&l, bad[k].url, link_role_plant, err, sizeof err), -1);
        if (strstr(err, bad[k].part) == NULL) {
            print_error("%s: %s\n", bad[k].url, err);
        }
        assert_non_null(strstr(err, bad[k].part));
        assert_string_equal(link_transport(&l), "none");
    }
    /* rated_nm= is the master's: refused for the plant, out of range refused for both */
    assert_int_equal(link_open(&l, "canopen+slcan://tcp:127.0.0.1:1?rated_nm=200", link_role_plant,
                               err, sizeof err), -1);
    assert_non_null(strstr(err, "rated_nm= and hb_timeout_ms= in "
                                "'canopen+slcan://tcp:127.0.0.1:1?rated_nm=200' are the master's"));
    assert_int_equal(link_open(&l, "canopen+slcan://tcp:127.0.0.1:1?hb_timeout_ms=10",
                               link_role_controller, err, sizeof err), -1);
    assert_non_null(strstr(err, "bad 'hb_timeout_ms=10'"));
    assert_int_equal(link_open(&l, "canopen+slcan://tcp:127.0.0.1:1?rated_nm=0", link_role_controller,
                               err, sizeof err), -1);
    assert_non_null(strstr(err, "bad 'rated_nm=0'"));
    /* the controller's role opens the transport as the plant's does (nobody listens on port 1) */
    assert_int_equal(link_open(&l, "canopen+slcan://tcp:127.0.0.1:1?wait_s=0", link_role_controller,
                               err, sizeof err), -1);
    assert_non_null(strstr(err, "slcan:"));
}

static void boot_sdo_cycles_and_tpdos(void **state)
{
    fx_t *f = *state;
    wire_cmd_t c;
    wire_state_t s;
    char *json = NULL;
    size_t json_len = 0u;
    FILE *mem;
    uint64_t t0;
    memset(&s, 0, sizeof s);
    s.n_joints = WIRE_N_JOINTS; /* the link's count (link_open: 2) */
    expect_line(f, "C");
    expect_line(f, "S8");
    expect_line(f, "O");
    expect_line(f, "t703100"); /* boot-up, node 3 then node 4 */
    expect_line(f, "t704100");
    assert_string_equal(link_transport(&f->l), "canopen");
    assert_int_equal(link_takes_inject(&f->l), 0);
    /* SDO upload of 0x1000 from node 3 (0x00020192); 0x6060 = 10 on both */
    put(f, "t60384000100000000000\r");
    expect_line(f, "t58384300100092010200");
    put(f, "t60382F6060000A000000\r");
    expect_line(f, "t58386060600000000000");
    put(f, "t60482F6060000A000000\r");
    expect_line(f, "t58486060600000000000");
    put(f, "t00020100\r"); /* NMT start, every node */
    /* shutdown (0x06) with target 500: ready to switch on, the output off */
    put(f, "t20340600F401\r");
    put(f, "t20440600F401\r");
    assert_int_equal(sync_cmd(f, "t0800\r", &c), link_ok);
    assert_int_equal(c.seq, 0u);
    assert_int_equal(c.mode[0], wire_mode_off);
    assert_int_equal(c.mode[1], wire_mode_off);
    assert_int_equal(c.flags, 0u);
    s.seq = 1u;
    s.enc_incr_counts[0] = 1000;
    s.enc_incr_counts[1] = -1000;
    assert_int_equal(link_send_state(&f->l, &s), link_ok);
    expect_line(f, "t183821020000E8030000"); /* 0x0221, 0, 1000 */
    expect_line(f, "t283400000000");         /* no velocity before a second state */
    expect_line(f, "t18482102000018FCFFFF");
    expect_line(f, "t284400000000");
    /* node 3: a malformed line (a space: the length disagrees with the dlc), so it stays ready;
     * node 4: switch on + enable operation (0x0F): operation enabled, 500 / 1000 x 100 N m */
    put(f, "t2034 0F00F401\r");
    put(f, "t20440F00F401\r");
    assert_int_equal(sync_cmd(f, "t0800\r", &c), link_ok);
    assert_int_equal(c.seq, 1u);
    assert_int_equal(c.mode[0], wire_mode_off);
    assert_int_equal(c.mode[1], wire_mode_torque);
    assert_true(c.u[1] > 49.9999f && c.u[1] < 50.0001f);
    assert_int_equal(link_get_stats(&f->l)->rx_errors, 1u);
    s.seq = 2u;
    s.enc_incr_counts[0] = 1010;
    s.enc_incr_counts[1] = -1030;
    assert_int_equal(link_send_state(&f->l, &s), link_ok);
    expect_line(f, "t183821020000F2030000");
    expect_line(f, "t283410270000");         /* +10 counts in 1 period: 10000 counts/s */
    expect_line(f, "t18483712F401FAFBFFFF"); /* 0x1237 (enabled, CST followed), 500, -1030 */
    expect_line(f, "t2844D08AFFFF");         /* -30000 counts/s */
    /* node 3 expects a SYNC counter now (0x1019 = 4): a SYNC without one is refused by node 3
     * (EMCY 0x8240), so no drive pair takes it as a cycle and no command comes */
    put(f, "t60382F19100004000000\r");
    expect_line(f, "t58386019100000000000");
    put(f, "t0800\r");
    t0 = link_now_ns();
    assert_int_equal(link_recv_cmd(&f->l, &c, 30000, NULL), link_timeout);
    assert_true(link_now_ns() - t0 >= 30000000u);
    expect_line(f, "t08384082110000000000");
    assert_int_equal(link_get_stats(&f->l)->received, 2u);
    mem = open_memstream(&json, &json_len);
    assert_non_null(mem);
    link_canopen_write_json(mem, &f->l);
    assert_int_equal(fclose(mem), 0);
    assert_non_null(strstr(json, "{\"nodes\": [3, 4], "));
    assert_non_null(strstr(json, "\"cycles\": 2, \"syncs_not_cycles\": 1, "));
    assert_non_null(strstr(json, "\"node\": 4, \"nmt\": \"operational\", \"state\": "
                                 "\"operation enabled\", \"statusword\": 4663"));
    assert_non_null(strstr(json, "\"sync_bad_len\": 1"));
    free(json);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(url_refusals),
        cmocka_unit_test_setup_teardown(boot_sdo_cycles_and_tpdos, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
