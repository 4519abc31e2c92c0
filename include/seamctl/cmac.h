/**
 * @file cmac.h
 * @brief AES-128 (FIPS-197, encryption only) and AES-CMAC (RFC 4493, NIST
 *        SP 800-38B): the message authentication under the SecOC layer.
 *
 * Design
 * ------
 * - Pure C99, integer only: no heap, no OS, no clock, no floating point;
 *   caller-owned, fixed-size state (::sc_aes128 176 B, ::sc_cmac_key 208 B);
 *   the code uses memset and memcpy only (check-proto-symbols).
 * - AES: one 1 KiB look-up table in flash (T-table, columns by rotation),
 *   state as four 32-bit little-endian column words (byte i of a block is
 *   byte i mod 4 of column i / 4, so the byte order of the block on the wire
 *   is FIPS-197's). Only encryption exists: CMAC never decrypts.
 * - The key schedule and the subkeys are computed once, by sc_cmac_init();
 *   a MAC of n bytes then costs max(1, ceil(n / 16)) block encryptions.
 * - Tags are truncated SecOC-style: a t-byte tag is the first t bytes of the
 *   16-byte MAC (its most significant bits, RFC 4493 / SP 800-38B).
 *
 * Cost on the Cortex-M4F (instructions executed, measured on the emulated
 * target, docs/firmware.md "Message authentication", `make target-test`,
 * build/target/budget.json "cmac"): see each function. A real M4 needs more
 * cycles than instructions (loads 2 cycles, flash wait states).
 *
 * What is and is not constant-time
 * --------------------------------
 * - sc_ct_equal() (and so the tag compare in sc_cmac_verify()) is constant
 *   time in the data on every CPU: it reads every byte and has no
 *   data-dependent branch or early exit; its time depends on n only.
 * - AES and CMAC have no data-dependent branch; their time depends on the
 *   message length only, EXCEPT for the table look-ups, whose addresses
 *   depend on key and data. On the Cortex-M4 (no data cache; SRAM and
 *   plain flash answer every address in the same time) that is constant
 *   time. A part with a flash cache or accelerator (e.g. ST's ART) or any
 *   host CPU with data caches leaks the look-up addresses through cache
 *   timing to an attacker who shares the cache or can time many
 *   operations (Bernstein 2005, Osvik-Shamir-Tromer 2006): on such a
 *   machine this code protects against a bus attacker, not against another
 *   process on the same CPU.
 * - Nothing here clears key material from memory on its own: the caller
 *   owns the key structs and zeroes them (memset) when done.
 *
 * Failures: none, except a NULL pointer, which each function documents
 * (the outputs are then zeroed, or the answer is "not equal"/"invalid").
 */
#ifndef SEAMCTL_CMAC_H
#define SEAMCTL_CMAC_H

#include <stddef.h>
#include <stdint.h>

/** AES block and key size (bytes); also the CMAC's full tag size. */
#define SC_AES_BLOCK 16u
/** Smallest and largest truncated tag sc_cmac_verify() accepts (bytes). */
#define SC_CMAC_TAG_MIN 1u
/** Largest tag length: the full MAC (bytes). */
#define SC_CMAC_TAG_MAX 16u

/** Expanded AES-128 encryption key: 11 round keys of 4 little-endian column words. */
typedef struct {
    uint32_t rk[44]; /**< round key words, rk[4r..4r+3] = round r (FIPS-197 w[], little-endian bytes) */
} sc_aes128;

/**
 * Expand a 16-byte AES-128 key (FIPS-197 KeyExpansion) into `a`.
 * Cost: fixed (40 key words), once per key; measured: docs/firmware.md.
 * NULL: `a` NULL does nothing; `key` NULL zeroes `a` (an all-zero schedule,
 * which no real key expands to).
 */
void sc_aes128_init(sc_aes128 *a, const uint8_t key[16]);

/**
 * Encrypt one 16-byte block: out = AES-128_K(in). `in` may equal `out`
 * (in place); other overlaps are not allowed.
 * Cost: fixed, one block (measured: budget.json "cmac"."aes_block_instr").
 * NULL: any argument NULL: `out` (if not NULL) is zeroed.
 */
void sc_aes128_encrypt(const sc_aes128 *a, const uint8_t in[16], uint8_t out[16]);

/**
 * Encrypt one block held as four column words, in place: s[c] holds block
 * bytes 4c..4c+3, little-endian (byte 4c in bits 0..7). The word form the
 * CMAC chains in, without a byte copy per block. Cost: as
 * sc_aes128_encrypt() less its loads and stores.
 * NULL: `a` NULL zeroes `s`; `s` NULL does nothing.
 */
void sc_aes128_encrypt_words(const sc_aes128 *a, uint32_t s[4]);

/**
 * Test hook: the T-table (te0[x] = 2S[x] | S[x] << 8 | S[x] << 16 |
 * 3S[x] << 24, S the AES S-box), for the test that derives it from GF(2^8).
 */
extern const uint32_t sc_aes128_te0[256];

/** A CMAC key: the expanded AES key and the RFC 4493 subkeys K1, K2 (208 B). */
typedef struct {
    sc_aes128 aes;  /**< expanded key K */
    uint8_t k1[16]; /**< K1 = dbl(AES_K(0^128)), for a complete last block */
    uint8_t k2[16]; /**< K2 = dbl(K1), for a padded last block */
} sc_cmac_key;

/**
 * Prepare a CMAC key from 16 key bytes: the key expansion and the subkeys
 * (RFC 4493 Generate_Subkey: one block encryption).
 * Cost: sc_aes128_init() + one block + a few dozen instructions (measured:
 * budget.json "cmac"."cmac_init_instr").
 * NULL: `k` NULL does nothing; `key` NULL zeroes `k`.
 */
void sc_cmac_init(sc_cmac_key *k, const uint8_t key[16]);

/**
 * The 16-byte AES-CMAC of msg[0..n) under `k` (RFC 4493 AES-CMAC), any
 * n >= 0 (n = 0: the MAC of the empty message; `msg` may then be NULL).
 * Cost: max(1, ceil(n / 16)) blocks plus a few instructions per word and a
 * fixed part (measured: budget.json "cmac"."cmac32_instr" and
 * "cmac48_instr"); time depends on n only (see the header's note on tables).
 * NULL: `k` NULL, or `msg` NULL with n > 0: `mac` (if not NULL) is zeroed.
 */
void sc_cmac(const sc_cmac_key *k, const uint8_t *msg, size_t n, uint8_t mac[16]);

/**
 * Compare a[0..n) with b[0..n) in time that depends on n only (every byte
 * is read; no early exit, no data-dependent branch).
 * Returns 1 if all n bytes are equal (n = 0: 1), else 0. Cost: O(n).
 * NULL: `a` or `b` NULL with n > 0 returns 0.
 */
int sc_ct_equal(const uint8_t *a, const uint8_t *b, size_t n);

/**
 * Verify a truncated tag: 1 if tag[0..tag_len) equals the first tag_len
 * bytes of sc_cmac(k, msg, n), compared with sc_ct_equal(); else 0.
 * tag_len must be SC_CMAC_TAG_MIN..SC_CMAC_TAG_MAX (1..16; SecOC on CAN FD
 * uses at least 8); any other length returns 0 without computing the MAC.
 * Cost: sc_cmac() of n bytes + the compare of tag_len bytes (measured:
 * budget.json "cmac"."verify48_instr").
 * NULL: `k` or `tag` NULL, or `msg` NULL with n > 0, returns 0.
 */
int sc_cmac_verify(const sc_cmac_key *k, const uint8_t *msg, size_t n, const uint8_t *tag, size_t tag_len);

#endif /* SEAMCTL_CMAC_H */
