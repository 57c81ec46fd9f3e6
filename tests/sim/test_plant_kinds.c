/* host_sim/plant_ops.h: the kind table plant.c dispatches through (white-box: the internal
 * header). Every bound here is exact: the table is data (names, sizes, pointers) and the checks
 * are integer counts or copies of the configured initial state (no arithmetic), so equality is
 * the only right bound. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "host_sim/plant_ops.h"

/* Exact equality of doubles without -Wfloat-equal (the values are copies, not computations). */
static int same(double a, double b)
{
    return a >= b && a <= b;
}

/* Every kind has a complete row: its name (docs/scenario-format.md's [plant] kind) round-trips,
 * its sizes fit plant_t, every required operation is set; nothing outside the enum has one. */
static void test_every_kind_has_a_row(void **state)
{
    static const char *const names[plant_kind_count] = {"arm2", "joint", "motor", "base",
                                                        "planar3_kin", "scara_kin", "scara"};
    int k;
    (void)state;
    for (k = 0; k < (int)plant_kind_count; ++k) {
        const plant_ops_t *ops = plant_ops_of((plant_kind_t)k);
        assert_non_null(ops);
        assert_string_equal(ops->name, names[k]);
        assert_string_equal(plant_kind_name((plant_kind_t)k), names[k]);
        assert_int_equal(plant_kind_from_name(names[k]), k);
        assert_true(ops->nx >= 1 && ops->nx <= PLANT_MAX_NX);
        assert_true(ops->n_act >= 1 && ops->n_act <= PLANT_MAX_ACT);
        /* the joints on the wire: 2 for the two-joint and one-input kinds, else n_act */
        assert_true(ops->n_joints == (ops->n_act <= 2 ? 2 : ops->n_act));
        assert_int_equal(plant_kind_joints((plant_kind_t)k), ops->n_joints);
        assert_non_null(ops->check);
        assert_non_null(ops->input_mode);
        assert_non_null(ops->rated_limit);
        assert_non_null(ops->init);
        assert_non_null(ops->reset);
        assert_non_null(ops->advance);
        assert_non_null(ops->sense);
    }
    assert_null(plant_ops_of(plant_kind_count));
    assert_null(plant_ops_of((plant_kind_t)-1));
    assert_null(plant_kind_name(plant_kind_count));
    assert_int_equal(plant_kind_from_name("arm3"), -1);
    assert_int_equal(plant_kind_from_name(""), -1);
    assert_int_equal(plant_kind_from_name(NULL), -1);
}

/* A kind outside the table is refused by the check and by init. */
static void test_unknown_kind_refused(void **state)
{
    plant_config_t cfg;
    plant_t p;
    (void)state;
    plant_config_default(&cfg);
    cfg.kind = plant_kind_count;
    assert_int_equal(plant_config_check(&cfg), -1);
    assert_int_equal(plant_init(&p, &cfg), -1);
}

/* Through the table: every kind inits with the defaults, takes nx from its row, starts at the
 * configured initial state, and reads only its n_act inputs (an input past them, even of the
 * wrong mode, is not counted); its first input of the wrong mode is counted once. */
static void test_every_kind_through_the_table(void **state)
{
    int k;
    (void)state;
    for (k = 0; k < (int)plant_kind_count; ++k) {
        const plant_ops_t *ops = plant_ops_of((plant_kind_t)k);
        plant_config_t cfg;
        plant_t p;
        plant_sensors_t s;
        plant_input_t in;
        plant_in_mode_t wrong;
        plant_config_default(&cfg);
        cfg.kind = (plant_kind_t)k;
        wrong = ops->input_mode(&cfg) == plant_in_velocity ? plant_in_torque : plant_in_velocity;
        cfg.q0_rad[0] = 0.25;
        cfg.q0_rad[1] = -0.5;
        assert_int_equal(plant_init(&p, &cfg), 0);
        assert_int_equal(p.nx, ops->nx);
        plant_sense(&p, &s);
        assert_true(same(s.truth.q_rad[0], 0.25));
        assert_true(same(s.truth.q_rad[1], ops->n_act >= 2 ? -0.5 : 0.0));
        memset(&in, 0, sizeof in);
        in.act[ops->n_act - 1].mode = wrong;
        if (ops->n_act < PLANT_MAX_ACT) {
            in.act[ops->n_act].mode = wrong; /* not read */
        }
        plant_step(&p, &in);
        assert_int_equal(p.err.bad_input_mode, 1);
        assert_int_equal(p.err.bad_input_value, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_kind_has_a_row),
        cmocka_unit_test(test_unknown_kind_refused),
        cmocka_unit_test(test_every_kind_through_the_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
