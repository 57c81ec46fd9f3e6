/* The multi-period backward difference of the fixed velocity estimator (firmware/core/velest.h,
 * velest_diff_q16_16_step_n), whose division the mutation campaign (docs/mutants.md) found
 * unchecked below the output LSB: velest.h says r_s = (d G_s) / n_periods "rounded to nearest
 * (ties away from zero)", at the block's scale s (G_s = scale_s, read from the block). Without the
 * filter v_s = r_s, so vel_s must equal the rounded quotient exactly, computed here in integers:
 * round(x / n) = (2 |x| + n) div (2 n) with the sign of x. n = 3, 5, 7 and d = +/-1 .. +/-6: the
 * remainders cover below and above one half, either sign (G_s comes from a 24-bit float: its low
 * bits are zero, so even n divide it exactly and only odd n test the rounding). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "firmware/core/velest.h"

static int64_t round_div(int64_t x, int64_t n)
{
    const int64_t m = (x < 0) ? -x : x;
    const int64_t q = (2 * m + n) / (2 * n);
    return (x < 0) ? -q : q;
}

static void test_diff_n_periods_rounds(void **state)
{
    (void)state;
    /* 2 pi / 4096 rad per count at 1 kHz, no filter */
    const velest_diff_cfg_t cfg = {1e-3f, 6.283185307f / 4096.0f, 0.0f};
    velest_diff_q16_16_t v;
    assert_int_equal(velest_diff_q16_16_init(&v, &cfg), velest_status_ok);
    assert_false(v.has_filter);
    const int64_t g = v.scale_s;
    const uint32_t n[3] = {3u, 5u, 7u};
    uint32_t counts = 1000u;
    int seen_round_up = 0;
    for (unsigned i = 0; i < 3u; ++i) {
        for (int32_t d = -6; d <= 6; ++d) {
            velest_diff_q16_16_reset(&v, counts, 0);
            counts += (uint32_t)d;
            (void)velest_diff_q16_16_step_n(&v, counts, n[i]);
            const int64_t want = round_div((int64_t)d * g, (int64_t)n[i]);
            assert_true(v.vel_s == want);
            seen_round_up += (want != ((int64_t)d * g) / (int64_t)n[i]);
        }
    }
    assert_true(seen_round_up > 0); /* not vacuous: some quotient is not its truncation */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_diff_n_periods_rounds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
