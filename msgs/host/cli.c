/* msgs/host/cli.c - see cli.h. */
#include "msgs/host/cli.h"

#include <string.h>

void cli_opt_error(FILE *out, const char *prog, int ch, int opt, char *const argv[], int ind)
{
    const char *word = argv[ind - 1];
    const char shortopt[3] = {'-', (char)opt, '\0'};
    const char *name = (opt == 0 || strncmp(word, "--", 2) == 0) ? word : shortopt;
    fprintf(out, "%s: %s '%s'%s (see %s --help)\n", prog,
            ch == ':' ? "option" : "unknown option", name, ch == ':' ? " needs a value" : "",
            prog);
}

int cli_args_end(FILE *out, const char *prog, int argc, char *const argv[], int ind,
                 const char *scenario)
{
    if (ind < argc) {
        fprintf(out, "%s: unexpected argument '%s' (see %s --help)\n", prog, argv[ind], prog);
        return 2;
    }
    if (scenario == NULL) {
        fprintf(out, "%s: --scenario FILE is required (see %s --help)\n", prog, prog);
        return 2;
    }
    return 0;
}
