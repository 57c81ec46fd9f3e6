/* fixq: saturating fixed-point arithmetic (Q1.15, Q1.31, Q16.16), wide accumulators, scaled gains
 * and fixed-point sin/cos.
 *
 * Contract common to every function below (exceptions are stated at the function):
 *  - Pure functions of their arguments (no state, no globals, no heap). Cost is O(1), no loops
 *    except where stated; every function is safe on the 1 kHz path.
 *  - Any input bit pattern is accepted (INT_MIN included). No undefined behaviour: no signed
 *    overflow, no right shift of a negative value, no left shift of a negative value, no shift by
 *    >= the width, no negation of INT_MIN. Arithmetic is done on wider types or on unsigned
 *    magnitudes.
 *  - Rounding: round to nearest, ties away from zero (e.g. 0.5 LSB -> 1, -0.5 LSB -> -1).
 *  - Saturation: a result outside the format range is clamped to [F_MIN, F_MAX]. Nothing wraps.
 *  - Saturation reporting: the plain `_sat` functions report nothing. Each `_sat` function with a
 *    possible saturation has a `_sat_flag` twin taking `bool *sat` (must not be NULL) that is SET to
 *    true when the result was clamped (or a division by zero happened) and is left unchanged
 *    otherwise ("sticky"): a block clears one flag, runs several operations, then counts once.
 *
 * Formats (value = integer * 2^-frac):
 *    fixq15_t  int16  Q1.15   [-1, 1 - 2^-15]          LSB 3.05e-5
 *    fixq31_t  int32  Q1.31   [-1, 1 - 2^-31]          LSB 4.66e-10
 *    q16_16_t  int32  Q16.16  [-32768, 32768 - 2^-16]  LSB 1.53e-5
 *    q17_47    int64  Q17.47  [-65536, 65536 - 2^-47]  LSB 7.1e-15 (wide state of blocks, plain int64_t)
 * The Q1.15 / Q1.31 types and limits are named fixq15_t, fixq31_t, FIXQ15_MAX, ... and not
 * q15_t, q31_t, Q15_MAX, ...: those are ARM CMSIS-DSP's (arm_math_types.h), and a C99 translation
 * unit cannot repeat a typedef, so firmware that includes both would not compile. Same widths as
 * CMSIS's q15_t / q31_t (tests/core/test_fixq_cmsis_names.c). The function names keep the format
 * (q15_*, q31_*): CMSIS-DSP's functions are arm_*, none of its names equals one of fixq.h's.
 * Accumulators (plain int64_t, format in the function name):
 *    q2_30 in int64  (q15 products: Q2.30, accumulated in int64 -> 2^33 products without saturation)
 *    q2_62 in int64  (q31 products: Q2.62, one product uses the full int64; accumulation saturates)
 *    q32_32 in int64 (q16_16 products: Q32.32, accumulation saturates at int64)
 *
 * Cost (Cortex-M4F, rough): add/sub/neg/abs 2-5 cycles; q15 mul ~5; q31/q16_16 mul ~10-20 (one
 * 32x32->64 multiply); div ~60-100 (64-bit division, library call); q17_47_mul_gain_sat ~40
 * instructions when x is a Q16.16 value in Q17.47 or below 2^31 (one 32x32->64 multiply), ~180
 * otherwise (96-bit product); a product at a shared scale is one SMULL/SMLAL; sin/cos ~300
 * (about 30 32x32->64 multiplies). No loops.
 */
#ifndef FIRMWARE_CORE_FIXQ_H
#define FIRMWARE_CORE_FIXQ_H

#include <stdbool.h>
#include <stdint.h>

typedef int16_t fixq15_t; /* Q1.15  */
typedef int32_t fixq31_t; /* Q1.31  */
typedef int32_t q16_16_t; /* Q16.16 */

#define FIXQ15_MAX ((fixq15_t)INT16_MAX)
#define FIXQ15_MIN ((fixq15_t)INT16_MIN)
#define FIXQ31_MAX ((fixq31_t)INT32_MAX)
#define FIXQ31_MIN ((fixq31_t)INT32_MIN)
#define Q16_16_MAX ((q16_16_t)INT32_MAX)
#define Q16_16_MIN ((q16_16_t)INT32_MIN)
#define Q16_16_ONE ((q16_16_t)65536)

/* ------------------------------------------------------------------ conversions
 * F_from_f32(x): round(x * 2^frac), ties away from zero, saturated; NaN -> 0; +-inf saturate.
 *   Exact for every float whose scaled value is representable (the scaling is by a power of two).
 *   Error <= 0.5 LSB inside the range.
 * F_to_f32(x): x * 2^-frac. Exact for q15; for q31 and q16_16 rounded to float's 24-bit mantissa
 *   (relative error <= 2^-24). */
fixq15_t q15_from_f32(float x);
fixq15_t q15_from_f32_flag(float x, bool *sat);
float q15_to_f32(fixq15_t x);
fixq31_t q31_from_f32(float x);
fixq31_t q31_from_f32_flag(float x, bool *sat);
float q31_to_f32(fixq31_t x);
q16_16_t q16_16_from_f32(float x);
q16_16_t q16_16_from_f32_flag(float x, bool *sat);
/* inline: one conversion and one multiply (called per joint and period by the Q16.16 laws) */
static inline float q16_16_to_f32(q16_16_t x)
{
    return (float)x * (1.0f / 65536.0f);
}

/* ------------------------------------------------------------------ add, sub, neg, abs
 * Exact when in range, otherwise saturated. neg_sat(MIN) = MAX, abs_sat(MIN) = MAX. */
fixq15_t q15_add_sat(fixq15_t a, fixq15_t b);
fixq15_t q15_sub_sat(fixq15_t a, fixq15_t b);
fixq15_t q15_neg_sat(fixq15_t a);
fixq15_t q15_abs_sat(fixq15_t a);
fixq15_t q15_add_sat_flag(fixq15_t a, fixq15_t b, bool *sat);
fixq15_t q15_sub_sat_flag(fixq15_t a, fixq15_t b, bool *sat);
fixq31_t q31_add_sat(fixq31_t a, fixq31_t b);
fixq31_t q31_sub_sat(fixq31_t a, fixq31_t b);
fixq31_t q31_neg_sat(fixq31_t a);
fixq31_t q31_abs_sat(fixq31_t a);
fixq31_t q31_add_sat_flag(fixq31_t a, fixq31_t b, bool *sat);
fixq31_t q31_sub_sat_flag(fixq31_t a, fixq31_t b, bool *sat);
q16_16_t q16_16_add_sat(q16_16_t a, q16_16_t b);
q16_16_t q16_16_sub_sat(q16_16_t a, q16_16_t b);
q16_16_t q16_16_neg_sat(q16_16_t a);
q16_16_t q16_16_abs_sat(q16_16_t a);
q16_16_t q16_16_add_sat_flag(q16_16_t a, q16_16_t b, bool *sat);
q16_16_t q16_16_sub_sat_flag(q16_16_t a, q16_16_t b, bool *sat);

/* ------------------------------------------------------------------ multiply, divide
 * F_mul_sat(a, b): a*b formed exactly in a wider integer (int32 for q15, int64 otherwise), rounded
 *   to the format (error <= 0.5 LSB), saturated (q15/q31: only (-1)*(-1) saturates, to MAX).
 * F_div_sat(num, den): num/den, rounded (error <= 0.5 LSB), saturated. den == 0: MAX if num > 0,
 *   MIN if num < 0, 0 if num == 0; the _flag variant reports every den == 0 (also 0/0). Uses one
 *   64-bit unsigned division. */
fixq15_t q15_mul_sat(fixq15_t a, fixq15_t b);
fixq15_t q15_mul_sat_flag(fixq15_t a, fixq15_t b, bool *sat);
fixq15_t q15_div_sat(fixq15_t num, fixq15_t den);
fixq15_t q15_div_sat_flag(fixq15_t num, fixq15_t den, bool *sat);
fixq31_t q31_mul_sat(fixq31_t a, fixq31_t b);
fixq31_t q31_mul_sat_flag(fixq31_t a, fixq31_t b, bool *sat);
fixq31_t q31_div_sat(fixq31_t num, fixq31_t den);
fixq31_t q31_div_sat_flag(fixq31_t num, fixq31_t den, bool *sat);
q16_16_t q16_16_mul_sat(q16_16_t a, q16_16_t b);
q16_16_t q16_16_mul_sat_flag(q16_16_t a, q16_16_t b, bool *sat);
q16_16_t q16_16_div_sat(q16_16_t num, q16_16_t den);
q16_16_t q16_16_div_sat_flag(q16_16_t num, q16_16_t den, bool *sat);

/* Mixed: a (Q16.16) times b (Q1.31, a gain in [-1, 1)), rounded to Q16.16 (<= 0.5 LSB), saturated
 * (only -32768 * -1 saturates). */
q16_16_t q16_16_mul_q31_sat(q16_16_t a, fixq31_t b);
q16_16_t q16_16_mul_q31_sat_flag(q16_16_t a, fixq31_t b, bool *sat);

/* ------------------------------------------------------------------ shifts
 * F_shl_sat(x, n): x * 2^n, saturated; any n (n >= width: 0 stays 0, anything else saturates).
 * F_shr_rnd(x, n): x * 2^-n rounded to nearest, ties away from zero (so shr_rnd(-1, 1) = -1 and
 *   shr_rnd(1, 1) = 1); any n (large n gives 0). Never saturates. Use this instead of `>>` on
 *   signed values. */
fixq15_t q15_shl_sat(fixq15_t x, unsigned n);
fixq15_t q15_shl_sat_flag(fixq15_t x, unsigned n, bool *sat);
fixq15_t q15_shr_rnd(fixq15_t x, unsigned n);
fixq31_t q31_shl_sat(fixq31_t x, unsigned n);
fixq31_t q31_shl_sat_flag(fixq31_t x, unsigned n, bool *sat);
fixq31_t q31_shr_rnd(fixq31_t x, unsigned n);
q16_16_t q16_16_shl_sat(q16_16_t x, unsigned n);
q16_16_t q16_16_shl_sat_flag(q16_16_t x, unsigned n, bool *sat);
q16_16_t q16_16_shr_rnd(q16_16_t x, unsigned n);

/* ------------------------------------------------------------------ accumulation (MAC)
 * F_mac_X(acc, a, b): acc + a*b with the product exact in format X; the sum saturates at the int64
 *   range (the _flag variant reports it). F_from_X_sat(acc): acc rounded to F (<= 0.5 LSB) and
 *   saturated.
 *   q15:    product Q2.30 (|p| <= 2^30), acc int64 Q34.30.
 *   q31:    product Q2.62 (|p| <= 2^62), acc int64 Q2.62: saturates after a sum of magnitude >= 2.
 *   q16_16: product Q32.32 (|p| <= 2^62), acc int64 Q32.32 (range +-2^31). */
int64_t q15_mac_q2_30(int64_t acc, fixq15_t a, fixq15_t b);
int64_t q15_mac_q2_30_flag(int64_t acc, fixq15_t a, fixq15_t b, bool *sat);
fixq15_t q15_from_q2_30_sat(int64_t acc);
fixq15_t q15_from_q2_30_sat_flag(int64_t acc, bool *sat);
int64_t q31_mac_q2_62(int64_t acc, fixq31_t a, fixq31_t b);
int64_t q31_mac_q2_62_flag(int64_t acc, fixq31_t a, fixq31_t b, bool *sat);
fixq31_t q31_from_q2_62_sat(int64_t acc);
fixq31_t q31_from_q2_62_sat_flag(int64_t acc, bool *sat);
int64_t q16_16_mac_q32_32(int64_t acc, q16_16_t a, q16_16_t b);
int64_t q16_16_mac_q32_32_flag(int64_t acc, q16_16_t a, q16_16_t b, bool *sat);
q16_16_t q16_16_from_q32_32_sat(int64_t acc);
q16_16_t q16_16_from_q32_32_sat_flag(int64_t acc, bool *sat);

/* int64 saturating add (for accumulators and Q17.47 states). */
int64_t fixq_add_s64_sat(int64_t a, int64_t b);
int64_t fixq_add_s64_sat_flag(int64_t a, int64_t b, bool *sat);

/* ------------------------------------------------------------------ wide Q17.47 state
 * Q17.47 (int64) is the internal state format of fixed-point blocks (integrators, filters): it holds
 * any Q16.16 value exactly (and the difference of any two), with 31 more fraction bits.
 * q17_47_from_q16_16: exact (x * 2^31). q16_16_from_q17_47_sat: rounded (<= 0.5 LSB), saturated. */
static inline int64_t q17_47_from_q16_16(q16_16_t x)
{
    return (int64_t)x * (INT64_C(1) << 31);
}
q16_16_t q16_16_from_q17_47_sat(int64_t x);
q16_16_t q16_16_from_q17_47_sat_flag(int64_t x, bool *sat);

/* ------------------------------------------------------------------ scaled gains
 * A real gain g with a wide dynamic range (1e-9 .. 1e9): g = mant_q31 * 2^-31 * 2^exp, with
 * |mant_q31| in [2^30, 2^31) (normalised) or 0. The mantissa keeps 31 significant bits, so a gain
 * made from a float is represented exactly (float has 24). Exponent range FIXQ_GAIN_EXP_MIN..MAX,
 * i.e. |g| in [2^-41, 2^31) (or g = 0). */
typedef struct {
    fixq31_t mant_q31; /* normalised mantissa, Q1.31 */
    int8_t exp;     /* power of two */
} fixq_gain_t;
#define FIXQ_GAIN_EXP_MIN (-40)
#define FIXQ_GAIN_EXP_MAX 31

/* Makes a gain from a float. Returns false (and *out = 0) if g is not finite, |g| >= 2^31, or
 * 0 < |g| < 2^-41 (below that, use 0 explicitly). Exact. Init-time use (loop of at most ~70 steps). */
bool fixq_gain_from_f32(float g, fixq_gain_t *out);
/* Makes a gain from a double, mantissa rounded to 31 bits (relative error <= 2^-31), for scale
 * factors computed at init in double (counts -> rad, 1/T, ...). Same failure rules as
 * fixq_gain_from_f32. Init-time only: on the Cortex-M4F double arithmetic is software. */
bool fixq_gain_from_f64(double g, fixq_gain_t *out);
float fixq_gain_to_f32(fixq_gain_t g);

/* x (Q17.47) * g -> Q17.47, product formed exactly in 96 bits, rounded (<= 0.5 LSB of Q17.47),
 * saturated to the int64 range. Any x, any valid gain. ~30 cycles. */
int64_t q17_47_mul_gain_sat(int64_t x, fixq_gain_t g);
int64_t q17_47_mul_gain_sat_flag(int64_t x, fixq_gain_t g, bool *sat);

/* ------------------------------------------------------------------ gains at a shared scale
 * The fast form of a gain, for sums of products on the 1 kHz path: 32x32->64 products only (one
 * SMULL or SMLAL on Cortex-M3/M4) and one shift per sum. The gains of one sum share a scale s in
 * [0, FIXQ_SCALE_MAX]: a gain g is stored as the int32 g_s = round(g 2^s) with |g_s| < 2^30,
 * absolute error <= 2^-(s+1) (relative 2^-31 for the largest gain of the set when s is picked by
 * fixq_scale_pick; smaller gains of the same set keep that absolute resolution).
 * A product x g_s with x Q16.16 is exact in int64: value x g * 2^(16+s), called "Q16.16 at scale
 * s", |x g_s| < 2^61. Overflow proof for the sums: each term is < 2^61 in magnitude (a product,
 * or a Q16.16 value times 2^s, |x 2^s| <= 2^61), so a sum of at most four terms is < 2^63: no
 * saturation is needed inside such a sum. q16_16_from_scaled_sat rounds it once. s >= 1 keeps
 * that rounding a 32-bit shift; so gains are below 2^28.5. */
#define FIXQ_SCALE_MIN 1u
#define FIXQ_SCALE_MAX 30u
#define FIXQ_GAIN_S_LIM (INT32_C(1) << 30) /* |g_s| < this */

/* The largest s in [FIXQ_SCALE_MIN, FIXQ_SCALE_MAX] with round(|g[i]| 2^s) < 2^30 for every i
 * (n >= 1). Returns false (and *s = 0) if a g[i] is not finite or |g[i]| >= 2^28.5 (no s fits).
 * Init-time (double). */
bool fixq_scale_pick(const double *g, unsigned n, unsigned *s);
/* round(g 2^s), ties away from zero, into *out. Returns false (and *out = 0) if g is not finite
 * or the result is not below 2^30 in magnitude. Init-time (double). */
bool fixq_gain_at_scale(double g, unsigned s, int32_t *out);
/* g_s 2^-s as a double (exact). */
double fixq_gain_at_scale_to_f64(int32_t g_s, unsigned s);

/* The int32 of a 32-bit two's complement pattern, without an implementation-defined conversion
 * (compiles to nothing). */
static inline int32_t fixq_s32_from_u32(uint32_t u)
{
    return (u <= (uint32_t)INT32_MAX) ? (int32_t)u : -(int32_t)(~u) - 1;
}

/* x - y in 32-bit arithmetic: true when the int32 difference overflows (x and y differ in sign
 * and the wrapped difference *d has not x's sign), with the wrapped difference in *d. */
static inline bool fixq_sub_s32_wraps(int32_t x, int32_t y, uint32_t *d)
{
    const uint32_t ux = (uint32_t)x;
    *d = ux - (uint32_t)y;
    return (((ux ^ (uint32_t)y) & (ux ^ *d)) >> 31) != 0u;
}

/* The saturated value of an overflowing x - y: INT32_MAX + (x < 0), as a bit pattern (a phi of
 * two constants here would keep GCC from using one 32x32->64 multiply on the result). */
static inline int32_t fixq_sub_s32_limit(int32_t x)
{
    return fixq_s32_from_u32(((uint32_t)x >> 31) + (uint32_t)INT32_MAX);
}

/* x - y saturated to int32 (sets *sat when it saturates: only when the signs of x and y differ).
 * In 32-bit arithmetic (a subtraction and a sign test). */
static inline int32_t fixq_sub_s32_sat(int32_t x, int32_t y, bool *sat)
{
    uint32_t d;
    if (fixq_sub_s32_wraps(x, y, &d)) {
        *sat = true;
        return fixq_sub_s32_limit(x);
    }
    return fixq_s32_from_u32(d);
}

/* Arithmetic right shift (floor(x / 2^n), n < 64) without shifting a negative value: GCC and
 * Clang compile the expression to one shift. */
static inline int64_t fixq_asr_s64(int64_t x, unsigned n)
{
    return (x < 0) ? ~(~x >> n) : (x >> n);
}

/* x g for an int32 x (e.g. a count): exactly q17_47_mul_gain_sat(x, g) (x mant_q31 exact,
 * |.| < 2^62, times 2^(exp-31) rounded to nearest, ties away from zero; never saturates), inline
 * with one 32x32->64 multiply: round(p 2^-n) = floor((p + 2^(n-1) - [p < 0]) 2^-n)
 * = floor((floor((p - [p < 0]) 2^-(n-1)) + 1) / 2), n = 31 - exp (n = 0 at exp =
 * FIXQ_GAIN_EXP_MAX = 31; n >= 63 gives 0, since |p| < 2^62). */
static inline int64_t fixq_mul_s32_gain(int32_t x, fixq_gain_t g)
{
    const int64_t p = (int64_t)x * g.mant_q31;
    const int n = 31 - (int)g.exp;
    if (n <= 0) {
        return p;
    }
    if (n >= 63) {
        return 0;
    }
    /* |p| < 2^62: p - 1 and the + 1 below do not overflow */
    return fixq_asr_s64(fixq_asr_s64(p - ((p < 0) ? 1 : 0), (unsigned)(n - 1)) + 1, 1u);
}

/* floor(x 2^-n) for 0 <= n <= 31 whose result fits int32 (|x| < 2^(31+n)): the low words only
 * (four shifts and an or on Cortex-M; the high word moves by 1 then 31 - n, so n = 0 is defined). */
static inline int32_t fixq_asr_s64_to_s32(int64_t x, unsigned n)
{
    const uint64_t u = (uint64_t)x;
    return fixq_s32_from_u32(((uint32_t)u >> n) | (((uint32_t)(u >> 32) << 1) << (31u - n)));
}

/* floor(x m 2^-31) for |x| <= 2^62 and 0 <= m < 2^31 (m a Q1.31 coefficient in [0, 1), e.g. the
 * pole term of a first-order filter): two 32x32->64 multiplies on the halves x = h 2^32 + l,
 * |2 h m| <= 2^62 and l m < 2^63, exact in int64; |result| <= |x|. */
static inline int64_t fixq_mul_s64_q31(int64_t x, int32_t m)
{
    const int32_t h = (int32_t)fixq_asr_s64(x, 32u);
    const uint32_t l = (uint32_t)((uint64_t)x & 0xFFFFFFFFu);
    const uint64_t lm = (uint64_t)l * (uint32_t)m;
    return (int64_t)h * m * 2 + (int64_t)(lm >> 31);
}

/* acc (Q16.16 at scale s, 0 <= s <= 30) rounded to Q16.16: floor(acc 2^-s + 1/2) (ties toward
 * +inf, error <= 0.5 LSB), saturated to the Q16.16 range (sets *sat when it saturates). Any acc
 * below 2^62 in magnitude (any sum of fixq.h's rule). */
static inline q16_16_t q16_16_from_scaled_sat_flag(int64_t acc, unsigned s, bool *sat)
{
    /* |acc| < 2^62: acc + 2^(s-1) does not overflow */
    const int64_t t = acc + (int32_t)(((uint32_t)1u << s) >> 1);
    if (s == 0u) {
        if (t > INT32_MAX || t < INT32_MIN) {
            *sat = true;
            return (t < 0) ? Q16_16_MIN : Q16_16_MAX;
        }
        return (q16_16_t)t;
    }
    /* s >= 1: floor(t 2^-s) fits int32 iff -2^(31+s) <= t < 2^(31+s), i.e. iff the high word
     * hi of t (|hi| <= 2^30) plus 2^(s-1), the high word of t + 2^(31+s), lies in [0, 2^s): one
     * 32-bit test; then the low words give the result (fixq_asr_s64_to_s32). */
    const uint32_t hi = (uint32_t)((uint64_t)t >> 32);
    if (((hi + (UINT32_C(1) << (s - 1u))) >> s) != 0u) {
        *sat = true;
        return ((hi >> 31) != 0u) ? Q16_16_MIN : Q16_16_MAX;
    }
    return fixq_asr_s64_to_s32(t, s);
}

/* ------------------------------------------------------------------ trigonometry
 * sin/cos of an angle in rad (Q16.16, any value: the whole range [-32768, 32768) rad is reduced
 * exactly enough), result Q1.31. The range reduction uses 2/pi with 64 bits (error < 2^-46 rad on the
 * reduced angle); the kernels are Taylor polynomials in int64 Q3.60 on [-pi/4, pi/4] (truncation
 * < 1e-13). Result error against the exact sin/cos of the input value: <= 0.5 LSB + 1e-3 LSB
 * (from the final rounding), except where the exact result is within 0.5 LSB of +1, where the
 * result is FIXQ31_MAX (error <= 1 LSB, 1.0 is not representable). Measured: see
 * docs/fixed-point.md. No loops; ~30 32x32->64 multiplies. */
fixq31_t q16_16_sin_q31(q16_16_t angle_rad);
fixq31_t q16_16_cos_q31(q16_16_t angle_rad);
/* Both at once (shares the range reduction). sin_out, cos_out must not be NULL. */
void q16_16_sincos_q31(q16_16_t angle_rad, fixq31_t *sin_out, fixq31_t *cos_out);

#endif /* FIRMWARE_CORE_FIXQ_H */
