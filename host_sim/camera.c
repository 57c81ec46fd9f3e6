/* camera.c - see camera.h. */
#include "host_sim/camera.h"

#include <math.h>
#include <string.h>

void camera_params_default(camera_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->n_points = 2;
    p->p_obj_m[1][0] = 0.1; /* P2 = [0.1 0 0] m: docs/camera.md */
    p->frame_periods = 1;
    p->z_min_m = 0.01;
}

static int finite4(const double v[4])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]) && isfinite(v[3]);
}

int camera_params_check(const camera_params_t *p)
{
    if (p->n_points < 1 || p->n_points > CAMERA_MAX_POINTS || !finite4(p->obj_pose) ||
        !finite4(p->mount) || !(isfinite(p->f_px) && p->f_px >= 0.0) || !isfinite(p->u0_px) ||
        !isfinite(p->v0_px) || p->width_px < 0 || p->height_px < 0 ||
        (p->quantize != 0 && p->quantize != 1) || !(isfinite(p->noise_px) && p->noise_px >= 0.0) ||
        p->frame_periods < 1 || !(isfinite(p->z_min_m) && p->z_min_m > 0.0)) {
        return -1;
    }
    for (int i = 0; i < p->n_points; ++i) {
        if (!isfinite(p->p_obj_m[i][0]) || !isfinite(p->p_obj_m[i][1]) ||
            !isfinite(p->p_obj_m[i][2])) {
            return -1;
        }
    }
    return 0;
}

void camera_reset(camera_t *self, const camera_params_t *p)
{
    memset(self, 0, sizeof *self);
    self->p = *p;
}

void camera_pose(const camera_params_t *p, const double x_ee[4], double cam[4])
{
    const double c = cos(x_ee[3]), s = sin(x_ee[3]);
    cam[0] = x_ee[0] + c * p->mount[0] - s * p->mount[1];
    cam[1] = x_ee[1] + s * p->mount[0] + c * p->mount[1];
    cam[2] = x_ee[2] + p->mount[2];
    cam[3] = x_ee[3] + p->mount[3];
}

void camera_point_c(const camera_params_t *p, const double cam[4], int i, double p_c[3])
{
    const double co = cos(p->obj_pose[3]), so = sin(p->obj_pose[3]);
    const double *q = p->p_obj_m[i];
    /* the point in the base frame */
    const double b[3] = {p->obj_pose[0] + co * q[0] - so * q[1],
                         p->obj_pose[1] + so * q[0] + co * q[1], p->obj_pose[2] + q[2]};
    const double d[3] = {b[0] - cam[0], b[1] - cam[1], b[2] - cam[2]};
    const double cc = cos(cam[3]), sc = sin(cam[3]);
    p_c[0] = cc * d[0] + sc * d[1]; /* R_z(phi_c)^T d */
    p_c[1] = -sc * d[0] + cc * d[1];
    p_c[2] = d[2];
}

void camera_sense(camera_t *self, const double x_ee[4], sensors_rng_t *rng, camera_image_t *out)
{
    const camera_params_t *p = &self->p;
    const int new_frame = self->periods % (uint32_t)p->frame_periods == 0u;
    if (new_frame) {
        camera_image_t im;
        memset(&im, 0, sizeof im);
        im.frame = self->periods / (uint32_t)p->frame_periods;
        camera_pose(p, x_ee, im.cam_pose);
        for (int i = 0; i < p->n_points; ++i) {
            double pc[3];
            camera_point_c(p, im.cam_pose, i, pc);
            im.z_c_m[i] = pc[2];
            if (!(pc[2] >= p->z_min_m)) {
                im.status[i] = CAMERA_PT_BEHIND;
                continue;
            }
            double x = pc[0] / pc[2], y = pc[1] / pc[2];
            if (p->f_px > 0.0) {
                double u = p->u0_px + p->f_px * x, v = p->v0_px + p->f_px * y;
                if (p->noise_px > 0.0 && rng != NULL) {
                    u += p->noise_px * sensors_rng_gauss(rng);
                    v += p->noise_px * sensors_rng_gauss(rng);
                }
                if (p->quantize) {
                    u = floor(u + 0.5);
                    v = floor(v + 0.5);
                }
                if ((p->width_px > 0 && !(u >= 0.0 && u < (double)p->width_px)) ||
                    (p->height_px > 0 && !(v >= 0.0 && v < (double)p->height_px))) {
                    im.status[i] = CAMERA_PT_OUTSIDE;
                    continue;
                }
                x = (u - p->u0_px) / p->f_px;
                y = (v - p->v0_px) / p->f_px;
            }
            im.s[i][0] = x;
            im.s[i][1] = y;
        }
        self->last = im;
    }
    self->periods++;
    *out = self->last;
}
