/*
 * firmware/app/app_defs.h - what every module of firmware/app shares: the joint count, the
 * period, the status codes, the law list of the image (app_laws.h) and the law interface
 * {init, reset, step}. app.h is the application's contract; this header only lets the law,
 * sensing and helper headers name those types without including each other.
 */
#ifndef FIRMWARE_APP_APP_DEFS_H
#define FIRMWARE_APP_APP_DEFS_H

#include <stdint.h>

#include "firmware/app/app_laws.h"
#include "msgs/wire.h"

/* Joints: an application drives app_config_t.n_joints joints, 1..APP_MAX_JOINTS (the arrays of
 * app_config_t, app_t and the monitor have APP_MAX_JOINTS entries). The laws of the two-link
 * arm, the single joint, the motor and the base drive APP_N_JOINTS = 2 (a one-input plant's
 * joint 2 idle); a law for any count says so in its table row (app_ctl_vtable_t.any_joints). */
#if defined(APP_MAX_JOINTS_IMAGE) /* an image whose laws drive fewer (app_laws.h) */
#define APP_MAX_JOINTS APP_MAX_JOINTS_IMAGE
#else
#define APP_MAX_JOINTS WIRE_MAX_JOINTS
#endif
#define APP_N_JOINTS WIRE_N_JOINTS
#define APP_TS_S 0.001f         /* control period, s (1 kHz, every simulation of the manual) */
#define APP_U_LIMIT 8000.0f     /* largest |u| a config may ask for (below WIRE_U_MAX) */

typedef enum {
    app_ok = 0,
    app_err_null = 1,      /* a pointer argument was NULL */
    app_err_kind = 2,      /* unknown controller kind, or a kind whose law family is not linked
                              in this image (app_laws.h; the table of app.c) */
    app_err_gain = 3,      /* a gain or time constant is out of range or not finite */
    app_err_traj = 4,      /* trajectory spec infeasible (e.g. trapezoid cruise velocity) */
    app_err_encoder = 5,   /* encoder config out of range */
    app_err_model = 6,     /* arm model parameters rejected by arm2_init_f32 */
    app_err_arith = 7,     /* arithmetic not available for this controller kind, or (q16_16)
                              a sensing scale outside its fixed-point range (sense.c
                              sense_init_q: e.g. gear_enc / servo.gear outside [1e-3, 1e5]) */
    app_err_joints = 8     /* n_joints outside 1..APP_MAX_JOINTS, or not the count the law
                              drives (app_ctl_vtable_t.any_joints) */
} app_status_t;

typedef struct app_s app_t;

/* One controller of the table (app.c): init is called by app_init after the generic range
 * checks and may reject law-specific values (NULL: nothing to check); reset zeroes the law's
 * state (NULL: none); step writes u[j] for every joint (j < n_joints) and cannot fail.
 * any_joints: 0, the law drives APP_N_JOINTS joints (app_init refuses another n_joints with
 * app_err_joints); 1, any count its init accepts.
 * fast (NULL: none): the law's part that runs every period when the law itself runs every
 * cfg.law_ticks periods (a multi-rate law: an estimator at the period, the law at k T_s; app.c
 * "Multi-rate"); it runs before step, after the sensing. */
typedef struct {
    app_status_t (*init)(app_t *self);
    void (*reset)(app_t *self);
    void (*step)(app_t *self, float u[APP_MAX_JOINTS]);
    uint8_t any_joints;
    void (*fast)(app_t *self);
} app_ctl_vtable_t;

#endif /* FIRMWARE_APP_APP_DEFS_H */
