/* Tests of firmware/core/arm2 (the controller's arm model, float).
 *
 * References are independent of the code under test: the book's b_ij written out term by term
 * from docs/book-data.md "Ch. 7" in double (payload as a point mass through J^T J), the manual's
 * S7.3 regressor as printed, Problem 7.6's configuration-invariant b_A11, finite differences.
 * Float bounds are stated as multiples of FLT_EPSILON times the sum of the magnitudes of the
 * terms (the rounding error of a sum of products of rounded factors is below a few eps of that
 * sum; 64 eps leaves room for the sinf/cosf error of ~1 ulp times the argument scale). A wrong
 * term gives a relative error of order 1e-2..1, far above these bounds.
 */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/core/arm2.h"

#define N_RANDOM 1000

/* Book data (docs/book-data.md "Ch. 7", book data, unverified), kept in this one place. */
static arm2_params_t book_params(void)
{
    arm2_params_t p;
    p.a1_m = 1.0f;
    p.a2_m = 1.0f;
    p.l1_m = 0.5f;
    p.l2_m = 0.5f;
    p.m_l1_kg = 50.0f;
    p.m_l2_kg = 50.0f;
    p.i_l1_kgm2 = 10.0f;
    p.i_l2_kgm2 = 10.0f;
    p.k_r1 = 100.0f;
    p.k_r2 = 100.0f;
    p.m_m1_kg = 5.0f;
    p.m_m2_kg = 5.0f;
    p.i_m1_kgm2 = 0.01f;
    p.i_m2_kgm2 = 0.01f;
    p.m_load_kg = 10.0f;
    p.g_m_s2 = 9.81f;
    return p;
}

/* Parameters that differ per link, so a swapped index cannot go unnoticed. */
static arm2_params_t odd_params(void)
{
    arm2_params_t p;
    p.a1_m = 0.9f;
    p.a2_m = 0.7f;
    p.l1_m = 0.4f;
    p.l2_m = 0.3f;
    p.m_l1_kg = 20.0f;
    p.m_l2_kg = 12.0f;
    p.i_l1_kgm2 = 1.5f;
    p.i_l2_kgm2 = 0.8f;
    p.k_r1 = 50.0f;
    p.k_r2 = 30.0f;
    p.m_m1_kg = 3.0f;
    p.m_m2_kg = 2.0f;
    p.i_m1_kgm2 = 0.002f;
    p.i_m2_kgm2 = 0.003f;
    p.m_load_kg = 4.0f;
    p.g_m_s2 = 9.81f;
    return p;
}

static uint32_t rng_state = 12345u;
static float urand(float lo, float hi) /* xorshift32, deterministic */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return lo + (hi - lo) * (float)(rng_state >> 8) * (1.0f / 16777216.0f);
}

#define D(x) ((double)(x))
#define EPS64 (64.0 * (double)FLT_EPSILON)

/* Independent double reference: book b_ij (docs/book-data.md) without payload, plus the payload
 * as a point mass m_L at the tip: B_L = m_L J^T J, g_L = m_L g J^T [0 1]^T. */
static void ref_model(const arm2_params_t *p, const double q[2], double b[2][2], double g[2])
{
    const double a1 = p->a1_m, a2 = p->a2_m, l1 = p->l1_m, l2 = p->l2_m;
    const double ml1 = p->m_l1_kg, ml2 = p->m_l2_kg, il1 = p->i_l1_kgm2, il2 = p->i_l2_kgm2;
    const double kr1 = p->k_r1, kr2 = p->k_r2, mm2 = p->m_m2_kg;
    const double im1 = p->i_m1_kgm2, im2 = p->i_m2_kgm2, ml = p->m_load_kg, g0 = p->g_m_s2;
    const double c1 = cos(q[0]), c2 = cos(q[1]), c12 = cos(q[0] + q[1]);
    const double s1 = sin(q[0]), s12 = sin(q[0] + q[1]);
    double j[2][2];
    int r, c;
    b[0][0] = il1 + ml1 * l1 * l1 + kr1 * kr1 * im1 + il2 +
              ml2 * (a1 * a1 + l2 * l2 + 2.0 * a1 * l2 * c2) + im2 + mm2 * a1 * a1;
    b[0][1] = il2 + ml2 * (l2 * l2 + a1 * l2 * c2) + kr2 * im2;
    b[1][1] = il2 + ml2 * l2 * l2 + kr2 * kr2 * im2;
    b[1][0] = b[0][1];
    g[0] = (ml1 * l1 + mm2 * a1 + ml2 * a1) * g0 * c1 + ml2 * l2 * g0 * c12;
    g[1] = ml2 * l2 * g0 * c12;
    j[0][0] = -a1 * s1 - a2 * s12;
    j[0][1] = -a2 * s12;
    j[1][0] = a1 * c1 + a2 * c12;
    j[1][1] = a2 * c12;
    for (r = 0; r < 2; ++r) {
        for (c = 0; c < 2; ++c) {
            b[r][c] += ml * (j[0][r] * j[0][c] + j[1][r] * j[1][c]);
        }
        g[r] += ml * g0 * j[1][r];
    }
}

static void test_init_rejects_bad_params(void **state)
{
    arm2_f32_t m;
    arm2_params_t p = book_params();
    (void)state;
    assert_int_equal(arm2_init_f32(NULL, &p), arm2_err_null);
    assert_int_equal(arm2_init_f32(&m, NULL), arm2_err_null);
    p.a1_m = 0.0f;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_err_param);
    p = book_params();
    p.i_m2_kgm2 = -1e-3f;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_err_param);
    p = book_params();
    p.m_l2_kg = NAN;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_err_param);
    p = book_params();
    assert_int_equal(arm2_init_f32(&m, &p), arm2_ok);
    assert_int_equal(arm2_set_load_f32(&m, -1.0f), arm2_err_param);
    assert_int_equal(arm2_set_load_f32(&m, INFINITY), arm2_err_param);
    assert_int_equal(arm2_set_load_f32(&m, 2.0f), arm2_ok);
    assert_true(fabsf(m.p.m_load_kg - 2.0f) <= 0.0f); /* stored exactly */
}

/* Book data, q2 = 0, no payload: b11 = 10 + 12.5 + 100 + 10 + 50 (1 + 0.25 + 1) + 0.01 + 5
 * = 250.01, b12 = 10 + 50 (0.25 + 0.5) + 1 = 48.5, b22 = 10 + 12.5 + 100 = 122.5 (hand-derived
 * from the b_ij of Sect. 7.3.2). g at q = 0: g1 = (25 + 5 + 50) 9.81 + 25 9.81 = 1030.05,
 * g2 = 245.25. Bound: 4 eps relative (a handful of float roundings on values ~ 1e2..1e3). */
static void test_book_numbers(void **state)
{
    arm2_f32_t m;
    arm2_params_t p = book_params();
    arm2_mat2_f32_t b;
    float g[2];
    const float q0[2] = {0.0f, 0.0f};
    (void)state;
    p.m_load_kg = 0.0f;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_ok);
    arm2_inertia_f32(&m, q0, &b);
    arm2_gravity_f32(&m, q0, g);
    assert_float_equal(b.m[0][0], 250.01f, 4.0f * FLT_EPSILON * 250.01f);
    assert_float_equal(b.m[0][1], 48.5f, 4.0f * FLT_EPSILON * 48.5f);
    assert_float_equal(b.m[1][1], 122.5f, 4.0f * FLT_EPSILON * 122.5f);
    assert_float_equal(g[0], 1030.05f, 4.0f * FLT_EPSILON * 1030.05f);
    assert_float_equal(g[1], 245.25f, 4.0f * FLT_EPSILON * 245.25f);
}

/* B and g against the independent double reference, and B symmetric positive definite
 * (b11 > 0 and det > 0; for these parameters det >= ~1e4 kg^2 m^4, far from 0). */
static void check_b_g(const arm2_params_t *p)
{
    arm2_f32_t m;
    int n, r, c;
    assert_int_equal(arm2_init_f32(&m, p), arm2_ok);
    for (n = 0; n < N_RANDOM; ++n) {
        const float q[2] = {urand(-3.2f, 3.2f), urand(-3.2f, 3.2f)};
        const double qd[2] = {(double)q[0], (double)q[1]};
        double bref[2][2], gref[2];
        arm2_mat2_f32_t b;
        float g[2];
        double det;
        ref_model(p, qd, bref, gref);
        arm2_inertia_f32(&m, q, &b);
        arm2_gravity_f32(&m, q, g);
        for (r = 0; r < 2; ++r) {
            for (c = 0; c < 2; ++c) {
                /* bound: 64 eps of b11 (the largest entry, all terms positive) */
                assert_true(fabs((double)b.m[r][c] - bref[r][c]) <= EPS64 * bref[0][0]);
            }
            /* bound: 64 eps of the gravity scale sum |coef| g (the terms before cosines) */
            assert_true(fabs((double)g[r] - gref[r]) <=
                        EPS64 * (double)(m.g1_coef + m.s2 * p->g_m_s2));
        }
        assert_true(b.m[0][1] - b.m[1][0] <= 0.0f && b.m[1][0] - b.m[0][1] <= 0.0f);
        det = (double)b.m[0][0] * (double)b.m[1][1] - (double)b.m[0][1] * (double)b.m[1][0];
        assert_true(b.m[0][0] > 0.0f);
        assert_true(det > 0.0);
    }
}

static void test_inertia_gravity_vs_reference(void **state)
{
    arm2_params_t p = book_params();
    (void)state;
    check_b_g(&p);
    p.m_load_kg = 0.0f;
    check_b_g(&p);
    p = odd_params();
    check_b_g(&p);
}

/* Problem 7.6: b_A11 = b11 + b22 - 2 b12 = I_l1 + m_l1 l1^2 + k_r1^2 I_m1 + m_l2 a1^2
 * + (1 - k_r2)^2 I_m2 + m_m2 a1^2 is configuration invariant (no payload). Bound 64 eps of b11
 * (cancellation of the c2 terms leaves rounding of order eps b11). */
static void test_problem_7_6_invariant(void **state)
{
    arm2_f32_t m;
    arm2_params_t p = odd_params();
    int n;
    double ba11;
    (void)state;
    p.m_load_kg = 0.0f;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_ok);
    ba11 = D(p.i_l1_kgm2) + D(p.m_l1_kg) * D(p.l1_m) * D(p.l1_m) +
           D(p.k_r1) * D(p.k_r1) * D(p.i_m1_kgm2) + D(p.m_l2_kg) * D(p.a1_m) * D(p.a1_m) +
           (1.0 - D(p.k_r2)) * (1.0 - D(p.k_r2)) * D(p.i_m2_kgm2) +
           D(p.m_m2_kg) * D(p.a1_m) * D(p.a1_m);
    for (n = 0; n < N_RANDOM; ++n) {
        const float q[2] = {urand(-3.2f, 3.2f), urand(-3.2f, 3.2f)};
        arm2_mat2_f32_t b;
        arm2_inertia_f32(&m, q, &b);
        assert_true(fabs((double)(b.m[0][0] + b.m[1][1] - 2.0f * b.m[0][1]) - ba11) <=
                    EPS64 * (double)b.m[0][0]);
    }
}

/* Problem 7.2: qd^T (Bdot - 2C) qd = 0. Analytic Bdot: bound 64 eps of |h| |qd|^2 times 4 (the
 * largest products in the quadratic form). Central differences of B along q(t) = q + qd t with
 * step dt = 1e-2 s: truncation dt^2/6 |B'''| <= dt^2/6 * 2 a1 S2' |qd|^3 and rounding
 * eps |b11| / dt; the bound below is twice their sum. */
static void test_bdot_minus_2c(void **state)
{
    arm2_f32_t m;
    arm2_params_t p = book_params();
    int n, r, c;
    (void)state;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_ok);
    for (n = 0; n < N_RANDOM; ++n) {
        const float q[2] = {urand(-3.2f, 3.2f), urand(-3.2f, 3.2f)};
        const float qd[2] = {urand(-3.0f, 3.0f), urand(-3.0f, 3.0f)};
        const float dt = 1e-2f;
        const float qp[2] = {q[0] + qd[0] * dt, q[1] + qd[1] * dt};
        const float qm[2] = {q[0] - qd[0] * dt, q[1] - qd[1] * dt};
        arm2_mat2_f32_t bd, cc, bp, bm;
        double quad = 0.0, scale;
        const double hmax = (double)(p.a1_m * m.s2);
        const double qn = fabs((double)qd[0]) + fabs((double)qd[1]);
        arm2_inertia_dot_f32(&m, q, qd, &bd);
        arm2_coriolis_f32(&m, q, qd, &cc);
        arm2_inertia_f32(&m, qp, &bp);
        arm2_inertia_f32(&m, qm, &bm);
        for (r = 0; r < 2; ++r) {
            for (c = 0; c < 2; ++c) {
                const double n_rc = (double)bd.m[r][c] - 2.0 * (double)cc.m[r][c];
                const double fd = ((double)bp.m[r][c] - (double)bm.m[r][c]) / (2.0 * (double)dt);
                const double bound = 2.0 * ((double)(dt * dt) / 6.0 * 2.0 * hmax * qn * qn * qn +
                                            (double)FLT_EPSILON * (double)bp.m[0][0] / (double)dt);
                quad += (double)qd[r] * n_rc * (double)qd[c];
                assert_true(fabs((double)bd.m[r][c] - fd) <= bound);
            }
        }
        scale = 4.0 * hmax * qn * qn * qn;
        assert_true(fabs(quad) <= EPS64 * scale + 1e-30);
    }
}

/* The manual's S7.3 regressor, as printed (Problem 7.4), in double. */
static void ref_s73(const arm2_params_t *p, const double q[2], const double qd[2],
                    const double qdd[2], double y[2][5])
{
    const double a1 = p->a1_m, a2 = p->a2_m, kr2 = p->k_r2, g = p->g_m_s2;
    const double c1 = cos(q[0]), c2 = cos(q[1]), s2 = sin(q[1]), c12 = cos(q[0] + q[1]);
    y[0][0] = a1 * qdd[0] + g * c1;
    y[0][1] = qdd[0];
    y[0][2] = (2.0 * a1 * c2 + a2) * qdd[0] + (a1 * c2 + a2) * qdd[1] -
              2.0 * a1 * s2 * qd[0] * qd[1] - a1 * s2 * qd[1] * qd[1] + g * c12;
    y[0][3] = qdd[0] + qdd[1];
    y[0][4] = qdd[0] + kr2 * qdd[1];
    y[1][0] = 0.0;
    y[1][1] = 0.0;
    y[1][2] = a2 * qdd[1] + (a1 * c2 + a2) * qdd[0] + a1 * s2 * qd[0] * qd[0] + g * c12;
    y[1][3] = qdd[1] + qdd[0];
    y[1][4] = kr2 * kr2 * qdd[1] + kr2 * qdd[0];
}

/* Y pi = B qdd_r + C(q, qd) qd_r + g (Slotine-Li), at random states, with and without payload,
 * and Y(q, qd, qd, qdd) = S7.3. Bound: 64 eps of the sum of |terms| of the full model
 * |B||qdd_r| + |C||qd_r| + |g|, which bounds the rounding of both sides. */
static void check_regressor(const arm2_params_t *p)
{
    arm2_f32_t m;
    int n, i, k;
    assert_int_equal(arm2_init_f32(&m, p), arm2_ok);
    for (n = 0; n < N_RANDOM; ++n) {
        const float q[2] = {urand(-3.2f, 3.2f), urand(-3.2f, 3.2f)};
        const float qd[2] = {urand(-5.0f, 5.0f), urand(-5.0f, 5.0f)};
        const float qdr[2] = {urand(-5.0f, 5.0f), urand(-5.0f, 5.0f)};
        const float qddr[2] = {urand(-20.0f, 20.0f), urand(-20.0f, 20.0f)};
        arm2_regressor_f32_t y;
        arm2_mat2_f32_t b, c;
        float g[2], pi[ARM2_N_PI], tau[2];
        arm2_regressor_f32(&m, q, qd, qdr, qddr, &y);
        arm2_pi_f32(&m, pi);
        arm2_inertia_f32(&m, q, &b);
        arm2_coriolis_f32(&m, q, qd, &c);
        arm2_gravity_f32(&m, q, g);
        for (i = 0; i < 2; ++i) {
            double ypi = 0.0, full, scale;
            for (k = 0; k < ARM2_N_PI; ++k) {
                ypi += (double)y.y[i][k] * (double)pi[k];
            }
            full = D(b.m[i][0]) * D(qddr[0]) + D(b.m[i][1]) * D(qddr[1]) +
                   D(c.m[i][0]) * D(qdr[0]) + D(c.m[i][1]) * D(qdr[1]) + D(g[i]);
            scale = fabs(D(b.m[i][0]) * D(qddr[0])) + fabs(D(b.m[i][1]) * D(qddr[1])) +
                    fabs(D(c.m[i][0]) * D(qdr[0])) + fabs(D(c.m[i][1]) * D(qdr[1])) +
                    D(m.g1_coef + m.s2 * p->g_m_s2);
            assert_true(fabs(ypi - full) <= EPS64 * scale);
        }
        /* qd_r = qd, qdd_r = qdd: the S7.3 regressor. Bound: 64 eps of the term magnitudes
         * (k_r2^2 |qdd| is the largest entry). */
        {
            const double qq[2] = {D(q[0]), D(q[1])}, qv[2] = {D(qd[0]), D(qd[1])};
            const double qa[2] = {D(qddr[0]), D(qddr[1])};
            double yr[2][5];
            const double ysc = (double)(p->k_r2 * p->k_r2) * 40.0 + 100.0 + (double)p->g_m_s2;
            arm2_regressor_f32(&m, q, qd, qd, qddr, &y);
            ref_s73(p, qq, qv, qa, yr);
            for (i = 0; i < 2; ++i) {
                for (k = 0; k < ARM2_N_PI; ++k) {
                    assert_true(fabs((double)y.y[i][k] - yr[i][k]) <= EPS64 * ysc);
                }
            }
        }
        /* Payload column (Problem 8.14): model(m_L) = Y pi(0) + m_L y_L. Same bound, on the
         * inverse dynamics with qd_r = qd. */
        {
            arm2_f32_t m0 = m;
            float pi0[ARM2_N_PI], yl[2], tau_full[2];
            assert_int_equal(arm2_set_load_f32(&m0, 0.0f), arm2_ok);
            arm2_pi_f32(&m0, pi0);
            arm2_regressor_f32(&m, q, qd, qd, qddr, &y);
            arm2_load_regressor_f32(&m, &y, yl);
            arm2_inverse_dynamics_f32(&m, q, qd, qddr, tau_full);
            for (i = 0; i < 2; ++i) {
                double v = D(p->m_load_kg) * D(yl[i]);
                double sc = fabs(v);
                for (k = 0; k < ARM2_N_PI; ++k) {
                    v += (double)y.y[i][k] * (double)pi0[k];
                    sc += fabs((double)y.y[i][k] * (double)pi0[k]);
                }
                assert_true(fabs(v - (double)tau_full[i]) <= EPS64 * sc);
            }
        }
        arm2_inverse_dynamics_f32(&m, q, qd, qddr, tau);
        (void)tau;
    }
}

static void test_regressor(void **state)
{
    arm2_params_t p = book_params();
    (void)state;
    check_regressor(&p);
    p = odd_params();
    check_regressor(&p);
}

/* FK vs Jacobian vs Jdot qd by central differences in float: step 1e-2 rad; truncation
 * h^2/6 |p'''| <= h^2/6 (a1 + a2) |dq|^3 and rounding eps (a1 + a2) / h; bound twice the sum. */
static void test_kinematics_finite_differences(void **state)
{
    arm2_f32_t m;
    arm2_params_t p = odd_params();
    int n, r, c;
    (void)state;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_ok);
    for (n = 0; n < N_RANDOM; ++n) {
        const float q[2] = {urand(-3.2f, 3.2f), urand(-3.2f, 3.2f)};
        const float qd[2] = {urand(-2.0f, 2.0f), urand(-2.0f, 2.0f)};
        const float h = 1e-2f;
        const double reach = (double)(p.a1_m + p.a2_m);
        arm2_mat2_f32_t j, jp, jm;
        float pp[2], pm[2], jd[2], p0[2];
        arm2_jacobian_f32(&m, q, &j);
        for (c = 0; c < 2; ++c) {
            float qp[2] = {q[0], q[1]}, qm[2] = {q[0], q[1]};
            qp[c] += h;
            qm[c] -= h;
            arm2_fk_f32(&m, qp, pp);
            arm2_fk_f32(&m, qm, pm);
            for (r = 0; r < 2; ++r) {
                const double fd = ((double)pp[r] - (double)pm[r]) / (2.0 * (double)h);
                const double bound = 2.0 * ((double)(h * h) / 6.0 * reach +
                                            (double)FLT_EPSILON * reach / (double)h);
                assert_true(fabs((double)j.m[r][c] - fd) <= bound);
            }
        }
        /* p = (x, y) with |p| <= a1 + a2: FK sanity, |p| - distance law of cosines. */
        arm2_fk_f32(&m, q, p0);
        {
            const double d2 = (double)(p.a1_m * p.a1_m + p.a2_m * p.a2_m) +
                              2.0 * (double)(p.a1_m * p.a2_m) * cos((double)q[1]);
            /* bound: 16 eps of reach^2 (squares of rounded coordinates) */
            assert_true(fabs((double)(p0[0] * p0[0] + p0[1] * p0[1]) - d2) <=
                        16.0 * (double)FLT_EPSILON * reach * reach);
        }
        /* Jdot qd = d/dt (J(q + qd t)) qd at t = 0 */
        {
            const float qp[2] = {q[0] + qd[0] * h, q[1] + qd[1] * h};
            const float qm[2] = {q[0] - qd[0] * h, q[1] - qd[1] * h};
            const double qn = fabs((double)qd[0]) + fabs((double)qd[1]);
            arm2_jacobian_f32(&m, qp, &jp);
            arm2_jacobian_f32(&m, qm, &jm);
            arm2_jdot_qd_f32(&m, q, qd, jd);
            for (r = 0; r < 2; ++r) {
                const double vp = D(jp.m[r][0]) * D(qd[0]) + D(jp.m[r][1]) * D(qd[1]);
                const double vm = D(jm.m[r][0]) * D(qd[0]) + D(jm.m[r][1]) * D(qd[1]);
                const double fd = (vp - vm) / (2.0 * (double)h);
                const double bound = 2.0 * ((double)(h * h) / 6.0 * reach * qn * qn * qn * qn +
                                            (double)FLT_EPSILON * reach * qn / (double)h);
                assert_true(fabs((double)jd[r] - fd) <= bound);
            }
        }
    }
}

/* The *_trig_f32 forms promise the same bits as their q forms (arm2.h), so a law may switch to
 * them without changing a single output: compared with memcmp (exact), over the whole circle
 * and beyond it (|q| up to 10 rad, where sinf/cosf reduce the argument). The shared sines and
 * cosines themselves are within 2 FLT_EPSILON of the double functions (glibc's and newlib's
 * sinf/cosf are accurate to about 1 ulp; a swapped angle is off by order 1). */
static void test_trig_forms_match_q_forms(void **state)
{
    arm2_f32_t m;
    arm2_params_t p = odd_params();
    int n;
    (void)state;
    assert_int_equal(arm2_init_f32(&m, &p), arm2_ok);
    for (n = 0; n < N_RANDOM; ++n) {
        const float q[2] = {urand(-10.0f, 10.0f), urand(-10.0f, 10.0f)};
        const float qd[2] = {urand(-5.0f, 5.0f), urand(-5.0f, 5.0f)};
        const double q12 = (double)(q[0] + q[1]);
        const double want[6] = {cos(D(q[0])), sin(D(q[0])), cos(D(q[1])),
                                sin(D(q[1])), cos(q12),     sin(q12)};
        arm2_trig_f32_t t;
        arm2_mat2_f32_t a, b;
        float va[2], vb[2];
        int i;
        arm2_trig_f32(q, &t);
        {
            const float got[6] = {t.c1, t.s1, t.c2, t.s2, t.c12, t.s12};
            for (i = 0; i < 6; ++i) {
                assert_true(fabs(D(got[i]) - want[i]) <= 2.0 * (double)FLT_EPSILON);
            }
        }
        arm2_fk_f32(&m, q, va);
        arm2_fk_trig_f32(&m, &t, vb);
        assert_memory_equal(va, vb, sizeof va);
        arm2_jacobian_f32(&m, q, &a);
        arm2_jacobian_trig_f32(&m, &t, &b);
        assert_memory_equal(&a, &b, sizeof a);
        arm2_jdot_qd_f32(&m, q, qd, va);
        arm2_jdot_qd_trig_f32(&m, &t, qd, vb);
        assert_memory_equal(va, vb, sizeof va);
        arm2_inertia_f32(&m, q, &a);
        arm2_inertia_trig_f32(&m, &t, &b);
        assert_memory_equal(&a, &b, sizeof a);
        arm2_coriolis_f32(&m, q, qd, &a);
        arm2_coriolis_trig_f32(&m, &t, qd, &b);
        assert_memory_equal(&a, &b, sizeof a);
        arm2_gravity_f32(&m, q, va);
        arm2_gravity_trig_f32(&m, &t, vb);
        assert_memory_equal(va, vb, sizeof va);
    }
}

/* arm2_trig_sum_f32: q1, q2 as arm2_trig_f32 (bit-equal: the same sinf / cosf), q1 + q2 from the
 * sum formulas. Bound on the q12 pair against double sin / cos of the float sum q1 + q2 (as
 * arm2_trig_f32 forms it): 6 FLT_EPSILON absolute. s12 = s1 c2 + c1 s2 carries the errors of its
 * four factors, each of sinf / cosf within 1 ulp of 1 = FLT_EPSILON (newlib's and glibc's
 * accuracy, taken at its largest), times factors <= 1: 4 FLT_EPSILON; and three roundings (two
 * products, one sum) of <= FLT_EPSILON / 2: 1.5 FLT_EPSILON; total 5.5, rounded up. Over a grid of
 * 201 x 201 angles in [-2 pi, 2 pi]. */
static void test_trig_sum_form(void **state)
{
    (void)state;
    double worst = 0.0;
    for (int i = 0; i <= 200; ++i) {
        for (int k = 0; k <= 200; ++k) {
            const float q[2] = {(float)(-6.283185307 + 0.0628318531 * i),
                                (float)(-6.283185307 + 0.0628318531 * k)};
            arm2_trig_f32_t a, b;
            arm2_trig_f32(q, &a);
            arm2_trig_sum_f32(q, &b);
            assert_true(fabsf(a.s1 - b.s1) <= 0.0f && fabsf(a.c1 - b.c1) <= 0.0f);
            assert_true(fabsf(a.s2 - b.s2) <= 0.0f && fabsf(a.c2 - b.c2) <= 0.0f);
            const double q12 = (double)(q[0] + q[1]);
            worst = fmax(worst, fmax(fabs((double)b.s12 - sin(q12)), fabs((double)b.c12 - cos(q12))));
        }
    }
    print_message("arm2_trig_sum_f32: worst |q12 pair - double| = %.3g (bound %.3g)\n", worst,
                  6.0 * (double)FLT_EPSILON);
    assert_true(worst <= 6.0 * (double)FLT_EPSILON);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_rejects_bad_params),
        cmocka_unit_test(test_book_numbers),
        cmocka_unit_test(test_inertia_gravity_vs_reference),
        cmocka_unit_test(test_problem_7_6_invariant),
        cmocka_unit_test(test_bdot_minus_2c),
        cmocka_unit_test(test_regressor),
        cmocka_unit_test(test_kinematics_finite_differences),
        cmocka_unit_test(test_trig_forms_match_q_forms),
        cmocka_unit_test(test_trig_sum_form),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
