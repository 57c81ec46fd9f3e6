/* plant.c - see plant.h; the kinds are behind the table plant_kinds (host_sim/plant_ops.h). */
#include "host_sim/plant.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "host_sim/plant_ops.h"

void plant_config_default(plant_config_t *cfg)
{
    int i;
    memset(cfg, 0, sizeof(*cfg));
    cfg->kind = plant_kind_arm2;
    arm2_plant_params_book(&cfg->arm);
    cfg->arm_drive = arm2_plant_drive_torque;
    motor_params_problem_5_2(&cfg->motor);
    joint_tf_params_problem_8_4(&cfg->joint);
    ddrive_params_default(&cfg->base);
    cfg->plane_enabled = 0;
    plane_params_problem_9_3(&cfg->plane);
    for (i = 0; i < PLANT_MAX_ACT; ++i) {
        cfg->enc[i].bits = 16u;
        cfg->enc[i].offset_rad = 0.0;
        cfg->enc[i].dir = 1;
        cfg->enc[i].gear = 1.0;
        cfg->enc[i].noise_counts = 0.0;
        cfg->incr[i].cpr = 4096.0;
        cfg->incr[i].dir = 1;
        cfg->incr[i].gear = 1.0;
        cfg->incr[i].offset_counts = 0u;
        if (i < 2) {
            cfg->wheel[i] = cfg->incr[i];
        }
    }
    for (i = 0; i < 3; ++i) {
        cfg->planar_a_m[i] = 0.5; /* docs/scenario-format.md: the 3.21 arm of docs/kinematics.md */
    }
    cfg->scara_a_m[0] = 0.5;
    cfg->scara_a_m[1] = 0.5;
    /* the dynamic SCARA's last link (docs/scenario-format.md [scara]: chosen, the manual gives
     * symbols only) */
    cfg->scara_last.m_l3_kg = 5.0;
    cfg->scara_last.i_l4_kgm2 = 0.05;
    camera_params_default(&cfg->camera);
    cfg->force.bias_n = 0.0;
    cfg->force.noise_std_n = 0.0;
    cfg->force.lsb_n = 0.01;
    cfg->force.range_n = 1000.0;
    cfg->seed = 1u;
    cfg->period_s = 1e-3;
    cfg->substeps = 10;
    cfg->cmd_limit = 0.0; /* from the rating (plant_init), else PLANT_CMD_LIMIT_NONE */
    memset(&cfg->rating, 0, sizeof cfg->rating);
}

/* The kind table: index plant_kind_t, one row per kind (host_sim/plant_ops.h). */
#define KIND_ROW_(name) [plant_kind_##name] = &plant_ops_##name,
static const plant_ops_t *const plant_kinds[plant_kind_count] = {PLANT_KINDS(KIND_ROW_)};
#undef KIND_ROW_

const plant_ops_t *plant_ops_of(plant_kind_t kind)
{
    return ((unsigned)kind < (unsigned)plant_kind_count) ? plant_kinds[kind] : NULL;
}

int plant_config_check(const plant_config_t *cfg)
{
    const plant_ops_t *ops;
    int i;
    if (cfg == NULL || !(isfinite(cfg->period_s) && cfg->period_s > 0.0) || cfg->substeps < 1 ||
        cfg->substeps > PLANT_MAX_SUBSTEPS ||
        !(isfinite(cfg->cmd_limit) && cfg->cmd_limit >= 0.0) ||
        !(cfg->rating.supply_v >= 0.0 && cfg->rating.current_limit_a >= 0.0 &&
          cfg->rating.slew_v_per_s >= 0.0 && cfg->rating.torque_limit_nm >= 0.0)) {
        return -1;
    }
    for (i = 0; i < PLANT_MAX_ACT; ++i) {
        if (sensors_absenc_check(&cfg->enc[i]) != 0 || sensors_incenc_check(&cfg->incr[i]) != 0 ||
            (i < 2 && sensors_incenc_check(&cfg->wheel[i]) != 0) || !isfinite(cfg->q0_rad[i]) ||
            !isfinite(cfg->dq0_rad_s[i])) {
            return -1;
        }
    }
    if (sensors_force_check(&cfg->force) != 0) {
        return -1;
    }
    /* the camera rides on the SCARA's end effector (host_sim/camera.h) */
    if (cfg->camera.enabled != 0 &&
        (camera_params_check(&cfg->camera) != 0 ||
         (cfg->kind != plant_kind_scara && cfg->kind != plant_kind_scara_kin))) {
        return -1;
    }
    ops = plant_ops_of(cfg->kind);
    return ops != NULL ? ops->check(cfg) : -1;
}

int plant_rk4_init(plant_t *self, size_t n, rk4_deriv_fn f)
{
    return rk4_init(&self->rk, n, f, self, self->scratch, RK4_SCRATCH_LEN(PLANT_MAX_NX)) != 0
               ? -1
               : 0;
}

void plant_rk4_substeps(plant_t *self, double h)
{
    int k;
    for (k = 0; k < self->cfg.substeps; ++k) {
        rk4_step(&self->rk, self->t_s + (double)k * h, h, self->x);
    }
}

int plant_kin_check_lengths(const double *a_m, int n)
{
    for (int j = 0; j < n; ++j) {
        if (!(isfinite(a_m[j]) && a_m[j] > 0.0)) {
            return -1;
        }
    }
    return 0;
}

plant_in_mode_t plant_kin_input_mode(const plant_config_t *cfg)
{
    (void)cfg;
    return plant_in_velocity;
}

double plant_kin_rated_limit(const plant_config_t *cfg)
{
    (void)cfg;
    return 0.0;
}

int plant_kin_init(plant_t *self)
{
    (void)self;
    return 0;
}

void plant_kin_reset(plant_t *self)
{
    const int n = plant_ops_of(self->cfg.kind)->n_act;
    for (int j = 0; j < n; ++j) {
        self->x[j] = self->cfg.q0_rad[j];
    }
}

void plant_kin_advance(plant_t *self, double h)
{
    const int n = plant_ops_of(self->cfg.kind)->n_act;
    (void)h;
    for (int j = 0; j < n; ++j) {
        self->x[j] += self->cfg.period_s * self->u[j];
    }
}

/* The rating applied to the configuration: motor limits, and the command limit's default. */
static void apply_rating(const plant_ops_t *ops, plant_config_t *c)
{
    if (c->rating.supply_v > 0.0 && c->rating.supply_v < c->motor.v_max_v) {
        c->motor.v_max_v = c->rating.supply_v;
    }
    if (c->rating.current_limit_a > 0.0 && c->rating.current_limit_a < c->motor.i_max_a) {
        c->motor.i_max_a = c->rating.current_limit_a;
    }
    if (!(c->cmd_limit > 0.0)) {
        const double r = ops->rated_limit(c);
        c->cmd_limit = r > 0.0 ? r : PLANT_CMD_LIMIT_NONE;
    }
}

int plant_init(plant_t *self, const plant_config_t *cfg)
{
    const plant_ops_t *ops;
    if (self == NULL || plant_config_check(cfg) != 0) {
        return -1;
    }
    ops = plant_ops_of(cfg->kind);
    memset(self, 0, sizeof(*self));
    self->cfg = *cfg;
    apply_rating(ops, &self->cfg);
    self->nx = ops->nx;
    if (ops->init(self) != 0) {
        return -1;
    }
    plant_reset(self);
    return 0;
}

void plant_reset(plant_t *self)
{
    memset(self->x, 0, sizeof(self->x));
    plant_ops_of(self->cfg.kind)->reset(self);
    self->t_s = 0.0;
    memset(self->u, 0, sizeof self->u);
    self->clearance_min_m = INFINITY;
    sensors_rng_seed(&self->rng, self->cfg.seed);
    camera_reset(&self->cam, &self->cfg.camera);
}

/* The clearance of the true arm links (arm2: from the origin, the plant's a1, a2) or base disc
 * to the workspace's obstacles (host_sim/obstacles.h); +inf without a workspace. */
static double clearance(const plant_config_t *c, const plant_sensors_t *out)
{
    const obst_set_t *o = &c->obst;
    if (o->robot == obst_robot_arm && c->kind == plant_kind_arm2) {
        const double q1 = out->truth.q_rad[0], q12 = q1 + out->truth.q_rad[1];
        const double x1 = c->arm.a1_m * cos(q1), y1 = c->arm.a1_m * sin(q1);
        const double x2 = x1 + c->arm.a2_m * cos(q12), y2 = y1 + c->arm.a2_m * sin(q12);
        return fmin(obst_clearance_segment(o, 0.0, 0.0, x1, y1, o->radius_m),
                    obst_clearance_segment(o, x1, y1, x2, y2, o->radius_m));
    }
    if (o->robot == obst_robot_arm && c->kind == plant_kind_planar3_kin) {
        double x0 = 0.0, y0 = 0.0, th = 0.0, d = INFINITY;
        for (int j = 0; j < 3; ++j) { /* link j from joint j to joint j + 1 */
            th += out->truth.q_rad[j];
            const double x1 = x0 + c->planar_a_m[j] * cos(th), y1 = y0 + c->planar_a_m[j] * sin(th);
            d = fmin(d, obst_clearance_segment(o, x0, y0, x1, y1, o->radius_m));
            x0 = x1;
            y0 = y1;
        }
        return d;
    }
    if (o->robot == obst_robot_disc && c->kind == plant_kind_base) {
        const double x = out->truth.pose[0], y = out->truth.pose[1];
        return obst_clearance_segment(o, x, y, x, y, o->radius_m);
    }
    return INFINITY;
}

/* The drive's rating on one input v of mode want (prev: the input held in the last period; lim:
 * the kind's rated_limit, 0 none): slew limit (voltage), then the clamp. Returns 1 when v was
 * changed. */
static int rate_input(const plant_t *self, plant_in_mode_t want, double lim, double *v,
                      double prev)
{
    int changed = 0;
    if (want == plant_in_voltage && self->cfg.rating.slew_v_per_s > 0.0) {
        const double dv = self->cfg.rating.slew_v_per_s * self->cfg.period_s;
        if (*v > prev + dv || *v < prev - dv) {
            *v = *v > prev + dv ? prev + dv : prev - dv;
            changed = 1;
        }
    }
    if (lim > 0.0 && (*v > lim || *v < -lim)) {
        *v = *v > lim ? lim : -lim;
        changed = 1;
    }
    return changed;
}

void plant_step(plant_t *self, const plant_input_t *in)
{
    const plant_ops_t *ops = plant_ops_of(self->cfg.kind);
    const plant_in_mode_t want = ops->input_mode(&self->cfg);
    const double lim = ops->rated_limit(&self->cfg);
    const double h = self->cfg.period_s / (double)self->cfg.substeps;
    int i, ok = 1, sat = 0;
    for (i = 0; i < PLANT_MAX_ACT; ++i) {
        double v = 0.0;
        if (in != NULL && i < ops->n_act && in->act[i].mode != plant_in_off) {
            if (in->act[i].mode != want) {
                self->err.bad_input_mode++;
            } else if (!isfinite(in->act[i].value)) {
                self->err.bad_input_value++;
            } else {
                v = in->act[i].value;
            }
        }
        sat |= rate_input(self, want, lim, &v, self->u[i]);
        self->u[i] = v;
    }
    if (sat && self->err.saturated < UINT32_MAX) {
        self->err.saturated++;
    }
    self->brake = in != NULL && in->brake != 0;
    memcpy(self->x_prev, self->x, sizeof(self->x));
    ops->advance(self, h);
    /* time from the period count would drift less, but t advances by exactly one period */
    self->t_s += self->cfg.period_s;
    for (i = 0; i < self->nx; ++i) {
        ok = ok && isfinite(self->x[i]);
    }
    if (!ok) {
        self->err.non_finite++;
        memcpy(self->x, self->x_prev, sizeof(self->x));
    }
}

void plant_sense(plant_t *self, plant_sensors_t *out)
{
    const plant_config_t *c = &self->cfg;
    const plant_ops_t *ops = plant_ops_of(c->kind);
    double ang[PLANT_MAX_ACT] = {0.0};
    double f[2] = {0.0, 0.0};
    int i;
    memset(out, 0, sizeof(*out));
    out->n_joints = ops->n_joints;
    out->truth.t_s = self->t_s;
    memcpy(out->truth.u, self->u, sizeof out->truth.u);
    ops->sense(self, out, ang, f);
    /* joint i's encoders, then force axis i (i < 2): the noise draws of a two-joint kind in
     * the order they always had */
    for (i = 0; i < ops->n_joints; ++i) {
        out->enc_gray[i] = sensors_absenc_word(&c->enc[i], ang[i], &self->rng);
        out->enc_incr_counts[i] = sensors_incenc_counts(&c->incr[i], ang[i]);
        if (i < 2) {
            out->force_raw[i] = sensors_force_counts(&c->force, f[i], &self->rng);
        }
    }
    out->force_scale_n = c->force.lsb_n;
    if (c->camera.enabled) { /* after the encoders and the force sensor: their draws first */
        const double x_ee[4] = {out->truth.tip_m[0], out->truth.tip_m[1], out->truth.tip_z_m,
                                out->truth.tip_phi_rad};
        camera_sense(&self->cam, x_ee, &self->rng, &out->camera);
        out->camera_points = c->camera.n_points;
    }
    out->truth.clearance_m = clearance(c, out);
    self->clearance_min_m = fmin(self->clearance_min_m, out->truth.clearance_m);
    if (c->rating.current_limit_a > 0.0 &&
        (fabs(out->truth.i_a_a[0]) >= 0.999 * c->motor.i_max_a ||
         fabs(out->truth.i_a_a[1]) >= 0.999 * c->motor.i_max_a) &&
        self->err.current_limited < UINT32_MAX) {
        self->err.current_limited++;
    }
}

int plant_kind_joints(plant_kind_t kind)
{
    const plant_ops_t *ops = plant_ops_of(kind);
    return ops != NULL ? ops->n_joints : 0;
}

const char *plant_kind_name(plant_kind_t kind)
{
    const plant_ops_t *ops = plant_ops_of(kind);
    return ops != NULL ? ops->name : NULL;
}

int plant_kind_from_name(const char *name)
{
    int i;
    for (i = 0; i < (int)plant_kind_count; ++i) {
        if (name != NULL && strcmp(name, plant_kinds[i]->name) == 0) {
            return i;
        }
    }
    return -1;
}

int plant_in_mode_from_name(const char *name)
{
    static const char *const names[4] = {"off", "voltage", "torque", "velocity"};
    int i;
    for (i = 0; i < 4; ++i) {
        if (name != NULL && strcmp(name, names[i]) == 0) {
            return i;
        }
    }
    return -1;
}
