/*
 * firmware/app/ctl_op_space.h - operational-space laws of the two-link arm, Problems 8.15 (PD with
 * gravity compensation) and 8.16 (inverse dynamics), ctl_op_space.c: their configuration, state
 * and descriptor. Uses the shared arm block (ctl_common.h).
 */
#ifndef FIRMWARE_APP_CTL_OP_SPACE_H
#define FIRMWARE_APP_CTL_OP_SPACE_H

#include "firmware/app/app_defs.h"
#include "firmware/core/traj.h"

/* The desired tip path p_d(t) (base frame, m), with its velocity and acceleration:
 *   hold  p_d = p0 for every t (a set-point: Problem 8.15);
 *   line  the segment p0 -> p1 (book eq. 4.34, Problem 4.7), path coordinate s(t) a trapezoid
 *         (eq. 4.8) from 0 to |p1 - p0| in tf_s with cruise speed sd_c_m_s, starting at t0_s;
 *   arc   the circular arc about c from p0, turning by span_rad (> 0 counter-clockwise; radius
 *         |p0 - c|; book eq. 4.39, Problem 4.8), s(t) as for the line with length rho |span|.
 * Before t0_s the path's start at rest, after t0_s + tf_s its end at rest. firmware/core/traj.h
 * (traj_line_f32, traj_arc_f32) generates it. */
typedef enum {
    app_tip_hold = 0,
    app_tip_line = 1,
    app_tip_arc = 2
} app_tip_path_t;

/* Ranges checked by the law's init (app_err_gain): all finite; kp, kd in [0, 1e6]; fv in [0, 1e4];
 * |p0|, |p1|, |c| components <= 10 m; |span| <= 2 pi; t0_s in [0, 1e6]; for line and arc the
 * trapezoid must be feasible (traj.h: L / tf < sd_c <= 2 L / tf; app_err_traj) and the arc's
 * radius and span non-zero. Units of the gains: 8.15 K_P N/m, K_D N s/m (a tip force);
 * 8.16 K_P 1/s^2, K_D 1/s (a tip acceleration). */
typedef struct {
    float kp[2];                     /* K_P diagonal (x, y) */
    float kd[2];                     /* K_D diagonal (x, y) */
    float fv_nm_s_rad[APP_N_JOINTS]; /* 8.16: the model's joint viscous friction F_v in n(q, qd) */
    app_tip_path_t path;
    float p0_m[2];                   /* hold point; start of the line and the arc */
    float p1_m[2];                   /* end of the line */
    float c_m[2];                    /* centre of the arc */
    float span_rad;                  /* angle the arc turns by */
    float t0_s;                      /* start of the motion, s */
    float tf_s;                      /* duration of the motion, s */
    float sd_c_m_s;                  /* cruise tip speed |sdot_c|, m/s */
} app_op_cfg_t;

/* State: the path generator and, for logging, the tip quantities of the last period. */
typedef struct {
    traj_line_f32_t line;
    traj_arc_f32_t arc;
    float p_m[2];    /* monitor: tip position from the measured q, base frame */
    float p_d_m[2];  /* monitor: desired tip position */
    float e_m[2];    /* monitor: p_d - p */
} app_op_state_t;

#ifndef APP_LAWS_OP_SPACE /* linked in this image (app_laws.h) */
#define APP_LAWS_OP_SPACE APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_OP_SPACE(K, CFG, STATE, KEYS) \
    K(op_pd_gravity, 1, 0) /* Problem 8.15: operational-space PD + gravity compensation */ \
    K(op_inverse_dynamics, 1, 0) /* Problem 8.16: operational-space inverse dynamics */ \
    CFG(app_op_cfg_t, op) \
    STATE(app_op_state_t, op) \
    KEYS(app_keys_op_space)

#endif /* FIRMWARE_APP_CTL_OP_SPACE_H */
