/*
 * Small helpers of the controller (private to src/ctrl/), on top of the
 * shared 3-vector and frame helpers of seamctl/vec3.h and seamctl/frame.h:
 * 6-vectors, finite checks, normalising, clamping, and the exact rounding
 * of values the caller bounds.
 * All are static inline, bounded by 3 or 6, and cannot fail.
 * Precision-generic: sc_real is double, or float with -DSC_REAL_FLOAT.
 */
#ifndef SEAMCTL_CTRL_MATH_H
#define SEAMCTL_CTRL_MATH_H

#include <math.h>
#include "seamctl/core.h"
#include "seamctl/vec3.h"
#include "seamctl/frame.h"

#if SC_REAL_IS_FLOAT
#define CM_SQRT(x) sqrtf(x)
#define CM_FABS(x) fabsf(x)
#define CM_COS(x) cosf(x)
#else
#define CM_SQRT(x) sqrt(x)
#define CM_FABS(x) fabs(x)
#define CM_COS(x) cos(x)
#endif

#define CM_ZERO ((sc_real)0)
#define CM_ONE ((sc_real)1)

static inline void cm_copy6(const sc_real a[6], sc_real out[6])
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        out[i] = a[i];
    }
}

static inline void cm_zero(sc_real *a, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        a[i] = CM_ZERO;
    }
}

static inline int cm_finite(const sc_real *a, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(a[i])) {
            return 0;
        }
    }
    return 1;
}

/* Normalise in place; returns the length before (0 leaves a unchanged). */
static inline sc_real cm_normalise3(sc_real a[3])
{
    const sc_real n = sc_v3_norm(a);
    if (n > CM_ZERO && isfinite(n)) {
        a[0] /= n;
        a[1] /= n;
        a[2] /= n;
    }
    return n;
}

/* round(x) (half away from zero) for |x| < 2^31, which the caller bounds:
 * the conversion to int32_t truncates exactly, x - t is exact (Sterbenz),
 * and the half is decided on it, so the result is round()'s for every such
 * x, also just below a half, where floor(x + 0.5) is off by one. Replaces
 * libm's round()/roundf() in the cycle (a call, and 76 B of newlib). */
static inline sc_real cm_round_bounded(sc_real x)
{
    const sc_real t = (sc_real)(int32_t)x;
    const sc_real d = x - t;
    if (d >= (sc_real)0.5) {
        return t + CM_ONE;
    }
    return d <= (sc_real)-0.5 ? t - CM_ONE : t;
}

/* floor(x) for 0 <= x < 2^31 (truncation is floor there) */
static inline sc_real cm_floor_bounded(sc_real x)
{
    return (sc_real)(int32_t)x;
}

/* lo <= x <= hi, false for NaN */
static inline int cm_in_range(sc_real x, sc_real lo, sc_real hi)
{
    return x >= lo && x <= hi;
}

/* The smaller of a and b (b when either is NaN and a is not smaller). */
static inline sc_real cm_min(sc_real a, sc_real b)
{
    return (a < b) ? a : b;
}

/* The larger of a and b (b when either is NaN and a is not larger). */
static inline sc_real cm_max(sc_real a, sc_real b)
{
    return (a > b) ? a : b;
}

static inline sc_real cm_clamp(sc_real x, sc_real lo, sc_real hi)
{
    if (!(x >= lo)) {
        return (x < lo) ? lo : CM_ZERO; /* NaN -> 0 */
    }
    return (x > hi) ? hi : x;
}

#endif /* SEAMCTL_CTRL_MATH_H */
