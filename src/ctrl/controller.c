/*
 * The portable controller step (see include/seamctl/controller.h and
 * docs/controller.md). No OS calls, no heap, no clock: <math.h> and
 * <string.h> (memset) only, every loop bounded by SC_CTRL_SLOTS,
 * SC_CTRL_MAX_VERTICES or the six joints.
 */
#include <string.h>
#include "seamctl/controller.h"
#include "seamctl/force.h"
#include "seamctl/general.h"
#include "seamctl/linalg.h"
#include "seamctl/motion.h"
#include "seamctl/screw.h"
#include "seamctl/three_point.h"
#include "seamctl/two_point.h"
#include "ctrl_math.h"

#define PI_R ((sc_real)3.14159265358979323846)

/* Largest values the wire signals carry (the DBC's [min|max] one resolution
 * step inside, so rounding can never leave the range). */
#define WIRE_QD_MAX ((sc_real)3.2766)
#define WIRE_QD_RES ((sc_real)1e-4)
#define WIRE_FORCE_MAX ((sc_real)327.66)
#define WIRE_RESIDUAL_MAX ((sc_real)655.34)
#define WIRE_EXEC_US_MAX ((sc_real)6553.4)
#define WIRE_TRAVEL_MAX ((sc_real)6.5534)
#define WIRE_SIGMA_MAX ((sc_real)6.5534)
#define WIRE_DIST_MAX ((sc_real)0.32766)
#define WIRE_RATE_MAX ((sc_real)3.2766)

static const char *const state_names[] = {"IDLE", "ARMED", "APPROACH", "CONTACT", "RETRACT", "FAULT"};
static const char *const fault_names[] = {"NONE",         "STATE_STALE", "FT_STALE",    "COUNTER",     "CRC",
                                          "FORCE_LIMIT",  "SPEED_LIMIT", "JOINT_LIMIT", "GEOMETRY",    "BUS_OFF",
                                          "TRAVEL_LIMIT", "CONTACT_LOST", "CONFIG",     "ABORTED",     "TRACKING",
                                          "SENSOR_FAULT", "COMMAND"};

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
    static const uint32_t rx[7] = {SC_PROTO_JOINT_STATE_ID, SC_PROTO_FT_SENSOR_ID,   SC_PROTO_TASK_CMD_ID,
                                   SC_PROTO_TASK_CONFIG_ID, SC_PROTO_TASK_NORMAL_ID, SC_PROTO_TASK_FORCE_ID,
                                   SC_PROTO_TASK_MOTION_ID};
    unsigned i;
    for (i = 0; ids != NULL && i < n && i < 7u; ++i) {
        ids[i] = rx[i];
    }
    return 7u;
}

/* ======================================================================== */
/* Parameters                                                                */
/* ======================================================================== */

/* lo <= x <= hi, false for NaN */
static int in_range(sc_real x, sc_real lo, sc_real hi)
{
    return x >= lo && x <= hi;
}

#define REQUIRE(cond, name)           \
    do {                              \
        if (!(cond)) {                \
            if (field != NULL) {      \
                *field = (name);      \
            }                         \
            return SC_ERR_BAD_CONFIG; \
        }                             \
    } while (0)

sc_status sc_ctrl_tool_check(const sc_ctrl_tool *tool, const char **field)
{
    unsigned i, j, k;
    if (field != NULL) {
        *field = NULL;
    }
    if (tool == NULL) {
        return SC_ERR_NULL_ARG;
    }
    REQUIRE(tool->n_vertices >= 1u && tool->n_vertices <= SC_CTRL_MAX_VERTICES, "vertices.count");
    for (i = 0; i < tool->n_vertices; ++i) {
        REQUIRE(cm_finite(tool->vertex_flange[i], 3u) && sc_v3_norm(tool->vertex_flange[i]) <= (sc_real)2, "vertices.v");
    }
    REQUIRE(in_range(tool->vertex_radius_m, CM_ZERO, (sc_real)0.1), "vertices.radius_m");
    REQUIRE(in_range(tool->mass_kg, CM_ZERO, (sc_real)50), "tool.mass_kg");
    REQUIRE(cm_finite(tool->com_flange, 3u) && sc_v3_norm(tool->com_flange) <= (sc_real)2, "tool.com_m");
    REQUIRE(cm_finite(&tool->tcp_flange.rot[0][0], 9u) && cm_finite(tool->tcp_flange.origin, 3u) &&
                sc_v3_norm(tool->tcp_flange.origin) <= (sc_real)2,
            "tool.point_m");
    REQUIRE(cm_finite(&tool->sensor_flange.rot[0][0], 9u) && cm_finite(tool->sensor_flange.origin, 3u) &&
                sc_v3_norm(tool->sensor_flange.origin) <= (sc_real)2,
            "sensor.origin_m");
    for (j = 0; j < 3u; ++j) {
        for (k = 0; k < 3u; ++k) {
            sc_real d = CM_ZERO;
            for (i = 0; i < 3u; ++i) {
                d += tool->sensor_flange.rot[i][j] * tool->sensor_flange.rot[i][k];
            }
            REQUIRE(CM_FABS(d - ((j == k) ? CM_ONE : CM_ZERO)) <= (sc_real)1e-3, "sensor.rpy_deg");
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
        REQUIRE(sc_v3_dot(xy, z) > (sc_real)0.99, "sensor.rpy_deg");
    }
    return SC_OK;
}

/* ======================================================================== */
/* Init, small entries                                                       */
/* ======================================================================== */

sc_status sc_ctrl_init(sc_ctrl *c, const sc_arm *arm, const sc_ctrl_tool *tool, const sc_ctrl_params *params)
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
     * g = k_f m / T < 0.5 */
    if (st == SC_OK &&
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
    c->p = *params;
    c->period_s = (sc_real)params->period_us * (sc_real)1e-6;
    c->dls_joint_scale = CM_ONE;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real r = params->joint_speed_max_radps / arm->qd_max_rad_s[i];
        if (r < c->dls_joint_scale) {
            c->dls_joint_scale = r;
        }
    }
    c->cos_deviation = CM_COS(params->normal_deviation_max_rad);
    {
        /* first-order low-pass, bilinear-free form: alpha = w T / (1 + w T) */
        const sc_real wt = (sc_real)6.283185307179586 * params->force_filter_hz * c->period_s;
        c->force_alpha = (params->force_filter_hz > CM_ZERO) ? wt / (CM_ONE + wt) : CM_ONE;
    }
    sc_v3_copy(params->tool_point_override ? params->tool_point_flange : tool->tcp_flange.origin, c->tool_point_flange);
    c->state = SC_CTRL_STATE_IDLE;
    c->fault = SC_CTRL_FAULT_NONE;
    c->fault_status = SC_OK;
    for (i = 0; i < SC_CTRL_SLOTS; ++i) {
        c->force_sp[i] = params->force_setpoint_n;
    }
    c->initialised = 1;
    c->diag.state = SC_CTRL_STATE_IDLE;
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
    c->exec_ns = exec_ns;
    if ((uint64_t)exec_ns > (uint64_t)c->p.late_us * 1000u && c->late_total < UINT32_MAX) {
        ++c->late_total;
    }
}

static int moving_state(uint8_t s)
{
    return s == SC_CTRL_STATE_APPROACH || s == SC_CTRL_STATE_CONTACT || s == SC_CTRL_STATE_RETRACT;
}

/* Latch a fault: the first one wins; everything in motion stops. */
static void latch(sc_ctrl *c, uint8_t fault, sc_status st)
{
    if (c->state == SC_CTRL_STATE_FAULT) {
        return;
    }
    c->state = SC_CTRL_STATE_FAULT;
    c->fault = fault;
    c->fault_status = st;
    c->taring = 0;
    c->start_pending = 0;
    c->enter_pending = 0;
    cm_zero(c->qd_hold, 6u);
}

void sc_ctrl_bus_error(sc_ctrl *c, sc_status status)
{
    if (c == NULL || !c->initialised) {
        return;
    }
    if (status == SC_ERR_BUS_OFF) {
        c->bus_off = 1;
        latch(c, SC_CTRL_FAULT_BUS_OFF, SC_ERR_BUS_OFF);
    }
}

static void go_idle(sc_ctrl *c)
{
    c->state = SC_CTRL_STATE_IDLE;
    c->taring = 0;
    c->start_pending = 0;
    c->enter_pending = 0;
    cm_zero(c->qd_hold, 6u);
}

/* RESET from FAULT: clear the latched fault and the error history. */
static void reset_fault(sc_ctrl *c)
{
    unsigned i;
    go_idle(c);
    c->fault = SC_CTRL_FAULT_NONE;
    c->fault_status = SC_OK;
    for (i = 0; i < (unsigned)SC_PROTO_MSG_COUNT; ++i) {
        sc_e2e_rx_init(&c->e2e[i]);
    }
    c->crc_errors = 0;
    c->counter_errors = 0;
    c->range_errors = 0;
    c->bus_off = 0;
    c->js_seen = 0;
    c->ft_seen = 0;
    c->js_new = 0;
    c->ft_new = 0;
    c->js_stale = 0;
    c->ft_stale = 0;
    c->diag.tared = 0;
    c->diag.travel_m = CM_ZERO;
}

/* ======================================================================== */
/* Task validation (ARM)                                                     */
/* ======================================================================== */

static unsigned popcount8(unsigned x)
{
    unsigned n = 0, i;
    for (i = 0; i < 8u; ++i) {
        n += (x >> i) & 1u;
    }
    return n;
}

static sc_real min_r(sc_real a, sc_real b)
{
    return (a < b) ? a : b;
}

/* Validate the stored task and copy it to the armed fields. */
static sc_status arm_task(sc_ctrl *c)
{
    const sc_proto_task_config *t = &c->task;
    unsigned k, v, slot;
    sc_real n;
    if (!c->task_valid) {
        return SC_ERR_BAD_CONFIG;
    }
    if (t->model > SC_CTRL_SLOTS || popcount8(t->vertices) != t->model || t->motion_mode > 2u) {
        return SC_ERR_BAD_CONFIG;
    }
    if (t->model == 3u && t->base_i > 2u) {
        return SC_ERR_BAD_CONFIG;
    }
    if (!(t->force_max_n > CM_ZERO) || !(t->speed_max_mps > CM_ZERO)) {
        return SC_ERR_BAD_CONFIG;
    }
    c->force_max = min_r(t->force_max_n, c->p.force_max_n);
    c->speed_max = min_r(t->speed_max_mps, c->p.speed_max_mps);
    c->travel_max = min_r(t->travel_max_m, c->p.travel_max_m);
    sc_v3_copy(t->approach_dir_base, c->approach_dir);
    n = cm_normalise3(c->approach_dir);
    c->approach_speed = t->approach_speed_mps;
    if (t->model > 0u) {
        if (!(n >= (sc_real)0.5) || !(t->approach_speed_mps > CM_ZERO) || t->approach_speed_mps > c->speed_max ||
            !(t->travel_max_m > CM_ZERO)) {
            return SC_ERR_BAD_CONFIG;
        }
    } else if (!(n >= (sc_real)0.5)) {
        cm_zero(c->approach_dir, 3u); /* free motion: no approach, retract straight to IDLE */
    }
    slot = 0;
    for (v = 0; v < 8u; ++v) {
        if (((unsigned)t->vertices >> v) & 1u) {
            if (v >= c->tool.n_vertices) {
                return SC_ERR_BAD_CONFIG;
            }
            c->slot_vertex[slot++] = (uint8_t)v;
        }
    }
    c->n_slots = t->model;
    c->base_i = t->base_i;
    memset(c->normal0, 0, sizeof c->normal0);
    for (k = 0; k < c->n_slots; ++k) {
        const sc_proto_task_normal *m = &c->normal_msg[k];
        if (!c->normal_valid[k] || m->vertex != c->slot_vertex[k]) {
            return SC_ERR_BAD_CONFIG;
        }
        sc_v3_copy(m->normal_base, c->normal0[k]);
        n = cm_normalise3(c->normal0[k]);
        if (!(n >= (sc_real)0.9) || !(n <= (sc_real)1.1)) {
            return SC_ERR_BAD_CONFIG;
        }
        if (!(c->force_sp[k] <= c->force_max)) {
            return SC_ERR_BAD_CONFIG;
        }
    }
    return SC_OK;
}

/* ======================================================================== */
/* Receive                                                                   */
/* ======================================================================== */

static void begin_motion(sc_ctrl *c)
{
    c->state = (c->n_slots > 0u) ? SC_CTRL_STATE_APPROACH : SC_CTRL_STATE_CONTACT;
    c->enter_pending = 1;
}

static void handle_command(sc_ctrl *c, uint8_t cmd)
{
    const uint8_t s = c->state;
    switch (cmd) {
    case SC_TASK_COMMAND_NONE:
        break;
    case SC_TASK_COMMAND_ARM:
        if (s == SC_CTRL_STATE_IDLE || s == SC_CTRL_STATE_ARMED) {
            sc_status st = arm_task(c);
            if (st != SC_OK) {
                latch(c, SC_CTRL_FAULT_CONFIG, st);
            } else {
                c->state = SC_CTRL_STATE_IDLE;
                c->taring = 1;
                c->start_pending = 0;
                c->tare_count = 0;
                cm_zero(c->tare_sum, 6u);
                c->diag.tared = 0;
            }
        } else if (moving_state(s)) {
            latch(c, SC_CTRL_FAULT_COMMAND, SC_ERR_BAD_PARAM);
        }
        break;
    case SC_TASK_COMMAND_START:
        if (s == SC_CTRL_STATE_ARMED) {
            unsigned k;
            for (k = 0; k < c->n_slots; ++k) {
                if (!(c->force_sp[k] <= c->force_max)) {
                    latch(c, SC_CTRL_FAULT_CONFIG, SC_ERR_BAD_CONFIG);
                    return;
                }
            }
            begin_motion(c);
        } else if (s == SC_CTRL_STATE_IDLE) {
            if (c->taring) {
                c->start_pending = 1;
            } else {
                latch(c, SC_CTRL_FAULT_COMMAND, SC_ERR_BAD_PARAM);
            }
        } else if (s == SC_CTRL_STATE_RETRACT) {
            latch(c, SC_CTRL_FAULT_COMMAND, SC_ERR_BAD_PARAM);
        }
        break;
    case SC_TASK_COMMAND_STOP:
    case SC_TASK_COMMAND_RETRACT:
        if (s == SC_CTRL_STATE_APPROACH || s == SC_CTRL_STATE_CONTACT) {
            c->state = SC_CTRL_STATE_RETRACT;
            c->enter_pending = 1;
        } else if (cmd == SC_TASK_COMMAND_STOP && (s == SC_CTRL_STATE_ARMED || s == SC_CTRL_STATE_IDLE)) {
            go_idle(c);
        }
        break;
    case SC_TASK_COMMAND_ABORT:
        latch(c, SC_CTRL_FAULT_ABORTED, SC_OK);
        break;
    case SC_TASK_COMMAND_RESET:
        if (s == SC_CTRL_STATE_FAULT) {
            reset_fault(c);
        } else if (s == SC_CTRL_STATE_IDLE || s == SC_CTRL_STATE_ARMED) {
            go_idle(c);
        } else {
            latch(c, SC_CTRL_FAULT_COMMAND, SC_ERR_BAD_PARAM);
        }
        break;
    default:
        latch(c, SC_CTRL_FAULT_COMMAND, SC_ERR_BAD_PARAM);
        break;
    }
}

/* TASK_CONFIG / TASK_NORMAL are taken in IDLE, ARMED (which disarms) and FAULT. */
static int task_editable(sc_ctrl *c)
{
    if (moving_state(c->state)) {
        return 0;
    }
    if (c->state == SC_CTRL_STATE_ARMED || c->taring) {
        go_idle(c);
        c->diag.tared = 0;
    }
    return 1;
}

static sc_status dispatch(sc_ctrl *c, const sc_proto_msg *m)
{
    unsigned k;
    switch (m->kind) {
    case SC_PROTO_JOINT_STATE:
        c->js = m->u.joint_state;
        c->js_new = 1;
        c->js_seen = 1;
        break;
    case SC_PROTO_FT_SENSOR:
        c->ft = m->u.ft_sensor;
        c->ft_new = 1;
        c->ft_seen = 1;
        break;
    case SC_PROTO_TASK_CMD:
        handle_command(c, m->u.task_cmd.command);
        break;
    case SC_PROTO_TASK_CONFIG:
        if (!task_editable(c)) {
            return SC_ERR_BAD_CONFIG;
        }
        c->task = m->u.task_config;
        c->task_valid = 1;
        c->motion_mode = c->task.motion_mode;
        memset(c->motion_mask, 0, sizeof c->motion_mask);
        memset(c->motion_value, 0, sizeof c->motion_value);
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
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            if (c->state != SC_CTRL_STATE_IDLE && c->state != SC_CTRL_STATE_FAULT &&
                !(m->u.task_force.force_n[k] <= c->force_max)) {
                latch(c, SC_CTRL_FAULT_CONFIG, SC_ERR_BAD_CONFIG);
                return SC_ERR_BAD_CONFIG;
            }
        }
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            c->force_sp[k] = m->u.task_force.force_n[k];
        }
        break;
    case SC_PROTO_TASK_MOTION: {
        const sc_proto_task_motion *t = &m->u.task_motion;
        const unsigned mode = t->mode;
        const unsigned slot = (mode == SC_MOTION_MODE_LOCAL) ? t->slot : 0u;
        if (mode > 2u || slot >= SC_CTRL_SLOTS) {
            return SC_ERR_RANGE;
        }
        c->motion_mode = (uint8_t)mode;
        c->motion_mask[mode][slot] = t->mask;
        for (k = 0; k < 6u; ++k) {
            c->motion_value[mode][slot][k] = t->value[k];
        }
        break;
    }
    default:
        break;
    }
    return SC_OK;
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
    case SC_PROTO_TASK_CMD:
    case SC_PROTO_TASK_CONFIG:
    case SC_PROTO_TASK_NORMAL:
    case SC_PROTO_TASK_FORCE:
    case SC_PROTO_TASK_MOTION:
        break;
    default:
        return SC_OK; /* not ours (our own frames, other nodes) */
    }
    st = sc_proto_decode(f, &msg);
    if (st == SC_ERR_CRC || st == SC_ERR_BAD_FRAME) {
        if (c->crc_errors < UINT32_MAX) {
            ++c->crc_errors;
        }
        if (c->crc_errors > c->p.crc_errors_max) {
            latch(c, SC_CTRL_FAULT_CRC, st);
        }
        return st;
    }
    if (st == SC_ERR_RANGE) {
        if (c->range_errors < UINT32_MAX) {
            ++c->range_errors;
        }
        if (kind == SC_PROTO_TASK_CMD) {
            latch(c, SC_CTRL_FAULT_COMMAND, st);
        }
        return st;
    }
    if (st != SC_OK) {
        return st;
    }
    stream = (kind == SC_PROTO_JOINT_STATE || kind == SC_PROTO_FT_SENSOR);
    verdict = sc_e2e_check(&c->e2e[kind], msg.counter);
    if (verdict == SC_E2E_REPEATED || verdict == SC_E2E_SKIPPED) {
        if (c->counter_errors < UINT32_MAX) {
            ++c->counter_errors;
        }
        if ((stream || (verdict == SC_E2E_SKIPPED && c->p.task_counter_strict)) &&
            c->counter_errors > c->p.counter_errors_max) {
            latch(c, SC_CTRL_FAULT_COUNTER, SC_ERR_COUNTER);
        }
        if (verdict == SC_E2E_REPEATED) {
            return SC_ERR_COUNTER; /* the same data again: discard */
        }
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
    return c->js_new && c->ft_new && (!c->p.lockstep || c->ft.step == c->js.step);
}

/* ======================================================================== */
/* The cycle                                                                 */
/* ======================================================================== */

/* Everything a cycle derives from one joint state and one F/T sample. */
typedef struct {
    sc_frame flange, sensor;        /* poses in the base frame */
    const sc_basis *jac;            /* geometric Jacobian (in the ctrl's scratch) */
    sc_real tool_point[3];          /* base */
    sc_real vertex[SC_CTRL_SLOTS][3]; /* vertex centres of the slots, base */
    sc_real twist_meas[6];          /* J qd (base) */
    sc_real gravity_sensor[6];      /* gravity wrench on the tool, sensor frame */
    sc_real reading[6];             /* ft_sign * reading */
    sc_real wrench_env[6];          /* environment on the tool, base frame */
    sc_metric metric;               /* L about the tool point */
} sense_t;

static sc_status sense(sc_ctrl *c, sense_t *s)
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
    cm_compose(&s->flange, &c->tool.sensor_flange, &s->sensor);
    cm_point_to_parent(&s->flange, c->tool_point_flange, s->tool_point);
    for (k = 0; k < c->n_slots; ++k) {
        cm_point_to_parent(&s->flange, c->tool.vertex_flange[c->slot_vertex[k]], s->vertex[k]);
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
    f_base[2] = -c->tool.mass_kg * c->p.gravity_mps2;
    cm_point_to_parent(&s->flange, c->tool.com_flange, com_base);
    sc_v3_sub(com_base, s->sensor.origin, rel);
    cm_rot_t(&s->sensor, rel, com_s);
    cm_rot_t(&s->sensor, f_base, s->gravity_sensor);
    sc_v3_cross(com_s, s->gravity_sensor, s->gravity_sensor + 3);
    for (k = 0; k < 6u; ++k) {
        s->reading[k] = (sc_real)c->p.ft_sign * c->ft.wrench_sensor[k];
        w_s[k] = s->reading[k] - c->bias[k] - s->gravity_sensor[k];
    }
    sc_wrench_to_parent(&s->sensor, w_s, s->wrench_env);
    s->metric.length_m = c->p.metric_length_m;
    sc_v3_copy(s->tool_point, s->metric.origin);
    if (!cm_finite(s->wrench_env, 6u) || !cm_finite(s->twist_meas, 6u) || !cm_finite(s->tool_point, 3u)) {
        return SC_ERR_NONFINITE_RESULT;
    }
    return SC_OK;
}

static void build_contacts(const sc_ctrl *c, const sense_t *s, sc_contact out[SC_CTRL_SLOTS])
{
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        sc_v3_copy(c->normal[k], out[k].normal);
        sc_v3_axpy(s->vertex[k], -c->tool.vertex_radius_m, c->normal[k], out[k].point);
    }
}

/* Supervision of the measured state (active states). Returns 0 on a fault. */
static int supervise(sc_ctrl *c, const sense_t *s, sc_real speed_lim)
{
    unsigned i;
    sc_real v_tp[6], jcap = c->p.joint_speed_max_radps * c->p.speed_fault_factor;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real q = c->js.q_rad[i];
        if (!(q >= c->arm.q_min_rad[i] + c->p.joint_margin_rad) || !(q <= c->arm.q_max_rad[i] - c->p.joint_margin_rad)) {
            latch(c, SC_CTRL_FAULT_JOINT_LIMIT, SC_ERR_RANGE);
            return 0;
        }
    }
    if ((c->js.drive_status & SC_DRIVE_AT_JOINT_LIMIT) != 0u) {
        latch(c, SC_CTRL_FAULT_JOINT_LIMIT, SC_ERR_RANGE);
        return 0;
    }
    if ((c->ft.sensor_status & (SC_SENSOR_FAULT | SC_SENSOR_SATURATED)) != 0u) {
        latch(c, SC_CTRL_FAULT_SENSOR_FAULT, SC_ERR_RANGE);
        return 0;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        if (!(CM_FABS(c->js.qd_radps[i]) <= jcap)) {
            latch(c, SC_CTRL_FAULT_SPEED_LIMIT, SC_ERR_RANGE);
            return 0;
        }
    }
    /* the arm must follow: drives stopped by their watchdog, or a joint
     * velocity far from the previous command for too long */
    if (moving_state(c->state)) {
        int off = 0;
        if ((c->js.drive_status & SC_DRIVE_WATCHDOG_STOP) != 0u) {
            latch(c, SC_CTRL_FAULT_TRACKING, SC_ERR_RANGE);
            return 0;
        }
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            if (!(CM_FABS(c->js.qd_radps[i] - c->diag.qd_cmd[i]) <= c->p.tracking_error_max_radps)) {
                off = 1;
            }
        }
        c->tracking_count = off ? c->tracking_count + 1u : 0u;
        if (c->p.tracking_cycles > 0u && c->tracking_count > c->p.tracking_cycles) {
            latch(c, SC_CTRL_FAULT_TRACKING, SC_ERR_RANGE);
            return 0;
        }
    } else {
        c->tracking_count = 0u;
    }
    sc_twist_at_point(s->twist_meas, s->tool_point, v_tp);
    if (!(sc_v3_norm(v_tp + 3) <= c->p.speed_fault_factor * speed_lim) ||
        !(sc_v3_norm(v_tp) <= c->p.speed_fault_factor * c->p.rate_max_radps)) {
        latch(c, SC_CTRL_FAULT_SPEED_LIMIT, SC_ERR_RANGE);
        return 0;
    }
    return 1;
}

/* Entry actions of a state that was entered by sc_ctrl_rx (needs sensing). */
static void enter_state(sc_ctrl *c, const sense_t *s)
{
    unsigned k;
    if (c->state == SC_CTRL_STATE_APPROACH || c->state == SC_CTRL_STATE_CONTACT) {
        sc_v3_copy(s->tool_point, c->start_point);
        c->diag.travel_m = CM_ZERO;
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            c->slot_flags[k] = (k < c->n_slots) ? (uint8_t)SC_CTRL_SLOT_EXPECTED : (uint8_t)0;
            c->below[k] = 0;
            c->above[k] = 0;
            c->lambda_prev[k] = CM_ZERO;
            c->lambda_rate[k] = CM_ZERO;
            c->lambda_f[k] = CM_ZERO;
            sc_v3_copy(c->normal0[k], c->normal[k]);
        }
        c->seam_ref_valid = 0;
        c->approach_stalled = 0;
    } else if (c->state == SC_CTRL_STATE_RETRACT) {
        sc_real d[3] = {CM_ZERO, CM_ZERO, CM_ZERO};
        unsigned n = 0;
        for (k = 0; k < c->n_slots; ++k) {
            if (c->slot_flags[k] & (SC_CTRL_SLOT_MADE | SC_CTRL_SLOT_LOST)) {
                sc_v3_axpy(d, CM_ONE, c->normal[k], d);
                ++n;
            }
        }
        if (n == 0u || !(cm_normalise3(d) > (sc_real)0.1)) {
            d[0] = -c->approach_dir[0];
            d[1] = -c->approach_dir[1];
            d[2] = -c->approach_dir[2];
        }
        sc_v3_copy(d, c->retract_dir);
        sc_v3_copy(s->tool_point, c->retract_point);
        if (!(sc_v3_norm(d) > (sc_real)0.5) || !(c->p.retract_distance_m > CM_ZERO)) {
            go_idle(c); /* nowhere to retract to */
        }
    }
    c->enter_pending = 0;
}

/* Time constant of the filtered contact-force rate (s). */
#define LAMBDA_RATE_TAU_S ((sc_real)0.02)

/* Hysteresis of the made flags; slot losses in CONTACT; the filtered force rate. */
static void update_made(sc_ctrl *c, const sense_t *s, const sc_real lambda[SC_CTRL_SLOTS])
{
    const sc_real alpha = min_r(CM_ONE, c->period_s / LAMBDA_RATE_TAU_S);
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        uint8_t *fl = &c->slot_flags[k];
        if (lambda[k] > c->p.contact_on_n) {
            c->below[k] = 0;
            if (c->above[k] < UINT32_MAX) {
                ++c->above[k];
            }
            if (c->above[k] >= c->p.contact_on_cycles) {
                *fl = (uint8_t)((*fl | SC_CTRL_SLOT_MADE) & ~SC_CTRL_SLOT_LOST);
            }
        } else if (lambda[k] < c->p.contact_off_n) {
            c->above[k] = 0;
            if (c->below[k] < UINT32_MAX) {
                ++c->below[k];
            }
            if ((*fl & SC_CTRL_SLOT_MADE) && c->below[k] >= c->p.contact_lost_cycles) {
                *fl = (uint8_t)(*fl & ~SC_CTRL_SLOT_MADE);
                if (c->state == SC_CTRL_STATE_CONTACT) {
                    *fl = (uint8_t)(*fl | SC_CTRL_SLOT_LOST);
                    sc_v3_copy(s->vertex[k], c->lost_ref[k]);
                }
            }
        } else {
            c->below[k] = 0;
            c->above[k] = 0;
        }
        c->lambda_rate[k] += alpha * ((lambda[k] - c->lambda_prev[k]) / c->period_s - c->lambda_rate[k]);
        c->lambda_prev[k] = lambda[k];
    }
}

/* On-line normal tracking of the made slots (docs/controller.md, "Normals"). */
static void track_normals(sc_ctrl *c, const sense_t *s, const sc_real lambda[SC_CTRL_SLOTS], unsigned n_made)
{
    unsigned k, j;
    for (k = 0; k < c->n_slots; ++k) {
        sc_real *e = c->normal[k];
        sc_real vc[3], de[3] = {CM_ZERO, CM_ZERO, CM_ZERO}, speed, gain_f = CM_ZERO;
        sc_real fk[3];
        int sliding;
        if (!(c->slot_flags[k] & SC_CTRL_SLOT_MADE)) {
            continue;
        }
        /* velocity-based: while the contact force is steady, the vertex
         * centre's velocity lies in the tangent plane; remove from e its
         * component along that velocity. Not while the force loop moves the
         * contact along its normal (pressing in, letting go): that motion is
         * not tangent. */
        sc_v3_cross(s->twist_meas, s->vertex[k], vc);
        /* a compliant contact presses in at d lambda/dt / k: that part of the
         * velocity is along the normal, not tangent; add it back */
        sc_v3_axpy(vc, CM_ONE, s->twist_meas + 3, vc);
        if (c->p.contact_stiffness_n_m > CM_ZERO) {
            sc_v3_axpy(vc, c->lambda_rate[k] / c->p.contact_stiffness_n_m, e, vc);
        }
        speed = sc_v3_norm(vc);
        sliding = speed > c->p.normal_speed_min_mps && speed > CM_ZERO;
        if (sliding && CM_FABS(c->lambda_rate[k]) <= c->p.normal_force_rate_max_nps &&
            CM_FABS(c->normal_speed_cmd[k]) <= c->p.normal_speed_ratio_max * speed) {
            const sc_real eu = sc_v3_dot(e, vc) / speed;
            sc_v3_axpy(de, -c->p.normal_gain_vel_per_s * eu / speed, vc, de);
        }
        /* force-based: the direction of this contact's force, without its
         * component along the sliding direction (Coulomb friction) */
        sc_v3_copy(s->wrench_env, fk);
        if (n_made == 1u) {
            gain_f = c->p.normal_gain_force_per_s;
        } else if (c->p.normal_gain_multi_per_s > CM_ZERO) {
            gain_f = c->p.normal_gain_multi_per_s;
            for (j = 0; j < c->n_slots; ++j) {
                if (j != k) {
                    sc_v3_axpy(fk, -lambda[j], c->normal[j], fk);
                }
            }
        }
        if (gain_f > CM_ZERO && sliding) {
            const sc_real fu = sc_v3_dot(fk, vc) / speed;
            sc_v3_axpy(fk, -fu / speed, vc, fk);
        }
        if (gain_f > CM_ZERO) {
            const sc_real fn = sc_v3_norm(fk);
            if (fn > c->p.contact_on_n) {
                for (j = 0; j < 3u; ++j) {
                    de[j] += gain_f * (fk[j] / fn - e[j]);
                }
            }
        }
        sc_v3_axpy(e, c->period_s, de, e);
        if (!(cm_normalise3(e) > (sc_real)0.5)) {
            sc_v3_copy(c->normal0[k], e); /* cannot happen with gain * T <= 1; keep a unit vector */
        }
    }
}

/* Basis of the one-point model: rotations about the contact frame's axes
 * through the contact point, translations along its X and Y. */
static void one_point_basis(const sc_frame *f, sc_basis *b)
{
    unsigned a, r;
    memset(b, 0, sizeof *b);
    for (a = 0; a < 3u; ++a) {
        const sc_real u[3] = {f->rot[0][a], f->rot[1][a], f->rot[2][a]};
        cm_line_twist(f->origin, u, b->col[a]);
    }
    for (a = 0; a < 2u; ++a) {
        for (r = 0; r < 3u; ++r) {
            b->col[3u + a][3u + r] = f->rot[r][a];
        }
    }
    b->n = 5u;
}

/* Basis of free motion: rotations about the base axes through the tool
 * point, translations along the base axes. */
static void free_basis(const sc_real tp[3], sc_basis *b)
{
    unsigned a;
    memset(b, 0, sizeof *b);
    for (a = 0; a < 3u; ++a) {
        sc_real u[3] = {CM_ZERO, CM_ZERO, CM_ZERO};
        u[a] = CM_ONE;
        cm_line_twist(tp, u, b->col[a]);
        b->col[3u + a][3u + a] = CM_ONE;
    }
    b->n = 6u;
}

/* The models of one cycle. */
typedef struct {
    const sc_basis *basis;     /* motion basis of the active model */
    sc_frame frame[SC_CTRL_SLOTS]; /* task frame of each contact of the basis (LOCAL) */
    unsigned n_frames;
    unsigned frame_slot[SC_CTRL_SLOTS];
    sc_two_point *two;
    sc_three_point *three;
    int kind;                  /* 0 general/free/one, 2 two-point, 3 three-point */
    sc_general *force_model;   /* general model of the force-controlled slots */
    unsigned force_slot[SC_CTRL_SLOTS];
} models_t;

/* The motion part of a full model: the twist t (base frame) and its
 * coordinates `rates` in m->basis (m->basis->n entries; the rest zeroed).
 * t is in span(m->basis) by construction (t = basis * rates), so it needs no
 * projection. */
static sc_status motion_part(sc_ctrl *c, const sense_t *s, models_t *m, sc_real t[6], sc_real rates[6])
{
    const unsigned mode = c->motion_mode;
    sc_status st = SC_OK;
    unsigned k, j;
    cm_zero(t, 6u);
    cm_zero(rates, 6u);
    if (mode == SC_MOTION_MODE_BASIS_RATES) {
        /* t = basis * rates: the basis is a model's finite output, the
         * rates are decoded from TASK_MOTION's fixed-point signals (finite,
         * bounded), and the commanded twist is checked before the DLS */
        for (k = 0; k < m->basis->n; ++k) {
            rates[k] = (((unsigned)c->motion_mask[0][0] >> k) & 1u) ? c->motion_value[0][0][k] : CM_ZERO;
            for (j = 0; j < 6u; ++j) {
                t[j] += rates[k] * m->basis->col[k][j];
            }
        }
    } else if (mode == SC_MOTION_MODE_LOCAL) {
        sc_local_spec spec;
        memset(&spec, 0, sizeof spec);
        for (j = 0; j < m->n_frames; ++j) {
            k = m->frame_slot[j];
            if (c->motion_mask[1][k] != 0u) {
                spec.task_frame[spec.n_contacts] = m->frame[j];
                spec.mask[spec.n_contacts] = c->motion_mask[1][k];
                cm_copy6(c->motion_value[1][k], spec.value[spec.n_contacts]);
                ++spec.n_contacts;
            }
        }
        if (spec.n_contacts > 0u) {
            st = sc_motion_local_work(m->basis, &spec, &s->metric, &c->work_local, t, rates);
        }
    } else if (mode == SC_MOTION_MODE_DISTANCES && (m->kind == 2 || m->kind == 3)) {
        sc_distances d;
        sc_real ddot[4] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO}, qd6[6];
        st = (m->kind == 2) ? sc_two_point_distances(m->two, s->tool_point, c->seam_ref, &d)
                            : sc_three_point_distances(m->three, &d);
        if (st == SC_OK) {
            /* the specified distances only (the others are don't-cares):
             * least-norm basis rates with D_sel qd = ddot_sel */
            static const sc_real zero6[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
            sc_real a[4][6], x[6], res = CM_ZERO;
            unsigned n_sel = 0, r;
            for (k = 0; k < d.n; ++k) {
                if (((unsigned)c->motion_mask[2][0] >> k) & 1u) {
                    ddot[n_sel] = cm_clamp(c->p.distance_gain_per_s * (c->motion_value[2][0][k] - d.value[k]),
                                           -c->p.distance_rate_max_mps, c->p.distance_rate_max_mps);
                    for (r = 0; r < 6u; ++r) {
                        a[n_sel][r] = (r < d.n) ? d.rate[k][r] : CM_ZERO;
                    }
                    ++n_sel;
                }
            }
            cm_copy6(zero6, qd6);
            if (n_sel == d.n) {
                /* every distance specified: the square system */
                st = sc_motion_from_distance_rates(&d, ddot, qd6);
            } else if (n_sel > 0u) {
                st = sc_qr_factor(d.n, n_sel, a, &c->work_qr);
                if (st == SC_OK && c->work_qr.rank < n_sel) {
                    st = SC_ERR_SINGULAR; /* the specified distances are not independent here */
                }
                if (st == SC_OK) {
                    sc_qr_solve_transposed(&c->work_qr, ddot, x, &res);
                    cm_copy6(x, qd6);
                }
            }
        }
        if (st == SC_OK) {
            st = sc_motion_global(m->basis, qd6, t);
        }
        if (st == SC_OK) {
            for (k = 0; k < m->basis->n; ++k) {
                rates[k] = qd6[k];
            }
        }
    }
    if (st != SC_OK) {
        cm_zero(rates, 6u);
    }
    return st;
}

/* d1 of the two-point distances (two_point.h, SC_DIST_D1): the signed
 * distance of contact 1 from the seam, e2 . (p1 - p2) / sin(sigma), as
 * sc_two_point_distances() computes it, without the other three distances
 * and their rates (only CTRL_MODEL reports it). The model is the output of
 * a successful sc_two_point_compute(), so sin(sigma) > SC_TOL_SIN and the
 * result is finite. Cost: ~10 flops. */
static sc_real signed_d1(const sc_two_point *two)
{
    sc_real d[3];
    sc_v3_sub(two->contact[0].point, two->contact[1].point, d);
    return sc_v3_dot(two->contact[1].normal, d) * (CM_ONE / two->seam.sin_sigma);
}

/* Build the models and the twist of APPROACH / CONTACT. Returns 0 on a fault. */
static int contact_twist(sc_ctrl *c, const sense_t *s, const sc_real lambda[SC_CTRL_SLOTS], sc_real twist[6])
{
    models_t m;
    sc_contact all[SC_CTRL_SLOTS], fc[SC_CTRL_SLOTS], mc[SC_CTRL_SLOTS];
    unsigned n_f = 0, n_m = 0, k, j;
    int full;
    sc_status st, two_st = SC_OK;
    sc_real tm[6], tp[6], rates[6], x_hint[3];
    m.basis = &c->work_basis;
    m.n_frames = 0u;
    m.two = &c->work_model.full.two;
    m.three = &c->work_model.full.three;
    m.kind = 0;
    m.force_model = &c->work_force;
    build_contacts(c, s, all);
    for (k = 0; k < c->n_slots; ++k) {
        sc_v3_copy(all[k].point, c->diag.contact_base[k]);
    }
    /* a stalled approach (the approach direction has next to nothing left
     * in the twist space of the made contacts, e.g. it is along a made
     * contact's normal) drives each missing contact along its own -normal,
     * as a lost contact is re-approached */
    const int push_unmade = (c->state == SC_CTRL_STATE_APPROACH && c->approach_stalled);
    for (k = 0; k < c->n_slots; ++k) {
        const int made = (c->slot_flags[k] & SC_CTRL_SLOT_MADE) != 0;
        const int lost = (c->slot_flags[k] & SC_CTRL_SLOT_LOST) != 0;
        if (made) {
            mc[n_m++] = all[k];
        }
        if (made || (lost && c->state == SC_CTRL_STATE_CONTACT) || push_unmade) {
            m.force_slot[n_f] = k;
            fc[n_f++] = all[k];
        }
    }
    full = (c->state == SC_CTRL_STATE_CONTACT && n_m == c->n_slots);
    /* the force-controlled twists; with the full model the motion basis
     * comes from the contact model below, so the general model's twist
     * space is not needed (two contacts: the closed form of
     * sc_two_point_normal_twists). The models are built in place in
     * c->work_*: m.basis points at the active model's J, nothing is copied. */
    if (full && n_f == 2u) {
        /* full with two made contacts: fc is all[] (n_slots = 2); the
         * two-point basis is built here too, with one check of the contacts */
        two_st = sc_two_point_basis_normal_twists(fc, &s->metric, m.two, &m.force_model->normal_twist);
        st = (m.force_model->normal_twist.n == 2u) ? SC_OK : two_st;
    } else if (full) {
        st = sc_general_normal_twists(fc, n_f, &s->metric, &m.force_model->normal_twist);
    } else {
        st = sc_general_compute(fc, n_f, &s->metric, m.force_model);
    }
    x_hint[0] = s->flange.rot[0][0];
    x_hint[1] = s->flange.rot[1][0];
    x_hint[2] = s->flange.rot[2][0];
    if (st == SC_OK && full) {
        if (c->n_slots == 0u) {
            free_basis(s->tool_point, &c->work_basis);
            m.frame[0] = s->flange;
            sc_v3_copy(s->tool_point, m.frame[0].origin);
            m.n_frames = 1u;
        } else if (c->n_slots == 1u) {
            st = sc_contact_frame(&all[0], x_hint, &m.frame[0]);
            if (st == SC_OK) {
                one_point_basis(&m.frame[0], &c->work_basis);
            }
            m.n_frames = 1u;
        } else if (c->n_slots == 2u) {
            st = two_st; /* sc_two_point_basis_normal_twists() above */
            if (st == SC_OK) {
                m.basis = &m.two->twist;
                m.frame[0] = m.two->seam.frame1;
                m.frame[1] = m.two->seam.frame2;
                m.kind = 2;
                c->diag.sigma_rad = m.two->seam.sigma_rad;
                c->diag.d2_m = m.two->seam.d2_m;
                c->diag.d1_m = m.two->seam.d1_m;
                if (!c->seam_ref_valid) {
                    sc_v3_copy(all[0].point, c->seam_ref);
                    c->seam_ref_valid = 1;
                }
            }
            m.n_frames = 2u;
        } else {
            st = sc_three_point_compute(all, c->base_i, m.three);
            if (st == SC_OK) {
                m.basis = &m.three->twist;
                m.kind = 3;
                for (k = 0; k < 3u && st == SC_OK; ++k) {
                    st = sc_contact_frame(&all[k], x_hint, &m.frame[k]);
                }
                /* seam (i, j): j is the first slot other than i */
                c->diag.sigma_rad = m.three->seam[(c->base_i == 2u) ? SC_PAIR_02 : SC_PAIR_01].sigma_rad;
            }
            m.n_frames = 3u;
        }
        for (k = 0; k < m.n_frames; ++k) {
            m.frame_slot[k] = k;
        }
    } else if (st == SC_OK) {
        if (n_m == n_f) {
            m.basis = &m.force_model->twist;
        } else {
            st = sc_general_compute(mc, n_m, &s->metric, &c->work_model.made);
            m.basis = &c->work_model.made.twist;
        }
    }
    if (!full) {
        c->seam_ref_valid = 0;
    }
    if (st != SC_OK) {
        latch(c, SC_CTRL_FAULT_GEOMETRY, st);
        return 0;
    }
    /* motion part: in APPROACH the approach twist projected on the twist
     * space of the made contacts; with the full model a twist that is in
     * span(basis) by construction (no projection); otherwise (CONTACT with a
     * slot lost) none */
    cm_zero(tm, 6u);
    cm_zero(tp, 6u);
    cm_zero(rates, 6u);
    if (c->state == SC_CTRL_STATE_APPROACH) {
        for (k = 0; k < 3u; ++k) {
            tm[3u + k] = c->approach_speed * c->approach_dir[k];
        }
        st = sc_motion_project(m.basis, &s->metric, tm, tp, rates);
        if (st != SC_OK) {
            latch(c, SC_CTRL_FAULT_GEOMETRY, st);
            return 0;
        }
    } else if (full) {
        st = motion_part(c, s, &m, tp, rates);
        if (st == SC_ERR_OVERSPECIFIED || st == SC_ERR_CONTRADICTORY) {
            latch(c, SC_CTRL_FAULT_COMMAND, st);
            return 0;
        }
        if (st != SC_OK) {
            latch(c, SC_CTRL_FAULT_GEOMETRY, st);
            return 0;
        }
        if (m.kind == 2) {
            c->diag.d1_m = signed_d1(m.two);
            c->diag.d2_m = m.two->seam.d2_m;
        } else if (m.kind == 3) {
            sc_distances d;
            if (sc_three_point_distances(m.three, &d) == SC_OK) {
                c->diag.d1_m = d.value[0];
                c->diag.d2_m = d.value[1];
            }
        }
    }
    cm_copy6(rates, c->diag.rate);
    c->diag.basis_n = m.basis->n;
    cm_copy6(tp, c->diag.twist_motion_base);
    cm_copy6(tp, twist);
    if (c->state == SC_CTRL_STATE_APPROACH) {
        sc_real v_tp[6];
        sc_twist_at_point(tp, s->tool_point, v_tp);
        c->approach_stalled = n_m > 0u && sc_v3_norm(v_tp + 3) < (sc_real)0.25 * c->approach_speed;
    }
    /* force loop along the wrench space, re-approach of lost contacts */
    cm_zero(c->normal_speed_cmd, SC_CTRL_SLOTS);
    for (j = 0; j < n_f; ++j) {
        const unsigned sl = m.force_slot[j];
        sc_real coef;
        if (c->slot_flags[sl] & SC_CTRL_SLOT_MADE) {
            coef = cm_clamp(c->p.force_gain_mps_per_n * (lambda[sl] - c->force_sp[sl]), -c->p.force_speed_max_mps,
                            c->p.force_speed_max_mps);
        } else {
            coef = -c->approach_speed;
        }
        c->normal_speed_cmd[sl] = coef;
        for (k = 0; k < 6u; ++k) {
            twist[k] += coef * m.force_model->normal_twist.col[j][k];
        }
    }
    return 1;
}

/* Damped least squares of the commanded twist with one refinement step,
 * on one factorisation of the damped normal matrix (c->work_dls). Cost: one
 * sc_kin_dls_factor() and two sc_kin_dls_solve(). */
static sc_status run_dls(sc_ctrl *c, const sense_t *s, const sc_real twist[6], sc_real speed_lim, sc_real qd[6])
{
    sc_ik_limits lim;
    const sc_real scale = c->dls_joint_scale;
    sc_real applied = CM_ONE, jscale = CM_ONE, cap, res[6], dq[6];
    sc_status st;
    unsigned i, k;
    lim.damping = c->p.dls_damping;
    lim.speed_max_m_s = speed_lim;
    lim.rate_max_rad_s = c->p.rate_max_radps;
    lim.joint_speed_scale = scale;
    st = sc_kin_dls_factor(s->jac, &s->metric, lim.damping, &c->work_dls);
    if (st == SC_OK) {
        st = sc_kin_dls_solve(&c->work_dls, c->kin.qd_max_rad_s, &lim, twist, qd, &applied);
    }
    if (st != SC_OK || !(c->p.dls_damping > CM_ZERO)) {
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

/* Friction-aware force directions (docs/controller.md, "Friction"): with
 * Coulomb friction of coefficient mu, contact k pushes the tool with
 * lambda_k (e_k - a_k t_k), t_k the unit direction in which its vertex
 * slides over the surface (the tangential part of the vertex velocity of
 * the twist last commanded, J qd_hold: what the velocity-servoed drives
 * executed during the step this measurement ends), a_k = min(mu, c_t |v_t|
 * / lambda_ref): the regularised Coulomb law, full friction mu lambda once
 * the contact slides faster than mu lambda / c_t, a viscous c_t |v_t|
 * below (lambda_ref: the filtered force of the slot, at least contact_on_n).
 * Writes the force directions into g->col[k][0..2]. Cost: 6 x 6 + k x 20
 * flops. */
static void friction_columns(const sc_ctrl *c, const sense_t *s, const sc_contact cs[SC_CTRL_SLOTS], sc_basis *g)
{
    sc_real tw[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    unsigned i, k;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        for (k = 0; k < 6u; ++k) {
            tw[k] += s->jac->col[i][k] * c->qd_hold[i];
        }
    }
    for (k = 0; k < c->n_slots; ++k) {
        sc_real v[3], vt[3], sp, lref, a;
        const sc_real *e = cs[k].normal;
        sc_v3_cross(tw, s->vertex[k], v);
        sc_v3_axpy(v, CM_ONE, tw + 3, v);
        sc_v3_axpy(v, -sc_v3_dot(v, e), e, vt);
        sp = sc_v3_norm(vt);
        if (!(sp > (sc_real)1e-9)) {
            continue;
        }
        lref = c->lambda_f[k] > c->p.contact_on_n ? c->lambda_f[k] : c->p.contact_on_n;
        a = c->p.friction_damping_n_s_m * sp / lref;
        if (a > c->p.friction_coefficient) {
            a = c->p.friction_coefficient;
        }
        sc_v3_axpy(g->col[k], -a / sp, vt, g->col[k]);
    }
}

static void run_cycle(sc_ctrl *c)
{
    sense_t s;
    sc_real lambda[SC_CTRL_SLOTS] = {CM_ZERO, CM_ZERO, CM_ZERO};
    sc_real twist[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    sc_real qd[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    sc_real residual = CM_ZERO, speed_lim;
    sc_status st;
    unsigned k, n_made = 0;
    int armed_task = (c->state != SC_CTRL_STATE_IDLE || c->taring) && c->state != SC_CTRL_STATE_FAULT;

    /* the model diagnostics are those of this cycle only */
    c->diag.sigma_rad = CM_ZERO;
    c->diag.d1_m = CM_ZERO;
    c->diag.d2_m = CM_ZERO;
    c->diag.basis_n = 0u;
    cm_zero(c->diag.rate, 6u);
    cm_zero(c->diag.twist_cmd_base, 6u);
    cm_zero(c->diag.twist_motion_base, 6u);
    cm_zero(&c->diag.contact_base[0][0], 3u * SC_CTRL_SLOTS);
    st = sense(c, &s);
    if (st != SC_OK) {
        latch(c, SC_CTRL_FAULT_GEOMETRY, st);
        cm_zero(c->qd_hold, 6u);
        return;
    }
    speed_lim = armed_task ? c->speed_max : c->p.speed_max_mps;
    if (!(speed_lim > CM_ZERO)) {
        speed_lim = c->p.speed_max_mps;
    }
    /* tare (IDLE, after ARM) */
    if (c->taring && c->state == SC_CTRL_STATE_IDLE) {
        int still = 1;
        unsigned i;
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            if (!(CM_FABS(c->js.qd_radps[i]) < c->p.tare_speed_max_radps)) {
                still = 0;
            }
        }
        if ((c->ft.sensor_status & (SC_SENSOR_FAULT | SC_SENSOR_SATURATED)) != 0u) {
            latch(c, SC_CTRL_FAULT_SENSOR_FAULT, SC_ERR_RANGE);
            return;
        }
        if (!still) {
            c->tare_count = 0;
            cm_zero(c->tare_sum, 6u);
        } else {
            for (i = 0; i < 6u; ++i) {
                c->tare_sum[i] += s.reading[i] - s.gravity_sensor[i];
            }
            if (++c->tare_count >= c->p.tare_cycles) {
                for (i = 0; i < 6u; ++i) {
                    c->bias[i] = c->tare_sum[i] / (sc_real)c->tare_count;
                }
                c->taring = 0;
                c->diag.tared = 1;
                c->state = SC_CTRL_STATE_ARMED;
                if (c->start_pending) {
                    c->start_pending = 0;
                    begin_motion(c);
                }
                st = sense(c, &s); /* with the new bias */
                if (st != SC_OK) {
                    latch(c, SC_CTRL_FAULT_GEOMETRY, st);
                    return;
                }
            }
        }
    }

    sc_v3_copy(s.tool_point, c->diag.tool_point_base);
    cm_copy6(s.twist_meas, c->diag.twist_meas_base);
    cm_copy6(s.wrench_env, c->diag.wrench_env_base);

    if (c->state != SC_CTRL_STATE_IDLE && c->state != SC_CTRL_STATE_FAULT) {
        if (!supervise(c, &s, speed_lim)) {
            return;
        }
    }
    if (c->enter_pending) {
        enter_state(c, &s);
    }

    /* contact forces of every expected slot */
    if (c->n_slots > 0u && c->state != SC_CTRL_STATE_IDLE && c->state != SC_CTRL_STATE_FAULT) {
        sc_contact cs[SC_CTRL_SLOTS];
        sc_basis g; /* columns 0..n_slots-1 written below */
        if (c->state == SC_CTRL_STATE_ARMED) {
            for (k = 0; k < c->n_slots; ++k) {
                sc_v3_copy(c->normal0[k], c->normal[k]);
            }
        }
        build_contacts(c, &s, cs);
        for (k = 0; k < c->n_slots; ++k) {
            sc_v3_copy(cs[k].normal, g.col[k]);
        }
        if (c->p.friction_coefficient > CM_ZERO) {
            friction_columns(c, &s, cs, &g);
        }
        for (k = 0; k < c->n_slots; ++k) {
            sc_v3_cross(cs[k].point, g.col[k], g.col[k] + 3);
        }
        g.n = c->n_slots;
        st = sc_force_identify(&g, &s.metric, s.wrench_env, lambda, &residual);
        if (st != SC_OK) {
            latch(c, SC_CTRL_FAULT_GEOMETRY, st);
            return;
        }
    } else {
        residual = sc_v3_norm(s.wrench_env);
    }
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        c->diag.force_n[k] = lambda[k];
    }
    c->diag.residual_n = residual;

    /* force limit (after the tare) */
    if (c->state != SC_CTRL_STATE_IDLE && c->state != SC_CTRL_STATE_FAULT) {
        const sc_real nf = (c->n_slots > 0u) ? (sc_real)c->n_slots : CM_ONE;
        int over = !(sc_v3_norm(s.wrench_env) <= c->force_max * nf);
        for (k = 0; k < c->n_slots; ++k) {
            over = over || !(lambda[k] <= c->force_max);
        }
        if (over) {
            latch(c, SC_CTRL_FAULT_FORCE_LIMIT, SC_ERR_RANGE);
            return;
        }
    }

    switch (c->state) {
    case SC_CTRL_STATE_APPROACH:
    case SC_CTRL_STATE_CONTACT: {
        sc_real d[3];
        /* the loops use the contact forces low-passed at force_filter_hz:
         * the sensor also feels the tool's inertia, and through the
         * lever arms of a multi-contact G a fast commanded rotation looks
         * like a large force difference; the filter keeps that feedback
         * well below one at the period's frequency */
        for (k = 0; k < c->n_slots; ++k) {
            c->lambda_f[k] += c->force_alpha * (lambda[k] - c->lambda_f[k]);
            lambda[k] = c->lambda_f[k];
            c->diag.force_n[k] = lambda[k];
        }
        update_made(c, &s, lambda);
        for (k = 0; k < c->n_slots; ++k) {
            n_made += (c->slot_flags[k] & SC_CTRL_SLOT_MADE) ? 1u : 0u;
        }
        if (c->state == SC_CTRL_STATE_APPROACH) {
            sc_v3_sub(s.tool_point, c->start_point, d);
            c->diag.travel_m = sc_v3_norm(d);
            if (!(c->diag.travel_m <= c->travel_max)) {
                latch(c, SC_CTRL_FAULT_TRAVEL_LIMIT, SC_ERR_RANGE);
                return;
            }
            if (n_made == c->n_slots) {
                c->state = SC_CTRL_STATE_CONTACT;
            }
        } else {
            for (k = 0; k < c->n_slots; ++k) {
                if (c->slot_flags[k] & SC_CTRL_SLOT_LOST) {
                    sc_v3_sub(c->lost_ref[k], s.vertex[k], d);
                    if (!(sc_v3_dot(d, c->normal[k]) <= c->p.reapproach_travel_m)) {
                        latch(c, SC_CTRL_FAULT_CONTACT_LOST, SC_ERR_RANGE);
                        return;
                    }
                }
            }
        }
        track_normals(c, &s, lambda, n_made);
        for (k = 0; k < c->n_slots; ++k) {
            if (!(sc_v3_dot(c->normal[k], c->normal0[k]) >= c->cos_deviation)) {
                latch(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_RANGE);
                return;
            }
        }
        if (!contact_twist(c, &s, lambda, twist)) {
            return;
        }
        break;
    }
    case SC_CTRL_STATE_RETRACT: {
        sc_real d[3];
        sc_v3_sub(s.tool_point, c->retract_point, d);
        if (sc_v3_dot(d, c->retract_dir) >= c->p.retract_distance_m) {
            go_idle(c);
        } else {
            sc_real sp = min_r(c->p.retract_speed_mps, speed_lim);
            for (k = 0; k < 3u; ++k) {
                twist[3u + k] = sp * c->retract_dir[k];
            }
            cm_copy6(twist, c->diag.twist_motion_base);
        }
        break;
    }
    default:
        break;
    }

    if (moving_state(c->state)) {
        if (!cm_finite(twist, 6u)) {
            latch(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_NONFINITE_RESULT);
            return;
        }
        st = run_dls(c, &s, twist, speed_lim, qd);
        if (st != SC_OK) {
            latch(c, SC_CTRL_FAULT_GEOMETRY, st);
            return;
        }
        cm_copy6(twist, c->diag.twist_cmd_base);
        /* acceleration limit: move from the last command towards the new one
         * by the largest common fraction that keeps every joint within
         * joint_accel_max_radps2 (a blend of two commands keeps the
         * direction of both; the tool's inertial force stays small). Stops
         * (mode STOP) are never limited. */
        {
            const sc_real dmax = c->p.joint_accel_max_radps2 * c->period_s;
            sc_real frac = CM_ONE;
            unsigned i;
            for (i = 0; i < SC_ARM_JOINTS; ++i) {
                const sc_real dq = CM_FABS(qd[i] - c->qd_hold[i]);
                if (dq * frac > dmax) {
                    frac = dmax / dq;
                }
            }
            for (i = 0; i < SC_ARM_JOINTS; ++i) {
                qd[i] = c->qd_hold[i] + frac * (qd[i] - c->qd_hold[i]);
            }
        }
        cm_copy6(qd, c->qd_hold);
    } else {
        cm_zero(c->qd_hold, 6u);
    }
}

/* ---- output ------------------------------------------------------------ */

static sc_real clampw(sc_real x, sc_real hi)
{
    return cm_clamp(x, -hi, hi);
}

static void fill_diag(sc_ctrl *c)
{
    sc_ctrl_diag *d = &c->diag;
    unsigned k;
    d->state = c->state;
    d->fault = c->fault;
    d->fault_status = c->fault_status;
    d->n_slots = (uint8_t)c->n_slots;
    d->contacts = 0;
    d->model = 0;
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        d->slot_flags[k] = (k < c->n_slots) ? c->slot_flags[k] : (uint8_t)0;
        d->slot_vertex[k] = c->slot_vertex[k];
        d->force_setpoint_n[k] = c->force_sp[k];
        sc_v3_copy(c->normal[k], d->normal_base[k]);
        if (d->slot_flags[k] & SC_CTRL_SLOT_MADE) {
            d->contacts = (uint8_t)(d->contacts | (1u << k));
            ++d->model;
        }
    }
    d->cycle = c->cycle;
    d->crc_errors = c->crc_errors;
    d->counter_errors = c->counter_errors;
    d->range_errors = c->range_errors;
    d->stale_total = c->stale_total;
    d->late_total = c->late_total;
    d->exec_ns = c->exec_ns;
    cm_copy6(c->bias, d->bias_sensor);
}

static uint16_t sat16(uint32_t x)
{
    return (x > 65535u) ? (uint16_t)65535u : (uint16_t)x;
}

/* The snapshot of CTRL_STATUS: the values of this step, clamped to the wire. */
static void status_snapshot(const sc_ctrl *c, sc_proto_ctrl_status *m)
{
    const sc_ctrl_diag *d = &c->diag;
    const uint64_t rx = (uint64_t)c->crc_errors + c->counter_errors + c->range_errors;
    unsigned k;
    memset(m, 0, sizeof *m);
    m->state = c->state;
    m->model = d->model;
    m->fault = c->fault;
    m->contacts = d->contacts;
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        m->force_n[k] = clampw(d->force_n[k], WIRE_FORCE_MAX);
    }
    m->residual_n = cm_clamp(d->residual_n, CM_ZERO, WIRE_RESIDUAL_MAX);
    m->cycle = c->cycle;
    m->rx_errors = sat16(rx > UINT32_MAX ? UINT32_MAX : (uint32_t)rx);
    m->stale = sat16(c->stale_total);
    m->late = sat16(c->late_total);
    m->exec_us = cm_clamp((sc_real)c->exec_ns * (sc_real)1e-3, CM_ZERO, WIRE_EXEC_US_MAX);
    m->travel_m = cm_clamp(d->travel_m, CM_ZERO, WIRE_TRAVEL_MAX);
}

/* The snapshot of CTRL_MODEL. */
static void model_snapshot(const sc_ctrl *c, sc_proto_ctrl_model *m)
{
    const sc_ctrl_diag *d = &c->diag;
    unsigned k, i;
    memset(m, 0, sizeof *m);
    m->sigma_rad = cm_clamp(d->sigma_rad, CM_ZERO, WIRE_SIGMA_MAX);
    m->d1_m = clampw(d->d1_m, WIRE_DIST_MAX);
    m->d2_m = clampw(d->d2_m, WIRE_DIST_MAX);
    for (k = 0; k < 6u; ++k) {
        m->rate[k] = (k < d->basis_n) ? clampw(d->rate[k], WIRE_RATE_MAX) : CM_ZERO;
    }
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        for (i = 0; i < 3u; ++i) {
            m->normal_base[k][i] = clampw(d->normal_base[k][i], WIRE_RATE_MAX);
        }
        m->force_setpoint_n[k] = clampw(d->force_setpoint_n[k], WIRE_FORCE_MAX);
    }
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
 * A state or fault change (or the first step) takes the CTRL_STATUS snapshot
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
static void run_reports(sc_ctrl *c, sc_ctrl_out *out, uint32_t phase)
{
    const int changed = !c->reported_once || c->reported_state != c->state || c->reported_fault != c->fault;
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

sc_status sc_ctrl_step(sc_ctrl *c, sc_ctrl_out *out)
{
    int js_fresh, ft_fresh, moving;
    sc_proto_joint_cmd cmd;
    int16_t qd_raw[6] = {0, 0, 0, 0, 0, 0};
    unsigned i;
    sc_status st;
    if (out != NULL) {
        memset(out, 0, sizeof *out);
    }
    if (c == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (!c->initialised) {
        return SC_ERR_BAD_PARAM;
    }
    ++c->cycle;
    /* 1. freshness */
    js_fresh = c->js_new;
    ft_fresh = c->ft_new && (!c->p.lockstep || c->ft.step == c->js.step);
    c->js_new = 0;
    if (ft_fresh) {
        c->ft_new = 0;
    }
    c->js_stale = js_fresh ? 0u : (c->js_stale < UINT32_MAX ? c->js_stale + 1u : c->js_stale);
    c->ft_stale = ft_fresh ? 0u : (c->ft_stale < UINT32_MAX ? c->ft_stale + 1u : c->ft_stale);
    if ((!js_fresh || !ft_fresh) && c->stale_total < UINT32_MAX) {
        ++c->stale_total;
    }
    if (c->state != SC_CTRL_STATE_FAULT) {
        const int watching = c->state != SC_CTRL_STATE_IDLE || c->taring;
        if ((c->js_seen || watching) && c->js_stale > c->p.stale_cycles) {
            latch(c, SC_CTRL_FAULT_STATE_STALE, SC_ERR_TIMEOUT);
        } else if ((c->ft_seen || watching) && c->ft_stale > c->p.stale_cycles) {
            latch(c, SC_CTRL_FAULT_FT_STALE, SC_ERR_TIMEOUT);
        }
    }
    /* 2..7. the control law, on a fresh joint state (else the last command is held) */
    if (c->state != SC_CTRL_STATE_FAULT && c->js_seen && c->ft_seen && js_fresh) {
        run_cycle(c);
    }
    fill_diag(c);

    /* 8. the command: checked, limited, finite */
    moving = moving_state(c->state);
    memset(&cmd, 0, sizeof cmd);
    cmd.step = c->js.step;
    cmd.mode = moving ? (uint8_t)SC_JOINT_MODE_VELOCITY : (uint8_t)SC_JOINT_MODE_STOP;
    if (!moving) {
        cm_zero(c->qd_residual, 6u);
    } else {
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            const sc_real cap = min_r(c->p.joint_speed_max_radps, c->arm.qd_max_rad_s[i]);
            const sc_real q = c->qd_hold[i];
            if (!isfinite(q) || !(CM_FABS(q) <= cap * (sc_real)1.000001)) {
                latch(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_NONFINITE_RESULT);
                moving = 0;
                break;
            }
            {
                /* the wire carries 1e-4 rad/s steps: round with error
                 * feedback, so the mean command is exact (a small force error
                 * would otherwise sit in the rounding dead band) */
                /* (in wire steps: |r| <= lim_steps <= 32766, an integer, so
                 * the raw value is exact and the encoder needs no scaling) */
                const sc_real lim_steps = CM_FLOOR(min_r(cap, WIRE_QD_MAX) / WIRE_QD_RES);
                const sc_real want = q + c->qd_residual[i];
                const sc_real r = clampw(CM_ROUND(want / WIRE_QD_RES), lim_steps);
                const sc_real qw = r * WIRE_QD_RES;
                c->qd_residual[i] = cm_clamp(want - qw, -WIRE_QD_RES, WIRE_QD_RES);
                cmd.qd_radps[i] = qw;
                qd_raw[i] = (int16_t)r;
            }
        }
        if (!moving) {
            fill_diag(c);
            memset(&cmd, 0, sizeof cmd);
            memset(qd_raw, 0, sizeof qd_raw);
            cmd.step = c->js.step;
            cmd.mode = SC_JOINT_MODE_STOP;
        }
    }
    /* the values are on the wire's grid already (cmd.qd_radps[i] = qd_raw[i]
     * steps): the same frame as sc_proto_encode_joint_cmd(&cmd), unscaled */
    st = sc_proto_encode_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, &out->frame[0]);
    if (st != SC_OK) {
        /* cannot happen for clamped finite values: stop anyway */
        latch(c, SC_CTRL_FAULT_GEOMETRY, st);
        fill_diag(c);
        memset(&cmd, 0, sizeof cmd);
        memset(qd_raw, 0, sizeof qd_raw);
        cmd.step = c->js.step;
        (void)sc_proto_encode_joint_cmd_raw(qd_raw, cmd.step, cmd.mode, c->tx_cmd.next, &out->frame[0]);
    }
    (void)sc_e2e_tx_next(&c->tx_cmd);
    out->n_frames = 1u;
    out->cmd = cmd;
    for (i = 0; i < 6u; ++i) {
        c->diag.qd_cmd[i] = cmd.qd_radps[i];
    }
    c->diag.mode = cmd.mode;
    c->diag.step = cmd.step;
    /* the reports: a fixed share of their encoding on every cycle */
    run_reports(c, out, (c->cycle - 1u) % SC_CTRL_REPORT_CYCLES);
    return SC_OK;
}

sc_status sc_ctrl_stop_frame(sc_ctrl *c, sc_can_frame *frame)
{
    sc_proto_joint_cmd cmd;
    sc_status st;
    if (c == NULL || frame == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(&cmd, 0, sizeof cmd);
    cmd.step = c->js.step;
    cmd.mode = SC_JOINT_MODE_STOP;
    st = sc_proto_encode_joint_cmd(&cmd, c->tx_cmd.next, frame);
    if (st == SC_OK) {
        (void)sc_e2e_tx_next(&c->tx_cmd);
    }
    return st;
}
