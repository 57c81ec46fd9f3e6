/* Edges of the PID twins (firmware/core/pid.h) the other PID tests do not reach (the mutation
 * campaign, docs/mutants.md, found them unchecked). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "firmware/core/pid.h"

/* Conditional integration with a zero error. pid.h: the integrator is not updated when the raw
 * output is above u_max and e > 0 (or below u_min and e < 0): integrating would push deeper into
 * saturation. With e = 0 integrating changes nothing, so it is neither stopped nor clamped, and
 * err.sat_integral must not count; only the output clamp counts. Case: PI kp = 1, ki = 10,
 * limits +/- 1, at rest (I = 0), sp = y = 0 and a feedforward of +2 (then -2): u_raw = +/-2 is
 * clamped to +/-1 (sat_output + 1 per step), I stays 0 exactly. Both twins, exact counts and
 * outputs (+/-1 is exact in float and in Q16.16). */
static void test_aw_zero_error_not_counted(void **state)
{
    (void)state;
    const pid_cfg_t c = {1.0f, 10.0f, 0.0f, 0.0f, 1e-3f, -1.0f, 1.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    assert_int_equal(pid_f32_init(&f, &c), pid_status_ok);
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_ok);
    const float ff[2] = {2.0f, -2.0f};
    for (unsigned k = 0; k < 2u; ++k) {
        const float uf = pid_f32_step_ff(&f, 0.0f, 0.0f, ff[k]);
        const q16_16_t uq = pid_q16_16_step_ff(&q, 0, 0, (q16_16_t)(ff[k] * 65536.0f));
        assert_true(fabsf(uf - ff[k] / 2.0f) <= 0.0f);
        assert_int_equal(uq, (q16_16_t)(ff[k] / 2.0f * 65536.0f));
        assert_int_equal(f.err.sat_output, k + 1u);
        assert_int_equal(q.err.sat_output, k + 1u);
        assert_int_equal(f.err.sat_integral, 0u);
        assert_int_equal(q.err.sat_integral, 0u);
        assert_true(fabsf(f.integ) <= 0.0f);
        assert_true(q.integ_s == 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_aw_zero_error_not_counted),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
