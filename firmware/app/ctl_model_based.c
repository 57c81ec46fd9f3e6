/* Model-based joint-space laws on the TORQUE-controlled arm (manual Problems 8.10, 8.12, 8.13,
 * 8.14; book Sect. 8.5). Output u (N m, joint side, wire_mode_torque); app_step clamps it to
 * servo[j].u_max (N m for these laws) and checks it is finite.
 *
 * Common notation (joint side, SI): q~ = q_d - q (rad), q~dot = qd_d - qd (rad/s), q and qd the
 * measured angle and velocity estimate of this period (self->mon), B, C, g the controller's arm
 * estimate cfg.arm (firmware/core/arm2.h, payload cfg.arm.m_load_kg), F_v = diag(cfg.mb.fv),
 * K_P = diag(cfg.mb.kp), K_D = diag(cfg.mb.kd). Cost per step: <= 3 sinf/cosf pairs + ~150 flops.
 *
 * Problem 8.10, book Fig. 8.20 (PD control with gravity compensation):
 *     u = g(q) + K_P q~ - K_D qd                       K_P N m/rad, K_D N m s/rad
 * Problem 8.12, book Fig. 8.22 (inverse dynamics control):
 *     y = qdd_d + K_D q~dot + K_P q~                   K_P 1/s^2, K_D 1/s   (y in rad/s^2)
 *     u = B(q) y + n(q, qd),   n = C(q, qd) qd + F_v qd + g(q)
 *   the payload is compensated or not by cfg.arm.m_load_kg (10 kg or 0 in the scenarios).
 * Problem 8.13, book Fig. 8.23 (robust control), manual: B^ = B_bar, n^ = F_v qd + g:
 *     xi = [q~; q~dot],  z = D^T Q xi,  D = [0; I],  Q from H~^T Q + Q H~ = -P (eq. 8.81),
 *       H~ = [[0, I], [-K_P, -K_D]]; per joint with P = p I (diagonal gains):
 *       Q12 = p / (2 k_P),  Q22 = p (1 + 1/k_P) / (2 k_D),  so z_j = Q12 q~_j + Q22 q~dot_j (s)
 *     w = rho z / ||z|| if ||z|| >= eps, else rho z / eps     (boundary layer, eq. 8.89), rad/s^2
 *     y = qdd_d + K_D q~dot + K_P q~ + w,   u = B_bar y + F_v qd + g(q)
 *   B_bar (choice): the diagonal of B(q) at q2 = pi/2 (cos q2 = 0, i.e. b_ii averaged over a turn
 *   of q2) of the controller's estimate; off-diagonal terms and the rest are left to w.
 *   Sampled at T_s, the layer's linear part adds a velocity gain rho Q22 / eps to K_D; with the
 *   manual's numbers 70 * 0.0316 / 0.001 + 16 = 2225 1/s > 2 / T_s = 2000 1/s, so inside the
 *   layer the discrete loop is unstable and w chatters at |w| ~ rho (torque ~ rho b_bar, up to
 *   ~14000 N m, cut by the u_max clamp); eps > 0.0011 would keep it linear (a run with
 *   eps = 0.003 never clamps and tracks as well: docs/conformance.md). Kept as printed.
 * Problem 8.14, book Fig. 8.26 (Slotine-Li adaptive control), manual: only pi = m_L is adapted:
 *     qd_r = qd_d + Lambda q~,  qdd_r = qdd_d + Lambda q~dot   (eq. 8.92),  sigma = qd_r - qd
 *     u = Y'(q, qd, qd_r, qdd_r) pi'_0 + F_v qd_r + m^_L y_L + K_D sigma  (eq. 8.98), N m
 *       pi'_0: the 5 minimal parameters (S7.2) of the estimate with the payload removed;
 *       y_L = a1 Y'[:,1] + a2 Y'[:,3] (N m/kg), the payload column (Delta pi'_1 = a1 m_L,
 *       Delta pi'_3 = a2 m_L);  K_D N m s/rad, Lambda 1/s
 *     m^_L,k+1 = m^_L,k + (T_s / k_pi) y_L^T sigma   (gradient update pi^dot = K_pi^-1 Y^T sigma
 *       of Sect. 8.5.4 with K_pi = k_pi, explicit Euler at T_s), k_pi in N m/kg^2;
 *   m^_L starts at cfg.arm.m_load_kg (0 in the manual; app_reset and app_clear_fault restart it
 *   there) and is held in [-M, M], M = 1e3 kg
 *   (a safety bound far from any real payload; holds counted in err.integ_hold).
 */
#include "firmware/app/ctl_model_based.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"
#include "firmware/app/ctl_common.h"

#include <math.h>

#define MB_M_LOAD_MAX_KG 1000.0f

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

/* Checks the gains the model-based laws share, sets up the arm estimate and the torque output.
 * need_kp: K_P must be > 0 (8.10, 8.12, 8.13; the adaptive law has no K_P). K_D > 0 always. */
static app_status_t mb_common_init(app_t *self, int need_kp)
{
    const app_mb_cfg_t *c = &self->cfg.mb;
    app_mb_state_t *s = &self->cs.mb;
    if (arm2_init_f32(&self->cs.arm, &self->cfg.arm) != arm2_ok) {
        return app_err_model;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        if (!(in_range(c->kp[j], need_kp ? 1e-6f : 0.0f, 1e5f) && in_range(c->kd[j], 1e-6f, 1e5f) &&
              in_range(c->lambda_1_s[j], 0.0f, 1e3f) && in_range(c->fv_nm_s_rad[j], 0.0f, 1e4f))) {
            return app_err_gain;
        }
    }
    /* pi'_0: minimal parameters of the estimate with the payload removed (arm2_pi_f32). */
    arm2_f32_t bare = self->cs.arm;
    if (arm2_set_load_f32(&bare, 0.0f) != arm2_ok) {
        return app_err_model;
    }
    arm2_pi_f32(&bare, s->pi0);
    self->cs.out_mode = (uint8_t)wire_mode_torque;
    return app_ok;
}

static void mb_reset(app_t *self)
{
    self->cs.mb.m_load_hat_kg = self->cfg.arm.m_load_kg;
}

/* q~ and q~dot of this period. */
static void errors(const app_t *self, float e[APP_N_JOINTS], float ed[APP_N_JOINTS])
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        e[j] = self->mon.q_d_rad[j] - self->mon.q_rad[j];
        ed[j] = self->mon.qd_d_rad_s[j] - self->mon.qd_rad_s[j];
    }
}

/* ------------------------------------------------------------ Problem 8.10 */
static app_status_t pd_gravity_init(app_t *self)
{
    return mb_common_init(self, 1);
}

static void pd_gravity_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_mb_cfg_t *c = &self->cfg.mb;
    float g_nm[APP_N_JOINTS];
    arm2_gravity_f32(&self->cs.arm, self->mon.q_rad, g_nm);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const float e = self->mon.q_d_rad[j] - self->mon.q_rad[j];
        u[j] = g_nm[j] + c->kp[j] * e - c->kd[j] * self->mon.qd_rad_s[j];
    }
}

/* ------------------------------------------------------------ Problem 8.12 */
static app_status_t inverse_dynamics_init(app_t *self)
{
    return mb_common_init(self, 1);
}

static void inverse_dynamics_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_mb_cfg_t *c = &self->cfg.mb;
    float e[APP_N_JOINTS];
    float ed[APP_N_JOINTS];
    float y[APP_N_JOINTS];
    float n_nm[APP_N_JOINTS];
    const float zero[APP_N_JOINTS] = {0.0f, 0.0f};
    arm2_mat2_f32_t b;
    errors(self, e, ed);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        y[j] = self->mon.qdd_d_rad_s2[j] + c->kd[j] * ed[j] + c->kp[j] * e[j];
    }
    arm2_inertia_f32(&self->cs.arm, self->mon.q_rad, &b);
    /* n = C qd + g: the inverse dynamics with zero acceleration. */
    arm2_inverse_dynamics_f32(&self->cs.arm, self->mon.q_rad, self->mon.qd_rad_s, zero, n_nm);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        u[j] = b.m[j][0] * y[0] + b.m[j][1] * y[1] + n_nm[j] +
               c->fv_nm_s_rad[j] * self->mon.qd_rad_s[j];
    }
}

/* ------------------------------------------------------------ Problem 8.13 */
static app_status_t robust_init(app_t *self)
{
    const app_mb_cfg_t *c = &self->cfg.mb;
    app_mb_state_t *s = &self->cs.mb;
    const app_status_t st = mb_common_init(self, 1);
    if (st != app_ok) {
        return st;
    }
    if (!(in_range(c->rho_rad_s2, 0.0f, 1e4f) && in_range(c->eps, 1e-9f, 10.0f) &&
          in_range(c->p_lyap, 1e-9f, 1e3f))) {
        return app_err_gain;
    }
    const float q_mid[APP_N_JOINTS] = {0.0f, 1.57079632679f};
    arm2_mat2_f32_t b;
    arm2_inertia_f32(&self->cs.arm, q_mid, &b);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        s->b_bar_kgm2[j] = b.m[j][j];
        s->zq_1_s2[j] = c->p_lyap / (2.0f * c->kp[j]);
        s->zqd_1_s[j] = c->p_lyap * (1.0f + 1.0f / c->kp[j]) / (2.0f * c->kd[j]);
    }
    return app_ok;
}

static void robust_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_mb_cfg_t *c = &self->cfg.mb;
    const app_mb_state_t *s = &self->cs.mb;
    float e[APP_N_JOINTS];
    float ed[APP_N_JOINTS];
    float z[APP_N_JOINTS];
    float g_nm[APP_N_JOINTS];
    errors(self, e, ed);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        z[j] = s->zq_1_s2[j] * e[j] + s->zqd_1_s[j] * ed[j];
    }
    const float zn = sqrtf(z[0] * z[0] + z[1] * z[1]);
    /* Boundary layer: rho / max(||z||, eps) is the gain of z in both branches of eq. (8.89). */
    const float k = c->rho_rad_s2 / ((zn >= c->eps) ? zn : c->eps);
    arm2_gravity_f32(&self->cs.arm, self->mon.q_rad, g_nm);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const float y =
            self->mon.qdd_d_rad_s2[j] + c->kd[j] * ed[j] + c->kp[j] * e[j] + k * z[j];
        u[j] = s->b_bar_kgm2[j] * y + c->fv_nm_s_rad[j] * self->mon.qd_rad_s[j] + g_nm[j];
    }
}

/* ------------------------------------------------------------ Problem 8.14 */
static app_status_t adaptive_init(app_t *self)
{
    const app_status_t st = mb_common_init(self, 0);
    if (st != app_ok) {
        return st;
    }
    if (!in_range(self->cfg.mb.k_pi, 1e-9f, 1e6f) ||
        !in_range(self->cfg.arm.m_load_kg, 0.0f, MB_M_LOAD_MAX_KG)) {
        return app_err_gain;
    }
    return app_ok;
}

static void adaptive_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_mb_cfg_t *c = &self->cfg.mb;
    app_mb_state_t *s = &self->cs.mb;
    float e[APP_N_JOINTS];
    float ed[APP_N_JOINTS];
    float qd_r[APP_N_JOINTS];
    float qdd_r[APP_N_JOINTS];
    float sigma[APP_N_JOINTS];
    float y_load[APP_N_JOINTS];
    arm2_regressor_f32_t y;
    errors(self, e, ed);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        qd_r[j] = self->mon.qd_d_rad_s[j] + c->lambda_1_s[j] * e[j];
        qdd_r[j] = self->mon.qdd_d_rad_s2[j] + c->lambda_1_s[j] * ed[j];
        sigma[j] = qd_r[j] - self->mon.qd_rad_s[j];
    }
    arm2_regressor_f32(&self->cs.arm, self->mon.q_rad, self->mon.qd_rad_s, qd_r, qdd_r, &y);
    arm2_load_regressor_f32(&self->cs.arm, &y, y_load);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        float known = 0.0f;
        for (unsigned k = 0; k < (unsigned)ARM2_N_PI; ++k) {
            known += y.y[j][k] * s->pi0[k];
        }
        u[j] = known + c->fv_nm_s_rad[j] * qd_r[j] + s->m_load_hat_kg * y_load[j] +
               c->kd[j] * sigma[j];
    }
    /* Gradient update after the output (the estimate used in period k is m^_L,k). */
    const float dm = APP_TS_S / c->k_pi * (y_load[0] * sigma[0] + y_load[1] * sigma[1]);
    if (!isfinite(dm)) {
        app_count(&self->err.nonfinite); /* non-finite input: keep the last estimate */
        return;
    }
    float m = s->m_load_hat_kg + dm;
    if (m > MB_M_LOAD_MAX_KG || m < -MB_M_LOAD_MAX_KG) {
        app_count(&self->err.integ_hold);
        m = (m > 0.0f) ? MB_M_LOAD_MAX_KG : -MB_M_LOAD_MAX_KG;
    }
    s->m_load_hat_kg = m;
}

const app_ctl_vtable_t app_ctl_pd_gravity_f32 = {pd_gravity_init, mb_reset, pd_gravity_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_inverse_dynamics_f32 = {inverse_dynamics_init, mb_reset,
                                                       inverse_dynamics_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_robust_f32 = {robust_init, mb_reset, robust_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_adaptive_f32 = {adaptive_init, mb_reset, adaptive_step, 0u, NULL};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.model]: read by firmware/port/host/ctl_scenario.c. */
#define M "controller.model"
static const app_key_t keys[] = {
    /* [controller.model] (app_mb_cfg_t): "kp" sets both joints, "kp1"/"kp2" one */
    APP_KEY_F(M, "rho_rad_s2", mb.rho_rad_s2),
    APP_KEY_F(M, "eps", mb.eps),
    APP_KEY_F(M, "p_lyap", mb.p_lyap),
    APP_KEY_F(M, "k_pi", mb.k_pi),
    APP_KEY_F(M, "kp1", mb.kp[0]),
    APP_KEY_F(M, "kp2", mb.kp[1]),
    APP_KEY_F(M, "kd1", mb.kd[0]),
    APP_KEY_F(M, "kd2", mb.kd[1]),
    APP_KEY_F(M, "lambda1_1_s", mb.lambda_1_s[0]),
    APP_KEY_F(M, "lambda2_1_s", mb.lambda_1_s[1]),
    APP_KEY_F(M, "fv1_nm_s_rad", mb.fv_nm_s_rad[0]),
    APP_KEY_F(M, "fv2_nm_s_rad", mb.fv_nm_s_rad[1]),
    APP_KEY_F2(M, "kp", mb.kp),
    APP_KEY_F2(M, "kd", mb.kd),
    APP_KEY_F2(M, "lambda_1_s", mb.lambda_1_s),
    APP_KEY_F2(M, "fv_nm_s_rad", mb.fv_nm_s_rad),
};
const app_key_table_t app_keys_model_based =
    APP_KEY_TABLE(MODEL_BASED, M, "a model-based law key (docs/scenario-format.md)", keys);
#undef M
