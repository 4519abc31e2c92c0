/*
 * Supervision of the measured state in every state (joint limits, drive
 * and sensor status, joint and tool speeds, the arm following its command,
 * and no motion when none is commanded) and of the contact force. In FAULT
 * the same conditions are only recorded (sc_ctrl::causes): they decide
 * whether a RESET may clear the fault.
 */
#include "ctrl_internal.h"

#define BIT(f) (1u << SC_CTRL_FAULT_##f)

CTRL_STAGE uint32_t ctrl_limit_causes(sc_ctrl *c, const ctrl_sense *s, sc_real speed_lim_mps)
{
    unsigned i;
    uint32_t m = 0u;
    int off = 0;
    const int moving = ctrl_moving(c->state);
    /* the arm must follow the command; with none (IDLE, ARMED, FAULT) it must be still */
    static const sc_real none[SC_ARM_JOINTS] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    const sc_real tol = moving ? c->params.tracking_error_max_radps : c->params.tare_speed_max_radps;
    const sc_real *qd_ref = moving ? c->diag.qd_cmd : none;
    const sc_real f = c->params.speed_fault_factor, v_lim = f * speed_lim_mps, w_lim = f * c->params.rate_max_radps;
    sc_real v_tp[3], jcap = c->params.joint_speed_max_radps * f;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real q = c->js.q_rad[i];
        if (!(q >= c->arm.q_min_rad[i] + c->params.joint_margin_rad) ||
            !(q <= c->arm.q_max_rad[i] - c->params.joint_margin_rad)) {
            m |= BIT(JOINT_LIMIT);
        }
        if (!(CM_FABS(c->js.qd_radps[i]) <= jcap)) {
            m |= BIT(SPEED_LIMIT);
        }
        if (!(CM_FABS(c->js.qd_radps[i] - qd_ref[i]) <= tol)) {
            off = 1;
        }
    }
    if ((c->js.drive_status & SC_DRIVE_AT_JOINT_LIMIT) != 0u) {
        m |= BIT(JOINT_LIMIT);
    }
    if ((c->ft.sensor_status & (SC_SENSOR_FAULT | SC_SENSOR_SATURATED)) != 0u) {
        m |= BIT(SENSOR_FAULT);
    }
    if (c->state == SC_CTRL_STATE_FAULT) {
        c->tracking_count = 0u;
        if (off) {
            m |= BIT(TRACKING); /* not yet still after the stop */
        }
    } else {
        c->tracking_count = off ? c->tracking_count + 1u : 0u;
        if ((moving && (c->js.drive_status & SC_DRIVE_WATCHDOG_STOP) != 0u) ||
            (c->params.tracking_cycles > 0u && c->tracking_count > c->params.tracking_cycles)) {
            m |= BIT(TRACKING);
        }
    }
    /* the tool point's velocity v + w x p, and w; squared (NaN fails too) */
    sc_v3_cross(s->twist_meas, s->tool_point, v_tp);
    sc_v3_add(s->twist_meas + 3, v_tp, v_tp);
    if (!(sc_v3_dot(v_tp, v_tp) <= v_lim * v_lim) || !(sc_v3_dot(s->twist_meas, s->twist_meas) <= w_lim * w_lim)) {
        m |= BIT(SPEED_LIMIT);
    }
    return m;
}

CTRL_STAGE int ctrl_supervise(sc_ctrl *c, const ctrl_sense *s, sc_real speed_lim_mps)
{
    /* the first cause in this order is the fault */
    static const uint8_t order[] = {SC_CTRL_FAULT_JOINT_LIMIT, SC_CTRL_FAULT_SENSOR_FAULT, SC_CTRL_FAULT_SPEED_LIMIT,
                                    SC_CTRL_FAULT_TRACKING};
    const uint32_t m = ctrl_limit_causes(c, s, speed_lim_mps);
    unsigned i;
    c->causes = m;
    if (m == 0u || c->state == SC_CTRL_STATE_FAULT) {
        return 1; /* FAULT: recorded only, and the force is checked too */
    }
    for (i = 0; i < sizeof order; ++i) {
        if (((m >> order[i]) & 1u) != 0u) {
            ctrl_fault(c, order[i], SC_ERR_RANGE);
            return 0;
        }
    }
    return 1;
}

CTRL_STAGE int ctrl_force_limit(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda_n[SC_CTRL_SLOTS])
{
    const sc_real nf = (c->n_slots > 0u) ? (sc_real)c->n_slots : CM_ONE;
    int over = !(sc_v3_norm(s->wrench_env) <= c->force_max_n * nf);
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        over = over || !(lambda_n[k] <= c->force_max_n);
    }
    if (over) {
        c->causes |= BIT(FORCE_LIMIT);
        ctrl_fault(c, SC_CTRL_FAULT_FORCE_LIMIT, SC_ERR_RANGE);
        return 0;
    }
    return 1;
}
