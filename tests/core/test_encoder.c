/* Absolute Gray encoder block (firmware/core/encoder.h): multi-turn unwrapping, offset, direction,
 * gear, plausibility fault, Q16.16 twin. The truth is a double-precision joint angle; the encoder
 * word is made from it independently (round to the nearest count, add offset, Gray-encode). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "firmware/core/encoder.h"
#include "firmware/core/fixq.h"
#include "firmware/core/gray.h"

#define TWO_PI 6.283185307179586

/* Encoder word for joint angle theta: encoder turns = direction * theta * gear / 2pi; the count is
 * rounded to the nearest integer (so the quantization error is <= 0.5 count). */
static uint32_t word_for(const enc_abs_cfg_t *c, double theta_rad, int64_t *total_out)
{
    const double cpr = ldexp(1.0, (int)c->width_bits);
    const int64_t total = (int64_t)llround((double)c->direction * theta_rad * (double)c->gear_ratio / TWO_PI * cpr);
    if (total_out != NULL) {
        *total_out = total;
    }
    const uint32_t mask = gray_mask_u32(c->width_bits);
    const uint32_t counts = ((uint32_t)(uint64_t)total + c->offset_counts) & mask;
    return gray_from_bin_u32(counts, c->width_bits) | ~mask; /* unused high bits set: ignored */
}

static double count_rad(const enc_abs_cfg_t *c)
{
    return TWO_PI / (ldexp(1.0, (int)c->width_bits) * (double)c->gear_ratio);
}

/* Sweep theta(t) = A sin(2 pi t / P) + B t over 40000 periods (several encoder turns both ways).
 * The peak speed is chosen so the count change per period stays <= max_step_counts. Checks:
 *  float:  |angle - theta| <= 0.5 count + 4 ulp(|theta|max)   (quantization + float rounding of the
 *          result: turns + c 2^-w and one multiply, each <= 1 ulp, with margin)
 *  Q16.16: |angle - theta| <= 0.5 count + 0.5 LSB + 2^-30 |theta| (quantization, final rounding,
 *          31-bit scale mantissa)
 *  twins:  |q16 - f32| <= 0.5 LSB + 2^-30 |theta| + 4 ulp(|theta|max) (the two result errors). */
static void sweep(const enc_abs_cfg_t *c, double amp_rad, double drift_rad_s)
{
    enc_abs_f32_t ef;
    enc_abs_q16_16_t eq;
    assert_int_equal(enc_abs_f32_init(&ef, c), enc_status_ok);
    assert_int_equal(enc_abs_q16_16_init(&eq, c), enc_status_ok);
    const double T = 1e-3;
    const double P = 10.0;
    const double tmax = 40.0;
    const double theta_max = amp_rad + fabs(drift_rad_s) * tmax;
    const double ulp = ldexp(1.0, ilogb(theta_max) - 23);
    const double lsb = ldexp(1.0, -16);
    const double q = count_rad(c);
    /* Peak speed in counts per period must be legal. */
    const double peak = (amp_rad * TWO_PI / P + fabs(drift_rad_s)) * T / q;
    assert_true(peak < (double)c->max_step_counts);
    double worst_f = 0.0;
    double worst_q = 0.0;
    for (int k = 0; k <= 40000; k++) {
        const double t = k * T;
        const double th = amp_rad * sin(TWO_PI * t / P) + drift_rad_s * t;
        const uint32_t w = word_for(c, th, NULL);
        const double af = (double)enc_abs_f32_step(&ef, w);
        const double aq = (double)q16_16_to_f32(enc_abs_q16_16_step(&eq, w));
        const double ef_ = fabs(af - th);
        const double eq_ = fabs(aq - th);
        worst_f = fmax(worst_f, ef_);
        worst_q = fmax(worst_q, eq_);
        if (!(ef_ <= 0.5 * q + 4.0 * ulp)) {
            fail_msg("float: k=%d theta=%.9g angle=%.9g", k, th, af);
        }
        if (!(eq_ <= 0.5 * q + 0.5 * lsb + ldexp(fabs(th), -30) + 1e-12)) {
            fail_msg("q16: k=%d theta=%.9g angle=%.9g", k, th, aq);
        }
        if (!(fabs(aq - af) <= 0.5 * lsb + ldexp(fabs(th), -30) + 4.0 * ulp + 1e-12)) {
            fail_msg("twins: k=%d %.9g vs %.9g", k, aq, af);
        }
    }
    assert_false(ef.core.fault);
    assert_int_equal(ef.core.err.jump, 0u);
    assert_int_equal(eq.core.err.jump, 0u);
    print_message("w=%u gear=%g dir=%d: worst |err| float %.3g rad, q16 %.3g rad (count %.3g)\n",
                  c->width_bits, (double)c->gear_ratio, c->direction, worst_f, worst_q, q);
}

static void test_sweeps(void **state)
{
    (void)state;
    /* Joint-side 12-bit encoder: +-2.5 joint turns. */
    const enc_abs_cfg_t a = {12u, 0u, 1, 1.0f, 40u};
    sweep(&a, 2.5 * TWO_PI, 0.0);
    /* Motor-side 16-bit encoder behind k_r = 100 (Sect. 8.7 data), reversed, offset: the encoder
     * makes ~+-48 turns for +-3 rad at the joint. Peak 3 * 2pi/10 rad/s -> 5.7 counts/ms ok. */
    const enc_abs_cfg_t b = {16u, 12345u, -1, 100.0f, 2000u};
    sweep(&b, 3.0, 0.0);
    /* 20-bit, non-integer gear, drifting (net rotation) plus oscillation. */
    const enc_abs_cfg_t d = {20u, 999999u, 1, 3.5f, 20000u};
    sweep(&d, 1.0, -0.2);
    /* 32-bit encoder: one count (1.5e-9 rad) is below both float and Q16.16 resolution, so the
     * bounds are the output resolution; exercises width 32 masking and 64-bit totals. */
    const enc_abs_cfg_t e = {32u, 0xDEADBEEFu, -1, 1.0f, 0x7FFFFFFFu};
    sweep(&e, 4.0 * TWO_PI, 0.0);
    /* Motor-side 14-bit encoder behind a gear of 10, reversed, offset, drifting: one count is 2.5
     * Q16.16 LSB, the shared-scale form (encoder.h; a, 100 LSB per count, is one too; b, d and e
     * are below 0.5 LSB per count, the fixq_gain_t form). */
    const enc_abs_cfg_t f = {14u, 777u, -1, 10.0f, 1000u};
    sweep(&f, 30.0, 0.5);
}

/* Explicit wrap-around at the count boundary, both ways, and start-up in a negative turn. */
static void test_wrap_and_start_turn(void **state)
{
    (void)state;
    const enc_abs_cfg_t c = {8u, 0u, 1, 1.0f, 10u};
    enc_abs_f32_t e;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_ok);
    const uint32_t seq[] = {250u, 254u, 255u, 0u, 3u, 255u, 250u, 4u}; /* last: +10 = max */
    const int32_t turns[] = {0, 0, 0, 1, 1, 0, 0, 1};
    for (unsigned i = 0u; i < sizeof seq / sizeof seq[0]; i++) {
        (void)enc_abs_f32_step(&e, gray_from_bin_u32(seq[i], 8u));
        assert_int_equal(e.core.turns, turns[i]);
        assert_int_equal(e.core.last_counts, seq[i]);
    }
    assert_false(e.core.fault);
    /* Joint at -5 counts at power-up: without help the block reads turn 0 (+251 counts); with
     * _reset(-1) it reads -5 counts exactly (bound: 1 float ulp of the result). */
    enc_abs_f32_reset(&e, -1);
    const double a = (double)enc_abs_f32_step(&e, gray_from_bin_u32(251u, 8u));
    assert_true(fabs(a - (-5.0 * TWO_PI / 256.0)) <= 1e-7);
}

/* Plausibility: a move of exactly max_step per period is legal (both directions); max_step + 1 is
 * an ENCODER FAULT: counted, latched, output held, reference kept; a later plausible sample is
 * accepted again with the latch still set; only _reset clears it. Exact integer checks. */
static void test_fault(void **state)
{
    (void)state;
    const uint32_t M = 100u;
    const enc_abs_cfg_t c = {14u, 77u, 1, 1.0f, M};
    enc_abs_q16_16_t e;
    assert_int_equal(enc_abs_q16_16_init(&e, &c), enc_status_ok);
    uint32_t n = 16300u; /* near the top: the legal moves below wrap 2^14 -> 0 */
    (void)enc_abs_q16_16_step(&e, gray_from_bin_u32(n + 77u, 14u));
    for (int i = 0; i < 50; i++) { /* legal fast move at the limit, forwards over the wrap */
        n += M;
        (void)enc_abs_q16_16_step(&e, gray_from_bin_u32((n + 77u) & 0x3FFFu, 14u));
    }
    for (int i = 0; i < 20; i++) { /* and backwards */
        n -= M;
        (void)enc_abs_q16_16_step(&e, gray_from_bin_u32((n + 77u) & 0x3FFFu, 14u));
    }
    assert_false(e.core.fault);
    assert_int_equal(e.core.err.jump, 0u);
    const q16_16_t good = e.angle_rad_q16_16;
    /* Expected angle for n - 16300 + 16300 counts: independent formula, 1 LSB (rounding + scale). */
    assert_true(fabs((double)q16_16_to_f32(good) - (double)n * TWO_PI / 16384.0) <= 2.0 * ldexp(1.0, -16));
    /* Impossible jump forwards: M + 1. */
    assert_int_equal(enc_abs_q16_16_step(&e, gray_from_bin_u32((n + M + 1u + 77u) & 0x3FFFu, 14u)), good);
    assert_true(e.core.fault);
    assert_int_equal(e.core.err.jump, 1u);
    /* Impossible jump backwards (from the last GOOD sample): M + 1. */
    assert_int_equal(enc_abs_q16_16_step(&e, gray_from_bin_u32((n - M - 1u + 77u) & 0x3FFFu, 14u)), good);
    assert_int_equal(e.core.err.jump, 2u);
    /* Garbage word: half a turn away. */
    assert_int_equal(enc_abs_q16_16_step(&e, gray_from_bin_u32((n + 8192u + 77u) & 0x3FFFu, 14u)), good);
    assert_int_equal(e.core.err.jump, 3u);
    /* Plausible again relative to the last good sample: accepted, latch stays. */
    assert_true(enc_abs_q16_16_step(&e, gray_from_bin_u32((n + 1u + 77u) & 0x3FFFu, 14u)) != good);
    assert_true(e.core.fault);
    /* Reset clears the latch (not the counter); the next sample re-acquires unconditionally. */
    enc_abs_q16_16_reset(&e, 0);
    assert_false(e.core.fault);
    (void)enc_abs_q16_16_step(&e, gray_from_bin_u32(5000u + 77u, 14u));
    assert_false(e.core.fault);
    assert_int_equal(e.core.err.jump, 3u);
}

static void test_bad_cfg(void **state)
{
    (void)state;
    enc_abs_f32_t e;
    enc_abs_q16_16_t q;
    const enc_abs_cfg_t ok = {10u, 0u, 1, 1.0f, 10u};
    assert_int_equal(enc_abs_f32_init(&e, &ok), enc_status_ok);
    enc_abs_cfg_t c = ok;
    c.width_bits = 1u;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_bad_cfg);
    c = ok;
    c.width_bits = 33u;
    assert_int_equal(enc_abs_q16_16_init(&q, &c), enc_status_bad_cfg);
    c = ok;
    c.direction = 0;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_bad_cfg);
    c = ok;
    c.gear_ratio = NAN;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_bad_cfg);
    c = ok;
    c.gear_ratio = 0.0f;
    assert_int_equal(enc_abs_q16_16_init(&q, &c), enc_status_bad_cfg);
    c = ok;
    c.max_step_counts = 512u; /* = half a turn: ambiguous */
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_bad_cfg);
    c.max_step_counts = 511u;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_ok);
    c = ok;
    c.max_step_counts = 0u;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_bad_cfg);
    c = ok;
    c.offset_counts = 1024u;
    assert_int_equal(enc_abs_f32_init(&e, &c), enc_status_bad_cfg);
    assert_int_equal(enc_abs_f32_init(&e, NULL), enc_status_bad_cfg);
    assert_int_equal(enc_abs_q16_16_init(NULL, &ok), enc_status_bad_cfg);
}

/* Q16.16 saturation: a 4-bit encoder, gear 1e-3 (one encoder turn = 6283 rad), 6 turns > 32768 rad:
 * clamps to Q16_16_MAX and counts each saturated sample. Every unsaturated angle is also exactly
 * encoder.h's floor((total k_s + 2^(s-1)) 2^-s) (in long double: the product is below 2^62, exact
 * in its 64-bit mantissa), on both sides of the one-multiply turn range (turns 0 .. fast_turns_hi,
 * then the general path: the range ends inside the sweep). */
static void test_q16_saturation(void **state)
{
    (void)state;
    const enc_abs_cfg_t c = {4u, 0u, 1, 1.0e-3f, 7u};
    enc_abs_q16_16_t e;
    assert_int_equal(enc_abs_q16_16_init(&e, &c), enc_status_ok);
    /* Every total on the way, against round(total k) in double (k = 2 pi 2^16 / (16 1e-3) LSB per
     * count, the gear as the float the config holds): within 0.5 LSB + 2^-30 relative, or
     * saturated exactly when that value is outside the Q16.16 range (the shared-scale form's
     * total_lim test, and the last totals before it). */
    const double k = TWO_PI * 65536.0 / (16.0 * (double)1.0e-3f);
    uint32_t n = 0u, sat_seen = 0u;
    for (int i = 0; i < 16 * 6; i++) {
        n++;
        const q16_16_t a = enc_abs_q16_16_step(&e, gray_from_bin_u32(n & 15u, 4u));
        const double ref = (double)n * k;
        if (ref >= 2147483648.0) {
            assert_int_equal(a, Q16_16_MAX);
            sat_seen++;
        } else {
            assert_true(fabs((double)a - ref) <= 0.5 + ref / 1073741824.0);
            const long double exact = floorl(ldexpl((long double)n * (long double)e.count_s +
                                                        ldexpl(1.0L, (int)e.s - 1),
                                                    -(int)e.s));
            assert_true(fabsl((long double)a - exact) < 0.5L); /* both integers: equal */
        }
    }
    assert_true(e.fast_turns_lo <= 0 && e.fast_turns_hi >= 1 && e.fast_turns_hi < 5);
    assert_true(sat_seen > 0u && sat_seen < 96u);
    assert_int_equal(e.core.err.out_sat, sat_seen);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sweeps),
        cmocka_unit_test(test_wrap_and_start_turn),
        cmocka_unit_test(test_fault),
        cmocka_unit_test(test_bad_cfg),
        cmocka_unit_test(test_q16_saturation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
