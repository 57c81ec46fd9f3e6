/*
 * msgs/wire.h - the transport-independent messages the controller and the plant exchange.
 *
 * Pure C99, no OS. These structs are what the link layer (msgs/link/link.h) sends and receives,
 * whatever the transport (LCM or SocketCAN); docs/wire.md gives the mapping to LCM types and to
 * the CAN frames of msgs/robot.dbc, and the channel names.
 *
 * Direction: the controller sends wire_cmd_t and wire_timing_t, the plant sends wire_state_t and
 * wire_status_t (both sides may send wire_status_t as a heartbeat).
 *
 * Time stamps are CLOCK_MONOTONIC nanoseconds of the one host both processes run on (or, in the
 * VM, of the VM). Over CAN only 32-bit microsecond stamps travel; the receiver extends them with
 * can_codec_extend_us32() (msgs/can_codec.h), so over CAN they have 1 us resolution.
 *
 * Sequence numbers: every sender counts its messages of one type from 0, +1 per message, wrapping
 * at 2^32. Over CAN only the low 24 bits travel and the receiver unwraps them
 * (can_codec_extend_seq24()).
 */
#ifndef MSGS_WIRE_H
#define MSGS_WIRE_H

#include <stdint.h>

/**
 * Joints per message: wire_cmd_t and wire_state_t carry n_joints joints, 1..WIRE_MAX_JOINTS, in
 * arrays of WIRE_MAX_JOINTS (entries from n_joints on are 0 and never sent). The joint count is
 * part of the contract: a link is opened for one count and refuses a message with another.
 * WIRE_N_JOINTS is the count of the two-joint messages (an arm of two joints or a base of two
 * wheels): their LCM types (joint_cmd_t, joint_state_t) and CAN frames (msgs/robot.dbc) are
 * unchanged; other counts travel in their own types and frames (docs/wire.md).
 */
#define WIRE_MAX_JOINTS 4
#define WIRE_N_JOINTS 2

/** Command mode of one joint; the meaning of wire_cmd_t.u[j] follows from it. */
typedef enum {
    wire_mode_off = 0,      /**< drive disabled, u ignored (motor terminals open) */
    wire_mode_voltage = 1,  /**< u = armature voltage, V, positive drives +q */
    wire_mode_torque = 2,   /**< u = joint-side torque, N m, positive in +q */
    wire_mode_velocity = 3  /**< u = joint velocity set-point, rad/s */
} wire_mode_t;

#define WIRE_MODE_COUNT 4

/** wire_cmd_t.flags bits. */
#define WIRE_CMD_FLAG_CLEAR_FAULT 0x01u /**< request: clear latched plant faults */
#define WIRE_CMD_FLAG_BRAKE 0x02u       /**< request: engage the holding brakes */
#define WIRE_CMD_FLAGS_MASK 0x03u

/**
 * Range of wire_cmd_t.u carried by every transport: |u| <= WIRE_U_MAX (V, N m or rad/s).
 * The CAN frame carries u as a signed 24-bit integer of 0.001 units (msgs/robot.dbc); values
 * outside are saturated by the CAN codec (and counted), LCM carries the float unchanged.
 */
#define WIRE_U_MAX 8388.607f

/** Controller -> plant, once per control period (1 kHz). */
typedef struct {
    uint32_t seq;                     /**< command sequence number */
    uint64_t t_send_ns;               /**< CLOCK_MONOTONIC at send, ns */
    uint8_t n_joints;                 /**< joints carried, 1..WIRE_MAX_JOINTS */
    uint8_t mode[WIRE_MAX_JOINTS];    /**< wire_mode_t per joint */
    float u[WIRE_MAX_JOINTS];         /**< per-joint input, unit by mode[j]; |u| <= WIRE_U_MAX */
    uint8_t flags;                    /**< WIRE_CMD_FLAG_* bits */
} wire_cmd_t;

/** wire_state_t.status bits (plant side). */
#define WIRE_STATE_FAULT 0x0001u      /**< a latched fault; drives are off until cleared */
#define WIRE_STATE_BRAKE 0x0002u      /**< brakes engaged */
#define WIRE_STATE_LIMIT 0x0004u      /**< a joint is at a mechanical limit */
#define WIRE_STATE_CONTACT 0x0008u    /**< the tip touches the environment (force sensor live) */
#define WIRE_STATE_CMD_STALE 0x0010u  /**< no valid command within the plant's watchdog time */
#define WIRE_STATE_FOREIGN 0x0020u    /**< the plant heard, within its last WIRE_FOREIGN_HOLD periods,
                                           a state on its own channel that it did not send
                                           (a second plant: its echo check) */
#define WIRE_FOREIGN_HOLD 50u         /**< periods WIRE_STATE_FOREIGN is held after the last one */

/**
 * The image of an eye-in-hand camera (the SCARA's, Chapter 10; host_sim/camera.h), carried in
 * wire_state_t.img, n_points 0 without one. The n-joint state types carry it (LCM
 * joint_state_n_t, docs/wire.md); the two-joint ones and the CAN frames have no room for it,
 * and a link refuses to send a state with points it cannot carry (counted in send_errors).
 * Per point its normalized image coordinates (X = x_c / z_c, Y = y_c / z_c, what the camera
 * reports after its pixel rounding) or, when its status is not WIRE_PT_OK, 0 in their place:
 * a point behind the camera or outside the image is never a number.
 * frame numbers the images (+1 per new image, wrapping at 2^32); a camera slower than the period
 * repeats its last image with the same frame.
 */
#define WIRE_MAX_POINTS 4
#define WIRE_PT_OK 0u      /**< imaged: xy valid */
#define WIRE_PT_BEHIND 1u  /**< behind the camera (or nearer than its minimum depth) */
#define WIRE_PT_OUTSIDE 2u /**< in front but outside the image */
#define WIRE_PT_STATUS_MAX 2u

typedef struct {
    uint8_t n_points;                    /**< 0: no camera; else 1..WIRE_MAX_POINTS */
    uint8_t pt_status[WIRE_MAX_POINTS];  /**< WIRE_PT_* per point (0 beyond n_points) */
    uint32_t frame;                      /**< image number */
    float xy[WIRE_MAX_POINTS][2];        /**< X, Y per point (0 where the status is not ok) */
} wire_image_t;

/**
 * Plant -> controller, once per control period, in answer to the latest valid command.
 * Raw sensor words, as the firmware would read them from the hardware: decoding (Gray to binary,
 * counts to radians, ADC to newtons) is the controller's job.
 */
typedef struct {
    uint32_t seq;                                /**< state sequence number */
    uint32_t cmd_seq;                            /**< seq of the command this state answers */
    uint64_t t_cmd_rx_ns;                        /**< CLOCK_MONOTONIC when that command arrived */
    uint64_t t_send_ns;                          /**< CLOCK_MONOTONIC at send, ns */
    uint8_t n_joints;                            /**< joints carried, 1..WIRE_MAX_JOINTS */
    uint16_t enc_gray[WIRE_MAX_JOINTS];          /**< absolute joint encoder, Gray-coded word */
    int32_t enc_incr_counts[WIRE_MAX_JOINTS];    /**< motor-side incremental encoder, counts */
    int32_t wheel_counts[WIRE_N_JOINTS];         /**< wheel encoders (mobile base), counts */
    int16_t force_raw[WIRE_N_JOINTS];            /**< tip force sensor x, y (or the armature
                                                      current), ADC counts */
    uint16_t status;                             /**< WIRE_STATE_* bits */
    wire_image_t img;                            /**< the camera's image (n_points 0: none) */
} wire_state_t;

/** Heartbeat / status, 10 Hz from either process. Fault bits are the sender's own. */
typedef struct {
    uint32_t seq;              /**< status sequence number */
    uint64_t t_send_ns;        /**< CLOCK_MONOTONIC at send, ns */
    uint8_t mode;              /**< sender's top-level mode (application-defined, 0 = idle) */
    uint32_t fault_bits;       /**< sender's fault bits (application-defined) */
    uint32_t rx_count;         /**< messages received and accepted (E2E ok or ok-some-lost) */
    uint32_t rx_errors;        /**< messages rejected (wrong CRC, repeated, wrong sequence) */
    uint32_t deadline_misses;  /**< control periods whose deadline was missed */
} wire_status_t;

/** Timing record of one control period, sent by the controller (for the timing report). */
typedef struct {
    uint32_t seq;              /**< control period number */
    uint32_t cmd_seq;          /**< the command sent in this period */
    uint64_t t_wake_ns;        /**< CLOCK_MONOTONIC when the period's thread woke */
    uint32_t wake_latency_ns;  /**< wake-up minus the scheduled period start, ns (saturated) */
    uint32_t compute_ns;       /**< state received to command sent, ns (saturated) */
    uint32_t rtt_ns;           /**< command sent to its state received, ns (saturated; UINT32_MAX: not received) */
} wire_timing_t;

#endif /* MSGS_WIRE_H */
