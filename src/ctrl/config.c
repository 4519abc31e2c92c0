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

#define RK(name, lo, hi) {#name, offsetof(sc_ctrl_params, name), (lo), (hi)}
#define UK(name, lo, hi) {#name, offsetof(sc_ctrl_params, name), (lo), (hi)}

/* Ranges here are the per-key ranges of docs/controller.md; cross-checks
 * (e.g. contact_off_n < contact_on_n, gain * period <= 1) are in
 * sc_ctrl_params_check(). */
static const real_key real_keys[] = {
    RK(metric_length_m, 0.001, 10.0),
    RK(gravity_mps2, 0.0, 20.0),
    RK(force_gain_mps_per_n, 0.0, 0.1),
    RK(force_speed_max_mps, 1e-6, 1.0),
    RK(force_setpoint_n, 0.0, 327.67),
    RK(force_filter_hz, 0.0, 1e4),
    RK(contact_on_n, 0.01, 300.0),
    RK(contact_off_n, 0.0, 300.0),
    RK(reapproach_travel_m, 1e-4, 1.0),
    RK(normal_gain_vel_per_s, 0.0, 1e4),
    RK(normal_gain_force_per_s, 0.0, 1e4),
    RK(normal_gain_multi_per_s, 0.0, 1e4),
    RK(normal_speed_min_mps, 0.0, 1.0),
    RK(normal_force_rate_max_nps, 0.0, 1e5),
    RK(normal_speed_ratio_max, 0.0, 1.0),
    RK(contact_stiffness_n_m, 0.0, 1e9),
    RK(normal_deviation_max_rad, 0.001, 3.14159),
    RK(friction_coefficient, 0.0, 2.0),
    RK(friction_damping_n_s_m, 1.0, 1e9),
    RK(distance_gain_per_s, 0.0, 1e4),
    RK(distance_rate_max_mps, 1e-6, 1.0),
    RK(dls_damping, 0.0, 1.0),
    RK(speed_max_mps, 1e-4, 2.0),
    RK(rate_max_radps, 1e-4, 5.0),
    RK(joint_speed_max_radps, 1e-4, 3.2767),
    RK(joint_margin_rad, 0.0, 1.0),
    RK(joint_accel_max_radps2, 0.01, 1000.0),
    RK(force_max_n, 0.1, 655.35),
    RK(travel_max_m, 1e-4, 6.5535),
    RK(speed_fault_factor, 1.0, 10.0),
    RK(tare_speed_max_radps, 1e-5, 1.0),
    RK(retract_distance_m, 0.0, 1.0),
    RK(retract_speed_mps, 1e-5, 2.0),
    RK(tracking_error_max_radps, 1e-4, 10.0),
};

static const uint_key uint_keys[] = {
    UK(period_us, 100, 100000),          UK(late_us, 1, 1000000),       UK(contact_lost_cycles, 1, 100000),
    UK(contact_on_cycles, 1, 100000),
    UK(stale_cycles, 0, 1000),           UK(crc_errors_max, 0, 65535),  UK(counter_errors_max, 0, 65535),
    UK(tare_cycles, 1, 100000),          UK(tracking_cycles, 0, 100000),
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
    st = sc_kv_int_opt(kv, "ft_sign", &l, (long)p->ft_sign, -1, 1);
    if (st != SC_OK) {
        return st;
    }
    if (l == 0) {
        (void)snprintf(kv->message, sizeof kv->message, "%s:%u: ft_sign must be 1 or -1", kv->name,
                       sc_kv_line(kv, "ft_sign"));
        return SC_ERR_BAD_CONFIG;
    }
    p->ft_sign = (int)l;
    st = sc_kv_bool_opt(kv, "lockstep", &b, p->lockstep);
    if (st != SC_OK) {
        return st;
    }
    p->lockstep = b ? 1 : 0;
    st = sc_kv_bool_opt(kv, "task_counter_strict", &b, p->task_counter_strict);
    if (st != SC_OK) {
        return st;
    }
    p->task_counter_strict = b ? 1 : 0;
    if (sc_kv_has(kv, "tool_point_m")) {
        st = sc_kv_vec(kv, "tool_point_m", tp, 3u, -2.0, 2.0);
        if (st != SC_OK) {
            return st;
        }
        for (i = 0; i < 3u; ++i) {
            p->tool_point_flange[i] = (sc_real)tp[i];
        }
        p->tool_point_override = 1;
    }
    st = sc_kv_path(kv, "tool", tool_path, SC_CTRL_PATH_MAX);
    if (st != SC_OK) {
        return st;
    }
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
