/*
 * tests/common/joint_ref.h - the sampled loop of the manual's independent-joint schemes
 * (Problems 8.4, 8.5, 8.6, with the 8.7 feedforward), written from the manual's block diagrams
 * and the stated sampling, in double: the reference of tests/loop/test_conf_joint.c.
 *
 * It shares no code with firmware/ or host_sim/. What it is made of, and where each piece comes
 * from:
 *   - the drive M(s) = k_m / (s (1 + s T_m)) (manual 8.4) under a zero-order hold of period T:
 *     its exact discrete equivalent, with a = exp(-T/T_m),
 *       omega_(k+1) = a omega_k + k_m (1 - a) v_k
 *       theta_(k+1) = theta_k + T_m (1 - a) omega_k + k_m (T - T_m (1 - a)) v_k
 *     (the solution of the two linear ODEs over one period with v constant);
 *   - the sensors sampled at the start of the period that uses them: an absolute encoder of
 *     `abs_bits` bits and an incremental one of `incr_cpr` counts per turn, each reading the
 *     count of the last disc edge passed (floor(theta / LSB)); the velocity is the backward
 *     difference of the incremental count over one period (a counter read at 1 kHz);
 *   - each PI C(s) = K (1 + s T_i)/s of the manual (k_TP = k_TV = k_TA = 1) with a zero-order hold
 *     on its input (manual Solution 8.11: "the PI block is discretized assuming a zero-order hold
 *     on the inputs"): u_k = K T_i e_k + x_k, x_(k+1) = x_k + K T e_k (the integral of a held e);
 *   - the acceleration of Fig. 8.11, k_f s/(s + k_f) of the velocity, pole-matched with unit gain
 *     at low frequency: a_k = (b/T)(w_k - f_k), f_(k+1) = f_k + b (w_k - f_k), b = 1 - exp(-k_f T)
 *     (the low-pass 1 - k_f/(s + k_f) inside it, its pole mapped to exp(-k_f T));
 *   - the 8.7 feedforward, from the manual's prefilters Theta'_r of Figs. 8.12-8.14 applied to the
 *     reference's exact derivatives (the trapezoid of book eq. 4.8, evaluated here).
 * The matrix form (joint_ref_matrix) of the same loop without quantization gives the exact
 * sampled-loop poles (eigenvalues), which the tests compare with the manual's continuous ones.
 * Header only (static inline); no allocation.
 */
#ifndef TESTS_COMMON_JOINT_REF_H
#define TESTS_COMMON_JOINT_REF_H

#include <math.h>
#include <stddef.h>

typedef struct {
    int scheme;           /* 4, 5 or 6: Problem 8.4, 8.5, 8.6 */
    double km, tm;        /* drive k_m rad/(V s), T_m s */
    double kp, tp;        /* 8.4: K_P, T_P; 8.5/8.6: K_P (tp unused) */
    double kv, ka, kf;    /* K_V (T_V = T_m), K_A (T_A = T_m), k_f rad/s */
    double t;             /* sampling period, s */
    unsigned abs_bits;    /* 0: no quantization (exact angle) */
    double incr_cpr;      /* 0: no quantization (exact backward difference) */
    int ff;               /* 1: the 8.7 feedforward */
    /* reference: a step (tf <= 0) from q_i to q_f at t0, or the trapezoid of eq. 4.8 */
    double q_i, q_f, t0, tf, qd_c;
} joint_ref_cfg_t;

/* q_d, qd_d, qdd_d at time t (book eq. 4.8; tc from eq. 4.7 with qd_c given). */
static inline void joint_ref_traj(const joint_ref_cfg_t *c, double t, double r[3])
{
    const double tau = t - c->t0;
    r[1] = r[2] = 0.0;
    if (c->tf <= 0.0) {
        r[0] = tau >= 0.0 ? c->q_f : c->q_i;
        return;
    }
    const double dq = c->q_f - c->q_i, sg = dq >= 0.0 ? 1.0 : -1.0;
    const double vc = sg * fabs(c->qd_c), tc = (-dq + vc * c->tf) / vc, acc = vc / tc;
    if (tau < 0.0) { /* eq. 4.8's intervals are closed at 0, t_c and t_f */
        r[0] = c->q_i;
    } else if (tau <= tc) {
        r[0] = c->q_i + 0.5 * acc * tau * tau, r[1] = acc * tau, r[2] = acc;
    } else if (tau <= c->tf - tc) {
        r[0] = c->q_i + acc * tc * (tau - 0.5 * tc), r[1] = vc;
    } else if (tau <= c->tf) {
        const double u = c->tf - tau;
        r[0] = c->q_f - 0.5 * acc * u * u, r[1] = acc * u, r[2] = -acc;
    } else {
        r[0] = c->q_f;
    }
}

typedef struct {
    double th, om;  /* plant: theta, omega */
    double x;       /* PI integrator */
    double cnt_prev; /* last incremental count (or exact angle) */
    double f;       /* acceleration filter state */
    int first;      /* 1 before the first sample: velocity 0 (no previous count) */
} joint_ref_state_t;

#define JOINT_REF_TWO_PI 6.283185307179586476925287

static inline double joint_ref_quant(double v, double lsb)
{
    return lsb > 0.0 ? floor(v / lsb) * lsb : v;
}

/* One period k: sample, control law, plant over the period. Returns the voltage applied. */
static inline double joint_ref_step(const joint_ref_cfg_t *c, joint_ref_state_t *s, long k)
{
    const double t = c->t;
    const double lsb_abs = c->abs_bits ? JOINT_REF_TWO_PI / ldexp(1.0, (int)c->abs_bits) : 0.0;
    const double lsb_inc = c->incr_cpr > 0.0 ? JOINT_REF_TWO_PI / c->incr_cpr : 0.0;
    double r[3];
    joint_ref_traj(c, (double)k * t, r);
    const double thq = joint_ref_quant(s->th, lsb_abs);
    const double cnt = joint_ref_quant(s->th, lsb_inc);
    const double w = s->first ? 0.0 : (cnt - s->cnt_prev) / t;
    s->cnt_prev = cnt;
    const double ff = c->ff ? 1.0 : 0.0;
    double e, ki, u_ff = 0.0;
    switch (c->scheme) {
    case 4: /* Fig. 8.12: Theta'_r = (1 + s^2 (1 + s T_m)/(k_m K_P (1 + s T_P))) Theta_d, i.e.
             * (s + T_m s^2)/k_m Theta_d at the PI's output */
        e = r[0] - thq;
        ki = c->kp * c->tp;
        u_ff = ff * (r[1] + c->tm * r[2]) / c->km;
        break;
    case 5: /* Fig. 8.13: Theta'_r = (1 + s/K_P + s^2/(k_m K_P K_V)) Theta_d */
        e = c->kp * (r[0] - thq) + (ff * r[1] - w) + ff * r[2] / (c->km * c->kv);
        ki = c->kv * c->tm;
        break;
    default: { /* Fig. 8.14: Theta'_r = (1 + s/K_P + (1 + k_m K_A) s^2/(k_m K_P K_V K_A)) Theta_d */
        const double b = 1.0 - exp(-c->kf * t);
        const double a = s->first ? 0.0 : (b / t) * (w - s->f);
        s->f = s->first ? w : s->f + b * (w - s->f);
        e = c->kv * (c->kp * (r[0] - thq) + (ff * r[1] - w)) +
            ff * (1.0 + 1.0 / (c->km * c->ka)) * r[2] - a;
        ki = c->ka * c->tm;
        break;
    }
    }
    const double k_int = c->scheme == 4 ? c->kp : (c->scheme == 5 ? c->kv : c->ka);
    const double v = ki * e + s->x + u_ff;
    s->x += k_int * t * e;
    s->first = 0;
    const double ea = exp(-t / c->tm);
    const double th1 = s->th + c->tm * (1.0 - ea) * s->om + c->km * (t - c->tm * (1.0 - ea)) * v;
    s->om = ea * s->om + c->km * (1.0 - ea) * v;
    s->th = th1;
    return v;
}

/* n periods from rest at theta = q_i; y[k] = theta at the start of period k, the instant its
 * sensors are read (the true angle that the harness reports after harness_step k). */
static inline void joint_ref_run(const joint_ref_cfg_t *c, size_t n, double *y)
{
    joint_ref_state_t s = {c->q_i, 0.0, 0.0, 0.0, 0.0, 1};
    s.cnt_prev = joint_ref_quant(c->q_i, c->incr_cpr > 0.0 ? JOINT_REF_TWO_PI / c->incr_cpr : 0.0);
    for (size_t k = 0; k < n; ++k) {
        y[k] = s.th;
        (void)joint_ref_step(c, &s, (long)k);
    }
}

/* The same loop without quantization and without reference as x_(k+1) = M x_k, state
 * [theta, omega, x, theta_(k-1), f] (the first 3, 4 or 5 for schemes 4, 5, 6); returns the
 * dimension. Its eigenvalues are the exact sampled-loop poles z. */
static inline unsigned joint_ref_matrix(const joint_ref_cfg_t *c, double m[5][5])
{
    const unsigned n = c->scheme == 4 ? 3u : (c->scheme == 5 ? 4u : 5u);
    const double t = c->t, ea = exp(-t / c->tm);
    const double b1 = c->tm * (1.0 - ea), c1 = c->km * (t - c->tm * (1.0 - ea)),
                 c2 = c->km * (1.0 - ea);
    double e[5] = {0}, u[5] = {0}, kint, ki;
    double wv[5] = {0}; /* the velocity (theta_k - theta_(k-1))/T as a row */
    wv[0] = 1.0 / t;
    wv[3] = -1.0 / t;
    if (c->scheme == 4) {
        e[0] = -1.0;
        ki = c->kp * c->tp, kint = c->kp;
    } else if (c->scheme == 5) {
        e[0] = -c->kp - wv[0], e[3] = -wv[3];
        ki = c->kv * c->tm, kint = c->kv;
    } else {
        const double b = 1.0 - exp(-c->kf * t);
        for (unsigned i = 0; i < 5; ++i) {
            const double a = (b / t) * (wv[i] - (i == 4 ? 1.0 : 0.0));
            e[i] = c->kv * ((i == 0 ? -c->kp : 0.0) - wv[i]) - a;
        }
        ki = c->ka * c->tm, kint = c->ka;
    }
    for (unsigned i = 0; i < n; ++i) {
        u[i] = ki * e[i] + (i == 2 ? 1.0 : 0.0);
    }
    for (unsigned i = 0; i < 5; ++i) {
        for (unsigned j = 0; j < 5; ++j) {
            m[i][j] = 0.0;
        }
    }
    for (unsigned j = 0; j < n; ++j) {
        m[0][j] = (j == 0 ? 1.0 : 0.0) + (j == 1 ? b1 : 0.0) + c1 * u[j];
        m[1][j] = (j == 1 ? ea : 0.0) + c2 * u[j];
        m[2][j] = (j == 2 ? 1.0 : 0.0) + kint * t * e[j];
    }
    if (n >= 4u) {
        m[3][0] = 1.0;
    }
    if (n == 5u) {
        const double b = 1.0 - exp(-c->kf * t);
        for (unsigned j = 0; j < 5; ++j) {
            m[4][j] = (j == 4 ? 1.0 : 0.0) + b * (wv[j] - (j == 4 ? 1.0 : 0.0));
        }
    }
    return n;
}

/* Coefficients p of det(zI - M) = z^n + p[0] z^(n-1) + ... + p[n-1] (Faddeev-LeVerrier). */
static inline void joint_ref_charpoly(unsigned n, double m[5][5], double p[5])
{
    double mk[5][5], t[5][5];
    for (unsigned i = 0; i < n; ++i) {
        for (unsigned j = 0; j < n; ++j) {
            mk[i][j] = m[i][j];
        }
    }
    for (unsigned k = 1; k <= n; ++k) {
        double tr = 0.0;
        for (unsigned i = 0; i < n; ++i) {
            tr += mk[i][i];
        }
        p[k - 1] = -tr / (double)k;
        if (k == n) {
            break;
        }
        for (unsigned i = 0; i < n; ++i) { /* t = M (mk + p_(k-1) I) */
            for (unsigned j = 0; j < n; ++j) {
                double acc = 0.0;
                for (unsigned l = 0; l < n; ++l) {
                    acc += m[i][l] * (mk[l][j] + (l == j ? p[k - 1] : 0.0));
                }
                t[i][j] = acc;
            }
        }
        for (unsigned i = 0; i < n; ++i) {
            for (unsigned j = 0; j < n; ++j) {
                mk[i][j] = t[i][j];
            }
        }
    }
}

#endif /* TESTS_COMMON_JOINT_REF_H */
