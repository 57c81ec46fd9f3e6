/*
 * firmware/app/ctl_clik.h - closed-loop inverse kinematics as the controller's reference
 * generator (book Sect. 3.7; manual Problems 3.21 and 3.22), ctl_clik.c: the laws' configuration,
 * state and descriptor. The block is firmware/core/clik.h; this family runs it at the period and
 * turns its joint velocities into the command of a kinematic plant (joint velocity mode).
 */
#ifndef FIRMWARE_APP_CTL_CLIK_H
#define FIRMWARE_APP_CTL_CLIK_H

#include "firmware/app/app_defs.h"
#include "firmware/core/clik.h"
#include "firmware/core/traj.h"

/* Ranges checked by the laws' init (app_err_gain unless said): all finite; k[i] (i < r) in
 * (0, 1e4] with the Euler stability clik_init_f32 checks; k0 in [0, 1e4] and > 0 only with an
 * obstacle; link lengths in (0, 10] m; |x0|, |x1| components <= 10 (m or rad); obstacle radius in
 * [0, 10] m; t0_s in [0, 1e6] s, tf_s in (0, 1e4] s (app_err_traj); kq in [0, 500] 1/s; the start
 * x_d(0) reachable (app_err_traj). n_joints: clik_pinv 3 (the inverse kinematics of the start
 * posture is the three-link arm's, Sect. 2.12.1), the SCARA laws 4 (app_err_joints). */
typedef struct {
    float k[CLIK_MAX_TASK];  /* K = diag(k), 1/s: pinv r = 2 (x, y), SCARA r = 4 (x, y, z, phi) */
    float k0;                /* clik_pinv: null-space gain of (3.55); 0 = unconstrained */
    float a_m[KIN_MAX_JOINTS]; /* link lengths: planar a1..an; SCARA a1, a2 */
    uint8_t obstacle;        /* clik_pinv: 1 = the circle below is known (its distance computed
                                every period and, with k0 > 0, kept away from) */
    float obst_c_m[2];       /* its centre (base frame), m */
    float obst_r_m;          /* its radius R, m */
    float x0[CLIK_MAX_TASK]; /* x_d(0): pinv the tip (x, y); SCARA [p_x p_y p_z phi] (m, rad) */
    float x1[CLIK_MAX_TASK]; /* x_d(t_f) */
    float phi0_rad;          /* clik_pinv: the tip angle of the start posture (its inverse
                                kinematics, Sect. 2.12.1) */
    uint8_t elbow;           /* the start posture's elbow: kin_elbow_up (0) or kin_elbow_down */
    float t0_s;              /* start of the motion, s */
    float tf_s;              /* its duration t_f, s: x_d(t) = x0 + s(t) (x1 - x0), s the harmonic
                                timing law of traj_harmonic_f32 (0 -> 1) */
    float kq;                /* 1/s: u = qdot + kq (q_k - q measured), the measured joints pulled
                                to the block's posture; 0 = the block's velocity alone */
} app_clik_cfg_t;

/* State: the block, the timing law, the start posture and, for logging, the last period's task
 * quantities. */
typedef struct {
    clik_f32_t blk;
    traj_harmonic_f32_t law;
    float q_0[KIN_MAX_JOINTS];    /* the start posture (inverse kinematics of x0) */
    float x_d[CLIK_MAX_TASK];     /* monitor: x_d(t_k) */
    float x[CLIK_MAX_TASK];       /* monitor: x(q_k) of the block's posture */
    float e[CLIK_MAX_TASK];       /* monitor: e_k = x_d - x(q_k) */
    float dist_m;                 /* monitor: the obstacle distance w(q_k) (0 without one) */
    uint8_t status;               /* monitor: the last clik_status_t */
    uint8_t started;              /* a step ran since the reset */
    uint8_t ran;                  /* a step ran since the init (kept by a reset) */
    uint32_t last_cycle;          /* the period of the last step */
    uint32_t catch_up;            /* counter: periods the block stepped for without a step of the
                                     law (the port skipped them: a late wake-up) */
    uint32_t gaps;                /* counter: period jumps beyond APP_CLIK_MAX_CATCHUP (or back) */
} app_clik_state_t;

/* The most periods one step catches up on (a skipped run of the port's periods); beyond it the
 * block steps once and the jump is counted in gaps. */
#define APP_CLIK_MAX_CATCHUP 50u

#ifndef APP_LAWS_CLIK /* linked in this image (app_laws.h) */
#define APP_LAWS_CLIK APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_CLIK(K, CFG, STATE, KEYS) \
    K(clik_pinv, 1, 0)      /* Problem 3.21: planar arm, J^+ with the null-space term (3.72, 3.55) */ \
    K(clik_inverse, 1, 0)   /* Problem 3.22 a: SCARA, analytical Jacobian inverse (3.70) */ \
    K(clik_transpose, 1, 0) /* Problem 3.22 b: SCARA, analytical Jacobian transpose (3.76) */ \
    CFG(app_clik_cfg_t, clik) \
    STATE(app_clik_state_t, clik) \
    KEYS(app_keys_clik)

#endif /* FIRMWARE_APP_CTL_CLIK_H */
