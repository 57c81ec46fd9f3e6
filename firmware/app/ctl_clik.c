/* Closed-loop inverse kinematics as the controller's reference generator (Siciliano et al.,
 * Sect. 3.7; manual Problems 3.21 and 3.22), for a kinematic plant: the arm is an integrator
 * q' = u, so the command is the joint velocity (wire_mode_velocity, rad/s; the SCARA's joint 3
 * m/s; servo[j].u_max is its clamp).
 *
 * Every period k (t_k = k T_s, T_s = APP_TS_S):
 *   x_d(t) = x0 + s(t - t0) (x1 - x0), xdot_d = sdot (x1 - x0), s the harmonic timing law
 *   (traj_harmonic_f32, 0 -> 1 in tf_s: both problems' law);
 *   the block (firmware/core/clik.h) from its posture q_k: e_k = x_d - x(q_k), qdot_k by the
 *   kind's law, q_(k+1) = q_k + T_s qdot_k;
 *   u_j = qdot_k,j + kq (q_k,j - q_j measured).
 * The block integrates its own posture (the manual's schemes, Figs. S3.3, S3.6, S3.8: the CLIK is
 * a reference generator); the plant, started at the same posture and integrating the same
 * velocity held over the period, follows it one period later up to the float rounding of the
 * block's sum, which kq > 0 would trade for the encoders' quantization (kq = 0 in the manual's
 * scenarios: docs/kinematics.md). A period the block holds (singular J, non-finite input) sends
 * u = 0 and counts in the block's err.
 * The monitor's q_d / qd_d are the block's q_k / qdot_k (the joint reference it generates).
 * Skipped periods: the block is the reference of a plant that integrates whatever command it
 * holds, so it must integrate every period too. A step n periods after the last one (the port
 * skipped n - 1 periods, e.g. a late wake-up in real time) first steps the block for the missed
 * periods (x_d at their times), then for this one; the plant held the last command over them,
 * so the two differ by T |u_k - u_(k-1)| ~ T^2 |qdd| per missed period instead of T |u|. At most
 * APP_CLIK_MAX_CATCHUP periods are caught up (counted in catch_up); a longer jump or one backwards
 * steps once (counted in gaps).
 * Restart: after app_init the block starts at the start posture (the plant's, to its double
 * rounding); after a reset that follows steps (a fault clear: app_clear_fault) at the measured
 * posture, so the arm is not sent back to the start (bumpless, as the other laws restart from the
 * current measurement).
 *
 *   clik_pinv       n_joints = 3 planar arm (a1..a3), r = 2: eq. (3.72) with the null-space term
 *                   (3.55) of gain k0 on the distance from the obstacle (Solution 3.9);
 *   clik_inverse    the SCARA (a1, a2), r = 4, eq. (3.70) with the analytical Jacobian;
 *   clik_transpose  the same, eq. (3.76).
 * Start posture: the inverse kinematics of x_d(0) (Sect. 2.12.1 with phi0_rad for the planar arm,
 * Solution 2.20 for the SCARA), elbow as configured; the plant's scenario starts there too.
 * Cost: the block's step (clikstep rows of make bench) + one sine-cosine pair. */
#include <math.h>

#include "firmware/app/ctl_clik.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

/* The block's kind of a law of this family. */
static clik_kind_t kind_of(app_ctl_kind_t k)
{
    return k == app_ctl_clik_pinv ? clik_planar_pinv
           : k == app_ctl_clik_inverse ? clik_scara_inverse
                                       : clik_scara_transpose;
}

static app_status_t clik_law_init(app_t *self)
{
    const app_clik_cfg_t *c = &self->cfg.clik;
    app_clik_state_t *s = &self->cs.clik;
    const clik_kind_t kind = kind_of(self->cfg.ctl);
    const unsigned n = self->cfg.n_joints;
    const unsigned r = kind == clik_planar_pinv ? 2u : 4u;
    if (n != (kind == clik_planar_pinv ? 3u : 4u)) {
        return app_err_joints;
    }
    int ok = in_range(c->k0, 0.0f, 1e4f) && in_range(c->obst_r_m, 0.0f, 10.0f) &&
             in_range(c->kq, 0.0f, 500.0f) && in_range(c->phi0_rad, -10.0f, 10.0f) &&
             c->obstacle <= 1u && c->elbow <= 1u;
    for (unsigned i = 0; i < CLIK_MAX_TASK; ++i) {
        ok = ok && (i >= r || in_range(c->k[i], 1e-6f, 1e4f)) && in_range(c->x0[i], -10.0f, 10.0f) &&
             in_range(c->x1[i], -10.0f, 10.0f);
    }
    for (unsigned i = 0; i < 2u; ++i) {
        ok = ok && in_range(c->obst_c_m[i], -10.0f, 10.0f);
    }
    for (unsigned j = 0; j < (kind == clik_planar_pinv ? n : 2u); ++j) {
        ok = ok && in_range(c->a_m[j], 1e-6f, 10.0f);
    }
    if (!ok) {
        return app_err_gain;
    }
    if (!in_range(c->t0_s, 0.0f, 1e6f) ||
        traj_harmonic_f32_init(&s->law, 0.0f, 1.0f, c->tf_s) != traj_status_ok) {
        return app_err_traj;
    }
    clik_cfg_t b = {0};
    b.kind = kind;
    b.dt_s = APP_TS_S;
    for (unsigned i = 0; i < r; ++i) {
        b.k[i] = c->k[i];
    }
    const kin_elbow_t elbow = c->elbow != 0u ? kin_elbow_down : kin_elbow_up;
    kin_status_t ks;
    if (kind == clik_planar_pinv) {
        ks = kin_planar_init_f32(&b.planar, n, c->a_m);
        b.has_obstacle = c->obstacle != 0u;
        b.obstacle.c_m[0] = c->obst_c_m[0];
        b.obstacle.c_m[1] = c->obst_c_m[1];
        b.obstacle.r_m = c->obst_r_m;
        b.k0 = c->k0;
        if (ks == kin_ok) {
            ks = kin_planar3_ik_f32(&b.planar, c->x0[0], c->x0[1], c->phi0_rad, elbow, s->q_0);
        }
    } else {
        ks = kin_scara_init_f32(&b.scara, c->a_m[0], c->a_m[1]);
        if (ks == kin_ok) {
            ks = kin_scara_ik_f32(&b.scara, c->x0, elbow, s->q_0);
        }
    }
    if (ks != kin_ok) {
        return ks == kin_err_unreachable ? app_err_traj : app_err_gain;
    }
    if (clik_init_f32(&s->blk, &b, s->q_0) != clik_ok) {
        return app_err_gain; /* a range the block checks, or its Euler stability bound */
    }
    self->cs.out_mode = (uint8_t)wire_mode_velocity;
    return app_ok;
}

static void clik_law_reset(app_t *self)
{
    app_clik_state_t *s = &self->cs.clik;
    (void)clik_reset_f32(&s->blk, s->q_0); /* q_0 was accepted by the init */
    for (unsigned i = 0; i < CLIK_MAX_TASK; ++i) {
        s->x_d[i] = 0.0f;
        s->x[i] = 0.0f;
        s->e[i] = 0.0f;
    }
    s->dist_m = 0.0f;
    s->status = (uint8_t)clik_ok;
    s->started = 0u;
    s->last_cycle = 0u;
}

/* x_d and xdot_d at the law's time of period cycle. */
static void desired(const app_t *self, uint32_t cycle, float x_d[CLIK_MAX_TASK],
                    float xdot_d[CLIK_MAX_TASK])
{
    const app_clik_cfg_t *c = &self->cfg.clik;
    const app_clik_state_t *s = &self->cs.clik;
    const traj_point_f32_t sp =
        traj_harmonic_f32_eval(&s->law, (float)cycle * APP_TS_S - c->t0_s);
    for (unsigned i = 0; i < s->blk.r; ++i) {
        const float d = c->x1[i] - c->x0[i];
        x_d[i] = c->x0[i] + sp.q_rad * d;
        xdot_d[i] = sp.qd_rad_s * d;
    }
}

static void clik_law_step(app_t *self, float u[APP_MAX_JOINTS])
{
    const app_clik_cfg_t *c = &self->cfg.clik;
    app_clik_state_t *s = &self->cs.clik;
    const unsigned n = s->blk.n, r = s->blk.r;
    const uint32_t cycle = self->mon.cycle;
    float xdot_d[CLIK_MAX_TASK];
    clik_out_f32_t out;
    /* the periods the port skipped since the last step (the header): the block steps for them */
    const uint32_t gap = s->started ? cycle - s->last_cycle : 1u;
    if (gap - 1u >= APP_CLIK_MAX_CATCHUP) { /* 0 (a repeat or backwards) or too long */
        s->gaps += (s->started && s->gaps < UINT32_MAX) ? 1u : 0u;
    } else {
        for (uint32_t k = gap - 1u; k > 0u; --k) {
            desired(self, cycle - k, s->x_d, xdot_d);
            (void)clik_step_f32(&s->blk, s->x_d, xdot_d, &out); /* a hold is counted in blk.err */
            s->catch_up += s->catch_up < UINT32_MAX ? 1u : 0u;
        }
    }
    if (!s->started && s->ran) { /* restarted by a clear: from where the arm is */
        float q_m[KIN_MAX_JOINTS];
        for (unsigned j = 0; j < n; ++j) {
            q_m[j] = self->mon.q_rad[j];
        }
        (void)clik_reset_f32(&s->blk, q_m); /* a non-finite measurement keeps the block's q */
    }
    s->started = 1u;
    s->ran = 1u;
    s->last_cycle = cycle;
    desired(self, cycle, s->x_d, xdot_d);
    float q_k[KIN_MAX_JOINTS];
    for (unsigned j = 0; j < n; ++j) {
        q_k[j] = s->blk.q[j];
    }
    const clik_status_t st = clik_step_f32(&s->blk, s->x_d, xdot_d, &out);
    s->status = (uint8_t)st;
    for (unsigned i = 0; i < r; ++i) {
        s->x[i] = out.x[i];
        s->e[i] = out.e[i];
    }
    s->dist_m = out.dist_m;
    for (unsigned i = 0; i < CLIK_MAX_TASK && i < APP_TASK_MAX; ++i) {
        self->mon.task_d[i] = i < r ? s->x_d[i] : 0.0f;
        self->mon.task[i] = i < r ? s->x[i] : 0.0f;
        self->mon.task_e[i] = i < r ? s->e[i] : 0.0f;
    }
    self->mon.task_dist_m = s->dist_m;
    self->mon.task_status = s->status;
    for (unsigned j = 0; j < n; ++j) {
        const float v = st == clik_ok ? out.qdot[j] : 0.0f;
        u[j] = v + c->kq * (q_k[j] - self->mon.q_rad[j]);
        self->mon.q_d_rad[j] = q_k[j];
        self->mon.qd_d_rad_s[j] = v;
        self->mon.qdd_d_rad_s2[j] = 0.0f;
    }
}

const app_ctl_vtable_t app_ctl_clik_pinv_f32 = {clik_law_init, clik_law_reset, clik_law_step, 1u, NULL};
const app_ctl_vtable_t app_ctl_clik_inverse_f32 = {clik_law_init, clik_law_reset, clik_law_step,
                                                   1u, NULL};
const app_ctl_vtable_t app_ctl_clik_transpose_f32 = {clik_law_init, clik_law_reset, clik_law_step,
                                                     1u, NULL};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.clik]: read by firmware/port/host/ctl_scenario.c. */
static const char *const elbow_names[] = {"up", "down", NULL};
static const long elbow_values[] = {kin_elbow_up, kin_elbow_down};
static const char *const bool_names[] = {"0", "1", "false", "true", "no", "yes", NULL};
static const long bool_values[] = {0, 1, 0, 1, 0, 1};
#define L "controller.clik"
static const app_key_t keys[] = {
    APP_KEY_F(L, "k1", clik.k[0]),
    APP_KEY_F(L, "k2", clik.k[1]),
    APP_KEY_F(L, "k3", clik.k[2]),
    APP_KEY_F(L, "k4", clik.k[3]),
    APP_KEY_F(L, "k0", clik.k0),
    APP_KEY_F(L, "a1_m", clik.a_m[0]),
    APP_KEY_F(L, "a2_m", clik.a_m[1]),
    APP_KEY_F(L, "a3_m", clik.a_m[2]),
    APP_KEY_F(L, "a4_m", clik.a_m[3]),
    APP_KEY_E(L, "obstacle", clik.obstacle, bool_names, bool_values),
    APP_KEY_F(L, "obst_x_m", clik.obst_c_m[0]),
    APP_KEY_F(L, "obst_y_m", clik.obst_c_m[1]),
    APP_KEY_F(L, "obst_r_m", clik.obst_r_m),
    APP_KEY_F(L, "x0_1", clik.x0[0]),
    APP_KEY_F(L, "x0_2", clik.x0[1]),
    APP_KEY_F(L, "x0_3", clik.x0[2]),
    APP_KEY_F(L, "x0_4", clik.x0[3]),
    APP_KEY_F(L, "x1_1", clik.x1[0]),
    APP_KEY_F(L, "x1_2", clik.x1[1]),
    APP_KEY_F(L, "x1_3", clik.x1[2]),
    APP_KEY_F(L, "x1_4", clik.x1[3]),
    APP_KEY_F(L, "phi0_rad", clik.phi0_rad),
    APP_KEY_E(L, "elbow", clik.elbow, elbow_names, elbow_values),
    APP_KEY_F(L, "t0_s", clik.t0_s),
    APP_KEY_F(L, "tf_s", clik.tf_s),
    APP_KEY_F(L, "kq", clik.kq),
};
const app_key_table_t app_keys_clik =
    APP_KEY_TABLE(CLIK, L, "a closed-loop inverse kinematics key (docs/scenario-format.md)", keys);
#undef L
