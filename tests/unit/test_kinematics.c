/* The per-cycle kinematics of kinematics.h (the prepared arm, the factored
 * damped least squares), the split Cholesky of linalg.h and the
 * force-controlled twists of general.h, checked against the one-call
 * routines they replace and against their defining properties: a one-joint
 * arm whose flange traces (cos q, sin q), Jacobian columns that are the
 * derivative of the forward kinematics, a DLS that is the damped normal
 * equations, and normal twists that move one contact alone. */
#include "testutil.h"

#include <math.h>
#include "seamctl/kinematics.h"

#include <string.h>

/* float: the angles' own quantisation (ulp(2 pi) / 2 = 2.4e-7) dominates */
#if SC_REAL_IS_FLOAT
#define KIN_TRIG_TOL TU_R(1e-7)
#define KIN_TOL TU_R(2e-5)
#else
#define KIN_TRIG_TOL TU_R(1e-15)
#define KIN_TOL TU_R(1e-12)
#endif

static void rand_q(tu_rng *rng, sc_real q[6])
{
    tu_rand_vec(rng, -TU_R(2) * TU_PI, TU_R(2) * TU_PI, q, 6u);
}

/* the UR5e-like arm, prepared, and a generator seeded for one test */
static void ur5e_prepared(uint64_t seed, tu_rng *rng, sc_arm *arm, sc_kin_arm *k)
{
    tu_rng_seed(rng, seed);
    sc_arm_ur5e(arm);
    assert_int_equal(sc_kin_prepare(arm, k), SC_OK);
}

/* a one-joint arm: a_0 = 1, all else 0: the flange origin is (cos q, sin q, 0) */
static void test_sincos_through_fk(void **state)
{
    sc_arm arm;
    sc_kin_arm k;
    sc_frame f;
    sc_basis jac;
    unsigned i;
    sc_real err = TU_R(0);
    (void)state;
    sc_arm_ur5e(&arm);
    memset(arm.a_m, 0, sizeof arm.a_m);
    memset(arm.d_m, 0, sizeof arm.d_m);
    memset(arm.alpha_rad, 0, sizeof arm.alpha_rad);
    arm.a_m[0] = TU_R(1);
    assert_int_equal(sc_kin_prepare(&arm, &k), SC_OK);
    for (i = 0; i <= 200000u; ++i) {
        /* -1024..1024 rad, dense around the joint range */
        const sc_real x = (i <= 100000u) ? (TU_R(i) - TU_R(50000)) * TU_R(4) * TU_PI / TU_R(50000)
                                         : (TU_R(i) - TU_R(150000)) * TU_R(1024) / TU_R(50000);
        const sc_real q[6] = {x, TU_R(0), TU_R(0), TU_R(0), TU_R(0), TU_R(0)};
        const double xd = (double)x;
        assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f, &jac), SC_OK);
        err = tu_max(err, (sc_real)fabs((double)f.origin[0] - cos(xd)));
        err = tu_max(err, (sc_real)fabs((double)f.origin[1] - sin(xd)));
        err = tu_max(err, (sc_real)fabs((double)f.rot[0][0] - cos(xd)));
        err = tu_max(err, (sc_real)fabs((double)f.rot[1][0] - sin(xd)));
    }
    TU_TRUE(err <= KIN_TRIG_TOL);
}

static void test_prepared_matches_fk(void **state)
{
    sc_arm arm;
    sc_kin_arm k;
    tu_rng rng;
    unsigned n, i;
    (void)state;
    ur5e_prepared(0x4B494E31u, &rng, &arm, &k);
    for (n = 0; n < TU_CASES; ++n) {
        sc_real q[6];
        sc_frame f1, f2;
        sc_basis j1, j2;
        rand_q(&rng, q);
        assert_int_equal(sc_kin_fk(&arm, q, &f1, NULL), SC_OK);
        assert_int_equal(sc_kin_jacobian(&arm, q, &j1), SC_OK);
        assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f2, &j2), SC_OK);
        assert_int_equal(j2.n, 6u);
        TU_VEC_NEAR(&f1.rot[0][0], &f2.rot[0][0], 9u, KIN_TOL);
        TU_VEC_NEAR(f1.origin, f2.origin, 3u, KIN_TOL);
        for (i = 0; i < 6u; ++i) {
            TU_VEC_NEAR(j1.col[i], j2.col[i], 6u, KIN_TOL);
        }
    }
}

/* column i is d(flange)/d(q_i): the flange origin moves at v + w x o */
static void test_jacobian_is_derivative(void **state)
{
    sc_arm arm;
    sc_kin_arm k;
    tu_rng rng;
    unsigned n, i;
    (void)state;
    ur5e_prepared(0x4B494E32u, &rng, &arm, &k);
    for (n = 0; n < 20u; ++n) {
        sc_real q[6];
        sc_frame f0, fp, fm;
        sc_basis jac, dummy;
        rand_q(&rng, q);
        assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f0, &jac), SC_OK);
        for (i = 0; i < 6u; ++i) {
            sc_real qp[6], qm[6], fd[3], v[3];
            memcpy(qp, q, sizeof qp);
            memcpy(qm, q, sizeof qm);
            qp[i] += TU_FD_STEP;
            qm[i] -= TU_FD_STEP;
            assert_int_equal(sc_kin_prepared_fk_jacobian(&k, qp, &fp, &dummy), SC_OK);
            assert_int_equal(sc_kin_prepared_fk_jacobian(&k, qm, &fm, &dummy), SC_OK);
            tu_sub3(fp.origin, fm.origin, fd);
            tu_scale3(fd, TU_R(1) / (TU_R(2) * TU_FD_STEP), fd);
            tu_point_velocity(jac.col[i], f0.origin, v);
            TU_VEC_NEAR(fd, v, 3u, TU_TOL_FD);
        }
    }
}

static void test_prepare_refuses(void **state)
{
    sc_arm arm;
    sc_kin_arm k;
    sc_frame f;
    sc_basis jac;
    sc_real q[6] = {TU_R(0), TU_R(0), TU_R(0), TU_R(0), TU_R(0), TU_R(0)};
    (void)state;
    sc_arm_ur5e(&arm);
    arm.qd_max_rad_s[2] = TU_R(0);
    assert_int_equal(sc_kin_prepare(&arm, &k), SC_ERR_BAD_PARAM);
    TU_TRUE(k.cos_alpha[0] == TU_R(0));
    arm.qd_max_rad_s[2] = tu_nan();
    assert_int_equal(sc_kin_prepare(&arm, &k), SC_ERR_NONFINITE_INPUT);
    assert_int_equal(sc_kin_prepare(NULL, &k), SC_ERR_NULL_ARG);
    assert_int_equal(sc_kin_prepare(&arm, NULL), SC_ERR_NULL_ARG);
    sc_arm_ur5e(&arm);
    assert_int_equal(sc_kin_prepare(&arm, &k), SC_OK);
    q[3] = tu_inf();
    assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f, &jac), SC_ERR_NONFINITE_INPUT);
    assert_int_equal(jac.n, 0u);
    TU_TRUE(f.rot[0][0] == TU_R(0));
    assert_int_equal(sc_kin_prepared_fk_jacobian(NULL, q, &f, &jac), SC_ERR_NULL_ARG);
}

/* the refinement on the residual (a second solve on the same factor)
 * shrinks it */
static void test_dls_factored(void **state)
{
    sc_arm arm;
    sc_kin_arm k;
    tu_rng rng;
    unsigned n, i, r;
    (void)state;
    ur5e_prepared(0x4B494E33u, &rng, &arm, &k);
    for (n = 0; n < TU_CASES; ++n) {
        sc_real q[6], t[6], qd1[6], res[6], dq[6], s1;
        sc_frame f;
        sc_basis jac;
        sc_metric m;
        sc_ik_limits lim;
        sc_kin_dls_factored fac;
        rand_q(&rng, q);
        tu_rand_vec(&rng, -TU_R(0.2), TU_R(0.2), t, 6u);
        assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f, &jac), SC_OK);
        m.length_m = TU_R(0.1);
        tu_copy3(f.origin, m.origin);
        lim.damping = TU_R(0.01);
        lim.speed_max_m_s = TU_R(0.1);
        lim.rate_max_rad_s = TU_R(0.5);
        lim.joint_speed_scale = TU_R(0.3);
        assert_int_equal(sc_kin_dls_factor(&jac, &m, lim.damping, &fac), SC_OK);
        assert_int_equal(sc_kin_dls_solve(&fac, k.qd_max_rad_s, &lim, t, qd1, &s1), SC_OK);
        /* unlimited solves: the residual of a refined solution is smaller */
        if (s1 == TU_R(1)) {
            sc_real n1 = TU_R(0), n2 = TU_R(0), ts[6];
            for (r = 0; r < 6u; ++r) {
                res[r] = t[r];
                for (i = 0; i < 6u; ++i) {
                    res[r] -= jac.col[i][r] * qd1[i];
                }
            }
            assert_int_equal(sc_kin_dls_solve(&fac, k.qd_max_rad_s, &lim, res, dq, NULL), SC_OK);
            for (r = 0; r < 6u; ++r) {
                ts[r] = res[r];
                for (i = 0; i < 6u; ++i) {
                    ts[r] -= jac.col[i][r] * dq[i];
                }
            }
            n1 = tu_norm6(res);
            n2 = tu_norm6(ts);
            TU_TRUE(n2 <= n1 + TU_TOL);
        }
    }
}

static void test_dls_factor_refuses(void **state)
{
    sc_arm arm;
    sc_kin_arm k;
    sc_frame f;
    sc_basis jac;
    sc_metric m = {TU_R(0.1), {TU_R(0), TU_R(0), TU_R(0)}};
    sc_kin_dls_factored fac;
    sc_ik_limits lim = {TU_R(0.01), TU_R(0.1), TU_R(0.5), TU_R(1)};
    sc_real q[6] = {TU_R(0.1), TU_R(-1), TU_R(1), TU_R(0.2), TU_R(0.3), TU_R(0.4)};
    sc_real t[6] = {TU_R(0), TU_R(0), TU_R(0), TU_R(0.01), TU_R(0), TU_R(0)}, qd[6];
    (void)state;
    sc_arm_ur5e(&arm);
    assert_int_equal(sc_kin_prepare(&arm, &k), SC_OK);
    assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f, &jac), SC_OK);
    assert_int_equal(sc_kin_dls_factor(&jac, &m, -TU_R(1), &fac), SC_ERR_BAD_PARAM);
    assert_int_equal(sc_kin_dls_factor(&jac, &m, tu_nan(), &fac), SC_ERR_NONFINITE_INPUT);
    jac.col[4][2] = tu_inf();
    assert_int_equal(sc_kin_dls_factor(&jac, &m, TU_R(0.01), &fac), SC_ERR_NONFINITE_INPUT);
    jac.col[4][2] = tu_nan();
    assert_int_equal(sc_kin_dls_factor(&jac, &m, TU_R(0.01), &fac), SC_ERR_NONFINITE_INPUT);
    jac.n = 5u;
    assert_int_equal(sc_kin_dls_factor(&jac, &m, TU_R(0.01), &fac), SC_ERR_BAD_COUNT);
    assert_int_equal(sc_kin_prepared_fk_jacobian(&k, q, &f, &jac), SC_OK);
    assert_int_equal(sc_kin_dls_factor(&jac, &m, TU_R(0.01), &fac), SC_OK);
    t[1] = tu_nan();
    assert_int_equal(sc_kin_dls_solve(&fac, k.qd_max_rad_s, &lim, t, qd, NULL), SC_ERR_NONFINITE_INPUT);
    TU_TRUE(qd[0] == TU_R(0));
    t[1] = TU_R(0);
    lim.joint_speed_scale = TU_R(2);
    assert_int_equal(sc_kin_dls_solve(&fac, k.qd_max_rad_s, &lim, t, qd, NULL), SC_ERR_BAD_PARAM);
    /* undamped and rank-deficient: a zero Jacobian gives a zero pivot exactly */
    memset(&jac.col[0][0], 0, sizeof jac.col);
    assert_int_equal(sc_kin_dls_factor(&jac, &m, TU_R(0), &fac), SC_ERR_SINGULAR);
    assert_int_equal(sc_kin_dls_factor(&jac, &m, TU_R(0.01), &fac), SC_OK);
}

/* Textbook Cholesky of the leading n x n block (column by column, sums from
 * k = 0 up) and its substitutions: the oracle of the straight-line core. */
static int ref_chol(unsigned n, const sc_real a[6][6], sc_real l[6][6])
{
    unsigned i, j, k;
    for (j = 0; j < n; ++j) {
        sc_real d = a[j][j];
        for (k = 0; k < j; ++k) {
            d -= l[j][k] * l[j][k];
        }
        if (!(d > TU_R(0))) {
            return -1;
        }
        l[j][j] = tu_sqrt(d);
        for (i = j + 1u; i < n; ++i) {
            sc_real s = a[i][j];
            for (k = 0; k < j; ++k) {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    return 0;
}

static void ref_subst(unsigned n, const sc_real l[6][6], const sc_real b[6], sc_real x[6])
{
    sc_real y[6];
    unsigned i, k;
    for (i = 0; i < n; ++i) {
        sc_real s = b[i];
        for (k = 0; k < i; ++k) {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    for (i = n; i-- > 0u;) {
        sc_real s = y[i];
        for (k = i + 1u; k < n; ++k) {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
}

/* sc_chol_factor6/subst6 on systems of size 1..6 (identity-padded): the
 * textbook loops' factor and solution bit for bit, zero padding in x, and
 * the solution solves A x = b; non-positive-definite matrices are refused */
static void test_chol_split(void **state)
{
    tu_rng rng;
    unsigned n, sz, i, j, k;
    (void)state;
    tu_rng_seed(&rng, 0x4B494E34u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_real b[6][6], a[6][6], l[6][6], lref[6][6], rhs[6], x1[6], x2[6];
        sz = 1u + n % 6u;
        tu_rand_vec(&rng, -TU_R(1), TU_R(1), &b[0][0], 36u);
        for (i = 0; i < 6u; ++i) {
            for (j = 0; j < 6u; ++j) {
                sc_real s = (i == j) ? TU_R(0.1) : TU_R(0);
                for (k = 0; k < 6u; ++k) {
                    s += b[i][k] * b[j][k];
                }
                /* the size-sz system, padded with an identity block */
                a[i][j] = (i < sz && j < sz) ? s : ((i == j) ? TU_R(1) : TU_R(0));
            }
        }
        tu_rand_vec(&rng, -TU_R(1), TU_R(1), rhs, 6u);
        for (i = sz; i < 6u; ++i) {
            rhs[i] = TU_R(0);
        }
        for (i = 0; i < 6u; ++i) {
            for (j = 0; j < 6u; ++j) {
                l[i][j] = TU_R(-7);
            }
        }
        memcpy(lref, l, sizeof lref);
        assert_int_equal(ref_chol(sz, (const sc_real(*)[6])a, lref), 0);
        assert_int_equal(sc_chol_factor6((const sc_real(*)[6])a, l), SC_OK);
        for (i = 0; i < sz; ++i) {
            TU_TRUE(memcmp(l[i], lref[i], (i + 1u) * sizeof l[i][0]) == 0);
        }
        for (i = 0; i < 6u; ++i) {
            for (j = i + 1u; j < 6u; ++j) {
                TU_TRUE(l[i][j] == TU_R(-7)); /* the upper triangle is not written */
            }
        }
        ref_subst(sz, (const sc_real(*)[6])lref, rhs, x2);
        sc_chol_subst6((const sc_real(*)[6])l, rhs, x1);
        TU_TRUE(memcmp(x1, x2, sz * sizeof x1[0]) == 0);
        for (i = sz; i < 6u; ++i) {
            TU_TRUE(x1[i] == TU_R(0));
        }
        for (i = 0; i < sz; ++i) {
            sc_real r = -rhs[i];
            for (j = 0; j < sz; ++j) {
                r += ((j <= i) ? a[i][j] : a[j][i]) * x1[j];
            }
            TU_NEAR(r, TU_R(0), TU_TOL);
        }
    }
    {
        sc_real a[6][6], l[6][6];
        memset(a, 0, sizeof a);
        assert_int_equal(sc_chol_factor6((const sc_real(*)[6])a, l), SC_ERR_SINGULAR);
        a[0][0] = a[1][1] = a[2][2] = TU_R(1); /* a 3 x 3 block that is fine, then a zero pivot */
        assert_int_equal(sc_chol_factor6((const sc_real(*)[6])a, l), SC_ERR_SINGULAR);
        a[3][3] = a[4][4] = TU_R(1);
        assert_int_equal(sc_chol_factor6((const sc_real(*)[6])a, l), SC_ERR_SINGULAR); /* last pivot 0 */
        a[5][5] = TU_R(4);
        a[5][0] = TU_R(1);
        assert_int_equal(sc_chol_factor6((const sc_real(*)[6])a, l), SC_OK);
        TU_NEAR(l[5][5] * l[5][5], TU_R(3), TU_TOL); /* 4 - l50^2 */
    }
}

/* the normal twists alone are sc_general_compute's, bit for bit; twist i
 * moves contact i along +e_i at 1 m/s and no other contact along its normal */
static void test_general_normal_twists(void **state)
{
    tu_rng rng;
    unsigned n, kc, i, j;
    (void)state;
    tu_rng_seed(&rng, 0x4B494E35u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[3];
        sc_general g;
        sc_basis nt;
        sc_metric m = {TU_R(0.1), {TU_R(0.01), TU_R(0.02), TU_R(0.3)}};
        kc = 1u + n % 3u;
        for (i = 0; i < kc; ++i) {
            tu_rand_vec(&rng, -TU_R(0.1), TU_R(0.1), c[i].point, 3u);
            tu_rand_unit3(&rng, c[i].normal);
        }
        if (sc_general_compute(c, kc, &m, &g) != SC_OK) {
            continue;
        }
        assert_int_equal(sc_general_normal_twists(c, kc, &m, &nt), SC_OK);
        assert_int_equal(nt.n, kc);
        TU_TRUE(memcmp(&nt.col[0][0], &g.normal_twist.col[0][0], sizeof(sc_real) * 6u * kc) == 0);
        for (i = 0; i < kc; ++i) {
            for (j = 0; j < kc; ++j) {
                TU_NEAR(tu_normal_velocity(nt.col[i], &c[j]), (i == j) ? TU_R(1) : TU_R(0), TU_TOLX(10));
            }
        }
    }
    {
        sc_contact c[2];
        sc_basis nt;
        sc_metric m = {TU_R(0.1), {TU_R(0), TU_R(0), TU_R(0)}};
        tu_set3(c[0].point, TU_R(0), TU_R(0), TU_R(0));
        tu_set3(c[0].normal, TU_R(0), TU_R(0), TU_R(1));
        c[1] = c[0];
        assert_int_equal(sc_general_normal_twists(c, 2u, &m, &nt), SC_ERR_DEPENDENT_CONTACTS);
        assert_int_equal(nt.n, 0u);
        assert_int_equal(sc_general_normal_twists(c, 2u, NULL, &nt), SC_ERR_NULL_ARG);
        assert_int_equal(sc_general_normal_twists(c, 0u, &m, &nt), SC_OK);
        assert_int_equal(nt.n, 0u);
        c[1].normal[0] = tu_nan();
        assert_int_equal(sc_general_normal_twists(c, 2u, &m, &nt), SC_ERR_NONFINITE_INPUT);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sincos_through_fk),
        cmocka_unit_test(test_prepared_matches_fk),
        cmocka_unit_test(test_jacobian_is_derivative),
        cmocka_unit_test(test_prepare_refuses),
        cmocka_unit_test(test_dls_factored),
        cmocka_unit_test(test_dls_factor_refuses),
        cmocka_unit_test(test_chol_split),
        cmocka_unit_test(test_general_normal_twists),
    };
    return cmocka_run_group_tests_name(SC_REAL_IS_FLOAT ? "kinematics (float)" : "kinematics (double)", tests,
                                       NULL, NULL);
}
