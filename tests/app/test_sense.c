/* The sensing module of firmware/app (sense.h) through its own API, without app_step: set-up
 * errors, the start turn, jump rejection (held angle), the velocity of both twins and the
 * periods it is spread over, the cross-check's M consecutive periods, restart. One
 * sense_step_* call senses both joints; here both get the same words (joint 1's events checked
 * apart where its configuration differs).
 *
 * The encoder words are made here from a count by the Gray formula word = c ^ (c >> 1) (the
 * sensor's, host_sim/sensors.h), independent of the firmware's decoding. Default encoder
 * (app_config_default): 16 bits on the joint, gear_enc 1, offset 0, dir +1, max jump 4096
 * counts. One absolute LSB = 2pi / 2^16 = 9.59e-5 rad; one Q16.16 LSB = 2^-16 = 1.53e-5 rad.
 * The app-level behaviour (latches, counters, the laws' view) stays in test_enc_xcheck.c,
 * test_fixed_sense.c and test_app.c. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "firmware/app/sense.h"

#define TWO_PI 6.283185307179586
#define ABS_LSB (TWO_PI / 65536.0)
#define Q_LSB (1.0 / 65536.0)

static uint16_t gray16(uint32_t c)
{
    c &= 0xFFFFu;
    return (uint16_t)((c ^ (c >> 1)) & 0xFFFFu);
}

/* One period of both joints with the same words (joint 1 a copy of joint 0 unless its encoder
 * configuration differs); returns the packed events (SENSE_EV_OF(ev, j)). */
static unsigned step2(app_sense_t s[APP_N_JOINTS], const app_enc_cfg_t e[APP_N_JOINTS], int fixed,
                      uint16_t gray, uint32_t incr, uint32_t n)
{
    wire_state_t in;
    memset(&in, 0, sizeof in);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        in.enc_gray[j] = gray;
        in.enc_incr_counts[j] = (int32_t)incr; /* < 2^31 in these tests */
    }
    return fixed ? sense_step_q16_16(s, e, APP_N_JOINTS, &in, n) : sense_step_f32(s, e, APP_N_JOINTS, &in, n);
}

/* Both joints set up alike (q_i, gear 1, arithmetic). */
static void init2(app_sense_t s[APP_N_JOINTS], const app_enc_cfg_t e[APP_N_JOINTS], float q_i,
                  int fixed)
{
    memset(s, 0, APP_N_JOINTS * sizeof s[0]);
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        assert_int_equal(sense_init(&s[j], &e[j], q_i, 1.0f, fixed), app_ok);
    }
}

static app_enc_cfg_t enc_default(void)
{
    app_config_t c;
    app_config_default(&c);
    return c.enc[0];
}

/* sense_init's own errors: a width the encoder block rejects (1 bit: the block needs >= 2,
 * app.c's range check lets 1..16 through) is app_err_encoder; a Q16.16 scale out of range
 * (block gear_ratio gear_enc / gear = 1e-4 < 1e-3) is app_err_arith, and only for the twin. */
static void test_init_errors(void **state)
{
    (void)state;
    app_sense_t s;
    app_enc_cfg_t e = enc_default();
    e.bits = 1u;
    e.max_jump_counts = 0u;
    memset(&s, 0, sizeof s);
    assert_int_equal(sense_init(&s, &e, 0.0f, 1.0f, 0), app_err_encoder);
    e = enc_default();
    memset(&s, 0, sizeof s);
    assert_int_equal(sense_init(&s, &e, 0.0f, 1e4f, 1), app_err_arith);
    memset(&s, 0, sizeof s);
    assert_int_equal(sense_init(&s, &e, 0.0f, 1e4f, 0), app_ok);
    assert_int_equal(s.started, 0);
    /* resolved cross-check: auto with the absolute velocity source is off; M default 3; tol
     * default 4 absolute + 2 incremental LSB (4096 cpr, incr_gear 1), to float rounding */
    assert_int_equal(s.xcheck_on, 0);
    assert_int_equal(s.xcheck_m, 3u);
    const double tol = 4.0 * ABS_LSB + 2.0 * TWO_PI / 4096.0;
    assert_true(fabs((double)s.xcheck_tol_rad - tol) <= 1e-6 * tol);
}

/* First sample: the turn nearest to q_i. q_i = 3 turns + 0.5 rad, the word of 0.5 rad: the float
 * angle is 3 * 2pi + floor(0.5 / LSB) LSB, within one absolute LSB of q_i (floor quantization)
 * plus float rounding of ~19 rad (2 ulp = 3.8e-6); the Q16.16 twin within one absolute LSB plus
 * its own rounding (2 Q16.16 LSB: the block's angle and the offset). Velocity 0 on the first
 * sample (no difference yet). */
static void test_start_turn(void **state)
{
    (void)state;
    const double q_i = 3.0 * TWO_PI + 0.5;
    const uint32_t c = (uint32_t)floor(0.5 / ABS_LSB);
    const app_enc_cfg_t e[APP_N_JOINTS] = {enc_default(), enc_default()};
    for (int fixed = 0; fixed <= 1; ++fixed) {
        app_sense_t s[APP_N_JOINTS];
        init2(s, e, (float)q_i, fixed);
        assert_int_equal(step2(s, e, fixed, gray16(c), 0u, 1u), 0u);
        for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
            if (fixed) {
                assert_true(fabs((double)s[j].th_q16_16 * Q_LSB - q_i) <= ABS_LSB + 2.0 * Q_LSB);
                assert_int_equal(s[j].thd_q16_16, 0);
            } else {
                assert_true(fabs((double)s[j].q_rad - q_i) <= ABS_LSB + 4e-6);
                assert_true(fabs((double)s[j].qd_rad_s) <= 0.0);
            }
            assert_int_equal(s[j].started, 1);
        }
    }
}

/* A jump of max_jump_counts + 1 = 4097 counts in one period is rejected: SENSE_EV_REJECT, the
 * angle and the velocity held bit for bit (the block holds its last good output); the next
 * sample near the last good one is accepted again. */
static void test_jump_rejected(void **state)
{
    (void)state;
    const app_enc_cfg_t e[APP_N_JOINTS] = {enc_default(), enc_default()};
    const unsigned both = SENSE_EV_REJECT | (SENSE_EV_REJECT << SENSE_EV_BITS);
    for (int fixed = 0; fixed <= 1; ++fixed) {
        app_sense_t s[APP_N_JOINTS];
        init2(s, e, 0.0f, fixed);
        const uint32_t c0 = 1000u;
        assert_int_equal(step2(s, e, fixed, gray16(c0), 0u, 1u), 0u);
        assert_int_equal(step2(s, e, fixed, gray16(c0 + 10u), 0u, 1u), 0u);
        const float q = s[0].q_rad, qd = s[0].qd_rad_s;
        const q16_16_t th = s[0].th_q16_16, thd = s[0].thd_q16_16;
        assert_int_equal(step2(s, e, fixed, gray16(c0 + 10u + 4097u), 0u, 1u), both);
        if (fixed) {
            assert_int_equal(s[0].th_q16_16, th);
            assert_int_equal(s[0].thd_q16_16, thd);
        } else {
            assert_memory_equal(&s[0].q_rad, &q, sizeof q);
            assert_memory_equal(&s[0].qd_rad_s, &qd, sizeof qd);
        }
        assert_int_equal(step2(s, e, fixed, gray16(c0 + 20u), 0u, 1u), 0u);
    }
}

/* Velocity (absolute source, no filter): 10 counts per period = 10 LSB / 1 ms = 0.95874 rad/s;
 * the same 10 counts after n_periods = 2 (one held period) are half that. Float within 1e-5
 * relative (float differences of ~0.1 rad angles); Q16.16 within 2 LSB (the block's rounding of
 * the count difference times its gain, and of the 1/n division). */
static void test_velocity(void **state)
{
    (void)state;
    const app_enc_cfg_t e[APP_N_JOINTS] = {enc_default(), enc_default()};
    const double w = 10.0 * ABS_LSB / 1e-3;
    for (int fixed = 0; fixed <= 1; ++fixed) {
        app_sense_t s[APP_N_JOINTS];
        init2(s, e, 0.0f, fixed);
        for (uint32_t k = 0; k < 3u; ++k) {
            const uint32_t n = (k == 2u) ? 2u : 1u;
            assert_int_equal(step2(s, e, fixed, gray16(100u + 10u * k), 0u, n), 0u);
        }
        const double got = fixed ? (double)s[0].thd_q16_16 * Q_LSB : (double)s[0].qd_rad_s;
        if (fixed) {
            assert_true(fabs(got - w / 2.0) <= 2.0 * Q_LSB);
        } else {
            assert_true(fabs(got - w / 2.0) <= 1e-5 * w);
        }
    }
}

/* Cross-check on (xcheck on, incremental source, 4096 cpr, incr_gear 1): the absolute word stuck
 * at its start value while the counter advances 100 counts per period (0.153 rad per period,
 * far beyond tol = 4 x 9.6e-5 + 2 x 1.53e-3 = 3.45e-3 rad from the first moved period on): no event for periods 1 and 2
 * beyond tol, SENSE_EV_XCHECK from the 3rd (M = 3) on; the run restarts at 0 after sense_restart
 * (its start sample is a new reference). Both twins. */
static void test_xcheck_m_periods(void **state)
{
    (void)state;
    app_enc_cfg_t e[APP_N_JOINTS] = {enc_default(), enc_default()};
    e[0].vel_source = app_vel_incremental;
    e[0].xcheck = app_xcheck_on;
    e[1].vel_source = app_vel_incremental;
    e[1].xcheck = app_xcheck_off; /* joint 1: same words, no cross-check: never an event */
    for (int fixed = 0; fixed <= 1; ++fixed) {
        app_sense_t s[APP_N_JOINTS];
        init2(s, e, 0.0f, fixed);
        assert_int_equal(s[0].xcheck_on, 1);
        assert_int_equal(s[1].xcheck_on, 0);
        for (int round = 0; round < 2; ++round) {
            for (uint32_t k = 0; k < 6u; ++k) {
                const unsigned ev = step2(s, e, fixed, gray16(5u), 100u * k, 1u);
                assert_int_equal(SENSE_EV_OF(ev, 0), (k >= 3u) ? SENSE_EV_XCHECK : 0u);
                assert_int_equal(SENSE_EV_OF(ev, 1), 0u);
            }
            sense_restart(&s[0]);
            sense_restart(&s[1]);
            assert_int_equal(s[0].started, 0);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_errors),     cmocka_unit_test(test_start_turn),
        cmocka_unit_test(test_jump_rejected),   cmocka_unit_test(test_velocity),
        cmocka_unit_test(test_xcheck_m_periods),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
