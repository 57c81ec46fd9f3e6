/* White-box: the sine and cosine that the raised cosine and the arc sample with (sincos_f32, a
 * static of firmware/core/traj.c, included here), against double sin and cos of the same float
 * argument. Domain |x| <= 4 pi (beyond it, and for NaN, sinf and cosf are used: checked too). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>

#include "firmware/core/traj.c"

/* Bound 2 FLT_EPSILON (2.4e-7) absolute: the reduction r = x - n pi/2 is within ~1e-12 of exact
 * (n PIO2_HI exact, the tail's product rounded once), the polynomials' truncation is below 2e-9,
 * and their float Horner evaluation (|z| <= 0.62) rounds about six times on partial results of
 * magnitude <= 1, most of it scaled down by z: within ~1.5 FLT_EPSILON with the last addition's
 * half ulp. Checked on 2^22 + 1 evenly spaced floats in [-4 pi, 4 pi] and at the quadrant edges
 * k pi/4 and their float neighbours. */
static void test_sincos_against_double(void **state)
{
    (void)state;
    const double lim = 4.0 * M_PI;
    double worst = 0.0;
    const int n = 1 << 22;
    for (int i = 0; i <= n; i++) {
        const float x = (float)(-lim + 2.0 * lim * i / n);
        float s;
        float c;
        sincos_f32(x, &s, &c);
        worst = fmax(worst,
                     fmax(fabs((double)s - sin((double)x)), fabs((double)c - cos((double)x))));
    }
    for (int k = -16; k <= 16; k++) {
        const float e = (float)(k * M_PI / 4.0);
        const float xs[3] = {nextafterf(e, -INFINITY), e, nextafterf(e, INFINITY)};
        for (int j = 0; j < 3; j++) {
            float s;
            float c;
            sincos_f32(xs[j], &s, &c);
            worst = fmax(worst, fmax(fabs((double)s - sin((double)xs[j])),
                                     fabs((double)c - cos((double)xs[j]))));
        }
    }
    print_message("sincos_f32: max abs error = %.3g (FLT_EPSILON %.3g)\n", worst,
                  (double)FLT_EPSILON);
    assert_true(worst <= 2.0 * (double)FLT_EPSILON);
}

/* Outside the domain: sinf and cosf's own values (bit for bit); NaN gives NaN. */
static void test_sincos_outside(void **state)
{
    (void)state;
    float s;
    float c;
    sincos_f32(100.0f, &s, &c);
    assert_true(fabsf(s - sinf(100.0f)) <= 0.0f && fabsf(c - cosf(100.0f)) <= 0.0f);
    sincos_f32(NAN, &s, &c);
    assert_true(isnan(s) && isnan(c));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sincos_against_double),
        cmocka_unit_test(test_sincos_outside),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
