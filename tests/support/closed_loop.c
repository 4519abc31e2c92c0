/* One closed loop of controller and simulator (see closed_loop.h). */
#include "closed_loop.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "seamctl/kvconf.h"
#include "task_msg.h"

static sc_status fail(cl_loop *l, sc_status st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(l->error, sizeof l->error, fmt, ap);
    va_end(ap);
    return st == SC_OK ? SC_ERR_BAD_CONFIG : st;
}

static sc_status load_ctrl(cl_loop *l, const char *config, int sensor_auth, const cl_env *env)
{
    static sc_kv kv, tkv;
    static char tool_path[SC_CTRL_PATH_MAX];
    sc_ctrl_tool tool;
    sc_arm arm;
    sc_status st = sc_kv_load(&kv, config);
    if (st == SC_OK) {
        st = sc_ctrl_config_from_kv(&kv, &l->params, tool_path);
    }
    if (st != SC_OK) {
        return fail(l, st, "%s", sc_kv_message(&kv));
    }
    l->params.sensor_auth = sensor_auth ? 1 : l->params.sensor_auth;
    if (env->expected_n_m >= 0.0) {
        l->params.contact_stiffness_n_m = (sc_real)env->expected_n_m;
    }
    if (env->bandwidth_radps >= 0.0) {
        l->params.force_bandwidth_radps = (sc_real)env->bandwidth_radps;
    }
    if (env->bias_track_tau_s > 0.0) {
        l->params.bias_track_tau_s = (sc_real)env->bias_track_tau_s;
    }
    st = sc_kv_load(&tkv, tool_path);
    if (st == SC_OK) {
        st = sc_ctrl_tool_from_kv(&tkv, &tool);
    }
    if (st != SC_OK) {
        return fail(l, st, "%s", sc_kv_message(&tkv));
    }
    sc_arm_ur5e(&arm);
    st = sc_ctrl_init(&l->ctrl, &arm, &tool, &l->params);
    return st == SC_OK ? SC_OK : fail(l, st, "sc_ctrl_init: %s", sc_ctrl_init_error(&l->ctrl));
}

sc_status cl_setup(cl_loop *l, const char *scene_path, const char *config_path)
{
    return cl_setup_opts(l, scene_path, config_path, 0u);
}

sc_status cl_setup_opts(cl_loop *l, const char *scene_path, const char *config_path, unsigned opts)
{
    const cl_env keep = {-1.0, -1.0, -1.0, 0.0, 0.0};
    return cl_setup_env(l, scene_path, config_path, opts, &keep);
}

sc_status cl_setup_env(cl_loop *l, const char *scene_path, const char *config_path, unsigned opts, const cl_env *env)
{
    const int sensor_auth = (opts & CL_SENSOR_AUTH) != 0u;
    char msg[1024];
    sim_bus_config bc;
    sc_status st;
    memset(l, 0, sizeof *l);
    if (sim_scene_load(&l->scene, scene_path, msg, sizeof msg) != SC_OK) {
        return fail(l, SC_ERR_BAD_CONFIG, "%s: %s", scene_path, msg);
    }
    if (env->stiffness_n_m >= 0.0) {
        sim_scene_set_stiffness(&l->scene, env->stiffness_n_m);
    }
    l->scene.sensor.bias_ramp[2] += env->bias_ramp_fz_n_per_s;
    if (sim_world_create(&l->scene, &l->world, msg, sizeof msg) != SC_OK) {
        return fail(l, SC_ERR_BAD_CONFIG, "%s: %s", scene_path, msg);
    }
    st = sc_loopback_init(&l->lb, &l->pa, &l->pc);
    if (st != SC_OK) {
        return fail(l, st, "sc_loopback_init");
    }
    task_keys_make(1u, &l->keys);
    sim_bus_config_default(&bc);
    memcpy(bc.drive_key, l->keys.drive_key, sizeof bc.drive_key);
    bc.has_key = 1;
    bc.epoch = l->keys.drive_epoch;
    if (sensor_auth) {
        bc.sensor_auth = 1;
        memcpy(bc.sensor_key, l->keys.sensor_key, sizeof bc.sensor_key);
        bc.ctrl_epoch = l->keys.ctrl_epoch; /* in one process the first frames can be signed at once */
    }
    sim_bus_init(&l->bus, l->world, &l->pa, &bc, NULL);
    l->heartbeat_cycles = 200u; /* a live script, well inside task_timeout_ms */
    l->approach_speed_mps = 0.01;
    st = load_ctrl(l, config_path, sensor_auth, env);
    if (st != SC_OK) {
        return st;
    }
    st = sc_ctrl_set_keys(&l->ctrl, l->keys.operator_key, l->keys.drive_key, l->keys.ctrl_epoch);
    if (st != SC_OK) {
        return fail(l, st, "sc_ctrl_set_keys: %s", sc_status_name(st));
    }
    if (sensor_auth) {
        st = sc_ctrl_set_sensor_key(&l->ctrl, l->keys.sensor_key);
        if (st != SC_OK) {
            return fail(l, st, "sc_ctrl_set_sensor_key: %s", sc_status_name(st));
        }
    }
    sc_secoc_tx_init(&l->op_tx, l->keys.operator_key);
    sc_secoc_tx_epoch(&l->op_tx, l->keys.ctrl_epoch);
    return SC_OK;
}

void cl_destroy(cl_loop *l)
{
    sim_world_destroy(l->world);
    l->world = NULL;
}

static sc_status ctrl_rx(cl_loop *l, const sc_can_frame *f)
{
    if (l->hooks.rx != NULL) {
        l->hooks.rx(l->user, f);
    }
    return sc_ctrl_rx(&l->ctrl, f);
}

sc_status cl_cycle(cl_loop *l)
{
    sc_can_frame f;
    sc_ctrl_out out;
    sc_status st;
    unsigned i;
    if (l->heartbeat_cycles > 0u && l->cycles % l->heartbeat_cycles == 0u) {
        st = cl_send_cmd(l, SC_TASK_COMMAND_NONE);
        if (st != SC_OK) {
            return st;
        }
    }
    st = sim_bus_publish(&l->bus);
    if (st != SC_OK) {
        return fail(l, st, "cycle %u: sim_bus_publish", l->cycles);
    }
    while (l->pc.recv(&l->pc, &f, 0u) == SC_OK) {
        (void)ctrl_rx(l, &f);
    }
    if (!sc_ctrl_ready(&l->ctrl)) {
        return fail(l, SC_ERR_TIMEOUT, "cycle %u: the controller is not ready to step", l->cycles);
    }
    if (l->hooks.step != NULL) {
        l->hooks.step(l->user);
    }
    st = sc_ctrl_step(&l->ctrl, &out);
    if (st != SC_OK) {
        return fail(l, st, "cycle %u: sc_ctrl_step: %s", l->cycles, sc_status_name(st));
    }
    if (l->hooks.out != NULL) {
        l->hooks.out(l->user, &out);
    }
    for (i = 0; i < out.n_frames; ++i) {
        st = l->pc.send(&l->pc, &out.frame[i]);
        if (st != SC_OK) {
            return fail(l, st, "cycle %u: loopback send", l->cycles);
        }
    }
    if (sim_bus_wait_command(&l->bus, 0u) != 1) {
        return fail(l, SC_ERR_TIMEOUT, "cycle %u: the simulator got no JOINT_CMD", l->cycles);
    }
    sim_bus_advance(&l->bus);
    ++l->cycles;
    return SC_OK;
}

unsigned cl_run(cl_loop *l, unsigned n, int until_state, sc_status *st)
{
    unsigned i;
    *st = SC_OK;
    for (i = 0; i < n; ++i) {
        *st = cl_cycle(l);
        if (*st != SC_OK) {
            return i;
        }
        if (until_state >= 0 && sc_ctrl_diagnostics(&l->ctrl)->state == until_state) {
            return i + 1u;
        }
    }
    return n;
}

sc_status cl_task(cl_loop *l, sc_proto_msg *m)
{
    sc_can_frame f;
    sc_status st;
    st = task_msg_encode(l->tx_task, &l->op_tx, m, &f);
    if (st != SC_OK) {
        return fail(l, st, "sc_proto_encode: task frame: %s", sc_status_name(st));
    }
    st = ctrl_rx(l, &f);
    return st == SC_OK ? SC_OK : fail(l, st, "sc_ctrl_rx: task frame: %s", sc_status_name(st));
}

sc_status cl_send_cmd(cl_loop *l, uint8_t command)
{
    sc_proto_msg m;
    task_msg_cmd(&m, command);
    return cl_task(l, &m);
}

sc_status cl_send_task_from_scene(cl_loop *l, double force_n, double tilt_rad)
{
    const sim_scene *sc = &l->scene;
    const double force[3] = {force_n, force_n, force_n};
    sc_proto_msg m;
    sc_status st;
    unsigned k, v = 0;
    for (k = 0; k < sc->expect_count; ++k) {
        v |= 1u << sc->expect[k].vertex;
    }
    task_msg_config(&m, (uint8_t)sc->expect_count, (uint8_t)v, 0u, SC_MOTION_MODE_BASIS_RATES, sc->approach,
                    l->approach_speed_mps, 0.05, 40.0, 0.05);
    st = cl_task(l, &m);
    for (k = 0; st == SC_OK && k < sc->expect_count; ++k) {
        /* the expected surface's normal where the vertex will touch: ask the
         * simulator's geometry for the vertex pushed a little into it */
        const sim_state *ws = sim_world_state(l->world);
        double c[1][3], step_m, n_base[3];
        sim_contact_geom g[8];
        unsigned n = 0, i, best = 0;
        for (step_m = 0.0; n == 0u && step_m < 0.05; step_m += 0.0005) {
            for (i = 0; i < 3u; ++i) {
                c[0][i] = ws->vertex[sc->expect[k].vertex].centre[i] + step_m * sc->approach[i];
            }
            n = sim_contacts_compute(sc, (const double(*)[3])c, 1u, sc->tool.radius_m, g, 8u);
        }
        if (n == 0u) {
            return fail(l, SC_ERR_BAD_CONFIG, "slot %u: no contact along the approach", k);
        }
        for (i = 0; i < n; ++i) {
            if (g[i].surface == sc->expect[k].surface) {
                best = i;
            }
        }
        n_base[0] = g[best].normal[0];
        n_base[1] = g[best].normal[1] * cos(tilt_rad) - g[best].normal[2] * sin(tilt_rad);
        n_base[2] = g[best].normal[1] * sin(tilt_rad) + g[best].normal[2] * cos(tilt_rad);
        task_msg_normal(&m, (uint8_t)k, (uint8_t)sc->expect[k].vertex, n_base);
        st = cl_task(l, &m);
    }
    if (st != SC_OK) {
        return st;
    }
    task_msg_force(&m, force);
    return cl_task(l, &m);
}

sc_status cl_send_rates(cl_loop *l, uint8_t mask, const double v[6])
{
    sc_proto_msg m;
    task_msg_motion(&m, SC_MOTION_MODE_BASIS_RATES, 0u, mask, v);
    return cl_task(l, &m);
}
