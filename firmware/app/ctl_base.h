/*
 * firmware/app/ctl_base.h - differential-drive base regulators, Problems 11.16, 11.18 with the
 * 11.17 odometry
 * (ctl_base.c): their configuration, state and table entries.
 */
#ifndef FIRMWARE_APP_CTL_BASE_H
#define FIRMWARE_APP_CTL_BASE_H

#include "firmware/app/app_defs.h"
#include "firmware/app/app_keys.h"
#include "firmware/core/odom.h"

/* The plan player's bound: a plan file's maximum (docs/planning.md: 128 primitives, 1.5 KB as
 * 12 B each), so any plan the planners write fits. */
#define APP_BASE_MAX_PRIMS 128u
#define APP_BASE_PRIM_MAX_TICKS 3600000u /* one primitive lasts at most 1 h of 1 ms ticks */

/* One motion primitive: constant (v, w) over a whole number of 1 ms ticks. */
typedef struct {
    float v_m_s;
    float w_rad_s;
    uint32_t ticks;
} app_base_prim_t;

/* Differential-drive base regulators (Problems 11.16, 11.18 with the odometry of 11.17;
 * ctl_base.c). Joint 1 = left wheel, joint 2 = right wheel; output wheel speed set-points
 * (wire_mode_velocity, rad/s; servo[j].u_max is the wheel-speed clamp). The regulators and the
 * odometry run every ts_ticks periods of the 1 kHz tick (T_s = ts_ticks * 1 ms; 10: 0.01 s,
 * 100: 0.1 s) and the wheel commands are held in between. Destination: the origin, theta = 0.
 * Ranges (init, app_err_gain): r, d, counts_per_rev as odom_cfg_t; method euler|rk2|exact;
 * ts_ticks in 1..1000; pose0 finite, |x|, |y| <= 1e3 m; k1, k2 in (0, 100], k3 in [0, 100]. */
typedef struct {
    float r_m;                 /* wheel radius */
    float d_m;                 /* track */
    uint32_t counts_per_rev;   /* wheel encoder counts per wheel turn */
    uint8_t odom_method;       /* odom_method_t (firmware/core/odom.h) */
    uint32_t ts_ticks;
    float pose0[3];            /* known start posture x_m, y_m, theta_rad (odometry origin) */
    float k1;                  /* 11.16: v gain (1/s); 11.18: k_1 (1/s) */
    float k2;                  /* 11.16: w gain (1/s); 11.18: k_2 (1/s) */
    float k3;                  /* 11.18: k_3 (dimensionless) */
    /* base_play (11.13, 12.8): the plan's primitives, played one after the other from reset,
     * open loop; filled by the host port from a plan file ([plan] file, ctl_plan.h), never by a
     * scenario key. n_prims in 1..APP_BASE_MAX_PRIMS, each duration 1..APP_BASE_PRIM_MAX_TICKS
     * ticks, v and w finite with |v| <= 1e3 m/s, |w| <= 1e3 rad/s (init, app_err_traj). */
    uint32_t n_prims;
    app_base_prim_t prims[APP_BASE_MAX_PRIMS];
} app_base_cfg_t;

/* State of the base regulators. */
typedef struct {
    odom_f32_t odom;
    uint32_t tick;             /* 1 ms periods since reset */
    float v_m_s;               /* unicycle command held over the T_s period */
    float w_rad_s;
    float w_wheel_rad_s[APP_N_JOINTS]; /* wheel set-points held (left, right) */
    float rho_in_m;            /* goal band (ctl_base.c): entered below rho_in_m, left above */
    float rho_out_m;           /*   rho_out_m; both from the odometry's resolution at init */
    uint8_t at_goal;           /* 1: inside the goal band (v = 0; heading-only or stop) */
    uint32_t prim;             /* base_play: the primitive being played (n_prims: done, stop) */
    uint32_t prim_tick;        /* base_play: ticks of it already played */
} app_base_state_t;

#ifndef APP_LAWS_BASE /* linked in this image (app_laws.h) */
#define APP_LAWS_BASE APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_BASE(K, CFG, STATE, KEYS) \
    K(base_posture, 1, 0) /* Problem 11.18: posture regulator of the base */ \
    K(base_cartesian, 1, 0) /* Problem 11.16: Cartesian regulator of the base */ \
    K(base_play, 1, 0) /* Problems 11.13, 12.8: the plan's primitives, open loop */ \
    CFG(app_base_cfg_t, base) \
    STATE(app_base_state_t, base) \
    KEYS(app_keys_base)

#endif /* FIRMWARE_APP_CTL_BASE_H */
