/*
 * The command: joint velocities from the commanded twist (damped least
 * squares with one refinement step, the acceleration limit), then the
 * JOINT_CMD: checked against the caps, rounded to the wire's steps with
 * error feedback, encoded. The wire's limits are the DBC's
 * (SC_PROTO_JOINT_CMD_QD_*, seamctl/protocol_wire.h).
 */
#include <string.h>
#include "ctrl_internal.h"

#define QD_RES ((sc_real)SC_PROTO_JOINT_CMD_QD_RES)
#define QD_SAFE_MAX ((sc_real)SC_PROTO_JOINT_CMD_QD_SAFE_MAX)

/* Damped least squares of the commanded twist with one refinement step,
 * on one factorisation of the damped normal matrix (c->work_dls). Cost: one
 * sc_kin_dls_factor() and two sc_kin_dls_solve(). */
static sc_status run_dls(sc_ctrl *c, const ctrl_sense *s, const sc_real twist[6], sc_real speed_lim, sc_real qd[6])
{
    sc_ik_limits lim;
    const sc_real scale = c->dls_joint_scale;
    sc_real applied = CM_ONE, jscale = CM_ONE, cap, res[6], dq[6];
    sc_status st;
    unsigned i, k;
    lim.damping = c->params.dls_damping;
    lim.speed_max_m_s = speed_lim;
    lim.rate_max_rad_s = c->params.rate_max_radps;
    lim.joint_speed_scale = scale;
    st = sc_kin_dls_factor(s->jac, &s->metric, lim.damping, &c->work_dls);
    if (st == SC_OK) {
        st = sc_kin_dls_solve(&c->work_dls, c->kin.qd_max_rad_s, &lim, twist, qd, &applied);
    }
    if (st != SC_OK || !(c->params.dls_damping > CM_ZERO)) {
        return st;
    }
    /* One refinement step. The damping leaves the residual twist
     * lambda^2 (Js Js^T + lambda^2)^-1 t, i.e. lambda^2 / (sigma^2 + lambda^2)
     * of the target along each singular direction of the arm: far from a
     * singularity a small, steady error that integrates into a drift (a
     * rotation while sliding with roll, pitch and yaw held). Solving again
     * for what the first solution misses leaves only its square; near a
     * singularity the second solve is damped like the first. It reuses the
     * first solve's factorisation (same Jacobian, metric and damping). */
    for (k = 0; k < 6u; ++k) {
        res[k] = applied * twist[k];
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            res[k] -= s->jac->col[i][k] * qd[i];
        }
    }
    st = sc_kin_dls_solve(&c->work_dls, c->kin.qd_max_rad_s, &lim, res, dq, NULL);
    if (st != SC_OK) {
        return st;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        qd[i] += dq[i];
        cap = scale * c->kin.qd_max_rad_s[i]; /* the first solve's joint cap */
        if (CM_FABS(qd[i]) * jscale > cap) {
            jscale = cap / CM_FABS(qd[i]);
        }
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        qd[i] *= jscale;
    }
    return SC_OK;
}

CTRL_STAGE int ctrl_command(sc_ctrl *c, const ctrl_sense *s, const sc_real twist[6], sc_real speed_lim_mps)
{
    sc_real qd[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    sc_status st;
    if (!cm_finite(twist, 6u)) {
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_NONFINITE_RESULT);
        return 0;
    }
    st = run_dls(c, s, twist, speed_lim_mps, qd);
    if (st != SC_OK) {
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        return 0;
    }
    cm_copy6(twist, c->diag.twist_cmd_base);
    /* acceleration limit: move from the last command towards the new one
     * by the largest common fraction that keeps every joint within
     * joint_accel_max_radps2 (a blend of two commands keeps the
     * direction of both; the tool's inertial force stays small). Stops
     * (mode STOP) are never limited. */
    {
        const sc_real dmax = c->params.joint_accel_max_radps2 * c->period_s;
        sc_real frac = CM_ONE;
        unsigned i;
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            const sc_real dq = CM_FABS(qd[i] - c->qd_hold_radps[i]);
            if (dq * frac > dmax) {
                frac = dmax / dq;
            }
        }
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            qd[i] = c->qd_hold_radps[i] + frac * (qd[i] - c->qd_hold_radps[i]);
        }
    }
    cm_copy6(qd, c->qd_hold_radps);
    return 1;
}

/* A STOP command answering the last joint state. */
static void stop_cmd(const sc_ctrl *c, sc_proto_joint_cmd *cmd, int16_t qd_raw[6])
{
    memset(cmd, 0, sizeof *cmd);
    memset(qd_raw, 0, 6u * sizeof qd_raw[0]);
    cmd->step = c->js.step;
    cmd->mode = SC_JOINT_MODE_STOP;
}

CTRL_STAGE void ctrl_joint_cmd(sc_ctrl *c, sc_ctrl_out *out)
{
    int moving = ctrl_moving(c->state);
    sc_proto_joint_cmd cmd;
    int16_t qd_raw[6] = {0, 0, 0, 0, 0, 0};
    unsigned i;
    sc_status st;
    memset(&cmd, 0, sizeof cmd);
    cmd.step = c->js.step;
    cmd.mode = moving ? (uint8_t)SC_JOINT_MODE_VELOCITY : (uint8_t)SC_JOINT_MODE_STOP;
    if (!moving) {
        cm_zero(c->qd_residual_radps, 6u);
    } else {
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            const sc_real cap = cm_min(c->params.joint_speed_max_radps, c->arm.qd_max_rad_s[i]);
            const sc_real q = c->qd_hold_radps[i];
            if (!isfinite(q) || !(CM_FABS(q) <= cap * (sc_real)1.000001)) {
                ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_NONFINITE_RESULT);
                moving = 0;
                break;
            }
            {
                /* the wire carries QD_RES steps: round with error feedback,
                 * so the mean command is exact (a small force error would
                 * otherwise sit in the rounding dead band). In wire steps:
                 * |r| <= lim_steps, an integer below the DBC's maximum, so
                 * the raw value is exact and the encoder needs no scaling */
                const sc_real lim_steps = CM_FLOOR(cm_min(cap, QD_SAFE_MAX) / QD_RES);
                const sc_real want = q + c->qd_residual_radps[i];
                const sc_real r = cm_clamp(CM_ROUND(want / QD_RES), -lim_steps, lim_steps);
                const sc_real qw = r * QD_RES;
                c->qd_residual_radps[i] = cm_clamp(want - qw, -QD_RES, QD_RES);
                cmd.qd_radps[i] = qw;
                qd_raw[i] = (int16_t)r;
            }
        }
        if (!moving) {
            ctrl_fill_diag(c);
            stop_cmd(c, &cmd, qd_raw);
        }
    }
    /* the values are on the wire's grid already (cmd.qd_radps[i] = qd_raw[i]
     * steps): the same frame as sc_proto_encode_joint_cmd(&cmd), unscaled */
    st = sc_proto_encode_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, &out->frame[0]);
    if (st != SC_OK) {
        /* cannot happen for clamped finite values: stop anyway */
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        ctrl_fill_diag(c);
        stop_cmd(c, &cmd, qd_raw);
        (void)sc_proto_encode_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, &out->frame[0]);
    }
    (void)sc_e2e_tx_next(&c->tx_cmd);
    /* authenticated for the drives' epoch; before DRIVE_STATUS announced it
     * (or without a drive key) the frame stays unsigned and the drives reject it */
    (void)sc_secoc_sign(&c->sec_tx, &out->frame[0]);
    out->n_frames = 1u;
    out->cmd = cmd;
    for (i = 0; i < 6u; ++i) {
        c->diag.qd_cmd[i] = cmd.qd_radps[i];
    }
    c->diag.mode = cmd.mode;
    c->diag.step = cmd.step;
}

sc_status sc_ctrl_stop_frame(sc_ctrl *c, sc_can_frame *frame)
{
    sc_proto_joint_cmd cmd;
    int16_t qd_raw[6];
    sc_status st;
    if (c == NULL || frame == NULL) {
        return SC_ERR_NULL_ARG;
    }
    stop_cmd(c, &cmd, qd_raw);
    st = sc_proto_encode_joint_cmd(&cmd, c->tx_cmd.next, frame);
    if (st == SC_OK) {
        (void)sc_e2e_tx_next(&c->tx_cmd);
        (void)sc_secoc_sign(&c->sec_tx, frame);
    }
    return st;
}
