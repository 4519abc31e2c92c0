/**
 * @file motion.h
 * @brief Motion specification (paper Sect. 2.5 / 3.5): global (t = J qdot),
 *        local (per-contact task-frame set-points with don't-cares),
 *        projection of a desired twist on the twist space, and position-level
 *        (distance) specification.
 *
 * "Smallest" and "closest" are measured in an ::sc_metric (characteristic
 * length L about a reference point o): |t|^2 = (L |w|)^2 + |v_o|^2, where
 * v_o is the velocity of the body point at o. The result is then independent
 * of the coordinates the inputs are written in.
 */
#ifndef SEAMCTL_MOTION_H
#define SEAMCTL_MOTION_H

#include "seamctl/core.h"
#include "seamctl/linalg.h"
#include "seamctl/three_point.h"

/**
 * Global specification: twist = sum_c qdot[c] * basis->col[c].
 * @retval SC_ERR_NULL_ARG, SC_ERR_BAD_COUNT (n > 6), SC_ERR_NONFINITE_INPUT,
 *         SC_ERR_NONFINITE_RESULT. On failure twist is zeroed. Cost: 6n
 *         multiply-adds (12n flops).
 */
sc_status sc_motion_global(const sc_basis *basis, const sc_real qdot[], sc_real twist[6]);

/** Component bits of a local set-point: angular then linear, task-frame axes. */
enum {
    SC_SP_WX = 1u << 0, SC_SP_WY = 1u << 1, SC_SP_WZ = 1u << 2,
    SC_SP_VX = 1u << 3, SC_SP_VY = 1u << 4, SC_SP_VZ = 1u << 5
};

/**
 * Local specification: each contact c has its own task frame (axes
 * task_frame[c].rot, Z normally the contact normal; origin = the contact
 * point) and up to six set-points: component b of `value[c]` is specified when
 * bit b of `mask[c]` is set, otherwise it is a don't-care. Components are
 * [wx wy wz vx vy vz]: the tool's angular velocity and the velocity of the
 * tool point at the task-frame origin, along the task-frame axes.
 */
typedef struct {
    unsigned n_contacts;                   /**< number of task frames used, 0..SC_MAX_CONTACTS */
    sc_frame task_frame[SC_MAX_CONTACTS];  /**< task frame of each contact, pose in input frame */
    unsigned mask[SC_MAX_CONTACTS];        /**< specified components, bits SC_SP_* */
    sc_real value[SC_MAX_CONTACTS][6];     /**< set-point values (rad/s, m/s) */
} sc_local_spec;

/**
 * Local specification -> compatible twist. Among the twists in the span of
 * `basis` that meet every specified component, returns the one of least
 * metric norm (don't-cares filled in that way) and its coordinates `qdot`
 * (may be NULL) in `basis`.
 * @retval SC_ERR_NULL_ARG, SC_ERR_BAD_COUNT, SC_ERR_NONFINITE_INPUT,
 *         SC_ERR_BAD_PARAM (metric)
 * @retval SC_ERR_BAD_INDEX       a mask has bits above SC_SP_VZ
 * @retval SC_ERR_DEPENDENT_BASIS the basis columns are dependent
 * @retval SC_ERR_OVERSPECIFIED  the specified components are more independent
 *         constraints on the twist than the basis has degrees of freedom.
 *         Independence is judged in the full 6-D twist space, so a set-point
 *         the contacts already impose (e.g. a zero normal velocity) still
 *         counts: specify only the free directions
 * @retval SC_ERR_CONTRADICTORY  no compatible twist meets them all (e.g. a
 *         non-zero normal velocity, or two set-points that disagree); the
 *         relative residual exceeds SC_TOL_CONSISTENT
 * On failure twist and qdot are zeroed. Cost: <= 30 set-points: two QRs of
 * at most 6 x 30 plus one of 6 x n, ~6000 flops worst case.
 */
sc_status sc_motion_local(const sc_basis *basis, const sc_local_spec *spec, const sc_metric *metric,
                          sc_real twist[6], sc_real qdot[]);

/** Largest number of local set-points: six components per contact. */
#define SC_MOTION_MAX_SETPOINTS (6u * SC_MAX_CONTACTS)

/**
 * Scratch of sc_motion_local_work(): two QR factorisations (the basis's,
 * and one shared by the rank test of the set-points and the least-norm
 * solve) and the set-point rows. Caller-owned, so that a controller keeps
 * it out of its step's stack (sizeof: 2 sc_qr + 30 x 6 reals, about 2.9 KiB
 * in float, 5.8 KiB in double). Its contents between calls mean nothing.
 */
typedef struct {
    sc_qr qr_basis;                               /**< QR of the basis, metric coordinates */
    sc_qr qr_s;                                   /**< QR of the set-point rows, then of (S B)^T */
    sc_real rows[SC_MOTION_MAX_SETPOINTS][6];     /**< set-point covectors, then (S B)^T */
} sc_motion_local_scratch;

/**
 * sc_motion_local() with caller-owned scratch: the same results, statuses
 * and cost, with a stack frame of about 300 bytes instead of the scratch.
 * `work` must not be NULL (SC_ERR_NULL_ARG).
 */
sc_status sc_motion_local_work(const sc_basis *basis, const sc_local_spec *spec, const sc_metric *metric,
                               sc_motion_local_scratch *work, sc_real twist[6], sc_real qdot[]);

/**
 * Projection of a desired twist on the span of `basis`, orthogonal in the
 * metric: the compatible twist closest to `desired`. `qdot` (may be NULL)
 * receives its coordinates in `basis`; `twist` may be the same array as
 * `desired`. `metric` may be NULL: length
 * SC_DEFAULT_LENGTH_M about the input-frame origin (also for sc_motion_local()).
 * @retval SC_ERR_NULL_ARG, SC_ERR_BAD_COUNT, SC_ERR_NONFINITE_INPUT,
 *         SC_ERR_BAD_PARAM, SC_ERR_DEPENDENT_BASIS
 * On failure outputs are zeroed. Cost: one 6 x n QR plus ~350 flops.
 */
sc_status sc_motion_project(const sc_basis *basis, const sc_metric *metric, const sc_real desired[6],
                            sc_real twist[6], sc_real qdot[]);

/**
 * Position-level specification: basis rates that make the distances change
 * at the requested rates, solving `dist->rate * qdot = ddot` (n x n). A
 * controller drives the distances to targets with, e.g.,
 * ddot = gain * (target - dist->value).
 * @retval SC_ERR_NULL_ARG, SC_ERR_BAD_COUNT (n not 1..4), SC_ERR_NONFINITE_INPUT
 * @retval SC_ERR_SINGULAR the distances are not independent functions of the
 *         basis rates at this configuration
 * On failure qdot is zeroed. Cost: one n x n QR, n <= 4.
 */
sc_status sc_motion_from_distance_rates(const sc_distances *dist, const sc_real ddot[], sc_real qdot[]);

#endif /* SEAMCTL_MOTION_H */
