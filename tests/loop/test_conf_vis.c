/* Conformance of visual servoing (manual Problems 10.4, 10.5, 10.8-10.11; firmware/app/ctl_vis.c
 * over firmware/core/vis.h) in the in-process closed loop (tools/harness/harness.h): the real
 * scenario files, the real SCARA plants (host_sim scara: Problem 7.3's dynamics; scara_kin: the
 * manual's integrator), the real camera (host_sim/camera.h) and the real app, the law every 4 ms
 * and the features every 1 ms.
 *
 * References, independent of the firmware: the truth is the plant's (the camera's true pose in
 * the base frame, the true depth of each point); the true relative pose of the object is computed
 * here in double from that pose and the object's pose of the scenario: x_c,o = [R_z(phi_c)^T (o -
 * p_c), phi_o - phi_c]. The manual's x_d,o and its four-decimal s_d are written here.
 *
 * Bounds (their reasons at each assertion): the estimator's 30-step ratio [1e-3, 1e-2] (Euler on
 * e' = -K_s e: 0.84^30 = 5.4e-3); "tends to zero" as 2e-3 m or rad at the run's end (20 counts of
 * the 16-bit encoders, 1e-4 rad a count: the sensing's floor is about 1e-4, a wrong or unconverged
 * law is off by 1e-1); the camera retreat (the largest rise of the camera's distance to the object
 * plane above the larger of its start and z_d) at most 1e-3 m in 10.11, at least 0.1 m in its
 * point-feature baseline, and in 10.10 at most half its baseline's. tests/py/test_vis_scenarios.py
 * checks the same runs against an independent numpy model of the laws and the camera.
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
#include "tools/harness/harness.h"

#define PI 3.141592653589793
#define END_BOUND 2e-3 /* m or rad: "tends to zero" (the top) */

static const double X_DO[4] = {-0.1, 0.1, 0.6, -PI / 3.0}; /* manual */
static const double S_D[4] = {-0.1250, 0.0945, 0.1667, -1.0472}; /* manual, four decimals */

static double wrap(double a)
{
    while (a > PI) {
        a -= 2.0 * PI;
    }
    while (a <= -PI) {
        a += 2.0 * PI;
    }
    return a;
}

/* The object's true pose relative to the camera (the top). */
static void true_relative(const harness_t *h, double x[4])
{
    const double *c = h->sens.camera.cam_pose, *o = h->plant.cfg.camera.obj_pose;
    const double dx = o[0] - c[0], dy = o[1] - c[1], cs = cos(c[3]), sn = sin(c[3]);
    x[0] = cs * dx + sn * dy;
    x[1] = -sn * dx + cs * dy;
    x[2] = o[2] - c[2];
    x[3] = wrap(o[3] - c[3]);
}

typedef struct {
    double e_end;       /* max |x_c,o - x_d,o| at the end (m and rad) */
    double s_end;       /* max |s - s_d| at the end, image-based (the printed s_d: 5e-5 more) */
    double retreat_m;   /* the camera retreat (the top) */
    double ratio30;     /* the estimator alone: ||e_s(30)|| / ||e_s(0)|| */
    double est_end;     /* the estimator alone: max |x^ - x_c,o| at the end */
    unsigned long held; /* periods whose command equals the one before, off the law's steps */
    unsigned long off_grid; /* periods off the law's steps whose command changed */
    uint32_t fault_bits;
} vis_run_t;

static vis_run_t run_vis(const char *path, const char *key)
{
    harness_t *h = conf_load(path);
    vis_run_t r;
    memset(&r, 0, sizeof r);
    const long n = lround(h->duration_s / (double)APP_TS_S);
    const int image_based = h->app.cfg.ctl == app_ctl_vis_ibvs_pd ||
                            h->app.cfg.ctl == app_ctl_vis_ibvs_rv;
    const unsigned k_law = h->app.cfg.law_ticks;
    double z0 = 0.0, zmax = 0.0, e0 = 0.0;
    float u_prev[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    for (long k = 0; k < n; ++k) {
        harness_step(h);
        const double z = h->sens.camera.z_c_m[0]; /* the object plane is parallel to the image */
        if (k == 0) {
            z0 = z;
        }
        zmax = fmax(zmax, z);
        if (h->app.cfg.ctl == app_ctl_vis_estimate && (k == 0 || k == 30)) {
            const float *e = h->app.cs.vis.est.e; /* the error the step at period k acted on */
            const double nrm = sqrt((double)(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]));
            if (k == 0) {
                e0 = nrm;
            } else {
                r.ratio30 = nrm / e0;
            }
        }
        if (k > 0 && (unsigned long)k % k_law != 0u) {
            const int same = memcmp(u_prev, h->cmd.u, sizeof u_prev) == 0;
            r.held += same ? 1u : 0u;
            r.off_grid += same ? 0u : 1u;
        }
        memcpy(u_prev, h->cmd.u, sizeof u_prev);
    }
    double x[4];
    true_relative(h, x);
    for (unsigned i = 0; i < 4u; ++i) {
        const double d = i == 3u ? wrap(x[i] - X_DO[i]) : x[i] - X_DO[i];
        r.e_end = fmax(r.e_end, fabs(d));
        if (image_based && h->app.cfg.vis.features == 1u) {
            r.s_end = fmax(r.s_end, fabs((double)h->app.cs.vis.s[i] - S_D[i]));
        }
        if (h->app.cfg.ctl == app_ctl_vis_estimate) {
            r.est_end = fmax(r.est_end, fabs((double)h->app.cs.vis.est.x[i] - x[i]));
        }
    }
    r.retreat_m = fmax(0.0, zmax - fmax(z0, X_DO[2]));
    r.fault_bits = h->app.fault_bits;
    print_message("vis: %s: end |x_co - x_do| %.3g, |s - s_d| %.3g, retreat %.4g m, "
                  "held %lu, off the law's steps %lu\n",
                  path, r.e_end, r.s_end, r.retreat_m, r.held, r.off_grid);
    if (h->app.cfg.ctl == app_ctl_vis_estimate) {
        print_message("measured: %s.ratio30 = %.2g\nmeasured: %s.est_end = %.1g\n", key,
                      r.ratio30, key, r.est_end);
    } else {
        print_message("measured: %s.e_end = %.1e\nmeasured: %s.retreat_m = %.3f\n", key, r.e_end,
                      key, r.retreat_m);
    }
    free(h);
    return r;
}

/* 10.4 / 10.5 on the bench: the camera held, the estimator at 1 ms (K_s = 160 I). */
static void test_estimation_on_the_bench(void **state)
{
    (void)state;
    const vis_run_t p = run_vis("scenarios/p10_4.ini", "10.4.bench");
    const vis_run_t s = run_vis("scenarios/p10_5.ini", "10.5.bench");
    /* "about 30 iterations": (1 - K_s T)^30 = 0.84^30 = 5.4e-3 to first order; [1e-3, 1e-2] */
    assert_true(p.ratio30 >= 1e-3 && p.ratio30 <= 1e-2);
    assert_true(s.ratio30 >= 1e-3 && s.ratio30 <= 1e-2);
    /* the estimate ends at the true pose (the manual's): float, ~10 ulps of O(1) numbers */
    assert_true(p.est_end <= 1e-5 && s.est_end <= 1e-5);
    assert_int_equal(p.fault_bits | s.fault_bits, 0);
}

/* 10.8, 10.9: position-based; the pose tends to x_d,o; the law's command held between steps. */
static void test_position_based(void **state)
{
    (void)state;
    const vis_run_t pd = run_vis("scenarios/p10_8.ini", "10.8");
    const vis_run_t rv = run_vis("scenarios/p10_9.ini", "10.9");
    assert_true(pd.e_end <= END_BOUND && rv.e_end <= END_BOUND);
    /* multi-rate: off the law's steps the command is held bit for bit, every time */
    assert_int_equal(pd.off_grid + rv.off_grid, 0);
    assert_true(pd.held > 0u && rv.held > 0u);
    assert_int_equal(pd.fault_bits | rv.fault_bits, 0);
}

/* 10.10, 10.11 and their point-feature baselines: the features tend to s_d; the retreat. */
static void test_image_based_and_retreat(void **state)
{
    (void)state;
    const vis_run_t pd = run_vis("scenarios/p10_10.ini", "10.10");
    const vis_run_t pdb = run_vis("scenarios/p10_10_points.ini", "10.10.points");
    const vis_run_t rv = run_vis("scenarios/p10_11.ini", "10.11");
    const vis_run_t rvb = run_vis("scenarios/p10_11_points.ini", "10.11.points");
    assert_true(pd.e_end <= END_BOUND && pdb.e_end <= END_BOUND);
    assert_true(rv.e_end <= END_BOUND && rvb.e_end <= END_BOUND);
    /* s to the manual's printed s_d: the bound plus the printing's half a unit of 1e-4 */
    assert_true(pd.s_end <= END_BOUND + 5e-5 && rv.s_end <= END_BOUND + 5e-5);
    /* 10.11: "absence of camera retreat", within the path's discretization (the python test's
     * bound, 1e-3 m); its point-feature baseline does retreat (by 0.17 m in the numpy model) */
    assert_true(rv.retreat_m <= 1e-3);
    assert_true(rvb.retreat_m >= 0.1);
    /* 10.10: "mitigated": at most half its baseline's */
    assert_true(pd.retreat_m <= 0.5 * pdb.retreat_m);
    assert_int_equal(pd.off_grid + pdb.off_grid + rv.off_grid + rvb.off_grid, 0);
    assert_int_equal(pd.fault_bits | pdb.fault_bits | rv.fault_bits | rvb.fault_bits, 0);
}

/* A point leaves the image (10.10, the dynamic SCARA): the camera of p10_10 with a focal length
 * of 500 px and an image 122 px high, which holds the start (|Y| = 0.10: 50 px from the centre)
 * but not the path (|Y| grows to about 0.14 in the first 3 s). In the period whose image shows a
 * point outside (the camera's own status), APP_FAULT_IMAGE (0x80) latches and that period's
 * command is zero with the brakes asked for; from the next period on the arm does not move at all
 * (the holding brakes: joint 3 would otherwise drop under gravity, 49 N on 5 kg). A point behind
 * the camera (the object 0.2 m above it, p10_11) latches in the first period; the arm never
 * moves. */
static void test_image_fault(void **state)
{
    (void)state;
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg("scenarios/p10_10.ini", &sc, &ac);
    sc.plant.camera.f_px = 500.0;
    sc.plant.camera.width_px = 2000;
    sc.plant.camera.height_px = 122;
    sc.plant.camera.u0_px = 1000.0;
    sc.plant.camera.v0_px = 61.0;
    harness_t *h = conf_init(&sc.plant, &ac);
    long k_out = -1;
    double x_held[4] = {0.0, 0.0, 0.0, 0.0};
    for (long k = 0; k < 3000; ++k) {
        harness_step(h);
        const int outside = h->sens.camera.status[0] != 0u || h->sens.camera.status[1] != 0u;
        if (k_out < 0 && outside) {
            k_out = k;
            assert_true(k > 10); /* the start is inside */
            assert_true((h->app.fault_bits & APP_FAULT_IMAGE) != 0u);
            assert_true((h->cmd.flags & WIRE_CMD_FLAG_BRAKE) != 0u);
            for (unsigned j = 0; j < 4u; ++j) {
                assert_true(fabsf(h->cmd.u[j]) <= 0.0f);
            }
        } else if (k_out < 0) {
            assert_int_equal(h->app.fault_bits, 0u);
        }
        const double x[4] = {h->sens.truth.tip_m[0], h->sens.truth.tip_m[1],
                             h->sens.truth.tip_z_m, h->sens.truth.tip_phi_rad};
        if (k_out >= 0 && k == k_out + 1) {
            memcpy(x_held, x, sizeof x_held);
        } else if (k_out >= 0 && k > k_out + 1) {
            assert_memory_equal(x, x_held, sizeof x_held);
        }
    }
    assert_true(k_out > 0);
    print_message("vis: image fault: a point left the image in period %ld, fault 0x%x, the arm "
                  "held from the next period\n", k_out, (unsigned)h->app.fault_bits);
    free(h);
    conf_load_cfg("scenarios/p10_11.ini", &sc, &ac);
    sc.plant.camera.obj_pose[2] = 0.3;
    h = conf_init(&sc.plant, &ac);
    for (long k = 0; k < 50; ++k) {
        harness_step(h);
        assert_true((h->app.fault_bits & APP_FAULT_IMAGE) != 0u);
        assert_true(fabs(h->sens.truth.tip_z_m - 0.5) <= 0.0);
    }
    free(h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_estimation_on_the_bench),
        cmocka_unit_test(test_position_based),
        cmocka_unit_test(test_image_based_and_retreat),
        cmocka_unit_test(test_image_fault),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
