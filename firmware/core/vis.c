/* vis.c - see vis.h. */
#include "firmware/core/vis.h"

#include <math.h>
#include <stddef.h>

#include "firmware/core/kin.h"

#define PI_F 3.14159265358979f

vis_status_t vis_points_f32(const vis_object_f32_t *obj, const float x[VIS_NS], float xy[4],
                            float z[2])
{
    const float c = cosf(x[3]), s = sinf(x[3]);
    vis_status_t st = vis_ok;
    for (unsigned i = 0; i < 2u; ++i) {
        const float *p = obj->p[i];
        const float xc = x[0] + c * p[0] - s * p[1];
        const float yc = x[1] + s * p[0] + c * p[1];
        const float zc = x[2] + p[2];
        z[i] = zc;
        if (!(zc > VIS_Z_MIN)) {
            xy[2u * i] = 0.0f;
            xy[2u * i + 1u] = 0.0f;
            st = vis_err_behind;
            continue;
        }
        xy[2u * i] = xc / zc;
        xy[2u * i + 1u] = yc / zc;
    }
    return st;
}

void vis_features_f32(vis_kind_t kind, const float xy[4], float s[VIS_NS])
{
    if (kind == vis_points) {
        for (unsigned i = 0; i < VIS_NS; ++i) {
            s[i] = xy[i];
        }
        return;
    }
    const float dx = xy[2] - xy[0], dy = xy[3] - xy[1];
    s[0] = 0.5f * (xy[0] + xy[2]);
    s[1] = 0.5f * (xy[1] + xy[3]);
    s[2] = sqrtf(dx * dx + dy * dy);
    s[3] = atan2f(dy, dx);
}

void vis_interaction_f32(vis_kind_t kind, const float xy[4], const float z[2],
                         float l[VIS_NS][VIS_NS])
{
    float lp[VIS_NS][VIS_NS];
    for (unsigned i = 0; i < 2u; ++i) {
        const float X = xy[2u * i], Y = xy[2u * i + 1u], iz = 1.0f / z[i];
        float *r0 = lp[2u * i], *r1 = lp[2u * i + 1u];
        r0[0] = -iz;
        r0[1] = 0.0f;
        r0[2] = X * iz;
        r0[3] = Y;
        r1[0] = 0.0f;
        r1[1] = -iz;
        r1[2] = Y * iz;
        r1[3] = -X;
    }
    if (kind == vis_points) {
        for (unsigned i = 0; i < VIS_NS; ++i) {
            for (unsigned j = 0; j < VIS_NS; ++j) {
                l[i][j] = lp[i][j];
            }
        }
        return;
    }
    /* d s_seg / d [X1 Y1 X2 Y2] */
    const float dx = xy[2] - xy[0], dy = xy[3] - xy[1];
    const float l2 = dx * dx + dy * dy, len = sqrtf(l2);
    const float d[VIS_NS][VIS_NS] = {{0.5f, 0.0f, 0.5f, 0.0f},
                                     {0.0f, 0.5f, 0.0f, 0.5f},
                                     {-dx / len, -dy / len, dx / len, dy / len},
                                     {dy / l2, -dx / l2, -dy / l2, dx / l2}};
    for (unsigned i = 0; i < VIS_NS; ++i) {
        for (unsigned j = 0; j < VIS_NS; ++j) {
            float a = 0.0f;
            for (unsigned k = 0; k < VIS_NS; ++k) {
                a += d[i][k] * lp[k][j];
            }
            l[i][j] = a;
        }
    }
}

static int finite_n(const float *v, unsigned n)
{
    for (unsigned i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

vis_status_t vis_est_init_f32(vis_est_f32_t *self, const vis_est_cfg_t *cfg, const float x_0[4])
{
    if (self == NULL || cfg == NULL || x_0 == NULL) {
        return vis_err_null;
    }
    int ok = (cfg->kind == vis_points || cfg->kind == vis_segment) && isfinite(cfg->dt_s) &&
             cfg->dt_s > 0.0f && cfg->dt_s <= 1.0f && finite_n(x_0, VIS_NS) &&
             finite_n(cfg->obj.p[0], 3u) && finite_n(cfg->obj.p[1], 3u);
    for (unsigned i = 0; i < VIS_NS && ok; ++i) {
        ok = isfinite(cfg->k[i]) && cfg->k[i] > 0.0f && cfg->k[i] * cfg->dt_s < 2.0f;
    }
    const float dx = cfg->obj.p[1][0] - cfg->obj.p[0][0], dy = cfg->obj.p[1][1] - cfg->obj.p[0][1];
    if (!ok || !(dx * dx + dy * dy > 0.0f)) {
        return vis_err_param; /* two points on the optical axis's line have one image */
    }
    self->cfg = *cfg;
    for (unsigned i = 0; i < VIS_NS; ++i) {
        self->x[i] = x_0[i];
        self->e[i] = 0.0f;
    }
    self->held = 0u;
    return vis_ok;
}

vis_status_t vis_est_step_f32(vis_est_f32_t *self, const float s[VIS_NS])
{
    if (self == NULL || s == NULL) {
        return vis_err_null;
    }
    if (!finite_n(s, VIS_NS)) {
        self->held++;
        return vis_err_input;
    }
    float xy[4], z[2], sh[VIS_NS];
    if (vis_points_f32(&self->cfg.obj, self->x, xy, z) != vis_ok) {
        self->held++;
        return vis_err_behind;
    }
    vis_features_f32(self->cfg.kind, xy, sh);
    kin_mat_f32_t a = {VIS_NS, VIS_NS, {{0.0f}}}, b = {VIS_NS, 1u, {{0.0f}}}, v;
    float l[VIS_NS][VIS_NS];
    vis_interaction_f32(self->cfg.kind, xy, z, l);
    for (unsigned i = 0; i < VIS_NS; ++i) {
        float e = s[i] - sh[i];
        if (self->cfg.kind == vis_segment && i == 3u) { /* an angle: the short way round */
            e = e > PI_F ? e - 2.0f * PI_F : e < -PI_F ? e + 2.0f * PI_F : e;
        }
        self->e[i] = e;
        b.m[i][0] = self->cfg.k[i] * e;
        for (unsigned j = 0; j < VIS_NS; ++j) {
            a.m[i][j] = l[i][j];
        }
    }
    if (kin_solve_f32(&a, &b, &v) != kin_ok) {
        self->held++;
        return vis_err_singular;
    }
    const float vx = v.m[0][0], vy = v.m[1][0], vz = v.m[2][0], wz = v.m[3][0];
    const float ox = self->x[0], oy = self->x[1];
    /* x^' = Gamma(o^) v, Gamma = [-I s_3(o); 0 -1], s_3(o) = [o_y -o_x 0] */
    self->x[0] += self->cfg.dt_s * (-vx + oy * wz);
    self->x[1] += self->cfg.dt_s * (-vy - ox * wz);
    self->x[2] += self->cfg.dt_s * (-vz);
    self->x[3] += self->cfg.dt_s * (-wz);
    return vis_ok;
}

float vis_wrap_pi_f32(float a)
{
    return a > PI_F ? a - 2.0f * PI_F : a <= -PI_F ? a + 2.0f * PI_F : a;
}

void vis_cam_jacobian_f32(float phi, const kin_mat_f32_t *ja, float jc[VIS_NS][VIS_NS])
{
    const float c = cosf(phi), s = sinf(phi);
    for (unsigned j = 0; j < VIS_NS; ++j) {
        jc[0][j] = c * ja->m[0][j] + s * ja->m[1][j]; /* R_z(phi)^T p' */
        jc[1][j] = -s * ja->m[0][j] + c * ja->m[1][j];
        jc[2][j] = ja->m[2][j];
        jc[3][j] = ja->m[3][j];
    }
}

void vis_gamma_f32(const float o[3], float g[VIS_NS][VIS_NS])
{
    const float r[VIS_NS][VIS_NS] = {{-1.0f, 0.0f, 0.0f, o[1]},
                                     {0.0f, -1.0f, 0.0f, -o[0]},
                                     {0.0f, 0.0f, -1.0f, 0.0f},
                                     {0.0f, 0.0f, 0.0f, -1.0f}};
    for (unsigned i = 0; i < VIS_NS; ++i) {
        for (unsigned j = 0; j < VIS_NS; ++j) {
            g[i][j] = r[i][j];
        }
    }
}
