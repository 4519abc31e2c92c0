/**
 * @file tool.h
 * @brief Tool files (`*.tool`): the rigid tool behind the wrist force/torque
 *        sensor, its contact vertices, tool point and sensor frame. The one
 *        reader of the format, used by the simulator (sim/tool.c) and the
 *        controller (sc_ctrl_tool_from_kv()); part of libseamctl_util.
 *
 * docs/scenes.md describes the format; in short:
 *
 *     [tool]
 *     mass_kg      = 1.2            # 1e-3 .. 100
 *     com_m        = 0 0 0.05       # centre of mass, flange frame
 *     inertia_kgm2 = 4e-3 4e-3 1e-3 # optional: principal moments about the COM along the flange axes
 *     point_m      = 0 0 0.16       # tool point (TCP), flange frame
 *     point_rpy_deg = 0 0 0         # optional: TCP axes relative to the flange
 *     [sensor]
 *     origin_m     = 0 0 0.01       # F/T sensor frame origin, flange frame
 *     rpy_deg      = 0 0 0          # optional: sensor axes relative to the flange
 *     [vertices]
 *     count        = 2              # 1..SC_TOOL_MAX_VERTICES
 *     radius_m     = 0.003          # radius of every vertex sphere, 1e-4 .. 0.1
 *     v0           = 0.015 0 0.16   # vertex centres, flange frame, v0 .. v<count-1>
 *     v1           = -0.015 0 0.16
 *
 * Every coordinate is within +-SC_TOOL_MAX_M. Frames: the flange frame is
 * DH frame 6 of sc_arm_ur5e() (sc_kin_fk's output). RPY angles are fixed
 * axes X, Y, Z: R = Rz(yaw) Ry(pitch) Rx(roll) (sc_rot_from_rpy()).
 * Double precision whatever the core's sc_real (the file's numbers as read).
 */
#ifndef SEAMCTL_TOOL_H
#define SEAMCTL_TOOL_H

#include "seamctl/core.h"
#include "seamctl/kvconf.h"

/** Maximum number of tool vertices (the protocol's vertex bit mask has 8 bits). */
#define SC_TOOL_MAX_VERTICES 8u
/** Largest |coordinate| accepted anywhere in a tool file (m). */
#define SC_TOOL_MAX_M 2.0

/** A pose in the flange frame, as ::sc_frame but always double. */
typedef struct {
    double rot[3][3];   /**< rotation, columns = the frame's axes in the flange frame */
    double origin_m[3]; /**< origin in the flange frame (m) */
} sc_tool_pose;

/** A tool as read from a tool file. All frames and points in the flange frame. */
typedef struct {
    double mass_kg;                            /**< tool mass behind the sensor (kg) */
    double com_m[3];                           /**< centre of mass (m) */
    double inertia_kgm2[3];                    /**< principal moments about the COM along the flange axes
                                                    (kg m^2); default: a solid sphere of radius 0.05 m */
    sc_tool_pose tcp;                          /**< tool point frame */
    sc_tool_pose sensor;                       /**< F/T sensor frame */
    unsigned vertex_count;                     /**< number of vertices, 1..SC_TOOL_MAX_VERTICES */
    double radius_m;                           /**< vertex sphere radius (m) */
    double vertex_m[SC_TOOL_MAX_VERTICES][3];  /**< vertex sphere centres (m) */
} sc_tool_file;

/**
 * Fill `tool` from a parsed tool file, marking every key it uses (call
 * sc_kv_unused() afterwards to refuse unknown keys). Checks every range
 * above and that the inertia satisfies the triangle inequality. On failure
 * *tool is partly written and the message in kv names the key and line.
 * Cost: one look-up per key.
 * @retval SC_OK, SC_ERR_BAD_CONFIG, SC_ERR_NULL_ARG
 */
sc_status sc_tool_from_kv(sc_kv *kv, sc_tool_file *tool);

#endif /* SEAMCTL_TOOL_H */
