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
 * msgs/host/scenario_file.h, the same reader as the controller's parser, and so is the grammar
 * of a number (scenario_number_parse: C floats and the pi forms; a number error ends in its
 * reason, "got '9.81x' (text after the number)"). Set-up code only: uses
 * stdio; allocates nothing.
 */
#ifndef HOST_SIM_SCENARIO_H
#define HOST_SIM_SCENARIO_H

#include <stddef.h>

#include "host_sim/plant.h"
#include "msgs/host/scenario_file.h"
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

/* scenario_load with overrides: after the file's own lines, each of sets (NULL: none;
 * "SECTION.KEY=VALUE", msgs/host/scenario_file.h) is checked and applied by the same table as
 * a line "KEY = VALUE" of [SECTION] after the file (an unknown section or key is an error; the
 * controller's sections are skipped, as the file's are). An override's error is one line
 * without the file's name, e.g.
 *   "--set sim.substeps=0: expected an integer in [1, 10000], got '0'" */
int scenario_load_sets(const char *path, const scenario_sets_t *sets, scenario_t *s, char *err,
                       size_t err_len);

/* The numbers of keys[0..n) ("SECTION.KEY", split at the last '.': "controller.interaction.
 * f_d_n" is key f_d_n of [controller.interaction]) as the file at path gives them, in ANY
 * section, the controller's too: each value read with the scenario-number grammar
 * (msgs/host/scenario_file.h, the one both parsers use), the last one if a key is set twice.
 * The overrides of sets (NULL: none) come after the file's lines, as in scenario_load_sets: an
 * override of an asked key sets it, others are not read.
 * found[i] = 1 and values[i] set for a key the file sets, found[i] = 0 (values[i] untouched)
 * for one it does not. Only the asked keys are read: no other check of the sections than the
 * line syntax (scenario_load checks the plant's, ctl_scenario_load the controller's).
 * Returns 0, or -1 with ONE line in err as scenario_load's, e.g.
 *   "F:12: [controller.interaction] f_d_n: expected a number, got 'x' (not a number)"
 * (an asked key without a '.' is "F:0: [] KEY: expected SECTION.KEY, got 'KEY'"). */
int scenario_numbers(const char *path, const scenario_sets_t *sets, const char *const *keys,
                     size_t n, double *values, int *found, char *err, size_t err_len);

#endif /* HOST_SIM_SCENARIO_H */
