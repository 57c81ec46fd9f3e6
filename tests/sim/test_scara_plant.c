/* The dynamic SCARA of Problem 7.3 (host_sim/scara_plant.h, plant kind scara) against first
 * principles, through the plant (scenarios/plant/p7_3_scara.ini's data, RK4 at 0.1 ms):
 *   - energy: with no input and no friction, E = 1/2 qd^T B(q) qd - m_l3 g d3 (gravity along
 *     +d3, z_0 down) is conserved: a wrong Coriolis term (any sign or factor of C) makes dE/dt =
 *     qd^T (Bdot/2 - C) qd != 0 and breaks it by far more than RK4's error;
 *   - gravity: holding joint 3 with f3 = -m_l3 g keeps d3 where it is while the arm swings; with
 *     f3 = 0 the last link falls as d3(t) = d3(0) + g t^2 / 2 (joint 3 is decoupled: b33 = m_l3,
 *     no other b_3j, no C row);
 *   - joint 4: with no torque on it, the last link's absolute angle phi = q1 + q2 + q4 stays
 *     constant (its angular momentum I_l4 phidot is conserved: b14 = b24 = b44 = I_l4).
 * Bounds at each assertion. The references are the formulas above, not scara_plant.c's code. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>

#include <cmocka.h>

#include "host_sim/plant.h"
#include "host_sim/scenario.h"

#define SCEN "scenarios/plant/p7_3_scara.ini"

static plant_t *load(void)
{
    scenario_t sc;
    char err[512];
    assert_int_equal(scenario_load(SCEN, &sc, err, sizeof err), 0);
    assert_int_equal(sc.plant.kind, plant_kind_scara);
    plant_t *p = calloc(1u, sizeof *p);
    assert_non_null(p);
    sc.plant.dq0_rad_s[0] = 1.5; /* a swinging arm: Coriolis and centrifugal terms at work */
    sc.plant.dq0_rad_s[1] = -2.0;
    sc.plant.dq0_rad_s[3] = 0.7;
    assert_int_equal(plant_init(p, &sc.plant), 0);
    return p;
}

static void step_with(plant_t *p, double tau1, double f3, int n)
{
    plant_input_t in = {0};
    for (int j = 0; j < 4; ++j) {
        in.act[j].mode = plant_in_torque;
    }
    in.act[0].value = tau1;
    in.act[2].value = f3;
    for (int k = 0; k < n; ++k) {
        plant_step(p, &in);
    }
}

static double energy(const plant_t *p)
{
    double b[4][4];
    scara_plant_inertia(&p->cfg.arm, &p->cfg.scara_last, p->x, b);
    double e = 0.0;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            e += 0.5 * p->x[4 + i] * b[i][j] * p->x[4 + j];
        }
    }
    return e - p->cfg.scara_last.m_l3_kg * p->cfg.arm.g_m_s2 * p->x[2];
}

static void test_energy_conserved(void **state)
{
    (void)state;
    plant_t *p = load();
    const double e0 = energy(p);
    /* E0 ~ 1/2 b qd^2 ~ 1e3 J; RK4 at h = 1e-4 s over 1 s: error ~ (h omega)^4 per unit time,
     * omega ~ 2 rad/s: ~1e-13 relative per step, 1e-9 over the run; bound 1e-7 relative. A
     * wrong C (the Coriolis term's sign) changes E by qd^T (Bdot/2 - C) qd ~ |k| qd^3 ~ 1e2 W:
     * 100 J in the second */
    step_with(p, 0.0, 0.0, 1000);
    const double e1 = energy(p);
    print_message("scara: energy %.9g J -> %.9g J after 1 s (free, falling)\n", e0, e1);
    assert_true(fabs(e1 - e0) <= 1e-7 * fabs(e0));
    free(p);
}

static void test_gravity_on_joint_3(void **state)
{
    (void)state;
    const double g = 9.81, m3 = 5.0;
    plant_t *p = load();
    const double d0 = p->x[2];
    /* held: d3 stays to the RK4 rounding (the decoupled joint 3 sees exactly zero net force:
     * tau3 - g3 = -m_l3 g + m_l3 g, one rounding of 49.05: 7e-15 N, over 1 s: 1e-15 m) */
    step_with(p, 100.0, -m3 * g, 1000);
    assert_true(fabs(p->x[2] - d0) <= 1e-12);
    free(p);
    /* free: the fall of a point mass, d3 = d0 + g t^2 / 2 (RK4 is exact for a constant
     * acceleration up to rounding: 1e-12 m over 0.5 s) */
    p = load();
    step_with(p, 0.0, 0.0, 500);
    const double t = 0.5;
    assert_true(fabs(p->x[2] - (d0 + 0.5 * g * t * t)) <= 1e-12);
    free(p);
}

static void test_joint4_angular_momentum(void **state)
{
    (void)state;
    plant_t *p = load();
    const double phid0 = p->x[4] + p->x[5] + p->x[7];
    /* the last link's absolute rate phidot = qd1 + qd2 + qd4 holds with tau4 = 0 (the fourth row
     * of B qdd = tau - C qd: I_l4 (qdd1 + qdd2 + qdd4) = 0 with no C row); RK4 rounding only:
     * bound 1e-9 rad/s over 1 s while joint 1 is driven */
    step_with(p, 100.0, -49.05, 1000);
    const double phid1 = p->x[4] + p->x[5] + p->x[7];
    assert_true(fabs(phid1 - phid0) <= 1e-9);
    free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_energy_conserved),
        cmocka_unit_test(test_gravity_on_joint_3),
        cmocka_unit_test(test_joint4_angular_momentum),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
