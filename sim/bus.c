/* The simulator's drives and F/T sensor on the bus (see bus.h). */
#include "bus.h"

#include <math.h>
#include <string.h>

/* world.h's limit bits must equal the DBC's drive_status bits */
typedef char sim_limit_bits_match[(SIM_LIMIT_TORQUE == SC_DRIVE_TORQUE_LIMITED && SIM_LIMIT_JOINT == SC_DRIVE_AT_JOINT_LIMIT) ? 1 : -1];

void sim_bus_config_default(sim_bus_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->cmd_timeout_us = 100000u;
    cfg->watchdog_steps = 10u;
    cfg->spike_axis = 2u;
    cfg->stuck_joint = -1;
}

void sim_bus_init(sim_bus *bus, sim_world *world, sc_can_port *port, const sim_bus_config *cfg,
                  const sim_bus_hooks *hooks)
{
    memset(bus, 0, sizeof *bus);
    bus->world = world;
    bus->port = port;
    bus->cfg = *cfg;
    if (hooks != NULL) {
        bus->hooks = *hooks;
    }
    sc_e2e_tx_init(&bus->tx_state);
    sc_e2e_tx_init(&bus->tx_ft);
    sc_e2e_rx_init(&bus->rx_cmd);
    sc_e2e_tx_init(&bus->tx_drive);
    sc_secoc_rx_init(&bus->sec, cfg->has_key ? cfg->drive_key : NULL, cfg->epoch);
    sc_secoc_tx_init(&bus->sens_tx, cfg->sensor_auth ? cfg->sensor_key : NULL);
    if (cfg->sensor_auth && cfg->ctrl_epoch != 0u) {
        sc_secoc_tx_epoch(&bus->sens_tx, cfg->ctrl_epoch);
    }
    sim_fault_init(&bus->txf, &cfg->tx_fault);
    sim_fault_init(&bus->rxf, &cfg->rx_fault);
    bus->cmd.mode = SC_JOINT_MODE_STOP;
}

uint64_t sim_bus_step_number(const sim_bus *bus)
{
    return sim_world_state(bus->world)->step;
}

static double clamp(double x, double lim)
{
    if (!isfinite(x)) {
        return 0.0;
    }
    return x > lim ? lim : (x < -lim ? -lim : x);
}

static sc_status send_one(sim_bus *bus, const sc_can_frame *fr)
{
    sc_status st = bus->port->send(bus->port, fr);
    if (st == SC_OK) {
        bus->count.tx_frames++;
    } else {
        bus->count.tx_errors++;
    }
    return st;
}

/* Send through the transmit fault injector. */
static sc_status send_faulty(sim_bus *bus, const sc_can_frame *fr, uint64_t step)
{
    sc_can_frame out[2];
    unsigned n = sim_fault_apply(&bus->txf, fr, step, out), i;
    sc_status first = SC_OK;
    for (i = 0; i < n; ++i) {
        sc_status st = send_one(bus, &out[i]);
        if (first == SC_OK) {
            first = st;
        }
    }
    return first;
}

/* A sensor frame just encoded (status `st`): signed first with sensor_auth
 * (not sent at all while it cannot be: an unsigned secured frame would only
 * be rejected), then through the transmit fault injector. */
static sc_status send_sensor(sim_bus *bus, sc_status st, sc_can_frame *fr, uint64_t step)
{
    if (st == SC_OK && bus->cfg.sensor_auth && sc_secoc_sign(&bus->sens_tx, fr) != SC_OK) {
        bus->count.tx_unsigned++;
        return SC_OK;
    }
    return (st == SC_OK) ? send_faulty(bus, fr, step) : st;
}

sc_status sim_bus_publish(sim_bus *bus)
{
    const sim_state *s = sim_world_state(bus->world);
    sc_proto_joint_state js;
    sc_proto_ft_sensor ft;
    sc_can_frame fr;
    sc_status first = SC_OK, st;
    unsigned i;

    while (sim_fault_release(&bus->txf, s->step, &fr)) {
        st = send_one(bus, &fr);
        if (first == SC_OK) {
            first = st;
        }
    }

    memset(&js, 0, sizeof js);
    for (i = 0; i < 6u; ++i) {
        js.q_rad[i] = clamp(s->q_rad[i], 8.388607);
        js.qd_radps[i] = clamp(s->qd_rad_s[i], 3.2767);
        js.tau_nm[i] = clamp(s->tau_nm[i], 327.67);
    }
    js.step = (uint16_t)(s->step & 0xFFFFu);
    bus->drive_status = (uint8_t)(s->limit_flags & (SC_DRIVE_TORQUE_LIMITED | SC_DRIVE_AT_JOINT_LIMIT));
    bus->drive_status |= bus->watchdog ? (uint8_t)SC_DRIVE_WATCHDOG_STOP : (uint8_t)SC_DRIVE_ENABLED;
    js.drive_status = bus->drive_status;

    memset(&ft, 0, sizeof ft);
    for (i = 0; i < 6u; ++i) {
        double w = s->wrench_meas[i];
        unsigned k;
        for (k = 0; k < bus->cfg.spike_count; ++k) {
            if (bus->cfg.spike_step[k] == s->step && bus->cfg.spike_axis == i) {
                w += bus->cfg.spike_size;
            }
        }
        bus->wrench_published[i] = w;
        ft.wrench_sensor[i] = clamp(w, i < 3u ? 8388.607 : 838.8607);
    }
    ft.step = js.step;
    ft.sensor_status = s->sensor_status;

    if (s->step % SIM_BUS_DRIVE_STATUS_STEPS == 0u) {
        sc_proto_drive_status ds;
        memset(&ds, 0, sizeof ds);
        ds.epoch = bus->sec.epoch;
        ds.rejected = (uint16_t)(bus->rejected > 0xFFFFu ? 0xFFFFu : bus->rejected);
        ds.reject_id = bus->reject_id;
        ds.reject_reason = bus->reject_reason;
        st = sc_proto_encode_drive_status(&ds, sc_e2e_tx_next(&bus->tx_drive), &fr);
        if (st == SC_OK) {
            st = send_one(bus, &fr);
        }
        if (first == SC_OK) {
            first = st;
        }
    }
    if (bus->cfg.sensor_auth) {
        st = sc_proto_encode_joint_state_sec(&js, sc_e2e_tx_next(&bus->tx_state), &fr);
    } else {
        st = sc_proto_encode_joint_state(&js, sc_e2e_tx_next(&bus->tx_state), &fr);
    }
    st = send_sensor(bus, st, &fr, s->step);
    if (first == SC_OK) {
        first = st;
    }
    if (bus->cfg.sensor_auth) {
        st = sc_proto_encode_ft_sensor_sec(&ft, sc_e2e_tx_next(&bus->tx_ft), &fr);
    } else {
        st = sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&bus->tx_ft), &fr);
    }
    st = send_sensor(bus, st, &fr, s->step);
    if (first == SC_OK) {
        first = st;
    }
    return first;
}

static void reject(sim_bus *bus, const sc_can_frame *fr, uint8_t reason)
{
    if (bus->rejected < UINT32_MAX) {
        bus->rejected++;
    }
    bus->reject_id = (uint16_t)(fr->id & 0x7FFu);
    bus->reject_reason = reason;
}

/* One frame after the receive fault injector. */
static int handle(sim_bus *bus, const sc_can_frame *fr, int lockstep)
{
    sc_proto_joint_cmd cmd;
    uint8_t counter = 0;
    sc_status st;
    sc_e2e_verdict verdict;
    const uint16_t step = (uint16_t)(sim_world_state(bus->world)->step & 0xFFFFu);
    if ((fr->flags & SC_CAN_FLAG_ERR) == 0u && fr->id == SC_PROTO_CTRL_STATUS_ID && bus->cfg.sensor_auth) {
        sc_proto_ctrl_status cs;
        /* the controller's epoch: the sensor frames are signed for it */
        if (sc_proto_decode_ctrl_status(fr, &cs, &counter) == SC_OK &&
            (!bus->sens_tx.has_epoch || bus->sens_tx.epoch != cs.epoch)) {
            sc_secoc_tx_epoch(&bus->sens_tx, cs.epoch);
        }
        bus->count.rx_other++;
        return 0;
    }
    if ((fr->flags & SC_CAN_FLAG_ERR) != 0u || fr->id != SC_PROTO_JOINT_CMD_ID) {
        bus->count.rx_other++;
        return 0;
    }
    st = sc_proto_decode_joint_cmd(fr, &cmd, &counter);
    if (st == SC_ERR_CRC) {
        bus->count.rx_crc++;
        reject(bus, fr, SC_REJECT_CRC);
        return 0;
    }
    if (st != SC_OK) {
        bus->count.rx_bad++;
        reject(bus, fr, st == SC_ERR_RANGE ? SC_REJECT_RANGE : SC_REJECT_LENGTH);
        return 0;
    }
    /* only an authentic, fresh command moves the arm (or touches the counter check) */
    st = sc_secoc_verify(&bus->sec, fr);
    if (st != SC_OK) {
        if (st == SC_ERR_FRESHNESS) {
            bus->count.rx_replay++;
        } else {
            bus->count.rx_auth++;
        }
        reject(bus, fr, st == SC_ERR_FRESHNESS ? SC_REJECT_FRESHNESS : SC_REJECT_MAC);
        return 0;
    }
    verdict = sc_e2e_check(&bus->rx_cmd, counter);
    if (verdict == SC_E2E_REPEATED) {
        bus->count.rx_repeated++;
        return 0;
    }
    if (verdict == SC_E2E_SKIPPED) {
        bus->count.rx_skipped++;
    }
    if (lockstep && cmd.step != step) {
        bus->count.stale++;
        return 0;
    }
    bus->cmd = cmd;
    bus->have_cmd = 1;
    bus->fresh = 1;
    return 1;
}

int sim_bus_receive(sim_bus *bus, const sc_can_frame *frame, int lockstep)
{
    sc_can_frame out[2];
    unsigned n, i;
    int fresh = 0;
    bus->count.rx_frames++;
    n = sim_fault_apply(&bus->rxf, frame, sim_world_state(bus->world)->step, out);
    for (i = 0; i < n; ++i) {
        fresh |= handle(bus, &out[i], lockstep);
    }
    return fresh;
}

/* Delayed received frames due now. */
static int release_rx(sim_bus *bus, int lockstep)
{
    sc_can_frame fr;
    int fresh = 0;
    while (sim_fault_release(&bus->rxf, sim_world_state(bus->world)->step, &fr)) {
        fresh |= handle(bus, &fr, lockstep);
    }
    return fresh;
}

int sim_bus_wait_command(sim_bus *bus, uint32_t timeout_us)
{
    const int have_clock = bus->hooks.now_ns != NULL;
    const uint64_t deadline = have_clock ? bus->hooks.now_ns(bus->hooks.ctx) + (uint64_t)timeout_us * 1000u : 0u;
    unsigned i;
    (void)release_rx(bus, 1);
    for (i = 0; i < SIM_BUS_MAX_RX && !bus->fresh; ++i) {
        uint32_t wait = timeout_us;
        sc_can_frame fr;
        sc_status st;
        if (bus->hooks.stop != NULL && bus->hooks.stop(bus->hooks.ctx)) {
            break;
        }
        if (have_clock) {
            const uint64_t now = bus->hooks.now_ns(bus->hooks.ctx);
            if (now >= deadline) {
                break;
            }
            wait = (uint32_t)((deadline - now + 999u) / 1000u);
        }
        st = bus->port->recv(bus->port, &fr, wait);
        if (st == SC_ERR_TIMEOUT) {
            if (!have_clock) {
                break;
            }
            continue;
        }
        if (st != SC_OK) {
            bus->count.rx_port_errors++;
            break;
        }
        (void)sim_bus_receive(bus, &fr, 1);
    }
    return bus->fresh;
}

int sim_bus_drain(sim_bus *bus)
{
    unsigned i;
    (void)release_rx(bus, 0);
    for (i = 0; i < SIM_BUS_MAX_RX; ++i) {
        sc_can_frame fr;
        sc_status st = bus->port->recv(bus->port, &fr, 0u);
        if (st == SC_ERR_TIMEOUT) {
            break;
        }
        if (st != SC_OK) {
            bus->count.rx_port_errors++;
            break;
        }
        (void)sim_bus_receive(bus, &fr, 0);
    }
    return bus->fresh;
}

void sim_bus_advance(sim_bus *bus)
{
    const uint64_t step = sim_world_state(bus->world)->step;
    double qd[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    unsigned i;
    if (bus->fresh) {
        bus->misses = 0;
        if (bus->watchdog && bus->cmd.mode == SC_JOINT_MODE_STOP) {
            bus->watchdog = 0; /* a fresh STOP re-enables the drives */
        }
    } else {
        bus->count.late++;
        bus->misses++;
        if (bus->cfg.watchdog_steps > 0u && bus->misses >= bus->cfg.watchdog_steps && !bus->watchdog) {
            bus->watchdog = 1;
            bus->count.watchdog_trips++;
        }
    }
    if (!bus->watchdog && bus->have_cmd && bus->cmd.mode == SC_JOINT_MODE_VELOCITY) {
        for (i = 0; i < 6u; ++i) {
            qd[i] = bus->cmd.qd_radps[i];
        }
    }
    if (bus->cfg.stuck_joint >= 0 && step >= bus->cfg.stuck_step) {
        sim_world_stick_joint(bus->world, (unsigned)bus->cfg.stuck_joint);
    }
    sim_world_command(bus->world, qd);
    sim_world_step(bus->world);
    bus->last_fresh = bus->fresh;
    bus->fresh = 0;
}
