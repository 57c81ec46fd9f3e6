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
 *   cfg.anti_windup = false gives the plain integrator (only for comparisons; still clamped to the
 *   int64 state range in the fixed twin).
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
 * Signals sp, y, u in Q16.16 (any value; [-32768, 32768) in their unit). Gains kp, ki*Ts, kd(1-a)/Ts and
 * (1 - a) as fixq_gain_t (31-bit mantissa, power-of-two exponent: any gain in [2^-41, 2^31), relative
 * resolution 2^-31, so the manual's 0.0013 * 1e-3 and 21592 both fit with full float precision).
 * States I and z in Q17.47 (int64, LSB 7.1e-15): an increment ki Ts e of 1.3e-6 * 1 LSB = 2e-11 is
 * still 2800 LSB of the state, so a slow integrator (8.4) does not stall. The output sum is formed in
 * Q17.47 and rounded once to Q16.16 (<= 0.5 LSB). */
typedef struct {
    fixq_gain_t kp;
    fixq_gain_t ki_ts;
    fixq_gain_t kd_b_ts;
    fixq_gain_t one_m_a;
    int64_t u_min_q17_47;
    int64_t u_max_q17_47;
    bool anti_windup;
    bool has_d;
    int64_t integ_q17_47; /* I[k] */
    int64_t z_q17_47;     /* filtered measurement */
    pid_err_t err;
} pid_q16_16_t;

/* Same checks as pid_f32_init, plus: gains within the fixq_gain_t range and limits within Q16.16.
 * Derived constants (ki Ts, kd (1 - a)/Ts, 1 - a) are computed in float, then converted exactly. */
pid_status_t pid_q16_16_init(pid_q16_16_t *self, const pid_cfg_t *cfg);
/* Bumpless reset, as pid_f32_reset. */
void pid_q16_16_reset(pid_q16_16_t *self, q16_16_t u0, q16_16_t sp0, q16_16_t y0);
/* One sample, returns u[k] (Q16.16) in [u_min, u_max]. Cost: 5 gain multiplies (~150 cycles on
 * Cortex-M4), no division, no loops. */
q16_16_t pid_q16_16_step(pid_q16_16_t *self, q16_16_t sp, q16_16_t y);
/* One sample with feedforward ff (Q16.16 [u], any value) added, exactly, in Q17.47 before the
 * clamp and the anti-windup test; returns clamp(PID + ff) rounded once to Q16.16. ff = 0 gives
 * exactly pid_q16_16_step. Cost: one more 64-bit saturating add. */
q16_16_t pid_q16_16_step_ff(pid_q16_16_t *self, q16_16_t sp, q16_16_t y, q16_16_t ff);

#endif /* FIRMWARE_CORE_PID_H */
