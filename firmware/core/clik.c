/* Closed-loop inverse kinematics (Sect. 3.7), one Euler step a period. See clik.h for the
 * contract. Each law fills x, e and qdot of out from self->q; clik_step_f32 integrates. */
#include "firmware/core/clik.h"

#include <math.h>
#include <stddef.h>

static int all_finite(const float *v, unsigned n)
{
    for (unsigned i = 0u; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static void error_of(const clik_f32_t *self, const float *x_d, clik_out_f32_t *out)
{
    for (unsigned i = 0u; i < self->r; i++) {
        out->e[i] = x_d[i] - out->x[i];
    }
}

/* v = xdot_d + K e, the right-hand side of (3.70) and (3.72) */
static void feedforward_plus_feedback(const clik_f32_t *self, const float *xdot_d,
                                      const clik_out_f32_t *out, float *v)
{
    for (unsigned i = 0u; i < self->r; i++) {
        v[i] = xdot_d[i] + self->cfg.k[i] * out->e[i];
    }
}

/* ----------------------------------------------------------------- Problem 3.21, eq. (3.72)
 * qdot = J^+ (xdot_d + K e) + (I - J^+ J) k_0 (dw/dq)^T, by kin_pinv_solve_f32 (one 2 x 2 solve:
 * the projector is never formed). */
static clik_status_t law_planar_pinv(clik_f32_t *self, const float *x_d, const float *xdot_d,
                                     clik_out_f32_t *out)
{
    const clik_cfg_t *cfg = &self->cfg;
    const unsigned n = self->n;
    kin_origins_f32_t o;
    kin_mat_f32_t j;
    if (kin_planar_fk_f32(&cfg->planar, self->q, &o, &j) != kin_ok) {
        return clik_err_singular; /* unreachable: q is kept finite */
    }
    out->x[0] = o.p_m[n][0];
    out->x[1] = o.p_m[n][1];
    error_of(self, x_d, out);
    float qdot_0[KIN_MAX_JOINTS] = {0.0f, 0.0f, 0.0f, 0.0f};
    const float *null_term = NULL;
    if (cfg->has_obstacle) {
        kin_dist_f32_t d;
        const kin_status_t st = kin_planar_obstacle_f32(&cfg->planar, &o, &cfg->obstacle, &d);
        out->dist_m = d.d_m;
        if (cfg->k0 > 0.0f) {
            if (st == kin_ok) {
                for (unsigned i = 0u; i < n; i++) {
                    qdot_0[i] = cfg->k0 * d.grad[i];
                }
                null_term = qdot_0;
            } else {
                self->err.obstacle++;
            }
        }
    }
    float v[CLIK_MAX_TASK];
    feedforward_plus_feedback(self, xdot_d, out, v);
    return (kin_pinv_solve_f32(&j, v, null_term, out->qdot) == kin_ok) ? clik_ok
                                                                          : clik_err_singular;
}

/* ----------------------------------------------------------------- Problem 3.22 a, eq. (3.70)
 * qdot = J_A^-1 (xdot_d + K e), J_A of (S3.3). */
static clik_status_t law_scara_inverse(clik_f32_t *self, const float *x_d, const float *xdot_d,
                                       clik_out_f32_t *out)
{
    kin_mat_f32_t ja;
    if (kin_scara_fk_f32(&self->cfg.scara, self->q, out->x, &ja) != kin_ok) {
        return clik_err_singular; /* unreachable: q is kept finite */
    }
    error_of(self, x_d, out);
    float v[CLIK_MAX_TASK];
    feedforward_plus_feedback(self, xdot_d, out, v);
    kin_mat_f32_t b;
    b.rows = 4u;
    b.cols = 1u;
    for (unsigned i = 0u; i < 4u; i++) {
        b.m[i][0] = v[i];
    }
    if (kin_solve_f32(&ja, &b, &b) != kin_ok) {
        return clik_err_singular;
    }
    for (unsigned i = 0u; i < 4u; i++) {
        out->qdot[i] = b.m[i][0];
    }
    return clik_ok;
}

/* ----------------------------------------------------------------- Problem 3.22 b, eq. (3.76)
 * qdot = J_A^T K e: no inverse, no feedforward. */
static clik_status_t law_scara_transpose(clik_f32_t *self, const float *x_d, const float *xdot_d,
                                         clik_out_f32_t *out)
{
    (void)xdot_d;
    kin_mat_f32_t ja;
    if (kin_scara_fk_f32(&self->cfg.scara, self->q, out->x, &ja) != kin_ok) {
        return clik_err_singular; /* unreachable: q is kept finite */
    }
    error_of(self, x_d, out);
    float ke[CLIK_MAX_TASK];
    for (unsigned i = 0u; i < 4u; i++) {
        ke[i] = self->cfg.k[i] * out->e[i];
    }
    for (unsigned c = 0u; c < 4u; c++) {
        float s = 0.0f;
        for (unsigned i = 0u; i < 4u; i++) {
            s += ja.m[i][c] * ke[i];
        }
        out->qdot[c] = s;
    }
    return clik_ok;
}

typedef clik_status_t (*law_fn)(clik_f32_t *self, const float *x_d, const float *xdot_d,
                                clik_out_f32_t *out);

typedef struct {
    law_fn step;
    unsigned n; /* joints; 0: the planar arm's own n */
    unsigned r; /* task dimension */
} law_row_t;

static const law_row_t laws[clik_kind_count] = {
    [clik_planar_pinv] = {law_planar_pinv, 0u, 2u},
    [clik_scara_inverse] = {law_scara_inverse, 4u, 4u},
    [clik_scara_transpose] = {law_scara_transpose, 4u, 4u},
};

/* ----------------------------------------------------------------- configuration */

static int gains_ok(const clik_cfg_t *cfg, unsigned r)
{
    for (unsigned i = 0u; i < r; i++) {
        if (!isfinite(cfg->k[i]) || !(cfg->k[i] > 0.0f)) {
            return 0;
        }
    }
    return 1;
}

static int arm_ok(const clik_cfg_t *cfg)
{
    if (cfg->kind == clik_planar_pinv) {
        kin_planar_f32_t copy;
        if (cfg->planar.n < 2u ||
            kin_planar_init_f32(&copy, cfg->planar.n, cfg->planar.a_m) != kin_ok) {
            return 0;
        }
        if (!isfinite(cfg->k0) || cfg->k0 < 0.0f || (cfg->k0 > 0.0f && !cfg->has_obstacle)) {
            return 0;
        }
        const kin_circle_f32_t *o = &cfg->obstacle;
        return !cfg->has_obstacle ||
               (all_finite(o->c_m, 2u) && isfinite(o->r_m) && o->r_m >= 0.0f);
    }
    kin_scara_f32_t copy;
    return kin_scara_init_f32(&copy, cfg->scara.a1_m, cfg->scara.a2_m) == kin_ok;
}

/* Euler stability (clik.h): k_i dt < 2, or for the transpose law the trace bound */
static int stable(const clik_cfg_t *cfg, unsigned r)
{
    if (cfg->kind == clik_scara_transpose) {
        const float a1 = cfg->scara.a1_m;
        const float a2 = cfg->scara.a2_m;
        const float tr = fmaxf(cfg->k[0], cfg->k[1]) * ((a1 + a2) * (a1 + a2) + a2 * a2) +
                         cfg->k[2] + 3.0f * cfg->k[3];
        return cfg->dt_s * tr < 2.0f;
    }
    for (unsigned i = 0u; i < r; i++) {
        if (!(cfg->k[i] * cfg->dt_s < 2.0f)) {
            return 0;
        }
    }
    return 1;
}

clik_status_t clik_init_f32(clik_f32_t *self, const clik_cfg_t *cfg, const float *q_0)
{
    if (self == NULL || cfg == NULL || q_0 == NULL) {
        return clik_err_null;
    }
    if ((unsigned)cfg->kind >= (unsigned)clik_kind_count) {
        return clik_err_param;
    }
    const law_row_t *row = &laws[cfg->kind];
    if (!isfinite(cfg->dt_s) || !(cfg->dt_s > 0.0f) || cfg->dt_s > 1.0f ||
        !gains_ok(cfg, row->r) || !arm_ok(cfg)) {
        return clik_err_param;
    }
    const unsigned n = (row->n != 0u) ? row->n : cfg->planar.n;
    if (!all_finite(q_0, n)) {
        return clik_err_param;
    }
    if (!stable(cfg, row->r)) {
        return clik_err_unstable;
    }
    self->cfg = *cfg;
    self->n = n;
    self->r = row->r;
    for (unsigned i = 0u; i < KIN_MAX_JOINTS; i++) {
        self->q[i] = (i < n) ? q_0[i] : 0.0f;
        self->q_c[i] = 0.0f;
    }
    self->err.singular = 0u;
    self->err.input = 0u;
    self->err.obstacle = 0u;
    return clik_ok;
}

clik_status_t clik_reset_f32(clik_f32_t *self, const float *q_0)
{
    if (self == NULL || q_0 == NULL) {
        return clik_err_null;
    }
    if (!all_finite(q_0, self->n)) {
        return clik_err_param;
    }
    for (unsigned i = 0u; i < self->n; i++) {
        self->q[i] = q_0[i];
        self->q_c[i] = 0.0f;
    }
    return clik_ok;
}

/* ----------------------------------------------------------------- the step */

clik_status_t clik_step_f32(clik_f32_t *self, const float *x_d, const float *xdot_d,
                            clik_out_f32_t *out)
{
    if (self == NULL || x_d == NULL || xdot_d == NULL || out == NULL) {
        return clik_err_null;
    }
    for (unsigned i = 0u; i < KIN_MAX_JOINTS; i++) {
        out->qdot[i] = 0.0f;
    }
    for (unsigned i = 0u; i < CLIK_MAX_TASK; i++) {
        out->x[i] = 0.0f;
        out->e[i] = 0.0f;
    }
    out->dist_m = 0.0f;
    clik_status_t st;
    if (!all_finite(x_d, self->r) || !all_finite(xdot_d, self->r)) {
        self->err.input++;
        st = clik_err_input;
    } else {
        st = laws[self->cfg.kind].step(self, x_d, xdot_d, out);
        if (st == clik_ok && !all_finite(out->qdot, self->n)) {
            st = clik_err_singular;
        }
        if (st != clik_ok) {
            self->err.singular++;
        }
    }
    for (unsigned i = 0u; i < self->n; i++) {
        if (st == clik_ok) {
            /* compensated (Kahan) sum: q_c carries the low part that q's rounding dropped */
            const float y = self->cfg.dt_s * out->qdot[i] - self->q_c[i];
            const float t = self->q[i] + y;
            self->q_c[i] = (t - self->q[i]) - y;
            self->q[i] = t;
        } else {
            out->qdot[i] = 0.0f;
        }
        out->q[i] = self->q[i];
    }
    for (unsigned i = self->n; i < KIN_MAX_JOINTS; i++) {
        out->q[i] = 0.0f;
    }
    return st;
}
