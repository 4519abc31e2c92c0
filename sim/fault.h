/**
 * @file fault.h
 * @brief Deterministic fault injection on a stream of CAN frames: drop,
 *        delay by k steps, duplicate, corrupt (one flipped payload bit, so
 *        the CRC fails), each at a given rate, drawn from the simulator's
 *        own PRNG seeded with --fault-seed. In lockstep the frame sequence
 *        is deterministic, so the faults are too.
 */
#ifndef SEAMCTL_SIM_FAULT_H
#define SEAMCTL_SIM_FAULT_H

#include <stdint.h>

#include "seamctl/port.h"
#include "prng.h"

/** Frames that can wait in the delay queue; a frame that finds it full passes undelayed (counted). */
#define SIM_FAULT_QUEUE 64u
/** Most CAN IDs in a fault's ID filter (--fault-ids). */
#define SIM_FAULT_MAX_IDS 8u

/** Fault rates (probabilities per frame, 0..1) and parameters. */
typedef struct {
    double drop_rate;       /**< frame is not delivered */
    double delay_rate;      /**< frame is held back delay_steps steps */
    unsigned delay_steps;   /**< the delay (steps), >= 1 when delay_rate > 0 */
    double duplicate_rate;  /**< frame is delivered twice */
    double corrupt_rate;    /**< one payload bit is flipped */
    uint64_t seed;          /**< PRNG seed */
    uint64_t from_step;     /**< faults apply to frames offered at steps >= from_step (default 0) */
    uint64_t until_step;    /**< ... and < until_step; 0 = no end */
    uint32_t ids[SIM_FAULT_MAX_IDS]; /**< faults apply only to these CAN IDs ... */
    unsigned id_count;      /**< ... when id_count > 0 (0: every ID) */
} sim_fault_config;

/** Counters of what was injected. */
typedef struct {
    uint32_t seen;        /**< frames offered */
    uint32_t dropped;     /**< frames dropped */
    uint32_t delayed;     /**< frames delayed */
    uint32_t duplicated;  /**< frames duplicated */
    uint32_t corrupted;   /**< frames corrupted */
    uint32_t queue_full;  /**< frames that could not be delayed (queue full) */
} sim_fault_counts;

/** Fault injector state. */
typedef struct {
    sim_fault_config cfg;                   /**< configuration */
    sim_prng prng;                          /**< decision generator */
    sc_can_frame queue[SIM_FAULT_QUEUE];    /**< delayed frames, in order */
    uint64_t due[SIM_FAULT_QUEUE];          /**< release step of each */
    unsigned queued;                        /**< frames in the queue */
    sim_fault_counts count;                 /**< what was injected */
} sim_fault;

/** Set up `f` (no fault when every rate is 0). Cannot fail. */
void sim_fault_init(sim_fault *f, const sim_fault_config *cfg);

/** Non-zero when any rate is non-zero. */
int sim_fault_active(const sim_fault *f);

/**
 * Pass frame `in` offered at step `step` through the injector: writes the
 * 0, 1 or 2 frames to deliver now into out[] and returns their number.
 * A frame outside the window [from_step, until_step) or whose ID is not in
 * the filter passes unchanged, without a PRNG draw (so a window or a filter
 * leaves the decisions on the other frames as they would be alone).
 * Decisions, in order: drop; corrupt; delay (queued, 0 returned); duplicate.
 * Cost: O(1) (at most four PRNG draws, SIM_FAULT_MAX_IDS compares).
 */
unsigned sim_fault_apply(sim_fault *f, const sc_can_frame *in, uint64_t step, sc_can_frame out[2]);

/**
 * Take the oldest delayed frame due at `step` (release step <= step) into
 * `out`; returns 1, or 0 when none is due. Cost: O(queue).
 */
int sim_fault_release(sim_fault *f, uint64_t step, sc_can_frame *out);

#endif /* SEAMCTL_SIM_FAULT_H */
