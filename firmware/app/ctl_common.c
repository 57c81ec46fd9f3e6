/* Helpers shared by the law files (ctl_common.h): the saturating counter and the joint servo
 * block's PI set-up, restart and steps (float and Q16.16). */
#include "firmware/app/ctl_common.h"

#include <math.h>

#include "firmware/app/app.h"

void app_count(uint32_t *c)
{
    if (*c < UINT32_MAX) {
        *c += 1u;
    }
}

#if APP_LAWS_SERVO
app_status_t app_pi_init(app_t *self, unsigned j, float k, float t_s)
{
    const float lim = self->cfg.servo[j].u_max;
    pid_cfg_t c;
    if (pid_cfg_textbook_pi(&c, k, t_s, APP_TS_S, -lim, lim) != pid_status_ok) {
        return app_err_gain;
    }
#if APP_LAWS_F32
    const pid_status_t st = (self->cfg.arith == app_arith_q16_16)
                                ? pid_q16_16_init(&self->cs.q[j].pi, &c)
                                : pid_f32_init(&self->cs.f[j].pi, &c);
#else
    const pid_status_t st = pid_q16_16_init(&self->cs.q[j].pi, &c);
#endif
    return (st == pid_status_ok) ? app_ok : app_err_gain;
}

void app_servo_reset(app_t *self)
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
#if APP_LAWS_F32
        if (self->cfg.arith != app_arith_q16_16) {
            const float w = self->mon.qd_rad_s[j] * self->cfg.servo[j].gear;
            pid_f32_reset(&self->cs.f[j].pi, 0.0f, 0.0f, 0.0f);
            dfilt_f32_reset(&self->cs.f[j].acc, w);
            continue;
        }
#endif
        pid_q16_16_reset(&self->cs.q[j].pi, 0, 0, 0);
        dfilt_q16_16_reset(&self->cs.q[j].acc, self->sense[j].thd_q16_16);
    }
}

#if APP_LAWS_F32
float app_pi_f32_step(app_t *self, unsigned j, float e, float ff)
{
    if (!isfinite(e) || !isfinite(ff)) {
        return NAN; /* the block would hold its output; the app wants the fault latched */
    }
    pid_f32_t *pi = &self->cs.f[j].pi;
    const uint32_t n_out = pi->err.sat_output, n_int = pi->err.sat_integral;
    const float u = pid_f32_step_ff(pi, e, 0.0f, ff);
    if (pi->err.sat_output != n_out) {
        app_count(&self->err.u_sat);
    }
    if (pi->err.sat_integral != n_int) {
        app_count(&self->err.integ_hold);
    }
    return u;
}
#endif

#if APP_LAWS_Q16_16
q16_16_t app_pi_q16_16_step(app_t *self, unsigned j, q16_16_t e, q16_16_t ff)
{
    pid_q16_16_t *pi = &self->cs.q[j].pi;
    const uint32_t n_out = pi->err.sat_output, n_int = pi->err.sat_integral,
                   n_ar = pi->err.sat_arith;
    const q16_16_t u = pid_q16_16_step_ff(pi, e, 0, ff);
    /* all three read before any count (app_count cannot change them): one test when none moved */
    const int d_out = pi->err.sat_output != n_out, d_int = pi->err.sat_integral != n_int,
              d_ar = pi->err.sat_arith != n_ar;
    if ((d_out | d_int | d_ar) != 0) {
        if (d_out) {
            app_count(&self->err.u_sat);
        }
        if (d_int) {
            app_count(&self->err.integ_hold);
        }
        if (d_ar) {
            app_count(&self->err.q_overflow);
        }
    }
    return u;
}
#endif
#endif /* APP_LAWS_SERVO */

#if APP_LAWS_ARM
void app_arm_op_torque(app_t *self, const arm2_trig_f32_t *trig, const arm2_mat2_f32_t *j,
                       const float jdqd[2], const float a[2], const float fv[2],
                       const float h_e[2], float u[APP_N_JOINTS])
{
    const float *qd = self->mon.qd_rad_s;
    const float det = j->m[0][0] * j->m[1][1] - j->m[0][1] * j->m[1][0];
    float y[2] = {0.0f, 0.0f};
    if (fabsf(det) >= 1e-6f) {
        const float r0 = a[0] - jdqd[0];
        const float r1 = a[1] - jdqd[1];
        y[0] = (j->m[1][1] * r0 - j->m[0][1] * r1) / det;
        y[1] = (-j->m[1][0] * r0 + j->m[0][0] * r1) / det;
    } else {
        app_count(&self->err.u_sat);
    }
    arm2_mat2_f32_t b;
    arm2_mat2_f32_t cm;
    float g[2];
    arm2_inertia_trig_f32(&self->cs.arm, trig, &b);
    arm2_coriolis_trig_f32(&self->cs.arm, trig, qd, &cm);
    arm2_gravity_trig_f32(&self->cs.arm, trig, g);
    for (unsigned i = 0; i < 2u; ++i) {
        u[i] = b.m[i][0] * y[0] + b.m[i][1] * y[1] + cm.m[i][0] * qd[0] + cm.m[i][1] * qd[1] +
               fv[i] * qd[i] + g[i] + j->m[0][i] * h_e[0] + j->m[1][i] * h_e[1];
    }
}
#endif
