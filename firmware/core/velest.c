/* Tracking-loop velocity estimator. See velest.h for the contract. */
#include "firmware/core/velest.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

static bool cfg_ok(const velest_cfg_t *cfg)
{
    if (cfg == NULL || !isfinite(cfg->bandwidth_rad_s) || !isfinite(cfg->period_s) ||
        !(cfg->period_s > 0.0f) || cfg->period_s > 1.0f || !(cfg->bandwidth_rad_s > 0.0f)) {
        return false;
    }
    const float x = cfg->bandwidth_rad_s * cfg->period_s;
    return x > 0.0f && x <= 0.5f;
}

/* ----------------------------------------------------------------- float
 * p_pred = p + T v; e = y - p_pred; p = p_pred + 2x e; v = v + (x^2/T) e  (x = bw T). */
velest_status_t velest_f32_init(velest_f32_t *self, const velest_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return velest_status_bad_cfg;
    }
    const float bw = cfg->bandwidth_rad_s;
    self->period_s = cfg->period_s;
    self->kp_t = 2.0f * bw * cfg->period_s;
    self->ki_t = bw * bw * cfg->period_s;
    self->pos_rad = 0.0f;
    self->vel_rad_s = 0.0f;
    return velest_status_ok;
}

void velest_f32_reset(velest_f32_t *self, float pos_rad, float vel_rad_s)
{
    self->pos_rad = pos_rad;
    self->vel_rad_s = vel_rad_s;
}

float velest_f32_step(velest_f32_t *self, float pos_meas_rad)
{
    const float p_pred = self->pos_rad + self->period_s * self->vel_rad_s;
    const float e = pos_meas_rad - p_pred;
    self->pos_rad = p_pred + self->kp_t * e;
    self->vel_rad_s += self->ki_t * e;
    return self->vel_rad_s;
}

/* ----------------------------------------------------------------- Q16.16
 * Same loop on u = v T: p_pred = p + u; e = y - p_pred; p = p_pred + 2x e; u = u + x^2 e;
 * v = u / T. */

/* a - b saturated to the int64 range, without negating INT64_MIN. */
static int64_t sub_s64_sat(int64_t a, int64_t b, bool *sat)
{
    if (b == INT64_MIN) {
        /* a - (-2^63) = a + 2^63: >= 0 always; saturates unless a < 0. */
        if (a >= 0) {
            *sat = true;
            return INT64_MAX;
        }
        return (a + INT64_MAX) + 1;
    }
    return fixq_add_s64_sat_flag(a, -b, sat);
}

velest_status_t velest_q16_16_init(velest_q16_16_t *self, const velest_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return velest_status_bad_cfg;
    }
    /* The gains are made from the same float products as the float twin uses, so both twins run
     * the same loop up to rounding. */
    const double x = (double)cfg->bandwidth_rad_s * (double)cfg->period_s;
    if (!fixq_gain_from_f64(2.0 * x, &self->kp_t) || !fixq_gain_from_f64(x * x, &self->ki_t2) ||
        !fixq_gain_from_f64(1.0 / (double)cfg->period_s, &self->rate_hz) ||
        !fixq_gain_from_f64((double)cfg->period_s, &self->period)) {
        return velest_status_bad_cfg;
    }
    velest_q16_16_reset(self, 0, 0);
    self->err.sat = 0u;
    return velest_status_ok;
}

void velest_q16_16_reset(velest_q16_16_t *self, q16_16_t pos_rad_q16_16, q16_16_t vel_rad_s_q16_16)
{
    self->pos_q17_47 = q17_47_from_q16_16(pos_rad_q16_16);
    self->inc_q17_47 = q17_47_mul_gain_sat(q17_47_from_q16_16(vel_rad_s_q16_16), self->period);
    self->pos_rad_q16_16 = pos_rad_q16_16;
    self->vel_rad_s_q16_16 = vel_rad_s_q16_16;
}

q16_16_t velest_q16_16_step(velest_q16_16_t *self, q16_16_t pos_meas_rad_q16_16)
{
    bool sat = false;
    const int64_t p_pred = fixq_add_s64_sat_flag(self->pos_q17_47, self->inc_q17_47, &sat);
    const int64_t e = sub_s64_sat(q17_47_from_q16_16(pos_meas_rad_q16_16), p_pred, &sat);
    self->pos_q17_47 =
        fixq_add_s64_sat_flag(p_pred, q17_47_mul_gain_sat_flag(e, self->kp_t, &sat), &sat);
    self->inc_q17_47 =
        fixq_add_s64_sat_flag(self->inc_q17_47, q17_47_mul_gain_sat_flag(e, self->ki_t2, &sat), &sat);
    self->pos_rad_q16_16 = q16_16_from_q17_47_sat_flag(self->pos_q17_47, &sat);
    self->vel_rad_s_q16_16 =
        q16_16_from_q17_47_sat_flag(q17_47_mul_gain_sat_flag(self->inc_q17_47, self->rate_hz, &sat),
                                    &sat);
    if (sat) {
        self->err.sat++;
    }
    return self->vel_rad_s_q16_16;
}

/* ================================================================= backward difference + low-pass
 * d = (c - c_prev) mod 2^32 (signed); r = d rad_per_count / T; v += beta (r - v),
 * beta = 1 - exp(-bw T) (ZOH of bw/(s + bw)). */

/* Signed value of a 32-bit modular difference, without an implementation-defined conversion. */
static int32_t diff_u32(uint32_t now, uint32_t before)
{
    const uint32_t d = now - before;
    return (d <= (uint32_t)INT32_MAX) ? (int32_t)d : -(int32_t)(~d) - 1;
}

static bool diff_cfg_ok(const velest_diff_cfg_t *cfg)
{
    return cfg != NULL && isfinite(cfg->period_s) && cfg->period_s > 0.0f && cfg->period_s <= 1.0f &&
           isfinite(cfg->rad_per_count) && fabsf(cfg->rad_per_count) >= 1e-15f &&
           fabsf(cfg->rad_per_count) <= 1e4f && isfinite(cfg->bandwidth_rad_s) &&
           cfg->bandwidth_rad_s >= 0.0f && cfg->bandwidth_rad_s <= 1e6f;
}

static float diff_beta(const velest_diff_cfg_t *cfg)
{
    return (cfg->bandwidth_rad_s > 0.0f) ? 1.0f - expf(-cfg->bandwidth_rad_s * cfg->period_s)
                                         : 1.0f;
}

velest_status_t velest_diff_f32_init(velest_diff_f32_t *self, const velest_diff_cfg_t *cfg)
{
    if (self == NULL || !diff_cfg_ok(cfg)) {
        return velest_status_bad_cfg;
    }
    self->scale = cfg->rad_per_count / cfg->period_s;
    self->beta = diff_beta(cfg);
    self->has_filter = cfg->bandwidth_rad_s > 0.0f;
    velest_diff_f32_reset(self, 0u, 0.0f);
    return velest_status_ok;
}

void velest_diff_f32_reset(velest_diff_f32_t *self, uint32_t counts, float vel_rad_s)
{
    self->last = counts;
    self->vel_rad_s = isfinite(vel_rad_s) ? vel_rad_s : 0.0f;
}

float velest_diff_f32_step(velest_diff_f32_t *self, uint32_t counts)
{
    return velest_diff_f32_step_n(self, counts, 1u);
}

float velest_diff_f32_step_n(velest_diff_f32_t *self, uint32_t counts, uint32_t n_periods)
{
    float r = (float)diff_u32(counts, self->last) * self->scale;
    uint32_t i;
    if (n_periods > 1u) {
        r /= (float)n_periods;
    } else {
        n_periods = 1u;
    }
    self->last = counts;
    if (!self->has_filter) {
        /* v = r exactly (v + 1 (r - v) would cancel catastrophically after a large v) */
        self->vel_rad_s = r;
        return r;
    }
    for (i = 0u; i < n_periods; i++) {
        self->vel_rad_s = self->vel_rad_s + self->beta * (r - self->vel_rad_s);
    }
    return self->vel_rad_s;
}

/* d_lo, d_hi (velest.h): the d with -lim <= d G_s < lim - h, in exact integer division
 * (lim = 2^(31+s) <= 2^61, |G_s| in [2^29, 2^30)), clamped to the int32 range. */
static int64_t floor_div_s64(int64_t a, int64_t b) /* b > 0 */
{
    const int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

static void diff_set_d_range(velest_diff_q16_16_t *self)
{
    self->d_lo = 1;
    self->d_hi = 0;
    if (self->has_filter || self->scale_s == 0) {
        return;
    }
    const int64_t g = (self->scale_s < 0) ? -(int64_t)self->scale_s : (int64_t)self->scale_s;
    const int64_t lo_v = -self->lim_s, hi_v = self->lim_s - self->half_s; /* d G in [lo_v, hi_v) */
    int64_t lo, hi;
    if (self->scale_s > 0) {
        lo = -floor_div_s64(-lo_v, g);          /* ceil(lo_v / g) */
        hi = -floor_div_s64(-hi_v, g) - 1;      /* ceil(hi_v / g) - 1 */
    } else {
        lo = floor_div_s64(-hi_v, g) + 1;       /* d (-g) < hi_v: d > -hi_v / g */
        hi = floor_div_s64(-lo_v, g);           /* d (-g) >= lo_v: d <= -lo_v / g */
    }
    self->d_lo = (int32_t)((lo < INT32_MIN) ? INT32_MIN : lo);
    self->d_hi = (int32_t)((hi > INT32_MAX) ? INT32_MAX : hi);
}

velest_status_t velest_diff_q16_16_init(velest_diff_q16_16_t *self, const velest_diff_cfg_t *cfg)
{
    if (self == NULL || !diff_cfg_ok(cfg)) {
        return velest_status_bad_cfg;
    }
    /* Gain from the same float quotient the float twin uses (both run the same filter up to
     * rounding); beta likewise. */
    const double g = (double)(cfg->rad_per_count / cfg->period_s) * 65536.0;
    unsigned sc = 0u;
    if (!(fabs(g) >= 0.5) || !fixq_scale_pick(&g, 1u, &sc) ||
        !fixq_gain_at_scale(g, sc, &self->scale_s)) {
        return velest_status_bad_cfg;
    }
    self->s = (uint8_t)sc;
    self->half_s = (int32_t)(UINT32_C(1) << (sc - 1u)); /* sc >= FIXQ_SCALE_MIN = 1 */
    self->lim_s = INT64_C(1) << (31u + sc);
    const double beta_q31 = floor(ldexp((double)diff_beta(cfg), 31) + 0.5); /* beta in (0, 1] */
    self->has_filter = cfg->bandwidth_rad_s > 0.0f && beta_q31 < 2147483648.0;
    self->beta_q31 = self->has_filter ? (int32_t)beta_q31 : 0;
    diff_set_d_range(self);
    self->err.sat = 0u;
    velest_diff_q16_16_reset(self, 0u, 0);
    return velest_status_ok;
}

void velest_diff_q16_16_reset(velest_diff_q16_16_t *self, uint32_t counts, q16_16_t vel_rad_s_q16_16)
{
    self->last = counts;
    self->vel_s = (int64_t)vel_rad_s_q16_16 * (INT64_C(1) << self->s); /* |.| <= 2^61 */
}

/* round(x / n), ties away from zero, n >= 2: |result| <= 2^62 (no overflow for any x). */
static int64_t div_round_s64(int64_t x, uint32_t n)
{
    const uint64_t m = x < 0 ? (uint64_t)0 - (uint64_t)x : (uint64_t)x;
    const uint64_t q = (m + (uint64_t)(n / 2u)) / (uint64_t)n;
    return x < 0 ? -(int64_t)q : (int64_t)q;
}

/* One period (n_periods <= 1, the common case): the loop below for n = 1 without the division
 * and the loop, and with the output rounding done on the low words. After the clamp
 * |v| <= lim = 2^(31+s), so floor((v + h) 2^-s) (h = 2^(s-1)) lies in [-2^31, 2^31]: it leaves
 * int32 only when v + h >= lim (the value 2^31, saturated to Q16_16_MAX and counted, as
 * q16_16_from_scaled_sat_flag does); v = -lim gives exactly -2^31 (counted by the clamp only). */
static q16_16_t diff_step_1(velest_diff_q16_16_t *self, uint32_t counts)
{
    const int64_t lim = self->lim_s;
    const int32_t h = self->half_s;
    const int32_t d = diff_u32(counts, self->last);
    self->last = counts;
    if (d >= self->d_lo && d <= self->d_hi) {
        /* no filter, and v = d G_s in [-lim, lim - h) (init): no clamp, no saturation */
        const int64_t v1 = (int64_t)d * self->scale_s;
        self->vel_s = v1;
        return fixq_asr_s64_to_s32(v1 + h, self->s);
    }
    /* |d| <= 2^31, |G_s| < 2^30: exact, |r| < 2^61 */
    int64_t v = (int64_t)d * self->scale_s;
    if (self->has_filter) {
        /* as in the loop of velest_diff_q16_16_step_n */
        v = self->vel_s + fixq_mul_s64_q31(v - self->vel_s, self->beta_q31);
    }
    bool sat = false;
    q16_16_t out;
    if (v >= lim - h) {
        sat = true;
        if (v > lim) {
            v = lim;
        }
        out = Q16_16_MAX;
    } else {
        if (v < -lim) {
            v = -lim;
            sat = true;
        }
        out = fixq_asr_s64_to_s32(v + h, self->s); /* in [-2^31, 2^31) */
    }
    self->vel_s = v;
    if (sat && self->err.sat < UINT32_MAX) {
        self->err.sat++;
    }
    return out;
}

q16_16_t velest_diff_q16_16_step(velest_diff_q16_16_t *self, uint32_t counts)
{
    return diff_step_1(self, counts);
}

q16_16_t velest_diff_q16_16_step_n(velest_diff_q16_16_t *self, uint32_t counts, uint32_t n_periods)
{
    if (n_periods <= 1u) {
        return diff_step_1(self, counts);
    }
    bool sat = false;
    uint32_t i;
    const unsigned s = self->s;
    const int64_t lim = self->lim_s;
    /* |d| <= 2^31, |G_s| < 2^30: exact, |r| < 2^61 */
    const int64_t r = div_round_s64((int64_t)diff_u32(counts, self->last) * self->scale_s, n_periods);
    self->last = counts;
    int64_t v = r;
    for (i = 0u; i < n_periods; i++) {
        if (self->has_filter) {
            /* |r| < 2^61, |v_s| <= 2^61: the difference is below 2^62; the update lies between
             * v_s and r */
            v = self->vel_s + fixq_mul_s64_q31(r - self->vel_s, self->beta_q31);
        }
        if (v > lim) {
            v = lim;
            sat = true;
        } else if (v < -lim) {
            v = -lim; /* = -32768 rad/s, representable: counted here, not by the rounding */
            sat = true;
        }
        self->vel_s = v;
        if (!self->has_filter) {
            break; /* v = r: the same for every period */
        }
    }
    const q16_16_t out = q16_16_from_scaled_sat_flag(v, s, &sat);
    if (sat && self->err.sat < UINT32_MAX) {
        self->err.sat++;
    }
    return out;
}
