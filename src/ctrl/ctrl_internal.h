/*
 * Private interface between the stages of the controller step (src/ctrl/).
 * Not installed, not part of the API: include/seamctl/controller.h is.
 *
 * One cycle, stage by stage (docs/controller.md, "One cycle"):
 *
 *   receive.c    frames in: decode, E2E, task storage, commands -> events;
 *                freshness of the sensor streams at the start of a step
 *   task.c       the task's validation at ARM (the armed copy)
 *   state.c      the state machine: one transition table, ctrl_fire() the
 *                only writer of sc_ctrl::state, its entry/exit actions
 *   sense.c      kinematics, compensated wrench, the tare
 *   supervise.c  limits on the measured state and the contact force
 *   contacts.c   force identification, made/lost, travel, normal tracking
 *   program.c    task programs: the check at ARM, a segment's conditions
 *                and transitions in CONTACT
 *   model.c      which contact model and basis, the force-controlled twists
 *   twist.c      the motion part of the twist and the force loop
 *   command.c    DLS, acceleration limit, wire rounding, JOINT_CMD
 *   report.c     diagnostics, the CTRL_STATUS / CTRL_MODEL pipeline
 *   step.c       sc_ctrl_step(): the order of the stages
 *   init.c       sc_ctrl_init() and the small entries; params.c the
 *                parameter table; config.c (host only) the key=value reader
 *
 * Every function here has the controller's contract: no OS, no heap, no
 * clock, loops bounded by SC_CTRL_SLOTS, SC_CTRL_MAX_VERTICES or the six
 * joints, and no non-finite value leaves a stage without a fault. Functions
 * that return int return 0 when they raised a fault (ctrl_fault()), after
 * which the caller stops the cycle.
 */
#ifndef SEAMCTL_CTRL_INTERNAL_H
#define SEAMCTL_CTRL_INTERNAL_H

#include "seamctl/controller.h"
#include "ctrl_math.h"

/*
 * CTRL_STAGE: the linkage of the functions between the stages. The builds
 * that ship (the host libraries, the firmware) compile the step as one
 * translation unit (src/ctrl/module.mk: build/gen/ctrl_step.c includes
 * every file of the step, with SC_CTRL_ONE_UNIT), where these functions are
 * static and the compiler inlines a stage into the cycle as if the step
 * were one file: the cycle costs what it cost before the split. The tests
 * compile each file alone (which proves it self-contained), where they are
 * external. Functions without it (ctrl_transitions and the names) are the
 * docs check's view of the table.
 */
#ifdef SC_CTRL_ONE_UNIT
#define CTRL_STAGE static
#else
#define CTRL_STAGE
#endif

/* CTRL_COLD: a function on the fault paths, or outside the steady contact
 * cycle the budget measures (the approach's speed limit) (GCC, clang): the
 * compiler lays the cycle out for the steady case and keeps these small. */
#if defined(__GNUC__)
#define CTRL_COLD __attribute__((cold))
#else
#define CTRL_COLD
#endif

/** In a check `sc_status f(..., const char **field)`: unless `cond`, name
 * the offending key in *field (when field is not NULL) and return
 * SC_ERR_BAD_CONFIG. */
#define CTRL_REQUIRE(cond, name)          \
    do {                                  \
        if (!(cond)) {                    \
            if (field != NULL) {          \
                *field = (name);          \
            }                             \
            return SC_ERR_BAD_CONFIG;     \
        }                                 \
    } while (0)

/* ---- state.c: the state machine ------------------------------------------ */

/** What can change the state. The transition table in state.c maps
 * (state, event, guard) to (next state, action); docs/controller.md,
 * "State machine", is checked against it (tests/ctrl/test_state.c). */
typedef enum {
    CTRL_EV_FAULT = 0,   /**< a supervision, decode or geometry fault (ctrl_fault) */
    CTRL_EV_ARM,         /**< TASK_CMD ARM with a valid task */
    CTRL_EV_START,       /**< TASK_CMD START */
    CTRL_EV_STOP,        /**< TASK_CMD STOP */
    CTRL_EV_RETRACT,     /**< TASK_CMD RETRACT */
    CTRL_EV_ABORT,       /**< TASK_CMD ABORT */
    CTRL_EV_RESET,       /**< TASK_CMD RESET */
    CTRL_EV_BAD_COMMAND, /**< a TASK_CMD command code the controller does not know */
    CTRL_EV_TASK_EDIT,   /**< TASK_CONFIG or TASK_NORMAL accepted (not while moving) */
    CTRL_EV_TARED,       /**< the tare has averaged tare_cycles still samples */
    CTRL_EV_ALL_MADE,    /**< every held contact is made (every expected one without a program) */
    CTRL_EV_RETRACTED,   /**< the retract distance is covered, or there is nowhere to retract to */
    CTRL_EV_TASK_TIMEOUT,/**< no accepted TASK_* frame for task_timeout_ms while moving (the ramp is done) */
    CTRL_EV_COUNT
} ctrl_event;

/** Guards of a transition row: a condition on the controller besides its state. */
typedef enum {
    CTRL_G_NONE = 0,   /**< always */
    CTRL_G_TARING,     /**< a tare is running (IDLE after ARM) */
    CTRL_G_NOT_TARING, /**< no tare is running */
    CTRL_G_SLOTS,      /**< the armed task expects at least one contact */
    CTRL_G_NO_SLOTS,   /**< the armed task is free motion (model 0) */
    CTRL_G_CAUSE_GONE, /**< the latched fault's cause is gone (ctrl_fault_cause_held() is 0) */
    CTRL_G_CAUSE_HELD, /**< the latched fault's cause still holds */
    CTRL_G_HOLD,       /**< task_timeout_retract is off: a timed-out task holds */
    CTRL_G_RETRACT,    /**< task_timeout_retract is on: a timed-out task retracts */
    CTRL_G_TIMED_OUT,  /**< this RETRACT follows a TASK_TIMEOUT */
    CTRL_G_NOT_TIMED_OUT, /**< this RETRACT was commanded */
    CTRL_G_COUNT
} ctrl_guard;

/** Actions of a transition row, run after the state is written. */
typedef enum {
    CTRL_A_NONE = 0,     /**< nothing */
    CTRL_A_LATCH,        /**< latch the fault: stop, clear the tare and pending starts, zero the held command */
    CTRL_A_GO_IDLE,      /**< stop: clear the tare, pending starts and entries, zero the held command */
    CTRL_A_DISARM,       /**< GO_IDLE and forget the tare result */
    CTRL_A_RESET_FAULT,  /**< GO_IDLE, clear the fault and the receive state (E2E, freshness); the diagnostic counters stay */
    CTRL_A_TARE_START,   /**< start the tare: zero its sum and count */
    CTRL_A_START_PENDING,/**< remember the START until the tare is done */
    CTRL_A_ENTER,        /**< the state's entry action is due: it needs the sensed pose (ctrl_state_enter) */
    CTRL_A_ARMED,        /**< the tare is done; a pending START fires now */
    CTRL_A_REFUSE_RESET, /**< RESET refused: the fault stays, reset_refused names it */
    CTRL_A_TIMEOUT_RETRACT, /**< ENTER the retract of a timed-out task (its RETRACTED latches TASK_TIMEOUT) */
    CTRL_A_COUNT
} ctrl_action;

/** One row of the transition table. */
typedef struct {
    uint8_t from_mask;  /**< bit s: the row applies in state s (::sc_ctrl_state) */
    uint8_t event;      /**< ::ctrl_event */
    uint8_t guard;      /**< ::ctrl_guard */
    uint8_t next;       /**< the state afterwards */
    uint8_t action;     /**< ::ctrl_action */
    uint8_t fault;      /**< CTRL_A_LATCH: the fault it latches (SC_CTRL_FAULT_NONE: the caller's) */
    sc_status status;   /**< ... and its status (the caller's for CTRL_EV_FAULT) */
} ctrl_transition;

/** The transition table and its number of rows (for the docs check). O(1). */
const ctrl_transition *ctrl_transitions(unsigned *n_rows);

/** Name of an event, guard or action as the docs write it ("START", "taring", "LATCH"). O(1). */
const char *ctrl_event_name(unsigned ev);
const char *ctrl_guard_name(unsigned g);
const char *ctrl_action_name(unsigned a);

/**
 * Apply `ev`: the first row that matches the state, the event and its guard
 * writes the next state, then runs its action. No row: nothing happens (the
 * event is ignored in that state). `fault`/`st` are the fault and status of
 * a CTRL_EV_FAULT (ignored for the others). The only writer of c->state.
 * Cost: a scan of the table (~30 rows); an action is O(1) or O(messages).
 */
CTRL_STAGE void ctrl_fire(sc_ctrl *c, ctrl_event ev, uint8_t fault, sc_status st);

/** Raise a fault: ctrl_fire(c, CTRL_EV_FAULT, fault, st). The first fault wins (latched). */
CTRL_STAGE CTRL_COLD void ctrl_fault(sc_ctrl *c, uint8_t fault, sc_status st);

/**
 * 1 while the cause of the latched fault still holds (docs/controller.md,
 * "Faults": one table, src/ctrl/state.c, says per fault what "gone" means:
 * fresh sensor frames again, the reject window below reject_window_max, the
 * limit no longer exceeded at the last sensed step, ...). 0 without a fault.
 * Cost: O(SC_CTRL_REJECT_WINDOW_MAX).
 */
CTRL_STAGE int ctrl_fault_cause_held(const sc_ctrl *c);

/** Rejects within the last reject_window_cycles cycles. O(SC_CTRL_REJECT_WINDOW_MAX). */
CTRL_STAGE unsigned ctrl_reject_window(const sc_ctrl *c);

/**
 * A received frame of a consumed ID (`can_id`) was rejected for `reason`
 * (::sc_reject_reason): count it (totals, last ID and reason, the
 * reject window) and latch CRC (COUNTER when the reason is COUNTER) once
 * reject_window_max rejects fall within reject_window_cycles cycles. The
 * frame itself must be dropped by the caller. The authentication layer
 * calls it with SC_REJECT_MAC / _FRESHNESS. An unknown reason counts
 * as CRC. Cost: O(SC_CTRL_REJECT_WINDOW_MAX) (the window count).
 */
CTRL_STAGE void ctrl_reject(sc_ctrl *c, uint32_t can_id, uint8_t reason);

/** Clear the diagnostic counters (TASK_CMD CLEAR_DIAG): totals, last reject; not the reject window. O(1). */
CTRL_STAGE void ctrl_clear_diag(sc_ctrl *c);

/** Set the initial state (IDLE, no fault) in a zeroed ctrl (sc_ctrl_init). */
CTRL_STAGE void ctrl_state_init(sc_ctrl *c);

/** 1 in APPROACH, CONTACT and RETRACT (the arm is commanded to move). */
CTRL_STAGE int ctrl_moving(uint8_t state);

struct ctrl_sense;
/**
 * The entry action of a state entered with CTRL_A_ENTER (from sc_ctrl_rx,
 * where no pose is known): APPROACH/CONTACT reset the contact slots and
 * remember the start point; RETRACT picks its direction and start point
 * (CTRL_EV_RETRACTED when there is nowhere to go). Clears enter_pending.
 */
CTRL_STAGE void ctrl_state_enter(sc_ctrl *c, const struct ctrl_sense *s);

/* ---- receive.c ------------------------------------------------------------ */

/**
 * Start of a step: take the freshness of JOINT_STATE and FT_SENSOR (with
 * lockstep the F/T sample must answer the joint state's step), count stale
 * cycles, raise STATE_STALE / FT_STALE beyond stale_cycles. Returns 1 when
 * the joint state is fresh.
 */
CTRL_STAGE int ctrl_take_fresh(sc_ctrl *c);

/* ---- task.c ---------------------------------------------------------------- */

/**
 * Validate the stored task (TASK_CONFIG, TASK_NORMAL, set-points) and copy
 * it to the armed fields (slots, normals, effective limits).
 * @retval SC_OK, SC_ERR_BAD_CONFIG (the task is incomplete or out of range)
 */
CTRL_STAGE sc_status ctrl_task_arm(sc_ctrl *c);

/* ---- program.c ------------------------------------------------------------ */

/**
 * Check the stored program at ARM (after the task itself): the segment
 * count, each segment below it received, its motion (mode, LOCAL slot,
 * mask), held slots, set-points (<= the effective force_max_n) and
 * conditions (kind, arg, action, JUMP target, value). The first error is
 * named in diag.program_error / program_error_segment (CTRL_MODEL). Sets
 * the held slots (segment 0's, or every slot without a program).
 * @retval SC_OK, SC_ERR_BAD_CONFIG
 * Cost: O(SC_CTRL_SEGMENTS x SC_PROTO_CONDITIONS).
 */
CTRL_STAGE sc_status ctrl_program_check(sc_ctrl *c);

/** The live motion specification zeroed (every mode's masks and values):
 *  a segment's entry writes its own; a program's end leaves none behind. O(1). */
CTRL_STAGE void ctrl_clear_motion(sc_ctrl *c);

/** No segment runs (the start of a task, a stop): the held slots back to
 *  segment 0's (or every slot), the segment diagnostics cleared; with a
 *  program the live motion zeroed and the set-points segment 0's (the
 *  approach presses towards them). O(1). */
CTRL_STAGE void ctrl_program_reset(sc_ctrl *c);

/**
 * CONTACT with a program: enter segment 0 on the first cycle, count the
 * segment's cycles and the tool point's path, then the active segment's
 * conditions in order: the first that holds acts (NEXT, JUMP: the next
 * segment's motion, set-points and held slots apply from this cycle;
 * RETRACT, or NEXT after the last segment: RETRACT, whose entry runs next
 * cycle; FAULT: the CONDITION fault). Returns 0 when the cycle's twist
 * must not be computed (RETRACT or a fault). Cost: O(SC_PROTO_CONDITIONS), one square root; entering a
 * segment O(SC_CTRL_SLOTS x 6).
 */
CTRL_STAGE int ctrl_program_step(sc_ctrl *c, const struct ctrl_sense *s, const sc_real lambda[SC_CTRL_SLOTS],
                                 sc_real residual);

/* ---- sense.c --------------------------------------------------------------- */

/** Everything a cycle derives from one joint state and one F/T sample (base frame unless named). */
typedef struct ctrl_sense {
    sc_frame flange, sensor;          /**< poses in the base frame */
    const sc_basis *jac;              /**< geometric Jacobian (in c->work_jac) */
    sc_real tool_point[3];            /**< tool point (m) */
    sc_real vertex[SC_CTRL_SLOTS][3]; /**< vertex centres of the slots (m) */
    sc_real twist_meas[6];            /**< J qd */
    sc_real gravity_sensor[6];        /**< gravity wrench on the tool, sensor frame, about its origin */
    sc_real reading[6];               /**< ft_sign * reading, sensor frame */
    sc_real wrench_env[6];            /**< environment on the tool, moment about the base origin */
    sc_metric metric;                 /**< L about the tool point */
} ctrl_sense;

/**
 * Kinematics and wrench of the current joint state and F/T sample.
 * @retval SC_OK, the FK's status, SC_ERR_NONFINITE_RESULT
 */
CTRL_STAGE sc_status ctrl_sense_read(sc_ctrl *c, ctrl_sense *s);

/**
 * One tare sample (IDLE after ARM): averages reading - gravity while the
 * arm is still; after tare_cycles samples the bias is set, CTRL_EV_TARED
 * fires and `s` is sensed again with the new bias. Returns 0 on a fault.
 */
CTRL_STAGE int ctrl_tare(sc_ctrl *c, ctrl_sense *s);
/**
 * Free-space tracking of the sensor bias (params.bias_track_tau_s > 0;
 * docs/controller.md, 4.1 step 2): called in ARMED, and in APPROACH and
 * CONTACT after the contacts' update (a faulty or saturated sensor has
 * faulted in ctrl_supervise() before). While no slot is made and the
 * compensated force |F_s| is below contact_off_n, the bias moves towards
 * `reading - gravity_s` by period / tau of the difference (a first-order
 * filter of time constant tau); otherwise it is left alone. This cycle's
 * wrench is not recomputed: the new bias acts from the next. Cold (a call
 * makes its block unlikely): call it under `bias_track_tau_s > 0`, never
 * unconditionally in the contact cycle. Cost: ~30 flops and one division.
 */
CTRL_STAGE CTRL_COLD void ctrl_bias_track(sc_ctrl *c, const ctrl_sense *s);

/** Contact k of each expected slot: tracked normal, vertex centre - radius * normal. */
CTRL_STAGE void ctrl_build_contacts(const sc_ctrl *c, const ctrl_sense *s, sc_contact out[SC_CTRL_SLOTS]);

/* ---- supervise.c ----------------------------------------------------------- */

/**
 * The supervised conditions of the measured state, without raising
 * anything: bit f (1 << ::sc_ctrl_fault) set when the cause of fault f
 * holds: JOINT_LIMIT (a joint within joint_margin_rad of its limit, or the
 * drive's limit flag), SENSOR_FAULT, SPEED_LIMIT (a joint or the tool
 * beyond speed_fault_factor x its cap), TRACKING (the drive watchdog; a
 * joint more than tracking_error_max_radps from the last command, moving or
 * not, for more than tracking_cycles: unexpected motion when the command is
 * zero). Updates the tracking count. O(6).
 */
CTRL_STAGE uint32_t ctrl_limit_causes(sc_ctrl *c, const ctrl_sense *s, sc_real speed_lim_mps);

/**
 * ctrl_limit_causes() into sc_ctrl::causes, and the fault of the first
 * cause (JOINT_LIMIT, SENSOR_FAULT, SPEED_LIMIT, TRACKING), in every state;
 * in FAULT only recorded. Returns 0 on a fault.
 */
CTRL_STAGE int ctrl_supervise(sc_ctrl *c, const ctrl_sense *s, sc_real speed_lim_mps);

/** The contact-force cap (after the tare): total and per slot; over it, the
 * FORCE_LIMIT bit of sc_ctrl::causes and the fault (FAULT: recorded only). Returns 0 when over. */
CTRL_STAGE int ctrl_force_limit(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda_n[SC_CTRL_SLOTS]);

/* ---- contacts.c ------------------------------------------------------------ */

/**
 * Contact forces of every expected slot (friction-aware force
 * identification) into lambda_n, and the residual; with no slot, the
 * residual is the force's norm. Returns 0 on a fault.
 */
CTRL_STAGE int ctrl_identify(sc_ctrl *c, const ctrl_sense *s, sc_real lambda_n[SC_CTRL_SLOTS], sc_real *residual_n);

/**
 * APPROACH / CONTACT: low-pass the forces (lambda_n is replaced by the
 * filtered values), made/lost hysteresis, approach travel and re-approach
 * limits, CTRL_EV_ALL_MADE, normal tracking and its deviation limit.
 * Returns 0 on a fault.
 */
CTRL_STAGE int ctrl_contacts_update(sc_ctrl *c, const ctrl_sense *s, sc_real lambda_n[SC_CTRL_SLOTS]);

/**
 * Slot k's contact stiffness (N/m, clamped to stiffness_min_n_m ..
 * stiffness_max_n_m) and the force gain that follows from it
 * (docs/controller.md, 4.7): force_bandwidth_radps / k capped at
 * force_gain_max, or the fixed force_gain_mps_per_n with no bandwidth;
 * both into the diagnostics. c->params, c->force_bandwidth_radps and
 * c->force_gain_max must be set. ~5 flops, one division.
 */
CTRL_STAGE void ctrl_set_stiffness(sc_ctrl *c, unsigned k, sc_real stiffness_n_m);

/** Slot k's stiffness and gain back to their start (stiffness0_n_m,
 * force_gain0_mps_per_n, set at init from ::ctrl_set_stiffness), with the
 * diagnostics: a new task's estimate. No flops. */
CTRL_STAGE void ctrl_reset_stiffness(sc_ctrl *c, unsigned k);

/* ---- model.c --------------------------------------------------------------- */

/** Which model a cycle runs (::ctrl_models::kind). */
enum {
    CTRL_MODEL_GENERAL = 0, /**< free motion, one contact, or a partial contact set: the general model */
    CTRL_MODEL_TWO = 2,     /**< the two-point model (Roll/Pitch/Yaw/Slide) */
    CTRL_MODEL_THREE = 3    /**< the three-point model (Slide_ij/Slide_ik/Rot_i) */
};

/** The models of one cycle (built in place in the ctrl's scratch). */
typedef struct {
    const sc_basis *basis;             /**< motion basis of the active model */
    sc_frame frame[SC_CTRL_SLOTS];     /**< task frame of each contact of the basis (LOCAL) */
    unsigned n_frames;                 /**< frames in frame[]: frame k is the contact of slot force_slot[k] (free motion: the tool point's, slot 0's) */
    sc_two_point *two;                 /**< the two-point model (CTRL_MODEL_TWO) */
    sc_three_point *three;             /**< the three-point model (CTRL_MODEL_THREE) */
    int kind;                          /**< CTRL_MODEL_* */
    int full;                          /**< CONTACT with every held slot made: the named model of the made slots */
    int fallback;                      /**< full, but the named model is degenerate: the general model instead (sc_ctrl_diag::model_status) */
    unsigned n_made;                   /**< made slots in the model (not released) */
    sc_general *force_model;           /**< general model of the force-controlled slots */
    unsigned n_force;                  /**< force-controlled slots */
    unsigned force_slot[SC_CTRL_SLOTS];/**< their slot numbers */
} ctrl_models;

/**
 * Build the models of APPROACH / CONTACT: the contact points, which slots
 * are force-controlled, their normal twists, and the motion basis of the
 * full model (free, one-, two-, three-point) or of the made contacts.
 * Returns 0 on a fault (GEOMETRY).
 */
CTRL_STAGE int ctrl_build_models(sc_ctrl *c, const ctrl_sense *s, ctrl_models *m);

/* ---- twist.c --------------------------------------------------------------- */

/**
 * The twist of APPROACH / CONTACT (base frame): the motion part (the
 * approach projected on the made contacts' twist space, or the task's
 * motion specification in the full model) plus the force loop of every
 * force-controlled slot (and the re-approach of lost ones). Returns 0 on a
 * fault (GEOMETRY, COMMAND).
 */
CTRL_STAGE int ctrl_contact_twist(sc_ctrl *c, const ctrl_sense *s, const sc_real lambda_n[SC_CTRL_SLOTS], sc_real twist[6]);

/* ---- command.c ------------------------------------------------------------- */

/**
 * Joint velocities of a moving state: DLS of `twist` (with one refinement
 * step) and the acceleration limit, into c->qd_hold_radps. Returns 0 on a
 * fault (GEOMETRY).
 */
CTRL_STAGE int ctrl_command(sc_ctrl *c, const ctrl_sense *s, const sc_real twist[6], sc_real speed_lim_mps);

/** No motion held: the last command and its twist zeroed (the next
 * command accelerates from rest). */
CTRL_STAGE void ctrl_hold_clear(sc_ctrl *c);

/**
 * The step's JOINT_CMD into out->frame[0] (and out->cmd): the held command,
 * checked against the caps and rounded to the wire's steps with error
 * feedback, while moving; mode STOP and zeros otherwise (a check that fails
 * latches GEOMETRY and sends the STOP). Sets n_frames to 1.
 */
CTRL_STAGE void ctrl_joint_cmd(sc_ctrl *c, sc_ctrl_out *out);

/* ---- report.c -------------------------------------------------------------- */

/** Clear the model diagnostics (sigma, d1, d2, basis, rates, twists, contact
 *  points): they are those of the current cycle only. ~40 stores. */
CTRL_STAGE void ctrl_clear_model_diag(sc_ctrl *c);

/** Copy the step's state into c->diag. */
CTRL_STAGE void ctrl_fill_diag(sc_ctrl *c);

/** The report work of one step by its phase in the report period (docs/controller.md, "Report schedule"). */
CTRL_STAGE void ctrl_run_reports(sc_ctrl *c, sc_ctrl_out *out, uint32_t phase);

#endif /* SEAMCTL_CTRL_INTERNAL_H */
