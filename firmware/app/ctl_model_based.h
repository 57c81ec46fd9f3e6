/*
 * firmware/app/ctl_model_based.h - model-based joint-space laws, Problems 8.10, 8.12, 8.13, 8.14
 * (ctl_model_based.c): their
 * configuration, state and table entries. Uses the shared arm block (ctl_common.h).
 */
#ifndef FIRMWARE_APP_CTL_MODEL_BASED_H
#define FIRMWARE_APP_CTL_MODEL_BASED_H

#include "firmware/app/app_defs.h"
#include "firmware/app/app_keys.h"
#include "firmware/core/arm2.h"

/* Model-based joint-space laws (Problems 8.10, 8.12, 8.13, 8.14; ctl_model_based.c, which lists
 * what each law uses). Their output is the joint-side torque (wire_mode_torque, N m): for them
 * servo[j].u_max is the torque clamp, N m. Ranges checked by the law's init (app_err_gain): all
 * finite; kp, kd in [0, 1e5] (kd > 0 for the laws that use it); lambda in [0, 1e3] 1/s; fv in
 * [0, 1e4]; rho in [0, 1e4]; eps in (0, 10]; p_lyap in (0, 1e3]; k_pi in (0, 1e6]. */
typedef struct {
    float kp[APP_N_JOINTS];          /* K_P diagonal: 8.10 N m/rad; 8.12, 8.13 1/s^2 */
    float kd[APP_N_JOINTS];          /* K_D diagonal: 8.10, 8.14 N m s/rad; 8.12, 8.13 1/s */
    float lambda_1_s[APP_N_JOINTS];  /* Lambda diagonal of Slotine-Li (8.14), 1/s */
    float fv_nm_s_rad[APP_N_JOINTS]; /* controller's joint-side viscous friction estimate F_v */
    float rho_rad_s2;                /* robust gain rho (8.13), rad/s^2 */
    float eps;                       /* boundary layer thickness epsilon of ||z|| (8.13) */
    float p_lyap;                    /* P = p_lyap I of the Lyapunov equation (8.13) */
    float k_pi;                      /* K_pi = k_pi of the payload update (8.14), N m/kg^2 */
} app_mb_cfg_t;

/* State of the model-based laws (ctl_model_based.c). */
typedef struct {
    float pi0[ARM2_N_PI];          /* minimal parameters of the estimate without payload (7.4) */
    float m_load_hat_kg;           /* payload estimate (8.14 adapts it; else cfg.arm.m_load_kg) */
    float b_bar_kgm2[APP_N_JOINTS];/* constant diagonal inertia estimate B_bar (8.13) */
    float zq_1_s2[APP_N_JOINTS];   /* z = zq q~ + zqd q~dot: D^T Q of the Lyapunov solution */
    float zqd_1_s[APP_N_JOINTS];
} app_mb_state_t;

#ifndef APP_LAWS_MODEL_BASED /* linked in this image (app_laws.h) */
#define APP_LAWS_MODEL_BASED APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_MODEL_BASED(K, CFG, STATE, KEYS) \
    K(pd_gravity, 1, 0) /* Problem 8.10: PD + gravity compensation (torque) */ \
    K(inverse_dynamics, 1, 0) /* Problem 8.12: inverse dynamics (torque) */ \
    K(robust, 1, 0) /* Problem 8.13: robust, boundary layer (torque) */ \
    K(adaptive, 1, 0) /* Problem 8.14: Slotine-Li adaptive on m_L (torque) */ \
    CFG(app_mb_cfg_t, mb) \
    STATE(app_mb_state_t, mb) \
    KEYS(app_keys_model_based)

#endif /* FIRMWARE_APP_CTL_MODEL_BASED_H */
