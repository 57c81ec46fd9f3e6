/* firmware/core/fixq.h next to ARM CMSIS-DSP's public types in one translation unit (issue 21).
 * CMSIS-DSP declares q7_t, q15_t, q31_t, q63_t, float32_t, float64_t and the macros Q7/Q15/Q31
 * _MAX/_MIN (tests/common/cmsis_types_decl.h declares them as CMSIS does); fixq.h used to declare
 * q15_t, q31_t, Q15_MAX, ... itself, and a repeated typedef is not C99 (C11 allows it) while a
 * macro redefined differently is a constraint violation in every C standard. The first check is
 * therefore that this file compiles at all, with the project's -std=c99 -pedantic -Werror flags
 * on the host and, with arm-none-eabi-gcc for the Cortex-M4F, in make firmware-size
 * (FIXQ_TEST_CROSS_ONLY: there is no CMocka for the target, so only the compile is checked).
 * The run-time checks: fixq's types have CMSIS's widths and ranges, a CMSIS q31_t / q15_t buffer
 * is a fixq buffer bit for bit (pointers convert without a cast), and fixq functions called on
 * CMSIS-typed values give the saturated results fixq.h specifies. Every result is an exact
 * integer: the bound is equality. */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "firmware/core/fixq.h"
#include "tests/common/cmsis_types_decl.h"

#ifndef FIXQ_TEST_CROSS_ONLY
#include <cmocka.h>
#else
/* Compile-only stand-ins for the few CMocka names used below (the cross-compile runs nothing). */
struct CMUnitTest {
    void (*test_func)(void **state);
};
#define cmocka_unit_test(f) { f }
#define assert_int_equal(a, b) ((void)((a) == (b)))
#define assert_true(c) ((void)(c))
static int cross_run(const struct CMUnitTest *t, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        t[i].test_func(NULL);
    }
    return 0;
}
#define cmocka_run_group_tests(t, setup, teardown) cross_run((t), sizeof(t) / sizeof((t)[0]))
#endif

/* The widths and ranges are CMSIS's: fixq15_t / fixq31_t are 16 / 32 bits like q15_t / q31_t,
 * with the same limits, so one value means the same Q1.15 / Q1.31 number in both libraries.
 * The other CMSIS types only have to coexist: their documented widths. Exact (sizeof, integer
 * constants). */
static void test_widths_and_limits_match_cmsis(void **state)
{
    (void)state;
    assert_int_equal(sizeof(fixq15_t), sizeof(q15_t));
    assert_int_equal(sizeof(fixq31_t), sizeof(q31_t));
    assert_int_equal(sizeof(fixq15_t), 2u);
    assert_int_equal(sizeof(fixq31_t), 4u);
    assert_int_equal(FIXQ15_MAX, Q15_MAX);
    assert_int_equal(FIXQ15_MIN, Q15_MIN);
    assert_int_equal(FIXQ31_MAX, Q31_MAX);
    assert_int_equal(FIXQ31_MIN, Q31_MIN);
    assert_int_equal(sizeof(q7_t), 1u);
    assert_int_equal(sizeof(q63_t), 8u);
    assert_int_equal(sizeof(float32_t), sizeof(float));
    assert_int_equal(sizeof(float64_t), sizeof(double));
}

/* A CMSIS q31_t buffer (e.g. the output of an arm_*_q31 function) through fixq: the pointer
 * converts without a cast (the types are the same int32_t; an incompatible pointer would not
 * compile under -Werror), each element is converted explicitly, and q31_mul_sat squares it:
 * MAX^2 = (2^31 - 1)^2 2^-31 = 2^31 - 2 + 2^-31, rounded to 2^31 - 2; (-1)(-1) = 1 saturates
 * to FIXQ31_MAX (= Q31_MAX); (+-0.5)^2 = 0.25 = 2^29 exactly; 2^-31 squared rounds to 0. The
 * result goes back into a CMSIS buffer unchanged. */
static void test_cmsis_q31_buffer_through_fixq(void **state)
{
    (void)state;
    const q31_t in[5] = {Q31_MAX, Q31_MIN, INT32_C(0x40000000), -INT32_C(0x40000000), 1};
    const q31_t want[5] = {Q31_MAX - 1, Q31_MAX, INT32_C(0x20000000), INT32_C(0x20000000), 0};
    const fixq31_t *const p = in;
    q31_t out[5];
    bool sat = false;
    for (size_t i = 0; i < 5u; i++) {
        out[i] = (q31_t)q31_mul_sat_flag((fixq31_t)p[i], (fixq31_t)in[i], &sat);
        assert_int_equal(out[i], want[i]);
        assert_true(sat == (i >= 1u)); /* set by (-1)(-1), element 1, and sticky */
    }
}

/* fixq saturating arithmetic on CMSIS-typed Q1.15 / Q1.31 values: the results are the fixq.h
 * contract's (saturated, not wrapped), and they compare equal to CMSIS's limits. Q1.31 times a
 * Q16.16: -32768 * (-1) = 32768 saturates to Q16_16_MAX, 2.5 * 0.5 = 1.25 exactly. */
static void test_fixq_on_cmsis_values_saturates(void **state)
{
    (void)state;
    const q15_t a15 = Q15_MAX;
    const q15_t m15 = Q15_MIN;
    assert_int_equal(q15_add_sat((fixq15_t)a15, (fixq15_t)a15), Q15_MAX);
    assert_int_equal(q15_sub_sat((fixq15_t)m15, (fixq15_t)a15), Q15_MIN);
    assert_int_equal(q15_mul_sat((fixq15_t)m15, (fixq15_t)m15), Q15_MAX);
    const q31_t a31 = Q31_MAX;
    const q31_t m31 = Q31_MIN;
    assert_int_equal(q31_add_sat((fixq31_t)a31, (fixq31_t)a31), Q31_MAX);
    assert_int_equal(q31_neg_sat((fixq31_t)m31), Q31_MAX);
    assert_int_equal(q31_abs_sat((fixq31_t)m31), Q31_MAX);
    assert_int_equal(q16_16_mul_q31_sat(Q16_16_MIN, (fixq31_t)m31), Q16_16_MAX);
    const q31_t half = INT32_C(0x40000000);
    assert_int_equal(q16_16_mul_q31_sat((q16_16_t)(5 * 32768), (fixq31_t)half), 5 * 16384);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_widths_and_limits_match_cmsis),
        cmocka_unit_test(test_cmsis_q31_buffer_through_fixq),
        cmocka_unit_test(test_fixq_on_cmsis_values_saturates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
