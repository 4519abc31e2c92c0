/* Exact signal scaling without double precision, for the float build
 * (SC_REAL_FLOAT: the Cortex-M4F firmware, whose FPU is single precision).
 *
 * The cantools-generated codec scales in double: raw = round(v / s_d) and
 * v = raw * s_d, s_d the double nearest the DBC's scale 10^-k. A float
 * build would run that in software double (about 1 200 instructions per
 * signal on the M4F). These routines give the same results from integer and
 * single-precision arithmetic, for every float input:
 *
 *   encode  the double build's result is the exact rounding of |v| 10^k,
 *           half away from zero as C's round(), but at an exact tie
 *           (|v| 10^k = n + 1/2), where the representation error of s_d
 *           decides, by a rule src/protocol/gen_scale.py derives per scale
 *           (sc_scale.tie_toward_zero_from). A float product decides
 *           whenever its rounding cannot matter (nearly always); else
 *           |v| = m 2^-e exactly (m the 24-bit significand), so |v| 10^k =
 *           (m 10^k) 2^-e: a 64-bit integer product and a shift, the bits
 *           shifted out decide. The range test before it is the double
 *           build's, with its thresholds rounded to floats.
 *   decode  (float)raw / 10^k, one correctly rounded division, for
 *           |raw| <= 2^24; above, the quotient in integers, rounded once.
 *           The double build's (float)(raw * s_d) is the correctly rounded
 *           value too, for every raw the DBC allows (gen_scale.py checks
 *           the condition).
 *
 * tests/protocol/test_scale.c compares both with the cantools functions:
 * every exact tie, every grid point and its neighbours, the range ends,
 * random values and random bit patterns; every raw value of the 16- and
 * 24-bit signals. The functions are static (this header is included by
 * src/protocol/frames.c and by that test only): frames.c is the one user in
 * the library. Cost on the M4F: encode about 20 instructions on the float
 * path, about 45 more on the integer path (a tie or within one float
 * rounding of one, |v| 10^k >= 2^22); decode about 15 (30 more above
 * 2^24); bounded: the tie rule's normalisation loop runs at most 43 times,
 * at exact ties only. */
#ifndef SEAMCTL_PROTOCOL_SCALE_H
#define SEAMCTL_PROTOCOL_SCALE_H

#include <stdint.h>
#include <string.h>

/** The constants of one (raw C type, scale 10^-k) pair, generated from the
 *  DBC by src/protocol/gen_scale.py into build/gen/seamctl_scale.h. */
typedef struct {
    float above;     /**< a value is encoded only if v > above: the double build's low end
                          (raw type's minimum less 0.49 step), rounded down to a float */
    float below;     /**< ... and v < below: its high end, rounded up to a float */
    float pow10_f;   /**< 10^k as a float (exact, k <= 6) */
    uint32_t pow10;  /**< 10^k: the signal's scale is 10^-k (offset 0) */
    uint64_t tie_toward_zero_from; /**< an exact tie x = n + 1/2 rounds toward zero when x's
                                        significand, as a 44-bit integer, is >= this; 0: never */
} sc_scale;

/* At an exact tie with 44-bit significand product n (n >= 1): does the
 * double build round it toward zero? (gen_scale.py explains the rule.) */
static int sc_scale_tie_toward_zero(const sc_scale *s, uint64_t n)
{
    if (s->tie_toward_zero_from == 0u) {
        return 0;
    }
    while (n < (UINT64_C(1) << 43)) {
        n <<= 1;
    }
    return n >= s->tie_toward_zero_from;
}

/* round(a 10^k) for a = |v| >= 0 (or -0), exactly as the double build:
 * a = mant 2^(expo - 150) exactly, so a 10^k = (mant 10^k) 2^-sh, a 64-bit
 * product and a shift; the bits shifted out decide (ties by the rule). */
static uint64_t sc_scale_round_exact(const sc_scale *s, float a)
{
    uint32_t bits, mant, expo;
    unsigned sh;
    uint64_t n, q;
    memcpy(&bits, &a, sizeof bits);
    expo = (bits >> 23) & 0xFFu;
    mant = bits & 0x7FFFFFu;
    if (expo == 0u) {
        expo = 1u; /* subnormal */
    } else {
        mant |= 0x800000u;
    }
    /* a < 2^23 (gen_scale.py checks the range), so expo < 150 */
    sh = 150u - (unsigned)expo;
    n = (uint64_t)mant * s->pow10; /* a 10^k = n 2^-sh exactly, n < 2^44 */
    if (sh > 45u) {
        return 0u; /* a 10^k < 2^44 2^-46 = 1/4 */
    }
    q = n >> sh;
    {
        const uint64_t rem = n & ((UINT64_C(1) << sh) - 1u);
        const uint64_t half = UINT64_C(1) << (sh - 1u);
        if (rem > half || (rem == half && !sc_scale_tie_toward_zero(s, n))) {
            ++q;
        }
    }
    return q;
}

/* round(v / 10^-k) as the double build computes it, into *raw; 0 (and *raw
 * untouched) when v is outside the raw type's range or not finite.
 * Float path: y = fl(|v| 10^k), the exact x = |v| 10^k rounded to nearest.
 * Below 2^22 every half-integer h is a float, and rounding is monotonic, so
 * x < h implies y <= h and x > h implies y >= h: unless y is itself a
 * half-integer, x lies strictly on y's side of every half-integer and
 * rounds like y, to trunc(y) + (fraction of y > 1/2). (The fraction
 * y - trunc(y) is exact; only the sign of it less 1/2 is used.) When y is
 * a half-integer (x a tie or within one float rounding of one), or
 * y >= 2^22, the exact integer path decides. */
static int sc_scale_encode(const sc_scale *s, float v, int32_t *raw)
{
    const float a = v < 0.0f ? -v : v;
    const float y = a * s->pow10_f;
    uint64_t q;
    int fast = 0;
    if (!(v > s->above && v < s->below)) {
        return 0; /* also NaN (no comparison holds) and the infinities */
    }
    q = 0u;
    if (y < 0x1p22f) {
        const uint32_t t = (uint32_t)y;
        const float e = (y - (float)t) - 0.5f;
        if (e > 0.0f || e < 0.0f) {
            q = (uint64_t)t + (e > 0.0f ? 1u : 0u);
            fast = 1;
        }
    }
    if (!fast) {
        q = sc_scale_round_exact(s, a);
    }
    /* q <= 2^31 (the range test); -2^31 without a signed overflow */
    if (v < 0.0f && q != 0u) {
        *raw = -(int32_t)(q - 1u) - 1;
    } else {
        *raw = (int32_t)q;
    }
    return 1;
}

/* a / d correctly rounded to float, for 2^24 < a < 2^32 and 10 <= d < 2^20:
 * 24 fraction bits in two 12-bit long-division steps, then a sticky bit
 * (round to odd, >= 26 significant bits) and one rounding conversion. */
static float sc_scale_decode_wide(uint32_t a, uint32_t d)
{
    uint32_t r = a % d;
    uint64_t m = a / d;
    uint32_t sticky;
    unsigned i, e = 24u;
    for (i = 0; i < 2u; ++i) {
        r <<= 12;
        m = (m << 12) | (r / d);
        r %= d;
    }
    sticky = r != 0u ? 1u : 0u;
    while ((m >> 32) != 0u) { /* at most 21 times (a / d < 2^28.7, m < 2^53) */
        sticky |= (uint32_t)(m & 1u);
        m >>= 1;
        --e;
    }
    return (float)((uint32_t)m | sticky) / (float)(UINT32_C(1) << e);
}

/* raw * 10^-k as the double build computes it ((float)(raw * s_d)). */
static float sc_scale_decode(const sc_scale *s, int32_t raw)
{
    const uint32_t a = raw < 0 ? 0u - (uint32_t)raw : (uint32_t)raw;
    const float f = a <= (UINT32_C(1) << 24) ? (float)a / s->pow10_f : sc_scale_decode_wide(a, s->pow10);
    return raw < 0 ? -f : f;
}

#endif /* SEAMCTL_PROTOCOL_SCALE_H */
