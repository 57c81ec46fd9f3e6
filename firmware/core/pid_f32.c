/* pid (float twin): see pid.h for the contract and the control law.
 *
 * Control law (pid.h): u[k] = kp e[k] + I[k] - kd ((1 - a)/Ts)(y[k] - z[k]), clamped;
 *   I[k+1] = I[k] + ki Ts e[k] (ZOH of ki/s; textbook PI K(1+sT)/s with kp = KT, ki = K),
 *   z[k+1] = z[k] + (1 - a)(y[k] - z[k]), a = exp(-Ts/Tf) (z: ZOH low-pass of y; D is
 *   -kd (z[k+1] - z[k])/Ts, unit low-frequency gain of -kd s/(1+sTf)). */
#include "firmware/core/pid.h"

#include <math.h>
#include <stddef.h>

static void count(uint32_t *c)
{
    if (*c < UINT32_MAX) {
        (*c)++;
    }
}

static float clampf(float v, float lo, float hi)
{
    return (v > hi) ? hi : ((v < lo) ? lo : v);
}

pid_status_t pid_cfg_check(const pid_cfg_t *cfg)
{
    if (cfg == NULL) {
        return pid_status_null;
    }
    if (!isfinite(cfg->ts_s) || !(cfg->ts_s > 0.0f)) {
        return pid_status_bad_ts;
    }
    if (!isfinite(cfg->kp) || !isfinite(cfg->ki) || !isfinite(cfg->kd) || cfg->kp < 0.0f ||
        cfg->ki < 0.0f || cfg->kd < 0.0f) {
        return pid_status_bad_gain;
    }
    if (cfg->kd > 0.0f && (!isfinite(cfg->tf_s) || !(cfg->tf_s > 0.0f))) {
        return pid_status_bad_filter;
    }
    if (!isfinite(cfg->u_min) || !isfinite(cfg->u_max) || !(cfg->u_min < cfg->u_max)) {
        return pid_status_bad_limits;
    }
    return pid_status_ok;
}

pid_status_t pid_cfg_textbook_pi(pid_cfg_t *cfg, float k, float t_s, float ts_s, float u_min,
                                 float u_max)
{
    if (cfg == NULL) {
        return pid_status_null;
    }
    if (!isfinite(k) || !isfinite(t_s) || k < 0.0f || t_s < 0.0f) {
        return pid_status_bad_gain;
    }
    cfg->kp = k * t_s;
    cfg->ki = k;
    cfg->kd = 0.0f;
    cfg->tf_s = 0.0f;
    cfg->ts_s = ts_s;
    cfg->u_min = u_min;
    cfg->u_max = u_max;
    cfg->anti_windup = true;
    return pid_cfg_check(cfg);
}

pid_status_t pid_f32_init(pid_f32_t *self, const pid_cfg_t *cfg)
{
    if (self == NULL) {
        return pid_status_null;
    }
    const pid_status_t st = pid_cfg_check(cfg);
    if (st != pid_status_ok) {
        return st;
    }
    self->cfg = *cfg;
    self->ki_ts = cfg->ki * cfg->ts_s;
    if (cfg->kd > 0.0f) {
        self->one_m_a = -expm1f(-cfg->ts_s / cfg->tf_s);
        self->kd_b_ts = cfg->kd * self->one_m_a / cfg->ts_s;
    } else {
        self->kd_b_ts = 0.0f;
        self->one_m_a = 0.0f;
    }
    self->err.sat_output = 0u;
    self->err.sat_integral = 0u;
    self->err.sat_arith = 0u;
    self->err.bad_input = 0u;
    pid_f32_reset(self, 0.0f, 0.0f, 0.0f);
    return pid_status_ok;
}

void pid_f32_reset(pid_f32_t *self, float u0, float sp0, float y0)
{
    if (!isfinite(u0) || !isfinite(sp0) || !isfinite(y0)) {
        count(&self->err.bad_input);
        u0 = isfinite(u0) ? u0 : 0.0f;
        sp0 = isfinite(sp0) ? sp0 : 0.0f;
        y0 = isfinite(y0) ? y0 : 0.0f;
    }
    const pid_cfg_t *c = &self->cfg;
    u0 = clampf(u0, c->u_min, c->u_max);
    /* Next output = kp e0 + I + 0 = u0. */
    self->integ = clampf(u0 - c->kp * (sp0 - y0), c->u_min, c->u_max);
    self->z = y0;
    self->u_last = u0;
}

/* Shared by pid_f32_step (ff = -0.0f, the identity of IEEE addition: x + -0.0f is x bit for bit,
 * also for x = +0.0f and -0.0f, so pid_f32_step is unchanged by the feedforward input) and
 * pid_f32_step_ff. */
static float step_impl(pid_f32_t *self, float sp, float y, float ff)
{
    if (!isfinite(sp) || !isfinite(y) || !isfinite(ff)) {
        count(&self->err.bad_input);
        return self->u_last;
    }
    const pid_cfg_t *c = &self->cfg;
    const float e = sp - y;
    const float dy = y - self->z;
    const float u_raw = (c->kp * e + self->integ - self->kd_b_ts * dy) + ff;
    const float u = clampf(u_raw, c->u_min, c->u_max);
    if (u_raw > c->u_max || u_raw < c->u_min) {
        count(&self->err.sat_output);
    }
    /* Conditional integration on the clamped sum (PID + ff): do not integrate further into the
     * saturated side. */
    const bool stop = c->anti_windup && ((u_raw > c->u_max && e > 0.0f) ||
                                         (u_raw < c->u_min && e < 0.0f));
    if (stop) {
        count(&self->err.sat_integral);
    } else {
        const float i_next = self->integ + self->ki_ts * e;
        if (c->anti_windup && (i_next > c->u_max || i_next < c->u_min)) {
            count(&self->err.sat_integral);
            self->integ = clampf(i_next, c->u_min, c->u_max);
        } else {
            self->integ = i_next;
        }
    }
    self->z += self->one_m_a * dy;
    self->u_last = u;
    return u;
}

float pid_f32_step(pid_f32_t *self, float sp, float y)
{
    return step_impl(self, sp, y, -0.0f);
}

float pid_f32_step_ff(pid_f32_t *self, float sp, float y, float ff)
{
    return step_impl(self, sp, y, ff);
}
