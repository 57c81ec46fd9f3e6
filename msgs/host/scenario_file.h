/*
 * msgs/host/scenario_file.h - the line level of a scenario INI file and the grammar of its
 * numbers, shared by its two readers.
 *
 * Why here: one scenario file configures both processes. host_sim/scenario.c reads the plant's
 * sections and firmware/port/host/ctl_scenario.c the controller's, and both must agree on what
 * a line of the file is and report the same line error at the same line. firmware/ and host_sim/
 * never depend on each other, so the file format's shared part lives with the rest of what the two
 * sides share, in msgs/. Host (OS) code: it uses <stdio.h>; it is linked into libmsgslink.a, not
 * into the bare-metal libmsgs.a.
 *
 * Use: the parser owns a scenario_file_t, initialises it on an open FILE or a string, and passes
 * scenario_file_reader with the struct as the `stream` of inih's ini_parse_stream (its own context
 * as the handler's `user`). The reader hands inih one physical line at a time (inih never splits
 * one, so self->line is the line the handler is called for), checks each line's syntax first and
 * ends the input at the first error, its own or one the handler records with
 * scenario_file_fail, so that the FIRST error of the file is the one reported. After
 * ini_parse_stream the parser reports, if self->failed, "NAME:<self->err_line>: <self->msg>".
 *
 * What a line is (inih's rules as Debian 12 builds it, ini.h defaults: ';' and '#' comment lines,
 * ';' inline comments after whitespace, multi-line values, a UTF-8 BOM skipped on line 1):
 *   blank or comment       accepted
 *   [section]              accepted (an inline comment may follow the ']')
 *   key = value, key: v    accepted (a key may be empty: inih passes it to the handler)
 *   indented, after a key  accepted: inih hands it to the handler as more of that key's value,
 *                          so an indented "[x]" there is a value, not a section header
 *   '[' without ']'        error: "expected ']' to close the section header, got 'TEXT'"
 *   no '=' or ':'          error: "expected '[section]', 'key = value' or a comment, got 'TEXT'"
 *   too long               error: "expected a line of at most 198 characters, got a longer one"
 *   a NUL byte in it       error: "expected text, got a NUL byte in the line" (FILE input; in a
 *                          string the NUL ends the input)
 * TEXT is the line without its surrounding whitespace, escaped (scenario_file_escape) and cut to
 * 159 characters. The length limit is what inih's buffer holds: num - 2 characters before the
 * '\n' for the reader's num argument (inih passes INI_MAX_LINE = 200, hence 198), and never more
 * than SCENARIO_FILE_LINE_BUF - 2. A file that ends without '\n' obeys the same limit.
 *
 * Messages are one line: control characters in echoed file text (below 0x20, and 0x7f) are
 * written as \r, \n, \t or \xNN (two lower-case hex digits); other bytes, UTF-8 too, are copied.
 *
 * Overrides (`--set SECTION.KEY=VALUE` of every program that reads a scenario): after
 * ini_parse_stream the parser passes them to scenario_file_apply_sets with its own handler, which
 * gets each as one more "KEY = VALUE" line of [SECTION], so the file's own table-driven checks
 * apply to it (ranges, enums, unknown keys and sections). An error found there is recorded as
 *   "--set TEXT: expected EXPECTED, got 'GOT'[ (WHY)]"
 * (no "[SECTION] KEY", the override names them), and err_set is 1: the parser reports the
 * message alone, without "NAME:LINE: " (scenario_file_error does both).
 *
 * No globals; reentrant (one scenario_file_t per parse). Cost: O(line length) per line, no heap.
 */
#ifndef MSGS_HOST_SCENARIO_FILE_H
#define MSGS_HOST_SCENARIO_FILE_H

#include <stddef.h>
#include <stdio.h>

/* Bytes of one physical line the reader holds ('\n' and NUL included); inih's own buffer
 * (INI_MAX_LINE, 200) is the tighter limit in practice. */
#define SCENARIO_FILE_LINE_BUF 512
/* Bytes of msg: section and key (127 each), got (255) and the format's 22 characters leave room
 * for an `expected` text of up to 268 characters before the message is cut. */
#define SCENARIO_FILE_MSG_LEN 800

typedef struct {
    /* input: a FILE (not owned: the caller opens, checks ferror and closes it) or else str */
    FILE *f;
    const char *str;
    int line;      /* number of the line last handed out, 1 = first; 0 before the first */
    int prev_name; /* inih's state: a key was seen since the last section header */
    int nul;       /* a NUL byte was read in the current line (FILE input) */
    /* the first error, read-only for the caller: failed is 0 or 1; err_line is the line it was
     * recorded at; msg is NUL-terminated, without "NAME:LINE: " */
    int failed;
    int err_line;
    int err_set;   /* 1: the error is an override's (msg starts with "--set ") */
    const char *set; /* the override being applied (scenario_file_apply_sets), else NULL */
    char msg[SCENARIO_FILE_MSG_LEN];
    char buf[SCENARIO_FILE_LINE_BUF];
} scenario_file_t;

/* Clears *self and reads from the open file f (not NULL), from its current position. */
void scenario_file_init_file(scenario_file_t *self, FILE *f);

/* Clears *self and reads from the NUL-terminated text, which must outlive the parse (NULL reads
 * as an empty input). The NUL ends the input: for text without a NUL byte inside, the string and
 * the FILE reader hand out the same lines and record the same errors. */
void scenario_file_init_string(scenario_file_t *self, const char *text);

/* inih's ini_reader (ini.h): stream is the scenario_file_t. Copies the next line, '\n' kept, into
 * str (num bytes) and returns str; returns NULL at the end of the input, once self->failed is set
 * (the error stays as recorded), if num < 3, or on a line error (recorded at its line, see the
 * top of this file). A read error of the FILE also ends the input: check ferror. */
char *scenario_file_reader(char *str, int num, void *stream);

/* Records, unless an error is already recorded (the first one is kept), at the current line:
 *   "[SECTION] KEY: expected EXPECTED, got 'GOT'"
 * with SECTION, KEY (each cut to 127 characters) and GOT (cut to 255) escaped; EXPECTED is the
 * caller's own text, copied as is; the whole is cut to SCENARIO_FILE_MSG_LEN - 1 bytes. The reader
 * then ends the input. All four are NUL-terminated strings, not NULL. */
void scenario_file_fail(scenario_file_t *self, const char *section, const char *key,
                        const char *expected, const char *got);

/* Records, like scenario_file_fail, "[SECTION] KEY: expected EXPECTED, got 'GOT' (WHY)": WHY is
 * the caller's reason, copied as is (e.g. scenario_number_why's text); NULL omits " (WHY)". */
void scenario_file_fail_why(scenario_file_t *self, const char *section, const char *key,
                            const char *expected, const char *got, const char *why);

/* ---------------------------------------------------------------- overrides
 * At most SCENARIO_SET_MAX overrides "SECTION.KEY=VALUE" per run, kept as pointers to text the
 * caller owns (argv), in the order given: a later one wins over an earlier one and over the
 * file, as a later line of the file does. */
#define SCENARIO_SET_MAX 32

typedef struct {
    const char *text[SCENARIO_SET_MAX];
    size_t n;
} scenario_sets_t;

/* Appends text (not NULL, kept, not copied). Returns 0, or -1 when SCENARIO_SET_MAX are held. */
int scenario_sets_add(scenario_sets_t *self, const char *text);

/* A scenario reader's handler: inih's ini_handler (ini.h, INI_HANDLER_LINENO 0). */
typedef int (*scenario_file_handler_t)(void *user, const char *section, const char *key,
                                       const char *value);

/* Hands each override of sets (NULL: none) to handler, in order, as inih would the line
 * "KEY = VALUE" of [SECTION]: the text is split at its first '=' and the SECTION.KEY before it
 * at its last '.' (section names have dots, keys do not: "controller.joint1.kp=25" is key kp of
 * [controller.joint1]); blanks around SECTION, KEY and VALUE are dropped; VALUE is passed as is
 * otherwise (no inline comment). A text without '=', or with an empty SECTION or KEY, is
 * recorded as "--set TEXT: expected SECTION.KEY=VALUE, got 'TEXT'". Does nothing if an error is
 * already recorded; stops at the first error. Returns 0, or -1 with the error recorded (err_set
 * 1). Cost: O(total length), no heap. */
int scenario_file_apply_sets(scenario_file_t *self, const scenario_sets_t *sets,
                             scenario_file_handler_t handler, void *user);

/* The recorded error as the one line a reader reports: "NAME:LINE: MSG" for a line of the file,
 * "MSG" for an override (err_set). n > 0. */
void scenario_file_error(const scenario_file_t *self, const char *name, char *err, size_t n);

/* ---------------------------------------------------------------- scenario numbers
 * The one grammar of a numeric value in a scenario file, for both readers (and, through
 * `host_sim values`, the Python tools). Blanks (isspace) before and after the form are ignored.
 * Forms, where A and B are C floats as strtod reads them (decimal or hex, optional sign and
 * exponent; B may have blanks before it, as strtod skips them) and pi is the letters "pi":
 *   A          the double strtod gives
 *   pi  -pi    pi = 3.14159265358979323846 as a double, and its negative
 *   A*pi       A * pi
 *   pi/B       pi / B          -pi/B   (-pi) / B
 *   A*pi/B     (A * pi) / B, in this order, each step rounded to double
 * Nothing else: no blanks around '*', no "+pi", no "pi*A", no "pi/B/C", no other names.
 * Rejected, with the status that says why: an empty value; text that starts with none of the
 * forms ("zero", "*pi", "pi/x"); a form followed by more text ("1e-3abc", "2 * pi", "pi*2");
 * B = 0; A or B beyond the range of a double (strtod's ERANGE: overflow, and underflow to 0 or
 * to a subnormal); a value that is not finite ("inf", "nan", or A*pi overflowing).
 * A reader then checks its own range (the float range for the controller's keys). */
typedef enum {
    scenario_number_ok = 0,
    scenario_number_empty,        /* nothing but blanks */
    scenario_number_malformed,    /* starts with none of the forms */
    scenario_number_trailing,     /* a form followed by other text */
    scenario_number_zero_divisor, /* B is 0 */
    scenario_number_out_of_range, /* A or B beyond the double range (strtod ERANGE) */
    scenario_number_not_finite    /* inf, nan, or a result that overflows */
} scenario_number_status_t;

/* Parses the NUL-terminated text (not NULL). On scenario_number_ok stores the value in *out;
 * otherwise leaves *out unchanged. Cost: O(length of text), no heap, no globals (errno is used
 * and left set by strtod). */
scenario_number_status_t scenario_number_parse(const char *text, double *out);

/* The reason of a status for an error line, e.g. "text after the number"; "" for
 * scenario_number_ok. A static string, never NULL. */
const char *scenario_number_why(scenario_number_status_t st);

/* Copies the first src_len bytes of src (fewer if a NUL comes first) into dst with every control
 * character escaped as above, cut at a whole character to fit n - 1 bytes, and NUL-terminates it.
 * n > 0. Returns dst. Cost: O(src_len). */
const char *scenario_file_escape(char *dst, size_t n, const char *src, size_t src_len);

/* The path of a file a scenario names (the plan and the workspace of [plan]): rel itself when it
 * is absolute or when scenario (the scenario's own path) has no '/', else rel relative to the
 * directory of scenario ("scenarios/p12_7_play.ini" + "plans/p12_7.plan" ->
 * "scenarios/plans/p12_7.plan"). Returns 0, or -1 when it does not fit n bytes (out then empty). */
int scenario_file_path(const char *scenario, const char *rel, char *out, size_t n);

#endif /* MSGS_HOST_SCENARIO_FILE_H */
