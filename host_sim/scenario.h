/* scenario.h - scenario files (INI, parsed with inih) for the plant simulator.
 *
 * Format: docs/scenario-format.md (every key, unit, default). Sections [controller],
 * [controller.*], [trajectory] and [trajectory.*] belong to the controller and are skipped;
 * [faults] is read by both processes (msgs/link/link_faults.h, the same key parser); every
 * other section is the simulator's, and an unknown section or key, a malformed or out-of-range
 * value, or an INI syntax error is an error reported as ONE line
 *   FILE:LINE: [section] key: expected ..., got '...'
 * or, for a line-level syntax error (checked on every line, the controller's sections too),
 *   FILE:LINE: expected ']' to close the section header, got '[sim'
 * Only the FIRST error of the file is reported; control characters in echoed text are escaped
 * (\r, \t, \xNN) so the message stays one line. The line-level rules and messages are those of
 * msgs/host/scenario_file.h, the same reader as the controller's parser. Set-up code only: uses
 * stdio; allocates nothing.
 */
#ifndef HOST_SIM_SCENARIO_H
#define HOST_SIM_SCENARIO_H

#include <stddef.h>

#include "host_sim/plant.h"
#include "msgs/link/link_faults.h"

typedef struct {
    plant_config_t plant;
    plant_input_t input;  /* constant open-loop input of `host_sim run` */
    double duration_s;    /* run length, s (default 1) */
    link_faults_t faults; /* [faults]: fault injection of both processes (msgs/link/link_faults.h);
                             serve uses state_inject, inject_seed, inject_delay_msgs */
} scenario_t;

/* Defaults of docs/scenario-format.md (plant_config_default, zero input, 1 s). */
void scenario_default(scenario_t *s);

/* Loads path over the defaults. Returns 0, or -1 with the one-line message (no newline) in
 * err (err_len bytes, truncated if shorter). The result has passed plant_config_check. */
int scenario_load(const char *path, scenario_t *s, char *err, size_t err_len);

#endif /* HOST_SIM_SCENARIO_H */
