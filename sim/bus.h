/**
 * @file bus.h
 * @brief The simulator's bus side: it plays the arm's drives and the wrist
 *        force/torque sensor in the DBC protocol over any ::sc_can_port
 *        (SocketCAN in the process, the in-process loopback in tests).
 *
 * One step n, lockstep (the default):
 *  1. sim_bus_publish(): JOINT_STATE and FT_SENSOR of step n (step field
 *     n mod 2^16, alive counter, CRC), through the transmit fault injector;
 *  2. sim_bus_wait_command(): receive until a valid JOINT_CMD with
 *     step == n mod 2^16 arrives, at most the command timeout; frames with
 *     a bad CRC, a repeated alive counter, another ID, or another step
 *     number are ignored and counted;
 *  3. sim_bus_advance(): apply the command (a late one: hold the previous
 *     and count it; after `watchdog_steps` consecutive misses the drives
 *     stop and report the watchdog bit; mode STOP means zero velocity) and
 *     step the physics.
 * Real-time mode replaces 2 by sim_bus_drain() at the wall-clock deadline
 * (the latest valid JOINT_CMD counts, whatever its step number).
 *
 * The watchdog latches: the drives stay stopped (drive_status bit 1, bit 0
 * cleared) until a fresh JOINT_CMD with mode STOP arrives, which re-enables
 * them, as a drive's fault reset would.
 *
 * The step logic reads no clock and touches no OS: the optional hooks give
 * it a monotonic clock (to bound the total wait of step 2) and a stop
 * request. Without a clock, step 2 makes at most SIM_BUS_MAX_RX receive
 * calls, each with the full timeout.
 */
#ifndef SEAMCTL_SIM_BUS_H
#define SEAMCTL_SIM_BUS_H

#include <stdint.h>

#include "seamctl/port.h"
#include "seamctl/protocol.h"
#include "seamctl/secoc.h"
#include "fault.h"
#include "world.h"

/** Most frames handled in one sim_bus_wait_command() or sim_bus_drain(). */
#define SIM_BUS_MAX_RX 256u
/** Most sensor spike steps. */
#define SIM_BUS_MAX_SPIKES 64u

/** Bus-side configuration (command-line switches). */
typedef struct {
    uint32_t cmd_timeout_us;        /**< lockstep: longest wait for the step's JOINT_CMD (us) */
    unsigned watchdog_steps;        /**< consecutive steps without a fresh command before the drives stop; 0 = never */
    sim_fault_config tx_fault;      /**< faults on the frames the simulator sends */
    sim_fault_config rx_fault;      /**< faults on the frames it receives (lost or late commands) */
    uint64_t spike_step[SIM_BUS_MAX_SPIKES]; /**< steps at which the published reading gets a spike */
    unsigned spike_count;           /**< number of spike steps */
    double spike_size;              /**< spike size (N or N m) */
    unsigned spike_axis;            /**< 0..5: fx fy fz mx my mz (sensor frame) */
    int stuck_joint;                /**< 0-based joint that gets stuck, -1 none */
    uint64_t stuck_step;            /**< from this step on */
    uint8_t drive_key[SC_SECOC_KEY_LEN]; /**< SecOC key of the controller -> drives link (JOINT_CMD) */
    int has_key;                    /**< drive_key is set; without it every JOINT_CMD is rejected (MAC) */
    int sensor_auth;                /**< send JOINT_STATE_SEC / FT_SENSOR_SEC signed with sensor_key instead of the plain frames */
    uint8_t sensor_key[SC_SECOC_KEY_LEN]; /**< SecOC key of the sensor link (sensor_auth) */
    uint32_t ctrl_epoch;            /**< sensor_auth: the controller's epoch when known at the start (0: learn it from CTRL_STATUS) */
    uint32_t epoch;                 /**< the drives' SecOC epoch, announced in DRIVE_STATUS (random per start) */
} sim_bus_config;

/** What the bus side counted. */
typedef struct {
    uint32_t tx_frames;      /**< frames handed to the port (after faults) */
    uint32_t tx_errors;      /**< sends the port refused */
    uint32_t rx_frames;      /**< frames received (before rx faults) */
    uint32_t rx_other;       /**< frames of other IDs and error frames, ignored */
    uint32_t rx_bad;         /**< JOINT_CMD frames with a bad length/kind or an out-of-range signal */
    uint32_t rx_crc;         /**< JOINT_CMD frames with a bad CRC */
    uint32_t rx_repeated;    /**< JOINT_CMD frames with a repeated alive counter (discarded) */
    uint32_t rx_skipped;     /**< JOINT_CMD frames after a counter jump (accepted) */
    uint32_t stale;          /**< valid JOINT_CMD frames for another step (lockstep), ignored */
    uint32_t late;           /**< steps without a fresh command (previous one held) */
    uint32_t watchdog_trips; /**< times the watchdog stopped the drives */
    uint32_t rx_port_errors; /**< receive calls that failed (SC_ERR_IO, SC_ERR_BUS_OFF) */
    uint32_t rx_auth;        /**< JOINT_CMD frames with a wrong authenticator (no key, forged, altered, another epoch) */
    uint32_t rx_replay;      /**< JOINT_CMD frames whose freshness value was not newer (replayed) */
    uint32_t tx_unsigned;    /**< sensor_auth: secured sensor frames not sent, no controller epoch known yet (or the counter ran out) */
} sim_bus_counts;

/** Optional hooks of the process (NULL members: none). */
typedef struct {
    uint64_t (*now_ns)(void *ctx); /**< monotonic clock (ns) */
    int (*stop)(void *ctx);        /**< non-zero: give up waiting (SIGTERM) */
    void *ctx;                     /**< passed to both */
} sim_bus_hooks;

/** Bus-side state. */
typedef struct {
    sim_world *world;               /**< the simulated arm */
    sc_can_port *port;              /**< the bus */
    sim_bus_config cfg;             /**< configuration */
    sim_bus_hooks hooks;            /**< clock and stop request */
    sc_e2e_tx tx_state;             /**< JOINT_STATE alive counter */
    sc_e2e_tx tx_ft;                /**< FT_SENSOR alive counter */
    sc_e2e_rx rx_cmd;               /**< JOINT_CMD counter check */
    sc_e2e_tx tx_drive;             /**< DRIVE_STATUS alive counter */
    sc_secoc_rx sec;                /**< JOINT_CMD authentication (drive key, epoch, last freshness) */
    sc_secoc_tx sens_tx;            /**< sensor_auth: signer of the sensor frames (sensor key, the controller's epoch from CTRL_STATUS) */
    uint32_t rejected;              /**< JOINT_CMD frames rejected (any reason), saturating */
    uint16_t reject_id;             /**< ID of the last rejected frame */
    uint8_t reject_reason;          /**< ::sc_reject_reason of the last rejected frame */
    sc_proto_joint_cmd cmd;         /**< the command held (last accepted) */
    int have_cmd;                   /**< a command was ever accepted */
    int fresh;                      /**< a command for the current step arrived */
    int last_fresh;                 /**< the step that ended at the current one had a fresh command */
    unsigned misses;                /**< consecutive steps without a fresh command */
    int watchdog;                   /**< drives stopped by the watchdog (latched) */
    uint8_t drive_status;           /**< drive_status of the last JOINT_STATE */
    double wrench_published[6];     /**< the reading of the last FT_SENSOR (with spikes) */
    sim_fault txf;                  /**< transmit fault injector */
    sim_fault rxf;                  /**< receive fault injector */
    sim_bus_counts count;           /**< counters */
} sim_bus;

/** Defaults: timeout 100 ms, watchdog 10 steps, no faults, no spikes, no stuck joint. */
void sim_bus_config_default(sim_bus_config *cfg);

/** Set up the bus side over `world` and `port`; hooks may be NULL. Cannot fail. */
void sim_bus_init(sim_bus *bus, sim_world *world, sc_can_port *port, const sim_bus_config *cfg,
                  const sim_bus_hooks *hooks);

/** Steps between two DRIVE_STATUS frames (10 ms at 1 kHz; the first at step 0). */
#define SIM_BUS_DRIVE_STATUS_STEPS 10u

/**
 * Publish JOINT_STATE and FT_SENSOR of the current step (and release
 * delayed frames due now, first), and DRIVE_STATUS every
 * SIM_BUS_DRIVE_STATUS_STEPS steps (never faulted: the injectors' random
 * draws stay where they were).
 * @retval SC_OK, or the first error the port's send returned (the frames
 *         after it are still attempted).
 */
sc_status sim_bus_publish(sim_bus *bus);

/**
 * Lockstep: wait for the current step's JOINT_CMD (see the file comment).
 * Returns 1 when it arrived, 0 on timeout or a stop request. Bound: at most
 * SIM_BUS_MAX_RX receive calls, and `timeout_us` in total with a clock.
 */
int sim_bus_wait_command(sim_bus *bus, uint32_t timeout_us);

/** Real-time: handle every frame waiting now (at most SIM_BUS_MAX_RX, no wait). Returns 1 if a fresh command arrived. */
int sim_bus_drain(sim_bus *bus);

/**
 * Hand one received frame to the bus side, as if the port had delivered it
 * (through the receive fault injector). `lockstep` selects the step check.
 * Returns 1 when it is the fresh command of the current step.
 */
int sim_bus_receive(sim_bus *bus, const sc_can_frame *frame, int lockstep);

/** Apply the command decision and take one physics step (see the file comment). */
void sim_bus_advance(sim_bus *bus);

/** The current step number (of the world). */
uint64_t sim_bus_step_number(const sim_bus *bus);

#endif /* SEAMCTL_SIM_BUS_H */
