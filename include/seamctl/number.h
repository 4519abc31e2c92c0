/**
 * @file number.h
 * @brief Checked conversion of number text: a command-line option of the
 *        programs (seamctl-controller, seamctl-sim, the benchmarks) and a
 *        value of a kvconf file go through these three routines, so every
 *        number is refused the same way and for the same reasons.
 *
 * The whole text must be the number: no leading or trailing space, no
 * trailing characters. Integers are decimal (a '-' or '+' sign allowed;
 * ::SC_NUM_HEX also takes `0x`-prefixed hexadecimal), never octal. Reals are
 * strtod's notation ("C" locale). A value that does not fit the result type
 * (a 23-digit integer, `1e999`) is reported as outside the caller's range,
 * not as a syntax error; a real that underflows (`1e-400`, or any nonzero
 * value below DBL_MIN in magnitude) is refused with its own reason rather
 * than rounded to 0.
 *
 * On failure `why` (capacity `why_size`, may be NULL) receives the reason
 * as a phrase to follow "'TEXT' is ", e.g. "not an integer",
 * "outside [1, 10000000]", "not a finite number",
 * "nonzero but below the smallest double (underflow)".
 * Pure C99 (strtod, snprintf); no I/O, no heap. Cost: O(length of text).
 */
#ifndef SEAMCTL_NUMBER_H
#define SEAMCTL_NUMBER_H

#include <stddef.h>
#include <stdint.h>
#include "seamctl/core.h"

/** A capacity for `why` that holds every reason (NUL included). */
#define SC_NUM_WHY_MAX 96u

/** Flag of sc_num_u64(): also accept `0x`/`0X`-prefixed hexadecimal. */
#define SC_NUM_HEX 1u

/**
 * Unsigned integer in [min, max] (decimal; hexadecimal too with ::SC_NUM_HEX
 * in `flags`). A negative value is outside the range.
 * @retval SC_OK `*out` set
 * @retval SC_ERR_BAD_PARAM not an integer (empty, a sign alone, other characters)
 * @retval SC_ERR_RANGE outside [min, max], including beyond UINT64_MAX
 * @retval SC_ERR_NULL_ARG `text` or `out` is NULL
 * On failure `*out` is untouched.
 */
sc_status sc_num_u64(const char *text, unsigned flags, uint64_t min, uint64_t max, uint64_t *out, char *why,
                     size_t why_size);

/**
 * Signed decimal integer in [min, max].
 * @retval as sc_num_u64() (beyond LONG_MIN..LONG_MAX is SC_ERR_RANGE).
 */
sc_status sc_num_long(const char *text, long min, long max, long *out, char *why, size_t why_size);

/**
 * Finite real number in [min, max].
 * @retval SC_OK `*out` set
 * @retval SC_ERR_BAD_PARAM not a number (empty, space, trailing characters)
 * @retval SC_ERR_NONFINITE_INPUT NaN or an infinity written out
 * @retval SC_ERR_RANGE outside [min, max] (overflow included), or an underflow
 * @retval SC_ERR_NULL_ARG
 * On failure `*out` is untouched.
 */
sc_status sc_num_real(const char *text, double min, double max, double *out, char *why, size_t why_size);

#endif /* SEAMCTL_NUMBER_H */
