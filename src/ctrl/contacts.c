/*
 * Contacts: the contact forces of the expected slots (friction-aware force
 * identification), their low-pass, the made/lost hysteresis, the approach
 * travel and re-approach limits, and the on-line tracking of the normals.
 */
#include "ctrl_internal.h"
#include "seamctl/force.h"

/* Time constant of the filtered contact-force rate (s). */
#define LAMBDA_RATE_TAU_S ((sc_real)0.02)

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
static void friction_columns(const sc_ctrl *c, const ctrl_sense *s, const sc_contact cs[SC_CTRL_SLOTS], sc_basis *g)
{
    sc_real tw[6] = {CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO, CM_ZERO};
    unsigned i, k;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        for (k = 0; k < 6u; ++k) {
            tw[k] += s->jac->col[i][k] * c->qd_hold_radps[i];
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
        lref = c->lambda_f_n[k] > c->params.contact_on_n ? c->lambda_f_n[k] : c->params.contact_on_n;
        a = c->params.friction_damping_n_s_m * sp / lref;
        if (a > c->params.friction_coefficient) {
            a = c->params.friction_coefficient;
        }
        sc_v3_axpy(g->col[k], -a / sp, vt, g->col[k]);
    }
}

CTRL_STAGE int ctrl_identify(sc_ctrl *c, const ctrl_sense *s, sc_real lambda_n[SC_CTRL_SLOTS], sc_real *residual_n)
{
    unsigned k;
    if (c->n_slots > 0u && c->state != SC_CTRL_STATE_IDLE && c->state != SC_CTRL_STATE_FAULT) {
        sc_contact cs[SC_CTRL_SLOTS];
        sc_basis g; /* columns 0..n_slots-1 written below */
        sc_status st;
        if (c->state == SC_CTRL_STATE_ARMED) {
            for (k = 0; k < c->n_slots; ++k) {
                sc_v3_copy(c->normal0_base[k], c->normal_base[k]);
            }
        }
        ctrl_build_contacts(c, s, cs);
        for (k = 0; k < c->n_slots; ++k) {
            sc_v3_copy(cs[k].normal, g.col[k]);
        }
        if (c->params.friction_coefficient > CM_ZERO) {
            friction_columns(c, s, cs, &g);
        }
        for (k = 0; k < c->n_slots; ++k) {
            sc_v3_cross(cs[k].point, g.col[k], g.col[k] + 3);
        }
        g.n = c->n_slots;
        st = sc_force_identify(&g, &s->metric, s->wrench_env, lambda_n, residual_n);
        if (st != SC_OK) {
            ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, st);
            return 0;
        }
    } else {
        *residual_n = sc_v3_norm(s->wrench_env);
    }
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        c->diag.force_n[k] = lambda_n[k];
    }
    c->diag.residual_n = *residual_n;
    return 1;
}

/* Hysteresis of the made flags; slot losses in CONTACT; the filtered force rate. */
static void update_made(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS])
{
    const sc_real alpha = cm_min(CM_ONE, c->period_s / LAMBDA_RATE_TAU_S);
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        uint8_t *fl = &c->slot_flags[k];
        if (lambda[k] > c->params.contact_on_n) {
            c->below[k] = 0;
            if (c->above[k] < UINT32_MAX) {
                ++c->above[k];
            }
            if (c->above[k] >= c->params.contact_on_cycles) {
                *fl = (uint8_t)((*fl | SC_CTRL_SLOT_MADE) & ~SC_CTRL_SLOT_LOST);
            }
        } else if (lambda[k] < c->params.contact_off_n) {
            c->above[k] = 0;
            if (c->below[k] < UINT32_MAX) {
                ++c->below[k];
            }
            if ((*fl & SC_CTRL_SLOT_MADE) && c->below[k] >= c->params.contact_lost_cycles) {
                *fl = (uint8_t)(*fl & ~SC_CTRL_SLOT_MADE);
                if (c->state == SC_CTRL_STATE_CONTACT) {
                    *fl = (uint8_t)(*fl | SC_CTRL_SLOT_LOST);
                    sc_v3_copy(s->vertex[k], c->lost_ref_base[k]);
                }
            }
        } else {
            c->below[k] = 0;
            c->above[k] = 0;
        }
        c->lambda_rate_nps[k] += alpha * ((lambda[k] - c->lambda_prev_n[k]) / c->period_s - c->lambda_rate_nps[k]);
        c->lambda_prev_n[k] = lambda[k];
    }
}

/* On-line normal tracking of the made slots (docs/controller.md, "Normals"). */
static void track_normals(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS], unsigned n_made)
{
    unsigned k, j;
    for (k = 0; k < c->n_slots; ++k) {
        sc_real *e = c->normal_base[k];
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
        if (c->params.contact_stiffness_n_m > CM_ZERO) {
            sc_v3_axpy(vc, c->lambda_rate_nps[k] / c->params.contact_stiffness_n_m, e, vc);
        }
        speed = sc_v3_norm(vc);
        sliding = speed > c->params.normal_speed_min_mps && speed > CM_ZERO;
        if (sliding && CM_FABS(c->lambda_rate_nps[k]) <= c->params.normal_force_rate_max_nps &&
            CM_FABS(c->normal_speed_cmd_mps[k]) <= c->params.normal_speed_ratio_max * speed) {
            const sc_real eu = sc_v3_dot(e, vc) / speed;
            sc_v3_axpy(de, -c->params.normal_gain_vel_per_s * eu / speed, vc, de);
        }
        /* force-based: the direction of this contact's force, without its
         * component along the sliding direction (Coulomb friction) */
        sc_v3_copy(s->wrench_env, fk);
        if (n_made == 1u) {
            gain_f = c->params.normal_gain_force_per_s;
        } else if (c->params.normal_gain_multi_per_s > CM_ZERO) {
            gain_f = c->params.normal_gain_multi_per_s;
            for (j = 0; j < c->n_slots; ++j) {
                if (j != k) {
                    sc_v3_axpy(fk, -lambda[j], c->normal_base[j], fk);
                }
            }
        }
        if (gain_f > CM_ZERO && sliding) {
            const sc_real fu = sc_v3_dot(fk, vc) / speed;
            sc_v3_axpy(fk, -fu / speed, vc, fk);
        }
        if (gain_f > CM_ZERO) {
            const sc_real fn = sc_v3_norm(fk);
            if (fn > c->params.contact_on_n) {
                for (j = 0; j < 3u; ++j) {
                    de[j] += gain_f * (fk[j] / fn - e[j]);
                }
            }
        }
        sc_v3_axpy(e, c->period_s, de, e);
        if (!(cm_normalise3(e) > (sc_real)0.5)) {
            sc_v3_copy(c->normal0_base[k], e); /* cannot happen with gain * T <= 1; keep a unit vector */
        }
    }
}

CTRL_STAGE int ctrl_contacts_update(sc_ctrl *c, const ctrl_sense *s, sc_real lambda_n[SC_CTRL_SLOTS])
{
    sc_real d[3];
    unsigned k, n_made = 0;
    /* the loops use the contact forces low-passed at force_filter_hz:
     * the sensor also feels the tool's inertia, and through the
     * lever arms of a multi-contact G a fast commanded rotation looks
     * like a large force difference; the filter keeps that feedback
     * well below one at the period's frequency */
    for (k = 0; k < c->n_slots; ++k) {
        c->lambda_f_n[k] += c->force_alpha * (lambda_n[k] - c->lambda_f_n[k]);
        lambda_n[k] = c->lambda_f_n[k];
        c->diag.force_n[k] = lambda_n[k];
    }
    update_made(c, s, lambda_n);
    for (k = 0; k < c->n_slots; ++k) {
        n_made += (c->slot_flags[k] & SC_CTRL_SLOT_MADE) ? 1u : 0u;
    }
    if (c->state == SC_CTRL_STATE_APPROACH) {
        sc_v3_sub(s->tool_point, c->start_point_base, d);
        c->diag.travel_m = sc_v3_norm(d);
        if (!(c->diag.travel_m <= c->travel_max_m)) {
            ctrl_fault(c, SC_CTRL_FAULT_TRAVEL_LIMIT, SC_ERR_RANGE);
            return 0;
        }
        if (n_made == c->n_slots) {
            ctrl_fire(c, CTRL_EV_ALL_MADE, SC_CTRL_FAULT_NONE, SC_OK);
        }
    } else {
        for (k = 0; k < c->n_slots; ++k) {
            if (c->slot_flags[k] & SC_CTRL_SLOT_LOST) {
                sc_v3_sub(c->lost_ref_base[k], s->vertex[k], d);
                if (!(sc_v3_dot(d, c->normal_base[k]) <= c->params.reapproach_travel_m)) {
                    ctrl_fault(c, SC_CTRL_FAULT_CONTACT_LOST, SC_ERR_RANGE);
                    return 0;
                }
            }
        }
    }
    track_normals(c, s, lambda_n, n_made);
    for (k = 0; k < c->n_slots; ++k) {
        if (!(sc_v3_dot(c->normal_base[k], c->normal0_base[k]) >= c->cos_deviation)) {
            ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_RANGE);
            return 0;
        }
    }
    return 1;
}
