/*
 * The controller's state machine: one table of (state, event, guard) ->
 * (next state, action) rows and ctrl_fire(), the only writer of
 * sc_ctrl::state. Everything else raises events. docs/controller.md, "State
 * machine", is generated from this table and checked against it
 * (tests/ctrl/test_state.c).
 */
#include <string.h>
#include "ctrl_internal.h"

#define S(x) (uint8_t)(1u << SC_CTRL_STATE_##x)
#define S_MOVING (uint8_t)(S(APPROACH) | S(CONTACT) | S(RETRACT))
#define S_NOT_FAULT (uint8_t)(S(IDLE) | S(ARMED) | S_MOVING)
#define ROW(from, ev, g, next, act) {(from), CTRL_EV_##ev, CTRL_G_##g, SC_CTRL_STATE_##next, CTRL_A_##act, 0, SC_OK}
#define FAULT_ROW(from, ev, g, fault, st) \
    {(from), CTRL_EV_##ev, CTRL_G_##g, SC_CTRL_STATE_FAULT, CTRL_A_LATCH, SC_CTRL_FAULT_##fault, (st)}

/* The first row that matches wins; an event without a row is ignored in
 * that state. */
static const ctrl_transition table[] = {
    /* faults: the first one is latched until RESET */
    {S_NOT_FAULT, CTRL_EV_FAULT, CTRL_G_NONE, SC_CTRL_STATE_FAULT, CTRL_A_LATCH, SC_CTRL_FAULT_NONE, SC_OK},
    FAULT_ROW(S_NOT_FAULT, ABORT, NONE, ABORTED, SC_OK),
    FAULT_ROW(S_NOT_FAULT, BAD_COMMAND, NONE, COMMAND, SC_ERR_BAD_PARAM),
    /* arming: validate the task (before the event), then tare in IDLE */
    ROW(S(IDLE) | S(ARMED), ARM, NONE, IDLE, TARE_START),
    FAULT_ROW(S_MOVING, ARM, NONE, COMMAND, SC_ERR_BAD_PARAM),
    ROW(S(IDLE), TARED, TARING, ARMED, ARMED),
    ROW(S(IDLE), TASK_EDIT, TARING, IDLE, DISARM),
    ROW(S(ARMED), TASK_EDIT, NONE, IDLE, DISARM),
    /* start */
    ROW(S(ARMED), START, SLOTS, APPROACH, ENTER),
    ROW(S(ARMED), START, NO_SLOTS, CONTACT, ENTER),
    ROW(S(IDLE), START, TARING, IDLE, START_PENDING),
    FAULT_ROW(S(IDLE), START, NOT_TARING, COMMAND, SC_ERR_BAD_PARAM),
    FAULT_ROW(S(RETRACT), START, NONE, COMMAND, SC_ERR_BAD_PARAM),
    /* motion */
    ROW(S(APPROACH), ALL_MADE, NONE, CONTACT, NONE),
    ROW(S(APPROACH) | S(CONTACT), STOP, NONE, RETRACT, ENTER),
    ROW(S(APPROACH) | S(CONTACT), RETRACT, NONE, RETRACT, ENTER),
    ROW(S(RETRACT), RETRACTED, NOT_TIMED_OUT, IDLE, GO_IDLE),
    /* the task stream went silent: the motion was ramped to zero, then hold or retract */
    FAULT_ROW(S(APPROACH) | S(CONTACT), TASK_TIMEOUT, HOLD, TASK_TIMEOUT, SC_ERR_TIMEOUT),
    ROW(S(APPROACH) | S(CONTACT), TASK_TIMEOUT, RETRACT, RETRACT, TIMEOUT_RETRACT),
    FAULT_ROW(S(RETRACT), RETRACTED, TIMED_OUT, TASK_TIMEOUT, SC_ERR_TIMEOUT),
    /* back to IDLE: a fault only once its cause is gone */
    ROW(S(IDLE) | S(ARMED), STOP, NONE, IDLE, GO_IDLE),
    ROW(S(FAULT), RESET, CAUSE_GONE, IDLE, RESET_FAULT),
    ROW(S(FAULT), RESET, CAUSE_HELD, FAULT, REFUSE_RESET),
    ROW(S(IDLE) | S(ARMED), RESET, NONE, IDLE, GO_IDLE),
    FAULT_ROW(S_MOVING, RESET, NONE, COMMAND, SC_ERR_BAD_PARAM),
};

static const char *const event_names[CTRL_EV_COUNT] = {"FAULT", "ARM", "START", "STOP", "RETRACT", "ABORT", "RESET",
                                                       "BAD_COMMAND", "TASK_EDIT", "TARED", "ALL_MADE",
                                                       "RETRACTED", "TASK_TIMEOUT"};
static const char *const guard_names[CTRL_G_COUNT] = {"",
                                                      "taring",
                                                      "not taring",
                                                      "contacts expected",
                                                      "free motion",
                                                      "cause gone",
                                                      "cause holds",
                                                      "task_timeout_retract off",
                                                      "task_timeout_retract on",
                                                      "after TASK_TIMEOUT",
                                                      "not after TASK_TIMEOUT"};
static const char *const action_names[CTRL_A_COUNT] = {"",           "LATCH",         "GO_IDLE",      "DISARM",
                                                       "RESET_FAULT", "TARE_START",    "START_PENDING", "ENTER",
                                                       "ARMED",       "REFUSE_RESET", "TIMEOUT_RETRACT"};

/* When the cause of a latched fault is gone, per fault (docs/controller.md,
 * "Faults", the column "RESET once"). */
enum {
    CAUSE_EVENT = 0, /* a one-off event (a command, the task's own limit): gone at once */
    CAUSE_JS,        /* JOINT_STATE frames are fresh again */
    CAUSE_FT,        /* FT_SENSOR frames are fresh again */
    CAUSE_WINDOW,    /* the reject window holds fewer than reject_window_max */
    CAUSE_SENSED,    /* fresh sensors, and the last sensed step found the condition gone (sc_ctrl::causes) */
    CAUSE_BUS        /* a valid frame arrived since the bus-off */
};
static const uint8_t fault_cause[] = {
    CAUSE_EVENT,  /* NONE */
    CAUSE_JS,     /* STATE_STALE */
    CAUSE_FT,     /* FT_STALE */
    CAUSE_WINDOW, /* COUNTER */
    CAUSE_WINDOW, /* CRC */
    CAUSE_SENSED, /* FORCE_LIMIT: the compensated force back below force_max */
    CAUSE_SENSED, /* SPEED_LIMIT: joint and tool speeds below their fault limits */
    CAUSE_SENSED, /* JOINT_LIMIT: every joint within its limits minus joint_margin_rad */
    CAUSE_SENSED, /* GEOMETRY: the sensed state is finite again */
    CAUSE_BUS,    /* BUS_OFF */
    CAUSE_EVENT,  /* TRAVEL_LIMIT */
    CAUSE_EVENT,  /* CONTACT_LOST */
    CAUSE_EVENT,  /* CONFIG */
    CAUSE_EVENT,  /* ABORTED */
    CAUSE_SENSED, /* TRACKING: the arm still (every joint below tracking_error_max_radps) */
    CAUSE_SENSED, /* SENSOR_FAULT: the sensor's status without fault and saturation */
    CAUSE_EVENT,  /* COMMAND */
    CAUSE_EVENT,  /* TASK_TIMEOUT: the RESET is the task's sign of life */
    CAUSE_EVENT,  /* CONDITION: a program's stop condition said so */
};

const ctrl_transition *ctrl_transitions(unsigned *n_rows)
{
    if (n_rows != NULL) {
        *n_rows = (unsigned)(sizeof table / sizeof table[0]);
    }
    return table;
}

const char *ctrl_event_name(unsigned ev)
{
    return (ev < CTRL_EV_COUNT) ? event_names[ev] : "?";
}

const char *ctrl_guard_name(unsigned g)
{
    return (g < CTRL_G_COUNT) ? guard_names[g] : "?";
}

const char *ctrl_action_name(unsigned a)
{
    return (a < CTRL_A_COUNT) ? action_names[a] : "?";
}

CTRL_STAGE int ctrl_moving(uint8_t s)
{
    return s == SC_CTRL_STATE_APPROACH || s == SC_CTRL_STATE_CONTACT || s == SC_CTRL_STATE_RETRACT;
}

static int guard_holds(const sc_ctrl *c, uint8_t g)
{
    switch (g) {
    case CTRL_G_TARING:
        return c->taring != 0;
    case CTRL_G_NOT_TARING:
        return c->taring == 0;
    case CTRL_G_SLOTS:
        return c->n_slots > 0u;
    case CTRL_G_NO_SLOTS:
        return c->n_slots == 0u;
    case CTRL_G_CAUSE_GONE:
        return !ctrl_fault_cause_held(c);
    case CTRL_G_CAUSE_HELD:
        return ctrl_fault_cause_held(c);
    case CTRL_G_HOLD:
        return !c->params.task_timeout_retract;
    case CTRL_G_RETRACT:
        return c->params.task_timeout_retract;
    case CTRL_G_TIMED_OUT:
        return c->timeout_retract;
    case CTRL_G_NOT_TIMED_OUT:
        return !c->timeout_retract;
    default:
        return 1;
    }
}

/* Stop everything in motion: no tare, no pending start or entry, no held command. */
static void stop_all(sc_ctrl *c)
{
    c->taring = 0;
    c->start_pending = 0;
    c->enter_pending = 0;
    c->timeout_retract = 0;
    if (c->segment != SC_CTRL_NO_SEGMENT) {
        ctrl_clear_motion(c); /* the last segment's motion is not the script's */
    }
    c->segment = SC_CTRL_NO_SEGMENT;
    c->diag.segment = SC_CTRL_NO_SEGMENT;
    ctrl_hold_clear(c);
}

CTRL_STAGE int ctrl_fault_cause_held(const sc_ctrl *c)
{
    const uint32_t lim = c->params.stale_cycles;
    const int js_fresh = c->js_seen && c->js_stale <= lim;
    const int ft_fresh = c->ft_seen && c->ft_stale <= lim;
    switch ((c->fault < sizeof fault_cause) ? fault_cause[c->fault] : CAUSE_EVENT) {
    case CAUSE_JS:
        return !js_fresh;
    case CAUSE_FT:
        return !ft_fresh;
    case CAUSE_WINDOW:
        return ctrl_reject_window(c) >= c->params.reject_window_max;
    case CAUSE_SENSED:
        return !js_fresh || !ft_fresh || ((c->causes >> c->fault) & 1u) != 0u;
    case CAUSE_BUS:
        return c->bus_off;
    default:
        return 0;
    }
}

/* RESET from FAULT: clear the latched fault and the receive state; the
 * diagnostic counters stay (TASK_CMD CLEAR_DIAG clears them). */
static CTRL_COLD void reset_fault(sc_ctrl *c)
{
    unsigned i;
    stop_all(c);
    c->fault = SC_CTRL_FAULT_NONE;
    c->fault_status = SC_OK;
    for (i = 0; i < (unsigned)SC_PROTO_MSG_COUNT; ++i) {
        sc_e2e_rx_init(&c->e2e[i]);
    }
    c->bus_off = 0;
    c->diag.reset_refused = SC_CTRL_FAULT_NONE;
    c->js_seen = 0;
    c->ft_seen = 0;
    c->js_new = 0;
    c->ft_new = 0;
    c->js_stale = 0;
    c->ft_stale = 0;
    c->diag.tared = 0;
    c->diag.travel_m = CM_ZERO;
}

/* The row that applies to `ev` in the current state, or NULL. */
static const ctrl_transition *find_row(const sc_ctrl *c, ctrl_event ev)
{
    unsigned i;
    for (i = 0; i < sizeof table / sizeof table[0]; ++i) {
        const ctrl_transition *t = &table[i];
        if (t->event == (uint8_t)ev && ((t->from_mask >> c->state) & 1u) != 0u && guard_holds(c, t->guard)) {
            return t;
        }
    }
    return NULL;
}

/* Writes the state of row r and runs its action. Returns the event the
 * action raises in turn (a START that waited for the tare), or
 * CTRL_EV_COUNT for none. */
static ctrl_event apply(sc_ctrl *c, const ctrl_transition *r, uint8_t fault, sc_status st)
{
    ctrl_event then = CTRL_EV_COUNT;
    c->state = r->next;
    switch (r->action) {
    case CTRL_A_LATCH:
        c->fault = (r->fault != SC_CTRL_FAULT_NONE) ? r->fault : fault;
        c->fault_status = (r->fault != SC_CTRL_FAULT_NONE) ? r->status : st;
        stop_all(c);
        break;
    case CTRL_A_GO_IDLE:
        stop_all(c);
        break;
    case CTRL_A_DISARM:
        stop_all(c);
        c->diag.tared = 0;
        break;
    case CTRL_A_RESET_FAULT:
        reset_fault(c);
        break;
    case CTRL_A_REFUSE_RESET:
        c->diag.reset_refused = c->fault;
        break;
    case CTRL_A_TIMEOUT_RETRACT:
        c->enter_pending = 1;
        c->timeout_retract = 1;
        break;
    case CTRL_A_TARE_START:
        c->taring = 1;
        c->start_pending = 0;
        c->tare_count = 0;
        cm_zero(c->tare_sum_sensor, 6u);
        c->diag.tared = 0;
        break;
    case CTRL_A_START_PENDING:
        c->start_pending = 1;
        break;
    case CTRL_A_ENTER:
        c->enter_pending = 1;
        break;
    case CTRL_A_ARMED:
        c->taring = 0;
        c->diag.tared = 1;
        if (c->start_pending) {
            c->start_pending = 0;
            then = CTRL_EV_START;
        }
        break;
    default:
        break;
    }
    return then;
}

CTRL_STAGE CTRL_COLD void ctrl_fire(sc_ctrl *c, ctrl_event ev, uint8_t fault, sc_status st)
{
    /* at most two rows: an action raises at most one event (ARMED: the
     * waiting START), whose row (ARMED + START) raises none */
    unsigned n;
    for (n = 0; n < 2u && ev < CTRL_EV_COUNT; ++n) {
        const ctrl_transition *r = find_row(c, ev);
        if (r == NULL) {
            return;
        }
        ev = apply(c, r, fault, st);
    }
}

CTRL_STAGE void ctrl_fault(sc_ctrl *c, uint8_t fault, sc_status st)
{
    ctrl_clear_model_diag(c); /* a cycle that faults leaves no model of its own */
    ctrl_fire(c, CTRL_EV_FAULT, fault, st);
}

CTRL_STAGE void ctrl_state_init(sc_ctrl *c)
{
    c->state = SC_CTRL_STATE_IDLE;
    c->fault = SC_CTRL_FAULT_NONE;
    c->fault_status = SC_OK;
}

CTRL_STAGE CTRL_COLD void ctrl_state_enter(sc_ctrl *c, const ctrl_sense *s)
{
    unsigned k;
    if (c->state == SC_CTRL_STATE_APPROACH || c->state == SC_CTRL_STATE_CONTACT) {
        sc_v3_copy(s->tool_point, c->start_point_base);
        c->diag.travel_m = CM_ZERO;
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            c->slot_flags[k] = (k < c->n_slots) ? (uint8_t)SC_CTRL_SLOT_EXPECTED : (uint8_t)0;
            c->below[k] = 0;
            c->above[k] = 0;
            c->lambda_prev_n[k] = CM_ZERO;
            c->lambda_rate_nps[k] = CM_ZERO;
            c->lambda_f_n[k] = CM_ZERO;
            c->lambda_raw_prev_n[k] = CM_ZERO;
            c->stiff_sxy[k] = CM_ZERO;
            c->stiff_sxx[k] = CM_ZERO;
            ctrl_reset_stiffness(c, k);
            sc_v3_copy(c->normal0_base[k], c->normal_base[k]);
            sc_v3_copy(c->normal0_base[k], c->diag.normal_base[k]);
        }
        c->seam_ref_valid = 0;
        c->ramping = 0u;
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            c->force_ref_n[k] = c->force_sp_n[k];
        }
        ctrl_program_reset(c);
        c->approach_stalled = 0;
        c->approach_r_rad_per_m = CM_ZERO;
        ctrl_clear_model_diag(c); /* the contact points of slots the task does not have */
    } else if (c->state == SC_CTRL_STATE_RETRACT) {
        sc_real d[3] = {CM_ZERO, CM_ZERO, CM_ZERO};
        unsigned n = 0;
        for (k = 0; k < c->n_slots; ++k) {
            if (c->slot_flags[k] & (SC_CTRL_SLOT_MADE | SC_CTRL_SLOT_LOST)) {
                sc_v3_axpy(d, CM_ONE, c->normal_base[k], d);
                ++n;
            }
        }
        if (n == 0u || !(cm_normalise3(d) > (sc_real)0.1)) {
            d[0] = -c->approach_dir_base[0];
            d[1] = -c->approach_dir_base[1];
            d[2] = -c->approach_dir_base[2];
        }
        sc_v3_copy(d, c->retract_dir_base);
        sc_v3_copy(s->tool_point, c->retract_point_base);
        if (!(sc_v3_norm(d) > (sc_real)0.5) || !(c->params.retract_distance_m > CM_ZERO)) {
            ctrl_fire(c, CTRL_EV_RETRACTED, SC_CTRL_FAULT_NONE, SC_OK); /* nowhere to retract to */
        }
    }
    c->enter_pending = 0;
}

/* one cause per fault code, NONE .. CONDITION */
typedef char ctrl_fault_cause_per_fault[(sizeof fault_cause == SC_CTRL_FAULT_CONDITION + 1u) ? 1 : -1];
