/* host_sim/plant_wire.h: the one mapping plant sensors -> wire_state_t and wire_cmd_t -> plant
 * input that `host_sim serve` and the in-process harness share. Black-box through the header;
 * references are computed here from the definitions (two's complement, int16 saturation,
 * round-half-away quantization of sensors.h), not by calling the code under test twice. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "host_sim/plant_wire.h"

/* Exact equality of doubles without -Wfloat-equal (the values are copies, not computations). */
static int same(double a, double b)
{
    return a >= b && a <= b;
}

static plant_t *new_plant(plant_kind_t kind)
{
    plant_config_t cfg;
    plant_config_default(&cfg);
    cfg.kind = kind;
    plant_t *p = malloc(sizeof *p);
    assert_non_null(p);
    assert_int_equal(plant_init(p, &cfg), 0);
    return p;
}

/* Counter words: every boundary of the uint32 -> int32 two's complement map is exact (an
 * integer map: equality is the only right bound), and the other fields are left alone. */
static void test_counter_words_and_untouched_fields(void **state)
{
    (void)state;
    plant_t *p = new_plant(plant_kind_arm2);
    static const uint32_t in[] = {0u, 1u, 0x7FFFFFFFu, 0x80000000u, 0x80000001u, 0xFFFFFFFFu};
    static const int32_t want[] = {0, 1, INT32_MAX, INT32_MIN, INT32_MIN + 1, -1};
    for (size_t i = 0; i < sizeof in / sizeof in[0]; ++i) {
        plant_sensors_t s;
        memset(&s, 0, sizeof s);
        s.enc_incr_counts[0] = in[i];
        s.wheel_counts[1] = in[i];
        s.enc_gray[0] = 0xABCD1234u; /* a word wider than 16 bits: low 16 bits on the wire */
        wire_state_t w;
        memset(&w, 0, sizeof w);
        w.seq = 11u;
        w.cmd_seq = 22u;
        w.t_send_ns = 33u;
        w.status = 0x44u;
        plant_wire_state(p, &s, &w);
        assert_int_equal(w.enc_incr_counts[0], want[i]);
        assert_int_equal(w.wheel_counts[1], want[i]);
        assert_int_equal(w.enc_gray[0], 0x1234u);
        /* the caller's fields, untouched */
        assert_int_equal(w.seq, 11u);
        assert_int_equal(w.cmd_seq, 22u);
        assert_true(w.t_send_ns == 33u);
        assert_int_equal(w.status, 0x44u);
    }
    free(p);
}

/* Force counts saturate to int16 (exact). Arm kind: channel 0 stays the force sensor. */
static void test_force_saturates_to_int16(void **state)
{
    (void)state;
    plant_t *p = new_plant(plant_kind_arm2);
    static const int32_t in[] = {-100000, -32769, -32768, 0, 32767, 32768, 100000};
    static const int16_t want[] = {-32768, -32768, -32768, 0, 32767, 32767, 32767};
    static const int16_t want_neg[] = {32767, 32767, 32767, 0, -32767, -32768, -32768};
    for (size_t i = 0; i < sizeof in / sizeof in[0]; ++i) {
        plant_sensors_t s;
        memset(&s, 0, sizeof s);
        s.force_raw[0] = in[i];
        s.force_raw[1] = -in[i];
        s.truth.i_a_a[0] = 1.0; /* must NOT appear on channel 0 of the arm */
        wire_state_t w;
        plant_wire_state(p, &s, &w);
        assert_int_equal(w.force_raw[0], want[i]);
        assert_int_equal(w.force_raw[1], want_neg[i]);
    }
    free(p);
}

/* Motor kind: channel 0 = armature current in counts of force_lsb_n, rounded half away from
 * zero, saturated at range_n / lsb_n (sensors.h), then at int16; channel 1 stays the force. No
 * noise here, so the count is exact. */
static void test_motor_channel0_is_the_current(void **state)
{
    (void)state;
    plant_config_t cfg;
    plant_config_default(&cfg);
    cfg.kind = plant_kind_motor;
    cfg.force.lsb_n = 1e-4;   /* 0.1 mA per count */
    cfg.force.range_n = 3.0;  /* +/- 30000 counts */
    cfg.force.noise_std_n = 0.0;
    plant_t *p = malloc(sizeof *p);
    assert_non_null(p);
    assert_int_equal(plant_init(p, &cfg), 0);
    /* i, expected counts: 1.23456 A -> 12345.6 -> 12346; -0.00006 A = -0.6 count -> -1;
     * 2.5 A -> 25000; +/-7 A -> the range, +/-30000 */
    static const double i_a[] = {1.23456, -0.00006, 2.5, 7.0, -7.0};
    static const int16_t want[] = {12346, -1, 25000, 30000, -30000};
    for (size_t k = 0; k < sizeof i_a / sizeof i_a[0]; ++k) {
        plant_sensors_t s;
        memset(&s, 0, sizeof s);
        s.truth.i_a_a[0] = i_a[k];
        s.force_raw[0] = 777; /* the (absent) force sensor's reading: replaced */
        s.force_raw[1] = -5;
        wire_state_t w;
        plant_wire_state(p, &s, &w);
        assert_int_equal(w.force_raw[0], want[k]);
        assert_int_equal(w.force_raw[1], -5);
    }
    free(p);
}

/* With noise, the current channel draws from the plant's PRNG (documented: part of the
 * deterministic sequence): call k gives exactly the counts of the k-th sensors_force_counts on a
 * PRNG seeded like the plant (plant_init seeds it with cfg.seed), for 200 calls (exact: the same
 * draws in the same order; a different order or a private PRNG fails within a few calls, since
 * the noise std is 10 counts). */
static void test_motor_noise_draws_from_the_plant_rng(void **state)
{
    (void)state;
    plant_config_t cfg;
    plant_config_default(&cfg);
    cfg.kind = plant_kind_motor;
    cfg.seed = 42u;
    cfg.force.lsb_n = 1e-4;
    cfg.force.range_n = 3.0;
    cfg.force.noise_std_n = 1e-3;
    plant_t *p = malloc(sizeof *p);
    assert_non_null(p);
    assert_int_equal(plant_init(p, &cfg), 0);
    sensors_rng_t ref;
    sensors_rng_seed(&ref, cfg.seed);
    int differs_from_noise_free = 0;
    for (int k = 0; k < 200; ++k) {
        plant_sensors_t s;
        memset(&s, 0, sizeof s);
        s.truth.i_a_a[0] = 0.5 + 0.001 * k;
        wire_state_t w;
        plant_wire_state(p, &s, &w);
        assert_int_equal(w.force_raw[0], sensors_force_counts(&cfg.force, s.truth.i_a_a[0], &ref));
        differs_from_noise_free |= w.force_raw[0] != (int16_t)lround(s.truth.i_a_a[0] / 1e-4);
    }
    assert_true(differs_from_noise_free); /* the noise is on: the test is not vacuous */
    free(p);
}

/* Commands: mode and value copied per actuator (float -> double is exact: equality is the
 * bound); an out-of-range mode is passed on, and plant_step then counts it and acts as off. */
static void test_input_mapping(void **state)
{
    (void)state;
    wire_cmd_t c;
    memset(&c, 0, sizeof c);
    c.mode[0] = (uint8_t)wire_mode_torque;
    c.mode[1] = (uint8_t)wire_mode_velocity;
    c.u[0] = 1.25f;
    c.u[1] = -3.0e-7f;
    plant_input_t in;
    plant_t *p = new_plant(plant_kind_arm2); /* torque drive: accepts torque only */
    assert_int_equal(plant_wire_input(p, &c, &in), 0);
    assert_int_equal(in.act[0].mode, plant_in_torque);
    assert_int_equal(in.act[1].mode, plant_in_velocity);
    assert_true(same(in.act[0].value, (double)1.25f));
    assert_true(same(in.act[1].value, (double)-3.0e-7f));

    c.mode[0] = 200u;
    c.mode[1] = (uint8_t)wire_mode_torque;
    assert_int_equal(plant_wire_input(p, &c, &in), 0);
    plant_step(p, &in);
    assert_int_equal(p->err.bad_input_mode, 1u);
    assert_true(same(p->u[0], 0.0)); /* acts as off */
    assert_true(same(p->u[1], (double)-3.0e-7f));

    plant_wire_input_off(&in);
    for (unsigned j = 0; j < PLANT_MAX_ACT; ++j) {
        assert_int_equal(in.act[j].mode, plant_in_off);
        assert_true(same(in.act[j].value, 0.0));
    }
    free(p);
}

/* Range check: |u| > cmd_limit (default 8000, docs/scenario-format.md), NaN or inf in any
 * actuator that is not off rejects the whole command: both actuators off with value 0 (exact
 * equality is the bound: plant_wire_input_off writes 0.0), one count per rejected command, return
 * 1. |u| == cmd_limit and anything on an off actuator pass (the limit is inclusive, off ignores
 * its value). The boundary values are exact floats (8000, 8000.0005 rounds to 8000.00049 > 8000). */
static void test_input_range_check(void **state)
{
    (void)state;
    plant_t *p = new_plant(plant_kind_arm2);
    assert_true(same(p->cfg.cmd_limit, 8000.0)); /* the documented default */
    const float bad[] = {8000.0005f, -1e30f, NAN, INFINITY, -INFINITY};
    uint32_t expect = 0;
    for (unsigned b = 0; b < sizeof bad / sizeof bad[0]; ++b) {
        for (unsigned j = 0; j < (unsigned)plant_kind_joints(plant_kind_arm2); ++j) {
            wire_cmd_t c;
            memset(&c, 0, sizeof c);
            c.mode[0] = c.mode[1] = (uint8_t)wire_mode_torque;
            c.u[0] = c.u[1] = 1.0f;
            c.u[j] = bad[b];
            plant_input_t in;
            assert_int_equal(plant_wire_input(p, &c, &in), 1);
            expect++;
            assert_int_equal(p->err.cmd_rejected, expect);
            for (unsigned i = 0; i < PLANT_MAX_ACT; ++i) {
                assert_int_equal(in.act[i].mode, plant_in_off);
                assert_true(same(in.act[i].value, 0.0));
            }
        }
    }
    wire_cmd_t c;
    memset(&c, 0, sizeof c);
    c.mode[0] = (uint8_t)wire_mode_torque;
    c.u[0] = -8000.0f;       /* at the limit: accepted */
    c.u[1] = NAN;            /* off actuator: value ignored */
    plant_input_t in;
    assert_int_equal(plant_wire_input(p, &c, &in), 0);
    assert_int_equal(p->err.cmd_rejected, expect);
    assert_true(same(in.act[0].value, -8000.0));
    /* a joint beyond the kind's (arm2: 2) is not read: a bad value there rejects nothing, and
     * the input has it off */
    c.mode[2] = (uint8_t)wire_mode_torque;
    c.u[2] = NAN;
    assert_int_equal(plant_wire_input(p, &c, &in), 0);
    assert_int_equal(p->err.cmd_rejected, expect);
    assert_int_equal(in.act[2].mode, plant_in_off);
    c.mode[2] = (uint8_t)wire_mode_off;
    /* a tighter limit from the scenario key */
    p->cfg.cmd_limit = 24.0;
    c.u[0] = 24.5f;
    assert_int_equal(plant_wire_input(p, &c, &in), 1);
    free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counter_words_and_untouched_fields),
        cmocka_unit_test(test_force_saturates_to_int16),
        cmocka_unit_test(test_motor_channel0_is_the_current),
        cmocka_unit_test(test_motor_noise_draws_from_the_plant_rng),
        cmocka_unit_test(test_input_mapping),
        cmocka_unit_test(test_input_range_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
