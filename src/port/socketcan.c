/* Linux SocketCAN port: one raw CAN FD socket bound to an interface found by
 * name (see include/seamctl/port_socketcan.h for the behaviour). */
#define _GNU_SOURCE 1 /* ppoll, SOCK_NONBLOCK, SOCK_CLOEXEC */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include "seamctl/port_socketcan.h"

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

/* Error classes we ask the kernel for (CAN_RAW_ERR_FILTER). */
#define SC_SOCKETCAN_ERR_MASK                                                                  \
    (CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |             \
     CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED)

static sc_status sk_send(sc_can_port *port, const sc_can_frame *frame);
static sc_status sk_recv(sc_can_port *port, sc_can_frame *frame, uint32_t timeout_us);
static void sk_close(sc_can_port *port);

/* Records a failure: status, errno and a message
 * "IFNAME: what: strerror(err) (hint)" (parts left out when empty). */
static sc_status fail(sc_socketcan *s, sc_status st, int err, const char *what, const char *hint)
{
    const int has_hint = hint[0] != '\0';
    s->last_errno = err;
    (void)snprintf(s->message, sizeof s->message, "%s%s%s%s%s%s%s%s", s->ifname, s->ifname[0] ? ": " : "",
                   what, err != 0 ? ": " : "", err != 0 ? strerror(err) : "", has_hint ? " (" : "", hint,
                   has_hint ? ")" : "");
    return st;
}

static sc_status open_fail(sc_socketcan *s, sc_status st, int err, const char *what, const char *hint)
{
    if (s->fd >= 0) {
        (void)close(s->fd);
        s->fd = -1;
    }
    return fail(s, st, err, what, hint);
}

static int set_int_opt(int fd, int level, int name, int value)
{
    return setsockopt(fd, level, name, &value, (socklen_t)sizeof value);
}

static uint64_t monotonic_us(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) {
        return 0u;
    }
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static struct timespec us_to_timespec(uint64_t us)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(us / 1000000u);
    ts.tv_nsec = (long)((us % 1000000u) * 1000u);
    return ts;
}

sc_status sc_socketcan_open(sc_socketcan *s, sc_can_port *port, const sc_socketcan_config *cfg)
{
    struct can_filter filters[SC_SOCKETCAN_MAX_FILTERS];
    struct sockaddr_can addr;
    struct ifreq ifr;
    size_t name_len;
    uint32_t i, n_filters;
    unsigned ifindex;
    can_err_mask_t err_mask = SC_SOCKETCAN_ERR_MASK;

    if (port != NULL) {
        port->send = sk_send;
        port->recv = sk_recv;
        port->close = sk_close;
        port->ctx = s;
    }
    if (s == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (port == NULL || cfg == NULL || cfg->ifname == NULL || (cfg->rx_ids == NULL && cfg->n_rx_ids > 0u)) {
        return fail(s, SC_ERR_NULL_ARG, 0, "sc_socketcan_open: NULL argument", "");
    }
    if (cfg->n_rx_ids > SC_SOCKETCAN_MAX_FILTERS) {
        return fail(s, SC_ERR_BAD_CONFIG, 0, "sc_socketcan_open: more receive IDs than SC_SOCKETCAN_MAX_FILTERS", "");
    }
    for (i = 0; i < cfg->n_rx_ids; ++i) {
        if (cfg->rx_ids[i] > CAN_SFF_MASK) {
            return fail(s, SC_ERR_BAD_CONFIG, 0, "sc_socketcan_open: a receive ID is not an 11-bit ID", "");
        }
    }
    s->send_timeout_us = cfg->send_timeout_us != 0u ? cfg->send_timeout_us : SC_SOCKETCAN_SEND_TIMEOUT_US;

    name_len = strlen(cfg->ifname);
    if (name_len == 0u || name_len >= SC_SOCKETCAN_IFNAMSIZ || name_len >= (size_t)IFNAMSIZ) {
        return fail(s, SC_ERR_NO_INTERFACE, 0, "sc_socketcan_open: interface name empty or longer than 15 characters", "");
    }
    memcpy(s->ifname, cfg->ifname, name_len + 1u);

    /* 1. interface by name */
    ifindex = if_nametoindex(s->ifname);
    if (ifindex == 0u) {
        const int err = errno;
        /* the hint depends on whether this kernel has SocketCAN at all:
         * without it no interface can be created, only the microVM helps */
        const int probe = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
        const int no_can = probe < 0 && (errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT);
        if (probe >= 0) {
            (void)close(probe);
        }
        return fail(s, SC_ERR_NO_INTERFACE, err, "if_nametoindex",
                    no_can ? "no such interface, and this kernel has no SocketCAN: run the program in the "
                             "microVM of tools/vbus: tools/vbus/vbus -- COMMAND (docs/vbus.md)"
                           : "no such interface; a virtual bus: "
                             "ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 up");
    }
    s->ifindex = (int)ifindex;

    /* 2. the socket */
    s->fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (s->fd < 0) {
        const int err = errno;
        if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
            return open_fail(s, SC_ERR_NO_INTERFACE, err, "socket(PF_CAN, SOCK_RAW, CAN_RAW)",
                             "this kernel has no SocketCAN: run the program in the microVM of tools/vbus: "
                             "tools/vbus/vbus -- COMMAND (docs/vbus.md), or load can-raw on a kernel with CONFIG_CAN");
        }
        return open_fail(s, SC_ERR_IO, err, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", "");
    }

    /* 3. CAN FD only on an interface whose MTU says it carries CAN FD */
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, s->ifname, name_len + 1u);
    if (ioctl(s->fd, SIOCGIFMTU, &ifr) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "ioctl(SIOCGIFMTU)", "");
    }
    if (ifr.ifr_mtu != (int)CANFD_MTU) {
        return open_fail(s, SC_ERR_NOT_FD, 0, "interface MTU is not CANFD_MTU (72)",
                         ifr.ifr_mtu == (int)CAN_MTU ? "classic CAN only: ip link set DEV mtu 72" : "not a CAN interface");
    }
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, s->ifname, name_len + 1u);
    if (ioctl(s->fd, SIOCGIFFLAGS, &ifr) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "ioctl(SIOCGIFFLAGS)", "");
    }
    if ((ifr.ifr_flags & IFF_UP) == 0) {
        return open_fail(s, SC_ERR_NO_INTERFACE, 0, "interface is down", "ip link set DEV up");
    }
    if (set_int_opt(s->fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1) != 0) {
        return open_fail(s, SC_ERR_NOT_FD, errno, "setsockopt(CAN_RAW_FD_FRAMES)", "");
    }

    /* 4. receive filters: standard data frames with exactly these IDs */
    if (cfg->n_rx_ids == 0u) {
        filters[0].can_id = 0u;
        filters[0].can_mask = CAN_EFF_FLAG | CAN_RTR_FLAG; /* every standard data frame */
        n_filters = 1u;
    } else {
        for (i = 0; i < cfg->n_rx_ids; ++i) {
            filters[i].can_id = cfg->rx_ids[i];
            filters[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        }
        n_filters = cfg->n_rx_ids;
    }
    if (setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters,
                   (socklen_t)(n_filters * (uint32_t)sizeof filters[0])) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "setsockopt(CAN_RAW_FILTER)", "");
    }

    /* 5. error frames */
    if (setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, (socklen_t)sizeof err_mask) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "setsockopt(CAN_RAW_ERR_FILTER)", "");
    }

    /* 6. never receive our own frames back */
    if (set_int_opt(s->fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, 0) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "setsockopt(CAN_RAW_RECV_OWN_MSGS)", "");
    }

    /* 7. kernel timestamps and the drop counter */
    if (set_int_opt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, 1) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "setsockopt(SO_TIMESTAMPNS)", "");
    }
    if (set_int_opt(s->fd, SOL_SOCKET, SO_RXQ_OVFL, 1) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "setsockopt(SO_RXQ_OVFL)", "");
    }

    /* 8. bind */
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = s->ifindex;
    if (bind(s->fd, (const struct sockaddr *)(const void *)&addr, (socklen_t)sizeof addr) != 0) {
        return open_fail(s, SC_ERR_IO, errno, "bind", "");
    }
    s->message[0] = '\0';
    return SC_OK;
}

static sc_socketcan *state_of(const sc_can_port *port)
{
    return (port == NULL || port->send != sk_send) ? NULL : (sc_socketcan *)port->ctx;
}

static sc_status sk_send(sc_can_port *port, const sc_can_frame *frame)
{
    sc_socketcan *s = state_of(port);
    struct canfd_frame cf;
    size_t size;
    uint64_t deadline;

    if (s == NULL || frame == NULL) {
        return SC_ERR_IO;
    }
    if (s->fd < 0) {
        return fail(s, SC_ERR_IO, EBADF, "send", "port not open");
    }
    if (!sc_can_frame_is_valid(frame)) {
        return fail(s, SC_ERR_BAD_FRAME, 0, "send: not a valid CAN FD frame", "");
    }
    if (s->bus_off) {
        return fail(s, SC_ERR_BUS_OFF, 0, "send: controller is bus-off", "");
    }
    memset(&cf, 0, sizeof cf);
    cf.can_id = frame->id;
    cf.len = frame->len;
    if ((frame->flags & SC_CAN_FLAG_FD) != 0u) {
        size = CANFD_MTU;
        if ((frame->flags & SC_CAN_FLAG_BRS) != 0u) {
            cf.flags |= CANFD_BRS;
        }
#ifdef CANFD_FDF
        cf.flags |= CANFD_FDF;
#endif
    } else {
        size = CAN_MTU;
    }
    memcpy(cf.data, frame->data, frame->len);

    deadline = monotonic_us() + s->send_timeout_us;
    for (;;) {
        const ssize_t n = send(s->fd, &cf, size, MSG_DONTWAIT);
        int err;
        uint64_t now;
        if (n == (ssize_t)size) {
            s->sent++;
            return SC_OK;
        }
        if (n >= 0) {
            return fail(s, SC_ERR_IO, EIO, "send", "short write");
        }
        err = errno;
        if (err != EAGAIN && err != EWOULDBLOCK && err != ENOBUFS && err != EINTR) {
            return fail(s, SC_ERR_IO, err, "send", err == ENETDOWN ? "interface down" : "");
        }
        now = monotonic_us();
        if (now >= deadline) {
            return fail(s, SC_ERR_IO, err, "send", "transmit queue stayed full for send_timeout_us");
        }
        if (err == ENOBUFS) {
            /* the driver's queue is full; poll() does not signal when it drains */
            const uint64_t wait = (deadline - now) < 100u ? (deadline - now) : 100u;
            const struct timespec ts = us_to_timespec(wait);
            (void)nanosleep(&ts, NULL);
        } else if (err != EINTR) {
            struct pollfd pfd;
            const struct timespec ts = us_to_timespec(deadline - now);
            pfd.fd = s->fd;
            pfd.events = POLLOUT;
            pfd.revents = 0;
            (void)ppoll(&pfd, 1u, &ts, NULL);
        }
    }
}

/* One non-blocking recvmsg. SC_ERR_TIMEOUT when nothing is queued. */
static sc_status read_one(sc_socketcan *s, sc_can_frame *frame)
{
    struct canfd_frame cf;
    struct iovec iov;
    struct msghdr msg;
    union {
        struct cmsghdr align;
        unsigned char buf[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t))];
    } control;
    struct cmsghdr *cmsg;
    ssize_t n;
    uint64_t stamp_ns = 0u;
    int stamped = 0;

    memset(&cf, 0, sizeof cf);
    memset(&msg, 0, sizeof msg);
    memset(&control, 0, sizeof control);
    iov.iov_base = &cf;
    iov.iov_len = sizeof cf;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.buf;
    msg.msg_controllen = sizeof control.buf;

    n = recvmsg(s->fd, &msg, MSG_DONTWAIT);
    if (n < 0) {
        const int err = errno;
        if (err == EAGAIN || err == EWOULDBLOCK || err == EINTR) {
            return SC_ERR_TIMEOUT;
        }
        return fail(s, SC_ERR_IO, err, "recvmsg", err == ENETDOWN ? "interface down" : "");
    }
    if (n != (ssize_t)CANFD_MTU && n != (ssize_t)CAN_MTU) {
        return fail(s, SC_ERR_IO, EIO, "recvmsg", "frame of unexpected size");
    }
    for (cmsg = CMSG_FIRSTHDR(&msg); cmsg != NULL; cmsg = CMSG_NXTHDR(&msg, cmsg)) {
        if (cmsg->cmsg_level != SOL_SOCKET) {
            continue;
        }
        if (cmsg->cmsg_type == SO_TIMESTAMPNS) {
            struct timespec ts;
            memcpy(&ts, CMSG_DATA(cmsg), sizeof ts);
            stamp_ns = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
            stamped = 1;
        } else if (cmsg->cmsg_type == SO_RXQ_OVFL) {
            uint32_t dropped;
            memcpy(&dropped, CMSG_DATA(cmsg), sizeof dropped);
            s->rx_dropped = dropped;
        }
    }
    if (!stamped) {
        struct timespec ts;
        if (clock_gettime(CLOCK_REALTIME, &ts) == 0) {
            stamp_ns = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
        }
    }

    memset(frame, 0, sizeof *frame);
    frame->timestamp_ns = stamp_ns;
    if ((cf.can_id & CAN_ERR_FLAG) != 0u) {
        const uint32_t cls = cf.can_id & CAN_ERR_MASK;
        s->error_frames++;
        s->last_error_class = cls;
        if ((cls & CAN_ERR_RESTARTED) != 0u) {
            s->bus_off = 0u;
        }
        if ((cls & CAN_ERR_BUSOFF) != 0u) {
            s->bus_off = 1u;
        }
        frame->id = cls;
        frame->flags = SC_CAN_FLAG_ERR;
        frame->len = (uint8_t)(cf.len <= CAN_MAX_DLEN ? cf.len : CAN_MAX_DLEN);
        memcpy(frame->data, cf.data, frame->len);
        if ((cls & CAN_ERR_BUSOFF) != 0u) {
            return fail(s, SC_ERR_BUS_OFF, 0, "recv: CAN controller is bus-off", "");
        }
        return SC_OK;
    }
    frame->id = cf.can_id & CAN_SFF_MASK;
    if (n == (ssize_t)CANFD_MTU) {
        frame->flags = SC_CAN_FLAG_FD;
        if ((cf.flags & CANFD_BRS) != 0u) {
            frame->flags |= SC_CAN_FLAG_BRS;
        }
        frame->len = (uint8_t)(cf.len <= CANFD_MAX_DLEN ? cf.len : CANFD_MAX_DLEN);
    } else {
        frame->len = (uint8_t)(cf.len <= CAN_MAX_DLEN ? cf.len : CAN_MAX_DLEN);
    }
    memcpy(frame->data, cf.data, frame->len);
    s->received++;
    return SC_OK;
}

static sc_status sk_recv(sc_can_port *port, sc_can_frame *frame, uint32_t timeout_us)
{
    sc_socketcan *s = state_of(port);
    sc_status st;
    struct pollfd pfd;
    struct timespec ts;
    int r;

    if (s == NULL || frame == NULL) {
        return SC_ERR_IO;
    }
    if (s->fd < 0) {
        return fail(s, SC_ERR_IO, EBADF, "recv", "port not open");
    }
    st = read_one(s, frame);
    if (st != SC_ERR_TIMEOUT || timeout_us == 0u) {
        return st;
    }
    pfd.fd = s->fd;
    pfd.events = POLLIN;
    pfd.revents = 0;
    ts = us_to_timespec(timeout_us);
    r = ppoll(&pfd, 1u, &ts, NULL);
    if (r == 0) {
        return SC_ERR_TIMEOUT;
    }
    if (r < 0) {
        const int err = errno;
        if (err == EINTR) {
            return SC_ERR_TIMEOUT; /* a signal: let the caller look at its stop flag */
        }
        return fail(s, SC_ERR_IO, err, "ppoll", "");
    }
    if ((pfd.revents & POLLNVAL) != 0) {
        return fail(s, SC_ERR_IO, EBADF, "ppoll", "socket not valid");
    }
    return read_one(s, frame);
}

static void sk_close(sc_can_port *port)
{
    sc_socketcan *s = state_of(port);
    if (s != NULL && s->fd >= 0) {
        (void)close(s->fd);
        s->fd = -1;
    }
}
