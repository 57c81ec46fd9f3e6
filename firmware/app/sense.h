/*
 * firmware/app/sense.h - the application's sensing of one joint: absolute Gray encoder -> joint
 * angle, velocity estimate, absolute vs incremental cross-check; float and Q16.16 twins.
 *
 * Per period (app_step, every T_s = APP_TS_S = 1 ms, one call for every joint):
 *   1. decode the absolute Gray encoder (firmware/core/encoder.h, enc_abs_f32: Gray -> count ->
 *      multi-turn angle) to the joint angle q (rad); a jump larger than max_jump_counts in one
 *      period is rejected by the block (last good angle held, velocity held): SENSE_EV_REJECT;
 *      the first sample after sense_restart picks the encoder turn nearest to q_i (the
 *      trajectory's start), since a single-turn absolute encoder cannot tell its turn;
 *   2. velocity estimate (firmware/core/velest.h, velest_diff_f32): backward difference of the
 *      motor-side incremental counter (vel_source = incremental) or of the unwrapped absolute
 *      count (vel_source = absolute), through a first-order low-pass of bandwidth
 *      vel_filter_rad_s (0: no filter), spread over n_periods (the periods since the last sensed
 *      state: 1, or more after held periods);
 *   3. where enabled (app_xcheck_t) the absolute angle is cross-checked against the incremental
 *      counter: M consecutive periods beyond tol return SENSE_EV_XCHECK.
 * Q16.16 twin (sense_step_q16_16): the same blocks' Q16.16 twins, scaled at init to the servo's
 * theta = gear q, integer only from the encoder words to theta and its rate; any saturation in
 * the period returns SENSE_EV_QSAT (once per call).
 *
 * The caller (app.c) turns the events into its fault latch and counters: REJECT -> err.enc_jump
 * and APP_FAULT_ENCODER, XCHECK -> APP_FAULT_ENC_XCHECK (err.enc_xcheck once per latch), QSAT ->
 * err.q_overflow. No heap, no globals; the caller owns app_sense_t (in app_t).
 *
 * Cost: float ~ 1 Gray decode + ~20 flops per call; Q16.16 ~6 gain multiplies (64x32).
 */
#ifndef FIRMWARE_APP_SENSE_H
#define FIRMWARE_APP_SENSE_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/app/app_defs.h"
#include "firmware/core/encoder.h"
#include "firmware/core/fixq.h"
#include "firmware/core/velest.h"
#include "msgs/wire.h"

typedef enum {
    app_vel_absolute = 0,    /* difference of the unwrapped absolute angle */
    app_vel_incremental = 1  /* difference of the motor-side incremental counter */
} app_vel_source_t;

/* Encoder plausibility cross-check (stuck encoder). Every period the joint angle from the
 * incremental counter, q_incr = q_abs(start) + incr_dir * 2pi (counts - counts(start)) /
 * (incr_cpr * incr_gear) (start = first sample after app_init / app_reset / app_clear_fault;
 * counts differenced modulo 2^32 and summed exactly in 64 bits), is compared with the absolute
 * angle q_abs. |q_abs - q_incr| > tol for M consecutive periods latches APP_FAULT_ENC_XCHECK
 * (err.enc_xcheck counted once per latch). A frozen absolute word or a frozen counter is caught
 * as soon as the joint has moved tol + the M periods; at rest a stuck encoder is harmless and
 * undetectable. Both words are sampled at the same instant (the state), so a rigid transmission
 * gives no lag between them: the bound is quantization only. */
typedef enum {
    app_xcheck_auto = 0,     /* on iff vel_source = incremental (then both encoders exist) */
    app_xcheck_off = 1,
    app_xcheck_on = 2
} app_xcheck_t;

/* Absolute encoder: angle = dir * (count * 2pi / 2^bits - offset_rad) / gear_enc, unwrapped.
 * bits in 1..16 (wire_state_t.enc_gray is 16 bits); gear_enc > 0 (1 on the joint; k_r when the
 * absolute encoder is on the motor, then the start angle must be known: q_i of the trajectory is
 * used to select the turn at the first sample); max_jump_counts in 1..2^(bits-1) - 1. */
typedef struct {
    uint8_t bits;
    int8_t dir;                /* +1 or -1 */
    float offset_rad;          /* encoder angle reading at q = 0 */
    float gear_enc;            /* encoder turns per joint turn */
    uint32_t max_jump_counts;  /* larger one-period jump = encoder fault */
    app_vel_source_t vel_source;
    float incr_cpr;            /* incremental encoder counts per motor revolution, > 0 */
    float incr_gear;           /* motor turns per joint turn (k_r), > 0 */
    int8_t incr_dir;           /* +1 or -1 */
    float vel_filter_rad_s;    /* first-order velocity filter bandwidth, 0 = none, <= 3000 */
    app_xcheck_t xcheck;       /* absolute vs incremental cross-check (above), default auto */
    float xcheck_tol_rad;      /* tol, joint rad, in [0, 1e3]; 0 = default: 4 absolute LSB
                                  (2pi / (2^bits gear_enc): 2 for the floor quantization of the
                                  start and the present sample, 2 of margin) + 2 incremental LSB
                                  (2pi / (incr_cpr incr_gear): start and present). 16-bit joint
                                  encoder, 4096 cpr x k_r 100: 3.8e-4 + 3.1e-5 = 4.14e-4 rad */
    uint32_t xcheck_periods;   /* M in 0..1000; 0 = default 3 */
} app_enc_cfg_t;

/* Per-joint sensor decoding state: the core blocks (set up by sense_init, restarted by
 * sense_restart). The float fields exist in an image with a float law, the Q16.16 ones in an
 * image with a Q16.16 law (app_laws.h). */
typedef struct {
    uint8_t started;          /* 0 until the first sample after app_init / app_reset */
#if APP_LAWS_F32
    enc_abs_f32_t enc;        /* Gray decode, multi-turn unwrap, jump rejection */
    velest_diff_f32_t vel;    /* backward difference + first-order low-pass */
    float q_offset_rad;       /* dir * offset_rad / gear_enc, subtracted from the block's angle */
    float q_i_rad;            /* trajectory start: the first sample's turn is the one nearest */
    float q_rad;
    float qd_rad_s;
    float xcheck_rad_count;   /* joint rad per incremental count, signed by incr_dir */
    float xcheck_q0_rad;      /* q_abs at the start sample */
    float xcheck_e_rad;       /* monitor: q_abs - q_incr of the last sample (float path) */
#endif
    /* encoder cross-check (app_enc_cfg_t.xcheck), resolved by sense_init */
    uint8_t xcheck_on;
    uint32_t xcheck_m;        /* M */
    float xcheck_tol_rad;     /* tol */
    uint32_t xcheck_last;     /* counter word of the previous sample */
    int64_t xcheck_counts;    /* counts since the start sample (exact) */
    uint32_t xcheck_run;      /* consecutive periods beyond tol */
#if APP_LAWS_Q16_16
    /* Q16.16 twin (cfg.arith = q16_16; the float fields above are then not used on the 1 kHz
     * path): integer only from the encoder words to theta = servo.gear q and its rate. Set up by
     * app_init (scales computed once, in double), restarted by app_reset like the float twin. */
    enc_abs_q16_16_t enc_q;   /* Gray decode, unwrap, jump rejection, scaled to theta: block
                                 gear_ratio = gear_enc / servo.gear */
    velest_diff_q16_16_t vel_q; /* backward difference + low-pass, counts -> thetadot */
    q16_16_t th_offset_q16_16;  /* servo.gear * dir * offset_rad / gear_enc, theta rad */
    int64_t start_counts;       /* encoder position (turns 2^bits + c) nearest q_i: start turn */
    q16_16_t th_q16_16;         /* theta = servo.gear q, rad (0 after reset) */
    q16_16_t thd_q16_16;        /* thetadot, rad/s */
    fixq_gain_t xcheck_th_count; /* theta Q16.16 LSB per incremental count, signed by incr_dir */
    int64_t xcheck_tol_q16_16;  /* tol on theta, Q16.16 LSB (xcheck_tol_rad servo.gear) */
    q16_16_t xcheck_th0_q16_16; /* theta_abs at the start sample */
    int64_t xcheck_e_q16_16;    /* monitor: theta_abs - theta_incr of the last sample, Q16.16 */
#endif
} app_sense_t;

/* Events of one joint in one sense_step_* call (or-ed); joint j's are shifted by
 * SENSE_EV_BITS * j in the returned word: SENSE_EV_OF(ev, j) extracts them. */
#define SENSE_EV_REJECT 0x1u /* sample rejected by the encoder block (jump, turn counter limit) */
#define SENSE_EV_XCHECK 0x2u /* cross-check beyond tol for >= M consecutive periods */
#define SENSE_EV_QSAT 0x4u   /* Q16.16 twin: a saturation in the sensing this period */
#define SENSE_EV_BITS 4u
#define SENSE_EV_OF(ev, j) (((ev) >> (SENSE_EV_BITS * (j))) & 0xFu)

/* Checks the blocks' configuration and sets up one joint's sensing from e (already range-checked
 * by app_init: app.c check_enc), the trajectory start q_i_rad (start turn), the servo gear
 * (theta = gear q, Q16.16 twin) and the arithmetic (fixed != 0: Q16.16 twin set up too; in an
 * image without float laws only the twin). Returns app_ok, app_err_encoder (a block rejects its
 * configuration) or app_err_arith (a Q16.16 scale outside its range). Leaves s not started. */
app_status_t sense_init(app_sense_t *s, const app_enc_cfg_t *e, float q_i_rad, float gear,
                        int fixed);

/* The next sample restarts the blocks (their configuration and counters kept): q, theta and
 * the rates read 0 until then. */
void sense_restart(app_sense_t *s);

/* One period of every joint (one call per period: the per-joint work inlines): in = the state
 * (enc_gray[j] the absolute word, enc_incr_counts[j] the incremental counter modulo 2^32),
 * n_periods = periods since the last sensed state (>= 1); joints 0 .. n_joints - 1
 * (1..APP_MAX_JOINTS). Returns the events, SENSE_EV_OF(ev, j) for joint j; 0: none. */
#if APP_LAWS_F32
/* Float: updates s[j].q_rad, s[j].qd_rad_s (held on a rejected sample). */
unsigned sense_step_f32(app_sense_t *s, const app_enc_cfg_t *e,
                        unsigned n_joints, const wire_state_t *in, uint32_t n_periods);
#endif
#if APP_LAWS_Q16_16
/* Q16.16 (needs sense_init with fixed != 0): updates s[j].th_q16_16, s[j].thd_q16_16
 * (theta = gear q, rad, and its rate; held on a rejected sample). */
unsigned sense_step_q16_16(app_sense_t *s, const app_enc_cfg_t *e,
                           unsigned n_joints, const wire_state_t *in, uint32_t n_periods);
#endif

#endif /* FIRMWARE_APP_SENSE_H */
