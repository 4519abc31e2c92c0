/*
 * Contacts: the contact forces of the expected slots (friction-aware force
 * identification), their low-pass, the made/lost hysteresis, the approach
 * travel and re-approach limits, and the on-line tracking of the normals.
 */
#include "ctrl_internal.h"
#include "seamctl/force.h"

/* Time constant of the filtered contact-force rate (s). */
#define LAMBDA_RATE_TAU_S ((sc_real)0.02)
/* Time constant of the stiffness regression's sums (s), and the RMS
 * penetration rate (m/s) below which the sums do not change the estimate. */
#define STIFF_TAU_S ((sc_real)0.1)
#define STIFF_SPEED_MIN_MPS ((sc_real)2e-4)
/* A sample enters the stiffness regression only when its penetration rate
 * is at least this (m/s): at rest the sums would fill with sensor noise. */
#define STIFF_SAMPLE_MIN_MPS ((sc_real)5e-4)
/* The approach's joint-speed ratio is measured only above this tool speed (m/s). */
#define APPROACH_SPEED_MIN_MPS ((sc_real)1e-4)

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
        if (!(sp > (sc_real)1e-9) || (c->state == SC_CTRL_STATE_CONTACT && !(c->slot_flags[k] & SC_CTRL_SLOT_MADE))) {
            /* no sliding, or (CONTACT) no contact: no friction; in APPROACH
             * every slot keeps its column as before (docs/controller.md 4.9) */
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
                sc_v3_copy(c->normal0_base[k], c->diag.normal_base[k]);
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

/* Slot k touches in APPROACH: made at once, its low-pass starting from the
 * unfiltered force `raw`. */
static void touch(sc_ctrl *c, unsigned k, sc_real raw)
{
    c->slot_flags[k] = (uint8_t)(c->slot_flags[k] | SC_CTRL_SLOT_MADE);
    c->above[k] = c->params.contact_on_cycles;
    c->below[k] = 0;
    c->lambda_f_n[k] = raw;
    c->lambda_prev_n[k] = raw;
}

/* Slot k made by the debounce (in CONTACT: a lost slot, or one a program
 * segment touches): its low-pass and its force loop's reference start from
 * its unfiltered force `raw` (the low-pass lags a rising force by its time
 * constant: a reference below the force would press on), and the
 * reference ramps to the set-point (force_ramp_n_per_s). Out of line: once
 * per contact. */
static CTRL_COLD void remade(sc_ctrl *c, unsigned k, sc_real raw)
{
    c->slot_flags[k] = (uint8_t)((c->slot_flags[k] | SC_CTRL_SLOT_MADE) & ~SC_CTRL_SLOT_LOST);
    if (c->state == SC_CTRL_STATE_CONTACT) {
        c->seam_ref_valid = 0; /* the model's contacts changed */
        c->lambda_f_n[k] = raw;
        c->force_ref_n[k] = raw;
        c->ramping = (uint8_t)(c->ramping | (1u << k));
    }
}

/* The force loops' references on their way to the set-points (the slots of
 * c->ramping), force_ramp_n_per_s x period per cycle; a reached one leaves
 * the ramp. Out of line: the steady cycle has none. */
static CTRL_COLD void ramp_references(sc_ctrl *c)
{
    const sc_real step = c->params.force_ramp_n_per_s * c->period_s;
    unsigned k;
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        if ((((unsigned)c->ramping >> k) & 1u) != 0u) {
            const sc_real d = c->force_sp_n[k] - c->force_ref_n[k];
            if (!(step > CM_ZERO) || CM_FABS(d) <= step) {
                c->force_ref_n[k] = c->force_sp_n[k];
                c->ramping = (uint8_t)(c->ramping & ~(1u << k));
            } else {
                c->force_ref_n[k] += (d > CM_ZERO) ? step : -step;
            }
        }
    }
}

/* Hysteresis of the made flags; losses of held slots in CONTACT; the
 * filtered force rate. In APPROACH a slot is made in the first cycle its
 * unfiltered force `raw` passes contact_on_n (the impact cannot wait for a
 * debounce); its low-pass then starts from that force, not from zero. In
 * CONTACT a slot (lost, or not held and touched by the motion) is made by
 * the debounce of its filtered force: the unfiltered identification of a
 * slot without contact swings by more than contact_on_n while the made
 * ones press in (the tool's inertia seen through the lever arms). */
static void update_made(sc_ctrl *c, const ctrl_sense *s, sc_real lambda[SC_CTRL_SLOTS], const sc_real raw[SC_CTRL_SLOTS])
{
    const sc_real alpha = cm_min(CM_ONE, c->period_s / LAMBDA_RATE_TAU_S);
    const int approach = c->state == SC_CTRL_STATE_APPROACH;
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        uint8_t *fl = &c->slot_flags[k];
        if (approach && !(*fl & SC_CTRL_SLOT_MADE) && raw[k] > c->params.contact_on_n) {
            touch(c, k, raw[k]);
            lambda[k] = raw[k];
        } else if (lambda[k] > c->params.contact_on_n) {
            c->below[k] = 0;
            if (c->above[k] < UINT32_MAX) {
                ++c->above[k];
            }
            if (c->above[k] == c->params.contact_on_cycles && !(*fl & SC_CTRL_SLOT_MADE)) {
                /* the debounce is complete: made (once; above keeps counting
                 * while it stays made, and restarts from 0 below contact_off_n) */
                remade(c, k, raw[k]);
                lambda[k] = c->lambda_f_n[k];
            }
        } else if (lambda[k] < c->params.contact_off_n) {
            c->above[k] = 0;
            if (c->below[k] < UINT32_MAX) {
                ++c->below[k];
            }
            if ((*fl & SC_CTRL_SLOT_MADE) && c->below[k] >= c->params.contact_lost_cycles) {
                *fl = (uint8_t)(*fl & ~SC_CTRL_SLOT_MADE);
                c->seam_ref_valid = 0; /* the model's contacts changed */
                if (c->state == SC_CTRL_STATE_CONTACT && (((unsigned)c->hold >> k) & 1u)) {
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

CTRL_STAGE void ctrl_reset_stiffness(sc_ctrl *c, unsigned k)
{
    c->stiffness_n_m[k] = c->stiffness0_n_m;
    c->force_gain_mps_per_n[k] = c->force_gain0_mps_per_n;
    c->diag.stiffness_n_m[k] = c->stiffness0_n_m;
    c->diag.force_gain_mps_per_n[k] = c->force_gain0_mps_per_n;
}

CTRL_STAGE void ctrl_set_stiffness(sc_ctrl *c, unsigned k, sc_real stiffness_n_m)
{
    c->stiffness_n_m[k] = cm_clamp(stiffness_n_m, c->params.stiffness_min_n_m, c->params.stiffness_max_n_m);
    c->force_gain_mps_per_n[k] = (c->force_bandwidth_radps > CM_ZERO)
                                     ? cm_min(c->force_bandwidth_radps / c->stiffness_n_m[k], c->force_gain_max)
                                     : c->params.force_gain_mps_per_n;
    c->diag.stiffness_n_m[k] = c->stiffness_n_m[k];
    c->diag.force_gain_mps_per_n[k] = c->force_gain_mps_per_n[k];
}

/* One sample (x: penetration rate, y: force rate) into slot k's regression;
 * the estimate and the gain when the sums hold enough motion. Out of line:
 * a contact at rest (the steady cycle) takes no samples. */
static CTRL_COLD void stiffness_sample(sc_ctrl *c, unsigned k, sc_real x, sc_real y)
{
    const sc_real beta = c->period_s * (CM_ONE / STIFF_TAU_S);
    c->stiff_sxy[k] += beta * (x * y - c->stiff_sxy[k]);
    c->stiff_sxx[k] += beta * (x * x - c->stiff_sxx[k]);
    if (c->stiff_sxx[k] > STIFF_SPEED_MIN_MPS * STIFF_SPEED_MIN_MPS) {
        ctrl_set_stiffness(c, k, c->stiff_sxy[k] / c->stiff_sxx[k]);
    }
}

/* On-line stiffness of slot k (docs/controller.md, 4.7): the unfiltered
 * force rate y regressed on the penetration rate x = -e . vc (vc: the
 * measured velocity of the vertex centre), both sums low-passed with time
 * constant STIFF_TAU_S; a sample counts only while the slot presses
 * (lambda > contact_off_n), the force loop (or the approach) moved it along
 * its normal last cycle and it did move so (both at least
 * STIFF_SAMPLE_MIN_MPS), and mostly so (|x| >= |vc| / 2: sliding along a slightly wrong normal is
 * not pressing in). The estimate
 * S_xy / S_xx is taken, within its bounds, once S_xx holds more than
 * STIFF_SPEED_MIN_MPS^2 of motion; the ratio of two sums filtered alike is
 * right from the first samples of an impact. Then the slot's gain: the
 * bandwidth over the estimate, capped for the tool's inertia. ~25 flops. */
static void estimate_stiffness(sc_ctrl *c, unsigned k, const sc_real vc[3], sc_real raw)
{
    const sc_real prev = c->lambda_raw_prev_n[k];
    sc_real x;
    c->lambda_raw_prev_n[k] = raw; /* made slots only: a new contact's first, partial sample is left out */
    if (!(CM_FABS(c->normal_speed_cmd_mps[k]) >= STIFF_SAMPLE_MIN_MPS) || !(raw > c->params.contact_off_n) ||
        !(prev > c->params.contact_off_n)) {
        return; /* a contact held at rest (the steady cycle) carries no stiffness information */
    }
    x = -sc_v3_dot(c->normal_base[k], vc);
    if (CM_FABS(x) >= STIFF_SAMPLE_MIN_MPS && (sc_real)4 * x * x >= sc_v3_dot(vc, vc)) {
        stiffness_sample(c, k, x, (raw - prev) * (CM_ONE / c->period_s));
    }
}

/* The force-based normal update of slot k into de (docs/controller.md,
 * 4.3): towards the direction of this contact's force (with several made
 * contacts, what is left after every other slot's identified force),
 * without its component along the sliding velocity vc (Coulomb friction
 * acts along it; `speed` its norm, 0: not sliding). */
static void force_normal_rate(const sc_ctrl *c, const ctrl_sense *s, unsigned k, const sc_real lambda[SC_CTRL_SLOTS],
                              unsigned n_made, const sc_real vc[3], sc_real speed, sc_real gain_f, sc_real de[3])
{
    const sc_real *e = c->normal_base[k];
    sc_real fk[3], fn;
    unsigned j;
    sc_v3_copy(s->wrench_env, fk);
    if (n_made > 1u) {
        for (j = 0; j < c->n_slots; ++j) {
            if (j != k) {
                sc_v3_axpy(fk, -lambda[j], c->normal_base[j], fk);
            }
        }
    }
    if (speed > CM_ZERO) {
        const sc_real fu = sc_v3_dot(fk, vc) / speed;
        sc_v3_axpy(fk, -fu / speed, vc, fk);
    }
    fn = sc_v3_norm(fk);
    if (fn > c->params.contact_on_n) {
        for (j = 0; j < 3u; ++j) {
            de[j] += gain_f * (fk[j] / fn - e[j]);
        }
    }
}

/* On-line normal tracking of the made slots (docs/controller.md, "Normals"),
 * with their stiffness estimates (`raw`: the unfiltered contact forces). */
static void track_normals(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS],
                          const sc_real raw[SC_CTRL_SLOTS], unsigned n_made)
{
    unsigned k;
    for (k = 0; k < c->n_slots; ++k) {
        sc_real *e = c->normal_base[k];
        sc_real vc[3], de[3] = {CM_ZERO, CM_ZERO, CM_ZERO}, speed, gain_f;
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
        estimate_stiffness(c, k, vc, raw[k]);
        sc_v3_axpy(vc, c->lambda_rate_nps[k] / c->stiffness_n_m[k], e, vc);
        speed = sc_v3_norm(vc);
        sliding = speed > c->params.normal_speed_min_mps && speed > CM_ZERO;
        if (sliding && CM_FABS(c->lambda_rate_nps[k]) <= c->params.normal_force_rate_max_nps &&
            CM_FABS(c->normal_speed_cmd_mps[k]) <= c->params.normal_speed_ratio_max * speed) {
            const sc_real inv = CM_ONE / speed;
            const sc_real eu = sc_v3_dot(e, vc) * inv;
            sc_v3_axpy(de, -c->params.normal_gain_vel_per_s * eu * inv, vc, de);
        }
        gain_f = (n_made > 1u)                                            ? c->params.normal_gain_multi_per_s
                 : (!sliding && c->params.normal_gain_rest_per_s > CM_ZERO) ? c->params.normal_gain_rest_per_s
                                                                            : c->params.normal_gain_force_per_s;
        if (gain_f > CM_ZERO) {
            force_normal_rate(c, s, k, lambda, n_made, vc, sliding ? speed : CM_ZERO, gain_f, de);
        }
        sc_v3_axpy(e, c->period_s, de, e);
        if (!(cm_normalise3(e) > (sc_real)0.5)) {
            sc_v3_copy(c->normal0_base[k], e); /* cannot happen with gain * T <= 1; keep a unit vector */
        }
        sc_v3_copy(e, c->diag.normal_base[k]);
    }
}

/* The approach (and re-approach) speed (docs/controller.md, 4.7): the
 * task's, limited so that the force at first contact stays below
 * impact_force_ratio x the set-point on each unmade slot's estimated
 * stiffness k. The force passes contact_on_n at most one period before the
 * cycle that sees it, the new command acts force_delay_cycles later, and
 * the acceleration limit then stops the tool within v^2 / (2 a): the
 * vertex presses in by at most b v + r v^2 / (2 A) with b = (1 + delay) T,
 * A = joint_accel_max_radps2 and r = max |qd_i| / |v| (rad/m, the
 * approach's largest joint speed per tool speed: the limit blends whole
 * commands, so the tool stops at A / r). So v <= the positive root of
 * (r / 2A) v^2 + b v - F / k = 0, F = ratio max(sp, on) - on. ~40 flops
 * and one square root per unmade slot; only while a slot is unmade. In
 * CONTACT (a guarded motion of a program, a re-approach) a slot is made by
 * the debounce of its filtered force: b adds contact_on_cycles periods and
 * the low-pass's time constant 1 / (2 pi force_filter_hz), and the bound
 * aims at half the margin, (1 + ratio) / 2: the filter's lag on a force
 * that rises while the motion is stopped is only approximated by its time
 * constant (on a 2e5 N/m wall the full margin measured 1.6x the set-point). */
static CTRL_COLD void approach_limit(sc_ctrl *c, const ctrl_sense *s)
{
    const sc_real on = c->params.contact_on_n;
    sc_real b = c->period_s * (sc_real)(1u + c->params.force_delay_cycles), ratio = c->params.impact_force_ratio;
    sc_real v = c->approach_speed_mps, vt[3], sp2, qmax = CM_ZERO, a2;
    unsigned k;
    if (c->state == SC_CTRL_STATE_CONTACT) {
        ratio = (sc_real)0.5 * (CM_ONE + ratio);
        b += c->period_s * (sc_real)c->params.contact_on_cycles;
        if (c->params.force_filter_hz > CM_ZERO) {
            b += (sc_real)0.15915494 / c->params.force_filter_hz;
        }
    }
    sc_v3_cross(s->twist_meas, s->tool_point, vt);
    sc_v3_axpy(vt, CM_ONE, s->twist_meas + 3, vt);
    sp2 = sc_v3_dot(vt, vt);
    for (k = 0; k < SC_ARM_JOINTS; ++k) {
        qmax = cm_max(qmax, CM_FABS(c->js.qd_radps[k]));
    }
    if (sp2 > APPROACH_SPEED_MIN_MPS * APPROACH_SPEED_MIN_MPS) {
        c->approach_r_rad_per_m = qmax / CM_SQRT(sp2);
    }
    a2 = c->approach_r_rad_per_m / ((sc_real)2 * c->params.joint_accel_max_radps2);
    for (k = 0; k < c->n_slots; ++k) {
        if (!(c->slot_flags[k] & SC_CTRL_SLOT_MADE)) {
            const sc_real f = (ratio * cm_max(c->force_sp_n[k], on) - on) / c->stiffness_n_m[k];
            /* the positive root, in the form without cancellation */
            v = cm_min(v, (sc_real)2 * f / (b + CM_SQRT(b * b + (sc_real)4 * a2 * f)));
        }
    }
    c->approach_lim_mps = v;
    c->diag.approach_speed_mps = v;
}

CTRL_STAGE int ctrl_contacts_update(sc_ctrl *c, const ctrl_sense *s, sc_real lambda_n[SC_CTRL_SLOTS])
{
    sc_real d[3], raw[SC_CTRL_SLOTS];
    unsigned k, n_made = 0;
    /* the loops use the contact forces low-passed at force_filter_hz:
     * the sensor also feels the tool's inertia, and through the
     * lever arms of a multi-contact G a fast commanded rotation looks
     * like a large force difference; the filter keeps that feedback
     * well below one at the period's frequency */
    for (k = 0; k < c->n_slots; ++k) {
        raw[k] = lambda_n[k];
        c->lambda_f_n[k] += c->force_alpha * (lambda_n[k] - c->lambda_f_n[k]);
        lambda_n[k] = c->lambda_f_n[k];
    }
    update_made(c, s, lambda_n, raw);
    if (c->ramping != 0u) {
        ramp_references(c);
    }
    for (k = 0; k < c->n_slots; ++k) {
        c->diag.force_n[k] = lambda_n[k];
        n_made += (c->slot_flags[k] & SC_CTRL_SLOT_MADE) ? 1u : 0u;
    }
    if (n_made < c->n_slots) {
        approach_limit(c, s);
    }
    if (c->state == SC_CTRL_STATE_APPROACH) {
        sc_v3_sub(s->tool_point, c->start_point_base, d);
        c->diag.travel_m = sc_v3_norm(d);
        if (!(c->diag.travel_m <= c->travel_max_m)) {
            ctrl_fault(c, SC_CTRL_FAULT_TRAVEL_LIMIT, SC_ERR_RANGE);
            return 0;
        }
        unsigned made = 0;
        for (k = 0; k < c->n_slots; ++k) {
            made |= (c->slot_flags[k] & SC_CTRL_SLOT_MADE) ? (1u << k) : 0u;
        }
        if ((made & c->hold) == c->hold) {
            ctrl_fire(c, CTRL_EV_ALL_MADE, SC_CTRL_FAULT_NONE, SC_OK); /* every held slot */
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
    track_normals(c, s, lambda_n, raw, n_made);
    for (k = 0; k < c->n_slots; ++k) {
        if (!(sc_v3_dot(c->normal_base[k], c->normal0_base[k]) >= c->cos_deviation)) {
            ctrl_fault(c, SC_CTRL_FAULT_GEOMETRY, SC_ERR_RANGE);
            return 0;
        }
    }
    return 1;
}
