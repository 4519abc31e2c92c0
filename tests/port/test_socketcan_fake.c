/* The SocketCAN port against a fake kernel: the socket system calls are
 * replaced at link time (ld --wrap=socket, ... see src/port/module.mk), so
 * these tests reach what neither this machine nor a vcan can show: the exact
 * socket set-up (MTU checked before CAN FD is switched on, filters, error
 * mask, no own echo, timestamps), a full transmit queue, bus-off and restart
 * error frames, kernel timestamps and drop counts in control messages, and a
 * signal interrupting the wait. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <errno.h>
#include <poll.h>
#include <stdint.h>
#include <string.h>
#include <time.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <cmocka.h>

#include "seamctl/port_socketcan.h"

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

/* ---- the fake kernel ---------------------------------------------------------- */
#define FAKE_FD 42
#define FAKE_IFINDEX 7
#define MAX_RX 16

typedef struct {
    struct canfd_frame frame;
    size_t size;          /* CANFD_MTU or CAN_MTU */
    int64_t ts_sec, ts_nsec; /* -1: no timestamp control message */
    int64_t dropped;      /* -1: no SO_RXQ_OVFL control message */
} fake_rx;

static struct {
    int socket_errno;     /* socket() fails with this if non-zero */
    int mtu;
    int if_flags;
    int setsockopt_fail_name; /* option name that fails (0: none) */
    int fd_frames_set;        /* CAN_RAW_FD_FRAMES = 1 seen */
    int mtu_read_before_fd;   /* SIOCGIFMTU happened before CAN_RAW_FD_FRAMES */
    int mtu_read;
    struct can_filter filters[SC_SOCKETCAN_MAX_FILTERS + 1];
    unsigned n_filters;
    can_err_mask_t err_mask;
    int recv_own;
    int timestamps;
    int rxq_ovfl;
    int bound_ifindex;
    int closed;
    /* send */
    int send_errno;       /* fail sends with this errno ... */
    int send_fail_count;  /* ... this many times (-1: always) */
    struct canfd_frame sent[8];
    size_t sent_size[8];
    unsigned n_sent;
    unsigned send_calls;
    /* receive */
    fake_rx rx[MAX_RX];
    unsigned rx_head, rx_count;
    int ppoll_eintr;
} k;

static void fake_reset(void)
{
    memset(&k, 0, sizeof k);
    k.mtu = (int)CANFD_MTU;
    k.if_flags = IFF_UP | IFF_RUNNING;
    k.recv_own = -1;
}

unsigned __wrap_if_nametoindex(const char *name);
unsigned __wrap_if_nametoindex(const char *name)
{
    if (strcmp(name, "fcan0") == 0) {
        return FAKE_IFINDEX;
    }
    errno = ENODEV;
    return 0u;
}

int __wrap_socket(int domain, int type, int protocol);
int __wrap_socket(int domain, int type, int protocol)
{
    if (k.socket_errno != 0) {
        errno = k.socket_errno;
        return -1;
    }
    assert_int_equal(domain, PF_CAN);
    assert_true((type & SOCK_RAW) == SOCK_RAW);
    assert_true((type & SOCK_NONBLOCK) != 0);
    assert_int_equal(protocol, CAN_RAW);
    return FAKE_FD;
}

int __wrap_ioctl(int fd, unsigned long request, ...);
int __wrap_ioctl(int fd, unsigned long request, ...)
{
    va_list ap;
    struct ifreq *ifr;
    assert_int_equal(fd, FAKE_FD);
    va_start(ap, request);
    ifr = va_arg(ap, struct ifreq *);
    va_end(ap);
    assert_string_equal(ifr->ifr_name, "fcan0");
    if (request == (unsigned long)SIOCGIFFLAGS) {
        ifr->ifr_flags = (short)k.if_flags;
        return 0;
    }
    assert_true(request == (unsigned long)SIOCGIFMTU);
    ifr->ifr_mtu = k.mtu;
    k.mtu_read = 1;
    if (!k.fd_frames_set) {
        k.mtu_read_before_fd = 1;
    }
    return 0;
}

int __wrap_setsockopt(int fd, int level, int name, const void *value, socklen_t len);
int __wrap_setsockopt(int fd, int level, int name, const void *value, socklen_t len)
{
    int v = 0;
    assert_int_equal(fd, FAKE_FD);
    if (name == k.setsockopt_fail_name) {
        errno = ENOPROTOOPT;
        return -1;
    }
    if (len == sizeof(int)) {
        memcpy(&v, value, sizeof v);
    }
    if (level == SOL_CAN_RAW && name == CAN_RAW_FD_FRAMES) {
        k.fd_frames_set = v;
    } else if (level == SOL_CAN_RAW && name == CAN_RAW_FILTER) {
        k.n_filters = (unsigned)(len / sizeof(struct can_filter));
        assert_true(k.n_filters <= SC_SOCKETCAN_MAX_FILTERS);
        memcpy(k.filters, value, len);
    } else if (level == SOL_CAN_RAW && name == CAN_RAW_ERR_FILTER) {
        memcpy(&k.err_mask, value, sizeof k.err_mask);
    } else if (level == SOL_CAN_RAW && name == CAN_RAW_RECV_OWN_MSGS) {
        k.recv_own = v;
    } else if (level == SOL_SOCKET && name == SO_TIMESTAMPNS) {
        k.timestamps = v;
    } else if (level == SOL_SOCKET && name == SO_RXQ_OVFL) {
        k.rxq_ovfl = v;
    } else {
        fail_msg("unexpected setsockopt level %d name %d", level, name);
    }
    return 0;
}

int __wrap_bind(int fd, const struct sockaddr *addr, socklen_t len);
int __wrap_bind(int fd, const struct sockaddr *addr, socklen_t len)
{
    struct sockaddr_can a;
    assert_int_equal(fd, FAKE_FD);
    assert_true(len == sizeof a);
    memcpy(&a, addr, sizeof a);
    assert_int_equal(a.can_family, AF_CAN);
    k.bound_ifindex = a.can_ifindex;
    return 0;
}

ssize_t __wrap_send(int fd, const void *buf, size_t n, int flags);
ssize_t __wrap_send(int fd, const void *buf, size_t n, int flags)
{
    (void)flags;
    assert_int_equal(fd, FAKE_FD);
    k.send_calls++;
    if (k.send_fail_count != 0) {
        if (k.send_fail_count > 0) {
            k.send_fail_count--;
        }
        errno = k.send_errno;
        return -1;
    }
    assert_true(n == CANFD_MTU || n == CAN_MTU);
    assert_true(k.n_sent < 8u);
    memset(&k.sent[k.n_sent], 0, sizeof k.sent[0]);
    memcpy(&k.sent[k.n_sent], buf, n);
    k.sent_size[k.n_sent] = n;
    k.n_sent++;
    return (ssize_t)n;
}

ssize_t __wrap_recvmsg(int fd, struct msghdr *msg, int flags);
ssize_t __wrap_recvmsg(int fd, struct msghdr *msg, int flags)
{
    fake_rx *r;
    unsigned char *base = (unsigned char *)msg->msg_control;
    const size_t cap = msg->msg_controllen;
    size_t used = 0u;
    (void)flags;
    assert_int_equal(fd, FAKE_FD);
    if (k.rx_count == 0u) {
        errno = EAGAIN;
        return -1;
    }
    r = &k.rx[k.rx_head];
    k.rx_head = (k.rx_head + 1u) % MAX_RX;
    k.rx_count--;
    assert_true(msg->msg_iovlen == 1u && msg->msg_iov[0].iov_len >= r->size);
    memcpy(msg->msg_iov[0].iov_base, &r->frame, r->size);
    /* control messages, laid out as the kernel does (the port's buffer must hold both) */
    if (r->ts_sec >= 0) {
        struct timespec ts;
        struct cmsghdr *c = (struct cmsghdr *)(void *)(base + used);
        ts.tv_sec = (time_t)r->ts_sec;
        ts.tv_nsec = (long)r->ts_nsec;
        assert_true(used + CMSG_SPACE(sizeof ts) <= cap);
        c->cmsg_level = SOL_SOCKET;
        c->cmsg_type = SO_TIMESTAMPNS;
        c->cmsg_len = CMSG_LEN(sizeof ts);
        memcpy(CMSG_DATA(c), &ts, sizeof ts);
        used += CMSG_SPACE(sizeof ts);
    }
    if (r->dropped >= 0) {
        const uint32_t d = (uint32_t)r->dropped;
        struct cmsghdr *c = (struct cmsghdr *)(void *)(base + used);
        assert_true(used + CMSG_SPACE(sizeof d) <= cap);
        c->cmsg_level = SOL_SOCKET;
        c->cmsg_type = SO_RXQ_OVFL;
        c->cmsg_len = CMSG_LEN(sizeof d);
        memcpy(CMSG_DATA(c), &d, sizeof d);
        used += CMSG_SPACE(sizeof d);
    }
    msg->msg_controllen = used;
    return (ssize_t)r->size;
}

int __wrap_ppoll(struct pollfd *fds, nfds_t n, const struct timespec *timeout, const sigset_t *mask);
int __wrap_ppoll(struct pollfd *fds, nfds_t n, const struct timespec *timeout, const sigset_t *mask)
{
    (void)timeout;
    (void)mask;
    assert_true(n == 1u);
    if (k.ppoll_eintr) {
        errno = EINTR;
        return -1;
    }
    fds[0].revents = 0;
    if ((fds[0].events & POLLIN) && k.rx_count > 0u) {
        fds[0].revents |= POLLIN;
    }
    if (fds[0].events & POLLOUT) {
        fds[0].revents |= POLLOUT;
    }
    return fds[0].revents != 0 ? 1 : 0;
}

int __wrap_close(int fd);
int __wrap_close(int fd)
{
    assert_int_equal(fd, FAKE_FD);
    k.closed++;
    return 0;
}

static void queue_rx(canid_t id, const uint8_t *data, uint8_t len, size_t size, uint8_t flags,
                     int64_t sec, int64_t nsec, int64_t dropped)
{
    fake_rx *r = &k.rx[(k.rx_head + k.rx_count) % MAX_RX];
    memset(r, 0, sizeof *r);
    r->frame.can_id = id;
    r->frame.len = len;
    r->frame.flags = flags;
    if (len > 0u) {
        memcpy(r->frame.data, data, len);
    }
    r->size = size;
    r->ts_sec = sec;
    r->ts_nsec = nsec;
    r->dropped = dropped;
    k.rx_count++;
}

/* ---- tests ---------------------------------------------------------------------- */

static sc_socketcan s;
static sc_can_port port;

static sc_status open_fake(const uint32_t *ids, uint32_t n, uint32_t send_timeout_us)
{
    sc_socketcan_config cfg;
    cfg.ifname = "fcan0";
    cfg.rx_ids = ids;
    cfg.n_rx_ids = n;
    cfg.send_timeout_us = send_timeout_us;
    return sc_socketcan_open(&s, &port, &cfg);
}

static int setup(void **state)
{
    (void)state;
    fake_reset();
    return 0;
}

static void test_setup_sequence(void **state)
{
    const uint32_t ids[3] = {0x100u, 0x110u, 0x300u};
    unsigned i;
    (void)state;
    assert_int_equal(open_fake(ids, 3u, 0u), SC_OK);
    assert_int_equal(s.fd, FAKE_FD);
    assert_string_equal(s.message, "");
    assert_true(k.mtu_read && k.mtu_read_before_fd);
    assert_int_equal(k.fd_frames_set, 1);
    assert_int_equal(k.n_filters, 3u);
    for (i = 0; i < 3u; ++i) {
        assert_int_equal(k.filters[i].can_id, ids[i]);
        /* exact 11-bit match, and never an extended or a remote frame */
        assert_int_equal(k.filters[i].can_mask, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
    }
    assert_true((k.err_mask & CAN_ERR_BUSOFF) != 0u);
    assert_true((k.err_mask & CAN_ERR_RESTARTED) != 0u);
    assert_true((k.err_mask & CAN_ERR_CRTL) != 0u);
    assert_true((k.err_mask & CAN_ERR_PROT) != 0u);
    assert_int_equal(k.recv_own, 0);
    assert_int_equal(k.timestamps, 1);
    assert_int_equal(k.rxq_ovfl, 1);
    assert_int_equal(k.bound_ifindex, FAKE_IFINDEX);
    assert_int_equal(s.send_timeout_us, SC_SOCKETCAN_SEND_TIMEOUT_US);
    port.close(&port);
    assert_int_equal(k.closed, 1);
    assert_int_equal(s.fd, -1);
    port.close(&port);
    assert_int_equal(k.closed, 1);
}

static void test_accept_all_filter(void **state)
{
    (void)state;
    assert_int_equal(open_fake(NULL, 0u, 500u), SC_OK);
    assert_int_equal(k.n_filters, 1u);
    assert_int_equal(k.filters[0].can_id, 0u);
    assert_int_equal(k.filters[0].can_mask, CAN_EFF_FLAG | CAN_RTR_FLAG);
    assert_int_equal(s.send_timeout_us, 500u);
    port.close(&port);
}

static void test_classic_mtu_is_not_fd(void **state)
{
    (void)state;
    k.mtu = (int)CAN_MTU;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_ERR_NOT_FD);
    assert_int_equal(k.fd_frames_set, 0);         /* never asked for FD frames */
    assert_int_equal(k.closed, 1);
    assert_int_equal(s.fd, -1);
    assert_non_null(strstr(s.message, "mtu 72"));
}

static void test_interface_down(void **state)
{
    (void)state;
    k.if_flags = 0;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_ERR_NO_INTERFACE);
    assert_non_null(strstr(s.message, "down"));
    assert_int_equal(k.fd_frames_set, 0);
    assert_int_equal(k.closed, 1);
}

/* A missing interface: the hint says how to make one where SocketCAN
 * exists, and points to the microVM runner where the kernel has none. */
static void test_missing_interface_hint(void **state)
{
    sc_socketcan_config cfg = {"nocan9", NULL, 0u, 0u};
    (void)state;
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_NO_INTERFACE);
    assert_non_null(strstr(s.message, "if_nametoindex"));
    assert_non_null(strstr(s.message, "ip link add"));
    assert_null(strstr(s.message, "tools/vbus"));
    k.socket_errno = EAFNOSUPPORT;
    assert_int_equal(sc_socketcan_open(&s, &port, &cfg), SC_ERR_NO_INTERFACE);
    assert_int_equal(s.last_errno, ENODEV);
    assert_non_null(strstr(s.message, "tools/vbus/vbus --"));
    assert_null(strstr(s.message, "ip link add"));
}

static void test_socket_failures(void **state)
{
    (void)state;
    k.socket_errno = EAFNOSUPPORT;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_ERR_NO_INTERFACE);
    assert_int_equal(s.last_errno, EAFNOSUPPORT);
    assert_non_null(strstr(s.message, "SocketCAN"));
    assert_non_null(strstr(s.message, "tools/vbus/vbus --"));
    k.socket_errno = EMFILE;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_ERR_IO);
    assert_int_equal(s.last_errno, EMFILE);
    assert_int_equal(k.closed, 0);                /* nothing to close */
    k.socket_errno = 0;
    k.setsockopt_fail_name = CAN_RAW_FILTER;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_ERR_IO);
    assert_non_null(strstr(s.message, "CAN_RAW_FILTER"));
    assert_int_equal(k.closed, 1);
    k.setsockopt_fail_name = CAN_RAW_FD_FRAMES;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_ERR_NOT_FD);
    assert_int_equal(k.closed, 2);
}

static void test_send_mapping(void **state)
{
    sc_can_frame f;
    unsigned i;
    (void)state;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_OK);
    memset(&f, 0, sizeof f);
    f.id = 0x100u;
    f.len = 48u;
    f.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    for (i = 0; i < 48u; ++i) {
        f.data[i] = (uint8_t)i;
    }
    assert_int_equal(port.send(&port, &f), SC_OK);
    assert_true(k.sent_size[0] == CANFD_MTU);
    assert_int_equal(k.sent[0].can_id, 0x100u);
    assert_int_equal(k.sent[0].len, 48u);
    assert_true((k.sent[0].flags & CANFD_BRS) != 0u);
    assert_memory_equal(k.sent[0].data, f.data, 48u);
    f.flags = SC_CAN_FLAG_FD;                     /* FD without bit-rate switch */
    assert_int_equal(port.send(&port, &f), SC_OK);
    assert_int_equal(k.sent[1].flags & CANFD_BRS, 0u);
    f.flags = 0u;                                 /* classic */
    f.len = 8u;
    assert_int_equal(port.send(&port, &f), SC_OK);
    assert_true(k.sent_size[2] == CAN_MTU);
    assert_true(s.sent == 3u);
    f.len = 12u;                                  /* > 8 needs FD */
    assert_int_equal(port.send(&port, &f), SC_ERR_BAD_FRAME);
    assert_int_equal(k.n_sent, 3u);
    port.close(&port);
}

static void test_send_full_queue_is_bounded(void **state)
{
    sc_can_frame f;
    struct timespec t0, t1;
    double ms;
    (void)state;
    memset(&f, 0, sizeof f);
    f.id = 0x080u;
    f.len = 20u;
    f.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    assert_int_equal(open_fake(NULL, 0u, 3000u), SC_OK);
    /* a queue that drains after two tries */
    k.send_errno = EAGAIN;
    k.send_fail_count = 2;
    assert_int_equal(port.send(&port, &f), SC_OK);
    assert_int_equal(k.send_calls, 3u);
    /* ENOBUFS forever: gives up after send_timeout_us, not later */
    k.send_errno = ENOBUFS;
    k.send_fail_count = -1;
    (void)clock_gettime(CLOCK_MONOTONIC, &t0);
    assert_int_equal(port.send(&port, &f), SC_ERR_IO);
    (void)clock_gettime(CLOCK_MONOTONIC, &t1);
    ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-6;
    assert_true(ms >= 2.9 && ms < 50.0);
    assert_int_equal(s.last_errno, ENOBUFS);
    /* a hard error is reported at once */
    k.send_errno = ENETDOWN;
    assert_int_equal(port.send(&port, &f), SC_ERR_IO);
    assert_int_equal(s.last_errno, ENETDOWN);
    assert_non_null(strstr(s.message, "interface down"));
    port.close(&port);
}

static void test_recv_frames_and_timestamps(void **state)
{
    const uint8_t data[64] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    sc_can_frame f;
    (void)state;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_OK);
    assert_int_equal(port.recv(&port, &f, 0u), SC_ERR_TIMEOUT);
    assert_int_equal(port.recv(&port, &f, 1000u), SC_ERR_TIMEOUT);
    queue_rx(0x110u, data, 24u, CANFD_MTU, CANFD_BRS, 1700000000, 123456789, 3);
    queue_rx(0x300u, data, 8u, CAN_MTU, 0u, -1, 0, -1);
    assert_int_equal(port.recv(&port, &f, 1000u), SC_OK);
    assert_int_equal(f.id, 0x110u);
    assert_int_equal(f.len, 24u);
    assert_int_equal(f.flags, SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS);
    assert_memory_equal(f.data, data, 24u);
    assert_true(f.timestamp_ns == 1700000000u * 1000000000ull + 123456789u);
    assert_int_equal(s.rx_dropped, 3u);
    /* no timestamp control message: the port stamps it itself (realtime) */
    assert_int_equal(port.recv(&port, &f, 0u), SC_OK);
    assert_int_equal(f.id, 0x300u);
    assert_int_equal(f.flags, 0u);
    assert_true(f.timestamp_ns > 1600000000u * 1000000000ull);
    assert_true(s.received == 2u);
    /* a signal during the wait: timeout, so the caller sees its stop flag */
    k.ppoll_eintr = 1;
    assert_int_equal(port.recv(&port, &f, 500000u), SC_ERR_TIMEOUT);
    port.close(&port);
}

static void test_error_frames_and_bus_off(void **state)
{
    uint8_t err[8] = {0};
    sc_can_frame f;
    (void)state;
    assert_int_equal(open_fake(NULL, 0u, 0u), SC_OK);
    /* controller problem (error passive): reported as an error frame, not fatal */
    err[1] = CAN_ERR_CRTL_RX_PASSIVE;
    queue_rx(CAN_ERR_FLAG | CAN_ERR_CRTL, err, CAN_ERR_DLC, CAN_MTU, 0u, 10, 0, -1);
    assert_int_equal(port.recv(&port, &f, 0u), SC_OK);
    assert_int_equal(f.flags, SC_CAN_FLAG_ERR);
    assert_int_equal(f.id, CAN_ERR_CRTL);
    assert_int_equal(f.data[1], CAN_ERR_CRTL_RX_PASSIVE);
    assert_int_equal(s.bus_off, 0u);
    /* bus-off: SC_ERR_BUS_OFF from recv, and sends refused until a restart */
    memset(err, 0, sizeof err);
    queue_rx(CAN_ERR_FLAG | CAN_ERR_BUSOFF, err, CAN_ERR_DLC, CAN_MTU, 0u, 11, 0, -1);
    assert_int_equal(port.recv(&port, &f, 0u), SC_ERR_BUS_OFF);
    assert_int_equal(f.flags, SC_CAN_FLAG_ERR);
    assert_int_equal(s.bus_off, 1u);
    memset(&f, 0, sizeof f);
    f.id = 0x080u;
    f.len = 20u;
    f.flags = SC_CAN_FLAG_FD;
    assert_int_equal(port.send(&port, &f), SC_ERR_BUS_OFF);
    assert_int_equal(k.n_sent, 0u);
    queue_rx(CAN_ERR_FLAG | CAN_ERR_RESTARTED, err, CAN_ERR_DLC, CAN_MTU, 0u, 12, 0, -1);
    assert_int_equal(port.recv(&port, &f, 0u), SC_OK);
    assert_int_equal(f.id, CAN_ERR_RESTARTED);
    assert_int_equal(s.bus_off, 0u);
    assert_int_equal(s.error_frames, 3u);
    f.id = 0x080u;
    f.len = 20u;
    f.flags = SC_CAN_FLAG_FD;
    assert_int_equal(port.send(&port, &f), SC_OK);
    port.close(&port);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_setup_sequence, setup),
        cmocka_unit_test_setup(test_accept_all_filter, setup),
        cmocka_unit_test_setup(test_classic_mtu_is_not_fd, setup),
        cmocka_unit_test_setup(test_interface_down, setup),
        cmocka_unit_test_setup(test_missing_interface_hint, setup),
        cmocka_unit_test_setup(test_socket_failures, setup),
        cmocka_unit_test_setup(test_send_mapping, setup),
        cmocka_unit_test_setup(test_send_full_queue_is_bounded, setup),
        cmocka_unit_test_setup(test_recv_frames_and_timestamps, setup),
        cmocka_unit_test_setup(test_error_frames_and_bus_off, setup),
    };
    return cmocka_run_group_tests_name("port_socketcan_fake_kernel", tests, NULL, NULL);
}
