/* obstacles.h - the obstacles of a planning workspace (docs/planning.md: [obstacle.NAME] circle,
 * segment, polygon; [robot] link_radius_m or radius_m) as plant truth, and the clearance of the
 * real arm or base to them, for a scenario's [plan] workspace (host_sim/scenario.c): the plant
 * computes it every period (plant_sense: truth.clearance_m, plant_t.clearance_min_m).
 *
 * Clearance: the smallest distance from the robot's shape to an obstacle, minus the robot's
 * radius; 0 or below is a contact. The arm (plant kind arm2, [robot] kind = planar_arm): its two
 * links as segments from the base at the origin (the plant's a1_m, a2_m and true q), radius
 * link_radius_m; the base (kind base, [robot] kind = unicycle): a disc of radius_m at the true
 * (x, y). Distances as the planners': to a circle from its centre minus r, to a segment the
 * segment-segment distance (0 when they cross), to a polygon 0 when a link crosses an edge or
 * an end is inside (even-odd rule), else the distance to its edges. No obstacle: +inf.
 * Host-side only (stdio in obst_load); the geometry is pure. */
#ifndef HOST_SIM_OBSTACLES_H
#define HOST_SIM_OBSTACLES_H

#include <stddef.h>

#define OBST_MAX 32       /* obstacles of one workspace */
#define OBST_MAX_VERTS 16 /* vertices of a polygon (the planners' bound) */

typedef enum { obst_circle = 0, obst_segment = 1, obst_polygon = 2 } obst_kind_t;

typedef struct {
    obst_kind_t kind;
    int n;                  /* points in x, y: circle 1 (its centre), segment 2, polygon 3.. */
    double x[OBST_MAX_VERTS];
    double y[OBST_MAX_VERTS];
    double r_m;             /* circle radius */
} obst_t;

typedef enum { obst_robot_none = 0, obst_robot_arm = 1, obst_robot_disc = 2 } obst_robot_t;

typedef struct {
    obst_robot_t robot;     /* none: no workspace named (clearance +inf) */
    double radius_m;        /* link_radius_m (arm) or radius_m (disc) */
    int n;
    obst_t o[OBST_MAX];
} obst_set_t;

/* Reads the workspace file at path: [robot] kind, link_radius_m / radius_m and every
 * [obstacle.NAME] (at most OBST_MAX); the other sections are the planners' and skipped.
 * Returns 0, or -1 with one line "PATH:LINE: [section] key: expected ..., got '...'" in err. */
int obst_load(const char *path, obst_set_t *set, char *err, size_t err_len);

/* The clearance of the segment (ax, ay)-(bx, by) of radius rad to every obstacle of set (a
 * point when a = b), m; +inf when set has none. */
double obst_clearance_segment(const obst_set_t *set, double ax, double ay, double bx, double by,
                              double rad);

#endif /* HOST_SIM_OBSTACLES_H */
