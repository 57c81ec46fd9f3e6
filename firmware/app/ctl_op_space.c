/* Operational-space control of the torque-controlled two-link arm (Siciliano et al., Sect. 8.6;
 * manual Problems 8.15 and 8.16). Output: joint-side torques (wire_mode_torque, N m; servo[j].u_max
 * is the torque clamp). p = k(q) the tip position from the measured q, J(q) its Jacobian,
 * pdot = J qd; e = p_d - p with p_d(t) the tip path of ctl_op_space.h.
 *
 * op_pd_gravity (Problem 8.15, book eq. 8.110, Fig. 8.29):
 *   u = g^(q) + J^T(q) (K_P e - K_D J(q) qd)
 *   the book's regulator: the damping acts on the tip velocity itself, not on its error, so with
 *   a moving p_d it lags; the manual's 8.15 is a set-point (path = hold). With g^ = g, V =
 *   e^T K_P e / 2 + qd^T B qd / 2 proves e -> 0 (book Sect. 8.6.1) for J non-singular at the rest
 *   point; g^ without the payload leaves the tip m_L g / K_P below p_d.
 * op_inverse_dynamics (Problem 8.16, book eqs. 8.114-8.116, Fig. 8.30):
 *   a = pdd_d + K_D (pd_d - pdot) + K_P e
 *   u = B^(q) J^-1(q) (a - Jdot qd) + C^(q, qd) qd + F_v qd + g^(q)   (app_arm_op_torque, h_e = 0)
 *   with an exact model e'' + K_D e' + K_P e = 0 per axis (8.16: omega_n = 10 rad/s, zeta = 0.8).
 * The model is the controller's arm estimate (cfg.arm, the shared arm block); its payload
 * m_load_kg decides whether the load is compensated (8.16's two cases). */
#include <math.h>

#include "firmware/app/ctl_op_space.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"
#include "firmware/app/ctl_common.h"

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

static app_status_t op_path_init(const app_op_cfg_t *c, app_op_state_t *s)
{
    const float p0[3] = {c->p0_m[0], c->p0_m[1], 0.0f};
    const float p1[3] = {c->p1_m[0], c->p1_m[1], 0.0f};
    traj_status_t st = traj_status_ok;
    if (c->path == app_tip_line) {
        st = traj_line_f32_init(&s->line, p0, p1, c->tf_s, c->sd_c_m_s);
    } else if (c->path == app_tip_arc) {
        const float dx = c->p0_m[0] - c->c_m[0];
        const float dy = c->p0_m[1] - c->c_m[1];
        st = traj_arc_f32_init_xy(&s->arc, c->c_m[0], c->c_m[1], sqrtf(dx * dx + dy * dy),
                                  atan2f(dy, dx), c->span_rad, c->tf_s, c->sd_c_m_s);
    }
    return st == traj_status_ok ? app_ok : app_err_traj;
}

static app_status_t op_init(app_t *self)
{
    const app_op_cfg_t *c = &self->cfg.op;
    int ok = (c->path == app_tip_hold || c->path == app_tip_line || c->path == app_tip_arc) &&
             in_range(c->span_rad, -6.2832f, 6.2832f) && in_range(c->t0_s, 0.0f, 1e6f) &&
             isfinite(c->tf_s) && isfinite(c->sd_c_m_s);
    for (unsigned i = 0; i < 2u; ++i) {
        ok = ok && in_range(c->kp[i], 0.0f, 1e6f) && in_range(c->kd[i], 0.0f, 1e6f) &&
             in_range(c->fv_nm_s_rad[i], 0.0f, 1e4f) && in_range(c->p0_m[i], -10.0f, 10.0f) &&
             in_range(c->p1_m[i], -10.0f, 10.0f) && in_range(c->c_m[i], -10.0f, 10.0f);
    }
    if (!ok) {
        return app_err_gain;
    }
    const app_status_t st = op_path_init(c, &self->cs.op);
    if (st != app_ok) {
        return st;
    }
    if (arm2_init_f32(&self->cs.arm, &self->cfg.arm) != arm2_ok) {
        return app_err_model;
    }
    self->cs.out_mode = (uint8_t)wire_mode_torque;
    return app_ok;
}

/* p_d, pd_d, pdd_d of this period (ctl_op_space.h). */
static void op_reference(const app_t *self, traj_cart_f32_t *r)
{
    const app_op_cfg_t *c = &self->cfg.op;
    const float t = self->mon.t_s - c->t0_s;
    if (c->path == app_tip_line) {
        traj_line_f32_eval(&self->cs.op.line, t, r);
    } else if (c->path == app_tip_arc) {
        traj_arc_f32_eval(&self->cs.op.arc, t, r);
    } else {
        *r = (traj_cart_f32_t){{c->p0_m[0], c->p0_m[1], 0.0f}, {0.0f}, {0.0f}};
    }
}

/* Kinematics of this period: sines and cosines, p, J, pdot = J qd; the monitor's p, p_d, e. */
typedef struct {
    arm2_trig_f32_t trig;
    arm2_mat2_f32_t j;
    float pd[2];
    traj_cart_f32_t ref;
} op_kin_t;

static void op_sense(app_t *self, op_kin_t *k)
{
    app_op_state_t *s = &self->cs.op;
    const float *qd = self->mon.qd_rad_s;
    arm2_trig_sum_f32(self->mon.q_rad, &k->trig); /* two sincosf, not three (arm2.h) */
    arm2_fk_trig_f32(&self->cs.arm, &k->trig, s->p_m);
    arm2_jacobian_trig_f32(&self->cs.arm, &k->trig, &k->j);
    op_reference(self, &k->ref);
    for (unsigned i = 0; i < 2u; ++i) {
        k->pd[i] = k->j.m[i][0] * qd[0] + k->j.m[i][1] * qd[1];
        s->p_d_m[i] = k->ref.p_m[i];
        s->e_m[i] = s->p_d_m[i] - s->p_m[i];
    }
}

static void op_pd_gravity_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_op_cfg_t *c = &self->cfg.op;
    op_kin_t k;
    op_sense(self, &k);
    float f[2];
    for (unsigned i = 0; i < 2u; ++i) {
        f[i] = c->kp[i] * self->cs.op.e_m[i] - c->kd[i] * k.pd[i];
    }
    float g[2];
    arm2_gravity_trig_f32(&self->cs.arm, &k.trig, g);
    for (unsigned i = 0; i < 2u; ++i) {
        u[i] = g[i] + k.j.m[0][i] * f[0] + k.j.m[1][i] * f[1];
    }
}

static void op_inverse_dynamics_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_op_cfg_t *c = &self->cfg.op;
    op_kin_t k;
    op_sense(self, &k);
    float jdqd[2];
    arm2_jdot_qd_trig_f32(&self->cs.arm, &k.trig, self->mon.qd_rad_s, jdqd);
    float a[2];
    for (unsigned i = 0; i < 2u; ++i) {
        a[i] = k.ref.pdd_m_s2[i] + c->kd[i] * (k.ref.pd_m_s[i] - k.pd[i]) +
               c->kp[i] * self->cs.op.e_m[i];
    }
    static const float no_force[2] = {0.0f, 0.0f};
    app_arm_op_torque(self, &k.trig, &k.j, jdqd, a, c->fv_nm_s_rad, no_force, u);
}

const app_ctl_vtable_t app_ctl_op_pd_gravity_f32 = {op_init, NULL, op_pd_gravity_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_op_inverse_dynamics_f32 = {op_init, NULL,
                                                          op_inverse_dynamics_step, 0u, NULL};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.op]: read by firmware/port/host/ctl_scenario.c. "kp" / "kd" set both axes. */
static const char *const path_names[] = {"hold", "line", "arc", NULL};
static const long path_values[] = {app_tip_hold, app_tip_line, app_tip_arc};
#define O "controller.op"
static const app_key_t keys[] = {
    APP_KEY_F2(O, "kp", op.kp),
    APP_KEY_F2(O, "kd", op.kd),
    APP_KEY_F(O, "kp_x", op.kp[0]),
    APP_KEY_F(O, "kp_y", op.kp[1]),
    APP_KEY_F(O, "kd_x", op.kd[0]),
    APP_KEY_F(O, "kd_y", op.kd[1]),
    APP_KEY_F(O, "fv1_nm_s_rad", op.fv_nm_s_rad[0]),
    APP_KEY_F(O, "fv2_nm_s_rad", op.fv_nm_s_rad[1]),
    APP_KEY_E(O, "path", op.path, path_names, path_values),
    APP_KEY_F(O, "p0_x_m", op.p0_m[0]),
    APP_KEY_F(O, "p0_y_m", op.p0_m[1]),
    APP_KEY_F(O, "p1_x_m", op.p1_m[0]),
    APP_KEY_F(O, "p1_y_m", op.p1_m[1]),
    APP_KEY_F(O, "c_x_m", op.c_m[0]),
    APP_KEY_F(O, "c_y_m", op.c_m[1]),
    APP_KEY_F(O, "span_rad", op.span_rad),
    APP_KEY_F(O, "t0_s", op.t0_s),
    APP_KEY_F(O, "tf_s", op.tf_s),
    APP_KEY_F(O, "sd_c_m_s", op.sd_c_m_s),
};
const app_key_table_t app_keys_op_space =
    APP_KEY_TABLE(OP_SPACE, O, "an operational-space law key (docs/scenario-format.md)", keys);
#undef O
