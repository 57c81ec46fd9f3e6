/*
 * tests/pil/test_pil_config.c - the bare-metal image's generated configuration
 * (firmware/port/mps2_an386/pil_config.h) equals what the Linux controller's parser loads, for
 * every scenario in scenarios/ that loads: pil_gen_config --table wrote one function per
 * scenario (build/pil/gen/all_configs.c, compiled here on the host); each must give an
 * app_config_t byte-identical (memcmp: padding included, both start from app_config_default) to
 * ctl_scenario_load_port's and the same watchdog_periods (the run length, round(duration_s /
 * 1 ms), is not checked here). Bound: exact (the generator writes
 * floats as exact hexadecimal literals).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/port/host/ctl_scenario.h"
#include "firmware/port/mps2_an386/pil_config.h"

static void test_every_scenario_equal(void **state)
{
    (void)state;
    assert_true(pil_config_table_n >= 20u); /* scenarios/ has 26 controller scenarios */
    for (unsigned i = 0u; i < pil_config_table_n; ++i) {
        const pil_config_entry_t *e = &pil_config_table[i];
        app_config_t want, got;
        ctl_scenario_port_t port;
        pil_port_cfg_t pp;
        char err[512];
        memset(&want, 0xA5, sizeof want);
        memset(&got, 0x5A, sizeof got);
        assert_int_equal(ctl_scenario_load_port(e->path, &want, &port, err, sizeof err),
                         ctl_scenario_ok);
        e->get(&got, &pp);
        if (memcmp(&want, &got, sizeof want) != 0) {
            fail_msg("%s: generated app_config_t differs from ctl_scenario_load_port's", e->path);
        }
        assert_int_equal(pp.watchdog_periods, port.watchdog_periods);
    }
}

/* A changed value must show: the comparison above is not vacuous. */
static void test_difference_detected(void **state)
{
    (void)state;
    app_config_t want, got;
    pil_port_cfg_t pp;
    char err[512];
    const pil_config_entry_t *e = &pil_config_table[0];
    assert_int_equal(ctl_scenario_load(e->path, &want, err, sizeof err), ctl_scenario_ok);
    e->get(&got, &pp);
    got.servo[1].u_max = got.servo[1].u_max * 0.5f + 1.0f;
    assert_true(memcmp(&want, &got, sizeof want) != 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_scenario_equal),
        cmocka_unit_test(test_difference_detected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
