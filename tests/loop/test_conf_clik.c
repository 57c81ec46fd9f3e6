/* Conformance of closed-loop inverse kinematics as the controller's reference generator (manual
 * Problems 3.21 and 3.22; firmware/app/ctl_clik.c over firmware/core/clik.h) in the in-process
 * closed loop (tools/harness/harness.h): the real scenario files, the real kinematic plants
 * (host_sim planar3_kin, scara_kin: q' = u integrated exactly in double, 16-bit encoders) and the
 * real app at 1 kHz.
 *
 * References, independent of the firmware: the desired task x_d(t) is the manual's (its end
 * points, t_f = 2 s, the harmonic timing law x_d = x0 + (1 - cos(pi t / t_f)) / 2 (x1 - x0)),
 * evaluated here in double; the true task is the plant's truth (host_sim's direct kinematics in
 * double of the true joints: tip x, y, p_z, phi); the true distance from the obstacle is the
 * plant's clearance (the three links as segments, radius 0, minus R: Solution 3.9's w). The error
 * is e = x_d(t_k) - x_true(t_k) at the instant the controller sensed.
 *
 * The bound that "tends to zero" is measured against (END_BOUND), derived from the float
 * arithmetic of the controller, since with the motion over (t > 2 s) the error recursion
 * e_(k+1) = (1 - K dt) e_k (K dt = 0.5 for K = 500, 0.1 for the SCARA's phi, K = 100) decays by
 * 0.9^1000 in the last second to the rounding floor:
 *   - the block's own error x_d - x(q_k): the float direct kinematics, about n eps sum(a_i) with
 *     eps = 2^-24: 3 x 6e-8 x 1.5 m = 2.7e-7 m, plus x_d's rounding 6e-8;
 *   - the plant's posture against the block's (the plant integrates in double the float velocity
 *     the block integrates in float with a compensated sum): per step at most eps/2 of the step
 *     |T qdot| <= 0.011 rad (3.3e-10 rad; 1.3e-6 rad in 4000 steps), the period's float
 *     0.001f = 1.0000000475e-3 against 1e-3 (4.8e-8 of the total motion <= 2 rad: 1e-7 rad), the
 *     start posture's float inverse kinematics against the scenario's double one (a few ulp of
 *     2 rad: 5e-7 rad); together <= 2e-6 rad per joint, times ||J|| <= 1.5 m and sqrt(n) <= 2:
 *     6e-6 m;
 * so END_BOUND = 1e-5 (m or rad): under it in the last 100 ms of both problems.
 *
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
#include "host_sim/plant_wire.h"
#include "tools/harness/harness.h"

#define PI 3.141592653589793
#define TF_S 2.0          /* both problems: the motion lasts t_f = 2 s (manual) */
#define END_BOUND 1e-5    /* the end error, m or rad (derivation at the top) */

typedef struct {
    double min_dist;      /* smallest true distance from the obstacle, m */
    double max_e_motion;  /* max ||e_true|| over t in [0, t_f], m and rad together */
    double max_e_end;     /* max ||e_true|| over the last 100 ms */
    double max_e_blk_gap; /* max ||e_true - e_block|| over the run (plant follows the block) */
    double max_u_start;   /* max |u_j| over the first 10 periods */
    double max_u;         /* max |u_j| over the run */
    unsigned long held;   /* periods the block held (clik status != 0) */
    uint32_t fault_bits;
    double t_end;
} clik_run_t;

/* One scenario (key: its name in the measured lines), r task coordinates with the manual's end
 * points x0 -> x1. */
static clik_run_t run_clik(const char *path, const char *key, unsigned r, const double x0[4],
                           const double x1[4])
{
    harness_t *h = conf_load(path);
    clik_run_t res;
    memset(&res, 0, sizeof res);
    res.min_dist = INFINITY;
    const long n = lround(h->duration_s / (double)APP_TS_S);
    assert_true(n >= 3500); /* the last 100 ms are at rest: t_f = 2 s plus 1.4 s of decay */
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        const double t = (double)k * (double)APP_TS_S;
        const double s = t >= TF_S ? 1.0 : 0.5 * (1.0 - cos(PI * t / TF_S));
        const plant_sensors_t *ps = &h->sens;
        const double x_true[4] = {ps->truth.tip_m[0], ps->truth.tip_m[1], ps->truth.tip_z_m,
                                  ps->truth.tip_phi_rad};
        double e2 = 0.0, gap2 = 0.0;
        for (unsigned i = 0; i < r; ++i) {
            const double e = x0[i] + s * (x1[i] - x0[i]) - x_true[i];
            e2 += e * e;
            const double g = e - (double)h->app.cs.clik.e[i];
            gap2 += g * g;
        }
        const double en = sqrt(e2);
        if (t <= TF_S) {
            res.max_e_motion = fmax(res.max_e_motion, en);
        }
        if (k >= n - 100) {
            res.max_e_end = fmax(res.max_e_end, en);
        }
        res.max_e_blk_gap = fmax(res.max_e_blk_gap, sqrt(gap2));
        res.min_dist = fmin(res.min_dist, ps->truth.clearance_m);
        for (unsigned j = 0; j < h->app.cfg.n_joints; ++j) {
            const double u = fabs((double)h->cmd.u[j]);
            res.max_u = fmax(res.max_u, u);
            if (k < 10) {
                res.max_u_start = fmax(res.max_u_start, u);
            }
        }
        if (h->app.cs.clik.status != 0u) {
            res.held++;
        }
    }
    res.fault_bits = h->app.fault_bits;
    res.t_end = (double)n * (double)APP_TS_S;
    print_message("clik: %s: min distance %.6g m, max |e| in motion %.3g, at the end %.3g, "
                  "true - block %.3g, max |u| first 10 ms %.4g, run %.4g\n",
                  path, res.min_dist, res.max_e_motion, res.max_e_end, res.max_e_blk_gap,
                  res.max_u_start, res.max_u);
    print_message("measured: %s.e_motion = %.2g\nmeasured: %s.e_end = %.2g\n", key,
                  res.max_e_motion, key, res.max_e_end);
    if (isfinite(res.min_dist)) { /* 3.21, the arm with an obstacle */
        print_message("measured: %s.min_dist_m = %.4g\nmeasured: %s.u_start_rad_s = %.3g\n", key,
                      res.min_dist, key, res.max_u_start);
    }
    free(h);
    return res;
}

/* Problem 3.21's task: p_x held at 1.0 m, p_y 0.2 -> -0.2 m (manual; p_x chosen). */
static const double P21_X0[4] = {1.0, 0.2, 0.0, 0.0};
static const double P21_X1[4] = {1.0, -0.2, 0.0, 0.0};
/* Problem 3.22's: [0.7 0 0 0] -> [0 0.8 0.5 pi/2] (manual). */
static const double P22_X0[4] = {0.7, 0.0, 0.0, 0.0};
static const double P22_X1[4] = {0.0, 0.8, 0.5, PI / 2.0};

/* 3.21: the unconstrained arm hits the obstacle, the constrained one does not; both errors tend
 * to zero; the constrained one starts with large joint velocities. */
static void test_p3_21_obstacle_avoidance(void **state)
{
    (void)state;
    const clik_run_t fr = run_clik("scenarios/p3_21_unconstrained.ini", "3.21.free", 2u, P21_X0, P21_X1);
    const clik_run_t ob = run_clik("scenarios/p3_21_obstacle.ini", "3.21.obstacle", 2u, P21_X0, P21_X1);
    /* Manual: without the constraint a negative distance (the arm crosses the obstacle). Bound:
     * below -0.01 m, a hundred times the tracking error during the motion (which is what could
     * move it: max_e_motion < 1e-4 below), so the crossing is the arm's path, not an error. */
    assert_true(fr.max_e_motion < 1e-4);
    assert_true(fr.min_dist < -0.01);
    /* Manual: with k_0 = 35 the distance stays positive. The start posture is 0.112 m away
     * (docs/kinematics.md); the bound is the manual's, > 0, with the error margin above. */
    assert_true(ob.min_dist > 1e-4);
    /* Both errors tend to zero: below END_BOUND in the last 100 ms (derived at the top). */
    assert_true(fr.max_e_end < END_BOUND);
    assert_true(ob.max_e_end < END_BOUND);
    /* Manual: the constraint needs large initial joint velocities. Without it the arm starts at
     * rest (x_d starts at rest: xdot_d(10 ms) = 0.4 m (pi / 4 s) sin(pi 0.01 / 2) = 5e-3 m/s, so
     * |qdot| <= ||J^+|| 5e-3 / sigma_min(J) with sigma_min >= 0.336 m (docs/kinematics.md): below
     * 0.05 rad/s); with it the null-space velocity k_0 (I - J^+ J) grad w is of order k_0 |grad w|
     * (35 x 0.1-0.3 m/rad): above 1 rad/s, twenty times the unconstrained start. */
    assert_true(fr.max_u_start < 0.05);
    assert_true(ob.max_u_start > 1.0);
    /* The plant follows the block (the two errors within the drift bound of the top). */
    assert_true(fr.max_e_blk_gap < END_BOUND && ob.max_e_blk_gap < END_BOUND);
    assert_int_equal(fr.held + ob.held, 0);
    assert_int_equal(fr.fault_bits | ob.fault_bits, 0);
}

/* 3.22: both errors tend to zero; the transpose's is larger, within Solution 3.15's bound. */
static void test_p3_22_inverse_and_transpose(void **state)
{
    (void)state;
    const clik_run_t inv = run_clik("scenarios/p3_22_inverse.ini", "3.22.inverse", 4u, P22_X0, P22_X1);
    const clik_run_t tra = run_clik("scenarios/p3_22_transpose.ini", "3.22.transpose", 4u, P22_X0, P22_X1);
    assert_true(inv.max_e_end < END_BOUND);
    assert_true(tra.max_e_end < END_BOUND);
    /* Manual: the transpose's errors are larger. Measured against the inverse's in the motion;
     * the inverse's obeys e_(k+1) = (1 - K dt) e_k + w_k with w_k the one-step change of x_d that
     * the law's feedforward misses, O(dt^2 |xddot_d|) <= 1e-6 (|xddot_d| <= (pi / 2)^2 |x1 - x0|
     * / 2 per axis), so it stays below w / (K dt) ~ 1e-5 (tests/core/test_clik.c measures 1e-5);
     * the transpose has no feedforward, its error follows ||xdot_d|| / (sigma^2 K): 1e-3 or more.
     * Bound: the transpose's at least ten times the inverse's. */
    assert_true(inv.max_e_motion < 1e-4);
    assert_true(tra.max_e_motion > 10.0 * inv.max_e_motion);
    /* Solution 3.15: ||e|| <= ||xdot_d||_max lambda_max(K) / (sigma_r^2(J_A) lambda_min^2(K)),
     * with ||xdot_d||_max = (pi / 2) ||x1 - x0|| / t_f = 1.63, lambda_max = 500, lambda_min =
     * 100, sigma_r(J_A) >= 0.244 along the path (docs/kinematics.md): 1.37. */
    assert_true(tra.max_e_motion < 1.37);
    assert_true(inv.max_e_blk_gap < END_BOUND && tra.max_e_blk_gap < END_BOUND);
    assert_int_equal(inv.held + tra.held, 0);
    assert_int_equal(inv.fault_bits | tra.fault_bits, 0);
}

/* One period the port skips (a late wake-up): the plant integrates the command it holds, the
 * controller does not step (harness.h's step without the controller's part). */
static void skip_period(harness_t *h)
{
    plant_sense(&h->plant, &h->sens);
    plant_input_t in;
    (void)plant_wire_input(&h->plant, &h->cmd, &in); /* the command held from the last period */
    plant_step(&h->plant, &in);
    h->cycle++;
}

/* Skipped periods in real time: the block steps for them (ctl_clik.c), so the plant, which kept
 * integrating the held command, stays with it. 3.22 inverse with one period skipped every 150 ms
 * of the motion (13 skips): after each the plant and the block differ by T |u_k - u_(k-1)| =
 * T^2 |qdd| <= 1e-6 x 5 rad/s^2 (the joints' largest acceleration along the harmonic path) per
 * skip, 6.5e-5 rad in all, ~1e-4 m at the tip with ||J|| <= 1.5: bound 2e-4 (m, rad) on the true
 * end error; a block that did not catch up would be T |u| <= 1.6e-3 rad off per skip (~2e-2 in
 * all), a hundred times more. Then a fault clear: the block restarts from the measured posture,
 * so the first command after it stays at the velocity scale of the motion (|u| < 2 rad/s, the
 * run's largest is 1.63), where a restart at the start posture would command (q_0 - q) / T. */
static void test_skipped_periods_and_clear(void **state)
{
    (void)state;
    harness_t *h = conf_load("scenarios/p3_22_inverse.ini");
    const long n = lround(h->duration_s / (double)APP_TS_S);
    unsigned skips = 0u;
    for (long k = 0; k < n; ++k) {
        if (k > 0 && k <= 2000 && k % 150 == 0) {
            skip_period(h);
            skips++;
            continue;
        }
        harness_step(h);
    }
    assert_int_equal(skips, 13u);
    assert_int_equal(h->app.cs.clik.catch_up, 13u);
    assert_int_equal(h->app.cs.clik.gaps, 0u);
    const double x1[4] = {0.0, 0.8, 0.5, PI / 2.0};
    const double xt[4] = {h->sens.truth.tip_m[0], h->sens.truth.tip_m[1], h->sens.truth.tip_z_m,
                          h->sens.truth.tip_phi_rad};
    double e2 = 0.0;
    for (unsigned i = 0; i < 4u; ++i) {
        e2 += (x1[i] - xt[i]) * (x1[i] - xt[i]);
    }
    print_message("clik: 3.22 inverse with %u skipped periods: end error %.3g\n", skips, sqrt(e2));
    assert_true(sqrt(e2) < 2e-4);
    /* a fault and its clear (the port's cycle_clear path: app_clear_fault), then one period */
    app_latch_fault(&h->app, APP_FAULT_WATCHDOG);
    harness_step(h);
    app_clear_fault(&h->app);
    harness_step(h);
    double umax = 0.0;
    for (unsigned j = 0; j < 4u; ++j) {
        umax = fmax(umax, fabs((double)h->cmd.u[j]));
    }
    print_message("clik: after the clear u = [%g %g %g %g], q_m = [%g %g %g %g], blk = [%g %g %g %g]\n", (double)h->cmd.u[0], (double)h->cmd.u[1], (double)h->cmd.u[2], (double)h->cmd.u[3], (double)h->app.mon.q_rad[0], (double)h->app.mon.q_rad[1], (double)h->app.mon.q_rad[2], (double)h->app.mon.q_rad[3], (double)h->app.cs.clik.blk.q[0], (double)h->app.cs.clik.blk.q[1], (double)h->app.cs.clik.blk.q[2], (double)h->app.cs.clik.blk.q[3]);
    assert_true(umax < 2.0);
    free(h);
}

/* The joint count is the law's: a two-joint law refused with three joints, the CLIK laws refused
 * on a count their kinematics do not have, each with app_err_joints. */
static void test_joint_count_refused(void **state)
{
    (void)state;
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg("scenarios/p3_22_inverse.ini", &sc, &ac);
    app_t *a = calloc(1u, sizeof *a);
    assert_non_null(a);
    app_config_t bad = ac;
    bad.n_joints = 3u;
    bad.joint_mask = 7u;
    assert_int_equal(app_init(a, &bad), app_err_joints); /* the SCARA has 4 */
    bad = ac;
    bad.n_joints = 5u;
    assert_int_equal(app_init(a, &bad), app_err_joints); /* beyond APP_MAX_JOINTS */
    bad = ac;
    bad.ctl = app_ctl_pd_gravity; /* a law of the two-link arm */
    assert_int_equal(app_init(a, &bad), app_err_joints);
    assert_int_equal(app_init(a, &ac), app_ok);
    /* and the harness refuses a plant of another count than the controller's */
    sc.plant.kind = plant_kind_planar3_kin;
    harness_t *h = calloc(1u, sizeof *h);
    assert_non_null(h);
    assert_int_equal(harness_init(h, &sc.plant, &ac), -1);
    free(h);
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_p3_21_obstacle_avoidance),
        cmocka_unit_test(test_p3_22_inverse_and_transpose),
        cmocka_unit_test(test_skipped_periods_and_clear),
        cmocka_unit_test(test_joint_count_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
