/* Simulated sensors (host_sim/sensors.h): PRNG reproducibility and statistics, Gray-coded
 * absolute encoder decoded with the firmware's gray_to_bin_u32 (firmware/core/gray.h; only this
 * test links both sides), incremental encoder wrap-around, force sensor noise/quantization/
 * saturation. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "firmware/core/gray.h"
#include "host_sim/sensors.h"

#define TWO_PI 6.28318530717958647692

/* ---------------------------------------------------------------- PRNG */
/* Bit-exact against robot-bench xoshiro-ref (independent Python implementation). */
static void test_rng_reference_values(void **state)
{
    (void)state;
    const uint64_t ref0[3] = {0x99ec5f36cb75f2b4ULL, 0xbf6e1f784956452aULL, 0x1a5f849d4933e6e0ULL};
    const uint64_t ref1[3] = {0xbe6a36374160d49bULL, 0x214aaa0637a688c6ULL, 0xf69d16de9954d388ULL};
    sensors_rng_t a;
    sensors_rng_t b;
    sensors_rng_seed(&a, 0);
    sensors_rng_seed(&b, 12345);
    for (int i = 0; i < 3; ++i) {
        assert_true(sensors_rng_u64(&a) == ref0[i]);
        assert_true(sensors_rng_u64(&b) == ref1[i]);
    }
}

static void test_rng_reproducible_per_seed(void **state)
{
    (void)state;
    sensors_rng_t a;
    sensors_rng_t b;
    sensors_rng_t c;
    sensors_rng_seed(&a, 42);
    sensors_rng_seed(&b, 42);
    sensors_rng_seed(&c, 43);
    int differ = 0;
    for (int i = 0; i < 1000; ++i) {
        const double ga = sensors_rng_gauss(&a);
        const double gb = sensors_rng_gauss(&b);
        assert_true(fabs(ga - gb) <= 0.0); /* bit-identical */
        differ += fabs(ga - sensors_rng_gauss(&c)) > 0.0;
    }
    assert_true(differ > 990); /* another seed gives another stream (ties: ~never) */
    /* Re-seeding restarts the stream, spare normal included. */
    sensors_rng_seed(&a, 42);
    sensors_rng_seed(&b, 42);
    (void)sensors_rng_gauss(&b);
    sensors_rng_seed(&b, 42);
    assert_true(fabs(sensors_rng_gauss(&a) - sensors_rng_gauss(&b)) <= 0.0);
}

/* N = 200000 draws. Uniform: mean 1/2, var 1/12, all in [0, 1). Normal: mean 0, var 1,
 * 4th moment 3. Bounds: 5 standard errors (sd of the mean = sigma/sqrt(N), of the sample
 * variance = sqrt((mu4 - sigma^4)/N)): a correct generator fails with probability < 1e-6, and the
 * seed is fixed so the outcome is deterministic anyway. */
static void test_rng_statistics(void **state)
{
    (void)state;
    const int n = 200000;
    sensors_rng_t r;
    sensors_rng_seed(&r, 7);
    double su = 0.0;
    double su2 = 0.0;
    double sg = 0.0;
    double sg2 = 0.0;
    double sg4 = 0.0;
    double gmax = 0.0;
    for (int i = 0; i < n; ++i) {
        const double u = sensors_rng_uniform(&r);
        assert_true(u >= 0.0 && u < 1.0);
        su += u;
        su2 += u * u;
        const double g = sensors_rng_gauss(&r);
        sg += g;
        sg2 += g * g;
        sg4 += g * g * g * g;
        gmax = fmax(gmax, fabs(g));
    }
    const double dn = (double)n;
    const double mu = su / dn;
    const double vu = su2 / dn - mu * mu;
    assert_true(fabs(mu - 0.5) < 5.0 * sqrt(1.0 / 12.0 / dn));
    /* var of u^2-based estimate: mu4 - sigma^4 = 1/80 - 1/144 for U(0,1) */
    assert_true(fabs(vu - 1.0 / 12.0) < 5.0 * sqrt((1.0 / 80.0 - 1.0 / 144.0) / dn));
    const double mg = sg / dn;
    const double vg = sg2 / dn - mg * mg;
    assert_true(fabs(mg) < 5.0 / sqrt(dn));
    assert_true(fabs(vg - 1.0) < 5.0 * sqrt(2.0 / dn));
    /* 4th moment: var of g^4 is 105 - 9 = 96. */
    assert_true(fabs(sg4 / dn - 3.0) < 5.0 * sqrt(96.0 / dn));
    assert_true(gmax < 8.6); /* Box-Muller's hard bound (header) */
    assert_true(gmax > 3.5); /* P(max |g| < 3.5 in 2e5 draws) = (1 - 4.7e-4)^2e5 ~ e^-93 */
}

/* ---------------------------------------------------------------- Gray code */
/* Problem 5.5, Table S5.1: Gray words of binary 0..15. */
static void test_gray_table_s5_1(void **state)
{
    (void)state;
    const uint32_t table[16] = {0x0, 0x1, 0x3, 0x2, 0x6, 0x7, 0x5, 0x4,
                                0xC, 0xD, 0xF, 0xE, 0xA, 0xB, 0x9, 0x8};
    for (uint32_t b = 0; b < 16U; ++b) {
        assert_int_equal(sensors_gray_from_bin_u32(b), table[b]);
    }
}

/* Exhaustive over 16 bits: the firmware decoder inverts our encoder, and consecutive counts
 * differ in exactly one bit (including the wrap 2^16 - 1 -> 0). */
static void test_gray_exhaustive_16(void **state)
{
    (void)state;
    for (uint32_t b = 0; b < 65536U; ++b) {
        const uint32_t g = sensors_gray_from_bin_u32(b);
        assert_int_equal(gray_to_bin_u32(g, 16U), b);
        const uint32_t gn = sensors_gray_from_bin_u32((b + 1U) & 0xffffU);
        const uint32_t d = g ^ gn;
        assert_true(d != 0U && (d & (d - 1U)) == 0U);
    }
    /* 32-bit spot checks at the extremes */
    const uint32_t xs[4] = {0U, 1U, 0x7fffffffU, 0xffffffffU};
    for (int i = 0; i < 4; ++i) {
        assert_int_equal(gray_to_bin_u32(sensors_gray_from_bin_u32(xs[i]), 32U), xs[i]);
    }
}

/* ---------------------------------------------------------------- absolute encoder */
/* True (real-valued) count of the encoder angle, wrapped to [0, 2^bits). */
static double true_count(const sensors_absenc_t *e, double q)
{
    const double a = (double)e->dir * e->gear * q + e->offset_rad;
    double fr = fmod(a / TWO_PI, 1.0);
    if (fr < 0.0) {
        fr += 1.0;
    }
    return fr * ldexp(1.0, (int)e->bits);
}

/* Circular distance between a decoded count and the true one. */
static double count_dist(double decoded, double truth, unsigned bits)
{
    const double full = ldexp(1.0, (int)bits);
    double d = fmod(decoded - truth, full);
    if (d > 0.5 * full) {
        d -= full;
    } else if (d < -0.5 * full) {
        d += full;
    }
    return fabs(d);
}

/* Sweep the joint angle over [-2 turns, 2 turns] (joint) for several widths and mountings; the
 * firmware-decoded Gray word is within one count of the true angle (floor quantization: in
 * [0, 1) count below it, plus rounding of the 53-bit angle for 32-bit words: < 1e-5 count). */
static void test_absenc_sweep_within_one_count(void **state)
{
    (void)state;
    const sensors_absenc_t encs[] = {
        {1U, 0.0, 1, 1.0, 0.0},     {8U, 0.3, 1, 1.0, 0.0},   {12U, -1.0, -1, 1.0, 0.0},
        {17U, 2.5, 1, 100.0, 0.0},  {24U, 0.0, -1, 7.5, 0.0}, {32U, 0.1, 1, 1.0, 0.0},
        {32U, -0.7, -1, 100.0, 0.0},
    };
    for (size_t i = 0; i < sizeof encs / sizeof encs[0]; ++i) {
        const sensors_absenc_t *e = &encs[i];
        assert_int_equal(sensors_absenc_check(e), 0);
        double worst = 0.0;
        for (int k = -20000; k <= 20000; ++k) {
            const double q = 2.0 * TWO_PI * (double)k / 20000.0 + 1e-7 * (double)(k % 7);
            const uint32_t w = sensors_absenc_word(e, q, NULL);
            if (e->bits < 32U) {
                assert_true((w >> e->bits) == 0U); /* upper bits zero, as stated */
            }
            const double dec = (double)gray_to_bin_u32(w, e->bits);
            worst = fmax(worst, count_dist(dec, true_count(e, q), e->bits));
        }
        assert_true(worst <= 1.0);
    }
}

/* Noise in counts: mean of the decoded count over N = 20000 readings at a fixed angle is the true
 * count minus 1/2 (floor) within 5 sd (sd = sqrt(sigma^2 + 1/12)/sqrt(N)); spread ~ sigma. */
static void test_absenc_noise(void **state)
{
    (void)state;
    const sensors_absenc_t e = {16U, 0.0, 1, 1.0, 3.0};
    sensors_rng_t r;
    sensors_rng_seed(&r, 99);
    const double q = 1.234;
    const double truth = true_count(&e, q);
    const int n = 20000;
    double s = 0.0;
    double s2 = 0.0;
    for (int i = 0; i < n; ++i) {
        const double d = (double)gray_to_bin_u32(sensors_absenc_word(&e, q, &r), 16U) - truth;
        s += d;
        s2 += d * d;
    }
    const double m = s / n;
    const double sd = sqrt(s2 / n - m * m);
    const double se = sqrt(9.0 + 1.0 / 12.0) / sqrt((double)n);
    assert_true(fabs(m + 0.5) < 5.0 * se);
    assert_true(fabs(sd - sqrt(9.0 + 1.0 / 12.0)) < 0.1); /* 5 sd of the sample sd ~ 0.08 */
}

static void test_absenc_check(void **state)
{
    (void)state;
    sensors_absenc_t e = {0U, 0.0, 1, 1.0, 0.0};
    assert_int_equal(sensors_absenc_check(&e), -1);
    e.bits = 33U;
    assert_int_equal(sensors_absenc_check(&e), -1);
    e.bits = 10U;
    e.dir = 0;
    assert_int_equal(sensors_absenc_check(&e), -1);
    assert_int_equal(sensors_absenc_check(NULL), -1);
}

/* ---------------------------------------------------------------- incremental encoder */
/* Counts follow floor(dir gear q cpr / 2 pi) + offset modulo 2^32; the receiver's unsigned
 * difference gives the motion across the wrap. */
static void test_incenc_wrap(void **state)
{
    (void)state;
    const sensors_incenc_t e = {4096.0, -1, 100.0, 0xfffff000U};
    assert_int_equal(sensors_incenc_check(&e), 0);
    assert_true(sensors_incenc_counts(&e, 0.0) == 0xfffff000U);
    /* q = -TWO_PI/100 * 2: the motor turns +2 revs (dir -1): +8192 counts, wrapping past 2^32. */
    const uint32_t c1 = sensors_incenc_counts(&e, -2.0 * TWO_PI / 100.0 * (1.0 + 1e-12));
    assert_true(c1 == (uint32_t)(0xfffff000U + 8192U));
    assert_true((int32_t)(c1 - 0xfffff000U) == 8192);
    /* Fine sweep: each reading within one count of the real-valued count. */
    for (int k = -5000; k <= 5000; ++k) {
        const double q = (double)k * 1.3e-4;
        const double real = -100.0 * q * 4096.0 / TWO_PI;
        const int32_t rel = (int32_t)(sensors_incenc_counts(&e, q) - 0xfffff000U);
        assert_true(fabs((double)rel - real) <= 1.0);
    }
}

/* ---------------------------------------------------------------- force sensor */
static void test_force_quantization_and_saturation(void **state)
{
    (void)state;
    const sensors_force_t s = {0.0, 0.0, 0.25, 100.0}; /* LSB exactly representable */
    assert_int_equal(sensors_force_check(&s), 0);
    /* Ties away from zero: +/- half an LSB go to +/- 1 count. */
    assert_int_equal(sensors_force_counts(&s, 0.125, NULL), 1);
    assert_int_equal(sensors_force_counts(&s, -0.125, NULL), -1);
    assert_int_equal(sensors_force_counts(&s, 0.124, NULL), 0);
    /* Sweep: quantization error at most half an LSB. */
    for (int k = -3000; k <= 3000; ++k) {
        const double f = (double)k * 0.0317;
        const int32_t c = sensors_force_counts(&s, f, NULL);
        assert_true(fabs(sensors_force_from_counts_n(&s, c) - f) <= 0.125);
    }
    /* Saturation at +/- range: 400 counts. */
    assert_int_equal(sensors_force_counts(&s, 1000.0, NULL), 400);
    assert_int_equal(sensors_force_counts(&s, -1e30, NULL), -400);
    assert_int_equal(sensors_force_counts(&s, 100.1, NULL), 400);
    const sensors_force_t bad = {0.0, 0.0, 0.0, 100.0};
    assert_int_equal(sensors_force_check(&bad), -1);
}

/* Bias and Gaussian noise: N = 50000 readings of f = 12.3 N, bias 0.7 N, sigma 0.5 N,
 * LSB 0.01 N. Mean of the reconstructed force - f is the bias within 5 standard errors
 * (sd sqrt(sigma^2 + LSB^2/12)/sqrt(N) = 2.2e-3 N; rounding to nearest adds no mean bias once
 * sigma >> LSB); sample sd within 5 sd of its estimate (sigma/sqrt(2N) = 1.6e-3 N); every
 * reading is a multiple of the LSB. */
static void test_force_noise_statistics(void **state)
{
    (void)state;
    const sensors_force_t s = {0.7, 0.5, 0.01, 500.0};
    sensors_rng_t r;
    sensors_rng_seed(&r, 2024);
    const int n = 50000;
    const double f = 12.3;
    double sm = 0.0;
    double s2 = 0.0;
    for (int i = 0; i < n; ++i) {
        const double d = sensors_force_from_counts_n(&s, sensors_force_counts(&s, f, &r)) - f;
        sm += d;
        s2 += d * d;
    }
    const double m = sm / n;
    const double sd = sqrt(s2 / n - m * m);
    const double sig = sqrt(0.25 + 1e-4 / 12.0);
    assert_true(fabs(m - 0.7) < 5.0 * sig / sqrt((double)n));
    assert_true(fabs(sd - sig) < 5.0 * sig / sqrt(2.0 * n));
    /* Same seed, same readings. */
    sensors_rng_t a;
    sensors_rng_t b;
    sensors_rng_seed(&a, 5);
    sensors_rng_seed(&b, 5);
    for (int i = 0; i < 100; ++i) {
        assert_int_equal(sensors_force_counts(&s, f, &a), sensors_force_counts(&s, f, &b));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rng_reference_values),
        cmocka_unit_test(test_rng_reproducible_per_seed),
        cmocka_unit_test(test_rng_statistics),
        cmocka_unit_test(test_gray_table_s5_1),
        cmocka_unit_test(test_gray_exhaustive_16),
        cmocka_unit_test(test_absenc_sweep_within_one_count),
        cmocka_unit_test(test_absenc_noise),
        cmocka_unit_test(test_absenc_check),
        cmocka_unit_test(test_incenc_wrap),
        cmocka_unit_test(test_force_quantization_and_saturation),
        cmocka_unit_test(test_force_noise_statistics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
