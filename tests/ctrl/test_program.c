/*
 * Task programs in closed loop (docs/controller.md, "Programs"): segments
 * loaded over the bus before START, checked at ARM with a named error per
 * field, run by the controller with the model following the made contacts.
 *
 * - the corner as a groove that ends in a wall: slide along the seam of the
 *   floor and wall_y (two contacts, Slide) until the third tip touches
 *   wall_x (MADE), turn about the base contact in the three-point model
 *   (Rot_i, CYCLES), slide back out until the wall contact is gone (LOST)
 *   and a little further (DISTANCE), then the program's end retracts.
 *   The simulator's true forces decide: the transition within 1 mm of
 *   travel of the true touch, no force above 1.5x its set-point, force RMS
 *   within 5 % in the steady segments, the model of each segment.
 * - every condition and action on the plate: DISTANCE -> NEXT, FORCE_ABOVE
 *   -> JUMP, CYCLES -> NEXT, RESIDUAL, DISTANCE -> FAULT (CONDITION).
 * - ARM refuses a bad program and names the field and the segment.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <cmocka.h>

#include "cl_test.h"
#include "task_msg.h"

/* basis columns: two-point (Roll, Pitch, Yaw, Slide), three-point (Slide_ij, Slide_ik, Rot_i) */
enum { SLIDE = 3, ROT_I = 2 };
/* the corner's slots (sim/scenes/corner.scene [expect]) */
enum { WALL_X = 0, FLOOR = 1, WALL_Y = 2 };

static void send(sc_proto_msg *m)
{
    check(&L, cl_task(&L, m));
}

static void send_program_len(unsigned n)
{
    sc_proto_msg m;
    task_msg_cmd(&m, SC_TASK_COMMAND_PROGRAM);
    m.u.task_cmd.arg = (uint8_t)n;
    send(&m);
}

/* TASK_MOTION of segment i: basis rate `col` = v */
static void send_segment_rate(unsigned i, unsigned col, double v)
{
    double val[6] = {0, 0, 0, 0, 0, 0};
    sc_proto_msg m;
    val[col] = v;
    task_msg_motion(&m, SC_MOTION_MODE_BASIS_RATES, 0u, (uint8_t)(1u << col), val);
    m.u.task_motion.segment = (uint8_t)(i + 1u);
    send(&m);
}

/* the world of `scene`, its task at force_n with approach `approach` (NULL:
 * the scene's), ready to take a program */
static void setup_task(const char *scene, const char *config, const cl_env *env, double force_n, const double *approach)
{
    setup_scene(scene, config, env, force_n);
    if (approach != NULL) {
        /* the same task along another approach (TASK_NORMAL and TASK_FORCE stay) */
        sc_proto_msg m;
        unsigned k, v = 0;
        for (k = 0; k < L.scene.expect_count; ++k) {
            v |= 1u << L.scene.expect[k].vertex;
        }
        task_msg_config(&m, (uint8_t)L.scene.expect_count, (uint8_t)v, 0u, SC_MOTION_MODE_BASIS_RATES, approach,
                        L.approach_speed_mps, 0.05, 40.0, 0.05);
        send(&m);
    }
}

static void arm_and_start(void)
{
    sc_status st;
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_ARM));
    (void)cl_run(&L, 1000u, SC_CTRL_STATE_ARMED, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_ARMED);
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_START));
}

static double dist3(const double a[3], const sc_real b[3])
{
    const double d[3] = {a[0] - (double)b[0], a[1] - (double)b[1], a[2] - (double)b[2]};
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/* per-segment statistics of the true forces of the held slots, after `settle` cycles in the segment */
typedef struct {
    double sum2[SC_CTRL_SLOTS];
    unsigned n;
} rms_acc;

/* The groove-into-wall program on surfaces of stiffness env (NULL: the scene's) */
static void groove_into_end_wall(const cl_env *env)
{
    /* along (0, -1, -1): the floor and wall_y are touched, wall_x is not */
    static const double approach[3] = {0.0, -0.70710678, -0.70710678};
    const double sp = 5.0, f2[3] = {5.0, 5.0, 5.0};
    const unsigned settle = 300u;
    sc_proto_msg m;
    sc_status st;
    unsigned seg = SC_CTRL_NO_SEGMENT, cycles_in = 0, k, last_model[4] = {0, 0, 0, 0};
    unsigned touch_cycle = 0, made_cycle = 0, lost_cycle = 0;
    double prev_tp[3] = {0, 0, 0}, path_since_touch = 0.0, peak[SC_CTRL_SLOTS] = {0, 0, 0};
    double path_at_lost_truth = -1.0, path = 0.0;
    rms_acc acc[4];
    memset(acc, 0, sizeof acc);
    setup_task("sim/scenes/corner.scene", "config/corner.conf", env, sp, approach);
    /* 0: two contacts held, Slide towards wall_x until its tip touches */
    task_msg_segment(&m, 0u, (1u << FLOOR) | (1u << WALL_Y), f2);
    task_msg_condition(&m, 0u, SC_COND_MADE, WALL_X, SC_THEN_NEXT, 0u, 0.0);
    task_msg_condition(&m, 1u, SC_COND_DISTANCE, 0u, SC_THEN_FAULT, 0u, 0.03);
    send(&m);
    send_segment_rate(0u, SLIDE, 0.01);
    /* 1: all three held, Rot_i for 0.6 s */
    task_msg_segment(&m, 1u, 7u, f2);
    task_msg_condition(&m, 0u, SC_COND_CYCLES, 0u, SC_THEN_NEXT, 0u, 600.0);
    send(&m);
    send_segment_rate(1u, ROT_I, 0.05);
    /* 2: back out along the seam until wall_x lets go */
    task_msg_segment(&m, 2u, (1u << FLOOR) | (1u << WALL_Y), f2);
    task_msg_condition(&m, 0u, SC_COND_LOST, WALL_X, SC_THEN_NEXT, 0u, 0.0);
    task_msg_condition(&m, 1u, SC_COND_CYCLES, 0u, SC_THEN_FAULT, 0u, 3000.0);
    send(&m);
    send_segment_rate(2u, SLIDE, -0.01);
    /* 3: 5 mm further, then the program's end */
    task_msg_segment(&m, 3u, (1u << FLOOR) | (1u << WALL_Y), f2);
    task_msg_condition(&m, 0u, SC_COND_DISTANCE, 0u, SC_THEN_NEXT, 0u, 0.005);
    send(&m);
    send_segment_rate(3u, SLIDE, -0.01);
    send_program_len(4u);
    arm_and_start();
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_CONTACT, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    for (k = 0; k < 3u; ++k) {
        prev_tp[k] = (double)diag(&L)->tool_point_base[k];
    }
    while (diag(&L)->state == SC_CTRL_STATE_CONTACT && L.cycles < 60000u) {
        const sc_ctrl_diag *d;
        double step;
        check(&L, cl_cycle(&L));
        d = diag(&L);
        step = dist3(prev_tp, d->tool_point_base);
        path += step;
        for (k = 0; k < 3u; ++k) {
            prev_tp[k] = (double)d->tool_point_base[k];
        }
        if (d->state != SC_CTRL_STATE_CONTACT) {
            break;
        }
        if (d->segment != seg) {
            if (seg == 0u) {
                made_cycle = L.cycles;
            }
            seg = d->segment;
            cycles_in = 0;
        }
        ++cycles_in;
        if (touch_cycle == 0u && true_force_of(&L, WALL_X) > 0.0) {
            touch_cycle = L.cycles;
        }
        if (touch_cycle != 0u && made_cycle == 0u) {
            path_since_touch += step;
        }
        if (seg == 2u && path_at_lost_truth < 0.0 && !(true_force_of(&L, WALL_X) > 0.0)) {
            path_at_lost_truth = path;
            lost_cycle = L.cycles;
        }
        if (seg < 4u) {
            last_model[seg] = d->model;
        }
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            const double f = true_force_of(&L, k);
            peak[k] = fmax(peak[k], f);
            if (seg < 4u && cycles_in > settle && ((d->hold >> k) & 1u)) {
                acc[seg].sum2[k] += (f - sp) * (f - sp);
            }
        }
        if (seg < 4u && cycles_in > settle) {
            ++acc[seg].n;
        }
    }
    if (table_on()) {
        printf("touch %u made %u (path %.3f mm) lost(truth) %u, peaks %.2f %.2f %.2f N, event 0x%02x\n", touch_cycle,
               made_cycle, 1e3 * path_since_touch, lost_cycle, peak[0], peak[1], peak[2], diag(&L)->segment_event);
        for (seg = 0; seg < 4u; ++seg) {
            printf("segment %u: model %u, rms", seg, last_model[seg]);
            for (k = 0; k < 3u; ++k) {
                printf(" %.2f%%", acc[seg].n ? 100.0 * sqrt(acc[seg].sum2[k] / acc[seg].n) / sp : 0.0);
            }
            printf(" over %u cycles\n", acc[seg].n);
        }
    }
    /* the program ran to its end: the last NEXT retracts, then IDLE */
    expect_state(&L, SC_CTRL_STATE_RETRACT);
    assert_int_equal(diag(&L)->fault, SC_CTRL_FAULT_NONE);
    assert_int_equal(diag(&L)->segment_event, SC_COND_DISTANCE | (0u << 4) | (SC_THEN_NEXT << 6));
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_IDLE, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_IDLE);
    /* the third contact where the geometry says: segment 1 within 1 mm of travel of the true touch */
    assert_true(touch_cycle > 0u && made_cycle >= touch_cycle);
    assert_true(path_since_touch <= 1e-3);
    /* the model followed the contacts: two, three, two (wall_x left in segment 2), two */
    assert_int_equal(last_model[0], 2);
    assert_int_equal(last_model[1], 3);
    assert_int_equal(last_model[3], 2);
    assert_true(lost_cycle > 0u);
    /* no force above 1.5x the set-point, at any transition */
    for (k = 0; k < SC_CTRL_SLOTS; ++k) {
        assert_true(peak[k] <= 1.5 * sp);
    }
    /* force RMS within 5 % of the set-point in the steady part of each segment, every held slot */
    for (seg = 0; seg < 4u; ++seg) {
        for (k = 0; k < SC_CTRL_SLOTS; ++k) {
            if (acc[seg].n > 0u && acc[seg].sum2[k] > 0.0) {
                assert_true(sqrt(acc[seg].sum2[k] / acc[seg].n) <= 0.05 * sp);
            }
        }
    }
    assert_true(acc[1].n > 200u);
}

static void test_groove_into_end_wall(void **state)
{
    (void)state;
    groove_into_end_wall(NULL);
}

/* the same program on 10x stiffer surfaces (the controller told) */
static void test_groove_into_end_wall_stiff(void **state)
{
    const cl_env env = {2e5, 2e5, -1.0, 0.0, 0.0};
    (void)state;
    groove_into_end_wall(&env);
}

/* Every condition kind and action on the plate (one contact): slide 5 mm
 * (DISTANCE -> NEXT), press to 8 N until the contact force passes 7.5 N
 * (FORCE_ABOVE on the slot -> JUMP 3), hold 200 cycles (CYCLES -> NEXT),
 * then a slide whose force along base -z (the environment pushes up: the
 * base force z) drops below 1 N never comes, the path condition faults
 * (DISTANCE -> FAULT: CONDITION). Segment 2 is jumped over. */
static void test_conditions_and_actions(void **state)
{
    static const double f5[3] = {5.0, 0.0, 0.0}, f8[3] = {8.0, 0.0, 0.0};
    sc_proto_msg m;
    sc_status st;
    unsigned seg = SC_CTRL_NO_SEGMENT, seen = 0, k, entered[5] = {0, 0, 0, 0, 0};
    double entry_tp[5][3], first_tp[3] = {0, 0, 0};
    (void)state;
    memset(entry_tp, 0, sizeof entry_tp);
    setup_task("sim/scenes/plane.scene", "config/plane.conf", NULL, 5.0, NULL);
    task_msg_segment(&m, 0u, 1u, f5);
    task_msg_condition(&m, 0u, SC_COND_LOST, 0u, SC_THEN_FAULT, 0u, 0.0);
    task_msg_condition(&m, 1u, SC_COND_DISTANCE, 0u, SC_THEN_NEXT, 0u, 0.005);
    send(&m);
    send_segment_rate(0u, 3u, 0.01); /* along the contact frame's x */
    task_msg_segment(&m, 1u, 1u, f8);
    task_msg_condition(&m, 0u, SC_COND_FORCE_ABOVE, SC_FORCE_AXIS_SLOT + 0u, SC_THEN_JUMP, 3u, 7.5);
    task_msg_condition(&m, 1u, SC_COND_CYCLES, 0u, SC_THEN_FAULT, 0u, 2000.0);
    send(&m);
    task_msg_segment(&m, 2u, 1u, f5); /* never entered */
    task_msg_condition(&m, 0u, SC_COND_CYCLES, 0u, SC_THEN_FAULT, 0u, 1.0);
    send(&m);
    task_msg_segment(&m, 3u, 1u, f8);
    task_msg_condition(&m, 0u, SC_COND_CYCLES, 0u, SC_THEN_NEXT, 0u, 200.0);
    send(&m);
    task_msg_segment(&m, 4u, 1u, f5);
    task_msg_condition(&m, 0u, SC_COND_FORCE_BELOW, 2u, SC_THEN_NEXT, 0u, 1.0); /* base force z: about +5 N */
    task_msg_condition(&m, 1u, SC_COND_DISTANCE, 0u, SC_THEN_FAULT, 0u, 0.003);
    send(&m);
    send_segment_rate(4u, 4u, 0.01); /* along the contact frame's y */
    send_program_len(5u);
    arm_and_start();
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_CONTACT, &st);
    check(&L, st);
    for (k = 0; k < 3u; ++k) {
        first_tp[k] = (double)diag(&L)->tool_point_base[k];
    }
    while (diag(&L)->state == SC_CTRL_STATE_CONTACT && L.cycles < 30000u) {
        const sc_ctrl_diag *d;
        check(&L, cl_cycle(&L));
        d = diag(&L);
        if (d->segment != seg && d->segment < 5u) {
            seg = d->segment;
            seen |= 1u << seg;
            entered[seg] = L.cycles;
            for (k = 0; k < 3u; ++k) {
                entry_tp[seg][k] = (double)d->tool_point_base[k];
            }
            if (seg == 3u) {
                /* FORCE_ABOVE acted in the cycle the slot's force passed 7.5 N */
                assert_true(d->force_n[0] >= 7.5);
                assert_int_equal(d->segment_event, SC_COND_FORCE_ABOVE | (0u << 4) | (SC_THEN_JUMP << 6));
            }
            if (seg == 4u) {
                assert_int_equal(d->segment_event, SC_COND_CYCLES | (0u << 4) | (SC_THEN_NEXT << 6));
                assert_int_equal(L.cycles - entered[3], 200u);
            }
        }
    }
    /* segments 0, 1, 3, 4 ran, 2 was jumped over */
    assert_int_equal(seen, (1u << 0) | (1u << 1) | (1u << 3) | (1u << 4));
    /* segment 1 began 5 mm (of path) after segment 0 did */
    {
        double d = 0.0;
        for (k = 0; k < 3u; ++k) {
            d += (entry_tp[1][k] - first_tp[k]) * (entry_tp[1][k] - first_tp[k]);
        }
        assert_true(fabs(sqrt(d) - 0.005) <= 0.0005);
    }
    /* the last segment's path condition faulted: CONDITION, the second condition */
    assert_int_equal(diag(&L)->state, SC_CTRL_STATE_FAULT);
    assert_int_equal(diag(&L)->fault, SC_CTRL_FAULT_CONDITION);
    assert_int_equal(diag(&L)->segment_event, SC_COND_DISTANCE | (1u << 4) | (SC_THEN_FAULT << 6));
    assert_true((double)diag(&L)->segment_path_m >= 0.003 && (double)diag(&L)->segment_path_m < 0.0035);
    /* RESET clears it (its cause is the event) */
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_RESET));
    (void)cl_run(&L, 10u, -1, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_IDLE);
    /* the same task again without a program (PROGRAM 0): no motion of the
     * last segment is left live, the tool holds still in contact */
    send_program_len(0u);
    arm_and_start();
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_CONTACT, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    (void)cl_run(&L, 300u, -1, &st);
    check(&L, st);
    for (k = 0; k < 3u; ++k) {
        first_tp[k] = (double)diag(&L)->tool_point_base[k];
    }
    (void)cl_run(&L, 300u, -1, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_int_equal(diag(&L)->segment, SC_CTRL_NO_SEGMENT);
    assert_true(dist3(first_tp, diag(&L)->tool_point_base) < 2e-4); /* 0.3 s at the last segment's 10 mm/s would be 3 mm */
}

/* One bad field of a program, loaded on the V-groove's task (two slots):
 * ARM refuses it with CONFIG, names the field and the segment. */
typedef struct {
    const char *what;
    unsigned len;                 /* PROGRAM's count */
    unsigned bad_seg;             /* the segment built wrong (len: every one below is built right) */
    unsigned error, error_seg;    /* expected program_error, program_error_segment */
} bad_case;

static void build_segment(unsigned i, const bad_case *b)
{
    static const double f[3] = {5.0, 5.0, 0.0};
    double force[3] = {5.0, 5.0, 0.0}, v[6] = {0, 0, 0, 0.01, 0, 0};
    uint8_t hold = 3u, mode = SC_MOTION_MODE_BASIS_RATES, slot = 0u, mask = 1u << 3;
    uint8_t kind = SC_COND_CYCLES, arg = 0u, action = SC_THEN_NEXT, target = 0u;
    double value = 100.0;
    sc_proto_msg m;
    const int bad = (i == b->bad_seg);
    (void)f;
    if (bad) {
        switch (b->error) {
        case SC_PROGRAM_SLOT: mode = SC_MOTION_MODE_LOCAL; slot = 2u; break;
        case SC_PROGRAM_MASK: mode = SC_MOTION_MODE_DISTANCES; mask = 0x10u; break;
        case SC_PROGRAM_HOLD: hold = 4u; break;
        case SC_PROGRAM_FORCE: force[1] = 45.0; break; /* the task's force_max is 40 N */
        case SC_PROGRAM_ARG: kind = SC_COND_MADE; arg = 2u; break;
        case SC_PROGRAM_TARGET: action = SC_THEN_JUMP; target = (uint8_t)b->len; break;
        case SC_PROGRAM_VALUE: value = 0.5; break; /* CYCLES must be whole */
        default: break;
        }
    }
    if (!(bad && b->error == SC_PROGRAM_MISSING)) {
        task_msg_segment(&m, (uint8_t)i, hold, force);
        task_msg_condition(&m, 0u, kind, arg, action, target, value);
        if (bad && b->error == SC_PROGRAM_ARG) {
            task_msg_condition(&m, 1u, SC_COND_FORCE_ABOVE, 7u, SC_THEN_NEXT, 0u, 1.0); /* axes 6, 7 do not exist */
            task_msg_condition(&m, 0u, SC_COND_NONE, 0u, 0u, 0u, 0.0);
        }
        send(&m);
    }
    task_msg_motion(&m, mode, slot, mask, v);
    m.u.task_motion.segment = (uint8_t)(i + 1u);
    send(&m);
}

static void test_program_checked_at_arm(void **state)
{
    static const bad_case C[] = {
        {"count above 16", 17u, 99u, SC_PROGRAM_LENGTH, SC_CTRL_NO_SEGMENT},
        {"segment without TASK_SEGMENT", 3u, 2u, SC_PROGRAM_MISSING, 2u},
        {"LOCAL slot the task lacks", 2u, 1u, SC_PROGRAM_SLOT, 1u},
        {"distance mask beyond d4", 2u, 0u, SC_PROGRAM_MASK, 0u},
        {"hold of slot 2", 2u, 1u, SC_PROGRAM_HOLD, 1u},
        {"set-point above force_max", 3u, 2u, SC_PROGRAM_FORCE, 2u},
        {"force axis 7", 2u, 1u, SC_PROGRAM_ARG, 1u},
        {"JUMP beyond the program", 2u, 0u, SC_PROGRAM_TARGET, 0u},
        {"CYCLES 0.5", 2u, 1u, SC_PROGRAM_VALUE, 1u},
        {"a good program", 2u, 99u, SC_PROGRAM_NONE, SC_CTRL_NO_SEGMENT},
    };
    sc_status st;
    unsigned c, i;
    (void)state;
    setup_task("sim/scenes/vgroove.scene", "config/vgroove.conf", NULL, 5.0, NULL);
    for (c = 0; c < sizeof C / sizeof C[0]; ++c) {
        const bad_case *b = &C[c];
        if (c > 0u) {
            check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_RESET));
            (void)cl_run(&L, 5u, -1, &st);
            check(&L, st);
            check(&L, cl_send_task_from_scene(&L, 5.0, 0.0)); /* TASK_CONFIG clears the program */
        }
        for (i = 0; i < b->len && i < SC_CTRL_SEGMENTS; ++i) {
            build_segment(i, b);
        }
        send_program_len(b->len);
        check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_ARM));
        (void)cl_run(&L, 5u, -1, &st);
        check(&L, st);
        if (b->error == SC_PROGRAM_NONE) {
            assert_int_not_equal(diag(&L)->state, SC_CTRL_STATE_FAULT);
        } else {
            if (diag(&L)->fault != SC_CTRL_FAULT_CONFIG) {
                fail_msg("%s: fault %s", b->what, sc_ctrl_fault_name(diag(&L)->fault));
            }
        }
        if (diag(&L)->program_error != b->error || diag(&L)->program_error_segment != b->error_seg) {
            fail_msg("%s: program_error %u segment %u, expected %u segment %u", b->what, diag(&L)->program_error,
                     diag(&L)->program_error_segment, b->error, b->error_seg);
        }
    }
    /* a program cannot change while moving: PROGRAM then is a COMMAND fault */
    check(&L, cl_send_cmd(&L, SC_TASK_COMMAND_START));
    (void)cl_run(&L, 20000u, SC_CTRL_STATE_CONTACT, &st);
    check(&L, st);
    expect_state(&L, SC_CTRL_STATE_CONTACT);
    assert_int_equal(diag(&L)->segment, 0u);
    send_program_len(1u);
    (void)cl_run(&L, 2u, -1, &st);
    check(&L, st);
    assert_int_equal(diag(&L)->fault, SC_CTRL_FAULT_COMMAND);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_groove_into_end_wall, teardown),
        cmocka_unit_test_teardown(test_groove_into_end_wall_stiff, teardown),
        cmocka_unit_test_teardown(test_conditions_and_actions, teardown),
        cmocka_unit_test_teardown(test_program_checked_at_arm, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
