/*
 * One closed loop: the controller (src/ctrl) against the simulator (sim/:
 * ODE arm, sensor model with noise, bias and filter, friction) in one
 * process over the loopback port, lockstep, with a shipped configuration
 * (config/) and scene (sim/scenes/). The task frames go to the controller
 * as wire frames. Used by tests/ctrl/test_closed_loop.c and by the
 * benchmark's recorder (bench/record_loop.c). Deterministic: the simulator
 * reads no clock. Every function returns SC_OK or a status with a message
 * in `error`.
 */
#ifndef SEAMCTL_TESTS_SUPPORT_CLOSED_LOOP_H
#define SEAMCTL_TESTS_SUPPORT_CLOSED_LOOP_H

#include <stdint.h>

#include "bus.h"
#include "scene.h"
#include "world.h"
#include "seamctl/controller.h"
#include "seamctl/port_loopback.h"
#include "task_msg.h"

/** Observers of one loop (each may be NULL); `user` is cl_loop.user. */
typedef struct {
    void (*rx)(void *user, const sc_can_frame *f);    /**< before every sc_ctrl_rx() */
    void (*step)(void *user);                         /**< before every sc_ctrl_step() */
    void (*out)(void *user, const sc_ctrl_out *out);  /**< after every step, before its frames are sent */
} cl_hooks;

typedef struct {
    sim_scene scene;
    sim_world *world;
    sim_bus bus;
    sc_loopback lb;
    sc_can_port pa, pc;      /* simulator end, controller end */
    sc_ctrl ctrl;
    sc_ctrl_params params;   /* as loaded from the configuration */
    sc_e2e_tx tx_task[TASK_TX_COUNT];
    task_keys keys;          /* made by cl_setup (seed 1) */
    sc_secoc_tx op_tx;       /* the operator's signer of the TASK_* frames */
    unsigned cycles;         /* cycles run */
    unsigned heartbeat_cycles; /* the script's TASK_CMD NONE every this many cycles (0: never; cl_setup: 200) */
    double approach_speed_mps; /* TASK_CONFIG.approach_speed of cl_send_task_from_scene (cl_setup: 0.01) */
    cl_hooks hooks;
    void *user;
    char error[1024];
} cl_loop;

/** Load scene and configuration (and its tool file), create the world, init the controller. */
sc_status cl_setup(cl_loop *l, const char *scene_path, const char *config_path);
/** Option of cl_setup_opts: the sensor streams authenticated (sensor_auth = yes, the
 *  simulator sending JOINT_STATE_SEC / FT_SENSOR_SEC with the run's sensor key). */
#define CL_SENSOR_AUTH 1u
/** cl_setup with options (CL_*). */
sc_status cl_setup_opts(cl_loop *l, const char *scene_path, const char *config_path, unsigned opts);
/** The environment and force-loop settings of cl_setup_env(); a negative
 *  value keeps the scene's or the configuration's. */
typedef struct {
    double stiffness_n_m;    /**< every surface of the scene (N/m); the damping stays the scene's */
    double expected_n_m;     /**< the controller's contact_stiffness_n_m (N/m) */
    double bandwidth_radps;  /**< the controller's force_bandwidth_radps (rad/s) */
    double bias_ramp_fz_n_per_s; /**< added to the sensor's force bias drift along its z (N/s; 0: the scene's) */
    double bias_track_tau_s;     /**< the controller's bias_track_tau_s (s; <= 0: the configuration's) */
} cl_env;
/** cl_setup_opts in the environment `env`. */
sc_status cl_setup_env(cl_loop *l, const char *scene_path, const char *config_path, unsigned opts, const cl_env *env);
/** Destroy the world (idempotent). */
void cl_destroy(cl_loop *l);

/** One cycle: the simulator publishes, the controller receives everything,
 *  steps and sends; the simulator takes the JOINT_CMD and advances. */
sc_status cl_cycle(cl_loop *l);
/** Up to n cycles; stops after the cycle that reaches `until_state` (>= 0). Returns the cycles run. */
unsigned cl_run(cl_loop *l, unsigned n, int until_state, sc_status *st);

/** A TASK_* message to the controller (alive counter per kind, encoded, sc_ctrl_rx). */
sc_status cl_task(cl_loop *l, sc_proto_msg *m);
sc_status cl_send_cmd(cl_loop *l, uint8_t command);
/** TASK_CONFIG, TASK_NORMAL per slot and TASK_FORCE from the scene's [expect]:
 *  its vertices and approach; each normal the true one where the vertex will
 *  touch (the vertex pushed along the approach until it penetrates), tilted
 *  by `tilt_rad` about base x; force_n on every slot. */
sc_status cl_send_task_from_scene(cl_loop *l, double force_n, double tilt_rad);
/** TASK_MOTION, basis-rate mode. */
sc_status cl_send_rates(cl_loop *l, uint8_t mask, const double v[6]);

#endif
