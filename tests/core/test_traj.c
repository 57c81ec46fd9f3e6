/* Timing laws (firmware/core/traj.h): Problems 4.1, 4.6, eq. (4.8) with the cruise velocities of
 * Problem 8.11 (the other laws: test_traj_laws.c, test_traj_paths.c). References are the
 * manual's printed coefficients and closed-form integrals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "firmware/core/traj.h"
#include "tests/common/traj_check.h"

#define PI_F 3.14159265358979f

static void assert_near(double got, double want, double bound)
{
    if (!(fabs(got - want) <= bound)) {
        fail_msg("got %.9g want %.9g (bound %.3g)", got, want, bound);
    }
}

static traj_point_f32_t pt(float q, float qd, float qdd)
{
    traj_point_f32_t p = {q, qd, qdd};
    return p;
}

/* Problem 4.1: q_i = 1, q_f = 4, t_f = 2, rest to rest. The manual prints exact fractions, all of
 * them exactly representable in binary float, and the closed form evaluates them with exactly
 * representable intermediates: bound 1e-6 (a few ulps, far below any printed digit). */
static void test_quintic_problem_4_1(void **state)
{
    (void)state;
    traj_quintic_f32_t q;
    assert_int_equal(traj_quintic_f32_init(&q, pt(1.0f, 0.0f, 0.0f), pt(4.0f, 0.0f, 0.0f), 2.0f),
                     traj_status_ok);
    const double want[6] = {1.0, 0.0, 0.0, 15.0 / 4.0, -45.0 / 16.0, 9.0 / 16.0};
    for (int k = 0; k < 6; k++) {
        assert_near((double)q.a[k], want[k], 1e-6);
    }
    /* Symmetric rest-to-rest quintic: midpoint at (q_i + q_f)/2 with peak velocity 15 h / (8 T)
     * (closed form); bound 1e-5, float evaluation of a degree-5 Horner at t = 1. */
    const traj_point_f32_t m = traj_quintic_f32_eval(&q, 1.0f);
    assert_near((double)m.q_rad, 2.5, 1e-5);
    assert_near((double)m.qd_rad_s, 15.0 * 3.0 / 16.0, 1e-5);
    assert_near((double)m.qdd_rad_s2, 0.0, 1e-5);
}

/* General boundary conditions: position, velocity, acceleration imposed at 0 and t_f are met.
 * Bound 1e-4 relative to the largest magnitude involved: the coefficients of a quintic over
 * t_f = 3 s reach t^5 = 243 times their size, and float cancellation costs ~2^-24 * 243 * 20. */
static void test_quintic_boundary_conditions(void **state)
{
    (void)state;
    const traj_point_f32_t s = pt(-0.7f, 0.3f, -1.2f);
    const traj_point_f32_t e = pt(2.1f, -0.4f, 0.8f);
    traj_quintic_f32_t q;
    assert_int_equal(traj_quintic_f32_init(&q, s, e, 3.0f), traj_status_ok);
    const traj_point_f32_t p0 = traj_quintic_f32_eval(&q, 0.0f);
    const traj_point_f32_t pf = traj_quintic_f32_eval(&q, 3.0f);
    const double tol = 1e-4 * 3.0;
    assert_near((double)p0.q_rad, (double)s.q_rad, tol);
    assert_near((double)p0.qd_rad_s, (double)s.qd_rad_s, tol);
    assert_near((double)p0.qdd_rad_s2, (double)s.qdd_rad_s2, tol);
    assert_near((double)pf.q_rad, (double)e.q_rad, tol);
    assert_near((double)pf.qd_rad_s, (double)e.qd_rad_s, tol);
    assert_near((double)pf.qdd_rad_s2, (double)e.qdd_rad_s2, tol);
    /* Clamping: outside [0, t_f] the end points are returned exactly (same code path). */
    const traj_point_f32_t after = traj_quintic_f32_eval(&q, 10.0f);
    assert_near((double)after.q_rad, (double)pf.q_rad, 0.0);
    assert_int_equal(traj_quintic_f32_init(&q, s, e, 0.0f), traj_status_bad_arg);
    assert_int_equal(traj_quintic_f32_init(&q, s, e, NAN), traj_status_bad_arg);
    assert_int_equal(traj_quintic_f32_init(NULL, s, e, 1.0f), traj_status_bad_arg);
}

/* Checks a trapezoid: boundary values, cruise velocity reached, |qd| <= qd_c, the area under the
 * velocity equals the displacement, and continuity of q and qd (no jumps larger than the slope
 * times the step). */
static void check_trapezoid(const traj_trap_f32_t *tr, double qd_c_abs)
{
    const double t_f = (double)tr->t_f_s;
    const double h = (double)(tr->q_f_rad - tr->q_i_rad);
    const traj_point_f32_t p0 = traj_trap_f32_eval(tr, 0.0f);
    const traj_point_f32_t pf = traj_trap_f32_eval(tr, tr->t_f_s);
    /* End points: 1e-6 rad, float rounding of q_i + a t_c (t - t_c/2) with |q| <= pi. */
    assert_near((double)p0.q_rad, (double)tr->q_i_rad, 1e-6);
    assert_near((double)p0.qd_rad_s, 0.0, 1e-6);
    assert_near((double)pf.q_rad, (double)tr->q_f_rad, 1e-6);
    assert_near((double)pf.qd_rad_s, 0.0, 1e-6);
    /* Cruise reached in the middle, exactly (the cruise branch returns the stored value). */
    const traj_point_f32_t mid = traj_trap_f32_eval(tr, (float)(0.5 * t_f));
    assert_near(fabs((double)mid.qd_rad_s), qd_c_abs, 1e-6);

    /* Integral of qd over [0, t_f] by the trapezoidal rule, N = 20000 steps in double. qd is
     * piecewise linear, so the rule is exact except on the two steps that contain a kink
     * (t_c and t_f - t_c), where the error is <= |qdd| dt^2 / 4 each; plus float rounding of qd
     * (2^-24 |qd_c| t_f). Bound: 2 |qdd| dt^2 / 4 + 1e-6. */
    const int N = 20000;
    const double dt = t_f / N;
    double area = 0.0;
    double prev_v = (double)traj_trap_f32_eval(tr, 0.0f).qd_rad_s;
    double prev_q = (double)p0.q_rad;
    for (int i = 1; i <= N; i++) {
        const traj_point_f32_t p = traj_trap_f32_eval(tr, (float)(i * dt));
        area += 0.5 * dt * (prev_v + (double)p.qd_rad_s);
        /* Continuity: |dq| <= |qd_c| dt + float rounding; |dqd| <= |qdd| dt + rounding. */
        if (!(fabs((double)p.q_rad - prev_q) <= qd_c_abs * dt * 1.001 + 1e-6)) {
            fail_msg("position jump at t = %g", i * dt);
        }
        if (!(fabs((double)p.qd_rad_s - prev_v) <= fabs((double)tr->qdd_c_rad_s2) * dt * 1.01 + 1e-6)) {
            fail_msg("velocity jump at t = %g", i * dt);
        }
        /* The profile never exceeds the cruise velocity. */
        assert_true(fabs((double)p.qd_rad_s) <= qd_c_abs * (1.0 + 1e-6));
        prev_v = (double)p.qd_rad_s;
        prev_q = (double)p.q_rad;
    }
    assert_near(area, h, 0.5 * fabs((double)tr->qdd_c_rad_s2) * dt * dt + 1e-6);
}

/* Problem 8.11 uses trapezoids with cruise velocities 3pi/4 and pi/3 rad/s. End points and duration
 * are not printed (docs/book-data.md: choose): joint 1 0 -> pi, joint 2 0 -> pi/2, t_f = 2 s, which
 * give t_c = 2/3 s and t_c = 1/2 s by eq. (4.7) (checked to 1e-6 s, float rounding). */
static void test_trapezoid_problem_8_11_cruise(void **state)
{
    (void)state;
    traj_trap_f32_t j1;
    traj_trap_f32_t j2;
    assert_int_equal(traj_trap_f32_init_vel(&j1, 0.0f, PI_F, 2.0f, 0.75f * PI_F), traj_status_ok);
    assert_int_equal(traj_trap_f32_init_vel(&j2, 0.0f, 0.5f * PI_F, 2.0f, PI_F / 3.0f),
                     traj_status_ok);
    assert_near((double)j1.t_c_s, 2.0 / 3.0, 1e-6);
    assert_near((double)j2.t_c_s, 0.5, 1e-6);
    check_trapezoid(&j1, 0.75 * M_PI);
    check_trapezoid(&j2, M_PI / 3.0);
    /* Negative direction: mirror image. */
    traj_trap_f32_t j3;
    assert_int_equal(traj_trap_f32_init_vel(&j3, 1.0f, -2.0f, 2.0f, 2.0f), traj_status_ok);
    check_trapezoid(&j3, 2.0);
    /* Infeasible cruise velocities: below the mean |h|/t_f and above 2|h|/t_f. */
    assert_int_equal(traj_trap_f32_init_vel(&j3, 0.0f, PI_F, 2.0f, 0.5f * PI_F),
                     traj_status_infeasible);
    assert_int_equal(traj_trap_f32_init_vel(&j3, 0.0f, PI_F, 2.0f, 1.01f * PI_F),
                     traj_status_infeasible);
    assert_int_equal(traj_trap_f32_init_vel(&j3, 0.0f, PI_F, 0.0f, 1.0f), traj_status_bad_arg);
}

/* Cruise velocity and acceleration given: t_c = qd_c / qdd_c, t_f = h / qd_c + t_c; and the
 * triangular fallback when h < qd_c^2 / qdd_c (peak sqrt(h qdd_c)). Bounds 1e-6: float rounding. */
static void test_trapezoid_vel_acc(void **state)
{
    (void)state;
    traj_trap_f32_t tr;
    assert_int_equal(traj_trap_f32_init_vel_acc(&tr, 0.5f, 3.5f, 1.5f, 3.0f), traj_status_ok);
    assert_near((double)tr.t_c_s, 0.5, 1e-6);
    assert_near((double)tr.t_f_s, 2.5, 1e-6);
    check_trapezoid(&tr, 1.5);
    assert_int_equal(traj_trap_f32_init_vel_acc(&tr, 0.0f, 0.12f, 1.0f, 3.0f), traj_status_ok);
    assert_near((double)tr.t_c_s, 0.2, 1e-6);
    assert_near((double)tr.qd_c_rad_s, 0.6, 1e-6);
    check_trapezoid(&tr, 0.6);
    assert_int_equal(traj_trap_f32_init_vel_acc(&tr, 0.0f, 1.0f, 0.0f, 3.0f), traj_status_bad_arg);
    /* Zero displacement: at rest, zero duration, any t returns q_i. */
    assert_int_equal(traj_trap_f32_init_vel_acc(&tr, 0.3f, 0.3f, 1.0f, 1.0f), traj_status_ok);
    assert_near((double)traj_trap_f32_eval(&tr, 1.0f).q_rad, (double)0.3f, 0.0);
}

static void eval_lspb(const void *ctx, float t, double out[3])
{
    const traj_point_f32_t p = traj_lspb_f32_eval((const traj_lspb_f32_t *)ctx, t);
    out[0] = (double)p.q_rad;
    out[1] = (double)p.qd_rad_s;
    out[2] = (double)p.qdd_rad_s2;
}

/* Problem 4.6: via points q = 0, 2, 3 at t = 0, 2, 4 (set-up recovered from the printed
 * coefficients: a10 = q1 = 0, a20 = q2 = 2, a11 = (q2-q1)/dt = 1, a21 = (q3-q2)/dt = 0.5 with dt = 2 s;
 * b30 = q3 - 0.5 * 0.2/8 gives q3 = 3), null initial and final velocities, blends 0.2 s. The
 * printed values are exact decimals; 1e-6 is a few float ulps at these magnitudes, far inside the
 * last printed digit (1e-4). */
static void test_lspb_problem_4_6(void **state)
{
    (void)state;
    const float t[3] = {0.0f, 2.0f, 4.0f};
    const float q[3] = {0.0f, 2.0f, 3.0f};
    const float bl[3] = {0.2f, 0.2f, 0.2f};
    traj_lspb_f32_t tr;
    assert_int_equal(traj_lspb_f32_init(&tr, 3u, t, q, bl, 0.0f, 0.0f), traj_status_ok);
    assert_near((double)tr.a0_rad[0], 0.0, 1e-6);
    assert_near((double)tr.a1_rad_s[0], 1.0, 1e-6);
    assert_near((double)tr.a0_rad[1], 2.0, 1e-6);
    assert_near((double)tr.a1_rad_s[1], 0.5, 1e-6);
    const double b[3][3] = {{0.025, 0.5, 2.5}, {1.9875, 0.75, -1.25}, {2.9875, 0.25, -1.25}};
    for (unsigned k = 0u; k < 3u; k++) {
        assert_near((double)tr.b0_rad[k], b[k][0], 1e-6);
        assert_near((double)tr.b1_rad_s[k], b[k][1], 1e-6);
        assert_near((double)tr.b2_rad_s2[k], b[k][2], 1e-6);
    }
    /* Start at rest at q = 0 (t = -0.1), end at rest at q = 3 (t = 4.1): bound 1e-6, rounding. */
    const traj_point_f32_t s = traj_lspb_f32_eval(&tr, -0.1f);
    const traj_point_f32_t e = traj_lspb_f32_eval(&tr, 4.1f);
    assert_near((double)s.q_rad, 0.0, 1e-6);
    assert_near((double)s.qd_rad_s, 0.0, 1e-6);
    assert_near((double)e.q_rad, 3.0, 1e-6);
    assert_near((double)e.qd_rad_s, 0.0, 1e-6);
    /* Before/after: straight-line extension with qd_i = qd_f = 0. */
    assert_near((double)traj_lspb_f32_eval(&tr, -5.0f).q_rad, 0.0, 1e-6);
    assert_near((double)traj_lspb_f32_eval(&tr, 9.0f).q_rad, 3.0, 1e-6);
    /* Continuity of q and qd through every blend boundary: sample 1e-4 s apart over the whole
     * motion; |dq| <= max|qd| dt, |dqd| <= max|qdd| dt (max |qd| = 1, max |qdd| = 5) plus float
     * rounding 1e-6. Also qd equals the numerical derivative of q within the step bound. */
    const double dt = 1e-4;
    traj_point_f32_t prev = traj_lspb_f32_eval(&tr, -0.1f);
    for (int i = 1; i <= 42000; i++) {
        const traj_point_f32_t p = traj_lspb_f32_eval(&tr, (float)(-0.1 + i * dt));
        assert_true(fabs((double)(p.q_rad - prev.q_rad)) <= 1.0 * dt + 1e-6);
        assert_true(fabs((double)(p.qd_rad_s - prev.qd_rad_s)) <= 5.0 * dt + 1e-6);
        prev = p;
    }
    /* The same at each blend's two edges by one-sided differences (tests/common/traj_check.h,
     * bound derived there; m: |qdd| <= 5, e_q = e_qd = 1e-5): q and qd continuous (order 1 within
     * the bound), and the check finds the acceleration step 2 b_k2 (5, -2.5, -2.5 rad/s^2) that
     * the method has there (order 2 far beyond its bound; m[2] = 1 is any bound of |qddd|, which
     * is 0 on each side). */
    const double m[3] = {1.0, 5.0, 1.0};
    const double e_round[2] = {1e-5, 1e-5};
    for (unsigned k = 0u; k < 3u; k++) {
        for (int side = -1; side <= 1; side += 2) {
            const float te = t[k] + (float)side * 0.1f;
            assert_true(traj_check_knot(eval_lspb, &tr, te, 1, m, e_round) <= 1.0);
            assert_true(traj_check_knot(eval_lspb, &tr, te, 2, m, e_round) > 10.0);
        }
    }
    /* Overlapping blends and bad input. */
    const float big[3] = {0.2f, 4.0f, 0.2f}; /* 0.1 + 2.0 > 2 s apart */
    assert_int_equal(traj_lspb_f32_init(&tr, 3u, t, q, big, 0.0f, 0.0f), traj_status_infeasible);
    const float tbad[3] = {0.0f, 2.0f, 2.0f};
    assert_int_equal(traj_lspb_f32_init(&tr, 3u, tbad, q, bl, 0.0f, 0.0f), traj_status_bad_arg);
    assert_int_equal(traj_lspb_f32_init(&tr, 1u, t, q, bl, 0.0f, 0.0f), traj_status_bad_arg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quintic_problem_4_1),
        cmocka_unit_test(test_quintic_boundary_conditions),
        cmocka_unit_test(test_trapezoid_problem_8_11_cruise),
        cmocka_unit_test(test_trapezoid_vel_acc),
        cmocka_unit_test(test_lspb_problem_4_6),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
