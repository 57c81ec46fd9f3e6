/* plant_planar3_kin.c - the planar3_kin kind of host_sim/plant.h: a three-link planar arm as the
 * manual's kinematic plant (Sect. 3.7, Problem 3.21: the controlled arm is an integrator,
 * q' = u), input act[0..2]: velocity = joint speeds (rad/s), no rating. Links a1..a3
 * (plant_config_t.planar_a_m, [planar3]); q_i is the angle of link i relative to link i - 1
 * (docs/conventions.md). Truth: q, q' = u, the tip (x, y) and its angle phi = q1 + q2 + q3 from
 * the direct kinematics in double; the links' clearance to the workspace's circle (the distance
 * of Solution 3.9 with link radius 0) is plant.c's. The encoders read the joint angles.
 * Operations table: host_sim/plant_ops.h. */
#include "host_sim/plant_ops.h"

#include <math.h>
#include <stddef.h>

static int planar3_check(const plant_config_t *cfg)
{
    return plant_kin_check_lengths(cfg->planar_a_m, 3);
}

static void planar3_sense(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT],
                          double f[2])
{
    double x = 0.0, y = 0.0, th = 0.0;
    (void)f;
    for (int j = 0; j < 3; ++j) {
        th += self->x[j];
        x += self->cfg.planar_a_m[j] * cos(th);
        y += self->cfg.planar_a_m[j] * sin(th);
        out->truth.q_rad[j] = self->x[j];
        out->truth.dq_rad_s[j] = self->u[j];
        ang[j] = self->x[j];
    }
    out->truth.tip_m[0] = x;
    out->truth.tip_m[1] = y;
    out->truth.tip_phi_rad = th;
}

const plant_ops_t plant_ops_planar3_kin = {
    .name = "planar3_kin",
    .nx = 3,
    .n_act = 3,
    .n_joints = 3,
    .check = planar3_check,
    .input_mode = plant_kin_input_mode,
    .rated_limit = plant_kin_rated_limit,
    .init = plant_kin_init,
    .reset = plant_kin_reset,
    .advance = plant_kin_advance,
    .sense = planar3_sense,
    .wire_force_raw = NULL,
};
