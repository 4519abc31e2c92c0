/* Contact forces from a measured wrench (force.h): exact recovery of the
 * coordinates of a modelled wrench, least-squares optimality (the residual is
 * orthogonal to every unit normal force in the metric) for an off-model
 * wrench, and dependent wrench bases. */
#include "testutil.h"

#include <string.h>

static void default_metric(sc_metric *m)
{
    m->length_m = SC_DEFAULT_LENGTH_M;
    tu_set3(m->origin, 0, 0, 0);
}

/* A random wrench basis: from the general, two- or three-point model. */
static unsigned rand_wrench_basis(tu_rng *rng, unsigned kind, sc_basis *g, sc_contact c[SC_MAX_CONTACTS])
{
    if (kind < 5u) {
        sc_general gm;
        const unsigned k = kind + 1u;
        tu_rand_contacts_independent(rng, k, c);
        (void)sc_general_compute(c, k, NULL, &gm);
        *g = gm.wrench;
        return k;
    }
    if (kind == 5u) {
        sc_two_point tp;
        tu_rand_two_point(rng, c);
        (void)sc_two_point_compute(c, &tp);
        *g = tp.wrench;
        return 2u;
    }
    {
        sc_three_point t3;
        tu_rand_three_point(rng, c);
        (void)sc_three_point_compute(c, 0u, &t3);
        *g = t3.wrench;
        return 3u;
    }
}

static void test_force_exact(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 801u);
    for (n = 0; n < TU_CASES; ++n) {
        const unsigned kind = n % 7u;
        sc_contact c[SC_MAX_CONTACTS];
        sc_basis g;
        sc_metric m;
        const int null_metric = (n % 3u) == 0u;
        sc_real lambda[6], f[6], got[6], res = -1;
        const unsigned k = rand_wrench_basis(&rng, kind, &g, c);
        tu_rand_metric(&rng, &m);
        if (null_metric) {
            default_metric(&m);
        }
        tu_rand_vec(&rng, TU_R(0.1), TU_R(5), lambda, k);
        tu_basis_combine(&g, lambda, f);
        tu_ctx("case %u kind %u", n, kind);
        tu_ctx_contacts(c, k);
        tu_ctx_vec("lambda", lambda, k);
        TU_UINT(g.n, k);
        TU_STATUS(sc_force_identify(&g, null_metric ? NULL : &m, f, got, &res), SC_OK);
        TU_VEC_NEAR(got, lambda, k, TU_TOLX(1000));
        TU_NEAR(res, 0, TU_TOLX(1000));
        TU_TRUE(res >= TU_R(0));
        /* the residual pointer may be NULL */
        TU_STATUS(sc_force_identify(&g, null_metric ? NULL : &m, f, got, NULL), SC_OK);
        TU_VEC_NEAR(got, lambda, k, TU_TOLX(1000));
    }
    tu_ctx_clear();
}

static void test_force_least_squares(void **state)
{
    tu_rng rng;
    unsigned n, a, i;
    (void)state;
    tu_rng_seed(&rng, 802u);
    for (n = 0; n < TU_CASES; ++n) {
        const unsigned kind = n % 7u;
        sc_contact c[SC_MAX_CONTACTS];
        sc_basis g;
        sc_metric m;
        sc_real lambda[6], f[6], off[6], got[6], fit[6], r[6], res = -1, offn;
        const unsigned k = rand_wrench_basis(&rng, kind, &g, c);
        if (k == 6u) {
            continue;
        }
        tu_rand_metric(&rng, &m);
        tu_rand_vec(&rng, TU_R(0.1), TU_R(5), lambda, k);
        tu_rand_vec(&rng, TU_R(-1), TU_R(1), off, 6u);
        tu_basis_combine(&g, lambda, f);
        for (i = 0; i < 6u; ++i) {
            f[i] += off[i];
        }
        tu_ctx("case %u kind %u", n, kind);
        tu_ctx_contacts(c, k);
        tu_ctx_vec("wrench", f, 6u);
        TU_STATUS(sc_force_identify(&g, &m, f, got, &res), SC_OK);
        TU_TRUE(tu_reals_finite(got, k));
        tu_basis_combine(&g, got, fit);
        for (i = 0; i < 6u; ++i) {
            r[i] = f[i] - fit[i];
        }
        /* the residual is the metric norm of f - G lambda ... */
        TU_NEAR(res, tu_sqrt(tu_metric_wrench_dot(&m, r, r)), TU_TOLX(100));
        /* ... orthogonal to every column of G in the metric ... */
        for (a = 0; a < k; ++a) {
            const sc_real gn = tu_sqrt(tu_metric_wrench_dot(&m, g.col[a], g.col[a]));
            TU_NEAR(tu_metric_wrench_dot(&m, r, g.col[a]) / gn, 0, TU_TOLX(1000));
        }
        /* ... positive, and no larger than that of the true lambda, or of
         * any perturbed one */
        offn = tu_sqrt(tu_metric_wrench_dot(&m, off, off));
        TU_TRUE(res > TU_R(0));
        TU_TRUE(res <= offn * (1 + TU_TOLX(100)));
        for (i = 0; i < 5u; ++i) {
            sc_real pl[6], pf[6], pr[6];
            unsigned d;
            for (d = 0; d < k; ++d) {
                pl[d] = got[d] + tu_rand_range(&rng, TU_R(-0.1), TU_R(0.1));
            }
            tu_basis_combine(&g, pl, pf);
            for (d = 0; d < 6u; ++d) {
                pr[d] = f[d] - pf[d];
            }
            TU_TRUE(tu_metric_wrench_dot(&m, pr, pr) >= res * res * (1 - TU_TOLX(100)));
        }
    }
    tu_ctx_clear();
}

static void test_force_full_basis(void **state)
{
    /* six independent wrenches span everything: zero residual for any f */
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 803u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_basis g;
        sc_real f[6], got[6], fit[6], res = -1;
        memset(&g, 0, sizeof g);
        g.n = 6u;
        tu_rand_vec(&rng, TU_R(-1), TU_R(1), &g.col[0][0], 36u);
        if (tu_rank(6u, 6u, (const sc_real(*)[6])g.col, TU_R(0.05)) != 6u) {
            continue;
        }
        tu_rand_vec(&rng, TU_R(-1), TU_R(1), f, 6u);
        TU_STATUS(sc_force_identify(&g, NULL, f, got, &res), SC_OK);
        tu_basis_combine(&g, got, fit);
        TU_VEC_NEAR(fit, f, 6u, TU_TOLX(1000));
        TU_NEAR(res, 0, TU_TOLX(1000));
    }
}

static void test_force_groove(void **state)
{
    /* floor z = 0 and wall y = 1: pushing 3 N into the floor and 2 N into the
     * wall is measured as the wrench the environment exerts */
    sc_contact c[2];
    sc_two_point tp;
    sc_real f[6], got[2], res;
    (void)state;
    tu_set3(c[0].point, TU_R(0.2), TU_R(0.4), 0);
    tu_set3(c[0].normal, 0, 0, 1);
    tu_set3(c[1].point, TU_R(0.5), 1, TU_R(0.3));
    tu_set3(c[1].normal, 0, -1, 0);
    TU_STATUS(sc_two_point_compute(c, &tp), SC_OK);
    /* F = 3 z - 2 y, M = p1 x 3z + p2 x (-2y) */
    {
        sc_real m1[3], m2[3], fz[3] = {0, 0, 3}, fy[3] = {0, -2, 0};
        tu_cross3(c[0].point, fz, m1);
        tu_cross3(c[1].point, fy, m2);
        tu_set3(f, 0, -2, 3);
        tu_add3(m1, m2, f + 3);
    }
    TU_STATUS(sc_force_identify(&tp.wrench, NULL, f, got, &res), SC_OK);
    TU_NEAR(got[0], 3, TU_TOLX(1000));
    TU_NEAR(got[1], 2, TU_TOLX(1000));
    TU_NEAR(res, 0, TU_TOLX(1000));
    /* a friction force along the seam is not modelled: positive residual,
     * the normal forces unchanged */
    f[0] += TU_R(0.5);
    {
        sc_real m[3], fx[3] = {TU_R(0.5), 0, 0};
        tu_cross3(c[0].point, fx, m);
        tu_add3(f + 3, m, f + 3);
    }
    TU_STATUS(sc_force_identify(&tp.wrench, NULL, f, got, &res), SC_OK);
    TU_TRUE(res > TU_R(0.1));
}

static void test_force_frame_invariance(void **state)
{
    /* the contact forces and the residual do not depend on the frame the
     * wrenches (and the metric point) are written in */
    tu_rng rng;
    unsigned n, a;
    (void)state;
    tu_rng_seed(&rng, 804u);
    for (n = 0; n < TU_CASES; ++n) {
        const unsigned kind = n % 7u;
        sc_contact c[SC_MAX_CONTACTS];
        sc_basis g, ga;
        sc_metric m, ma;
        sc_frame fr;
        sc_real f[6], fa[6], got[6], got_a[6], res, res_a, d[3];
        const unsigned k = rand_wrench_basis(&rng, kind, &g, c);
        tu_rand_metric(&rng, &m);
        tu_rand_frame(&rng, &fr);
        tu_rand_vec(&rng, TU_R(-2), TU_R(2), f, 6u);
        ga = g;
        for (a = 0; a < k; ++a) {
            sc_wrench_to_child(&fr, g.col[a], ga.col[a]);
        }
        sc_wrench_to_child(&fr, f, fa);
        ma.length_m = m.length_m;
        tu_sub3(m.origin, fr.origin, d);
        tu_rot_tapply(&fr, d, ma.origin);
        tu_ctx("case %u kind %u", n, kind);
        tu_ctx_contacts(c, k);
        TU_STATUS(sc_force_identify(&g, &m, f, got, &res), SC_OK);
        TU_STATUS(sc_force_identify(&ga, &ma, fa, got_a, &res_a), SC_OK);
        TU_VEC_NEAR(got_a, got, k, TU_TOLX(1000));
        TU_NEAR(res_a, res, TU_TOLX(1000));
    }
    tu_ctx_clear();
}

static void expect_force_failure(const sc_basis *g, const sc_metric *m, const sc_real *f, sc_status want)
{
    sc_real got[6], res;
    tu_fill_garbage(got, sizeof got);
    tu_fill_garbage(&res, sizeof res);
    tu_ctx("expecting %s, G->n %u", sc_status_name(want), g != NULL ? g->n : 0u);
    TU_STATUS(sc_force_identify(g, m, f, got, &res), want);
    if (g != NULL && g->n <= 6u) {
        TU_TRUE(tu_reals_zero(got, g->n));
    }
    TU_TRUE(res == TU_R(0));
    tu_ctx_clear();
}

static void test_force_dependent_and_errors(void **state)
{
    sc_basis g;
    sc_metric m;
    sc_contact c[4];
    sc_real f[6] = {1, 2, 3, TU_R(0.1), TU_R(0.2), TU_R(0.3)};
    unsigned a;
    (void)state;
    /* two contacts on a line along the shared normal: identical columns */
    tu_set3(c[0].point, 0, 0, 0);
    tu_set3(c[0].normal, 0, 0, 1);
    tu_set3(c[1].point, 0, 0, 1);
    tu_set3(c[1].normal, 0, 0, 1);
    memset(&g, 0, sizeof g);
    g.n = 2u;
    for (a = 0; a < 2u; ++a) {
        tu_contact_wrench(&c[a], g.col[a]);
    }
    expect_force_failure(&g, NULL, f, SC_ERR_DEPENDENT_CONTACTS);
    /* opposite normals on that line */
    tu_set3(c[1].normal, 0, 0, -1);
    tu_contact_wrench(&c[1], g.col[1]);
    expect_force_failure(&g, NULL, f, SC_ERR_DEPENDENT_CONTACTS);
    /* four parallel normals */
    tu_set3(c[1].point, 1, 0, 0);
    tu_set3(c[2].point, 0, 1, TU_R(0.5));
    tu_set3(c[3].point, 1, 1, TU_R(-0.2));
    tu_set3(c[1].normal, 0, 0, 1);
    tu_set3(c[2].normal, 0, 0, -1);
    tu_set3(c[3].normal, 0, 0, 1);
    g.n = 4u;
    for (a = 0; a < 4u; ++a) {
        tu_contact_wrench(&c[a], g.col[a]);
    }
    expect_force_failure(&g, NULL, f, SC_ERR_DEPENDENT_CONTACTS);
    /* a non-finite input is named as such before the dependence (the
     * inputs are checked when the solve fails) */
    {
        const sc_real keep = f[2];
        f[2] = tu_nan();
        expect_force_failure(&g, NULL, f, SC_ERR_NONFINITE_INPUT);
        f[2] = keep;
    }
    g.n = 3u;
    {
        sc_real got[3];
        TU_STATUS(sc_force_identify(&g, NULL, f, got, NULL), SC_OK);
    }
    /* the same for three columns (the thin-QR path): in the wrench, in a column */
    {
        const sc_real keep_f = f[0], keep_g = g.col[2][4];
        f[0] = tu_inf();
        expect_force_failure(&g, NULL, f, SC_ERR_NONFINITE_INPUT);
        f[0] = keep_f;
        g.col[2][4] = tu_nan();
        expect_force_failure(&g, NULL, f, SC_ERR_NONFINITE_INPUT);
        g.col[2][4] = keep_g;
    }
    /* counts, pointers and numbers */
    g.n = 0u;
    expect_force_failure(&g, NULL, f, SC_ERR_BAD_COUNT);
    g.n = 7u;
    expect_force_failure(&g, NULL, f, SC_ERR_BAD_COUNT);
    g.n = 2u;
    expect_force_failure(NULL, NULL, f, SC_ERR_NULL_ARG);
    expect_force_failure(&g, NULL, NULL, SC_ERR_NULL_ARG);
    TU_STATUS(sc_force_identify(&g, NULL, f, NULL, NULL), SC_ERR_NULL_ARG);
    f[4] = tu_nan();
    expect_force_failure(&g, NULL, f, SC_ERR_NONFINITE_INPUT);
    f[4] = TU_R(0.2);
    g.col[1][1] = tu_inf();
    expect_force_failure(&g, NULL, f, SC_ERR_NONFINITE_INPUT);
    g.col[1][1] = 0;
    m.length_m = 0;
    tu_set3(m.origin, 0, 0, 0);
    expect_force_failure(&g, &m, f, SC_ERR_BAD_PARAM);
    m.length_m = TU_R(0.5);
    m.origin[2] = tu_nan();
    expect_force_failure(&g, &m, f, SC_ERR_NONFINITE_INPUT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_force_exact),
        cmocka_unit_test(test_force_least_squares),
        cmocka_unit_test(test_force_full_basis),
        cmocka_unit_test(test_force_groove),
        cmocka_unit_test(test_force_frame_invariance),
        cmocka_unit_test(test_force_dependent_and_errors),
    };
    return cmocka_run_group_tests_name(SC_REAL_IS_FLOAT ? "force (float)" : "force (double)", tests, NULL, NULL);
}
