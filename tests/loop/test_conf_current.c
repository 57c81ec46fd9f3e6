/* Conformance of the Problem 5.3 current loop (firmware/app/ctl_current.c) run at 20 kHz in the
 * in-process harness on the motor plant in voltage drive (scenarios/p5_3_fw.ini).
 * Reference: the manual's closed loop I_a/V'_c = (1 + s T_I)/(1 + s b + s^2 a), a = L_a/K_I,
 * b = (R_a + K_I T_I)/K_I (Omega_m = 0, T_v ~ 0, G_v k_i = 1), whose step response is computed
 * here in closed form: with sigma = b/(2a), w_n^2 = 1/a, w_d = sqrt(w_n^2 - sigma^2),
 *   y(t) = 1 - e^(-sigma t) (cos w_d t + sigma/w_d sin w_d t) + T_I w_n^2/w_d e^(-sigma t) sin w_d t.
 * Run from the repository root. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define SCEN "scenarios/p5_3_fw.ini"
#define K_I 21592.0
#define T_I 0.000416
#define R_A 0.2
#define L_A 0.002
#define N_RUN 400u /* 20 ms at 20 kHz */

static double y_ref(double t)
{
    const double a = L_A / K_I;
    const double b = (R_A + K_I * T_I) / K_I;
    const double sig = b / (2.0 * a);
    const double wn2 = 1.0 / a;
    const double wd = sqrt(wn2 - sig * sig);
    if (t < 0.0) {
        return 0.0;
    }
    const double e = exp(-sig * t);
    return 1.0 - e * (cos(wd * t) + sig / wd * sin(wd * t)) + T_I * wn2 / wd * e * sin(wd * t);
}

/* ---- the sampled loop: the reference that carries the 20 kHz sampling.
 * The closed form above is the manual's continuous loop; the firmware runs it sampled. This is
 * the same loop built from the manual's blocks and the stated sampling, in double, sharing no
 * code with the firmware or the plant:
 *   - the motor of scenarios/p5_3_fw.ini (R_a, L_a, k_v, k_t, I_m, F_m, G_v = 1, T_v = 0) as the
 *     linear ODE x' = A x + B v, x = [i_a, omega_m], under a zero-order hold of period T: its
 *     exact discrete equivalent Phi = e^(A T), Gamma = int_0^T e^(A s) ds B (power series to 30
 *     terms: |A| T = 0.005, the series converges to double precision in 8);
 *   - the current read at the start of the period, rounded to the 1e-4 A channel LSB;
 *   - C_i(s) = K_I (1 + s T_I)/s with a held input: u_k = K_I T_I e_k + x_k, x_(k+1) = x_k +
 *     K_I T e_k, e_k = v'_c - k_i i_k (k_i = 1).
 * i_ref[m] is the current sensed m periods after the step. */
typedef struct {
    double phi[2][2], gam[2];
} zoh2_t;

#define K_V 0.2    /* V s/rad, scenario [motor] */
#define K_T 0.2    /* N m/A */
#define I_M 0.0014 /* kg m^2 */
#define F_M 0.01   /* N m s/rad */

static zoh2_t motor_zoh(double ts)
{
    const double a[2][2] = {{-R_A / L_A, -K_V / L_A}, {K_T / I_M, -F_M / I_M}};
    double term[2][2] = {{1.0, 0.0}, {0.0, 1.0}}; /* (A T)^n / n! */
    double integ[2][2] = {{ts, 0.0}, {0.0, ts}};  /* sum T (A T)^n / (n+1)! */
    zoh2_t z = {{{1.0, 0.0}, {0.0, 1.0}}, {0.0, 0.0}};
    for (int n = 1; n < 30; ++n) {
        double t2[2][2];
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 2; ++j) {
                t2[i][j] = (term[i][0] * a[0][j] + term[i][1] * a[1][j]) * ts / (double)n;
            }
        }
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 2; ++j) {
                term[i][j] = t2[i][j];
                z.phi[i][j] += t2[i][j];
                integ[i][j] += t2[i][j] * ts / (double)(n + 1);
            }
        }
    }
    z.gam[0] = integ[0][0] / L_A; /* B = [G_v / L_a, 0] */
    z.gam[1] = integ[1][0] / L_A;
    return z;
}

static void sampled_ref(double k_i, double ts, unsigned n, double *i_ref)
{
    const zoh2_t z = motor_zoh(ts);
    double i = 0.0, w = 0.0, x = 0.0;
    for (unsigned m = 0; m < n; ++m) {
        i_ref[m] = i;
        const double iq = round(i / 1e-4) * 1e-4;
        const double e = 1.0 - iq;
        const double u = k_i * T_I * e + x;
        x += k_i * ts * e;
        const double i1 = z.phi[0][0] * i + z.phi[0][1] * w + z.gam[0] * u;
        w = z.phi[1][0] * i + z.phi[1][1] * w + z.gam[1] * u;
        i = i1;
    }
}

typedef struct {
    double settle_s;    /* last instant outside the 1 % band, + one period, from the step */
    double peak_a;
    double final_a;
    double max_dev_a;   /* max |i - y_ref| over the run */
    double max_dev_sampled_a; /* max |i - i_ref| of the sampled-loop reference */
} cur_result_t;

static cur_result_t run(double t_v_s)
{
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg(SCEN, &sc, &ac);
    sc.plant.motor.t_v_s = t_v_s;
    harness_t *h = conf_init(&sc.plant, &ac);
    const double ts = sc.plant.period_s;
    /* loop and plant periods agree (to float rounding, 2^-24 relative) */
    assert_true(fabs(ts - (double)ac.cur.ts_s) < 1e-6 * ts);
    cur_result_t r = {0.0, 0.0, 0.0, 0.0, 0.0};
    double i_ref[N_RUN];
    sampled_ref(K_I, ts, N_RUN, i_ref);
    long k_step = -1;
    long k_last_out = -1;
    for (unsigned k = 0; k < N_RUN; ++k) {
        harness_step(h);
        if (k_step < 0 && h->app.cs.cur.v_ref_v > 0.5f) {
            k_step = (long)k; /* the first period driven by the step */
        }
        if (k_step >= 0) {
            const double i_now = h->sens.truth.i_a_a[0]; /* sensed in this period: t = k T */
            const double t = (double)(k - (unsigned)k_step) * ts;
            if (fabs(i_now - 1.0) > 0.01) {
                k_last_out = (long)k;
            }
            if (i_now > r.peak_a) {
                r.peak_a = i_now;
            }
            const double dev = fabs(i_now - y_ref(t));
            if (dev > r.max_dev_a) {
                r.max_dev_a = dev;
            }
            const double dev_s = fabs(i_now - i_ref[k - (unsigned)k_step]);
            if (dev_s > r.max_dev_sampled_a) {
                r.max_dev_sampled_a = dev_s;
            }
            r.final_a = i_now;
        }
    }
    assert_true(k_step >= 0);
    r.settle_s = (double)(k_last_out + 1 - k_step) * ts;
    assert_int_equal(h->app.err.nonfinite, 0);
    assert_int_equal(h->app.err.integ_hold, 0); /* 100 V clamp never reached */
    free(h);
    return r;
}

/* The manual's design claim, checked on the closed form: 1 % settling of the continuous loop
 * within 2 ms (zeta = 0.7). */
static void test_reference_settles_in_2ms(void **state)
{
    (void)state;
    double last = 0.0;
    for (double t = 0.0; t < 0.01; t += 1e-6) {
        if (fabs(y_ref(t) - 1.0) > 0.01) {
            last = t;
        }
    }
    printf("5.3 closed form: 1 %% settling %.3f ms, peak %.3f\n", last * 1e3, y_ref(0.00075));
    printf("measured: 5.3.closed.settle_ms = %.3g\nmeasured: 5.3.closed.peak = %.3g\n", last * 1e3,
           y_ref(0.00075));
    assert_true(last < 0.002); /* manual: t_s = 4.6/(zeta w_n) = 2 ms */
    assert_true(last > 0.001); /* not trivially fast: the bound is meaningful */
}

/* Firmware PI at 20 kHz, T_v = 0 as the manual's design. */
static void test_firmware_loop_settles(void **state)
{
    (void)state;
    const cur_result_t r = run(0.0);
    printf("5.3 firmware 20 kHz, T_v = 0: settling %.3f ms, peak %.4f A, final %.5f A, "
           "max |i - closed form| %.4f A, max |i - sampled loop| %.3g A (bound 1e-4)\n",
           r.settle_s * 1e3, r.peak_a, r.final_a, r.max_dev_a, r.max_dev_sampled_a);
    printf("measured: 5.3.settle_ms = %.3g\nmeasured: 5.3.peak_a = %.4g\n"
           "measured: 5.3.dev_closed_form_a = %.2g\nmeasured: 5.3.dev_sampled_a = %.2g\n",
           r.settle_s * 1e3, r.peak_a, r.max_dev_a, r.max_dev_sampled_a);
    /* The sampled loop: within 1e-4 A (one channel LSB) of the reference above. What may differ
     * is float32 rounding in the law (6e-8 of ~9 V) and the RK4 plant (< 1e-10 A); a current
     * crossing a rounding edge one period apart changes one voltage by K_I T_I 1e-4 = 9e-4 V,
     * 2e-5 A of current. A K_I 1 % off moves the response by ~3e-3 A. */
    assert_true(r.max_dev_sampled_a <= 1e-4);
    /* "about 2 ms": the 20 kHz zero-order hold adds ~T/2 = 25 us of delay at w_n = 3286 rad/s
     * (4.7 deg of phase), which lowers the damping; 2.5 ms = 2 ms + 25 %. */
    assert_true(r.settle_s <= 0.0025);
    /* Steady state: the integrator removes the back-emf disturbance; 0.5 % >> ADC LSB 1e-4 A. */
    assert_true(fabs(r.final_a - 1.0) < 0.005);
    /* Shape: within 0.1 A of the continuous closed form (the sampling's delay and the back-emf,
     * which the closed form neglects; the sampled loop above is the tight check). */
    assert_true(r.max_dev_a < 0.1);
}

/* With the book's amplifier lag T_v = 0.1 ms (unmodelled by the manual's design). */
static void test_firmware_loop_with_amplifier_lag(void **state)
{
    (void)state;
    const cur_result_t r = run(0.0001);
    printf("5.3 firmware 20 kHz, T_v = 0.1 ms: settling %.3f ms, peak %.4f A, final %.5f A\n",
           r.settle_s * 1e3, r.peak_a, r.final_a);
    printf("measured: 5.3.tv.settle_ms = %.3g\nmeasured: 5.3.tv.peak_a = %.3g\n",
           r.settle_s * 1e3, r.peak_a);
    /* The extra 0.1 ms lag costs phase (18 deg at w_n): slower settling but still stable and
     * within 3 ms; the overshoot stays below 60 % (a loop near instability rings far more). */
    assert_true(r.settle_s <= 0.003);
    assert_true(r.peak_a < 1.6);
    assert_true(fabs(r.final_a - 1.0) < 0.005);
}

static void test_config_rejected(void **state)
{
    (void)state;
    app_config_t ac;
    char err[512];
    assert_int_equal(ctl_scenario_load(SCEN, &ac, err, sizeof err), ctl_scenario_ok);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    app_config_t bad = ac;
    bad.cur.ts_s = 0.0f;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = ac;
    bad.cur.k_ci_1_s = -1.0f;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = ac;
    bad.cur.i_lsb_a = NAN;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    assert_int_equal(app_init(a, &ac), app_ok);
    assert_int_equal(a->cs.out_mode, wire_mode_voltage);
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reference_settles_in_2ms),
        cmocka_unit_test(test_firmware_loop_settles),
        cmocka_unit_test(test_firmware_loop_with_amplifier_lag),
        cmocka_unit_test(test_config_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
