/* The simulated arm against first principles: forward kinematics, velocity
 * integration, static loads on the sensor and the drives, the contact force
 * the stiffness implies, the expected contacts of every scene, joint limits. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "seamctl/kinematics.h"
#include "harness.h"
#include "simmath.h"

static sim_scene scene;

/* A scene with nothing near the tool: a plane 1 m below the base. */
static void free_scene(const char *tool, const char *orientation)
{
    char text[2048], msg[1024];
    snprintf(text, sizeof text,
             "[scene]\nname = free\ntool = %s\n"
             "[start]\nposition_m = -0.45 -0.13 0.3\n%s\n"
             "[surface.far]\ntype = plane\npoint_m = 0 0 -1\nnormal = 0 0 1\n",
             h_path(tool), orientation);
    if (h_scene_from_text(text, &scene, msg, sizeof msg) != SC_OK) {
        fail_msg("%s", msg);
    }
}

static double rot_err(const double a[3][3], const double b[3][3])
{
    double e = 0.0;
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            e = fmax(e, fabs(a[i][j] - b[i][j]));
        }
    }
    return e;
}

static void check_fk(const sim_world *w)
{
    const sim_state *s = sim_world_state(w);
    sc_frame fk;
    assert_int_equal(sc_kin_fk(sim_world_arm(w), s->q_rad, &fk, NULL), SC_OK);
    assert_true(h_dist3(fk.origin, s->flange.origin) < 1e-6);
    assert_true(rot_err(SM_C(fk.rot), SM_C(s->flange.rot)) < 1e-6);
}

/* The simulated flange pose is sc_kin_fk(q) of the reported encoder angles,
 * at the start of every scene and during a motion of all six joints. */
static void test_flange_matches_fk(void **state)
{
    static const char *const names[] = {"plane", "vgroove", "pipe_plate", "pulley", "corner"};
    const double qd[6] = {0.2, -0.15, 0.25, 0.4, -0.3, 0.5};
    sim_world *w;
    char msg[512];
    unsigned i, n;
    (void)state;
    for (i = 0; i < 5u; ++i) {
        h_load_scene(names[i], &scene, 1);
        assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
        check_fk(w);
        sim_world_destroy(w);
    }
    free_scene("sim/tools/fork2.tool", "rpy_deg = 180 0 90");
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    sim_world_command(w, qd);
    for (n = 0; n < 2000u; ++n) {
        sim_world_step(w);
        if (n % 100u == 0u) {
            check_fk(w);
        }
    }
    check_fk(w);
    sim_world_destroy(w);
}

/* A commanded joint velocity integrates to the expected angle. The first
 * step is torque limited (reaching the speed within one 1 ms step would need
 * more than the joints' torque), so the angle is measured from step 100. */
static void test_velocity_integrates(void **state)
{
    const double qd[6] = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
    double q0[6];
    sim_world *w;
    char msg[512];
    unsigned i, n;
    (void)state;
    free_scene("sim/tools/probe.tool", "rpy_deg = 180 0 90");
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    sim_world_command(w, qd);
    sim_world_step(w);
    assert_true((sim_world_state(w)->limit_flags & SIM_LIMIT_TORQUE) != 0u);
    for (n = 1; n < 100u; ++n) {
        sim_world_step(w);
    }
    memcpy(q0, sim_world_state(w)->q_rad, sizeof q0);
    for (n = 0; n < 500u; ++n) {
        sim_world_step(w);
    }
    for (i = 0; i < 6u; ++i) {
        const sim_state *s = sim_world_state(w);
        const double expect = q0[i] + qd[i] * 500.0 * scene.step_s;
        assert_true(fabs(s->q_rad[i] - expect) < 1e-6);
        assert_true(fabs(s->qd_rad_s[i] - qd[i]) < 1e-6);
    }
    assert_int_equal(sim_world_state(w)->step, 600);
    assert_int_equal(sim_world_state(w)->limit_flags & SIM_LIMIT_TORQUE, 0);
    sim_world_destroy(w);
}

/* The wrench the hanging tool exerts on the sensor is its weight, in the
 * sensor frame, with the moment about the sensor origin; two orientations,
 * a tool with an off-axis centre of mass and a rotated sensor frame. */
static void test_resting_load(void **state)
{
    static const char *const orient[] = {"rpy_deg = 180 0 90", "z_axis = 1 0.3 -1\nx_axis = 0 1 0"};
    unsigned k;
    (void)state;
    for (k = 0; k < 2u; ++k) {
        sim_world *w;
        char msg[512];
        const sim_state *s;
        double c[3], lever[3], fw[3], mw[3], fs[3], ms[3];
        unsigned i, n;
        const double zero[6] = {0, 0, 0, 0, 0, 0};
        free_scene("tests/sim/tools/offset.tool", orient[k]);
        scene.sensor.noise_force_n = 0.0;
        scene.sensor.noise_torque_nm = 0.0;
        assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
        sim_world_command(w, zero);
        for (n = 0; n < 300u; ++n) {
            sim_world_step(w);
        }
        s = sim_world_state(w);
        /* expected, from the tool file and the reported flange pose */
        sc_frame_point(&s->flange, scene.tool.com_m, c);
        sc_v3_sub(c, s->sensor.origin, lever);
        fw[0] = 0.0;
        fw[1] = 0.0;
        fw[2] = -scene.tool.mass_kg * 9.81;
        sc_v3_cross(lever, fw, mw);
        sc_m3_tmul_v(SM_C(s->sensor.rot), fw, fs);
        sc_m3_tmul_v(SM_C(s->sensor.rot), mw, ms);
        for (i = 0; i < 3u; ++i) {
            assert_true(fabs(s->wrench_true[i] - fs[i]) < 1e-6);
            assert_true(fabs(s->wrench_true[i + 3u] - ms[i]) < 1e-7);
            assert_true(fabs(s->wrench_meas[i] - s->wrench_true[i]) < 1e-12);
        }
        /* the sensor frame is the flange frame times the tool file's offset */
        {
            sc_frame expect;
            sc_frame_compose(&s->flange, &scene.tool.sensor, &expect);
            assert_true(h_dist3(expect.origin, s->sensor.origin) < 1e-12);
        }
        sim_world_destroy(w);
    }
}

/* At rest the drives hold gravity: tau_j = -z_j . sum_{bodies after j} (c_i - o_j) x m_i g. */
static void test_static_joint_torques(void **state)
{
    sim_world *w;
    char msg[512];
    const sim_state *s;
    const sc_arm *arm;
    sc_frame links[6], flange;
    double coms[7][3], mass[7];
    const double g[3] = {0.0, 0.0, -9.81}, zero[6] = {0, 0, 0, 0, 0, 0};
    unsigned i, j, n;
    (void)state;
    free_scene("tests/sim/tools/offset.tool", "z_axis = 1 0.3 -1\nx_axis = 0 1 0");
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    sim_world_command(w, zero);
    for (n = 0; n < 200u; ++n) {
        sim_world_step(w);
    }
    s = sim_world_state(w);
    arm = sim_world_arm(w);
    assert_int_equal(sc_kin_fk(arm, s->q_rad, &flange, links), SC_OK);
    for (i = 0; i < 6u; ++i) {
        sc_frame_point(&links[i], arm->com_m[i], coms[i]);
        mass[i] = arm->mass_kg[i];
    }
    sc_frame_point(&flange, scene.tool.com_m, coms[6]);
    mass[6] = scene.tool.mass_kg;
    for (j = 0; j < 6u; ++j) {
        const double o[3] = {j == 0u ? 0.0 : links[j - 1u].origin[0], j == 0u ? 0.0 : links[j - 1u].origin[1],
                             j == 0u ? 0.0 : links[j - 1u].origin[2]};
        const double z[3] = {j == 0u ? 0.0 : links[j - 1u].rot[0][2], j == 0u ? 0.0 : links[j - 1u].rot[1][2],
                             j == 0u ? 1.0 : links[j - 1u].rot[2][2]};
        double tau = 0.0;
        for (i = j; i < 7u; ++i) {
            double r[3], f[3], m[3];
            sc_v3_sub(coms[i], o, r);
            f[0] = mass[i] * g[0];
            f[1] = mass[i] * g[1];
            f[2] = mass[i] * g[2];
            sc_v3_cross(r, f, m);
            tau -= sc_v3_dot(z, m);
        }
        assert_true(fabs(s->tau_nm[j] - tau) < 1e-6);
    }
    assert_true(fabs(s->tau_nm[0]) < 1e-6); /* vertical axis: gravity has no moment about it */
    sim_world_destroy(w);
}

/* Pressing the probe onto the plate with a known velocity profile: at
 * equilibrium the force is k times the penetration; while pressing at v it
 * is k delta + c v; the sensor sees tool weight plus contact force. */
static void test_press_force(void **state)
{
    const double v = 0.005, delta = 0.001;
    const double zero[6] = {0, 0, 0, 0, 0, 0};
    sim_world *w;
    char msg[512];
    const sim_state *s;
    double gap, k, c, fw[3];
    unsigned n, steps;
    (void)state;
    h_load_scene("plane", &scene, 1);
    scene.surface[0].friction = 0.15;
    k = scene.surface[0].stiffness_n_m;
    c = scene.surface[0].damping_n_s_m;
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    gap = sim_world_state(w)->vertex[0].distance_m;
    assert_true(fabs(gap - 0.010) < 1e-9);
    assert_false(sim_world_state(w)->vertex[0].contact);
    steps = (unsigned)lround((gap + delta) / v / scene.step_s);
    for (n = 0; n < steps; ++n) {
        const double down[3] = {0.0, 0.0, -v};
        double qd[6];
        h_tool_rates(w, down, qd);
        sim_world_command(w, qd);
        sim_world_step(w);
    }
    s = sim_world_state(w);
    assert_true(s->vertex[0].contact);
    {
        /* while moving: spring plus damper (the step's penetration rate is v) */
        const double pen = -s->vertex[0].distance_m;
        assert_true(fabs(s->vertex[0].force_n - (k * pen + c * v)) < 0.02 * (k * pen + c * v));
    }
    sim_world_command(w, zero);
    for (n = 0; n < 500u; ++n) {
        sim_world_step(w);
    }
    s = sim_world_state(w);
    {
        const double pen = -s->vertex[0].distance_m;
        assert_true(fabs(pen - delta) < 2e-6);
        assert_true(fabs(s->vertex[0].force_n - k * pen) < 1e-3 * k * pen);
        /* contact normal and point of the plate */
        assert_true(fabs(s->vertex[0].normal[2] - 1.0) < 1e-12);
        assert_true(fabs(s->vertex[0].point[2] - 0.10) < 1e-12);
    }
    /* sensor, rotated to the base frame: weight plus the contact force */
    sc_m3_mul_v(SM_C(s->sensor.rot), s->wrench_true, fw);
    assert_true(fabs(fw[0]) < 1e-3);
    assert_true(fabs(fw[1]) < 1e-3);
    assert_true(fabs(fw[2] - (s->vertex[0].force_n - scene.tool.mass_kg * 9.81)) < 1e-3);
    sim_world_destroy(w);
}

/* Approach each scene along its approach direction: exactly the expected
 * vertices touch exactly the expected surfaces, and each reported contact
 * normal is the finite-difference gradient of the surface's implicit
 * function at the reported point (which lies on the surface). */
static void check_expected_contacts(void)
{
    sim_world *w;
    char msg[512];
    const sim_state *s;
    unsigned i, v, used;
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    for (v = 0; v < scene.tool.vertex_count; ++v) {
        assert_false(sim_world_state(w)->vertex[v].contact);
    }
    used = h_approach(w, 0.005, 5.0, 12000u, 100u);
    assert_true(used < 12000u);
    s = sim_world_state(w);
    for (v = 0; v < scene.tool.vertex_count; ++v) {
        const sim_vertex_truth *t = &s->vertex[v];
        int expected = -1;
        for (i = 0; i < scene.expect_count; ++i) {
            if (scene.expect[i].vertex == v) {
                expected = (int)scene.expect[i].surface;
            }
        }
        if (expected < 0) {
            assert_false(t->contact);
            continue;
        }
        if (!t->contact || t->surface != expected || t->others != 0u) {
            fail_msg("%s: vertex %u: contact %d surface %d others %u (expected %s)", scene.name, v, t->contact,
                     t->surface, t->others, scene.surface[expected].name);
        }
        assert_true(t->force_n > 1.0);
        {
            const sim_surface *sf = &scene.surface[t->surface];
            double g[3];
            h_fd_gradient(h_surface_implicit, sf, t->point, g);
            (void)sv_normalize(g);
            assert_true(fabs(h_surface_implicit(sf, t->point)) < 1e-9);
            assert_true(h_dist3(g, t->normal) < 1e-6);
            /* the vertex centre sits radius - penetration along the normal */
            {
                double p[3];
                sc_v3_axpy(t->point, scene.tool.radius_m + t->distance_m, t->normal, p);
                assert_true(h_dist3(p, t->centre) < 1e-4); /* pre- vs post-step geometry: < speed x h */
            }
        }
    }
    sim_world_destroy(w);
}

static void test_scene_contacts(void **state)
{
    static const char *const names[] = {"plane", "vgroove", "pipe_plate", "pulley", "corner"};
    unsigned i;
    (void)state;
    for (i = 0; i < 5u; ++i) {
        h_load_scene(names[i], &scene, 1);
        check_expected_contacts();
    }
}

/* The V-groove scene works for any seam angle from 60 to 150 degrees with
 * the same tool and start pose. */
static void test_vgroove_angles(void **state)
{
    static const double angles[] = {60.0, 75.0, 105.0, 120.0, 135.0, 150.0};
    unsigned i;
    (void)state;
    for (i = 0; i < 6u; ++i) {
        h_load_scene("vgroove", &scene, 1);
        {
            /* rebuild the two faces from the same definition with another angle */
            char text[2048], msg[1024];
            snprintf(text, sizeof text,
                     "[scene]\nname = vg\ntool = %s\n"
                     "[start]\nposition_m = -0.45 -0.13 0.125\nrpy_deg = 180 0 90\n"
                     "[surface.groove]\ntype = vgroove\nseam_point_m = -0.45 -0.13 0.08\nseam_axis = 1 0 0\n"
                     "opening = 0 0 1\nangle_deg = %g\nwidth_m = 0.06\n"
                     "[expect]\nv0 = groove.left\nv1 = groove.right\napproach = 0 0 -1\n",
                     h_path("sim/tools/fork2.tool"), angles[i]);
            if (h_scene_from_text(text, &scene, msg, sizeof msg) != SC_OK) {
                fail_msg("%s", msg);
            }
        }
        /* the flanks' normals are 180 - angle apart */
        assert_true(fabs(acos(sc_v3_dot(scene.surface[0].normal, scene.surface[1].normal)) -
                         (180.0 - angles[i]) * SC_PI / 180.0) < 1e-9);
        check_expected_contacts();
    }
}

/* A joint driven into its limit stops there and the drive reports it. */
static void test_joint_limit(void **state)
{
    const double qd[6] = {0, 0, 0, 0, 0, 3.0};
    sim_world *w;
    char msg[512];
    const sim_state *s;
    unsigned n;
    (void)state;
    free_scene("sim/tools/probe.tool", "rpy_deg = 180 0 90");
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    sim_world_command(w, qd);
    for (n = 0; n < 3000u; ++n) {
        sim_world_step(w);
    }
    s = sim_world_state(w);
    assert_true(s->q_rad[5] <= sim_world_arm(w)->q_max_rad[5] + 1e-9);
    assert_true(s->q_rad[5] >= sim_world_arm(w)->q_max_rad[5] - 1e-6);
    assert_true(fabs(s->qd_rad_s[5]) < 1e-9);
    assert_true((s->limit_flags & SIM_LIMIT_JOINT) != 0u);
    check_fk(w);
    sim_world_destroy(w);
}

/* A stuck joint ignores its command; the others move. */
static void test_stuck_joint(void **state)
{
    const double qd[6] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
    double q0[6], q1[6];
    sim_world *w;
    char msg[512];
    unsigned n;
    (void)state;
    free_scene("sim/tools/probe.tool", "rpy_deg = 180 0 90");
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_OK);
    memcpy(q0, sim_world_state(w)->q_rad, sizeof q0);
    sim_world_stick_joint(w, 2);
    sim_world_command(w, qd);
    for (n = 0; n < 100u; ++n) {
        sim_world_step(w);
    }
    memcpy(q1, sim_world_state(w)->q_rad, sizeof q1);
    for (n = 0; n < 100u; ++n) {
        sim_world_step(w);
    }
    assert_true(fabs(sim_world_state(w)->q_rad[2] - q0[2]) < 1e-6);
    assert_true(fabs(sim_world_state(w)->q_rad[1] - q1[1] - 0.01) < 1e-6);
    sim_world_destroy(w);
}

/* An unreachable start pose is refused with a message that says how far off it is. */
static void test_unreachable_start(void **state)
{
    char text[1024], msg[1024];
    sim_world *w = NULL;
    (void)state;
    snprintf(text, sizeof text,
             "[scene]\nname = far\ntool = %s\n[start]\nposition_m = 2 0 0.3\nrpy_deg = 180 0 90\n"
             "[surface.p]\ntype = plane\npoint_m = 0 0 0\nnormal = 0 0 1\n",
             h_path("sim/tools/probe.tool"));
    assert_int_equal(h_scene_from_text(text, &scene, msg, sizeof msg), SC_OK);
    assert_int_equal(sim_world_create(&scene, &w, msg, sizeof msg), SC_ERR_CONTRADICTORY);
    assert_null(w);
    assert_non_null(strstr(msg, "unreachable"));
    assert_non_null(strstr(msg, "[start]"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flange_matches_fk),
        cmocka_unit_test(test_velocity_integrates),
        cmocka_unit_test(test_resting_load),
        cmocka_unit_test(test_static_joint_torques),
        cmocka_unit_test(test_press_force),
        cmocka_unit_test(test_scene_contacts),
        cmocka_unit_test(test_vgroove_angles),
        cmocka_unit_test(test_joint_limit),
        cmocka_unit_test(test_stuck_joint),
        cmocka_unit_test(test_unreachable_start),
    };
    return cmocka_run_group_tests_name("sim_world", tests, NULL, NULL);
}
