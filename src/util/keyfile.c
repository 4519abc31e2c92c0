/* SecOC key files and the random epoch (keyfile.h). */
#define _GNU_SOURCE 1
#include "seamctl/keyfile.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

static int hexval(int ch)
{
    if (ch >= '0' && ch <= '9') {
        return ch - '0';
    }
    if (ch >= 'a' && ch <= 'f') {
        return ch - 'a' + 10;
    }
    if (ch >= 'A' && ch <= 'F') {
        return ch - 'A' + 10;
    }
    return -1;
}

static sc_status fail(sc_status st, uint8_t *key, char *err, size_t errlen, const char *path, const char *what)
{
    memset(key, 0, SC_KEY_LEN);
    if (err != NULL && errlen > 0u) {
        (void)snprintf(err, errlen, "%s: %s", path, what);
    }
    return st;
}

static sc_status parse(const char *buf, size_t n, uint8_t *key)
{
    size_t i;
    if (n == 2u * SC_KEY_LEN + 1u && buf[n - 1u] == '\n') {
        n -= 1u;
    }
    if (n != 2u * SC_KEY_LEN) {
        return SC_ERR_BAD_CONFIG;
    }
    for (i = 0; i < SC_KEY_LEN; ++i) {
        const int hi = hexval((unsigned char)buf[2u * i]);
        const int lo = hexval((unsigned char)buf[2u * i + 1u]);
        if (hi < 0 || lo < 0) {
            return SC_ERR_BAD_CONFIG;
        }
        key[i] = (uint8_t)(hi * 16 + lo);
    }
    return SC_OK;
}

sc_status sc_key_read(const char *dir, const char *name, uint8_t key[SC_KEY_LEN], char *err, size_t errlen)
{
    char path[4096];
    char what[4200];
    char buf[65];
    struct stat sb;
    ssize_t n;
    int fd;
    if (key == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (dir == NULL || name == NULL) {
        memset(key, 0, SC_KEY_LEN);
        return SC_ERR_NULL_ARG;
    }
    if (snprintf(path, sizeof path, "%s/%s", dir, name) >= (int)sizeof path) {
        return fail(SC_ERR_BAD_CONFIG, key, err, errlen, dir, "key directory path too long");
    }
    fd = open(path, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        (void)snprintf(what, sizeof what, "%s (make the keys with: seamctl keygen %s)", strerror(errno), dir);
        return fail(SC_ERR_IO, key, err, errlen, path, what);
    }
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        (void)close(fd);
        return fail(SC_ERR_BAD_CONFIG, key, err, errlen, path, "not a regular file");
    }
    if (sb.st_uid != geteuid() && geteuid() != 0) { /* root (e.g. in the microVM) may read anyone's */
        (void)close(fd);
        return fail(SC_ERR_BAD_CONFIG, key, err, errlen, path, "owned by another user");
    }
    if ((sb.st_mode & 077) != 0) {
        (void)close(fd);
        (void)snprintf(what, sizeof what, "mode %04o, must be 0600 (chmod 600 %s)", (unsigned)(sb.st_mode & 07777),
                       path);
        return fail(SC_ERR_BAD_CONFIG, key, err, errlen, path, what);
    }
    n = read(fd, buf, sizeof buf);
    (void)close(fd);
    if (n < 0) {
        return fail(SC_ERR_IO, key, err, errlen, path, strerror(errno));
    }
    if (parse(buf, (size_t)n, key) != SC_OK) {
        return fail(SC_ERR_BAD_CONFIG, key, err, errlen, path, "not a key: 32 hexadecimal digits and a newline expected");
    }
    return SC_OK;
}

sc_status sc_key_random(uint8_t *buf, size_t n)
{
    size_t got = 0;
    if (buf == NULL) {
        return SC_ERR_NULL_ARG;
    }
    while (got < n) {
        const ssize_t r = getrandom(buf + got, n - got, 0);
        if (r <= 0) {
            if (r < 0 && errno == EINTR) {
                continue;
            }
            return SC_ERR_IO;
        }
        got += (size_t)r;
    }
    return SC_OK;
}

sc_status sc_key_epoch(uint32_t *epoch)
{
    uint32_t v = 0u;
    if (epoch == NULL) {
        return SC_ERR_NULL_ARG;
    }
    do {
        if (getrandom(&v, sizeof v, 0) != (ssize_t)sizeof v) {
            return SC_ERR_IO;
        }
    } while (v == 0u);
    *epoch = v;
    return SC_OK;
}
