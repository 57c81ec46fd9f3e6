/*
 * arm2.h - the controller's ESTIMATE of the two-link planar arm with motors (float, C99).
 *
 * Model: book Sect. 7.3.2 (two-link planar arm in the vertical x-y plane, gravity along -y,
 * motors on the joint axes, motor 2 carried by link 1 at distance a1), written in the
 * augmented-link form of the book (eq. 7.83) so that a tip payload only changes augmented link 2
 * (manual Problems 8.11 and 8.14). Equations of motion (joint side, N m):
 *
 *     B(q) qdd + C(q, qd) qd + g(q) = tau
 *
 *   b11 = I_l1 + m_l1 l1^2 + k_r1^2 I_m1 + I_m2 + m_m2 a1^2 + m2' a1^2 + J2' + 2 a1 c2 S2'
 *   b12 = J2' + a1 c2 S2' + k_r2 I_m2,      b22 = J2' + k_r2^2 I_m2
 *   C   = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]],  h = -a1 s2 S2'   (Christoffel form, eq. 7.45;
 *         with it Bdot - 2C is skew-symmetric, which the Slotine-Li regressor relies on)
 *   g1  = (m_l1 l1 + m_m2 a1 + m2' a1) g c1 + S2' g c12,   g2 = S2' g c12
 *
 * where augmented link 2 (link 2 + payload m_L at the tip) has mass m2' = m_l2 + m_L, first moment
 * about joint 2 S2' = m_l2 l2 + m_L a2 and moment of inertia about joint 2
 * J2' = I_l2 + m_l2 l2^2 + m_L a2^2. With m_L = 0 this is exactly the book's b_ij, h and g_i.
 *
 * Minimal parameterization (manual Problem 7.4, S7.2), pi[0..4]:
 *   pi1 = a1 m1 + m1 lC1 + a1 m2'      = m_l1 l1 + m_m2 a1 + (m_l2 + m_L) a1     [kg m]
 *   pi2 = a1 m1 lC1 + I1 + k_r1^2 I_m1 = I_l1 + m_l1 l1 (l1 - a1) + k_r1^2 I_m1  [kg m^2]
 *   pi3 = a2 m2' + m2 lC2              = m_l2 l2 + m_L a2                        [kg m]
 *   pi4 = a2 m2 lC2 + I2               = I_l2 + m_l2 l2 (l2 - a2)               [kg m^2]
 *   pi5 = I_m2                                                                 [kg m^2]
 * with augmented link i of the book: m1 = m_l1 + m_m2, m1 lC1 = m_l1 (l1 - a1),
 * I1 = I_l1 + m_l1 (l1 - a1)^2, m2 = m_l2, m2 lC2 = m_l2 (l2 - a2), I2 = I_l2 + m_l2 (l2 - a2)^2.
 * The payload changes only pi1 (+a1 m_L) and pi3 (+a2 m_L) (manual Problem 8.14).
 *
 * Regressor (manual Problem 8.14, Slotine-Li form): Y(q, qd, qd_r, qdd_r) pi
 *   = B(q) qdd_r + C(q, qd) qd_r + g(q). With qd_r = qd and qdd_r = qdd it is the S7.3 regressor.
 *
 * Conventions (docs/conventions.md): radians, SI, q2 relative to link 1, tip p = [x y] in the
 * base frame. Matrices are row-major 2x2 structs. No heap, stdio or global state; every function
 * is reentrant. Float precision: relative rounding error of each output ~ 10 FLT_EPSILON of the
 * sum of the magnitudes of its terms.
 *
 * Cost (Cortex-M4F, single precision FPU): every query is O(1) with at most 2 sinf/cosf pairs
 * (q1 and q1+q2 or q2) and < 60 flops; arm2_regressor_f32 is the largest (3 trig + ~40 flops).
 * A law that evaluates several queries at the same q computes the sines and cosines once
 * (arm2_trig_f32: 3 sinf/cosf pairs) and passes them to the *_trig_f32 forms, which call no
 * trigonometric function; each *_trig_f32 form returns bit for bit what its q form returns.
 */
#ifndef FIRMWARE_CORE_ARM2_H
#define FIRMWARE_CORE_ARM2_H

#define ARM2_N_PI 5 /* number of minimal dynamic parameters (Problem 7.4) */

typedef enum {
    arm2_ok = 0,
    arm2_err_null = 1,  /* a pointer argument was NULL */
    arm2_err_param = 2  /* a parameter is negative, non-finite, or a length/mass is not > 0 */
} arm2_status_t;

/* Physical parameters (book Sect. 7.3.2 / docs/book-data.md "Ch. 7"). All finite; lengths and
 * link masses > 0; inertias, motor masses, payload >= 0; gear ratios > 0; g >= 0. */
typedef struct {
    float a1_m, a2_m;           /* link lengths */
    float l1_m, l2_m;           /* joint-to-centre-of-mass distances along each link */
    float m_l1_kg, m_l2_kg;     /* link masses */
    float i_l1_kgm2, i_l2_kgm2; /* link inertias about their centre of mass (z axis) */
    float k_r1, k_r2;           /* gear ratios, q_motor = k_r q_joint (dimensionless) */
    float m_m1_kg, m_m2_kg;     /* motor masses (m_m1 sits on the fixed base: no effect) */
    float i_m1_kgm2, i_m2_kgm2; /* rotor inertias about their axes (motor side) */
    float m_load_kg;            /* tip payload (point mass at the tip of link 2) */
    float g_m_s2;               /* gravity acceleration, acting along -y */
} arm2_params_t;

typedef struct {
    float m[2][2]; /* row-major: m[row][col] */
} arm2_mat2_f32_t;

typedef struct {
    float y[2][ARM2_N_PI]; /* y[row][k], row = joint, k = parameter index (pi1 is k = 0) */
} arm2_regressor_f32_t;

/* Sines and cosines of the three angles the model uses, for one q (see arm2_trig_f32). */
typedef struct {
    float c1, s1;   /* cos q1, sin q1 */
    float c2, s2;   /* cos q2, sin q2 */
    float c12, s12; /* cos (q1 + q2), sin (q1 + q2), q1 + q2 rounded to float first */
} arm2_trig_f32_t;

/* Instance: parameters plus constants derived at init. Caller-owned; treat as opaque. */
typedef struct {
    arm2_params_t p;
    float b11_const; /* b11 terms independent of q2 (kg m^2) */
    float j2;        /* J2': inertia of augmented link 2 about joint 2 (kg m^2) */
    float s2;        /* S2': first moment of augmented link 2 about joint 2 (kg m) */
    float g1_coef;   /* (m_l1 l1 + m_m2 a1 + m2' a1) g  (N m) */
} arm2_f32_t;

/* Validates p (see arm2_params_t) and precomputes constants. On error self is left unchanged.
 * Returns arm2_ok, arm2_err_null or arm2_err_param. */
arm2_status_t arm2_init_f32(arm2_f32_t *self, const arm2_params_t *p);

/* Changes the payload estimate (kg, finite, >= 0), e.g. from an adaptive law. Returns arm2_ok,
 * arm2_err_null or arm2_err_param (self unchanged). */
arm2_status_t arm2_set_load_f32(arm2_f32_t *self, float m_load_kg);

/* Tip position p_m = [a1 c1 + a2 c12, a1 s1 + a2 s12] (m). */
void arm2_fk_f32(const arm2_f32_t *self, const float q_rad[2], float p_m[2]);

/* Geometric (= analytical, planar position) Jacobian J(q), dp = J dq (m/rad). */
void arm2_jacobian_f32(const arm2_f32_t *self, const float q_rad[2], arm2_mat2_f32_t *j);

/* Jdot(q, qd) qd (m/s^2), the velocity term of the tip acceleration pdd = J qdd + Jdot qd. */
void arm2_jdot_qd_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                      float jdqd_m_s2[2]);

/* Inertia matrix B(q) (kg m^2), symmetric positive definite for valid parameters. */
void arm2_inertia_f32(const arm2_f32_t *self, const float q_rad[2], arm2_mat2_f32_t *b);

/* Coriolis/centrifugal matrix C(q, qd) (N m s/rad), Christoffel form (see top). */
void arm2_coriolis_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                       arm2_mat2_f32_t *c);

/* Time derivative of B along the motion, Bdot(q, qd) = [[2h qd2, h qd2], [h qd2, 0]]. */
void arm2_inertia_dot_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                          arm2_mat2_f32_t *bdot);

/* Gravity torques g(q) (N m), gravity along -y. */
void arm2_gravity_f32(const arm2_f32_t *self, const float q_rad[2], float g_nm[2]);

/* tau = B(q) qdd + C(q, qd) qd + g(q) (N m), the full model (inverse dynamics). */
void arm2_inverse_dynamics_f32(const arm2_f32_t *self, const float q_rad[2],
                               const float qd_rad_s[2], const float qdd_rad_s2[2],
                               float tau_nm[2]);

/* Sines and cosines of q1, q2 and q1 + q2, computed once per period and shared by the
 * *_trig_f32 forms below (each is its q form above with t = arm2_trig_f32(q)). */
void arm2_trig_f32(const float q_rad[2], arm2_trig_f32_t *t);

/* The same with two sine-cosine pairs instead of three: s12 = s1 c2 + c1 s2 and
 * c12 = c1 c2 - s1 s2 (the angle sum formulas; each within ~2 ulp of sinf / cosf of q1 + q2, not
 * bit-equal to arm2_trig_f32). Cost on the Cortex-M4F: about one sincosf less (~130
 * instructions). The operational-space laws 8.15 / 8.16 use it. */
void arm2_trig_sum_f32(const float q_rad[2], arm2_trig_f32_t *t);

void arm2_fk_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, float p_m[2]);
void arm2_jacobian_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, arm2_mat2_f32_t *j);
void arm2_jdot_qd_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t,
                           const float qd_rad_s[2], float jdqd_m_s2[2]);
void arm2_inertia_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, arm2_mat2_f32_t *b);
void arm2_coriolis_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t,
                            const float qd_rad_s[2], arm2_mat2_f32_t *c);
void arm2_gravity_trig_f32(const arm2_f32_t *self, const arm2_trig_f32_t *t, float g_nm[2]);

/* Minimal parameters pi[0..4] of Problem 7.4 including the current payload (units at top). */
void arm2_pi_f32(const arm2_f32_t *self, float pi[ARM2_N_PI]);

/* Slotine-Li regressor of Problem 8.14: Y pi = B(q) qdd_r + C(q, qd) qd_r + g(q).
 * Uses only the kinematic parameters a1, a2, k_r2 and g of self. */
void arm2_regressor_f32(const arm2_f32_t *self, const float q_rad[2], const float qd_rad_s[2],
                        const float qd_r_rad_s[2], const float qdd_r_rad_s2[2],
                        arm2_regressor_f32_t *y);

/* Payload column of Problem 8.14: y_L = a1 Y[:,0] + a2 Y[:,2], so that the model with payload
 * m_L equals Y pi(m_L = 0) + m_L y_L (N m/kg). */
void arm2_load_regressor_f32(const arm2_f32_t *self, const arm2_regressor_f32_t *y,
                             float y_load[2]);

#endif /* FIRMWARE_CORE_ARM2_H */
