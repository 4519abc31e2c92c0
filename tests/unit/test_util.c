/* The core's own atan2 (sc_atan2, src/core/internal.h): in float builds a
 * polynomial instead of libm's atan2f, so it is checked here against the
 * double libm atan2 on a dense set of angles and radii, and for the special
 * values (signed zeros, infinities, NaN) against the C99 Annex F rules. */
#include "testutil.h"
#include "../../src/core/internal.h"

#include <math.h>

#if SC_REAL_IS_FLOAT
/* the documented bound (internal.h): 3e-7 rad; one ulp of pi is 2.4e-7 */
#define ATAN2_TOL 3e-7
#else
#define ATAN2_TOL 0.0 /* libm's atan2 itself */
#endif

/* |sc_atan2(y, x) - atan2(y, x)| over every quadrant: 200 001 angles on
 * [-pi, pi] at radii from 1e-30 to 1e30, the inputs rounded to sc_real
 * first (the reference is the double atan2 of the rounded inputs). */
static void test_atan2_accuracy(void **state)
{
    static const double radius[] = {1e-30, 1e-6, 0.37, 1.0, 3.0, 1e6, 1e30};
    double worst = 0.0;
    unsigned r, k;
    (void)state;
    for (r = 0; r < sizeof radius / sizeof radius[0]; ++r) {
        for (k = 0; k <= 200000u; ++k) {
            const double t = -3.14159265358979323846 + 6.28318530717958647692 * (double)k / 200000.0;
            const sc_real y = (sc_real)(radius[r] * sin(t)), x = (sc_real)(radius[r] * cos(t));
            const double got = (double)sc_atan2(y, x), want = atan2((double)y, (double)x);
            const double err = fabs(got - want);
            if (err > worst) {
                worst = err;
            }
            if (err > ATAN2_TOL) {
                tu_ctx("y %.9g x %.9g: %.9g, atan2 %.9g", (double)y, (double)x, got, want);
                TU_TRUE(err <= ATAN2_TOL);
                return;
            }
        }
    }
    print_message("sc_atan2: largest error %.3g rad\n", worst);
}

/* The axes, the diagonals and every special value, exactly. */
static void test_atan2_special_values(void **state)
{
    const sc_real inf = tu_inf(), nan = tu_nan(), pz = TU_R(0), nz = -TU_R(0);
    const sc_real pi = TU_PI, h = TU_PI / 2, q = TU_PI / 4;
    (void)state;
    /* signed zeros: the sign of y, pi for x = -0 */
    TU_TRUE(sc_atan2(pz, pz) == 0 && !signbit(sc_atan2(pz, pz)));
    TU_TRUE(sc_atan2(nz, pz) == 0 && signbit(sc_atan2(nz, pz)));
    TU_NEAR(sc_atan2(pz, nz), pi, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(nz, nz), -pi, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(pz, TU_R(-1)), pi, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(nz, TU_R(-1)), -pi, ATAN2_TOL + 1e-15);
    TU_TRUE(sc_atan2(pz, TU_R(1)) == 0 && !signbit(sc_atan2(pz, TU_R(1))));
    /* the axes and the diagonals */
    TU_NEAR(sc_atan2(TU_R(1), pz), h, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(TU_R(-1), nz), -h, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(TU_R(2), TU_R(2)), q, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(TU_R(-2), TU_R(-2)), -3 * q, ATAN2_TOL + 1e-15);
    /* infinities */
    TU_NEAR(sc_atan2(inf, TU_R(1)), h, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(-inf, TU_R(-1)), -h, ATAN2_TOL + 1e-15);
    TU_TRUE(sc_atan2(TU_R(1), inf) == 0);
    TU_NEAR(sc_atan2(TU_R(1), -inf), pi, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(inf, inf), q, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(inf, -inf), 3 * q, ATAN2_TOL + 1e-15);
    TU_NEAR(sc_atan2(-inf, -inf), -3 * q, ATAN2_TOL + 1e-15);
    /* NaN in, NaN out */
    TU_TRUE(!tu_isfinite(sc_atan2(nan, TU_R(1))) && sc_atan2(nan, TU_R(1)) != sc_atan2(nan, TU_R(1)));
    TU_TRUE(sc_atan2(TU_R(1), nan) != sc_atan2(TU_R(1), nan));
    TU_TRUE(sc_atan2(nan, nan) != sc_atan2(nan, nan));
}

#if SC_REAL_IS_FLOAT
/* sc_sincos beyond SC_SINCOS_REDUCE_MAX (1024 rad, never reached by the
 * kinematics): the coarse reduction into one turn, x - 2 pi_f floor(x / 2 pi_f),
 * whose floor is now a truncation. Checked against the same formula with
 * libm's floorf on both sides of zero up to 2^23 turns, where it must agree
 * bit for bit, and beyond, where no bit of the phase is left: (0, 1). */
static void test_sincos_large_arguments(void **state)
{
    unsigned i;
    (void)state;
    for (i = 0; i < 400000u; ++i) {
        const float mag = 1024.5f * powf(1.0000445f, (float)i); /* 1024 .. ~5.4e10 */
        unsigned sign;
        for (sign = 0; sign < 2u; ++sign) {
            const float x = sign ? -mag : mag;
            const float t = x * 0.159154937f;
            float s, c, sr, cr, y = x;
            sc_sincos(x, &s, &c);
            if (fabsf(t) < 8388608.0f) {
                y = x - 6.28318548f * floorf(t);
            }
            if (!(fabsf(y) <= 1024.0f)) {
                y = 0.0f;
            }
            sc_sincos(y, &sr, &cr);
            if (s != sr || c != cr) {
                tu_ctx("x %.9g: %.9g %.9g, reference %.9g %.9g", (double)x, (double)s, (double)c, (double)sr,
                       (double)cr);
                TU_TRUE(s == sr && c == cr);
                return;
            }
        }
    }
}
#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_atan2_accuracy),
        cmocka_unit_test(test_atan2_special_values),
#if SC_REAL_IS_FLOAT
        cmocka_unit_test(test_sincos_large_arguments),
#endif
    };
    return cmocka_run_group_tests_name(SC_REAL_IS_FLOAT ? "util (float)" : "util (double)", tests, NULL, NULL);
}
