/* Velocity estimator (firmware/core/velest.h). References: the continuous settling law of the
 * critically damped loop and the closed-form discrete response (eigenvalues of the 2x2 loop
 * matrix), computed here in double independently of the block's update code. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "firmware/core/fixq.h"
#include "firmware/core/velest.h"

static const velest_cfg_t CFG = {100.0f, 1.0e-3f}; /* bw = 100 rad/s at 1 kHz: x = 0.1 */

/* Ramp y = V t from rest (p = v = 0): v_est = ki / (s + bw)^2 * V / s, so the velocity error is
 * V (1 + bw t) e^(-bw t) in continuous time, |err| <= 1e-3 V once bw t >= 9.23. The discrete loop
 * splits the double pole: its dominant pole z1 (x = 0.1: z1 = 0.927, i.e. sigma = -ln(z1)/T =
 * 75.8 rad/s, slower than bw) sets the settling, so the stated settling time is t_s = 9.3 / sigma
 * (123 ms); from there on |err| <= 1e-3 V. The bound is not vacuous: at t = 2 / bw the error is
 * still >= 0.3 V (continuous value 3 e^-2 = 0.406 V). Float rounding of p (ulp(4 rad) = 4.8e-7)
 * enters v amplified by ~bw: ~5e-5 rad/s << 2e-3 rad/s. */
static void test_ramp_settles(void **state)
{
    (void)state;
    velest_f32_t f;
    velest_q16_16_t q;
    assert_int_equal(velest_f32_init(&f, &CFG), velest_status_ok);
    assert_int_equal(velest_q16_16_init(&q, &CFG), velest_status_ok);
    const double V = 2.0;
    const double x = (double)CFG.bandwidth_rad_s * (double)CFG.period_s;
    const double tr = 2.0 - 2.0 * x - x * x;
    const double z1 = 0.5 * (tr + sqrt(tr * tr - 4.0 * (1.0 - 2.0 * x)));
    const double sigma = -log(z1) / (double)CFG.period_s;
    const int k_settle = (int)ceil(9.3 / sigma / (double)CFG.period_s);
    assert_true(k_settle > 93 && k_settle < 130); /* 9.3/bw <= t_s: the discrete loop is slower */
    for (int k = 1; k <= 2000; k++) {
        const double t = k * 1e-3;
        const float y = (float)(V * t);
        const double vf = (double)velest_f32_step(&f, y);
        const double vq = (double)q16_16_to_f32(velest_q16_16_step(&q, q16_16_from_f32(y)));
        if (k == 20) {
            assert_true(fabs(vf - V) >= 0.3 * V);
        }
        if (k >= k_settle) {
            if (!(fabs(vf - V) <= 1e-3 * V) || !(fabs(vq - V) <= 1e-3 * V)) {
                fail_msg("k=%d vf=%.7g vq=%.7g", k, vf, vq);
            }
            /* Type 2: the position estimate also converges to the ramp (1e-4 rad: the float ulp
             * of p and the Q16.16 input rounding of 7.6e-6 rad are far below). */
            assert_true(fabs((double)f.pos_rad - V * t) <= 1e-4);
        }
    }
    assert_int_equal(q.err.sat, 0u);
}

/* Unit position step from rest vs the analytic discrete response. Loop matrix (a = 2x, b = x^2/T):
 * A = [[1-a, (1-a) T], [-b, 1 - b T]], characteristic z^2 - (2 - 2x - x^2) z + (1 - 2x). With the
 * real roots z1, z2: p_k - Y = al z1^k + be z2^k (al + be = -Y, al z1 + be z2 = -(1-a) Y) and
 * v_k = g (z1^k - z2^k), g = b Y / (z1 - z2) (v_0 = 0, v_1 = b Y).
 * Bounds: float twin 2e-6 rad in p (Y = 1: the float ulp of p is 1.2e-7 and the loop forgets old
 * rounding within ~1/x = 10 steps, plus 1e-7 relative gain rounding: ~20 ulp) and 5e-4 rad/s in v
 * (the same position errors times the gain ki T = 10 per rad and per step, accumulated over
 * ~20 steps: 2e-6 * 10 * 20 = 4e-4); Q16.16 twin 1 LSB (1.5e-5) absolute plus 1e-4 relative in v
 * (output rounding 0.5 LSB, 31-bit gain mantissas). Measured: see print_message output. */
static void test_step_vs_analytic(void **state)
{
    (void)state;
    velest_f32_t f;
    velest_q16_16_t q;
    assert_int_equal(velest_f32_init(&f, &CFG), velest_status_ok);
    assert_int_equal(velest_q16_16_init(&q, &CFG), velest_status_ok);
    const double T = (double)CFG.period_s;
    const double x = (double)CFG.bandwidth_rad_s * T;
    const double a = 2.0 * x;
    const double b = x * x / T;
    const double tr = 2.0 - 2.0 * x - x * x;
    const double det = 1.0 - 2.0 * x;
    const double disc = sqrt(tr * tr - 4.0 * det);
    const double z1 = 0.5 * (tr + disc);
    const double z2 = 0.5 * (tr - disc);
    const double Y = 1.0;
    const double e0 = -Y;
    const double e1 = -(1.0 - a) * Y;
    const double be = (e1 - z1 * e0) / (z2 - z1);
    const double al = e0 - be;
    const double g = b * Y / (z1 - z2);
    double worst_pf = 0.0, worst_vf = 0.0, worst_pq = 0.0, worst_vq = 0.0;
    for (int k = 1; k <= 300; k++) {
        const double vf = (double)velest_f32_step(&f, (float)Y);
        const double vq = (double)q16_16_to_f32(velest_q16_16_step(&q, q16_16_from_f32((float)Y)));
        const double p_ref = Y + al * pow(z1, k) + be * pow(z2, k);
        const double v_ref = g * (pow(z1, k) - pow(z2, k));
        worst_pf = fmax(worst_pf, fabs((double)f.pos_rad - p_ref));
        worst_vf = fmax(worst_vf, fabs(vf - v_ref));
        worst_pq = fmax(worst_pq, fabs((double)q16_16_to_f32(q.pos_rad_q16_16) - p_ref));
        worst_vq = fmax(worst_vq, fabs(vq - v_ref) - 1e-4 * fabs(v_ref));
    }
    print_message("step: float |dp| %.3g |dv| %.3g; q16 |dp| %.3g |dv|-1e-4|v| %.3g\n", worst_pf,
                  worst_vf, worst_pq, worst_vq);
    assert_true(worst_pf <= 2e-6);
    assert_true(worst_vf <= 5e-4);
    assert_true(worst_pq <= ldexp(1.0, -16));
    assert_true(worst_vq <= ldexp(1.0, -16));
}

/* Float vs Q16.16 on a quantized sine with a fast ripple (the same Q16.16 input to both): the twins
 * run the same linear loop, so they differ only by rounding; bound 2e-4 rad/s: the float position
 * rounding (ulp(1.5 rad) = 1.2e-7) amplified as in the step test (x10 per step over ~20 steps:
 * 2.4e-5 per ulp, a few ulps) plus 1 LSB of the Q16.16 output. */
static void test_twins_agree(void **state)
{
    (void)state;
    velest_f32_t f;
    velest_q16_16_t q;
    assert_int_equal(velest_f32_init(&f, &CFG), velest_status_ok);
    assert_int_equal(velest_q16_16_init(&q, &CFG), velest_status_ok);
    velest_f32_reset(&f, 0.0f, 0.0f);
    velest_q16_16_reset(&q, 0, 0);
    double worst = 0.0;
    for (int k = 0; k < 5000; k++) {
        const double t = k * 1e-3;
        const q16_16_t y = q16_16_from_f32((float)(1.5 * sin(3.0 * t) + 0.01 * sin(200.0 * t)));
        const double vf = (double)velest_f32_step(&f, q16_16_to_f32(y));
        const double vq = (double)q16_16_to_f32(velest_q16_16_step(&q, y));
        worst = fmax(worst, fabs(vf - vq));
    }
    print_message("twins: worst |v_f32 - v_q16| = %.3g rad/s\n", worst);
    assert_true(worst <= 2e-4);
}

static void test_bad_cfg(void **state)
{
    (void)state;
    velest_f32_t f;
    velest_q16_16_t q;
    velest_cfg_t c = {600.0f, 1.0e-3f}; /* x = 0.6 > 0.5 */
    assert_int_equal(velest_f32_init(&f, &c), velest_status_bad_cfg);
    assert_int_equal(velest_q16_16_init(&q, &c), velest_status_bad_cfg);
    c.bandwidth_rad_s = 0.0f;
    assert_int_equal(velest_f32_init(&f, &c), velest_status_bad_cfg);
    c.bandwidth_rad_s = 100.0f;
    c.period_s = NAN;
    assert_int_equal(velest_f32_init(&f, &c), velest_status_bad_cfg);
    assert_int_equal(velest_f32_init(NULL, &CFG), velest_status_bad_cfg);
    assert_int_equal(velest_q16_16_init(&q, NULL), velest_status_bad_cfg);
}

/* ================================================================= velest_diff
 * Reference: the closed form of the discrete filter, computed here in double from the config
 * (not from the block's constants): from v = 0 a constant count increment d per period gives
 * r = d rad_per_count / T and v_k = r (1 - (1 - beta)^(k+1)), beta = 1 - exp(-bw T).
 * Bounds: float, relative 1e-6 of |r| (the float beta differs from the double one by <= 2^-24
 * relative, which moves v_k by at most k (1-beta)^(k-1) |dbeta| |r| <= |r| 2^-24 / (e beta)
 * = 2.4e-7 |r| for beta = 0.33, plus ~1 ulp per step, decaying with (1 - beta)); fixed, the same
 * plus 1 LSB of Q16.16 (output rounding 0.5 LSB, Q17.47 state rounding far below). The counter
 * starts 200 counts below 2^32 so it wraps during the run. Not vacuous: after 3 periods the
 * filtered value is still >= 5 % below r (1 - 0.67^4 = 0.80). */
static void test_diff_step_analytic(void **state)
{
    (void)state;
    const double rad_per_count = 6.283185307179586 / 1048576.0; /* 2^20 counts per turn */
    const velest_diff_cfg_t cfg = {1e-3f, (float)rad_per_count, 400.0f};
    velest_diff_f32_t f;
    velest_diff_q16_16_t q;
    assert_int_equal(velest_diff_f32_init(&f, &cfg), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&q, &cfg), velest_status_ok);
    const int32_t steps[2] = {37, -5000};
    for (int i = 0; i < 2; i++) {
        const uint32_t c0 = UINT32_MAX - 200u;
        velest_diff_f32_reset(&f, c0, 0.0f);
        velest_diff_q16_16_reset(&q, c0, 0);
        const double r = (double)steps[i] * rad_per_count / 1e-3;
        const double beta = 1.0 - exp(-400.0 * 1e-3);
        uint32_t c = c0;
        for (int k = 0; k < 200; k++) {
            c += (uint32_t)steps[i]; /* modular: wraps through 0 (d = 37) and back (d = -5000) */
            const double vf = (double)velest_diff_f32_step(&f, c);
            const double vq = (double)q16_16_to_f32(velest_diff_q16_16_step(&q, c));
            const double ref = r * (1.0 - pow(1.0 - beta, k + 1));
            if (!(fabs(vf - ref) <= 1e-6 * fabs(r)) ||
                !(fabs(vq - ref) <= 1e-6 * fabs(r) + 1.0 / 65536.0)) {
                fail_msg("d=%d k=%d vf=%.9g vq=%.9g ref=%.9g", steps[i], k, vf, vq, ref);
            }
            if (k == 2) {
                assert_true(fabs(ref) <= 0.95 * fabs(r));
            }
        }
    }
    assert_int_equal(q.err.sat, 0u);
}

/* velest_diff against the CONTINUOUS low-pass bw / (s + bw) of the true velocity, with the
 * counts of an encoder (2^24 counts per turn, floor) read at t_k = k T:
 * - velocity step V = 10 rad/s at t_s = t_(k0-1): for k >= k0 the estimate must equal the
 *   continuous response V (1 - e^(-bw (t_k - t_s))) (the backward difference r_k is the mean
 *   velocity over (t_(k-1), t_k], so the filter sees the step one period before it reads it),
 *   and 0 before; unit low-frequency gain: it settles at V. Bound: one count of quantization at
 *   each end of a difference, 2 rad_per_count / T = 7.5e-4 rad/s, plus 1e-6 V for the float
 *   constants;
 * - velocity ramp v = A (t - t_s), A = 100 rad/s^2: once settled the estimate lags the true
 *   velocity by A/bw (the continuous block's lag) plus at most A T/2 (the backward difference's
 *   half period), with the same quantization bound. */
static void test_diff_vs_continuous(void **state)
{
    (void)state;
    const double rpc = 6.283185307179586 / 16777216.0, ts = 1e-3, bw = 400.0;
    const velest_diff_cfg_t cfg = {(float)ts, (float)rpc, (float)bw};
    velest_diff_f32_t f;
    velest_diff_q16_16_t q;
    assert_int_equal(velest_diff_f32_init(&f, &cfg), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&q, &cfg), velest_status_ok);
    const double quant = 2.0 * rpc / ts, lsb16 = 1.0 / 65536.0;
    const int k0 = 10;
    const double t_s = (k0 - 1) * ts, V = 10.0, A = 100.0;
    velest_diff_f32_reset(&f, 0u, 0.0f);
    velest_diff_q16_16_reset(&q, 0u, 0);
    for (int k = 1; k < 100; k++) {
        const double t = k * ts, p = (t > t_s) ? V * (t - t_s) : 0.0;
        const uint32_t c = (uint32_t)floor(p / rpc);
        const double vf = (double)velest_diff_f32_step(&f, c);
        const double vq = (double)q16_16_to_f32(velest_diff_q16_16_step(&q, c));
        const double cont = (t > t_s) ? V * (1.0 - exp(-bw * (t - t_s))) : 0.0;
        assert_true(fabs(vf - cont) <= quant + 1e-6 * V);
        assert_true(fabs(vq - cont) <= quant + 1e-6 * V + lsb16);
    }
    velest_diff_f32_reset(&f, 0u, 0.0f);
    velest_diff_q16_16_reset(&q, 0u, 0);
    for (int k = 1; k < 200; k++) {
        const double t = k * ts, p = (t > t_s) ? 0.5 * A * (t - t_s) * (t - t_s) : 0.0;
        const uint32_t c = (uint32_t)floor(p / rpc);
        const double vf = (double)velest_diff_f32_step(&f, c);
        const double vq = (double)q16_16_to_f32(velest_diff_q16_16_step(&q, c));
        if (k >= 100) { /* 90 periods after the start: e^(-36) of the transient left */
            const double v_true = A * (t - t_s);
            const double lo = A / bw - quant - 1e-6 * v_true, hi = A * (1.0 / bw + ts / 2.0) + quant;
            assert_true(v_true - vf >= lo && v_true - vf <= hi + 1e-6 * v_true);
            assert_true(v_true - vq >= lo - lsb16 && v_true - vq <= hi + lsb16 + 1e-6 * v_true);
        }
    }
    assert_int_equal(q.err.sat, 0u);
}

/* No filter (bw = 0): v = d rad_per_count / T for every increment, including the modular
 * extremes d = 2^31 - 1 and d = -2^31 (counter word 0x80000000 after 0). Float: three roundings
 * (d to float, the quotient rad_per_count / T, the product), bound 3 * 2^-24 relative. Fixed: d
 * exact, gain from the float quotient (its 2^-24) at the shared scale (normalised: relative
 * 2^-30, velest.h), output rounding 0.5 LSB; values beyond
 * +-32768 rad/s saturate and count. Random d over the full int32 range, 10^5 draws. */
static void test_diff_unfiltered_exact(void **state)
{
    (void)state;
    const double rpc = 1e-6;
    const velest_diff_cfg_t cfg = {1e-3f, (float)rpc, 0.0f};
    velest_diff_f32_t f;
    velest_diff_q16_16_t q;
    assert_int_equal(velest_diff_f32_init(&f, &cfg), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&q, &cfg), velest_status_ok);
    uint64_t lcg = 7u;
    uint32_t sat_expected = 0u, near_limit = 0u;
    for (int k = 0; k < 100000; k++) {
        lcg = lcg * UINT64_C(6364136223846793005) + UINT64_C(1442695040888963407);
        uint32_t d = (uint32_t)(lcg >> 32);
        if (k == 0) {
            d = 0x7FFFFFFFu;
        } else if (k == 1) {
            d = 0x80000000u;
        } else if ((k & 1) == 0) {
            d >>= 12; /* half the draws small: |v| < 2^20 1e-3 = 1e3 rad/s, inside Q16.16 */
        }
        const uint32_t c0 = f.last;
        const int64_t ds = (d >= 0x80000000u) ? (int64_t)d - (INT64_C(1) << 32) : (int64_t)d;
        const double ref = (double)ds * (double)cfg.rad_per_count / (double)cfg.period_s;
        const double vf = (double)velest_diff_f32_step(&f, c0 + d);
        const q16_16_t vq = velest_diff_q16_16_step(&q, c0 + d);
        if (!(fabs(vf - ref) <= 3.0 * fabs(ref) / 16777216.0)) {
            fail_msg("k=%d d=%lld vf=%.9g ref=%.9g", k, (long long)ds, vf, ref);
        }
        if (fabs(ref) < 32767.0) {
            assert_true(fabs((double)vq / 65536.0 - ref) <= 0.5 / 65536.0 + fabs(ref) / 16777216.0 +
                                                                  fabs(ref) / 1073741824.0);
        } else if (fabs(ref) > 32769.0) {
            sat_expected++;
            assert_true(vq == (ref > 0.0 ? Q16_16_MAX : Q16_16_MIN));
        } else {
            near_limit++; /* within 1 rad/s of the limit: either way */
        }
    }
    assert_true(sat_expected > 1000u); /* the saturation path was exercised */
    assert_true(q.err.sat >= sat_expected && q.err.sat <= sat_expected + near_limit);
}

/* step_n: a counter word n periods newer than the last one (the periods in between brought no
 * sample). Reference in double from the config: r = d rad_per_count / (n T) and
 * v = r + (1 - beta)^n (v0 - r). Bounds: float 1e-6 |r| + 1e-6 |v0| (the beta rounding argument of
 * test_diff_step_analytic, n <= 16 multiply-adds of ~1 ulp each); fixed the same plus 1 LSB of
 * Q16.16. n = 1 must be bit-identical to step (both twins), and a hold (no call) keeps v. Not
 * vacuous: the plain step on the same word would give n times r (the test checks it differs). */
static void test_diff_step_n(void **state)
{
    (void)state;
    const double rpc = 6.283185307179586 / 1048576.0;
    const velest_diff_cfg_t cfg = {1e-3f, (float)rpc, 400.0f};
    const velest_diff_cfg_t cfg0 = {1e-3f, (float)rpc, 0.0f};
    const double beta = 1.0 - exp(-400.0 * 1e-3);
    velest_diff_f32_t f, f1, g;
    velest_diff_q16_16_t q, q1, h;
    assert_int_equal(velest_diff_f32_init(&f, &cfg), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&q, &cfg), velest_status_ok);
    assert_int_equal(velest_diff_f32_init(&g, &cfg0), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&h, &cfg0), velest_status_ok);
    f1 = f;
    q1 = q;
    /* n = 1 (and 0) is exactly step: 1000 random increments, bit for bit */
    uint64_t lcg = 11u;
    uint32_t c = 0u;
    for (int k = 0; k < 1000; k++) {
        lcg = lcg * UINT64_C(6364136223846793005) + UINT64_C(1442695040888963407);
        c += (uint32_t)(lcg >> 52) - 2048u;
        const float a = velest_diff_f32_step(&f, c);
        const float b = velest_diff_f32_step_n(&f1, c, (k & 1) ? 1u : 0u);
        assert_memory_equal(&a, &b, sizeof a);
        assert_int_equal(velest_diff_q16_16_step(&q, c), velest_diff_q16_16_step_n(&q1, c, 1u));
    }
    /* n = 2..16 against the closed form, from v0 = the current estimate */
    for (uint32_t n = 2u; n <= 16u; n++) {
        const int32_t d = (int32_t)(n * 37u) - 300;
        const double v0f = (double)f.vel_rad_s;
        const double v0q = ldexp((double)q.vel_s, -(16 + (int)q.s)); /* Q16.16 at scale s */
        const double r = (double)d * rpc / (1e-3 * (double)n);
        const double keep = pow(1.0 - beta, (double)n);
        c += (uint32_t)d;
        const double vf = (double)velest_diff_f32_step_n(&f, c, n);
        const double vq = (double)q16_16_to_f32(velest_diff_q16_16_step_n(&q, c, n));
        const double reff = r + keep * (v0f - r), refq = r + keep * (v0q - r);
        if (!(fabs(vf - reff) <= 1e-6 * (fabs(r) + fabs(v0f))) ||
            !(fabs(vq - refq) <= 1e-6 * (fabs(r) + fabs(v0q)) + 1.0 / 65536.0)) {
            fail_msg("n=%u d=%d vf=%.9g (ref %.9g) vq=%.9g (ref %.9g)", n, d, vf, reff, vq, refq);
        }
        /* unfiltered: v = r, and not the n-times-too-large one-period difference */
        const double vg = (double)velest_diff_f32_step_n(&g, g.last + (uint32_t)d, n);
        const double vh = (double)q16_16_to_f32(velest_diff_q16_16_step_n(&h, h.last + (uint32_t)d, n));
        assert_true(fabs(vg - r) <= 3.0 * fabs(r) / 16777216.0);
        assert_true(fabs(vh - r) <= 1.0 / 65536.0 + 3.0 * fabs(r) / 16777216.0);
        assert_true(fabs(vg * (double)n - r) > 0.5 * fabs(r));
    }
    assert_int_equal(q.err.sat, 0u);
    assert_int_equal(h.err.sat, 0u);
}

/* The one-period path (n = 1) against exact values and against the n-period loop.
 * Gain 4 Q16.16 LSB per count exactly (rad_per_count 2^-24, T 2^-10: both exact in float), so
 * without the filter the output is exactly 4 d, clamped to the Q16.16 range, and a step counts in
 * err.sat exactly when 4 d leaves it (d = 2^29 gives 2^31: the top of the range at scale s, the
 * rounding saturates; d = -2^29 gives exactly -2^31, not counted). With the filter (bw 400 rad/s)
 * the one-period and n-period code are the same filter: step_n(c + 2m, 2) must equal two steps
 * of m (r = 2m G_s / 2 is exact), bit for bit in output and state, on a drive to +32768 rad/s
 * from rest, which passes the band just below the limit where only the output rounding
 * saturates (v_s in [2^(31+s) - 2^(s-1), 2^(31+s)): output Q16_16_MAX, counted; checked to be
 * visited). */
static void test_diff_one_period(void **state)
{
    (void)state;
    const velest_diff_cfg_t cfg0 = {ldexpf(1.0f, -10), ldexpf(1.0f, -24), 0.0f};
    const velest_diff_cfg_t cfg = {ldexpf(1.0f, -10), ldexpf(1.0f, -24), 400.0f};
    velest_diff_q16_16_t u, a, b;
    assert_int_equal(velest_diff_q16_16_init(&u, &cfg0), velest_status_ok);
    const int32_t edges[] = {0, 1, -1, 536870911, 536870912, -536870912, -536870913,
                             INT32_MAX, INT32_MIN, 123456789, -987654321};
    uint64_t lcg = 5u;
    uint32_t sat_expected = 0u;
    for (int k = 0; k < 20000; k++) {
        lcg = lcg * UINT64_C(6364136223846793005) + UINT64_C(1442695040888963407);
        /* after the edges: d uniform over the whole int32 range (3/4 of them saturate) */
        const int32_t d = (k < (int)(sizeof edges / sizeof edges[0])) ? edges[k]
                                                                       : fixq_s32_from_u32((uint32_t)(lcg >> 32));
        const int64_t ref = 4 * (int64_t)d;
        const uint32_t n_sat = u.err.sat;
        const q16_16_t v = velest_diff_q16_16_step(&u, u.last + (uint32_t)d);
        const int64_t want = ref > INT32_MAX ? INT32_MAX : (ref < INT32_MIN ? INT32_MIN : ref);
        if ((int64_t)v != want) {
            fail_msg("d=%d v=%d want=%lld", d, v, (long long)want);
        }
        const int out_of_range = ref > INT32_MAX || ref < INT32_MIN;
        assert_int_equal(u.err.sat - n_sat, out_of_range ? 1u : 0u);
        sat_expected += out_of_range ? 1u : 0u;
    }
    assert_true(sat_expected > 1000u && sat_expected < 19000u);
    /* Other gains, both signs, unfiltered: around each end of the range where the output neither
     * clamps nor saturates, the output and err.sat against velest.h's definition in long double
     * (exact: |d G_s| < 2^61): v = d G_s clamped to +-2^(31+s), out = floor((v + 2^(s-1)) 2^-s)
     * clamped to int32; a step counts when either clamp acts. */
    const float rpcs[4] = {1e-6f, -1e-6f, -3.7e-7f, 2.9e-5f};
    for (int i = 0; i < 4; i++) {
        const velest_diff_cfg_t cg = {1e-3f, rpcs[i], 0.0f};
        velest_diff_q16_16_t w;
        assert_int_equal(velest_diff_q16_16_init(&w, &cg), velest_status_ok);
        const long double lim = ldexpl(1.0L, 31 + (int)w.s), h = ldexpl(1.0L, (int)w.s - 1);
        /* the d whose |d G_s| is nearest the limit: scan +-3 around it, both signs */
        const int64_t d0 = (int64_t)(lim / fabsl((long double)w.scale_s));
        for (int64_t k = -3; k <= 3; k++) {
            for (int sg = -1; sg <= 1; sg += 2) {
                const int64_t dd = sg * (d0 + k);
                if (dd > INT32_MAX || dd < INT32_MIN) {
                    continue;
                }
                long double v = (long double)dd * (long double)w.scale_s;
                int clamped = 0;
                if (v > lim) {
                    v = lim;
                    clamped = 1;
                } else if (v < -lim) {
                    v = -lim;
                    clamped = 1;
                }
                long double o = floorl((v + h) / ldexpl(1.0L, (int)w.s));
                if (o > (long double)INT32_MAX) {
                    o = (long double)INT32_MAX;
                    clamped = 1;
                }
                const uint32_t n_sat = w.err.sat;
                const q16_16_t got = velest_diff_q16_16_step(&w, w.last + (uint32_t)(int32_t)dd);
                if (fabsl((long double)got - o) >= 0.5L || w.err.sat - n_sat != (uint32_t)clamped) {
                    fail_msg("rpc %g d %lld: %d, want %.0Lf (sat %d)", (double)rpcs[i], (long long)dd,
                             got, o, clamped);
                }
            }
        }
    }
    assert_int_equal(velest_diff_q16_16_init(&a, &cfg), velest_status_ok);
    b = a;
    uint32_t band = 0u;
    const int32_t m = 536870912; /* r = 2^31 LSB: the filter rises to the limit */
    for (int k = 0; k < 200; k++) {
        (void)velest_diff_q16_16_step(&a, a.last + (uint32_t)m);
        const uint32_t n_sat = a.err.sat;
        const q16_16_t va = velest_diff_q16_16_step(&a, a.last + (uint32_t)m);
        const q16_16_t vb = velest_diff_q16_16_step_n(&b, b.last + 2u * (uint32_t)m, 2u);
        assert_int_equal(va, vb);
        assert_true(a.vel_s == b.vel_s);
        const int64_t lim = INT64_C(1) << (31 + a.s), half = INT64_C(1) << (a.s - 1);
        if (a.vel_s >= lim - half && a.vel_s < lim) { /* v_s 2^-s rounds to 2^31 */
            band++;
            assert_int_equal(va, Q16_16_MAX);
            assert_int_equal(a.err.sat - n_sat, 1u);
        }
    }
    assert_true(band > 0u);
}

static void test_diff_bad_cfg(void **state)
{
    (void)state;
    velest_diff_f32_t f;
    velest_diff_q16_16_t q;
    const velest_diff_cfg_t ok = {1e-3f, 1e-3f, 100.0f};
    assert_int_equal(velest_diff_f32_init(&f, &ok), velest_status_ok);
    assert_int_equal(velest_diff_f32_init(NULL, &ok), velest_status_bad_cfg);
    assert_int_equal(velest_diff_q16_16_init(&q, NULL), velest_status_bad_cfg);
    velest_diff_cfg_t c = ok;
    c.period_s = 0.0f;
    assert_int_equal(velest_diff_f32_init(&f, &c), velest_status_bad_cfg);
    c = ok;
    c.rad_per_count = 0.0f;
    assert_int_equal(velest_diff_q16_16_init(&q, &c), velest_status_bad_cfg);
    c = ok;
    c.bandwidth_rad_s = -1.0f;
    assert_int_equal(velest_diff_f32_init(&f, &c), velest_status_bad_cfg);
    c.bandwidth_rad_s = NAN;
    assert_int_equal(velest_diff_q16_16_init(&q, &c), velest_status_bad_cfg);
    /* The Q16.16 twin's own gain range (velest.h): 2^-17 <= |rad_per_count| / T < 2^13 rad/s
     * per count; the float twin takes both ends. */
    c = ok;
    c.rad_per_count = 7.0e-9f; /* 7e-6 rad/s per count at 1 ms: below 2^-17 = 7.63e-6 */
    assert_int_equal(velest_diff_f32_init(&f, &c), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&q, &c), velest_status_bad_cfg);
    c.rad_per_count = 7.7e-9f; /* just above */
    assert_int_equal(velest_diff_q16_16_init(&q, &c), velest_status_ok);
    c.rad_per_count = -8.2f; /* 8200 rad/s per count: above 2^13 = 8192 */
    assert_int_equal(velest_diff_f32_init(&f, &c), velest_status_ok);
    assert_int_equal(velest_diff_q16_16_init(&q, &c), velest_status_bad_cfg);
    c.rad_per_count = -8.1f;
    assert_int_equal(velest_diff_q16_16_init(&q, &c), velest_status_ok);
    c = ok;
    c.rad_per_count = -1e-3f; /* reversed counting direction is valid */
    assert_int_equal(velest_diff_f32_init(&f, &c), velest_status_ok);
    velest_diff_f32_reset(&f, 10u, 0.0f);
    c.bandwidth_rad_s = 0.0f;
    assert_int_equal(velest_diff_f32_init(&f, &c), velest_status_ok);
    velest_diff_f32_reset(&f, 10u, 0.0f);
    /* 5 counts forward with -1e-3 rad/count at 1 ms: -5 rad/s (float: 2 roundings). */
    assert_true(fabs((double)velest_diff_f32_step(&f, 15u) + 5.0) <= 5.0 * 2.0 / 16777216.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ramp_settles),
        cmocka_unit_test(test_step_vs_analytic),
        cmocka_unit_test(test_twins_agree),
        cmocka_unit_test(test_bad_cfg),
        cmocka_unit_test(test_diff_step_analytic),
        cmocka_unit_test(test_diff_vs_continuous),
        cmocka_unit_test(test_diff_unfiltered_exact),
        cmocka_unit_test(test_diff_step_n),
        cmocka_unit_test(test_diff_one_period),
        cmocka_unit_test(test_diff_bad_cfg),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
