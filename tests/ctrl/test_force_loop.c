/*
 * The force loop in closed loop with the simulator (sim/: ODE arm, sensor
 * noise, bias and filter, friction) on environments from compliant to
 * steel-stiff: the guarded approach's impact, the force step response and
 * the loop's stability margin. The ground truth (the simulator's contact
 * forces) decides. SEAMCTL_FORCE_TABLE=1 prints one row per run (the table
 * of docs/demo.md).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "cl_test.h"

typedef struct {
    double peak_n;        /* largest true force of one slot from START until 0.5 s after CONTACT */
    unsigned contact_at;  /* cycles from START to CONTACT */
} approach_result;

static void setup(const char *scene, const char *config, const cl_env *env)
{
    memset(&L, 0, sizeof L);
    check(&L, cl_setup_env(&L, scene, config, 0u, env));
}

static int trace_on;
static void trace(const cl_loop *l)
{
    const sc_ctrl_diag *d = diag(l);
    if (trace_on) {
        fprintf(stderr, "%6u %-8s est %7.3f true %7.3f k %9.3g kf %9.3g vapp %.5f\n", l->cycles,
                sc_ctrl_state_name(d->state), (double)d->force_n[0], true_force_of(l, 0), (double)d->stiffness_n_m[0],
                (double)d->force_gain_mps_per_n[0], (double)d->approach_speed_mps);
    }
}

/* TASK_* from the scene (force_n on every slot), ARM, START; runs until
 * CONTACT plus 500 cycles and records the peak true force of any one slot */
static approach_result engage(cl_loop *l, double force_n)
{
    approach_result r = {0.0, 0u};
    unsigned i, k, n = 0;
    sc_status st;
    (void)cl_run(l, 20u, -1, &st);
    check(l, st);
    check(l, cl_send_task_from_scene(l, force_n, 0.0));
    check(l, cl_send_cmd(l, SC_TASK_COMMAND_ARM));
    (void)cl_run(l, 1000u, SC_CTRL_STATE_ARMED, &st);
    check(l, st);
    expect_state(l, SC_CTRL_STATE_ARMED);
    check(l, cl_send_cmd(l, SC_TASK_COMMAND_START));
    for (i = 0; i < 60000u; ++i) {
        check(l, cl_cycle(l));
        if (i % 500u == 0u || (r.contact_at > 0u && n < 30u)) {
            trace(l);
        }
        for (k = 0; k < l->scene.expect_count; ++k) {
            const double f = true_force_of(l, k);
            r.peak_n = f > r.peak_n ? f : r.peak_n;
        }
        if (r.contact_at == 0u && diag(l)->state == SC_CTRL_STATE_CONTACT) {
            r.contact_at = i + 1u;
        }
        if (diag(l)->state == SC_CTRL_STATE_FAULT || (r.contact_at > 0u && ++n >= 500u)) {
            break;
        }
    }
    expect_state(l, SC_CTRL_STATE_CONTACT);
    return r;
}

static void send_force(cl_loop *l, double f)
{
    const double v[3] = {f, f, f};
    sc_proto_msg m;
    task_msg_force(&m, v);
    check(l, cl_task(l, &m));
}

typedef struct {
    double overshoot;   /* (peak - target) / (target - start) */
    double settle_s;    /* last time outside +-2 % of the target, from the step */
    double rms_n;       /* RMS about the final value over the last 0.5 s */
    double error_n;     /* final value - set-point (the identification's bias) */
} step_result;

#define SETPOINT_N 5.0
#define STEP_TO_N 15.0
#define STEP_CYCLES 1500u

typedef struct {
    approach_result a;
    step_result s[2]; /* per slot (the scene's expected contacts, at most 2 here) */
} case_result;

/* one closed-loop case: the approach at `approach_mps` onto the scene at
 * stiffness `env->stiffness_n_m`, then a force step SETPOINT_N -> STEP_TO_N
 * on every slot; a table row (SEAMCTL_FORCE_TABLE=1) */
static case_result run_case(const char *scene, const char *config, const cl_env *env, double approach_mps)
{
    case_result r;
    unsigned k, n;
    memset(&r, 0, sizeof r);
    setup(scene, config, env);
    L.approach_speed_mps = approach_mps;
    r.a = engage(&L, SETPOINT_N);
    n = L.scene.expect_count < 2u ? L.scene.expect_count : 2u;
    {
        /* every slot's true force over the step, in one run; settling and
         * overshoot relative to the final value (the mean of the last 0.5 s),
         * the steady error against the set-point separately */
        static double f[2][STEP_CYCLES];
        unsigned i;
        send_force(&L, STEP_TO_N);
        for (i = 0; i < STEP_CYCLES; ++i) {
            check(&L, cl_cycle(&L));
            for (k = 0; k < n; ++k) {
                f[k][i] = true_force_of(&L, k);
            }
            if (trace_on && i % 50u == 0u) {
                fprintf(stderr, "step %4u est %.3f %.3f true %.3f %.3f\n", i, (double)diag(&L)->force_n[0],
                        (double)diag(&L)->force_n[1], f[0][i], n > 1u ? f[1][i] : 0.0);
            }
        }
        for (k = 0; k < n; ++k) {
            double fin = 0.0, peak = SETPOINT_N, sq = 0.0;
            unsigned last_out = 0;
            for (i = STEP_CYCLES - 500u; i < STEP_CYCLES; ++i) {
                fin += f[k][i] / 500.0;
            }
            for (i = 0; i < STEP_CYCLES; ++i) {
                peak = f[k][i] > peak ? f[k][i] : peak;
                if (fabs(f[k][i] - fin) > 0.02 * (fin - SETPOINT_N)) {
                    last_out = i + 1u;
                }
                if (i >= STEP_CYCLES - 500u) {
                    sq += (f[k][i] - fin) * (f[k][i] - fin);
                }
            }
            r.s[k].overshoot = (peak - fin) / (fin - SETPOINT_N);
            r.s[k].settle_s = (double)last_out * 1e-3;
            r.s[k].rms_n = sqrt(sq / 500.0);
            r.s[k].error_n = fin - STEP_TO_N;
        }
    }
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    if (table_on()) {
        for (k = 0; k < n; ++k) {
            printf("| %s | %u | %.0e | %.0e | %.1f | %.2f | %.2f | %.1f %% | %.0f | %+.2f | %.3f | %.3g |\n",
                   L.scene.name, k, env->stiffness_n_m, (double)L.params.contact_stiffness_n_m, 1e3 * approach_mps,
                   r.a.peak_n, (double)r.a.contact_at * 1e-3, 100.0 * r.s[k].overshoot, 1e3 * r.s[k].settle_s,
                   r.s[k].error_n, r.s[k].rms_n, (double)diag(&L)->stiffness_n_m[k]);
        }
    }
    return r;
}

/* the acceptance of issue 14 items 2 and 4: at first contact at most twice
 * the set-point, no fault; the step overshoots at most 10 % and settles to
 * 2 % within 150 ms on every slot */
static void expect_step(const case_result *r, unsigned n)
{
    unsigned k;
    for (k = 0; k < n; ++k) {
        assert_true(r->s[k].overshoot <= 0.10);
        assert_true(r->s[k].settle_s <= 0.150);
        assert_true(r->s[k].rms_n <= 0.02 * STEP_TO_N);
        assert_true(fabs(r->s[k].error_n) <= 0.3); /* item 5's bound on the identified force */
    }
}

static void expect_impact_and_step(const case_result *r, unsigned n)
{
    assert_true(r->a.peak_n <= 2.0 * SETPOINT_N);
    expect_step(r, n);
}

/* the task states the stiffness (contact_stiffness_n_m): the approach at
 * 10 mm/s slows down where it must */
static void stated(const char *scene, const char *config, double k, unsigned n)
{
    const cl_env env = {k, k, -1.0, 0.0, 0.0};
    const case_result r = run_case(scene, config, &env, 0.01);
    expect_impact_and_step(&r, n);
    /* the estimate stays within 25 % of the environment's stiffness */
    assert_true(fabs((double)diag(&L)->stiffness_n_m[0] - k) <= 0.25 * k);
}

static void test_plane_2e4(void **state)
{
    (void)state;
    stated("sim/scenes/plane.scene", "config/plane.conf", 2e4, 1u);
}

static void test_plane_2e5(void **state)
{
    (void)state;
    stated("sim/scenes/plane.scene", "config/plane.conf", 2e5, 1u);
}

static void test_plane_2e6(void **state)
{
    (void)state;
    stated("sim/scenes/plane.scene", "config/plane.conf", 2e6, 1u);
}

static void test_vgroove_2e4(void **state)
{
    (void)state;
    stated("sim/scenes/vgroove.scene", "config/vgroove.conf", 2e4, 2u);
}

static void test_vgroove_2e5(void **state)
{
    (void)state;
    stated("sim/scenes/vgroove.scene", "config/vgroove.conf", 2e5, 2u);
}

static void test_vgroove_2e6(void **state)
{
    (void)state;
    stated("sim/scenes/vgroove.scene", "config/vgroove.conf", 2e6, 2u);
}

/* The configuration left as shipped (contact_stiffness_n_m = 2e4) on a
 * steel-stiff and on a soft environment, the task approaching at 1 mm/s:
 * unstated, the stiffness is learnt at the impact (what keeps a 10 mm/s
 * approach at twice the set-point is stating it, above), so the first
 * cycles run with the expected stiffness's gain; no fault, and then the
 * loop has its bandwidth. */
static void test_unknown_stiff(void **state)
{
    const cl_env env = {2e6, -1.0, -1.0, 0.0, 0.0};
    case_result r;
    (void)state;
    r = run_case("sim/scenes/plane.scene", "config/plane.conf", &env, 0.001);
    assert_true(r.a.peak_n <= 20.0); /* 17.1 N measured; the task's force limit is 40 N */
    expect_step(&r, 1u);
    assert_true(fabs((double)diag(&L)->stiffness_n_m[0] - 2e6) <= 0.25 * 2e6);
}

/* On a soft contact the scene's damping c (Kelvin-Voigt, lambda = k p + c
 * p') dominates at the loop's frequencies: the loop v = k_f e then has the
 * step response 1 - A exp(-p t) with A = 1 / (1 + k_f c) and the pole
 * p = k_f k / (1 + k_f c), whatever the gain (k / c bounds it): the 2 %
 * settling is ln(A / 0.02) / p. The estimate lies between k and the
 * contact's impedance at the bandwidth, |k + j w c|. */
static void test_unknown_soft(void **state)
{
    const cl_env env = {2e3, -1.0, -1.0, 0.0, 0.0};
    const sc_ctrl_diag *d;
    double kf, c, a, p, w, kest;
    case_result r;
    (void)state;
    r = run_case("sim/scenes/plane.scene", "config/plane.conf", &env, 0.001);
    d = diag(&L);
    kest = (double)d->stiffness_n_m[0];
    kf = (double)d->force_gain_mps_per_n[0];
    c = L.scene.surface[0].damping_n_s_m;
    w = (double)L.params.force_bandwidth_radps;
    assert_true(r.a.peak_n <= 2.0 * SETPOINT_N);
    assert_true(kest >= 0.75 * 2e3 && kest <= sqrt(2e3 * 2e3 + w * w * c * c));
    /* the gain is the bandwidth over the estimate, or the inertia cap */
    assert_true(kf * kest <= w * 1.0001);
    a = 1.0 / (1.0 + kf * c);
    p = kf * 2e3 / (1.0 + kf * c);
    assert_true(r.s[0].overshoot <= 0.10);
    assert_true(fabs(r.s[0].error_n) <= 0.3);
    assert_true(r.s[0].settle_s <= log(a / 0.02) / p + 0.05);
    if (table_on()) {
        printf("soft: k_f %.3g, c %.0f, A %.2f, pole %.2f rad/s, settling %.0f ms (model %.0f ms)\n", kf, c, a, p,
               1e3 * r.s[0].settle_s, 1e3 * log(a / 0.02) / p);
    }
}

/* the stability condition (docs/controller.md, 4.7): at the bound the loop
 * is stable and still damped; a bandwidth beyond it is limited to it */
static void test_margin_at_bound(void **state)
{
    sc_ctrl_params p;
    cl_env env = {2e5, 2e5, 0.0, 0.0, 0.0};
    case_result r;
    double bound, bw;
    (void)state;
    sc_ctrl_params_default(&p);
    bound = (double)sc_ctrl_force_bandwidth_max(&p);
    env.bandwidth_radps = bound;
    r = run_case("sim/scenes/plane.scene", "config/plane.conf", &env, 0.01);
    assert_true(r.a.peak_n <= 2.0 * SETPOINT_N);
    assert_true(r.s[0].overshoot <= 0.30);
    assert_true(r.s[0].settle_s <= 0.5);
    assert_true(r.s[0].rms_n <= 0.02 * STEP_TO_N);
    cl_destroy(&L);
    /* three times the bound: run with the bound's gain */
    env.bandwidth_radps = 3.0 * bound;
    setup("sim/scenes/plane.scene", "config/plane.conf", &env);
    (void)engage(&L, SETPOINT_N);
    bw = (double)diag(&L)->force_gain_mps_per_n[0] * (double)diag(&L)->stiffness_n_m[0];
    assert_true(fabs(bw - bound) <= 1e-3 * bound);
    if (table_on()) {
        printf("bound %.2f rad/s (defaults), overshoot there %.1f %%, settling %.0f ms\n", bound,
               100.0 * r.s[0].overshoot, 1e3 * r.s[0].settle_s);
    }
}

/* Issue 14 item 5, second half: a sensor bias drifting at 0.05 N/s along
 * the sensor's z (sensor.bias_ramp_force_n_per_s). The controller does not
 * estimate it (docs/controller.md, section 3): held 4 s in the V-groove the
 * identified forces drift from the truth by at least half the ramp's
 * effect, and the loop holds the wrong forces; a STOP and a new ARM away
 * from the part tare it again, and the next contact is right. */
static double ident_error(const cl_loop *l, unsigned n)
{
    double e = 0.0;
    unsigned k;
    for (k = 0; k < n; ++k) {
        e = fmax(e, fabs((double)diag(l)->force_n[k] - true_force_of(l, k)));
    }
    return e;
}

static void test_bias_drift_tared_again_at_arm(void **state)
{
    const double ramp = 0.05, hold_s = 4.0;
    const cl_env env = {-1.0, -1.0, -1.0, ramp, 0.0};
    double e0, e1, e_mean = 0.0;
    unsigned i;
    sc_status st;
    (void)state;
    setup("sim/scenes/vgroove.scene", "config/vgroove.conf", &env);
    (void)engage(&L, SETPOINT_N);
    e0 = ident_error(&L, 2u);
    (void)cl_run(&L, (unsigned)(hold_s * 1000.0), -1, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    e1 = ident_error(&L, 2u);
    /* along the groove's bisector a z force splits over both flanks: at
     * least half of ramp x t / (2 cos 45 deg) per contact */
    assert_true(e1 - e0 >= 0.5 * ramp * hold_s / (2.0 * cos(SC_PI / 4.0)));
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_STOP));
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_IDLE, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_IDLE);
    (void)engage(&L, SETPOINT_N); /* ARM (a new tare), START, CONTACT + 0.5 s */
    for (i = 0; i < 100u; ++i) {
        check(&L, cl_cycle(&L));
        e_mean += ident_error(&L, 2u) / 100.0;
    }
    assert_true(e_mean <= 0.15);
    if (table_on()) {
        printf("bias drift %.2f N/s: identified - true %.3f N at contact, %.3f N after %.0f s; "
               "after a new ARM %.3f N (mean of 0.1 s)\n",
               ramp, e0, e1, hold_s, e_mean);
    }
}

/* A bias drifting while the tool is free: ARM (the tare), a wait in ARMED,
 * then START and the approach. Without tracking the drift of the whole wait
 * reaches the contact forces; with bias_track_tau_s it is followed while
 * free (the filter lags a ramp by ramp x tau), and only the drift since the
 * first contact remains. */
static double drift_at_contact(double tau_s, double ramp, double wait_s)
{
    const cl_env env = {-1.0, -1.0, -1.0, ramp, tau_s};
    sc_real bias[6];
    double e = 0.0;
    unsigned i;
    sc_status st;
    setup_scene("sim/scenes/vgroove.scene", "config/vgroove.conf", &env, SETPOINT_N);
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_ARM));
    (void)cl_run(&L, 1000u, SC_CTRL_STATE_ARMED, &st);
    check(&L, st);
    (void)cl_run(&L, (unsigned)(wait_s * 1000.0), -1, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_ARMED);
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_START));
    (void)cl_run(&L, 60000u, SC_CTRL_STATE_CONTACT, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    (void)cl_run(&L, 400u, -1, &st); /* the force loop settles */
    check(&L, st);
    memcpy(bias, diag(&L)->bias_sensor, sizeof bias);
    for (i = 0; i < 100u; ++i) {
        check(&L, cl_cycle(&L));
        e += ident_error(&L, 2u) / 100.0;
    }
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    /* with contacts made the bias is left alone: a contact's force is never
     * taken for bias */
    assert_memory_equal(bias, diag(&L)->bias_sensor, sizeof bias);
    cl_destroy(&L);
    return e;
}

static void test_bias_drift_tracked_while_free(void **state)
{
    const double ramp = 0.05, wait_s = 8.0, tau_s = 0.5;
    /* the wait's drift split over the two flanks (z along the bisector) */
    const double per_contact = ramp * wait_s / (2.0 * cos(SC_PI / 4.0));
    double e_off, e_on;
    (void)state;
    e_off = drift_at_contact(0.0, ramp, wait_s);
    e_on = drift_at_contact(tau_s, ramp, wait_s);
    assert_true(e_off >= 0.5 * per_contact);
    assert_true(e_on <= 0.15);
    assert_true(e_off - e_on >= 0.5 * per_contact);
    if (table_on()) {
        printf("bias drift %.2f N/s, %.0f s in ARMED: identified - true %.3f N without tracking, "
               "%.3f N with bias_track_tau_s = %.1f s (mean of 0.1 s, 0.4 s after contact)\n",
               ramp, wait_s, e_off, e_on, tau_s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_unknown_stiff, teardown),
        cmocka_unit_test_teardown(test_unknown_soft, teardown),
        cmocka_unit_test_teardown(test_margin_at_bound, teardown),
        cmocka_unit_test_teardown(test_bias_drift_tared_again_at_arm, teardown),
        cmocka_unit_test_teardown(test_bias_drift_tracked_while_free, teardown),
        cmocka_unit_test_teardown(test_plane_2e4, teardown),   cmocka_unit_test_teardown(test_plane_2e5, teardown),
        cmocka_unit_test_teardown(test_plane_2e6, teardown),   cmocka_unit_test_teardown(test_vgroove_2e4, teardown),
        cmocka_unit_test_teardown(test_vgroove_2e5, teardown), cmocka_unit_test_teardown(test_vgroove_2e6, teardown),
    };
    trace_on = getenv("CTRL_TRACE") != NULL;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
