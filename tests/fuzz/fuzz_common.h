/*
 * tests/fuzz/fuzz_common.h - shared helpers of the libFuzzer targets in tests/fuzz/.
 *
 * Each target is one file tests/fuzz/fuzz_<name>.c defining LLVMFuzzerTestOneInput; tools/fuzz.sh
 * builds it with clang -fsanitize=fuzzer,address,undefined and runs it (`make fuzz`).
 * A target states its invariants with FUZZ_CHECK: a violated invariant prints one line naming it
 * and aborts, which libFuzzer reports as a crash and saves the input (so "no crash" is the weakest
 * thing a target checks, not the only one).
 *
 * The input is consumed through fuzz_in_t, which returns zeros once the bytes run out, so every
 * input length is valid and short inputs mean "the rest is zero".
 */
#ifndef TESTS_FUZZ_FUZZ_COMMON_H
#define TESTS_FUZZ_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* libFuzzer's entry point (declared here so the strict -Wmissing-prototypes set is met). */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_CHECK(cond, what)                                                                  \
    do {                                                                                        \
        if (!(cond)) {                                                                          \
            fprintf(stderr, "%s:%d: invariant violated: %s (%s)\n", __FILE__, __LINE__, (what), \
                    #cond);                                                                     \
            abort();                                                                            \
        }                                                                                       \
    } while (0)

typedef struct {
    const uint8_t *p;
    size_t n;
} fuzz_in_t;

static inline uint8_t fuzz_u8(fuzz_in_t *in)
{
    uint8_t v = 0u;
    if (in->n > 0u) {
        v = in->p[0];
        in->p++;
        in->n--;
    }
    return v;
}

static inline uint16_t fuzz_u16(fuzz_in_t *in)
{
    uint16_t lo = fuzz_u8(in);
    return (uint16_t)(lo | (uint16_t)((unsigned)fuzz_u8(in) << 8));
}

static inline uint32_t fuzz_u32(fuzz_in_t *in)
{
    uint32_t lo = fuzz_u16(in);
    return lo | ((uint32_t)fuzz_u16(in) << 16);
}

static inline uint64_t fuzz_u64(fuzz_in_t *in)
{
    uint64_t lo = fuzz_u32(in);
    return lo | ((uint64_t)fuzz_u32(in) << 32);
}

/* The CAN signal u of a raw int24 as the DBC defines it (raw x 0.001), rounded once to the
 * nearest float: strtof of the decimal text, C's correctly rounded conversion, independent of
 * the codec's arithmetic (msgs/can_codec.h can_codec_raw_to_u). */
static inline float fuzz_dec_u(int32_t raw)
{
    char text[32];
    const long mag = raw < 0 ? -(long)raw : (long)raw;
    (void)snprintf(text, sizeof text, "%s%ld.%03ld", raw < 0 ? "-" : "", mag / 1000L, mag % 1000L);
    return strtof(text, NULL);
}

/* Test hook of tests/integration/test_fuzz_short.sh: a target built with -DFUZZ_SELFTEST_CRASH
 * aborts on any input starting with "CRSH", so the script can check that a crash fails the run. */
#ifdef FUZZ_SELFTEST_CRASH
#define FUZZ_SELFTEST(data, size)                                                           \
    do {                                                                                    \
        if ((size) >= 4u && (data)[0] == 'C' && (data)[1] == 'R' && (data)[2] == 'S' &&     \
            (data)[3] == 'H') {                                                             \
            fprintf(stderr, "FUZZ_SELFTEST_CRASH: deliberate abort on a CRSH input\n");     \
            abort();                                                                        \
        }                                                                                   \
    } while (0)
#else
#define FUZZ_SELFTEST(data, size) ((void)(data), (void)(size))
#endif

#endif /* TESTS_FUZZ_FUZZ_COMMON_H */
