/*
 * The two-point pipeline of one controller cycle, twice: ours (the seamctl
 * core's C API, ours.c) and Eigen (fixed-size matrices, eigen.cpp); its arm
 * kinematics also with Orocos KDL (kdl.cpp) and Pinocchio (pinocchio.cpp).
 * bench_peers.cpp checks that they agree and times them;
 * docs/performance.md has the results.
 *
 * One cycle, as sc_ctrl_step() runs it in CONTACT with two made contacts
 * (src/ctrl/: sense.c, contacts.c force identification, model.c and
 * twist.c, command.c run_dls), on the inputs the controller saw in a recorded closed-loop run
 * (bench/controller_step.c export):
 *  1. forward kinematics of the UR5e-like arm (sc_arm_ur5e() parameters,
 *     read through the C API), geometric Jacobian J (columns [z_i; o_i x z_i],
 *     twists [w; v] with v at the base origin), measured twist J qd;
 *  2. sensor and tool-point poses; the tool's weight removed from the
 *     reading and the bias subtracted; the wrench moved to the base frame;
 *  3. contact points: vertex centre - radius * normal;
 *  4. contact forces: least squares of the wrench in G = [e_k; p_k x e_k]
 *     in the metric |f|^2 = |F|^2 + (|M_tp| / L)^2 about the tool point;
 *  5. the two-point basis J2 = [Roll Pitch Yaw Slide] from the seam
 *     geometry (docs/contact-models.md, seam.h, two_point.h);
 *  6. the force-controlled twists: for each contact the least-norm twist
 *     (metric) that moves it alone along its normal at 1 m/s;
 *  7. the motion part J2 * rates (in span(J2) by construction; the
 *     controller does not project it, and neither does any peer);
 *  8. the commanded twist: motion part + sum_k clamp(k_f (lambda_k -
 *     f_set_k)) * normal twist k;
 *  9. damped least squares in metric coordinates about the tool point,
 *     with the Cartesian limits (scaling the twist as a whole) and the joint
 *     speed limits (scaling the result as a whole), then one refinement
 *     step: the residual twist solved again on the same factorisation,
 *     added, and the joint limits applied again (src/ctrl/command.c,
 *     run_dls). The kinematics-only variants do not refine (KDL cannot).
 * The controller does more per step (supervision, filters, normal
 * tracking, the friction-aware force directions, the acceleration limit,
 * the wire's rounding, the encodes): bench/controller_step.c times the
 * whole step.
 */
#ifndef SEAMCTL_BENCH_PEERS_PIPELINE_H
#define SEAMCTL_BENCH_PEERS_PIPELINE_H

#ifdef __cplusplus
extern "C" {
#endif

/** Everything constant over a run: arm, tool, parameters, motion rates. */
typedef struct {
    double a[6], d[6], alpha[6], offset[6], qd_max[6]; /* DH (m, rad), joint speed limits (rad/s) */
    double tool_point_flange[3];                       /* metric point (m) */
    double vertex_flange[2][3];                        /* vertex centres of the two slots (m) */
    double vertex_radius;                              /* (m) */
    double sensor_rot[3][3], sensor_origin[3];         /* sensor frame in the flange frame */
    double mass, com_flange[3];                        /* tool mass (kg), centre of mass (m) */
    double metric_length, gravity, ft_sign, damping;   /* m, m/s^2, +-1, m/s */
    double speed_max, rate_max, joint_speed_scale;     /* m/s, rad/s, fraction of qd_max */
    double force_gain, force_speed_max;                /* m/s/N, m/s */
    double rates[4];                                   /* basis rates of Roll Pitch Yaw Slide */
} bp_config;

/** One recorded cycle. */
typedef struct {
    double q[6], qd[6];          /* JOINT_STATE (rad, rad/s) */
    double wrench_sensor[6];     /* FT_SENSOR reading [F; M], sensor frame */
    double bias[6];              /* the controller's tared bias, sensor frame */
    double normal[2][3];         /* the controller's tracked normals (base) */
    double force_sp[2];          /* force set-points (N) */
    /* the controller's own values of this cycle (sc_ctrl_diag), for the check */
    double ctrl_twist_meas[6], ctrl_wrench_env[6], ctrl_tool_point[3], ctrl_contact[2][3];
} bp_input;

/** Results of the whole pipeline. */
typedef struct {
    double flange_rot[3][3], flange_origin[3];
    double jac[6][6];            /* jac[i]: column i, [w; v at the base origin] */
    double twist_meas[6];
    double tool_point[3];
    double wrench_env[6];        /* base frame, moment about the base origin */
    double contact[2][3];
    double lambda[2], residual;  /* N */
    double basis[4][6];          /* J2, columns Roll Pitch Yaw Slide, base frame */
    double normal_twist[2][6];   /* force-controlled twists, base frame */
    double twist_motion[6];      /* motion twist J2 * rates */
    double rate[4];              /* its coordinates in J2 */
    double twist_cmd[6];         /* commanded twist */
    double qd_cmd[6];            /* joint velocities (rad/s) */
    double scale;                /* overall limit factor of the DLS (1 = none) */
    int status;                  /* 0: OK */
} bp_output;

/** Results of the kinematics part (FK + Jacobian + DLS). */
typedef struct {
    double tool_rot[3][3];       /* flange (= tool) orientation */
    double tool_point[3];        /* the metric point, base frame */
    double jac[6][6];            /* ours, Eigen, Pinocchio: [w; v at the base origin]; KDL: its own [v at the tool point; w] */
    double qd[6];
    double scale;
    int status;
} bp_kin_output;

/** Read the inputs file of bench/controller_step export. Returns 0 on success. */
int bp_read_inputs(const char *path, bp_config *cfg, bp_input **in, unsigned *n);

typedef struct bp_ours bp_ours;
bp_ours *bp_ours_create(const bp_config *cfg);
int bp_ours_pipeline(const bp_ours *o, const bp_input *in, bp_output *out);
int bp_ours_kinematics(const bp_ours *o, const double q[6], const double twist[6], bp_kin_output *out);
void bp_ours_destroy(bp_ours *o);

typedef struct bp_eigen bp_eigen;
bp_eigen *bp_eigen_create(const bp_config *cfg);
int bp_eigen_pipeline(const bp_eigen *e, const bp_input *in, bp_output *out);
int bp_eigen_kinematics(const bp_eigen *e, const double q[6], const double twist[6], bp_kin_output *out);
/** The Eigen peer's DLS alone (as in bp_eigen_kinematics, no refinement), on
 *  a Jacobian jac[i] = column i, [w; v at the base origin], about tool_point. */
int bp_eigen_dls_solve(const bp_eigen *e, const double jac[6][6], const double tool_point[3], const double twist[6],
                       double qd[6], double *scale);
void bp_eigen_destroy(bp_eigen *e);

typedef struct bp_kdl bp_kdl;
bp_kdl *bp_kdl_create(const bp_config *cfg);
int bp_kdl_kinematics(bp_kdl *k, const double q[6], const double twist[6], bp_kin_output *out);
void bp_kdl_destroy(bp_kdl *k);

/** Pinocchio (pinocchio.cpp): the arm as a pinocchio::Model. fk_jacobian
 *  fills tool_rot, tool_point and jac (moved to ours' [w; v at the base
 *  origin]); kinematics adds the Eigen peer's DLS (`dls`, kept, not owned). */
typedef struct bp_pin bp_pin;
bp_pin *bp_pin_create(const bp_config *cfg, const bp_eigen *dls);
int bp_pin_fk_jacobian(bp_pin *p, const double q[6], bp_kin_output *out);
int bp_pin_kinematics(bp_pin *p, const double q[6], const double twist[6], bp_kin_output *out);
void bp_pin_destroy(bp_pin *p);

/** Ours' FK + Jacobian alone (sc_kin_prepared_fk_jacobian and the tool point):
 *  fills tool_rot, tool_point and jac; qd and scale are left alone. */
int bp_ours_fk_jacobian(const bp_ours *o, const double q[6], bp_kin_output *out);

/** The core's compiler-visible facts, for the report: sc_real is double? */
int bp_ours_real_is_double(void);

#ifdef __cplusplus
}
#endif

#endif
