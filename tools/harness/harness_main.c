/* bin/harness - runs one scenario in process (plant + controller, tools/harness/harness.h).
 *
 *   harness --scenario FILE [--set SECTION.KEY=VALUE]... [--log out.csv] [--duration S] [--quiet]
 *
 * Exit status: 0 run completed (the summary says how well it tracked), 1 a latched fault or a
 * non-finite output occurred, 2 usage or scenario error (one line on stderr). */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>

#include "msgs/host/cli.h"
#include "msgs/host/version.h"
#include "tools/harness/harness.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: harness --scenario FILE [--set SECTION.KEY=VALUE]... [--log OUT.csv]\n"
            "               [--duration S] [--quiet]\n"
            "  --scenario FILE  scenario INI (plant sections + [controller*]/[trajectory*])\n"
            "  --set SECTION.KEY=VALUE\n"
            "                   a scenario value over the file's, checked as the file's by both\n"
            "                   readers (e.g. --set controller.joint1.kp=6.25; repeatable, up\n"
            "                   to 32)\n"
            "  --log OUT.csv    write one CSV row per 1 ms period (columns: tools/harness/harness.h)\n"
            "  --duration S     run length in s (default: [sim] duration_s of the scenario)\n"
            "  --quiet          no summary on stdout\n"
            "  --help           this text\n"
            "  --version        the program's version\n"
            "Deterministic: the same scenario gives a bit-identical log.\n"
            "Exit: 0 ok, 1 fault/non-finite output during the run, 2 usage or scenario error.\n");
}

int main(int argc, char **argv)
{
    enum { opt_set = 256, opt_version };
    static const struct option opts[] = {
        {"scenario", required_argument, NULL, 's'}, {"log", required_argument, NULL, 'l'},
        {"duration", required_argument, NULL, 'd'}, {"quiet", no_argument, NULL, 'q'},
        {"set", required_argument, NULL, opt_set},  {"version", no_argument, NULL, opt_version},
        {"help", no_argument, NULL, 'h'},           {NULL, 0, NULL, 0},
    };
    static scenario_sets_t sets; /* --set overrides (pointers into argv) */
    const char *scenario = NULL;
    const char *log_path = NULL;
    double duration = -1.0;
    int quiet = 0;
    int c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":s:l:d:qh", opts, NULL)) != -1) {
        switch (c) {
        case 's': scenario = optarg; break;
        case 'l': log_path = optarg; break;
        case 'd': {
            char *end = NULL;
            duration = strtod(optarg, &end);
            if (end == optarg || *end != '\0' || !(duration > 0.0) || duration > 1e6) {
                fprintf(stderr, "harness: --duration: expected seconds in (0, 1e6], got '%s'\n",
                        optarg);
                return 2;
            }
            break;
        }
        case 'q': quiet = 1; break;
        case opt_set:
            if (scenario_sets_add(&sets, optarg) != 0) {
                fprintf(stderr, "harness: --set %s: expected at most %d overrides\n", optarg,
                        SCENARIO_SET_MAX);
                return 2;
            }
            break;
        case opt_version: fputs(BENCH_VERSION_LINE("harness"), stdout); return 0;
        case 'h': usage(stdout); return 0;
        default: cli_opt_error(stderr, "harness", c, optopt, argv, optind); return 2;
        }
    }
    if (cli_args_end(stderr, "harness", argc, argv, optind, scenario) != 0) {
        return 2;
    }
    static harness_t h; /* large: plant + app; one instance per process */
    char err[512];
    if (harness_load_sets(&h, scenario, &sets, err, sizeof err) != 0) {
        fprintf(stderr, "harness: %s\n", err);
        return 2;
    }
    FILE *log = NULL;
    if (log_path != NULL) {
        log = fopen(log_path, "w");
        if (log == NULL) {
            fprintf(stderr, "harness: cannot write %s\n", log_path);
            return 2;
        }
        h.log = log;
        harness_log_header(&h);
    }
    harness_run(&h, duration > 0.0 ? duration : h.duration_s);
    if (log != NULL && fclose(log) != 0) {
        fprintf(stderr, "harness: error writing %s\n", log_path);
        return 2;
    }
    if (!quiet) {
        harness_print_summary(&h, stdout);
    }
    return (h.app.err.fault_periods != 0u || h.app.err.nonfinite != 0u) ? 1 : 0;
}
