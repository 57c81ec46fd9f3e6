/* The controller's per-period runtime (firmware/app/cycle.h), black box, on a real application:
 * the 8.5 joint law (position P + velocity PI) asked to step from 0 to 0.1 rad while the state
 * says q = 0, so every live command is non-zero (u = K_P K_V e integrated: |u| > 0 from the first
 * period) and a latched fault shows as u = 0 with the brake flag (app.h: the fault gate).
 * Every expectation is an exact period count or classification: the runtime is integer logic
 * around app_step, so the bound is "exact", and the reason is at each assertion. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/cycle.h"

#define MS 1000000ull

typedef struct {
    app_t app;
    cycle_t cyc;
    wire_cmd_t cmd;
    cycle_rec_t rec;
    uint32_t period;
    uint32_t sim_seq;      /* the simulated sender's state seq */
} rig_t;

static void rig_init(rig_t *r, uint32_t n, int lcm)
{
    app_config_t c;
    memset(r, 0, sizeof *r);
    app_config_default(&c);
    c.ctl = app_ctl_joint_pos_vel;
    c.joint_mask = 1u;
    c.servo[0].kp = 25.0f;
    c.servo[0].kv = 8.0f;
    c.servo[0].tv_s = 7.2f;
    c.servo[0].km_rad_v_s = 2.0f;
    c.servo[0].tm_s = 7.2f;
    c.servo[0].u_max = 1000.0f;
    c.traj[0].kind = app_traj_step;
    c.traj[0].q_f_rad = 0.1f;
    assert_int_equal(app_init(&r->app, &c), app_ok);
    const cycle_cfg_t cc = {n, (uint8_t)(lcm ? 1u : 0u)};
    cycle_init(&r->cyc, &cc);
}

/* A state at q = 0 (every Gray word 0) answering command cmd_seq, sent at t_ms. */
static wire_state_t st(uint32_t seq, uint32_t cmd_seq, uint64_t t_ms)
{
    wire_state_t s;
    memset(&s, 0, sizeof s);
    s.seq = seq;
    s.cmd_seq = cmd_seq;
    s.t_send_ns = t_ms * MS;
    return s;
}

static void step_n(rig_t *r, uint32_t elapsed, int clear)
{
    const cycle_in_t in = {r->period, elapsed, (uint8_t)clear};
    cycle_step(&r->cyc, &r->app, &in, &r->cmd, &r->rec);
    r->period += elapsed;
}

static void step(rig_t *r)
{
    step_n(r, 1u, 0);
}

/* One period with a fresh answer to the last command, then the step. */
static void step_answered(rig_t *r)
{
    const wire_state_t s = st(++r->sim_seq, r->cyc.have_sent ? r->cyc.last_cmd_seq : UINT32_MAX,
                              r->period);
    assert_int_equal(cycle_offer_state(&r->cyc, &s), state_fresh_yes);
    step(r);
}

static int live(const rig_t *r)
{
    return (r->cmd.flags & WIRE_CMD_FLAG_BRAKE) == 0u && fabsf(r->cmd.u[0]) > 0.0f;
}

/* Watchdog for N: the last fresh state in period 9; N - 1 further periods still command, the
 * N-th period after it is the first with zero output, and it is the one that latches. */
static void watchdog_n(uint32_t n)
{
    static rig_t r;
    rig_init(&r, n, 1);
    for (int k = 0; k < 10; ++k) {
        step_answered(&r);
        assert_true(live(&r));
        assert_int_equal(r.rec.missed, 0);
    }
    for (uint32_t k = 1; k < n; ++k) {
        step(&r);
        assert_int_equal(r.rec.missed, k);       /* one more period without a fresh state */
        assert_false(r.rec.tripped);
        assert_true(live(&r));                   /* still commanding: k < N */
        assert_true(r.rec.held);                 /* nothing new to step on */
    }
    step(&r);
    assert_int_equal(r.rec.missed, n);
    assert_true(r.rec.tripped);                  /* exactly N periods after the last fresh one */
    assert_false(live(&r));                      /* and this period's command is already zero */
    assert_true((r.cmd.flags & WIRE_CMD_FLAG_BRAKE) != 0u);
    assert_true((r.rec.fault_bits & APP_FAULT_WATCHDOG) != 0u);
    assert_int_equal(r.cyc.err.watchdog_events, 1);
    assert_int_equal(r.cyc.first_trip_step, 10 + (int64_t)n - 1);
    for (int k = 0; k < 20; ++k) {               /* latched: one event, not one per period */
        step(&r);
        assert_false(r.rec.tripped);
    }
    assert_int_equal(r.cyc.err.watchdog_events, 1);
}

static void test_watchdog_n1(void **s) { (void)s; watchdog_n(1u); }
static void test_watchdog_n3(void **s) { (void)s; watchdog_n(3u); }
static void test_watchdog_n15(void **s) { (void)s; watchdog_n(15u); }

/* Skipped periods count: a late wake-up that passed 4 periods adds 1 + 4 (N = 15: 5 + 5 + 5
 * trips at the third such step); missed saturates instead of wrapping. */
static void test_skipped_periods(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 15u, 1);
    step_answered(&r);
    step_n(&r, 5u, 0);
    assert_int_equal(r.rec.missed, 5);
    assert_int_equal(r.rec.period, 1);            /* the period index given, before the jump */
    step_n(&r, 5u, 0);
    assert_int_equal(r.rec.missed, 10);
    assert_false(r.rec.tripped);
    step_n(&r, 5u, 0);
    assert_int_equal(r.rec.missed, 15);
    assert_true(r.rec.tripped);
    assert_int_equal(r.period, 16);
    /* saturating: near UINT32_MAX the count stays at UINT32_MAX */
    assert_int_equal(cycle_idle(&r.cyc, &r.app, UINT32_MAX - 20u), 0); /* already latched */
    step_n(&r, 100u, 0);
    assert_int_equal(r.rec.missed, UINT32_MAX);
    step_n(&r, UINT32_MAX, 0);
    assert_int_equal(r.rec.missed, UINT32_MAX);
    /* elapsed 0 is taken as one period */
    rig_init(&r, 15u, 1);
    step_answered(&r);
    step_n(&r, 0u, 0);
    assert_int_equal(r.rec.missed, 1);
}

/* Held step: without a new state the app holds its sensing (app_step_held, counted in the app's
 * held_periods); the next fresh state is stepped on. */
static void test_held_step(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 15u, 1);
    step_answered(&r);
    assert_false(r.rec.held);
    assert_true(r.rec.fresh);
    step(&r);
    step(&r);
    assert_true(r.rec.held);
    assert_false(r.rec.fresh);
    assert_int_equal(r.app.held_periods, 2);      /* the app saw two held periods */
    assert_int_equal(r.cyc.err.held_steps, 2);
    step_answered(&r);
    assert_false(r.rec.held);
    assert_int_equal(r.app.held_periods, 0);      /* app_step ran on the new state */
    /* a state offered between steps (a real-time port's answer window) counts for the next */
    const wire_state_t a = st(++r.sim_seq, r.cyc.last_cmd_seq, r.period);
    assert_int_equal(cycle_offer_state(&r.cyc, &a), state_fresh_yes);
    step(&r);
    assert_true(r.rec.fresh);
    assert_false(r.rec.held);
    assert_int_equal(r.rec.state_seq, r.sim_seq);
}

/* Latched until an explicit clear: fresh states after a trip do not restart the output; the
 * clear does, in its own period, from the newest state (app_step, not held). */
static void test_latch_until_clear(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 3u, 1);
    step_answered(&r);
    step(&r);
    step(&r);
    step(&r);
    assert_true(r.rec.tripped);
    for (int k = 0; k < 100; ++k) {
        step_answered(&r);                        /* fresh, fed, missed 0 ... */
        assert_int_equal(r.rec.missed, 0);
        assert_false(live(&r));                   /* ... and still zero: latched */
    }
    step(&r);                                     /* a period without a state, then the clear */
    step_n(&r, 1u, 1);
    assert_true(r.rec.cleared);
    assert_int_equal(r.rec.missed, 0);            /* the clear restarts the count */
    assert_false(r.rec.held);                     /* bumpless: stepped on the newest state */
    assert_int_equal(r.rec.fault_bits, 0);
    assert_true(live(&r));
    assert_int_equal(r.cyc.err.clears, 1);
    /* and the watchdog runs again from there: N = 3 periods later */
    step(&r);
    step(&r);
    assert_false(r.rec.tripped);
    step(&r);
    assert_true(r.rec.tripped);
    assert_int_equal(r.cyc.err.watchdog_events, 2);
}

/* Freshness over LCM (seq from the sender): seq must be newer; cmd_seq not older; a state that
 * answers a command not sent yet is refused and counted as future. */
static void test_fresh_lcm(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 15u, 1);
    step_answered(&r);
    step_answered(&r);
    const uint32_t c = r.cyc.last_cmd_seq;
    const uint32_t q = r.sim_seq;
    wire_state_t x = st(q, c, 10u);               /* same seq again (a repeat) */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_old_seq);
    /* the newest accepted state answered command c - 1 (c is the one sent after it) */
    x = st(q + 1u, c - 2u, 10u);                  /* answers an older command (delayed) */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_old_cmd);
    x = st(q + 1u, c + 1u, 10u);                  /* answers a command not sent yet */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_future_cmd);
    assert_int_equal(r.cyc.err.stale_states, 3);
    assert_int_equal(r.cyc.err.future_states, 1);
    step(&r);
    assert_false(r.rec.fresh);                    /* none of them fed the watchdog */
    assert_int_equal(r.rec.missed, 1);
    x = st(q + 2u, c, 12u);                       /* same command, newer seq: a newer measurement */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);
}

/* Freshness over CAN (the receiver numbers the states): cmd_seq strictly newer, or the same
 * command answered again with a send stamp at least half a period newer. */
static void test_fresh_can(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 15u, 0);
    wire_state_t x = st(0u, UINT32_MAX, 0u);
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);
    step(&r);
    const uint32_t c = r.cyc.last_cmd_seq;
    x = st(1u, c, 1u);
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);  /* answers command c */
    x.t_send_ns += STATE_FRESH_MIN_DT_NS - 1u;                          /* 0.5 ms - 1 ns later */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_old_stamp);
    x.t_send_ns += 1u;                                                  /* exactly 0.5 ms later */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);
    x = st(7u, c - 1u, 5u);                                             /* older command */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_old_cmd);
    x = st(0u, c + 1u, 5u);                                             /* not sent yet */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_future_cmd);
    step(&r);
    x = st(0u, r.cyc.last_cmd_seq, 2u); /* answers the command just sent: fresh whatever its seq */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);
}

/* A state accepted before any command answers none: the first answer after the first send is
 * judged as if nothing had been accepted (here its seq is older than the pre-command state's,
 * which the LCM rule would otherwise refuse). */
static void test_state_before_first_command(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 3u, 1);
    wire_state_t x = st(50u, UINT32_MAX, 0u);
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);
    step(&r);
    x = st(3u, r.cyc.last_cmd_seq, 1u);
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_yes);
    x = st(2u, r.cyc.last_cmd_seq, 1u);           /* from now on the LCM rule applies */
    assert_int_equal(cycle_offer_state(&r.cyc, &x), state_fresh_old_seq);
}

/* No state at all yet: the app is stepped with NULL (mode off), the watchdog counts. */
static void test_no_state_yet(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 3u, 1);
    step(&r);
    assert_int_equal(r.cmd.mode[0], wire_mode_off);
    assert_false(r.rec.held);
    assert_int_equal(r.rec.state_seq, CYCLE_NO_SEQ);
    assert_null(cycle_state(&r.cyc));
    step(&r);
    step(&r);
    assert_true(r.rec.tripped);                   /* N = 3 periods without any state */
}

/* Lockstep waits: each cycle_idle is one period without a fresh state; the N-th latches (and
 * returns 1 once), a later fresh state does not unlatch. */
static void test_idle_lockstep(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 3u, 1);
    step_answered(&r);
    assert_int_equal(cycle_idle(&r.cyc, &r.app, 1u), 0);
    assert_int_equal(cycle_idle(&r.cyc, &r.app, 1u), 0);
    assert_int_equal(cycle_idle(&r.cyc, &r.app, 1u), 1);
    assert_int_equal(cycle_idle(&r.cyc, &r.app, 1u), 0);
    assert_int_equal(r.cyc.err.watchdog_events, 1);
    assert_int_equal(r.cyc.first_trip_step, 1);
    step_answered(&r);
    assert_false(live(&r));
}

/* Configuration: N = 0 means the default, N is clamped to the maximum; NULL does nothing. */
static void test_config(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 0u, 1);
    assert_int_equal(r.cyc.cfg.watchdog_periods, CYCLE_WATCHDOG_DEFAULT);
    rig_init(&r, CYCLE_WATCHDOG_MAX + 1u, 1);
    assert_int_equal(r.cyc.cfg.watchdog_periods, CYCLE_WATCHDOG_MAX);
    assert_int_equal(cycle_offer_state(&r.cyc, NULL), state_fresh_null);
    assert_int_equal(cycle_idle(NULL, &r.app, 1u), 0);
    cycle_step(&r.cyc, &r.app, NULL, &r.cmd, NULL);
    assert_int_equal(r.cyc.steps, 0);
}

/* Plant status (cycle.h): err.plant_safe_events counts the runs of fresh states flagged
 * WIRE_STATE_CMD_STALE that begin after a fresh state without the flag (the plant safed itself
 * while we were live). A plant that is already safe in the very first state (it had no command
 * yet) has not safed itself: no event. Exact counts: the flags of five fresh states, stale, stale,
 * clean, stale, stale, give 4 stale states and one event (the run after the clean one). */
static void test_plant_safe_events(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 3u, 1);
    const uint16_t flags[5] = {WIRE_STATE_CMD_STALE, WIRE_STATE_CMD_STALE, 0u,
                               WIRE_STATE_CMD_STALE, WIRE_STATE_CMD_STALE};
    const uint32_t events[5] = {0u, 0u, 0u, 1u, 1u};
    for (unsigned k = 0; k < 5u; ++k) {
        const uint32_t answers = r.cyc.have_sent ? r.cyc.last_cmd_seq : UINT32_MAX;
        wire_state_t w = st(++r.sim_seq, answers, r.period);
        w.status = flags[k];
        assert_int_equal(cycle_offer_state(&r.cyc, &w), state_fresh_yes);
        step(&r);
        assert_int_equal(r.cyc.err.plant_safe_events, events[k]);
    }
    assert_int_equal(r.cyc.err.plant_cmd_stale, 4u);
}

/* Second plant, the link's count: the period after the count grew has a zero command (the port
 * calls cycle_foreign_states before cycle_step), one event per latch, every state counted; a
 * count that does not grow (a clean link: 0 throughout) latches nothing. Exact: integer logic. */
static void test_second_plant_link_count(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 1000u, 1);
    for (int k = 0; k < 10; ++k) {
        assert_int_equal(cycle_foreign_states(&r.cyc, &r.app, 0u), 0); /* clean: never moves */
        step_answered(&r);
        assert_true(live(&r));
    }
    assert_int_equal(r.cyc.err.second_plant_events, 0u);
    assert_int_equal(cycle_foreign_states(&r.cyc, &r.app, 2u), 1);   /* two conflicting states */
    step_answered(&r);
    assert_false(live(&r));                        /* this very period's command is zero */
    assert_true((r.rec.fault_bits & APP_FAULT_SECOND_PLANT) != 0u);
    assert_int_equal(cycle_foreign_states(&r.cyc, &r.app, 5u), 0);   /* latched: no new event */
    assert_int_equal(r.cyc.err.foreign_states, 5u);
    assert_int_equal(r.cyc.err.second_plant_events, 1u);
    step_answered(&r);
    assert_false(live(&r));
    step_n(&r, 1u, 1);                             /* a clear, the count still 5: stays clear */
    assert_int_equal(cycle_foreign_states(&r.cyc, &r.app, 5u), 0);
    step_answered(&r);
    assert_true(live(&r));
    assert_int_equal(cycle_foreign_states(&r.cyc, &r.app, 6u), 1);   /* grows again: latches again */
    assert_int_equal(r.cyc.err.second_plant_events, 2u);
    assert_int_equal(r.cyc.err.second_master_events, 0u);            /* the other direction apart */
}

/* Drive faults (a canopen+ link's count of its drives' fault events): the growth latches
 * APP_FAULT_DRIVE in that period (its command zero), once per latch, every event counted; a
 * clear's command carries WIRE_CMD_FLAG_CLEAR_FAULT (the link's fault reset), the next does not.
 * Exact. */
static void test_drive_faults(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 1000u, 0);
    for (int k = 0; k < 5; ++k) {
        assert_int_equal(cycle_drive_faults(&r.cyc, &r.app, 0u), 0);
        step_answered(&r);
        assert_true(live(&r));
        assert_int_equal(r.cmd.flags & WIRE_CMD_FLAG_CLEAR_FAULT, 0u);
    }
    assert_int_equal(cycle_drive_faults(&r.cyc, &r.app, 2u), 1); /* EMCY + statusword fault */
    step_answered(&r);
    assert_false(live(&r));
    assert_int_equal(r.rec.fault_bits, APP_FAULT_DRIVE);
    assert_int_equal(cycle_drive_faults(&r.cyc, &r.app, 3u), 0); /* latched: no new latch */
    assert_int_equal(r.cyc.err.drive_faults, 3u);
    assert_int_equal(r.cyc.err.drive_fault_events, 1u);
    step_n(&r, 1u, 1);
    assert_int_equal(r.cmd.flags & WIRE_CMD_FLAG_CLEAR_FAULT, WIRE_CMD_FLAG_CLEAR_FAULT);
    step_answered(&r);
    assert_true(live(&r));
    assert_int_equal(r.cmd.flags & WIRE_CMD_FLAG_CLEAR_FAULT, 0u);
    assert_int_equal(r.cyc.err.second_plant_events + r.cyc.err.second_master_events, 0u);
}

/* Second plant, the plant's own echo check: a fresh state with WIRE_STATE_FOREIGN latches the fault
 * in the step that uses it (its command is zero), counted per flagged state; a stale flagged
 * state (not fresh) is ignored, as every status bit of a stale state is. Exact. */
static void test_second_plant_flag(void **s)
{
    (void)s;
    static rig_t r;
    rig_init(&r, 1000u, 1);
    step_answered(&r);
    step_answered(&r);
    assert_true(live(&r));
    wire_state_t w = st(r.sim_seq, r.cyc.last_cmd_seq, r.period);  /* seq not newer: stale */
    w.status = WIRE_STATE_FOREIGN;
    assert_int_not_equal(cycle_offer_state(&r.cyc, &w), state_fresh_yes);
    step(&r);
    assert_true(live(&r));
    assert_int_equal(r.cyc.err.plant_foreign, 0u);
    w = st(++r.sim_seq, r.cyc.last_cmd_seq, r.period);
    w.status = WIRE_STATE_FOREIGN;
    assert_int_equal(cycle_offer_state(&r.cyc, &w), state_fresh_yes);
    step(&r);
    assert_false(live(&r));                        /* the step on the flagged state: zero */
    assert_true((r.rec.fault_bits & APP_FAULT_SECOND_PLANT) != 0u);
    assert_int_equal(r.cyc.err.second_plant_events, 1u);
    assert_int_equal(r.cyc.err.plant_foreign, 1u);
    assert_int_equal(r.cyc.err.foreign_states, 0u); /* the link's count is a separate figure */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_watchdog_n1),
        cmocka_unit_test(test_watchdog_n3),
        cmocka_unit_test(test_watchdog_n15),
        cmocka_unit_test(test_skipped_periods),
        cmocka_unit_test(test_held_step),
        cmocka_unit_test(test_latch_until_clear),
        cmocka_unit_test(test_fresh_lcm),
        cmocka_unit_test(test_fresh_can),
        cmocka_unit_test(test_state_before_first_command),
        cmocka_unit_test(test_no_state_yet),
        cmocka_unit_test(test_idle_lockstep),
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_plant_safe_events),
        cmocka_unit_test(test_second_plant_link_count),
        cmocka_unit_test(test_second_plant_flag),
        cmocka_unit_test(test_drive_faults),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
