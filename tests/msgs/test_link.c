/*
 * tests/msgs/test_link.c - the dispatch layer of msgs/link/link.h: URL scheme lookup and its error
 * lines, the per-transport accessors (link_transport, link_seq_from_sender, link_unit_is_frame),
 * the role checks and a link that is not open.
 *
 * Expected values are the ones link.h states (the error lines are quoted there; LCM's seq is the
 * sender's, its injector unit a message). LCM runs over memq:// (in process, no network). This
 * host's kernel may have no AF_CAN, so socketcan:// is only checked for not opening into a
 * half-open link. Every bound is exact: nothing here depends on timing (receives poll, timeout 0).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "msgs/link/link.h"

/* One message of each type, all zero (their contents do not matter here). */
typedef struct {
    wire_cmd_t c;
    wire_state_t s;
    wire_status_t st;
    wire_timing_t t;
} msgs_t;

/* Every call of a link that is not open fails without effect; the accessors say "not open". */
static void assert_not_open(link_t *l)
{
    msgs_t m;
    link_inject_t inj;
    double p[LINK_INJ_KINDS];
    memset(&m, 0, sizeof m);
    memset(p, 0, sizeof p);
    link_inject_init(&inj, p, 1u, 0u);
    assert_string_equal(link_transport(l), "none");
    assert_int_equal(link_seq_from_sender(l), 0);
    assert_int_equal(link_unit_is_frame(l), 0);
    assert_int_equal(link_send_cmd(l, &m.c), link_error);
    assert_int_equal(link_send_state(l, &m.s), link_error);
    assert_int_equal(link_send_status(l, &m.st), link_error);
    assert_int_equal(link_send_timing(l, &m.t), link_error);
    assert_int_equal(link_recv_cmd(l, &m.c, 0, NULL), link_error);
    assert_int_equal(link_recv_state(l, &m.s, 0, NULL), link_error);
    assert_int_equal(link_set_inject(l, &inj), -1);
    assert_int_equal(link_flush_inject(l), 0); /* no injector attached: nothing to flush */
    link_close(l); /* safe on a link that is not open */
}

static void test_unknown_scheme(void **state)
{
    (void)state;
    link_t l;
    char err[256];
    assert_int_equal(link_open(&l, "tcp://x", link_role_controller, err, sizeof err), -1);
    assert_string_equal(err, "link: unknown URL scheme in 'tcp://x' (use lcm://PROVIDER, socketcan://IFNAME, slcan://tcp:HOST:PORT|unix:PATH|DEVICE or canopen+socketcan://IFNAME|slcan://tcp:HOST:PORT|unix:PATH|DEVICE)");
    assert_not_open(&l);
    /* the refused calls of a link that failed to open counted nothing */
    assert_int_equal(link_get_stats(&l)->sent, 0u);
    assert_int_equal(link_get_stats(&l)->send_errors, 0u);
    assert_int_equal(link_get_stats(&l)->received, 0u);
    /* a scheme must match whole, with its "://" */
    assert_int_equal(link_open(&l, "lcm:/memq://", link_role_plant, err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown URL scheme"));
    assert_int_equal(link_open(&l, "socketcan:/vcan0", link_role_plant, err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown URL scheme"));
    assert_int_equal(link_open(&l, NULL, link_role_plant, err, sizeof err), -1);
    assert_string_equal(err, "link: no URL (use lcm://PROVIDER, socketcan://IFNAME, slcan://tcp:HOST:PORT|unix:PATH|DEVICE or canopen+socketcan://IFNAME|slcan://tcp:HOST:PORT|unix:PATH|DEVICE)");
    assert_not_open(&l);
    /* a short buffer still gets a NUL-terminated prefix of the line */
    assert_int_equal(link_open(&l, "tcp://x", link_role_plant, err, 8u), -1);
    assert_string_equal(err, "link: u");
}

/* A backend's own failure comes back unchanged and leaves the link not open. */
static void test_backend_open_fails(void **state)
{
    (void)state;
    link_t l;
    char err[256];
    assert_int_equal(link_open(&l, "lcm://bogus://x", link_role_controller, err, sizeof err), -1);
    assert_string_equal(err, "lcm: unknown provider in 'bogus://x' (want udpm://, mpudpm://, memq://, "
                             "tcpq:// or file:// after lcm://)");
    assert_not_open(&l);
    /* no CAN support or no vcan interface here: either way socketcan:'s own line, not open */
    assert_int_equal(link_open(&l, "socketcan://nosuchcan9", link_role_controller, err, sizeof err), -1);
    assert_memory_equal(err, "socketcan: ", 11u);
    assert_not_open(&l);
}

static void test_lcm_accessors_and_roles(void **state)
{
    (void)state;
    link_t l;
    char err[256];
    msgs_t m;
    memset(&m, 0, sizeof m);
    m.c.n_joints = m.s.n_joints = WIRE_N_JOINTS; /* the link's count (link_open: 2) */

    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    assert_string_equal(err, "");
    assert_string_equal(link_transport(&l), "lcm");
    assert_int_equal(link_seq_from_sender(&l), 1);
    assert_int_equal(link_unit_is_frame(&l), 0);
    /* the plant's calls are refused and leave the counters alone */
    assert_int_equal(link_send_state(&l, &m.s), link_error);
    assert_int_equal(link_recv_cmd(&l, &m.c, 0, NULL), link_error);
    assert_int_equal(link_get_stats(&l)->sent, 0u);
    /* the controller's: command, status and timing are each one message sent */
    assert_int_equal(link_send_cmd(&l, &m.c), link_ok);
    assert_int_equal(link_send_status(&l, &m.st), link_ok);
    assert_int_equal(link_send_timing(&l, &m.t), link_ok);
    assert_int_equal(link_get_stats(&l)->sent, 3u);
    assert_int_equal(link_get_stats(&l)->send_errors, 0u);
    /* nobody sends states on this memq: a poll times out */
    assert_int_equal(link_recv_state(&l, &m.s, 0, NULL), link_timeout);
    link_close(&l);
    assert_not_open(&l);

    assert_int_equal(link_open(&l, "lcm://memq://", link_role_plant, err, sizeof err), 0);
    assert_string_equal(link_transport(&l), "lcm");
    assert_int_equal(link_send_cmd(&l, &m.c), link_error);
    assert_int_equal(link_send_timing(&l, &m.t), link_error); /* timing is the controller's */
    assert_int_equal(link_recv_state(&l, &m.s, 0, NULL), link_error);
    assert_int_equal(link_send_state(&l, &m.s), link_ok);
    assert_int_equal(link_send_status(&l, &m.st), link_ok); /* status: either role */
    assert_int_equal(link_get_stats(&l)->sent, 2u);
    assert_int_equal(link_recv_cmd(&l, &m.c, 0, NULL), link_timeout);
    link_close(&l);
    link_close(&l); /* twice: still safe */
    assert_not_open(&l);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unknown_scheme),
        cmocka_unit_test(test_backend_open_fails),
        cmocka_unit_test(test_lcm_accessors_and_roles),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
