/*
 * tests/msgs/test_cli.c - cli_opt_error (msgs/host/cli.h): the one line for a bad option, with
 * the values glibc's getopt_long really leaves in optopt/optind (opterr = 0, leading ':'), for a
 * short option alone and inside a cluster, a long option unknown or missing its value.
 *
 * The line is a contract of every program (tests/integration/test_bad_input.sh): each assertion
 * is an exact string equality.
 */
#include <getopt.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "msgs/host/cli.h"

/* Runs getopt_long over argv like the programs do, up to its first '?' or ':', and returns the
 * line cli_opt_error writes for it ("" if getopt_long finds no error). */
static const char *line_for(const char *prog, int argc, char **argv)
{
    static char out[256];
    static const struct option lo[] = {
        {"scenario", required_argument, NULL, 's'}, {"quiet", no_argument, NULL, 'q'},
        {NULL, 0, NULL, 0},
    };
    int ch;
    out[0] = '\0';
    optind = 0; /* glibc: a full re-initialisation of getopt's state */
    opterr = 0;
    while ((ch = getopt_long(argc, argv, ":s:q", lo, NULL)) != -1) {
        if (ch == '?' || ch == ':') {
            FILE *f = fmemopen(out, sizeof out, "w");
            assert_non_null(f);
            cli_opt_error(f, prog, ch, optopt, argv, optind);
            assert_int_equal(fclose(f), 0);
            break;
        }
    }
    return out;
}

/* Each case: the program name, one argument after argv[0], the line wanted. */
typedef struct {
    const char *prog, *arg, *want;
} case_t;

static void check_cases(const case_t *cases, size_t n)
{
    for (size_t i = 0u; i < n; ++i) {
        char a0[] = "p", a1[32];
        char *argv[] = {a0, a1, NULL};
        snprintf(a1, sizeof a1, "%s", cases[i].arg);
        assert_string_equal(line_for(cases[i].prog, 2, argv), cases[i].want);
    }
}

static void test_unknown(void **state)
{
    static const case_t cases[] = {
        {"controller", "--bogus", "controller: unknown option '--bogus' (see controller --help)\n"},
        {"harness", "-z", "harness: unknown option '-z' (see harness --help)\n"},
        /* in a cluster the offending word is "-qz": only optopt names the option */
        {"host_sim run", "-qz", "host_sim run: unknown option '-z' (see host_sim run --help)\n"},
    };
    (void)state;
    check_cases(cases, sizeof cases / sizeof cases[0]);
}

static void test_missing_value(void **state)
{
    static const case_t cases[] = {
        /* glibc sets optopt to the long option's val ('s') here: the word names it */
        {"host_sim serve", "--scenario",
         "host_sim serve: option '--scenario' needs a value (see host_sim serve --help)\n"},
        {"controller", "-s", "controller: option '-s' needs a value (see controller --help)\n"},
        {"controller", "-qs", "controller: option '-s' needs a value (see controller --help)\n"},
    };
    (void)state;
    check_cases(cases, sizeof cases / sizeof cases[0]);
}

/* cli_args_end: exactly one line per error, none when all is well (exact strings). */
static const char *end_line(int argc, char **argv, int ind, const char *scenario, int *rc)
{
    static char out[256];
    memset(out, 0, sizeof out);
    FILE *f = fmemopen(out, sizeof out, "w");
    assert_non_null(f);
    *rc = cli_args_end(f, "prog x", argc, argv, ind, scenario);
    fclose(f);
    return out;
}

static void test_args_end(void **state)
{
    (void)state;
    char a0[] = "prog", a1[] = "--scenario", a2[] = "s.ini", a3[] = "stray";
    char *argv[] = {a0, a1, a2, a3, NULL};
    int rc = -1;
    assert_string_equal(end_line(3, argv, 3, "s.ini", &rc), "");
    assert_int_equal(rc, 0);
    assert_string_equal(end_line(4, argv, 3, "s.ini", &rc),
                        "prog x: unexpected argument 'stray' (see prog x --help)\n");
    assert_int_equal(rc, 2);
    assert_string_equal(end_line(1, argv, 1, NULL, &rc),
                        "prog x: --scenario FILE is required (see prog x --help)\n");
    assert_int_equal(rc, 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unknown),
        cmocka_unit_test(test_missing_value),
        cmocka_unit_test(test_args_end),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
