/*
 * The controller in closed loop with the simulator (sim/: ODE arm, sensor
 * model with noise, bias and filter, friction), in one process over the
 * loopback port, lockstep, with the shipped configurations (config/) and
 * scenes (sim/scenes/). The script's TASK_* frames are fed to the
 * controller as wire frames. Checked against the simulator's ground truth:
 * the true contact forces reach the set-points, the tool slides along the
 * seam, a STOP retracts to IDLE, and no fault occurs on the way.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "closed_loop.h"
#include "seamctl/motion.h"

typedef struct {
    cl_loop cl;
    int violation;
    double cap;
    sc_can_frame last_js;  /* the last JOINT_STATE_SEC the controller received */
    sc_can_frame first_js; /* the first one */
    unsigned js_seen;
} loop_t;

static loop_t L;

/* every step's command stays within the joint speed limit */
static void check_out(void *user, const sc_ctrl_out *out)
{
    loop_t *l = user;
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        if (!(fabs((double)out->cmd.qd_radps[i]) <= l->cap + 1e-4)) {
            l->violation = 1;
        }
    }
}

static void setup_loop_opts(loop_t *l, const char *scene, const char *config, unsigned opts)
{
    memset(l, 0, sizeof *l);
    if (cl_setup_opts(&l->cl, scene, config, opts) != SC_OK) {
        fail_msg("%s", l->cl.error);
    }
    l->cap = (double)l->cl.params.joint_speed_max_radps;
    l->cl.hooks.out = check_out;
    l->cl.user = l;
}

static void setup_loop(loop_t *l, const char *scene, const char *config)
{
    setup_loop_opts(l, scene, config, 0u);
}

/* cmocka teardown: runs after a failed test too */
static int teardown(void **state)
{
    (void)state;
    cl_destroy(&L.cl);
    return 0;
}

static void check(loop_t *l, sc_status st)
{
    if (st != SC_OK) {
        fail_msg("%s", l->cl.error);
    }
}

static void task(loop_t *l, sc_proto_msg *m)
{
    check(l, cl_task(&l->cl, m));
}

static void send_cmd(loop_t *l, uint8_t c)
{
    check(l, cl_send_cmd(&l->cl, c));
}

/* TASK_CONFIG from the scene's [expect]: its vertices and approach; the
 * normals: the true ones at the expected contacts, tilted by `tilt_rad`
 * about base x to exercise the tracking */
static void send_task_from_scene(loop_t *l, double force_n, double tilt_rad)
{
    check(l, cl_send_task_from_scene(&l->cl, force_n, tilt_rad));
}

/* CTRL_TRACE=1: one line every 100 cycles (state, estimated and true
 * forces, residual, tool point, slot 0 normal) */
static int trace_on;
static void trace(loop_t *l)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&l->cl.ctrl);
    const sim_state *st = sim_world_state(l->cl.world);
    if (!trace_on || l->cl.cycles % 100u != 0u) {
        return;
    }
    fprintf(stderr,
            "%6u %-8s %-12s est %6.2f %6.2f %6.2f true %6.2f %6.2f %6.2f res %5.2f tcp %.4f %.4f %.4f n0 %.3f %.3f %.3f\n",
            l->cl.cycles, sc_ctrl_state_name(d->state), sc_ctrl_fault_name(d->fault), (double)d->force_n[0],
            (double)d->force_n[1], (double)d->force_n[2], st->vertex[0].force_n, st->vertex[1].force_n,
            st->vertex[2].force_n, (double)d->residual_n, st->tcp.origin[0], st->tcp.origin[1], st->tcp.origin[2],
            (double)d->normal_base[0][0], (double)d->normal_base[0][1], (double)d->normal_base[0][2]);
}

static void cycle(loop_t *l)
{
    check(l, cl_cycle(&l->cl));
    trace(l);
}

static unsigned run(loop_t *l, unsigned n, int until_state)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        cycle(l);
        if (until_state >= 0 && sc_ctrl_diagnostics(&l->cl.ctrl)->state == until_state) {
            return i + 1u;
        }
    }
    return n;
}

static void expect_state(loop_t *l, int state)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&l->cl.ctrl);
    if (d->state != state) {
        fail_msg("cycle %u: state %s, fault %s (%s), expected %s", l->cl.cycles, sc_ctrl_state_name(d->state),
                 sc_ctrl_fault_name(d->fault), sc_status_name(d->fault_status), sc_ctrl_state_name((unsigned)state));
    }
}

/* mean true force of each expected vertex over n cycles */
static void mean_true_forces(loop_t *l, unsigned n, double out[3])
{
    unsigned i, k;
    memset(out, 0, 3u * sizeof out[0]);
    for (i = 0; i < n; ++i) {
        const sim_state *st;
        cycle(l);
        st = sim_world_state(l->cl.world);
        for (k = 0; k < l->cl.scene.expect_count; ++k) {
            out[k] += st->vertex[l->cl.scene.expect[k].vertex].force_n / (double)n;
        }
    }
}

static void engage(loop_t *l, double force_n, double tilt_rad)
{
    run(l, 20u, -1);
    send_task_from_scene(l, force_n, tilt_rad);
    send_cmd(l, SC_TASK_COMMAND_ARM);
    run(l, 1000u, SC_CTRL_STATE_ARMED);
    expect_state(l, SC_CTRL_STATE_ARMED);
    send_cmd(l, SC_TASK_COMMAND_START);
    run(l, 8000u, SC_CTRL_STATE_CONTACT);
    expect_state(l, SC_CTRL_STATE_CONTACT);
}

static void send_rates(loop_t *l, uint8_t mask, const double v[6])
{
    check(l, cl_send_rates(&l->cl, mask, v));
}

static double angle(const double a[3], const double b[3])
{
    const double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) /
                     (sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) * sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]));
    return acos(c > 1.0 ? 1.0 : c);
}

/* largest angle between a tracked normal and the simulator's true normal */
static double normal_error(loop_t *l)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&l->cl.ctrl);
    const sim_state *st = sim_world_state(l->cl.world);
    double worst = 0.0;
    unsigned k;
    for (k = 0; k < l->cl.scene.expect_count; ++k) {
        const double e[3] = {(double)d->normal_base[k][0], (double)d->normal_base[k][1], (double)d->normal_base[k][2]};
        const double a = angle(e, st->vertex[l->cl.scene.expect[k].vertex].normal);
        worst = a > worst ? a : worst;
    }
    return worst;
}

static void test_plane(void **state)
{
    double f[3];
    (void)state;
    setup_loop(&L, "sim/scenes/plane.scene", "config/plane.conf");
    engage(&L, 6.0, 0.05);
    run(&L, 2000u, -1);
    mean_true_forces(&L, 500u, f);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_true(fabs(f[0] - 6.0) < 0.5);
    /* the tracked normal found the plate */
    assert_true((double)sc_ctrl_diagnostics(&L.cl.ctrl)->normal_base[0][2] > cos(0.02));
    send_cmd(&L, SC_TASK_COMMAND_STOP);
    run(&L, 5000u, SC_CTRL_STATE_IDLE);
    expect_state(&L, SC_CTRL_STATE_IDLE);
    assert_false(L.violation);
}

/* Issue 13 item 4, one contact: a TASK_NORMAL 20 degrees off is a guess.
 * The force-based update (its gain normal_gain_force_per_s, config/plane.conf)
 * turns the tracked normal to within 2 degrees of the plate's within 0.5 s
 * of the first contact, without a fault, and the force is held. */
static void test_plane_normal_guess_20_degrees(void **state)
{
    const double tilt = 20.0 * (double)SC_PI / 180.0;
    unsigned i, made_at = 0;
    double f[3];
    (void)state;
    setup_loop(&L, "sim/scenes/plane.scene", "config/plane.conf");
    run(&L, 20u, -1);
    send_task_from_scene(&L, 5.0, tilt);
    send_cmd(&L, SC_TASK_COMMAND_ARM);
    run(&L, 1000u, SC_CTRL_STATE_ARMED);
    assert_true(normal_error(&L) > 0.99 * tilt);
    send_cmd(&L, SC_TASK_COMMAND_START);
    for (i = 0; i < 8000u && made_at == 0u; ++i) {
        cycle(&L);
        if (sc_ctrl_diagnostics(&L.cl.ctrl)->slot_flags[0] & SC_CTRL_SLOT_MADE) {
            made_at = L.cl.cycles;
        }
    }
    assert_int_not_equal(made_at, 0u);
    run(&L, 500u, -1);
    assert_true(normal_error(&L) < 2.0 * (double)SC_PI / 180.0);
    mean_true_forces(&L, 500u, f);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_true(fabs(f[0] - 5.0) < 0.5);
    assert_false(L.violation);
}

static void test_vgroove_slide(void **state)
{
    double f[3], t0[3], t1[3];
    const double v[6] = {0, 0, 0, 0.01, 0, 0};
    sc_proto_msg m;
    unsigned i;
    (void)state;
    setup_loop(&L, "sim/scenes/vgroove.scene", "config/vgroove.conf");
    engage(&L, 8.0, 0.0);
    run(&L, 2000u, -1);
    mean_true_forces(&L, 500u, f);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_int_equal(sc_ctrl_diagnostics(&L.cl.ctrl)->model, 2u);
    assert_true(fabs(f[0] - 8.0) < 0.8);
    assert_true(fabs(f[1] - 8.0) < 0.8);
    /* Slide at 10 mm/s for 2 s */
    memset(&m, 0, sizeof m);
    m.kind = SC_PROTO_TASK_MOTION;
    m.u.task_motion.mode = SC_MOTION_MODE_BASIS_RATES;
    m.u.task_motion.mask = 0x0Fu;
    for (i = 0; i < 6u; ++i) {
        m.u.task_motion.value[i] = (sc_real)v[i];
    }
    task(&L, &m);
    run(&L, 200u, -1);
    for (i = 0; i < 3u; ++i) {
        t0[i] = (double)sim_world_state(L.cl.world)->tcp.origin[i];
    }
    mean_true_forces(&L, 2000u, f);
    for (i = 0; i < 3u; ++i) {
        t1[i] = (double)sim_world_state(L.cl.world)->tcp.origin[i];
    }
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_true(fabs(fabs(t1[0] - t0[0]) - 0.02) < 0.002); /* along the seam (base x) */
    assert_true(fabs(t1[1] - t0[1]) < 0.001);
    assert_true(fabs(f[0] - 8.0) < 1.5); /* sliding: friction and tracking transients */
    assert_true(fabs(f[1] - 8.0) < 1.5);
    send_cmd(&L, SC_TASK_COMMAND_STOP);
    run(&L, 5000u, SC_CTRL_STATE_IDLE);
    expect_state(&L, SC_CTRL_STATE_IDLE);
    assert_false(L.violation);
}

static void keep_js(void *user, const sc_can_frame *f)
{
    loop_t *l = user;
    if (f->id == SC_PROTO_JOINT_STATE_SEC_ID) {
        if (l->js_seen++ == 0u) {
            l->first_js = *f;
        }
        l->last_js = *f;
    }
}

static void expect_reject(loop_t *l, const sc_can_frame *f, sc_status want, unsigned reason, uint32_t rejects)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&l->cl.ctrl);
    assert_int_equal(sc_ctrl_rx(&l->cl.ctrl, f), want);
    assert_int_equal(d->rejects, rejects);
    assert_int_equal(d->reject_reason, reason);
    assert_int_equal(d->reject_id, f->id);
}

/* sensor_auth: the V-groove task on authenticated sensor streams; a forged,
 * a replayed and a plain sensor frame are each rejected with their reason,
 * and the task goes on (3 rejects, under the window's 5). */
static void test_vgroove_sensor_auth(void **state)
{
    double f[3];
    sc_can_frame forged, plain;
    sc_proto_joint_state js;
    uint8_t counter = 0;
    uint32_t fv;
    unsigned i;
    (void)state;
    setup_loop_opts(&L, "sim/scenes/vgroove.scene", "config/vgroove.conf", CL_SENSOR_AUTH);
    L.cl.hooks.rx = keep_js;
    engage(&L, 8.0, 0.0);
    run(&L, 2000u, -1);
    mean_true_forces(&L, 500u, f);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_true(fabs(f[0] - 8.0) < 0.8);
    assert_true(fabs(f[1] - 8.0) < 0.8);
    assert_int_equal(sc_ctrl_diagnostics(&L.cl.ctrl)->rejects, 0u);
    assert_true(L.js_seen > 2000u);
    assert_int_equal(L.cl.bus.count.tx_unsigned, 0u);
    /* a forger without the key: the last frame with another position and a
     * fresh freshness value (fv + 1: the tag is what fails), CRC re-sealed */
    forged = L.last_js;
    forged.data[0] ^= 0x40u;
    fv = sc_secoc_frame_fv(&forged) + 1u;
    for (i = 0; i < SC_SECOC_FV_LEN; ++i) {
        forged.data[SC_PROTO_JOINT_STATE_SEC_FV_BYTE + i] = (uint8_t)(fv >> (8u * i));
    }
    assert_int_equal(sc_e2e_seal(&forged), SC_OK);
    expect_reject(&L, &forged, SC_ERR_MAC, SC_REJECT_MAC, 1u);
    /* a replay of the first authentic frame */
    expect_reject(&L, &L.first_js, SC_ERR_FRESHNESS, SC_REJECT_FRESHNESS, 2u);
    /* the plain stream is not taken at all */
    assert_int_equal(sc_proto_decode_joint_state_sec(&L.last_js, &js, &counter), SC_OK);
    assert_int_equal(sc_proto_encode_joint_state(&js, (uint8_t)(counter + 1u), &plain), SC_OK);
    expect_reject(&L, &plain, SC_ERR_MAC, SC_REJECT_MAC, 3u);
    run(&L, 500u, -1);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    send_cmd(&L, SC_TASK_COMMAND_STOP);
    run(&L, 5000u, SC_CTRL_STATE_IDLE);
    expect_state(&L, SC_CTRL_STATE_IDLE);
    assert_false(L.violation);
}

static void test_corner(void **state)
{
    double f[3];
    (void)state;
    setup_loop(&L, "sim/scenes/corner.scene", "config/corner.conf");
    engage(&L, 5.0, 0.0);
    run(&L, 2000u, -1);
    mean_true_forces(&L, 500u, f);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_int_equal(sc_ctrl_diagnostics(&L.cl.ctrl)->model, 3u);
    assert_true(fabs(f[0] - 5.0) < 0.8);
    assert_true(fabs(f[1] - 5.0) < 0.8);
    assert_true(fabs(f[2] - 5.0) < 0.8);
    assert_false(L.violation);
}

/* a curved seam: the fork follows the pulley's groove; both normals turn */
static void test_pulley_follow(void **state)
{
    const double v[6] = {0, 0, 0, 0.005, 0, 0};
    double f[3];
    unsigned i;
    (void)state;
    setup_loop(&L, "sim/scenes/pulley.scene", "config/pulley.conf");
    engage(&L, 6.0, 0.0);
    run(&L, 2000u, -1);
    send_rates(&L, 0x0Fu, v); /* Slide 5 mm/s along the (turning) seam */
    for (i = 0; i < 8u; ++i) {
        mean_true_forces(&L, 500u, f);
        expect_state(&L, SC_CTRL_STATE_CONTACT);
        assert_true(fabs(f[0] - 6.0) < 2.0);
        assert_true(fabs(f[1] - 6.0) < 2.0);
        assert_true(normal_error(&L) < 0.1);
    }
    assert_false(L.violation);
}

/* the pipe's normal turns as v0 slides round it */
static void test_pipe_plate(void **state)
{
    double f[3];
    (void)state;
    setup_loop(&L, "sim/scenes/pipe_plate.scene", "config/pipe_plate.conf");
    engage(&L, 5.0, 0.0);
    run(&L, 2000u, -1);
    mean_true_forces(&L, 500u, f);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_true(fabs(f[0] - 5.0) < 0.8);
    assert_true(fabs(f[1] - 5.0) < 0.8);
    assert_true(normal_error(&L) < 0.05);
    assert_false(L.violation);
}

int main(void)
{
    trace_on = getenv("CTRL_TRACE") != NULL;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_plane_normal_guess_20_degrees, teardown),
        cmocka_unit_test_teardown(test_plane, teardown),
        cmocka_unit_test_teardown(test_vgroove_slide, teardown),
        cmocka_unit_test_teardown(test_vgroove_sensor_auth, teardown),
        cmocka_unit_test_teardown(test_corner, teardown),
        cmocka_unit_test_teardown(test_pipe_plate, teardown),
        cmocka_unit_test_teardown(test_pulley_follow, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
