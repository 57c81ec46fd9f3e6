/* The control application: sensing, trajectory, controller table, output checks (app.h). */
#include "firmware/app/app.h"

#include <math.h>
#include <stddef.h>

#include "firmware/app/app_ctl.h"

#define TWO_PI_F 6.28318530718f

/* Controller table (crazyflie-style): index = app_ctl_kind_t, [arith]. NULL = not implemented
 * (no fixed-point twin of that law). Adding a law means filling its row. */
typedef struct {
    const char *name;
    const app_ctl_vtable_t *vt[2]; /* [app_arith_f32], [app_arith_q16_16] */
} ctl_row_t;

static void zero_step(app_t *self, float u[APP_N_JOINTS])
{
    (void)self;
    u[0] = 0.0f;
    u[1] = 0.0f;
}
static const app_ctl_vtable_t zero_vt = {NULL, NULL, zero_step};

static const ctl_row_t ctl_table[app_ctl_count] = {
    [app_ctl_zero] = {"zero", {&zero_vt, &zero_vt}},
    [app_ctl_joint_pos_pi] = {"joint_pos_pi",
                              {&app_ctl_joint_pos_pi_f32, &app_ctl_joint_pos_pi_q16_16}},
    [app_ctl_joint_pos_vel] = {"joint_pos_vel",
                               {&app_ctl_joint_pos_vel_f32, &app_ctl_joint_pos_vel_q16_16}},
    [app_ctl_joint_pos_vel_acc] = {"joint_pos_vel_acc",
                                   {&app_ctl_joint_pos_vel_acc_f32,
                                    &app_ctl_joint_pos_vel_acc_q16_16}},
    [app_ctl_ct_ff] = {"ct_ff", {&app_ctl_ct_ff_f32, &app_ctl_ct_ff_q16_16}},
    [app_ctl_pd_gravity] = {"pd_gravity", {&app_ctl_pd_gravity_f32, NULL}},
    [app_ctl_inverse_dynamics] = {"inverse_dynamics", {&app_ctl_inverse_dynamics_f32, NULL}},
    [app_ctl_robust] = {"robust", {&app_ctl_robust_f32, NULL}},
    [app_ctl_adaptive] = {"adaptive", {&app_ctl_adaptive_f32, NULL}},
    [app_ctl_impedance] = {"impedance", {&app_ctl_impedance_f32, NULL}},
    [app_ctl_hybrid] = {"hybrid", {&app_ctl_hybrid_f32, NULL}},
    [app_ctl_base_posture] = {"base_posture", {&app_ctl_base_posture_f32, NULL}},
    [app_ctl_base_cartesian] = {"base_cartesian", {&app_ctl_base_cartesian_f32, NULL}},
    [app_ctl_current_pi] = {"current_pi", {&app_ctl_current_pi_f32, NULL}},
};

const char *app_ctl_name(app_ctl_kind_t kind)
{
    return ((unsigned)kind < (unsigned)app_ctl_count) ? ctl_table[kind].name : "?";
}

void app_config_default(app_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    *cfg = (app_config_t){0};
    cfg->ctl = app_ctl_zero;
    cfg->arith = app_arith_f32;
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        app_servo_cfg_t *s = &cfg->servo[j];
        s->k_tp = 1.0f;
        s->k_tv = 1.0f;
        s->k_ta = 1.0f;
        s->km_rad_v_s = 1.0f;
        s->gear = 1.0f;
        s->u_max = 10.0f;
        cfg->traj[j].kind = app_traj_hold;
        cfg->traj[j].tf_s = 1.0f;
        cfg->enc[j].bits = 16u;
        cfg->enc[j].dir = 1;
        cfg->enc[j].gear_enc = 1.0f;
        cfg->enc[j].max_jump_counts = 4096u;
        cfg->enc[j].vel_source = app_vel_absolute;
        cfg->enc[j].incr_cpr = 4096.0f;
        cfg->enc[j].incr_gear = 1.0f;
        cfg->enc[j].incr_dir = 1;
        cfg->enc[j].xcheck = app_xcheck_auto;
        cfg->enc[j].xcheck_tol_rad = 0.0f;  /* default bound, app.h */
        cfg->enc[j].xcheck_periods = 0u;    /* default M = 3 */
        cfg->motor[j].r_a_ohm = 1.0f;
        cfg->motor[j].k_t_nm_a = 1.0f;
        cfg->motor[j].g_v = 1.0f;
    }
}

/* ------------------------------------------------------------ configuration checks */
static int in_range(float x, float lo, float hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

static app_status_t check_servo(const app_servo_cfg_t *s)
{
    const int ok = in_range(s->k_tp, 1e-6f, 100.0f) && in_range(s->k_tv, 1e-6f, 100.0f) &&
                   in_range(s->k_ta, 1e-6f, 100.0f) && in_range(s->kp, 0.0f, 1e5f) &&
                   in_range(s->tp_s, 0.0f, 1e4f) && in_range(s->kv, 0.0f, 1e5f) &&
                   in_range(s->tv_s, 0.0f, 1e4f) && in_range(s->ka, 0.0f, 1e5f) &&
                   in_range(s->ta_s, 0.0f, 1e4f) && in_range(s->kf_rad_s, 0.0f, 1e5f) &&
                   in_range(s->km_rad_v_s, 1e-6f, 1e4f) && in_range(s->tm_s, 0.0f, 1e4f) &&
                   in_range(s->gear, 1e-6f, 1e4f) && in_range(s->u_max, 1e-6f, APP_U_LIMIT);
    return ok ? app_ok : app_err_gain;
}

static app_status_t check_traj(const app_traj_cfg_t *t, traj_trap_f32_t *trap)
{
    if (!(in_range(t->q_i_rad, -1e3f, 1e3f) && in_range(t->q_f_rad, -1e3f, 1e3f) &&
          in_range(t->t0_s, 0.0f, 1e6f) && in_range(t->tf_s, 1e-3f, 1e4f) &&
          in_range(t->qd_c_rad_s, 0.0f, 1e4f))) {
        return app_err_traj;
    }
    switch (t->kind) {
    case app_traj_hold:
    case app_traj_step:
        return app_ok;
    case app_traj_trapezoid:
        /* Book eq. (4.7) feasibility: |q_f - q_i|/t_f < |qd_c| <= 2 |q_f - q_i|/t_f. With
         * q_f = q_i the profile is constant and any qd_c is accepted (traj.h wants it > 0). */
        return (traj_trap_f32_init_vel(trap, t->q_i_rad, t->q_f_rad, t->tf_s,
                                       (fabsf(t->q_f_rad - t->q_i_rad) <= 0.0f)
                                           ? 1.0f
                                           : t->qd_c_rad_s) == traj_status_ok)
                   ? app_ok
                   : app_err_traj;
    default:
        return app_err_traj;
    }
}

static app_status_t check_enc(const app_enc_cfg_t *e)
{
    if (e->bits < 1u || e->bits > 16u || (e->dir != 1 && e->dir != -1) ||
        !in_range(e->offset_rad, -1e3f, 1e3f) || !in_range(e->gear_enc, 1e-3f, 1e4f) ||
        e->max_jump_counts < 1u || e->max_jump_counts >= (1u << (e->bits - 1u)) ||
        (e->vel_source != app_vel_absolute && e->vel_source != app_vel_incremental) ||
        !in_range(e->incr_cpr, 1.0f, 1e9f) || !in_range(e->incr_gear, 1e-3f, 1e4f) ||
        (e->incr_dir != 1 && e->incr_dir != -1) || !in_range(e->vel_filter_rad_s, 0.0f, 3000.0f) ||
        (e->xcheck != app_xcheck_auto && e->xcheck != app_xcheck_off &&
         e->xcheck != app_xcheck_on) ||
        !in_range(e->xcheck_tol_rad, 0.0f, 1e3f) || e->xcheck_periods > 1000u) {
        return app_err_encoder;
    }
    return app_ok;
}

static app_status_t sense_init(app_t *self, unsigned j);

app_status_t app_init(app_t *self, const app_config_t *cfg)
{
    if (self == NULL || cfg == NULL) {
        return app_err_null;
    }
    *self = (app_t){0};
    if ((unsigned)cfg->ctl >= (unsigned)app_ctl_count) {
        return app_err_kind;
    }
    if (cfg->arith != app_arith_f32 && cfg->arith != app_arith_q16_16) {
        return app_err_arith;
    }
    const app_ctl_vtable_t *vt = ctl_table[cfg->ctl].vt[cfg->arith];
    if (vt == NULL) {
        return (ctl_table[cfg->ctl].vt[app_arith_f32] == NULL) ? app_err_kind : app_err_arith;
    }
    if (cfg->joint_mask > 3u || cfg->ff_decentralized > 1u) {
        return app_err_gain;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        app_status_t st = check_servo(&cfg->servo[j]);
        if (st == app_ok) {
            st = check_traj(&cfg->traj[j], &self->trap[j]);
        }
        if (st == app_ok) {
            st = check_enc(&cfg->enc[j]);
        }
        if (st != app_ok) {
            return st;
        }
    }
    self->cfg = *cfg;
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        const app_status_t st = sense_init(self, j); /* app_err_encoder or (q16_16) app_err_arith */
        if (st != app_ok) {
            return st;
        }
    }
    self->cs.out_mode = (uint8_t)wire_mode_voltage; /* a law's init may choose another mode */
    if (vt->init != NULL) {
        const app_status_t st = vt->init(self);
        if (st != app_ok) {
            return st;
        }
    }
    self->ctl = vt;
    app_reset(self);
    return app_ok;
}

void app_reset(app_t *self)
{
    if (self == NULL) {
        return;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        /* The blocks keep their configuration (and their never-cleared counters); the first
         * sample after this restarts them (sense_joint). */
        self->sense[j].started = 0u;
        self->sense[j].q_rad = 0.0f;
        self->sense[j].qd_rad_s = 0.0f;
        self->sense[j].th_q16_16 = 0;
        self->sense[j].thd_q16_16 = 0;
    }
    self->mon = (app_monitor_t){0};
    self->fault_bits = 0u;
    self->seq = 0u;
    self->held_periods = 0u;
    if (self->ctl != NULL && self->ctl->reset != NULL) {
        self->ctl->reset(self);
    }
}

void app_watchdog_expired(app_t *self)
{
    if (self != NULL) {
        self->fault_bits |= APP_FAULT_WATCHDOG;
        app_count(&self->err.watchdog);
    }
}

void app_latch_fault(app_t *self, uint32_t bits)
{
    if (self != NULL) {
        self->fault_bits |= bits;
    }
}

void app_clear_fault(app_t *self)
{
    if (self == NULL) {
        return;
    }
    const uint32_t seq = self->seq;
    app_reset(self);
    self->seq = seq;
}

/* ------------------------------------------------------------ sensing
 * The encoder and velocity blocks of firmware/core do the work; this layer adds the app's float
 * offset, the start-up turn selection, the velocity source and the fault latch. */
static app_status_t sense_init_q(app_t *self, unsigned j, float rad_per_count);

static app_status_t sense_init(app_t *self, unsigned j)
{
    const app_enc_cfg_t *e = &self->cfg.enc[j];
    app_sense_t *s = &self->sense[j];
    const enc_abs_cfg_t ec = {e->bits, 0u, e->dir, e->gear_enc, e->max_jump_counts};
    if (enc_abs_f32_init(&s->enc, &ec) != enc_status_ok) {
        return app_err_encoder;
    }
    s->q_offset_rad = (float)e->dir * e->offset_rad / e->gear_enc;
    /* One count of the velocity source, rad of joint (signed by the counting direction). */
    const float rad_per_count =
        (e->vel_source == app_vel_incremental)
            ? (float)e->incr_dir * TWO_PI_F / (e->incr_cpr * e->incr_gear)
            : (float)e->dir * TWO_PI_F / (ldexpf(1.0f, (int)e->bits) * e->gear_enc);
    const velest_diff_cfg_t vc = {APP_TS_S, rad_per_count, e->vel_filter_rad_s};
    if (velest_diff_f32_init(&s->vel, &vc) != velest_status_ok) {
        return app_err_encoder;
    }
    /* Cross-check bound (app.h): 4 absolute LSB + 2 incremental LSB unless configured. */
    const float abs_lsb = TWO_PI_F / (ldexpf(1.0f, (int)e->bits) * e->gear_enc);
    const float incr_lsb = TWO_PI_F / (e->incr_cpr * e->incr_gear);
    s->xcheck_on = (uint8_t)(e->xcheck == app_xcheck_on ||
                             (e->xcheck == app_xcheck_auto && e->vel_source == app_vel_incremental));
    s->xcheck_m = e->xcheck_periods > 0u ? e->xcheck_periods : 3u;
    s->xcheck_tol_rad = e->xcheck_tol_rad > 0.0f ? e->xcheck_tol_rad : 4.0f * abs_lsb + 2.0f * incr_lsb;
    s->xcheck_rad_count = (float)e->incr_dir * incr_lsb;
    s->started = 0u;
    return (self->cfg.arith == app_arith_q16_16) ? sense_init_q(self, j, rad_per_count) : app_ok;
}

/* Q16.16 twin of the sensing (cfg.arith = q16_16): the same blocks' Q16.16 twins, scaled once at
 * init (double, init-time only) so that the 1 kHz path is integer from the encoder words to
 * theta = servo.gear q and thetadot. Returns app_err_arith if a scale leaves its fixed-point
 * range (theta offset or tolerance beyond Q16.16, block gear_ratio gear_enc / servo.gear outside
 * [1e-3, 1e5], one incremental count beyond 2^31 LSB of theta): never for the scenario files. */
static app_status_t sense_init_q(app_t *self, unsigned j, float rad_per_count)
{
    const app_enc_cfg_t *e = &self->cfg.enc[j];
    const float gear = self->cfg.servo[j].gear;
    app_sense_t *s = &self->sense[j];
    const enc_abs_cfg_t ec = {e->bits, 0u, e->dir, e->gear_enc / gear, e->max_jump_counts};
    const velest_diff_cfg_t vc = {APP_TS_S, rad_per_count * gear, e->vel_filter_rad_s};
    if (enc_abs_q16_16_init(&s->enc_q, &ec) != enc_status_ok ||
        velest_diff_q16_16_init(&s->vel_q, &vc) != velest_status_ok) {
        return app_err_arith;
    }
    const double two_pi = 6.283185307179586477;
    const double lsb = 65536.0; /* Q16.16 LSB per rad */
    const double th_off = (double)gear * (double)e->dir * (double)e->offset_rad /
                          (double)e->gear_enc * lsb;
    const double tol = (double)s->xcheck_tol_rad * (double)gear * lsb;
    if (!(fabs(th_off) < 2147483647.0) || !(tol < 2147483647.0)) {
        return app_err_arith;
    }
    s->th_offset_q16_16 = (q16_16_t)floor(th_off + 0.5);
    s->xcheck_tol_q16_16 = (int64_t)floor(tol + 0.5);
    /* Start turn (sense_joint_q): the encoder position nearest q_i, in counts of the encoder
     * (turns 2^bits + c): dir (q_i + q_offset) 2^bits gear_enc / (2 pi), with dir q_offset
     * gear_enc = offset_rad. |q_i| <= 1e3, gear_enc <= 1e4: |N| < 2^37. */
    s->start_counts = (int64_t)floor(((double)e->dir * (double)self->cfg.traj[j].q_i_rad *
                                          (double)e->gear_enc +
                                      (double)e->offset_rad) *
                                         ldexp(1.0, (int)e->bits) / two_pi +
                                     0.5);
    s->xcheck_th_count = (fixq_gain_t){0, 0};
    if (s->xcheck_on != 0u &&
        !fixq_gain_from_f64((double)e->incr_dir * two_pi /
                                ((double)e->incr_cpr * (double)e->incr_gear) * (double)gear * lsb,
                            &s->xcheck_th_count)) {
        return app_err_arith;
    }
    return app_ok;
}

/* b - a modulo 2^32 as a signed distance (no implementation-defined conversion). */
static int64_t word_delta(uint32_t b, uint32_t a)
{
    const uint32_t d = b - a;
    return (d <= (uint32_t)INT32_MAX) ? (int64_t)d : (int64_t)d - 4294967296LL;
}

/* M consecutive periods beyond tol latch the cross-check fault (app.h, app_xcheck_t). */
static void xcheck_judge(app_t *self, app_sense_t *s, int beyond)
{
    if (beyond) {
        if (s->xcheck_run < UINT32_MAX) {
            s->xcheck_run++;
        }
        if (s->xcheck_run >= s->xcheck_m && (self->fault_bits & APP_FAULT_ENC_XCHECK) == 0u) {
            self->fault_bits |= APP_FAULT_ENC_XCHECK;
            app_count(&self->err.enc_xcheck);
        }
    } else {
        s->xcheck_run = 0u;
    }
}

/* Encoder cross-check of one accepted sample (app.h, app_xcheck_t). start: the first sample. */
static void xcheck_joint(app_t *self, unsigned j, const wire_state_t *in, int start)
{
    app_sense_t *s = &self->sense[j];
    const uint32_t w = (uint32_t)in->enc_incr_counts[j];
    if (start) {
        s->xcheck_q0_rad = s->q_rad;
        s->xcheck_last = w;
        s->xcheck_counts = 0;
        s->xcheck_run = 0u;
        s->xcheck_e_rad = 0.0f;
        return;
    }
    s->xcheck_counts += word_delta(w, s->xcheck_last); /* |sum| < 2^31 x 2^32 periods: no overflow */
    s->xcheck_last = w;
    const float q_incr = s->xcheck_q0_rad + (float)s->xcheck_counts * s->xcheck_rad_count;
    s->xcheck_e_rad = s->q_rad - q_incr;
    xcheck_judge(self, s, !(fabsf(s->xcheck_e_rad) <= s->xcheck_tol_rad)); /* NaN-safe */
}

/* Counter word of the velocity source: the incremental counter, or the unwrapped absolute count
 * turns * 2^bits + c modulo 2^32 (unsigned arithmetic: wraps, the block differences modulo 2^32). */
static uint32_t vel_counts_core(const app_enc_cfg_t *e, const enc_abs_core_t *c,
                                const wire_state_t *in, unsigned j)
{
    if (e->vel_source == app_vel_incremental) {
        return (uint32_t)in->enc_incr_counts[j];
    }
    return ((uint32_t)c->turns << e->bits) + c->last_counts;
}

static uint32_t vel_counts(const app_t *self, unsigned j, const wire_state_t *in)
{
    return vel_counts_core(&self->cfg.enc[j], &self->sense[j].enc.core, in, j);
}

static void sense_joint(app_t *self, unsigned j, const wire_state_t *in)
{
    const app_enc_cfg_t *e = &self->cfg.enc[j];
    app_sense_t *s = &self->sense[j];
    if (s->started == 0u) {
        /* First sample: an absolute single-turn encoder cannot tell its turn; choose the encoder
         * turn that puts q nearest to the trajectory start (encoder.h: start turn by _reset). */
        enc_abs_f32_reset(&s->enc, 0);
        const float q1 = enc_abs_f32_step(&s->enc, in->enc_gray[j]) - s->q_offset_rad;
        float turns = roundf((self->cfg.traj[j].q_i_rad - q1) * e->gear_enc /
                             (TWO_PI_F * (float)e->dir));
        turns = fminf(fmaxf(turns, -1e9f), 1e9f); /* |q_i| <= 1e3 rad, gear <= 1e4: < 2e6 */
        if (turns < -0.5f || turns > 0.5f) {
            enc_abs_f32_reset(&s->enc, (int32_t)turns);
            (void)enc_abs_f32_step(&s->enc, in->enc_gray[j]);
        }
        s->q_rad = s->enc.angle_rad - s->q_offset_rad;
        velest_diff_f32_reset(&s->vel, vel_counts(self, j, in), 0.0f);
        s->qd_rad_s = velest_diff_f32_step(&s->vel, vel_counts(self, j, in)); /* 0: d = 0 */
        s->started = 1u;
        if (s->xcheck_on != 0u) {
            xcheck_joint(self, j, in, 1);
        }
        return;
    }
    const uint32_t rejected = s->enc.core.err.jump + s->enc.core.err.turn_sat;
    const float angle = enc_abs_f32_step(&s->enc, in->enc_gray[j]);
    if (s->enc.core.err.jump + s->enc.core.err.turn_sat != rejected) {
        /* Rejected sample (jump beyond max_jump_counts, or turn counter at the int32 limit): the
         * block holds the last good angle; hold the velocity too (its counter reference stays the
         * last good period) and latch the fault. */
        app_count(&self->err.enc_jump);
        self->fault_bits |= APP_FAULT_ENCODER;
        return;
    }
    s->q_rad = angle - s->q_offset_rad;
    /* the state is held_periods + 1 periods newer than the last one sensed */
    s->qd_rad_s = velest_diff_f32_step_n(&s->vel, vel_counts(self, j, in), self->held_periods + 1u);
    if (s->xcheck_on != 0u) {
        xcheck_joint(self, j, in, 0);
    }
}

/* Q16.16 cross-check on theta (integer): theta_incr = theta_abs(start) + counts * (theta LSB per
 * count), the product rounded once to Q16.16 (<= 0.5 LSB); |theta_abs - theta_incr| > tol, with
 * tol = xcheck_tol_rad servo.gear in Q16.16, is the float path's test on q scaled by the gear.
 * Saturation (a count sum of > 2^31 LSB, i.e. an absurd disagreement) only makes |e| larger. */
static void xcheck_joint_q(app_t *self, unsigned j, const wire_state_t *in, int start)
{
    app_sense_t *s = &self->sense[j];
    const uint32_t w = (uint32_t)in->enc_incr_counts[j];
    if (start) {
        s->xcheck_th0_q16_16 = s->th_q16_16;
        s->xcheck_last = w;
        s->xcheck_counts = 0;
        s->xcheck_run = 0u;
        s->xcheck_e_q16_16 = 0;
        return;
    }
    s->xcheck_counts += word_delta(w, s->xcheck_last); /* as the float path: no overflow */
    s->xcheck_last = w;
    const int64_t n = s->xcheck_counts;
    const int32_t n32 = fixq_s32_from_u32((uint32_t)((uint64_t)n & 0xFFFFFFFFu));
    int64_t e;
    if ((int64_t)n32 == n) {
        /* the product below 2^62 (fixq_mul_s32_gain), theta and theta_abs(start) int32: the sum
         * and the difference stay below 2^63, no saturation possible */
        e = (int64_t)s->th_q16_16 -
            ((int64_t)s->xcheck_th0_q16_16 + fixq_mul_s32_gain(n32, s->xcheck_th_count));
    } else {
        const int64_t th_incr = fixq_add_s64_sat((int64_t)s->xcheck_th0_q16_16,
                                                 q17_47_mul_gain_sat(n, s->xcheck_th_count));
        /* th - th_incr, saturating (never negates INT64_MIN). */
        e = fixq_add_s64_sat((int64_t)s->th_q16_16, (th_incr == INT64_MIN) ? INT64_MAX : -th_incr);
    }
    s->xcheck_e_q16_16 = e;
    xcheck_judge(self, s, e > s->xcheck_tol_q16_16 || e < -s->xcheck_tol_q16_16);
}

/* round((start_counts - c) / 2^bits), ties away from zero, within +-1e9: the float path's start
 * turn roundf((q_i - q1) gear_enc / (2 pi dir)) in integers. |d| < 2^38, bits in 2..16. */
static int32_t start_turns_q(int64_t start_counts, uint32_t c, unsigned bits)
{
    const int64_t d = start_counts - (int64_t)c;
    const uint64_t m = (d < 0) ? (uint64_t)(-d) : (uint64_t)d;
    uint64_t t = (m + (UINT64_C(1) << (bits - 1u))) >> bits;
    if (t > 1000000000u) {
        t = 1000000000u;
    }
    return (d < 0) ? -(int32_t)t : (int32_t)t;
}

/* theta = block angle - offset; any saturation of the sensing (block output, this subtraction,
 * the velocity block) is counted once per joint and period in err.q_overflow. */
static void sense_joint_q(app_t *self, unsigned j, const wire_state_t *in)
{
    const app_enc_cfg_t *e = &self->cfg.enc[j];
    app_sense_t *s = &self->sense[j];
    const uint32_t n_sat = s->enc_q.core.err.out_sat + s->vel_q.err.sat;
    bool sat = false;
    if (s->started == 0u) {
        enc_abs_q16_16_reset(&s->enc_q, 0);
        (void)enc_abs_q16_16_step(&s->enc_q, in->enc_gray[j]);
        const int32_t turns = start_turns_q(s->start_counts, s->enc_q.core.last_counts, e->bits);
        if (turns != 0) {
            enc_abs_q16_16_reset(&s->enc_q, turns);
            (void)enc_abs_q16_16_step(&s->enc_q, in->enc_gray[j]);
        }
        s->th_q16_16 = fixq_sub_s32_sat(s->enc_q.angle_rad_q16_16, s->th_offset_q16_16, &sat);
        const uint32_t c = vel_counts_core(e, &s->enc_q.core, in, j);
        velest_diff_q16_16_reset(&s->vel_q, c, 0);
        s->thd_q16_16 = velest_diff_q16_16_step(&s->vel_q, c); /* 0: d = 0 */
        s->started = 1u;
        if (s->xcheck_on != 0u) {
            xcheck_joint_q(self, j, in, 1);
        }
    } else {
        const uint32_t rejected = s->enc_q.core.err.jump + s->enc_q.core.err.turn_sat;
        const q16_16_t angle = enc_abs_q16_16_step(&s->enc_q, in->enc_gray[j]);
        if (s->enc_q.core.err.jump + s->enc_q.core.err.turn_sat != rejected) {
            /* Rejected sample: hold theta and thetadot, latch (as sense_joint). */
            app_count(&self->err.enc_jump);
            self->fault_bits |= APP_FAULT_ENCODER;
            return;
        }
        s->th_q16_16 = (s->th_offset_q16_16 == 0) ? angle
                                                  : fixq_sub_s32_sat(angle, s->th_offset_q16_16, &sat);
        s->thd_q16_16 = velest_diff_q16_16_step_n(&s->vel_q, vel_counts_core(e, &s->enc_q.core, in, j),
                                                  self->held_periods + 1u);
        if (s->xcheck_on != 0u) {
            xcheck_joint_q(self, j, in, 0);
        }
    }
    if (sat || s->enc_q.core.err.out_sat + s->vel_q.err.sat != n_sat) {
        app_count(&self->err.q_overflow);
    }
}

/* ------------------------------------------------------------ trajectory */
/* hold / step here; trapezoid: book eq. (4.8) by firmware/core/traj.h, shifted by t0. */
static void traj_sample(const app_traj_cfg_t *t, const traj_trap_f32_t *trap, float time_s,
                        float *q, float *qd, float *qdd)
{
    const float tr = time_s - t->t0_s;
    *qd = 0.0f;
    *qdd = 0.0f;
    if (t->kind == app_traj_hold || tr < 0.0f) {
        *q = t->q_i_rad;
    } else if (t->kind == app_traj_step) {
        *q = t->q_f_rad;
    } else {
        const traj_point_f32_t p = traj_trap_f32_eval(trap, tr);
        *q = p.q_rad;
        *qd = p.qd_rad_s;
        *qdd = p.qdd_rad_s2;
    }
}

/* ------------------------------------------------------------ the 1 kHz step */
/* One period; in == NULL: no new state this period (app_step_held), sensing holds. */
static void step(app_t *self, const wire_state_t *in, uint32_t cycle, wire_cmd_t *out)
{
    if (out == NULL) {
        return;
    }
    *out = (wire_cmd_t){0};
    if (self == NULL) {
        return;
    }
    out->seq = self->seq++;
    if (self->ctl == NULL || (in == NULL && self->sense[0].started == 0u)) {
        return; /* not initialised, or no state yet since init / reset: every joint off */
    }
    const float t_s = (float)cycle * APP_TS_S;
    self->mon.t_s = t_s;
    if (in != NULL) {
        for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
            self->mon.wheel_counts[j] = in->wheel_counts[j];
            self->mon.force_raw[j] = in->force_raw[j];
        }
    }
    const int fixed = self->cfg.arith == app_arith_q16_16;
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        if (in != NULL) {
            if (fixed) {
                sense_joint_q(self, j, in); /* the laws read sense[j].th_q16_16, thd_q16_16 */
            } else {
                sense_joint(self, j, in);
                self->mon.q_rad[j] = self->sense[j].q_rad;
                self->mon.qd_rad_s[j] = self->sense[j].qd_rad_s;
            }
        }
        traj_sample(&self->cfg.traj[j], &self->trap[j], t_s, &self->mon.q_d_rad[j],
                    &self->mon.qd_d_rad_s[j], &self->mon.qdd_d_rad_s2[j]);
    }
    float u[APP_N_JOINTS] = {0.0f, 0.0f};
    if (self->ctl->step != NULL) {
        self->ctl->step(self, u);
    }
    if (fixed) {
        /* Logging copies only, written after the law so that no fixed law can read them. */
        for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
            const float g = self->cfg.servo[j].gear;
            self->mon.q_rad[j] = q16_16_to_f32(self->sense[j].th_q16_16) / g;
            self->mon.qd_rad_s[j] = q16_16_to_f32(self->sense[j].thd_q16_16) / g;
        }
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        if ((((unsigned)self->cfg.joint_mask >> j) & 1u) == 0u) {
            u[j] = 0.0f;
            self->mon.u[j] = 0.0f;
            out->mode[j] = (uint8_t)wire_mode_off;
            continue;
        }
        const float lim = self->cfg.servo[j].u_max;
        if (!isfinite(u[j])) {
            app_count(&self->err.nonfinite);
            self->fault_bits |= APP_FAULT_NONFINITE;
            u[j] = 0.0f;
        } else if (u[j] > lim) {
            app_count(&self->err.u_sat);
            u[j] = lim;
        } else if (u[j] < -lim) {
            app_count(&self->err.u_sat);
            u[j] = -lim;
        }
        out->mode[j] = self->cs.out_mode;
    }
    if (self->fault_bits != 0u) {
        /* Latched fault: zero armature voltage (dynamic braking) and ask for the brakes. */
        app_count(&self->err.fault_periods);
        u[0] = 0.0f;
        u[1] = 0.0f;
        out->flags = (uint8_t)WIRE_CMD_FLAG_BRAKE;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        out->u[j] = u[j];
        self->mon.u[j] = u[j];
    }
    if (in != NULL) {
        self->held_periods = 0u;
    } else if (self->held_periods < UINT32_MAX - 1u) {
        self->held_periods++;
    }
}

void app_step(app_t *self, const wire_state_t *in, uint32_t cycle, wire_cmd_t *out)
{
    if (in == NULL) { /* documented: no state at all -> every joint off */
        if (out != NULL) {
            *out = (wire_cmd_t){0};
            if (self != NULL) {
                out->seq = self->seq++;
            }
        }
        return;
    }
    step(self, in, cycle, out);
}

void app_step_held(app_t *self, uint32_t cycle, wire_cmd_t *out)
{
    step(self, NULL, cycle, out);
}
