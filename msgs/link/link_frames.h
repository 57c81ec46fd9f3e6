/*
 * msgs/link/link_frames.h - internal: what the CAN-frame backends (socketcan://, slcan://) share.
 * Not for users of the link.
 *
 * A frame backend moves classic CAN frames (msgs/can_codec.h) one at a time, and where its io has
 * write_fd/read_fd CAN FD frames (msgs/can_fd_codec.h) for a joint count other than 2, and for
 * every count on an authenticated link ("#auth=", link_frames_enable_auth: the CMD_A / STATE_A
 * frames and their tag); everything above the frame is here, so both carry the same frames with
 * the same E2E protection and the same counters: the four codec instances (and the FD ones), a
 * message sent as its frames (one injector unit per frame, msgs/link/link_inject.h), received
 * frames assembled into messages with the per-frame E2E counts in the link stats, the frames of
 * the role's own kind another node sent (foreign_cmds, foreign_states; bad_mac on an
 * authenticated link when their tag is wrong), the controller's cmd_seq reference for the
 * states, and the `e2e=` URL option.
 *
 * Use: the backend's impl struct (link_t.impl) has a link_frames_t as its FIRST member,
 * initialised by link_frames_init with the backend's frame I/O and its one file descriptor; the impl
 * is allocated with malloc/calloc. Its operations table then points at link_frames_send_cmd,
 * _send_state, _recv_cmd, _recv_state, _flush_inject and _close directly.
 */
#ifndef MSGS_LINK_LINK_FRAMES_H
#define MSGS_LINK_LINK_FRAMES_H

#include "msgs/can_codec.h"
#include "msgs/can_fd_codec.h"
#include "msgs/link/link_auth.h"
#include "msgs/link/link_impl.h"

typedef struct link_frames_s link_frames_t;

/** A backend's frame I/O. */
typedef struct {
    /** One frame out; fr is the impl's first member. 0 sent, -1 failed (counted by the caller). */
    int (*write)(link_frames_t *fr, const can_codec_frame_t *f);
    /** The next frame in, any id (the codec tells ours from others): link_ok with *out and *rx_ns
     *  (CLOCK_MONOTONIC when it arrived), link_timeout once link_now_ns() >= deadline_ns
     *  (timeout_us < 0: never), or link_error. Errors it survives it counts in self->stats. */
    link_result_t (*read)(link_t *self, int64_t timeout_us, uint64_t deadline_ns,
                          can_codec_frame_t *out, uint64_t *rx_ns);
    /** CAN FD (NULL: the backend has none): one FD frame out, 0 or -1 as write. */
    int (*write_fd)(link_frames_t *fr, const can_fd_frame_t *f);
    /** CAN FD: the next frame in, classic or FD (a classic one with len = its dlc), as read. */
    link_result_t (*read_fd)(link_t *self, int64_t timeout_us, uint64_t deadline_ns,
                             can_fd_frame_t *out, uint64_t *rx_ns);
} link_frames_io_t;

/** Shared state of a frame backend; fields internal to link_frames.c. */
struct link_frames_s {
    const link_frames_io_t *io;
    int fd;              /* the backend's descriptor (socket, pty, device): link_frames_close */
    can_codec_cmd_tx_t cmd_tx;
    can_codec_cmd_rx_t cmd_rx;
    can_codec_state_tx_t state_tx;
    can_codec_state_rx_t state_rx;
    uint32_t last_cmd_seq_sent;
    int have_sent;
    uint8_t e2e_profile; /* e2e_profile_t of every frame */
    uint8_t n_joints;    /* the link's count */
    uint8_t fd_frames;   /* 1: CAN FD frames (a count other than 2, or authenticated) */
    uint8_t auth;        /* 1: the authenticated CAN FD frames (#auth=, link_frames_enable_auth) */
    unsigned char sip_key[LINK_AUTH_SIP_BYTES]; /* the CAN tag's SipHash key (auth) */
    can_fd_mac_t mac;    /* link_auth_siphash under sip_key (auth) */
    can_fd_tx_t fd_cmd_tx;
    can_fd_rx_t fd_cmd_rx;
    can_fd_tx_t fd_state_tx;
    can_fd_rx_t fd_state_rx;
};

/** Codecs with E2E profile (CAN_CODEC_MAX_DELTA_DEFAULT on receive) for n_joints (checked by
 *  link_frames_check_joints; 0 is taken as 2). Cannot fail for the profiles
 *  link_frames_e2e_option returns. */
void link_frames_init(link_frames_t *fr, const link_frames_io_t *io, int fd, e2e_profile_t profile,
                      unsigned n_joints);

/**
 * The joint count of a frame backend being opened (self->n_joints, link_open_joints): 0 when the
 * backend carries it (2: the classic frames; another count when fd_capable, the backend's io has
 * write_fd/read_fd and the bus takes CAN FD frames), else -1 with one line in err naming the bus
 * load the count needs on classic CAN at 1 Mbit/s and 1 kHz (what: the transport's name, e.g.
 * "socketcan", and why_classic: why it is classic, e.g. "vcan1 is classic CAN (MTU 16, ...)").
 * An authenticated link (self->auth_open, "#auth=") needs CAN FD for every count: without
 * fd_capable, -1 with "WHAT: #auth= needs CAN FD frames (the tag does not fit in a classic
 * frame's 8 bytes), and WHY_CLASSIC". Call before link_frames_init; link_frames_init then sets
 * the codecs up for that count.
 */
int link_frames_check_joints(const link_t *self, int fd_capable, const char *what,
                             const char *why_classic, char *err, size_t err_len);

/**
 * Authenticated frames from now on (link.c calls it right after the backend's open when the URL
 * had "#auth=KEYFILE"; link_frames_check_joints has then required CAN FD): the FD codecs are set
 * up again for the CMD_A / STATE_A frames of the link's count (msgs/can_fd_codec.h) with a MAC of
 * SipHash-2-4 under sip_key (copied; the caller wipes its own).
 */
void link_frames_enable_auth(link_t *self, const unsigned char sip_key[LINK_AUTH_SIP_BYTES]);

/** opt "e2e=1" or "e2e=2" (up to its end or an '&'): 0 and *profile set; anything else -1. */
int link_frames_e2e_option(const char *opt, e2e_profile_t *profile);

/* The operations (link_impl.h), on a link whose impl starts with a link_frames_t. */
link_result_t link_frames_send_cmd(link_t *self, const wire_cmd_t *cmd);
link_result_t link_frames_send_state(link_t *self, const wire_state_t *state);
link_result_t link_frames_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us,
                                   link_rx_info_t *info);
link_result_t link_frames_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us,
                                     link_rx_info_t *info);
int link_frames_flush_inject(link_t *self);
/** For a backend's read: waits until fd is readable (link_ok), deadline_ns has passed
 *  (link_timeout; timeout_us < 0: never, 0: one look), or poll fails (link_error). A negative fd
 *  is never readable (a peer that hung up: the wait runs out as on a silent bus). */
link_result_t link_frames_wait_readable(int fd, int64_t timeout_us, uint64_t deadline_ns);
/** Closes the descriptor and frees the impl (NULL: nothing to do). */
void link_frames_close(link_t *self);

/* Raw frames, for a backend that speaks another protocol over a frame backend it opened as its
 * own inner link_t (canopen+..., msgs/link/link_canopen.c): no codec, no E2E, no injector. */
/** One frame out through the backend's write: 0 sent, -1 failed (not counted here). */
int link_frames_write_raw(link_t *inner, const can_codec_frame_t *f);
/** The next frame in, any id, as the backend's read (its errors counted in inner->stats). */
link_result_t link_frames_read_raw(link_t *inner, int64_t timeout_us, uint64_t deadline_ns,
                                   can_codec_frame_t *out, uint64_t *rx_ns);

#endif /* MSGS_LINK_LINK_FRAMES_H */
