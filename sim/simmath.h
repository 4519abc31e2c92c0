/**
 * @file simmath.h
 * @brief The simulator's own small helpers (double precision, static
 *        inline, loop bounds 3, cannot fail) on top of seamctl/vec3.h and
 *        seamctl/frame.h (rotations, frames, pi, roll-pitch-yaw), which the
 *        core and the controller share.
 */
#ifndef SEAMCTL_SIM_SIMMATH_H
#define SEAMCTL_SIM_SIMMATH_H

#include <math.h>
#include "seamctl/core.h"
#include "seamctl/vec3.h"
#include "seamctl/frame.h"

#if SC_REAL_IS_FLOAT
#error "the simulator is built against the double-precision core (sc_real = double)"
#endif

/** View a non-const 3x3 matrix as const (C99 does not convert double (*)[3] implicitly). */
#define SM_C(m) ((const double(*)[3])(m))

/** Normalise a in place; returns the former length (a unchanged when 0). */
static inline double sv_normalize(double a[3])
{
    const double n = sc_v3_norm(a);
    if (n > 0.0) {
        a[0] /= n;
        a[1] /= n;
        a[2] /= n;
    }
    return n;
}

/**
 * Rotation vector (axis times angle, rad) of R, robust near 0 and pi.
 * Cost: ~60 flops, one acos/atan2.
 */
static inline void sm_log(const double r[3][3], double w[3])
{
    const double tr = r[0][0] + r[1][1] + r[2][2];
    double c = 0.5 * (tr - 1.0);
    double v[3] = {r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]};
    double s = 0.5 * sc_v3_norm(v), ang;
    if (c > 1.0) {
        c = 1.0;
    }
    if (c < -1.0) {
        c = -1.0;
    }
    ang = atan2(s, c);
    if (s > 1e-6) {
        const double k = ang / (2.0 * s);
        w[0] = k * v[0];
        w[1] = k * v[1];
        w[2] = k * v[2];
    } else if (c > 0.0) {
        w[0] = 0.5 * v[0];
        w[1] = 0.5 * v[1];
        w[2] = 0.5 * v[2];
    } else {
        /* near pi: axis from the largest diagonal of (R + I) / 2 */
        double a[3];
        int i = 0;
        if (r[1][1] > r[i][i]) {
            i = 1;
        }
        if (r[2][2] > r[i][i]) {
            i = 2;
        }
        a[0] = 0.5 * (r[0][i] + (i == 0 ? 1.0 : 0.0));
        a[1] = 0.5 * (r[1][i] + (i == 1 ? 1.0 : 0.0));
        a[2] = 0.5 * (r[2][i] + (i == 2 ? 1.0 : 0.0));
        (void)sv_normalize(a);
        if (sc_v3_dot(a, v) < 0.0) {
            a[0] = -a[0];
            a[1] = -a[1];
            a[2] = -a[2];
        }
        w[0] = ang * a[0];
        w[1] = ang * a[1];
        w[2] = ang * a[2];
    }
}

#endif /* SEAMCTL_SIM_SIMMATH_H */
