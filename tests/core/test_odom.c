/* Differential-drive kinematics and odometry (firmware/core/odom.h), Problems 11.9 and 11.17.
 * References are closed forms evaluated in double: the circle traced by constant (v, w), the
 * straight line for w = 0, and the wheel formulas of Problem 11.9. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "firmware/core/fixq.h"
#include "firmware/core/odom.h"

static void assert_near(double got, double want, double bound)
{
    if (!(fabs(got - want) <= bound)) {
        fail_msg("got %.9g want %.9g (bound %.3g)", got, want, bound);
    }
}

/* Problem 11.9 with r = 0.1 m, d = 0.5 m: w_l = 2, w_r = 4 rad/s give v = 0.3 m/s, w = 0.4 rad/s,
 * and the inverse returns the wheel speeds. Bound 1e-6: float rounding of a few flops. */
static void test_wheels_problem_11_9(void **state)
{
    (void)state;
    float v = 0.0f, w = 0.0f, wl = 0.0f, wr = 0.0f;
    odom_unicycle_from_wheels_f32(0.1f, 0.5f, 2.0f, 4.0f, &v, &w);
    assert_near((double)v, 0.3, 1e-6);
    assert_near((double)w, 0.4, 1e-6);
    odom_wheels_from_unicycle_f32(0.1f, 0.5f, v, w, &wl, &wr);
    assert_near((double)wl, 2.0, 1e-5);
    assert_near((double)wr, 4.0, 1e-5);
    /* Pure rotation: w_l = -w_r -> v = 0. */
    odom_unicycle_from_wheels_f32(0.1f, 0.5f, -3.0f, 3.0f, &v, &w);
    assert_near((double)v, 0.0, 0.0);
    assert_near((double)w, 1.2, 1e-6);
}

/* Exact pose on the circle for constant (v, w) from pose p0 after time t (double). */
static void circle(double x0, double y0, double th0, double v, double w, double t, double *x,
                   double *y, double *th)
{
    const double R = v / w;
    *th = th0 + w * t;
    *x = x0 + R * (sin(*th) - sin(th0));
    *y = y0 - R * (cos(*th) - cos(th0));
}

/* Exact integration reproduces the arc: 2000 steps of T_s = 0.01 s (v = 1 m/s, w = 0.5 rad/s:
 * 1.6 turns around a 2 m circle). The only error is float rounding, accumulated over the steps:
 * per step about 2 ulp of the coordinates (add) plus ~4 ulp of the 0.01 m increment (sinc, cos,
 * multiply), and the rounding of the unwrapped theta (up to 10.4 rad, ulp 9.5e-7) which moves the
 * point along the 2 m radius; bound (k + 1) * 3 ulp(4 m) = (k + 1) * 1.4e-6 m covers both
 * (measured worst: 0.43 of it), i.e. "rounding only". Euler at the same step is > 10 times worse
 * (measured 23x; asserted, so the bound is not vacuous). */
static void test_exact_arc(void **state)
{
    (void)state;
    const double v = 1.0, w = 0.5, ts = 0.01;
    odom_pose_f32_t p = {0.3f, -0.2f, 0.4f};
    odom_pose_f32_t pe = p;
    const double x0 = (double)p.x_m, y0 = (double)p.y_m, th0 = (double)p.theta_rad;
    const double ulp4 = ldexp(1.0, 2 - 23);
    double worst_ratio = 0.0;
    for (int k = 1; k <= 2000; k++) {
        p = odom_integrate_f32(p, (float)v, (float)w, (float)ts, odom_method_exact);
        pe = odom_integrate_f32(pe, (float)v, (float)w, (float)ts, odom_method_euler);
        double x, y, th;
        circle(x0, y0, th0, v, w, k * ts, &x, &y, &th);
        const double err = fmax(fabs((double)p.x_m - x), fabs((double)p.y_m - y));
        worst_ratio = fmax(worst_ratio, err / ((k + 1) * ulp4));
        if (!(err <= (k + 1) * 3.0 * ulp4)) {
            fail_msg("k=%d err=%.3g", k, err);
        }
        assert_near((double)p.theta_rad, th, (k + 1) * ulp4);
        if (k == 2000) {
            const double err_e = fmax(fabs((double)pe.x_m - x), fabs((double)pe.y_m - y));
            print_message("arc after 2000 steps: exact %.3g m, Euler %.3g m; worst exact/(k ulp) %.3g\n",
                          err, err_e, worst_ratio);
            assert_true(err_e > 10.0 * err);
        }
    }
}

/* Order of accuracy: integrate v = 1, w = 2 over 2 s with T_s = 0.2, 0.1, 0.05, 0.025 and compare
 * the end point with the circle. Least-squares slope of log(err) vs log(T_s): Euler 1, RK2 2
 * (global orders). Bounds +-0.1 on the slope: the leading error term dominates by > 10x at these
 * steps (the next term is O(w T_s) = 0.05 .. 0.4 relative for Euler, similar for RK2), and float
 * rounding (< 1e-5) is < 2% of the smallest RK2 error (~1e-3). Each halving ratio is also bounded:
 * Euler [1.7, 2.3], RK2 [3.4, 4.6]. */
static double end_error(odom_method_t m, double ts)
{
    const double v = 1.0, w = 2.0, T = 2.0;
    const int n = (int)lround(T / ts);
    odom_pose_f32_t p = {0.0f, 0.0f, 0.0f};
    for (int k = 0; k < n; k++) {
        p = odom_integrate_f32(p, (float)v, (float)w, (float)ts, m);
    }
    double x, y, th;
    circle(0.0, 0.0, 0.0, v, w, T, &x, &y, &th);
    return hypot((double)p.x_m - x, (double)p.y_m - y);
}

static void check_order(odom_method_t m, double order, double rlo, double rhi)
{
    const double ts[4] = {0.2, 0.1, 0.05, 0.025};
    double lx[4], ly[4];
    for (int i = 0; i < 4; i++) {
        const double e = end_error(m, ts[i]);
        lx[i] = log(ts[i]);
        ly[i] = log(e);
        if (i > 0) {
            const double r = exp(ly[i - 1] - ly[i]);
            print_message("method %d: Ts %.3g err %.3g ratio %.3f\n", (int)m, ts[i], e, r);
            assert_true(r >= rlo && r <= rhi);
        }
    }
    double mx = 0.0, my = 0.0;
    for (int i = 0; i < 4; i++) {
        mx += lx[i] / 4.0;
        my += ly[i] / 4.0;
    }
    double sxy = 0.0, sxx = 0.0;
    for (int i = 0; i < 4; i++) {
        sxy += (lx[i] - mx) * (ly[i] - my);
        sxx += (lx[i] - mx) * (lx[i] - mx);
    }
    const double slope = sxy / sxx;
    print_message("method %d: fitted order %.3f\n", (int)m, slope);
    print_message("measured: 11.17.order_%s = %.3f\n", m == odom_method_euler ? "euler" : "rk2",
                  slope);
    assert_near(slope, order, 0.1);
}

static void test_euler_rk2_order(void **state)
{
    (void)state;
    check_order(odom_method_euler, 1.0, 1.7, 2.3);
    check_order(odom_method_rk2, 2.0, 3.4, 4.6);
    /* And exact has no discretization error at all: 0.2 s steps land on the circle to rounding
     * (1e-5 m: 10 steps of float rounding, with margin). */
    assert_true(end_error(odom_method_exact, 0.2) <= 1e-5);
}

/* w -> 0: w = 0 exactly, denormal-small, tiny and just around the series switch |w T_s / 2| = 0.05.
 * The result is finite and equals the straight line x + v T cos(th) (w = 0) to float rounding
 * (2 ulp of the coordinate); across the switch the update is continuous to 2e-7 relative. */
static void test_straight_line_limit(void **state)
{
    (void)state;
    const odom_pose_f32_t p0 = {1.0f, 2.0f, 0.7f};
    const float ws[] = {0.0f, 1e-30f, -1e-20f, 1e-9f, -1e-6f};
    for (unsigned i = 0u; i < sizeof ws / sizeof ws[0]; i++) {
        for (int m = 0; m < 3; m++) {
            const odom_pose_f32_t p = odom_integrate_f32(p0, 0.5f, ws[i], 0.1f, (odom_method_t)m);
            assert_true(isfinite(p.x_m) && isfinite(p.y_m) && isfinite(p.theta_rad));
            assert_near((double)p.x_m, 1.0 + 0.05 * cos(0.7), 2.0 * ldexp(1.0, 1 - 23));
            assert_near((double)p.y_m, 2.0 + 0.05 * sin(0.7), 2.0 * ldexp(1.0, 1 - 23));
        }
    }
    /* Series/closed-form switch at |dth/2| = 0.05: dth = 0.1 -+ 1e-6 (x dth/2 on both sides). */
    const odom_pose_f32_t a = odom_increment_f32(p0, 1.0f, 0.1f - 1e-6f, odom_method_exact);
    const odom_pose_f32_t b = odom_increment_f32(p0, 1.0f, 0.1f + 1e-6f, odom_method_exact);
    double x, y, th;
    circle(1.0, 2.0, (double)0.7f, 1.0, 0.1, 1.0, &x, &y, &th);
    assert_near((double)a.x_m, x, 1e-6); /* 1e-6: 1e-6 rad change in dth plus rounding */
    assert_near((double)b.x_m, x, 1e-6);
    assert_near((double)a.y_m, y, 1e-6);
    assert_near((double)b.y_m, y, 1e-6);
}

/* The encoder-fed blocks on a constant-speed arc with integer counts per step (left 3, right 5
 * counts per 1 ms, both counters starting just below 2^32 so they wrap): the exact method gives the
 * circle. cfg: r = 0.05 m, d = 0.3 m, 1000 counts/rev -> ds = 4 pi r / 1000 per step,
 * dth = 2 pi r 2 / (1000 d) per step.
 * Bounds after 20000 steps (v = 0.628 m/s, 12.6 m travelled, 2.8 turns):
 *  float: 20000 steps of float rounding of the coordinates (|x| < 2 m: ulp 1.2e-7, ~2 ulp per step
 *         worst case) = 5e-3 m; in practice it is a random walk (printed);
 *  Q16.16: heading rounded to Q16.16 (<= 7.6e-6 rad) times the 12.6 m path = 9.6e-5 m, plus 0.5 LSB
 *          output (7.6e-6 m) and the Q17.47 accumulation (negligible): 1.1e-4 m; theta 1 LSB. */
static void test_blocks_on_arc(void **state)
{
    (void)state;
    const odom_cfg_t cfg = {0.05f, 0.3f, 1000u, odom_method_exact};
    odom_f32_t f;
    odom_q16_16_t q;
    assert_int_equal(odom_f32_init(&f, &cfg), odom_status_ok);
    assert_int_equal(odom_q16_16_init(&q, &cfg), odom_status_ok);
    const double r = (double)cfg.wheel_radius_m, d = (double)cfg.track_m;
    const double dphi = 2.0 * M_PI / 1000.0;
    const double v = r * (5.0 + 3.0) * dphi / 2.0 / 1e-3;
    const double w = r * (5.0 - 3.0) * dphi / d / 1e-3;
    uint32_t cl = 0xFFFFF000u, cr = 0xFFFFE000u;
    (void)odom_f32_step(&f, cl, cr);
    (void)odom_q16_16_step(&q, cl, cr);
    double worst_f = 0.0, worst_q = 0.0;
    for (int k = 1; k <= 20000; k++) {
        cl += 3u;
        cr += 5u;
        const odom_pose_f32_t pf = odom_f32_step(&f, cl, cr);
        const odom_pose_q16_16_t pq = odom_q16_16_step(&q, cl, cr);
        double x, y, th;
        circle(0.0, 0.0, 0.0, v, w, k * 1e-3, &x, &y, &th);
        const double ef = fmax(fabs((double)pf.x_m - x), fabs((double)pf.y_m - y));
        const double eq = fmax(fabs((double)q16_16_to_f32(pq.x_m_q16_16) - x),
                               fabs((double)q16_16_to_f32(pq.y_m_q16_16) - y));
        worst_f = fmax(worst_f, ef);
        worst_q = fmax(worst_q, eq);
        const double thw = remainder(th, 2.0 * M_PI);
        const double dthq = remainder((double)q16_16_to_f32(pq.theta_rad_q16_16) - thw, 2.0 * M_PI);
        if (!(fabs(dthq) <= ldexp(1.0, -16))) {
            fail_msg("k=%d theta q16 off by %.3g", k, dthq);
        }
        if (!(ef <= 5e-3) || !(eq <= 1.1e-4)) {
            fail_msg("k=%d float err %.3g q16 err %.3g", k, ef, eq);
        }
    }
    assert_true(cl < 0xFFFFF000u && cr < 0xFFFFE000u); /* both counters wrapped */
    assert_int_equal(q.err.sat, 0u);
    print_message("arc blocks: worst float %.3g m, Q16.16 %.3g m\n", worst_f, worst_q);
}

/* Q16.16 twin, all three methods vs the float block on a wiggly path (varying counts per step,
 * including a reversing wheel), 5000 steps, ~5 m: |q16 - f32| <= 2e-4 m. Budget: Q16.16 heading
 * rounding 7.6e-6 rad x 5 m = 3.8e-5 m (worst case, systematic); float coordinate rounding as a
 * random walk sqrt(5000) x 2 ulp(2 m) = 3.4e-5 m; sum 7.2e-5, bound ~3x that (measured 1.9e-5). */
static void test_fixed_vs_float_methods(void **state)
{
    (void)state;
    for (int m = 0; m < 3; m++) {
        const odom_cfg_t cfg = {0.05f, 0.3f, 4096u, (odom_method_t)m};
        odom_f32_t f;
        odom_q16_16_t q;
        assert_int_equal(odom_f32_init(&f, &cfg), odom_status_ok);
        assert_int_equal(odom_q16_16_init(&q, &cfg), odom_status_ok);
        const odom_pose_f32_t p0 = {0.5f, -1.0f, 3.0f};
        const odom_pose_q16_16_t q0 = {q16_16_from_f32(0.5f), q16_16_from_f32(-1.0f),
                                       q16_16_from_f32(3.0f)};
        odom_f32_reset(&f, p0);
        odom_q16_16_reset(&q, q0);
        uint32_t cl = 100u, cr = 0u;
        double worst = 0.0;
        for (int k = 0; k < 5000; k++) {
            cl += (uint32_t)(int32_t)lround(12.0 * sin(k * 0.003));
            cr += (uint32_t)(int32_t)lround(10.0 + 8.0 * cos(k * 0.005));
            const odom_pose_f32_t pf = odom_f32_step(&f, cl, cr);
            const odom_pose_q16_16_t pq = odom_q16_16_step(&q, cl, cr);
            worst = fmax(worst, fabs((double)q16_16_to_f32(pq.x_m_q16_16) - (double)pf.x_m));
            worst = fmax(worst, fabs((double)q16_16_to_f32(pq.y_m_q16_16) - (double)pf.y_m));
        }
        print_message("method %d: worst |q16 - f32| %.3g m\n", m, worst);
        assert_true(worst <= 2e-4);
    }
}

static void test_bad_cfg(void **state)
{
    (void)state;
    odom_f32_t f;
    odom_q16_16_t q;
    odom_cfg_t c = {0.05f, 0.3f, 1000u, odom_method_exact};
    c.track_m = 0.0f;
    assert_int_equal(odom_f32_init(&f, &c), odom_status_bad_cfg);
    c.track_m = 0.3f;
    c.counts_per_rev = 0u;
    assert_int_equal(odom_q16_16_init(&q, &c), odom_status_bad_cfg);
    c.counts_per_rev = 1000u;
    c.wheel_radius_m = NAN;
    assert_int_equal(odom_f32_init(&f, &c), odom_status_bad_cfg);
    c.wheel_radius_m = 0.05f;
    c.method = (odom_method_t)7;
    assert_int_equal(odom_f32_init(&f, &c), odom_status_bad_cfg);
    assert_int_equal(odom_f32_init(NULL, &c), odom_status_bad_cfg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wheels_problem_11_9),
        cmocka_unit_test(test_exact_arc),
        cmocka_unit_test(test_euler_rk2_order),
        cmocka_unit_test(test_straight_line_limit),
        cmocka_unit_test(test_blocks_on_arc),
        cmocka_unit_test(test_fixed_vs_float_methods),
        cmocka_unit_test(test_bad_cfg),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
