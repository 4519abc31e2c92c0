/*
 * Small helpers of the controller (private to src/ctrl/), on top of the
 * shared 3-vector helpers of seamctl/vec3.h: 6-vectors, frames, clamping.
 * All are static inline, bounded by 3 or 6, and cannot fail.
 * Precision-generic: sc_real is double, or float with -DSC_REAL_FLOAT.
 */
#ifndef SEAMCTL_CTRL_MATH_H
#define SEAMCTL_CTRL_MATH_H

#include <math.h>
#include "seamctl/core.h"
#include "seamctl/vec3.h"

#if SC_REAL_IS_FLOAT
#define CM_SQRT(x) sqrtf(x)
#define CM_FABS(x) fabsf(x)
#define CM_COS(x) cosf(x)
#define CM_ROUND(x) roundf(x)
#define CM_FLOOR(x) floorf(x)
#else
#define CM_SQRT(x) sqrt(x)
#define CM_FABS(x) fabs(x)
#define CM_COS(x) cos(x)
#define CM_ROUND(x) round(x)
#define CM_FLOOR(x) floor(x)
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

/* out = R a */
static inline void cm_rot(const sc_frame *f, const sc_real a[3], sc_real out[3])
{
    const sc_real x = f->rot[0][0] * a[0] + f->rot[0][1] * a[1] + f->rot[0][2] * a[2];
    const sc_real y = f->rot[1][0] * a[0] + f->rot[1][1] * a[1] + f->rot[1][2] * a[2];
    const sc_real z = f->rot[2][0] * a[0] + f->rot[2][1] * a[1] + f->rot[2][2] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* out = R^T a */
static inline void cm_rot_t(const sc_frame *f, const sc_real a[3], sc_real out[3])
{
    const sc_real x = f->rot[0][0] * a[0] + f->rot[1][0] * a[1] + f->rot[2][0] * a[2];
    const sc_real y = f->rot[0][1] * a[0] + f->rot[1][1] * a[1] + f->rot[2][1] * a[2];
    const sc_real z = f->rot[0][2] * a[0] + f->rot[1][2] * a[1] + f->rot[2][2] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* point in frame f -> parent: R p + o */
static inline void cm_point_to_parent(const sc_frame *f, const sc_real p[3], sc_real out[3])
{
    sc_real r[3];
    cm_rot(f, p, r);
    out[0] = r[0] + f->origin[0];
    out[1] = r[1] + f->origin[1];
    out[2] = r[2] + f->origin[2];
}

/* out = a * b (pose of frame C in A, from B in A and C in B) */
static inline void cm_compose(const sc_frame *a, const sc_frame *b, sc_frame *out)
{
    sc_frame r;
    unsigned i, j;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            r.rot[i][j] = a->rot[i][0] * b->rot[0][j] + a->rot[i][1] * b->rot[1][j] + a->rot[i][2] * b->rot[2][j];
        }
    }
    cm_point_to_parent(a, b->origin, r.origin);
    *out = r;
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

static inline sc_real cm_clamp(sc_real x, sc_real lo, sc_real hi)
{
    if (!(x >= lo)) {
        return (x < lo) ? lo : CM_ZERO; /* NaN -> 0 */
    }
    return (x > hi) ? hi : x;
}

/* Unit rotation about the line through p with unit direction u: [u; p x u]. */
static inline void cm_line_twist(const sc_real p[3], const sc_real u[3], sc_real out[6])
{
    out[0] = u[0];
    out[1] = u[1];
    out[2] = u[2];
    sc_v3_cross(p, u, out + 3);
}

#endif /* SEAMCTL_CTRL_MATH_H */
