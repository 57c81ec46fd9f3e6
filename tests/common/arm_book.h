/*
 * tests/common/arm_book.h - the two-link planar arm of the book (Siciliano et al., Sect. 7.3.2 and
 * the Sect. 8.7 data), written here in double from the book's formulas, independently of
 * firmware/core/arm2.c and host_sim/arm2_plant.c: the references of the conformance tests
 * (tests/loop/test_conf_model.c, test_conf_op_space.c). Header only (static inline).
 */
#ifndef TESTS_COMMON_ARM_BOOK_H
#define TESTS_COMMON_ARM_BOOK_H

#include <math.h>

#include "firmware/core/arm2.h"

/* Inertia matrix with payload m_L at the tip (the motors' rotors included, book eq. 7.82 with
 * Sect. 8.7's data): b11, b12, b22 in kg m^2. */
static inline void book_inertia(const arm2_params_t *pf, double q2, double b[2][2])
{
    const double a1 = (double)pf->a1_m;
    const double a2 = (double)pf->a2_m;
    const double l1 = (double)pf->l1_m;
    const double l2 = (double)pf->l2_m;
    const double m1 = (double)pf->m_l1_kg;
    const double m2 = (double)pf->m_l2_kg;
    const double ml = (double)pf->m_load_kg;
    const double kr1 = (double)pf->k_r1;
    const double kr2 = (double)pf->k_r2;
    const double im1 = (double)pf->i_m1_kgm2;
    const double im2 = (double)pf->i_m2_kgm2;
    const double j2 = (double)pf->i_l2_kgm2 + m2 * l2 * l2 + ml * a2 * a2;
    const double s2 = m2 * l2 + ml * a2;
    const double c2 = cos(q2);
    b[0][0] = (double)pf->i_l1_kgm2 + m1 * l1 * l1 + kr1 * kr1 * im1 + im2 +
              (double)pf->m_m2_kg * a1 * a1 + (m2 + ml) * a1 * a1 + j2 + 2.0 * a1 * c2 * s2;
    b[0][1] = j2 + a1 * c2 * s2 + kr2 * im2;
    b[1][0] = b[0][1];
    b[1][1] = j2 + kr2 * kr2 * im2;
}

/* Tip Jacobian (book eq. 3.38): rows x, y; columns q1, q2. */
static inline void book_jacobian(const arm2_params_t *pf, const double q[2], double j[2][2])
{
    const double a1 = (double)pf->a1_m;
    const double a2 = (double)pf->a2_m;
    j[0][0] = -a1 * sin(q[0]) - a2 * sin(q[0] + q[1]);
    j[0][1] = -a2 * sin(q[0] + q[1]);
    j[1][0] = a1 * cos(q[0]) + a2 * cos(q[0] + q[1]);
    j[1][1] = a2 * cos(q[0] + q[1]);
}

/* Inverse kinematics (book Sect. 2.12.1) of tip p with the elbow angle's sign elbow (+1 / -1).
 * Returns 0, or -1 when p is out of reach. */
static inline int book_ik(const arm2_params_t *pf, const double p[2], double elbow, double q[2])
{
    const double a1 = (double)pf->a1_m;
    const double a2 = (double)pf->a2_m;
    const double c2 = (p[0] * p[0] + p[1] * p[1] - a1 * a1 - a2 * a2) / (2.0 * a1 * a2);
    if (c2 < -1.0 || c2 > 1.0) {
        return -1;
    }
    const double s2 = elbow * sqrt(1.0 - c2 * c2);
    q[1] = atan2(s2, c2);
    q[0] = atan2(p[1], p[0]) - atan2(a2 * s2, a1 + a2 * c2);
    return 0;
}

#endif /* TESTS_COMMON_ARM_BOOK_H */
