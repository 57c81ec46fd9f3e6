/* plant_arm2.c - the arm2 kind of host_sim/plant.h: the two-link arm of host_sim/arm2_plant.h
 * with its two motors, torque or voltage drive, and the compliant plane of host_sim/plane.h on
 * the tip when cfg.plane_enabled. Operations table: host_sim/plant_ops.h.
 *
 * Input act[0..1] per joint: torque (N m, joint side) with the torque drive, voltage (V, drive
 * reference) with the voltage drive. Without motor electrical states (torque drive, or algebraic
 * motors) only q, qd are integrated, with the specialized arm2_plant_rk4 (self->arm4); else RK4
 * over the arm2_plant_nx_active states. The derivative is chosen once in init, so a disabled
 * plane costs nothing per evaluation. */
#include "host_sim/plant_ops.h"

#include <stddef.h>

static int arm2_check(const plant_config_t *cfg)
{
    arm2_plant_t tmp;
    const motor_params_t m[2] = {cfg->motor, cfg->motor};
    if (arm2_plant_init(&tmp, &cfg->arm, cfg->arm_drive, m) != 0) {
        return -1;
    }
    if (cfg->plane_enabled && plane_params_check(&cfg->plane) != 0) {
        return -1;
    }
    return 0;
}

static plant_in_mode_t arm2_input_mode(const plant_config_t *cfg)
{
    return cfg->arm_drive == arm2_plant_drive_voltage ? plant_in_voltage : plant_in_torque;
}

/* Torque drive: torque_limit_nm; voltage drive: the reference that drives g_v u to supply_v. */
static double arm2_rated_limit(const plant_config_t *cfg)
{
    return cfg->arm_drive != arm2_plant_drive_voltage ? cfg->rating.torque_limit_nm
                                                      : cfg->rating.supply_v / cfg->motor.g_v;
}

/* The plane's force at the tip position p_m and velocity v_m_s (ctx: the plane's parameters). */
static void plane_force(const void *ctx, const double p_m[2], const double v_m_s[2], double f[2])
{
    plane_contact_t c;
    plane_contact((const plane_params_t *)ctx, p_m, v_m_s, &c);
    f[0] = c.f_n[0];
    f[1] = c.f_n[1];
}

/* The arm's hot path: only the arm2_plant_nx_active states are integrated, the motors'
 * constant electrical states are not touched. */
static void deriv_arm2(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    arm2_plant_deriv_active(&self->arm, x, self->u, NULL, NULL, dx);
}

static void deriv_arm2_plane(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    arm2_plant_deriv_active(&self->arm, x, self->u, plane_force, &self->cfg.plane, dx);
}

static int arm2_init(plant_t *self)
{
    const plant_config_t *cfg = &self->cfg;
    const motor_params_t m[2] = {cfg->motor, cfg->motor};
    if (arm2_plant_init(&self->arm, &cfg->arm, cfg->arm_drive, m) != 0) {
        return -1;
    }
    self->arm4 = arm2_plant_nx_active(&self->arm) == 4;
    return plant_rk4_init(self, (size_t)arm2_plant_nx_active(&self->arm),
                          cfg->plane_enabled ? deriv_arm2_plane : deriv_arm2);
}

static void arm2_reset(plant_t *self)
{
    const plant_config_t *c = &self->cfg;
    self->x[arm2_plant_x_q1] = c->q0_rad[0];
    self->x[arm2_plant_x_q2] = c->q0_rad[1];
    self->x[arm2_plant_x_dq1] = c->dq0_rad_s[0];
    self->x[arm2_plant_x_dq2] = c->dq0_rad_s[1];
}

static void arm2_advance(plant_t *self, double h)
{
    if (self->arm4) {
        /* the same RK4 steps as plant_rk4_substeps, specialized (arm2_plant_rk4) */
        arm2_plant_rk4(&self->arm, self->x, self->u,
                       self->cfg.plane_enabled ? plane_force : NULL, &self->cfg.plane, h,
                       self->cfg.substeps);
    } else {
        plant_rk4_substeps(self, h);
    }
}

/* Tip force of the plane at state x; zero when the plane is disabled. */
static void tip_force(const plant_t *self, const double *x, double f[2])
{
    plane_contact_t c;
    double p[2], v[2];
    const double q[2] = {x[arm2_plant_x_q1], x[arm2_plant_x_q2]};
    const double qd[2] = {x[arm2_plant_x_dq1], x[arm2_plant_x_dq2]};
    if (!self->cfg.plane_enabled) {
        f[0] = 0.0;
        f[1] = 0.0;
        return;
    }
    arm2_plant_fk(&self->arm, q, p);
    arm2_plant_tip_velocity(&self->arm, q, qd, v);
    plane_contact(&self->cfg.plane, p, v, &c);
    f[0] = c.f_n[0];
    f[1] = c.f_n[1];
}

/* Joint angles and speeds, the torques applied, the tip and its force, the armature currents
 * (voltage drive); the encoders read the joint angles. */
static void arm2_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT], double f[2])
{
    const double *x = self->x;
    const double q[2] = {x[arm2_plant_x_q1], x[arm2_plant_x_q2]};
    int i;
    tip_force(self, x, f);
    arm2_plant_tau(&self->arm, x, self->u, out->truth.tau_nm);
    arm2_plant_fk(&self->arm, q, out->truth.tip_m);
    for (i = 0; i < 2; ++i) {
        out->truth.q_rad[i] = q[i];
        out->truth.dq_rad_s[i] = x[arm2_plant_x_dq1 + i];
        out->truth.f_tip_n[i] = f[i];
        if (self->cfg.arm_drive == arm2_plant_drive_voltage) {
            motor_out_t mo;
            const int off = (i == 0) ? arm2_plant_x_m1 : arm2_plant_x_m2;
            motor_elec_output(&self->arm.motor[i], x + off, self->u[i],
                              motor_speed_from_joint(&self->arm.motor[i], x[2 + i]), &mo);
            out->truth.i_a_a[i] = mo.i_a_a;
        }
    }
    ang[0] = q[0];
    ang[1] = q[1];
}

const plant_ops_t plant_ops_arm2 = {
    .name = "arm2",
    .nx = arm2_plant_nx,
    .n_act = 2,
    .n_joints = 2,
    .check = arm2_check,
    .input_mode = arm2_input_mode,
    .rated_limit = arm2_rated_limit,
    .init = arm2_init,
    .reset = arm2_reset,
    .advance = arm2_advance,
    .sense = arm2_sense,
    .wire_force_raw = NULL,
};
