/* Differential-drive odometry, Problems 11.9 and 11.17. See odom.h for the contract. */
#include "firmware/core/odom.h"

#include <math.h>
#include <stddef.h>

#define PI_F 3.14159265358979f
#define PI_Q17_47 INT64_C(442139859501778)     /* round(pi 2^47) */
#define TWO_PI_Q17_47 INT64_C(884279719003555) /* round(2 pi 2^47) */

static bool cfg_ok(const odom_cfg_t *c)
{
    return c != NULL && isfinite(c->wheel_radius_m) && isfinite(c->track_m) &&
           c->wheel_radius_m >= 1.0e-3f && c->wheel_radius_m <= 10.0f && c->track_m >= 1.0e-3f &&
           c->track_m <= 100.0f && c->counts_per_rev >= 1u &&
           c->counts_per_rev <= (UINT32_C(1) << 30) &&
           (c->method == odom_method_euler || c->method == odom_method_rk2 ||
            c->method == odom_method_exact);
}

/* Signed modular difference of two wrapping counters, without signed overflow. */
static int64_t count_delta(uint32_t now, uint32_t last)
{
    const uint32_t d = now - last;
    return (d <= (uint32_t)INT32_MAX) ? (int64_t)d : (int64_t)d - (INT64_C(1) << 32);
}

/* ----------------------------------------------------------------- float */
void odom_unicycle_from_wheels_f32(float r_m, float d_m, float w_l_rad_s, float w_r_rad_s,
                                   float *v_m_s, float *w_rad_s)
{
    *v_m_s = 0.5f * r_m * (w_r_rad_s + w_l_rad_s);
    *w_rad_s = r_m * (w_r_rad_s - w_l_rad_s) / d_m;
}

void odom_wheels_from_unicycle_f32(float r_m, float d_m, float v_m_s, float w_rad_s,
                                   float *w_l_rad_s, float *w_r_rad_s)
{
    *w_l_rad_s = (2.0f * v_m_s - d_m * w_rad_s) / (2.0f * r_m);
    *w_r_rad_s = (2.0f * v_m_s + d_m * w_rad_s) / (2.0f * r_m);
}

/* sin(u)/u; the series below |u| = 0.05 avoids 0/0 and keeps full float accuracy. */
static float sinc_f32(float u)
{
    if (fabsf(u) < 0.05f) {
        const float u2 = u * u;
        return 1.0f - u2 * (1.0f / 6.0f) * (1.0f - u2 * (1.0f / 20.0f));
    }
    return sinf(u) / u;
}

/* Problem 11.17: Euler evaluates the heading at th, RK2 at the midpoint th + dth/2; the exact
 * (arc) update is the RK2 one scaled by sinc(dth/2), since
 * sin(th+dth) - sin(th) = 2 cos(th + dth/2) sin(dth/2). */
odom_pose_f32_t odom_increment_f32(odom_pose_f32_t pose, float ds_m, float dth_rad,
                                   odom_method_t method)
{
    const float half = 0.5f * dth_rad;
    float heading = pose.theta_rad + half;
    float ds = ds_m;
    if (method == odom_method_euler) {
        heading = pose.theta_rad;
    } else if (method != odom_method_rk2) {
        ds = ds_m * sinc_f32(half);
    }
    odom_pose_f32_t out;
    out.x_m = pose.x_m + ds * cosf(heading);
    out.y_m = pose.y_m + ds * sinf(heading);
    out.theta_rad = pose.theta_rad + dth_rad;
    return out;
}

odom_pose_f32_t odom_integrate_f32(odom_pose_f32_t pose, float v_m_s, float w_rad_s, float ts_s,
                                   odom_method_t method)
{
    return odom_increment_f32(pose, v_m_s * ts_s, w_rad_s * ts_s, method);
}

odom_status_t odom_f32_init(odom_f32_t *self, const odom_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return odom_status_bad_cfg;
    }
    self->cfg = *cfg;
    self->ds_per_count_m = PI_F * cfg->wheel_radius_m / (float)cfg->counts_per_rev;
    self->dth_per_count_rad =
        2.0f * PI_F * cfg->wheel_radius_m / ((float)cfg->counts_per_rev * cfg->track_m);
    const odom_pose_f32_t zero = {0.0f, 0.0f, 0.0f};
    odom_f32_reset(self, zero);
    return odom_status_ok;
}

void odom_f32_reset(odom_f32_t *self, odom_pose_f32_t pose)
{
    self->pose = pose;
    self->have_counts = false;
    self->last_left_counts = 0u;
    self->last_right_counts = 0u;
}

static float wrap_pi_f32(float a)
{
    if (a >= PI_F || a < -PI_F) {
        a -= 2.0f * PI_F * floorf((a + PI_F) / (2.0f * PI_F));
    }
    return a;
}

odom_pose_f32_t odom_f32_step(odom_f32_t *self, uint32_t left_counts, uint32_t right_counts)
{
    if (self->have_counts) {
        const int64_t dl = count_delta(left_counts, self->last_left_counts);
        const int64_t dr = count_delta(right_counts, self->last_right_counts);
        const float ds = (float)(dl + dr) * self->ds_per_count_m;
        const float dth = (float)(dr - dl) * self->dth_per_count_rad;
        self->pose = odom_increment_f32(self->pose, ds, dth, self->cfg.method);
        self->pose.theta_rad = wrap_pi_f32(self->pose.theta_rad);
    }
    self->have_counts = true;
    self->last_left_counts = left_counts;
    self->last_right_counts = right_counts;
    return self->pose;
}

/* ----------------------------------------------------------------- Q16.16 */

/* round(x c / 2^31) for any int64 x and q31 c, product formed in 96 bits on magnitudes (fixq has
 * no Q17.47 x Q1.31 product with an unnormalised q31 factor); saturates at the int64 range. */
static int64_t mul_s64_q31_sat(int64_t x, fixq31_t c, bool *sat)
{
    const bool neg = (x < 0) != (c < 0);
    const uint64_t mx = (x < 0) ? (UINT64_C(0) - (uint64_t)x) : (uint64_t)x;
    const uint64_t mc = (c < 0) ? (UINT64_C(0) - (uint64_t)(int64_t)c) : (uint64_t)c;
    const uint64_t hi = (mx >> 32) * mc;                        /* < 2^63 */
    const uint64_t lo = ((mx & UINT64_C(0xFFFFFFFF)) * mc + (UINT64_C(1) << 30)) >> 31; /* < 2^33 */
    if (hi > (UINT64_C(1) << 62) - 1u) {
        *sat = true;
        return neg ? INT64_MIN : INT64_MAX;
    }
    const uint64_t m = (hi << 1) + lo;
    if (m > (uint64_t)INT64_MAX) {
        *sat = true;
        return neg ? INT64_MIN : INT64_MAX;
    }
    return neg ? -(int64_t)m : (int64_t)m;
}

/* 1 - sinc(u) in Q1.31 for |u| <= 0.5 rad (u in Q1.31):
 * u^2/6 (1 - u^2/20 (1 - u^2/42 (1 - u^2/72))), truncation u^10/39916800 < 3e-11 (0.06 LSB). */
static fixq31_t one_minus_sinc_q31(fixq31_t u)
{
    const fixq31_t w = q31_mul_sat(u, u); /* <= 0.25 */
    /* Horner with exact small-integer divisions (w / n rounded, < 0.5 LSB each). */
    fixq31_t t = (fixq31_t)(w / 72);
    t = (fixq31_t)(FIXQ31_MAX - t); /* 1 - w/72 (1 LSB low: 1.0 is not representable) */
    t = q31_mul_sat(t, (fixq31_t)(w / 42));
    t = (fixq31_t)(FIXQ31_MAX - t);
    t = q31_mul_sat(t, (fixq31_t)(w / 20));
    t = (fixq31_t)(FIXQ31_MAX - t);
    return q31_mul_sat(t, (fixq31_t)(w / 6));
}

static int64_t wrap_pi_q17_47(int64_t a)
{
    /* |a| <= pi + 1 rad after one step from [-pi, pi), so one correction suffices. */
    if (a >= PI_Q17_47) {
        return a - TWO_PI_Q17_47;
    }
    if (a < -PI_Q17_47) {
        return a + TWO_PI_Q17_47;
    }
    return a;
}

odom_status_t odom_q16_16_init(odom_q16_16_t *self, const odom_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return odom_status_bad_cfg;
    }
    const double pi = 3.14159265358979323846;
    const double r = (double)cfg->wheel_radius_m;
    const double cpr = (double)cfg->counts_per_rev;
    if (!fixq_gain_from_f64(pi * r / cpr * 2147483648.0, &self->ds_gain) ||
        !fixq_gain_from_f64(2.0 * pi * r / (cpr * (double)cfg->track_m) * 2147483648.0,
                          &self->dth_gain)) {
        return odom_status_bad_cfg;
    }
    self->cfg = *cfg;
    self->err.sat = 0u;
    const odom_pose_q16_16_t zero = {0, 0, 0};
    odom_q16_16_reset(self, zero);
    return odom_status_ok;
}

void odom_q16_16_reset(odom_q16_16_t *self, odom_pose_q16_16_t pose)
{
    self->x_q17_47 = q17_47_from_q16_16(pose.x_m_q16_16);
    self->y_q17_47 = q17_47_from_q16_16(pose.y_m_q16_16);
    self->theta_q17_47 = wrap_pi_q17_47(q17_47_from_q16_16(pose.theta_rad_q16_16) % TWO_PI_Q17_47);
    self->pose = pose;
    self->pose.theta_rad_q16_16 = q16_16_from_q17_47_sat(self->theta_q17_47);
    self->have_counts = false;
    self->last_left_counts = 0u;
    self->last_right_counts = 0u;
}

odom_pose_q16_16_t odom_q16_16_step(odom_q16_16_t *self, uint32_t left_counts,
                                    uint32_t right_counts)
{
    if (self->have_counts) {
        bool sat = false;
        const int64_t dl = count_delta(left_counts, self->last_left_counts);
        const int64_t dr = count_delta(right_counts, self->last_right_counts);
        /* |dl +- dr| < 2^32, times 2^16 < 2^48: exact. */
        int64_t ds = q17_47_mul_gain_sat_flag((dl + dr) * 65536, self->ds_gain, &sat);
        int64_t dth = q17_47_mul_gain_sat_flag((dr - dl) * 65536, self->dth_gain, &sat);
        const int64_t one_rad = INT64_C(1) << 47;
        if (dth > one_rad) {
            dth = one_rad;
            sat = true;
        } else if (dth < -one_rad) {
            dth = -one_rad;
            sat = true;
        }
        const int64_t half = dth / 2; /* C99: truncation toward zero, exact enough (1 LSB Q17.47) */
        int64_t heading = self->theta_q17_47 + half;
        if (self->cfg.method == odom_method_euler) {
            heading = self->theta_q17_47;
        } else if (self->cfg.method == odom_method_exact) {
            /* half (|.| <= 0.5 rad) in Q1.31: Q17.47 >> 16, rounded on the magnitude. */
            const int64_t mh = (half < 0) ? -half : half;
            const fixq31_t u = (fixq31_t)((mh + (INT64_C(1) << 15)) >> 16);
            /* ds (1 - (1 - sinc)); the correction is <= 0.05 |ds|, so negating it is safe. */
            ds = fixq_add_s64_sat_flag(ds, -mul_s64_q31_sat(ds, one_minus_sinc_q31(u), &sat), &sat);
        }
        fixq31_t s31 = 0;
        fixq31_t c31 = 0;
        q16_16_sincos_q31(q16_16_from_q17_47_sat_flag(heading, &sat), &s31, &c31);
        self->x_q17_47 = fixq_add_s64_sat_flag(self->x_q17_47, mul_s64_q31_sat(ds, c31, &sat), &sat);
        self->y_q17_47 = fixq_add_s64_sat_flag(self->y_q17_47, mul_s64_q31_sat(ds, s31, &sat), &sat);
        self->theta_q17_47 = wrap_pi_q17_47(self->theta_q17_47 + dth);
        self->pose.x_m_q16_16 = q16_16_from_q17_47_sat_flag(self->x_q17_47, &sat);
        self->pose.y_m_q16_16 = q16_16_from_q17_47_sat_flag(self->y_q17_47, &sat);
        self->pose.theta_rad_q16_16 = q16_16_from_q17_47_sat_flag(self->theta_q17_47, &sat);
        if (sat) {
            self->err.sat++;
        }
    }
    self->have_counts = true;
    self->last_left_counts = left_counts;
    self->last_right_counts = right_counts;
    return self->pose;
}
