/*
 * msgs/host/cli.h - the command-line error line shared by the programs of both processes
 * (bin/controller, bin/host_sim and its serve command, bin/harness). Host (OS) code, <stdio.h>.
 *
 * Every program reads its options with getopt_long, opterr = 0 and a leading ':' in the option
 * string, so getopt_long returns '?' for an unknown option and ':' for one missing its value, and
 * the program prints ONE line and exits with status 2 (tests/integration/test_bad_input.sh
 * checks every program). This is that line.
 */
#ifndef MSGS_HOST_CLI_H
#define MSGS_HOST_CLI_H

#include <stdio.h>

/* Writes to out, for ch == ':' (missing value)
 *   "PROG: option 'NAME' needs a value (see PROG --help)\n"
 * and for any other ch (getopt_long's '?')
 *   "PROG: unknown option 'NAME' (see PROG --help)\n"
 * Pass getopt's optopt as opt and optind as ind, right after getopt_long returned ch. NAME is the
 * offending word argv[ind - 1] for a long option (opt == 0, or the word starts with "--": glibc
 * has stepped past it), else "-" followed by the option character opt (in "-xy" argv[ind - 1] may
 * not be the offending word). prog is the program as its --help names it ("controller",
 * "host_sim serve"). Requires ind >= 1 and argv[ind - 1] a string, which getopt_long guarantees
 * when it returns '?' or ':'. Cost: one fprintf. */
void cli_opt_error(FILE *out, const char *prog, int ch, int opt, char *const argv[], int ind);

/* After the getopt_long loop: every program takes no operands and needs --scenario. Returns 0,
 * or 2 after ONE line on out:
 *   "PROG: unexpected argument 'WORD' (see PROG --help)\n"   when ind < argc (argv[ind] = WORD)
 *   "PROG: --scenario FILE is required (see PROG --help)\n"  when scenario is NULL
 * Cost: at most one fprintf. */
int cli_args_end(FILE *out, const char *prog, int argc, char *const argv[], int ind,
                 const char *scenario);

#endif /* MSGS_HOST_CLI_H */
