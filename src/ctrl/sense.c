/*
 * Sensing: the kinematics of the joint state (flange, sensor, tool point,
 * vertex centres, Jacobian, measured twist) and the compensated wrench of
 * the environment on the tool; the tare of the sensor bias at ARM, and its
 * tracking while the tool is free.
 */
#include "ctrl_internal.h"
#include "seamctl/screw.h"

CTRL_STAGE sc_status ctrl_sense_read(sc_ctrl *c, ctrl_sense *s)
{
    sc_real com_base[3], rel[3], f_base[3], com_s[3];
    sc_real w_s[6];
    sc_status st;
    unsigned i, k;
    s->jac = &c->work_jac;
    st = sc_kin_prepared_fk_jacobian(&c->kin, c->js.q_rad, &s->flange, &c->work_jac);
    if (st != SC_OK) {
        return st;
    }
    sc_frame_compose(&s->flange, &c->tool.sensor_flange, &s->sensor);
    sc_frame_point(&s->flange, c->tool_point_flange, s->tool_point);
    for (k = 0; k < c->n_slots; ++k) {
        sc_frame_point(&s->flange, c->tool.vertex_flange[c->slot_vertex[k]], s->vertex[k]);
    }
    cm_zero(s->twist_meas, 6u);
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        for (k = 0; k < 6u; ++k) {
            s->twist_meas[k] += c->work_jac.col[i][k] * c->js.qd_radps[i];
        }
    }
    /* gravity on the tool, in the sensor frame, about the sensor origin */
    f_base[0] = CM_ZERO;
    f_base[1] = CM_ZERO;
    f_base[2] = -c->tool.mass_kg * c->params.gravity_mps2;
    sc_frame_point(&s->flange, c->tool.com_flange, com_base);
    sc_v3_sub(com_base, s->sensor.origin, rel);
    sc_frame_rot_t(&s->sensor, rel, com_s);
    sc_frame_rot_t(&s->sensor, f_base, s->gravity_sensor);
    sc_v3_cross(com_s, s->gravity_sensor, s->gravity_sensor + 3);
    for (k = 0; k < 6u; ++k) {
        s->reading[k] = (sc_real)c->params.ft_sign * c->ft.wrench_sensor[k];
        w_s[k] = s->reading[k] - c->bias_sensor[k] - s->gravity_sensor[k];
    }
    sc_wrench_to_parent(&s->sensor, w_s, s->wrench_env);
    s->metric.length_m = c->params.metric_length_m;
    sc_v3_copy(s->tool_point, s->metric.origin);
    if (!cm_finite(s->wrench_env, 6u) || !cm_finite(s->twist_meas, 6u) || !cm_finite(s->tool_point, 3u)) {
        return SC_ERR_NONFINITE_RESULT;
    }
    return SC_OK;
}

CTRL_STAGE int ctrl_tare(sc_ctrl *c, ctrl_sense *s)
{
    int still = 1;
    unsigned i;
    sc_status st;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        if (!(CM_FABS(c->js.qd_radps[i]) < c->params.tare_speed_max_radps)) {
            still = 0;
        }
    }
    if ((c->ft.sensor_status & (SC_SENSOR_FAULT | SC_SENSOR_SATURATED)) != 0u) {
        ctrl_fault(c, SC_CTRL_FAULT_SENSOR_FAULT, SC_ERR_RANGE);
        return 0;
    }
    if (!still) {
        c->tare_count = 0;
        cm_zero(c->tare_sum_sensor, 6u);
        return 1;
    }
    for (i = 0; i < 6u; ++i) {
        c->tare_sum_sensor[i] += s->reading[i] - s->gravity_sensor[i];
    }
    if (++c->tare_count < c->params.tare_cycles) {
        return 1;
    }
    for (i = 0; i < 6u; ++i) {
        c->bias_sensor[i] = c->tare_sum_sensor[i] / (sc_real)c->tare_count;
        c->diag.bias_sensor[i] = c->bias_sensor[i]; /* here, not in every cycle's ctrl_fill_diag */
    }
    ctrl_fire(c, CTRL_EV_TARED, SC_CTRL_FAULT_NONE, SC_OK);
    st = ctrl_sense_read(c, s); /* with the new bias */
    if (st != SC_OK) {
        ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
        return 0;
    }
    return 1;
}

CTRL_STAGE CTRL_COLD void ctrl_bias_track(sc_ctrl *c, const ctrl_sense *s)
{
    const sc_real tau = c->params.bias_track_tau_s, off = c->params.contact_off_n;
    sc_real a;
    unsigned k;
    /* |F| of the wrench in the base frame is |F_s|: a force that may be a
     * contact's is never taken for bias */
    if (!(tau > CM_ZERO) || !(sc_v3_dot(s->wrench_env, s->wrench_env) < off * off)) {
        return;
    }
    for (k = 0; k < c->n_slots; ++k) {
        if ((c->slot_flags[k] & SC_CTRL_SLOT_MADE) != 0u) {
            return;
        }
    }
    a = c->period_s / tau;
    a = a < CM_ONE ? a : CM_ONE;
    for (k = 0; k < 6u; ++k) {
        c->bias_sensor[k] += a * (s->reading[k] - c->bias_sensor[k] - s->gravity_sensor[k]);
        c->diag.bias_sensor[k] = c->bias_sensor[k];
    }
}

CTRL_STAGE void ctrl_build_contacts(const sc_ctrl *c, const ctrl_sense *s, sc_contact out[SC_CTRL_SLOTS])
{
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        sc_v3_copy(c->normal_base[k], out[k].normal);
        sc_v3_axpy(s->vertex[k], -c->tool.vertex_radius_m, c->normal_base[k], out[k].point);
    }
}
