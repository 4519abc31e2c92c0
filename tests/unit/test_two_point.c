/* Two-point contact model (two_point.h): the twist basis Roll, Pitch, Yaw,
 * Slide, the Slip twist, the wrench basis and the position-level distances,
 * each checked against its geometric meaning (ERRATA.md Sect. 2.2) on random
 * non-degenerate situations. */
#include "testutil.h"

#include <string.h>

/* Environment fixed (tangent planes of c), tool points p1, p2, pt anywhere:
 * the four distances of the header, recomputed from geometry. */
static void distance_values(const sc_contact c[2], const sc_real p1[3], const sc_real p2[3], const sc_real pt[3],
                            const sc_real ref[3], sc_real out[4])
{
    sc_real axis[3], q[3], s, x1[3], d[3];
    tu_seam_reference(&c[0], &c[1], axis, q, &s);
    tu_scale3(axis, TU_R(-1), x1);
    out[SC_DIST_D1] = tu_seam_signed_distance(&c[0], &c[1], p1);
    tu_sub3(pt, c[0].point, d);
    out[SC_DIST_TOOL_Z] = tu_dot3(c[0].normal, d);
    tu_sub3(p2, p1, d);
    out[SC_DIST_P2_X] = tu_dot3(x1, d);
    tu_sub3(p1, ref, d);
    out[SC_DIST_ALONG] = tu_dot3(x1, d);
}

/* Roll, Pitch, Yaw, Slide in parallel frame 1 (errata closed forms). */
static void closed_form_basis(sc_real px, sc_real py, sc_real pz, sc_real s, sc_real c, sc_real j[4][6])
{
    memset(j, 0, sizeof(sc_real) * 24u);
    j[SC_ROLL][0] = 1;
    j[SC_ROLL][4] = pz - py * c / s;
    j[SC_PITCH][1] = -s;
    j[SC_PITCH][2] = -c;
    j[SC_PITCH][3] = pz * s - py * c;
    j[SC_YAW][2] = 1;
    j[SC_YAW][4] = -px;
    j[SC_SLIDE][3] = 1;
}

/* A rotation twist with unit angular speed about an axis with direction dir. */
static void check_rotation_about(const sc_real t[6], const sc_real dir[3], sc_real axis_point[3])
{
    sc_real pitch;
    TU_VEC_NEAR(t, dir, 3u, TU_TOLX(10));
    tu_twist_axis(t, axis_point, &pitch);
    TU_NEAR(pitch, 0, TU_TOLX(10));
}

/* The point r lies in the plane through p with normal n. */
static void check_in_plane(const sc_real r[3], const sc_real p[3], const sc_real n[3])
{
    sc_real d[3];
    tu_sub3(r, p, d);
    TU_NEAR(tu_dot3(d, n), 0, TU_TOLX(100));
}

static void check_model(const sc_contact c[2], const sc_two_point *m)
{
    const sc_real *p1 = c[0].point, *p2 = c[1].point, *e1 = c[0].normal, *e2 = c[1].normal;
    sc_real axis[3], q[3], s, x1[3], par1[3], par2[3], p[3], r[3], cl[4][6], t[6];
    unsigned a, b;
    sc_seam seam;
    TU_TRUE(tu_two_point_finite(m));
    TU_TRUE(memcmp(m->contact, c, sizeof m->contact) == 0);
    TU_STATUS(sc_seam_compute(&c[0], &c[1], &seam), SC_OK);
    TU_TRUE(memcmp(&seam, &m->seam, sizeof seam) == 0);
    TU_UINT(m->twist.n, 4u);
    TU_UINT(m->twist_par.n, 4u);
    TU_UINT(m->wrench.n, 2u);
    TU_UINT(m->wrench_par.n, 2u);
    /* unused columns are zero (sc_basis contract) */
    for (a = 4u; a < SC_MAX_DOF; ++a) {
        TU_TRUE(tu_reals_zero(m->twist.col[a], 6u) && tu_reals_zero(m->twist_par.col[a], 6u));
    }
    for (a = 2u; a < SC_MAX_DOF; ++a) {
        TU_TRUE(tu_reals_zero(m->wrench.col[a], 6u) && tu_reals_zero(m->wrench_par.col[a], 6u));
    }
    /* every basis twist keeps both contacts in their tangent planes */
    for (a = 0; a < 4u; ++a) {
        TU_NEAR(tu_normal_velocity(m->twist.col[a], &c[0]), 0, TU_TOLX(10));
        TU_NEAR(tu_normal_velocity(m->twist.col[a], &c[1]), 0, TU_TOLX(10));
    }
    /* G: unit normal forces through the contacts, reciprocal to J */
    for (b = 0; b < 2u; ++b) {
        sc_real f[6];
        tu_contact_wrench(&c[b], f);
        TU_VEC_NEAR(m->wrench.col[b], f, 6u, TU_TOLX(10));
        for (a = 0; a < 4u; ++a) {
            TU_NEAR(sc_reciprocal(m->twist.col[a], m->wrench.col[b]), 0, TU_TOLX(10));
            TU_NEAR(tu_power(m->twist.col[a], m->wrench.col[b]), 0, TU_TOLX(10));
        }
    }
    /* rank 4 */
    TU_UINT(tu_basis_rank_metric(&m->twist, NULL, TU_R(1e-3)), 4u);
    /* the errata's closed forms in frame 1, and frame 1 -> input frame */
    closed_form_basis(m->seam.p_par[0], m->seam.p_par[1], m->seam.p_par[2], m->seam.sin_sigma, m->seam.cos_sigma, cl);
    for (a = 0; a < 4u; ++a) {
        tu_ctx_vec("column", m->twist_par.col[a], 6u);
        TU_VEC_NEAR(m->twist_par.col[a], cl[a], 6u, TU_TOLX(10));
        sc_twist_to_parent(&m->seam.frame1, m->twist_par.col[a], t);
        TU_VEC_NEAR(t, m->twist.col[a], 6u, TU_TOLX(10));
    }
    for (b = 0; b < 2u; ++b) {
        sc_real f[6];
        sc_wrench_to_parent(&m->seam.frame1, m->wrench_par.col[b], f);
        TU_VEC_NEAR(f, m->wrench.col[b], 6u, TU_TOLX(10));
    }
    {
        const sc_real g1[6] = {0, 0, 1, 0, 0, 0};
        const sc_real e2p[3] = {0, -m->seam.sin_sigma, -m->seam.cos_sigma};
        sc_real g2[6];
        tu_copy3(e2p, g2);
        tu_cross3(m->seam.p_par, e2p, g2 + 3);
        TU_VEC_NEAR(m->wrench_par.col[0], g1, 6u, TU_TOLX(10));
        TU_VEC_NEAR(m->wrench_par.col[1], g2, 6u, TU_TOLX(10));
    }
    /* geometric meaning, in the input frame */
    tu_seam_reference(&c[0], &c[1], axis, q, &s);
    tu_scale3(axis, TU_R(-1), x1);
    tu_cross3(e1, axis, par1); /* normal of the parallel plane through {1} */
    tu_cross3(e2, axis, par2); /* normal of the parallel plane through {2} */
    /* Roll: about a line along the seam lying in both parallel planes */
    check_rotation_about(m->twist.col[SC_ROLL], x1, r);
    check_in_plane(r, p1, par1);
    check_in_plane(r, p2, par2);
    /* Pitch: direction e2, axis in the perpendicular plane at {1} and the parallel plane at {2} */
    check_rotation_about(m->twist.col[SC_PITCH], e2, r);
    check_in_plane(r, p1, axis);
    check_in_plane(r, p2, par2);
    /* Yaw: direction e1, axis in the parallel plane at {1} and the perpendicular plane at {2} */
    check_rotation_about(m->twist.col[SC_YAW], e1, r);
    check_in_plane(r, p1, par1);
    check_in_plane(r, p2, axis);
    /* Slide: pure translation along the seam */
    {
        const sc_real zero[3] = {0, 0, 0};
        TU_VEC_NEAR(m->twist.col[SC_SLIDE], zero, 3u, TU_TOLX(10));
        TU_VEC_NEAR(m->twist.col[SC_SLIDE] + 3, x1, 3u, TU_TOLX(10));
    }
    /* Slip: unit rotation about the line through both contacts */
    {
        sc_real u[3], w[3], coords[4], slip[6], np;
        const sc_real zero[3] = {0, 0, 0};
        const sc_real *pp = m->seam.p_par;
        const sc_real ss = m->seam.sin_sigma, cc = m->seam.cos_sigma;
        tu_sub3(p2, p1, p);
        np = tu_norm3(p);
        tu_scale3(p, TU_R(1) / np, w);
        TU_VEC_NEAR(m->slip, w, 3u, TU_TOLX(10));
        tu_point_velocity(m->slip, p1, u);
        TU_VEC_NEAR(u, zero, 3u, TU_TOLX(10));
        tu_point_velocity(m->slip, p2, u);
        TU_VEC_NEAR(u, zero, 3u, TU_TOLX(10));
        TU_NEAR(tu_normal_velocity(m->slip, &c[0]), 0, TU_TOLX(10));
        TU_NEAR(tu_normal_velocity(m->slip, &c[1]), 0, TU_TOLX(10));
        tu_basis_combine(&m->twist, m->slip_coords, slip);
        TU_VEC_NEAR(slip, m->slip, 6u, TU_TOLX(10));
        sc_twist_to_parent(&m->seam.frame1, m->slip_par, slip);
        TU_VEC_NEAR(slip, m->slip, 6u, TU_TOLX(10));
        tu_scale3(pp, TU_R(1) / np, w);
        TU_VEC_NEAR(m->slip_par, w, 3u, TU_TOLX(10));
        TU_VEC_NEAR(m->slip_par + 3, zero, 3u, TU_TOLX(10));
        coords[0] = pp[0] / np;
        coords[1] = -pp[1] / ss / np;
        coords[2] = (pp[2] - pp[1] * cc / ss) / np;
        coords[3] = (pp[1] / ss) * (pp[2] * ss - pp[1] * cc) / np;
        TU_VEC_NEAR(m->slip_coords, coords, 4u, TU_TOLX(10));
        /* the same from the seam alone (what a controller has) */
        TU_STATUS(sc_two_point_slip_coords(&m->seam, coords), SC_OK);
        TU_VEC_NEAR(coords, m->slip_coords, 4u, TU_TOLX(10));
    }
}

static void test_two_point_slip_coords_errors(void **state)
{
    sc_seam seam;
    sc_real coords[4] = {1, 1, 1, 1};
    const sc_real zero[4] = {0, 0, 0, 0};
    (void)state;
    memset(&seam, 0, sizeof seam);
    TU_STATUS(sc_two_point_slip_coords(NULL, coords), SC_ERR_NULL_ARG);
    TU_STATUS(sc_two_point_slip_coords(&seam, NULL), SC_ERR_NULL_ARG);
    /* not a computed seam: sin sigma = 0, then p = 0 */
    TU_STATUS(sc_two_point_slip_coords(&seam, coords), SC_ERR_RANGE);
    TU_VEC_NEAR(coords, zero, 4u, 0);
    seam.sin_sigma = TU_R(1);
    coords[0] = TU_R(1);
    TU_STATUS(sc_two_point_slip_coords(&seam, coords), SC_ERR_RANGE);
    TU_VEC_NEAR(coords, zero, 4u, 0);
}

static void test_two_point_random(void **state)
{
    tu_rng rng;
    unsigned n;
    (void)state;
    tu_rng_seed(&rng, 401u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[2];
        sc_two_point m;
        tu_rand_two_point(&rng, c);
        tu_ctx("case %u", n);
        tu_ctx_contacts(c, 2u);
        TU_STATUS(sc_two_point_compute(c, &m), SC_OK);
        check_model(c, &m);
    }
    tu_ctx_clear();
}

static void test_two_point_groove(void **state)
{
    /* floor z = 0 (normal +z), wall y = 1 (normal -y): parallel frame 1 is
     * the world frame at contact 1, p = [0.3, 0.6, 0.3], s = 1, c = 0 */
    sc_contact c[2];
    sc_two_point m;
    (void)state;
    tu_set3(c[0].point, TU_R(0.2), TU_R(0.4), 0);
    tu_set3(c[0].normal, 0, 0, 1);
    tu_set3(c[1].point, TU_R(0.5), 1, TU_R(0.3));
    tu_set3(c[1].normal, 0, -1, 0);
    TU_STATUS(sc_two_point_compute(c, &m), SC_OK);
    check_model(c, &m);
    /* Roll about the x-parallel line 0.3 above contact 1 (the wall's
     * parallel plane z = 0.3 meets the floor's, y = 0.4); Pitch about the
     * -y line through [0, 0.6, 0.3]; Yaw about the z line through [0.3, 0, 0]
     * (all relative to contact 1) */
    {
        const sc_real roll[6] = {1, 0, 0, 0, TU_R(0.3), 0};
        const sc_real pitch[6] = {0, -1, 0, TU_R(0.3), 0, 0};
        const sc_real yaw[6] = {0, 0, 1, 0, TU_R(-0.3), 0};
        TU_VEC_NEAR(m.twist_par.col[SC_ROLL], roll, 6u, TU_TOL);
        TU_VEC_NEAR(m.twist_par.col[SC_PITCH], pitch, 6u, TU_TOL);
        TU_VEC_NEAR(m.twist_par.col[SC_YAW], yaw, 6u, TU_TOL);
    }
}

static void test_two_point_distances(void **state)
{
    tu_rng rng;
    unsigned n, col, r;
    const sc_real h = TU_FD_STEP;
    (void)state;
    tu_rng_seed(&rng, 402u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[2];
        sc_two_point m;
        sc_real pt[3], ref[3], want[4];
        sc_distances ds;
        tu_rand_two_point(&rng, c);
        tu_rand_vec(&rng, TU_R(-1), TU_R(1), pt, 3u);
        tu_rand_vec(&rng, TU_R(-1), TU_R(1), ref, 3u);
        tu_ctx("case %u", n);
        tu_ctx_contacts(c, 2u);
        tu_ctx_vec("tool point", pt, 3u);
        tu_ctx_vec("seam ref", ref, 3u);
        TU_STATUS(sc_two_point_compute(c, &m), SC_OK);
        tu_fill_garbage(&ds, sizeof ds);
        TU_STATUS(sc_two_point_distances(&m, pt, ref, &ds), SC_OK);
        TU_TRUE(tu_distances_finite(&ds));
        TU_UINT(ds.n, 4u);
        distance_values(c, c[0].point, c[1].point, pt, ref, want);
        TU_VEC_NEAR(ds.value, want, 4u, TU_TOLX(10));
        /* |d1| is the seam distance of contact 1; d1 = e2.(p1 - p2)/s */
        TU_NEAR(tu_fabs(ds.value[SC_DIST_D1]), m.seam.d1_m, TU_TOLX(10));
        {
            sc_real d[3];
            tu_sub3(c[0].point, c[1].point, d);
            TU_NEAR(ds.value[SC_DIST_D1], tu_dot3(c[1].normal, d) / m.seam.sin_sigma, TU_TOLX(10));
        }
        /* move the tool by each basis twist, environment fixed */
        for (col = 0; col < 4u; ++col) {
            sc_real p1p[3], p2p[3], ptp[3], p1m[3], p2m[3], ptm[3], fp[4], fm[4];
            const sc_real *t = m.twist.col[col];
            tu_rigid_displace(t, h, c[0].point, p1p);
            tu_rigid_displace(t, h, c[1].point, p2p);
            tu_rigid_displace(t, h, pt, ptp);
            tu_rigid_displace(t, -h, c[0].point, p1m);
            tu_rigid_displace(t, -h, c[1].point, p2m);
            tu_rigid_displace(t, -h, pt, ptm);
            distance_values(c, p1p, p2p, ptp, ref, fp);
            distance_values(c, p1m, p2m, ptm, ref, fm);
            for (r = 0; r < 4u; ++r) {
                tu_ctx("case %u rate[%u][%u]", n, r, col);
                tu_ctx_contacts(c, 2u);
                tu_ctx_vec("tool point", pt, 3u);
                TU_NEAR(ds.rate[r][col], (fp[r] - fm[r]) / (2 * h), TU_TOL_FD);
            }
        }
    }
    tu_ctx_clear();
}

static void test_two_point_distances_errors(void **state)
{
    sc_contact c[2];
    sc_two_point m;
    sc_real pt[3] = {0, TU_R(0.2), TU_R(0.8)}, ref[3] = {0, 0, 0};
    sc_distances ds;
    (void)state;
    tu_set3(c[0].point, TU_R(0.2), TU_R(0.4), 0);
    tu_set3(c[0].normal, 0, 0, 1);
    tu_set3(c[1].point, TU_R(0.5), 1, TU_R(0.3));
    tu_set3(c[1].normal, 0, -1, 0);
    TU_STATUS(sc_two_point_compute(c, &m), SC_OK);
    tu_fill_garbage(&ds, sizeof ds);
    TU_STATUS(sc_two_point_distances(NULL, pt, ref, &ds), SC_ERR_NULL_ARG);
    TU_TRUE(tu_distances_zero(&ds));
    tu_fill_garbage(&ds, sizeof ds);
    TU_STATUS(sc_two_point_distances(&m, NULL, ref, &ds), SC_ERR_NULL_ARG);
    TU_TRUE(tu_distances_zero(&ds));
    tu_fill_garbage(&ds, sizeof ds);
    TU_STATUS(sc_two_point_distances(&m, pt, NULL, &ds), SC_ERR_NULL_ARG);
    TU_TRUE(tu_distances_zero(&ds));
    TU_STATUS(sc_two_point_distances(&m, pt, ref, NULL), SC_ERR_NULL_ARG);
    pt[1] = tu_nan();
    tu_fill_garbage(&ds, sizeof ds);
    TU_STATUS(sc_two_point_distances(&m, pt, ref, &ds), SC_ERR_NONFINITE_INPUT);
    TU_TRUE(tu_distances_zero(&ds));
    pt[1] = TU_R(0.2);
    ref[0] = tu_inf();
    tu_fill_garbage(&ds, sizeof ds);
    TU_STATUS(sc_two_point_distances(&m, pt, ref, &ds), SC_ERR_NONFINITE_INPUT);
    TU_TRUE(tu_distances_zero(&ds));
    /* huge tool point: a status, finite (zero on failure) output */
    {
        sc_status st;
        ref[0] = 0;
        tu_set3(pt, TU_HUGE, TU_HUGE, -TU_HUGE);
        tu_fill_garbage(&ds, sizeof ds);
        st = sc_two_point_distances(&m, pt, ref, &ds);
        TU_TRUE(tu_distances_finite(&ds));
        if (st != SC_OK) {
            TU_TRUE(tu_distances_zero(&ds));
        }
    }
}

static void expect_failure(const sc_contact c[2], sc_status want)
{
    sc_two_point m;
    tu_fill_garbage(&m, sizeof m);
    TU_STATUS(sc_two_point_compute(c, &m), want);
    TU_TRUE(tu_two_point_zero(&m));
}

static void test_two_point_degenerate(void **state)
{
    sc_contact c[2], good[2];
    (void)state;
    tu_set3(good[0].point, TU_R(0.2), TU_R(0.4), 0);
    tu_set3(good[0].normal, 0, 0, 1);
    tu_set3(good[1].point, TU_R(0.5), 1, TU_R(0.3));
    tu_set3(good[1].normal, 0, -1, 0);
    memcpy(c, good, sizeof c);
    tu_set3(c[1].normal, 0, 0, -1);
    expect_failure(c, SC_ERR_PARALLEL_PLANES);
    tu_set3(c[1].normal, 0, 0, 1);
    expect_failure(c, SC_ERR_PARALLEL_PLANES);
    memcpy(c, good, sizeof c);
    tu_copy3(c[0].point, c[1].point);
    expect_failure(c, SC_ERR_COINCIDENT_POINTS);
    memcpy(c, good, sizeof c);
    tu_set3(c[0].normal, 0, 0, 0);
    expect_failure(c, SC_ERR_ZERO_NORMAL);
    tu_set3(c[0].normal, 0, 0, TU_R(1.5));
    expect_failure(c, SC_ERR_NONUNIT_NORMAL);
    memcpy(c, good, sizeof c);
    c[1].point[2] = tu_nan();
    expect_failure(c, SC_ERR_NONFINITE_INPUT);
    c[1].point[2] = tu_inf();
    expect_failure(c, SC_ERR_NONFINITE_INPUT);
    /* both contacts on the seam */
    memcpy(c, good, sizeof c);
    tu_set3(c[0].point, 0, 1, 0);
    tu_set3(c[1].point, 1, 1, 0);
    expect_failure(c, SC_ERR_TOOL_PARALLEL_TO_SEAM);
    expect_failure(NULL, SC_ERR_NULL_ARG);
    TU_STATUS(sc_two_point_compute(good, NULL), SC_ERR_NULL_ARG);
    /* huge inputs: a status and finite output */
    {
        sc_two_point m;
        sc_status st;
        memcpy(c, good, sizeof c);
        tu_set3(c[1].point, TU_HUGE, -TU_HUGE, TU_HUGE);
        tu_fill_garbage(&m, sizeof m);
        st = sc_two_point_compute(c, &m);
        TU_TRUE(tu_two_point_finite(&m));
        if (st != SC_OK) {
            TU_TRUE(tu_two_point_zero(&m));
        }
    }
}

/* sc_two_point_basis_normal_twists (the controller's per-cycle entry): the
 * contact, seam and J of sc_two_point_compute, bit for bit, and the same
 * failures */
static void test_two_point_basis(void **state)
{
    tu_rng rng;
    unsigned n;
    sc_metric m = {TU_R(0.1), {TU_R(0), TU_R(0), TU_R(0)}};
    sc_basis nt;
    (void)state;
    tu_rng_seed(&rng, 402u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[2];
        sc_two_point full, part;
        tu_rand_two_point(&rng, c);
        tu_ctx("case %u", n);
        TU_STATUS(sc_two_point_compute(c, &full), SC_OK);
        tu_fill_garbage(&part, sizeof part);
        TU_STATUS(sc_two_point_basis_normal_twists(c, &m, &part, &nt), SC_OK);
        TU_TRUE(memcmp(&part.contact, &full.contact, sizeof part.contact) == 0);
        TU_TRUE(memcmp(&part.seam, &full.seam, sizeof part.seam) == 0);
        TU_TRUE(part.twist.n == 4u);
        TU_TRUE(memcmp(&part.twist.col[0][0], &full.twist.col[0][0], sizeof(sc_real) * 24u) == 0);
    }
    tu_ctx_clear();
    {
        sc_contact c[2];
        sc_two_point part;
        tu_set3(c[0].point, 0, 0, 0);
        tu_set3(c[0].normal, 0, 0, 1);
        tu_set3(c[1].point, TU_R(0.5), 1, TU_R(0.3));
        tu_set3(c[1].normal, 0, 0, -1);
        tu_fill_garbage(&part, sizeof part);
        TU_STATUS(sc_two_point_basis_normal_twists(c, &m, &part, &nt), SC_ERR_PARALLEL_PLANES);
        TU_TRUE(part.twist.n == 0u);
        TU_STATUS(sc_two_point_basis_normal_twists(NULL, &m, &part, &nt), SC_ERR_NULL_ARG);
        TU_STATUS(sc_two_point_basis_normal_twists(c, &m, NULL, &nt), SC_ERR_NULL_ARG);
    }
}

/* sc_two_point_normal_twists: twist k moves contact k alone along +e_k at
 * 1 m/s, and it is sc_general_normal_twists' least-norm twist to rounding */
static void test_two_point_normal_twists(void **state)
{
    tu_rng rng;
    unsigned n, i, j;
    (void)state;
    tu_rng_seed(&rng, 403u);
    for (n = 0; n < TU_CASES; ++n) {
        sc_contact c[2];
        sc_basis nt, ref;
        sc_metric m = {TU_R(0.1), {TU_R(0.01), TU_R(0.02), TU_R(0.3)}};
        tu_rand_two_point(&rng, c);
        tu_ctx("case %u", n);
        if (sc_general_normal_twists(c, 2u, &m, &ref) != SC_OK) {
            continue;
        }
        TU_STATUS(sc_two_point_normal_twists(c, &m, &nt), SC_OK);
        TU_TRUE(nt.n == 2u);
        for (i = 0; i < 2u; ++i) {
            sc_real scale = TU_R(1);
            for (j = 0; j < 6u; ++j) {
                scale = (tu_fabs(ref.col[i][j]) > scale) ? tu_fabs(ref.col[i][j]) : scale;
            }
            TU_VEC_NEAR(nt.col[i], ref.col[i], 6u, TU_TOLX(100) * scale);
            for (j = 0; j < 2u; ++j) {
                TU_NEAR(tu_normal_velocity(nt.col[i], &c[j]), (i == j) ? TU_R(1) : TU_R(0), TU_TOLX(100) * scale);
            }
        }
    }
    tu_ctx_clear();
    {
        sc_contact c[2];
        sc_basis nt;
        sc_metric m = {TU_R(0.1), {TU_R(0), TU_R(0), TU_R(0)}};
        tu_set3(c[0].point, 0, 0, 0);
        tu_set3(c[0].normal, 0, 0, 1);
        c[1] = c[0];
        c[1].point[2] = TU_R(0.2); /* on the line of contact 0's normal */
        TU_STATUS(sc_two_point_normal_twists(c, &m, &nt), SC_ERR_DEPENDENT_CONTACTS);
        TU_TRUE(nt.n == 0u);
        TU_STATUS(sc_two_point_normal_twists(c, NULL, &nt), SC_ERR_NULL_ARG);
        TU_STATUS(sc_two_point_normal_twists(NULL, &m, &nt), SC_ERR_NULL_ARG);
        TU_STATUS(sc_two_point_normal_twists(c, &m, NULL), SC_ERR_NULL_ARG);
        c[1].normal[0] = tu_nan();
        TU_STATUS(sc_two_point_normal_twists(c, &m, &nt), SC_ERR_NONFINITE_INPUT);
        TU_TRUE(nt.n == 0u);
        m.length_m = 0;
        c[1] = c[0];
        c[1].normal[2] = -1;
        TU_STATUS(sc_two_point_normal_twists(c, &m, &nt), SC_ERR_BAD_PARAM);
    }
}

/* sc_two_point_basis_normal_twists: the two calls it stands for, in that
 * order, give the same numbers and the same first failure */
static void test_two_point_basis_normal_twists(void **state)
{
    tu_rng rng;
    unsigned n, i;
    (void)state;
    tu_rng_seed(&rng, 404u);
    for (n = 0; n < TU_CASES + 4u; ++n) {
        sc_contact c[2];
        sc_basis nt, nt_ref;
        sc_two_point both, ref;
        sc_status st_nt, st_ref;
        sc_metric m = {TU_R(0.1), {TU_R(0.01), TU_R(0.02), TU_R(0.3)}};
        tu_rand_two_point(&rng, c);
        if (n == TU_CASES) {
            c[1].normal[0] = tu_nan(); /* a contact check fails */
        } else if (n == TU_CASES + 1u) {
            c[1].normal[0] = c[0].normal[0]; /* parallel planes: the seam fails */
            c[1].normal[1] = c[0].normal[1];
            c[1].normal[2] = c[0].normal[2];
        } else if (n == TU_CASES + 2u) {
            c[1] = c[0]; /* on contact 0's normal line: dependent constraints */
            for (i = 0; i < 3u; ++i) {
                c[1].point[i] = c[0].point[i] + TU_R(0.2) * c[0].normal[i];
            }
        } else if (n == TU_CASES + 3u) {
            m.length_m = 0; /* the metric check fails */
        }
        tu_ctx("case %u", n);
        memset(&both, 0, sizeof both);
        memset(&ref, 0, sizeof ref);
        st_nt = sc_two_point_normal_twists(c, &m, &nt_ref);
        st_ref = (st_nt == SC_OK) ? sc_two_point_compute(c, &ref) : st_nt;
        TU_STATUS(sc_two_point_basis_normal_twists(c, &m, &both, &nt), st_ref);
        if (n >= TU_CASES) { /* each failure of the list above is met */
            static const sc_status want[4] = {SC_ERR_NONFINITE_INPUT, SC_ERR_PARALLEL_PLANES,
                                              SC_ERR_DEPENDENT_CONTACTS, SC_ERR_BAD_PARAM};
            TU_STATUS(st_ref, want[n - TU_CASES]);
        }
        TU_TRUE(nt.n == nt_ref.n);
        TU_TRUE(memcmp(nt.col, nt_ref.col, sizeof nt.col[0] * 2u) == 0);
        if (st_nt == SC_OK) {
            TU_TRUE(memcmp(&both.seam, &ref.seam, sizeof ref.seam) == 0);
            TU_TRUE(both.twist.n == ref.twist.n);
            TU_TRUE(memcmp(both.twist.col, ref.twist.col, sizeof ref.twist.col[0] * 4u) == 0);
        }
        if (st_ref == SC_OK) {
            TU_TRUE(memcmp(both.contact, ref.contact, sizeof ref.contact) == 0);
        }
    }
    tu_ctx_clear();
    {
        sc_contact c[2];
        sc_basis nt;
        sc_two_point both;
        sc_metric m = {TU_R(0.1), {TU_R(0), TU_R(0), TU_R(0)}};
        tu_rand_two_point(&rng, c);
        TU_STATUS(sc_two_point_basis_normal_twists(NULL, &m, &both, &nt), SC_ERR_NULL_ARG);
        TU_STATUS(sc_two_point_basis_normal_twists(c, NULL, &both, &nt), SC_ERR_NULL_ARG);
        TU_STATUS(sc_two_point_basis_normal_twists(c, &m, NULL, &nt), SC_ERR_NULL_ARG);
        TU_STATUS(sc_two_point_basis_normal_twists(c, &m, &both, NULL), SC_ERR_NULL_ARG);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_point_random),
        cmocka_unit_test(test_two_point_slip_coords_errors),
        cmocka_unit_test(test_two_point_groove),
        cmocka_unit_test(test_two_point_distances),
        cmocka_unit_test(test_two_point_distances_errors),
        cmocka_unit_test(test_two_point_degenerate),
        cmocka_unit_test(test_two_point_basis),
        cmocka_unit_test(test_two_point_normal_twists),
        cmocka_unit_test(test_two_point_basis_normal_twists),
    };
    return cmocka_run_group_tests_name(SC_REAL_IS_FLOAT ? "two_point (float)" : "two_point (double)", tests, NULL,
                                       NULL);
}
