/* Conformance of the model-based joint-space controllers (manual Problems 8.10, 8.12, 8.13,
 * 8.14; firmware/app/ctl_model_based.c) in the in-process closed loop (tools/harness/harness.h):
 * the real scenario files, the real plant (host_sim, RK4 at 0.1 ms, 16-bit Gray encoders on the
 * joints, 4096-count incremental encoders on the motors) and the real app, torque-controlled arm
 * with the 10 kg payload.
 *
 * Resolution that limits every "near zero" bound: one absolute-encoder LSB is
 * 2 pi / 2^16 = 9.59e-5 rad (LSB below); the velocity estimate has an LSB of 0.0153 rad/s.
 * The error is e = q_d - q_true (harness.h), so the quantization of the measurement shows up in e.
 *
 * Run from the repository root (tools/run_tests.sh does): scenario paths are relative to it.
 * With H9_CSV_DIR set, the 8.14 test also writes H9_CSV_DIR/p8_14_m_hat.csv (t_s, m_hat_kg), a
 * debugging aid; the assertions do not depend on it. The figures (robot-bench plots, make plots)
 * take the estimate from the harness log's m_load_hat_kg column instead. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/ctl_model_based.h"
#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tests/common/arm_book.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define LSB_RAD (6.283185307179586 / 65536.0)
#define G_M_S2 9.81

/* ------------------------------------------------------------------ helpers */
/* Per-run measurements over windows of the reference time t. */
typedef struct {
    double rms_e[2];         /* whole run */
    double max_abs_e[2];     /* whole run */
    double max_abs_e_after[2]; /* t >= t_after */
    double mean_e_ss[2];     /* mean over t >= t_ss (steady state) */
    double max_abs_e_ss[2];  /* max |e| over t >= t_ss */
    double max_abs_u[2];
    unsigned long n_u_clamped; /* periods with |u_j| at the clamp */
    double dm_at_t_after;    /* |m^ - m_L| (plant payload) at the first period with t >= t_after */
    double max_abs_dm_after; /* max |m^ - m_L| over t >= t_after */
} run_t;

static run_t run(harness_t *h, double t_after, double t_ss, FILE *m_hat_csv)
{
    run_t r;
    memset(&r, 0, sizeof r);
    const long n = lround(h->duration_s / (double)APP_TS_S);
    long n_ss = 0;
    int seen_after = 0;
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        const double t = (double)h->app.mon.t_s;
        for (unsigned j = 0; j < 2u; ++j) {
            const double e = (double)h->app.mon.q_d_rad[j] - h->sens.truth.q_rad[j];
            const double u = fabs((double)h->cmd.u[j]);
            r.rms_e[j] += e * e;
            r.max_abs_e[j] = fmax(r.max_abs_e[j], fabs(e));
            r.max_abs_u[j] = fmax(r.max_abs_u[j], u);
            if (u >= (double)h->app.cfg.servo[j].u_max) {
                r.n_u_clamped++;
            }
            if (t >= t_after) {
                r.max_abs_e_after[j] = fmax(r.max_abs_e_after[j], fabs(e));
            }
            if (t >= t_ss) {
                r.mean_e_ss[j] += e;
                r.max_abs_e_ss[j] = fmax(r.max_abs_e_ss[j], fabs(e));
            }
            /* every command of these laws is a finite joint torque */
            assert_int_equal(h->cmd.mode[j], (int)wire_mode_torque);
            assert_true(isfinite((double)h->cmd.u[j]));
        }
        if (t >= t_ss) {
            n_ss++;
        }
        const double dm =
            fabs((double)h->app.cs.mb.m_load_hat_kg - h->plant.cfg.arm.m_load_kg);
        if (t >= t_after) {
            if (!seen_after) {
                r.dm_at_t_after = dm;
                seen_after = 1;
            }
            r.max_abs_dm_after = fmax(r.max_abs_dm_after, dm);
        }
        if (m_hat_csv != NULL && (k % 5) == 0) {
            fprintf(m_hat_csv, "%.3f,%.6g\n", t, (double)h->app.cs.mb.m_load_hat_kg);
        }
    }
    for (unsigned j = 0; j < 2u; ++j) {
        r.rms_e[j] = sqrt(r.rms_e[j] / (double)n);
        r.mean_e_ss[j] = (n_ss > 0) ? r.mean_e_ss[j] / (double)n_ss : 0.0;
    }
    /* nothing non-finite anywhere, no encoder fault */
    assert_int_equal(h->app.err.nonfinite, 0);
    assert_int_equal(h->app.fault_bits, 0);
    return r;
}

static void print_run(const char *name, const run_t *r)
{
    print_message("%s: rms e [%.3g %.3g] rad, max |e| [%.3g %.3g], steady mean e [%.3g %.3g], "
                  "max |u| [%.0f %.0f] N m, clamped %lu\n",
                  name, r->rms_e[0], r->rms_e[1], r->max_abs_e[0], r->max_abs_e[1],
                  r->mean_e_ss[0], r->mean_e_ss[1], r->max_abs_u[0], r->max_abs_u[1],
                  r->n_u_clamped);
}

/* ------------------------------------------------------------------ Problem 8.10 */
/* Settling time of PD + exact gravity compensation, derived from the loop linearized at q_d:
 * B(q_d) e'' + (K_D + F_v) e' + K_P e = 0 with K_P = k_p I, K_D + F_v = d I decouples along the
 * orthonormal eigenvectors of B: mode i obeys lambda_i s^2 + d s + k_p = 0. With zero initial
 * velocity every underdamped mode is bounded by c_i(0) e^(-sigma_i t) / sqrt(1 - zeta_i^2), so
 * ||e(t)|| <= ||e(0)|| e^(-sigma_min t) / sqrt(1 - zeta_max^2). t_s is the time this envelope
 * reaches bound/2 (factor 2: margin for what the linearization leaves out - the configuration-
 * dependent B and the Coriolis terms during the first, large motion - and for quantization). */
static double pd_settling_time(const harness_t *h, double bound)
{
    const app_config_t *c = &h->app.cfg;
    double b[2][2];
    book_inertia(&c->arm, (double)c->traj[1].q_f_rad, b);
    const double kp = (double)c->mb.kp[0];
    const double d = (double)c->mb.kd[0] + h->plant.cfg.arm.f_v_nm_s_rad[0];
    assert_true(fabs((kp) - ((double)c->mb.kp[1])) <= 0.0);   /* the derivation needs scalar gains */
    assert_true(fabs((d) - ((double)c->mb.kd[1] + h->plant.cfg.arm.f_v_nm_s_rad[1])) <= 0.0);
    const double tr = b[0][0] + b[1][1];
    const double det = b[0][0] * b[1][1] - b[0][1] * b[0][1];
    const double disc = sqrt(tr * tr / 4.0 - det);
    const double lam[2] = {tr / 2.0 + disc, tr / 2.0 - disc};
    double sigma_min = 1e30;
    double zeta_max = 0.0;
    for (unsigned i = 0; i < 2u; ++i) {
        const double zeta = d / (2.0 * sqrt(lam[i] * kp));
        assert_true(zeta < 1.0); /* underdamped (the envelope formula above) */
        sigma_min = fmin(sigma_min, d / (2.0 * lam[i]));
        zeta_max = fmax(zeta_max, zeta);
    }
    const double e0 = hypot((double)c->traj[0].q_f_rad - (double)c->traj[0].q_i_rad,
                            (double)c->traj[1].q_f_rad - (double)c->traj[1].q_i_rad);
    const double t_s = log(e0 / (sqrt(1.0 - zeta_max * zeta_max) * bound / 2.0)) / sigma_min;
    print_message("8.10: slowest mode sigma %.3f 1/s, zeta_max %.3f, ||e0|| %.3f rad -> t_s %.2f s\n",
                  sigma_min, zeta_max, e0, t_s);
    return t_s;
}

static void check_posture(const char *path)
{
    harness_t *h = conf_load(path);
    /* bound 2e-3 rad (~20 LSB, 0.11 deg): "reached at steady state" for a 1.8 rad step */
    const double bound = 2e-3;
    const double t_s = pd_settling_time(h, bound);
    assert_true(t_s < h->duration_s - 0.5); /* the scenario is long enough to see it */
    /* the plant's initial posture is the manual's q = [0.1 0.1] */
    assert_true(fabs((h->plant.cfg.q0_rad[0]) - (0.1)) <= 1e-12);
    assert_true(fabs((h->plant.cfg.q0_rad[1]) - (0.1)) <= 1e-12);
    const run_t r = run(h, t_s, h->duration_s - 0.5, NULL);
    print_run(path, &r);
    const char *tag = strstr(path, "posture2") != NULL ? "posture2" : "posture1";
    print_message("measured: 8.10.%s.t_s = %.3g\nmeasured: 8.10.%s.ss_e_j1_rad = %.2g\n"
                  "measured: 8.10.%s.ss_e_j2_rad = %.2g\n",
                  tag, t_s, tag, r.mean_e_ss[0], tag, r.mean_e_ss[1]);
    for (unsigned j = 0; j < 2u; ++j) {
        /* after the derived settling time, within the bound */
        assert_true(r.max_abs_e_after[j] < bound);
        /* at steady state (last 0.5 s) within 3 encoder LSB: PD with exact gravity compensation
         * has no steady-state error in theory; the encoder quantization leaves up to 1 LSB of
         * measurement error plus the dead band that K_P x 1 LSB = 0.36 N m cannot overcome
         * against the decaying transient */
        assert_true(r.max_abs_e_ss[j] < 3.0 * LSB_RAD);
        assert_int_equal(r.n_u_clamped, 0); /* gains need < 6000 N m for these steps */
    }
    free(h);
}

static void test_8_10_posture1(void **state)
{
    (void)state;
    check_posture("scenarios/p8_10_posture1.ini");
}

static void test_8_10_posture2(void **state)
{
    (void)state;
    check_posture("scenarios/p8_10_posture2.ini");
}

/* ------------------------------------------------------------------ Problem 8.12 */
static run_t run_inverse_dynamics(const char *path, harness_t **keep)
{
    harness_t *h = conf_load(path);
    assert_int_equal(h->app.cfg.ctl, app_ctl_inverse_dynamics);
    /* steady state: the trajectory ends at t0 + tf = 1.5 s; the error dynamics (omega_n = 10,
     * zeta = 0.8) decay as e^(-8 t): after 0.7 s to 0.4 % of the transient */
    const run_t r = run(h, 0.0, 2.2, NULL);
    print_run(path, &r);
    if (keep != NULL) {
        *keep = h;
    } else {
        free(h);
    }
    return r;
}

static void test_8_12_payload(void **state)
{
    (void)state;
    harness_t *h = NULL;
    const run_t nc = run_inverse_dynamics("scenarios/p8_12_nocomp.ini", &h);
    const run_t co = run_inverse_dynamics("scenarios/p8_12.ini", NULL);

    /* Non-compensated: the steady-state error the law predicts. At rest (qd = qdd_d = 0)
     * u = B^(q) K_P e + g^(q) must equal g(q), so e_ss = K_P^-1 B^(q_f)^-1 (g - g^)(q_f), with
     * g - g^ = m_L g [a1 c1 + a2 c12, a2 c12] (the payload's gravity, book data) and B^ the
     * inertia without payload. Bound: 10 % of |e_ss| (the neglected e-dependence of g and B over
     * |e| ~ 10 mrad changes them by < 2 %) plus 2 LSB of quantization. */
    const arm2_params_t *p = &h->app.cfg.arm;
    assert_true(fabs(((double)p->m_load_kg) - (0.0)) <= 0.0);
    const double m_l = h->plant.cfg.arm.m_load_kg;
    const double q1 = (double)h->app.cfg.traj[0].q_f_rad;
    const double q2 = (double)h->app.cfg.traj[1].q_f_rad;
    const double dg[2] = {m_l * G_M_S2 * ((double)p->a1_m * cos(q1) + (double)p->a2_m * cos(q1 + q2)),
                          m_l * G_M_S2 * (double)p->a2_m * cos(q1 + q2)};
    double b[2][2];
    book_inertia(p, q2, b);
    const double det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    const double kp = (double)h->app.cfg.mb.kp[0];
    const double e_ss[2] = {(b[1][1] * dg[0] - b[0][1] * dg[1]) / det / kp,
                            (-b[1][0] * dg[0] + b[0][0] * dg[1]) / det / kp};
    print_message("8.12: predicted e_ss [%.4g %.4g] rad, measured [%.4g %.4g]\n", e_ss[0],
                  e_ss[1], nc.mean_e_ss[0], nc.mean_e_ss[1]);
    for (unsigned j = 0; j < 2u; ++j) {
        assert_true(fabs(e_ss[j]) > 20.0 * LSB_RAD); /* the prediction is clearly non-zero */
        assert_true(fabs(nc.mean_e_ss[j] - e_ss[j]) < 0.1 * fabs(e_ss[j]) + 2.0 * LSB_RAD);
    }

    /* Compensated: "excellent tracking". Exact model: the error is driven only by the sensor
     * quantization and the one-period hold; bound RMS < 1e-3 rad (~10 LSB) over the whole run and
     * a steady state within 3 LSB. */
    for (unsigned j = 0; j < 2u; ++j) {
        assert_true(co.rms_e[j] < 1e-3);
        assert_true(co.max_abs_e_ss[j] < 3.0 * LSB_RAD);
    }
    /* "Degraded both during transient and at steady state": the non-compensated RMS error is at
     * least 10 times the compensated one (measured ~30x and ~70x), and the steady-state error
     * at least 20 times. */
    const double ratio1 = nc.rms_e[0] / co.rms_e[0];
    const double ratio2 = nc.rms_e[1] / co.rms_e[1];
    print_message("8.12: RMS ratio non-compensated / compensated [%.1f %.1f]\n", ratio1, ratio2);
    for (unsigned j = 0; j < 2u; ++j) {
        print_message("measured: 8.12.nocomp.rms_e_j%u_rad = %.2g\n"
                      "measured: 8.12.nocomp.ss_e_j%u_mrad = %.3g\n"
                      "measured: 8.12.nocomp.ss_e_pred_j%u_mrad = %.3g\n"
                      "measured: 8.12.comp.rms_e_j%u_rad = %.2g\nmeasured: 8.12.ratio_j%u = %.2g\n",
                      j + 1u, nc.rms_e[j], j + 1u, 1e3 * nc.mean_e_ss[j], j + 1u, 1e3 * e_ss[j],
                      j + 1u, co.rms_e[j], j + 1u, nc.rms_e[j] / co.rms_e[j]);
    }
    assert_true(ratio1 > 10.0 && ratio2 > 10.0);
    for (unsigned j = 0; j < 2u; ++j) {
        assert_true(fabs(nc.mean_e_ss[j]) > 20.0 * fabs(co.mean_e_ss[j]) ||
                    fabs(co.mean_e_ss[j]) < LSB_RAD);
    }
    free(h);
}

/* ------------------------------------------------------------------ Problem 8.13 */
static void test_8_13_robust(void **state)
{
    (void)state;
    harness_t *h = conf_load("scenarios/p8_13.ini");
    assert_int_equal(h->app.cfg.ctl, app_ctl_robust);
    /* The model is imperfect: the controller's estimate has no payload and B^ is constant. */
    assert_true(fabs(((double)h->app.cfg.arm.m_load_kg) - (0.0)) <= 0.0);
    assert_true(h->plant.cfg.arm.m_load_kg > 9.0);

    /* z = D^T Q xi: Q12 = zq, Q22 = zqd must solve the Lyapunov equation H~^T Q + Q H~ = -P
     * (eq. 8.81) with H~ = [[0, 1], [-k_P, -k_D]] per joint; Q11 follows from the (1,2) entry.
     * Residual bound 1e-6 relative: float rounding of two divisions. Q must be positive
     * definite (V = xi^T Q xi is the Lyapunov function). */
    for (unsigned j = 0; j < 2u; ++j) {
        const double kp = (double)h->app.cfg.mb.kp[j];
        const double kd = (double)h->app.cfg.mb.kd[j];
        const double p = (double)h->app.cfg.mb.p_lyap;
        const double q12 = (double)h->app.cs.mb.zq_1_s2[j];
        const double q22 = (double)h->app.cs.mb.zqd_1_s[j];
        const double q11 = kp * q22 + kd * q12;
        assert_true(fabs(-2.0 * kp * q12 + p) < 1e-6 * p);             /* entry (1,1) */
        assert_true(fabs(2.0 * (q12 - kd * q22) + p) < 1e-6 * p);      /* entry (2,2) */
        assert_true(q11 > 0.0 && q11 * q22 - q12 * q12 > 0.0);
    }

    const run_t r = run(h, 0.0, 2.2, NULL);
    print_run("scenarios/p8_13.ini", &r);
    print_message("8.13: torque at the %.0f N m clamp in %lu of %u joint-periods (chattering of w)\n",
                  (double)h->app.cfg.servo[0].u_max, r.n_u_clamped, 2u * h->cycle);
    print_message("measured: 8.13.clamped = %lu\n", r.n_u_clamped);
    free(h);
    harness_t *hn = NULL;
    const run_t nc = run_inverse_dynamics("scenarios/p8_12_nocomp.ini", &hn);
    free(hn);
    print_message("8.13: RMS robust / uncompensated inverse dynamics [%.3f %.3f]\n",
                  r.rms_e[0] / nc.rms_e[0], r.rms_e[1] / nc.rms_e[1]);
    for (unsigned j = 0; j < 2u; ++j) {
        print_message("measured: 8.13.max_e_j%u_rad = %.2g\nmeasured: 8.13.rms_ratio_j%u = %.2g\n"
                      "measured: 8.13.ss_ratio_j%u = %.2g\n",
                      j + 1u, r.max_abs_e[j], j + 1u, r.rms_e[j] / nc.rms_e[j], j + 1u,
                      fabs(r.mean_e_ss[j]) / fabs(nc.mean_e_ss[j]));
    }
    for (unsigned j = 0; j < 2u; ++j) {
        /* Bounded tracking error: |e| < 5 mrad in every period (measured: the printout; the
         * same uncertainty leaves 14-18 mrad with inverse dynamics alone). */
        assert_true(r.max_abs_e[j] < 5e-3);
        /* better than uncompensated inverse dynamics: RMS at most half (measured: printout) */
        assert_true(r.rms_e[j] < 0.5 * nc.rms_e[j]);
        /* w removes most of the payload's steady-state offset: at most half of the
         * uncompensated inverse-dynamics e_ss (2.1 and 5.0 mrad; measured 0.42x, 0.067x: joint 1
         * keeps the larger share, since eps = 0.001 chatters w at the clamp, see above) */
        assert_true(fabs(r.mean_e_ss[j]) < 0.5 * fabs(nc.mean_e_ss[j]));
    }
}

/* ------------------------------------------------------------------ Problem 8.14 */
static void test_8_14_adaptive(void **state)
{
    (void)state;
    harness_t *h = conf_load("scenarios/p8_14.ini");
    assert_int_equal(h->app.cfg.ctl, app_ctl_adaptive);
    const double m_true = h->plant.cfg.arm.m_load_kg;
    assert_true(fabs((m_true) - (10.0)) <= 1e-9);
    /* initial estimate 0 (manual) */
    assert_true(fabs(((double)h->app.cs.mb.m_load_hat_kg) - (0.0)) <= 0.0);
    FILE *csv = NULL;
    const char *dir = getenv("H9_CSV_DIR");
    if (dir != NULL) {
        char path[512];
        snprintf(path, sizeof path, "%s/p8_14_m_hat.csv", dir);
        csv = fopen(path, "w");
        if (csv != NULL) {
            fprintf(csv, "t_s,m_hat_kg\n");
        }
    }
    /* Convergence time constant at rest (derived): with the arm held still, K_D sigma takes up
     * the payload torque mismatch, sigma ~ K_D^-1 y_L (m_L - m^), so m^dot = y_L^T sigma / k_pi
     * gives a first-order decay with tau = k_pi k_D / ||y_L(q)||^2, y_L(q) = g [a1 c1 + a2 c12,
     * a2 c12] at rest (the payload's gravity column, written here independently). Quantization
     * band at rest: m^ integrates until the measured error changes sign, i.e. until the torque
     * error |m^ - m_L| ||y_L|| is within one LSB of the position stiffness K_D Lambda:
     * band = k_D lambda LSB / ||y_L||. */
    const app_mb_cfg_t *mb = &h->app.cfg.mb;
    const double kd = (double)mb->kd[0];
    const double lam = (double)mb->lambda_1_s[0];
    const double k_pi = (double)mb->k_pi;
    double yl_norm[2]; /* at q(0) and at q_f */
    for (unsigned i = 0; i < 2u; ++i) {
        const double q1 = (i == 0u) ? h->plant.cfg.q0_rad[0] : (double)h->app.cfg.traj[0].q_f_rad;
        const double q2 = (i == 0u) ? h->plant.cfg.q0_rad[1] : (double)h->app.cfg.traj[1].q_f_rad;
        yl_norm[i] = G_M_S2 * hypot(cos(q1) + cos(q1 + q2), cos(q1 + q2)); /* a1 = a2 = 1 m */
    }
    assert_true(fabs((double)h->app.cfg.arm.a1_m - 1.0) <= 0.0 &&
                fabs((double)h->app.cfg.arm.a2_m - 1.0) <= 0.0);
    const double tau = k_pi * kd / (yl_norm[0] * yl_norm[0]);
    const double t0 = (double)h->app.cfg.traj[0].t0_s; /* the motion starts here */
    const double band0 = kd * lam * LSB_RAD / yl_norm[0];
    const double band_f = kd * lam * LSB_RAD / yl_norm[1];
    const double bound_t0 = m_true * exp(-t0 / tau) + band0;
    print_message("8.14: tau %.3f s, bound at t0 = %.2f s: %.3f kg; rest band at q_f %.3f kg\n",
                  tau, t0, bound_t0, band_f);

    const run_t r = run(h, t0, 2.2, csv);
    if (csv != NULL) {
        fclose(csv);
    }
    print_run("scenarios/p8_14.ini", &r);
    const double m_end = (double)h->app.cs.mb.m_load_hat_kg;
    print_message("8.14: |m^ - m_L| at t0 %.4f kg, max over the motion and after %.3f kg, "
                  "m^(%.1f s) = %.4f kg (true %.1f)\n",
                  r.dm_at_t_after, r.max_abs_dm_after, h->duration_s, m_end, m_true);
    print_message("measured: 8.14.tau_s = %.3g\nmeasured: 8.14.dm_t0_kg = %.2g\n"
                  "measured: 8.14.dm_max_kg = %.2g\nmeasured: 8.14.m_end_kg = %.4g\n"
                  "measured: 8.14.rms_e_j1_rad = %.2g\nmeasured: 8.14.rms_e_j2_rad = %.2g\n",
                  tau, r.dm_at_t_after, r.max_abs_dm_after, m_end, r.rms_e[0], r.rms_e[1]);
    /* converged before the motion starts: within e^(-t0/tau) of the initial error plus the
     * quantization band (bound ~0.52 kg, measured ~0.01 kg) */
    assert_true(t0 > 4.0 * tau);
    assert_true(r.dm_at_t_after < bound_t0);
    /* during the motion the quantized velocity (0.0153 rad/s x K_D = 153 N m of noise) and the
     * one-period hold perturb the estimate: within 1 kg (10 %) throughout (measured 0.74 kg) */
    assert_true(r.max_abs_dm_after < 1.0);
    /* at the end, at rest at q_f: within the quantization band (0.98 kg; measured 0.09 kg) */
    assert_true(fabs(m_end - m_true) < band_f);
    for (unsigned j = 0; j < 2u; ++j) {
        assert_true(r.rms_e[j] < 1e-3); /* satisfactory tracking, as compensated ID (~10 LSB) */
    }
    assert_int_equal(h->app.err.integ_hold, 0); /* the +/-1000 kg safety clamp never acted */
    free(h);
}

/* ------------------------------------------------------------------ configuration checks */
static void test_init_rejects(void **state)
{
    (void)state;
    app_config_t c;
    char err[512];
    assert_int_equal(ctl_scenario_load("scenarios/p8_13.ini", &c, err, sizeof err),
                     ctl_scenario_ok);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    assert_int_equal(app_init(a, &c), app_ok);
    assert_int_equal(a->cs.out_mode, (int)wire_mode_torque);
    app_config_t bad = c;
    bad.mb.eps = 0.0f; /* division by the boundary layer */
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c;
    bad.mb.kd[1] = 0.0f; /* Lyapunov solution needs K_D > 0 */
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c;
    bad.mb.kp[0] = NAN;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c;
    bad.ctl = app_ctl_adaptive;
    bad.mb.k_pi = 0.0f; /* 1/k_pi in the update */
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c;
    bad.arm.m_l1_kg = -1.0f;
    assert_int_equal(app_init(a, &bad), app_err_model);
    free(a);

    /* parser: an unknown [controller.model] key is one error line with file and line */
    const char *text = "[controller]\nkind = robust\n[controller.model]\nkp = 100\nrho = 70\n";
    assert_int_equal(ctl_scenario_load_string(text, "t.ini", &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_string_equal(err, "t.ini:5: [controller.model] rho: expected a model-based law key "
                             "(docs/scenario-format.md), got 'rho'");
    /* "kd" sets both joints, "kd2" one of them */
    text = "[controller.model]\nkd = 16\nkd2 = 20\n";
    (void)ctl_scenario_load_string(text, "t.ini", &c, err, sizeof err);
    assert_true(fabs(((double)c.mb.kd[0]) - (16.0)) <= 0.0);
    assert_true(fabs(((double)c.mb.kd[1]) - (20.0)) <= 0.0);
}

/* A non-finite velocity estimate must not poison the adaptive estimate: the law keeps m^ and
 * counts; its non-finite u is then zeroed, counted and latched by app_step (app.h). Exact checks:
 * nothing is computed on the kept value. */
static void test_adaptive_nonfinite(void **state)
{
    (void)state;
    app_config_t c;
    char err[512];
    assert_int_equal(ctl_scenario_load("scenarios/p8_14.ini", &c, err, sizeof err),
                     ctl_scenario_ok);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    assert_int_equal(app_init(a, &c), app_ok);
    a->cs.mb.m_load_hat_kg = 7.0f;
    a->mon.qd_rad_s[0] = NAN;
    float u[2] = {0.0f, 0.0f};
    app_ctl_adaptive_f32.step(a, u);
    assert_true(fabs((double)a->cs.mb.m_load_hat_kg - 7.0) <= 0.0);
    assert_int_equal(a->err.nonfinite, 1);
    assert_true(isfinite((double)u[0]) == 0);
    /* app_step on a sensor word that decodes fine: the output is finite torque in mode torque */
    wire_state_t in;
    wire_cmd_t out;
    memset(&in, 0, sizeof in);
    app_reset(a);
    app_step(a, &in, 0u, &out);
    assert_int_equal(out.mode[0], (int)wire_mode_torque);
    assert_true(isfinite((double)out.u[0]) && isfinite((double)out.u[1]));
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_rejects),  cmocka_unit_test(test_8_10_posture1),
        cmocka_unit_test(test_8_10_posture2), cmocka_unit_test(test_8_12_payload),
        cmocka_unit_test(test_8_13_robust),   cmocka_unit_test(test_8_14_adaptive),
        cmocka_unit_test(test_adaptive_nonfinite),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
