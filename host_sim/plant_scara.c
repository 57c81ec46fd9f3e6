/* plant_scara.c - the scara kind of host_sim/plant.h: the SCARA of Problem 7.3 with its
 * dynamics (host_sim/scara_plant.h), input act[0..3]: torque = joint torques (N m; joint 3 a
 * force, N), the rating's torque_limit_nm its limit. Links 1 and 2 (lengths, masses, inertias,
 * gears, motors, friction) are [arm2]'s, the last link [scara]'s m_l3_kg, i_l4_kgm2 and friction;
 * [scara] a1_m, a2_m are scara_kin's only. RK4 over q, qd with the input held. Truth: q, qd, the
 * torques applied and the pose [p_x p_y p_z phi] as scara_kin's. Holding brakes: scara_advance. The encoders read the joints
 * (joint 3 through its gear, as scara_kin). Operations table: host_sim/plant_ops.h. */
#include "host_sim/plant_ops.h"

#include <math.h>
#include <stddef.h>

static int scara_check(const plant_config_t *cfg)
{
    return scara_plant_check(&cfg->arm, &cfg->scara_last);
}

static plant_in_mode_t scara_input_mode(const plant_config_t *cfg)
{
    (void)cfg;
    return plant_in_torque;
}

static double scara_rated_limit(const plant_config_t *cfg)
{
    return cfg->rating.torque_limit_nm;
}

static void scara_deriv(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    for (int j = 0; j < 4; ++j) {
        dx[j] = x[4 + j];
    }
    scara_plant_accel(&self->cfg.arm, &self->cfg.scara_last, x, x + 4, self->u, dx + 4);
}

/* The holding brakes (plant_input_t.brake, asked for with WIRE_CMD_FLAG_BRAKE or when no valid
 * command arrives): every joint held where it is, its velocity 0 within the period (an ideal
 * brake: its torque is not modelled; the controller's latched faults ask for it, so a torque-
 * driven joint 3 does not drop under gravity when its command goes to zero). Otherwise RK4. */
static void scara_advance(plant_t *self, double h)
{
    if (self->brake) {
        for (int j = 0; j < 4; ++j) {
            self->x[4 + j] = 0.0;
        }
        return;
    }
    plant_rk4_substeps(self, h);
}

static int scara_init(plant_t *self)
{
    return plant_rk4_init(self, (size_t)SCARA_PLANT_NX, scara_deriv);
}

static void scara_reset(plant_t *self)
{
    for (int j = 0; j < 4; ++j) {
        self->x[j] = self->cfg.q0_rad[j];
        self->x[4 + j] = self->cfg.dq0_rad_s[j];
    }
}

static void scara_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT],
                        double f[2])
{
    const double *q = self->x;
    const double a1 = self->cfg.arm.a1_m, a2 = self->cfg.arm.a2_m;
    (void)f;
    for (int j = 0; j < 4; ++j) {
        out->truth.q_rad[j] = q[j];
        out->truth.dq_rad_s[j] = q[4 + j];
        out->truth.tau_nm[j] = self->u[j];
        ang[j] = q[j];
    }
    double x[4];
    scara_plant_pose(a1, a2, q, x);
    out->truth.tip_m[0] = x[0];
    out->truth.tip_m[1] = x[1];
    out->truth.tip_z_m = x[2];
    out->truth.tip_phi_rad = x[3];
}

const plant_ops_t plant_ops_scara = {
    .name = "scara",
    .nx = SCARA_PLANT_NX,
    .n_act = 4,
    .n_joints = 4,
    .check = scara_check,
    .input_mode = scara_input_mode,
    .rated_limit = scara_rated_limit,
    .init = scara_init,
    .reset = scara_reset,
    .advance = scara_advance,
    .sense = scara_sense,
    .wire_force_raw = NULL,
};
