/**
 * @file ik.h
 * @brief Position-level inverse kinematics of the shared arm description
 *        (damped least squares on sc_kin_fk / sc_kin_jacobian), used once
 *        at start-up to turn a scene's start pose into joint angles.
 */
#ifndef SEAMCTL_SIM_IK_H
#define SEAMCTL_SIM_IK_H

#include "seamctl/kinematics.h"

/** Outcome of sim_ik_solve(). */
typedef struct {
    unsigned iterations;   /**< iterations used */
    double position_err_m; /**< final flange position error (m) */
    double rotation_err_rad; /**< final flange orientation error (rad) */
} sim_ik_report;

/** Position tolerance of a converged solution (m). */
#define SIM_IK_TOL_M 1e-10
/** Orientation tolerance of a converged solution (rad). */
#define SIM_IK_TOL_RAD 1e-10

/**
 * Joint angles that put the flange at `target` (base frame), starting from
 * `seed`: at most `max_iter` damped least-squares Newton steps (each a 6x6
 * solve, step length limited to 0.2 rad per joint), damping 1e-4 scaled up
 * when a step does not reduce the error.
 * @retval SC_OK converged within SIM_IK_TOL_M / SIM_IK_TOL_RAD and within the joint limits
 * @retval SC_ERR_NULL_ARG
 * @retval SC_ERR_CONTRADICTORY not converged (unreachable or too far from the seed); report says how far
 * @retval SC_ERR_BAD_PARAM converged outside the joint limits
 * q_out holds the last iterate in every case. Cost: max_iter x (FK + Jacobian + 6x6 Cholesky).
 */
sc_status sim_ik_solve(const sc_arm *arm, const sc_frame *target, const double seed[SC_ARM_JOINTS], unsigned max_iter,
                       double q_out[SC_ARM_JOINTS], sim_ik_report *report);

/**
 * Joint rates that give the tool the twist (`w_base`, velocity `v_base` of
 * the body point at `point_flange`), both in the base frame: `J^T (J J^T +
 * 1e-8 I)^-1 [w; v]` with the Jacobian taken at that point (no speed
 * limits). Returns 0, or -1 (qd zeroed) when the solve fails.
 * Cost: FK, Jacobian, one 6x6 Cholesky.
 */
int sim_ik_rates(const sc_arm *arm, const double q[SC_ARM_JOINTS], const double point_flange[3], const double w_base[3],
                 const double v_base[3], double qd[SC_ARM_JOINTS]);

#endif /* SEAMCTL_SIM_IK_H */
