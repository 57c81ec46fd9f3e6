/* Absolute (Gray-code) encoder block with multi-turn unwrapping and plausibility fault, float and
 * Q16.16 twins (Siciliano et al., Sect. 5.4.1 and Problem 5.5).
 *
 * Signal chain per period:   raw Gray word --gray_to_bin_u32--> binary count b (0 .. 2^w - 1)
 *   c = (b - offset_counts) mod 2^w          count within one encoder turn, 0 at the joint zero
 *   turns += wrap of c (+1 when c passes 2^w - 1 -> 0 going forwards, -1 backwards)
 *   angle_rad = direction * (turns + c / 2^w) * 2 pi / gear_ratio
 * gear_ratio = encoder turns per joint turn (the k_r of docs/conventions.md when the encoder sits
 * on the motor shaft, 1 when it sits on the joint). With gear_ratio > 1 one encoder turn is only a
 * fraction of a joint turn, so the block counts encoder turns.
 *
 * Start-up / multi-turn ambiguity: an absolute single-turn encoder cannot tell WHICH encoder turn
 * it is in after power-up. The first sample after _init or _reset is taken to lie in encoder turn
 * `turns` (0 after _init); the application sets it from homing or a joint-side reference with
 * _reset. The counter is a signed 32-bit number of encoder turns.
 *
 * ENCODER FAULT (plausibility): between two samples the count can change by at most
 * cfg.max_step_counts (the physical speed limit times the period, in counts, rounded up). A sample
 * whose shortest circular distance to the last ACCEPTED sample is larger is rejected:
 *   self->core.err.jump is incremented (never cleared by the block),
 *   self->core.fault is set and stays set (latched) until _reset(),
 *   the output holds the last good angle and the reference stays the last good sample, so a
 *   later sample close to the last good one is accepted again (a single corrupted word does not
 *   stall the joint); only the latch tells the application that something happened. A real move
 *   of more than max_step_counts while samples were rejected leaves the block rejecting every
 *   sample (the turn count can no longer be trusted) until the application calls _reset().
 * Only _reset() (or _init()) clears the latch; the err counters are never cleared.
 * max_step_counts must be below half a turn (2^(w-1)) so the direction of a move is unambiguous;
 * a legal move of exactly max_step_counts per period is accepted.
 *
 * Cost: gray decode (5 shift/xor) + ~10 integer ops; float output ~4 flops; Q16.16 output, when
 * one count is at least 0.5 Q16.16 LSB, one 32x32->64 multiply and a rounding shift inside the
 * turn range fixed at init (below), a 64-bit multiply (three 32x32 multiplies) beyond it; else one
 * fixq q17_47_mul_gain_sat. No loops, no heap.
 */
#ifndef FIRMWARE_CORE_ENCODER_H
#define FIRMWARE_CORE_ENCODER_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/core/fixq.h"

typedef enum {
    enc_status_ok = 0,
    enc_status_bad_cfg = 1, /* NULL pointer or a cfg field out of its documented range */
} enc_status_t;

typedef struct {
    unsigned width_bits;      /* 2 .. 32 bits per turn (2^width counts per encoder turn) */
    uint32_t offset_counts;   /* binary count read at joint zero, 0 .. 2^width - 1 */
    int direction;            /* +1: angle grows with the count, -1: reversed */
    float gear_ratio;         /* encoder turns per joint turn, finite, 1e-3 .. 1e5 */
    uint32_t max_step_counts; /* largest plausible |count change| per period, 1 .. 2^(w-1) - 1 */
} enc_abs_cfg_t;

typedef struct {
    uint32_t jump;     /* samples rejected by the plausibility check (each one counted) */
    uint32_t turn_sat; /* samples rejected because the turn counter would leave int32 */
    uint32_t out_sat;  /* Q16.16 twin only: angle clamped to the Q16.16 range (|angle| >= 32768) */
} enc_abs_err_t;

/* Integer part shared by both twins. Read-only for the caller. */
typedef struct {
    enc_abs_cfg_t cfg;
    uint32_t mask;         /* 2^w - 1 */
    uint32_t last_counts;  /* last accepted c, 0 .. 2^w - 1 */
    int32_t turns;         /* encoder turns of the last accepted sample */
    int32_t start_turns;   /* turn assigned to the first sample after _reset */
    bool have_sample;      /* false until the first sample after _init/_reset */
    bool fault;            /* latched plausibility fault, cleared only by _reset */
    enc_abs_err_t err;
} enc_abs_core_t;

/* ----------------------------------------------------------------- float twin */
typedef struct {
    enc_abs_core_t core;
    float turn_per_count; /* 2^-w, exact */
    float rad_per_turn;   /* direction * 2 pi / gear_ratio */
    float angle_rad;      /* last output (0 before the first sample) */
} enc_abs_f32_t;

/* Validates cfg (see the field ranges) and resets with turns = 0. Returns enc_status_bad_cfg and
 * leaves *self unusable if anything is out of range. */
enc_status_t enc_abs_f32_init(enc_abs_f32_t *self, const enc_abs_cfg_t *cfg);
/* Clears the latched fault; the next sample is accepted unconditionally as lying in encoder turn
 * `turns`. Counters in err are kept. */
void enc_abs_f32_reset(enc_abs_f32_t *self, int32_t turns);
/* One period: raw_gray is the encoder word (bits at and above width_bits are ignored). Returns the
 * joint angle in rad (the held last good value on a fault). Cannot fail. Resolution: one count is
 * 2 pi / (2^w gear_ratio) rad; the float result is additionally rounded to float (24-bit
 * mantissa), so the error is <= 0.5 count only while that count is above ~4 ulp of the angle. */
float enc_abs_f32_step(enc_abs_f32_t *self, uint32_t raw_gray);

/* ----------------------------------------------------------------- Q16.16 twin */
/* One count is k = direction 2 pi 2^16 / (2^w gear_ratio) Q16.16 LSB (init, double). Two forms,
 * chosen at init:
 *  - |k| >= 0.5 (at most 2^19.7 counts per joint turn: every joint-side encoder to 19 bits,
 *    motor-side ones with 2^w gear_ratio up to that): the shared-scale form of fixq.h, k_s =
 *    round(k 2^s) normalised (|k_s| in [2^29, 2^30), relative error <= 2^-30), angle =
 *    floor(total k_s 2^-s + 1/2) (ties toward +inf) with total = turns 2^w + c. The product is
 *    formed only for |total| <= total_lim = floor(2^(31+s) / |k_s|) + 1, where it is below 2^62
 *    (exact in int64); beyond, the angle is beyond +-32768 rad and saturates by its sign. For
 *    turns in [fast_turns_lo, fast_turns_hi] (init: every c gives |total| <= N, N the largest
 *    value with |total k_s| < 2^(31+s) - 2^(s-1), at most 2^31 - 1) the same angle is formed with
 *    one 32x32->64 multiply and no saturation test, bit for bit the same value.
 *  - |k| < 0.5 (finer encoders): q16_per_count as a fixq_gain_t (31-bit mantissa, relative
 *    2^-31), the product formed in 96 bits by q17_47_mul_gain_sat (ties away from zero). */
typedef struct {
    enc_abs_core_t core;
    int32_t count_s;           /* k at scale s; 0: the fixq_gain_t form */
    uint8_t s;                 /* 1 .. 30 */
    int64_t total_lim;         /* |total| beyond this saturates (shared-scale form) */
    int32_t half_s;            /* 2^(s-1), the rounding (shared-scale form) */
    int32_t fast_turns_lo;     /* turns in [lo, hi]: total fits int32 and its angle is in range */
    int32_t fast_turns_hi;     /* (lo > hi: never; the fixq_gain_t form) */
    fixq_gain_t q16_per_count; /* k with a 31-bit mantissa (the form for |k| < 0.5) */
    q16_16_t angle_rad_q16_16; /* last output */
} enc_abs_q16_16_t;

/* As enc_abs_f32_init; additionally bad_cfg if one count is outside [2^-41, 2^31) Q16.16 LSBs
 * (i.e. never for the documented ranges). Init computes the scale in double (init-time only). */
enc_status_t enc_abs_q16_16_init(enc_abs_q16_16_t *self, const enc_abs_cfg_t *cfg);
void enc_abs_q16_16_reset(enc_abs_q16_16_t *self, int32_t turns);
/* Joint angle, Q16.16 rad: (turns 2^w + c) k rounded once, error <= 0.5 LSB + 2^-30 relative
 * (the count's gain at its scale; 2^-31 in the fixq_gain_t form); saturated to [-32768, 32768)
 * rad, counted in err.out_sat. */
q16_16_t enc_abs_q16_16_step(enc_abs_q16_16_t *self, uint32_t raw_gray);

#endif /* FIRMWARE_CORE_ENCODER_H */
