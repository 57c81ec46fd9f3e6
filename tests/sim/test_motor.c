/* DC servomotor model (host_sim/motor.h) against Problems 5.1-5.3 of the manual and against
 * analytic solutions of the same linear equations. Data: docs/book-data.md "Ch. 5" (k_t, I_m,
 * F_m, T_v are "book data, unverified"; they live in motor_params_problem_5_2 only). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "host_sim/motor.h"
#include "tests/sim/rk4_ref.h"

#define NEAR(a, b, tol)                                                                            \
    do {                                                                                           \
        const double a_ = (a), b_ = (b);                                                           \
        if (!(fabs(a_ - b_) <= (tol))) {                                                           \
            print_message("%s = %.12g, %s = %.12g, |diff| %.3g > %.3g\n", #a, a_, #b, b_,        \
                          fabs(a_ - b_), (double)(tol));                                           \
        }                                                                                          \
        assert_true(fabs(a_ - b_) <= (tol));                                                       \
    } while (0)

typedef struct {
    const motor_params_t *p;
    double v_c;
    double tau_load;
    double w_m; /* electrical-only model: held motor speed */
} ctx_t;

static void f_full(void *c, const double *x, double *dx)
{
    const ctx_t *k = c;
    motor_deriv(k->p, x, k->v_c, k->tau_load, dx, NULL);
}

static void f_elec(void *c, const double *x, double *dx)
{
    const ctx_t *k = c;
    motor_elec_deriv(k->p, x, k->v_c, k->w_m, dx, NULL);
}

static void test_params_check(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    assert_int_equal(motor_params_check(&p), 0);
    assert_int_equal(motor_params_check(NULL), -1);
    p.r_a_ohm = 0.0; /* R_a = 0 would make the L_a = 0 current infinite */
    assert_int_equal(motor_params_check(&p), -1);
    motor_params_problem_5_2(&p);
    p.l_a_h = -1e-3;
    assert_int_equal(motor_params_check(&p), -1);
    motor_params_problem_5_2(&p);
    p.drive = motor_drive_current_pi;
    p.k_ci_1_s = 0.0;
    assert_int_equal(motor_params_check(&p), -1);
}

/* Problem 5.2: unit step of v'_c, k_i = 0, c_r = 0. Exact steady state from (S5.1)-(S5.5):
 * K v'_c = (F_m R_a / k_t + k_v) w  =>  w_ss = K k_t / (F_m R_a + k_v k_t) = 4.7619 rad/s,
 * slightly below K/k_v = 5 rad/s because of F_m; i_ss = F_m w_ss / k_t. */
static void test_p5_2_steady_state(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    ctx_t c = {&p, 1.0, 0.0, 0.0};
    double x[motor_nx];
    motor_state_zero(x, motor_nx);
    const double h = 1e-5; /* 10x below T_v = 0.1 ms: well inside RK4's stability region */
    for (int k = 0; k < 50000; ++k) { /* 0.5 s: 27 times the 1/53.6 s envelope constant */
        rk4_ref_step(f_full, &c, x, motor_nx, h);
    }
    const double w_ss = p.g_v * p.k_t_nm_a / (p.f_m_nm_s_rad * p.r_a_ohm + p.k_v_v_s_rad * p.k_t_nm_a);
    /* e^{-53.6 * 0.5} ~ 2e-12 of transient left, RK4 error far below: 1e-9 relative. */
    NEAR(x[motor_x_w_m], w_ss, 1e-9 * w_ss);
    NEAR(x[motor_x_i_a], p.f_m_nm_s_rad * w_ss / p.k_t_nm_a, 1e-9);
    /* "slightly below 5 rad/s": w = (K/k_v) / (1 + F_m R_a/(k_v k_t)) = 5/1.05, a deficit of
     * 0.238 rad/s; require it to lie in (0.1, 0.5) rad/s so that F_m's effect is present and small. */
    assert_true(5.0 - x[motor_x_w_m] > 0.1);
    assert_true(5.0 - x[motor_x_w_m] < 0.5);
}

/* Transient of Problem 5.2 with T_v = 0 against the analytic step response of
 * W/V = k_t / (L I s^2 + (L F + R I) s + R F + k_v k_t) (no zeros, underdamped here). */
static void test_p5_2_transient_analytic(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    p.t_v_s = 0.0;
    const double a2 = p.l_a_h * p.i_m_kg_m2;
    const double a1 = p.l_a_h * p.f_m_nm_s_rad + p.r_a_ohm * p.i_m_kg_m2;
    const double a0 = p.r_a_ohm * p.f_m_nm_s_rad + p.k_v_v_s_rad * p.k_t_nm_a;
    const double wn = sqrt(a0 / a2);
    const double zeta = a1 / (2.0 * sqrt(a0 * a2));
    assert_true(zeta < 1.0); /* the formula below is the underdamped one */
    const double sg = zeta * wn;
    const double wd = wn * sqrt(1.0 - zeta * zeta);
    const double w_ss = p.k_t_nm_a / a0;
    ctx_t c = {&p, 1.0, 0.0, 0.0};
    double x[motor_nx];
    motor_state_zero(x, motor_nx);
    const double h = 1e-4;
    double err = 0.0;
    for (int k = 1; k <= 3000; ++k) {
        rk4_ref_step(f_full, &c, x, motor_nx, h);
        const double t = k * h;
        const double w = w_ss * (1.0 - exp(-sg * t) * (cos(wd * t) + sg / wd * sin(wd * t)));
        err = fmax(err, fabs(x[motor_x_w_m] - w));
    }
    /* RK4 global error ~ (h |s|)^4 / 120 * w_ss with h |s| = 0.0122: ~1e-9 w_ss; 1e-7 is 100x. */
    NEAR(err, 0.0, 1e-7 * w_ss);
}

/* Same step with the amplifier lag T_v = 0.1 ms: "negligible at 1 ms" (manual, 5.2). The lag
 * delays the response by about T_v, so the speed difference is at most max|dw/dt| T_v
 * (max |dw/dt| <= k_t/I_m * i_max ~ 143 * 2 rad/s^2 here): bound 0.05 rad/s, 1 % of 5 rad/s. */
static void test_p5_2_amplifier_lag_negligible(void **state)
{
    (void)state;
    motor_params_t p0;
    motor_params_t p1;
    motor_params_problem_5_2(&p0);
    p1 = p0;
    p0.t_v_s = 0.0;
    ctx_t c0 = {&p0, 1.0, 0.0, 0.0};
    ctx_t c1 = {&p1, 1.0, 0.0, 0.0};
    double x0[motor_nx];
    double x1[motor_nx];
    motor_state_zero(x0, motor_nx);
    motor_state_zero(x1, motor_nx);
    double dmax = 0.0;
    for (int k = 0; k < 20000; ++k) {
        rk4_ref_step(f_full, &c0, x0, motor_nx, 1e-5);
        rk4_ref_step(f_full, &c1, x1, motor_nx, 1e-5);
        dmax = fmax(dmax, fabs(x0[motor_x_w_m] - x1[motor_x_w_m]));
    }
    assert_true(dmax > 0.0); /* the lag is modelled at all */
    NEAR(dmax, 0.0, 0.05);
}

/* L_a = 0: algebraic current i = (v_a - k_v w)/R_a exactly, and the same steady state. */
static void test_la_zero_algebraic(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    p.l_a_h = 0.0;
    p.t_v_s = 0.0;
    double x[motor_ne] = {123.0, 0.0, 0.0}; /* i_a slot must be ignored */
    double dx[motor_ne];
    motor_out_t o;
    motor_elec_deriv(&p, x, 2.0, 3.0, dx, &o);
    NEAR(o.i_a_a, (2.0 - 0.2 * 3.0) / 0.2, 1e-12); /* exact formula, rounding only */
    NEAR(o.tau_joint_nm, p.k_r * p.k_t_nm_a * o.i_a_a, 1e-12);
    NEAR(dx[motor_e_i_a], 0.0, 0.0);

    ctx_t c = {&p, 1.0, 0.0, 0.0};
    double xf[motor_nx];
    motor_state_zero(xf, motor_nx);
    for (int k = 0; k < 5000; ++k) { /* 0.5 s, time constant R I/(R F + k_v k_t) = 6.7 ms */
        rk4_ref_step(f_full, &c, xf, motor_nx, 1e-4);
    }
    const double w_ss = p.k_t_nm_a / (p.f_m_nm_s_rad * p.r_a_ohm + p.k_v_v_s_rad * p.k_t_nm_a);
    NEAR(xf[motor_x_w_m], w_ss, 1e-9 * w_ss); /* e^{-75} of transient left */
}

/* Gearbox: joint-side torque k_r c_m, and the load torque seen by the rotor divided by k_r. */
static void test_gearbox(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    p.k_r = 100.0;
    double x[motor_nx] = {2.0, 1.0, 0.0, 0.0, 0.0};
    double dx[motor_nx];
    motor_out_t o;
    motor_deriv(&p, x, 0.0, 50.0, dx, &o);
    NEAR(o.tau_joint_nm, 100.0 * 0.2 * 2.0, 1e-12);
    /* I_m w' = k_t i - F_m w - tau/k_r = 0.4 - 0.01 - 0.5 */
    NEAR(dx[motor_x_w_m], (0.4 - 0.01 - 0.5) / 0.0014, 1e-9);
    NEAR(motor_speed_from_joint(&p, 0.3), 30.0, 1e-12);
}

/* Voltage limit: a 10 V step with v_max = 1 V behaves as the 1 V step. */
static void test_voltage_limit(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    p.v_max_v = 1.0;
    ctx_t c = {&p, 10.0, 0.0, 0.0};
    double x[motor_nx];
    motor_state_zero(x, motor_nx);
    for (int k = 0; k < 50000; ++k) {
        rk4_ref_step(f_full, &c, x, motor_nx, 1e-5);
    }
    motor_out_t o;
    double dx[motor_nx];
    motor_deriv(&p, x, c.v_c, 0.0, dx, &o);
    assert_int_equal(o.v_limited, 1);
    NEAR(o.v_a_v, 1.0, 0.0); /* the clamp returns the limit itself */
    const double w_ss = p.k_t_nm_a / (p.f_m_nm_s_rad * p.r_a_ohm + p.k_v_v_s_rad * p.k_t_nm_a);
    NEAR(x[motor_x_w_m], w_ss, 1e-9 * w_ss);
}

/* Current limit with L_a > 0: a 10 V step from rest would draw up to ~25 A; with i_max = 2 A
 * the current never exceeds the limit by more than one RK4 step's growth (di/dt <= V/L =
 * 5000 A/s, h = 1e-5 s: 0.05 A). The unlimited steady state would need F_m w/k_t = 2.38 A, so
 * the motor ends torque-limited at w = k_t i_max / F_m = 40 rad/s (time constant I_m/F_m =
 * 0.14 s, 1 s = 7 of them: e^-7 = 1e-3 of 40 rad/s left, bound 0.1 rad/s). */
static void test_current_limit(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    p.i_max_a = 2.0;
    ctx_t c = {&p, 10.0, 0.0, 0.0};
    double x[motor_nx];
    motor_state_zero(x, motor_nx);
    double i_peak = 0.0;
    int limited = 0;
    for (int k = 0; k < 100000; ++k) {
        rk4_ref_step(f_full, &c, x, motor_nx, 1e-5);
        i_peak = fmax(i_peak, x[motor_x_i_a]);
        motor_out_t o;
        double dx[motor_nx];
        motor_deriv(&p, x, c.v_c, 0.0, dx, &o);
        limited |= o.i_limited;
    }
    assert_int_equal(limited, 1);
    assert_true(i_peak > 1.9);     /* the limit was reached, */
    assert_true(i_peak < 2.0 + 0.05); /* and held */
    NEAR(x[motor_x_w_m], p.k_t_nm_a * p.i_max_a / p.f_m_nm_s_rad, 0.1);
}

/* ---- Problem 5.3: PI current loop, G_v k_i = 1, K_I = 21592, T_I = 0.000416, w_m = 0. */
static void p5_3(motor_params_t *p)
{
    motor_params_problem_5_2(p);
    p->drive = motor_drive_current_pi;
    p->k_i_v_a = 1.0;
    p->k_ci_1_s = 21592.0;
    p->t_ci_s = 0.000416;
    p->t_v_s = 0.0; /* the manual's closed-loop TF takes T_v ~ 0 */
}

/* Step response of I/V' = (1 + s T_I)/(1 + a1 s + a2 s^2), a1 = (R_a + K_I T_I)/K_I,
 * a2 = L_a/K_I (manual, 5.3): y = s0(t) + T_I s0'(t), s0 the zero-free step response. */
static double p5_3_analytic(double t)
{
    const double ki = 21592.0;
    const double ti = 0.000416;
    const double a1 = (0.2 + ki * ti) / ki;
    const double a2 = 0.002 / ki;
    const double wn = 1.0 / sqrt(a2);
    const double z = 0.5 * a1 * wn;
    const double sg = z * wn;
    const double wd = wn * sqrt(1.0 - z * z);
    const double e = exp(-sg * t);
    return 1.0 - e * (cos(wd * t) + sg / wd * sin(wd * t)) + ti * wn * wn / wd * e * sin(wd * t);
}

static void test_p5_3_current_step(void **state)
{
    (void)state;
    motor_params_t p;
    p5_3(&p);
    assert_int_equal(motor_params_check(&p), 0);
    ctx_t c = {&p, 1.0, 0.0, 0.0};
    double x[motor_ne];
    motor_state_zero(x, motor_ne);
    const double h = 1e-6; /* 1 us: the settling time is resolved to 1 us */
    double err = 0.0;
    double ts_sim = 0.0;
    double ts_ref = 0.0;
    for (int k = 1; k <= 10000; ++k) { /* 10 ms */
        rk4_ref_step(f_elec, &c, x, motor_ne, h);
        const double t = k * h;
        const double y = p5_3_analytic(t);
        err = fmax(err, fabs(x[motor_e_i_a] - y));
        if (fabs(x[motor_e_i_a] - 1.0) > 0.01) {
            ts_sim = t;
        }
        if (fabs(y - 1.0) > 0.01) {
            ts_ref = t;
        }
    }
    print_message("5.3 current loop: 1%% settling %.4f ms (analytic %.4f ms), max err %.2e A\n",
                  ts_sim * 1e3, ts_ref * 1e3, err);
    print_message("measured: 5.3.plant.settle_ms = %.4g\nmeasured: 5.3.plant.err_a = %.1e\n",
                  ts_sim * 1e3, err);
    /* RK4 at h |s| = 3.3e-3: global error ~1e-11 A; 1e-8 A leaves room for rounding. */
    NEAR(err, 0.0, 1e-8);
    /* Settling time: the manual designs for 2 ms (zeta = 0.7, 4.6/(zeta w_n)); the zero at
     * -1/T_I speeds the tail up to 1.57 ms. Bound 1.5-2.5 ms, and within 2 us (two samples)
     * of the analytic one computed above. */
    assert_true(ts_sim > 1.5e-3 && ts_sim < 2.5e-3);
    NEAR(ts_sim, ts_ref, 2e-6);
}

/* 5.3 with the rotor free: the current loop rejects the back-emf, the drive becomes a torque
 * generator c_m = k_t/k_i v'_c (Problem 5.1, K k_i >> R_a), so the speed follows the mechanical
 * lag w = (k_t/(k_i F_m)) (1 - e^{-t F_m/I_m}) (manual: "dominated by the time constant" I_m/F_m).
 * Deviation: the emf ramp (k_v * 143 rad/s^2 = 29 V/s) leaves a current error of 29/K_I = 1.3 mA,
 * i.e. 0.13 % of the speed, plus the current transient's area (a1 - T_I = 9 us A) times k_t/I_m
 * = 1.3 mrad/s: bound 0.05 rad/s on a 20 rad/s swing. */
static void test_p5_3_speed_follows_torque_generator(void **state)
{
    (void)state;
    motor_params_t p;
    p5_3(&p);
    p.t_v_s = 1e-4;
    ctx_t c = {&p, 1.0, 0.0, 0.0};
    double x[motor_nx];
    motor_state_zero(x, motor_nx);
    const double tau_m = p.i_m_kg_m2 / p.f_m_nm_s_rad;
    const double w_ss = p.k_t_nm_a / (p.k_i_v_a * p.f_m_nm_s_rad);
    double err = 0.0;
    const double h = 1e-5;
    for (int k = 1; k <= 100000; ++k) { /* 1 s = 7 tau_m */
        rk4_ref_step(f_full, &c, x, motor_nx, h);
        err = fmax(err, fabs(x[motor_x_w_m] - w_ss * (1.0 - exp(-k * h / tau_m))));
    }
    print_message("5.3 speed vs torque-generator model: max err %.3g rad/s\n", err);
    NEAR(err, 0.0, 0.05);
    /* Integral action: the current error is only the ramp-disturbance one, e = k_v w' / (G_v K_I)
     * (slowly varying emf against one integrator). Bound 10 % of it: the neglected terms are of
     * relative order (loop time constant 0.4 ms)/(I_m/F_m = 0.14 s) ~ 0.3 %. */
    double dx[motor_nx];
    motor_deriv(&p, x, c.v_c, 0.0, dx, NULL);
    const double e_pred = p.k_v_v_s_rad * dx[motor_x_w_m] / (p.g_v * p.k_ci_1_s);
    NEAR(1.0 - x[motor_x_i_a], e_pred, 0.1 * e_pred);
}

/* Anti-windup (motor.h): the PI integrator holds while the voltage limit is active and the error
 * pushes further into it, and integrates again as soon as the error reverses. */
static void test_pi_antiwindup(void **state)
{
    (void)state;
    motor_params_t p;
    p5_3(&p);
    p.v_max_v = 2.0;
    double x[motor_ne] = {1.0, 0.0, 0.01}; /* u = K_I (T_I e + z) >> 2 V for e > 0 */
    double dx[motor_ne];
    motor_out_t o;
    motor_elec_deriv(&p, x, 20.0, 0.0, dx, &o);
    assert_int_equal(o.v_limited, 1);
    NEAR(o.v_a_v, 2.0, 0.0);
    NEAR(dx[motor_e_z_pi], 0.0, 0.0); /* held */
    motor_elec_deriv(&p, x, -5.0, 0.0, dx, &o); /* e = -6 V: drives v_cmd away from +limit */
    NEAR(dx[motor_e_z_pi], -6.0, 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_check),
        cmocka_unit_test(test_p5_2_steady_state),
        cmocka_unit_test(test_p5_2_transient_analytic),
        cmocka_unit_test(test_p5_2_amplifier_lag_negligible),
        cmocka_unit_test(test_la_zero_algebraic),
        cmocka_unit_test(test_gearbox),
        cmocka_unit_test(test_voltage_limit),
        cmocka_unit_test(test_current_limit),
        cmocka_unit_test(test_p5_3_current_step),
        cmocka_unit_test(test_p5_3_speed_follows_torque_generator),
        cmocka_unit_test(test_pi_antiwindup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
