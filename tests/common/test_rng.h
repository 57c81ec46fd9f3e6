/*
 * tests/common/test_rng.h - the fixed-seed pseudo-random generators of the tests and campaigns,
 * so that every run draws the same numbers (a failure is reproducible) and each generator is
 * written once. Header only (static inline): include it after <stdint.h>.
 *
 *   splitmix64 (Steele, Lea, Flood 2014; the seeding generator of xoshiro): test_rng_t, any
 *     seed, including 0. Used by tests/core/test_fixq.c, test_pid.c and tools/faults/.
 *   xorshift64 (Marsaglia 2003, shifts 13, 7, 17): a bare uint64_t state that must not be 0.
 *     Used by tests/sim/test_arm2_plant.c, test_sim_fastpath.c, test_sincos_tab.c.
 *
 * Not for the plant's sensor noise (host_sim/sensors.h has its own xoshiro256**, checked against
 * robot-bench xoshiro-ref): these only choose test inputs. Cost: a few integer operations per draw.
 */
#ifndef TESTS_COMMON_TEST_RNG_H
#define TESTS_COMMON_TEST_RNG_H

#include <stdint.h>

typedef struct {
    uint64_t s; /* the whole state: set it to seed (any value) */
} test_rng_t;

/* Next 64 uniformly distributed bits (splitmix64). */
static inline uint64_t test_rng_next(test_rng_t *r)
{
    uint64_t z = (r->s += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* Uniform in [0, 1): the top 53 bits, exact multiples of 2^-53. */
static inline double test_rng_unit(test_rng_t *r)
{
    return (double)(test_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

/* Uniform in [-1, 1): the top 53 bits, exact multiples of 2^-52. */
static inline double test_rng_sym(test_rng_t *r)
{
    return (double)(test_rng_next(r) >> 11) / 4503599627370496.0 - 1.0;
}

/* In [0, n), n >= 1 (modulo: a bias below n / 2^64, irrelevant for the n of a test). */
static inline uint32_t test_rng_below(test_rng_t *r, uint32_t n)
{
    return (uint32_t)(test_rng_next(r) % (uint64_t)n);
}

/* xorshift64: advances *s (non-zero) and returns the new state. */
static inline uint64_t test_xs64_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* xorshift64, uniform in [0, 1): the top 53 bits of the new state, multiples of 2^-53. */
static inline double test_xs64_unit(uint64_t *s)
{
    return (double)(test_xs64_next(s) >> 11) * 0x1.0p-53;
}

#endif /* TESTS_COMMON_TEST_RNG_H */
