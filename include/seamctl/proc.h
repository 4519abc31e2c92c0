/**
 * @file proc.h
 * @brief Process boilerplate shared by the two Linux programs
 *        (seamctl-controller, seamctl-sim): stop on SIGTERM/SIGINT, the
 *        monotonic and real-time clocks in nanoseconds, and sleeping until
 *        an absolute deadline. POSIX (sigaction, clock_gettime,
 *        clock_nanosleep), and the checked number options of their
 *        command lines (seamctl/number.h). Part of libseamctl_util, never of
 *        the core.
 */
#ifndef SEAMCTL_PROC_H
#define SEAMCTL_PROC_H

#include <stdint.h>

/**
 * Exit statuses of seamctl-controller, seamctl-sim and the `seamctl`
 * Python tools (one convention, docs/tools.md, "Exit statuses").
 */
enum {
    SC_EXIT_OK = 0,      /**< done (a program stopped by SIGTERM/SIGINT ends cleanly with 0) */
    SC_EXIT_ENV = 1,     /**< the environment: no interface, no SocketCAN, a port or write failure */
    SC_EXIT_USAGE = 2,   /**< usage or bad input: an option, a configuration, scene or tool file */
    SC_EXIT_FAILED = 3,  /**< the job ran and failed */
    SC_EXIT_TIMEOUT = 4  /**< a peer stayed silent: no controller answered within the start timeout */
};

/**
 * Catch SIGTERM and SIGINT: each sets the flag sc_proc_stop_requested()
 * reads. Without SA_RESTART, so a blocking wait (a receive, a sleep) ends
 * at once with EINTR. Cannot fail (sigaction's result is not checked: both
 * signals are valid).
 */
void sc_proc_catch_stop(void);

/** Non-zero once SIGTERM or SIGINT arrived after sc_proc_catch_stop(). */
int sc_proc_stop_requested(void);

/** CLOCK_MONOTONIC in ns. `ctx` is unused (the clock-callback signature of sc_app and sim_bus). */
uint64_t sc_proc_mono_ns(void *ctx);

/** CLOCK_REALTIME in ns (for log timestamps). `ctx` is unused. */
uint64_t sc_proc_real_ns(void *ctx);

/**
 * Sleep until CLOCK_MONOTONIC reaches `deadline_ns`, resuming after other
 * signals, and returning early once a stop is requested.
 */
void sc_proc_sleep_until_ns(uint64_t deadline_ns);

/**
 * A numeric command-line option: `text` as sc_num_u64() (with `flags`) in
 * [min, max] into `*out`. On failure prints one line to stderr,
 * `PROG: bad value for OPT: 'TEXT' is outside [0, 86400000] (see --help)`
 * (TEXT cut to 64 characters), and leaves `*out` untouched.
 * @return SC_EXIT_OK, or SC_EXIT_USAGE on failure (NULL text included).
 */
int sc_proc_opt_u64(const char *prog, const char *opt, const char *text, unsigned flags, uint64_t min,
                    uint64_t max, uint64_t *out);

/** As sc_proc_opt_u64(), for a real number (sc_num_real()). */
int sc_proc_opt_real(const char *prog, const char *opt, const char *text, double min, double max,
                     double *out);

#endif /* SEAMCTL_PROC_H */
