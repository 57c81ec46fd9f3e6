/*
 * tests/common/traj_check.h - independent references for the trajectory tests
 * (tests/core/test_traj_laws.c, test_traj_paths.c): a dense linear solve in double, and the
 * numerical continuity check at a knot. Header only (static inline); include it after <cmocka.h>
 * and <math.h>.
 */
#ifndef TESTS_COMMON_TRAJ_CHECK_H
#define TESTS_COMMON_TRAJ_CHECK_H

#include <float.h>
#include <math.h>

#define TRAJ_CHECK_MAX_N 48

static inline void traj_check_near(double got, double want, double bound, const char *what)
{
    if (!(fabs(got - want) <= bound)) {
        fail_msg("%s: got %.9g want %.9g (|diff| %.3g > bound %.3g)", what, got, want,
                 fabs(got - want), bound);
    }
}

/* Solves A x = b (n x n, row-major a[i * n + j], overwritten; b overwritten by x) by Gaussian
 * elimination with partial pivoting in double: an algorithm unlike the generators' closed forms
 * and Thomas elimination. Fails the test on a singular matrix (pivot < 1e-12 of the largest
 * entry). */
static inline void traj_check_solve(int n, double *a, double *b)
{
    double big = 0.0;
    assert_true(n > 0 && n <= TRAJ_CHECK_MAX_N);
    for (int i = 0; i < n * n; i++) {
        big = fmax(big, fabs(a[i]));
    }
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++) {
            if (fabs(a[r * n + c]) > fabs(a[p * n + c])) {
                p = r;
            }
        }
        if (!(fabs(a[p * n + c]) > 1e-12 * big)) {
            fail_msg("traj_check_solve: singular at column %d", c);
        }
        for (int j = 0; j < n; j++) {
            const double t = a[c * n + j];
            a[c * n + j] = a[p * n + j];
            a[p * n + j] = t;
        }
        const double tb = b[c];
        b[c] = b[p];
        b[p] = tb;
        for (int r = c + 1; r < n; r++) {
            const double f = a[r * n + c] / a[c * n + c];
            for (int j = c; j < n; j++) {
                a[r * n + j] -= f * a[c * n + j];
            }
            b[r] -= f * b[c];
        }
    }
    for (int r = n - 1; r >= 0; r--) {
        double s = b[r];
        for (int j = r + 1; j < n; j++) {
            s -= a[r * n + j] * b[j];
        }
        b[r] = s / a[r * n + r];
    }
}

/* One coordinate of a generator sampled at a float time: out = {q, qd, qdd}. */
typedef void (*traj_check_fn)(const void *ctx, float t_s, double out[3]);

/* Continuity at t_k of q (order 0), of q and qd (order 1), or of q, qd and qdd (order 2), from
 * one-sided finite differences (the generator's own formulas are not used):
 *   D- = (x(t_k) - x(t_k - h)) / h,  D+ = (x(t_k + h) - x(t_k)) / h,  x = q then qd.
 * If x is twice differentiable on each side of t_k with |x''| <= m_next there, Taylor's theorem
 * with remainder gives |D+- - x'(t_k+-)| <= h m_next / 2; each sample's float rounding is at most
 * e (absolute), which adds 2 e / h. So, with the bound b = h m_next / 2 + 2 e / h,
 *   |D- - xd(t_k)| <= b and |D+ - xd(t_k)| <= b
 * hold when x is continuous at t_k, its derivative xd is continuous there, and the generator's xd
 * is the derivative of its x; a jump J of x or of xd breaks them once J > 2 b (J / h or J itself).
 * h = 2 sqrt(e / m_next) minimizes b (b = 2 sqrt(e m_next)). m[1] bounds |qdd| (for the check of
 * qd against q), m[2] |qddd| (for qdd against qd), e[0] and e[1] the rounding of q and qd. The
 * actual float times t_k +- h are used in the differences. Returns the largest |D - xd| / b over
 * the checks (<= 1: continuous within the bound); order 0 checks |q(t_k +- h) - q(t_k)| <= h m[0]
 * + 2 e[0] with h = 1e-4 (m[0] bounds |qd|). */
static inline double traj_check_knot(traj_check_fn f, const void *ctx, float t_k, int order,
                                     const double m[3], const double e[2])
{
    double worst = 0.0;
    double x0[3];
    f(ctx, t_k, x0);
    if (order == 0) {
        const float tl = t_k - 1e-4f;
        const float tr = t_k + 1e-4f;
        double xl[3];
        double xr[3];
        f(ctx, tl, xl);
        f(ctx, tr, xr);
        worst = fmax(fabs(x0[0] - xl[0]) / ((double)(t_k - tl) * m[0] + 2.0 * e[0]),
                     fabs(xr[0] - x0[0]) / ((double)(tr - t_k) * m[0] + 2.0 * e[0]));
        return worst;
    }
    for (int d = 0; d < order; d++) {
        const double mn = m[d + 1];
        const double h = 2.0 * sqrt(e[d] / mn);
        const float tl = (float)((double)t_k - h);
        const float tr = (float)((double)t_k + h);
        const double hl = (double)t_k - (double)tl; /* exact: two floats within a factor 2 */
        const double hr = (double)tr - (double)t_k;
        double xl[3];
        double xr[3];
        f(ctx, tl, xl);
        f(ctx, tr, xr);
        const double bl = hl * mn / 2.0 + 2.0 * e[d] / hl;
        const double br = hr * mn / 2.0 + 2.0 * e[d] / hr;
        const double dl = (x0[d] - xl[d]) / hl;
        const double dr = (xr[d] - x0[d]) / hr;
        worst = fmax(worst, fmax(fabs(dl - x0[d + 1]) / bl, fabs(dr - x0[d + 1]) / br));
    }
    return worst;
}

#endif /* TESTS_COMMON_TRAJ_CHECK_H */
