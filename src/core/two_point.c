/* Two-point contact model (see two_point.h; paper Sect. 2.2-2.5, ERRATA.md). */
#include "seamctl/two_point.h"
#include "seamctl/general.h"
#include "seamctl/screw.h"
#include "internal.h"

/* J in the input frame from the seam (ERRATA.md, Sect. 2.2): each column of
 * J in parallel frame 1 (two_point.h) carried to the input frame by
 * R = [X1 Y1 e1], origin p1: w = R w_par, v = R v_par + p1 x w, with the
 * zero entries of the parallel-frame columns left out. */
static void basis_from_seam(const sc_contact *c1, const sc_seam *seam, sc_basis *j)
{
    const sc_real(*r)[3] = seam->frame1.rot;
    const sc_real px = seam->p_par[0], py = seam->p_par[1], pz = seam->p_par[2];
    const sc_real s = seam->sin_sigma, cs = seam->cos_sigma;
    const sc_real roll_z = pz - py * cs / s, pitch_x = pz * s - py * cs;
    const sc_real *p1 = c1->point;
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        const sc_real x = r[i][0], y = r[i][1], z = r[i][2];
        j->col[SC_ROLL][i] = x;
        j->col[SC_ROLL][3u + i] = roll_z * y;
        j->col[SC_PITCH][i] = -s * y - cs * z;
        j->col[SC_PITCH][3u + i] = pitch_x * x;
        j->col[SC_YAW][i] = z;
        j->col[SC_YAW][3u + i] = -px * y;
        j->col[SC_SLIDE][i] = SC_ZERO;
        j->col[SC_SLIDE][3u + i] = x;
    }
    for (i = 0; i < 3u; ++i) {
        sc_real pxw[3];
        sc_v3_cross(p1, j->col[i], pxw);
        sc_v3_add(j->col[i] + 3, pxw, j->col[i] + 3);
    }
    j->n = 4u;
}

/* contact, seam and J (input frame) of sc_two_point_compute() */
static sc_status two_point_basis(const sc_contact c[2], sc_two_point *out)
{
    sc_status st;
    if (out == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (c == 0) {
        sc_basis_clear(&out->twist);
        return SC_ERR_NULL_ARG;
    }
    st = sc_seam_compute(&c[0], &c[1], &out->seam);
    if (st != SC_OK) {
        sc_basis_clear(&out->twist);
        return st;
    }
    out->contact[0] = c[0];
    out->contact[1] = c[1];
    basis_from_seam(&c[0], &out->seam, &out->twist);
    /* finite by construction: bounded points, s > SC_TOL_SIN */
    return SC_OK;
}

/* The coordinates of Slip in J (two_point.h) from a computed seam and
 * plen = |p|; returns 1 / |p|. |p| > SC_TOL_LENGTH and s > SC_TOL_SIN for a
 * seam of sc_seam_compute(), so the result is finite. */
static sc_real slip_coords_of(const sc_seam *seam, sc_real plen, sc_real coords[4])
{
    const sc_real px = seam->p_par[0], py = seam->p_par[1], pz = seam->p_par[2];
    const sc_real inv_p = SC_ONE / plen, py_s = py / seam->sin_sigma;
    coords[SC_ROLL] = px * inv_p;
    coords[SC_PITCH] = -py_s * inv_p;
    coords[SC_YAW] = (pz - py_s * seam->cos_sigma) * inv_p;
    coords[SC_SLIDE] = py_s * (pz * seam->sin_sigma - py * seam->cos_sigma) * inv_p;
    return inv_p;
}

sc_status sc_two_point_slip_coords(const sc_seam *seam, sc_real coords[4])
{
    sc_real plen;
    if (seam == 0 || coords == 0) {
        return SC_ERR_NULL_ARG;
    }
    plen = sc_v3_norm(seam->p_par);
    if (!(seam->sin_sigma > SC_TOL_SIN) || !(plen > SC_TOL_LENGTH)) {
        sc_zero(coords, 4u);
        return SC_ERR_RANGE;
    }
    (void)slip_coords_of(seam, plen, coords);
    return SC_OK;
}

sc_status sc_two_point_compute(const sc_contact c[2], sc_two_point *out)
{
    sc_real px, py, pz, s, cs, inv_p, roll_z;
    sc_real *col;
    sc_status st;
    unsigned i;
    if (out == 0) {
        return SC_ERR_NULL_ARG;
    }
    SC_CLEAR(out);
    st = two_point_basis(c, out);
    if (st != SC_OK) {
        return st;
    }
    px = out->seam.p_par[0];
    py = out->seam.p_par[1];
    pz = out->seam.p_par[2];
    s = out->seam.sin_sigma;
    cs = out->seam.cos_sigma;
    roll_z = pz - py * cs / s;

    /* J in parallel frame 1 (ERRATA.md, Sect. 2.2) */
    out->twist_par.n = 4u;
    col = out->twist_par.col[SC_ROLL];
    col[0] = SC_ONE;
    col[4] = roll_z;
    col = out->twist_par.col[SC_PITCH];
    col[1] = -s;
    col[2] = -cs;
    col[3] = pz * s - py * cs;
    col = out->twist_par.col[SC_YAW];
    col[2] = SC_ONE;
    col[4] = -px;
    out->twist_par.col[SC_SLIDE][3] = SC_ONE;

    /* G: unit normal forces through the contacts */
    out->wrench_par.n = 2u;
    out->wrench_par.col[0][2] = SC_ONE;
    {
        const sc_real e2p[3] = {SC_ZERO, -s, -cs};
        sc_screw_line(out->seam.p_par, e2p, out->wrench_par.col[1]);
    }
    out->wrench.n = 2u;
    for (i = 0; i < 2u; ++i) {
        sc_screw_line(c[i].point, c[i].normal, out->wrench.col[i]);
    }

    /* Slip: unit rotation about the line through both contacts */
    inv_p = slip_coords_of(&out->seam, sc_v3_norm(out->seam.p_par), out->slip_coords);
    sc_v3_scale(out->seam.p_par, inv_p, out->slip_par);
    sc_twist_to_parent(&out->seam.frame1, out->slip_par, out->slip);

    /* finite by construction: bounded points, s > SC_TOL_SIN, |p| > SC_TOL_LENGTH */
    return SC_OK;
}

/* sc_two_point_normal_twists() after its argument checks (contacts and
 * metric checked, normal_twist cleared) */
static sc_status normal_twists_checked(const sc_contact c[2], const sc_metric *metric, sc_basis *normal_twist)
{
    sc_real a[2][6];
    sc_qr2 f;
    unsigned i;
    /* the constraint rows, as sc_general_normal_twists() */
    sc_constraint_rows(c, 2u, metric, 0, a);
    sc_qr2_factor((const sc_real(*)[6])a, &f);
    if (f.rank < 2u) {
        return SC_ERR_DEPENDENT_CONTACTS;
    }
    /* least norm x with a[k] . x = delta: x = Q R^-T e, the pivoted contact
     * p0 with R^-T e = [1 / r00; -r01 / (r00 r11)], the other with
     * [0; 1 / r11] */
    {
        const sc_real z1 = SC_ONE / f.r11, z0 = SC_ONE / f.r00, z01 = -f.r01 * z0 * z1;
        sc_real x0[6], x1[6];
        for (i = 0; i < 6u; ++i) {
            x0[i] = f.q[0][i] * z0 + f.q[1][i] * z01;
            x1[i] = f.q[1][i] * z1;
        }
        sc_twist_from_metric(metric, x0, normal_twist->col[f.p0]);
        sc_twist_from_metric(metric, x1, normal_twist->col[1u - f.p0]);
    }
    if (!sc_all_finite(&normal_twist->col[0][0], 12u)) {
        sc_zero(&normal_twist->col[0][0], 12u);
        return SC_ERR_NONFINITE_RESULT;
    }
    normal_twist->n = 2u;
    return SC_OK;
}

sc_status sc_two_point_normal_twists(const sc_contact c[2], const sc_metric *metric, sc_basis *normal_twist)
{
    sc_status st;
    if (normal_twist == 0) {
        return SC_ERR_NULL_ARG;
    }
    normal_twist->n = 0u;
    sc_zero(&normal_twist->col[0][0], 12u);
    if (c == 0 || metric == 0) {
        return SC_ERR_NULL_ARG;
    }
    st = sc_contacts_check(c, 2u);
    if (st == SC_OK) {
        st = sc_metric_check(metric);
    }
    if (st != SC_OK) {
        return st;
    }
    return normal_twists_checked(c, metric, normal_twist);
}

sc_status sc_two_point_basis_normal_twists(const sc_contact c[2], const sc_metric *metric, sc_two_point *out,
                                           sc_basis *normal_twist)
{
    sc_status st;
    if (out == 0 || normal_twist == 0) {
        return SC_ERR_NULL_ARG;
    }
    normal_twist->n = 0u;
    sc_zero(&normal_twist->col[0][0], 12u);
    if (c == 0 || metric == 0) {
        return SC_ERR_NULL_ARG;
    }
    /* the one check of the contacts, where they enter */
    st = sc_contacts_check(c, 2u);
    if (st == SC_OK) {
        st = sc_metric_check(metric);
    }
    if (st == SC_OK) {
        st = normal_twists_checked(c, metric, normal_twist);
    }
    if (st != SC_OK) {
        return st; /* *out unwritten */
    }
    /* sc_seam_geometry() writes every member of the seam, or zeroes it */
    st = sc_seam_geometry(&c[0], &c[1], &out->seam);
    if (st != SC_OK) {
        sc_basis_clear(&out->twist);
        return st; /* the normal twists stay valid (n = 2) */
    }
    out->contact[0] = c[0];
    out->contact[1] = c[1];
    basis_from_seam(&c[0], &out->seam, &out->twist);
    return SC_OK;
}

sc_status sc_two_point_distances(const sc_two_point *model, const sc_real tool_point[3],
                                 const sc_real seam_ref[3], sc_distances *out)
{
    sc_real cov[4][6], x1[3], d[3];
    const sc_real *p1, *p2, *e1, *e2;
    sc_real inv_s;
    if (out == 0) {
        return SC_ERR_NULL_ARG;
    }
    SC_CLEAR(out);
    if (model == 0 || tool_point == 0 || seam_ref == 0) {
        return SC_ERR_NULL_ARG;
    }
    if (!v3_finite(tool_point) || !v3_finite(seam_ref) || !(model->seam.sin_sigma > SC_ZERO) ||
        !SC_REAL_STRUCT_FINITE(&model->seam) || !SC_REAL_STRUCT_FINITE(&model->contact)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    if (!sc_point_in_range(tool_point) || !sc_point_in_range(seam_ref) ||
        !sc_point_in_range(model->contact[0].point) || !sc_point_in_range(model->contact[1].point) ||
        !(model->seam.sin_sigma > SC_TOL_SIN)) {
        return SC_ERR_RANGE;
    }
    p1 = model->contact[0].point;
    p2 = model->contact[1].point;
    e1 = model->contact[0].normal;
    e2 = model->contact[1].normal;
    inv_s = SC_ONE / model->seam.sin_sigma;
    x1[0] = model->seam.frame1.rot[0][0];
    x1[1] = model->seam.frame1.rot[1][0];
    x1[2] = model->seam.frame1.rot[2][0];
    out->n = 4u;

    sc_v3_sub(p1, p2, d);
    out->value[SC_DIST_D1] = sc_v3_dot(e2, d) * inv_s;
    sc_rate_of_difference(e2, p1, p2, inv_s, cov[SC_DIST_D1]);

    sc_v3_sub(tool_point, p1, d);
    out->value[SC_DIST_TOOL_Z] = sc_v3_dot(e1, d);
    sc_rate_of_difference(e1, tool_point, p1, SC_ONE, cov[SC_DIST_TOOL_Z]);

    sc_v3_sub(p2, p1, d);
    out->value[SC_DIST_P2_X] = sc_v3_dot(x1, d);
    sc_rate_of_difference(x1, p2, p1, SC_ONE, cov[SC_DIST_P2_X]);

    /* X1 . (p1 - ref): rate X1 . (v + w x p1) = w . (p1 x X1) + X1 . v */
    sc_v3_sub(p1, seam_ref, d);
    out->value[SC_DIST_ALONG] = sc_v3_dot(x1, d);
    sc_v3_cross(p1, x1, cov[SC_DIST_ALONG]);
    sc_v3_copy(x1, cov[SC_DIST_ALONG] + 3);

    sc_fill_rates(cov, 4u, &model->twist, out);
    if (!SC_REAL_STRUCT_FINITE(&out->value) || !SC_REAL_STRUCT_FINITE(&out->rate)) {
        SC_CLEAR(out);
        return SC_ERR_NONFINITE_RESULT;
    }
    return SC_OK;
}
