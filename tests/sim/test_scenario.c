/* Tests of host_sim/scenario: good files load with the values given (exact: decimal literals
 * that strtod parses to the same double as the C literal; the pi forms of the number grammar), defaults stay where no key is given,
 * controller sections are skipped, and each kind of bad input gives exactly the expected
 * one-line message "FILE:LINE: [section] key: expected ..., got '...'". */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "host_sim/scenario.h"

static char path[64];

static void write_file(const char *text)
{
    int fd;
    FILE *f;
    strcpy(path, "/tmp/test_scenario_XXXXXX");
    fd = mkstemp(path);
    assert_true(fd >= 0);
    f = fdopen(fd, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* Loads text; returns the status and leaves the message in err. */
static int load_text(const char *text, scenario_t *s, char *err, size_t n)
{
    int rc;
    write_file(text);
    err[0] = '\0';
    rc = scenario_load(path, s, err, n);
    unlink(path);
    return rc;
}

static void expect_error(const char *text, int line, const char *rest)
{
    scenario_t s;
    char err[512], want[512];
    assert_int_equal(load_text(text, &s, err, sizeof(err)), -1);
    snprintf(want, sizeof(want), "%s:%d: %s", path, line, rest);
    assert_string_equal(err, want);
    assert_null(strchr(err, '\n')); /* one line */
}

static void test_good_file(void **state)
{
    scenario_t s;
    char err[512];
    (void)state;
    assert_int_equal(load_text("; comment\n"
                               "[plant]\nkind = arm2\ndrive = voltage\nplane = true\n"
                               "[controller]\nkp = 5\n"
                               "[controller.joint1]\nanything = at all\n"
                               "[trajectory.seg]\nq_f = 1\n"
                               "[sim]\nsubsteps = 20\nduration_s = 2.5\nseed = 42\n"
                               "[arm2]\nm_load_kg = 7.5\nf_v2_nm_s_rad = 3\n"
                               "[motor]\nr_a_ohm = 10\nl_a_h = 0\n"
                               "[initial]\nq1_rad = -0.25\n"
                               "[input]\nmode1 = voltage\nvalue1 = 1.5\n"
                               "[sensors]\nenc_bits = 12\n",
                               &s, err, sizeof(err)),
                     0);
    assert_int_equal(s.plant.kind, plant_kind_arm2);
    assert_int_equal(s.plant.arm_drive, arm2_plant_drive_voltage);
    assert_int_equal(s.plant.plane_enabled, 1);
    assert_int_equal(s.plant.substeps, 20);
    assert_true(s.duration_s >= 2.5 && s.duration_s <= 2.5);
    assert_true(s.plant.seed == 42u);
    assert_true(s.plant.arm.m_load_kg >= 7.5 && s.plant.arm.m_load_kg <= 7.5);
    assert_true(s.plant.arm.f_v_nm_s_rad[1] >= 3.0 && s.plant.arm.f_v_nm_s_rad[1] <= 3.0);
    assert_true(s.plant.motor.r_a_ohm >= 10.0 && s.plant.motor.r_a_ohm <= 10.0);
    assert_true(s.plant.q0_rad[0] >= -0.25 && s.plant.q0_rad[0] <= -0.25);
    assert_int_equal(s.input.act[0].mode, plant_in_voltage);
    assert_true(s.input.act[0].value >= 1.5 && s.input.act[0].value <= 1.5);
    assert_int_equal(s.plant.enc[0].bits, 12);
    assert_int_equal(s.plant.enc[1].bits, 12);
    /* a default left alone: book a1 = 1 m */
    assert_true(s.plant.arm.a1_m >= 1.0 && s.plant.arm.a1_m <= 1.0);
}

static void test_shipped_scenarios_load(void **state)
{
    static const char *const files[] = {
        "scenarios/plant/p5_2.ini", "scenarios/plant/p5_3.ini", "scenarios/p8_4.ini",
        "scenarios/p8_5.ini", "scenarios/plant/p8_11.ini", "scenarios/p8_12.ini",
        "scenarios/p9_3.ini",  "scenarios/p11_18.ini"};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(files) / sizeof(files[0]); ++i) {
        scenario_t s;
        char err[512];
        plant_t *p = malloc(sizeof(*p));
        assert_non_null(p);
        err[0] = '\0';
        if (scenario_load(files[i], &s, err, sizeof(err)) != 0) {
            print_error("%s\n", err);
            fail();
        }
        assert_int_equal(plant_init(p, &s.plant), 0);
        free(p);
    }
}

static void test_bad_inputs(void **state)
{
    (void)state;
    expect_error("[plant]\nkind = arm3\n", 2,
                 "[plant] kind: expected one of arm2, joint, motor, base, planar3_kin, scara_kin, scara, got 'arm3'");
    expect_error("[sim]\n\nsubsteps = 0\n", 3,
                 "[sim] substeps: expected an integer in [1, 10000], got '0'");
    expect_error("[arm2]\na1_m = 1\nm_l1_kg = -5\n", 3,
                 "[arm2] m_l1_kg: expected a number > 0, got '-5'");
    expect_error("[arm2]\ng_m_s2 = 9.81x\n", 2,
                 "[arm2] g_m_s2: expected a number >= 0, got '9.81x' (text after the number)");
    expect_error("[arm2]\nmass = 3\n", 2,
                 "[arm2] mass: expected a key of this section (docs/scenario-format.md), "
                 "got 'mass'");
    expect_error("; x\n[armm]\nm = 3\n", 3,
                 "[armm] m: expected a section of [plant] [sim] [initial] [input] [arm2] "
                 "[motor] [joint] [base] [plane] [sensors] [drive] [faults] [plan] or [controller*]/[trajectory*], "
                 "got '[armm]'");
    expect_error("[input]\nmode1 = current\n", 2,
                 "[input] mode1: expected one of off, voltage, torque, velocity, got 'current'");
    expect_error("[base]\nslip_l = 1\n", 2,
                 "[base] slip_l: expected a number in [0, 0.999999], got '1'");
    expect_error("[plant]\nplane = yes\n", 2,
                 "[plant] plane: expected one of true, false, 1, 0, got 'yes'");
    expect_error("[sim]\nseed = -1\n", 2,
                 "[sim] seed: expected an unsigned 64-bit integer, got '-1'");
    expect_error("[sim]\nseed = 1\nthis line has no equals sign\n", 3,
                 "expected '[section]', 'key = value' or a comment, got 'this line has no "
                 "equals sign'");
}

/* Line-level syntax errors are reported at their own line, and the FIRST error of the file is
 * the one reported (inih would go on past a bad line, and the message named a later key).
 * The line classes follow inih's ini_parse_stream (ini.h defaults, INI_MAX_LINE 200). */
static void test_syntax_errors(void **state)
{
    scenario_t s;
    char err[512];
    char longline[256];
    (void)state;
    /* unclosed header: not the later "[plant] period_s" of the section inih stays in */
    expect_error("[plant]\nkind = joint\n[sim\nperiod_s = 0.001\n", 3,
                 "expected ']' to close the section header, got '[sim'");
    /* an inline comment (';' after whitespace) hides the ']' from inih too */
    expect_error("[sim ; ]\nseed = 1\n", 1,
                 "expected ']' to close the section header, got '[sim ; ]'");
    /* syntax error first, bad key after it: the syntax error (line 2) */
    expect_error("[sim]\nno equals here\nbogus = 1\n", 2,
                 "expected '[section]', 'key = value' or a comment, got 'no equals here'");
    /* bad key first, syntax error after it: the key (line 2) */
    expect_error("[sim]\nbogus = 1\n[x\n", 2,
                 "[sim] bogus: expected a key of this section (docs/scenario-format.md), "
                 "got 'bogus'");
    /* an indented line after a key is inih's continuation of that value, not a header */
    expect_error("[sim]\nperiod_s = 0.001\n  [x\n", 3,
                 "[sim] period_s: expected a number in (0, 1], got '[x' (not a number)");
    /* control characters in echoed text are escaped: still one line */
    expect_error("[plant]\nkind = jo\rint\n", 2,
                 "[plant] kind: expected one of arm2, joint, motor, base, planar3_kin, scara_kin, scara, got 'jo\\rint'");
    expect_error("[plant]\nki\x01nd\n", 2,
                 "expected '[section]', 'key = value' or a comment, got 'ki\\x01nd'");
    /* inih's 200-byte buffer holds 198 characters and the '\n': 199 is an error, not split */
    memset(longline, 'x', sizeof longline);
    memcpy(longline, "; ", 2);
    longline[199] = '\n';
    longline[200] = '\0';
    expect_error(longline, 1, "expected a line of at most 198 characters, got a longer one");
    longline[198] = '\n';
    longline[199] = '\0';
    assert_int_equal(load_text(longline, &s, err, sizeof(err)), 0); /* 198: accepted */
    /* accepted forms: BOM on line 1, ':' separator, inline and '#' comments, CRLF endings */
    assert_int_equal(load_text("\xef\xbb\xbf[sim]\r\nseed: 7 ; c\r\n# c\r\n[plant] ; c\r\n"
                               "kind = joint\r\n",
                               &s, err, sizeof(err)),
                     0);
    assert_true(s.plant.seed == 7u);
    assert_int_equal(s.plant.kind, plant_kind_joint);
}

/* The plant reads numbers with the shared grammar (msgs/host/scenario_file.h): the pi forms
 * give the header's double expression exactly (bound: equality of the bits), a number error
 * names its reason, and a range error stays without one. */
static void test_pi_numbers(void **state)
{
    static const double pi = 3.14159265358979323846;
    const double want[3] = {-pi / 2.0, (3.0 * pi) / 4.0, pi};
    scenario_t s;
    char err[512];
    (void)state;
    assert_int_equal(load_text("[initial]\nq1_rad = -pi/2\nq2_rad = 3*pi/4\ntheta_rad = pi\n", &s,
                               err, sizeof(err)),
                     0);
    assert_memory_equal(&s.plant.q0_rad[0], &want[0], sizeof(double));
    assert_memory_equal(&s.plant.q0_rad[1], &want[1], sizeof(double));
    assert_memory_equal(&s.plant.pose0[2], &want[2], sizeof(double));
    expect_error("[initial]\nq1_rad = pi/0\n", 2,
                 "[initial] q1_rad: expected a finite number, got 'pi/0' (B is 0)");
    expect_error("[sim]\nperiod_s = 2*pi\n", 2,
                 "[sim] period_s: expected a number in (0, 1], got '2*pi'");
}

static void test_missing_file(void **state)
{
    scenario_t s;
    char err[512];
    (void)state;
    assert_int_equal(scenario_load("/nonexistent/x.ini", &s, err, sizeof(err)), -1);
    {   /* "FILE: cannot read the scenario file: REASON", REASON strerror's */
        char want[256];
        snprintf(want, sizeof want, "/nonexistent/x.ini: cannot read the scenario file: %s",
                 strerror(ENOENT));
        assert_string_equal(err, want);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good_file),
        cmocka_unit_test(test_shipped_scenarios_load),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_syntax_errors),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_pi_numbers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
