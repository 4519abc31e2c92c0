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

/* One refinement step of the damped least squares qd of `twist`. The
 * damping leaves the residual twist lambda^2 (Js Js^T + lambda^2)^-1 t,
 * i.e. lambda^2 / (sigma^2 + lambda^2) of the target along each singular
 * direction of the arm: far from a singularity a small, steady error that
 * integrates into a drift (a rotation while sliding with roll, pitch and
 * yaw held). Solving again for what `from` misses leaves only its square
 * (qd = from + that; from may be qd);
 * near a singularity the second solve is damped like the first. It
 * reuses the cycle's factorisation (same Jacobian, metric and damping).
 * step_max: the largest joint step from the last command (for the
 * acceleration limit). Cost: one sc_kin_dls_solve(), 36 multiply-adds. */
static sc_status dls_refine(sc_ctrl *c, const ctrl_sense *s, const sc_ik_limits *lim, const sc_real twist[6],
                            const sc_real *from, sc_real qd[6], sc_real *step_max)
{
    sc_real jscale = CM_ONE, res[6], dq[6], step = CM_ZERO;
    sc_status st;
    unsigned i, k;
    for (k = 0; k < 6u; ++k) {
        res[k] = twist[k];
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            res[k] -= s->jac->col[i][k] * from[i];
        }
    }
    st = sc_kin_dls_solve(&c->work_dls, c->kin.qd_max_rad_s, lim, res, dq, NULL);
    if (st != SC_OK) {
        return st;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real cap = c->qd_cap_radps[i]; /* the first solve's joint cap */
        qd[i] = from[i] + dq[i];
        if (CM_FABS(qd[i]) > cap) {
            jscale = cm_min(jscale, cap / CM_FABS(qd[i]));
        }
        step = cm_max(step, CM_FABS(qd[i] - c->qd_hold_radps[i]));
    }
    if (jscale < CM_ONE) {
        step = CM_ZERO;
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            qd[i] *= jscale;
            step = cm_max(step, CM_FABS(qd[i] - c->qd_hold_radps[i]));
        }
    }
    *step_max = step;
    return SC_OK;
}

/* The largest common fraction of the step from the last command to qd
 * that keeps every joint within dmax of it (1 when none is over): dmax
 * over the largest joint step. */
static sc_real accel_fraction(const sc_ctrl *c, sc_real dmax, const sc_real qd[6])
{
    sc_real dq = CM_ZERO;
    unsigned i;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        dq = cm_max(dq, CM_FABS(qd[i] - c->qd_hold_radps[i]));
    }
    return (dq > dmax) ? dmax / dq : CM_ONE;
}

static void blend(const sc_real from[6], sc_real frac, sc_real to[6])
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        to[i] = from[i] + frac * (to[i] - from[i]);
    }
}

CTRL_STAGE void ctrl_hold_clear(sc_ctrl *c)
{
    cm_zero(c->qd_hold_radps, 6u);
    cm_zero(c->twist_hold_base, 6u);
}

CTRL_STAGE int ctrl_command(sc_ctrl *c, const ctrl_sense *s, const sc_real twist[6], sc_real speed_lim_mps)
{
    sc_real qd[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO}, applied = CM_ONE, frac;
    const sc_real dmax = c->params.joint_accel_max_radps2 * c->period_s;
    sc_ik_limits lim;
    sc_status st;
    unsigned k;
    /* a non-finite twist: sc_kin_dls_solve() refuses it (NONFINITE_INPUT),
     * a GEOMETRY fault below */
    cm_copy6(twist, c->diag.twist_cmd_base);
    lim.damping = c->params.dls_damping;
    lim.speed_max_m_s = speed_lim_mps;
    lim.rate_max_rad_s = c->params.rate_max_radps;
    lim.joint_speed_scale = c->dls_joint_scale;
    st = sc_kin_dls_factor(s->jac, &s->metric, lim.damping, &c->work_dls);
    if (st == SC_OK) {
        st = sc_kin_dls_solve(&c->work_dls, c->kin.qd_max_rad_s, &lim, twist, qd, &applied);
    }
    if (st != SC_OK) {
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        return 0;
    }
    /* Acceleration limit (docs/controller.md, 4.5): every joint within
     * joint_accel_max_radps2 of the last command. The step towards the new
     * solution is cut to the largest common fraction that allows, and the
     * twist it stands for is blended alike from the last command's twist
     * (c->twist_hold_base, base frame); the refinement then solves for
     * the step from the last command to that blended twist on this
     * cycle's Jacobian (damped, a small step keeps a small error; with no
     * damping the joint velocities are blended alike). Blending joint
     * velocities alone would hold a twist that drifts as the arm turns:
     * during a fast rotation (Rot_i, the screws of the three-point slides,
     * a roll) the contacts would be pushed along their normals for as
     * long as the blend lasts. Stops (mode STOP) are never limited. */
    frac = accel_fraction(c, dmax, qd);
    if (!(frac < CM_ONE)) { /* the twist solved for (applied: the Cartesian limits' scale) */
        for (k = 0; k < 6u; ++k) {
            c->twist_hold_base[k] = applied * twist[k];
        }
    } else {
        for (k = 0; k < 6u; ++k) { /* ... blended */
            c->twist_hold_base[k] += frac * (applied * twist[k] - c->twist_hold_base[k]);
        }
        if (!(lim.damping > CM_ZERO)) {
            blend(c->qd_hold_radps, frac, qd);
        }
    }
    if (lim.damping > CM_ZERO) {
        /* from the solution, or where the limit binds, the step from the
         * last command */
        sc_real step = CM_ZERO;
        st = dls_refine(c, s, &lim, c->twist_hold_base, (frac < CM_ONE) ? c->qd_hold_radps : qd, qd, &step);
        if (step > dmax) { /* the refinement's own step, where it would pass the limit */
            blend(c->qd_hold_radps, dmax / step, qd);
        }
    }
    if (st != SC_OK) {
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        return 0;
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

/* A packed JOINT_CMD sent: the alive counter advanced, the frame
 * authenticated for the drives' epoch, which seals it (its CRC follows the
 * tag); before DRIVE_STATUS announced the epoch (or without a drive key) it
 * goes out unsigned, sealed here, and the drives reject it. */
static void joint_cmd_send(sc_ctrl *c, sc_can_frame *frame)
{
    (void)sc_e2e_tx_next(&c->tx_cmd);
    if (sc_secoc_sign(&c->sec_tx, frame) != SC_OK) {
        (void)sc_e2e_seal(frame);
    }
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
                const sc_real lim_steps = cm_floor_bounded(cm_min(cap, QD_SAFE_MAX) / QD_RES);
                const sc_real want = q + c->qd_residual_radps[i];
                /* |want| <= cap * 1.000001 + QD_RES (checked above, and the
                 * residual's clamp): far inside the int32 range the exact
                 * inline rounding needs */
                const sc_real r = cm_clamp(cm_round_bounded(want / QD_RES), -lim_steps, lim_steps);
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
    st = sc_proto_pack_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, &out->frame[0]);
    if (st != SC_OK) {
        /* cannot happen for clamped finite values: stop anyway */
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        ctrl_fill_diag(c);
        stop_cmd(c, &cmd, qd_raw);
        (void)sc_proto_pack_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, &out->frame[0]);
    }
    joint_cmd_send(c, &out->frame[0]);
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
    st = sc_proto_pack_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, frame);
    if (st == SC_OK) {
        joint_cmd_send(c, frame);
    }
    return st;
}
