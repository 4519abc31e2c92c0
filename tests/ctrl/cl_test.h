/*
 * The cmocka helpers of the in-process closed-loop tests
 * (test_force_loop.c, test_moving_force.c): one loop L per test file,
 * destroyed by `teardown`; a failed call or an unexpected state fails the
 * test with the loop's message. Include after <cmocka.h>.
 */
#ifndef SEAMCTL_TESTS_CTRL_CL_TEST_H
#define SEAMCTL_TESTS_CTRL_CL_TEST_H

#include <stdlib.h>
#include <string.h>

#include "closed_loop.h"

static cl_loop L;

/** cmocka teardown: destroy L's world. */
static int teardown(void **state)
{
    (void)state;
    cl_destroy(&L);
    return 0;
}

/** Fail the test with the loop's message unless st is SC_OK. */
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

/** Fail unless the controller is in `state` (the message names the fault). */
static void expect_state(const cl_loop *l, unsigned state)
{
    const sc_ctrl_diag *d = diag(l);
    if (d->state != state) {
        fail_msg("cycle %u: state %s, fault %s (%s), expected %s", l->cycles, sc_ctrl_state_name(d->state),
                 sc_ctrl_fault_name(d->fault), sc_status_name(d->fault_status), sc_ctrl_state_name(state));
    }
}

/** The simulator's true normal force of the scene's expected contact `slot` (N). */
static double true_force_of(const cl_loop *l, unsigned slot)
{
    return sim_world_state(l->world)->vertex[l->scene.expect[slot].vertex].force_n;
}

/** Into L: the world of `scene` with `config` in `env` (NULL: cl_setup's),
 *  20 cycles, then TASK_* from the scene at force_n per slot (not armed). */
static inline void setup_scene(const char *scene, const char *config, const cl_env *env, double force_n)
{
    sc_status st;
    memset(&L, 0, sizeof L);
    check(&L, env != NULL ? cl_setup_env(&L, scene, config, 0u, env) : cl_setup(&L, scene, config));
    (void)cl_run(&L, 20u, -1, &st);
    check(&L, st);
    check(&L, cl_send_task_from_scene(&L, force_n, 0.0));
}

/** setup_scene(), then ARM, START, CONTACT and `settle` cycles; fails the
 *  test unless every step is reached. */
static inline void engage_scene(const char *scene, const char *config, const cl_env *env, double force_n,
                                unsigned settle)
{
    sc_status st;
    setup_scene(scene, config, env, force_n);
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_ARM));
    (void)cl_run(&L, 1000u, SC_CTRL_STATE_ARMED, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_ARMED);
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_START));
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_CONTACT, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    (void)cl_run(&L, settle, -1, &st);
    check(&L, st);
}

/** SEAMCTL_FORCE_TABLE=1: print the docs' table rows. */
static int table_on(void)
{
    const char *e = getenv("SEAMCTL_FORCE_TABLE");
    return e != NULL && e[0] == '1';
}

#endif /* SEAMCTL_TESTS_CTRL_CL_TEST_H */
