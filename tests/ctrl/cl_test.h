/*
 * The cmocka helpers of the in-process closed-loop tests
 * (test_force_loop.c, test_moving_force.c): one loop L per test file,
 * destroyed by `teardown`; a failed call or an unexpected state fails the
 * test with the loop's message. Include after <cmocka.h>.
 */
#ifndef SEAMCTL_TESTS_CTRL_CL_TEST_H
#define SEAMCTL_TESTS_CTRL_CL_TEST_H

#include <stdlib.h>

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

/** SEAMCTL_FORCE_TABLE=1: print the docs' table rows. */
static int table_on(void)
{
    const char *e = getenv("SEAMCTL_FORCE_TABLE");
    return e != NULL && e[0] == '1';
}

#endif /* SEAMCTL_TESTS_CTRL_CL_TEST_H */
