/* pid: PI / PD / PID controller in position form, float (pid_f32_*) and fixed-point (pid_q16_16_*)
 * twins built from the same configuration (pid_cfg_t).
 *
 * Control law (both twins; e = sp - y, k = sample index, Ts = sample time):
 *   u_raw[k] = kp e[k] + I[k] + D[k]
 *   u[k]     = clamp(u_raw[k], u_min, u_max)
 *   I[k+1]   = clamp(I[k] + ki Ts e[k], u_min, u_max)      (skipped by anti-windup, see below)
 *   D[k]     = -kd ((1 - a) / Ts) (y[k] - z[k]),  z[k+1] = z[k] + (1 - a)(y[k] - z[k]),  a = exp(-Ts/Tf)
 * - I: ki/s discretized with a zero-order hold on e (exact for piecewise-constant e: the output at
 *   t = kTs uses the integral of e over [0, kTs), which does not contain e[k]).
 * - D: derivative on the measurement only (no kick on setpoint steps), filtered:
 *   -kd s / (1 + s Tf) Y(s), discretized as the difference of the zero-order-hold low-pass z
 *   (D[k] = -kd (z[k+1] - z[k]) / Ts, the scheme of firmware/core/dfilt.h): the pole a of the
 *   continuous block and its low-frequency gain (a ramp y = r t gives D = -kd r exactly). After a
 *   measurement step of height h at k0 from rest, D[k0 + n] = -(kd h / Ts)(1 - a) a^n, the average
 *   of the continuous response -(kd h / Tf) e^(-t/Tf) over the period that D is held. (Holding
 *   its samples, -(kd h / Tf) a^n, would scale the derivative by (Ts/Tf) / (1 - a): 1.05 at
 *   Tf = 10 Ts, 1.58 at Tf = Ts.)
 * - Textbook PI (Siciliano et al., C(s) = K (1 + sT)/s, Problems 5.3, 8.4, 8.5, 8.11, "PI discretized
 *   with zero-order hold"): C(s) = K T + K/s, so kp = K T, ki = K, kd = 0 (pid_cfg_textbook_pi).
 *   Difference equation: u[k] = K T e[k] + K Ts sum_{j<k} e[j].
 * - Anti-windup: conditional integration (clamping). The integrator is not updated when the raw
 *   output is above u_max and e > 0, or below u_min and e < 0 (integrating would push deeper into
 *   saturation); it is also kept inside [u_min, u_max]. Chosen over back-calculation because it has
 *   no extra tuning parameter (the textbook gains are used as printed), it is exact in fixed point
 *   (a comparison, no extra gain product) and it never changes the unsaturated behaviour.
 *   cfg.anti_windup = false gives the plain integrator (only for comparisons; the fixed twin still
 *   holds it inside the Q16.16 range).
 * - Feedforward (pid_*_step_ff): an additive term ff [u] computed by the caller (e.g. the
 *   computed-torque voltage of Problem 8.11 or the reference feedforward of Problem 8.7) enters
 *   BEFORE the clamp:  u_raw[k] = kp e[k] + I[k] + D[k] + ff[k],  u[k] = clamp(u_raw[k]), and the
 *   conditional integration tests this sum, so the integrator does not wind up while ff alone
 *   drives the output into a limit. The integrator's own clamp stays [u_min, u_max] (it does not
 *   depend on ff). pid_*_step(self, sp, y) is pid_*_step_ff with ff = 0, bit for bit. For a
 *   bumpless reset with feedforward pass u0 - ff0 to _reset.
 * - Signs: gains must be >= 0 (a reverse-acting loop negates its error outside).
 *
 * Units: e, sp, y in the caller's signal unit [e]; u in the actuator unit [u];
 *   kp [u/e], ki [u/(e s)], kd [u s/e], Tf, Ts in s.
 * Failure: init returns a status; step cannot fail: it clamps and counts in self->err, which the
 *   block never clears.
 */
#ifndef FIRMWARE_CORE_PID_H
#define FIRMWARE_CORE_PID_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/core/fixq.h"

typedef enum {
    pid_status_ok = 0,
    pid_status_bad_ts,     /* ts_s not finite or <= 0 */
    pid_status_bad_gain,   /* a gain negative, not finite, or out of the fixed twin's gain range */
    pid_status_bad_filter, /* kd > 0 with tf_s not finite or <= 0 */
    pid_status_bad_limits, /* u_min >= u_max, not finite, or (fixed twin) outside Q16.16 */
    pid_status_null        /* NULL argument */
} pid_status_t;

typedef struct {
    float kp;         /* proportional gain [u/e], >= 0 (0: no P term) */
    float ki;         /* integral gain [u/(e s)], >= 0 (0: no I term) */
    float kd;         /* derivative gain [u s/e], >= 0 (0: no D term) */
    float tf_s;       /* derivative filter time constant, s, > 0 when kd > 0 (e.g. Td/10, >= Ts) */
    float ts_s;       /* sample time, s, > 0 (1e-3 at 1 kHz) */
    float u_min;      /* output clamp [u], u_min < u_max */
    float u_max;
    bool anti_windup; /* true: conditional integration (use this); false: plain integrator */
} pid_cfg_t;

/* Counters, never cleared by the block (saturate at UINT32_MAX instead of wrapping). */
typedef struct {
    uint32_t sat_output;    /* steps whose output was clamped to [u_min, u_max] */
    uint32_t sat_integral;  /* steps whose integrator update was stopped or clamped (anti-windup) */
    uint32_t sat_arith;     /* fixed twin: internal arithmetic saturation (out-of-range signals) */
    uint32_t bad_input;     /* float twin: non-finite sp or y (the previous output was held) */
} pid_err_t;

/* Checks cfg against the rules of pid_cfg_t (the float twin's checks; the fixed twin adds its own). */
pid_status_t pid_cfg_check(const pid_cfg_t *cfg);

/* Fills cfg with the textbook PI K (1 + sT)/s: kp = K T, ki = K, kd = 0, anti_windup = true.
 * Gains of the manual: 8.4 K = 0.0013, T = 72 s; 8.5/8.11 velocity PI K = K_V, T = T_V = T_m = 7.2 s;
 * 5.3 current PI K = 21592, T = 0.000416 s. Returns pid_status_bad_gain if K < 0 or T < 0. */
pid_status_t pid_cfg_textbook_pi(pid_cfg_t *cfg, float k, float t_s, float ts_s, float u_min,
                                 float u_max);

/* ------------------------------------------------------------------ float twin */
typedef struct {
    pid_cfg_t cfg;
    float ki_ts;      /* ki * Ts */
    float kd_b_ts;    /* kd (1 - a) / Ts */
    float one_m_a;    /* 1 - exp(-Ts/Tf) */
    float integ;      /* I[k] [u] */
    float z;          /* filtered measurement [e] */
    float u_last;     /* last output [u] */
    pid_err_t err;
} pid_f32_t;

/* Checks cfg, stores it, zeroes err and resets to u0 = clamp(0), sp0 = y0 = 0. Uses expm1f once. */
pid_status_t pid_f32_init(pid_f32_t *self, const pid_cfg_t *cfg);
/* Bumpless reset: the next step with (sp0, y0) outputs exactly u0 (clamped to the limits):
 * I = clamp(u0 - kp (sp0 - y0)), z = y0 (so D = 0). err is kept. Non-finite arguments count as
 * bad_input and are replaced by 0. */
void pid_f32_reset(pid_f32_t *self, float u0, float sp0, float y0);
/* One sample. Returns u[k] in [u_min, u_max]. Non-finite sp or y: returns the previous output,
 * state unchanged, err.bad_input++. Cost: ~15 float operations, no libm. */
float pid_f32_step(pid_f32_t *self, float sp, float y);
/* One sample with feedforward ff [u] added before the clamp and the anti-windup test (see top).
 * Returns clamp(PID + ff). Non-finite sp, y or ff: as pid_f32_step (previous output held, state
 * unchanged, err.bad_input++). ff = 0 gives exactly pid_f32_step. Cost: one more add. */
float pid_f32_step_ff(pid_f32_t *self, float sp, float y, float ff);

/* ------------------------------------------------------------------ fixed-point twin
 * Signals sp, y, u, ff in Q16.16 (any value; [-32768, 32768) in their unit); e = sp - y saturates
 * to the Q16.16 range (counted in err.sat_arith: only when sp and y are far apart, beyond 32768).
 * Gains at one shared scale s (fixq.h "gains at a shared scale": int32 g_s = round(g 2^s), s
 * picked at init from kp, 2 ki Ts and kd (1 - a)/Ts, absolute error <= 2^-(s+1) per gain; s = 30
 * for gains below 0.5, one bit less per octave above). Every product is 32x32->64 (SMULL/SMLAL):
 *   P = kp_s e                       exact, Q16.16 at scale s
 *   I                                int64, Q16.16 at scale s (LSB 2^-(16+s): 2^-46 at s = 30)
 *   I += round((e ki_m) 2^-n_i)      ki Ts = ki_m 2^-(s + n_i), n_i in [1, 31] chosen at init so
 *                                    that ki_m keeps 30 significant bits (a slow integrator,
 *                                    8.4's ki Ts = 1.3e-6, neither stalls nor loses its gain
 *                                    precision); rounding <= 2^-(17+s) per step
 *   D = kd_s (y - z) 2^-31           (y - z) in Q17.47; z in Q17.47, z += (1 - a)_q31 (y - z)
 *   u = clamp(P + I - D + ff 2^s), rounded once to Q16.16 (<= 0.5 LSB, ties toward +inf).
 * Overflow: every term of the output sum is below 2^61 in magnitude (|e| <= 2^31, gains < 2^30,
 * |y - z| clamped to the Q16.16 range, I held in the Q16.16 range), so the sum cannot overflow
 * and needs no saturation; only e (above) and the integrator (below) saturate.
 * Error against a double evaluation of the same equations with the block's own gains
 * (pid_q16_16_gains_f64): output <= 0.5 LSB + k 2^-(17+s) after k integrator steps (+ the
 * derivative's 2^-47 per filter step). The gains differ from the float twin's by <= 2^-(s+1) (kp,
 * kd (1 - a)/Ts) and 2^-(s+n_i+1) (ki Ts, relative 2^-30), 1 - a by 2^-32. */
typedef struct {
    int32_t kp_s;         /* kp at scale s */
    int32_t kd_b_ts_s;    /* kd (1 - a) / Ts at scale s */
    int32_t ki_m;         /* ki Ts 2^(s + n_i) */
    int32_t one_m_a_q31;  /* 1 - a, Q1.31 (0 when there is no D term) */
    int32_t one_s;        /* 2^s (feedforward at scale s) */
    int32_t half_s;       /* 2^(s-1) (output rounding) */
    uint8_t s;            /* the shared scale, 1 .. 30 */
    uint8_t n_i;          /* extra shift of the integrator increment, 1 .. 31 */
    bool anti_windup;
    bool has_d;
    int64_t u_min_s;      /* limits, Q16.16 at scale s */
    int64_t u_max_s;
    int64_t i_min_s;      /* integrator bounds: the limits (anti-windup) or the Q16.16 range */
    int64_t i_max_s;
    uint64_t u_width_s;   /* u_max_s - u_min_s, i_max_s - i_min_s (one-comparison range tests) */
    uint64_t i_width_s;
    int64_t half_i;       /* 2^(n_i-1) (increment rounding; 64-bit: one load, no sign extension) */
    int64_t integ_s;      /* I[k], Q16.16 at scale s */
    int64_t z_q17_47;     /* filtered measurement */
    pid_err_t err;
} pid_q16_16_t;

/* The gains the fixed twin actually uses, as doubles (exact): kp, ki Ts, kd (1 - a)/Ts, 1 - a.
 * For references and reports. */
typedef struct {
    double kp, ki_ts, kd_b_ts, one_m_a;
} pid_q16_16_gains_t;
pid_q16_16_gains_t pid_q16_16_gains_f64(const pid_q16_16_t *self);

/* Same checks as pid_f32_init, plus: kp, 2 ki Ts, kd (1 - a)/Ts below 2^28.5 (one scale >= 1 must fit)
 * and limits within Q16.16. Derived constants (ki Ts, kd (1 - a)/Ts, 1 - a) are computed in float,
 * exactly as the float twin, then rounded to their fixed formats. */
pid_status_t pid_q16_16_init(pid_q16_16_t *self, const pid_cfg_t *cfg);
/* Bumpless reset, as pid_f32_reset. */
void pid_q16_16_reset(pid_q16_16_t *self, q16_16_t u0, q16_16_t sp0, q16_16_t y0);
/* One sample, returns u[k] (Q16.16) in [u_min, u_max]. Cost: 2 (PI) or 6 (PID) 32x32->64
 * multiplies, no division, no loops; executed instructions on Cortex-M4: docs/benchmarks.md
 * (make bench). */
q16_16_t pid_q16_16_step(pid_q16_16_t *self, q16_16_t sp, q16_16_t y);
/* One sample with feedforward ff (Q16.16 [u], any value) added, exactly, at scale s before the
 * clamp and the anti-windup test; returns clamp(PID + ff) rounded once to Q16.16. ff = 0 gives
 * exactly pid_q16_16_step. Cost: one more multiply-add. */
q16_16_t pid_q16_16_step_ff(pid_q16_16_t *self, q16_16_t sp, q16_16_t y, q16_16_t ff);

#endif /* FIRMWARE_CORE_PID_H */
