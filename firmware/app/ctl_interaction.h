/*
 * firmware/app/ctl_interaction.h - interaction laws, Problems 9.3 impedance and 9.10 hybrid
 * force/motion (ctl_interaction.c):
 * their configuration, state and table entries. Uses the shared arm block (ctl_common.h).
 */
#ifndef FIRMWARE_APP_CTL_INTERACTION_H
#define FIRMWARE_APP_CTL_INTERACTION_H

#include "firmware/app/app_defs.h"
#include "firmware/app/app_keys.h"
#include "firmware/core/traj.h"

/* Interaction laws (Problems 9.3 impedance, 9.10 hybrid force/motion; ctl_interaction.c). Output:
 * joint-side torque (wire_mode_torque, N m; servo[j].u_max is the torque clamp). Geometry: the
 * rotated base frame of the plane, x_c = [cos a, sin a] (along the plane, the path direction),
 * y_c = [-sin a, cos a] (outward normal); a = plane_angle_rad. Desired tip path
 * p_d(t) = p0 + s(t) x_c + y_off y_c with s(t) a trapezoid (book eq. 4.8) from 0 to path_len_m,
 * cruise |sdot_c| = path_vel_m_s, starting at path_t0_s. Forces: f_d_n and the logged lambda are
 * the force of the tip ON the plane along y_c (manual 9.3/9.10: f_e = K (o_e - o_r)); the sensor
 * (force_raw * force_lsb_n) reads the opposite, the force of the plane on the tip.
 * Ranges (init, app_err_gain): all finite; |a| <= 2pi; |p0| <= 10 m; path_len_m in [0, 10]
 * (0: hold p0); the trapezoid feasible (traj.h); md > 0 (<= 1e4); kd, kp in [0, 1e6];
 * kp_nu, ki_nu, kd_lambda, kp_lambda in [0, 1e4]; |f_d| <= 1e4 N; k_env_hat in (0, 1e8] N/m
 * (hybrid only); fv in [0, 1e4]; force_lsb_n in (0, 100]; |y_off| <= 1 m. */
typedef struct {
    float plane_angle_rad;
    float p0_m[2];
    float path_len_m;
    float path_tf_s;
    float path_vel_m_s;
    float path_t0_s;
    float y_off_m;             /* 9.3: desired offset along y_c (< 0: into the plane) */
    float md_kg[2];            /* 9.3: M_d^c = diag(m_dx, m_dy), kg */
    float kd_n_s_m[2];         /* 9.3: K_D^c, N s/m */
    float kp_n_m[2];           /* 9.3: K_P^c, N/m */
    float kp_nu_1_s;           /* 9.10: velocity PI along x_c, k_Pnu (1/s) */
    float ki_nu_1_s2;          /* 9.10: k_Inu (1/s^2) */
    float kd_lambda_1_s;       /* 9.10: force loop k_Dlambda (1/s) */
    float kp_lambda_1_s2;      /* 9.10: k_Plambda (1/s^2) */
    float f_d_n;               /* 9.10: desired force along y_c, N (manual: -50) */
    float k_env_hat_n_m;       /* 9.10: plane stiffness estimate 1/c_hat, N/m */
    float fv_nm_s_rad[APP_N_JOINTS]; /* controller's joint viscous friction estimate F_v */
    float force_lsb_n;         /* N per count of wire_state_t.force_raw */
} app_ix_cfg_t;

/* State of the interaction laws; the monitor fields are for logging. */
typedef struct {
    traj_trap_f32_t path;      /* s(t) */
    float xc[2];               /* x_c, y_c unit vectors (base frame) */
    float yc[2];
    float int_e_nu_m;          /* 9.10: integral of the velocity error along x_c, m */
    float p_m[2];              /* monitor: tip position, base frame */
    float p_d_m[2];            /* monitor: desired tip position */
    float f_tip_n[2];          /* monitor: measured force of the plane on the tip, base frame */
    float e_c_m[2];            /* monitor: position error p_d - p in (x_c, y_c) */
    float e_nu_m_s;            /* monitor: 9.10 velocity error along x_c */
    float lambda_n;            /* monitor: force of the tip on the plane along y_c */
} app_ix_state_t;

#ifndef APP_LAWS_INTERACTION /* linked in this image (app_laws.h) */
#define APP_LAWS_INTERACTION APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_INTERACTION(K, CFG, STATE, KEYS) \
    K(impedance, 1, 0) /* Problem 9.3: impedance control (torque) */ \
    K(hybrid, 1, 0) /* Problem 9.10: hybrid force/motion (torque) */ \
    CFG(app_ix_cfg_t, ix) \
    STATE(app_ix_state_t, ix) \
    KEYS(app_keys_interaction)

#endif /* FIRMWARE_APP_CTL_INTERACTION_H */
