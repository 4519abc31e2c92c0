/*
 * Supervision of the measured state in the active states (joint limits,
 * drive and sensor status, joint and tool speeds, the arm following its
 * command) and of the contact force.
 */
#include "ctrl_internal.h"
#include "seamctl/screw.h"

CTRL_STAGE int ctrl_supervise(sc_ctrl *c, const ctrl_sense *s, sc_real speed_lim_mps)
{
    unsigned i;
    sc_real v_tp[6], jcap = c->params.joint_speed_max_radps * c->params.speed_fault_factor;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real q = c->js.q_rad[i];
        if (!(q >= c->arm.q_min_rad[i] + c->params.joint_margin_rad) ||
            !(q <= c->arm.q_max_rad[i] - c->params.joint_margin_rad)) {
            ctrl_fault(c, SC_CTRL_FAULT_JOINT_LIMIT, SC_ERR_RANGE);
            return 0;
        }
    }
    if ((c->js.drive_status & SC_DRIVE_AT_JOINT_LIMIT) != 0u) {
        ctrl_fault(c, SC_CTRL_FAULT_JOINT_LIMIT, SC_ERR_RANGE);
        return 0;
    }
    if ((c->ft.sensor_status & (SC_SENSOR_FAULT | SC_SENSOR_SATURATED)) != 0u) {
        ctrl_fault(c, SC_CTRL_FAULT_SENSOR_FAULT, SC_ERR_RANGE);
        return 0;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        if (!(CM_FABS(c->js.qd_radps[i]) <= jcap)) {
            ctrl_fault(c, SC_CTRL_FAULT_SPEED_LIMIT, SC_ERR_RANGE);
            return 0;
        }
    }
    /* the arm must follow: drives stopped by their watchdog, or a joint
     * velocity far from the previous command for too long */
    if (ctrl_moving(c->state)) {
        int off = 0;
        if ((c->js.drive_status & SC_DRIVE_WATCHDOG_STOP) != 0u) {
            ctrl_fault(c, SC_CTRL_FAULT_TRACKING, SC_ERR_RANGE);
            return 0;
        }
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            if (!(CM_FABS(c->js.qd_radps[i] - c->diag.qd_cmd[i]) <= c->params.tracking_error_max_radps)) {
                off = 1;
            }
        }
        c->tracking_count = off ? c->tracking_count + 1u : 0u;
        if (c->params.tracking_cycles > 0u && c->tracking_count > c->params.tracking_cycles) {
            ctrl_fault(c, SC_CTRL_FAULT_TRACKING, SC_ERR_RANGE);
            return 0;
        }
    } else {
        c->tracking_count = 0u;
    }
    sc_twist_at_point(s->twist_meas, s->tool_point, v_tp);
    if (!(sc_v3_norm(v_tp + 3) <= c->params.speed_fault_factor * speed_lim_mps) ||
        !(sc_v3_norm(v_tp) <= c->params.speed_fault_factor * c->params.rate_max_radps)) {
        ctrl_fault(c, SC_CTRL_FAULT_SPEED_LIMIT, SC_ERR_RANGE);
        return 0;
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
        ctrl_fault(c, SC_CTRL_FAULT_FORCE_LIMIT, SC_ERR_RANGE);
        return 0;
    }
    return 1;
}
