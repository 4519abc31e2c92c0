/* 6R arm kinematics from DH parameters (see kinematics.h). */
#include "seamctl/kinematics.h"
#include "seamctl/general.h"
#include "seamctl/linalg.h"
#include "internal.h"

#if SC_REAL_IS_FLOAT
#define SC_SIN(x) sinf(x)
#define SC_COS(x) cosf(x)
#else
#define SC_SIN(x) sin(x)
#define SC_COS(x) cos(x)
#endif

#define SC_PI ((sc_real)3.14159265358979323846)

void sc_arm_ur5e(sc_arm *arm)
{
    static const sc_arm ur5e = {
        {(sc_real)0, (sc_real)-0.425, (sc_real)-0.3922, (sc_real)0, (sc_real)0, (sc_real)0},
        {(sc_real)0.1625, (sc_real)0, (sc_real)0, (sc_real)0.1333, (sc_real)0.0997, (sc_real)0.0996},
        {SC_PI / 2, (sc_real)0, (sc_real)0, SC_PI / 2, -SC_PI / 2, (sc_real)0},
        {(sc_real)0, (sc_real)0, (sc_real)0, (sc_real)0, (sc_real)0, (sc_real)0},
        {-2 * SC_PI, -2 * SC_PI, -2 * SC_PI, -2 * SC_PI, -2 * SC_PI, -2 * SC_PI},
        {2 * SC_PI, 2 * SC_PI, 2 * SC_PI, 2 * SC_PI, 2 * SC_PI, 2 * SC_PI},
        {(sc_real)3.14, (sc_real)3.14, (sc_real)3.14, (sc_real)3.14, (sc_real)3.14, (sc_real)3.14},
        {(sc_real)150, (sc_real)150, (sc_real)150, (sc_real)28, (sc_real)28, (sc_real)28},
        {(sc_real)3.761, (sc_real)8.058, (sc_real)2.846, (sc_real)1.37, (sc_real)1.3, (sc_real)0.365},
        /* centres of mass in DH frame i+1, from UR's published dynamics data */
        {{(sc_real)0, (sc_real)-0.02561, (sc_real)0.00193},
         {(sc_real)0.2125, (sc_real)0, (sc_real)0.11336},
         {(sc_real)0.15, (sc_real)0, (sc_real)0.0265},
         {(sc_real)0, (sc_real)-0.0018, (sc_real)0.01634},
         {(sc_real)0, (sc_real)0.0018, (sc_real)0.01634},
         {(sc_real)0, (sc_real)0, (sc_real)-0.001159}},
    };
    if (arm != 0) {
        *arm = ur5e;
    }
}

sc_status sc_arm_check(const sc_arm *arm)
{
    unsigned i;
    if (arm == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!SC_REAL_STRUCT_FINITE(arm)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        if (!(arm->q_min_rad[i] < arm->q_max_rad[i]) || !(arm->qd_max_rad_s[i] > SC_ZERO) ||
            !(arm->torque_max_nm[i] > SC_ZERO) || !(arm->mass_kg[i] > SC_ZERO)) {
            return SC_ERR_BAD_PARAM;
        }
    }
    return SC_OK;
}

/* f <- f * DH(theta, d, a, alpha), with ct, st = cos, sin theta and ca, sa =
 * cos, sin alpha. The DH rotation's last row is [0, sa, ca]. */
static void dh_step_cs(sc_frame *f, sc_real ct, sc_real st, sc_real d, sc_real a, sc_real ca, sc_real sa)
{
    const sc_real r01 = -st * ca, r02 = st * sa, r11 = ct * ca, r12 = -ct * sa;
    const sc_real px = a * ct, py = a * st;
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        const sc_real f0 = f->rot[i][0], f1 = f->rot[i][1], f2 = f->rot[i][2];
        f->origin[i] += f0 * px + f1 * py + f2 * d;
        f->rot[i][0] = f0 * ct + f1 * st;
        f->rot[i][1] = f0 * r01 + f1 * r11 + f2 * sa;
        f->rot[i][2] = f0 * r02 + f1 * r12 + f2 * ca;
    }
}

/* f <- f * DH(theta, d, a, alpha) */
static void dh_step(sc_frame *f, sc_real theta, sc_real d, sc_real a, sc_real alpha)
{
    dh_step_cs(f, SC_COS(theta), SC_SIN(theta), d, a, SC_COS(alpha), SC_SIN(alpha));
}

static const sc_frame identity_frame = {
    {{(sc_real)1, (sc_real)0, (sc_real)0}, {(sc_real)0, (sc_real)1, (sc_real)0}, {(sc_real)0, (sc_real)0, (sc_real)1}},
    {(sc_real)0, (sc_real)0, (sc_real)0}};

sc_status sc_kin_fk(const sc_arm *arm, const sc_real q[SC_ARM_JOINTS], sc_frame *flange, sc_frame links[SC_ARM_JOINTS])
{
    static const sc_frame zero_frame;
    sc_frame f = identity_frame;
    unsigned i;
    if (flange == 0) {
        return SC_ERR_NULL_ARG;
    }
    *flange = zero_frame;
    if (links != 0) {
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            links[i] = zero_frame;
        }
    }
    if (arm == 0 || q == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!sc_all_finite(q, SC_ARM_JOINTS) || !SC_REAL_STRUCT_FINITE(arm)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        dh_step(&f, q[i] + arm->offset_rad[i], arm->d_m[i], arm->a_m[i], arm->alpha_rad[i]);
        if (links != 0) {
            links[i] = f;
        }
    }
    if (!SC_REAL_STRUCT_FINITE(&f)) {
        return SC_ERR_NONFINITE_RESULT;
    }
    *flange = f;
    return SC_OK;
}

sc_status sc_kin_jacobian(const sc_arm *arm, const sc_real q[SC_ARM_JOINTS], sc_basis *jac)
{
    sc_frame flange;
    return sc_kin_fk_jacobian(arm, q, &flange, jac);
}

sc_status sc_kin_fk_jacobian(const sc_arm *arm, const sc_real q[SC_ARM_JOINTS], sc_frame *flange, sc_basis *jac)
{
    static const sc_frame zero_frame;
    sc_frame links[SC_ARM_JOINTS];
    unsigned i;
    sc_status st;
    if (jac == 0 || flange == 0) {
        if (flange != 0) {
            *flange = zero_frame;
        }
        if (jac != 0) {
            sc_basis_clear(jac);
        }
        return SC_ERR_NULL_ARG;
    }
    sc_basis_clear(jac);
    st = sc_kin_fk(arm, q, flange, links);
    if (st != SC_OK) {
        return st;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_frame *fi = (i == 0u) ? &identity_frame : &links[i - 1u];
        const sc_real z[3] = {fi->rot[0][2], fi->rot[1][2], fi->rot[2][2]};
        screw_line(fi->origin, z, jac->col[i]);
    }
    jac->n = SC_ARM_JOINTS;
    return SC_OK;
}

sc_status sc_kin_prepare(const sc_arm *arm, sc_kin_arm *out)
{
    static const sc_kin_arm zero_arm;
    unsigned i;
    sc_status st;
    if (out == 0) {
        return SC_ERR_NULL_ARG;
    }
    *out = zero_arm;
    st = sc_arm_check(arm);
    if (st != SC_OK) {
        return st;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        out->a_m[i] = arm->a_m[i];
        out->d_m[i] = arm->d_m[i];
        out->offset_rad[i] = arm->offset_rad[i];
        out->cos_alpha[i] = SC_COS(arm->alpha_rad[i]);
        out->sin_alpha[i] = SC_SIN(arm->alpha_rad[i]);
        out->qd_max_rad_s[i] = arm->qd_max_rad_s[i];
    }
    return SC_OK;
}

sc_status sc_kin_prepared_fk_jacobian(const sc_kin_arm *k, const sc_real q[SC_ARM_JOINTS], sc_frame *flange,
                                      sc_basis *jac)
{
    static const sc_frame zero_frame;
    sc_frame f = identity_frame;
    unsigned i;
    if (jac == 0 || flange == 0 || k == 0 || q == 0) {
        if (flange != 0) {
            *flange = zero_frame;
        }
        if (jac != 0) {
            sc_basis_clear(jac);
        }
        return SC_ERR_NULL_ARG;
    }
    if (!sc_all_finite(q, SC_ARM_JOINTS)) {
        *flange = zero_frame;
        sc_basis_clear(jac);
        return SC_ERR_NONFINITE_INPUT;
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real z[3] = {f.rot[0][2], f.rot[1][2], f.rot[2][2]};
        sc_real ct, st;
        screw_line(f.origin, z, jac->col[i]);
        sc_sincos(q[i] + k->offset_rad[i], &st, &ct);
        dh_step_cs(&f, ct, st, k->d_m[i], k->a_m[i], k->cos_alpha[i], k->sin_alpha[i]);
    }
    jac->n = SC_ARM_JOINTS;
    if (!SC_REAL_STRUCT_FINITE(&f)) {
        *flange = zero_frame;
        sc_basis_clear(jac);
        return SC_ERR_NONFINITE_RESULT;
    }
    *flange = f;
    return SC_OK;
}

sc_status sc_kin_dls_factor(const sc_basis *jac, const sc_metric *metric, sc_real damping,
                            sc_kin_dls_factored *out)
{
    static const sc_kin_dls_factored zero_factored;
    sc_real a[6][6];
    unsigned i, j, r;
    sc_status st;
    if (out == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (jac == 0 || metric == 0) {
        *out = zero_factored;
        return SC_ERR_NULL_ARG;
    }
    if (jac->n != SC_ARM_JOINTS) {
        *out = zero_factored;
        return SC_ERR_BAD_COUNT;
    }
    st = sc_metric_check(metric);
    if (st == SC_OK && !(damping >= SC_ZERO)) {
        st = SC_ISFINITE(damping) ? SC_ERR_BAD_PARAM : SC_ERR_NONFINITE_INPUT;
    }
    if (st != SC_OK) {
        *out = zero_factored;
        return st;
    }
    out->metric = *metric;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        sc_twist_to_metric(metric, jac->col[i], out->js[i]);
    }
    /* A = Js Js^T + lambda^2 I (6 x 6, lower triangle; sc_chol_factor reads
     * no more) */
    for (r = 0; r < 6u; ++r) {
        sc_real s;
        for (j = 0; j < r; ++j) {
            s = SC_ZERO;
            for (i = 0; i < SC_ARM_JOINTS; ++i) {
                s += out->js[i][r] * out->js[i][j];
            }
            a[r][j] = s;
        }
        s = damping * damping;
        for (i = 0; i < SC_ARM_JOINTS; ++i) {
            s += out->js[i][r] * out->js[i][r];
        }
        a[r][r] = s;
    }
    /* A finite iff its diagonal is: a non-finite entry of jac (or of Js)
     * makes the sum of squares a[r][r] infinite or NaN, and with a finite
     * diagonal |a[r][j]| <= sqrt(a[r][r] a[j][j]) (Cauchy-Schwarz) */
    {
        const sc_real diag[6] = {a[0][0], a[1][1], a[2][2], a[3][3], a[4][4], a[5][5]};
        if (!sc_all_finite(diag, 6u)) {
            *out = zero_factored;
            return SC_ERR_NONFINITE_INPUT;
        }
    }
    st = sc_chol_factor(6u, (const sc_real(*)[6])a, out->l);
    if (st != SC_OK) {
        *out = zero_factored;
    }
    return st;
}

sc_status sc_kin_dls_solve(const sc_kin_dls_factored *f, const sc_real qd_max_rad_s[SC_ARM_JOINTS],
                           const sc_ik_limits *limits, const sc_real twist[6], sc_real qdot[SC_ARM_JOINTS],
                           sc_real *scale_out)
{
    sc_real ts[6], y[6];
    sc_real scale = SC_ONE, vn, wn, jscale = SC_ONE;
    unsigned i, r;
    if (scale_out != 0) {
        *scale_out = SC_ZERO;
    }
    if (qdot == 0) {
        return SC_ERR_NULL_ARG;
    }
    sc_zero(qdot, SC_ARM_JOINTS);
    if (f == 0 || qd_max_rad_s == 0 || limits == 0 || twist == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!sc_all_finite(twist, 6u)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    if (!(limits->speed_max_m_s > SC_ZERO) || !(limits->rate_max_rad_s > SC_ZERO) ||
        !(limits->joint_speed_scale > SC_ZERO) || !(limits->joint_speed_scale <= SC_ONE) ||
        !SC_ISFINITE(limits->speed_max_m_s) || !SC_ISFINITE(limits->rate_max_rad_s)) {
        return SC_ERR_BAD_PARAM;
    }
    sc_twist_to_metric(&f->metric, twist, ts);
    /* Cartesian limits, keeping the direction */
    wn = sc_v3_norm(twist);
    vn = sc_v3_norm(ts + 3);
    if (wn > limits->rate_max_rad_s) {
        scale = limits->rate_max_rad_s / wn;
    }
    if (vn * scale > limits->speed_max_m_s) {
        scale = limits->speed_max_m_s / vn;
    }
    for (r = 0; r < 6u; ++r) {
        ts[r] *= scale;
    }
    sc_chol_subst(6u, (const sc_real(*)[6])f->l, ts, y);
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_real lim = limits->joint_speed_scale * qd_max_rad_s[i];
        sc_real s = SC_ZERO;
        for (r = 0; r < 6u; ++r) {
            s += f->js[i][r] * y[r];
        }
        qdot[i] = s;
        if (SC_FABS(s) * jscale > lim) {
            jscale = lim / SC_FABS(s);
        }
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        qdot[i] *= jscale;
    }
    scale *= jscale;
    if (!sc_all_finite(qdot, SC_ARM_JOINTS)) {
        sc_zero(qdot, SC_ARM_JOINTS);
        return SC_ERR_NONFINITE_RESULT;
    }
    if (scale_out != 0) {
        *scale_out = scale;
    }
    return SC_OK;
}

sc_status sc_kin_dls(const sc_arm *arm, const sc_basis *jac, const sc_metric *metric,
                     const sc_ik_limits *limits, const sc_real twist[6], sc_real qdot[SC_ARM_JOINTS],
                     sc_real *scale_out)
{
    sc_kin_dls_factored fac;
    sc_status st;
    if (scale_out != 0) {
        *scale_out = SC_ZERO;
    }
    if (qdot == 0) {
        return SC_ERR_NULL_ARG;
    }
    sc_zero(qdot, SC_ARM_JOINTS);
    if (arm == 0 || jac == 0 || metric == 0 || limits == 0 || twist == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (jac->n != SC_ARM_JOINTS) {
        return SC_ERR_BAD_COUNT;
    }
    st = sc_metric_check(metric);
    if (st == SC_OK) {
        st = sc_arm_check(arm);
    }
    if (st != SC_OK) {
        return st;
    }
    if (!sc_basis_finite(jac) || !sc_all_finite(twist, 6u) || !SC_REAL_STRUCT_FINITE(limits)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    if (!(limits->damping >= SC_ZERO) || !(limits->speed_max_m_s > SC_ZERO) ||
        !(limits->rate_max_rad_s > SC_ZERO) || !(limits->joint_speed_scale > SC_ZERO) ||
        !(limits->joint_speed_scale <= SC_ONE)) {
        return SC_ERR_BAD_PARAM;
    }
    st = sc_kin_dls_factor(jac, metric, limits->damping, &fac);
    if (st != SC_OK) {
        return st;
    }
    return sc_kin_dls_solve(&fac, arm->qd_max_rad_s, limits, twist, qdot, scale_out);
}
