/* The law list of the joint-laws-only Q16.16 image (firmware/app/app_laws.h, APP_LAWS_JOINT_Q),
 * on the host: this file and firmware/ are compiled with -DAPP_LAWS_JOINT_Q and linked without
 * the other families' files (the Makefile's libfw-joint-q.a), as the bare-metal
 * size-joint-q.elf is. Checks, exact (status codes and sizes, no tolerance):
 *  1. every kind outside the joint family is refused by app_init with app_err_kind, in both
 *     arithmetics (no stub: its row is absent from the table);
 *  2. a joint kind (and zero) asked in float is refused with app_err_arith (no float law and no
 *     float sensing in this image); in Q16.16 it is accepted;
 *  3. app_t holds only the joint servo state: app_ctl_state_t is no larger than the two Q16.16
 *     servo blocks plus the out_mode byte and its padding (alignment of the servo block, <= 8);
 *  4. a period runs: the controlled joint is commanded in voltage mode, the other off.
 * Behaviour of this image against the full one, command for command: `make pil-size` runs it in
 * QEMU; docs/laws.md. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"

#if !defined(APP_LAWS_JOINT_Q) || APP_LAWS_F32 || !APP_LAWS_JOINT || APP_LAWS_CT_FF
#error "test_laws_joint_q must be compiled with -DAPP_LAWS_JOINT_Q (Makefile)"
#endif

/* Problem 8.5 gains of scenarios/p8_5_q.ini (K_P 25, K_V 8, T_V = T_m = 7.2 s, k_m 2). */
static void cfg_joint(app_config_t *c, app_ctl_kind_t kind, app_arith_t arith)
{
    app_config_default(c);
    c->ctl = kind;
    c->arith = arith;
    c->joint_mask = 1u;
    c->servo[0].kp = 25.0f;
    c->servo[0].kv = 8.0f;
    c->servo[0].tv_s = 7.2f;
    c->servo[0].km_rad_v_s = 2.0f;
    c->servo[0].tm_s = 7.2f;
    c->servo[0].u_max = 1000.0f;
    c->servo[0].ka = 1.0f;        /* 8.6 */
    c->servo[0].ta_s = 7.2f;
    c->servo[0].kf_rad_s = 100.0f;
}

static void test_other_families_refused(void **state)
{
    (void)state;
    static const app_ctl_kind_t others[] = {
        app_ctl_ct_ff,     app_ctl_pd_gravity, app_ctl_inverse_dynamics, app_ctl_robust,
        app_ctl_adaptive,  app_ctl_impedance,  app_ctl_hybrid,           app_ctl_base_posture,
        app_ctl_base_cartesian, app_ctl_base_play, app_ctl_current_pi,
    };
    app_t a;
    app_config_t c;
    for (size_t i = 0; i < sizeof others / sizeof others[0]; ++i) {
        for (int ar = 0; ar <= 1; ++ar) {
            cfg_joint(&c, others[i], ar ? app_arith_q16_16 : app_arith_f32);
            assert_int_equal(app_init(&a, &c), app_err_kind);
        }
        /* the name stays known (logs of a refused configuration) */
        assert_string_not_equal(app_ctl_name(others[i]), "?");
    }
}

static void test_joint_arith(void **state)
{
    (void)state;
    static const app_ctl_kind_t joint[] = {app_ctl_zero, app_ctl_joint_pos_pi,
                                           app_ctl_joint_pos_vel, app_ctl_joint_pos_vel_acc};
    app_t a;
    app_config_t c;
    for (size_t i = 0; i < sizeof joint / sizeof joint[0]; ++i) {
        cfg_joint(&c, joint[i], app_arith_f32);
        assert_int_equal(app_init(&a, &c), app_err_arith);
        cfg_joint(&c, joint[i], app_arith_q16_16);
        assert_int_equal(app_init(&a, &c), app_ok);
    }
}

/* The joint image's law state is the two Q16.16 servos and the dispatcher's own fields: out_mode
 * and the multi-rate hold (law_ran, u_law[APP_MAX_JOINTS]: 2 floats), with padding: at most 8 +
 * 2 x 4 bytes more than the servos. A float servo or another family's block would add hundreds. */
static void test_state_blocks(void **state)
{
    (void)state;
    assert_true(sizeof(app_ctl_state_t) <= 2u * sizeof(app_servo_q16_16_t) + 8u +
                                               APP_MAX_JOINTS * sizeof(float));
}

static void test_one_period(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_joint(&c, app_ctl_joint_pos_vel, app_arith_q16_16);
    assert_int_equal(app_init(&a, &c), app_ok);
    wire_state_t in;
    memset(&in, 0, sizeof in);
    wire_cmd_t out;
    app_step(&a, &in, 0u, &out);
    assert_int_equal(out.mode[0], wire_mode_voltage);
    assert_int_equal(out.mode[1], wire_mode_off);
    assert_int_equal(a.fault_bits, 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_other_families_refused),
        cmocka_unit_test(test_joint_arith),
        cmocka_unit_test(test_state_blocks),
        cmocka_unit_test(test_one_period),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
