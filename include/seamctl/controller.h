/**
 * @file controller.h
 * @brief The seamctl compliant-motion controller: one portable, reactive
 *        control step shared by the Linux process (src/app/main.c), the
 *        firmware and the tests.
 *
 * Architecture
 * ------------
 * The controller is a caller-owned ::sc_ctrl and four calls:
 *
 *     sc_ctrl_init(&ctrl, &arm, &tool, &params);   // validate, IDLE
 *     loop:
 *         port.recv(...)  -> sc_ctrl_rx(&ctrl, &frame)        // every frame
 *         if (sc_ctrl_ready(&ctrl) || timeout) {
 *             sc_ctrl_step(&ctrl, &out);                      // one cycle
 *             send out.frame[0 .. out.n_frames-1];
 *             sc_ctrl_report_exec(&ctrl, measured_ns);        // optional
 *         }
 *
 * Like libcanard, it is purely reactive: it never reads a clock, never
 * allocates, never calls the OS and never prints. Time enters only as the
 * count of sc_ctrl_step() calls (one per control period, `period_us`) and
 * as the execution time the caller measured and reports back. All storage
 * is inside ::sc_ctrl (its size: sizeof(sc_ctrl)); every loop is bounded by
 * a compile-time constant (SC_CTRL_SLOTS, SC_CTRL_MAX_VERTICES, 6 joints),
 * so a step has a fixed worst-case cost: one FK with the Jacobian, a few
 * 6 x k QRs, one 6 x 6 Cholesky, a share of the report encoding (measured
 * in docs/performance.md and docs/firmware.md). The step's files (src/ctrl/,
 * all but the host-only config.c) use <math.h> and <string.h>
 * (memset/memcpy) only; the protocol module it calls for encode/decode is
 * equally pure. src/ctrl/ctrl_internal.h lists the stages, one file each.
 *
 * Replaying a trace (the firmware author's view): feed every received
 * frame to sc_ctrl_rx() in arrival order and call sc_ctrl_step() once per
 * period; the frames it returns are exactly what the controller sends. The
 * result depends only on that sequence (and the reported execution times,
 * which only affect CTRL_STATUS.exec_us and .late).
 *
 * One cycle (sc_ctrl_step)
 * ------------------------
 *  1. freshness: a JOINT_STATE and an FT_SENSOR that arrived since the last
 *     step (with `lockstep`, the F/T sample must carry the joint state's
 *     step number); too many cycles without one of them is a fault;
 *  2. forward kinematics (sc_arm_ur5e()-style ::sc_arm): flange, sensor,
 *     tool point and vertex centres in the base frame; Jacobian; measured
 *     twist J qd;
 *  3. wrench: `ft_sign * reading - bias - gravity`, in the sensor frame, then
 *     moved to the base frame with sc_wrench_to_parent(): the wrench the
 *     environment exerts on the tool (a pressing contact gives a positive
 *     force in sc_force_identify()). The bias is tared at ARM;
 *  4. contact model: slot k (k-th set bit of TASK_CONFIG.vertices) has the
 *     contact point `vertex centre - radius * normal_k`; normals are tracked
 *     on line (velocity- and force-based, first-order filter);
 *  5. contact forces: sc_force_identify() on G of every expected slot,
 *     low-passed at force_filter_hz for the loops; hysteresis (force and
 *     cycles) decides which slots are made;
 *  6. twist = motion part projected on the twist space of the made
 *     contacts + force loop `sum_k k_f (lambda_k - f_des_k) normal_twist_k`
 *     (+ re-approach of a lost contact at the approach speed);
 *  7. joint velocities: sc_kin_dls_factor() + sc_kin_dls_solve() (metric at the tool point,
 *     damping, Cartesian and joint speed limits), an acceleration limit, then every
 *     output is checked and rounded to the wire's 1e-4 rad/s with error
 *     feedback;
 *  8. frames: JOINT_CMD every cycle (answering the joint state's step
 *     number; mode STOP and zero velocities whenever not moving),
 *     CTRL_STATUS every 10 cycles and SC_CTRL_EVENT_REPORT_CYCLES after a
 *     state or fault change (the STOP itself: on the change's cycle),
 *     CTRL_MODEL every 10 cycles.
 *
 * State machine (CTRL_STATUS.state, ::sc_ctrl_state in protocol.h)
 * -----------------------------------------------------------------
 *   IDLE --ARM (task valid; bias tared over tare_cycles)--> ARMED
 *   ARMED --START--> APPROACH (model >= 1) or CONTACT (model 0, free motion)
 *   APPROACH --every expected slot made--> CONTACT
 *   APPROACH/CONTACT --STOP or RETRACT--> RETRACT --retract_distance_m--> IDLE
 *   ARMED --STOP or RESET--> IDLE
 *   APPROACH/CONTACT --task heartbeat lost (task_timeout_ms)--> ramp to zero, FAULT (or RETRACT, then FAULT)
 *   any --fault--> FAULT (latched: zero velocity, mode STOP) --RESET, cause gone--> IDLE
 * The table itself is src/ctrl/state.c (one function writes the state);
 * docs/controller.md, "State machine", is generated from it.
 *
 * Safe stop: every fault is latched and the JOINT_CMD of the very step that
 * sees it (a fault found by sc_ctrl_rx(): the next step) has mode STOP and
 * zero velocities. CTRL_STATUS.fault carries the DBC's reason
 * (::sc_ctrl_fault). No command ever exceeds the configured joint and
 * Cartesian limits, and no non-finite number leaves the step: a non-finite
 * intermediate is itself a fault (GEOMETRY).
 *
 * Conventions: SI units, base frame `_base`, flange frame `_flange`, sensor
 * frame `_sensor`; twists `[w; v]`, wrenches `[F; M]` (core.h).
 */
#ifndef SEAMCTL_CONTROLLER_H
#define SEAMCTL_CONTROLLER_H

#include <stddef.h>
#include <stdint.h>
#include "seamctl/core.h"
#include "seamctl/general.h"
#include "seamctl/kinematics.h"
#include "seamctl/kvconf.h"
#include "seamctl/linalg.h"
#include "seamctl/motion.h"
#include "seamctl/port.h"
#include "seamctl/protocol.h"
#include "seamctl/secoc.h"
#include "seamctl/three_point.h"
#include "seamctl/two_point.h"

/** Contact slots the controller tracks (= the protocol's slots). */
#define SC_CTRL_SLOTS 3u
/** Largest number of tool vertices (TASK_NORMAL.vertex is 0..7). */
#define SC_CTRL_MAX_VERTICES 8u
/** Segments of a task program (docs/controller.md, "Programs"). */
#define SC_CTRL_SEGMENTS SC_PROTO_SEGMENTS
/** ::sc_ctrl_diag::segment while no program segment runs. */
#define SC_CTRL_NO_SEGMENT 0xFFu
/** Largest number of frames one step returns (JOINT_CMD, CTRL_STATUS, CTRL_MODEL). */
#define SC_CTRL_MAX_TX 3u
/** Cycles between two periodic CTRL_STATUS frames, and between two
 * CTRL_MODEL frames. With p = (cycle - 1) % SC_CTRL_REPORT_CYCLES, the
 * periodic CTRL_STATUS takes its snapshot on p = 0 and is encoded in slices
 * over p = 0..2 (sent on p = 2); CTRL_MODEL takes its snapshot on p = 3 and
 * is encoded over p = 3..9 (sent on p = 9). A state or fault change takes
 * a CTRL_STATUS snapshot on its step and restarts the status pipeline with
 * it (dropping an older one in flight; SC_CTRL_EVENT_REPORT_CYCLES); while
 * the status pipeline runs, CTRL_MODEL waits (at most three cycles; it
 * catches up on p = 0..2 of the next period, whose periodic CTRL_STATUS then
 * stands aside). Every step does a bounded, roughly equal share of the
 * report work and at most one step of one report (docs/controller.md,
 * "Report schedule"). */
#define SC_CTRL_REPORT_CYCLES 10u
/** Steps from a state or fault change to its CTRL_STATUS on the bus: the
 *  change's step takes the snapshot and runs stage 0, the next ones run the
 *  remaining stage and the seal (docs/controller.md, "Report schedule"). The
 *  stop itself is on the change's step. */
#define SC_CTRL_EVENT_REPORT_CYCLES SC_PROTO_CTRL_STATUS_STAGES
/** Largest k of the reject window (reject_window_max): the window keeps the cycles of the last k rejects. */
#define SC_CTRL_REJECT_WINDOW_MAX 32u


/** Error-frame class bit of a bus-off (Linux CAN_ERR_BUSOFF), in sc_can_frame::id of an error frame. */
#define SC_CTRL_CAN_ERR_BUSOFF 0x40u

/**
 * The tool, as the simulator's tool files (sim/tools/ *.tool) describe it:
 * spherical vertices fixed to the flange, the F/T sensor's frame and the
 * tool's mass. Everything is in the flange frame (DH frame 6).
 */
typedef struct {
    unsigned n_vertices;                             /**< number of vertices, 1..SC_CTRL_MAX_VERTICES */
    sc_real vertex_flange[SC_CTRL_MAX_VERTICES][3];  /**< vertex (sphere) centres, flange frame (m) */
    sc_real vertex_radius_m;                         /**< radius of every vertex sphere, >= 0 (m) */
    sc_frame tcp_flange;                             /**< tool point (TCP) frame in the flange frame */
    sc_frame sensor_flange;                          /**< pose of the F/T sensor frame in the flange frame */
    sc_real mass_kg;                                 /**< mass of everything the sensor carries, >= 0 (kg) */
    sc_real com_flange[3];                           /**< its centre of mass, flange frame (m) */
} sc_ctrl_tool;

/**
 * Controller parameters. Field names are the configuration keys of
 * docs/controller.md (same spelling, same units). The table
 * seamctl/ctrl_params.def defines every field: its unit, default
 * (sc_ctrl_params_default()), range (sc_ctrl_params_check()) and doc; the
 * fields below are generated from it (scripts/gen_params.py).
 */
typedef struct {
    /* BEGIN fields: generated by scripts/gen_params.py from seamctl/ctrl_params.def, do not edit */
    /* timing */
    uint32_t period_us;                /**< control period (the normal filter and the acceleration limit use it) [us] */
    uint32_t late_us;                  /**< a step whose reported execution time exceeds this counts in CTRL_STATUS.late [us] */
    /* geometry and metric */
    int tool_point_override;           /**< 1: key tool_point_m was given (0: tool_point_flange is unused) */
    sc_real tool_point_flange[3];      /**< key tool_point_m: the user's tool point in the flange frame (metric point, distance spec) [m] */
    sc_real metric_length_m;           /**< characteristic length L of the twist/wrench metric (about the tool point) [m] */
    sc_real gravity_mps2;              /**< gravity along base -z, for the tool's weight [m/s^2] */
    int ft_sign;                       /**< 1: FT_SENSOR is the wrench the tool exerts on the sensor (DBC); -1: the opposite convention */
    /* force loop and contact detection */
    sc_real force_bandwidth_radps;     /**< closed-loop bandwidth w_c of each contact's force loop: its gain is w_c over the contact's estimated stiffness (0: the fixed force_gain_mps_per_n); limited at init to the bound of phase margin 45 deg with force_filter_hz and force_delay_cycles (docs/controller.md 4.7) [rad/s] */
    uint32_t force_delay_cycles;       /**< delay of the force loop beyond its own period (drives, bus, sensor filter): the stability bound of force_bandwidth_radps and the approach's speed limit use it [cycles] */
    sc_real force_gain_mps_per_n;      /**< fixed force-loop gain k_f (with force_bandwidth_radps = 0): normal speed per newton of force error; k_f x tool mass / period < 0.5 (checked at init) [m/s/N] */
    sc_real force_speed_max_mps;       /**< clamp of each contact's force-loop speed [m/s] */
    sc_real force_setpoint_n;          /**< pressing force of every slot until TASK_FORCE; <= force_max_n [N] */
    sc_real force_ramp_n_per_s;        /**< in CONTACT a contact made again (a lost one, or one a program segment touches) starts its force loop from its measured force, and a segment's new set-point is reached, at this rate (0: a step) [N/s] */
    sc_real force_filter_hz;           /**< corner of the first-order low-pass on the contact forces the loops use (0: none) [Hz] */
    sc_real contact_on_n;              /**< a slot is made when its force exceeds this ... [N] */
    sc_real contact_off_n;             /**< ... and lost when below this for contact_lost_cycles; < contact_on_n [N] */
    uint32_t contact_lost_cycles;      /**< cycles below contact_off_n before a slot counts as lost [cycles] */
    uint32_t contact_on_cycles;        /**< cycles above contact_on_n before a slot counts as made again in CONTACT (in APPROACH the first cycle above it makes the slot) [cycles] */
    sc_real reapproach_travel_m;       /**< a lost contact must be regained within this travel along -normal [m] */
    sc_real contact_stiffness_n_m;     /**< expected contact stiffness: the start of each contact's on-line estimate and of the approach's speed limit (0: not known, stiffness_max_n_m); clamped to the estimate's bounds [N/m] */
    sc_real stiffness_min_n_m;         /**< lower bound of the on-line contact stiffness estimate ... [N/m] */
    sc_real stiffness_max_n_m;         /**< ... and its upper bound [N/m] */
    sc_real impact_force_ratio;        /**< the guarded approach (and a re-approach) is slowed so that the force at first contact stays below this x the set-point on the estimated stiffness */
    /* normal tracking: de/dt = -k_v (e.u) u + k_n (e_F - e), renormalised */
    sc_real normal_gain_vel_per_s;     /**< k_v, the velocity-based normal gain; gain x period <= 1 [1/s] */
    sc_real normal_gain_force_per_s;   /**< k_n, the force-based gain with one made contact; gain x period <= 1 [1/s] */
    sc_real normal_gain_rest_per_s;    /**< force-based gain with one made contact while it does not slide (0: k_n); gain x period <= 1 [1/s] */
    sc_real normal_gain_multi_per_s;   /**< force-based gain with several made contacts (0: off); gain x period <= 1 [1/s] */
    sc_real normal_speed_min_mps;      /**< velocity-based update only above this contact-point speed ... [m/s] */
    sc_real normal_force_rate_max_nps; /**< ... and only while the contact force is steady: |d lambda/dt| (filtered, 20 ms) <= this ... [N/s] */
    sc_real normal_speed_ratio_max;    /**< ... and only while the force loop's normal speed is at most this fraction of the contact-point speed */
    sc_real normal_deviation_max_rad;  /**< a tracked normal farther than this from its TASK_NORMAL is a GEOMETRY fault [rad] */
    /* friction-aware force identification (docs/controller.md, 4.6) */
    sc_real friction_coefficient;      /**< Coulomb friction coefficient mu of the contacts for the force identification (0: frictionless); the default is the simulator's */
    sc_real friction_damping_n_s_m;    /**< c_t: below the Coulomb bound the friction force is this times the sliding speed (the simulator's default) [N s/m] */
    /* motion specification */
    sc_real distance_gain_per_s;       /**< TASK_MOTION mode 2 (distances): rate = gain (target - value); gain x period <= 1 [1/s] */
    sc_real distance_rate_max_mps;     /**< TASK_MOTION mode 2: clamp of each distance rate [m/s] */
    /* inverse kinematics and command limits */
    sc_real dls_damping;               /**< damping lambda of the damped least squares (metric units) [m/s] */
    sc_real speed_max_mps;             /**< cap of the tool-point speed (TASK_CONFIG.speed_max may only lower it) [m/s] */
    sc_real rate_max_radps;            /**< cap of the tool's angular speed [rad/s] */
    sc_real joint_speed_max_radps;     /**< cap of every joint speed command (also <= the arm's limit); at most the largest JOINT_CMD value that rounding keeps in the DBC range [rad/s] */
    sc_real joint_margin_rad;          /**< a joint closer than this to its limit is a JOINT_LIMIT fault [rad] */
    sc_real joint_accel_max_radps2;    /**< largest change of a joint command per second (not for stops) [rad/s^2] */
    /* supervision */
    sc_real force_max_n;               /**< cap of the contact force (TASK_CONFIG.force_max may only lower it) [N] */
    sc_real travel_max_m;              /**< cap of the approach travel (TASK_CONFIG.travel_max may only lower it) [m] */
    sc_real speed_fault_factor;        /**< a measured tool speed above factor x the speed limit (or a joint above factor x its cap) is SPEED_LIMIT */
    sc_real tracking_error_max_radps;  /**< a joint velocity this far from the previous command ... [rad/s] */
    uint32_t tracking_cycles;          /**< ... for more cycles than this is a TRACKING fault (0: off) [cycles] */
    uint32_t stale_cycles;             /**< more cycles than this without a fresh JOINT_STATE / FT_SENSOR is a fault [cycles] */
    uint32_t reject_window_cycles;     /**< n of the reject window: rejected frames (length, CRC, range, counter, MAC, freshness) count for this many cycles ... [cycles] */
    uint32_t reject_window_max;        /**< ... and k of them within the window latch the fault (CRC, or COUNTER when a counter error completes it) [frames] */
    int task_counter_strict;           /**< 1: a skipped TASK_* counter is a COUNTER fault too (otherwise it is only counted) */
    int lockstep;                      /**< 1: the F/T sample must carry the joint state's step number */
    int sensor_auth;                   /**< 1: take the sensor streams only authenticated: JOINT_STATE_SEC and FT_SENSOR_SEC with the sensor key (a plain JOINT_STATE / FT_SENSOR is rejected, reason MAC; docs/security.md) */
    uint32_t task_timeout_ms;          /**< while APPROACH / CONTACT, no accepted TASK_* frame for this long is TASK_TIMEOUT; the motion is ramped to zero over its second half (0: off) [ms] */
    int task_timeout_retract;          /**< 1: after the TASK_TIMEOUT stop, retract (then latch the fault) instead of holding */
    /* tare */
    uint32_t tare_cycles;              /**< samples averaged for the sensor bias at ARM [cycles] */
    sc_real tare_speed_max_radps;      /**< the arm counts as still below this joint speed [rad/s] */
    sc_real bias_track_tau_s;          /**< free-space bias tracking: while ARMED, or in APPROACH / CONTACT with no slot made, and the compensated force below contact_off_n, the bias follows the reading minus the tool's weight with this time constant (0: off, the bias is tared at ARM only) [s] */
    /* retract */
    sc_real retract_distance_m;        /**< STOP / RETRACT moves this far away, then IDLE [m] */
    sc_real retract_speed_mps;         /**< retract speed; <= speed_max_mps [m/s] */
    /* END fields */
} sc_ctrl_params;

/** Per-slot status bits in ::sc_ctrl_diag::slot_flags. */
enum {
    SC_CTRL_SLOT_EXPECTED = 1u << 0, /**< the task expects this slot */
    SC_CTRL_SLOT_MADE = 1u << 1,     /**< force above contact_on_n (hysteresis) */
    SC_CTRL_SLOT_LOST = 1u << 2,     /**< held and not made in CONTACT (lost, or held by a segment before it touched): being re-approached */
    SC_CTRL_SLOT_RELEASED = 1u << 3  /**< made when a program segment that does not hold it began: out of the model and the force loops (the motion may leave it) until it lets go */
};

/** Read-only diagnostics of the last step (for logs, tests and the app). */
typedef struct {
    uint8_t state;                       /**< ::sc_ctrl_state */
    uint8_t fault;                       /**< ::sc_ctrl_fault (latched) */
    sc_status fault_status;              /**< the status that caused the fault (core, protocol), SC_OK if none */
    uint8_t model;                       /**< active model: number of made contacts in it (a program's released slots are not) */
    uint8_t contacts;                    /**< bit k: slot k made */
    uint8_t n_slots;                     /**< expected slots of the task */
    uint8_t slot_flags[SC_CTRL_SLOTS];   /**< SC_CTRL_SLOT_* */
    uint8_t slot_vertex[SC_CTRL_SLOTS];  /**< tool vertex of each slot */
    sc_real force_n[SC_CTRL_SLOTS];      /**< identified contact force per slot (N), low-passed in APPROACH/CONTACT */
    sc_real force_setpoint_n[SC_CTRL_SLOTS]; /**< set-point per slot (N) */
    sc_real residual_n;                  /**< identification residual (N) */
    sc_real normal_base[SC_CTRL_SLOTS][3];   /**< tracked normals, base frame */
    sc_real contact_base[SC_CTRL_SLOTS][3];  /**< contact points, base frame (m) */
    sc_real wrench_env_base[6];          /**< compensated wrench of the environment on the tool, base frame, moment about the base origin */
    sc_real bias_sensor[6];              /**< tared sensor bias, sensor frame */
    sc_real tool_point_base[3];          /**< tool point, base frame (m) */
    sc_real twist_meas_base[6];          /**< measured twist J qd (base frame) */
    sc_real twist_cmd_base[6];           /**< commanded twist before DLS (base frame) */
    sc_real twist_motion_base[6];        /**< its motion part, projected on the twist space */
    sc_real rate[6];                     /**< coordinates of the motion part in the active basis */
    unsigned basis_n;                    /**< dimension of the active basis */
    sc_status model_status;              /**< SC_OK, or why the task's named two- or three-point model is degenerate this cycle (e.g. SC_ERR_PARALLEL_PLANES): the general model of its contacts runs instead, with LOCAL motion only */
    sc_real qd_cmd[6];                   /**< commanded joint velocities (rad/s), 0 when mode STOP */
    uint8_t mode;                        /**< ::sc_joint_mode of the last JOINT_CMD */
    uint16_t step;                       /**< step number of the last JOINT_CMD */
    sc_real travel_m;                    /**< approach travel (m) */
    sc_real stiffness_n_m[SC_CTRL_SLOTS]; /**< on-line contact stiffness estimate per slot (N/m) */
    sc_real force_gain_mps_per_n[SC_CTRL_SLOTS]; /**< force-loop gain per slot (m/s/N): force_bandwidth_radps over the estimate, capped */
    sc_real approach_speed_mps;          /**< approach speed in use (m/s): the task's, limited by the impact bound */
    sc_real sigma_rad, d1_m, d2_m;       /**< seam diagnostics (two/three-point) */
    uint32_t cycle;                      /**< steps since init */
    uint32_t crc_errors;                 /**< CRC and bad-length frames of consumed IDs since init/CLEAR_DIAG (RESET keeps it) */
    uint32_t counter_errors;             /**< alive-counter errors of consumed IDs since init/CLEAR_DIAG */
    uint32_t range_errors;               /**< CRC-valid frames with an out-of-range signal (ignored) */
    uint32_t stale_total;                /**< cycles with a missing or stale sensor frame */
    uint32_t late_total;                 /**< late cycles */
    uint32_t exec_ns;                    /**< last reported execution time (ns) */
    uint32_t rx_dropped;                 /**< last reported kernel receive drops (sc_ctrl_report_rx_dropped) */
    int tared;                           /**< bias tared since the last ARM */
    uint32_t rejects;                    /**< rejected frames (every ::sc_reject_reason) since init/CLEAR_DIAG, saturating */
    uint32_t reject_id;                  /**< CAN ID of the last rejected frame (0: none) */
    uint8_t reject_reason;               /**< ::sc_reject_reason of the last rejected frame */
    uint8_t reject_window;               /**< rejects within the last reject_window_cycles cycles, as of the last CTRL_STATUS snapshot */
    uint8_t reset_refused;               /**< fault whose cause still held at the last refused RESET (0: the last RESET was not refused) */
    uint8_t segment;                     /**< active program segment (SC_CTRL_NO_SEGMENT: none runs) */
    uint8_t segment_event;               /**< the last segment transition: bits 0..3 the condition's ::sc_cond_kind, 4..5 its number, 6..7 its ::sc_cond_action (0: none since START) */
    uint8_t hold;                        /**< bit k: slot k is held (must be made for the task's model; re-approached when lost) */
    uint8_t program_error;               /**< ::sc_program_error of the last ARM */
    uint8_t program_error_segment;       /**< its segment (SC_CTRL_NO_SEGMENT: the program as a whole) */
    uint32_t segment_cycles;             /**< cycles the active segment has run */
    sc_real segment_path_m;              /**< tool-point path since the active segment began (m) */
} sc_ctrl_diag;

/** One stored program segment: TASK_MOTION (segment = index + 1) and TASK_SEGMENT. */
typedef struct {
    sc_proto_task_motion motion;         /**< its motion specification (zero, mode BASIS_RATES, until a TASK_MOTION names it: hold still) */
    sc_proto_task_segment end;           /**< held slots, set-points, stop conditions */
    uint8_t have;                        /**< 1: its TASK_SEGMENT was received */
} sc_ctrl_segment;

/**
 * The controller. Caller-owned; initialise with sc_ctrl_init(). Treat every
 * field as private: read the state through sc_ctrl_diagnostics().
 */
typedef struct {
    /* configuration (copied at init) */
    sc_arm arm;                          /**< arm description */
    sc_ctrl_tool tool;                   /**< tool */
    sc_ctrl_params params;               /**< parameters */
    sc_real period_s;                    /**< params.period_us in seconds (s) */
    sc_real tool_point_flange[3];        /**< the tool point used (params override or the tool's TCP), flange frame (m) */
    sc_real cos_deviation;               /**< cos(params.normal_deviation_max_rad) */
    sc_kin_arm kin;                      /**< the arm prepared once at init (checked, cos/sin of the DH alphas) */
    sc_real dls_joint_scale;             /**< min over joints of params.joint_speed_max_radps / arm.qd_max_rad_s (<= 1) */
    sc_real qd_cap_radps[SC_ARM_JOINTS]; /**< each joint's speed cap of the solves: dls_joint_scale x its limit (rad/s) */
    const char *bad_field;               /**< name of the invalid key after a failed init, else NULL */
    int initialised;                     /**< 1 after a successful init */

    /* receive side */
    sc_e2e_rx e2e[SC_PROTO_MSG_COUNT];   /**< alive-counter state per message */
    sc_proto_joint_state js;             /**< latest joint state */
    sc_proto_ft_sensor ft;               /**< latest F/T sample */
    int js_new, ft_new;                  /**< arrived since the last step */
    int js_seen, ft_seen;                /**< ever received since init/RESET */
    uint32_t js_stale, ft_stale;         /**< consecutive steps without a fresh frame */
    int bus_off;                         /**< bus-off reported */
    sc_secoc_rx sec_rx;                  /**< operator link: key of the TASK_* frames, this controller's epoch, last freshness per ID (kept over RESET) */
    sc_secoc_tx sec_tx;                  /**< drive link: key of the JOINT_CMD frames, the drives' epoch (DRIVE_STATUS), freshness counter */
    sc_secoc_rx sec_sensor;              /**< sensor link (params.sensor_auth): key of JOINT_STATE_SEC / FT_SENSOR_SEC, this controller's epoch, last freshness per ID */
    sc_proto_drive_status drive;         /**< last DRIVE_STATUS (the drives' epoch and their rejected commands) */

    /* task (from TASK_* frames) */
    sc_proto_task_config task;           /**< last TASK_CONFIG */
    int task_valid;                      /**< a TASK_CONFIG was received */
    sc_proto_task_normal normal_msg[SC_CTRL_SLOTS]; /**< last TASK_NORMAL per slot */
    int normal_valid[SC_CTRL_SLOTS];     /**< received per slot */
    sc_real force_sp_n[SC_CTRL_SLOTS];   /**< force set-points (N) */
    sc_real force_ref_n[SC_CTRL_SLOTS];  /**< the force loops' references (N): the set-points, or on their way to them at force_ramp_n_per_s */
    uint8_t ramping;                     /**< bit k: force_ref_n[k] is ramping to force_sp_n[k] */
    uint8_t motion_mode;                 /**< active ::sc_motion_mode */
    uint8_t motion_mask[3][SC_CTRL_SLOTS]; /**< per mode: [0] rates, [1] local per slot, [2] distances (mask in [mode][0] for modes 0, 2) */
    sc_real motion_value[3][SC_CTRL_SLOTS][6]; /**< values per mode (and slot for LOCAL) */

    /* armed task (validated copy) */
    unsigned n_slots;                    /**< expected contacts */
    uint8_t slot_vertex[SC_CTRL_SLOTS];  /**< vertex of each slot */
    sc_real normal0_base[SC_CTRL_SLOTS][3]; /**< initial normals (unit, base frame) */
    sc_real approach_dir_base[3];        /**< unit approach direction (base frame) */
    sc_real approach_speed_mps;          /**< approach speed (m/s) */
    sc_real travel_max_m;                /**< effective approach-travel cap: min(task, params) (m) */
    sc_real force_max_n;                 /**< effective contact-force cap (N) */
    sc_real speed_max_mps;               /**< effective tool-point speed cap (m/s) */
    unsigned base_i;                     /**< three-point base slot */

    /* state */
    uint8_t state, fault;                /**< ::sc_ctrl_state, ::sc_ctrl_fault */
    sc_status fault_status;              /**< cause */
    uint8_t reported_state, reported_fault; /**< those of the last CTRL_STATUS snapshot */
    int reported_once;                   /**< a CTRL_STATUS snapshot was taken (0: take one, the next step) */
    int sensor_link_up;                  /**< params.sensor_auth: a secured sensor frame was accepted (until then CTRL_STATUS, with the epoch the sensors sign for, goes out every SC_CTRL_EVENT_REPORT_CYCLES + 1 steps) */
    int taring, start_pending, enter_pending; /**< tare running; START waiting for the tare; entry action due (written by the state machine, src/ctrl/state.c) */
    uint32_t tare_count;                 /**< samples in tare_sum */
    sc_real tare_sum_sensor[6];          /**< sum of still-arm readings minus gravity, sensor frame */
    sc_real bias_sensor[6];              /**< sensor bias, sensor frame */
    sc_real normal_base[SC_CTRL_SLOTS][3]; /**< tracked normals (unit, base frame) */
    uint8_t slot_flags[SC_CTRL_SLOTS];   /**< SC_CTRL_SLOT_* */
    uint32_t below[SC_CTRL_SLOTS];       /**< consecutive cycles below contact_off_n */
    uint32_t above[SC_CTRL_SLOTS];       /**< consecutive cycles above contact_on_n */
    uint32_t tracking_count;             /**< consecutive cycles the arm did not follow */
    sc_real lambda_f_n[SC_CTRL_SLOTS];   /**< low-passed contact forces (N) */
    sc_real force_alpha;                 /**< coefficient of that low-pass */
    sc_real lambda_prev_n[SC_CTRL_SLOTS]; /**< contact force of the previous cycle (N) */
    sc_real lambda_rate_nps[SC_CTRL_SLOTS]; /**< its filtered rate (N/s) */
    sc_real normal_speed_cmd_mps[SC_CTRL_SLOTS]; /**< force-loop (or re-approach) speed along +normal commanded last cycle (m/s) */
    sc_real stiffness_n_m[SC_CTRL_SLOTS]; /**< on-line contact stiffness estimate per slot (N/m), within [stiffness_min_n_m, stiffness_max_n_m] */
    sc_real stiff_sxy[SC_CTRL_SLOTS];    /**< its regression sums, low-passed: force rate x penetration rate (N/s^2) ... */
    sc_real stiff_sxx[SC_CTRL_SLOTS];    /**< ... and penetration rate squared (m^2/s^2) */
    sc_real lambda_raw_prev_n[SC_CTRL_SLOTS]; /**< unfiltered contact force of the previous cycle (N) */
    sc_real force_gain_mps_per_n[SC_CTRL_SLOTS]; /**< force-loop gain per slot this cycle (m/s/N) */
    sc_real force_gain_max;              /**< the tool-inertia cap of a scheduled gain (m/s/N; set at init) */
    sc_real stiffness0_n_m;              /**< start of every estimate: contact_stiffness_n_m, or stiffness_max_n_m when that is 0 (set at init) */
    sc_real force_gain0_mps_per_n;       /**< the gain on that stiffness (set at init) */
    sc_real force_bandwidth_radps;       /**< force_bandwidth_radps, limited to sc_ctrl_force_bandwidth_max() (set at init) */
    sc_real approach_lim_mps;            /**< approach and re-approach speed this cycle: the task's, limited by the impact bound (m/s) */
    sc_real approach_r_rad_per_m;        /**< the approach's largest joint speed per tool-point speed, last measured (rad/m; 0: not yet) */
    sc_real lost_ref_base[SC_CTRL_SLOTS][3]; /**< vertex centre when the slot was lost, base frame (m) */
    sc_real start_point_base[3];         /**< tool point at the start of the approach, base frame (m) */
    sc_real retract_dir_base[3];         /**< unit retract direction, base frame */
    sc_real retract_point_base[3];       /**< tool point at the start of the retract, base frame (m) */
    sc_real seam_ref_base[3];            /**< fixed seam reference point of the distance spec, base frame (m) */
    int seam_ref_valid;                  /**< seam_ref set for the current two-point phase */
    int approach_stalled;                /**< the projected approach is too slow: missing contacts pushed along -normal */
    uint8_t hold;                        /**< bit k: slot k is held: the armed task's slots, or the active segment's */
    uint8_t segment;                     /**< active program segment (SC_CTRL_NO_SEGMENT: none) */
    uint8_t program_len;                 /**< TASK_CMD PROGRAM's segment count (0: no program) */
    uint32_t segment_cycles;             /**< cycles of the active segment */
    sc_real segment_path_m;              /**< the tool point's path in it (m) */
    sc_real segment_prev_base[3];        /**< the tool point of the previous cycle, base frame (m) */
    sc_real qd_hold_radps[6];            /**< last command (held for a cycle without fresh joint state) (rad/s) */
    sc_real twist_hold_base[6];          /**< the twist of that command (base frame; zero with it): where the acceleration limit blends from */
    sc_real qd_residual_radps[6];        /**< rounding error of the wire's SC_PROTO_JOINT_CMD_QD_RES steps, fed back (rad/s) */
    sc_e2e_tx tx_cmd, tx_status, tx_model; /**< alive counters of the frames sent */
    /* the report pipeline (docs/controller.md, "Report schedule") */
    sc_proto_ctrl_status rep_status;     /**< CTRL_STATUS snapshot of the current report period */
    sc_proto_ctrl_model rep_model;       /**< CTRL_MODEL snapshot of the current report period */
    sc_can_frame rep_status_frame, rep_model_frame; /**< the two frames being encoded */
    sc_proto_staged rep_status_work, rep_model_work; /**< their signals between stages */
    unsigned rep_status_next;            /**< CTRL_STATUS pipeline: 0 empty, k = 1..SC_PROTO_CTRL_STATUS_STAGES stage k - 1 due, then the seal */
    unsigned rep_model_next;             /**< CTRL_MODEL pipeline: 0 empty, 1 snapshot and stage 0 due, k = 2..SC_PROTO_CTRL_MODEL_STAGES stage k - 1 due, then the seal */
    int rep_model_live;                  /**< the CTRL_MODEL frame is in the pipeline (0: failed stage, or none) */
    uint32_t cycle;                      /**< steps since init */
    /* the error totals (crc_errors .. rx_dropped) live in diag alone, written where they change */
    sc_ctrl_diag diag;                   /**< diagnostics of the last step */

    /* scratch of one step (kept here, not on the step's stack) */
    sc_general work_force;               /**< general model of the force-controlled slots */
    /** A cycle builds either the general model of the made slots (a slot
     *  lost or not yet made) or the full task's contact model, never both:
     *  they share their storage. */
    union {
        sc_general made;                 /**< general model of the made slots */
        struct {
            sc_two_point two;            /**< two-point model */
            sc_three_point three;        /**< three-point model */
        } full;                          /**< the full task's contact model */
    } work_model;
    sc_basis work_jac;                   /**< Jacobian */
    sc_basis work_basis;                 /**< active motion basis */
    sc_kin_dls_factored work_dls;        /**< the DLS factorisation, shared by its solve and the refinement */
    /** A cycle's motion part runs one mode: the distance solve and the
     *  local specification share their storage. */
    union {
        sc_qr qr;                        /**< distance-rate solve (DISTANCES) */
        sc_motion_local_scratch local;   /**< local motion specification (LOCAL), off the step's stack */
    } work_motion;

    /* the reject window, the fault causes and the task heartbeat (at the
     * end: the offsets of the fields above stay small on the target) */
    uint32_t reject_cycle[SC_CTRL_REJECT_WINDOW_MAX]; /**< cycle (c->cycle) of the last rejects, a ring */
    unsigned reject_head;                /**< next slot of reject_cycle */
    unsigned reject_n;                   /**< valid entries of reject_cycle (<= reject_window_max) */
    uint32_t causes;                     /**< bit f: the cause of fault f held at the last sensed step (run_cycle) */
    uint32_t task_seen_cycle;            /**< cycle of the last accepted TASK_* frame (the task heartbeat) */
    uint32_t task_timeout_cycles;        /**< params.task_timeout_ms in cycles, rounded up (0: off) */
    int timeout_retract;                 /**< a TASK_TIMEOUT is retracting: RETRACTED latches the fault */
    sc_ctrl_segment program[SC_CTRL_SEGMENTS]; /**< the task program as received (TASK_SEGMENT, TASK_MOTION segment 1..16), checked at ARM */
} sc_ctrl;

/** What one step sends. */
typedef struct {
    unsigned n_frames;                   /**< frames to send, 1..SC_CTRL_MAX_TX (0 only when the step failed with SC_ERR_NULL_ARG/BAD_PARAM); frame[k] for k >= n_frames is not written */
    sc_can_frame frame[SC_CTRL_MAX_TX];  /**< frame[0] is always the JOINT_CMD */
    sc_proto_joint_cmd cmd;              /**< the JOINT_CMD in physical units, as encoded */
} sc_ctrl_out;

/** Fill `p` with the documented defaults. Cannot fail (NULL ignored). O(1). */
void sc_ctrl_params_default(sc_ctrl_params *p);

/**
 * Check parameters: every value finite and in its documented range (see
 * docs/controller.md), cross-checks (contact_off_n < contact_on_n,
 * gains * period <= 1, ...).
 * @retval SC_OK
 * @retval SC_ERR_NULL_ARG p is NULL
 * @retval SC_ERR_BAD_CONFIG `*field` (may be NULL) names the offending key
 * Cost: O(1).
 */
sc_status sc_ctrl_params_check(const sc_ctrl_params *p, const char **field);

/**
 * The largest force-loop bandwidth the stability condition admits for
 * these parameters (rad/s; docs/controller.md, 4.7): phase margin >= 45
 * degrees with the contact-force low-pass at w_f = 2 pi force_filter_hz and
 * the loop delay (1 + force_delay_cycles) period,
 * w_c (1 / w_f + (1 + d) T) <= pi / 4 (sufficient, since atan(x) <= x).
 * sc_ctrl_init() limits force_bandwidth_radps to it. `p` must have passed
 * sc_ctrl_params_check() (period > 0). Cost: O(1), two divisions.
 */
sc_real sc_ctrl_force_bandwidth_max(const sc_ctrl_params *p);

/**
 * Check a tool: 1..8 finite vertices, radius >= 0, mass >= 0, finite centre
 * of mass, sensor rotation orthonormal (within 1e-3).
 * @retval SC_OK, SC_ERR_NULL_ARG, SC_ERR_BAD_CONFIG (`*field` names the tool key)
 */
sc_status sc_ctrl_tool_check(const sc_ctrl_tool *tool, const char **field);

/**
 * Initialise `ctrl`: validate and copy the arm (sc_arm_check), the tool and
 * the parameters; state IDLE, no fault, counters zero.
 * @retval SC_OK
 * @retval SC_ERR_NULL_ARG a pointer is NULL
 * @retval SC_ERR_BAD_CONFIG a parameter or tool value is invalid: sc_ctrl_init_error() names the key
 * @retval sc_arm_check()'s status for a bad arm (init_error "arm")
 * On failure ctrl is zeroed except the error name, and every other call
 * refuses to run (sc_ctrl_step() returns SC_ERR_BAD_PARAM).
 * Cost: O(1), no FK.
 */
sc_status sc_ctrl_init(sc_ctrl *ctrl, const sc_arm *arm, const sc_ctrl_tool *tool, const sc_ctrl_params *params);

/**
 * Install the two link keys (SC_SECOC_KEY_LEN bytes each, secoc.h) and this
 * controller's SecOC epoch, a random value the caller draws at start
 * (CTRL_STATUS announces it; an operator authenticates TASK_* frames for it).
 * `operator_key` authenticates the TASK_* frames the controller accepts;
 * `drive_key` signs its JOINT_CMD frames, for the epoch the drives announce
 * in DRIVE_STATUS. Until keys are installed (sc_ctrl_init clears them) every
 * TASK_* frame is rejected (SC_ERR_MAC) and every JOINT_CMD goes out
 * unsigned (fv = mac = 0), which the drives reject: nothing moves.
 * Calling it again installs new keys and restarts the freshness state.
 * @retval SC_OK
 * @retval SC_ERR_NULL_ARG a pointer is NULL
 * @retval SC_ERR_BAD_PARAM not initialised
 * Cost: two AES key expansions and two AES blocks.
 */
sc_status sc_ctrl_set_keys(sc_ctrl *ctrl, const uint8_t *operator_key, const uint8_t *drive_key, uint32_t epoch);

/**
 * Install the sensor link's key (SC_SECOC_KEY_LEN bytes): with params.sensor_auth
 * the controller takes the sensor streams only as JOINT_STATE_SEC and
 * FT_SENSOR_SEC authenticated with it for this controller's epoch (the one of
 * sc_ctrl_set_keys(): call that first). Without a key, or with sensor_auth = 0,
 * no secured sensor frame is accepted. Calling it again restarts the link's
 * freshness state.
 * @retval SC_OK
 * @retval SC_ERR_NULL_ARG a pointer is NULL
 * @retval SC_ERR_BAD_PARAM not initialised
 * Cost: one AES key expansion and one AES block.
 */
sc_status sc_ctrl_set_sensor_key(sc_ctrl *ctrl, const uint8_t *sensor_key);

/** Name of the key that made sc_ctrl_init() fail (a static string), or NULL. O(1). */
const char *sc_ctrl_init_error(const sc_ctrl *ctrl);

/**
 * Feed one received frame. Consumed IDs: JOINT_STATE, FT_SENSOR and the
 * six TASK_* frames; every other ID is ignored (SC_OK). Each consumed
 * frame is decoded and checked end to end:
 * - a CRC mismatch, a wrong length, a sensor-stream signal out of range,
 *   a repeated alive counter or a skipped one of JOINT_STATE / FT_SENSOR
 *   rejects the frame (ctrl_reject(): counted, CTRL_STATUS.rejects and
 *   reject_id/_reason); reject_window_max rejects within
 *   reject_window_cycles cycles latch CRC (COUNTER when a counter error
 *   completes the window); a skipped TASK_* counter is accepted and only
 *   counted (a restarted script) unless task_counter_strict;
 * - a TASK_* frame with a valid CRC but a field out of range (or a
 *   TASK_MOTION mode/slot out of range, an unknown command) latches
 *   COMMAND at once: it is authentic but invalid;
 * - every accepted TASK_* frame is the task heartbeat (task_timeout_ms);
 * - an error frame (SC_CAN_FLAG_ERR) whose class has SC_CTRL_CAN_ERR_BUSOFF
 *   latches BUS_OFF.
 * Task commands act at once, in arrival order (ABORT latches ABORTED;
 * RESET clears a fault once its cause is gone, else it is refused and
 * reset_refused names the fault; CLEAR_DIAG clears the counters); state
 * entry work that needs the sensors happens in the next step.
 * @retval SC_OK (also for ignored IDs), SC_ERR_NULL_ARG, SC_ERR_BAD_PARAM (not initialised),
 *         or the decode/E2E status of a rejected frame (SC_ERR_CRC, SC_ERR_BAD_FRAME,
 *         SC_ERR_RANGE, SC_ERR_COUNTER), SC_ERR_BUS_OFF for a bus-off error frame.
 * Cost: one decode (~1 us) plus O(1); a reject O(SC_CTRL_REJECT_WINDOW_MAX).
 */
sc_status sc_ctrl_rx(sc_ctrl *ctrl, const sc_can_frame *frame);

/**
 * Non-zero when a new JOINT_STATE and a new FT_SENSOR have both arrived
 * since the last step (with `lockstep`: of the same step number), i.e. the
 * step should run now. O(1). NULL gives 0.
 */
int sc_ctrl_ready(const sc_ctrl *ctrl);

/**
 * Run one control cycle and fill `out` with the frames to send (JOINT_CMD
 * first). Call once per period: when sc_ctrl_ready(), or when a period has
 * passed without it (the missing frame then counts as stale).
 * @retval SC_OK the step ran; out holds 1..3 frames (a fault is reported in
 *         the frames and sc_ctrl_diagnostics(), not as a status)
 * @retval SC_ERR_NULL_ARG, SC_ERR_BAD_PARAM (ctrl not initialised); out->n_frames = 0
 * Cost: fixed; one FK with the Jacobian, <= 4 QRs of 6 x 3, one 6 x 6
 * Cholesky, one JOINT_CMD encode and one stage of a report (measured:
 * docs/performance.md on the host, docs/firmware.md on a Cortex-M4F).
 */
sc_status sc_ctrl_step(sc_ctrl *ctrl, sc_ctrl_out *out);

/**
 * Bus-error entry: the port reported `status` (SC_ERR_BUS_OFF latches the
 * BUS_OFF fault; other statuses are ignored). The app calls it when send or
 * recv returns SC_ERR_BUS_OFF. Cannot fail (NULL ignored). O(1).
 */
void sc_ctrl_bus_error(sc_ctrl *ctrl, sc_status status);

/**
 * Report the measured execution time of the last step (ns): shown in the
 * next CTRL_STATUS.exec_us; above late_us the late counter increases.
 * Cannot fail (NULL ignored). O(1).
 */
void sc_ctrl_report_exec(sc_ctrl *ctrl, uint32_t exec_ns);

/**
 * Report the frames the port's receive queue lost (the host: the kernel's
 * SO_RXQ_OVFL count of the controller's socket, cumulative since it was
 * opened): shown in the next CTRL_STATUS snapshot's rx_dropped (saturating at
 * 65535). The core never asks the OS; the caller passes the port's count,
 * typically once per step. Never reset (RESET keeps it). Cannot fail (NULL
 * or an uninitialised controller ignored). O(1).
 */
void sc_ctrl_report_rx_dropped(sc_ctrl *ctrl, uint32_t dropped);

/**
 * A JOINT_CMD with mode STOP and zero velocities answering the last joint
 * state (for a clean exit). Uses the JOINT_CMD alive counter; signed as the
 * step signs its JOINT_CMD (sealed unsigned without the drives' epoch).
 * @retval SC_OK, SC_ERR_NULL_ARG. Cost: one pack, one CRC, one MAC.
 */
sc_status sc_ctrl_stop_frame(sc_ctrl *ctrl, sc_can_frame *frame);

/** Diagnostics of the last step (never NULL for a non-NULL ctrl). O(1). */
const sc_ctrl_diag *sc_ctrl_diagnostics(const sc_ctrl *ctrl);

/** Name of a state ("IDLE", ..., "FAULT"; "?" out of range). O(1). */
const char *sc_ctrl_state_name(unsigned state);

/** Name of a fault as in the DBC ("NONE", "STATE_STALE", ...; "?" out of range). O(1). */
const char *sc_ctrl_fault_name(unsigned fault);

/**
 * The IDs the controller consumes (for receive filters): JOINT_STATE,
 * JOINT_STATE_SEC, FT_SENSOR, FT_SENSOR_SEC, DRIVE_STATUS, TASK_CMD,
 * TASK_CONFIG, TASK_NORMAL, TASK_FORCE, TASK_MOTION, TASK_SEGMENT. Returns their number
 * (11) and writes up to `n` of them to `ids`. O(1).
 */
unsigned sc_ctrl_rx_ids(uint32_t *ids, unsigned n);

/* ======================================================================== */
/* Configuration files (src/ctrl/config.c; uses kvconf, not the OS)          */
/* ======================================================================== */

/** Size of the tool-path buffer of sc_ctrl_config_from_kv(). */
#define SC_CTRL_PATH_MAX 256u

/**
 * Read the controller configuration from a parsed file: every key of
 * docs/controller.md (absent keys keep the defaults of
 * sc_ctrl_params_default()), the required `tool` path (resolved against the
 * file's directory), then sc_ctrl_params_check(); unknown keys are refused
 * (sc_kv_unused()).
 * @retval SC_OK
 * @retval SC_ERR_BAD_CONFIG sc_kv_message(kv) names file, line and key
 * @retval SC_ERR_NULL_ARG
 */
sc_status sc_ctrl_config_from_kv(sc_kv *kv, sc_ctrl_params *params, char tool_path[SC_CTRL_PATH_MAX]);

/**
 * Read a tool file (the simulator's format, sim/tools/ *.tool; see
 * docs/controller.md) into `tool`; keys the controller does not need (the
 * simulator's inertia, friction, ...) are accepted and ignored.
 * @retval SC_OK, SC_ERR_BAD_CONFIG (message names file, line and key), SC_ERR_NULL_ARG
 */
sc_status sc_ctrl_tool_from_kv(sc_kv *kv, sc_ctrl_tool *tool);

#endif /* SEAMCTL_CONTROLLER_H */
