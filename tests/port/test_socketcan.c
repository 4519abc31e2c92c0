/* The SocketCAN port against the real kernel.
 * - Failure paths, everywhere: a missing interface, a bad name, a non-CAN
 *   interface ("lo"), a kernel without AF_CAN: clean statuses and a message.
 * - Integration, only where AF_CAN works and the interface $SC_CAN_IF
 *   (default vcan0, MTU 72) exists; otherwise skipped with the reason: two
 *   ports on the same bus, CAN FD frames both ways, receive filters, no echo
 *   of own frames, kernel timestamps in order, receive timeouts. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <net/if.h>
#include <sys/socket.h>
#include <linux/can.h>
#include <cmocka.h>

#include "seamctl/port_socketcan.h"

static const char *can_if(void)
{
    const char *name = getenv("SC_CAN_IF");
    return (name != NULL && name[0] != '\0') ? name : "vcan0";
}

static void expect_dead_port(sc_can_port *port, sc_socketcan *s)
{
    sc_can_frame f;
    memset(&f, 0, sizeof f);
    assert_int_equal(s->fd, -1);
    assert_true(strlen(s->message) > 0u);
    assert_int_equal(port->send(port, &f), SC_ERR_IO);
    assert_int_equal(port->recv(port, &f, 0u), SC_ERR_IO);
    port->close(port);
    port->close(port);
}

static void test_missing_interface(void **state)
{
    sc_socketcan s;
    sc_can_port port;
    sc_socketcan_config cfg = {"nosuchcan7", NULL, 0u, 0u};
    (void)state;
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_NO_INTERFACE);
    printf("  %s\n", s.message);
    assert_non_null(strstr(s.message, "if_nametoindex"));
    expect_dead_port(&port, &s);
}

static void test_bad_names_and_config(void **state)
{
    sc_socketcan s;
    sc_can_port port;
    const uint32_t bad_id = 0x800u;
    uint32_t many[SC_SOCKETCAN_MAX_FILTERS + 1u];
    sc_socketcan_config cfg = {"", NULL, 0u, 0u};
    (void)state;
    memset(many, 0, sizeof many);
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_NO_INTERFACE);
    expect_dead_port(&port, &s);
    cfg.ifname = "a_name_much_longer_than_ifnamsiz";
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_NO_INTERFACE);
    expect_dead_port(&port, &s);
    cfg.ifname = "lo";
    cfg.rx_ids = &bad_id;
    cfg.n_rx_ids = 1u;
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_BAD_CONFIG);
    expect_dead_port(&port, &s);
    cfg.rx_ids = many;
    cfg.n_rx_ids = SC_SOCKETCAN_MAX_FILTERS + 1u;
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_BAD_CONFIG);
    cfg.rx_ids = NULL;
    cfg.n_rx_ids = 1u;
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_NULL_ARG);
    assert_int_equal(sc_socketcan_open(&s, &port, NULL), SC_ERR_NULL_ARG);
    assert_int_equal(sc_socketcan_open(NULL, &port, &cfg), SC_ERR_NULL_ARG);
    expect_dead_port(&port, &s);
    cfg.n_rx_ids = 0u;
    assert_int_equal(sc_socketcan_open(&s, NULL, &cfg), SC_ERR_NULL_ARG);
}

static void test_not_a_can_interface(void **state)
{
    /* "lo" exists everywhere. Without AF_CAN the socket cannot be made
     * (SC_ERR_NO_INTERFACE, saying so); with AF_CAN its MTU (65536) is not
     * CANFD_MTU (SC_ERR_NOT_FD). Either way: no crash, a clean status. */
    sc_socketcan s;
    sc_can_port port;
    sc_socketcan_config cfg = {"lo", NULL, 0u, 0u};
    sc_status st;
    (void)state;
    st = sc_socketcan_open(&s, &port, &cfg);
    printf("  lo: %s: %s\n", sc_status_name(st), s.message);
    if (st == SC_ERR_NO_INTERFACE) {
        assert_true(s.last_errno == EAFNOSUPPORT || s.last_errno == EPROTONOSUPPORT);
        assert_non_null(strstr(s.message, "SocketCAN"));
    } else {
        assert_int_equal(st, SC_ERR_NOT_FD);
        assert_non_null(strstr(s.message, "MTU"));
    }
    expect_dead_port(&port, &s);
}

/* ---- integration on a real (virtual) bus ------------------------------------ */

static int have_af_can(void)
{
    const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return 0;
    }
    (void)close(fd);
    return 1;
}

static int bus_setup(void **state)
{
    static char reason[160];
    (void)state;
    if (!have_af_can()) {
        (void)snprintf(reason, sizeof reason, "AF_CAN unsupported by this kernel (%s)", strerror(errno));
        *state = reason;
    } else if (if_nametoindex(can_if()) == 0u) {
        (void)snprintf(reason, sizeof reason, "no interface %s (create it: ip link add dev %s type vcan; "
                       "ip link set %s mtu 72 up)", can_if(), can_if(), can_if());
        *state = reason;
    } else {
        *state = NULL;
    }
    return 0;
}

#define SKIP_WITHOUT_BUS(state)                                 \
    do {                                                        \
        if (*(state) != NULL) {                                 \
            printf("  [skip] %s\n", (const char *)*(state));    \
            skip();                                             \
        }                                                       \
    } while (0)

static uint64_t now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static uint64_t mono_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static void open_or_fail(sc_socketcan *s, sc_can_port *p, const uint32_t *ids, uint32_t n)
{
    sc_socketcan_config cfg;
    sc_status st;
    cfg.ifname = can_if();
    cfg.rx_ids = ids;
    cfg.n_rx_ids = n;
    cfg.send_timeout_us = 0u;
    st = sc_socketcan_open(s, p, &cfg);
    if (st != SC_OK) {
        fail_msg("open %s: %s: %s", cfg.ifname, sc_status_name(st), s->message);
    }
}

static sc_can_frame fd_frame(uint32_t id, uint8_t len, uint8_t seed)
{
    sc_can_frame f;
    unsigned k;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    for (k = 0; k < len; ++k) {
        f.data[k] = (uint8_t)(seed ^ (k * 29u));
    }
    return f;
}

static void drain(sc_can_port *p)
{
    sc_can_frame f;
    while (p->recv(p, &f, 0u) == SC_OK) {
    }
}

static void test_bus_fd_frames_filters_timestamps(void **state)
{
    static const uint32_t b_ids[2] = {0x100u, 0x110u};
    sc_socketcan sa, sb;
    sc_can_port a, b;
    sc_can_frame f, got;
    uint64_t last_ts = 0u, t0;
    unsigned i;
    SKIP_WITHOUT_BUS(state);
    open_or_fail(&sa, &a, NULL, 0u);    /* a: every standard ID */
    open_or_fail(&sb, &b, b_ids, 2u);   /* b: JOINT_STATE and FT_SENSOR only */
    drain(&a);
    drain(&b);
    t0 = now_ns();
    for (i = 0; i < 50u; ++i) {
        f = fd_frame(0x080u, 20u, (uint8_t)i);      /* filtered out at b */
        assert_int_equal(a.send(&a, &f), SC_OK);
        f = fd_frame(0x100u, 48u, (uint8_t)i);
        assert_int_equal(a.send(&a, &f), SC_OK);
        f = fd_frame(0x110u, 24u, (uint8_t)i);
        assert_int_equal(a.send(&a, &f), SC_OK);
        /* b receives exactly 0x100 then 0x110, in order, with their bytes */
        assert_int_equal(b.recv(&b, &got, 100000u), SC_OK);
        assert_int_equal(got.id, 0x100u);
        assert_int_equal(got.len, 48u);
        assert_true((got.flags & SC_CAN_FLAG_FD) != 0u);
        f = fd_frame(0x100u, 48u, (uint8_t)i);
        assert_memory_equal(got.data, f.data, 48u);
        assert_true(got.timestamp_ns >= last_ts);
        last_ts = got.timestamp_ns;
        assert_int_equal(b.recv(&b, &got, 100000u), SC_OK);
        assert_int_equal(got.id, 0x110u);
        assert_int_equal(got.len, 24u);
        assert_true(got.timestamp_ns >= last_ts);
        last_ts = got.timestamp_ns;
    }
    /* timestamps are wall-clock (CLOCK_REALTIME base) and recent */
    assert_true(last_ts + 1000000000u >= t0 && last_ts <= now_ns() + 1000000000u);
    /* nothing else for b, and a never hears its own 150 frames */
    assert_int_equal(b.recv(&b, &got, 0u), SC_ERR_TIMEOUT);
    assert_int_equal(a.recv(&a, &got, 20000u), SC_ERR_TIMEOUT);
    /* the other direction, and a classic frame */
    f = fd_frame(0x200u, 32u, 1u);
    assert_int_equal(b.send(&b, &f), SC_OK);
    f = fd_frame(0x300u, 8u, 2u);
    f.flags = 0u;
    assert_int_equal(b.send(&b, &f), SC_OK);
    assert_int_equal(a.recv(&a, &got, 100000u), SC_OK);
    assert_int_equal(got.id, 0x200u);
    assert_int_equal(got.len, 32u);
    assert_int_equal(a.recv(&a, &got, 100000u), SC_OK);
    assert_int_equal(got.id, 0x300u);
    assert_int_equal(got.flags & SC_CAN_FLAG_FD, 0u);
    assert_memory_equal(got.data, f.data, 8u);
    assert_true(sa.sent == 150u && sb.received == 100u);
    a.close(&a);
    b.close(&b);
}

static void test_bus_recv_timeout(void **state)
{
    sc_socketcan s;
    sc_can_port p;
    sc_can_frame f;
    uint64_t t0, dt;
    SKIP_WITHOUT_BUS(state);
    open_or_fail(&s, &p, (const uint32_t[]){0x7FEu}, 1u);
    t0 = mono_us();
    assert_int_equal(p.recv(&p, &f, 20000u), SC_ERR_TIMEOUT);
    dt = mono_us() - t0;
    assert_true(dt >= 19000u && dt < 200000u);
    t0 = mono_us();
    assert_int_equal(p.recv(&p, &f, 0u), SC_ERR_TIMEOUT);
    assert_true(mono_us() - t0 < 10000u);
    f = fd_frame(0x800u, 8u, 0u);
    assert_int_equal(p.send(&p, &f), SC_ERR_BAD_FRAME);
    p.close(&p);
    assert_int_equal(p.recv(&p, &f, 0u), SC_ERR_IO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_missing_interface),
        cmocka_unit_test(test_bad_names_and_config),
        cmocka_unit_test(test_not_a_can_interface),
        cmocka_unit_test_setup(test_bus_fd_frames_filters_timestamps, bus_setup),
        cmocka_unit_test_setup(test_bus_recv_timeout, bus_setup),
    };
    return cmocka_run_group_tests_name("port_socketcan", tests, NULL, NULL);
}
