/* Two edges of the odometry (firmware/core/odom.h) the other odometry tests do not reach (the
 * mutation campaign, docs/mutants.md, found them unchecked):
 *  - the float exact (arc) update's sin(u)/u below |u| = 0.05, where odom.c uses a series that
 *    "keeps full float accuracy": checked against sinl(u)/u in long double;
 *  - the fixed twin's heading range [-pi, pi): a heading that lands exactly on the Q17.47 pi
 *    (round(pi 2^47)) must wrap to -pi, not stay at +pi. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "firmware/core/odom.h"

/* Exact odometry of one increment from theta = -dth/2: the heading of the chord, theta + dth/2, is
 * exactly 0 (x + -x), so cos = 1 and sin = 0 exactly and x = ds sinc(dth/2) with ds = 1: x is the
 * float sinc itself (one multiplication by 1, exact). Bound: 0.6 ulp of the true sin(u)/u (u/6
 * terms below 0.05 rad: the value is in [0.9995, 1), ulp 2^-24): "full float accuracy" is a
 * correctly rounded result, 0.5 ulp, plus 0.1 ulp for the rounding of the series' own
 * arithmetic. The u are near the top of the series' range, where its u^4/120 term (5e-8) is one
 * ulp: without that term the error there is 0.8 to 1.4 ulp. Also the y of the same step: exactly
 * 0 (sin 0). */
static void test_exact_sinc_small_angle(void **state)
{
    (void)state;
    const float u[6] = {0.049999978f, 0.0499f, 0.0495f, 0.049f, 0.0485f, 0.048f};
    const double ulp = ldexp(1.0, -24);
    for (unsigned k = 0; k < 6u; ++k) {
        const float dth = 2.0f * u[k]; /* exact: half = 0.5 dth = u */
        const odom_pose_f32_t p0 = {0.0f, 0.0f, -u[k]};
        const odom_pose_f32_t p = odom_increment_f32(p0, 1.0f, dth, odom_method_exact);
        const long double ul = (long double)u[k];
        const long double want = sinl(ul) / ul;
        const double err = (double)fabsl((long double)p.x_m - want) / ulp;
        assert_true(err <= 0.6);
        assert_true(fabsf(p.y_m) <= 0.0f);
    }
}

/* The fixed twin's wrap at exactly +pi. With r = 0.0881693661 m (a float), d = 0.5 m and
 * cpr = 300119, the heading gain 2 pi r / (cpr d) 2^31 is 7928.00577 = m 2^13 with a 31-bit
 * mantissa m = 2078279144 = 4 D (fixq.h's gain format; asserted), so one count of the right wheel
 * turns the base by exactly D = 519569786 Q17.47 LSB (2^16 m 2^(13-31) = m / 4, no rounding).
 * D divides the Q17.47 pi P = round(pi 2^47) = 442139859501778 (pi 2^47 = 442139859501777.517):
 * P = 850973 D. So after 850972 one-count steps the heading is P - D (below pi: unchanged), and
 * the next step lands exactly on P, which the [-pi, pi) range (odom.h) maps to P - 2 pi, 2 pi =
 * round(2 pi 2^47) = 884279719003555 (2 pi 2^47 = 884279719003555.034): -442139859501777, and
 * -round(P 2^-31) = -205887 in Q16.16. Exact integer arithmetic: the bound is equality. */
static void test_q_heading_wrap_at_pi(void **state)
{
    (void)state;
    const int64_t d = 519569786;
    const int64_t p = INT64_C(442139859501778);
    const int64_t two_pi = INT64_C(884279719003555);
    assert_true(p % d == 0 && p / d == 850973);
    const odom_cfg_t cfg = {0.0881693661f, 0.5f, 300119u, odom_method_euler};
    odom_q16_16_t o;
    assert_int_equal(odom_q16_16_init(&o, &cfg), odom_status_ok);
    assert_int_equal(o.dth_gain.mant_q31, 4 * d);
    assert_int_equal(o.dth_gain.exp, 13);
    (void)odom_q16_16_step(&o, 0u, 0u);
    uint32_t right = 0u;
    for (; right < 850972u; ++right) {
        (void)odom_q16_16_step(&o, 0u, right + 1u);
    }
    assert_true(o.theta_q17_47 == p - d); /* just below pi: not wrapped */
    const odom_pose_q16_16_t pose = odom_q16_16_step(&o, 0u, right + 1u);
    assert_true(o.theta_q17_47 == p - two_pi);
    assert_int_equal(pose.theta_rad_q16_16, -205887);
    assert_int_equal(o.err.sat, 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_sinc_small_angle),
        cmocka_unit_test(test_q_heading_wrap_at_pi),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
