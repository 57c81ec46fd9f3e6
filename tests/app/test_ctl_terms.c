/* Single terms of the control laws (firmware/app/ctl_*.c), each isolated without a plant: the app
 * is configured from a scenario file (the controller's part, ctl_scenario_load) and stepped on
 * wire states built here, and one term of the law is read off the output or the law's state and
 * compared with the term computed here from first principles. These are the terms the mutation
 * campaign (docs/mutants.md) found unchecked elsewhere: the gravity term of the 8.11
 * computed-torque feedforward, joint 2's share of the 8.14 payload update, the hysteresis of the
 * 11.18 goal band and the period of the 5.3 reference step. Run from the repository root. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "firmware/port/host/ctl_scenario.h"

#define TWO_PI 6.283185307179586
#define LSB16 (TWO_PI / 65536.0)

/* Exact equality of two floats without -Wfloat-equal's ==. */
static int same(float a, float b)
{
    return !(a < b) && !(a > b);
}

static void load(const char *path, app_config_t *c)
{
    char err[512];
    if (ctl_scenario_load(path, c, err, sizeof err) != ctl_scenario_ok) {
        fail_msg("%s: %s", path, err);
    }
}

static uint16_t gray_of(uint32_t b)
{
    return (uint16_t)((b ^ (b >> 1)) & 0xFFFFu);
}

/* A state whose 16-bit absolute joint encoders read counts c1, c2 (Gray coded by the independent
 * formula g = b ^ (b >> 1)); everything else 0. */
static void state_counts(wire_state_t *s, uint32_t c1, uint32_t c2)
{
    memset(s, 0, sizeof *s);
    s->enc_gray[0] = gray_of(c1);
    s->enc_gray[1] = gray_of(c2);
}

/* Gravity torques of the two-link arm with a point payload at the tip (book Sect. 7.3.2, eq.
 * 7.82, augmented link 2 = link 2 + payload; motor 2 sits at joint 2, distance a1 from joint 1):
 *   g1 = (m_l1 l1 + (m_m2 + m_l2 + m_L) a1) g c1 + (m_l2 l2 + m_L a2) g c12,
 *   g2 = (m_l2 l2 + m_L a2) g c12. */
static void gravity_ref(const arm2_params_t *p, const float q[2], double g[2])
{
    const double c1 = cos((double)q[0]);
    const double c12 = cos((double)q[0] + (double)q[1]);
    const double gm = (double)p->g_m_s2;
    const double s2 = (double)p->m_l2_kg * (double)p->l2_m + (double)p->m_load_kg * (double)p->a2_m;
    g[0] = ((double)p->m_l1_kg * (double)p->l1_m +
            ((double)p->m_m2_kg + (double)p->m_l2_kg + (double)p->m_load_kg) * (double)p->a1_m) *
               gm * c1 +
           s2 * gm * c12;
    g[1] = s2 * gm * c12;
}

/* Problem 8.11 (ctl_ct_ff.c): the feedforward's gravity term. Two controllers configured alike
 * from scenarios/p8_11_gains_b.ini but for the controller's g (9.81 and 0) see the same state;
 * everything else in v = clamp(servo + R_a/(k_t G_v) ((b_jj - b_nom) qdd_d + g_j(q_d)) / k_r) is
 * the same, and nothing is clamped (asserted), so the outputs differ by exactly
 * R_a/(k_t G_v) g_j(q_d)/k_r, g_j from gravity_ref at the controller's q_d. Bound: 1e-4 relative
 * (float arithmetic on terms of a few hundred volts, ~1e-6 relative each). Two states: q = q_d
 * (zero servo error) and q one radian off on joint 2 (the servo acts: the difference must not
 * depend on it). At q_d = 0 the term is 61 V on joint 1 and 17 V on joint 2 (g = 1226 and
 * 343 N m, R_a/k_t = 5 ohm A/(N m), k_r = 100): without it the difference is 0. */
static void test_ct_ff_gravity_term(void **state)
{
    (void)state;
    app_config_t c;
    load("scenarios/p8_11_gains_b.ini", &c);
    assert_int_equal(c.ctl, app_ctl_ct_ff);
    app_config_t c0 = c;
    c0.arm.g_m_s2 = 0.0f;
    const uint32_t off2[2] = {0u, (uint32_t)floor(1.0 / LSB16)};
    for (unsigned k = 0; k < 2u; ++k) {
        app_t a, b;
        assert_int_equal(app_init(&a, &c), app_ok);
        assert_int_equal(app_init(&b, &c0), app_ok);
        wire_state_t s;
        state_counts(&s, 0u, off2[k]);
        wire_cmd_t ca, cb;
        app_step(&a, &s, 0u, &ca);
        app_step(&b, &s, 0u, &cb);
        assert_int_equal(a.fault_bits, 0u);
        assert_int_equal(b.fault_bits, 0u);
        double g[2];
        gravity_ref(&c.arm, a.mon.q_d_rad, g);
        for (unsigned j = 0; j < 2u; ++j) {
            const app_motor_cfg_t *m = &c.motor[j];
            /* no clamp: the identity below needs both outputs inside +/- u_max */
            assert_true(fabsf(ca.u[j]) < c.servo[j].u_max && fabsf(cb.u[j]) < c.servo[j].u_max);
            const double want = (double)m->r_a_ohm / ((double)m->k_t_nm_a * (double)m->g_v) *
                                g[j] / (double)c.servo[j].gear;
            const double got = (double)ca.u[j] - (double)cb.u[j];
            assert_true(fabs(want) > 1.0); /* not vacuous: the term is volts, not rounding */
            assert_true(fabs(got - want) <= 1e-4 * fabs(want));
        }
    }
}

/* Problem 8.14 (ctl_model_based.c, adaptive): the payload estimate's gradient update
 *   m^_L,k+1 = m^_L,k + T_s/k_pi y_L^T sigma,  sigma = qd_r - qd,  qd_r = qd_d + Lambda e,
 * qdd_r = qdd_d + Lambda ed (Slotine-Li). At rest (qd = 0, the first state) before the trajectory
 * starts (q_d = q_i = 0, qd_d = qdd_d = 0: scenarios/p8_14.ini starts at t0 = 0.5 s) with q off
 * q_d on both joints: sigma = Lambda e, qdd_r = 0, and the payload's regressor row is its gravity
 * alone, y_L = g [a1 c1 + a2 c12, a2 c12] (a point mass m_L at the tip: g_L = m_L g times the
 * gradient of the tip height; its B_L qdd_r and Coriolis terms vanish with qdd_r = 0, qd = 0).
 * Bound: 1e-4 relative to the update (float). q = (0.5, -0.3) rad: sigma = (-5, 3) 1/s, and joint
 * 2's share is 46 % of the update's size (asserted above 10 %, so that its sign matters: a wrong
 * sign changes the update by 93 %). */
static void test_adaptive_payload_update(void **state)
{
    (void)state;
    app_config_t c;
    load("scenarios/p8_14.ini", &c);
    assert_int_equal(c.ctl, app_ctl_adaptive);
    app_t a;
    assert_int_equal(app_init(&a, &c), app_ok);
    const float m0 = a.cs.mb.m_load_hat_kg;
    wire_state_t s;
    state_counts(&s, (uint32_t)floor(0.5 / LSB16), (uint32_t)floor((TWO_PI - 0.3) / LSB16));
    wire_cmd_t cmd;
    app_step(&a, &s, 0u, &cmd);
    assert_int_equal(a.fault_bits, 0u);
    const double q1 = (double)a.mon.q_rad[0], q12 = q1 + (double)a.mon.q_rad[1];
    assert_true(fabs(q1 - 0.5) < 1e-3 && fabs(q12 - 0.2) < 2e-3); /* the state as meant */
    for (unsigned j = 0; j < 2u; ++j) {
        assert_true(same(a.mon.qd_rad_s[j], 0.0f) && same(a.mon.qd_d_rad_s[j], 0.0f) &&
                    same(a.mon.qdd_d_rad_s2[j], 0.0f) && same(a.mon.q_d_rad[j], 0.0f));
    }
    const double g = (double)c.arm.g_m_s2;
    const double yl[2] = {g * ((double)c.arm.a1_m * cos(q1) + (double)c.arm.a2_m * cos(q12)),
                          g * (double)c.arm.a2_m * cos(q12)};
    double share[2];
    for (unsigned j = 0; j < 2u; ++j) {
        const double sigma = (double)c.mb.lambda_1_s[j] * (0.0 - (double)a.mon.q_rad[j]);
        share[j] = 0.001 / (double)c.mb.k_pi * yl[j] * sigma;
    }
    const double want = (double)m0 + share[0] + share[1];
    assert_true(fabs(share[1]) > 0.1 * fabs(share[0] + share[1]));
    assert_true(fabs((double)a.cs.mb.m_load_hat_kg - want) <= 1e-4 * fabs(want - (double)m0));
}

/* Problem 11.18 (ctl_base.c): the goal band's hysteresis. The band is entered below rho_in (10
 * counts of wheel travel) and left only above rho_out (20 counts; app.h): with the odometry origin
 * at the goal (pose0 = 0) the regulator starts inside the band (v = 0, w = -k2 theta = 0: both
 * wheel commands exactly 0). Both wheels then roll n counts forward (the odometry's travel is n
 * counts, 2 pi r n / cpr, straight ahead, theta = 0): at n = 15 (between the radii) the base must
 * stay in the band (commands exactly 0), at n = 25 (beyond rho_out) it must leave it (v = k1 rho
 * cos(gamma) != 0: both wheels commanded). */
static void test_base_goal_hysteresis(void **state)
{
    (void)state;
    app_config_t c;
    load("scenarios/p11_18.ini", &c);
    assert_int_equal(c.ctl, app_ctl_base_posture);
    c.base.pose0[0] = 0.0f;
    c.base.pose0[1] = 0.0f;
    c.base.pose0[2] = 0.0f;
    app_t a;
    assert_int_equal(app_init(&a, &c), app_ok);
    const int32_t travel[4] = {0, 0, 15, 25};
    const int expect_goal[4] = {1, 1, 1, 0};
    uint32_t cycle = 0u;
    for (unsigned k = 0; k < 4u; ++k) {
        wire_state_t s;
        memset(&s, 0, sizeof s);
        s.wheel_counts[0] = travel[k];
        s.wheel_counts[1] = travel[k];
        wire_cmd_t cmd;
        for (uint32_t t = 0; t < c.base.ts_ticks; ++t) { /* one regulator period */
            app_step(&a, &s, cycle++, &cmd);
        }
        assert_int_equal(a.fault_bits, 0u);
        assert_int_equal(a.cs.base.at_goal, (uint8_t)expect_goal[k]);
        if (expect_goal[k]) {
            assert_true(same(cmd.u[0], 0.0f) && same(cmd.u[1], 0.0f));
        } else {
            assert_true(fabsf(cmd.u[0]) > 0.0f && fabsf(cmd.u[1]) > 0.0f);
        }
    }
}

/* Problem 5.3 in the firmware (ctl_current.c): the unit step of v'_c is applied from the first
 * period whose time k T_s reaches t_step (scenarios/p5_3_fw.ini: T_s = 0.05 ms, t_step = 1 ms, so
 * period k = 20 exactly, t = 20 T_s = t_step), not one period later. Exact: the reference is 0 or
 * v_step, read from the law's state each period. */
static void test_current_step_period(void **state)
{
    (void)state;
    app_config_t c;
    load("scenarios/p5_3_fw.ini", &c);
    assert_int_equal(c.ctl, app_ctl_current_pi);
    app_t a;
    assert_int_equal(app_init(&a, &c), app_ok);
    const unsigned k_step = (unsigned)lround((double)c.cur.t_step_s / (double)c.cur.ts_s);
    assert_int_equal(k_step, 20u);
    wire_state_t s;
    memset(&s, 0, sizeof s);
    for (unsigned k = 0; k <= k_step + 1u; ++k) {
        wire_cmd_t cmd;
        app_step(&a, &s, k, &cmd);
        assert_true(same(a.cs.cur.v_ref_v, (k < k_step) ? 0.0f : c.cur.v_step_v));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ct_ff_gravity_term),
        cmocka_unit_test(test_adaptive_payload_update),
        cmocka_unit_test(test_base_goal_hysteresis),
        cmocka_unit_test(test_current_step_period),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
