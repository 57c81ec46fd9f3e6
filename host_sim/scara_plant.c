/* scara_plant.c - see scara_plant.h. */
#include "host_sim/scara_plant.h"

#include <math.h>
#include <stddef.h>

int scara_plant_check(const arm2_plant_params_t *arm, const scara_last_link_t *last)
{
    arm2_plant_params_t p = *arm;
    arm2_plant_t tmp;
    p.m_load_kg = 0.0;
    if (arm2_plant_init(&tmp, &p, arm2_plant_drive_torque, NULL) != 0) {
        return -1;
    }
    return (isfinite(last->m_l3_kg) && last->m_l3_kg > 0.0 && isfinite(last->i_l4_kgm2) &&
            last->i_l4_kgm2 > 0.0 && isfinite(last->f_v3_n_s_m) && last->f_v3_n_s_m >= 0.0 &&
            isfinite(last->f_v4_nm_s_rad) && last->f_v4_nm_s_rad >= 0.0)
               ? 0
               : -1;
}

void scara_plant_pose(double a1_m, double a2_m, const double q[4], double x[4])
{
    x[0] = a1_m * cos(q[0]) + a2_m * cos(q[0] + q[1]);
    x[1] = a1_m * sin(q[0]) + a2_m * sin(q[0] + q[1]);
    x[2] = q[2];
    x[3] = q[0] + q[1] + q[3];
}

void scara_plant_inertia(const arm2_plant_params_t *p, const scara_last_link_t *l,
                         const double q[4], double b[4][4])
{
    const double c2 = cos(q[1]);
    const double a1 = p->a1_m, a2 = p->a2_m, l1 = p->l1_m, l2 = p->l2_m, m3 = l->m_l3_kg;
    const double i4 = l->i_l4_kgm2;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            b[i][j] = 0.0;
        }
    }
    b[0][0] = p->i_l1_kgm2 + p->m_l1_kg * l1 * l1 + p->k_r1 * p->k_r1 * p->i_m1_kgm2 +
              p->i_l2_kgm2 + p->m_l2_kg * (a1 * a1 + l2 * l2 + 2.0 * a1 * l2 * c2) +
              p->i_m2_kgm2 + p->m_m2_kg * a1 * a1 + m3 * (a1 * a1 + a2 * a2 + 2.0 * a1 * a2 * c2) +
              i4;
    b[0][1] = p->i_l2_kgm2 + p->m_l2_kg * (l2 * l2 + a1 * l2 * c2) + p->k_r2 * p->i_m2_kgm2 +
              m3 * (a2 * a2 + a1 * a2 * c2) + i4;
    b[1][1] = p->i_l2_kgm2 + p->m_l2_kg * l2 * l2 + p->k_r2 * p->k_r2 * p->i_m2_kgm2 +
              m3 * a2 * a2 + i4;
    b[1][0] = b[0][1];
    b[0][3] = b[3][0] = i4;
    b[1][3] = b[3][1] = i4;
    b[2][2] = m3;
    b[3][3] = i4;
}

void scara_plant_bias(const arm2_plant_params_t *p, const scara_last_link_t *l, const double q[4],
                      const double qd[4], double h[4])
{
    const double k = -(p->m_l2_kg * p->l2_m + l->m_l3_kg * p->a2_m) * p->a1_m * sin(q[1]);
    h[0] = k * qd[1] * qd[0] + k * (qd[0] + qd[1]) * qd[1] + p->f_v_nm_s_rad[0] * qd[0];
    h[1] = -k * qd[0] * qd[0] + p->f_v_nm_s_rad[1] * qd[1];
    h[2] = l->f_v3_n_s_m * qd[2] - l->m_l3_kg * p->g_m_s2; /* g3 = -m_l3 g: z_0 down (header) */
    h[3] = l->f_v4_nm_s_rad * qd[3];
}

void scara_plant_accel(const arm2_plant_params_t *p, const scara_last_link_t *l,
                       const double q[4], const double qd[4], const double tau[4], double qdd[4])
{
    double b[4][4], h[4];
    scara_plant_inertia(p, l, q, b);
    scara_plant_bias(p, l, q, qd, h);
    qdd[2] = (tau[2] - h[2]) / b[2][2];
    /* joints 1, 2, 4: the 3 x 3 block of B by Cholesky (positive definite: a kinetic energy) */
    static const int ix[3] = {0, 1, 3};
    double a[3][3], r[3], lo[3][3] = {{0.0}};
    for (int i = 0; i < 3; ++i) {
        r[i] = tau[ix[i]] - h[ix[i]];
        for (int j = 0; j < 3; ++j) {
            a[i][j] = b[ix[i]][ix[j]];
        }
    }
    for (int j = 0; j < 3; ++j) {
        double d = a[j][j];
        for (int k = 0; k < j; ++k) {
            d -= lo[j][k] * lo[j][k];
        }
        lo[j][j] = sqrt(d);
        for (int i = j + 1; i < 3; ++i) {
            double s = a[i][j];
            for (int k = 0; k < j; ++k) {
                s -= lo[i][k] * lo[j][k];
            }
            lo[i][j] = s / lo[j][j];
        }
    }
    double y[3], x[3];
    for (int i = 0; i < 3; ++i) {
        double s = r[i];
        for (int k = 0; k < i; ++k) {
            s -= lo[i][k] * y[k];
        }
        y[i] = s / lo[i][i];
    }
    for (int i = 2; i >= 0; --i) {
        double s = y[i];
        for (int k = i + 1; k < 3; ++k) {
            s -= lo[k][i] * x[k];
        }
        x[i] = s / lo[i][i];
    }
    qdd[0] = x[0];
    qdd[1] = x[1];
    qdd[3] = x[2];
}
