/*
 * The controller process's loop, separated from main.c so that the tests
 * can run it over the in-process loopback port with a fake clock.
 *
 * One iteration (sc_app_iterate): receive one frame, waiting at most until
 * the step deadline (last step + timeout_us); feed it to sc_ctrl_rx(); if
 * sc_ctrl_ready() or the deadline has passed, run sc_ctrl_step(), time it
 * with the clock hook (CLOCK_MONOTONIC in the process) and report the time
 * back (sc_ctrl_report_exec), then send the step's frames. A bus-off from
 * the port goes to sc_ctrl_bus_error(), the port's kernel drop count (if
 * any) to sc_ctrl_report_rx_dropped() before every step. Optionally every
 * frame received and sent is written to a log in candump -L format
 * (ctrl_log.h; python-can and can-utils read it), flushed at least every
 * log_flush_ns, so a session can be replayed through sc_ctrl_step().
 */
#ifndef SEAMCTL_APP_H
#define SEAMCTL_APP_H

#include <stdint.h>
#include <stdio.h>
#include "seamctl/controller.h"
#include "seamctl/port.h"
#include "ctrl_log.h"

/** The loop's state. */
typedef struct {
    sc_ctrl *ctrl;                   /**< the controller (initialised) */
    sc_can_port *port;               /**< the bus */
    uint64_t (*now_ns)(void *ctx);   /**< monotonic clock (ns) */
    void *clock_ctx;                 /**< its argument */
    uint64_t (*log_now_ns)(void *ctx); /**< clock of the log's time stamps (the process: CLOCK_REALTIME, like the kernel's receive stamps); NULL = now_ns */
    uint32_t timeout_us;             /**< step anyway this long after the last step */
    uint64_t last_step_ns;           /**< time of the last step */
    sc_app_log *log;                 /**< candump -L log (open), or NULL */
    uint64_t log_flush_ns;           /**< write the log's buffer at least this often (the CTRL_STATUS period) */
    uint64_t log_flushed_ns;         /**< time of its last flush */
    const uint32_t *rx_dropped;      /**< the port's count of frames the kernel dropped (sc_socketcan.rx_dropped), or NULL */
    const char *ifname;              /**< interface name of the messages */
    FILE *err;                       /**< state/fault change messages, or NULL */
    uint8_t last_state, last_fault;  /**< for the messages */
    uint64_t steps;                  /**< steps run */
    uint64_t timeout_steps;          /**< steps run because the deadline passed */
    uint64_t rx_frames;              /**< frames received */
    uint64_t rx_rejected;            /**< frames sc_ctrl_rx refused */
    uint64_t tx_errors;              /**< sends that failed */
    sc_status last_port_status;      /**< last failure of the port */
} sc_app;

/** Set up the loop (first deadline: now + timeout_us). Cannot fail. */
void sc_app_init(sc_app *app, sc_ctrl *ctrl, sc_can_port *port, uint64_t (*now_ns)(void *), void *clock_ctx,
                 uint32_t timeout_us);

/**
 * One iteration (see the file comment).
 * @retval SC_OK
 * @retval SC_ERR_IO the port's receive failed (the caller should stop)
 */
sc_status sc_app_iterate(sc_app *app);

/** Send one JOINT_CMD STOP (clean exit). @retval the port's status. */
sc_status sc_app_send_stop(sc_app *app);


#endif
