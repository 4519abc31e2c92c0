/*
 * Test harness of the controller: the controller on one end of an
 * in-process loopback CAN pair; on the other end a tiny plant (the arm
 * integrates the commanded joint velocities; flat planes with a known
 * stiffness push each tool vertex sphere along their normals, lambda =
 * k * penetration; the F/T reading is the contact wrench plus the tool's
 * weight plus a bias, in the sensor frame) and a script that sends the
 * TASK_* frames. Everything goes through the wire format.
 */
#ifndef SEAMCTL_TESTS_CTRL_HARNESS_H
#define SEAMCTL_TESTS_CTRL_HARNESS_H

#include <stdint.h>
#include "seamctl/controller.h"
#include "seamctl/port_loopback.h"
#include "seamctl/protocol.h"
#include "task_msg.h"

#define H_MAX_PLANES 4u

/** An environment plane: points x with n.(x - point) >= 0 are free space. */
typedef struct {
    double point[3];
    double normal[3];    /* unit, outward */
    double stiffness;    /* N/m */
} h_plane;

typedef struct {
    sc_loopback lb;
    sc_can_port pc, pa;        /* controller end, plant/script end */
    sc_ctrl ctrl;
    sc_arm arm;
    sc_ctrl_tool tool;
    sc_ctrl_params params;
    double q[6];               /* plant joint positions */
    double qd[6];              /* applied joint velocities (the last command) */
    uint8_t mode;
    h_plane plane[H_MAX_PLANES];
    unsigned n_planes;
    double bias[6];            /* sensor bias added to the reading */
    double gravity;            /* m/s^2 */
    uint16_t step;
    sc_e2e_tx tx_js, tx_ft, tx_drive, tx_task[TASK_TX_COUNT];
    task_keys keys;            /* made by h_init (seed 2); installed in the controller */
    sc_secoc_tx op_tx;         /* the script's signer of the TASK_* frames */
    /* injections (one-shot ones reset themselves) */
    int drop_js, drop_ft;      /* stop publishing */
    int corrupt_js_once;       /* flip a payload bit of the next JOINT_STATE */
    int repeat_js_once;        /* send the next JOINT_STATE twice with one counter */
    int skip_js_once;          /* skip one alive-counter value */
    int override_qd;           /* publish qd_meas instead of the applied velocities */
    double qd_meas[6];
    int bus_off;               /* loopback reports bus-off; the harness tells the controller */
    uint8_t ft_status;         /* FT_SENSOR.sensor_status to publish */
    uint8_t drive_extra;       /* bits added to JOINT_STATE.drive_status */
    int js_lost;               /* this cycle's JOINT_STATE cannot reach the controller */
    unsigned heartbeat_cycles; /* the script sends TASK_CMD NONE every this many cycles (0: never; h_init: 200) */
    /* observations */
    sc_proto_ctrl_status status; /* last CTRL_STATUS */
    unsigned n_status;
    sc_proto_ctrl_model model;   /* last CTRL_MODEL */
    unsigned n_model;
    sc_proto_joint_cmd cmd;      /* last JOINT_CMD */
    sc_can_frame cmd_frame;      /* ... as it was on the wire (fv and tag) */
    unsigned n_cmd;
    unsigned cycles;
    int violation;               /* a command beyond the limits, non-finite, or not answering the step */
    double lambda_true[SC_CTRL_MAX_VERTICES]; /* plant contact force per vertex (N), summed over planes */
} harness;

/** Standard test parameters (fast tare, default gains). */
void h_params(sc_ctrl_params *p);
/** q of the standard pose: flange 0.49 m up, z down, flange x along base +y. */
void h_q0(double q[6]);
/** Load a tool file (e.g. "sim/tools/fork2.tool"); asserts on failure. */
void h_load_tool(const char *path, sc_ctrl_tool *tool);
/** Set up with tool and params (q = h_q0, no planes, bias, gravity 9.81). Asserts init succeeds. */
void h_init(harness *h, const sc_ctrl_tool *tool, const sc_ctrl_params *params);

/** Base-frame vertex centre v and flange pose at the plant's current q. */
void h_vertex(const harness *h, unsigned v, double out[3]);
void h_flange(const harness *h, sc_frame *f);
/** Tool point (TCP) in the base frame. */
void h_tool_point(const harness *h, double out[3]);
/** Add a plane through `point` with outward normal `normal` (normalised here). */
void h_add_plane(harness *h, const double point[3], const double normal[3], double stiffness);

/* script side */
void h_send_config(harness *h, uint8_t model, uint8_t vertices, uint8_t motion_mode, const double approach[3],
                   double approach_speed, double travel_max, double force_max, double speed_max, uint8_t base_i);
void h_send_normal(harness *h, uint8_t slot, uint8_t vertex, const double n[3]);
void h_send_force(harness *h, double f0, double f1, double f2);
void h_send_motion(harness *h, uint8_t mode, uint8_t slot, uint8_t mask, const double v[6]);
void h_send_cmd(harness *h, uint8_t command);
/** Send a raw frame from the plant/script end. */
/* Sign a TASK_* frame encoded by the test itself with the script's key (as the script side does). */
void h_sign(harness *h, sc_can_frame *f);
void h_send_raw(harness *h, const sc_can_frame *f);

/** One full cycle: publish, controller rx + step + tx, plant rx, integrate. */
void h_cycle(harness *h);
/** n cycles; returns early (the number run) when `until_state` >= 0 is reached. */
unsigned h_run(harness *h, unsigned n, int until_state);

/** Controller state and fault from its diagnostics. */
int h_state(const harness *h);
int h_fault(const harness *h);

/** Normal velocity of contact (point p, normal e) under twist t (base): e . (v + w x p). */
double h_normal_speed(const double t[6], const double p[3], const double e[3]);

#endif
