/* plant.h - one simulated plant: a two-link arm, a single joint drive, a DC motor or a
 * differential-drive base, with its sensors and (for the arm) the compliant plane.
 *
 * The plant advances one control period per plant_step with `substeps` fixed RK4 steps
 * (default 10 per 1 ms, i.e. h = 0.1 ms), the inputs held constant over the period (zero-order
 * hold, as a DAC/PWM driven once per period would). plant_sense reads the sensors at the current
 * state (Gray-coded absolute encoder words, incremental counters, wheel counters, force sensor
 * counts) plus the true state for logging.
 *
 * Kinds and the input each accepts (plant_input_t.act[i]):
 *   arm2   act[0..1] per joint: torque (N m, joint side) with the torque drive, voltage (V, drive
 *          reference) with the voltage drive (host_sim/arm2_plant.h)
 *   joint  act[0]: voltage (V), M(s) = k_m / (s (1 + s T_m)) (host_sim/joint_tf.h)
 *   motor  act[0]: voltage (V), DC servomotor, unloaded (host_sim/motor.h, standalone)
 *   base   act[0], act[1]: velocity = left, right wheel speed commands (rad/s)
 *          (host_sim/ddrive_plant.h)
 *   planar3_kin  act[0..2]: velocity = joint speeds (rad/s) of a three-link planar arm, the
 *          controlled arm as an integrator q' = u (the manual's assumption for kinematic
 *          control, Sect. 3.7); links a1..a3 ([planar3]); the tip, its angle and the links'
 *          clearance to the workspace's obstacles as truth (host_sim/plant_planar3_kin.c)
 *   scara_kin    act[0..3]: velocity = joint speeds (rad/s; joint 3 prismatic, m/s) of the
 *          SCARA of Problem 2.13 as an integrator; links a1, a2 ([scara]); the pose
 *          [p_x p_y p_z phi] as truth (host_sim/plant_scara_kin.c)
 *   scara  act[0..3]: torque = joint torques (N m; joint 3 a force, N) of the SCARA of Problem
 *          7.3 (host_sim/scara_plant.h): links 1 and 2 from [arm2] (Example 7.2's arm with its
 *          motors, in a horizontal plane), the last link ([scara] m_l3_kg, i_l4_kgm2); RK4 over
 *          q, qd; the pose as scara_kin's (host_sim/plant_scara.c)
 * Each kind is one file host_sim/plant_<kind>.c with its operations table (host_sim/plant_ops.h
 * says how to add one); plant.c dispatches through a const table indexed by plant_kind_t.
 * mode off means a zero input. A mode the kind does not accept counts in err.bad_input_mode and
 * acts as off; a non-finite value counts in err.bad_input_value and acts as 0.
 *
 * Memory: everything lives in the caller-owned plant_t (no allocation). Cost per period:
 * substeps x 4 derivative evaluations. arm2 without motor electrical states (torque drive, or
 * algebraic motors) integrates only q, qd with arm2_plant_rk4: ~220 instructions per evaluation,
 * ~8.5k (torque, p8_12) / ~9.8k (voltage, p8_11) instructions per 1 ms period at 10 substeps,
 * plant_sense included (callgrind, x86-64 gcc -O2; `make bench-sim` for the time).
 */
#ifndef HOST_SIM_PLANT_H
#define HOST_SIM_PLANT_H

#include <stdint.h>

#include "host_sim/arm2_plant.h"
#include "host_sim/camera.h"
#include "host_sim/ddrive_plant.h"
#include "host_sim/joint_tf.h"
#include "host_sim/motor.h"
#include "host_sim/obstacles.h"
#include "host_sim/plane.h"
#include "host_sim/rk4.h"
#include "host_sim/scara_plant.h"
#include "host_sim/sensors.h"

#define PLANT_MAX_ACT 4 /* inputs and joints of the largest kind (the SCARA); WIRE_MAX_JOINTS */
#define PLANT_MAX_NX 10 /* the largest state: arm2_plant_nx (scara: 8) */
#define PLANT_MAX_SUBSTEPS 10000
/* The command limit when no rating is stated: the firmware's largest configurable |u|
 * (APP_U_LIMIT), never binding a valid controller; a CAN-saturated 8388.607 is beyond it. */
#define PLANT_CMD_LIMIT_NONE 8000.0

/* The plant kinds, one X(name) each: plant_kind_<name> is the kind, host_sim/plant_<name>.c its
 * file defining plant_ops_<name> (host_sim/plant_ops.h). The order is the kinds' numbering. */
#define PLANT_KINDS(X) \
    X(arm2)  /* two-link arm (+ plane), torque or voltage drive */ \
    X(joint) /* one joint drive M(s), voltage */ \
    X(motor) /* DC servomotor, unloaded, voltage */ \
    X(base)  /* differential-drive base, wheel speeds */ \
    X(planar3_kin) /* three-link planar arm, kinematic: joint velocities integrated */ \
    X(scara_kin)   /* SCARA of Problem 2.13, kinematic: joint velocities integrated */ \
    X(scara)       /* SCARA of Problem 7.3, dynamic: joint torques (joint 3 a force) */

#define PLANT_KIND_ENUM_(name) plant_kind_##name,
typedef enum {
    PLANT_KINDS(PLANT_KIND_ENUM_)
    plant_kind_count /* number of kinds, not a kind */
} plant_kind_t;
#undef PLANT_KIND_ENUM_

typedef enum {
    plant_in_off = 0,
    plant_in_voltage = 1,  /* V */
    plant_in_torque = 2,   /* N m, joint side */
    plant_in_velocity = 3  /* rad/s */
} plant_in_mode_t;

typedef struct {
    plant_in_mode_t mode;
    double value; /* unit per mode */
} plant_act_in_t;

typedef struct {
    plant_act_in_t act[PLANT_MAX_ACT];
    int brake; /* 1: the holding brakes are asked for (the command's WIRE_CMD_FLAG_BRAKE, or no
                  valid command: plant_wire.h); only the dynamic SCARA has brakes (its joint 3
                  hangs against gravity): they hold every joint still, an ideal brake */
} plant_input_t;

/* The drive's rating ([drive] in a scenario; docs/scenario-format.md): what the amplifier can
 * output, as a real one saturates. 0 = not stated (no limit). Voltage inputs (arm2 voltage
 * drive, joint, motor): the reference is slew-limited to slew_v_per_s (per period: slew x
 * period) and clamped so that the amplifier output g_v u stays within +/- supply_v (the joint
 * kind has no g_v: |u| <= supply_v); the motor's armature voltage limit v_max_v and current
 * limit i_max_a become the smaller of theirs and supply_v / current_limit_a. Torque inputs
 * (arm2 torque drive): |u| <= torque_limit_nm, slew_v_per_s not used. */
typedef struct {
    double supply_v;        /* V, >= 0 */
    double current_limit_a; /* A, >= 0 */
    double slew_v_per_s;    /* V/s of the reference, >= 0 */
    double torque_limit_nm; /* N m, joint side, >= 0 */
} plant_rating_t;

/* Everything a scenario sets (host_sim/scenario.h fills it; plant_config_default gives the
 * defaults documented in docs/scenario-format.md). */
typedef struct {
    plant_kind_t kind;
    arm2_plant_params_t arm;
    arm2_plant_drive_t arm_drive;
    motor_params_t motor;         /* the motor kind; and both arm motors (k_r from the arm) */
    joint_tf_params_t joint;
    ddrive_params_t base;
    int plane_enabled;            /* arm2 only: the plane's force acts on the tip */
    plane_params_t plane;
    sensors_absenc_t enc[PLANT_MAX_ACT];  /* absolute encoders, joint (or motor/base wheel) i */
    sensors_incenc_t incr[PLANT_MAX_ACT]; /* incremental encoders on the joints */
    sensors_incenc_t wheel[2];    /* wheel encoders (base kind) */
    sensors_force_t force;        /* tip force sensor, both axes */
    uint64_t seed;                /* sensor noise PRNG seed */
    double period_s;              /* control period, > 0 (default 1e-3) */
    int substeps;                 /* RK4 substeps per period, 1..PLANT_MAX_SUBSTEPS (10) */
    double q0_rad[PLANT_MAX_ACT]; /* initial joint positions (motor: rotor angle in q0_rad[0];
                                     the SCARA's prismatic joint 3: d3 in m) */
    double dq0_rad_s[PLANT_MAX_ACT]; /* initial joint speeds (motor: rotor speed) */
    double planar_a_m[3];         /* planar3_kin: link lengths a1..a3, m, > 0 */
    double scara_a_m[2];          /* scara_kin: link lengths a1, a2, m, > 0 */
    scara_last_link_t scara_last; /* scara: the last link (links 1, 2: arm above) */
    camera_params_t camera;       /* scara, scara_kin: the eye-in-hand camera ([camera]) */
    double pose0[3];              /* initial base posture x_m, y_m, theta_rad */
    double cmd_limit;             /* largest |u| of a command the plant accepts, in the unit of
                                     its mode (V, N m, rad/s); beyond it (or NaN/inf) the whole
                                     command is rejected by plant_wire_input: plant safed for the
                                     period. >= 0; 0 (the default): the rating's limit in the
                                     command's unit when one is stated (supply_v / g_v, or
                                     torque_limit_nm), else 8000 (docs/scenario-format.md) */
    plant_rating_t rating;        /* the drive's rating, all 0 by default (none) */
    obst_set_t obst;              /* [plan] workspace: the obstacles as plant truth, the robot's
                                     radius (host_sim/obstacles.h); robot none by default */
} plant_config_t;

typedef struct {
    int n_joints;                /* joints the encoders read and the wire carries (the kind's) */
    uint32_t enc_gray[PLANT_MAX_ACT];        /* Gray-coded absolute encoder words */
    uint32_t enc_incr_counts[PLANT_MAX_ACT]; /* free-running incremental counters (joints) */
    uint32_t wheel_counts[2];    /* free-running wheel counters (base: left, right) */
    int32_t force_raw[2];        /* force sensor counts, x and y, base frame */
    double force_scale_n;        /* N per count */
    struct {                     /* true state, for logging only */
        double t_s;
        double q_rad[PLANT_MAX_ACT]; /* arm2 joints; joint: theta; motor: rotor angle; base:
                                        wheels; planar3_kin, scara_kin: the joints (d3 in m) */
        double dq_rad_s[PLANT_MAX_ACT];
        double tau_nm[PLANT_MAX_ACT]; /* joint torques applied (motor: k_t i_a; joint/base: 0;
                                         scara: joint 3's force, N) */
        double i_a_a[2];         /* armature currents (voltage-driven arm, motor) */
        double u[PLANT_MAX_ACT]; /* inputs held over the last period */
        double tip_m[2];         /* arm2, planar3_kin, scara_kin: tip position x, y (base frame) */
        double tip_z_m;          /* scara_kin: p_z = d3 (z_0 points down) */
        double tip_phi_rad;      /* planar3_kin: q1 + q2 + q3; scara_kin: theta1 + theta2 + theta4 */
        double f_tip_n[2];       /* force of the environment on the tip */
        double pose[3];          /* base x_m, y_m, theta_rad */
        double clearance_m;      /* of the arm's links or the base's disc to the workspace's
                                    obstacles (host_sim/obstacles.h); +inf without any */
    } truth;
    int camera_points;           /* 0: no camera; else the points of camera below */
    camera_image_t camera;       /* the camera's image of this period (host_sim/camera.h) */
} plant_sensors_t;

typedef struct {
    uint32_t bad_input_mode;  /* inputs with a mode the kind does not accept */
    uint32_t bad_input_value; /* non-finite input values */
    uint32_t non_finite;      /* periods after which the state was not finite (then reset to
                                 the last finite state) */
    uint32_t cmd_rejected;    /* commands rejected by plant_wire_input (|u| > cmd_limit or not
                                 finite): the plant was safed for that period */
    uint32_t saturated;       /* periods in which an input was clamped or slew-limited at the
                                 drive's rating */
    uint32_t current_limited; /* plant_sense readings with an armature current at the rating's
                                 current_limit_a (within 0.1 %) */
} plant_err_t;

typedef struct {
    plant_config_t cfg;
    arm2_plant_t arm;
    double x[PLANT_MAX_NX];
    double x_prev[PLANT_MAX_NX];
    int nx;
    double t_s;
    double u[PLANT_MAX_ACT];     /* held inputs */
    int brake;                   /* the last period's plant_input_t.brake */
    double scratch[RK4_SCRATCH_LEN(PLANT_MAX_NX)];
    rk4_t rk;
    int arm4;                    /* arm2 with only mechanical states: arm2_plant_rk4 */
    sensors_rng_t rng;
    plant_err_t err;
    double clearance_min_m;      /* smallest truth.clearance_m plant_sense saw since reset */
    camera_t cam;                /* the camera's state (cfg.camera.enabled) */
} plant_t;

/* Defaults: arm2 kind, book arm data, torque drive, Problem 5.2 motor, Problem 8.4 joint,
 * default base, Problem 9.3 plane (disabled), 16-bit encoders on the joints, 4096 cpr
 * incremental encoders, force sensor 0.01 N LSB +/- 1000 N, seed 1, 1 ms, 10 substeps. */
void plant_config_default(plant_config_t *cfg);

/* Checks every parameter set the kind uses. Returns 0 or -1. */
int plant_config_check(const plant_config_t *cfg);

/* Copies cfg, checks it, and resets. Returns 0, or -1 (NULL or invalid config). */
int plant_init(plant_t *self, const plant_config_t *cfg);

/* Back to the initial state of the config, t = 0, PRNG re-seeded; err counters are kept. */
void plant_reset(plant_t *self);

/* Advances one control period with the input held. Cannot fail (see plant_err_t). */
void plant_step(plant_t *self, const plant_input_t *in);

/* Sensor readings and true state at the current time. Draws noise from the plant's PRNG. */
void plant_sense(plant_t *self, plant_sensors_t *out);

/* The joints a kind's encoders read and the wire carries (2 for the two-joint and one-input
 * kinds, 3 for planar3_kin, 4 for scara_kin); 0 for a value outside plant_kind_t. */
int plant_kind_joints(plant_kind_t kind);

/* Name <-> enum helpers for the scenario parser and the log; NULL/-1 for unknown. */
const char *plant_kind_name(plant_kind_t kind);
int plant_kind_from_name(const char *name);
int plant_in_mode_from_name(const char *name);

#endif /* HOST_SIM_PLANT_H */
