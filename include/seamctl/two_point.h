/**
 * @file two_point.h
 * @brief Two-point contact model: J = [Roll Pitch Yaw Slide], Slip, G, and
 *        the position-level (distance) specification.
 *
 * In the parallel frame at contact 1 (see seam.h), with p = [px, py, pz],
 * s = sin(sigma), c = cos(sigma):
 * - Roll  = [1, 0, 0 ; 0, pz - py c/s, 0]: rotation about the line where the
 *   parallel planes through {1} and {2} meet;
 * - Pitch = [0, -s, -c ; pz s - py c, 0, 0]: rotation about the line through
 *   [0, py, pz] along e2 (perpendicular plane at {1} meets the parallel
 *   plane at {2});
 * - Yaw   = [0, 0, 1 ; 0, -px, 0]: rotation about the Z-parallel line through
 *   [px, 0, 0] (parallel plane at {1} meets the perpendicular plane at {2});
 * - Slide = [0, 0, 0 ; 1, 0, 0]: translation along the seam (frame-1 X).
 * Every column has unit angular speed (Roll, Pitch, Yaw) or unit linear speed
 * (Slide). Slip, the rotation about the line through both contact points, is
 * normalised to unit angular speed: Slip = [p/|p| ; 0] about contact 1, with
 * coordinates `(1/|p|) [px, -py/s, pz - py c/s, (py/s)(pz s - py c)]`.
 * G = [[e1; p1 x e1], [e2; p2 x e2]] (unit normal forces).
 */
#ifndef SEAMCTL_TWO_POINT_H
#define SEAMCTL_TWO_POINT_H

#include "seamctl/core.h"
#include "seamctl/seam.h"

/** Column indices of the two-point twist basis. */
enum { SC_ROLL = 0, SC_PITCH = 1, SC_YAW = 2, SC_SLIDE = 3 };

/** The two-point contact model. */
typedef struct {
    sc_contact contact[2];   /**< the inputs (copied) */
    sc_seam seam;            /**< seam geometry */
    sc_basis twist_par;      /**< J in parallel frame 1 (n = 4) */
    sc_basis twist;          /**< J in the input frame (n = 4) */
    sc_basis wrench_par;     /**< G in parallel frame 1 (n = 2) */
    sc_basis wrench;         /**< G in the input frame (n = 2) */
    sc_real slip[6];         /**< Slip twist, input frame, unit angular speed */
    sc_real slip_par[6];     /**< Slip twist in parallel frame 1 */
    sc_real slip_coords[4];  /**< slip = J * slip_coords */
} sc_two_point;

/**
 * Compute the two-point model of contacts c[0], c[1].
 * Failures are those of sc_seam_compute(); on failure *out is zeroed.
 * Cost: ~300 flops, 4 square roots, 1 atan2 (fixed).
 */
sc_status sc_two_point_compute(const sc_contact c[2], sc_two_point *out);

/**
 * The coordinates of Slip in J = [Roll Pitch Yaw Slide] (slip = J * coords,
 * unit angular speed about the line through both contacts, the
 * sc_two_point::slip_coords of sc_two_point_compute()) from the seam of the
 * two contacts alone: what a controller needs to command Slip with the
 * basis of sc_two_point_basis_normal_twists(), which does not compute it.
 * @retval SC_ERR_NULL_ARG
 * @retval SC_ERR_RANGE the seam is not one of a successful sc_seam_compute()
 *         (sin sigma <= SC_TOL_SIN or |p| <= SC_TOL_LENGTH); coords zeroed
 * Cost: ~15 flops, 1 square root, 2 divisions.
 */
sc_status sc_two_point_slip_coords(const sc_seam *seam, sc_real coords[4]);

/**
 * The force-controlled twists of two contacts: column k of `normal_twist`
 * (n = 2, input frame) is the least-norm twist in `metric` that moves
 * contact k alone along +e_k at 1 m/s, the twists of
 * sc_general_normal_twists(c, 2, metric) to rounding, by the closed form of
 * the 6 x 2 constraint matrix (Gram-Schmidt with column pivoting and one
 * re-orthogonalisation) instead of a Householder QR. `metric` is required.
 * @retval SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT, SC_ERR_RANGE,
 *         SC_ERR_ZERO_NORMAL, SC_ERR_NONUNIT_NORMAL, SC_ERR_BAD_PARAM (metric)
 * @retval SC_ERR_DEPENDENT_CONTACTS the two constraints have rank < 2 (the
 *         same SC_TOL_RANK decision as the QR's)
 * @retval SC_ERR_NONFINITE_RESULT overflow
 * On failure n = 0 and columns 0 and 1 are zeroed; columns 2..5 are never
 * written. Cost: ~200 flops, 2 square roots, 4 divisions (fixed).
 */
sc_status sc_two_point_normal_twists(const sc_contact c[2], const sc_metric *metric, sc_basis *normal_twist);

/**
 * sc_two_point_normal_twists() and the part of sc_two_point_compute() a
 * controller needs each cycle, of the same two contacts, with one check of
 * the contacts instead of two (the controller's CONTACT cycle): the normal
 * twists bit for bit, and `out->contact`, `out->seam` and `out->twist` (J
 * in the input frame, n = 4, columns 4 and 5 not written) with the numbers
 * of sc_two_point_compute(), every other member of *out unwritten
 * (sc_two_point_distances() accepts the result); the status is the first
 * failure of the normal twists, then of the seam. A failure of the normal
 * twists (normal_twist->n = 0, columns 0 and 1 zeroed) leaves *out
 * unwritten; a failure of the seam (the geometric statuses of
 * sc_seam_compute(): SC_ERR_COINCIDENT_POINTS, SC_ERR_PARALLEL_PLANES,
 * SC_ERR_TOOL_PARALLEL_TO_SEAM) leaves the normal twists valid
 * (normal_twist->n = 2), out->seam zeroed and out->twist cleared.
 * Cost: the two calls' (fixed) less one check of the two contacts.
 */
sc_status sc_two_point_basis_normal_twists(const sc_contact c[2], const sc_metric *metric, sc_two_point *out,
                                           sc_basis *normal_twist);

/** Position-level distances of a contact model and their rates. */
typedef struct {
    unsigned n;            /**< number of distances: 4 (two-point) or 3 (three-point) */
    sc_real value[4];      /**< the distances (m); entries at and beyond n are zero */
    sc_real rate[4][4];    /**< rate[r][c]: d(value[r])/dt per unit rate of basis twist c; zero beyond n */
} sc_distances;

/** Indices of the four position-level distances of the two-point model. */
enum { SC_DIST_D1 = 0, SC_DIST_TOOL_Z = 1, SC_DIST_P2_X = 2, SC_DIST_ALONG = 3 };

/**
 * The paper's four distances for two contacts and their rates (n = 4).
 * Environment (tangent planes, seam) fixed, tool moving with twist t, tool
 * points moving as `pdot = v + w x p`:
 * - value[0] = d1: signed distance of contact 1 from the seam,
 *   e2 . (p1 - p2) / s, positive when contact 1 is on the free side of
 *   tangent plane 2 (a concave seam); |value[0]| = seam.d1_m;
 * - value[1] = p^t_z: height of the tool point above tangent plane 1,
 *   e1 . (pt - p1);
 * - value[2] = p^2_x: offset of contact 2 from contact 1 along the seam,
 *   X1 . (p2 - p1), X1 the X axis of parallel frame 1;
 * - value[3]: position of contact 1 along the seam, X1 . (p1 - seam_ref),
 *   seam_ref any fixed point (input frame).
 * `rate[r][c]` is the exact rate of value[r] per unit rate of basis twist c
 * (Roll, Pitch, Yaw, Slide), so `valuedot = rate * qdot`.
 * @retval SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT, SC_ERR_NONFINITE_RESULT
 * @retval SC_ERR_RANGE a point beyond SC_MAX_COORD_M, or a model that is not
 *         the output of a successful sc_two_point_compute()
 * On failure *out is zeroed. Cost: ~280 flops.
 */
sc_status sc_two_point_distances(const sc_two_point *model, const sc_real tool_point[3],
                                 const sc_real seam_ref[3], sc_distances *out);

#endif /* SEAMCTL_TWO_POINT_H */
