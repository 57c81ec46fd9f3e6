/*
 * msgs/e2e.h - end-to-end protection of messages, after AUTOSAR E2E Profiles 1 and 2.
 *
 * Pure C99: no heap, no stdio, no OS, no mutable globals; cross-compiles for the firmware.
 *
 * Each sender / receiver instance has a profile (e2e_profile_t), fixed at init. CAN frames use
 * Profile 2 by default (can_codec.h, CAN_CODEC_E2E_DEFAULT); Profile 1 stays available.
 *
 * Why Profile 2 is the CAN default (docs/faults.md: every 1-3 bit corruption must be rejected): a CAN
 * frame's protected span is 56 transmitted data bits + 8 CRC bits. CRC-8 SAE J1850 (Profile 1,
 * poly 0x1D) has Hamming distance 3 at that length (its first undetectable 3-bit pattern spans
 * 22 bits): 1092 of 249984 3-bit patterns over our six frame types pass it. CRC-8H2F (Profile 2,
 * poly 0x2F = (x + 1) * a primitive degree-7 polynomial) detects every odd-weight error and every
 * 2-bit error within 127 bits: Hamming distance 4 up to 119 data bits, so every 1-, 2- and 3-bit
 * error of a frame is detected (tests/msgs/test_e2e.c checks this exhaustively). On a physical
 * bus CAN's own CRC-15 would catch wire errors first; vcan has none, and E2E is also meant for
 * corruption above the wire (gateways, RAM, software).
 *
 * Profile 2 frame layout used on CAN (CRC offset 0, counter offset 8):
 *   byte 0          CRC-8H2F (poly 0x2F, init 0xFF, xor-out 0xFF, not reflected) computed over
 *                   bytes 1 .. len-1 of the frame, then the data id byte DataIDList[counter]
 *   byte 1 bits 0-3 counter 0..15, +1 (mod 16) per frame sent
 *   the rest        payload
 * DataIDList[c] (e2e_p02_data_id) is the low byte of the 16-bit data id (we use the CAN id) for
 * every c. AUTOSAR lets the list be any 16 bytes; a constant list keeps every error pattern inside
 * the transmitted bits, so CRC-8H2F's distance applies directly (a list varying with the counter
 * would turn a counter-bit error into extra errors in the data id byte). Two data ids with the
 * same low byte would not be told apart: the DBC's ids are all below 0x100 (checked by a test).
 * The CRC is one continuous CRC-8H2F over those bytes (AUTOSAR's chained Crc_CalculateCRC8H2F
 * calls compute the same value).
 *
 * Profile 1 frame layout (CRC offset 0, counter offset 8, data id mode "both"):
 *   byte 0          CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF) computed over
 *                   data_id low byte, data_id high byte, then bytes 1 .. len-1 of the frame
 *   byte 1 bits 0-3 alive counter 0..14, +1 (mod 15) per frame sent (15 is never sent)
 *   the rest        payload
 * The data id is implicit: it is never sent, both ends know it (we use the CAN id). A frame
 * received under the wrong id therefore fails its CRC. The CRC is one continuous J1850 CRC over
 * those bytes; interoperability with a particular AUTOSAR stack's chaining of Crc_CalculateCRC8
 * start values is not claimed.
 *
 * LCM messages use the same counter and the same receiver classification, but a CRC-32
 * (e2e_crc32) over the encoded message: an LCM message is ~70 bytes, beyond the 247-bit length up
 * to which CRC-8 J1850 detects every double-bit error.
 *
 * Receiver classification of one message (e2e_rx_update, e2e_p01_check), delta = (counter -
 * last valid counter) mod 15:
 *   wrong_crc        CRC mismatch (or a counter of 15); state unchanged
 *   initial          first valid message after init/reset; becomes the reference
 *   repeated         delta == 0; state unchanged
 *   ok               delta == 1
 *   ok_some_lost     2 <= delta <= max_delta_counter (delta - 1 messages lost)
 *   wrong_sequence   delta > max_delta_counter (a message from the past, too many lost, or a
 *                    forged frame); the reference stays, the message becomes the candidate
 *   ok_some_lost     also: a message continuing the candidate by 1..max_delta_counter while
 *                    not continuing the reference (a confirmed re-synchronisation: it becomes
 *                    the reference)
 * Data may be used when the status is ok, ok_some_lost or initial (e2e_status_usable()).
 *
 * Re-synchronisation needs two messages in order (the candidate and one continuing it), and the
 * reference is always tried first, so one well-formed frame with an out-of-window counter (a
 * forged or a stale one) costs no genuine frame: the next genuine frame continues the reference
 * and is ok (the candidate is forgotten). Immediate re-synchronisation on that one frame (the
 * rule before) made the next genuine frame wrong_sequence: one forged frame, one genuine lost
 * (tests/msgs/test_e2e.c, test_forged_frame_costs_no_genuine). A genuine re-start or a loss of
 * more than max_delta_counter - 1 costs the same one message as before (the candidate). A
 * forged frame INSIDE the window (the next counter, arriving before the genuine one) cannot be
 * told from the genuine one by a CRC and a counter; e2e_check then counts the genuine one, which
 * repeats its counter with other bytes, in conflicts (a second sender), not as a plain repeat.
 */
#ifndef MSGS_E2E_H
#define MSGS_E2E_H

#include <stddef.h>
#include <stdint.h>

/** Counter modulus of Profile 1: counter values 0..14. */
#define E2E_COUNTER_MOD 15u
/** Counter modulus of Profile 2: counter values 0..15. */
#define E2E_P02_COUNTER_MOD 16u

/** The profile of an instance. */
typedef enum {
    e2e_profile_01 = 1, /**< CRC-8 SAE J1850 over (data id lo, hi, data), counter mod 15 */
    e2e_profile_02 = 2  /**< CRC-8H2F over (data, DataIDList[counter]), counter mod 16 */
} e2e_profile_t;
/** Largest frame e2e_p01_protect / e2e_p01_check accept, bytes (classic CAN). */
#define E2E_P01_MAX_LEN 8u
/** Smallest: CRC byte plus counter byte. */
#define E2E_P01_MIN_LEN 2u

typedef enum {
    e2e_status_ok = 0,
    e2e_status_initial = 1,
    e2e_status_repeated = 2,
    e2e_status_wrong_sequence = 3,
    e2e_status_wrong_crc = 4,
    e2e_status_ok_some_lost = 5
} e2e_status_t;
#define E2E_STATUS_COUNT 6

/** Sender state: one per data id. */
typedef struct {
    uint16_t data_id; /**< implicit data id (CAN id, or LCM message type number) */
    uint8_t counter;  /**< counter of the next message, 0 .. modulus - 1 */
    uint8_t profile;  /**< e2e_profile_t */
} e2e_tx_t;

/** Receiver state: one per data id, owned by the caller. */
typedef struct {
    uint16_t data_id;          /**< implicit data id */
    uint8_t profile;           /**< e2e_profile_t */
    uint8_t max_delta_counter; /**< 1 .. modulus - 1: largest accepted counter step */
    uint8_t last_counter;      /**< last valid counter (meaningless while wait_first) */
    uint8_t wait_first;        /**< 1 until the first valid message after init/reset */
    uint32_t count[E2E_STATUS_COUNT]; /**< messages per e2e_status_t; never cleared, wrap at 2^32 */
    uint32_t lost;             /**< messages inferred lost from ok_some_lost steps (saturates) */
    uint8_t cand_counter;      /**< counter of the last wrong_sequence message (valid when have_cand) */
    uint8_t have_cand;         /**< 1: a re-synchronisation candidate is pending */
    uint8_t have_last_data;    /**< 1: last_data holds the last usable frame (e2e_check) */
    uint8_t last_len;          /**< its length */
    uint8_t last_data[E2E_P01_MAX_LEN]; /**< the last usable frame's bytes (e2e_check) */
    uint32_t conflicts;        /**< e2e_check: repeated counters with other bytes than the usable
                                    frame of that counter (two senders); in count[repeated] too */
} e2e_rx_t;

/**
 * CRC-8 SAE J1850: poly 0x1D, init 0xFF, xor-out 0xFF, not reflected. Check value 0x4B for the
 * nine ASCII bytes "123456789". len may be 0 (returns 0x00). Cost: 8 shift/xor steps per byte.
 */
uint8_t e2e_crc8_j1850(const uint8_t *data, size_t len);

/**
 * CRC-8H2F (AUTOSAR, E2E Profile 2): poly 0x2F, init 0xFF, xor-out 0xFF, not reflected. Check
 * value 0xDF for "123456789". len may be 0 (returns 0x00). Cost: 8 shift/xor steps per byte.
 */
uint8_t e2e_crc8_h2f(const uint8_t *data, size_t len);

/** Counter modulus of a profile: 15 (Profile 1), 16 (Profile 2); 0 for an unknown profile. */
unsigned e2e_counter_mod(e2e_profile_t profile);

/** Profile 2 DataIDList[counter] for a 16-bit data id: its low byte, for every counter. */
uint8_t e2e_p02_data_id(uint16_t data_id, uint8_t counter);

/**
 * CRC-32 (IEEE 802.3 / zlib): reflected poly 0xEDB88320, init and xor-out 0xFFFFFFFF. Check value
 * 0xCBF43926 for "123456789". len may be 0 (returns 0). Cost: one 256-entry table lookup, a
 * shift and two xors per byte (the table is 1 KiB of const data).
 */
uint32_t e2e_crc32(const uint8_t *data, size_t len);

/** Start a Profile 1 sender: counter 0 first. (LCM messages use Profile 1 counters.) */
void e2e_tx_init(e2e_tx_t *self, uint16_t data_id);

/**
 * Start a sender of the given profile: counter 0 first. Returns 0, or -1 for an unknown profile
 * (then the sender is Profile 1).
 */
int e2e_tx_init_profile(e2e_tx_t *self, e2e_profile_t profile, uint16_t data_id);

/** The counter for the message about to be sent, then advance it (mod 15 or 16, by profile). */
uint8_t e2e_tx_next_counter(e2e_tx_t *self);

/**
 * Protect a Profile 1 frame in place (self must be a Profile 1 sender, else -1): writes the
 * counter into the low nibble of data[1] (the high
 * nibble is payload and kept), advances the counter, then writes the CRC into data[0].
 * Returns 0, or -1 (frame untouched, counter not advanced) if len is outside
 * [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN]. Cost: one CRC over len + 1 bytes.
 */
int e2e_p01_protect(e2e_tx_t *self, uint8_t *data, size_t len);

/**
 * Start a Profile 1 receiver waiting for its first message. Returns 0, or -1 if
 * max_delta_counter is not in 1..14 (then the struct is still set up, with max_delta_counter 1).
 * Counts start at 0.
 */
int e2e_rx_init(e2e_rx_t *self, uint16_t data_id, uint8_t max_delta_counter);

/**
 * Start a receiver of the given profile (max_delta_counter in 1 .. modulus - 1). Returns 0, or -1
 * for an unknown profile (then Profile 1) or an out-of-range max_delta_counter (then 1); the
 * struct is set up either way.
 */
int e2e_rx_init_profile(e2e_rx_t *self, e2e_profile_t profile, uint16_t data_id,
                        uint8_t max_delta_counter);

/** Wait for a first message again (e.g. after a link timeout). Counts are kept. */
void e2e_rx_reset(e2e_rx_t *self);

/**
 * Classify one received message given whether its CRC matched and its counter (see the table at
 * the top; delta is taken mod the profile's modulus), update the state and count it. A counter
 * >= the modulus (15 in Profile 1) is classified wrong_crc (a correctly protected message never
 * carries it). Cannot fail. Cost: constant, a few operations.
 */
e2e_status_t e2e_rx_update(e2e_rx_t *self, int crc_ok, uint8_t counter);

/**
 * Check a received Profile 1 frame: CRC over (data id, data[1..len-1]) against data[0], counter
 * from the low nibble of data[1], then e2e_rx_update. A len outside
 * [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN], or a receiver that is not Profile 1, is classified (and
 * counted) wrong_crc.
 */
e2e_status_t e2e_p01_check(e2e_rx_t *self, const uint8_t *data, size_t len);

/**
 * Protect a Profile 2 frame in place: counter into the low nibble of data[1] (high nibble kept),
 * advance the counter, CRC into data[0]. Returns 0, or -1 (frame untouched, counter not
 * advanced) if len is outside [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN] or self is not a Profile 2
 * sender. Cost: one CRC over len bytes.
 */
int e2e_p02_protect(e2e_tx_t *self, uint8_t *data, size_t len);

/**
 * Check a received Profile 2 frame: CRC over (data[1..len-1], DataIDList[counter]) against
 * data[0], counter from the low nibble of data[1], then e2e_rx_update. A len outside
 * [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN], or a receiver that is not Profile 2, is classified (and
 * counted) wrong_crc.
 */
e2e_status_t e2e_p02_check(e2e_rx_t *self, const uint8_t *data, size_t len);

/** e2e_p01_protect or e2e_p02_protect, by the sender's profile. */
int e2e_protect(e2e_tx_t *self, uint8_t *data, size_t len);

/** e2e_p01_check or e2e_p02_check, by the receiver's profile. */
e2e_status_t e2e_check(e2e_rx_t *self, const uint8_t *data, size_t len);

/**
 * Would a receiver of this profile and data id accept this frame's CRC and counter value? No
 * state is read or changed (for injectors and bus checkers that judge a frame alone). 0 for a
 * len outside [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN] or an unknown profile.
 */
int e2e_frame_crc_ok(e2e_profile_t profile, uint16_t data_id, const uint8_t *data, size_t len);

/** 1 if data carried with this status may be used (ok, ok_some_lost, initial), else 0. */
int e2e_status_usable(e2e_status_t status);

/** Short lower-case name of a status ("ok", "wrong_crc", ...); "?" for an invalid value. */
const char *e2e_status_name(e2e_status_t status);

#endif /* MSGS_E2E_H */
