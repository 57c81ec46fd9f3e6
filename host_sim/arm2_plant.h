/* arm2_plant.h - the simulator's own two-link planar arm (double precision).
 *
 * Written from the book's full inertia matrix of Sect. 7.3.2 as given in docs/book-data.md
 * (NOT from the minimal parameterization the controller uses), so that comparing the two is a
 * real check:
 *   b11 = I_l1 + m_l1 l1^2 + k_r1^2 I_m1 + I_l2 + m_l2 (a1^2 + l2^2 + 2 a1 l2 c2) + I_m2 + m_m2 a1^2
 *   b12 = I_l2 + m_l2 (l2^2 + a1 l2 c2) + k_r2 I_m2,   b22 = I_l2 + m_l2 l2^2 + k_r2^2 I_m2
 *   C   = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]], h = -m_l2 a1 l2 s2
 *   g1  = (m_l1 l1 + m_m2 a1 + m_l2 a1) g c1 + m_l2 l2 g c12,   g2 = m_l2 l2 g c12
 * plus the tip payload as a point mass m_L at the tip: B += m_L J^T J, C += m_L J^T Jdot,
 * g += m_L g J^T [0 1]^T. Equations of motion (joint side):
 *   B(q) qdd + C(q, qd) qd + F_v qd + g(q) = tau + J^T(q) f_tip
 * with f_tip the force the environment exerts on the tip (base frame, N).
 *
 * Drives: torque-controlled (Problem 8.12: the input is tau) or voltage-controlled (Problem 8.11:
 * the input is the drive reference voltage of motor i, host_sim/motor.h electrical part; joint
 * torque tau_i = k_ri k_t i_ai, back EMF on the motor speed k_ri qd_i). Rotor inertias are in
 * B; motor-side friction, if any, belongs in F_v (k_r^2 F_m on the joint side).
 *
 * State x (ARM2_PLANT_NX doubles): q1, q2 (rad), qd1, qd2 (rad/s), then motor_ne electrical
 * states of motor 1 and of motor 2 (unused, derivative 0, with the torque drive).
 * All functions are pure, O(1) (a few sin/cos, < 150 flops); no allocation. arm2_plant_accel and the
 * derivatives use the factors precomputed by arm2_plant_init (arm2_plant_pre_t); the
 * inertia/coriolis/gravity queries evaluate the term-by-term formulas above.
 * Trigonometry: every function but arm2_plant_energy takes sin/cos of q1 and q2 from one table
 * sincos (arm2_plant.c, host_sim/sincos_tab.h; < 1.5 ulp from the exact value, libm beyond
 * |q| >= 5e4 rad) and those of q1 + q2 by angle addition.
 */
#ifndef HOST_SIM_ARM2_PLANT_H
#define HOST_SIM_ARM2_PLANT_H

#include "host_sim/motor.h"

enum arm2_plant_x {
    arm2_plant_x_q1 = 0,
    arm2_plant_x_q2 = 1,
    arm2_plant_x_dq1 = 2,
    arm2_plant_x_dq2 = 3,
    arm2_plant_x_m1 = 4,                   /* motor 1 electrical state, motor_ne doubles */
    arm2_plant_x_m2 = 4 + motor_ne,        /* motor 2 electrical state */
    arm2_plant_nx = 4 + 2 * motor_ne
};

typedef enum {
    arm2_plant_drive_torque = 0, /* input: joint torques, N m (Problem 8.12) */
    arm2_plant_drive_voltage = 1 /* input: drive reference voltages v'_c, V (Problem 8.11) */
} arm2_plant_drive_t;

typedef struct {
    double a1_m, a2_m, l1_m, l2_m;     /* link lengths, centre-of-mass distances, > 0 / >= 0 */
    double m_l1_kg, m_l2_kg;           /* link masses, > 0 */
    double i_l1_kgm2, i_l2_kgm2;       /* link inertias about the centre of mass, >= 0 */
    double k_r1, k_r2;                 /* gear ratios, > 0 */
    double m_m1_kg, m_m2_kg;           /* motor masses, >= 0 */
    double i_m1_kgm2, i_m2_kgm2;       /* rotor inertias, >= 0 */
    double m_load_kg;                  /* tip payload, >= 0 */
    double g_m_s2;                     /* gravity along -y, >= 0 */
    double f_v_nm_s_rad[2];            /* joint-side viscous friction, >= 0 */
} arm2_plant_params_t;

/* Derived by arm2_plant_init from the term-by-term model (never set by hand): the configuration-
 * independent factors of the derivative's hot path. B(q) is affine in c2, C(q, qd) qd is
 * h s2 [-(2 qd1 qd2 + qd2^2), qd1^2] and g(q) is linear in c1 and c12 (payload included), so
 *   B = B_0 + c2 B_c2,  C qd = h s2 [-(2 qd1 qd2 + qd2^2), qd1^2],  g = [g_c1 c1 + g_c12 c12, g_c12 c12]
 * agree with arm2_plant_inertia/_coriolis/_gravity to rounding (a few ulp). */
typedef enum {
    arm2_plant_tau_torque = 0,    /* tau = u */
    arm2_plant_tau_algebraic = 1, /* voltage drive, both motors algebraic (motor_elec_is_algebraic) */
    arm2_plant_tau_dynamic = 2    /* voltage drive with motor electrical states */
} arm2_plant_tau_mode_t;

/* An algebraic motor (tau_mode algebraic), motor_elec_tau_algebraic's model with its division
 * factored out: i_a = ia_u v - ia_w qd (A, qd the joint speed), v_cmd = g_v v - b i_a; when
 * |v_cmd| > v_max the exact motor_elec_tau_algebraic is used, otherwise
 * tau = kt_kr sat(i_a, +/- i_max). Agrees with motor_elec_tau_algebraic to a few ulp of
 * k_r k_t (|g_v v| + |k_v k_r qd|) / (R_a + b) (tests/sim/test_sincos_tab.c). */
typedef struct {
    double ia_u_a_v;      /* g_v / (R_a + b), A/V */
    double ia_w_a_s_rad;  /* k_v k_r / (R_a + b), A s/rad (joint speed) */
    double g_v;           /* amplifier gain, V/V */
    double b_v_a;         /* g_v k_i, V/A */
    double v_max_v;       /* armature voltage limit, V */
    double i_max_a;       /* armature current limit, A */
    double kt_kr_nm_a;    /* k_r k_t, joint-side N m/A */
} arm2_plant_motor_pre_t;

typedef struct {
    double b11_0, b11_c2, b12_0, b12_c2, b22; /* kg m^2 */
    double h_kgm2;                            /* kg m^2 */
    double g_c1_nm, g_c12_nm;                 /* N m */
    arm2_plant_motor_pre_t motor[2];          /* with tau_mode algebraic only */
    arm2_plant_tau_mode_t tau_mode;
    int nx_active;                            /* see arm2_plant_nx_active */
} arm2_plant_pre_t;

typedef struct {
    arm2_plant_params_t p;
    arm2_plant_drive_t drive;
    motor_params_t motor[2];           /* used with the voltage drive; k_r = k_r1, k_r2 */
    arm2_plant_pre_t pre;              /* derived from p, drive, motor by arm2_plant_init */
} arm2_plant_t;

/* Tip force of the environment (N, base frame) at tip position p_m (m) and velocity v_m_s (m/s),
 * for arm2_plant_deriv_active. Must not keep the pointers. */
typedef void (*arm2_plant_tip_force_fn)(const void *ctx, const double p_m[2],
                                        const double v_m_s[2], double f_n[2]);

/* Book data (docs/book-data.md "Ch. 7"), no friction, m_L = 10 kg, g = 9.81. Never fails. */
void arm2_plant_params_book(arm2_plant_params_t *p);

/* Returns 0 when the ranges above hold (all finite), -1 otherwise (p may be NULL). */
int arm2_plant_params_check(const arm2_plant_params_t *p);

/* motors: two motor parameter sets for the voltage drive (their k_r is overwritten with
 * k_r1, k_r2), ignored (may be NULL) for the torque drive. Returns 0, or -1 on invalid input. */
int arm2_plant_init(arm2_plant_t *self, const arm2_plant_params_t *p, arm2_plant_drive_t drive,
                    const motor_params_t motors[2]);

void arm2_plant_fk(const arm2_plant_t *self, const double q_rad[2], double p_m[2]);
void arm2_plant_jacobian(const arm2_plant_t *self, const double q_rad[2], double j[2][2]);
/* Tip velocity J qd (m/s). */
void arm2_plant_tip_velocity(const arm2_plant_t *self, const double q_rad[2],
                             const double qd_rad_s[2], double v_m_s[2]);
void arm2_plant_inertia(const arm2_plant_t *self, const double q_rad[2], double b[2][2]);
void arm2_plant_coriolis(const arm2_plant_t *self, const double q_rad[2],
                         const double qd_rad_s[2], double c[2][2]);
void arm2_plant_gravity(const arm2_plant_t *self, const double q_rad[2], double g_nm[2]);

/* Forward dynamics: qdd = B^-1 (tau + J^T f_tip - C qd - F_v qd - g). f_tip may be NULL (0). */
void arm2_plant_accel(const arm2_plant_t *self, const double q_rad[2], const double qd_rad_s[2],
                      const double tau_nm[2], const double f_tip_n[2], double qdd_rad_s2[2]);

/* Kinetic + potential energy (J), potential 0 at y = 0 for every mass. */
double arm2_plant_energy(const arm2_plant_t *self, const double *x);

/* State derivative. u: torques (N m) or drive voltages (V) per the drive; f_tip may be NULL.
 * tau_out (may be NULL): the joint torques applied (= u with the torque drive). */
void arm2_plant_deriv(const arm2_plant_t *self, const double *x, const double u[2],
                      const double f_tip_n[2], double *dx, double tau_out_nm[2]);

/* The joint torques (N m) that arm2_plant_deriv applies at state x with input u (its tau_out),
 * without the dynamics: no trigonometry, no division on the common path. */
void arm2_plant_tau(const arm2_plant_t *self, const double *x, const double u[2],
                    double tau_nm[2]);

/* Number of leading state entries whose derivative can be non-zero: 4 (q, qd) with the torque
 * drive or with algebraic motors, arm2_plant_nx otherwise. The entries past it have derivative
 * 0 for ever, so an integrator may integrate only the first arm2_plant_nx_active(self). */
int arm2_plant_nx_active(const arm2_plant_t *self);

/* The simulator's hot path: arm2_plant_deriv restricted to the active states. Reads x and writes
 * dx only up to arm2_plant_nx_active(self) entries. tip_force (may be NULL: no force) is called
 * once with the tip position and velocity of x. Cost: one two-lane table sincos, ~60 flops, one
 * division (plus the motors' electrical derivatives with arm2_plant_tau_dynamic), ~220
 * instructions on x86-64. */
void arm2_plant_deriv_active(const arm2_plant_t *self, const double *x, const double u[2],
                             arm2_plant_tip_force_fn tip_force, const void *ctx, double *dx);

/* n_steps classic RK4 steps of h_s (host_sim/rk4.h) of arm2_plant_deriv_active over the 4
 * mechanical states of x, u held; bit-identical to rk4_step with that derivative, faster (state in
 * a local copy, derivative inlined, the input's drive factors computed once per call). Does
 * nothing unless arm2_plant_nx_active(self) == 4. */
void arm2_plant_rk4(const arm2_plant_t *self, double *x, const double u[2],
                    arm2_plant_tip_force_fn tip_force, const void *ctx, double h_s, int n_steps);

#endif /* HOST_SIM_ARM2_PLANT_H */
