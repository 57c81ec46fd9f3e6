/* arm2_plant.c - see arm2_plant.h. */
#define _GNU_SOURCE /* sincos(): one libm call for both, glibc's same algorithm as sin and cos */
#include "host_sim/arm2_plant.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* The hot path's helpers are inlined into arm2_plant_rk4 (gcc's size heuristics decline to). */
#if defined(__GNUC__)
#define HOT_INLINE static inline __attribute__((always_inline))
#else
#define HOT_INLINE static inline
#endif

void arm2_plant_params_book(arm2_plant_params_t *p)
{
    p->a1_m = 1.0;
    p->a2_m = 1.0;
    p->l1_m = 0.5;
    p->l2_m = 0.5;
    p->m_l1_kg = 50.0;
    p->m_l2_kg = 50.0;
    p->i_l1_kgm2 = 10.0;
    p->i_l2_kgm2 = 10.0;
    p->k_r1 = 100.0;
    p->k_r2 = 100.0;
    p->m_m1_kg = 5.0;
    p->m_m2_kg = 5.0;
    p->i_m1_kgm2 = 0.01;
    p->i_m2_kgm2 = 0.01;
    p->m_load_kg = 10.0;
    p->g_m_s2 = 9.81;
    p->f_v_nm_s_rad[0] = 0.0;
    p->f_v_nm_s_rad[1] = 0.0;
}

static int ge0(double x) { return isfinite(x) && x >= 0.0; }
static int gt0(double x) { return isfinite(x) && x > 0.0; }

int arm2_plant_params_check(const arm2_plant_params_t *p)
{
    if (p == NULL) {
        return -1;
    }
    return (gt0(p->a1_m) && gt0(p->a2_m) && ge0(p->l1_m) && ge0(p->l2_m) && gt0(p->m_l1_kg) &&
            gt0(p->m_l2_kg) && ge0(p->i_l1_kgm2) && ge0(p->i_l2_kgm2) && gt0(p->k_r1) &&
            gt0(p->k_r2) && ge0(p->m_m1_kg) && ge0(p->m_m2_kg) && ge0(p->i_m1_kgm2) &&
            ge0(p->i_m2_kgm2) && ge0(p->m_load_kg) && ge0(p->g_m_s2) &&
            ge0(p->f_v_nm_s_rad[0]) && ge0(p->f_v_nm_s_rad[1]))
               ? 0
               : -1;
}

/* sin and cos of one angle, the simulator's hot path (glibc's sin/cos/sincos cost ~100
 * instructions a call here, much of it saving and restoring the rounding mode). Table method:
 *   x = n pi/64 + y, |y| <= pi/128 (+ rounding), y = y0 + y1 (double-double)
 *   sin x = S cos y + C sin y,  cos x = C cos y - S sin y,  S + S_lo = sin(n pi/64), C = cos(...)
 * with S, C from host_sim/sincos_tab.h (hi + lo pairs, robot-bench gen-sincos-tab) and
 *   sin y = y0 + y1 + y0 z (s3 + z (s5 + z s7)),  cos y - 1 = z (c2 + z (c4 + z c6)),  z = y0^2
 * (Taylor; first omitted terms y^9/9! <= 4e-19 |y| and y^8/8! <= 3.3e-18: < 0.04 ulp). The big
 * terms S and C y0 are added last, everything smaller (S_lo, C_lo y0, S (cos y - 1), C (sin y - y0))
 * first, so the error is one rounding of the result plus ~0.5 ulp: < 1.5 ulp of the exact value
 * (tests/sim/test_sincos_tab.c measures it). The reduction is Sun fdlibm's (FreeBSD msun
 * e_rem_pio2.c, "Developed at SunPro ... Permission to use, copy, modify, and distribute this
 * software is freely granted, provided that this notice is preserved."), its pi/2 constants scaled
 * by 1/32, always two rounds: y0 + y1 is good to ~2^-118 |x| unless x is within 2^-60 of a
 * multiple of pi/64. fn * pio64_1 is exact for |fn| < 2^20, hence the fast range |x| < 5e4;
 * beyond it and for non-finite x, libm. n is read from the low bits of x 64/pi + 1.5 2^52, whose
 * unit in the last place is 1 (two's complement of the integer part, so n mod 128 for x < 0 too). */
#include "host_sim/sincos_tab.h"

#define SC_FAST_MAX 5e4
#define SC_INVPIO64 (6.36619772367581382433e-01 * 32.0) /* 64/pi */
#define SC_PIO64_1 (1.57079632673412561417e+00 / 32.0)  /* first 33 bits of pi/64 */
#define SC_PIO64_2 (6.07710050630396597660e-11 / 32.0)  /* next 33 bits */
#define SC_PIO64_2T (2.02226624879595063154e-21 / 32.0) /* pi/64 - (1 + 2) */
#define SC_SHIFT 6755399441055744.0                     /* 1.5 * 2^52: round to integer */
#define SC_S3 (-1.0 / 6.0)
#define SC_S5 (1.0 / 120.0)
#define SC_S7 (-1.0 / 5040.0)
#define SC_C2 (-0.5)
#define SC_C4 (1.0 / 24.0)
#define SC_C6 (-1.0 / 720.0)
#define SC_MASK (SINCOS_TAB_N - 1u)

HOT_INLINE unsigned sc_index(double t) /* t = x 64/pi + SC_SHIFT: n mod 128 from its low bits */
{
    union {
        double d;
        uint64_t u;
    } b;
    b.d = t;
    return (unsigned)(b.u & SC_MASK);
}

HOT_INLINE void sincos_fast(double x, double *s, double *c)
{
    double t, fn, r, w, rt, y0, y1, z, sy, cy, sh, sl, ch, cl;
    unsigned n;
    if (!(fabs(x) < SC_FAST_MAX)) { /* also NaN and inf */
        sincos(x, s, c);
        return;
    }
    t = x * SC_INVPIO64 + SC_SHIFT;
    fn = t - SC_SHIFT;
    r = x - fn * SC_PIO64_1; /* exact: fn has <= 20 bits, pio64_1 33 */
    w = fn * SC_PIO64_2;
    rt = r;
    r = rt - w;
    w = fn * SC_PIO64_2T - ((rt - r) - w);
    y0 = r - w;
    y1 = (r - y0) - w;
    n = sc_index(t);
    sh = sincos_tab[n][0];
    sl = sincos_tab[n][1];
    ch = sincos_tab[(n + SINCOS_TAB_N / 4u) & SC_MASK][0];
    cl = sincos_tab[(n + SINCOS_TAB_N / 4u) & SC_MASK][1];
    z = y0 * y0;
    sy = y1 + y0 * z * (SC_S3 + z * (SC_S5 + z * SC_S7)); /* sin y - y0 */
    cy = z * (SC_C2 + z * (SC_C4 + z * SC_C6)) - y0 * y1;  /* cos y - 1 */
    *s = sh + (ch * y0 + (sl + cl * y0 + sh * cy + ch * sy));
    *c = ch - (sh * y0 - (cl - sl * y0 + ch * cy - sh * sy));
}

#if defined(__GNUC__)
/* Both angles at once in SSE2 / NEON lanes (GCC vector extension): the same IEEE operations in the
 * same order as sincos_fast, so each lane is bit-identical to it (no contraction into FMA: ISO C
 * mode, -ffp-contract=off). */
typedef double sc_v2_t __attribute__((vector_size(16)));
typedef uint64_t sc_v2u_t __attribute__((vector_size(16)));

HOT_INLINE void sincos2_fast(double x0, double x1, double s[2], double c[2])
{
    enum { k_inv, k_shift, k_p1, k_p2, k_p2t, k_s3, k_s5, k_s7, k_c2, k_c4, k_c6, k_n };
    static const sc_v2_t kc[k_n] = {
        {SC_INVPIO64, SC_INVPIO64}, {SC_SHIFT, SC_SHIFT}, {SC_PIO64_1, SC_PIO64_1},
        {SC_PIO64_2, SC_PIO64_2},   {SC_PIO64_2T, SC_PIO64_2T}, {SC_S3, SC_S3},
        {SC_S5, SC_S5},             {SC_S7, SC_S7}, {SC_C2, SC_C2},
        {SC_C4, SC_C4},             {SC_C6, SC_C6}};
    /* The empty asm hides the constants' values from the optimizer, so that they are used as
     * memory operands of the vector instructions: known values, GCC rebuilds each splat from a
     * scalar load and a shuffle (two instructions) at every use. */
    const sc_v2_t *k = kc;
    const sc_v2_t x = {x0, x1};
#define invpio64 k[k_inv]
#define shift k[k_shift]
#define p1 k[k_p1]
#define p2 k[k_p2]
#define p2t k[k_p2t]
#define s3 k[k_s3]
#define s5 k[k_s5]
#define s7 k[k_s7]
#define c2 k[k_c2]
#define c4 k[k_c4]
#define c6 k[k_c6]
    sc_v2_t t, fn, r, w, rt, y0, y1, z, sy, cy, sh, sl, ch, cl, so, co;
    sc_v2u_t nb;
    unsigned n0, n1, m0, m1;
    if (!(fabs(x0) < SC_FAST_MAX && fabs(x1) < SC_FAST_MAX)) {
        sincos_fast(x0, &s[0], &c[0]);
        sincos_fast(x1, &s[1], &c[1]);
        return;
    }
    __asm__("" : "+r"(k));
    t = x * invpio64 + shift;
    fn = t - shift;
    r = x - fn * p1;
    w = fn * p2;
    rt = r;
    r = rt - w;
    w = fn * p2t - ((rt - r) - w);
    y0 = r - w;
    y1 = (r - y0) - w;
    nb = (sc_v2u_t)t;
    n0 = (unsigned)(nb[0] & SC_MASK);
    n1 = (unsigned)(nb[1] & SC_MASK);
    m0 = (n0 + SINCOS_TAB_N / 4u) & SC_MASK;
    m1 = (n1 + SINCOS_TAB_N / 4u) & SC_MASK;
    sh = (sc_v2_t){sincos_tab[n0][0], sincos_tab[n1][0]};
    sl = (sc_v2_t){sincos_tab[n0][1], sincos_tab[n1][1]};
    ch = (sc_v2_t){sincos_tab[m0][0], sincos_tab[m1][0]};
    cl = (sc_v2_t){sincos_tab[m0][1], sincos_tab[m1][1]};
    z = y0 * y0;
    sy = y1 + y0 * z * (s3 + z * (s5 + z * s7));
    cy = z * (c2 + z * (c4 + z * c6)) - y0 * y1;
    so = sh + (ch * y0 + (sl + cl * y0 + sh * cy + ch * sy));
    co = ch - (sh * y0 - (cl - sl * y0 + ch * cy - sh * sy));
    s[0] = so[0];
    s[1] = so[1];
    c[0] = co[0];
    c[1] = co[1];
#undef invpio64
#undef shift
#undef p1
#undef p2
#undef p2t
#undef s3
#undef s5
#undef s7
#undef c2
#undef c4
#undef c6
}
#else
HOT_INLINE void sincos2_fast(double x0, double x1, double s[2], double c[2])
{
    sincos_fast(x0, &s[0], &c[0]);
    sincos_fast(x1, &s[1], &c[1]);
}
#endif

/* Sines and cosines of one configuration, computed once per derivative evaluation. */
typedef struct {
    double s1, c1, s2, c2, s12, c12;
} trig_t;

HOT_INLINE void trig_of(const double q[2], trig_t *t)
{
    double s[2], c[2];
    sincos2_fast(q[0], q[1], s, c);
    t->s1 = s[0];
    t->c1 = c[0];
    t->s2 = s[1];
    t->c2 = c[1];
    /* angle addition: two sin/cos pairs instead of three */
    t->s12 = t->s1 * t->c2 + t->c1 * t->s2;
    t->c12 = t->c1 * t->c2 - t->s1 * t->s2;
}

static void jac_t(const arm2_plant_t *self, const trig_t *t, double j[2][2])
{
    j[0][0] = -self->p.a1_m * t->s1 - self->p.a2_m * t->s12;
    j[0][1] = -self->p.a2_m * t->s12;
    j[1][0] = self->p.a1_m * t->c1 + self->p.a2_m * t->c12;
    j[1][1] = self->p.a2_m * t->c12;
}

/* Forward kinematics and Jacobian from the same sines and cosines as the dynamics. */
void arm2_plant_fk(const arm2_plant_t *self, const double q_rad[2], double p_m[2])
{
    trig_t t;
    trig_of(q_rad, &t);
    p_m[0] = self->p.a1_m * t.c1 + self->p.a2_m * t.c12;
    p_m[1] = self->p.a1_m * t.s1 + self->p.a2_m * t.s12;
}

void arm2_plant_jacobian(const arm2_plant_t *self, const double q_rad[2], double j[2][2])
{
    trig_t t;
    trig_of(q_rad, &t);
    jac_t(self, &t, j);
}

void arm2_plant_tip_velocity(const arm2_plant_t *self, const double q_rad[2],
                             const double qd_rad_s[2], double v_m_s[2])
{
    double j[2][2];
    arm2_plant_jacobian(self, q_rad, j);
    v_m_s[0] = j[0][0] * qd_rad_s[0] + j[0][1] * qd_rad_s[1];
    v_m_s[1] = j[1][0] * qd_rad_s[0] + j[1][1] * qd_rad_s[1];
}

/* Jdot = d/dt J(q(t)): entries are derivatives of -a s / a c along q(t). */
static void jdot_t(const arm2_plant_t *self, const trig_t *t, const double qd[2], double jd[2][2])
{
    const double w12 = qd[0] + qd[1];
    const double a1 = self->p.a1_m, a2 = self->p.a2_m;
    jd[0][0] = -a1 * t->c1 * qd[0] - a2 * t->c12 * w12;
    jd[0][1] = -a2 * t->c12 * w12;
    jd[1][0] = -a1 * t->s1 * qd[0] - a2 * t->s12 * w12;
    jd[1][1] = -a2 * t->s12 * w12;
}

static void inertia_t(const arm2_plant_t *self, const trig_t *t, double j[2][2],
                      double b[2][2])
{
    const arm2_plant_params_t *p = &self->p;
    const double c2 = t->c2;
    int r, c;
    /* Sect. 7.3.2, term by term as in docs/book-data.md */
    b[0][0] = p->i_l1_kgm2 + p->m_l1_kg * p->l1_m * p->l1_m + p->k_r1 * p->k_r1 * p->i_m1_kgm2 +
              p->i_l2_kgm2 +
              p->m_l2_kg * (p->a1_m * p->a1_m + p->l2_m * p->l2_m + 2.0 * p->a1_m * p->l2_m * c2) +
              p->i_m2_kgm2 + p->m_m2_kg * p->a1_m * p->a1_m;
    b[0][1] = p->i_l2_kgm2 + p->m_l2_kg * (p->l2_m * p->l2_m + p->a1_m * p->l2_m * c2) +
              p->k_r2 * p->i_m2_kgm2;
    b[1][1] = p->i_l2_kgm2 + p->m_l2_kg * p->l2_m * p->l2_m + p->k_r2 * p->k_r2 * p->i_m2_kgm2;
    b[1][0] = b[0][1];
    /* tip payload: point mass, B_L = m_L J^T J */
    for (r = 0; r < 2; ++r) {
        for (c = 0; c < 2; ++c) {
            b[r][c] += p->m_load_kg * (j[0][r] * j[0][c] + j[1][r] * j[1][c]);
        }
    }
}

static void coriolis_t(const arm2_plant_t *self, const trig_t *t, double j[2][2],
                       const double qd[2], double c[2][2])
{
    const arm2_plant_params_t *p = &self->p;
    const double h = -p->m_l2_kg * p->a1_m * p->l2_m * t->s2;
    double jd[2][2];
    int r, k;
    c[0][0] = h * qd[1];
    c[0][1] = h * (qd[0] + qd[1]);
    c[1][0] = -h * qd[0];
    c[1][1] = 0.0;
    /* payload: C_L = m_L J^T Jdot (then Bdot_L - 2 C_L = m_L (Jdot^T J - J^T Jdot), skew) */
    jdot_t(self, t, qd, jd);
    for (r = 0; r < 2; ++r) {
        for (k = 0; k < 2; ++k) {
            c[r][k] += p->m_load_kg * (j[0][r] * jd[0][k] + j[1][r] * jd[1][k]);
        }
    }
}

static void gravity_t(const arm2_plant_t *self, const trig_t *t, double g_nm[2])
{
    const arm2_plant_params_t *p = &self->p;
    g_nm[0] = (p->m_l1_kg * p->l1_m + p->m_m2_kg * p->a1_m + p->m_l2_kg * p->a1_m) * p->g_m_s2 * t->c1 +
              p->m_l2_kg * p->l2_m * p->g_m_s2 * t->c12;
    g_nm[1] = p->m_l2_kg * p->l2_m * p->g_m_s2 * t->c12;
    /* payload weight m_L g along -y at the tip: g_L = J^T [0, m_L g] */
    g_nm[0] += p->m_load_kg * p->g_m_s2 * (p->a1_m * t->c1 + p->a2_m * t->c12);
    g_nm[1] += p->m_load_kg * p->g_m_s2 * p->a2_m * t->c12;
}

/* The hot path's factors (arm2_plant_pre_t), evaluated from the term-by-term functions above at
 * configurations where the trigonometric factors are exactly 0 or 1, so that they are the same
 * model by construction:
 *   t0: q = (0, pi/2): c1 = 1, s1 = 0, c2 = 0, s2 = 1, c12 = 0, s12 = 1
 *   t1: q = (0, 0):    c1 = 1, s1 = 0, c2 = 1, s2 = 0, c12 = 1, s12 = 0
 * B(t0) = B_0, B(t1) - B(t0) = B_c2. (C(t0, qd = (1, 0)) qd)_2 = h s2 qd1^2 = h. g at (c1, c12) =
 * (1, 0) and (0, 1) gives g_c1 and g_c12. */
static void precompute(arm2_plant_t *self)
{
    static const trig_t t0 = {0.0, 1.0, 1.0, 0.0, 1.0, 0.0};
    static const trig_t t1 = {0.0, 1.0, 0.0, 1.0, 0.0, 1.0};
    static const trig_t tc1 = {0.0, 1.0, 0.0, 0.0, 0.0, 0.0};
    static const trig_t tc12 = {0.0, 0.0, 0.0, 0.0, 0.0, 1.0};
    static const double qd10[2] = {1.0, 0.0};
    arm2_plant_pre_t *k = &self->pre;
    double j[2][2], b0[2][2], b1[2][2], c[2][2], g[2];
    int i;
    jac_t(self, &t0, j);
    inertia_t(self, &t0, j, b0);
    coriolis_t(self, &t0, j, qd10, c);
    k->h_kgm2 = c[1][0];
    jac_t(self, &t1, j);
    inertia_t(self, &t1, j, b1);
    k->b11_0 = b0[0][0];
    k->b11_c2 = b1[0][0] - b0[0][0];
    k->b12_0 = b0[0][1];
    k->b12_c2 = b1[0][1] - b0[0][1];
    k->b22 = b0[1][1];
    gravity_t(self, &tc1, g);
    k->g_c1_nm = g[0];
    gravity_t(self, &tc12, g);
    k->g_c12_nm = g[1];
    if (self->drive == arm2_plant_drive_torque) {
        k->tau_mode = arm2_plant_tau_torque;
    } else if (motor_elec_is_algebraic(&self->motor[0]) &&
               motor_elec_is_algebraic(&self->motor[1])) {
        k->tau_mode = arm2_plant_tau_algebraic;
    } else {
        k->tau_mode = arm2_plant_tau_dynamic;
    }
    k->nx_active = k->tau_mode == arm2_plant_tau_dynamic ? arm2_plant_nx : 4;
    for (i = 0; i < 2; ++i) {
        const motor_params_t *m = &self->motor[i];
        arm2_plant_motor_pre_t *mp = &k->motor[i];
        const double b = m->g_v * m->k_i_v_a;
        mp->ia_u_a_v = m->g_v / (m->r_a_ohm + b);
        mp->ia_w_a_s_rad = m->k_v_v_s_rad * m->k_r / (m->r_a_ohm + b);
        mp->g_v = m->g_v;
        mp->b_v_a = b;
        mp->v_max_v = m->v_max_v;
        mp->i_max_a = m->i_max_a;
        mp->kt_kr_nm_a = m->k_r * m->k_t_nm_a;
    }
}

int arm2_plant_init(arm2_plant_t *self, const arm2_plant_params_t *p, arm2_plant_drive_t drive,
                    const motor_params_t motors[2])
{
    int i;
    if (self == NULL || arm2_plant_params_check(p) != 0) {
        return -1;
    }
    if (drive != arm2_plant_drive_torque && drive != arm2_plant_drive_voltage) {
        return -1;
    }
    self->p = *p;
    self->drive = drive;
    if (drive == arm2_plant_drive_voltage) {
        if (motors == NULL) {
            return -1;
        }
        for (i = 0; i < 2; ++i) {
            self->motor[i] = motors[i];
        }
        self->motor[0].k_r = p->k_r1;
        self->motor[1].k_r = p->k_r2;
        for (i = 0; i < 2; ++i) {
            if (motor_params_check(&self->motor[i]) != 0) {
                return -1;
            }
        }
    } else {
        for (i = 0; i < 2; ++i) {
            motor_params_problem_5_2(&self->motor[i]);
        }
    }
    precompute(self);
    return 0;
}

void arm2_plant_inertia(const arm2_plant_t *self, const double q_rad[2], double b[2][2])
{
    trig_t t;
    double j[2][2];
    trig_of(q_rad, &t);
    jac_t(self, &t, j);
    inertia_t(self, &t, j, b);
}

void arm2_plant_coriolis(const arm2_plant_t *self, const double q_rad[2],
                         const double qd_rad_s[2], double c[2][2])
{
    trig_t t;
    double j[2][2];
    trig_of(q_rad, &t);
    jac_t(self, &t, j);
    coriolis_t(self, &t, j, qd_rad_s, c);
}

void arm2_plant_gravity(const arm2_plant_t *self, const double q_rad[2], double g_nm[2])
{
    trig_t t;
    trig_of(q_rad, &t);
    gravity_t(self, &t, g_nm);
}

/* Forward dynamics with the precomputed factors (the header's B_0 + c2 B_c2, h s2, g_c1, g_c12):
 *   r = tau + J^T f - C qd - F_v qd - g,  qdd = B^-1 r
 * B is SPD, so det = b11 b22 - b12^2 >= lambda_min^2 > 0 for valid parameters (Cramer's rule). */
HOT_INLINE void accel_pre(const arm2_plant_t *self, const trig_t *t, const double qd[2],
                      const double tau[2], const double f[2], double qdd[2])
{
    const arm2_plant_pre_t *k = &self->pre;
    const double b11 = k->b11_0 + k->b11_c2 * t->c2;
    const double b12 = k->b12_0 + k->b12_c2 * t->c2;
    const double b22 = k->b22;
    const double hs = k->h_kgm2 * t->s2;
    const double g2 = k->g_c12_nm * t->c12;
    const double g1 = k->g_c1_nm * t->c1 + g2;
    double r0 = tau[0] + hs * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) -
                self->p.f_v_nm_s_rad[0] * qd[0] - g1;
    double r1 = tau[1] - hs * qd[0] * qd[0] - self->p.f_v_nm_s_rad[1] * qd[1] - g2;
    double inv_det;
    if (f != NULL) {
        const double a1 = self->p.a1_m, a2 = self->p.a2_m;
        r0 += (-a1 * t->s1 - a2 * t->s12) * f[0] + (a1 * t->c1 + a2 * t->c12) * f[1];
        r1 += -a2 * t->s12 * f[0] + a2 * t->c12 * f[1];
    }
    inv_det = 1.0 / (b11 * b22 - b12 * b12);
    qdd[0] = (b22 * r0 - b12 * r1) * inv_det;
    qdd[1] = (b11 * r1 - b12 * r0) * inv_det;
}

void arm2_plant_accel(const arm2_plant_t *self, const double q_rad[2], const double qd_rad_s[2],
                      const double tau_nm[2], const double f_tip_n[2], double qdd_rad_s2[2])
{
    trig_t t;
    trig_of(q_rad, &t);
    accel_pre(self, &t, qd_rad_s, tau_nm, f_tip_n, qdd_rad_s2);
}

double arm2_plant_energy(const arm2_plant_t *self, const double *x)
{
    const arm2_plant_params_t *p = &self->p;
    const double q[2] = {x[arm2_plant_x_q1], x[arm2_plant_x_q2]};
    const double qd[2] = {x[arm2_plant_x_dq1], x[arm2_plant_x_dq2]};
    const double s1 = sin(q[0]);
    const double s12 = sin(q[0] + q[1]);
    double b[2][2], t, u;
    arm2_plant_inertia(self, q, b);
    t = 0.5 * (b[0][0] * qd[0] * qd[0] + 2.0 * b[0][1] * qd[0] * qd[1] + b[1][1] * qd[1] * qd[1]);
    /* heights: link 1 centre l1 s1, motor 2 a1 s1, link 2 centre a1 s1 + l2 s12, tip a1 s1 + a2 s12 */
    u = p->g_m_s2 * (p->m_l1_kg * p->l1_m * s1 + p->m_m2_kg * p->a1_m * s1 +
                     p->m_l2_kg * (p->a1_m * s1 + p->l2_m * s12) +
                     p->m_load_kg * (p->a1_m * s1 + p->a2_m * s12));
    return t + u;
}

/* Joint torque of algebraic motor i with the factors of arm2_plant_motor_pre_t (no division on
 * the common path; the voltage limit, rare, takes the exact reference). */
HOT_INLINE double tau_algebraic_pre(const arm2_plant_t *self, int i, double v, double qd)
{
    const arm2_plant_motor_pre_t *m = &self->pre.motor[i];
    double i_a = m->ia_u_a_v * v - m->ia_w_a_s_rad * qd;
    const double v_cmd = m->g_v * v - m->b_v_a * i_a;
    if (v_cmd > m->v_max_v || v_cmd < -m->v_max_v) {
        return motor_elec_tau_algebraic(&self->motor[i], v, self->motor[i].k_r * qd);
    }
    if (i_a > m->i_max_a) {
        i_a = m->i_max_a;
    } else if (i_a < -m->i_max_a) {
        i_a = -m->i_max_a;
    }
    return m->kt_kr_nm_a * i_a;
}

/* The input-dependent part of the drive torques, computed once per input u (once per
 * arm2_plant_rk4 call): with an algebraic motor whose voltage limit cannot act for any speed
 * (b = g_v k_i = 0, so v_cmd = g_v u, and |g_v u| <= v_max) only the current limit remains:
 * tau = kt_kr sat(ia_u u - ia_w qd, i_max), the same operations as tau_algebraic_pre. */
typedef struct {
    double u[2];
    double ia0_a[2]; /* ia_u u */
    int fast[2];
} mech_in_t;

HOT_INLINE void mech_in_of(const arm2_plant_t *self, const double u[2], mech_in_t *in)
{
    int i;
    for (i = 0; i < 2; ++i) {
        const arm2_plant_motor_pre_t *m = &self->pre.motor[i];
        const double vc = m->g_v * u[i];
        in->u[i] = u[i];
        in->ia0_a[i] = m->ia_u_a_v * u[i];
        in->fast[i] = !(m->b_v_a > 0.0) && !(vc > m->v_max_v || vc < -m->v_max_v);
    }
}

HOT_INLINE double tau_algebraic_in(const arm2_plant_t *self, const mech_in_t *in, int i,
                                   double qd)
{
    const arm2_plant_motor_pre_t *m = &self->pre.motor[i];
    double i_a;
    if (!in->fast[i]) {
        return tau_algebraic_pre(self, i, in->u[i], qd);
    }
    i_a = in->ia0_a[i] - m->ia_w_a_s_rad * qd;
    if (i_a > m->i_max_a) {
        i_a = m->i_max_a;
    } else if (i_a < -m->i_max_a) {
        i_a = -m->i_max_a;
    }
    return m->kt_kr_nm_a * i_a;
}

/* Joint torques of the torque drive or of algebraic motors (no electrical state). */
HOT_INLINE void tau_mech(const arm2_plant_t *self, const mech_in_t *in, const double qd[2],
                         double tau[2])
{
    if (self->pre.tau_mode == arm2_plant_tau_torque) {
        tau[0] = in->u[0];
        tau[1] = in->u[1];
    } else {
        tau[0] = tau_algebraic_in(self, in, 0, qd[0]);
        tau[1] = tau_algebraic_in(self, in, 1, qd[1]);
    }
}

/* Joint torques from the drive. With the dynamic voltage drive this also writes the motors'
 * electrical derivatives into dx. mech_only (a constant after inlining): the caller knows that
 * tau_mode is not dynamic. */
HOT_INLINE void drive_tau(const arm2_plant_t *self, const double *x, const mech_in_t *in,
                          const double qd[2], double *dx, double tau[2], int mech_only)
{
    int i;
    if (mech_only || self->pre.tau_mode != arm2_plant_tau_dynamic) {
        tau_mech(self, in, qd, tau);
        return;
    }
    for (i = 0; i < 2; ++i) {
        const int off = (i == 0) ? arm2_plant_x_m1 : arm2_plant_x_m2;
        motor_out_t out;
        motor_elec_deriv(&self->motor[i], x + off, in->u[i],
                         motor_speed_from_joint(&self->motor[i], qd[i]), dx + off, &out);
        tau[i] = out.tau_joint_nm;
    }
}

void arm2_plant_deriv(const arm2_plant_t *self, const double *x, const double u[2],
                      const double f_tip_n[2], double *dx, double tau_out_nm[2])
{
    const double q[2] = {x[arm2_plant_x_q1], x[arm2_plant_x_q2]};
    const double qd[2] = {x[arm2_plant_x_dq1], x[arm2_plant_x_dq2]};
    double tau[2], qdd[2];
    mech_in_t in;
    trig_t t;
    int k;
    for (k = arm2_plant_x_m1; k < arm2_plant_nx; ++k) {
        dx[k] = 0.0; /* overwritten by drive_tau with the dynamic drive */
    }
    mech_in_of(self, u, &in);
    drive_tau(self, x, &in, qd, dx, tau, 0);
    trig_of(q, &t);
    accel_pre(self, &t, qd, tau, f_tip_n, qdd);
    dx[arm2_plant_x_q1] = qd[0];
    dx[arm2_plant_x_q2] = qd[1];
    dx[arm2_plant_x_dq1] = qdd[0];
    dx[arm2_plant_x_dq2] = qdd[1];
    if (tau_out_nm != NULL) {
        tau_out_nm[0] = tau[0];
        tau_out_nm[1] = tau[1];
    }
}

void arm2_plant_tau(const arm2_plant_t *self, const double *x, const double u[2],
                    double tau_nm[2])
{
    const double qd[2] = {x[arm2_plant_x_dq1], x[arm2_plant_x_dq2]};
    double dx[arm2_plant_nx];
    mech_in_t in;
    mech_in_of(self, u, &in);
    drive_tau(self, x, &in, qd, dx, tau_nm, 0);
}

int arm2_plant_nx_active(const arm2_plant_t *self) { return self->pre.nx_active; }

HOT_INLINE void deriv_active(const arm2_plant_t *self, const double *x, const mech_in_t *in,
                             arm2_plant_tip_force_fn tip_force, const void *ctx, double *dx,
                             int mech_only)
{
    const double q[2] = {x[arm2_plant_x_q1], x[arm2_plant_x_q2]};
    const double qd[2] = {x[arm2_plant_x_dq1], x[arm2_plant_x_dq2]};
    double tau[2], qdd[2], f[2];
    trig_t t;
    drive_tau(self, x, in, qd, dx, tau, mech_only);
    trig_of(q, &t);
    if (tip_force != NULL) {
        /* forward kinematics and J qd from the same sines and cosines */
        const double a1 = self->p.a1_m, a2 = self->p.a2_m;
        const double w12 = qd[0] + qd[1];
        const double p[2] = {a1 * t.c1 + a2 * t.c12, a1 * t.s1 + a2 * t.s12};
        const double v[2] = {-a1 * t.s1 * qd[0] - a2 * t.s12 * w12,
                             a1 * t.c1 * qd[0] + a2 * t.c12 * w12};
        tip_force(ctx, p, v, f);
        accel_pre(self, &t, qd, tau, f, qdd);
    } else {
        accel_pre(self, &t, qd, tau, NULL, qdd);
    }
    dx[arm2_plant_x_q1] = qd[0];
    dx[arm2_plant_x_q2] = qd[1];
    dx[arm2_plant_x_dq1] = qdd[0];
    dx[arm2_plant_x_dq2] = qdd[1];
}

void arm2_plant_deriv_active(const arm2_plant_t *self, const double *x, const double u[2],
                             arm2_plant_tip_force_fn tip_force, const void *ctx, double *dx)
{
    mech_in_t in;
    mech_in_of(self, u, &in);
    deriv_active(self, x, &in, tip_force, ctx, dx, 0);
}

/* rk4_step (host_sim/rk4.c) over the 4 mechanical states, operation for operation (so the result
 * is bit-identical to rk4_step with arm2_plant_deriv_active), with the derivative inlined, no
 * function pointer, the input-dependent drive factors computed once and the state in a local
 * copy (no store through x in the loop, so the compiler may keep self's factors in registers). */
void arm2_plant_rk4(const arm2_plant_t *self, double *x, const double u[2],
                    arm2_plant_tip_force_fn tip_force, const void *ctx, double h_s, int n_steps)
{
    const double h2 = 0.5 * h_s;
    const double h6 = h_s / 6.0;
    double xs[4], k1[4], k2[4], k3[4], k4[4], tmp[4];
    mech_in_t in;
    int i, s;
    if (self->pre.nx_active != 4) {
        return; /* the motors' electrical states would be dropped: not this function's job */
    }
    mech_in_of(self, u, &in);
    for (i = 0; i < 4; ++i) {
        xs[i] = x[i];
    }
    for (s = 0; s < n_steps; ++s) {
        deriv_active(self, xs, &in, tip_force, ctx, k1, 1);
        for (i = 0; i < 4; ++i) {
            tmp[i] = xs[i] + h2 * k1[i];
        }
        deriv_active(self, tmp, &in, tip_force, ctx, k2, 1);
        for (i = 0; i < 4; ++i) {
            tmp[i] = xs[i] + h2 * k2[i];
        }
        deriv_active(self, tmp, &in, tip_force, ctx, k3, 1);
        for (i = 0; i < 4; ++i) {
            tmp[i] = xs[i] + h_s * k3[i];
        }
        deriv_active(self, tmp, &in, tip_force, ctx, k4, 1);
        for (i = 0; i < 4; ++i) {
            xs[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }
    for (i = 0; i < 4; ++i) {
        x[i] = xs[i];
    }
}
