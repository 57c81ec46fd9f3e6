/* msgs/canopen/co_drive_od.c - the drive's object dictionary (co_drive.h): one const table, sorted
 * by index and sub-index, over co_drive_vars_t. robot_drive.eds is written from this table
 * (tools/canopen/co_eds.c), so the two cannot differ. */
#include <stddef.h>

#include "msgs/canopen/co_drive.h"
#include "msgs/canopen/co_drive_od.h"

#define OFF(f) ((uint16_t)offsetof(co_drive_vars_t, f))
#define SZ(f) ((uint8_t)sizeof(((co_drive_vars_t *)0)->f))
#define RO CO_OD_READ
#define WO CO_OD_WRITE
#define RW (CO_OD_READ | CO_OD_WRITE)
#define PDO CO_OD_PDO
#define NID CO_OD_NODEID
#define U32MAX 0xFFFFFFFF

/* A stored entry. */
#define E(idx, sub, ot, ty, fl, f, mn, mx, df, nm, on, hk) \
    {idx, sub, ot, ty, fl, SZ(f), OFF(f), mn, mx, df, "", nm, on, hk}
/* A stored VAR. */
#define V(idx, ty, fl, f, mn, mx, df, nm, hk) E(idx, 0u, CO_OBJ_VAR, ty, fl, f, mn, mx, df, nm, nm, hk)
/* A constant integer, not stored (fl: 0 or NID). */
#define K(idx, sub, ot, ty, sz, fl, df, nm, on) \
    {idx, sub, ot, ty, CO_OD_READ | CO_OD_CONST | (fl), sz, CO_OD_NO_STORAGE, df, df, df, "", nm, on, NULL}
/* A constant string. */
#define S(idx, str, nm) \
    {idx, 0u, CO_OBJ_VAR, co_type_vstring, CO_OD_READ | CO_OD_CONST, (uint8_t)(sizeof str - 1u), \
     CO_OD_NO_STORAGE, 0, 0, 0, str, nm, nm, NULL}

#define RCOM(k, nstr) "RPDO " nstr " communication parameter"
#define TCOM(k, nstr) "TPDO " nstr " communication parameter"
#define RMAP(nstr) "RPDO " nstr " mapping parameter"
#define TMAP(nstr) "TPDO " nstr " mapping parameter"

/* RPDO k + 1 communication: sub 0 (5), 1 COB-ID, 2 transmission type, 5 event timer (deadline). */
#define RPDO_COM(k, nstr, cob0, ev)                                                                  \
    K(0x1400u + (k), 0u, CO_OBJ_RECORD, co_type_u8, 1u, 0u, 5, "Highest sub-index supported",      \
      RCOM(k, nstr)),                                                                               \
    E(0x1400u + (k), 1u, CO_OBJ_RECORD, co_type_u32, RW | NID, rpdo_com[k].cob, 0, U32MAX, cob0,     \
      "COB-ID used by RPDO", RCOM(k, nstr), co_drive_hook_pdo_com),                                 \
    E(0x1400u + (k), 2u, CO_OBJ_RECORD, co_type_u8, RW, rpdo_com[k].type, 0, 255, 1,                \
      "Transmission type", RCOM(k, nstr), co_drive_hook_pdo_com),                                   \
    E(0x1400u + (k), 5u, CO_OBJ_RECORD, co_type_u16, RW, rpdo_com[k].event_ms, 0, 65535, ev,        \
      "Event timer", RCOM(k, nstr), co_drive_hook_pdo_com)

/* TPDO k + 1 communication: sub 0 (5), 1 COB-ID, 2 transmission type, 3 inhibit time, 5 event
 * timer. */
#define TPDO_COM(k, nstr, cob0)                                                                      \
    K(0x1800u + (k), 0u, CO_OBJ_RECORD, co_type_u8, 1u, 0u, 5, "Highest sub-index supported",      \
      TCOM(k, nstr)),                                                                               \
    E(0x1800u + (k), 1u, CO_OBJ_RECORD, co_type_u32, RW | NID, tpdo_com[k].cob, 0, U32MAX, cob0,     \
      "COB-ID used by TPDO", TCOM(k, nstr), co_drive_hook_pdo_com),                                 \
    E(0x1800u + (k), 2u, CO_OBJ_RECORD, co_type_u8, RW, tpdo_com[k].type, 0, 255, 1,                \
      "Transmission type", TCOM(k, nstr), co_drive_hook_pdo_com),                                   \
    E(0x1800u + (k), 3u, CO_OBJ_RECORD, co_type_u16, RW, tpdo_com[k].inhibit, 0, 65535, 0,          \
      "Inhibit time", TCOM(k, nstr), co_drive_hook_pdo_com),                                        \
    E(0x1800u + (k), 5u, CO_OBJ_RECORD, co_type_u16, RW, tpdo_com[k].event_ms, 0, 65535, 0,         \
      "Event timer", TCOM(k, nstr), co_drive_hook_pdo_com)

/* One mapping entry s (1..8) of PDO k + 1 of the mapping base (0x1600 / 0x1A00). */
#define ME(base, arr, k, s, on, df)                                                                 \
    E((base) + (k), s, CO_OBJ_RECORD, co_type_u32, RW, arr[k].entry[(s) - 1], 0, U32MAX, df,        \
      "Application object " #s, on, co_drive_hook_pdo_map)
/* The mapping of PDO k + 1: sub 0 (the count, n0 by default), entries 1..8 (m1..m3, then 0). */
#define MAP(base, arr, k, on, n0, m1, m2, m3)                                                       \
    E((base) + (k), 0u, CO_OBJ_RECORD, co_type_u8, RW, arr[k].n, 0, CO_DRIVE_MAP_MAX, n0,           \
      "Number of mapped application objects in PDO", on, co_drive_hook_pdo_map),                    \
    ME(base, arr, k, 1, on, m1), ME(base, arr, k, 2, on, m2), ME(base, arr, k, 3, on, m3),          \
    ME(base, arr, k, 4, on, 0), ME(base, arr, k, 5, on, 0), ME(base, arr, k, 6, on, 0),             \
    ME(base, arr, k, 7, on, 0), ME(base, arr, k, 8, on, 0)

/* Default mappings: RPDO1 = controlword + target torque (4 bytes); TPDO1 = statusword + torque
 * actual + position actual (8 bytes); TPDO2 = velocity actual (4 bytes). */
#define M_CW 0x60400010
#define M_TT 0x60710010
#define M_SW 0x60410010
#define M_TA 0x60770010
#define M_PA 0x60640020
#define M_VA 0x606C0020

static const co_od_entry_t table[] = {
    K(0x1000u, 0u, CO_OBJ_VAR, co_type_u32, 4u, 0u, 0x00020192, "Device type", "Device type"),
    V(0x1001u, co_type_u8, RO | PDO, error_register, 0, 255, 0, "Error register", NULL),
    V(0x1005u, co_type_u32, RW, cob_sync, 0, U32MAX, 0x80, "COB-ID SYNC", co_drive_hook_cob_sync),
    V(0x1006u, co_type_u32, RW, cycle_us, 0, U32MAX, 0, "Communication cycle period", NULL),
    S(0x1008u, "robot-bench CiA 402 drive", "Manufacturer device name"),
    S(0x1009u, "host_sim", "Manufacturer hardware version"),
    S(0x100Au, "1.0", "Manufacturer software version"),
    V(0x1014u, co_type_u32, RW | NID, cob_emcy, 0, U32MAX, 0x80, "COB-ID EMCY",
      co_drive_hook_cob_emcy),
    K(0x1016u, 0u, CO_OBJ_ARRAY, co_type_u8, 1u, 0u, CO_DRIVE_N_HB_CONSUMERS,
      "Highest sub-index supported", "Consumer heartbeat time"),
    E(0x1016u, 1u, CO_OBJ_ARRAY, co_type_u32, RW, hb_consumer[0], 0, 0x007FFFFF, 0,
      "Consumer heartbeat time 1", "Consumer heartbeat time", co_drive_hook_hb_consumer),
    E(0x1016u, 2u, CO_OBJ_ARRAY, co_type_u32, RW, hb_consumer[1], 0, 0x007FFFFF, 0,
      "Consumer heartbeat time 2", "Consumer heartbeat time", co_drive_hook_hb_consumer),
    V(0x1017u, co_type_u16, RW, hb_producer_ms, 0, 65535, 0, "Producer heartbeat time",
      co_drive_hook_hb_producer),
    K(0x1018u, 0u, CO_OBJ_RECORD, co_type_u8, 1u, 0u, 4, "Highest sub-index supported",
      "Identity object"),
    K(0x1018u, 1u, CO_OBJ_RECORD, co_type_u32, 4u, 0u, 0x00000000, "Vendor-ID", "Identity object"),
    K(0x1018u, 2u, CO_OBJ_RECORD, co_type_u32, 4u, 0u, 0x00000402, "Product code",
      "Identity object"),
    K(0x1018u, 3u, CO_OBJ_RECORD, co_type_u32, 4u, 0u, 0x00010000, "Revision number",
      "Identity object"),
    K(0x1018u, 4u, CO_OBJ_RECORD, co_type_u32, 4u, NID, 0, "Serial number", "Identity object"),
    V(0x1019u, co_type_u8, RW, sync_overflow, 0, 240, 0, "Synchronous counter overflow value",
      co_drive_hook_sync_overflow),
    K(0x1029u, 0u, CO_OBJ_ARRAY, co_type_u8, 1u, 0u, 1, "Highest sub-index supported",
      "Error behavior"),
    E(0x1029u, 1u, CO_OBJ_ARRAY, co_type_u8, RW, error_behaviour, 0, 2, 0, "Communication error",
      "Error behavior", NULL),
    K(0x1200u, 0u, CO_OBJ_RECORD, co_type_u8, 1u, 0u, 2, "Highest sub-index supported",
      "SDO server parameter"),
    K(0x1200u, 1u, CO_OBJ_RECORD, co_type_u32, 4u, NID, 0x600, "COB-ID client to server",
      "SDO server parameter"),
    K(0x1200u, 2u, CO_OBJ_RECORD, co_type_u32, 4u, NID, 0x580, "COB-ID server to client",
      "SDO server parameter"),
    RPDO_COM(0, "1", 0x200, 100),
    RPDO_COM(1, "2", 0x80000300, 0),
    RPDO_COM(2, "3", 0x80000400, 0),
    RPDO_COM(3, "4", 0x80000500, 0),
    MAP(0x1600u, rpdo_map, 0, RMAP("1"), 2, M_CW, M_TT, 0),
    MAP(0x1600u, rpdo_map, 1, RMAP("2"), 0, 0, 0, 0),
    MAP(0x1600u, rpdo_map, 2, RMAP("3"), 0, 0, 0, 0),
    MAP(0x1600u, rpdo_map, 3, RMAP("4"), 0, 0, 0, 0),
    TPDO_COM(0, "1", 0x40000180),
    TPDO_COM(1, "2", 0x40000280),
    TPDO_COM(2, "3", 0xC0000380),
    TPDO_COM(3, "4", 0xC0000480),
    MAP(0x1A00u, tpdo_map, 0, TMAP("1"), 3, M_SW, M_TA, M_PA),
    MAP(0x1A00u, tpdo_map, 1, TMAP("2"), 1, M_VA, 0, 0),
    MAP(0x1A00u, tpdo_map, 2, TMAP("3"), 0, 0, 0, 0),
    MAP(0x1A00u, tpdo_map, 3, TMAP("4"), 0, 0, 0, 0),
    V(0x2000u, co_type_u16, WO, simulated_fault, 0, 65535, 0, "Simulated fault",
      co_drive_hook_sim_fault),
    {0x2001u, 0u, CO_OBJ_VAR, co_type_vstring, RW, SZ(label), OFF(label), 0, 0, 0, "",
     "Drive label", "Drive label", NULL},
    V(0x6007u, co_type_i16, RW, abort_option, 0, 3, 1, "Abort connection option code", NULL),
    V(0x603Fu, co_type_u16, RO | PDO, error_code, 0, 65535, 0, "Error code", NULL),
    V(0x6040u, co_type_u16, RW | PDO, controlword, 0, 65535, 0, "Controlword",
      co_drive_hook_controlword),
    V(0x6041u, co_type_u16, RO | PDO, statusword, 0, 65535, 0x0240, "Statusword", NULL),
    V(0x605Au, co_type_i16, RW, quick_stop_option, 0, 8, 2, "Quick stop option code", NULL),
    V(0x6060u, co_type_i8, RW | PDO, mode, -128, 127, 0, "Modes of operation", co_drive_hook_mode),
    V(0x6061u, co_type_i8, RO | PDO, mode_display, -128, 127, 0, "Modes of operation display",
      NULL),
    V(0x6064u, co_type_i32, RO | PDO, position, INT32_MIN, INT32_MAX, 0, "Position actual value",
      NULL),
    V(0x606Cu, co_type_i32, RO | PDO, velocity, INT32_MIN, INT32_MAX, 0, "Velocity actual value",
      NULL),
    V(0x6071u, co_type_i16, RW | PDO, target_torque, INT16_MIN, INT16_MAX, 0, "Target torque",
      NULL),
    V(0x6072u, co_type_u16, RW, max_torque, 0, 32767, 32767, "Max torque", NULL),
    V(0x6076u, co_type_u32, RW, rated_torque_mnm, 1, 100000000, 100000, "Motor rated torque", NULL),
    V(0x6077u, co_type_i16, RO | PDO, torque_actual, INT16_MIN, INT16_MAX, 0,
      "Torque actual value", NULL),
    K(0x60C2u, 0u, CO_OBJ_RECORD, co_type_u8, 1u, 0u, 2, "Highest sub-index supported",
      "Interpolation time period"),
    E(0x60C2u, 1u, CO_OBJ_RECORD, co_type_u8, RW, ip_value, 1, 255, 1,
      "Interpolation time period value", "Interpolation time period", NULL),
    E(0x60C2u, 2u, CO_OBJ_RECORD, co_type_i8, RW, ip_index, -6, 0, -3, "Interpolation time index",
      "Interpolation time period", NULL),
    K(0x60E4u, 0u, CO_OBJ_ARRAY, co_type_u8, 1u, 0u, 1, "Highest sub-index supported",
      "Additional position actual value"),
    E(0x60E4u, 1u, CO_OBJ_ARRAY, co_type_i32, RO | PDO, additional_position, INT32_MIN,
      INT32_MAX, 0, "Additional position actual value 1", "Additional position actual value",
      NULL),
    K(0x6502u, 0u, CO_OBJ_VAR, co_type_u32, 4u, 0u, 0x00000200, "Supported drive modes",
      "Supported drive modes"),
};

const co_od_entry_t *co_drive_od_table(uint16_t *n)
{
    *n = (uint16_t)(sizeof table / sizeof table[0]);
    return table;
}
