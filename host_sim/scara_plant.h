/* scara_plant.h - the simulator's SCARA of Problem 7.3 (double precision): the two-link planar
 * arm of Example 7.2 (links 1 and 2 with their motors: arm2_plant_params_t) moving in a
 * horizontal plane, plus the last link (links 3 and 4 as one rigid body of mass m_l3, its centre
 * of mass on the axis of joint 4, inertia I_l4 about it) that translates along joint 3 and turns
 * about joint 4; the motors of joints 3 and 4 of negligible mass and inertia (the manual's
 * assumptions). q = [theta1 theta2 d3 theta4] (rad, rad, m, rad).
 *
 * B(q) qdd + C(q, qd) qd + F_v qd + g = tau, with the manual's terms (Solution 7.3):
 *   b11 = I_l1 + m_l1 l1^2 + k_r1^2 I_m1 + I_l2 + m_l2 (a1^2 + l2^2 + 2 a1 l2 c2) + I_m2
 *         + m_m2 a1^2 + m_l3 (a1^2 + a2^2 + 2 a1 a2 c2) + I_l4
 *   b12 = I_l2 + m_l2 (l2^2 + a1 l2 c2) + k_r2 I_m2 + m_l3 (a2^2 + a1 a2 c2) + I_l4
 *   b22 = I_l2 + m_l2 l2^2 + k_r2^2 I_m2 + m_l3 a2^2 + I_l4
 *   b14 = b24 = b44 = I_l4, b33 = m_l3, every other element 0;
 *   C = [k qd2, k (qd1 + qd2), 0, 0; -k qd1, 0, 0, 0; 0; 0], k = -(m_l2 l2 + m_l3 a2) a1 s2;
 *   g = [0 0 g3 0]: gravity acts on joint 3 only. Sign: the frames of the manual's DH table have
 *   every joint axis pointing down (docs/kinematics.md: p_z = d3, z_0 down), so gravity pulls
 *   along +d3 and g3 = dU/dd3 = -m_l3 g (holding the last link takes tau3 = -m_l3 g). The
 *   manual prints g3 = m_l3 g, the sign of an upward z_0 (of g_0 = [0 0 -g] in eq. 7.39).
 * The arm's m_load_kg is not used (a payload is part of m_l3); friction F_v = diag(f_v): joints 1,
 * 2 the arm's f_v_nm_s_rad, joints 3, 4 f_v3_n_s_m, f_v4_nm_s_rad.
 * Forward dynamics: joint 3 is decoupled (b33 qdd3 = tau3 - f3 qd3 - g3); joints 1, 2, 4 solve
 * a 3 x 3 symmetric positive definite system by Cholesky. No heap, no state but the caller's. */
#ifndef HOST_SIM_SCARA_PLANT_H
#define HOST_SIM_SCARA_PLANT_H

#include "host_sim/arm2_plant.h"

typedef struct {
    double m_l3_kg;       /* last link's mass, > 0 */
    double i_l4_kgm2;     /* its inertia about the axis of joint 4, > 0 (joint 4's only
                             inertia: its motor is neglected) */
    double f_v3_n_s_m;    /* viscous friction of joint 3, >= 0 */
    double f_v4_nm_s_rad; /* of joint 4, >= 0 */
} scara_last_link_t;

#define SCARA_PLANT_NX 8 /* q1..q4, qd1..qd4 */

/* 0 when the arm (links 1, 2: arm2_plant_params_t's checks but m_load_kg) and the last link
 * are valid, else -1. */
int scara_plant_check(const arm2_plant_params_t *arm, const scara_last_link_t *last);

/* B(q), the full 4 x 4 (symmetric). */
void scara_plant_inertia(const arm2_plant_params_t *arm, const scara_last_link_t *last,
                         const double q[4], double b[4][4]);

/* C(q, qd) qd + F_v qd + g, the joint forces the motion and gravity take. */
void scara_plant_bias(const arm2_plant_params_t *arm, const scara_last_link_t *last,
                      const double q[4], const double qd[4], double h[4]);

/* The pose [p_x p_y p_z phi] of the SCARA of links a1, a2 at q (the manual's direct kinematics,
 * docs/kinematics.md): p_x = a1 c1 + a2 c12, p_y = a1 s1 + a2 s12, p_z = d3, phi = theta1 +
 * theta2 + theta4. Both SCARA kinds' truth. */
void scara_plant_pose(double a1_m, double a2_m, const double q[4], double x[4]);

/* qdd = B^-1 (tau - C qd - F_v qd - g). */
void scara_plant_accel(const arm2_plant_params_t *arm, const scara_last_link_t *last,
                       const double q[4], const double qd[4], const double tau[4],
                       double qdd[4]);

#endif /* HOST_SIM_SCARA_PLANT_H */
