/**
 * @file cmac.h
 * @brief AES-128 (FIPS-197, encryption only) and AES-CMAC (RFC 4493, NIST
 *        SP 800-38B): the message authentication under the SecOC layer.
 *
 * Design
 * ------
 * - Pure C99, integer only: no heap, no OS, no clock, no floating point;
 *   caller-owned, fixed-size state (::sc_aes128 176 B, ::sc_cmac_key 208 B);
 *   the code uses memset and memcpy only (check-proto-symbols). Stack: at
 *   most 152 B (sc_cmac_verify -> sc_cmac -> sc_aes128_encrypt_words,
 *   gcc -fstack-usage of the M4 build).
 * - AES: one 1 KiB look-up table in flash (T-table, columns by rotation),
 *   state as four 32-bit little-endian column words (byte i of a block is
 *   byte i mod 4 of column i / 4, so the byte order of the block on the wire
 *   is FIPS-197's). Only encryption exists: CMAC never decrypts.
 * - The key schedule and the subkeys are computed once, by sc_cmac_init();
 *   a MAC of n bytes then costs max(1, ceil(n / 16)) block encryptions.
 * - Tags are truncated SecOC-style: a t-byte tag is the first t bytes of the
 *   16-byte MAC (its most significant bits, RFC 4493 / SP 800-38B).
 *
 * Cost on the Cortex-M4F: instructions executed, the largest over random
 * keys and messages, measured on the emulated target at -O2 on 2026-12-18
 * (docs/firmware.md "Message authentication"; `make target-test` writes
 * them to build/target/budget.json "cmac"); see each function. A real M4
 * needs more cycles than instructions (loads 2 cycles, flash wait states).
 * Flash: 1 808 B (aes128.c, 1 KiB of it the table) + 432 B (cmac.c).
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
 * - Key material: the caller owns the key structs and zeroes them when
 *   done. Intermediate values on the stack (L, the chaining value, the MAC
 *   inside sc_cmac_verify) are not reliably cleared (a compiler may drop a
 *   dead store); this code does not defend against reading the stack.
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
 * Cost: fixed (40 key words), once per key; on the M4 part of
 * sc_cmac_init()'s 1 247 instructions.
 * NULL: `a` NULL does nothing; `key` NULL zeroes `a` (an all-zero schedule,
 * which no real key expands to).
 */
void sc_aes128_init(sc_aes128 *a, const uint8_t key[16]);

/**
 * Encrypt one 16-byte block: out = AES-128_K(in). `in` may equal `out`
 * (in place); other overlaps are not allowed.
 * Cost: fixed, one block: 675 instructions on the M4.
 * NULL: any argument NULL: `out` (if not NULL) is zeroed.
 */
void sc_aes128_encrypt(const sc_aes128 *a, const uint8_t in[16], uint8_t out[16]);

/**
 * Encrypt one block held as four column words, in place: s[c] holds block
 * bytes 4c..4c+3, little-endian (byte 4c in bits 0..7). The word form the
 * CMAC chains in, without a byte copy per block. Cost: fixed; each CMAC
 * block after the first adds 650 instructions on the M4 (this and the
 * chaining).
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
 * Cost: fixed, 1 247 instructions on the M4 (sc_aes128_init() + one block +
 * the two doublings).
 * NULL: `k` NULL does nothing; `key` NULL zeroes `k`.
 */
void sc_cmac_init(sc_cmac_key *k, const uint8_t key[16]);

/**
 * The 16-byte AES-CMAC of msg[0..n) under `k` (RFC 4493 AES-CMAC), any
 * n >= 0 (n = 0: the MAC of the empty message; `msg` may then be NULL).
 * Cost: max(1, ceil(n / 16)) blocks; on the M4 at most 761 instructions
 * for 0..16 bytes plus 650 per further block (n = 32: 1 362, n = 48:
 * 2 012; a complete last block is cheaper than a padded one). The count
 * depends on n only (tests/target; see the header's note on tables).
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
 * Cost: sc_cmac() of n bytes + the compare: n = 48 with an 8-byte tag is
 * 2 083 instructions on the M4; the same for a right and a wrong tag.
 * NULL: `k` or `tag` NULL, or `msg` NULL with n > 0, returns 0.
 */
int sc_cmac_verify(const sc_cmac_key *k, const uint8_t *msg, size_t n, const uint8_t *tag, size_t tag_len);

#endif /* SEAMCTL_CMAC_H */
