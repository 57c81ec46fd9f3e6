/* Velocity estimator: position/velocity tracking loop (a type-2 PLL on the measured angle, as the
 * ODrive encoder estimator does it), float and Q16.16 twins.
 *
 * Difference equations per period T (y = measured angle, rad):
 *   p_pred = p + T v                       predict
 *   e      = y - p_pred                    innovation
 *   p      = p_pred + (kp T) e             correct position
 *   v      = v + (ki T) e                  correct velocity
 * with kp = 2 bw, ki = bw^2 (bw = cfg.bandwidth_rad_s). In continuous time the loop is
 * s^2 + kp s + ki = (s + bw)^2: a critically damped double pole at -bw rad/s, so the estimate
 * follows a position ramp with zero steady-state error in both position and velocity (type 2), and
 * on a position ramp of slope V started from rest the velocity error is V (1 + bw t) e^(-bw t)
 * (velocity transfer ki / (s + bw)^2 from d y/dt). The discrete poles are the
 * roots of z^2 - (2 - 2x - x^2) z + (1 - 2x), x = bw T: two real poles near 1 - x +- x^(3/2)
 * (stable for 0 < x < 2 sqrt(2) - 2; this block accepts 0 < x <= 0.5).
 * Settling (ramp of slope V from rest): |velocity error| <= 1e-3 V for t >= 9.3 / sigma and
 * <= 1e-2 V for t >= 6.6 / sigma, where sigma = -ln(z1) / T is the decay rate of the dominant
 * discrete pole z1 (x = 0.1: z1 = 0.927, sigma = 75.8 rad/s; sigma -> bw as x -> 0).
 *
 * Bandwidth choice: lag vs noise. The velocity noise from encoder quantization (q rad per count)
 * grows like bw q; the lag behind an acceleration a is about 2 a / bw^2 in position. For the 1 kHz
 * joint loop with a 1 ms period, bw = 100 .. 200 rad/s (x = 0.1 .. 0.2) keeps the estimator well
 * above the position loops (omega_n = 5 .. 20 rad/s in Problems 8.5, 8.11) and the discrete
 * response within a few percent of the continuous (s + bw)^2. The ODrive's snap-to-zero deadband is
 * NOT applied (it would break the linear response the tests check).
 *
 * Units: angle rad, velocity rad/s, period s, bandwidth rad/s. The float twin keeps p in float, so
 * its position resolution is the float ulp of p (1.2e-7 relative): fine for joint angles of a few
 * turns. Cost: float ~8 flops; Q16.16 3 gain multiplies (~30 cycles each) + 64-bit adds.
 */
#ifndef FIRMWARE_CORE_VELEST_H
#define FIRMWARE_CORE_VELEST_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/core/fixq.h"

typedef enum {
    velest_status_ok = 0,
    velest_status_bad_cfg = 1, /* NULL, non-finite, period <= 0 or > 1 s, bw T outside (0, 0.5] */
} velest_status_t;

typedef struct {
    float bandwidth_rad_s; /* bw > 0, with 0 < bw period_s <= 0.5 */
    float period_s;        /* sample period T, 0 < T <= 1 s */
} velest_cfg_t;

/* ----------------------------------------------------------------- float twin */
typedef struct {
    float period_s;
    float kp_t; /* kp T = 2 x */
    float ki_t; /* ki T = x^2 / T, 1/s */
    float pos_rad;
    float vel_rad_s;
} velest_f32_t;

/* Validates cfg; state p = 0, v = 0. */
velest_status_t velest_f32_init(velest_f32_t *self, const velest_cfg_t *cfg);
/* Sets the state (e.g. p = first measurement, v = 0, to avoid a start-up transient). */
void velest_f32_reset(velest_f32_t *self, float pos_rad, float vel_rad_s);
/* One period with the measured angle; returns the velocity estimate (rad/s). The position estimate
 * is self->pos_rad. Cannot fail (non-finite input propagates; the caller feeds encoder output). */
float velest_f32_step(velest_f32_t *self, float pos_meas_rad);

/* ----------------------------------------------------------------- Q16.16 twin
 * Internal state in Q17.47 (int64): p and u = v T (the position increment per period), so no
 * multiplication by the small T is needed on the fast path; the gains are the dimensionless
 * 2x and x^2 plus 1/T for the output, all as fixq_gain_t (31-bit mantissa). Every addition
 * saturates (fixq_add_s64_sat_flag), outputs are rounded to Q16.16 (<= 0.5 LSB) and saturated;
 * any saturation in a step increments err.sat. The input is any Q16.16 angle. */
typedef struct {
    uint32_t sat; /* steps in which any saturation happened */
} velest_err_t;

typedef struct {
    fixq_gain_t kp_t;    /* 2x */
    fixq_gain_t ki_t2;   /* x^2 */
    fixq_gain_t rate_hz; /* 1/T */
    fixq_gain_t period;  /* T, for _reset */
    int64_t pos_q17_47;
    int64_t inc_q17_47; /* v T, rad per period */
    q16_16_t pos_rad_q16_16;
    q16_16_t vel_rad_s_q16_16;
    velest_err_t err;
} velest_q16_16_t;

velest_status_t velest_q16_16_init(velest_q16_16_t *self, const velest_cfg_t *cfg);
void velest_q16_16_reset(velest_q16_16_t *self, q16_16_t pos_rad_q16_16, q16_16_t vel_rad_s_q16_16);
/* Returns the velocity estimate, Q16.16 rad/s (saturated at +-32768 rad/s). */
q16_16_t velest_q16_16_step(velest_q16_16_t *self, q16_16_t pos_meas_rad_q16_16);

/* ================================================================= backward difference + low-pass
 * velest_diff: the velocity of a free-running position counter (incremental encoder, or the
 * unwrapped count of an absolute encoder) by backward difference, through a first-order low-pass,
 * float and Q16.16 twins. This is the velocity the independent-joint laws of Problems 8.4-8.7 and
 * 8.11 are analysed with (a one-period difference, then optionally filtered).
 *
 * Difference equations per period T (c = counter word, modulo 2^32):
 *   d_k   = (c_k - c_(k-1)) mod 2^32, as a signed value in [-2^31, 2^31)   counts per period
 *   r_k   = d_k * rad_per_count / T                                          raw velocity, rad/s
 *   v_k   = v_(k-1) + beta (r_k - v_(k-1)),  beta = 1 - exp(-bw T)          (bw = 0: v_k = r_k)
 * V(z)/R(z) = beta / (1 - (1 - beta) z^-1): unit low-frequency gain (a constant r gives r), the
 * pole e^(-bw T) of the continuous low-pass bw / (s + bw); from v = 0 a constant r gives
 * v_k = r (1 - (1-beta)^(k+1)). r_k is the mean velocity over (t_(k-1), t_k], so for a velocity
 * that steps at t_(k-1) and then stays constant v_k is exactly the continuous low-pass of the
 * true velocity at t_k (the step-invariant discretization advanced by the one period that the
 * difference already delays); on a velocity ramp the estimate lags by T/beta - T/2 (2.533 ms at
 * bw = 400 rad/s, T = 1 ms), the continuous block's 1/bw plus less than T/2.
 * The counter may wrap (modular difference); a move of 2^31 counts or more in one period cannot be
 * told from a move the other way (not checked: the caller's encoder bounds the speed).
 *
 * Ranges (init returns velest_status_bad_cfg otherwise): period_s in (0, 1]; rad_per_count finite
 * with |rad_per_count| in [1e-15, 1e4] (its sign is the counting direction); bandwidth_rad_s
 * finite in [0, 1e6]. Units: counts, rad, rad/s, s.
 * Cost: float 1 int sub + 3 flops (+2 for the filter); Q16.16 1 (+2 for the filter) 32x32->64
 * multiplies and a rounding shift. */
typedef struct {
    float period_s;        /* T */
    float rad_per_count;   /* signed: direction * 2 pi / (counts per turn * gear) */
    float bandwidth_rad_s; /* bw of the low-pass, 0 = no filter */
} velest_diff_cfg_t;

typedef struct {
    float scale;      /* rad_per_count / T, rad/s per count per period */
    float beta;       /* 1 - exp(-bw T), 1 when bw = 0 */
    bool has_filter;  /* bw > 0 */
    uint32_t last;    /* counter word of the previous step */
    float vel_rad_s;  /* v_k */
} velest_diff_f32_t;

/* Validates cfg; reset(self, 0, 0). */
velest_status_t velest_diff_f32_init(velest_diff_f32_t *self, const velest_diff_cfg_t *cfg);
/* The next step differences against `counts`; the filter state is set to vel_rad_s (0 for a
 * start from rest). Non-finite vel_rad_s is taken as 0. */
void velest_diff_f32_reset(velest_diff_f32_t *self, uint32_t counts, float vel_rad_s);
/* One period with the counter word; returns v_k, rad/s. Cannot fail. */
float velest_diff_f32_step(velest_diff_f32_t *self, uint32_t counts);
/* A counter word that is n_periods (>= 1) periods newer than the previous one (the periods in
 * between brought no sample, e.g. lost frames): the difference is taken as n_periods equal
 * steps, r = d rad_per_count / (n_periods T), and the filter advances n_periods periods on that
 * r (v = r + (1 - beta)^n (v - r), computed by n multiply-adds). n_periods = 1 is exactly
 * velest_diff_f32_step; n_periods = 0 is taken as 1. Between the samples the caller simply does
 * not step: the estimate holds (a hold, not a zero). Cost: n_periods filter steps. */
float velest_diff_f32_step_n(velest_diff_f32_t *self, uint32_t counts, uint32_t n_periods);

/* Q16.16 twin, in the shared-scale form of fixq.h (32x32->64 products, one rounding shift):
 * the gain G = rad_per_count / T in Q16.16 LSB per count (2^16 rad_per_count / T, from the same
 * float quotient as the float twin) is the int32 G_s = round(G 2^s), s picked by fixq_scale_pick;
 *   r_s = d_k G_s                 exact (one SMULL), Q16.16 at scale s, |r_s| < 2^61
 *   v_s += floor(beta_q31 (r_s - v_s) 2^-31)   two 32x32->64 multiplies (fixq_mul_s64_q31)
 *   v_s clamped to the Q16.16 range (+-2^(31+s)); output v_s rounded once to Q16.16
 * with beta_q31 = round(beta 2^31). Q16.16 twin's own range (init returns velest_status_bad_cfg
 * otherwise): 2^-17 <= |rad_per_count| / T < 2^13 rad/s per count (G in [0.5, 2^29)), so
 * that G_s is normalised (|G_s| >= 2^29, relative error <= 2^-30) and one shift rounds.
 * Error against the same filter in exact arithmetic with the config's float gain and beta:
 * gain relative <= 2^-30; beta 2^-32 absolute (beta rounding to 1 in Q1.31, bw T > 21, is taken
 * as no filter, an error of <= 2^-32 |v - r|); the filter's floor <= 2^-(16+s) rad/s per step,
 * which the filter decays: <= 2^-(16+s) / beta in total (s >= 1: below 2^-17 / beta rad/s);
 * the output rounding <= 0.5 LSB = 7.6e-6 rad/s (ties toward +inf). Overflow: |r_s - v_s| < 2^62,
 * the update lies between v_s and r_s. Any saturation in a step (output beyond +-32768 rad/s)
 * increments err.sat (never cleared, stops at UINT32_MAX). */
typedef struct {
    int32_t scale_s;  /* G = 2^16 rad_per_count / T, at scale s */
    int32_t beta_q31; /* beta, Q1.31 (unused without the filter) */
    uint8_t s;        /* the scale, 1 .. 30 */
    bool has_filter;
    int32_t half_s;   /* 2^(s-1): the output rounding */
    int64_t lim_s;    /* 2^(31+s): +-32768 rad/s at scale s, the clamp of v_s */
    int32_t d_lo;     /* without the filter, d in [d_lo, d_hi]: d G_s in [-lim_s, lim_s - half_s), */
    int32_t d_hi;     /* output neither clamped nor saturated (empty, lo > hi, with the filter) */
    uint32_t last;
    int64_t vel_s;    /* v_k, Q16.16 at scale s */
    velest_err_t err;
} velest_diff_q16_16_t;

velest_status_t velest_diff_q16_16_init(velest_diff_q16_16_t *self, const velest_diff_cfg_t *cfg);
void velest_diff_q16_16_reset(velest_diff_q16_16_t *self, uint32_t counts, q16_16_t vel_rad_s_q16_16);
/* Returns v_k, Q16.16 rad/s. Cannot fail. */
q16_16_t velest_diff_q16_16_step(velest_diff_q16_16_t *self, uint32_t counts);
/* Q16.16 twin of velest_diff_f32_step_n: r_s = (d G_s) / n_periods, the division rounded to
 * nearest (ties away from zero, <= 2^-(17+s) rad/s more), then n_periods filter steps.
 * n_periods = 1 is exactly velest_diff_q16_16_step; 0 is taken as 1. Cost: n_periods = 0 or 1
 * (the common case) no division and no loop; more periods, one 64-bit division (library call)
 * and n_periods filter steps. */
q16_16_t velest_diff_q16_16_step_n(velest_diff_q16_16_t *self, uint32_t counts, uint32_t n_periods);

#endif /* FIRMWARE_CORE_VELEST_H */
