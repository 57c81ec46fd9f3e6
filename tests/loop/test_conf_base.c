/* Conformance of the differential-drive base regulators (firmware/app/ctl_base.c) in the
 * in-process harness on the base plant (host_sim/ddrive_plant.h): Problems 11.16, 11.17, 11.18.
 * Figures are the TRUE posture of the plant (not the controller's odometric estimate) unless a
 * test says otherwise. Run from the repository root. */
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

#define PI 3.14159265358979323846

typedef struct {
    scenario_t sc;
    app_config_t ac;
} cfg_pair_t;

static void load_cfg(const char *path, cfg_pair_t *c)
{
    conf_load_cfg(path, &c->sc, &c->ac);
}

static harness_t *init(const cfg_pair_t *c)
{
    return conf_init(&c->sc.plant, &c->ac);
}

typedef struct {
    double rho_end_m;      /* true |(x, y)| at the end */
    double th_end_rad;     /* true theta at the end */
    double odo_err_max_m;  /* max |odometric estimate - true position| over the run */
    double v_max_m_s;      /* largest / smallest commanded v at the T_s instants */
    double v_min_m_s;
} base_result_t;

static base_result_t run(harness_t *h, double duration_s)
{
    base_result_t r = {0.0, 0.0, 0.0, -1e9, 1e9};
    const long n = lround(duration_s / 1e-3);
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        /* after harness_step: truth sensed at the start of this period; at a T_s instant the
         * odometry was updated from the wheel counts of that same sample (in between it holds) */
        if (k % (long)h->app.cfg.base.ts_ticks != 0) {
            continue;
        }
        const odom_pose_f32_t *p = &h->app.cs.base.odom.pose;
        const double ex = (double)p->x_m - h->sens.truth.pose[0];
        const double ey = (double)p->y_m - h->sens.truth.pose[1];
        const double e = sqrt(ex * ex + ey * ey);
        if (e > r.odo_err_max_m) {
            r.odo_err_max_m = e;
        }
        const double v = (double)h->app.cs.base.v_m_s;
        r.v_max_m_s = fmax(r.v_max_m_s, v);
        r.v_min_m_s = fmin(r.v_min_m_s, v);
    }
    plant_sense(&h->plant, &h->sens);
    r.rho_end_m = hypot(h->sens.truth.pose[0], h->sens.truth.pose[1]);
    r.th_end_rad = h->sens.truth.pose[2];
    assert_int_equal(h->app.err.nonfinite, 0);
    assert_int_equal(h->app.fault_bits, 0);
    assert_int_equal(h->plant.err.bad_input_mode, 0); /* velocity mode reached the base */
    return r;
}

/* 11.18, T_s = 0.01 s: start 1.41 m away heading pi/2; the regulator is exponential in rho
 * (k1 = 1 1/s), so after 10 s rho ~ 1.41 e^-10 = 6e-5 m in theory; bounds 5 mm and 0.01 rad
 * leave room for the wheel lag and encoder quantization (1.5e-4 m per count) and fail if the
 * base stalls or circles. */
static void test_posture_ts10ms_converges(void **state)
{
    (void)state;
    cfg_pair_t c;
    load_cfg("scenarios/p11_18.ini", &c);
    assert_int_equal(c.ac.base.ts_ticks, 10u);
    harness_t *h = init(&c);
    const base_result_t r = run(h, 10.0);
    printf("11.18 T_s = 0.01 s: rho %.2e m, theta %.2e rad, odometry error max %.2e m\n",
           r.rho_end_m, r.th_end_rad, r.odo_err_max_m);
    printf("measured: 11.18.ts10.rho_m = %.2g\nmeasured: 11.18.ts10.theta_rad = %.2g\n"
           "measured: 11.18.ts10.odo_err_m = %.2g\n",
           r.rho_end_m, r.th_end_rad, r.odo_err_max_m);
    assert_true(r.rho_end_m < 5e-3);
    assert_true(fabs(r.th_end_rad) < 0.01);
    /* RK2 at 10 ms: local error ~ v T_s^3 w^2 / 24 per step, well below 1 mm in total */
    assert_true(r.odo_err_max_m < 1e-3);
    free(h);
}

/* 11.18, T_s = 0.1 s: the coarser odometry drifts (manual: "the low accuracy of the odometric
 * localization does not hinder the convergence"). Bound 2 cm / 0.02 rad: the drift measured is
 * ~7 mm; a non-converging run ends metres away. */
static void test_posture_ts100ms_converges(void **state)
{
    (void)state;
    cfg_pair_t c;
    load_cfg("scenarios/p11_18_ts100.ini", &c);
    assert_int_equal(c.ac.base.ts_ticks, 100u);
    harness_t *h = init(&c);
    const base_result_t r = run(h, 10.0);
    printf("11.18 T_s = 0.1 s: rho %.2e m, theta %.2e rad, odometry error max %.2e m\n",
           r.rho_end_m, r.th_end_rad, r.odo_err_max_m);
    printf("measured: 11.18.ts100.rho_m = %.2g\nmeasured: 11.18.ts100.theta_rad = %.2g\n"
           "measured: 11.18.ts100.odo_err_m = %.2g\n",
           r.rho_end_m, r.th_end_rad, r.odo_err_max_m);
    assert_true(r.rho_end_m < 0.02);
    assert_true(fabs(r.th_end_rad) < 0.02);
    /* and the error is the odometry's: larger than at 10 ms (> 1 mm) */
    assert_true(r.odo_err_max_m > 1e-3 && r.odo_err_max_m < 0.02);
    free(h);
}

/* Manual: "a further increase of T_s will ultimately destabilize the controlled unicycle".
 * T_s = 1 s (same gains): after 20 s the true base is still > 0.5 m from the origin. */
static void test_posture_ts1s_fails(void **state)
{
    (void)state;
    cfg_pair_t c;
    load_cfg("scenarios/p11_18_ts100.ini", &c);
    c.ac.base.ts_ticks = 1000u;
    harness_t *h = init(&c);
    const base_result_t r = run(h, 20.0);
    printf("11.18 T_s = 1 s: rho %.3f m after 20 s\n", r.rho_end_m);
    printf("measured: 11.18.ts1000.rho_m = %.2g\n", r.rho_end_m);
    assert_true(r.rho_end_m > 0.5);
    free(h);
}

/* 11.17: the exact odometry integrates arcs. With a fast wheel loop (tau = 0.1 ms, 100 RK4
 * substeps) the wheel speeds are piecewise constant over each T_s = 0.1 s, so the base moves on
 * arcs: exact odometry must follow the truth to encoder resolution, Euler and RK2 not. */
static double odo_error(odom_method_t m)
{
    cfg_pair_t c;
    load_cfg("scenarios/p11_18_ts100.ini", &c);
    c.sc.plant.base.tau_s = 1e-4;
    c.sc.plant.substeps = 100;
    c.ac.base.odom_method = (uint8_t)m;
    harness_t *h = init(&c);
    const base_result_t r = run(h, 6.0);
    free(h);
    return r.odo_err_max_m;
}

static void test_exact_odometry_reproduces_arcs(void **state)
{
    (void)state;
    const double e_euler = odo_error(odom_method_euler);
    const double e_rk2 = odo_error(odom_method_rk2);
    const double e_exact = odo_error(odom_method_exact);
    printf("11.17 closed loop, T_s = 0.1 s, arcs: max odometry error euler %.2e m, rk2 %.2e m, "
           "exact %.2e m\n",
           e_euler, e_rk2, e_exact);
    printf("measured: 11.17.euler_m = %.2g\nmeasured: 11.17.rk2_m = %.2g\n"
           "measured: 11.17.exact_m = %.2g\n",
           e_euler, e_rk2, e_exact);
    /* exact: only encoder quantization (1.5e-4 m per count, 3e-4 rad per count) and the
     * 0.5 ms wheel transients per period remain: 1 mm (measured 1.1e-4 m) */
    assert_true(e_exact < 1e-3);
    /* Euler (global O(T_s)) and RK2 (O(T_s^2)) are clearly worse on the same arcs (measured
     * 7.5e-2 and 2.1e-3 m) */
    assert_true(e_euler > 20.0 * e_exact);
    assert_true(e_rk2 > 5.0 * e_exact);
}

/* 11.16: the target is behind (pointing error 3pi/4): the modified Cartesian regulator reaches
 * the origin backing up (v < 0 throughout) and turns by less than pi/2 (the original law would
 * turn by 3pi/4 to face the origin). */
static void test_cartesian_backs_up(void **state)
{
    (void)state;
    cfg_pair_t c;
    load_cfg("scenarios/p11_16.ini", &c);
    harness_t *h = init(&c);
    const double th0 = c.sc.plant.pose0[2];
    const base_result_t r = run(h, 8.0);
    printf("11.16 behind: v in [%.3f, %.3g] m/s, rho %.2e m, heading change %.3f rad\n",
           r.v_min_m_s, r.v_max_m_s, r.rho_end_m, r.th_end_rad - th0);
    printf("measured: 11.16.behind.v_min_m_s = %.3g\nmeasured: 11.16.behind.rho_m = %.2g\n"
           "measured: 11.16.behind.dtheta_rad = %.3g\n",
           r.v_min_m_s, r.rho_end_m, r.th_end_rad - th0);
    assert_true(r.v_max_m_s <= 0.0);  /* never forward */
    assert_true(r.v_min_m_s < -0.5);  /* and really moving: k1 n^T e_p = -1 m/s at start */
    assert_true(r.rho_end_m < 5e-3);  /* exp(-t) convergence once aligned: 1.4 e^-8 ~ 5e-4 */
    assert_true(fabs(r.th_end_rad - th0) < PI / 2.0);
    free(h);
}

/* Same start position, heading -pi/2: the target is ahead (n^T e_p = 1 > 0): forward motion. */
static void test_cartesian_forward_when_ahead(void **state)
{
    (void)state;
    cfg_pair_t c;
    load_cfg("scenarios/p11_16.ini", &c);
    c.sc.plant.pose0[2] = -PI / 2.0;
    c.ac.base.pose0[2] = (float)(-PI / 2.0);
    harness_t *h = init(&c);
    const base_result_t r = run(h, 8.0);
    printf("11.16 ahead: v in [%.3g, %.3f] m/s, rho %.2e m\n", r.v_min_m_s, r.v_max_m_s,
           r.rho_end_m);
    printf("measured: 11.16.ahead.rho_m = %.2g\n", r.rho_end_m);
    assert_true(r.v_min_m_s >= 0.0);
    assert_true(r.v_max_m_s > 0.5);
    assert_true(r.rho_end_m < 5e-3);
    free(h);
}

/* ---- the base at its goal: each scenario run to 30 s, bounds after convergence.
 * A regulator to a point must hold the point: the laws steer on gamma, which has no meaning at
 * rho = 0, so ctl_base.c switches, inside a goal band (rho < rho_in = 10 counts of wheel
 * travel = 1.5 mm, left above 20 counts = 3.1 mm), to v = 0 and a heading-only regulator
 * (posture) or a stop (Cartesian). Without the band both 11.18 runs spun in place from ~10.2 s
 * on (|w| up to 9.4 rad/s, heading to +/-3.1 rad, rho < 5e-5 m). */
typedef struct {
    double rho_max_m;   /* true |(x, y)| */
    double th_max_rad;  /* |true theta| (posture goal heading 0) */
    double dth_max_rad; /* |true theta - its value at t_settle| (Cartesian: heading held) */
    double v_max_m_s;   /* |commanded v| */
    double w_max_rad_s; /* |commanded w| */
} settled_t;

static settled_t run_settled(harness_t *h, double t_settle_s, double t_end_s)
{
    settled_t r = {0.0, 0.0, 0.0, 0.0, 0.0};
    const long n = lround(t_end_s / 1e-3), n0 = lround(t_settle_s / 1e-3);
    double th0 = 0.0;
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        if (k < n0) {
            th0 = h->sens.truth.pose[2];
            continue;
        }
        const double *p = h->sens.truth.pose;
        r.rho_max_m = fmax(r.rho_max_m, hypot(p[0], p[1]));
        r.th_max_rad = fmax(r.th_max_rad, fabs(p[2]));
        r.dth_max_rad = fmax(r.dth_max_rad, fabs(p[2] - th0));
        r.v_max_m_s = fmax(r.v_max_m_s, fabs((double)h->app.cs.base.v_m_s));
        r.w_max_rad_s = fmax(r.w_max_rad_s, fabs((double)h->app.cs.base.w_rad_s));
    }
    assert_int_equal(h->app.err.nonfinite, 0);
    assert_int_equal(h->app.fault_bits, 0);
    return r;
}

static void print_settled(const char *what, const char *key, const settled_t *r)
{
    printf("measured: %s.settled.rho_m = %.3g\nmeasured: %s.settled.w_rad_s = %.2g\n", key,
           r->rho_max_m, key, r->w_max_rad_s);
    printf("%s, 10..30 s: rho <= %.2e m, |theta| <= %.2e rad, |theta - theta(10 s)| <= %.2e rad, "
           "|v| <= %.2e m/s, |w| <= %.2e rad/s\n",
           what, r->rho_max_m, r->th_max_rad, r->dth_max_rad, r->v_max_m_s, r->w_max_rad_s);
}

/* 11.18 at T_s = 0.01 and 0.1 s, 10..30 s. The base enters the band at ~7 s (rho ~ 1.41 e^(-t)
 * reaches 1.5 mm) and stays: rho <= rho_out (3.1 mm) plus the odometry's error (< 1 mm at
 * 10 ms; < 2 cm at 0.1 s, test_posture_ts100ms_converges): bounds 4 mm and 2 cm. Heading: the
 * heading-only regulator takes theta to 0 at rate k2 = 3 1/s; the odometric heading is off by
 * the odometry error over d (< 2e-3 rad at 10 ms, the drift of the 0.1 s run ~0.02 rad): bounds
 * 0.01 and 0.03 rad. Inside the band v is exactly 0; w = -k2 theta_hat: bound k2 times the
 * heading bound. The spinning base this prevents had |w| = 9.4 rad/s, |theta| = 3.1 rad. */
static void test_posture_holds_goal(void **state)
{
    (void)state;
    const char *const paths[2] = {"scenarios/p11_18.ini", "scenarios/p11_18_ts100.ini"};
    const double rho_b[2] = {4e-3, 0.02}, th_b[2] = {0.01, 0.03};
    for (unsigned i = 0; i < 2u; ++i) {
        cfg_pair_t c;
        load_cfg(paths[i], &c);
        harness_t *h = init(&c);
        const settled_t r = run_settled(h, 10.0, 30.0);
        print_settled(paths[i], i == 0u ? "11.18.ts10" : "11.18.ts100", &r);
        assert_true(r.rho_max_m < rho_b[i]);
        assert_true(r.th_max_rad < th_b[i]);
        assert_true(r.v_max_m_s <= 0.0);
        assert_true(r.w_max_rad_s < 3.0 * th_b[i]);
        assert_int_equal(h->app.cs.base.at_goal, 1u);
        free(h);
    }
}

/* 11.16, both starts (target behind: backs up; ahead: forward), 10..30 s. The Cartesian
 * regulator has no heading goal: in the band it stops, so rho stays below rho_out plus the
 * odometry error (bound 4 mm), v = w = 0 exactly, and the heading does not move
 * (|theta - theta(10 s)| < 1e-3 rad: only the wheel servos' settling after the stop). */
static void test_cartesian_holds_goal(void **state)
{
    (void)state;
    const double th0[2] = {0.0, -PI / 2.0};
    for (unsigned i = 0; i < 2u; ++i) {
        cfg_pair_t c;
        load_cfg("scenarios/p11_16.ini", &c);
        if (i == 1u) {
            c.sc.plant.pose0[2] = th0[i];
            c.ac.base.pose0[2] = (float)th0[i];
        }
        harness_t *h = init(&c);
        const settled_t r = run_settled(h, 10.0, 30.0);
        print_settled(i == 0u ? "p11_16 (behind)" : "p11_16 (ahead)",
                      i == 0u ? "11.16.behind" : "11.16.ahead", &r);
        assert_true(r.rho_max_m < 4e-3);
        assert_true(r.dth_max_rad < 1e-3);
        assert_true(r.v_max_m_s <= 0.0);
        assert_true(r.w_max_rad_s <= 0.0);
        assert_int_equal(h->app.cs.base.at_goal, 1u);
        free(h);
    }
}

static void test_config_rejected(void **state)
{
    (void)state;
    cfg_pair_t c;
    load_cfg("scenarios/p11_18.ini", &c);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    app_config_t bad = c.ac;
    bad.base.ts_ticks = 0u;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c.ac;
    bad.base.k1 = 0.0f;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c.ac;
    bad.base.odom_method = 7u;
    assert_int_equal(app_init(a, &bad), app_err_gain);
    bad = c.ac;
    bad.base.r_m = 0.0f;
    assert_int_equal(app_init(a, &bad), app_err_model);
    assert_int_equal(app_init(a, &c.ac), app_ok);
    assert_int_equal(a->cs.out_mode, wire_mode_velocity);
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_posture_ts10ms_converges),
        cmocka_unit_test(test_posture_ts100ms_converges),
        cmocka_unit_test(test_posture_ts1s_fails),
        cmocka_unit_test(test_exact_odometry_reproduces_arcs),
        cmocka_unit_test(test_cartesian_backs_up),
        cmocka_unit_test(test_cartesian_forward_when_ahead),
        cmocka_unit_test(test_posture_holds_goal),
        cmocka_unit_test(test_cartesian_holds_goal),
        cmocka_unit_test(test_config_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
