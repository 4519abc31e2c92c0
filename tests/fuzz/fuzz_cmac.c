/*
 * libFuzzer target of the MAC verification (src/protocol/cmac.c): a key,
 * a message of 0..64 bytes and a tag length from the input. Checks: the
 * MAC equals the RFC 4493 construction computed here on the block cipher
 * (subkeys by doubling, CBC over the blocks, the last one XORed with K1 or
 * padded and XORed with K2); sc_cmac_verify() accepts the MAC truncated to
 * every length 1..16 and refuses lengths 0 and 17; it refuses the tag with
 * one bit flipped, and (tags of 8 bytes or more) the tag of the message
 * with one byte changed; sc_ct_equal() agrees with memcmp(). Any violation
 * aborts. At exit: how often each outcome was seen.
 * Input: k[16] t b m...   key, tag length t % 18, bit/byte index b, message
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fuzz_stats.h"
#include "seamctl/cmac.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

#define CHECK(cond) FZ_CHECK("fuzz_cmac", cond)
#define MSG_MAX 64u

enum { O_ACCEPTED, O_FLIPPED_REFUSED, O_CHANGED_REFUSED, O_LENGTH_REFUSED, O_EMPTY, O_COMPLETE, O_PADDED, O_COUNT };
static const char *outcome_name(unsigned i)
{
    static const char *const names[O_COUNT] = {"right tag accepted", "flipped tag refused",
                                               "changed message refused", "bad tag length refused",
                                               "empty message", "complete last block", "padded last block"};
    return i < O_COUNT ? names[i] : NULL;
}
static fz_table outcomes = {"outcomes", O_COUNT, outcome_name, {0}};
static unsigned long long inputs;

static void print_stats(void)
{
    fprintf(stderr, "fuzz_cmac: %llu inputs\n", inputs);
    fz_table_print(stderr, "fuzz_cmac", &outcomes);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    (void)atexit(print_stats);
    return 0;
}

/* x << 1 in GF(2^128), RFC 4493 */
static void dbl(const uint8_t in[16], uint8_t out[16])
{
    unsigned i;
    const uint8_t carry = (uint8_t)(in[0] >> 7);
    for (i = 0; i < 15u; ++i) {
        out[i] = (uint8_t)((in[i] << 1) | (in[i + 1u] >> 7));
    }
    out[15] = (uint8_t)((in[15] << 1) ^ (carry ? 0x87u : 0u));
}

static void reference_cmac(const sc_aes128 *aes, const uint8_t *m, size_t n, uint8_t mac[16])
{
    uint8_t l[16], k1[16], k2[16], x[16], last[16];
    const uint8_t zero[16] = {0};
    size_t blocks = (n + 15u) / 16u, i, j;
    const int complete = n > 0u && n % 16u == 0u;
    sc_aes128_encrypt(aes, zero, l);
    dbl(l, k1);
    dbl(k1, k2);
    if (blocks == 0u) {
        blocks = 1u;
    }
    memset(x, 0, sizeof x);
    for (i = 0; i + 1u < blocks; ++i) {
        for (j = 0; j < 16u; ++j) {
            x[j] ^= m[16u * i + j];
        }
        sc_aes128_encrypt(aes, x, x);
    }
    memset(last, 0, sizeof last);
    for (j = 0; 16u * i + j < n; ++j) {
        last[j] = m[16u * i + j];
    }
    if (!complete) {
        last[n - 16u * i] = 0x80u;
    }
    for (j = 0; j < 16u; ++j) {
        x[j] ^= last[j] ^ (complete ? k1[j] : k2[j]);
    }
    sc_aes128_encrypt(aes, x, mac);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static sc_cmac_key key;
    uint8_t in[18u + MSG_MAX], mac[16], ref[16], tag[16], msg[MSG_MAX];
    size_t n, t, b;
    unsigned len;
    memset(in, 0, sizeof in);
    memcpy(in, data, size < sizeof in ? size : sizeof in);
    n = size > 18u ? size - 18u : 0u;
    if (n > MSG_MAX) {
        n = MSG_MAX;
    }
    t = in[16] % 18u;
    b = in[17];
    memcpy(msg, in + 18, n);
    ++inputs;
    fz_table_hit(&outcomes, n == 0u ? O_EMPTY : (n % 16u == 0u ? O_COMPLETE : O_PADDED));

    sc_cmac_init(&key, in);
    sc_cmac(&key, n > 0u ? msg : NULL, n, mac);
    reference_cmac(&key.aes, msg, n, ref);
    CHECK(memcmp(mac, ref, 16u) == 0);
    for (len = SC_CMAC_TAG_MIN; len <= SC_CMAC_TAG_MAX; ++len) {
        CHECK(sc_cmac_verify(&key, msg, n, mac, len) == 1);
    }
    fz_table_hit(&outcomes, O_ACCEPTED);
    CHECK(sc_cmac_verify(&key, msg, n, mac, 0u) == 0 && sc_cmac_verify(&key, msg, n, mac, 17u) == 0);
    fz_table_hit(&outcomes, O_LENGTH_REFUSED);
    if (t < SC_CMAC_TAG_MIN || t > SC_CMAC_TAG_MAX) {
        return 0;
    }
    memcpy(tag, mac, 16u);
    tag[(b / 8u) % t] ^= (uint8_t)(1u << (b % 8u));
    CHECK(sc_cmac_verify(&key, msg, n, tag, t) == 0);
    CHECK(sc_ct_equal(tag, mac, t) == (memcmp(tag, mac, t) == 0));
    CHECK(sc_ct_equal(mac, mac, t) == 1);
    fz_table_hit(&outcomes, O_FLIPPED_REFUSED);
    if (n > 0u && t >= 8u) {
        msg[b % n] ^= (uint8_t)(1u + (in[0] % 255u)); /* never 0: the byte changes */
        CHECK(sc_cmac_verify(&key, msg, n, mac, t) == 0);
        fz_table_hit(&outcomes, O_CHANGED_REFUSED);
    }
    return 0;
}
