/* The controller's freshness rule for received states (firmware/app/state_fresh.h).
 * Every case is an exact classification: the rule is integer logic, so the bound is "exact";
 * the reason for each expected value is at the assertion. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/state_fresh.h"

static wire_state_t st(uint32_t seq, uint32_t cmd_seq, uint64_t t_send_ns)
{
    wire_state_t s;
    memset(&s, 0, sizeof s);
    s.seq = seq;
    s.cmd_seq = cmd_seq;
    s.t_send_ns = t_send_ns;
    return s;
}

#define MS 1000000ull

/* LCM (seq from the sender): cmd_seq not older, seq strictly newer. */
static void test_lcm(void **state)
{
    (void)state;
    const wire_state_t last = st(100u, 50u, 100u * MS);
    wire_state_t s = st(101u, 50u, 101u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 1, 1, 60u), state_fresh_yes); /* same cmd, newer seq */
    s = st(100u, 51u, 101u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 1, 1, 60u), state_fresh_old_seq); /* seq not newer */
    s = st(120u, 49u, 120u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 1, 1, 60u), state_fresh_old_cmd); /* older command */
    s = st(120u, 61u, 120u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 1, 1, 60u), state_fresh_future_cmd); /* not sent yet */
    /* the first state: only the future check applies; UINT32_MAX (no command yet) is older than 0 */
    s = st(0u, UINT32_MAX, 0u);
    assert_int_equal(state_fresh_check(0, NULL, &s, 1, 0, 0u), state_fresh_yes);
    const wire_state_t none = st(0u, UINT32_MAX, 0u);
    s = st(1u, 0u, MS);
    assert_int_equal(state_fresh_check(1, &none, &s, 1, 1, 0u), state_fresh_yes);
    assert_int_equal(state_fresh_check(1, NULL, &s, 1, 1, 0u), state_fresh_null);
    assert_int_equal(state_fresh_check(1, &last, NULL, 1, 1, 0u), state_fresh_null);
}

/* CAN (the receiver numbers the states): a newer command, or the same command answered again at
 * least half a period later (the real-time simulator's next tick after a lost command). */
static void test_can(void **state)
{
    (void)state;
    const wire_state_t last = st(7u, 50u, 100u * MS);
    wire_state_t s = st(8u, 51u, 101u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_yes);
    /* same command, one period later: a newer measurement (it used to be discarded) */
    s = st(8u, 50u, 101u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_yes);
    /* exactly half a period later: the documented threshold is inclusive */
    s = st(8u, 50u, 100u * MS + STATE_FRESH_MIN_DT_NS);
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_yes);
    /* 1 ns short of it, the same stamp, or an older one (a delayed copy): not fresh */
    s = st(8u, 50u, 100u * MS + STATE_FRESH_MIN_DT_NS - 1u);
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_old_stamp);
    s = st(8u, 50u, 100u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_old_stamp);
    s = st(8u, 50u, 87u * MS); /* delayed by 13 periods: passes the mod-16 E2E counter */
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_old_stamp);
    s = st(8u, 37u, 87u * MS); /* the same, answering an older command */
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_old_cmd);
    /* the receiver's own seq is not looked at over CAN */
    s = st(0u, 51u, 101u * MS);
    assert_int_equal(state_fresh_check(1, &last, &s, 0, 1, 60u), state_fresh_yes);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lcm),
        cmocka_unit_test(test_can),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
