/* Test harness of the controller (see harness.h). */
#include "harness.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <string.h>
#include <cmocka.h>

#include "seamctl/kvconf.h"
#include "seamctl/screw.h"

void h_params(sc_ctrl_params *p)
{
    sc_ctrl_params_default(p);
    p->tare_cycles = 20u;
    p->friction_coefficient = 0; /* the kinematic plant's contacts are frictionless */
}

void h_q0(double q[6])
{
    const double hp = 1.5707963267948966;
    q[0] = 0.0;
    q[1] = -hp;
    q[2] = hp;
    q[3] = -hp;
    q[4] = -hp;
    q[5] = 0.0;
}

void h_load_tool(const char *path, sc_ctrl_tool *tool)
{
    static sc_kv kv;
    sc_status st = sc_kv_load(&kv, path);
    if (st == SC_OK) {
        st = sc_ctrl_tool_from_kv(&kv, tool);
    }
    if (st != SC_OK) {
        print_error("%s\n", sc_kv_message(&kv));
    }
    assert_int_equal(st, SC_OK);
}

void h_init(harness *h, const sc_ctrl_tool *tool, const sc_ctrl_params *params)
{
    sc_status st;
    memset(h, 0, sizeof *h);
    sc_arm_ur5e(&h->arm);
    h->tool = *tool;
    h->params = *params;
    h_q0(h->q);
    h->gravity = 9.81;
    h->heartbeat_cycles = 200u; /* a live script: well inside task_timeout_ms */
    h->bias[0] = 1.5;
    h->bias[1] = -0.7;
    h->bias[2] = 2.0;
    h->bias[3] = 0.03;
    h->bias[4] = -0.02;
    h->bias[5] = 0.01;
    assert_int_equal(sc_loopback_init(&h->lb, &h->pc, &h->pa), SC_OK);
    st = sc_ctrl_init(&h->ctrl, &h->arm, &h->tool, &h->params);
    if (st != SC_OK) {
        print_error("init: %s (%s)\n", sc_status_name(st), sc_ctrl_init_error(&h->ctrl));
    }
    assert_int_equal(st, SC_OK);
    task_keys_make(2u, &h->keys);
    assert_int_equal(sc_ctrl_set_keys(&h->ctrl, h->keys.operator_key, h->keys.drive_key, h->keys.ctrl_epoch), SC_OK);
    sc_secoc_tx_init(&h->op_tx, h->keys.operator_key);
    sc_secoc_tx_epoch(&h->op_tx, h->keys.ctrl_epoch);
}

static void q_real(const harness *h, sc_real q[6])
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        q[i] = (sc_real)h->q[i];
    }
}

void h_flange(const harness *h, sc_frame *f)
{
    sc_real q[6];
    q_real(h, q);
    assert_int_equal(sc_kin_fk(&h->arm, q, f, NULL), SC_OK);
}

static void to_parent(const sc_frame *f, const sc_real p[3], double out[3])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        out[i] = (double)(f->rot[i][0] * p[0] + f->rot[i][1] * p[1] + f->rot[i][2] * p[2] + f->origin[i]);
    }
}

void h_vertex(const harness *h, unsigned v, double out[3])
{
    sc_frame f;
    h_flange(h, &f);
    to_parent(&f, h->tool.vertex_flange[v], out);
}

void h_tool_point(const harness *h, double out[3])
{
    sc_frame f;
    h_flange(h, &f);
    to_parent(&f, h->tool.tcp_flange.origin, out);
}

void h_add_plane(harness *h, const double point[3], const double normal[3], double stiffness)
{
    h_plane *p;
    double n;
    assert_true(h->n_planes < H_MAX_PLANES);
    p = &h->plane[h->n_planes++];
    n = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
    memcpy(p->point, point, sizeof p->point);
    p->normal[0] = normal[0] / n;
    p->normal[1] = normal[1] / n;
    p->normal[2] = normal[2] / n;
    p->stiffness = stiffness;
}

double h_normal_speed(const double t[6], const double p[3], const double e[3])
{
    const double v[3] = {t[3] + t[1] * p[2] - t[2] * p[1], t[4] + t[2] * p[0] - t[0] * p[2],
                         t[5] + t[0] * p[1] - t[1] * p[0]};
    return e[0] * v[0] + e[1] * v[1] + e[2] * v[2];
}

/* ---- script side ---------------------------------------------------------- */

void h_sign(harness *h, sc_can_frame *f)
{
    assert_int_equal(sc_secoc_sign(&h->op_tx, f), SC_OK);
}

void h_send_raw(harness *h, const sc_can_frame *f)
{
    assert_int_equal(h->pa.send(&h->pa, f), SC_OK);
}

static void send_msg(harness *h, sc_proto_msg *m)
{
    sc_can_frame f;
    assert_int_equal(task_msg_encode(h->tx_task, &h->op_tx, m, &f), SC_OK);
    h_send_raw(h, &f);
}

void h_send_config(harness *h, uint8_t model, uint8_t vertices, uint8_t motion_mode, const double approach[3],
                   double approach_speed, double travel_max, double force_max, double speed_max, uint8_t base_i)
{
    sc_proto_msg m;
    task_msg_config(&m, model, vertices, base_i, motion_mode, approach, approach_speed, travel_max, force_max,
                    speed_max);
    send_msg(h, &m);
}

void h_send_normal(harness *h, uint8_t slot, uint8_t vertex, const double n[3])
{
    sc_proto_msg m;
    const double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const double unit[3] = {n[0] / l, n[1] / l, n[2] / l};
    task_msg_normal(&m, slot, vertex, unit);
    send_msg(h, &m);
}

void h_send_force(harness *h, double f0, double f1, double f2)
{
    sc_proto_msg m;
    const double f[3] = {f0, f1, f2};
    task_msg_force(&m, f);
    send_msg(h, &m);
}

void h_send_motion(harness *h, uint8_t mode, uint8_t slot, uint8_t mask, const double v[6])
{
    sc_proto_msg m;
    task_msg_motion(&m, mode, slot, mask, v);
    send_msg(h, &m);
}

void h_send_cmd(harness *h, uint8_t command)
{
    sc_proto_msg m;
    task_msg_cmd(&m, command);
    send_msg(h, &m);
}

/* ---- plant ------------------------------------------------------------------ */

/* Contact wrench on the tool (base frame, moment about the base origin) plus
 * gravity, then the sensor reading: the wrench the tool exerts on the sensor. */
static void plant_reading(harness *h, sc_real reading[6])
{
    sc_frame fl, sensor;
    double w[6] = {0, 0, 0, 0, 0, 0}, com[3];
    sc_real wb[6], ws[6];
    unsigned v, k, i;
    h_flange(h, &fl);
    for (v = 0; v < h->tool.n_vertices; ++v) {
        double c[3];
        h->lambda_true[v] = 0.0;
        to_parent(&fl, h->tool.vertex_flange[v], c);
        for (k = 0; k < h->n_planes; ++k) {
            const h_plane *p = &h->plane[k];
            const double r = (double)h->tool.vertex_radius_m;
            const double dist = p->normal[0] * (c[0] - p->point[0]) + p->normal[1] * (c[1] - p->point[1]) +
                                p->normal[2] * (c[2] - p->point[2]);
            const double pen = r - dist;
            if (pen > 0.0) {
                const double lam = p->stiffness * pen;
                const double pt[3] = {c[0] - r * p->normal[0], c[1] - r * p->normal[1], c[2] - r * p->normal[2]};
                const double f[3] = {lam * p->normal[0], lam * p->normal[1], lam * p->normal[2]};
                w[0] += f[0];
                w[1] += f[1];
                w[2] += f[2];
                w[3] += pt[1] * f[2] - pt[2] * f[1];
                w[4] += pt[2] * f[0] - pt[0] * f[2];
                w[5] += pt[0] * f[1] - pt[1] * f[0];
                h->lambda_true[v] += lam;
            }
        }
    }
    /* gravity at the centre of mass */
    to_parent(&fl, h->tool.com_flange, com);
    {
        const double fg = -(double)h->tool.mass_kg * h->gravity;
        w[2] += fg;
        w[3] += com[1] * fg;
        w[4] += -com[0] * fg;
    }
    /* the tool exerts on the sensor what acts on the tool (quasi-static) */
    for (i = 0; i < 6u; ++i) {
        wb[i] = (sc_real)w[i];
    }
    {
        sc_frame tmp = fl;
        unsigned r, cc;
        for (r = 0; r < 3u; ++r) {
            for (cc = 0; cc < 3u; ++cc) {
                tmp.rot[r][cc] = fl.rot[r][0] * h->tool.sensor_flange.rot[0][cc] +
                                 fl.rot[r][1] * h->tool.sensor_flange.rot[1][cc] +
                                 fl.rot[r][2] * h->tool.sensor_flange.rot[2][cc];
            }
        }
        {
            double o[3];
            to_parent(&fl, h->tool.sensor_flange.origin, o);
            for (r = 0; r < 3u; ++r) {
                tmp.origin[r] = (sc_real)o[r];
            }
        }
        sensor = tmp;
    }
    sc_wrench_to_child(&sensor, wb, ws);
    for (i = 0; i < 6u; ++i) {
        reading[i] = ws[i] + (sc_real)h->bias[i];
    }
}

static void publish(harness *h)
{
    sc_can_frame f;
    sc_proto_joint_state js;
    sc_proto_ft_sensor ft;
    unsigned i;
    memset(&js, 0, sizeof js);
    memset(&ft, 0, sizeof ft);
    for (i = 0; i < 6u; ++i) {
        js.q_rad[i] = (sc_real)h->q[i];
        js.qd_radps[i] = (sc_real)(h->override_qd ? h->qd_meas[i] : h->qd[i]);
    }
    js.step = h->step;
    js.drive_status = (uint8_t)(SC_DRIVE_ENABLED | h->drive_extra);
    plant_reading(h, ft.wrench_sensor);
    ft.step = h->step;
    ft.sensor_status = h->ft_status;
    if (!h->drop_js) {
        uint8_t ctr;
        if (h->skip_js_once) {
            (void)sc_e2e_tx_next(&h->tx_js);
            h->skip_js_once = 0;
        }
        ctr = sc_e2e_tx_next(&h->tx_js);
        assert_int_equal(sc_proto_encode_joint_state(&js, ctr, &f), SC_OK);
        if (h->corrupt_js_once) {
            f.data[3] ^= 0x10u;
            h->corrupt_js_once = 0;
            h->js_lost = 1;
        }
        h_send_raw(h, &f);
        if (h->repeat_js_once) {
            h_send_raw(h, &f);
            h->repeat_js_once = 0;
        }
    }
    if (!h->drop_ft) {
        assert_int_equal(sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&h->tx_ft), &f), SC_OK);
        h_send_raw(h, &f);
    }
}

static void check_cmd(harness *h, const sc_proto_joint_cmd *c)
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        const double cap = (double)h->params.joint_speed_max_radps;
        const double q = (double)c->qd_radps[i];
        if (!isfinite(q) || fabs(q) > cap + 1e-4) {
            h->violation = 1;
            print_error("cycle %u: qd%u = %g beyond %g\n", h->cycles, i + 1u, q, cap);
        }
        if (c->mode == SC_JOINT_MODE_STOP && q != 0.0) {
            h->violation = 1;
            print_error("cycle %u: STOP with qd%u = %g\n", h->cycles, i + 1u, q);
        }
    }
    if (c->step != h->step && !h->drop_js && !h->js_lost) {
        h->violation = 1;
        print_error("cycle %u: JOINT_CMD answers step %u, not %u\n", h->cycles, c->step, h->step);
    }
}

void h_cycle(harness *h)
{
    sc_can_frame f;
    sc_ctrl_out out;
    sc_status st;
    unsigned i, got_cmd = 0;
    h->js_lost = h->bus_off;
    if (h->step % 10u == 0u) {
        /* the drives' DRIVE_STATUS every 10 ms, as the simulator sends it: the controller signs for its epoch */
        sc_proto_drive_status ds;
        memset(&ds, 0, sizeof ds);
        ds.epoch = h->keys.drive_epoch;
        assert_int_equal(sc_proto_encode_drive_status(&ds, sc_e2e_tx_next(&h->tx_drive), &f), SC_OK);
        assert_int_equal(h->pa.send(&h->pa, &f), SC_OK);
    }
    if (h->heartbeat_cycles > 0u && h->cycles % h->heartbeat_cycles == 0u) {
        h_send_cmd(h, SC_TASK_COMMAND_NONE);
    }
    publish(h);
    /* controller: receive everything, step (ready or "timeout"), send */
    if (h->bus_off) {
        sc_loopback_set_bus_off(&h->lb, 1);
    }
    for (;;) {
        st = h->pc.recv(&h->pc, &f, 0u);
        if (st == SC_ERR_TIMEOUT) {
            break;
        }
        if (st == SC_ERR_BUS_OFF) {
            sc_ctrl_bus_error(&h->ctrl, st);
            break;
        }
        assert_int_equal(st, SC_OK);
        (void)sc_ctrl_rx(&h->ctrl, &f);
    }
    sc_loopback_set_bus_off(&h->lb, 0);
    assert_int_equal(sc_ctrl_step(&h->ctrl, &out), SC_OK);
    sc_ctrl_report_exec(&h->ctrl, 20000u);

    assert_true(out.n_frames >= 1u && out.n_frames <= SC_CTRL_MAX_TX);
    for (i = 0; i < out.n_frames; ++i) {
        assert_int_equal(h->pc.send(&h->pc, &out.frame[i]), SC_OK);
    }
    /* plant / script: read what the controller sent */
    for (;;) {
        sc_proto_msg m;
        st = h->pa.recv(&h->pa, &f, 0u);
        if (st != SC_OK) {
            break;
        }
        assert_int_equal(sc_proto_decode(&f, &m), SC_OK);
        if (m.kind == SC_PROTO_JOINT_CMD) {
            h->cmd = m.u.joint_cmd;
            h->cmd_frame = f;
            ++h->n_cmd;
            ++got_cmd;
            check_cmd(h, &h->cmd);
        } else if (m.kind == SC_PROTO_CTRL_STATUS) {
            h->status = m.u.ctrl_status;
            ++h->n_status;
        } else if (m.kind == SC_PROTO_CTRL_MODEL) {
            h->model = m.u.ctrl_model;
            ++h->n_model;
        }
    }
    assert_int_equal(got_cmd, 1u);
    /* the arm: integrate the command */
    h->mode = h->cmd.mode;
    for (i = 0; i < 6u; ++i) {
        h->qd[i] = (h->cmd.mode == SC_JOINT_MODE_VELOCITY) ? (double)h->cmd.qd_radps[i] : 0.0;
        h->q[i] += h->qd[i] * 1e-3;
    }
    ++h->step;
    ++h->cycles;
}

unsigned h_run(harness *h, unsigned n, int until_state)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        h_cycle(h);
        if (until_state >= 0 && h_state(h) == until_state) {
            return i + 1u;
        }
    }
    return n;
}

int h_state(const harness *h)
{
    return sc_ctrl_diagnostics(&h->ctrl)->state;
}

int h_fault(const harness *h)
{
    return sc_ctrl_diagnostics(&h->ctrl)->fault;
}
