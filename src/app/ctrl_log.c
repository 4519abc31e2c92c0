/* The controller process's frame log (see ctrl_log.h). */
#include "ctrl_log.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static const char HEX[] = "0123456789ABCDEF";

static unsigned put_hex(char *out, const uint8_t *data, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        out[2u * i] = HEX[data[i] >> 4];
        out[2u * i + 1u] = HEX[data[i] & 0x0Fu];
    }
    return 2u * n;
}

unsigned sc_app_log_format(char *out, const char *ifname, uint64_t time_ns, const sc_can_frame *f)
{
    int n;
    unsigned len, max;
    n = snprintf(out, SC_APP_LOG_LINE_MAX, "(%010" PRIu64 ".%06" PRIu64 ") %.16s ", time_ns / 1000000000u,
                 (time_ns / 1000u) % 1000000u, ifname);
    len = (n > 0) ? (unsigned)n : 0u;
    if ((f->flags & SC_CAN_FLAG_ERR) != 0u) {
        n = snprintf(out + len, SC_APP_LOG_LINE_MAX - len, "%08" PRIX32 "#", (uint32_t)(f->id | 0x20000000u));
        max = 8u;
    } else if ((f->flags & SC_CAN_FLAG_FD) != 0u) {
        n = snprintf(out + len, SC_APP_LOG_LINE_MAX - len, "%03" PRIX32 "##%X", f->id,
                     (unsigned)((f->flags & SC_CAN_FLAG_BRS) ? 1u : 0u));
        max = SC_CAN_MAX_LEN;
    } else {
        n = snprintf(out + len, SC_APP_LOG_LINE_MAX - len, "%03" PRIX32 "#", f->id);
        max = 8u;
    }
    len += (n > 0) ? (unsigned)n : 0u;
    len += put_hex(out + len, f->data, (f->len < max) ? f->len : max);
    out[len++] = '\n';
    out[len] = '\0';
    return len;
}

static void report(sc_app_log *log, const char *what, int err)
{
    log->last_errno = err;
    if (!log->failing && log->err != NULL) {
        fprintf(log->err, "seamctl-controller: --log %s: %s: %s (frames are dropped and counted until a write succeeds)\n",
                log->path, what, (err != 0) ? strerror(err) : "short write");
        fflush(log->err);
    }
    log->failing = 1;
}

int sc_app_log_open(sc_app_log *log, const char *path, const char *ifname, uint64_t max_bytes, FILE *err)
{
    const size_t n = strlen(path);
    memset(log, 0, sizeof *log);
    log->fd = -1;
    if (n + 3u > SC_APP_LOG_PATH_MAX) {
        errno = ENAMETOOLONG;
        return -1;
    }
    if (max_bytes != 0u && max_bytes < SC_APP_LOG_MAX_BYTES_MIN) {
        errno = EINVAL;
        return -1;
    }
    memcpy(log->path, path, n + 1u);
    log->ifname = ifname;
    log->err = err;
    log->max_bytes = max_bytes;
    log->fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    return (log->fd < 0) ? -1 : 0;
}

int sc_app_log_flush(sc_app_log *log)
{
    ssize_t n;
    if (log->fd < 0 || log->used == 0u) {
        return 0;
    }
    do {
        n = write(log->fd, log->buf, log->used);
    } while (n < 0 && errno == EINTR);
    if (n == (ssize_t)log->used) {
        log->file_bytes += (uint64_t)n;
        log->frames += log->lines;
        log->failing = 0;
        log->used = 0u;
        log->lines = 0u;
        return 0;
    }
    if (n > 0) {
        /* a short write (disk full): cut the file back to its last whole
         * line so that it stays readable; the buffer's lines are dropped */
        const uint64_t keep = log->file_bytes;
        if (ftruncate(log->fd, (off_t)keep) != 0 || lseek(log->fd, (off_t)keep, SEEK_SET) < 0) {
            log->file_bytes += (uint64_t)n; /* cannot: the partial line stays */
        }
    }
    ++log->write_errors;
    log->dropped += log->lines;
    report(log, "write failed", (n < 0) ? errno : 0);
    log->used = 0u;
    log->lines = 0u;
    return -1;
}

/* FILE -> FILE.1, a new FILE. On failure the current file goes on (over
 * the cap: losing frames would be worse), reported and counted. */
static void rotate(sc_app_log *log)
{
    char old[SC_APP_LOG_PATH_MAX];
    const size_t n = strlen(log->path); /* at most SC_APP_LOG_PATH_MAX - 3 (sc_app_log_open) */
    int fd;
    (void)sc_app_log_flush(log);
    memcpy(old, log->path, n);
    memcpy(old + n, ".1", 3u);
    if (rename(log->path, old) != 0) {
        ++log->write_errors;
        report(log, "rotation to .1 failed", errno);
        return;
    }
    fd = open(log->path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        ++log->write_errors;
        report(log, "cannot start a new file after rotation", errno);
        return; /* keep writing to the renamed file */
    }
    (void)close(log->fd);
    log->fd = fd;
    log->file_bytes = 0u;
    ++log->rotations;
}

void sc_app_log_frame(sc_app_log *log, uint64_t time_ns, const sc_can_frame *f)
{
    char line[SC_APP_LOG_LINE_MAX];
    unsigned n;
    if (log == NULL || log->fd < 0 || f == NULL) {
        return;
    }
    n = sc_app_log_format(line, log->ifname, time_ns, f);
    if (log->max_bytes != 0u && log->file_bytes + log->used + n > log->max_bytes) {
        rotate(log);
    }
    if (log->used + n > SC_APP_LOG_BUF) {
        (void)sc_app_log_flush(log);
    }
    memcpy(log->buf + log->used, line, n);
    log->used += n;
    ++log->lines;
}

int sc_app_log_close(sc_app_log *log)
{
    int r;
    if (log->fd < 0) {
        return 0;
    }
    r = sc_app_log_flush(log);
    if (close(log->fd) != 0 && r == 0) {
        ++log->write_errors;
        report(log, "close failed", errno);
        r = -1;
    }
    log->fd = -1;
    return r;
}
