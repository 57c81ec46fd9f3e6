/* pid (fixed-point twin): see pid.h for the contract and the control law.
 *
 * Same difference equations as pid_f32.c, with 32x32->64 products at the block's shared scale
 * (pid.h gives the formats and the overflow argument):
 *   u[k] = kp e[k] + I[k] - kd ((1 - a)/Ts)(y[k] - z[k]), clamped, rounded once to Q16.16;
 *   I[k+1] = I[k] + (ki Ts) e[k]  (ZOH of ki/s; textbook PI K(1+sT)/s with kp = KT, ki = K);
 *   z[k+1] = z[k] + (1 - exp(-Ts/Tf))(y[k] - z[k]). */
#include "firmware/core/pid.h"

#include <math.h>
#include <stddef.h>

#define Z_LIM (INT64_C(1) << 62) /* |Q16.16| < 2^15 -> |Q17.47| <= 2^62 */

static void count(uint32_t *c)
{
    if (*c < UINT32_MAX) {
        (*c)++;
    }
}

static int64_t clamp64(int64_t v, int64_t lo, int64_t hi)
{
    return (v > hi) ? hi : ((v < lo) ? lo : v);
}

/* floor(x 2^-n), 1 <= n <= 31, any x: from the 32-bit halves (six instructions on Cortex-M). */
static int64_t asr_1_31(int64_t x, unsigned n)
{
    const uint64_t u = (uint64_t)x;
    const int32_t h = fixq_s32_from_u32((uint32_t)(u >> 32));
    const uint32_t lo = ((uint32_t)u >> n) | (((uint32_t)(u >> 32) << 1) << (31u - n));
    const int32_t hs = (h < 0) ? ~(~h >> n) : (h >> n);
    return (int64_t)hs * INT64_C(4294967296) + lo;
}

/* q16_16 value v at scale s: v 2^s, |v 2^s| <= 2^61 (s <= 30). */
static int64_t at_scale(q16_16_t v, unsigned s)
{
    return (int64_t)v * (INT64_C(1) << s);
}

pid_status_t pid_q16_16_init(pid_q16_16_t *self, const pid_cfg_t *cfg)
{
    if (self == NULL) {
        return pid_status_null;
    }
    const pid_status_t st = pid_cfg_check(cfg);
    if (st != pid_status_ok) {
        return st;
    }
    bool sat = false;
    const q16_16_t lo = q16_16_from_f32_flag(cfg->u_min, &sat);
    const q16_16_t hi = q16_16_from_f32_flag(cfg->u_max, &sat);
    if (sat || !(lo < hi)) {
        return pid_status_bad_limits;
    }
    /* Derived constants in float, exactly as the float twin, then rounded to the fixed formats. */
    const float one_m_a = (cfg->kd > 0.0f) ? -expm1f(-cfg->ts_s / cfg->tf_s) : 0.0f;
    const float kd_b_ts = (cfg->kd > 0.0f) ? cfg->kd * one_m_a / cfg->ts_s : 0.0f;
    const double g[3] = {(double)cfg->kp, (double)(cfg->ki * cfg->ts_s), (double)kd_b_ts};
    /* 2 ki Ts in the pick: n_i >= 1 (below), so that the increment's shift is a 32-bit one */
    const double g_pick[3] = {g[0], 2.0 * g[1], g[2]};
    unsigned sc = 0u;
    if (!fixq_scale_pick(g_pick, 3u, &sc)) {
        return pid_status_bad_gain;
    }
    /* The integrator gain keeps 30 significant bits: the largest extra shift n_i <= 31 with
     * round(ki Ts 2^(s + n_i)) < 2^30 (n_i = 1 fits: the scale was picked with 2 ki Ts). */
    unsigned n = 31u;
    double ki_m = 0.0;
    for (;; n--) {
        ki_m = floor(ldexp(g[1], (int)(sc + n)) + 0.5);
        if (ki_m < (double)FIXQ_GAIN_S_LIM || n == 1u) {
            break;
        }
    }
    self->s = (uint8_t)sc;
    self->n_i = (uint8_t)n;
    self->ki_m = (int32_t)ki_m;
    self->one_s = (int32_t)1 << sc;
    self->half_s = (int32_t)1 << (sc - 1u);
    self->half_i = INT64_C(1) << (n - 1u);
    if (!fixq_gain_at_scale(g[0], sc, &self->kp_s) || !fixq_gain_at_scale(g[2], sc, &self->kd_b_ts_s)) {
        return pid_status_bad_gain;
    }
    /* 1 - a < 1 in Q1.31: round((1 - a) 2^31), below 2^31 since 1 - a < 1 - 2^-24 in float */
    self->one_m_a_q31 = (int32_t)floor(ldexp((double)one_m_a, 31) + 0.5);
    self->u_min_s = at_scale(lo, sc);
    self->u_max_s = at_scale(hi, sc);
    self->anti_windup = cfg->anti_windup;
    self->i_min_s = cfg->anti_windup ? self->u_min_s : at_scale(Q16_16_MIN, sc);
    self->i_max_s = cfg->anti_windup ? self->u_max_s : at_scale(Q16_16_MAX, sc);
    self->u_width_s = (uint64_t)(self->u_max_s - self->u_min_s); /* < 2^62: no overflow */
    self->i_width_s = (uint64_t)(self->i_max_s - self->i_min_s);
    self->has_d = cfg->kd > 0.0f;
    self->err.sat_output = 0u;
    self->err.sat_integral = 0u;
    self->err.sat_arith = 0u;
    self->err.bad_input = 0u;
    pid_q16_16_reset(self, 0, 0, 0);
    return pid_status_ok;
}

pid_q16_16_gains_t pid_q16_16_gains_f64(const pid_q16_16_t *self)
{
    pid_q16_16_gains_t g;
    g.kp = fixq_gain_at_scale_to_f64(self->kp_s, self->s);
    g.ki_ts = ldexp((double)self->ki_m, -(int)self->s - (int)self->n_i);
    g.kd_b_ts = fixq_gain_at_scale_to_f64(self->kd_b_ts_s, self->s);
    g.one_m_a = ldexp((double)self->one_m_a_q31, -31);
    return g;
}

void pid_q16_16_reset(pid_q16_16_t *self, q16_16_t u0, q16_16_t sp0, q16_16_t y0)
{
    bool sat = false;
    const int64_t u = clamp64(at_scale(u0, self->s), self->u_min_s, self->u_max_s);
    const int32_t e = fixq_sub_s32_sat(sp0, y0, &sat);
    /* Next output = kp e0 + I + 0 = u0; |u - p| < 2^62. */
    const int64_t i = u - (int64_t)e * self->kp_s;
    self->integ_s = clamp64(i, self->i_min_s, self->i_max_s);
    self->z_q17_47 = q17_47_from_q16_16(y0);
    if (sat) {
        count(&self->err.sat_arith);
    }
}

/* v in [lo, lo + width] as one unsigned comparison: v - lo modulo 2^64 is v - lo itself when v is
 * in the range and outside [0, width] otherwise, for |v|, |lo| < 2^62 (every value here). */
static bool in_range(int64_t v, int64_t lo, uint64_t width)
{
    return (uint64_t)v - (uint64_t)lo <= width;
}

/* e = sp - y, saturated to the Q16.16 range and counted (fixq_sub_s32_sat without its flag:
 * the rare overflow is counted here, off the straight path). */
static int32_t error_sat(pid_q16_16_t *self, q16_16_t sp, q16_16_t y)
{
    uint32_t d;
    if (fixq_sub_s32_wraps(sp, y, &d)) {
        count(&self->err.sat_arith);
        return fixq_sub_s32_limit(sp);
    }
    return fixq_s32_from_u32(d);
}

/* The integrator update with the increment of e (not called when the anti-windup stops it).
 * |e ki_m| < 2^61, rounded shift: |inc| < 2^60; |I| <= 2^61: the sum fits. */
static void integrate(pid_q16_16_t *self, int64_t integ, int32_t e)
{
    const int64_t i_next = integ + asr_1_31((int64_t)e * self->ki_m + self->half_i, self->n_i);
    if (in_range(i_next, self->i_min_s, self->i_width_s)) {
        self->integ_s = i_next;
    } else {
        count(self->anti_windup ? &self->err.sat_integral : &self->err.sat_arith);
        self->integ_s = clamp64(i_next, self->i_min_s, self->i_max_s);
    }
}

/* D = kd (1 - a)/Ts (y - z) at scale s, and the filter update. |y - z| is clamped to the Q16.16
 * range (2^62 in Q17.47) so that D stays below 2^61; |z| <= 2^62 and |dz| <= 2^62: z + dz fits.
 * A clamped difference counts in err.sat_arith. */
static int64_t derivative(pid_q16_16_t *self, q16_16_t y)
{
    int64_t dy = q17_47_from_q16_16(y) - self->z_q17_47; /* exact: |z| <= 2^62 */
    if (dy > Z_LIM || dy < -Z_LIM) {
        count(&self->err.sat_arith);
        dy = clamp64(dy, -Z_LIM, Z_LIM);
    }
    self->z_q17_47 = clamp64(self->z_q17_47 + fixq_mul_s64_q31(dy, self->one_m_a_q31), -Z_LIM, Z_LIM);
    return fixq_mul_s64_q31(dy, self->kd_b_ts_s);
}

/* The saturated output's accounting (out of the straight path): counts the clamp, and returns
 * true when the conditional integration stops the integrator (the output is beyond the limit on
 * the side that integrating e would push further). */
static bool saturated(pid_q16_16_t *self, int64_t u_raw, int32_t e)
{
    count(&self->err.sat_output);
    const bool stop = self->anti_windup && ((u_raw > self->u_max_s && e > 0) ||
                                            (u_raw < self->u_min_s && e < 0));
    if (stop) {
        count(&self->err.sat_integral);
    }
    return stop;
}

/* Shared by pid_q16_16_step (ff = 0, adding 0 is exact: the same result bit for bit) and
 * pid_q16_16_step_ff. The terms of u_raw are each below 2^61 (pid.h): the sum does not overflow.
 * The straight path (no saturation anywhere) has two range tests and no counter update. */
static q16_16_t step_impl(pid_q16_16_t *self, q16_16_t sp, q16_16_t y, q16_16_t ff)
{
    const int32_t e = error_sat(self, sp, y);
    const int64_t integ = self->integ_s;
    int64_t u_raw = (int64_t)e * self->kp_s + integ + (int64_t)ff * self->one_s;
    if (self->has_d) {
        u_raw -= derivative(self, y);
    }
    bool integ_on = true;
    if (!in_range(u_raw, self->u_min_s, self->u_width_s)) {
        integ_on = !saturated(self, u_raw, e);
        u_raw = clamp64(u_raw, self->u_min_s, self->u_max_s);
    }
    if (integ_on) {
        integrate(self, integ, e);
    }
    /* u_raw in [lo, hi]: the rounded value is in [u_min, u_max], a 32-bit shift, no saturation */
    return fixq_asr_s64_to_s32(u_raw + self->half_s, self->s);
}

q16_16_t pid_q16_16_step(pid_q16_16_t *self, q16_16_t sp, q16_16_t y)
{
    return step_impl(self, sp, y, 0);
}

q16_16_t pid_q16_16_step_ff(pid_q16_16_t *self, q16_16_t sp, q16_16_t y, q16_16_t ff)
{
    return step_impl(self, sp, y, ff);
}
