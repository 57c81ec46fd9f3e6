/* Tests of the scenario overrides (`--set SECTION.KEY=VALUE`): the split of the text
 * (msgs/host/scenario_file.h scenario_file_apply_sets), and, for both readers (host_sim/scenario.h
 * scenario_load_sets, firmware/port/host/ctl_scenario.h ctl_scenario_load_sets), that an
 * override means exactly what the line "KEY = VALUE" of [SECTION] appended to the file means:
 * the same value, and for a bad one the same error text after "[SECTION] KEY" (the override's
 * line starts "--set TEXT" instead of "FILE:LINE: [SECTION] KEY"). The reference for each case
 * is the reader itself on the file with the line appended, not a copy of its messages; the
 * bound of every assertion is equality (strings, exact floats and doubles). Also the option
 * level: proc_parse_opts keeps up to SCENARIO_SET_MAX overrides in order and refuses one more. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "msgs/host/proc.h"
#include "msgs/host/scenario_file.h"

#define BASE "scenarios/p8_5.ini" /* plant [joint] + [controller], [controller.joint1] kp = 25 */

/* ---------------------------------------------------------------- the split */
typedef struct {
    int calls;
    char sec[8][64], key[8][64], val[8][64];
} rec_t;

static int rec_handler(void *user, const char *section, const char *key, const char *value)
{
    rec_t *r = user;
    if (r->calls < 8) {
        snprintf(r->sec[r->calls], 64, "%s", section);
        snprintf(r->key[r->calls], 64, "%s", key);
        snprintf(r->val[r->calls], 64, "%s", value);
    }
    r->calls++;
    return 1;
}

static scenario_sets_t sets_of(const char *const *texts, size_t n)
{
    scenario_sets_t s;
    memset(&s, 0, sizeof s);
    for (size_t i = 0; i < n; ++i) {
        assert_int_equal(scenario_sets_add(&s, texts[i]), 0);
    }
    return s;
}

/* Section at the last '.' before the first '=', blanks dropped, the value kept whole. */
static void test_split(void **state)
{
    static const char *const t[] = {"controller.joint1.kp=6.25", " sim . seed = 0x10 ",
                                    "a.b=c=d", "controller.interaction.f_d_n=-pi/2"};
    const scenario_sets_t s = sets_of(t, 4);
    scenario_file_t f;
    rec_t r;
    (void)state;
    memset(&r, 0, sizeof r);
    scenario_file_init_string(&f, "");
    assert_int_equal(scenario_file_apply_sets(&f, &s, rec_handler, &r), 0);
    assert_int_equal(r.calls, 4);
    assert_string_equal(r.sec[0], "controller.joint1");
    assert_string_equal(r.key[0], "kp");
    assert_string_equal(r.val[0], "6.25");
    assert_string_equal(r.sec[1], "sim");
    assert_string_equal(r.key[1], "seed");
    assert_string_equal(r.val[1], "0x10");
    assert_string_equal(r.sec[2], "a");
    assert_string_equal(r.key[2], "b");
    assert_string_equal(r.val[2], "c=d");
    assert_string_equal(r.sec[3], "controller.interaction");
    assert_string_equal(r.key[3], "f_d_n");
    assert_string_equal(r.val[3], "-pi/2");
    assert_int_equal(f.failed, 0);
    assert_null(f.set); /* cleared after the overrides */
    assert_int_equal(scenario_file_apply_sets(&f, NULL, rec_handler, &r), 0);
    assert_int_equal(r.calls, 4);
}

/* A text that is not SECTION.KEY=VALUE: one line naming it (control characters escaped), the
 * overrides after it not applied, nothing applied once an error is recorded. */
static void test_malformed(void **state)
{
    static const char *const bad[] = {"nodot=1", "s.k", "=1", ".k=1", "s.=1", " . = 1", "a\rb.c"};
    static const char *const shown[] = {"nodot=1", "s.k", "=1", ".k=1", "s.=1", " . = 1",
                                        "a\\rb.c"};
    (void)state;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        const char *const t[] = {"sim.seed=1", bad[i], "sim.seed=2"};
        const scenario_sets_t s = sets_of(t, 3);
        scenario_file_t f;
        rec_t r;
        char want[160], err[400];
        memset(&r, 0, sizeof r);
        scenario_file_init_string(&f, "");
        assert_int_equal(scenario_file_apply_sets(&f, &s, rec_handler, &r), -1);
        assert_int_equal(r.calls, 1);
        snprintf(want, sizeof want, "--set %s: expected SECTION.KEY=VALUE, got '%s'", shown[i],
                 shown[i]);
        scenario_file_error(&f, "F.ini", err, sizeof err);
        assert_string_equal(err, want); /* no "F.ini:LINE: " for an override */
        assert_int_equal(scenario_file_apply_sets(&f, &s, rec_handler, &r), -1);
        assert_int_equal(r.calls, 1);
    }
}

static void test_sets_bound(void **state)
{
    scenario_sets_t s;
    (void)state;
    memset(&s, 0, sizeof s);
    for (int i = 0; i < SCENARIO_SET_MAX; ++i) {
        assert_int_equal(scenario_sets_add(&s, "sim.seed=1"), 0);
    }
    assert_int_equal(scenario_sets_add(&s, "sim.seed=1"), -1);
    assert_int_equal((int)s.n, SCENARIO_SET_MAX);
}

/* ---------------------------------------------------------------- both readers */
static char path[64];

/* BASE with text appended, as a temporary file (path). */
static void write_with(const char *text)
{
    FILE *in = fopen(BASE, "r");
    int fd, ch;
    FILE *out;
    assert_non_null(in);
    strcpy(path, "/tmp/test_scenario_sets_XXXXXX");
    fd = mkstemp(path);
    assert_true(fd >= 0);
    out = fdopen(fd, "w");
    assert_non_null(out);
    while ((ch = fgetc(in)) != EOF) {
        fputc(ch, out);
    }
    fputs(text, out);
    fclose(in);
    fclose(out);
}

/* The reader's error of the file line: its text from ": expected". */
static const char *rest(const char *err)
{
    const char *p = strstr(err, ": expected");
    assert_non_null(p);
    return p;
}

/* An override "SECTION.KEY=VALUE" and the line of the same meaning appended to the file. */
typedef struct {
    const char *set;
    const char *line; /* "[SECTION]\nKEY = VALUE\n", NULL: none */
} case_t;

static void test_controller_values(void **state)
{
    static const char *const t[] = {"controller.joint1.kp=6.25", "controller.joint1.kv=3*pi/4",
                                    "trajectory.joint1.tf_s=1.5", "controller.joint1.kp=7"};
    const scenario_sets_t s = sets_of(t, 4);
    app_config_t a, b;
    ctl_scenario_port_t pa, pb;
    char err[512] = "";
    (void)state;
    write_with("[controller.joint1]\nkp = 6.25\nkv = 3*pi/4\n[trajectory.joint1]\ntf_s = 1.5\n"
               "[controller.joint1]\nkp = 7\n");
    assert_int_equal(ctl_scenario_load_port(path, &a, &pa, err, sizeof err), ctl_scenario_ok);
    unlink(path);
    assert_int_equal(ctl_scenario_load_sets(BASE, &s, &b, &pb, err, sizeof err),
                     ctl_scenario_ok);
    assert_float_equal(b.servo[0].kp, 7.0f, 0.0f); /* the later override wins, over the file's 25 */
    assert_float_equal(b.servo[0].kp, a.servo[0].kp, 0.0f);
    assert_float_equal(b.servo[0].kv, a.servo[0].kv, 0.0f);
    assert_float_equal(b.traj[0].tf_s, a.traj[0].tf_s, 0.0f);
    assert_int_equal(b.ctl, a.ctl);
    /* the file alone still reads 25: the overrides are not sticky */
    assert_int_equal(ctl_scenario_load_sets(BASE, NULL, &b, NULL, err, sizeof err),
                     ctl_scenario_ok);
    assert_float_equal(b.servo[0].kp, 25.0f, 0.0f);
}

static void test_plant_values(void **state)
{
    static const char *const t[] = {"sim.seed=0x10", "joint.t_m_s=0.25", "sim.duration_s=2"};
    const scenario_sets_t s = sets_of(t, 3);
    scenario_t a, b;
    char err[512] = "";
    (void)state;
    write_with("[sim]\nseed = 0x10\n[joint]\nt_m_s = 0.25\n[sim]\nduration_s = 2\n");
    assert_int_equal(scenario_load(path, &a, err, sizeof err), 0);
    unlink(path);
    assert_int_equal(scenario_load_sets(BASE, &s, &b, err, sizeof err), 0);
    assert_true(b.plant.seed == 16u && a.plant.seed == 16u);
    assert_memory_equal(&b.plant.joint.t_m_s, &a.plant.joint.t_m_s, sizeof(double));
    assert_memory_equal(&b.duration_s, &a.duration_s, sizeof(double));
    assert_true(b.duration_s > 1.5 && b.duration_s < 2.5);
}

/* Each bad override: the same error text as its line in the file, behind "--set TEXT". */
static void expect_same_error(const case_t *k, int controller)
{
    const scenario_sets_t s = sets_of(&k->set, 1);
    char ferr[512] = "", serr[512] = "", want[600];
    int frc, src;
    write_with(k->line);
    if (controller) {
        app_config_t c;
        frc = ctl_scenario_load(path, &c, ferr, sizeof ferr) != ctl_scenario_ok;
        src = ctl_scenario_load_sets(BASE, &s, &c, NULL, serr, sizeof serr) != ctl_scenario_ok;
    } else {
        scenario_t sc;
        frc = scenario_load(path, &sc, ferr, sizeof ferr) != 0;
        src = scenario_load_sets(BASE, &s, &sc, serr, sizeof serr) != 0;
    }
    unlink(path);
    assert_int_equal(frc, 1);
    assert_int_equal(src, 1);
    snprintf(want, sizeof want, "--set %s%s", k->set, rest(ferr));
    assert_string_equal(serr, want);
}

static void test_controller_errors(void **state)
{
    static const case_t cases[] = {
        {"controller.joint1.kp=abc", "[controller.joint1]\nkp = abc\n"},
        {"controller.joint1.kp=1e39", "[controller.joint1]\nkp = 1e39\n"},
        {"controller.joint1.enc_bits=17", "[controller.joint1]\nenc_bits = 17\n"},
        {"controller.joint1.vel_source=fast", "[controller.joint1]\nvel_source = fast\n"},
        {"controller.joint1.kpp=1", "[controller.joint1]\nkpp = 1\n"},
        {"controller.joint5.kp=1", "[controller.joint5]\nkp = 1\n"},
        {"controller.bogus.x=1", "[controller.bogus]\nx = 1\n"},
        {"controller.kind=no_such_law", "[controller]\nkind = no_such_law\n"},
        {"faults.inject_seed=abc", "[faults]\ninject_seed = abc\n"},
        {"trajectory.kind=zigzag", "[trajectory]\nkind = zigzag\n"},
    };
    (void)state;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        expect_same_error(&cases[i], 1);
    }
}

static void test_plant_errors(void **state)
{
    static const case_t cases[] = {
        {"sim.substeps=0", "[sim]\nsubsteps = 0\n"},
        {"sim.period_s=1e-3abc", "[sim]\nperiod_s = 1e-3abc\n"},
        {"sim.period_zz=1", "[sim]\nperiod_zz = 1\n"},
        {"bogus.x=1", "[bogus]\nx = 1\n"},
        {"plant.kind=arm3", "[plant]\nkind = arm3\n"},
        {"faults.inject_delay_msgs=40", "[faults]\ninject_delay_msgs = 40\n"},
        {"joint.t_m_s=jo\rint", NULL}, /* no file line can hold a carriage return value */
    };
    (void)state;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0] - 1u; ++i) {
        expect_same_error(&cases[i], 0);
    }
    {   /* a carriage return cannot be a file line's value; the override's is escaped */
        const scenario_sets_t s = sets_of(&cases[6].set, 1);
        scenario_t sc;
        char err[512];
        assert_int_equal(scenario_load_sets(BASE, &s, &sc, err, sizeof err), -1);
        assert_null(strchr(err, '\r'));
        assert_non_null(strstr(err, "--set joint.t_m_s=jo\\rint: expected "));
    }
}

/* Each reader skips the other's sections, in overrides as in the file. */
static void test_other_side_skipped(void **state)
{
    static const char *const t[] = {"sim.seed=5", "controller.joint1.kp=9"};
    const scenario_sets_t s = sets_of(t, 2);
    app_config_t c;
    scenario_t sc;
    char err[512] = "";
    (void)state;
    assert_int_equal(ctl_scenario_load_sets(BASE, &s, &c, NULL, err, sizeof err),
                     ctl_scenario_ok);
    assert_float_equal(c.servo[0].kp, 9.0f, 0.0f);
    assert_int_equal(scenario_load_sets(BASE, &s, &sc, err, sizeof err), 0);
    assert_true(sc.plant.seed == 5u);
}

/* A value each reader accepts but app_init rejects: the configuration error names the file. */
static void test_rejected_config(void **state)
{
    static const char *const t[] = {"controller.joint1.kp=-25"};
    const scenario_sets_t s = sets_of(t, 1);
    app_config_t c;
    char err[512] = "";
    (void)state;
    assert_int_equal(ctl_scenario_load_sets(BASE, &s, &c, NULL, err, sizeof err),
                     ctl_scenario_err_config);
    assert_int_equal(strncmp(err, BASE ": ", strlen(BASE) + 2u), 0);
}

/* ---------------------------------------------------------------- the option */
static void test_proc_opts(void **state)
{
    const proc_desc_t d = {.prog = "t", .sends = "x", .inject_key = "k", .out_default = ".",
                           .duration_default = "", .watchdog_help = "", .mode_help = ""};
    char *argv[2 + 2 * (SCENARIO_SET_MAX + 1) + 1];
    char texts[SCENARIO_SET_MAX + 1][32];
    proc_opts_t o;
    int argc = 0;
    (void)state;
    argv[argc++] = "t";
    argv[argc++] = "--scenario=" BASE;
    for (int i = 0; i < SCENARIO_SET_MAX; ++i) {
        snprintf(texts[i], sizeof texts[i], "sim.seed=%d", i);
        argv[argc++] = "--set";
        argv[argc++] = texts[i];
    }
    argv[argc] = NULL;
    assert_int_equal(proc_parse_opts(argc, argv, &d, &o), 0);
    assert_int_equal((int)o.sets.n, SCENARIO_SET_MAX);
    for (int i = 0; i < SCENARIO_SET_MAX; ++i) {
        assert_ptr_equal(o.sets.text[i], texts[i]); /* in order, pointers into argv */
    }
    snprintf(texts[SCENARIO_SET_MAX], sizeof texts[0], "sim.seed=99");
    argv[argc++] = "--set";
    argv[argc++] = texts[SCENARIO_SET_MAX];
    argv[argc] = NULL;
    assert_int_equal(proc_parse_opts(argc, argv, &d, &o), 2); /* one line on stderr */
}

/* --cpu N: default -1 (any CPU), 0..1023 kept, anything else refused with status 2. */
static void test_proc_cpu_opt(void **state)
{
    const proc_desc_t d = {.prog = "t", .sends = "x", .inject_key = "k", .out_default = ".",
                           .duration_default = "", .watchdog_help = "", .mode_help = ""};
    const char *bad[] = {"-1", "1024", "x", "1.5", ""};
    proc_opts_t o;
    (void)state;
    char *argv0[] = {"t", "--scenario=" BASE, NULL};
    assert_int_equal(proc_parse_opts(2, argv0, &d, &o), 0);
    assert_int_equal(o.cpu, -1);
    char *argv1[] = {"t", "--scenario=" BASE, "--cpu", "1023", NULL};
    assert_int_equal(proc_parse_opts(4, argv1, &d, &o), 0);
    assert_int_equal(o.cpu, 1023);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        char *argv2[] = {"t", "--scenario=" BASE, "--cpu", (char *)bad[i], NULL};
        assert_int_equal(proc_parse_opts(4, argv2, &d, &o), 2);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_split),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_sets_bound),
        cmocka_unit_test(test_controller_values),
        cmocka_unit_test(test_plant_values),
        cmocka_unit_test(test_controller_errors),
        cmocka_unit_test(test_plant_errors),
        cmocka_unit_test(test_other_side_skipped),
        cmocka_unit_test(test_rejected_config),
        cmocka_unit_test(test_proc_opts),
        cmocka_unit_test(test_proc_cpu_opt),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
