/**
 * @file tool.h
 * @brief Tool files (`*.tool`): the rigid tool behind the wrist force/torque
 *        sensor, its contact vertices, tool point and sensor frame.
 *
 * The file format and its reader are seamctl/tool.h's (src/util/tool.c,
 * shared with the controller); this module keeps the simulator's copy of
 * the result (with sc_frame poses) and the file name.
 */
#ifndef SEAMCTL_SIM_TOOL_H
#define SEAMCTL_SIM_TOOL_H

#include <stddef.h>
#include "seamctl/core.h"
#include "seamctl/kvconf.h"
#include "seamctl/tool.h"

/** Maximum number of tool vertices (SC_TOOL_MAX_VERTICES). */
#define SIM_MAX_VERTICES SC_TOOL_MAX_VERTICES
/** Longest path kept, including NUL. */
#define SIM_PATH_MAX 256u

/** A tool as read from a tool file. All frames and points in the flange frame. */
typedef struct {
    char path[SIM_PATH_MAX];               /**< file it was read from */
    double mass_kg;                        /**< tool mass behind the sensor (kg), > 0 */
    double com_m[3];                       /**< centre of mass (m) */
    double inertia_kgm2[3];                /**< principal moments about the COM along the flange axes (kg m^2) */
    sc_frame tcp;                          /**< tool point frame in the flange frame */
    sc_frame sensor;                       /**< F/T sensor frame in the flange frame */
    unsigned vertex_count;                 /**< number of vertices, 1..SIM_MAX_VERTICES */
    double radius_m;                       /**< vertex sphere radius (m), > 0 */
    double vertex_m[SIM_MAX_VERTICES][3];  /**< vertex sphere centres (m) */
} sim_tool;

/**
 * Fill `tool` from a parsed tool file (every key used is marked; call
 * sc_kv_unused() afterwards to refuse unknown keys; sim_tool_load() does).
 * @retval SC_OK, SC_ERR_BAD_CONFIG (message in kv names key and line), SC_ERR_NULL_ARG
 */
sc_status sim_tool_from_kv(sim_tool *tool, sc_kv *kv);

/**
 * Load and check a tool file, refusing unknown keys. `kv` is scratch storage
 * of the caller (large: keep it off small stacks). On failure the message is
 * in `sc_kv_message(kv)`.
 * @retval SC_OK, SC_ERR_IO, SC_ERR_BAD_CONFIG, SC_ERR_NULL_ARG
 */
sc_status sim_tool_load(sim_tool *tool, const char *path, sc_kv *kv);

#endif /* SEAMCTL_SIM_TOOL_H */
