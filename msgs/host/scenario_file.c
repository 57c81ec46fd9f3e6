/* msgs/host/scenario_file.c - see scenario_file.h. */
#include "msgs/host/scenario_file.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef enum { line_blank, line_section, line_key, line_continuation, line_unclosed,
               line_no_separator } line_kind_t;

void scenario_file_init_file(scenario_file_t *self, FILE *f)
{
    memset(self, 0, sizeof *self);
    self->f = f;
}

void scenario_file_init_string(scenario_file_t *self, const char *text)
{
    memset(self, 0, sizeof *self);
    self->str = text;
}

const char *scenario_file_escape(char *dst, size_t n, const char *src, size_t src_len)
{
    static const char hex[] = "0123456789abcdef";
    size_t o = 0u;
    for (size_t i = 0u; i < src_len && src[i] != '\0'; ++i) {
        const unsigned char ch = (unsigned char)src[i];
        char e[5];
        size_t len;
        if (ch >= 0x20u && ch != 0x7fu) {
            e[0] = (char)ch;
            len = 1u;
        } else {
            e[0] = '\\';
            e[1] = ch == '\r' ? 'r' : ch == '\n' ? 'n' : ch == '\t' ? 't' : 'x';
            len = 2u;
            if (e[1] == 'x') {
                e[2] = hex[ch >> 4];
                e[3] = hex[ch & 15u];
                len = 4u;
            }
        }
        if (o + len >= n) {
            break;
        }
        for (size_t k = 0u; k < len; ++k) {
            dst[o++] = e[k];
        }
    }
    dst[o] = '\0';
    return dst;
}

void scenario_file_fail_why(scenario_file_t *self, const char *section, const char *key,
                            const char *expected, const char *got, const char *why)
{
    char esec[128], ekey[128], egot[256];
    if (self->failed) {
        return;
    }
    self->failed = 1;
    self->err_line = self->line;
    scenario_file_escape(egot, sizeof egot, got, strlen(got));
    if (self->set != NULL) {
        char eset[256];
        self->err_set = 1;
        snprintf(self->msg, sizeof self->msg, "--set %s: expected %s, got '%s'%s%s%s",
                 scenario_file_escape(eset, sizeof eset, self->set, strlen(self->set)), expected,
                 egot, why != NULL ? " (" : "", why != NULL ? why : "", why != NULL ? ")" : "");
        return;
    }
    snprintf(self->msg, sizeof self->msg, "[%s] %s: expected %s, got '%s'%s%s%s",
             scenario_file_escape(esec, sizeof esec, section, strlen(section)),
             scenario_file_escape(ekey, sizeof ekey, key, strlen(key)), expected, egot,
             why != NULL ? " (" : "", why != NULL ? why : "", why != NULL ? ")" : "");
}

int scenario_sets_add(scenario_sets_t *self, const char *text)
{
    if (self->n >= SCENARIO_SET_MAX) {
        return -1;
    }
    self->text[self->n++] = text;
    return 0;
}

/* [s, e) without the blanks at both ends, copied into dst (n bytes, cut to fit). */
static const char *copy_trimmed(char *dst, size_t n, const char *s, const char *e)
{
    while (s < e && isspace((unsigned char)*s)) {
        ++s;
    }
    while (e > s && isspace((unsigned char)e[-1])) {
        --e;
    }
    const size_t len = (size_t)(e - s) < n - 1u ? (size_t)(e - s) : n - 1u;
    memcpy(dst, s, len);
    dst[len] = '\0';
    return dst;
}

int scenario_file_apply_sets(scenario_file_t *self, const scenario_sets_t *sets,
                             scenario_file_handler_t handler, void *user)
{
    for (size_t i = 0u; sets != NULL && i < sets->n && !self->failed; ++i) {
        char section[SCENARIO_FILE_LINE_BUF], key[SCENARIO_FILE_LINE_BUF];
        char value[SCENARIO_FILE_LINE_BUF];
        const char *t = sets->text[i];
        const char *eq = strchr(t, '=');
        const char *dot = NULL;
        for (const char *p = t; eq != NULL && p < eq; ++p) {
            dot = *p == '.' ? p : dot;
        }
        self->set = t;
        if (dot == NULL || copy_trimmed(section, sizeof section, t, dot)[0] == '\0' ||
            copy_trimmed(key, sizeof key, dot + 1, eq)[0] == '\0') {
            char et[256];
            self->failed = 1;
            self->err_set = 1;
            scenario_file_escape(et, sizeof et, t, strlen(t));
            snprintf(self->msg, sizeof self->msg,
                     "--set %s: expected SECTION.KEY=VALUE, got '%s'", et, et);
            break;
        }
        copy_trimmed(value, sizeof value, eq + 1, eq + strlen(eq));
        (void)handler(user, section, key, value);
    }
    self->set = NULL;
    return self->failed ? -1 : 0;
}

void scenario_file_error(const scenario_file_t *self, const char *name, char *err, size_t n)
{
    if (self->err_set) {
        snprintf(err, n, "%s", self->msg);
    } else {
        snprintf(err, n, "%s:%d: %s", name, self->err_line, self->msg);
    }
}

void scenario_file_fail(scenario_file_t *self, const char *section, const char *key,
                        const char *expected, const char *got)
{
    scenario_file_fail_why(self, section, key, expected, got, NULL);
}

static const char *skip_blanks(const char *p)
{
    while (isspace((unsigned char)*p)) {
        ++p;
    }
    return p;
}

/* strtod at *p: 0 and *p moved past the number, or the status (*p unchanged). */
static scenario_number_status_t c_float(const char **p, double *x)
{
    char *end = NULL;
    errno = 0;
    *x = strtod(*p, &end);
    if (end == *p) {
        return scenario_number_malformed;
    }
    if (errno == ERANGE) {
        return scenario_number_out_of_range;
    }
    *p = end;
    return scenario_number_ok;
}

scenario_number_status_t scenario_number_parse(const char *text, double *out)
{
    static const double pi = 3.14159265358979323846;
    const char *p = skip_blanks(text);
    double a = 1.0, b = 1.0;
    int has_pi = 0;
    scenario_number_status_t st;
    if (*p == '\0') {
        return scenario_number_empty;
    }
    if (strncmp(p, "pi", 2) == 0 || strncmp(p, "-pi", 3) == 0) {
        if (*p == '-') {
            a = -1.0;
            ++p;
        }
        p += 2;
        has_pi = 1;
    } else {
        if ((st = c_float(&p, &a)) != scenario_number_ok) {
            return st;
        }
        if (*p == '*') {
            if (strncmp(p + 1, "pi", 2) != 0) {
                return scenario_number_trailing;
            }
            p += 3;
            has_pi = 1;
        }
    }
    if (has_pi && *p == '/') {
        ++p;
        if ((st = c_float(&p, &b)) != scenario_number_ok) {
            return st == scenario_number_malformed ? scenario_number_trailing : st;
        }
        if (!(fabs(b) > 0.0)) {
            return isnan(b) ? scenario_number_not_finite : scenario_number_zero_divisor;
        }
    }
    if (*skip_blanks(p) != '\0') {
        return scenario_number_trailing;
    }
    {
        const double x = has_pi ? a * pi / b : a;
        if (!isfinite(x) || !isfinite(a) || !isfinite(b)) {
            return scenario_number_not_finite;
        }
        *out = x;
    }
    return scenario_number_ok;
}

const char *scenario_number_why(scenario_number_status_t st)
{
    switch (st) {
    case scenario_number_ok: return "";
    case scenario_number_empty: return "empty";
    case scenario_number_malformed: return "not a number";
    case scenario_number_trailing: return "text after the number";
    case scenario_number_zero_divisor: return "B is 0";
    case scenario_number_out_of_range: return "beyond the range of a double";
    case scenario_number_not_finite: return "not finite";
    default: return "?";
    }
}

/* inih's ini_find_chars_or_comment on [s, e): the first of chars, an inline ';' after
 * whitespace, or e. */
static const char *find_chars_or_comment(const char *s, const char *e, const char *chars)
{
    int was_space = 0;
    while (s < e && strchr(chars, *s) == NULL && !(was_space && *s == ';')) {
        was_space = isspace((unsigned char)*s) != 0;
        ++s;
    }
    return s;
}

/* What inih's ini_parse_stream makes of one line (the rules in the header), so that a syntax
 * error is reported here, at its line, before inih goes on past it and a later key is reported
 * instead. *text is the line without surrounding whitespace. */
static line_kind_t classify_line(const char *line, int first, int *prev_name, const char **text,
                                 size_t *text_len)
{
    const char *p = line;
    if (first && (unsigned char)p[0] == 0xefu && (unsigned char)p[1] == 0xbbu &&
        (unsigned char)p[2] == 0xbfu) {
        p += 3;
    }
    while (*p != '\0' && isspace((unsigned char)*p)) {
        ++p;
    }
    const char *e = p + strlen(p);
    while (e > p && isspace((unsigned char)e[-1])) {
        --e;
    }
    *text = p;
    *text_len = (size_t)(e - p);
    if (p == e || *p == ';' || *p == '#') {
        return line_blank;
    }
    if (*prev_name && p > line) {
        return line_continuation; /* inih hands it to the handler as more of the last value */
    }
    if (*p == '[') {
        const char *f = find_chars_or_comment(p + 1, e, "]");
        if (f < e && *f == ']') {
            *prev_name = 0;
            return line_section;
        }
        return line_unclosed;
    }
    const char *f = find_chars_or_comment(p, e, "=:");
    if (f < e) {
        *prev_name = f > p;
        return line_key;
    }
    return line_no_separator;
}

/* The next physical line of the file or string into self->buf ('\n' kept). Returns 0 at the end
 * of the input, else 1 with *len, and *more set if the line goes on past self->buf. */
static int next_line(scenario_file_t *self, size_t *len, int *more)
{
    size_t n = 0u;
    *more = 0;
    if (self->f != NULL) {
        /* byte by byte, so that a NUL inside a line is seen (fgets would hide it) */
        self->nul = 0;
        int ch = EOF;
        while (n + 1u < sizeof self->buf && (ch = getc(self->f)) != EOF) {
            self->nul |= ch == '\0';
            self->buf[n++] = (char)(ch == '\0' ? ' ' : ch);
            if (ch == '\n') {
                break;
            }
        }
        if (n == 0u) {
            return 0;
        }
        self->buf[n] = '\0';
        *more = self->buf[n - 1u] != '\n' && (ch = getc(self->f)) != EOF;
    } else {
        if (self->str == NULL || *self->str == '\0') {
            return 0;
        }
        while (n + 1u < sizeof self->buf && *self->str != '\0') {
            const char ch = *self->str++;
            self->buf[n++] = ch;
            if (ch == '\n') {
                break;
            }
        }
        self->buf[n] = '\0';
        *more = (n == 0u || self->buf[n - 1u] != '\n') && *self->str != '\0';
    }
    *len = n;
    return 1;
}

static void line_err(scenario_file_t *self, const char *expected, const char *text,
                     size_t text_len)
{
    char shown[160];
    self->failed = 1;
    self->err_line = self->line;
    snprintf(self->msg, sizeof self->msg, "expected %s, got '%s'", expected,
             scenario_file_escape(shown, sizeof shown, text, text_len));
}

char *scenario_file_reader(char *str, int num, void *stream)
{
    scenario_file_t *self = stream;
    size_t len;
    int more;
    const char *text;
    size_t text_len;
    if (self->failed || num < 3 || !next_line(self, &len, &more)) {
        return NULL;
    }
    const size_t max = (size_t)num < sizeof self->buf ? (size_t)num - 1u : sizeof self->buf - 1u;
    const int has_nl = len > 0u && self->buf[len - 1u] == '\n';
    self->line++;
    if (self->nul) {
        self->failed = 1;
        self->err_line = self->line;
        snprintf(self->msg, sizeof self->msg, "expected text, got a NUL byte in the line");
        return NULL;
    }
    /* at most max - 1 characters before the '\n' (or the end of the input): inih needs the last
     * byte of its buffer for the NUL and one to see the '\n', else it would split the line */
    if (len - (size_t)has_nl > max - 1u || more) {
        self->failed = 1;
        self->err_line = self->line;
        snprintf(self->msg, sizeof self->msg,
                 "expected a line of at most %d characters, got a longer one", (int)max - 1);
        return NULL;
    }
    switch (classify_line(self->buf, self->line == 1, &self->prev_name, &text, &text_len)) {
    case line_unclosed:
        line_err(self, "']' to close the section header", text, text_len);
        return NULL;
    case line_no_separator:
        line_err(self, "'[section]', 'key = value' or a comment", text, text_len);
        return NULL;
    case line_blank:
    case line_section:
    case line_key:
    case line_continuation:
    default:
        break;
    }
    memcpy(str, self->buf, len + 1u);
    return str;
}

int scenario_file_path(const char *scenario, const char *rel, char *out, size_t n)
{
    const char *slash = strrchr(scenario, '/');
    const int dir = (rel[0] != '/' && slash != NULL) ? (int)(slash - scenario) + 1 : 0;
    const int w = snprintf(out, n, "%.*s%s", dir, scenario, rel);
    if (w < 0 || (size_t)w >= n) {
        if (n > 0u) {
            out[0] = '\0';
        }
        return -1;
    }
    return 0;
}
