/* Conformance of the plans played on the bench (issue 25 part 2; docs/planning.md "Playing a
 * plan"): Problem 12.7's PRM path on the torque arm (scenarios/p12_7_play.ini, the lspb
 * generator through the waypoints), Problems 12.8's and 11.13's primitives on the base, open
 * loop (p12_8_play.ini, p11_13_play.ini, base_play), in the in-process closed loop
 * (tools/harness/harness.h): the real scenario and plan files, the real plant (RK4 at 0.1 ms)
 * and the real app. Clearances are the plant's truth (host_sim/obstacles.h: the true links or
 * disc against the workspace's obstacles, every period). Run from the repository root. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "firmware/port/host/ctl_scenario.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define LSB_RAD (6.283185307179586 / 65536.0) /* one 16-bit absolute-encoder count */

static harness_t *run_file(const char *path, const scenario_sets_t *sets)
{
    harness_t *h = calloc(1u, sizeof *h);
    assert_non_null(h);
    char err[512];
    if (harness_load_sets(h, path, sets, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    harness_run(h, h->duration_s);
    plant_sense(&h->plant, &h->sens); /* the state after the last period */
    assert_int_equal(h->app.fault_bits, 0);
    assert_int_equal(h->app.err.nonfinite, 0);
    assert_int_equal(h->plant.err.cmd_rejected, 0);
    return h;
}

/* 12.7: the PRM path (5 waypoints, 4.04 s from t0 = 0.5 s) through lspb on both joints, then
 * 2.5 s at rest at the last waypoint.
 * Clearance > 0: the plan's straight segments are free (the planner checked them every 0.02 rad,
 * tests/py/test_plan_prm.py re-checks them exactly) and lspb leaves them only in its 0.2 s blends.
 * Final error <= 1.5 LSB per joint: at rest the inverse-dynamics law (model = plant, payload
 * included) compensates gravity exactly and its PD term acts on the MEASURED angle, a whole
 * count: with q_d between two counts the error of the measurement never vanishes, so the joint
 * is pushed across the count edge next to q_d and chatters about it (no static friction holds
 * it elsewhere): the true angle ends within one count of q_d plus the chatter, a fraction of a
 * count (K_P e_LSB = 1e-2 rad/s^2 of correction). 2.5 s of rest are 20 time constants of the
 * slowest mode (K_D = 16, K_P = 100: 1/8 s) after the motion ends, so the transient is gone. */
static void test_12_7_prm_path(void **state)
{
    (void)state;
    harness_t *h = run_file("scenarios/p12_7_play.ini", NULL);
    const app_traj_cfg_t *t = h->app.cfg.traj;
    assert_int_equal(t[0].kind, app_traj_lspb);
    assert_int_equal(t[0].n_pts, 5u);
    double e_max = 0.0;
    for (unsigned j = 0u; j < 2u; ++j) {
        const double q_end = (double)t[j].q_pts_rad[t[j].n_pts - 1u];
        e_max = fmax(e_max, fabs(h->sens.truth.q_rad[j] - q_end));
    }
    printf("12.7 played: min clearance %.4f m (%d obstacles), final error %.3e rad (%.4f LSB)\n",
           h->plant.clearance_min_m, h->plant.cfg.obst.n, e_max, e_max / LSB_RAD);
    printf("measured: 12.7.play.clearance_m = %.3g\nmeasured: 12.7.play.e_end_rad = %.2g\n",
           h->plant.clearance_min_m, e_max);
    assert_int_equal(h->plant.cfg.obst.n, 5);
    assert_true(h->plant.clearance_min_m > 0.0);
    assert_true(e_max <= 1.5 * LSB_RAD);
    free(h);
}

/* The same path through the quintics of Problem 4.3 (kind = via): between the waypoints they
 * leave the straight segments the PRM checked, and the true arm touches an obstacle (the reason
 * p12_7_play.ini uses lspb): the clearance reaches 0. */
static void test_12_7_via_quintics_touch(void **state)
{
    (void)state;
    scenario_sets_t sets = {{"trajectory.kind=via"}, 1u};
    harness_t *h = run_file("scenarios/p12_7_play.ini", &sets);
    printf("12.7 through via quintics: min clearance %.4f m\n", h->plant.clearance_min_m);
    printf("measured: 12.7.via.clearance_m = %.3g\n", h->plant.clearance_min_m);
    assert_true(h->plant.clearance_min_m <= 0.0);
    free(h);
}

/* ------------------------------------------------------------------ the base, open loop */
typedef struct {
    double x[7]; /* x, y, theta, w_l, w_r (the wheel speeds), and the command (w_l, w_r) */
} ddrive_ref_t;

/* The base plant's documented model (host_sim/ddrive_plant.h, no slip), written here again:
 * x' = v cos th, y' = v sin th, th' = w, w_i' = (u_i - w_i) / tau. */
static void ref_deriv(const double *s, const double u[2], double r, double d, double tau,
                      double *ds)
{
    const double v = r * (s[3] + s[4]) / 2.0, w = r * (s[4] - s[3]) / d;
    ds[0] = v * cos(s[2]);
    ds[1] = v * sin(s[2]);
    ds[2] = w;
    ds[3] = (u[0] - s[3]) / tau;
    ds[4] = (u[1] - s[4]) / tau;
}

/* The plan's primitives (as the controller holds them) integrated independently: each tick's
 * wheel commands from (v, w) in double (Problem 11.9), RK4 at 1e-5 s (ten times the plant's
 * step). end: the final (x, y, theta) after n_ticks. */
static void ref_integrate(const harness_t *h, long n_ticks, double end[3])
{
    const app_base_cfg_t *b = &h->app.cfg.base;
    const double r = (double)b->r_m, d = (double)b->d_m, tau = h->plant.cfg.base.tau_s;
    double s[5] = {h->plant.cfg.pose0[0], h->plant.cfg.pose0[1], h->plant.cfg.pose0[2], 0.0, 0.0};
    uint32_t k = 0u, in_k = 0u;
    const int sub = 100;
    const double dt = 1e-3 / sub;
    for (long tick = 0; tick < n_ticks; ++tick) {
        double u[2] = {0.0, 0.0};
        if (k < b->n_prims) {
            const double v = (double)b->prims[k].v_m_s, w = (double)b->prims[k].w_rad_s;
            u[0] = (2.0 * v - d * w) / (2.0 * r);
            u[1] = (2.0 * v + d * w) / (2.0 * r);
            if (++in_k >= b->prims[k].ticks) {
                k++;
                in_k = 0u;
            }
        }
        for (int i = 0; i < sub; ++i) {
            double k1[5], k2[5], k3[5], k4[5], t[5];
            ref_deriv(s, u, r, d, tau, k1);
            for (int m = 0; m < 5; ++m) t[m] = s[m] + 0.5 * dt * k1[m];
            ref_deriv(t, u, r, d, tau, k2);
            for (int m = 0; m < 5; ++m) t[m] = s[m] + 0.5 * dt * k2[m];
            ref_deriv(t, u, r, d, tau, k3);
            for (int m = 0; m < 5; ++m) t[m] = s[m] + dt * k3[m];
            ref_deriv(t, u, r, d, tau, k4);
            for (int m = 0; m < 5; ++m) {
                s[m] += dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]);
            }
        }
    }
    end[0] = s[0];
    end[1] = s[1];
    end[2] = s[2];
}

/* The plan's own end: the primitives as exact arcs from the start (what the planner promised,
 * an ideal unicycle without the wheel lag). */
static void plan_end(const harness_t *h, double end[3])
{
    const app_base_cfg_t *b = &h->app.cfg.base;
    double x = h->plant.cfg.pose0[0], y = h->plant.cfg.pose0[1], th = h->plant.cfg.pose0[2];
    for (uint32_t k = 0u; k < b->n_prims; ++k) {
        const double v = (double)b->prims[k].v_m_s, w = (double)b->prims[k].w_rad_s;
        const double T = (double)b->prims[k].ticks * 1e-3;
        if (fabs(w) < 1e-12) {
            x += v * T * cos(th);
            y += v * T * sin(th);
        } else {
            x += v / w * (sin(th + w * T) - sin(th));
            y -= v / w * (cos(th + w * T) - cos(th));
        }
        th += w * T;
    }
    end[0] = x;
    end[1] = y;
    end[2] = th;
}

/* The lag's displacement, first order in tau^2: a first-order wheel loop passes v and w on as a
 * delay of tau (which leaves the end pose unchanged: the same path later) plus its second
 * moment tau^2 / 2; at a switch of the primitives (also from rest and back to it) the path
 * moves by tau^2 / 2 (|v| |dw| + |dv| |w|) (the kink of the heading, resp. the speed step,
 * smoothed over tau while turning). The bound: twice the sum (the next term, tau^3 w^2 v per
 * switch, is tau w = 5 % of it). */
static double lag_bound(const harness_t *h)
{
    const app_base_cfg_t *b = &h->app.cfg.base;
    const double tau = h->plant.cfg.base.tau_s;
    double sum = 0.0, v0 = 0.0, w0 = 0.0;
    for (uint32_t k = 0u; k <= b->n_prims; ++k) {
        const double v1 = k < b->n_prims ? (double)b->prims[k].v_m_s : 0.0;
        const double w1 = k < b->n_prims ? (double)b->prims[k].w_rad_s : 0.0;
        sum += fmax(fabs(v0), fabs(v1)) * fabs(w1 - w0) + fabs(v1 - v0) * fmax(fabs(w0), fabs(w1));
        v0 = v1;
        w0 = w1;
    }
    return 2.0 * tau * tau / 2.0 * sum;
}

typedef struct {
    double clearance_m, vs_model_m, vs_plan_m, lag_bound_m, th_vs_plan_rad;
} base_play_t;

/* Final pose against (a) the independent integration of the plant's model: bound 1e-4 m, the
 * float rounding of the commands: v, w and the wheel speeds are floats (relative 2^-24 each,
 * <= 4 roundings: 2.4e-7), which turns the heading by at most 2.4e-7 * integral |w| dt
 * (<= 10 rad here: 2.4e-6 rad) and the position by L (2.4e-7 + 2.4e-6) <= 2e-5 m over L <= 8 m:
 * 1e-4 leaves 5x (a wrong tick alignment of one primitive moves it by v 1 ms = 1e-3 m and fails);
 * (b) the plan's exact arcs: within lag_bound (the wheel loop's tau); heading within 1e-5 rad
 * (the heading is r/d times the wheel-angle difference, which a first-order loop passes on in
 * full once at rest: only the float rounding above remains). */
static base_play_t run_base(const char *path)
{
    harness_t *h = run_file(path, NULL);
    double ref[3], pe[3];
    ref_integrate(h, (long)h->cycle, ref);
    plan_end(h, pe);
    const double *p = h->sens.truth.pose;
    base_play_t r = {h->plant.clearance_min_m, hypot(p[0] - ref[0], p[1] - ref[1]),
                     hypot(p[0] - pe[0], p[1] - pe[1]), lag_bound(h), fabs(p[2] - pe[2])};
    assert_true(h->app.cs.base.prim == h->app.cfg.base.n_prims); /* every primitive played */
    assert_true(r.vs_model_m < 1e-4);
    assert_true(fabs(p[2] - ref[2]) < 1e-5);
    assert_true(r.vs_plan_m < r.lag_bound_m);
    assert_true(r.th_vs_plan_rad < 1e-5);
    free(h);
    return r;
}

/* 12.8: clearance > 0, since the RRT checked every arc of the disc every 5 cm with the exact
 * geometry and the executed path is within lag_bound (a few cm) of the arcs */
static void test_12_8_primitives(void **state)
{
    (void)state;
    const base_play_t r = run_base("scenarios/p12_8_play.ini");
    printf("12.8 played: min clearance %.4f m; end %.2e m from the model integration, %.2e m "
           "from the plan's arcs (bound %.3f m), heading %.1e rad\n",
           r.clearance_m, r.vs_model_m, r.vs_plan_m, r.lag_bound_m, r.th_vs_plan_rad);
    printf("measured: 12.8.play.clearance_m = %.3g\nmeasured: 12.8.play.vs_model_m = %.2g\n"
           "measured: 12.8.play.vs_plan_m = %.2g\nmeasured: 12.8.play.lag_bound_m = %.2g\n",
           r.clearance_m, r.vs_model_m, r.vs_plan_m, r.lag_bound_m);
    assert_true(r.clearance_m > 0.0);
}

/* 11.13: no obstacles (the parking problem has none): no clearance; the end as above. */
static void test_11_13_primitives(void **state)
{
    (void)state;
    const base_play_t r = run_base("scenarios/p11_13_play.ini");
    printf("11.13 played: end %.2e m from the model integration, %.2e m from the plan's arcs "
           "(bound %.4f m), heading %.1e rad\n",
           r.vs_model_m, r.vs_plan_m, r.lag_bound_m, r.th_vs_plan_rad);
    printf("measured: 11.13.play.vs_model_m = %.2g\nmeasured: 11.13.play.vs_plan_m = %.2g\n"
           "measured: 11.13.play.lag_bound_m = %.2g\n",
           r.vs_model_m, r.vs_plan_m, r.lag_bound_m);
    assert_true(isinf(r.clearance_m));
}

/* ------------------------------------------------------------------ bad plans: one line */
static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_true(fputs(text, f) >= 0);
    assert_int_equal(fclose(f), 0);
}

/* A plan over the player's bound (9 waypoints: the via-point generators hold 8; 129
 * primitives: 128), a duration off the tick, a waypoint plan on a single-point generator: each
 * refused with one line naming the key. */
static void test_bad_plans_refused(void **state)
{
    (void)state;
    static const struct {
        const char *plan, *traj, *want;
    } cases[] = {
        {"[plan]\nkind = waypoints\ncount = 9\n", "via", "at most 8 waypoints"},
        {"[plan]\nkind = primitives\ncount = 129\n", "hold", "at most 128 primitives"},
        {"[plan]\nkind = waypoints\ncount = 2\n[waypoint.0]\nt_s = 0\nq1_rad = 0\nq2_rad = 0\n"
         "[waypoint.1]\nt_s = 1\nq1_rad = 1\nq2_rad = 1\n",
         "hold", "expected via, spline or lspb"},
        {"[plan]\nkind = waypoints\ncount = 2\n[waypoint.0]\nt_s = 0\nq1_rad = 0\nq2_rad = 0\n",
         "via", "[waypoint.1] (section): expected all three keys"},
        {"[plan]\nkind = primitives\ncount = 1\nstart_x_m = 0\nstart_y_m = 0\n"
         "start_theta_rad = 0\n[primitive.0]\nv_m_s = 1\nw_rad_s = 0\nduration_s = 0.0005\n",
         "hold", "whole number of 1 ms ticks"},
    };
    char dir[] = "/tmp/test_conf_plan.XXXXXX";
    assert_non_null(mkdtemp(dir));
    for (size_t i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        char plan[128], scen[128], text[512], err[512];
        (void)snprintf(plan, sizeof plan, "%s/p.plan", dir);
        (void)snprintf(scen, sizeof scen, "%s/s.ini", dir);
        write_file(plan, cases[i].plan);
        (void)snprintf(text, sizeof text,
                       "[controller]\nkind = inverse_dynamics\njoints = 1,2\n[trajectory]\n"
                       "kind = %s\n[plan]\nfile = p.plan\n", cases[i].traj);
        write_file(scen, text);
        app_config_t ac;
        err[0] = '\0';
        assert_int_not_equal(ctl_scenario_load(scen, &ac, err, sizeof err), ctl_scenario_ok);
        printf("refused: %s\n", err);
        assert_non_null(strstr(err, cases[i].want));
        assert_null(strchr(err, '\n'));
        (void)remove(plan);
        (void)remove(scen);
    }
    (void)remove(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_12_7_prm_path),
        cmocka_unit_test(test_12_7_via_quintics_touch),
        cmocka_unit_test(test_12_8_primitives),
        cmocka_unit_test(test_11_13_primitives),
        cmocka_unit_test(test_bad_plans_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
