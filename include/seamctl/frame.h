/**
 * @file frame.h
 * @brief Rotation and frame helpers shared by the core, the controller and
 *        the simulator: static inline, precision-generic (sc_real), loops
 *        bounded by 3, no failure cases.
 *
 * Rotation matrices are row-major `r[row][col]`, their columns the rotated
 * frame's axes in the parent frame (as ::sc_frame). Roll-pitch-yaw angles
 * are fixed axes X, Y, Z: `R = Rz(yaw) Ry(pitch) Rx(roll)`. Every formula
 * is written once here, so every caller gets the same rounding. Outputs may
 * alias inputs unless a comment says otherwise. Cost: at most 27
 * multiplications and 18 additions (sc_frame_compose), or 6 trigonometric
 * calls (sc_rot_from_rpy).
 */
#ifndef SEAMCTL_FRAME_H
#define SEAMCTL_FRAME_H

#include <math.h>
#include "seamctl/core.h"
#include "seamctl/vec3.h"

/** out = R a */
static inline void sc_m3_mul_v(const sc_real r[3][3], const sc_real a[3], sc_real out[3])
{
    const sc_real x = r[0][0] * a[0] + r[0][1] * a[1] + r[0][2] * a[2];
    const sc_real y = r[1][0] * a[0] + r[1][1] * a[1] + r[1][2] * a[2];
    const sc_real z = r[2][0] * a[0] + r[2][1] * a[1] + r[2][2] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/** out = R^T a */
static inline void sc_m3_tmul_v(const sc_real r[3][3], const sc_real a[3], sc_real out[3])
{
    const sc_real x = r[0][0] * a[0] + r[1][0] * a[1] + r[2][0] * a[2];
    const sc_real y = r[0][1] * a[0] + r[1][1] * a[1] + r[2][1] * a[2];
    const sc_real z = r[0][2] * a[0] + r[1][2] * a[1] + r[2][2] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/** out = A B (out must alias neither A nor B). */
static inline void sc_m3_mul(const sc_real a[3][3], const sc_real b[3][3], sc_real out[3][3])
{
    unsigned i, j;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
}

/** out = R a, R = f->rot (a direction given in f, expressed in the parent). */
static inline void sc_frame_rot(const sc_frame *f, const sc_real a[3], sc_real out[3])
{
    sc_m3_mul_v(f->rot, a, out);
}

/** out = R^T a, R = f->rot (a direction given in the parent, expressed in f). */
static inline void sc_frame_rot_t(const sc_frame *f, const sc_real a[3], sc_real out[3])
{
    sc_m3_tmul_v(f->rot, a, out);
}

/** out = R p + o: a point given in frame f, expressed in the parent. */
static inline void sc_frame_point(const sc_frame *f, const sc_real p[3], sc_real out[3])
{
    sc_real r[3];
    sc_m3_mul_v(f->rot, p, r);
    out[0] = r[0] + f->origin[0];
    out[1] = r[1] + f->origin[1];
    out[2] = r[2] + f->origin[2];
}

/** out = a b: the pose of frame C in A, from B in A (`a`) and C in B (`b`). out may alias a or b. */
static inline void sc_frame_compose(const sc_frame *a, const sc_frame *b, sc_frame *out)
{
    sc_frame r;
    sc_m3_mul(a->rot, b->rot, r.rot);
    sc_frame_point(a, b->origin, r.origin);
    *out = r;
}

/** out = a^-1: rot^T and -rot^T origin (out must not alias a). */
static inline void sc_frame_inverse(const sc_frame *a, sc_frame *out)
{
    unsigned i, j;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            out->rot[i][j] = a->rot[j][i];
        }
    }
    sc_m3_tmul_v(a->rot, a->origin, out->origin);
    out->origin[0] = -out->origin[0];
    out->origin[1] = -out->origin[1];
    out->origin[2] = -out->origin[2];
}

/** Rotation from roll-pitch-yaw angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll). */
static inline void sc_rot_from_rpy(sc_real roll, sc_real pitch, sc_real yaw, sc_real r[3][3])
{
#if SC_REAL_IS_FLOAT
    const sc_real cr = cosf(roll), sr = sinf(roll), cp = cosf(pitch), sp = sinf(pitch);
    const sc_real cy = cosf(yaw), sy = sinf(yaw);
#else
    const sc_real cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
    const sc_real cy = cos(yaw), sy = sin(yaw);
#endif
    r[0][0] = cy * cp;
    r[0][1] = cy * sp * sr - sy * cr;
    r[0][2] = cy * sp * cr + sy * sr;
    r[1][0] = sy * cp;
    r[1][1] = sy * sp * sr + cy * cr;
    r[1][2] = sy * sp * cr - cy * sr;
    r[2][0] = -sp;
    r[2][1] = cp * sr;
    r[2][2] = cp * cr;
}

/** Frame from a position and roll-pitch-yaw angles in degrees (sc_rot_from_rpy()). */
static inline void sc_frame_from_pos_rpy_deg(const sc_real pos[3], const sc_real rpy_deg[3], sc_frame *f)
{
    const sc_real k = SC_PI / (sc_real)180;
    sc_rot_from_rpy(rpy_deg[0] * k, rpy_deg[1] * k, rpy_deg[2] * k, f->rot);
    sc_v3_copy(pos, f->origin);
}

/**
 * The unit screw of a line: `[dir; point x dir]`, a unit rotation about the
 * line through `point` with direction `dir` (a twist), or a unit force along
 * that line (a wrench). out must not alias point or dir.
 */
static inline void sc_screw_line(const sc_real point[3], const sc_real dir[3], sc_real out[6])
{
    sc_v3_copy(dir, out);
    sc_v3_cross(point, dir, out + 3);
}

#endif /* SEAMCTL_FRAME_H */
