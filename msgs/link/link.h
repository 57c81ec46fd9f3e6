/*
 * msgs/link/link.h - one link interface for both binaries, over LCM, Linux SocketCAN or SLCAN
 * (serial-line CAN over a byte stream).
 *
 * OS code (POSIX, Linux): memory is allocated in link_open and freed in link_close, nothing on
 * the send/receive path allocates. Not thread-safe: one thread per link_t.
 *
 * URLs:
 *   lcm://<provider>   an LCM provider URL after the prefix, e.g. lcm://udpm://239.255.76.67:7667?ttl=0;
 *                      the scheme must be one liblcm 1.5.3 has: udpm, mpudpm, memq, tcpq, file
 *   lcm://             the default provider udpm://239.255.76.67:7667?ttl=0
 *   lcm://<provider>#auth=<keyfile>   the same, every message authenticated (docs/wire.md
 *                      "Authentication", docs/security.md): an 8-byte SipHash-2-4 tag
 *                      (crypto_shorthash) after each encoding; the key file (mode 0600, 64 hex
 *                      digits) is read at open; "#auth=..." is stripped before liblcm sees the
 *                      provider URL and its own ?options
 *   lcm://<provider>#auth_hmac=<keyfile>   the same with the earlier tag, crypto_auth
 *                      (HMAC-SHA-512-256) truncated to 16 bytes (10x the cost; make bench)
 *   socketcan://<if>   raw AF_CAN socket on interface <if> (e.g. socketcan://vcan0), filtered to
 *                      the frame ids of the peer, error frames enabled, SO_TIMESTAMPNS stamps;
 *                      frames protected with E2E Profile 2 (msgs/e2e.h says why)
 *   socketcan://<if>?e2e=1   the same with E2E Profile 1 (CRC-8 SAE J1850); both ends must agree
 *   socketcan://<if>[?e2e=..]#auth=<keyfile>, slcan://...#auth=<keyfile>   every message
 *                      authenticated, as on LCM (the same key file rules, msgs/link/link_auth.h):
 *                      every count, 2 joints too, travels in the authenticated CAN FD frames
 *                      CMD_A<n> / STATE_A<n> (msgs/can_fd_codec.h: a 48-bit SipHash-2-4 tag
 *                      over id, data and the freshness value); a bus without CAN FD is refused
 *                      at open with one line
 *   slcan://tcp:HOST:PORT  the socketcan:// frames, same E2E, as SLCAN lines (msgs/slcan.h) over a
 *                      TCP connection (e.g. QEMU's -serial tcp:HOST:PORT,server; HOST a numeric
 *                      IPv4 or IPv6 address, [v6] too, or localhost); connect attempts
 *                      are repeated every 50 ms for wait_s (default 10 s) while the peer is not
 *                      listening yet
 *   slcan://unix:PATH  the same over a Unix stream socket
 *   slcan://DEVICE     the same over a serial device or pty (DEVICE is its path, e.g.
 *                      slcan:///dev/ttyACM0), set to raw mode; the line speed is left as it is
 *                      unless baud= sets it
 *   options of slcan:// after '?', joined by '&': e2e=1|2 (as socketcan://), listen=1 (tcp:, unix:
 *                      listen and accept one peer within wait_s instead of connecting: the side a
 *                      board or QEMU plays), wait_s=N (0..3600), baud=B (DEVICE only: one of
 *                      9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 921600, 1000000,
 *                      1500000, 2000000, 3000000, 4000000; a count whose lines per period do not
 *                      fit that line at 1 kHz, slcan_period_chars x 10 bits, is refused at open
 *                      with one line naming the rate it needs)
 *                      On open the adapter set-up "C\r", "S8\r" (1 Mbit/s), "O\r" is sent; the
 *                      peer's answers ('\r', '\a') and any command lines are read and ignored.
 *                      Lines go out whole (a write waits up to 100 ms for room, then counts a send
 *                      error); a receive stamps a frame with CLOCK_MONOTONIC right after the read
 *                      that brought its '\r'. When the peer closes the stream, receives time out
 *                      as on a silent bus (the callers' watchdogs see it) and sends fail.
 *   canopen+socketcan://IFNAME[?nodes=A,B&rated_nm=R&hb_timeout_ms=T]
 *   canopen+slcan://tcp:HOST:PORT|unix:PATH|DEVICE[?nodes=A,B&rated_nm=R&hb_timeout_ms=T&
 *                      listen=1&wait_s=N]
 *                      CiA 402 drives in cyclic synchronous torque mode, node A joint 0 and
 *                      node B joint 1 (default 1,2), over the frames of socketcan:// (every
 *                      standard data frame received) or slcan:// (its options), with the
 *                      CANopen profile's frames (docs/canopen.md) instead of the bench's codec
 *                      and E2E.
 *                      Controller's role: the CANopen master (msgs/canopen/co_master.h). Its
 *                      start-up (NMT reset, boot-up of both, SDO configuration, NMT start, the
 *                      enable sequence, SYNC every 1 ms) runs inside the first receives, bounded
 *                      by the master's timeouts (boot-up 2 s, each SDO 0.5 s, enable 1 s); a
 *                      failure prints one line "canopen: start-up failed: ..." on stderr and the
 *                      receive returns link_error. A send before it ended is link_error. A send
 *                      writes each drive's target torque (mode torque: u x 10^6 / 0x6076
 *                      thousandths, rounded, limited to +-32767 and counted in saturated; mode
 *                      off 0; another mode 0, counted), a fault reset when the command has
 *                      WIRE_CMD_FLAG_CLEAR_FAULT, then the RPDOs and the SYNC. A receive returns
 *                      one state per SYNC once every drive's two TPDOs are in: seq the SYNC's
 *                      number since the start-up (1, 2, ...: in lockstep the plant's period, as
 *                      its plant.csv rows count them), cmd_seq the SYNC's command, t_cmd_rx_ns the SYNC's send, t_send_ns
 *                      the last TPDO's arrival, enc_incr_counts 0x6064, enc_gray the Gray word of
 *                      0x60E4 sub 1 (the joint's absolute count), status WIRE_STATE_FAULT while a
 *                      drive's fault is latched; force and wheel words 0. stats.drive_faults
 *                      counts the master's fault events. rated_nm=R: 0x6076 in N m (default 200:
 *                      0.2 N m steps up to +-6553.4 N m), hb_timeout_ms=T: the heartbeat watch both
 *                      ways, the master's of the drives and the drives' of the master (0x1016;
 *                      default 50 ms; 11..65535); both the master's options only. Close sends
 *                      NMT pre-operational to both.
 *                      Plant's role (host_sim serve): the drives (msgs/canopen/co_drive.h). A receive
 *                      returns a command at each SYNC every drive takes as a cycle: per joint
 *                      torque (mode 2, u = 0x6071 limited to 0x6072 x 0x6076, N m) while its
 *                      drive is NMT operational, operation enabled and in CST, else off; flags
 *                      CLEAR_FAULT after a drive's fault reset; seq counts the cycles from 0,
 *                      t_send_ns is the SYNC's arrival (a SYNC one drive refuses, by its length
 *                      or counter, is no command; a drive that took it counted it as a cycle,
 *                      so both drives should have the same 0x1005 and 0x1019). A send gives the
 *                      drives the state's motor-side incremental counts (0x6064) and their change
 *                      per period x 1000 (0x606C, counts/s), and sends the TPDOs the last SYNC
 *                      made due. Frames of the drives that have no answer to wait for
 *                      (heartbeat, EMCY, SDO) go out at once; the drives' clocks tick while a
 *                      receive waits (at least every 1 ms). A send also gives each drive the
 *                      Gray word of enc_gray decoded as 0x60E4 sub 1. Status and timing are not
 *                      sent; no fault injection.
 * Channels (LCM) and frames (CAN): docs/wire.md.
 *
 * Roles: the controller sends commands (and status/timing) and receives states; the plant sends
 * states (and status) and receives commands. Calling the other role's function returns
 * link_error with no effect.
 *
 * Receiving: every message (or every CAN frame) is checked end to end (msgs/e2e.h). Messages
 * classified wrong_crc, repeated or wrong_sequence are dropped and counted; the receive call keeps
 * waiting for a usable one until the timeout. A build with -DLINK_NO_LCM has SocketCAN only (no
 * glib/liblcm needed, e.g. for a static binary in the CAN test VM).
 *
 * Backends: link.c holds a table of backends (one operations table each, msgs/link/link_impl.h),
 * looks the URL scheme up in it and dispatches every call below through the chosen one. What
 * differs between transports is asked through link_transport, link_seq_from_sender and
 * link_unit_is_frame, never from the fields of link_t. A new transport is one new file plus its
 * line in that table and its extern in link_impl.h (link_impl.h says how).
 */
#ifndef MSGS_LINK_LINK_H
#define MSGS_LINK_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "msgs/e2e.h"
#include "msgs/link/link_inject.h"
#include "msgs/wire.h"

#define LINK_DEFAULT_LCM_URL "udpm://239.255.76.67:7667?ttl=0"
#define LINK_CHANNEL_CMD "ROBOT_CMD"
#define LINK_CHANNEL_STATE "ROBOT_STATE"
#define LINK_CHANNEL_STATUS "ROBOT_STATUS"
#define LINK_CHANNEL_TIMING "ROBOT_TIMING"

typedef enum { link_role_controller = 0, link_role_plant = 1 } link_role_t;

typedef enum {
    link_ok = 0,       /**< sent, or a usable message received */
    link_timeout = 1,  /**< nothing usable within the timeout */
    link_error = -1    /**< OS or transport failure, wrong role, or link not open */
} link_result_t;

/** What came with a received message. */
typedef struct {
    uint64_t rx_ns;      /**< CLOCK_MONOTONIC when it arrived (socketcan: kernel stamp of the last
                              frame; slcan: the read that brought the last frame's '\r') */
    e2e_status_t e2e;    /**< ok, ok_some_lost or initial (the worst of its frames on CAN) */
    uint32_t rejected;   /**< messages/frames dropped by E2E while waiting for this one */
} link_rx_info_t;

/** Counters since link_open; never cleared (wrap at 2^32). */
typedef struct {
    uint32_t sent;                      /**< messages sent */
    uint32_t send_errors;               /**< sends that failed */
    uint32_t received;                  /**< usable messages returned */
    uint32_t rejected;                  /**< messages (LCM) or frames (CAN) dropped by E2E */
    uint32_t e2e[E2E_STATUS_COUNT];     /**< per E2E status: per message (LCM) / frame (CAN) */
    uint32_t incomplete;                /**< CAN: partial messages discarded */
    uint32_t bus_errors;                /**< CAN: error frames received */
    uint32_t saturated;                 /**< CAN: values saturated by the codec on send */
    uint32_t rx_errors;                 /**< socketcan: socket errors a receive call survived:
                                             ENETDOWN (the interface went down; the call keeps
                                             waiting). slcan: lines dropped: malformed (msgs/slcan.h
                                             too_long + bad_char + bad_hex + bad_len + unknown +
                                             ext_or_rtr) and, on a two-joint link, CAN FD lines */
    uint32_t undecodable;               /**< LCM: messages on the role's channel that are not its
                                             type (no fingerprint of it) or do not decode; never
                                             delivered, not in rejected or e2e */
    uint32_t wrong_length;              /**< LCM: messages with the type's fingerprint whose length
                                             is not the type's (truncated, or trailing bytes);
                                             never delivered, not in rejected or e2e */
    uint32_t stale_seq;                 /**< LCM: messages whose seq was outside the freshness
                                             window (msgs/seq_guard.h: old, or a jump not yet
                                             confirmed); also in e2e wrong_sequence */
    uint32_t interleaved;               /**< LCM: of stale_seq, messages continuing another
                                             ordered stream (msgs/seq_guard.h): a second sender */
    uint32_t bad_mac;                   /**< with #auth= (LCM, socketcan://, slcan://): messages
                                             (LCM) or frames (CAN FD) of the role's kind with a
                                             missing or wrong MAC, and on CAN the frames of its own
                                             kind another node sent with a wrong MAC; never
                                             delivered, not in e2e or rejected */
    uint32_t foreign_cmds;              /**< controller: commands on its own command channel (LCM)
                                             or ids (CAN) that it did not send: a second master */
    uint32_t foreign_states;            /**< plant: states on its own state channel (LCM) or ids
                                             (CAN) that it did not send: a second plant (its echo
                                             check; LCM as foreign_cmds: (seq, CRC) sent within
                                             the echo window) */
    uint32_t conflicting_states;        /**< controller: well-formed states repeating the seq of
                                             a recent usable one (LCM) or the E2E counter of the
                                             last usable frame of an id (CAN) with other content:
                                             two senders. The same content again (a duplicate, a
                                             lockstep re-send with a new stamp and counter) is not
                                             one. Also in rejected */
    uint32_t wrong_joints;              /**< well-formed messages (valid CRC) of the role's kind
                                             that carry another joint count than the link's
                                             (link_open_joints): never delivered, not in
                                             rejected or e2e (LCM: n_joints field; CAN FD: a
                                             frame id of another count) */
    uint32_t drive_faults;              /**< controller over canopen+: fault events of the drives
                                             (msgs/canopen/co_master.h: a statusword fault, an
                                             EMCY, a lost heartbeat, a drive that left NMT
                                             operational); the controller latches on its growth */
} link_stats_t;

/** A backend's operations table (internal: msgs/link/link_impl.h). */
typedef struct link_ops_s link_ops_t;

/** Caller-owned link; the fields are internal: read them only through the functions below. */
typedef struct {
    const link_ops_t *ops; /* the backend, NULL: not open */
    link_role_t role;
    uint8_t n_joints;    /* joints per message, fixed at open (link_open_joints) */
    void *impl;          /* backend state, allocated by link_open */
    link_stats_t stats;
    link_inject_t *inject; /* caller-owned send-side injector (link_set_inject), NULL: none */
    uint8_t auth_open;   /* during a frame backend's open: 1 the URL had "#auth=" */
} link_t;

/**
 * Open a link. Returns 0, or -1 with a one-line reason in err (always NUL-terminated when
 * err_len > 0): unknown URL scheme ("link: unknown URL scheme in 'URL' (use lcm://PROVIDER,
 * socketcan://IFNAME or slcan://tcp:HOST:PORT|unix:PATH|DEVICE)", naming the schemes of this
 * build), a malformed slcan:// URL or an slcan:// peer not reached within wait_s ("slcan: ..."), an lcm:// URL in a -DLINK_NO_LCM
 * build ("link: URL: this build has no LCM (built with -DLINK_NO_LCM)"), no CAN support in the
 * kernel ("socketcan: this kernel has no CAN support (AF_CAN: Address family not supported)"),
 * missing CAN interface, unknown LCM provider scheme (checked before liblcm sees it, so liblcm
 * prints nothing), LCM provider failure (liblcm may print its own lines first, e.g. tcpq); for
 * udpm without a multicast route the reason names the two commands
 * `ip link set lo multicast on` and `ip route add 224.0.0.0/4 dev lo`.
 * The caller prints err and exits 2.
 */
int link_open(link_t *self, const char *url, link_role_t role, char *err, size_t err_len);

/**
 * link_open for n_joints joints per command and state (link_open is this with WIRE_N_JOINTS):
 * the joint count is part of the contract, fixed for the link's life. n_joints outside
 * 1..WIRE_MAX_JOINTS is refused ("link: N joints: want 1..4 joints per message"). What each
 * transport carries
 * (docs/wire.md "Joint count"):
 *   lcm://        any count: 2 as robot.joint_cmd_t / joint_state_t (unchanged), others as
 *                 robot.joint_cmd_n_t / joint_state_n_t on the same channels;
 *   socketcan://  2 as the classic frames of msgs/robot.dbc, others as one CAN FD frame per
 *                 message (msgs/robot_fd.dbc, msgs/can_fd_codec.h); an interface without CAN FD
 *                 (MTU not CANFD_MTU) is refused with one line naming the classic bus load;
 *   slcan://      2 as the classic frames in 't' lines (unchanged), others as one CAN FD frame
 *                 per message in a 'b' line (msgs/slcan.h); a baud= line too slow for the count
 *                 is refused with one line;
 *   canopen+...   2 only (two drives).
 * Sends of a message whose n_joints differs from the link's return link_error (counted in
 * send_errors, nothing sent); received messages of another count are dropped and counted in
 * stats.wrong_joints. Every message received carries n_joints = the link's count, and the joint
 * entries from n_joints on are 0.
 */
int link_open_joints(link_t *self, const char *url, link_role_t role, unsigned n_joints, char *err,
                     size_t err_len);

/** The joint count of an open link (0 when not open). */
unsigned link_n_joints(const link_t *self);

/** Controller: send one command (classic CAN: 2 frames; CAN FD: 1). */
link_result_t link_send_cmd(link_t *self, const wire_cmd_t *cmd);
/** Plant: send one state (classic CAN: 4 frames; CAN FD: 1). */
link_result_t link_send_state(link_t *self, const wire_state_t *state);
/** Either role: heartbeat (LCM only; over CAN it is counted as sent and not transmitted). */
link_result_t link_send_status(link_t *self, const wire_status_t *status);
/** Controller: timing record (LCM only; over CAN as link_send_status). */
link_result_t link_send_timing(link_t *self, const wire_timing_t *timing);

/**
 * Plant: wait up to timeout_us (< 0: forever, 0: poll) for a usable command. info may be NULL.
 * Returns link_ok (msg and info filled), link_timeout, or link_error.
 */
link_result_t link_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info);
/** Controller: the same for states. */
link_result_t link_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us,
                              link_rx_info_t *info);

/**
 * Route every message of this role sent from now on through the injector inj
 * (msgs/link/link_inject.h; caller-owned, must outlive the link; NULL detaches): the plant's
 * states, the controller's commands (status and timing never). LCM: one unit per message; CAN:
 * one unit per frame (classic: a state 4, a command 2; CAN FD: 1). Returns 0, or -1 (nothing attached) if the link is
 * not open, takes no injector (link_takes_inject) or inj uses a CAN-only kind on an LCM link. Send errors still count in
 * stats.send_errors.
 */
int link_set_inject(link_t *self, link_inject_t *inj);

/** Send a unit the injector still holds (a reorder or delay at the end of a run). 0 or -1. */
int link_flush_inject(link_t *self);

/** The counters (valid until link_close). */
const link_stats_t *link_get_stats(const link_t *self);

/** The transport of an open link: "lcm", "can" (socketcan://), "slcan" or "canopen"; "none" when
 *  not open. */
const char *link_transport(const link_t *self);

/**
 * 1 when a received wire_state_t.seq is the sender's period index (LCM carries it whole), 0 when
 * the receiving link numbers the states itself (CAN has no room for it); 0 when not open. Selects
 * the controller's freshness rule (firmware/port/linux/state_fresh.h).
 */
int link_seq_from_sender(const link_t *self);

/** 1 when the link's sends can go through a fault injector (link_set_inject), 0 when not (the
 *  canopen+ links) or not open. On CAN FD links (a count other than 2, or #auth=) the unit is the
 *  message's one FD frame. */
int link_takes_inject(const link_t *self);

/** 1 when the link's states carry the camera's image (wire_state_t.img: lcm:// of a count other
 *  than 2), 0 when not (the CAN and SLCAN frames have no room for it: link_send_state refuses a
 *  state with points) or not open. A plant with a camera asks before its first period. */
int link_carries_images(const link_t *self);

/**
 * 1 when the fault injector's unit is a CAN frame (socketcan://, slcan://; the CAN-only kinds are
 * allowed),
 * 0 when it is a whole message (LCM) or the link is not open. The `can` argument of
 * link_inject_write_json.
 */
int link_unit_is_frame(const link_t *self);

/** Close and free; safe on a link that failed to open or is already closed. */
void link_close(link_t *self);

/** CLOCK_MONOTONIC now, ns (the time base of every stamp on the wire). */
uint64_t link_now_ns(void);

#endif /* MSGS_LINK_LINK_H */
