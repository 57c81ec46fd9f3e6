/*
 * msgs/link/link_faults.h - the [faults] section of a scenario file: fault injection configured
 * per scenario (issue 7), read by BOTH processes (host_sim's scenario.c and the controller's
 * ctl_scenario.c call link_faults_key for every key of the section, so both report the same
 * error at the same line). docs/scenario-format.md, "[faults]".
 *
 *   [faults]
 *   state_inject = SPEC       host_sim serve's --inject: the states it sends (link_inject.h SPEC,
 *                             "KIND:P[,KIND:P...]")
 *   cmd_inject = SPEC         the controller's --inject: the commands it sends
 *   inject_seed = N           both PRNG seeds (serve --seed, controller --inject-seed), unsigned
 *                             64-bit, decimal or 0x hex; default 1
 *   inject_delay_msgs = N     D of the delay kind for both (--inject-delay), 2..30, default 3
 *
 * A command-line option overrides the file's key (the whole SPEC, not per kind). A CAN-only kind
 * in a SPEC is accepted here and refused when the link is an LCM one (link_set_inject).
 * Errors (the caller records them with its scenario reader, msgs/host/scenario_file.h, as one
 * line FILE:LINE: [faults] KEY: expected ..., got '...'): an unknown key, a SPEC
 * link_inject_parse rejects, a seed that is not an unsigned integer, a delay outside 2..30. This
 * file does not depend on the reader (msgs/link/ is linked without msgs/host/ by some tests).
 *
 * Host code (stdio for the messages), no allocation, no globals.
 */
#ifndef MSGS_LINK_LINK_FAULTS_H
#define MSGS_LINK_LINK_FAULTS_H

#include <stdint.h>

#include <stddef.h>

#include "msgs/link/link_inject.h"

/** The section's name. */
#define LINK_FAULTS_SECTION "faults"

/** One direction's injection as read: have = 0 when the file does not set it. */
typedef struct {
    int have;
    double p[LINK_INJ_KINDS];
} link_faults_spec_t;

typedef struct {
    link_faults_spec_t state_inject; /**< [faults] state_inject (host_sim serve) */
    link_faults_spec_t cmd_inject;   /**< [faults] cmd_inject (controller) */
    int have_seed;
    uint64_t seed;                   /**< [faults] inject_seed */
    unsigned delay_msgs;             /**< [faults] inject_delay_msgs, 0 = not set */
} link_faults_t;

/** Nothing set (every have 0, delay_msgs 0). */
void link_faults_init(link_faults_t *self);

/** link_faults_key results. */
#define LINK_FAULTS_OK 0
#define LINK_FAULTS_BAD_VALUE (-1)   /**< echo the value as "got" */
#define LINK_FAULTS_UNKNOWN_KEY (-2) /**< echo the key as "got" */

/**
 * One key = value of the [faults] section into self. Returns LINK_FAULTS_OK, or an error with
 * the "expected ..." text in expected (NUL-terminated, cut to n - 1 bytes; n > 0) and self
 * unchanged for that key.
 */
int link_faults_key(link_faults_t *self, const char *key, const char *value, char *expected, size_t n);

#endif /* MSGS_LINK_LINK_FAULTS_H */
