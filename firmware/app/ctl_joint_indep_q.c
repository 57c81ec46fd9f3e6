/* Independent joint control, Q16.16 fixed-point twins of the float laws of ctl_joint_indep.c:
 * Problem 8.4 (position PI), 8.5 (position P + velocity PI, also the servo of the Problem 8.11
 * controller) and 8.6 (position, velocity and acceleration feedback with the k_f acceleration
 * filter), each with the Problem 8.7 decentralized feedforward. Same difference equations as the
 * float file (its comments give them and the textbook equations); here only the arithmetic.
 *
 * Formats: the measurements theta = gear q (rad) and thetadot (rad/s) arrive in Q16.16 from the
 * app's integer sensing (app.h app_sense_t, Q16.16 twin); the float references (trajectory
 * generator) are converted once, at the boundary, to Q16.16 (theta_d, thetadot_d rad/s,
 * thetaddot_d rad/s^2; round to nearest, saturating), and only when the float sample changed
 * (app_ref_q16_16_t: a hold or a step costs a compare per period; without the 8.7 feedforward
 * the velocity and acceleration references are 0 and not converted). The error signal of each law is one sum of
 * at most four 32x32->64 products (fixq.h "gains at a shared scale": the law's gains at one scale
 * s picked at init, each within 2^-(s+1) of the float law's gain, s = 30 for gains below 0.5):
 * the differences theta_d - theta, thetadot_d - thetadot are Q16.16 (saturated, counted), each
 * product is exact, the sum cannot overflow (fixq.h's proof) and is rounded once to Q16.16
 * (<= 0.5 LSB = 7.6e-6). It is fed to the core PI pid_q16_16 with the feedforward voltage in
 * Q16.16, clamped at +/- u_max; the output voltage is converted back to float. 8.6 folds K_V
 * into the position and velocity gains (products formed in double at init) and takes the filtered
 * acceleration rounded to Q16.16 (so its term adds <= 0.5 k_TA LSB). Every saturation
 * (conversion, difference, rounding, or inside the PI) counts once per law step in
 * self->err.q_overflow. No signed wrap, no shift of a negative value. */
#include <math.h>
#include <string.h>

#include "firmware/app/ctl_joint_indep.h"

#include "firmware/app/app.h"
#include "firmware/app/ctl_common.h"

static int controlled(const app_t *self, unsigned j)
{
    return (((unsigned)self->cfg.joint_mask >> j) & 1u) != 0u;
}

/* g[0 .. n-1] at one scale (fixq_scale_pick) into *s and *out[i]: 1, or 0 when they do not fit. */
static int at_scale(const double *g, unsigned n, uint8_t *s, int32_t *const *out)
{
    unsigned sc = 0u;
    if (!fixq_scale_pick(g, n, &sc)) {
        return 0;
    }
    *s = (uint8_t)sc;
    for (unsigned i = 0; i < n; ++i) {
        if (!fixq_gain_at_scale(g[i], sc, out[i])) {
            return 0;
        }
    }
    return 1;
}

/* The signals of joint j (theta side) in Q16.16. The measurements come from the app's Q16.16
 * sensing (sense.c sense_step_q16_16: encoder words -> theta, thetadot, integer only); the float
 * measurements of the float path (self->mon.q_rad, qd_rad_s, self->sense[j].q_rad ...) are never
 * read here. The references come from the float trajectory generator (firmware/core/traj.h, a
 * reference generator sampled once per period): gear times the sample, converted once to Q16.16
 * (rounded, saturated and counted). Returns 0 if a reference is not finite (the law then outputs
 * NAN so that app_step latches the fault, as the float laws do). */
typedef struct {
    q16_16_t th_d, th, w_d, w, acc_d; /* w_d, acc_d are 0 without the 8.7 feedforward */
    q16_16_t ff;                      /* 8.5 servo: extra voltage (8.11), 0 otherwise */
} sig_q_t;

/* gear * x in Q16.16 through the memo m: converted only when the float sample changed (bit
 * pattern); a saturated conversion sets *sat on every period that uses it, as a conversion would.
 * Returns 0 (memo unchanged) if gear * x is not finite. */
static inline int ref_q16_16(app_ref_q16_16_t *m, float gear, float x, q16_16_t *out, bool *sat)
{
    uint32_t bits;
    memcpy(&bits, &x, sizeof bits);
    if (bits != m->f32_bits) {
        const float gx = gear * x;
        if (!isfinite(gx)) {
            return 0;
        }
        bool s = false;
        m->q16_16 = q16_16_from_f32_flag(gx, &s);
        m->sat = s;
        m->f32_bits = bits;
    }
    if (m->sat) {
        *sat = true;
    }
    *out = m->q16_16;
    return 1;
}

static inline int boundary(app_t *self, unsigned j, sig_q_t *o, bool *sat)
{
    const float g = self->cfg.servo[j].gear;
    const app_monitor_t *m = &self->mon;
    app_ref_q16_16_t *ref = self->cs.q[j].ref;
    o->th = self->sense[j].th_q16_16;
    o->w = self->sense[j].thd_q16_16;
    o->w_d = 0;
    o->acc_d = 0;
    o->ff = 0;
    if (!ref_q16_16(&ref[0], g, m->q_d_rad[j], &o->th_d, sat)) {
        return 0;
    }
    if (self->cfg.ff_decentralized == 0u) {
        return 1; /* no feedforward: the velocity and acceleration references are not used */
    }
    return ref_q16_16(&ref[1], g, m->qd_d_rad_s[j], &o->w_d, sat) &&
           ref_q16_16(&ref[2], g, m->qdd_d_rad_s2[j], &o->acc_d, sat);
}

/* Rounds the law's error sum (Q16.16 at scale s) to Q16.16, runs the PI with the feedforward,
 * counts. */
static float finish(app_t *self, unsigned j, int64_t e_s, unsigned s, q16_16_t ff, bool sat)
{
    const q16_16_t e = q16_16_from_scaled_sat_flag(e_s, s, &sat);
    if (sat) {
        app_count(&self->err.q_overflow);
    }
    return q16_16_to_f32(app_pi_q16_16_step(self, j, e, ff));
}

/* Shared init tail: st is the float law's init (checks, PI in cs.q); then the law's Q16.16 gains
 * of every controlled joint, app_err_gain if one is out of the fixq_gain_t range. */
typedef int (*q_gains_fn)(const app_servo_cfg_t *s, app_servo_q16_16_t *q);

static app_status_t q_init(app_t *self, app_status_t st, q_gains_fn gains)
{
    if (st != app_ok) {
        return st;
    }
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        if (controlled(self, j) && !gains(&self->cfg.servo[j], &self->cs.q[j])) {
            return app_err_gain;
        }
        for (unsigned i = 0; i < 3u; ++i) {
            self->cs.q[j].ref[i].f32_bits = UINT32_MAX; /* a NaN: no sample matches it */
        }
    }
    return app_ok;
}

/* Shared step: every joint's boundary signals, then the law (NAN where a reference is not
 * finite). The law may set *sat; it starts false per joint. */
typedef float (*q_law_fn)(app_t *self, unsigned j, const sig_q_t *x, bool *sat);

static void q_step(app_t *self, float u[APP_N_JOINTS], q_law_fn law)
{
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        bool sat = false;
        sig_q_t x;
        u[j] = boundary(self, j, &x, &sat) ? law(self, j, &x, &sat) : NAN;
    }
}

/* K_P k_TP (theta_d - theta) + k_TV (thetadot_d - thetadot) at scale s (laws 8.5 and 8.6; 8.6's
 * gains carry K_V). Two products below 2^61 each. */
static inline int64_t pos_vel_err(const sig_q_t *x, const app_servo_q16_16_t *q, bool *sat)
{
    return (int64_t)fixq_sub_s32_sat(x->th_d, x->th, sat) * q->kp_ktp_s +
           (int64_t)fixq_sub_s32_sat(x->w_d, x->w, sat) * q->ktv_s;
}

/* ------------------------------------------------------------ Problem 8.4 (+8.7), Q16.16
 *   e = k_TP (theta_d - theta);  ff = thetadot_d / k_m + (T_m / k_m) thetaddot_d
 *   v = clamp(K_P T_P e + x + ff),  x += K_P T_s e    (pid_q16_16, textbook PI K_P, T_P) */
static int pos_pi_q_gains(const app_servo_cfg_t *s, app_servo_q16_16_t *q)
{
    const double ge[1] = {(double)s->k_tp};
    const double gf[2] = {(double)(1.0f / s->km_rad_v_s), (double)(s->tm_s / s->km_rad_v_s)};
    int32_t *const oe[1] = {&q->kp_ktp_s};
    int32_t *const of[2] = {&q->ff_vel_s, &q->ff_acc_s};
    return at_scale(ge, 1u, &q->s, oe) && at_scale(gf, 2u, &q->s_ff, of);
}

static app_status_t pos_pi_q_init(app_t *self)
{
    /* app_joint_pos_pi_init: checks, PI in cs.q (arith q16_16) */
    return q_init(self, app_joint_pos_pi_init(self), pos_pi_q_gains);
}

static float pos_pi_q_law(app_t *self, unsigned j, const sig_q_t *x, bool *sat)
{
    const app_servo_q16_16_t *q = &self->cs.q[j];
    const int64_t e = (int64_t)fixq_sub_s32_sat(x->th_d, x->th, sat) * q->kp_ktp_s;
    q16_16_t ff_q16_16 = 0; /* without the 8.7 feedforward w_d = acc_d = 0: the sum rounds to 0 */
    if (self->cfg.ff_decentralized != 0u) {
        const int64_t ff = (int64_t)x->w_d * q->ff_vel_s + (int64_t)x->acc_d * q->ff_acc_s;
        /* Converted first, in its own statement: as a call argument next to *sat, the order of
         * evaluation (and so whether this saturation is counted) would be unspecified. */
        ff_q16_16 = q16_16_from_scaled_sat_flag(ff, q->s_ff, sat);
    }
    return finish(self, j, e, q->s, ff_q16_16, *sat);
}

static void pos_pi_q_step(app_t *self, float u[APP_N_JOINTS])
{
    q_step(self, u, pos_pi_q_law);
}

/* ------------------------------------------------------------ Problem 8.5 (+8.7), Q16.16
 *   e_v = K_P k_TP (theta_d - theta) + k_TV (thetadot_d - thetadot) + thetaddot_d / (k_m K_V)
 *   v   = clamp(K_V T_V e_v + x + extra),  x += K_V T_s e_v    (pid_q16_16, K_V, T_V) */
static int pos_vel_q_gains(const app_servo_cfg_t *s, app_servo_q16_16_t *q)
{
    const double g[3] = {(double)(s->kp * s->k_tp), (double)s->k_tv,
                         (double)(1.0f / (s->km_rad_v_s * s->kv))};
    int32_t *const o[3] = {&q->kp_ktp_s, &q->ktv_s, &q->ff_acc_s};
    return at_scale(g, 3u, &q->s, o);
}

app_status_t app_servo_q16_16_init(app_t *self)
{
    /* app_servo_pos_vel_f32_init: checks, PI in cs.q */
    return q_init(self, app_servo_pos_vel_f32_init(self), pos_vel_q_gains);
}

static float pos_vel_q_law(app_t *self, unsigned j, const sig_q_t *x, bool *sat)
{
    const app_servo_q16_16_t *q = &self->cs.q[j];
    const int64_t ev = pos_vel_err(x, q, sat) + (int64_t)x->acc_d * q->ff_acc_s; /* 3 terms */
    return finish(self, j, ev, q->s, x->ff, *sat);
}

float app_servo_pos_vel_q16_16(app_t *self, unsigned j, float extra_v)
{
    bool sat = false;
    sig_q_t x;
    if (!isfinite(extra_v) || !boundary(self, j, &x, &sat)) {
        return NAN;
    }
    x.ff = q16_16_from_f32_flag(extra_v, &sat);
    return pos_vel_q_law(self, j, &x, &sat);
}

static void pos_vel_q_step(app_t *self, float u[APP_N_JOINTS])
{
    q_step(self, u, pos_vel_q_law); /* extra voltage 0 (x.ff = 0) */
}

/* ------------------------------------------------------------ Problem 8.6 (+8.7), Q16.16
 * Acceleration filter (Fig. 8.11): dfilt_q16_16 (firmware/core/dfilt.h, the float law's
 * dfilt_f32 in Q17.47): a = (b/T_s) (thetadot - w_hat),  w_hat += b (thetadot - w_hat);
 *   e_a = K_V (K_P k_TP (theta_d - theta) + k_TV (thetadot_d - thetadot))
 *         + (k_TA + 1/(k_m K_A)) thetaddot_d - k_TA a
 *   v = clamp(K_A T_A e_a + x),  x += K_A T_s e_a    (pid_q16_16, K_A, T_A) */
static int pos_vel_acc_q_gains(const app_servo_cfg_t *s, app_servo_q16_16_t *q)
{
    const double kv = (double)s->kv;
    const double g[4] = {kv * (double)(s->kp * s->k_tp), kv * (double)s->k_tv, (double)s->k_ta,
                         (double)(s->k_ta + 1.0f / (s->km_rad_v_s * s->ka))};
    int32_t *const o[4] = {&q->kp_ktp_s, &q->ktv_s, &q->kta_s, &q->ff_acc_s};
    return at_scale(g, 4u, &q->s, o);
}

static app_status_t pos_vel_acc_q_init(app_t *self)
{
    /* app_joint_pos_vel_acc_init: checks, PI in cs.q */
    return q_init(self, app_joint_pos_vel_acc_init(self), pos_vel_acc_q_gains);
}

static float pos_vel_acc_q_law(app_t *self, unsigned j, const sig_q_t *x, bool *sat)
{
    app_servo_q16_16_t *q = &self->cs.q[j];
    const q16_16_t a = q16_16_from_scaled_sat_flag(dfilt_q16_16_step_scaled(&q->acc, x->w, sat),
                                                   q->acc.s, sat);
    /* four terms below 2^61 each: the sum fits */
    /* without the 8.7 feedforward acc_d = 0: its product is left out */
    const int64_t ea = pos_vel_err(x, q, sat) +
                       ((self->cfg.ff_decentralized != 0u) ? (int64_t)x->acc_d * q->ff_acc_s : 0) -
                       (int64_t)a * q->kta_s;
    return finish(self, j, ea, q->s, 0, *sat);
}

static void pos_vel_acc_q_step(app_t *self, float u[APP_N_JOINTS])
{
    q_step(self, u, pos_vel_acc_q_law);
}

const app_ctl_vtable_t app_ctl_joint_pos_pi_q16_16 = {pos_pi_q_init, app_servo_reset,
                                                      pos_pi_q_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_joint_pos_vel_q16_16 = {app_servo_q16_16_init, app_servo_reset,
                                                       pos_vel_q_step, 0u, NULL};
const app_ctl_vtable_t app_ctl_joint_pos_vel_acc_q16_16 = {pos_vel_acc_q_init, app_servo_reset,
                                                           pos_vel_acc_q_step, 0u, NULL};
