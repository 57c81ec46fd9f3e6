/* msgs/link/link.c - URL dispatch and role checks; see link.h. */
#include "msgs/link/link.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

#include "msgs/link/link_impl.h"

uint64_t link_now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

void link_count_e2e(link_t *self, e2e_status_t st)
{
    if ((unsigned)st < (unsigned)E2E_STATUS_COUNT) {
        self->stats.e2e[st]++;
    }
}

int link_open(link_t *self, const char *url, link_role_t role, char *err, size_t err_len)
{
    static const char lcm_prefix[] = "lcm://";
    static const char can_prefix[] = "socketcan://";
    memset(self, 0, sizeof *self);
    self->role = role;
    if (err_len > 0u) {
        err[0] = '\0';
    }
    if (url == NULL) {
        (void)snprintf(err, err_len, "link: no URL (use lcm://... or socketcan://IFNAME)");
        return -1;
    }
    if (strncmp(url, lcm_prefix, sizeof lcm_prefix - 1u) == 0) {
#ifdef LINK_NO_LCM
        (void)snprintf(err, err_len, "link: %s: this build has no LCM (built with -DLINK_NO_LCM)", url);
        return -1;
#else
        const char *provider = url + sizeof lcm_prefix - 1u;
        if (provider[0] == '\0') {
            provider = LINK_DEFAULT_LCM_URL;
        }
        if (link_lcm_open(self, provider, err, err_len) != 0) {
            return -1;
        }
        self->kind = link_kind_lcm;
        return 0;
#endif
    }
    if (strncmp(url, can_prefix, sizeof can_prefix - 1u) == 0) {
        if (link_can_open(self, url + sizeof can_prefix - 1u, err, err_len) != 0) {
            return -1;
        }
        self->kind = link_kind_socketcan;
        return 0;
    }
    (void)snprintf(err, err_len, "link: unknown URL scheme in '%s' (use lcm://PROVIDER or socketcan://IFNAME)",
                   url);
    return -1;
}

link_result_t link_send_cmd(link_t *self, const wire_cmd_t *cmd)
{
    if (self->role != link_role_controller) {
        return link_error;
    }
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_send_cmd(self, cmd);
#endif
    case link_kind_socketcan: return link_can_send_cmd(self, cmd);
    default: return link_error;
    }
}

link_result_t link_send_state(link_t *self, const wire_state_t *state)
{
    if (self->role != link_role_plant) {
        return link_error;
    }
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_send_state(self, state);
#endif
    case link_kind_socketcan: return link_can_send_state(self, state);
    default: return link_error;
    }
}

link_result_t link_send_status(link_t *self, const wire_status_t *status)
{
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_send_status(self, status);
#endif
    case link_kind_socketcan: self->stats.sent++; return link_ok;
    default: (void)status; return link_error;
    }
}

link_result_t link_send_timing(link_t *self, const wire_timing_t *timing)
{
    if (self->role != link_role_controller) {
        return link_error;
    }
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_send_timing(self, timing);
#endif
    case link_kind_socketcan: self->stats.sent++; return link_ok;
    default: (void)timing; return link_error;
    }
}

link_result_t link_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info)
{
    link_rx_info_t dummy;
    if (self->role != link_role_plant) {
        return link_error;
    }
    if (info == NULL) {
        info = &dummy;
    }
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_recv_cmd(self, msg, timeout_us, info);
#endif
    case link_kind_socketcan: return link_can_recv_cmd(self, msg, timeout_us, info);
    default: return link_error;
    }
}

link_result_t link_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us,
                              link_rx_info_t *info)
{
    link_rx_info_t dummy;
    if (self->role != link_role_controller) {
        return link_error;
    }
    if (info == NULL) {
        info = &dummy;
    }
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_recv_state(self, msg, timeout_us, info);
#endif
    case link_kind_socketcan: return link_can_recv_state(self, msg, timeout_us, info);
    default: return link_error;
    }
}

int link_set_inject(link_t *self, link_inject_t *inj)
{
    if ((self->kind != link_kind_lcm && self->kind != link_kind_socketcan) ||
        (inj != NULL && self->kind == link_kind_lcm && link_inject_uses_can_only(inj))) {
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
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: return link_lcm_flush_inject(self);
#endif
    case link_kind_socketcan: return link_can_flush_inject(self);
    default: return -1;
    }
}

const link_stats_t *link_get_stats(const link_t *self)
{
    return &self->stats;
}

void link_close(link_t *self)
{
    switch (self->kind) {
#ifndef LINK_NO_LCM
    case link_kind_lcm: link_lcm_close(self); break;
#endif
    case link_kind_socketcan: link_can_close(self); break;
    default: break;
    }
    self->kind = link_kind_none;
    self->impl = NULL;
}

const char *link_transport(const link_t *self)
{
    return self->kind == link_kind_lcm ? "lcm" : self->kind == link_kind_socketcan ? "can" : "none";
}

int link_seq_from_sender(const link_t *self)
{
    return self->kind != link_kind_socketcan;
}

int link_unit_is_frame(const link_t *self)
{
    return self->kind == link_kind_socketcan;
}
