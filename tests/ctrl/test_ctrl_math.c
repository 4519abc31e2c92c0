/*
 * The controller's inline rounding (src/ctrl/ctrl_math.h) against libm, in
 * the precision of the build (double, or float with -DSC_REAL_FLOAT, what
 * the firmware runs): cm_round_bounded() is round() and cm_floor_bounded()
 * is floor() for every value the JOINT_CMD path gives them, including the
 * halves, the values one ulp either side of a half (where floor(x + 0.5) is
 * off by one), signed zeros' neighbours and the largest wire steps.
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "../../src/ctrl/ctrl_math.h"

#if SC_REAL_IS_FLOAT
#define REF_ROUND(x) roundf(x)
#define REF_FLOOR(x) floorf(x)
#define NEXT(x, to) nextafterf((x), (to))
#else
#define REF_ROUND(x) round(x)
#define REF_FLOOR(x) floor(x)
#define NEXT(x, to) nextafter((x), (to))
#endif

static unsigned checked;

static void same_round(sc_real x)
{
    const sc_real got = cm_round_bounded(x), want = REF_ROUND(x);
    if (got != want) {
        fail_msg("cm_round_bounded(%.17g) = %.17g, round() = %.17g", (double)x, (double)got, (double)want);
    }
    ++checked;
}

/* every half k + 0.5 for |k| <= 40000 (the wire's steps reach 32767), and
 * the neighbours one and two ulps away, both signs */
static void test_round_halves_and_neighbours(void **state)
{
    int k;
    (void)state;
    checked = 0;
    for (k = -40000; k <= 40000; ++k) {
        const sc_real h = (sc_real)k + (sc_real)0.5;
        const sc_real n1 = NEXT(h, (sc_real)-1e9), p1 = NEXT(h, (sc_real)1e9);
        same_round(h);
        same_round(n1);
        same_round(p1);
        same_round(NEXT(n1, (sc_real)-1e9));
        same_round(NEXT(p1, (sc_real)1e9));
        same_round((sc_real)k);
        same_round(NEXT((sc_real)k, (sc_real)-1e9));
        same_round(NEXT((sc_real)k, (sc_real)1e9));
    }
    /* the classic trap of floor(x + 0.5): the largest value below 1/2 */
    same_round(NEXT((sc_real)0.5, CM_ZERO));
    same_round(-NEXT((sc_real)0.5, CM_ZERO));
    same_round(CM_ZERO);
    same_round((sc_real)1e-30);
    same_round((sc_real)-1e-30);
    assert_true(checked > 640000u);
}

/* a fixed-seed sweep of the JOINT_CMD path's range, |x| < 4e4 */
static void test_round_sweep(void **state)
{
    uint32_t s = 12345u;
    unsigned i;
    (void)state;
    for (i = 0; i < 2000000u; ++i) {
        s = s * 1664525u + 1013904223u;
        same_round(((sc_real)(s >> 8) / (sc_real)16777216.0 - (sc_real)0.5) * (sc_real)8e4);
    }
}

static void test_floor_nonnegative(void **state)
{
    int k;
    (void)state;
    for (k = 0; k <= 40000; ++k) {
        const sc_real x = (sc_real)k;
        const sc_real v[4] = {x, NEXT(x, (sc_real)1e9), x + (sc_real)0.5, NEXT(x + CM_ONE, CM_ZERO)};
        unsigned j;
        for (j = 0; j < 4u; ++j) {
            assert_true(cm_floor_bounded(v[j]) == REF_FLOOR(v[j]));
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_halves_and_neighbours),
        cmocka_unit_test(test_round_sweep),
        cmocka_unit_test(test_floor_nonnegative),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
