/* plant_base.c - the base kind of host_sim/plant.h: the differential-drive base of
 * host_sim/ddrive_plant.h, input act[0], act[1]: velocity = left, right wheel speed commands
 * (rad/s), no rating limit. The encoders and the wheel counters read the wheel angles.
 * Operations table: host_sim/plant_ops.h. */
#include "host_sim/plant_ops.h"

#include <math.h>
#include <stddef.h>

static int base_check(const plant_config_t *cfg)
{
    int i;
    for (i = 0; i < 3; ++i) {
        if (!isfinite(cfg->pose0[i])) {
            return -1;
        }
    }
    return ddrive_params_check(&cfg->base);
}

static plant_in_mode_t base_input_mode(const plant_config_t *cfg)
{
    (void)cfg;
    return plant_in_velocity;
}

static double base_rated_limit(const plant_config_t *cfg)
{
    (void)cfg;
    return 0.0;
}

static void base_deriv(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    ddrive_deriv(&self->cfg.base, x, self->u[0], self->u[1], dx);
}

static int base_init(plant_t *self)
{
    return plant_rk4_init(self, (size_t)ddrive_nx, base_deriv);
}

static void base_reset(plant_t *self)
{
    const plant_config_t *c = &self->cfg;
    self->x[ddrive_x_x] = c->pose0[0];
    self->x[ddrive_x_y] = c->pose0[1];
    self->x[ddrive_x_th] = c->pose0[2];
    self->x[ddrive_x_w_l] = c->dq0_rad_s[0];
    self->x[ddrive_x_w_r] = c->dq0_rad_s[1];
    self->x[ddrive_x_phi_l] = c->q0_rad[0];
    self->x[ddrive_x_phi_r] = c->q0_rad[1];
}

/* Wheel angles and speeds (left, right), the posture, and the wheel counters. */
static void base_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT], double f[2])
{
    const double *x = self->x;
    int i;
    (void)f;
    out->truth.q_rad[0] = x[ddrive_x_phi_l];
    out->truth.q_rad[1] = x[ddrive_x_phi_r];
    out->truth.dq_rad_s[0] = x[ddrive_x_w_l];
    out->truth.dq_rad_s[1] = x[ddrive_x_w_r];
    out->truth.pose[0] = x[ddrive_x_x];
    out->truth.pose[1] = x[ddrive_x_y];
    out->truth.pose[2] = x[ddrive_x_th];
    ang[0] = x[ddrive_x_phi_l];
    ang[1] = x[ddrive_x_phi_r];
    for (i = 0; i < 2; ++i) {
        out->wheel_counts[i] = sensors_incenc_counts(&self->cfg.wheel[i], ang[i]);
    }
}

const plant_ops_t plant_ops_base = {
    .name = "base",
    .nx = ddrive_nx,
    .n_act = 2,
    .n_joints = 2,
    .check = base_check,
    .input_mode = base_input_mode,
    .rated_limit = base_rated_limit,
    .init = base_init,
    .reset = base_reset,
    .advance = plant_rk4_substeps,
    .sense = base_sense,
    .wire_force_raw = NULL,
};
