/* The simulator on the bus, in-process: lockstep runs through the loopback
 * port with a scripted command source repeat bit for bit; the drive
 * watchdog; stale, corrupted, repeated and delayed frames; STOP; spikes;
 * the values on the wire. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "seamctl/port_loopback.h"
#include "bus.h"
#include "harness.h"
#include "ik.h"
#include "script.h"
#include "simmath.h"
#include "truth.h"

static sim_scene scene;
static sc_loopback lb;

typedef struct {
    sim_world *world;
    sc_can_port ctrl, arm;
    sim_bus bus;
    sim_script script;
    char *log;
    size_t len, cap;
} rig;

static void log_append(rig *r, const char *text, size_t n)
{
    assert_true(n > 0u);
    if (r->len + n > r->cap) {
        r->cap = 2u * (r->len + n);
        r->log = realloc(r->log, r->cap);
        assert_non_null(r->log);
    }
    memcpy(r->log + r->len, text, n);
    r->len += n;
}

static void rig_open(rig *r, const sim_bus_config *cfg, sim_script_policy policy, void *ctx)
{
    static char buf[SIM_TRUTH_MAX];
    char msg[512];
    memset(r, 0, sizeof *r);
    if (sim_world_create(&scene, &r->world, msg, sizeof msg) != SC_OK) {
        fail_msg("%s", msg);
    }
    assert_int_equal(sc_loopback_init(&lb, &r->ctrl, &r->arm), SC_OK);
    {
        /* the drive key of this test, made here; the scripted controller signs with it */
        sim_bus_config keyed = *cfg;
        unsigned i;
        for (i = 0; i < SC_SECOC_KEY_LEN; ++i) {
            keyed.drive_key[i] = (uint8_t)(0xA5u ^ (i * 29u));
        }
        keyed.has_key = 1;
        keyed.epoch = 0x1234567u;
        sim_bus_init(&r->bus, r->world, &r->arm, &keyed, NULL);
        sim_script_init(&r->script, &r->ctrl, policy, ctx);
        sim_script_set_key(&r->script, keyed.drive_key);
    }
    log_append(r, buf, sim_truth_header(buf, sizeof buf, &r->bus));
}

/* One lockstep step exactly as seamctl-sim does it, with the scripted
 * controller answering between publish and wait. */
static void rig_step(rig *r)
{
    static char buf[SIM_TRUTH_MAX];
    assert_int_equal(sim_bus_publish(&r->bus), SC_OK);
    log_append(r, buf, sim_truth_record(buf, sizeof buf, &r->bus));
    (void)sim_script_respond(&r->script);
    (void)sim_bus_wait_command(&r->bus, 0u);
    sim_bus_advance(&r->bus);
}

static void rig_close(rig *r)
{
    sim_world_destroy(r->world);
    free(r->log);
    r->log = NULL;
}

/* ---- a force-guided approach driven by the received frames only -------- */
typedef struct {
    const sim_world *world;
    double f0;     /* |F| of the first reading (the tool weight) */
    int have_f0;
} approach_ctx;

static int approach_policy(void *vctx, const sc_proto_joint_state *js, const sc_proto_ft_sensor *ft, double qd[6],
                           uint8_t *mode)
{
    approach_ctx *c = vctx;
    const sim_scene *sc = sim_world_scene(c->world);
    const double w0[3] = {0, 0, 0};
    double q[6], v[3], f = 0.0, speed = 0.01;
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        q[i] = js->q_rad[i];
    }
    if (ft != NULL) {
        f = sqrt(ft->wrench_sensor[0] * ft->wrench_sensor[0] + ft->wrench_sensor[1] * ft->wrench_sensor[1] +
                 ft->wrench_sensor[2] * ft->wrench_sensor[2]);
        if (!c->have_f0) {
            c->f0 = f;
            c->have_f0 = 1;
        }
        speed *= 1.0 - fabs(f - c->f0) / 15.0; /* press to about 15 N more than the weight */
    }
    for (i = 0; i < 3u; ++i) {
        v[i] = speed * sc->approach[i];
    }
    (void)sim_ik_rates(sim_world_arm(c->world), q, sc->tool.tcp.origin, w0, v, qd);
    for (i = 0; i < 6u; ++i) {
        qd[i] = fmax(-3.0, fmin(3.0, qd[i]));
    }
    *mode = SC_JOINT_MODE_VELOCITY;
    return 0;
}

static void run_approach(const sim_bus_config *cfg, unsigned steps, char **log, size_t *len, sim_bus_counts *counts)
{
    rig r;
    approach_ctx ctx;
    unsigned n;
    memset(&ctx, 0, sizeof ctx);
    rig_open(&r, cfg, approach_policy, &ctx);
    ctx.world = r.world;
    for (n = 0; n < steps; ++n) {
        rig_step(&r);
    }
    *counts = r.bus.count;
    *log = r.log;
    *len = r.len;
    r.log = NULL;
    rig_close(&r);
}

/* Two lockstep runs with the same seeds give the same truth log, byte for
 * byte, with sensor noise and faults in both directions; another sensor
 * seed gives another log. */
static void test_lockstep_repeats_bit_for_bit(void **state)
{
    sim_bus_config cfg;
    char *a, *b, *c;
    size_t la, lb_, lc;
    sim_bus_counts ca, cb, cc;
    (void)state;
    h_load_scene("vgroove", &scene, 0);
    assert_true(scene.sensor.noise_force_n > 0.0);
    sim_bus_config_default(&cfg);
    cfg.tx_fault.drop_rate = 0.02;
    cfg.tx_fault.duplicate_rate = 0.02;
    cfg.tx_fault.corrupt_rate = 0.02;
    cfg.tx_fault.delay_rate = 0.02;
    cfg.tx_fault.delay_steps = 2u;
    cfg.tx_fault.seed = 7u;
    cfg.rx_fault.drop_rate = 0.02;
    cfg.rx_fault.seed = 8u;
    run_approach(&cfg, 4000u, &a, &la, &ca);
    run_approach(&cfg, 4000u, &b, &lb_, &cb);
    assert_true(la > 4000u * 500u);
    assert_int_equal(la, lb_);
    assert_memory_equal(a, b, la);
    assert_memory_equal(&ca, &cb, sizeof ca);
    assert_true(ca.late > 0u && ca.rx_crc == 0u); /* dropped commands were late; tx corruption is the controller's */
    /* the run did something: the fork reached both flanks */
    assert_non_null(strstr(a + la - 4000u, "\"contact\":true,\"surface\":\"groove.left\""));
    assert_non_null(strstr(a + la - 4000u, "\"contact\":true,\"surface\":\"groove.right\""));
    scene.sensor.seed += 1u;
    run_approach(&cfg, 4000u, &c, &lc, &cc);
    assert_true(lc != la || memcmp(a, c, la) != 0);
    free(a);
    free(b);
    free(c);
}

/* ---- a scripted joint-velocity schedule ------------------------------- */
typedef struct {
    int silent_from, silent_to; /* no answer for steps in [from, to) */
    int stop_from, stop_to;     /* mode STOP for steps in [from, to) */
    int step_offset;            /* answer with step + offset (stale when != 0) */
    double qd0;                 /* joint 1 velocity */
    uint8_t status[400];        /* drive_status seen per step */
    double qd_seen[400];        /* joint 1 rate seen per step */
    double fz[400];             /* FT fz seen per step */
    int have_ft[400];
} schedule_ctx;

static int schedule_policy(void *vctx, const sc_proto_joint_state *js, const sc_proto_ft_sensor *ft, double qd[6],
                           uint8_t *mode)
{
    schedule_ctx *c = vctx;
    const int n = js->step;
    if (n < 400) {
        c->status[n] = js->drive_status;
        c->qd_seen[n] = js->qd_radps[0];
        c->have_ft[n] = ft != NULL;
        c->fz[n] = ft != NULL ? ft->wrench_sensor[2] : 0.0;
    }
    if (n >= c->silent_from && n < c->silent_to) {
        return 1;
    }
    memset(qd, 0, 6u * sizeof qd[0]);
    qd[0] = c->qd0;
    *mode = (n >= c->stop_from && n < c->stop_to) ? SC_JOINT_MODE_STOP : SC_JOINT_MODE_VELOCITY;
    return 0;
}

/* The drives stop after the configured number of consecutive misses, hold
 * the previous command until then, stay stopped (latched) under new
 * VELOCITY commands and are re-enabled by a STOP command. */
static void test_watchdog(void **state)
{
    sim_bus_config cfg;
    static schedule_ctx ctx;
    rig r;
    const sim_state *s;
    int n;
    (void)state;
    h_load_scene("plane", &scene, 1);
    sim_bus_config_default(&cfg);
    cfg.watchdog_steps = 5u;
    memset(&ctx, 0, sizeof ctx);
    ctx.silent_from = 50;
    ctx.silent_to = 80;
    ctx.stop_from = 100;
    ctx.stop_to = 105;
    ctx.stop_from = 100;
    ctx.qd0 = 0.1;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 130; ++n) {
        rig_step(&r);
        s = sim_world_state(r.world);
        /* s is the state after the step taken at n; qd_cmd is what the drives applied in it */
        if (n < 50) {
            assert_true(fabs(s->qd_cmd_rad_s[0] - 0.1) < 1e-12);
        } else if (n < 54) {
            assert_true(fabs(s->qd_cmd_rad_s[0] - 0.1) < 1e-12); /* misses 1..4: previous command held */
            assert_false(r.bus.watchdog);
        } else if (n < 100) {
            assert_true(s->qd_cmd_rad_s[0] == 0.0); /* the 5th miss stops the drives, new VELOCITY does not restart */
            assert_true(r.bus.watchdog);
        } else if (n < 105) {
            assert_true(s->qd_cmd_rad_s[0] == 0.0); /* STOP: zero velocity, watchdog cleared */
            assert_false(r.bus.watchdog);
        } else {
            assert_true(fabs(s->qd_cmd_rad_s[0] - 0.1) < 1e-12);
        }
    }
    assert_int_equal(r.bus.count.late, 30);
    assert_int_equal(r.bus.count.watchdog_trips, 1);
    /* what the controller saw in JOINT_STATE.drive_status */
    assert_int_equal(ctx.status[40], SC_DRIVE_ENABLED);
    assert_int_equal(ctx.status[54], SC_DRIVE_ENABLED);
    assert_int_equal(ctx.status[55] & (SC_DRIVE_ENABLED | SC_DRIVE_WATCHDOG_STOP), SC_DRIVE_WATCHDOG_STOP);
    assert_int_equal(ctx.status[100] & SC_DRIVE_WATCHDOG_STOP, SC_DRIVE_WATCHDOG_STOP);
    assert_int_equal(ctx.status[101], SC_DRIVE_ENABLED);
    assert_true(fabs(ctx.qd_seen[90]) < 1e-3); /* stopped */
    assert_true(fabs(ctx.qd_seen[120] - 0.1) < 2e-4);
    rig_close(&r);
}

/* Commands for another step are ignored and counted; so are corrupted and
 * repeated ones; after the watchdog misses the drives stop. */
static void test_stale_corrupt_repeated(void **state)
{
    sim_bus_config cfg;
    static schedule_ctx ctx;
    rig r;
    int n;
    (void)state;
    h_load_scene("plane", &scene, 1);
    sim_bus_config_default(&cfg);
    memset(&ctx, 0, sizeof ctx);
    ctx.silent_from = ctx.silent_to = ctx.stop_from = ctx.stop_to = -1;
    ctx.qd0 = 0.1;
    ctx.step_offset = 0;
    /* stale: the script answers step n with n - 1 */
    {
        sim_script_policy p = schedule_policy;
        rig_open(&r, &cfg, p, &ctx);
        for (n = 0; n < 20; ++n) {
            assert_int_equal(sim_bus_publish(&r.bus), SC_OK);
            /* answer by hand with a stale step number */
            {
                sc_proto_joint_cmd cmd;
                sc_can_frame fr, got;
                memset(&cmd, 0, sizeof cmd);
                cmd.qd_radps[0] = 0.1;
                cmd.mode = SC_JOINT_MODE_VELOCITY;
                cmd.step = (uint16_t)(n - 1);
                while (r.ctrl.recv(&r.ctrl, &got, 0) == SC_OK) {
                }
                assert_int_equal(sc_proto_encode_joint_cmd(&cmd, (uint8_t)n, &fr), SC_OK);
                sc_secoc_tx_epoch(&r.script.sec, r.bus.sec.epoch);
                assert_int_equal(sc_secoc_sign(&r.script.sec, &fr), SC_OK); /* authentic, only stale */
                assert_int_equal(r.ctrl.send(&r.ctrl, &fr), SC_OK);
            }
            assert_int_equal(sim_bus_wait_command(&r.bus, 0u), 0);
            sim_bus_advance(&r.bus);
        }
        assert_int_equal(r.bus.count.stale, 20);
        assert_int_equal(r.bus.count.late, 20);
        assert_true(r.bus.watchdog);
        assert_true(sim_world_state(r.world)->qd_cmd_rad_s[0] == 0.0);
        rig_close(&r);
    }
    /* every received frame corrupted: CRC errors, never a command */
    cfg.rx_fault.corrupt_rate = 1.0;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 20; ++n) {
        rig_step(&r);
    }
    assert_int_equal(r.bus.count.rx_crc + r.bus.count.rx_bad + r.bus.count.rx_other, 20);
    assert_true(r.bus.count.rx_crc >= 18u); /* a flipped ID-independent bit: CRC (or length/range) */
    assert_false(r.bus.have_cmd);
    assert_true(r.bus.watchdog);
    rig_close(&r);
    /* every received frame twice: the second copy repeats the freshness value (and the alive
     * counter); the authentication, which comes first, rejects it as a replay */
    cfg.rx_fault.corrupt_rate = 0.0;
    cfg.rx_fault.duplicate_rate = 1.0;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 20; ++n) {
        rig_step(&r);
    }
    assert_int_equal(r.bus.count.rx_replay, 20);
    assert_int_equal(r.bus.count.rx_repeated, 0);
    assert_int_equal(r.bus.reject_reason, SC_REJECT_FRESHNESS);
    assert_int_equal(r.bus.count.late, 0);
    assert_false(r.bus.watchdog);
    rig_close(&r);
}

/* STOP means zero velocity whatever qd says. */
static void test_stop_mode(void **state)
{
    sim_bus_config cfg;
    static schedule_ctx ctx;
    rig r;
    int n;
    (void)state;
    h_load_scene("plane", &scene, 1);
    sim_bus_config_default(&cfg);
    memset(&ctx, 0, sizeof ctx);
    ctx.silent_from = ctx.silent_to = -1;
    ctx.stop_from = 0;
    ctx.stop_to = 1000;
    ctx.qd0 = 0.5;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 30; ++n) {
        rig_step(&r);
        assert_true(sim_world_state(r.world)->qd_cmd_rad_s[0] == 0.0);
    }
    assert_int_equal(r.bus.count.late, 0);
    rig_close(&r);
}

/* Transmit faults: dropped frames never arrive; delayed ones arrive k steps
 * late (and their commands are then stale); duplicates arrive twice. */
static void test_tx_faults(void **state)
{
    sim_bus_config cfg;
    static schedule_ctx ctx;
    rig r;
    int n;
    (void)state;
    h_load_scene("plane", &scene, 1);
    memset(&ctx, 0, sizeof ctx);
    ctx.silent_from = ctx.silent_to = ctx.stop_from = ctx.stop_to = -1;
    ctx.qd0 = 0.05;
    sim_bus_config_default(&cfg);
    cfg.tx_fault.drop_rate = 1.0;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 10; ++n) {
        rig_step(&r);
    }
    assert_int_equal(r.script.states, 0);
    assert_int_equal(r.bus.txf.count.dropped, 20);
    rig_close(&r);

    sim_bus_config_default(&cfg);
    cfg.tx_fault.delay_rate = 1.0;
    cfg.tx_fault.delay_steps = 3u;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 10; ++n) {
        rig_step(&r);
        if (n >= 3) {
            assert_int_equal(r.script.js.step, n - 3); /* the controller sees old states */
        }
    }
    assert_int_equal(r.bus.count.stale, 7);
    assert_int_equal(r.bus.count.late, 10);
    rig_close(&r);

    sim_bus_config_default(&cfg);
    cfg.tx_fault.duplicate_rate = 1.0;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 10; ++n) {
        rig_step(&r);
    }
    assert_int_equal(r.script.states, 20);
    assert_int_equal(r.script.fts, 20);
    assert_int_equal(r.bus.count.tx_frames, 41); /* 10 x 2 duplicated, and DRIVE_STATUS at step 0 (never faulted) */
    assert_int_equal(r.bus.count.late, 0);
    rig_close(&r);
}

/* Published values: the decoded JOINT_STATE and FT_SENSOR equal the world's
 * state to the signals' resolution; a spike appears on the wire only. */
static void test_wire_values_and_spike(void **state)
{
    sim_bus_config cfg;
    static schedule_ctx ctx;
    rig r;
    int n;
    (void)state;
    h_load_scene("plane", &scene, 1);
    memset(&ctx, 0, sizeof ctx);
    ctx.silent_from = ctx.silent_to = ctx.stop_from = ctx.stop_to = -1;
    ctx.qd0 = 0.05;
    sim_bus_config_default(&cfg);
    cfg.spike_count = 2u;
    cfg.spike_step[0] = 10u;
    cfg.spike_step[1] = 20u;
    cfg.spike_size = 50.0;
    cfg.spike_axis = 2u;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 30; ++n) {
        const sim_state *s = sim_world_state(r.world);
        double q[6], w[6];
        unsigned i;
        memcpy(q, s->q_rad, sizeof q);
        memcpy(w, s->wrench_meas, sizeof w);
        rig_step(&r);
        assert_int_equal(r.script.js.step, n);
        for (i = 0; i < 6u; ++i) {
            assert_true(fabs(r.script.js.q_rad[i] - q[i]) <= 5e-7 + 1e-12);
        }
        assert_true(ctx.have_ft[n]);
        assert_true(fabs(r.script.ft.wrench_sensor[2] - w[2] - ((n == 10 || n == 20) ? 50.0 : 0.0)) <= 5e-4 + 1e-9);
        assert_true(fabs(r.script.ft.wrench_sensor[3] - w[3]) <= 5e-5 + 1e-9);
    }
    rig_close(&r);
}

/* The stuck-joint switch: from its step on, that joint's drive applies zero. */
static void test_stuck_joint_switch(void **state)
{
    sim_bus_config cfg;
    static schedule_ctx ctx;
    rig r;
    int n;
    (void)state;
    h_load_scene("plane", &scene, 1);
    memset(&ctx, 0, sizeof ctx);
    ctx.silent_from = ctx.silent_to = ctx.stop_from = ctx.stop_to = -1;
    ctx.qd0 = 0.05;
    sim_bus_config_default(&cfg);
    cfg.stuck_joint = 0;
    cfg.stuck_step = 15u;
    rig_open(&r, &cfg, schedule_policy, &ctx);
    for (n = 0; n < 30; ++n) {
        rig_step(&r);
        if (n < 15) {
            assert_true(fabs(sim_world_state(r.world)->qd_cmd_rad_s[0] - 0.05) < 1e-12);
        } else {
            assert_true(sim_world_state(r.world)->qd_cmd_rad_s[0] == 0.0);
        }
    }
    assert_int_equal(ctx.status[29], SC_DRIVE_ENABLED); /* a silent fault: the drive does not report it */
    rig_close(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lockstep_repeats_bit_for_bit),
        cmocka_unit_test(test_watchdog),
        cmocka_unit_test(test_stale_corrupt_repeated),
        cmocka_unit_test(test_stop_mode),
        cmocka_unit_test(test_tx_faults),
        cmocka_unit_test(test_wire_values_and_spike),
        cmocka_unit_test(test_stuck_joint_switch),
    };
    return cmocka_run_group_tests_name("sim_bus", tests, NULL, NULL);
}
