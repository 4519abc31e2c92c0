/* The in-process loopback port pair and sc_can_fd_len(). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "seamctl/port_loopback.h"

static sc_loopback lb; /* ~10 KiB: static, as the header advises */

static sc_can_frame make(uint32_t id, uint8_t len, uint8_t seed)
{
    sc_can_frame f;
    unsigned k;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.flags = len > 8u ? (uint8_t)(SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS) : 0u;
    for (k = 0; k < len && k < SC_CAN_MAX_LEN; ++k) {
        f.data[k] = (uint8_t)(seed + 7u * k);
    }
    return f;
}

static void test_fd_len(void **state)
{
    unsigned len;
    (void)state;
    for (len = 0; len < 256u; ++len) {
        const uint8_t r = sc_can_fd_len((uint8_t)len);
        uint8_t expect;
        if (len <= 8u) expect = (uint8_t)len;
        else if (len <= 12u) expect = 12u;
        else if (len <= 16u) expect = 16u;
        else if (len <= 20u) expect = 20u;
        else if (len <= 24u) expect = 24u;
        else if (len <= 32u) expect = 32u;
        else if (len <= 48u) expect = 48u;
        else expect = 64u;
        assert_int_equal(r, expect);
        /* idempotent: a valid length maps to itself */
        assert_int_equal(sc_can_fd_len(r), r);
    }
}

static void test_pair_crosses_over_and_keeps_order(void **state)
{
    sc_can_port a, b;
    sc_can_frame f, g;
    unsigned i;
    (void)state;
    assert_int_equal(sc_loopback_init(&lb, &a, &b), SC_OK);
    for (i = 0; i < 10u; ++i) {
        sc_loopback_set_time(&lb, 1000u + i);
        f = make(0x100u + i, 48u, (uint8_t)i);
        assert_int_equal(a.send(&a, &f), SC_OK);
    }
    g = make(0x080u, 20u, 99u);
    assert_int_equal(b.send(&b, &g), SC_OK);
    assert_int_equal(sc_loopback_pending(&b), 10u);
    assert_int_equal(sc_loopback_pending(&a), 1u);
    for (i = 0; i < 10u; ++i) {
        sc_can_frame expect = make(0x100u + i, 48u, (uint8_t)i);
        assert_int_equal(b.recv(&b, &f, 0u), SC_OK);
        assert_int_equal(f.id, expect.id);
        assert_int_equal(f.len, 48u);
        assert_int_equal(f.flags, SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS);
        assert_memory_equal(f.data, expect.data, 48u);
        assert_true(f.timestamp_ns == 1000u + i);
    }
    /* the sender never hears itself; empty means an immediate timeout */
    assert_int_equal(b.recv(&b, &f, 1000000u), SC_ERR_TIMEOUT);
    assert_int_equal(a.recv(&a, &f, 0u), SC_OK);
    assert_int_equal(f.id, 0x080u);
    assert_int_equal(a.recv(&a, &f, 0u), SC_ERR_TIMEOUT);
    assert_int_equal(lb.end[0].sent, 10u);
    assert_int_equal(lb.end[1].received, 10u);
}

static void test_bounded_capacity(void **state)
{
    sc_can_port a, b;
    sc_can_frame f;
    unsigned i;
    (void)state;
    assert_int_equal(sc_loopback_init(&lb, &a, &b), SC_OK);
    f = make(0x110u, 24u, 1u);
    for (i = 0; i < SC_LOOPBACK_CAPACITY; ++i) {
        assert_int_equal(a.send(&a, &f), SC_OK);
    }
    assert_int_equal(a.send(&a, &f), SC_ERR_IO);
    assert_int_equal(lb.end[0].overflows, 1u);
    assert_int_equal(sc_loopback_pending(&b), SC_LOOPBACK_CAPACITY);
    /* the other direction is independent */
    assert_int_equal(b.send(&b, &f), SC_OK);
    assert_int_equal(b.recv(&b, &f, 0u), SC_OK);
    assert_int_equal(a.send(&a, &f), SC_OK);
    /* drain: wraps around the ring correctly */
    for (i = 0; i < SC_LOOPBACK_CAPACITY; ++i) {
        assert_int_equal(b.recv(&b, &f, 0u), SC_OK);
    }
    assert_int_equal(b.recv(&b, &f, 0u), SC_ERR_TIMEOUT);
}

static void test_invalid_frames_refused(void **state)
{
    sc_can_port a, b;
    sc_can_frame f;
    (void)state;
    assert_int_equal(sc_loopback_init(&lb, &a, &b), SC_OK);
    f = make(0x800u, 8u, 0u);
    assert_int_equal(a.send(&a, &f), SC_ERR_BAD_FRAME);            /* not an 11-bit ID */
    f = make(0x100u, 9u, 0u);
    f.flags = SC_CAN_FLAG_FD;
    assert_int_equal(a.send(&a, &f), SC_ERR_BAD_FRAME);            /* 9 is no CAN FD length */
    f = make(0x100u, 12u, 0u);
    f.flags = 0u;
    assert_int_equal(a.send(&a, &f), SC_ERR_BAD_FRAME);            /* > 8 bytes needs FD */
    f = make(0x100u, 8u, 0u);
    f.flags = SC_CAN_FLAG_BRS;
    assert_int_equal(a.send(&a, &f), SC_ERR_BAD_FRAME);            /* BRS needs FD */
    f = make(0x100u, 8u, 0u);
    f.flags = SC_CAN_FLAG_ERR;
    assert_int_equal(a.send(&a, &f), SC_ERR_BAD_FRAME);            /* error frames are not sent */
    f = make(0x100u, 65u, 0u);
    f.flags = SC_CAN_FLAG_FD;
    assert_int_equal(a.send(&a, &f), SC_ERR_BAD_FRAME);
    assert_int_equal(sc_loopback_pending(&b), 0u);
    f = make(0x7FFu, 8u, 0u);                                       /* classic 8-byte frame */
    assert_int_equal(a.send(&a, &f), SC_OK);
    assert_int_equal(a.send(&a, NULL), SC_ERR_IO);
    assert_int_equal(b.recv(&b, NULL, 0u), SC_ERR_IO);
    assert_int_equal(b.recv(&b, &f, 0u), SC_OK);
    assert_int_equal(f.flags, 0u);
}

static void test_filters(void **state)
{
    sc_can_port a, b, other;
    sc_can_frame f;
    const uint32_t ids[2] = {0x100u, 0x110u};
    uint32_t many[SC_LOOPBACK_MAX_FILTERS + 1u];
    const uint32_t bad_id = 0x800u;
    (void)state;
    memset(many, 0, sizeof many);
    assert_int_equal(sc_loopback_init(&lb, &a, &b), SC_OK);
    assert_int_equal(sc_loopback_set_filter(&b, ids, 2u), SC_OK);
    f = make(0x080u, 20u, 0u);
    assert_int_equal(a.send(&a, &f), SC_OK);                        /* dropped by b's filter */
    f = make(0x110u, 24u, 0u);
    assert_int_equal(a.send(&a, &f), SC_OK);
    f = make(0x100u, 48u, 0u);
    assert_int_equal(a.send(&a, &f), SC_OK);
    assert_int_equal(sc_loopback_pending(&b), 2u);
    assert_int_equal(lb.end[1].filtered, 1u);
    assert_int_equal(b.recv(&b, &f, 0u), SC_OK);
    assert_int_equal(f.id, 0x110u);
    assert_int_equal(b.recv(&b, &f, 0u), SC_OK);
    assert_int_equal(f.id, 0x100u);
    /* n = 0: everything again */
    assert_int_equal(sc_loopback_set_filter(&b, NULL, 0u), SC_OK);
    f = make(0x080u, 20u, 0u);
    assert_int_equal(a.send(&a, &f), SC_OK);
    assert_int_equal(sc_loopback_pending(&b), 1u);
    /* bad filters leave the old one in place */
    assert_int_equal(sc_loopback_set_filter(&b, many, SC_LOOPBACK_MAX_FILTERS + 1u), SC_ERR_BAD_CONFIG);
    assert_int_equal(sc_loopback_set_filter(&b, &bad_id, 1u), SC_ERR_BAD_CONFIG);
    assert_int_equal(sc_loopback_set_filter(&b, NULL, 1u), SC_ERR_NULL_ARG);
    assert_int_equal(sc_loopback_set_filter(NULL, ids, 1u), SC_ERR_NULL_ARG);
    memset(&other, 0, sizeof other);
    assert_int_equal(sc_loopback_set_filter(&other, ids, 1u), SC_ERR_BAD_CONFIG);
    assert_int_equal(sc_loopback_pending(&other), 0u);
    assert_int_equal(lb.end[1].n_filters, 0u);
}

static void test_bus_off_injection(void **state)
{
    sc_can_port a, b;
    sc_can_frame f = make(0x100u, 48u, 3u);
    (void)state;
    assert_int_equal(sc_loopback_init(&lb, &a, &b), SC_OK);
    assert_int_equal(a.send(&a, &f), SC_OK);
    sc_loopback_set_bus_off(&lb, 1);
    assert_int_equal(a.send(&a, &f), SC_ERR_BUS_OFF);
    assert_int_equal(b.recv(&b, &f, 0u), SC_ERR_BUS_OFF);
    sc_loopback_set_bus_off(&lb, 0);
    assert_int_equal(b.recv(&b, &f, 0u), SC_OK);                   /* the frame queued before survives */
    assert_int_equal(b.recv(&b, &f, 0u), SC_ERR_TIMEOUT);
}

static void test_close(void **state)
{
    sc_can_port a, b;
    sc_can_frame f = make(0x100u, 48u, 3u);
    (void)state;
    assert_int_equal(sc_loopback_init(&lb, &a, &b), SC_OK);
    assert_int_equal(a.send(&a, &f), SC_OK);
    b.close(&b);
    assert_int_equal(sc_loopback_pending(&b), 0u);                 /* queued frames discarded */
    assert_int_equal(b.recv(&b, &f, 0u), SC_ERR_IO);
    assert_int_equal(b.send(&b, &f), SC_ERR_IO);
    assert_int_equal(a.send(&a, &f), SC_OK);                       /* nobody listens: the bus takes it */
    b.close(&b);                                                   /* twice is harmless */
    a.close(&a);
    assert_int_equal(sc_loopback_init(NULL, &a, &b), SC_ERR_NULL_ARG);
    assert_int_equal(sc_loopback_init(&lb, NULL, &b), SC_ERR_NULL_ARG);
    sc_loopback_set_time(NULL, 1u);
    sc_loopback_set_bus_off(NULL, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fd_len),
        cmocka_unit_test(test_pair_crosses_over_and_keeps_order),
        cmocka_unit_test(test_bounded_capacity),
        cmocka_unit_test(test_invalid_frames_refused),
        cmocka_unit_test(test_filters),
        cmocka_unit_test(test_bus_off_injection),
        cmocka_unit_test(test_close),
    };
    return cmocka_run_group_tests_name("port_loopback", tests, NULL, NULL);
}
