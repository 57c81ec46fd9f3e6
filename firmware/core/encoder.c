/* Absolute encoder block. See encoder.h for the contract. */
#include "firmware/core/encoder.h"

#include <math.h>
#include <stddef.h>

#include "firmware/core/gray.h"

static bool cfg_ok(const enc_abs_cfg_t *cfg)
{
    if (cfg == NULL || cfg->width_bits < 2u || cfg->width_bits > 32u) {
        return false;
    }
    const uint32_t mask = gray_mask_u32(cfg->width_bits);
    const uint32_t half = (uint32_t)(UINT32_C(1) << (cfg->width_bits - 1u));
    return cfg->offset_counts <= mask && (cfg->direction == 1 || cfg->direction == -1) &&
           isfinite(cfg->gear_ratio) && cfg->gear_ratio >= 1.0e-3f && cfg->gear_ratio <= 1.0e5f &&
           cfg->max_step_counts >= 1u && cfg->max_step_counts < half;
}

static void core_init(enc_abs_core_t *s, const enc_abs_cfg_t *cfg)
{
    s->cfg = *cfg;
    s->mask = gray_mask_u32(cfg->width_bits);
    s->last_counts = 0u;
    s->turns = 0;
    s->start_turns = 0;
    s->have_sample = false;
    s->fault = false;
    s->err.jump = 0u;
    s->err.turn_sat = 0u;
    s->err.out_sat = 0u;
}

static void core_reset(enc_abs_core_t *s, int32_t turns)
{
    s->start_turns = turns;
    s->have_sample = false;
    s->fault = false;
}

/* Unwrapping on unsigned circular distances (no signed arithmetic): with max_step < 2^(w-1) the
 * forward distance d and the backward distance 2^w - d cannot both be <= max_step unless d = 0,
 * so a plausible sample has one unambiguous direction. A forward move that lands on a smaller c
 * crossed 2^w - 1 -> 0 (turn + 1); a backward move that lands on a larger c crossed 0 -> 2^w - 1.
 * Returns true when the sample was accepted. */
static bool core_step(enc_abs_core_t *s, uint32_t raw_gray)
{
    const uint32_t c = (gray_to_bin_u32(raw_gray, s->cfg.width_bits) - s->cfg.offset_counts) &
                       s->mask;
    if (!s->have_sample) {
        s->last_counts = c;
        s->turns = s->start_turns;
        s->have_sample = true;
        return true;
    }
    const uint32_t fwd = (c - s->last_counts) & s->mask;
    const uint32_t back = (s->last_counts - c) & s->mask;
    int32_t turns = s->turns;
    if (fwd <= s->cfg.max_step_counts) {
        if (c < s->last_counts) {
            if (turns == INT32_MAX) {
                s->err.turn_sat++;
                return false;
            }
            turns++;
        }
    } else if (back <= s->cfg.max_step_counts) {
        if (c > s->last_counts) {
            if (turns == INT32_MIN) {
                s->err.turn_sat++;
                return false;
            }
            turns--;
        }
    } else {
        s->err.jump++;
        s->fault = true;
        return false;
    }
    s->turns = turns;
    s->last_counts = c;
    return true;
}

/* ----------------------------------------------------------------- float */
enc_status_t enc_abs_f32_init(enc_abs_f32_t *self, const enc_abs_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return enc_status_bad_cfg;
    }
    core_init(&self->core, cfg);
    self->turn_per_count = ldexpf(1.0f, -(int)cfg->width_bits);
    self->rad_per_turn = (float)cfg->direction * (6.28318530717958648f / cfg->gear_ratio);
    self->angle_rad = 0.0f;
    return enc_status_ok;
}

void enc_abs_f32_reset(enc_abs_f32_t *self, int32_t turns)
{
    core_reset(&self->core, turns);
}

float enc_abs_f32_step(enc_abs_f32_t *self, uint32_t raw_gray)
{
    if (core_step(&self->core, raw_gray)) {
        const float turns =
            (float)self->core.turns + (float)self->core.last_counts * self->turn_per_count;
        self->angle_rad = turns * self->rad_per_turn;
    }
    return self->angle_rad;
}

/* ----------------------------------------------------------------- Q16.16 */
/* The turn range of the one-multiply path (encoder.h): N = the largest |total| with
 * |total count_s| + half_s < 2^(31+s) (then floor((total count_s + half_s) 2^-s) is in the int32
 * range for either sign), capped at 2^31 - 1; turns qualifies when turns 2^w and turns 2^w +
 * 2^w - 1 both lie in [-N, N]. Integer arithmetic: 2^(31+s) <= 2^61. */
static void set_fast_turns(enc_abs_q16_16_t *self, unsigned w)
{
    const uint64_t k = (self->count_s < 0) ? (uint64_t)(-(int64_t)self->count_s)
                                          : (uint64_t)self->count_s;
    uint64_t n = ((UINT64_C(1) << (31u + self->s)) - (uint64_t)self->half_s - 1u) / k;
    const uint64_t span = UINT64_C(1) << w; /* w <= 32 */
    if (n > (uint64_t)INT32_MAX) {
        n = (uint64_t)INT32_MAX;
    }
    if (n + 1u >= span) {
        self->fast_turns_lo = -(int32_t)(n / span);
        self->fast_turns_hi = (int32_t)((n + 1u - span) / span);
    }
}

enc_status_t enc_abs_q16_16_init(enc_abs_q16_16_t *self, const enc_abs_cfg_t *cfg)
{
    if (self == NULL || !cfg_ok(cfg)) {
        return enc_status_bad_cfg;
    }
    const double g = (double)cfg->direction * 6.283185307179586477 / (double)cfg->gear_ratio *
                     ldexp(1.0, 16 - (int)cfg->width_bits);
    if (!fixq_gain_from_f64(g, &self->q16_per_count)) {
        return enc_status_bad_cfg;
    }
    unsigned sc = 0u;
    self->count_s = 0;
    self->s = 0u;
    self->total_lim = 0;
    self->half_s = 0;
    self->fast_turns_lo = 1;
    self->fast_turns_hi = 0;
    if (fabs(g) >= 0.5 && fixq_scale_pick(&g, 1u, &sc) && fixq_gain_at_scale(g, sc, &self->count_s)) {
        /* |count_s| >= 2^29: the limit is below 2^(2+s) <= 2^32 */
        self->s = (uint8_t)sc;
        self->total_lim = (int64_t)floor(ldexp(1.0, 31 + (int)sc) / fabs((double)self->count_s)) + 1;
        self->half_s = (int32_t)(UINT32_C(1) << (sc - 1u)); /* sc >= FIXQ_SCALE_MIN = 1 */
        set_fast_turns(self, cfg->width_bits);
    }
    core_init(&self->core, cfg);
    self->angle_rad_q16_16 = 0;
    return enc_status_ok;
}

void enc_abs_q16_16_reset(enc_abs_q16_16_t *self, int32_t turns)
{
    core_reset(&self->core, turns);
}

q16_16_t enc_abs_q16_16_step(enc_abs_q16_16_t *self, uint32_t raw_gray)
{
    if (!core_step(&self->core, raw_gray)) {
        return self->angle_rad_q16_16;
    }
    const int32_t turns = self->core.turns;
    q16_16_t a;
    if (turns >= self->fast_turns_lo && turns <= self->fast_turns_hi) {
        /* encoder.h: here |total| <= N < 2^31 (so w <= 31 and the modulo-2^32 sum is total) and
         * |total count_s + half_s| < 2^(31+s): exact, no saturation */
        const int32_t total = fixq_s32_from_u32(((uint32_t)turns << self->core.cfg.width_bits) +
                                                self->core.last_counts);
        a = fixq_asr_s64_to_s32((int64_t)total * self->count_s + self->half_s, self->s);
    } else {
        /* total = turns 2^w + c: |turns| < 2^31, 2^w <= 2^32, so |total| < 2^63. */
        const int64_t total = (int64_t)turns * (int64_t)(UINT64_C(1) << self->core.cfg.width_bits) +
                              (int64_t)self->core.last_counts;
        bool sat = false;
        if (self->count_s != 0) {
            /* encoder.h: within total_lim the product is below 2^62; beyond, it saturates */
            if (total > self->total_lim || total < -self->total_lim) {
                sat = true;
                a = ((total > 0) == (self->count_s > 0)) ? Q16_16_MAX : Q16_16_MIN;
            } else {
                a = q16_16_from_scaled_sat_flag(total * self->count_s, self->s, &sat);
            }
        } else {
            /* the integer total times k in LSB, formed in 96 bits and rounded once by fixq */
            const int64_t p = q17_47_mul_gain_sat(total, self->q16_per_count);
            sat = p > (int64_t)Q16_16_MAX || p < (int64_t)Q16_16_MIN;
            a = (p > (int64_t)Q16_16_MAX) ? Q16_16_MAX : ((p < (int64_t)Q16_16_MIN) ? Q16_16_MIN : (q16_16_t)p);
        }
        if (sat) {
            self->core.err.out_sat++;
        }
    }
    self->angle_rad_q16_16 = a;
    return a;
}
