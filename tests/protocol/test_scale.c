/* The float build's exact scaling (src/protocol/scale.h, constants generated
 * by src/protocol/gen_scale.py) against the cantools-generated double
 * functions it replaces, signal by signal (the generated check table,
 * SEAMCTL_SCALE_CHECK). The reference is what frames.c's double build does
 * for a float input v: accept v when it is finite and within 0.49 step of
 * the raw C type's range (computed in double), then raw = encode((double)v)
 * (C's round of v / s_d); decode: (float)decode(raw).
 *
 * Required: identical accept/reject decisions and identical raw values for
 *   - every exact tie |v| 10^k = n + 1/2 that is a float (v = j / 2^(k+1),
 *     j odd) within the DBC range and one step beyond, and its 2 float
 *     neighbours on each side;
 *   - every grid point raw 10^-k (the nearest float) and 2 neighbours each
 *     side: all raw values of the 16-bit types, 400 000 random ones (plus
 *     both DBC ends) of the 32-bit types;
 *   - 64 floats on each side of both type-range thresholds and both DBC ends;
 *   - 500 000 random floats in the type range and 500 000 random bit patterns
 *     (NaN, infinities, subnormals, huge values);
 * and bit-identical decoded floats for every raw value in the DBC range of
 * the 16- and 24-bit signals and, for the 32-bit ones, both ends, 2^24 +- 4096
 * and 2 000 000 random values. The exhaustive parts run once per distinct
 * (constants, DBC range); every signal gets its ends and 2 000 random values
 * through its own cantools functions. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "seamctl_dbc.h"
#include "scale.h"
#define SEAMCTL_SCALE_CHECK
#include "seamctl_scale.h"

typedef seamctl_scale_check check;

static uint64_t rng_state = 0x9E3779B97F4A7C15u;
static uint64_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return rng_state;
}

/* frames.c's double build for a float v: 1 and *raw, or 0 (rejected) */
static int ref_encode(const check *c, float v, int64_t *raw)
{
    const double d = (double)v;
    const double margin = 0.49 * (c->dec(1) - c->dec(0));
    if (!(isfinite(d) && d > c->dec(c->type_lo) - margin && d < c->dec(c->type_hi) + margin)) {
        return 0;
    }
    *raw = c->enc(d);
    return 1;
}

static unsigned long n_cmp, n_bad;

static void cmp_encode(const check *c, float v)
{
    int64_t want = 0;
    int32_t got = 0;
    const int ok_want = ref_encode(c, v, &want);
    const int ok_got = sc_scale_encode(c->param, v, &got);
    ++n_cmp;
    if (ok_want != ok_got || (ok_want && want != (int64_t)got)) {
        if (n_bad < 10u) {
            printf("encode %s v=%.9g (%a): double %s %lld, float %s %ld\n", c->name, (double)v, (double)v,
                   ok_want ? "ok" : "rejects", (long long)want, ok_got ? "ok" : "rejects", (long)got);
        }
        ++n_bad;
    }
}

static void cmp_encode_near(const check *c, float v, int ulps)
{
    float lo = v, hi = v;
    int i;
    cmp_encode(c, v);
    for (i = 0; i < ulps; ++i) {
        lo = nextafterf(lo, -INFINITY);
        hi = nextafterf(hi, INFINITY);
        cmp_encode(c, lo);
        cmp_encode(c, hi);
    }
}

static void cmp_decode(const check *c, int64_t raw)
{
    const float want = (float)c->dec(raw);
    const float got = sc_scale_decode(c->param, (int32_t)raw);
    ++n_cmp;
    if (memcmp(&want, &got, sizeof want) != 0) {
        if (n_bad < 10u) {
            printf("decode %s raw=%lld: double %a, float %a\n", c->name, (long long)raw, (double)want, (double)got);
        }
        ++n_bad;
    }
}

static double pow10_of(const check *c)
{
    return (double)c->param->pow10;
}

static int64_t rnd_in(int64_t lo, int64_t hi)
{
    return lo + (int64_t)(rnd() % (uint64_t)(hi - lo + 1));
}

/* the first signal with the same constants and the same DBC range */
static int is_representative(size_t i)
{
    size_t j;
    for (j = 0; j < i; ++j) {
        if (seamctl_scale_checks[j].param == seamctl_scale_checks[i].param &&
            seamctl_scale_checks[j].raw_lo == seamctl_scale_checks[i].raw_lo &&
            seamctl_scale_checks[j].raw_hi == seamctl_scale_checks[i].raw_hi) {
            return 0;
        }
    }
    return 1;
}

static void report(const char *what)
{
    const unsigned long bad = n_bad;
    printf("%s: %lu comparisons, %lu differences\n", what, n_cmp, n_bad);
    n_cmp = n_bad = 0;
    assert_int_equal(bad, 0);
}

/* the float nearest raw 10^-k (half: (raw + 1/2) 10^-k) */
static float grid(const check *c, int64_t raw, double half)
{
    return (float)(((double)raw + half) / pow10_of(c));
}

/* One part of the comparison for one signal; rep: the first signal with
 * its constants and DBC range (the exhaustive parts run on those only). */
typedef void (*signal_check)(const check *c, int rep);

static void for_every_signal(signal_check f, const char *what)
{
    size_t i;
    for (i = 0; i < SEAMCTL_SCALE_SIGNAL_COUNT; ++i) {
        f(&seamctl_scale_checks[i], is_representative(i));
    }
    report(what);
}

/* ties are v = j / 2^(k+1), j odd; |v| up to one step beyond the DBC range */
static void ties(const check *c, int rep)
{
    const double p = pow10_of(c);
    unsigned k = 0;
    uint32_t t = c->param->pow10;
    int64_t j, jmax;
    if (!rep) {
        return;
    }
    while (t > 1u) {
        t /= 10u;
        ++k;
    }
    jmax = (int64_t)ceil(((double)(c->raw_hi > -c->raw_lo ? c->raw_hi : -c->raw_lo) + 1.0) / p *
                         ldexp(1.0, (int)k + 1));
    for (j = -jmax | 1; j <= jmax; j += 2) {
        const float v = (float)ldexp((double)j, -(int)k - 1);
        assert_true((double)v == ldexp((double)j, -(int)k - 1));
        assert_true(fmod(fabs((double)v) * p, 1.0) == 0.5);
        cmp_encode_near(c, v, 2);
    }
}

static void grid_points(const check *c, int rep)
{
    int64_t r;
    unsigned n;
    if (!rep) {
        return;
    }
    if (c->type_hi - c->type_lo <= 65535) {
        for (r = c->type_lo - 2; r <= c->type_hi + 2; ++r) {
            cmp_encode_near(c, grid(c, r, 0.0), 2);
            cmp_encode_near(c, grid(c, r, 0.5), 1);
        }
        return;
    }
    cmp_encode_near(c, grid(c, c->raw_lo, 0.0), 8);
    cmp_encode_near(c, grid(c, c->raw_hi, 0.0), 8);
    for (n = 0; n < 400000u; ++n) {
        r = rnd_in(c->raw_lo - 10, c->raw_hi + 10);
        cmp_encode_near(c, grid(c, r, 0.0), 2);
        cmp_encode_near(c, grid(c, r, 0.5), 1);
    }
}

static void range_ends(const check *c, int rep)
{
    const double margin = 0.49 * (c->dec(1) - c->dec(0));
    (void)rep;
    cmp_encode_near(c, (float)(c->dec(c->type_lo) - margin), 64);
    cmp_encode_near(c, (float)(c->dec(c->type_hi) + margin), 64);
    cmp_encode_near(c, c->param->above, 64);
    cmp_encode_near(c, c->param->below, 64);
    cmp_encode_near(c, grid(c, c->raw_lo, 0.0), 64);
    cmp_encode_near(c, grid(c, c->raw_hi, 0.0), 64);
    cmp_encode_near(c, grid(c, c->raw_lo, -0.5), 64);
    cmp_encode_near(c, grid(c, c->raw_hi, 0.5), 64);
    cmp_encode_near(c, 0.0f, 64);
    cmp_encode(c, -0.0f);
    cmp_encode(c, INFINITY);
    cmp_encode(c, -INFINITY);
    cmp_encode(c, NAN);
}

static void random_values(const check *c, int rep)
{
    const double lo = (double)c->param->above * 1.01, hi = (double)c->param->below * 1.01;
    const unsigned n = rep ? 500000u : 2000u;
    unsigned m;
    for (m = 0; m < n; ++m) {
        const uint32_t bits = (uint32_t)(rnd() >> 32);
        float v;
        memcpy(&v, &bits, sizeof v);
        cmp_encode(c, v);
        cmp_encode(c, (float)(lo + (hi - lo) * (double)(rnd() >> 11) * 0x1p-53));
    }
}

static void decodes(const check *c, int rep)
{
    const int64_t w = INT64_C(1) << 24;
    int64_t r;
    unsigned m;
    cmp_decode(c, c->raw_lo);
    cmp_decode(c, c->raw_hi);
    cmp_decode(c, 0);
    for (m = 0; m < 2000u; ++m) {
        cmp_decode(c, rnd_in(c->raw_lo, c->raw_hi));
    }
    if (!rep) {
        return;
    }
    if (c->raw_hi - c->raw_lo <= w) {
        for (r = c->raw_lo; r <= c->raw_hi; ++r) {
            cmp_decode(c, r);
        }
        return;
    }
    for (r = w - 4096; r <= w + 4096; ++r) {
        cmp_decode(c, r);
        cmp_decode(c, -r);
    }
    for (r = 0; r < 31; ++r) {
        const int64_t b = INT64_C(1) << r;
        int64_t d;
        for (d = -3; d <= 3; ++d) {
            if (b + d <= c->raw_hi && -(b + d) >= c->raw_lo) {
                cmp_decode(c, b + d);
                cmp_decode(c, -(b + d));
            }
        }
    }
    for (m = 0; m < 2000000u; ++m) {
        cmp_decode(c, rnd_in(c->raw_lo, c->raw_hi));
    }
}

/* One cmocka test per part: the part and its name as the test's state. */
typedef struct {
    signal_check f;
    const char *what;
} part;

static void test_part(void **state)
{
    const part *p = (const part *)*state;
    for_every_signal(p->f, p->what);
}

/* the generated table is the DBC's: every scaled signal is in it once */
static void test_table(void **state)
{
    size_t i, j;
    (void)state;
    assert_true(SEAMCTL_SCALE_SIGNAL_COUNT > 0);
    for (i = 0; i < SEAMCTL_SCALE_SIGNAL_COUNT; ++i) {
        const check *c = &seamctl_scale_checks[i];
        const double lsb = c->dec(1) - c->dec(0);
        /* the constants' 10^k is the inverse of the cantools scale */
        assert_true(fabs(lsb * (double)c->param->pow10 - 1.0) < 1e-15);
        assert_true((double)c->param->pow10_f == (double)c->param->pow10);
        assert_true(c->raw_lo >= c->type_lo && c->raw_hi <= c->type_hi && c->raw_lo < c->raw_hi);
        assert_true(c->in_range(c->raw_lo) && c->in_range(c->raw_hi));
        for (j = 0; j < i; ++j) {
            assert_true(strcmp(c->name, seamctl_scale_checks[j].name) != 0);
        }
    }
}

int main(void)
{
    static part parts[] = {
        {ties, "encode: ties"},           {grid_points, "encode: grid"}, {range_ends, "encode: range ends"},
        {random_values, "encode: random"}, {decodes, "decode"},
    };
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table),
        cmocka_unit_test_prestate(test_part, &parts[0]),
        cmocka_unit_test_prestate(test_part, &parts[1]),
        cmocka_unit_test_prestate(test_part, &parts[2]),
        cmocka_unit_test_prestate(test_part, &parts[3]),
        cmocka_unit_test_prestate(test_part, &parts[4]),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
