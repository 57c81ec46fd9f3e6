/* Controller sections of a scenario file -> app_config_t (ctl_scenario.h), driven by const
 * tables: sections[] and the keys (a new key is one row): the shared keys here (entries[],
 * traj_entries[]), each law family's own section in the law's file (firmware/app/app_keys.h).
 * The line level (reader, syntax check, first error, escaping) and the number grammar are
 * msgs/host/scenario_file.h, shared with host_sim. */
#include "firmware/port/host/ctl_scenario.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/app/app_keys.h"
#include "firmware/port/host/ctl_plan.h"
#include "msgs/host/scenario_file.h"

typedef struct {
    app_config_t *cfg;
    ctl_scenario_port_t port; /* the port's keys (ctl_scenario.h), copied out by finish() */
    scenario_file_t file; /* the input, line syntax and first error (msgs/host/scenario_file.h) */
    const char *name;     /* the scenario's path: [plan] file is relative to its directory */
    char plan[1024];      /* [plan] file, resolved ("" none), read by finish() after the lines */
    unsigned joint_sections; /* bit j: a [controller.joint<j+1>] or [trajectory.joint<j+1>] key */
    char joint_section[40];  /* the first such section of the highest joint, for the error */
} ctx_t;

/* The controller's sections. A group names the keys of entries[] a section takes; joints says
 * which joints' fields a per-joint key sets (bit 0: joint 1): [trajectory] sets both, a later
 * [trajectory.jointN] overrides one. unknown_key: the `expected` text for a key not in the group
 * (NULL: "one of" the group's keys). */
typedef struct {
    const char *name;
    const char *group;
    unsigned joints;
    const char *unknown_key;
} section_t;

static const section_t sections[] = {
    {"controller", "controller", 1u, NULL},
    {"controller.joint1", "controller.joint", 1u,
     "a servo, encoder or motor key (docs/scenario-format.md)"},
    {"controller.joint2", "controller.joint", 2u,
     "a servo, encoder or motor key (docs/scenario-format.md)"},
    {"controller.joint3", "controller.joint", 4u,
     "a servo, encoder or motor key (docs/scenario-format.md)"},
    {"controller.joint4", "controller.joint", 8u,
     "a servo, encoder or motor key (docs/scenario-format.md)"},
    {"controller.arm", "controller.arm", 1u, "an arm2_params_t field (docs/scenario-format.md)"},
    {"trajectory", "trajectory", 15u, NULL},
    {"trajectory.joint1", "trajectory", 1u, NULL},
    {"trajectory.joint2", "trajectory", 2u, NULL},
    {"trajectory.joint3", "trajectory", 4u, NULL},
    {"trajectory.joint4", "trajectory", 8u, NULL},
};

typedef app_key_type_t vtype_t;
typedef app_key_t entry_t;
#define FIELD APP_KEY_FIELD
#define STRIDE APP_KEY_STRIDE
#define F APP_KEY_F
#define FJ APP_KEY_FJ
#define F2 APP_KEY_F2
#define IJ APP_KEY_IJ
#define EJ APP_KEY_EJ
#define E APP_KEY_E

static const char *const arith_names[] = {"float", "q16_16", NULL};
static const long arith_values[] = {app_arith_f32, app_arith_q16_16};
static const char *const bool_names[] = {"1", "true", "yes", "on", "0", "false", "no", "off",
                                         NULL};
static const long bool_values[] = {1, 1, 1, 1, 0, 0, 0, 0};
static const char *const joints_names[] = {"1", "2", "1,2", "both", "none", "1,2,3", "1,2,3,4",
                                           NULL};
static const long joints_values[] = {1, 2, 3, 3, 0, 7, 15};
static const char *const vel_names[] = {"absolute", "incremental", NULL};
static const long vel_values[] = {app_vel_absolute, app_vel_incremental};
static const char *const xcheck_names[] = {"auto", "on", "off", NULL};
static const long xcheck_values[] = {app_xcheck_auto, app_xcheck_on, app_xcheck_off};
static const char *const traj_names[] = {"hold",   "step",   "trapezoid", "quintic", "cosine",
                                         "via",    "spline", "lspb",      NULL};
static const long traj_values[] = {app_traj_hold,    app_traj_step,  app_traj_trapezoid,
                                   app_traj_quintic, app_traj_cosine, app_traj_via,
                                   app_traj_spline,  app_traj_lspb};

#define C "controller"
#define J "controller.joint"
#define A "controller.arm"
#define T "trajectory"
static const entry_t entries[] = {
    /* kind: app_ctl_name's */
    {C, "kind", app_key_enum, 0, FIELD(ctl), 0u, 0, 0, 0, NULL, NULL, NULL, "ctl", NULL},
    E(C, "arithmetic", arith, arith_names, arith_values),
    E(C, "ff_decentralized", ff_decentralized, bool_names, bool_values),
    E(C, "joints", joint_mask, joints_names, joints_values),
    /* joints driven and on the wire (app_config_t.n_joints; the law must drive that many) */
    {C, "n_joints", app_key_int, 0, FIELD(n_joints), 0u, 0, 1, APP_MAX_JOINTS,
     "(the two-joint laws: 2)", NULL, NULL, "n_joints", NULL},
    /* the law every law_ticks periods (app_config_t.law_ticks: multi-rate, its command held) */
    {C, "law_ticks", app_key_int, 0, FIELD(law_ticks), 0u, 0, 1, APP_MAX_LAW_TICKS,
     "(periods of the 1 ms tick)", NULL, NULL, "law_ticks", NULL},
    {C, "watchdog_periods", app_key_int, 1, offsetof(ctl_scenario_port_t, watchdog_periods),
     sizeof(unsigned), 0u, 0, 1, 10000, "(periods)", NULL, NULL, "watchdog_periods", NULL},
    /* the port's watchdog */
    /* [controller.jointN]: servo (Sect. 8.3), encoder decoding, motor data */
    FJ(J, "k_tp", servo, k_tp), FJ(J, "k_tv", servo, k_tv), FJ(J, "k_ta", servo, k_ta),
    FJ(J, "kp", servo, kp), FJ(J, "tp_s", servo, tp_s), FJ(J, "kv", servo, kv),
    FJ(J, "tv_s", servo, tv_s), FJ(J, "ka", servo, ka), FJ(J, "ta_s", servo, ta_s),
    FJ(J, "kf_rad_s", servo, kf_rad_s), FJ(J, "km_rad_v_s", servo, km_rad_v_s),
    FJ(J, "tm_s", servo, tm_s), FJ(J, "gear", servo, gear), FJ(J, "u_max_v", servo, u_max),
    FJ(J, "enc_offset_rad", enc, offset_rad), FJ(J, "enc_gear", enc, gear_enc),
    FJ(J, "incr_cpr", enc, incr_cpr), FJ(J, "incr_gear", enc, incr_gear),
    FJ(J, "vel_filter_rad_s", enc, vel_filter_rad_s),
    FJ(J, "enc_xcheck_tol_rad", enc, xcheck_tol_rad),
    FJ(J, "r_a_ohm", motor, r_a_ohm), FJ(J, "k_t_nm_a", motor, k_t_nm_a),
    FJ(J, "g_v", motor, g_v),
    IJ(J, "enc_bits", enc, bits, 1, 16, NULL),
    {J, "enc_dir", app_key_sign, 0, FIELD(enc[0].dir), STRIDE(enc), 0, 0, 0, NULL, NULL, NULL, "enc",
     ".dir"},
    {J, "incr_dir", app_key_sign, 0, FIELD(enc[0].incr_dir), STRIDE(enc), 0, 0, 0, NULL, NULL, NULL, "enc",
     ".incr_dir"},
    IJ(J, "enc_max_jump_counts", enc, max_jump_counts, 1, 32767, NULL),
    EJ(J, "vel_source", enc, vel_source, vel_names, vel_values),
    EJ(J, "enc_xcheck", enc, xcheck, xcheck_names, xcheck_values), /* app.h app_xcheck_t */
    IJ(J, "enc_xcheck_periods", enc, xcheck_periods, 0, 1000, "(0: default 3)"),
    /* [controller.arm]: arm2_params_t */
    F(A, "a1_m", arm.a1_m), F(A, "a2_m", arm.a2_m), F(A, "l1_m", arm.l1_m),
    F(A, "l2_m", arm.l2_m), F(A, "m_l1_kg", arm.m_l1_kg), F(A, "m_l2_kg", arm.m_l2_kg),
    F(A, "i_l1_kgm2", arm.i_l1_kgm2), F(A, "i_l2_kgm2", arm.i_l2_kgm2), F(A, "k_r1", arm.k_r1),
    F(A, "k_r2", arm.k_r2), F(A, "m_m1_kg", arm.m_m1_kg), F(A, "m_m2_kg", arm.m_m2_kg),
    F(A, "i_m1_kgm2", arm.i_m1_kgm2), F(A, "i_m2_kgm2", arm.i_m2_kgm2),
    F(A, "m_load_kg", arm.m_load_kg), F(A, "g_m_s2", arm.g_m_s2),
};
static const entry_t traj_entries[] = {
    /* [trajectory], [trajectory.jointN] (app_traj_cfg_t) */
    EJ(T, "kind", traj, kind, traj_names, traj_values), FJ(T, "q_i_rad", traj, q_i_rad),
    FJ(T, "q_f_rad", traj, q_f_rad), FJ(T, "t0_s", traj, t0_s), FJ(T, "tf_s", traj, tf_s),
    FJ(T, "qd_c_rad_s", traj, qd_c_rad_s),
    /* the points of via, spline, lspb: point K's time (from t0_s) and position, K = 1..8 */
    IJ(T, "points", traj, n_pts, 2, APP_TRAJ_MAX_POINTS, "(via, spline, lspb)"),
    FJ(T, "blend_s", traj, blend_s),
    FJ(T, "t_pt1_s", traj, t_pts_s[0]), FJ(T, "q_pt1_rad", traj, q_pts_rad[0]),
    FJ(T, "t_pt2_s", traj, t_pts_s[1]), FJ(T, "q_pt2_rad", traj, q_pts_rad[1]),
    FJ(T, "t_pt3_s", traj, t_pts_s[2]), FJ(T, "q_pt3_rad", traj, q_pts_rad[2]),
    FJ(T, "t_pt4_s", traj, t_pts_s[3]), FJ(T, "q_pt4_rad", traj, q_pts_rad[3]),
    FJ(T, "t_pt5_s", traj, t_pts_s[4]), FJ(T, "q_pt5_rad", traj, q_pts_rad[4]),
    FJ(T, "t_pt6_s", traj, t_pts_s[5]), FJ(T, "q_pt6_rad", traj, q_pts_rad[5]),
    FJ(T, "t_pt7_s", traj, t_pts_s[6]), FJ(T, "q_pt7_rad", traj, q_pts_rad[6]),
    FJ(T, "t_pt8_s", traj, t_pts_s[7]), FJ(T, "q_pt8_rad", traj, q_pts_rad[7]),
};
#if APP_TRAJ_MAX_POINTS != 8
#error "ctl_scenario.c: one t_ptK_s / q_ptK_rad pair per point, K = 1..APP_TRAJ_MAX_POINTS"
#endif
#undef C
#undef J
#undef A
#undef T
#define N_SECTIONS (sizeof sections / sizeof sections[0])

/* Every key, in this order: the shared ones above, then each linked law family's own section,
 * declared by the law (app_families.h KEYS(...), app_keys.h: the table in ctl_<family>.c), then the
 * trajectory. */
static const app_key_table_t head_keys = {NULL, NULL, NULL, entries,
                                          sizeof entries / sizeof entries[0]};
static const app_key_table_t traj_keys = {NULL, NULL, NULL, traj_entries,
                                          sizeof traj_entries / sizeof traj_entries[0]};
#define FAM_TABLE_(table) &(table),
#define FAM_TABLES_(F) \
    APP_IF(APP_LAWS_##F, APP_FAMILY_##F(APP_FAM_NO3_, APP_FAM_NO2_, APP_FAM_NO2_, FAM_TABLE_))
static const app_key_table_t *const key_tables[] = {
    &head_keys,
    APP_FAMILIES(FAM_TABLES_)
    &traj_keys,
};
#define N_TABLES (sizeof key_tables / sizeof key_tables[0])

static size_t n_entries(void)
{
    size_t n = 0u;
    for (size_t t = 0u; t < N_TABLES; ++t) {
        n += key_tables[t]->n;
    }
    return n;
}

/* Key i of all the tables in order, NULL beyond the last; *table (if not NULL): its table. */
static const entry_t *entry_in(size_t i, const app_key_table_t **table)
{
    for (size_t t = 0u; t < N_TABLES; ++t) {
        if (i < key_tables[t]->n) {
            if (table != NULL) {
                *table = key_tables[t];
            }
            return &key_tables[t]->keys[i];
        }
        i -= key_tables[t]->n;
    }
    return NULL;
}
#define entry_at(i) entry_in((i), NULL)
#define N_ENTRIES n_entries()

/* Bytes of the `expected` texts built here: below scenario_file_fail's room (its header). */
#define EXPECTED_LEN 260

static void set_err(ctx_t *c, const char *section, const char *key, const char *expected,
                    const char *value)
{
    scenario_file_fail(&c->file, section, key, expected, value);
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

/* A float key: the scenario number grammar, then the float range. 0 and *out, or -1 with the
 * reason in *why. */
static int parse_f32(const char *v, float *out, const char **why)
{
    double x = 0.0;
    const scenario_number_status_t st = scenario_number_parse(v, &x);
    if (st != scenario_number_ok) {
        *why = scenario_number_why(st);
        return -1;
    }
    if (fabs(x) > 3.0e38) {
        *why = "beyond the range of a float";
        return -1;
    }
    *out = (float)x;
    return 0;
}

/* The i-th name of an enum entry (NULL past the last) and its value. */
static const char *enum_name(const entry_t *e, unsigned i, long *value)
{
    if (e->names == NULL) {
        *value = (long)i;
        return i < (unsigned)app_ctl_count ? app_ctl_name((app_ctl_kind_t)i) : NULL;
    }
    const char *name = e->names[i];
    *value = (name != NULL && e->values != NULL) ? e->values[i] : (long)i; /* values has one entry
                                                                           per name, no sentinel */
    return name;
}

/* Appends "SEP ITEM" (no separator before the first) to dst, cut to n bytes. */
static void join(char *dst, size_t n, const char *sep, const char *item)
{
    const size_t used = strlen(dst);
    (void)snprintf(dst + used, n - used, "%s%s", used > 0u ? sep : "", item);
}

/* store_int writes 1, 2 or 4 bytes: the enum and unsigned fields of entries[] are 4 bytes here. */
typedef char ctl_scenario_field_sizes_ok[(sizeof(app_ctl_kind_t) == 4u && sizeof(app_arith_t) == 4u &&
                                          sizeof(app_vel_source_t) == 4u &&
                                          sizeof(app_xcheck_t) == 4u &&
                                          sizeof(app_traj_kind_t) == 4u && sizeof(unsigned) == 4u)
                                             ? 1
                                             : -1];

/* Stores v in the integer (or enum) field of size bytes at p; two's complement, as int8_t. */
static void store_int(void *p, size_t size, long v)
{
    if (size == 1u) {
        const uint8_t u = (uint8_t)((unsigned long)v & 0xffu);
        memcpy(p, &u, 1u);
    } else if (size == 2u) {
        const uint16_t u = (uint16_t)((unsigned long)v & 0xffffu);
        memcpy(p, &u, 2u);
    } else {
        const uint32_t u = (uint32_t)((unsigned long)v & 0xffffffffu);
        memcpy(p, &u, 4u);
    }
}

/* Parses value for entry e into *bits (size bytes, the field's representation). 0, or -1 with
 * the error recorded. */
static int parse_value(ctx_t *c, const entry_t *e, const char *section, const char *key,
                       const char *value, unsigned char *bits)
{
    char expected[EXPECTED_LEN] = "";
    const char *why = NULL;
    long x = 0;
    float f = 0.0f;
    switch (e->type) {
    case app_key_f32:
        if (parse_f32(value, &f, &why) == 0) {
            memcpy(bits, &f, sizeof f);
            return 0;
        }
        scenario_file_fail_why(&c->file, section, key, "a number (or A*pi/B)", value, why);
        return -1;
    case app_key_int:
        if (parse_long(value, e->lo, e->hi, &x) == 0) {
            store_int(bits, e->size, x);
            return 0;
        }
        (void)snprintf(expected, sizeof expected, "an integer in %ld..%ld%s%s", e->lo, e->hi,
                       e->note != NULL ? " " : "", e->note != NULL ? e->note : "");
        break;
    case app_key_sign:
        if (parse_long(value, -1, 1, &x) == 0 && x != 0) {
            store_int(bits, e->size, x);
            return 0;
        }
        (void)snprintf(expected, sizeof expected, "+1 or -1");
        break;
    case app_key_enum: {
        const char *name;
        for (unsigned i = 0u; (name = enum_name(e, i, &x)) != NULL; ++i) {
            if (strcmp(value, name) == 0) {
                store_int(bits, e->size, x);
                return 0;
            }
            join(expected, sizeof expected, "|", name);
        }
        break;
    }
    case app_key_ticks:
    default: {
        /* A whole number of 1 ms ticks, 1..1000; the float of the key, as every float key. */
        const double ticks = parse_f32(value, &f, &why) == 0 ? (double)f / (double)APP_TS_S : -1.0;
        if (ticks > 0.5 && ticks < 1000.5 && fabs(ticks - floor(ticks + 0.5)) <= 1e-3) {
            store_int(bits, e->size, (long)floor(ticks + 0.5));
            return 0;
        }
        scenario_file_fail_why(&c->file, section, key, "a multiple of 0.001 s in [0.001, 1]",
                               value, why);
        return -1;
    }
    }
    set_err(c, section, key, expected, value);
    return -1;
}

/* Sets entry e's fields of the joints the section (or the entry) selects. */
static void set_entry(ctx_t *c, const entry_t *e, const section_t *sec, const char *section,
                      const char *key, const char *value)
{
    unsigned char bits[sizeof(double)];
    const unsigned joints = e->both ? 3u : e->stride > 0u ? sec->joints : 1u;
    const size_t size = e->type == app_key_f32 ? sizeof(float) : e->size;
    char *base = e->port ? (char *)&c->port : (char *)c->cfg;
    if (parse_value(c, e, section, key, value, bits) != 0) {
        return;
    }
    if (e->stride > 0u && !e->both && sec->joints != 0u && (sec->joints & (sec->joints - 1u)) == 0u &&
        sec->joints > c->joint_sections) { /* one joint's section: checked against n_joints */
        c->joint_sections |= sec->joints;
        (void)snprintf(c->joint_section, sizeof c->joint_section, "%s", section);
    }
    for (unsigned j = 0u; j < APP_MAX_JOINTS; ++j) {
        if (joints & (1u << j)) {
            memcpy(base + e->offset + j * e->stride, bits, size);
        }
    }
}

static void unknown_key(ctx_t *c, const section_t *sec, const char *section, const char *key)
{
    char expected[EXPECTED_LEN] = "";
    if (sec->unknown_key != NULL) {
        set_err(c, section, key, sec->unknown_key, key);
        return;
    }
    for (size_t i = 0u; i < N_ENTRIES; ++i) {
        if (strcmp(entry_at(i)->group, sec->group) == 0) {
            join(expected, sizeof expected, ", ", entry_at(i)->key);
        }
    }
    {
        char one_of[EXPECTED_LEN + 8];
        (void)snprintf(one_of, sizeof one_of, "one of %s", expected);
        set_err(c, section, key, one_of, key);
    }
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    ctx_t *c = user;
    const int was_error = c->file.failed;
    const section_t *sec = NULL;
    for (size_t i = 0u; i < N_SECTIONS && sec == NULL; ++i) {
        if (strcmp(sections[i].name, section) == 0) {
            sec = &sections[i];
        }
    }
    section_t fam; /* a law family's own section (its key table's) */
    for (size_t t = 0u; t < N_TABLES && sec == NULL; ++t) {
        if (key_tables[t]->section != NULL && strcmp(key_tables[t]->section, section) == 0) {
            fam = (section_t){key_tables[t]->section, key_tables[t]->section, 1u,
                              key_tables[t]->unknown_key};
            sec = &fam;
        }
    }
    if (sec != NULL) {
        const entry_t *e = NULL;
        for (size_t i = 0u; i < N_ENTRIES && e == NULL; ++i) {
            const entry_t *k = entry_at(i);
            if (strcmp(k->group, sec->group) == 0 && strcmp(k->key, key) == 0) {
                e = k;
            }
        }
        if (e != NULL) {
            set_entry(c, e, sec, section, key, value);
        } else {
            unknown_key(c, sec, section, key);
        }
    } else if (strcmp(section, LINK_FAULTS_SECTION) == 0) { /* both processes' (link_faults.h) */
        char fexp[300];
        const int fr = link_faults_key(&c->port.faults, key, value, fexp, sizeof fexp);
        if (fr != LINK_FAULTS_OK) {
            set_err(c, section, key, fexp, fr == LINK_FAULTS_UNKNOWN_KEY ? key : value);
        }
    } else if (strcmp(section, "plan") == 0) {
        /* file: the controller's (ctl_plan.h, read after the lines); workspace: the plant's */
        if (strcmp(key, "file") == 0) {
            if (value[0] == '\0' ||
                scenario_file_path(c->name, value, c->plan, sizeof c->plan) != 0) {
                set_err(c, section, key, "a plan file's path (relative to the scenario's directory)",
                        value);
            }
        } else if (strcmp(key, "workspace") != 0) {
            set_err(c, section, key, "file or workspace", key);
        }
    } else if (strcmp(section, "sim") == 0 && strcmp(key, "duration_s") == 0) {
        /* the plant's key, read here only as the port's default run length (the plant's reader
         * checks it and reports a bad value) */
        double v;
        if (scenario_number_parse(value, &v) == scenario_number_ok && v >= 0.0) {
            c->port.duration_s = v;
        }
    } else if (strncmp(section, "controller.joint", 16) == 0) {
        set_err(c, section, "(section)", "controller.joint1 .. controller.joint4", section);
    } else if (strncmp(section, "trajectory.joint", 16) == 0) {
        set_err(c, section, "(section)", "trajectory.joint1 .. trajectory.joint4", section);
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
    case app_err_joints: return "n_joints not 1..4, or not the count this controller drives";
    default: return "?";
    }
}

/* The plan of [plan] file into cfg (ctl_plan.h): a waypoint plan needs a multi-point generator
 * on both joints. 0, or -1 with one line in err. */
static int load_plan(const ctx_t *c, const char *name, app_config_t *cfg, char *err,
                     size_t err_len)
{
    char why[512] = "";
    const int kind = ctl_plan_load(c->plan, cfg, why, sizeof why);
    if (kind == 0) {
        if (err != NULL && err_len > 0u) {
            snprintf(err, err_len, "%s: [plan] file: %s", name, why);
        }
        return -1;
    }
    for (unsigned j = 0u; kind == ctl_plan_waypoints && j < APP_N_JOINTS; ++j) {
        const app_traj_kind_t k = cfg->traj[j].kind;
        if (k != app_traj_via && k != app_traj_spline && k != app_traj_lspb) {
            if (err != NULL && err_len > 0u) {
                snprintf(err, err_len, "%s: [trajectory] kind: expected via, spline or lspb on "
                         "both joints for the waypoints of [plan] file %s, got joint %u's '%s'",
                         name, c->plan, j + 1u, traj_names[k]);
            }
            return -1;
        }
    }
    return 0;
}

/* After the file's lines (rc: ini_parse_stream's, -1 when it could not be read, with errno's
 * reason in open_errno): the overrides, then the checks. */
static ctl_scenario_status_t finish(ctx_t *c, int rc, int open_errno, const char *name,
                                    const scenario_sets_t *sets, app_config_t *cfg, char *err,
                                    size_t err_len)
{
    if (rc < 0) {
        if (err != NULL && err_len > 0u) {
            snprintf(err, err_len, "%s: cannot read the scenario file: %s", name,
                     strerror(open_errno));
        }
        return ctl_scenario_err_open;
    }
    if (rc == 0) {
        (void)scenario_file_apply_sets(&c->file, sets, handler, c);
    }
    if (c->file.failed || rc > 0) {
        if (err != NULL && err_len > 0u) {
            if (c->file.failed) {
                scenario_file_error(&c->file, name, err, err_len);
            } else { /* a line scenario_file_reader accepted but inih did not (not expected) */
                snprintf(err, err_len, "%s:%d: INI syntax error", name, rc);
            }
        }
        return ctl_scenario_err_syntax;
    }
    if (c->plan[0] != '\0' && load_plan(c, name, cfg, err, err_len) != 0) {
        return ctl_scenario_err_syntax;
    }
    /* a joint's section beyond the joints the controller drives: its keys would not be used */
    if ((c->joint_sections >> cfg->n_joints) != 0u) {
        if (err != NULL && err_len > 0u) {
            snprintf(err, err_len, "%s: [%s]: the controller drives %u joints ([controller] "
                     "n_joints = %u): this section's keys would not be used", name,
                     c->joint_section, (unsigned)cfg->n_joints, (unsigned)cfg->n_joints);
        }
        return ctl_scenario_err_config;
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

ctl_scenario_status_t ctl_scenario_load_sets(const char *path, const scenario_sets_t *sets,
                                             app_config_t *cfg, ctl_scenario_port_t *port,
                                             char *err, size_t err_len)
{
    ctx_t c;
    int rc = -1, open_errno = 0;
    memset(&c, 0, sizeof c);
    app_config_default(cfg);
    c.cfg = cfg;
    c.name = path;
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        open_errno = errno;
    } else {
        scenario_file_init_file(&c.file, f);
        rc = ini_parse_stream(scenario_file_reader, &c.file, handler, &c);
        if (ferror(f)) { /* e.g. a directory: fopen succeeds, reading fails (EISDIR) */
            rc = -1;
            open_errno = errno != 0 ? errno : EIO;
        }
        (void)fclose(f);
    }
    const ctl_scenario_status_t st = finish(&c, rc, open_errno, path, sets, cfg, err, err_len);
    if (port != NULL) {
        *port = c.port;
    }
    return st;
}

ctl_scenario_status_t ctl_scenario_load_port(const char *path, app_config_t *cfg,
                                             ctl_scenario_port_t *port, char *err, size_t err_len)
{
    return ctl_scenario_load_sets(path, NULL, cfg, port, err, err_len);
}

ctl_scenario_status_t ctl_scenario_load(const char *path, app_config_t *cfg, char *err,
                                        size_t err_len)
{
    return ctl_scenario_load_sets(path, NULL, cfg, NULL, err, err_len);
}

ctl_scenario_status_t ctl_scenario_load_string_sets(const char *text, const char *name,
                                                    const scenario_sets_t *sets,
                                                    app_config_t *cfg, ctl_scenario_port_t *port,
                                                    char *err, size_t err_len)
{
    ctx_t c;
    memset(&c, 0, sizeof c);
    app_config_default(cfg);
    c.cfg = cfg;
    c.name = name;
    scenario_file_init_string(&c.file, text);
    const int rc = ini_parse_stream(scenario_file_reader, &c.file, handler, &c);
    const ctl_scenario_status_t st = finish(&c, rc, 0, name, sets, cfg, err, err_len);
    if (port != NULL) {
        *port = c.port;
    }
    return st;
}

ctl_scenario_status_t ctl_scenario_load_string_port(const char *text, const char *name,
                                                    app_config_t *cfg, ctl_scenario_port_t *port,
                                                    char *err, size_t err_len)
{
    return ctl_scenario_load_string_sets(text, name, NULL, cfg, port, err, err_len);
}

ctl_scenario_status_t ctl_scenario_load_string(const char *text, const char *name,
                                               app_config_t *cfg, char *err, size_t err_len)
{
    return ctl_scenario_load_string_sets(text, name, NULL, cfg, NULL, err, err_len);
}

/* ------------------------------------------------------------------ the table, for generators */
size_t ctl_scenario_field_count(void)
{
    return N_ENTRIES;
}

int ctl_scenario_field_get(size_t i, ctl_scenario_field_t *out)
{
    if (i >= N_ENTRIES || out == NULL) {
        return -1;
    }
    const app_key_table_t *t = NULL;
    const entry_t *e = entry_in(i, &t);
    out->guard = t->guard;
    out->member = e->member;
    out->suffix = e->stride > 0u ? e->suffix : NULL;
    out->port = e->port;
    out->offset = e->offset;
    out->size = e->type == app_key_f32 ? sizeof(float) : e->size;
    out->stride = e->stride;
    out->n_fields = e->stride == 0u ? 1u : e->both ? (unsigned)APP_N_JOINTS : (unsigned)APP_MAX_JOINTS;
    out->is_float = e->type == app_key_f32;
    out->is_signed = e->type == app_key_sign;
    return 0;
}
