/* msgs/link/link_inject.c - send-side fault injection; see link_inject.h. */
#include "msgs/link/link_inject.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/can_fd_codec.h"
#include "msgs/e2e.h"
#include "msgs/host/scenario_file.h"

static const char *const kind_names[LINK_INJ_KINDS] = {"corrupt",  "drop",       "repeat",     "reorder",
                                                       "truncate", "unknown_id", "wrong_node", "delay"};

#define NODE_SHIFT 5u
#define NODE_BITS 0x7E0u     /* bits 5..10 of an 11-bit id: the node */
#define UNKNOWN_NODE 3u      /* msgs/robot.dbc has nodes 1 and 2 only */

const char *link_inject_kind_name(int kind)
{
    return (kind >= 0 && kind < (int)LINK_INJ_KINDS) ? kind_names[kind] : "?";
}

int link_inject_kind_can_only(int kind)
{
    return kind == (int)link_inj_truncate || kind == (int)link_inj_unknown_id ||
           kind == (int)link_inj_wrong_node;
}

int link_inject_parse(const char *spec, double p[LINK_INJ_KINDS], char *err, size_t err_len)
{
    char buf[256];
    double sum = 0.0;
    if (strlen(spec) >= sizeof buf) {
        (void)snprintf(err, err_len, "inject spec longer than %zu characters", sizeof buf - 1u);
        return -1;
    }
    memcpy(buf, spec, strlen(spec) + 1u);
    /* echoed pieces of the spec are escaped (scenario_file_escape): the message stays one line
     * whatever bytes a scenario file or an option carried */
    char e[4u * sizeof buf];
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok != NULL; tok = strtok_r(NULL, ",", &save)) {
        char *colon = strchr(tok, ':');
        char *end;
        int k;
        if (colon == NULL) {
            (void)snprintf(err, err_len, "'%s' is not KIND:P",
                           scenario_file_escape(e, sizeof e, tok, strlen(tok)));
            return -1;
        }
        *colon = '\0';
        for (k = 0; k < (int)LINK_INJ_KINDS && strcmp(tok, kind_names[k]) != 0; ++k) {
        }
        if (k == (int)LINK_INJ_KINDS) {
            (void)snprintf(err, err_len, "unknown kind '%s' (corrupt|drop|repeat|reorder|truncate|"
                           "unknown_id|wrong_node|delay)",
                           scenario_file_escape(e, sizeof e, tok, strlen(tok)));
            return -1;
        }
        const double v = strtod(colon + 1, &end);
        if (end == colon + 1 || *end != '\0' || !(v >= 0.0 && v <= 0.2)) {
            (void)snprintf(err, err_len, "%s: P must be in [0, 0.2], got '%s'", tok,
                           scenario_file_escape(e, sizeof e, colon + 1, strlen(colon + 1)));
            return -1;
        }
        p[k] = v;
    }
    for (int k = 0; k < (int)LINK_INJ_KINDS; ++k) {
        sum += p[k];
    }
    if (sum > 1.0) {
        (void)snprintf(err, err_len, "probabilities sum to %g > 1", sum);
        return -1;
    }
    return 0;
}

/* splitmix64 (Steele, Lea, Flood 2014): a full-period 64-bit generator, enough for picking
 * events; seeded directly. */
static uint64_t rng_u64(link_inject_t *self)
{
    uint64_t z = (self->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double rng_uniform(link_inject_t *self)
{
    return (double)(rng_u64(self) >> 11) * (1.0 / 9007199254740992.0); /* [0, 1), 53 bits */
}

static uint32_t rng_below(link_inject_t *self, uint32_t n)
{
    return (uint32_t)(rng_u64(self) % (uint64_t)n);
}

void link_inject_init(link_inject_t *self, const double p[LINK_INJ_KINDS], uint64_t seed,
                      unsigned cooldown)
{
    memset(self, 0, sizeof *self);
    memcpy(self->p, p, sizeof self->p);
    self->cooldown = cooldown;
    self->rng = seed;
    self->ev = -1;
    self->delay_msgs = LINK_INJECT_DELAY_DEFAULT;
}

int link_inject_set_delay(link_inject_t *self, unsigned delay_msgs)
{
    if (delay_msgs < LINK_INJECT_DELAY_MIN || delay_msgs > LINK_INJECT_DELAY_MAX) {
        return -1;
    }
    self->delay_msgs = delay_msgs;
    return 0;
}

int link_inject_uses_can_only(const link_inject_t *self)
{
    for (int k = 0; k < (int)LINK_INJ_KINDS; ++k) {
        if (link_inject_kind_can_only(k) && self->p[k] > 0.0) {
            return 1;
        }
    }
    return 0;
}

void link_inject_begin(link_inject_t *self, unsigned n_units)
{
    self->ev = -1;
    self->unit_ix = 0u;
    if (self->held) {
        self->held_msgs++;
    }
    if (self->may_inject && self->cool_left == 0u) {
        const double r = rng_uniform(self);
        double acc = 0.0;
        for (int k = 0; k < (int)LINK_INJ_KINDS; ++k) {
            acc += self->p[k];
            if (r < acc) {
                self->ev = k;
                break;
            }
        }
    } else if (self->cool_left > 0u) {
        self->cool_left--;
    }
    if (self->ev >= 0) {
        self->ev_unit = n_units > 1u ? rng_below(self, n_units) : 0u;
        /* a delayed unit is still held for delay_msgs messages: the cooldown starts after it */
        self->cool_left = self->cooldown + (self->ev == (int)link_inj_delay ? self->delay_msgs : 0u);
    }
}

static int emit1(link_inject_t *self, const link_inject_unit_t *u, link_inject_emit_t emit, void *ctx)
{
    if (emit(ctx, u) != 0) {
        self->emit_errors++;
        return -1;
    }
    self->published++;
    return 0;
}

/* The id of the same kind of CAN FD frame (command or state, plain or authenticated) for the next
 * joint count that has one, or 0 when id is no CAN FD frame of ours. */
static uint32_t fd_other_count_id(uint32_t id)
{
    static unsigned (*const count_of[4])(uint32_t) = {can_fd_cmd_count_of, can_fd_state_count_of,
                                                      can_fd_auth_cmd_count_of,
                                                      can_fd_auth_state_count_of};
    static uint32_t (*const id_of[4])(unsigned) = {can_fd_cmd_id, can_fd_state_id, can_fd_auth_cmd_id,
                                                   can_fd_auth_state_id};
    unsigned k, m;
    for (k = 0u; k < 4u; k++) {
        const unsigned n = count_of[k](id);
        for (m = n % 4u + 1u; n != 0u && m != n; m = m % 4u + 1u) {
            if (id_of[k](m) != 0u) {
                return id_of[k](m);
            }
        }
    }
    return 0u;
}

/* Would a CAN receiver's E2E check (the frame's profile, data id = its id) accept its CRC? A CAN FD
 * unit (longer than 8 bytes, or an id of msgs/robot_fd.dbc) is judged as can_fd_codec judges it.
 * An authenticated frame (CMD_A / STATE_A) never: its receiver checks the MAC first, over every
 * byte but the MAC's own and against them, and a changed frame passes it with probability 2^-48
 * (msgs/can_fd_codec.h), whatever its CRC. */
static int can_crc_matches(const link_inject_unit_t *u)
{
    if (can_fd_auth_cmd_count_of(u->id) != 0u || can_fd_auth_state_count_of(u->id) != 0u) {
        return 0;
    }
    if (u->len > 8u || fd_other_count_id(u->id) != 0u) {
        can_fd_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = u->id;
        f.len = (uint8_t)(u->len <= CAN_FD_MAX_LEN ? u->len : CAN_FD_MAX_LEN);
        memcpy(f.data, u->data, f.len);
        return can_fd_frame_crc_ok((e2e_profile_t)u->e2e_profile, &f);
    }
    return e2e_frame_crc_ok((e2e_profile_t)u->e2e_profile, (uint16_t)(u->id & 0xFFFFu), u->data,
                            u->len);
}

int link_inject_put(link_inject_t *self, const link_inject_unit_t *unit, link_inject_emit_t emit,
                    void *ctx)
{
    const unsigned ix = self->unit_ix++;
    link_inject_unit_t u;
    if (self->ev < 0 || ix != self->ev_unit) {
        return emit1(self, unit, emit, ctx);
    }
    u = *unit;
    switch ((link_inj_kind_t)self->ev) {
    case link_inj_corrupt: {
        /* LCM: skip the 8-byte fingerprint (see the header) */
        const uint32_t skip = u.e2e_profile != 0u ? 0u : 8u;
        const uint32_t nbits = u.len > skip ? ((uint32_t)u.len - skip) * 8u : 0u;
        const uint32_t nflip = 1u + rng_below(self, 3u);
        uint32_t done[3] = {0u, 0u, 0u};
        for (uint32_t i = 0u; i < nflip && nbits > 0u;) {
            const uint32_t bit = rng_below(self, nbits);
            int dup = 0;
            for (uint32_t j = 0u; j < i; ++j) {
                dup |= done[j] == bit;
            }
            if (!dup) {
                done[i++] = bit;
                u.data[skip + bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            }
        }
        self->corrupt_bits[nflip - 1u]++;
        break;
    }
    case link_inj_truncate: {
        const uint16_t dlc = (uint16_t)rng_below(self, u.len < 8u ? u.len : 8u);
        memset(&u.data[dlc], 0, (size_t)(u.len - dlc));
        u.len = dlc;
        break;
    }
    case link_inj_unknown_id:
        u.id = (u.id & ~(uint32_t)NODE_BITS) | (UNKNOWN_NODE << NODE_SHIFT);
        break;
    case link_inj_wrong_node: {
        const uint32_t node = (u.id & NODE_BITS) >> NODE_SHIFT;
        const uint32_t fd_id = fd_other_count_id(u.id);
        u.id = fd_id != 0u ? fd_id
                           : (u.id & ~(uint32_t)NODE_BITS) | ((node == 1u ? 2u : 1u) << NODE_SHIFT);
        break;
    }
    default: break;
    }
    switch ((link_inj_kind_t)self->ev) {
    case link_inj_drop: self->count[link_inj_drop]++; return 0;
    case link_inj_repeat:
        self->count[link_inj_repeat]++;
        return emit1(self, &u, emit, ctx) != 0 || emit1(self, &u, emit, ctx) != 0 ? -1 : 0;
    case link_inj_reorder:
    case link_inj_delay:
        if (self->held) { /* cannot happen (the cooldown outlasts a hold); send the old one rather
                             than lose it */
            (void)link_inject_flush(self, emit, ctx);
        }
        self->held_unit = u;
        self->held = 1;
        self->held_kind = self->ev;
        self->held_need = self->ev == (int)link_inj_delay ? self->delay_msgs : 1u;
        self->held_msgs = 0u;
        return 0;
    case link_inj_corrupt:
    case link_inj_truncate:
    case link_inj_wrong_node:
        if (u.e2e_profile != 0u && can_crc_matches(&u)) {
            self->undetectable++;
        }
        self->count[self->ev]++;
        return emit1(self, &u, emit, ctx);
    case link_inj_unknown_id:
        self->count[self->ev]++;
        return emit1(self, &u, emit, ctx);
    default: return emit1(self, &u, emit, ctx);
    }
}

int link_inject_end(link_inject_t *self, link_inject_emit_t emit, void *ctx)
{
    if (!self->held || self->held_msgs < self->held_need) {
        return 0;
    }
    self->held = 0;
    self->count[self->held_kind]++;
    return emit1(self, &self->held_unit, emit, ctx);
}

int link_inject_flush(link_inject_t *self, link_inject_emit_t emit, void *ctx)
{
    if (!self->held) {
        return 0;
    }
    self->held = 0;
    return emit1(self, &self->held_unit, emit, ctx);
}

void link_inject_write_json(FILE *f, const link_inject_t *self, int can)
{
    link_inject_t off;
    const link_inject_t *li = self;
    if (li == NULL) {
        memset(&off, 0, sizeof off);
        li = &off;
    }
    fprintf(f, "{\"enabled\": %s, \"unit\": \"%s\", \"delay_msgs\": %u, \"published\": %" PRIu64
               ", \"emit_errors\": %" PRIu64 ", \"undetectable\": %" PRIu64 ", \"corrupt_bits\": [%" PRIu64
               ", %" PRIu64 ", %" PRIu64 "]",
            self != NULL ? "true" : "false", can ? "frame" : "message", li->delay_msgs, li->published,
            li->emit_errors, li->undetectable, li->corrupt_bits[0], li->corrupt_bits[1],
            li->corrupt_bits[2]);
    for (int k = 0; k < (int)LINK_INJ_KINDS; ++k) {
        fprintf(f, ", \"%s\": %" PRIu64, link_inject_kind_name(k), li->count[k]);
    }
    fputc('}', f);
}
