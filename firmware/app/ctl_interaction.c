/* Interaction control of the torque-controlled two-link arm against a compliant plane (Siciliano
 * et al., Ch. 9; manual Problems 9.3 and 9.10). Output: joint-side torques (wire_mode_torque).
 *
 * Common part (book Sect. 9.3, inverse dynamics in the operational space, eqs. 9.30-9.31):
 *   p = k(q), pdot = J(q) qdot,  h_e = -f_s  (f_s: sensor force of the plane on the tip; h_e the
 *   force of the tip on the environment, the book's sign), and with a commanded tip acceleration a:
 *     tau = B(q) J^-1(q) (a - Jdot(q, qdot) qdot) + C(q, qdot) qdot + F_v qdot + g(q) + J^T(q) h_e
 *   so that, with an exact model, pddot = a (the plant: B qdd + C qd + F_v qd + g = tau - J^T h_e).
 *   Frame of the plane (manual 9.3): R_c = [x_c y_c], x_c = [cos a, sin a], y_c = [-sin a, cos a];
 *   v^c = R_c^T v. Desired path p_d = p0 + s(t) x_c + y_off y_c, s(t) trapezoidal (eq. 4.8).
 *
 * impedance (Problem 9.3, eqs. 9.30-9.31 with the impedance diagonal in the plane's frame,
 * M_d = R_c M_d^c R_c^T etc.):
 *   a^c_i = pdd_d^c_i + (k_D,i edot^c_i + k_P,i e^c_i - h_e^c_i) / m_d,i,   e = p_d - p
 *   closed loop M_d^c e^c'' + K_D^c e^c' + K_P^c e^c = h_e^c; along y_c, with the plane
 *   h_e^c_y = k (y^c - y_r^c): steady y^c = (k_Py y_d^c + k y_r^c)/(k_Py + k) (manual 9.3).
 *
 * hybrid (Problem 9.10, book eqs. 9.80 and 9.84 with S_v = x_c, S_f = y_c, compliance estimate
 * c_hat = 1/k_hat; lambda = h_e . y_c, nu = pdot . x_c):
 *   alpha_nu = sdd_d + k_Pnu (nu_d - nu) + k_Inu int (nu_d - nu) dt       (nu_d = sdot_d)
 *   f_lambda = k_Plambda (lambda_d - lambda) - k_Dlambda lambdadot_hat,   lambdadot_hat =
 *              k_hat (pdot . y_c)   (the force rate from the velocity normal to the plane)
 *   a = alpha_nu x_c + c_hat f_lambda y_c
 *   force dynamics lambda'' + k_Dlambda lambda' + l_f k_Plambda lambda = l_f k_Plambda lambda_d,
 *   l_f = k / k_hat (manual: 1.25 with k_hat = 4000 N/m: omega_n = 11.18 rad/s, zeta = 0.71).
 * The integral is updated with the exact period APP_TS_S (forward Euler of the ZOH signal).
 *
 * Near a kinematic singularity (|det J| < 1e-6 m^2) the acceleration term is dropped (only
 * C qd + F_v qd + g + J^T h_e is output) and the period is counted in err.u_sat. */
#include <math.h>

#include "firmware/app/ctl_interaction.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"
#include "firmware/app/ctl_common.h"

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

static app_status_t ix_common_init(app_t *self, int hybrid)
{
    const app_ix_cfg_t *c = &self->cfg.ix;
    app_ix_state_t *s = &self->cs.ix;
    int ok = in_range(c->plane_angle_rad, -6.3f, 6.3f) && in_range(c->p0_m[0], -10.0f, 10.0f) &&
             in_range(c->p0_m[1], -10.0f, 10.0f) && in_range(c->path_len_m, 0.0f, 10.0f) &&
             in_range(c->path_t0_s, 0.0f, 1e6f) && in_range(c->y_off_m, -1.0f, 1.0f) &&
             in_range(c->kp_nu_1_s, 0.0f, 1e4f) && in_range(c->ki_nu_1_s2, 0.0f, 1e4f) &&
             in_range(c->kd_lambda_1_s, 0.0f, 1e4f) && in_range(c->kp_lambda_1_s2, 0.0f, 1e4f) &&
             in_range(c->f_d_n, -1e4f, 1e4f) && in_range(c->force_lsb_n, 1e-9f, 100.0f);
    for (unsigned i = 0; i < 2u; ++i) {
        ok = ok && in_range(c->kd_n_s_m[i], 0.0f, 1e6f) && in_range(c->kp_n_m[i], 0.0f, 1e6f) &&
             in_range(c->fv_nm_s_rad[i], 0.0f, 1e4f) &&
             (hybrid || in_range(c->md_kg[i], 1e-6f, 1e4f));
    }
    if (hybrid) {
        ok = ok && in_range(c->k_env_hat_n_m, 1e-6f, 1e8f);
    }
    if (!ok) {
        return app_err_gain;
    }
    if (traj_trap_f32_init_vel(&s->path, 0.0f, c->path_len_m, c->path_tf_s, c->path_vel_m_s) !=
        traj_status_ok) {
        return app_err_traj;
    }
    if (arm2_init_f32(&self->cs.arm, &self->cfg.arm) != arm2_ok) {
        return app_err_model;
    }
    s->xc[0] = cosf(c->plane_angle_rad);
    s->xc[1] = sinf(c->plane_angle_rad);
    s->yc[0] = -s->xc[1];
    s->yc[1] = s->xc[0];
    self->cs.out_mode = (uint8_t)wire_mode_torque;
    return app_ok;
}

static app_status_t impedance_init(app_t *self)
{
    return ix_common_init(self, 0);
}

static app_status_t hybrid_init(app_t *self)
{
    return ix_common_init(self, 1);
}

static void ix_reset(app_t *self)
{
    self->cs.ix.int_e_nu_m = 0.0f;
}

static float dot2(const float a[2], const float b[2])
{
    return a[0] * b[0] + a[1] * b[1];
}

/* Kinematic quantities of this period, shared by both laws. */
typedef struct {
    arm2_trig_f32_t trig; /* sines and cosines of q, computed once per period */
    float pd[2];      /* tip velocity, base frame */
    float jdqd[2];    /* Jdot qdot */
    float h_e[2];     /* force of the tip on the plane, base frame */
    float s;          /* path coordinate s, sdot, sddot */
    float sd;
    float sdd;
    arm2_mat2_f32_t j;
} ix_kin_t;

static void ix_sense(app_t *self, ix_kin_t *k)
{
    const app_ix_cfg_t *c = &self->cfg.ix;
    app_ix_state_t *s = &self->cs.ix;
    const float *q = self->mon.q_rad;
    const float *qd = self->mon.qd_rad_s;
    arm2_trig_f32(q, &k->trig);
    arm2_fk_trig_f32(&self->cs.arm, &k->trig, s->p_m);
    arm2_jacobian_trig_f32(&self->cs.arm, &k->trig, &k->j);
    arm2_jdot_qd_trig_f32(&self->cs.arm, &k->trig, qd, k->jdqd);
    for (unsigned i = 0; i < 2u; ++i) {
        k->pd[i] = k->j.m[i][0] * qd[0] + k->j.m[i][1] * qd[1];
        s->f_tip_n[i] = (float)self->mon.force_raw[i] * c->force_lsb_n;
        k->h_e[i] = -s->f_tip_n[i];
    }
    const traj_point_f32_t sp = traj_trap_f32_eval(&s->path, self->mon.t_s - c->path_t0_s);
    k->s = sp.q_rad;
    k->sd = sp.qd_rad_s;
    k->sdd = sp.qdd_rad_s2;
    for (unsigned i = 0; i < 2u; ++i) {
        s->p_d_m[i] = c->p0_m[i] + k->s * s->xc[i] + c->y_off_m * s->yc[i];
    }
    const float e[2] = {s->p_d_m[0] - s->p_m[0], s->p_d_m[1] - s->p_m[1]};
    s->e_c_m[0] = dot2(e, s->xc);
    s->e_c_m[1] = dot2(e, s->yc);
    s->lambda_n = dot2(k->h_e, s->yc);
}

/* tau = B J^-1 (a - Jdot qd) + C qd + F_v qd + g + J^T h_e (see top; ctl_common.h). */
static void ix_torque(app_t *self, const ix_kin_t *k, const float a[2], float u[APP_N_JOINTS])
{
    app_arm_op_torque(self, &k->trig, &k->j, k->jdqd, a, self->cfg.ix.fv_nm_s_rad, k->h_e, u);
}

static void impedance_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_ix_cfg_t *c = &self->cfg.ix;
    app_ix_state_t *s = &self->cs.ix;
    ix_kin_t k;
    ix_sense(self, &k);
    const float ed[2] = {k.sd * s->xc[0] - k.pd[0], k.sd * s->xc[1] - k.pd[1]};
    const float ed_c[2] = {dot2(ed, s->xc), dot2(ed, s->yc)};
    const float h_c[2] = {dot2(k.h_e, s->xc), dot2(k.h_e, s->yc)};
    const float pdd_c[2] = {k.sdd, 0.0f};
    float a_c[2];
    for (unsigned i = 0; i < 2u; ++i) {
        a_c[i] = pdd_c[i] + (c->kd_n_s_m[i] * ed_c[i] + c->kp_n_m[i] * s->e_c_m[i] - h_c[i]) /
                                c->md_kg[i];
    }
    const float a[2] = {a_c[0] * s->xc[0] + a_c[1] * s->yc[0],
                        a_c[0] * s->xc[1] + a_c[1] * s->yc[1]};
    s->e_nu_m_s = ed_c[0];
    ix_torque(self, &k, a, u);
}

static void hybrid_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_ix_cfg_t *c = &self->cfg.ix;
    app_ix_state_t *s = &self->cs.ix;
    ix_kin_t k;
    ix_sense(self, &k);
    const float e_nu = k.sd - dot2(k.pd, s->xc);
    const float alpha_nu = k.sdd + c->kp_nu_1_s * e_nu + c->ki_nu_1_s2 * s->int_e_nu_m;
    s->int_e_nu_m += e_nu * APP_TS_S;
    const float lambda_dot_hat = c->k_env_hat_n_m * dot2(k.pd, s->yc);
    const float f_lambda =
        c->kp_lambda_1_s2 * (c->f_d_n - s->lambda_n) - c->kd_lambda_1_s * lambda_dot_hat;
    const float a_n = f_lambda / c->k_env_hat_n_m;
    const float a[2] = {alpha_nu * s->xc[0] + a_n * s->yc[0], alpha_nu * s->xc[1] + a_n * s->yc[1]};
    s->e_nu_m_s = e_nu;
    ix_torque(self, &k, a, u);
}

const app_ctl_vtable_t app_ctl_impedance_f32 = {impedance_init, ix_reset, impedance_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_hybrid_f32 = {hybrid_init, ix_reset, hybrid_step, 0u, NULL};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.interaction]: read by firmware/port/host/ctl_scenario.c. */
#define X "controller.interaction"
static const app_key_t keys[] = {
    /* [controller.interaction] (app_ix_cfg_t, 9.3/9.10): per-axis x_c, y_c; per-joint 1, 2 */
    APP_KEY_F(X, "plane_angle_rad", ix.plane_angle_rad),
    APP_KEY_F(X, "p0_x_m", ix.p0_m[0]),
    APP_KEY_F(X, "p0_y_m", ix.p0_m[1]),
    APP_KEY_F(X, "path_len_m", ix.path_len_m),
    APP_KEY_F(X, "path_tf_s", ix.path_tf_s),
    APP_KEY_F(X, "path_vel_m_s", ix.path_vel_m_s),
    APP_KEY_F(X, "path_t0_s", ix.path_t0_s),
    APP_KEY_F(X, "y_off_m", ix.y_off_m),
    APP_KEY_F(X, "md_x_kg", ix.md_kg[0]),
    APP_KEY_F(X, "md_y_kg", ix.md_kg[1]),
    APP_KEY_F(X, "kd_x_n_s_m", ix.kd_n_s_m[0]),
    APP_KEY_F(X, "kd_y_n_s_m", ix.kd_n_s_m[1]),
    APP_KEY_F(X, "kp_x_n_m", ix.kp_n_m[0]),
    APP_KEY_F(X, "kp_y_n_m", ix.kp_n_m[1]),
    APP_KEY_F(X, "kp_nu_1_s", ix.kp_nu_1_s),
    APP_KEY_F(X, "ki_nu_1_s2", ix.ki_nu_1_s2),
    APP_KEY_F(X, "kd_lambda_1_s", ix.kd_lambda_1_s),
    APP_KEY_F(X, "kp_lambda_1_s2", ix.kp_lambda_1_s2),
    APP_KEY_F(X, "f_d_n", ix.f_d_n),
    APP_KEY_F(X, "k_env_hat_n_m", ix.k_env_hat_n_m),
    APP_KEY_F(X, "fv1_nm_s_rad", ix.fv_nm_s_rad[0]),
    APP_KEY_F(X, "fv2_nm_s_rad", ix.fv_nm_s_rad[1]),
    APP_KEY_F(X, "force_lsb_n", ix.force_lsb_n),
};
const app_key_table_t app_keys_interaction =
    APP_KEY_TABLE(INTERACTION, X, "an interaction-law key (docs/scenario-format.md)", keys);
#undef X
