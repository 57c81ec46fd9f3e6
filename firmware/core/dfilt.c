/* Filtered derivative k s / (s + k). See dfilt.h for the contract and the derivation.
 *   y_k = (b / T) (x_k - z_k),  z_(k+1) = z_k + b (x_k - z_k),  b = 1 - exp(-k T). */
#include "firmware/core/dfilt.h"

#include <math.h>
#include <stddef.h>

#define Z_LIM (INT64_C(1) << 62) /* the Q16.16 range in Q17.47 */

static bool cfg_ok(const dfilt_cfg_t *cfg)
{
    if (cfg == NULL || !isfinite(cfg->bandwidth_rad_s) || !isfinite(cfg->period_s) ||
        !(cfg->period_s > 0.0f) || cfg->period_s > 1.0f) {
        return false;
    }
    const float kt = cfg->bandwidth_rad_s * cfg->period_s;
    return kt > 0.0f && kt <= 0.5f * 3.14159265f;
}

/* b = 1 - exp(-k T) without cancellation for small k T. */
static float coef_b(const dfilt_cfg_t *cfg)
{
    return -expm1f(-cfg->bandwidth_rad_s * cfg->period_s);
}

dfilt_status_t dfilt_f32_init(dfilt_f32_t *self, const dfilt_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return dfilt_status_bad_cfg;
    }
    self->b = coef_b(cfg);
    self->b_ts = self->b / cfg->period_s;
    self->z = 0.0f;
    return dfilt_status_ok;
}

void dfilt_f32_reset(dfilt_f32_t *self, float x0)
{
    self->z = x0;
}

float dfilt_f32_step(dfilt_f32_t *self, float x)
{
    const float d = x - self->z;
    self->z += self->b * d;
    return self->b_ts * d;
}

dfilt_status_t dfilt_q16_16_init(dfilt_q16_16_t *self, const dfilt_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return dfilt_status_bad_cfg;
    }
    const float b = coef_b(cfg);
    const double b_ts = (double)(b / cfg->period_s);
    unsigned sc = 0u;
    if (!fixq_scale_pick(&b_ts, 1u, &sc) || !fixq_gain_at_scale(b_ts, sc, &self->b_ts_s)) {
        return dfilt_status_bad_cfg;
    }
    self->s = (uint8_t)sc;
    self->b_q31 = (int32_t)floor(ldexp((double)b, 31) + 0.5); /* b < 0.8: below 2^31 */
    self->z_q17_47 = 0;
    return dfilt_status_ok;
}

void dfilt_q16_16_reset(dfilt_q16_16_t *self, q16_16_t x0_q16_16)
{
    self->z_q17_47 = q17_47_from_q16_16(x0_q16_16);
}

int64_t dfilt_q16_16_step_scaled(dfilt_q16_16_t *self, q16_16_t x_q16_16, bool *sat)
{
    /* |x 2^31| <= 2^62 and |z| <= Z_LIM: the difference is exact, below 2^63 */
    int64_t d = q17_47_from_q16_16(x_q16_16) - self->z_q17_47;
    if (d > Z_LIM || d < -Z_LIM) {
        *sat = true;
        d = (d > Z_LIM) ? Z_LIM : -Z_LIM;
    }
    /* |d| <= 2^62: each product is below |d| in magnitude (b < 1), so z + dz lies between z and
     * z + d (no overflow), and z stays within +-Z_LIM without a clamp: unclamped, z + d = x 2^31
     * (|.| <= 2^62); with d clamped to +Z_LIM (x 2^31 - z > Z_LIM, so z < x 2^31 - Z_LIM <= 0),
     * z + d lies in (-Z_LIM, x 2^31); likewise for -Z_LIM. */
    self->z_q17_47 += fixq_mul_s64_q31(d, self->b_q31);
    return fixq_mul_s64_q31(d, self->b_ts_s);
}
