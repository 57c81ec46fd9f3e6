/* The application's sensing of one joint (sense.h): the encoder and velocity blocks of
 * firmware/core do the work; this layer adds the float offset, the start-up turn selection, the
 * velocity source and the cross-check, and reports what the caller latches. */
#include "firmware/app/sense.h"

#include <math.h>

#define TWO_PI_F 6.28318530718f

#if APP_LAWS_Q16_16
static app_status_t sense_init_q(app_sense_t *s, const app_enc_cfg_t *e, float q_i_rad,
                                 float gear, float rad_per_count);
#endif

app_status_t sense_init(app_sense_t *s, const app_enc_cfg_t *e, float q_i_rad, float gear,
                        int fixed)
{
#if APP_LAWS_F32
    const enc_abs_cfg_t ec = {e->bits, 0u, e->dir, e->gear_enc, e->max_jump_counts};
    if (enc_abs_f32_init(&s->enc, &ec) != enc_status_ok) {
        return app_err_encoder;
    }
    s->q_offset_rad = (float)e->dir * e->offset_rad / e->gear_enc;
    s->q_i_rad = q_i_rad;
#endif
    /* One count of the velocity source, rad of joint (signed by the counting direction). */
    const float rad_per_count =
        (e->vel_source == app_vel_incremental)
            ? (float)e->incr_dir * TWO_PI_F / (e->incr_cpr * e->incr_gear)
            : (float)e->dir * TWO_PI_F / (ldexpf(1.0f, (int)e->bits) * e->gear_enc);
#if APP_LAWS_F32
    const velest_diff_cfg_t vc = {APP_TS_S, rad_per_count, e->vel_filter_rad_s};
    if (velest_diff_f32_init(&s->vel, &vc) != velest_status_ok) {
        return app_err_encoder;
    }
#endif
    /* Cross-check bound (sense.h, app_enc_cfg_t): 4 absolute LSB + 2 incremental LSB unless
     * configured. */
    const float abs_lsb = TWO_PI_F / (ldexpf(1.0f, (int)e->bits) * e->gear_enc);
    const float incr_lsb = TWO_PI_F / (e->incr_cpr * e->incr_gear);
    s->xcheck_on = (uint8_t)(e->xcheck == app_xcheck_on ||
                             (e->xcheck == app_xcheck_auto && e->vel_source == app_vel_incremental));
    s->xcheck_m = e->xcheck_periods > 0u ? e->xcheck_periods : 3u;
    s->xcheck_tol_rad = e->xcheck_tol_rad > 0.0f ? e->xcheck_tol_rad : 4.0f * abs_lsb + 2.0f * incr_lsb;
#if APP_LAWS_F32
    s->xcheck_rad_count = (float)e->incr_dir * incr_lsb;
#endif
    s->started = 0u;
#if APP_LAWS_Q16_16
    if (fixed) {
        return sense_init_q(s, e, q_i_rad, gear, rad_per_count);
    }
#endif
#if APP_LAWS_F32
    (void)gear;
    return app_ok;
#else
    return fixed ? app_ok : app_err_arith; /* not reached with fixed != 0 */
#endif
}

#if APP_LAWS_Q16_16
/* Q16.16 twin of the sensing (fixed): the same blocks' Q16.16 twins, scaled once at init
 * (double, init-time only) so that the 1 kHz path is integer from the encoder words to
 * theta = gear q and thetadot. Returns app_err_arith if a scale leaves its fixed-point range
 * (theta offset or tolerance beyond Q16.16, block gear_ratio gear_enc / gear outside
 * [1e-3, 1e5], one incremental count beyond 2^31 LSB of theta): never for the scenario files. */
static app_status_t sense_init_q(app_sense_t *s, const app_enc_cfg_t *e, float q_i_rad,
                                 float gear, float rad_per_count)
{
    const enc_abs_cfg_t ec = {e->bits, 0u, e->dir, e->gear_enc / gear, e->max_jump_counts};
    const velest_diff_cfg_t vc = {APP_TS_S, rad_per_count * gear, e->vel_filter_rad_s};
    if (enc_abs_q16_16_init(&s->enc_q, &ec) != enc_status_ok ||
        velest_diff_q16_16_init(&s->vel_q, &vc) != velest_status_ok) {
        return app_err_arith;
    }
    const double two_pi = 6.283185307179586477;
    const double lsb = 65536.0; /* Q16.16 LSB per rad */
    const double th_off = (double)gear * (double)e->dir * (double)e->offset_rad /
                          (double)e->gear_enc * lsb;
    const double tol = (double)s->xcheck_tol_rad * (double)gear * lsb;
    if (!(fabs(th_off) < 2147483647.0) || !(tol < 2147483647.0)) {
        return app_err_arith;
    }
    s->th_offset_q16_16 = (q16_16_t)floor(th_off + 0.5);
    s->xcheck_tol_q16_16 = (int64_t)floor(tol + 0.5);
    /* Start turn (sense_step_q16_16): the encoder position nearest q_i, in counts of the encoder
     * (turns 2^bits + c): dir (q_i + q_offset) 2^bits gear_enc / (2 pi), with dir q_offset
     * gear_enc = offset_rad. |q_i| <= 1e3, gear_enc <= 1e4: |N| < 2^37. */
    s->start_counts = (int64_t)floor(((double)e->dir * (double)q_i_rad *
                                          (double)e->gear_enc +
                                      (double)e->offset_rad) *
                                         ldexp(1.0, (int)e->bits) / two_pi +
                                     0.5);
    s->xcheck_th_count = (fixq_gain_t){0, 0};
    if (s->xcheck_on != 0u &&
        !fixq_gain_from_f64((double)e->incr_dir * two_pi /
                                ((double)e->incr_cpr * (double)e->incr_gear) * (double)gear * lsb,
                            &s->xcheck_th_count)) {
        return app_err_arith;
    }
    return app_ok;
}
#endif

/* b - a modulo 2^32 as a signed distance (no implementation-defined conversion). */
static int64_t word_delta(uint32_t b, uint32_t a)
{
    const uint32_t d = b - a;
    return (d <= (uint32_t)INT32_MAX) ? (int64_t)d : (int64_t)d - 4294967296LL;
}

/* M consecutive periods beyond tol: SENSE_EV_XCHECK (sense.h, app_xcheck_t). */
static unsigned xcheck_judge(app_sense_t *s, int beyond)
{
    if (beyond) {
        if (s->xcheck_run < UINT32_MAX) {
            s->xcheck_run++;
        }
        return (s->xcheck_run >= s->xcheck_m) ? SENSE_EV_XCHECK : 0u;
    }
    s->xcheck_run = 0u;
    return 0u;
}

/* Counter word of the velocity source: the incremental counter, or the unwrapped absolute count
 * turns * 2^bits + c modulo 2^32 (unsigned arithmetic: wraps, the block differences modulo 2^32). */
static uint32_t vel_counts_core(const app_enc_cfg_t *e, const enc_abs_core_t *c, uint32_t incr)
{
    if (e->vel_source == app_vel_incremental) {
        return incr;
    }
    return ((uint32_t)c->turns << e->bits) + c->last_counts;
}

void sense_restart(app_sense_t *s)
{
    /* The blocks keep their configuration (and their never-cleared counters); the first
     * sample after this restarts them (sense_step_*). */
    s->started = 0u;
#if APP_LAWS_F32
    s->q_rad = 0.0f;
    s->qd_rad_s = 0.0f;
#endif
#if APP_LAWS_Q16_16
    s->th_q16_16 = 0;
    s->thd_q16_16 = 0;
#endif
}

#if APP_LAWS_F32
/* Encoder cross-check of one accepted sample (sense.h, app_xcheck_t). start: the first sample. */
static unsigned xcheck_joint(app_sense_t *s, uint32_t w, int start)
{
    if (start) {
        s->xcheck_q0_rad = s->q_rad;
        s->xcheck_last = w;
        s->xcheck_counts = 0;
        s->xcheck_run = 0u;
        s->xcheck_e_rad = 0.0f;
        return 0u;
    }
    s->xcheck_counts += word_delta(w, s->xcheck_last); /* |sum| < 2^31 x 2^32 periods: no overflow */
    s->xcheck_last = w;
    const float q_incr = s->xcheck_q0_rad + (float)s->xcheck_counts * s->xcheck_rad_count;
    s->xcheck_e_rad = s->q_rad - q_incr;
    return xcheck_judge(s, !(fabsf(s->xcheck_e_rad) <= s->xcheck_tol_rad)); /* NaN-safe */
}

static unsigned joint_f32(app_sense_t *s, const app_enc_cfg_t *e, uint16_t gray, uint32_t incr,
                          uint32_t n_periods)
{
    if (s->started == 0u) {
        /* First sample: an absolute single-turn encoder cannot tell its turn; choose the encoder
         * turn that puts q nearest to the trajectory start (encoder.h: start turn by _reset). */
        enc_abs_f32_reset(&s->enc, 0);
        const float q1 = enc_abs_f32_step(&s->enc, gray) - s->q_offset_rad;
        float turns = roundf((s->q_i_rad - q1) * e->gear_enc / (TWO_PI_F * (float)e->dir));
        turns = fminf(fmaxf(turns, -1e9f), 1e9f); /* |q_i| <= 1e3 rad, gear <= 1e4: < 2e6 */
        if (turns < -0.5f || turns > 0.5f) {
            enc_abs_f32_reset(&s->enc, (int32_t)turns);
            (void)enc_abs_f32_step(&s->enc, gray);
        }
        s->q_rad = s->enc.angle_rad - s->q_offset_rad;
        velest_diff_f32_reset(&s->vel, vel_counts_core(e, &s->enc.core, incr), 0.0f);
        s->qd_rad_s = velest_diff_f32_step(&s->vel, vel_counts_core(e, &s->enc.core, incr)); /* 0 */
        s->started = 1u;
        return (s->xcheck_on != 0u) ? xcheck_joint(s, incr, 1) : 0u;
    }
    const uint32_t rejected = s->enc.core.err.jump + s->enc.core.err.turn_sat;
    const float angle = enc_abs_f32_step(&s->enc, gray);
    if (s->enc.core.err.jump + s->enc.core.err.turn_sat != rejected) {
        /* Rejected sample (jump beyond max_jump_counts, or turn counter at the int32 limit): the
         * block holds the last good angle; hold the velocity too (its counter reference stays the
         * last good period); the caller latches the fault. */
        return SENSE_EV_REJECT;
    }
    s->q_rad = angle - s->q_offset_rad;
    /* the state is n_periods periods newer than the last one sensed */
    s->qd_rad_s = velest_diff_f32_step_n(&s->vel, vel_counts_core(e, &s->enc.core, incr), n_periods);
    return (s->xcheck_on != 0u) ? xcheck_joint(s, incr, 0) : 0u;
}

unsigned sense_step_f32(app_sense_t *s, const app_enc_cfg_t *e,
                        unsigned n_joints, const wire_state_t *in, uint32_t n_periods)
{
    unsigned ev = 0u;
    for (unsigned j = 0; j < n_joints; ++j) { /* <= APP_MAX_JOINTS: app_init */
        ev |= joint_f32(&s[j], &e[j], in->enc_gray[j], (uint32_t)in->enc_incr_counts[j], n_periods)
              << (SENSE_EV_BITS * j);
    }
    return ev;
}
#endif

#if APP_LAWS_Q16_16
/* Q16.16 cross-check on theta (integer): theta_incr = theta_abs(start) + counts * (theta LSB per
 * count), the product rounded once to Q16.16 (<= 0.5 LSB); |theta_abs - theta_incr| > tol, with
 * tol = xcheck_tol_rad gear in Q16.16, is the float path's test on q scaled by the gear.
 * Saturation (a count sum of > 2^31 LSB, i.e. an absurd disagreement) only makes |e| larger. */
static unsigned xcheck_joint_q(app_sense_t *s, uint32_t w, int start)
{
    if (start) {
        s->xcheck_th0_q16_16 = s->th_q16_16;
        s->xcheck_last = w;
        s->xcheck_counts = 0;
        s->xcheck_run = 0u;
        s->xcheck_e_q16_16 = 0;
        return 0u;
    }
    s->xcheck_counts += word_delta(w, s->xcheck_last); /* as the float path: no overflow */
    s->xcheck_last = w;
    const int64_t n = s->xcheck_counts;
    const int32_t n32 = fixq_s32_from_u32((uint32_t)((uint64_t)n & 0xFFFFFFFFu));
    int64_t e;
    if ((int64_t)n32 == n) {
        /* the product below 2^62 (fixq_mul_s32_gain), theta and theta_abs(start) int32: the sum
         * and the difference stay below 2^63, no saturation possible */
        e = (int64_t)s->th_q16_16 -
            ((int64_t)s->xcheck_th0_q16_16 + fixq_mul_s32_gain(n32, s->xcheck_th_count));
    } else {
        const int64_t th_incr = fixq_add_s64_sat((int64_t)s->xcheck_th0_q16_16,
                                                 q17_47_mul_gain_sat(n, s->xcheck_th_count));
        /* th - th_incr, saturating (never negates INT64_MIN). */
        e = fixq_add_s64_sat((int64_t)s->th_q16_16, (th_incr == INT64_MIN) ? INT64_MAX : -th_incr);
    }
    s->xcheck_e_q16_16 = e;
    return xcheck_judge(s, e > s->xcheck_tol_q16_16 || e < -s->xcheck_tol_q16_16);
}

/* round((start_counts - c) / 2^bits), ties away from zero, within +-1e9: the float path's start
 * turn roundf((q_i - q1) gear_enc / (2 pi dir)) in integers. |d| < 2^38, bits in 2..16. */
static int32_t start_turns_q(int64_t start_counts, uint32_t c, unsigned bits)
{
    const int64_t d = start_counts - (int64_t)c;
    const uint64_t m = (d < 0) ? (uint64_t)(-d) : (uint64_t)d;
    uint64_t t = (m + (UINT64_C(1) << (bits - 1u))) >> bits;
    if (t > 1000000000u) {
        t = 1000000000u;
    }
    return (d < 0) ? -(int32_t)t : (int32_t)t;
}

/* theta = block angle - offset; any saturation of the sensing (block output, this subtraction,
 * the velocity block) is reported once per call (SENSE_EV_QSAT). */
static unsigned joint_q16_16(app_sense_t *s, const app_enc_cfg_t *e, uint16_t gray, uint32_t incr,
                             uint32_t n_periods)
{
    const uint32_t n_sat = s->enc_q.core.err.out_sat + s->vel_q.err.sat;
    bool sat = false;
    unsigned ev = 0u;
    if (s->started == 0u) {
        enc_abs_q16_16_reset(&s->enc_q, 0);
        (void)enc_abs_q16_16_step(&s->enc_q, gray);
        const int32_t turns = start_turns_q(s->start_counts, s->enc_q.core.last_counts, e->bits);
        if (turns != 0) {
            enc_abs_q16_16_reset(&s->enc_q, turns);
            (void)enc_abs_q16_16_step(&s->enc_q, gray);
        }
        s->th_q16_16 = fixq_sub_s32_sat(s->enc_q.angle_rad_q16_16, s->th_offset_q16_16, &sat);
        const uint32_t c = vel_counts_core(e, &s->enc_q.core, incr);
        velest_diff_q16_16_reset(&s->vel_q, c, 0);
        s->thd_q16_16 = velest_diff_q16_16_step(&s->vel_q, c); /* 0: d = 0 */
        s->started = 1u;
        if (s->xcheck_on != 0u) {
            ev = xcheck_joint_q(s, incr, 1);
        }
    } else {
        const uint32_t rejected = s->enc_q.core.err.jump + s->enc_q.core.err.turn_sat;
        const q16_16_t angle = enc_abs_q16_16_step(&s->enc_q, gray);
        if (s->enc_q.core.err.jump + s->enc_q.core.err.turn_sat != rejected) {
            /* Rejected sample: hold theta and thetadot (as sense_step_f32). */
            return SENSE_EV_REJECT;
        }
        s->th_q16_16 = (s->th_offset_q16_16 == 0) ? angle
                                                  : fixq_sub_s32_sat(angle, s->th_offset_q16_16, &sat);
        s->thd_q16_16 = velest_diff_q16_16_step_n(&s->vel_q, vel_counts_core(e, &s->enc_q.core, incr),
                                                  n_periods);
        if (s->xcheck_on != 0u) {
            ev = xcheck_joint_q(s, incr, 0);
        }
    }
    if (sat || s->enc_q.core.err.out_sat + s->vel_q.err.sat != n_sat) {
        ev |= SENSE_EV_QSAT;
    }
    return ev;
}

unsigned sense_step_q16_16(app_sense_t *s, const app_enc_cfg_t *e,
                           unsigned n_joints, const wire_state_t *in, uint32_t n_periods)
{
    unsigned ev = 0u;
    for (unsigned j = 0; j < n_joints; ++j) { /* <= APP_MAX_JOINTS: app_init */
        ev |= joint_q16_16(&s[j], &e[j], in->enc_gray[j], (uint32_t)in->enc_incr_counts[j],
                           n_periods)
              << (SENSE_EV_BITS * j);
    }
    return ev;
}
#endif
