/* pid (fixed-point twin): see pid.h for the contract and the control law.
 *
 * Same difference equations as pid_f32.c, in Q17.47 (int64):
 *   u[k] = kp e[k] + I[k] - kd ((1 - a)/Ts)(y[k] - z[k]), clamped, rounded once to Q16.16;
 *   I[k+1] = I[k] + (ki Ts) e[k]  (ZOH of ki/s; textbook PI K(1+sT)/s with kp = KT, ki = K);
 *   z[k+1] = z[k] + (1 - exp(-Ts/Tf))(y[k] - z[k]).
 * Q16.16 inputs are exact in Q17.47, and the difference of two of them fits, so only the gain
 * products round (<= 0.5 LSB of Q17.47 each) and only out-of-range gains x signals saturate. */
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

static int64_t neg64_sat(int64_t v)
{
    return (v == INT64_MIN) ? INT64_MAX : -v;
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
    /* Derived constants in float, exactly as the float twin, then converted exactly. */
    const float one_m_a = (cfg->kd > 0.0f) ? -expm1f(-cfg->ts_s / cfg->tf_s) : 0.0f;
    const float kd_b_ts = (cfg->kd > 0.0f) ? cfg->kd * one_m_a / cfg->ts_s : 0.0f;
    if (!fixq_gain_from_f32(cfg->kp, &self->kp) ||
        !fixq_gain_from_f32(cfg->ki * cfg->ts_s, &self->ki_ts) ||
        !fixq_gain_from_f32(kd_b_ts, &self->kd_b_ts) || !fixq_gain_from_f32(one_m_a, &self->one_m_a)) {
        return pid_status_bad_gain;
    }
    self->u_min_q17_47 = q17_47_from_q16_16(lo);
    self->u_max_q17_47 = q17_47_from_q16_16(hi);
    self->anti_windup = cfg->anti_windup;
    self->has_d = cfg->kd > 0.0f;
    self->err.sat_output = 0u;
    self->err.sat_integral = 0u;
    self->err.sat_arith = 0u;
    self->err.bad_input = 0u;
    pid_q16_16_reset(self, 0, 0, 0);
    return pid_status_ok;
}

void pid_q16_16_reset(pid_q16_16_t *self, q16_16_t u0, q16_16_t sp0, q16_16_t y0)
{
    bool sat = false;
    const int64_t u = clamp64(q17_47_from_q16_16(u0), self->u_min_q17_47, self->u_max_q17_47);
    const int64_t e = q17_47_from_q16_16(sp0) - q17_47_from_q16_16(y0);
    const int64_t p = q17_47_mul_gain_sat_flag(e, self->kp, &sat);
    /* Next output = kp e0 + I + 0 = u0. */
    const int64_t i = fixq_add_s64_sat_flag(u, neg64_sat(p), &sat);
    self->integ_q17_47 = clamp64(i, self->u_min_q17_47, self->u_max_q17_47);
    self->z_q17_47 = q17_47_from_q16_16(y0);
    if (sat) {
        count(&self->err.sat_arith);
    }
}

/* Shared by pid_q16_16_step (ff = 0, adding 0 is exact: the same result bit for bit) and
 * pid_q16_16_step_ff. */
static q16_16_t step_impl(pid_q16_16_t *self, q16_16_t sp, q16_16_t y, q16_16_t ff)
{
    bool sat = false;
    const int64_t y47 = q17_47_from_q16_16(y);
    const int64_t e = q17_47_from_q16_16(sp) - y47; /* exact, |e| < 2^63 */
    const int64_t dy = y47 - self->z_q17_47;        /* exact, |z| <= 2^62 */
    const int64_t p = q17_47_mul_gain_sat_flag(e, self->kp, &sat);
    const int64_t d = q17_47_mul_gain_sat_flag(dy, self->kd_b_ts, &sat);
    const int64_t u_pid =
        fixq_add_s64_sat_flag(fixq_add_s64_sat_flag(p, self->integ_q17_47, &sat), neg64_sat(d), &sat);
    /* The clamp and the conditional integration act on the sum PID + ff. */
    const int64_t u_raw = fixq_add_s64_sat_flag(u_pid, q17_47_from_q16_16(ff), &sat);
    const int64_t lo = self->u_min_q17_47, hi = self->u_max_q17_47;
    if (u_raw > hi || u_raw < lo) {
        count(&self->err.sat_output);
    }
    /* Conditional integration: do not integrate further into the saturated side. */
    const bool stop = self->anti_windup && ((u_raw > hi && e > 0) || (u_raw < lo && e < 0));
    if (stop) {
        count(&self->err.sat_integral);
    } else {
        const int64_t inc = q17_47_mul_gain_sat_flag(e, self->ki_ts, &sat);
        const int64_t i_next = fixq_add_s64_sat_flag(self->integ_q17_47, inc, &sat);
        if (self->anti_windup && (i_next > hi || i_next < lo)) {
            count(&self->err.sat_integral);
            self->integ_q17_47 = clamp64(i_next, lo, hi);
        } else {
            self->integ_q17_47 = i_next;
        }
    }
    if (self->has_d) {
        const int64_t dz = q17_47_mul_gain_sat_flag(dy, self->one_m_a, &sat);
        self->z_q17_47 = clamp64(fixq_add_s64_sat_flag(self->z_q17_47, dz, &sat), -Z_LIM, Z_LIM);
    }
    if (sat) {
        count(&self->err.sat_arith);
    }
    return q16_16_from_q17_47_sat(clamp64(u_raw, lo, hi));
}

q16_16_t pid_q16_16_step(pid_q16_16_t *self, q16_16_t sp, q16_16_t y)
{
    return step_impl(self, sp, y, 0);
}

q16_16_t pid_q16_16_step_ff(pid_q16_16_t *self, q16_16_t sp, q16_16_t y, q16_16_t ff)
{
    return step_impl(self, sp, y, ff);
}
