/**
 * @file scene.h
 * @brief Scene files (`*.scene`): the environment surfaces, the tool, the
 *        start pose, the expected contacts, the sensor and the step period.
 *
 * The format is described for users in docs/scenes.md. Sections:
 * `[scene]` (name, tool file, step, gravity), `[start]` (start pose and IK
 * seed), `[contact]` (default stiffness, damping, friction), one
 * `[surface.NAME]` per surface or composite, `[expect]` (which vertex is
 * expected to touch which surface, and the approach direction) and
 * `[sensor]`. Unknown keys and out-of-range values are refused with a
 * message naming the key and its line.
 */
#ifndef SEAMCTL_SIM_SCENE_H
#define SEAMCTL_SIM_SCENE_H

#include "seamctl/core.h"
#include "seamctl/kvconf.h"
#include "sensor.h"
#include "surface.h"
#include "tool.h"

/** Default contact stiffness (N/m): a compliant tool in series with steel. */
#define SIM_DEFAULT_STIFFNESS 2.0e4
/** Range of a contact stiffness (N/m): the scene keys' and seamctl-sim --stiffness's. */
#define SIM_STIFFNESS_MIN 1.0
#define SIM_STIFFNESS_MAX 1e9
/** Default contact damping (N s/m): about critical, 2 sqrt(k m), for a 1.1 kg tool at the default stiffness. */
#define SIM_DEFAULT_DAMPING 300.0
/** Default Coulomb friction coefficient (lubricated steel on steel). */
#define SIM_DEFAULT_FRICTION 0.15

/** Default tangential damping of the regularised friction (N s/m): full
 *  Coulomb friction mu N above a sliding speed of mu N / c_t (0.3 mm/s at 20 N). */
#define SIM_DEFAULT_FRICTION_DAMPING 1.0e4

/** Which frame the start pose places. */
typedef enum {
    SIM_START_TOOL = 0,  /**< the tool point (TCP) */
    SIM_START_FLANGE = 1 /**< the flange (DH frame 6) */
} sim_start_frame;

/** An expected contact: tool vertex `vertex` on surface `surface`. */
typedef struct {
    unsigned vertex;   /**< tool vertex index */
    unsigned surface;  /**< index into sim_scene::surface */
} sim_expect;

/** A loaded scene. */
typedef struct {
    char path[SIM_PATH_MAX];                /**< scene file */
    char name[SIM_NAME_MAX];                /**< [scene] name */
    char tool_path[SIM_PATH_MAX];           /**< resolved tool file path */
    sim_tool tool;                          /**< the tool */
    double step_s;                          /**< bus step period h (s) */
    unsigned substeps;                      /**< physics steps per bus step (>= 1) */
    double gravity[3];                      /**< gravity, base frame (m/s^2) */
    sim_start_frame start_frame;            /**< what the start pose places */
    sc_frame start_pose;                    /**< start pose in the base frame */
    double seed_rad[6];                     /**< IK seed */
    unsigned ik_iterations;                 /**< IK iteration bound */
    unsigned surface_count;                 /**< number of faces */
    sim_surface surface[SIM_MAX_SURFACES];  /**< faces (composites expanded) */
    unsigned expect_count;                  /**< number of expected contacts */
    sim_expect expect[SIM_MAX_VERTICES];    /**< expected contacts, in vertex order */
    double approach[3];                     /**< unit approach direction (base frame), 0 if none */
    sim_sensor_config sensor;               /**< sensor model */
} sim_scene;

/**
 * Parse a scene from `kv` (already loaded); loads the tool file it names
 * into the scratch `tool_kv`. Marks used keys; does not check for unknown
 * ones (sim_scene_load() does).
 * @retval SC_OK, SC_ERR_BAD_CONFIG, SC_ERR_IO (tool file), SC_ERR_NULL_ARG.
 * The message is in `msg` (capacity `msg_size`).
 */
sc_status sim_scene_from_kv(sim_scene *scene, sc_kv *kv, sc_kv *tool_kv, char *msg, size_t msg_size);

/**
 * Load a scene file and its tool file, refusing unknown keys in both.
 * Allocates its two scratch parsers on the heap (freed before returning).
 * @retval SC_OK, SC_ERR_IO, SC_ERR_BAD_CONFIG, SC_ERR_NULL_ARG; message in `msg`.
 */
sc_status sim_scene_load(sim_scene *scene, const char *path, char *msg, size_t msg_size);

/** Every surface's contact stiffness set to `stiffness_n_m` (N/m, in
 *  [SIM_STIFFNESS_MIN, SIM_STIFFNESS_MAX], the caller's check); the damping
 *  stays each surface's. A stiffer or softer part from the same scene. */
void sim_scene_set_stiffness(sim_scene *scene, double stiffness_n_m);

/** Index of the surface named `name`, or -1. */
int sim_scene_find_surface(const sim_scene *scene, const char *name);

#endif /* SEAMCTL_SIM_SCENE_H */
