/*
 * What every benchmark program of bench/ needs, once: the monotonic clock and
 * its own cost, callgrind's client requests (or no-ops where valgrind's
 * header is missing: -DBENCH_NO_CALLGRIND, set by bench/module.mk and
 * bench/run.sh), and the code-layout padding: -DBENCH_PAD=N appends N bytes
 * to the including file's code, which moves the libraries' code (linked
 * after it) by N bytes (docs/performance.md). Include it from one file per
 * program, after defining _POSIX_C_SOURCE (clock_gettime).
 */
#ifndef SEAMCTL_BENCH_UTIL_H
#define SEAMCTL_BENCH_UTIL_H

#include <stdint.h>
#include <stdlib.h>
#include <time.h>

#ifdef BENCH_NO_CALLGRIND
#define CALLGRIND_ZERO_STATS ((void)0)
#define CALLGRIND_DUMP_STATS_AT(label) ((void)(label))
#else
#include <valgrind/callgrind.h>
#endif

#ifndef BENCH_PAD
#define BENCH_PAD 0
#endif
#if BENCH_PAD > 0
#define BENCH_STR2(x) #x
#define BENCH_STR(x) BENCH_STR2(x)
__asm__(".text\n\t.skip " BENCH_STR(BENCH_PAD) ", 0x90\n\t.previous");
#endif

/** CLOCK_MONOTONIC in ns. */
static inline uint64_t bench_now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static inline int bench_cmp_u64(const void *a, const void *b)
{
    const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/** Median cost (ns) of one bench_now_ns() call, over 1001 back-to-back pairs, for the record. */
static inline double bench_clock_overhead_ns(void)
{
    static uint64_t d[1001];
    unsigned i;
    for (i = 0; i < 1001u; ++i) {
        const uint64_t t0 = bench_now_ns();
        const uint64_t t1 = bench_now_ns();
        d[i] = t1 - t0;
    }
    qsort(d, 1001u, sizeof d[0], bench_cmp_u64);
    return (double)d[500];
}

#endif
