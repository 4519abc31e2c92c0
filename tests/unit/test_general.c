/* General model of 0..5 contacts (general.h): the twist space is the set of
 * twists compatible with every contact, the basis is orthonormal in the
 * metric, the normal twists move one contact alone along its normal, and the
 * two- and three-point bases span the same space. */
#include "testutil.h"

#include <math.h>
#include <string.h>

static void check_general(const sc_contact *c, unsigned k, const sc_metric *want_metric, const sc_general *g)
{
    unsigned a, b;
    TU_TRUE(tu_general_finite(g));
    TU_UINT(g->n_contacts, k);
    if (k > 0u) {
        TU_TRUE(memcmp(g->contact, c, sizeof(sc_contact) * k) == 0);
    }
    TU_NEAR(g->metric.length_m, want_metric->length_m, TU_TOL);
    TU_VEC_NEAR(g->metric.origin, want_metric->origin, 3u, TU_TOL);
    TU_UINT(g->twist.n, 6u - k);
    TU_UINT(g->wrench.n, k);
    TU_UINT(g->normal_twist.n, k);
    for (a = 6u - k; a < SC_MAX_DOF; ++a) {
        TU_TRUE(tu_reals_zero(g->twist.col[a], 6u));
    }
    for (a = k; a < SC_MAX_DOF; ++a) {
        TU_TRUE(tu_reals_zero(g->wrench.col[a], 6u) && tu_reals_zero(g->normal_twist.col[a], 6u));
    }
    /* orthonormal in the metric, compatible with every contact */
    for (a = 0; a < 6u - k; ++a) {
        for (b = 0; b < 6u - k; ++b) {
            TU_NEAR(tu_metric_twist_dot(&g->metric, g->twist.col[a], g->twist.col[b]), a == b ? 1 : 0, TU_TOLX(100));
        }
        for (b = 0; b < k; ++b) {
            TU_NEAR(tu_normal_velocity(g->twist.col[a], &c[b]), 0, TU_TOLX(100));
        }
    }
    TU_UINT(tu_basis_rank_metric(&g->twist, &g->metric, TU_R(1e-3)), 6u - k);
    /* G: unit normal forces, reciprocal to the twist space */
    for (b = 0; b < k; ++b) {
        sc_real f[6];
        tu_contact_wrench(&c[b], f);
        TU_VEC_NEAR(g->wrench.col[b], f, 6u, TU_TOLX(10));
        for (a = 0; a < 6u - k; ++a) {
            TU_NEAR(sc_reciprocal(g->twist.col[a], g->wrench.col[b]), 0, TU_TOLX(100));
        }
    }
    /* normal twist c: contact c at +1 m/s along e_c, the others in their
     * planes, and least metric norm (orthogonal to the twist space) */
    for (a = 0; a < k; ++a) {
        for (b = 0; b < k; ++b) {
            TU_NEAR(tu_normal_velocity(g->normal_twist.col[a], &c[b]), a == b ? 1 : 0, TU_TOLX(100));
        }
        for (b = 0; b < 6u - k; ++b) {
            sc_real scale = tu_sqrt(tu_metric_twist_dot(&g->metric, g->normal_twist.col[a], g->normal_twist.col[a]));
            TU_NEAR(tu_metric_twist_dot(&g->metric, g->normal_twist.col[a], g->twist.col[b]) / scale, 0,
                    TU_TOLX(100));
        }
    }
}

static void test_general_random(void **state)
{
    tu_rng rng;
    unsigned k, n;
    (void)state;
    tu_rng_seed(&rng, 601u);
    for (k = 0; k <= SC_MAX_CONTACTS; ++k) {
        for (n = 0; n < TU_CASES; ++n) {
            sc_contact c[SC_MAX_CONTACTS];
            sc_metric m, dm;
            sc_general g;
            const int use_default = (n % 2u) == 0u;
            tu_rand_contacts_independent(&rng, k, c);
            tu_rand_metric(&rng, &m);
            tu_ctx("k %u case %u %s metric", k, n, use_default ? "default" : "random");
            tu_ctx_contacts(c, k);
            tu_ctx_vec("metric", &m.length_m, 1u);
            tu_ctx_vec("metric origin", m.origin, 3u);
            TU_STATUS(sc_metric_default(c, k, &dm), SC_OK);
            TU_STATUS(sc_general_compute(c, k, use_default ? NULL : &m, &g), SC_OK);
            check_general(c, k, use_default ? &dm : &m, &g);
        }
    }
    tu_ctx_clear();
}

static void test_metric_default_and_check(void **state)
{
    tu_rng rng;
    unsigned k, i;
    sc_metric m;
    sc_contact c[SC_MAX_CONTACTS + 1u];
    (void)state;
    tu_rng_seed(&rng, 602u);
    for (k = 0; k <= SC_MAX_CONTACTS; ++k) {
        sc_real o[3] = {0, 0, 0};
        for (i = 0; i < k; ++i) {
            tu_rand_contact(&rng, &c[i]);
            tu_axpy3(o, TU_R(1) / (sc_real)k, c[i].point, o);
        }
        TU_STATUS(sc_metric_default(c, k, &m), SC_OK);
        TU_NEAR(m.length_m, SC_DEFAULT_LENGTH_M, TU_TOL);
        TU_VEC_NEAR(m.origin, o, 3u, TU_TOLX(10));
        TU_STATUS(sc_metric_check(&m), SC_OK);
    }
    TU_STATUS(sc_metric_default(NULL, 0u, &m), SC_OK);
    TU_NEAR(m.length_m, SC_DEFAULT_LENGTH_M, TU_TOL);
    TU_TRUE(tu_reals_zero(m.origin, 3u));
    TU_STATUS(sc_metric_default(NULL, 2u, &m), SC_ERR_NULL_ARG);
    TU_STATUS(sc_metric_default(c, 1u, NULL), SC_ERR_NULL_ARG);
    TU_STATUS(sc_metric_default(c, SC_MAX_CONTACTS + 1u, &m), SC_ERR_BAD_COUNT);
    c[1].point[2] = tu_nan();
    TU_STATUS(sc_metric_default(c, 2u, &m), SC_ERR_NONFINITE_INPUT);
    /* check */
    m.length_m = TU_R(0.3);
    tu_set3(m.origin, 1, 2, 3);
    TU_STATUS(sc_metric_check(&m), SC_OK);
    m.length_m = 0;
    TU_STATUS(sc_metric_check(&m), SC_ERR_BAD_PARAM);
    m.length_m = TU_R(-0.1);
    TU_STATUS(sc_metric_check(&m), SC_ERR_BAD_PARAM);
    m.length_m = tu_nan();
    TU_STATUS(sc_metric_check(&m), SC_ERR_NONFINITE_INPUT);
    m.length_m = tu_inf();
    TU_STATUS(sc_metric_check(&m), SC_ERR_NONFINITE_INPUT);
    m.length_m = 1;
    m.origin[1] = -tu_inf();
    TU_STATUS(sc_metric_check(&m), SC_ERR_NONFINITE_INPUT);
    TU_STATUS(sc_metric_check(NULL), SC_ERR_NULL_ARG);
}

/* The core clears its models with memset (SC_CLEAR): all-zero bits must
 * read as +0.0 in sc_real (IEEE 754), which C99 alone does not promise. */
static void test_zero_bits_are_zero(void **state)
{
    sc_real r[2];
    (void)state;
    memset(r, 0xA5, sizeof r);
    memset(r, 0, sizeof r);
    TU_TRUE(r[0] == (sc_real)0 && !signbit(r[0]) && r[1] == (sc_real)0);
}

static void expect_general_failure(const sc_contact *c, unsigned k, const sc_metric *m, sc_status want)
{
    sc_general g;
    tu_fill_garbage(&g, sizeof g);
    TU_STATUS(sc_general_compute(c, k, m, &g), want);
    TU_TRUE(tu_general_zero(&g));
}

static void test_general_dependent_and_errors(void **state)
{
    sc_contact c[SC_MAX_CONTACTS];
    sc_metric m;
    (void)state;
    /* two contacts on one line along their common normal */
    tu_set3(c[0].point, 0, 0, 0);
    tu_set3(c[0].normal, 0, 0, 1);
    tu_set3(c[1].point, 0, 0, 1);
    tu_set3(c[1].normal, 0, 0, 1);
    expect_general_failure(c, 2u, NULL, SC_ERR_DEPENDENT_CONTACTS);
    tu_set3(c[1].normal, 0, 0, -1);
    expect_general_failure(c, 2u, NULL, SC_ERR_DEPENDENT_CONTACTS);
    /* the same with a third, independent contact */
    tu_set3(c[2].point, 1, 0, 0);
    tu_set3(c[2].normal, 0, 1, 0);
    expect_general_failure(c, 3u, NULL, SC_ERR_DEPENDENT_CONTACTS);
    /* four contacts with parallel normals: their rows span only wx, wy, vz */
    tu_set3(c[0].point, 0, 0, 0);
    tu_set3(c[1].point, 1, 0, 0);
    tu_set3(c[2].point, 0, 1, TU_R(0.5));
    tu_set3(c[3].point, 1, 1, TU_R(-0.2));
    tu_set3(c[0].normal, 0, 0, 1);
    tu_set3(c[1].normal, 0, 0, -1);
    tu_set3(c[2].normal, 0, 0, 1);
    tu_set3(c[3].normal, 0, 0, 1);
    expect_general_failure(c, 4u, NULL, SC_ERR_DEPENDENT_CONTACTS);
    /* ...three of them are independent */
    {
        sc_general g;
        TU_STATUS(sc_general_compute(c, 3u, NULL, &g), SC_OK);
        TU_STATUS(sc_metric_default(c, 3u, &m), SC_OK);
        check_general(c, 3u, &m, &g);
    }
    /* counts, pointers, numbers */
    expect_general_failure(c, SC_MAX_CONTACTS + 1u, NULL, SC_ERR_BAD_COUNT);
    expect_general_failure(NULL, 2u, NULL, SC_ERR_NULL_ARG);
    TU_STATUS(sc_general_compute(c, 2u, NULL, NULL), SC_ERR_NULL_ARG);
    tu_set3(c[1].normal, 0, 0, 0);
    expect_general_failure(c, 2u, NULL, SC_ERR_ZERO_NORMAL);
    tu_set3(c[1].normal, 0, TU_R(1.2), 0);
    expect_general_failure(c, 2u, NULL, SC_ERR_NONUNIT_NORMAL);
    tu_set3(c[1].normal, 0, 1, 0);
    c[1].point[0] = tu_nan();
    expect_general_failure(c, 2u, NULL, SC_ERR_NONFINITE_INPUT);
    c[1].point[0] = 1;
    m.length_m = 0;
    tu_set3(m.origin, 0, 0, 0);
    expect_general_failure(c, 2u, &m, SC_ERR_BAD_PARAM);
    m.length_m = TU_R(0.2);
    m.origin[0] = tu_inf();
    expect_general_failure(c, 2u, &m, SC_ERR_NONFINITE_INPUT);
    /* huge: a status and finite output */
    {
        sc_general g;
        sc_status st;
        tu_set3(c[0].point, TU_HUGE, 0, -TU_HUGE);
        tu_fill_garbage(&g, sizeof g);
        st = sc_general_compute(c, 2u, NULL, &g);
        TU_TRUE(tu_general_finite(&g));
        if (st != SC_OK) {
            TU_TRUE(tu_general_zero(&g));
        }
    }
}

/* Every column of b lies in the span of the orthonormal (metric) basis g. */
static void check_in_span(const sc_general *g, const sc_basis *b)
{
    unsigned a, c, i;
    for (a = 0; a < b->n; ++a) {
        sc_real proj[6] = {0, 0, 0, 0, 0, 0}, ps[6], bs[6];
        for (c = 0; c < g->twist.n; ++c) {
            const sc_real d = tu_metric_twist_dot(&g->metric, g->twist.col[c], b->col[a]);
            for (i = 0; i < 6u; ++i) {
                proj[i] += d * g->twist.col[c][i];
            }
        }
        tu_metric_twist_coords(&g->metric, proj, ps);
        tu_metric_twist_coords(&g->metric, b->col[a], bs);
        TU_VEC_NEAR(ps, bs, 6u, TU_TOLX(100));
    }
}

static void test_same_span_as_two_and_three_point(void **state)
{
    tu_rng rng;
    unsigned n, i;
    (void)state;
    tu_rng_seed(&rng, 603u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[3];
        sc_two_point tp;
        sc_general g;
        int same = -1;
        tu_rand_two_point(&rng, c);
        tu_ctx("two-point case %u", n);
        tu_ctx_contacts(c, 2u);
        TU_STATUS(sc_two_point_compute(c, &tp), SC_OK);
        TU_STATUS(sc_general_compute(c, 2u, NULL, &g), SC_OK);
        check_in_span(&g, &tp.twist);
        TU_STATUS(sc_basis_same_span(&tp.twist, &g.twist, NULL, 0, &same), SC_OK);
        TU_TRUE(same == 1);
        same = -1;
        TU_STATUS(sc_basis_same_span(&g.twist, &tp.twist, &g.metric, 0, &same), SC_OK);
        TU_TRUE(same == 1);
    }
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[3];
        sc_general g;
        tu_rand_three_point(&rng, c);
        TU_STATUS(sc_general_compute(c, 3u, NULL, &g), SC_OK);
        for (i = 0; i < 3u; ++i) {
            sc_three_point t3;
            int same = -1;
            tu_ctx("three-point case %u base %u", n, i);
            tu_ctx_contacts(c, 3u);
            TU_STATUS(sc_three_point_compute(c, i, &t3), SC_OK);
            check_in_span(&g, &t3.twist);
            TU_STATUS(sc_basis_same_span(&t3.twist, &g.twist, &g.metric, 0, &same), SC_OK);
            TU_TRUE(same == 1);
        }
    }
    tu_ctx_clear();
}

static void test_same_span_and_rank(void **state)
{
    tu_rng rng;
    unsigned n, a, i;
    (void)state;
    tu_rng_seed(&rng, 604u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c1[2], c2[2];
        sc_two_point t1, t2;
        sc_basis mixed, sub, fewer;
        sc_metric m;
        int same = -1;
        unsigned rank = 99;
        tu_rand_two_point(&rng, c1);
        tu_rand_two_point(&rng, c2);
        tu_rand_metric(&rng, &m);
        tu_ctx("case %u", n);
        tu_ctx_contacts(c1, 2u);
        tu_ctx_contacts(c2, 2u);
        TU_STATUS(sc_two_point_compute(c1, &t1), SC_OK);
        TU_STATUS(sc_two_point_compute(c2, &t2), SC_OK);
        /* different contact situations: different spaces */
        TU_STATUS(sc_basis_same_span(&t1.twist, &t2.twist, &m, 0, &same), SC_OK);
        TU_TRUE(same == 0);
        /* the same space in another basis (random invertible mix) */
        memset(&mixed, 0, sizeof mixed);
        mixed.n = 4u;
        for (a = 0; a < 4u; ++a) {
            sc_real q[4];
            tu_rand_vec(&rng, TU_R(-1), TU_R(1), q, 4u);
            q[a] += 3; /* diagonally dominant: invertible */
            tu_basis_combine(&t1.twist, q, mixed.col[a]);
        }
        same = -1;
        TU_STATUS(sc_basis_same_span(&t1.twist, &mixed, &m, 0, &same), SC_OK);
        TU_TRUE(same == 1);
        same = -1;
        TU_STATUS(sc_basis_same_span(&mixed, &t1.twist, NULL, 0, &same), SC_OK);
        TU_TRUE(same == 1);
        /* a 3-dimensional subspace is not the same span */
        memcpy(&sub, &t1.twist, sizeof sub);
        sub.n = 3u;
        memset(sub.col[3], 0, sizeof sub.col[3]);
        same = -1;
        TU_STATUS(sc_basis_same_span(&sub, &t1.twist, &m, 0, &same), SC_OK);
        TU_TRUE(same == 0);
        /* a dependent basis has the rank of its span */
        TU_STATUS(sc_basis_rank(&t1.twist, &m, &rank), SC_OK);
        TU_UINT(rank, 4u);
        memcpy(&fewer, &mixed, sizeof fewer);
        fewer.n = 6u;
        for (i = 0; i < 6u; ++i) {
            fewer.col[4][i] = mixed.col[0][i] - TU_R(2) * mixed.col[1][i];
            fewer.col[5][i] = TU_R(0.5) * mixed.col[2][i] + mixed.col[3][i];
        }
        TU_STATUS(sc_basis_rank(&fewer, &m, &rank), SC_OK);
        TU_UINT(rank, 4u);
        TU_STATUS(sc_basis_rank(&fewer, NULL, &rank), SC_OK);
        TU_UINT(rank, 4u);
        same = -1;
        TU_STATUS(sc_basis_same_span(&fewer, &t1.twist, &m, 0, &same), SC_OK);
        TU_TRUE(same == 1);
    }
    tu_ctx_clear();
    /* random bases of every rank */
    for (n = 0; n < TU_CASES; ++n) {
        const unsigned cols = 1u + tu_rand_below(&rng, 6u);
        const unsigned rk = tu_rand_below(&rng, cols + 1u);
        sc_real gen[6][6];
        sc_basis b;
        unsigned rank = 99;
        memset(&b, 0, sizeof b);
        b.n = cols;
        for (a = 0; a < rk; ++a) {
            tu_rand_vec(&rng, TU_R(-1), TU_R(1), gen[a], 6u);
        }
        for (a = 0; a < cols; ++a) {
            unsigned g2;
            for (g2 = 0; g2 < rk; ++g2) {
                const sc_real w = tu_rand_range(&rng, TU_R(-1), TU_R(1));
                for (i = 0; i < 6u; ++i) {
                    b.col[a][i] += w * gen[g2][i];
                }
            }
        }
        if (tu_basis_rank_metric(&b, NULL, TU_R(0.02)) != rk) {
            continue;
        }
        tu_ctx("rank case %u: %u columns of rank %u", n, cols, rk);
        TU_STATUS(sc_basis_rank(&b, NULL, &rank), SC_OK);
        TU_UINT(rank, rk);
    }
    tu_ctx_clear();
}

static void test_basis_errors(void **state)
{
    sc_basis a, b;
    unsigned rank;
    int same;
    (void)state;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    a.n = 1u;
    a.col[0][0] = 1;
    b.n = 1u;
    b.col[0][3] = 1;
    TU_STATUS(sc_basis_same_span(&a, &b, NULL, 0, &same), SC_OK);
    TU_TRUE(same == 0);
    TU_STATUS(sc_basis_same_span(&a, &a, NULL, 0, &same), SC_OK);
    TU_TRUE(same == 1);
    TU_STATUS(sc_basis_same_span(NULL, &b, NULL, 0, &same), SC_ERR_NULL_ARG);
    TU_STATUS(sc_basis_same_span(&a, NULL, NULL, 0, &same), SC_ERR_NULL_ARG);
    TU_STATUS(sc_basis_same_span(&a, &b, NULL, 0, NULL), SC_ERR_NULL_ARG);
    TU_STATUS(sc_basis_rank(NULL, NULL, &rank), SC_ERR_NULL_ARG);
    TU_STATUS(sc_basis_rank(&a, NULL, NULL), SC_ERR_NULL_ARG);
    TU_STATUS(sc_basis_rank(&a, NULL, &rank), SC_OK);
    TU_UINT(rank, 1u);
    b.n = SC_MAX_DOF + 1u;
    TU_STATUS(sc_basis_rank(&b, NULL, &rank), SC_ERR_BAD_COUNT);
    TU_STATUS(sc_basis_same_span(&a, &b, NULL, 0, &same), SC_ERR_BAD_COUNT);
    b.n = 1u;
    b.col[0][2] = tu_nan();
    TU_STATUS(sc_basis_rank(&b, NULL, &rank), SC_ERR_NONFINITE_INPUT);
    TU_STATUS(sc_basis_same_span(&a, &b, NULL, 0, &same), SC_ERR_NONFINITE_INPUT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_general_random),
        cmocka_unit_test(test_metric_default_and_check),
        cmocka_unit_test(test_general_dependent_and_errors),
        cmocka_unit_test(test_same_span_as_two_and_three_point),
        cmocka_unit_test(test_same_span_and_rank),
        cmocka_unit_test(test_basis_errors),
        cmocka_unit_test(test_zero_bits_are_zero),
    };
    return cmocka_run_group_tests_name(SC_REAL_IS_FLOAT ? "general (float)" : "general (double)", tests, NULL, NULL);
}
