/* PLANT-MODEL TEST, NOT FIRMWARE EVIDENCE: the controllers below are written inside this test, so
 * it checks the plant (host_sim/joint_tf.h) and its RK4 integration under a sampled loop, never the
 * firmware's laws. The firmware's 8.4 / 8.5 evidence is tests/loop/test_conf_joint.c (the real
 * app against the exact sampled-loop reference of tests/common/joint_ref.h).
 *
 * Single joint closed loops of Problems 8.4 and 8.5: the joint M(s) = k_m/(s(1 + s T_m))
 * (host_sim/joint_tf.h, integrated with host_sim/rk4.h, 10 substeps per period), controlled at
 * Ts = 1 ms with a zero-order hold, against the analytic step response of the manual's W(s).
 *
 * Controllers, written as explicit difference equations here (firmware/core/pid.h did not exist
 * when this test was written). Textbook PI K (1 + sT)/s = K T + K/s, discretized with the
 * integral accumulated after the output (forward Euler), u held over [t_k, t_k+1):
 *   u_k = K T e_k + I_k,   I_{k+1} = I_k + K Ts e_k.
 * 8.4: e_k = theta_r - k_TP theta_k,                       PI(K_P = 0.0013, T_P = 72 s).
 * 8.5: e_k = K_P (theta_r - k_TP theta_k) - k_TV omega_k,  PI(K_V = 8, T_V = T_m), K_P = 25.
 *
 * Bound: sampling with a ZOH acts, to first order, as a delay of Ts/2 (plus the forward-Euler
 * integral's Ts/2 on the slow integral part), so |y_sim(t) - y(t)| <~ Ts max|y'|; the tests use
 * 2 Ts max|y'| (max|y'| computed from the analytic response), i.e. twice the first-order
 * estimate, and also check the error is not absurdly small (the sampling effect is modelled). */
#include <complex.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "host_sim/joint_tf.h"
#include "host_sim/rk4.h"

#define TS 1e-3
#define NSUB 10

/* Step response of W(s) = N(s)/D(s), D with distinct roots p_i, no root at 0:
 * y(t) = N(0)/D(0) + sum_i N(p_i)/(p_i D'(p_i)) e^{p_i t}. Polynomials in ascending powers. */
typedef struct {
    int nd;                 /* degree of D, 2 or 3 */
    double num[4], den[4];  /* ascending coefficients */
    double complex p[3];    /* roots of D */
} tf_t;

static double complex poly(const double *c, int n, double complex s)
{
    double complex v = 0.0;
    for (int k = n; k >= 0; --k) {
        v = v * s + c[k];
    }
    return v;
}

static double complex dpoly(const double *c, int n, double complex s)
{
    double complex v = 0.0;
    for (int k = n; k >= 1; --k) {
        v = v * s + (double)k * c[k];
    }
    return v;
}

/* Roots of the quadratic c0 + c1 s + c2 s^2 (complex pair or two reals). */
static void quad_roots(double c0, double c1, double c2, double complex *r)
{
    const double disc = c1 * c1 - 4.0 * c2 * c0;
    const double complex sq = disc >= 0.0 ? (double complex)sqrt(disc) : (double complex)I * sqrt(-disc);
    r[0] = (-c1 + sq) / (2.0 * c2);
    r[1] = (-c1 - sq) / (2.0 * c2);
}

static void tf_roots(tf_t *w)
{
    if (w->nd == 2) {
        quad_roots(w->den[0], w->den[1], w->den[2], w->p);
        return;
    }
    /* Cubic with positive coefficients: one real negative root by bisection on [-R, 0]
     * (Cauchy bound R), then deflate to a quadratic. */
    const double *d = w->den;
    double hi = 0.0;
    double lo = -(1.0 + fmax(fabs(d[0]), fmax(fabs(d[1]), fabs(d[2]))) / fabs(d[3]));
    for (int k = 0; k < 200; ++k) {
        const double m = 0.5 * (lo + hi);
        const double fm = creal(poly(d, 3, m));
        if ((fm > 0.0) == (creal(poly(d, 3, lo)) > 0.0)) {
            lo = m;
        } else {
            hi = m;
        }
    }
    const double r = 0.5 * (lo + hi);
    /* d3 s^3 + d2 s^2 + d1 s + d0 = (s - r)(d3 s^2 + b1 s + b0) */
    const double b1 = d[2] + d[3] * r;
    const double b0 = d[1] + b1 * r;
    w->p[0] = r;
    quad_roots(b0, b1, d[3], &w->p[1]);
}

static double tf_step(const tf_t *w, double t)
{
    double complex y = w->num[0] / w->den[0];
    for (int i = 0; i < w->nd; ++i) {
        const double complex pi = w->p[i];
        y += poly(w->num, w->nd, pi) / (pi * dpoly(w->den, w->nd, pi)) * cexp(pi * t);
    }
    return creal(y);
}

/* ---------------------------------------------------------------- loop simulation */
typedef struct {
    const joint_tf_params_t *p;
    double u;
} plant_ctx_t;

static void plant_f(void *c, double t, const double *x, double *dx)
{
    (void)t;
    const plant_ctx_t *k = c;
    joint_tf_deriv(k->p, x, k->u, dx);
}

typedef enum { loop_8_4, loop_8_5 } loop_t;

/* Runs the loop for a unit step of theta_r; returns the max error against w over [0, t_end]
 * and the max |y'| of w (sampled). */
static void run_loop(loop_t which, const tf_t *w, double t_end, double *err, double *dmax,
                     double *y_end)
{
    joint_tf_params_t p;
    joint_tf_params_problem_8_4(&p);
    plant_ctx_t c = {&p, 0.0};
    rk4_t rk;
    double scratch[RK4_SCRATCH_LEN(joint_tf_nx)];
    assert_int_equal(rk4_init(&rk, joint_tf_nx, plant_f, &c, scratch, RK4_SCRATCH_LEN(joint_tf_nx)), 0);
    double x[joint_tf_nx] = {0.0, 0.0};
    const double r = 1.0;
    const double kp = which == loop_8_4 ? 0.0013 : 25.0;
    const double tp = 72.0;
    const double kv = 8.0;
    const double tv = p.t_m_s;
    double integ = 0.0;
    *err = 0.0;
    *dmax = 0.0;
    const long n = (long)(t_end / TS + 0.5);
    for (long k = 0; k < n; ++k) {
        const double t = (double)k * TS;
        const double yk = joint_tf_pos_meas_v(&p, x);
        *err = fmax(*err, fabs(x[joint_tf_x_theta] - tf_step(w, t)));
        *dmax = fmax(*dmax, fabs(tf_step(w, t + 0.5 * TS) - tf_step(w, t)) / (0.5 * TS));
        double e;
        double kk;
        double tt;
        if (which == loop_8_4) {
            e = r - yk;
            kk = kp;
            tt = tp;
        } else {
            e = kp * (r - yk) - joint_tf_vel_meas_v(&p, x);
            kk = kv;
            tt = tv;
        }
        c.u = kk * tt * e + integ;
        integ += kk * TS * e;
        for (int s = 0; s < NSUB; ++s) {
            rk4_step(&rk, t + s * (TS / NSUB), TS / NSUB, x);
        }
    }
    *y_end = x[joint_tf_x_theta];
}

/* 8.5: W(s) = 1/(1 + s/K_P + s^2/(k_m K_P K_V)) = 1/(1 + 0.04 s + 0.0025 s^2),
 * poles -8 +/- j18.33. */
static void test_p8_5(void **state)
{
    (void)state;
    tf_t w = {2, {1.0, 0.0, 0.0, 0.0}, {1.0, 1.0 / 25.0, 1.0 / (2.0 * 25.0 * 8.0), 0.0}, {0}};
    tf_roots(&w);
    /* The manual's poles, printed to 2 decimals. */
    assert_true(fabs(creal(w.p[0]) + 8.0) < 0.005);
    assert_true(fabs(fabs(cimag(w.p[0])) - 18.33) < 0.005);
    double err;
    double dmax;
    double y_end;
    run_loop(loop_8_5, &w, 2.0, &err, &dmax, &y_end);
    print_message("8.5: max |theta - W step| = %.3g rad, bound 2 Ts max|y'| = %.3g rad\n", err,
                  2.0 * TS * dmax);
    assert_true(err < 2.0 * TS * dmax);
    assert_true(err > 0.01 * TS * dmax); /* the 1 ms ZOH is there, not an exact continuous loop */
    /* Type-1 loop with integral action: zero steady error; 2 s = 16 envelope constants (1/8 s):
     * e^-16 = 1e-7 of transient, bound 1e-5 rad. */
    assert_true(fabs(y_end - 1.0) < 1e-5);
}

/* 8.4: exact W(s) = (1 + s T_P)/(1 + s T_P + s^2 (1 + s T_m)/(k_m K_P k_TP)), and the manual's
 * factorized W(s) = (1 + 72 s)/((1 + 5.161 s + 41.62 s^2)(1 + 66.66 s)), poles
 * -0.062 +/- j0.142 and -0.015. */
static void test_p8_4(void **state)
{
    (void)state;
    const double kmkp = 2.0 * 0.0013;
    tf_t w = {3, {1.0, 72.0, 0.0, 0.0}, {1.0, 72.0, 1.0 / kmkp, 7.2 / kmkp}, {0}};
    tf_roots(&w);
    /* Poles as printed (3 decimals; K_P = 0.0013 itself is rounded): within 0.002. */
    int n_real = 0;
    for (int i = 0; i < 3; ++i) {
        if (fabs(cimag(w.p[i])) < 1e-12) {
            ++n_real;
            assert_true(fabs(creal(w.p[i]) + 0.015) < 0.002);
        } else {
            assert_true(fabs(creal(w.p[i]) + 0.062) < 0.002);
            assert_true(fabs(fabs(cimag(w.p[i])) - 0.142) < 0.002);
        }
    }
    assert_int_equal(n_real, 1);
    /* The manual's factorized W: same response within 1 % of the unit step (its coefficients
     * are those of the exact W within 0.3 %). */
    tf_t wm = {3, {1.0, 72.0, 0.0, 0.0}, {1.0, 5.161 + 66.66, 41.62 + 5.161 * 66.66, 41.62 * 66.66},
               {0}};
    tf_roots(&wm);
    double dm = 0.0;
    for (int k = 0; k <= 2000; ++k) {
        dm = fmax(dm, fabs(tf_step(&w, 0.1 * k) - tf_step(&wm, 0.1 * k)));
    }
    print_message("8.4: exact vs printed W(s) step responses differ by %.3g\n", dm);
    assert_true(dm < 0.01);

    double err;
    double dmax;
    double y_end;
    run_loop(loop_8_4, &w, 500.0, &err, &dmax, &y_end);
    print_message("8.4: max |theta - W step| = %.3g rad, bound 2 Ts max|y'| = %.3g rad\n", err,
                  2.0 * TS * dmax);
    assert_true(err < 2.0 * TS * dmax);
    /* Slowest mode 1/0.015 = 67 s, residue 0.082 (the zero at -1/72 nearly cancels it): after
     * 500 s the analytic response is within 0.082 e^{-7.5} = 4.6e-5 of 1 (bound 1e-4), and the
     * simulated one within the same plus the tracking bound. */
    assert_true(fabs(tf_step(&w, 500.0) - 1.0) < 1e-4);
    assert_true(fabs(y_end - 1.0) < 1e-4 + 2.0 * TS * dmax);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_p8_5),
        cmocka_unit_test(test_p8_4),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
