/* Problem 8.11 (manual): computed-torque feedforward of the diagonal inertia terms and of gravity
 * (book Fig. 8.19) on top of independent joint servos with position and velocity feedback
 * (Fig. 5.11, velocity PI discretized with a zero-order hold), voltage-controlled arm.
 *
 * Joint j, motor-side servo on theta = k_r q (servo.gear = k_r):
 *   tau_ff,j = (b_jj(q_d) - ff b_nom,j) qdd_d,j + g_j(q_d)            joint side, N m
 *   v_ff,j   = R_a / (k_t G_v) * tau_ff,j / k_r                        V (c_m = k_t i_a, eq. 5.1)
 *   v_j      = clamp(servo_8.5(theta_d, theta, thetadot) + v_ff,j)   (v_ff inside the PI's clamp and
 *                                                                    anti-windup: pid_*_step_ff)
 * b_jj(q) and g_j(q) are the controller's arm estimate (firmware/core/arm2.h, payload included).
 * With the decentralized feedforward of Problem 8.7 on (ff = 1), the servo already supplies
 * T_m/k_m thetaddot_d, i.e. the constant inertia b_nom,j = k_r^2 T_m G_v k_t / (R_a k_m) that
 * T_m was designed with (T_m = R_a I / (k_v k_t), k_m = G_v / k_v, I = b_nom / k_r^2), so only the
 * configuration-dependent remainder b_jj(q_d) - b_nom,j is fed forward; with ff = 0 the whole
 * diagonal term b_jj(q_d) is. */
#include "firmware/app/ctl_ct_ff.h"

#include "firmware/app/app.h"
#include "firmware/app/ctl_common.h"

static app_status_t ct_ff_common_init(app_t *self)
{
    if (arm2_init_f32(&self->cs.arm, &self->cfg.arm) != arm2_ok) {
        return app_err_model;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_motor_cfg_t *m = &self->cfg.motor[j];
        const app_servo_cfg_t *s = &self->cfg.servo[j];
        if (!(m->r_a_ohm > 0.0f && m->r_a_ohm < 1e4f && m->k_t_nm_a > 0.0f && m->k_t_nm_a < 1e3f &&
              m->g_v > 0.0f && m->g_v < 1e3f)) {
            return app_err_model;
        }
        self->cs.ct_ff.b_nom_kgm2[j] = s->gear * s->gear * s->tm_s * m->g_v * m->k_t_nm_a /
                                 (m->r_a_ohm * s->km_rad_v_s);
    }
    /* The 8.5 servo: gain checks and its PI (in the twin of cfg.arith). */
    return app_servo_pos_vel_f32_init(self);
}

static void ct_ff_voltage(app_t *self, float v_ff[APP_N_JOINTS])
{
    arm2_mat2_f32_t b;
    float g_nm[APP_N_JOINTS];
    arm2_inertia_f32(&self->cs.arm, self->mon.q_d_rad, &b);
    arm2_gravity_f32(&self->cs.arm, self->mon.q_d_rad, g_nm);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_motor_cfg_t *m = &self->cfg.motor[j];
        const float b_nom = (self->cfg.ff_decentralized != 0u) ? self->cs.ct_ff.b_nom_kgm2[j] : 0.0f;
        const float tau = (b.m[j][j] - b_nom) * self->mon.qdd_d_rad_s2[j] + g_nm[j];
        v_ff[j] = m->r_a_ohm / (m->k_t_nm_a * m->g_v) * tau / self->cfg.servo[j].gear;
    }
}

static app_status_t ct_ff_init(app_t *self)
{
    return ct_ff_common_init(self);
}

static app_status_t ct_ff_q_init(app_t *self)
{
    const app_status_t st = ct_ff_common_init(self);
    return (st != app_ok) ? st : app_servo_q16_16_init(self);
}

static void ct_ff_step(app_t *self, float u[APP_N_JOINTS])
{
    float v_ff[APP_N_JOINTS];
    ct_ff_voltage(self, v_ff);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        u[j] = app_servo_pos_vel_f32(self, j, v_ff[j]); /* clamp(PI + v_ff) */
    }
}

static void ct_ff_q_step(app_t *self, float u[APP_N_JOINTS])
{
    float v_ff[APP_N_JOINTS];
    ct_ff_voltage(self, v_ff);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        u[j] = app_servo_pos_vel_q16_16(self, j, v_ff[j]);
    }
}

const app_ctl_vtable_t app_ctl_ct_ff_f32 = {ct_ff_init, app_servo_reset, ct_ff_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_ct_ff_q16_16 = {ct_ff_q_init, app_servo_reset, ct_ff_q_step, 0u, NULL};
