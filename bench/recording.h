/*
 * Recordings of closed-loop controller runs, for the controller-step
 * benchmark (bench/controller_step.c).
 *
 * bench/record_loop.c runs the controller against the simulator (sim/, ODE)
 * in one process over the loopback port, lockstep, as
 * tests/ctrl/test_closed_loop.c does, and writes every frame the controller
 * received (sc_ctrl_rx, in arrival order), every sc_ctrl_step() call and the
 * frames that step returned. A replay that initialises a controller from the
 * same configuration file and feeds the same sequence gets the same frames
 * back, bit for bit (controller.h, "Replaying a trace"); controller_step
 * checks that on every replayed step.
 *
 * The file is native-endian and holds raw sc_can_frame structs: it is made
 * and read on the same machine by the same build (make regenerates it when
 * the recorder, the controller or the configurations change).
 *
 * Layout: one rec_header, then n_events rec_event records. Events
 * [window_begin, window_end) are the replay window: whole cycles (each one
 * the RX events of the cycle, one STEP, its OUT events) in steady contact.
 * Everything before the window brings the controller there (task frames,
 * ARM, tare, START, approach, settling).
 */
#ifndef SEAMCTL_BENCH_RECORDING_H
#define SEAMCTL_BENCH_RECORDING_H

#include <stdint.h>
#include "seamctl/port.h"

#define REC_MAGIC "SCREC01"
#define REC_NAME_MAX 32u
#define REC_PATH_MAX 256u

/** Event kinds. */
enum {
    REC_RX = 1,   /**< frame handed to sc_ctrl_rx() */
    REC_STEP = 2, /**< one sc_ctrl_step() call */
    REC_OUT = 3   /**< a frame the preceding step returned (in order) */
};

typedef struct {
    char magic[8];               /**< REC_MAGIC, NUL-terminated */
    char task[REC_NAME_MAX];     /**< "one_point", "two_point", "three_point" */
    char scene[REC_PATH_MAX];    /**< the simulator scene it was recorded with */
    char config[REC_PATH_MAX];   /**< the controller configuration (config/NAME.conf) */
    uint32_t n_events;           /**< records after the header */
    uint32_t window_begin;       /**< first event of the replay window */
    uint32_t window_end;         /**< one past its last event */
    uint32_t window_steps;       /**< STEP events in the window */
    uint32_t expect_model;       /**< number of contacts the task expects (1, 2, 3) */
    uint32_t sizeof_frame;       /**< sizeof(sc_can_frame) of the writer */
    uint8_t operator_key[16];    /**< the recording's own SecOC keys (made by the closed loop at run time) */
    uint8_t drive_key[16];       /**< ... */
    uint32_t ctrl_epoch;         /**< the controller's epoch of the recording */
} rec_header;

typedef struct {
    uint32_t kind;               /**< REC_RX, REC_STEP, REC_OUT */
    uint32_t cycle;              /**< controller cycle the event belongs to (0-based) */
    sc_can_frame frame;          /**< RX, OUT: the frame; STEP: zero */
} rec_event;

#endif
