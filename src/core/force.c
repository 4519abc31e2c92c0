/* Contact-force identification (see force.h). */
#include "seamctl/force.h"
#include "seamctl/general.h"
#include "seamctl/linalg.h"
#include "internal.h"

/* Wrench in metric coordinates: [F; (M - o x F) / L] (moment about o, scaled). */
static void wrench_to_metric(const sc_metric *m, const sc_real f[6], sc_real fs[6])
{
    sc_real oxf[3];
    sc_v3_cross(m->origin, f, oxf);
    sc_v3_sub(f + 3, oxf, fs + 3);
    sc_v3_scale(fs + 3, SC_ONE / m->length_m, fs + 3);
    sc_v3_copy(f, fs);
}

/* Least squares of fs in two columns (metric coordinates, finite): the
 * same solution and residual as the QR below, from sc_qr2_factor(). */
static sc_status lsq2(const sc_real cols[2][6], const sc_real fs[6], sc_real force_n[], sc_real *residual_n)
{
    sc_qr2 f;
    sc_real b[6], y0, y1, x1, res2 = SC_ZERO;
    unsigned i;
    sc_qr2_factor(cols, &f);
    if (f.rank < 2u) {
        return SC_ERR_DEPENDENT_CONTACTS;
    }
    /* y = Q^T fs and the part of fs outside span(Q), one column at a time */
    y0 = SC_ZERO;
    for (i = 0; i < 6u; ++i) {
        y0 += f.q[0][i] * fs[i];
    }
    y1 = SC_ZERO;
    for (i = 0; i < 6u; ++i) {
        b[i] = fs[i] - y0 * f.q[0][i];
        y1 += f.q[1][i] * b[i];
    }
    for (i = 0; i < 6u; ++i) {
        b[i] -= y1 * f.q[1][i];
        res2 += b[i] * b[i];
    }
    x1 = y1 / f.r11;
    force_n[1u - f.p0] = x1;
    force_n[f.p0] = (y0 - f.r01 * x1) / f.r00;
    res2 = SC_SQRT(res2);
    if (!SC_ISFINITE(force_n[0]) || !SC_ISFINITE(force_n[1]) || !SC_ISFINITE(res2)) {
        force_n[0] = SC_ZERO; /* overflow of a division by a tiny r */
        force_n[1] = SC_ZERO;
        return SC_ERR_NONFINITE_RESULT;
    }
    if (residual_n != 0) {
        *residual_n = res2;
    }
    return SC_OK;
}

sc_status sc_force_identify(const sc_basis *wrench_basis, const sc_metric *metric, const sc_real wrench[6],
                            sc_real force_n[], sc_real *residual_n)
{
    sc_metric m = {SC_DEFAULT_LENGTH_M, {SC_ZERO, SC_ZERO, SC_ZERO}};
    sc_real cols[SC_MAX_DOF][6], fs[6];
    sc_qrs qr;
    unsigned c, n;
    sc_status st;
    if (residual_n != 0) {
        *residual_n = SC_ZERO;
    }
    if (wrench_basis == 0 || force_n == 0) {
        return SC_ERR_NULL_ARG;
    }
    n = wrench_basis->n;
    if (n < 1u || n > SC_MAX_DOF) {
        return SC_ERR_BAD_COUNT;
    }
    sc_zero(force_n, n);
    if (wrench == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (metric != 0) {
        st = sc_metric_check(metric);
        if (st != SC_OK) {
            return st;
        }
        m = *metric;
    }
    for (c = 0; c < n; ++c) {
        wrench_to_metric(&m, wrench_basis->col[c], cols[c]);
    }
    wrench_to_metric(&m, wrench, fs);
    /* No finiteness check before the solve: a non-finite entry of the
     * inputs stays non-finite in the metric columns ([F; (M - o x F) / L]
     * keeps F as it is and M_i with the factor 1/L), and a non-finite column
     * ends the solve in a failed rank test or a non-finite result, both
     * checked; only then are the inputs checked, to name the cause. */
    if (n == 2u) {
        st = lsq2((const sc_real(*)[6])cols, fs, force_n, residual_n);
    } else {
        sc_real res = SC_ZERO;
        sc_qrs_factor((const sc_real(*)[6])cols, n, &qr);
        st = SC_ERR_DEPENDENT_CONTACTS;
        if (qr.rank == n) {
            sc_qrs_lsq(&qr, fs, force_n, &res);
            st = (sc_all_finite(force_n, n) && SC_ISFINITE(res)) ? SC_OK : SC_ERR_NONFINITE_RESULT;
        }
        if (st == SC_OK && residual_n != 0) {
            *residual_n = res;
        }
    }
    if (st != SC_OK) {
        sc_zero(force_n, n);
        if (!sc_basis_finite(wrench_basis) || !sc_all_finite(wrench, 6u)) {
            return SC_ERR_NONFINITE_INPUT;
        }
        if (!sc_all_finite(&cols[0][0], 6u * n) || !sc_all_finite(fs, 6u)) {
            return SC_ERR_NONFINITE_RESULT;
        }
        return st;
    }
    return SC_OK;
}
