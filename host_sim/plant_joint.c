/* plant_joint.c - the joint kind of host_sim/plant.h: one joint drive
 * M(s) = k_m / (s (1 + s T_m)) (host_sim/joint_tf.h), input act[0]: voltage (V), the rating's
 * supply_v its limit (no g_v). The encoders read theta. Operations table: host_sim/plant_ops.h. */
#include "host_sim/plant_ops.h"

#include <stddef.h>

static int joint_check(const plant_config_t *cfg)
{
    return joint_tf_params_check(&cfg->joint);
}

static plant_in_mode_t joint_input_mode(const plant_config_t *cfg)
{
    (void)cfg;
    return plant_in_voltage;
}

static double joint_rated_limit(const plant_config_t *cfg)
{
    return cfg->rating.supply_v;
}

static void joint_deriv(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    joint_tf_deriv(&self->cfg.joint, x, self->u[0], dx);
}

static int joint_init(plant_t *self)
{
    return plant_rk4_init(self, (size_t)joint_tf_nx, joint_deriv);
}

static void joint_reset(plant_t *self)
{
    self->x[joint_tf_x_theta] = self->cfg.q0_rad[0];
    self->x[joint_tf_x_omega] = self->cfg.dq0_rad_s[0];
}

static void joint_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT], double f[2])
{
    const double *x = self->x;
    (void)f;
    out->truth.q_rad[0] = x[joint_tf_x_theta];
    out->truth.dq_rad_s[0] = x[joint_tf_x_omega];
    ang[0] = x[joint_tf_x_theta];
}

const plant_ops_t plant_ops_joint = {
    .name = "joint",
    .nx = joint_tf_nx,
    .n_act = 1,
    .n_joints = 2,
    .check = joint_check,
    .input_mode = joint_input_mode,
    .rated_limit = joint_rated_limit,
    .init = joint_init,
    .reset = joint_reset,
    .advance = plant_rk4_substeps,
    .sense = joint_sense,
    .wire_force_raw = NULL,
};
