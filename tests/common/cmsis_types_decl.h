/*
 * tests/common/cmsis_types_decl.h - the public scalar types and limit macros of ARM CMSIS-DSP,
 * declared here as CMSIS-DSP's arm_math_types.h documents them (written for this test, not taken
 * from CMSIS): what a translation unit that includes CMSIS-DSP next to firmware/core/fixq.h sees.
 * Used by tests/core/test_fixq_cmsis_names.c (host build and the Cortex-M4F cross-compile of
 * make firmware-size).
 *
 * The typedefs (CMSIS-DSP's "fractional" and floating-point types):
 *   q7_t int8_t (Q1.7), q15_t int16_t (Q1.15), q31_t int32_t (Q1.31), q63_t int64_t (Q1.63),
 *   float32_t float, float64_t double.
 * The limit macros (CMSIS-DSP 1.10 and later, same header): Q31_MAX, Q15_MAX, Q7_MAX, Q31_MIN,
 * Q15_MIN, Q7_MIN, with CMSIS's replacement lists (hexadecimal constants cast to the type; the
 * MIN casts are implementation-defined conversions of 2^31, 2^15, 2^7, which GCC, Clang and
 * Arm's compilers define as modulo 2^N). A macro defined twice with different replacement lists
 * is a constraint violation in C99, so fixq.h must not define these names either.
 */
#ifndef TESTS_COMMON_CMSIS_TYPES_DECL_H
#define TESTS_COMMON_CMSIS_TYPES_DECL_H

#include <stdint.h>

typedef int8_t q7_t;
typedef int16_t q15_t;
typedef int32_t q31_t;
typedef int64_t q63_t;
typedef float float32_t;
typedef double float64_t;

#define Q31_MAX ((q31_t)(0x7FFFFFFFL))
#define Q15_MAX ((q15_t)(0x7FFF))
#define Q7_MAX ((q7_t)(0x7F))
#define Q31_MIN ((q31_t)(0x80000000L))
#define Q15_MIN ((q15_t)(0x8000))
#define Q7_MIN ((q7_t)(0x80))

#endif /* TESTS_COMMON_CMSIS_TYPES_DECL_H */
