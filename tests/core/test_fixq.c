/* Tests of firmware/core/fixq.h: edge vectors, saturation of every operation, randomized comparison
 * against double (or exact 128-bit integer) references with LSB bounds, conversion round trips and
 * the sin/cos error bound against libm. Fixed-seed PRNG (splitmix64) so every run is identical. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>

#include "firmware/core/fixq.h"
#include "tests/common/test_rng.h"

__extension__ typedef __int128 s128;

#define N_RANDOM 200000

static test_rng_t rng; /* splitmix64, seeded per test: rng.s = N */
/* Random int32 with a random magnitude scale, so small and large values are both exercised. */
static int32_t rnd_i32(void)
{
    const uint64_t r = test_rng_next(&rng);
    const unsigned bits = (unsigned)(r % 32u) + 1u;
    const int64_t v = (int64_t)((r >> 8) & ((UINT64_C(1) << bits) - 1u));
    return (int32_t)(((r >> 6) & 1u) ? -v : (v > INT32_MAX ? INT32_MAX : v));
}
static int16_t rnd_i16(void)
{
    return (int16_t)(rnd_i32() / 65536);
}

/* Exact reference rounding of a rational n / 2^k, ties away from zero, on 128-bit integers. */
static s128 ref_shr(s128 n, unsigned k)
{
    if (k == 0u) {
        return n;
    }
    const s128 half = (s128)1 << (k - 1u);
    return (n >= 0) ? (n + half) / ((s128)1 << k) : -((-n + half) / ((s128)1 << k));
}
static int64_t ref_clamp(s128 v, int64_t lo, int64_t hi)
{
    return (v > hi) ? hi : ((v < lo) ? lo : (int64_t)v);
}

static void test_conversion_edges(void **state)
{
    (void)state;
    /* Exact expectations: these are the definitions (0 LSB tolerance). */
    assert_int_equal(q15_from_f32(0.0f), 0);
    assert_int_equal(q15_from_f32(1.0f), FIXQ15_MAX);      /* saturates */
    assert_int_equal(q15_from_f32(-1.0f), FIXQ15_MIN);     /* exact */
    assert_int_equal(q15_from_f32(-2.0f), FIXQ15_MIN);
    assert_int_equal(q15_from_f32(NAN), 0);
    assert_int_equal(q15_from_f32(INFINITY), FIXQ15_MAX);
    assert_int_equal(q15_from_f32(-INFINITY), FIXQ15_MIN);
    assert_int_equal(q15_from_f32(0.5f / 32768.0f), 1);   /* tie away from zero */
    assert_int_equal(q15_from_f32(-0.5f / 32768.0f), -1);
    assert_int_equal(q15_from_f32(0.49f / 32768.0f), 0);
    assert_int_equal(q15_from_f32(1.5f / 32768.0f), 2);
    assert_int_equal(q15_from_f32(-2.5f / 32768.0f), -3);
    /* rounds to 32768 -> saturates */
    assert_int_equal(q15_from_f32(32767.5f / 32768.0f), FIXQ15_MAX);
    assert_int_equal(q31_from_f32(1.0f), FIXQ31_MAX);
    assert_int_equal(q31_from_f32(-1.0f), FIXQ31_MIN);
    assert_int_equal(q31_from_f32(NAN), 0);
    assert_int_equal(q31_from_f32(0.5f), 1 << 30);
    assert_int_equal(q16_16_from_f32(32768.0f), Q16_16_MAX);
    assert_int_equal(q16_16_from_f32(-32768.0f), Q16_16_MIN);
    assert_int_equal(q16_16_from_f32(-32769.0f), Q16_16_MIN);
    assert_int_equal(q16_16_from_f32(1.0f), 65536);
    assert_int_equal(q16_16_from_f32(-0.5f / 65536.0f), -1);
    assert_int_equal(q16_16_from_f32(0.5f / 65536.0f), 1);
    assert_int_equal(q16_16_from_f32(NAN), 0);
    bool sat = false;
    (void)q16_16_from_f32_flag(1.0f, &sat);
    assert_false(sat);
    (void)q16_16_from_f32_flag(1e6f, &sat);
    assert_true(sat);
    sat = false;
    (void)q31_from_f32_flag(-1.0f, &sat); /* exactly -1 is representable: no saturation */
    assert_false(sat);
    (void)q15_from_f32_flag(1.0f, &sat);
    assert_true(sat);
}

static void test_conversion_round_trips(void **state)
{
    (void)state;
    /* q15 -> f32 -> q15 is the identity for all 65536 values (float holds 15 bits exactly). */
    for (int32_t i = INT16_MIN; i <= INT16_MAX; i++) {
        assert_int_equal(q15_from_f32(q15_to_f32((fixq15_t)i)), i);
    }
    /* q16_16 and q31 with |x| < 2^24: exact in float, identity (0 LSB). Larger: float keeps 24
     * bits, so the round trip error is <= 2^(bits-24) / 2 LSB: bound |x| * 2^-24. */
    rng.s = 1u;
    for (int n = 0; n < N_RANDOM; n++) {
        const int32_t x = rnd_i32();
        const int64_t r16 = q16_16_from_f32(q16_16_to_f32(x));
        const int64_t r31 = q31_from_f32(q31_to_f32(x));
        const double bound = fabs((double)x) * ldexp(1.0, -24) + 0.0;
        if (x > -(1 << 24) && x < (1 << 24)) {
            assert_int_equal(r16, x);
            assert_int_equal(r31, x);
        }
        assert_true(fabs((double)(r16 - x)) <= bound);
        assert_true(fabs((double)(r31 - x)) <= bound);
    }
    /* from_f32 error <= 0.5 LSB on random floats in range (reference in double, exact for floats). */
    for (int n = 0; n < N_RANDOM; n++) {
        const float f = (float)((double)rnd_i32() / 2147483648.0 * 30000.0);
        const double err = (double)q16_16_from_f32(f) - (double)f * 65536.0;
        assert_true(fabs(err) <= 0.5);
        const float g = (float)((double)rnd_i32() / 2147483648.0);
        const double err31 = (double)q31_from_f32(g) - (double)g * 2147483648.0;
        assert_true(fabs(err31) <= 0.5 || (g >= 1.0f));
    }
}

static void test_add_sub_neg_abs(void **state)
{
    (void)state;
    /* Edge vectors: exact by definition. */
    assert_int_equal(q15_add_sat(FIXQ15_MAX, 1), FIXQ15_MAX);
    assert_int_equal(q15_add_sat(FIXQ15_MIN, -1), FIXQ15_MIN);
    assert_int_equal(q15_sub_sat(FIXQ15_MIN, 1), FIXQ15_MIN);
    assert_int_equal(q15_sub_sat(0, FIXQ15_MIN), FIXQ15_MAX);
    assert_int_equal(q15_neg_sat(FIXQ15_MIN), FIXQ15_MAX);
    assert_int_equal(q15_abs_sat(FIXQ15_MIN), FIXQ15_MAX);
    assert_int_equal(q15_abs_sat(-1), 1);
    assert_int_equal(q31_add_sat(FIXQ31_MAX, FIXQ31_MAX), FIXQ31_MAX);
    assert_int_equal(q31_add_sat(FIXQ31_MIN, FIXQ31_MIN), FIXQ31_MIN);
    assert_int_equal(q31_sub_sat(FIXQ31_MAX, -1), FIXQ31_MAX);
    assert_int_equal(q31_neg_sat(FIXQ31_MIN), FIXQ31_MAX);
    assert_int_equal(q31_abs_sat(FIXQ31_MIN), FIXQ31_MAX);
    assert_int_equal(q31_neg_sat(FIXQ31_MAX), -FIXQ31_MAX);
    assert_int_equal(q16_16_add_sat(Q16_16_MAX, 1), Q16_16_MAX);
    assert_int_equal(q16_16_sub_sat(Q16_16_MIN, 1), Q16_16_MIN);
    assert_int_equal(q16_16_neg_sat(Q16_16_MIN), Q16_16_MAX);
    assert_int_equal(q16_16_abs_sat(Q16_16_MIN), Q16_16_MAX);
    bool sat = false;
    (void)q16_16_add_sat_flag(1, 2, &sat);
    assert_false(sat);
    (void)q16_16_add_sat_flag(Q16_16_MAX, 2, &sat);
    assert_true(sat);
    (void)q16_16_add_sat_flag(1, 2, &sat); /* sticky: stays set */
    assert_true(sat);
    /* Random: exactly the clamped integer sum (0 LSB). */
    rng.s = 2u;
    for (int n = 0; n < N_RANDOM; n++) {
        const int32_t a = rnd_i32(), b = rnd_i32();
        const int16_t c = rnd_i16(), d = rnd_i16();
        assert_int_equal(q31_add_sat(a, b), ref_clamp((s128)a + b, INT32_MIN, INT32_MAX));
        assert_int_equal(q31_sub_sat(a, b), ref_clamp((s128)a - b, INT32_MIN, INT32_MAX));
        assert_int_equal(q15_add_sat(c, d), ref_clamp((s128)c + d, INT16_MIN, INT16_MAX));
        assert_int_equal(q15_sub_sat(c, d), ref_clamp((s128)c - d, INT16_MIN, INT16_MAX));
        bool s = false;
        const int64_t exact = (int64_t)a + b;
        (void)q31_add_sat_flag(a, b, &s);
        assert_int_equal(s, exact > INT32_MAX || exact < INT32_MIN);
    }
}

static void test_mul(void **state)
{
    (void)state;
    /* Edge vectors (exact expectations). */
    assert_int_equal(q15_mul_sat(FIXQ15_MIN, FIXQ15_MIN), FIXQ15_MAX); /* (-1)(-1) = 1 saturates */
    assert_int_equal(q31_mul_sat(FIXQ31_MIN, FIXQ31_MIN), FIXQ31_MAX);
    assert_int_equal(q31_mul_sat(FIXQ31_MIN, FIXQ31_MAX), -FIXQ31_MAX);
    assert_int_equal(q31_mul_sat(1, 1 << 30), 1);   /* 0.5 LSB tie -> away from zero */
    assert_int_equal(q31_mul_sat(-1, 1 << 30), -1);
    assert_int_equal(q15_mul_sat(-1, 1 << 14), -1);
    assert_int_equal(q15_mul_sat(1, (1 << 14) - 1), 0);
    assert_int_equal(q16_16_mul_sat(Q16_16_MAX, Q16_16_MAX), Q16_16_MAX);
    assert_int_equal(q16_16_mul_sat(Q16_16_MIN, Q16_16_MAX), Q16_16_MIN);
    assert_int_equal(q16_16_mul_sat(3 * 65536, -2 * 65536), -6 * 65536);
    assert_int_equal(q16_16_mul_q31_sat(Q16_16_MIN, FIXQ31_MIN), Q16_16_MAX);
    assert_int_equal(q16_16_mul_q31_sat(65536, 1 << 30), 32768);
    bool sat = false;
    (void)q31_mul_sat_flag(FIXQ31_MIN, FIXQ31_MAX, &sat);
    assert_false(sat);
    (void)q31_mul_sat_flag(FIXQ31_MIN, FIXQ31_MIN, &sat);
    assert_true(sat);
    /* Random vs double reference: error <= 0.5 LSB (the rounding), plus 1e-6 LSB for the double
     * reference's own rounding of the 62-bit product (53-bit mantissa: 2^-22 LSB). Also compared
     * bit-exactly with the exact 128-bit reference. */
    rng.s = 3u;
    double max_err = 0.0;
    for (int n = 0; n < N_RANDOM; n++) {
        const int32_t a = rnd_i32(), b = rnd_i32();
        const int16_t c = rnd_i16(), d = rnd_i16();
        const double r31 = (double)a * (double)b / 2147483648.0;
        const double r16 = (double)a * (double)b / 65536.0;
        const double r15 = (double)c * (double)d / 32768.0;
        const int32_t m31 = q31_mul_sat(a, b), m16 = q16_16_mul_sat(a, b);
        const int16_t m15 = q15_mul_sat(c, d);
        if (r31 < 2147483647.0) {
            assert_true(fabs((double)m31 - r31) <= 0.5 + 1e-6);
            max_err = fmax(max_err, fabs((double)m31 - r31));
        }
        if (fabs(r16) < 2147483647.0) {
            assert_true(fabs((double)m16 - r16) <= 0.5 + 1e-6);
        } else {
            assert_int_equal(m16, r16 > 0 ? Q16_16_MAX : Q16_16_MIN);
        }
        if (r15 < 32767.0) {
            assert_true(fabs((double)m15 - r15) <= 0.5 + 1e-9);
        }
        assert_int_equal(m16, ref_clamp(ref_shr((s128)a * b, 16u), INT32_MIN, INT32_MAX));
        assert_int_equal(q16_16_mul_q31_sat(a, b),
                         ref_clamp(ref_shr((s128)a * b, 31u), INT32_MIN, INT32_MAX));
    }
    print_message("q31_mul max error %.6f LSB\n", max_err);
}

static void test_div(void **state)
{
    (void)state;
    /* Division by zero saturates toward the sign of num; 0/0 -> 0; the flag reports all three. */
    bool sat = false;
    assert_int_equal(q16_16_div_sat_flag(5, 0, &sat), Q16_16_MAX);
    assert_true(sat);
    assert_int_equal(q16_16_div_sat(-5, 0), Q16_16_MIN);
    sat = false;
    assert_int_equal(q16_16_div_sat_flag(0, 0, &sat), 0);
    assert_true(sat);
    assert_int_equal(q31_div_sat(1, 0), FIXQ31_MAX);
    assert_int_equal(q15_div_sat(FIXQ15_MIN, 0), FIXQ15_MIN);
    /* Edge vectors. */
    assert_int_equal(q31_div_sat(FIXQ31_MIN, FIXQ31_MIN), FIXQ31_MAX); /* 1 saturates */
    /* -1.0000000005 -> saturates */
    assert_int_equal(q31_div_sat(FIXQ31_MIN, FIXQ31_MAX), FIXQ31_MIN);
    assert_int_equal(q31_div_sat(1 << 29, 1 << 30), 1 << 30); /* 0.25/0.5 = 0.5 */
    assert_int_equal(q16_16_div_sat(Q16_16_MIN, -65536), Q16_16_MAX);
    assert_int_equal(q16_16_div_sat(65536, 3 * 65536), 21845); /* 0.33333 -> 21845.33 */
    assert_int_equal(q16_16_div_sat(1, 2 * 65536), 1);         /* 0.5 LSB tie -> 1 */
    assert_int_equal(q16_16_div_sat(-1, 2 * 65536), -1);
    assert_int_equal(q15_div_sat(1, 2), 16384);
    /* Random vs double: <= 0.5 LSB + 1e-6 (double quotient rounding). */
    rng.s = 4u;
    for (int n = 0; n < N_RANDOM; n++) {
        const int32_t a = rnd_i32(), b = rnd_i32();
        if (b == 0) {
            continue;
        }
        const double r16 = (double)a / (double)b * 65536.0;
        const double r31 = (double)a / (double)b * 2147483648.0;
        const int32_t d16 = q16_16_div_sat(a, b), d31 = q31_div_sat(a, b);
        if (fabs(r16) < 2147483647.0) {
            assert_true(fabs((double)d16 - r16) <= 0.5 + 1e-6);
        } else {
            assert_int_equal(d16, r16 > 0 ? Q16_16_MAX : Q16_16_MIN);
        }
        if (fabs(r31) < 2147483647.0) {
            assert_true(fabs((double)d31 - r31) <= 0.5 + 1e-6);
        } else {
            assert_int_equal(d31, r31 > 0 ? FIXQ31_MAX : FIXQ31_MIN);
        }
        const int16_t c = rnd_i16(), d = rnd_i16();
        if (d != 0) {
            const double r15 = (double)c / (double)d * 32768.0;
            const int16_t d15 = q15_div_sat(c, d);
            if (fabs(r15) < 32767.0) {
                assert_true(fabs((double)d15 - r15) <= 0.5 + 1e-9);
            } else {
                assert_int_equal(d15, r15 > 0 ? FIXQ15_MAX : FIXQ15_MIN);
            }
        }
    }
}

static void test_shifts(void **state)
{
    (void)state;
    assert_int_equal(q31_shr_rnd(-1, 1), -1); /* -0.5 -> -1 (tie away) */
    assert_int_equal(q31_shr_rnd(1, 1), 1);
    assert_int_equal(q31_shr_rnd(-3, 1), -2);
    assert_int_equal(q31_shr_rnd(-5, 2), -1);  /* -1.25 -> -1 */
    assert_int_equal(q31_shr_rnd(FIXQ31_MIN, 31), -1);
    assert_int_equal(q31_shr_rnd(FIXQ31_MIN, 32), -1); /* -0.5 -> -1 */
    assert_int_equal(q31_shr_rnd(FIXQ31_MIN, 33), 0);
    assert_int_equal(q31_shr_rnd(FIXQ31_MAX, 200), 0);
    assert_int_equal(q31_shr_rnd(FIXQ31_MAX, 1), 1 << 30);
    assert_int_equal(q15_shr_rnd(FIXQ15_MIN, 15), -1);
    assert_int_equal(q15_shr_rnd(FIXQ15_MIN, 0), FIXQ15_MIN);
    assert_int_equal(q31_shl_sat(1, 30), 1 << 30);
    assert_int_equal(q31_shl_sat(1, 31), FIXQ31_MAX);
    assert_int_equal(q31_shl_sat(-1, 31), FIXQ31_MIN);
    assert_int_equal(q31_shl_sat(-1, 40), FIXQ31_MIN);
    assert_int_equal(q31_shl_sat(0, 1000), 0);
    assert_int_equal(q31_shl_sat(FIXQ31_MIN, 1), FIXQ31_MIN);
    assert_int_equal(q15_shl_sat(-3, 14), FIXQ15_MIN);
    assert_int_equal(q15_shl_sat(-2, 14), FIXQ15_MIN); /* exactly -32768, no saturation */
    bool sat = false;
    (void)q15_shl_sat_flag(-2, 14, &sat);
    assert_false(sat);
    (void)q15_shl_sat_flag(-3, 14, &sat);
    assert_true(sat);
    assert_int_equal(q16_16_shl_sat(65536, 14), 1 << 30);
    assert_int_equal(q16_16_shr_rnd(3 * 32768, 16), 2); /* 1.5 -> 2 */
    /* Random vs exact 128-bit reference (0 LSB). */
    rng.s = 5u;
    for (int n = 0; n < N_RANDOM; n++) {
        const int32_t a = rnd_i32();
        const unsigned k = (unsigned)(test_rng_next(&rng) % 40u);
        assert_int_equal(q31_shr_rnd(a, k), ref_shr(a, k));
        assert_int_equal(q31_shl_sat(a, k),
                         ref_clamp(k < 64u ? (s128)a * ((s128)1 << k) : 0, INT32_MIN, INT32_MAX));
    }
}

static void test_mac(void **state)
{
    (void)state;
    /* Saturation at the int64 range, flagged. */
    bool sat = false;
    assert_true(q31_mac_q2_62_flag(INT64_MAX - 1, FIXQ31_MIN, FIXQ31_MIN, &sat) == INT64_MAX);
    assert_true(sat);
    assert_true(q31_mac_q2_62(INT64_MIN, FIXQ31_MIN, 1) == INT64_MIN);
    assert_int_equal(q31_from_q2_62_sat(INT64_MAX), FIXQ31_MAX);
    assert_int_equal(q31_from_q2_62_sat(INT64_MIN), FIXQ31_MIN);
    assert_int_equal(q16_16_from_q32_32_sat(INT64_MIN), Q16_16_MIN);
    assert_int_equal(q15_from_q2_30_sat(-(INT64_C(1) << 14)), -1); /* -0.5 LSB -> -1 */
    assert_int_equal(q31_from_q2_62_sat((INT64_C(1) << 30) - 1), 0);
    /* Dot products of random length-16 vectors vs the exact 128-bit sum, rounded once: 0 LSB
     * (the accumulator is exact while no saturation happens). */
    rng.s = 6u;
    for (int n = 0; n < N_RANDOM / 16; n++) {
        int64_t a31 = 0, a16 = 0, a15 = 0;
        s128 r31 = 0, r16 = 0, r15 = 0;
        for (int k = 0; k < 16; k++) {
            const int32_t x = rnd_i32() / 8, y = rnd_i32() / 8; /* sum of 16 stays < 2 in Q2.62 */
            const int16_t c = rnd_i16(), d = rnd_i16();
            a31 = q31_mac_q2_62(a31, x, y);
            a16 = q16_16_mac_q32_32(a16, x, y);
            a15 = q15_mac_q2_30(a15, c, d);
            r31 += (s128)x * y;
            r16 += (s128)x * y;
            r15 += (s128)c * d;
        }
        assert_int_equal(q31_from_q2_62_sat(a31), ref_clamp(ref_shr(r31, 31u), INT32_MIN, INT32_MAX));
        assert_int_equal(q16_16_from_q32_32_sat(a16),
                         ref_clamp(ref_shr(r16, 16u), INT32_MIN, INT32_MAX));
        assert_int_equal(q15_from_q2_30_sat(a15), ref_clamp(ref_shr(r15, 15u), INT16_MIN, INT16_MAX));
    }
}

static void test_gain(void **state)
{
    (void)state;
    fixq_gain_t g;
    /* Construction: exact for floats in range (0 relative error), rejects out-of-range gains. */
    const float gains[] = {0.0013f * 1e-3f, 0.0936f, 1.0f, 0.5f, 21592.0f, 8.982272f, -3.25f,
                           1.9999999f, 1e9f};
    for (size_t i = 0; i < sizeof gains / sizeof gains[0]; i++) {
        assert_true(fixq_gain_from_f32(gains[i], &g));
        assert_true(fabsf(fixq_gain_to_f32(g) - gains[i]) <= 0.0f); /* exact */
        const int32_t m = g.mant_q31 < 0 ? -g.mant_q31 : g.mant_q31;
        assert_true(m >= (1 << 30)); /* normalised */
    }
    assert_true(fixq_gain_from_f32(0.0f, &g) && g.mant_q31 == 0);
    assert_false(fixq_gain_from_f32(NAN, &g));
    assert_false(fixq_gain_from_f32(INFINITY, &g));
    assert_false(fixq_gain_from_f32(3e9f, &g));
    assert_false(fixq_gain_from_f32(1e-13f, &g));
    /* From double: mantissa rounded to 31 bits, so relative error <= 2^-31 (half an LSB of the
     * normalised mantissa); same rejections as from float. */
    const double dgains[] = {2.0 * 3.14159265358979 * 0.1 / 4096.0, 1.0 / 0.001, 0.2 * 0.2,
                             -1.0 / 3.0, 0.99999999999, 2147483647.0};
    for (size_t i = 0; i < sizeof dgains / sizeof dgains[0]; i++) {
        assert_true(fixq_gain_from_f64(dgains[i], &g));
        const double back = ldexp((double)g.mant_q31 / 2147483648.0, g.exp);
        assert_true(fabs(back - dgains[i]) <= fabs(dgains[i]) * ldexp(1.0, -31));
        const int32_t m = g.mant_q31 < 0 ? -g.mant_q31 : g.mant_q31;
        assert_true(m >= (1 << 30)); /* normalised, also after rounding up to 1.0 */
    }
    assert_true(fixq_gain_from_f64(0.0, &g) && g.mant_q31 == 0);
    assert_false(fixq_gain_from_f64((double)NAN, &g));
    assert_false(fixq_gain_from_f64((double)INFINITY, &g));
    assert_false(fixq_gain_from_f64(2147483648.0, &g));
    assert_false(fixq_gain_from_f64(1e-13, &g));
    /* Saturation of the product to int64, flagged. */
    assert_true(fixq_gain_from_f32(4.0f, &g));
    bool sat = false;
    assert_true(q17_47_mul_gain_sat_flag(INT64_MAX / 2, g, &sat) == INT64_MAX);
    assert_true(sat);
    assert_true(q17_47_mul_gain_sat(INT64_MIN, g) == INT64_MIN);
    /* Random x (int64) and random gains vs the exact 128-bit reference: 0 LSB (bit exact). */
    rng.s = 7u;
    for (int n = 0; n < N_RANDOM; n++) {
        const int64_t x = (int64_t)(test_rng_next(&rng) >> (test_rng_next(&rng) % 64u)) * (((test_rng_next(&rng) & 1u) != 0u) ? -1 : 1);
        g.mant_q31 = (int32_t)((test_rng_next(&rng) >> 33) | (UINT64_C(1) << 30));
        if (test_rng_next(&rng) & 1u) {
            g.mant_q31 = -g.mant_q31;
        }
        g.exp = (int8_t)((int)(test_rng_next(&rng) % 72u) + FIXQ_GAIN_EXP_MIN);
        const int sh = 31 - g.exp;
        const s128 ref = ref_shr((s128)x * g.mant_q31, (unsigned)sh);
        assert_true(q17_47_mul_gain_sat(x, g) == ref_clamp(ref, INT64_MIN, INT64_MAX));
        /* The two 32x32 shortcuts: x a Q16.16 value in Q17.47 (v 2^31), and |x| < 2^31. Same
         * reference, 0 LSB. */
        const int32_t v = (int32_t)(test_rng_next(&rng) >> 32) >> (test_rng_next(&rng) % 32u);
        const int64_t xv = q17_47_from_q16_16(v);
        assert_true(q17_47_mul_gain_sat(xv, g) ==
                    ref_clamp(ref_shr((s128)xv * g.mant_q31, (unsigned)sh), INT64_MIN, INT64_MAX));
        assert_true(q17_47_mul_gain_sat(v, g) ==
                    ref_clamp(ref_shr((s128)v * g.mant_q31, (unsigned)sh), INT64_MIN, INT64_MAX));
        /* fixq_mul_s32_gain: the same int32 products inline, same reference, 0 LSB (every
         * exponent of the range, so the shifts 0, 1 .. 62 and beyond 62) */
        assert_true(fixq_mul_s32_gain(v, g) == ref_shr((s128)v * g.mant_q31, (unsigned)sh));
    }
    /* its extremes: the largest product magnitudes at the largest exponent (no shift), ties */
    const fixq_gain_t gmax = {INT32_MIN + 1, FIXQ_GAIN_EXP_MAX};
    assert_true(fixq_mul_s32_gain(INT32_MIN, gmax) == (int64_t)INT32_MIN * (INT32_MIN + 1));
    const fixq_gain_t half = {INT32_C(1) << 30, 0}; /* 0.5: odd x are ties */
    assert_true(fixq_mul_s32_gain(3, half) == 2 && fixq_mul_s32_gain(-3, half) == -2);
    assert_true(fixq_mul_s32_gain(1, half) == 1 && fixq_mul_s32_gain(-1, half) == -1);
    assert_true(fixq_mul_s32_gain(INT32_MIN, half) == -(INT64_C(1) << 30));
}

/* Gains at a shared scale. fixq_scale_pick: the largest s whose gains stay below 2^30 (checked
 * against s + 1, which must fail unless s is the maximum); the stored gain is within 2^-(s+1) of
 * g (round to nearest). q16_16_from_scaled_sat_flag: floor(acc 2^-s + 1/2) clamped, against the
 * 128-bit reference: 0 LSB. fixq_sub_s32_sat against the int64 difference clamped: exact. */
static void test_gain_at_scale(void **state)
{
    (void)state;
    rng.s = 8u;
    for (int n = 0; n < N_RANDOM / 16; n++) {
        double g[3];
        for (int i = 0; i < 3; i++) {
            g[i] = ldexp(test_rng_sym(&rng), (int)(test_rng_next(&rng) % 60u) - 40);
        }
        unsigned s = 0u;
        int32_t m = 0;
        const bool ok = fixq_scale_pick(g, 3u, &s);
        const double gmax = fmax(fabs(g[0]), fmax(fabs(g[1]), fabs(g[2])));
        if (!ok) {
            assert_true(gmax * 2.0 + 0.5 >= 1073741824.0); /* round(g 2) >= 2^30: no s >= 1 */
            continue;
        }
        assert_true(s >= FIXQ_SCALE_MIN && s <= FIXQ_SCALE_MAX);
        for (int i = 0; i < 3; i++) {
            assert_true(fixq_gain_at_scale(g[i], s, &m));
            assert_true(fabs(fixq_gain_at_scale_to_f64(m, s) - g[i]) <= ldexp(1.0, -(int)s - 1));
        }
        if (s < FIXQ_SCALE_MAX) {
            assert_false(fixq_gain_at_scale(g[0], s + 1u, &m) && fixq_gain_at_scale(g[1], s + 1u, &m) &&
                         fixq_gain_at_scale(g[2], s + 1u, &m));
        }
    }
    for (int n = 0; n < N_RANDOM; n++) {
        const int64_t acc = (int64_t)(test_rng_next(&rng) >> 2) - (INT64_C(1) << 61) * 2;
        const unsigned s = (unsigned)(test_rng_next(&rng) % (FIXQ_SCALE_MAX + 1u));
        bool sat = false;
        const s128 ref = ((s128)acc + (((s128)1 << s) >> 1)) >> s; /* floor: arithmetic shift */
        const int64_t want = ref_clamp(ref, INT32_MIN, INT32_MAX);
        assert_int_equal(q16_16_from_scaled_sat_flag(acc, s, &sat), want);
        assert_true(sat == (ref != (s128)want));
        const int32_t a = (int32_t)(test_rng_next(&rng) >> 32), b = (int32_t)(test_rng_next(&rng) >> 32);
        const int64_t d = (int64_t)a - b;
        sat = false;
        assert_int_equal(fixq_sub_s32_sat(a, b, &sat), ref_clamp(d, INT32_MIN, INT32_MAX));
        assert_true(sat == (d > INT32_MAX || d < INT32_MIN));
    }
    /* q16_16_from_scaled_sat_flag at the edges of its range for every s: the values rounding to
     * INT32_MAX / INT32_MIN and their neighbours (saturating or not), 0, +-1 and the largest
     * accumulators (+-(2^62 - 1)); same reference */
    for (unsigned sc = 0u; sc <= FIXQ_SCALE_MAX; sc++) {
        const int64_t top = INT64_C(1) << (31u + sc), h = (INT64_C(1) << sc) >> 1;
        const int64_t base[6] = {top - h, -top - h, 0, top + h, -top + h, (INT64_C(1) << 62) - 1};
        for (int i = 0; i < 6; i++) {
            for (int64_t k = -2; k <= 2; k++) {
                for (int sg = 0; sg < 2; sg++) {
                    const int64_t b = (i == 5) ? base[i] - (k < 0 ? -k : k) : base[i] + k;
                    const int64_t acc = sg ? -b : b;
                    bool sat = false;
                    const s128 ref = ((s128)acc + (((s128)1 << sc) >> 1)) >> sc;
                    const int64_t want = ref_clamp(ref, INT32_MIN, INT32_MAX);
                    assert_int_equal(q16_16_from_scaled_sat_flag(acc, sc, &sat), want);
                    assert_true(sat == (ref != (s128)want));
                }
            }
        }
    }
    unsigned s = 7u;
    int32_t m = 5;
    const double bad[2] = {1.0, (double)NAN};
    assert_false(fixq_scale_pick(bad, 2u, &s));
    assert_true(s == 0u);
    assert_false(fixq_gain_at_scale((double)INFINITY, 3u, &m));
    assert_true(m == 0);
}

/* sin/cos vs libm (double) on the exact input value. Bound: 0.5 LSB (final rounding) + 0.01 LSB
 * (range reduction < 2^-46 rad = 0.007 LSB, polynomial < 1e-13 = 2e-4 LSB, libm < 1e-6 LSB),
 * measured against the reference clamped to [FIXQ31_MIN, FIXQ31_MAX] (1.0 is not representable). */
static double trig_err(q16_16_t x, double *worst)
{
    const double a = (double)x / 65536.0;
    fixq31_t s, c;
    q16_16_sincos_q31(x, &s, &c);
    const double rs = fmin(sin(a) * 2147483648.0, 2147483647.0);
    const double rc = fmin(cos(a) * 2147483648.0, 2147483647.0);
    const double e = fmax(fabs((double)s - rs), fabs((double)c - rc));
    if (e > *worst) {
        *worst = e;
    }
    return e;
}

static void test_trig(void **state)
{
    (void)state;
    const double bound = 0.51;
    double worst = 0.0;
    /* Dense grid: every Q16.16 value in [-16, 16] rad (2^21 + 1 angles). */
    for (int32_t x = -(16 << 16); x <= (16 << 16); x++) {
        assert_true(trig_err(x, &worst) <= bound);
    }
    const double worst_dense = worst;
    /* The whole range, strided, plus random angles and the end points. */
    for (int64_t x = INT32_MIN; x <= INT32_MAX; x += 4099) {
        assert_true(trig_err((q16_16_t)x, &worst) <= bound);
    }
    rng.s = 8u;
    for (int n = 0; n < N_RANDOM; n++) {
        assert_true(trig_err((q16_16_t)(uint32_t)test_rng_next(&rng), &worst) <= bound);
    }
    assert_true(trig_err(INT32_MIN, &worst) <= bound);
    assert_true(trig_err(INT32_MAX, &worst) <= bound);
    /* Exact points. */
    assert_int_equal(q16_16_sin_q31(0), 0);
    assert_int_equal(q16_16_cos_q31(0), FIXQ31_MAX);
    print_message("sin/cos max error: %.4f LSB on [-16,16] rad dense, %.4f LSB overall\n",
                  worst_dense, worst);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_conversion_edges), cmocka_unit_test(test_conversion_round_trips),
        cmocka_unit_test(test_add_sub_neg_abs),  cmocka_unit_test(test_mul),
        cmocka_unit_test(test_div),              cmocka_unit_test(test_shifts),
        cmocka_unit_test(test_mac),              cmocka_unit_test(test_gain),
        cmocka_unit_test(test_gain_at_scale),
        cmocka_unit_test(test_trig),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
