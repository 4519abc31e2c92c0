/* E2E protection: the CRC against its published check value and against an
 * independent bit-by-bit reference, the error-detection guarantees the
 * polynomial gives (every 1- and 2-bit error, also in the ID), and the
 * alive-counter classification including the wrap at 255. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "seamctl/protocol.h"

/* Reference CRC-16/CCITT-FALSE: the textbook shift register, one bit at a
 * time, from register value crc. */
static uint16_t ref_crc_from(uint16_t crc, const uint8_t *p, size_t n)
{
    size_t i;
    int b;
    for (i = 0; i < n; ++i) {
        crc = (uint16_t)(crc ^ (uint16_t)((unsigned)p[i] << 8));
        for (b = 0; b < 8; ++b) {
            const unsigned top = crc & 0x8000u;
            crc = (uint16_t)((unsigned)crc << 1);
            if (top) {
                crc = (uint16_t)(crc ^ 0x1021u);
            }
        }
    }
    return crc;
}

static uint16_t ref_crc(const uint8_t *p, size_t n)
{
    return ref_crc_from(0xFFFFu, p, n);
}

static uint64_t rng_state = 0x9E3779B97F4A7C15u;
static uint8_t rnd8(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return (uint8_t)((z ^ (z >> 31)) & 0xFFu);
}

static void test_crc_check_value(void **state)
{
    const uint8_t msg[] = "123456789";
    (void)state;
    assert_int_equal(sc_crc16_ccitt(0xFFFFu, msg, 9u), 0x29B1u);
    assert_int_equal(ref_crc(msg, 9u), 0x29B1u);
    /* empty input leaves the register alone; NULL with n = 0 is allowed */
    assert_int_equal(sc_crc16_ccitt(0xFFFFu, msg, 0u), 0xFFFFu);
    assert_int_equal(sc_crc16_ccitt(0x1234u, NULL, 0u), 0x1234u);
    /* incremental = one-shot */
    assert_int_equal(sc_crc16_ccitt(sc_crc16_ccitt(0xFFFFu, msg, 4u), msg + 4, 5u), 0x29B1u);
}

static void test_crc_matches_reference(void **state)
{
    uint8_t buf[66];
    unsigned n, trial;
    (void)state;
    for (trial = 0; trial < 200u; ++trial) {
        for (n = 0; n < sizeof buf; ++n) {
            buf[n] = rnd8();
        }
        for (n = 0; n <= 64u; ++n) {
            assert_int_equal(sc_crc16_ccitt(0xFFFFu, buf, n), ref_crc(buf, n));
        }
    }
}

/* One byte from every register high byte with every byte value: each of the
 * 256 table entries (index (crc >> 8) ^ byte) reached 256 times, the low
 * byte of the register random. */
static void test_crc_every_table_entry(void **state)
{
    unsigned hi, b;
    (void)state;
    for (hi = 0; hi < 256u; ++hi) {
        for (b = 0; b < 256u; ++b) {
            const uint16_t crc = (uint16_t)((hi << 8) | rnd8());
            const uint8_t byte = (uint8_t)b;
            assert_int_equal(sc_crc16_ccitt(crc, &byte, 1u), ref_crc_from(crc, &byte, 1u));
        }
    }
}

static void test_frame_crc_covers_id_then_payload(void **state)
{
    uint8_t data[SC_CAN_MAX_LEN];
    uint8_t ref[2 + SC_CAN_MAX_LEN];
    const uint32_t ids[] = {0x000u, 0x080u, 0x100u, 0x340u, 0x7FFu};
    const uint8_t lens[] = {0u, 1u, 2u, 8u, 12u, 20u, 48u, 64u};
    unsigned i, j, k;
    (void)state;
    for (k = 0; k < sizeof data; ++k) {
        data[k] = rnd8();
    }
    for (i = 0; i < sizeof ids / sizeof ids[0]; ++i) {
        for (j = 0; j < sizeof lens; ++j) {
            const uint8_t len = lens[j];
            const size_t covered = len >= 2u ? (size_t)len - 2u : 0u;
            ref[0] = (uint8_t)(ids[i] & 0xFFu);
            ref[1] = (uint8_t)(ids[i] >> 8);
            memcpy(ref + 2, data, covered);
            assert_int_equal(sc_e2e_crc(ids[i], data, len), ref_crc(ref, 2u + covered));
        }
    }
}

static void fill_frame(sc_can_frame *f, uint32_t id, uint8_t len)
{
    unsigned k;
    memset(f, 0, sizeof *f);
    f->id = id;
    f->len = len;
    f->flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    for (k = 0; k < len; ++k) {
        f->data[k] = rnd8();
    }
}

static void flip(sc_can_frame *f, unsigned bit)
{
    /* bits 0..15: the CRC's view of the ID (low byte, high byte); then payload */
    if (bit < 16u) {
        f->id ^= 1u << bit;
    } else {
        f->data[(bit - 16u) / 8u] ^= (uint8_t)(1u << ((bit - 16u) % 8u));
    }
}

static void test_seal_verify_and_detection(void **state)
{
    sc_can_frame f, g;
    unsigned a, b, nbits;
    (void)state;
    fill_frame(&f, 0x100u, 48u);
    assert_int_equal(sc_e2e_seal(&f), SC_OK);
    assert_int_equal(sc_e2e_verify(&f), SC_OK);
    /* stored little-endian in the last two bytes */
    {
        const uint16_t crc = sc_e2e_crc(f.id, f.data, f.len);
        assert_int_equal(f.data[46], crc & 0xFFu);
        assert_int_equal(f.data[47], crc >> 8);
    }
    /* Every single- and double-bit error in the 11 ID bits and all 48 payload
     * bytes (CRC included) is detected: the CCITT polynomial has Hamming
     * distance 4 at these lengths. ID bits 11..15 are not part of a CAN ID. */
    nbits = 16u + 8u * f.len;
    for (a = 0; a < nbits; ++a) {
        if (a >= 11u && a < 16u) {
            continue;
        }
        g = f;
        flip(&g, a);
        assert_int_equal(sc_e2e_verify(&g), SC_ERR_CRC);
        for (b = a + 1u; b < nbits; ++b) {
            if (b >= 11u && b < 16u) {
                continue;
            }
            g = f;
            flip(&g, a);
            flip(&g, b);
            if (sc_e2e_verify(&g) != SC_ERR_CRC) {
                fail_msg("double-bit error %u,%u not detected", a, b);
            }
        }
    }
}

static void test_seal_verify_bad_args(void **state)
{
    sc_can_frame f;
    (void)state;
    fill_frame(&f, 0x300u, 1u);
    assert_int_equal(sc_e2e_seal(&f), SC_ERR_BAD_FRAME);
    assert_int_equal(sc_e2e_verify(&f), SC_ERR_BAD_FRAME);
    f.len = 65u;
    assert_int_equal(sc_e2e_seal(&f), SC_ERR_BAD_FRAME);
    assert_int_equal(sc_e2e_verify(&f), SC_ERR_BAD_FRAME);
    assert_int_equal(sc_e2e_seal(NULL), SC_ERR_NULL_ARG);
    assert_int_equal(sc_e2e_verify(NULL), SC_ERR_NULL_ARG);
    /* the shortest protected frame: two bytes, CRC over the ID only */
    fill_frame(&f, 0x123u, 2u);
    assert_int_equal(sc_e2e_seal(&f), SC_OK);
    assert_int_equal(sc_e2e_verify(&f), SC_OK);
}

static void test_tx_counter_wraps(void **state)
{
    sc_e2e_tx tx;
    unsigned i;
    (void)state;
    sc_e2e_tx_init(&tx);
    for (i = 0; i < 600u; ++i) {
        assert_int_equal(sc_e2e_tx_next(&tx), i % 256u);
    }
    assert_int_equal(sc_e2e_tx_next(NULL), 0u);
    sc_e2e_tx_init(NULL);
}

static void test_rx_sequence_and_wrap(void **state)
{
    sc_e2e_rx rx;
    unsigned i;
    (void)state;
    sc_e2e_rx_init(&rx);
    assert_int_equal(sc_e2e_check(&rx, 250u), SC_E2E_FIRST);
    /* 251 .. 255, 0 .. 9: all in order across the wrap */
    for (i = 251u; i < 256u + 10u; ++i) {
        assert_int_equal(sc_e2e_check(&rx, (uint8_t)(i & 0xFFu)), SC_E2E_OK);
        assert_int_equal(rx.lost, 0u);
    }
    assert_int_equal(rx.last, 9u);
    assert_int_equal(rx.lost_total, 0u);
    assert_int_equal(sc_e2e_verdict_status(SC_E2E_FIRST), SC_OK);
    assert_int_equal(sc_e2e_verdict_status(SC_E2E_OK), SC_OK);
}

static void test_rx_repeat_and_skip(void **state)
{
    sc_e2e_rx rx;
    (void)state;
    sc_e2e_rx_init(&rx);
    assert_int_equal(sc_e2e_check(&rx, 10u), SC_E2E_FIRST);
    /* the same counter again: stale data, the reference does not move */
    assert_int_equal(sc_e2e_check(&rx, 10u), SC_E2E_REPEATED);
    assert_int_equal(rx.last, 10u);
    assert_int_equal(sc_e2e_check(&rx, 11u), SC_E2E_OK);
    /* 12 and 13 lost */
    assert_int_equal(sc_e2e_check(&rx, 14u), SC_E2E_SKIPPED);
    assert_int_equal(rx.lost, 2u);
    assert_int_equal(rx.last, 14u);
    assert_int_equal(sc_e2e_check(&rx, 15u), SC_E2E_OK);
    assert_int_equal(rx.lost, 0u);
    /* across the wrap: 16..255 and 0..2 lost = 243 frames */
    assert_int_equal(sc_e2e_check(&rx, 3u), SC_E2E_SKIPPED);
    assert_int_equal(rx.lost, 243u);
    /* going back by one looks like 254 lost frames (e.g. a restarted sender) */
    assert_int_equal(sc_e2e_check(&rx, 2u), SC_E2E_SKIPPED);
    assert_int_equal(rx.lost, 254u);
    assert_int_equal(rx.lost_total, 2u + 243u + 254u);
    assert_int_equal(rx.skipped_total, 3u);
    assert_int_equal(rx.repeated_total, 1u);
    assert_int_equal(sc_e2e_verdict_status(SC_E2E_REPEATED), SC_ERR_COUNTER);
    assert_int_equal(sc_e2e_verdict_status(SC_E2E_SKIPPED), SC_ERR_COUNTER);
    /* reset: the next frame is FIRST again */
    sc_e2e_rx_init(&rx);
    assert_int_equal(sc_e2e_check(&rx, 77u), SC_E2E_FIRST);
    assert_int_equal(rx.lost_total, 0u);
    assert_int_equal(sc_e2e_check(NULL, 1u), SC_E2E_FIRST);
    sc_e2e_rx_init(NULL);
}

static void test_rx_every_gap(void **state)
{
    /* from every start value, every gap d = 0..255 gives the documented verdict */
    unsigned start, d;
    (void)state;
    for (start = 0; start < 256u; ++start) {
        for (d = 0; d < 256u; ++d) {
            sc_e2e_rx rx;
            sc_e2e_verdict v;
            sc_e2e_rx_init(&rx);
            (void)sc_e2e_check(&rx, (uint8_t)start);
            v = sc_e2e_check(&rx, (uint8_t)((start + d) & 0xFFu));
            if (d == 0u) {
                assert_int_equal(v, SC_E2E_REPEATED);
            } else if (d == 1u) {
                assert_int_equal(v, SC_E2E_OK);
            } else {
                assert_int_equal(v, SC_E2E_SKIPPED);
                assert_int_equal(rx.lost, d - 1u);
            }
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_crc_matches_reference),
        cmocka_unit_test(test_crc_every_table_entry),
        cmocka_unit_test(test_frame_crc_covers_id_then_payload),
        cmocka_unit_test(test_seal_verify_and_detection),
        cmocka_unit_test(test_seal_verify_bad_args),
        cmocka_unit_test(test_tx_counter_wraps),
        cmocka_unit_test(test_rx_sequence_and_wrap),
        cmocka_unit_test(test_rx_repeat_and_skip),
        cmocka_unit_test(test_rx_every_gap),
    };
    return cmocka_run_group_tests_name("protocol_e2e", tests, NULL, NULL);
}
