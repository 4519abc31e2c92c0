/*
 * Reports: the diagnostics of the step (sc_ctrl_diagnostics()) and the
 * CTRL_STATUS / CTRL_MODEL pipeline, a fixed share of the encoding on every
 * cycle (docs/controller.md, "Report schedule"). Values are clamped to the
 * DBC's ranges (seamctl/protocol_wire.h) before they are encoded.
 */
#include <string.h>
#include "ctrl_internal.h"

/* x clamped to [-hi, hi] (NaN -> 0) */
static sc_real clampw(sc_real x, sc_real hi)
{
    return cm_clamp(x, -hi, hi);
}

/* Six zeros written as six stores: a loop of six (or the memset call the
 * compiler makes of it) costs about twice the instructions in the cycle. */
static inline void zero6(sc_real a[6])
{
    a[0] = CM_ZERO;
    a[1] = CM_ZERO;
    a[2] = CM_ZERO;
    a[3] = CM_ZERO;
    a[4] = CM_ZERO;
    a[5] = CM_ZERO;
}

CTRL_STAGE void ctrl_clear_model_diag(sc_ctrl *c)
{
    unsigned k;
    c->diag.sigma_rad = CM_ZERO;
    c->diag.d1_m = CM_ZERO;
    c->diag.d2_m = CM_ZERO;
    c->diag.basis_n = 0u;
    c->diag.model_status = SC_OK;
    zero6(c->diag.rate);
    zero6(c->diag.twist_cmd_base);
    zero6(c->diag.twist_motion_base);
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        c->diag.contact_base[k][0] = CM_ZERO;
        c->diag.contact_base[k][1] = CM_ZERO;
        c->diag.contact_base[k][2] = CM_ZERO;
    }
}

CTRL_STAGE void ctrl_fill_diag(sc_ctrl *c)
{
    sc_ctrl_diag *d = &c->diag;
    unsigned k, contacts = 0, model = 0;
    d->state = c->state;
    d->fault = c->fault;
    d->fault_status = c->fault_status;
    d->n_slots = (uint8_t)c->n_slots;
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        const unsigned fl = (k < c->n_slots) ? c->slot_flags[k] : 0u;
        d->slot_flags[k] = (uint8_t)fl;
        if (fl & SC_CTRL_SLOT_MADE) {
            contacts |= 1u << k;
            model += (fl & SC_CTRL_SLOT_RELEASED) == 0u; /* a released slot is not in the model */
        }
    }
    d->contacts = (uint8_t)contacts;
    d->model = (uint8_t)model;
    d->cycle = c->cycle;
    /* bias_sensor, slot_vertex, force_setpoint_n, normal_base and the error
     * totals are written where they change */
}
static uint16_t sat16(uint32_t x)
{
    return (x > 65535u) ? (uint16_t)65535u : (uint16_t)x;
}

/* The snapshot of CTRL_STATUS: the values of this step, clamped to the wire. */
static void status_snapshot(sc_ctrl *c, sc_proto_ctrl_status *m)
{
    sc_ctrl_diag *d = &c->diag;
    const uint64_t rx = (uint64_t)c->diag.crc_errors + c->diag.counter_errors + c->diag.range_errors;
    unsigned k;
    memset(m, 0, sizeof *m);
    d->reject_window = (c->reject_n > 0u) ? (uint8_t)ctrl_reject_window(c) : (uint8_t)0;
    m->state = c->state;
    m->model = d->model;
    m->fault = c->fault;
    m->contacts = d->contacts;
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        m->force_n[k] = clampw(d->force_n[k], (sc_real)SC_PROTO_CTRL_STATUS_F_SAFE_MAX);
    }
    m->residual_n = cm_clamp(d->residual_n, CM_ZERO, (sc_real)SC_PROTO_CTRL_STATUS_RESIDUAL_SAFE_MAX);
    m->cycle = c->cycle;
    m->rx_errors = sat16(rx > UINT32_MAX ? UINT32_MAX : (uint32_t)rx);
    m->stale = sat16(c->diag.stale_total);
    m->late = sat16(c->diag.late_total);
    m->exec_us = cm_clamp((sc_real)c->diag.exec_ns * (sc_real)1e-3, CM_ZERO, (sc_real)SC_PROTO_CTRL_STATUS_EXEC_US_SAFE_MAX);
    m->travel_m = cm_clamp(d->travel_m, CM_ZERO, (sc_real)SC_PROTO_CTRL_STATUS_TRAVEL_SAFE_MAX);
    m->rx_dropped = sat16(c->diag.rx_dropped);
    m->rejects = sat16(d->rejects);
    m->reject_id = (uint16_t)((d->reject_id <= 2047u) ? d->reject_id : 2047u);
    m->reject_reason = d->reject_reason;
    m->reject_window = d->reject_window;
    m->reset_refused = d->reset_refused;
    m->segment = d->segment;
    m->segment_event = d->segment_event;
    m->epoch = c->sec_rx.epoch;
    m->task_fv = 0u;
    for (k = 0; k < SC_SECOC_MSGS; ++k) {
        m->task_fv = (c->sec_rx.last_fv[k] > m->task_fv) ? c->sec_rx.last_fv[k] : m->task_fv;
    }
}

/* The snapshot of CTRL_MODEL. */
static void model_snapshot(const sc_ctrl *c, sc_proto_ctrl_model *m)
{
    const sc_ctrl_diag *d = &c->diag;
    unsigned k, i;
    memset(m, 0, sizeof *m);
    m->sigma_rad = cm_clamp(d->sigma_rad, CM_ZERO, (sc_real)SC_PROTO_CTRL_MODEL_SIGMA_SAFE_MAX);
    m->d1_m = clampw(d->d1_m, (sc_real)SC_PROTO_CTRL_MODEL_D_SAFE_MAX);
    m->d2_m = clampw(d->d2_m, (sc_real)SC_PROTO_CTRL_MODEL_D_SAFE_MAX);
    for (k = 0; k < 6u; ++k) {
        m->rate[k] = (k < d->basis_n) ? clampw(d->rate[k], (sc_real)SC_PROTO_CTRL_MODEL_QD_SAFE_MAX) : CM_ZERO;
    }
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        for (i = 0; i < 3u; ++i) {
            m->normal_base[k][i] = clampw(d->normal_base[k][i], (sc_real)SC_PROTO_CTRL_MODEL_N_SAFE_MAX);
        }
        m->force_setpoint_n[k] = clampw(d->force_setpoint_n[k], (sc_real)SC_PROTO_CTRL_MODEL_FSP_SAFE_MAX);
    }
    m->model_status = (uint8_t)d->model_status; /* sc_status < SC_STATUS_COUNT < 256 */
    m->program_error = d->program_error;
    m->program_error_segment = d->program_error_segment;
}

/* The last step of a report in the pipeline: the CRC, then the frame goes
 * into the step's output and its alive counter advances (if every stage
 * succeeded). The pipeline is empty afterwards. Returns 1 if it was sent. */
static int send_report(sc_ctrl_out *out, int *live, sc_can_frame *frame, sc_e2e_tx *tx)
{
    int sent = 0;
    if (*live && sc_e2e_seal(frame) == SC_OK) {
        out->frame[out->n_frames] = *frame;
        ++out->n_frames;
        (void)sc_e2e_tx_next(tx);
        sent = 1;
    }
    *live = 0;
    return sent;
}

/* The status pipeline's next step (sc_ctrl.rep_status_next): 0 nothing in
 * flight, 1 .. SC_PROTO_CTRL_STATUS_STAGES stage k - 1 due, then the seal. */
#define STATUS_SEAL_DUE (SC_PROTO_CTRL_STATUS_STAGES + 1u)

/* Takes the CTRL_STATUS snapshot of this step and (re)starts its pipeline:
 * whatever was in flight is older and is dropped (the latest state wins). */
static void status_start(sc_ctrl *c)
{
    status_snapshot(c, &c->rep_status);
    c->rep_status_next = 1u;
    c->reported_once = 1;
    c->reported_state = c->state;
    c->reported_fault = c->fault;
}

/* Runs the status pipeline's step that is due (a stage, or the seal and the
 * send); nothing if it is empty. A stage that fails (cannot happen for the
 * clamped values) drops the frame and clears reported_once, so the next step
 * takes a new snapshot: a state or fault change is never lost. */
static void status_advance(sc_ctrl *c, sc_ctrl_out *out)
{
    const unsigned next = c->rep_status_next;
    if (next == 0u) {
        return;
    }
    if (next < STATUS_SEAL_DUE) {
        if (sc_proto_encode_ctrl_status_stage(&c->rep_status, c->tx_status.next, next - 1u, &c->rep_status_work,
                                              &c->rep_status_frame) == SC_OK) {
            c->rep_status_next = next + 1u;
        } else {
            c->rep_status_next = 0u;
            c->reported_once = 0;
        }
        return;
    }
    {
        int live = 1;
        if (!send_report(out, &live, &c->rep_status_frame, &c->tx_status)) {
            c->reported_once = 0; /* the seal failed (cannot happen): report again */
        }
    }
    c->rep_status_next = 0u;
}

/* The CTRL_MODEL pipeline's next step (sc_ctrl.rep_model_next): 0 nothing
 * in flight, 1 the snapshot and stage 0 due, 2 .. SC_PROTO_CTRL_MODEL_STAGES
 * stage k - 1 due, then the seal. */
#define MODEL_SEAL_DUE (SC_PROTO_CTRL_MODEL_STAGES + 1u)

/* Runs the model pipeline's step that is due; nothing if it is empty. A
 * stage that fails (cannot happen for the clamped values) drops the frame of
 * that period (the remaining steps run, nothing is sent). */
static void model_advance(sc_ctrl *c, sc_ctrl_out *out)
{
    const unsigned next = c->rep_model_next;
    if (next == 0u) {
        return;
    }
    if (next < MODEL_SEAL_DUE) {
        if (next == 1u) {
            model_snapshot(c, &c->rep_model);
            c->rep_model_live = 1;
        }
        c->rep_model_live = c->rep_model_live &&
                            sc_proto_encode_ctrl_model_stage(&c->rep_model, c->tx_model.next, next - 1u,
                                                             &c->rep_model_work, &c->rep_model_frame) == SC_OK;
        c->rep_model_next = next + 1u;
        return;
    }
    (void)send_report(out, &c->rep_model_live, &c->rep_model_frame, &c->tx_model);
    c->rep_model_next = 0u;
}

/* run_reports' table is written for ten phases */
typedef char sc_report_cycles_is_10[(SC_CTRL_REPORT_CYCLES == 10u && SC_PROTO_CTRL_STATUS_STAGES == 2u &&
                                     SC_PROTO_CTRL_MODEL_STAGES == 6u && SC_CTRL_EVENT_REPORT_CYCLES == 2u) ? 1 : -1];

/* The report work of one step, by its phase p in the report period
 * (docs/controller.md, "Report schedule"). A step runs at most one step of
 * one pipeline (a snapshot with a stage, a stage, or a seal):
 *   p 0: CTRL_STATUS snapshot, stage 0    p 3: CTRL_MODEL snapshot, stage 0
 *   p 1: CTRL_STATUS stage 1              p 4..8: CTRL_MODEL stages 1..5
 *   p 2: CTRL_STATUS CRC; send            p 9: CTRL_MODEL CRC; send
 * A state or fault change (or the first step; or, with sensor_auth, any step
 * with the status pipeline free until the first authentic sensor frame)
 * takes the CTRL_STATUS snapshot
 * on its step, runs its stage 0 at once and restarts the status pipeline
 * (dropping an older snapshot in flight: the latest state wins); stage 1 and
 * the seal run on the next two steps, so the frame goes out
 * SC_CTRL_EVENT_REPORT_CYCLES steps later. The status pipeline has the lane:
 * while it runs, the CTRL_MODEL pipeline waits (its snapshot, when due, is
 * taken on its first free step), and catches up on p 0..2 of the next period,
 * where the periodic CTRL_STATUS is then skipped (the event's frame, at most
 * ten steps older, stands for it). One change per period delays a CTRL_MODEL
 * frame by at most three steps and loses none; a CTRL_MODEL still in flight
 * at p 3 (changes in quick succession) is that period's model: it goes on,
 * no new snapshot is taken. At phase 0 a status pipeline still in flight (a
 * change on phase 8 or 9) is that period's status: it goes on, no snapshot is
 * taken. The alive counters are packed at stage 0 and advanced when a frame
 * is sent, and there is one pipeline of each, so the counters stay
 * consecutive. */
CTRL_STAGE void ctrl_run_reports(sc_ctrl *c, sc_ctrl_out *out, uint32_t phase)
{
    /* a sensor link waiting for its first authentic frame wants the epoch announced at once and again */
    const int changed = !c->reported_once || c->reported_state != c->state || c->reported_fault != c->fault ||
                        (c->params.sensor_auth && !c->sensor_link_up && c->rep_status_next == 0u);
    int status_busy = 1;
    if (changed || (phase == 0u && c->rep_status_next == 0u && c->rep_model_next == 0u)) {
        status_start(c);
        status_advance(c, out); /* stage 0 */
    } else if (c->rep_status_next != 0u) {
        status_advance(c, out);
    } else {
        status_busy = 0;
    }
    if (phase == 3u && c->rep_model_next == 0u) {
        c->rep_model_next = 1u; /* the period's snapshot is due */
    }
    if (!status_busy) {
        model_advance(c, out);
    }
}
