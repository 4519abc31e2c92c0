/* Shared internal helpers of the core (declared in internal.h). */
#include <stdint.h>
#include "seamctl/two_point.h"
#include "internal.h"

int sc_all_finite(const sc_real *x, unsigned n)
{
    /* x * 0 is (+-)0 for a finite x and NaN for an infinity or a NaN, and a
     * NaN survives the sum: one multiply-add per entry, no branch (IEEE
     * arithmetic; the core is never built with -ffast-math) */
    unsigned i;
    sc_real z0 = SC_ZERO, z1 = SC_ZERO;
    for (i = 0; i + 1u < n; i += 2u) {
        z0 += x[i] * SC_ZERO;
        z1 += x[i + 1u] * SC_ZERO;
    }
    if (i < n) {
        z0 += x[i] * SC_ZERO;
    }
    return (z0 + z1) == SC_ZERO;
}

SC_NO_MEMSET_IDIOM void sc_zero(sc_real *x, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        x[i] = SC_ZERO;
    }
}

void sc_basis_clear(sc_basis *b)
{
    b->n = 0;
    sc_zero(&b->col[0][0], SC_MAX_DOF * 6u);
}

int sc_basis_finite(const sc_basis *b)
{
    const unsigned n = (b->n < SC_MAX_DOF) ? b->n : SC_MAX_DOF;
    return sc_all_finite(&b->col[0][0], 6u * n);
}

static sc_real dot6(const sc_real a[6], const sc_real b[6])
{
    return (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) + (a[3] * b[3] + a[4] * b[4] + a[5] * b[5]);
}

/* out = a - s * b (6 entries; out may be a) */
static void axmy6(const sc_real a[6], sc_real s, const sc_real b[6], sc_real out[6])
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        out[i] = a[i] - s * b[i];
    }
}

void sc_qr2_factor(const sc_real a[2][6], sc_qr2 *f)
{
    const sc_real n0 = dot6(a[0], a[0]), n1 = dot6(a[1], a[1]);
    const unsigned p0 = (n1 > n0) ? 1u : 0u;
    const sc_real *b0 = a[p0], *b1 = a[1u - p0];
    sc_real inv, c;
    unsigned i;
    f->p0 = p0;
    f->rank = 0u;
    f->r00 = SC_SQRT(p0 ? n1 : n0);
    f->r01 = SC_ZERO;
    f->r11 = SC_ZERO;
    if (!(f->r00 > SC_ZERO) || !SC_ISFINITE(f->r00)) {
        return;
    }
    inv = SC_ONE / f->r00;
    for (i = 0; i < 6u; ++i) {
        f->q[0][i] = b0[i] * inv;
    }
    /* b1 without its q0 part, twice (the second pass removes what the
     * cancellation of the first left) */
    f->r01 = dot6(f->q[0], b1);
    axmy6(b1, f->r01, f->q[0], f->q[1]);
    c = dot6(f->q[0], f->q[1]);
    axmy6(f->q[1], c, f->q[0], f->q[1]);
    f->r01 += c;
    f->r11 = SC_SQRT(dot6(f->q[1], f->q[1]));
    f->rank = 1u;
    if (!(f->r11 > SC_TOL_RANK * f->r00) || !(f->r11 > SC_ZERO)) {
        return;
    }
    inv = SC_ONE / f->r11;
    for (i = 0; i < 6u; ++i) {
        f->q[1][i] *= inv;
    }
    f->rank = 2u;
}

void sc_qrs_factor(const sc_real a[][6], unsigned n, sc_qrs *f)
{
    unsigned j, c, i;
    f->n = n;
    f->rank = 0u;
    for (c = 0; c < n; ++c) {
        f->perm[c] = c;
        for (i = 0; i < 6u; ++i) {
            f->q[c][i] = a[c][i];
        }
    }
    /* q[c] (c >= j) holds column c less its parts on q[0..j-1] */
    for (j = 0; j < n; ++j) {
        unsigned best = j;
        sc_real best_n2 = dot6(f->q[j], f->q[j]), d, inv;
        for (c = j + 1u; c < n; ++c) {
            const sc_real n2 = dot6(f->q[c], f->q[c]);
            if (n2 > best_n2) {
                best_n2 = n2;
                best = c;
            }
        }
        if (best != j) {
            const unsigned tp = f->perm[j];
            f->perm[j] = f->perm[best];
            f->perm[best] = tp;
            for (i = 0; i < 6u; ++i) {
                const sc_real t = f->q[j][i];
                f->q[j][i] = f->q[best][i];
                f->q[best][i] = t;
            }
            for (i = 0; i < j; ++i) {
                const sc_real t = f->r[j][i];
                f->r[j][i] = f->r[best][i];
                f->r[best][i] = t;
            }
        }
        /* the second pass removes what the cancellation of the first left */
        for (i = 0; i < j; ++i) {
            const sc_real s = dot6(f->q[i], f->q[j]);
            axmy6(f->q[j], s, f->q[i], f->q[j]);
            f->r[j][i] += s;
        }
        d = SC_SQRT(dot6(f->q[j], f->q[j]));
        f->r[j][j] = d;
        if (!(d > SC_ZERO) || !SC_ISFINITE(d) || (j > 0u && !(d > SC_TOL_RANK * f->r[0][0]))) {
            return;
        }
        inv = SC_ONE / d;
        for (i = 0; i < 6u; ++i) {
            f->q[j][i] *= inv;
        }
        f->rank = j + 1u;
        for (c = j + 1u; c < n; ++c) {
            const sc_real s = dot6(f->q[j], f->q[c]);
            f->r[c][j] = s;
            axmy6(f->q[c], s, f->q[j], f->q[c]);
        }
    }
}

void sc_qrs_lsq(const sc_qrs *f, const sc_real b[6], sc_real x[], sc_real *residual)
{
    sc_real rest[6], y[6];
    unsigned i, l;
    for (i = 0; i < 6u; ++i) {
        rest[i] = b[i];
    }
    for (i = 0; i < f->n; ++i) {
        y[i] = dot6(f->q[i], rest);
        axmy6(rest, y[i], f->q[i], rest);
    }
    for (i = f->n; i-- > 0u;) {
        sc_real s = y[i];
        for (l = i + 1u; l < f->n; ++l) {
            s -= f->r[l][i] * y[l];
        }
        y[i] = s / f->r[i][i]; /* y[l > i] already hold the solution */
    }
    for (i = 0; i < f->n; ++i) {
        x[f->perm[i]] = y[i];
    }
    if (residual != 0) {
        *residual = SC_SQRT(dot6(rest, rest));
    }
}

void sc_qrs_solve_transposed(const sc_qrs *f, const sc_real y[], sc_real x[6])
{
    /* (A P)^T x = P^T y with A P = Q R: R^T u = P^T y, x = Q u */
    sc_real u[6];
    unsigned i, l;
    for (i = 0; i < f->n; ++i) {
        sc_real s = y[f->perm[i]];
        for (l = 0; l < i; ++l) {
            s -= f->r[i][l] * u[l];
        }
        u[i] = s / f->r[i][i];
    }
    for (l = 0; l < 6u; ++l) {
        sc_real s = SC_ZERO;
        for (i = 0; i < f->n; ++i) {
            s += u[i] * f->q[i][l];
        }
        x[l] = s;
    }
}

/* a . (w x (pa - pb)) = w . ((pa - pb) x a): the v parts cancel. */
void sc_rate_of_difference(const sc_real a[3], const sc_real pa[3], const sc_real pb[3],
                               sc_real scale, sc_real cov[6])
{
    sc_real d[3];
    sc_v3_sub(pa, pb, d);
    sc_v3_cross(d, a, cov);
    sc_v3_scale(cov, scale, cov);
    cov[3] = cov[4] = cov[5] = SC_ZERO;
}

void sc_fill_rates(sc_real cov[][6], unsigned n, const sc_basis *basis, sc_distances *out)
{
    unsigned r, c, i;
    for (r = 0; r < 4u; ++r) {
        for (c = 0; c < 4u; ++c) {
            sc_real s = SC_ZERO;
            if (r < n && c < basis->n) {
                for (i = 0; i < 6u; ++i) {
                    s += cov[r][i] * basis->col[c][i];
                }
            }
            out->rate[r][c] = s;
        }
    }
}


#if SC_REAL_IS_FLOAT
/* pi/2 = SC_PIO2_1 + SC_PIO2_2 + SC_PIO2_3 (Cody-Waite): the first two have
 * at most 12 significant bits, so k * SC_PIO2_1 and k * SC_PIO2_2 are exact
 * for |k| <= 2^11 and the reduction loses nothing to them */
#define SC_PIO2_1 1.5703125f
#define SC_PIO2_2 4.8375129699707031e-04f
#define SC_PIO2_3 7.5497901264043321e-08f
#define SC_TWO_OVER_PI 0.63661977236758134f
/* beyond this |x| the angle is first brought into one turn, coarsely (never
 * in the kinematics: joint angles are within +-2 pi plus the offset; a float
 * that large has an ulp of 1e-4 rad or more, so no precise answer exists):
 * libm's sinf/cosf, whose exact reduction of huge arguments alone is 2.4 kB
 * of the firmware's flash, are not linked */
#define SC_SINCOS_REDUCE_MAX 1024.0f

void sc_sincos(sc_real x, sc_real *s, sc_real *c)
{
    float k, r, r2, sr, cr;
    int q;
    if (!(fabsf(x) <= SC_SINCOS_REDUCE_MAX)) {
        if (!(x - x == 0.0f)) {
            *s = x - x; /* NaN, infinities: NaN */
            *c = *s;
            return;
        }
        const float turns = x * 0.159154937f;
        if (fabsf(turns) < 8388608.0f) {
            /* floor(turns) by truncation, exact below 2^23 (newlib's
             * floorf, 148 B of flash, is not linked for this cold path) */
            float f = (float)(int32_t)turns;
            f -= (f > turns) ? 1.0f : 0.0f;
            x -= 6.28318548f * f;
        }
        if (!(fabsf(x) <= SC_SINCOS_REDUCE_MAX)) {
            x = 0.0f; /* beyond 2^23 turns no bit of the phase is left */
        }
    }
    q = (int)(x * SC_TWO_OVER_PI + ((x >= 0.0f) ? 0.5f : -0.5f));
    k = (float)q;
    r = ((x - k * SC_PIO2_1) - k * SC_PIO2_2) - k * SC_PIO2_3; /* |r| <= pi/4 (+ rounding) */
    r2 = r * r;
    /* Taylor series to r^9 / r^10: the first omitted terms, r^11/11! and
     * r^12/12! at r = pi/4, are below 2e-9, under a tenth of an ulp */
    sr = r + r * r2 * (-1.6666667e-1f + r2 * (8.3333333e-3f + r2 * (-1.9841270e-4f + r2 * 2.7557319e-6f)));
    cr = 1.0f - 0.5f * r2 +
         r2 * r2 * (4.1666668e-2f + r2 * (-1.3888889e-3f + r2 * (2.4801587e-5f + r2 * -2.7557319e-7f)));
    switch ((unsigned)q & 3u) {
    case 0u:
        *s = sr;
        *c = cr;
        break;
    case 1u:
        *s = cr;
        *c = -sr;
        break;
    case 2u:
        *s = -sr;
        *c = -cr;
        break;
    default:
        *s = -cr;
        *c = sr;
        break;
    }
}

/* atan(a) = a + a z P(z), z = a^2, for 0 <= a <= tan(pi/8): P's coefficients
 * are our minimax fit of (atan(a)/a - 1)/z for relative error (Lawson
 * iterations on 4000 Chebyshev points, numpy, double): 2.1e-8 relative
 * before rounding; in float the whole atan on [0, 1] is within 9.3e-8 rad
 * (2.8 ulp) of the double one, and atan2 over every quadrant within
 * 2.7e-7 (about one ulp of results near pi; tests/unit/test_util.c).
 * Adding the quadrant's pi/4, pi/2 or pi as two floats (hi + lo) measured
 * 2.85e-7, the extra addition's rounding costing more than it saved. */
#define SC_TAN_PI_8 0.41421356f

sc_real sc_atan2(sc_real y, sc_real x)
{
    const float ax = fabsf(x), ay = fabsf(y);
    float a, z, r;
    int swap, half = 0;
    if (!(ax == ax) || !(ay == ay)) {
        return x + y; /* NaN */
    }
    swap = ay > ax;
    if (ax == ay) {
        a = (ax == 0.0f) ? 0.0f : 1.0f; /* 0/0 and inf/inf */
    } else {
        a = swap ? ax / ay : ay / ax; /* [0, 1) */
    }
    if (a > SC_TAN_PI_8) {
        half = 1; /* atan(a) = pi/4 + atan((a - 1)/(a + 1)) */
        a = (a - 1.0f) / (a + 1.0f);
    }
    z = a * a;
    r = a + a * z * (-3.3332949e-1f + z * (1.9977710e-1f + z * (-1.3877678e-1f + z * 8.0537190e-2f)));
    if (half) {
        r += 0.25f * SC_PI;
    }
    if (swap) {
        r = 0.5f * SC_PI - r;
    }
    if (signbit(x)) {
        r = SC_PI - r; /* x < 0 or -0 */
    }
    return copysignf(r, y);
}
#else
void sc_sincos(sc_real x, sc_real *s, sc_real *c)
{
    *s = sin(x); /* the compiler pairs them into one sincos call */
    *c = cos(x);
}

sc_real sc_atan2(sc_real y, sc_real x)
{
    return atan2(y, x);
}
#endif
