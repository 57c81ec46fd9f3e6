/* host_sim/cmd_latch.h: the simulator's per-period command logic, black-box through the header.
 * Everything here is integer logic over period counts and seq numbers, so every bound is exact:
 * the expected counts come from the header's definitions (N periods without a new command ->
 * safe; new/repeated/stale by (seq - newest) mod 2^32), written out per case at the assertion. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "host_sim/cmd_latch.h"

#define SAFE_BITS ((uint16_t)(WIRE_STATE_CMD_STALE | WIRE_STATE_BRAKE))

/* Exact equality of doubles without -Wfloat-equal (the values are copies, not computations). */
static int same(double a, double b)
{
    return a >= b && a <= b;
}

/* Every test: a default arm plant (plant_wire_input's range check: cmd_limit 8000), a latch and
 * the input it writes. */
typedef struct {
    plant_t plant;
    cmd_latch_t latch;
    plant_input_t in;
} fixture_t;

static int setup(void **state)
{
    fixture_t *f = calloc(1, sizeof *f);
    if (f == NULL) {
        return -1;
    }
    plant_config_t cfg;
    plant_config_default(&cfg);
    cfg.kind = plant_kind_arm2;
    *state = f;
    return plant_init(&f->plant, &cfg);
}

static int teardown(void **state)
{
    free(*state);
    return 0;
}

/* Every joint in voltage mode at u volts. */
static wire_cmd_t cmd(uint32_t seq, float u, uint8_t flags)
{
    wire_cmd_t c;
    memset(&c, 0, sizeof c);
    c.seq = seq;
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        c.mode[j] = (uint8_t)wire_mode_voltage;
        c.u[j] = u;
    }
    c.flags = flags;
    return c;
}

static void assert_input_off(const plant_input_t *in)
{
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        assert_int_equal(in->act[j].mode, plant_in_off);
        assert_true(same(in->act[j].value, 0.0));
    }
}

/* u is a float: the plant gets it as a double, exactly (plant_wire.h). */
static void assert_input_volts(const plant_input_t *in, float u)
{
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        assert_int_equal(in->act[j].mode, plant_in_voltage);
        assert_true(same(in->act[j].value, (double)u));
    }
}

static cmd_latch_offer_t offer(fixture_t *f, uint32_t seq, float u)
{
    const wire_cmd_t c = cmd(seq, u, 0u);
    return cmd_latch_offer(&f->latch, &c);
}

static uint16_t step(fixture_t *f, uint32_t periods_elapsed)
{
    return cmd_latch_step(&f->latch, periods_elapsed, &f->plant, &f->in);
}

static uint16_t apply(fixture_t *f)
{
    return cmd_latch_apply(&f->latch, &f->plant, &f->in);
}

/* Before any command every step is safe, but no safe event (the definition: events begin after
 * a command); apply gives the safe input too; the answer carries CMD_LATCH_NO_SEQ. */
static void test_safe_before_any_command(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 3u);
    assert_int_equal(cmd_latch_have_cmd(l), 0);
    assert_int_equal(cmd_latch_answer_seq(l), CMD_LATCH_NO_SEQ);
    for (unsigned k = 1; k <= 5u; ++k) {
        assert_int_equal(step(f, 1u), SAFE_BITS);
        assert_input_off(&f->in);
        assert_int_equal(cmd_latch_is_safe(l), 1);
        assert_int_equal(cmd_latch_counts(l)->safe_periods, k);
    }
    assert_int_equal(cmd_latch_counts(l)->safe_events, 0u);
    assert_int_equal(apply(f), SAFE_BITS);
    assert_input_off(&f->in);
    /* the first command ends the safe run at once */
    assert_int_equal(offer(f, 0u, 1.0f), cmd_latch_new);
    assert_int_equal(step(f, 1u), 0u);
    assert_input_volts(&f->in, 1.0f);
    assert_int_equal(cmd_latch_answer_seq(l), 0u);
    assert_int_equal(cmd_latch_counts(l)->safe_events, 0u);
    assert_int_equal(cmd_latch_counts(l)->safe_periods, 5u);
}

/* N = 1, 3, 15: a command in step 0; steps 1..N-1 without one hold it (zero-order hold); step N
 * is the first safe one (N periods without a new command). Twice, so that the safe event is
 * counted once per safe run: 2 events, 2 x 4 safe periods. */
static void test_safe_after_exactly_n(void **state)
{
    static const uint32_t ns[] = {1u, 3u, 15u};
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    for (size_t i = 0; i < sizeof ns / sizeof ns[0]; ++i) {
        const uint32_t n = ns[i];
        cmd_latch_init(l, n);
        for (uint32_t run = 0; run < 2u; ++run) {
            assert_int_equal(offer(f, run, 2.0f), cmd_latch_new);
            assert_int_equal(step(f, 1u), 0u);
            assert_int_equal(cmd_latch_periods_without_new(l), 0u);
            for (uint32_t k = 1; k < n; ++k) {
                assert_int_equal(step(f, 1u), 0u);
                assert_input_volts(&f->in, 2.0f);
                assert_int_equal(cmd_latch_periods_without_new(l), k);
            }
            for (uint32_t k = 0; k < 4u; ++k) { /* the run: safe from step N on */
                assert_int_equal(step(f, 1u), SAFE_BITS);
                assert_input_off(&f->in);
            }
            assert_int_equal(cmd_latch_counts(l)->safe_events, run + 1u);
            assert_int_equal(cmd_latch_counts(l)->safe_periods, 4u * (run + 1u));
        }
        /* a command every period: never safe */
        for (uint32_t k = 0; k < 100u; ++k) {
            assert_int_equal(offer(f, 10u + k, 3.0f), cmd_latch_new);
            assert_int_equal(step(f, 1u), 0u);
        }
        assert_int_equal(cmd_latch_counts(l)->safe_periods, 8u);
        assert_int_equal(cmd_latch_counts(l)->received, 102u);
    }
}

/* periods_elapsed > 1 counts every period: with N = 3, 2 + 1 periods reach it, 2 do not; a safe
 * step of 3 periods is 3 safe periods; 0 acts as 1; the count saturates at UINT32_MAX instead of
 * wrapping back below N (which would apply a command held for 2^32 periods). */
static void test_periods_elapsed(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 3u);
    (void)offer(f, 0u, 1.0f);
    assert_int_equal(step(f, 5u), 0u); /* new command: 0, however long */
    assert_int_equal(step(f, 2u), 0u);
    assert_int_equal(cmd_latch_periods_without_new(l), 2u);
    assert_int_equal(step(f, 1u), SAFE_BITS);
    assert_int_equal(cmd_latch_counts(l)->safe_periods, 1u);

    (void)offer(f, 1u, 1.0f);
    assert_int_equal(step(f, 1u), 0u);
    assert_int_equal(step(f, 3u), SAFE_BITS);
    assert_int_equal(cmd_latch_counts(l)->safe_periods, 4u);
    assert_int_equal(cmd_latch_counts(l)->safe_events, 2u);

    (void)offer(f, 2u, 1.0f);
    assert_int_equal(step(f, 1u), 0u);
    assert_int_equal(step(f, 0u), 0u);
    assert_int_equal(cmd_latch_periods_without_new(l), 1u);

    assert_int_equal(step(f, UINT32_MAX), SAFE_BITS);
    assert_int_equal(cmd_latch_periods_without_new(l), UINT32_MAX);
    assert_int_equal(step(f, 5u), SAFE_BITS);
    assert_int_equal(cmd_latch_periods_without_new(l), UINT32_MAX);
    assert_input_off(&f->in);
}

/* Repeated (same seq) and stale (older) commands are counted, not latched (the newest command's
 * values stay), and do not feed the watchdog: with one of them every period, N = 3 still safes
 * at step 3 after the last new command. */
static void test_repeated_and_stale(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 3u);
    assert_int_equal(offer(f, 10u, 1.0f), cmd_latch_new);
    assert_int_equal(offer(f, 10u, 7.0f), cmd_latch_repeated);
    assert_int_equal(offer(f, 9u, 8.0f), cmd_latch_stale);
    assert_int_equal(cmd_latch_answer_seq(l), 10u);
    assert_int_equal(step(f, 1u), 0u);
    assert_input_volts(&f->in, 1.0f);
    for (uint32_t k = 1; k <= 3u; ++k) {
        assert_int_equal(offer(f, k % 2u ? 10u : 3u, 5.0f),
                         k % 2u ? cmd_latch_repeated : cmd_latch_stale);
        assert_int_equal(step(f, 1u), k < 3u ? 0u : SAFE_BITS);
    }
    assert_int_equal(offer(f, 11u, 4.0f), cmd_latch_new);
    assert_int_equal(step(f, 1u), 0u);
    assert_input_volts(&f->in, 4.0f);
    const cmd_latch_counts_t *c = cmd_latch_counts(l);
    assert_int_equal(c->received, 7u);
    assert_int_equal(c->repeated, 3u); /* 10 again, then k = 1, 3 */
    assert_int_equal(c->stale, 2u);    /* 9, then k = 2 */
    assert_int_equal(c->safe_events, 1u);
}

/* seq modulo 2^32, around the wrap: from newest b, b + 1 and b + 2^31 - 1 are new, b + 2^31 and
 * b - 1 are stale (the half range), b itself is repeated. */
static void test_seq_wraparound(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    static const uint32_t bases[] = {0xFFFFFFFFu, 0xFFFFFFF0u, 0u, 0x7FFFFFFFu, 0x80000000u};
    static const struct {
        uint32_t delta;
        cmd_latch_offer_t want;
    } cases[] = {{1u, cmd_latch_new},
                 {16u, cmd_latch_new},
                 {CMD_LATCH_WINDOW, cmd_latch_new},
                 {CMD_LATCH_WINDOW + 1u, cmd_latch_stale}, /* a jump: not adopted alone */
                 {0x7FFFFFFFu, cmd_latch_stale},
                 {0x80000000u, cmd_latch_stale},
                 {0x80000001u, cmd_latch_stale},
                 {0xFFFFFFFFu, cmd_latch_stale},
                 {0u, cmd_latch_repeated}};
    for (size_t b = 0; b < sizeof bases / sizeof bases[0]; ++b) {
        for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
            cmd_latch_init(l, 3u);
            assert_int_equal(offer(f, bases[b], 1.0f), cmd_latch_new);
            const uint32_t seq = bases[b] + cases[i].delta; /* unsigned: wraps by definition */
            assert_int_equal(offer(f, seq, 2.0f), cases[i].want);
            assert_int_equal(cmd_latch_answer_seq(l), cases[i].want == cmd_latch_new ? seq : bases[b]);
        }
    }
    /* a run of commands across the wrap is new every time */
    cmd_latch_init(l, 3u);
    for (uint32_t s = 0xFFFFFFFDu, k = 0; k < 6u; ++k, ++s) {
        assert_int_equal(offer(f, s, 1.0f), cmd_latch_new);
    }
    assert_int_equal(cmd_latch_answer_seq(l), 2u);
}

/* WIRE_CMD_FLAG_BRAKE and a rejected command (NaN, above cmd_limit: plant_wire.h). apply (lockstep):
 * BRAKE for either; the flagged command is still applied, the rejected one gives the safe input
 * and one plant->err.cmd_rejected. step (realtime): the same; a rejection is neither a safe
 * period nor a safe event. */
static void test_brake_flag_and_rejected(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 3u);
    const wire_cmd_t brake = cmd(1u, 0.5f, (uint8_t)WIRE_CMD_FLAG_BRAKE);
    const wire_cmd_t nan_u = cmd(2u, NAN, 0u);
    const wire_cmd_t big_u = cmd(3u, (float)(f->plant.cfg.cmd_limit * 2.0), (uint8_t)WIRE_CMD_FLAG_BRAKE);
    const wire_cmd_t plain = cmd(4u, 0.25f, 0u);

    assert_int_equal(cmd_latch_offer(l, &brake), cmd_latch_new);
    assert_int_equal(apply(f), WIRE_STATE_BRAKE);
    assert_input_volts(&f->in, 0.5f);
    assert_int_equal(step(f, 1u), WIRE_STATE_BRAKE); /* the flag, and still applied */
    assert_input_volts(&f->in, 0.5f);
    assert_int_equal(f->plant.err.cmd_rejected, 0u);

    assert_int_equal(cmd_latch_offer(l, &nan_u), cmd_latch_new);
    assert_int_equal(apply(f), WIRE_STATE_BRAKE);
    assert_input_off(&f->in);
    assert_int_equal(f->plant.err.cmd_rejected, 1u);
    assert_int_equal(step(f, 1u), WIRE_STATE_BRAKE);
    assert_input_off(&f->in);
    assert_int_equal(f->plant.err.cmd_rejected, 2u);

    assert_int_equal(cmd_latch_offer(l, &big_u), cmd_latch_new);
    assert_int_equal(apply(f), WIRE_STATE_BRAKE);
    assert_input_off(&f->in);
    assert_int_equal(step(f, 1u), WIRE_STATE_BRAKE);
    assert_int_equal(f->plant.err.cmd_rejected, 4u);

    assert_int_equal(cmd_latch_offer(l, &plain), cmd_latch_new);
    assert_int_equal(apply(f), 0u);
    assert_input_volts(&f->in, 0.25f);
    assert_int_equal(step(f, 1u), 0u);
    assert_int_equal(f->plant.err.cmd_rejected, 4u);
    assert_int_equal(cmd_latch_counts(l)->safe_periods, 0u);
    assert_int_equal(cmd_latch_counts(l)->safe_events, 0u);
}

/* Safe events: once per safe run, whatever its length (1, 2 and 50 periods here, N = 2), none for
 * the run before the first command nor for the one after _reset. */
static void test_safe_events_once_per_run(void **state)
{
    static const uint32_t run_len[] = {1u, 2u, 50u};
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 2u);
    (void)step(f, 1u); /* before any command: safe, no event */
    uint32_t seq = 0u, total = 1u;
    for (size_t r = 0; r < sizeof run_len / sizeof run_len[0]; ++r) {
        (void)offer(f, seq++, 1.0f);
        assert_int_equal(step(f, 1u), 0u);
        assert_int_equal(step(f, 1u), 0u); /* 1 period without: N = 2 not reached */
        for (uint32_t k = 0; k < run_len[r]; ++k) {
            assert_int_equal(step(f, 1u), SAFE_BITS);
        }
        total += run_len[r];
        assert_int_equal(cmd_latch_counts(l)->safe_events, r + 1u);
        assert_int_equal(cmd_latch_counts(l)->safe_periods, total);
    }
    cmd_latch_reset(l);
    assert_int_equal(step(f, 1u), SAFE_BITS);
    assert_int_equal(cmd_latch_counts(l)->safe_events, 0u);
    assert_int_equal(cmd_latch_counts(l)->safe_periods, 1u);
}

/* Lockstep: one period per NEW command. The sequence 0, 1, 1 (the controller re-sends: the
 * caller answers again, no step), 0 (late: ignored), 2, 2, 1, 3: 4 new -> 4 applies, 2 repeats
 * answered again, 2 stale ignored. apply always maps the newest command, never the values of a
 * repeated or stale one, and touches neither the watchdog nor its counters. */
/* One forged command with seq + 10^6 between genuine ones (realtime, one offer and one step per
 * period): the forgery is stale (a jump), the genuine stream is latched every period (no
 * period safe), and a forged ordered run interleaved with it counts as interleaved. */
static void test_forged_jump_and_second_stream(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 3u);
    for (uint32_t k = 0u; k < 50u; ++k) {
        if (k == 10u) {
            assert_int_equal(offer(f, 10u + 1000000u, 7999.0f), cmd_latch_stale);
        }
        if (k >= 20u && k < 30u) { /* a second master: its own ordered stream */
            assert_int_equal(offer(f, 500000u + k, 7999.0f), cmd_latch_stale);
        }
        assert_int_equal(offer(f, k, 1.0f), cmd_latch_new);
        (void)step(f, 1u);
        assert_false(cmd_latch_is_safe(l));
    }
    const cmd_latch_counts_t *c = cmd_latch_counts(l);
    assert_int_equal(c->jumps, 11u);
    assert_int_equal(c->stale, 11u);
    /* the second stream's offers 21..29 each follow the previous out-of-window one by 1 (20
     * follows the single forgery 10 + 10^6 by a step back): 9 */
    assert_int_equal(c->interleaved, 9u);
    assert_int_equal(c->safe_periods, 0u);
}

/* A restarted controller: the old one stops at seq 5000 (latched in period 0), the new one
 * starts at seq 0 after 200 quiet periods, one command per period. Its seq is behind: commands
 * 0, 1, 2 are stale, the 4th (CMD_LATCH_SYNC_N + 1) is adopted. */
static void test_restart_adopted(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 50u);
    assert_int_equal(offer(f, 5000u, 1.0f), cmd_latch_new);
    (void)step(f, 200u);
    for (uint32_t k = 0u; k < CMD_LATCH_SYNC_N; ++k) {
        assert_int_equal(offer(f, k, 2.0f), cmd_latch_stale);
        (void)step(f, 1u);
    }
    assert_int_equal(offer(f, CMD_LATCH_SYNC_N, 2.0f), cmd_latch_new);
    assert_int_equal(cmd_latch_answer_seq(l), CMD_LATCH_SYNC_N);
    assert_int_equal(offer(f, CMD_LATCH_SYNC_N + 1u, 2.0f), cmd_latch_new);
}

static void test_lockstep_semantics(void **state)
{
    static const struct {
        uint32_t seq;
        cmd_latch_offer_t want;
        float applied; /* the newest command's u after this offer */
    } seqs[] = {{0u, cmd_latch_new, 1.0f},      {1u, cmd_latch_new, 2.0f},
                {1u, cmd_latch_repeated, 2.0f}, {0u, cmd_latch_stale, 2.0f},
                {2u, cmd_latch_new, 3.0f},      {2u, cmd_latch_repeated, 3.0f},
                {1u, cmd_latch_stale, 3.0f},    {3u, cmd_latch_new, 4.0f}};
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 1u);
    for (size_t i = 0; i < sizeof seqs / sizeof seqs[0]; ++i) {
        /* u = seq + 1 on a new command, something else on repeats and stale ones */
        const float u = seqs[i].want == cmd_latch_new ? (float)seqs[i].seq + 1.0f : -9.0f;
        assert_int_equal(offer(f, seqs[i].seq, u), seqs[i].want);
        assert_int_equal(apply(f), 0u);
        assert_input_volts(&f->in, seqs[i].applied);
        assert_int_equal(cmd_latch_answer_seq(l), (uint32_t)seqs[i].applied - 1u);
    }
    const cmd_latch_counts_t *c = cmd_latch_counts(l);
    assert_int_equal(c->received, 8u);
    assert_int_equal(c->repeated, 2u);
    assert_int_equal(c->stale, 2u);
    assert_int_equal(c->safe_periods, 0u);
    assert_int_equal(c->safe_events, 0u);
    assert_int_equal(cmd_latch_is_safe(l), 0);
    assert_int_equal(cmd_latch_periods_without_new(l), 0u);
}

/* _reset forgets the command and the counters, keeps N (15: safe after exactly 15 again);
 * _init with N = 0 acts as N = 1. */
static void test_reset_and_init(void **state)
{
    fixture_t *f = *state;
    cmd_latch_t *l = &f->latch;
    cmd_latch_init(l, 15u);
    (void)offer(f, 100u, 1.0f);
    (void)offer(f, 100u, 1.0f);
    (void)step(f, 20u);
    cmd_latch_reset(l);
    assert_int_equal(cmd_latch_have_cmd(l), 0);
    assert_int_equal(cmd_latch_answer_seq(l), CMD_LATCH_NO_SEQ);
    const cmd_latch_counts_t *c = cmd_latch_counts(l);
    assert_true(c->received == 0u && c->repeated == 0u && c->stale == 0u && c->safe_periods == 0u &&
                c->safe_events == 0u);
    assert_int_equal(offer(f, 5u, 1.0f), cmd_latch_new); /* 5 < 100: new, the old one is gone */
    assert_int_equal(step(f, 14u), 0u);
    assert_int_equal(step(f, 14u), 0u);
    assert_int_equal(step(f, 1u), SAFE_BITS);

    cmd_latch_init(l, 0u);
    (void)offer(f, 0u, 1.0f);
    assert_int_equal(step(f, 1u), 0u);
    assert_int_equal(step(f, 1u), SAFE_BITS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_safe_before_any_command, setup, teardown),
        cmocka_unit_test_setup_teardown(test_safe_after_exactly_n, setup, teardown),
        cmocka_unit_test_setup_teardown(test_periods_elapsed, setup, teardown),
        cmocka_unit_test_setup_teardown(test_repeated_and_stale, setup, teardown),
        cmocka_unit_test_setup_teardown(test_seq_wraparound, setup, teardown),
        cmocka_unit_test_setup_teardown(test_brake_flag_and_rejected, setup, teardown),
        cmocka_unit_test_setup_teardown(test_safe_events_once_per_run, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lockstep_semantics, setup, teardown),
        cmocka_unit_test_setup_teardown(test_forged_jump_and_second_stream, setup, teardown),
        cmocka_unit_test_setup_teardown(test_restart_adopted, setup, teardown),
        cmocka_unit_test_setup_teardown(test_reset_and_init, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
