/* fixq: see fixq.h for the contract.
 *
 * Why it is written this way: every signed result is produced from a sign and an unsigned magnitude
 * (from_sign_mag_sat), so no signed overflow, no shift of a negative value and no negation of
 * INT_MIN can happen; rounding is done on the magnitude, which gives ties away from zero. */
#include "firmware/core/fixq.h"

#include <math.h>

#define M32 UINT64_C(0xFFFFFFFF)

/* |x| as unsigned; well defined for INT64_MIN (2^63). */
static uint64_t mag64(int64_t x)
{
    return (x < 0) ? (UINT64_C(0) - (uint64_t)x) : (uint64_t)x;
}

/* (neg ? -m : m) clamped to [lo, hi] (lo < 0 < hi); sets *sat when clamped. */
static int64_t from_sign_mag_sat(bool neg, uint64_t m, int64_t lo, int64_t hi, bool *sat)
{
    if (!neg) {
        if (m > (uint64_t)hi) {
            *sat = true;
            return hi;
        }
        return (int64_t)m;
    }
    const uint64_t lo_mag = (uint64_t)(-(lo + 1)) + 1u;
    if (m > lo_mag) {
        *sat = true;
        return lo;
    }
    if (m == lo_mag) {
        return lo;
    }
    return -(int64_t)m;
}

/* round(m / 2^n), ties up (i.e. away from zero on a magnitude); any n. */
static uint64_t shr_rnd_u64(uint64_t m, unsigned n)
{
    if (n == 0u) {
        return m;
    }
    if (n > 64u) {
        return 0u;
    }
    if (n == 64u) {
        return m >> 63;
    }
    return (m >> n) + ((m >> (n - 1u)) & 1u);
}

static int64_t shr_rnd_sat(int64_t p, unsigned n, int64_t lo, int64_t hi, bool *sat)
{
    return from_sign_mag_sat(p < 0, shr_rnd_u64(mag64(p), n), lo, hi, sat);
}

static int64_t clamp_s64(int64_t v, int64_t lo, int64_t hi, bool *sat)
{
    if (v > hi) {
        *sat = true;
        return hi;
    }
    if (v < lo) {
        *sat = true;
        return lo;
    }
    return v;
}

/* ------------------------------------------------------------------ 128-bit helpers */
typedef struct {
    uint64_t hi;
    uint64_t lo;
} u128_t;

static u128_t mul_u64(uint64_t a, uint64_t b)
{
    const uint64_t al = a & M32, ah = a >> 32, bl = b & M32, bh = b >> 32;
    const uint64_t ll = al * bl, lh = al * bh, hl = ah * bl, hh = ah * bh;
    const uint64_t mid = (ll >> 32) + (lh & M32) + (hl & M32);
    u128_t r;
    r.lo = (ll & M32) | (mid << 32);
    r.hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
    return r;
}

/* round(v / 2^n), ties up, n in [0, 127]. */
static u128_t shr_rnd_u128(u128_t v, unsigned n)
{
    if (n == 0u) {
        return v;
    }
    unsigned rb; /* bit n-1 of v */
    u128_t r;
    if (n - 1u < 64u) {
        rb = (unsigned)((v.lo >> (n - 1u)) & 1u);
    } else {
        rb = (unsigned)((v.hi >> (n - 1u - 64u)) & 1u);
    }
    if (n < 64u) {
        r.lo = (v.lo >> n) | (v.hi << (64u - n));
        r.hi = v.hi >> n;
    } else if (n == 64u) {
        r.lo = v.hi;
        r.hi = 0u;
    } else {
        r.lo = v.hi >> (n - 64u);
        r.hi = 0u;
    }
    r.lo += rb;
    if (r.lo < rb) {
        r.hi++;
    }
    return r;
}

/* ------------------------------------------------------------------ conversions */
static int64_t from_f32_gen(float x, float scale, float lim, int64_t lo, int64_t hi, bool *sat)
{
    if (isnan(x)) {
        return 0;
    }
    const float y = x * scale; /* exact: scale is a power of two */
    if (!(y < lim)) {
        *sat = true;
        return hi;
    }
    if (y < -lim) {
        *sat = true;
        return lo;
    }
    /* Truncation toward zero in int32 (one instruction with an FPU; a conversion to int64 is a
     * library call): -2^31 <= y < 2^31 here for every format (lim <= 2^31). */
    int64_t i = (int32_t)y;
    const float frac = y - (float)i;    /* exact: i = trunc(y) is representable */
    if (frac >= 0.5f) {
        i++;
    } else if (frac <= -0.5f) {
        i--;
    }
    return clamp_s64(i, lo, hi, sat);
}

fixq15_t q15_from_f32_flag(float x, bool *sat)
{
    return (fixq15_t)from_f32_gen(x, 32768.0f, 32768.0f, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_from_f32(float x)
{
    bool s = false;
    return q15_from_f32_flag(x, &s);
}
float q15_to_f32(fixq15_t x)
{
    return (float)x * (1.0f / 32768.0f);
}
fixq31_t q31_from_f32_flag(float x, bool *sat)
{
    return (fixq31_t)from_f32_gen(x, 2147483648.0f, 2147483648.0f, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_from_f32(float x)
{
    bool s = false;
    return q31_from_f32_flag(x, &s);
}
float q31_to_f32(fixq31_t x)
{
    return (float)x * (1.0f / 2147483648.0f);
}
/* The general conversion in 32-bit integers (it runs three times per joint and period at the
 * float boundary of the Q16.16 laws). t + 1 and t - 1 cannot overflow: |frac| >= 0.5 only when
 * |y| < 2^23 (above, every float is an integer). */
q16_16_t q16_16_from_f32_flag(float x, bool *sat)
{
    if (isnan(x)) {
        return 0;
    }
    const float y = x * 65536.0f; /* exact: a power of two */
    if (!(y < 2147483648.0f)) {
        *sat = true;
        return Q16_16_MAX;
    }
    if (y < -2147483648.0f) {
        *sat = true;
        return Q16_16_MIN;
    }
    const int32_t t = (int32_t)y; /* toward zero; -2^31 <= y < 2^31 */
    const float frac = y - (float)t; /* exact */
    if (frac >= 0.5f) {
        return t + 1;
    }
    if (frac <= -0.5f) {
        return t - 1;
    }
    return t;
}
q16_16_t q16_16_from_f32(float x)
{
    bool s = false;
    return q16_16_from_f32_flag(x, &s);
}

/* ------------------------------------------------------------------ add, sub, neg, abs */
fixq15_t q15_add_sat_flag(fixq15_t a, fixq15_t b, bool *sat)
{
    return (fixq15_t)clamp_s64((int64_t)a + b, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_sub_sat_flag(fixq15_t a, fixq15_t b, bool *sat)
{
    return (fixq15_t)clamp_s64((int64_t)a - b, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_add_sat(fixq15_t a, fixq15_t b)
{
    bool s = false;
    return q15_add_sat_flag(a, b, &s);
}
fixq15_t q15_sub_sat(fixq15_t a, fixq15_t b)
{
    bool s = false;
    return q15_sub_sat_flag(a, b, &s);
}
fixq15_t q15_neg_sat(fixq15_t a)
{
    bool s = false;
    return (fixq15_t)clamp_s64(-(int64_t)a, INT16_MIN, INT16_MAX, &s);
}
fixq15_t q15_abs_sat(fixq15_t a)
{
    return (a < 0) ? q15_neg_sat(a) : a;
}

fixq31_t q31_add_sat_flag(fixq31_t a, fixq31_t b, bool *sat)
{
    return (fixq31_t)clamp_s64((int64_t)a + b, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_sub_sat_flag(fixq31_t a, fixq31_t b, bool *sat)
{
    return (fixq31_t)clamp_s64((int64_t)a - b, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_add_sat(fixq31_t a, fixq31_t b)
{
    bool s = false;
    return q31_add_sat_flag(a, b, &s);
}
fixq31_t q31_sub_sat(fixq31_t a, fixq31_t b)
{
    bool s = false;
    return q31_sub_sat_flag(a, b, &s);
}
fixq31_t q31_neg_sat(fixq31_t a)
{
    bool s = false;
    return (fixq31_t)clamp_s64(-(int64_t)a, INT32_MIN, INT32_MAX, &s);
}
fixq31_t q31_abs_sat(fixq31_t a)
{
    return (a < 0) ? q31_neg_sat(a) : a;
}

q16_16_t q16_16_add_sat_flag(q16_16_t a, q16_16_t b, bool *sat)
{
    return q31_add_sat_flag(a, b, sat);
}
q16_16_t q16_16_sub_sat_flag(q16_16_t a, q16_16_t b, bool *sat)
{
    return q31_sub_sat_flag(a, b, sat);
}
q16_16_t q16_16_add_sat(q16_16_t a, q16_16_t b)
{
    return q31_add_sat(a, b);
}
q16_16_t q16_16_sub_sat(q16_16_t a, q16_16_t b)
{
    return q31_sub_sat(a, b);
}
q16_16_t q16_16_neg_sat(q16_16_t a)
{
    return q31_neg_sat(a);
}
q16_16_t q16_16_abs_sat(q16_16_t a)
{
    return q31_abs_sat(a);
}

/* ------------------------------------------------------------------ multiply, divide */
fixq15_t q15_mul_sat_flag(fixq15_t a, fixq15_t b, bool *sat)
{
    return (fixq15_t)shr_rnd_sat((int64_t)a * b, 15u, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_mul_sat(fixq15_t a, fixq15_t b)
{
    bool s = false;
    return q15_mul_sat_flag(a, b, &s);
}
fixq31_t q31_mul_sat_flag(fixq31_t a, fixq31_t b, bool *sat)
{
    return (fixq31_t)shr_rnd_sat((int64_t)a * b, 31u, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_mul_sat(fixq31_t a, fixq31_t b)
{
    bool s = false;
    return q31_mul_sat_flag(a, b, &s);
}
q16_16_t q16_16_mul_sat_flag(q16_16_t a, q16_16_t b, bool *sat)
{
    return (q16_16_t)shr_rnd_sat((int64_t)a * b, 16u, INT32_MIN, INT32_MAX, sat);
}
q16_16_t q16_16_mul_sat(q16_16_t a, q16_16_t b)
{
    bool s = false;
    return q16_16_mul_sat_flag(a, b, &s);
}
q16_16_t q16_16_mul_q31_sat_flag(q16_16_t a, fixq31_t b, bool *sat)
{
    return (q16_16_t)shr_rnd_sat((int64_t)a * b, 31u, INT32_MIN, INT32_MAX, sat);
}
q16_16_t q16_16_mul_q31_sat(q16_16_t a, fixq31_t b)
{
    bool s = false;
    return q16_16_mul_q31_sat_flag(a, b, &s);
}

/* num * 2^frac / den, rounded (remainder compared on magnitudes), saturated. |num|,|den| <= 2^31. */
static int64_t div_gen(int64_t num, int64_t den, unsigned frac, int64_t lo, int64_t hi, bool *sat)
{
    if (den == 0) {
        *sat = true;
        return (num > 0) ? hi : ((num < 0) ? lo : 0);
    }
    const uint64_t n = mag64(num) << frac; /* <= 2^62 */
    const uint64_t d = mag64(den);
    uint64_t q = n / d;
    const uint64_t r = n % d;
    if (r >= d - r) {
        q++;
    }
    return from_sign_mag_sat((num < 0) != (den < 0), q, lo, hi, sat);
}
fixq15_t q15_div_sat_flag(fixq15_t num, fixq15_t den, bool *sat)
{
    return (fixq15_t)div_gen(num, den, 15u, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_div_sat(fixq15_t num, fixq15_t den)
{
    bool s = false;
    return q15_div_sat_flag(num, den, &s);
}
fixq31_t q31_div_sat_flag(fixq31_t num, fixq31_t den, bool *sat)
{
    return (fixq31_t)div_gen(num, den, 31u, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_div_sat(fixq31_t num, fixq31_t den)
{
    bool s = false;
    return q31_div_sat_flag(num, den, &s);
}
q16_16_t q16_16_div_sat_flag(q16_16_t num, q16_16_t den, bool *sat)
{
    return (q16_16_t)div_gen(num, den, 16u, INT32_MIN, INT32_MAX, sat);
}
q16_16_t q16_16_div_sat(q16_16_t num, q16_16_t den)
{
    bool s = false;
    return q16_16_div_sat_flag(num, den, &s);
}

/* ------------------------------------------------------------------ shifts */
static int64_t shl_gen(int64_t x, unsigned n, unsigned width, int64_t lo, int64_t hi, bool *sat)
{
    if (x == 0) {
        return 0;
    }
    if (n >= width) {
        *sat = true;
        return (x > 0) ? hi : lo;
    }
    return from_sign_mag_sat(x < 0, mag64(x) << n, lo, hi, sat); /* <= 2^31 * 2^31 */
}
fixq15_t q15_shl_sat_flag(fixq15_t x, unsigned n, bool *sat)
{
    return (fixq15_t)shl_gen(x, n, 16u, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_shl_sat(fixq15_t x, unsigned n)
{
    bool s = false;
    return q15_shl_sat_flag(x, n, &s);
}
fixq15_t q15_shr_rnd(fixq15_t x, unsigned n)
{
    bool s = false;
    return (fixq15_t)shr_rnd_sat(x, n, INT16_MIN, INT16_MAX, &s);
}
fixq31_t q31_shl_sat_flag(fixq31_t x, unsigned n, bool *sat)
{
    return (fixq31_t)shl_gen(x, n, 32u, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_shl_sat(fixq31_t x, unsigned n)
{
    bool s = false;
    return q31_shl_sat_flag(x, n, &s);
}
fixq31_t q31_shr_rnd(fixq31_t x, unsigned n)
{
    bool s = false;
    return (fixq31_t)shr_rnd_sat(x, n, INT32_MIN, INT32_MAX, &s);
}
q16_16_t q16_16_shl_sat_flag(q16_16_t x, unsigned n, bool *sat)
{
    return q31_shl_sat_flag(x, n, sat);
}
q16_16_t q16_16_shl_sat(q16_16_t x, unsigned n)
{
    return q31_shl_sat(x, n);
}
q16_16_t q16_16_shr_rnd(q16_16_t x, unsigned n)
{
    return q31_shr_rnd(x, n);
}

/* ------------------------------------------------------------------ accumulation */
int64_t fixq_add_s64_sat_flag(int64_t a, int64_t b, bool *sat)
{
    if (b > 0 && a > INT64_MAX - b) {
        *sat = true;
        return INT64_MAX;
    }
    if (b < 0 && a < INT64_MIN - b) {
        *sat = true;
        return INT64_MIN;
    }
    return a + b;
}
int64_t fixq_add_s64_sat(int64_t a, int64_t b)
{
    bool s = false;
    return fixq_add_s64_sat_flag(a, b, &s);
}

int64_t q15_mac_q2_30_flag(int64_t acc, fixq15_t a, fixq15_t b, bool *sat)
{
    return fixq_add_s64_sat_flag(acc, (int64_t)a * b, sat);
}
int64_t q15_mac_q2_30(int64_t acc, fixq15_t a, fixq15_t b)
{
    bool s = false;
    return q15_mac_q2_30_flag(acc, a, b, &s);
}
fixq15_t q15_from_q2_30_sat_flag(int64_t acc, bool *sat)
{
    return (fixq15_t)shr_rnd_sat(acc, 15u, INT16_MIN, INT16_MAX, sat);
}
fixq15_t q15_from_q2_30_sat(int64_t acc)
{
    bool s = false;
    return q15_from_q2_30_sat_flag(acc, &s);
}
int64_t q31_mac_q2_62_flag(int64_t acc, fixq31_t a, fixq31_t b, bool *sat)
{
    return fixq_add_s64_sat_flag(acc, (int64_t)a * b, sat); /* |a*b| <= 2^62 */
}
int64_t q31_mac_q2_62(int64_t acc, fixq31_t a, fixq31_t b)
{
    bool s = false;
    return q31_mac_q2_62_flag(acc, a, b, &s);
}
fixq31_t q31_from_q2_62_sat_flag(int64_t acc, bool *sat)
{
    return (fixq31_t)shr_rnd_sat(acc, 31u, INT32_MIN, INT32_MAX, sat);
}
fixq31_t q31_from_q2_62_sat(int64_t acc)
{
    bool s = false;
    return q31_from_q2_62_sat_flag(acc, &s);
}
int64_t q16_16_mac_q32_32_flag(int64_t acc, q16_16_t a, q16_16_t b, bool *sat)
{
    return fixq_add_s64_sat_flag(acc, (int64_t)a * b, sat);
}
int64_t q16_16_mac_q32_32(int64_t acc, q16_16_t a, q16_16_t b)
{
    bool s = false;
    return q16_16_mac_q32_32_flag(acc, a, b, &s);
}
q16_16_t q16_16_from_q32_32_sat_flag(int64_t acc, bool *sat)
{
    return (q16_16_t)shr_rnd_sat(acc, 16u, INT32_MIN, INT32_MAX, sat);
}
q16_16_t q16_16_from_q32_32_sat(int64_t acc)
{
    bool s = false;
    return q16_16_from_q32_32_sat_flag(acc, &s);
}

/* ------------------------------------------------------------------ Q17.47 */
q16_16_t q16_16_from_q17_47_sat_flag(int64_t x, bool *sat)
{
    return (q16_16_t)shr_rnd_sat(x, 31u, INT32_MIN, INT32_MAX, sat);
}
q16_16_t q16_16_from_q17_47_sat(int64_t x)
{
    bool s = false;
    return q16_16_from_q17_47_sat_flag(x, &s);
}

/* ------------------------------------------------------------------ gains */
bool fixq_gain_from_f64(double g, fixq_gain_t *out)
{
    out->mant_q31 = 0;
    out->exp = 0;
    if (!isfinite(g)) {
        return false;
    }
    int e = 0;
    const double m = frexp(g, &e); /* g = m 2^e, 0.5 <= |m| < 1, or m = 0 */
    double mq = floor(fabs(m) * 2147483648.0 + 0.5);
    if (mq >= 2147483648.0) { /* rounded up to 1.0: renormalise */
        mq = 1073741824.0;
        e++;
    }
    if (!(mq > 0.0)) {
        return true; /* exactly zero */
    }
    if (e < FIXQ_GAIN_EXP_MIN || e > FIXQ_GAIN_EXP_MAX) {
        return false;
    }
    const int32_t mi = (int32_t)mq;
    out->mant_q31 = (m < 0.0) ? -mi : mi;
    out->exp = (int8_t)e;
    return true;
}

bool fixq_gain_from_f32(float g, fixq_gain_t *out)
{
    out->mant_q31 = 0;
    out->exp = 0;
    if (!isfinite(g)) {
        return false;
    }
    if (!(g > 0.0f) && !(g < 0.0f)) {
        return true; /* exactly zero */
    }
    const bool neg = g < 0.0f;
    float m = neg ? -g : g;
    int e = 0;
    while (m >= 1.0f) { /* scaling by 2 is exact */
        m *= 0.5f;
        e++;
        if (e > FIXQ_GAIN_EXP_MAX) {
            return false;
        }
    }
    while (m < 0.5f) {
        m *= 2.0f;
        e--;
        if (e < FIXQ_GAIN_EXP_MIN) {
            return false;
        }
    }
    const int32_t mi = (int32_t)(m * 2147483648.0f); /* exact: m has 24 bits, m < 1 */
    out->mant_q31 = neg ? -mi : mi;
    out->exp = (int8_t)e;
    return true;
}

float fixq_gain_to_f32(fixq_gain_t g)
{
    float v = (float)g.mant_q31 * (1.0f / 2147483648.0f);
    for (int e = g.exp; e > 0; e--) {
        v *= 2.0f;
    }
    for (int e = g.exp; e < 0; e++) {
        v *= 0.5f;
    }
    return v;
}

/* p 2^k (p = x mant, |p| < 2^62, k in [-62, 31]) rounded (ties away from zero) and saturated to
 * int64: the result of q17_47_mul_gain_sat_flag when its 96-bit product is p 2^(31 + k - 31). */
static int64_t scale_p2_sat(int64_t p, int k, bool *sat)
{
    if (k >= 0) {
        const uint64_t m = mag64(p);
        if (m > (UINT64_C(1) << (62 - k))) { /* m 2^k > 2^62 >= what needs no check below */
            if (m > ((uint64_t)INT64_MAX >> k) + ((p < 0) ? 1u : 0u)) {
                *sat = true;
                return (p < 0) ? INT64_MIN : INT64_MAX;
            }
        }
        return from_sign_mag_sat(p < 0, m << k, INT64_MIN, INT64_MAX, sat);
    }
    return from_sign_mag_sat(p < 0, shr_rnd_u64(mag64(p), (unsigned)-k), INT64_MIN, INT64_MAX, sat);
}

int64_t q17_47_mul_gain_sat_flag(int64_t x, fixq_gain_t g, bool *sat)
{
    /* Two exact 32x32->64 shortcuts, bit for bit the general path below: x a Q16.16 value in
     * Q17.47 (x = v 2^31, v int32: the states and differences the blocks form from Q16.16
     * signals), or |x| < 2^31 (integer counts). Then x mant is one product below 2^62. */
    const int32_t gm = g.mant_q31;
    if (g.exp <= FIXQ_GAIN_EXP_MAX && g.exp >= FIXQ_GAIN_EXP_MIN) {
        if ((mag64(x) & UINT64_C(0x7FFFFFFF)) == 0u && x >= -(INT64_C(1) << 62) &&
            x < (INT64_C(1) << 62)) {
            const int32_t v = (int32_t)fixq_asr_s64(x, 31u);
            return scale_p2_sat((int64_t)v * gm, g.exp, sat);
        }
        if (x >= INT32_MIN && x <= INT32_MAX) {
            return fixq_mul_s32_gain((int32_t)x, g); /* exact product, a rounded right shift */
        }
    }
    int e = g.exp;
    if (e > FIXQ_GAIN_EXP_MAX) {
        e = FIXQ_GAIN_EXP_MAX;
    }
    if (e < FIXQ_GAIN_EXP_MIN) {
        e = FIXQ_GAIN_EXP_MIN;
    }
    /* x * mant * 2^(e - 31): 96-bit magnitude product, right shift by 31 - e in [0, 71]. */
    const u128_t p = shr_rnd_u128(mul_u64(mag64(x), mag64(g.mant_q31)), (unsigned)(31 - e));
    const bool neg = (x < 0) != (g.mant_q31 < 0);
    if (p.hi != 0u) {
        *sat = true;
        return neg ? INT64_MIN : INT64_MAX;
    }
    return from_sign_mag_sat(neg, p.lo, INT64_MIN, INT64_MAX, sat);
}
int64_t q17_47_mul_gain_sat(int64_t x, fixq_gain_t g)
{
    bool s = false;
    return q17_47_mul_gain_sat_flag(x, g, &s);
}

/* ------------------------------------------------------------------ gains at a shared scale */
bool fixq_gain_at_scale(double g, unsigned s, int32_t *out)
{
    *out = 0;
    if (!isfinite(g) || s > FIXQ_SCALE_MAX) {
        return false;
    }
    const double m = floor(fabs(ldexp(g, (int)s)) + 0.5); /* ldexp: exact */
    if (!(m < (double)FIXQ_GAIN_S_LIM)) {
        return false;
    }
    *out = (g < 0.0) ? -(int32_t)m : (int32_t)m;
    return true;
}

bool fixq_scale_pick(const double *g, unsigned n, unsigned *s)
{
    for (unsigned k = FIXQ_SCALE_MAX; k >= FIXQ_SCALE_MIN; --k) {
        bool ok = true;
        int32_t m;
        for (unsigned i = 0; i < n && ok; ++i) {
            ok = fixq_gain_at_scale(g[i], k, &m);
        }
        if (ok) {
            *s = k;
            return true;
        }
    }
    *s = 0u;
    return false;
}

double fixq_gain_at_scale_to_f64(int32_t g_s, unsigned s)
{
    return ldexp((double)g_s, -(int)s);
}

/* ------------------------------------------------------------------ sin, cos
 * Constants from robot-bench gen-fixq-consts (exact rational arithmetic). */
#define TWO_OVER_PI_U0_64 UINT64_C(11743562013128004906)
/* sin(pi/2 f) = f * sum_k S[k] w^k, cos(pi/2 f) = sum_k C[k] w^k, w = f^2, Q3.60, |f| <= 1/2. */
static const int64_t sin_coef_q60[7] = {
    INT64_C(1811004864519280711), INT64_C(-744745899218905439), INT64_C(91879342557802013),
    INT64_C(-5397695021890950),   INT64_C(184976092165948),     INT64_C(-4149183757585),
    INT64_C(65626285697)};
static const int64_t cos_coef_q60[8] = {
    INT64_C(1152921504606846976), INT64_C(-1422359894497287770), INT64_C(292461030722154733),
    INT64_C(-24053955633020904),  INT64_C(1059834939193175),     INT64_C(-29055976611915),
    INT64_C(543126883801),        INT64_C(-7363252037)};

/* a (Q3.60, signed, |a| < 8) * w (Q3.60, 0 <= w < 8) -> Q3.60, rounded. */
static int64_t mul_q60(int64_t a, uint64_t w)
{
    const u128_t p = shr_rnd_u128(mul_u64(mag64(a), w), 60u);
    const int64_t m = (int64_t)p.lo; /* < 2^63 for the magnitudes used here */
    return (a < 0) ? -m : m;
}

static int64_t horner_q60(const int64_t *c, unsigned n, uint64_t w)
{
    int64_t p = c[n - 1u];
    for (unsigned k = n - 1u; k > 0u; k--) {
        p = mul_q60(p, w) + c[k - 1u];
    }
    return p;
}

void q16_16_sincos_q31(q16_16_t angle_rad, fixq31_t *sin_out, fixq31_t *cos_out)
{
    /* |angle| * 2/pi in quarter turns, Q16.48 (|angle| <= 2^15 rad -> < 2^15 quarter turns). */
    const uint64_t ua = mag64(angle_rad);
    const uint64_t t48 = shr_rnd_u128(mul_u64(ua, TWO_OVER_PI_U0_64), 32u).lo;
    const uint64_t quadrant = (t48 + (UINT64_C(1) << 47)) >> 48; /* nearest quarter turn */
    const int64_t f48 = (int64_t)t48 - (int64_t)(quadrant << 48); /* in [-2^47, 2^47] */
    const uint64_t g60 = mag64(f48) << 12;                        /* |f| in Q.60, <= 2^59 */
    const uint64_t w60 = shr_rnd_u128(mul_u64(g60, g60), 60u).lo; /* f^2 */
    int64_t s = mul_q60(horner_q60(sin_coef_q60, 7u, w60), g60);  /* sin(pi/2 |f|) */
    const int64_t c = horner_q60(cos_coef_q60, 8u, w60);          /* cos(pi/2 f) */
    if (f48 < 0) {
        s = -s;
    }
    int64_t sv, cv;
    switch (quadrant & 3u) {
    case 0u: sv = s;  cv = c;  break;
    case 1u: sv = c;  cv = -s; break;
    case 2u: sv = -s; cv = -c; break;
    default: sv = -c; cv = s;  break;
    }
    if (angle_rad < 0) {
        sv = -sv;
    }
    bool sat = false;
    *sin_out = (fixq31_t)shr_rnd_sat(sv, 29u, INT32_MIN, INT32_MAX, &sat);
    *cos_out = (fixq31_t)shr_rnd_sat(cv, 29u, INT32_MIN, INT32_MAX, &sat);
}

fixq31_t q16_16_sin_q31(q16_16_t angle_rad)
{
    fixq31_t s, c;
    q16_16_sincos_q31(angle_rad, &s, &c);
    return s;
}

fixq31_t q16_16_cos_q31(q16_16_t angle_rad)
{
    fixq31_t s, c;
    q16_16_sincos_q31(angle_rad, &s, &c);
    return c;
}
