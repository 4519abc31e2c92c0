/* Process boilerplate of the two programs (see seamctl/proc.h). */
#define _POSIX_C_SOURCE 200809L

#include "seamctl/proc.h"
#include "seamctl/number.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

void sc_proc_catch_stop(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: a wait ends at once */
    sigemptyset(&sa.sa_mask);
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)sigaction(SIGINT, &sa, NULL);
}

int sc_proc_stop_requested(void)
{
    return stop_requested != 0;
}

static uint64_t clock_ns(clockid_t id)
{
    struct timespec ts;
    (void)clock_gettime(id, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

uint64_t sc_proc_mono_ns(void *ctx)
{
    (void)ctx;
    return clock_ns(CLOCK_MONOTONIC);
}

uint64_t sc_proc_real_ns(void *ctx)
{
    (void)ctx;
    return clock_ns(CLOCK_REALTIME);
}

void sc_proc_sleep_until_ns(uint64_t deadline_ns)
{
    struct timespec t;
    t.tv_sec = (time_t)(deadline_ns / 1000000000u);
    t.tv_nsec = (long)(deadline_ns % 1000000000u);
    while (!stop_requested && clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL) == EINTR) {
    }
}

static int opt_refused(const char *prog, const char *opt, const char *text, const char *why)
{
    fprintf(stderr, "%s: bad value for %s: '%.64s%s' is %s (see --help)\n", prog, opt, text,
            strlen(text) > 64u ? "..." : "", why);
    return SC_EXIT_USAGE;
}

int sc_proc_opt_u64(const char *prog, const char *opt, const char *text, unsigned flags, uint64_t min,
                    uint64_t max, uint64_t *out)
{
    char why[SC_NUM_WHY_MAX];
    if (text == NULL) {
        return opt_refused(prog, opt, "", "missing");
    }
    return sc_num_u64(text, flags, min, max, out, why, sizeof why) == SC_OK ? SC_EXIT_OK
                                                                            : opt_refused(prog, opt, text, why);
}

int sc_proc_opt_real(const char *prog, const char *opt, const char *text, double min, double max, double *out)
{
    char why[SC_NUM_WHY_MAX];
    if (text == NULL) {
        return opt_refused(prog, opt, "", "missing");
    }
    return sc_num_real(text, min, max, out, why, sizeof why) == SC_OK ? SC_EXIT_OK
                                                                      : opt_refused(prog, opt, text, why);
}
