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

extern const app_ctl_vtable_t app_ctl_ct_ff_f32;
extern const app_ctl_vtable_t app_ctl_ct_ff_q16_16;

#endif /* FIRMWARE_APP_CTL_CT_FF_H */
