/*
 * What a fuzz target reached: named counters (how many inputs reached each
 * state, latched each fault, ended with each status, decoded each message
 * kind), printed at exit as one line per table, the never-reached entries
 * named, and the largest ratios of an output to its cap. Shared by the
 * targets of tests/ctrl and tests/fuzz (docs/fuzzing.md). Not thread-safe;
 * fixed size, no heap.
 */
#ifndef SEAMCTL_TESTS_FUZZ_STATS_H
#define SEAMCTL_TESTS_FUZZ_STATS_H

#include <stdio.h>
#include <stdlib.h>

/** Aborts (a crash for libFuzzer) with "TARGET: check failed at line N: COND" unless cond. */
#define FZ_CHECK(target, cond)                                                          \
    do {                                                                                \
        if (!(cond)) {                                                                  \
            fprintf(stderr, "%s: check failed at line %d: %s\n", target, __LINE__, #cond); \
            abort();                                                                    \
        }                                                                               \
    } while (0)

#define FZ_TABLE_MAX 40u /* entries of one table */
#define FZ_RATIO_MAX 4u  /* ratios of one target */

/** Name of entry i of a table; NULL for an entry not counted. */
typedef const char *(*fz_name_fn)(unsigned i);

/** One table: counts[i] inputs reached entry i (0 <= i < n). */
typedef struct {
    const char *title;                        /**< e.g. "latches" */
    unsigned n;                               /**< entries, <= FZ_TABLE_MAX */
    fz_name_fn name;                          /**< names of the entries */
    unsigned long long counts[FZ_TABLE_MAX];  /**< inputs per entry */
} fz_table;

/** The largest value of `value / cap` seen, per ratio. */
typedef struct {
    const char *name[FZ_RATIO_MAX]; /**< NULL: unused */
    double max[FZ_RATIO_MAX];       /**< largest ratio seen */
} fz_ratios;

/** Adds one input to every entry whose bit is set in mask (bits >= n ignored). O(n). */
void fz_table_mask(fz_table *t, unsigned long mask);

/** Adds one input to entry i (ignored if i >= n). O(1). */
void fz_table_hit(fz_table *t, unsigned i);

/** Keeps the largest r of ratio k (ignored if k >= FZ_RATIO_MAX or r is NaN). O(1). */
void fz_ratio(fz_ratios *r, unsigned k, double ratio);

/**
 * Prints "TARGET: TITLE reached K of N: NAME count, ...; never: NAME, ..."
 * to f (entries without a name are left out). O(n).
 */
void fz_table_print(FILE *f, const char *target, const fz_table *t);

/** Prints "TARGET: largest value / cap: NAME X, ..." (nothing if no ratio is named). */
void fz_ratios_print(FILE *f, const char *target, const fz_ratios *r);

#endif
