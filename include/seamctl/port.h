/**
 * @file port.h
 * @brief The CAN port layer: the one interface between seamctl's portable
 *        code (core, protocol, controller step, simulator logic) and a bus.
 *
 * A port is a small table of functions plus the implementation's state.
 * Implementations: SocketCAN (src/port/socketcan.c, Linux, raw CAN FD
 * socket by interface name) and an in-process loopback (src/port/loopback.c,
 * for tests: every frame sent on one end is received on the other). The
 * firmware brings its own. The portable code never calls the OS: it sends
 * and receives through these functions only.
 */
#ifndef SEAMCTL_PORT_H
#define SEAMCTL_PORT_H

#include <stdint.h>
#include "seamctl/core.h"

/** Largest CAN FD payload (bytes). */
#define SC_CAN_MAX_LEN 64u

/** Frame flags. */
enum {
    SC_CAN_FLAG_FD = 1u << 0,   /**< CAN FD frame */
    SC_CAN_FLAG_BRS = 1u << 1,  /**< bit-rate switch (data phase at the data rate) */
    SC_CAN_FLAG_ERR = 1u << 2   /**< an error frame reported by the controller (id = error class) */
};

/** One CAN (FD) frame with its receive timestamp. */
typedef struct {
    uint32_t id;                    /**< 11-bit identifier */
    uint8_t len;                    /**< payload length in bytes, a valid CAN FD length (0..8, 12, 16, 20, 24, 32, 48, 64) */
    uint8_t flags;                  /**< SC_CAN_FLAG_* */
    uint8_t data[SC_CAN_MAX_LEN];   /**< payload */
    uint64_t timestamp_ns;          /**< receive time (kernel timestamp where available), 0 on send */
} sc_can_frame;

/** A CAN port: functions plus implementation state (`ctx`). */
typedef struct sc_can_port {
    /** Queue one frame for transmission. Never blocks longer than the
     *  implementation's documented bound. @retval SC_OK, SC_ERR_IO, SC_ERR_BUS_OFF, SC_ERR_BAD_FRAME */
    sc_status (*send)(struct sc_can_port *port, const sc_can_frame *frame);
    /** Receive one frame, waiting at most `timeout_us` (0: poll, no wait).
     *  @retval SC_OK (frame filled), SC_ERR_TIMEOUT (nothing), SC_ERR_IO, SC_ERR_BUS_OFF */
    sc_status (*recv)(struct sc_can_port *port, sc_can_frame *frame, uint32_t timeout_us);
    /** Release the port's resources. Cannot fail. */
    void (*close)(struct sc_can_port *port);
    void *ctx;  /**< implementation state */
} sc_can_port;

/** Round a payload length up to the next valid CAN FD length (max 64). Cannot fail. */
uint8_t sc_can_fd_len(uint8_t len);

/**
 * Non-zero when a port may send `f`: an 11-bit ID, not an error frame, a
 * valid CAN FD length (sc_can_fd_len(len) == len), and a classic frame
 * (no SC_CAN_FLAG_FD) at most 8 bytes long without SC_CAN_FLAG_BRS. Every
 * port's send() refuses other frames with SC_ERR_BAD_FRAME. Cost: O(1).
 */
int sc_can_frame_is_valid(const sc_can_frame *f);

#endif /* SEAMCTL_PORT_H */
