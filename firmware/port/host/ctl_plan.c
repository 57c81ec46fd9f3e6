/* A plan file into app_config_t (ctl_plan.h). The line level and the number grammar are
 * msgs/host/scenario_file.h's, as for a scenario. */
#include "firmware/port/host/ctl_plan.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/host/scenario_file.h"

#define MAX_ENTRIES APP_BASE_MAX_PRIMS /* the larger bound: staging room for either kind */
#if APP_TRAJ_MAX_POINTS > APP_BASE_MAX_PRIMS
#error "ctl_plan.c: the staging room holds the larger of the two bounds"
#endif

/* Keys of one entry, in the order of their bits in have[]. */
static const char *const wp_keys[] = {"t_s", "q1_rad", "q2_rad"};
static const char *const prim_keys[] = {"v_m_s", "w_rad_s", "duration_s"};
static const char *const start_keys[] = {"start_x_m", "start_y_m", "start_theta_rad"};

typedef struct {
    scenario_file_t file;
    int kind;                       /* ctl_plan_kind_t, 0 before [plan] kind */
    long count;                     /* -1 before [plan] count */
    double val[MAX_ENTRIES][3];     /* an entry's three keys (wp_keys or prim_keys) */
    unsigned have[MAX_ENTRIES];     /* bit i: key i given */
    double start[3];
    unsigned have_start;
    int seen_kind[3];               /* sections of each kind seen (1 waypoint, 2 primitive) */
} plan_ctx_t;

static long max_of(int kind)
{
    return kind == ctl_plan_waypoints ? (long)APP_TRAJ_MAX_POINTS : (long)APP_BASE_MAX_PRIMS;
}

static const char *bound_text(int kind)
{
    return kind == ctl_plan_waypoints
               ? "at most 8 waypoints (the via-point generators' APP_TRAJ_MAX_POINTS)"
               : "at most 128 primitives (the player's APP_BASE_MAX_PRIMS)";
}

static int fail(plan_ctx_t *c, const char *sec, const char *key, const char *exp, const char *got)
{
    scenario_file_fail(&c->file, sec, key, exp, got);
    return 0;
}

static int key_index(const char *const keys[3], const char *key)
{
    for (int i = 0; i < 3; ++i) {
        if (strcmp(keys[i], key) == 0) {
            return i;
        }
    }
    return -1;
}

static int number(plan_ctx_t *c, const char *sec, const char *key, const char *v, double *out)
{
    const scenario_number_status_t st = scenario_number_parse(v, out);
    if (st != scenario_number_ok || fabs(*out) > 3.0e38) {
        scenario_file_fail_why(&c->file, sec, key, "a number", v,
                               st != scenario_number_ok ? scenario_number_why(st)
                                                        : "beyond the range of a float");
        return 0;
    }
    return 1;
}

static int plan_key(plan_ctx_t *c, const char *sec, const char *key, const char *v)
{
    if (strcmp(key, "kind") == 0) {
        c->kind = strcmp(v, "waypoints") == 0    ? ctl_plan_waypoints
                  : strcmp(v, "primitives") == 0 ? ctl_plan_primitives
                                                 : 0;
        return c->kind != 0 ? 1 : fail(c, sec, key, "waypoints or primitives", v);
    }
    if (strcmp(key, "count") == 0) {
        char *end = NULL;
        errno = 0;
        const long n = strtol(v, &end, 10);
        if (end == v || *end != '\0' || errno != 0 || n < 1) {
            return fail(c, sec, key, "a whole number of entries >= 1", v);
        }
        if (c->kind != 0 && n > max_of(c->kind)) {
            return fail(c, sec, key, bound_text(c->kind), v);
        }
        c->count = n;
        return 1;
    }
    if (strcmp(key, "coords") == 0 && strcmp(v, "q1_rad q2_rad") != 0) {
        return fail(c, sec, key, "q1_rad q2_rad (the bench's two-joint arm)", v);
    }
    const int i = key_index(start_keys, key);
    if (i >= 0) {
        c->have_start |= 1u << i;
        return number(c, sec, key, v, &c->start[i]);
    }
    return 1; /* the planner's other figures */
}

static int handler(void *user, const char *sec, const char *key, const char *v)
{
    plan_ctx_t *c = user;
    if (strcmp(sec, "plan") == 0) {
        return plan_key(c, sec, key, v);
    }
    const int kind = strncmp(sec, "waypoint.", 9) == 0    ? ctl_plan_waypoints
                     : strncmp(sec, "primitive.", 10) == 0 ? ctl_plan_primitives
                                                           : 0;
    if (kind == 0) {
        return 1; /* [plan.stats] and the like */
    }
    const char *idx = strchr(sec, '.') + 1;
    char *end = NULL;
    errno = 0;
    const long i = strtol(idx, &end, 10);
    if (end == idx || *end != '\0' || errno != 0 || i < 0) {
        return fail(c, sec, "(section)", "an entry index 0, 1, ...", sec);
    }
    if (i >= max_of(kind)) {
        return fail(c, sec, "(section)", bound_text(kind), sec);
    }
    const char *const *keys = kind == ctl_plan_waypoints ? wp_keys : prim_keys;
    const int k = key_index(keys, key);
    if (k < 0) {
        return fail(c, sec, key,
                    kind == ctl_plan_waypoints ? "t_s, q1_rad or q2_rad (the bench's two joints)"
                                               : "v_m_s, w_rad_s or duration_s",
                    key);
    }
    if (c->have[i] & (1u << k)) {
        return fail(c, sec, key, "one value per key", v);
    }
    c->seen_kind[kind] = 1;
    c->have[i] |= 1u << k;
    return number(c, sec, key, v, &c->val[i][k]);
}

/* The whole plan, after its lines: 0, or -1 with the reason in err. */
static int check(const plan_ctx_t *c, const char *path, char *err, size_t n)
{
    if (c->kind == 0 || c->count < 0) {
        snprintf(err, n, "%s: [plan] %s: expected a plan file (docs/planning.md), got ''", path,
                 c->kind == 0 ? "kind" : "count");
        return -1;
    }
    if (c->count > max_of(c->kind)) { /* count given before kind */
        snprintf(err, n, "%s: [plan] count: expected %s, got '%ld'", path, bound_text(c->kind),
                 c->count);
        return -1;
    }
    const int other = c->kind == ctl_plan_waypoints ? ctl_plan_primitives : ctl_plan_waypoints;
    const char *name = c->kind == ctl_plan_waypoints ? "waypoint" : "primitive";
    if (c->seen_kind[other]) {
        snprintf(err, n, "%s: [plan] kind: expected %ss only, got sections of both kinds", path,
                 name);
        return -1;
    }
    for (long i = 0; i < max_of(c->kind); ++i) {
        const unsigned want = i < c->count ? 7u : 0u;
        if (c->have[i] != want) {
            snprintf(err, n, "%s: [%s.%ld] (section): expected %s, got %s", path, name, i,
                     want != 0u ? "all three keys (count entries, from 0)"
                                : "no entry beyond [plan] count",
                     want != 0u ? "a missing key" : "one");
            return -1;
        }
    }
    if (c->kind == ctl_plan_primitives && c->have_start != 7u) {
        snprintf(err, n, "%s: [plan] start_x_m: expected the start posture (start_x_m, "
                         "start_y_m, start_theta_rad), got ''", path);
        return -1;
    }
    return 0;
}

static void fill_waypoints(const plan_ctx_t *c, app_config_t *cfg)
{
    for (unsigned j = 0u; j < APP_N_JOINTS; ++j) {
        app_traj_cfg_t *t = &cfg->traj[j];
        t->n_pts = (unsigned)c->count;
        t->q_i_rad = (float)c->val[0][1u + j];
        for (long i = 0; i < c->count; ++i) {
            t->t_pts_s[i] = (float)c->val[i][0];
            t->q_pts_rad[i] = (float)c->val[i][1u + j];
        }
    }
}

/* 0, or -1 with the reason in err: a duration that is no whole number of ticks. */
static int fill_primitives(const plan_ctx_t *c, app_config_t *cfg, const char *path, char *err,
                           size_t n)
{
#if APP_LAWS_BASE
    for (long i = 0; i < c->count; ++i) {
        const double d = c->val[i][2];
        const double per_tick = d * 1000.0; /* APP_TS_S = 1 ms, as a double (the float's 0.001f
                                               is 4.7e-11 s long) */
        const double ticks = floor(per_tick + 0.5);
        if (!(ticks >= 1.0 && ticks <= (double)APP_BASE_PRIM_MAX_TICKS) ||
            fabs(per_tick - ticks) > 1e-6) {
            snprintf(err, n, "%s: [primitive.%ld] duration_s: expected a whole number of 1 ms "
                             "ticks in [0.001, 3600] s, got '%.17g'", path, i, d);
            return -1;
        }
        cfg->base.prims[i].v_m_s = (float)c->val[i][0];
        cfg->base.prims[i].w_rad_s = (float)c->val[i][1];
        cfg->base.prims[i].ticks = (uint32_t)ticks;
    }
    cfg->base.n_prims = (uint32_t)c->count;
    for (unsigned k = 0u; k < 3u; ++k) {
        cfg->base.pose0[k] = (float)c->start[k];
    }
    return 0;
#else
    (void)c;
    (void)cfg;
    snprintf(err, n, "%s: [plan] kind: expected a plan this image can play, got 'primitives' "
                     "(no base family linked)", path);
    return -1;
#endif
}

int ctl_plan_load(const char *path, app_config_t *cfg, char *err, size_t err_len)
{
    plan_ctx_t *c = calloc(1u, sizeof *c);
    if (c == NULL) {
        snprintf(err, err_len, "%s: cannot read the plan: out of memory", path);
        return 0;
    }
    c->count = -1;
    int kind = 0;
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot read the plan file: %s", path, strerror(errno));
    } else {
        scenario_file_init_file(&c->file, f);
        const int rc = ini_parse_stream(scenario_file_reader, &c->file, handler, c);
        const int bad_read = ferror(f);
        (void)fclose(f);
        if (bad_read) {
            snprintf(err, err_len, "%s: cannot read the plan file", path);
        } else if (c->file.failed || rc != 0) {
            if (c->file.failed) {
                scenario_file_error(&c->file, path, err, err_len);
            } else {
                snprintf(err, err_len, "%s:%d: INI syntax error", path, rc);
            }
        } else if (check(c, path, err, err_len) == 0) {
            if (c->kind == ctl_plan_waypoints) {
                fill_waypoints(c, cfg);
                kind = ctl_plan_waypoints;
            } else if (fill_primitives(c, cfg, path, err, err_len) == 0) {
                kind = ctl_plan_primitives;
            }
        }
    }
    free(c);
    return kind;
}
