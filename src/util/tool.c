/* Tool files (see seamctl/tool.h and docs/scenes.md). */
#include "seamctl/tool.h"

#include <stdio.h>
#include <string.h>

#include "seamctl/frame.h"

#if SC_REAL_IS_FLOAT
#error "src/util is built with sc_real = double (sc_tool_file is double in every build)"
#endif

/* pose from a position (m) and roll-pitch-yaw angles (deg) */
static void pose_from_pos_rpy(const double pos[3], const double rpy_deg[3], sc_tool_pose *pose)
{
    sc_frame f;
    sc_frame_from_pos_rpy_deg(pos, rpy_deg, &f);
    memcpy(pose->rot, f.rot, sizeof pose->rot);
    memcpy(pose->origin_m, f.origin, sizeof pose->origin_m);
}

sc_status sc_tool_from_kv(sc_kv *kv, sc_tool_file *tool)
{
    static const double zero3[3] = {0.0, 0.0, 0.0};
    double pos[3], rpy[3];
    long count = 0;
    unsigned i;
    sc_status st;
    if (tool == NULL || kv == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(tool, 0, sizeof *tool);
#define TRY(expr) SC_KV_TRY(st, expr)
    TRY(sc_kv_real(kv, "tool.mass_kg", &tool->mass_kg, 1e-3, 100.0));
    TRY(sc_kv_vec(kv, "tool.com_m", tool->com_m, 3u, -SC_TOOL_MAX_M, SC_TOOL_MAX_M));
    {
        /* default: a solid sphere of radius 0.05 m: I = 2/5 m r^2 */
        const double i0 = 0.4 * tool->mass_kg * 0.05 * 0.05;
        const double def[3] = {i0, i0, i0};
        const double *in = tool->inertia_kgm2;
        TRY(sc_kv_vec_opt(kv, "tool.inertia_kgm2", tool->inertia_kgm2, 3u, def, 1e-8, 100.0));
        if (in[0] + in[1] < in[2] || in[1] + in[2] < in[0] || in[2] + in[0] < in[1]) {
            (void)snprintf(kv->message, sizeof kv->message,
                           "%s:%u: tool.inertia_kgm2 violates the triangle inequality (no rigid body has it)",
                           kv->name, sc_kv_line(kv, "tool.inertia_kgm2"));
            return SC_ERR_BAD_CONFIG;
        }
    }
    TRY(sc_kv_vec(kv, "tool.point_m", pos, 3u, -SC_TOOL_MAX_M, SC_TOOL_MAX_M));
    TRY(sc_kv_vec_opt(kv, "tool.point_rpy_deg", rpy, 3u, zero3, -360.0, 360.0));
    pose_from_pos_rpy(pos, rpy, &tool->tcp);
    TRY(sc_kv_vec(kv, "sensor.origin_m", pos, 3u, -SC_TOOL_MAX_M, SC_TOOL_MAX_M));
    TRY(sc_kv_vec_opt(kv, "sensor.rpy_deg", rpy, 3u, zero3, -360.0, 360.0));
    pose_from_pos_rpy(pos, rpy, &tool->sensor);
    TRY(sc_kv_int(kv, "vertices.count", &count, 1, (long)SC_TOOL_MAX_VERTICES));
    tool->vertex_count = (unsigned)count;
    TRY(sc_kv_real(kv, "vertices.radius_m", &tool->radius_m, 1e-4, 0.1));
    for (i = 0; i < tool->vertex_count; ++i) {
        char key[32];
        (void)snprintf(key, sizeof key, "vertices.v%u", i);
        TRY(sc_kv_vec(kv, key, tool->vertex_m[i], 3u, -SC_TOOL_MAX_M, SC_TOOL_MAX_M));
    }
#undef TRY
    return SC_OK;
}
