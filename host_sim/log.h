/* log.h - CSV log of a plant run: one header row of named columns with units, then one row per
 * control period, full double precision (%.17g) for the true state.
 *
 * Columns: t_s, q1_rad, q2_rad, dq1_rad_s, dq2_rad_s, tau1_nm, tau2_nm, u1, u2 (input held over
 * the period: V, N m or rad/s per the plant kind), ia1_a, ia2_a, tip_x_m, tip_y_m, f_x_n, f_y_n,
 * x_m, y_m, theta_rad, enc1_gray, enc2_gray, incr1_counts, incr2_counts, wheel_l_counts,
 * wheel_r_counts, force_x_raw, force_y_raw, clearance_m (the true arm's or base's clearance to
 * the obstacles of [plan] workspace, host_sim/obstacles.h; inf without one); then, for a kind
 * of more than two joints (planar3_kin, scara_kin, scara), per joint j = 3 .. n: qj_rad,
 * dqj_rad_s, uj, encj_gray, incrj_counts, tauj_nm (scara: joint 3's force, N; 0 for the kinematic
 * kinds), and the pose's tip_z_m, tip_phi_rad (tip_x_m, tip_y_m are the
 * columns above); then, with a camera ([camera], host_sim/camera.h), cam_frame and per point i:
 * cam_si_x, cam_si_y (normalized image coordinates as the camera reports them), cam_si_status
 * (0 ok, 1 behind, 2 outside the image), cam_zi_m (its true depth). Host-side only (stdio).
 * The encoder counters are logged as the wire carries them (host_sim/plant_wire.h): enc*_gray the
 * low 16 bits of the Gray word (0..65535), incr*_counts and wheel_*_counts the int32 two's
 * complement word of the free-running counter (one count below 0 is -1, not 4294967295).
 */
#ifndef HOST_SIM_LOG_H
#define HOST_SIM_LOG_H

#include <stddef.h>
#include <stdio.h>

#include "host_sim/plant.h"

typedef struct {
    FILE *f;
    int owns;  /* 1 when log_open opened the file */
} simlog_t;

/* path "-" is stdout. Writes the header of the plant of cfg (its kind's joints, its camera).
 * Returns 0 or -1 (errno set by fopen). */
int log_open(simlog_t *self, const char *path, const plant_config_t *cfg);
#define LOG_ROW_MAX 2048 /* bytes of one row, '\n' and NUL included (56 fields of <= 25 chars) */

/* One row ('\n' included) into buf (len bytes, LOG_ROW_MAX is enough). Returns its length, 0
 * when it does not fit. */
size_t log_format_row(const plant_sensors_t *s, char *buf, size_t len);
/* Returns 0, or -1 on a write error. */
int log_row(simlog_t *self, const plant_sensors_t *s);
/* Flushes and closes. Returns 0, or -1 when a write failed. */
int log_close(simlog_t *self);
/* The header line (no newline) of the two-joint kinds, for documentation and tests. */
const char *log_header(void);
/* The header line (no newline) of the plant of cfg into buf; its length, 0 when it does not
 * fit. */
size_t log_header_cfg(const plant_config_t *cfg, char *buf, size_t len);

#endif /* HOST_SIM_LOG_H */
