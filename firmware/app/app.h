/*
 * firmware/app/app.h - the control application: one 1 kHz step from the raw plant state
 * (msgs/wire.h wire_state_t) to the actuator command (wire_cmd_t).
 *
 * Pipeline of app_step, every period T_s = APP_TS_S = 1 ms:
 *   1. decode the absolute Gray encoders (firmware/core/encoder.h, enc_abs_f32: Gray -> count ->
 *      multi-turn angle) to the joint angle q (rad); a jump larger than enc.max_jump_counts in one
 *      period is rejected by the block (last good angle held) and latches APP_FAULT_ENCODER here;
 *      where both encoders exist the absolute angle is cross-checked against the incremental
 *      counter (app_xcheck_t: a stuck word latches APP_FAULT_ENC_XCHECK);
 *   2. velocity estimate (firmware/core/velest.h, velest_diff_f32): backward difference of the
 *      motor-side incremental counter (vel_source = incremental) or of the unwrapped absolute count
 *      (vel_source = absolute), through a first-order low-pass of bandwidth vel_filter_rad_s
 *      (0: no filter); held while the encoder rejects samples and in periods without a new
 *      state (app_step_held: the next difference is spread over the periods since the last one);
 *   3. trajectory sample (q_d, qd_d, qdd_d) per joint at t = cycle * T_s;
 *   4. the control law selected by cfg.ctl (table of {init, reset, step}, app_ctl.h);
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
 * Ownership: app_t is ONE caller-owned struct holding all state, of static size; the port's main
 * (or the test harness) owns it. No heap, no stdio, no globals (STYLE.md 1, 8).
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

#include "firmware/core/arm2.h"
#include "firmware/core/dfilt.h"
#include "firmware/core/encoder.h"
#include "firmware/core/odom.h"
#include "firmware/core/pid.h"
#include "firmware/core/traj.h"
#include "firmware/core/velest.h"
#include "msgs/wire.h"

#define APP_N_JOINTS WIRE_N_JOINTS
#define APP_TS_S 0.001f         /* control period, s (1 kHz, every simulation of the manual) */
#define APP_U_LIMIT 8000.0f     /* largest |u| a config may ask for (below WIRE_U_MAX) */

typedef enum {
    app_ok = 0,
    app_err_null = 1,      /* a pointer argument was NULL */
    app_err_kind = 2,      /* unknown controller kind (outside the table of app.c) */
    app_err_gain = 3,      /* a gain or time constant is out of range or not finite */
    app_err_traj = 4,      /* trajectory spec infeasible (e.g. trapezoid cruise velocity) */
    app_err_encoder = 5,   /* encoder config out of range */
    app_err_model = 6,     /* arm model parameters rejected by arm2_init_f32 */
    app_err_arith = 7      /* arithmetic not available for this controller kind, or (q16_16)
                              a sensing scale outside its fixed-point range (app.c
                              sense_init_q: e.g. gear_enc / servo.gear outside [1e-3, 1e5]) */
} app_status_t;

/* Controller kinds. The table in app.c maps each to {init, reset, step} (float and, where a
 * twin exists, Q16.16). */
typedef enum {
    app_ctl_zero = 0,            /* outputs 0 with mode voltage (commissioning) */
    app_ctl_joint_pos_pi,        /* Problem 8.4: position feedback, PI (Fig. 5.10) */
    app_ctl_joint_pos_vel,       /* Problem 8.5: position P + velocity PI (Fig. 5.11) */
    app_ctl_joint_pos_vel_acc,   /* Problem 8.6: position, velocity, acceleration feedback */
    app_ctl_ct_ff,               /* Problem 8.11: computed-torque feedforward + P/velocity-PI */
    app_ctl_pd_gravity,          /* Problem 8.10: PD + gravity compensation (torque) */
    app_ctl_inverse_dynamics,    /* Problem 8.12: inverse dynamics (torque) */
    app_ctl_robust,              /* Problem 8.13: robust, boundary layer (torque) */
    app_ctl_adaptive,            /* Problem 8.14: Slotine-Li adaptive on m_L (torque) */
    app_ctl_impedance,           /* Problem 9.3: impedance control (torque) */
    app_ctl_hybrid,              /* Problem 9.10: hybrid force/motion (torque) */
    app_ctl_base_posture,        /* Problem 11.18: posture regulator of the base */
    app_ctl_base_cartesian,      /* Problem 11.16: Cartesian regulator of the base */
    app_ctl_current_pi,          /* Problem 5.3: current loop PI (own period) */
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
 * Which gains a law uses is listed at the law (app_ctl.h); unused gains are ignored. */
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
    app_traj_trapezoid = 2   /* book eq. (4.8), cruise |qd_c| given, starts at t0_s, lasts tf_s */
} app_traj_kind_t;

/* Joint trajectory. Trapezoid feasibility (book eq. 4.7 condition):
 * |q_f - q_i| / tf < |qd_c| <= 2 |q_f - q_i| / tf; with q_f = q_i any qd_c is accepted (hold). */
typedef struct {
    app_traj_kind_t kind;
    float q_i_rad;
    float q_f_rad;
    float t0_s;              /* start time, s, >= 0 */
    float tf_s;              /* duration of the motion (trapezoid), s, > 0 */
    float qd_c_rad_s;        /* cruise velocity magnitude (trapezoid), rad/s */
} app_traj_cfg_t;

typedef enum {
    app_vel_absolute = 0,    /* difference of the unwrapped absolute angle */
    app_vel_incremental = 1  /* difference of the motor-side incremental counter */
} app_vel_source_t;

/* Encoder plausibility cross-check (stuck encoder). Every period the joint angle from the
 * incremental counter, q_incr = q_abs(start) + incr_dir * 2pi (counts - counts(start)) /
 * (incr_cpr * incr_gear) (start = first sample after app_init / app_reset / app_clear_fault;
 * counts differenced modulo 2^32 and summed exactly in 64 bits), is compared with the absolute
 * angle q_abs. |q_abs - q_incr| > tol for M consecutive periods latches APP_FAULT_ENC_XCHECK
 * (err.enc_xcheck counted once per latch). A frozen absolute word or a frozen counter is caught
 * as soon as the joint has moved tol + the M periods; at rest a stuck encoder is harmless and
 * undetectable. Both words are sampled at the same instant (the state), so a rigid transmission
 * gives no lag between them: the bound is quantization only. */
typedef enum {
    app_xcheck_auto = 0,     /* on iff vel_source = incremental (then both encoders exist) */
    app_xcheck_off = 1,
    app_xcheck_on = 2
} app_xcheck_t;

/* Absolute encoder: angle = dir * (count * 2pi / 2^bits - offset_rad) / gear_enc, unwrapped.
 * bits in 1..16 (wire_state_t.enc_gray is 16 bits); gear_enc > 0 (1 on the joint; k_r when the
 * absolute encoder is on the motor, then the start angle must be known: q_i of the trajectory is
 * used to select the turn at the first sample); max_jump_counts in 1..2^(bits-1) - 1. */
typedef struct {
    uint8_t bits;
    int8_t dir;                /* +1 or -1 */
    float offset_rad;          /* encoder angle reading at q = 0 */
    float gear_enc;            /* encoder turns per joint turn */
    uint32_t max_jump_counts;  /* larger one-period jump = encoder fault */
    app_vel_source_t vel_source;
    float incr_cpr;            /* incremental encoder counts per motor revolution, > 0 */
    float incr_gear;           /* motor turns per joint turn (k_r), > 0 */
    int8_t incr_dir;           /* +1 or -1 */
    float vel_filter_rad_s;    /* first-order velocity filter bandwidth, 0 = none, <= 3000 */
    app_xcheck_t xcheck;       /* absolute vs incremental cross-check (above), default auto */
    float xcheck_tol_rad;      /* tol, joint rad, in [0, 1e3]; 0 = default: 4 absolute LSB
                                  (2pi / (2^bits gear_enc): 2 for the floor quantization of the
                                  start and the present sample, 2 of margin) + 2 incremental LSB
                                  (2pi / (incr_cpr incr_gear): start and present). 16-bit joint
                                  encoder, 4096 cpr x k_r 100: 3.8e-4 + 3.1e-5 = 4.14e-4 rad */
    uint32_t xcheck_periods;   /* M in 0..1000; 0 = default 3 */
} app_enc_cfg_t;

/* Motor and amplifier data the computed-torque feedforward needs (Problem 8.11, Fig. 8.19):
 * voltage = R_a / (k_t G_v) * motor torque. All > 0 and finite. */
typedef struct {
    float r_a_ohm;
    float k_t_nm_a;
    float g_v;
} app_motor_cfg_t;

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

/* Differential-drive base regulators (Problems 11.16, 11.18 with the odometry of 11.17;
 * ctl_base.c). Joint 1 = left wheel, joint 2 = right wheel; output wheel speed set-points
 * (wire_mode_velocity, rad/s; servo[j].u_max is the wheel-speed clamp). The regulators and the
 * odometry run every ts_ticks periods of the 1 kHz tick (T_s = ts_ticks * 1 ms; 10: 0.01 s,
 * 100: 0.1 s) and the wheel commands are held in between. Destination: the origin, theta = 0.
 * Ranges (init, app_err_gain): r, d, counts_per_rev as odom_cfg_t; method euler|rk2|exact;
 * ts_ticks in 1..1000; pose0 finite, |x|, |y| <= 1e3 m; k1, k2 in (0, 100], k3 in [0, 100]. */
typedef struct {
    float r_m;                 /* wheel radius */
    float d_m;                 /* track */
    uint32_t counts_per_rev;   /* wheel encoder counts per wheel turn */
    uint8_t odom_method;       /* odom_method_t (firmware/core/odom.h) */
    uint32_t ts_ticks;
    float pose0[3];            /* known start posture x_m, y_m, theta_rad (odometry origin) */
    float k1;                  /* 11.16: v gain (1/s); 11.18: k_1 (1/s) */
    float k2;                  /* 11.16: w gain (1/s); 11.18: k_2 (1/s) */
    float k3;                  /* 11.18: k_3 (dimensionless) */
} app_base_cfg_t;

/* Current loop of Problem 5.3 (ctl_current.c): C_i(s) = K_I (1 + s T_I)/s on e = v'_c - k_i i_a,
 * output the drive reference (wire_mode_voltage, V) of a motor in voltage drive. It runs at its
 * own period ts_s (the plant's [sim] period_s must be the same: 5e-5 s = 20 kHz in p5_3_fw.ini);
 * the armature current arrives on analog channel 0 (wire_state_t.force_raw[0], i_lsb_a A per
 * count; tools/harness fills it on the motor bench). Reference: v'_c = v_step_v for
 * t >= t_step_s (t = ticks * ts_s). Ranges (init, app_err_gain): k_ci in (0, 1e7] 1/s, t_ci in
 * [0, 1] s, k_i in (0, 1e3] V/A, ts_s in [1e-6, 1e-2], |v_step| <= 1e3 V, t_step in [0, 1e3] s,
 * i_lsb_a in (0, 100]. */
typedef struct {
    float k_ci_1_s;
    float t_ci_s;
    float k_i_v_a;
    float ts_s;
    float v_step_v;
    float t_step_s;
    float i_lsb_a;
} app_cur_cfg_t;

/* Whole application configuration: plain data, filled by the port (ctl_scenario.h). */
typedef struct {
    app_ctl_kind_t ctl;
    app_arith_t arith;
    uint8_t ff_decentralized;          /* 1: Problem 8.7 reference feedforward on the servo */
    uint8_t joint_mask;                /* bit j set: joint j is controlled; others mode off */
    app_servo_cfg_t servo[APP_N_JOINTS];
    app_traj_cfg_t traj[APP_N_JOINTS];
    app_enc_cfg_t enc[APP_N_JOINTS];
    app_motor_cfg_t motor[APP_N_JOINTS];
    arm2_params_t arm;                 /* controller's arm estimate (ct_ff, model-based laws) */
    app_mb_cfg_t mb;                   /* model-based laws 8.10, 8.12-8.14 */
    app_ix_cfg_t ix;                   /* interaction laws 9.3, 9.10 */
    app_base_cfg_t base;               /* mobile-base regulators 11.16, 11.18 */
    app_cur_cfg_t cur;                 /* current loop 5.3 */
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

/* Everything the last step saw and computed, for logging (read-only for the caller). */
typedef struct {
    float t_s;
    float q_d_rad[APP_N_JOINTS];
    float qd_d_rad_s[APP_N_JOINTS];
    float qdd_d_rad_s2[APP_N_JOINTS];
    float q_rad[APP_N_JOINTS];
    float qd_rad_s[APP_N_JOINTS];
    float u[APP_N_JOINTS];
    int32_t wheel_counts[APP_N_JOINTS]; /* raw inputs copied for the laws that need them */
    int16_t force_raw[APP_N_JOINTS];
} app_monitor_t;

/* Per-joint sensor decoding state: the core blocks (set up by app_init, restarted by app_reset). */
typedef struct {
    uint8_t started;          /* 0 until the first sample after app_init / app_reset */
    enc_abs_f32_t enc;        /* Gray decode, multi-turn unwrap, jump rejection */
    velest_diff_f32_t vel;    /* backward difference + first-order low-pass */
    float q_offset_rad;       /* dir * offset_rad / gear_enc, subtracted from the block's angle */
    float q_rad;
    float qd_rad_s;
    /* encoder cross-check (app_enc_cfg_t.xcheck), resolved by app_init */
    uint8_t xcheck_on;
    uint32_t xcheck_m;        /* M */
    float xcheck_tol_rad;     /* tol */
    float xcheck_rad_count;   /* joint rad per incremental count, signed by incr_dir */
    float xcheck_q0_rad;      /* q_abs at the start sample */
    uint32_t xcheck_last;     /* counter word of the previous sample */
    int64_t xcheck_counts;    /* counts since the start sample (exact) */
    uint32_t xcheck_run;      /* consecutive periods beyond tol */
    float xcheck_e_rad;       /* monitor: q_abs - q_incr of the last sample (float path) */
    /* Q16.16 twin (cfg.arith = q16_16; the float fields above are then not used on the 1 kHz
     * path): integer only from the encoder words to theta = servo.gear q and its rate. Set up by
     * app_init (scales computed once, in double), restarted by app_reset like the float twin. */
    enc_abs_q16_16_t enc_q;   /* Gray decode, unwrap, jump rejection, scaled to theta: block
                                 gear_ratio = gear_enc / servo.gear */
    velest_diff_q16_16_t vel_q; /* backward difference + low-pass, counts -> thetadot */
    q16_16_t th_offset_q16_16;  /* servo.gear * dir * offset_rad / gear_enc, theta rad */
    int64_t start_counts;       /* encoder position (turns 2^bits + c) nearest q_i: start turn */
    q16_16_t th_q16_16;         /* theta = servo.gear q, rad (0 after reset) */
    q16_16_t thd_q16_16;        /* thetadot, rad/s */
    fixq_gain_t xcheck_th_count; /* theta Q16.16 LSB per incremental count, signed by incr_dir */
    int64_t xcheck_tol_q16_16;  /* tol on theta, Q16.16 LSB (xcheck_tol_rad servo.gear) */
    q16_16_t xcheck_th0_q16_16; /* theta_abs at the start sample */
    int64_t xcheck_e_q16_16;    /* monitor: theta_abs - theta_incr of the last sample, Q16.16 */
} app_sense_t;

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

/* State of the model-based laws (ctl_model_based.c). */
typedef struct {
    float pi0[ARM2_N_PI];          /* minimal parameters of the estimate without payload (7.4) */
    float m_load_hat_kg;           /* payload estimate (8.14 adapts it; else cfg.arm.m_load_kg) */
    float b_bar_kgm2[APP_N_JOINTS];/* constant diagonal inertia estimate B_bar (8.13) */
    float zq_1_s2[APP_N_JOINTS];   /* z = zq q~ + zqd q~dot: D^T Q of the Lyapunov solution */
    float zqd_1_s[APP_N_JOINTS];
} app_mb_state_t;

/* State of the interaction, base and current laws (ctl_interaction.c, ctl_base.c, ctl_current.c);
 * the monitor fields are for logging. */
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

typedef struct {
    odom_f32_t odom;
    uint32_t tick;             /* 1 ms periods since reset */
    float v_m_s;               /* unicycle command held over the T_s period */
    float w_rad_s;
    float w_wheel_rad_s[APP_N_JOINTS]; /* wheel set-points held (left, right) */
    float rho_in_m;            /* goal band (ctl_base.c): entered below rho_in_m, left above */
    float rho_out_m;           /*   rho_out_m; both from the odometry's resolution at init */
    uint8_t at_goal;           /* 1: inside the goal band (v = 0; heading-only or stop) */
} app_base_state_t;

typedef struct {
    pid_f32_t pi;              /* the textbook PI (pid.h, pid_cfg_textbook_pi): kp = K_I T_I,
                                  ki = K_I, Ts = ts_s, clamp +/- servo[0].u_max, V */
    uint32_t tick;             /* ts_s periods since reset */
    float i_a_a;               /* monitor: measured current */
    float v_ref_v;             /* monitor: v'_c of this period */
} app_cur_state_t;

typedef struct {
    uint8_t out_mode;                /* wire_mode_t of u: app_init sets voltage, a law may change */
    app_mb_state_t mb;
    app_ix_state_t ix;
    app_base_state_t base;
    app_cur_state_t cur;
    app_servo_f32_t f[APP_N_JOINTS];
    app_servo_q16_16_t q[APP_N_JOINTS];
    arm2_f32_t arm;
    float b_nom_kgm2[APP_N_JOINTS];  /* joint-side inertia behind T_m (ct_ff with 8.7 ff) */
} app_ctl_state_t;

typedef struct app_s app_t;

/* One controller of the table (app_ctl.h lists them). */
typedef struct {
    app_status_t (*init)(app_t *self);
    void (*reset)(app_t *self);
    void (*step)(app_t *self, float u[APP_N_JOINTS]);
} app_ctl_vtable_t;

struct app_s {
    app_config_t cfg;
    const app_ctl_vtable_t *ctl;
    app_ctl_state_t cs;
    app_sense_t sense[APP_N_JOINTS];
    traj_trap_f32_t trap[APP_N_JOINTS]; /* trapezoid generators (firmware/core/traj.h) */
    app_monitor_t mon;
    app_err_t err;
    uint32_t fault_bits;       /* APP_FAULT_* latched reasons, 0 = no fault */
    uint32_t seq;              /* command sequence counter */
    uint32_t held_periods;     /* app_step_held periods since the last app_step (sensed state) */
};

/* Fills cfg with a safe default: app_ctl_zero, float, both joints off, 16-bit encoders on the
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

#endif /* FIRMWARE_APP_APP_H */
