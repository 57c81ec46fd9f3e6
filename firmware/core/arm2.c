/* arm2.c - two-link planar arm model, float. Contract and equations in arm2.h. */
#include "firmware/core/arm2.h"

#include <math.h>
#include <stddef.h>

static int finite_ge0(float x) { return isfinite(x) && x >= 0.0f; }
static int finite_gt0(float x) { return isfinite(x) && x > 0.0f; }

static int params_valid(const arm2_params_t *p)
{
    return finite_gt0(p->a1_m) && finite_gt0(p->a2_m) && finite_ge0(p->l1_m) &&
           finite_ge0(p->l2_m) && finite_gt0(p->m_l1_kg) && finite_gt0(p->m_l2_kg) &&
           finite_ge0(p->i_l1_kgm2) && finite_ge0(p->i_l2_kgm2) && finite_gt0(p->k_r1) &&
           finite_gt0(p->k_r2) && finite_ge0(p->m_m1_kg) && finite_ge0(p->m_m2_kg) &&
           finite_ge0(p->i_m1_kgm2) && finite_ge0(p->i_m2_kgm2) && finite_ge0(p->m_load_kg) &&
           finite_ge0(p->g_m_s2);
}

/* Augmented link 2 = link 2 + tip payload (Problem 7.5 / 8.11): first moment and inertia about
 * joint 2; the other q-independent terms of b11 and the gravity coefficient of joint 1. */
static void derive(arm2_f32_t *self)
{
    const arm2_params_t *p = &self->p;
    const float m2 = p->m_l2_kg + p->m_load_kg;
    self->s2 = p->m_l2_kg * p->l2_m + p->m_load_kg * p->a2_m;
    self->j2 = p->i_l2_kgm2 + p->m_l2_kg * p->l2_m * p->l2_m + p->m_load_kg * p->a2_m * p->a2_m;
    self->b11_const = p->i_l1_kgm2 + p->m_l1_kg * p->l1_m * p->l1_m +
                      p->k_r1 * p->k_r1 * p->i_m1_kgm2 + p->i_m2_kgm2 +
                      (p->m_m2_kg + m2) * p->a1_m * p->a1_m + self->j2;
    self->g1_coef = (p->m_l1_kg * p->l1_m + (p->m_m2_kg + m2) * p->a1_m) * p->g_m_s2;
}

arm2_status_t arm2_init_f32(arm2_f32_t *self, const arm2_params_t *p)
{
    if (self == NULL || p == NULL) {
        return arm2_err_null;
    }
    if (!params_valid(p)) {
        return arm2_err_param;
    }
    self->p = *p;
    derive(self);
    return arm2_ok;
}

arm2_status_t arm2_set_load_f32(arm2_f32_t *self, float m_load_kg)
{
    if (self == NULL) {
        return arm2_err_null;
    }
    if (!finite_ge0(m_load_kg)) {
        return arm2_err_param;
    }
    self->p.m_load_kg = m_load_kg;
    derive(self);
    return arm2_ok;
}

void arm2_trig_f32(const float q_rad[2], arm2_trig_f32_t *t)
{
    /* q read once: a store to *t may alias q_rad, and reading q_rad again after it would keep
     * the compiler from pairing each sinf with its cosf (one sincosf per angle). */
    const float q1 = q_rad[0];
    const float q2 = q_rad[1];
    const float q12 = q1 + q2;
    t->c1 = cosf(q1);
    t->s1 = sinf(q1);
    t->c2 = cosf(q2);
    t->s2 = sinf(q2);
    t->c12 = cosf(q12);
    t->s12 = sinf(q12);
}

void arm2_trig_sum_f32(const float q_rad[2], arm2_trig_f32_t *t)
{
    const float q1 = q_rad[0];
    const float q2 = q_rad[1];
    const float c1 = cosf(q1);
    const float s1 = sinf(q1);
    const float c2 = cosf(q2);
    const float s2 = sinf(q2);
    t->c1 = c1;
    t->s1 = s1;
    t->c2 = c2;
    t->s2 = s2;
    t->c12 = c1 * c2 - s1 * s2;
    t->s12 = s1 * c2 + c1 * s2;
}

/* The model's formulas, from the sines and cosines they need: the q forms compute only those,
 * the *_trig_f32 forms take them from arm2_trig_f32_t, so both return the same bits. */
static void fk_sc(const arm2_f32_t *self, float c1, float s1, float c12, float s12, float p_m[2])
{
    p_m[0] = self->p.a1_m * c1 + self->p.a2_m * c12;
    p_m[1] = self->p.a1_m * s1 + self->p.a2_m * s12;
}

static void jacobian_sc(const arm2_f32_t *self, float c1, float s1, float c12, float s12,
                        arm2_mat2_f32_t *j)
{
    const float a2s12 = self->p.a2_m * s12;
    const float a2c12 = self->p.a2_m * c12;
    j->m[0][0] = -self->p.a1_m * s1 - a2s12;
    j->m[0][1] = -a2s12;
    j->m[1][0] = self->p.a1_m * c1 + a2c12;
    j->m[1][1] = a2c12;
}

/* d/dt of J qd at fixed qd: the centripetal tip acceleration
 * Jdot qd = -[a1 c1 qd1^2 + a2 c12 w12^2, a1 s1 qd1^2 + a2 s12 w12^2], w12 = qd1 + qd2. */
static void jdot_qd_sc(const arm2_f32_t *self, float c1, float s1, float c12, float s12,
                       const float qd_rad_s[2], float jdqd_m_s2[2])
{
    const float w1s = qd_rad_s[0] * qd_rad_s[0];
    const float w12 = qd_rad_s[0] + qd_rad_s[1];
    const float w12s = w12 * w12;
    jdqd_m_s2[0] = -(self->p.a1_m * c1 * w1s + self->p.a2_m * c12 * w12s);
    jdqd_m_s2[1] = -(self->p.a1_m * s1 * w1s + self->p.a2_m * s12 * w12s);
}

static void inertia_c(const arm2_f32_t *self, float c2, arm2_mat2_f32_t *b)
{
    const float a1s2c2 = self->p.a1_m * self->s2 * c2;
    const float kr2im2 = self->p.k_r2 * self->p.i_m2_kgm2;
    b->m[0][0] = self->b11_const + 2.0f * a1s2c2;
    b->m[0][1] = self->j2 + a1s2c2 + kr2im2;
    b->m[1][0] = b->m[0][1];
    b->m[1][1] = self->j2 + self->p.k_r2 * kr2im2;
}

static float h_coef(const arm2_f32_t *self, float sin_q2)
{
    return -self->p.a1_m * self->s2 * sin_q2;
}

static void coriolis_s(const arm2_f32_t *self, float sin_q2, const float qd_rad_s[2],
                       arm2_mat2_f32_t *c)
{
    const float h = h_coef(self, sin_q2);
    c->m[0][0] = h * qd_rad_s[1];
    c->m[0][1] = h * (qd_rad_s[0] + qd_rad_s[1]);
    c->m[1][0] = -h * qd_rad_s[0];
    c->m[1][1] = 0.0f;
}

static void gravity_c(const arm2_f32_t *self, float c1, float c12, float g_nm[2])
{
    const float g2 = self->s2 * self->p.g_m_s2 * c12;
    g_nm[0] = self->g1_coef * c1 + g2;
    g_nm[1] = g2;
}

void arm2_fk_f32(const arm2_f32_t *self, const float q_rad[2], float p_m[2])
{
    const float q12 = q_rad[0] + q_rad[1];
    fk_sc(self, cosf(q_rad[0]), sinf(q_rad[0]), cosf(q12), sinf(q12), p_m);
}

void arm2_fk_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, float p_m[2])
{
    fk_sc(self, t->c1, t->s1, t->c12, t->s12, p_m);
}

void arm2_jacobian_f32(const arm2_f32_t *self, const float q_rad[2], arm2_mat2_f32_t *j)
{
    const float q12 = q_rad[0] + q_rad[1];
    jacobian_sc(self, cosf(q_rad[0]), sinf(q_rad[0]), cosf(q12), sinf(q12), j);
}

void arm2_jacobian_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, arm2_mat2_f32_t *j)
{
    jacobian_sc(self, t->c1, t->s1, t->c12, t->s12, j);
}

void arm2_jdot_qd_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                      float jdqd_m_s2[2])
{
    const float q12 = q_rad[0] + q_rad[1];
    jdot_qd_sc(self, cosf(q_rad[0]), sinf(q_rad[0]), cosf(q12), sinf(q12), qd_rad_s, jdqd_m_s2);
}

void arm2_jdot_qd_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t,
                           const float qd_rad_s[2], float jdqd_m_s2[2])
{
    jdot_qd_sc(self, t->c1, t->s1, t->c12, t->s12, qd_rad_s, jdqd_m_s2);
}

void arm2_inertia_f32(const arm2_f32_t *self, const float q_rad[2], arm2_mat2_f32_t *b)
{
    inertia_c(self, cosf(q_rad[1]), b);
}

void arm2_inertia_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, arm2_mat2_f32_t *b)
{
    inertia_c(self, t->c2, b);
}

void arm2_coriolis_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                       arm2_mat2_f32_t *c)
{
    coriolis_s(self, sinf(q_rad[1]), qd_rad_s, c);
}

void arm2_coriolis_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t,
                            const float qd_rad_s[2], arm2_mat2_f32_t *c)
{
    coriolis_s(self, t->s2, qd_rad_s, c);
}

void arm2_inertia_dot_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                          arm2_mat2_f32_t *bdot)
{
    const float hq2 = h_coef(self, sinf(q_rad[1])) * qd_rad_s[1];
    bdot->m[0][0] = 2.0f * hq2;
    bdot->m[0][1] = hq2;
    bdot->m[1][0] = hq2;
    bdot->m[1][1] = 0.0f;
}

void arm2_gravity_f32(const arm2_f32_t *self, const float q_rad[2], float g_nm[2])
{
    gravity_c(self, cosf(q_rad[0]), cosf(q_rad[0] + q_rad[1]), g_nm);
}

void arm2_gravity_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, float g_nm[2])
{
    gravity_c(self, t->c1, t->c12, g_nm);
}

void arm2_inverse_dynamics_f32(const arm2_f32_t *self, const float q_rad[2],
                               const float qd_rad_s[2], const float qdd_rad_s2[2],
                               float tau_nm[2])
{
    arm2_mat2_f32_t b;
    arm2_mat2_f32_t c;
    float g[2];
    int i;
    arm2_inertia_f32(self, q_rad, &b);
    arm2_coriolis_f32(self, q_rad, qd_rad_s, &c);
    arm2_gravity_f32(self, q_rad, g);
    for (i = 0; i < 2; ++i) {
        tau_nm[i] = b.m[i][0] * qdd_rad_s2[0] + b.m[i][1] * qdd_rad_s2[1] +
                    c.m[i][0] * qd_rad_s[0] + c.m[i][1] * qd_rad_s[1] + g[i];
    }
}

/* Problem 7.4, S7.2, from the augmented links of the book (eq. 7.83), with the payload added to
 * augmented link 2's mass only (Problem 8.11). */
void arm2_pi_f32(const arm2_f32_t *self, float pi[ARM2_N_PI])
{
    const arm2_params_t *p = &self->p;
    const float m1 = p->m_l1_kg + p->m_m2_kg;
    const float m1lc1 = p->m_l1_kg * (p->l1_m - p->a1_m);
    const float i1 = p->i_l1_kgm2 + p->m_l1_kg * (p->l1_m - p->a1_m) * (p->l1_m - p->a1_m);
    const float m2 = p->m_l2_kg + p->m_load_kg;
    const float m2lc2 = p->m_l2_kg * (p->l2_m - p->a2_m);
    const float i2 = p->i_l2_kgm2 + p->m_l2_kg * (p->l2_m - p->a2_m) * (p->l2_m - p->a2_m);
    pi[0] = p->a1_m * m1 + m1lc1 + p->a1_m * m2;
    pi[1] = p->a1_m * m1lc1 + i1 + p->k_r1 * p->k_r1 * p->i_m1_kgm2;
    pi[2] = p->a2_m * m2 + m2lc2;
    pi[3] = p->a2_m * m2lc2 + i2;
    pi[4] = p->i_m2_kgm2;
}

/* Problem 8.14: the S7.3 regressor with qd -> qd_r in the Coriolis products and qdd -> qdd_r. */
void arm2_regressor_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                        const float qd_r_rad_s[2], const float qdd_r_rad_s2[2],
                        arm2_regressor_f32_t *y)
{
    const float a1 = self->p.a1_m;
    const float a2 = self->p.a2_m;
    const float kr2 = self->p.k_r2;
    const float g = self->p.g_m_s2;
    const float c2 = cosf(q_rad[1]);
    const float s2 = sinf(q_rad[1]);
    const float gc1 = g * cosf(q_rad[0]);
    const float gc12 = g * cosf(q_rad[0] + q_rad[1]);
    const float r1 = qdd_r_rad_s2[0];
    const float r2 = qdd_r_rad_s2[1];
    const float a1s2 = a1 * s2;

    y->y[0][0] = a1 * r1 + gc1;
    y->y[0][1] = r1;
    y->y[0][2] = (2.0f * a1 * c2 + a2) * r1 + (a1 * c2 + a2) * r2 -
                 a1s2 * (qd_r_rad_s[0] * qd_rad_s[1] + qd_rad_s[0] * qd_r_rad_s[1] +
                         qd_rad_s[1] * qd_r_rad_s[1]) +
                 gc12;
    y->y[0][3] = r1 + r2;
    y->y[0][4] = r1 + kr2 * r2;
    y->y[1][0] = 0.0f;
    y->y[1][1] = 0.0f;
    y->y[1][2] = (a1 * c2 + a2) * r1 + a2 * r2 + a1s2 * qd_rad_s[0] * qd_r_rad_s[0] + gc12;
    y->y[1][3] = r1 + r2;
    y->y[1][4] = kr2 * r1 + kr2 * kr2 * r2;
}

void arm2_load_regressor_f32(const arm2_f32_t *self, const arm2_regressor_f32_t *y,
                             float y_load[2])
{
    int i;
    for (i = 0; i < 2; ++i) {
        y_load[i] = self->p.a1_m * y->y[i][0] + self->p.a2_m * y->y[i][2];
    }
}
