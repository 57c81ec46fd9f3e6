/*
 * msgs/canopen/co.h - what every CANopen node of the bench shares, slave or master: the COB-IDs of
 * the pre-defined connection set, the NMT commands and states, the SDO command specifiers and
 * abort codes, the EMCY codes and error register bits, little-endian access and the frames every
 * node builds the same way (CiA 301). The drive side (msgs/canopen/co_drive.h) and a master use
 * it alike.
 *
 * Bare-metal clean: C99, no heap, no stdio, no OS calls, no mutable globals. Frames are the bench's
 * classic CAN frame (msgs/can_codec.h: 11-bit id, dlc 0..8). Every function is O(1) and cannot
 * fail; a NULL argument is a caller's bug and is not checked.
 */
#ifndef MSGS_CANOPEN_CO_H
#define MSGS_CANOPEN_CO_H

#include <stdint.h>

#include "msgs/can_codec.h"

/** A CANopen frame: the bench's classic CAN data frame (standard id, dlc 0..8). */
typedef can_codec_frame_t co_frame_t;

/* COB-IDs of the pre-defined connection set (CiA 301 sect. 7.3.5): function code + node id. */
#define CO_COB_NMT 0x000u       /**< NMT command, master -> all: [command specifier, node id] */
#define CO_COB_SYNC 0x080u      /**< SYNC (0x1005 default): no data, or one counter byte */
#define CO_COB_EMCY 0x080u      /**< + node id: EMCY (0x1014 default) */
#define CO_COB_TPDO1 0x180u     /**< + node id; TPDO n: 0x180 + 0x100 (n - 1) */
#define CO_COB_RPDO1 0x200u     /**< + node id; RPDO n: 0x200 + 0x100 (n - 1) */
#define CO_COB_PDO_STEP 0x100u  /**< between the default COB-IDs of PDO n and n + 1 */
#define CO_COB_TSDO 0x580u      /**< + node id: SDO server -> client */
#define CO_COB_RSDO 0x600u      /**< + node id: SDO client -> server */
#define CO_COB_HEARTBEAT 0x700u /**< + node id: heartbeat / boot-up, one byte (co_nmt_state_t) */
#define CO_COB_ID_MASK 0x7FFu   /**< the 11-bit id of a COB-ID object */

#define CO_NODE_ID_MIN 1u
#define CO_NODE_ID_MAX 127u

/* Bits of the COB-ID objects (0x1005, 0x1014, 0x1400.. / 0x1800.. sub 1). */
#define CO_COB_INVALID 0x80000000u /**< bit 31: the PDO or EMCY is not valid (off) */
#define CO_COB_NO_RTR 0x40000000u  /**< bit 30 of a TPDO: no remote request; of 0x1005: this node
                                        produces SYNC */
#define CO_COB_EXT 0x20000000u     /**< bit 29: a 29-bit id (never supported here) */

/** NMT command specifiers (byte 0 of an NMT frame). */
typedef enum {
    co_nmt_cs_start = 0x01,
    co_nmt_cs_stop = 0x02,
    co_nmt_cs_preop = 0x80,
    co_nmt_cs_reset_node = 0x81,
    co_nmt_cs_reset_comm = 0x82
} co_nmt_cs_t;

/** NMT states as the heartbeat carries them (boot-up is the frame of "initialising"). */
typedef enum {
    co_nmt_initialising = 0x00,
    co_nmt_stopped = 0x04,
    co_nmt_operational = 0x05,
    co_nmt_preop = 0x7F
} co_nmt_state_t;

/* SDO: bits 7..5 of byte 0 of a request (client command specifier) and of a response. */
#define CO_SDO_CCS_DN_SEG 0u   /**< download segment */
#define CO_SDO_CCS_DN_INIT 1u  /**< initiate download */
#define CO_SDO_CCS_UP_INIT 2u  /**< initiate upload */
#define CO_SDO_CCS_UP_SEG 3u   /**< upload segment */
#define CO_SDO_CS_ABORT 4u     /**< abort transfer (both directions) */
#define CO_SDO_CCS_BLK_UP 5u   /**< block upload (not supported by the bench's server) */
#define CO_SDO_CCS_BLK_DN 6u   /**< block download (not supported) */
#define CO_SDO_SCS_UP_SEG 0u
#define CO_SDO_SCS_DN_SEG 1u
#define CO_SDO_SCS_UP_INIT 2u
#define CO_SDO_SCS_DN_INIT 3u

/* SDO abort codes (CiA 301 sect. 7.2.4.3.17): the ones the bench's nodes send. */
#define CO_SDO_AB_TOGGLE 0x05030000u      /**< toggle bit not alternated */
#define CO_SDO_AB_TIMEOUT 0x05040000u     /**< SDO protocol timed out */
#define CO_SDO_AB_COMMAND 0x05040001u     /**< command specifier not valid or unknown */
#define CO_SDO_AB_WRITE_ONLY 0x06010001u  /**< attempt to read a write only object */
#define CO_SDO_AB_READ_ONLY 0x06010002u   /**< attempt to write a read only object */
#define CO_SDO_AB_NO_OBJECT 0x06020000u   /**< object does not exist in the object dictionary */
#define CO_SDO_AB_NO_MAP 0x06040041u      /**< object cannot be mapped to the PDO */
#define CO_SDO_AB_MAP_LEN 0x06040042u     /**< mapped objects would exceed the PDO length */
#define CO_SDO_AB_TYPE_LEN 0x06070010u    /**< data type does not match, length does not match */
#define CO_SDO_AB_NO_SUB 0x06090011u      /**< sub-index does not exist */
#define CO_SDO_AB_VALUE 0x06090030u       /**< invalid value for parameter (download only) */
#define CO_SDO_AB_GENERAL 0x08000000u     /**< general error */
#define CO_SDO_AB_STATE 0x08000022u       /**< not possible in the present device state */

/** The abort codes above, in this order, for per-code counters (co_sdo_abort_slot). */
#define CO_SDO_AB_KINDS 13u

/* EMCY error codes (CiA 301 Table 21; the 0x5000 and 0x1000 classes also CiA 402's 0x603F). */
#define CO_EMCY_NO_ERROR 0x0000u       /**< error reset or no error: every error has gone */
#define CO_EMCY_GENERIC 0x1000u
#define CO_EMCY_HARDWARE 0x5000u       /**< device hardware */
#define CO_EMCY_HEARTBEAT 0x8130u      /**< life guard or heartbeat error */
#define CO_EMCY_PDO_LENGTH 0x8210u     /**< PDO not processed due to length error (too short) */
#define CO_EMCY_PDO_LENGTH_EXC 0x8220u /**< PDO length exceeded (too long) */
#define CO_EMCY_SYNC_LENGTH 0x8240u    /**< unexpected SYNC data length */
#define CO_EMCY_RPDO_TIMEOUT 0x8250u   /**< RPDO timeout (its event timer ran out) */

/* Error register 0x1001 bits (CiA 301 sect. 7.5.2.2). */
#define CO_ERR_REG_GENERIC 0x01u
#define CO_ERR_REG_CURRENT 0x02u
#define CO_ERR_REG_VOLTAGE 0x04u
#define CO_ERR_REG_TEMPERATURE 0x08u
#define CO_ERR_REG_COMM 0x10u
#define CO_ERR_REG_PROFILE 0x20u
#define CO_ERR_REG_MANUFACTURER 0x80u

/** Little-endian loads and stores (CANopen's byte order), independent of the host's. */
uint16_t co_get_u16(const uint8_t *p);
uint32_t co_get_u32(const uint8_t *p);
void co_put_u16(uint8_t *p, uint16_t v);
void co_put_u32(uint8_t *p, uint32_t v);

/** Index of an abort code among the CO_SDO_AB_* above (0..CO_SDO_AB_KINDS-1), or
 *  CO_SDO_AB_KINDS for any other code. */
unsigned co_sdo_abort_slot(uint32_t code);

/** The abort code of slot k (co_sdo_abort_slot's inverse), 0 for k >= CO_SDO_AB_KINDS. */
uint32_t co_sdo_abort_code(unsigned k);

/** Heartbeat (or boot-up, state co_nmt_initialising) of node: id 0x700 + node, dlc 1. */
void co_frame_heartbeat(co_frame_t *f, uint8_t node, uint8_t state);

/** EMCY on COB-ID cob (bits 0..10 used): dlc 8, [code LE, err_reg, 0, info LE (4 bytes)]; bytes
 *  3..7 are CiA 301's manufacturer-specific field (the bench puts the event's detail there). */
void co_frame_emcy(co_frame_t *f, uint32_t cob, uint16_t code, uint8_t err_reg, uint32_t info);

/** SDO abort on COB-ID cob: dlc 8, [0x80, index LE, sub, code LE]. */
void co_frame_sdo_abort(co_frame_t *f, uint32_t cob, uint16_t index, uint8_t sub, uint32_t code);

/** NMT command cs to node (0: every node): id 0, dlc 2. */
void co_frame_nmt(co_frame_t *f, uint8_t cs, uint8_t node);

/** A 16-bit absolute encoder's Gray word and its count (binary), both ways: a drive reports the
 *  count (0x60E4), the bench's wire carries the word (wire_state_t.enc_gray). */
uint16_t co_gray16_to_count(uint16_t gray);
uint16_t co_count_to_gray16(uint32_t count);

#endif /* MSGS_CANOPEN_CO_H */
