/* Problem 5.3 (manual): PI current loop of a DC servomotor, C_i(s) = K_I (1 + s T_I)/s on the
 * drive error e = v'_c - k_i i_a, run as a fast inner loop at its own period T = cfg.cur.ts_s
 * (5e-5 s = 20 kHz, the manual's 0.05 ms step) on a motor in voltage drive (the amplifier G_v
 * after it). Closed loop with Omega_m = 0, T_v ~ 0 and G_v k_i = 1 (manual):
 *   I_a/V'_c = (1 + s T_I) / (1 + s (R_a + K_I T_I)/K_I + s^2 L_a/K_I),
 * zeta = 0.7 and 1 % settling 2 ms give K_I = 21592, T_I = 0.000416.
 * Discretization: the integral part by its exact zero-order-hold equivalent (C = K_I T_I + K_I/s):
 *   e_k = v'_c,k - k_i i_a,k
 *   u_k = K_I T_I e_k + x_k,      x_(k+1) = x_k + K_I T e_k
 * This is the core textbook PI (firmware/core/pid.h, pid_cfg_textbook_pi(K_I, T_I, T), setpoint
 * v'_c, measurement k_i i_a), whose output clamp is +/- servo[0].u_max. Anti-windup: its
 * conditional integration (x held when the output is beyond the clamp and e_k pushes it further
 * out), counted in err.integ_hold. Joint 2 outputs 0 (the motor bench has one
 * actuator). The current is read from analog channel 0 (app.h, app_cur_cfg_t). */
#include <math.h>

#include "firmware/app/ctl_current.h"

#include "firmware/app/app.h"
#include "firmware/app/app_keys.h"
#include "firmware/app/ctl_common.h"

static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

static app_status_t cur_init(app_t *self)
{
    const app_cur_cfg_t *c = &self->cfg.cur;
    if (!(in_range(c->k_ci_1_s, 1e-6f, 1e7f) && in_range(c->t_ci_s, 0.0f, 1.0f) &&
          in_range(c->k_i_v_a, 1e-6f, 1e3f) && in_range(c->ts_s, 1e-6f, 1e-2f) &&
          in_range(c->v_step_v, -1e3f, 1e3f) && in_range(c->t_step_s, 0.0f, 1e3f) &&
          in_range(c->i_lsb_a, 1e-9f, 100.0f))) {
        return app_err_gain;
    }
    pid_cfg_t pc;
    const float lim = self->cfg.servo[0].u_max;
    if (pid_cfg_textbook_pi(&pc, c->k_ci_1_s, c->t_ci_s, c->ts_s, -lim, lim) != pid_status_ok ||
        pid_f32_init(&self->cs.cur.pi, &pc) != pid_status_ok) {
        return app_err_gain;
    }
    self->cs.out_mode = (uint8_t)wire_mode_voltage;
    return app_ok;
}

static void cur_reset(app_t *self)
{
    app_cur_state_t *s = &self->cs.cur;
    s->tick = 0u;
    s->i_a_a = 0.0f;
    s->v_ref_v = 0.0f;
    pid_f32_reset(&s->pi, 0.0f, 0.0f, 0.0f); /* integrator 0; configuration and counters kept */
}

static void cur_step(app_t *self, float u[APP_N_JOINTS])
{
    const app_cur_cfg_t *c = &self->cfg.cur;
    app_cur_state_t *s = &self->cs.cur;
    const float t_s = (float)s->tick * c->ts_s;
    /* Half a period of tolerance: tick * ts_s is rounded in float. */
    const float v_ref = (t_s >= c->t_step_s - 0.5f * c->ts_s) ? c->v_step_v : 0.0f;
    const float i_a = (float)self->mon.force_raw[0] * c->i_lsb_a;
    const uint32_t held = s->pi.err.sat_integral;
    const float out = pid_f32_step(&s->pi, v_ref, c->k_i_v_a * i_a);
    if (s->pi.err.sat_integral != held) {
        app_count(&self->err.integ_hold);
    }
    if (s->tick < UINT32_MAX) {
        s->tick++;
    }
    s->i_a_a = i_a;
    s->v_ref_v = v_ref;
    u[0] = out;
    u[1] = 0.0f;
}

const app_ctl_vtable_t app_ctl_current_pi_f32 = {cur_init, cur_reset, cur_step, 0u, NULL};

/* ------------------------------------------------------------ scenario keys (app_keys.h)
 * [controller.current]: read by firmware/port/host/ctl_scenario.c. */
#define I "controller.current"
static const app_key_t keys[] = {
    /* [controller.current] (app_cur_cfg_t, 5.3) */
    APP_KEY_F(I, "k_ci_1_s", cur.k_ci_1_s),
    APP_KEY_F(I, "t_ci_s", cur.t_ci_s),
    APP_KEY_F(I, "k_i_v_a", cur.k_i_v_a),
    APP_KEY_F(I, "ts_s", cur.ts_s),
    APP_KEY_F(I, "v_step_v", cur.v_step_v),
    APP_KEY_F(I, "t_step_s", cur.t_step_s),
    APP_KEY_F(I, "i_lsb_a", cur.i_lsb_a),
};
const app_key_table_t app_keys_current =
    APP_KEY_TABLE(CURRENT, I, "a current-loop key (docs/scenario-format.md)", keys);
#undef I
