/*
 * Controller tests through the public API and the wire format: the state
 * machine and the control law on a plate (one contact), a V-groove (two)
 * and a three-facet pit (three), with the in-process plant of harness.c.
 * The checks are first-principles ones: contact forces reach their
 * set-points, the motion part of the commanded twist keeps every contact
 * in its tangent plane, the force part moves each contact along its own
 * normal only, the motion specification is followed.
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <string.h>
#include <cmocka.h>

#include "harness.h"
#include "scenes.h"
#include "seamctl/motion.h"
#include "seamctl/screw.h"

static harness H; /* large: static */

/* exactness of identities that hold to rounding error */
#if SC_REAL_IS_FLOAT
#define TIGHT 2e-5
#else
#define TIGHT 1e-9
#endif

static void diag_twist(const sc_real in[6], double out[6])
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        out[i] = (double)in[i];
    }
}

static void diag_vec3(const sc_real in[3], double out[3])
{
    out[0] = (double)in[0];
    out[1] = (double)in[1];
    out[2] = (double)in[2];
}

/* ---- parameters and init ------------------------------------------------- */

static void test_params_default_valid(void **state)
{
    sc_ctrl_params p;
    const char *field = "x";
    (void)state;
    sc_ctrl_params_default(&p);
    assert_int_equal(sc_ctrl_params_check(&p, &field), SC_OK);
    assert_null(field);
}

static void test_params_refused_by_name(void **state)
{
    struct {
        const char *field;
        void (*set)(sc_ctrl_params *);
    } cases[8];
    sc_ctrl_params p;
    const char *field;
    (void)state;
#define CASE(i, name, stmt)                          \
    do {                                             \
        sc_ctrl_params_default(&p);                  \
        stmt;                                        \
        field = NULL;                                \
        assert_int_equal(sc_ctrl_params_check(&p, &field), SC_ERR_BAD_CONFIG); \
        assert_non_null(field);                      \
        assert_string_equal(field, name);            \
    } while (0)
    (void)cases;
    CASE(0, "period_us", p.period_us = 10u);
    CASE(1, "force_gain_mps_per_n", p.force_gain_mps_per_n = (sc_real)NAN);
    CASE(2, "contact_off_n", p.contact_off_n = p.contact_on_n);
    CASE(3, "normal_gain_vel_per_s", p.normal_gain_vel_per_s = (sc_real)5000);
    CASE(4, "joint_speed_max_radps", p.joint_speed_max_radps = (sc_real)4);
    CASE(5, "retract_speed_mps", p.retract_speed_mps = (sc_real)1);
    CASE(6, "ft_sign", p.ft_sign = 0);
    CASE(7, "force_setpoint_n", p.force_setpoint_n = (sc_real)60);
#undef CASE
}

static void test_init_refuses_bad_tool(void **state)
{
    sc_ctrl_tool tool;
    sc_ctrl_params p;
    sc_arm arm;
    static sc_ctrl c;
    (void)state;
    h_load_tool("sim/tools/fork2.tool", &tool);
    h_params(&p);
    sc_arm_ur5e(&arm);
    tool.sensor_flange.rot[0][0] = (sc_real)2;
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_ERR_BAD_CONFIG);
    assert_string_equal(sc_ctrl_init_error(&c), "sensor.rpy_deg");
    /* every other call refuses an uninitialised controller */
    {
        sc_ctrl_out out;
        assert_int_equal(sc_ctrl_step(&c, &out), SC_ERR_BAD_PARAM);
        assert_int_equal(out.n_frames, 0u);
        assert_false(sc_ctrl_ready(&c));
    }
    h_load_tool("sim/tools/fork2.tool", &tool);
    tool.n_vertices = 0u;
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_ERR_BAD_CONFIG);
    assert_string_equal(sc_ctrl_init_error(&c), "vertices.count");
    h_load_tool("sim/tools/fork2.tool", &tool);
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_OK);
    assert_null(sc_ctrl_init_error(&c));
}

/* The force gain at init, from first principles (docs/controller.md, 4.7):
 * scheduled, it is the bandwidth over the expected stiffness, capped where
 * the tool-inertia loop through the force low-pass (coefficient a) keeps
 * half its Jury margin, k_f m / T <= (2 - a) / (4 a); the fixed gain's
 * k_f m / T < 0.5 check applies only when no bandwidth is set, so a heavy
 * tool is not refused for a key the scheduled loop does not use; a
 * massless tool has no inertia loop and no cap. */
static void test_force_gain_limits(void **state)
{
    sc_ctrl_tool tool;
    sc_ctrl_params p;
    sc_arm arm;
    static sc_ctrl c;
    double T, wt, a, cap, bw;
    unsigned k;
    (void)state;
    sc_arm_ur5e(&arm);
    h_load_tool("sim/tools/fork2.tool", &tool);
    h_params(&p);
    T = (double)p.period_us * 1e-6;
    wt = 2.0 * (double)SC_PI * (double)p.force_filter_hz * T;
    a = wt / (1.0 + wt);
    /* a 20 kg tool with the default (fixed) key, which its loop would not
     * survive (k_f m / T >= 0.5), is accepted with scheduling... */
    tool.mass_kg = (sc_real)20;
    p.contact_stiffness_n_m = (sc_real)1e3;
    assert_true((double)p.force_gain_mps_per_n * 20.0 / T >= 0.5);
    assert_true(p.force_bandwidth_radps > 0);
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_OK);
    cap = (2.0 - a) / (4.0 * a) * T / 20.0;
    bw = fmin((double)p.force_bandwidth_radps, (double)sc_ctrl_force_bandwidth_max(&p));
    /* ...and its gain is the cap, not 30 / 1e3 */
    assert_true(bw / 1e3 > cap);
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        const double g = (double)sc_ctrl_diagnostics(&c)->force_gain_mps_per_n[k];
        assert_true(fabs(g - cap) <= 1e-5 * cap);
        assert_true(fabs((double)sc_ctrl_diagnostics(&c)->stiffness_n_m[k] - 1e3) < 1e-3);
    }
    /* on steel the gain is bandwidth / stiffness, under the cap */
    p.contact_stiffness_n_m = (sc_real)2e6;
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_OK);
    assert_true(fabs((double)sc_ctrl_diagnostics(&c)->force_gain_mps_per_n[0] - bw / 2e6) <= 1e-5 * bw / 2e6);
    /* the fixed gain is checked when it is the one used */
    p.force_bandwidth_radps = (sc_real)0;
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_ERR_BAD_CONFIG);
    assert_string_equal(sc_ctrl_init_error(&c), "force_gain_mps_per_n");
    tool.mass_kg = (sc_real)0.5;
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_OK);
    assert_true(fabs((double)sc_ctrl_diagnostics(&c)->force_gain_mps_per_n[0] - (double)p.force_gain_mps_per_n) <
                1e-12);
    /* a massless tool: no cap, the gain is bandwidth / stiffness even on
     * the softest stiffness */
    h_params(&p);
    tool.mass_kg = (sc_real)0;
    p.contact_stiffness_n_m = p.stiffness_min_n_m;
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_OK);
    assert_true(fabs((double)sc_ctrl_diagnostics(&c)->force_gain_mps_per_n[0] - bw / (double)p.stiffness_min_n_m) <=
                1e-5 * bw / (double)p.stiffness_min_n_m);
}

/* ---- idle, reports --------------------------------------------------------- */

static void test_idle_reports(void **state)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    unsigned i;
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    h_cycle(&H);
    assert_int_equal(H.n_status, 0u); /* the first step's snapshot is in the pipeline */
    assert_int_equal(H.n_model, 0u);  /* snapshot on cycle 4, sent on cycle 10 */
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_STOP);
    h_cycle(&H);
    h_cycle(&H); /* cycle 3 */
    assert_int_equal(H.n_status, 1u);
    assert_int_equal(H.status.state, SC_CTRL_STATE_IDLE);
    assert_int_equal(H.status.cycle, 1u);
    for (i = 0; i < 6u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_model, 0u);
    assert_int_equal(H.n_status, 1u);
    h_cycle(&H); /* cycle 10 */
    assert_int_equal(H.n_model, 1u);
    assert_int_equal(H.n_status, 1u);
    for (i = 0; i < 2u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_status, 1u); /* cycle 11's snapshot is in the pipeline */
    h_cycle(&H);                      /* cycle 13 */
    assert_int_equal(H.n_status, 2u);
    assert_int_equal(H.status.cycle, 11u); /* the snapshot's cycle */
    for (i = 0; i < 21u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_status, 4u); /* every 10 cycles: 3, 13, 23, 33 */
    assert_int_equal(H.n_model, 3u);  /* 10, 20, 30 */
    assert_int_equal(H.status.cycle, 31u);
    assert_int_equal(H.n_cmd, 34u); /* JOINT_CMD every cycle */
    assert_false(H.violation);
    /* a state change (cycle 35, phase 4, the CTRL_MODEL of cycle 34 in
     * flight): the stop at once, its CTRL_STATUS snapshot and stage 0 on that
     * cycle, sent two cycles later */
    h_send_cmd(&H, SC_TASK_COMMAND_ABORT);
    h_cycle(&H);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_STOP);
    assert_int_equal(H.n_status, 4u);
    h_cycle(&H);
    assert_int_equal(H.n_status, 4u);
    h_cycle(&H); /* cycle 37 */
    assert_int_equal(H.n_status, 5u);
    assert_int_equal(H.status.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(H.status.fault, SC_CTRL_FAULT_ABORTED);
    assert_int_equal(H.status.cycle, 35u);
    /* no step runs two report stages: CTRL_MODEL waited on cycles 35..37 and
     * goes out on cycle 43 instead of 40 (nothing lost) */
    for (i = 0; i < 5u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_model, 3u); /* cycle 42 */
    h_cycle(&H);                     /* cycle 43 */
    assert_int_equal(H.n_model, 4u);
    assert_int_equal(H.n_status, 5u); /* cycle 41's periodic status made way (the event's stands for it) */
    for (i = 0; i < 10u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_status, 6u); /* cycle 53: the periodic status as ever */
    assert_int_equal(H.status.cycle, 51u);
    assert_int_equal(H.n_model, 5u); /* cycle 50: back on its phases */
    assert_false(H.violation);
}

/* A change while a CTRL_STATUS is in flight restarts the pipeline with the
 * newer snapshot: the change is reported, and the counters stay consecutive. */
static void test_event_in_flight(void **state)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    unsigned i;
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    for (i = 0; i < 12u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_status, 1u); /* cycle 11's snapshot awaits its seal */
    h_send_cmd(&H, SC_TASK_COMMAND_ABORT);
    h_cycle(&H); /* cycle 13: the older frame is dropped */
    assert_int_equal(H.n_status, 1u);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_STOP);
    h_cycle(&H);
    assert_int_equal(H.n_status, 1u);
    h_cycle(&H);
    assert_int_equal(H.n_status, 2u); /* cycle 15 */
    assert_int_equal(H.status.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(H.status.fault, SC_CTRL_FAULT_ABORTED);
    assert_int_equal(H.status.cycle, 13u);
    for (i = 0; i < 8u; ++i) {
        h_cycle(&H);
    }
    /* cycle 23: CTRL_MODEL waited for the status (snapshot on 16 instead of
     * 14, sent on 22) and took p 0, so cycle 21's periodic status made way */
    assert_int_equal(H.n_model, 2u);
    assert_int_equal(H.n_status, 2u);
    for (i = 0; i < 10u; ++i) {
        h_cycle(&H);
    }
    assert_int_equal(H.n_status, 3u); /* cycle 33 */
    assert_int_equal(H.status.cycle, 31u);
    assert_false(H.violation);
}

static void test_ready_lockstep(void **state)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    assert_false(sc_ctrl_ready(&H.ctrl));
    h_cycle(&H);
    /* feed one step's frames by hand: ready only with both of the same step */
    {
        sc_proto_joint_state js;
        sc_proto_ft_sensor ft;
        sc_can_frame f;
        memset(&js, 0, sizeof js);
        memset(&ft, 0, sizeof ft);
        js.step = 7u;
        ft.step = 6u;
        assert_int_equal(sc_proto_encode_joint_state(&js, sc_e2e_tx_next(&H.tx_js), &f), SC_OK);
        assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_OK);
        assert_false(sc_ctrl_ready(&H.ctrl));
        assert_int_equal(sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&H.tx_ft), &f), SC_OK);
        assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_OK);
        assert_false(sc_ctrl_ready(&H.ctrl)); /* step 6 != 7 */
        ft.step = 7u;
        assert_int_equal(sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&H.tx_ft), &f), SC_OK);
        assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_OK);
        assert_true(sc_ctrl_ready(&H.ctrl));
    }
}

/* ---- one contact ------------------------------------------------------------ */

static void test_plate_tare_approach_force(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    unsigned n;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    n = h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_ARMED);
    assert_true(n >= p.tare_cycles);
    d = sc_ctrl_diagnostics(&H.ctrl);
    assert_true(d->tared);
    /* bias and gravity removed: nothing touches, the wrench is ~0 */
    {
        unsigned i;
        for (i = 0; i < 6u; ++i) {
            assert_true(fabs((double)d->wrench_env_base[i]) < 1e-3);
        }
    }
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_VELOCITY);
    n = h_run(&H, 2000u, SC_CTRL_STATE_CONTACT);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    /* 4 mm at 10 mm/s, plus the force threshold */
    assert_true(n > 350u && n < 600u);
    assert_true((double)d->travel_m > 0.0035 && (double)d->travel_m < 0.0045);
    h_run(&H, 1500u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_int_equal(d->model, 1u);
    assert_true(fabs((double)d->force_n[0] - 5.0) < 0.05);
    assert_true(fabs(H.lambda_true[0] - 5.0) < 0.05);
    assert_true(fabs((double)H.status.force_n[0] - 5.0) < 0.05);
    assert_int_equal(H.status.model, 1u);
    assert_int_equal(H.status.contacts, 1u);
    /* a new set-point */
    h_send_force(&H, 12.0, 0.0, 0.0);
    h_run(&H, 1500u, -1);
    assert_true(fabs(H.lambda_true[0] - 12.0) < 0.1);
    assert_false(H.violation);
}

static void test_plate_local_motion(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    double x0[3], x1[3], n[3];
    double v[6] = {0, 0, 0, 0.01, 0, 0};
    unsigned i;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    scene_engage(&H);
    h_run(&H, 500u, -1);
    /* local set-point: slide along the contact frame's x at 10 mm/s, hold the
     * orientation (wx, wy, wz = 0), vy = 0 */
    v[3] = 0.01;
    h_send_motion(&H, SC_MOTION_MODE_LOCAL, 0u, (uint8_t)(SC_SP_WX | SC_SP_WY | SC_SP_WZ | SC_SP_VX | SC_SP_VY), v);
    h_run(&H, 50u, -1);
    h_vertex(&H, 0u, x0);
    h_run(&H, 1000u, -1);
    h_vertex(&H, 0u, x1);
    d = sc_ctrl_diagnostics(&H.ctrl);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    for (i = 0; i < 3u; ++i) {
        n[i] = x1[i] - x0[i];
    }
    /* 10 mm in 1 s along the flange x projected on the plate (base +y here) */
    assert_true(fabs(n[1] - 0.01) < 5e-4);
    assert_true(fabs(n[0]) < 5e-4);
    assert_true(fabs(n[2]) < 2e-4);
    assert_true(fabs(H.lambda_true[0] - 5.0) < 0.3);
    assert_int_equal(d->basis_n, 5u);
    assert_false(H.violation);
}

static void test_plate_normal_tracking(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    const double tilted[3] = {sin(0.12), 0.0, cos(0.12)};
    double e[3], err0, err1;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    /* the script's normal is 0.12 rad off the truth */
    h_send_normal(&H, 0u, 0u, tilted);
    scene_engage(&H);
    d = sc_ctrl_diagnostics(&H.ctrl);
    diag_vec3(d->normal_base[0], e);
    err0 = acos(fmin(1.0, e[2]));
    h_run(&H, 2500u, -1);
    diag_vec3(d->normal_base[0], e);
    err1 = acos(fmin(1.0, e[2]));
    assert_true(err0 > 0.08);
    assert_true(err1 < 0.01);
    assert_true(fabs(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] - 1.0) < TIGHT);
    assert_true(fabs(H.lambda_true[0] - 5.0) < 0.1);
    assert_int_equal(H.model.normal_base[0][2] > (sc_real)0.99, 1);
    assert_false(H.violation);
}

static void test_plate_velocity_tracking(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    const double tilted[3] = {0.0, sin(0.1), cos(0.1)};
    /* slide along the contact frame's x (the flange x projected: base +y) */
    double v[6] = {0, 0, 0, 0.02, 0, 0}, e[3];
    (void)state;
    h_params(&p);
    p.normal_gain_force_per_s = (sc_real)0; /* velocity-based only */
    scene_plate(&H, &p, 5.0);
    h_send_normal(&H, 0u, 0u, tilted);
    scene_engage(&H);
    d = sc_ctrl_diagnostics(&H.ctrl);
    h_run(&H, 300u, -1);
    diag_vec3(d->normal_base[0], e);
    assert_true(fabs(e[1] - sin(0.1)) < 1e-3); /* nothing to learn while still */
    h_send_motion(&H, SC_MOTION_MODE_LOCAL, 0u, (uint8_t)(SC_SP_WX | SC_SP_WY | SC_SP_WZ | SC_SP_VX | SC_SP_VY), v);
    h_run(&H, 1500u, -1);
    diag_vec3(d->normal_base[0], e);
    /* the true plate is tangent to the sliding velocity: the tilt is gone */
    assert_true(fabs(e[1]) < 0.01);
    assert_true(fabs(e[0]) < 1e-3);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_true(fabs(H.lambda_true[0] - 5.0) < 0.5);
    assert_false(H.violation);
}

/* ---- two contacts ------------------------------------------------------------ */

static void check_compatible(const harness *h, unsigned n_slots)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&h->ctrl);
    double tm[6], tc[6];
    unsigned k;
    diag_twist(d->twist_motion_base, tm);
    diag_twist(d->twist_cmd_base, tc);
    for (k = 0; k < n_slots; ++k) {
        double p[3], e[3], expect;
        /* the slot's gain this cycle: force_bandwidth_radps over its stiffness estimate */
        const double kf = (double)d->force_gain_mps_per_n[k];
        const double lim = (double)h->params.force_speed_max_mps;
        diag_vec3(d->contact_base[k], p);
        diag_vec3(d->normal_base[k], e);
        /* motion part: in the tangent plane */
        assert_true(fabs(h_normal_speed(tm, p, e)) < TIGHT);
        /* full twist: contact k moves along its normal by the force loop alone */
        expect = kf * ((double)d->force_n[k] - (double)d->force_setpoint_n[k]);
        expect = fmax(-lim, fmin(lim, expect));
        assert_true(fabs(h_normal_speed(tc, p, e) - expect) < TIGHT);
    }
}

static void test_vgroove_two_point_force(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    (void)state;
    h_params(&p);
    scene_vgroove(&H, &p, 8.0);
    scene_engage(&H);
    h_run(&H, 2000u, -1);
    d = sc_ctrl_diagnostics(&H.ctrl);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_int_equal(d->model, 2u);
    assert_int_equal(d->basis_n, 4u);
    assert_true(fabs(H.lambda_true[0] - 8.0) < 0.1);
    assert_true(fabs(H.lambda_true[1] - 8.0) < 0.1);
    assert_true(fabs((double)d->force_n[0] - 8.0) < 0.1);
    /* the normals were sent exact; while both loops press in, each vertex
     * also moves along the other flank's normal (tangent to its own), and
     * the lagging force-rate correction of the velocity-based tracking
     * tilts them: 13.6 mrad measured at force_bandwidth_radps = 30 (3 mrad
     * at 25, 0 with the velocity-based update off); sliding along the seam
     * takes it out again (docs/controller.md, section 8) */
    assert_true(fabs((double)d->sigma_rad - 1.5707963) < 0.02);
    assert_true(fabs((double)H.model.sigma_rad - 1.5707963) < 0.02);
    /* the stiffness estimate found the plant's */
    assert_true(fabs((double)d->stiffness_n_m[0] - SCENE_STIFFNESS) < 0.05 * SCENE_STIFFNESS);
    assert_true((double)d->residual_n < 0.05);
    /* unequal set-points */
    h_send_force(&H, 4.0, 10.0, 0.0);
    h_run(&H, 2000u, -1);
    assert_true(fabs(H.lambda_true[0] - 4.0) < 0.1);
    assert_true(fabs(H.lambda_true[1] - 10.0) < 0.1);
    check_compatible(&H, 2u);
    assert_false(H.violation);
}

static void test_vgroove_slide(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    double t0[3], t1[3], v[6] = {0, 0, 0, 0.01, 0, 0};
    unsigned i;
    (void)state;
    h_params(&p);
    scene_vgroove(&H, &p, 8.0);
    scene_engage(&H);
    h_run(&H, 1000u, -1);
    /* basis rates: Slide = 10 mm/s, Roll = Pitch = Yaw = 0 */
    h_send_motion(&H, SC_MOTION_MODE_BASIS_RATES, 0u, 0x0Fu, v);
    h_run(&H, 100u, -1);
    h_tool_point(&H, t0);
    for (i = 0; i < 10u; ++i) {
        h_run(&H, 100u, -1);
        check_compatible(&H, 2u);
    }
    h_tool_point(&H, t1);
    d = sc_ctrl_diagnostics(&H.ctrl);
    /* along the seam (base x), 10 mm in 1 s, nothing across */
    assert_true(fabs(fabs(t1[0] - t0[0]) - 0.01) < 3e-4);
    assert_true(fabs(t1[1] - t0[1]) < 2e-4);
    assert_true(fabs(t1[2] - t0[2]) < 2e-4);
    assert_true(fabs((double)d->rate[SC_SLIDE] - 0.01) < 1e-5);
    assert_true(fabs((double)H.model.rate[SC_SLIDE] - 0.01) < 2e-4);
    assert_true(fabs(H.lambda_true[0] - 8.0) < 0.3);
    assert_true(fabs(H.lambda_true[1] - 8.0) < 0.3);
    assert_false(H.violation);
}

static void test_vgroove_distance_target(void **state)
{
    sc_ctrl_params p;
    double t0[3], t1[3];
    /* d1, tool height, p2x: don't care; position along the seam: +15 mm */
    double v[6] = {0, 0, 0, 0.015, 0, 0};
    (void)state;
    h_params(&p);
    scene_vgroove(&H, &p, 8.0);
    scene_engage(&H);
    h_run(&H, 500u, -1);
    h_tool_point(&H, t0);
    h_send_motion(&H, SC_MOTION_MODE_DISTANCES, 0u, 1u << SC_DIST_ALONG, v);
    h_run(&H, 4000u, -1);
    h_tool_point(&H, t1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    /* moved 15 mm along the seam (X1 = -axis; |dx| is the check) and stayed */
    assert_true(fabs(fabs(t1[0] - t0[0]) - 0.015) < 5e-4);
    assert_true(fabs(t1[1] - t0[1]) < 3e-4);
    assert_true(fabs(H.lambda_true[0] - 8.0) < 0.2);
    assert_false(H.violation);
}

static void test_vgroove_stalled_approach(void **state)
{
    sc_ctrl_params p;
    const double s2 = sqrt(0.5);
    const double along_n0[3] = {0.0, s2, -s2}; /* into flank 0, parallel to flank 1 */
    (void)state;
    h_params(&p);
    scene_vgroove(&H, &p, 8.0);
    h_send_config(&H, 2u, 0x03u, 0u, along_n0, 0.01, 0.05, 40.0, 0.05, 0u);
    /* the approach alone never reaches flank 1; once v0 is made, nothing of
     * it is left in that contact's twist space: v1 is pushed along -n1 */
    scene_engage(&H);
    h_run(&H, 1500u, -1);
    assert_true(fabs(H.lambda_true[0] - 8.0) < 0.15);
    assert_true(fabs(H.lambda_true[1] - 8.0) < 0.15);
    assert_false(H.violation);
}

/* ---- three contacts ------------------------------------------------------------ */

static void test_pit_three_point(void **state)
{
    sc_ctrl_params p;
    const sc_ctrl_diag *d;
    (void)state;
    h_params(&p);
    scene_pit(&H, &p, 6.0);
    scene_engage(&H);
    h_run(&H, 2500u, -1);
    d = sc_ctrl_diagnostics(&H.ctrl);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_int_equal(d->model, 3u);
    assert_int_equal(d->basis_n, 3u);
    assert_true(fabs(H.lambda_true[0] - 6.0) < 0.15);
    assert_true(fabs(H.lambda_true[1] - 6.0) < 0.15);
    assert_true(fabs(H.lambda_true[2] - 6.0) < 0.15);
    check_compatible(&H, 3u);
    /* Rot_i: turn about the axis through contact i at 0.05 rad/s */
    {
        double v[6] = {0, 0, 0.05, 0, 0, 0};
        h_send_motion(&H, SC_MOTION_MODE_BASIS_RATES, 0u, 0x07u, v);
        h_run(&H, 500u, -1);
        check_compatible(&H, 3u);
        assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
        assert_true(fabs(H.lambda_true[0] - 6.0) < 0.5);
    }
    assert_false(H.violation);
}

/* ---- retract ------------------------------------------------------------------ */

static void test_stop_retracts_then_idle(void **state)
{
    sc_ctrl_params p;
    double t0[3], t1[3];
    unsigned n;
    (void)state;
    h_params(&p);
    scene_vgroove(&H, &p, 8.0);
    scene_engage(&H);
    h_run(&H, 500u, -1);
    h_tool_point(&H, t0);
    h_send_cmd(&H, SC_TASK_COMMAND_STOP);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_RETRACT);
    n = h_run(&H, 5000u, SC_CTRL_STATE_IDLE);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    h_tool_point(&H, t1);
    /* straight up (the mean outward normal of the groove) by retract_distance_m at retract_speed_mps */
    assert_true(fabs(t1[2] - t0[2] - (double)p.retract_distance_m) < 1e-3);
    assert_true(fabs(t1[1] - t0[1]) < 1e-3);
    assert_true(n > 1500u && n < 2500u);
    assert_true(H.lambda_true[0] == 0.0 && H.lambda_true[1] == 0.0);
    h_cycle(&H);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_STOP);
    assert_false(H.violation);
}

static void test_command_table(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    /* START before ARM: invalid in IDLE */
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_FAULT);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_COMMAND);
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    /* ARM + START together: START waits for the tare */
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_run(&H, 5u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    h_run(&H, 100u, SC_CTRL_STATE_APPROACH);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    /* a new task while moving is refused (the running one keeps its validated copy) */
    {
        const double up[3] = {0, 0, 1};
        sc_can_frame f;
        sc_proto_task_config tc;
        memset(&tc, 0, sizeof tc);
        tc.model = 1u;
        tc.vertices = 1u;
        tc.approach_speed_mps = (sc_real)0.02;
        tc.approach_dir_base[2] = (sc_real)-1;
        tc.travel_max_m = (sc_real)0.05;
        tc.force_max_n = (sc_real)40;
        tc.speed_max_mps = (sc_real)0.05;
        assert_int_equal(sc_proto_encode_task_config(&tc, sc_e2e_tx_next(&H.tx_task[1]), &f), SC_OK);
        h_sign(&H, &f);
        assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_BAD_CONFIG);
        h_send_normal(&H, 0u, 0u, up);
        h_cycle(&H);
        assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    }
    /* STOP in APPROACH retracts */
    h_send_cmd(&H, SC_TASK_COMMAND_STOP);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_RETRACT);
    h_run(&H, 5000u, SC_CTRL_STATE_IDLE);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    /* ARM with an invalid task (vertex mask and model disagree): CONFIG */
    {
        const double dn[3] = {0, 0, -1};
        h_send_config(&H, 2u, 0x01u, 0u, dn, 0.01, 0.05, 40.0, 0.05, 0u);
        h_send_cmd(&H, SC_TASK_COMMAND_ARM);
        h_cycle(&H);
        assert_int_equal(h_fault(&H), SC_CTRL_FAULT_CONFIG);
    }
    assert_false(H.violation);
}

static void test_free_motion(void **state)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    const double none[3] = {0, 0, 0};
    double t0[3], t1[3], v[6] = {0, 0, 0, 0, 0, 0.01};
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    h_send_config(&H, 0u, 0u, 0u, none, 0.0, 0.05, 40.0, 0.05, 0u);
    h_send_motion(&H, SC_MOTION_MODE_BASIS_RATES, 0u, 0x3Fu, v);
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    h_tool_point(&H, t0);
    h_run(&H, 500u, -1);
    h_tool_point(&H, t1);
    assert_true(fabs(t1[2] - t0[2] - 0.005) < 1e-4);
    assert_true(fabs(t1[0] - t0[0]) < 1e-5);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->basis_n, 6u);
    /* STOP without contact or approach direction: straight to IDLE */
    h_send_cmd(&H, SC_TASK_COMMAND_STOP);
    h_run(&H, 3u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    assert_false(H.violation);
}

static void test_stop_frame(void **state)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    sc_can_frame f;
    sc_proto_joint_cmd cmd;
    uint8_t ctr;
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    h_run(&H, 3u, -1);
    assert_int_equal(sc_ctrl_stop_frame(&H.ctrl, &f), SC_OK);
    assert_int_equal(sc_proto_decode_joint_cmd(&f, &cmd, &ctr), SC_OK);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    assert_int_equal(ctr, 3u); /* continues the JOINT_CMD counter */
    assert_int_equal(cmd.step, 2u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_default_valid),
        cmocka_unit_test(test_params_refused_by_name),
        cmocka_unit_test(test_init_refuses_bad_tool),
        cmocka_unit_test(test_force_gain_limits),
        cmocka_unit_test(test_idle_reports),
        cmocka_unit_test(test_event_in_flight),
        cmocka_unit_test(test_ready_lockstep),
        cmocka_unit_test(test_plate_tare_approach_force),
        cmocka_unit_test(test_plate_local_motion),
        cmocka_unit_test(test_plate_normal_tracking),
        cmocka_unit_test(test_plate_velocity_tracking),
        cmocka_unit_test(test_vgroove_two_point_force),
        cmocka_unit_test(test_vgroove_slide),
        cmocka_unit_test(test_vgroove_distance_target),
        cmocka_unit_test(test_vgroove_stalled_approach),
        cmocka_unit_test(test_pit_three_point),
        cmocka_unit_test(test_stop_retracts_then_idle),
        cmocka_unit_test(test_command_table),
        cmocka_unit_test(test_free_motion),
        cmocka_unit_test(test_stop_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
