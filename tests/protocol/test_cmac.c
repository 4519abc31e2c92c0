/* AES-128 and AES-CMAC: the FIPS-197 and RFC 4493 vectors, the T-table from
 * its GF(2^8) definition, the MAC of every length 0..80 against a byte-wise
 * transcription of RFC 4493's algorithm, truncated verification against
 * every single-bit flip of tag and message, sc_ct_equal's semantics, the
 * NULL contract. (The random cross-check against Python's cryptography is
 * test_cmac_cross.py.) */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "seamctl/cmac.h"

/* hex string (even length, no separators) -> bytes; returns the count */
static size_t unhex(const char *s, uint8_t *out)
{
    size_t n = 0;
    while (s[0] != '\0' && s[1] != '\0') {
        unsigned v = 0;
        int i;
        for (i = 0; i < 2; ++i) {
            const char ch = s[i];
            v = v * 16u + (unsigned)((ch >= '0' && ch <= '9') ? ch - '0' : (ch | 0x20) - 'a' + 10);
        }
        out[n++] = (uint8_t)v;
        s += 2;
    }
    return n;
}

static void assert_hex(const uint8_t *got, const char *want_hex)
{
    uint8_t want[64];
    const size_t n = unhex(want_hex, want);
    assert_memory_equal(got, want, n);
}

static const char RFC_KEY[] = "2b7e151628aed2a6abf7158809cf4f3c";
static const char RFC_MSG[] = "6bc1bee22e409f96e93d7e117393172a"
                              "ae2d8a571e03ac9c9eb76fac45af8e51"
                              "30c81c46a35ce411e5fbc1191a0a52ef"
                              "f69f2445df4f9b17ad2b417be66c3710";

/* ---- GF(2^8) from first principles, for the table ---- */
static unsigned gmul(unsigned a, unsigned b)
{
    unsigned r = 0;
    while (b != 0u) {
        if (b & 1u) {
            r ^= a;
        }
        a <<= 1;
        if (a & 0x100u) {
            a ^= 0x11Bu;
        }
        b >>= 1;
    }
    return r;
}

static unsigned sbox_ref(unsigned x)
{
    unsigned inv = 0, b, s, i;
    for (b = 1; b < 256u && x != 0u; ++b) {
        if (gmul(x, b) == 1u) {
            inv = b;
            break;
        }
    }
    s = inv;
    for (i = 1; i < 5u; ++i) {
        s ^= ((inv << i) | (inv >> (8u - i))) & 0xFFu;
    }
    return s ^ 0x63u;
}

static void test_table_from_definition(void **state)
{
    unsigned x;
    (void)state;
    for (x = 0; x < 256u; ++x) {
        const unsigned s = sbox_ref(x);
        const uint32_t want = (uint32_t)gmul(s, 2u) | ((uint32_t)s << 8) | ((uint32_t)s << 16) |
                              ((uint32_t)gmul(s, 3u) << 24);
        assert_int_equal(sc_aes128_te0[x], want);
    }
    /* FIPS-197 figure 7 spot checks of the S-box itself */
    assert_int_equal(sbox_ref(0x00u), 0x63u);
    assert_int_equal(sbox_ref(0x53u), 0xEDu);
    assert_int_equal(sbox_ref(0xFFu), 0x16u);
}

/* ---- AES-128 ---- */
static void test_fips197_c1(void **state)
{
    uint8_t key[16], pt[16], ct[16];
    sc_aes128 a;
    (void)state;
    unhex("000102030405060708090a0b0c0d0e0f", key);
    unhex("00112233445566778899aabbccddeeff", pt);
    sc_aes128_init(&a, key);
    sc_aes128_encrypt(&a, pt, ct);
    assert_hex(ct, "69c4e0d86a7b0430d8cdb78070b4c55a");
    /* in place */
    sc_aes128_encrypt(&a, pt, pt);
    assert_hex(pt, "69c4e0d86a7b0430d8cdb78070b4c55a");
}

/* round key r as the 16 bytes FIPS-197 lists (w[4r..4r+3]) */
static void round_key_bytes(const sc_aes128 *a, unsigned r, uint8_t out[16])
{
    unsigned i;
    for (i = 0; i < 16u; ++i) {
        out[i] = (uint8_t)(a->rk[4u * r + i / 4u] >> (8u * (i % 4u)));
    }
}

static void test_fips197_appendix_a_b(void **state)
{
    uint8_t key[16], pt[16], ct[16], w[16];
    sc_aes128 a;
    (void)state;
    unhex(RFC_KEY, key); /* FIPS-197 appendix A.1 / B key */
    sc_aes128_init(&a, key);
    /* A.1: w[4..7] and w[40..43] (round keys 1 and 10), as bytes */
    round_key_bytes(&a, 1u, w);
    assert_hex(w, "a0fafe1788542cb123a339392a6c7605");
    round_key_bytes(&a, 10u, w);
    assert_hex(w, "d014f9a8c9ee2589e13f0cc8b6630ca6");
    /* B: the cipher example */
    unhex("3243f6a8885a308d313198a2e0370734", pt);
    sc_aes128_encrypt(&a, pt, ct);
    assert_hex(ct, "3925841d02dc09fbdc118597196a0b32");
}

static void test_word_form_matches_bytes(void **state)
{
    uint8_t key[16], blk[16], out[16];
    uint32_t s[4];
    sc_aes128 a;
    unsigned i;
    (void)state;
    for (i = 0; i < 16u; ++i) {
        key[i] = (uint8_t)(17u * i + 3u);
        blk[i] = (uint8_t)(251u - 13u * i);
    }
    sc_aes128_init(&a, key);
    sc_aes128_encrypt(&a, blk, out);
    for (i = 0; i < 4u; ++i) {
        s[i] = (uint32_t)blk[4u * i] | ((uint32_t)blk[4u * i + 1u] << 8) | ((uint32_t)blk[4u * i + 2u] << 16) |
               ((uint32_t)blk[4u * i + 3u] << 24);
    }
    sc_aes128_encrypt_words(&a, s);
    for (i = 0; i < 16u; ++i) {
        assert_int_equal(out[i], (uint8_t)(s[i / 4u] >> (8u * (i % 4u))));
    }
}

/* ---- CMAC ---- */
static void test_rfc4493_subkeys(void **state)
{
    uint8_t key[16], zero[16] = {0}, l[16];
    sc_cmac_key k;
    (void)state;
    unhex(RFC_KEY, key);
    sc_cmac_init(&k, key);
    sc_aes128_encrypt(&k.aes, zero, l);
    assert_hex(l, "7df76b0c1ab899b33e42f047b91b546f");
    assert_hex(k.k1, "fbeed618357133667c85e08f7236a8de");
    assert_hex(k.k2, "f7ddac306ae266ccf90bc11ee46d513b");
}

static void test_rfc4493_examples(void **state)
{
    static const struct {
        size_t len;
        const char *mac;
    } ex[] = {{0u, "bb1d6929e95937287fa37d129b756746"},
              {16u, "070a16b46b4d4144f79bdd9dd04a287c"},
              {40u, "dfa66747de9ae63030ca32611497c827"},
              {64u, "51f0bebf7e3b9d92fc49741779363cfe"}};
    uint8_t key[16], msg[64], mac[16];
    sc_cmac_key k;
    unsigned i;
    (void)state;
    unhex(RFC_KEY, key);
    unhex(RFC_MSG, msg);
    sc_cmac_init(&k, key);
    for (i = 0; i < sizeof ex / sizeof ex[0]; ++i) {
        memset(mac, 0xA5, sizeof mac);
        sc_cmac(&k, msg, ex[i].len, mac);
        assert_hex(mac, ex[i].mac);
        assert_int_equal(sc_cmac_verify(&k, msg, ex[i].len, mac, 16u), 1);
    }
    /* the empty message may come as NULL */
    sc_cmac(&k, NULL, 0u, mac);
    assert_hex(mac, ex[0].mac);
}

/* RFC 4493 section 2.4 transcribed byte by byte over sc_aes128_encrypt:
 * an independent path through the padding, the subkeys and the chaining. */
static void ref_cmac(const uint8_t key[16], const uint8_t *m, size_t len, uint8_t t[16])
{
    sc_aes128 a;
    uint8_t l[16] = {0}, k1[16], k2[16], x[16] = {0}, y[16];
    size_t nb, i, j;
    int complete;
    sc_aes128_init(&a, key);
    sc_aes128_encrypt(&a, l, l);
    for (i = 0; i < 16u; ++i) {
        k1[i] = (uint8_t)((l[i] << 1) | (i < 15u ? l[i + 1u] >> 7 : 0));
    }
    if (l[0] & 0x80u) {
        k1[15] ^= 0x87u;
    }
    for (i = 0; i < 16u; ++i) {
        k2[i] = (uint8_t)((k1[i] << 1) | (i < 15u ? k1[i + 1u] >> 7 : 0));
    }
    if (k1[0] & 0x80u) {
        k2[15] ^= 0x87u;
    }
    nb = (len + 15u) / 16u;
    if (nb == 0u) {
        nb = 1u;
        complete = 0;
    } else {
        complete = (len % 16u) == 0u;
    }
    for (i = 0; i + 1u < nb; ++i) {
        for (j = 0; j < 16u; ++j) {
            y[j] = (uint8_t)(x[j] ^ m[16u * i + j]);
        }
        sc_aes128_encrypt(&a, y, x);
    }
    for (j = 0; j < 16u; ++j) {
        const size_t at = 16u * (nb - 1u) + j;
        uint8_t b;
        if (complete) {
            b = (uint8_t)(m[at] ^ k1[j]);
        } else {
            b = (uint8_t)(((at < len) ? m[at] : (at == len ? 0x80u : 0u)) ^ k2[j]);
        }
        y[j] = (uint8_t)(x[j] ^ b);
    }
    sc_aes128_encrypt(&a, y, t);
}

static void test_every_length_against_transcription(void **state)
{
    uint8_t key[16], msg[80], mac[16], want[16];
    sc_cmac_key k;
    size_t len;
    unsigned i, round;
    (void)state;
    for (round = 0; round < 4u; ++round) {
        for (i = 0; i < 16u; ++i) {
            key[i] = (uint8_t)(round * 61u + i * 29u + 7u);
        }
        for (i = 0; i < 80u; ++i) {
            msg[i] = (uint8_t)(round * 37u + i * 113u + 1u);
        }
        sc_cmac_init(&k, key);
        for (len = 0; len <= 80u; ++len) {
            sc_cmac(&k, msg, len, mac);
            ref_cmac(key, msg, len, want);
            assert_memory_equal(mac, want, 16u);
        }
    }
}

static void test_verify_truncated(void **state)
{
    uint8_t key[16], msg[64], mac[16], tag[16];
    sc_cmac_key k;
    size_t tl, bit;
    (void)state;
    unhex(RFC_KEY, key);
    unhex(RFC_MSG, msg);
    sc_cmac_init(&k, key);
    sc_cmac(&k, msg, 40u, mac);
    for (tl = SC_CMAC_TAG_MIN; tl <= SC_CMAC_TAG_MAX; ++tl) {
        memcpy(tag, mac, tl);
        assert_int_equal(sc_cmac_verify(&k, msg, 40u, tag, tl), 1);
        /* every single-bit flip of the tag */
        for (bit = 0; bit < 8u * tl; ++bit) {
            tag[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            assert_int_equal(sc_cmac_verify(&k, msg, 40u, tag, tl), 0);
            tag[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        }
        assert_int_equal(sc_cmac_verify(&k, msg, 40u, tag, tl), 1);
    }
    /* every single-bit flip of the message, with a 64-bit and a 128-bit
     * tag (a random match has probability 2^-64 per try) */
    for (tl = 8u; tl <= 16u; tl += 8u) {
        for (bit = 0; bit < 8u * 40u; ++bit) {
            msg[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            assert_int_equal(sc_cmac_verify(&k, msg, 40u, mac, tl), 0);
            msg[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        }
    }
    /* the length is authenticated: a prefix or an extension does not verify */
    assert_int_equal(sc_cmac_verify(&k, msg, 39u, mac, 16u), 0);
    assert_int_equal(sc_cmac_verify(&k, msg, 41u, mac, 16u), 0);
    /* another key does not verify */
    key[0] ^= 1u;
    {
        sc_cmac_key k2;
        sc_cmac_init(&k2, key);
        assert_int_equal(sc_cmac_verify(&k2, msg, 40u, mac, 16u), 0);
    }
    /* tag lengths outside 1..16 are refused, even with the right bytes */
    assert_int_equal(sc_cmac_verify(&k, msg, 40u, mac, 0u), 0);
    assert_int_equal(sc_cmac_verify(&k, msg, 40u, mac, 17u), 0);
}

static void test_ct_equal(void **state)
{
    uint8_t a[33], b[33];
    size_t n, i;
    unsigned bit;
    (void)state;
    for (i = 0; i < sizeof a; ++i) {
        a[i] = b[i] = (uint8_t)(i * 7u + 1u);
    }
    assert_int_equal(sc_ct_equal(a, b, 0u), 1);
    assert_int_equal(sc_ct_equal(NULL, NULL, 0u), 1);
    for (n = 1; n <= sizeof a; ++n) {
        assert_int_equal(sc_ct_equal(a, b, n), 1);
        /* a difference in any byte, in any bit, is seen */
        for (i = 0; i < n; ++i) {
            for (bit = 0; bit < 8u; ++bit) {
                b[i] ^= (uint8_t)(1u << bit);
                assert_int_equal(sc_ct_equal(a, b, n), 0);
                b[i] ^= (uint8_t)(1u << bit);
            }
            b[i] = (uint8_t)~a[i];
            assert_int_equal(sc_ct_equal(a, b, n), 0);
            b[i] = a[i];
        }
        /* bytes beyond n are not compared */
        b[n - 1u] ^= 0xFFu;
        assert_int_equal(sc_ct_equal(a, b, n - 1u), 1);
        b[n - 1u] ^= 0xFFu;
    }
    assert_int_equal(sc_ct_equal(a, NULL, 1u), 0);
    assert_int_equal(sc_ct_equal(NULL, b, 1u), 0);
}

static void test_null_contract(void **state)
{
    uint8_t key[16] = {1}, blk[16], mac[16];
    uint32_t w[4] = {1u, 2u, 3u, 4u};
    sc_aes128 a;
    sc_cmac_key k;
    (void)state;
    sc_aes128_init(NULL, key);
    sc_cmac_init(NULL, key);
    memset(&a, 0xA5, sizeof a);
    sc_aes128_init(&a, NULL);
    assert_int_equal(a.rk[0], 0u);
    assert_int_equal(a.rk[43], 0u);
    memset(&k, 0xA5, sizeof k);
    sc_cmac_init(&k, NULL);
    assert_int_equal(k.k1[0], 0u);
    assert_int_equal(k.k2[15], 0u);
    sc_aes128_init(&a, key);
    memset(blk, 0xA5, sizeof blk);
    sc_aes128_encrypt(NULL, key, blk);
    assert_int_equal(blk[0] | blk[15], 0);
    memset(blk, 0xA5, sizeof blk);
    sc_aes128_encrypt(&a, NULL, blk);
    assert_int_equal(blk[0] | blk[15], 0);
    sc_aes128_encrypt(&a, key, NULL);
    sc_aes128_encrypt_words(&a, NULL);
    sc_aes128_encrypt_words(NULL, w);
    assert_int_equal(w[0] | w[3], 0u);
    sc_cmac_init(&k, key);
    memset(mac, 0xA5, sizeof mac);
    sc_cmac(NULL, key, 16u, mac);
    assert_int_equal(mac[0] | mac[15], 0);
    memset(mac, 0xA5, sizeof mac);
    sc_cmac(&k, NULL, 1u, mac);
    assert_int_equal(mac[0] | mac[15], 0);
    sc_cmac(&k, key, 16u, NULL);
    sc_cmac(&k, key, 16u, mac);
    assert_int_equal(sc_cmac_verify(&k, key, 16u, mac, 16u), 1);
    assert_int_equal(sc_cmac_verify(NULL, key, 16u, mac, 16u), 0);
    assert_int_equal(sc_cmac_verify(&k, NULL, 16u, mac, 16u), 0);
    assert_int_equal(sc_cmac_verify(&k, key, 16u, NULL, 16u), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_from_definition),
        cmocka_unit_test(test_fips197_c1),
        cmocka_unit_test(test_fips197_appendix_a_b),
        cmocka_unit_test(test_word_form_matches_bytes),
        cmocka_unit_test(test_rfc4493_subkeys),
        cmocka_unit_test(test_rfc4493_examples),
        cmocka_unit_test(test_every_length_against_transcription),
        cmocka_unit_test(test_verify_truncated),
        cmocka_unit_test(test_ct_equal),
        cmocka_unit_test(test_null_contract),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
