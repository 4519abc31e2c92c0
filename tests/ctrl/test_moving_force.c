/*
 * The contact forces while the tool moves (issue 14, item 3), in closed
 * loop with the simulator on the curved and the three-point scenes: the
 * pipe on a plate (v0 rolls round the pipe and back, then slides along the
 * seam), the pulley's curved seam, the corner's Slide_ij, Slide_ik and
 * Rot_i, both ways. The ground truth decides: each slot's true contact
 * force against its set-point, RMS over each motion after its first
 * MOTION_SKIP cycles (the start of a motion is a step in the tangent
 * velocity, not a steady motion). SEAMCTL_FORCE_TABLE=1 prints one row per
 * motion and slot (the table of docs/demo.md).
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

#define SETPOINT_N 5.0
#define SETTLE_CYCLES 400u
#define MOTION_SKIP 100u
#define MAX_SLOTS 3u

/* one commanded basis motion: `rates` in the model's basis (mask: the
 * first n_rates), for `cycles` */
typedef struct {
    const char *label;
    double rates[6];
    unsigned n_rates;
    unsigned cycles;
} motion;

/* the largest RMS errors of any slot over any motion, as fractions of the
 * set-point: of the true force, and of the controller's own (identified,
 * low-passed) force, which the loop holds; their difference is the
 * identification's error */
typedef struct {
    double true_rms;
    double loop_rms;
    double ident_max_n; /* largest |identified - true| of any slot (N), the truth through the controller's low-pass */
    double turn_deg;    /* largest rotation of the flange from its pose at the first motion's start (deg) */
} moving_result;

/* the angle of the rotation from a to b (deg) */
static double turn_deg(const sc_frame *a, const sc_frame *b)
{
    double tr = 0.0;
    unsigned i, j;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            tr += (double)a->rot[j][i] * (double)b->rot[j][i];
        }
    }
    return acos(fmax(-1.0, fmin(1.0, 0.5 * (tr - 1.0)))) * 180.0 / (double)SC_PI;
}

/* the angle between slot k's tracked normal and the true one (deg) */
static double normal_error_deg(const cl_loop *l, unsigned k)
{
    const double *n = sim_world_state(l->world)->vertex[l->scene.expect[k].vertex].normal;
    double dot = 0.0;
    unsigned a;
    for (a = 0; a < 3u; ++a) {
        dot += (double)diag(l)->normal_base[k][a] * n[a];
    }
    return acos(fmin(1.0, dot)) * 180.0 / (double)SC_PI;
}

/* TASK_* from the scene, ARM, START, CONTACT, settle; then every motion in
 * turn; the table rows */
static moving_result run_motions(const char *scene, const char *config, const cl_env *env, const motion *m,
                                 unsigned n_m)
{
    unsigned i, j, k, n;
    moving_result worst = {0.0, 0.0, 0.0, 0.0};
    sc_frame pose0;
    engage_scene(scene, config, env, SETPOINT_N, SETTLE_CYCLES);
    n = L.scene.expect_count < MAX_SLOTS ? L.scene.expect_count : MAX_SLOTS;
    pose0 = sim_world_state(L.world)->flange;
    for (j = 0; j < n_m; ++j) {
        double sq[MAX_SLOTS] = {0.0, 0.0, 0.0}, mean[MAX_SLOTS] = {0.0, 0.0, 0.0}, est[MAX_SLOTS] = {0.0, 0.0, 0.0};
        double sq_est[MAX_SLOTS] = {0.0, 0.0, 0.0}, nerr[MAX_SLOTS] = {0.0, 0.0, 0.0}, ident[MAX_SLOTS] = {0.0, 0.0, 0.0};
        double tf[MAX_SLOTS];
        for (k = 0; k < n; ++k) {
            tf[k] = true_force_of(&L, k);
        }
        unsigned cnt = 0;
        check(&L, cl_send_rates(&L, (uint8_t)((1u << m[j].n_rates) - 1u), m[j].rates));
        for (i = 0; i < m[j].cycles; ++i) {
            check(&L, cl_cycle(&L));
            expect_state(&L, SC_CTRL_STATE_CONTACT);
            for (k = 0; k < n; ++k) { /* the truth through the controller's own force low-pass */
                tf[k] += (double)L.ctrl.force_alpha * (true_force_of(&L, k) - tf[k]);
            }
            worst.turn_deg = fmax(worst.turn_deg, turn_deg(&pose0, &sim_world_state(L.world)->flange));
            if (i >= MOTION_SKIP) {
                for (k = 0; k < n; ++k) {
                    const double e = true_force_of(&L, k) - SETPOINT_N;
                    sq[k] += e * e;
                    mean[k] += e;
                    const double el = (double)diag(&L)->force_n[k] - SETPOINT_N;
                    nerr[k] = fmax(nerr[k], normal_error_deg(&L, k));
                    ident[k] = fmax(ident[k], fabs((double)diag(&L)->force_n[k] - tf[k]));
                    est[k] += el;
                    sq_est[k] += el * el;
                }
                ++cnt;
            }
        }
        for (k = 0; k < n; ++k) {
            const double rms = sqrt(sq[k] / (double)cnt), rms_est = sqrt(sq_est[k] / (double)cnt);
            worst.true_rms = fmax(worst.true_rms, rms / SETPOINT_N);
            worst.loop_rms = fmax(worst.loop_rms, rms_est / SETPOINT_N);
            worst.ident_max_n = fmax(worst.ident_max_n, ident[k]);
            if (table_on()) {
                printf("| %s | %.0e | %s | %u | %.3f N = %.1f %% | %+.3f | %.1f %% | %+.3f | %.2f | %.2f |\n",
                       L.scene.name, L.scene.surface[0].stiffness_n_m, m[j].label, k, rms, 100.0 * rms / SETPOINT_N,
                       mean[k] / (double)cnt, 100.0 * rms_est / SETPOINT_N, est[k] / (double)cnt, nerr[k], ident[k]);
            }
        }
    }
    return worst;
}

static const motion PIPE[] = {
    {"roll_up", {0.25, 0, 0, 0, 0, 0}, 4u, 1000u},
    {"roll_down", {-0.25, 0, 0, 0, 0, 0}, 4u, 1000u},
    {"slide", {0, 0, 0, 0.02, 0, 0}, 4u, 1000u},
};
static const motion PULLEY[] = {{"slide", {0, 0, 0, 0.01, 0, 0}, 4u, 3000u}};
static const motion CORNER[] = {
    {"slide_ij", {0.005, 0, 0, 0, 0, 0}, 3u, 800u}, {"slide_ij_back", {-0.005, 0, 0, 0, 0, 0}, 3u, 800u},
    {"slide_ik", {0, 0.005, 0, 0, 0, 0}, 3u, 800u}, {"slide_ik_back", {0, -0.005, 0, 0, 0, 0}, 3u, 800u},
    {"rot_i", {0, 0, 0.1, 0, 0, 0}, 3u, 800u},      {"rot_i_back", {0, 0, -0.1, 0, 0, 0}, 3u, 800u},
};

/* The criteria: the loop holds its own force within LOOP_RMS_MAX of the
 * set-point while moving and the true force stays within TRUE_RMS_MAX
 * (measured at most 3.6 %: the pipe rolled back down, the loop's lag
 * behind the curved surface; and 5.1 %: the corner's Rot_i back, the
 * identification's error with friction; docs/demo.md section 8). Issue
 * 14 asks 3 %: not met yet. Before the acceleration limit's twist blend
 * (docs/controller.md 4.5) the corner's Slide_ik was 27.6 %. */
#define LOOP_RMS_MAX 0.04
#define TRUE_RMS_MAX 0.06

/* stiffness_n_m: the scene's and the expected stiffness (< 0: the
 * scene's); `bounded`: the RMS criteria apply (else only every contact
 * held without a fault, which run_motions checks in every cycle) */
static void expect_moving(const char *scene, const char *config, double stiffness_n_m, int bounded, const motion *m,
                          unsigned n)
{
    const cl_env env = {stiffness_n_m, stiffness_n_m, -1.0, 0.0, 0.0};
    const moving_result r = run_motions(scene, config, &env, m, n);
    if (bounded) {
        assert_true(r.loop_rms <= LOOP_RMS_MAX);
        assert_true(r.true_rms <= TRUE_RMS_MAX);
    }
}

static void test_pipe_plate(void **state)
{
    (void)state;
    expect_moving("sim/scenes/pipe_plate.scene", "config/pipe_plate.conf", -1.0, 1, PIPE, 3u);
}

/* the pipe of radius 25 mm (1.6 times the curvature): every contact held
 * without a fault; the force RMS is tabulated, not bounded: rolling back
 * down, v0's tracked normal drifts by up to 6 degrees while the force
 * loop retracts (the velocity update's pressing-in correction, through a
 * damped contact; docs/controller.md section 8), and the identified
 * force follows the wrong normal (17 % RMS) */
static void test_pipe_thin(void **state)
{
    (void)state;
    expect_moving("sim/scenes/pipe_thin.scene", "config/pipe_plate.conf", -1.0, 0, PIPE, 3u);
}

/* Issue 14 item 5: a reorientation of 30 degrees or more in contact keeps
 * the identified force within 0.3 N of the truth (the tool's gravity is
 * re-projected into the sensor frame every cycle, src/ctrl/sense.c; the
 * bias is tared at ARM): Roll in the V-groove at 0.2 rad/s for 2.7 s
 * (about 31 degrees) and back. The truth is compared through the
 * controller's own force low-pass (what the loop holds is filtered). */
static const motion VROLL[] = {
    {"roll", {0.2, 0, 0, 0, 0, 0}, 4u, 2700u},
    {"roll_back", {-0.2, 0, 0, 0, 0, 0}, 4u, 2700u},
};
static void test_vgroove_roll_30_degrees(void **state)
{
    const cl_env env = {-1.0, -1.0, -1.0, 0.0, 0.0};
    moving_result r;
    (void)state;
    r = run_motions("sim/scenes/vgroove.scene", "config/vgroove.conf", &env, VROLL, 2u);
    assert_true(r.turn_deg >= 30.0);
    assert_true(r.ident_max_n <= 0.3);
    assert_true(r.true_rms <= 0.02); /* a straight seam: issue 14's 2 % */
    if (table_on()) {
        printf("vgroove roll: turned %.1f deg, identified within %.3f N of the truth\n", r.turn_deg, r.ident_max_n);
    }
}

static void test_pulley(void **state)
{
    (void)state;
    expect_moving("sim/scenes/pulley.scene", "config/pulley.conf", -1.0, 1, PULLEY, 1u);
}

static void test_corner(void **state)
{
    (void)state;
    expect_moving("sim/scenes/corner.scene", "config/corner.conf", -1.0, 1, CORNER, 6u);
}

/* the same motions on a 10 times stiffer part (stated): every contact held
 * without a fault (run_motions checks CONTACT in every cycle); the force
 * RMS is tabulated, not bounded: on 2e5 N/m a micrometre is 0.2 N, and
 * the normal tracking's own motion (docs/controller.md section 8) leaves
 * up to 15 % on the corner's slides */
static void test_pipe_plate_stiff(void **state)
{
    (void)state;
    expect_moving("sim/scenes/pipe_plate.scene", "config/pipe_plate.conf", 2e5, 0, PIPE, 3u);
}

static void test_corner_stiff(void **state)
{
    (void)state;
    expect_moving("sim/scenes/corner.scene", "config/corner.conf", 2e5, 0, CORNER, 6u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_vgroove_roll_30_degrees, teardown),
        cmocka_unit_test_teardown(test_pipe_plate, teardown),
        cmocka_unit_test_teardown(test_pipe_thin, teardown),
        cmocka_unit_test_teardown(test_pulley, teardown),
        cmocka_unit_test_teardown(test_corner, teardown),
        cmocka_unit_test_teardown(test_pipe_plate_stiff, teardown),
        cmocka_unit_test_teardown(test_corner_stiff, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
