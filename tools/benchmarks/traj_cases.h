/*
 * tools/benchmarks/traj_cases.h - the trajectory generators whose one sample (_eval) robot-bench
 * bench counts (the trajstep rows), shared by tools/benchmarks/bench_traj.c (x86-64, callgrind)
 * and tools/pil/bench_traj.c (Cortex-M4F and M3 in QEMU -icount), so both count the same calls.
 * Header only; the including file defines the two measurement macros it expands.
 *
 * Each generator is measured twice:
 *   sweep  its manual data, TRAJ_CASES_CALLS times evenly over its motion (the mean sample);
 *   worst  the costliest sample: the largest configuration (TRAJ_MAX_VIA points for the
 *          multi-point laws, whose eval searches the segments linearly) at a time in its last
 *          segment, or for the O(1) laws a time in the branch with the most work (a trapezoid's
 *          deceleration, an interior time of a polynomial or of the raised cosine).
 * The data: 4.1 quintic 1 -> 4 in 2 s; 8.11 trapezoid 0 -> pi in 2 s at 3 pi / 4 rad/s; 4.6 blends
 * q = 0, 2, 3 at t = 0, 2, 4, blends 0.2 s; 4.2 cosine 0 -> 3 in 2 s; 4.3 and 4.5 the same points
 * as 4.6 (virtual points at 1 and 3 s); 4.7 segment [1.5 0 0] -> [0.5 1 0] m in 2 s at 1 m/s; 4.8
 * the manual's half circle. The largest configuration: 8 points q = k mod 3 at t = k s.
 */
#ifndef TOOLS_BENCHMARKS_TRAJ_CASES_H
#define TOOLS_BENCHMARKS_TRAJ_CASES_H

#include "firmware/core/traj.h"

#define TRAJ_CASES_CALLS 200u

typedef struct {
    traj_quintic_f32_t quintic;
    traj_trap_f32_t trapezoid;
    traj_lspb_f32_t lspb, lspb_max;
    traj_cosine_f32_t cosine;
    traj_via_f32_t via, via_max;
    traj_spline_f32_t spline, spline_max;
    traj_line_f32_t line;
    traj_arc_f32_t arc;
} traj_cases_t;

/* 0 when every generator initialized, else 1. */
static inline int traj_cases_init(traj_cases_t *c)
{
    static const float t3[3] = {0.0f, 2.0f, 4.0f};
    static const float q3[3] = {0.0f, 2.0f, 3.0f};
    static const float bl[TRAJ_MAX_VIA] = {0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.2f};
    static const float tm[TRAJ_MAX_VIA] = {0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f};
    static const float qm[TRAJ_MAX_VIA] = {0.0f, 1.0f, 2.0f, 0.0f, 1.0f, 2.0f, 0.0f, 1.0f};
    static const float p_i[3] = {1.5f, 0.0f, 0.0f};
    static const float p_f[3] = {0.5f, 1.0f, 0.0f};
    static const float ctr[3] = {0.0f, 0.0f, 1.0f};
    static const float xu[3] = {0.0f, 1.0f, 0.0f};
    static const float yu[3] = {0.0f, 0.0f, -1.0f};
    const traj_point_f32_t s41 = {1.0f, 0.0f, 0.0f};
    const traj_point_f32_t e41 = {4.0f, 0.0f, 0.0f};
    const traj_points_t p3 = {3u, t3, q3, 0.0f, 0.0f, 0.0f, 0.0f};
    const traj_points_t pm = {TRAJ_MAX_VIA, tm, qm, 0.0f, 0.0f, 0.0f, 0.0f};
    int bad = 0;
    bad |= traj_quintic_f32_init(&c->quintic, s41, e41, 2.0f) != traj_status_ok;
    bad |= traj_trap_f32_init_vel(&c->trapezoid, 0.0f, 3.14159265f, 2.0f, 2.35619449f) !=
           traj_status_ok;
    bad |= traj_lspb_f32_init(&c->lspb, 3u, t3, q3, bl, 0.0f, 0.0f) != traj_status_ok;
    bad |= traj_lspb_f32_init(&c->lspb_max, TRAJ_MAX_VIA, tm, qm, bl, 0.0f, 0.0f) != traj_status_ok;
    bad |= traj_cosine_f32_init(&c->cosine, 0.0f, 3.0f, 2.0f) != traj_status_ok;
    bad |= traj_via_f32_init(&c->via, &p3, traj_via_mean) != traj_status_ok;
    bad |= traj_via_f32_init(&c->via_max, &pm, traj_via_mean) != traj_status_ok;
    bad |= traj_spline_f32_init(&c->spline, &p3, 1.0f, 3.0f) != traj_status_ok;
    bad |= traj_spline_f32_init(&c->spline_max, &pm, 0.5f, 6.5f) != traj_status_ok;
    bad |= traj_line_f32_init(&c->line, p_i, p_f, 2.0f, 1.0f) != traj_status_ok;
    bad |= traj_arc_f32_init(&c->arc, ctr, xu, yu, 0.5f, 3.14159265f, 2.0f, 1.0f) != traj_status_ok;
    return bad;
}

/* The sweep's times: n evenly spaced over [t0, t1] (cell midpoints). */
static inline void traj_cases_times(float t0, float t1, float *t, unsigned n)
{
    for (unsigned k = 0u; k < n; k++) {
        t[k] = t0 + (t1 - t0) * ((float)k + 0.5f) / (float)n;
    }
}

/* The generators: X1 for the joint laws (eval returns traj_point_f32_t), XC for the Cartesian
 * ones (eval writes a traj_cart_f32_t): NAME, the sweep's generator and interval, the worst
 * case's generator and time. C is the traj_cases_t *. */
#define TRAJ_CASES(X1, XC, C)                                                                      \
    X1(quintic, traj_quintic_f32_eval, &(C)->quintic, 0.0f, 2.0f, &(C)->quintic, 1.3f)            \
    X1(trapezoid, traj_trap_f32_eval, &(C)->trapezoid, 0.0f, 2.0f, &(C)->trapezoid, 1.7f)         \
    X1(lspb, traj_lspb_f32_eval, &(C)->lspb, -0.1f, 4.1f, &(C)->lspb_max, 6.95f)                 \
    X1(cosine, traj_cosine_f32_eval, &(C)->cosine, 0.0f, 2.0f, &(C)->cosine, 0.7f)                \
    X1(via, traj_via_f32_eval, &(C)->via, 0.0f, 4.0f, &(C)->via_max, 6.5f)                       \
    X1(spline, traj_spline_f32_eval, &(C)->spline, 0.0f, 4.0f, &(C)->spline_max, 6.8f)           \
    XC(line, traj_line_f32_eval, &(C)->line, 0.0f, 2.0f, &(C)->line, 1.8f)                        \
    XC(arc, traj_arc_f32_eval, &(C)->arc, 0.0f, 2.0f, &(C)->arc, 1.8f)

#endif /* TOOLS_BENCHMARKS_TRAJ_CASES_H */
