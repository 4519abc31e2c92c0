/* Frames and adjoint transforms (screw.h), checked from first principles:
 * a twist is a velocity field, a wrench a force with a moment field, and the
 * reciprocal product is the power, which no change of frame may alter. */
#include "testutil.h"

#include <math.h>
#include <string.h>

/* x_B = R x_A + o */
static void frame_point_to_parent(const sc_frame *f, const sc_real xa[3], sc_real xb[3])
{
    tu_rot_apply(f, xa, xb);
    tu_add3(xb, f->origin, xb);
}

static void test_twist_parent_child_inverse(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 101u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_frame f;
        sc_real ta[6], tb[6], back[6], inplace[6];
        tu_rand_frame(&rng, &f);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), ta, 6u);
        sc_twist_to_parent(&f, ta, tb);
        sc_twist_to_child(&f, tb, back);
        TU_VEC_NEAR(back, ta, 6u, TU_TOL);
        sc_twist_to_child(&f, ta, tb);
        sc_twist_to_parent(&f, tb, back);
        TU_VEC_NEAR(back, ta, 6u, TU_TOL);
        /* in place */
        memcpy(inplace, ta, sizeof inplace);
        sc_twist_to_parent(&f, inplace, inplace);
        sc_twist_to_parent(&f, ta, tb);
        TU_VEC_NEAR(inplace, tb, 6u, TU_TOL);
        sc_twist_to_child(&f, inplace, inplace);
        TU_VEC_NEAR(inplace, ta, 6u, TU_TOL);
    }
}

static void test_twist_parent_is_the_same_velocity_field(void **state)
{
    tu_rng rng;
    unsigned n, k;
    (void)state;
    tu_rng_seed(&rng, 102u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_frame f;
        sc_real ta[6], tb[6];
        tu_rand_frame(&rng, &f);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), ta, 6u);
        sc_twist_to_parent(&f, ta, tb);
        /* angular velocity is a free vector: rotated only */
        {
            sc_real w[3];
            tu_rot_apply(&f, ta, w);
            TU_VEC_NEAR(tb, w, 3u, TU_TOL);
        }
        for (k = 0; k < 4u; ++k) {
            /* the velocity of one body point, written in A then rotated,
             * equals the velocity computed from the B twist at its B position */
            sc_real xa[3], xb[3], ua[3], ua_in_b[3], ub[3];
            tu_rand_vec(&rng, TU_R(-2), TU_R(2), xa, 3u);
            frame_point_to_parent(&f, xa, xb);
            tu_point_velocity(ta, xa, ua);
            tu_rot_apply(&f, ua, ua_in_b);
            tu_point_velocity(tb, xb, ub);
            TU_VEC_NEAR(ub, ua_in_b, 3u, TU_TOL);
        }
    }
}

static void test_wrench_parent_child(void **state)
{
    tu_rng rng;
    unsigned n, k;
    (void)state;
    tu_rng_seed(&rng, 103u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_frame f;
        sc_real fa[6], fb[6], back[6], inplace[6], force[3];
        tu_rand_frame(&rng, &f);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), fa, 6u);
        sc_wrench_to_parent(&f, fa, fb);
        sc_wrench_to_child(&f, fb, back);
        TU_VEC_NEAR(back, fa, 6u, TU_TOL);
        sc_wrench_to_child(&f, fa, fb);
        sc_wrench_to_parent(&f, fb, back);
        TU_VEC_NEAR(back, fa, 6u, TU_TOL);
        memcpy(inplace, fa, sizeof inplace);
        sc_wrench_to_parent(&f, inplace, inplace);
        sc_wrench_to_parent(&f, fa, fb);
        TU_VEC_NEAR(inplace, fb, 6u, TU_TOL);
        sc_wrench_to_child(&f, inplace, inplace);
        TU_VEC_NEAR(inplace, fa, 6u, TU_TOL);
        /* force is a free vector */
        tu_rot_apply(&f, fa, force);
        TU_VEC_NEAR(fb, force, 3u, TU_TOL);
        for (k = 0; k < 4u; ++k) {
            /* moment about one point y: M_y = M - y x F, in either frame */
            sc_real ya[3], yb[3], yxf[3], ma[3], ma_in_b[3], mb[3];
            tu_rand_vec(&rng, TU_R(-2), TU_R(2), ya, 3u);
            frame_point_to_parent(&f, ya, yb);
            tu_cross3(ya, fa, yxf);
            tu_sub3(fa + 3, yxf, ma);
            tu_rot_apply(&f, ma, ma_in_b);
            tu_cross3(yb, fb, yxf);
            tu_sub3(fb + 3, yxf, mb);
            TU_VEC_NEAR(mb, ma_in_b, 3u, TU_TOL);
        }
    }
}

static void test_reciprocal_product(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 104u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_frame f;
        sc_real t[6], w[6], tb[6], wb[6], tc[6], wc[6];
        tu_rand_frame(&rng, &f);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), t, 6u);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), w, 6u);
        /* v.F + w.M */
        TU_NEAR(sc_reciprocal(t, w), tu_power(t, w), TU_TOL);
        TU_NEAR(sc_reciprocal(t, w),
                t[3] * w[0] + t[4] * w[1] + t[5] * w[2] + t[0] * w[3] + t[1] * w[4] + t[2] * w[5], TU_TOL);
        /* invariant under a change of frame (both directions) */
        sc_twist_to_parent(&f, t, tb);
        sc_wrench_to_parent(&f, w, wb);
        TU_NEAR(sc_reciprocal(tb, wb), sc_reciprocal(t, w), TU_TOLX(10));
        sc_twist_to_child(&f, t, tc);
        sc_wrench_to_child(&f, w, wc);
        TU_NEAR(sc_reciprocal(tc, wc), sc_reciprocal(t, w), TU_TOLX(10));
    }
    /* a pure rotation is reciprocal to any force through its axis */
    {
        const sc_real rot[6] = {0, 0, 1, 0, 0, 0};
        const sc_real force_on_axis[6] = {0, 0, 5, 0, 0, 0};
        const sc_real translation[6] = {0, 0, 0, 1, 0, 0};
        const sc_real pure_moment[6] = {0, 0, 0, 0, 0, 3};
        TU_NEAR(sc_reciprocal(rot, force_on_axis), 0, TU_TOL);
        TU_NEAR(sc_reciprocal(translation, pure_moment), 0, TU_TOL);
        TU_NEAR(sc_reciprocal(rot, pure_moment), 3, TU_TOL);
    }
}

static void test_twist_at_point(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 105u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_real t[6], p[3], out[6], want[3], inplace[6], y[3], u1[3], u2[3], y_rel[3];
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), t, 6u);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), p, 3u);
        sc_twist_at_point(t, p, out);
        tu_point_velocity(t, p, want);
        TU_VEC_NEAR(out, t, 3u, TU_TOL);
        TU_VEC_NEAR(out + 3, want, 3u, TU_TOL);
        memcpy(inplace, t, sizeof inplace);
        sc_twist_at_point(inplace, p, inplace);
        TU_VEC_NEAR(inplace, out, 6u, TU_TOL);
        /* the new twist describes the same field about p: u(y) = v_p + w x (y - p) */
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), y, 3u);
        tu_point_velocity(t, y, u1);
        tu_sub3(y, p, y_rel);
        tu_point_velocity(out, y_rel, u2);
        TU_VEC_NEAR(u2, u1, 3u, TU_TOL);
    }
}

/* The contact frame is a proper frame at the contact with Z = normal. */
static void check_contact_frame(const sc_contact *c, const sc_frame *f)
{
    sc_real z[3];
    TU_TRUE(tu_reals_finite(TU_REALS_OF(f)));
    TU_NEAR(tu_frame_orthonormal_error(f), 0, TU_TOLX(10));
    tu_frame_axis(f, 2u, z);
    TU_VEC_NEAR(z, c->normal, 3u, TU_TOL);
    TU_VEC_NEAR(f->origin, c->point, 3u, TU_TOL);
}

/* X is the unit projection of `dir` on the tangent plane. */
static void check_x_along(const sc_contact *c, const sc_frame *f, const sc_real dir[3])
{
    sc_real proj[3], x[3];
    tu_axpy3(dir, -tu_dot3(dir, c->normal), c->normal, proj);
    tu_normalize3(proj);
    tu_frame_axis(f, 0u, x);
    TU_VEC_NEAR(x, proj, 3u, TU_TOLX(10));
}

static void test_contact_frame_random(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 106u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c;
        sc_frame f;
        sc_real hint[3], y[3], zx[3], x[3], z[3];
        tu_rand_contact(&rng, &c);
        tu_rand_vec(&rng, TU_R(-3), TU_R(3), hint, 3u);
        if (tu_sin_between(hint, c.normal) < TU_R(0.1)) {
            continue;
        }
        tu_ctx_clear();
        tu_ctx_contacts(&c, 1u);
        tu_ctx_vec("hint", hint, 3u);
        TU_STATUS(sc_contact_frame(&c, hint, &f), SC_OK);
        check_contact_frame(&c, &f);
        check_x_along(&c, &f, hint);
        /* right handed: Y = Z x X */
        tu_frame_axis(&f, 0u, x);
        tu_frame_axis(&f, 1u, y);
        tu_frame_axis(&f, 2u, z);
        tu_cross3(z, x, zx);
        TU_VEC_NEAR(y, zx, 3u, TU_TOLX(10));
        /* the hint has a positive X component and none along Y */
        TU_TRUE(tu_dot3(hint, x) > TU_R(0));
        TU_NEAR(tu_dot3(hint, y), 0, TU_TOLX(10));
    }
    tu_ctx_clear();
}

/* The world axis least aligned with the normal. */
static void least_aligned_axis(const sc_real e[3], sc_real axis[3])
{
    unsigned best = 0, i;
    for (i = 1; i < 3u; ++i) {
        if (tu_fabs(e[i]) < tu_fabs(e[best])) {
            best = i;
        }
    }
    tu_set3(axis, 0, 0, 0);
    axis[best] = 1;
}

static void test_contact_frame_fallback(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 107u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c;
        sc_frame f;
        sc_real axis[3], parallel[3], zero[3] = {0, 0, 0};
        tu_rand_contact(&rng, &c);
        tu_ctx_clear();
        tu_ctx_contacts(&c, 1u);
        least_aligned_axis(c.normal, axis);
        /* NULL hint */
        TU_STATUS(sc_contact_frame(&c, NULL, &f), SC_OK);
        check_contact_frame(&c, &f);
        check_x_along(&c, &f, axis);
        /* hint parallel (and anti-parallel) to the normal */
        tu_scale3(c.normal, TU_R(3), parallel);
        TU_STATUS(sc_contact_frame(&c, parallel, &f), SC_OK);
        check_contact_frame(&c, &f);
        check_x_along(&c, &f, axis);
        tu_scale3(c.normal, TU_R(-0.5), parallel);
        TU_STATUS(sc_contact_frame(&c, parallel, &f), SC_OK);
        check_contact_frame(&c, &f);
        check_x_along(&c, &f, axis);
        /* zero hint: still a frame */
        TU_STATUS(sc_contact_frame(&c, zero, &f), SC_OK);
        check_contact_frame(&c, &f);
    }
    /* an axis-aligned normal: the world axes themselves */
    {
        const sc_contact c = {{1, 2, 3}, {0, 0, 1}};
        const sc_real hint[3] = {1, 1, 5};
        sc_frame f;
        sc_real x[3], y[3];
        TU_STATUS(sc_contact_frame(&c, hint, &f), SC_OK);
        tu_frame_axis(&f, 0u, x);
        tu_frame_axis(&f, 1u, y);
        TU_NEAR(x[0], tu_sqrt(TU_R(0.5)), TU_TOL);
        TU_NEAR(x[1], tu_sqrt(TU_R(0.5)), TU_TOL);
        TU_NEAR(x[2], 0, TU_TOL);
        TU_NEAR(y[0], -tu_sqrt(TU_R(0.5)), TU_TOL);
        TU_NEAR(y[1], tu_sqrt(TU_R(0.5)), TU_TOL);
        TU_NEAR(y[2], 0, TU_TOL);
    }
    tu_ctx_clear();
}

static void expect_frame_failure(const sc_contact *c, const sc_real *hint, sc_status want)
{
    sc_frame f;
    tu_fill_garbage(&f, sizeof f);
    TU_STATUS(sc_contact_frame(c, hint, &f), want);
    TU_TRUE(tu_reals_zero(TU_REALS_OF(&f)));
}

static void test_contact_frame_errors(void **state)
{
    const sc_contact good = {{TU_R(0.1), TU_R(0.2), TU_R(0.3)}, {0, TU_R(0.6), TU_R(0.8)}};
    sc_contact c;
    sc_real hint[3] = {1, 0, 0};
    (void)state;
    TU_STATUS(sc_contact_frame(&good, hint, NULL), SC_ERR_NULL_ARG);
    expect_frame_failure(NULL, hint, SC_ERR_NULL_ARG);
    c = good;
    c.point[1] = tu_nan();
    expect_frame_failure(&c, hint, SC_ERR_NONFINITE_INPUT);
    c = good;
    c.normal[2] = tu_inf();
    expect_frame_failure(&c, hint, SC_ERR_NONFINITE_INPUT);
    c = good;
    hint[2] = tu_nan();
    expect_frame_failure(&c, hint, SC_ERR_NONFINITE_INPUT);
    hint[2] = -tu_inf();
    expect_frame_failure(&c, hint, SC_ERR_NONFINITE_INPUT);
    hint[2] = 0;
    tu_set3(c.normal, 0, 0, 0);
    expect_frame_failure(&c, hint, SC_ERR_ZERO_NORMAL);
    tu_set3(c.normal, 0, TU_R(1e-4), 0);
    expect_frame_failure(&c, hint, SC_ERR_ZERO_NORMAL);
    tu_set3(c.normal, 0, 0, TU_R(1.01));
    expect_frame_failure(&c, hint, SC_ERR_NONUNIT_NORMAL);
    tu_set3(c.normal, 0, TU_R(0.5), 0);
    expect_frame_failure(&c, hint, SC_ERR_NONUNIT_NORMAL);
    tu_set3(c.normal, TU_HUGE, 0, 0);
    expect_frame_failure(&c, hint, SC_ERR_NONUNIT_NORMAL);
}

/* sc_contact_check's rule written plainly (docs: finite, in range, a
 * normal of length within SC_TOL_UNIT of 1 and at least 1e-3): its fast
 * path (no square root) must give the same status for every contact. */
static sc_status contact_rule(const sc_contact *c)
{
    const double n = sqrt((double)c->normal[0] * (double)c->normal[0] + (double)c->normal[1] * (double)c->normal[1] +
                          (double)c->normal[2] * (double)c->normal[2]);
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        if (!tu_isfinite(c->point[i]) || !tu_isfinite(c->normal[i])) {
            return SC_ERR_NONFINITE_INPUT;
        }
    }
    for (i = 0; i < 3u; ++i) {
        if (!(fabs((double)c->point[i]) <= (double)SC_MAX_COORD_M)) {
            return SC_ERR_RANGE;
        }
    }
    if (n < 1e-3) {
        return SC_ERR_ZERO_NORMAL;
    }
    return fabs(n - 1.0) > (double)SC_TOL_UNIT ? SC_ERR_NONUNIT_NORMAL : SC_OK;
}

/* lengths swept across both edges of the unit band (1 -+ SC_TOL_UNIT), in
 * steps of a twentieth of the tolerance, in random directions; the exact
 * edges are left out (there the rule's double and the check's sc_real
 * rounding may differ by an ulp) */
static void test_contact_check_band(void **state)
{
    tu_rng rng;
    unsigned n;
    int k;
    sc_contact c;
    (void)state;
    tu_rng_seed(&rng, 109u);
    for (n = 0; n < TU_CASES; ++n) {
        tu_rand_contact(&rng, &c);
        for (k = -60; k <= 60; ++k) {
            sc_contact d = c;
            const double len = 1.0 + (double)k * (double)SC_TOL_UNIT / 20.0;
            if (k == -20 || k == 20) {
                continue;
            }
            tu_scale3(c.normal, (sc_real)len, d.normal);
            tu_ctx_clear();
            tu_ctx_contacts(&d, 1u);
            TU_STATUS(sc_contact_check(&d), contact_rule(&d));
        }
    }
}

static void test_contact_check(void **state)
{
    tu_rng rng;
    unsigned n;
    sc_contact c;
    (void)state;
    tu_rng_seed(&rng, 108u);
    for (n = 0; n < TU_CASES; ++n) {
        tu_rand_contact(&rng, &c);
        tu_ctx_clear();
        tu_ctx_contacts(&c, 1u);
        TU_STATUS(sc_contact_check(&c), SC_OK);
        /* within the unit tolerance */
        tu_scale3(c.normal, TU_R(1) + SC_TOL_UNIT / 4, c.normal);
        TU_STATUS(sc_contact_check(&c), SC_OK);
        /* well outside it */
        tu_scale3(c.normal, TU_R(1) + 20 * SC_TOL_UNIT, c.normal);
        TU_STATUS(sc_contact_check(&c), SC_ERR_NONUNIT_NORMAL);
    }
    tu_ctx_clear();
    TU_STATUS(sc_contact_check(NULL), SC_ERR_NULL_ARG);
    tu_set3(c.point, 0, 0, 0);
    tu_set3(c.normal, 0, 0, 0);
    TU_STATUS(sc_contact_check(&c), SC_ERR_ZERO_NORMAL);
    tu_set3(c.normal, TU_R(5e-4), 0, 0);
    TU_STATUS(sc_contact_check(&c), SC_ERR_ZERO_NORMAL);
    tu_set3(c.normal, TU_R(0.9), 0, 0);
    TU_STATUS(sc_contact_check(&c), SC_ERR_NONUNIT_NORMAL);
    tu_set3(c.normal, 1, 0, 0);
    c.point[0] = tu_inf();
    TU_STATUS(sc_contact_check(&c), SC_ERR_NONFINITE_INPUT);
    c.point[0] = 0;
    c.normal[1] = tu_nan();
    TU_STATUS(sc_contact_check(&c), SC_ERR_NONFINITE_INPUT);
    /* a huge but finite normal is a non-unit normal, not a non-finite input */
    tu_set3(c.point, 0, 0, 0);
    tu_set3(c.normal, 0, TU_HUGE, 0);
    TU_STATUS(sc_contact_check(&c), SC_ERR_NONUNIT_NORMAL);
    /* points are accepted up to SC_MAX_COORD_M and refused beyond it */
    tu_set3(c.normal, 0, 1, 0);
    tu_set3(c.point, SC_MAX_COORD_M, -SC_MAX_COORD_M, SC_MAX_COORD_M);
    TU_STATUS(sc_contact_check(&c), SC_OK);
    c.point[1] = -SC_MAX_COORD_M * TU_R(1.001);
    TU_STATUS(sc_contact_check(&c), SC_ERR_RANGE);
    tu_set3(c.point, TU_HUGE, -TU_HUGE, TU_HUGE);
    TU_STATUS(sc_contact_check(&c), SC_ERR_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_twist_parent_child_inverse),
        cmocka_unit_test(test_twist_parent_is_the_same_velocity_field),
        cmocka_unit_test(test_wrench_parent_child),
        cmocka_unit_test(test_reciprocal_product),
        cmocka_unit_test(test_twist_at_point),
        cmocka_unit_test(test_contact_frame_random),
        cmocka_unit_test(test_contact_frame_fallback),
        cmocka_unit_test(test_contact_frame_errors),
        cmocka_unit_test(test_contact_check),
        cmocka_unit_test(test_contact_check_band),
    };
    return cmocka_run_group_tests_name(SC_REAL_IS_FLOAT ? "screw (float)" : "screw (double)", tests, NULL, NULL);
}
