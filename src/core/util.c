/* Shared internal helpers of the core (declared in internal.h). */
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

void sc_zero(sc_real *x, unsigned n)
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
        x -= 6.28318548f * floorf(x * 0.159154937f);
        if (!(fabsf(x) <= SC_SINCOS_REDUCE_MAX)) {
            x = 0.0f; /* beyond 2^24 turns no bit of the phase is left */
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
#else
void sc_sincos(sc_real x, sc_real *s, sc_real *c)
{
    *s = sin(x); /* the compiler pairs them into one sincos call */
    *c = cos(x);
}
#endif
