/* Damped least-squares position IK (see ik.h). */
#include "ik.h"

#include <math.h>
#include <string.h>

#include "seamctl/linalg.h"
#include "simmath.h"

/* Damped least squares at the body point p (base frame): dq = J^T (J J^T +
 * damping2 I)^-1 b, with J the Jacobian of [w; velocity of p] at q, solved by
 * the core's Cholesky. Returns -1 (dq unwritten) when J J^T + damping2 I is
 * not positive definite. */
static int dls_at_point(const sc_arm *arm, const double q[6], const double p[3], double damping2, const double b[6],
                        double dq[6])
{
    sc_basis jac;
    double jj[6][6], l[6][6], y[6];
    unsigned i, j, k;
    (void)sc_kin_jacobian(arm, q, &jac);
    for (i = 0; i < 6u; ++i) { /* velocity of the point: v + w x p */
        double wxp[3];
        sc_v3_cross(jac.col[i], p, wxp);
        jac.col[i][3] += wxp[0];
        jac.col[i][4] += wxp[1];
        jac.col[i][5] += wxp[2];
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            double s = 0.0;
            for (k = 0; k < 6u; ++k) {
                s += jac.col[k][i] * jac.col[k][j];
            }
            jj[i][j] = s + (i == j ? damping2 : 0.0);
        }
    }
    if (sc_chol_factor6((const double(*)[6])jj, l) != SC_OK) {
        return -1;
    }
    sc_chol_subst6((const double(*)[6])l, b, y);
    for (k = 0; k < 6u; ++k) {
        double s = 0.0;
        for (i = 0; i < 6u; ++i) {
            s += jac.col[k][i] * y[i];
        }
        dq[k] = s;
    }
    return 0;
}

/* Error twist [rotation vector; position error] of the flange w.r.t. target. */
static double pose_error(const sc_arm *arm, const double q[6], const sc_frame *target, double e[6], double *pe,
                         double *re)
{
    sc_frame f;
    double rt[3][3], w[3];
    int i, j;
    (void)sc_kin_fk(arm, q, &f, NULL);
    for (i = 0; i < 3; ++i) { /* rt = R_target R^T */
        for (j = 0; j < 3; ++j) {
            rt[i][j] = target->rot[i][0] * f.rot[j][0] + target->rot[i][1] * f.rot[j][1] +
                       target->rot[i][2] * f.rot[j][2];
        }
    }
    sm_log(SM_C(rt), w);
    e[0] = w[0];
    e[1] = w[1];
    e[2] = w[2];
    e[3] = target->origin[0] - f.origin[0];
    e[4] = target->origin[1] - f.origin[1];
    e[5] = target->origin[2] - f.origin[2];
    *re = sc_v3_norm(e);
    *pe = sc_v3_norm(e + 3);
    return *re + *pe;
}

sc_status sim_ik_solve(const sc_arm *arm, const sc_frame *target, const double seed[SC_ARM_JOINTS], unsigned max_iter,
                       double q_out[SC_ARM_JOINTS], sim_ik_report *report)
{
    double q[6], e[6], pe = 0.0, re = 0.0, err, lambda = 1e-4;
    unsigned it = 0, k;
    if (arm == NULL || target == NULL || seed == NULL || q_out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memcpy(q, seed, sizeof q);
    err = pose_error(arm, q, target, e, &pe, &re);
    while (it < max_iter && !(pe <= SIM_IK_TOL_M && re <= SIM_IK_TOL_RAD)) {
        sc_frame f;
        double dq[6], qn[6], en[6], pen, ren, errn, big = 0.0;
        ++it;
        (void)sc_kin_fk(arm, q, &f, NULL);
        if (dls_at_point(arm, q, f.origin, lambda * lambda, e, dq) != 0) {
            lambda *= 10.0;
            continue;
        }
        for (k = 0; k < 6u; ++k) {
            if (fabs(dq[k]) > big) {
                big = fabs(dq[k]);
            }
        }
        for (k = 0; k < 6u; ++k) {
            qn[k] = q[k] + (big > 0.2 ? dq[k] * 0.2 / big : dq[k]);
        }
        errn = pose_error(arm, qn, target, en, &pen, &ren);
        if (errn < err) {
            memcpy(q, qn, sizeof q);
            memcpy(e, en, sizeof e);
            err = errn;
            pe = pen;
            re = ren;
            if (lambda > 1e-9) {
                lambda *= 0.5;
            }
        } else {
            lambda *= 4.0;
            if (lambda > 1e3) {
                break;
            }
        }
    }
    memcpy(q_out, q, sizeof q);
    if (report != NULL) {
        report->iterations = it;
        report->position_err_m = pe;
        report->rotation_err_rad = re;
    }
    if (!(pe <= SIM_IK_TOL_M && re <= SIM_IK_TOL_RAD)) {
        return SC_ERR_CONTRADICTORY;
    }
    for (k = 0; k < 6u; ++k) {
        if (q[k] < arm->q_min_rad[k] || q[k] > arm->q_max_rad[k]) {
            return SC_ERR_BAD_PARAM;
        }
    }
    return SC_OK;
}

int sim_ik_rates(const sc_arm *arm, const double q[SC_ARM_JOINTS], const double point_flange[3], const double w_base[3],
                 const double v_base[3], double qd[SC_ARM_JOINTS])
{
    sc_frame f;
    double p[3], b[6];
    unsigned i;
    (void)sc_kin_fk(arm, q, &f, NULL);
    sc_frame_point(&f, point_flange, p);
    for (i = 0; i < 3u; ++i) {
        b[i] = w_base[i];
        b[i + 3u] = v_base[i];
    }
    if (dls_at_point(arm, q, p, 1e-8, b, qd) != 0) {
        memset(qd, 0, SC_ARM_JOINTS * sizeof qd[0]);
        return -1;
    }
    return 0;
}
