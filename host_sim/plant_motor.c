/* plant_motor.c - the motor kind of host_sim/plant.h: the standalone DC servomotor of
 * host_sim/motor.h, unloaded, input act[0]: voltage (V, drive reference), the rating's limit
 * supply_v / g_v. The encoders read the rotor angle; on the wire the force sensor's channel 0
 * carries the armature current (plant_wire.h). Operations table: host_sim/plant_ops.h. */
#include "host_sim/plant_ops.h"

#include <stddef.h>

static int motor_check(const plant_config_t *cfg)
{
    return motor_params_check(&cfg->motor);
}

static plant_in_mode_t motor_input_mode(const plant_config_t *cfg)
{
    (void)cfg;
    return plant_in_voltage;
}

static double motor_rated_limit(const plant_config_t *cfg)
{
    return cfg->rating.supply_v / cfg->motor.g_v;
}

static void motor_kind_deriv(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    motor_deriv(&self->cfg.motor, x, self->u[0], 0.0, dx, NULL);
}

static int motor_init(plant_t *self)
{
    return plant_rk4_init(self, (size_t)motor_nx, motor_kind_deriv);
}

static void motor_reset(plant_t *self)
{
    self->x[motor_x_theta_m] = self->cfg.q0_rad[0];
    self->x[motor_x_w_m] = self->cfg.dq0_rad_s[0];
}

/* Rotor angle and speed, the armature current and the motor torque k_t i_a. */
static void motor_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT], double f[2])
{
    const double *x = self->x;
    motor_out_t mo;
    double dx[motor_nx];
    (void)f;
    motor_deriv(&self->cfg.motor, x, self->u[0], 0.0, dx, &mo);
    out->truth.q_rad[0] = x[motor_x_theta_m];
    out->truth.dq_rad_s[0] = x[motor_x_w_m];
    out->truth.i_a_a[0] = mo.i_a_a;
    out->truth.tau_nm[0] = mo.c_m_nm;
    ang[0] = x[motor_x_theta_m];
}

/* Motor bench: no force sensor; its ADC channel 0 measures the armature current, in counts of
 * the force sensor's LSB with its noise, bias and range. */
static void motor_wire_force_raw(plant_t *self, const plant_sensors_t *sens, int32_t raw[2])
{
    raw[0] = sensors_force_counts(&self->cfg.force, sens->truth.i_a_a[0], &self->rng);
}

const plant_ops_t plant_ops_motor = {
    .name = "motor",
    .nx = motor_nx,
    .n_act = 1,
    .n_joints = 2,
    .check = motor_check,
    .input_mode = motor_input_mode,
    .rated_limit = motor_rated_limit,
    .init = motor_init,
    .reset = motor_reset,
    .advance = plant_rk4_substeps,
    .sense = motor_sense,
    .wire_force_raw = motor_wire_force_raw,
};
