/* Black-box tests of the control application (firmware/app/app.h) and of the controller-side
 * scenario parser (firmware/port/host/ctl_scenario.h), without a plant: the wire_state_t is
 * built here from chosen angles (Gray code by the independent formula g = b ^ (b >> 1)). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/app.h"
#include "firmware/port/host/ctl_scenario.h"

#define TWO_PI 6.283185307179586
#define LSB16 (TWO_PI / 65536.0)

static uint16_t gray_of(uint32_t b)
{
    return (uint16_t)((b ^ (b >> 1)) & 0xFFFFu);
}

/* State with joint angles q (rad, 16-bit absolute encoder on the joint, counts = floor). */
static void make_state(wire_state_t *s, double q1, double q2)
{
    memset(s, 0, sizeof *s);
    const double q[2] = {q1, q2};
    for (int j = 0; j < 2; ++j) {
        double w = fmod(q[j], TWO_PI);
        if (w < 0.0) {
            w += TWO_PI;
        }
        s->enc_gray[j] = gray_of((uint32_t)floor(w / LSB16) & 0xFFFFu);
    }
}

static void cfg_pos_vel(app_config_t *c)
{
    app_config_default(c);
    c->ctl = app_ctl_joint_pos_vel;
    c->joint_mask = 1u;
    c->servo[0].kp = 25.0f;
    c->servo[0].kv = 8.0f;
    c->servo[0].tv_s = 7.2f;
    c->servo[0].km_rad_v_s = 2.0f;
    c->servo[0].tm_s = 7.2f;
    c->servo[0].u_max = 1000.0f;
    c->traj[0].kind = app_traj_step;
    c->traj[0].q_i_rad = 0.0f;
    c->traj[0].q_f_rad = 0.1f;
    c->traj[0].t0_s = 0.0f;
}

/* The start of most tests: a initialised from c (asserted to succeed), s the state at q = (0, 0)
 * (all counts 0, so all Gray words 0 too). */
static void app_start(app_t *a, const app_config_t *c, wire_state_t *s)
{
    assert_int_equal(app_init(a, c), app_ok);
    make_state(s, 0.0, 0.0);
}

/* State whose joint-1 absolute count is exactly `counts` (joint 2 at 0). */
static void make_state_counts(wire_state_t *s, uint32_t counts)
{
    memset(s, 0, sizeof *s);
    s->enc_gray[0] = gray_of(counts & 0xFFFFu);
}

/* app_step_held (a period without a new state). Constant speed of 10 counts per period, no
 * velocity filter, so the backward difference is exactly 10 LSB16 / 1 ms = 0.9587 rad/s (float:
 * bound 1e-5 relative). During 3 held periods q and qd must hold bit for bit; the next state,
 * 4 periods newer (40 counts), must give the same speed (the difference spread over the 4
 * periods: velest_diff_f32_step_n), not 4 times it. Not vacuous: the same sequence stepped on
 * the held state (what the port did before) gives 0 in the gap and 4 v after it, which the test
 * also checks. Before any state and after a clear, a held period is all off. */
static void test_step_held(void **state)
{
    (void)state;
    app_t a, b;
    app_config_t c;
    wire_state_t s;
    wire_cmd_t cmd;
    cfg_pos_vel(&c);
    c.enc[0].vel_filter_rad_s = 0.0f;
    assert_int_equal(app_init(&a, &c), app_ok);
    assert_int_equal(app_init(&b, &c), app_ok);
    app_step_held(&a, 0u, &cmd);
    assert_int_equal(cmd.mode[0], wire_mode_off);
    assert_float_equal(cmd.u[0], 0.0f, 0.0f);
    assert_int_equal(cmd.seq, 0u);
    const double v = 10.0 * LSB16 / 1e-3;
    for (uint32_t k = 1u; k <= 20u; ++k) {
        make_state_counts(&s, 10u * k);
        app_step(&a, &s, k, &cmd);
        app_step(&b, &s, k, &cmd);
    }
    assert_true(fabs((double)a.mon.qd_rad_s[0] - v) <= 1e-5 * v);
    const float q_hold = a.mon.q_rad[0], qd_hold = a.mon.qd_rad_s[0];
    for (uint32_t k = 21u; k <= 23u; ++k) {
        app_step_held(&a, k, &cmd);
        assert_int_equal(cmd.mode[0], wire_mode_voltage);
        assert_memory_equal(&a.mon.q_rad[0], &q_hold, sizeof q_hold);
        assert_memory_equal(&a.mon.qd_rad_s[0], &qd_hold, sizeof qd_hold);
        app_step(&b, &s, k, &cmd); /* the held state again */
        assert_float_equal(b.mon.qd_rad_s[0], 0.0f, 0.0f);
    }
    assert_int_equal(a.held_periods, 3u);
    make_state_counts(&s, 10u * 24u);
    app_step(&a, &s, 24u, &cmd);
    app_step(&b, &s, 24u, &cmd);
    assert_true(fabs((double)a.mon.qd_rad_s[0] - v) <= 1e-5 * v);
    assert_true(fabs((double)b.mon.qd_rad_s[0] - 4.0 * v) <= 4e-5 * v);
    assert_int_equal(a.held_periods, 0u);
    assert_int_equal(a.seq, b.seq + 1u); /* one command per period either way; a also had cycle 0 */
    app_clear_fault(&a);
    app_step_held(&a, 25u, &cmd);
    assert_int_equal(cmd.mode[0], wire_mode_off); /* restarts only from a new state */
    app_step(&a, &s, 26u, &cmd);
    assert_int_equal(cmd.mode[0], wire_mode_voltage);
}

/* Multi-rate (cfg.law_ticks = k, app.c): the same position-velocity law at k = 4 against k = 1
 * on the same states. Expected, by the dispatcher's rule: at a period whose index is a multiple
 * of 4 (and at the first period after init or a clear, whatever its index) the k = 4 law computes
 * what the k = 1 law computes then (bit for bit: the same state, the same law; the law's own
 * integrator runs only at its steps, so only the first step is compared bit for bit, later ones
 * differ); in the three periods after, its command is the last one held bit for bit while the
 * k = 1 command moves (a ramp of the encoder, so its error changes every period); the fault gate
 * still acts at once between law steps (a watchdog latched at a held period zeroes that period's
 * command). law_ticks 0 and APP_MAX_LAW_TICKS + 1 are refused. */
static void test_multi_rate(void **state)
{
    (void)state;
    app_t a, b;
    app_config_t c;
    wire_state_t s;
    wire_cmd_t ca, cb;
    cfg_pos_vel(&c);
    assert_int_equal(app_init(&b, &c), app_ok);
    c.law_ticks = 4u;
    assert_int_equal(app_init(&a, &c), app_ok);
    float held = 0.0f;
    unsigned moved = 0u;
    for (uint32_t k = 2u; k <= 21u; ++k) { /* starts at 2: the first step is off the grid */
        make_state_counts(&s, 7u * k);
        app_step(&a, &s, k, &ca);
        app_step(&b, &s, k, &cb);
        if (k == 2u) {
            assert_int_equal(a.mon.law_step, 1u);
            assert_memory_equal(&ca.u[0], &cb.u[0], sizeof ca.u[0]);
        } else if (k % 4u == 0u) {
            assert_int_equal(a.mon.law_step, 1u);
        } else {
            assert_int_equal(a.mon.law_step, 0u);
            assert_memory_equal(&ca.u[0], &held, sizeof held);
            moved += memcmp(&cb.u[0], &held, sizeof held) != 0;
        }
        assert_int_equal(ca.mode[0], wire_mode_voltage);
        held = ca.u[0];
    }
    assert_true(moved >= 10u); /* the every-period law did move where the other held */
    app_watchdog_expired(&a);   /* between law steps: period 22 holds, the gate still zeroes it */
    make_state_counts(&s, 7u * 22u);
    app_step(&a, &s, 22u, &ca);
    assert_int_equal(a.mon.law_step, 0u);
    assert_float_equal(ca.u[0], 0.0f, 0.0f);
    app_clear_fault(&a); /* the first period after a clear steps the law, off the grid */
    make_state_counts(&s, 7u * 23u);
    app_step(&a, &s, 23u, &ca);
    assert_int_equal(a.mon.law_step, 1u);
    c.law_ticks = 0u;
    assert_int_equal(app_init(&a, &c), app_err_gain);
    c.law_ticks = (uint16_t)(APP_MAX_LAW_TICKS + 1u);
    assert_int_equal(app_init(&a, &c), app_err_gain);
}

static void test_init_rejects(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_pos_vel(&c);
    assert_int_equal(app_init(NULL, &c), app_err_null);
    assert_int_equal(app_init(&a, NULL), app_err_null);
    assert_int_equal(app_init(&a, &c), app_ok);

    app_config_t b = c;
    b.ctl = app_ctl_count;
    assert_int_equal(app_init(&a, &b), app_err_kind);
    b = c;
    b.ctl = app_ctl_pd_gravity;
    b.arith = app_arith_q16_16; /* no fixed twin of 8.10 */
    assert_int_equal(app_init(&a, &b), app_err_arith);
    b = c;
    b.servo[0].kv = -1.0f;
    assert_int_equal(app_init(&a, &b), app_err_gain);
    b = c;
    b.servo[0].u_max = NAN;
    assert_int_equal(app_init(&a, &b), app_err_gain);
    b = c;
    b.servo[0].kp = 0.0f; /* 8.5 needs K_P > 0 on a controlled joint */
    assert_int_equal(app_init(&a, &b), app_err_gain);
    b = c;
    b.traj[0].kind = app_traj_trapezoid;
    b.traj[0].tf_s = 1.0f;
    b.traj[0].qd_c_rad_s = 0.05f; /* < |dq|/t_f = 0.1: cannot reach q_f in time */
    assert_int_equal(app_init(&a, &b), app_err_traj);
    b.traj[0].qd_c_rad_s = 0.15f; /* in (0.1, 0.2]: feasible */
    assert_int_equal(app_init(&a, &b), app_ok);
    b = c;
    b.enc[0].bits = 17u;
    assert_int_equal(app_init(&a, &b), app_err_encoder);
    b = c;
    b.ctl = app_ctl_ct_ff; /* arm parameters all zero: rejected by arm2_init_f32 */
    assert_int_equal(app_init(&a, &b), app_err_model);
}

/* Problem 8.5 difference equations, two steps from rest, reference step 0.1 rad at t = 0:
 * e_v = K_P (0.1 - 0) = 2.5, u_0 = K_V T_V e_v = 144 V, x_1 = K_V T_s e_v = 0.02;
 * with q still 0: u_1 = 144 + 0.02 V. Exact in float to a few ulp: bound 1e-4 V. */
static void test_pos_vel_law(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_pos_vel(&c);
    wire_state_t s;
    wire_cmd_t cmd;
    app_start(&a, &c, &s);
    app_step(&a, &s, 0u, &cmd);
    assert_int_equal(cmd.mode[0], wire_mode_voltage);
    assert_int_equal(cmd.mode[1], wire_mode_off); /* joint 2 not in the mask */
    assert_float_equal(cmd.u[1], 0.0f, 0.0f);
    assert_float_equal(cmd.u[0], 25.0f * 0.1f * 8.0f * 7.2f, 1e-4f);
    app_step(&a, &s, 1u, &cmd);
    assert_float_equal(cmd.u[0], 144.0f + 8.0f * 0.001f * 2.5f, 1e-4f);
    assert_int_equal(cmd.seq, 1u);
}

/* The Q16.16 twin against the float law on the same inputs (100 periods of a deterministic
 * pseudo-random walk of q). Bound 0.03 V: each conversion rounds by <= 0.5 LSB (7.6e-6); e_v
 * carries <= K_P + k_TV + 3 = 29 LSB, times K_V T_V = 57.6 -> 1670 LSB = 0.026 V, plus the
 * integrator (100 K_V T_s 29 LSB = 0.001 V). */
static void test_q16_twin_matches_float(void **state)
{
    (void)state;
    app_t af, aq;
    app_config_t c;
    cfg_pos_vel(&c);
    c.traj[0].kind = app_traj_hold; /* hold 1 rad: the walk below stays within 5 mrad of it */
    c.traj[0].q_i_rad = 1.0f;
    assert_int_equal(app_init(&af, &c), app_ok);
    c.arith = app_arith_q16_16;
    assert_int_equal(app_init(&aq, &c), app_ok);
    uint32_t lcg = 12345u;
    double q = 0.0;
    double dmax = 0.0;
    for (uint32_t k = 0; k < 100u; ++k) {
        lcg = lcg * 1664525u + 1013904223u;
        q += ((double)(lcg >> 16) / 65536.0 - 0.5) * 1e-3;
        wire_state_t s;
        wire_cmd_t cf, cq;
        make_state(&s, q + 1.0, 0.0);
        app_step(&af, &s, k, &cf);
        app_step(&aq, &s, k, &cq);
        dmax = fmax(dmax, fabs((double)cf.u[0] - (double)cq.u[0]));
    }
    printf("  max |u_f32 - u_q16_16| = %.3g V (bound 0.03 V)\n", dmax);
    assert_true(dmax < 0.03);
    assert_true(dmax > 0.0); /* the twin really runs integer code (differs by rounding) */
    assert_int_equal(aq.err.q_overflow, 0);
    assert_int_equal(af.err.u_sat + aq.err.u_sat, 0); /* unsaturated: a real comparison */
}

/* Gray decoding and multi-turn unwrapping: crossing count 65535 -> 0 continues the angle. */
static void test_encoder_unwrap(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_pos_vel(&c);
    c.traj[0].q_i_rad = 6.28f; /* start near one turn: first sample picks turn 0 here */
    c.traj[0].q_f_rad = 6.28f;
    wire_state_t s;
    wire_cmd_t cmd;
    app_start(&a, &c, &s);
    const uint32_t counts[] = {65530u, 65535u, 0u, 5u, 65533u};
    const double expect[] = {65530.0, 65535.0, 65536.0, 65541.0, 65533.0};
    for (unsigned k = 0; k < 5u; ++k) {
        s.enc_gray[0] = gray_of(counts[k]);
        app_step(&a, &s, k, &cmd);
        /* Bound: float rounding of ~6.28 rad, 1 ulp = 4.8e-7 rad; 2e-6 rad (0.02 LSB). */
        assert_float_equal(a.mon.q_rad[0], (float)(expect[k] * LSB16), 2e-6f);
    }
    assert_int_equal(a.fault_bits, 0u);
    assert_int_equal(a.err.enc_jump, 0u);
}

/* A jump of more than max_jump_counts in one period latches the encoder fault: zero output,
 * brake flag, until app_clear_fault. */
static void test_encoder_fault_and_clear(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_pos_vel(&c);
    c.enc[0].max_jump_counts = 100u;
    wire_state_t s;
    wire_cmd_t cmd;
    app_start(&a, &c, &s);
    s.enc_gray[0] = gray_of(1000u);
    app_step(&a, &s, 0u, &cmd);
    assert_true(fabsf(cmd.u[0]) > 1.0f);
    s.enc_gray[0] = gray_of(1101u); /* 101 counts: one more than allowed */
    app_step(&a, &s, 1u, &cmd);
    assert_int_equal(a.fault_bits, APP_FAULT_ENCODER);
    assert_float_equal(cmd.u[0], 0.0f, 0.0f);
    assert_int_equal(cmd.flags & WIRE_CMD_FLAG_BRAKE, WIRE_CMD_FLAG_BRAKE);
    app_step(&a, &s, 2u, &cmd);
    assert_float_equal(cmd.u[0], 0.0f, 0.0f); /* latched */
    assert_int_equal(a.err.fault_periods, 2u);
    app_clear_fault(&a);
    app_step(&a, &s, 3u, &cmd);
    assert_int_equal(a.fault_bits, 0u);
    assert_true(fabsf(cmd.u[0]) > 1.0f);
    /* Periods 1 and 2 both saw the 101-count jump from the last good reading; the counters
     * survive the clear. */
    assert_int_equal(a.err.enc_jump, 2u);
}

static void test_watchdog(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_pos_vel(&c);
    wire_state_t s;
    wire_cmd_t cmd;
    app_start(&a, &c, &s);
    app_watchdog_expired(&a);
    app_step(&a, &s, 0u, &cmd);
    assert_int_equal(a.fault_bits, APP_FAULT_WATCHDOG);
    assert_float_equal(cmd.u[0], 0.0f, 0.0f);
    app_clear_fault(&a);
    app_step(&a, &s, 1u, &cmd);
    assert_float_equal(cmd.u[0], 144.0f, 1e-3f); /* restart from a zero integrator */
}

/* A non-finite output (white-box: a NaN gain poked after init) is replaced by 0 and latches. */
static void test_nonfinite_output(void **state)
{
    (void)state;
    app_t a;
    app_config_t c;
    cfg_pos_vel(&c);
    wire_state_t s;
    wire_cmd_t cmd;
    app_start(&a, &c, &s);
    a.cfg.servo[0].kv = NAN;
    app_step(&a, &s, 0u, &cmd);
    assert_float_equal(cmd.u[0], 0.0f, 0.0f);
    assert_int_equal(a.err.nonfinite, 1u);
    assert_int_equal(a.fault_bits, APP_FAULT_NONFINITE);
}

/* Clamp and anti-windup: a 1 rad error with u_max = 10 V saturates every period, and the
 * integrator is held (conditional integration), so it stays 0. Both twins: the Q16.16 law counts
 * its PI's clamp and hold in the same app counters, once per period each, and no arithmetic
 * saturation (q_overflow stays 0: 1 rad and 10 V are far inside Q16.16). */
static void test_saturation_antiwindup(void **state)
{
    (void)state;
    for (int fixed = 0; fixed < 2; ++fixed) {
        app_t a;
        app_config_t c;
        cfg_pos_vel(&c);
        c.arith = fixed ? app_arith_q16_16 : app_arith_f32;
        c.servo[0].u_max = 10.0f;
        c.traj[0].q_f_rad = 1.0f;
        wire_state_t s;
        wire_cmd_t cmd;
        app_start(&a, &c, &s);
        for (uint32_t k = 0; k < 50u; ++k) {
            app_step(&a, &s, k, &cmd);
            assert_float_equal(cmd.u[0], 10.0f, 0.0f);
        }
        assert_int_equal(a.err.u_sat, 50u);
        assert_int_equal(a.err.integ_hold, 50u);
        assert_int_equal(a.err.q_overflow, 0u);
        if (!fixed) {
            assert_float_equal(a.cs.f[0].pi.integ, 0.0f, 0.0f);
        }
    }
}

/* ------------------------------------------------------------------ scenario parser */
static const char *const good_ini =
    "[plant]\nkind = joint\nanything = is the plant's\n"
    "[controller]\nkind = joint_pos_vel\narithmetic = q16_16\nff_decentralized = true\n"
    "joints = 1\n"
    "[controller.joint1]\nkp = 25\nkv = 8\ntv_s = 7.2\nkm_rad_v_s = 2\ntm_s = 7.2\n"
    "u_max_v = 500\nvel_source = incremental\nincr_cpr = 1048576\n"
    "[trajectory]\nkind = trapezoid\nt0_s = 0.5\ntf_s = 1\n"
    "[trajectory.joint1]\nq_f_rad = pi/2\nqd_c_rad_s = 3*pi/4\n";

static void test_parser_ok(void **state)
{
    (void)state;
    app_config_t c;
    char err[256] = "";
    assert_int_equal(ctl_scenario_load_string(good_ini, "g.ini", &c, err, sizeof err),
                     ctl_scenario_ok);
    assert_int_equal(c.ctl, app_ctl_joint_pos_vel);
    assert_int_equal(c.arith, app_arith_q16_16);
    assert_int_equal(c.ff_decentralized, 1);
    assert_int_equal(c.joint_mask, 1);
    assert_float_equal(c.servo[0].kv, 8.0f, 0.0f);
    assert_int_equal(c.enc[0].vel_source, app_vel_incremental);
    assert_int_equal(c.traj[0].kind, app_traj_trapezoid);
    assert_int_equal(c.traj[1].kind, app_traj_trapezoid); /* [trajectory] applies to both */
    /* pi forms: float of the double value, exact to 1 ulp (2.4e-7 at 2.36). */
    assert_float_equal(c.traj[0].q_f_rad, 1.5707963f, 2e-7f);
    assert_float_equal(c.traj[0].qd_c_rad_s, 2.3561945f, 3e-7f);
}

static void test_parser_errors(void **state)
{
    (void)state;
    app_config_t c;
    char err[256];
    /* Unknown key: one line FILE:LINE: [section] key: expected ..., got '...' */
    assert_int_equal(ctl_scenario_load_string("[plant]\nkind = joint\n[controller.joint1]\n"
                                              "kp = 1\nkvv = 3\n",
                                              "x.ini", &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    printf("  %s\n", err);
    assert_non_null(strstr(err, "x.ini:5: [controller.joint1] kvv: expected "));
    assert_non_null(strstr(err, "got 'kvv'"));
    assert_null(strchr(err, '\n'));
    /* Malformed number. */
    assert_int_equal(ctl_scenario_load_string("[controller.joint1]\nkv = 8x\n", "y.ini", &c, err,
                                              sizeof err),
                     ctl_scenario_err_syntax);
    assert_non_null(strstr(err, "y.ini:2: [controller.joint1] kv: expected a number"));
    assert_non_null(strstr(err, "got '8x'"));
    /* Unknown controller kind and unknown controller section. */
    assert_int_equal(ctl_scenario_load_string("[controller]\nkind = pid9\n", "z.ini", &c, err,
                                              sizeof err),
                     ctl_scenario_err_syntax);
    assert_non_null(strstr(err, "z.ini:2: [controller] kind: expected "));
    assert_int_equal(ctl_scenario_load_string("[controller.joint5]\nkp = 1\n", "w.ini", &c, err,
                                              sizeof err),
                     ctl_scenario_err_syntax);
    assert_non_null(strstr(err, "w.ini:2:"));
    /* Parsed but rejected by app_init (infeasible trapezoid). */
    assert_int_equal(ctl_scenario_load_string("[controller]\nkind = joint_pos_vel\njoints = 1\n"
                                              "[controller.joint1]\nkp = 25\nkv = 8\n"
                                              "[trajectory.joint1]\nkind = trapezoid\n"
                                              "q_f_rad = 1\ntf_s = 1\nqd_c_rad_s = 0.5\n",
                                              "v.ini", &c, err, sizeof err),
                     ctl_scenario_err_config);
    assert_non_null(strstr(err, "v.ini: "));
    assert_non_null(strstr(err, "trajectory"));
    assert_int_equal(ctl_scenario_load("/nonexistent/file.ini", &c, err, sizeof err),
                     ctl_scenario_err_open);
}

/* Line-level syntax errors (classified as inih's ini_parse_stream does, ini.h defaults): each
 * is reported at its own line, the FIRST error of the file wins, echoed text is escaped. */
static void test_parser_syntax_errors(void **state)
{
    (void)state;
    app_config_t c;
    char err[320];
    char text[300];
    /* inih itself stays in [plant] after "[controller" and never calls us with it */
    assert_int_equal(ctl_scenario_load_string("[plant]\nkind = joint\n[controller\n"
                                              "kind = joint_pos_vel\n",
                                              "u.ini", &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_string_equal(err, "u.ini:3: expected ']' to close the section header, got "
                             "'[controller'");
    /* syntax error before a bad key: the syntax error, line 3 (not the key, line 4) */
    assert_int_equal(ctl_scenario_load_string("[controller.joint1]\nkv = 8\nno equals\n"
                                              "kvv = 1\n",
                                              "t.ini", &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_string_equal(err, "t.ini:3: expected '[section]', 'key = value' or a comment, got "
                             "'no equals'");
    /* bad key before a syntax error: the key, line 2 */
    assert_int_equal(ctl_scenario_load_string("[controller.joint1]\nkvv = 1\n[x\n", "s.ini",
                                              &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_non_null(strstr(err, "s.ini:2: [controller.joint1] kvv: expected "));
    /* a carriage return inside a value is shown as \r, keeping the message on one line */
    assert_int_equal(ctl_scenario_load_string("[controller.joint1]\nkv = 8\r5\n", "r.ini", &c,
                                              err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_non_null(strstr(err, "r.ini:2: [controller.joint1] kv: expected a number"));
    assert_non_null(strstr(err, "got '8\\r5'"));
    assert_null(strchr(err, '\r'));
    /* 199 characters: longer than inih's 200-byte buffer holds with the '\n'; 198 fit */
    memset(text, 'x', sizeof text);
    memcpy(text, "; ", 2);
    text[199] = '\n';
    text[200] = '\0';
    assert_int_equal(ctl_scenario_load_string(text, "l.ini", &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_string_equal(err, "l.ini:1: expected a line of at most 198 characters, got a longer "
                             "one");
    text[198] = '\n';
    text[199] = '\0';
    assert_int_equal(ctl_scenario_load_string(text, "l.ini", &c, err, sizeof err),
                     ctl_scenario_ok);
    /* accepted: BOM, ':' separator, inline comment, CRLF; an indented line continues a value */
    assert_int_equal(ctl_scenario_load_string("\xef\xbb\xbf[controller.joint1] ; c\r\n"
                                              "kv: 8 ; c\r\n",
                                              "ok.ini", &c, err, sizeof err),
                     ctl_scenario_ok);
    assert_float_equal(c.servo[0].kv, 8.0f, 0.0f); /* "8" is exact in float */
    assert_int_equal(ctl_scenario_load_string("[controller.joint1]\nkv = 8\n  [x\n", "k.ini",
                                              &c, err, sizeof err),
                     ctl_scenario_err_syntax);
    assert_non_null(strstr(err, "k.ini:3: [controller.joint1] kv: expected a number"));
    assert_non_null(strstr(err, "got '[x'"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_rejects),
        cmocka_unit_test(test_step_held),
        cmocka_unit_test(test_multi_rate),
        cmocka_unit_test(test_pos_vel_law),
        cmocka_unit_test(test_q16_twin_matches_float),
        cmocka_unit_test(test_encoder_unwrap),
        cmocka_unit_test(test_encoder_fault_and_clear),
        cmocka_unit_test(test_watchdog),
        cmocka_unit_test(test_nonfinite_output),
        cmocka_unit_test(test_saturation_antiwindup),
        cmocka_unit_test(test_parser_ok),
        cmocka_unit_test(test_parser_errors),
        cmocka_unit_test(test_parser_syntax_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
