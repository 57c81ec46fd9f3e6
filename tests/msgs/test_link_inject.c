/*
 * tests/msgs/test_link_inject.c - the send-side injector (msgs/link/link_inject.h): the delay
 * kind, and its use on the controller's side of a link (commands), plus the [faults] section
 * parser (msgs/link/link_faults.h).
 *
 * The injector is driven black-box through begin/put/end with a recording transmit call, so
 * every emitted unit's position is known. All bounds are exact (the injector is deterministic:
 * with P = 1 an event starts on every message that may inject and is out of cooldown); the
 * reason for each expected position is at the assertion.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "msgs/link/link.h"
#include "msgs/link/link_faults.h"
#include "msgs/link/link_inject.h"

#define MAX_REC 512

/* What the transmit call saw: data[0] = message index, data[1] = unit index in its message. */
typedef struct {
    unsigned n;
    uint8_t msg[MAX_REC], unit[MAX_REC];
} rec_t;

static int record(void *ctx, const link_inject_unit_t *u)
{
    rec_t *r = ctx;
    assert_true(r->n < MAX_REC);
    r->msg[r->n] = u->data[0];
    r->unit[r->n] = u->data[1];
    r->n++;
    return 0;
}

/* One message of n_units through the injector. */
static void send_msg(link_inject_t *inj, rec_t *r, unsigned msg, unsigned n_units, int may)
{
    inj->may_inject = may;
    link_inject_begin(inj, n_units);
    for (unsigned k = 0; k < n_units; ++k) {
        link_inject_unit_t u;
        memset(&u, 0, sizeof u);
        u.len = 8u;
        u.data[0] = (uint8_t)msg;
        u.data[1] = (uint8_t)k;
        assert_int_equal(link_inject_put(inj, &u, record, r), 0);
    }
    assert_int_equal(link_inject_end(inj, record, r), 0);
}

static void only_delay(double p[LINK_INJ_KINDS])
{
    memset(p, 0, sizeof(double) * LINK_INJ_KINDS);
    p[link_inj_delay] = 1.0;
}

/* An injector that delays every message it may (P = 1), with this seed, cooldown and D, and an
 * empty record. */
static void delay_setup(link_inject_t *inj, rec_t *r, uint64_t seed, unsigned cooldown, unsigned d)
{
    double p[LINK_INJ_KINDS];
    only_delay(p);
    memset(r, 0, sizeof *r);
    link_inject_init(inj, p, seed, cooldown);
    assert_int_equal(link_inject_set_delay(inj, d), 0);
}

/* Every D in 2..30, one unit per message (LCM): message 0 is held and goes out right after
 * message D, i.e. after D newer messages; the event is counted then, not before. */
static void test_delay_position_every_d(void **state)
{
    (void)state;
    for (unsigned d = LINK_INJECT_DELAY_MIN; d <= LINK_INJECT_DELAY_MAX; ++d) {
        link_inject_t inj;
        rec_t r;
        delay_setup(&inj, &r, 7u, 4u, d);
        send_msg(&inj, &r, 0u, 1u, 1);
        for (unsigned m = 1; m <= d; ++m) {
            send_msg(&inj, &r, m, 1u, 0);
            /* exact: message 0 out (and counted) at the end of message d, not before */
            assert_int_equal(inj.count[link_inj_delay], m < d ? 0u : 1u);
            assert_int_equal(r.n, m < d ? m : m + 1u);
        }
        /* emitted: 1..d, then the late 0 (exactly D newer messages before it) */
        assert_int_equal(r.n, d + 1u);
        for (unsigned i = 0; i < d; ++i) {
            assert_int_equal(r.msg[i], i + 1u);
        }
        assert_int_equal(r.msg[d], 0u);
        assert_int_equal(inj.count[link_inj_delay], 1u);
        assert_int_equal(inj.published, d + 1u);
        assert_false(inj.held);
    }
}

/* CAN command: 2 units per message. The held unit goes out after BOTH units of the D-th newer
 * message (never between two frames of one message, which the codec would split). */
static void test_delay_multi_unit(void **state)
{
    (void)state;
    link_inject_t inj;
    rec_t r;
    delay_setup(&inj, &r, 99u, 4u, 5u);
    send_msg(&inj, &r, 0u, 2u, 1);
    assert_int_equal(r.n, 1u); /* one of the 2 frames of message 0 held, the other sent */
    const uint8_t held_unit = (uint8_t)(1u - r.unit[0]);
    for (unsigned m = 1; m <= 5u; ++m) {
        send_msg(&inj, &r, m, 2u, 0);
    }
    assert_int_equal(r.n, 1u + 10u + 1u);
    assert_int_equal(r.msg[11], 0u);         /* last: the late frame of message 0 ... */
    assert_int_equal(r.unit[11], held_unit); /* ... the one that was held */
    assert_int_equal(r.msg[10], 5u);         /* right after message 5's second frame */
    assert_int_equal(r.unit[10], 1u);
}

/* Cooldown: after a delay event, D + cooldown messages pass before the next event (the clean
 * messages are counted from the late unit's release). With P = 1 and may_inject on every
 * message, events start exactly at messages 0, D + c + 1, 2 (D + c + 1), ... */
static void test_delay_cooldown(void **state)
{
    (void)state;
    link_inject_t inj;
    rec_t r;
    const unsigned d = 3u, c = 4u, period = d + c + 1u;
    delay_setup(&inj, &r, 1u, c, d);
    for (unsigned m = 0; m < 4u * period; ++m) {
        send_msg(&inj, &r, m, 1u, 1);
    }
    assert_int_equal(inj.count[link_inj_delay], 4u); /* messages 0, 8, 16, 24 */
    /* message 8 (the second event) goes out after message 11: find it */
    unsigned pos = 0;
    while (pos < r.n && r.msg[pos] != period) {
        ++pos;
    }
    assert_true(pos < r.n);
    assert_int_equal(r.msg[pos - 1u], period + d);
    assert_int_equal(r.n, 4u * period); /* delay loses nothing: every message sent once */
}

/* Flush at the end of a run: the held unit goes out, not counted as a delay. */
static void test_delay_flush(void **state)
{
    (void)state;
    link_inject_t inj;
    rec_t r;
    delay_setup(&inj, &r, 1u, 4u, LINK_INJECT_DELAY_DEFAULT);
    send_msg(&inj, &r, 0u, 1u, 1);
    send_msg(&inj, &r, 1u, 1u, 0); /* default D = 3: still held after 1 newer message */
    assert_int_equal(r.n, 1u);
    assert_int_equal(link_inject_flush(&inj, record, &r), 0);
    assert_int_equal(r.n, 2u);
    assert_int_equal(r.msg[1], 0u);
    assert_int_equal(inj.count[link_inj_delay], 0u); /* flushed, not a completed delay */
    assert_false(inj.held);
}

/* D range and default; reorder keeps D = 1 whatever delay_msgs is. */
static void test_delay_range_and_reorder(void **state)
{
    (void)state;
    link_inject_t inj;
    rec_t r;
    double p[LINK_INJ_KINDS];
    memset(p, 0, sizeof p);
    p[link_inj_reorder] = 1.0;
    memset(&r, 0, sizeof r);
    link_inject_init(&inj, p, 1u, 4u);
    assert_int_equal(inj.delay_msgs, LINK_INJECT_DELAY_DEFAULT);
    assert_int_equal(link_inject_set_delay(&inj, 1u), -1);
    assert_int_equal(link_inject_set_delay(&inj, 31u), -1);
    assert_int_equal(inj.delay_msgs, 3u); /* unchanged by the refused values */
    assert_int_equal(link_inject_set_delay(&inj, 2u), 0);
    assert_int_equal(link_inject_set_delay(&inj, 30u), 0);
    send_msg(&inj, &r, 0u, 1u, 1);
    send_msg(&inj, &r, 1u, 1u, 0);
    assert_int_equal(r.n, 2u); /* reorder: out after ONE newer message, D = 30 notwithstanding */
    assert_int_equal(r.msg[1], 0u);
    assert_int_equal(inj.count[link_inj_reorder], 1u);
}

static void test_parse_delay(void **state)
{
    (void)state;
    double p[LINK_INJ_KINDS];
    char err[200];
    memset(p, 0, sizeof p);
    assert_int_equal(link_inject_parse("drop:0.01,delay:0.02", p, err, sizeof err), 0);
    assert_true(p[link_inj_delay] > 0.0199 && p[link_inj_delay] < 0.0201); /* strtod of 0.02 */
    assert_string_equal(link_inject_kind_name(link_inj_delay), "delay");
    assert_int_equal(link_inject_kind_can_only(link_inj_delay), 0); /* both links */
    assert_int_equal(link_inject_parse("delay:0.3", p, err, sizeof err), -1);
    assert_int_equal(link_inject_parse("delay3", p, err, sizeof err), -1);
    /* echoed pieces are escaped, so the message stays one printable line (found by fuzz_scenario:
     * a 0x11 byte in a [faults] value reached the one-line error raw). Exact texts. */
    assert_int_equal(link_inject_parse("drop:\x11", p, err, sizeof err), -1);
    assert_string_equal(err, "drop: P must be in [0, 0.2], got '\\x11'");
    assert_int_equal(link_inject_parse("dr\top:0.1", p, err, sizeof err), -1);
    assert_string_equal(err, "unknown kind 'dr\\top' (corrupt|drop|repeat|reorder|truncate|unknown_id|"
                             "wrong_node|delay)");
    assert_int_equal(link_inject_parse("x\r", p, err, sizeof err), -1);
    assert_string_equal(err, "'x\\r' is not KIND:P");
}

/* The controller's side: a controller link takes an injector (it used to be refused) and its
 * command path goes through it; status and timing do not. LCM over memq:// (in process).
 * repeat with P = 1 and cooldown 0: each command is 2 published units. */
static void test_controller_link_commands(void **state)
{
    (void)state;
    link_t l;
    link_inject_t inj;
    double p[LINK_INJ_KINDS];
    char err[300];
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    memset(p, 0, sizeof p);
    p[link_inj_truncate] = 0.01;
    link_inject_init(&inj, p, 1u, 0u);
    assert_int_equal(link_set_inject(&l, &inj), -1); /* a CAN-only kind on LCM: still refused */
    memset(p, 0, sizeof p);
    p[link_inj_repeat] = 1.0;
    link_inject_init(&inj, p, 1u, 0u);
    assert_int_equal(link_set_inject(&l, &inj), 0);
    for (uint32_t k = 0; k < 10u; ++k) {
        wire_cmd_t c;
        memset(&c, 0, sizeof c);
        c.n_joints = WIRE_N_JOINTS; /* the link's count (link_open: 2) */
        c.seq = k;
        inj.may_inject = 1;
        assert_int_equal(link_send_cmd(&l, &c), link_ok);
    }
    assert_int_equal(inj.count[link_inj_repeat], 10u);
    assert_int_equal(inj.published, 20u);
    wire_status_t st;
    wire_timing_t tm;
    memset(&st, 0, sizeof st);
    memset(&tm, 0, sizeof tm);
    assert_int_equal(link_send_status(&l, &st), link_ok);
    assert_int_equal(link_send_timing(&l, &tm), link_ok);
    assert_int_equal(inj.published, 20u); /* not injected */
    assert_int_equal(link_get_stats(&l)->sent, 12u);
    /* a delayed command at the end of a run goes out with link_flush_inject */
    memset(p, 0, sizeof p);
    p[link_inj_delay] = 1.0;
    link_inject_init(&inj, p, 1u, 0u);
    {
        wire_cmd_t c;
        memset(&c, 0, sizeof c);
        c.n_joints = WIRE_N_JOINTS;
        inj.may_inject = 1;
        assert_int_equal(link_send_cmd(&l, &c), link_ok);
    }
    assert_int_equal(inj.published, 0u);
    assert_int_equal(link_flush_inject(&l), 0);
    assert_int_equal(inj.published, 1u);
    link_close(&l);
}

/* [faults] keys: "key = value" lines through link_faults_key (the scenario readers add the
 * section, FILE:LINE and the echoed value). Returns the first non-OK result, its text in msg. */
static int faults_ini(const char *text, link_faults_t *f, char *msg, size_t n)
{
    char key[64], value[200];
    link_faults_init(f);
    for (const char *line = text; *line != '\0';) {
        const char *nl = strchr(line, '\n');
        const size_t len = nl ? (size_t)(nl - line) : strlen(line);
        char buf[300];
        memcpy(buf, line, len);
        buf[len] = '\0';
        if (sscanf(buf, "%63[^ =] = %199[^\n]", key, value) == 2) {
            const int r = link_faults_key(f, key, value, msg, n);
            if (r != LINK_FAULTS_OK) {
                return r;
            }
        }
        line += len + (nl ? 1u : 0u);
    }
    return LINK_FAULTS_OK;
}

static void test_faults_keys(void **state)
{
    (void)state;
    link_faults_t f;
    char msg[400];
    assert_int_equal(faults_ini("state_inject = drop:0.05\ncmd_inject = delay:0.01,corrupt:0.02\n"
                                "inject_seed = 0x10\ninject_delay_msgs = 13\n",
                                &f, msg, sizeof msg),
                     0);
    assert_int_equal(f.state_inject.have, 1);
    assert_true(f.state_inject.p[link_inj_drop] > 0.0499 && f.state_inject.p[link_inj_drop] < 0.0501);
    assert_int_equal(f.cmd_inject.have, 1);
    assert_true(f.cmd_inject.p[link_inj_delay] > 0.0099 && f.cmd_inject.p[link_inj_delay] < 0.0101);
    assert_int_equal(f.have_seed, 1);
    assert_int_equal(f.seed, 16u);
    assert_int_equal(f.delay_msgs, 13u);
    /* bad values: the message names section and key (the reader adds FILE:LINE) */
    /* bad values: exact "expected" texts (the readers print them after "[faults] KEY: expected ") */
    assert_int_equal(faults_ini("cmd_inject = drop:0.5\n", &f, msg, sizeof msg), LINK_FAULTS_BAD_VALUE);
    assert_non_null(strstr(msg, "KIND:P[,KIND:P...] with KIND in corrupt|"));
    assert_int_equal(f.cmd_inject.have, 0); /* unchanged on error */
    assert_int_equal(faults_ini("inject_delay_msgs = 31\n", &f, msg, sizeof msg), LINK_FAULTS_BAD_VALUE);
    assert_string_equal(msg, "an integer in 2..30 (messages)");
    assert_int_equal(faults_ini("inject_delay_msgs = 1\n", &f, msg, sizeof msg), LINK_FAULTS_BAD_VALUE);
    assert_int_equal(faults_ini("inject_seed = -1\n", &f, msg, sizeof msg), LINK_FAULTS_BAD_VALUE);
    assert_string_equal(msg, "an unsigned 64-bit integer");
    assert_int_equal(faults_ini("state_injekt = drop:0.1\n", &f, msg, sizeof msg), LINK_FAULTS_UNKNOWN_KEY);
    assert_string_equal(msg, "one of state_inject, cmd_inject, inject_seed, inject_delay_msgs, "
                             "inject_cooldown");
    assert_int_equal(faults_ini("inject_cooldown = 0\n", &f, msg, sizeof msg), 0);
    assert_int_equal(f.have_cooldown, 1);
    assert_int_equal(f.cooldown, 0u);
    assert_int_equal(faults_ini("inject_cooldown = 1001\n", &f, msg, sizeof msg), LINK_FAULTS_BAD_VALUE);
    assert_string_equal(msg, "an integer in 0..1000 (messages)");
    assert_int_equal(faults_ini("inject_cooldown = -1\n", &f, msg, sizeof msg), LINK_FAULTS_BAD_VALUE);
}

/* link_faults_attach: option over file over default, per setting; refusals. LCM memq:// link. */
static void test_faults_attach(void **state)
{
    (void)state;
    link_t l;
    link_inject_t inj;
    link_faults_t f;
    char err[300], msg[400];
    int from_file = -1;
    double opt_p[LINK_INJ_KINDS];
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    /* nothing asked: 0, injector untouched */
    link_faults_init(&f);
    link_faults_opt_t none = {NULL, 0, 0u, 0u, 0, 0u};
    memset(&inj, 0x5A, sizeof inj);
    assert_int_equal(link_faults_attach(&l, &inj, &none, &f, &f.cmd_inject, "cmd_inject", "lcm://memq://", &from_file,
                                        err, sizeof err), 0);
    assert_int_equal(inj.cooldown, 0x5A5A5A5Au);
    /* the file alone: its SPEC, seed, delay, cooldown */
    assert_int_equal(faults_ini("cmd_inject = drop:0.05\ninject_seed = 9\ninject_delay_msgs = 7\n"
                                "inject_cooldown = 0\n", &f, msg, sizeof msg), 0);
    assert_int_equal(link_faults_attach(&l, &inj, &none, &f, &f.cmd_inject, "cmd_inject", "lcm://memq://", &from_file,
                                        err, sizeof err), 1);
    assert_int_equal(from_file, 1);
    assert_int_equal(inj.cooldown, 0u);
    assert_int_equal(inj.delay_msgs, 7u);
    assert_true(inj.p[link_inj_drop] > 0.0499 && inj.p[link_inj_drop] < 0.0501);
    /* options override each setting they give; the others stay the file's */
    memset(opt_p, 0, sizeof opt_p);
    opt_p[link_inj_repeat] = 0.1;
    const link_faults_opt_t some = {opt_p, 0, 0u, 0u, 1, 6u};
    assert_int_equal(link_faults_attach(&l, &inj, &some, &f, &f.cmd_inject, "cmd_inject", "lcm://memq://", &from_file,
                                        err, sizeof err), 1);
    assert_int_equal(from_file, 0);
    assert_int_equal(inj.cooldown, 6u);
    assert_int_equal(inj.delay_msgs, 7u);
    assert_true(inj.p[link_inj_drop] <= 0.0 && inj.p[link_inj_repeat] > 0.0999);
    /* defaults when neither gives them */
    link_faults_init(&f);
    assert_int_equal(link_faults_attach(&l, &inj, &(link_faults_opt_t){opt_p, 0, 0u, 0u, 0, 0u}, &f,
                                        &f.cmd_inject, "cmd_inject", "lcm://memq://", &from_file, err, sizeof err), 1);
    assert_int_equal(inj.cooldown, LINK_INJECT_COOLDOWN_DEFAULT);
    assert_int_equal(inj.delay_msgs, LINK_INJECT_DELAY_DEFAULT);
    /* refusals, one line naming where the SPEC came from */
    assert_int_equal(faults_ini("cmd_inject = reorder:0.01\ninject_cooldown = 0\n", &f, msg, sizeof msg), 0);
    assert_int_equal(link_faults_attach(&l, &inj, &none, &f, &f.cmd_inject, "cmd_inject", "lcm://memq://", &from_file,
                                        err, sizeof err), -1);
    assert_string_equal(err, "[faults] cmd_inject: reorder and delay need an injection cooldown >= 1 "
                             "(they hold a unit), got cooldown 0");
    memset(opt_p, 0, sizeof opt_p);
    opt_p[link_inj_wrong_node] = 0.01;
    assert_int_equal(link_faults_attach(&l, &inj, &(link_faults_opt_t){opt_p, 0, 0u, 0u, 1, 4u}, &f,
                                        &f.cmd_inject, "cmd_inject", "lcm://memq://", &from_file, err, sizeof err), -1);
    assert_int_equal(from_file, 0);
    assert_string_equal(err, "--inject: truncate, unknown_id and wrong_node need a socketcan:// link");
    link_close(&l);
}

/* Cooldown 0: drop events are independent message to message (i.i.d. loss). 2e5 messages at
 * p = 0.05: drops n p = 10000 +- 4 sigma (sigma = sqrt(n p (1-p)) = 97.5) and consecutive pairs
 * n p^2 = 500 +- 4 sqrt(500) (Poisson); the default cooldown 4 gives no pair at all (the
 * difference these bounds tell apart). */
static void test_cooldown_zero_iid(void **state)
{
    (void)state;
    double p[LINK_INJ_KINDS];
    memset(p, 0, sizeof p);
    p[link_inj_drop] = 0.05;
    for (unsigned cd = 0u; cd <= LINK_INJECT_COOLDOWN_DEFAULT; cd += LINK_INJECT_COOLDOWN_DEFAULT) {
        link_inject_t inj;
        rec_t r;
        unsigned drops = 0u, pairs = 0u, prev_sent = 1u;
        link_inject_init(&inj, p, 12345u, cd);
        for (unsigned m = 0; m < 200000u; ++m) {
            r.n = 0u;
            send_msg(&inj, &r, m & 0xFFu, 1u, 1);
            const unsigned dropped = r.n == 0u;
            drops += dropped;
            pairs += dropped && !prev_sent;
            prev_sent = !dropped;
        }
        assert_int_equal(inj.count[link_inj_drop], drops);
        if (cd == 0u) {
            assert_true(drops >= 10000u - 390u && drops <= 10000u + 390u);
            assert_true(pairs >= 500u - 90u && pairs <= 500u + 90u);
        } else {
            assert_int_equal(pairs, 0u);
            /* events only every cd + 1 messages at most: n p / (1 + cd p) = 8333 */
            assert_true(drops < 9000u);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_delay_position_every_d),
        cmocka_unit_test(test_delay_multi_unit),
        cmocka_unit_test(test_delay_cooldown),
        cmocka_unit_test(test_delay_flush),
        cmocka_unit_test(test_delay_range_and_reorder),
        cmocka_unit_test(test_parse_delay),
        cmocka_unit_test(test_controller_link_commands),
        cmocka_unit_test(test_faults_keys),
        cmocka_unit_test(test_faults_attach),
        cmocka_unit_test(test_cooldown_zero_iid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
