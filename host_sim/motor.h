/* DC servomotor with amplifier, optional current loop, saturations and gearbox.
 *
 * Model (Siciliano et al., Sect. 5.3 and Problems 5.1-5.3, Fig. 5.2):
 *   e     = v'_c - k_i i_a                        drive error (k_i = 0: no current feedback)
 *   u     = C_i(s) e                              C_i = 1            (motor_drive_voltage)
 *                                                 C_i = K_I(1+sT_I)/s (motor_drive_current_pi,
 *                                                                     Problem 5.3, continuous)
 *   v_amp = G_v / (1 + s T_v) u                   amplifier (T_v = 0: static gain)
 *   v_a   = sat(v_amp, +/- v_max_v)               armature voltage
 *   v_a   = R_a i_a + L_a di_a/dt + k_v w_m        armature circuit (L_a = 0: algebraic current)
 *   c_m   = k_t i_a                               electromagnetic torque, motor side
 *   I_m dw_m/dt = c_m - F_m w_m - c_r              rotor (standalone model only)
 *   gearbox: w_m = k_r qdot, theta_m = k_r q, joint torque tau = k_r c_m (ideal, lossless),
 *            a joint-side load torque tau_load acts on the rotor as c_r = tau_load / k_r.
 *
 * Current limit: the drive keeps |i_a| <= i_max_a. With L_a > 0 the armature voltage is
 * reduced (never beyond +/- v_max_v) so that di_a/dt does not push |i_a| further past the limit;
 * with L_a = 0 the algebraic current is clamped. Anti-windup: the PI integrator holds while the
 * voltage or the current is limited in the direction of the error (conditional integration).
 *
 * Two APIs on the same parameters:
 *  (a) standalone: motor_deriv() over state motor_nx (i_a, w_m, theta_m, v_amp, z_pi);
 *  (b) electrical part only, for motors inside an arm whose B(q) already holds the rotor
 *      inertias and whose friction model holds F_m: motor_elec_deriv() over state motor_ne
 *      (i_a, v_amp, z_pi), given the motor speed w_m; it returns the torque to apply.
 * Both are pure functions of (params, state, input): integrate them with any fixed-step RK4, holding
 * the inputs constant over a step (zero-order hold). Cost: O(1), a few tens of flops, no libm call.
 * Units: SI with suffixes. Angles and speeds on the motor side unless named _joint.
 */
#ifndef HOST_SIM_MOTOR_H
#define HOST_SIM_MOTOR_H

/** Drive controller C_i(s) between the drive error e = v'_c - k_i i_a and the amplifier input. */
typedef enum {
    motor_drive_voltage = 0,   /* C_i = 1: voltage drive (Problem 5.2 with k_i = 0) */
    motor_drive_current_pi = 1 /* C_i = K_I (1 + s T_I)/s: current loop (Problem 5.3) */
} motor_drive_t;

typedef struct {
    double r_a_ohm;          /* armature resistance, > 0 */
    double l_a_h;            /* armature inductance, >= 0 (0: algebraic current) */
    double k_v_v_s_rad;      /* back-emf constant, >= 0 */
    double k_t_nm_a;         /* torque constant, >= 0 */
    double i_m_kg_m2;        /* rotor inertia, > 0 (standalone model only) */
    double f_m_nm_s_rad;     /* viscous friction, motor side, >= 0 (standalone model only) */
    double g_v;              /* amplifier gain, V/V, > 0 */
    double t_v_s;            /* amplifier time constant, >= 0 (0: static gain) */
    motor_drive_t drive;     /* C_i(s) */
    double k_i_v_a;          /* current feedback (transducer) gain, V/A, >= 0 */
    double k_ci_1_s;         /* K_I of the PI, 1/s, > 0 when drive == motor_drive_current_pi */
    double t_ci_s;           /* T_I of the PI, s, >= 0 */
    double v_max_v;          /* armature voltage limit, > 0; use a large value for "none" */
    double i_max_a;          /* armature current limit, > 0; use a large value for "none" */
    double k_r;              /* gear ratio, motor/joint, > 0 (1: direct drive) */
} motor_params_t;

/** Standalone state indices (motor_deriv). */
enum motor_x {
    motor_x_i_a = 0,     /* armature current, A (unused, derivative 0, when L_a = 0) */
    motor_x_w_m = 1,     /* rotor speed, rad/s, motor side */
    motor_x_theta_m = 2, /* rotor angle, rad, motor side */
    motor_x_v_amp = 3,   /* amplifier output before saturation, V (unused when T_v = 0) */
    motor_x_z_pi = 4,    /* current-PI integrator state z = int e dt, V s (unused if not PI) */
    motor_nx = 5
};

/** Electrical-only state indices (motor_elec_deriv). */
enum motor_e {
    motor_e_i_a = 0,   /* armature current, A (unused, derivative 0, when L_a = 0) */
    motor_e_v_amp = 1, /* amplifier output before saturation, V (unused when T_v = 0) */
    motor_e_z_pi = 2,  /* current-PI integrator state, V s (unused if not PI) */
    motor_ne = 3
};

/** Algebraic outputs at one (state, input) point. */
typedef struct {
    double i_a_a;        /* armature current actually flowing, A */
    double v_a_v;        /* armature voltage after saturation and current limit, V */
    double c_m_nm;       /* electromagnetic torque k_t i_a, motor side, N m */
    double tau_joint_nm; /* k_r c_m, joint side, N m */
    int v_limited;       /* 1 when the voltage limit is active */
    int i_limited;       /* 1 when the current limit is active */
} motor_out_t;

/** Data of Problems 5.2/5.3 (docs/book-data.md "Ch. 5"): R_a = 0.2, L_a = 2 mH, k_v = k_t = 0.2,
 *  I_m = 0.0014, F_m = 0.01, G_v = 1, T_v = 0.1 ms, voltage drive, k_i = 0, no gear (k_r = 1),
 *  limits 1e9 (none). For Problem 5.3 set drive = motor_drive_current_pi, k_i_v_a = 1 (so
 *  G_v k_i = 1), k_ci_1_s = 21592, t_ci_s = 0.000416. Never fails. */
void motor_params_problem_5_2(motor_params_t *p);

/** Checks ranges listed in motor_params_t. Returns 0 when valid, -1 otherwise (p may be NULL). */
int motor_params_check(const motor_params_t *p);

/** Zero state (at rest, no current, empty integrator) for n doubles. */
void motor_state_zero(double *x, int n);

/** Standalone derivative. x, dx: motor_nx doubles. v_c_v: drive reference v'_c (V);
 *  tau_load_joint_nm: load torque on the joint side, opposing positive motion when positive
 *  (c_r = tau_load_joint_nm / k_r). out may be NULL. Cannot fail for checked params. */
void motor_deriv(const motor_params_t *p, const double *x, double v_c_v, double tau_load_joint_nm,
                 double *dx, motor_out_t *out);

/** Electrical-only derivative. x, dx: motor_ne doubles. w_m_rad_s: rotor speed, motor side
 *  (= k_r qdot, see motor_speed_from_joint). out receives the torque (may be NULL only if the
 *  caller does not need it). Cannot fail for checked params. */
void motor_elec_deriv(const motor_params_t *p, const double *x, double v_c_v, double w_m_rad_s,
                      double *dx, motor_out_t *out);

/** Outputs only (no derivative) of the electrical part: same as motor_elec_deriv's out. */
void motor_elec_output(const motor_params_t *p, const double *x, double v_c_v, double w_m_rad_s,
                       motor_out_t *out);

/** 1 when the electrical part is algebraic: L_a = 0, T_v = 0 and the voltage drive (no PI).
 *  Then motor_elec_deriv's derivatives are identically 0 (the motor_ne states never change) and
 *  the torque is a function of (v_c, w_m) alone: motor_elec_tau_algebraic. 0 otherwise. */
int motor_elec_is_algebraic(const motor_params_t *p);

/** Joint-side torque k_r k_t i_a of an algebraic drive (motor_elec_is_algebraic(p) == 1), with the
 *  same operations, limits and rounding as motor_elec_output's tau_joint_nm (motor.c elec(),
 *  algebraic branch with C_i = 1), so bit-identical to it. ~10 flops, no libm call; inline for
 *  the simulator's hot path. Undefined for a drive that is not algebraic. */
static inline double motor_elec_tau_algebraic(const motor_params_t *p, double v_c_v,
                                              double w_m_rad_s)
{
    const double emf = p->k_v_v_s_rad * w_m_rad_s;
    const double a = p->g_v * v_c_v;
    const double b = p->g_v * p->k_i_v_a;
    double i_a = (a - emf) / (p->r_a_ohm + b);
    const double v_cmd = a - b * i_a;
    const double v_a = v_cmd > p->v_max_v ? p->v_max_v : (v_cmd < -p->v_max_v ? -p->v_max_v : v_cmd);
    if (v_a < v_cmd || v_a > v_cmd) {
        i_a = (v_a - emf) / p->r_a_ohm;
    }
    if (i_a > p->i_max_a) {
        i_a = p->i_max_a;
    } else if (i_a < -p->i_max_a) {
        i_a = -p->i_max_a;
    }
    return p->k_r * (p->k_t_nm_a * i_a);
}

/** w_m = k_r qdot. */
double motor_speed_from_joint(const motor_params_t *p, double qdot_rad_s);

#endif /* HOST_SIM_MOTOR_H */
