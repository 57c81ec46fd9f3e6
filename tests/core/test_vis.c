/* firmware/core/vis.h: the features, interaction matrices and pose estimator of Problems 10.4
 * and 10.5. References: the manual's numbers (K_s = 160 I_4, x^(0) = [0 0 0.5 0], Euler at 1 ms,
 * "about 30 iterations" to x_c,o = [-0.1 0.1 0.6 -pi/3], the same final value with the segment
 * and paths that are straight for the points, not for the segment), the geometry of docs/camera.md
 * (P1 = 0, P2 = [0.1 0 0]), and, for the interaction matrices, central differences in double of
 * the projection written here (p_c = o + R_z(phi) P, X = x/z) along the motion that a camera
 * velocity v gives the relative pose (o' = -v - w x o, phi' = -w_z). Bounds at each assertion. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "firmware/core/vis.h"

#define PI 3.14159265358979323846

static const vis_object_f32_t OBJ = {{{0.0f, 0.0f, 0.0f}, {0.1f, 0.0f, 0.0f}}};
static const double X_TRUE[4] = {-0.1, 0.1, 0.6, -PI / 3.0};

/* The reference projection, double. */
static void proj(const double x[4], int seg, double s[4])
{
    double xy[4];
    for (int i = 0; i < 2; ++i) {
        const double px = OBJ.p[i][0], py = OBJ.p[i][1], pz = OBJ.p[i][2];
        const double xc = x[0] + cos(x[3]) * px - sin(x[3]) * py;
        const double yc = x[1] + sin(x[3]) * px + cos(x[3]) * py;
        const double zc = x[2] + pz;
        xy[2 * i] = xc / zc;
        xy[2 * i + 1] = yc / zc;
    }
    if (!seg) {
        for (int i = 0; i < 4; ++i) {
            s[i] = xy[i];
        }
        return;
    }
    s[0] = 0.5 * (xy[0] + xy[2]);
    s[1] = 0.5 * (xy[1] + xy[3]);
    s[2] = hypot(xy[2] - xy[0], xy[3] - xy[1]);
    s[3] = atan2(xy[3] - xy[1], xy[2] - xy[0]);
}

static void test_features_and_interaction(void **state)
{
    (void)state;
    const float xf[4] = {(float)X_TRUE[0], (float)X_TRUE[1], (float)X_TRUE[2], (float)X_TRUE[3]};
    float xy[4], z[2], s[4];
    assert_int_equal(vis_points_f32(&OBJ, xf, xy, z), vis_ok);
    for (int seg = 0; seg < 2; ++seg) {
        double want[4];
        proj(X_TRUE, seg, want);
        vis_features_f32(seg ? vis_segment : vis_points, xy, s);
        /* float projection of O(1) numbers: a few ulp, 1e-6 */
        for (int i = 0; i < 4; ++i) {
            assert_true(fabs((double)s[i] - want[i]) <= 1e-6);
        }
        /* L v against the rate of s along the relative motion a camera velocity v gives, by
         * central differences (h = 1e-6 in double: error h^2 |s'''| ~ 1e-12), for the four unit
         * velocities and one mixed; float L: 1e-5 of |L| (~2) */
        float l[4][4];
        vis_interaction_f32(seg ? vis_segment : vis_points, xy, z, l);
        const double vs[5][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1},
                                 {0.3, -0.2, 0.5, 0.7}};
        for (int c = 0; c < 5; ++c) {
            const double *v = vs[c];
            const double h = 1e-6;
            double xp[4], xm[4], sp[4], sm[4];
            const double dox = -v[0] + X_TRUE[1] * v[3], doy = -v[1] - X_TRUE[0] * v[3];
            const double d[4] = {dox, doy, -v[2], -v[3]};
            for (int i = 0; i < 4; ++i) {
                xp[i] = X_TRUE[i] + h * d[i];
                xm[i] = X_TRUE[i] - h * d[i];
            }
            proj(xp, seg, sp);
            proj(xm, seg, sm);
            for (int i = 0; i < 4; ++i) {
                double lv = 0.0;
                for (int j = 0; j < 4; ++j) {
                    lv += (double)l[i][j] * v[j];
                }
                assert_true(fabs(lv - (sp[i] - sm[i]) / (2.0 * h)) <= 2e-5);
            }
        }
    }
}

typedef struct {
    double ratio30;      /* ||e_s|| after 30 steps over its start */
    double x_end[4];     /* the estimate after 300 steps */
    double bend;         /* max distance of s^_k from the straight line s^_0 -> s, over |s - s^_0| */
    double z[300];       /* the estimate's depth o_z per step */
} est_run_t;

static est_run_t run_est(vis_kind_t kind)
{
    est_run_t r = {0};
    double sd[4];
    proj(X_TRUE, kind == vis_segment, sd);
    const float s[4] = {(float)sd[0], (float)sd[1], (float)sd[2], (float)sd[3]};
    const vis_est_cfg_t cfg = {kind, OBJ, {160.0f, 160.0f, 160.0f, 160.0f}, 1e-3f};
    const float x0[4] = {0.0f, 0.0f, 0.5f, 0.0f};
    vis_est_f32_t est;
    assert_int_equal(vis_est_init_f32(&est, &cfg, x0), vis_ok);
    /* the image paths: of the points' images (both kinds), against the line from their start */
    double p0[4], pk[4];
    const double xd0[4] = {0.0, 0.0, 0.5, 0.0};
    proj(xd0, 0, p0);
    double e0 = 0.0, ptgt[4];
    proj(X_TRUE, 0, ptgt);
    for (int k = 0; k < 300; ++k) {
        assert_int_equal(vis_est_step_f32(&est, s), vis_ok);
        if (k == 0) {
            for (int i = 0; i < 4; ++i) {
                e0 += (double)est.e[i] * (double)est.e[i];
            }
        }
        if (k == 30) { /* est.e is the error at the start of step k: after 30 steps */
            double e = 0.0;
            for (int i = 0; i < 4; ++i) {
                e += (double)est.e[i] * (double)est.e[i];
            }
            r.ratio30 = sqrt(e / e0);
        }
        const double xk[4] = {est.x[0], est.x[1], est.x[2], est.x[3]};
        r.z[k] = xk[2];
        proj(xk, 0, pk);
        for (int pt = 0; pt < 2; ++pt) { /* each point's image path on its own line */
            const double ax = p0[2 * pt], ay = p0[2 * pt + 1];
            const double ux = ptgt[2 * pt] - ax, uy = ptgt[2 * pt + 1] - ay;
            const double n = hypot(ux, uy);
            const double dist = fabs((pk[2 * pt] - ax) * uy - (pk[2 * pt + 1] - ay) * ux) / n;
            r.bend = fmax(r.bend, dist / n);
        }
    }
    for (int i = 0; i < 4; ++i) {
        r.x_end[i] = est.x[i];
    }
    return r;
}

static void test_estimator_10_4_and_10_5(void **state)
{
    (void)state;
    const est_run_t pt = run_est(vis_points);
    const est_run_t sg = run_est(vis_segment);
    print_message("measured: 10.4.ratio30 = %.2g\nmeasured: 10.5.ratio30 = %.2g\n"
                  "vis: bend points %.3g, segment %.3g\n", pt.ratio30, sg.ratio30, pt.bend,
                  sg.bend);
    /* "about 30 iterations": e decays by (1 - k dt) = 0.84 per step to first order, 0.84^30 =
     * 5.4e-3; the nonlinear projection changes the rate by a bounded factor near the start,
     * bound [1e-3, 1e-2] (30 steps do it, 20 would leave 3e-2, 45 below 1e-3) */
    assert_true(pt.ratio30 >= 1e-3 && pt.ratio30 <= 1e-2);
    assert_true(sg.ratio30 >= 1e-3 && sg.ratio30 <= 1e-2);
    /* the manual's final value, both kinds: after 300 steps (0.84^300 ~ 1e-23) the float floor:
     * a few ulp of 1 rad, bound 1e-5 */
    for (int i = 0; i < 4; ++i) {
        assert_true(fabs(pt.x_end[i] - X_TRUE[i]) <= 1e-5);
        assert_true(fabs(sg.x_end[i] - X_TRUE[i]) <= 1e-5);
    }
    /* the paths: straight lines for the points (the continuous flow s^' = K_s e_s is exactly a
     * line with K_s = 160 I; Euler's second-order terms bend it by a few percent), not for the
     * segment (its features are not the points' coordinates): points below 5 % of the way, the
     * segment's more bent than the points' */
    assert_true(pt.bend <= 0.05);
    assert_true(sg.bend > pt.bend);
    /* "a different time history of the z component during the transient" */
    double dz = 0.0;
    for (int k = 0; k < 300; ++k) {
        dz = fmax(dz, fabs(pt.z[k] - sg.z[k]));
    }
    assert_true(dz > 1e-3);
}

static void test_refusals_and_held(void **state)
{
    (void)state;
    vis_est_cfg_t cfg = {vis_points, OBJ, {160.0f, 160.0f, 160.0f, 160.0f}, 1e-3f};
    const float x0[4] = {0.0f, 0.0f, 0.5f, 0.0f};
    vis_est_f32_t est;
    cfg.k[2] = 2500.0f; /* k dt = 2.5: the Euler error loop diverges */
    assert_int_equal(vis_est_init_f32(&est, &cfg, x0), vis_err_param);
    cfg.k[2] = 160.0f;
    vis_est_cfg_t same = cfg;
    same.obj.p[1][0] = 0.0f; /* the two points coincide: one image */
    assert_int_equal(vis_est_init_f32(&est, &same, x0), vis_err_param);
    /* behind: an estimate at z = -0.1 has no image; held, counted, x unchanged */
    const float xb[4] = {0.0f, 0.0f, -0.1f, 0.0f};
    assert_int_equal(vis_est_init_f32(&est, &cfg, xb), vis_ok);
    const float s[4] = {0.1f, 0.1f, 0.2f, 0.1f};
    assert_int_equal(vis_est_step_f32(&est, s), vis_err_behind);
    assert_int_equal(est.held, 1u);
    assert_true(fabsf(est.x[2] - -0.1f) <= 0.0f);
    const float bad[4] = {NAN, 0.0f, 0.0f, 0.0f};
    assert_int_equal(vis_est_step_f32(&est, bad), vis_err_input);
    assert_int_equal(est.held, 2u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_features_and_interaction),
        cmocka_unit_test(test_estimator_10_4_and_10_5),
        cmocka_unit_test(test_refusals_and_held),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
