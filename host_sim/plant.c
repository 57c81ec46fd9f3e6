/* plant.c - see plant.h. */
#include "host_sim/plant.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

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
    for (i = 0; i < 2; ++i) {
        cfg->enc[i].bits = 16u;
        cfg->enc[i].offset_rad = 0.0;
        cfg->enc[i].dir = 1;
        cfg->enc[i].gear = 1.0;
        cfg->enc[i].noise_counts = 0.0;
        cfg->incr[i].cpr = 4096.0;
        cfg->incr[i].dir = 1;
        cfg->incr[i].gear = 1.0;
        cfg->incr[i].offset_counts = 0u;
        cfg->wheel[i] = cfg->incr[i];
    }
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

int plant_config_check(const plant_config_t *cfg)
{
    int i;
    if (cfg == NULL || !(isfinite(cfg->period_s) && cfg->period_s > 0.0) || cfg->substeps < 1 ||
        cfg->substeps > PLANT_MAX_SUBSTEPS ||
        !(isfinite(cfg->cmd_limit) && cfg->cmd_limit >= 0.0) ||
        !(cfg->rating.supply_v >= 0.0 && cfg->rating.current_limit_a >= 0.0 &&
          cfg->rating.slew_v_per_s >= 0.0 && cfg->rating.torque_limit_nm >= 0.0)) {
        return -1;
    }
    for (i = 0; i < 2; ++i) {
        if (sensors_absenc_check(&cfg->enc[i]) != 0 || sensors_incenc_check(&cfg->incr[i]) != 0 ||
            sensors_incenc_check(&cfg->wheel[i]) != 0 || !isfinite(cfg->q0_rad[i]) ||
            !isfinite(cfg->dq0_rad_s[i])) {
            return -1;
        }
    }
    if (sensors_force_check(&cfg->force) != 0) {
        return -1;
    }
    switch (cfg->kind) {
    case plant_kind_arm2: {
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
    case plant_kind_joint:
        return joint_tf_params_check(&cfg->joint);
    case plant_kind_motor:
        return motor_params_check(&cfg->motor);
    case plant_kind_base:
        for (i = 0; i < 3; ++i) {
            if (!isfinite(cfg->pose0[i])) {
                return -1;
            }
        }
        return ddrive_params_check(&cfg->base);
    default:
        return -1;
    }
}

/* Tip force of the plane at state x (arm2 kind); zero when the plane is disabled. */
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

/* The other kinds (the arm has deriv_arm2 below). */
static void deriv(void *ctx, double t_s, const double *x, double *dx)
{
    const plant_t *self = (const plant_t *)ctx;
    (void)t_s;
    switch (self->cfg.kind) {
    case plant_kind_joint:
        joint_tf_deriv(&self->cfg.joint, x, self->u[0], dx);
        break;
    case plant_kind_motor:
        motor_deriv(&self->cfg.motor, x, self->u[0], 0.0, dx, NULL);
        break;
    case plant_kind_base:
    default:
        ddrive_deriv(&self->cfg.base, x, self->u[0], self->u[1], dx);
        break;
    }
}

/* The arm's hot path (chosen once in plant_init, so a disabled plane costs nothing per
 * evaluation): only the arm2_plant_nx_active states are integrated, the motors' constant
 * electrical states are not touched. */
static void plane_force(const void *ctx, const double p_m[2], const double v_m_s[2], double f[2])
{
    plane_contact_t c;
    plane_contact((const plane_params_t *)ctx, p_m, v_m_s, &c);
    f[0] = c.f_n[0];
    f[1] = c.f_n[1];
}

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

/* The rating's largest |u| in the unit of the kind's input, 0 when none is stated. */
static double rated_input_limit(const plant_config_t *c)
{
    const int torque = c->kind == plant_kind_arm2 && c->arm_drive != arm2_plant_drive_voltage;
    if (torque || c->kind == plant_kind_base) {
        return torque ? c->rating.torque_limit_nm : 0.0;
    }
    return c->kind == plant_kind_joint ? c->rating.supply_v : c->rating.supply_v / c->motor.g_v;
}

/* The rating applied to the configuration: motor limits, and the command limit's default. */
static void apply_rating(plant_config_t *c)
{
    if (c->rating.supply_v > 0.0 && c->rating.supply_v < c->motor.v_max_v) {
        c->motor.v_max_v = c->rating.supply_v;
    }
    if (c->rating.current_limit_a > 0.0 && c->rating.current_limit_a < c->motor.i_max_a) {
        c->motor.i_max_a = c->rating.current_limit_a;
    }
    if (!(c->cmd_limit > 0.0)) {
        const double r = rated_input_limit(c);
        c->cmd_limit = r > 0.0 ? r : PLANT_CMD_LIMIT_NONE;
    }
}

int plant_init(plant_t *self, const plant_config_t *cfg)
{
    static const int nx[4] = {arm2_plant_nx, joint_tf_nx, motor_nx, ddrive_nx};
    if (self == NULL || plant_config_check(cfg) != 0) {
        return -1;
    }
    memset(self, 0, sizeof(*self));
    self->cfg = *cfg;
    apply_rating(&self->cfg);
    cfg = &self->cfg;
    self->nx = nx[cfg->kind];
    if (cfg->kind == plant_kind_arm2) {
        const motor_params_t m[2] = {cfg->motor, cfg->motor};
        if (arm2_plant_init(&self->arm, &cfg->arm, cfg->arm_drive, m) != 0) {
            return -1;
        }
        self->arm4 = arm2_plant_nx_active(&self->arm) == 4;
        if (rk4_init(&self->rk, (size_t)arm2_plant_nx_active(&self->arm),
                     cfg->plane_enabled ? deriv_arm2_plane : deriv_arm2, self, self->scratch,
                     RK4_SCRATCH_LEN(PLANT_MAX_NX)) != 0) {
            return -1;
        }
    } else if (rk4_init(&self->rk, (size_t)self->nx, deriv, self, self->scratch,
                        RK4_SCRATCH_LEN(PLANT_MAX_NX)) != 0) {
        return -1;
    }
    plant_reset(self);
    return 0;
}

void plant_reset(plant_t *self)
{
    const plant_config_t *c = &self->cfg;
    memset(self->x, 0, sizeof(self->x));
    switch (c->kind) {
    case plant_kind_arm2:
        self->x[arm2_plant_x_q1] = c->q0_rad[0];
        self->x[arm2_plant_x_q2] = c->q0_rad[1];
        self->x[arm2_plant_x_dq1] = c->dq0_rad_s[0];
        self->x[arm2_plant_x_dq2] = c->dq0_rad_s[1];
        break;
    case plant_kind_joint:
        self->x[joint_tf_x_theta] = c->q0_rad[0];
        self->x[joint_tf_x_omega] = c->dq0_rad_s[0];
        break;
    case plant_kind_motor:
        self->x[motor_x_theta_m] = c->q0_rad[0];
        self->x[motor_x_w_m] = c->dq0_rad_s[0];
        break;
    case plant_kind_base:
    default:
        self->x[ddrive_x_x] = c->pose0[0];
        self->x[ddrive_x_y] = c->pose0[1];
        self->x[ddrive_x_th] = c->pose0[2];
        self->x[ddrive_x_w_l] = c->dq0_rad_s[0];
        self->x[ddrive_x_w_r] = c->dq0_rad_s[1];
        self->x[ddrive_x_phi_l] = c->q0_rad[0];
        self->x[ddrive_x_phi_r] = c->q0_rad[1];
        break;
    }
    self->t_s = 0.0;
    self->u[0] = 0.0;
    self->u[1] = 0.0;
    sensors_rng_seed(&self->rng, c->seed);
}

static plant_in_mode_t accepted_mode(const plant_t *self)
{
    switch (self->cfg.kind) {
    case plant_kind_arm2:
        return self->cfg.arm_drive == arm2_plant_drive_voltage ? plant_in_voltage
                                                               : plant_in_torque;
    case plant_kind_joint:
    case plant_kind_motor:
        return plant_in_voltage;
    case plant_kind_base:
    default:
        return plant_in_velocity;
    }
}

/* The drive's rating on one input v of mode want (prev: the input held in the last period):
 * slew limit (voltage), then the clamp. Returns 1 when v was changed. */
static int rate_input(const plant_t *self, plant_in_mode_t want, double *v, double prev)
{
    const double lim = rated_input_limit(&self->cfg);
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
    const plant_in_mode_t want = accepted_mode(self);
    const int n_act = (self->cfg.kind == plant_kind_joint || self->cfg.kind == plant_kind_motor)
                          ? 1
                          : 2;
    const double h = self->cfg.period_s / (double)self->cfg.substeps;
    int i, k, ok = 1, sat = 0;
    for (i = 0; i < PLANT_N_ACT; ++i) {
        double v = 0.0;
        if (in != NULL && i < n_act && in->act[i].mode != plant_in_off) {
            if (in->act[i].mode != want) {
                self->err.bad_input_mode++;
            } else if (!isfinite(in->act[i].value)) {
                self->err.bad_input_value++;
            } else {
                v = in->act[i].value;
            }
        }
        sat |= rate_input(self, want, &v, self->u[i]);
        self->u[i] = v;
    }
    if (sat && self->err.saturated < UINT32_MAX) {
        self->err.saturated++;
    }
    memcpy(self->x_prev, self->x, sizeof(self->x));
    if (self->arm4) {
        /* the same RK4 steps as below, specialized (arm2_plant_rk4) */
        arm2_plant_rk4(&self->arm, self->x, self->u,
                       self->cfg.plane_enabled ? plane_force : NULL, &self->cfg.plane, h,
                       self->cfg.substeps);
    } else {
        for (k = 0; k < self->cfg.substeps; ++k) {
            rk4_step(&self->rk, self->t_s + (double)k * h, h, self->x);
        }
    }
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
    const double *x = self->x;
    double ang[2] = {0.0, 0.0};
    double f[2] = {0.0, 0.0};
    int i;
    memset(out, 0, sizeof(*out));
    out->truth.t_s = self->t_s;
    out->truth.u[0] = self->u[0];
    out->truth.u[1] = self->u[1];
    switch (c->kind) {
    case plant_kind_arm2: {
        const double q[2] = {x[arm2_plant_x_q1], x[arm2_plant_x_q2]};
        tip_force(self, x, f);
        arm2_plant_tau(&self->arm, x, self->u, out->truth.tau_nm);
        arm2_plant_fk(&self->arm, q, out->truth.tip_m);
        for (i = 0; i < 2; ++i) {
            out->truth.q_rad[i] = q[i];
            out->truth.dq_rad_s[i] = x[arm2_plant_x_dq1 + i];
            out->truth.f_tip_n[i] = f[i];
            if (c->arm_drive == arm2_plant_drive_voltage) {
                motor_out_t mo;
                const int off = (i == 0) ? arm2_plant_x_m1 : arm2_plant_x_m2;
                motor_elec_output(&self->arm.motor[i], x + off, self->u[i],
                                  motor_speed_from_joint(&self->arm.motor[i], x[2 + i]), &mo);
                out->truth.i_a_a[i] = mo.i_a_a;
            }
        }
        ang[0] = q[0];
        ang[1] = q[1];
        break;
    }
    case plant_kind_joint:
        out->truth.q_rad[0] = x[joint_tf_x_theta];
        out->truth.dq_rad_s[0] = x[joint_tf_x_omega];
        ang[0] = x[joint_tf_x_theta];
        break;
    case plant_kind_motor: {
        motor_out_t mo;
        double dx[motor_nx];
        motor_deriv(&c->motor, x, self->u[0], 0.0, dx, &mo);
        out->truth.q_rad[0] = x[motor_x_theta_m];
        out->truth.dq_rad_s[0] = x[motor_x_w_m];
        out->truth.i_a_a[0] = mo.i_a_a;
        out->truth.tau_nm[0] = mo.c_m_nm;
        ang[0] = x[motor_x_theta_m];
        break;
    }
    case plant_kind_base:
    default:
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
            out->wheel_counts[i] = sensors_incenc_counts(&c->wheel[i], ang[i]);
        }
        break;
    }
    for (i = 0; i < 2; ++i) {
        out->enc_gray[i] = sensors_absenc_word(&c->enc[i], ang[i], &self->rng);
        out->enc_incr_counts[i] = sensors_incenc_counts(&c->incr[i], ang[i]);
        out->force_raw[i] = sensors_force_counts(&c->force, f[i], &self->rng);
    }
    out->force_scale_n = c->force.lsb_n;
    if (c->rating.current_limit_a > 0.0 &&
        (fabs(out->truth.i_a_a[0]) >= 0.999 * c->motor.i_max_a ||
         fabs(out->truth.i_a_a[1]) >= 0.999 * c->motor.i_max_a) &&
        self->err.current_limited < UINT32_MAX) {
        self->err.current_limited++;
    }
}

static const char *const kind_names[4] = {"arm2", "joint", "motor", "base"};

const char *plant_kind_name(plant_kind_t kind)
{
    return ((unsigned)kind < 4u) ? kind_names[kind] : NULL;
}

int plant_kind_from_name(const char *name)
{
    int i;
    for (i = 0; i < 4; ++i) {
        if (name != NULL && strcmp(name, kind_names[i]) == 0) {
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
