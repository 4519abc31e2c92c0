/*
 * The task at ARM: TASK_CONFIG, TASK_NORMAL and the set-points received so
 * far are validated and copied to the armed fields the cycle uses.
 */
#include <string.h>
#include "ctrl_internal.h"

static unsigned popcount8(unsigned x)
{
    unsigned n = 0, i;
    for (i = 0; i < 8u; ++i) {
        n += (x >> i) & 1u;
    }
    return n;
}

CTRL_STAGE CTRL_COLD sc_status ctrl_task_arm(sc_ctrl *c)
{
    const sc_proto_task_config *t = &c->task;
    unsigned k, v, slot;
    sc_real n;
    c->diag.program_error = SC_PROGRAM_NONE;
    c->diag.program_error_segment = SC_CTRL_NO_SEGMENT;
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
    c->force_max_n = cm_min(t->force_max_n, c->params.force_max_n);
    c->speed_max_mps = cm_min(t->speed_max_mps, c->params.speed_max_mps);
    c->travel_max_m = cm_min(t->travel_max_m, c->params.travel_max_m);
    sc_v3_copy(t->approach_dir_base, c->approach_dir_base);
    n = cm_normalise3(c->approach_dir_base);
    c->approach_speed_mps = t->approach_speed_mps;
    if (t->model > 0u) {
        if (!(n >= (sc_real)0.5) || !(t->approach_speed_mps > CM_ZERO) || t->approach_speed_mps > c->speed_max_mps ||
            !(t->travel_max_m > CM_ZERO)) {
            return SC_ERR_BAD_CONFIG;
        }
    } else if (!(n >= (sc_real)0.5)) {
        cm_zero(c->approach_dir_base, 3u); /* free motion: no approach, retract straight to IDLE */
    }
    slot = 0;
    for (v = 0; v < 8u; ++v) {
        if (((unsigned)t->vertices >> v) & 1u) {
            if (v >= c->tool.n_vertices) {
                return SC_ERR_BAD_CONFIG;
            }
            c->diag.slot_vertex[slot] = (uint8_t)v;
            c->slot_vertex[slot++] = (uint8_t)v;
        }
    }
    c->n_slots = t->model;
    c->base_i = t->base_i;
    memset(c->normal0_base, 0, sizeof c->normal0_base);
    for (k = 0; k < c->n_slots; ++k) {
        const sc_proto_task_normal *m = &c->normal_msg[k];
        if (!c->normal_valid[k] || m->vertex != c->slot_vertex[k]) {
            return SC_ERR_BAD_CONFIG;
        }
        sc_v3_copy(m->normal_base, c->normal0_base[k]);
        n = cm_normalise3(c->normal0_base[k]);
        if (!(n >= (sc_real)0.9) || !(n <= (sc_real)1.1)) {
            return SC_ERR_BAD_CONFIG;
        }
        if (!(c->force_sp_n[k] <= c->force_max_n)) {
            return SC_ERR_BAD_CONFIG;
        }
    }
    return ctrl_program_check(c);
}
