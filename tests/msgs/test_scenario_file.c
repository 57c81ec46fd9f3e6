/*
 * tests/msgs/test_scenario_file.c - the shared scenario-file line reader (msgs/host/scenario_file.h)
 * driven through the real inih (ini_parse_stream), as both parsers use it: escaping of every byte
 * value, the line classes of the header, the exact error messages and their line numbers, the
 * length limit at its edge, first-error-wins, and the FILE and string inputs agreeing; the
 * scenario-number grammar (scenario_number_parse): every accepted form against its defining
 * double expression, every rejected class with its status.
 *
 * Every property is exact (strings and line numbers): the bound of each assertion is equality.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <ini.h>

#include "msgs/host/scenario_file.h"

/* ---------------------------------------------------------------- escaping */

/* Every byte value 1..255 alone: the expected text is built here from the header's rule
 * (independent of the implementation's table): printable and >= 0x80 copied, \r \n \t named,
 * other control characters \xNN with lower-case hex. */
static void test_escape_every_byte(void **state)
{
    (void)state;
    for (unsigned b = 1u; b < 256u; ++b) {
        const char src[2] = {(char)b, '\0'};
        char want[8], got[8];
        if (b == '\r') {
            strcpy(want, "\\r");
        } else if (b == '\n') {
            strcpy(want, "\\n");
        } else if (b == '\t') {
            strcpy(want, "\\t");
        } else if (b < 0x20u || b == 0x7fu) {
            snprintf(want, sizeof want, "\\x%02x", b);
        } else {
            want[0] = (char)b;
            want[1] = '\0';
        }
        assert_ptr_equal(scenario_file_escape(got, sizeof got, src, 1u), got);
        assert_string_equal(got, want);
    }
}

/* Cut at a whole escape: "\x01" needs 4 bytes + NUL. Stops at a NUL inside src_len and at src_len. */
static void test_escape_cut(void **state)
{
    char d[16];
    (void)state;
    scenario_file_escape(d, 5u, "\x01\x01", 2u);
    assert_string_equal(d, "\\x01"); /* 4 + NUL fit, the second escape does not */
    scenario_file_escape(d, 4u, "\x01", 1u);
    assert_string_equal(d, ""); /* never half an escape */
    scenario_file_escape(d, 9u, "\x01\x01", 2u);
    assert_string_equal(d, "\\x01\\x01");
    scenario_file_escape(d, 1u, "abc", 3u);
    assert_string_equal(d, "");
    scenario_file_escape(d, sizeof d, "ab\0cd", 5u);
    assert_string_equal(d, "ab");
    scenario_file_escape(d, sizeof d, "abcdef", 3u);
    assert_string_equal(d, "abc");
}

/* ---------------------------------------------------------------- through inih */

typedef struct {
    scenario_file_t *file;
    int calls;
    int fail_at_key; /* 1: the handler records an error for key "bad" */
    char last[256];  /* "section|key|value" of the last call */
} hctx_t;

static int handler(void *user, const char *section, const char *key, const char *value)
{
    hctx_t *h = user;
    h->calls++;
    snprintf(h->last, sizeof h->last, "%s|%s|%s", section, key, value);
    if (h->fail_at_key && strcmp(key, "bad") == 0) {
        scenario_file_fail(h->file, section, key, "a good key", key);
        return 0;
    }
    return 1;
}

typedef struct {
    int rc, failed, err_line, calls;
    char msg[SCENARIO_FILE_MSG_LEN];
    char last[256];
} result_t;

/* Parses the initialised sf with inih and the handler above. */
static result_t parse(scenario_file_t *sf, int fail_at_key)
{
    hctx_t h;
    result_t r;
    memset(&h, 0, sizeof h);
    memset(&r, 0, sizeof r);
    h.file = sf;
    h.fail_at_key = fail_at_key;
    r.rc = ini_parse_stream(scenario_file_reader, sf, handler, &h);
    r.failed = sf->failed;
    r.err_line = sf->err_line;
    r.calls = h.calls;
    strcpy(r.msg, sf->msg);
    strcpy(r.last, h.last);
    return r;
}

static result_t run_string(const char *text, int fail_at_key)
{
    static scenario_file_t sf; /* large: static storage in the test process */
    scenario_file_init_string(&sf, text);
    return parse(&sf, fail_at_key);
}

static result_t run_file(const char *text, int fail_at_key)
{
    static scenario_file_t sf;
    result_t r;
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_true(fputs(text, f) >= 0);
    rewind(f);
    scenario_file_init_file(&sf, f);
    r = parse(&sf, fail_at_key);
    assert_false(ferror(f));
    fclose(f);
    return r;
}

/* Both inputs, which must agree exactly; returns the string one. */
static result_t run(const char *text, int fail_at_key)
{
    const result_t s = run_string(text, fail_at_key);
    const result_t f = run_file(text, fail_at_key);
    assert_int_equal(s.rc, f.rc);
    assert_int_equal(s.failed, f.failed);
    assert_int_equal(s.err_line, f.err_line);
    assert_int_equal(s.calls, f.calls);
    assert_string_equal(s.msg, f.msg);
    assert_string_equal(s.last, f.last);
    return s;
}

static void expect_ok(const char *text, int calls, const char *last)
{
    const result_t r = run(text, 0);
    assert_int_equal(r.failed, 0);
    assert_int_equal(r.rc, 0); /* inih agrees that every line is valid */
    assert_int_equal(r.calls, calls);
    if (last != NULL) {
        assert_string_equal(r.last, last);
    }
}

static void expect_err(const char *text, int line, const char *msg)
{
    const result_t r = run(text, 0);
    assert_int_equal(r.failed, 1);
    assert_int_equal(r.err_line, line);
    assert_string_equal(r.msg, msg);
}

static void test_accepted_lines(void **state)
{
    (void)state;
    expect_ok("", 0, NULL);
    expect_ok("[a]\nk = v\n; comment\n# comment\n\n   \n", 1, "a|k|v");
    expect_ok("[a]\nk: v\n", 1, "a|k|v");                       /* ':' like '=' */
    expect_ok("\xef\xbb\xbf[a]\nk = v\n", 1, "a|k|v");          /* BOM on line 1 */
    expect_ok("[a] ; note\nk = v ; note\n", 1, "a|k|v");        /* inline comments */
    expect_ok("[a]\nk = v\n  [x]\n", 2, "a|k|[x]");             /* continuation of k */
    expect_ok("[a]\nk = v\n  more words\n", 2, "a|k|more words"); /* no '=' needed there */
    expect_ok("[a]\nk = v", 1, "a|k|v");                        /* no final newline */
    expect_ok("[a]\r\nk = v\r\n", 1, "a|k|v");                  /* CRLF: trailing space */
}

static void test_line_errors(void **state)
{
    (void)state;
    expect_err("[a]\nk = 1\n[sim\nx = 1\n", 3, "expected ']' to close the section header, got '[sim'");
    /* ';' after whitespace starts a comment, so the ']' is not seen (inih's rule) */
    expect_err("[a ; x]\n", 1, "expected ']' to close the section header, got '[a ; x]'");
    expect_err("[a]\nk = 1\nno equals here\n", 3,
               "expected '[section]', 'key = value' or a comment, got 'no equals here'");
    /* a raw CR inside the line is echoed escaped */
    expect_err("[a]\nk\rx\n", 2, "expected '[section]', 'key = value' or a comment, got 'k\\rx'");
    /* a BOM only counts on line 1; on line 2 its bytes are text */
    expect_err("[a]\n\xef\xbb\xbf\n", 2,
               "expected '[section]', 'key = value' or a comment, got '\xef\xbb\xbf'");
    /* an indented header right after a section (no key yet) is a header, not a continuation */
    expect_err("[a]\n  [b\n", 2, "expected ']' to close the section header, got '[b'");
}

/* The limit: INI_MAX_LINE - 2 characters before the '\n' (198 in Debian's build), with or
 * without the '\n', and a line longer than the reader's own buffer too. */
static void test_line_length(void **state)
{
    const int limit = INI_MAX_LINE - 2;
    char want[128];
    char *text = malloc(2048u);
    (void)state;
    assert_non_null(text);
    snprintf(want, sizeof want, "expected a line of at most %d characters, got a longer one", limit);
    assert_int_equal(limit, 198); /* the number the header and docs/scenario-format.md state */
    for (int tail = 0; tail < 2; ++tail) {           /* 0: '\n' ends the line, 1: EOF does */
        for (int n = limit - 1; n <= limit + 1; ++n) { /* key "k=" + padding: n characters */
            strcpy(text, "[a]\nk=");
            size_t o = strlen(text);
            memset(text + o, 'v', (size_t)n - 2u);
            o += (size_t)n - 2u;
            strcpy(text + o, tail ? "" : "\n[b]\nj = 1\n");
            const result_t r = run(text, 0);
            if (n <= limit) {
                assert_int_equal(r.failed, 0);
                assert_int_equal(r.calls, tail ? 1 : 2);
            } else {
                assert_int_equal(r.failed, 1);
                assert_int_equal(r.err_line, 2);
                assert_string_equal(r.msg, want);
                assert_int_equal(r.calls, 0); /* the input ends there: [b] j is never seen */
            }
        }
    }
    /* 1500 characters: more than SCENARIO_FILE_LINE_BUF, reported at its own line */
    strcpy(text, "[a]\nk = 1\n");
    memset(text + strlen("[a]\nk = 1\n"), 'x', 1500u);
    strcpy(text + strlen("[a]\nk = 1\n") + 1500u, "\nno separator\n");
    {
        const result_t r = run(text, 0);
        assert_int_equal(r.err_line, 3);
        assert_string_equal(r.msg, want);
    }
    free(text);
}

/* The handler's error is kept (a later syntax error is not reported) and ends the input. */
static void test_first_error_wins(void **state)
{
    result_t r;
    (void)state;
    r = run("[s\tx]\nok = 1\nbad = v\nnext = 2\n[unclosed\n", 1);
    assert_int_equal(r.failed, 1);
    assert_int_equal(r.err_line, 3);
    assert_string_equal(r.msg, "[s\\tx] bad: expected a good key, got 'bad'");
    assert_int_equal(r.calls, 2); /* ok and bad; nothing after */
    /* a syntax error before the bad key wins */
    r = run("[s]\nno sep\nbad = 1\n", 1);
    assert_int_equal(r.err_line, 2);
    assert_int_equal(r.calls, 0);
}

/* scenario_file_fail's format, escaping of section/key/got (not expected), and its cut lengths:
 * section and key 127 characters, got 255. */
static void test_fail_format(void **state)
{
    static scenario_file_t sf;
    char longs[400], want[SCENARIO_FILE_MSG_LEN];
    (void)state;
    scenario_file_init_string(&sf, "");
    scenario_file_fail(&sf, "se\x01", "k\x7f", "E\t", "v\r");
    assert_string_equal(sf.msg, "[se\\x01] k\\x7f: expected E\t, got 'v\\r'");
    assert_int_equal(sf.err_line, 0); /* no line read yet */
    scenario_file_fail(&sf, "other", "k", "E", "v");
    assert_string_equal(sf.msg, "[se\\x01] k\\x7f: expected E\t, got 'v\\r'"); /* first kept */

    memset(longs, 'a', sizeof longs - 1u);
    longs[sizeof longs - 1u] = '\0';
    scenario_file_init_string(&sf, "");
    scenario_file_fail(&sf, longs, longs, "E", longs);
    snprintf(want, sizeof want, "[%.127s] %.127s: expected E, got '%.255s'", longs, longs, longs);
    assert_string_equal(sf.msg, want);
}

/* num < 3 and a NULL string end the input without an error. */
static void test_reader_edges(void **state)
{
    static scenario_file_t sf;
    char buf[8];
    (void)state;
    scenario_file_init_string(&sf, "[a]\n");
    assert_null(scenario_file_reader(buf, 2, &sf));
    assert_int_equal(sf.failed, 0);
    assert_non_null(scenario_file_reader(buf, (int)sizeof buf, &sf));
    assert_string_equal(buf, "[a]\n");
    assert_int_equal(sf.line, 1);
    assert_null(scenario_file_reader(buf, (int)sizeof buf, &sf));
    scenario_file_init_string(&sf, NULL);
    assert_null(scenario_file_reader(buf, (int)sizeof buf, &sf));
    assert_int_equal(sf.failed, 0);
}

/* ---------------------------------------------------------------- scenario numbers */

/* pi as the header defines it: the double nearest 3.14159265358979323846 */
#define PI 3.14159265358979323846

typedef struct {
    const char *text;
    double want;
} accepted_t;

/* Bit-exact: the header defines each form as a sequence of double operations, so the expected
 * value is that expression, evaluated here by the compiler (FLT_EVAL_METHOD 0 on the host). */
static void assert_same_double(double got, double want, const char *text)
{
    if (memcmp(&got, &want, sizeof got) != 0) {
        print_error("'%s': got %.17g, want %.17g\n", text, got, want);
        fail();
    }
}

/* Every accepted form. "0.001*pi/3" and "5*pi/3" tell the header's order (0.001 * pi) / 3 from
 * 0.001 * (pi / 3) and from 0.001 / 3 * pi: those differ in the last bit for these inputs. */
static void test_number_accepted(void **state)
{
    static const accepted_t cases[] = {
        {"0", 0.0},
        {"1e-3", 1e-3},
        {"-2.5", -2.5},
        {"+4", 4.0},
        {"0x1p-3", 0.125},
        {"  7 \t", 7.0},
        {"1e308", 1e308},
        {"pi", PI},
        {"-pi", -PI},
        {" pi ", PI},
        {"2*pi", 2.0 * PI},
        {"-0.5*pi", -0.5 * PI},
        {"pi/4", PI / 4.0},
        {"-pi/2", -PI / 2.0},
        {"pi/-2", PI / -2.0},
        {"pi/ 2", PI / 2.0},
        {"3*pi/4", (3.0 * PI) / 4.0},
        {"0.001*pi/3", (0.001 * PI) / 3.0},
        {"5*pi/3", (5.0 * PI) / 3.0},
        {"1e-3*pi/1e3", (1e-3 * PI) / 1e3},
    };
    (void)state;
    for (size_t i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        double x = -1.0;
        assert_int_equal(scenario_number_parse(cases[i].text, &x), scenario_number_ok);
        assert_same_double(x, cases[i].want, cases[i].text);
    }
    {
        /* the order matters for the rounding: this test would see a*(pi/b) */
        const double ab = 0.001 * (PI / 3.0), ordered = (0.001 * PI) / 3.0;
        assert_memory_not_equal(&ab, &ordered, sizeof ab);
    }
}

typedef struct {
    const char *text;
    scenario_number_status_t want;
} rejected_t;

/* Every rejected class, with its status; *out stays as it was. */
static void test_number_rejected(void **state)
{
    static const rejected_t cases[] = {
        {"", scenario_number_empty},
        {" \t ", scenario_number_empty},
        {"zero", scenario_number_malformed},
        {"*pi", scenario_number_malformed},
        {"+pi", scenario_number_malformed},
        {"- pi", scenario_number_malformed},
        {"/2", scenario_number_malformed},
        {"1e-3abc", scenario_number_trailing},
        {"9.81x", scenario_number_trailing},
        {"1 2", scenario_number_trailing},
        {"2 * pi", scenario_number_trailing},
        {"2*p", scenario_number_trailing},
        {"2*", scenario_number_trailing},
        {"pi*2", scenario_number_trailing},
        {"pi2", scenario_number_trailing},
        {"pie", scenario_number_trailing},
        {"pi/2/2", scenario_number_trailing},
        {"pi/x", scenario_number_trailing},
        {"pi/", scenario_number_trailing},
        {"2/3", scenario_number_trailing},
        {"pi/0", scenario_number_zero_divisor},
        {"3*pi/-0.0", scenario_number_zero_divisor},
        {"1e400", scenario_number_out_of_range},
        {"-1e400", scenario_number_out_of_range},
        {"1e-400", scenario_number_out_of_range},
        {"1e-310", scenario_number_out_of_range}, /* subnormal: strtod's ERANGE in glibc */
        {"pi/1e400", scenario_number_out_of_range},
        {"inf", scenario_number_not_finite},
        {"-inf", scenario_number_not_finite},
        {"nan", scenario_number_not_finite},
        {"inf*pi", scenario_number_not_finite},
        {"1e308*pi", scenario_number_not_finite}, /* A * pi overflows */
        {"pi/nan", scenario_number_not_finite},
        {"pi/inf", scenario_number_not_finite},
    };
    (void)state;
    for (size_t i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        double x = 42.0;
        const scenario_number_status_t st = scenario_number_parse(cases[i].text, &x);
        if (st != cases[i].want) {
            print_error("'%s': status %d, want %d\n", cases[i].text, (int)st, (int)cases[i].want);
            fail();
        }
        assert_same_double(x, 42.0, cases[i].text);
        assert_true(strlen(scenario_number_why(st)) > 0u);
    }
    assert_string_equal(scenario_number_why(scenario_number_ok), "");
}

/* scenario_file_fail_why appends " (WHY)"; NULL is scenario_file_fail's format. */
static void test_fail_why_format(void **state)
{
    static scenario_file_t sf;
    (void)state;
    scenario_file_init_string(&sf, "");
    scenario_file_fail_why(&sf, "sim", "period_s", "a number in (0, 1]", "1e-3x\r",
                           scenario_number_why(scenario_number_trailing));
    assert_string_equal(sf.msg, "[sim] period_s: expected a number in (0, 1], got '1e-3x\\r' "
                                "(text after the number)");
    scenario_file_init_string(&sf, "");
    scenario_file_fail_why(&sf, "sim", "period_s", "E", "v", NULL);
    assert_string_equal(sf.msg, "[sim] period_s: expected E, got 'v'");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_escape_every_byte), cmocka_unit_test(test_escape_cut),
        cmocka_unit_test(test_accepted_lines),    cmocka_unit_test(test_line_errors),
        cmocka_unit_test(test_line_length),       cmocka_unit_test(test_first_error_wins),
        cmocka_unit_test(test_fail_format),       cmocka_unit_test(test_reader_edges),
        cmocka_unit_test(test_number_accepted),   cmocka_unit_test(test_number_rejected),
        cmocka_unit_test(test_fail_why_format),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
