/*
 * tests/common/conf_util.h - loading a scenario into the in-process closed loop
 * (tools/harness/harness.h) for the CMocka conformance tests (tests/loop/test_conf_*.c,
 * tests/loop/test_fixed_sense.c). Header only (static inline); include it after <cmocka.h>: a
 * failure here fails the calling test with the loader's message. Scenario paths are relative to
 * the repository root (tools/run_tests.sh runs the tests from there).
 *
 * Every harness_t is calloc'ed (it is large: plant and app) and owned by the caller; the tests do
 * not free them (one process per test file).
 */
#ifndef TESTS_COMMON_CONF_UTIL_H
#define TESTS_COMMON_CONF_UTIL_H

#include <stdlib.h>

#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tools/harness/harness.h"

/* Both parts of scenario file path: the plant's (host_sim/scenario.h) into *sc, the controller's
 * (firmware/port/host/ctl_scenario.h) into *ac, for a caller that patches them before
 * conf_init. Fails the test if either loader rejects the file. */
static inline void conf_load_cfg(const char *path, scenario_t *sc, app_config_t *ac)
{
    char err[512];
    assert_int_equal(scenario_load(path, sc, err, sizeof err), 0);
    assert_int_equal(ctl_scenario_load(path, ac, err, sizeof err), ctl_scenario_ok);
}

/* A new closed loop from the two configurations (harness_init); fails the test if it fails. */
static inline harness_t *conf_init(const plant_config_t *pc, const app_config_t *ac)
{
    harness_t *h = calloc(1u, sizeof *h);
    assert_non_null(h);
    assert_int_equal(harness_init(h, pc, ac), 0);
    return h;
}

/* A new closed loop from scenario file path as it is (harness_load, which also sets
 * h->duration_s); fails the test with harness_load's one-line message if it fails. */
static inline harness_t *conf_load(const char *path)
{
    harness_t *h = calloc(1u, sizeof *h);
    assert_non_null(h);
    char err[512];
    const int rc = harness_load(h, path, err, sizeof err);
    if (rc != 0) {
        fail_msg("%s", err);
    }
    return h;
}

#endif /* TESTS_COMMON_CONF_UTIL_H */
