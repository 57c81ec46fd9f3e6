/*
 * msgs/can_codec.h - wire_cmd_t / wire_state_t <-> classic CAN frames, with E2E protection
 * (AUTOSAR Profile 2 by default, Profile 1 selectable: msgs/e2e.h says why).
 *
 * Pure C99: no heap, no stdio, no OS, no mutable globals; cross-compiles for the firmware.
 * The frame layouts, ids, scaling and units are those of msgs/robot.dbc (the single source of
 * truth); the bit packing is the cantools-generated robot.c. docs/wire.md explains the design.
 *
 * Frame id = node_id << 5 | cmd_id (ODrive style, 11-bit ids). Node 1 = joint 0, node 2 = joint 1.
 *   cmd_id 0x01 CMD  controller -> plant  one per joint: mode, flags, seq (16 bit), u (int24,
 *                                          0.001 units), 8 bits of the 16-bit send stamp (us)
 *   cmd_id 0x09 ENC  plant -> controller  one per joint: cmd_seq (16 bit), Gray word, incremental
 *                                          counts mod 2^16, 4 status bits
 *   cmd_id 0x0A AUX  plant -> controller  one per joint: wheel counts mod 2^16, force (x on joint
 *                                          0, y on joint 1), a 16-bit us stamp, 4 bits of cmd_seq
 * So one command is 2 frames and one state 4 frames: 6 frames per 1 ms period (docs/wire.md has
 * the bus load). Every frame: byte 0 the E2E CRC, byte 1 bits 0-3 the E2E counter; the data id of
 * each frame is its CAN id. Profile 2 (default): CRC-8H2F over (bytes 1..7, id low byte), counter
 * 0..15. Profile 1: CRC-8 SAE J1850 over (id low byte, id high byte, bytes 1..7), counter 0..14.
 *
 * What the narrow fields cost (the receiver reconstructs the wide ones):
 *   seq, cmd_seq     16 bits, unwrapped to 32 bits against the last value received: exact while
 *                    fewer than 32768 messages are lost in a row.
 *   time stamps      16 bits of microseconds, extended with the receiver's own CLOCK_MONOTONIC
 *                    (same host): exact to 1 us while the one-way delay is below 65.5 ms.
 *                    t_cmd_rx_ns travels as the plant delay t_send - t_cmd_rx (us, saturated).
 *   incremental and  mod 2^16, unwrapped against the previous value: exact while they change by
 *   wheel counts     less than 32768 counts between two states; the first value received is
 *                    taken modulo 2^16 (sign-extended), so absolute offsets are lost: these are
 *                    relative encoders anyway (the absolute position is the Gray word).
 *   status           bits 0..7 only (WIRE_STATE_* uses 5).
 *   state seq        not sent: the receiver numbers the states it assembles from 0.
 *   u                saturated to +-WIRE_U_MAX and rounded to the nearest 0.001 (DBC scale).
 */
#ifndef MSGS_CAN_CODEC_H
#define MSGS_CAN_CODEC_H

#include <stdint.h>

#include "msgs/e2e.h"
#include "msgs/wire.h"

#define CAN_CODEC_NODE_SHIFT 5u
#define CAN_CODEC_ID(node, cmd) ((uint32_t)(((uint32_t)(node) << CAN_CODEC_NODE_SHIFT) | (uint32_t)(cmd)))
#define CAN_CODEC_NODE_JOINT0 1u
#define CAN_CODEC_CMD_CMD 0x01u
#define CAN_CODEC_CMD_ENC 0x09u
#define CAN_CODEC_CMD_AUX 0x0Au
#define CAN_CODEC_DLC 8u

#define CAN_CODEC_CMD_FRAMES 2   /**< frames per wire_cmd_t */
#define CAN_CODEC_STATE_FRAMES 4 /**< frames per wire_state_t */

/** The E2E profile of the CAN frames unless an init_profile call says otherwise. */
#define CAN_CODEC_E2E_DEFAULT e2e_profile_02

/** Largest counter step still accepted as ok_some_lost by default (2 frames lost). */
#define CAN_CODEC_MAX_DELTA_DEFAULT 3u

/** One classic CAN data frame (standard 11-bit id). */
typedef struct {
    uint32_t id;     /**< 11-bit identifier */
    uint8_t dlc;     /**< data length, 0..8 (our frames: 8) */
    uint8_t data[8];
} can_codec_frame_t;

/** Result of feeding one frame to a receiver. */
typedef enum {
    can_codec_incomplete = 0, /**< frame accepted, message not complete yet */
    can_codec_complete = 1,   /**< frame accepted and a message was written to *out */
    can_codec_rejected = 2,   /**< E2E check failed (status says why) or bad dlc; frame dropped */
    can_codec_not_ours = 3,   /**< id is not one this receiver decodes; nothing changed */
    can_codec_other_count = 4, /**< CAN FD (msgs/can_fd_codec.h): a well-formed frame of this
                                   direction for another joint count; nothing changed */
    can_codec_bad_mac = 5      /**< CAN FD, authenticated receiver: a frame of its kind with a
                                   wrong or missing MAC; counted in bad_mac, nothing else changed */
} can_codec_result_t;

/** Error / event counters of a codec instance (never cleared; wrap at 2^32). */
typedef struct {
    uint32_t saturated;   /**< tx: u values clipped to +-WIRE_U_MAX (or NaN sent as 0) */
    uint32_t bad_field;   /**< tx: a mode > 3 sent as off, or flags/status bits dropped */
    uint32_t incomplete;  /**< rx: partial messages discarded because a newer one started */
    uint32_t complete;    /**< rx: messages assembled */
    uint32_t rejected;    /**< rx: frames rejected (E2E or dlc) */
} can_codec_err_t;

/** Command sender (controller side). */
typedef struct {
    e2e_tx_t e2e[CAN_CODEC_CMD_FRAMES];
    can_codec_err_t err;
} can_codec_cmd_tx_t;

/** Command receiver (plant side). Fields other than e2e and err are internal. */
typedef struct {
    e2e_rx_t e2e[CAN_CODEC_CMD_FRAMES];
    can_codec_err_t err;
    uint8_t have;                         /* frames of the pending command (bit per joint) */
    uint16_t seq16;
    uint8_t mode[WIRE_N_JOINTS];
    uint8_t flags[WIRE_N_JOINTS];
    int32_t u_raw[WIRE_N_JOINTS];
    uint8_t t_part[WIRE_N_JOINTS];
    uint8_t worst;                        /* worst e2e status rank within the pending set */
    uint8_t have_last;
    uint32_t last_seq;
} can_codec_cmd_rx_t;

/** State sender (plant side). */
typedef struct {
    e2e_tx_t e2e[CAN_CODEC_STATE_FRAMES]; /* ENC0, ENC1, AUX0, AUX1 */
    can_codec_err_t err;
} can_codec_state_tx_t;

/** State receiver (controller side). Fields other than e2e and err are internal. */
typedef struct {
    e2e_rx_t e2e[CAN_CODEC_STATE_FRAMES]; /* ENC0, ENC1, AUX0, AUX1 */
    can_codec_err_t err;
    uint8_t have;                         /* bit k = frame k of the pending state */
    uint8_t key16_valid;
    uint16_t key16;                       /* cmd_seq16 of the pending state (from an ENC frame) */
    uint8_t key4;                         /* its low 4 bits (from any frame) */
    uint8_t status_part[WIRE_N_JOINTS];
    uint16_t gray[WIRE_N_JOINTS];
    int16_t incr[WIRE_N_JOINTS];
    int16_t wheel[WIRE_N_JOINTS];
    int16_t force[WIRE_N_JOINTS];
    uint16_t t_part[WIRE_N_JOINTS];
    uint8_t worst;
    uint8_t have_last;
    uint8_t have_seq_ref;
    uint32_t last_cmd_seq;
    int32_t last_incr[WIRE_N_JOINTS];
    int32_t last_wheel[WIRE_N_JOINTS];
    uint32_t n_states;
} can_codec_state_rx_t;

/**
 * Sender init with CAN_CODEC_E2E_DEFAULT: E2E counters start at 0, error counters at 0. Cannot
 * fail.
 */
void can_codec_cmd_tx_init(can_codec_cmd_tx_t *self);
void can_codec_state_tx_init(can_codec_state_tx_t *self);

/** Sender init with the given E2E profile. Returns 0, or -1 for an unknown profile (Profile 1). */
int can_codec_cmd_tx_init_profile(can_codec_cmd_tx_t *self, e2e_profile_t profile);
int can_codec_state_tx_init_profile(can_codec_state_tx_t *self, e2e_profile_t profile);

/**
 * Receiver init with CAN_CODEC_E2E_DEFAULT and the E2E max delta counter (1..14 for Profile 1,
 * 1..15 for Profile 2; CAN_CODEC_MAX_DELTA_DEFAULT is a sane choice). Returns 0, or -1 if
 * max_delta_counter is out of range (then 1 is used).
 */
int can_codec_cmd_rx_init(can_codec_cmd_rx_t *self, uint8_t max_delta_counter);
int can_codec_state_rx_init(can_codec_state_rx_t *self, uint8_t max_delta_counter);

/** Receiver init with the given profile; -1 also for an unknown profile (then Profile 1). */
int can_codec_cmd_rx_init_profile(can_codec_cmd_rx_t *self, e2e_profile_t profile,
                                  uint8_t max_delta_counter);
int can_codec_state_rx_init_profile(can_codec_state_rx_t *self, e2e_profile_t profile,
                                    uint8_t max_delta_counter);

/**
 * Encode one command into CAN_CODEC_CMD_FRAMES frames (out[j] = JOINTj_CMD), E2E protected.
 * Cannot fail: u is saturated to +-WIRE_U_MAX and rounded to 0.001 (NaN sent as 0), a mode > 3 is
 * sent as off, flags beyond WIRE_CMD_FLAGS_MASK are dropped; each counts in self->err.
 * Cost: 2 frame packs and 2 CRCs over 9 bytes.
 */
void can_codec_cmd_encode(can_codec_cmd_tx_t *self, const wire_cmd_t *cmd,
                          can_codec_frame_t out[CAN_CODEC_CMD_FRAMES]);

/**
 * Encode one state into CAN_CODEC_STATE_FRAMES frames (ENC0, ENC1, AUX0, AUX1), E2E protected.
 * Cannot fail: status bits above 7 are dropped (counted in err.bad_field), the plant delay is
 * saturated to 0..65535 us. state->seq is not sent.
 */
void can_codec_state_encode(can_codec_state_tx_t *self, const wire_state_t *state,
                            can_codec_frame_t out[CAN_CODEC_STATE_FRAMES]);

/**
 * Feed one received frame to a command receiver. rx_ns is the frame's receive time
 * (CLOCK_MONOTONIC ns, e.g. SO_TIMESTAMPNS), used to extend the 16-bit send stamp.
 * On can_codec_complete, *out holds the command (n_joints = WIRE_N_JOINTS, the entries from there
 * on 0) and *status (if non-NULL) the worst E2E status of
 * its frames (ok, initial or ok_some_lost). On can_codec_rejected, *status is the E2E status
 * (wrong_crc, repeated, wrong_sequence). Frames of a command must arrive before any frame of the
 * next one; a partial command is discarded (err.incomplete) when a newer seq arrives.
 */
can_codec_result_t can_codec_cmd_put(can_codec_cmd_rx_t *self, const can_codec_frame_t *frame,
                                     uint64_t rx_ns, wire_cmd_t *out, e2e_status_t *status);

/** Same for the state receiver (4 frames per state, any order within one state). */
can_codec_result_t can_codec_state_put(can_codec_state_rx_t *self, const can_codec_frame_t *frame,
                                       uint64_t rx_ns, wire_state_t *out, e2e_status_t *status);

/**
 * Give the state receiver the reference that its 16-bit cmd_seq is unwrapped against: the
 * controller passes the seq of its last command sent, so states answering a 32-bit seq decode
 * right even when they are the first received. Without a call the reference is the last cmd_seq
 * received (the very first one is taken as its low 16 bits). Cannot fail.
 */
void can_codec_state_rx_set_cmd_seq_ref(can_codec_state_rx_t *self, uint32_t cmd_seq_ref);

/**
 * u -> the raw int24 of the DBC scale (0.001), rounded to nearest (ties away from zero): |u| above
 * WIRE_U_MAX saturated, NaN sent as 0, each counted in err->saturated. The CAN FD frames
 * (can_fd_codec.h) carry u the same way.
 */
int32_t can_codec_u_to_raw(can_codec_err_t *err, float u);

/* The u of a raw signal value: raw x 0.001 (the DBC's scale, checked in can_codec.c) rounded ONCE
 * to the nearest float, as (float)(raw / 1000.0). The generated decoder computes
 * (float)raw * 0.001f in float, two roundings: 8000000 gives 8000.0005 there, one ulp above a
 * rating of 8000 N m, and the plant refused every command at the clamp (Problem 8.13 over CAN).
 * Both codecs (classic and FD) decode u with it. */
float can_codec_raw_to_u(int32_t raw);

/** The low 16 bits of v as a two's-complement int16 (what the frames carry of a count). */
int16_t can_codec_low16(int32_t v);

/** 1 if id is one of the CMD frame ids (what the plant listens to), else 0. */
int can_codec_is_cmd_id(uint32_t id);
/** 1 if id is one of the ENC/AUX frame ids (what the controller listens to), else 0. */
int can_codec_is_state_id(uint32_t id);

/**
 * The latest time t <= ref_ns, on a whole microsecond, whose microsecond count mod 2^16 is
 * stamp_us (0 if that would be before time 0). Exact when ref - t < 65.536 ms.
 */
uint64_t can_codec_extend_us16(uint16_t stamp_us, uint64_t ref_ns);

/** The 32-bit value nearest to ref whose low 16 bits are low (ties go forward). */
uint32_t can_codec_extend_u16(uint16_t low, uint32_t ref);

/** The int32 value nearest to ref that equals raw mod 2^16 (saturates at the int32 limits). */
int32_t can_codec_extend_s16(int16_t raw, int32_t ref);

#endif /* MSGS_CAN_CODEC_H */
