/* The control application's dispatcher (app.h): the law table, configuration defaults and checks,
 * lifecycle, the trajectory and the 1 kHz step (sensing: sense.c; laws: ctl_*.c). */
#include "firmware/app/app.h"

#include <math.h>
#include <stddef.h>

#include "firmware/app/ctl_common.h"

/* Names of every kind, in every image (app_ctl_name): the kind's own name (app_families.h). */
#define NAME_(kind, f32, q16) [app_ctl_##kind] = #kind,
#define NAMES_(F) APP_FAMILY_##F(NAME_, APP_FAM_NO2_, APP_FAM_NO2_, APP_FAM_NO1_)
static const char *const ctl_names[app_ctl_count] = {
    [app_ctl_zero] = "zero",
    APP_FAMILIES(NAMES_)
};

static void zero_step(app_t *self, float u[APP_MAX_JOINTS])
{
    for (unsigned j = 0; j < self->cfg.n_joints; ++j) {
        u[j] = 0.0f;
    }
}
static const app_ctl_vtable_t zero_vt = {NULL, NULL, zero_step, 1u, NULL};

/* The law table (crazyflie-style): index = app_ctl_kind_t, [arith] = {float, Q16.16}, one row
 * per kind of the families the image links (app_families.h, app_laws.h); NULL = not in this image
 * (both NULL: app_err_kind) or no twin in that arithmetic (app_err_arith). A law's row comes from
 * its family's descriptor: adding a law is its K(...) there and its code in the family's file. */
#define ROW_(kind, f32, q16)                                               \
    [app_ctl_##kind] = {APP_VT(f32, APP_LAWS_F32, app_ctl_##kind##_f32), \
                        APP_VT(q16, APP_LAWS_Q16_16, app_ctl_##kind##_q16_16)},
#define ROWS_(F) \
    APP_IF(APP_LAWS_##F, APP_FAMILY_##F(ROW_, APP_FAM_NO2_, APP_FAM_NO2_, APP_FAM_NO1_))
static const app_ctl_vtable_t *const ctl_table[app_ctl_count][2] = {
    [app_ctl_zero] = {APP_VT(1, APP_LAWS_F32, zero_vt), APP_VT(1, APP_LAWS_Q16_16, zero_vt)},
    APP_FAMILIES(ROWS_)
};

const char *app_ctl_name(app_ctl_kind_t kind)
{
    return ((unsigned)kind < (unsigned)app_ctl_count) ? ctl_names[kind] : "?";
}

int app_ctl_available(app_ctl_kind_t kind, app_arith_t arith)
{
    return (unsigned)kind < (unsigned)app_ctl_count && (unsigned)arith <= 1u &&
           ctl_table[kind][arith] != NULL;
}

void app_config_default(app_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    *cfg = (app_config_t){0};
    cfg->ctl = app_ctl_zero;
    cfg->arith = app_arith_f32;
    cfg->n_joints = (uint8_t)APP_N_JOINTS;
    cfg->law_ticks = 1u;
    for (unsigned j = 0; j < APP_MAX_JOINTS; ++j) {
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

#if APP_LAWS_TRAJ_POINTS
/* The generator of a kind after the trapezoid (firmware/core/traj.h), rest to rest. */
static traj_status_t traj_gen_init(const app_traj_cfg_t *t, traj_gen_f32_t *g)
{
    const traj_point_f32_t start = {t->q_i_rad, 0.0f, 0.0f};
    const traj_point_f32_t end = {t->q_f_rad, 0.0f, 0.0f};
    const traj_points_t pts = {t->n_pts, t->t_pts_s, t->q_pts_rad, 0.0f, 0.0f, 0.0f, 0.0f};
    const float blend[APP_TRAJ_MAX_POINTS] = {t->blend_s, t->blend_s, t->blend_s, t->blend_s,
                                              t->blend_s, t->blend_s, t->blend_s, t->blend_s};
    const int multi = t->kind == app_traj_via || t->kind == app_traj_spline ||
                      t->kind == app_traj_lspb;
    if (multi && (t->n_pts < 2u || t->n_pts > APP_TRAJ_MAX_POINTS || fabsf(t->t_pts_s[0]) > 0.0f ||
                  fabsf(t->q_pts_rad[0] - t->q_i_rad) > 0.0f)) {
        return traj_status_bad_arg; /* the first point is the start: t = 0 from t0_s, q = q_i */
    }
    switch (t->kind) {
    case app_traj_quintic:
        g->kind = traj_kind_quintic;
        return traj_quintic_f32_init(&g->u.quintic, start, end, t->tf_s);
    case app_traj_cosine:
        g->kind = traj_kind_cosine;
        return traj_cosine_f32_init(&g->u.cosine, t->q_i_rad, t->q_f_rad, t->tf_s);
    case app_traj_via:
        g->kind = traj_kind_via;
        return traj_via_f32_init(&g->u.via, &pts, traj_via_mean);
    case app_traj_spline: {
        /* virtual points at the midpoints of the first and the last interval (Solution 4.5) */
        const unsigned n = t->n_pts < 2u ? 2u : t->n_pts;
        g->kind = traj_kind_spline;
        return traj_spline_f32_init(&g->u.spline, &pts, 0.5f * (t->t_pts_s[0] + t->t_pts_s[1]),
                                    0.5f * (t->t_pts_s[n - 2u] + t->t_pts_s[n - 1u]));
    }
    case app_traj_lspb:
        g->kind = traj_kind_lspb;
        return traj_lspb_f32_init(&g->u.lspb, t->n_pts, t->t_pts_s, t->q_pts_rad, blend, 0.0f,
                                  0.0f);
    default:
        return traj_status_bad_arg;
    }
}
#endif

static app_status_t check_traj(const app_traj_cfg_t *t, app_t *self, unsigned j)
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
        return (traj_trap_f32_init_vel(&self->trap[j], t->q_i_rad, t->q_f_rad, t->tf_s,
                                       (fabsf(t->q_f_rad - t->q_i_rad) <= 0.0f)
                                           ? 1.0f
                                           : t->qd_c_rad_s) == traj_status_ok)
                   ? app_ok
                   : app_err_traj;
    default:
#if APP_LAWS_TRAJ_POINTS
        return traj_gen_init(t, &self->gen[j]) == traj_status_ok ? app_ok : app_err_traj;
#else
        return app_err_traj;
#endif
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
    const app_ctl_vtable_t *vt = ctl_table[cfg->ctl][cfg->arith];
    if (vt == NULL) { /* no row: not in this image; a row without this twin: arithmetic */
        return (ctl_table[cfg->ctl][app_arith_f32] == NULL &&
                ctl_table[cfg->ctl][app_arith_q16_16] == NULL)
                   ? app_err_kind
                   : app_err_arith;
    }
    if (cfg->n_joints < 1u || cfg->n_joints > APP_MAX_JOINTS ||
        (vt->any_joints == 0u && cfg->n_joints != APP_N_JOINTS)) {
        return app_err_joints;
    }
    const unsigned n = cfg->n_joints;
    if ((cfg->joint_mask >> n) != 0u || cfg->ff_decentralized > 1u || cfg->law_ticks < 1u ||
        cfg->law_ticks > APP_MAX_LAW_TICKS) {
        return app_err_gain;
    }
    for (unsigned j = 0; j < n; ++j) {
        app_status_t st = check_servo(&cfg->servo[j]);
        if (st == app_ok) {
            st = check_traj(&cfg->traj[j], self, j);
        }
        if (st == app_ok) {
            st = check_enc(&cfg->enc[j]);
        }
        if (st != app_ok) {
            return st;
        }
    }
    self->cfg = *cfg;
    for (unsigned j = 0; j < n; ++j) {
        /* app_err_encoder or (q16_16) app_err_arith */
        const app_status_t st = sense_init(&self->sense[j], &cfg->enc[j], cfg->traj[j].q_i_rad,
                                           cfg->servo[j].gear, cfg->arith == app_arith_q16_16);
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
    for (unsigned j = 0; j < self->cfg.n_joints; ++j) {
        sense_restart(&self->sense[j]);
    }
    self->mon = (app_monitor_t){0};
    self->img = (wire_image_t){0};
    self->img_periods = 0u;
    self->cs.law_ran = 0u;
    for (unsigned j = 0; j < APP_MAX_JOINTS; ++j) {
        self->cs.u_law[j] = 0.0f;
    }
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

/* ------------------------------------------------------------ sensing (sense.h)
 * One period of every joint; the events become the fault latch and the counters, joint by joint
 * in joint order. fixed: the Q16.16 twin (the laws read sense[j].th_q16_16, thd_q16_16), else the
 * float one, copied to mon. */
static void sense_period(app_t *self, const wire_state_t *in, int fixed)
{
    const uint32_t n = self->held_periods + 1u; /* periods since the last state sensed */
    const unsigned nj = self->cfg.n_joints; /* a local: a uint8_t field is reloaded after stores */
    unsigned ev;
#if APP_LAWS_F32
    if (!fixed) {
        ev = sense_step_f32(self->sense, self->cfg.enc, nj, in, n);
        for (unsigned j = 0; j < nj; ++j) {
            self->mon.q_rad[j] = self->sense[j].q_rad;
            self->mon.qd_rad_s[j] = self->sense[j].qd_rad_s;
        }
    } else
#endif
    {
        (void)fixed;
        ev = sense_step_q16_16(self->sense, self->cfg.enc, nj, in, n);
    }
    if (ev == 0u) {
        return;
    }
    for (unsigned j = 0; j < nj; ++j) {
        const unsigned e = SENSE_EV_OF(ev, j);
        if ((e & SENSE_EV_REJECT) != 0u) {
            app_count(&self->err.enc_jump);
            self->fault_bits |= APP_FAULT_ENCODER;
        }
        if ((e & SENSE_EV_XCHECK) != 0u && (self->fault_bits & APP_FAULT_ENC_XCHECK) == 0u) {
            self->fault_bits |= APP_FAULT_ENC_XCHECK;
            app_count(&self->err.enc_xcheck);
        }
        if ((e & SENSE_EV_QSAT) != 0u) {
            app_count(&self->err.q_overflow);
        }
    }
}

/* ------------------------------------------------------------ trajectory */
#if APP_LAWS_TRAJ_POINTS
/* A kind after the trapezoid: its generator (traj_gen_f32_eval, one coordinate). Kept out of
 * traj_sample so that the common kinds' path stays short. */
static traj_point_f32_t traj_gen_sample(const app_t *self, unsigned j, float tr)
{
    traj_point_f32_t p[TRAJ_GEN_MAX_DIM];
    traj_gen_f32_eval(&self->gen[j], tr, p);
    return p[0];
}
#endif

/* hold / step here; trapezoid: book eq. (4.8) by firmware/core/traj.h, shifted by t0; the other
 * kinds by their generator. */
static void traj_sample(const app_t *self, unsigned j, float time_s, float *q, float *qd,
                        float *qdd)
{
    const app_traj_cfg_t *t = &self->cfg.traj[j];
    const float tr = time_s - t->t0_s;
    *qd = 0.0f;
    *qdd = 0.0f;
    /* before t0: q_i at rest, except for the generator kinds, whose motion may start before
     * their first point (the lspb blend of Solution 4.6 spans t_1 - dt'/2 .. t_1 + dt'/2): their
     * generator gives their start at rest itself */
    if (t->kind == app_traj_hold || (tr < 0.0f && t->kind <= app_traj_trapezoid)) {
        *q = t->q_i_rad;
    } else if (t->kind == app_traj_step) {
        *q = t->q_f_rad;
    } else {
#if APP_LAWS_TRAJ_POINTS
        const traj_point_f32_t p = t->kind == app_traj_trapezoid
                                       ? traj_trap_f32_eval(&self->trap[j], tr)
                                       : traj_gen_sample(self, j, tr);
#else
        const traj_point_f32_t p = traj_trap_f32_eval(&self->trap[j], tr);
#endif
        *q = p.q_rad;
        *qd = p.qd_rad_s;
        *qdd = p.qdd_rad_s2;
    }
}

/* ------------------------------------------------------------ the 1 kHz step */
/* The joints of the commands: the configured count, two before a successful app_init. */
static unsigned app_joints(const app_t *self)
{
    return self->cfg.n_joints != 0u ? self->cfg.n_joints : (unsigned)APP_N_JOINTS;
}

/* One period; in == NULL: no new state this period (app_step_held), sensing holds. */
static void step(app_t *self, const wire_state_t *in, uint32_t cycle, wire_cmd_t *out)
{
    if (out == NULL) {
        return;
    }
    *out = (wire_cmd_t){0};
    out->n_joints = (uint8_t)APP_N_JOINTS;
    if (self == NULL) {
        return;
    }
    const unsigned nj = app_joints(self);
    out->n_joints = (uint8_t)nj;
    out->seq = self->seq++;
    if (self->ctl == NULL || (in == NULL && self->sense[0].started == 0u)) {
        return; /* not initialised, or no state yet since init / reset: every joint off */
    }
    const float t_s = (float)cycle * APP_TS_S;
    self->mon.t_s = t_s;
    self->mon.cycle = cycle;
    if (in != NULL) {
        for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) { /* two wheels, two force axes */
            self->mon.wheel_counts[j] = in->wheel_counts[j];
            self->mon.force_raw[j] = in->force_raw[j];
        }
        if (in->img.n_points != 0u || self->img.n_points != 0u) { /* a camera (none: no copy) */
            const int new_frame = in->img.n_points != self->img.n_points ||
                                  in->img.frame != self->img.frame ||
                                  self->sense[0].started == 0u;
            self->img = in->img;
            self->img_periods =
                new_frame ? 0u : self->img_periods + (self->img_periods < UINT32_MAX);
        }
    } else if (self->img.n_points != 0u && self->img_periods < UINT32_MAX) {
        self->img_periods++;
    }
    const int fixed = !APP_LAWS_F32 || self->cfg.arith == app_arith_q16_16;
    if (in != NULL) {
        sense_period(self, in, fixed);
    }
    for (unsigned j = 0; j < nj; ++j) {
        traj_sample(self, j, t_s, &self->mon.q_d_rad[j], &self->mon.qd_d_rad_s[j],
                    &self->mon.qdd_d_rad_s2[j]);
    }
    float u[APP_MAX_JOINTS] = {0.0f};
    /* Multi-rate (cfg.law_ticks = k): the law's fast part every period; its step at the periods
     * whose index is a multiple of k (t = 0, k T_s, 2k T_s, ...: the manual's discrete-time
     * controller at 4 ms on the 1 ms tick) and at the first period after app_init / app_reset /
     * app_clear_fault, whatever its index (so that a command exists); in between, its last
     * command is held (zero-order hold; the trajectory is still sampled every period). The clamp, the finite check and the fault gate below run every period on the held value,
     * so a fault stops the output at the next period, not at the next law step. */
    if (self->ctl->fast != NULL) {
        self->ctl->fast(self);
    }
    const uint32_t k = self->cfg.law_ticks;
    if (k <= 1u) { /* every period: nothing to hold */
        self->mon.law_step = 1u;
        if (self->ctl->step != NULL) {
            self->ctl->step(self, u);
        }
    } else if (self->cs.law_ran == 0u || cycle % k == 0u) {
        self->mon.law_step = 1u;
        if (self->ctl->step != NULL) {
            self->ctl->step(self, u);
        }
        self->cs.law_ran = 1u;
        for (unsigned j = 0; j < nj; ++j) {
            self->cs.u_law[j] = u[j];
        }
    } else {
        self->mon.law_step = 0u;
        for (unsigned j = 0; j < nj; ++j) {
            u[j] = self->cs.u_law[j];
        }
    }
    if (fixed) {
        /* Logging copies only, written after the law so that no fixed law can read them. */
        for (unsigned j = 0; j < nj; ++j) {
            const float g = self->cfg.servo[j].gear;
            self->mon.q_rad[j] = q16_16_to_f32(self->sense[j].th_q16_16) / g;
            self->mon.qd_rad_s[j] = q16_16_to_f32(self->sense[j].thd_q16_16) / g;
        }
    }
    for (unsigned j = 0; j < nj; ++j) {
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
        for (unsigned j = 0; j < nj; ++j) {
            u[j] = 0.0f;
        }
        out->flags = (uint8_t)WIRE_CMD_FLAG_BRAKE;
    }
    for (unsigned j = 0; j < nj; ++j) {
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
            out->n_joints = (uint8_t)(self != NULL ? app_joints(self) : APP_N_JOINTS);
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
