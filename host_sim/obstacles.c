/* obstacles.c - see obstacles.h. */
#include "host_sim/obstacles.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/host/scenario_file.h"

/* ------------------------------------------------------------------ geometry */
static double dist_point_segment(double px, double py, double ax, double ay, double bx,
                                 double by)
{
    const double dx = bx - ax, dy = by - ay;
    const double l2 = dx * dx + dy * dy;
    double t = l2 > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    return hypot(px - (ax + t * dx), py - (ay + t * dy));
}

static double cross(double ax, double ay, double bx, double by, double cx, double cy)
{
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

/* 1 when the segments a-b and c-d cross or touch (proper or collinear overlap). */
static int segments_cross(double ax, double ay, double bx, double by, double cx, double cy,
                          double dx, double dy)
{
    const double d1 = cross(cx, cy, dx, dy, ax, ay), d2 = cross(cx, cy, dx, dy, bx, by);
    const double d3 = cross(ax, ay, bx, by, cx, cy), d4 = cross(ax, ay, bx, by, dx, dy);
    if (((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) &&
        ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))) {
        return 1;
    }
    /* a touching end: its distance to the other segment is 0 */
    return dist_point_segment(ax, ay, cx, cy, dx, dy) <= 0.0 ||
           dist_point_segment(bx, by, cx, cy, dx, dy) <= 0.0 ||
           dist_point_segment(cx, cy, ax, ay, bx, by) <= 0.0 ||
           dist_point_segment(dx, dy, ax, ay, bx, by) <= 0.0;
}

static double dist_segments(double ax, double ay, double bx, double by, double cx, double cy,
                            double dx, double dy)
{
    if (segments_cross(ax, ay, bx, by, cx, cy, dx, dy)) {
        return 0.0;
    }
    return fmin(fmin(dist_point_segment(ax, ay, cx, cy, dx, dy),
                     dist_point_segment(bx, by, cx, cy, dx, dy)),
                fmin(dist_point_segment(cx, cy, ax, ay, bx, by),
                     dist_point_segment(dx, dy, ax, ay, bx, by)));
}

/* Even-odd rule. */
static int inside_polygon(const obst_t *o, double px, double py)
{
    int in = 0;
    for (int i = 0, j = o->n - 1; i < o->n; j = i++) {
        if ((o->y[i] > py) != (o->y[j] > py) &&
            px < (o->x[j] - o->x[i]) * (py - o->y[i]) / (o->y[j] - o->y[i]) + o->x[i]) {
            in = !in;
        }
    }
    return in;
}

static double dist_obstacle(const obst_t *o, double ax, double ay, double bx, double by)
{
    switch (o->kind) {
    case obst_circle:
        return dist_point_segment(o->x[0], o->y[0], ax, ay, bx, by) - o->r_m;
    case obst_segment:
        return dist_segments(ax, ay, bx, by, o->x[0], o->y[0], o->x[1], o->y[1]);
    case obst_polygon:
    default: {
        if (inside_polygon(o, ax, ay) || inside_polygon(o, bx, by)) {
            return 0.0;
        }
        double d = INFINITY;
        for (int i = 0, j = o->n - 1; i < o->n; j = i++) {
            d = fmin(d, dist_segments(ax, ay, bx, by, o->x[j], o->y[j], o->x[i], o->y[i]));
        }
        return d;
    }
    }
}

double obst_clearance_segment(const obst_set_t *set, double ax, double ay, double bx, double by,
                              double rad)
{
    double d = INFINITY;
    for (int i = 0; i < set->n; ++i) {
        d = fmin(d, dist_obstacle(&set->o[i], ax, ay, bx, by) - rad);
    }
    return d;
}

/* ------------------------------------------------------------------ the workspace file */
typedef struct {
    scenario_file_t file;
    obst_set_t *set;
    char cur[128];   /* the [obstacle.NAME] being read ("" none) */
    int robot_kind;  /* 0 unknown, 1 planar_arm, 2 unicycle */
} ws_ctx_t;

static int fail(ws_ctx_t *c, const char *sec, const char *key, const char *exp, const char *got)
{
    scenario_file_fail(&c->file, sec, key, exp, got);
    return 0;
}

static int num(ws_ctx_t *c, const char *sec, const char *key, const char *v, double *out)
{
    const scenario_number_status_t st = scenario_number_parse(v, out);
    if (st != scenario_number_ok) {
        scenario_file_fail_why(&c->file, sec, key, "a number", v, scenario_number_why(st));
        return 0;
    }
    return 1;
}

/* The obstacle being read. */
static obst_t *cur_obst(ws_ctx_t *c)
{
    return &c->set->o[c->set->n - 1];
}

static int obstacle_key(ws_ctx_t *c, const char *sec, const char *key, const char *v)
{
    if (strcmp(c->cur, sec) != 0) { /* a new obstacle section */
        if (c->set->n >= OBST_MAX) {
            return fail(c, sec, "(section)", "at most 32 obstacles (OBST_MAX)", sec);
        }
        c->set->n++;
        memset(cur_obst(c), 0, sizeof(obst_t));
        cur_obst(c)->kind = obst_circle;
        (void)snprintf(c->cur, sizeof c->cur, "%s", sec);
    }
    obst_t *o = cur_obst(c);
    double d = 0.0;
    if (strcmp(key, "kind") == 0) {
        if (strcmp(v, "circle") == 0) {
            o->kind = obst_circle;
        } else if (strcmp(v, "segment") == 0) {
            o->kind = obst_segment;
        } else if (strcmp(v, "polygon") == 0) {
            o->kind = obst_polygon;
        } else {
            return fail(c, sec, key, "circle, segment or polygon", v);
        }
        return 1;
    }
    if (!num(c, sec, key, v, &d)) {
        return 0;
    }
    int k = 0;
    char axis = 0;
    if (strcmp(key, "r_m") == 0) {
        o->r_m = d;
    } else if (strcmp(key, "x_m") == 0 || strcmp(key, "y_m") == 0) {
        (key[0] == 'x' ? o->x : o->y)[0] = d;
        o->n = o->n < 1 ? 1 : o->n;
    } else if (sscanf(key, "%c%d_m", &axis, &k) == 2 && (axis == 'x' || axis == 'y') && k >= 1 &&
               k <= OBST_MAX_VERTS) {
        (axis == 'x' ? o->x : o->y)[k - 1] = d;
        o->n = o->n < k ? k : o->n;
    } else {
        return fail(c, sec, key, "kind, x_m, y_m, r_m or xK_m, yK_m (K = 1..16)", key);
    }
    return 1;
}

static int ws_handler(void *user, const char *sec, const char *key, const char *v)
{
    ws_ctx_t *c = user;
    if (strncmp(sec, "obstacle.", 9) == 0) {
        return obstacle_key(c, sec, key, v);
    }
    if (strcmp(sec, "robot") != 0) {
        return 1; /* the planners' sections */
    }
    if (strcmp(key, "kind") == 0) {
        c->robot_kind = strcmp(v, "planar_arm") == 0 ? 1 : strcmp(v, "unicycle") == 0 ? 2 : 0;
        return c->robot_kind != 0 ? 1 : fail(c, sec, key, "planar_arm or unicycle", v);
    }
    if (strcmp(key, "link_radius_m") == 0 || strcmp(key, "radius_m") == 0) {
        return num(c, sec, key, v, &c->set->radius_m);
    }
    return 1;
}

int obst_load(const char *path, obst_set_t *set, char *err, size_t err_len)
{
    ws_ctx_t *c = calloc(1u, sizeof *c);
    int rc = -1;
    if (c == NULL) {
        snprintf(err, err_len, "%s: cannot read the workspace: out of memory", path);
        return -1;
    }
    memset(set, 0, sizeof *set);
    c->set = set;
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot read the workspace file: %s", path, strerror(errno));
    } else {
        scenario_file_init_file(&c->file, f);
        const int prc = ini_parse_stream(scenario_file_reader, &c->file, ws_handler, c);
        (void)fclose(f);
        if (c->file.failed) {
            scenario_file_error(&c->file, path, err, err_len);
        } else if (prc != 0) {
            snprintf(err, err_len, "%s:%d: INI syntax error", path, prc);
        } else if (c->robot_kind == 0) {
            snprintf(err, err_len, "%s: [robot] kind: expected planar_arm or unicycle, got ''",
                     path);
        } else {
            set->robot = c->robot_kind == 1 ? obst_robot_arm : obst_robot_disc;
            rc = 0;
            for (int i = 0; i < set->n && rc == 0; ++i) {
                const obst_t *o = &set->o[i];
                const int need = o->kind == obst_circle ? 1 : o->kind == obst_segment ? 2 : 3;
                if (o->n < need || (o->kind == obst_segment && o->n != 2) ||
                    (o->kind == obst_circle && !(o->r_m > 0.0))) {
                    snprintf(err, err_len, "%s: obstacle %d: expected a circle (x_m, y_m, r_m > 0),"
                             " a segment (x1_m .. y2_m) or a polygon of 3..16 vertices, got %d "
                             "points", path, i + 1, o->n);
                    rc = -1;
                }
            }
        }
    }
    free(c);
    return rc;
}
