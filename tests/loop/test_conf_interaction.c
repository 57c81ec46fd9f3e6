/* Conformance of the interaction laws (firmware/app/ctl_interaction.c) in the in-process harness
 * on the torque-controlled arm against the compliant plane (Problems 9.3 and 9.10).
 * Figures use the plant's TRUE tip position, velocity and contact force (the controller sees a
 * 16-bit joint encoder, 4096-cpr motor encoders and a 0.01 N force sensor with 0.05 N noise).
 * Plane frame (manual 9.3): x_c = [1 1]/sqrt2 along the plane, y_c = [-1 1]/sqrt2 its outward
 * normal through o_r = [1 0]; lambda = force of the tip on the plane along y_c (= -f_tip . y_c).
 * Joint encoder quantization 2pi/2^16 = 9.6e-5 rad moves the controller's tip estimate by up to
 * ~1.4 m x 9.6e-5 = 1.3e-4 m, i.e. 0.7 N through K_P = 5000 N/m: that sets the force bounds.
 * Run from the repository root. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/core/arm2.h"
#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define S2 0.70710678118654752

typedef struct {
    double lambda_ss_n;     /* mean lambda over the last 0.5 s */
    double lambda_max_abs;  /* max |lambda| over the run */
    double depth_ss_m;      /* mean penetration over the last 0.5 s */
    double e_xc_max_m;      /* max |(p_d - p) . x_c| while moving (t >= path start) */
    double e_xc_end_m;      /* |(p_d - p) . x_c| at the end */
    double e_nu_max_m_s;    /* max |sdot_d - pdot . x_c| */
    double t_90_s;          /* first time lambda reaches 90 % of its steady value */
    double s_end_m;         /* travelled distance along x_c */
} ix_result_t;

static ix_result_t run(const char *path, double duration_s, float k_hat_override, double *lam_out)
{
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg(path, &sc, &ac);
    if (k_hat_override > 0.0f) {
        ac.ix.k_env_hat_n_m = k_hat_override;
    }
    harness_t *h = conf_init(&sc.plant, &ac);
    arm2_f32_t arm; /* kinematics only, for the true tip velocity */
    assert_int_equal(arm2_init_f32(&arm, &ac.arm), arm2_ok);
    const double xc[2] = {S2, S2};
    const double yc[2] = {-S2, S2};
    const double o_r[2] = {sc.plant.plane.o_r_m[0], sc.plant.plane.o_r_m[1]};
    const long n = lround(duration_s / 1e-3);
    const long n_tail = 500;
    ix_result_t r = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0};
    double lam[6000];
    assert_true(n <= 6000);
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        const plant_sensors_t *t = &h->sens;
        const app_ix_state_t *s = &h->app.cs.ix;
        const double lambda = -(t->truth.f_tip_n[0] * yc[0] + t->truth.f_tip_n[1] * yc[1]);
        const double ep[2] = {(double)s->p_d_m[0] - t->truth.tip_m[0],
                              (double)s->p_d_m[1] - t->truth.tip_m[1]};
        const double e_xc = ep[0] * xc[0] + ep[1] * xc[1];
        const float qf[2] = {(float)t->truth.q_rad[0], (float)t->truth.q_rad[1]};
        arm2_mat2_f32_t j;
        arm2_jacobian_f32(&arm, qf, &j);
        double v[2];
        for (unsigned i = 0; i < 2u; ++i) {
            v[i] = (double)j.m[i][0] * t->truth.dq_rad_s[0] +
                   (double)j.m[i][1] * t->truth.dq_rad_s[1];
        }
        const traj_point_f32_t sp =
            traj_trap_f32_eval(&s->path, h->app.mon.t_s - ac.ix.path_t0_s);
        const double e_nu = (double)sp.qd_rad_s - (v[0] * xc[0] + v[1] * xc[1]);
        const double depth = -((t->truth.tip_m[0] - o_r[0]) * yc[0] +
                               (t->truth.tip_m[1] - o_r[1]) * yc[1]);
        lam[k] = lambda;
        r.lambda_max_abs = fmax(r.lambda_max_abs, fabs(lambda));
        r.e_nu_max_m_s = fmax(r.e_nu_max_m_s, fabs(e_nu));
        if ((double)h->app.mon.t_s >= (double)ac.ix.path_t0_s) {
            r.e_xc_max_m = fmax(r.e_xc_max_m, fabs(e_xc));
        }
        if (k >= n - n_tail) {
            r.lambda_ss_n += lambda / (double)n_tail;
            r.depth_ss_m += depth / (double)n_tail;
        }
        r.e_xc_end_m = fabs(e_xc);
        r.s_end_m = (t->truth.tip_m[0] - (double)ac.ix.p0_m[0]) * xc[0] +
                    (t->truth.tip_m[1] - (double)ac.ix.p0_m[1]) * xc[1];
    }
    if (lam_out != NULL) {
        for (long k = 0; k < n; ++k) {
            lam_out[k] = lam[k];
        }
    }
    for (long k = 0; k < n; ++k) {
        if (fabs(lam[k]) >= 0.9 * fabs(r.lambda_ss_n)) {
            r.t_90_s = (double)k * 1e-3;
            break;
        }
    }
    assert_int_equal(h->app.err.nonfinite, 0);
    assert_int_equal(h->app.err.u_sat, 0); /* no torque clamp, no singular J */
    assert_int_equal(h->app.fault_bits, 0);
    assert_int_equal(h->plant.err.bad_input_mode, 0); /* torque mode reached the arm */
    free(h);
    return r;
}

/* 9.3 impedance: along y_c the closed loop m_dy y'' + k_Dy y' + (k_Py + k) y = k y_r + k_Py y_d
 * (manual) settles at y - y_r = k_Py (y_d - y_r)/(k_Py + k), i.e. lambda = k k_Py (y_d - y_r) /
 * (k_Py + k), computed here from the scenario's numbers (y_d - y_r = y_off = -0.02 m: -50 N). */
static void test_impedance_9_3(void **state)
{
    (void)state;
    const char *path = "scenarios/p9_3.ini";
    app_config_t ac;
    scenario_t sc;
    char err[512];
    assert_int_equal(ctl_scenario_load(path, &ac, err, sizeof err), ctl_scenario_ok);
    assert_int_equal(scenario_load(path, &sc, err, sizeof err), 0);
    const double k = sc.plant.plane.k_n_m;
    const double kp = (double)ac.ix.kp_n_m[1];
    const double lambda_exp = k * kp * (double)ac.ix.y_off_m / (kp + k);
    static double lam[3000];
    const ix_result_t r = run(path, 3.0, 0.0f, lam);
    /* The force transient against the manual's impedance along y_c: the tip starts on the plane
     * (o_r) at rest and y_d - y_r = y_off from t = 0, so y_e^c - y_r^c is the step response of
     * m_d y'' + k_D y' + (k_P + k) y = k_P y_off and lambda = k y:
     *   lambda(t) = lambda_ss (1 - e^(-sigma t) (cos w_d t + sigma/w_d sin w_d t)),
     * w_n^2 = (k_P + k)/m_d, zeta = k_D / (2 sqrt(m_d (k_P + k))) (0.8 here, 1.5 % overshoot).
     * Over the 0.5 s before the path starts, |lambda - lambda(t)| <= 1 N (the steady-state bound
     * below: encoder quantization through K_P and the force sensor; measured 0.27 N, the 1 ms
     * sampling included); and the peak within 1 N of |lambda_ss| (1 + overshoot(zeta)). 10 % less
     * damping (zeta 0.72) moves the transient by 2.3 N; the 44 % of a damping error that the
     * former 60 N bound accepted, by 13.5 N. */
    /* the manual's impedance (M_d = 100, K_D = 1600, K_P = 5000) and plane (k = 5000 N/m), not the
     * scenario's values: the reference must not follow a wrong number in the file */
    const double md = 100.0, kd = 1600.0, kpm = 5000.0, km = 5000.0;
    const double wn = sqrt((kpm + km) / md), zeta = kd / (2.0 * sqrt(md * (kpm + km)));
    const double sig = zeta * wn, wd = wn * sqrt(1.0 - zeta * zeta);
    const double os = exp(-M_PI * zeta / sqrt(1.0 - zeta * zeta));
    const double lambda_m = -km * kpm * 0.02 / (kpm + km); /* -50 N */
    double dev = 0.0, peak = 0.0;
    for (long i = 0; i < 500; ++i) {
        const double t = (double)i * 1e-3;
        const double pred = lambda_m * (1.0 - exp(-sig * t) * (cos(wd * t) + sig / wd * sin(wd * t)));
        dev = fmax(dev, fabs(lam[i] - pred));
        peak = fmax(peak, fabs(lam[i]));
    }
    printf("9.3: zeta_y %.3f, overshoot %.2f %%; transient max |lambda - lambda(t)| %.3f N (bound 1), "
           "peak %.2f N (bound %.2f)\n",
           zeta, 100.0 * os, dev, peak, fabs(lambda_m) * (1.0 + os) + 1.0);
    printf("measured: 9.3.lambda_ss_n = %.4g\nmeasured: 9.3.transient_dev_n = %.2g\n"
           "measured: 9.3.peak_n = %.3g\n",
           r.lambda_ss_n, dev, peak);
    assert_true(dev <= 1.0);
    assert_true(peak <= fabs(lambda_m) * (1.0 + os) + 1.0);
    printf("9.3: lambda_ss %.3f N (expected %.3f), max |lambda| %.2f N, depth %.5f m, "
           "max |e_xc| moving %.2e m, |e_xc| end %.2e m, s_end %.4f m\n",
           r.lambda_ss_n, lambda_exp, r.lambda_max_abs, r.depth_ss_m, r.e_xc_max_m,
           r.e_xc_end_m, r.s_end_m);
    printf("measured: 9.3.depth_mm = %.3g\nmeasured: 9.3.e_xc_moving_m = %.2g\n"
           "measured: 9.3.e_xc_end_m = %.2g\n",
           1e3 * r.depth_ss_m, r.e_xc_max_m, r.e_xc_end_m);
    assert_true(fabs(lambda_exp + 50.0) < 1e-4); /* the -50 N design (y_off is a float) */
    /* constant force: 1 N = encoder quantization through K_P (top) + 0.05 N sensor noise */
    assert_true(fabs(r.lambda_ss_n - lambda_exp) < 1.0);
    /* over the whole run, the motion along x_c included: within the transient's peak bound
     * (the impedance decouples x_c and y_c; measured 50.5 N) */
    assert_true(r.lambda_max_abs <= fabs(lambda_m) * (1.0 + os) + 1.0);
    /* null position error along the free direction x_c: 1 mm while moving (the impedance
     * follows p_d'' exactly with the model; quantization 1.3e-4 m), 0.3 mm at rest */
    assert_true(r.e_xc_max_m < 1e-3);
    assert_true(r.e_xc_end_m < 3e-4);
    /* the whole path was travelled (0.5 m) */
    assert_true(fabs(r.s_end_m - (double)ac.ix.path_len_m) < 1e-3);
}

/* 9.10 hybrid, stiffness known and estimated (4000 N/m): the force reaches lambda_d = -50 N, the
 * velocity error along x_c stays small, and the plane complies by lambda_d / k = 0.01 m. */
static void check_hybrid(const char *path, const char *tag, ix_result_t *out)
{
    const ix_result_t r = run(path, 3.0, 0.0f, NULL);
    printf("9.10 %s: lambda_ss %.3f N, max |lambda| %.2f N, t_90 %.3f s, depth %.5f m, "
           "max |e_nu| %.4f m/s, s_end %.4f m\n",
           tag, r.lambda_ss_n, r.lambda_max_abs, r.t_90_s, r.depth_ss_m, r.e_nu_max_m_s,
           r.s_end_m);
    const char *key = strstr(path, "_est") != NULL ? "est" : "known";
    printf("measured: 9.10.%s.lambda_ss_n = %.3f\nmeasured: 9.10.%s.depth_mm = %.2f\n"
           "measured: 9.10.%s.e_nu_max_m_s = %.2g\nmeasured: 9.10.%s.t_90_s = %.3f\n"
           "measured: 9.10.%s.lambda_max_n = %.1f\n",
           key, r.lambda_ss_n, key, 1e3 * r.depth_ss_m, key, r.e_nu_max_m_s, key, r.t_90_s, key,
           r.lambda_max_abs);
    /* force regulation: the integral-free force loop has zero steady error with any l_f;
     * 1 N as in 9.3 (quantized velocity in lambdadot_hat averages out) */
    assert_true(fabs(r.lambda_ss_n + 50.0) < 1.0);
    /* plane deflection = 50 N / 5000 N/m = 0.01 m, +/- 1 N / k = 2e-4 m */
    assert_true(fabs(r.depth_ss_m - 0.01) < 2e-4);
    /* velocity error: 2 % of the 0.5 m/s cruise (omega_n = 10 rad/s PI with the exact model;
     * the motor encoders quantize the measured velocity by ~0.01 m/s) */
    assert_true(r.e_nu_max_m_s < 0.01); /* measured 1.5e-3 m/s */
    assert_true(r.lambda_max_abs < 60.0);
    assert_true(fabs(r.s_end_m - 0.5) < 2e-3); /* the velocity integral keeps the path */
    *out = r;
}

static void test_hybrid_9_10(void **state)
{
    (void)state;
    ix_result_t known;
    ix_result_t est;
    check_hybrid("scenarios/p9_10.ini", "k_hat = 5000", &known);
    check_hybrid("scenarios/p9_10_est.ini", "k_hat = 4000", &est);
    /* the estimate multiplies the force loop's stiffness by l_f = 1.25 (omega_n 10 -> 11.18
     * rad/s): the force rises faster than with the exact stiffness */
    assert_true(est.t_90_s > 0.0 && known.t_90_s > 0.0);
    assert_true(est.t_90_s < known.t_90_s);
}

static void test_config_rejected(void **state)
{
    (void)state;
    app_config_t ac;
    char err[512];
    assert_int_equal(ctl_scenario_load("scenarios/p9_10.ini", &ac, err, sizeof err),
                     ctl_scenario_ok);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    app_config_t bad = ac;
    bad.ix.k_env_hat_n_m = 0.0f; /* c_hat = 1/k_hat undefined */
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = ac;
    bad.ix.path_vel_m_s = 0.1f; /* 0.5 m in 1.5 s needs > 0.333 m/s */
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.ctl = app_ctl_impedance;
    bad.ix.md_kg[0] = 0.0f; /* M_d^-1 */
    assert_int_equal(app_init(a, &bad), app_err_gain);
    assert_int_equal(app_init(a, &ac), app_ok);
    assert_int_equal(a->cs.out_mode, wire_mode_torque);
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_impedance_9_3),
        cmocka_unit_test(test_hybrid_9_10),
        cmocka_unit_test(test_config_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
