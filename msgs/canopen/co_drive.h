/*
 * msgs/canopen/co_drive.h - one CANopen CiA 402 servo drive in cyclic synchronous torque mode
 * (CST, 0x6060 = 10), the slave side of the bench's CANopen profile: its object dictionary
 * (co_drive_od.c; the EDS msgs/canopen/robot_drive.eds lists the same objects), the SDO server,
 * NMT slave with boot-up, heartbeat producer (0x1017) and consumer (0x1016), SYNC consumer (0x1005,
 * optional counter 0x1019), 4 RPDOs and 4 TPDOs mapped by SDO in pre-operational, EMCY producer
 * (0x1014) with 0x1001 and 0x603F, the CiA 402 power state machine (msgs/canopen/co_402.h) and
 * the communication-loss reactions of 0x1029 and 0x6007.
 *
 * Bare-metal clean: C99, no heap, no stdio, no OS calls, no mutable globals; sizes are the
 * constants below. Time comes in as the caller's microsecond clock (now_us, non-decreasing);
 * frames go out through the caller's send function (co_drive_io_t). One co_drive_t per node.
 *
 * Units (docs/canopen.md): torques 0x6071, 0x6077, 0x6072 in thousandths of the rated torque
 * 0x6076 (mN m), joint-side (the drive and its gear are one actuator: docs/conventions.md);
 * position 0x6064 in increments of the motor-side incremental encoder, velocity 0x606C in
 * increments per second (both given by the caller, co_drive_set_actual).
 *
 * The cycle (co_drive_rx of a SYNC, then co_drive_send_tpdos after the plant's step):
 *   at an accepted SYNC: a quick stop active or fault reaction active that an earlier SYNC's
 *     cycle already carried out (its output off) ends (co402_settle: transitions 12, 14), so the
 *     state shows in the TPDOs of one cycle; every synchronous RPDO received since the last SYNC writes its objects
 *     (the controlword through the state machine); the RPDO deadlines are counted (below); the
 *     output of the cycle is fixed: the target torque, limited to +-0x6072, when the node is NMT
 *     operational, in operation enabled, in CST and not halted (controlword bit 8), else off;
 *     the synchronous TPDOs due (every n-th SYNC for transmission type n) are marked.
 *   co_drive_send_tpdos: the marked TPDOs with the values of then (co_drive_set_actual first).
 * Deadlines: the RPDO event timer (0x1400+n sub 5, ms) is the deadline of RPDO n, counted on the
 * drive's cycle clock: each accepted SYNC advances it by the interpolation period 0x60C2 (value x
 * 10^index s, default 1 ms), so a deadline of E ms at period T ms expires at the ceil(E / T)-th
 * SYNC after the RPDO's last reception, without one in between (monitoring starts at the RPDO's
 * first reception). The heartbeat consumer (0x1016 sub n: node << 16 | ms) runs on now_us: the
 * master's heartbeat is lost when none came for its time since the last one (monitoring starts
 * at the first one, boot-up included); co_drive_tick checks it, and so does every frame's rx.
 * Reactions, to a lost heartbeat (EMCY 0x8130, info the node id) and an RPDO past its deadline
 * (EMCY 0x8250, info the RPDO's COB-ID): the error register's communication bit, then 0x1029
 * sub 1 (0 operational -> pre-operational, 1 no change, 2 -> stopped) and 0x6007 (0 none, 1 fault:
 * 0x603F = the code, fault reaction active then fault; 2 disable voltage; 3 quick stop). The
 * cycle's output is off from the first SYNC after the event whenever the reaction leaves NMT
 * operational or operation enabled (every setting but 0x1029 = 1 with 0x6007 = 0); the drive
 * applies torque only while NMT operational, whatever 0x6007 says.
 * Bad input, each counted and never changing the output: an NMT frame of dlc != 2, an unknown
 * command or one for another node (ignored); a SYNC of the wrong length (EMCY 0x8240, not a
 * cycle) or, with the counter, a repeated or out-of-range counter (not a cycle); an RPDO shorter
 * or longer than its mapping (EMCY 0x8210 / 0x8220, not applied); an RPDO value outside its
 * object's limits (that object not written); every SDO refusal (co_sdo_server.h). A
 * communication error ends (EMCY 0x0000, "no error", once no error is left) when its cause is
 * gone: the heartbeat is back, the RPDO arrives, a PDO or SYNC of the right length arrives.
 * NMT: boot-up in pre-operational; SDO, SYNC and EMCY in pre-operational and operational, PDOs
 * in operational only, nothing but NMT and heartbeats in stopped (where a SYNC is answered with
 * no TPDO and the output off). PDO parameters and mappings are written in pre-operational only
 * (0x08000022 otherwise), a mapping only while its PDO is not valid (COB-ID bit 31) and, for an
 * entry, while its count (sub 0) is 0 (0x08000022); mapped objects must be mappable in the PDO's
 * direction with their full size (0x06040041), at most 64 bits in all (0x06040042). Reset node
 * restores every object, reset communication the 0x1000..0x1FFF ones; both send the boot-up.
 *
 * Cost per call: O(frame) for rx (plus the SDO server's O(size)); a SYNC O(RPDO objects); tick
 * O(consumers + PDOs); send_tpdos O(mapped objects). None can fail (a send error is counted).
 */
#ifndef MSGS_CANOPEN_CO_DRIVE_H
#define MSGS_CANOPEN_CO_DRIVE_H

#include <stdint.h>

#include "msgs/canopen/co.h"
#include "msgs/canopen/co_402.h"
#include "msgs/canopen/co_od.h"
#include "msgs/canopen/co_sdo_server.h"

#define CO_DRIVE_N_RPDO 4u       /**< RPDOs 1..4: 0x1400..0x1403, 0x1600..0x1603 */
#define CO_DRIVE_N_TPDO 4u       /**< TPDOs 1..4: 0x1800..0x1803, 0x1A00..0x1A03 */
#define CO_DRIVE_MAP_MAX 8u      /**< mapped objects per PDO */
#define CO_DRIVE_N_HB_CONSUMERS 2u /**< 0x1016 sub 1..2 */
#define CO_DRIVE_LABEL_MAX 24u   /**< 0x2001, characters */
#define CO_DRIVE_MODE_CST 10     /**< 0x6060: cyclic synchronous torque */
/** A quick stop active or fault reaction active ends at the next SYNC, or after this long without
 *  one (NMT stopped, or the master stopped SYNC), us. */
#define CO_DRIVE_SETTLE_US 100000u

/** The frame sender: 0 sent, anything else failed (counted in send_errors). */
typedef struct {
    int (*send)(void *ctx, const co_frame_t *f);
    void *ctx;
} co_drive_io_t;

/** PDO communication parameters (0x1400+n / 0x1800+n). */
typedef struct {
    uint32_t cob;        /**< sub 1: COB-ID (bit 31 not valid, bit 30 TPDO no RTR) */
    uint8_t type;        /**< sub 2: transmission type */
    uint16_t inhibit;    /**< sub 3 (TPDO): inhibit time, 100 us (kept, not applied) */
    uint16_t event_ms;   /**< sub 5: event timer, ms (RPDO: its deadline; TPDO 254/255: its
                              period) */
} co_drive_pdo_com_t;

/** PDO mapping (0x1600+n / 0x1A00+n). */
typedef struct {
    uint8_t n;                        /**< sub 0: number of mapped objects */
    uint32_t entry[CO_DRIVE_MAP_MAX]; /**< sub 1..8: index << 16 | sub << 8 | bits */
} co_drive_pdo_map_t;

/** The object values (the dictionary's storage; the constants are in the table only). */
typedef struct {
    /* communication profile area 0x1000..0x1FFF (reset communication restores these) */
    uint8_t error_register;                    /* 0x1001, computed */
    uint32_t cob_sync;                         /* 0x1005 */
    uint32_t cycle_us;                         /* 0x1006 (kept; the cycle clock is 0x60C2) */
    uint32_t cob_emcy;                         /* 0x1014 */
    uint32_t hb_consumer[CO_DRIVE_N_HB_CONSUMERS]; /* 0x1016 sub 1.. */
    uint16_t hb_producer_ms;                   /* 0x1017 */
    uint8_t sync_overflow;                     /* 0x1019 */
    uint8_t error_behaviour;                   /* 0x1029 sub 1 */
    co_drive_pdo_com_t rpdo_com[CO_DRIVE_N_RPDO];
    co_drive_pdo_map_t rpdo_map[CO_DRIVE_N_RPDO];
    co_drive_pdo_com_t tpdo_com[CO_DRIVE_N_TPDO];
    co_drive_pdo_map_t tpdo_map[CO_DRIVE_N_TPDO];
    /* manufacturer and device profile areas (reset node restores these too) */
    uint16_t simulated_fault;                  /* 0x2000, write only */
    char label[CO_DRIVE_LABEL_MAX];            /* 0x2001 */
    int16_t abort_option;                      /* 0x6007 */
    uint16_t error_code;                       /* 0x603F */
    uint16_t controlword;                      /* 0x6040 */
    uint16_t statusword;                       /* 0x6041, computed */
    int16_t quick_stop_option;                 /* 0x605A */
    int8_t mode;                               /* 0x6060 */
    int8_t mode_display;                       /* 0x6061 */
    int32_t position;                          /* 0x6064 */
    int32_t velocity;                          /* 0x606C */
    int16_t target_torque;                     /* 0x6071 */
    uint16_t max_torque;                       /* 0x6072 */
    uint32_t rated_torque_mnm;                 /* 0x6076 */
    int16_t torque_actual;                     /* 0x6077 */
    uint8_t ip_value;                          /* 0x60C2 sub 1 */
    int8_t ip_index;                           /* 0x60C2 sub 2 */
    int32_t additional_position;               /* 0x60E4 sub 1: the joint's absolute encoder */
} co_drive_vars_t;

/** Counters since co_drive_init; never cleared (not by NMT resets either; wrap at 2^32). */
typedef struct {
    uint32_t frames;            /**< frames offered to co_drive_rx */
    uint32_t not_ours;          /**< ... ids this node does not consume */
    uint32_t nmt_commands;      /**< NMT commands acted on */
    uint32_t nmt_other_node;    /**< NMT commands for another node (ignored) */
    uint32_t nmt_bad;           /**< NMT frames of dlc != 2 or an unknown command (ignored) */
    uint32_t boot_ups;
    uint32_t heartbeats_sent;
    uint32_t syncs;             /**< SYNCs accepted as a cycle */
    uint32_t syncs_stopped;     /**< SYNCs seen in NMT stopped (output off, no TPDO) */
    uint32_t sync_bad_len;      /**< SYNCs of the wrong length (EMCY 0x8240) */
    uint32_t sync_repeated;     /**< SYNCs repeating the last counter (not a cycle) */
    uint32_t sync_bad_counter;  /**< SYNC counters outside 1..0x1019 (not a cycle) */
    uint32_t sync_counter_jumps;/**< counters that skipped (SYNCs lost; accepted) */
    uint32_t rpdos;             /**< RPDOs received with their length */
    uint32_t rpdo_bad_len;      /**< RPDOs shorter or longer than mapped (EMCY 0x8210/0x8220) */
    uint32_t rpdo_not_operational; /**< RPDOs outside NMT operational (ignored) */
    uint32_t rpdo_values_refused;  /**< mapped values an object refused (not written) */
    uint32_t rpdo_timeouts;     /**< RPDO deadline events (EMCY 0x8250) */
    uint32_t tpdos_sent;
    uint32_t hb_received;       /**< heartbeats of a watched node */
    uint32_t hb_timeouts;       /**< heartbeat events (EMCY 0x8130) */
    uint32_t comm_reactions;    /**< 0x1029 / 0x6007 reactions carried out */
    uint32_t reaction_cycle;    /**< the first cycle (syncs + syncs_stopped, counted from 1) whose
                                     output followed the last reaction; 0: none yet */
    uint32_t emcy_sent;
    uint32_t faults;            /**< entries into fault reaction active */
    uint32_t fault_resets;      /**< transition 15 */
    uint32_t transitions[CO402_N_TRANSITIONS]; /**< per CiA 402 transition number */
    uint32_t send_errors;
} co_drive_counts_t;

/** The output of the last accepted SYNC (co_drive_output). */
typedef struct {
    uint8_t torque_on;          /**< 1: apply torque_permille; 0: the actuator off */
    int16_t torque_permille;    /**< thousandths of rated_torque_mnm, limited to +-0x6072 */
    uint32_t rated_torque_mnm;  /**< 0x6076 */
    uint8_t fault_reset;        /**< 1: a fault reset (transition 15) happened since the last
                                     output: the plant's latched faults are to be cleared */
} co_drive_output_t;

/** What co_drive_rx did with a frame. */
typedef enum {
    co_drive_rx_other = 0,       /**< anything but a SYNC */
    co_drive_rx_sync = 1,        /**< a SYNC: a cycle (co_drive_output has its output) */
    co_drive_rx_sync_refused = 2 /**< a frame on the SYNC COB-ID that is no cycle (above) */
} co_drive_rx_t;

/** Caller-owned drive; fields internal: read them through the functions. */
typedef struct {
    uint8_t node_id;
    uint8_t nmt;                 /* co_nmt_state_t */
    uint8_t state;               /* co402_state_t */
    uint8_t comm_errors;         /* active communication errors (bits, co_drive.c) */
    uint8_t plant_fault;         /* the plant's fault as last set */
    uint8_t fault_reset_pending;
    uint8_t limit_active;
    uint8_t sync_last;           /* the last SYNC counter, 0: none yet */
    uint8_t settle_armed;        /* a SYNC ended since quick stop / fault reaction active began */
    uint8_t reaction_pending;    /* a reaction since the last cycle's output */
    co_drive_io_t io;
    co_drive_vars_t v;
    co_od_t od;
    co_sdo_server_t sdo;
    uint64_t now_us;             /* the newest time seen */
    uint64_t hb_next_us;
    uint64_t last_sync_us;
    uint64_t settle_from_us;     /* when quick stop / fault reaction active began */
    struct {
        uint64_t last_us;
        uint8_t seen, lost;
    } hbc[CO_DRIVE_N_HB_CONSUMERS];
    struct {
        uint8_t data[8];
        uint8_t pending;          /* received since the last SYNC, not applied yet */
        uint8_t fresh;            /* received since the last SYNC (the deadline) */
        uint8_t seen;             /* received once: the deadline is monitored */
        uint8_t timed_out;
        uint64_t age_us;          /* on the cycle clock since the last reception */
    } rpdo[CO_DRIVE_N_RPDO];
    struct {
        uint8_t count;            /* SYNCs since the last transmission */
        uint8_t due;
        uint64_t next_us;         /* types 254/255: the next event-timer transmission */
    } tpdo[CO_DRIVE_N_TPDO];
    co_drive_output_t out;
    co_drive_counts_t counts;
} co_drive_t;

/** Node node_id (1..127), frames through *io (copied). Not on the bus yet: co_drive_boot. Returns
 *  0, or -1 for a node id outside 1..127 or a dictionary table that co_od_check refuses. */
int co_drive_init(co_drive_t *self, uint8_t node_id, const co_drive_io_t *io);

/** Power-on: every object to its default, the state machine to switch on disabled (transitions
 *  0, 1), the boot-up frame, NMT pre-operational. */
void co_drive_boot(co_drive_t *self, uint64_t now_us);

/** One frame from the bus received at now_us (any id). */
co_drive_rx_t co_drive_rx(co_drive_t *self, const co_frame_t *f, uint64_t now_us);

/** Time passes: heartbeat production, the heartbeat consumers, the SDO timeout, TPDO event
 *  timers, and the end of a quick stop or fault reaction without SYNC (CO_DRIVE_SETTLE_US). Call
 *  it at least every millisecond or so; rx calls it too. */
void co_drive_tick(co_drive_t *self, uint64_t now_us);

/** The actual values for the TPDOs and SDO: position (increments), velocity (increments/s), and
 *  the plant's fault (non-zero: a latched plant fault; its rising edge faults the drive, EMCY
 *  0x5000). */
void co_drive_set_actual(co_drive_t *self, int32_t position, int32_t velocity, int plant_fault);

/** The additional position actual value 0x60E4 sub 1 (CiA 402's second feedback): the bench
 *  puts the joint's absolute encoder there, its count (the Gray word decoded, 0..2^bits - 1),
 *  beside the motor-side increments of 0x6064 (docs/canopen.md). */
void co_drive_set_additional(co_drive_t *self, int32_t position);

/** Sends the TPDOs the last SYNC marked due, with the values of now. */
void co_drive_send_tpdos(co_drive_t *self, uint64_t now_us);

/** The output of the last accepted SYNC (off before the first); reading it clears fault_reset. */
void co_drive_output(co_drive_t *self, co_drive_output_t *out);

co_nmt_state_t co_drive_nmt(const co_drive_t *self);
co402_state_t co_drive_state(const co_drive_t *self);
const co_drive_vars_t *co_drive_vars(const co_drive_t *self);
const co_drive_counts_t *co_drive_counts(const co_drive_t *self);
const co_sdo_server_counts_t *co_drive_sdo_counts(const co_drive_t *self);

/** The drive's dictionary table (co_drive_od.c) and its length, for the EDS writer and the
 *  tests. */
const co_od_entry_t *co_drive_od_table(uint16_t *n);

#endif /* MSGS_CANOPEN_CO_DRIVE_H */
