/**
 * @file script.h
 * @brief A scripted in-process command source: the controller's end of a
 *        port that answers every JOINT_STATE with a JOINT_CMD computed by a
 *        callback. Used by the tests (lockstep repeatability, watchdog) and
 *        the benchmark; no OS, no clock.
 */
#ifndef SEAMCTL_SIM_SCRIPT_H
#define SEAMCTL_SIM_SCRIPT_H

#include <stdint.h>

#include "seamctl/port.h"
#include "seamctl/protocol.h"
#include "seamctl/secoc.h"

/**
 * Policy: given the latest joint state and F/T reading (`ft` may be NULL if
 * none arrived for this step), write the joint velocities and the mode.
 * Return 0 to answer, non-zero to stay silent this step (to test timeouts).
 */
typedef int (*sim_script_policy)(void *ctx, const sc_proto_joint_state *js, const sc_proto_ft_sensor *ft,
                                 double qd_rad_s[6], uint8_t *mode);

/** Command source state. */
typedef struct {
    sc_can_port *port;          /**< the controller's end */
    sim_script_policy policy;   /**< the callback */
    void *ctx;                  /**< its context */
    sc_e2e_tx tx;               /**< JOINT_CMD alive counter */
    sc_proto_joint_state js;    /**< last joint state received */
    sc_proto_ft_sensor ft;      /**< last F/T reading received */
    uint32_t states;            /**< JOINT_STATE frames decoded */
    uint32_t fts;               /**< FT_SENSOR frames decoded */
    uint32_t bad;               /**< frames that failed to decode */
    uint32_t sent;              /**< commands sent */
    sc_secoc_tx sec;            /**< signer of the commands (sim_script_set_key), for the epoch DRIVE_STATUS announces */
} sim_script;

/** Set up a command source on `port`. Cannot fail. */
void sim_script_init(sim_script *s, sc_can_port *port, sim_script_policy policy, void *ctx);

/** Sign every command with `key` (SC_SECOC_KEY_LEN bytes), as the controller
 *  does, once DRIVE_STATUS announced the drives' epoch. Without it (or before
 *  the announcement) the commands go out unsigned and the drives reject them. */
void sim_script_set_key(sim_script *s, const uint8_t *key);

/**
 * Read every frame waiting on the port; if a JOINT_STATE arrived, call the
 * policy once for the newest one and send its JOINT_CMD (step = that
 * state's step). Returns 1 if a command was sent.
 */
int sim_script_respond(sim_script *s);

#endif /* SEAMCTL_SIM_SCRIPT_H */
