/*
 * firmware/app/ctl_current.h - current loop of Problem 5.3 (ctl_current.c): its configuration,
 * state and table entry.
 */
#ifndef FIRMWARE_APP_CTL_CURRENT_H
#define FIRMWARE_APP_CTL_CURRENT_H

#include "firmware/app/app_defs.h"
#include "firmware/app/app_keys.h"
#include "firmware/core/pid.h"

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

/* State of the current loop; the monitor fields are for logging. */
typedef struct {
    pid_f32_t pi;              /* the textbook PI (pid.h, pid_cfg_textbook_pi): kp = K_I T_I,
                                  ki = K_I, Ts = ts_s, clamp +/- servo[0].u_max, V */
    uint32_t tick;             /* ts_s periods since reset */
    float i_a_a;               /* monitor: measured current */
    float v_ref_v;             /* monitor: v'_c of this period */
} app_cur_state_t;

#ifndef APP_LAWS_CURRENT /* linked in this image (app_laws.h) */
#define APP_LAWS_CURRENT APP_LAWS_ALL
#endif

/* The family's descriptor (app_families.h). */
#define APP_FAMILY_CURRENT(K, CFG, STATE, KEYS) \
    K(current_pi, 1, 0) /* Problem 5.3: current loop PI (own period) */ \
    CFG(app_cur_cfg_t, cur) \
    STATE(app_cur_state_t, cur) \
    KEYS(app_keys_current)

#endif /* FIRMWARE_APP_CTL_CURRENT_H */
