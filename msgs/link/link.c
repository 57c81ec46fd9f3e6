/* msgs/link/link.c - the backend table, URL dispatch and role checks; see link.h and link_impl.h. */
#include "msgs/link/link.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

#include "msgs/link/link_frames.h"
#include "msgs/link/link_impl.h"

/* The backends of this build, tried in order on the URL's scheme. A new backend: one line here
 * (link_impl.h). */
static const link_ops_t *const link_backends[] = {
#ifndef LINK_NO_LCM
    &link_ops_lcm,
#endif
    &link_ops_socketcan,
    &link_ops_slcan,
    &link_ops_canopen,
};
#define LINK_N_BACKENDS (sizeof link_backends / sizeof link_backends[0])

/* Schemes of backends a build can leave out, and what link_open says for their URLs then (a
 * build that has the backend never gets here: link_backends matches first). */
static const struct {
    const char *scheme;
    const char *reason;
} link_left_out[] = {
    {"lcm://", "this build has no LCM (built with -DLINK_NO_LCM)"},
};

uint64_t link_now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static uint64_t real_now_ns(void)
{
    struct timespec rt;
    (void)clock_gettime(CLOCK_REALTIME, &rt);
    return (uint64_t)rt.tv_sec * 1000000000u + (uint64_t)rt.tv_nsec;
}

uint64_t link_realtime_to_mono_ns(uint64_t real_ns)
{
    uint64_t best = UINT64_MAX, off = 0u, mono = 0u;
    for (int i = 0; i < 4 && best > 20000u; ++i) {
        const uint64_t r1 = real_now_ns(), m = link_now_ns(), r2 = real_now_ns();
        if (r2 >= r1 && r2 - r1 < best && r1 >= m) {
            best = r2 - r1;
            off = r1 + (r2 - r1) / 2u - m;
            mono = m;
        }
    }
    if (mono == 0u) {
        mono = link_now_ns();
    }
    return (real_ns != 0u && best != UINT64_MAX && real_ns >= off && real_ns - off <= mono)
               ? real_ns - off : mono;
}

void link_count_e2e(link_t *self, e2e_status_t st)
{
    if ((unsigned)st < (unsigned)E2E_STATUS_COUNT) {
        self->stats.e2e[st]++;
    }
}

static int has_prefix(const char *s, const char *prefix)
{
    return strncmp(s, prefix, strlen(prefix)) == 0;
}

/* "A", "A or B", "A, B or C": every backend's scheme + url_arg, for the error lines. */
static const char *url_forms(char *buf, size_t n)
{
    size_t i, len = 0u;
    buf[0] = '\0';
    for (i = 0u; i < LINK_N_BACKENDS && len < n; i++) {
        const char *sep = i == 0u ? "" : (i + 1u == LINK_N_BACKENDS ? " or " : ", ");
        const int w = snprintf(buf + len, n - len, "%s%s%s", sep, link_backends[i]->scheme,
                               link_backends[i]->url_arg);
        len = w < 0 ? n : len + (size_t)w;
    }
    return buf;
}

int link_open(link_t *self, const char *url, link_role_t role, char *err, size_t err_len)
{
    return link_open_joints(self, url, role, WIRE_N_JOINTS, err, err_len);
}

static int open_backend(link_t *self, const link_ops_t *ops, const char *rest, char *err,
                        size_t err_len)
{
    if (ops->open(self, rest, err, err_len) != 0) {
        return -1;
    }
    self->ops = ops;
    return 0;
}

/* The CAN tag's own SipHash key (msgs/link/link_auth.h: one key per use; the LCM tag's label is
 * link_lcm.c's). */
static const char can_key_label[] = "robot-bench can siphash24 key";

/* A frame backend's open with "#auth=KEYFILE" stripped from rest: the key is read before the
 * backend opens (a bad key file costs no connection), the backend sees auth_open, and its frames
 * are authenticated once it is open. */
static int open_frames(link_t *self, const link_ops_t *ops, const char *rest, char *err,
                       size_t err_len)
{
    char spec[512], what[32];
    unsigned char key[LINK_AUTH_KEY_BYTES], sip[LINK_AUTH_SIP_BYTES];
    size_t before = 0u;
    const char *keyfile = link_auth_fragment(rest, &before);
    int rc;
    if (keyfile == NULL) {
        return open_backend(self, ops, rest, err, err_len);
    }
    (void)snprintf(what, sizeof what, "%.*s", (int)(strlen(ops->scheme) - 3u), ops->scheme);
    if (before >= sizeof spec) {
        (void)snprintf(err, err_len, "%s: URL longer than %zu bytes before #auth=", what,
                       sizeof spec - 1u);
        return -1;
    }
    memcpy(spec, rest, before);
    spec[before] = '\0';
    if (link_auth_load_key(what, keyfile, key, err, err_len) != 0) {
        return -1;
    }
    rc = link_auth_derive(key, can_key_label, sip);
    link_auth_wipe(key, sizeof key);
    if (rc != 0) {
        (void)snprintf(err, err_len, "%s: auth: cannot derive the SipHash key", what);
        return -1;
    }
    self->auth_open = 1u;
    rc = open_backend(self, ops, spec, err, err_len);
    self->auth_open = 0u;
    if (rc == 0) {
        link_frames_enable_auth(self, sip);
    }
    link_auth_wipe(sip, sizeof sip);
    return rc;
}

int link_open_joints(link_t *self, const char *url, link_role_t role, unsigned n_joints, char *err,
                     size_t err_len)
{
    char forms[256];
    size_t i;
    memset(self, 0, sizeof *self);
    self->role = role;
    if (err_len > 0u) {
        err[0] = '\0';
    }
    if (n_joints < 1u || n_joints > (unsigned)WIRE_MAX_JOINTS) {
        (void)snprintf(err, err_len, "link: %u joints: want 1..%u joints per message", n_joints,
                       (unsigned)WIRE_MAX_JOINTS);
        return -1;
    }
    self->n_joints = (uint8_t)n_joints;
    if (url == NULL) {
        (void)snprintf(err, err_len, "link: no URL (use %s)", url_forms(forms, sizeof forms));
        return -1;
    }
    for (i = 0u; i < LINK_N_BACKENDS; i++) {
        const link_ops_t *ops = link_backends[i];
        if (has_prefix(url, ops->scheme)) {
            return ops->frames_auth ? open_frames(self, ops, url + strlen(ops->scheme), err, err_len)
                                    : open_backend(self, ops, url + strlen(ops->scheme), err, err_len);
        }
    }
    for (i = 0u; i < sizeof link_left_out / sizeof link_left_out[0]; i++) {
        if (has_prefix(url, link_left_out[i].scheme)) {
            (void)snprintf(err, err_len, "link: %s: %s", url, link_left_out[i].reason);
            return -1;
        }
    }
    (void)snprintf(err, err_len, "link: unknown URL scheme in '%s' (use %s)", url,
                   url_forms(forms, sizeof forms));
    return -1;
}

unsigned link_n_joints(const link_t *self)
{
    return self->ops != NULL ? self->n_joints : 0u;
}

link_result_t link_send_cmd(link_t *self, const wire_cmd_t *cmd)
{
    if (self->role != link_role_controller || self->ops == NULL) {
        return link_error;
    }
    if (cmd->n_joints != self->n_joints) {
        self->stats.send_errors++;
        return link_error;
    }
    return self->ops->send_cmd(self, cmd);
}

link_result_t link_send_state(link_t *self, const wire_state_t *state)
{
    if (self->role != link_role_plant || self->ops == NULL) {
        return link_error;
    }
    if (state->n_joints != self->n_joints ||
        (state->img.n_points != 0u &&
         (!self->ops->images || self->n_joints == (uint8_t)WIRE_N_JOINTS ||
          state->img.n_points > (uint8_t)WIRE_MAX_POINTS))) {
        self->stats.send_errors++; /* another count, or an image this link cannot carry */
        return link_error;
    }
    return self->ops->send_state(self, state);
}

link_result_t link_send_status(link_t *self, const wire_status_t *status)
{
    if (self->ops == NULL) {
        return link_error;
    }
    if (self->ops->send_status == NULL) {
        self->stats.sent++;
        return link_ok;
    }
    return self->ops->send_status(self, status);
}

link_result_t link_send_timing(link_t *self, const wire_timing_t *timing)
{
    if (self->role != link_role_controller || self->ops == NULL) {
        return link_error;
    }
    if (self->ops->send_timing == NULL) {
        self->stats.sent++;
        return link_ok;
    }
    return self->ops->send_timing(self, timing);
}

link_result_t link_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info)
{
    link_rx_info_t dummy;
    if (self->role != link_role_plant || self->ops == NULL) {
        return link_error;
    }
    return self->ops->recv_cmd(self, msg, timeout_us, info != NULL ? info : &dummy);
}

link_result_t link_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us,
                              link_rx_info_t *info)
{
    link_rx_info_t dummy;
    if (self->role != link_role_controller || self->ops == NULL) {
        return link_error;
    }
    return self->ops->recv_state(self, msg, timeout_us, info != NULL ? info : &dummy);
}

int link_set_inject(link_t *self, link_inject_t *inj)
{
    if (self->ops == NULL ||
        (inj != NULL && (self->ops->no_inject ||
                         (!self->ops->unit_is_frame && link_inject_uses_can_only(inj))))) {
        return -1;
    }
    self->inject = inj;
    return 0;
}

int link_flush_inject(link_t *self)
{
    if (self->inject == NULL) {
        return 0;
    }
    if (self->ops == NULL) {
        return -1;
    }
    return self->ops->flush_inject(self);
}

const link_stats_t *link_get_stats(const link_t *self)
{
    return &self->stats;
}

const char *link_transport(const link_t *self)
{
    return self->ops != NULL ? self->ops->transport : "none";
}

int link_seq_from_sender(const link_t *self)
{
    return self->ops != NULL && self->ops->seq_from_sender;
}

int link_takes_inject(const link_t *self)
{
    return self->ops != NULL && !self->ops->no_inject;
}

int link_unit_is_frame(const link_t *self)
{
    return self->ops != NULL && self->ops->unit_is_frame;
}

int link_carries_images(const link_t *self)
{
    return self->ops != NULL && self->ops->images && self->n_joints != (uint8_t)WIRE_N_JOINTS;
}

void link_close(link_t *self)
{
    if (self->ops != NULL) {
        self->ops->close(self);
    }
    self->ops = NULL;
    self->impl = NULL;
}
