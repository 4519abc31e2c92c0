/*
 * Internal helpers of the core (not part of the public API): precision-
 * generic math wrappers, finite and range checks, and the declarations of
 * the core's private routines (util.c, two_point.c, seam.c, screw.c...).
 * The inline helpers are loop-free or bounded by 3 and cannot fail; the
 * 3-vector and frame helpers are seamctl/vec3.h's and seamctl/frame.h's.
 */
#ifndef SEAMCTL_INTERNAL_H
#define SEAMCTL_INTERNAL_H

#include <math.h>
#include <string.h>
#include "seamctl/core.h"
#include "seamctl/vec3.h"
#include "seamctl/frame.h"
#include "seamctl/two_point.h"

#if SC_REAL_IS_FLOAT
#define SC_SQRT(x) sqrtf(x)
#define SC_FABS(x) fabsf(x)
#define SC_ATAN2(y, x) sc_atan2((y), (x))
#else
#define SC_SQRT(x) sqrt(x)
#define SC_FABS(x) fabs(x)
#define SC_ATAN2(y, x) sc_atan2((y), (x))
#endif
#define SC_ISFINITE(x) isfinite(x)

/* Clear a model to all-zero bits: 0 for integers and +0.0 for sc_real
 * (IEEE 754 on every target seamctl builds for; tests/unit/test_general.c
 * checks it). For the large models (sc_two_point, sc_three_point,
 * sc_general): a copy of a `static const` zero object costs its own size in
 * flash (2.4 kB of the firmware for the three) and is a memcpy call anyway.
 * Small structs (frames, seams) keep the copy, which the compiler inlines
 * as a few stores: a memset call would cost more per cycle. */
#define SC_CLEAR(p) memset((p), 0, sizeof *(p))

#define SC_ZERO ((sc_real)0)
#define SC_ONE ((sc_real)1)

/* Non-zero when all three components are finite. */
static inline int v3_finite(const sc_real a[3])
{
    return SC_ISFINITE(a[0]) && SC_ISFINITE(a[1]) && SC_ISFINITE(a[2]);
}

/* |coordinates| <= SC_MAX_COORD_M (false for NaN) */
static inline int sc_point_in_range(const sc_real p[3])
{
    return SC_FABS(p[0]) <= SC_MAX_COORD_M && SC_FABS(p[1]) <= SC_MAX_COORD_M &&
           SC_FABS(p[2]) <= SC_MAX_COORD_M;
}

/* Set the columns of a rotation matrix. */
static inline void m3_set_columns(sc_real r[3][3], const sc_real x[3], const sc_real y[3], const sc_real z[3])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        r[i][0] = x[i];
        r[i][1] = y[i];
        r[i][2] = z[i];
    }
}

/* Thin QR of the 6 x 2 matrix [a[0] a[1]] with column pivoting, by
 * Gram-Schmidt with one re-orthogonalisation (orthogonal to rounding, as a
 * Householder Q): a[p0] = r00 q[0], a[1 - p0] = r01 q[0] + r11 q[1], p0
 * the column of larger norm (the first on a tie), r00 >= r11 >= 0. `rank`
 * is sc_qr_factor()'s decision for the same matrix: 0 if r00 is 0 or not
 * finite, 1 if !(r11 > SC_TOL_RANK r00), else 2 (q[1] is then set).
 * Cost: ~90 flops, 2 square roots, 2 divisions; cannot fail. */
typedef struct {
    sc_real q[2][6];
    sc_real r00, r01, r11;
    unsigned p0;
    unsigned rank;
} sc_qr2;
void sc_qr2_factor(const sc_real a[2][6], sc_qr2 *f);

/* A function the compiler must not inline (where its frame would otherwise
 * stack under a sibling call's); nothing on other compilers. */
#if defined(__GNUC__)
#define SC_NOINLINE __attribute__((noinline))
#else
#define SC_NOINLINE
#endif

/* A loop of stores GCC must not turn into a memset call (clang and others:
 * nothing). */
#if defined(__GNUC__) && !defined(__clang__)
#define SC_NO_MEMSET_IDIOM __attribute__((optimize("no-tree-loop-distribute-patterns")))
#else
#define SC_NO_MEMSET_IDIOM
#endif

/* Thin QR of the 6 x n matrix [a[0] .. a[n-1]], 1 <= n <= 6, with column
 * pivoting, by modified Gram-Schmidt with one re-orthogonalisation of each
 * column (orthogonal to rounding, as a Householder Q; sc_qr2_factor() is its
 * n = 2 closed form): a[perm[j]] = sum_{i <= j} r[j][i] q[i], the r[j][j]
 * non-increasing and >= 0. `rank` is sc_qr_factor()'s decision for the same
 * matrix: the leading r[j][j] that are finite, > 0 and > SC_TOL_RANK r[0][0];
 * q[0..rank-1] and the r of those columns are set. For the few columns of a
 * contact model (k <= 3 in the controller) it costs about a fifth of
 * sc_qr_factor() plus its solves: ~24 n^2 flops, n square roots, n
 * divisions. Cannot fail. */
typedef struct {
    sc_real q[6][6];  /* q[i]: orthonormal column i (i < rank) */
    sc_real r[6][6];  /* r[j][i]: pivoted column j's coefficient on q[i], i <= j */
    unsigned perm[6]; /* pivoted column j is a[perm[j]] */
    unsigned n;
    unsigned rank;
} sc_qrs;
void sc_qrs_factor(const sc_real a[][6], unsigned n, sc_qrs *f);

/* Least squares with a full-rank sc_qrs (rank == n): x[0..n-1] minimises
 * |sum_c x[c] a[c] - b|; *residual (may be NULL) is that minimum. b is
 * projected one column at a time (as sc_qr2_factor's callers do). */
void sc_qrs_lsq(const sc_qrs *f, const sc_real b[6], sc_real x[], sc_real *residual);

/* Least-norm x with x . a[c] = y[c] for every c, from a full-rank sc_qrs
 * (rank == n): the transposed system, as sc_qr_solve_transposed(). */
void sc_qrs_solve_transposed(const sc_qrs *f, const sc_real y[], sc_real x[6]);

/* The k constraint rows [p x e; e] of contacts c (checked) as covectors in
 * metric coordinates, a[i] (row . t = e . (v + w x p)); the wrench columns
 * [e; p x e] too if `wrench` is not NULL. Not checked for finiteness: checked
 * contacts (points within sc_point_in_range(), unit normals) and a checked
 * metric give finite rows; the twists computed from them are checked by
 * their callers all the same. Cost: ~30 k flops. */
void sc_constraint_rows(const sc_contact *c, unsigned k, const sc_metric *metric, sc_basis *wrench,
                        sc_real a[][6]);

/* Finite check of n consecutive reals. */
int sc_all_finite(const sc_real *x, unsigned n);

/* sin and cos of x (rad). Float builds: Cody-Waite reduction to
 * |r| <= pi/4 and Taylor polynomials, absolute error below 1e-7 for
 * |x| <= 1024 (newlib's sinf/cosf: 3.3e-8; tests/unit/test_kinematics.c
 * checks it through the forward kinematics), ~40 flops, no libm call;
 * larger or non-finite x go to sinf/cosf. Double builds: libm's sin and cos
 * (one sincos call). Cannot fail. */
void sc_sincos(sc_real x, sc_real *s, sc_real *c);

/* atan2(y, x) (rad, in [-pi, pi]), with libm's signs of zeros, infinities
 * and NaN. Float builds: a minimax polynomial after reduction to
 * [0, tan(pi/8)], absolute error below 3e-7 (about one ulp near pi;
 * tests/unit/test_util.c measures it against double atan2: 2.7e-7 over
 * every quadrant), ~25 flops and 2 divisions, no libm
 * call (newlib's atan2f and atanf were 812 B of the firmware's flash);
 * double builds: libm's atan2. Cannot fail. */
sc_real sc_atan2(sc_real y, sc_real x);

/* Finite check of a struct made only of sc_real members (no padding). */
#define SC_REAL_STRUCT_FINITE(ptr) \
    sc_all_finite((const sc_real *)(const void *)(ptr), (unsigned)(sizeof(*(ptr)) / (sizeof(sc_real))))

/* Zero n consecutive reals: plain stores, not a call of memset (GCC's
 * idiom recognition turned the loop into one, ~30 instructions of call for
 * the 2 to 12 reals the core zeroes; SC_NO_MEMSET_IDIOM). */
void sc_zero(sc_real *x, unsigned n);

/* Zero a basis and set its count. */
void sc_basis_clear(sc_basis *b);

/* Finite check of the used columns (0..n-1) of a basis. */
int sc_basis_finite(const sc_basis *b);

/* sc_seam_compute() without the contact checks (contacts already checked). */
sc_status sc_seam_geometry(const sc_contact *c1, const sc_contact *c2, sc_seam *out);

/* Check an array of k contacts (each finite, unit normal). */
sc_status sc_contacts_check(const sc_contact *c, unsigned k);

/* Covector (on twists [w; v]) of the rate of scale * a . (pa - pb) for tool
 * points pa, pb moving with the tool and a fixed: w . ((pa - pb) x a) * scale. */
void sc_rate_of_difference(const sc_real a[3], const sc_real pa[3], const sc_real pb[3],
                           sc_real scale, sc_real cov[6]);

/* rate[r][c] = cov[r] . basis->col[c] for r < n, zero elsewhere (cov is read only). */
void sc_fill_rates(sc_real cov[][6], unsigned n, const sc_basis *basis, sc_distances *out);
/* Metric coordinates (see sc_metric): ts = [L w; v + w x o]. */
void sc_twist_to_metric(const sc_metric *m, const sc_real t[6], sc_real ts[6]);
/* Inverse of sc_twist_to_metric(). */
void sc_twist_from_metric(const sc_metric *m, const sc_real ts[6], sc_real t[6]);
/* A covector row on twists (row . t) in metric coordinates: row . t = rs . ts. */
void sc_covector_to_metric(const sc_metric *m, const sc_real row[6], sc_real rs[6]);

#endif /* SEAMCTL_INTERNAL_H */
