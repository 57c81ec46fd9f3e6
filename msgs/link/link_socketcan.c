/* msgs/link/link_socketcan.c - the Linux SocketCAN backend of link.h (frames: msgs/can_codec.h):
 * link_ops_socketcan, socketcan://IFNAME[?e2e=1|2] (link_impl.h). */
#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include "msgs/can_codec.h"
#include "msgs/link/link_impl.h"

#ifndef SO_TIMESTAMPNS
#define SO_TIMESTAMPNS 35
#endif
#ifndef SCM_TIMESTAMPNS
#define SCM_TIMESTAMPNS SO_TIMESTAMPNS
#endif

typedef struct {
    int fd;
    can_codec_cmd_tx_t cmd_tx;
    can_codec_cmd_rx_t cmd_rx;
    can_codec_state_tx_t state_tx;
    can_codec_state_rx_t state_rx;
    uint32_t last_cmd_seq_sent;
    int have_sent;
    uint8_t e2e_profile; /* e2e_profile_t of every frame (URL ?e2e=, default 2) */
} can_impl_t;

/* "IFNAME" or "IFNAME?e2e=1|2" -> ifname (a NUL-terminated copy) and the E2E profile. */
static int parse_can_url(const char *spec, char ifname[IFNAMSIZ], e2e_profile_t *profile, char *err,
                         size_t err_len)
{
    const char *q = strchr(spec, '?');
    const size_t n = q != NULL ? (size_t)(q - spec) : strlen(spec);
    *profile = CAN_CODEC_E2E_DEFAULT;
    if (n == 0u || n >= IFNAMSIZ) {
        (void)snprintf(err, err_len, "socketcan: bad interface name '%.*s' in 'socketcan://%s'",
                       (int)n, spec, spec);
        return -1;
    }
    memcpy(ifname, spec, n);
    ifname[n] = '\0';
    if (q != NULL) {
        if (strcmp(q, "?e2e=1") == 0) {
            *profile = e2e_profile_01;
        } else if (strcmp(q, "?e2e=2") == 0) {
            *profile = e2e_profile_02;
        } else {
            (void)snprintf(err, err_len,
                           "socketcan: unknown option '%s' in 'socketcan://%s' (the only one: "
                           "?e2e=1 or ?e2e=2, the E2E profile; default 2)", q + 1, spec);
            return -1;
        }
    }
    return 0;
}

/* url_rest: IFNAME[?e2e=1|2]. */
static int open_link(link_t *self, const char *url_rest, char *err, size_t err_len)
{
    can_impl_t *im;
    struct ifreq ifr;
    struct sockaddr_can addr;
    struct can_filter flt[CAN_CODEC_STATE_FRAMES];
    can_err_mask_t err_mask = CAN_ERR_MASK;
    int one = 1, fd;
    unsigned n = 0u;
    char ifname[IFNAMSIZ];
    e2e_profile_t profile;
    if (parse_can_url(url_rest, ifname, &profile, err, err_len) != 0) {
        return -1;
    }
    fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        if (errno == EAFNOSUPPORT) {
            (void)snprintf(err, err_len,
                           "socketcan: this kernel has no CAN support (AF_CAN: %s)", strerror(errno));
        } else {
            (void)snprintf(err, err_len, "socketcan: socket(AF_CAN): %s", strerror(errno));
        }
        return -1;
    }
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, ifname, strlen(ifname) + 1u);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        (void)snprintf(err, err_len, "socketcan: no CAN interface '%s' (%s); for a virtual one: "
                       "`ip link add dev %s type vcan && ip link set up %s`",
                       ifname, strerror(errno), ifname, ifname);
        (void)close(fd);
        return -1;
    }
    /* Receive only the peer's frames. */
    if (self->role == link_role_plant) {
        flt[n].can_id = CAN_CODEC_ID(1u, CAN_CODEC_CMD_CMD);
        flt[n++].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        flt[n].can_id = CAN_CODEC_ID(2u, CAN_CODEC_CMD_CMD);
        flt[n++].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else {
        unsigned node, k;
        static const uint32_t cmds[2] = {CAN_CODEC_CMD_ENC, CAN_CODEC_CMD_AUX};
        for (node = 1u; node <= 2u; node++) {
            for (k = 0u; k < 2u; k++) {
                flt[n].can_id = CAN_CODEC_ID(node, cmds[k]);
                flt[n++].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
            }
        }
    }
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(n * sizeof flt[0])) != 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0 ||
        setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) {
        (void)snprintf(err, err_len, "socketcan: setsockopt on %s: %s", ifname, strerror(errno));
        (void)close(fd);
        return -1;
    }
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        (void)snprintf(err, err_len, "socketcan: bind %s: %s", ifname, strerror(errno));
        (void)close(fd);
        return -1;
    }
    im = calloc(1u, sizeof *im);
    if (im == NULL) {
        (void)snprintf(err, err_len, "socketcan: out of memory");
        (void)close(fd);
        return -1;
    }
    im->fd = fd;
    im->e2e_profile = (uint8_t)profile;
    (void)can_codec_cmd_tx_init_profile(&im->cmd_tx, profile);
    (void)can_codec_state_tx_init_profile(&im->state_tx, profile);
    (void)can_codec_cmd_rx_init_profile(&im->cmd_rx, profile, CAN_CODEC_MAX_DELTA_DEFAULT);
    (void)can_codec_state_rx_init_profile(&im->state_rx, profile, CAN_CODEC_MAX_DELTA_DEFAULT);
    self->impl = im;
    return 0;
}

/* One frame to the socket: 0 sent, -1 failed (errno: e.g. ENETDOWN while the interface is down). */
static int write_frame(int fd, uint32_t id, uint8_t dlc, const uint8_t *data)
{
    struct can_frame cf;
    ssize_t w;
    memset(&cf, 0, sizeof cf);
    cf.can_id = id;
    cf.can_dlc = dlc;
    memcpy(cf.data, data, dlc);
    do {
        w = write(fd, &cf, sizeof cf);
    } while (w < 0 && errno == EINTR);
    return w == (ssize_t)sizeof cf ? 0 : -1;
}

static int emit_frame(void *ctx, const link_inject_unit_t *u)
{
    const can_impl_t *im = ctx;
    return write_frame(im->fd, u->id, (uint8_t)u->len, u->data);
}

/* A message's frames; with an injector (link_inject.h) each frame is one unit. A failed write
 * ends the message (the rest is not sent) and counts one send error. */
static link_result_t send_frames(link_t *self, const can_codec_frame_t *f, unsigned n)
{
    can_impl_t *im = self->impl;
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
            u.e2e_profile = im->e2e_profile;
            memcpy(u.data, f[k].data, 8u);
            rc = link_inject_put(self->inject, &u, emit_frame, im);
        } else {
            rc = write_frame(im->fd, f[k].id, f[k].dlc, f[k].data);
        }
    }
    if (self->inject != NULL && rc == 0) {
        rc = link_inject_end(self->inject, emit_frame, im);
    }
    if (rc != 0) {
        self->stats.send_errors++;
        return link_error;
    }
    self->stats.sent++;
    return link_ok;
}

static int flush_inject(link_t *self)
{
    return link_inject_flush(self->inject, emit_frame, self->impl);
}

static link_result_t send_cmd(link_t *self, const wire_cmd_t *cmd)
{
    can_impl_t *im = self->impl;
    can_codec_frame_t f[CAN_CODEC_CMD_FRAMES];
    uint32_t sat0 = im->cmd_tx.err.saturated;
    can_codec_cmd_encode(&im->cmd_tx, cmd, f);
    self->stats.saturated += im->cmd_tx.err.saturated - sat0;
    im->last_cmd_seq_sent = cmd->seq;
    im->have_sent = 1;
    return send_frames(self, f, CAN_CODEC_CMD_FRAMES);
}

static link_result_t send_state(link_t *self, const wire_state_t *state)
{
    can_impl_t *im = self->impl;
    can_codec_frame_t f[CAN_CODEC_STATE_FRAMES];
    uint32_t sat0 = im->state_tx.err.saturated;
    can_codec_state_encode(&im->state_tx, state, f);
    self->stats.saturated += im->state_tx.err.saturated - sat0;
    return send_frames(self, f, CAN_CODEC_STATE_FRAMES);
}

static uint64_t real_now_ns(void)
{
    struct timespec rt;
    (void)clock_gettime(CLOCK_REALTIME, &rt);
    return (uint64_t)rt.tv_sec * 1000000000u + (uint64_t)rt.tv_nsec;
}

/* One frame with its receive time on CLOCK_MONOTONIC. SO_TIMESTAMPNS stamps are CLOCK_REALTIME;
 * the offset between the two clocks is taken right after the read (error: the read latency). */
static link_result_t read_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_codec_frame_t *out, uint64_t *rx_ns)
{
    can_impl_t *im = self->impl;
    for (;;) {
        struct pollfd pfd;
        struct can_frame cf;
        struct iovec iov;
        struct msghdr mh;
        struct cmsghdr *c;
        char ctrl[CMSG_SPACE(sizeof(struct timespec))];
        int wait_ms = -1, rc;
        ssize_t r;
        uint64_t stamp_real = 0u;
        if (timeout_us >= 0) {
            uint64_t now = link_now_ns();
            wait_ms = now >= deadline ? 0 : (int)((deadline - now + 999999u) / 1000000u);
        }
        pfd.fd = im->fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        rc = poll(&pfd, 1, wait_ms);
        if (rc < 0 && errno == EINTR) {
            continue;
        }
        if (rc < 0) {
            return link_error;
        }
        if (rc == 0) {
            if (timeout_us >= 0 && link_now_ns() >= deadline) {
                return link_timeout;
            }
            continue;
        }
        iov.iov_base = &cf;
        iov.iov_len = sizeof cf;
        memset(&mh, 0, sizeof mh);
        mh.msg_iov = &iov;
        mh.msg_iovlen = 1;
        mh.msg_control = ctrl;
        mh.msg_controllen = sizeof ctrl;
        r = recvmsg(im->fd, &mh, 0);
        if (r < 0 && errno == EINTR) {
            continue;
        }
        if (r < 0 && errno == ENETDOWN) {
            /* The interface went down (`ip link set vcan0 down`): the kernel reports it once on
             * every bound socket. The socket stays bound and receives again once it is up, so
             * this is counted and the call keeps waiting (the callers' watchdogs see the loss). */
            self->stats.rx_errors++;
            continue;
        }
        if (r != (ssize_t)sizeof cf) {
            return link_error;
        }
        for (c = CMSG_FIRSTHDR(&mh); c != NULL; c = CMSG_NXTHDR(&mh, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
                struct timespec ts;
                memcpy(&ts, CMSG_DATA(c), sizeof ts);
                stamp_real = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
            }
        }
        {
            /* Offset CLOCK_REALTIME - CLOCK_MONOTONIC from a realtime-monotonic-realtime
             * sandwich, the narrowest of up to 4 tries: a stall between two clock reads (a
             * preemption, or a VM's vCPU descheduled) would otherwise shift the stamp by the
             * whole stall. Error: half the window (< 10 us once a try is that narrow). */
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
            *rx_ns = (stamp_real != 0u && best != UINT64_MAX && stamp_real >= off &&
                      stamp_real - off <= mono)
                         ? stamp_real - off : mono;
        }
        if ((cf.can_id & CAN_ERR_FLAG) != 0u) {
            self->stats.bus_errors++;
            continue;
        }
        out->id = cf.can_id & CAN_SFF_MASK;
        out->dlc = cf.can_dlc;
        memcpy(out->data, cf.data, 8u);
        return link_ok;
    }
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
}

/* A message kind's receiver as recv_msg sees it: put one frame into it (the codec's put). */
typedef can_codec_result_t (*put_fn_t)(can_impl_t *im, const can_codec_frame_t *f, uint64_t rx_ns,
                                       void *msg, e2e_status_t *st);

static can_codec_result_t put_cmd(can_impl_t *im, const can_codec_frame_t *f, uint64_t rx_ns, void *msg,
                                  e2e_status_t *st)
{
    return can_codec_cmd_put(&im->cmd_rx, f, rx_ns, msg, st);
}

static can_codec_result_t put_state(can_impl_t *im, const can_codec_frame_t *f, uint64_t rx_ns, void *msg,
                                    e2e_status_t *st)
{
    return can_codec_state_put(&im->state_rx, f, rx_ns, msg, st);
}

/* Reads frames into one receiver (put; its per-frame E2E receivers rx[0..n_rx) and its
 * err.incomplete counter) until it completes a message into msg, or read_frame ends the wait. */
static link_result_t recv_msg(link_t *self, int64_t timeout_us, link_rx_info_t *info, put_fn_t put,
                              void *msg, const e2e_rx_t *rx, unsigned n_rx, const uint32_t *incomplete)
{
    uint64_t deadline = timeout_us >= 0 ? link_now_ns() + (uint64_t)timeout_us * 1000u : 0u;
    uint32_t rej0 = self->stats.rejected, inc0 = *incomplete;
    for (;;) {
        can_codec_frame_t f;
        uint64_t rx_ns = 0u;
        e2e_status_t st = e2e_status_ok;
        can_codec_result_t r;
        link_result_t lr = read_frame(self, timeout_us, deadline, &f, &rx_ns);
        if (lr != link_ok) {
            return lr;
        }
        r = put(self->impl, &f, rx_ns, msg, &st);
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

static link_result_t recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info)
{
    can_impl_t *im = self->impl;
    return recv_msg(self, timeout_us, info, put_cmd, msg, im->cmd_rx.e2e, (unsigned)CAN_CODEC_CMD_FRAMES,
                    &im->cmd_rx.err.incomplete);
}

static link_result_t recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us, link_rx_info_t *info)
{
    can_impl_t *im = self->impl;
    /* Before the first command, a state can only answer none: cmd_seq NO_SEQ (UINT32_MAX), 0xFFFF
     * on the wire. Unwrapped against UINT32_MAX it decodes as NO_SEQ again; without a reference
     * it decoded as 65535, which made every later state (cmd_seq 0, 1, ...) look older to the
     * controller's freshness rule (state_fresh.h): all stale, watchdog at start-up. */
    can_codec_state_rx_set_cmd_seq_ref(&im->state_rx, im->have_sent ? im->last_cmd_seq_sent : UINT32_MAX);
    return recv_msg(self, timeout_us, info, put_state, msg, im->state_rx.e2e,
                    (unsigned)CAN_CODEC_STATE_FRAMES, &im->state_rx.err.incomplete);
}

static void close_link(link_t *self)
{
    can_impl_t *im = self->impl;
    if (im == NULL) {
        return;
    }
    (void)close(im->fd);
    free(im);
}

/* Status and timing have no CAN frames: send_status/send_timing NULL (link.c counts them as sent).
 * seq_from_sender 0: a state's 4 frames have no room for its seq; the codec numbers them. */
const link_ops_t link_ops_socketcan = {
    .scheme = "socketcan://",
    .url_arg = "IFNAME",
    .transport = "can",
    .seq_from_sender = 0,
    .unit_is_frame = 1,
    .open = open_link,
    .send_cmd = send_cmd,
    .send_state = send_state,
    .send_status = NULL,
    .send_timing = NULL,
    .recv_cmd = recv_cmd,
    .recv_state = recv_state,
    .flush_inject = flush_inject,
    .close = close_link,
};
