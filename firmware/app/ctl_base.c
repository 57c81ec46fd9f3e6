/* Differential-drive base regulators to the origin (Siciliano et al., Sect. 11.6; manual Problems
 * 11.16, 11.17, 11.18), wheels velocity-commanded (wire_mode_velocity, joint 1 = left, joint 2 =
 * right wheel, rad/s). Every T_s = ts_ticks * 1 ms (the slow loop derived from the 1 kHz tick):
 *   1. odometric localization from the wheel encoder counters (firmware/core/odom.h: Euler,
 *      2nd-order Runge-Kutta eq. 11.84, or the exact arc integration of Problem 11.17, eq. 11.85),
 *      started at the known posture cfg.base.pose0;
 *   2. the regulator on the estimated posture (x, y, theta):
 *      polar coordinates (book eq. 11.80): rho = |(x, y)|, gamma = Atan2(y, x) - theta + pi,
 *      delta = gamma + theta (both wrapped to [-pi, pi));
 *      base_posture (book eqs. 11.81, 11.82, Problem 11.18):
 *        v = k1 rho cos(gamma)
 *        w = k2 gamma + k1 (sin(gamma) cos(gamma) / gamma) (gamma + k3 delta)
 *      base_cartesian (manual eqs. S11.4, S11.6, Problem 11.16): with n = [cos th, sin th],
 *      e_p = [-x, -y],
 *        v = k1 n^T e_p
 *        w = k2 gamma                      if n^T e_p > 0   (target ahead: forward)
 *        w = k2 (gamma - sign(gamma) pi)   otherwise        (obtuse pointing error: backs up)
 *   3. wheel set-points w_l = (2v - d w)/(2r), w_r = (2v + d w)/(2r) (Problem 11.9), held until
 *      the next T_s period; app_step clamps them to servo[j].u_max.
 * sin(g) cos(g)/g = sin(2g)/(2g) is evaluated by its series 1 - (2g)^2/6 for |2g| < 1e-3
 * (truncation (2g)^4/120 < 1e-14): no division by zero at gamma = 0.
 *
 * The goal band (rho -> 0). Both laws steer on gamma, and gamma = Atan2(y, x) - theta + pi is not
 * defined at rho = 0 (the book notes the singularity of the polar coordinates at the origin):
 * near it the estimated (x, y) moves by whole encoder counts (one count of wheel travel is
 * s = 2 pi r / counts_per_rev, 1.5e-4 m here), so Atan2 jumps by up to pi between periods and
 * k2 gamma spins the base in place (|w| ~ 9 rad/s at rho < 5e-5 m). Chosen: a switch with
 * hysteresis, entered when rho < rho_in = 10 s (there the count jitter moves gamma by
 * < s / rho = 0.1 rad) and left only when rho > rho_out = 20 s (a one-count step cannot toggle
 * it). Inside the band v = 0 (the position is held: a differential drive turning in place does
 * not move its axle midpoint) and
 *   base_posture:   w = -k2 wrap(theta)   (heading-only regulator: theta -> 0, the posture
 *                                          goal's heading; exponential with rate k2)
 *   base_cartesian: w = 0                 (the Cartesian regulator has no heading goal: stop)
 * Outside the band the laws above, unchanged. */
#include <math.h>

#include "firmware/app/ctl_base.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"
#include "firmware/app/ctl_common.h"

#define PI_F 3.14159265358979f
#define TWO_PI_F 6.28318530718f

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

/* x wrapped to [-pi, pi). */
static float wrap_pi(float x)
{
    return x - TWO_PI_F * floorf((x + PI_F) / TWO_PI_F);
}

/* The odometry and the wheel-speed output, shared by every base law; gains: 1 checks k1..k3
 * (the regulators), 0 does not (the player has none). */
static app_status_t base_init_common(app_t *self, int gains)
{
    const app_base_cfg_t *b = &self->cfg.base;
    const odom_cfg_t oc = {b->r_m, b->d_m, b->counts_per_rev, (odom_method_t)b->odom_method};
    if (b->odom_method > (uint8_t)odom_method_exact || b->ts_ticks < 1u || b->ts_ticks > 1000u ||
        !in_range(b->pose0[0], -1e3f, 1e3f) || !in_range(b->pose0[1], -1e3f, 1e3f) ||
        !in_range(b->pose0[2], -1e3f, 1e3f) ||
        (gains && (!in_range(b->k1, 1e-6f, 100.0f) || !in_range(b->k2, 1e-6f, 100.0f) ||
                   !in_range(b->k3, 0.0f, 100.0f)))) {
        return app_err_gain;
    }
    if (odom_f32_init(&self->cs.base.odom, &oc) != odom_status_ok) {
        return app_err_model;
    }
    const float s_m = TWO_PI_F * b->r_m / (float)b->counts_per_rev; /* one count of travel */
    self->cs.base.rho_in_m = 10.0f * s_m;
    self->cs.base.rho_out_m = 20.0f * s_m;
    self->cs.out_mode = (uint8_t)wire_mode_velocity;
    return app_ok;
}

static app_status_t base_init(app_t *self)
{
    return base_init_common(self, 1);
}

static void base_reset(app_t *self)
{
    const app_base_cfg_t *b = &self->cfg.base;
    app_base_state_t *s = &self->cs.base;
    const odom_pose_f32_t p0 = {b->pose0[0], b->pose0[1], b->pose0[2]};
    s->tick = 0u;
    s->v_m_s = 0.0f;
    s->w_rad_s = 0.0f;
    s->w_wheel_rad_s[0] = 0.0f;
    s->w_wheel_rad_s[1] = 0.0f;
    s->at_goal = 0u;
    s->prim = 0u;
    s->prim_tick = 0u;
    odom_f32_reset(&s->odom, p0);
}

static void regulate_posture(const app_base_cfg_t *b, odom_pose_f32_t p, float *v, float *w)
{
    const float rho = sqrtf(p.x_m * p.x_m + p.y_m * p.y_m);
    const float gamma = wrap_pi(atan2f(p.y_m, p.x_m) - p.theta_rad + PI_F);
    const float delta = wrap_pi(gamma + p.theta_rad);
    const float g2 = 2.0f * gamma;
    const float sc_over_g = (fabsf(g2) < 1e-3f) ? 1.0f - g2 * g2 / 6.0f : sinf(g2) / g2;
    *v = b->k1 * rho * cosf(gamma);
    *w = b->k2 * gamma + b->k1 * sc_over_g * (gamma + b->k3 * delta);
}

static void regulate_cartesian(const app_base_cfg_t *b, odom_pose_f32_t p, float *v, float *w)
{
    const float gamma = wrap_pi(atan2f(p.y_m, p.x_m) - p.theta_rad + PI_F);
    const float ne = -cosf(p.theta_rad) * p.x_m - sinf(p.theta_rad) * p.y_m; /* n^T e_p */
    *v = b->k1 * ne;
    if (ne > 0.0f) {
        *w = b->k2 * gamma;
    } else {
        *w = b->k2 * (gamma - ((gamma >= 0.0f) ? PI_F : -PI_F));
    }
}

static void base_step_common(app_t *self, float u[APP_N_JOINTS], int posture)
{
    const app_base_cfg_t *b = &self->cfg.base;
    app_base_state_t *s = &self->cs.base;
    if (s->tick % b->ts_ticks == 0u) {
        const odom_pose_f32_t p =
            odom_f32_step(&s->odom, (uint32_t)self->mon.wheel_counts[0],
                          (uint32_t)self->mon.wheel_counts[1]);
        const float rho = sqrtf(p.x_m * p.x_m + p.y_m * p.y_m);
        s->at_goal = (rho < s->rho_in_m || (s->at_goal != 0u && rho <= s->rho_out_m)) ? 1u : 0u;
        if (s->at_goal != 0u) {
            s->v_m_s = 0.0f;
            s->w_rad_s = posture ? -b->k2 * wrap_pi(p.theta_rad) : 0.0f;
        } else if (posture) {
            regulate_posture(b, p, &s->v_m_s, &s->w_rad_s);
        } else {
            regulate_cartesian(b, p, &s->v_m_s, &s->w_rad_s);
        }
        odom_wheels_from_unicycle_f32(b->r_m, b->d_m, s->v_m_s, s->w_rad_s, &s->w_wheel_rad_s[0],
                                      &s->w_wheel_rad_s[1]);
    }
    /* Wraps after 49.7 days of 1 kHz ticks; ts_ticks divides 2^32 only for powers of two, so a
     * wrap shortens one slow period at most once: harmless. */
    s->tick++;
    u[0] = s->w_wheel_rad_s[0];
    u[1] = s->w_wheel_rad_s[1];
}

static void posture_step(app_t *self, float u[APP_N_JOINTS])
{
    base_step_common(self, u, 1);
}

static void cartesian_step(app_t *self, float u[APP_N_JOINTS])
{
    base_step_common(self, u, 0);
}

/* base_play (Problems 11.13, 12.8): the primitives of cfg.base.prims, each (v, w) held for its
 * ticks, one after the other from reset, open loop; after the last, v = w = 0. The wheel
 * set-points are those of (v, w) (Problem 11.9), set every tick, so a primitive starts and ends
 * exactly at a tick (its duration is a whole number of them, checked by the port). The odometry
 * runs as in the regulators, every ts_ticks, for the log only. */
static app_status_t play_init(app_t *self)
{
    const app_base_cfg_t *b = &self->cfg.base;
    if (b->n_prims < 1u || b->n_prims > APP_BASE_MAX_PRIMS) {
        return app_err_traj;
    }
    for (uint32_t k = 0u; k < b->n_prims; ++k) {
        const app_base_prim_t *p = &b->prims[k];
        if (!in_range(p->v_m_s, -1e3f, 1e3f) || !in_range(p->w_rad_s, -1e3f, 1e3f) ||
            p->ticks < 1u || p->ticks > APP_BASE_PRIM_MAX_TICKS) {
            return app_err_traj;
        }
    }
    return base_init_common(self, 0);
}

static void play_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_base_cfg_t *b = &self->cfg.base;
    app_base_state_t *s = &self->cs.base;
    if (s->tick % b->ts_ticks == 0u) {
        (void)odom_f32_step(&s->odom, (uint32_t)self->mon.wheel_counts[0],
                            (uint32_t)self->mon.wheel_counts[1]);
    }
    s->tick++;
    if (s->prim < b->n_prims) {
        s->v_m_s = b->prims[s->prim].v_m_s;
        s->w_rad_s = b->prims[s->prim].w_rad_s;
        if (++s->prim_tick >= b->prims[s->prim].ticks) {
            s->prim++;
            s->prim_tick = 0u;
        }
    } else {
        s->v_m_s = 0.0f;
        s->w_rad_s = 0.0f;
    }
    odom_wheels_from_unicycle_f32(b->r_m, b->d_m, s->v_m_s, s->w_rad_s, &s->w_wheel_rad_s[0],
                                  &s->w_wheel_rad_s[1]);
    u[0] = s->w_wheel_rad_s[0];
    u[1] = s->w_wheel_rad_s[1];
}

const app_ctl_vtable_t app_ctl_base_posture_f32 = {base_init, base_reset, posture_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_base_cartesian_f32 = {base_init, base_reset, cartesian_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_base_play_f32 = {play_init, base_reset, play_step, 0u, NULL};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.base]: read by firmware/port/host/ctl_scenario.c. */
static const char *const odom_names[] = {"euler", "rk2", "exact", NULL};
static const long odom_values[] = {odom_method_euler, odom_method_rk2, odom_method_exact};
#define B "controller.base"
static const app_key_t keys[] = {
    /* [controller.base] (app_base_cfg_t, 11.16/11.18) */
    APP_KEY_F(B, "r_m", base.r_m),
    APP_KEY_F(B, "d_m", base.d_m),
    APP_KEY_F(B, "x0_m", base.pose0[0]),
    APP_KEY_F(B, "y0_m", base.pose0[1]),
    APP_KEY_F(B, "theta0_rad", base.pose0[2]),
    APP_KEY_F(B, "k1", base.k1),
    APP_KEY_F(B, "k2", base.k2),
    APP_KEY_F(B, "k3", base.k3),
    {B, "counts_per_rev", app_key_int, 0, APP_KEY_FIELD(base.counts_per_rev), 0u, 0, 1, 1L << 30,
     "(2^30)", NULL, NULL, "base.counts_per_rev", NULL},
    APP_KEY_E(B, "odometry", base.odom_method, odom_names, odom_values),
    {B, "ts_s", app_key_ticks, 0, APP_KEY_FIELD(base.ts_ticks), 0u, 0, 0, 0, NULL, NULL, NULL,
     "base.ts_ticks", NULL},
};
const app_key_table_t app_keys_base =
    APP_KEY_TABLE(BASE, B, "a base-regulator key (docs/scenario-format.md)", keys);
#undef B
