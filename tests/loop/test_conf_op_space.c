/* Conformance of the operational-space laws (manual Problems 8.15 and 8.16;
 * firmware/app/ctl_op_space.c) in the in-process closed loop (tools/harness/harness.h): the real
 * scenario files, the real plant (host_sim, RK4 at 0.1 ms, 16-bit Gray encoders on the joints,
 * 4096-count incremental encoders on the motors) and the real app, torque-controlled arm with the
 * 10 kg payload.
 *
 * The tip error is e = p_d - p with p_d the law's reference of the period and p the plant's true
 * tip at the instant the controller sensed (harness.h). Resolution that limits every "near zero"
 * bound: one absolute-encoder LSB, 2 pi / 2^16 = 9.59e-5 rad, moves the tip by at most
 * ||J|| LSB <= (a1 + a2) LSB = 1.92e-4 m (TIP_LSB_M below).
 * The references (inertia, Jacobian, inverse kinematics) are tests/common/arm_book.h, the book's
 * formulas in double, not the firmware's arm2.c.
 *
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

#include "firmware/app/app.h"
#include "tests/common/arm_book.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define LSB_RAD (6.283185307179586 / 65536.0)
#define G_M_S2 9.81

static double tip_lsb_m(const harness_t *h)
{
    return ((double)h->app.cfg.arm.a1_m + (double)h->app.cfg.arm.a2_m) * LSB_RAD;
}

/* ------------------------------------------------------------------ one run */
typedef struct {
    double t_enter;        /* first t with ||e|| < e_lin */
    double t_settle;       /* first t after which ||e|| < bound for the rest of the run */
    double rms_e[2];       /* whole run, per axis */
    double mean_e_ss[2];   /* mean over t >= t_ss */
    double max_e_ss;       /* max ||e|| over t >= t_ss */
    double max_abs_u[2];
    unsigned long n_clamped; /* joint-periods with |u_j| at the clamp */
    double p_d_end[2];     /* the reference at the last period */
    double max_sd;         /* largest |p_d(k+1) - p_d(k)| / T_s, m/s */
} op_run_t;

static op_run_t run_op(harness_t *h, double e_lin, double bound, double t_ss)
{
    op_run_t r;
    memset(&r, 0, sizeof r);
    r.t_enter = -1.0;
    const long n = lround(h->duration_s / (double)APP_TS_S);
    long n_ss = 0;
    double prev[2] = {NAN, NAN};
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        const double t = (double)h->app.mon.t_s;
        const float *pd = h->app.cs.op.p_d_m;
        const double e[2] = {(double)pd[0] - h->sens.truth.tip_m[0],
                             (double)pd[1] - h->sens.truth.tip_m[1]};
        const double en = hypot(e[0], e[1]);
        if (r.t_enter < 0.0 && en < e_lin) {
            r.t_enter = t;
        }
        if (en >= bound) {
            r.t_settle = t + (double)APP_TS_S;
        }
        if (k > 0) {
            r.max_sd = fmax(r.max_sd, hypot((double)pd[0] - prev[0], (double)pd[1] - prev[1]) /
                                          (double)APP_TS_S);
        }
        prev[0] = (double)pd[0];
        prev[1] = (double)pd[1];
        for (unsigned j = 0; j < 2u; ++j) {
            r.rms_e[j] += e[j] * e[j];
            const double u = fabs((double)h->cmd.u[j]);
            r.max_abs_u[j] = fmax(r.max_abs_u[j], u);
            if (u >= (double)h->app.cfg.servo[j].u_max) {
                r.n_clamped++;
            }
            /* every command of these laws is a finite joint torque */
            assert_int_equal(h->cmd.mode[j], (int)wire_mode_torque);
            assert_true(isfinite((double)h->cmd.u[j]));
        }
        if (t >= t_ss) {
            n_ss++;
            r.mean_e_ss[0] += e[0];
            r.mean_e_ss[1] += e[1];
            r.max_e_ss = fmax(r.max_e_ss, en);
        }
    }
    for (unsigned j = 0; j < 2u; ++j) {
        r.rms_e[j] = sqrt(r.rms_e[j] / (double)n);
        r.mean_e_ss[j] /= (double)(n_ss > 0 ? n_ss : 1);
        r.p_d_end[j] = prev[j];
    }
    assert_int_equal(h->app.fault_bits, 0);
    return r;
}

/* ------------------------------------------------------------------ linearized loop (8.15) */
/* Roots of s^4 + c[0] s^3 + c[1] s^2 + c[2] s + c[3] (Durand-Kerner, 200 sweeps: converged far
 * below the 1e-9 the slowest mode needs for these well-separated roots). */
static void quartic_roots(const double c[4], double complex z[4])
{
    for (unsigned i = 0; i < 4u; ++i) {
        z[i] = cpow(0.4 + 0.9 * (double complex)I, (double)i);
    }
    for (unsigned it = 0; it < 200u; ++it) {
        for (unsigned i = 0; i < 4u; ++i) {
            double complex num = z[i] * z[i] * z[i] * z[i] + c[0] * z[i] * z[i] * z[i] +
                                 c[1] * z[i] * z[i] + c[2] * z[i] + c[3];
            double complex den = 1.0;
            for (unsigned j = 0; j < 4u; ++j) {
                if (j != i) {
                    den *= z[i] - z[j];
                }
            }
            z[i] -= num / den;
        }
    }
}

/* Slowest decay rate of PD + exact gravity compensation linearized at the target posture q:
 * B(q) dq'' + (J^T K_D J + F_v) dq' + J^T K_P J dq = 0 (book Sect. 8.6.1 with g^ = g), i.e.
 * det(s^2 I + s N + M) = 0, N = B^-1 (k_d J^T J + F_v), M = B^-1 k_p J^T J: the quartic
 * s^4 + (n11 + n22) s^3 + (m11 + m22 + n11 n22 - n12 n21) s^2
 *     + (n11 m22 + n22 m11 - n12 m21 - n21 m12) s + (m11 m22 - m12 m21). */
static double pd_slowest_rate(const harness_t *h, const double q[2])
{
    const app_op_cfg_t *c = &h->app.cfg.op;
    assert_true(fabs((double)c->kp[0] - (double)c->kp[1]) <= 0.0); /* scalar gains */
    assert_true(fabs((double)c->kd[0] - (double)c->kd[1]) <= 0.0);
    double b[2][2], j[2][2], jtj[2][2], k[2][2], d[2][2], m[2][2], nn[2][2];
    book_inertia(&h->app.cfg.arm, q[1], b); /* = the plant's arm (the scenario) */
    book_jacobian(&h->app.cfg.arm, q, j);
    for (unsigned r = 0; r < 2u; ++r) {
        for (unsigned s = 0; s < 2u; ++s) {
            jtj[r][s] = j[0][r] * j[0][s] + j[1][r] * j[1][s];
            k[r][s] = (double)c->kp[0] * jtj[r][s];
            d[r][s] = (double)c->kd[0] * jtj[r][s] +
                      (r == s ? h->plant.cfg.arm.f_v_nm_s_rad[r] : 0.0);
        }
    }
    const double det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    const double bi[2][2] = {{b[1][1] / det, -b[0][1] / det}, {-b[1][0] / det, b[0][0] / det}};
    for (unsigned r = 0; r < 2u; ++r) {
        for (unsigned s = 0; s < 2u; ++s) {
            m[r][s] = bi[r][0] * k[0][s] + bi[r][1] * k[1][s];
            nn[r][s] = bi[r][0] * d[0][s] + bi[r][1] * d[1][s];
        }
    }
    const double coef[4] = {
        nn[0][0] + nn[1][1], m[0][0] + m[1][1] + nn[0][0] * nn[1][1] - nn[0][1] * nn[1][0],
        nn[0][0] * m[1][1] + nn[1][1] * m[0][0] - nn[0][1] * m[1][0] - nn[1][0] * m[0][1],
        m[0][0] * m[1][1] - m[0][1] * m[1][0]};
    double complex z[4];
    quartic_roots(coef, z);
    double sigma = 1e30;
    for (unsigned i = 0; i < 4u; ++i) {
        assert_true(creal(z[i]) < 0.0); /* the linearized loop is stable */
        sigma = fmin(sigma, -creal(z[i]));
    }
    print_message("8.15: roots %.3f%+.3fi %.3f%+.3fi %.3f%+.3fi %.3f%+.3fi, slowest rate %.3f 1/s\n",
                  creal(z[0]), cimag(z[0]), creal(z[1]), cimag(z[1]), creal(z[2]), cimag(z[2]),
                  creal(z[3]), cimag(z[3]), sigma);
    return sigma;
}

/* ------------------------------------------------------------------ Problem 8.15 */
static void check_8_15(const char *path, const char *tag, int clamp_binds)
{
    harness_t *h = conf_load(path);
    assert_int_equal(h->app.cfg.ctl, app_ctl_op_pd_gravity);
    const app_op_cfg_t *c = &h->app.cfg.op;
    /* the manual's gains, and the start chosen in the scenario (8.10's q = [0.1 0.1]) */
    assert_true(fabs((double)c->kp[0] - 16250.0) <= 0.0 && fabs((double)c->kd[0] - 3250.0) <= 0.0);
    assert_true(fabs(h->plant.cfg.q0_rad[0] - 0.1) <= 1e-12);
    assert_true(fabs(h->plant.cfg.q0_rad[1] - 0.1) <= 1e-12);
    const double p_d[2] = {(double)c->p0_m[0], (double)c->p0_m[1]};
    double q_d[2] = {0.0, 0.0};
    /* the posture the arm settles in: the elbow sign of the start (the PD never crosses the
     * stretched-arm singularity q2 = 0 from q2 = 0.1 with these gains) */
    assert_int_equal(book_ik(&h->app.cfg.arm, p_d, 1.0, q_d), 0);

    /* Does the 8000 N m clamp bind? J(q0)^T K_P e(0) with e(0) = p_d - k(q0) (book). */
    const double q0[2] = {h->plant.cfg.q0_rad[0], h->plant.cfg.q0_rad[1]};
    const double a1 = (double)h->app.cfg.arm.a1_m, a2 = (double)h->app.cfg.arm.a2_m;
    const double p0[2] = {a1 * cos(q0[0]) + a2 * cos(q0[0] + q0[1]),
                          a1 * sin(q0[0]) + a2 * sin(q0[0] + q0[1])};
    double j0[2][2];
    book_jacobian(&h->app.cfg.arm, q0, j0);
    const double f0[2] = {(double)c->kp[0] * (p_d[0] - p0[0]), (double)c->kp[1] * (p_d[1] - p0[1])};
    const double tau0[2] = {j0[0][0] * f0[0] + j0[1][0] * f0[1], j0[0][1] * f0[0] + j0[1][1] * f0[1]};
    const double lim = (double)h->app.cfg.servo[0].u_max;
    const int binds = fabs(tau0[0]) > lim || fabs(tau0[1]) > lim;
    print_message("8.15 %s: J^T K_P e(0) = [%.0f %.0f] N m against the %.0f N m clamp\n", tag,
                  tau0[0], tau0[1], lim);
    assert_int_equal(binds, clamp_binds); /* the scenario's comment says which */

    /* Settling: once the tip is within e_lin = 0.1 m of p_d the loop is near its linearization
     * at q_d (B, J change by < 10 % over the 0.1 rad that 0.1 m of tip error is, at these
     * postures), whose slowest mode decays as e^(-sigma t). The error then falls below bound
     * within ln(2 e_lin / bound) / sigma (factor 2: margin for the non-normal modes and the
     * remaining nonlinearity). bound = 2e-3 m (~10 tip LSB): "reached". Before that point the
     * motion is the nonlinear (posture 1: from the nearly stretched start, where J^T is small;
     * posture 2: clamped) transient that no linear bound covers; its length is printed. */
    const double e_lin = 0.1, bound = 2e-3;
    const double sigma = pd_slowest_rate(h, q_d);
    const double t_lin = log(2.0 * e_lin / bound) / sigma;
    const op_run_t r = run_op(h, e_lin, bound, h->duration_s - 0.5);
    print_message("8.15 %s: within %.2f m at %.3f s, within %.0e m from %.3f s (bound %.3f s after "
                  "entry), steady max |e| %.3g m, max |u| [%.0f %.0f] N m, clamped %lu\n",
                  tag, e_lin, r.t_enter, bound, r.t_settle, t_lin, r.max_e_ss, r.max_abs_u[0],
                  r.max_abs_u[1], r.n_clamped);
    print_message("measured: 8.15.%s.sigma_1_s = %.3g\nmeasured: 8.15.%s.t_enter_s = %.3g\n"
                  "measured: 8.15.%s.t_settle_s = %.3g\nmeasured: 8.15.%s.t_lin_s = %.3g\n"
                  "measured: 8.15.%s.ss_e_mm = %.2g\nmeasured: 8.15.%s.clamped = %lu\n"
                  "measured: 8.15.%s.tau0_max_nm = %.2g\n",
                  tag, sigma, tag, r.t_enter, tag, r.t_settle, tag, t_lin, tag, 1e3 * r.max_e_ss,
                  tag, r.n_clamped, tag, fmax(fabs(tau0[0]), fabs(tau0[1])));
    assert_true(r.t_enter >= 0.0);
    assert_true(r.t_settle - r.t_enter <= t_lin);
    assert_true(r.t_settle < h->duration_s - 0.5); /* the run is long enough to see it */
    /* Steady state (last 0.5 s): PD with exact gravity compensation has no steady-state error;
     * what is left is the encoder quantization, 1 LSB of measurement plus the dead band that
     * K_P x 1 tip LSB = 3 N cannot overcome: within 3 tip LSB. */
    assert_true(r.max_e_ss < 3.0 * tip_lsb_m(h));
    if (clamp_binds) {
        assert_true(r.n_clamped > 0u); /* it binds, and the run still settles (above) */
    } else {
        assert_int_equal(r.n_clamped, 0);
    }
    free(h);
}

static void test_8_15_posture1(void **state)
{
    (void)state;
    check_8_15("scenarios/p8_15_posture1.ini", "posture1", 0);
}

static void test_8_15_posture2(void **state)
{
    (void)state;
    check_8_15("scenarios/p8_15_posture2.ini", "posture2", 1);
}

/* ------------------------------------------------------------------ Problem 8.16 */
static void test_8_16_payload(void **state)
{
    (void)state;
    const double t_ss = 2.0; /* the path ends at 1 s; e^(-8 t) of the error dynamics: 3e-4 */
    harness_t *hn = conf_load("scenarios/p8_16_nocomp.ini");
    harness_t *hc = conf_load("scenarios/p8_16.ini");
    assert_int_equal(hn->app.cfg.ctl, app_ctl_op_inverse_dynamics);
    assert_int_equal(hc->app.cfg.ctl, app_ctl_op_inverse_dynamics);
    const app_op_cfg_t *c = &hc->app.cfg.op;
    /* the manual's gains and cruise speed */
    assert_true(fabs((double)c->kp[0] - 100.0) <= 0.0 && fabs((double)c->kd[0] - 16.0) <= 0.0);
    assert_true(fabs((double)c->sd_c_m_s - 1.5) <= 0.0);
    const op_run_t nc = run_op(hn, 1.0, 1.0, t_ss);
    const op_run_t co = run_op(hc, 1.0, 1.0, t_ss);

    /* The path: p_d ends at p1, and its speed peaks at the trapezoid's sdot_c = 1.5 m/s (the
     * first difference of the logged p_d; within 1e-3 m/s: float rounding of p_d). */
    for (unsigned i = 0; i < 2u; ++i) {
        assert_true(fabs(co.p_d_end[i] - (double)c->p1_m[i]) < 1e-6);
    }
    assert_true(fabs(co.max_sd - 1.5) < 1e-3);

    /* Non-compensated: the steady-state error the law predicts. At rest (qd = 0, pdd_d = 0) the
     * law gives u = B^ J^-1 K_P e + g^ and the plant needs u = g, so
     * e_ss = K_P^-1 J B^^-1 (g - g^) with g - g^ = J^T [0, m_L g0] (the payload's weight at the
     * tip, book data) and B^ the inertia without payload, at the final posture (inverse
     * kinematics of p1, the start's elbow sign). Bound: 10 % of |e_ss| (B and J move by < 1 % over
     * the ~10 mm of error) plus 2 tip LSB of quantization. */
    const arm2_params_t *pn = &hn->app.cfg.arm;
    assert_true(fabs((double)pn->m_load_kg) <= 0.0);
    const double p1[2] = {(double)c->p1_m[0], (double)c->p1_m[1]};
    double q[2] = {0.0, 0.0}, j[2][2], b[2][2];
    assert_int_equal(book_ik(pn, p1, 1.0, q), 0);
    book_jacobian(pn, q, j);
    book_inertia(pn, q[1], b);
    const double w = hn->plant.cfg.arm.m_load_kg * G_M_S2;
    const double dg[2] = {j[1][0] * w, j[1][1] * w}; /* J^T [0, m_L g0] */
    const double det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    const double y[2] = {(b[1][1] * dg[0] - b[0][1] * dg[1]) / det,
                         (-b[1][0] * dg[0] + b[0][0] * dg[1]) / det};
    const double e_ss[2] = {(j[0][0] * y[0] + j[0][1] * y[1]) / (double)c->kp[0],
                            (j[1][0] * y[0] + j[1][1] * y[1]) / (double)c->kp[1]};
    const double lsb = tip_lsb_m(hc);
    print_message("8.16: predicted e_ss [%.4g %.4g] m, measured [%.4g %.4g]\n", e_ss[0], e_ss[1],
                  nc.mean_e_ss[0], nc.mean_e_ss[1]);
    for (unsigned i = 0; i < 2u; ++i) {
        assert_true(fabs(e_ss[i]) > 10.0 * lsb); /* the prediction is clearly non-zero */
        assert_true(fabs(nc.mean_e_ss[i] - e_ss[i]) < 0.1 * fabs(e_ss[i]) + 2.0 * lsb);
    }
    /* Compensated: "excellent". With the exact model the error is driven only by quantization
     * and the one-period hold: RMS within 1e-3 m per axis (~5 tip LSB) and a steady state within
     * 3 tip LSB. */
    for (unsigned i = 0; i < 2u; ++i) {
        assert_true(co.rms_e[i] < 1e-3);
    }
    assert_true(co.max_e_ss < 3.0 * lsb);
    /* "Degraded both during transient and at steady state": the non-compensated RMS over the
     * run is at least its steady-state part, sqrt((T - t_ss) / T) 0.9 |e_ss| (0.9: the bound
     * above); and it is at least 5 times the compensated RMS on each axis (the ratio of that
     * lower bound to the compensated bound 1e-3 m is >= 0.9 sqrt(0.2) 2.3 mm / 1 mm = 0.9 only, so
     * the factor 5 is the manual's "degraded" made a number, measured ~35: printed). */
    const double tt = hc->duration_s;
    for (unsigned i = 0; i < 2u; ++i) {
        const double lower = 0.9 * sqrt((tt - t_ss) / tt) * fabs(e_ss[i]);
        assert_true(nc.rms_e[i] >= lower);
        print_message("measured: 8.16.nocomp.rms_e_%c_mm = %.3g\nmeasured: 8.16.comp.rms_e_%c_mm = "
                      "%.2g\nmeasured: 8.16.nocomp.ss_e_%c_mm = %.3g\n"
                      "measured: 8.16.nocomp.ss_e_pred_%c_mm = %.3g\nmeasured: 8.16.ratio_%c = %.3g\n",
                      "xy"[i], 1e3 * nc.rms_e[i], "xy"[i], 1e3 * co.rms_e[i], "xy"[i],
                      1e3 * nc.mean_e_ss[i], "xy"[i], 1e3 * e_ss[i], "xy"[i],
                      nc.rms_e[i] / co.rms_e[i]);
        assert_true(nc.rms_e[i] > 5.0 * co.rms_e[i]);
    }
    free(hn);
    free(hc);
}

/* ------------------------------------------------------------------ refusals */
static void test_init_rejects(void **state)
{
    (void)state;
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg("scenarios/p8_16.ini", &sc, &ac);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    app_config_t bad = ac;
    bad.op.sd_c_m_s = 1.1f; /* L / t_f = 1.2 m/s: the trapezoid cannot cover the segment */
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.op.sd_c_m_s = 2.5f; /* > 2 L / t_f = 2.4: infeasible too (book eq. 4.7) */
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.op.kp[1] = -1.0f;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = ac;
    bad.op.p1_m[0] = NAN;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = ac;
    bad.op.path = (app_tip_path_t)3;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = ac;
    bad.op.path = app_tip_arc;
    bad.op.c_m[0] = bad.op.p0_m[0]; /* radius 0 */
    bad.op.c_m[1] = bad.op.p0_m[1];
    bad.op.span_rad = 1.0f;
    assert_int_not_equal(app_init(a, &bad), app_ok);
    assert_int_equal(app_init(a, &ac), app_ok);
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_8_15_posture1),
        cmocka_unit_test(test_8_15_posture2),
        cmocka_unit_test(test_8_16_payload),
        cmocka_unit_test(test_init_rejects),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
