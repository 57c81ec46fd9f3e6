/* The fault injector's draw at its extreme (msgs/link/link_inject.h): a kind of probability 0
 * never fires, even for the draw r = 0 (the one draw at which "r below the cumulative
 * probability" and "r at or below it" differ for a zero-probability kind). The mutation campaign
 * (docs/mutants.md) found this unchecked: with ordinary seeds r = 0 has probability 2^-53. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "msgs/link/link_inject.h"

static unsigned emitted;

static int emit(void *ctx, const link_inject_unit_t *unit)
{
    (void)ctx;
    (void)unit;
    emitted++;
    return 0;
}

/* splitmix64 (the injector's generator, seeded with its state directly): the state advances by
 * 0x9E3779B97F4A7C15 and the output is the finalizer of the new state; the finalizer maps 0 to
 * 0 (xor-shifts and products of 0), so the seed -0x9E3779B97F4A7C15 (mod 2^64) makes the first
 * output 0 and the first uniform draw exactly 0.0. With p(corrupt) = 0 and p(drop) = 0.2 that draw
 * must pick drop (0 < 0.2) and never corrupt (probability 0): the message is dropped (nothing
 * emitted), one drop counted, no corrupt. Exact counts. */
static void test_zero_probability_never_fires(void **state)
{
    (void)state;
    double p[LINK_INJ_KINDS];
    memset(p, 0, sizeof p);
    p[link_inj_drop] = 0.2;
    link_inject_t inj;
    link_inject_init(&inj, p, UINT64_C(0) - UINT64_C(0x9E3779B97F4A7C15), 0u);
    inj.may_inject = 1;
    link_inject_unit_t u;
    memset(&u, 0, sizeof u);
    u.len = 8u;
    emitted = 0u;
    link_inject_begin(&inj, 1u);
    assert_int_equal(link_inject_put(&inj, &u, emit, NULL), 0);
    assert_int_equal(link_inject_end(&inj, emit, NULL), 0);
    assert_true(inj.count[link_inj_corrupt] == 0u);
    assert_true(inj.count[link_inj_drop] == 1u);
    assert_int_equal(emitted, 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_zero_probability_never_fires),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
