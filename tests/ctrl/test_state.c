/*
 * The state machine's table (src/ctrl/state.c) on its own: the rows are
 * consistent (one next state per situation, FAULT entered only by a latch
 * and left only by RESET, every state reachable from IDLE), each action does
 * what docs/controller.md says, and the transition table in
 * docs/controller.md is the one this table renders.
 *
 *   test_state                 run the tests (from the repository root)
 *   test_state --print         print the table as docs/controller.md has it
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "../../src/ctrl/ctrl_internal.h"

#define N_STATES 6u
#define DOC_BEGIN "<!-- state-table:begin"
#define DOC_END "<!-- state-table:end -->"

/* The markdown table of the transitions (rows in table order). */
static size_t render(char *buf, size_t cap)
{
    unsigned n, i, s;
    const ctrl_transition *t = ctrl_transitions(&n);
    size_t len = 0;
    len += (size_t)snprintf(buf + len, cap - len, "| from | event | guard | next | action |\n|---|---|---|---|---|\n");
    for (i = 0; i < n && len < cap; ++i) {
        char from[96] = "";
        size_t fl = 0;
        for (s = 0; s < N_STATES; ++s) {
            if ((t[i].from_mask >> s) & 1u) {
                fl += (size_t)snprintf(from + fl, sizeof from - fl, "%s%s", fl ? ", " : "", sc_ctrl_state_name(s));
            }
        }
        len += (size_t)snprintf(buf + len, cap - len, "| %s | %s | %s | %s | %s%s%s%s |\n", from,
                                ctrl_event_name(t[i].event), ctrl_guard_name(t[i].guard), sc_ctrl_state_name(t[i].next),
                                ctrl_action_name(t[i].action), t[i].fault != SC_CTRL_FAULT_NONE ? " " : "",
                                t[i].fault != SC_CTRL_FAULT_NONE ? sc_ctrl_fault_name(t[i].fault) : "",
                                (t[i].action == CTRL_A_LATCH && t[i].fault == SC_CTRL_FAULT_NONE) ? " (the raised fault)"
                                                                                                  : "");
    }
    return len;
}

/* Can guards a and b hold at once? */
static int guards_overlap(unsigned a, unsigned b)
{
    if (a == CTRL_G_NONE || b == CTRL_G_NONE || a == b) {
        return 1;
    }
    if ((a == CTRL_G_TARING && b == CTRL_G_NOT_TARING) || (a == CTRL_G_NOT_TARING && b == CTRL_G_TARING)) {
        return 0;
    }
    {
        /* the pairs of guards that exclude each other */
        static const unsigned excl[][2] = {{CTRL_G_TARING, CTRL_G_NOT_TARING},
                                           {CTRL_G_SLOTS, CTRL_G_NO_SLOTS},
                                           {CTRL_G_CAUSE_GONE, CTRL_G_CAUSE_HELD},
                                           {CTRL_G_HOLD, CTRL_G_RETRACT},
                                           {CTRL_G_TIMED_OUT, CTRL_G_NOT_TIMED_OUT}};
        unsigned k;
        for (k = 0; k < sizeof excl / sizeof excl[0]; ++k) {
            if ((a == excl[k][0] && b == excl[k][1]) || (a == excl[k][1] && b == excl[k][0])) {
                return 0;
            }
        }
    }
    return 1;
}

/* No two rows for the same state and event whose guards can hold together:
 * the order of the rows never decides. */
static void test_rows_are_unambiguous(void **state)
{
    unsigned n, i, j;
    const ctrl_transition *t = ctrl_transitions(&n);
    (void)state;
    assert_true(n > 0u);
    for (i = 0; i < n; ++i) {
        assert_true(t[i].from_mask != 0u && t[i].from_mask < (1u << N_STATES));
        assert_true(t[i].event < CTRL_EV_COUNT && t[i].guard < CTRL_G_COUNT && t[i].action < CTRL_A_COUNT);
        assert_true(t[i].next < N_STATES);
        for (j = i + 1u; j < n; ++j) {
            if (t[i].event == t[j].event && (t[i].from_mask & t[j].from_mask) != 0u &&
                guards_overlap(t[i].guard, t[j].guard)) {
                print_error("rows %u and %u both apply to %s in state mask 0x%x\n", i, j, ctrl_event_name(t[i].event),
                            (unsigned)(t[i].from_mask & t[j].from_mask));
                fail();
            }
        }
    }
}

/* FAULT is entered only by latching a fault, and left only by a RESET
 * whose guard is "cause gone"; the other RESET row stays in FAULT. */
static void test_fault_is_latched(void **state)
{
    unsigned n, i, gone = 0, held = 0;
    const ctrl_transition *t = ctrl_transitions(&n);
    (void)state;
    for (i = 0; i < n; ++i) {
        if ((t[i].from_mask >> SC_CTRL_STATE_FAULT) & 1u) {
            assert_int_equal(t[i].from_mask, 1u << SC_CTRL_STATE_FAULT);
            assert_int_equal(t[i].event, CTRL_EV_RESET);
            if (t[i].guard == CTRL_G_CAUSE_GONE) {
                assert_int_equal(t[i].next, SC_CTRL_STATE_IDLE);
                assert_int_equal(t[i].action, CTRL_A_RESET_FAULT);
                ++gone;
            } else {
                assert_int_equal(t[i].guard, CTRL_G_CAUSE_HELD);
                assert_int_equal(t[i].next, SC_CTRL_STATE_FAULT);
                assert_int_equal(t[i].action, CTRL_A_REFUSE_RESET);
                ++held;
            }
        } else {
            assert_int_equal(t[i].next == SC_CTRL_STATE_FAULT, t[i].action == CTRL_A_LATCH);
        }
    }
    assert_true(gone == 1u && held == 1u);
}

/* An action raises at most one event (ARMED: a START that waited for the
 * tare), and that event's rows raise none: ctrl_fire() applies at most two
 * rows, with no recursion. */
static void test_chains_end(void **state)
{
    unsigned n, i, j;
    const ctrl_transition *t = ctrl_transitions(&n);
    (void)state;
    for (i = 0; i < n; ++i) {
        if (t[i].action != CTRL_A_ARMED) {
            continue;
        }
        for (j = 0; j < n; ++j) {
            if (t[j].event == CTRL_EV_START && ((t[j].from_mask >> t[i].next) & 1u)) {
                assert_int_not_equal(t[j].action, CTRL_A_ARMED);
            }
        }
    }
}

/* Every state is reachable from IDLE, and IDLE from every state. */
static void test_every_state_reachable(void **state)
{
    unsigned n, i, s, round;
    const ctrl_transition *t = ctrl_transitions(&n);
    unsigned reach = 1u << SC_CTRL_STATE_IDLE;
    (void)state;
    for (round = 0; round < N_STATES; ++round) {
        for (i = 0; i < n; ++i) {
            if ((t[i].from_mask & reach) != 0u) {
                reach |= 1u << t[i].next;
            }
        }
    }
    assert_int_equal(reach, (1u << N_STATES) - 1u);
    for (s = 0; s < N_STATES; ++s) {
        unsigned from = 1u << s;
        for (round = 0; round < N_STATES; ++round) {
            for (i = 0; i < n; ++i) {
                if ((t[i].from_mask & from) != 0u) {
                    from |= 1u << t[i].next;
                }
            }
        }
        assert_true((from >> SC_CTRL_STATE_IDLE) & 1u);
    }
}

static sc_ctrl C;

static void in_state(uint8_t s)
{
    memset(&C, 0, sizeof C);
    ctrl_state_init(&C);
    C.state = s; /* test hook: place the machine in a state */
}

/* The actions, on a bare controller. */
static void test_actions(void **state)
{
    (void)state;
    /* a fault latches, stops everything and keeps the first cause */
    in_state(SC_CTRL_STATE_CONTACT);
    C.qd_hold_radps[2] = (sc_real)0.3;
    C.enter_pending = 1;
    ctrl_fault(&C, SC_CTRL_FAULT_FORCE_LIMIT, SC_ERR_RANGE);
    assert_int_equal(C.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(C.fault, SC_CTRL_FAULT_FORCE_LIMIT);
    assert_int_equal(C.fault_status, SC_ERR_RANGE);
    assert_true(C.qd_hold_radps[2] == (sc_real)0 && C.enter_pending == 0);
    ctrl_fault(&C, SC_CTRL_FAULT_CRC, SC_ERR_CRC);
    assert_int_equal(C.fault, SC_CTRL_FAULT_FORCE_LIMIT);
    /* a later ABORT does not replace the first cause */
    ctrl_fire(&C, CTRL_EV_ABORT, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.fault, SC_CTRL_FAULT_FORCE_LIMIT);
    C.diag.crc_errors = 7;
    /* RESET is refused while the cause may hold: no fresh sensors ... */
    ctrl_fire(&C, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_FORCE_LIMIT);
    assert_int_equal(C.diag.reset_refused, SC_CTRL_FAULT_FORCE_LIMIT);
    /* ... or the last sensed step still saw the force above the limit */
    C.js_seen = 1;
    C.ft_seen = 1;
    C.causes = 1u << SC_CTRL_FAULT_FORCE_LIMIT;
    ctrl_fire(&C, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_FAULT);
    /* the cause gone: RESET clears the fault, the diagnostic counters stay */
    C.causes = 0u;
    ctrl_fire(&C, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_IDLE);
    assert_int_equal(C.fault, SC_CTRL_FAULT_NONE);
    assert_int_equal(C.diag.reset_refused, SC_CTRL_FAULT_NONE);
    assert_int_equal(C.diag.crc_errors, 7);
    /* an event fault (ABORTED) is reset at once */
    in_state(SC_CTRL_STATE_CONTACT);
    ctrl_fire(&C, CTRL_EV_ABORT, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.fault, SC_CTRL_FAULT_ABORTED);
    ctrl_fire(&C, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_IDLE);
    /* a task timeout: hold latches at once; retract retracts first */
    in_state(SC_CTRL_STATE_CONTACT);
    ctrl_fire(&C, CTRL_EV_TASK_TIMEOUT, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_TASK_TIMEOUT);
    in_state(SC_CTRL_STATE_APPROACH);
    C.params.task_timeout_retract = 1;
    ctrl_fire(&C, CTRL_EV_TASK_TIMEOUT, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_RETRACT && C.enter_pending == 1 && C.timeout_retract == 1);
    ctrl_fire(&C, CTRL_EV_RETRACTED, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_TASK_TIMEOUT && C.timeout_retract == 0);
    in_state(SC_CTRL_STATE_IDLE);
    /* ARM starts the tare; START waits for it; TARED arms and starts */
    ctrl_fire(&C, CTRL_EV_ARM, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_IDLE && C.taring == 1 && C.tare_count == 0u);
    ctrl_fire(&C, CTRL_EV_START, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_IDLE && C.start_pending == 1);
    C.n_slots = 2u;
    ctrl_fire(&C, CTRL_EV_TARED, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_APPROACH);
    assert_true(C.taring == 0 && C.start_pending == 0 && C.enter_pending == 1 && C.diag.tared == 1);
    /* a second START while moving is ignored; ALL_MADE enters CONTACT without an entry action */
    C.enter_pending = 0;
    ctrl_fire(&C, CTRL_EV_START, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_APPROACH);
    ctrl_fire(&C, CTRL_EV_ALL_MADE, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_CONTACT && C.enter_pending == 0);
    /* STOP retracts, RETRACTED ends in IDLE; START in RETRACT is a COMMAND fault */
    ctrl_fire(&C, CTRL_EV_STOP, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_RETRACT && C.enter_pending == 1);
    ctrl_fire(&C, CTRL_EV_START, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_COMMAND);
    in_state(SC_CTRL_STATE_RETRACT);
    ctrl_fire(&C, CTRL_EV_RETRACTED, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_IDLE);
    /* free motion starts in CONTACT; START without a tare is a COMMAND fault */
    in_state(SC_CTRL_STATE_ARMED);
    ctrl_fire(&C, CTRL_EV_START, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_CONTACT);
    in_state(SC_CTRL_STATE_IDLE);
    ctrl_fire(&C, CTRL_EV_START, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_COMMAND &&
                C.fault_status == SC_ERR_BAD_PARAM);
    /* editing the task disarms */
    in_state(SC_CTRL_STATE_ARMED);
    C.diag.tared = 1;
    ctrl_fire(&C, CTRL_EV_TASK_EDIT, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_IDLE && C.diag.tared == 0);
    /* ARM in FAULT is ignored */
    in_state(SC_CTRL_STATE_FAULT);
    C.fault = SC_CTRL_FAULT_CRC;
    ctrl_fire(&C, CTRL_EV_ARM, SC_CTRL_FAULT_NONE, SC_OK);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_CRC);
}

/* The authentication layer's hook: MAC and freshness rejects count in the
 * same window; the k-th latches, and RESET waits for the window to empty. */
static void test_reject_hook(void **state)
{
    (void)state;
    in_state(SC_CTRL_STATE_CONTACT);
    C.params.reject_window_max = 3u;
    C.params.reject_window_cycles = 100u;
    C.cycle = 10u;
    ctrl_reject(&C, 0x300u, SC_REJECT_MAC);
    C.cycle = 20u;
    ctrl_reject(&C, 0x340u, SC_REJECT_MAC);
    assert_int_equal(C.state, SC_CTRL_STATE_CONTACT);
    assert_int_equal(C.diag.rejects, 2u);
    assert_int_equal(C.diag.reject_id, 0x340u);
    assert_int_equal(C.diag.reject_reason, SC_REJECT_MAC);
    assert_int_equal(C.diag.crc_errors, 0u); /* not a CRC error */
    C.cycle = 30u;
    ctrl_reject(&C, 0x310u, SC_REJECT_FRESHNESS);
    assert_true(C.state == SC_CTRL_STATE_FAULT && C.fault == SC_CTRL_FAULT_CRC);
    assert_int_equal(ctrl_reject_window(&C), 3u);
    ctrl_fire(&C, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(C.diag.reset_refused, SC_CTRL_FAULT_CRC);
    C.cycle = 115u; /* the first one has left the window */
    assert_int_equal(ctrl_reject_window(&C), 2u);
    ctrl_fire(&C, CTRL_EV_RESET, SC_CTRL_FAULT_NONE, SC_OK);
    assert_int_equal(C.state, SC_CTRL_STATE_IDLE);
    assert_int_equal(C.diag.rejects, 3u); /* kept */
    /* an unknown reason counts as CRC; CLEAR_DIAG clears the totals, not the window */
    ctrl_reject(&C, 0x100u, 200u);
    assert_int_equal(C.diag.reject_reason, SC_REJECT_CRC);
    assert_int_equal(C.diag.crc_errors, 1u);
    ctrl_clear_diag(&C);
    assert_true(C.diag.rejects == 0u && C.diag.crc_errors == 0u && C.diag.reject_reason == SC_REJECT_NONE);
    assert_int_equal(ctrl_reject_window(&C), 3u);
    assert_int_equal(C.state, SC_CTRL_STATE_FAULT); /* that fourth one filled the window again */
}

static char *read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (f == NULL) {
        return NULL;
    }
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    buf = malloc((size_t)n + 1u);
    if (buf != NULL && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    if (buf != NULL) {
        buf[n] = '\0';
    }
    fclose(f);
    return buf;
}

/* docs/controller.md carries exactly the rendered table between its markers. */
static void test_docs_table(void **state)
{
    static char want[8192];
    const char *path = getenv("SC_CONTROLLER_DOC") ? getenv("SC_CONTROLLER_DOC") : "docs/controller.md";
    char *doc = read_file(path);
    const char *b, *e;
    (void)state;
    if (doc == NULL) {
        print_error("cannot read %s (run from the repository root, or set SC_CONTROLLER_DOC)\n", path);
        fail();
    }
    render(want, sizeof want);
    b = strstr(doc, DOC_BEGIN);
    b = (b != NULL) ? strstr(b, "-->\n") : NULL;
    e = (b != NULL) ? strstr(b, DOC_END) : NULL;
    if (b == NULL || e == NULL) {
        print_error("%s: no '%s ... %s' block\n", path, DOC_BEGIN, DOC_END);
        free(doc);
        fail();
    }
    b += 4;
    if ((size_t)(e - b) != strlen(want) || strncmp(b, want, strlen(want)) != 0) {
        print_error("%s: the transition table differs from src/ctrl/state.c; replace the block with the output of "
                    "build/tests/ctrl/test_state --print:\n%s",
                    path, want);
        free(doc);
        fail();
    }
    free(doc);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rows_are_unambiguous),
        cmocka_unit_test(test_fault_is_latched),
        cmocka_unit_test(test_chains_end),
        cmocka_unit_test(test_every_state_reachable),
        cmocka_unit_test(test_actions),
        cmocka_unit_test(test_reject_hook),
        cmocka_unit_test(test_docs_table),
    };
    if (argc == 2 && strcmp(argv[1], "--print") == 0) {
        static char buf[8192];
        render(buf, sizeof buf);
        fputs(buf, stdout);
        return 0;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
