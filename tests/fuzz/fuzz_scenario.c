/*
 * tests/fuzz/fuzz_scenario.c - libFuzzer target: scenario file bytes -> both scenario parsers,
 * the plant's (host_sim/scenario.h, scenario_load from a file) and the controller's
 * (firmware/port/host/ctl_scenario.h, from a file and from a string).
 *
 * Input: the file content, as is. It is written to one temporary file per process (the plant's
 * parser reads only files) and handed to ctl_scenario_load_string as a NUL-terminated copy.
 *
 * Invariants (abort on violation):
 *   - plant: scenario_load returns 0 and the result passes plant_config_check (its header's
 *     promise), or -1 with ONE line: non-empty, no newline, NUL-terminated in the buffer, of the
 *     form "PATH:LINE: ..." with LINE a decimal number no larger than the input's line
 *     count + 1, and no control character (echoed file text is escaped, msgs/host/scenario_file.h);
 *   - controller: ctl_scenario_load_string returns ok and app_init accepts the configuration on a
 *     fresh app_t (its header's promise), or a status among the documented ones with ONE line,
 *     non-empty, no newline or other control character, starting with "NAME:" (NAME the name
 *     passed in);
 *   - for inputs without NUL bytes, reading the same bytes from the file (ctl_scenario_load) gives
 *     the same status and the same message (the FILE and string inputs of the one line reader,
 *     msgs/host/scenario_file.h, must agree).
 */
#include <string.h>
#include <unistd.h>

#include "firmware/app/app.h"
#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/plant.h"
#include "host_sim/scenario.h"
#include "tests/fuzz/fuzz_common.h"

#define ERR_LEN 512

static char path[64];
static int fd = -1;

static void cleanup(void)
{
    if (fd >= 0) {
        (void)close(fd);
        (void)unlink(path);
    }
}

static size_t count_lines(const uint8_t *d, size_t n)
{
    size_t i, lines = 1u;
    for (i = 0u; i < n; i++) {
        lines += d[i] == '\n';
    }
    return lines;
}

/* ONE line: non-empty, NUL-terminated inside the buffer (a long message is truncated, as both
 * headers allow), and no newline, carriage return or other control character (below 0x20, or
 * 0x7f): both parsers echo file text only through scenario_file_escape, which writes a lone CR
 * inside an INI line as \r, so a raw one here would break the one-line message on a terminal. */
static void check_one_line(const char *err, const char *who)
{
    const size_t n = strnlen(err, ERR_LEN);
    FUZZ_CHECK(n > 0u && n < ERR_LEN, who);
    for (size_t i = 0u; i < n; i++) {
        const unsigned char ch = (unsigned char)err[i];
        FUZZ_CHECK(ch >= 0x20u && ch != 0x7fu, who);
    }
}

static void check_plant(const uint8_t *data, size_t size)
{
    static scenario_t s; /* large-ish; static storage in a test process */
    char err[ERR_LEN];
    int rc;
    memset(err, 0, sizeof err);
    rc = scenario_load(path, &s, err, sizeof err);
    FUZZ_CHECK(rc == 0 || rc == -1, "scenario_load returns 0 or -1");
    if (rc == 0) {
        FUZZ_CHECK(plant_config_check(&s.plant) == 0, "a loaded scenario passes plant_config_check");
        return;
    }
    check_one_line(err, "plant error is one line");
    {
        const size_t pl = strlen(path);
        char *end = NULL;
        unsigned long line;
        FUZZ_CHECK(strncmp(err, path, pl) == 0 && err[pl] == ':', "plant error starts with PATH:");
        line = strtoul(err + pl + 1u, &end, 10);
        FUZZ_CHECK(end != err + pl + 1u && *end == ':', "plant error has PATH:LINE:");
        FUZZ_CHECK(line <= count_lines(data, size) + 1u, "plant error line within the file");
    }
}

static void check_ctl(const uint8_t *data, size_t size)
{
    static const char name[] = "fuzz.ini";
    char err[ERR_LEN], err_file[ERR_LEN];
    char *text = malloc(size + 1u);
    app_config_t cfg, cfg_file;
    ctl_scenario_status_t st, st_file;
    FUZZ_CHECK(text != NULL, "malloc");
    memcpy(text, data, size);
    text[size] = '\0';
    memset(err, 0, sizeof err);
    st = ctl_scenario_load_string(text, name, &cfg, err, sizeof err);
    free(text);
    FUZZ_CHECK(st == ctl_scenario_ok || st == ctl_scenario_err_open || st == ctl_scenario_err_syntax ||
                   st == ctl_scenario_err_config,
               "ctl status is a documented one");
    if (st == ctl_scenario_ok) {
        app_t *scratch = calloc(1u, sizeof *scratch);
        FUZZ_CHECK(scratch != NULL, "calloc");
        FUZZ_CHECK(app_init(scratch, &cfg) == app_ok, "a loaded controller config passes app_init");
        free(scratch);
    } else {
        check_one_line(err, "controller error is one line");
        FUZZ_CHECK(strncmp(err, name, sizeof name - 1u) == 0 && err[sizeof name - 1u] == ':',
                   "controller error starts with NAME:");
    }
    if (memchr(data, '\0', size) == NULL) {
        /* same bytes through the file reader; messages compared after the name */
        memset(err_file, 0, sizeof err_file);
        st_file = ctl_scenario_load(path, &cfg_file, err_file, sizeof err_file);
        FUZZ_CHECK(st_file == st, "file and string readers give the same status");
        if (st != ctl_scenario_ok) {
            /* the same message after the name; a message that filled the buffer is cut at
             * ERR_LEN - 1 bytes, and the longer path cuts it earlier: then the shorter tail must
             * be a prefix of the other (found by the fuzzer once escaping made messages longer) */
            const size_t pl = strlen(path);
            const char *tf = err_file + pl, *ts = err + sizeof name - 1u;
            const size_t lf = strlen(tf), ls = strlen(ts);
            const int cut = strlen(err_file) == ERR_LEN - 1u || strlen(err) == ERR_LEN - 1u;
            FUZZ_CHECK(strncmp(err_file, path, pl) == 0 &&
                           (cut ? strncmp(tf, ts, lf < ls ? lf : ls) == 0 : strcmp(tf, ts) == 0),
                       "file and string readers give the same message");
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    FUZZ_SELFTEST(data, size);
    if (fd < 0) {
        const char *tmp = getenv("TMPDIR");
        (void)snprintf(path, sizeof path, "%s/fuzz_scenario.XXXXXX", tmp != NULL && strlen(tmp) < 32u ? tmp : "/tmp");
        fd = mkstemp(path);
        FUZZ_CHECK(fd >= 0, "temporary scenario file");
        (void)atexit(cleanup);
    }
    FUZZ_CHECK(ftruncate(fd, 0) == 0 && pwrite(fd, data, size, 0) == (ssize_t)size, "write the input");
    check_plant(data, size);
    check_ctl(data, size);
    return 0;
}
