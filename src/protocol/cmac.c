/* AES-CMAC (RFC 4493): subkeys, MAC, constant-time truncated verification.
 * The chaining value stays in four column words (sc_aes128_encrypt_words);
 * message bytes are xored in word by word. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "seamctl/cmac.h"
#include "le32.h"

/* dbl(): the 128-bit big-endian string shifted left by one bit, xor 0x87
 * into its last byte when the bit shifted out was set (no branch). */
static void dbl(const uint8_t in[16], uint8_t out[16])
{
    const unsigned carry = (unsigned)(in[0] >> 7);
    unsigned i;
    for (i = 0; i < 15u; ++i) {
        out[i] = (uint8_t)((unsigned)(in[i] << 1) | (unsigned)(in[i + 1u] >> 7));
    }
    out[15] = (uint8_t)((unsigned)(in[15] << 1) ^ (0x87u & (0u - carry)));
}

void sc_cmac_init(sc_cmac_key *k, const uint8_t key[16])
{
    uint8_t l[16];
    if (k == NULL) {
        return;
    }
    if (key == NULL) {
        memset(k, 0, sizeof *k);
        return;
    }
    sc_aes128_init(&k->aes, key);
    memset(l, 0, sizeof l);
    sc_aes128_encrypt(&k->aes, l, l);
    dbl(l, k->k1);
    dbl(k->k1, k->k2);
    memset(l, 0, sizeof l);
}

void sc_cmac(const sc_cmac_key *k, const uint8_t *msg, size_t n, uint8_t mac[16])
{
    uint32_t x[4] = {0u, 0u, 0u, 0u};
    uint8_t pad[16];
    unsigned c;
    if (mac == NULL) {
        return;
    }
    if (k == NULL || (msg == NULL && n > 0u)) {
        memset(mac, 0, SC_AES_BLOCK);
        return;
    }
    /* one block per pass; the last one (n <= 16; n = 0 is one empty block)
     * is xored with K1 when complete, else padded with 10^i and xored with
     * K2 */
    for (;;) {
        const uint8_t *m = msg, *sub = NULL;
        if (n <= SC_AES_BLOCK) {
            sub = k->k1;
            if (n < SC_AES_BLOCK) {
                memset(pad, 0, sizeof pad);
                for (c = 0; c < n; ++c) {
                    pad[c] = msg[c];
                }
                pad[n] = 0x80u;
                m = pad;
                sub = k->k2;
            }
        }
        for (c = 0; c < 4u; ++c) {
            x[c] ^= sc_le32_load(m + 4u * c);
        }
        if (sub != NULL) {
            for (c = 0; c < 4u; ++c) {
                x[c] ^= sc_le32_load(sub + 4u * c);
            }
        }
        sc_aes128_encrypt_words(&k->aes, x);
        if (sub != NULL) {
            break;
        }
        msg += SC_AES_BLOCK;
        n -= SC_AES_BLOCK;
    }
    for (c = 0; c < 4u; ++c) {
        sc_le32_store(mac + 4u * c, x[c]);
    }
}

int sc_ct_equal(const uint8_t *a, const uint8_t *b, size_t n)
{
    unsigned diff = 0u;
    size_t i;
    if (n == 0u) {
        return 1;
    }
    if (a == NULL || b == NULL) {
        return 0;
    }
    for (i = 0; i < n; ++i) {
        diff |= (unsigned)(a[i] ^ b[i]);
    }
    /* diff is 0..255: (diff - 1) >> 8 has bit 0 set only for diff = 0 */
    return (int)(((diff - 1u) >> 8) & 1u);
}

int sc_cmac_verify(const sc_cmac_key *k, const uint8_t *msg, size_t n, const uint8_t *tag, size_t tag_len)
{
    uint8_t mac[16];
    int ok;
    if (k == NULL || tag == NULL || (msg == NULL && n > 0u) || tag_len < SC_CMAC_TAG_MIN ||
        tag_len > SC_CMAC_TAG_MAX) {
        return 0;
    }
    sc_cmac(k, msg, n, mac);
    ok = sc_ct_equal(mac, tag, tag_len);
    memset(mac, 0, sizeof mac);
    return ok;
}
