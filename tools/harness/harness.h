/*
 * tools/harness/harness.h - the in-process closed loop: simulated plant (host_sim/plant.h) and
 * control application (firmware/app/app.h) stepped together at 1 kHz, without any transport.
 * The ONLY place that links firmware/ and host_sim/ together; both sides only see msgs/wire.h.
 *
 * One period k (t_k = k T_s):
 *   plant_sense -> wire_state_t (raw encoder words, as the bus would carry them)
 *   cycle_offer_state + cycle_step (firmware/app/cycle.h: the runtime every port drives; here
 *   every state arrives, so every step is app_step(state, k)) -> wire_cmd_t
 *   wire_cmd_t -> plant_input_t (mode and value, held over the period: zero-order hold)
 *   plant_step (RK4 substeps)
 * Deterministic: no clock, no threads; the same scenario gives a bit-identical log.
 *
 * Statistics (harness_stats_t): the tracking error is e = q_d - q_true (the reference of the app
 * minus the plant's true joint angle, not the quantized measurement), per joint, over every
 * period whose reference time is >= stats_from_s.
 */
#ifndef TESTS_HARNESS_HARNESS_H
#define TESTS_HARNESS_HARNESS_H

#include <stdint.h>
#include <stdio.h>

#include "firmware/app/app.h"
#include "firmware/app/cycle.h"
#include "host_sim/plant.h"
#include "msgs/host/scenario_file.h"
#include "msgs/wire.h"

typedef struct {
    uint32_t periods;
    double sum_sq_e[APP_MAX_JOINTS];  /* rad^2 */
    double max_abs_e[APP_MAX_JOINTS]; /* rad */
    double max_abs_u[APP_MAX_JOINTS]; /* V (or the unit of the mode) */
} harness_stats_t;

typedef struct {
    plant_t plant;
    app_t app;
    cycle_t cyc;           /* the controller's runtime (cycle.h), as every port drives it */
    uint32_t cycle;
    wire_state_t state;
    wire_cmd_t cmd;
    plant_sensors_t sens;
    harness_stats_t stats;
    double stats_from_s;   /* statistics start here (default 0) */
    double duration_s;     /* the scenario's [sim] duration (harness_load), s */
    FILE *log;             /* CSV sink, NULL = none */
} harness_t;

/* Inits plant and app from configs (copies). Returns 0, -1 when plant_init fails, or -2 - st when
 * app_init fails with status st. */
int harness_init(harness_t *h, const plant_config_t *pc, const app_config_t *ac);

/* Loads both parts of a scenario file (plant: host_sim/scenario.h, controller:
 * firmware/port/host/ctl_scenario.h) and inits. On error, writes one line to err and returns
 * -1 (file/syntax: the caller exits 2) or -2 (plant/app init). */
int harness_load(harness_t *h, const char *path, char *err, size_t err_len);

/* harness_load with overrides (sets, NULL: none; "SECTION.KEY=VALUE"): both readers get them
 * after the file's lines (scenario_load_sets, ctl_scenario_load_sets), so a section neither
 * reader knows is an error, as in the file. */
int harness_load_sets(harness_t *h, const char *path, const scenario_sets_t *sets, char *err,
                      size_t err_len);

/* Writes the CSV header to h->log (if set). Columns:
 * t_s, q_d1_rad, q_d2_rad, q1_rad, q2_rad, e1_rad, e2_rad, qm1_rad, qm2_rad, qd1_rad_s,
 * qd2_rad_s, u1, u2, mode1, mode2, tau1_nm, tau2_nm, fault, then the task-space, base and
 * current-loop columns: tip_x_m, tip_y_m, f_x_n, f_y_n (plant truth: tip, force of the plane on
 * the tip), e_xc_m, e_yc_m, e_nu_ctl_m_s, lambda_n (interaction laws' monitor, 9.3/9.10;
 * e_nu_ctl_m_s is the law's own velocity error along x_c, formed from the controller's
 * quantized joint-velocity estimate, not the tip's true velocity error: see e_nu_true_m_s),
 * pose_x_m, pose_y_m, pose_th_rad (true base posture), odo_x_m, odo_y_m, odo_th_rad, v_m_s,
 * w_rad_s (base laws' odometry and command, 11.16/11.18), i_a_a (true armature current),
 * v_ref_v (5.3 reference), then m_load_hat_kg (model-based laws' payload estimate, kg: 8.14
 * adapts it, the others hold their model's m_L), dq1_rad_s, dq2_rad_s (true joint speeds, as the
 * plant log's; qd*_rad_s above are the controller's estimates), e_nu_true_m_s (9.3/9.10: the
 * path's sdot_d minus the true tip velocity along x_c, the velocity error of the manual's
 * figures; 0 for other laws), tip_d_x_m, tip_d_y_m (the desired tip position of the laws with
 * one: 9.3/9.10 and 8.15/8.16; 0 for the others), qd_d1_rad_s, qd_d2_rad_s, qdd_d1_rad_s2,
 * qdd_d2_rad_s2 (the joint reference's velocity and acceleration of the period), clearance_m
 * (the plant's true clearance to the obstacles of [plan] workspace, host_sim/obstacles.h; inf
 * without one). A controller of more than two joints adds, per joint from 3 on, q_dJ_rad, qJ_rad,
 * eJ_rad, qmJ_rad, qdJ_rad_s, uJ, modeJ, qd_dJ_rad_s, then tip_z_m, tip_phi_rad (the pose's p_z,
 * phi) and its task-space monitor (app_monitor_t): x_d1..4 (task_d), x_c1..4 (task), e_c1..4
 * (task_e), dist_c_m, clik_status (task_status); with a [camera], per point cam_sI_x, cam_sI_y,
 * cam_sI_status (the image the camera sends that period, as plant.csv names it). t_s = cycle * the
 * plant's period_s.
 * Motor kind: analog channel 0 (wire_state_t.force_raw[0]) carries the armature current in
 * counts of [sensors] force_lsb_n amperes (the 5.3 current loop reads it). The sensors -> wire
 * state and command -> plant input mappings are host_sim/plant_wire.h, shared with `host_sim
 * serve`, so a lockstep run over a link equals this loop bit for bit. */
void harness_log_header(harness_t *h);

/* The bookkeeping of one period, after app_step: writes the tracking error e[j] = q_d - q_true
 * (rad; the app's reference minus h->sens.truth, the plant's sensed period start) and, if the
 * reference time is >= stats_from_s, adds e and the app's output h->cmd.u to h->stats. Used by
 * harness_step and by loops that put something between app and plant (tools/vm/harness_can.c:
 * the CAN codec), so their statistics are the same. Cannot fail. */
void harness_track(harness_t *h, double e[APP_MAX_JOINTS]);

/* One closed-loop period (see top); logs one row if h->log. Cannot fail. */
void harness_step(harness_t *h);

/* Runs round(duration_s / period_s) periods (period_s: the plant's, 1 ms but for 5.3). */
void harness_run(harness_t *h, double duration_s);

/* RMS tracking error of joint j over the statistics window, rad. */
double harness_rms_e(const harness_t *h, unsigned j);

/* Human-readable summary: per joint RMS and max |e|, max |u|; app and plant counters. */
void harness_print_summary(const harness_t *h, FILE *out);

#endif /* TESTS_HARNESS_HARNESS_H */
