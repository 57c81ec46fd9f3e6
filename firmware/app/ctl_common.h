/*
 * firmware/app/ctl_common.h - what the law files share (internal to firmware/app; ctl_common.c):
 * the saturating counter, the joint servo block (the textbook PI of each joint, float and Q16.16,
 * and the 8.6 acceleration filter: state types and helpers, used by the joint laws and the 8.11
 * servo) and the controller's arm model block (app_t.cs.arm, arm2_f32_t, set up by the init of
 * 8.11, 8.10-8.14, 9.3/9.10).
 *
 * The law interface (app_defs.h app_ctl_vtable_t):
 * A law reads self->cfg and self->mon (q_rad, qd_rad_s, q_d/qd_d/qdd_d of this period, already
 * filled by app_step), keeps its state in self->cs and writes u[j] (V) for every joint; app_step
 * then clamps to servo.u_max, checks finiteness and gates faults. init is called by app_init
 * after the generic range checks and may reject law-specific values; reset zeroes the state;
 * step cannot fail (anti-windup holds are counted in self->err.integ_hold). The PIs are the core
 * blocks pid_f32 / pid_q16_16 (firmware/core/pid.h), driven through app_pi_*_step below.
 * Laws that need a velocity (8.5, 8.6, 8.11) use self->mon.qd_rad_s, gear-scaled by the law.
 * The Q16.16 twins read the measurements only from the app's Q16.16 sensing,
 * self->sense[j].th_q16_16 and thd_q16_16 (theta = gear q and its rate, already gear-scaled);
 * in that path self->mon.q_rad and qd_rad_s are logging copies written after the law.
 */
#ifndef FIRMWARE_APP_CTL_COMMON_H
#define FIRMWARE_APP_CTL_COMMON_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/app/app_defs.h"
#include "firmware/core/dfilt.h"
#include "firmware/core/fixq.h"
#include "firmware/core/pid.h"

/* Saturating counter increment. */
void app_count(uint32_t *c);

/* Float servo state of one joint (8.4-8.7 and the 8.11 servo). */
typedef struct {
    pid_f32_t pi;         /* the textbook PI of the law (8.4 position, 8.5/8.11 velocity, 8.6
                             acceleration), clamp +/- servo.u_max, conditional integration */
    dfilt_f32_t acc;      /* 8.6: acceleration filter k_f s/(s + k_f) on thetadot (Fig. 8.11) */
} app_servo_f32_t;

/* A float reference (trajectory sample) and its Q16.16 conversion, kept so that a reference
 * that did not change since the last period (a hold, a step, a zero) is not converted again:
 * f32_bits is the bit pattern of the float sample (a NaN pattern before the first conversion,
 * which no finite sample matches), q16_16 = round(gear * sample), sat whether that saturated. */
typedef struct {
    uint32_t f32_bits;
    q16_16_t q16_16;
    bool sat;
} app_ref_q16_16_t;

/* Q16.16 servo state (ctl_joint_indep_q.c): the PI is pid_q16_16; the law's error signal is one
 * sum of 32x32->64 products of Q16.16 signals with gains at the law's shared scale s (fixq.h
 * "gains at a shared scale"), rounded once to Q16.16. */
typedef struct {
    pid_q16_16_t pi;
    app_ref_q16_16_t ref[3];  /* theta_d, thetadot_d, thetaddot_d (the last two: 8.7 feedforward) */
    int32_t kp_ktp_s;         /* 8.5: K_P k_TP; 8.6: K_V K_P k_TP; 8.4: k_TP */
    int32_t ktv_s;            /* 8.5: k_TV; 8.6: K_V k_TV */
    int32_t kta_s;            /* 8.6: k_TA */
    int32_t ff_acc_s;         /* 8.5: 1/(k_m K_V); 8.6: k_TA + 1/(k_m K_A); 8.4: T_m/k_m (scale s_ff) */
    int32_t ff_vel_s;         /* 8.4 ff: 1/k_m (scale s_ff) */
    uint8_t s;                /* scale of the error sum */
    uint8_t s_ff;             /* 8.4: scale of the feedforward sum */
    dfilt_q16_16_t acc;       /* 8.6: acceleration filter on thetadot (theta side) */
} app_servo_q16_16_t;

#if APP_LAWS_SERVO
/* Joint servo helpers (ctl_common.c): the state is app_t.cs.f[j] (float) / cs.q[j] (Q16.16). */

/* Sets up the textbook PI K (1 + s T)/s (pid_cfg_textbook_pi: ZOH, T_s = APP_TS_S, clamp
 * +/- u_max, conditional integration) for both twins of joint j's servo state (float in
 * cs.f[j].pi, fixed in cs.q[j].pi). Returns app_err_gain if a twin rejects the gains. */
app_status_t app_pi_init(app_t *self, unsigned j, float k, float t_s);

/* Bumpless restart of every joint's servo state from rest: PI output 0 with zero error
 * (pid_*_reset(0, 0, 0), the twin in use), acceleration filters at the measured velocity. */
void app_servo_reset(app_t *self);

/* One step of joint j's float PI on the error e with the feedforward ff added before the clamp
 * (pid_f32_step_ff): returns clamp(K T e + x + ff, +/- u_max). The block's clamp and anti-windup
 * counts are added to self->err.u_sat and self->err.integ_hold. A non-finite e or ff returns NAN
 * (the PI state untouched), so app_step latches APP_FAULT_NONFINITE. */
float app_pi_f32_step(app_t *self, unsigned j, float e, float ff);

/* The same for the Q16.16 PI (pid_q16_16_step_ff); arithmetic saturations go to
 * self->err.q_overflow. */
q16_16_t app_pi_q16_16_step(app_t *self, unsigned j, q16_16_t e, q16_16_t ff);

#endif

#if APP_LAWS_ARM
#include "firmware/core/arm2.h"

/* Inverse dynamics in the operational space on the controller's arm model (app_t.cs.arm) at the
 * measured q, qd (self->mon), with the commanded tip acceleration a (book Sect. 8.6.3 and 9.3):
 *   u = B(q) J^-1(q) (a - Jdot qd) + C(q, qd) qd + F_v qd + g(q) + J^T(q) h_e
 * trig, j and jdqd are this period's sines and cosines of q, J(q) and Jdot qd; fv the law's
 * viscous friction estimate (N m s/rad), h_e the force of the tip on the environment (N; zero for
 * free motion). Near a kinematic singularity (|det J| < 1e-6 m^2) the acceleration term is
 * dropped (only C qd + F_v qd + g + J^T h_e) and the period is counted in err.u_sat. The law of
 * 9.3/9.10 (ctl_interaction.c) and of 8.16 (ctl_op_space.c). */
void app_arm_op_torque(app_t *self, const arm2_trig_f32_t *trig, const arm2_mat2_f32_t *j,
                       const float jdqd[2], const float a[2], const float fv[2],
                       const float h_e[2], float u[APP_N_JOINTS]);
#endif

#endif /* FIRMWARE_APP_CTL_COMMON_H */
