/* Single terms of the plant simulator (host_sim/) the other plant tests leave unchecked (the
 * mutation campaign, docs/mutants.md, found them): the motor's back EMF constant, the time
 * argument of RK4's third stage, and the independence of the two normals of one Box-Muller
 * draw. Each against first principles. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "host_sim/motor.h"
#include "host_sim/rk4.h"
#include "host_sim/sensors.h"

/* Armature equation (motor.h, book eq. 5.1): L_a di/dt = v_a - R_a i - k_v w_m in voltage drive
 * (G_v = 1, no amplifier lag, no limit: v_a = v_c). With k_v = 0.3 V s/rad and k_t = 0.2 N m/A
 * (distinct on purpose: the book's motor has k_v = k_t in SI units, which hides a swap), at
 * i = 2 A, w = 50 rad/s, v_c = 24 V: L di/dt = 24 - 0.4 - 15 = 8.6 V, and the rotor equation
 * I_m dw/dt = k_t i - F_m w = 0.4 - 0.5 = -0.1 N m. Bound: 1e-12 relative (a few double
 * operations on values of order 10). */
static void test_motor_emf_and_torque_constants(void **state)
{
    (void)state;
    motor_params_t p;
    motor_params_problem_5_2(&p);
    p.k_v_v_s_rad = 0.3;
    p.k_t_nm_a = 0.2;
    p.t_v_s = 0.0;
    p.g_v = 1.0;
    p.drive = motor_drive_voltage;
    p.k_i_v_a = 0.0;
    p.f_m_nm_s_rad = 0.01;
    p.k_r = 1.0;
    assert_int_equal(motor_params_check(&p), 0);
    double x[motor_nx];
    motor_state_zero(x, motor_nx);
    x[motor_x_i_a] = 2.0;
    x[motor_x_w_m] = 50.0;
    double dx[motor_nx];
    motor_deriv(&p, x, 24.0, 0.0, dx, NULL);
    const double di_want = (24.0 - p.r_a_ohm * 2.0 - 0.3 * 50.0) / p.l_a_h;
    const double dw_want = (0.2 * 2.0 - 0.01 * 50.0) / p.i_m_kg_m2;
    assert_true(fabs(dx[motor_x_i_a] - di_want) <= 1e-12 * fabs(di_want));
    assert_true(fabs(dx[motor_x_w_m] - dw_want) <= 1e-12 * fabs(dw_want));
}

/* x' = 4 t^3 (a derivative of time alone): RK4 is then Simpson's rule on [t, t + h], exact for
 * a cubic integrand, so one step from t = 0.5 with h = 0.25 gives x(0.75) - x(0.5) =
 * 0.75^4 - 0.5^4 = 0.25390625 exactly up to rounding (bound 1e-15 absolute: a handful of double
 * operations on values below 2). The stages' times matter: evaluating k2 or k3 at t + h instead
 * of t + h/2 is off by 0.0234 here. */
static void quartic(void *ctx, double t_s, const double *x, double *dxdt)
{
    (void)ctx;
    (void)x;
    dxdt[0] = 4.0 * t_s * t_s * t_s;
}

static void test_rk4_time_of_stages(void **state)
{
    (void)state;
    rk4_t r;
    double scratch[RK4_SCRATCH_LEN(1)];
    assert_int_equal(rk4_init(&r, 1u, quartic, NULL, scratch, RK4_SCRATCH_LEN(1)), 0);
    double x = 1.0;
    rk4_step(&r, 0.5, 0.25, &x);
    assert_true(fabs(x - (1.0 + 0.25390625)) <= 1e-15);
}

/* Box-Muller gives two independent N(0, 1) per draw, returned one after the other (sensors.h).
 * Over 10^5 pairs (z_2k, z_2k+1) the sample correlation of a pair's two members has standard
 * deviation 1/sqrt(10^5) = 0.0032 for independent normals: bound 0.02 (6 sigma). Each member's
 * variance must be 1: bound 0.02 (its standard error is sqrt(2/10^5) = 0.0045, 4.5 sigma). Seed
 * fixed: the result is deterministic; the bounds say why it is not luck. */
static void test_gauss_pairs_independent(void **state)
{
    (void)state;
    sensors_rng_t rng;
    sensors_rng_seed(&rng, 12345u);
    const unsigned n = 100000u;
    double saa = 0.0, sbb = 0.0, sab = 0.0, sa = 0.0, sb = 0.0;
    for (unsigned k = 0; k < n; ++k) {
        const double a = sensors_rng_gauss(&rng);
        const double b = sensors_rng_gauss(&rng);
        sa += a;
        sb += b;
        saa += a * a;
        sbb += b * b;
        sab += a * b;
    }
    const double ma = sa / n, mb = sb / n;
    const double va = saa / n - ma * ma, vb = sbb / n - mb * mb;
    const double rho = (sab / n - ma * mb) / sqrt(va * vb);
    assert_true(fabs(rho) <= 0.02);
    assert_true(fabs(va - 1.0) <= 0.02 && fabs(vb - 1.0) <= 0.02);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_motor_emf_and_torque_constants),
        cmocka_unit_test(test_rk4_time_of_stages),
        cmocka_unit_test(test_gauss_pairs_independent),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
