/* msgs/link/link_slcan.c - the serial-line CAN backend of link.h: the frames and E2E protection
 * of socketcan:// (msgs/link/link_frames.h) as SLCAN lines (msgs/slcan.h) over a byte stream,
 * classic frames for 2 joints and CAN FD 'b' lines for 1, 3, 4: link_ops_slcan,
 * slcan://tcp:HOST:PORT | unix:PATH | DEVICE [?e2e=1|2&listen=1&wait_s=N&baud=B]
 * (link.h has the URL forms, docs/wire.md the line format and what a period costs). */
#include <errno.h>
#include <fcntl.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include "msgs/link/link_frames.h"
#include "msgs/slcan.h"

#define SLCAN_WAIT_S_DEFAULT 10u   /* connect retries / accept window (URL wait_s=) */
#define SLCAN_WAIT_S_MAX 3600u
#define SLCAN_RETRY_MS 50          /* between two connect attempts */
#define SLCAN_WRITE_MS 100         /* longest wait for room to write one line, then a send error */
#define SLCAN_RX_BUF 512u
#define SLCAN_PERIOD_HZ 1000u      /* the bench's period, for the fit of a baud= line */
#define SLCAN_BITS_PER_CHAR 10u    /* 8N1: start, 8 data, stop */
#define SLCAN_TX_CHARS (1u + SLCAN_FD_FRAME_CHARS + 1u) /* a '\r' ending a broken line, the
                                                          longest line, its NUL */

/* The line speeds baud= takes (termios constants of Linux). */
static const struct {
    unsigned baud;
    speed_t speed;
} baud_table[] = {{9600u, B9600},       {19200u, B19200},     {38400u, B38400},
                  {57600u, B57600},     {115200u, B115200},   {230400u, B230400},
                  {460800u, B460800},   {500000u, B500000},   {921600u, B921600},
                  {1000000u, B1000000}, {1500000u, B1500000}, {2000000u, B2000000},
                  {3000000u, B3000000}, {4000000u, B4000000}};

/* What an adapter needs before it passes frames: close, 1 Mbit/s, open (Lawicel). */
static const char setup_lines[] = "C\rS8\rO\r";

typedef struct {
    link_frames_t frames; /* first: the shared frame layer */
    int is_socket;        /* send() with MSG_NOSIGNAL (a closed peer is an error, not SIGPIPE) */
    int hung_up;          /* the peer closed: reads time out from now on (a silent bus) */
    int line_broken;      /* a write stopped inside a line: the next one starts with '\r' */
    uint32_t fd_dropped;  /* CAN FD lines read on a two-joint (classic) link */
    slcan_rx_t rx;
    uint8_t buf[SLCAN_RX_BUF]; /* bytes read, not parsed yet: buf[head..tail) */
    size_t head, tail;
    uint64_t buf_rx_ns;   /* CLOCK_MONOTONIC right after the read that filled buf */
} slcan_impl_t;

static int write_frame(link_frames_t *fr, const can_codec_frame_t *f);
static link_result_t read_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_codec_frame_t *out, uint64_t *rx_ns);
static int write_fd(link_frames_t *fr, const can_fd_frame_t *f);
static link_result_t read_fd(link_t *self, int64_t timeout_us, uint64_t deadline,
                             can_fd_frame_t *out, uint64_t *rx_ns);
static const link_frames_io_t slcan_io = {write_frame, read_frame, write_fd, read_fd};

typedef enum { ep_tcp, ep_unix, ep_device } endpoint_t;

typedef struct {
    endpoint_t kind;
    char where[256];      /* HOST:PORT, PATH or DEVICE */
    e2e_profile_t profile;
    int listen;
    unsigned wait_s;
    unsigned baud;        /* baud= (DEVICE only): the line speed set, 0 left as it is */
} slcan_url_t;

static int bad_url(const char *url_rest, const char *why, char *err, size_t err_len)
{
    (void)snprintf(err, err_len, "slcan: %s in 'slcan://%s' (use slcan://tcp:HOST:PORT, "
                   "slcan://unix:PATH or slcan://DEVICE, options ?e2e=1|2&listen=1&wait_s=N&baud=B)",
                   why, url_rest);
    return -1;
}

/* One option "k=v" of the query (up to '&' or the end). */
static int parse_option(const char *o, slcan_url_t *u)
{
    if (link_frames_e2e_option(o, &u->profile) == 0) {
        return 0;
    }
    if (strncmp(o, "listen=", 7u) == 0 && (o[7] == '0' || o[7] == '1') &&
        (o[8] == '\0' || o[8] == '&')) {
        u->listen = o[7] == '1';
        return 0;
    }
    if (strncmp(o, "baud=", 5u) == 0) {
        char *end = NULL;
        const unsigned long v = strtoul(o + 5, &end, 10);
        size_t i;
        for (i = 0u; end != o + 5 && (*end == '\0' || *end == '&') &&
                     i < sizeof baud_table / sizeof baud_table[0]; i++) {
            if (baud_table[i].baud == v) {
                u->baud = baud_table[i].baud;
                return 0;
            }
        }
        return -1;
    }
    if (strncmp(o, "wait_s=", 7u) == 0) {
        char *end = NULL;
        const unsigned long v = strtoul(o + 7, &end, 10);
        if (end != o + 7 && (*end == '\0' || *end == '&') && v <= SLCAN_WAIT_S_MAX) {
            u->wait_s = (unsigned)v;
            return 0;
        }
    }
    return -1;
}

static int parse_url(const char *url_rest, slcan_url_t *u, char *err, size_t err_len)
{
    const char *q = strchr(url_rest, '?');
    const char *spec = url_rest;
    size_t n;
    memset(u, 0, sizeof *u);
    u->profile = CAN_CODEC_E2E_DEFAULT;
    u->wait_s = SLCAN_WAIT_S_DEFAULT;
    if (strncmp(spec, "tcp:", 4u) == 0) {
        u->kind = ep_tcp;
        spec += 4;
    } else if (strncmp(spec, "unix:", 5u) == 0) {
        u->kind = ep_unix;
        spec += 5;
    } else {
        u->kind = ep_device;
    }
    n = q != NULL ? (size_t)(q - spec) : strlen(spec);
    if (n == 0u || n >= sizeof u->where) {
        return bad_url(url_rest, n == 0u ? "no endpoint" : "endpoint too long", err, err_len);
    }
    memcpy(u->where, spec, n);
    u->where[n] = '\0';
    if (u->kind == ep_tcp && strrchr(u->where, ':') == NULL) {
        return bad_url(url_rest, "no port", err, err_len);
    }
    while (q != NULL) {
        if (parse_option(q + 1, u) != 0) {
            char opt[64];
            const size_t k = strcspn(q + 1, "&");
            (void)snprintf(opt, sizeof opt, "unknown option '%.*s'", (int)(k < 40u ? k : 40u), q + 1);
            return bad_url(url_rest, opt, err, err_len);
        }
        q = strchr(q + 1, '&');
    }
    if (u->listen && u->kind == ep_device) {
        return bad_url(url_rest, "listen=1 is for tcp: and unix:", err, err_len);
    }
    if (u->baud != 0u && u->kind != ep_device) {
        return bad_url(url_rest, "baud= is for a DEVICE", err, err_len);
    }
    return 0;
}

/* A line of baud= must carry one period's lines (the state and the command that answers it
 * follow each other within the period) at SLCAN_PERIOD_HZ; 0, or -1 with one line in err. */
static int check_line_rate(const link_t *self, const slcan_url_t *u, char *err, size_t err_len)
{
    const unsigned n = self->n_joints != 0u ? self->n_joints : (unsigned)WIRE_N_JOINTS;
    /* with #auth= every count travels in the authenticated FD frames (link.c: auth_open) */
    const unsigned chars = self->auth_open ? slcan_period_chars_auth(n) : slcan_period_chars(n);
    const uint64_t need_bps = (uint64_t)chars * SLCAN_BITS_PER_CHAR * SLCAN_PERIOD_HZ;
    if (u->baud == 0u || need_bps <= u->baud) {
        return 0;
    }
    (void)snprintf(err, err_len,
                   "slcan: %u joint%s need %u characters per period (command and state lines, %u "
                   "bits each) = %.2f Mbit/s at 1 kHz, and %s at %u baud carries %.1f %% of that "
                   "(%.2f ms per period); use a faster line, a USB adapter (no line rate), "
                   "slcan://tcp:, or lcm://",
                   n, n == 1u ? "" : "s", chars, SLCAN_BITS_PER_CHAR, (double)need_bps / 1e6,
                   u->where, u->baud, 100.0 * (double)u->baud / (double)need_bps,
                   1e3 * (double)chars * SLCAN_BITS_PER_CHAR / (double)u->baud);
    return -1;
}

/* Waits up to the deadline for fd to be ready for events; 1 ready, 0 time up, -1 error. */
static int wait_fd(int fd, short events, uint64_t deadline)
{
    for (;;) {
        const uint64_t now = link_now_ns();
        struct pollfd p;
        int rc;
        if (now >= deadline) {
            return 0;
        }
        p.fd = fd;
        p.events = events;
        p.revents = 0;
        rc = poll(&p, 1, (int)((deadline - now + 999999u) / 1000000u));
        if (rc < 0 && errno == EINTR) {
            continue;
        }
        if (rc != 0) {
            return rc > 0 ? 1 : -1;
        }
    }
}

static void sleep_ms(int ms)
{
    (void)poll(NULL, 0, ms);
}

/* The socket address of a tcp: or unix: endpoint; 0 or -1 with err. */
static int endpoint_addr(const slcan_url_t *u, struct sockaddr_storage *sa, socklen_t *len,
                         int *family, char *err, size_t err_len)
{
    memset(sa, 0, sizeof *sa);
    if (u->kind == ep_unix) {
        struct sockaddr_un *un = (struct sockaddr_un *)(void *)sa;
        if (strlen(u->where) >= sizeof un->sun_path) {
            (void)snprintf(err, err_len, "slcan: unix socket path too long: %s", u->where);
            return -1;
        }
        un->sun_family = AF_UNIX;
        memcpy(un->sun_path, u->where, strlen(u->where) + 1u);
        *len = (socklen_t)sizeof *un;
        *family = AF_UNIX;
        return 0;
    }
    {
        /* Numeric addresses only (no getaddrinfo: the static CAN-only build links no NSS). */
        char host[64];
        const char *colon = strrchr(u->where, ':');
        size_t hn = (size_t)(colon - u->where);
        const char *h = u->where;
        char *end = NULL;
        const unsigned long port = strtoul(colon + 1, &end, 10);
        struct sockaddr_in *in4 = (struct sockaddr_in *)(void *)sa;
        struct sockaddr_in6 *in6 = (struct sockaddr_in6 *)(void *)sa;
        if (end == colon + 1 || *end != '\0' || port == 0u || port > 65535u) {
            (void)snprintf(err, err_len, "slcan: bad port in tcp:%s (want 1..65535)", u->where);
            return -1;
        }
        if (hn >= 2u && h[0] == '[' && h[hn - 1u] == ']') { /* [v6]:port */
            h++;
            hn -= 2u;
        }
        if (hn >= sizeof host) {
            hn = sizeof host - 1u;
        }
        memcpy(host, h, hn);
        host[hn] = '\0';
        if (strcmp(host, "localhost") == 0) {
            (void)snprintf(host, sizeof host, "127.0.0.1");
        }
        if (hn == 0u && u->listen) {
            (void)snprintf(host, sizeof host, "0.0.0.0");
        }
        if (inet_pton(AF_INET, host, &in4->sin_addr) == 1) {
            in4->sin_family = AF_INET;
            in4->sin_port = htons((uint16_t)port);
            *len = (socklen_t)sizeof *in4;
            *family = AF_INET;
            return 0;
        }
        if (inet_pton(AF_INET6, host, &in6->sin6_addr) == 1) {
            in6->sin6_family = AF_INET6;
            in6->sin6_port = htons((uint16_t)port);
            *len = (socklen_t)sizeof *in6;
            *family = AF_INET6;
            return 0;
        }
        (void)snprintf(err, err_len, "slcan: tcp:%s: HOST must be a numeric IPv4 or IPv6 address "
                       "or localhost", u->where);
        return -1;
    }
}

/* Connects, retrying every SLCAN_RETRY_MS for wait_s (the peer, e.g. QEMU's -serial
 * tcp:...,server, may not listen yet). The connected fd, or -1 with err. */
static int connect_stream(const slcan_url_t *u, char *err, size_t err_len)
{
    struct sockaddr_storage sa;
    socklen_t len;
    int family, last = 0;
    const uint64_t deadline = link_now_ns() + (uint64_t)u->wait_s * 1000000000u;
    if (endpoint_addr(u, &sa, &len, &family, err, err_len) != 0) {
        return -1;
    }
    for (;;) {
        int fd = socket(family, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (fd < 0) {
            (void)snprintf(err, err_len, "slcan: socket: %s", strerror(errno));
            return -1;
        }
        if (connect(fd, (struct sockaddr *)&sa, len) == 0) {
            return fd;
        }
        last = errno;
        (void)close(fd);
        if ((last != ECONNREFUSED && last != ENOENT && last != EINTR) || link_now_ns() >= deadline) {
            break;
        }
        sleep_ms(SLCAN_RETRY_MS);
    }
    (void)snprintf(err, err_len, "slcan: cannot connect to %s:%s within %u s: %s",
                   u->kind == ep_tcp ? "tcp" : "unix", u->where, u->wait_s, strerror(last));
    return -1;
}

/* Listens and accepts one peer within wait_s; the connected fd, or -1 with err. A unix socket
 * file is removed again once the peer is connected (or on failure). */
static int accept_stream(const slcan_url_t *u, char *err, size_t err_len)
{
    struct sockaddr_storage sa;
    socklen_t len;
    int family, one = 1, lfd, fd = -1, rc;
    if (endpoint_addr(u, &sa, &len, &family, err, err_len) != 0) {
        return -1;
    }
    lfd = socket(family, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (lfd < 0) {
        (void)snprintf(err, err_len, "slcan: socket: %s", strerror(errno));
        return -1;
    }
    if (family != AF_UNIX) {
        (void)setsockopt(lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    } else {
        struct stat st;
        if (lstat(u->where, &st) == 0 && S_ISSOCK(st.st_mode)) {
            (void)unlink(u->where); /* a stale socket of an earlier run */
        }
    }
    if (bind(lfd, (struct sockaddr *)&sa, len) != 0 || listen(lfd, 1) != 0) {
        (void)snprintf(err, err_len, "slcan: cannot listen on %s:%s: %s",
                       u->kind == ep_tcp ? "tcp" : "unix", u->where, strerror(errno));
        (void)close(lfd);
        return -1;
    }
    rc = wait_fd(lfd, POLLIN, link_now_ns() + (uint64_t)u->wait_s * 1000000000u);
    if (rc == 1) {
        fd = accept(lfd, NULL, NULL);
    }
    if (fd < 0) {
        (void)snprintf(err, err_len, "slcan: no peer connected to %s:%s within %u s%s%s",
                       u->kind == ep_tcp ? "tcp" : "unix", u->where, u->wait_s,
                       rc == 1 ? ": " : "", rc == 1 ? strerror(errno) : "");
    }
    (void)close(lfd);
    if (family == AF_UNIX) {
        (void)unlink(u->where);
    }
    return fd;
}

/* A serial device or pty in raw mode (no echo, no line editing, 8 bits, reads return at once). */
static int open_device(const slcan_url_t *u, char *err, size_t err_len)
{
    struct termios t;
    const int fd = open(u->where, O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        (void)snprintf(err, err_len, "slcan: cannot open %s: %s", u->where, strerror(errno));
        return -1;
    }
    if (isatty(fd)) {
        if (tcgetattr(fd, &t) != 0) {
            (void)snprintf(err, err_len, "slcan: tcgetattr %s: %s", u->where, strerror(errno));
            (void)close(fd);
            return -1;
        }
        cfmakeraw(&t);
        t.c_cflag |= CLOCAL | CREAD;
        for (size_t i = 0u; u->baud != 0u && i < sizeof baud_table / sizeof baud_table[0]; i++) {
            if (baud_table[i].baud == u->baud && (cfsetispeed(&t, baud_table[i].speed) != 0 ||
                                                  cfsetospeed(&t, baud_table[i].speed) != 0)) {
                (void)snprintf(err, err_len, "slcan: %s: cannot set %u baud: %s", u->where,
                               u->baud, strerror(errno));
                (void)close(fd);
                return -1;
            }
        }
        t.c_cc[VMIN] = 0;
        t.c_cc[VTIME] = 0;
        if (tcsetattr(fd, TCSANOW, &t) != 0) {
            (void)snprintf(err, err_len, "slcan: tcsetattr %s: %s", u->where, strerror(errno));
            (void)close(fd);
            return -1;
        }
        (void)tcflush(fd, TCIFLUSH);
    }
    return fd;
}

/* Writes n bytes whole, waiting up to SLCAN_WRITE_MS for room; 0, or -1 (then *partial: some
 * bytes went out). */
static int write_all(slcan_impl_t *im, const char *p, size_t n, int *partial)
{
    const uint64_t deadline = link_now_ns() + (uint64_t)SLCAN_WRITE_MS * 1000000u;
    size_t done = 0u;
    *partial = 0;
    while (done < n) {
        const ssize_t w = im->is_socket ? send(im->frames.fd, p + done, n - done, MSG_NOSIGNAL)
                                        : write(im->frames.fd, p + done, n - done);
        if (w > 0) {
            done += (size_t)w;
            *partial = 1;
            continue;
        }
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) &&
            wait_fd(im->frames.fd, POLLOUT, deadline) == 1) {
            continue;
        }
        return -1;
    }
    *partial = 0;
    return 0;
}

/* One encoded line (at line + 1, n characters; line[0] is free for a '\r') out whole. A line cut
 * short by a failure is ended by a '\r' before the next one, so the peer drops only the broken
 * line. */
static int write_line(slcan_impl_t *im, char *line, size_t n)
{
    int partial = 0;
    const size_t start = im->line_broken ? 0u : 1u;
    line[0] = '\r';
    if (write_all(im, line + start, n + 1u - start, &partial) != 0) {
        im->line_broken = partial ? 1 : im->line_broken;
        return -1;
    }
    im->line_broken = 0;
    return 0;
}

/* One classic frame as one 't' line. */
static int write_frame(link_frames_t *fr, const can_codec_frame_t *f)
{
    char line[SLCAN_TX_CHARS];
    const size_t n = slcan_encode(f, line + 1, sizeof line - 1u);
    if (n == 0u) {
        return -1; /* an injected dlc above 8: no line can carry it */
    }
    return write_line((slcan_impl_t *)fr, line, n);
}

/* One CAN FD frame as one 'b' line (the bus is modelled with bit rate switch, as socketcan://). */
static int write_fd(link_frames_t *fr, const can_fd_frame_t *f)
{
    char line[SLCAN_TX_CHARS];
    const size_t n = slcan_encode_fd(f, 1, line + 1, sizeof line - 1u);
    if (n == 0u) {
        return -1;
    }
    return write_line((slcan_impl_t *)fr, line, n);
}

/* Lines dropped so far: slcan.h's malformed classes (not frames, commands, answers) and the FD
 * lines a two-joint link cannot use. */
static uint32_t rx_errors(const slcan_impl_t *im)
{
    const slcan_err_t *e = &im->rx.err;
    return e->too_long + e->bad_char + e->bad_hex + e->bad_len + e->unknown + e->ext_or_rtr +
           im->fd_dropped;
}

/* The next frame line from the stream, classic (*is_fd 0: out->len its dlc, zeros after it) or
 * CAN FD: parses what was read, reads more when that is used up. The stamp of a frame is the
 * time of the read that brought its '\r'. */
static link_result_t next_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_fd_frame_t *out, int *is_fd, uint64_t *rx_ns)
{
    slcan_impl_t *im = self->impl;
    for (;;) {
        link_result_t lr;
        ssize_t r;
        while (im->head < im->tail) {
            can_codec_frame_t f;
            const slcan_ev_t ev = slcan_rx_put(&im->rx, im->buf[im->head++], &f);
            if (ev == slcan_ev_frame || ev == slcan_ev_fd_frame) {
                if (ev == slcan_ev_fd_frame) {
                    *out = *slcan_rx_fd(&im->rx);
                } else {
                    memset(out, 0, sizeof *out);
                    out->id = f.id;
                    out->len = f.dlc;
                    memcpy(out->data, f.data, sizeof f.data);
                }
                *is_fd = ev == slcan_ev_fd_frame;
                self->stats.rx_errors = rx_errors(im);
                *rx_ns = im->buf_rx_ns;
                return link_ok;
            }
        }
        self->stats.rx_errors = rx_errors(im);
        lr = link_frames_wait_readable(im->hung_up ? -1 : im->frames.fd, timeout_us, deadline);
        if (lr != link_ok) {
            return lr;
        }
        r = read(im->frames.fd, im->buf, sizeof im->buf);
        if (r > 0) {
            im->buf_rx_ns = link_now_ns();
            im->head = 0u;
            im->tail = (size_t)r;
        } else if (r == 0 || errno == EIO || errno == ECONNRESET) {
            im->hung_up = 1; /* EOF; EIO: a pty whose other side closed */
        } else if (errno != EINTR && errno != EAGAIN) {
            return link_error;
        }
    }
}

/* The next classic frame; FD lines are dropped and counted (fd_dropped: a peer of another count). */
static link_result_t read_frame(link_t *self, int64_t timeout_us, uint64_t deadline,
                                can_codec_frame_t *out, uint64_t *rx_ns)
{
    slcan_impl_t *im = self->impl;
    for (;;) {
        can_fd_frame_t f;
        int is_fd = 0;
        const link_result_t lr = next_frame(self, timeout_us, deadline, &f, &is_fd, rx_ns);
        if (lr != link_ok || !is_fd) {
            if (lr == link_ok) {
                out->id = f.id;
                out->dlc = f.len;
                memcpy(out->data, f.data, sizeof out->data);
            }
            return lr;
        }
        if (im->fd_dropped != UINT32_MAX) {
            im->fd_dropped++;
        }
        self->stats.rx_errors = rx_errors(im);
    }
}

/* The next frame, classic or FD (link_frames.h: the FD links' receive). */
static link_result_t read_fd(link_t *self, int64_t timeout_us, uint64_t deadline,
                             can_fd_frame_t *out, uint64_t *rx_ns)
{
    int is_fd = 0;
    return next_frame(self, timeout_us, deadline, out, &is_fd, rx_ns);
}

/* url_rest: tcp:HOST:PORT | unix:PATH | DEVICE, then ?e2e=1|2, listen=1, wait_s=N joined by &. */
static int open_link(link_t *self, const char *url_rest, char *err, size_t err_len)
{
    slcan_url_t u;
    slcan_impl_t *im;
    int fd, partial = 0;
    if (parse_url(url_rest, &u, err, err_len) != 0 ||
        link_frames_check_joints(self, 1, "slcan", "", err, err_len) != 0 ||
        check_line_rate(self, &u, err, err_len) != 0) {
        return -1;
    }
    if (u.kind == ep_device) {
        fd = open_device(&u, err, err_len);
    } else {
        fd = u.listen ? accept_stream(&u, err, err_len) : connect_stream(&u, err, err_len);
    }
    if (fd < 0) {
        return -1;
    }
    if (u.kind == ep_tcp) {
        const int one = 1;
        (void)setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one); /* a line per segment */
    }
    if (fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK) != 0) {
        (void)snprintf(err, err_len, "slcan: fcntl O_NONBLOCK: %s", strerror(errno));
        (void)close(fd);
        return -1;
    }
    im = calloc(1u, sizeof *im);
    if (im == NULL) {
        (void)snprintf(err, err_len, "slcan: out of memory");
        (void)close(fd);
        return -1;
    }
    link_frames_init(&im->frames, &slcan_io, fd, u.profile, self->n_joints);
    im->is_socket = u.kind != ep_device;
    slcan_rx_init(&im->rx);
    if (write_all(im, setup_lines, sizeof setup_lines - 1u, &partial) != 0) {
        (void)snprintf(err, err_len, "slcan: cannot write the adapter set-up to %s: %s", u.where,
                       strerror(errno));
        (void)close(fd);
        free(im);
        return -1;
    }
    self->impl = im;
    return 0;
}

/* Status and timing have no CAN frames (as socketcan://); seq_from_sender 0: the codec numbers
 * the states. */
const link_ops_t link_ops_slcan = {
    .scheme = "slcan://",
    .url_arg = "tcp:HOST:PORT|unix:PATH|DEVICE",
    .transport = "slcan",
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
