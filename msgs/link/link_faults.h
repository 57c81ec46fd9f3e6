/*
 * msgs/link/link_faults.h - the [faults] section of a scenario file: fault injection configured
 * per scenario, read by BOTH processes (host_sim's scenario.c and the controller's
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
 *   inject_cooldown = N       clean messages after every event for both (--inject-cooldown),
 *                             0..1000, default 4 (LINK_INJECT_COOLDOWN_DEFAULT). 0 makes the
 *                             events independent from message to message (i.i.d. loss, as a
 *                             noisy bus); refused with reorder or delay, which hold a unit.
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

#include "msgs/link/link.h"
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
    int have_cooldown;
    unsigned cooldown;               /**< [faults] inject_cooldown */
} link_faults_t;

/** Largest inject_cooldown / --inject-cooldown. */
#define LINK_FAULTS_COOLDOWN_MAX 1000u

/** What a program's command line gave for its direction (NULL / 0: not given). */
typedef struct {
    const double *p;       /**< --inject SPEC, parsed; NULL: not given */
    int have_seed;
    uint64_t seed;         /**< --inject-seed (serve: --seed) */
    unsigned delay_msgs;   /**< --inject-delay, 0: not given */
    int have_cooldown;
    unsigned cooldown;     /**< --inject-cooldown */
} link_faults_opt_t;

/** The injection options both programs take (their option names differ only for the seed). */
typedef enum {
    link_faults_opt_inject = 0, /**< --inject SPEC */
    link_faults_opt_seed,       /**< --inject-seed N (host_sim serve: --seed N) */
    link_faults_opt_delay,      /**< --inject-delay N, 2..30 */
    link_faults_opt_cooldown    /**< --inject-cooldown N, 0..LINK_FAULTS_COOLDOWN_MAX */
} link_faults_opt_kind_t;

/**
 * One injection option's value into o, with the same rules as the file's keys; an --inject SPEC
 * is parsed into p_store and o->p points there. Returns 0, or -1 with the "expected ..." text in
 * expected (NUL-terminated, n > 0) and o unchanged; the caller prints
 * "PROG: --OPTION: expected EXPECTED, got 'VALUE'". Start from a zeroed o (nothing given).
 */
int link_faults_opt_parse(link_faults_opt_t *o, double p_store[LINK_INJ_KINDS],
                          link_faults_opt_kind_t kind, const char *value, char *expected, size_t n);

/** getopt_long short codes both programs give the injection options (serve's --seed is 'S'). */
#define LINK_FAULTS_GETOPT_CODES "iSDC"

/**
 * A getopt_long code of LINK_FAULTS_GETOPT_CODES ('i' --inject, 'S' the seed option, 'D'
 * --inject-delay, 'C' --inject-cooldown) with its value, for program prog whose seed option is
 * named seed_opt ("inject-seed" or "seed"): link_faults_opt_parse, and on error one line
 * "PROG: --OPTION: expected ..., got 'VALUE'" on stderr. Returns 0, or -1 (exit with 2).
 */
int link_faults_getopt(link_faults_opt_t *o, double p_store[LINK_INJ_KINDS], int code,
                       const char *value, const char *prog, const char *seed_opt);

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

/**
 * Sets up inj for one direction, each setting from the option if given, else from the file
 * (spec: fa->state_inject or fa->cmd_inject, named key in messages), else the default (seed 1,
 * delay 3, cooldown LINK_INJECT_COOLDOWN_DEFAULT), and attaches it to link (link_set_inject).
 * Returns 1 when attached, 0 when neither the option nor the file asks for injection (inj and
 * link untouched), -1 when refused, with one line in err (no trailing newline; the caller
 * prefixes the program name when the SPEC came from the option, the scenario path otherwise;
 * *from_file says which): a CAN-only kind on an LCM link (url, the link's URL, is named when the
 * SPEC came from the file), or cooldown 0 with reorder or delay.
 */
int link_faults_attach(link_t *link, link_inject_t *inj, const link_faults_opt_t *opt,
                       const link_faults_t *fa, const link_faults_spec_t *spec, const char *key,
                       const char *url, int *from_file, char *err, size_t n);

#endif /* MSGS_LINK_LINK_FAULTS_H */
