/**
 * @file linalg.h
 * @brief Fixed-size Householder QR with column pivoting for matrices of at
 *        most 6 rows and SC_QR_MAX_COLS columns.
 *
 * Every matrix the core factorises has at most six rows (twist, wrench or
 * constraint space). The factorisation takes exactly min(rows, cols)
 * Householder steps (no iteration, no convergence test), chooses at each step
 * the remaining column of largest norm, and sets the numerical rank to the
 * number of diagonal entries of R with |R_ii| > SC_TOL_RANK * |R_00|
 * (and > 0). Storage is column-major: `a[c][r]` is row r of column c.
 */
#ifndef SEAMCTL_LINALG_H
#define SEAMCTL_LINALG_H

#include "seamctl/core.h"

/** Maximum number of columns of a factorised matrix (6 components x 5 contacts). */
#define SC_QR_MAX_COLS 30u

/** A Householder QR factorisation `A P = Q R`. Caller-owned; ~1.8 KiB as double. */
typedef struct {
    unsigned rows;                  /**< m, 1..6 */
    unsigned cols;                  /**< n, 1..SC_QR_MAX_COLS */
    unsigned rank;                  /**< numerical rank, 0..min(m, n) */
    unsigned steps;                 /**< min(m, n) reflectors */
    unsigned perm[SC_QR_MAX_COLS];  /**< column j of A P is column perm[j] of A */
    sc_real r[SC_QR_MAX_COLS][6];   /**< R, column-major (upper part), pivoted order */
    sc_real v[6][6];                /**< Householder vectors, v[k][0..m-1] */
    sc_real beta[6];                /**< reflector k is I - beta[k] v[k] v[k]^T */
} sc_qr;

/**
 * Factorise the m x n matrix `a` (column-major, a[c][r]); `a` is read, never
 * written (it is not const only because C99 cannot pass a non-const 2-D array
 * to a const one without a cast).
 * @retval SC_ERR_NULL_ARG   a or qr NULL
 * @retval SC_ERR_BAD_COUNT  m not in 1..6 or n not in 1..SC_QR_MAX_COLS
 * Cost: at most 6 steps of O(m n) each, ~2 m n min(m,n) flops; <= ~2200 flops.
 * Input is assumed finite (callers check); the result is finite then.
 */
sc_status sc_qr_factor(unsigned m, unsigned n, sc_real a[][6], sc_qr *qr);

/**
 * Re-judge the numerical rank against an absolute threshold: sets and
 * returns qr->rank = the number of leading |R_ii| > abs_tol (and > 0). Used
 * where the scale that matters is not |R_00| (e.g. rows known to have unit
 * size). Cost: at most 6 comparisons. Cannot fail on a valid qr.
 */
unsigned sc_qr_set_rank(sc_qr *qr, sc_real abs_tol);

/** x <- Q x for an m-vector x (in place). Cost: 4 m steps flops. Cannot fail. */
void sc_qr_apply_q(const sc_qr *qr, sc_real x[6]);

/** x <- Q^T x for an m-vector x (in place). Cost: 4 m steps flops. Cannot fail. */
void sc_qr_apply_qt(const sc_qr *qr, sc_real x[6]);

/**
 * Column j (0..m-1) of Q into out[0..m-1]. Columns rank..m-1 span the
 * orthogonal complement of A's column space. Cost: 4 m steps flops.
 * @retval SC_ERR_BAD_INDEX j >= m
 */
sc_status sc_qr_q_column(const sc_qr *qr, unsigned j, sc_real out[6]);

/**
 * Least squares `min |A x - b|` for full-column-rank A (rank == n).
 * Writes x[0..n-1] and, if `residual` is not NULL, |A x - b|.
 * @retval SC_ERR_SINGULAR rank < n (x zeroed)
 * Cost: ~4 m^2 + n^2 flops.
 */
sc_status sc_qr_lsq(const sc_qr *qr, const sc_real b[6], sc_real x[], sc_real *residual);

/**
 * Minimum-norm solution of the (possibly underdetermined) system
 * `A^T x = y` (y has n entries, x has m). The first `rank` pivoted equations
 * define x; `residual` (if not NULL) receives the norm of the mismatch of the
 * remaining equations, i.e. |A^T x - y|, so a caller can tell consistent from
 * contradictory systems. Cost: ~n m + 4 m^2 flops. Cannot fail on a valid qr.
 */
void sc_qr_solve_transposed(const sc_qr *qr, const sc_real y[], sc_real x[6], sc_real *residual);

/**
 * Cholesky factor of a symmetric positive definite 6 x 6 matrix: the lower
 * triangular `l` with `A = l l^T` (row-major a[r][c]; only the lower
 * triangle of `a` is read and only the lower triangle of `l` is written, on
 * failure none of it). Straight-line, in the textbook order (column by
 * column, each sum from k = 0 up), so a loop written that way gives the
 * same factor bit for bit (tests/unit/test_kinematics.c checks it). The
 * core's one Cholesky (the damped least squares of sc_kin_dls_factor(),
 * the simulator's IK). A smaller system: pad it with an identity block;
 * its factor is then the leading block, bit for bit.
 * @retval SC_ERR_SINGULAR a pivot is not positive (A not positive definite)
 * Cost: 70 flops (15 divisions), 6 square roots.
 */
sc_status sc_chol_factor6(const sc_real a[6][6], sc_real l[6][6]);

/**
 * Solve `l l^T x = b` with a factor of sc_chol_factor6() by forward and back
 * substitution (straight-line, textbook order as above; with an
 * identity-padded system and b padded with zeros, x's padding is zero).
 * Cost: 60 flops (12 divisions). Cannot fail on a factor that
 * sc_chol_factor6() accepted.
 */
void sc_chol_subst6(const sc_real l[6][6], const sc_real b[6], sc_real x[6]);

#endif /* SEAMCTL_LINALG_H */
