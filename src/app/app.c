/* The controller process's loop (see app.h). */
#include "app.h"

#include <inttypes.h>
#include <string.h>

void sc_app_init(sc_app *app, sc_ctrl *ctrl, sc_can_port *port, uint64_t (*now_ns)(void *), void *clock_ctx,
                 uint32_t timeout_us)
{
    memset(app, 0, sizeof *app);
    app->ctrl = ctrl;
    app->port = port;
    app->now_ns = now_ns;
    app->clock_ctx = clock_ctx;
    app->timeout_us = timeout_us;
    app->last_step_ns = now_ns(clock_ctx);
    app->log_flushed_ns = app->last_step_ns;
    app->log_flush_ns = 10000000u;
    app->ifname = "can";
    app->last_state = SC_CTRL_STATE_IDLE;
    app->last_fault = SC_CTRL_FAULT_NONE;
}

static uint64_t log_time(const sc_app *app)
{
    return (app->log_now_ns != NULL) ? app->log_now_ns(app->clock_ctx) : app->now_ns(app->clock_ctx);
}

static void send_frame(sc_app *app, const sc_can_frame *f)
{
    sc_status st = app->port->send(app->port, f);
    if (st == SC_OK) {
        if (app->log != NULL) {
            sc_app_log_frame(app->log, log_time(app), f);
        }
        return;
    }
    ++app->tx_errors;
    app->last_port_status = st;
    if (st == SC_ERR_BUS_OFF) {
        sc_ctrl_bus_error(app->ctrl, st);
    }
}

static void report_change(sc_app *app)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(app->ctrl);
    if (d->state == app->last_state && d->fault == app->last_fault) {
        return;
    }
    if (app->err != NULL) {
        if (d->fault != SC_CTRL_FAULT_NONE) {
            fprintf(app->err, "seamctl-controller: cycle %" PRIu32 ": %s, fault %s (%s)\n", d->cycle,
                    sc_ctrl_state_name(d->state), sc_ctrl_fault_name(d->fault), sc_status_name(d->fault_status));
        } else {
            fprintf(app->err, "seamctl-controller: cycle %" PRIu32 ": %s\n", d->cycle, sc_ctrl_state_name(d->state));
        }
        fflush(app->err);
    }
    app->last_state = d->state;
    app->last_fault = d->fault;
}

sc_status sc_app_iterate(sc_app *app)
{
    const uint64_t deadline = app->last_step_ns + (uint64_t)app->timeout_us * 1000u;
    uint64_t now = app->now_ns(app->clock_ctx);
    uint32_t wait_us = 0;
    sc_can_frame f;
    sc_status st;
    if (now < deadline) {
        const uint64_t w = (deadline - now + 999u) / 1000u;
        wait_us = (w > UINT32_MAX) ? UINT32_MAX : (uint32_t)w;
    }
    if (!sc_ctrl_ready(app->ctrl)) {
        st = app->port->recv(app->port, &f, wait_us);
        if (st == SC_OK) {
            ++app->rx_frames;
            if (app->log != NULL) {
                sc_app_log_frame(app->log, (f.timestamp_ns != 0u) ? f.timestamp_ns : log_time(app), &f);
            }
            if (sc_ctrl_rx(app->ctrl, &f) != SC_OK) {
                ++app->rx_rejected;
            }
        } else if (st == SC_ERR_BUS_OFF) {
            app->last_port_status = st;
            sc_ctrl_bus_error(app->ctrl, st);
        } else if (st != SC_ERR_TIMEOUT) {
            app->last_port_status = st;
            return SC_ERR_IO;
        }
        now = app->now_ns(app->clock_ctx);
    }
    if (sc_ctrl_ready(app->ctrl) || now >= deadline) {
        sc_ctrl_out out;
        const uint64_t t0 = app->now_ns(app->clock_ctx);
        uint64_t t1;
        unsigned i;
        if (!sc_ctrl_ready(app->ctrl)) {
            ++app->timeout_steps;
        }
        if (app->rx_dropped != NULL) {
            sc_ctrl_report_rx_dropped(app->ctrl, *app->rx_dropped);
        }
        (void)sc_ctrl_step(app->ctrl, &out);
        t1 = app->now_ns(app->clock_ctx);
        sc_ctrl_report_exec(app->ctrl, (t1 - t0 > UINT32_MAX) ? UINT32_MAX : (uint32_t)(t1 - t0));
        ++app->steps;
        for (i = 0; i < out.n_frames; ++i) {
            send_frame(app, &out.frame[i]);
        }
        app->last_step_ns = t1;
        report_change(app);
        now = t1;
    }
    if (app->log != NULL && now - app->log_flushed_ns >= app->log_flush_ns) {
        (void)sc_app_log_flush(app->log); /* a failure is reported and counted by the log */
        app->log_flushed_ns = now;
    }
    return SC_OK;
}

sc_status sc_app_send_stop(sc_app *app)
{
    sc_can_frame f;
    sc_status st = sc_ctrl_stop_frame(app->ctrl, &f);
    if (st == SC_OK) {
        st = app->port->send(app->port, &f);
        if (st == SC_OK) {
            sc_app_log_frame(app->log, log_time(app), &f);
        }
    }
    return st;
}
