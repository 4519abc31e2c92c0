/* In-process loopback CAN port pair (see include/seamctl/port_loopback.h).
 * No heap, no OS, no clock: the frames live in the caller's sc_loopback. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "seamctl/port_loopback.h"

static sc_status lb_send(sc_can_port *port, const sc_can_frame *frame);
static sc_status lb_recv(sc_can_port *port, sc_can_frame *frame, uint32_t timeout_us);
static void lb_close(sc_can_port *port);

/* The end behind a port, or NULL when the port is not one of ours. */
static sc_loopback_end *end_of(const sc_can_port *port)
{
    if (port == NULL || port->send != lb_send || port->ctx == NULL) {
        return NULL;
    }
    return (sc_loopback_end *)port->ctx;
}

static int filter_accepts(const sc_loopback_end *e, uint32_t id)
{
    uint32_t i;
    if (e->n_filters == 0u) {
        return 1;
    }
    for (i = 0; i < e->n_filters && i < SC_LOOPBACK_MAX_FILTERS; ++i) {
        if (e->filter[i] == id) {
            return 1;
        }
    }
    return 0;
}

static sc_status lb_send(sc_can_port *port, const sc_can_frame *frame)
{
    sc_loopback_end *e = end_of(port);
    sc_loopback *lb;
    sc_loopback_end *peer;
    sc_loopback_ring *ring;
    sc_can_frame *slot;
    if (e == NULL || frame == NULL) {
        return SC_ERR_IO;
    }
    lb = e->owner;
    if (!e->open) {
        return SC_ERR_IO;
    }
    if (lb->bus_off) {
        return SC_ERR_BUS_OFF;
    }
    if (!sc_can_frame_is_valid(frame)) {
        return SC_ERR_BAD_FRAME;
    }
    peer = &lb->end[1u - e->index];
    if (!peer->open) {
        /* nobody listening: a bus without the peer still takes the frame */
        e->sent++;
        return SC_OK;
    }
    if (!filter_accepts(peer, frame->id)) {
        peer->filtered++;
        e->sent++;
        return SC_OK;
    }
    ring = &lb->ring[peer->index];
    if (ring->count >= SC_LOOPBACK_CAPACITY) {
        e->overflows++;
        return SC_ERR_IO;
    }
    slot = &ring->frame[(ring->head + ring->count) % SC_LOOPBACK_CAPACITY];
    memset(slot, 0, sizeof *slot);
    slot->id = frame->id;
    slot->len = frame->len;
    slot->flags = frame->flags;
    memcpy(slot->data, frame->data, frame->len);
    slot->timestamp_ns = lb->now_ns;
    ring->count++;
    e->sent++;
    return SC_OK;
}

static sc_status lb_recv(sc_can_port *port, sc_can_frame *frame, uint32_t timeout_us)
{
    sc_loopback_end *e = end_of(port);
    sc_loopback_ring *ring;
    (void)timeout_us; /* single-threaded: waiting could never help */
    if (e == NULL || frame == NULL) {
        return SC_ERR_IO;
    }
    if (!e->open) {
        return SC_ERR_IO;
    }
    if (e->owner->bus_off) {
        return SC_ERR_BUS_OFF;
    }
    ring = &e->owner->ring[e->index];
    if (ring->count == 0u) {
        return SC_ERR_TIMEOUT;
    }
    *frame = ring->frame[ring->head];
    ring->head = (ring->head + 1u) % SC_LOOPBACK_CAPACITY;
    ring->count--;
    e->received++;
    return SC_OK;
}

static void lb_close(sc_can_port *port)
{
    sc_loopback_end *e = end_of(port);
    if (e == NULL) {
        return;
    }
    e->open = 0u;
    e->owner->ring[e->index].head = 0u;
    e->owner->ring[e->index].count = 0u;
}

sc_status sc_loopback_init(sc_loopback *lb, sc_can_port *a, sc_can_port *b)
{
    uint32_t i;
    sc_can_port *ports[2];
    if (lb == NULL || a == NULL || b == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(lb, 0, sizeof *lb);
    ports[0] = a;
    ports[1] = b;
    for (i = 0; i < 2u; ++i) {
        lb->end[i].owner = lb;
        lb->end[i].index = i;
        lb->end[i].open = 1u;
        ports[i]->send = lb_send;
        ports[i]->recv = lb_recv;
        ports[i]->close = lb_close;
        ports[i]->ctx = &lb->end[i];
    }
    return SC_OK;
}

void sc_loopback_set_time(sc_loopback *lb, uint64_t now_ns)
{
    if (lb != NULL) {
        lb->now_ns = now_ns;
    }
}

sc_status sc_loopback_set_filter(sc_can_port *port, const uint32_t *ids, uint32_t n)
{
    sc_loopback_end *e;
    uint32_t i;
    if (port == NULL || (ids == NULL && n > 0u)) {
        return SC_ERR_NULL_ARG;
    }
    e = end_of(port);
    if (e == NULL || n > SC_LOOPBACK_MAX_FILTERS) {
        return SC_ERR_BAD_CONFIG;
    }
    for (i = 0; i < n; ++i) {
        if (ids[i] > 0x7FFu) {
            return SC_ERR_BAD_CONFIG;
        }
    }
    for (i = 0; i < n; ++i) {
        e->filter[i] = ids[i];
    }
    e->n_filters = n;
    return SC_OK;
}

void sc_loopback_set_bus_off(sc_loopback *lb, int on)
{
    if (lb != NULL) {
        lb->bus_off = on ? 1u : 0u;
    }
}

uint32_t sc_loopback_pending(const sc_can_port *port)
{
    const sc_loopback_end *e = end_of(port);
    return e == NULL ? 0u : e->owner->ring[e->index].count;
}
