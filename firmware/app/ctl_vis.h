/*
 * firmware/app/ctl_vis.h - visual servoing with the eye-in-hand camera of the SCARA (book
 * Chapter 10; manual Problems 10.4, 10.5, 10.8-10.11), ctl_vis.c: the laws' configuration, state
 * and descriptor. The features, interaction matrices and the pose estimator are
 * firmware/core/vis.h; the arm's kinematics firmware/core/kin.h.
 */
#ifndef FIRMWARE_APP_CTL_VIS_H
#define FIRMWARE_APP_CTL_VIS_H

#include "firmware/app/app_defs.h"
#include "firmware/core/kin.h"
#include "firmware/core/vis.h"

/* Ranges checked by the laws' init (app_err_gain): all finite; link lengths in (0, 10] m; |x_do|
 * components <= 10 (m, rad) with x_do[2] (the desired depth) in [0.01, 10] m; object points
 * |p| <= 10 m, not on one line with the optical axis; k_s in (0, 1e4] with the estimator's Euler
 * bound k_s T_s < 2; k (the resolved-velocity gains) in (0, 100] 1/s; kp, kd in [0, 1e5]; m3_kg
 * in [0, 1e3]; g in [0, 100]; image_hold_periods in 1..1000; n_joints 4 (app_err_joints). */
typedef struct {
    uint8_t features;       /* vis_points (0) or vis_segment (1): what IBVS servos on and what
                               the PBVS estimator measures */
    float a_m[2];           /* the SCARA's a1, a2 (its kinematics, kin.h) */
    float x_do[VIS_NS];     /* the desired pose of the object relative to the camera
                               [o_x o_y o_z phi]: PBVS's reference; IBVS's s_d = s(x_do) and its
                               depth z_d = x_do[2] of the approximate L_s(s, z_d) */
    float obj_p_m[2][3];    /* the object's two points in its frame (m) */
    float k_s[VIS_NS];      /* the estimator's K_s = diag (1/s) */
    float x_est0[VIS_NS];   /* the estimate's start x^(0) */
    float k[VIS_NS];        /* the resolved-velocity laws' K = diag (1/s) */
    float kp[VIS_NS];       /* the PD laws' K_P (PBVS) or K_Ps (IBVS) */
    float kd[VIS_NS];       /* their K_D or K_Ds */
    float m3_kg;            /* the gravity compensation: the mass that joint 3 carries (kg) */
    float g_m_s2;           /* gravity (z_0 points down: holding it takes u_3 = -m3 g) */
    uint16_t image_hold_periods; /* a camera image older than this (no new frame for this many
                                    periods) latches APP_FAULT_IMAGE */
} app_vis_cfg_t;

/* State: the estimator and, for the monitor, the last period's quantities. */
typedef struct {
    vis_est_f32_t est;
    kin_scara_f32_t scara;
    float s_d[VIS_NS];      /* the desired features s(x_do) */
    float s[VIS_NS];        /* the measured features of the last image */
    float e[VIS_NS];        /* the law's error (PBVS x~ = x_do - x^, IBVS e_s = s_d - s) */
    uint8_t have_s;         /* s holds an image's features */
    uint8_t status;         /* the last vis_status_t of the estimator or the law's solve */
    uint32_t held;          /* law steps held: a singular J (u = 0 for the rate laws) */
} app_vis_state_t;

#ifndef APP_LAWS_VIS /* linked in this image (app_laws.h) */
#define APP_LAWS_VIS APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_VIS(K, CFG, STATE, KEYS) \
    K(vis_estimate, 1, 0)  /* Problems 10.4, 10.5: the pose estimator alone, the arm at rest */ \
    K(vis_pbvs_pd, 1, 0)   /* Problem 10.8: position-based, PD with gravity compensation */ \
    K(vis_pbvs_rv, 1, 0)   /* Problem 10.9: position-based, resolved velocity */ \
    K(vis_ibvs_pd, 1, 0)   /* Problem 10.10: image-based, PD with gravity compensation */ \
    K(vis_ibvs_rv, 1, 0)   /* Problem 10.11: image-based, resolved velocity */ \
    CFG(app_vis_cfg_t, vis) \
    STATE(app_vis_state_t, vis) \
    KEYS(app_keys_vis)

#endif /* FIRMWARE_APP_CTL_VIS_H */
