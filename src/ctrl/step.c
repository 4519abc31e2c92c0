/*
 * sc_ctrl_step(): one control cycle, the stages in their order
 * (docs/controller.md, "One cycle"). Each stage lives in its own file
 * (ctrl_internal.h lists them); this file only sequences them.
 */
#include "ctrl_internal.h"

/* The twist of RETRACT: straight back along the retract direction, until
 * retract_distance_m is covered (then IDLE). */
static void retract_twist(sc_ctrl *c, const ctrl_sense *s, sc_real speed_lim_mps, sc_real twist[6])
{
    sc_real d[3];
    unsigned k;
    sc_v3_sub(s->tool_point, c->retract_point_base, d);
    if (sc_v3_dot(d, c->retract_dir_base) >= c->params.retract_distance_m) {
        ctrl_fire(c, CTRL_EV_RETRACTED, SC_CTRL_FAULT_NONE, SC_OK);
    } else {
        const sc_real sp = cm_min(c->params.retract_speed_mps, speed_lim_mps);
        for (k = 0; k < 3u; ++k) {
            twist[3u + k] = sp * c->retract_dir_base[k];
        }
        cm_copy6(twist, c->diag.twist_motion_base);
    }
}

/* The task heartbeat while APPROACH / CONTACT (task_timeout_ms), once the
 * stream has been silent for more than half the timeout (the caller's
 * test): the twist is scaled by a factor falling linearly from 1 to 0 over
 * the second half; at the timeout TASK_TIMEOUT fires (hold: the fault;
 * retract: RETRACT, then the fault). */
static CTRL_COLD void task_ramp(sc_ctrl *c, sc_real twist[6])
{
    const uint32_t n = c->task_timeout_cycles, half = n / 2u, silent = c->cycle - c->task_seen_cycle;
    sc_real scale = CM_ZERO;
    unsigned i;
    if (n == 0u || (c->state != SC_CTRL_STATE_APPROACH && c->state != SC_CTRL_STATE_CONTACT)) {
        return;
    }
    if (silent >= n) {
        ctrl_fire(c, CTRL_EV_TASK_TIMEOUT, SC_CTRL_FAULT_NONE, SC_OK);
    } else {
        scale = (sc_real)(n - silent) / (sc_real)(n - half);
    }
    for (i = 0; i < 6u; ++i) {
        twist[i] *= scale;
    }
}

/* Stages 2..7 on a fresh joint state: sense, tare, supervise, contacts,
 * twist, command. A stage that raises a fault ends the cycle. In FAULT the
 * same stages only sense and record the supervised conditions
 * (sc_ctrl::causes, what a RESET waits for): nothing is raised, nothing
 * moves. One call site per stage keeps them inlined. */
static void run_cycle(sc_ctrl *c)
{
    ctrl_sense s;
    sc_real lambda[SC_CTRL_SLOTS] = {CM_ZERO, CM_ZERO, CM_ZERO};
    sc_real twist[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    sc_real residual = CM_ZERO, speed_lim;
    sc_status st;
    const int armed_task = (c->state != SC_CTRL_STATE_IDLE || c->taring) && c->state != SC_CTRL_STATE_FAULT;

    if (c->state == SC_CTRL_STATE_APPROACH || c->state == SC_CTRL_STATE_CONTACT) {
        /* a cycle of these states either faults (ctrl_fault clears the
         * model diagnostics) or writes basis, rates, twists and the slots'
         * contact points itself; the seam values exist for some models only */
        c->diag.sigma_rad = CM_ZERO;
        c->diag.d1_m = CM_ZERO;
        c->diag.d2_m = CM_ZERO;
    } else {
        ctrl_clear_model_diag(c);
    }
    st = ctrl_sense_read(c, &s);
    if (st != SC_OK) {
        c->causes = 1u << SC_CTRL_FAULT_GEOMETRY;
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        ctrl_hold_clear(c);
        return;
    }
    speed_lim = armed_task ? c->speed_max_mps : c->params.speed_max_mps;
    if (!(speed_lim > CM_ZERO)) {
        speed_lim = c->params.speed_max_mps;
    }
    if (c->taring && c->state == SC_CTRL_STATE_IDLE && !ctrl_tare(c, &s)) {
        return;
    }
    sc_v3_copy(s.tool_point, c->diag.tool_point_base);
    cm_copy6(s.twist_meas, c->diag.twist_meas_base);
    cm_copy6(s.wrench_env, c->diag.wrench_env_base);

    if (!ctrl_supervise(c, &s, speed_lim)) {
        return;
    }
    if (c->enter_pending) {
        ctrl_state_enter(c, &s);
    }
    if (!ctrl_identify(c, &s, lambda, &residual)) {
        return;
    }
    if (c->state != SC_CTRL_STATE_IDLE && !ctrl_force_limit(c, &s, lambda)) {
        return;
    }
    switch (c->state) {
    case SC_CTRL_STATE_APPROACH:
    case SC_CTRL_STATE_CONTACT:
        if (!ctrl_contacts_update(c, &s, lambda)) {
            return;
        }
        if (c->params.bias_track_tau_s > CM_ZERO) {
            /* cold, out of line: only this branch is laid out as such */
            ctrl_bias_track(c, &s);
        }
        if (c->program_len != 0u && c->state == SC_CTRL_STATE_CONTACT && !ctrl_program_step(c, &s, lambda, residual)) {
            if (c->state != SC_CTRL_STATE_RETRACT) {
                return; /* the CONDITION fault */
            }
            /* the program's end, or its RETRACT: the entry runs at the
             * start of the next cycle, as for a TASK_CMD RETRACT; this one
             * commands no motion (the acceleration limit slows down) */
        } else if (!ctrl_contact_twist(c, &s, lambda, twist)) {
            return;
        }
        break;
    case SC_CTRL_STATE_RETRACT:
        retract_twist(c, &s, speed_lim, twist);
        break;
    case SC_CTRL_STATE_ARMED:
        ctrl_bias_track(c, &s);
        break;
    default:
        break;
    }
    if (c->cycle - c->task_seen_cycle > c->task_timeout_cycles / 2u) {
        task_ramp(c, twist);
    }
    if (ctrl_moving(c->state)) {
        (void)ctrl_command(c, &s, twist, speed_lim);
    } else {
        ctrl_hold_clear(c);
    }
}

sc_status sc_ctrl_step(sc_ctrl *c, sc_ctrl_out *out)
{
    int js_fresh;
    if (out != NULL) {
        /* every field the step fills is written whole below (frame[0] and
         * each report frame are encoded or copied as whole frames, cmd and
         * n_frames assigned): zeroing the ~300 bytes first cost 158
         * instructions of the two-point median on the Cortex-M4F
         * (docs/firmware.md) */
        out->n_frames = 0u;
    }
    if (c == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (!c->initialised) {
        return SC_ERR_BAD_PARAM;
    }
    ++c->cycle;
    /* 1. freshness */
    js_fresh = ctrl_take_fresh(c);
    /* 2..7. the control law, on a fresh joint state (else the last command is held) */
    if (c->js_seen && c->ft_seen && js_fresh) {
        run_cycle(c);
    }
    ctrl_fill_diag(c);
    /* 8. the command: checked, limited, finite */
    ctrl_joint_cmd(c, out);
    /* 9. the reports: a fixed share of their encoding on every cycle */
    ctrl_run_reports(c, out, (c->cycle - 1u) % SC_CTRL_REPORT_CYCLES);
    return SC_OK;
}
