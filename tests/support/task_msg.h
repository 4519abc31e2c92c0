/*
 * The task side's TASK_* messages, built in one place for every test driver
 * (the plant harness tests/ctrl/harness.c, the closed loop closed_loop.c):
 * each builder clears the message and sets the fields it names; every value
 * is cast to sc_real, so one source serves both precisions.
 */
#ifndef SEAMCTL_TESTS_SUPPORT_TASK_MSG_H
#define SEAMCTL_TESTS_SUPPORT_TASK_MSG_H

#include <stdint.h>
#include "seamctl/protocol.h"
#include "seamctl/secoc.h"

/** Alive counters of the task side, one per TASK_* message. */
#define TASK_TX_COUNT 6u

/** The SecOC material of one test run: the link keys and both epochs, made
 *  at run time from `seed` (splitmix64; no key is stored anywhere), so a
 *  recorded run can be replayed with the same keys. */
typedef struct {
    uint8_t operator_key[SC_SECOC_KEY_LEN]; /**< operator -> controller (TASK_*) */
    uint8_t drive_key[SC_SECOC_KEY_LEN];    /**< controller -> drives (JOINT_CMD) */
    uint32_t ctrl_epoch;                    /**< the controller's epoch */
    uint32_t drive_epoch;                   /**< the drives' epoch */
    uint8_t sensor_key[SC_SECOC_KEY_LEN];   /**< drives and F/T sensor -> controller (JOINT_STATE_SEC, FT_SENSOR_SEC) */
} task_keys;

/** Fill `k` from `seed`. */
void task_keys_make(uint64_t seed, task_keys *k);

/** Take the next counter of m's kind from tx (CMD 0, CONFIG 1, NORMAL 2, FORCE 3, MOTION 4, SEGMENT 5), encode, and sign
 *  with `sec` (the operator's sender; NULL: leave the frame unsigned, as a node without the key would). */
sc_status task_msg_encode(sc_e2e_tx tx[TASK_TX_COUNT], sc_secoc_tx *sec, sc_proto_msg *m, sc_can_frame *f);

void task_msg_cmd(sc_proto_msg *m, uint8_t command);
void task_msg_config(sc_proto_msg *m, uint8_t model, uint8_t vertices, uint8_t base_i, uint8_t motion_mode,
                     const double approach_dir_base[3], double approach_speed_mps, double travel_max_m,
                     double force_max_n, double speed_max_mps);
void task_msg_normal(sc_proto_msg *m, uint8_t slot, uint8_t vertex, const double normal_base[3]);
void task_msg_force(sc_proto_msg *m, const double force_n[3]);
/** TASK_MOTION of the live specification (segment 0); set m->u.task_motion.segment = i + 1 for program segment i. */
void task_msg_motion(sc_proto_msg *m, uint8_t mode, uint8_t slot, uint8_t mask, const double value[6]);
/** TASK_SEGMENT `index`: held slots, set-points, no condition (add them with task_msg_condition). */
void task_msg_segment(sc_proto_msg *m, uint8_t index, uint8_t hold, const double force_n[3]);
/** Condition k (0..2) of the TASK_SEGMENT in m. */
void task_msg_condition(sc_proto_msg *m, unsigned k, uint8_t kind, uint8_t arg, uint8_t action, uint8_t target,
                        double value);

#endif
