/* Contact geometry of every shipped scene: at sampled points of each
 * surface, the contact the simulator creates for a penetrating vertex has
 * the normal of the finite-difference gradient of an implicit function of
 * the surface written independently in harness.c, the sampled point as
 * contact point, and the penetration as depth. Plus the finite extents. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "harness.h"
#include "prng.h"
#include "simmath.h"

static sim_scene scene;

/* A point of surface s from two parameters in [0, 1). */
static void sample(const sim_surface *s, double a, double b, double x[3])
{
    if (s->kind == SIM_SURF_PLANE) {
        const double lu = -0.05 + 0.1 * a, lv = (isfinite(s->v_range[1]) ? s->v_range[1] : 0.05) * b;
        sc_v3_axpy(s->point, lu, s->u, x);
        sc_v3_axpy(x, lv, s->v, x);
    } else {
        /* meridian point strictly inside the segment, then revolve by an angle */
        const double l = s->mlen[0] + (0.05 + 0.9 * a) * (s->mlen[1] - s->mlen[0]);
        const double t = s->m0[0] + l * s->mdir[0], r = s->m0[1] + l * s->mdir[1];
        const double phi = 2.0 * SC_PI * b;
        double e1[3], e2[3], h[3] = {1.0, 0.0, 0.0};
        if (fabs(s->axis[0]) > 0.9) {
            h[0] = 0.0;
            h[1] = 1.0;
        }
        sc_v3_axpy(h, -sc_v3_dot(h, s->axis), s->axis, e1);
        (void)sv_normalize(e1);
        sc_v3_cross(s->axis, e1, e2);
        sc_v3_axpy(s->point, t, s->axis, x);
        sc_v3_axpy(x, r * cos(phi), e1, x);
        sc_v3_axpy(x, r * sin(phi), e2, x);
    }
}

static void check_scene(const char *name)
{
    sim_prng g;
    unsigned si, k;
    h_load_scene(name, &scene, 1);
    sim_prng_seed(&g, 42u);
    for (si = 0; si < scene.surface_count; ++si) {
        const sim_surface *s = &scene.surface[si];
        for (k = 0; k < 200u; ++k) {
            const double delta = 1e-4 + 1e-3 * sim_prng_uniform(&g);
            double x[3], n[3], c[3];
            sim_contact_geom geom[SIM_MAX_CONTACTS];
            unsigned count, j, found = 0;
            sample(s, sim_prng_uniform(&g), sim_prng_uniform(&g), x);
            assert_true(fabs(h_surface_implicit(s, x)) < 1e-12);
            h_fd_gradient(h_surface_implicit, s, x, n);
            assert_true(fabs(sv_normalize(n) - 1.0) < 1e-6); /* a signed distance has a unit gradient */
            /* a vertex sphere penetrating by delta at x */
            sc_v3_axpy(x, scene.tool.radius_m - delta, n, c);
            count = sim_contacts_compute(&scene, (const double(*)[3])c, 1u, scene.tool.radius_m, geom,
                                         SIM_MAX_CONTACTS);
            for (j = 0; j < count; ++j) {
                if (geom[j].surface != si) {
                    continue;
                }
                found = 1;
                if (h_dist3(geom[j].normal, n) > 1e-6) {
                    fail_msg("%s/%s: normal (%g %g %g), finite differences (%g %g %g)", name, s->name,
                             geom[j].normal[0], geom[j].normal[1], geom[j].normal[2], n[0], n[1], n[2]);
                }
                assert_true(h_dist3(geom[j].point, x) < 1e-9);
                assert_true(fabs(geom[j].depth_m - delta) < 1e-9);
            }
            if (!found) {
                fail_msg("%s/%s: no contact for a vertex penetrating by %g m", name, s->name, delta);
            }
            /* the same vertex backed off to 1 mm clearance touches nothing there */
            sc_v3_axpy(x, scene.tool.radius_m + 1e-3, n, c);
            count = sim_contacts_compute(&scene, (const double(*)[3])c, 1u, scene.tool.radius_m, geom,
                                         SIM_MAX_CONTACTS);
            for (j = 0; j < count; ++j) {
                assert_true(geom[j].surface != si);
            }
        }
    }
}

static void test_plane(void **state)
{
    (void)state;
    check_scene("plane");
}
static void test_vgroove(void **state)
{
    (void)state;
    check_scene("vgroove");
}
static void test_pipe_plate(void **state)
{
    (void)state;
    check_scene("pipe_plate");
}
static void test_pulley(void **state)
{
    (void)state;
    check_scene("pulley");
}
static void test_corner(void **state)
{
    (void)state;
    check_scene("corner");
}

/* The pulley's seam is a circle and both flank normals turn with it: at
 * every point of the seam circle the two normals are mirror images about
 * the radial direction, 180 - angle apart, and rotate with the angle. */
static void test_pulley_normals_turn(void **state)
{
    unsigned k;
    (void)state;
    h_load_scene("pulley", &scene, 1);
    for (k = 0; k < 12u; ++k) {
        const double phi = 2.0 * SC_PI * k / 12.0;
        const double *a = scene.surface[0].axis, *o = scene.surface[0].point;
        /* a point 10 mm out from the seam circle (radius 0.1 m), on the groove's mid-plane */
        const double radial[3] = {0.0, cos(phi), sin(phi)};
        double x[3];
        sim_surface_hit hp, hm;
        sc_v3_axpy(o, 0.11, radial, x);
        assert_true(fabs(a[0] - 1.0) < 1e-12);
        assert_true(sim_surface_query(&scene.surface[0], x, &hp));
        assert_true(sim_surface_query(&scene.surface[1], x, &hm));
        assert_true(fabs(sc_v3_dot(hp.normal, radial) - sc_v3_dot(hm.normal, radial)) < 1e-12);
        assert_true(fabs(sc_v3_dot(hp.normal, a) + sc_v3_dot(hm.normal, a)) < 1e-12);
        assert_true(fabs(acos(sc_v3_dot(hp.normal, hm.normal)) - SC_PI / 2.0) < 1e-9); /* 180 - 90 degrees */
        assert_true(fabs(sc_v3_dot(hp.normal, radial) - sin(SC_PI / 4.0)) < 1e-12);
        assert_true(fabs(hp.distance_m - hm.distance_m) < 1e-12);
    }
}

/* Finite extents: a point past the pipe's end, beyond a cone segment or
 * outside a plane patch is no candidate. */
static void test_extents(void **state)
{
    sim_surface s;
    sim_surface_hit hit;
    const double o[3] = {0, 0, 0}, z[3] = {0, 0, 1}, x[3] = {1, 0, 0};
    (void)state;
    assert_int_equal(sim_surface_revolved(&s, o, z, -0.1, 0.05, 0.1, 0.05, 'o'), 0);
    {
        const double inside[3] = {0.06, 0, 0.09}, beyond[3] = {0.06, 0, 0.11}, axis_pt[3] = {0, 0, 0};
        assert_true(sim_surface_query(&s, inside, &hit));
        assert_true(fabs(hit.distance_m - 0.01) < 1e-15);
        assert_false(sim_surface_query(&s, beyond, &hit));
        assert_false(sim_surface_query(&s, axis_pt, &hit));
    }
    assert_int_equal(sim_surface_revolved(&s, o, z, 0, 0.05, 0, 0.05, 'o'), -1); /* degenerate */
    assert_int_equal(sim_surface_revolved(&s, o, z, 0, 0.05, 0.1, 0.05, 'u'), -1); /* a cylinder cannot face up */
    assert_int_equal(sim_surface_revolved(&s, o, z, 0, 0.05, 0.1, 0.05, 'i'), 0);
    {
        const double p[3] = {0.04, 0, 0.05};
        assert_true(sim_surface_query(&s, p, &hit));
        assert_true(fabs(hit.distance_m - 0.01) < 1e-15); /* a bore: free space inside */
        assert_true(fabs(hit.normal[0] + 1.0) < 1e-15);
    }
    assert_int_equal(sim_surface_plane(&s, o, z, x), 0);
    s.u_range[0] = -0.1;
    s.u_range[1] = 0.1;
    {
        const double in[3] = {0.05, 3, 0.2}, out[3] = {0.15, 0, 0.2};
        assert_true(sim_surface_query(&s, in, &hit));
        assert_false(sim_surface_query(&s, out, &hit));
    }
    {
        const double zero[3] = {0, 0, 0};
        assert_int_equal(sim_surface_plane(&s, o, zero, NULL), -1);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plane),       cmocka_unit_test(test_vgroove),
        cmocka_unit_test(test_pipe_plate),  cmocka_unit_test(test_pulley),
        cmocka_unit_test(test_corner),      cmocka_unit_test(test_pulley_normals_turn),
        cmocka_unit_test(test_extents),
    };
    return cmocka_run_group_tests_name("sim_surface", tests, NULL, NULL);
}
