/* camera.h - an eye-in-hand pinhole camera on the SCARA's end effector (Chapter 10 of the
 * manual): every frame it projects the object's feature points, from the plant's true pose,
 * into the image.
 *
 * Frames. The end effector's pose is x = [p_x p_y p_z phi] in the base frame (the SCARA's
 * truth: p_z = d3 along z_0, which points down; phi about z_0). The camera frame is the end
 * effector's moved by the mounting [m_x m_y m_z m_phi] (in the end effector's frame): its z_c
 * axis is z_0 (the optical axis looks down), its x_c axis at angle phi + m_phi from x_0. The
 * object frame is [o_x o_y o_z o_phi] in the base frame (its z along z_0 too: the object lies in
 * a horizontal plane below the camera); its points P_i are given in the object frame.
 * A point in the camera frame: p_c = R_z(phi_c)^T (o + R_z(o_phi) P_i - o_c); its normalized
 * image coordinates X = x_c / z_c, Y = y_c / z_c (the features the book's laws use).
 *
 * Intrinsics. With f_px > 0 the point goes to pixels u = u0 + f_px X, v = v0 + f_px Y (square
 * pixels, no skew), optionally rounded to whole pixels (quantize) and disturbed by Gaussian
 * noise of noise_px (before the rounding), and back to normalized coordinates (the camera
 * reports X^ = (u - u0) / f_px): the resolution the controller sees is 1 / f_px. f_px = 0: the
 * exact normalized coordinates (no pixels, no quantization, no noise).
 *
 * Status of each point, never a number in its place: CAMERA_PT_BEHIND when z_c < z_min_m (behind
 * the camera, or too near the centre of projection to image), CAMERA_PT_OUTSIDE when its pixel is
 * outside [0, width) x [0, height) (with f_px > 0 and a size given); X, Y are then 0.
 *
 * Frames: a new image every frame_periods control periods (1: every period); between them the
 * last image is held and reported with its frame number, so a receiver sees which are new.
 * Host-side, double precision, no allocation. */
#ifndef HOST_SIM_CAMERA_H
#define HOST_SIM_CAMERA_H

#include <stdint.h>

#include "host_sim/sensors.h"

#define CAMERA_MAX_POINTS 4

#define CAMERA_PT_OK 0u
#define CAMERA_PT_BEHIND 1u
#define CAMERA_PT_OUTSIDE 2u

typedef struct {
    int enabled;                       /* 0: no camera (the [camera] section absent) */
    int n_points;                      /* 1..CAMERA_MAX_POINTS */
    double p_obj_m[CAMERA_MAX_POINTS][3]; /* the points in the object frame */
    double obj_pose[4];                /* the object frame in the base frame: x, y, z (m), phi */
    double mount[4];                   /* the camera in the end effector's frame: x, y, z, phi */
    double f_px;                       /* focal length in pixels (f / pixel size), >= 0 */
    double u0_px, v0_px;               /* principal point, pixels */
    int width_px, height_px;           /* image size, 0: unbounded */
    int quantize;                      /* 1: report whole pixels (f_px > 0) */
    double noise_px;                   /* Gaussian noise std, pixels, >= 0 (f_px > 0) */
    int frame_periods;                 /* a new image every N periods, >= 1 */
    double z_min_m;                    /* nearer than this along z_c: behind, > 0 */
} camera_params_t;

typedef struct {
    uint32_t frame;                    /* the number of this image (0 for the first) */
    double s[CAMERA_MAX_POINTS][2];    /* X, Y of each point (0 where its status is not ok) */
    uint8_t status[CAMERA_MAX_POINTS]; /* CAMERA_PT_* */
    double z_c_m[CAMERA_MAX_POINTS];   /* truth: each point's depth z_c (m), for logging */
    double cam_pose[4];                /* truth: the camera frame in the base frame */
} camera_image_t;

typedef struct {
    camera_params_t p;
    camera_image_t last;
    uint32_t periods;                  /* periods seen since the reset */
} camera_t;

/* Defaults: disabled, the Chapter 10 geometry of docs/camera.md (two points P1 = 0, P2 =
 * [0.1 0 0] m), identity mounting, normalized coordinates (f_px 0), one frame per period,
 * z_min 0.01 m. */
void camera_params_default(camera_params_t *p);

/* 0 when every parameter is in range, else -1. */
int camera_params_check(const camera_params_t *p);

/* The camera in its first state (no image yet: frame 0 comes at the first camera_sense). */
void camera_reset(camera_t *self, const camera_params_t *p);

/* One control period at the end effector's true pose x_ee: a new image when the period is a
 * frame's (periods 0, N, 2N, ...), else the last one held. The image into *out. rng: the noise
 * (drawn only for a new image with noise_px > 0). */
void camera_sense(camera_t *self, const double x_ee[4], sensors_rng_t *rng, camera_image_t *out);

/* The projection alone (no pixels, no status): the camera pose of x_ee and point i's
 * coordinates p_c in the camera frame. */
void camera_pose(const camera_params_t *p, const double x_ee[4], double cam[4]);
void camera_point_c(const camera_params_t *p, const double cam[4], int i, double p_c[3]);

#endif /* HOST_SIM_CAMERA_H */
