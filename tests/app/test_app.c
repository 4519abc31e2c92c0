/*
 * The controller process's loop (src/app/app.c) over the loopback port with
 * a fake clock: a step as soon as a JOINT_STATE/FT_SENSOR pair is in, a
 * stale step when the deadline passes without one, the execution time fed
 * back into CTRL_STATUS, bus-off from the port, the final STOP, and the
 * candump -L log.
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "app.h"
#include "harness.h"

static harness H;
static uint64_t fake_now;
static uint64_t clock_step_ns; /* added on every read: the step "takes" time */

static uint64_t fake_clock(void *ctx)
{
    (void)ctx;
    fake_now += clock_step_ns;
    return fake_now;
}

static void publish_pair(uint16_t step)
{
    sc_proto_joint_state js;
    sc_proto_ft_sensor ft;
    sc_can_frame f;
    unsigned i;
    memset(&js, 0, sizeof js);
    memset(&ft, 0, sizeof ft);
    for (i = 0; i < 6u; ++i) {
        js.q_rad[i] = (sc_real)H.q[i];
    }
    js.step = step;
    ft.step = step;
    assert_int_equal(sc_proto_encode_joint_state(&js, sc_e2e_tx_next(&H.tx_js), &f), SC_OK);
    h_send_raw(&H, &f);
    assert_int_equal(sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&H.tx_ft), &f), SC_OK);
    h_send_raw(&H, &f);
}

/* frames the controller sent: count JOINT_CMDs, remember the last one */
static unsigned drain_cmds(sc_proto_joint_cmd *last, sc_proto_ctrl_status *status)
{
    sc_can_frame f;
    unsigned n = 0;
    while (H.pa.recv(&H.pa, &f, 0u) == SC_OK) {
        sc_proto_msg m;
        assert_int_equal(sc_proto_decode(&f, &m), SC_OK);
        if (m.kind == SC_PROTO_JOINT_CMD) {
            *last = m.u.joint_cmd;
            ++n;
        } else if (m.kind == SC_PROTO_CTRL_STATUS && status != NULL) {
            *status = m.u.ctrl_status;
        }
    }
    return n;
}

static void setup(sc_app *app, FILE *log)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    fake_now = 1000000000u;
    clock_step_ns = 0u;
    sc_app_init(app, &H.ctrl, &H.pc, fake_clock, NULL, 1500u);
    app->log = log;
    app->ifname = "vcan0";
}

static void test_step_on_ready(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    (void)state;
    setup(&app, NULL);
    publish_pair(41u);
    assert_int_equal(sc_app_iterate(&app), SC_OK); /* JOINT_STATE in */
    assert_int_equal(app.steps, 0u);
    assert_int_equal(sc_app_iterate(&app), SC_OK); /* FT_SENSOR in: ready, step */
    assert_int_equal(app.steps, 1u);
    assert_int_equal(app.timeout_steps, 0u);
    assert_int_equal(drain_cmds(&cmd, NULL), 1u);
    assert_int_equal(cmd.step, 41u);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    /* nothing more: no step before the deadline */
    assert_int_equal(sc_app_iterate(&app), SC_OK);
    assert_int_equal(app.steps, 1u);
}

static void test_step_on_timeout(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_proto_ctrl_status status;
    unsigned i;
    (void)state;
    setup(&app, NULL);
    publish_pair(1u);
    (void)sc_app_iterate(&app);
    (void)sc_app_iterate(&app);
    assert_int_equal(app.steps, 1u);
    /* silence: every 1.5 ms a stale step; after stale_cycles of them the fault */
    for (i = 0; i < 22u; ++i) {
        fake_now += 1500000u;
        assert_int_equal(sc_app_iterate(&app), SC_OK);
    }
    /* the fault's CTRL_STATUS (step 7) went out on step 9; step 11's periodic
     * one made way for the CTRL_MODEL that waited for it; step 21's goes out
     * on step 23 (docs/controller.md, "Report schedule") */
    assert_int_equal(app.steps, 23u);
    assert_int_equal(app.timeout_steps, 22u);
    (void)drain_cmds(&cmd, &status);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    assert_int_equal(status.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(status.fault, SC_CTRL_FAULT_STATE_STALE);
    assert_true(status.stale >= 10u);
}

static void test_exec_time_reported(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_proto_ctrl_status status;
    unsigned i;
    (void)state;
    setup(&app, NULL);
    clock_step_ns = 300000u; /* every clock read advances 300 us: a step "takes" 300 us */
    for (i = 0; i < 13u; ++i) { /* step 11's CTRL_STATUS goes out on step 13 */
        publish_pair((uint16_t)i);
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
    }
    memset(&status, 0, sizeof status);
    (void)drain_cmds(&cmd, &status);
    if (!(fabs((double)status.exec_us - 300.0) < 0.11)) {
        print_error("exec_us %g after %u steps (%u on timeout)\n", (double)status.exec_us, (unsigned)app.steps,
                    (unsigned)app.timeout_steps);
    }
    assert_true(fabs((double)status.exec_us - 300.0) < 0.11);
    assert_int_equal(status.late, 0u); /* late_us = 500 */
    clock_step_ns = 600000u;
    for (i = 13u; i < 23u; ++i) {
        publish_pair((uint16_t)i);
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
    }
    (void)drain_cmds(&cmd, &status);
    assert_true(status.late >= 5u);
    assert_true(sc_ctrl_diagnostics(&H.ctrl)->late_total >= 9u); /* the diagnostics are of the last step */
}

static uint64_t bus_off_clock(void *ctx)
{
    (void)ctx;
    return fake_now;
}

static void test_bus_off_and_stop(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_can_frame f;
    uint8_t ctr;
    (void)state;
    setup(&app, NULL);
    app.now_ns = bus_off_clock;
    sc_loopback_set_bus_off(&H.lb, 1);
    assert_int_equal(sc_app_iterate(&app), SC_OK);
    sc_loopback_set_bus_off(&H.lb, 0);
    fake_now += 2000000u; /* the deadline passes: a step, which reports it */
    assert_int_equal(sc_app_iterate(&app), SC_OK);
    assert_int_equal(app.steps, 1u);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->fault, SC_CTRL_FAULT_BUS_OFF);
    assert_int_equal(drain_cmds(&cmd, NULL), 1u);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    /* the final STOP */
    assert_int_equal(sc_app_send_stop(&app), SC_OK);
    assert_int_equal(H.pa.recv(&H.pa, &f, 0u), SC_OK);
    assert_int_equal(sc_proto_decode_joint_cmd(&f, &cmd, &ctr), SC_OK);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
}

static void test_candump_log(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    char buf[8192];
    size_t n;
    unsigned i;
    FILE *log = tmpfile();
    (void)state;
    assert_non_null(log);
    setup(&app, log);
    for (i = 0; i < 3u; ++i) { /* step 1's CTRL_STATUS goes out on step 3 */
        publish_pair((uint16_t)(5u + i));
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
    }
    (void)drain_cmds(&cmd, NULL);
    rewind(log);
    n = fread(buf, 1u, sizeof buf - 1u, log);
    buf[n] = '\0';
    fclose(log);
    /* (1.000000) vcan0 100##1<96 hex digits> ... then the controller's frames */
    assert_non_null(strstr(buf, "(0000000001.000000) vcan0 100##1"));
    assert_non_null(strstr(buf, " vcan0 110##1"));
    assert_non_null(strstr(buf, " vcan0 080##1"));
    assert_non_null(strstr(buf, " vcan0 200##1"));
    {
        /* the JOINT_CMD line: SC_PROTO_JOINT_CMD_LEN bytes, two hex digits each */
        const char *l = strstr(buf, " vcan0 080##1");
        const char *e = strchr(l, '\n');
        assert_int_equal((int)(e - l), (int)strlen(" vcan0 080##1") + 2 * (int)SC_PROTO_JOINT_CMD_LEN);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_step_on_ready),
        cmocka_unit_test(test_step_on_timeout),
        cmocka_unit_test(test_exec_time_reported),
        cmocka_unit_test(test_bus_off_and_stop),
        cmocka_unit_test(test_candump_log),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
