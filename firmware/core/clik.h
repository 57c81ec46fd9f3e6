/*
 * clik.h - closed-loop inverse kinematics (book Sect. 3.7), one Euler step per control period
 * (float, C99): a reference generator that turns a desired operational-space trajectory x_d(t),
 * xdot_d(t) into joint positions q and velocities qdot, with the direct kinematics of
 * firmware/core/kin.h closing the loop on e = x_d - x(q). Problems 3.21 and 3.22 of the manual.
 *
 * Laws (K = diag(k_1 .. k_r) > 0, e_k = x_d,k - x(q_k), q_(k+1) = q_k + dt qdot_k (a compensated
 * sum, clik_f32_t.q_c): the manual's
 * block diagrams integrate qdot, Figs. S3.3, S3.6, S3.8):
 *   clik_planar_pinv      n-link planar arm (2 <= n <= KIN_MAX_JOINTS), task = the tip position
 *                         (r = 2), eq. (3.72) with the null-space velocity of (3.55):
 *                           qdot = J^+ (xdot_d + K e) + (I - J^+ J) qdot_0,
 *                           qdot_0 = k_0 (dw/dq)^T,
 *                         w the distance from a circular obstacle (Solution 3.9, kin.h) and
 *                         k_0 >= 0 (k_0 = 0: the unconstrained case). Problem 3.21: n = 3,
 *                         K = diag{500, 500}, k_0 = 35.
 *   clik_scara_inverse    SCARA, x = [p_x p_y p_z phi] (r = n = 4), eq. (3.70) with the analytical
 *                         Jacobian (S3.3): qdot = J_A^-1 (xdot_d + K e). Problem 3.22 a.
 *   clik_scara_transpose  the same arm and task, eq. (3.76): qdot = J_A^T K e. Problem 3.22 b,
 *                         K = diag{500, 500, 500, 100} for both.
 * Error dynamics: with J of full row rank, J qdot = xdot_d + K e for the pinv (the null-space term
 * included: J (I - J^+ J) = 0) and inverse laws, so e_(k+1) = (I - K dt) e_k + O(dt^2): stable iff
 * k_i dt < 2 (a monotone decay iff k_i dt < 1). The transpose law gives e_(k+1) = (I - dt J J^T K)
 * e_k + dt xdot_d + O(dt^2), stable iff dt lambda_max(J J^T K) < 2; clik_init_f32 checks a bound
 * of it that holds at every posture (see there). Its error during motion is bounded as in
 * Solution 3.15, ||e|| <= ||xdot_d||_max lambda_max(K) / (sigma_r^2(J_A) lambda_min^2(K)).
 *
 * The desired trajectory comes from the caller (e.g. traj_harmonic_f32 of traj.h, the law of both
 * problems). State: one caller-owned clik_f32_t (configuration, q, counters); no heap, stdio or
 * global state. clik_init_f32 validates and returns a status; clik_step_f32 never leaves q
 * invalid: a singular Jacobian or a non-finite input holds q (qdot = 0) and counts in self->err,
 * which the block never clears, and the status says which.
 *
 * Cost of one step (no heap; stack under 1 KB, the pinv law's path the deepest): pinv, n = 3:
 * 3 sine-cosine pairs, the distance and its gradient (~80 flops), a 2 x 2 solve; SCARA: 2
 * sine-cosine pairs and (inverse) a 4 x 4 solve with partial pivoting (~70 multiply-adds, 4
 * divisions) or (transpose) 16 multiply-adds.
 */
#ifndef FIRMWARE_CORE_CLIK_H
#define FIRMWARE_CORE_CLIK_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/core/kin.h"

/* Task-space dimension r: 2 (the planar tip position) or 4 (the SCARA's x). */
#define CLIK_MAX_TASK 4u

typedef enum {
    clik_ok = 0,
    clik_err_null = 1,     /* a pointer argument is NULL (nothing changed) */
    clik_err_param = 2,    /* init: a kind, size, length, gain, dt or q_0 out of range */
    clik_err_unstable = 3, /* init: the gains and dt fail the Euler stability condition */
    clik_err_singular = 4, /* step: J (J J^T for pinv) singular: q held, err.singular counted */
    clik_err_input = 5     /* step: x_d or xdot_d not finite: q held, err.input counted */
} clik_status_t;

typedef enum {
    clik_planar_pinv = 0,     /* Problem 3.21, eq. (3.72) with (3.55) */
    clik_scara_inverse = 1,   /* Problem 3.22 a, eq. (3.70) */
    clik_scara_transpose = 2, /* Problem 3.22 b, eq. (3.76) */
    clik_kind_count           /* not a kind: the number of kinds */
} clik_kind_t;

typedef struct {
    clik_kind_t kind;
    float dt_s;              /* integration step = control period, 0 < dt <= 1 s */
    float k[CLIK_MAX_TASK];  /* K = diag(k[0..r-1]), 1/s, each finite and > 0 */
    /* clik_planar_pinv only */
    kin_planar_f32_t planar; /* n = 2..KIN_MAX_JOINTS links (kin_planar_init_f32) */
    bool has_obstacle;       /* compute the obstacle distance each step (reported in out) */
    kin_circle_f32_t obstacle;
    float k0;                /* null-space gain of (3.55), finite, >= 0, rad^2/(m s) (dw/dq in
                                m/rad to qdot_0 in rad/s); > 0 needs has_obstacle */
    /* clik_scara_* only */
    kin_scara_f32_t scara;   /* kin_scara_init_f32 */
} clik_cfg_t;

typedef struct {
    uint32_t singular; /* steps held because J was singular */
    uint32_t input;    /* steps held because x_d or xdot_d was not finite */
    uint32_t obstacle; /* steps without null-space term: the obstacle's centre on a link */
} clik_err_t;

/* Instance: caller-owned; fields read-only outside clik.c. */
typedef struct {
    clik_cfg_t cfg;
    unsigned n;              /* joints */
    unsigned r;              /* task dimension */
    float q[KIN_MAX_JOINTS]; /* the integrator's state q_k (rad; the SCARA's d3 in m) */
    float q_c[KIN_MAX_JOINTS]; /* its compensation: q_(k+1) = q_k + dt qdot_k is a compensated
                                  (Kahan) sum, so the posture does not drift by the rounding of
                                  4000 float additions (up to 1e-4 rad in Problem 3.22, with q
                                  near 1 rad and steps of 1e-3 rad: half an ulp each, biased by
                                  the smooth motion); its error stays near one ulp of q plus the
                                  products' rounding. A plant integrating the same velocities in
                                  double follows it to ~1e-7 rad. */
    clik_err_t err;
} clik_f32_t;

/* What one step gives: the new posture and the quantities of the old one, for logging. */
typedef struct {
    float q[KIN_MAX_JOINTS];    /* q_(k+1) = q_k + dt qdot_k */
    float qdot[KIN_MAX_JOINTS]; /* qdot_k (0 when the step was held) */
    float x[CLIK_MAX_TASK];     /* x(q_k) */
    float e[CLIK_MAX_TASK];     /* e_k = x_d,k - x(q_k) */
    float dist_m;               /* has_obstacle: the distance w(q_k) of Solution 3.9, else 0 */
} clik_out_f32_t;

/* Validates cfg and sets q = q_0 (n entries: cfg->planar.n, or 4 for the SCARA) and the counters
 * to 0. clik_err_param: kind out of range, dt not in (0, 1], a gain k_i (i < r) not finite or
 * <= 0, the arm's sizes or lengths invalid (as kin_*_init_f32 checks them), k0 not finite or < 0,
 * k0 > 0 without an obstacle, an obstacle with a non-finite centre or R < 0, q_0 not finite.
 * clik_err_unstable: pinv and inverse, some k_i dt >= 2; transpose,
 *   dt (max(k_1, k_2) ((a1 + a2)^2 + a2^2) + k_3 + 3 k_4) >= 2,
 * which bounds dt lambda_max(J_A J_A^T K) at every posture (the trace of K^1/2 J_A J_A^T K^1/2:
 * rows 1, 2 of J_A have squared norms summing to |p|^2 + a2^2, rows 3, 4 have 1 and 3). Problem
 * 3.22 with a1 = a2 = 0.5 m, dt = 1 ms: 1.425. self unchanged on an error. */
clik_status_t clik_init_f32(clik_f32_t *self, const clik_cfg_t *cfg, const float *q_0);

/* q = q_0 (finite, n entries); the counters are kept. clik_err_param for a non-finite q_0. */
clik_status_t clik_reset_f32(clik_f32_t *self, const float *q_0);

/* One period: e_k from x_d (r entries) and x(q_k), qdot_k by the configured law with xdot_d (r
 * entries; the transpose law reads it only for the finiteness check), q_(k+1) = q_k + dt qdot_k
 * into self->q and out. Returns clik_ok; or, with q held (out->q = q_k, out->qdot = 0) and the
 * counter incremented: clik_err_input (x_d or xdot_d not finite; out->x, e, dist_m are 0) or
 * clik_err_singular (the law's solve refused J, or gave a non-finite qdot; out->x, e, dist_m are
 * those of q_k); or clik_err_null (nothing done). An obstacle gradient that is undefined (the
 * centre on a link) drops the null-space term for that step and counts err.obstacle; the status
 * stays clik_ok. */
clik_status_t clik_step_f32(clik_f32_t *self, const float *x_d, const float *xdot_d,
                            clik_out_f32_t *out);

#endif /* FIRMWARE_CORE_CLIK_H */
