/* Motion specification (see motion.h; paper Sect. 2.5 and 3.5). */
#include "seamctl/motion.h"
#include "seamctl/general.h"
#include "seamctl/linalg.h"
#include "internal.h"

/* Metric to use: the caller's (checked) or the default about the origin. */
static sc_status pick_metric(const sc_metric *metric, sc_metric *out)
{
    if (metric == 0) {
        out->length_m = SC_DEFAULT_LENGTH_M;
        out->origin[0] = out->origin[1] = out->origin[2] = SC_ZERO;
        return SC_OK;
    }
    *out = *metric;
    return sc_metric_check(metric);
}

/* Check a basis and factorise it in metric coordinates (6 x n, n >= 1). */
static sc_status factor_basis(const sc_basis *basis, const sc_metric *m, sc_qr *qr)
{
    sc_real cols[SC_MAX_DOF][6];
    unsigned c;
    for (c = 0; c < basis->n; ++c) {
        sc_twist_to_metric(m, basis->col[c], cols[c]);
    }
    if (!sc_all_finite(&cols[0][0], 6u * basis->n)) {
        return SC_ERR_NONFINITE_RESULT;
    }
    (void)sc_qr_factor(6u, basis->n, cols, qr);
    return (qr->rank < basis->n) ? SC_ERR_DEPENDENT_BASIS : SC_OK;
}

static sc_status check_basis(const sc_basis *basis)
{
    if (basis == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (basis->n > SC_MAX_DOF) {
        return SC_ERR_BAD_COUNT;
    }
    return sc_basis_finite(basis) ? SC_OK : SC_ERR_NONFINITE_INPUT;
}

/* Zero a twist and n coordinates (qdot may be NULL). */
static void clear_outputs(sc_real twist[6], sc_real qdot[], unsigned n)
{
    if (twist != 0) {
        sc_zero(twist, 6u);
    }
    if (qdot != 0) {
        sc_zero(qdot, n);
    }
}

/* Finish: twist from metric coordinates, its coordinates in the basis, and
 * the final finite check. */
static sc_status finish(const sc_metric *m, const sc_qr *qr, unsigned n, const sc_real ts[6],
                        sc_real twist[6], sc_real qdot[])
{
    sc_real q[SC_MAX_DOF] = {SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO};
    unsigned c;
    sc_twist_from_metric(m, ts, twist);
    if (n > 0u) {
        (void)sc_qr_lsq(qr, ts, q, 0);
    }
    if (!sc_all_finite(twist, 6u) || !sc_all_finite(q, n)) {
        clear_outputs(twist, qdot, n);
        return SC_ERR_NONFINITE_RESULT;
    }
    if (qdot != 0) {
        for (c = 0; c < n; ++c) {
            qdot[c] = q[c];
        }
    }
    return SC_OK;
}

sc_status sc_motion_global(const sc_basis *basis, const sc_real qdot[], sc_real twist[6])
{
    unsigned c, r;
    sc_status st;
    if (twist == 0) {
        return SC_ERR_NULL_ARG;
    }
    sc_zero(twist, 6u);
    st = check_basis(basis);
    if (st != SC_OK) {
        return st;
    }
    if (basis->n > 0u && qdot == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!sc_all_finite(qdot, basis->n)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    for (c = 0; c < basis->n; ++c) {
        for (r = 0; r < 6u; ++r) {
            twist[r] += qdot[c] * basis->col[c][r];
        }
    }
    if (!sc_all_finite(twist, 6u)) {
        sc_zero(twist, 6u);
        return SC_ERR_NONFINITE_RESULT;
    }
    return SC_OK;
}

sc_status sc_motion_project(const sc_basis *basis, const sc_metric *metric, const sc_real desired[6],
                            sc_real twist[6], sc_real qdot[])
{
    sc_metric m;
    sc_qr qr;
    sc_real ds[6], want[6];
    unsigned r;
    sc_status st = check_basis(basis);
    const unsigned n = (st == SC_OK) ? basis->n : 0u;
    if (desired != 0) {
        for (r = 0; r < 6u; ++r) {
            want[r] = desired[r]; /* twist may alias desired */
        }
    }
    clear_outputs(twist, qdot, n);
    if (st != SC_OK) {
        return st;
    }
    if (twist == 0 || desired == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!sc_all_finite(want, 6u)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    st = pick_metric(metric, &m);
    if (st != SC_OK) {
        return st;
    }
    if (n == 0u) {
        return SC_OK; /* no freedom: the projection is zero */
    }
    st = factor_basis(basis, &m, &qr);
    if (st != SC_OK) {
        return st;
    }
    sc_twist_to_metric(&m, want, ds);
    sc_qr_apply_qt(&qr, ds);
    for (r = n; r < 6u; ++r) {
        ds[r] = SC_ZERO;
    }
    sc_qr_apply_q(&qr, ds);
    return finish(&m, &qr, n, ds, twist, qdot);
}

sc_status sc_motion_local(const sc_basis *basis, const sc_local_spec *spec, const sc_metric *metric,
                          sc_real twist[6], sc_real qdot[])
{
    sc_motion_local_scratch work;
    return sc_motion_local_work(basis, spec, metric, &work, twist, qdot);
}

sc_status sc_motion_local_work(const sc_basis *basis, const sc_local_spec *spec, const sc_metric *metric,
                               sc_motion_local_scratch *work, sc_real twist[6], sc_real qdot[])
{
    sc_metric m;
    sc_real (*const rows)[6] = (work != 0) ? work->rows : 0; /* set-point covectors, metric coordinates */
    sc_real y[SC_MOTION_MAX_SETPOINTS];
    sc_real b_cols[SC_MAX_DOF][6];
    sc_real z[6], ts[6], res, ynorm2 = SC_ZERO, rownorm_max = SC_ZERO;
    unsigned nsp = 0u, c, bit, r, col;
    sc_status st = check_basis(basis);
    const unsigned n = (st == SC_OK) ? basis->n : 0u;
    clear_outputs(twist, qdot, n);
    if (st != SC_OK) {
        return st;
    }
    if (twist == 0 || spec == 0 || work == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (spec->n_contacts > SC_MAX_CONTACTS) {
        return SC_ERR_BAD_COUNT;
    }
    st = pick_metric(metric, &m);
    if (st != SC_OK) {
        return st;
    }
    for (c = 0; c < spec->n_contacts; ++c) {
        const sc_frame *f = &spec->task_frame[c];
        if (spec->mask[c] > 0x3Fu) {
            return SC_ERR_BAD_INDEX;
        }
        if (!SC_REAL_STRUCT_FINITE(f) || !sc_all_finite(spec->value[c], 6u)) {
            return SC_ERR_NONFINITE_INPUT;
        }
        for (bit = 0; bit < 6u; ++bit) {
            sc_real row[6], axis[3];
            if ((spec->mask[c] & (1u << bit)) == 0u) {
                continue;
            }
            axis[0] = f->rot[0][bit % 3u];
            axis[1] = f->rot[1][bit % 3u];
            axis[2] = f->rot[2][bit % 3u];
            if (bit < 3u) {
                /* angular velocity component: axis . w */
                sc_v3_copy(axis, row);
                row[3] = row[4] = row[5] = SC_ZERO;
            } else {
                /* velocity of the tool point at the frame origin: axis . (v + w x o) */
                sc_v3_cross(f->origin, axis, row);
                sc_v3_copy(axis, row + 3);
            }
            sc_covector_to_metric(&m, row, rows[nsp]);
            {
                const sc_real rn = SC_SQRT(rows[nsp][0] * rows[nsp][0] + rows[nsp][1] * rows[nsp][1] +
                                           rows[nsp][2] * rows[nsp][2] + rows[nsp][3] * rows[nsp][3] +
                                           rows[nsp][4] * rows[nsp][4] + rows[nsp][5] * rows[nsp][5]);
                rownorm_max = (rn > rownorm_max) ? rn : rownorm_max;
            }
            y[nsp] = spec->value[c][bit];
            ynorm2 += y[nsp] * y[nsp];
            ++nsp;
        }
    }
    if (nsp == 0u) {
        return SC_OK; /* everything is a don't-care: the least twist is zero */
    }
    if (!sc_all_finite(&rows[0][0], 6u * nsp)) {
        return SC_ERR_NONFINITE_RESULT;
    }
    /* independent set-points: rank of S */
    (void)sc_qr_factor(6u, nsp, rows, &work->qr_s);
    if (work->qr_s.rank > n) {
        return SC_ERR_OVERSPECIFIED;
    }
    st = factor_basis(basis, &m, &work->qr_basis);
    if (st != SC_OK) {
        return st;
    }
    /* orthonormal basis B of the twist space (metric coordinates) */
    for (col = 0; col < n; ++col) {
        (void)sc_qr_q_column(&work->qr_basis, col, b_cols[col]);
    }
    /* (S B)^T, n x nsp, row by row in place of S (each row of S is read only
     * for its own row of (S B)^T) */
    for (r = 0; r < nsp; ++r) {
        sc_real sb[6];
        for (col = 0; col < 6u; ++col) {
            sc_real s = SC_ZERO;
            unsigned i;
            if (col < n) {
                for (i = 0; i < 6u; ++i) {
                    s += rows[r][i] * b_cols[col][i];
                }
            }
            sb[col] = s;
        }
        for (col = 0; col < 6u; ++col) {
            rows[r][col] = sb[col];
        }
    }
    /* least-norm z with (S B) z = y. B is orthonormal, so a set-point row
     * that is (numerically) orthogonal to the twist space gives a column of
     * rounding noise; judge the rank against the size of the rows, not
     * against the largest surviving column. */
    (void)sc_qr_factor(n, nsp, rows, &work->qr_s);
    (void)sc_qr_set_rank(&work->qr_s, SC_TOL_RANK * rownorm_max);
    sc_qr_solve_transposed(&work->qr_s, y, z, &res);
    if (!(res <= SC_TOL_CONSISTENT * SC_SQRT(ynorm2))) {
        return SC_ERR_CONTRADICTORY;
    }
    for (r = 0; r < 6u; ++r) {
        ts[r] = SC_ZERO;
        for (col = 0; col < n; ++col) {
            ts[r] += b_cols[col][r] * z[col];
        }
    }
    return finish(&m, &work->qr_basis, n, ts, twist, qdot);
}

sc_status sc_motion_from_distance_rates(const sc_distances *dist, const sc_real ddot[], sc_real qdot[])
{
    sc_real a[4][6];
    sc_real b[6] = {SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO};
    sc_qr qr;
    unsigned r, c, n;
    sc_status st;
    if (dist == 0 || ddot == 0 || qdot == 0) {
        if (qdot != 0 && dist != 0 && dist->n <= 4u) {
            sc_zero(qdot, dist->n);
        }
        return SC_ERR_NULL_ARG;
    }
    n = dist->n;
    if (n < 1u || n > 4u) {
        return SC_ERR_BAD_COUNT;
    }
    sc_zero(qdot, n);
    if (!SC_REAL_STRUCT_FINITE(&dist->value) || !SC_REAL_STRUCT_FINITE(&dist->rate) || !sc_all_finite(ddot, n)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    for (c = 0; c < n; ++c) {
        for (r = 0; r < 6u; ++r) {
            a[c][r] = (r < n) ? dist->rate[r][c] : SC_ZERO;
        }
    }
    for (r = 0; r < n; ++r) {
        b[r] = ddot[r];
    }
    (void)sc_qr_factor(n, n, a, &qr);
    st = sc_qr_lsq(&qr, b, qdot, 0);
    if (st == SC_OK && !sc_all_finite(qdot, n)) {
        st = SC_ERR_NONFINITE_RESULT;
    }
    if (st != SC_OK) {
        sc_zero(qdot, n);
    }
    return st;
}
