/* Checked number conversion (see include/seamctl/number.h). */
#include "seamctl/number.h"

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

static sc_status why_is(char *why, size_t size, sc_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static sc_status why_is(char *why, size_t size, sc_status st, const char *fmt, ...)
{
    if (why != NULL && size > 0u) {
        va_list ap;
        va_start(ap, fmt);
        (void)vsnprintf(why, size, fmt, ap);
        va_end(ap);
    }
    return st;
}

static int digit_value(char c, unsigned base)
{
    int d = -1;
    if (c >= '0' && c <= '9') {
        d = c - '0';
    } else if (base == 16u && c >= 'a' && c <= 'f') {
        d = c - 'a' + 10;
    } else if (base == 16u && c >= 'A' && c <= 'F') {
        d = c - 'A' + 10;
    }
    return d;
}

/* Sign and magnitude of an integer text. Returns 0 (syntax error), 1 (ok)
 * or 2 (the magnitude exceeds UINT64_MAX: *mag is then UINT64_MAX). */
static int magnitude(const char *s, unsigned flags, int *negative, uint64_t *mag)
{
    unsigned base = 10u;
    uint64_t v = 0u;
    int over = 0;
    *negative = 0;
    if (*s == '-' || *s == '+') {
        *negative = *s == '-';
        ++s;
    }
    if ((flags & SC_NUM_HEX) != 0u && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
        base = 16u;
        s += 2;
    }
    if (*s == '\0') {
        return 0;
    }
    for (; *s != '\0'; ++s) {
        const int d = digit_value(*s, base);
        if (d < 0) {
            return 0;
        }
        if (v > (UINT64_MAX - (uint64_t)d) / base) {
            over = 1;
        } else {
            v = v * base + (uint64_t)d;
        }
    }
    *mag = over ? UINT64_MAX : v;
    return over ? 2 : 1;
}

sc_status sc_num_u64(const char *text, unsigned flags, uint64_t min, uint64_t max, uint64_t *out, char *why,
                     size_t why_size)
{
    int negative, r;
    uint64_t v = 0u;
    if (text == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    r = magnitude(text, flags, &negative, &v);
    if (r == 0) {
        return why_is(why, why_size, SC_ERR_BAD_PARAM, "not an integer");
    }
    if (r == 2 || (negative && v != 0u) || v < min || v > max) {
        return why_is(why, why_size, SC_ERR_RANGE, "outside [%llu, %llu]", (unsigned long long)min,
                      (unsigned long long)max);
    }
    *out = v;
    return SC_OK;
}

sc_status sc_num_long(const char *text, long min, long max, long *out, char *why, size_t why_size)
{
    int negative, r;
    uint64_t mag = 0u;
    long v;
    if (text == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    r = magnitude(text, 0u, &negative, &mag);
    if (r == 0) {
        return why_is(why, why_size, SC_ERR_BAD_PARAM, "not an integer");
    }
    /* |LONG_MIN| = LONG_MAX + 1 on two's complement machines */
    if (r == 2 || mag > (uint64_t)LONG_MAX + (negative ? 1u : 0u)) {
        return why_is(why, why_size, SC_ERR_RANGE, "outside [%ld, %ld]", min, max);
    }
    if (negative) {
        v = mag == (uint64_t)LONG_MAX + 1u ? LONG_MIN : -(long)mag;
    } else {
        v = (long)mag;
    }
    if (v < min || v > max) {
        return why_is(why, why_size, SC_ERR_RANGE, "outside [%ld, %ld]", min, max);
    }
    *out = v;
    return SC_OK;
}

sc_status sc_num_real(const char *text, double min, double max, double *out, char *why, size_t why_size)
{
    char *end = NULL;
    double v;
    int saved = errno, range;
    if (text == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    /* strtod skips leading space; a number here starts with a sign, a digit or '.' */
    if (!((*text >= '0' && *text <= '9') || *text == '-' || *text == '+' || *text == '.' || *text == 'n' ||
          *text == 'N' || *text == 'i' || *text == 'I')) {
        return why_is(why, why_size, SC_ERR_BAD_PARAM, "not a finite number");
    }
    errno = 0;
    v = strtod(text, &end);
    range = errno == ERANGE;
    errno = saved;
    if (end == text || *end != '\0') {
        return why_is(why, why_size, SC_ERR_BAD_PARAM, "not a finite number");
    }
    if (isnan(v) || (isinf(v) && !range)) {
        return why_is(why, why_size, SC_ERR_NONFINITE_INPUT, "not a finite number");
    }
    if (range && fabs(v) <= DBL_MIN) {
        return why_is(why, why_size, SC_ERR_RANGE, "nonzero but below the smallest double (underflow)");
    }
    if (range || !(v >= min && v <= max)) {
        return why_is(why, why_size, SC_ERR_RANGE, "outside [%g, %g]", min, max);
    }
    *out = v;
    return SC_OK;
}
