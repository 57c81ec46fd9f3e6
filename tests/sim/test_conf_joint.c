/* Conformance of the independent-joint controllers (manual Problems 8.4-8.7, 8.11) in the
 * in-process closed loop (tests/harness/harness.h): the real scenario files, the real plant
 * (host_sim, RK4 at 0.1 ms, 16-bit Gray encoders, incremental encoders) and the real app.
 *
 * Closed-loop poles are COMPUTED from the simulated, discretized loop: the true joint angle after
 * a reference step is sampled, its deviation from the final value d_k obeys the homogeneous
 * recursion d_(k+n) = c_1 d_(k+n-1) + ... + c_n d_k of the loop's dominant modes; c is fitted
 * by least squares, the roots z_i of z^n - c_1 z^(n-1) - ... - c_n are mapped to s_i = ln(z_i)/T.
 * The references are the manual's continuous poles (the roots of the manual's characteristic
 * function from its gains, checked against the printed digits); the tolerance is the shift that
 * the 1 ms sampling alone causes, from a continuous model with the hold and the velocity
 * difference as delays (cont_pole below), never a model of the controller's difference
 * equations.
 * Run from the repository root (tools/run_tests.sh does): scenario paths are relative to it. */
#include <complex.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/port/linux/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tests/common/conf_util.h"
#include "tests/harness/harness.h"

/* ------------------------------------------------------------------ helpers */
/* Loads a scenario, lets the caller patch the controller config, inits. */
static harness_t *load_patched(const char *path, void (*patch)(app_config_t *))
{
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg(path, &sc, &ac);
    patch(&ac);
    return conf_init(&sc.plant, &ac);
}

/* Runs n periods, storing the true angle of joint j at each period start. */
static double *run_record(harness_t *h, unsigned j, size_t n)
{
    double *y = calloc(n, sizeof *y);
    assert_non_null(y);
    for (size_t k = 0; k < n; ++k) {
        harness_step(h);
        y[k] = h->sens.truth.q_rad[j];
    }
    return y;
}

/* Least-squares fit of d_(k+n) = sum_i c_i d_(k+n-i) on d = y[first + m*dec] - y_inf,
 * m = 0..count-1, order n <= 3; returns the fitted c and the RMS residual relative to max |d|. */
static double fit_ar(const double *y, size_t first, size_t count, size_t dec, double y_inf,
                     unsigned n, double c[3])
{
    double a[3][4] = {{0}};
    double *d = calloc(count, sizeof *d);
    assert_non_null(d);
    double dmax = 0.0;
    for (size_t m = 0; m < count; ++m) {
        d[m] = y[first + m * dec] - y_inf;
        dmax = fmax(dmax, fabs(d[m]));
    }
    for (size_t m = n; m < count; ++m) {
        for (unsigned r = 0; r < n; ++r) {
            for (unsigned q = 0; q < n; ++q) {
                a[r][q] += d[m - 1 - r] * d[m - 1 - q];
            }
            a[r][n] += d[m - 1 - r] * d[m];
        }
    }
    /* Gauss-Jordan with partial pivoting on the n x n normal equations. */
    for (unsigned p = 0; p < n; ++p) {
        unsigned best = p;
        for (unsigned r = p + 1; r < n; ++r) {
            if (fabs(a[r][p]) > fabs(a[best][p])) {
                best = r;
            }
        }
        for (unsigned q = 0; q <= n; ++q) {
            const double t = a[p][q];
            a[p][q] = a[best][q];
            a[best][q] = t;
        }
        assert_true(fabs(a[p][p]) > 0.0);
        for (unsigned r = 0; r < n; ++r) {
            if (r != p) {
                const double f = a[r][p] / a[p][p];
                for (unsigned q = p; q <= n; ++q) {
                    a[r][q] -= f * a[p][q];
                }
            }
        }
    }
    for (unsigned p = 0; p < n; ++p) {
        c[p] = a[p][n] / a[p][p];
    }
    double ss = 0.0;
    for (size_t m = n; m < count; ++m) {
        double pred = 0.0;
        for (unsigned i = 0; i < n; ++i) {
            pred += c[i] * d[m - 1 - i];
        }
        ss += (d[m] - pred) * (d[m] - pred);
    }
    free(d);
    return sqrt(ss / (double)(count - n)) / dmax;
}

#define NMAX 6
/* Roots of the monic polynomial z^n + p[0] z^(n-1) + ... + p[n-1] (n <= NMAX), Durand-Kerner. */
static void poly_roots(unsigned n, const double p[], double complex r[])
{
    for (unsigned i = 0; i < n; ++i) {
        r[i] = cpow(0.4 + 0.9 * (double complex)I, (double)i);
    }
    double scale = 1.0;
    for (unsigned i = 0; i < n; ++i) {
        scale = fmax(scale, pow(fabs(p[i]), 1.0 / (double)(i + 1u)));
    }
    for (unsigned i = 0; i < n; ++i) {
        r[i] *= scale;
    }
    for (int it = 0; it < 2000; ++it) {
        for (unsigned i = 0; i < n; ++i) {
            double complex num = 1.0;
            for (unsigned k = 0; k < n; ++k) {
                num = num * r[i] + p[k];
            }
            double complex den = 1.0;
            for (unsigned k = 0; k < n; ++k) {
                if (k != i) {
                    den *= (r[i] - r[k]);
                }
            }
            r[i] -= num / den;
        }
    }
}

/* Poles s = ln(z)/T of the fitted recursion. */
static void fitted_poles(unsigned n, const double c[3], double t_s, double complex s[3])
{
    double p[3];
    double complex z[3];
    for (unsigned i = 0; i < n; ++i) {
        p[i] = -c[i];
    }
    poly_roots(n, p, z);
    for (unsigned i = 0; i < n; ++i) {
        s[i] = clog(z[i]) / t_s;
    }
}

/* The pole of s[] with positive imaginary part (largest), and the real one (smallest |Im|). */
static double complex upper_pole(unsigned n, const double complex s[3])
{
    unsigned b = 0;
    for (unsigned i = 1; i < n; ++i) {
        if (cimag(s[i]) > cimag(s[b])) {
            b = i;
        }
    }
    return s[b];
}

static double complex real_pole(unsigned n, const double complex s[3])
{
    unsigned b = 0;
    for (unsigned i = 1; i < n; ++i) {
        if (fabs(cimag(s[i])) < fabs(cimag(s[b]))) {
            b = i;
        }
    }
    return s[b];
}

/* ---- the sampling as delays in the continuous loop: the tolerance of the pole tests.
 * The manual's poles are those of the continuous loop. Sampling at T_s = 1 ms changes that loop
 * in two ways, each a delay at low frequency (omega T_s << 1, here omega T_s <= 0.03 for the
 * dominant poles):
 *   - the zero-order hold on the voltage: (1 - e^(-s T_s)) / (s T_s) = e^(-s T_s/2) (1 + O((s T_s)^2)),
 *     a delay of T_s/2 on every path;
 *   - the backward-difference velocity (theta_k - theta_(k-1))/T_s = s e^(-s T_s/2) theta (same
 *     order): T_s/2 more on the velocity path and on the acceleration path that filters it.
 * The angle is sampled at the start of the period that uses it (no delay). So the position
 * path carries e^(-s T_s/2), the velocity and acceleration paths e^(-s T_s). The pole of the
 * continuous characteristic function with these delays, found here by Newton's method from the
 * manual's pole, is where sampling alone moves it; |p_tau - p_manual| is that shift. The bound
 * of each pole test is 1.25 times the shift: the delays are exact to first order only (the
 * terms O((omega T_s)^2) of the hold and the difference, and the 0.033 ms by which the 8.6
 * filter's discretization lags its continuous block, firmware/core/dfilt.h, stay below 25 % of
 * it), and the fit and the encoder quantization add < 0.1 % (residual printed). Nothing here
 * comes from the controller's difference equations: a law whose gain, sign or filter differs
 * from the manual's block diagram moves the pole by more than the delays do (the 21 % gain of
 * an acceleration filter that held the samples of its step response moved the 8.6 pole by
 * 1.14 rad/s against a bound of 0.33). */
typedef struct {
    double km, tm, kp, kv, ka, kf, tp, ts;
    int scheme; /* 4, 5 or 6: Problem 8.4, 8.5, 8.6 */
} cont_loop_t;

/* Characteristic function of the continuous loop of the scheme (manual 8.4-8.6, k_TP = k_TV =
 * k_TA = 1, T_V = T_A = T_m cancelled against the drive pole) with the position path delayed by
 * tau_p and the velocity and acceleration paths by tau_v:
 *   8.4: T_m s^3 + s^2 + k_m K_P (1 + s T_P) e^(-s tau_p)
 *   8.5: s^2 + k_m K_V (K_P e^(-s tau_p) + s e^(-s tau_v))
 *   8.6: s^2 + k_m K_A (K_V K_P e^(-s tau_p) + K_V s e^(-s tau_v) + s^2 k_f/(s + k_f) e^(-s tau_v))
 *        (the acceleration filter of Fig. 8.11 with the manual's k_f, continuous). */
static double complex char_fn(const cont_loop_t *m, double complex s, double tau_p, double tau_v)
{
    const double complex dp = cexp(-s * tau_p), dv = cexp(-s * tau_v);
    switch (m->scheme) {
    case 4:
        return m->tm * s * s * s + s * s + m->km * m->kp * (1.0 + s * m->tp) * dp;
    case 5:
        return s * s + m->km * m->kv * (m->kp * dp + s * dv);
    default:
        return s * s + m->km * m->ka *
                           (m->kv * m->kp * dp + m->kv * s * dv + s * s * m->kf / (s + m->kf) * dv);
    }
}

/* The root of char_fn near p0 (Newton, central-difference derivative). */
static double complex cont_pole(const cont_loop_t *m, double complex p0, double tau_p, double tau_v)
{
    double complex p = p0;
    for (int it = 0; it < 60; ++it) {
        const double h = 1e-6 * fmax(cabs(p), 1e-3);
        const double complex d =
            (char_fn(m, p + h, tau_p, tau_v) - char_fn(m, p - h, tau_p, tau_v)) / (2.0 * h);
        p -= char_fn(m, p, tau_p, tau_v) / d;
    }
    return p;
}

/* The fitted pole p against the manual's p_manual: |p - p_manual| <= 1.25 |p_tau - p_manual|
 * with p_tau the sampled-loop pole of the delay model above (for 8.6 p_tau also carries the
 * continuous filter k_f, which the manual's pole neglects: the bound covers the shift the
 * manual's own filter causes too). */
static void assert_sampling_bound(const char *what, double complex p, double complex p_manual,
                                  const cont_loop_t *m)
{
    const double complex p_tau = cont_pole(m, p_manual, 0.5 * m->ts, m->ts);
    const double shift = cabs(p_tau - p_manual), dev = cabs(p - p_manual);
    printf("  %s: fitted %.4f %+.4fj, manual %.4f %+.4fj, delay model %.4f %+.4fj\n"
           "  %s: |fit - manual| = %.4g, bound 1.25 |delay model - manual| = %.4g "
           "(|fit - delay model| = %.3g)\n",
           what, creal(p), cimag(p), creal(p_manual), cimag(p_manual), creal(p_tau), cimag(p_tau),
           what, dev, 1.25 * shift, cabs(p - p_tau));
    if (!(dev <= 1.25 * shift)) {
        fail_msg("%s: |fitted - manual pole| = %.4g > 1.25 x sampling shift %.4g", what, dev, shift);
    }
}

static void assert_close(double got, double want, double rel, const char *what)
{
    printf("  %-34s %.6g (reference %.6g, bound %.3g %%)\n", what, got, want, rel * 100.0);
    if (!(fabs(got - want) <= rel * fabs(want))) {
        fail_msg("%s: %.6g vs %.6g, relative bound %.3g", what, got, want, rel);
    }
}

/* The pole fit of the step tests: n periods of the scenario with joint 0's angle recorded, the
 * fit_ar recursion of the given order on y[first + m dec] - 0.1 rad (m < count, the 0.1 rad step's
 * final value), its poles in rad/s (t_s: the decimated sample time) and the upper one. The caller
 * frees y and h. */
typedef struct {
    harness_t *h;
    double *y;
    double rel_res;      /* fit_ar's RMS residual relative to max |d| */
    double complex s[3]; /* fitted poles, rad/s */
    double complex p;    /* upper_pole of s */
} pole_fit_t;

static pole_fit_t pole_fit(const char *path, size_t n, size_t first, size_t count, size_t dec,
                           unsigned order, double t_s)
{
    pole_fit_t f;
    double c[3];
    f.h = conf_load(path);
    f.y = run_record(f.h, 0u, n);
    f.rel_res = fit_ar(f.y, first, count, dec, 0.1, order, c);
    fitted_poles(order, c, t_s, f.s);
    f.p = upper_pole(order, f.s);
    return f;
}

/* ------------------------------------------------------------------ Problem 8.5 */
/* The manual's continuous pole of a scheme: the root of char_fn without delays from the
 * manual's gains, which must be the printed pole to its printed digits. */
static double complex manual_pole(const cont_loop_t *m, double complex printed, double digit)
{
    const double complex p = cont_pole(m, printed, 0.0, 0.0);
    printf("  manual's gains give %.5f %+.5fj (printed %.4g %+.4gj)\n", creal(p), cimag(p),
           creal(printed), cimag(printed));
    assert_true(fabs(creal(p) - creal(printed)) <= 0.5 * digit);
    assert_true(fabs(cimag(p) - cimag(printed)) <= 0.5 * digit);
    return p;
}

static void test_p8_5_poles(void **state)
{
    (void)state;
    /* Step at 0.1 s (scenario), record to 0.8 s. Window 20..600 ms after the step: the fast
     * modes (velocity difference, ZOH) have decayed (they are ~1 ms); the recursion of order 2
     * is the dominant pair. */
    const pole_fit_t f = pole_fit("scenarios/p8_5.ini", 800u, 120u, 580u, 1u, 2u, 1e-3);
    harness_t *h = f.h;
    printf("p8_5: fitted poles %.4f +/- j%.4f, residual %.2g of max |d|\n", creal(f.p),
           cimag(f.p), f.rel_res);
    /* The data must be explained by 2 modes: residual below 1e-5 of the amplitude (the encoder
     * quantization, 1e-3 of the step, enters through the loop attenuated). */
    assert_true(f.rel_res < 1e-5);
    /* Manual: K_P = 25, K_V = 8, W(s) = 1/(1 + 0.04 s + 0.0025 s^2), poles -8 +/- j18.33. */
    const cont_loop_t m = {2.0, 7.2, 25.0, 8.0, 0.0, 0.0, 0.0, 1e-3, 5};
    const double complex pm = manual_pole(&m, -8.0 + 18.33 * (double complex)I, 0.01);
    assert_sampling_bound("8.5", f.p, pm, &m);
    assert_int_equal(h->app.err.u_sat, 0); /* nominal run: the clamp never acts */
    assert_int_equal(h->app.fault_bits, 0);
    free(f.y);
    free(h);
}

/* ------------------------------------------------------------------ Problem 8.6 */
static void test_p8_6_poles(void **state)
{
    (void)state;
    const pole_fit_t f = pole_fit("scenarios/p8_6.ini", 800u, 120u, 580u, 1u, 2u, 1e-3);
    harness_t *h = f.h;
    printf("p8_6: fitted poles %.4f +/- j%.4f, residual %.2g\n", creal(f.p), cimag(f.p),
           f.rel_res);
    /* The third (filter) mode at ~ -2 k_f is gone after 20 ms: 2 modes explain the data. */
    assert_true(f.rel_res < 1e-4);
    /* Manual: K_P = 25, K_V = 32, K_A = 0.5, the same W(s) as 8.5 (poles -8 +/- j18.33) for an
     * ideal acceleration; the acceleration from the velocity through k_f = 400 rad/s. */
    const cont_loop_t m = {2.0, 7.2, 25.0, 32.0, 0.5, 400.0, 0.0, 1e-3, 6};
    const cont_loop_t ideal = {2.0, 7.2, 25.0, 32.0, 0.5, 1e12, 0.0, 1e-3, 6};
    const double complex pm = manual_pole(&ideal, -8.0 + 18.33 * (double complex)I, 0.01);
    assert_sampling_bound("8.6", f.p, pm, &m);
    assert_int_equal(h->app.err.u_sat, 0);
    free(f.y);
    free(h);
}

/* ------------------------------------------------------------------ Problem 8.4 */
static void test_p8_4_poles(void **state)
{
    (void)state;
    /* 200 s; step at 1 s. 3 modes (2 plant states + PI integrator), decimated to 0.1 s (the
     * modes are ~0.1 rad/s: at 1 ms the roots z would all be within 1e-4 of 1 and the fit
     * ill-conditioned). Window: the first 150 s after the step. */
    const pole_fit_t f = pole_fit("scenarios/p8_4.ini", 200000u, 1000u, 1500u, 100u, 3u, 0.1);
    harness_t *h = f.h;
    const double complex p = f.p;
    const double complex pr = real_pole(3u, f.s);
    printf("p8_4: fitted poles %.5f +/- j%.5f and %.5f, residual %.2g\n", creal(p), cimag(p),
           creal(pr), f.rel_res);
    assert_true(f.rel_res < 1e-5);
    /* Manual: K_P = 0.0013, T_P = 72 s; poles -0.062 +/- j0.142 and -0.015, zeta = 0.4. The
     * gains give -0.06197 +/- j0.14250 and -0.01496 (T_m s^3 + s^2 + k_m K_P T_P s + k_m K_P):
     * the printed 0.142 is 0.0005 off its own gains (K_P = 0.0013 is itself rounded), so the
     * reference is the gains' continuous pole. */
    const cont_loop_t m = {2.0, 7.2, 0.0013, 0.0, 0.0, 0.0, 72.0, 1e-3, 4};
    const double complex pm = cont_pole(&m, -0.062 + 0.142 * (double complex)I, 0.0, 0.0);
    const double complex pmr = cont_pole(&m, -0.015, 0.0, 0.0);
    assert_true(cabs(pm - (-0.062 + 0.142 * (double complex)I)) <= 0.001); /* the printed digits */
    assert_true(fabs(creal(pmr) + 0.015) <= 0.0005);
    /* Sampling: the 8.4 modes are 0.15 rad/s, omega T_s = 1.5e-4; the delay model moves the
     * pair by 1e-4 relative, far below what the fit resolves. The bounds are therefore the
     * fit's, stated apart from the sampling: 1 % on the pair (the 16-bit encoder's LSB is 1e-3
     * of the step; measured 0.07 %), 3 % on the real pole
     * (its mode is nearly cancelled by the zero at -1/T_P = -0.0139, residue ~7 % of the step,
     * so the fit resolves it less well). */
    const double complex p_tau = cont_pole(&m, pm, 0.5e-3, 1e-3);
    printf("  8.4: manual's gains %.5f %+.5fj, %.5f; delay model moves the pair by %.2g relative\n",
           creal(pm), cimag(pm), creal(pmr), cabs(p_tau - pm) / cabs(pm));
    assert_true(cabs(p_tau - pm) <= 1e-3 * cabs(pm));
    assert_close(creal(p), creal(pm), 0.01, "8.4 Re(s) vs manual's gains");
    assert_close(cimag(p), cimag(pm), 0.01, "8.4 Im(s) vs manual's gains");
    assert_close(creal(pr), creal(pmr), 0.03, "8.4 real pole vs manual's gains");
    assert_close(-creal(p) / cabs(p), 0.4, 0.02, "8.4 zeta");
    free(f.y);
    free(h);
}

/* ------------------------------------------------------------------ Problem 8.7 */
static void ff_off(app_config_t *c)
{
    c->ff_decentralized = 0u;
}

static void ff_keep(app_config_t *c)
{
    (void)c;
}

static double check_ff(const char *path, double ratio_bound, const char *why)
{
    harness_t *on = load_patched(path, ff_keep);
    harness_t *off = load_patched(path, ff_off);
    assert_int_equal(on->app.cfg.ff_decentralized, 1);
    harness_run(on, 4.0);
    harness_run(off, 4.0);
    const double r_on = harness_rms_e(on, 0u), r_off = harness_rms_e(off, 0u);
    printf("%s: RMS e with ff %.3g rad, without %.3g rad, ratio %.3g (bound %.3g: %s)\n", path,
           r_on, r_off, r_on / r_off, ratio_bound, why);
    assert_true(r_on < ratio_bound * r_off);
    assert_int_equal(on->app.err.u_sat, 0);
    free(on);
    free(off);
    return r_on;
}

static void test_p8_7_feedforward(void **state)
{
    (void)state;
    /* With the exact drive model the prefilter of Problem 8.7 makes W(s) Theta'_r = Theta_d, so
     * the residual error is only the discretization and quantization: the bounds ask for a
     * reduction by at least 10x (position PI: its slow loop has a huge error without ff) and 5x
     * (measured: see the printout). */
    (void)check_ff("scenarios/p8_7_pos_pi.ini", 0.01, "8.4 loop is slow: >= 100x");
    const double r_vel = check_ff("scenarios/p8_7_pos_vel.ini", 0.1, ">= 10x");
    const double r_acc = check_ff("scenarios/p8_7_pos_vel_acc.ini", 0.1, ">= 10x");
    /* 8.5 and 8.6 have the same W(s) and the same reference, and each prefilter inverts its
     * continuous loop exactly, so what is left is the sampling's (and, for 8.6, the k_f filter's
     * lag on a feedforward term that assumes k_TA = 1): bound 1.5x the 8.5 residual. An
     * acceleration path with a gain other than 1 breaks the (1 + k_m K_A k_TA) term of the
     * prefilter (the 1.21 of a filter that held its step-response samples gave 3.3x). */
    printf("8.7 with ff: RMS e 8.6 scheme / 8.5 scheme = %.3g (bound 1.5)\n", r_acc / r_vel);
    assert_true(r_acc < 1.5 * r_vel);
}

/* ------------------------------------------------------------------ fixed vs float */
static void compare_runs(const char *pf, const char *pq, double duration_s, double bound_rad,
                         const char *why)
{
    harness_t *f = conf_load(pf);
    harness_t *q = conf_load(pq);
    assert_int_equal(q->app.cfg.arith, app_arith_q16_16);
    const long n = lround(duration_s * 1000.0);
    double dmax = 0.0;
    for (long k = 0; k < n; ++k) {
        harness_step(f);
        harness_step(q);
        for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
            dmax = fmax(dmax, fabs(f->sens.truth.q_rad[j] - q->sens.truth.q_rad[j]));
        }
    }
    printf("%s vs %s: max |q_float - q_q16_16| = %.3g rad (bound %.3g: %s)\n", pf, pq, dmax,
           bound_rad, why);
    assert_true(dmax < bound_rad);
    assert_true(dmax > 0.0); /* the twin really runs different (integer) arithmetic */
    assert_int_equal(q->app.err.q_overflow, 0); /* nominal: no fixed-point saturation */
    assert_int_equal(q->app.err.u_sat, 0);
    assert_int_equal(f->app.err.u_sat, 0);
    assert_int_equal(q->app.err.integ_hold + f->app.err.integ_hold, 0); /* linear runs */
    assert_int_equal(q->app.fault_bits | f->app.fault_bits, 0);
    free(f);
    free(q);
}

static void test_fixed_twins(void **state)
{
    (void)state;
    /* Q16.16 rounds every signal to 1.5e-5 (rad, rad/s, V); once the two runs differ by that
     * much, the 16-bit encoder (LSB 9.6e-5 rad) reads one count apart at different instants, so
     * the runs differ by up to about one encoder LSB: bound 2e-4 rad = 2 encoder LSB (0.2 % of
     * the 0.1 rad step). */
    compare_runs("scenarios/p8_5.ini", "scenarios/p8_5_q.ini", 1.5, 2e-4, "2 encoder LSB");
    /* 8.11: motor-side servo (theta = 100 q): one Q16.16 LSB of motor angle is 1.5e-7 rad of
     * joint; the voltages (~600 V) lose 1.5e-5 V per rounding: bound 1e-4 rad of joint angle
     * (2 % of the tracking error of the run, i.e. the twins are indistinguishable on a plot). */
    compare_runs("scenarios/p8_11_gains_b.ini", "scenarios/p8_11_gains_b_q.ini", 2.5, 1e-4,
                 "2 % of the tracking error");
}

/* Problems 8.4 and 8.6: the Q16.16 twins (ctl_joint_indep_q.c) against the float laws over the
 * whole scenario (200 s and 10 s), same plant, same seed. compare_runs also requires no fixed-point
 * saturation and no clamp in either run; here additionally no anti-windup hold and no fault. */
static void test_fixed_twins_8_4_8_6(void **state)
{
    (void)state;
    /* Same argument as for 8.5: Q16.16 rounds the error signal and the voltage to 1.5e-5; once
     * the runs differ by that much the 16-bit encoder (LSB 9.6e-5 rad) flips a count at
     * different instants, so they differ by up to about one encoder LSB (measured 4.1e-5 rad for
     * 8.4, 8.6e-5 rad for 8.6). Bound 2e-4 rad = 2 encoder LSB (0.2 % of the 0.1 rad step).
     * 8.4 is the hard case for fixed point: u stays below 0.1 V and the integrator increment
     * K_P T_s e is 1.3e-6 e per period (pid_q16_16 keeps it in Q17.47); 8.6 runs the k_f = 400
     * rad/s acceleration filter in Q17.47. */
    compare_runs("scenarios/p8_4.ini", "scenarios/p8_4_q.ini", 200.0, 2e-4, "2 encoder LSB");
    compare_runs("scenarios/p8_6.ini", "scenarios/p8_6_q.ini", 10.0, 2e-4, "2 encoder LSB");
}

/* The 8.7 feedforward in the fixed twins: the three p8_7 scenarios (ff on) with arithmetic
 * patched to q16_16 against the float run, 4 s each (the check_ff duration). Bound 2e-4 rad, the
 * 2-encoder-LSB argument above (the references and their derivatives are rounded to Q16.16 too). */
static void arith_q(app_config_t *c)
{
    c->arith = app_arith_q16_16;
}

static void test_fixed_twins_ff(void **state)
{
    (void)state;
    const char *const paths[3] = {"scenarios/p8_7_pos_pi.ini", "scenarios/p8_7_pos_vel.ini",
                                  "scenarios/p8_7_pos_vel_acc.ini"};
    for (unsigned i = 0; i < 3u; ++i) {
        harness_t *f = load_patched(paths[i], ff_keep);
        harness_t *q = load_patched(paths[i], arith_q);
        assert_int_equal(q->app.cfg.ff_decentralized, 1);
        double dmax = 0.0;
        for (long k = 0; k < 4000; ++k) {
            harness_step(f);
            harness_step(q);
            dmax = fmax(dmax, fabs(f->sens.truth.q_rad[0] - q->sens.truth.q_rad[0]));
        }
        printf("%s float vs q16_16 (ff on): max |dq| = %.3g rad (bound 2e-4)\n", paths[i], dmax);
        assert_true(dmax < 2e-4);
        assert_true(dmax > 0.0);
        assert_int_equal(q->app.err.q_overflow + q->app.err.u_sat, 0);
        free(f);
        free(q);
    }
}

/* The Q16.16 8.7 feedforward driven into saturation (p8_7_pos_pi: the 8.4 position PI, whose
 * feedforward (thetadot_d + T_m thetaddot_d)/k_m is the largest term of its output).
 * (a) The output clamp: u_max = 2 V against a feedforward of up to 4.4 V in the acceleration
 *     phases (qdd_d = 1.125 rad/s^2: 0.375 + 3.6 * 1.125 V): the Q16.16 and the float twins
 *     must clamp in the same periods (counted in err.u_sat; they may differ only where the sum
 *     crosses the clamp within a rounding, bound 4 periods over the 4 crossings), never exceed
 *     the clamp, hold the integrator (err.integ_hold > 0: the PI does not wind up while the
 *     feedforward alone saturates), and see no arithmetic saturation.
 * (b) The Q16.16 range: a 1 rad trapezoid in 20 ms (cruise 60 rad/s, qdd_d = 18000 rad/s^2)
 *     asks for a feedforward of 30 + 3.6 * 18000 = 64830 V, beyond Q16.16 (32768): every period
 *     whose feedforward, computed here in double from the reference by the manual's formula,
 *     exceeds 32768 V in magnitude must count one err.q_overflow, and the voltage must saturate
 *     with the right sign (+u_max while accelerating, -u_max while decelerating: no wrap). */
static void clamp_2v(app_config_t *c)
{
    c->arith = app_arith_q16_16;
    c->servo[0].u_max = 2.0f;
}

static void clamp_2v_float(app_config_t *c)
{
    c->servo[0].u_max = 2.0f;
}

static void steep_q(app_config_t *c)
{
    c->arith = app_arith_q16_16;
    c->traj[0].tf_s = 0.02f;
    c->traj[0].qd_c_rad_s = 60.0f;
}

static void test_fixed_ff_saturation(void **state)
{
    (void)state;
    harness_t *q = load_patched("scenarios/p8_7_pos_pi.ini", clamp_2v);
    harness_t *f = load_patched("scenarios/p8_7_pos_pi.ini", clamp_2v_float);
    double umax = 0.0;
    for (long k = 0; k < 4000; ++k) {
        harness_step(q);
        harness_step(f);
        umax = fmax(umax, fabs((double)q->cmd.u[0]));
    }
    printf("ff into the 2 V clamp: u_sat q16_16 %u, float %u periods; integ_hold %u, %u; "
           "max |u| %.4g V\n",
           q->app.err.u_sat, f->app.err.u_sat, q->app.err.integ_hold, f->app.err.integ_hold, umax);
    assert_true(q->app.err.u_sat > 100u); /* the acceleration phases last 0.67 s each */
    assert_true(abs((int)q->app.err.u_sat - (int)f->app.err.u_sat) <= 4);
    assert_true(q->app.err.integ_hold > 0u);
    assert_true(umax <= 2.0);
    assert_int_equal(q->app.err.q_overflow, 0);
    assert_int_equal(q->app.fault_bits, 0);
    free(q);
    free(f);

    harness_t *h = load_patched("scenarios/p8_7_pos_pi.ini", steep_q);
    const double u_lim = (double)h->app.cfg.servo[0].u_max;
    unsigned expect = 0u, pos = 0u, neg = 0u;
    for (long k = 0; k < 600; ++k) {
        harness_step(h);
        const app_monitor_t *m = &h->app.mon;
        const double ff = ((double)m->qd_d_rad_s[0] + 7.2 * (double)m->qdd_d_rad_s2[0]) / 2.0;
        if (fabs(ff) > 32768.0) {
            expect++;
            if (ff > 0.0) {
                pos++;
                assert_true((double)h->cmd.u[0] >= u_lim);
            } else {
                neg++;
                assert_true((double)h->cmd.u[0] <= -u_lim);
            }
        }
    }
    printf("ff beyond Q16.16: %u periods (%u accelerating, %u decelerating), q_overflow %u\n",
           expect, pos, neg, h->app.err.q_overflow);
    assert_true(pos > 0u && neg > 0u);
    assert_int_equal(h->app.err.q_overflow, expect);
    assert_true(h->app.err.u_sat >= expect);
    free(h);
}

/* ------------------------------------------------------------------ Problem 8.11 */
static void test_p8_11_gain_sets(void **state)
{
    (void)state;
    harness_t *a = conf_load("scenarios/p8_11_gains_a.ini");
    harness_t *b = conf_load("scenarios/p8_11_gains_b.ini");
    harness_run(a, a->duration_s);
    harness_run(b, b->duration_s);
    for (unsigned j = 0; j < 2u; ++j) {
        const double ra = harness_rms_e(a, j), rb = harness_rms_e(b, j);
        printf("p8_11 joint %u: RMS e gains A %.4g rad, gains B %.4g rad, ratio B/A %.3f\n", j + 1u,
               ra, rb, rb / ra);
        /* Manual: tracking "considerably improved" with K_P = 6.25, K_V = 32 (X_R = 200 vs 50:
         * the disturbance torques, mostly the uncompensated Coriolis, off-diagonal inertia and
         * friction terms, are rejected 4x better, predicting a ratio near 0.25). Bound 0.5:
         * "clearly below", with room for the error terms X_R does not scale. */
        assert_true(rb < 0.5 * ra);
        /* And the errors are small in absolute terms: below 1 % of the 1.57 / 0.79 rad
         * motions with gains B (the manual's Fig. S8.12 shows mrad-level errors). */
        assert_true(b->stats.max_abs_e[j] < 0.01 * (j == 0u ? 1.5708 : 0.7854));
    }
    assert_int_equal(a->app.err.u_sat, 0);
    assert_int_equal(b->app.err.u_sat, 0);
    assert_int_equal(a->app.fault_bits | b->app.fault_bits, 0);
    free(a);
    free(b);
}

/* ------------------------------------------------------------------ determinism */
static void test_deterministic_log(void **state)
{
    (void)state;
    char *buf[2] = {NULL, NULL};
    size_t len[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
        harness_t *h = conf_load("scenarios/p8_11_gains_b.ini");
        h->log = open_memstream(&buf[i], &len[i]);
        assert_non_null(h->log);
        harness_log_header(h);
        harness_run(h, 0.8);
        fclose(h->log);
        free(h);
    }
    /* Same scenario -> bit-identical log (no clock, no uninitialised state). */
    assert_true(len[0] > 1000u);
    assert_int_equal(len[0], len[1]);
    assert_memory_equal(buf[0], buf[1], len[0]);
    free(buf[0]);
    free(buf[1]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_p8_5_poles),
        cmocka_unit_test(test_p8_6_poles),
        cmocka_unit_test(test_p8_4_poles),
        cmocka_unit_test(test_p8_7_feedforward),
        cmocka_unit_test(test_fixed_twins),
        cmocka_unit_test(test_fixed_twins_8_4_8_6),
        cmocka_unit_test(test_fixed_twins_ff),
        cmocka_unit_test(test_fixed_ff_saturation),
        cmocka_unit_test(test_p8_11_gain_sets),
        cmocka_unit_test(test_deterministic_log),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
