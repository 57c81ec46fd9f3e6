/*
 * tests/msgs/test_seq_guard.c - the freshness window of msgs/seq_guard.h: a forged jump, a
 * replay and a second stream are never adopted while the genuine stream is alive; a genuine
 * restart is adopted on exactly its (sync_n + 1)-th message once the reference was quiet.
 *
 * Integer state machine: every assertion is an exact equality (bound: exact). The expected
 * counts follow from the rule in the header (the arithmetic is written out in each test), not
 * from running the code.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "msgs/seq_guard.h"

/* The link's configuration for a 1 ms period in ns: window 1000, 3 confirmations, 200 ms. */
#define PERIOD 1000000u
static const seq_guard_cfg_t cfg = {1000u, 3u, 200u * 1000000u};

static void start(seq_guard_t *g, uint32_t seq0, uint64_t t0)
{
    seq_guard_init(g, &cfg);
    assert_int_equal(seq_guard_update(g, seq0, t0), seq_guard_initial);
}

static void test_in_window(void **state)
{
    seq_guard_t g;
    (void)state;
    start(&g, 0xFFFFFFFEu, 0u);
    assert_int_equal(seq_guard_update(&g, 0xFFFFFFFFu, PERIOD), seq_guard_new);
    assert_int_equal(seq_guard_update(&g, 0u, 2u * PERIOD), seq_guard_new);        /* wraps */
    assert_int_equal(seq_guard_update(&g, 0u, 3u * PERIOD), seq_guard_repeated);
    assert_int_equal(seq_guard_update(&g, 1000u, 4u * PERIOD), seq_guard_new);     /* = window */
    assert_int_equal(seq_guard_update(&g, 2001u, 5u * PERIOD), seq_guard_jump);    /* window + 1 */
    assert_int_equal(seq_guard_update(&g, 999u, 6u * PERIOD), seq_guard_old);
    assert_int_equal(seq_guard_last(&g), 1000u);
}

/* One forged seq + 10^6, then the genuine stream: the forgery is a jump, every genuine message
 * after it is new (none lost). */
static void test_forged_jump(void **state)
{
    seq_guard_t g;
    uint32_t k;
    (void)state;
    start(&g, 100u, 0u);
    assert_int_equal(seq_guard_update(&g, 100u + 1000000u, PERIOD), seq_guard_jump);
    for (k = 1u; k <= 1000u; k++) {
        assert_int_equal(seq_guard_update(&g, 100u + k, (uint64_t)(k + 1u) * PERIOD), seq_guard_new);
    }
    assert_int_equal(g.count[seq_guard_jump], 1u);
}

/* A blind attacker sends an ordered forged run (seq + 10^6, + 1, ...) at 10 kHz between the
 * genuine messages at 1 kHz: each genuine message forgets the run, and the reference is never
 * 200 ms quiet: nothing forged is adopted, nothing genuine lost. */
static void test_forged_run_interleaved(void **state)
{
    seq_guard_t g;
    uint32_t k, f = 5000000u, i;
    (void)state;
    start(&g, 0u, 0u);
    for (k = 1u; k <= 500u; k++) {
        for (i = 0u; i < 10u; i++) {
            assert_int_equal(seq_guard_update(&g, f++, (uint64_t)k * PERIOD - 1u), seq_guard_jump);
        }
        assert_int_equal(seq_guard_update(&g, k, (uint64_t)k * PERIOD), seq_guard_new);
    }
    assert_int_equal(g.count[seq_guard_resync], 0u);
}

/* Replay of 300 captured messages (seq 1..300) in one burst during the live stream at seq 1000:
 * all old, none adopted (the reference was adopted 0.5 ms earlier, not quiet); the genuine
 * stream goes on new. */
static void test_replay_burst(void **state)
{
    seq_guard_t g;
    uint32_t k;
    (void)state;
    start(&g, 1000u, 1000u * PERIOD);
    for (k = 1u; k <= 300u; k++) {
        assert_int_equal(seq_guard_update(&g, k, 1000u * PERIOD + PERIOD / 2u), seq_guard_old);
    }
    assert_int_equal(seq_guard_update(&g, 1001u, 1001u * PERIOD), seq_guard_new);
    assert_int_equal(g.count[seq_guard_old], 300u);
}

/* A genuine restart: the old stream stops at seq 5000 at t = 5 s, the new one starts at seq 0
 * at t = 5.3 s (> 200 ms quiet), one per period. Messages 0, 1, 2 are old (a run of 1, 2, 3
 * values), message 3 completes sync_n + 1 = 4 values: resync; then new. sync_n = 3 messages
 * (3 periods) dropped. */
static void test_restart(void **state)
{
    seq_guard_t g;
    const uint64_t t0 = 5300u * (uint64_t)PERIOD;
    uint32_t k;
    (void)state;
    start(&g, 5000u, 5000u * (uint64_t)PERIOD);
    for (k = 0u; k < cfg.sync_n; k++) {
        assert_int_equal(seq_guard_update(&g, k, t0 + k * PERIOD), seq_guard_old);
    }
    assert_int_equal(seq_guard_update(&g, cfg.sync_n, t0 + cfg.sync_n * PERIOD), seq_guard_resync);
    assert_int_equal(seq_guard_update(&g, cfg.sync_n + 1u, t0 + (cfg.sync_n + 1u) * PERIOD),
                     seq_guard_new);
    assert_int_equal(g.count[seq_guard_old], cfg.sync_n);
}

/* A restart that begins 50 ms after the old stream stopped: the run is long enough after 4
 * messages but the reference is quiet only from t_last + 200 ms: adopted on the message at
 * 200 ms, i.e. (200 - 50) ms / 1 ms = the 151st message; 150 dropped. */
static void test_restart_waits_for_quiet(void **state)
{
    seq_guard_t g;
    uint32_t k;
    (void)state;
    start(&g, 7u, 0u);
    for (k = 0u; k < 150u; k++) {
        assert_int_equal(seq_guard_update(&g, 1000000u + k, (50u + k) * (uint64_t)PERIOD), seq_guard_jump);
    }
    assert_int_equal(seq_guard_update(&g, 1000000u + 150u, 200u * (uint64_t)PERIOD), seq_guard_resync);
}

/* A restart's run broken by a value that does not follow it starts over. */
static void test_run_must_be_consecutive(void **state)
{
    seq_guard_t g;
    (void)state;
    start(&g, 9000u, 0u);
    const uint64_t t = 1000u * (uint64_t)PERIOD;
    assert_int_equal(seq_guard_update(&g, 10u, t), seq_guard_old);
    assert_int_equal(seq_guard_update(&g, 11u, t + 1u), seq_guard_old);
    assert_int_equal(seq_guard_update(&g, 50000u, t + 2u), seq_guard_jump); /* run restarts */
    assert_int_equal(seq_guard_update(&g, 12u, t + 3u), seq_guard_old);     /* restarts again */
    assert_int_equal(seq_guard_update(&g, 13u, t + 4u), seq_guard_old);
    assert_int_equal(seq_guard_update(&g, 14u, t + 5u), seq_guard_old);
    assert_int_equal(seq_guard_update(&g, 15u, t + 6u), seq_guard_resync); /* 12..15: 4 values */
}

/* A replayed run (old send stamps) is not adopted even after the genuine stream went quiet for
 * longer than quiet; the restarted sender (newer stamps) is, on its sync_n + 1-th message. */
static void test_replay_after_quiet_not_adopted(void **state)
{
    seq_guard_t g;
    const seq_guard_cfg_t c3 = {1000u, 3u, 100u}; /* window 1000, 3 confirmations, quiet 100 */
    (void)state;
    seq_guard_init(&g, &c3);
    for (uint32_t k = 0; k < 500u; ++k) { /* genuine: seq 5000.., sent at 10000 + k */
        assert_true(seq_guard_usable(seq_guard_update_sent(&g, 5000u + k, k, 10000u + k)));
    }
    /* 200 periods of silence, then the captured seqs 4000.. again, sent long ago */
    for (uint32_t k = 0; k < 50u; ++k) {
        assert_int_equal(seq_guard_update_sent(&g, 4000u + k, 700u + k, 9000u + k), seq_guard_old);
    }
    /* the genuine sender restarts at seq 0 with newer stamps: adopted on its 4th message */
    for (uint32_t k = 0; k < 3u; ++k) {
        assert_false(seq_guard_usable(seq_guard_update_sent(&g, k, 800u + k, 20000u + k)));
    }
    assert_int_equal(seq_guard_update_sent(&g, 3u, 803u, 20003u), seq_guard_resync);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_replay_after_quiet_not_adopted),
        cmocka_unit_test(test_in_window),
        cmocka_unit_test(test_forged_jump),
        cmocka_unit_test(test_forged_run_interleaved),
        cmocka_unit_test(test_replay_burst),
        cmocka_unit_test(test_restart),
        cmocka_unit_test(test_restart_waits_for_quiet),
        cmocka_unit_test(test_run_must_be_consecutive),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
