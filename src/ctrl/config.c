/*
 * Controller configuration and tool files through kvconf (see controller.h
 * and docs/controller.md). Not part of the portable step: it formats
 * messages with snprintf, but it never opens a file (the caller loads the
 * kv with sc_kv_load) and never allocates.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "seamctl/controller.h"
#include "seamctl/tool.h"

/* A real-valued key: name (= the params field), offset, range. */
typedef struct {
    const char *key;
    size_t offset;
    double min, max;
} real_key;

/* An integer-valued key (uint32_t fields). */
typedef struct {
    const char *key;
    size_t offset;
    long min, max;
} uint_key;

#define RK(name, lo, hi) {#name, offsetof(sc_ctrl_params, name), (double)(lo), (double)(hi)}
#define UK(name, lo, hi) {#name, offsetof(sc_ctrl_params, name), (long)(lo), (long)(hi)}

/* The keys and their ranges: the rows of seamctl/ctrl_params.def. Checks
 * of one key against another (e.g. contact_off_n < contact_on_n, gain *
 * period <= 1) are sc_ctrl_params_check()'s. */
static const real_key real_keys[] = {
#define SC_PARAM_REAL(name, unit, def, min, max, doc) RK(name, min, max),
#include "seamctl/ctrl_params.def"
};

static const uint_key uint_keys[] = {
#define SC_PARAM_U32(name, unit, def, min, max, doc) UK(name, min, max),
#include "seamctl/ctrl_params.def"
};

/* The int-valued keys: a sign (+1 or -1) or a boolean (0 or 1). */
typedef struct {
    const char *key;
    size_t offset;
    int is_sign;
} int_key;

static const int_key int_keys[] = {
#define SC_PARAM_SIGN(name, def, doc) {#name, offsetof(sc_ctrl_params, name), 1},
#define SC_PARAM_BOOL(name, def, doc) {#name, offsetof(sc_ctrl_params, name), 0},
#include "seamctl/ctrl_params.def"
};

/* A point key: three coordinates within +-norm_max, and the flag it sets. */
typedef struct {
    const char *key;
    size_t offset, flag_offset;
    double norm_max;
} point_key;

static const point_key point_keys[] = {
#define SC_PARAM_POINT(name, flag, key, unit, norm_max, doc) \
    {#key, offsetof(sc_ctrl_params, name), offsetof(sc_ctrl_params, flag), (double)(norm_max)},
#include "seamctl/ctrl_params.def"
};

static sc_status cross_check(sc_kv *kv, const sc_ctrl_params *p)
{
    const char *field = NULL;
    sc_status st = sc_ctrl_params_check(p, &field);
    if (st == SC_ERR_BAD_CONFIG) {
        const char *f = (field != NULL) ? field : "?";
        const unsigned line = sc_kv_line(kv, f);
        if (line > 0u) {
            (void)snprintf(kv->message, sizeof kv->message,
                           "%s:%u: %s is inconsistent with the other keys (see docs/controller.md)", kv->name, line,
                           f);
        } else {
            (void)snprintf(kv->message, sizeof kv->message,
                           "%s: the default of %s is inconsistent with the keys given (see docs/controller.md)",
                           kv->name, f);
        }
    }
    return st;
}

sc_status sc_ctrl_config_from_kv(sc_kv *kv, sc_ctrl_params *p, char tool_path[SC_CTRL_PATH_MAX])
{
    unsigned i;
    sc_status st;
    double v, tp[3];
    long l;
    int b;
    if (kv == NULL || p == NULL || tool_path == NULL) {
        return SC_ERR_NULL_ARG;
    }
    tool_path[0] = '\0';
    sc_ctrl_params_default(p);
    for (i = 0; i < sizeof real_keys / sizeof real_keys[0]; ++i) {
        const real_key *k = &real_keys[i];
        sc_real *field = (sc_real *)(void *)((char *)p + k->offset);
        st = sc_kv_real_opt(kv, k->key, &v, (double)*field, k->min, k->max);
        if (st != SC_OK) {
            return st;
        }
        *field = (sc_real)v;
    }
    for (i = 0; i < sizeof uint_keys / sizeof uint_keys[0]; ++i) {
        const uint_key *k = &uint_keys[i];
        uint32_t *field = (uint32_t *)(void *)((char *)p + k->offset);
        st = sc_kv_int_opt(kv, k->key, &l, (long)*field, k->min, k->max);
        if (st != SC_OK) {
            return st;
        }
        *field = (uint32_t)l;
    }
    for (i = 0; i < sizeof int_keys / sizeof int_keys[0]; ++i) {
        const int_key *k = &int_keys[i];
        int *field = (int *)(void *)((char *)p + k->offset);
        if (k->is_sign) {
            st = sc_kv_int_opt(kv, k->key, &l, (long)*field, -1, 1);
            if (st == SC_OK && l == 0) {
                (void)snprintf(kv->message, sizeof kv->message, "%s:%u: %s must be 1 or -1", kv->name,
                               sc_kv_line(kv, k->key), k->key);
                st = SC_ERR_BAD_CONFIG;
            }
            b = (int)l;
        } else {
            st = sc_kv_bool_opt(kv, k->key, &b, *field);
            b = b ? 1 : 0;
        }
        if (st != SC_OK) {
            return st;
        }
        *field = b;
    }
    for (i = 0; i < sizeof point_keys / sizeof point_keys[0]; ++i) {
        const point_key *k = &point_keys[i];
        if (sc_kv_has(kv, k->key)) {
            sc_real *point = (sc_real *)(void *)((char *)p + k->offset);
            unsigned j;
            st = sc_kv_vec(kv, k->key, tp, 3u, -k->norm_max, k->norm_max);
            if (st != SC_OK) {
                return st;
            }
            for (j = 0; j < 3u; ++j) {
                point[j] = (sc_real)tp[j];
            }
            *(int *)(void *)((char *)p + k->flag_offset) = 1;
        }
    }
/* the one PATH row: the tool file, returned in tool_path */
#define SC_PARAM_PATH(key, doc)                               \
    st = sc_kv_path(kv, #key, tool_path, SC_CTRL_PATH_MAX);   \
    if (st != SC_OK) {                                        \
        return st;                                            \
    }
#include "seamctl/ctrl_params.def"
    st = cross_check(kv, p);
    if (st != SC_OK) {
        return st;
    }
    return sc_kv_unused(kv, NULL);
}

static void copy_vec(const double in[3], sc_real out[3])
{
    out[0] = (sc_real)in[0];
    out[1] = (sc_real)in[1];
    out[2] = (sc_real)in[2];
}

/* every tool the reader accepts fits sc_ctrl_tool */
typedef char tool_vertices_fit[(SC_TOOL_MAX_VERTICES <= SC_CTRL_MAX_VERTICES) ? 1 : -1];

static void copy_pose(const sc_tool_pose *in, sc_frame *out)
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        copy_vec(in->rot[i], out->rot[i]);
    }
    copy_vec(in->origin_m, out->origin);
}

/* The tool file through the simulator's reader (seamctl/tool.h), in sc_real. */
sc_status sc_ctrl_tool_from_kv(sc_kv *kv, sc_ctrl_tool *tool)
{
    sc_tool_file file;
    unsigned i;
    sc_status st;
    const char *field = NULL;
    if (kv == NULL || tool == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(tool, 0, sizeof *tool);
    st = sc_tool_from_kv(kv, &file);
    if (st != SC_OK) {
        return st;
    }
    tool->mass_kg = (sc_real)file.mass_kg;
    copy_vec(file.com_m, tool->com_flange);
    copy_pose(&file.tcp, &tool->tcp_flange);
    copy_pose(&file.sensor, &tool->sensor_flange);
    tool->n_vertices = file.vertex_count;
    tool->vertex_radius_m = (sc_real)file.radius_m;
    for (i = 0; i < tool->n_vertices; ++i) {
        copy_vec(file.vertex_m[i], tool->vertex_flange[i]);
    }
    st = sc_ctrl_tool_check(tool, &field);
    if (st != SC_OK) {
        (void)snprintf(kv->message, sizeof kv->message, "%s:%u: %s is invalid", kv->name,
                       sc_kv_line(kv, field != NULL ? field : ""), field != NULL ? field : "?");
        return st;
    }
    return sc_kv_unused(kv, NULL);
}
