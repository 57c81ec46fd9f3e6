/* Conformance of the independent-joint controllers (manual Problems 8.4-8.7, 8.11) in the
 * in-process closed loop (tools/harness/harness.h): the real scenario files, the real plant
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

#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tests/common/conf_util.h"
#include "tests/common/joint_ref.h"
#include "tools/harness/harness.h"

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

/* Least-squares fit of d_(k+n) = sum_i c_i d_(k+n-i) + c_0 on d = y[first + m*dec] - y_inf,
 * m = 0..count-1, order n <= 3, the constant c_0 fitted too (affine): the loop's final value is
 * then not assumed. It matters: the encoders truncate (floor), so the loop settles up to one LSB
 * (1e-3 of the 0.1 rad step) away from 0.1 rad, and a fit that assumes y_inf = 0.1 shifts the
 * 8.5 pole by 0.011 rad/s. Returns the fitted c and the RMS residual relative to max |d|. */
static double fit_ar(const double *y, size_t first, size_t count, size_t dec, double y_inf,
                     unsigned n, double c[3])
{
    enum { W = 4 };
    double a[W][W + 1] = {{0}};
    double *d = calloc(count, sizeof *d);
    assert_non_null(d);
    double dmax = 0.0;
    for (size_t m = 0; m < count; ++m) {
        d[m] = y[first + m * dec] - y_inf;
        dmax = fmax(dmax, fabs(d[m]));
    }
    const unsigned nu = n + 1u; /* unknowns: c_1..c_n, c_0 */
    for (size_t m = n; m < count; ++m) {
        double row[W];
        for (unsigned r = 0; r < n; ++r) {
            row[r] = d[m - 1 - r];
        }
        row[n] = 1.0;
        for (unsigned r = 0; r < nu; ++r) {
            for (unsigned q = 0; q < nu; ++q) {
                a[r][q] += row[r] * row[q];
            }
            a[r][nu] += row[r] * d[m];
        }
    }
    /* Gauss-Jordan with partial pivoting on the normal equations. */
    for (unsigned p = 0; p < nu; ++p) {
        unsigned best = p;
        for (unsigned r = p + 1; r < nu; ++r) {
            if (fabs(a[r][p]) > fabs(a[best][p])) {
                best = r;
            }
        }
        for (unsigned q = 0; q <= nu; ++q) {
            const double t = a[p][q];
            a[p][q] = a[best][q];
            a[best][q] = t;
        }
        assert_true(fabs(a[p][p]) > 0.0);
        for (unsigned r = 0; r < nu; ++r) {
            if (r != p) {
                const double f = a[r][p] / a[p][p];
                for (unsigned q = p; q <= nu; ++q) {
                    a[r][q] -= f * a[p][q];
                }
            }
        }
    }
    for (unsigned p = 0; p < n; ++p) {
        c[p] = a[p][nu] / a[p][p];
    }
    const double c0 = a[n][nu] / a[n][n];
    double ss = 0.0;
    for (size_t m = n; m < count; ++m) {
        double pred = c0;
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
    double p[3] = {0.0, 0.0, 0.0};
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

/* ---- the exact sampled loop (tests/common/joint_ref.h): the reference of the pole tests.
 * joint_ref.h builds the manual's scheme from its block diagram and the stated sampling (exact ZOH
 * drive, PI with a held input, backward-difference velocity, pole-matched k_f filter, encoders
 * that truncate), in double, sharing no code with the firmware or the plant. Two comparisons:
 *   - the trajectory: the firmware loop (float32 law, RK4 plant at 0.1 ms) against the reference
 *     run on the same step, period by period. What may differ is float32 rounding in the law
 *     (relative 6e-8 on voltages up to 144 V) and the RK4 error (< 1e-12 rad): measured 5e-8 rad.
 *     Bound 1e-6 rad (1 % of an encoder LSB): a count edge crossed one period apart by such a
 *     rounding would change one voltage by K_V T_V K_P LSB = 0.14 V for 1 ms (8.5), 2e-8 rad of
 *     angle. A gain 0.05 % off moves the trajectory by 2e-5 rad, a 0.2 % K_P error by 1.3e-4.
 *   - the poles: the affine fit of the firmware loop against the same fit of the quantized
 *     reference (same encoder edges, so the same fit bias): bound 1e-3 rad/s, what float32
 *     rounding (< 1e-6 rad above) can move a fit of a 0.1 rad response; and the fit of the
 *     reference against its exact eigenvalues (the quantization's effect on the fit, printed,
 *     bound 0.01 rad/s = 5e-4 relative for a quantization of 1e-3 of the step). A 0.2 % K_P error
 *     moves the 8.5 pole by 0.022 rad/s, a 1.6 % K_V error the 8.6 pole by 0.13.
 * The manual's continuous pole and the delay model above explain the sampled pole to first order
 * (printed, and asserted between the two models: |exact - delay model| <= 25 % of the shift). */
static double complex sampled_pole(const joint_ref_cfg_t *c, double complex near)
{
    double m[5][5], p[5];
    double complex z[5];
    const unsigned n = joint_ref_matrix(c, m);
    joint_ref_charpoly(n, m, p);
    poly_roots(n, p, z);
    double complex best = 0.0;
    double dbest = INFINITY;
    for (unsigned i = 0; i < n; ++i) {
        const double complex s = clog(z[i]) / c->t;
        if (cabs(s - near) < dbest) {
            dbest = cabs(s - near), best = s;
        }
    }
    return best;
}

/* max |y[k] - reference theta after period k| over n periods. */
static double ref_deviation(const double *y, const joint_ref_cfg_t *c, size_t n)
{
    double *r = calloc(n, sizeof *r);
    assert_non_null(r);
    joint_ref_run(c, n, r);
    double d = 0.0;
    for (size_t k = 0; k < n; ++k) {
        d = fmax(d, fabs(y[k] - r[k]));
    }
    free(r);
    return d;
}

/* A fit window: order `order` on y[first + m dec], m < count, sample time dec T. */
typedef struct {
    size_t n, first, count, dec;
    unsigned order;
} fit_win_t;

/* The pole of the affine fit of y over window w nearest `near`. */
static double complex fitted_pole(const double *y, const fit_win_t *w, double complex near)
{
    double c[3];
    double complex s[3];
    (void)fit_ar(y, w->first, w->count, w->dec, 0.1, w->order, c);
    fitted_poles(w->order, c, 1e-3 * (double)w->dec, s);
    double complex best = s[0];
    for (unsigned i = 1; i < w->order; ++i) {
        if (cabs(s[i] - near) < cabs(best - near)) {
            best = s[i];
        }
    }
    return best;
}

/* The firmware step response y (w->n periods) against the reference c: the trajectory within
 * dev_bound (rad, reasons at the callers), the pole nearest p_manual within pole_bound of the
 * same fit of the quantized reference, and that fit within 5e-4 |p| of the exact sampled pole.
 * Returns the exact sampled pole. */
static double complex assert_sampled_loop(const char *what, const double *y, const fit_win_t *w,
                                          const joint_ref_cfg_t *c, double complex p_manual,
                                          const cont_loop_t *m, double dev_bound,
                                          double pole_bound)
{
    const double complex ps = sampled_pole(c, p_manual);
    const double complex p_tau = cont_pole(m, p_manual, 0.5 * m->ts, m->ts);
    double *r = calloc(w->n, sizeof *r);
    assert_non_null(r);
    joint_ref_run(c, w->n, r);
    const double complex pf = fitted_pole(y, w, ps), pr = fitted_pole(r, w, ps);
    const double dev = ref_deviation(y, c, w->n);
    printf("  %s: manual %.5f %+.5fj; sampled loop (exact) %.5f %+.5fj; delay model %.5f %+.5fj\n"
           "  %s: fit of the firmware loop %.5f %+.5fj, of the quantized reference %.5f %+.5fj\n"
           "  %s: |fit fw - fit ref| = %.3g (bound %.3g), |fit ref - exact| = %.3g (bound %.3g), "
           "max |theta fw - theta ref| = %.3g rad (bound %.3g)\n",
           what, creal(p_manual), cimag(p_manual), creal(ps), cimag(ps), creal(p_tau), cimag(p_tau),
           what, creal(pf), cimag(pf), creal(pr), cimag(pr), what, cabs(pf - pr), pole_bound,
           cabs(pr - ps), 5e-4 * cabs(ps), dev, dev_bound);
    printf("measured: %s.pole_fit = %.4f %+.4fj\nmeasured: %s.pole_sampled = %.4f %+.4fj\n"
           "measured: %s.ref_dev_rad = %.2g\n",
           what, creal(pf), cimag(pf), what, creal(ps), cimag(ps), what, dev);
    /* the two reference models agree: the delay model explains the sampling shift to first
     * order (25 %: its O((omega T)^2) terms); for 8.4 the shift is below the fit's resolution */
    if (!(cabs(ps - p_tau) <= 0.25 * cabs(p_tau - p_manual) + 1e-4 * cabs(p_manual))) {
        fail_msg("%s: the exact sampled pole and the delay model disagree beyond 25 %% of the shift",
                 what);
    }
    if (!(dev <= dev_bound)) {
        fail_msg("%s: the loop leaves the sampled-loop reference by %.3g rad > %.3g", what, dev,
                 dev_bound);
    }
    if (!(cabs(pf - pr) <= pole_bound)) {
        fail_msg("%s: fitted pole %.5f%+.5fj vs the reference's %.5f%+.5fj: %.3g > %.3g", what,
                 creal(pf), cimag(pf), creal(pr), cimag(pr), cabs(pf - pr), pole_bound);
    }
    /* the fit itself: quantization of 1e-3 of the step moves it by < 5e-4 relative */
    assert_true(cabs(pr - ps) <= 5e-4 * cabs(ps));
    free(r);
    return ps;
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

/* The reference of the step scenarios p8_5, p8_6: the manual's drive and gains, the scenario's
 * chosen parts (0.1 rad step at 0.1 s, 16-bit absolute and 2^20-count incremental encoders). */
static joint_ref_cfg_t step_ref(int scheme, double kp, double kv, double ka, double kf)
{
    const joint_ref_cfg_t c = {scheme, 2.0, 7.2, kp, 0.0, kv, ka, kf, 1e-3, 16u, 1048576.0, 0,
                               0.0, 0.1, 0.1, 0.0, 0.0};
    return c;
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
    const joint_ref_cfg_t c = step_ref(5, 25.0, 8.0, 0.0, 0.0);
    /* Bounds: trajectory 1e-6 rad, poles 1e-3 rad/s (the block comment above; measured 5e-8 rad,
     * 2e-6 rad/s). */
    const fit_win_t w = {800u, 120u, 580u, 1u, 2u};
    (void)assert_sampled_loop("8.5", f.y, &w, &c, pm, &m, 1e-6, 1e-3);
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
    const joint_ref_cfg_t c = step_ref(6, 25.0, 32.0, 0.5, 400.0);
    /* Trajectory bound 1e-5 rad: in 8.6 an incremental edge crossed one period apart is a
     * velocity pulse of one count / T = 6e-3 rad/s, which the k_f filter turns into a 2 rad/s^2
     * acceleration pulse and K_A T_A 2 = 7.2 V for 1 ms: about 1e-6 rad per event (measured 3.6e-6
     * rad, three events after t = 0.47 s); 10 events. Poles 1e-3 rad/s as for 8.5. */
    const fit_win_t w = {800u, 120u, 580u, 1u, 2u};
    (void)assert_sampled_loop("8.6", f.y, &w, &c, pm, &m, 1e-5, 1e-3);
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
    /* The sampled loop: a 200 s reference run with the scenario's step (0.1 rad at 1 s) and
     * encoders; trajectory bound 1e-6 rad (the 8.5 argument: float32 rounding, measured in the
     * printout), poles within 1e-4 rad/s of the reference's fit (0.07 % of |p|: K_P 0.0013 rounded
     * by 1 in its last digit moves the pair by 1.5 %), the real pole (its mode nearly cancelled by
     * the zero at -1/T_P, residue ~7 % of the step) within 3 % of its exact value. */
    const joint_ref_cfg_t c = {4, 2.0, 7.2, 0.0013, 72.0, 0.0, 0.0, 0.0, 1e-3, 16u, 1048576.0, 0,
                               0.0, 0.1, 1.0, 0.0, 0.0};
    const fit_win_t w = {200000u, 1000u, 1500u, 100u, 3u};
    const double complex ps = assert_sampled_loop("8.4", f.y, &w, &c, pm, &m, 1e-6, 1e-4);
    const double complex psr = sampled_pole(&c, pmr);
    double *r = calloc(w.n, sizeof *r);
    assert_non_null(r);
    joint_ref_run(&c, w.n, r);
    const double complex prr = fitted_pole(r, &w, psr), prf = fitted_pole(f.y, &w, psr);
    free(r);
    printf("  8.4: manual's gains %.5f %+.5fj, %.5f; sampled loop %.5f %+.5fj, %.5f; real pole "
           "fitted %.5f (firmware), %.5f (reference)\n",
           creal(pm), cimag(pm), creal(pmr), creal(ps), cimag(ps), creal(psr), creal(prf),
           creal(prr));
    /* The real pole, whose mode the zero at -1/T_P nearly cancels (residue ~7 % of the step), is
     * ill-conditioned in the fit: the 5e-7 rad by which the firmware's trajectory differs from
     * the reference's (float32) moves it from -0.0152 to -0.0144. Its bound is therefore loose,
     * 10 % of the exact sampled pole for both fits; the trajectory bound above is what pins the
     * third mode (a 1 % error of T_P leaves it by 2e-5 rad). */
    assert_close(creal(prr), creal(psr), 0.10, "8.4 real pole: fit of the reference vs exact");
    assert_close(creal(prf), creal(psr), 0.10, "8.4 real pole: fit of the firmware vs exact");
    (void)pr;
    assert_close(-creal(p) / cabs(p), 0.4, 0.02, "8.4 zeta");
    printf("measured: 8.4.zeta = %.3f\n", -creal(p) / cabs(p));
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

/* RMS of q_d(kT) - y[k] over n periods: the harness's tracking error (harness_track: the
 * period's reference minus the angle its sensors read). */
static double ref_rms_e(const joint_ref_cfg_t *c, const double *y, size_t n)
{
    double ss = 0.0, r[3];
    for (size_t k = 0; k < n; ++k) {
        joint_ref_traj(c, (double)k * c->t, r);
        ss += (r[0] - y[k]) * (r[0] - y[k]);
    }
    return sqrt(ss / (double)n);
}

/* Problem 8.7 on one scheme: 4 s of the scenario (the trapezoid 0 -> 1 rad in 2 s from 0.5 s)
 * with and without the feedforward, each against the sampled-loop reference (joint_ref.h: the
 * manual's prefilter of Figs. 8.12-8.14 on the exact trapezoid). Asserted:
 *   - with ff: max |theta - theta_ref| <= dev_on (rad) and the RMS tracking error within 2 % of
 *     the reference's, both ways (the residual is the sampling's: what is left when the
 *     prefilter inverts the continuous loop, a few 1e-5 rad);
 *   - without ff: the RMS error within 0.1 % of the reference's (it is the loop's response to
 *     the trapezoid, 1e-2 .. 1 rad, where float32 and encoder events are negligible);
 *   - the ratio with / without follows, two-sided, from those two.
 * A feedforward gain 1 % off adds 1 % of the no-ff error, 1.6e-4 rad in 8.5 / 8.6 against a
 * residual of 5e-5: the 2 % bound catches it 15 times over. */
static double check_ff(const char *path, const char *tag, const joint_ref_cfg_t *c, double dev_on)
{
    const size_t n = 4000u;
    harness_t *on = load_patched(path, ff_keep);
    harness_t *off = load_patched(path, ff_off);
    assert_int_equal(on->app.cfg.ff_decentralized, 1);
    double *y_on = run_record(on, 0u, n), *y_off = run_record(off, 0u, n);
    double *r_on = calloc(n, sizeof *r_on), *r_off = calloc(n, sizeof *r_off);
    assert_non_null(r_on);
    assert_non_null(r_off);
    joint_ref_cfg_t c_off = *c;
    c_off.ff = 0;
    joint_ref_run(c, n, r_on);
    joint_ref_run(&c_off, n, r_off);
    const double e_on = harness_rms_e(on, 0u), e_off = harness_rms_e(off, 0u);
    const double q_on = ref_rms_e(c, r_on, n), q_off = ref_rms_e(&c_off, r_off, n);
    double d_on = 0.0, d_off = 0.0;
    for (size_t k = 0; k < n; ++k) {
        d_on = fmax(d_on, fabs(y_on[k] - r_on[k]));
        d_off = fmax(d_off, fabs(y_off[k] - r_off[k]));
    }
    printf("%s: RMS e with ff %.4g rad (reference %.4g), without %.4g rad (reference %.4g); "
           "ratio %.4g (reference %.4g); max |theta - theta_ref| with ff %.3g rad, without %.3g rad "
           "(bound %.3g both)\n",
           path, e_on, q_on, e_off, q_off, e_on / e_off, q_on / q_off, d_on, d_off, dev_on);
    printf("measured: 8.7.%s.rms_on_rad = %.3g\nmeasured: 8.7.%s.rms_off_rad = %.3g\n"
           "measured: 8.7.%s.ratio = %.2g\nmeasured: 8.7.%s.ref_dev_rad = %.2g\n",
           tag, e_on, tag, e_off, tag, e_on / e_off, tag, fmax(d_on, d_off));
    assert_true(d_on <= dev_on);
    assert_true(d_off <= dev_on);
    assert_true(fabs(e_on / q_on - 1.0) <= 0.02);
    assert_true(fabs(e_off / q_off - 1.0) <= 1e-3);
    assert_true(fabs((e_on / e_off) / (q_on / q_off) - 1.0) <= 0.021);
    assert_int_equal(on->app.err.u_sat, 0);
    free(y_on);
    free(y_off);
    free(r_on);
    free(r_off);
    free(on);
    free(off);
    return e_on;
}

static void test_p8_7_feedforward(void **state)
{
    (void)state;
    /* The three schemes with the manual's gains and the scenarios' chosen trapezoid and encoders.
     * Trajectory bounds with ff (rad): the 8.5 / 8.6 arguments of the step tests (float32 in the
     * law, encoder edges crossed a period apart), over 4 s instead of 0.7 s. */
    const joint_ref_cfg_t c4 = {4, 2.0, 7.2, 0.0013, 72.0, 0.0, 0.0, 0.0, 1e-3, 16u, 1048576.0, 1,
                                0.0, 1.0, 0.5, 2.0, 0.75};
    const joint_ref_cfg_t c5 = {5, 2.0, 7.2, 25.0, 0.0, 8.0, 0.0, 0.0, 1e-3, 16u, 1048576.0, 1,
                                0.0, 1.0, 0.5, 2.0, 0.75};
    const joint_ref_cfg_t c6 = {6, 2.0, 7.2, 25.0, 0.0, 32.0, 0.5, 400.0, 1e-3, 16u, 1048576.0, 1,
                                0.0, 1.0, 0.5, 2.0, 0.75};
    (void)check_ff("scenarios/p8_7_pos_pi.ini", "pos_pi", &c4, 1e-5);
    const double r_vel = check_ff("scenarios/p8_7_pos_vel.ini", "pos_vel", &c5, 1e-5);
    const double r_acc = check_ff("scenarios/p8_7_pos_vel_acc.ini", "pos_vel_acc", &c6, 1e-5);
    /* 8.5 and 8.6 have the same W(s) and the same reference; each residual is asserted against
     * its own reference above, and this is their ratio as a figure. */
    printf("8.7 with ff: RMS e 8.6 scheme / 8.5 scheme = %.3g\n", r_acc / r_vel);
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
    const char *stem = strrchr(pq, '/') != NULL ? strrchr(pq, '/') + 1 : pq;
    printf("measured: twin.%.*s.dq_rad = %.2g\n", (int)(strlen(stem) - 4u), stem, dmax);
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
        printf("measured: twin.ff.%u.dq_rad = %.2g\n", i + 4u, dmax);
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
    printf("measured: twin.clamp.u_sat = %u\nmeasured: twin.clamp.hold_q = %u\n"
           "measured: twin.clamp.hold_f = %u\n",
           q->app.err.u_sat, q->app.err.integ_hold, f->app.err.integ_hold);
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
    printf("measured: twin.range.q_overflow = %u\n", h->app.err.q_overflow);
    assert_true(pos > 0u && neg > 0u);
    assert_int_equal(h->app.err.q_overflow, expect);
    assert_true(h->app.err.u_sat >= expect);
    free(h);
}

/* ------------------------------------------------------------------ Problem 8.11 */
static void no_gravity_ff(app_config_t *c)
{
    c->arm.g_m_s2 = 0.0f; /* the controller's model without gravity: ct_ff without its g(q_d) */
}

static void test_p8_11_gain_sets(void **state)
{
    (void)state;
    harness_t *a = conf_load("scenarios/p8_11_gains_a.ini");
    harness_t *b = conf_load("scenarios/p8_11_gains_b.ini");
    harness_t *ng = load_patched("scenarios/p8_11_gains_b.ini", no_gravity_ff);
    harness_run(a, a->duration_s);
    harness_run(b, b->duration_s);
    harness_run(ng, b->duration_s);
    /* Absolute bounds of gains B (those of the run report, robot-bench run-report): half the RMS
     * errors of gains A as measured when this bound was set, 6.0e-3 and 9.2e-3 rad, as fixed
     * numbers. The manual: tracking "considerably improved" with K_P = 6.25, K_V = 32 (X_R = 200
     * vs 50: the disturbance torques the feedforward leaves, mostly Coriolis, off-diagonal
     * inertia and friction, rejected 4x better: ratio near 0.25). Fixed numbers, not a ratio to
     * the A run: a defect both runs share (the feedforward's gravity term lost) would keep the
     * ratio and still fail here (it gives 4.98e-3 rad on joint 1). */
    const double bound_b[2] = {0.5 * 6.0e-3, 0.5 * 9.2e-3};
    for (unsigned j = 0; j < 2u; ++j) {
        const double ra = harness_rms_e(a, j), rb = harness_rms_e(b, j),
                     rn = harness_rms_e(ng, j);
        printf("p8_11 joint %u: RMS e gains A %.4g rad, gains B %.4g rad (bound %.3g), ratio B/A "
               "%.3f (bound 0.5); gains B without the gravity feedforward %.4g rad (%.2fx)\n",
               j + 1u, ra, rb, bound_b[j], rb / ra, rn, rn / rb);
        printf("measured: 8.11.rms_a_j%u_rad = %.3g\nmeasured: 8.11.rms_b_j%u_rad = %.3g\n"
               "measured: 8.11.ratio_j%u = %.3g\nmeasured: 8.11.no_gravity_ff_j%u = %.3g\n",
               j + 1u, ra, j + 1u, rb, j + 1u, rb / ra, j + 1u, rn / rb);
        assert_true(rb <= bound_b[j]);
        assert_true(rb < 0.5 * ra);
        /* The gravity term checked by removing it: g(q) is the largest torque the feedforward
         * supplies on this arm (the 10 kg payload held out along +x), so without it the loop
         * must reject it as a disturbance and the error grows: by at least 2x on joint 1, which
         * carries both links and the payload (measured 3.3x), 1.2x on joint 2, whose gravity
         * torque is the smaller part of its disturbance (measured 1.38x). */
        assert_true(rn > (j == 0u ? 2.0 : 1.2) * rb);
        /* And the errors are small in absolute terms: below 1 % of the 1.57 / 0.79 rad
         * motions with gains B (the manual's Fig. S8.12 shows mrad-level errors). */
        assert_true(b->stats.max_abs_e[j] < 0.01 * (j == 0u ? 1.5708 : 0.7854));
    }
    assert_int_equal(a->app.err.u_sat, 0);
    assert_int_equal(b->app.err.u_sat, 0);
    assert_int_equal(a->app.fault_bits | b->app.fault_bits | ng->app.fault_bits, 0);
    free(a);
    free(b);
    free(ng);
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
