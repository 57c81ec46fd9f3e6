/* Visual servoing with the eye-in-hand camera of the SCARA (Siciliano et al., Sects. 10.7-10.8;
 * manual Problems 10.4, 10.5, 10.8-10.11). The camera frame is the end effector's (its optical
 * axis z_c = z_0, pointing down at the object's plane); the plant sends the camera's image with
 * every state (wire_state_t.img, app_t.img).
 *
 * Two rates (app.c "Multi-rate"): the fast part runs every period T_s = 1 ms (the manual's
 * estimator rate): the features s of the newest image (two points, or the segment through them,
 * eq. 10.28) and, for the position-based kinds, one step of the pose estimator of (10.40)-(10.41)
 * (firmware/core/vis.h) on them. The law runs every cfg.law_ticks periods (the scenarios: 4, the
 * manual's 4 ms controller) on the newest estimate or features and the sensed joints; its command
 * is held in between. With q the joints, x = k(q) the camera's pose and J_A its analytical
 * Jacobian (kin.h), J_c = diag(R_z(phi)^T, 1) J_A maps qdot to the camera's own velocity v:
 *   vis_estimate  u = 0 (the arm at rest, Problems 10.4 / 10.5: the estimator alone);
 *   vis_pbvs_pd   x~ = x_do - x^ (the relative pose), J_Ad = Gamma(o^) J_c so that x~' = -J_Ad qdot:
 *                 u = g(q) + J_Ad^T (K_P x~ - K_D J_Ad qdot) (book eq. 10.74; Problem 10.8);
 *   vis_pbvs_rv   qdot_r = J_Ad^-1 K x~ (Sect. 10.7.2; Problem 10.9): x~' = -K x~;
 *   vis_ibvs_pd   e_s = s_d - s, J_L = L^_s J_c with L^_s = L_s(s, z_d) (both points at the
 *                 desired depth z_d = x_do[2], the manual's approximation), e_s' ~ -J_L qdot:
 *                 u = g(q) + J_L^T (K_Ps e_s - K_Ds J_L qdot) (Sect. 10.8.1; Problem 10.10);
 *   vis_ibvs_rv   qdot_r = J_L^-1 K e_s (Sect. 10.8.2; Problem 10.11).
 * The angle components of x~ and e_s (the segment's) are wrapped to (-pi, pi]. g(q) = [0 0
 * -m3 g 0]: gravity acts on joint 3 only (Problem 7.3; z_0 down). The PD laws command torques
 * (wire_mode_torque), the resolved-velocity ones joint velocities (wire_mode_velocity: the
 * manual's integrator plant); vis_estimate commands zero velocity.
 * Faults: a period whose image lacks either point (behind the camera, outside the image), or
 * whose image is older than image_hold_periods, latches APP_FAULT_IMAGE: the command is zero
 * from that period on and the brakes are asked for (app.c), until app_clear_fault. A singular
 * J_Ad or J_L (the camera's Jacobian at the SCARA's s2 = 0, or two points' images together)
 * holds the step: u = 0 for the rate laws, g(q) for the PD laws, counted in state.held.
 * Cost: the fast part one feature computation (+ the estimator step: one 4 x 4 solve); the law
 * one direct kinematics (two sine-cosine pairs), one sine-cosine pair, a 4 x 4 product and
 * (rate laws) one 4 x 4 solve. */
#include <math.h>

#include "firmware/app/ctl_vis.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

static int position_based(app_ctl_kind_t k)
{
    return k == app_ctl_vis_estimate || k == app_ctl_vis_pbvs_pd || k == app_ctl_vis_pbvs_rv;
}

static int pd_law(app_ctl_kind_t k)
{
    return k == app_ctl_vis_pbvs_pd || k == app_ctl_vis_ibvs_pd;
}

static vis_est_cfg_t est_cfg(const app_vis_cfg_t *c)
{
    vis_est_cfg_t e = {0};
    e.kind = c->features != 0u ? vis_segment : vis_points;
    for (unsigned i = 0; i < 2u; ++i) {
        for (unsigned k = 0; k < 3u; ++k) {
            e.obj.p[i][k] = c->obj_p_m[i][k];
        }
    }
    for (unsigned i = 0; i < VIS_NS; ++i) {
        e.k[i] = c->k_s[i];
    }
    e.dt_s = APP_TS_S;
    return e;
}

static app_status_t vis_law_init(app_t *self)
{
    const app_vis_cfg_t *c = &self->cfg.vis;
    app_vis_state_t *s = &self->cs.vis;
    if (self->cfg.n_joints != 4u) {
        return app_err_joints;
    }
    int ok = c->features <= 1u && in_range(c->m3_kg, 0.0f, 1e3f) &&
             in_range(c->g_m_s2, 0.0f, 100.0f) && c->image_hold_periods >= 1u &&
             c->image_hold_periods <= 1000u && in_range(c->x_do[2], 0.01f, 10.0f);
    for (unsigned i = 0; i < VIS_NS; ++i) {
        ok = ok && in_range(c->x_do[i], -10.0f, 10.0f) && in_range(c->k_s[i], 1e-6f, 1e4f) &&
             in_range(c->x_est0[i], -10.0f, 10.0f) && in_range(c->k[i], 1e-6f, 100.0f) &&
             in_range(c->kp[i], 0.0f, 1e5f) && in_range(c->kd[i], 0.0f, 1e5f);
    }
    for (unsigned i = 0; i < 2u; ++i) {
        for (unsigned k = 0; k < 3u; ++k) {
            ok = ok && in_range(c->obj_p_m[i][k], -10.0f, 10.0f);
        }
    }
    if (!ok || kin_scara_init_f32(&s->scara, c->a_m[0], c->a_m[1]) != kin_ok ||
        !in_range(c->a_m[0], 1e-6f, 10.0f) || !in_range(c->a_m[1], 1e-6f, 10.0f)) {
        return app_err_gain;
    }
    const vis_est_cfg_t e = est_cfg(c);
    float xy[4], z[2];
    if (vis_est_init_f32(&s->est, &e, c->x_est0) != vis_ok || /* its Euler bound, the points */
        vis_points_f32(&e.obj, c->x_do, xy, z) != vis_ok) {    /* the desired image exists */
        return app_err_gain;
    }
    vis_features_f32(e.kind, xy, s->s_d);
    self->cs.out_mode = (uint8_t)(pd_law(self->cfg.ctl) ? wire_mode_torque : wire_mode_velocity);
    return app_ok;
}

static void vis_law_reset(app_t *self)
{
    const app_vis_cfg_t *c = &self->cfg.vis;
    app_vis_state_t *s = &self->cs.vis;
    const vis_est_cfg_t e = est_cfg(c);
    (void)vis_est_init_f32(&s->est, &e, c->x_est0); /* accepted by the init */
    for (unsigned i = 0; i < VIS_NS; ++i) {
        s->s[i] = 0.0f;
        s->e[i] = 0.0f;
    }
    s->have_s = 0u;
    s->status = (uint8_t)vis_ok;
}

/* Every period: the newest image's features, the estimator (position-based kinds). */
static void vis_law_fast(app_t *self)
{
    const app_vis_cfg_t *c = &self->cfg.vis;
    app_vis_state_t *s = &self->cs.vis;
    const wire_image_t *im = &self->img;
    float xy[4];
    int ok = im->n_points >= 2u && im->pt_status[0] == WIRE_PT_OK &&
             im->pt_status[1] == WIRE_PT_OK && self->img_periods < c->image_hold_periods;
    for (unsigned i = 0; i < 2u; ++i) {
        xy[2u * i] = im->xy[i][0];
        xy[2u * i + 1u] = im->xy[i][1];
        ok = ok && isfinite(xy[2u * i]) && isfinite(xy[2u * i + 1u]);
    }
    if (!ok) {
        self->fault_bits |= APP_FAULT_IMAGE;
        s->have_s = 0u;
        return;
    }
    vis_features_f32(s->est.cfg.kind, xy, s->s);
    s->have_s = 1u;
    const int pbvs = position_based(self->cfg.ctl);
    if (pbvs) {
        s->status = (uint8_t)vis_est_step_f32(&s->est, s->s);
    }
    /* the monitor every period: the estimate (position-based) or the features (image-based);
     * the estimator alone also reports its feature error */
    for (unsigned i = 0; i < VIS_NS; ++i) {
        self->mon.task[i] = pbvs ? s->est.x[i] : s->s[i];
        if (self->cfg.ctl == app_ctl_vis_estimate) {
            self->mon.task_e[i] = s->est.e[i];
        }
    }
    self->mon.task_status = s->status;
}

static void vis_law_step(app_t *self, float u[APP_MAX_JOINTS])
{
    const app_vis_cfg_t *c = &self->cfg.vis;
    app_vis_state_t *s = &self->cs.vis;
    const app_ctl_kind_t kind = self->cfg.ctl;
    const int pbvs = position_based(kind), pd = pd_law(kind);
    float q[4], qd[4], x[4];
    for (unsigned j = 0; j < 4u; ++j) {
        q[j] = self->mon.q_rad[j];
        qd[j] = self->mon.qd_rad_s[j];
        u[j] = 0.0f;
    }
    u[2] = pd ? -c->m3_kg * c->g_m_s2 : 0.0f; /* g(q): holds joint 3 */
    for (unsigned i = 0; i < VIS_NS; ++i) {
        self->mon.task_d[i] = pbvs ? c->x_do[i] : s->s_d[i];
    }
    kin_mat_f32_t ja;
    if (kind == app_ctl_vis_estimate || !s->have_s ||
        kin_scara_fk_f32(&s->scara, q, x, &ja) != kin_ok) {
        return;
    }
    /* the error, and J with e' = -J qdot */
    float jc[VIS_NS][VIS_NS], m[VIS_NS][VIS_NS], jm[VIS_NS][VIS_NS];
    vis_cam_jacobian_f32(x[3], &ja, jc);
    if (pbvs) {
        for (unsigned i = 0; i < VIS_NS; ++i) {
            s->e[i] = c->x_do[i] - s->est.x[i];
        }
        vis_gamma_f32(s->est.x, m);
    } else {
        float xy[4];
        const float z[2] = {c->x_do[2], c->x_do[2]};
        for (unsigned i = 0; i < 2u; ++i) {
            xy[2u * i] = self->img.xy[i][0];
            xy[2u * i + 1u] = self->img.xy[i][1];
        }
        for (unsigned i = 0; i < VIS_NS; ++i) {
            s->e[i] = s->s_d[i] - s->s[i];
        }
        vis_interaction_f32(s->est.cfg.kind, xy, z, m);
    }
    if (pbvs || s->est.cfg.kind == vis_segment) {
        s->e[3] = vis_wrap_pi_f32(s->e[3]); /* an angle: the short way round */
    }
    for (unsigned i = 0; i < VIS_NS; ++i) {
        self->mon.task_e[i] = s->e[i];
        for (unsigned j = 0; j < VIS_NS; ++j) {
            float a = 0.0f;
            for (unsigned k = 0; k < VIS_NS; ++k) {
                a += m[i][k] * jc[k][j];
            }
            jm[i][j] = a;
        }
    }
    if (pd) { /* u = g + J^T (K_P e - K_D J qdot) */
        float w[VIS_NS];
        for (unsigned i = 0; i < VIS_NS; ++i) {
            float v = 0.0f;
            for (unsigned j = 0; j < VIS_NS; ++j) {
                v += jm[i][j] * qd[j];
            }
            w[i] = c->kp[i] * s->e[i] - c->kd[i] * v;
        }
        for (unsigned j = 0; j < VIS_NS; ++j) {
            float a = 0.0f;
            for (unsigned i = 0; i < VIS_NS; ++i) {
                a += jm[i][j] * w[i];
            }
            u[j] += a;
        }
        s->status = (uint8_t)vis_ok;
    } else { /* J qdot = K e */
        kin_mat_f32_t a = {VIS_NS, VIS_NS, {{0.0f}}}, b = {VIS_NS, 1u, {{0.0f}}}, v;
        for (unsigned i = 0; i < VIS_NS; ++i) {
            b.m[i][0] = c->k[i] * s->e[i];
            for (unsigned j = 0; j < VIS_NS; ++j) {
                a.m[i][j] = jm[i][j];
            }
        }
        if (kin_solve_f32(&a, &b, &v) != kin_ok) {
            s->held += s->held < UINT32_MAX ? 1u : 0u;
            s->status = (uint8_t)vis_err_singular;
        } else {
            for (unsigned j = 0; j < VIS_NS; ++j) {
                u[j] = v.m[j][0];
            }
            s->status = (uint8_t)vis_ok;
        }
    }
    self->mon.task_status = s->status;
    for (unsigned j = 0; j < VIS_NS; ++j) {
        self->mon.qd_d_rad_s[j] = pd ? 0.0f : u[j];
    }
}

const app_ctl_vtable_t app_ctl_vis_estimate_f32 = {vis_law_init, vis_law_reset, vis_law_step, 1u,
                                                   vis_law_fast};
const app_ctl_vtable_t app_ctl_vis_pbvs_pd_f32 = {vis_law_init, vis_law_reset, vis_law_step, 1u,
                                                  vis_law_fast};
const app_ctl_vtable_t app_ctl_vis_pbvs_rv_f32 = {vis_law_init, vis_law_reset, vis_law_step, 1u,
                                                  vis_law_fast};
const app_ctl_vtable_t app_ctl_vis_ibvs_pd_f32 = {vis_law_init, vis_law_reset, vis_law_step, 1u,
                                                  vis_law_fast};
const app_ctl_vtable_t app_ctl_vis_ibvs_rv_f32 = {vis_law_init, vis_law_reset, vis_law_step, 1u,
                                                  vis_law_fast};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.vis]: read by firmware/port/host/ctl_scenario.c. */
static const char *const feature_names[] = {"points", "segment", NULL};
static const long feature_values[] = {vis_points, vis_segment};
#define L "controller.vis"
#define V4(name, member)                                                                          \
    APP_KEY_F(L, name "1", vis.member[0]), APP_KEY_F(L, name "2", vis.member[1]),               \
        APP_KEY_F(L, name "3", vis.member[2]), APP_KEY_F(L, name "4", vis.member[3])
static const app_key_t keys[] = {
    APP_KEY_E(L, "features", vis.features, feature_names, feature_values),
    APP_KEY_F(L, "a1_m", vis.a_m[0]),
    APP_KEY_F(L, "a2_m", vis.a_m[1]),
    V4("x_do_", x_do),
    APP_KEY_F(L, "p1_x_m", vis.obj_p_m[0][0]),
    APP_KEY_F(L, "p1_y_m", vis.obj_p_m[0][1]),
    APP_KEY_F(L, "p1_z_m", vis.obj_p_m[0][2]),
    APP_KEY_F(L, "p2_x_m", vis.obj_p_m[1][0]),
    APP_KEY_F(L, "p2_y_m", vis.obj_p_m[1][1]),
    APP_KEY_F(L, "p2_z_m", vis.obj_p_m[1][2]),
    V4("ks", k_s),
    V4("x_est0_", x_est0),
    V4("k", k),
    V4("kp", kp),
    V4("kd", kd),
    APP_KEY_F(L, "m3_kg", vis.m3_kg),
    APP_KEY_F(L, "g_m_s2", vis.g_m_s2),
    {L, "image_hold_periods", app_key_int, 0, APP_KEY_FIELD(vis.image_hold_periods), 0u, 0, 1,
     1000, "(periods without a new image)", NULL, NULL, "vis.image_hold_periods", NULL},
};
const app_key_table_t app_keys_vis =
    APP_KEY_TABLE(VIS, L, "a visual servoing key (docs/scenario-format.md)", keys);
#undef V4
#undef L
