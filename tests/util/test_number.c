/* Checked number conversion (include/seamctl/number.h): the one parser of
 * the programs' numeric options and of kvconf's values. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "seamctl/number.h"

static char why[SC_NUM_WHY_MAX];

static void assert_why(const char *expect)
{
    if (strcmp(why, expect) != 0) {
        fail_msg("reason '%s', expected '%s'", why, expect);
    }
}

static void test_u64(void **state)
{
    uint64_t v = 7;
    (void)state;
    assert_int_equal(sc_num_u64("18446744073709551615", 0u, 0u, UINT64_MAX, &v, why, sizeof why), SC_OK);
    assert_true(v == UINT64_MAX);
    assert_int_equal(sc_num_u64("010", 0u, 0u, 100u, &v, why, sizeof why), SC_OK); /* never octal */
    assert_true(v == 10u);
    assert_int_equal(sc_num_u64("+5", 0u, 0u, 100u, &v, why, sizeof why), SC_OK);
    assert_true(v == 5u);
    assert_int_equal(sc_num_u64("0x7ff", SC_NUM_HEX, 0u, 0x7FFu, &v, why, sizeof why), SC_OK);
    assert_true(v == 0x7FFu);
    v = 7;
    /* one past the type, and 18446744073710 ms of the sim's --start-timeout-ms */
    assert_int_equal(sc_num_u64("18446744073709551616", 0u, 0u, UINT64_MAX, &v, why, sizeof why), SC_ERR_RANGE);
    assert_why("outside [0, 18446744073709551615]");
    assert_int_equal(sc_num_u64("18446744073710", 0u, 0u, 86400000u, &v, why, sizeof why), SC_ERR_RANGE);
    assert_why("outside [0, 86400000]");
    assert_int_equal(sc_num_u64("12345678901234567890123", 0u, 1u, 10u, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_u64("-1", 0u, 0u, 10u, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_u64("0", 0u, 1u, 10u, &v, why, sizeof why), SC_ERR_RANGE);
    assert_why("outside [1, 10]");
    assert_int_equal(sc_num_u64("0x800", SC_NUM_HEX, 0u, 0x7FFu, &v, why, sizeof why), SC_ERR_RANGE);
    {
        static const char *const bad[] = {"", "-", "+", " 5", "5 ", "5x", "1.0", "1e3", "0x10", "0x", "\t1"};
        unsigned i;
        for (i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
            why[0] = '\0';
            if (sc_num_u64(bad[i], 0u, 0u, UINT64_MAX, &v, why, sizeof why) != SC_ERR_BAD_PARAM) {
                fail_msg("'%s' was not refused as a syntax error", bad[i]);
            }
            assert_why("not an integer");
        }
    }
    assert_int_equal(sc_num_u64("0x", SC_NUM_HEX, 0u, 10u, &v, NULL, 0u), SC_ERR_BAD_PARAM);
    assert_true(v == 7u); /* untouched by every failure */
    assert_int_equal(sc_num_u64(NULL, 0u, 0u, 1u, &v, why, sizeof why), SC_ERR_NULL_ARG);
    assert_int_equal(sc_num_u64("1", 0u, 0u, 1u, NULL, why, sizeof why), SC_ERR_NULL_ARG);
}

static void test_long(void **state)
{
    char text[64];
    long v = 3;
    (void)state;
    (void)snprintf(text, sizeof text, "%ld", LONG_MAX);
    assert_int_equal(sc_num_long(text, LONG_MIN, LONG_MAX, &v, why, sizeof why), SC_OK);
    assert_true(v == LONG_MAX);
    (void)snprintf(text, sizeof text, "%ld", LONG_MIN);
    assert_int_equal(sc_num_long(text, LONG_MIN, LONG_MAX, &v, why, sizeof why), SC_OK);
    assert_true(v == LONG_MIN);
    assert_int_equal(sc_num_long("-12", -20, 20, &v, why, sizeof why), SC_OK);
    assert_true(v == -12);
    v = 3;
    /* one past each end of long: digits that are a number, outside any long range */
    (void)snprintf(text, sizeof text, "%lu", (unsigned long)LONG_MAX + 1ul);
    assert_int_equal(sc_num_long(text, LONG_MIN, LONG_MAX, &v, why, sizeof why), SC_ERR_RANGE);
    (void)snprintf(text, sizeof text, "-%lu", (unsigned long)LONG_MAX + 2ul);
    assert_int_equal(sc_num_long(text, LONG_MIN, LONG_MAX, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_long("12345678901234567890123", 1, 100, &v, why, sizeof why), SC_ERR_RANGE);
    assert_why("outside [1, 100]");
    assert_int_equal(sc_num_long("-12345678901234567890123", 1, 100, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_long("101", 1, 100, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_long("2.5", 1, 100, &v, why, sizeof why), SC_ERR_BAD_PARAM);
    assert_why("not an integer");
    assert_int_equal(sc_num_long("0x10", 1, 100, &v, why, sizeof why), SC_ERR_BAD_PARAM);
    assert_true(v == 3);
}

static void test_real(void **state)
{
    double v = 4.0;
    (void)state;
    assert_int_equal(sc_num_real("-1.5e2", -200.0, 0.0, &v, why, sizeof why), SC_OK);
    assert_true(v == -150.0);
    assert_int_equal(sc_num_real("0e-400", -1.0, 1.0, &v, why, sizeof why), SC_OK); /* an exact zero */
    assert_true(v == 0.0);
    assert_int_equal(sc_num_real("1", 1.0, 2.0, &v, why, sizeof why), SC_OK); /* bounds included */
    assert_int_equal(sc_num_real("2", 1.0, 2.0, &v, why, sizeof why), SC_OK);
    v = 4.0;
    /* underflow: refused with its own reason, even inside the range */
    assert_int_equal(sc_num_real("1e-400", -1.0, 1.0, &v, why, sizeof why), SC_ERR_RANGE);
    assert_why("nonzero but below the smallest double (underflow)");
    assert_int_equal(sc_num_real("-1e-310", -1.0, 1.0, &v, why, sizeof why), SC_ERR_RANGE); /* subnormal */
    assert_why("nonzero but below the smallest double (underflow)");
    /* overflow: outside the range, not "not a number" */
    assert_int_equal(sc_num_real("1e999", 0.1, 655.35, &v, why, sizeof why), SC_ERR_RANGE);
    assert_why("outside [0.1, 655.35]");
    assert_int_equal(sc_num_real("-1e999", -1e300, 1e300, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_real("12345678901234567890123", 0.1, 655.35, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_real("2.0000001", 1.0, 2.0, &v, why, sizeof why), SC_ERR_RANGE);
    assert_int_equal(sc_num_real("nan", -1.0, 1.0, &v, why, sizeof why), SC_ERR_NONFINITE_INPUT);
    assert_why("not a finite number");
    assert_int_equal(sc_num_real("-inf", -1.0, 1.0, &v, why, sizeof why), SC_ERR_NONFINITE_INPUT);
    assert_int_equal(sc_num_real("infinity", -1.0, 1.0, &v, why, sizeof why), SC_ERR_NONFINITE_INPUT);
    {
        static const char *const bad[] = {"", " 1", "1 ", "1,", "12abc", "e5", "--1", "x", "ninety"};
        unsigned i;
        for (i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
            if (sc_num_real(bad[i], -1e9, 1e9, &v, why, sizeof why) != SC_ERR_BAD_PARAM) {
                fail_msg("'%s' was not refused as a syntax error", bad[i]);
            }
            assert_why("not a finite number");
        }
    }
    assert_true(v == 4.0);
    assert_int_equal(sc_num_real(NULL, 0.0, 1.0, &v, why, sizeof why), SC_ERR_NULL_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_u64),
        cmocka_unit_test(test_long),
        cmocka_unit_test(test_real),
    };
    return cmocka_run_group_tests_name("number", tests, NULL, NULL);
}
