/*
 * Input format of the controller's libFuzzer target (fuzz_ctrl.c), shared
 * with the seed generator (fuzz_seed_gen.c). An input is a sequence of
 * records, each an op byte followed by its operands; a truncated record
 * ends the input. Ops (op byte modulo FZ_OP_COUNT):
 *
 *   FZ_STEP    e            one sc_ctrl_step(); then report e * 10 us of execution time
 *   FZ_RAW     i0 i1 l f d  a raw frame: id = (i1 << 8 | i0) & 0x7FF, length
 *                           index l (a valid CAN FD length), flags f, l bytes of data
 *   FZ_SEALED  k d...       a frame of message kind k % 10 with the DBC's length,
 *                           payload from the input, a correct CRC
 *   FZ_PLANT   f w0..w5     the plant: publish JOINT_STATE and FT_SENSOR of the
 *                           next step (f: fault bits FZ_PF_*; w: int8 wrench
 *                           perturbations), then one sc_ctrl_step() and the
 *                           plant integrates the command
 *   FZ_TASK    t a b c d    a TASK_* frame built from operands in sensible ranges
 *                           (t % 5: CMD, CONFIG, NORMAL, FORCE, MOTION; MOTION
 *                           values up to the caps, or with bit 7 of a, beyond)
 *   FZ_BUS     s            sc_ctrl_bus_error() with status s % SC_STATUS_COUNT
 *   FZ_ERRFRM  c            an error frame with class bits c (bit 6: bus-off)
 *   FZ_REPEAT  n            the next record is repeated n % 64 + 1 times
 *   FZ_PARAMS  a b c d      start over (controller, plant, counters) with a
 *                           parameter set of short timings: tare, contact
 *                           on/lost, tracking and stale cycles, tolerated CRC
 *                           and counter errors, lockstep, strict task counters,
 *                           acceleration, speed, joint-speed and rate caps,
 *                           re-approach travel 1 or 2 mm, the task timeout
 *                           (default, or FZ_TASK_TIMEOUT_CYCLES), period
 *                           1..10 ms (fuzz_ctrl.c, setup_params())
 *   FZ_DISTURB f d          the plant's standing faults from now on (bits
 *                           FZ_D_*): drive and sensor status bits, an arm that
 *                           does not follow, joint d % 6 drifting at
 *                           0.02 (d / 8 - 16) rad/s; once: the plate drops
 *                           20 mm, joint d % 6 jumps 0.5 (1 + (d / 8) % 16) rad
 *                           (bit 7 of d: down)
 *
 * An input ends after FZ_MAX_STEPS controller steps: every fault is
 * reachable well within them with FZ_PARAMS's timings, and the bound keeps
 * the target at >= 1 000 inputs/s (docs/fuzzing.md).
 */
#ifndef SEAMCTL_TESTS_CTRL_FUZZ_CTRL_H
#define SEAMCTL_TESTS_CTRL_FUZZ_CTRL_H

enum {
    FZ_STEP = 0,
    FZ_RAW = 1,
    FZ_SEALED = 2,
    FZ_PLANT = 3,
    FZ_TASK = 4,
    FZ_BUS = 5,
    FZ_ERRFRM = 6,
    FZ_REPEAT = 7,
    FZ_PARAMS = 8,
    FZ_DISTURB = 9,
    FZ_OP_COUNT = 10
};

#define FZ_MAX_STEPS 128u
/* the short task timeout FZ_PARAMS can choose, in controller cycles */
#define FZ_TASK_TIMEOUT_CYCLES 40u

/* FZ_DISTURB bits */
enum {
    FZ_D_AT_LIMIT = 1u << 0,     /* JOINT_STATE.drive_status: AT_JOINT_LIMIT */
    FZ_D_WATCHDOG = 1u << 1,     /* ... WATCHDOG_STOP */
    FZ_D_SENSOR_FAULT = 1u << 2, /* FT_SENSOR.sensor_status: FAULT */
    FZ_D_SATURATED = 1u << 3,    /* ... SATURATED */
    FZ_D_STUCK = 1u << 4,        /* the arm does not move (measured qd 0) */
    FZ_D_DRIFT = 1u << 5,        /* one joint moves on its own */
    FZ_D_PLANE_DROP = 1u << 6,   /* once: the plate drops 20 mm */
    FZ_D_JOINT_JUMP = 1u << 7    /* once: one joint jumps */
};

/* FZ_PLANT fault bits */
enum {
    FZ_PF_DROP_JS = 1u << 0,
    FZ_PF_DROP_FT = 1u << 1,
    FZ_PF_CORRUPT = 1u << 2,
    FZ_PF_REPEAT = 1u << 3,
    FZ_PF_SKIP = 1u << 4,
    FZ_PF_STEP_MISMATCH = 1u << 5,
    FZ_PF_PLANE_UP = 1u << 6,   /* the plate moves up 1 mm */
    FZ_PF_PLANE_DOWN = 1u << 7  /* the plate moves down 1 mm */
};

/* FZ_TASK kinds */
enum { FZ_T_CMD = 0, FZ_T_CONFIG = 1, FZ_T_NORMAL = 2, FZ_T_FORCE = 3, FZ_T_MOTION = 4, FZ_T_SEGMENT = 5 };

#endif
