/* General model of 0..5 vertex-surface contacts (see general.h). */
#include "seamctl/general.h"
#include "seamctl/linalg.h"
#include "seamctl/screw.h"
#include "internal.h"

sc_status sc_metric_default(const sc_contact *c, unsigned k, sc_metric *out)
{
    unsigned i;
    sc_real sum[3] = {SC_ZERO, SC_ZERO, SC_ZERO};
    if (out == 0 || (k > 0u && c == 0)) {
        return SC_ERR_NULL_ARG;
    }
    out->length_m = SC_DEFAULT_LENGTH_M;
    sc_v3_copy(sum, out->origin);
    if (k > SC_MAX_CONTACTS) {
        return SC_ERR_BAD_COUNT;
    }
    for (i = 0; i < k; ++i) {
        sc_v3_add(sum, c[i].point, sum);
    }
    if (k > 0u) {
        sc_v3_scale(sum, SC_ONE / (sc_real)k, sum);
    }
    if (!v3_finite(sum)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    sc_v3_copy(sum, out->origin);
    return SC_OK;
}

sc_status sc_metric_check(const sc_metric *metric)
{
    if (metric == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!SC_ISFINITE(metric->length_m) || !v3_finite(metric->origin)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    if (!(metric->length_m > SC_ZERO)) {
        return SC_ERR_BAD_PARAM;
    }
    return SC_OK;
}

void sc_twist_to_metric(const sc_metric *m, const sc_real t[6], sc_real ts[6])
{
    sc_real wxo[3];
    sc_v3_cross(t, m->origin, wxo);
    sc_v3_add(t + 3, wxo, ts + 3);
    sc_v3_scale(t, m->length_m, ts);
}

void sc_twist_from_metric(const sc_metric *m, const sc_real ts[6], sc_real t[6])
{
    sc_real wxo[3];
    sc_v3_scale(ts, SC_ONE / m->length_m, t);
    sc_v3_cross(t, m->origin, wxo);
    sc_v3_sub(ts + 3, wxo, t + 3);
}

void sc_covector_to_metric(const sc_metric *m, const sc_real row[6], sc_real rs[6])
{
    sc_real oxr[3];
    sc_v3_cross(m->origin, row + 3, oxr);
    sc_v3_sub(row, oxr, rs);
    sc_v3_scale(rs, SC_ONE / m->length_m, rs);
    sc_v3_copy(row + 3, rs + 3);
}

void sc_constraint_rows(const sc_contact *c, unsigned k, const sc_metric *metric, sc_basis *wrench,
                        sc_real a[][6])
{
    unsigned i;
    for (i = 0; i < k; ++i) {
        sc_real row[6];
        /* constraint row [p x e; e]: row . t = e . (v + w x p) */
        sc_v3_cross(c[i].point, c[i].normal, row);
        sc_v3_copy(c[i].normal, row + 3);
        if (wrench != 0) {
            sc_v3_copy(c[i].normal, wrench->col[i]);
            sc_v3_copy(row, wrench->col[i] + 3);
        }
        sc_covector_to_metric(metric, row, a[i]);
    }
}

/* The force-controlled twists from the k constraint rows a (metric
 * coordinates): column i is the least-norm x with a[i] . x = 1 and
 * a[l] . x = 0 for l != i, back in twist coordinates. The rows' small QR
 * (sc_qrs_factor) decides the rank as sc_qr_factor() would; fails with
 * SC_ERR_DEPENDENT_CONTACTS. */
static sc_status normal_twists(sc_real a[SC_MAX_CONTACTS][6], unsigned k, const sc_metric *metric,
                               sc_basis *normal_twist)
{
    sc_qrs f;
    unsigned i;
    sc_qrs_factor((const sc_real(*)[6])a, k, &f);
    if (f.rank < k) {
        return SC_ERR_DEPENDENT_CONTACTS;
    }
    for (i = 0; i < k; ++i) {
        sc_real y[SC_MAX_CONTACTS] = {SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO};
        sc_real x[6];
        y[i] = SC_ONE;
        sc_qrs_solve_transposed(&f, y, x);
        sc_twist_from_metric(metric, x, normal_twist->col[i]);
    }
    return SC_OK;
}

/* The twist space of the k constraint rows a (metric coordinates): the last
 * 6 - k columns of their Householder Q, back in twist coordinates, into
 * twist->col[0..5-k]. Fails with SC_ERR_DEPENDENT_CONTACTS. Not inlined:
 * its QR's frame is then not under normal_twists()'s. */
static SC_NOINLINE sc_status twist_space(sc_real a[SC_MAX_CONTACTS][6], unsigned k, const sc_metric *metric,
                                         sc_basis *twist)
{
    sc_qr qr;
    unsigned j;
    (void)sc_qr_factor(6u, k, a, &qr);
    if (qr.rank < k) {
        return SC_ERR_DEPENDENT_CONTACTS;
    }
    for (j = k; j < 6u; ++j) {
        sc_real q[6];
        (void)sc_qr_q_column(&qr, j, q);
        sc_twist_from_metric(metric, q, twist->col[j - k]);
    }
    return SC_OK;
}

sc_status sc_general_normal_twists(const sc_contact *c, unsigned k, const sc_metric *metric,
                                   sc_basis *normal_twist)
{
    sc_real a[SC_MAX_CONTACTS][6];
    sc_status st;
    if (normal_twist == 0) {
        return SC_ERR_NULL_ARG;
    }
    sc_basis_clear(normal_twist);
    if (metric == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (k > SC_MAX_CONTACTS) {
        return SC_ERR_BAD_COUNT;
    }
    st = sc_contacts_check(c, k);
    if (st == SC_OK) {
        st = sc_metric_check(metric);
    }
    if (st != SC_OK || k == 0u) {
        return st;
    }
    sc_constraint_rows(c, k, metric, 0, a);
    st = normal_twists(a, k, metric, normal_twist);
    if (st != SC_OK) {
        sc_basis_clear(normal_twist);
        return st;
    }
    normal_twist->n = k;
    if (!sc_basis_finite(normal_twist)) {
        sc_basis_clear(normal_twist);
        return SC_ERR_NONFINITE_RESULT;
    }
    return SC_OK;
}

sc_status sc_general_compute(const sc_contact *c, unsigned k, const sc_metric *metric, sc_general *out)
{
    unsigned i, j;
    sc_status st;
    if (out == 0) {
        return SC_ERR_NULL_ARG;
    }
    SC_CLEAR(out);
    if (k > SC_MAX_CONTACTS) {
        return SC_ERR_BAD_COUNT;
    }
    st = sc_contacts_check(c, k);
    if (st != SC_OK) {
        return st;
    }
    if (metric != 0) {
        st = sc_metric_check(metric);
        out->metric = *metric;
    } else {
        st = sc_metric_default(c, k, &out->metric);
    }
    if (st != SC_OK) {
        SC_CLEAR(out);
        return st;
    }
    out->n_contacts = k;
    out->twist.n = 6u - k;
    out->wrench.n = k;
    out->normal_twist.n = k;
    for (i = 0; i < k; ++i) {
        out->contact[i] = c[i];
    }
    if (k == 0u) {
        for (j = 0; j < 6u; ++j) {
            sc_real e[6] = {SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO};
            e[j] = SC_ONE;
            sc_twist_from_metric(&out->metric, e, out->twist.col[j]);
        }
    } else {
        sc_real a[SC_MAX_CONTACTS][6];
        sc_constraint_rows(c, k, &out->metric, &out->wrench, a);
        st = normal_twists(a, k, &out->metric, &out->normal_twist);
        if (st == SC_OK) {
            st = twist_space(a, k, &out->metric, &out->twist);
        }
        if (st != SC_OK) {
            SC_CLEAR(out);
            return st;
        }
    }
    if (!sc_basis_finite(&out->twist) || !sc_basis_finite(&out->wrench) ||
        !sc_basis_finite(&out->normal_twist)) {
        SC_CLEAR(out);
        return SC_ERR_NONFINITE_RESULT;
    }
    return SC_OK;
}

/* Factorise the used columns of up to two bases, in metric coordinates. */
static sc_status factor_bases(const sc_basis *a, const sc_basis *b, const sc_metric *metric, sc_qr *qr,
                              unsigned *ncols)
{
    sc_real cols[2u * SC_MAX_DOF][6];
    sc_metric unit_metric = {SC_ONE, {SC_ZERO, SC_ZERO, SC_ZERO}};
    const sc_metric *m = (metric != 0) ? metric : &unit_metric;
    const sc_basis *set[2];
    unsigned s, c, n = 0u;
    sc_status st = sc_metric_check(m);
    set[0] = a;
    set[1] = b;
    *ncols = 0u;
    if (st != SC_OK) {
        return st;
    }
    for (s = 0; s < 2u; ++s) {
        if (set[s] == 0) {
            continue;
        }
        if (set[s]->n > SC_MAX_DOF) {
            return SC_ERR_BAD_COUNT;
        }
        if (!sc_basis_finite(set[s])) {
            return SC_ERR_NONFINITE_INPUT;
        }
        for (c = 0; c < set[s]->n; ++c) {
            sc_twist_to_metric(m, set[s]->col[c], cols[n]);
            ++n;
        }
    }
    *ncols = n;
    if (n == 0u) {
        return SC_OK;
    }
    if (!sc_all_finite(&cols[0][0], 6u * n)) {
        return SC_ERR_NONFINITE_RESULT;
    }
    return sc_qr_factor(6u, n, cols, qr);
}

/* Rank of a factorisation judged with relative tolerance tol. */
static unsigned rank_with_tol(const sc_qr *qr, sc_real tol)
{
    unsigned k, rank = 0u;
    for (k = 0; k < qr->steps; ++k) {
        const sc_real d = SC_FABS(qr->r[k][k]);
        if (!(d > tol * SC_FABS(qr->r[0][0])) || !(d > SC_ZERO)) {
            break;
        }
        rank = k + 1u;
    }
    return rank;
}

sc_status sc_basis_rank(const sc_basis *b, const sc_metric *metric, unsigned *rank)
{
    sc_qr qr;
    unsigned n;
    sc_status st;
    if (rank == 0) {
        return SC_ERR_NULL_ARG;
    }
    *rank = 0u;
    if (b == 0) {
        return SC_ERR_NULL_ARG;
    }
    st = factor_bases(b, 0, metric, &qr, &n);
    if (st == SC_OK && n > 0u) {
        *rank = qr.rank;
    }
    return st;
}

/* Orthonormal basis (metric coordinates) of the span of b: its rank
 * (tolerance SC_TOL_RANK) and that many columns of Q into q[*n_out..]. */
static sc_status orthonormal_span(const sc_basis *b, const sc_metric *metric, sc_real q[][6], unsigned *n_out)
{
    sc_qr qr;
    unsigned n, c;
    sc_status st = factor_bases(b, 0, metric, &qr, &n);
    if (st != SC_OK || n == 0u) {
        return st;
    }
    for (c = 0; c < qr.rank; ++c) {
        (void)sc_qr_q_column(&qr, c, q[*n_out]);
        ++*n_out;
    }
    return SC_OK;
}

sc_status sc_basis_same_span(const sc_basis *a, const sc_basis *b, const sc_metric *metric,
                             sc_real rel_tol, int *same)
{
    sc_real q[2u * SC_MAX_DOF][6];
    sc_qr qr;
    unsigned ra = 0u, rab = 0u, rb;
    sc_status st;
    const sc_real tol = (rel_tol > SC_ZERO) ? rel_tol : (sc_real)100 * SC_TOL_RANK;
    if (same == 0) {
        return SC_ERR_NULL_ARG;
    }
    *same = 0;
    if (a == 0 || b == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!SC_ISFINITE(rel_tol)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    st = orthonormal_span(a, metric, q, &ra);
    rab = ra;
    if (st == SC_OK) {
        st = orthonormal_span(b, metric, q, &rab);
    }
    if (st != SC_OK) {
        return st;
    }
    rb = rab - ra;
    if (ra != rb) {
        return SC_OK;
    }
    if (rab > 0u) {
        /* both orthonormal: rank of [Qa Qb] is ra iff the spans coincide */
        (void)sc_qr_factor(6u, rab, q, &qr);
        *same = (rank_with_tol(&qr, tol) == ra) ? 1 : 0;
    } else {
        *same = 1; /* two empty spans */
    }
    return SC_OK;
}
