/*
 * msgs/can_fd_codec.h - wire_cmd_t / wire_state_t of 1, 3 or 4 joints <-> one CAN FD frame each,
 * with E2E protection as on the classic frames (msgs/can_codec.h: Profile 2 by default, the data
 * id the low byte of the frame id), plus the bus-load arithmetic of both frame formats.
 *
 * Pure C99: no heap, no stdio, no OS, no mutable globals; cross-compiles for the firmware.
 * The layouts, ids and scaling are those of msgs/robot_fd.dbc (written by `robot-bench fd-dbc`,
 * the single source of truth); the bit packing is the cantools-generated robot_fd.c. The layout of
 * n joints is the first bytes of the layout of WIRE_MAX_JOINTS joints (tests/py/test_fd_dbc.py), so
 * every count is packed with the 4-joint message's generated code and sent as its first
 * can_fd_state_len(n) / can_fd_cmd_len(n) bytes. Two joints travel in the classic frames of
 * msgs/robot.dbc (can_codec.h), never here.
 *
 *   CMD_N<n>   id 0xC0 + n  controller -> plant  seq 32 bits, 16 bits of the send stamp (us),
 *                                                flags, per joint mode and u (int24, 0.001)
 *   STATE_N<n> id 0xD0 + n  plant -> controller  cmd_seq low 16, send stamp (16 bits, us), plant
 *                                                delay (us, saturated), status 8 bits, wheel and
 *                                                force words, per joint Gray word and incremental
 *                                                counts mod 2^16
 * The narrow fields cost what they cost on the classic frames (can_codec.h, docs/wire.md): the
 * receiver extends the stamps, cmd_seq and the counts the same way and numbers the states it
 * receives. A frame whose id is the other direction's, or this direction's for another joint
 * count, is told apart (can_codec_not_ours, can_codec_other_count): the count is part of the id.
 *
 * Authenticated frames (CAN_FD_TAG_LEN, can_fd_mac_t; docs/wire.md "Authentication (CAN FD)"), as
 * AUTOSAR SecOC secures a PDU: CMD_A<n> (id 0xE0 + n) and STATE_A<n> (0xF0 + n) for every count
 * 1..4, two joints included, carry the signals of the unauthenticated frame (the first bytes of
 * the 4-joint layout), zeros up to the MAC, and in their last CAN_FD_TAG_LEN bytes the MAC
 * truncated: the first CAN_FD_TAG_LEN bytes of the 64-bit MAC of
 *     id (2 bytes, little-endian) | len (1 byte) | data[0 .. len - CAN_FD_TAG_LEN) | FV (4 bytes LE)
 * The freshness value FV is 32 bits: a command's seq (carried whole); a state's cmd_seq, of which
 * the frame carries the low 16 bits and which the receiver extends against its own full counter
 * (the seq of its last command: can_fd_state_rx_set_cmd_seq_ref) as SecOC extends a truncated
 * freshness value, so a state recorded more than 32768 commands ago fails the MAC. The E2E CRC
 * covers bytes 1 .. len - CAN_FD_TAG_LEN - 1 and is computed before the MAC, so the MAC covers
 * it. The receiver checks length, MAC (constant time), then E2E: a frame with a wrong or missing
 * MAC (an unauthenticated frame of its kind) is can_codec_bad_mac, counted in bad_mac and touches
 * no E2E or extension state. The codec holds no key and no cryptography: the MAC is the caller's
 * function (the link layer's is SipHash-2-4 from libsodium, msgs/link/link_auth.h).
 *
 * The camera's image (wire_state_t.img, docs/camera.md): a state with points (img.n_points > 0)
 * of 1, 3 or 4 joints travels in the camera variant of its frame, STATE_V<n> (id 0xD8 + n; with
 * authentication STATE_AV<n>, 0xF8 + n): the header of STATE_N<n> (bytes 0..16), the image
 * (bytes 17..38: n_points 3 bits, a 2-bit status per point, the frame number 32 bits, then per
 * point X, Y in Q1.15, CAN_FD_XY_LSB = 2^-15, rounded to nearest, ties away from zero: the round
 * trip is within half an LSB, 1.53e-5), then the joints from byte 39. Its E2E data id is its own
 * id; its counter is the state sender's one counter, so a receiver takes both frames of its count
 * as one sequence. A state without points travels in STATE_N<n> / STATE_A<n> byte for byte as
 * before. A point the frame cannot carry as it is travels as outside with 0 in its place, never as
 * a number: a coordinate outside [-1, 1) (45 degrees off the optical axis) or not finite (counted
 * in err.saturated), a status beyond WIRE_PT_STATUS_MAX (err.bad_field); more than
 * WIRE_MAX_POINTS points send the first WIRE_MAX_POINTS (err.bad_field). A received frame whose
 * image no sender of ours sends (n_points above WIRE_MAX_POINTS, a status 3, a status or a
 * coordinate beyond n_points, a coordinate on a point not imaged) is refused (can_codec_rejected,
 * counted in err.bad_field and err.rejected) after its E2E check.
 *
 * Second sender: a receiver keeps its last usable frame; a frame repeating that E2E counter with
 * other bytes is counted in conflicts (two senders, as e2e_check does on the classic frames), the
 * same bytes again stay a plain repeat.
 *
 * The CRC-8H2F of Profile 2 detects every 1-bit and every odd-weight error of any frame and every
 * 2-bit error within 127 bits, i.e. frames of up to 15 bytes (CMD_N1); the longer FD frames lose
 * the all-2-bit guarantee of the classic ones (docs/wire.md "Joint count"). On a physical CAN FD
 * bus the frame's own CRC-17/21 stands in front.
 */
#ifndef MSGS_CAN_FD_CODEC_H
#define MSGS_CAN_FD_CODEC_H

#include <stdint.h>

#include "msgs/can_codec.h"
#include "msgs/e2e.h"
#include "msgs/wire.h"

#define CAN_FD_MAX_LEN 64u /**< largest CAN FD data field, bytes */

/** Bytes of the truncated MAC at the end of an authenticated frame: 48 bits (docs/wire.md gives
 *  the forgery odds and why this length). */
#define CAN_FD_TAG_LEN 6u
/** Bytes of the full MAC a can_fd_mac_t computes. */
#define CAN_FD_MAC_LEN 8u

/** A normalized image coordinate's LSB in the camera frames: 2^-15 (Q1.15). */
#define CAN_FD_XY_LSB (1.0f / 32768.0f)

/** Data phase and arbitration bit rates the bus load is computed for, bit/s. */
#define CAN_FD_NOMINAL_BPS 1000000u
#define CAN_FD_DATA_BPS 5000000u

/** One CAN FD data frame (standard 11-bit id, bit rate switch). */
typedef struct {
    uint32_t id;                   /**< 11-bit identifier */
    uint8_t len;                   /**< data length: a CAN FD length (0..8, 12, ..., 64) */
    uint8_t data[CAN_FD_MAX_LEN];
} can_fd_frame_t;

/** The MAC of authenticated frames, caller-owned (it must outlive the codec instances using it):
 *  mac64 writes the CAN_FD_MAC_LEN-byte MAC of msg[0..n) under key to out; it cannot fail. */
typedef struct {
    void (*mac64)(const void *key, const uint8_t *msg, size_t n, uint8_t out[CAN_FD_MAC_LEN]);
    const void *key;
} can_fd_mac_t;

/** A sender of one direction (commands or states) for one joint count. */
typedef struct {
    e2e_tx_t e2e;
    can_codec_err_t err;
    uint8_t n_joints;
    const can_fd_mac_t *mac;      /**< NULL: unauthenticated frames */
} can_fd_tx_t;

/** A receiver of one direction for one joint count. Fields other than e2e and err internal. */
typedef struct {
    e2e_rx_t e2e;
    can_codec_err_t err;
    uint32_t other_count;         /**< well-formed frames (valid CRC) of another joint count */
    uint32_t bad_mac;             /**< authenticated: frames of its kind and count with a wrong
                                       MAC, or without one (an unauthenticated frame) */
    uint32_t conflicts;           /**< frames repeating the last usable frame's counter with
                                       other bytes (a second sender); in e2e.count[repeated] too */
    const can_fd_mac_t *mac;      /* NULL: unauthenticated frames */
    uint8_t state;                /* 1: a state receiver, 0: commands */
    uint8_t n_joints;
    uint8_t have_last;
    uint8_t have_seq_ref;
    uint32_t last_cmd_seq;
    int32_t last_incr[WIRE_MAX_JOINTS];
    int32_t last_wheel[WIRE_N_JOINTS];
    uint32_t n_states;
    uint8_t have_last_frame;
    uint8_t last_len;
    uint8_t last_data[CAN_FD_MAX_LEN]; /* the last usable frame (the conflict check) */
} can_fd_rx_t;

/** 1 when n joints travel in CAN FD frames (1, 3, 4), else 0 (2: the classic frames). */
int can_fd_carries(unsigned n_joints);

/** Frame ids and lengths of n joints (0 when can_fd_carries(n) is 0). */
uint32_t can_fd_cmd_id(unsigned n_joints);
uint32_t can_fd_state_id(unsigned n_joints);
unsigned can_fd_cmd_len(unsigned n_joints);
unsigned can_fd_state_len(unsigned n_joints);

/** The camera variant of the state of n joints (1, 3, 4; else 0), auth 0 STATE_V<n> or 1
 *  STATE_AV<n>: its id and length. */
uint32_t can_fd_image_state_id(unsigned n_joints, int auth);
unsigned can_fd_image_state_len(unsigned n_joints, int auth);
/** 1 when id is a camera state frame's (STATE_V<n>, STATE_AV<n>), else 0. */
int can_fd_is_image_state(uint32_t id);

/** The joint count of a CAN FD command / state frame id (a state's: with the camera's image or
 *  without), 0 if id is none of them. */
unsigned can_fd_cmd_count_of(uint32_t id);
unsigned can_fd_state_count_of(uint32_t id);

/** Ids and lengths of the authenticated frames of n joints, 1..WIRE_MAX_JOINTS (else 0). */
uint32_t can_fd_auth_cmd_id(unsigned n_joints);
uint32_t can_fd_auth_state_id(unsigned n_joints);
unsigned can_fd_auth_cmd_len(unsigned n_joints);
unsigned can_fd_auth_state_len(unsigned n_joints);
/** The joint count of an authenticated command / state frame id (STATE_AV<n> too), 0 if id is
 *  none of them. */
unsigned can_fd_auth_cmd_count_of(uint32_t id);
unsigned can_fd_auth_state_count_of(uint32_t id);

/** Sender and receiver inits: 0, or -1 for a count not carried in FD frames or an unknown
 *  profile or max delta (as can_codec's inits; the struct is then unusable). */
int can_fd_cmd_tx_init(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile);
int can_fd_state_tx_init(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile);
int can_fd_cmd_rx_init(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                       uint8_t max_delta_counter);
int can_fd_state_rx_init(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                         uint8_t max_delta_counter);
/** The same for authenticated frames (mac non-NULL; every count 1..WIRE_MAX_JOINTS, 2 too): the
 *  instance then sends / takes only the CMD_A / STATE_A frames. mac NULL: as the inits above. */
int can_fd_cmd_tx_init_auth(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile,
                            const can_fd_mac_t *mac);
int can_fd_state_tx_init_auth(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile,
                              const can_fd_mac_t *mac);
int can_fd_cmd_rx_init_auth(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                            uint8_t max_delta_counter, const can_fd_mac_t *mac);
int can_fd_state_rx_init_auth(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                              uint8_t max_delta_counter, const can_fd_mac_t *mac);

/**
 * 1 when f is an authenticated frame (CMD_A / STATE_A of any count, its length) whose MAC is
 * mac's for its freshness value: a command's seq from the frame, a state's cmd_seq extended
 * against seq_ref (the receiver's full counter: the controller's last command seq; the plant's
 * last command received). Else 0. Constant time in the MAC bytes. For the frames a node hears
 * of its own kind (another sender's, link_frames.c): only a genuinely tagged one is a second
 * sender.
 */
int can_fd_tag_ok(const can_fd_mac_t *mac, const can_fd_frame_t *f, uint32_t seq_ref);

/** 1 when f's E2E CRC (profile, data id = f->id's low byte) is valid for one of our CAN FD ids
 *  at its length (authenticated: over the bytes before the MAC), else 0 (the fault injector's
 *  "undetectable" count). */
int can_fd_frame_crc_ok(e2e_profile_t profile, const can_fd_frame_t *f);

/** Encode the first n_joints joints of cmd (the sender's count) into one frame; cannot fail, the
 *  value checks of can_codec_cmd_encode (saturation, bad fields) apply and count in err. */
void can_fd_cmd_encode(can_fd_tx_t *self, const wire_cmd_t *cmd, can_fd_frame_t *out);
/** The same for a state (seq is not sent, as on the classic frames). */
void can_fd_state_encode(can_fd_tx_t *self, const wire_state_t *state, can_fd_frame_t *out);

/**
 * Feed one received frame. can_codec_complete: *out holds the message with n_joints = the
 * receiver's count and the entries from there on 0, *status (non-NULL) its E2E status;
 * can_codec_rejected: E2E or length failed, *status says which (wrong_crc for a length); a
 * frame repeating the last usable counter with other bytes also counts in conflicts;
 * can_codec_bad_mac (authenticated receiver): a frame of its kind and count with a wrong MAC, or
 * an unauthenticated frame of its kind (any count), counted in bad_mac, no E2E state touched; a
 * command's mode above 3 (its field has 8 bits; no sender sends one) is delivered as off and
 * counted in err.bad_field;
 * can_codec_other_count: the id is this direction's for another joint count and its CRC is valid
 * (counted in other_count, no E2E state touched); can_codec_not_ours: anything else.
 */
can_codec_result_t can_fd_cmd_put(can_fd_rx_t *self, const can_fd_frame_t *frame, uint64_t rx_ns,
                                  wire_cmd_t *out, e2e_status_t *status);
can_codec_result_t can_fd_state_put(can_fd_rx_t *self, const can_fd_frame_t *frame, uint64_t rx_ns,
                                    wire_state_t *out, e2e_status_t *status);

/** As can_codec_state_rx_set_cmd_seq_ref. */
void can_fd_state_rx_set_cmd_seq_ref(can_fd_rx_t *self, uint32_t cmd_seq_ref);

/**
 * Bus time of one frame with an 11-bit id, in ns: classic CAN at CAN_FD_NOMINAL_BPS (dlc 0..8),
 * or CAN FD with bit rate switch, CAN_FD_NOMINAL_BPS arbitration and CAN_FD_DATA_BPS data phase
 * (len a CAN FD length). worst 0: no stuff bits; 1: worst-case dynamic bit stuffing (docs/wire.md
 * "Joint count" gives the bit counts). Interframe space included.
 */
uint32_t can_classic_frame_ns(unsigned dlc, int worst);
uint32_t can_fd_frame_ns(unsigned len, int worst);

/** Bus time of one period's messages for n joints, ns: classic CAN (the two-joint frames of
 *  robot.dbc for 2, and for another n what classic frames of this design would need: a CMD and an
 *  ENC frame per joint and the two AUX frames) or CAN FD (one frame per message; for 2 the
 *  classic frames, which is what 2 joints send). */
uint32_t can_classic_period_ns(unsigned n_joints, int worst);
uint32_t can_fd_period_ns(unsigned n_joints, int worst);
/** The same for the authenticated frames (CMD_A + STATE_A of n joints, 1..WIRE_MAX_JOINTS). */
uint32_t can_fd_auth_period_ns(unsigned n_joints, int worst);
/** The same with the camera's image: CMD_N + STATE_V (auth 0) or CMD_A + STATE_AV (auth 1) of
 *  n joints (1, 3, 4). */
uint32_t can_fd_image_period_ns(unsigned n_joints, int auth, int worst);

#endif /* MSGS_CAN_FD_CODEC_H */
