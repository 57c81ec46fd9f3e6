/* msgs/link/link_faults.c - the [faults] section of a scenario file; see link_faults.h. */
#include "msgs/link/link_faults.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void link_faults_init(link_faults_t *self)
{
    memset(self, 0, sizeof *self);
}

static int spec_key(link_faults_spec_t *sp, const char *value, char *expected, size_t n)
{
    char why[160];
    double p[LINK_INJ_KINDS];
    memset(p, 0, sizeof p);
    if (link_inject_parse(value, p, why, sizeof why) != 0) {
        (void)snprintf(expected, n, "KIND:P[,KIND:P...] with KIND in corrupt|drop|repeat|reorder|"
                       "truncate|unknown_id|wrong_node|delay and P in [0, 0.2] (%s)", why);
        return LINK_FAULTS_BAD_VALUE;
    }
    memcpy(sp->p, p, sizeof sp->p);
    sp->have = 1;
    return LINK_FAULTS_OK;
}

int link_faults_key(link_faults_t *self, const char *key, const char *value, char *expected, size_t n)
{
    char *end = NULL;
    if (strcmp(key, "state_inject") == 0) {
        return spec_key(&self->state_inject, value, expected, n);
    }
    if (strcmp(key, "cmd_inject") == 0) {
        return spec_key(&self->cmd_inject, value, expected, n);
    }
    if (strcmp(key, "inject_seed") == 0) {
        errno = 0;
        const unsigned long long v = strtoull(value, &end, 0);
        if (*value == '\0' || *value == '-' || *end != '\0' || errno == ERANGE) {
            (void)snprintf(expected, n, "an unsigned 64-bit integer");
            return LINK_FAULTS_BAD_VALUE;
        }
        self->seed = (uint64_t)v;
        self->have_seed = 1;
        return LINK_FAULTS_OK;
    }
    if (strcmp(key, "inject_delay_msgs") == 0) {
        errno = 0;
        const long v = strtol(value, &end, 10);
        if (*value == '\0' || *end != '\0' || errno == ERANGE || v < (long)LINK_INJECT_DELAY_MIN ||
            v > (long)LINK_INJECT_DELAY_MAX) {
            (void)snprintf(expected, n, "an integer in 2..30 (messages)");
            return LINK_FAULTS_BAD_VALUE;
        }
        self->delay_msgs = (unsigned)v;
        return LINK_FAULTS_OK;
    }
    (void)snprintf(expected, n, "one of state_inject, cmd_inject, inject_seed, inject_delay_msgs");
    return LINK_FAULTS_UNKNOWN_KEY;
}
