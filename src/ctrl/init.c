/*
 * sc_ctrl_init() and the small entries: names, receive IDs, the tool
 * check, diagnostics, the execution-time report.
 */
#include <string.h>
#include "ctrl_internal.h"

#define WIRE_TRAVEL_MAX ((sc_real)6.5534)
#define WIRE_SIGMA_MAX ((sc_real)6.5534)
#define WIRE_DIST_MAX ((sc_real)0.32766)
#define WIRE_RATE_MAX ((sc_real)3.2766)
/* the gain cap of a massless tool: no inertia loop to keep stable */
#define GAIN_UNCAPPED ((sc_real)1e30)

static const char *const state_names[] = {"IDLE", "ARMED", "APPROACH", "CONTACT", "RETRACT", "FAULT"};
static const char *const fault_names[] = {"NONE",         "STATE_STALE", "FT_STALE",    "COUNTER",     "CRC",
                                          "FORCE_LIMIT",  "SPEED_LIMIT", "JOINT_LIMIT", "GEOMETRY",    "BUS_OFF",
                                          "TRAVEL_LIMIT", "CONTACT_LOST", "CONFIG",     "ABORTED",     "TRACKING",
                                          "SENSOR_FAULT", "COMMAND",     "TASK_TIMEOUT", "CONDITION"};

const char *sc_ctrl_state_name(unsigned state)
{
    return (state < sizeof state_names / sizeof state_names[0]) ? state_names[state] : "?";
}

const char *sc_ctrl_fault_name(unsigned fault)
{
    return (fault < sizeof fault_names / sizeof fault_names[0]) ? fault_names[fault] : "?";
}

unsigned sc_ctrl_rx_ids(uint32_t *ids, unsigned n)
{
    static const uint32_t rx[] = {SC_PROTO_JOINT_STATE_ID, SC_PROTO_JOINT_STATE_SEC_ID, SC_PROTO_FT_SENSOR_ID,
                                  SC_PROTO_FT_SENSOR_SEC_ID, SC_PROTO_DRIVE_STATUS_ID, SC_PROTO_TASK_CMD_ID,
                                  SC_PROTO_TASK_CONFIG_ID, SC_PROTO_TASK_NORMAL_ID,  SC_PROTO_TASK_FORCE_ID,
                                  SC_PROTO_TASK_MOTION_ID, SC_PROTO_TASK_SEGMENT_ID};
    const unsigned count = (unsigned)(sizeof rx / sizeof rx[0]);
    unsigned i;
    for (i = 0; ids != NULL && i < n && i < count; ++i) {
        ids[i] = rx[i];
    }
    return count;
}

CTRL_COLD sc_status sc_ctrl_tool_check(const sc_ctrl_tool *tool, const char **field)
{
    unsigned i, j, k;
    if (field != NULL) {
        *field = NULL;
    }
    if (tool == NULL) {
        return SC_ERR_NULL_ARG;
    }
    CTRL_REQUIRE(tool->n_vertices >= 1u && tool->n_vertices <= SC_CTRL_MAX_VERTICES, "vertices.count");
    for (i = 0; i < tool->n_vertices; ++i) {
        CTRL_REQUIRE(cm_finite(tool->vertex_flange[i], 3u) && sc_v3_norm(tool->vertex_flange[i]) <= (sc_real)2, "vertices.v");
    }
    CTRL_REQUIRE(cm_in_range(tool->vertex_radius_m, CM_ZERO, (sc_real)0.1), "vertices.radius_m");
    CTRL_REQUIRE(cm_in_range(tool->mass_kg, CM_ZERO, (sc_real)50), "tool.mass_kg");
    CTRL_REQUIRE(cm_finite(tool->com_flange, 3u) && sc_v3_norm(tool->com_flange) <= (sc_real)2, "tool.com_m");
    CTRL_REQUIRE(cm_finite(&tool->tcp_flange.rot[0][0], 9u) && cm_finite(tool->tcp_flange.origin, 3u) &&
                sc_v3_norm(tool->tcp_flange.origin) <= (sc_real)2,
            "tool.point_m");
    CTRL_REQUIRE(cm_finite(&tool->sensor_flange.rot[0][0], 9u) && cm_finite(tool->sensor_flange.origin, 3u) &&
                sc_v3_norm(tool->sensor_flange.origin) <= (sc_real)2,
            "sensor.origin_m");
    for (j = 0; j < 3u; ++j) {
        for (k = 0; k < 3u; ++k) {
            sc_real d = CM_ZERO;
            for (i = 0; i < 3u; ++i) {
                d += tool->sensor_flange.rot[i][j] * tool->sensor_flange.rot[i][k];
            }
            CTRL_REQUIRE(CM_FABS(d - ((j == k) ? CM_ONE : CM_ZERO)) <= (sc_real)1e-3, "sensor.rpy_deg");
        }
    }
    {
        /* right-handed */
        sc_real x[3], y[3], z[3], xy[3];
        for (i = 0; i < 3u; ++i) {
            x[i] = tool->sensor_flange.rot[i][0];
            y[i] = tool->sensor_flange.rot[i][1];
            z[i] = tool->sensor_flange.rot[i][2];
        }
        sc_v3_cross(x, y, xy);
        CTRL_REQUIRE(sc_v3_dot(xy, z) > (sc_real)0.99, "sensor.rpy_deg");
    }
    return SC_OK;
}

/* cos(x) for 0 <= x <= pi (normal_deviation_max_rad's range): 1 - 2 sin^2(x/2),
 * the sine by its Taylor series to y^13 (y = x/2 <= pi/2: the first omitted
 * term is below 1e-9). No libm: cosf's reduction of huge arguments alone is
 * 2.4 kB of the firmware. */
static sc_real cos_upto_pi(sc_real x)
{
    const sc_real y = (sc_real)0.5 * x, y2 = y * y;
    const sc_real sy =
        y * (CM_ONE +
             y2 * ((sc_real)-1 / 6 +
                   y2 * ((sc_real)1 / 120 +
                         y2 * ((sc_real)-1 / 5040 +
                               y2 * ((sc_real)1 / 362880 + y2 * ((sc_real)-1 / 39916800 + y2 * (sc_real)1 / 6227020800))))));
    return CM_ONE - (sc_real)2 * sy * sy;
}

CTRL_COLD sc_status sc_ctrl_init(sc_ctrl *c, const sc_arm *arm, const sc_ctrl_tool *tool, const sc_ctrl_params *params)
{
    const char *field = NULL;
    sc_status st;
    unsigned i;
    if (c == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(c, 0, sizeof *c);
    if (arm == NULL || tool == NULL || params == NULL) {
        return SC_ERR_NULL_ARG;
    }
    st = sc_kin_prepare(arm, &c->kin);
    if (st != SC_OK) {
        c->bad_field = "arm";
        return st;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        if (!(arm->qd_max_rad_s[i] > CM_ZERO) || !(arm->q_max_rad[i] - arm->q_min_rad[i] > (sc_real)0.1)) {
            c->bad_field = "arm";
            return SC_ERR_BAD_PARAM;
        }
    }
    st = sc_ctrl_params_check(params, &field);
    if (st == SC_OK) {
        st = sc_ctrl_tool_check(tool, &field);
    }
    /* the sensor also feels the tool's inertia: a force-loop speed change
     * dv in one period is an extra force m dv / T, fed back with gain
     * k_f; the loop v_k = -g (v_k-1 - v_k-2) is stable only for
     * g = k_f m / T < 0.5 (without the force low-pass). Only the fixed
     * gain (no bandwidth) is checked: a scheduled gain is capped by the
     * bound that includes the low-pass (force_gain_max, below) */
    if (st == SC_OK && !(params->force_bandwidth_radps > CM_ZERO) &&
        !(params->force_gain_mps_per_n * tool->mass_kg < (sc_real)0.5 * (sc_real)params->period_us * (sc_real)1e-6)) {
        field = "force_gain_mps_per_n";
        st = SC_ERR_BAD_CONFIG;
    }
    if (st == SC_OK && 2 * params->joint_margin_rad >= arm->q_max_rad[0] - arm->q_min_rad[0]) {
        field = "joint_margin_rad";
        st = SC_ERR_BAD_CONFIG;
    }
    if (st != SC_OK) {
        c->bad_field = field;
        return st;
    }
    c->arm = *arm;
    c->tool = *tool;
    c->params = *params;
    c->period_s = (sc_real)params->period_us * (sc_real)1e-6;
    c->dls_joint_scale = CM_ONE;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real r = params->joint_speed_max_radps / arm->qd_max_rad_s[i];
        if (r < c->dls_joint_scale) {
            c->dls_joint_scale = r;
        }
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        c->qd_cap_radps[i] = c->dls_joint_scale * c->kin.qd_max_rad_s[i];
    }
    c->cos_deviation = cos_upto_pi(params->normal_deviation_max_rad);
    {
        /* first-order low-pass, bilinear-free form: alpha = w T / (1 + w T) */
        const sc_real wt = (sc_real)2 * SC_PI * params->force_filter_hz * c->period_s;
        c->force_alpha = (params->force_filter_hz > CM_ZERO) ? wt / (CM_ONE + wt) : CM_ONE;
    }
    /* the force loop's gain (docs/controller.md, 4.7): the fixed key, or the
     * bandwidth over the stiffness estimate, which starts from the expected
     * stiffness; a scheduled gain is capped where the tool-inertia loop
     * through the low-pass (coefficient a) keeps half its margin,
     * k_f m / T <= (2 - a) / (4 a) */
    c->force_gain_max = (tool->mass_kg > CM_ZERO)
                            ? ((sc_real)2 - c->force_alpha) / ((sc_real)4 * c->force_alpha) * c->period_s / tool->mass_kg
                            : GAIN_UNCAPPED;
    c->force_bandwidth_radps = cm_min(params->force_bandwidth_radps, sc_ctrl_force_bandwidth_max(params));
    ctrl_set_stiffness(c, 0u, (params->contact_stiffness_n_m > CM_ZERO) ? params->contact_stiffness_n_m
                                                                        : params->stiffness_max_n_m);
    c->stiffness0_n_m = c->stiffness_n_m[0];
    c->force_gain0_mps_per_n = c->force_gain_mps_per_n[0];
    for (i = 1; i < SC_CTRL_SLOTS; ++i) {
        ctrl_reset_stiffness(c, i);
    }
    sc_v3_copy(params->tool_point_override ? params->tool_point_flange : tool->tcp_flange.origin, c->tool_point_flange);
    ctrl_state_init(c);
    /* u32 is enough: task_timeout_ms <= 600 000 and period_us <= 100 000
     * (ctrl_params.def, checked by sc_ctrl_params_check), so the sum is at
     * most 6.001e8 < 2^32; a 64-bit division would add libgcc's 0.7 kB
     * __aeabi_uldivmod to the firmware */
    c->task_timeout_cycles = (params->task_timeout_ms * 1000u + params->period_us - 1u) / params->period_us;
    for (i = 0; i < SC_CTRL_SLOTS; ++i) {
        c->force_sp_n[i] = params->force_setpoint_n;
        c->force_ref_n[i] = params->force_setpoint_n;
        c->diag.force_setpoint_n[i] = params->force_setpoint_n;
    }
    ctrl_program_reset(c);
    c->diag.program_error_segment = SC_CTRL_NO_SEGMENT;
    c->initialised = 1;
    c->diag.state = SC_CTRL_STATE_IDLE;
    return SC_OK;
}

sc_status sc_ctrl_set_keys(sc_ctrl *c, const uint8_t *operator_key, const uint8_t *drive_key, uint32_t epoch)
{
    uint32_t drive_epoch;
    int drive_known;
    if (c == NULL || operator_key == NULL || drive_key == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (!c->initialised) {
        return SC_ERR_BAD_PARAM;
    }
    drive_epoch = c->sec_tx.epoch;
    drive_known = c->sec_tx.has_epoch;
    sc_secoc_rx_init(&c->sec_rx, operator_key, epoch);
    sc_secoc_tx_init(&c->sec_tx, drive_key);
    if (drive_known) {
        sc_secoc_tx_epoch(&c->sec_tx, drive_epoch);
    }
    /* the sensor link follows this controller's epoch (its key, if any, stays) */
    c->sec_sensor.epoch = epoch;
    memset(c->sec_sensor.last_fv, 0, sizeof c->sec_sensor.last_fv);
    return SC_OK;
}

sc_status sc_ctrl_set_sensor_key(sc_ctrl *c, const uint8_t *sensor_key)
{
    if (c == NULL || sensor_key == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (!c->initialised) {
        return SC_ERR_BAD_PARAM;
    }
    sc_secoc_rx_init(&c->sec_sensor, sensor_key, c->sec_rx.epoch);
    return SC_OK;
}

const char *sc_ctrl_init_error(const sc_ctrl *c)
{
    return (c != NULL) ? c->bad_field : NULL;
}

const sc_ctrl_diag *sc_ctrl_diagnostics(const sc_ctrl *c)
{
    return (c != NULL) ? &c->diag : NULL;
}

void sc_ctrl_report_exec(sc_ctrl *c, uint32_t exec_ns)
{
    if (c == NULL || !c->initialised) {
        return;
    }
    c->diag.exec_ns = exec_ns;
    if ((uint64_t)exec_ns > (uint64_t)c->params.late_us * 1000u && c->diag.late_total < UINT32_MAX) {
        ++c->diag.late_total;
    }
}

void sc_ctrl_report_rx_dropped(sc_ctrl *c, uint32_t dropped)
{
    if (c == NULL || !c->initialised) {
        return;
    }
    c->diag.rx_dropped = dropped;
}
