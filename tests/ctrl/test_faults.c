/*
 * Every fault path of the controller, through the wire: each ends with zero
 * joint velocity and mode STOP within two cycles of the condition (stale
 * data: of the cycle the tolerance runs out), the DBC's reason in
 * CTRL_STATUS.fault, latched until RESET, and RESET returns to IDLE. The
 * harness checks every command of every cycle against the limits.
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

static harness H;

/* Run until mode STOP; returns the number of cycles it took (at most `max`). */
static unsigned cycles_to_stop(harness *h, unsigned max)
{
    unsigned n;
    for (n = 1; n <= max; ++n) {
        h_cycle(h);
        if (h->cmd.mode == SC_JOINT_MODE_STOP) {
            return n;
        }
    }
    return max + 1u;
}

/* After the injection: stop within `within` cycles, the right reason on the
 * wire, latched, cleared by RESET only. `undo` removes the cause. */
static void expect_safe_stop(harness *h, unsigned within, int fault, void (*undo)(harness *))
{
    unsigned n = cycles_to_stop(h, within + 50u), i;
    if (n > within || h_fault(h) != fault) {
        print_error("stopped after %u cycles (allowed %u), fault %s, expected %s (%s)\n", n, within,
                    sc_ctrl_fault_name((unsigned)h_fault(h)), sc_ctrl_fault_name((unsigned)fault),
                    sc_status_name(sc_ctrl_diagnostics(&h->ctrl)->fault_status));
    }
    assert_true(n <= within);
    assert_int_equal(h_state(h), SC_CTRL_STATE_FAULT);
    assert_int_equal(h_fault(h), fault);
    /* on the wire, SC_CTRL_EVENT_REPORT_CYCLES later (the stop: at once) */
    for (i = 0; i < SC_CTRL_EVENT_REPORT_CYCLES; ++i) {
        h_cycle(h);
        assert_int_equal(h->cmd.mode, SC_JOINT_MODE_STOP);
    }
    assert_int_equal(h->status.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(h->status.fault, fault);
    for (i = 0; i < 6u; ++i) {
        assert_true(h->cmd.qd_radps[i] == (sc_real)0);
    }
    if (undo != NULL) {
        undo(h);
    }
    /* latched */
    for (i = 0; i < 50u; ++i) {
        h_cycle(h);
        assert_int_equal(h->cmd.mode, SC_JOINT_MODE_STOP);
    }
    assert_int_equal(h_state(h), SC_CTRL_STATE_FAULT);
    assert_int_equal(h->status.fault, fault);
    /* START, ARM, STOP do not clear it */
    h_send_cmd(h, SC_TASK_COMMAND_START);
    h_send_cmd(h, SC_TASK_COMMAND_STOP);
    h_cycle(h);
    assert_int_equal(h_state(h), SC_CTRL_STATE_FAULT);
    if (fault == SC_CTRL_FAULT_CRC || fault == SC_CTRL_FAULT_COUNTER) {
        /* while the reject window is full RESET is refused; it empties */
        h_send_cmd(h, SC_TASK_COMMAND_RESET);
        h_cycle(h);
        if (h_state(h) == SC_CTRL_STATE_FAULT) {
            assert_int_equal(sc_ctrl_diagnostics(&h->ctrl)->reset_refused, fault);
            h_run(h, h->params.reject_window_cycles, -1);
        } else {
            h_send_cmd(h, SC_TASK_COMMAND_ABORT); /* back into FAULT for the RESET below */
            h_cycle(h);
        }
    }
    h_send_cmd(h, SC_TASK_COMMAND_RESET);
    h_cycle(h);
    assert_int_equal(h_state(h), SC_CTRL_STATE_IDLE);
    assert_int_equal(h_fault(h), SC_CTRL_FAULT_NONE);
    for (i = 0; i < SC_CTRL_EVENT_REPORT_CYCLES; ++i) {
        h_cycle(h);
    }
    assert_int_equal(h->status.state, SC_CTRL_STATE_IDLE);
    assert_int_equal(h->status.fault, SC_CTRL_FAULT_NONE);
    h_run(h, 20u, -1);
    assert_int_equal(h_state(h), SC_CTRL_STATE_IDLE);
    assert_false(h->violation);
}

static void engage_plate(void)
{
    sc_ctrl_params p;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    scene_engage(&H);
    h_run(&H, 300u, -1);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_VELOCITY);
}

static void undo_drop(harness *h)
{
    h->drop_js = 0;
    h->drop_ft = 0;
}

static void test_stale_state(void **state)
{
    (void)state;
    engage_plate();
    H.drop_js = 1;
    /* tolerated for stale_cycles, then the stop */
    expect_safe_stop(&H, H.params.stale_cycles + 2u, SC_CTRL_FAULT_STATE_STALE, undo_drop);
}

static void test_stale_ft(void **state)
{
    (void)state;
    engage_plate();
    H.drop_ft = 1;
    expect_safe_stop(&H, H.params.stale_cycles + 2u, SC_CTRL_FAULT_FT_STALE, undo_drop);
}

static void test_stale_in_idle_after_data(void **state)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    h_run(&H, 10u, -1);
    H.drop_ft = 1;
    /* already at STOP: the fault itself must come after stale_cycles */
    assert_int_equal(h_run(&H, H.params.stale_cycles + 2u, SC_CTRL_STATE_FAULT), H.params.stale_cycles + 1u);
    expect_safe_stop(&H, 1u, SC_CTRL_FAULT_FT_STALE, undo_drop);
}

/* One frame corrupted by noise: refused and counted (its CRC, then the
 * skipped counter of the next joint state), the task goes on. */
static void test_crc_error_tolerated(void **state)
{
    (void)state;
    engage_plate();
    H.corrupt_js_once = 1;
    h_run(&H, 30u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_VELOCITY);
    assert_int_equal(H.status.rx_errors, 2u);
    assert_int_equal(H.status.rejects, 2u);
    assert_int_equal(H.status.reject_window, 2u);
    assert_int_equal(H.status.reject_id, SC_PROTO_JOINT_STATE_ID);
    assert_int_equal(H.status.reject_reason, SC_REJECT_COUNTER);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->crc_errors, 1u);
    assert_false(H.violation);
}

/* A sustained burst of corrupted frames latches CRC on the k-th reject,
 * in that very cycle. */
static void test_crc_burst(void **state)
{
    unsigned i;
    (void)state;
    engage_plate();
    for (i = 0; i + 1u < H.params.reject_window_max; ++i) {
        H.corrupt_js_once = 1;
        h_cycle(&H);
        assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    }
    H.corrupt_js_once = 1;
    h_cycle(&H);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_STOP);
    h_run(&H, SC_CTRL_EVENT_REPORT_CYCLES, -1);
    assert_int_equal(H.status.fault, SC_CTRL_FAULT_CRC);
    assert_int_equal(H.status.reject_reason, SC_REJECT_CRC);
    /* the window is still full: RESET is refused, and says why */
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_run(&H, 2u * SC_CTRL_REPORT_CYCLES + SC_CTRL_EVENT_REPORT_CYCLES, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_FAULT);
    assert_int_equal(H.status.reset_refused, SC_CTRL_FAULT_CRC);
    /* once the rejects have left the window, RESET clears it; the counters stay */
    h_run(&H, H.params.reject_window_cycles, -1);
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_run(&H, 2u * SC_CTRL_REPORT_CYCLES + SC_CTRL_EVENT_REPORT_CYCLES, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    assert_int_equal(H.status.reset_refused, SC_CTRL_FAULT_NONE);
    assert_int_equal(H.status.rejects, H.params.reject_window_max + 1u); /* + the skip after the burst */
    assert_int_equal(H.status.reject_window, 0u);
    /* CLEAR_DIAG clears them */
    h_send_cmd(&H, SC_TASK_COMMAND_CLEAR_DIAG);
    h_run(&H, 2u * SC_CTRL_REPORT_CYCLES + SC_CTRL_EVENT_REPORT_CYCLES, -1);
    assert_int_equal(H.status.rejects, 0u);
    assert_int_equal(H.status.rx_errors, 0u);
    assert_int_equal(H.status.reject_reason, SC_REJECT_NONE);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
}

/* Rejects spread wider than the window never latch. */
static void test_window_slides(void **state)
{
    unsigned i;
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    p.reject_window_cycles = 50u;
    p.reject_window_max = 3u;
    scene_plate(&H, &p, 5.0);
    scene_engage(&H);
    for (i = 0; i < 6u; ++i) { /* 2 rejects every 60 cycles: at most 2 in any 50 */
        H.corrupt_js_once = 1;
        h_run(&H, 60u, -1);
        assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    }
    assert_true(sc_ctrl_diagnostics(&H.ctrl)->rejects == 12u);
    H.corrupt_js_once = 1;
    h_cycle(&H);
    H.corrupt_js_once = 1;
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    H.corrupt_js_once = 1; /* a third CRC error within the window */
    expect_safe_stop(&H, 1u, SC_CTRL_FAULT_CRC, NULL);
}

/* k - 1 counter errors (one per cycle) are tolerated, the k-th latches COUNTER. */
static void counter_errors_latch(int *inject)
{
    unsigned i;
    engage_plate();
    for (i = 0; i + 1u < H.params.reject_window_max; ++i) {
        *inject = 1;
        h_cycle(&H);
    }
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    *inject = 1;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_COUNTER, NULL);
}

static void test_repeated_counter(void **state)
{
    (void)state;
    counter_errors_latch(&H.repeat_js_once);
}

static void test_skipped_counter(void **state)
{
    (void)state;
    counter_errors_latch(&H.skip_js_once);
}

static void test_counter_tolerance(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    p.reject_window_max = 2u;
    scene_plate(&H, &p, 5.0);
    scene_engage(&H);
    H.skip_js_once = 1;
    h_run(&H, 20u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT); /* one tolerated */
    H.skip_js_once = 1;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_COUNTER, NULL);
}

/* A TASK_CMD with a valid CRC (to be: authenticated) and a command beyond
 * the DBC's range is an invalid command: COMMAND at once, not a reject. */
static void test_bad_task_field(void **state)
{
    sc_can_frame f;
    sc_proto_task_cmd c;
    (void)state;
    engage_plate();
    memset(&c, 0, sizeof c);
    assert_int_equal(sc_proto_encode_task_cmd(&c, sc_e2e_tx_next(&H.tx_task[0]), &f), SC_OK);
    f.data[0] = 9u; /* command 9, signed by the operator (an authentic, invalid command) */
    h_sign(&H, &f);
    h_send_raw(&H, &f);
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_COMMAND, NULL);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->rejects, 0u);
}

static void lower_plane(harness *h)
{
    h->plane[0].point[2] -= 0.01;
}

static void test_force_limit(void **state)
{
    (void)state;
    engage_plate();
    /* the plate jumps 3 mm up: 60 N more than the 40 N limit allows */
    H.plane[0].point[2] += 0.003;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_FORCE_LIMIT, lower_plane);
}

static void undo_qd(harness *h)
{
    h->override_qd = 0;
}

static void test_speed_limit(void **state)
{
    (void)state;
    engage_plate();
    /* the arm reports joint 1 turning at 0.5 rad/s: the tool point at ~0.25 m/s */
    memset(H.qd_meas, 0, sizeof H.qd_meas);
    H.qd_meas[0] = 0.5;
    H.override_qd = 1;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_SPEED_LIMIT, undo_qd);
}

static void test_joint_speed_limit(void **state)
{
    (void)state;
    engage_plate();
    memset(H.qd_meas, 0, sizeof H.qd_meas);
    H.qd_meas[5] = 2.0; /* wrist 3 (does not move the tool point): above 1.5 x 1 rad/s */
    H.override_qd = 1;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_SPEED_LIMIT, undo_qd);
}

static double saved_q0;
static void restore_q0(harness *h)
{
    h->q[0] = saved_q0;
}

static void test_joint_limit(void **state)
{
    (void)state;
    engage_plate();
    saved_q0 = H.q[0];
    H.q[0] = (double)H.arm.q_max_rad[0] - 0.5 * (double)H.params.joint_margin_rad;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_JOINT_LIMIT, restore_q0);
}

/* Every tip of `tool_path` (n of them) on one plate: the tangent planes are
 * parallel, there is no seam, the two- or three-point model is degenerate.
 * Not a fault (issue 13 item 3): the general model of the contacts runs
 * (a twist space of 6 - n) with the reason reported, the forces are held,
 * LOCAL set-points move the tool and basis rates (of a basis that does not
 * exist) hold it still. */
static void expect_plate_fallback(const char *tool_path, unsigned n)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    const double up[3] = {0, 0, 1}, down[3] = {0, 0, -1};
    const double slide[6] = {0, 0, 0, 0.01, 0, 0};
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&H.ctrl);
    double c[3], x0[3], x1[3], fx[3], along = 0.0, across, len;
    sc_frame f;
    unsigned i, k;
    h_params(&p);
    h_load_tool(tool_path, &tool);
    h_init(&H, &tool, &p);
    h_vertex(&H, 0u, c);
    c[2] -= (double)tool.vertex_radius_m + 0.003;
    h_add_plane(&H, c, up, SCENE_STIFFNESS);
    h_send_config(&H, (uint8_t)n, (uint8_t)((1u << n) - 1u), 0u, down, 0.01, 0.05, 40.0, 0.05, 0u);
    for (k = 0; k < n; ++k) {
        h_send_normal(&H, (uint8_t)k, (uint8_t)k, up);
    }
    h_send_force(&H, 5.0, 5.0, 5.0);
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_run(&H, 3000u, SC_CTRL_STATE_CONTACT);
    h_run(&H, 500u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_int_equal(d->model_status, SC_ERR_PARALLEL_PLANES);
    assert_int_equal(d->basis_n, 6u - n);
    for (k = 0; k < n; ++k) {
        assert_true(fabs((double)d->force_n[k] - 5.0) < 0.5);
    }
    /* basis rates of the named basis: the motion part holds */
    h_send_motion(&H, SC_MOTION_MODE_BASIS_RATES, 0u, (uint8_t)((1u << (6u - n)) - 1u), slide);
    h_tool_point(&H, x0);
    h_run(&H, 500u, -1);
    h_tool_point(&H, x1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    for (i = 0; i < 3u; ++i) {
        assert_true(fabs(x1[i] - x0[i]) < 2e-4);
    }
    /* LOCAL: slot 0's contact point along its contact frame's x (the
     * flange's x on the plate) at 10 mm/s, no turn about the normal, no
     * sideways motion */
    h_send_motion(&H, SC_MOTION_MODE_LOCAL, 0u, (uint8_t)(SC_SP_WZ | SC_SP_VX | SC_SP_VY), slide);
    h_run(&H, 100u, -1);
    h_vertex(&H, 0u, x0);
    h_run(&H, 1000u, -1);
    h_vertex(&H, 0u, x1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_int_equal(d->model_status, SC_ERR_PARALLEL_PLANES);
    h_flange(&H, &f);
    len = hypot((double)f.rot[0][0], (double)f.rot[1][0]);
    fx[0] = (double)f.rot[0][0] / len;
    fx[1] = (double)f.rot[1][0] / len;
    fx[2] = 0.0;
    for (i = 0; i < 2u; ++i) {
        along += (x1[i] - x0[i]) * fx[i];
    }
    across = hypot(x1[0] - x0[0] - along * fx[0], x1[1] - x0[1] - along * fx[1]);
    assert_true(fabs(along - 0.01) < 5e-4);
    assert_true(across < 5e-4);
    assert_true(fabs(x1[2] - x0[2]) < 2e-4);
    for (k = 0; k < n; ++k) {
        assert_true(fabs((double)d->force_n[k] - 5.0) < 0.5);
    }
}

static void test_degenerate_two_point_falls_back(void **state)
{
    (void)state;
    expect_plate_fallback("sim/tools/fork2.tool", 2u);
}

static void test_degenerate_three_point_falls_back(void **state)
{
    (void)state;
    expect_plate_fallback("sim/tools/tripod3.tool", 3u);
}

static void test_normal_deviation(void **state)
{
    sc_ctrl_params p;
    const double tilted[3] = {sin(0.3), 0.0, cos(0.3)};
    (void)state;
    h_params(&p);
    p.normal_deviation_max_rad = (sc_real)0.2;
    scene_plate(&H, &p, 5.0);
    h_send_normal(&H, 0u, 0u, tilted); /* 0.3 rad off: tracking walks it further than 0.2 from its start */
    scene_engage(&H);
    expect_safe_stop(&H, 3000u, SC_CTRL_FAULT_GEOMETRY, NULL);
}

static void undo_bus(harness *h)
{
    h->bus_off = 0;
}

static void test_bus_off_port(void **state)
{
    (void)state;
    engage_plate();
    H.bus_off = 1;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_BUS_OFF, undo_bus);
}

static void test_bus_off_error_frame(void **state)
{
    sc_can_frame f;
    (void)state;
    engage_plate();
    memset(&f, 0, sizeof f);
    f.id = SC_CTRL_CAN_ERR_BUSOFF;
    f.len = 8u;
    f.flags = SC_CAN_FLAG_ERR;
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_BUS_OFF);
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_BUS_OFF, NULL);
}

static void test_abort(void **state)
{
    (void)state;
    engage_plate();
    h_send_cmd(&H, SC_TASK_COMMAND_ABORT);
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_ABORTED, NULL);
}

static void test_travel_limit(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    H.plane[0].point[2] -= 0.05; /* nothing within reach */
    {
        const double down[3] = {0, 0, -1};
        h_send_config(&H, 1u, 0x01u, 0u, down, 0.01, 0.012, 40.0, 0.05, 0u);
    }
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    /* 12 mm at 10 mm/s */
    h_run(&H, 1150u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    expect_safe_stop(&H, 100u, SC_CTRL_FAULT_TRAVEL_LIMIT, NULL);
    assert_true(fabs((double)sc_ctrl_diagnostics(&H.ctrl)->travel_m) < 1e-9); /* RESET: travel cleared */
}

static void test_contact_lost(void **state)
{
    (void)state;
    engage_plate();
    /* the plate drops 30 mm: the contact goes; the re-approach along -normal
     * gives up after reapproach_travel_m (10 mm), at the impact-bounded
     * speed of CONTACT (docs/controller.md 4.7, 4.9: the bound counts the
     * debounce and the filter there): 1251 cycles measured */
    H.plane[0].point[2] -= 0.03;
    h_run(&H, 80u, -1); /* the filtered force decays, then contact_lost_cycles */
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_true((sc_ctrl_diagnostics(&H.ctrl)->slot_flags[0] & SC_CTRL_SLOT_LOST) != 0u);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_VELOCITY);
    expect_safe_stop(&H, 1500u, SC_CTRL_FAULT_CONTACT_LOST, NULL);
}

static void test_contact_regained(void **state)
{
    const sc_ctrl_diag *d;
    (void)state;
    engage_plate();
    H.plane[0].point[2] -= 0.003;
    h_run(&H, 80u, -1); /* the filtered force decays, then contact_lost_cycles */
    d = sc_ctrl_diagnostics(&H.ctrl);
    assert_true((d->slot_flags[0] & SC_CTRL_SLOT_LOST) != 0u);
    h_run(&H, 1500u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_CONTACT);
    assert_true((d->slot_flags[0] & SC_CTRL_SLOT_MADE) != 0u);
    assert_true((d->slot_flags[0] & SC_CTRL_SLOT_LOST) == 0u);
    assert_true(fabs(H.lambda_true[0] - 5.0) < 0.1);
    assert_false(H.violation);
}

static void test_force_setpoint_beyond_limit(void **state)
{
    (void)state;
    engage_plate();
    h_send_force(&H, 45.0, 0.0, 0.0); /* force_max 40 N */
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_CONFIG, NULL);
}

static void test_contradictory_spec(void **state)
{
    const double v[6] = {0, 0, 0, 0, 0, 0.01};
    (void)state;
    engage_plate();
    /* a velocity along the contact normal is not compatible */
    h_send_motion(&H, SC_MOTION_MODE_LOCAL, 0u, SC_SP_VZ, v);
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_COMMAND, NULL);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->fault_status, SC_OK); /* RESET clears the cause too */
}

static void clear_sensor(harness *h)
{
    h->ft_status = 0u;
}

static void test_sensor_fault(void **state)
{
    (void)state;
    engage_plate();
    H.ft_status = SC_SENSOR_FAULT;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_SENSOR_FAULT, clear_sensor);
}

static void test_tracking_stuck_arm(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    p.tracking_error_max_radps = (sc_real)0.002;
    p.tracking_cycles = 20u;
    scene_plate(&H, &p, 5.0);
    H.plane[0].point[2] -= 0.01; /* a long approach */
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_run(&H, 100u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    /* the arm stops following: it reports standing still */
    memset(H.qd_meas, 0, sizeof H.qd_meas);
    H.override_qd = 1;
    assert_int_equal(h_run(&H, 19u, SC_CTRL_STATE_FAULT), 19u);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    expect_safe_stop(&H, 3u, SC_CTRL_FAULT_TRACKING, undo_qd);
}

static void clear_drive(harness *h)
{
    h->drive_extra = 0u;
}

static void test_tracking_watchdog(void **state)
{
    (void)state;
    engage_plate();
    H.drive_extra = SC_DRIVE_WATCHDOG_STOP;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_TRACKING, clear_drive);
}

static void test_bad_task_cmd(void **state)
{
    (void)state;
    engage_plate();
    h_send_cmd(&H, SC_TASK_COMMAND_RESET); /* RESET while moving is not a valid command */
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_COMMAND, NULL);
}

static double cmd_norm(const harness *h)
{
    double n = 0.0;
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        n += (double)h->cmd.qd_radps[i] * (double)h->cmd.qd_radps[i];
    }
    return sqrt(n);
}

/* A long approach with a task_timeout_ms of 200 cycles; the script's
 * heartbeat stops right after one last frame. Returns the timeout in cycles. */
static unsigned silent_approach(int retract)
{
    sc_ctrl_params p;
    h_params(&p);
    p.task_timeout_ms = 200u;
    p.task_timeout_retract = retract;
    scene_plate(&H, &p, 5.0);
    H.plane[0].point[2] -= 0.02;
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    h_send_cmd(&H, SC_TASK_COMMAND_START);
    h_run(&H, 100u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    H.heartbeat_cycles = 0u;
    h_send_cmd(&H, SC_TASK_COMMAND_NONE); /* the script's last sign of life */
    return 200u;
}

/* The script dies: full speed for half the timeout, then ramped down, then
 * TASK_TIMEOUT (hold) at the timeout, not before. */
static void test_task_timeout_hold(void **state)
{
    unsigned n, i;
    double v0, v_mid, v_end;
    (void)state;
    n = silent_approach(0);
    h_run(&H, n / 4u, -1);
    v0 = cmd_norm(&H);
    assert_true(v0 > 1e-3);
    h_run(&H, n / 2u, -1); /* 3/4 of the timeout: half way down the ramp */
    v_mid = cmd_norm(&H);
    assert_true(v_mid < 0.7 * v0 && v_mid > 0.3 * v0);
    for (i = 3u * n / 4u; i + 2u < n; ++i) {
        h_cycle(&H);
        assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    }
    v_end = cmd_norm(&H);
    assert_true(v_end < 0.1 * v0);
    expect_safe_stop(&H, 3u, SC_CTRL_FAULT_TASK_TIMEOUT, NULL);
}

/* A live heartbeat keeps the task going far beyond the timeout. */
static void test_task_heartbeat_keeps_alive(void **state)
{
    unsigned i;
    (void)state;
    (void)silent_approach(0);
    for (i = 0; i < 6u; ++i) {
        h_send_cmd(&H, SC_TASK_COMMAND_NONE);
        h_run(&H, 90u, -1);
        assert_int_equal(h_state(&H), SC_CTRL_STATE_APPROACH);
    }
    assert_true(cmd_norm(&H) > 1e-3);
}

/* With task_timeout_retract: ramp, retract, then the fault. */
static void test_task_timeout_retract(void **state)
{
    unsigned n;
    (void)state;
    n = silent_approach(1);
    assert_int_equal(h_run(&H, n + 2u, SC_CTRL_STATE_RETRACT) <= n + 2u, 1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_RETRACT);
    h_run(&H, 20u, -1);
    assert_true(cmd_norm(&H) > 1e-3); /* moving away */
    h_run(&H, 4000u, SC_CTRL_STATE_FAULT);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_TASK_TIMEOUT);
    assert_int_equal(H.cmd.mode, SC_JOINT_MODE_STOP);
    assert_false(H.violation);
}

/* IDLE, no task: joints moving while the controller commands none latch
 * TRACKING (unexpected motion); RESET waits until the arm is still. */
static void test_unexpected_motion_idle(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    h_run(&H, 20u, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    memset(H.qd_meas, 0, sizeof H.qd_meas);
    H.qd_meas[0] = 5.0 * (double)p.tare_speed_max_radps; /* slow: no speed limit */
    H.override_qd = 1;
    assert_int_equal(h_run(&H, p.tracking_cycles, SC_CTRL_STATE_FAULT), p.tracking_cycles);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    h_run(&H, 2u, SC_CTRL_STATE_FAULT);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_TRACKING);
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_run(&H, 2u * SC_CTRL_REPORT_CYCLES + SC_CTRL_EVENT_REPORT_CYCLES, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_FAULT);
    assert_int_equal(H.status.reset_refused, SC_CTRL_FAULT_TRACKING);
    expect_safe_stop(&H, 1u, SC_CTRL_FAULT_TRACKING, undo_qd);
}

/* Joint limits are watched in IDLE too, and RESET waits for the joint. */
static void test_joint_limit_idle(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    h_run(&H, 20u, -1);
    saved_q0 = H.q[0];
    H.q[0] = (double)H.arm.q_max_rad[0] - 0.5 * (double)H.params.joint_margin_rad;
    h_run(&H, 2u, SC_CTRL_STATE_FAULT);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_JOINT_LIMIT);
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_FAULT);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->reset_refused, SC_CTRL_FAULT_JOINT_LIMIT);
    expect_safe_stop(&H, 1u, SC_CTRL_FAULT_JOINT_LIMIT, restore_q0);
}

/* A joint far too fast in ARMED: SPEED_LIMIT before any motion is commanded. */
static void test_speed_limit_armed(void **state)
{
    sc_ctrl_params p;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0);
    h_send_cmd(&H, SC_TASK_COMMAND_ARM);
    h_run(&H, 100u, SC_CTRL_STATE_ARMED);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_ARMED);
    memset(H.qd_meas, 0, sizeof H.qd_meas);
    H.qd_meas[5] = 2.0 * (double)p.joint_speed_max_radps * (double)p.speed_fault_factor;
    H.override_qd = 1;
    expect_safe_stop(&H, 2u, SC_CTRL_FAULT_SPEED_LIMIT, undo_qd);
}

/* RESET while the joint states are still missing is refused and says so. */
static void test_reset_refused_stale(void **state)
{
    (void)state;
    engage_plate();
    H.drop_js = 1;
    h_run(&H, H.params.stale_cycles + 3u, SC_CTRL_STATE_FAULT);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_STATE_STALE);
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_run(&H, 2u * SC_CTRL_REPORT_CYCLES + SC_CTRL_EVENT_REPORT_CYCLES, -1);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_FAULT);
    assert_int_equal(H.status.reset_refused, SC_CTRL_FAULT_STATE_STALE);
    assert_true(H.status.stale > H.params.stale_cycles);
    undo_drop(&H);
    h_run(&H, 3u, -1);
    h_send_cmd(&H, SC_TASK_COMMAND_RESET);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    /* the evidence stays */
    assert_true(sc_ctrl_diagnostics(&H.ctrl)->stale_total > H.params.stale_cycles);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stale_state),
        cmocka_unit_test(test_stale_ft),
        cmocka_unit_test(test_stale_in_idle_after_data),
        cmocka_unit_test(test_crc_error_tolerated),
        cmocka_unit_test(test_crc_burst),
        cmocka_unit_test(test_window_slides),
        cmocka_unit_test(test_bad_task_field),
        cmocka_unit_test(test_repeated_counter),
        cmocka_unit_test(test_skipped_counter),
        cmocka_unit_test(test_counter_tolerance),
        cmocka_unit_test(test_force_limit),
        cmocka_unit_test(test_speed_limit),
        cmocka_unit_test(test_joint_speed_limit),
        cmocka_unit_test(test_joint_limit),
        cmocka_unit_test(test_degenerate_two_point_falls_back),
        cmocka_unit_test(test_degenerate_three_point_falls_back),
        cmocka_unit_test(test_normal_deviation),
        cmocka_unit_test(test_bus_off_port),
        cmocka_unit_test(test_bus_off_error_frame),
        cmocka_unit_test(test_abort),
        cmocka_unit_test(test_travel_limit),
        cmocka_unit_test(test_contact_lost),
        cmocka_unit_test(test_contact_regained),
        cmocka_unit_test(test_force_setpoint_beyond_limit),
        cmocka_unit_test(test_contradictory_spec),
        cmocka_unit_test(test_sensor_fault),
        cmocka_unit_test(test_tracking_stuck_arm),
        cmocka_unit_test(test_tracking_watchdog),
        cmocka_unit_test(test_bad_task_cmd),
        cmocka_unit_test(test_task_timeout_hold),
        cmocka_unit_test(test_task_heartbeat_keeps_alive),
        cmocka_unit_test(test_task_timeout_retract),
        cmocka_unit_test(test_unexpected_motion_idle),
        cmocka_unit_test(test_joint_limit_idle),
        cmocka_unit_test(test_speed_limit_armed),
        cmocka_unit_test(test_reset_refused_stale),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
