/* The simulator's second-round hot-path helpers (white-box: includes host_sim/arm2_plant.c for its
 * static sincos_fast, sincos2_fast, tau_algebraic_pre / tau_algebraic_in).
 *  - sincos_tab (robot-bench gen-sincos-tab, exact rational arithmetic) against long double sinl
 *    of j pi/64, j in [0, 32] by the exact symmetries sin(pi - a) = sin a, sin(a + pi) = -sin a:
 *    hi within 0.5 ulp(hi) + 2^-61 of it (0.5 ulp: hi is the nearest double) and hi + lo within
 *    2^-61 (lo removes hi's rounding). 2^-61 covers the reference: pi rounded to long double
 *    (<= 2^-63 absolute in pi, times j/64 <= 1/2), j pi rounded (<= 2^-58, /64), sinl's own
 *    error (< 1 ulp of long double, <= 2^-63) and the long double sum hi + lo (<= 2^-64).
 *  - sincos_fast against sinl/cosl (x87 long double, 11 bits more than double, so its error is
 *    ~1/2000 ulp of the double result): bound 1.5 ulp of the result. Why: the table and the
 *    reduction are good to ~2^-100, the polynomials' truncation to < 0.04 ulp, the small terms are
 *    summed with < 2^-7 relative weight, the term C y0 is rounded once (<= 0.5 ulp of a value
 *    <= |result|, since |y0| <= pi/128 and |S + C y0| >= |C y0| except when they cancel, which
 *    they can only halve: |y0| <= pi/128 < |S|/2 for S != 0), and the result once (0.5 ulp): 1 ulp
 *    plus the small terms' < 0.05 ulp; 1.5 ulp leaves a margin for the halving case.
 *  - sincos2_fast: each lane bit-identical to sincos_fast (same operations, same order).
 *  - tau_algebraic_in / tau_algebraic_pre (the division-free motor torque) against
 *    motor_elec_tau_algebraic: |difference| <= 16 eps k_r k_t (|g_v v| + |k_v k_r qd| +
 *    b |i_a|) / (R_a + b) + 16 eps |tau|. Why: both compute the same affine i_a with <= 6
 *    roundings each of terms bounded by those magnitudes (relative 2^-53 each, 6 + 6 < 16), and
 *    the limits clamp both to the same limit value (or, at the voltage limit, the exact reference
 *    is used).
 *  - arm2_plant_tau equals the tau_out of arm2_plant_deriv bit for bit (same function). */
#include "host_sim/arm2_plant.c"

#include <float.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "tests/common/test_rng.h"
#include "tests/common/test_ulp.h"

static uint64_t rng = 0x2545f4914f6cdd1dULL; /* xorshift64 state (test_rng.h) */

static void test_table(void **state)
{
    unsigned k;
    (void)state;
    for (k = 0; k < SINCOS_TAB_N; ++k) {
        const unsigned j0 = k % (SINCOS_TAB_N / 2u), j = j0 > 32u ? 64u - j0 : j0;
        const long double sgn = k >= SINCOS_TAB_N / 2u ? -1.0L : 1.0L;
        const long double ref =
            sgn * sinl((long double)j * 3.14159265358979323846264338327950288L / 64.0L);
        const double hi = sincos_tab[k][0], lo = sincos_tab[k][1];
        assert_true(fabsl((long double)hi - ref) <= 0.5L * (long double)test_ulp(hi) + 0x1.0p-61L);
        assert_true(fabsl(((long double)hi + (long double)lo) - ref) <= 0x1.0p-61L);
        assert_true(fabs(lo) <= 0.5 * test_ulp(hi)); /* lo is the remainder of a nearest rounding */
    }
}

static double max_ulp_s, max_ulp_c;

static void check_one(double x)
{
    double s, c, s2[2], c2[2];
    const long double rs = sinl((long double)x), rc = cosl((long double)x);
    double es, ec;
    sincos_fast(x, &s, &c);
    es = (double)(fabsl((long double)s - rs) / (long double)test_ulp((double)rs));
    ec = (double)(fabsl((long double)c - rc) / (long double)test_ulp((double)rc));
    max_ulp_s = es > max_ulp_s ? es : max_ulp_s;
    max_ulp_c = ec > max_ulp_c ? ec : max_ulp_c;
    assert_true(es <= 1.5);
    assert_true(ec <= 1.5);
    /* the two-lane version: bit-identical in either lane */
    sincos2_fast(x, -0.5 * x, s2, c2);
    assert_true(fabs(s2[0] - s) <= 0.0 && fabs(c2[0] - c) <= 0.0);
    sincos_fast(-0.5 * x, &s, &c);
    assert_true(fabs(s2[1] - s) <= 0.0 && fabs(c2[1] - c) <= 0.0);
}

static void test_sincos_accuracy(void **state)
{
    int i, k;
    (void)state;
    max_ulp_s = 0.0;
    max_ulp_c = 0.0;
    for (i = 0; i < 300000; ++i) {
        check_one(-60.0 + 120.0 * test_xs64_unit(&rng)); /* joint angles of any run, many turns */
    }
    for (i = 0; i < 20000; ++i) {
        check_one(-5e4 + 1e5 * test_xs64_unit(&rng)); /* the whole fast range */
    }
    for (k = -1000; k <= 1000; ++k) { /* at and next to the table's nodes k pi/64 */
        const double x = (double)k * (3.14159265358979323846 / 64.0);
        check_one(x);
        check_one(nextafter(x, INFINITY));
        check_one(nextafter(x, -INFINITY));
        check_one(x + 1e-9);
        check_one(x + 0.5 * (3.14159265358979323846 / 64.0)); /* |y| at its largest */
        check_one(x - 0.4999 * (3.14159265358979323846 / 64.0));
    }
    for (i = 0; i < 1000; ++i) {
        check_one(ldexp(test_xs64_unit(&rng), -(i % 60))); /* small arguments */
    }
    print_message("sincos_fast max error vs sinl/cosl: sin %.3f ulp, cos %.3f ulp\n", max_ulp_s,
                  max_ulp_c);
    assert_true(max_ulp_s > 0.3); /* the measurement measures something (results are rounded) */
}

static void test_sincos_edges(void **state)
{
    double s[2], c[2];
    (void)state;
    sincos2_fast(0.0, 1e7, s, c); /* one lane beyond the fast range: both through sincos_fast */
    assert_true(s[0] >= 0.0 && s[0] <= 0.0 && c[0] >= 1.0 && c[0] <= 1.0); /* exact */
    assert_true(fabs(s[1] - sin(1e7)) <= 0.0 && fabs(c[1] - cos(1e7)) <= 0.0); /* libm */
    sincos2_fast(NAN, INFINITY, s, c);
    assert_true(isnan(s[0]) && isnan(c[0]) && isnan(s[1]) && isnan(c[1]));
    sincos2_fast(-4.99999e4, 4.99999e4, s, c); /* the fast range's ends */
    assert_true(fabs(s[0] - sin(-4.99999e4)) <= 2.0 * test_ulp(sin(-4.99999e4)));
    assert_true(fabs(c[1] - cos(4.99999e4)) <= 2.0 * test_ulp(cos(4.99999e4)));
}

static void check_tau(arm2_plant_t *arm, int i, double v, double qd)
{
    const motor_params_t *p = &arm->motor[i];
    const double ref = motor_elec_tau_algebraic(p, v, p->k_r * qd);
    const double b = p->g_v * p->k_i_v_a;
    const double ia_mag = (fabs(p->g_v * v) + fabs(p->k_v_v_s_rad * p->k_r * qd)) / (p->r_a_ohm + b);
    const double bound =
        16.0 * DBL_EPSILON * (p->k_r * p->k_t_nm_a * ia_mag * (1.0 + b) + fabs(ref));
    const double u[2] = {v, v};
    mech_in_t in;
    mech_in_of(arm, u, &in);
    assert_true(fabs(tau_algebraic_pre(arm, i, v, qd) - ref) <= bound);
    assert_true(fabs(tau_algebraic_in(arm, &in, i, qd) - ref) <= bound);
}

static void test_tau_pre(void **state)
{
    arm2_plant_params_t p;
    motor_params_t m[2];
    arm2_plant_t arm;
    int n, i;
    (void)state;
    arm2_plant_params_book(&p);
    for (n = 0; n < 4000; ++n) {
        for (i = 0; i < 2; ++i) {
            motor_params_problem_5_2(&m[i]);
            m[i].l_a_h = 0.0;
            m[i].t_v_s = 0.0;
            m[i].r_a_ohm = 0.1 + 10.0 * test_xs64_unit(&rng);
            m[i].k_t_nm_a = 0.05 + 2.0 * test_xs64_unit(&rng);
            m[i].k_v_v_s_rad = 0.05 + 2.0 * test_xs64_unit(&rng);
            m[i].g_v = 0.5 + 2.0 * test_xs64_unit(&rng);
            m[i].k_i_v_a = (n % 3 == 0) ? 0.0 : 2.0 * test_xs64_unit(&rng);
            m[i].v_max_v = (n % 4 == 0) ? 1e9 : 1.0 + 100.0 * test_xs64_unit(&rng);
            m[i].i_max_a = (n % 5 == 0) ? 1e9 : 0.5 + 50.0 * test_xs64_unit(&rng);
        }
        p.k_r1 = 1.0 + 99.0 * test_xs64_unit(&rng);
        p.k_r2 = 1.0 + 99.0 * test_xs64_unit(&rng);
        assert_int_equal(arm2_plant_init(&arm, &p, arm2_plant_drive_voltage, m), 0);
        assert_int_equal(arm.pre.tau_mode, arm2_plant_tau_algebraic);
        for (i = 0; i < 2; ++i) {
            int k;
            for (k = 0; k < 10; ++k) {
                check_tau(&arm, i, -200.0 + 400.0 * test_xs64_unit(&rng), -5.0 + 10.0 * test_xs64_unit(&rng));
            }
            check_tau(&arm, i, 0.0, 0.0);
            check_tau(&arm, i, 1e3, 0.0);  /* far past both limits */
            check_tau(&arm, i, -1e3, 3.0);
        }
    }
}

static void test_tau_matches_deriv(void **state)
{
    arm2_plant_params_t p;
    motor_params_t m[2];
    arm2_plant_t arm;
    int drive, n;
    (void)state;
    arm2_plant_params_book(&p);
    motor_params_problem_5_2(&m[0]);
    m[1] = m[0];
    for (drive = 0; drive < 3; ++drive) {
        if (drive == 2) { /* algebraic motors */
            m[0].l_a_h = m[1].l_a_h = 0.0;
            m[0].t_v_s = m[1].t_v_s = 0.0;
        }
        assert_int_equal(arm2_plant_init(&arm, &p,
                                         drive == 0 ? arm2_plant_drive_torque
                                                    : arm2_plant_drive_voltage,
                                         m),
                         0);
        for (n = 0; n < 200; ++n) {
            double x[arm2_plant_nx], dx[arm2_plant_nx], t1[2], t2[2];
            const double u[2] = {-50.0 + 100.0 * test_xs64_unit(&rng), -50.0 + 100.0 * test_xs64_unit(&rng)};
            int k;
            for (k = 0; k < arm2_plant_nx; ++k) {
                x[k] = -2.0 + 4.0 * test_xs64_unit(&rng);
            }
            arm2_plant_deriv(&arm, x, u, NULL, dx, t1);
            arm2_plant_tau(&arm, x, u, t2);
            assert_true(fabs(t1[0] - t2[0]) <= 0.0 && fabs(t1[1] - t2[1]) <= 0.0);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table),
        cmocka_unit_test(test_sincos_accuracy),
        cmocka_unit_test(test_sincos_edges),
        cmocka_unit_test(test_tau_pre),
        cmocka_unit_test(test_tau_matches_deriv),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
