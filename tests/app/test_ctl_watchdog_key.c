/*
 * tests/app/test_ctl_watchdog_key.c - the port's scenario key [controller] watchdog_periods
 * (firmware/port/host/ctl_scenario.h, ctl_scenario_load_port): read into ctl_scenario_port_t,
 * 0 when absent, range 1..10000 with ONE error line naming file, line, section and key
 * otherwise, and the shipped lossy-link scenario carries its chosen N. Exact checks: a parser's
 * output is an integer or a string, nothing to round.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "firmware/port/host/ctl_scenario.h"

/* A scenario the app accepts (the law "zero" needs nothing else). */
#define BASE "[controller]\nkind = zero\n"

static void test_key_read_and_absent(void **state)
{
    (void)state;
    app_config_t c;
    ctl_scenario_port_t port;
    char err[256];
    assert_int_equal(ctl_scenario_load_string_port(BASE "watchdog_periods = 15\n", "a.ini", &c,
                                                   &port, err, sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(port.watchdog_periods, 15); /* the value given */
    assert_int_equal(ctl_scenario_load_string_port(BASE, "b.ini", &c, &port, err, sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(port.watchdog_periods, 0); /* absent: 0, the controller keeps its 3 */
    /* both ends of the range */
    assert_int_equal(ctl_scenario_load_string_port(BASE "watchdog_periods = 1\n", "c.ini", &c,
                                                   &port, err, sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(port.watchdog_periods, 1);
    assert_int_equal(ctl_scenario_load_string_port(BASE "watchdog_periods = 10000\n", "d.ini",
                                                   &c, &port, err, sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(port.watchdog_periods, 10000);
    /* the plain loaders still accept the key (it is not an unknown key there) */
    assert_int_equal(ctl_scenario_load_string(BASE "watchdog_periods = 7\n", "e.ini", &c, err,
                                              sizeof err),
                     ctl_scenario_ok);
}

static void test_key_bad_values(void **state)
{
    (void)state;
    static const char *const bad[] = {"0", "10001", "-3", "abc", "3.5", "15 periods"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        char text[128], err[256];
        app_config_t c;
        ctl_scenario_port_t port;
        (void)snprintf(text, sizeof text, BASE "watchdog_periods = %s\n", bad[i]);
        assert_int_equal(ctl_scenario_load_string_port(text, "w.ini", &c, &port, err, sizeof err),
                         ctl_scenario_err_syntax);
        /* one line: file:line (the key is on line 3), section, key, the range, the value */
        assert_non_null(strstr(err, "w.ini:3: [controller] watchdog_periods: expected an integer "
                                    "in 1..10000"));
        assert_non_null(strstr(err, bad[i]));
        assert_null(strchr(err, '\n'));
    }
}

static void test_shipped_loss_scenario(void **state)
{
    (void)state;
    app_config_t c;
    ctl_scenario_port_t port;
    char err[256];
    /* scenarios/p8_11_loss5.ini chooses N = 15 (its header gives the arithmetic) */
    assert_int_equal(ctl_scenario_load_port("scenarios/p8_11_loss5.ini", &c, &port, err,
                                            sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(port.watchdog_periods, 15);
    /* and the lossless original leaves the default */
    assert_int_equal(ctl_scenario_load_port("scenarios/p8_11_gains_b.ini", &c, &port, err,
                                            sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(port.watchdog_periods, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_key_read_and_absent),
        cmocka_unit_test(test_key_bad_values),
        cmocka_unit_test(test_shipped_loss_scenario),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
