/* plant_scara_kin.c - the scara_kin kind of host_sim/plant.h: the SCARA of Problem 2.13 as the
 * manual's kinematic plant (Problems 3.22, 10.9, 10.11: the controlled arm is an integrator,
 * q' = u), input act[0..3]: velocity = joint speeds theta1', theta2' (rad/s), d3' (m/s),
 * theta4' (rad/s), no rating. Links a1, a2 (plant_config_t.scara_a_m, [scara]); the frames of
 * the manual's DH table, every joint axis pointing down (docs/kinematics.md): p_x = a1 c1 +
 * a2 c12, p_y = a1 s1 + a2 s12, p_z = d3 (z_0 down, no base height), phi = theta1 + theta2 +
 * theta4. Truth: q, q' = u and that pose, in double. The encoders read the joints (joint 3's
 * absolute and incremental encoders read d3 in m times their gear: a lead screw of lead L has
 * gear 2 pi / L rad/m). Operations table: host_sim/plant_ops.h. */
#include "host_sim/plant_ops.h"

#include <math.h>
#include <stddef.h>

static int scara_check(const plant_config_t *cfg)
{
    return plant_kin_check_lengths(cfg->scara_a_m, 2);
}

static void scara_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT],
                        double f[2])
{
    const double *q = self->x;
    const double a1 = self->cfg.scara_a_m[0], a2 = self->cfg.scara_a_m[1];
    (void)f;
    for (int j = 0; j < 4; ++j) {
        out->truth.q_rad[j] = q[j];
        out->truth.dq_rad_s[j] = self->u[j];
        ang[j] = q[j];
    }
    double x[4];
    scara_plant_pose(a1, a2, q, x);
    out->truth.tip_m[0] = x[0];
    out->truth.tip_m[1] = x[1];
    out->truth.tip_z_m = x[2];
    out->truth.tip_phi_rad = x[3];
}

const plant_ops_t plant_ops_scara_kin = {
    .name = "scara_kin",
    .nx = 4,
    .n_act = 4,
    .n_joints = 4,
    .check = scara_check,
    .input_mode = plant_kin_input_mode,
    .rated_limit = plant_kin_rated_limit,
    .init = plant_kin_init,
    .reset = plant_kin_reset,
    .advance = plant_kin_advance,
    .sense = scara_sense,
    .wire_force_raw = NULL,
};
