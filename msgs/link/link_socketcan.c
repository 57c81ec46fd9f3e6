/* msgs/link/link_socketcan.c - the Linux SocketCAN backend of link.h (frames: msgs/can_codec.h):
 * link_ops_socketcan, socketcan://IFNAME[?e2e=1|2][#auth=KEYFILE] (link_impl.h; the fragment is
 * link.c's). */
#include <errno.h>
#include <net/if.h>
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

#include "msgs/link/link_frames.h"

#ifndef SO_TIMESTAMPNS
#define SO_TIMESTAMPNS 35
#endif
#ifndef SCM_TIMESTAMPNS
#define SCM_TIMESTAMPNS SO_TIMESTAMPNS
#endif

typedef struct {
    link_frames_t frames; /* first: the shared frame layer (link_frames.h) */
} can_impl_t;

static int write_frame(link_frames_t *fr, const can_codec_frame_t *f);
static link_result_t read_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_codec_frame_t *out, uint64_t *rx_ns);
static int write_fd(link_frames_t *fr, const can_fd_frame_t *f);
static link_result_t read_fd(link_t *self, int64_t timeout_us, uint64_t deadline,
                             can_fd_frame_t *out, uint64_t *rx_ns);
static const link_frames_io_t can_io = {write_frame, read_frame, write_fd, read_fd};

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
        if (link_frames_e2e_option(q + 1, profile) != 0 || strchr(q, '&') != NULL) {
            (void)snprintf(err, err_len,
                           "socketcan: unknown option '%s' in 'socketcan://%s' (the only one: "
                           "?e2e=1 or ?e2e=2, the E2E profile; default 2)", q + 1, spec);
            return -1;
        }
    }
    return 0;
}

/* url_rest: IFNAME[?e2e=1|2]. any_id: every standard data frame is received (the canopen+
 * backend's use), else only the six ids of the bench's own frames. */
static int open_can(link_t *self, const char *url_rest, int any_id, char *err, size_t err_len)
{
    can_impl_t *im;
    struct ifreq ifr;
    struct sockaddr_can addr;
    struct can_filter flt[CAN_CODEC_STATE_FRAMES + CAN_CODEC_CMD_FRAMES];
    const unsigned nj = self->n_joints != 0u ? self->n_joints : (unsigned)WIRE_N_JOINTS;
    const int use_fd = !any_id && (nj != (unsigned)WIRE_N_JOINTS || self->auth_open != 0u);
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
    if (use_fd) {
        /* n joints other than 2, and every count with #auth=, travel in CAN FD frames: the
         * interface must take them (its MTU CANFD_MTU; a classic interface is refused with the
         * bus load its frames would need, or the authentication's need of FD) */
        struct ifreq mtu;
        memset(&mtu, 0, sizeof mtu);
        memcpy(mtu.ifr_name, ifname, strlen(ifname) + 1u);
        const int fd_ok = ioctl(fd, SIOCGIFMTU, &mtu) == 0 && mtu.ifr_mtu == (int)CANFD_MTU;
        char why[96];
        (void)snprintf(why, sizeof why, "%s is classic CAN (MTU %d, not CANFD_MTU %d)", ifname,
                       mtu.ifr_mtu, (int)CANFD_MTU);
        if (link_frames_check_joints(self, fd_ok, "socketcan", why, err, err_len) != 0) {
            (void)close(fd);
            return -1;
        }
        if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one) != 0) {
            (void)snprintf(err, err_len, "socketcan: CAN_RAW_FD_FRAMES on %s: %s", ifname,
                           strerror(errno));
            (void)close(fd);
            return -1;
        }
    }
    /* Receive the six frame ids of both directions: the peer's frames, and our own ids to hear a
     * second sender (a raw socket never receives its own frames: CAN_RAW_RECV_OWN_MSGS is off, so
     * every frame of our own ids that it reads is another sender's: link_frames counts it in
     * foreign_cmds on the controller, a second master, and in foreign_states on the plant, a
     * second plant). */
    if (any_id) {
        flt[n].can_id = 0u; /* standard data frames: the extended and remote bits clear */
        flt[n++].can_mask = CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else if (use_fd) {
        /* the CAN FD ids of every count, both directions, plain and authenticated: 0xC0..0xFF
         * (the counts' own ids, another count's are counted in wrong_joints, our own kind's are
         * a second sender, the other kind's a missing MAC on an authenticated link) */
        flt[n].can_id = 0xC0u;
        flt[n++].can_mask = 0x7C0u | CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else {
        unsigned node, k;
        static const uint32_t kinds[3] = {CAN_CODEC_CMD_CMD, CAN_CODEC_CMD_ENC, CAN_CODEC_CMD_AUX};
        for (node = 1u; node <= 2u; node++) {
            for (k = 0u; k < 3u; k++) {
                flt[n].can_id = CAN_CODEC_ID(node, kinds[k]);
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
    link_frames_init(&im->frames, &can_io, fd, profile, any_id ? (unsigned)WIRE_N_JOINTS : nj);
    self->impl = im;
    return 0;
}

static int open_link(link_t *self, const char *url_rest, char *err, size_t err_len)
{
    return open_can(self, url_rest, 0, err, err_len);
}

int link_socketcan_open_any_id(link_t *self, const char *url_rest, char *err, size_t err_len)
{
    return open_can(self, url_rest, 1, err, err_len);
}

/* The first mtu bytes of cf to the socket (CAN_MTU: a classic struct can_frame, whose layout is
 * that of struct canfd_frame's first CAN_MTU bytes; CANFD_MTU: an FD frame): 0 sent, -1 failed
 * (errno: e.g. ENETDOWN while the interface is down). */
static int write_mtu(const link_frames_t *fr, const struct canfd_frame *cf, size_t mtu)
{
    const can_impl_t *im = (const can_impl_t *)fr;
    ssize_t w;
    do {
        w = write(im->frames.fd, cf, mtu);
    } while (w < 0 && errno == EINTR);
    return w == (ssize_t)mtu ? 0 : -1;
}

/* One classic frame to the socket: 0 sent, -1 failed. */
static int write_frame(link_frames_t *fr, const can_codec_frame_t *f)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id;
    cf.len = f->dlc;
    memcpy(cf.data, f->data, f->dlc <= 8u ? f->dlc : 8u);
    return write_mtu(fr, &cf, CAN_MTU);
}

/* One CAN FD frame to the socket (CAN_RAW_FD_FRAMES on, bit rate switch): 0 sent, -1 failed. */
static int write_fd(link_frames_t *fr, const can_fd_frame_t *f)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id;
    cf.len = f->len <= CANFD_MAX_DLEN ? f->len : CANFD_MAX_DLEN;
    cf.flags = CANFD_BRS;
    memcpy(cf.data, f->data, cf.len);
    return write_mtu(fr, &cf, CANFD_MTU);
}

/* One frame, classic (*size CAN_MTU) or FD (CANFD_MTU, only with CAN_RAW_FD_FRAMES on), with
 * its receive time on CLOCK_MONOTONIC: the kernel's SO_TIMESTAMPNS stamp (CLOCK_REALTIME)
 * converted right after the read (link_realtime_to_mono_ns). */
static link_result_t read_any(link_t *self, int64_t timeout_us, uint64_t deadline,
                              struct canfd_frame *out, size_t *size, uint64_t *rx_ns)
{
    can_impl_t *im = self->impl;
    for (;;) {
        struct canfd_frame cf;
        struct iovec iov;
        struct msghdr mh;
        struct cmsghdr *c;
        char ctrl[CMSG_SPACE(sizeof(struct timespec))];
        ssize_t r;
        uint64_t stamp_real = 0u;
        const link_result_t lr = link_frames_wait_readable(im->frames.fd, timeout_us, deadline);
        if (lr != link_ok) {
            return lr;
        }
        iov.iov_base = &cf;
        iov.iov_len = sizeof cf; /* CANFD_MTU: a classic frame reads as CAN_MTU bytes */
        memset(&mh, 0, sizeof mh);
        mh.msg_iov = &iov;
        mh.msg_iovlen = 1;
        mh.msg_control = ctrl;
        mh.msg_controllen = sizeof ctrl;
        r = recvmsg(im->frames.fd, &mh, 0);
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
        if (r != (ssize_t)CAN_MTU && r != (ssize_t)CANFD_MTU) {
            return link_error;
        }
        for (c = CMSG_FIRSTHDR(&mh); c != NULL; c = CMSG_NXTHDR(&mh, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
                struct timespec ts;
                memcpy(&ts, CMSG_DATA(c), sizeof ts);
                stamp_real = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
            }
        }
        *rx_ns = link_realtime_to_mono_ns(stamp_real);
        if ((cf.can_id & CAN_ERR_FLAG) != 0u) {
            self->stats.bus_errors++;
            continue;
        }
        *out = cf;
        *size = (size_t)r;
        return link_ok;
    }
}

static link_result_t read_fd(link_t *self, int64_t timeout_us, uint64_t deadline,
                             can_fd_frame_t *out, uint64_t *rx_ns)
{
    struct canfd_frame cf;
    size_t size = 0u;
    const link_result_t lr = read_any(self, timeout_us, deadline, &cf, &size, rx_ns);
    if (lr != link_ok) {
        return lr;
    }
    memset(out, 0, sizeof *out);
    out->id = cf.can_id & CAN_SFF_MASK;
    out->len = size == (size_t)CAN_MTU ? (cf.len <= 8u ? cf.len : 8u) : cf.len;
    memcpy(out->data, cf.data, out->len);
    return link_ok;
}

/* A classic frame: as read_fd (a classic link's socket never receives FD frames). */
static link_result_t read_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_codec_frame_t *out, uint64_t *rx_ns)
{
    can_fd_frame_t f;
    const link_result_t lr = read_fd(self, timeout_us, deadline, &f, rx_ns);
    if (lr != link_ok) {
        return lr;
    }
    if (f.len > 8u) {
        return link_error;
    }
    out->id = f.id;
    out->dlc = f.len;
    memcpy(out->data, f.data, 8u);
    return link_ok;
}

/* Status and timing have no CAN frames: send_status/send_timing NULL (link.c counts them as sent).
 * seq_from_sender 0: a state's 4 frames have no room for its seq; the codec numbers them. */
const link_ops_t link_ops_socketcan = {
    .scheme = "socketcan://",
    .url_arg = "IFNAME",
    .transport = "can",
    .seq_from_sender = 0,
    .unit_is_frame = 1,
    .images = 1,
    .frames_auth = 1,
    .open = open_link,
    .send_cmd = link_frames_send_cmd,
    .send_state = link_frames_send_state,
    .send_status = NULL,
    .send_timing = NULL,
    .recv_cmd = link_frames_recv_cmd,
    .recv_state = link_frames_recv_state,
    .flush_inject = link_frames_flush_inject,
    .close = link_frames_close,
};
