/* Independent joint control, float (Siciliano et al., Sect. 8.3; manual Problems 8.4-8.7).
 * Variables of joint j: theta = gear q (rad), theta_d = gear q_d, thetadot = gear qd (rad/s),
 * output v (V). Every PI is the core block pid_f32 (firmware/core/pid.h) configured as the
 * textbook K (1 + s T)/s with a zero-order hold at T_s = 1 ms (pid_cfg_textbook_pi):
 *   u_k = clamp(K T e_k + x_k + ff_k, +/- u_max),  x_(k+1) = x_k + K T_s e_k
 * with conditional integration on the clamped sum (x held when the sum is beyond the clamp and
 * e_k pushes further out) and x itself kept within +/- u_max. */
#include <math.h>

#include "firmware/app/ctl_joint_indep.h"

#include "firmware/app/app.h"
#include "firmware/app/ctl_common.h"

static int controlled(const app_t *self, unsigned j)
{
    return (((unsigned)self->cfg.joint_mask >> j) & 1u) != 0u;
}

/* ------------------------------------------------------------ Problem 8.4 (+8.7)
 * Position feedback with PI (Fig. 5.10), C_P(s) = K_P (1 + s T_P)/s:
 *   e_k = k_TP (theta_d,k - theta_k)
 *   v_k = K_P T_P e_k + x_k + ff (thetadot_d,k + T_m thetaddot_d,k) / k_m
 *   x_(k+1) = x_k + K_P T_s e_k
 * The feedforward is the decentralized compensation of Fig. 8.12 (manual Problem 8.7:
 * Theta'_r = (k_TP + s^2 (1 + s T_m) / (k_m K_P (1 + s T_P))) Theta_d, i.e. (s + T_m s^2)/k_m
 * Theta_d added at the PI output). Closed loop without ff (manual 8.4):
 * W(s) = (1 + s T_P) / (1 + s T_P + s^2 (1 + s T_m) / (k_m K_P k_TP)). */
static app_status_t pos_pi_init(app_t *self)
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_servo_cfg_t *s = &self->cfg.servo[j];
        if (!controlled(self, j)) {
            continue;
        }
        if (!(s->kp > 0.0f) || app_pi_init(self, j, s->kp, s->tp_s) != app_ok) {
            return app_err_gain;
        }
    }
    return app_ok;
}

#if APP_LAWS_F32
static void pos_pi_step(app_t *self, float u[APP_N_JOINTS])
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_servo_cfg_t *s = &self->cfg.servo[j];
        const float g = s->gear;
        const float e = s->k_tp * g * (self->mon.q_d_rad[j] - self->mon.q_rad[j]);
        float ff = 0.0f;
        if (self->cfg.ff_decentralized != 0u) {
            ff = g * (self->mon.qd_d_rad_s[j] + s->tm_s * self->mon.qdd_d_rad_s2[j]) / s->km_rad_v_s;
        }
        u[j] = app_pi_f32_step(self, j, e, ff);
    }
}
#endif

/* ------------------------------------------------------------ Problem 8.5 (+8.7)
 * Position P + velocity PI (Fig. 5.11), C_V(s) = K_V (1 + s T_V)/s, T_V = T_m:
 *   e_v,k = K_P k_TP (theta_d - theta) + k_TV (ff thetadot_d - thetadot) + ff thetaddot_d/(k_m K_V)
 *   v_k = K_V T_V e_v,k + x_k,   x_(k+1) = x_k + K_V T_s e_v,k
 * ff: decentralized feedforward of Fig. 8.13, manual Problem 8.7:
 * Theta'_r = (k_TP + s k_TV/K_P + s^2/(k_m K_P K_V)) Theta_d. Closed loop (manual 8.5):
 * W(s) = (1/k_TP) / (1 + s k_TV/(K_P k_TP) + s^2/(k_m K_P k_TP K_V)). */
#if APP_LAWS_F32
float app_servo_pos_vel_f32(app_t *self, unsigned j, float extra_v)
{
    const app_servo_cfg_t *s = &self->cfg.servo[j];
    const float g = s->gear;
    const float ffk = (self->cfg.ff_decentralized != 0u) ? 1.0f : 0.0f;
    const float ev = s->kp * s->k_tp * g * (self->mon.q_d_rad[j] - self->mon.q_rad[j]) +
                     s->k_tv * g * (ffk * self->mon.qd_d_rad_s[j] - self->mon.qd_rad_s[j]) +
                     ffk * g * self->mon.qdd_d_rad_s2[j] / (s->km_rad_v_s * s->kv);
    return app_pi_f32_step(self, j, ev, extra_v);
}
#endif

app_status_t app_servo_pos_vel_f32_init(app_t *self)
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_servo_cfg_t *s = &self->cfg.servo[j];
        if (!controlled(self, j)) {
            continue;
        }
        if (!(s->kp > 0.0f && s->kv > 0.0f) || app_pi_init(self, j, s->kv, s->tv_s) != app_ok) {
            return app_err_gain;
        }
    }
    return app_ok;
}

#if APP_LAWS_F32
static void pos_vel_step(app_t *self, float u[APP_N_JOINTS])
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        u[j] = app_servo_pos_vel_f32(self, j, 0.0f);
    }
}
#endif

/* ------------------------------------------------------------ Problem 8.6 (+8.7)
 * Position, velocity and acceleration feedback (Fig. 8.6), C_A(s) = K_A (1 + s T_A)/s, T_A = T_m.
 * Acceleration reconstructed from velocity by the first-order filter of Fig. 8.11,
 * A(s) = k_f s / (s + k_f) Thetadot(s), discretized by firmware/core/dfilt.h (pole matched,
 * unit low-frequency gain, the continuous block's k_TA = 1):
 *   a_k = (b/T_s) (thetadot_k - w_k),  w_(k+1) = w_k + b (thetadot_k - w_k),  b = 1 - exp(-k_f T_s)
 *   e_a,k = K_V (K_P k_TP (theta_d - theta) + k_TV (ff thetadot_d - thetadot))
 *           + ff (k_TA + 1/(k_m K_A)) thetaddot_d - k_TA a_k
 *   v_k = K_A T_A e_a,k + x_k,   x_(k+1) = x_k + K_A T_s e_a,k
 * ff: Fig. 8.14, manual Problem 8.7: Theta'_r = (k_TP + s k_TV/K_P
 *     + (1 + k_m K_A k_TA) s^2/(k_m K_P K_V K_A)) Theta_d. Closed loop (manual 8.6):
 * W(s) = 1 / (1 + s/K_P + s^2 (1 + k_m K_A k_TA)/(k_m K_P K_V K_A)) for k_TP = k_TV = 1. */
static app_status_t pos_vel_acc_init(app_t *self)
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_servo_cfg_t *s = &self->cfg.servo[j];
        if (!controlled(self, j)) {
            continue;
        }
        /* dfilt checks k_f: 0 < k_f T_s <= pi/2, below the Nyquist frequency pi/T_s */
        const dfilt_cfg_t fc = {s->kf_rad_s, APP_TS_S};
#if APP_LAWS_F32
        const dfilt_status_t fs = (self->cfg.arith == app_arith_q16_16)
                                      ? dfilt_q16_16_init(&self->cs.q[j].acc, &fc)
                                      : dfilt_f32_init(&self->cs.f[j].acc, &fc);
#else
        const dfilt_status_t fs = dfilt_q16_16_init(&self->cs.q[j].acc, &fc);
#endif
        if (!(s->kp > 0.0f && s->kv > 0.0f && s->ka > 0.0f) || fs != dfilt_status_ok) {
            return app_err_gain;
        }
        if (app_pi_init(self, j, s->ka, s->ta_s) != app_ok) {
            return app_err_gain;
        }
    }
    return app_ok;
}

#if APP_LAWS_F32
static void pos_vel_acc_step(app_t *self, float u[APP_N_JOINTS])
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_servo_cfg_t *s = &self->cfg.servo[j];
        app_servo_f32_t *st = &self->cs.f[j];
        const float g = s->gear;
        const float ffk = (self->cfg.ff_decentralized != 0u) ? 1.0f : 0.0f;
        const float w = g * self->mon.qd_rad_s[j];
        const float a = dfilt_f32_step(&st->acc, w);
        const float ea =
            s->kv * (s->kp * s->k_tp * g * (self->mon.q_d_rad[j] - self->mon.q_rad[j]) +
                     s->k_tv * (ffk * g * self->mon.qd_d_rad_s[j] - w)) +
            ffk * (s->k_ta + 1.0f / (s->km_rad_v_s * s->ka)) * g * self->mon.qdd_d_rad_s2[j] -
            s->k_ta * a;
        u[j] = app_pi_f32_step(self, j, ea, 0.0f);
    }
}
#endif

/* The fixed twins (ctl_joint_indep_q.c) share these inits: range checks + the PI in its twin. */
app_status_t app_joint_pos_pi_init(app_t *self)
{
    return pos_pi_init(self);
}

app_status_t app_joint_pos_vel_acc_init(app_t *self)
{
    return pos_vel_acc_init(self);
}

#if APP_LAWS_F32
const app_ctl_vtable_t app_ctl_joint_pos_pi_f32 = {pos_pi_init, app_servo_reset, pos_pi_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_joint_pos_vel_f32 = {app_servo_pos_vel_f32_init, app_servo_reset,
                                                    pos_vel_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_joint_pos_vel_acc_f32 = {pos_vel_acc_init, app_servo_reset,
                                                        pos_vel_acc_step, 0u, NULL};
#endif
