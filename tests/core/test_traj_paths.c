/* Operational-space paths of firmware/core/traj.h: the straight segment (Problem 4.7) and the
 * circular arc (Problem 4.8) with a trapezoidal path coordinate, and the tagged union
 * traj_gen_f32_t. References: the manual's printed path p(s) of 4.8 and its derivatives worked by
 * hand, the trapezoid of eq. (4.8) written out in double here (s(t) from t_c = t_f - L / sd_c), and
 * the numerical continuity check of tests/common/traj_check.h (bound derived there). A path with a
 * trapezoidal s(t) is C^1: p and pd are continuous, pdd steps where sdd does (t_c, t_f - t_c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "firmware/core/traj.h"
#include "tests/common/traj_check.h"

/* eq. (4.8) in double: s, sd, sdd at t for 0 -> L in t_f with cruise speed v (v t_f > L). */
static void trap_ref(double L, double t_f, double v, double t, double out[3])
{
    const double t_c = t_f - L / v;
    const double a = v / t_c;
    const double tt = fmin(fmax(t, 0.0), t_f);
    if (tt <= t_c) {
        out[0] = 0.5 * a * tt * tt;
        out[1] = a * tt;
        out[2] = (t < 0.0) ? 0.0 : a;
    } else if (tt <= t_f - t_c) {
        out[0] = v * (tt - 0.5 * t_c);
        out[1] = v;
        out[2] = 0.0;
    } else {
        out[0] = L - 0.5 * a * (t_f - tt) * (t_f - tt);
        out[1] = a * (t_f - tt);
        out[2] = (t > t_f) ? 0.0 : -a;
    }
}

/* One Cartesian coordinate of a path, for traj_check_knot. */
typedef struct {
    const void *path;
    int is_arc;
    int axis;
} coord_t;

static void eval_coord(const void *ctx, float t, double out[3])
{
    const coord_t *c = (const coord_t *)ctx;
    traj_cart_f32_t p;
    if (c->is_arc) {
        traj_arc_f32_eval((const traj_arc_f32_t *)c->path, t, &p);
    } else {
        traj_line_f32_eval((const traj_line_f32_t *)c->path, t, &p);
    }
    out[0] = (double)p.p_m[c->axis];
    out[1] = (double)p.pd_m_s[c->axis];
    out[2] = (double)p.pdd_m_s2[c->axis];
}

/* Problem 4.7: sd_c = 1 (Solution 4.7); the end points and the duration are not printed. Chosen:
 * p_i = [1.5 0 0], p_f = [0.5 1 0] m (inside the two-link arm's reach of 2 m, a diagonal so both x
 * and y move as in Fig. S4.6), t_f = 2 s: L = sqrt 2, feasible (L / t_f = 0.707 < 1 <= 2 L / t_f),
 * t_c = 2 - sqrt 2 = 0.586 s. Samples every 1/64 s against p_i + s(t) u, pd = sd u, pdd = sdd u
 * with s from trap_ref and u = [-1 1 0] / sqrt 2: bound 2e-6 (float: the trapezoid's few
 * rounding steps on s <= 1.42 and one multiply-add per component, ulp(1.5) = 1.2e-7; t is exact).
 * Away from the corners the speed |pd| equals sd and never exceeds sd_c. */
static void test_line_problem_4_7(void **state)
{
    (void)state;
    const float pi[3] = {1.5f, 0.0f, 0.0f};
    const float pf[3] = {0.5f, 1.0f, 0.0f};
    traj_line_f32_t l;
    assert_int_equal(traj_line_f32_init(&l, pi, pf, 2.0f, 1.0f), traj_status_ok);
    const double L = sqrt(2.0);
    const double u[3] = {-1.0 / L, 1.0 / L, 0.0};
    traj_check_near((double)l.s.t_c_s, 2.0 - L, 1e-6, "t_c = t_f - L / sd_c");
    for (int i = -16; i <= 160; i++) {
        const double t = i / 64.0;
        double s[3];
        traj_cart_f32_t p;
        trap_ref(L, 2.0, 1.0, t, s);
        traj_line_f32_eval(&l, (float)t, &p);
        double speed = 0.0;
        for (int k = 0; k < 3; k++) {
            traj_check_near((double)p.p_m[k], (double)pi[k] + s[0] * u[k], 2e-6, "p");
            traj_check_near((double)p.pd_m_s[k], s[1] * u[k], 2e-6, "pd");
            traj_check_near((double)p.pdd_m_s2[k], s[2] * u[k], 2e-6, "pdd");
            speed += (double)p.pd_m_s[k] * (double)p.pd_m_s[k];
        }
        assert_true(sqrt(speed) <= 1.0 + 2e-6);
    }
    traj_cart_f32_t mid;
    traj_line_f32_eval(&l, 1.0f, &mid);
    traj_check_near(hypot((double)mid.pd_m_s[0], (double)mid.pd_m_s[1]), 1.0, 2e-6, "cruise 1");
    traj_cart_f32_t end;
    traj_line_f32_eval(&l, 3.0f, &end);
    for (int k = 0; k < 3; k++) {
        traj_check_near((double)end.p_m[k], (double)pf[k], 2e-6, "p_f");
        traj_check_near((double)end.pd_m_s[k], 0.0, 0.0, "at rest after t_f");
    }
    /* C^1 at the start, the two corners and the end, per coordinate: |pd| <= 1, |pdd| <= 1/t_c
     * = 1.71 (m[1] of the check of pd against p). */
    const float at[4] = {0.0f, (float)(2.0 - L), (float)L, 2.0f};
    const double m[3] = {1.0, 1.0 / (2.0 - L), 0.0};
    const double e[2] = {1e-6, 1e-6};
    for (int k = 0; k < 2; k++) {
        const coord_t c = {&l, 0, k};
        for (int i = 0; i < 4; i++) {
            assert_true(traj_check_knot(eval_coord, &c, at[i], 1, m, e) <= 1.0);
        }
    }
    assert_int_equal(traj_line_f32_init(&l, pi, pf, 2.0f, 0.5f), traj_status_infeasible);
    assert_int_equal(traj_line_f32_init(&l, pi, pf, 2.0f, 2.0f), traj_status_infeasible);
    assert_int_equal(traj_line_f32_init(&l, pi, pf, 0.0f, 1.0f), traj_status_bad_arg);
    assert_int_equal(traj_line_f32_init(&l, NULL, pf, 2.0f, 1.0f), traj_status_bad_arg);
    /* p_f = p_i: at rest at p_i, any time */
    assert_int_equal(traj_line_f32_init(&l, pi, pi, 2.0f, 1.0f), traj_status_ok);
    traj_line_f32_eval(&l, 1.0f, &mid);
    traj_check_near((double)mid.p_m[0], 1.5, 0.0, "p_f = p_i");
    traj_check_near((double)mid.pd_m_s[0], 0.0, 0.0, "p_f = p_i: at rest");
}

/* Problem 4.8: x' = y, y' = -z (z' = -x), Solution 4.8's path p(s) = [0, 0.5 cos 2s,
 * 1 - 0.5 sin 2s] (centre [0 0 1], radius 0.5), half a circle in t_f = 2 with sd_c = 1:
 * s_f = pi/2 (printed). Derived: t_c = 2 - pi/2 = 0.4292 s, sdd_c = 1 / t_c = 2.330 m/s^2. The
 * reference differentiates the printed p(s) by hand: dp/ds = [0, -sin 2s, -cos 2s], d2p/ds2 =
 * [0, -2 cos 2s, 2 sin 2s]; pd = dp/ds sd, pdd = dp/ds sdd + d2p/ds2 sd^2, with s(t) from
 * trap_ref. Bounds: p and pd 2e-6, pdd 1e-5 (sinf/cosf within 2 ulp of arguments <= pi, times
 * magnitudes <= 1 for p, pd and <= 2.33 + 2 for pdd; the float s adds ulp(pi/2) * 2 = 2.4e-7 to
 * the angle 2s). */
static void test_arc_problem_4_8(void **state)
{
    (void)state;
    const float c[3] = {0.0f, 0.0f, 1.0f};
    const float x[3] = {0.0f, 1.0f, 0.0f};
    const float y[3] = {0.0f, 0.0f, -1.0f};
    traj_arc_f32_t a;
    assert_int_equal(traj_arc_f32_init(&a, c, x, y, 0.5f, (float)M_PI, 2.0f, 1.0f), traj_status_ok);
    traj_check_near((double)a.s.q_f_rad, M_PI / 2.0, 2e-7, "Solution 4.8 s_f = pi/2");
    traj_check_near((double)a.s.t_c_s, 2.0 - M_PI / 2.0, 1e-6, "t_c");
    traj_check_near((double)a.s.qdd_c_rad_s2, 1.0 / (2.0 - M_PI / 2.0), 1e-5, "sdd_c");
    for (int i = -16; i <= 160; i++) {
        const double t = i / 64.0;
        double s[3];
        traj_cart_f32_t p;
        trap_ref(M_PI / 2.0, 2.0, 1.0, t, s);
        traj_arc_f32_eval(&a, (float)t, &p);
        const double c2 = cos(2.0 * s[0]);
        const double s2 = sin(2.0 * s[0]);
        const double pw[3] = {0.0, 0.5 * c2, 1.0 - 0.5 * s2};
        const double dp[3] = {0.0, -s2, -c2};
        const double ddp[3] = {0.0, -2.0 * c2, 2.0 * s2};
        for (int k = 0; k < 3; k++) {
            traj_check_near((double)p.p_m[k], pw[k], 2e-6, "Solution 4.8 p(s)");
            traj_check_near((double)p.pd_m_s[k], dp[k] * s[1], 2e-6, "pd");
            traj_check_near((double)p.pdd_m_s2[k], dp[k] * s[2] + ddp[k] * s[1] * s[1], 1e-5,
                            "pdd");
        }
        /* Clockwise about x (Solution 4.8): ((p - c) x pd) . x = (p_y - c_y) pd_z - (p_z - c_z)
         * pd_y = -0.5 sd <= 0 (in double from the samples: 2e-6 slack). */
        const double turn = ((double)p.p_m[1] - 0.0) * (double)p.pd_m_s[2] -
                            ((double)p.p_m[2] - 1.0) * (double)p.pd_m_s[1];
        traj_check_near(turn, -0.5 * s[1], 4e-6, "clockwise about x");
    }
    /* Derived points: start [0 0.5 1], s = pi/4 (t = 1, mid-cruise) [0 0 0.5], end [0 -0.5 1];
     * in cruise the tip speed is 1 and the acceleration is centripetal, sd^2 / rho = 2. */
    const double want[3][3] = {{0.0, 0.5, 1.0}, {0.0, 0.0, 0.5}, {0.0, -0.5, 1.0}};
    const float tw[3] = {0.0f, 1.0f, 2.0f};
    for (int j = 0; j < 3; j++) {
        traj_cart_f32_t p;
        traj_arc_f32_eval(&a, tw[j], &p);
        for (int k = 0; k < 3; k++) {
            traj_check_near((double)p.p_m[k], want[j][k], 2e-6, "derived point");
        }
        if (j == 1) {
            traj_check_near(hypot((double)p.pd_m_s[1], (double)p.pd_m_s[2]), 1.0, 2e-6, "speed");
            traj_check_near(hypot((double)p.pdd_m_s2[1], (double)p.pdd_m_s2[2]), 2.0, 1e-5,
                            "centripetal acceleration");
        }
    }
    /* C^1 at the start, the corners and the end, per coordinate: |pd| <= 1, |pdd| <= sdd_c +
     * sd_c^2 / rho = 2.33 + 2. */
    const float at[4] = {0.0f, (float)(2.0 - M_PI / 2.0), (float)(M_PI / 2.0), 2.0f};
    const double m[3] = {1.0, 4.34, 0.0};
    const double e[2] = {2e-6, 2e-6};
    for (int k = 1; k < 3; k++) {
        const coord_t cc = {&a, 1, k};
        for (int i = 0; i < 4; i++) {
            assert_true(traj_check_knot(eval_coord, &cc, at[i], 1, m, e) <= 1.0);
        }
    }
    /* refusals: axes not unit or not orthogonal, radius, span, infeasible cruise speed */
    const float x2[3] = {0.0f, 2.0f, 0.0f};
    const float y2[3] = {0.0f, 0.6f, 0.8f};
    assert_int_equal(traj_arc_f32_init(&a, c, x2, y, 0.5f, 1.0f, 2.0f, 1.0f), traj_status_bad_arg);
    assert_int_equal(traj_arc_f32_init(&a, c, x, y2, 0.5f, 1.0f, 2.0f, 1.0f), traj_status_bad_arg);
    assert_int_equal(traj_arc_f32_init(&a, c, x, y, 0.0f, 1.0f, 2.0f, 1.0f), traj_status_bad_arg);
    assert_int_equal(traj_arc_f32_init(&a, c, x, y, 0.5f, 7.0f, 2.0f, 1.0f), traj_status_bad_arg);
    assert_int_equal(traj_arc_f32_init(&a, c, x, y, 0.5f, -1.0f, 2.0f, 1.0f), traj_status_bad_arg);
    assert_int_equal(traj_arc_f32_init(&a, c, x, y, 0.5f, (float)M_PI, 2.0f, 0.5f),
                     traj_status_infeasible);
}

/* The arc in the arm's plane (traj_arc_f32_init_xy): centre [1 0.5], radius 0.4, from the angle
 * pi/2 turning by +pi/2 (counter-clockwise) or -pi/2 (clockwise), t_f = 1.5, sd_c = 0.5 (L = 0.2 pi
 * = 0.628: 0.419 < 0.5 <= 0.838). By hand: start [1, 0.9], end [0.6, 0.5] (CCW) or [1.4, 0.5] (CW);
 * the initial direction of motion is -x (CCW) or +x (CW); z and its derivatives stay 0; every
 * sample lies on the circle, and the acceleration's radial component is -sd^2 / rho (bounds 2e-6
 * and 1e-5 as for 4.8). */
static void test_arc_xy(void **state)
{
    (void)state;
    const double cx = 1.0;
    const double cy = 0.5;
    const double end_x[2] = {0.6, 1.4};
    const float span[2] = {(float)(M_PI / 2.0), (float)(-M_PI / 2.0)};
    for (int d = 0; d < 2; d++) {
        traj_arc_f32_t a;
        assert_int_equal(traj_arc_f32_init_xy(&a, 1.0f, 0.5f, 0.4f, (float)(M_PI / 2.0), span[d],
                                              1.5f, 0.5f),
                         traj_status_ok);
        traj_cart_f32_t p;
        traj_arc_f32_eval(&a, 0.0f, &p);
        traj_check_near((double)p.p_m[0], 1.0, 2e-6, "start x");
        traj_check_near((double)p.p_m[1], 0.9, 2e-6, "start y");
        traj_arc_f32_eval(&a, 0.2f, &p);
        assert_true(d == 0 ? p.pd_m_s[0] < 0.0f : p.pd_m_s[0] > 0.0f);
        traj_arc_f32_eval(&a, 1.5f, &p);
        traj_check_near((double)p.p_m[0], end_x[d], 2e-6, "end x");
        traj_check_near((double)p.p_m[1], 0.5, 2e-6, "end y");
        for (int i = 0; i <= 48; i++) {
            const double t = i / 32.0;
            double s[3];
            trap_ref(0.2 * M_PI, 1.5, 0.5, t, s);
            traj_arc_f32_eval(&a, (float)t, &p);
            const double rx = (double)p.p_m[0] - cx;
            const double ry = (double)p.p_m[1] - cy;
            traj_check_near(hypot(rx, ry), 0.4, 2e-6, "on the circle");
            traj_check_near(hypot((double)p.pd_m_s[0], (double)p.pd_m_s[1]), s[1], 2e-6, "speed");
            const double radial = ((double)p.pdd_m_s2[0] * rx + (double)p.pdd_m_s2[1] * ry) / 0.4;
            traj_check_near(radial, -s[1] * s[1] / 0.4, 1e-5, "centripetal");
            traj_check_near((double)(fabsf(p.p_m[2]) + fabsf(p.pd_m_s[2]) + fabsf(p.pdd_m_s2[2])),
                            0.0, 0.0, "z = 0");
        }
    }
    traj_arc_f32_t a;
    assert_int_equal(traj_arc_f32_init_xy(&a, 1.0f, 0.5f, 0.4f, 0.0f, 0.0f, 1.5f, 0.5f),
                     traj_status_bad_arg);
}

/* traj_gen_f32_t: names and kinds round-trip, dims, and the union's eval is the kind's own eval
 * bit for bit (the same function is called: bound 0). */
static void test_gen_dispatch(void **state)
{
    (void)state;
    for (unsigned k = 0u; k < (unsigned)traj_kind_count; k++) {
        traj_kind_t got = traj_kind_count;
        const char *name = traj_kind_name((traj_kind_t)k);
        assert_non_null(name);
        assert_int_equal(traj_kind_from_name(name, &got), traj_status_ok);
        assert_int_equal(got, k);
        assert_int_equal(traj_kind_dim((traj_kind_t)k),
                         (k == traj_kind_line || k == traj_kind_arc) ? 3u : 1u);
    }
    traj_kind_t kind = traj_kind_arc;
    assert_int_equal(traj_kind_from_name("Arc", &kind), traj_status_bad_arg);
    assert_int_equal(traj_kind_from_name("arcs", &kind), traj_status_bad_arg);
    assert_int_equal(traj_kind_from_name("", &kind), traj_status_bad_arg);
    assert_int_equal(traj_kind_from_name(NULL, &kind), traj_status_bad_arg);
    assert_int_equal(kind, traj_kind_arc);
    assert_null(traj_kind_name(traj_kind_count));
    assert_int_equal(traj_kind_dim(traj_kind_count), 0u);

    traj_gen_f32_t g;
    traj_point_f32_t out[TRAJ_GEN_MAX_DIM];
    assert_int_equal(traj_cosine_f32_init(&g.u.cosine, 0.0f, 3.0f, 2.0f), traj_status_ok);
    g.kind = traj_kind_cosine;
    traj_gen_f32_eval(&g, 0.7f, out);
    const traj_point_f32_t direct = traj_cosine_f32_eval(&g.u.cosine, 0.7f);
    traj_check_near((double)out[0].q_rad, (double)direct.q_rad, 0.0, "gen cosine");
    traj_check_near((double)out[0].qdd_rad_s2, (double)direct.qdd_rad_s2, 0.0, "gen cosine");
    const float c[3] = {0.0f, 0.0f, 1.0f};
    const float x[3] = {0.0f, 1.0f, 0.0f};
    const float y[3] = {0.0f, 0.0f, -1.0f};
    assert_int_equal(traj_arc_f32_init(&g.u.arc, c, x, y, 0.5f, (float)M_PI, 2.0f, 1.0f),
                     traj_status_ok);
    g.kind = traj_kind_arc;
    traj_gen_f32_eval(&g, 0.3f, out);
    traj_cart_f32_t p;
    traj_arc_f32_eval(&g.u.arc, 0.3f, &p);
    for (int k = 0; k < 3; k++) {
        traj_check_near((double)out[k].q_rad, (double)p.p_m[k], 0.0, "gen arc p");
        traj_check_near((double)out[k].qd_rad_s, (double)p.pd_m_s[k], 0.0, "gen arc pd");
        traj_check_near((double)out[k].qdd_rad_s2, (double)p.pdd_m_s2[k], 0.0, "gen arc pdd");
    }
    /* a kind out of range writes nothing */
    g.kind = traj_kind_count;
    out[0].q_rad = 42.0f;
    traj_gen_f32_eval(&g, 0.3f, out);
    traj_check_near((double)out[0].q_rad, 42.0, 0.0, "out untouched");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_line_problem_4_7),
        cmocka_unit_test(test_arc_problem_4_8),
        cmocka_unit_test(test_arc_xy),
        cmocka_unit_test(test_gen_dispatch),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
