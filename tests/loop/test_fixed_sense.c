/* The Q16.16 arithmetic path of firmware/app (cfg.arith = q16_16) is integer from the encoder
 * words to the command (app.h app_sense_t Q16.16 twin, sense.c sense_step_q16_16, the laws of
 * ctl_joint_indep_q.c). Checks:
 *  1. white box, closed loop (tools/harness): every float field of the float sensing pipeline
 *     (the float encoder and velocity blocks, offsets, cross-check state, the float angles in
 *     app_sense_t and app_monitor_t, the float servo states) is overwritten with NaN before
 *     every period; the q16_16 scenarios must give BIT-IDENTICAL commands and plant trajectories
 *     to the unpoisoned run. A fixed law or sensing step that read any of them would output NaN
 *     (fault latched, u = 0) or at least a different number;
 *  2. the same poison on a float scenario latches APP_FAULT_NONFINITE at once: the poisoned
 *     fields are the ones a float path reads, so check 1 can fail;
 *  3. black box: the Q16.16 theta and thetadot against the exact values computed here in double
 *     from the generated encoder counts (motor-side encoder with offset and reversed direction,
 *     start turn selection, multi-turn, absolute and incremental velocity sources);
 *  4. the integer cross-check: no latch on a nominal motion, latch on a frozen word within the
 *     documented M periods;
 *  5. app_init refuses (app_err_arith) a configuration whose scales leave the Q16.16 range, which
 *     the float path accepts.
 * Run from the repository root (tools/run_tests.sh does): scenario paths are relative to it. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/scenario.h"
#include "tests/common/conf_util.h"
#include "tools/harness/harness.h"

#define TWO_PI 6.283185307179586
#define LSB_Q (1.0 / 65536.0) /* one Q16.16 LSB */

/* ------------------------------------------------------------------ 1., 2. poisoned float path */
static void poison(app_t *a)
{
    const float nan = NAN;
    for (unsigned j = 0; j < APP_N_JOINTS; ++j) {
        app_sense_t *s = &a->sense[j];
        s->enc.turn_per_count = nan;
        s->enc.rad_per_turn = nan;
        s->enc.angle_rad = nan;
        s->vel.scale = nan;
        s->vel.beta = nan;
        s->vel.vel_rad_s = nan;
        s->q_offset_rad = nan;
        s->q_rad = nan;
        s->qd_rad_s = nan;
        s->xcheck_tol_rad = nan;
        s->xcheck_rad_count = nan;
        s->xcheck_q0_rad = nan;
        s->xcheck_e_rad = nan;
        a->mon.q_rad[j] = nan;
        a->mon.qd_rad_s[j] = nan;
        a->cs.f[j].pi.integ = nan;
        a->cs.f[j].pi.u_last = nan;
        a->cs.f[j].pi.ki_ts = nan;
        a->cs.f[j].acc.z = nan;
    }
}

static void arith_q(app_config_t *c)
{
    c->arith = app_arith_q16_16;
}

static harness_t *load(const char *path, int patch_q)
{
    scenario_t sc;
    app_config_t ac;
    conf_load_cfg(path, &sc, &ac);
    if (patch_q) {
        arith_q(&ac);
    }
    return conf_init(&sc.plant, &ac);
}

static void check_unaffected(const char *path, int patch_q, double duration_s)
{
    harness_t *r = load(path, patch_q);
    harness_t *p = load(path, patch_q);
    assert_int_equal(p->app.cfg.arith, app_arith_q16_16);
    const long n = lround(duration_s * 1000.0);
    double sum_u = 0.0;
    long first_diff = -1;
    for (long k = 0; k < n; ++k) {
        poison(&p->app);
        harness_step(r);
        harness_step(p);
        sum_u += fabs((double)r->cmd.u[0]) + fabs((double)r->cmd.u[1]);
        /* Bit-identical: the fixed path never reads a poisoned field, so nothing can differ. */
        if (first_diff < 0 && (memcmp(r->cmd.u, p->cmd.u, sizeof r->cmd.u) != 0 ||
                               memcmp(r->cmd.mode, p->cmd.mode, sizeof r->cmd.mode) != 0 ||
                               memcmp(&r->sens.truth, &p->sens.truth, sizeof r->sens.truth) != 0)) {
            first_diff = k;
        }
    }
    printf("  %s (q16_16, %.1f s, float sensing poisoned): first differing period %ld "
           "(-1 = none), sum |u| %.3g V, faults %#x\n",
           path, duration_s, first_diff, sum_u, (unsigned)p->app.fault_bits);
    assert_int_equal(first_diff, -1);
    assert_true(sum_u > 1.0); /* the law really acted on the measurements (non-trivial run) */
    assert_int_equal(p->app.fault_bits, 0u);
    assert_int_equal(p->app.err.nonfinite, 0u);
    assert_int_equal(p->app.err.q_overflow, 0u);
    free(r);
    free(p);
}

static void test_poisoned_float_sensing(void **state)
{
    (void)state;
    check_unaffected("scenarios/p8_4_q.ini", 0, 5.0);
    check_unaffected("scenarios/p8_5_q.ini", 0, 1.5);
    check_unaffected("scenarios/p8_6_q.ini", 0, 2.0);
    check_unaffected("scenarios/p8_11_gains_b_q.ini", 0, 2.5); /* ct_ff: float arm model on q_d */
    check_unaffected("scenarios/p8_7_pos_pi.ini", 1, 2.0);     /* 8.7 feedforward, patched */
    check_unaffected("scenarios/p8_7_pos_vel_acc.ini", 1, 2.0);
}

static void test_poison_reaches_float_path(void **state)
{
    (void)state;
    harness_t *p = load("scenarios/p8_5.ini", 0);
    assert_int_equal(p->app.cfg.arith, app_arith_f32);
    poison(&p->app);
    harness_step(p);
    /* The float path reads the poisoned fields: the first period's output is non-finite,
     * replaced by 0 and latched. */
    assert_true((p->app.fault_bits & APP_FAULT_NONFINITE) != 0u);
    assert_int_equal(p->app.err.nonfinite, 1u);
    free(p);
}

/* ------------------------------------------------------------------ 3. theta vs exact */
static uint16_t gray16(int64_t n)
{
    const uint32_t c = (uint32_t)(n & 0xFFFF); /* n mod 2^16 (two's complement) */
    return (uint16_t)((c ^ (c >> 1)) & 0xFFFFu);
}

static int32_t word32(int64_t n)
{
    const uint32_t w = (uint32_t)(n & 0xFFFFFFFF);
    return (w <= (uint32_t)INT32_MAX) ? (int32_t)w : -(int32_t)(~w) - 1;
}

/* Joint 0: 16-bit absolute encoder on the motor (gear_enc = 100), reversed (dir = -1), offset
 * 0.3 rad, servo on the motor side (gear 100), velocity of the absolute count. Joint 1: encoder
 * on the joint (gear_enc 1, offset -1 rad), servo gear 1, velocity of a 4096-cpr incremental
 * counter on a k_r = 50 motor, with the cross-check on. Exact values (double):
 *   q = dir N 2 pi / (2^16 gear_enc) - dir offset / gear_enc,  theta = gear q
 *   thetadot = gear dir (N_k - N_(k-1)) 2 pi / (2^16 gear_enc T)       (absolute source)
 *            = gear (M_k - M_(k-1)) 2 pi / (cpr k_r T)                   (incremental source) */
static void cfg_sense(app_config_t *c, double q_i0, double q_i1)
{
    app_config_default(c);
    c->ctl = app_ctl_zero;
    c->arith = app_arith_q16_16;
    c->joint_mask = 3u;
    c->enc[0].gear_enc = 100.0f;
    c->enc[0].dir = -1;
    c->enc[0].offset_rad = 0.3f;
    c->enc[0].max_jump_counts = 30000u;
    c->servo[0].gear = 100.0f;
    c->traj[0].q_i_rad = (float)q_i0;
    c->enc[1].offset_rad = -1.0f;
    c->enc[1].vel_source = app_vel_incremental;
    c->enc[1].incr_cpr = 4096.0f;
    c->enc[1].incr_gear = 50.0f;
    c->enc[1].xcheck = app_xcheck_on;
    c->traj[1].q_i_rad = (float)q_i1;
}

static void test_theta_vs_exact(void **state)
{
    (void)state;
    const double dir0 = -1.0, ge0 = 100.0, off0 = (double)0.3f, g0 = 100.0;
    const double off1 = (double)-1.0f;
    /* Start: joint 0 in encoder turn -7 (q ~ +0.44 rad: dir -1), joint 1 at 2.5 turns. */
    const int64_t n0_start = -7 * 65536 + 12345;
    const double q0_start = dir0 * (double)n0_start * TWO_PI / (65536.0 * ge0) - dir0 * off0 / ge0;
    const int64_t n1_start = 2 * 65536 + 40000;
    const double q1_start = (double)n1_start * TWO_PI / 65536.0 - off1;
    app_config_t c;
    /* q_i 5 mrad off the true start: within half an encoder turn (31 mrad of joint 0). */
    cfg_sense(&c, q0_start + 0.005, q1_start - 0.005);
    app_t a;
    assert_int_equal(app_init(&a, &c), app_ok);
    double e_th[2] = {0.0, 0.0}, e_thd[2] = {0.0, 0.0};
    int64_t n0_prev = n0_start, m1_prev = 777;
    const int64_t m1_0 = 777;
    for (uint32_t k = 0; k < 3000u; ++k) {
        const double t = (double)k * 1e-3;
        /* Joint 0 crosses several encoder turns (motor side: 2^16 counts = 0.063 rad joint);
         * joint 1 crosses the 0 / 2pi wrap of its joint-side encoder. */
        const int64_t n0 = n0_start + (int64_t)floor(3.0e5 * sin(3.0 * t));
        const int64_t n1 = n1_start + (int64_t)floor(3.0e4 * sin(2.0 * t));
        const double q1 = (double)n1 * TWO_PI / 65536.0 - off1;
        const int64_t m1 = m1_0 + (int64_t)floor((q1 - q1_start) * 4096.0 * 50.0 / TWO_PI);
        wire_state_t s;
        memset(&s, 0, sizeof s);
        s.enc_gray[0] = gray16(n0);
        s.enc_gray[1] = gray16(n1);
        s.enc_incr_counts[1] = word32(m1);
        wire_cmd_t cmd;
        app_step(&a, &s, k, &cmd);
        const double th0 = g0 * (dir0 * (double)n0 * TWO_PI / (65536.0 * ge0) - dir0 * off0 / ge0);
        const double th1 = q1;
        const double got0 = (double)a.sense[0].th_q16_16 * LSB_Q;
        const double got1 = (double)a.sense[1].th_q16_16 * LSB_Q;
        e_th[0] = fmax(e_th[0], fabs(got0 - th0) / (LSB_Q * (1.0 + fabs(th0) * 65536.0 * 1.3e-7)));
        e_th[1] = fmax(e_th[1], fabs(got1 - th1) / (LSB_Q * (1.0 + fabs(th1) * 65536.0 * 1.3e-7)));
        if (k > 0u) {
            const double w0 = g0 * dir0 * (double)(n0 - n0_prev) * TWO_PI / (65536.0 * ge0 * 1e-3);
            const double w1 = (double)(m1 - m1_prev) * TWO_PI / (4096.0 * 50.0 * 1e-3);
            const double gw0 = (double)a.sense[0].thd_q16_16 * LSB_Q;
            const double gw1 = (double)a.sense[1].thd_q16_16 * LSB_Q;
            e_thd[0] = fmax(e_thd[0], fabs(gw0 - w0) / (LSB_Q * (0.5 + fabs(w0) * 65536.0 * 3e-7)));
            e_thd[1] = fmax(e_thd[1], fabs(gw1 - w1) / (LSB_Q * (0.5 + fabs(w1) * 65536.0 * 3e-7)));
        }
        n0_prev = n0;
        m1_prev = m1;
    }
    printf("  theta error / bound: %.3f, %.3f; thetadot error / bound: %.3f, %.3f\n", e_th[0],
           e_th[1], e_thd[0], e_thd[1]);
    /* theta: block rounding 0.5 LSB + offset rounding 0.5 LSB, plus the scale: the block's
     * gear_ratio gear_enc / gear is a float (2^-24 relative), its gain mantissa 2^-31, the offset
     * product in double: 1.3e-7 relative of |theta| covers 2^-24 + 2^-31 with a factor 2. */
    assert_true(e_th[0] <= 1.0);
    assert_true(e_th[1] <= 1.0);
    /* thetadot (no filter): one rounding of 0.5 LSB, plus the scale rad_per_count gear / T that
     * the app forms in float like the float path (2 pi as a float, / (2^w gear_enc), * gear, T
     * itself and / T: 5 roundings of <= 2^-24 = 3e-7 relative): bound 0.5 LSB + 3e-7 |w|. */
    assert_true(e_thd[0] <= 1.0);
    assert_true(e_thd[1] <= 1.0);
    assert_int_equal(a.fault_bits, 0u); /* the cross-check of joint 1 stays quiet */
    assert_int_equal(a.err.q_overflow, 0u);
}

/* ------------------------------------------------------------------ 4. integer cross-check */
/* Joint 1 of cfg_sense moving at v rad/s for n periods; from k_stuck on the absolute word (or the
 * counter) is frozen. Returns the first period with APP_FAULT_ENC_XCHECK (-1: none) and the
 * largest |theta_abs - theta_incr| (rad) before it. */
static long xcheck_run(int stuck_abs, long k_stuck, double v, long n, double *max_e)
{
    app_config_t c;
    const double off1 = (double)-1.0f;
    const int64_t n1_start = 30000;
    const double q1_start = (double)n1_start * TWO_PI / 65536.0 - off1;
    cfg_sense(&c, 0.0, q1_start);
    app_t a;
    assert_int_equal(app_init(&a, &c), app_ok);
    long latch = -1;
    *max_e = 0.0;
    uint16_t g_frozen = 0;
    int32_t m_frozen = 0;
    for (long k = 0; k < n; ++k) {
        const int64_t n1 = n1_start + (int64_t)floor(v * (double)k * 1e-3 * 65536.0 / TWO_PI);
        const double q1 = (double)n1 * TWO_PI / 65536.0 - off1;
        const int64_t m1 = (int64_t)floor((q1 - q1_start) * 4096.0 * 50.0 / TWO_PI);
        wire_state_t s;
        memset(&s, 0, sizeof s);
        s.enc_gray[0] = gray16(0);
        s.enc_gray[1] = gray16(n1);
        s.enc_incr_counts[1] = word32(m1);
        if (k == k_stuck) {
            g_frozen = s.enc_gray[1];
            m_frozen = s.enc_incr_counts[1];
        }
        if (k >= k_stuck) {
            if (stuck_abs) {
                s.enc_gray[1] = g_frozen;
            } else {
                s.enc_incr_counts[1] = m_frozen;
            }
        }
        wire_cmd_t cmd;
        app_step(&a, &s, (uint32_t)k, &cmd);
        if ((a.fault_bits & APP_FAULT_ENC_XCHECK) != 0u) {
            if (latch < 0) {
                latch = k;
            }
        } else {
            *max_e = fmax(*max_e, fabs((double)a.sense[1].xcheck_e_q16_16 * LSB_Q));
        }
    }
    return latch;
}

static void test_xcheck_q(void **state)
{
    (void)state;
    /* tol (app.h default) = 4 absolute LSB + 2 incremental LSB, servo gear 1: theta = q. */
    const double tol = 4.0 * TWO_PI / 65536.0 + 2.0 * TWO_PI / (4096.0 * 50.0);
    double e;
    /* Nominal: 2 s at 1 rad/s, nothing frozen (k_stuck beyond the run). The two quantizations
     * (floor of both encoders) differ by < 1 absolute + 1 incremental LSB, plus 1 Q16.16 LSB
     * of rounding: well inside tol, and no latch. */
    long l = xcheck_run(1, 1000000L, 1.0, 2000L, &e);
    printf("  nominal: latch %ld, max |e| %.3g rad (tol %.3g)\n", l, e, tol);
    assert_int_equal(l, -1);
    assert_true(e <= TWO_PI / 65536.0 + TWO_PI / (4096.0 * 50.0) + LSB_Q);
    assert_true(e > 0.0); /* the check really compares two different quantizations */
    /* Frozen absolute word at 1 rad/s (1e-3 rad per period): |e| passes tol (4.1e-4) within
     * 1 period of the freeze (plus < 1 LSB of quantization), then M = 3 periods beyond tol
     * latch: latch within k_stuck + 1 .. k_stuck + 5. */
    l = xcheck_run(1, 500L, 1.0, 1000L, &e);
    printf("  frozen absolute word at 500: latch %ld\n", l);
    assert_true(l >= 501L && l <= 505L);
    l = xcheck_run(0, 500L, 1.0, 1000L, &e);
    printf("  frozen counter at 500: latch %ld\n", l);
    assert_true(l >= 501L && l <= 505L);
}

/* ------------------------------------------------------------------ 5. range refusal */
static void test_q_range_refused(void **state)
{
    (void)state;
    app_config_t c;
    cfg_sense(&c, 0.0, 0.0);
    /* servo gear 1e4 with the encoder on the joint: the encoder block would need
     * gear_ratio = 1 / 1e4 < 1e-3, and theta = 1e4 q leaves Q16.16 beyond 3.3 rad of joint. */
    c.servo[0].gear = 1e4f;
    c.enc[0].gear_enc = 1.0f;
    app_t a;
    assert_int_equal(app_init(&a, &c), app_err_arith);
    c.arith = app_arith_f32;
    assert_int_equal(app_init(&a, &c), app_ok); /* the float path has no such limit */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_poisoned_float_sensing),
        cmocka_unit_test(test_poison_reaches_float_path),
        cmocka_unit_test(test_theta_vs_exact),
        cmocka_unit_test(test_xcheck_q),
        cmocka_unit_test(test_q_range_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
