/*
 * The two-point pipeline (pipeline.h) with the seamctl core's public C API,
 * call for call as the controller step (src/ctrl/) makes them in a two-point CONTACT
 * step: sc_kin_prepared_fk_jacobian (arm prepared once, sc_kin_prepare),
 * sc_wrench_to_parent, sc_force_identify, sc_general_normal_twists
 * (force-controlled twists), sc_two_point_compute, the motion twist J2 *
 * rates (in span(J2) by construction, not projected), sc_kin_dls_factor and
 * two sc_kin_dls_solve (the solve and its refinement step).
 */
#include <stdlib.h>
#include <string.h>

#include "pipeline.h"
#include "seamctl/force.h"
#include "seamctl/general.h"
#include "seamctl/kinematics.h"
#include "seamctl/motion.h"
#include "seamctl/screw.h"
#include "seamctl/two_point.h"
#include "seamctl/vec3.h"

struct bp_ours {
    sc_arm arm;
    sc_kin_arm kin;
    sc_frame sensor_flange;
    sc_real tool_point_flange[3], vertex_flange[2][3], com_flange[3];
    sc_real radius, mass, gravity, ft_sign, length, gain, vmax;
    sc_real rates[4];
    sc_ik_limits lim;
};

bp_ours *bp_ours_create(const bp_config *cfg)
{
    bp_ours *o = calloc(1, sizeof *o);
    unsigned i, j;
    if (o == NULL) {
        return NULL;
    }
    sc_arm_ur5e(&o->arm);
    for (i = 0; i < 6u; ++i) {
        o->arm.a_m[i] = cfg->a[i];
        o->arm.d_m[i] = cfg->d[i];
        o->arm.alpha_rad[i] = cfg->alpha[i];
        o->arm.offset_rad[i] = cfg->offset[i];
        o->arm.qd_max_rad_s[i] = cfg->qd_max[i];
    }
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            o->sensor_flange.rot[i][j] = cfg->sensor_rot[i][j];
        }
        o->sensor_flange.origin[i] = cfg->sensor_origin[i];
        o->tool_point_flange[i] = cfg->tool_point_flange[i];
        o->vertex_flange[0][i] = cfg->vertex_flange[0][i];
        o->vertex_flange[1][i] = cfg->vertex_flange[1][i];
        o->com_flange[i] = cfg->com_flange[i];
    }
    for (i = 0; i < 4u; ++i) {
        o->rates[i] = cfg->rates[i];
    }
    o->radius = cfg->vertex_radius;
    o->mass = cfg->mass;
    o->gravity = cfg->gravity;
    o->ft_sign = cfg->ft_sign;
    o->length = cfg->metric_length;
    o->gain = cfg->force_gain;
    o->vmax = cfg->force_speed_max;
    o->lim.damping = cfg->damping;
    o->lim.speed_max_m_s = cfg->speed_max;
    o->lim.rate_max_rad_s = cfg->rate_max;
    o->lim.joint_speed_scale = cfg->joint_speed_scale;
    if (sc_kin_prepare(&o->arm, &o->kin) != SC_OK) {
        free(o);
        return NULL;
    }
    return o;
}

void bp_ours_destroy(bp_ours *o)
{
    free(o);
}

int bp_ours_real_is_double(void)
{
    return sc_real_is_float() == 0;
}

/* p_parent = R p + o */
static void ours_to_parent(const sc_frame *f, const sc_real p[3], sc_real out[3])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        out[i] = f->rot[i][0] * p[0] + f->rot[i][1] * p[1] + f->rot[i][2] * p[2] + f->origin[i];
    }
}

/* out = R^T a */
static void ours_rot_t(const sc_frame *f, const sc_real a[3], sc_real out[3])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        out[i] = f->rot[0][i] * a[0] + f->rot[1][i] * a[1] + f->rot[2][i] * a[2];
    }
}

/* a_in_c = a_in_b composed with b_in_c */
static void ours_compose(const sc_frame *b_in_c, const sc_frame *a_in_b, sc_frame *a_in_c)
{
    unsigned i, j;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            a_in_c->rot[i][j] = b_in_c->rot[i][0] * a_in_b->rot[0][j] + b_in_c->rot[i][1] * a_in_b->rot[1][j] +
                                b_in_c->rot[i][2] * a_in_b->rot[2][j];
        }
    }
    ours_to_parent(b_in_c, a_in_b->origin, a_in_c->origin);
}

static void ours_clamp(sc_real *x, sc_real hi)
{
    *x = (*x > hi) ? hi : ((*x < -hi) ? -hi : *x);
}

int bp_ours_pipeline(const bp_ours *o, const bp_input *in, bp_output *out)
{
    sc_frame flange, sensor;
    sc_basis jac, g;
    sc_contact cs[2];
    sc_two_point two;
    sc_basis nt;
    sc_metric metric;
    sc_kin_dls_factored fac;
    sc_real f_base[3], com_base[3], rel[3], com_s[3], g_s[6], w_s[6], res[6], dq[6], jscale = 1.0;
    sc_status st;
    unsigned i, k;
    memset(out, 0, sizeof *out);
    st = sc_kin_prepared_fk_jacobian(&o->kin, in->q, &flange, &jac);
    if (st != SC_OK) {
        return out->status = (int)st;
    }
    for (i = 0; i < 6u; ++i) {
        for (k = 0; k < 6u; ++k) {
            out->twist_meas[k] += jac.col[i][k] * in->qd[i];
            out->jac[i][k] = jac.col[i][k];
        }
    }
    /* sensor, tool point, gravity on the tool in the sensor frame */
    ours_compose(&flange, &o->sensor_flange, &sensor);
    ours_to_parent(&flange, o->tool_point_flange, out->tool_point);
    f_base[0] = 0.0;
    f_base[1] = 0.0;
    f_base[2] = -o->mass * o->gravity;
    ours_to_parent(&flange, o->com_flange, com_base);
    sc_v3_sub(com_base, sensor.origin, rel);
    ours_rot_t(&sensor, rel, com_s);
    ours_rot_t(&sensor, f_base, g_s);
    sc_v3_cross(com_s, g_s, g_s + 3);
    for (k = 0; k < 6u; ++k) {
        w_s[k] = o->ft_sign * in->wrench_sensor[k] - in->bias[k] - g_s[k];
    }
    sc_wrench_to_parent(&sensor, w_s, out->wrench_env);
    metric.length_m = o->length;
    sc_v3_copy(out->tool_point, metric.origin);
    /* contacts and their forces */
    memset(&g, 0, sizeof g);
    for (k = 0; k < 2u; ++k) {
        sc_real c[3];
        ours_to_parent(&flange, o->vertex_flange[k], c);
        sc_v3_copy(in->normal[k], cs[k].normal);
        sc_v3_axpy(c, -o->radius, in->normal[k], cs[k].point);
        sc_v3_copy(cs[k].point, out->contact[k]);
        sc_v3_copy(cs[k].normal, g.col[k]);
        sc_v3_cross(cs[k].point, cs[k].normal, g.col[k] + 3);
    }
    g.n = 2u;
    st = sc_force_identify(&g, &metric, out->wrench_env, out->lambda, &out->residual);
    /* the contact model, the force-controlled twists */
    if (st == SC_OK) {
        st = sc_general_normal_twists(cs, 2u, &metric, &nt);
    }
    if (st == SC_OK) {
        st = sc_two_point_compute(cs, &two);
    }
    if (st != SC_OK) {
        return out->status = (int)st;
    }
    /* motion part J2 * rates (in span(J2): no projection); force loop */
    for (i = 0; i < 4u; ++i) {
        memcpy(out->basis[i], two.twist.col[i], sizeof out->basis[i]);
        out->rate[i] = o->rates[i];
        for (k = 0; k < 6u; ++k) {
            out->twist_motion[k] += o->rates[i] * two.twist.col[i][k];
        }
    }
    memcpy(out->twist_cmd, out->twist_motion, sizeof out->twist_cmd);
    for (k = 0; k < 2u; ++k) {
        sc_real coef = o->gain * (out->lambda[k] - in->force_sp[k]);
        ours_clamp(&coef, o->vmax);
        memcpy(out->normal_twist[k], nt.col[k], sizeof out->normal_twist[k]);
        for (i = 0; i < 6u; ++i) {
            out->twist_cmd[i] += coef * nt.col[k][i];
        }
    }
    /* DLS on one factorisation, then the refinement step on the residual
     * (src/ctrl/command.c, run_dls) */
    st = sc_kin_dls_factor(&jac, &metric, o->lim.damping, &fac);
    if (st == SC_OK) {
        st = sc_kin_dls_solve(&fac, o->kin.qd_max_rad_s, &o->lim, out->twist_cmd, out->qd_cmd, &out->scale);
    }
    if (st == SC_OK && o->lim.damping > 0.0) {
        for (k = 0; k < 6u; ++k) {
            res[k] = out->scale * out->twist_cmd[k];
            for (i = 0; i < 6u; ++i) {
                res[k] -= jac.col[i][k] * out->qd_cmd[i];
            }
        }
        st = sc_kin_dls_solve(&fac, o->kin.qd_max_rad_s, &o->lim, res, dq, NULL);
    }
    if (st == SC_OK && o->lim.damping > 0.0) {
        for (i = 0; i < 6u; ++i) {
            const sc_real cap = o->lim.joint_speed_scale * o->kin.qd_max_rad_s[i];
            const sc_real a = (out->qd_cmd[i] + dq[i] < 0.0) ? -(out->qd_cmd[i] + dq[i]) : out->qd_cmd[i] + dq[i];
            out->qd_cmd[i] += dq[i];
            if (a * jscale > cap) {
                jscale = cap / a;
            }
        }
        for (i = 0; i < 6u; ++i) {
            out->qd_cmd[i] *= jscale;
        }
    }
    for (i = 0; i < 3u; ++i) {
        for (k = 0; k < 3u; ++k) {
            out->flange_rot[i][k] = flange.rot[i][k];
        }
        out->flange_origin[i] = flange.origin[i];
    }
    return out->status = (int)st;
}

/* the kinematics' outputs: flange rotation, tool point, Jacobian */
static void ours_kin_out(const sc_frame *flange, const sc_real tool_point[3], const sc_basis *jac, bp_kin_output *out)
{
    unsigned i, k;
    for (i = 0; i < 3u; ++i) {
        for (k = 0; k < 3u; ++k) {
            out->tool_rot[i][k] = flange->rot[i][k];
        }
        out->tool_point[i] = tool_point[i];
    }
    for (i = 0; i < 6u; ++i) {
        for (k = 0; k < 6u; ++k) {
            out->jac[i][k] = jac->col[i][k];
        }
    }
}

int bp_ours_fk_jacobian(const bp_ours *o, const double q[6], bp_kin_output *out)
{
    sc_frame flange;
    sc_basis jac;
    sc_real tool_point[3];
    const sc_status st = sc_kin_prepared_fk_jacobian(&o->kin, q, &flange, &jac);
    if (st != SC_OK) {
        return out->status = (int)st;
    }
    ours_to_parent(&flange, o->tool_point_flange, tool_point);
    ours_kin_out(&flange, tool_point, &jac, out);
    return out->status = 0;
}

int bp_ours_kinematics(const bp_ours *o, const double q[6], const double twist[6], bp_kin_output *out)
{
    sc_frame flange;
    sc_basis jac;
    sc_metric metric;
    sc_status st;
    sc_kin_dls_factored fac;
    st = sc_kin_prepared_fk_jacobian(&o->kin, q, &flange, &jac);
    if (st != SC_OK) {
        return out->status = (int)st;
    }
    metric.length_m = o->length;
    ours_to_parent(&flange, o->tool_point_flange, metric.origin);
    st = sc_kin_dls_factor(&jac, &metric, o->lim.damping, &fac);
    if (st == SC_OK) {
        st = sc_kin_dls_solve(&fac, o->kin.qd_max_rad_s, &o->lim, twist, out->qd, &out->scale);
    }
    ours_kin_out(&flange, metric.origin, &jac, out);
    return out->status = (int)st;
}
