/* Controller sections of a scenario file -> app_config_t (ctl_scenario.h). The line level (reader,
 * syntax check, first error, escaping) is msgs/host/scenario_file.h, shared with host_sim. */
#include "firmware/port/linux/ctl_scenario.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/host/scenario_file.h"

typedef struct {
    app_config_t *cfg;
    ctl_scenario_port_t port; /* the port's keys (ctl_scenario.h), copied out by finish() */
    scenario_file_t file; /* the input, line syntax and first error (msgs/host/scenario_file.h) */
} ctx_t;

static void set_err(ctx_t *c, const char *section, const char *key, const char *expected,
                    const char *value)
{
    scenario_file_fail(&c->file, section, key, expected, value);
}

/* Number or A*pi/B forms. Returns 0 on success. */
static int parse_float(const char *v, float *out)
{
    const char *p = v;
    char *end = NULL;
    double a = 1.0;
    double b = 1.0;
    int has_pi = 0;
    while (*p == ' ') {
        ++p;
    }
    if (strncmp(p, "pi", 2) == 0 || strncmp(p, "-pi", 3) == 0) {
        if (*p == '-') {
            a = -1.0;
            ++p;
        }
        p += 2;
        has_pi = 1;
    } else {
        errno = 0;
        a = strtod(p, &end);
        if (end == p || errno != 0) {
            return -1;
        }
        p = end;
        if (*p == '*') {
            ++p;
            if (strncmp(p, "pi", 2) != 0) {
                return -1;
            }
            p += 2;
            has_pi = 1;
        }
    }
    if (has_pi && *p == '/') {
        ++p;
        errno = 0;
        b = strtod(p, &end);
        if (end == p || errno != 0 || !(fabs(b) > 0.0)) {
            return -1;
        }
        p = end;
    }
    while (*p == ' ') {
        ++p;
    }
    if (*p != '\0') {
        return -1;
    }
    const double x = (has_pi ? a * 3.14159265358979323846 / b : a);
    if (!isfinite(x) || fabs(x) > 3.0e38) {
        return -1;
    }
    *out = (float)x;
    return 0;
}

static int parse_long(const char *v, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    const long x = strtol(v, &end, 10);
    if (end == v || *end != '\0' || errno != 0 || x < lo || x > hi) {
        return -1;
    }
    *out = x;
    return 0;
}

static int parse_bool(const char *v, uint8_t *out)
{
    if (strcmp(v, "1") == 0 || strcmp(v, "true") == 0 || strcmp(v, "yes") == 0 ||
        strcmp(v, "on") == 0) {
        *out = 1u;
        return 0;
    }
    if (strcmp(v, "0") == 0 || strcmp(v, "false") == 0 || strcmp(v, "no") == 0 ||
        strcmp(v, "off") == 0) {
        *out = 0u;
        return 0;
    }
    return -1;
}

/* Float fields addressed by name. */
typedef struct {
    const char *key;
    size_t offset;
} fkey_t;

#define SK(name, field) {name, offsetof(app_servo_cfg_t, field)}
static const fkey_t servo_keys[] = {
    SK("k_tp", k_tp), SK("k_tv", k_tv), SK("k_ta", k_ta), SK("kp", kp),
    SK("tp_s", tp_s), SK("kv", kv), SK("tv_s", tv_s), SK("ka", ka),
    SK("ta_s", ta_s), SK("kf_rad_s", kf_rad_s), SK("km_rad_v_s", km_rad_v_s), SK("tm_s", tm_s),
    SK("gear", gear), SK("u_max_v", u_max),
};
#define EK(name, field) {name, offsetof(app_enc_cfg_t, field)}
static const fkey_t enc_keys[] = {
    EK("enc_offset_rad", offset_rad), EK("enc_gear", gear_enc), EK("incr_cpr", incr_cpr),
    EK("incr_gear", incr_gear), EK("vel_filter_rad_s", vel_filter_rad_s),
    EK("enc_xcheck_tol_rad", xcheck_tol_rad),
};
#define MK(name, field) {name, offsetof(app_motor_cfg_t, field)}
static const fkey_t motor_keys[] = {
    MK("r_a_ohm", r_a_ohm), MK("k_t_nm_a", k_t_nm_a), MK("g_v", g_v),
};
#define AK(name) {#name, offsetof(arm2_params_t, name)}
static const fkey_t arm_keys[] = {
    AK(a1_m), AK(a2_m), AK(l1_m), AK(l2_m), AK(m_l1_kg), AK(m_l2_kg),
    AK(i_l1_kgm2), AK(i_l2_kgm2), AK(k_r1), AK(k_r2), AK(m_m1_kg), AK(m_m2_kg),
    AK(i_m1_kgm2), AK(i_m2_kgm2), AK(m_load_kg), AK(g_m_s2),
};
#define TK(name, field) {name, offsetof(app_traj_cfg_t, field)}
static const fkey_t traj_keys[] = {
    TK("q_i_rad", q_i_rad), TK("q_f_rad", q_f_rad), TK("t0_s", t0_s), TK("tf_s", tf_s),
    TK("qd_c_rad_s", qd_c_rad_s),
};

/* 1: key found (set or error recorded), 0: not in the table. */
static int set_fkey(ctx_t *c, const fkey_t *tab, size_t n, void *base, const char *section,
                    const char *key, const char *value)
{
    for (size_t i = 0; i < n; ++i) {
        if (strcmp(tab[i].key, key) == 0) {
            float x;
            if (parse_float(value, &x) != 0) {
                set_err(c, section, key, "a number (or A*pi/B)", value);
            } else {
                memcpy((char *)base + tab[i].offset, &x, sizeof x);
            }
            return 1;
        }
    }
    return 0;
}

/* [controller.model] (model-based laws, app_mb_cfg_t): scalar keys, and per-joint diagonals
 * where "kp" sets both joints and "kp1"/"kp2" one of them (same for kd, lambda_1_s, fv_nm_s_rad). */
#define MBK(name, field) {name, offsetof(app_mb_cfg_t, field)}
static const fkey_t mb_keys[] = {
    MBK("rho_rad_s2", rho_rad_s2), MBK("eps", eps), MBK("p_lyap", p_lyap), MBK("k_pi", k_pi),
    MBK("kp1", kp[0]), MBK("kp2", kp[1]), MBK("kd1", kd[0]), MBK("kd2", kd[1]),
    MBK("lambda1_1_s", lambda_1_s[0]), MBK("lambda2_1_s", lambda_1_s[1]),
    MBK("fv1_nm_s_rad", fv_nm_s_rad[0]), MBK("fv2_nm_s_rad", fv_nm_s_rad[1]),
};
static const fkey_t mb_both_keys[] = {
    MBK("kp", kp), MBK("kd", kd), MBK("lambda_1_s", lambda_1_s), MBK("fv_nm_s_rad", fv_nm_s_rad),
};

static int model_key(ctx_t *c, const char *section, const char *key, const char *value)
{
    app_mb_cfg_t *mb = &c->cfg->mb;
    for (size_t i = 0; i < sizeof mb_both_keys / sizeof mb_both_keys[0]; ++i) {
        if (strcmp(mb_both_keys[i].key, key) == 0) {
            float x;
            if (parse_float(value, &x) != 0) {
                set_err(c, section, key, "a number (or A*pi/B)", value);
            } else {
                for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
                    memcpy((char *)mb + mb_both_keys[i].offset + j * sizeof x, &x, sizeof x);
                }
            }
            return 1;
        }
    }
    return set_fkey(c, mb_keys, sizeof mb_keys / sizeof mb_keys[0], mb, section, key, value);
}


/* [controller.interaction] (app_ix_cfg_t, 9.3/9.10), [controller.base] (app_base_cfg_t,
 * 11.16/11.18), [controller.current] (app_cur_cfg_t, 5.3). Keys = field names; the per-axis
 * impedance diagonals are md_x_kg/md_y_kg etc. (x_c, y_c), per-joint fv1/fv2. */
#define IXK(name, field) {name, offsetof(app_ix_cfg_t, field)}
static const fkey_t ix_keys[] = {
    IXK("plane_angle_rad", plane_angle_rad), IXK("p0_x_m", p0_m[0]), IXK("p0_y_m", p0_m[1]),
    IXK("path_len_m", path_len_m), IXK("path_tf_s", path_tf_s),
    IXK("path_vel_m_s", path_vel_m_s), IXK("path_t0_s", path_t0_s), IXK("y_off_m", y_off_m),
    IXK("md_x_kg", md_kg[0]), IXK("md_y_kg", md_kg[1]), IXK("kd_x_n_s_m", kd_n_s_m[0]),
    IXK("kd_y_n_s_m", kd_n_s_m[1]), IXK("kp_x_n_m", kp_n_m[0]), IXK("kp_y_n_m", kp_n_m[1]),
    IXK("kp_nu_1_s", kp_nu_1_s), IXK("ki_nu_1_s2", ki_nu_1_s2),
    IXK("kd_lambda_1_s", kd_lambda_1_s), IXK("kp_lambda_1_s2", kp_lambda_1_s2),
    IXK("f_d_n", f_d_n), IXK("k_env_hat_n_m", k_env_hat_n_m),
    IXK("fv1_nm_s_rad", fv_nm_s_rad[0]), IXK("fv2_nm_s_rad", fv_nm_s_rad[1]),
    IXK("force_lsb_n", force_lsb_n),
};
#define BK(name, field) {name, offsetof(app_base_cfg_t, field)}
static const fkey_t base_keys[] = {
    BK("r_m", r_m), BK("d_m", d_m), BK("x0_m", pose0[0]), BK("y0_m", pose0[1]),
    BK("theta0_rad", pose0[2]), BK("k1", k1), BK("k2", k2), BK("k3", k3),
};
#define CK(name, field) {name, offsetof(app_cur_cfg_t, field)}
static const fkey_t cur_keys[] = {
    CK("k_ci_1_s", k_ci_1_s), CK("t_ci_s", t_ci_s), CK("k_i_v_a", k_i_v_a), CK("ts_s", ts_s),
    CK("v_step_v", v_step_v), CK("t_step_s", t_step_s), CK("i_lsb_a", i_lsb_a),
};

static int base_key(ctx_t *c, const char *section, const char *key, const char *value)
{
    app_base_cfg_t *b = &c->cfg->base;
    long x;
    float t;
    if (strcmp(key, "counts_per_rev") == 0) {
        if (parse_long(value, 1, 1L << 30, &x) != 0) {
            set_err(c, section, key, "an integer in 1..2^30", value);
        } else {
            b->counts_per_rev = (uint32_t)x;
        }
        return 1;
    }
    if (strcmp(key, "odometry") == 0) {
        if (strcmp(value, "euler") == 0) {
            b->odom_method = (uint8_t)odom_method_euler;
        } else if (strcmp(value, "rk2") == 0) {
            b->odom_method = (uint8_t)odom_method_rk2;
        } else if (strcmp(value, "exact") == 0) {
            b->odom_method = (uint8_t)odom_method_exact;
        } else {
            set_err(c, section, key, "euler|rk2|exact", value);
        }
        return 1;
    }
    if (strcmp(key, "ts_s") == 0) {
        /* A whole number of 1 ms ticks, 1..1000. */
        const double ticks = (parse_float(value, &t) == 0) ? (double)t / (double)APP_TS_S : -1.0;
        if (!(ticks > 0.5 && ticks < 1000.5) || fabs(ticks - floor(ticks + 0.5)) > 1e-3) {
            set_err(c, section, key, "a multiple of 0.001 s in [0.001, 1]", value);
        } else {
            b->ts_ticks = (uint32_t)floor(ticks + 0.5);
        }
        return 1;
    }
    return set_fkey(c, base_keys, sizeof base_keys / sizeof base_keys[0], b, section, key, value);
}


static int traj_key(ctx_t *c, app_traj_cfg_t *t, const char *section, const char *key,
                    const char *value)
{
    if (strcmp(key, "kind") == 0) {
        if (strcmp(value, "hold") == 0) {
            t->kind = app_traj_hold;
        } else if (strcmp(value, "step") == 0) {
            t->kind = app_traj_step;
        } else if (strcmp(value, "trapezoid") == 0) {
            t->kind = app_traj_trapezoid;
        } else {
            set_err(c, section, key, "hold|step|trapezoid", value);
        }
        return 1;
    }
    return set_fkey(c, traj_keys, sizeof traj_keys / sizeof traj_keys[0], t, section, key, value);
}

static int joint_key(ctx_t *c, unsigned j, const char *section, const char *key,
                     const char *value)
{
    app_config_t *cfg = c->cfg;
    app_enc_cfg_t *e = &cfg->enc[j];
    long x;
    if (set_fkey(c, servo_keys, sizeof servo_keys / sizeof servo_keys[0], &cfg->servo[j],
                 section, key, value) ||
        set_fkey(c, enc_keys, sizeof enc_keys / sizeof enc_keys[0], e, section, key, value) ||
        set_fkey(c, motor_keys, sizeof motor_keys / sizeof motor_keys[0], &cfg->motor[j], section,
                 key, value)) {
        return 1;
    }
    if (strcmp(key, "enc_bits") == 0) {
        if (parse_long(value, 1, 16, &x) != 0) {
            set_err(c, section, key, "an integer in 1..16", value);
        } else {
            e->bits = (uint8_t)x;
        }
        return 1;
    }
    if (strcmp(key, "enc_dir") == 0 || strcmp(key, "incr_dir") == 0) {
        if (parse_long(value, -1, 1, &x) != 0 || x == 0) {
            set_err(c, section, key, "+1 or -1", value);
        } else if (key[0] == 'e') {
            e->dir = (int8_t)x;
        } else {
            e->incr_dir = (int8_t)x;
        }
        return 1;
    }
    if (strcmp(key, "enc_max_jump_counts") == 0) {
        if (parse_long(value, 1, 32767, &x) != 0) {
            set_err(c, section, key, "an integer in 1..32767", value);
        } else {
            e->max_jump_counts = (uint32_t)x;
        }
        return 1;
    }
    if (strcmp(key, "vel_source") == 0) {
        if (strcmp(value, "absolute") == 0) {
            e->vel_source = app_vel_absolute;
        } else if (strcmp(value, "incremental") == 0) {
            e->vel_source = app_vel_incremental;
        } else {
            set_err(c, section, key, "absolute|incremental", value);
        }
        return 1;
    }
    if (strcmp(key, "enc_xcheck") == 0) { /* absolute vs incremental cross-check (app.h) */
        if (strcmp(value, "auto") == 0) {
            e->xcheck = app_xcheck_auto;
        } else if (strcmp(value, "on") == 0) {
            e->xcheck = app_xcheck_on;
        } else if (strcmp(value, "off") == 0) {
            e->xcheck = app_xcheck_off;
        } else {
            set_err(c, section, key, "auto|on|off", value);
        }
        return 1;
    }
    if (strcmp(key, "enc_xcheck_periods") == 0) {
        if (parse_long(value, 0, 1000, &x) != 0) {
            set_err(c, section, key, "an integer in 0..1000 (0: default 3)", value);
        } else {
            e->xcheck_periods = (uint32_t)x;
        }
        return 1;
    }
    return 0;
}

static int joint_index(const char *section, const char *prefix, unsigned *j)
{
    const size_t n = strlen(prefix);
    if (strncmp(section, prefix, n) != 0) {
        return 0;
    }
    if (strcmp(section + n, "1") == 0) {
        *j = 0u;
        return 1;
    }
    if (strcmp(section + n, "2") == 0) {
        *j = 1u;
        return 1;
    }
    return -1;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    ctx_t *c = user;
    app_config_t *cfg = c->cfg;
    const int was_error = c->file.failed;
    unsigned j = 0u;
    int jr;
    if (strcmp(section, "controller") == 0) {
        if (strcmp(key, "kind") == 0) {
            int found = 0;
            for (unsigned k = 0; k < (unsigned)app_ctl_count; ++k) {
                if (strcmp(value, app_ctl_name((app_ctl_kind_t)k)) == 0) {
                    cfg->ctl = (app_ctl_kind_t)k;
                    found = 1;
                }
            }
            if (!found) {
                set_err(c, section, key,
                        "zero|joint_pos_pi|joint_pos_vel|joint_pos_vel_acc|ct_ff|pd_gravity|"
                        "inverse_dynamics|robust|adaptive|...",
                        value);
            }
        } else if (strcmp(key, "arithmetic") == 0) {
            if (strcmp(value, "float") == 0) {
                cfg->arith = app_arith_f32;
            } else if (strcmp(value, "q16_16") == 0) {
                cfg->arith = app_arith_q16_16;
            } else {
                set_err(c, section, key, "float|q16_16", value);
            }
        } else if (strcmp(key, "ff_decentralized") == 0) {
            if (parse_bool(value, &cfg->ff_decentralized) != 0) {
                set_err(c, section, key, "a boolean (0|1|true|false)", value);
            }
        } else if (strcmp(key, "joints") == 0) {
            if (strcmp(value, "1") == 0) {
                cfg->joint_mask = 1u;
            } else if (strcmp(value, "2") == 0) {
                cfg->joint_mask = 2u;
            } else if (strcmp(value, "1,2") == 0 || strcmp(value, "both") == 0) {
                cfg->joint_mask = 3u;
            } else if (strcmp(value, "none") == 0) {
                cfg->joint_mask = 0u;
            } else {
                set_err(c, section, key, "1|2|1,2|both|none", value);
            }
        } else if (strcmp(key, "watchdog_periods") == 0) { /* the port's watchdog (main.c) */
            long n;
            if (parse_long(value, 1, 10000, &n) != 0) {
                set_err(c, section, key, "an integer in 1..10000 (periods)", value);
            } else {
                c->port.watchdog_periods = (unsigned)n;
            }
        } else {
            set_err(c, section, key,
                    "one of kind, arithmetic, ff_decentralized, joints, watchdog_periods", key);
        }
    } else if ((jr = joint_index(section, "controller.joint", &j)) != 0) {
        if (jr < 0) {
            set_err(c, section, "(section)", "controller.joint1 or controller.joint2", section);
        } else if (!joint_key(c, j, section, key, value)) {
            set_err(c, section, key, "a servo, encoder or motor key (docs/scenario-format.md)",
                    key);
        }
    } else if (strcmp(section, "controller.arm") == 0) {
        if (!set_fkey(c, arm_keys, sizeof arm_keys / sizeof arm_keys[0], &cfg->arm, section, key,
                      value)) {
            set_err(c, section, key, "an arm2_params_t field (docs/scenario-format.md)", key);
        }
    } else if (strcmp(section, "controller.interaction") == 0) {
        if (!set_fkey(c, ix_keys, sizeof ix_keys / sizeof ix_keys[0], &cfg->ix, section, key,
                      value)) {
            set_err(c, section, key, "an interaction-law key (docs/scenario-format.md)", key);
        }
    } else if (strcmp(section, "controller.base") == 0) {
        if (!base_key(c, section, key, value)) {
            set_err(c, section, key, "a base-regulator key (docs/scenario-format.md)", key);
        }
    } else if (strcmp(section, "controller.current") == 0) {
        if (!set_fkey(c, cur_keys, sizeof cur_keys / sizeof cur_keys[0], &cfg->cur, section, key,
                      value)) {
            set_err(c, section, key, "a current-loop key (docs/scenario-format.md)", key);
        }
    } else if (strcmp(section, "controller.model") == 0) {
        if (!model_key(c, section, key, value)) {
            set_err(c, section, key, "a model-based law key (docs/scenario-format.md)", key);
        }
    } else if (strcmp(section, "trajectory") == 0) {
        /* Defaults for both joints: applied to both now; a later [trajectory.jointN] overrides. */
        for (unsigned k = 0; k < APP_N_JOINTS; ++k) {
            if (!traj_key(c, &cfg->traj[k], section, key, value)) {
                set_err(c, section, key, "kind, q_i_rad, q_f_rad, t0_s, tf_s or qd_c_rad_s", key);
                break;
            }
        }
    } else if ((jr = joint_index(section, "trajectory.joint", &j)) != 0) {
        if (jr < 0) {
            set_err(c, section, "(section)", "trajectory.joint1 or trajectory.joint2", section);
        } else if (!traj_key(c, &cfg->traj[j], section, key, value)) {
            set_err(c, section, key, "kind, q_i_rad, q_f_rad, t0_s, tf_s or qd_c_rad_s", key);
        }
    } else if (strcmp(section, LINK_FAULTS_SECTION) == 0) { /* both processes' (link_faults.h) */
        char fexp[300];
        const int fr = link_faults_key(&c->port.faults, key, value, fexp, sizeof fexp);
        if (fr != LINK_FAULTS_OK) {
            set_err(c, section, key, fexp, fr == LINK_FAULTS_UNKNOWN_KEY ? key : value);
        }
    } else if (strncmp(section, "controller.", 11) == 0 ||
               strncmp(section, "trajectory.", 11) == 0) {
        set_err(c, section, "(section)", "a known controller/trajectory section", section);
    }
    /* Other sections: the plant's. Returning 0 makes ini_parse report this line. */
    return (c->file.failed && !was_error) ? 0 : 1;
}

const char *ctl_scenario_app_status_name(app_status_t st)
{
    switch (st) {
    case app_ok: return "ok";
    case app_err_null: return "null";
    case app_err_kind: return "controller kind not implemented";
    case app_err_gain: return "gain or time constant out of range";
    case app_err_traj: return "trajectory infeasible or out of range";
    case app_err_encoder: return "encoder config out of range";
    case app_err_model: return "arm/motor model rejected";
    case app_err_arith: return "arithmetic not available for this controller";
    default: return "?";
    }
}

static ctl_scenario_status_t finish(ctx_t *c, int rc, const char *name, app_config_t *cfg,
                                    char *err, size_t err_len)
{
    if (rc < 0) {
        if (err != NULL && err_len > 0u) {
            snprintf(err, err_len, "%s: cannot open or read the file", name);
        }
        return ctl_scenario_err_open;
    }
    if (c->file.failed || rc > 0) {
        if (err != NULL && err_len > 0u) {
            if (c->file.failed) {
                snprintf(err, err_len, "%s:%d: %s", name, c->file.err_line, c->file.msg);
            } else { /* a line scenario_file_reader accepted but inih did not (not expected) */
                snprintf(err, err_len, "%s:%d: INI syntax error", name, rc);
            }
        }
        return ctl_scenario_err_syntax;
    }
    app_t *scratch = calloc(1u, sizeof *scratch);
    if (scratch == NULL) {
        return ctl_scenario_err_open;
    }
    const app_status_t st = app_init(scratch, cfg);
    free(scratch);
    if (st != app_ok) {
        if (err != NULL && err_len > 0u) {
            snprintf(err, err_len, "%s: [controller]: configuration rejected by app_init: %s",
                     name, ctl_scenario_app_status_name(st));
        }
        return ctl_scenario_err_config;
    }
    return ctl_scenario_ok;
}

ctl_scenario_status_t ctl_scenario_load_port(const char *path, app_config_t *cfg,
                                             ctl_scenario_port_t *port, char *err, size_t err_len)
{
    ctx_t c;
    memset(&c, 0, sizeof c);
    app_config_default(cfg);
    c.cfg = cfg;
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        if (port != NULL) {
            *port = c.port;
        }
        return finish(&c, -1, path, cfg, err, err_len);
    }
    scenario_file_init_file(&c.file, f);
    int rc = ini_parse_stream(scenario_file_reader, &c.file, handler, &c);
    if (ferror(f)) {
        rc = -1;
    }
    (void)fclose(f);
    if (port != NULL) {
        *port = c.port;
    }
    return finish(&c, rc, path, cfg, err, err_len);
}

ctl_scenario_status_t ctl_scenario_load(const char *path, app_config_t *cfg, char *err,
                                        size_t err_len)
{
    return ctl_scenario_load_port(path, cfg, NULL, err, err_len);
}

ctl_scenario_status_t ctl_scenario_load_string_port(const char *text, const char *name,
                                                    app_config_t *cfg, ctl_scenario_port_t *port,
                                                    char *err, size_t err_len)
{
    ctx_t c;
    memset(&c, 0, sizeof c);
    app_config_default(cfg);
    c.cfg = cfg;
    scenario_file_init_string(&c.file, text);
    const int rc = ini_parse_stream(scenario_file_reader, &c.file, handler, &c);
    if (port != NULL) {
        *port = c.port;
    }
    return finish(&c, rc, name, cfg, err, err_len);
}

ctl_scenario_status_t ctl_scenario_load_string(const char *text, const char *name,
                                               app_config_t *cfg, char *err, size_t err_len)
{
    return ctl_scenario_load_string_port(text, name, cfg, NULL, err, err_len);
}
