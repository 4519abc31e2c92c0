/* Tool files (see tool.h and docs/scenes.md). */
#include "tool.h"

#include <stdio.h>
#include <string.h>

static void frame_from_pose(const sc_tool_pose *pose, sc_frame *f)
{
    memcpy(f->rot, pose->rot, sizeof f->rot);
    memcpy(f->origin, pose->origin_m, sizeof f->origin);
}

sc_status sim_tool_from_kv(sim_tool *tool, sc_kv *kv)
{
    sc_tool_file file;
    sc_status st;
    if (tool == NULL || kv == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(tool, 0, sizeof *tool);
    (void)snprintf(tool->path, sizeof tool->path, "%s", kv->name);
    st = sc_tool_from_kv(kv, &file);
    if (st != SC_OK) {
        return st;
    }
    tool->mass_kg = file.mass_kg;
    memcpy(tool->com_m, file.com_m, sizeof tool->com_m);
    memcpy(tool->inertia_kgm2, file.inertia_kgm2, sizeof tool->inertia_kgm2);
    frame_from_pose(&file.tcp, &tool->tcp);
    frame_from_pose(&file.sensor, &tool->sensor);
    tool->vertex_count = file.vertex_count;
    tool->radius_m = file.radius_m;
    memcpy(tool->vertex_m, file.vertex_m, sizeof tool->vertex_m);
    return SC_OK;
}

sc_status sim_tool_load(sim_tool *tool, const char *path, sc_kv *kv)
{
    sc_status st;
    if (tool == NULL || path == NULL || kv == NULL) {
        return SC_ERR_NULL_ARG;
    }
    st = sc_kv_load(kv, path);
    if (st == SC_OK) {
        st = sim_tool_from_kv(tool, kv);
    }
    if (st == SC_OK) {
        st = sc_kv_unused(kv, NULL);
    }
    return st;
}
