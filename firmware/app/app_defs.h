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
    app_err_arith = 7      /* arithmetic not available for this controller kind, or (q16_16)
                              a sensing scale outside its fixed-point range (sense.c
                              sense_init_q: e.g. gear_enc / servo.gear outside [1e-3, 1e5]) */
} app_status_t;

typedef struct app_s app_t;

/* One controller of the table (app.c): init is called by app_init after the generic range
 * checks and may reject law-specific values (NULL: nothing to check); reset zeroes the law's
 * state (NULL: none); step writes u[j] for every joint and cannot fail. */
typedef struct {
    app_status_t (*init)(app_t *self);
    void (*reset)(app_t *self);
    void (*step)(app_t *self, float u[APP_N_JOINTS]);
} app_ctl_vtable_t;

#endif /* FIRMWARE_APP_APP_DEFS_H */
