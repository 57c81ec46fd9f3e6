/* firmware/port/host/ctl_plan.h - a plan file (docs/planning.md: robot-bench plan-prm,
 * plan-rrt, plan-parking) into the controller's configuration, for a scenario's [plan] file key
 * (ctl_scenario.c). Host-side (stdio); the firmware only sees the filled app_config_t.
 *
 *   waypoints  [waypoint.I] t_s, q1_rad, q2_rad -> cfg->traj[j].n_pts, t_pts_s, q_pts_rad of
 *              both joints (the point times from [trajectory] t0_s) and q_i_rad (the first
 *              point); at most APP_TRAJ_MAX_POINTS (8) waypoints, the via-point generators'
 *              bound, and exactly the two coordinates q1_rad q2_rad of the bench's arm
 *   primitives [primitive.I] v_m_s, w_rad_s, duration_s -> cfg->base.prims (duration as whole
 *              1 ms ticks), n_prims; [plan] start_x_m, start_y_m, start_theta_rad ->
 *              cfg->base.pose0 (the odometry's origin); at most APP_BASE_MAX_PRIMS (128)
 *
 * Every other section and key ([plan.stats], length, planner, ...) is skipped. An error is one
 * line "PLAN:LINE: [section] key: expected ..., got '...'" (PLAN the plan's path): a count over
 * the bound ("expected at most 8 waypoints (the via-point generators' APP_TRAJ_MAX_POINTS)"),
 * a missing or repeated entry, a bad number, a duration that is not a whole number of ticks. */
#ifndef FIRMWARE_PORT_HOST_CTL_PLAN_H
#define FIRMWARE_PORT_HOST_CTL_PLAN_H

#include <stddef.h>

#include "firmware/app/app.h"

typedef enum {
    ctl_plan_waypoints = 1,
    ctl_plan_primitives = 2
} ctl_plan_kind_t;

/* Reads the plan at path into cfg (the fields above only). Returns its kind, or 0 with one line
 * in err (err_len bytes). */
int ctl_plan_load(const char *path, app_config_t *cfg, char *err, size_t err_len);

#endif /* FIRMWARE_PORT_HOST_CTL_PLAN_H */
