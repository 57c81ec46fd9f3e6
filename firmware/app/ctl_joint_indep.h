/*
 * firmware/app/ctl_joint_indep.h - independent joint control, Problems 8.4, 8.5, 8.6 with the
 * optional 8.7 feedforward: float (ctl_joint_indep.c) and Q16.16 twins (ctl_joint_indep_q.c).
 * Configuration: app_config_t.servo (app.h app_servo_cfg_t); state: the shared joint servo block
 * (ctl_common.h, app_t.cs.f / cs.q). The 8.5 servo is also the servo of 8.11 (ctl_ct_ff.c).
 */
#ifndef FIRMWARE_APP_CTL_JOINT_INDEP_H
#define FIRMWARE_APP_CTL_JOINT_INDEP_H

#include "firmware/app/app_defs.h"

/* Problem 8.5 servo of joint j on theta = gear q (Fig. 5.11, with the Fig. 8.13 feedforward when
 * cfg.ff_decentralized): returns the voltage clamp(PI + extra_v, +/- u_max). extra_v is a voltage
 * added to the PI output before the clamp (the 8.11 computed-torque term), so the anti-windup
 * sees it. */
float app_servo_pos_vel_f32(app_t *self, unsigned j, float extra_v);
app_status_t app_servo_pos_vel_f32_init(app_t *self);

/* Range checks and PI set-up of the 8.4 and 8.6 float laws (the PI in the twin of cfg.arith),
 * shared by their Q16.16 twins. */
app_status_t app_joint_pos_pi_init(app_t *self);
app_status_t app_joint_pos_vel_acc_init(app_t *self);

/* Same law in Q16.16 (ctl_joint_indep_q.c); extra_v is converted to Q16.16 at the boundary. */
float app_servo_pos_vel_q16_16(app_t *self, unsigned j, float extra_v);
app_status_t app_servo_q16_16_init(app_t *self);

#ifndef APP_LAWS_JOINT /* linked in this image (app_laws.h) */
#define APP_LAWS_JOINT APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_JOINT(K, CFG, STATE, KEYS) \
    K(joint_pos_pi, 1, 1) /* Problem 8.4 (+8.7): position feedback, PI (Fig. 5.10) */ \
    K(joint_pos_vel, 1, 1) /* Problem 8.5 (+8.7): position P + velocity PI (Fig. 5.11) */ \
    K(joint_pos_vel_acc, 1, 1) /* Problem 8.6 (+8.7): position, velocity, acceleration feedback */

#endif /* FIRMWARE_APP_CTL_JOINT_INDEP_H */
