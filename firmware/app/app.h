/*
 * firmware/app/app.h - the control application: one 1 kHz step from the raw plant state
 * (msgs/wire.h wire_state_t) to the actuator command (wire_cmd_t). The dispatcher (app.c): the
 * law table, configuration defaults and checks, lifecycle and the step.
 *
 * Pipeline of app_step, every period T_s = APP_TS_S = 1 ms:
 *   1. sensing (firmware/app/sense.h, one module with its own tests): decode the absolute Gray
 *      encoders (firmware/core/encoder.h, enc_abs_f32: Gray -> count -> multi-turn angle) to the
 *      joint angle q (rad); a jump larger than enc.max_jump_counts in one period is rejected by
 *      the block (last good angle held) and latches APP_FAULT_ENCODER here;
 *      where both encoders exist the absolute angle is cross-checked against the incremental
 *      counter (app_xcheck_t: a stuck word latches APP_FAULT_ENC_XCHECK);
 *   2. velocity estimate (firmware/core/velest.h, velest_diff_f32): backward difference of the
 *      motor-side incremental counter (vel_source = incremental) or of the unwrapped absolute count
 *      (vel_source = absolute), through a first-order low-pass of bandwidth vel_filter_rad_s
 *      (0: no filter); held while the encoder rejects samples and in periods without a new
 *      state (app_step_held: the next difference is spread over the periods since the last one);
 *   3. trajectory sample (q_d, qd_d, qdd_d) per joint at t = cycle * T_s;
 *   4. the control law selected by cfg.ctl (the table of {init, reset, step} in app.c; each law
 *      family is one file ctl_<family>.c with its header ctl_<family>.h holding its
 *      configuration and state types; the image's law list, app_laws.h, decides which families
 *      are linked and which state blocks app_t holds);
 *   5. per-joint clamp |u| <= servo.u_max, NaN/inf check, fault gate, command mode.
 *
 * Arithmetic q16_16 (cfg.arith): steps 1 and 2 run the Q16.16 twins instead (enc_abs_q16_16,
 * velest_diff_q16_16, the cross-check in integers; app_sense_t), scaled at init to the servo's
 * theta = servo.gear q, so the measurements reach the fixed laws (ctl_joint_indep_q.c, the 8.11
 * servo) without any float operation; the float sensing blocks are not run. Float operations
 * that remain per period in that path, and why (docs/fixed-point.md "Fixed-point control path"):
 * the trajectory sample (step 3, firmware/core/traj.h is a float reference generator; its sample
 * is multiplied by the gear and converted once to Q16.16, saturating and counting), the 8.11
 * computed-torque feedforward of ct_ff (the float arm model arm2.h on q_d, converted once to a
 * Q16.16 voltage), the command itself (wire_cmd_t.u is float by the wire contract: one
 * conversion of the Q16.16 output, then the clamp / finite check of step 5 on it) and the float
 * copies self->mon.q_rad, qd_rad_s for logging, written after the law (theta / gear).
 *
 * Ownership: app_t is ONE caller-owned struct holding all state, of static size (the state
 * blocks of the image's law families only: app_laws.h, docs/laws.md); the port's main (or the
 * test harness) owns it. No heap, no stdio, no globals (docs/conventions.md, "Blocks").
 *
 * Units and signs: docs/conventions.md. Angles rad, velocities rad/s, voltages V, torques N m.
 * The servo laws of Problems 8.4-8.7 and 8.11 act on the "drive shaft" angle
 * theta = servo.gear * q (gear = k_r for a motor-side servo as in Sect. 8.3, gear = 1 for the
 * single-joint drive of Problems 8.4-8.6 whose encoder reads theta directly).
 *
 * Failure: app_init is the only function that can fail (returns app_status_t); app_step cannot
 * fail: it saturates and counts into self->err (never cleared by the firmware), and a latched
 * fault (self->fault_bits != 0) forces mode off / u = 0 until app_clear_fault().
 *
 * Cost: app_step is O(1), worst case (ct_ff, float) ~ 2 sinf/cosf pairs + ~250 flops; the
 * q16_16 sensing ~6 gain multiplies (64x32) per joint.
 */
#ifndef FIRMWARE_APP_APP_H
#define FIRMWARE_APP_APP_H

#include <stdint.h>

#include "firmware/app/app_defs.h"     /* APP_N_JOINTS, APP_TS_S, app_status_t, the law list */
#include "firmware/app/app_families.h" /* the law families: kinds, configuration, state */
#include "firmware/app/ctl_common.h"   /* the shared servo and arm blocks */
#include "firmware/app/sense.h"        /* the sensing: encoder configuration and state */
#include "firmware/core/arm2.h"
#include "firmware/core/traj.h"
#include "msgs/wire.h"

/* Controller kinds: app_ctl_zero, then every family's kinds in the order of APP_FAMILIES
 * (app_families.h; each family's header lists its kinds with the problem they solve). The same
 * numbers in every image; the table in app.c maps each to {init, reset, step} (float and, where a
 * twin exists, Q16.16). */
typedef enum {
    app_ctl_zero = 0,            /* outputs 0 with mode voltage (commissioning) */
    APP_FAMILIES(APP_FAM_KINDS_)
    app_ctl_count
} app_ctl_kind_t;

typedef enum {
    app_arith_f32 = 0,     /* single precision float */
    app_arith_q16_16 = 1   /* Q16.16 fixed point twin (joint_pos_pi, joint_pos_vel,
                              joint_pos_vel_acc and the ct_ff servo only) */
} app_arith_t;

/* Independent joint servo gains (Sect. 8.3, Figs. 5.10, 5.11, 8.6), one per joint.
 * Ranges checked by app_init: all finite; k_tp, k_tv, k_ta in (0, 100]; gains in [0, 1e5];
 * time constants in [0, 1e4] s; k_m in (0, 1e4]; gear in (0, 1e4]; u_max in (0, APP_U_LIMIT].
 * Which gains a law uses is listed at the law (ctl_<family>.c); unused gains are ignored. */
typedef struct {
    float k_tp;          /* position transducer constant k_TP (V/rad; 1 in the manual) */
    float k_tv;          /* velocity transducer constant k_TV (V s/rad) */
    float k_ta;          /* acceleration transducer constant k_TA (V s^2/rad) */
    float kp;            /* K_P: 8.4 PI gain (V/(rad s)); 8.5/8.6 position gain (1/s) */
    float tp_s;          /* T_P of the 8.4 position PI, s */
    float kv;            /* K_V of the velocity PI (8.5: V/(rad/s) per s; 8.6: dimensionless) */
    float tv_s;          /* T_V of the velocity PI, s (8.5, 8.11: T_V = T_m) */
    float ka;            /* K_A of the acceleration PI (8.6) */
    float ta_s;          /* T_A of the acceleration PI, s (8.6: T_A = T_m) */
    float kf_rad_s;      /* bandwidth of the acceleration-reconstruction filter (8.6, Fig. 8.11) */
    float km_rad_v_s;    /* drive gain k_m of M(s) = k_m/(s(1+sT_m)), for the 8.7 feedforward */
    float tm_s;          /* drive time constant T_m, s, for the 8.7 feedforward */
    float gear;          /* theta = gear * q (1: servo on the joint angle; k_r: motor side) */
    float u_max;         /* output clamp |u| <= u_max (V) */
} app_servo_cfg_t;

typedef enum {
    app_traj_hold = 0,       /* q_d = q_i for all t */
    app_traj_step = 1,       /* q_d = q_i for t < t0_s, q_f after (qd_d = qdd_d = 0) */
    app_traj_trapezoid = 2,  /* book eq. (4.8), cruise |qd_c| given, starts at t0_s, lasts tf_s */
    app_traj_quintic = 3,    /* rest-to-rest quintic q_i -> q_f in tf_s (Problem 4.1) */
    app_traj_cosine = 4,     /* raised-cosine timing law q_i -> q_f in tf_s (Problem 4.2) */
    app_traj_via = 5,        /* quintics through the points, the manual's velocity and
                                acceleration rule at the via points (Problem 4.3) */
    app_traj_spline = 6,     /* cubic spline through the points with two virtual points at the
                                midpoints of the first and the last interval (Problems 4.4, 4.5) */
    app_traj_lspb = 7        /* linear segments with parabolic blends of blend_s at every point
                                (Problem 4.6) */
} app_traj_kind_t;

/* Points of the multi-point kinds (via, spline, lspb): at most APP_TRAJ_MAX_POINTS. */
#define APP_TRAJ_MAX_POINTS TRAJ_MAX_VIA

/* Joint trajectory, from t0_s on (before it: q_i at rest; after the motion: its end at rest).
 * Trapezoid feasibility (book eq. 4.7 condition): |q_f - q_i| / tf < |qd_c| <= 2 |q_f - q_i| / tf;
 * with q_f = q_i any qd_c is accepted (hold). The multi-point kinds go through the n_pts points
 * (t_pts_s[k] from t0_s, strictly increasing, the first 0; q_pts_rad[k]) at rest at both ends;
 * the kinds after the trapezoid exist in an image with APP_LAWS_TRAJ_POINTS (app_laws.h), else
 * app_init refuses them with app_err_traj, as it does an infeasible or out-of-range one. */
typedef struct {
    app_traj_kind_t kind;
    float q_i_rad;
    float q_f_rad;
    float t0_s;              /* start time, s, >= 0 */
    float tf_s;              /* duration of the motion (trapezoid, quintic, cosine), s, > 0 */
    float qd_c_rad_s;        /* cruise velocity magnitude (trapezoid), rad/s */
    unsigned n_pts;          /* via, spline, lspb: points, 2..APP_TRAJ_MAX_POINTS */
    float t_pts_s[APP_TRAJ_MAX_POINTS];
    float q_pts_rad[APP_TRAJ_MAX_POINTS];
    float blend_s;           /* lspb: blend duration at every point, s, > 0 */
} app_traj_cfg_t;

/* Whole application configuration: plain data, filled by the port (ctl_scenario.h). */
typedef struct {
    app_ctl_kind_t ctl;
    app_arith_t arith;
    uint8_t ff_decentralized;          /* 1: Problem 8.7 reference feedforward on the servo */
    uint8_t n_joints;                  /* joints driven and on the wire, 1..APP_MAX_JOINTS (2) */
    uint8_t joint_mask;                /* bit j set: joint j is controlled; others mode off */
    uint16_t law_ticks;                /* the law runs every law_ticks periods, 1..APP_MAX_LAW_TICKS
                                          (1: every period; app.c "Multi-rate"): its command is
                                          held between its steps, its fast part runs every period */
    app_servo_cfg_t servo[APP_MAX_JOINTS];
    app_traj_cfg_t traj[APP_MAX_JOINTS];
    app_enc_cfg_t enc[APP_MAX_JOINTS];
    app_motor_cfg_t motor[APP_MAX_JOINTS];
    arm2_params_t arm;                 /* controller's arm estimate (ct_ff, model-based laws) */
    APP_FAMILIES(APP_FAM_CFG_)         /* the linked families' blocks (mb, ix, base, cur, ...) */
} app_config_t;

/* Counters of the 1 kHz path; never cleared by the firmware (saturate at UINT32_MAX). */
typedef struct {
    uint32_t u_sat;           /* outputs clamped to u_max (per joint per period) */
    uint32_t integ_hold;      /* integrator updates skipped by anti-windup */
    uint32_t nonfinite;       /* non-finite output replaced by 0 */
    uint32_t enc_jump;        /* encoder jumps beyond max_jump_counts */
    uint32_t fault_periods;   /* periods with the output forced to zero by a latched fault */
    uint32_t watchdog;        /* app_watchdog_expired() calls */
    uint32_t q_overflow;      /* fixed-point saturations in the Q16.16 laws and sensing */
    uint32_t enc_xcheck;      /* encoder cross-check faults latched (APP_FAULT_ENC_XCHECK) */
} app_err_t;

/* Latched fault reasons (app_t.fault_bits). */
#define APP_FAULT_ENCODER 0x01u
#define APP_FAULT_NONFINITE 0x02u
#define APP_FAULT_WATCHDOG 0x04u
#define APP_FAULT_ENC_XCHECK 0x08u /* absolute and incremental encoders disagree (stuck encoder) */
#define APP_FAULT_SECOND_MASTER 0x10u /* a command this controller did not send was on its bus */
#define APP_FAULT_SECOND_PLANT 0x20u  /* a state no plant (or a second one) sent was on its bus */
#define APP_FAULT_IMAGE 0x80u         /* a camera point the law needs is behind the camera or
                                         outside the image, or no image arrived (the visual laws,
                                         ctl_vis.c) */
#define APP_FAULT_DRIVE 0x40u         /* a drive reported a fault (CANopen: statusword fault, EMCY,
                                         heartbeat lost; cycle_drive_faults) */

/* The largest cfg.law_ticks: a law every second at the 1 kHz period. */
#define APP_MAX_LAW_TICKS 1000u

/* Task-space coordinates a law may report in the monitor: the SCARA's [p_x p_y p_z phi]. */
#define APP_TASK_MAX 4u

/* Everything the last step saw and computed, for logging (read-only for the caller). */
typedef struct {
    float t_s;
    uint32_t cycle;                     /* the period index of the step (t_s = cycle T_s) */
    float q_d_rad[APP_MAX_JOINTS];
    float qd_d_rad_s[APP_MAX_JOINTS];
    float qdd_d_rad_s2[APP_MAX_JOINTS];
    float q_rad[APP_MAX_JOINTS];
    float qd_rad_s[APP_MAX_JOINTS];
    float u[APP_MAX_JOINTS];
    int32_t wheel_counts[APP_N_JOINTS]; /* raw inputs copied for the laws that need them */
    int16_t force_raw[APP_N_JOINTS];
    /* A task-space reference generator's own view (the CLIK laws; 0 for the others): the
     * desired task x_d, the task x(q_k) of its posture, e = x_d - x(q_k) (APP_TASK_MAX entries,
     * the law's r of them set), the obstacle distance of its model (m, 0 without one) and its
     * block's last status (0 ok) */
    float task_d[APP_TASK_MAX];
    float task[APP_TASK_MAX];
    float task_e[APP_TASK_MAX];
    float task_dist_m;
    uint8_t task_status;
    uint8_t law_step;                   /* 1: the law stepped this period; 0: its command held
                                           (cfg.law_ticks > 1) */
} app_monitor_t;

/* The law state of this image: one block per law family it links (app_laws.h), each of the
 * family's own type (its header); a family's block is absent from an image without it. */
typedef struct {
    uint8_t out_mode;                /* wire_mode_t of u: app_init sets voltage, a law may change */
    uint8_t law_ran;                 /* the law stepped since the reset (multi-rate) */
    float u_law[APP_MAX_JOINTS];     /* its last command, held between its steps */
#if APP_LAWS_SERVO && APP_LAWS_F32
    app_servo_f32_t f[APP_N_JOINTS]; /* the joint servos (ctl_common.h): 8.4-8.7, 8.11 */
#endif
#if APP_LAWS_SERVO && APP_LAWS_Q16_16
    app_servo_q16_16_t q[APP_N_JOINTS];
#endif
#if APP_LAWS_ARM
    arm2_f32_t arm;                  /* the controller's arm model (ctl_common.h) */
#endif
    APP_FAMILIES(APP_FAM_STATE_)     /* the linked families' blocks (ct_ff, mb, ix, ...) */
} app_ctl_state_t;

struct app_s {
    app_config_t cfg;
    const app_ctl_vtable_t *ctl;
    app_ctl_state_t cs;
    app_sense_t sense[APP_MAX_JOINTS];
    traj_trap_f32_t trap[APP_MAX_JOINTS]; /* trapezoid generators (firmware/core/traj.h) */
#if APP_LAWS_TRAJ_POINTS
    traj_gen_f32_t gen[APP_MAX_JOINTS];   /* the other generators (quintic ... lspb) */
#endif
    app_monitor_t mon;
    wire_image_t img;          /* the camera's last image (wire_state_t.img; n_points 0: none) */
    uint32_t img_periods;      /* periods since img arrived with a new frame number */
    app_err_t err;
    uint32_t fault_bits;       /* APP_FAULT_* latched reasons, 0 = no fault */
    uint32_t seq;              /* command sequence counter */
    uint32_t held_periods;     /* app_step_held periods since the last app_step (sensed state) */
};

/* Fills cfg with a safe default: app_ctl_zero, float, two joints (n_joints 2), both off, 16-bit encoders on the
 * joints, unit transducer constants, u_max 10 V, hold trajectories at 0. */
void app_config_default(app_config_t *cfg);

/* Checks every field of cfg against the ranges above, copies it into self, initialises the
 * controller and resets the state. On error self is unusable (app_step would output mode off).
 * Returns app_ok or the first error found. */
app_status_t app_init(app_t *self, const app_config_t *cfg);

/* Back to the state right after app_init (integrators, filters, encoder unwrapping, fault bits
 * and sequence), counters in self->err kept. */
void app_reset(app_t *self);

/* One control period. in: the latest plant state; cycle: period index since the start of the
 * trajectory (t = cycle * APP_TS_S); out: filled completely (seq, mode, u, flags; t_send_ns 0,
 * the port stamps it). Cannot fail. Cost: see top. */
void app_step(app_t *self, const wire_state_t *in, uint32_t cycle, wire_cmd_t *out);

/* One control period in which no new plant state arrived (lost or late frames): the law runs on
 * the last sensed q and qd, which hold (the velocity is held, not taken as zero; the next
 * app_step's velocity difference is spread over the periods since the last sensed state:
 * velest_diff_*_step_n). The trajectory, the law's own state and the fault gate advance as in
 * app_step. Before any state since app_init / app_reset / app_clear_fault: every joint off, as
 * app_step with in == NULL. Cannot fail. Cost: app_step minus the sensing. */
void app_step_held(app_t *self, uint32_t cycle, wire_cmd_t *out);

/* The port calls this when no valid state arrived for its watchdog time: latches
 * APP_FAULT_WATCHDOG (zero output from the next app_step on). */
void app_watchdog_expired(app_t *self);

/* The port (or its runtime, firmware/app/cycle.h) latches a fault the application cannot see
 * itself, e.g. APP_FAULT_SECOND_MASTER: bits are or-ed into fault_bits (zero output from the
 * next app_step on, until app_clear_fault). */
void app_latch_fault(app_t *self, uint32_t bits);

/* Clears the latched fault bits and resets the controller state (bumpless restart from the
 * current measurement at the next step). */
void app_clear_fault(app_t *self);

/* Name of a controller kind ("joint_pos_vel", ...), "?" when out of range. */
const char *app_ctl_name(app_ctl_kind_t kind);

/* 1 when this image's law table has kind in arith (app_init would not refuse it with
 * app_err_kind or app_err_arith), else 0 (also for values out of range). */
int app_ctl_available(app_ctl_kind_t kind, app_arith_t arith);

#endif /* FIRMWARE_APP_APP_H */
