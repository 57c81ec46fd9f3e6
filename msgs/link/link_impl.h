/*
 * msgs/link/link_impl.h - internal: the backends behind link.c. Not for users of the link.
 *
 * A backend is one file that defines one `const link_ops_t`, its operations and properties, and
 * keeps its state in link_t.impl (allocated by open, freed by close). link.c picks the backend
 * whose scheme prefixes the URL, stores its table in link_t.ops and dispatches every call of
 * link.h through it; the role checks, the not-open checks and the injector attachment stay in
 * link.c, so a backend's operations are called only on an open link in the right role.
 *
 * Adding a backend:
 *   1. a new file msgs/link/link_<name>.c that defines `const link_ops_t link_ops_<name>` (every
 *      operation but send_status/send_timing is required) and the extern below;
 *   2. one line `&link_ops_<name>,` in the backend table of link.c (link_backends).
 * A backend that needs libraries some builds lack compiles to nothing under its own -D switch
 * (as link_lcm.c under -DLINK_NO_LCM): its table line goes inside the matching #ifndef, and an
 * entry in link_left_out (link.c) makes link_open say so for its URLs in such a build.
 * A backend that moves CAN frames shares everything above the frame with the others through
 * msgs/link/link_frames.h (socketcan://, slcan://).
 */
#ifndef MSGS_LINK_LINK_IMPL_H
#define MSGS_LINK_LINK_IMPL_H

#include "msgs/link/link.h"

/** One backend's operations and properties (the table link_t.ops points at). */
struct link_ops_s {
    const char *scheme;     /**< URL prefix it takes, with "://" (e.g. "lcm://") */
    const char *url_arg;    /**< what follows the scheme, named in link_open's unknown-scheme
                                 error as scheme + url_arg (e.g. "PROVIDER") */
    const char *transport;  /**< link_transport: "lcm", "can", "slcan" */
    int seq_from_sender;    /**< link_seq_from_sender: 1 wire_state_t.seq is the sender's */
    int unit_is_frame;      /**< link_unit_is_frame: 1 the injector's unit is a CAN frame (the
                                 CAN-only injection kinds are then allowed), 0 a whole message */
    int no_inject;          /**< 1: its sends never go through an injector (link_set_inject
                                 refuses one; link_takes_inject 0) */
    int frames_auth;        /**< 1: a frame backend (link_frames.h) whose URL may end in
                                 "#auth=KEYFILE": link.c strips it, loads the key before open
                                 (self->auth_open 1 during open) and calls
                                 link_frames_enable_auth after it */
    int images;             /**< 1: its n-joint states carry the camera image (wire_image_t);
                                 0: a state with points is refused (send_errors) */
    /** Open on the URL after the scheme (role already in self->role); 0, or -1 with a one-line
     *  reason in err and self->impl untouched. */
    int (*open)(link_t *self, const char *url_rest, char *err, size_t err_len);
    link_result_t (*send_cmd)(link_t *self, const wire_cmd_t *cmd);
    link_result_t (*send_state)(link_t *self, const wire_state_t *state);
    /** NULL: the transport carries no status/timing; link.c counts the call as sent. */
    link_result_t (*send_status)(link_t *self, const wire_status_t *status);
    link_result_t (*send_timing)(link_t *self, const wire_timing_t *timing);
    /** info is never NULL here (link.c passes its own when the caller's is). */
    link_result_t (*recv_cmd)(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info);
    link_result_t (*recv_state)(link_t *self, wire_state_t *msg, int64_t timeout_us,
                                link_rx_info_t *info);
    /** Called only with self->inject != NULL. */
    int (*flush_inject)(link_t *self);
    /** Free self->impl; called once for every successful open. */
    void (*close)(link_t *self);
};

extern const link_ops_t link_ops_lcm;        /* link_lcm.c: lcm://PROVIDER */
extern const link_ops_t link_ops_socketcan;  /* link_socketcan.c: socketcan://IFNAME */
extern const link_ops_t link_ops_slcan;      /* link_slcan.c: slcan://tcp:HOST:PORT|unix:PATH|DEVICE */
extern const link_ops_t link_ops_canopen;    /* link_canopen.c: canopen+socketcan://... | canopen+slcan://... */

/* link_socketcan.c: the socketcan:// open (url_rest IFNAME[?e2e=..]) with every standard data
 * frame received instead of the bench's six ids (for canopen+socketcan://). 0 or -1 with err. */
int link_socketcan_open_any_id(link_t *self, const char *url_rest, char *err, size_t err_len);

/* A CLOCK_REALTIME time stamp (ns; a kernel receive stamp) on CLOCK_MONOTONIC, through the offset
 * between the two clocks taken now from the narrowest of up to 4 realtime-monotonic-realtime
 * sandwiches (error: half that window, under 10 us once a try is that narrow; a stall between two
 * clock reads, a preemption or a descheduled vCPU, would otherwise shift the stamp by the whole
 * stall). A stamp of 0, or one that would fall after now, gives now (the read time). */
uint64_t link_realtime_to_mono_ns(uint64_t real_ns);

/* Count one E2E classification in the link stats. */
void link_count_e2e(link_t *self, e2e_status_t st);

#endif /* MSGS_LINK_LINK_IMPL_H */
