/**
 * @file kinematics.h
 * @brief Kinematics of a 6R arm described by standard Denavit-Hartenberg
 *        parameters: forward kinematics, geometric Jacobian, and damped
 *        least-squares inverse velocity kinematics with joint and Cartesian
 *        speed limits.
 *
 * One description (::sc_arm, filled by sc_arm_ur5e()) is shared by the
 * controller, the firmware and the simulator, so all three agree on the arm.
 * Frame i+1 follows frame i by Rot_z(q_i + offset_i) Trans_z(d_i)
 * Trans_x(a_i) Rot_x(alpha_i); frame 0 is the base, frame 6 the flange.
 * Twists in the base frame are `[w; v]` with v the velocity of the body point
 * at the base origin (core.h).
 */
#ifndef SEAMCTL_KINEMATICS_H
#define SEAMCTL_KINEMATICS_H

#include "seamctl/core.h"

/** Number of joints. */
#define SC_ARM_JOINTS 6u

/** A 6R arm: DH parameters, limits and link inertia (for the simulator). */
typedef struct {
    sc_real a_m[SC_ARM_JOINTS];          /**< DH link length a_i (m) */
    sc_real d_m[SC_ARM_JOINTS];          /**< DH link offset d_i (m) */
    sc_real alpha_rad[SC_ARM_JOINTS];    /**< DH link twist alpha_i (rad) */
    sc_real offset_rad[SC_ARM_JOINTS];   /**< joint zero offset (rad) */
    sc_real q_min_rad[SC_ARM_JOINTS];    /**< lower joint limit (rad) */
    sc_real q_max_rad[SC_ARM_JOINTS];    /**< upper joint limit (rad) */
    sc_real qd_max_rad_s[SC_ARM_JOINTS]; /**< joint speed limit (rad/s), > 0 */
    sc_real torque_max_nm[SC_ARM_JOINTS];/**< joint torque limit (N m), > 0 */
    sc_real mass_kg[SC_ARM_JOINTS];      /**< mass of link i (moving with joint i), > 0 */
    sc_real com_m[SC_ARM_JOINTS][3];     /**< centre of mass of link i in DH frame i+1 (m) */
} sc_arm;

/**
 * Fill `arm` with UR5e-like parameters: a = [0, -0.425, -0.3922, 0, 0, 0],
 * d = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996], alpha = [pi/2, 0, 0, pi/2,
 * -pi/2, 0], limits +-2 pi rad, 3.14 rad/s, torques 150/150/150/28/28/28 N m,
 * link masses 3.761/8.058/2.846/1.37/1.3/0.365 kg (UR's published values).
 * Cannot fail (NULL is ignored).
 */
void sc_arm_ur5e(sc_arm *arm);

/**
 * Check an arm description: finite, q_min < q_max, positive speed, torque
 * and mass. @retval SC_OK, SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT, SC_ERR_BAD_PARAM
 */
sc_status sc_arm_check(const sc_arm *arm);

/**
 * Forward kinematics: pose of the flange (frame 6) in the base, and if
 * `links` is not NULL the poses of frames 1..6 in links[0..5].
 * @retval SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT (q)
 * On failure outputs are zeroed. Cost: 6 frame products, ~400 flops, 12 sin/cos.
 */
sc_status sc_kin_fk(const sc_arm *arm, const sc_real q[SC_ARM_JOINTS], sc_frame *flange, sc_frame links[SC_ARM_JOINTS]);

/**
 * Geometric Jacobian: column i (jac->col[i], jac->n = 6) is the unit twist of
 * joint i in the base frame, `[z_i ; o_i x z_i]` (z_i, o_i: axis and origin
 * of DH frame i), so the tool's twist is `sum_i qdot_i jac->col[i]`.
 * @retval SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT. On failure *jac is zeroed.
 * Cost: one FK plus ~40 flops.
 */
sc_status sc_kin_jacobian(const sc_arm *arm, const sc_real q[SC_ARM_JOINTS], sc_basis *jac);

/** Limits of the inverse velocity kinematics. */
typedef struct {
    sc_real damping;          /**< DLS damping lambda in metric units (m/s), >= 0 */
    sc_real speed_max_m_s;    /**< max linear speed of the metric point, > 0 */
    sc_real rate_max_rad_s;   /**< max angular speed of the tool, > 0 */
    sc_real joint_speed_scale;/**< fraction (0, 1] of arm->qd_max_rad_s allowed */
} sc_ik_limits;

/**
 * An arm prepared for the per-cycle kinematics (sc_kin_prepare()): the DH
 * parameters with cos and sin of every constant link twist alpha_i taken
 * once, and the joint speed limits. A controller prepares its arm once at
 * start and then runs sc_kin_prepared_fk_jacobian() and the factored DLS
 * (sc_kin_dls_factor(), sc_kin_dls_solve()) every cycle without
 * re-checking the arm or re-evaluating the constant trigonometry.
 */
typedef struct {
    sc_real a_m[SC_ARM_JOINTS];          /**< DH link length a_i (m) */
    sc_real d_m[SC_ARM_JOINTS];          /**< DH link offset d_i (m) */
    sc_real offset_rad[SC_ARM_JOINTS];   /**< joint zero offset (rad) */
    sc_real cos_alpha[SC_ARM_JOINTS];    /**< cos(alpha_i) */
    sc_real sin_alpha[SC_ARM_JOINTS];    /**< sin(alpha_i) */
    sc_real qd_max_rad_s[SC_ARM_JOINTS]; /**< joint speed limit (rad/s), > 0 */
} sc_kin_arm;

/**
 * Prepare `arm` for the per-cycle kinematics: sc_arm_check() once, then the
 * constants of ::sc_kin_arm. On failure *out is zeroed.
 * @retval SC_OK, SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT, SC_ERR_BAD_PARAM
 * Cost: sc_arm_check() and 6 sin/cos pairs (once, at start).
 */
sc_status sc_kin_prepare(const sc_arm *arm, sc_kin_arm *out);

/**
 * sc_kin_fk() and sc_kin_jacobian() on a prepared arm: the flange pose
 * (frame 6, base frame) and the geometric Jacobian (jac->n = 6, columns
 * `[z_i; o_i x z_i]`, base frame) from one forward-kinematics pass, with the
 * results of those two (to rounding) on the arm `k` was prepared from. The arm is not
 * re-checked (sc_kin_prepare() did that).
 * @retval SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT (q),
 *         SC_ERR_NONFINITE_RESULT. On failure both outputs are zeroed.
 * Cost: 6 sin/cos pairs of the joint angles and 48 + 9 flops per joint (the
 * DH step applied in closed form to the frame held in registers, the column
 * from z_i and o_i); q is checked only when the flange is not finite. ~990
 * instructions on the Cortex-M4F firmware (float), ~540 of them sin/cos.
 */
sc_status sc_kin_prepared_fk_jacobian(const sc_kin_arm *k, const sc_real q[SC_ARM_JOINTS], sc_frame *flange,
                                      sc_basis *jac);

/**
 * A factored damped least-squares system (sc_kin_dls_factor()): the
 * Jacobian in metric coordinates and the Cholesky factor of its damped
 * normal matrix, so that several twists can be solved on one Jacobian at the
 * cost of two triangular substitutions each (e.g. a refinement step).
 */
typedef struct {
    sc_metric metric;                 /**< metric of the factorisation */
    sc_real js[SC_ARM_JOINTS][6];     /**< js[i]: Jacobian column i in metric coordinates */
    sc_real l[6][6];                  /**< lower Cholesky factor of Js Js^T + lambda^2 I (row-major) */
} sc_kin_dls_factored;

/**
 * Factor the damped normal matrix `Js Js^T + damping^2 I` of `jac` (6
 * columns, base frame) in the metric `metric`: Js is the Jacobian in metric
 * coordinates (metric point and length, e.g. the tool point).
 * @retval SC_ERR_NULL_ARG, SC_ERR_BAD_COUNT (jac->n != 6), SC_ERR_BAD_PARAM
 *         (metric, damping < 0), SC_ERR_NONFINITE_INPUT (jac),
 *         SC_ERR_SINGULAR (not positive definite: damping 0 at a singularity)
 * On failure *out is zeroed. Cost: 72 flops for Js, 252 for the lower
 * triangle of the normal matrix, sc_chol_factor6() (70 flops, 6 square
 * roots); ~730 instructions on the Cortex-M4F firmware (float).
 */
sc_status sc_kin_dls_factor(const sc_basis *jac, const sc_metric *metric, sc_real damping,
                            sc_kin_dls_factored *out);

/**
 * Damped least-squares joint velocities for one twist on a factored
 * system: the twist (base frame) clamped to the Cartesian limits as a whole
 * (so its direction is kept), `qdot = Js^T (Js Js^T + lambda^2 I)^-1 ts` in
 * metric coordinates, then scaled as a whole so that no joint exceeds
 * `limits->joint_speed_scale * qd_max_rad_s[i]`. `limits->damping` is not used (it is in the factor).
 * `scale_out` (may be NULL) receives the overall factor (1 = unlimited).
 * @retval SC_ERR_NULL_ARG, SC_ERR_NONFINITE_INPUT (twist), SC_ERR_BAD_PARAM
 *         (limits), SC_ERR_NONFINITE_RESULT
 * On failure qdot is zeroed. Cost: ~170 flops (sc_chol_subst6() and six
 * 6-term dot products), one division per joint limit hit; ~520
 * instructions on the Cortex-M4F firmware (float).
 */
sc_status sc_kin_dls_solve(const sc_kin_dls_factored *f, const sc_real qd_max_rad_s[SC_ARM_JOINTS],
                           const sc_ik_limits *limits, const sc_real twist[6], sc_real qdot[SC_ARM_JOINTS],
                           sc_real *scale_out);

#endif /* SEAMCTL_KINEMATICS_H */
