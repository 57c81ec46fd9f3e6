/*
 * firmware/app/ctl_ct_ff.h - Problem 8.11 computed-torque feedforward on the 8.5 joint servos
 * (ctl_ct_ff.c): its motor data,
 * its state and its table entries. Uses the shared servo and arm blocks (ctl_common.h).
 */
#ifndef FIRMWARE_APP_CTL_CT_FF_H
#define FIRMWARE_APP_CTL_CT_FF_H

#include "firmware/app/app_defs.h"

/* Motor and amplifier data the computed-torque feedforward needs (Problem 8.11, Fig. 8.19):
 * voltage = R_a / (k_t G_v) * motor torque. All > 0 and finite. */
typedef struct {
    float r_a_ohm;
    float k_t_nm_a;
    float g_v;
} app_motor_cfg_t;

/* State of the 8.11 law (besides the shared servo and arm blocks). */
typedef struct {
    float b_nom_kgm2[APP_N_JOINTS];  /* joint-side inertia behind T_m (with the 8.7 feedforward) */
} app_ct_ff_state_t;

#ifndef APP_LAWS_CT_FF /* linked in this image (app_laws.h) */
#define APP_LAWS_CT_FF APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_CT_FF(K, CFG, STATE, KEYS) \
    K(ct_ff, 1, 1) /* Problem 8.11: computed-torque feedforward + P/velocity-PI */ \
    STATE(app_ct_ff_state_t, ct_ff)

#endif /* FIRMWARE_APP_CTL_CT_FF_H */
