/* Fixed-size Householder QR with column pivoting (see linalg.h). */
#include "seamctl/linalg.h"
#include "internal.h"

sc_status sc_qr_factor(unsigned m, unsigned n, sc_real a[][6], sc_qr *qr)
{
    unsigned k, c, r;
    if (qr == 0 || a == 0) {
        return SC_ERR_NULL_ARG;
    }
    /* only the parts for this m x n are initialised and ever read */
    qr->rows = 0u;
    qr->cols = 0u;
    qr->rank = 0u;
    qr->steps = 0u;
    if (m < 1u || m > 6u || n < 1u || n > SC_QR_MAX_COLS) {
        return SC_ERR_BAD_COUNT;
    }
    qr->rows = m;
    qr->cols = n;
    qr->steps = (m < n) ? m : n;
    for (c = 0; c < n; ++c) {
        qr->perm[c] = c;
        for (r = 0; r < m; ++r) {
            qr->r[c][r] = a[c][r];
        }
    }
    for (k = 0; k < qr->steps; ++k) {
        unsigned best = k;
        sc_real best_norm2 = (sc_real)-1;
        sc_real alpha, x0, sgn;
        sc_real *v = qr->v[k];
        qr->beta[k] = SC_ZERO;
        /* pivot: remaining column of largest norm below row k */
        for (c = k; c < n; ++c) {
            sc_real s = SC_ZERO;
            for (r = k; r < m; ++r) {
                s += qr->r[c][r] * qr->r[c][r];
            }
            if (s > best_norm2) {
                best_norm2 = s;
                best = c;
            }
        }
        if (best != k) {
            const unsigned tp = qr->perm[k];
            qr->perm[k] = qr->perm[best];
            qr->perm[best] = tp;
            for (r = 0; r < m; ++r) {
                const sc_real t = qr->r[k][r];
                qr->r[k][r] = qr->r[best][r];
                qr->r[best][r] = t;
            }
        }
        alpha = SC_SQRT(best_norm2);
        if (!(alpha > SC_ZERO)) {
            for (r = 0; r < m; ++r) {
                v[r] = SC_ZERO; /* column already zero: identity reflector */
            }
            continue;
        }
        x0 = qr->r[k][k];
        sgn = (x0 < SC_ZERO) ? (sc_real)-1 : SC_ONE;
        for (r = 0; r < m; ++r) {
            v[r] = (r < k) ? SC_ZERO : qr->r[k][r];
        }
        v[k] = x0 + sgn * alpha;
        qr->beta[k] = SC_ONE / (alpha * (alpha + SC_FABS(x0)));
        qr->r[k][k] = -sgn * alpha;
        for (r = k + 1u; r < m; ++r) {
            qr->r[k][r] = SC_ZERO;
        }
        for (c = k + 1u; c < n; ++c) {
            sc_real tau = SC_ZERO;
            for (r = k; r < m; ++r) {
                tau += v[r] * qr->r[c][r];
            }
            tau *= qr->beta[k];
            for (r = k; r < m; ++r) {
                qr->r[c][r] -= tau * v[r];
            }
        }
    }
    /* numerical rank: diagonal of a column-pivoted R is non-increasing */
    for (k = 0; k < qr->steps; ++k) {
        const sc_real d = SC_FABS(qr->r[k][k]);
        if (!(d > SC_TOL_RANK * SC_FABS(qr->r[0][0])) || !(d > SC_ZERO)) {
            break;
        }
        qr->rank = k + 1u;
    }
    return SC_OK;
}

unsigned sc_qr_set_rank(sc_qr *qr, sc_real abs_tol)
{
    unsigned k;
    qr->rank = 0u;
    for (k = 0; k < qr->steps; ++k) {
        const sc_real d = SC_FABS(qr->r[k][k]);
        if (!(d > abs_tol) || !(d > SC_ZERO)) {
            break;
        }
        qr->rank = k + 1u;
    }
    return qr->rank;
}

static void apply_reflector(const sc_qr *qr, unsigned k, sc_real x[6])
{
    unsigned r;
    sc_real tau = SC_ZERO;
    for (r = k; r < qr->rows; ++r) {
        tau += qr->v[k][r] * x[r];
    }
    tau *= qr->beta[k];
    for (r = k; r < qr->rows; ++r) {
        x[r] -= tau * qr->v[k][r];
    }
}

void sc_qr_apply_q(const sc_qr *qr, sc_real x[6])
{
    unsigned k;
    for (k = qr->steps; k-- > 0u;) {
        apply_reflector(qr, k, x);
    }
}

void sc_qr_apply_qt(const sc_qr *qr, sc_real x[6])
{
    unsigned k;
    for (k = 0; k < qr->steps; ++k) {
        apply_reflector(qr, k, x);
    }
}

sc_status sc_qr_q_column(const sc_qr *qr, unsigned j, sc_real out[6])
{
    unsigned r;
    for (r = 0; r < 6u; ++r) {
        out[r] = SC_ZERO;
    }
    if (j >= qr->rows) {
        return SC_ERR_BAD_INDEX;
    }
    out[j] = SC_ONE;
    sc_qr_apply_q(qr, out);
    return SC_OK;
}

sc_status sc_qr_lsq(const sc_qr *qr, const sc_real b[6], sc_real x[], sc_real *residual)
{
    sc_real y[6], xp[6];
    unsigned i, l;
    const unsigned n = qr->cols;
    for (i = 0; i < n; ++i) {
        x[i] = SC_ZERO;
    }
    if (residual != 0) {
        *residual = SC_ZERO;
    }
    if (qr->rank < n) {
        return SC_ERR_SINGULAR;
    }
    for (i = 0; i < 6u; ++i) {
        y[i] = (i < qr->rows) ? b[i] : SC_ZERO;
    }
    sc_qr_apply_qt(qr, y);
    for (i = n; i-- > 0u;) {
        sc_real s = y[i];
        for (l = i + 1u; l < n; ++l) {
            s -= qr->r[l][i] * xp[l];
        }
        xp[i] = s / qr->r[i][i];
    }
    for (i = 0; i < n; ++i) {
        x[qr->perm[i]] = xp[i];
    }
    if (residual != 0) {
        sc_real s = SC_ZERO;
        for (i = n; i < qr->rows; ++i) {
            s += y[i] * y[i];
        }
        *residual = SC_SQRT(s);
    }
    return SC_OK;
}

void sc_qr_solve_transposed(const sc_qr *qr, const sc_real y[], sc_real x[6], sc_real *residual)
{
    sc_real z[6] = {SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO, SC_ZERO};
    sc_real res2 = SC_ZERO;
    unsigned i, l;
    for (i = 0; i < qr->cols; ++i) {
        sc_real s = y[qr->perm[i]];
        const unsigned lim = (i < qr->rank) ? i : qr->rank;
        for (l = 0; l < lim; ++l) {
            s -= qr->r[i][l] * z[l];
        }
        if (i < qr->rank) {
            z[i] = s / qr->r[i][i];
        } else {
            res2 += s * s;
        }
    }
    sc_qr_apply_q(qr, z);
    for (i = 0; i < 6u; ++i) {
        x[i] = (i < qr->rows) ? z[i] : SC_ZERO;
    }
    if (residual != 0) {
        *residual = SC_SQRT(res2);
    }
}

/* Straight-line: the 21 entries of the lower triangle stay in registers
 * (no loop, no index arithmetic); row by row, each entry from the rows above
 * in the textbook loop's order (column by column, sums from k = 0 up). */
sc_status sc_chol_factor6(const sc_real a[6][6], sc_real l[6][6])
{
    sc_real l00, l10, l11, l20, l21, l22, l30, l31, l32, l33, l40, l41, l42, l43, l44, l50, l51, l52, l53, l54,
        d;
    d = a[0][0];
    if (!(d > SC_ZERO)) {
        return SC_ERR_SINGULAR;
    }
    l00 = SC_SQRT(d);
    l10 = a[1][0] / l00;
    l20 = a[2][0] / l00;
    l30 = a[3][0] / l00;
    l40 = a[4][0] / l00;
    l50 = a[5][0] / l00;
    d = a[1][1] - l10 * l10;
    if (!(d > SC_ZERO)) {
        return SC_ERR_SINGULAR;
    }
    l11 = SC_SQRT(d);
    l21 = (a[2][1] - l20 * l10) / l11;
    l31 = (a[3][1] - l30 * l10) / l11;
    l41 = (a[4][1] - l40 * l10) / l11;
    l51 = (a[5][1] - l50 * l10) / l11;
    d = a[2][2] - l20 * l20 - l21 * l21;
    if (!(d > SC_ZERO)) {
        return SC_ERR_SINGULAR;
    }
    l22 = SC_SQRT(d);
    l32 = (a[3][2] - l30 * l20 - l31 * l21) / l22;
    l42 = (a[4][2] - l40 * l20 - l41 * l21) / l22;
    l52 = (a[5][2] - l50 * l20 - l51 * l21) / l22;
    d = a[3][3] - l30 * l30 - l31 * l31 - l32 * l32;
    if (!(d > SC_ZERO)) {
        return SC_ERR_SINGULAR;
    }
    l33 = SC_SQRT(d);
    l43 = (a[4][3] - l40 * l30 - l41 * l31 - l42 * l32) / l33;
    l53 = (a[5][3] - l50 * l30 - l51 * l31 - l52 * l32) / l33;
    d = a[4][4] - l40 * l40 - l41 * l41 - l42 * l42 - l43 * l43;
    if (!(d > SC_ZERO)) {
        return SC_ERR_SINGULAR;
    }
    l44 = SC_SQRT(d);
    l54 = (a[5][4] - l50 * l40 - l51 * l41 - l52 * l42 - l53 * l43) / l44;
    d = a[5][5] - l50 * l50 - l51 * l51 - l52 * l52 - l53 * l53 - l54 * l54;
    if (!(d > SC_ZERO)) {
        return SC_ERR_SINGULAR;
    }
    l[0][0] = l00;
    l[1][0] = l10;
    l[1][1] = l11;
    l[2][0] = l20;
    l[2][1] = l21;
    l[2][2] = l22;
    l[3][0] = l30;
    l[3][1] = l31;
    l[3][2] = l32;
    l[3][3] = l33;
    l[4][0] = l40;
    l[4][1] = l41;
    l[4][2] = l42;
    l[4][3] = l43;
    l[4][4] = l44;
    l[5][0] = l50;
    l[5][1] = l51;
    l[5][2] = l52;
    l[5][3] = l53;
    l[5][4] = l54;
    l[5][5] = SC_SQRT(d);
    return SC_OK;
}

/* Straight-line: forward substitution y = l^-1 b, then back substitution
 * x = l^-T y, in the textbook loops' order. */
void sc_chol_subst6(const sc_real l[6][6], const sc_real b[6], sc_real x[6])
{
    const sc_real y0 = b[0] / l[0][0];
    const sc_real y1 = (b[1] - l[1][0] * y0) / l[1][1];
    const sc_real y2 = (b[2] - l[2][0] * y0 - l[2][1] * y1) / l[2][2];
    const sc_real y3 = (b[3] - l[3][0] * y0 - l[3][1] * y1 - l[3][2] * y2) / l[3][3];
    const sc_real y4 = (b[4] - l[4][0] * y0 - l[4][1] * y1 - l[4][2] * y2 - l[4][3] * y3) / l[4][4];
    const sc_real y5 = (b[5] - l[5][0] * y0 - l[5][1] * y1 - l[5][2] * y2 - l[5][3] * y3 - l[5][4] * y4) / l[5][5];
    const sc_real x5 = y5 / l[5][5];
    const sc_real x4 = (y4 - l[5][4] * x5) / l[4][4];
    const sc_real x3 = (y3 - l[4][3] * x4 - l[5][3] * x5) / l[3][3];
    const sc_real x2 = (y2 - l[3][2] * x3 - l[4][2] * x4 - l[5][2] * x5) / l[2][2];
    const sc_real x1 = (y1 - l[2][1] * x2 - l[3][1] * x3 - l[4][1] * x4 - l[5][1] * x5) / l[1][1];
    x[0] = (y0 - l[1][0] * x1 - l[2][0] * x2 - l[3][0] * x3 - l[4][0] * x4 - l[5][0] * x5) / l[0][0];
    x[1] = x1;
    x[2] = x2;
    x[3] = x3;
    x[4] = x4;
    x[5] = x5;
}
