/*
 * msgs/link/link_canopen.h - what the canopen+ backend of link.h (msgs/link/link_canopen.c) tells
 * about itself beyond link_stats_t: its own counters and those of its drives, for the
 * simulator's sim-stats.json ("canopen", docs/canopen.md lists the keys).
 *
 * OS code (stdio), as the rest of msgs/link/.
 */
#ifndef MSGS_LINK_LINK_CANOPEN_H
#define MSGS_LINK_LINK_CANOPEN_H

#include <stdint.h>
#include <stdio.h>

#include "msgs/link/link.h"

/** The backend's counters since link_open; never cleared (wrap at 2^32). */
typedef struct {
    uint32_t frames_received;  /**< frames read from the transport (every id) */
    uint32_t frames_sent;      /**< frames the drives sent */
    uint32_t cycles;           /**< SYNCs every drive took as a cycle: the commands yielded */
    uint32_t syncs_not_cycles; /**< SYNC frames a drive refused (no command, the plant not moved) */
    uint32_t cmds_refused;     /**< controller: commands sent before the start-up ended (link_error) */
    uint32_t not_torque;       /**< controller: joints commanded in a mode other than torque or off
                                    (sent as target torque 0) */
    uint32_t fault_events;     /**< controller: the master's fault events (link_stats_t.drive_faults) */
} link_canopen_counts_t;

/** 1 when the link is a canopen+ link (open), else 0. */
int link_is_canopen(const link_t *self);

/** The "canopen" object of sim-stats.json: the node ids, the backend's counters and per node its
 *  NMT and CiA 402 state, statusword, 0x603F, 0x1001, every co_drive_counts_t counter and the SDO
 *  server's, the aborts per code. In the controller's role (controller-stats.json) the master's:
 *  its phase, start-up time, every co_master_counts_t counter, per drive its statusword, NMT
 *  state, latched faults and last EMCY. Nothing when the link is not a canopen+ link. */
void link_canopen_write_json(FILE *f, const link_t *self);

#endif /* MSGS_LINK_LINK_CANOPEN_H */
