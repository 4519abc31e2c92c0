/*
 * Task programs (docs/controller.md, "Programs"): up to SC_CTRL_SEGMENTS
 * segments, each a motion specification, the slots it holds, the force
 * set-points and up to SC_PROTO_CONDITIONS stop conditions. Received with
 * TASK_SEGMENT and TASK_MOTION (segment = index + 1) before ARM, checked at
 * ARM (one named error per field), run in CONTACT: a condition acts in the
 * cycle in which it holds, and the next segment's motion and set-points
 * apply in that same cycle.
 */
#include <string.h>
#include "ctrl_internal.h"

/* The slot mask of the armed task's slots. */
static uint8_t all_slots(const sc_ctrl *c)
{
    return (uint8_t)((1u << c->n_slots) - 1u);
}

/* The check of one condition of segment `i`. */
static CTRL_COLD sc_program_error check_condition(const sc_ctrl *c, const sc_proto_condition *q)
{
    const unsigned n = c->n_slots;
    switch (q->kind) {
    case SC_COND_NONE:
        return SC_PROGRAM_NONE;
    case SC_COND_MADE:
    case SC_COND_LOST:
        if (q->arg >= n) {
            return SC_PROGRAM_ARG;
        }
        break;
    case SC_COND_FORCE_ABOVE:
    case SC_COND_FORCE_BELOW:
        if (q->arg >= 2u * SC_FORCE_AXIS_MOMENT && (q->arg < SC_FORCE_AXIS_SLOT || (unsigned)q->arg - SC_FORCE_AXIS_SLOT >= n)) {
            return SC_PROGRAM_ARG;
        }
        if (!cm_finite(&q->value, 1u)) {
            return SC_PROGRAM_VALUE;
        }
        break;
    case SC_COND_DISTANCE:
    case SC_COND_RESIDUAL:
        if (!(q->value > CM_ZERO)) {
            return SC_PROGRAM_VALUE;
        }
        break;
    case SC_COND_CYCLES:
        if (!(q->value >= CM_ONE) || q->value != (sc_real)(uint32_t)q->value) {
            return SC_PROGRAM_VALUE;
        }
        break;
    default:
        return SC_PROGRAM_KIND;
    }
    if (q->action > SC_THEN_FAULT) {
        return SC_PROGRAM_ACTION;
    }
    if (q->action == SC_THEN_JUMP && q->target >= c->program_len) {
        return SC_PROGRAM_TARGET;
    }
    return SC_PROGRAM_NONE;
}

/* The check of segment `g`. */
static CTRL_COLD sc_program_error check_segment(const sc_ctrl *c, const sc_ctrl_segment *g)
{
    const sc_proto_task_motion *mo = &g->motion;
    unsigned k;
    if (!g->have) {
        return SC_PROGRAM_MISSING;
    }
    if (mo->mode > SC_MOTION_MODE_DISTANCES) {
        return SC_PROGRAM_MODE;
    }
    if (mo->mode == SC_MOTION_MODE_LOCAL && mo->mask != 0u && mo->slot >= c->n_slots) {
        return SC_PROGRAM_SLOT;
    }
    if (mo->mask > 63u || (mo->mode == SC_MOTION_MODE_DISTANCES && (mo->mask >> 4) != 0u)) {
        return SC_PROGRAM_MASK;
    }
    if ((g->end.hold & (uint8_t)~all_slots(c)) != 0u) {
        return SC_PROGRAM_HOLD;
    }
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        if (!(g->end.force_n[k] >= CM_ZERO) || (k < c->n_slots && !(g->end.force_n[k] <= c->force_max_n))) {
            return SC_PROGRAM_FORCE;
        }
    }
    for (k = 0; k < SC_PROTO_CONDITIONS; ++k) {
        const sc_program_error e = check_condition(c, &g->end.cond[k]);
        if (e != SC_PROGRAM_NONE) {
            return e;
        }
    }
    return SC_PROGRAM_NONE;
}

CTRL_STAGE CTRL_COLD sc_status ctrl_program_check(sc_ctrl *c)
{
    unsigned i;
    c->diag.program_error = SC_PROGRAM_NONE;
    c->diag.program_error_segment = SC_CTRL_NO_SEGMENT;
    c->hold = all_slots(c);
    if (c->program_len > SC_CTRL_SEGMENTS) {
        c->diag.program_error = SC_PROGRAM_LENGTH;
        return SC_ERR_BAD_CONFIG;
    }
    for (i = 0; i < c->program_len; ++i) {
        const sc_program_error e = check_segment(c, &c->program[i]);
        if (e != SC_PROGRAM_NONE) {
            c->diag.program_error = (uint8_t)e;
            c->diag.program_error_segment = (uint8_t)i;
            return SC_ERR_BAD_CONFIG;
        }
    }
    if (c->program_len > 0u) {
        c->hold = c->program[0].end.hold;
    }
    c->diag.hold = c->hold;
    return SC_OK;
}

CTRL_STAGE CTRL_COLD void ctrl_clear_motion(sc_ctrl *c)
{
    memset(c->motion_mask, 0, sizeof c->motion_mask);
    memset(c->motion_value, 0, sizeof c->motion_value);
}

CTRL_STAGE CTRL_COLD void ctrl_program_reset(sc_ctrl *c)
{
    const int program = c->program_len > 0u && c->program_len <= SC_CTRL_SEGMENTS;
    if (program) {
        /* a task with a program: no live motion left from an earlier task or
         * program, and the approach presses towards segment 0's set-points */
        /* memcpy: the loop of these copies between fields of one struct becomes a memmove */
        const size_t n = c->n_slots * sizeof c->force_sp_n[0];
        ctrl_clear_motion(c);
        memcpy(c->force_sp_n, c->program[0].end.force_n, n);
        memcpy(c->force_ref_n, c->program[0].end.force_n, n);
        memcpy(c->diag.force_setpoint_n, c->program[0].end.force_n, n);
    }
    c->segment = SC_CTRL_NO_SEGMENT;
    c->hold = program ? c->program[0].end.hold : all_slots(c);
    c->diag.segment = SC_CTRL_NO_SEGMENT;
    c->diag.hold = c->hold;
    c->diag.segment_event = 0u;
    c->diag.segment_cycles = 0u;
    c->diag.segment_path_m = CM_ZERO;
}

/* Enter segment i: its motion specification replaces the live one, its
 * set-points the live ones; a held slot that is not made is re-approached
 * along its normal (as a lost contact), a slot no longer held is no longer
 * re-approached. */
static CTRL_COLD void enter_segment(sc_ctrl *c, const ctrl_sense *s, unsigned i)
{
    const sc_ctrl_segment *g = &c->program[i];
    const unsigned mode = g->motion.mode;
    const unsigned slot = (mode == SC_MOTION_MODE_LOCAL) ? g->motion.slot : 0u;
    unsigned k;
    c->segment = (uint8_t)i;
    c->segment_cycles = 0u;
    c->segment_path_m = CM_ZERO;
    c->seam_ref_valid = 0; /* a distance target refers to the segment's own start */
    sc_v3_copy(s->tool_point, c->segment_prev_base);
    c->motion_mode = (uint8_t)mode;
    ctrl_clear_motion(c);
    if (slot < SC_CTRL_SLOTS) {
        c->motion_mask[mode][slot] = g->motion.mask;
        memcpy(c->motion_value[mode][slot], g->motion.value, sizeof g->motion.value);
    }
    c->hold = g->end.hold;
    for (k = 0; k < c->n_slots; ++k) {
        if (c->force_sp_n[k] != g->end.force_n[k]) {
            c->ramping = (uint8_t)(c->ramping | (1u << k)); /* from the reference in use to the new set-point */
        }
        c->force_sp_n[k] = g->end.force_n[k];
        c->diag.force_setpoint_n[k] = g->end.force_n[k];
        if ((((unsigned)c->hold >> k) & 1u) == 0u) {
            /* not held: not re-approached; made, it is released (the motion may leave it) */
            c->slot_flags[k] = (uint8_t)(c->slot_flags[k] & ~SC_CTRL_SLOT_LOST);
            if (c->slot_flags[k] & SC_CTRL_SLOT_MADE) {
                c->slot_flags[k] = (uint8_t)(c->slot_flags[k] | SC_CTRL_SLOT_RELEASED);
            }
        } else if (c->slot_flags[k] & SC_CTRL_SLOT_MADE) {
            c->slot_flags[k] = (uint8_t)(c->slot_flags[k] & ~SC_CTRL_SLOT_RELEASED); /* held again: in the model */
        } else if (!(c->slot_flags[k] & SC_CTRL_SLOT_LOST)) {
            c->slot_flags[k] = (uint8_t)(c->slot_flags[k] | SC_CTRL_SLOT_LOST);
            sc_v3_copy(s->vertex[k], c->lost_ref_base[k]);
        }
    }
    c->diag.segment = c->segment;
    c->diag.hold = c->hold;
}

/* The value a FORCE_* condition watches: the environment's force (axes
 * 0..2), its moment about the tool point (3..5), a slot's contact force. */
static CTRL_COLD sc_real force_axis(const ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS], unsigned axis)
{
    sc_real m[3];
    if (axis < SC_FORCE_AXIS_MOMENT) {
        return s->wrench_env[axis];
    }
    if (axis < 2u * SC_FORCE_AXIS_MOMENT) {
        /* wrench_env's moment is about the base origin: m_tp = m - p x f */
        sc_v3_cross(s->tool_point, s->wrench_env, m);
        return s->wrench_env[axis] - m[axis - SC_FORCE_AXIS_MOMENT];
    }
    return lambda[axis - SC_FORCE_AXIS_SLOT];
}

/* 1 when condition q holds this cycle. */
static CTRL_COLD int holds(const sc_ctrl *c, const ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS], sc_real residual,
                 const sc_proto_condition *q)
{
    switch (q->kind) {
    case SC_COND_MADE:
        return (c->slot_flags[q->arg] & SC_CTRL_SLOT_MADE) != 0;
    case SC_COND_LOST:
        return (c->slot_flags[q->arg] & SC_CTRL_SLOT_MADE) == 0;
    case SC_COND_FORCE_ABOVE:
        return force_axis(s, lambda, q->arg) >= q->value;
    case SC_COND_FORCE_BELOW:
        return force_axis(s, lambda, q->arg) <= q->value;
    case SC_COND_DISTANCE:
        return c->segment_path_m >= q->value;
    case SC_COND_CYCLES:
        return (sc_real)c->segment_cycles >= q->value;
    case SC_COND_RESIDUAL:
        return residual >= q->value;
    default:
        return 0;
    }
}

CTRL_STAGE CTRL_COLD int ctrl_program_step(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS],
                                           sc_real residual)
{
    const sc_ctrl_segment *g;
    sc_real d[3];
    unsigned j;
    if (c->segment == SC_CTRL_NO_SEGMENT) {
        enter_segment(c, s, 0u); /* its entry cycle, like every segment's, is cycle 0 */
    } else {
        /* one more cycle of the segment's motion done (CYCLES N: after N of them) */
        if (c->segment_cycles < UINT32_MAX) {
            ++c->segment_cycles;
        }
        sc_v3_sub(s->tool_point, c->segment_prev_base, d);
        c->segment_path_m += sc_v3_norm(d);
        sc_v3_copy(s->tool_point, c->segment_prev_base);
    }
    g = &c->program[c->segment];
    for (j = 0; j < c->n_slots; ++j) {
        /* a released slot that let go joins the model when it touches again */
        if ((c->slot_flags[j] & (SC_CTRL_SLOT_RELEASED | SC_CTRL_SLOT_MADE)) == SC_CTRL_SLOT_RELEASED) {
            c->slot_flags[j] = (uint8_t)(c->slot_flags[j] & ~SC_CTRL_SLOT_RELEASED);
            c->seam_ref_valid = 0; /* the model's contacts changed */
        }
    }
    c->diag.segment_cycles = c->segment_cycles;
    c->diag.segment_path_m = c->segment_path_m;
    for (j = 0; j < SC_PROTO_CONDITIONS; ++j) {
        const sc_proto_condition *q = &g->end.cond[j];
        if (q->kind == SC_COND_NONE || !holds(c, s, lambda, residual, q)) {
            continue;
        }
        c->diag.segment_event = (uint8_t)(q->kind | (j << 4) | ((unsigned)q->action << 6));
        switch (q->action) {
        case SC_THEN_NEXT:
            if (c->segment + 1u < c->program_len) {
                enter_segment(c, s, c->segment + 1u);
                return 1;
            }
            break; /* the last segment's NEXT: the program is done, retract */
        case SC_THEN_JUMP:
            enter_segment(c, s, q->target);
            return 1;
        case SC_THEN_FAULT:
            ctrl_fault(c, SC_CTRL_FAULT_CONDITION, SC_ERR_RANGE);
            return 0;
        default:
            break;
        }
        ctrl_fire(c, CTRL_EV_RETRACT, SC_CTRL_FAULT_NONE, SC_OK);
        return 0;
    }
    return 1;
}
