/*
 * msgs/canopen/co_master.h - the CANopen master of the bench's CiA 402 profile (docs/canopen.md):
 * NMT master, expedited SDO client, SYNC producer, heartbeat producer and consumer, EMCY consumer,
 * the CiA 402 enable sequence and the cyclic exchange (one RPDO per drive and the SYNC out, two
 * TPDOs per drive back) for up to CO_MASTER_MAX_DRIVES drives in cyclic synchronous torque mode.
 * The controller's side of the bus; the drives are msgs/canopen/co_drive.h (or any CiA 402 drive
 * that has the objects below).
 *
 * Bare-metal clean: C99, no heap, no stdio, no OS calls, no mutable globals; sizes are the
 * constants below. Time comes in as the caller's microsecond clock (now_us, non-decreasing);
 * frames go out through the caller's send function (co_master_io_t). The caller (the link,
 * msgs/link/link_canopen.c, or a bare-metal port) feeds every received frame to co_master_rx,
 * calls co_master_tick at least every millisecond and co_master_sync once per period from the
 * enable phase on.
 *
 * Start-up (co_master_start), every stage bounded in time:
 *   1. booting: NMT reset communication to each node (0x000 [0x82, node]), again to a node
 *      whose boot-up has not come every CO_MASTER_BOOT_RETRY_US (a node that was not listening
 *      yet); wait for the boot-up of every node (0x700 + node, [0x00]) within
 *      cfg.boot_timeout_us of the start.
 *   2. configuring, every drive in parallel, one SDO request at a time per drive (expedited
 *      only, 1..4 bytes; each answer within cfg.sdo_timeout_us, else the master sends the abort
 *      0x05040000 and fails): reads 0x1000 (low word 0x0192: CiA 402), 0x1018 sub 1 and 2
 *      (cfg.vendor_id, cfg.product_code), 0x6502 (bit 9: CST); writes 0x6060 = 10, 0x1017 =
 *      cfg.drive_hb_ms, 0x1016 sub 1 = master_node << 16 | cfg.drive_hb_consumer_ms, 0x6007 = 1
 *      (fault on a lost master), 0x1029 sub 1 = 0, 0x605A = 2, 0x6072, 0x6076, 0x60C2 = {period
 *      in ms, -3}, 0x1019 = cfg.sync_overflow, 0x1400 sub 5 = cfg.rpdo_deadline_ms, then the PDO
 *      mapping in the CiA 301 order (COB-ID off, count 0, entries, count, type 1, COB-ID on):
 *        RPDO1 (0x200 + node): 0x6040 controlword, 0x6071 target torque            (4 bytes)
 *        TPDO1 (0x180 + node): 0x6041 statusword, 0x6077 torque, 0x6064 position   (8 bytes)
 *        TPDO2 (0x280 + node): 0x606C velocity, 0x60E4 sub 1 additional position   (8 bytes)
 *      A boot-up during configuration restarts that drive's list (its objects were reset).
 *   3. NMT start to each node; the phase is enabling from then on: the caller SYNCs every
 *      period; each co_master_sync sends each drive's RPDO1 (target torque 0, the controlword
 *      the drive's last statusword asks for: switch on disabled -> 0x06 shutdown, ready to switch
 *      on / switched on -> 0x0F enable operation, fault -> one 0x80 fault reset) and the SYNC.
 *      Running once every drive's TPDO1 shows operation enabled, within cfg.enable_timeout_us of
 *      the NMT start.
 * A refusal (a read value that is not the expected one, an SDO abort or a wrong answer, a
 * timeout, a drive that stays in fault, a lost heartbeat or an EMCY during start-up) ends the
 * start-up in the failed phase with one co_master_failure_t (what, which drive, index, sub, the
 * value or abort code) that the caller prints as one line, counted in counts.failures.
 *
 * Cyclic (phase running): co_master_set_torque per drive, then co_master_sync: RPDO1 of every
 * drive (controlword 0x0F, or the re-enable sequence after a clear), then the SYNC (with its
 * counter 1..cfg.sync_overflow when that is 2..240). The drives answer with TPDO1 and TPDO2;
 * co_master_cycle_complete tells when every drive's two TPDOs of this SYNC are in, co_master_drive
 * gives their values.
 *
 * Faults (per drive, latched in co_master_drive_t.faults until co_master_clear_faults; each new
 * latch of a bit is one fault event, counts.fault_events, the number a controller watches):
 *   CO_MASTER_F_FAULT      TPDO1's statusword shows fault reaction active or fault (while
 *                          running; while enabling a drive in fault gets one fault reset)
 *   CO_MASTER_F_EMCY       an EMCY (0x80 + node) with an error code other than 0x0000
 *   CO_MASTER_F_HEARTBEAT  no heartbeat of the drive for cfg.drive_hb_timeout_ms (monitoring
 *                          starts at its first heartbeat that is not a boot-up)
 *   CO_MASTER_F_NMT        a heartbeat or boot-up showing the drive left operational (the
 *                          heartbeats within drive_hb_timeout_ms of an NMT start excepted)
 * co_master_clear_faults clears the bits and re-enables: a drive in fault gets one fault reset
 * (0x80) at the next SYNC, then the enable sequence as at start-up (an NMT start first when it
 * left operational).
 *
 * Cost per call: rx O(drives); tick O(drives); sync O(drives) frames. None can fail (a send
 * error is counted).
 */
#ifndef MSGS_CANOPEN_CO_MASTER_H
#define MSGS_CANOPEN_CO_MASTER_H

#include <stdint.h>

#include "msgs/canopen/co.h"
#include "msgs/canopen/co_402.h"
#include "msgs/wire.h"

#define CO_MASTER_MAX_DRIVES 4u    /**< drives one master handles */
#define CO_MASTER_N_STEPS 38u      /**< SDO transfers of one drive's configuration */
#define CO_MASTER_BOOT_RETRY_US 500000u /**< NMT reset again to a node not booted after this */
#define CO_MASTER_ENABLE_WAIT_US 100000u /**< enabling: the longest wait for a SYNC's TPDOs */

/* co_master_drive_t.faults bits */
#define CO_MASTER_F_FAULT 0x01u
#define CO_MASTER_F_EMCY 0x02u
#define CO_MASTER_F_HEARTBEAT 0x04u
#define CO_MASTER_F_NMT 0x08u

/** The frame sender: 0 sent, anything else failed (counted in send_errors). */
typedef struct {
    int (*send)(void *ctx, const co_frame_t *f);
    void *ctx;
} co_master_io_t;

/** The master's configuration (co_master_cfg_default fills every field but the nodes). */
typedef struct {
    uint8_t n_drives;                     /**< 1..CO_MASTER_MAX_DRIVES */
    uint8_t node[CO_MASTER_MAX_DRIVES];   /**< drive k's node id, 1..127, distinct */
    uint8_t master_node;                  /**< the master's own id (its heartbeat 0x700 + it),
                                               1..127, none of the drives' (default 127) */
    uint32_t period_us;                   /**< the SYNC period: 1000..255000, whole ms (1000) */
    uint16_t master_hb_ms;                /**< the master's heartbeat period, 1..65535 (10) */
    uint16_t drive_hb_consumer_ms;        /**< 0x1016: the drives' watch of the master, 0 off,
                                               else > master_hb_ms (50) */
    uint16_t drive_hb_ms;                 /**< 0x1017: the drives' heartbeat, 1..65535 (10) */
    uint16_t drive_hb_timeout_ms;         /**< the master's watch of each drive, > drive_hb_ms
                                               (50) */
    uint16_t rpdo_deadline_ms;            /**< 0x1400 sub 5 (20; 0: off) */
    uint8_t sync_overflow;                /**< 0x1019: 0 or 2..240 (0) */
    uint32_t vendor_id;                   /**< expected 0x1018 sub 1 (0) */
    uint32_t product_code;                /**< expected 0x1018 sub 2 (0x402) */
    uint16_t max_torque_permille;         /**< 0x6072, 0..32767 (32767) */
    uint32_t rated_torque_mnm;            /**< 0x6076, 1..10^8 (200000: 0x6071 steps of
                                               0.2 N m up to +-6553.4 N m; the torque arm
                                               scenarios peak below 4000 N m, the drive's own
                                               100 N m would clip them at 3276.7) */
    uint32_t boot_timeout_us;             /**< from start to every boot-up (2 s) */
    uint32_t sdo_timeout_us;              /**< per SDO request (500 ms) */
    uint32_t enable_timeout_us;           /**< NMT start to every drive enabled (1 s) */
} co_master_cfg_t;

typedef enum {
    co_master_idle = 0,        /**< before co_master_start */
    co_master_booting = 1,
    co_master_configuring = 2,
    co_master_enabling = 3,
    co_master_running = 4,
    co_master_failed = 5
} co_master_phase_t;

/** Why the start-up failed (co_master_failure_t.what). */
typedef enum {
    co_master_fail_none = 0,
    co_master_fail_boot_timeout,   /**< no boot-up within boot_timeout_us */
    co_master_fail_sdo_timeout,    /**< no SDO answer within sdo_timeout_us */
    co_master_fail_sdo_abort,      /**< the drive aborted the transfer (value: the code) */
    co_master_fail_sdo_answer,     /**< an answer that is not the request's (value: byte 0), or
                                        a segmented upload of a 1..4 byte object */
    co_master_fail_device_type,    /**< 0x1000 low word not 0x0192 (value: 0x1000) */
    co_master_fail_identity,       /**< 0x1018 sub 1 / 2 not the configured one (value: read) */
    co_master_fail_no_cst,         /**< 0x6502 bit 9 clear (value: 0x6502) */
    co_master_fail_enable_timeout, /**< not operation enabled within enable_timeout_us (value:
                                        the last statusword) */
    co_master_fail_fault,          /**< a fault event during start-up (value: the fault bits) */
    co_master_fail_config          /**< co_master_init refused the configuration */
} co_master_fail_t;

#define CO_MASTER_N_FAILS 11u

typedef struct {
    uint8_t what;      /**< co_master_fail_t */
    uint8_t drive;     /**< the drive's position (0..n_drives-1) */
    uint8_t node;      /**< its node id */
    uint8_t sub;
    uint16_t index;    /**< the SDO's object (0: none) */
    uint32_t value;    /**< the value read, the abort code, the statusword or the fault bits */
} co_master_failure_t;

/** Counters since co_master_init; never cleared (wrap at 2^32). */
typedef struct {
    uint32_t frames;           /**< frames offered to co_master_rx */
    uint32_t not_ours;         /**< ... no drive's and no master's concern */
    uint32_t frames_sent;
    uint32_t send_errors;
    uint32_t boot_ups;
    uint32_t heartbeats;       /**< heartbeats of the drives */
    uint32_t hb_timeouts;
    uint32_t sdo_requests;
    uint32_t sdo_aborts;       /**< aborts the drives sent */
    uint32_t sdo_timeouts;
    uint32_t sdo_bad_answers;
    uint32_t syncs;
    uint32_t rpdos;
    uint32_t tpdos;            /**< TPDOs of the right length */
    uint32_t tpdo_bad_len;     /**< TPDOs of another length (ignored) */
    uint32_t emcy;             /**< EMCYs with an error code */
    uint32_t emcy_resets;      /**< EMCYs 0x0000 (no error) */
    uint32_t fault_events;     /**< new fault bits latched (above) */
    uint32_t fault_resets;     /**< controlwords 0x80 sent */
    uint32_t clears;           /**< co_master_clear_faults calls */
    uint32_t failures;         /**< start-ups that failed */
    uint32_t fail_kind[CO_MASTER_N_FAILS]; /**< per co_master_fail_t */
} co_master_counts_t;

/** One drive as the master sees it. */
typedef struct {
    uint8_t node;
    uint8_t booted;            /**< its boot-up came since the reset */
    uint8_t step;              /**< configuration: the next SDO step */
    uint8_t sdo_busy;          /**< a request is out */
    uint8_t restart;           /**< a boot-up came while configuring: restart the list */
    uint8_t configured;
    uint8_t hb_seen;           /**< a heartbeat (not a boot-up) came: monitored */
    uint8_t nmt;               /**< its last heartbeat's state */
    uint8_t need_start;        /**< send NMT start at the next sync (after a clear) */
    uint8_t start_pending;     /**< NMT start sent, no operational heartbeat since (its
                                    heartbeats of another state count only after
                                    drive_hb_timeout_ms) */
    uint8_t reset_req;         /**< one fault reset (0x80) still to send */
    uint8_t tpdo1, tpdo2;      /**< arrived since the last SYNC */
    uint8_t faults;            /**< CO_MASTER_F_* latched */
    uint16_t statusword;       /**< TPDO1 */
    int16_t torque_actual;     /**< TPDO1, thousandths of 0x6076 */
    int32_t position;          /**< TPDO1: 0x6064 */
    int32_t velocity;          /**< TPDO2: 0x606C */
    int32_t additional;        /**< TPDO2: 0x60E4 sub 1 */
    uint16_t controlword;      /**< the last one sent */
    int16_t target;            /**< the next target torque, thousandths */
    uint16_t last_emcy;        /**< the last EMCY code other than 0 */
    uint64_t sdo_sent_us;
    uint64_t hb_last_us;
    uint64_t start_us;         /**< the last NMT start */
} co_master_drive_t;

/** Caller-owned master; fields internal: read them through the functions. */
typedef struct {
    co_master_cfg_t cfg;
    co_master_io_t io;
    uint8_t phase;             /* co_master_phase_t */
    uint8_t sync_counter;
    uint64_t now_us;
    uint64_t phase_us;         /* when the phase began */
    uint64_t start_us;         /* co_master_start */
    uint64_t running_us;       /* when running began */
    uint64_t hb_next_us;
    uint64_t reset_us;         /* the last NMT reset of the boot phase */
    uint64_t sync_us;          /* the last SYNC */
    co_master_drive_t d[CO_MASTER_MAX_DRIVES];
    co_master_failure_t fail;
    co_master_counts_t counts;
} co_master_t;

/** Every field but n_drives and node[] to the defaults above (n_drives 0). */
void co_master_cfg_default(co_master_cfg_t *cfg);

/** Checks cfg (the ranges above) and sets up self: idle, counters zero. 0, or -1 with
 *  co_master_failure(self)->what = co_master_fail_config and drive = the first bad drive's
 *  position, or CO_MASTER_MAX_DRIVES when the fault is not a drive's. */
int co_master_init(co_master_t *self, const co_master_cfg_t *cfg, const co_master_io_t *io);

/** Start-up from the beginning (booting; NMT reset communication to every node). */
void co_master_start(co_master_t *self, uint64_t now_us);

/** One frame from the bus received at now_us (any id). */
void co_master_rx(co_master_t *self, const co_frame_t *f, uint64_t now_us);

/** Time passes: the master's heartbeat, the drives' heartbeats, the SDO, boot and enable
 *  timeouts. rx calls it too. */
void co_master_tick(co_master_t *self, uint64_t now_us);

/** The next target torque of drive k (thousandths of 0x6076; used from the next sync). */
void co_master_set_torque(co_master_t *self, unsigned k, int16_t permille);

/** One period (enabling and running; nothing in the other phases): every drive's RPDO1, then
 *  the SYNC. Returns 1 when it sent them, else 0. */
int co_master_sync(co_master_t *self, uint64_t now_us);

/** Enabling: 1 when the next co_master_sync is due at now_us: a period after the last SYNC once
 *  every drive's TPDOs of it are in (the controlwords follow fresh statuswords, so the start-up
 *  takes 3 SYNCs however slow the bus), or CO_MASTER_ENABLE_WAIT_US after it without them (a
 *  lost TPDO; the drives' RPDO deadlines run on SYNCs, not on this wait); 0 in the other
 *  phases. */
int co_master_enable_sync_due(const co_master_t *self, uint64_t now_us);

/** 1 when every drive's TPDO1 and TPDO2 came since the last sync. */
int co_master_cycle_complete(const co_master_t *self);

/** Clears every latched fault bit and re-enables the drives (above). */
void co_master_clear_faults(co_master_t *self);

co_master_phase_t co_master_phase(const co_master_t *self);
const co_master_drive_t *co_master_drive(const co_master_t *self, unsigned k);
/** The start-up's failure (what = co_master_fail_none when it has not failed). */
const co_master_failure_t *co_master_failure(const co_master_t *self);
const co_master_counts_t *co_master_counts(const co_master_t *self);
/** The OR of every drive's latched fault bits. */
uint8_t co_master_faults(const co_master_t *self);
/** us from co_master_start to running (0 while not running). */
uint64_t co_master_startup_us(const co_master_t *self);

/**
 * The bench's command as the drives' next targets (drive k is joint k): mode torque: round(u x
 * 10^6 / rated_torque_mnm) thousandths, limited to +-max_torque_permille (each limited joint
 * counted in *saturated); mode off: 0; any other mode: 0, counted in *not_torque (CST has no such
 * input). WIRE_CMD_FLAG_CLEAR_FAULT: co_master_clear_faults first. Used from the next sync.
 */
void co_master_set_command(co_master_t *self, const wire_cmd_t *cmd, uint32_t *saturated,
                           uint32_t *not_torque);

/**
 * The drives' last TPDOs as the bench's state (joint k is drive k): n_joints, enc_incr_counts =
 * 0x6064, enc_gray = the Gray word of 0x60E4 sub 1's low 16 bits, status WIRE_STATE_FAULT while a
 * fault is latched; every other field 0 (seq, cmd_seq and the stamps are the caller's).
 */
void co_master_get_state(const co_master_t *self, wire_state_t *st);

/** A short name of a failure kind ("boot-up timeout", ...), for the caller's line. */
const char *co_master_fail_name(co_master_fail_t what);

#endif /* MSGS_CANOPEN_CO_MASTER_H */
