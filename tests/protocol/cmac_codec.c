/* cmac_codec: the C side of test_cmac_cross.py. Reads lines on stdin,
 *
 *   KEYHEX MSGHEX TAGHEX       32 hex digits, 0..160 hex digits or "-" for
 *                              the empty message, 2..32 hex digits or "-"
 *
 * and answers each with "MACHEX V": the 16-byte sc_cmac() of the message
 * under the key, and sc_cmac_verify() of the tag (1 valid, 0 not; 0 for
 * "-"). A malformed line: one line "cmac_codec: line N: WHAT" on stderr,
 * exit 2. End of input: exit 0. */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "seamctl/cmac.h"

#define MSG_MAX 80u
#define LINE_MAX_CHARS (32u + 1u + 2u * MSG_MAX + 1u + 32u + 2u)

static int hexval(int c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

/* one hex field of at most `max` bytes ("-" = empty); -1 if malformed */
static long field(const char *s, uint8_t *out, size_t max)
{
    size_t n = 0, len = strlen(s);
    if (strcmp(s, "-") == 0) {
        return 0;
    }
    if (len % 2u != 0u || len / 2u > max) {
        return -1;
    }
    for (n = 0; n < len / 2u; ++n) {
        const int hi = hexval(s[2u * n]), lo = hexval(s[2u * n + 1u]);
        if (hi < 0 || lo < 0) {
            return -1;
        }
        out[n] = (uint8_t)(hi * 16 + lo);
    }
    return (long)n;
}

static int fail(unsigned long line, const char *what)
{
    fprintf(stderr, "cmac_codec: line %lu: %s\n", line, what);
    return 2;
}

int main(void)
{
    char line[LINE_MAX_CHARS + 2u];
    unsigned long no = 0;
    while (fgets(line, sizeof line, stdin) != NULL) {
        char *w[3], *save = NULL;
        uint8_t key[16], msg[MSG_MAX], tag[16], mac[16];
        long nk, nm, nt;
        sc_cmac_key k;
        int valid = 0, i;
        ++no;
        if (strchr(line, '\n') == NULL && !feof(stdin)) {
            return fail(no, "line too long");
        }
        w[0] = strtok_r(line, " \r\n", &save);
        w[1] = strtok_r(NULL, " \r\n", &save);
        w[2] = strtok_r(NULL, " \r\n", &save);
        if (w[0] == NULL || w[1] == NULL || w[2] == NULL || strtok_r(NULL, " \r\n", &save) != NULL) {
            return fail(no, "expected KEYHEX MSGHEX TAGHEX");
        }
        nk = field(w[0], key, sizeof key);
        nm = field(w[1], msg, sizeof msg);
        nt = field(w[2], tag, sizeof tag);
        if (nk != 16) {
            return fail(no, "key: 32 hex digits expected");
        }
        if (nm < 0) {
            return fail(no, "message: at most 160 hex digits, or - expected");
        }
        if (nt < 0) {
            return fail(no, "tag: at most 32 hex digits, or - expected");
        }
        sc_cmac_init(&k, key);
        sc_cmac(&k, msg, (size_t)nm, mac);
        if (nt > 0) {
            valid = sc_cmac_verify(&k, msg, (size_t)nm, tag, (size_t)nt);
        }
        for (i = 0; i < 16; ++i) {
            printf("%02x", mac[i]);
        }
        printf(" %d\n", valid);
        memset(&k, 0, sizeof k);
    }
    if (fflush(stdout) != 0 || ferror(stdin)) {
        fprintf(stderr, "cmac_codec: I/O error\n");
        return 2;
    }
    return 0;
}
