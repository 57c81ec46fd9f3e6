/* The saturation flags of fixq (firmware/core/fixq.h) exactly at the format limits: a result that
 * equals F_MAX (or INT64_MAX) is representable, so it is returned as is and the flag stays
 * unchanged ("SET to true when the result was clamped", fixq.h). The other fixq tests check
 * values one beyond the limit; the mutation campaign (docs/mutants.md) found the limit itself
 * unchecked. Exact integer results: the bound is equality. */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "firmware/core/fixq.h"

/* Narrowing from the wide accumulators: (2^15 - 1) 2^15 in Q2.30 is exactly FIXQ15_MAX = 32767,
 * (2^31 - 1) 2^31 in Q2.62 exactly INT32_MAX in Q1.31, (2^31 - 1) 2^16 in Q32.32 exactly
 * Q16_16_MAX: no rounding, no clamp, no flag. One LSB more is clamped and flagged (the
 * reference the limit is compared with). */
static void test_narrow_at_max_not_flagged(void **state)
{
    (void)state;
    bool sat = false;
    assert_int_equal(q15_from_q2_30_sat_flag((int64_t)INT16_MAX << 15, &sat), INT16_MAX);
    assert_false(sat);
    assert_int_equal(q31_from_q2_62_sat_flag((int64_t)INT32_MAX << 31, &sat), INT32_MAX);
    assert_false(sat);
    assert_int_equal(q16_16_from_q32_32_sat_flag((int64_t)INT32_MAX << 16, &sat), INT32_MAX);
    assert_false(sat);
    assert_int_equal(q15_from_q2_30_sat_flag(((int64_t)INT16_MAX + 1) << 15, &sat), INT16_MAX);
    assert_true(sat);
}

/* int64 accumulation: INT64_MAX - 1 + 1 and INT64_MIN + 1 + (-1) are the limits themselves,
 * exact, not flagged; one further is clamped and flagged. */
static void test_add_s64_at_limits_not_flagged(void **state)
{
    (void)state;
    bool sat = false;
    assert_true(fixq_add_s64_sat_flag(INT64_MAX - 1, 1, &sat) == INT64_MAX);
    assert_false(sat);
    assert_true(fixq_add_s64_sat_flag(INT64_MIN + 1, -1, &sat) == INT64_MIN);
    assert_false(sat);
    assert_true(fixq_add_s64_sat_flag(INT64_MAX - 1, 2, &sat) == INT64_MAX);
    assert_true(sat);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_narrow_at_max_not_flagged),
        cmocka_unit_test(test_add_s64_at_limits_not_flagged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
