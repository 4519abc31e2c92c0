/*
 * Frames in: decode and E2E checks of every consumed frame, the task's
 * storage, TASK_CMD commands turned into state-machine events, and the
 * freshness of the sensor streams at the start of a step.
 */
#include <string.h>
#include "ctrl_internal.h"

static uint32_t inc_sat(uint32_t x)
{
    return (x < UINT32_MAX) ? x + 1u : x;
}

CTRL_STAGE unsigned ctrl_reject_window(const sc_ctrl *c)
{
    unsigned i, n = 0;
    for (i = 0; i < c->reject_n && i < SC_CTRL_REJECT_WINDOW_MAX; ++i) {
        if (c->cycle - c->reject_cycle[i] < c->params.reject_window_cycles) {
            ++n;
        }
    }
    return n;
}

CTRL_STAGE CTRL_COLD void ctrl_reject(sc_ctrl *c, uint32_t can_id, uint8_t reason)
{
    const unsigned k = c->params.reject_window_max;
    sc_status st = SC_ERR_CRC;
    uint8_t fault = SC_CTRL_FAULT_CRC;
    if (reason == SC_REJECT_NONE || reason >= SC_REJECT_COUNT) {
        reason = SC_REJECT_CRC;
    }
    switch (reason) {
    case SC_REJECT_LENGTH:
        c->diag.crc_errors = inc_sat(c->diag.crc_errors);
        st = SC_ERR_BAD_FRAME;
        break;
    case SC_REJECT_RANGE:
        c->diag.range_errors = inc_sat(c->diag.range_errors);
        st = SC_ERR_RANGE;
        break;
    case SC_REJECT_COUNTER:
        c->diag.counter_errors = inc_sat(c->diag.counter_errors);
        st = SC_ERR_COUNTER;
        fault = SC_CTRL_FAULT_COUNTER;
        break;
    case SC_REJECT_FRESHNESS:
        st = SC_ERR_COUNTER; /* the authentication layer's (a replayed or stale freshness value) */
        break;
    case SC_REJECT_MAC:
        st = SC_ERR_BAD_FRAME;
        break;
    default:
        c->diag.crc_errors = inc_sat(c->diag.crc_errors);
        break;
    }
    c->diag.rejects = inc_sat(c->diag.rejects);
    c->diag.reject_id = can_id;
    c->diag.reject_reason = reason;
    /* the ring keeps the cycles of the last k rejects: the k-th within the window latches */
    c->reject_cycle[c->reject_head] = c->cycle;
    c->reject_head = (c->reject_head + 1u < k && c->reject_head + 1u < SC_CTRL_REJECT_WINDOW_MAX) ? c->reject_head + 1u : 0u;
    if (c->reject_n < k) {
        ++c->reject_n;
    }
    if (ctrl_reject_window(c) >= k) {
        ctrl_fault(c, fault, st);
    }
}

CTRL_STAGE CTRL_COLD void ctrl_clear_diag(sc_ctrl *c)
{
    c->diag.crc_errors = 0;
    c->diag.counter_errors = 0;
    c->diag.range_errors = 0;
    c->diag.stale_total = 0;
    c->diag.late_total = 0;
    c->diag.rejects = 0;
    c->diag.reject_id = 0;
    c->diag.reject_reason = SC_REJECT_NONE;
    c->diag.reset_refused = SC_CTRL_FAULT_NONE;
}

/* TASK_CONFIG, TASK_NORMAL, TASK_SEGMENT, a segment's TASK_MOTION and PROGRAM are
 * taken in IDLE, ARMED (which disarms) and FAULT. */
static CTRL_COLD int task_editable(sc_ctrl *c)
{
    if (ctrl_moving(c->state)) {
        return 0;
    }
    ctrl_fire(c, CTRL_EV_TASK_EDIT, SC_CTRL_FAULT_NONE, SC_OK);
    return 1;
}

static CTRL_COLD void handle_command(sc_ctrl *c, uint8_t cmd, uint8_t arg)
{
    const uint8_t s = c->state;
    switch (cmd) {
    case SC_TASK_COMMAND_NONE:
        break;
    case SC_TASK_COMMAND_ARM:
        if (s == SC_CTRL_STATE_IDLE || s == SC_CTRL_STATE_ARMED) {
            const sc_status st = ctrl_task_arm(c);
            if (st != SC_OK) {
                ctrl_fault(c, SC_CTRL_FAULT_CONFIG, st);
                return;
            }
        }
        ctrl_fire(c, CTRL_EV_ARM, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    case SC_TASK_COMMAND_START:
        if (s == SC_CTRL_STATE_ARMED) {
            unsigned k;
            for (k = 0; k < c->n_slots; ++k) {
                if (!(c->force_sp_n[k] <= c->force_max_n)) {
                    ctrl_fault(c, SC_CTRL_FAULT_CONFIG, SC_ERR_BAD_CONFIG);
                    return;
                }
            }
        }
        ctrl_fire(c, CTRL_EV_START, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    case SC_TASK_COMMAND_STOP:
        ctrl_fire(c, CTRL_EV_STOP, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    case SC_TASK_COMMAND_RETRACT:
        ctrl_fire(c, CTRL_EV_RETRACT, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    case SC_TASK_COMMAND_ABORT:
        ctrl_fire(c, CTRL_EV_ABORT, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    case SC_TASK_COMMAND_RESET:
        ctrl_fire(c, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    case SC_TASK_COMMAND_CLEAR_DIAG:
        ctrl_clear_diag(c); /* no state change: the counters only */
        break;
    case SC_TASK_COMMAND_PROGRAM:
        if (task_editable(c)) {
            c->program_len = arg; /* checked at ARM (program_error LENGTH) */
            ctrl_clear_motion(c); /* a new program (or none): no motion of an earlier one stays live */
        } else {
            ctrl_fault(c, SC_CTRL_FAULT_COMMAND, SC_ERR_BAD_CONFIG); /* a program cannot change while moving */
        }
        break;
    default:
        ctrl_fire(c, CTRL_EV_BAD_COMMAND, SC_CTRL_FAULT_NONE, SC_OK);
        break;
    }
}

static sc_status dispatch(sc_ctrl *c, const sc_proto_msg *m)
{
    unsigned k;
    switch (m->kind) {
    case SC_PROTO_JOINT_STATE:
    case SC_PROTO_JOINT_STATE_SEC:
        c->js = m->u.joint_state;
        c->js_new = 1;
        c->js_seen = 1;
        break;
    case SC_PROTO_DRIVE_STATUS:
        c->drive = m->u.drive_status;
        if (!c->sec_tx.has_epoch || c->sec_tx.epoch != c->drive.epoch) {
            sc_secoc_tx_epoch(&c->sec_tx, c->drive.epoch);
        }
        break;
    case SC_PROTO_FT_SENSOR:
    case SC_PROTO_FT_SENSOR_SEC:
        c->ft = m->u.ft_sensor;
        c->ft_new = 1;
        c->ft_seen = 1;
        break;
    case SC_PROTO_TASK_CMD:
        handle_command(c, m->u.task_cmd.command, m->u.task_cmd.arg);
        break;
    case SC_PROTO_TASK_CONFIG:
        if (!task_editable(c)) {
            return SC_ERR_BAD_CONFIG;
        }
        c->task = m->u.task_config;
        c->task_valid = 1;
        c->program_len = 0u; /* a new task has no program until one is sent */
        memset(c->program, 0, sizeof c->program);
        c->motion_mode = c->task.motion_mode;
        ctrl_clear_motion(c);
        break;
    case SC_PROTO_TASK_NORMAL:
        if (!task_editable(c)) {
            return SC_ERR_BAD_CONFIG;
        }
        k = m->u.task_normal.slot;
        if (k < SC_CTRL_SLOTS) {
            c->normal_msg[k] = m->u.task_normal;
            c->normal_valid[k] = 1;
        }
        break;
    case SC_PROTO_TASK_FORCE:
        c->ramping = 0u;
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            if (c->state != SC_CTRL_STATE_IDLE && c->state != SC_CTRL_STATE_FAULT &&
                !(m->u.task_force.force_n[k] <= c->force_max_n)) {
                ctrl_fault(c, SC_CTRL_FAULT_CONFIG, SC_ERR_BAD_CONFIG);
                return SC_ERR_BAD_CONFIG;
            }
        }
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            c->force_sp_n[k] = m->u.task_force.force_n[k];
            c->force_ref_n[k] = c->force_sp_n[k]; /* the script's set-point: a step */
            c->diag.force_setpoint_n[k] = c->force_sp_n[k];
        }
        break;
    case SC_PROTO_TASK_MOTION: {
        const sc_proto_task_motion *t = &m->u.task_motion;
        const unsigned mode = t->mode;
        const unsigned slot = (mode == SC_MOTION_MODE_LOCAL) ? t->slot : 0u;
        if (mode > 2u || slot >= SC_CTRL_SLOTS) {
            ctrl_fault(c, SC_CTRL_FAULT_COMMAND, SC_ERR_RANGE); /* an authentic but invalid task frame */
            return SC_ERR_RANGE;
        }
        if (t->segment != 0u) {
            /* a program segment's motion: stored, checked at ARM */
            if (!task_editable(c)) {
                return SC_ERR_BAD_CONFIG;
            }
            memcpy(&c->program[t->segment - 1u].motion, t, sizeof *t);
            break;
        }
        c->motion_mode = (uint8_t)mode;
        c->motion_mask[mode][slot] = t->mask;
        for (k = 0; k < 6u; ++k) {
            c->motion_value[mode][slot][k] = t->value[k];
        }
        break;
    }
    case SC_PROTO_TASK_SEGMENT:
        if (!task_editable(c)) {
            return SC_ERR_BAD_CONFIG;
        }
        /* index < SC_CTRL_SEGMENTS: the DBC's range; the segment's motion is
         * its TASK_MOTION sent after this frame (none: it holds still) */
        memcpy(&c->program[m->u.task_segment.index].end, &m->u.task_segment, sizeof m->u.task_segment);
        memset(&c->program[m->u.task_segment.index].motion, 0, sizeof c->program[0].motion);
        c->program[m->u.task_segment.index].have = 1u;
        break;
    default:
        break;
    }
    return SC_OK;
}

/* sc_proto_decode() of the consumed kinds only: the decoders of the frames the
 * controller sends itself (and their unpack code) stay out of the firmware image. */
static sc_status decode_consumed(sc_proto_kind kind, const sc_can_frame *f, sc_proto_msg *m)
{
    sc_status st;
    memset(m, 0, sizeof *m);
    switch (kind) {
    case SC_PROTO_JOINT_STATE: st = sc_proto_decode_joint_state(f, &m->u.joint_state, &m->counter); break;
    case SC_PROTO_FT_SENSOR: st = sc_proto_decode_ft_sensor(f, &m->u.ft_sensor, &m->counter); break;
    case SC_PROTO_JOINT_STATE_SEC: st = sc_proto_decode_joint_state_sec(f, &m->u.joint_state, &m->counter); break;
    case SC_PROTO_FT_SENSOR_SEC: st = sc_proto_decode_ft_sensor_sec(f, &m->u.ft_sensor, &m->counter); break;
    case SC_PROTO_DRIVE_STATUS: st = sc_proto_decode_drive_status(f, &m->u.drive_status, &m->counter); break;
    case SC_PROTO_TASK_CMD: st = sc_proto_decode_task_cmd(f, &m->u.task_cmd, &m->counter); break;
    case SC_PROTO_TASK_CONFIG: st = sc_proto_decode_task_config(f, &m->u.task_config, &m->counter); break;
    case SC_PROTO_TASK_NORMAL: st = sc_proto_decode_task_normal(f, &m->u.task_normal, &m->counter); break;
    case SC_PROTO_TASK_FORCE: st = sc_proto_decode_task_force(f, &m->u.task_force, &m->counter); break;
    case SC_PROTO_TASK_MOTION: st = sc_proto_decode_task_motion(f, &m->u.task_motion, &m->counter); break;
    case SC_PROTO_TASK_SEGMENT: st = sc_proto_decode_task_segment(f, &m->u.task_segment, &m->counter); break;
    default: return SC_ERR_BAD_FRAME;
    }
    m->kind = (st == SC_OK) ? kind : SC_PROTO_MSG_COUNT;
    return st;
}

/* The SecOC check of a secured frame (a TASK_* frame, or a sensor variant
 * with sensor_auth), before anything else of it is looked at: SC_OK authentic
 * and fresh; SC_ERR_MAC or SC_ERR_FRESHNESS rejected and counted here; any
 * other status (a CRC or length error) is left to the decode, which rejects
 * the frame with that reason. */
static sc_status verify_secured(sc_ctrl *c, sc_secoc_rx *rx, const sc_can_frame *f)
{
    sc_status st = sc_e2e_verify(f);
    if (st != SC_OK) {
        return st;
    }
    st = sc_secoc_verify(rx, f);
    if (st == SC_ERR_MAC || st == SC_ERR_FRESHNESS) {
        ctrl_reject(c, f->id, (st == SC_ERR_MAC) ? (uint8_t)SC_REJECT_MAC : (uint8_t)SC_REJECT_FRESHNESS);
    }
    return st;
}

void sc_ctrl_bus_error(sc_ctrl *c, sc_status status)
{
    if (c == NULL || !c->initialised) {
        return;
    }
    if (status == SC_ERR_BUS_OFF) {
        c->bus_off = 1;
        ctrl_fault(c, SC_CTRL_FAULT_BUS_OFF, SC_ERR_BUS_OFF);
    }
}

sc_status sc_ctrl_rx(sc_ctrl *c, const sc_can_frame *f)
{
    sc_proto_kind kind;
    sc_proto_msg msg;
    sc_e2e_verdict verdict;
    sc_status st;
    int stream;
    if (c == NULL || f == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (!c->initialised) {
        return SC_ERR_BAD_PARAM;
    }
    if ((f->flags & SC_CAN_FLAG_ERR) != 0u) {
        if ((f->id & SC_CTRL_CAN_ERR_BUSOFF) != 0u) {
            sc_ctrl_bus_error(c, SC_ERR_BUS_OFF);
            return SC_ERR_BUS_OFF;
        }
        return SC_OK;
    }
    kind = sc_proto_kind_of(f->id);
    switch (kind) {
    case SC_PROTO_JOINT_STATE:
    case SC_PROTO_FT_SENSOR:
        if (c->params.sensor_auth) {
            /* an unauthenticated sensor frame where only authenticated ones count */
            ctrl_reject(c, f->id, SC_REJECT_MAC);
            return SC_ERR_MAC;
        }
        break;
    case SC_PROTO_JOINT_STATE_SEC:
    case SC_PROTO_FT_SENSOR_SEC:
        if (!c->params.sensor_auth) {
            return SC_OK; /* the plain streams are in use */
        }
        st = verify_secured(c, &c->sec_sensor, f);
        if (st == SC_ERR_MAC || st == SC_ERR_FRESHNESS) {
            return st;
        }
        if (st == SC_OK) {
            c->sensor_link_up = 1;
        }
        break;
    case SC_PROTO_DRIVE_STATUS:
        break;
    case SC_PROTO_TASK_CMD:
    case SC_PROTO_TASK_CONFIG:
    case SC_PROTO_TASK_NORMAL:
    case SC_PROTO_TASK_FORCE:
    case SC_PROTO_TASK_MOTION:
    case SC_PROTO_TASK_SEGMENT:
        /* authentic and fresh before anything else is looked at (a forged
         * frame must not reach the range checks or the alive counters);
         * a CRC or length error is left to the decode below */
        st = verify_secured(c, &c->sec_rx, f);
        if (st == SC_ERR_MAC || st == SC_ERR_FRESHNESS) {
            return st;
        }
        break;
    default:
        return SC_OK; /* not ours (our own frames, other nodes) */
    }
    /* the drives' and sensor's frames; everything else consumed is a (secured) task frame */
    stream = (kind == SC_PROTO_JOINT_STATE || kind == SC_PROTO_FT_SENSOR || kind == SC_PROTO_DRIVE_STATUS ||
              kind == SC_PROTO_JOINT_STATE_SEC || kind == SC_PROTO_FT_SENSOR_SEC);
    st = decode_consumed(kind, f, &msg);
    if (st == SC_ERR_CRC || st == SC_ERR_BAD_FRAME) {
        ctrl_reject(c, f->id, (st == SC_ERR_CRC) ? (uint8_t)SC_REJECT_CRC : (uint8_t)SC_REJECT_LENGTH);
        return st;
    }
    if (st == SC_ERR_RANGE) {
        if (stream) {
            ctrl_reject(c, f->id, SC_REJECT_RANGE);
        } else {
            /* an authenticated task frame with a field
             * out of range is an invalid command: latch at once */
            c->diag.range_errors = inc_sat(c->diag.range_errors);
            ctrl_fault(c, SC_CTRL_FAULT_COMMAND, st);
        }
        return st;
    }
    if (st != SC_OK) {
        return st;
    }
    verdict = sc_e2e_check(&c->e2e[kind], msg.counter);
    if (verdict == SC_E2E_REPEATED) {
        ctrl_reject(c, f->id, SC_REJECT_COUNTER);
        return SC_ERR_COUNTER; /* the same data again: discard */
    }
    if (verdict == SC_E2E_SKIPPED) {
        if (stream || c->params.task_counter_strict) {
            ctrl_reject(c, f->id, SC_REJECT_COUNTER); /* frames were lost; this one is fresh and kept */
        } else {
            c->diag.counter_errors = inc_sat(c->diag.counter_errors); /* a restarted script: counted only */
        }
    }
    if (!stream) {
        c->task_seen_cycle = c->cycle; /* the task heartbeat: any accepted TASK_* frame */
    } else if (kind == SC_PROTO_JOINT_STATE || kind == SC_PROTO_JOINT_STATE_SEC) {
        c->bus_off = 0; /* the bus carries valid frames again (BUS_OFF's cause) */
    }
    st = dispatch(c, &msg);
    if (st == SC_OK && verdict == SC_E2E_SKIPPED) {
        st = SC_ERR_COUNTER;
    }
    return st;
}

int sc_ctrl_ready(const sc_ctrl *c)
{
    if (c == NULL || !c->initialised) {
        return 0;
    }
    return c->js_new && c->ft_new && (!c->params.lockstep || c->ft.step == c->js.step);
}

CTRL_STAGE int ctrl_take_fresh(sc_ctrl *c)
{
    const int js_fresh = c->js_new;
    const int ft_fresh = c->ft_new && (!c->params.lockstep || c->ft.step == c->js.step);
    c->js_new = 0;
    if (ft_fresh) {
        c->ft_new = 0;
    }
    c->js_stale = js_fresh ? 0u : (c->js_stale < UINT32_MAX ? c->js_stale + 1u : c->js_stale);
    c->ft_stale = ft_fresh ? 0u : (c->ft_stale < UINT32_MAX ? c->ft_stale + 1u : c->ft_stale);
    if ((!js_fresh || !ft_fresh) && c->diag.stale_total < UINT32_MAX) {
        ++c->diag.stale_total;
    }
    if (c->state != SC_CTRL_STATE_FAULT) {
        const int watching = c->state != SC_CTRL_STATE_IDLE || c->taring;
        if ((c->js_seen || watching) && c->js_stale > c->params.stale_cycles) {
            ctrl_fault(c, SC_CTRL_FAULT_STATE_STALE, SC_ERR_TIMEOUT);
        } else if ((c->ft_seen || watching) && c->ft_stale > c->params.stale_cycles) {
            ctrl_fault(c, SC_CTRL_FAULT_FT_STALE, SC_ERR_TIMEOUT);
        }
    }
    return js_fresh;
}
