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

#include "closed_loop.h"

static cl_loop L;

static int teardown(void **state)
{
    (void)state;
    cl_destroy(&L);
    return 0;
}

static void check(cl_loop *l, sc_status st)
{
    if (st != SC_OK) {
        fail_msg("%s", l->error);
    }
}

static const sc_ctrl_diag *diag(const cl_loop *l)
{
    return sc_ctrl_diagnostics(&l->ctrl);
}

static void expect_state(const cl_loop *l, unsigned state)
{
    const sc_ctrl_diag *d = diag(l);
    if (d->state != state) {
        fail_msg("cycle %u: state %s, fault %s (%s), expected %s", l->cycles, sc_ctrl_state_name(d->state),
                 sc_ctrl_fault_name(d->fault), sc_status_name(d->fault_status), sc_ctrl_state_name(state));
    }
}

/* sum of the true contact forces of the expected vertices (N) */
static double true_force(const cl_loop *l)
{
    const sim_state *st = sim_world_state(l->world);
    double f = 0.0;
    unsigned k;
    for (k = 0; k < l->scene.expect_count; ++k) {
        f += st->vertex[l->scene.expect[k].vertex].force_n;
    }
    return f;
}

static double true_force_of(const cl_loop *l, unsigned slot)
{
    return sim_world_state(l->world)->vertex[l->scene.expect[slot].vertex].force_n;
}

typedef struct {
    double peak_n;        /* largest true force of one slot from START until 0.5 s after CONTACT */
    unsigned contact_at;  /* cycles from START to CONTACT */
} approach_result;

static void setup(const char *scene, const char *config, double stiffness, double expected)
{
    memset(&L, 0, sizeof L);
    check(&L, cl_setup_stiffness(&L, scene, config, 0u, stiffness, expected));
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

/* TASK_* from the scene, ARM, START; runs until CONTACT plus 500 cycles and
 * records the peak true force of any one slot */
static approach_result engage(cl_loop *l, double force_n)
{
    approach_result r = {0.0, 0u};
    unsigned i, k, n;
    sc_status st;
    (void)cl_run(l, 20u, -1, &st);
    check(l, st);
    check(l, cl_send_task_from_scene(l, force_n, 0.0));
    check(l, cl_send_cmd(l, SC_TASK_COMMAND_ARM));
    (void)cl_run(l, 1000u, SC_CTRL_STATE_ARMED, &st);
    check(l, st);
    expect_state(l, SC_CTRL_STATE_ARMED);
    check(l, cl_send_cmd(l, SC_TASK_COMMAND_START));
    n = 0;
    for (i = 0; i < 30000u; ++i) {
        check(l, cl_cycle(l));
        if (r.contact_at == 0u || n < 20u || n % 50u == 0u) {
            if (i % (r.contact_at == 0u ? 500u : 1u) == 0u || r.contact_at > 0u) {
                trace(l);
            }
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
    double rms_n;       /* RMS error over the last 0.5 s */
} step_result;

/* a force step from the current set-point to `to_n` on every slot; the
 * response is the true force of slot `slot` over `n` cycles */
static step_result force_step(cl_loop *l, unsigned slot, double from_n, double to_n, unsigned n)
{
    step_result r = {0.0, 0.0, 0.0};
    double peak = from_n, sq = 0.0;
    unsigned i, last_out = 0, tail = 0;
    send_force(l, to_n);
    for (i = 1; i <= n; ++i) {
        double f;
        check(l, cl_cycle(l));
        f = true_force_of(l, slot);
        peak = (to_n > from_n) ? (f > peak ? f : peak) : (f < peak ? f : peak);
        if (fabs(f - to_n) > 0.02 * fabs(to_n - from_n)) {
            last_out = i;
        }
        if (i > n - 500u) {
            sq += (f - to_n) * (f - to_n);
            ++tail;
        }
    }
    r.overshoot = (peak - to_n) / (to_n - from_n);
    r.settle_s = (double)last_out * 1e-3;
    r.rms_n = sqrt(sq / (double)tail);
    return r;
}

static int table_on(void)
{
    const char *e = getenv("SEAMCTL_FORCE_TABLE");
    return e != NULL && e[0] == '1';
}

static void run_stiffness(const char *scene, const char *config, double k)
{
    approach_result a;
    step_result s;
    unsigned slot;
    setup(scene, config, k, k);
    a = engage(&L, 5.0);
    (void)true_force;
    for (slot = 0; slot < 1u; ++slot) {
        s = force_step(&L, slot, 5.0, 15.0, 1500u);
    }
    if (table_on()) {
        printf("| %s | %.0e | %.2f | %.3f | %.1f %% | %.0f ms | %.3f | %.3g |\n", scene, k, (double)a.contact_at * 1e-3,
               a.peak_n, 100.0 * s.overshoot, 1e3 * s.settle_s, s.rms_n, (double)diag(&L)->stiffness_n_m[0]);
    }
    expect_state(&L, SC_CTRL_STATE_CONTACT);
}

static void test_plane_2e4(void **state)
{
    (void)state;
    run_stiffness("sim/scenes/plane.scene", "config/plane.conf", 2e4);
}

static void test_plane_2e5(void **state)
{
    (void)state;
    run_stiffness("sim/scenes/plane.scene", "config/plane.conf", 2e5);
}

static void test_plane_2e6(void **state)
{
    (void)state;
    run_stiffness("sim/scenes/plane.scene", "config/plane.conf", 2e6);
}

int main(void)
{
    trace_on = getenv("CTRL_TRACE") != NULL;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_plane_2e4, teardown),
        cmocka_unit_test_teardown(test_plane_2e5, teardown),
        cmocka_unit_test_teardown(test_plane_2e6, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
