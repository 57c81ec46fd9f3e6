/* msgs/link/link_frames.c - messages as CAN frames for the frame backends; see link_frames.h. */
#include "msgs/link/link_frames.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int link_frames_check_joints(const link_t *self, int fd_capable, const char *what,
                             const char *why_classic, char *err, size_t err_len)
{
    const unsigned n = self->n_joints != 0u ? self->n_joints : (unsigned)WIRE_N_JOINTS;
    const uint32_t nom = can_classic_period_ns(n, 0), worst = can_classic_period_ns(n, 1);
    if (self->auth_open != 0u) {
        if (fd_capable) {
            return 0;
        }
        (void)snprintf(err, err_len, "%s: #auth= needs CAN FD frames (the tag does not fit in a "
                       "classic frame's 8 bytes), and %s", what, why_classic);
        return -1;
    }
    if (n == (unsigned)WIRE_N_JOINTS || (fd_capable && can_fd_carries(n))) {
        return 0;
    }
    if (worst <= 1000000u) {
        (void)snprintf(err, err_len,
                       "%s: %u joint%s: classic CAN carries 2 joints (msgs/robot.dbc; %u joint%s "
                       "would fit, %u frames = %.1f %% of a 1 Mbit/s bus at 1 kHz worst case, but "
                       "has no frames) and %s; use socketcan:// on a CAN FD interface, or lcm://",
                       what, n, n == 1u ? "" : "s", n, n == 1u ? "" : "s", 2u * n + 2u,
                       (double)worst / 1e4, why_classic);
    } else {
        (void)snprintf(err, err_len,
                       "%s: %u joints need %u classic frames = %u bits per period (%u worst case) "
                       "on classic CAN at 1 Mbit/s = %.1f %% (%.1f %%) of the bus at 1 kHz, and %s; "
                       "use socketcan:// on a CAN FD interface, or lcm://",
                       what, n, 2u * n + 2u, nom / 1000u, worst / 1000u, (double)nom / 1e4,
                       (double)worst / 1e4, why_classic);
    }
    return -1;
}

void link_frames_init(link_frames_t *fr, const link_frames_io_t *io, int fd, e2e_profile_t profile,
                      unsigned n_joints)
{
    memset(fr, 0, sizeof *fr);
    fr->io = io;
    fr->fd = fd;
    fr->e2e_profile = (uint8_t)profile;
    fr->n_joints = (uint8_t)(n_joints != 0u ? n_joints : (unsigned)WIRE_N_JOINTS);
    fr->fd_frames = (uint8_t)(fr->n_joints != (uint8_t)WIRE_N_JOINTS);
    if (fr->fd_frames) {
        (void)can_fd_cmd_tx_init(&fr->fd_cmd_tx, fr->n_joints, profile);
        (void)can_fd_state_tx_init(&fr->fd_state_tx, fr->n_joints, profile);
        (void)can_fd_cmd_rx_init(&fr->fd_cmd_rx, fr->n_joints, profile, CAN_CODEC_MAX_DELTA_DEFAULT);
        (void)can_fd_state_rx_init(&fr->fd_state_rx, fr->n_joints, profile, CAN_CODEC_MAX_DELTA_DEFAULT);
    }
    (void)can_codec_cmd_tx_init_profile(&fr->cmd_tx, profile);
    (void)can_codec_state_tx_init_profile(&fr->state_tx, profile);
    (void)can_codec_cmd_rx_init_profile(&fr->cmd_rx, profile, CAN_CODEC_MAX_DELTA_DEFAULT);
    (void)can_codec_state_rx_init_profile(&fr->state_rx, profile, CAN_CODEC_MAX_DELTA_DEFAULT);
}

void link_frames_enable_auth(link_t *self, const unsigned char sip_key[LINK_AUTH_SIP_BYTES])
{
    link_frames_t *fr = self->impl;
    const e2e_profile_t profile = (e2e_profile_t)fr->e2e_profile;
    memcpy(fr->sip_key, sip_key, sizeof fr->sip_key);
    fr->mac.mac64 = link_auth_siphash;
    fr->mac.key = fr->sip_key;
    fr->fd_frames = 1u;
    fr->auth = 1u;
    (void)can_fd_cmd_tx_init_auth(&fr->fd_cmd_tx, fr->n_joints, profile, &fr->mac);
    (void)can_fd_state_tx_init_auth(&fr->fd_state_tx, fr->n_joints, profile, &fr->mac);
    (void)can_fd_cmd_rx_init_auth(&fr->fd_cmd_rx, fr->n_joints, profile, CAN_CODEC_MAX_DELTA_DEFAULT,
                                  &fr->mac);
    (void)can_fd_state_rx_init_auth(&fr->fd_state_rx, fr->n_joints, profile,
                                    CAN_CODEC_MAX_DELTA_DEFAULT, &fr->mac);
}

int link_frames_e2e_option(const char *opt, e2e_profile_t *profile)
{
    if (strncmp(opt, "e2e=", 4u) != 0 || (opt[4] != '1' && opt[4] != '2') ||
        (opt[5] != '\0' && opt[5] != '&')) {
        return -1;
    }
    *profile = opt[4] == '1' ? e2e_profile_01 : e2e_profile_02;
    return 0;
}

/* The injector's transmit call: a classic frame, or on a CAN FD link an FD frame. */
static int emit_frame(void *ctx, const link_inject_unit_t *u)
{
    link_frames_t *fr = ctx;
    if (fr->fd_frames) {
        can_fd_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = u->id;
        f.len = (uint8_t)(u->len <= CAN_FD_MAX_LEN ? u->len : CAN_FD_MAX_LEN);
        memcpy(f.data, u->data, f.len);
        return fr->io->write_fd(fr, &f);
    }
    {
        can_codec_frame_t f;
        f.id = u->id;
        f.dlc = (uint8_t)u->len;
        memcpy(f.data, u->data, 8u);
        return fr->io->write(fr, &f);
    }
}

/* A message's frames; with an injector (link_inject.h) each frame is one unit. A failed write
 * ends the message (the rest is not sent) and counts one send error. */
static link_result_t send_frames(link_t *self, const can_codec_frame_t *f, unsigned n)
{
    link_frames_t *fr = self->impl;
    unsigned k;
    int rc = 0;
    if (self->inject != NULL) {
        link_inject_begin(self->inject, n);
    }
    for (k = 0u; k < n && rc == 0; k++) {
        if (self->inject != NULL) {
            link_inject_unit_t u;
            memset(&u, 0, sizeof u);
            u.id = f[k].id;
            u.len = f[k].dlc;
            u.e2e_profile = fr->e2e_profile;
            memcpy(u.data, f[k].data, 8u);
            rc = link_inject_put(self->inject, &u, emit_frame, fr);
        } else {
            rc = fr->io->write(fr, &f[k]);
        }
    }
    if (self->inject != NULL && rc == 0) {
        rc = link_inject_end(self->inject, emit_frame, fr);
    }
    if (rc != 0) {
        self->stats.send_errors++;
        return link_error;
    }
    self->stats.sent++;
    return link_ok;
}

int link_frames_flush_inject(link_t *self)
{
    return link_inject_flush(self->inject, emit_frame, self->impl);
}

/* One CAN FD frame; with an injector, one unit (link_inject.h). */
static link_result_t send_fd(link_t *self, can_fd_tx_t *tx, const can_fd_frame_t *f, uint32_t sat0)
{
    link_frames_t *fr = self->impl;
    int rc;
    self->stats.saturated += tx->err.saturated - sat0;
    if (self->inject != NULL) {
        link_inject_unit_t u;
        memset(&u, 0, sizeof u);
        u.id = f->id;
        u.len = f->len;
        u.e2e_profile = fr->e2e_profile;
        memcpy(u.data, f->data, f->len);
        link_inject_begin(self->inject, 1u);
        rc = link_inject_put(self->inject, &u, emit_frame, fr);
        rc = rc == 0 ? link_inject_end(self->inject, emit_frame, fr) : rc;
    } else {
        rc = fr->io->write_fd(fr, f);
    }
    if (rc != 0) {
        self->stats.send_errors++;
        return link_error;
    }
    self->stats.sent++;
    return link_ok;
}

link_result_t link_frames_send_cmd(link_t *self, const wire_cmd_t *cmd)
{
    link_frames_t *fr = self->impl;
    can_codec_frame_t f[CAN_CODEC_CMD_FRAMES];
    if (fr->fd_frames) {
        can_fd_frame_t fd;
        const uint32_t s0 = fr->fd_cmd_tx.err.saturated;
        can_fd_cmd_encode(&fr->fd_cmd_tx, cmd, &fd);
        fr->last_cmd_seq_sent = cmd->seq;
        fr->have_sent = 1;
        return send_fd(self, &fr->fd_cmd_tx, &fd, s0);
    }
    uint32_t sat0 = fr->cmd_tx.err.saturated;
    can_codec_cmd_encode(&fr->cmd_tx, cmd, f);
    self->stats.saturated += fr->cmd_tx.err.saturated - sat0;
    fr->last_cmd_seq_sent = cmd->seq;
    fr->have_sent = 1;
    return send_frames(self, f, CAN_CODEC_CMD_FRAMES);
}

link_result_t link_frames_send_state(link_t *self, const wire_state_t *state)
{
    link_frames_t *fr = self->impl;
    can_codec_frame_t f[CAN_CODEC_STATE_FRAMES];
    uint32_t sat0 = fr->state_tx.err.saturated;
    if (fr->fd_frames) {
        can_fd_frame_t fd;
        const uint32_t s0 = fr->fd_state_tx.err.saturated;
        can_fd_state_encode(&fr->fd_state_tx, state, &fd);
        return send_fd(self, &fr->fd_state_tx, &fd, s0);
    }
    can_codec_state_encode(&fr->state_tx, state, f);
    self->stats.saturated += fr->state_tx.err.saturated - sat0;
    return send_frames(self, f, CAN_CODEC_STATE_FRAMES);
}

/* Per-frame E2E counts: the codec's own receivers count every frame's classification
 * (e2e_rx_t.count[]), so the link's e2e[] is their sum (the status the put returns is the
 * message's worst on a complete, not the frame's). n_rx receivers, all counted since open. */
static void count_put(link_t *self, can_codec_result_t r, const e2e_rx_t *rx, unsigned n_rx)
{
    unsigned k, st;
    if (r == can_codec_not_ours) {
        return;
    }
    for (st = 0u; st < (unsigned)E2E_STATUS_COUNT; st++) {
        uint32_t sum = 0u;
        for (k = 0u; k < n_rx; k++) {
            sum += rx[k].count[st];
        }
        self->stats.e2e[st] = sum;
    }
    if (r == can_codec_rejected) {
        self->stats.rejected++;
    }
    if (self->role == link_role_controller) {
        uint32_t conflicts = 0u;
        for (k = 0u; k < n_rx; k++) {
            conflicts += rx[k].conflicts;
        }
        self->stats.conflicting_states = conflicts;
    }
}

/* A message kind's receiver as recv_msg sees it: put one frame into it (the codec's put). */
typedef can_codec_result_t (*put_fn_t)(link_frames_t *fr, const can_codec_frame_t *f, uint64_t rx_ns,
                                       void *msg, e2e_status_t *st);

static can_codec_result_t put_cmd(link_frames_t *fr, const can_codec_frame_t *f, uint64_t rx_ns,
                                  void *msg, e2e_status_t *st)
{
    return can_codec_cmd_put(&fr->cmd_rx, f, rx_ns, msg, st);
}

static can_codec_result_t put_state(link_frames_t *fr, const can_codec_frame_t *f, uint64_t rx_ns,
                                    void *msg, e2e_status_t *st)
{
    return can_codec_state_put(&fr->state_rx, f, rx_ns, msg, st);
}

/* Reads frames into one receiver (put; its per-frame E2E receivers rx[0..n_rx) and its
 * err.incomplete counter) until it completes a message into msg, or the read ends the wait. */
static link_result_t recv_msg(link_t *self, int64_t timeout_us, link_rx_info_t *info, put_fn_t put,
                              void *msg, const e2e_rx_t *rx, unsigned n_rx, const uint32_t *incomplete)
{
    link_frames_t *fr = self->impl;
    uint64_t deadline = timeout_us >= 0 ? link_now_ns() + (uint64_t)timeout_us * 1000u : 0u;
    uint32_t rej0 = self->stats.rejected, inc0 = *incomplete;
    for (;;) {
        can_codec_frame_t f;
        uint64_t rx_ns = 0u;
        e2e_status_t st = e2e_status_ok;
        can_codec_result_t r;
        link_result_t lr = fr->io->read(self, timeout_us, deadline, &f, &rx_ns);
        if (lr != link_ok) {
            return lr;
        }
        if (self->role == link_role_controller && can_codec_is_cmd_id(f.id)) {
            /* a command frame the controller did not send (its own never come back): a second
             * master on the bus; one count per command (its joint-1 frame) */
            self->stats.foreign_cmds += f.id == CAN_CODEC_ID(1u, CAN_CODEC_CMD_CMD) ? 1u : 0u;
            continue;
        }
        if (self->role == link_role_plant && can_codec_is_state_id(f.id)) {
            /* a state frame the plant did not send (its own never come back): a second plant;
             * one count per state (its joint-0 ENC frame) */
            self->stats.foreign_states += f.id == CAN_CODEC_ID(1u, CAN_CODEC_CMD_ENC) ? 1u : 0u;
            continue;
        }
        r = put(fr, &f, rx_ns, msg, &st);
        /* On complete, st is the message's worst status; the frame itself was usable. */
        count_put(self, r, rx, n_rx);
        self->stats.incomplete += *incomplete - inc0;
        inc0 = *incomplete;
        if (r == can_codec_complete) {
            info->rx_ns = rx_ns;
            info->e2e = st;
            info->rejected = self->stats.rejected - rej0;
            self->stats.received++;
            return link_ok;
        }
    }
}

/* CAN FD: reads frames until the receiver rx (put) completes a message of the link's count.
 * Frames of the role's own kind (any count) are another sender's (counted as on the classic
 * frames), frames of another count counted in wrong_joints, everything else ignored. */
typedef can_codec_result_t (*fd_put_fn_t)(can_fd_rx_t *rx, const can_fd_frame_t *f, uint64_t rx_ns,
                                          void *msg, e2e_status_t *st);

static can_codec_result_t fd_put_cmd(can_fd_rx_t *rx, const can_fd_frame_t *f, uint64_t rx_ns,
                                     void *msg, e2e_status_t *st)
{
    return can_fd_cmd_put(rx, f, rx_ns, msg, st);
}

static can_codec_result_t fd_put_state(can_fd_rx_t *rx, const can_fd_frame_t *f, uint64_t rx_ns,
                                       void *msg, e2e_status_t *st)
{
    return can_fd_state_put(rx, f, rx_ns, msg, st);
}

/* A frame of the role's own kind (any count) is another sender's: our own never come back. On an
 * authenticated link only a genuinely tagged one is (a second master or plant); one with a wrong
 * or no tag counts in bad_mac. 1 when f is of the role's own kind. */
static int own_kind(link_t *self, const can_fd_frame_t *f)
{
    link_frames_t *fr = self->impl;
    const int ctl = self->role == link_role_controller;
    const unsigned plain = ctl ? can_fd_cmd_count_of(f->id) : can_fd_state_count_of(f->id);
    const unsigned tagged = ctl ? can_fd_auth_cmd_count_of(f->id) : can_fd_auth_state_count_of(f->id);
    uint32_t *const foreign = ctl ? &self->stats.foreign_cmds : &self->stats.foreign_states;
    if (!fr->auth) {
        *foreign += plain != 0u ? 1u : 0u;
        return plain != 0u;
    }
    if (plain == 0u && tagged == 0u) {
        return 0;
    }
    /* the freshness reference: the controller's last command (a command carries its seq whole);
     * the plant's last command received */
    if (tagged != 0u && can_fd_tag_ok(&fr->mac, f, ctl ? fr->last_cmd_seq_sent
                                                       : fr->fd_cmd_rx.last_cmd_seq)) {
        (*foreign)++;
    } else {
        self->stats.bad_mac++;
    }
    return 1;
}

static link_result_t recv_fd(link_t *self, int64_t timeout_us, link_rx_info_t *info,
                             can_fd_rx_t *rx, fd_put_fn_t put, void *msg)
{
    link_frames_t *fr = self->impl;
    const uint64_t deadline = timeout_us >= 0 ? link_now_ns() + (uint64_t)timeout_us * 1000u : 0u;
    const uint32_t rej0 = self->stats.rejected;
    for (;;) {
        can_fd_frame_t f;
        uint64_t rx_ns = 0u;
        e2e_status_t st = e2e_status_ok;
        can_codec_result_t r;
        const link_result_t lr = fr->io->read_fd(self, timeout_us, deadline, &f, &rx_ns);
        if (lr != link_ok) {
            return lr;
        }
        if (own_kind(self, &f)) {
            continue;
        }
        r = put(rx, &f, rx_ns, msg, &st);
        if (r == can_codec_not_ours) {
            continue;
        }
        if (r == can_codec_other_count) {
            self->stats.wrong_joints++;
            continue;
        }
        if (r == can_codec_bad_mac) {
            self->stats.bad_mac++;
            continue;
        }
        link_count_e2e(self, st);
        if (self->role == link_role_controller) {
            self->stats.conflicting_states = rx->conflicts; /* a second plant (can_fd_codec.h) */
        }
        if (r == can_codec_rejected) {
            self->stats.rejected++;
            continue;
        }
        info->rx_ns = rx_ns;
        info->e2e = st;
        info->rejected = self->stats.rejected - rej0;
        self->stats.received++;
        return link_ok;
    }
}

link_result_t link_frames_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us,
                                   link_rx_info_t *info)
{
    link_frames_t *fr = self->impl;
    if (fr->fd_frames) {
        return recv_fd(self, timeout_us, info, &fr->fd_cmd_rx, fd_put_cmd, msg);
    }
    return recv_msg(self, timeout_us, info, put_cmd, msg, fr->cmd_rx.e2e,
                    (unsigned)CAN_CODEC_CMD_FRAMES, &fr->cmd_rx.err.incomplete);
}

link_result_t link_frames_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us,
                                     link_rx_info_t *info)
{
    link_frames_t *fr = self->impl;
    if (fr->fd_frames) {
        can_fd_state_rx_set_cmd_seq_ref(&fr->fd_state_rx,
                                        fr->have_sent ? fr->last_cmd_seq_sent : UINT32_MAX);
        return recv_fd(self, timeout_us, info, &fr->fd_state_rx, fd_put_state, msg);
    }
    /* Before the first command, a state can only answer none: cmd_seq NO_SEQ (UINT32_MAX), 0xFFFF
     * on the wire. Unwrapped against UINT32_MAX it decodes as NO_SEQ again; without a reference
     * it decoded as 65535, which made every later state (cmd_seq 0, 1, ...) look older to the
     * controller's freshness rule (state_fresh.h): all stale, watchdog at start-up. */
    can_codec_state_rx_set_cmd_seq_ref(&fr->state_rx,
                                       fr->have_sent ? fr->last_cmd_seq_sent : UINT32_MAX);
    return recv_msg(self, timeout_us, info, put_state, msg, fr->state_rx.e2e,
                    (unsigned)CAN_CODEC_STATE_FRAMES, &fr->state_rx.err.incomplete);
}

link_result_t link_frames_wait_readable(int fd, int64_t timeout_us, uint64_t deadline_ns)
{
    for (;;) {
        struct pollfd pfd;
        int wait_ms = -1, rc;
        if (timeout_us >= 0) {
            const uint64_t now = link_now_ns();
            wait_ms = now >= deadline_ns ? 0 : (int)((deadline_ns - now + 999999u) / 1000000u);
        }
        pfd.fd = fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        rc = poll(&pfd, 1, wait_ms);
        if (rc < 0 && errno == EINTR) {
            continue;
        }
        if (rc < 0) {
            return link_error;
        }
        if (rc > 0) {
            return link_ok;
        }
        if (timeout_us >= 0 && link_now_ns() >= deadline_ns) {
            return link_timeout;
        }
    }
}

int link_frames_write_raw(link_t *inner, const can_codec_frame_t *f)
{
    link_frames_t *fr = inner->impl;
    return fr->io->write(fr, f);
}

link_result_t link_frames_read_raw(link_t *inner, int64_t timeout_us, uint64_t deadline_ns,
                                   can_codec_frame_t *out, uint64_t *rx_ns)
{
    link_frames_t *fr = inner->impl;
    return fr->io->read(inner, timeout_us, deadline_ns, out, rx_ns);
}

void link_frames_close(link_t *self)
{
    link_frames_t *fr = self->impl;
    if (fr == NULL) {
        return;
    }
    link_auth_wipe(fr->sip_key, sizeof fr->sip_key);
    (void)close(fr->fd);
    free(self->impl);
}
