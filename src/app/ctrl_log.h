/*
 * The controller process's frame log (--log FILE): every frame received and
 * sent, in candump -L format, written so that no loss is silent.
 *
 * - Lines are formatted into a fixed buffer (SC_APP_LOG_BUF bytes, no heap)
 *   and written with one write(2) per flush, of whole lines only: the file
 *   always ends on a frame boundary, also after SIGKILL, and at most one
 *   flush period (the caller's, the CTRL_STATUS period) behind.
 * - Every write is checked. A failed or short write is reported once on
 *   `err` (one line naming the file and the reason), its lines are dropped
 *   and counted; later flushes try again (a full disk that frees up is used
 *   again) and a new failure after a success is reported again. The loop is
 *   never stopped by the log.
 * - Size cap: when the next line would take the file past max_bytes, the
 *   file is renamed to FILE.1 (replacing an older FILE.1) and a new FILE is
 *   started, so at most 2 * max_bytes are on disk. max_bytes 0: no cap.
 */
#ifndef SEAMCTL_APP_CTRL_LOG_H
#define SEAMCTL_APP_CTRL_LOG_H

#include <stdint.h>
#include <stdio.h>
#include "seamctl/port.h"

/** The line buffer's size (bytes): about 100 lines of 64-byte frames. */
#define SC_APP_LOG_BUF 16384u
/** The longest line sc_app_log_format writes, with its newline. */
#define SC_APP_LOG_LINE_MAX 192u
/** The longest path of the log file (the rotated name adds ".1"). */
#define SC_APP_LOG_PATH_MAX 1024u
/** The default size cap (bytes; --log-max-bytes). */
#define SC_APP_LOG_MAX_BYTES_DEFAULT 268435456ull
/** The smallest size cap accepted (bytes), other than 0 (no cap). */
#define SC_APP_LOG_MAX_BYTES_MIN 4096ull

/** One log. Caller-owned; sc_app_log_open() initialises it. */
typedef struct {
    int fd;                          /**< the file, -1 when closed */
    char path[SC_APP_LOG_PATH_MAX];  /**< its name */
    const char *ifname;              /**< interface name written on every line */
    FILE *err;                       /**< failure messages, or NULL */
    uint64_t max_bytes;              /**< size cap of one file (0: none) */
    uint64_t file_bytes;             /**< bytes written to the current file */
    char buf[SC_APP_LOG_BUF];        /**< whole lines not yet written */
    uint32_t used;                   /**< bytes in buf */
    uint32_t lines;                  /**< lines in buf */
    uint64_t frames;                 /**< frames written to disk (all files) */
    uint64_t dropped;                /**< frames lost to failed writes */
    uint64_t write_errors;           /**< failed or short writes, and failed rotations */
    uint64_t rotations;              /**< files rotated to FILE.1 */
    int failing;                     /**< the last write failed (a new failure after a success is reported) */
    int last_errno;                  /**< errno of the last failure */
} sc_app_log;

/**
 * Create (truncate) `path` for writing. `max_bytes`: 0 or at least
 * SC_APP_LOG_MAX_BYTES_MIN. `err` receives failure messages (NULL: quiet).
 * @retval 0 open; -1 it cannot be (errno says why; ENAMETOOLONG: the path is
 *         longer than SC_APP_LOG_PATH_MAX - 3; EINVAL: bad max_bytes)
 */
int sc_app_log_open(sc_app_log *log, const char *path, const char *ifname, uint64_t max_bytes, FILE *err);

/**
 * Append one frame (candump -L line); writes the buffer first when the line
 * does not fit, and rotates first when the line would pass the cap. O(line
 * length) plus at most one write(2) and one rotation. No-op when closed.
 */
void sc_app_log_frame(sc_app_log *log, uint64_t time_ns, const sc_can_frame *f);

/**
 * Write the buffered lines with one write(2); on failure they are dropped and
 * counted (see the file comment). No-op when empty or closed.
 * @retval 0 written (or nothing to write); -1 failed
 */
int sc_app_log_flush(sc_app_log *log);

/** Flush, then close the file. Returns sc_app_log_flush's value. */
int sc_app_log_close(sc_app_log *log);

/**
 * Format one frame as a candump -L line with its newline into `out` (at
 * least SC_APP_LOG_LINE_MAX bytes, NUL-terminated). Returns its length.
 */
unsigned sc_app_log_format(char *out, const char *ifname, uint64_t time_ns, const sc_can_frame *f);

#endif
