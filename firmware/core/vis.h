/*
 * vis.h - visual features of a camera on a 4-DOF arm (book Chapter 10; manual Problems 10.4,
 * 10.5): the image of an object's points from the object's pose relative to the camera, the
 * features of two points or of the segment through them (book eq. 10.28), their interaction
 * matrices, and the pose estimator of (10.40), (10.41) (float, C99, no heap, no global state).
 *
 * Pose relative to the camera: x = [o_x o_y o_z phi], the object frame's origin in the camera
 * frame and its rotation about the optical axis z_c (the camera and the object plane stay
 * parallel: the SCARA's camera looks down at a horizontal object, docs/camera.md). An object
 * point P (object frame) is p_c = o + R_z(phi) P in the camera frame; its normalized image
 * coordinates X = x_c / z_c, Y = y_c / z_c.
 * Features, r = 4: VIS_POINTS s = [X1 Y1 X2 Y2]; VIS_SEGMENT s = [x_m y_m l alpha] (10.28): the
 * midpoint, the length and the angle atan2(Y2 - Y1, X2 - X1) of the segment P1 -> P2.
 * Interaction matrix L_s (s' = L_s v, v = [v_x v_y v_z w_z] the camera's velocity in its own
 * frame, the object fixed: the 2 x 6 matrix of a point, book eq. 10.?, without the columns of
 * w_x and w_y, which a 4-DOF camera cannot have): per point
 *   [-1/z  0  X/z  Y]
 *   [ 0  -1/z Y/z -X]
 * and for the segment L = (d s_seg / d s_points) L_points.
 * Estimator (Problems 10.4, 10.5): the estimate's features s^ = s(x^) follow the measured s by
 * moving a virtual camera: v = L_s(x^)^-1 K_s e_s, e_s = s - s^ (alpha's difference wrapped to
 * (-pi, pi]), and x^' = Gamma(o^) v with Gamma = [-I s_3(o); 0 -1] (s_3(o) = [o_y -o_x 0], the
 * third column of S(o)), one Euler step of dt per call. Then s^' = K_s e_s to first order: the
 * error decays by (1 - k dt) per step (k dt = 0.16 for the manual's K_s = 160 I at 1 ms: 30 steps
 * leave 0.54 %, the manual's "about 30 iterations").
 */
#ifndef FIRMWARE_CORE_VIS_H
#define FIRMWARE_CORE_VIS_H

#include <stdint.h>

#include "firmware/core/kin.h"

#define VIS_NS 4u /* features and pose coordinates */

typedef enum {
    vis_ok = 0,
    vis_err_null = 1,
    vis_err_param = 2,    /* init: a kind, gain, dt or point out of range */
    vis_err_behind = 3,   /* a point of the estimate at z <= VIS_Z_MIN: x^ held */
    vis_err_singular = 4, /* L_s singular (the two points' images coincide): x^ held */
    vis_err_input = 5     /* a measured feature not finite: x^ held */
} vis_status_t;

#define VIS_Z_MIN 1e-3f /* m: nearer than this a point has no image */

typedef enum {
    vis_points = 0,  /* s = [X1 Y1 X2 Y2] */
    vis_segment = 1  /* s = [x_m y_m l alpha] (10.28) */
} vis_kind_t;

/* The two object points (object frame, m). */
typedef struct {
    float p[2][3];
} vis_object_f32_t;

/* The image of the object at the relative pose x: the points' X, Y (into xy[4]: X1 Y1 X2 Y2)
 * and depths z[2]. vis_err_behind when a depth is <= VIS_Z_MIN (xy, z still written). */
vis_status_t vis_points_f32(const vis_object_f32_t *obj, const float x[VIS_NS], float xy[4],
                            float z[2]);

/* The features of kind from the points' image xy. */
void vis_features_f32(vis_kind_t kind, const float xy[4], float s[VIS_NS]);

/* The interaction matrix L (4 x 4, row-major) of kind at the points' image xy and depths z. */
void vis_interaction_f32(vis_kind_t kind, const float xy[4], const float z[2],
                         float l[VIS_NS][VIS_NS]);

typedef struct {
    vis_kind_t kind;
    vis_object_f32_t obj;
    float k[VIS_NS];   /* K_s = diag(k), 1/s, each > 0 with k dt < 2 */
    float dt_s;        /* the step, s, (0, 1] */
} vis_est_cfg_t;

typedef struct {
    vis_est_cfg_t cfg;
    float x[VIS_NS];   /* the estimate x^ */
    float e[VIS_NS];   /* the last e_s */
    uint32_t held;     /* steps held (behind, singular, bad input) */
} vis_est_f32_t;

/* vis_err_param for a kind out of range, k or dt out of range, a point not finite, the two points
 * equal, or x_0 not finite; self unchanged then. */
vis_status_t vis_est_init_f32(vis_est_f32_t *self, const vis_est_cfg_t *cfg, const float x_0[4]);

/* One estimator step on the measured features s (of cfg.kind). */
vis_status_t vis_est_step_f32(vis_est_f32_t *self, const float s[VIS_NS]);

/* ----------------------------------------------------------------- the servo laws' pieces
 * (Problems 10.8-10.11, firmware/app/ctl_vis.c). The camera frame is the end effector's of a
 * 4-DOF arm whose analytical Jacobian J_A maps qdot to [p' phi'] in the base frame (the SCARA of
 * kin.h: z_0 and the optical axis z_c point down, phi about them). */

/* The angle a wrapped to (-pi, pi] (a finite; |a| < 3 pi). */
float vis_wrap_pi_f32(float a);

/* The camera's Jacobian J_c (4 x 4) from the arm's analytical one ja (4 x 4, kin.h) at its yaw
 * phi: v = J_c qdot with v = [R_z(phi)^T p'; phi'] the camera's velocity in its own frame (the
 * v of the interaction matrices and of Gamma): J_c = diag(R_z(phi)^T, 1) J_A. */
void vis_cam_jacobian_f32(float phi, const kin_mat_f32_t *ja, float jc[VIS_NS][VIS_NS]);

/* Gamma(o) (4 x 4) of the relative pose's rate x' = Gamma(o) v (the object fixed, the camera
 * moving with v): Gamma = [-I s_3(o); 0 -1], s_3(o) = [o_y -o_x 0]; o = x[0..2]. */
void vis_gamma_f32(const float o[3], float g[VIS_NS][VIS_NS]);

#endif /* FIRMWARE_CORE_VIS_H */
