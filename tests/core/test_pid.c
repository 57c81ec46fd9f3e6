/* Tests of firmware/core/pid.h (float and Q16.16 twins). References are computed here,
 * independently of the block: closed forms, the exact ZOH solution of K(1+sT)/s for a
 * piecewise-constant error, and a double-precision implementation of the difference equations. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>

#include "firmware/core/pid.h"
#include "tests/common/test_rng.h"

#define LSB16 (1.0 / 65536.0)
#define EPS_F (1.0 / 16777216.0) /* float unit roundoff 2^-24 */

static test_rng_t rng; /* splitmix64, seeded per test: rng.s = N */
static double q16(q16_16_t x)
{
    return (double)x * LSB16;
}

/* Both twins from the same configuration, both asserted to accept it. */
static void twins_init(const pid_cfg_t *c, pid_f32_t *f, pid_q16_16_t *q)
{
    assert_int_equal(pid_f32_init(f, c), pid_status_ok);
    assert_int_equal(pid_q16_16_init(q, c), pid_status_ok);
}

static void test_init_checks(void **state)
{
    (void)state;
    pid_cfg_t c = {1.0f, 1.0f, 0.0f, 0.0f, 1e-3f, -1.0f, 1.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    twins_init(&c, &f, &q);
    c.ts_s = 0.0f;
    assert_int_equal(pid_f32_init(&f, &c), pid_status_bad_ts);
    c.ts_s = 1e-3f;
    c.kp = -1.0f;
    assert_int_equal(pid_f32_init(&f, &c), pid_status_bad_gain);
    c.kp = 1.0f;
    c.kd = 1.0f;
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_bad_filter); /* kd > 0 needs tf > 0 */
    c.kd = 0.0f;
    c.u_min = 2.0f;
    assert_int_equal(pid_f32_init(&f, &c), pid_status_bad_limits);
    c.u_min = -1e6f; /* outside Q16.16 */
    assert_int_equal(pid_f32_init(&f, &c), pid_status_ok);
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_bad_limits);
    c.u_min = -1.0f;
    c.kp = 1e10f; /* outside the gain range of the fixed twin */
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_bad_gain);
    assert_int_equal(pid_f32_init(NULL, &c), pid_status_null);
    assert_int_equal(pid_cfg_textbook_pi(&c, -1.0f, 1.0f, 1e-3f, -1.0f, 1.0f), pid_status_bad_gain);
}

/* Exact ZOH: for e(t) piecewise constant on [jTs, (j+1)Ts), the continuous PI K(1+sT)/s has at
 * t = kTs the output u = K T e(kTs) + K * integral_0^{kTs} e dt. The reference integrates e over
 * runs of random length (the true time integral of the staircase), in double. */
typedef struct {
    float k, t_s, amp;
    const char *name;
} textbook_case_t;

static void test_textbook_pi_zoh_exact(void **state)
{
    (void)state;
    const textbook_case_t cases[] = {
        {0.0013f, 72.0f, 1.0f, "8.4 position PI"},
        {8.0f, 7.2f, 1.0f, "8.5 velocity PI"},
        {32.0f, 7.2f, 0.5f, "8.11 velocity PI"},
        {21592.0f, 0.000416f, 0.02f, "5.3 current PI"},
    };
    const int n_steps = 3000;
    for (size_t ci = 0; ci < sizeof cases / sizeof cases[0]; ci++) {
        pid_cfg_t c;
        assert_int_equal(pid_cfg_textbook_pi(&c, cases[ci].k, cases[ci].t_s, 1e-3f, -30000.0f,
                                             30000.0f),
                         pid_status_ok);
        pid_f32_t f;
        pid_q16_16_t q;
        twins_init(&c, &f, &q);
        rng.s = 100u + ci;
        const double ts = 1e-3, kk = (double)cases[ci].k, tt = (double)cases[ci].t_s;
        double integral = 0.0, seg_start = 0.0, e_seg = 0.0, max_ef = 0.0, max_eq = 0.0;
        double umax_abs = 0.0;
        int run = 0;
        for (int k = 0; k < n_steps; k++) {
            const double t_now = k * ts;
            if (run == 0) { /* new constant segment: close the old one */
                integral += e_seg * (t_now - seg_start);
                seg_start = t_now;
                const q16_16_t eq = q16_16_from_f32((float)((double)cases[ci].amp * test_rng_sym(&rng)));
                e_seg = q16(eq);
                run = 1 + (int)(test_rng_next(&rng) % 50u);
            }
            run--;
            const double u_ref = kk * tt * e_seg + kk * (integral + e_seg * (t_now - seg_start));
            const q16_16_t eq = q16_16_from_f32((float)e_seg); /* exact */
            const double uf = (double)pid_f32_step(&f, (float)e_seg, 0.0f);
            const double uq = q16(pid_q16_16_step(&q, eq, 0));
            umax_abs = fmax(umax_abs, fabs(u_ref));
            max_ef = fmax(max_ef, fabs(uf - u_ref));
            max_eq = fmax(max_eq, fabs(uq - u_ref));
            /* Fixed: 0.5 LSB output rounding + gain error from the float gains K*T and K*Ts
             * (relative 2^-24 each, 2 ulp of |u| generously) + Q17.47 rounding (3000 * 2^-47).
             * Float: the same gain error + integrator accumulation, worst case k * 2^-24 * |u|. */
            const double gain_err = 2.0 * EPS_F * fabs(kk * tt * e_seg) + 2.0 * EPS_F * fabs(kk * integral) + 2.0 * EPS_F * kk * fabs(e_seg) * (double)k * ts;
            assert_true(fabs(uq - u_ref) <= 0.5 * LSB16 + gain_err + 1e-10);
            assert_true(fabs(uf - u_ref) <= gain_err + (double)(k + 2) * EPS_F * umax_abs);
        }
        assert_int_equal(q.err.sat_output, 0u);
        assert_int_equal(q.err.sat_arith, 0u);
        print_message("%s: max |u| %.4g, max err float %.3g, fixed %.3g (LSB %.3g)\n",
                      cases[ci].name, umax_abs, max_ef, max_eq, LSB16);
    }
}

/* Step responses, closed form: error step E from rest gives u[k] = kp E + ki Ts E k (PI, ZOH);
 * P only: u = kp E. */
static void test_step_response_closed_form(void **state)
{
    (void)state;
    pid_cfg_t c = {2.5f, 40.0f, 0.0f, 0.0f, 1e-3f, -1000.0f, 1000.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    twins_init(&c, &f, &q);
    const double e = 0.75;
    for (int k = 0; k < 1000; k++) {
        const double ref = 2.5 * e + 40.0 * 1e-3 * e * k;
        /* float: ki*Ts rounded (2^-24 rel) and k additions (k 2^-24 |u|); fixed: 0.5 LSB + same
         * gain rounding. */
        const double gain_err = 2.0 * EPS_F * fabs(ref);
        assert_true(fabs((double)pid_f32_step(&f, (float)e, 0.0f) - ref) <= gain_err + (k + 2) * EPS_F * fabs(ref));
        assert_true(fabs(q16(pid_q16_16_step(&q, q16_16_from_f32((float)e), 0)) - ref) <=
                    0.5 * LSB16 + gain_err);
    }
    c.ki = 0.0f; /* P only: constant */
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_ok);
    for (int k = 0; k < 10; k++) {
        assert_int_equal(pid_q16_16_step(&q, q16_16_from_f32(0.75f), 0), q16_16_from_f32(1.875f));
    }
}

/* Derivative on measurement against the continuous block -kd s / (1 + s Tf) Y(s):
 * - a measurement step h from rest: D held over [nT, (n+1)T) must be the period average of the
 *   continuous response -(kd h / Tf) e^(-t/Tf), i.e. -kd h (e^(-n Ts/Tf) - e^(-(n+1) Ts/Tf)) / Ts;
 * - a ramp y = r t: D settles at the continuous block's -kd r (unit low-frequency gain; holding
 *   the samples of the step response instead would give (Ts/Tf)/(1 - a) = 1.025 kd r here).
 * Setpoint steps give no derivative kick. */
static void test_derivative_filter(void **state)
{
    (void)state;
    const double kd = 0.2, tf = 0.02, ts = 1e-3, h = 0.5;
    pid_cfg_t c = {0.0f, 0.0f, (float)kd, (float)tf, (float)ts, -1000.0f, 1000.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    twins_init(&c, &f, &q);
    const double g = kd * (1.0 - exp(-ts / tf)) / ts; /* |D| per unit of y - z */
    /* Setpoint step: no kick (exact 0). */
    assert_true(fabsf(pid_f32_step(&f, 3.0f, 0.0f)) <= 0.0f);
    assert_int_equal(pid_q16_16_step(&q, 3 * 65536, 0), 0);
    for (int n = 0; n < 300; n++) {
        const double ref = -kd * h * (exp(-n * ts / tf) - exp(-(n + 1) * ts / tf)) / ts;
        const double uf = (double)pid_f32_step(&f, 3.0f, (float)h);
        const double uq = q16(pid_q16_16_step(&q, 3 * 65536, q16_16_from_f32((float)h)));
        /* float: the constants rounded to float (2^-24 relative each; the 1-a error scaled by
         * n steps: n 2^-24 relative), plus the absolute rounding error of z (<= 2 roundings at
         * |z| <= h per step), amplified by g. fixed: 0.5 LSB output + the same constants. */
        const double rel = (3.0 + 2.0 * n) * EPS_F * fabs(ref) + 1e-12 +
                           g * 2.0 * (n + 1) * EPS_F * h;
        assert_true(fabs(uf - ref) <= rel);
        assert_true(fabs(uq - ref) <= 0.5 * LSB16 + rel);
    }
    /* Ramp of slope r = 2^-10 per period (exact in float and Q16.16) from y = 0: after 300
     * periods (e^(-15) = 3e-7 of the start transient left) D = -kd r. Float: z ~ y rounds by
     * <= 2^-24 |y| per step and forgets at the rate 1 - a, so D is off by <= g 2^-24 |y| / (1-a)
     * = kd 2^-24 |y| / Ts; fixed: Q17.47 state plus 0.5 LSB16 output. */
    twins_init(&c, &f, &q);
    const double r = (1.0 / 1024.0) / ts;
    double uf = 0.0, uq = 0.0, y = 0.0;
    for (int n = 0; n < 400; n++) {
        y = n / 1024.0;
        uf = (double)pid_f32_step(&f, 0.0f, (float)y);
        uq = q16(pid_q16_16_step(&q, 0, (q16_16_t)(n * 64)));
    }
    const double want = -kd * r;
    assert_true(fabs(uf - want) <= kd * 4.0 * EPS_F * y / ts + 3e-7 * fabs(want));
    assert_true(fabs(uq - want) <= 0.5 * LSB16 + 3.0 * EPS_F * fabs(want) + 3e-7 * fabs(want));
}

/* Clamp and counters: a constant large error holds u at u_max, counts every step, keeps I inside
 * the limits; reset keeps the counters. */
static void test_clamp_and_counters(void **state)
{
    (void)state;
    pid_cfg_t c = {10.0f, 100.0f, 0.0f, 0.0f, 1e-3f, -2.0f, 3.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    twins_init(&c, &f, &q);
    for (int k = 0; k < 100; k++) {
        assert_true(fabsf(pid_f32_step(&f, 1.0f, 0.0f) - 3.0f) <= 0.0f); /* exactly u_max */
        assert_int_equal(pid_q16_16_step(&q, 65536, 0), 3 * 65536);
    }
    assert_int_equal(f.err.sat_output, 100u);
    assert_int_equal(q.err.sat_output, 100u);
    assert_int_equal(f.err.sat_integral, 100u); /* kp e = 10 > u_max from the first step */
    assert_int_equal(q.err.sat_integral, 100u);
    assert_true(f.integ <= 3.0f);
    for (int k = 0; k < 50; k++) {
        assert_int_equal(pid_q16_16_step(&q, -65536, 0), -2 * 65536);
        (void)pid_f32_step(&f, -1.0f, 0.0f);
    }
    assert_int_equal(q.err.sat_output, 150u);
    pid_f32_reset(&f, 0.0f, 0.0f, 0.0f);
    pid_q16_16_reset(&q, 0, 0, 0);
    assert_int_equal(q.err.sat_output, 150u); /* never cleared by the block */
    assert_int_equal(f.err.sat_output, 150u);
    /* Non-finite input: output held, counted. */
    const float held = pid_f32_step(&f, 0.1f, 0.0f);
    assert_true(fabsf(pid_f32_step(&f, NAN, 0.0f) - held) <= 0.0f);
    assert_int_equal(f.err.bad_input, 1u);
    assert_int_equal(q.err.sat_arith, 0u);
}

/* Windup: first-order plant tau dy/dt = -y + u (forward Euler in the test), u in [-1, 1]. The
 * first setpoint (1.2) is out of reach (y -> 1 at u = u_max), so u stays saturated for 4 s with
 * e ~ +0.2; then the setpoint reverses to -0.5. Returns the steps u stays at u_max after the
 * reversal and the steps until |y - sp| < 0.05 (recovery). */
static void windup_run(bool aw, int *steps_sat_after, int *steps_recover)
{
    pid_cfg_t c = {0.5f, 20.0f, 0.0f, 0.0f, 1e-3f, -1.0f, 1.0f, aw};
    pid_q16_16_t q;
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_ok);
    double y = 0.0;
    const double tau = 0.5, sp1 = 1.2, sp2 = -0.5;
    *steps_sat_after = 0;
    *steps_recover = -1;
    bool counting = true;
    for (int k = 0; k < 10000; k++) {
        const double sp = (k < 4000) ? sp1 : sp2;
        const double u = q16(pid_q16_16_step(&q, q16_16_from_f32((float)sp), q16_16_from_f32((float)y)));
        if (k >= 4000 && counting) {
            if (u >= 1.0) {
                (*steps_sat_after)++;
            } else {
                counting = false;
            }
        }
        if (k >= 4000 && *steps_recover < 0 && fabs(y - sp2) < 0.05) {
            *steps_recover = k - 4000;
        }
        y += 1e-3 * (-y + u) / tau;
    }
}

static void test_anti_windup(void **state)
{
    (void)state;
    int sat_aw, sat_plain, rec_aw, rec_plain;
    windup_run(true, &sat_aw, &rec_aw);
    windup_run(false, &sat_plain, &rec_plain);
    print_message("windup: after reversal u stays at u_max %d steps (AW) vs %d (plain); "
                  "recovery to 0.05 in %d vs %d steps\n", sat_aw, sat_plain, rec_aw, rec_plain);
    /* With conditional integration I <= u_max, so when e turns negative u = kp e + I < u_max on
     * the first step after the reversal: 0 steps. The plain integrator holds ~ki*0.2*4 s = 16 and
     * must unwind to ~1 at ki*|e| ~ 30/s: about 500 steps; require at least 300. */
    assert_int_equal(sat_aw, 0);
    assert_true(sat_plain >= 300);
    /* Recovery: both recover (>= 0), anti-windup at least 300 steps (0.3 s) sooner. */
    assert_true(rec_aw >= 0 && rec_plain >= 0);
    assert_true(rec_aw + 300 <= rec_plain);
}

/* Bumpless reset: the next step with the same (sp0, y0) outputs u0 (fixed: exactly; float: the
 * roundings of u0 - kp e0 and kp e0 + I, 2 ulp of the larger term). */
static void test_bumpless_reset(void **state)
{
    (void)state;
    pid_cfg_t c = {2.0f, 30.0f, 0.1f, 0.01f, 1e-3f, -10.0f, 10.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    twins_init(&c, &f, &q);
    rng.s = 9u;
    for (int trial = 0; trial < 1000; trial++) {
        for (int k = 0; k < 20; k++) {
            const float sp = (float)test_rng_sym(&rng), y = (float)test_rng_sym(&rng);
            (void)pid_f32_step(&f, sp, y);
            (void)pid_q16_16_step(&q, q16_16_from_f32(sp), q16_16_from_f32(y));
        }
        const q16_16_t u0 = q16_16_from_f32((float)(5.0 * test_rng_sym(&rng)));
        const q16_16_t sp0 = q16_16_from_f32((float)test_rng_sym(&rng));
        const q16_16_t y0 = q16_16_from_f32((float)test_rng_sym(&rng));
        pid_q16_16_reset(&q, u0, sp0, y0);
        assert_int_equal(pid_q16_16_step(&q, sp0, y0), u0);
        const float u0f = q16_16_to_f32(u0), sp0f = q16_16_to_f32(sp0), y0f = q16_16_to_f32(y0);
        pid_f32_reset(&f, u0f, sp0f, y0f);
        const double big = fmax(fabs((double)u0f), 2.0 * fabs((double)(sp0f - y0f)));
        assert_true(fabs((double)pid_f32_step(&f, sp0f, y0f) - (double)u0f) <= 2.0 * big * 2.0 * EPS_F);
    }
}

/* Double reference of the PID difference equations with the block's own float constants (kp,
 * ki Ts, kd/tf, 1 - a from the float instance), symmetric limits +-u_lim on the output and the
 * integrator, and the running first-order error estimate of the float twin (each float operation
 * contributes 2^-24 of its result): err_i, err_z are the bounds carried by the states. */
typedef struct {
    double kp, ki_ts, kd_bts, oma, u_lim;
    double integ, z, err_i, err_z;
} pid_ref_t;

typedef struct {
    double u;         /* clamp(u_raw) */
    double u_pid;     /* p + I - d */
    double u_raw;     /* u_pid + ff */
    double err_pre;   /* err_i + kd_bts err_z of before the step */
    double eps_terms; /* |p| + 2|d| + 2|dy| kd_bts + 2 (|p| + |I| + |d|): times 2^-24, this step's */
} pid_ref_out_t;

/* The set-up of the two random-sequence tests: the PID kp 2, ki 10, kd 0.05, tf 0.01, Ts 1 ms,
 * limits +-20, both twins initialised from it (asserted ok), the reference from the float one. */
static void pid_random_init(pid_f32_t *f, pid_q16_16_t *q, pid_ref_t *r)
{
    const pid_cfg_t c = {2.0f, 10.0f, 0.05f, 0.01f, 1e-3f, -20.0f, 20.0f, true};
    twins_init(&c, f, q);
    *r = (pid_ref_t){(double)c.kp, (double)f->ki_ts, (double)f->kd_b_ts, (double)f->one_m_a, 20.0,
                     0.0, 0.0, 0.0, 0.0};
}

static pid_ref_out_t pid_ref_step(pid_ref_t *r, double spd, double yd, double ffd)
{
    pid_ref_out_t o;
    const double e = spd - yd, dy = yd - r->z;
    const double p = r->kp * e, d = r->kd_bts * dy;
    o.u_pid = p + r->integ - d;
    o.u_raw = o.u_pid + ffd;
    o.u = fmax(-r->u_lim, fmin(r->u_lim, o.u_raw));
    const bool stop = (o.u_raw > r->u_lim && e > 0.0) || (o.u_raw < -r->u_lim && e < 0.0);
    o.err_pre = r->err_i + r->kd_bts * r->err_z;
    o.eps_terms = fabs(p) + 2.0 * fabs(d) + 2.0 * fabs(dy) * r->kd_bts +
                  2.0 * (fabs(p) + fabs(r->integ) + fabs(d));
    if (!stop) {
        const double inc = r->ki_ts * e;
        r->integ = fmax(-r->u_lim, fmin(r->u_lim, r->integ + inc));
        r->err_i += EPS_F * (fabs(inc) + fabs(r->integ));
    }
    r->err_z = (1.0 - r->oma) * r->err_z + EPS_F * (2.0 * fabs(dy) + fabs(r->z) + 1.0);
    r->z += r->oma * dy;
    return o;
}

/* Fixed twin vs float twin on a long random sequence (PID, clamp active at times). Both are
 * compared with a double implementation of the same difference equations using the same float
 * constants: fixed - double <= 0.5 LSB + 1e-9 (output rounding; Q17.47 rounding is 7e-15 per
 * product). float - double is bounded by a running first-order error estimate (each float
 * operation contributes 2^-24 of its result). fixed - float <= the sum of the two. */
static void test_fixed_tracks_float(void **state)
{
    (void)state;
    pid_f32_t f;
    pid_q16_16_t q;
    pid_ref_t r;
    pid_random_init(&f, &q, &r);
    double sp = 0.0, y = 0.0, max_qd = 0.0, max_qf = 0.0, max_fd = 0.0;
    const int n_steps = 100000;
    rng.s = 10u;
    for (int k = 0; k < n_steps; k++) {
        sp += 0.02 * test_rng_sym(&rng);
        y += 0.02 * test_rng_sym(&rng) + 0.01 * (sp - y); /* y loosely follows sp */
        if ((test_rng_next(&rng) % 2000u) == 0u) {
            sp = 15.0 * test_rng_sym(&rng); /* occasional steps drive the output into the clamp */
        }
        sp = fmax(-10.0, fmin(10.0, sp));
        y = fmax(-10.0, fmin(10.0, y));
        const q16_16_t spq = q16_16_from_f32((float)sp), yq = q16_16_from_f32((float)y);
        const double spd = q16(spq), yd = q16(yq); /* the same inputs for all three */
        /* double reference; first-order float error bound of this step's output */
        const pid_ref_out_t o = pid_ref_step(&r, spd, yd, 0.0);
        const double u = o.u;
        const double err_u = o.err_pre + EPS_F * o.eps_terms;
        const double uf = (double)pid_f32_step(&f, (float)spd, (float)yd);
        const double uq = q16(pid_q16_16_step(&q, spq, yq));
        max_qd = fmax(max_qd, fabs(uq - u));
        max_fd = fmax(max_fd, fabs(uf - u));
        max_qf = fmax(max_qf, fabs(uq - uf));
        assert_true(fabs(uq - u) <= 0.5 * LSB16 + 1e-9);
        assert_true(fabs(uf - u) <= err_u);
        assert_true(fabs(uq - uf) <= 0.5 * LSB16 + 1e-9 + err_u);
    }
    assert_true(q.err.sat_output > 0u); /* the clamp was exercised */
    assert_int_equal(q.err.sat_output, f.err.sat_output);
    print_message("fixed vs double %.3g (%.3f LSB), float vs double %.3g, fixed vs float %.3g "
                  "(%.3f LSB); clamped steps %u, final float error bound %.3g\n",
                  max_qd, max_qd / LSB16, max_fd, max_qf, max_qf / LSB16, q.err.sat_output, r.err_i);
}

/* Gains that the shared scale cannot hold exactly (kd (1 - a)/Ts = 1e4 puts s at 16; kp = 0.0123
 * and 1 - a then have far more bits than 2^-17): the fixed twin against the double equations with
 * its own gains (pid_q16_16_gains_f64). Bound: 0.5 LSB output rounding + k 2^-(17+s) from the
 * integrator increments' rounding + 2^-46 per step carried by z through kd (1 - a)/Ts, plus the
 * Q17.47 floor of the two z products (2 2^-47 per step, times kd (1 - a)/Ts / (1 - a) in the
 * output). Also: each gain within 2^-(s+1) (ki Ts: 2^-(s+n_i+1)) of the float twin's, 1 - a
 * within 2^-32. */
static void test_fixed_own_gains(void **state)
{
    (void)state;
    const pid_cfg_t c = {0.0123f, 7.7f, 1.1f, 1e-4f, 1e-3f, -20.0f, 20.0f, true};
    pid_f32_t f;
    pid_q16_16_t q;
    twins_init(&c, &f, &q);
    const pid_q16_16_gains_t g = pid_q16_16_gains_f64(&q);
    const double lsb_s = ldexp(1.0, -(int)q.s - 1);
    assert_true(fabs(g.kp - (double)c.kp) <= lsb_s);
    assert_true(fabs(g.kd_b_ts - (double)f.kd_b_ts) <= lsb_s);
    assert_true(fabs(g.ki_ts - (double)f.ki_ts) <= ldexp(lsb_s, -(int)q.n_i));
    assert_true(fabs(g.one_m_a - (double)f.one_m_a) <= ldexp(1.0, -32));
    assert_true(fabs(g.kp - (double)c.kp) > 0.0); /* the case this test is for: kp is rounded */
    pid_ref_t r = {g.kp, g.ki_ts, g.kd_b_ts, g.one_m_a, 20.0, 0.0, 0.0, 0.0, 0.0};
    double sp = 0.0, y = 0.0, max_qd = 0.0;
    rng.s = 12u;
    for (int k = 0; k < 50000; k++) {
        sp = fmax(-10.0, fmin(10.0, sp + 0.02 * test_rng_sym(&rng)));
        y = fmax(-10.0, fmin(10.0, y + 0.002 * test_rng_sym(&rng) + 0.01 * (sp - y)));
        const q16_16_t spq = q16_16_from_f32((float)sp), yq = q16_16_from_f32((float)y);
        const pid_ref_out_t o = pid_ref_step(&r, q16(spq), q16(yq), 0.0);
        const double uq = q16(pid_q16_16_step(&q, spq, yq));
        const double bound = 0.5 * LSB16 + (double)(k + 1) * ldexp(1.0, -17 - (int)q.s) +
                             (double)(k + 1) * 4.0 * ldexp(1.0, -47) * g.kd_b_ts / g.one_m_a;
        max_qd = fmax(max_qd, fabs(uq - o.u));
        assert_true(fabs(uq - o.u) <= bound);
    }
    print_message("own gains (s = %u, n_i = %u): fixed vs double %.3g (%.3f LSB)\n", (unsigned)q.s,
                  (unsigned)q.n_i, max_qd, max_qd / LSB16);
}

/* ------------------------------------------------------------------ feedforward input (step_ff)
 * ff = 0 must be the existing step bit for bit: two instances, one driven by _step, the other by
 * _step_ff(.., 0), on a random sequence with D term and clamp active; outputs, states and counters
 * compared exactly (memcmp on the float bits: no tolerance, -0.0 vs +0.0 would fail). */
static void test_ff_zero_is_step(void **state)
{
    (void)state;
    pid_cfg_t c = {2.0f, 10.0f, 0.05f, 0.01f, 1e-3f, -5.0f, 5.0f, true};
    pid_f32_t fa, fb;
    pid_q16_16_t qa, qb;
    assert_int_equal(pid_f32_init(&fa, &c), pid_status_ok);
    assert_int_equal(pid_f32_init(&fb, &c), pid_status_ok);
    assert_int_equal(pid_q16_16_init(&qa, &c), pid_status_ok);
    assert_int_equal(pid_q16_16_init(&qb, &c), pid_status_ok);
    rng.s = 11u;
    for (int k = 0; k < 20000; k++) {
        const float sp = (float)(4.0 * test_rng_sym(&rng)), y = (float)(4.0 * test_rng_sym(&rng));
        const float ua = pid_f32_step(&fa, sp, y), ub = pid_f32_step_ff(&fb, sp, y, 0.0f);
        assert_memory_equal(&ua, &ub, sizeof ua);
        assert_memory_equal(&fa.integ, &fb.integ, sizeof fa.integ);
        assert_memory_equal(&fa.z, &fb.z, sizeof fa.z);
        const q16_16_t spq = q16_16_from_f32(sp), yq = q16_16_from_f32(y);
        assert_int_equal(pid_q16_16_step(&qa, spq, yq), pid_q16_16_step_ff(&qb, spq, yq, 0));
        assert_true(qa.integ_s == qb.integ_s && qa.z_q17_47 == qb.z_q17_47);
    }
    assert_true(fa.err.sat_output > 100u); /* the clamp was exercised (random |e| up to 8) */
    assert_int_equal(fa.err.sat_output, fb.err.sat_output);
    assert_int_equal(fa.err.sat_integral, fb.err.sat_integral);
    assert_int_equal(qa.err.sat_output, qb.err.sat_output);
    assert_int_equal(qa.err.sat_integral, qb.err.sat_integral);
}

/* Windup with ff: a PI (kp = 1, ki = 10, limits +-10) with a small positive error e = 0.1 while
 * ff = 12 alone drives the sum above u_max for 2000 steps. Required: the output is exactly u_max,
 * every step is counted as clamped and as an integration stop, and the integrator does not move
 * (exactly: no update happens). Adding ff outside the block (u = clamp(pid(e) + ff)) would let
 * the integrator grow by ki Ts e per step, 2 V here, and the output would overshoot by that after
 * ff drops; this is checked by the second instance driven by plain _step. When ff returns to 0,
 * the first output is kp e + I of before (no stored windup), float to 2 ulp, fixed to 0.5 LSB.
 * With e < 0 the same saturated sum integrates (it pulls the output back out of the limit). */
static void test_ff_windup(void **state)
{
    (void)state;
    pid_cfg_t c;
    assert_int_equal(pid_cfg_textbook_pi(&c, 10.0f, 0.1f, 1e-3f, -10.0f, 10.0f), pid_status_ok);
    pid_f32_t f, plain;
    pid_q16_16_t q;
    assert_int_equal(pid_f32_init(&f, &c), pid_status_ok);
    assert_int_equal(pid_f32_init(&plain, &c), pid_status_ok);
    assert_int_equal(pid_q16_16_init(&q, &c), pid_status_ok);
    const float sp = 0.1f;
    const q16_16_t spq = q16_16_from_f32(sp), ffq = 12 * 65536;
    for (int k = 0; k < 2000; k++) {
        assert_true(fabsf(pid_f32_step_ff(&f, sp, 0.0f, 12.0f) - 10.0f) <= 0.0f);
        assert_int_equal(pid_q16_16_step_ff(&q, spq, 0, ffq), 10 * 65536);
        (void)pid_f32_step(&plain, sp, 0.0f); /* kp e + I <= 2.1 < 10: integrates */
    }
    assert_int_equal(f.err.sat_output, 2000u);
    assert_int_equal(f.err.sat_integral, 2000u);
    assert_int_equal(q.err.sat_output, 2000u);
    assert_int_equal(q.err.sat_integral, 2000u);
    assert_true(fabsf(f.integ) <= 0.0f); /* never updated: still the reset value 0 */
    assert_true(q.integ_s == 0);
    /* Without ff in the block the same error winds I up by 2000 ki Ts e = 2.0; bound 1e-3 covers
     * the float rounding of 2000 additions (2000 ulp(2) = 5e-4). */
    assert_true(fabs((double)plain.integ - 2.0) <= 1e-3);
    /* ff back to 0: u = kp e + I = 1 * 0.1 + 0. */
    assert_true(fabs((double)pid_f32_step_ff(&f, sp, 0.0f, 0.0f) - 0.1) <= 2.0 * 0.1 * 2.0 * EPS_F);
    assert_true(fabs(q16(pid_q16_16_step_ff(&q, spq, 0, 0)) - 0.1) <= 0.5 * LSB16);
    /* Negative side, e < 0 with ff = -12: stopped; e > 0 with ff = -12: integrates. */
    const float i0 = f.integ;
    const uint32_t stops = f.err.sat_integral;
    assert_true(fabsf(pid_f32_step_ff(&f, -0.1f, 0.0f, -12.0f) + 10.0f) <= 0.0f);
    assert_int_equal(f.err.sat_integral, stops + 1u);
    assert_memory_equal(&f.integ, &i0, sizeof i0);
    assert_true(fabsf(pid_f32_step_ff(&f, 0.1f, 0.0f, -12.0f) + 10.0f) <= 0.0f);
    assert_int_equal(f.err.sat_integral, stops + 1u);
    /* I grew by ki Ts e = 10 * 1e-3 * 0.1 = 1e-3: float rounding of the sum, 2 ulp of 0.1. */
    assert_true(fabs((double)(f.integ - i0) - 1e-3) <= 2.0 * 0.1 * EPS_F * 2.0);
    /* Non-finite ff: held, counted. */
    const float held = f.u_last;
    assert_true(fabsf(pid_f32_step_ff(&f, 0.1f, 0.0f, NAN) - held) <= 0.0f);
    assert_int_equal(f.err.bad_input, 1u);
}

/* Clamp of the sum against a double reference of the difference equations with ff (random ff up
 * to +-30 with limits +-20, so ff drives the sum into the clamp in about a third of the steps while
 * the PID part alone stays inside; counted below): fixed
 * <= 0.5 LSB + 1e-9 from the reference (ff is exact in Q17.47, only the output rounds); float
 * within the running first-order error bound of test_fixed_tracks_float plus one add (2^-24 of
 * |PID| + |ff|). */
static void test_ff_clamp_of_sum(void **state)
{
    (void)state;
    pid_f32_t f;
    pid_q16_16_t q;
    pid_ref_t r;
    pid_random_init(&f, &q, &r);
    double sp = 0.0, y = 0.0, ff = 0.0;
    double max_qd = 0.0, max_fd = 0.0;
    unsigned ff_only_sat = 0u; /* clamped steps where the PID part alone is inside the limits */
    rng.s = 12u;
    for (int k = 0; k < 100000; k++) {
        sp += 0.02 * test_rng_sym(&rng);
        y += 0.02 * test_rng_sym(&rng) + 0.01 * (sp - y);
        ff += 0.05 * test_rng_sym(&rng);
        if ((test_rng_next(&rng) % 1000u) == 0u) {
            ff = 30.0 * test_rng_sym(&rng);
        }
        sp = fmax(-5.0, fmin(5.0, sp));
        y = fmax(-5.0, fmin(5.0, y));
        ff = fmax(-30.0, fmin(30.0, ff));
        const q16_16_t spq = q16_16_from_f32((float)sp), yq = q16_16_from_f32((float)y),
                       ffq = q16_16_from_f32((float)ff);
        const double spd = q16(spq), yd = q16(yq), ffd = q16(ffq);
        const pid_ref_out_t o = pid_ref_step(&r, spd, yd, ffd);
        const double u = o.u;
        if (fabs(o.u_raw) > 20.0 && fabs(o.u_pid) < 20.0) {
            ff_only_sat++;
        }
        /* the bound of test_fixed_tracks_float plus the add of ff (2^-24 of |PID| + |ff|) */
        const double err_u = o.err_pre + EPS_F * (o.eps_terms + fabs(o.u_pid) + fabs(ffd));
        const double uf = (double)pid_f32_step_ff(&f, (float)spd, (float)yd, (float)ffd);
        const double uq = q16(pid_q16_16_step_ff(&q, spq, yq, ffq));
        max_qd = fmax(max_qd, fabs(uq - u));
        max_fd = fmax(max_fd, fabs(uf - u));
        assert_true(fabs(uq - u) <= 0.5 * LSB16 + 1e-9);
        assert_true(fabs(uf - u) <= err_u);
    }
    assert_true(ff_only_sat > 100u); /* the sum, not the PID part, was clamped many times */
    assert_int_equal(q.err.sat_output, f.err.sat_output);
    print_message("ff: fixed vs double %.3g (%.3f LSB), float vs double %.3g; clamped %u steps, "
                  "%u of them by ff\n", max_qd, max_qd / LSB16, max_fd, q.err.sat_output, ff_only_sat);
}

/* The fixed twin's arithmetic saturation, each case counted in err.sat_arith and off the
 * straight path (pid_q16_16.c), with values that follow from the contract (pid.h):
 *  - e = sp - y beyond Q16.16 saturates to INT32_MAX / INT32_MIN: with kp = 0.5 (exact at any
 *    scale) the output is round(0.5 (2^31 - 1)) = 2^30 (ties toward +inf) and -2^30 exactly;
 *  - without anti-windup the integrator is held in the Q16.16 range: ki Ts = 1 (1000 x 0.001f
 *    rounds to 1.0f) and e = 100 give I = 100 k, so the update of step k (0-based) exceeds
 *    32768 - 2^-16 for k + 1 >= 328: 73 of 400 steps clamp it, and sat_integral stays 0;
 *  - a measurement jump of 60000 (beyond the Q16.16 range) clamps the derivative's y - z. */
static void test_q_arith_saturation(void **state)
{
    (void)state;
    pid_q16_16_t q;
    const pid_cfg_t p = {0.5f, 0.0f, 0.0f, 0.0f, 1e-3f, -32768.0f, 32767.0f, false};
    assert_int_equal(pid_q16_16_init(&q, &p), pid_status_ok);
    assert_int_equal(pid_q16_16_step(&q, 20000 * 65536, -20000 * 65536), INT32_C(1) << 30);
    assert_int_equal(q.err.sat_arith, 1u);
    assert_int_equal(pid_q16_16_step(&q, -20000 * 65536, 20000 * 65536), -(INT32_C(1) << 30));
    assert_int_equal(q.err.sat_arith, 2u);
    assert_int_equal(pid_q16_16_step(&q, 100 * 65536, 0), 50 * 65536); /* in range: no count */
    assert_int_equal(q.err.sat_arith, 2u);

    const pid_cfg_t i = {0.0f, 1000.0f, 0.0f, 0.0f, 1e-3f, -32768.0f, 32767.0f, false};
    assert_int_equal(pid_q16_16_init(&q, &i), pid_status_ok);
    for (int k = 0; k < 400; k++) {
        (void)pid_q16_16_step(&q, 100 * 65536, 0);
    }
    assert_int_equal(q.err.sat_arith, 73u);
    assert_int_equal(q.err.sat_integral, 0u);
    assert_int_equal(pid_q16_16_step(&q, 0, 0), 32767 * 65536); /* I at the range, clamped out */

    const pid_cfg_t d = {0.0f, 0.0f, 1e-3f, 1e-2f, 1e-3f, -32768.0f, 32767.0f, false};
    assert_int_equal(pid_q16_16_init(&q, &d), pid_status_ok);
    pid_q16_16_reset(&q, 0, 0, -30000 * 65536);
    assert_int_equal(q.err.sat_arith, 0u);
    (void)pid_q16_16_step(&q, 0, 30000 * 65536);
    assert_int_equal(q.err.sat_arith, 1u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_checks),
        cmocka_unit_test(test_textbook_pi_zoh_exact),
        cmocka_unit_test(test_step_response_closed_form),
        cmocka_unit_test(test_derivative_filter),
        cmocka_unit_test(test_clamp_and_counters),
        cmocka_unit_test(test_anti_windup),
        cmocka_unit_test(test_bumpless_reset),
        cmocka_unit_test(test_fixed_tracks_float), cmocka_unit_test(test_fixed_own_gains),
        cmocka_unit_test(test_ff_zero_is_step),
        cmocka_unit_test(test_ff_windup),
        cmocka_unit_test(test_ff_clamp_of_sum),
        cmocka_unit_test(test_q_arith_saturation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
