/**
 * @file core.h
 * @brief seamctl contact-model core: scalar type, status codes, conventions.
 *
 * Architecture
 * ------------
 * The core is a portable C99 library that models compliant-motion contact
 * situations with one to five vertex-surface contacts (a tool vertex touching
 * a locally planar environment surface). It never allocates, never reads a
 * clock, never touches the OS and uses nothing from libc but <math.h>. Every
 * routine works on caller-owned, fixed-size structures; every loop is bounded
 * by a compile-time constant, so every routine has a fixed worst-case cost
 * that is stated in its doc comment (as a flop estimate; measured numbers are
 * in build/bench/results.json, see docs/performance.md).
 *
 * Conventions (used by every module)
 * -----------------------------------
 * - Lengths in metres, angles in radians, time in seconds, forces in newtons.
 * - A twist is six numbers `[w; v]`: angular velocity first (rad/s), then the
 *   linear velocity (m/s) of the body point that currently coincides with the
 *   origin of the frame the twist is expressed in.
 * - A wrench is six numbers `[F; M]`: force first (N), then the moment (N m)
 *   about the origin of the frame it is expressed in.
 * - Power (reciprocal product) `t . f = v.F + w.M`.
 * - A contact is a point `p` and the outward unit normal `e` of the
 *   environment surface there. A twist `t` is compatible with it iff the
 *   contact point stays in the tangent plane: `e . (v + w x p) = 0`.
 * - Contact k's wrench basis column is a unit force along its normal through
 *   its point: `[e_k; p_k x e_k]`.
 * - All outputs are expressed in the frame of the inputs ("input frame")
 *   unless a field name says otherwise (`_par` = parallel contact frame).
 *
 * Failure model
 * -------------
 * Every fallible routine returns an ::sc_status. `SC_OK` (0) is success. On
 * any failure the routine's outputs are set to zero, so no NaN or Inf ever
 * leaves the core; on success every output is finite (checked).
 */
#ifndef SEAMCTL_CORE_H
#define SEAMCTL_CORE_H

#ifdef SC_REAL_FLOAT
/** Scalar type of the core: float when built with -DSC_REAL_FLOAT (firmware). */
typedef float sc_real;
/** Non-zero when sc_real is float. */
#define SC_REAL_IS_FLOAT 1
#else
/** Scalar type of the core: double by default. */
typedef double sc_real;
/** Non-zero when sc_real is float. */
#define SC_REAL_IS_FLOAT 0
#endif

/** Maximum number of simultaneous contacts in the general model. */
#define SC_MAX_CONTACTS 5u
/** Maximum twist-space dimension (6: free motion, no contact). */
#define SC_MAX_DOF 6u
/** pi, as sc_real (the one definition for the core, controller and simulator). */
#define SC_PI ((sc_real)3.14159265358979323846)

/**
 * Status of every core routine. 0 is success; every failure has a name
 * (see sc_status_name()) that can be read in a log.
 */
typedef enum {
    SC_OK = 0,                   /**< success */
    SC_ERR_NULL_ARG,             /**< a required pointer argument is NULL */
    SC_ERR_NONFINITE_INPUT,      /**< an input number is NaN or infinite */
    SC_ERR_ZERO_NORMAL,          /**< a contact normal has (near) zero length (< 1e-3) */
    SC_ERR_NONUNIT_NORMAL,       /**< a contact normal is not unit length within SC_TOL_UNIT */
    SC_ERR_BAD_COUNT,            /**< a contact, set-point or basis count is out of range */
    SC_ERR_BAD_INDEX,            /**< an index (base contact, component) is out of range */
    SC_ERR_BAD_PARAM,            /**< a parameter is out of range (e.g. a non-positive length) */
    SC_ERR_PARALLEL_PLANES,      /**< two tangent planes are parallel: no seam exists */
    SC_ERR_COINCIDENT_POINTS,    /**< two contact points (or tool points) coincide */
    SC_ERR_TOOL_PARALLEL_TO_SEAM,/**< both contacts lie on the seam (d1 = d2 = 0) */
    SC_ERR_COLLINEAR_POINTS,     /**< three points (contacts, or contacts and tool point) are collinear */
    SC_ERR_SEAM_IN_THIRD_PLANE,  /**< three-point: a seam axis lies in the third tangent plane (e_k . u = 0) */
    SC_ERR_NO_ROTATION_AXIS,     /**< three-point: the Rot_i axis direction vanishes */
    SC_ERR_DEPENDENT_CONTACTS,   /**< the contact constraints are linearly dependent */
    SC_ERR_DEPENDENT_BASIS,      /**< a constructed basis lost rank (columns dependent) */
    SC_ERR_OVERSPECIFIED,        /**< more independent set-points than degrees of freedom */
    SC_ERR_CONTRADICTORY,        /**< set-points cannot all be met by a compatible twist */
    SC_ERR_SINGULAR,             /**< a square system to solve is singular */
    SC_ERR_NONFINITE_RESULT,     /**< the result overflowed (inputs too large); outputs zeroed */
    /* range checks (core and protocol); then the protocol and port layers */
    SC_ERR_RANGE,                /**< a value is outside its allowed range: a point coordinate beyond SC_MAX_COORD_M, or a value its wire signal cannot carry */
    SC_ERR_BAD_FRAME,            /**< a frame has an unexpected ID or length */
    SC_ERR_CRC,                  /**< a frame's CRC does not match */
    SC_ERR_COUNTER,              /**< a frame's alive counter repeated or skipped */
    SC_ERR_TIMEOUT,              /**< nothing arrived within the allowed time */
    SC_ERR_IO,                   /**< an operating-system call failed (errno in the port's state) */
    SC_ERR_NO_INTERFACE,         /**< the named CAN interface does not exist or cannot be opened */
    SC_ERR_NOT_FD,               /**< the interface cannot carry CAN FD frames (MTU) */
    SC_ERR_BUS_OFF,              /**< the CAN controller reported bus-off */
    SC_ERR_BAD_CONFIG,           /**< a configuration value is missing or invalid */
    SC_ERR_MAC,                  /**< a secured frame's authenticator (SecOC MAC) is wrong */
    SC_ERR_FRESHNESS,            /**< a secured frame's freshness value is not newer than the last accepted one (replay), or a sender's freshness is exhausted */
    SC_STATUS_COUNT              /**< number of status codes (not a status) */
} sc_status;

/**
 * Name of a status, e.g. "SC_ERR_PARALLEL_PLANES" (a static string, never
 * NULL; "SC_ERR_UNKNOWN" for values outside the enum). Cost: O(1).
 */
const char *sc_status_name(sc_status status);

/** Non-zero when the core was built with float as sc_real (for bindings). */
int sc_real_is_float(void);

/* ---- Tolerances (documented in docs/contact-models.md) ------------------ */
#if SC_REAL_IS_FLOAT
/** Allowed deviation of a normal's length from 1. */
#define SC_TOL_UNIT ((sc_real)1e-4)
/** Smallest sine of the angle between two tangent planes that defines a seam. */
#define SC_TOL_SIN ((sc_real)1e-3)
/** Smallest distance (m) between points that are considered distinct; also
 *  the distance below which a contact lies "on" the seam. */
#define SC_TOL_LENGTH ((sc_real)1e-5)
/** Relative rank tolerance of the QR factorisations. */
#define SC_TOL_RANK ((sc_real)1e-4)
/** Relative residual above which set-points are contradictory. */
#define SC_TOL_CONSISTENT ((sc_real)1e-3)
/** Largest accepted |coordinate| of a point (m). Together with the
 *  thresholds above it bounds every intermediate, so results are finite by
 *  construction (docs/contact-models.md, section 9). */
#define SC_MAX_COORD_M ((sc_real)1e4)
#else
#define SC_TOL_UNIT ((sc_real)1e-6)
#define SC_TOL_SIN ((sc_real)1e-4)
#define SC_TOL_LENGTH ((sc_real)1e-9)
#define SC_TOL_RANK ((sc_real)1e-9)
#define SC_TOL_CONSISTENT ((sc_real)1e-7)
#define SC_MAX_COORD_M ((sc_real)1e6)
#endif

/** A vertex-surface contact: point (m) and outward unit surface normal. */
typedef struct {
    sc_real point[3];  /**< contact point, input frame (m) */
    sc_real normal[3]; /**< outward unit normal of the environment surface */
} sc_contact;

/**
 * A set of up to six screws (twists or wrenches) spanning a subspace:
 * `col[0..n-1]`, each `[w; v]` (twist) or `[F; M]` (wrench), input frame.
 * Entries at and beyond `n` are zero.
 */
typedef struct {
    unsigned n;                    /**< number of columns, 0..SC_MAX_DOF */
    sc_real col[SC_MAX_DOF][6];    /**< the columns */
} sc_basis;

/**
 * Pose of a frame A in frame B: `rot` has A's unit axes as its columns
 * (rot[r][c] is component r of axis c, in B), `origin` is A's origin in B.
 */
typedef struct {
    sc_real rot[3][3];  /**< rotation matrix, columns = A's axes in B */
    sc_real origin[3];  /**< A's origin, in B (m) */
} sc_frame;

/**
 * Metric on twists and wrenches used wherever a "smallest" or "closest"
 * screw is chosen (projection, don't-care filling, force least squares):
 * with twists taken about the point `origin`,
 * `|t|^2 = (length_m * |w|)^2 + |v|^2` and `|f|^2 = |F|^2 + (|M| / length_m)^2`.
 * `length_m` is the task's characteristic length (e.g. the tool size).
 */
typedef struct {
    sc_real length_m;   /**< characteristic length, > 0 (m) */
    sc_real origin[3];  /**< reference point, input frame (m) */
} sc_metric;

#endif /* SEAMCTL_CORE_H */
