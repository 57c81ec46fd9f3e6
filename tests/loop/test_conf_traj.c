/* Conformance of the joint reference generators on the bench (manual Problems 4.1, 4.2, 4.3,
 * 4.5, 4.6; firmware/core/traj.h selected by the scenario's [trajectory] kind, app.c): the real
 * scenario files scenarios/p4_*.ini, in which joint 1 of the torque-controlled two-link arm
 * follows the manual's trajectory under joint-space inverse dynamics (the p8_12.ini arm and law).
 *
 * Every period the controller's reference of joint 1 (app_t.mon.q_d, qd_d, qdd_d) is compared with
 * the manual's closed form, written here in double from the printed coefficients or the manual's
 * rule (not from traj.c):
 *   4.1 q = 1 + 15/4 t^3 - 45/16 t^4 + 9/16 t^5 on [0, 2] (Solution 4.1);
 *   4.2 q = 1.5 (t - sin(pi t) / pi) on [0, 2] (Solution 4.2: k = 1.5, k1 = 0, t_f = 2);
 *   4.3 two quintics through q = 0, 2, 3 at t = 0, 2, 4 with qd = 0.75, qdd = 0 at the via point
 *       (the manual's mean rule), each the Hermite quintic of its end conditions;
 *   4.5 the spline at its knots: q, qd, qdd at t = 1, 2, 3 from the printed A x = b (x = [2.25
 *       -1.5 -0.75]: accelerations; velocities 1.125, 1.5, 0.375; virtual positions 0.375, 2.875);
 *   4.6 the printed blends and segments (a10 = 0, a11 = 1, a20 = 2, a21 = 0.5, b10 = 0.025,
 *       b11 = 0.5, b12 = 2.5, b20 = 1.9875, b21 = 0.75, b22 = -1.25, b30 = 2.9875, b31 = 0.25,
 *       b32 = -1.25), t0_s = 0.1 so that the first blend starts at t = 0.
 * Bounds: q within 1e-5 rad (float generator: q <= 4 rad has an ulp of 4.8e-7, and the float time
 * t = k 1e-3 is off by < 3e-7 s, i.e. < 1e-6 rad at <= 3 rad/s; x10 margin), qd within 1e-4 rad/s,
 * qdd within 1e-3 rad/s^2 (the same rounding through one and two derivatives of coefficients
 * up to 15/4 t^3). And the arm follows: joint 1's RMS error within 1e-3 rad (~10 LSB, the 8.12
 * bound of the same law and arm), max within 1e-2 rad.
 * Run from the repository root (tools/run_tests.sh does): scenario paths are relative to it. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define PI 3.14159265358979323846

typedef struct {
    double q, qd, qdd;
} ref_t;

/* Hermite quintic on [0, T] with position, velocity, acceleration (q0, v0, a0) and (q1, v1, a1). */
static ref_t quintic(double t, double tt, const double s[3], const double e[3])
{
    const double d = e[0] - s[0];
    const double c[6] = {s[0], s[1], s[2] / 2.0,
                         (20.0 * d - (8.0 * e[1] + 12.0 * s[1]) * tt - (3.0 * s[2] - e[2]) * tt * tt) /
                             (2.0 * pow(tt, 3)),
                         (-30.0 * d + (14.0 * e[1] + 16.0 * s[1]) * tt +
                          (3.0 * s[2] - 2.0 * e[2]) * tt * tt) /
                             (2.0 * pow(tt, 4)),
                         (12.0 * d - 6.0 * (e[1] + s[1]) * tt - (s[2] - e[2]) * tt * tt) /
                             (2.0 * pow(tt, 5))};
    ref_t r = {0.0, 0.0, 0.0};
    for (int k = 5; k >= 0; --k) {
        r.q = r.q * t + c[k];
        if (k >= 1) {
            r.qd = r.qd * t + (double)k * c[k];
        }
        if (k >= 2) {
            r.qdd = r.qdd * t + (double)(k * (k - 1)) * c[k];
        }
    }
    return r;
}

static ref_t ref_4_1(double t)
{
    t = fmin(fmax(t, 0.0), 2.0);
    const ref_t r = {1.0 + 3.75 * pow(t, 3) - 45.0 / 16.0 * pow(t, 4) + 9.0 / 16.0 * pow(t, 5),
                     11.25 * t * t - 11.25 * pow(t, 3) + 45.0 / 16.0 * pow(t, 4),
                     22.5 * t - 33.75 * t * t + 11.25 * pow(t, 3)};
    return r;
}

static ref_t ref_4_2(double t)
{
    if (t >= 2.0) {
        const ref_t end = {3.0, 0.0, 0.0};
        return end;
    }
    t = fmax(t, 0.0);
    const ref_t r = {1.5 * (t - sin(PI * t) / PI), 1.5 * (1.0 - cos(PI * t)), 1.5 * PI * sin(PI * t)};
    return r;
}

static ref_t ref_4_3(double t)
{
    const double p0[3] = {0.0, 0.0, 0.0}, pm[3] = {2.0, 0.75, 0.0}, p1[3] = {3.0, 0.0, 0.0};
    t = fmin(fmax(t, 0.0), 4.0);
    return t <= 2.0 ? quintic(t, 2.0, p0, pm) : quintic(t - 2.0, 2.0, pm, p1);
}

/* Solution 4.6's printed pieces, t from the first point; blends of 0.2 s around t = 0, 2, 4. */
static ref_t ref_4_6(double t)
{
    ref_t r = {0.0, 0.0, 0.0};
    if (t < -0.1) {
        return r;
    }
    if (t > 4.1) {
        r.q = 3.0;
        return r;
    }
    static const double tk[3] = {0.0, 2.0, 4.0};
    static const double b[3][3] = {{0.025, 0.5, 2.5}, {1.9875, 0.75, -1.25}, {2.9875, 0.25, -1.25}};
    static const double a[2][2] = {{0.0, 1.0}, {2.0, 0.5}};
    for (unsigned k = 0; k < 3u; ++k) {
        if (fabs(t - tk[k]) <= 0.1) {
            const double u = t - tk[k];
            r.q = b[k][0] + b[k][1] * u + b[k][2] * u * u;
            r.qd = b[k][1] + 2.0 * b[k][2] * u;
            r.qdd = 2.0 * b[k][2];
            return r;
        }
    }
    const unsigned k = t < 2.0 ? 0u : 1u;
    r.q = a[k][0] + a[k][1] * (t - tk[k]);
    r.qd = a[k][1];
    return r;
}

typedef ref_t (*ref_fn)(double t);

/* Runs scenario path; checks joint 1's reference against ref (time from t0) every period, or, with
 * ref NULL, only the 4.5 knots; and the tracking. Returns the largest deviations. */
static void run_traj(const char *path, ref_fn ref, const char *tag)
{
    harness_t *h = conf_load(path);
    const double t0 = (double)h->app.cfg.traj[0].t0_s;
    const long n = lround(h->duration_s / (double)APP_TS_S);
    double dq = 0.0, dqd = 0.0, dqdd = 0.0, sum_e2 = 0.0, max_e = 0.0;
    /* 4.5: knots at t = 1, 2, 3 (the virtual points at 1 and 3): q, qd, qdd from A x = b */
    static const double knot_t[3] = {1.0, 2.0, 3.0};
    static const ref_t knot[3] = {{0.375, 1.125, 2.25}, {2.0, 1.5, -1.5}, {2.875, 0.375, -0.75}};
    unsigned knots_seen = 0u;
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        const app_monitor_t *m = &h->app.mon;
        const double t = (double)m->t_s - t0;
        ref_t r;
        int have = 0;
        if (ref != NULL) {
            r = ref(t);
            have = 1;
        } else {
            for (unsigned i = 0; i < 3u; ++i) {
                if (k == lround((knot_t[i] + t0) / (double)APP_TS_S)) {
                    r = knot[i];
                    have = 1;
                    knots_seen++;
                }
            }
        }
        if (have) {
            dq = fmax(dq, fabs((double)m->q_d_rad[0] - r.q));
            dqd = fmax(dqd, fabs((double)m->qd_d_rad_s[0] - r.qd));
            /* the blends' acceleration steps at their edges: compare away from them (1.5 ms) */
            const int edge = ref == ref_4_6 && (fabs(fabs(t) - 0.1) < 1.5e-3 ||
                                                fabs(fabs(t - 2.0) - 0.1) < 1.5e-3 ||
                                                fabs(fabs(t - 4.0) - 0.1) < 1.5e-3);
            if (!edge) {
                dqdd = fmax(dqdd, fabs((double)m->qdd_d_rad_s2[0] - r.qdd));
            }
        }
        const double e = (double)m->q_d_rad[0] - h->sens.truth.q_rad[0];
        sum_e2 += e * e;
        max_e = fmax(max_e, fabs(e));
    }
    const double rms = sqrt(sum_e2 / (double)n);
    print_message("%s: max |dq| %.2g rad, |dqd| %.2g rad/s, |dqdd| %.2g rad/s^2; tracking rms %.2g, "
                  "max %.2g rad\n",
                  tag, dq, dqd, dqdd, rms, max_e);
    print_message("measured: %s.ref_dev_rad = %.2g\nmeasured: %s.rms_e_rad = %.2g\n", tag, dq, tag,
                  rms);
    if (ref == NULL) {
        assert_int_equal(knots_seen, 3);
    }
    assert_true(dq < 1e-5);
    assert_true(dqd < 1e-4);
    assert_true(dqdd < 1e-3);
    assert_true(rms < 1e-3);
    assert_true(max_e < 1e-2);
    assert_int_equal(h->app.fault_bits, 0);
    free(h);
}

static void test_4_1_quintic(void **state)
{
    (void)state;
    run_traj("scenarios/p4_1.ini", ref_4_1, "4.1");
}

static void test_4_2_cosine(void **state)
{
    (void)state;
    run_traj("scenarios/p4_2.ini", ref_4_2, "4.2");
}

static void test_4_3_via(void **state)
{
    (void)state;
    run_traj("scenarios/p4_3.ini", ref_4_3, "4.3");
}

static void test_4_5_spline(void **state)
{
    (void)state;
    run_traj("scenarios/p4_5.ini", NULL, "4.5");
}

static void test_4_6_lspb(void **state)
{
    (void)state;
    run_traj("scenarios/p4_6.ini", ref_4_6, "4.6");
}

/* The scenario reader and app_init refuse what the fixed storage cannot hold or the methods
 * cannot do, each with its status (the one line is the reader's, tests/py and test_ctl_scenario). */
static void test_refusals(void **state)
{
    (void)state;
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg("scenarios/p4_3.ini", &sc, &ac);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    app_config_t bad = ac;
    bad.traj[0].n_pts = APP_TRAJ_MAX_POINTS + 1u; /* beyond the stated maximum */
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.traj[0].n_pts = 1u;
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.traj[0].t_pts_s[2] = bad.traj[0].t_pts_s[1]; /* times not increasing */
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.traj[0].q_pts_rad[0] = 0.5f; /* the first point is not the start q_i */
    assert_int_equal(app_init(a, &bad), app_err_traj);
    bad = ac;
    bad.traj[0].kind = app_traj_lspb;
    bad.traj[0].blend_s = 3.0f; /* blends of 3 s overlap on 2 s intervals */
    assert_int_not_equal(app_init(a, &bad), app_ok);
    assert_int_equal(app_init(a, &ac), app_ok);
    char err[512];
    app_config_t c2;
    assert_int_equal(ctl_scenario_load_string("[controller]\nkind = pd_gravity\n[trajectory]\n"
                                              "kind = via\npoints = 9\n",
                                              "nine", &c2, err, sizeof err),
                     ctl_scenario_err_syntax);
    print_message("9 points: %s\n", err);
    assert_non_null(strstr(err, "points"));
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_4_1_quintic), cmocka_unit_test(test_4_2_cosine),
        cmocka_unit_test(test_4_3_via),     cmocka_unit_test(test_4_5_spline),
        cmocka_unit_test(test_4_6_lspb),    cmocka_unit_test(test_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
