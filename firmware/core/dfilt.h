/* dfilt: filtered derivative Y(s) = k s / (s + k) X(s) (the first-order acceleration filter of
 * Siciliano et al., Fig. 8.11, bandwidth k rad/s), float and Q16.16 twins.
 *
 * Difference equations per period T (z = the input low-passed by k / (s + k)):
 *   b   = 1 - exp(-k T)
 *   y_k = (b / T) (x_k - z_k)                 derivative estimate, [x]/s
 *   z_(k+1) = z_k + b (x_k - z_k)             = z_k + T y_k
 * so y_k = (z_(k+1) - z_k) / T: the difference, over one period, of the zero-order-hold (step
 * invariant) discretization of the low-pass k / (s + k). Transfer function
 *   Y(z)/X(z) = (b / T) (z - 1) / (z - e^(-kT)):
 * the pole e^(-kT) of the continuous block (pole matching), the zero s = 0 at z = 1, and the gain
 * chosen so that the low-frequency gain is that of the continuous block: on a ramp x = r t the
 * output settles at exactly r (y = s X, unit derivative gain). The held output y_k over
 * [kT, (k+1)T) has the area of the continuous block's output over that period for a step of x
 * (a step h from rest gives y_(k0+n) = (h b / T) e^(-n k T), the average over the period of the
 * continuous response h k e^(-k t)), and sum_k T y_k = z_N - z_0 exactly: the integral of the
 * derivative estimate is the low-passed input.
 * Why not k (x_k - z_k), the samples of the continuous step response: held over the period it
 * overstates the area of the decaying response, which gives a low-frequency gain of
 * k T / (1 - e^(-kT)) (1.21 at k = 400 rad/s, T = 1 ms), not 1.
 * Low-frequency phase: (z - 1)/(z - e^(-kT)) lags by omega (T / b - T / 2), against omega / k for
 * the continuous block (2.533 ms vs 2.5 ms at k = 400 rad/s, T = 1 ms).
 *
 * Ranges (init returns dfilt_status_bad_cfg otherwise): period_s in (0, 1], bandwidth_rad_s
 * finite with k T in (0, pi/2] (k below half the Nyquist frequency pi / T). Units: x in [x],
 * y in [x]/s, k rad/s, T s. Cost: float 3 flops; Q16.16 four 32x32->64 multiplies + 64-bit adds. */
#ifndef FIRMWARE_CORE_DFILT_H
#define FIRMWARE_CORE_DFILT_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/core/fixq.h"

typedef enum {
    dfilt_status_ok = 0,
    dfilt_status_bad_cfg = 1 /* NULL, non-finite, or out of the ranges above */
} dfilt_status_t;

typedef struct {
    float bandwidth_rad_s; /* k */
    float period_s;        /* T */
} dfilt_cfg_t;

/* ----------------------------------------------------------------- float twin */
typedef struct {
    float b;         /* 1 - exp(-k T) */
    float b_ts;      /* b / T, 1/s */
    float z;         /* low-passed input, [x] */
} dfilt_f32_t;

/* Validates cfg; state z = 0. */
dfilt_status_t dfilt_f32_init(dfilt_f32_t *self, const dfilt_cfg_t *cfg);
/* z = x0: a constant input x0 then gives y = 0 (start from rest at x0). */
void dfilt_f32_reset(dfilt_f32_t *self, float x0);
/* One period; returns y_k, [x]/s. Cannot fail (a non-finite x propagates). */
float dfilt_f32_step(dfilt_f32_t *self, float x);

/* ----------------------------------------------------------------- Q16.16 twin
 * Input x in Q16.16 (any value); state z in Q17.47 (int64), which stays in the Q16.16 range
 * (|z| <= 2^62); b in Q1.31 (b_q31 = round(b 2^31), b <= 1 - e^(-pi/2) < 1) and b / T at the
 * block's scale s (fixq.h "gains at a shared scale": b_ts_s = round((b/T) 2^s), normalised,
 * relative error <= 2^-30), both from the same float values as the float twin. Per step two
 * 32x32->64 multiplies for each product (fixq_mul_s64_q31):
 *   d = x 2^31 - z            exact in Q17.47, clamped to +-2^62 (the Q16.16 range; sets *sat)
 *   z += floor(b_q31 d 2^-31)                 floor: <= 2^-47 per step
 *   y_s = floor(b_ts_s d 2^-31)               Q16.16 at scale s, floor: <= 2^-(16+s)
 * The output is y at scale s (value y 2^(16+s), |y_s| < 2^61): the caller rounds it once with
 * q16_16_from_scaled_sat_flag(y_s, self->s, sat) or uses it in its own sums. Error against the
 * same equations in exact arithmetic with the float b and b/T: b 2^-32 absolute, b/T 2^-30
 * relative, the floors above. Range of the twin (init fails otherwise): b / T < 2^29 /s. */
typedef struct {
    int32_t b_q31;
    int32_t b_ts_s;   /* b / T at scale s */
    uint8_t s;        /* 1 .. 30 */
    int64_t z_q17_47;
} dfilt_q16_16_t;

dfilt_status_t dfilt_q16_16_init(dfilt_q16_16_t *self, const dfilt_cfg_t *cfg);
void dfilt_q16_16_reset(dfilt_q16_16_t *self, q16_16_t x0_q16_16);
/* One period; returns y_k, Q16.16 [x]/s at scale self->s. The clamp of d sets *sat (never clears
 * it); z needs none (it moves from z toward z + d, both in the Q16.16 range). */
int64_t dfilt_q16_16_step_scaled(dfilt_q16_16_t *self, q16_16_t x_q16_16, bool *sat);

#endif /* FIRMWARE_CORE_DFILT_H */
