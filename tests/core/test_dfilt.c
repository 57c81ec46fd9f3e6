/* Filtered derivative k s / (s + k) (firmware/core/dfilt.h), float and Q16.16 twins, against the
 * CONTINUOUS block (never against its difference equation): its low-frequency gain (a ramp of
 * slope r gives r; a slow sine keeps the continuous amplitude), and its step response (the
 * period average of the continuous response h k e^(-k t), which is what the held output must
 * reproduce, and its integral h (1 - e^(-k t))). k = 400 rad/s, T = 1 ms: the acceleration
 * filter of Problem 8.6. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "firmware/core/dfilt.h"

#define EPS_F 5.9604644775390625e-8 /* 2^-24 */
#define LSB47 7.105427357601002e-15 /* 2^-47 */

static const dfilt_cfg_t CFG = {400.0f, 1.0e-3f};
static const double K = 400.0, TS = 1.0e-3;

/* The Q16.16 twin's output (Q16.16 at the block's scale s) as a double. */
static double ys(const dfilt_q16_16_t *q, int64_t v)
{
    return ldexp((double)v, -(16 + (int)q->s));
}

/* Ramp x = r t from rest: the continuous block's output r (1 - e^(-k t)) settles at r; so must
 * both twins, to rounding. The ramp steps by 2^-10 per period (exact in float and Q16.16), so
 * only the constants and the state round: b and b/T are rounded once to float (2^-24 relative
 * each; the fixed gains keep that value, 31-bit mantissa); the float state z ~ x rounds by
 * <= 2^-24 |x| per step, which the filter forgets at the rate b, so z is off by <= 2^-24 |x| / b
 * and y by <= 2^-24 |x| / T = 2^-24 n r. Float bound (2 n + 8) 2^-24 r; fixed (Q17.47 state,
 * LSB 7e-15; output at scale s, LSB 2^-(16+s) = 7e-12 at b/T = 330) 1e-6 r; both once e^(-k t) < 1e-8 (after 50 periods). With the samples of the continuous response held instead (k (x - z), the
 * step-invariant form), the settled value would be k T / (1 - e^(-kT)) r = 1.213 r. */
static void test_ramp_gain_is_one(void **state)
{
    (void)state;
    dfilt_f32_t f;
    dfilt_q16_16_t q;
    assert_int_equal(dfilt_f32_init(&f, &CFG), dfilt_status_ok);
    assert_int_equal(dfilt_q16_16_init(&q, &CFG), dfilt_status_ok);
    const double step = 1.0 / 1024.0, r = step / TS;
    for (int n = 0; n < 200; n++) {
        bool sat = false;
        const float x = (float)(n * step);
        const double yf = (double)dfilt_f32_step(&f, x);
        const double yq = ys(&q, dfilt_q16_16_step_scaled(&q, (q16_16_t)(n * 64), &sat));
        assert_false(sat);
        const double cont = r * (1.0 - exp(-K * n * TS));
        if (n >= 50) {
            assert_true(fabs(yf - r) <= (2.0 * n + 8.0) * EPS_F * r);
            assert_true(fabs(yq - r) <= 1e-6 * r);
        } else {
            /* The start: the discrete output follows the continuous one within one period of
             * its decay: between cont(t) and cont(t + T). */
            const double cont_next = r * (1.0 - exp(-K * (n + 1) * TS));
            assert_true(yf >= cont - 1e-5 * r && yf <= cont_next + 1e-5 * r);
        }
    }
}

/* Sine x = sin(w t), w = 2 pi 10 rad/s (100 samples a period, 20 periods after 5 settling
 * ones): amplitude and phase from the exact DFT bin over whole periods. Continuous block:
 * |H| = w / sqrt(1 + (w/k)^2), arg H = pi/2 - atan(w/k). Bound on the amplitude 1e-4 relative:
 * the pole-matched, gain-matched discretization differs from the continuous block by
 * O((w T)^2 / 12) = 3e-4 of the phase slope's square, i.e. 1.3e-6 in magnitude at this w
 * (the held samples would be 21 % high). Phase: the discretization may lag by at most half a
 * period more than the continuous block (w T / 2 = 0.031 rad; it is 0.0021 rad). */
static void test_sine_matches_continuous(void **state)
{
    (void)state;
    dfilt_f32_t f;
    dfilt_q16_16_t q;
    assert_int_equal(dfilt_f32_init(&f, &CFG), dfilt_status_ok);
    assert_int_equal(dfilt_q16_16_init(&q, &CFG), dfilt_status_ok);
    const double w = 2.0 * M_PI * 10.0;
    double cf = 0.0, sf = 0.0, cq = 0.0, sq = 0.0;
    const int n0 = 500, n1 = 2500;
    for (int n = 0; n < n1; n++) {
        bool sat = false;
        const double x = sin(w * n * TS);
        const double yf = (double)dfilt_f32_step(&f, (float)x);
        const double yq = ys(&q, dfilt_q16_16_step_scaled(&q, q16_16_from_f32((float)x), &sat));
        assert_false(sat);
        if (n >= n0) {
            cf += yf * cos(w * n * TS);
            sf += yf * sin(w * n * TS);
            cq += yq * cos(w * n * TS);
            sq += yq * sin(w * n * TS);
        }
    }
    const double m = (double)(n1 - n0) / 2.0;
    const double amp_c = w / sqrt(1.0 + (w / K) * (w / K));
    const double ph_c = M_PI / 2.0 - atan(w / K);
    const double amp_f = hypot(cf, sf) / m, ph_f = atan2(cf, sf);
    const double amp_q = hypot(cq, sq) / m, ph_q = atan2(cq, sq);
    assert_true(fabs(amp_f - amp_c) <= 1e-4 * amp_c);
    assert_true(fabs(amp_q - amp_c) <= 1e-4 * amp_c);
    assert_true(ph_f <= ph_c + 1e-9 && ph_f >= ph_c - w * TS / 2.0);
    assert_true(ph_q <= ph_c + 1e-9 && ph_q >= ph_c - w * TS / 2.0);
}

/* Step h = 0.5 from rest at x = 0: the held output y_n over [nT, (n+1)T) must be the average of
 * the continuous response h k e^(-k t) over that period, h (e^(-k n T) - e^(-k (n+1) T)) / T,
 * and the running sum T sum y the continuous integral h (1 - e^(-k (n+1) T)). Float bound: z
 * carries <= 2 roundings of |z| <= h per step (absolute n 2 h 2^-24), amplified by b/T in y, plus
 * the constants' 2^-24: (b/T) 2 (n + 2) h 2^-24 + 3 |ref| 2^-24. Fixed: the input 0.5 is exact,
 * the state's floor adds <= 1 LSB of Q17.47 per step, (n + 2) LSB47 (b/T + 1) in y, and y's own
 * floor 2^-(16+s) (2^-37 here), plus the constants' float rounding as for the float twin. */
static void test_step_area(void **state)
{
    (void)state;
    dfilt_f32_t f;
    dfilt_q16_16_t q;
    assert_int_equal(dfilt_f32_init(&f, &CFG), dfilt_status_ok);
    assert_int_equal(dfilt_q16_16_init(&q, &CFG), dfilt_status_ok);
    dfilt_f32_reset(&f, 0.0f);
    dfilt_q16_16_reset(&q, 0);
    const double h = 0.5, bt = (1.0 - exp(-K * TS)) / TS;
    double area_f = 0.0, area_q = 0.0;
    for (int n = 0; n < 40; n++) {
        bool sat = false;
        const double yf = (double)dfilt_f32_step(&f, (float)h);
        const double yq = ys(&q, dfilt_q16_16_step_scaled(&q, q16_16_from_f32((float)h), &sat));
        assert_false(sat);
        const double ref = h * (exp(-K * n * TS) - exp(-K * (n + 1) * TS)) / TS;
        const double bf = bt * 2.0 * (n + 2) * h * EPS_F + 3.0 * fabs(ref) * EPS_F;
        assert_true(fabs(yf - ref) <= bf);
        assert_true(fabs(yq - ref) <= bf + (n + 2) * LSB47 * (bt + 1.0) + ldexp(1.0, -(16 + (int)q.s)));
        area_f += TS * yf;
        area_q += TS * yq;
        const double integral = h * (1.0 - exp(-K * (n + 1) * TS));
        assert_true(fabs(area_f - integral) <= 2.0 * (n + 2) * h * EPS_F + 1e-12);
        assert_true(fabs(area_q - integral) <= 2.0 * (n + 2) * h * EPS_F + 1e-12);
    }
    /* Reset to x0: a constant input x0 then gives exactly 0. */
    dfilt_f32_reset(&f, 2.0f);
    dfilt_q16_16_reset(&q, 2 * 65536);
    bool sat = false;
    assert_true(fabsf(dfilt_f32_step(&f, 2.0f)) <= 0.0f);
    assert_true(dfilt_q16_16_step_scaled(&q, 2 * 65536, &sat) == 0);
}

/* Saturation: the largest Q16.16 step from the most negative state (a difference of 65536,
 * beyond the Q16.16 range the difference is clamped to) says so, and its derivative (65536 in
 * 1 ms at gain b/T = 330/s) rounds to the largest Q16.16 value. */
static void test_q_saturation_flagged(void **state)
{
    (void)state;
    dfilt_q16_16_t q;
    assert_int_equal(dfilt_q16_16_init(&q, &CFG), dfilt_status_ok);
    dfilt_q16_16_reset(&q, INT32_MIN);
    bool sat = false;
    const int64_t y = dfilt_q16_16_step_scaled(&q, INT32_MAX, &sat);
    assert_true(sat);
    bool sat_out = false;
    assert_true(q16_16_from_scaled_sat_flag(y, q.s, &sat_out) == Q16_16_MAX);
    assert_true(sat_out);
}

/* The state stays in the Q16.16 range without a clamp of its own (dfilt.c): inputs jumping
 * between the range ends and random values, at the largest accepted b (k T just below pi/2,
 * b = 0.79) and at CFG's, keep |z| <= 2^62 (the Q17.47 form of +-32768) after every step, and
 * a constant input afterwards still settles z on it (within 1 LSB of Q16.16, 2^31 in Q17.47). */
static void test_q_state_in_range(void **state)
{
    (void)state;
    const dfilt_cfg_t cfgs[2] = {CFG, {1570.0f, 1.0e-3f}};
    const int32_t ends[4] = {INT32_MIN, INT32_MAX, INT32_MAX, INT32_MIN};
    for (unsigned c = 0u; c < 2u; c++) {
        dfilt_q16_16_t q;
        assert_int_equal(dfilt_q16_16_init(&q, &cfgs[c]), dfilt_status_ok);
        uint64_t lcg = 3u;
        for (int k = 0; k < 20000; k++) {
            lcg = lcg * UINT64_C(6364136223846793005) + UINT64_C(1442695040888963407);
            const int32_t x = (k % 3 == 2) ? (int32_t)(uint32_t)(lcg >> 32) : ends[(lcg >> 40) & 3u];
            bool sat = false;
            (void)dfilt_q16_16_step_scaled(&q, x, &sat);
            if (q.z_q17_47 > (INT64_C(1) << 62) || q.z_q17_47 < -(INT64_C(1) << 62)) {
                fail_msg("cfg %u step %d: z = %lld", c, k, (long long)q.z_q17_47);
            }
        }
        for (int k = 0; k < 2000; k++) {
            bool sat = false;
            (void)dfilt_q16_16_step_scaled(&q, INT32_MIN, &sat);
        }
        assert_true(q.z_q17_47 - q17_47_from_q16_16(INT32_MIN) <= (INT64_C(1) << 31));
    }
}

static void test_bad_cfg(void **state)
{
    (void)state;
    dfilt_f32_t f;
    dfilt_q16_16_t q;
    dfilt_cfg_t c = {1600.0f, 1.0e-3f}; /* k T = 1.6 > pi/2 */
    assert_int_equal(dfilt_f32_init(&f, &c), dfilt_status_bad_cfg);
    assert_int_equal(dfilt_q16_16_init(&q, &c), dfilt_status_bad_cfg);
    c.bandwidth_rad_s = 0.0f;
    assert_int_equal(dfilt_f32_init(&f, &c), dfilt_status_bad_cfg);
    c.bandwidth_rad_s = 400.0f;
    c.period_s = 0.0f;
    assert_int_equal(dfilt_f32_init(&f, &c), dfilt_status_bad_cfg);
    c.period_s = NAN;
    assert_int_equal(dfilt_q16_16_init(&q, &c), dfilt_status_bad_cfg);
    assert_int_equal(dfilt_f32_init(NULL, &CFG), dfilt_status_bad_cfg);
    assert_int_equal(dfilt_q16_16_init(&q, NULL), dfilt_status_bad_cfg);
    c.bandwidth_rad_s = 1570.0f; /* k T = 1.57 <= pi/2: accepted */
    c.period_s = 1.0e-3f;
    assert_int_equal(dfilt_f32_init(&f, &c), dfilt_status_ok);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ramp_gain_is_one),
        cmocka_unit_test(test_sine_matches_continuous),
        cmocka_unit_test(test_step_area),
        cmocka_unit_test(test_q_saturation_flagged),
        cmocka_unit_test(test_q_state_in_range),
        cmocka_unit_test(test_bad_cfg),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
