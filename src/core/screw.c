/* Frames and adjoint transforms of twists and wrenches (see screw.h). */
#include "seamctl/screw.h"
#include "internal.h"

/* Shared body of the parent transforms: out_ang = R a, out_lin = R l + o x out_ang. */
static void to_parent(const sc_frame *f, const sc_real in[6], sc_real out[6])
{
    sc_real ang[3], lin[3], oxa[3];
    sc_frame_rot(f, in, ang);
    sc_frame_rot(f, in + 3, lin);
    sc_v3_cross(f->origin, ang, oxa);
    sc_v3_copy(ang, out);
    sc_v3_add(lin, oxa, out + 3);
}

/* Inverse: out_ang = R^T a, out_lin = R^T (l - o x a). */
static void to_child(const sc_frame *f, const sc_real in[6], sc_real out[6])
{
    sc_real oxa[3], lin[3];
    sc_v3_cross(f->origin, in, oxa);
    sc_v3_sub(in + 3, oxa, lin);
    sc_frame_rot_t(f, in, out);
    sc_frame_rot_t(f, lin, out + 3);
}

/* A twist [w; v] and a wrench [F; M] transform alike with (first, second)
 * = (w, v) and (F, M): the first triple rotates, the second picks up o x first. */
void sc_twist_to_parent(const sc_frame *a_in_b, const sc_real twist_a[6], sc_real twist_b[6])
{
    to_parent(a_in_b, twist_a, twist_b);
}

void sc_twist_to_child(const sc_frame *a_in_b, const sc_real twist_b[6], sc_real twist_a[6])
{
    to_child(a_in_b, twist_b, twist_a);
}

void sc_wrench_to_parent(const sc_frame *a_in_b, const sc_real wrench_a[6], sc_real wrench_b[6])
{
    to_parent(a_in_b, wrench_a, wrench_b);
}

void sc_wrench_to_child(const sc_frame *a_in_b, const sc_real wrench_b[6], sc_real wrench_a[6])
{
    to_child(a_in_b, wrench_b, wrench_a);
}

sc_real sc_reciprocal(const sc_real twist[6], const sc_real wrench[6])
{
    return sc_v3_dot(twist + 3, wrench) + sc_v3_dot(twist, wrench + 3);
}

void sc_twist_at_point(const sc_real twist[6], const sc_real point[3], sc_real out[6])
{
    sc_real wxp[3];
    sc_v3_cross(twist, point, wxp);
    sc_v3_add(twist + 3, wxp, out + 3);
    sc_v3_copy(twist, out);
}

sc_status sc_contact_frame(const sc_contact *contact, const sc_real x_hint[3], sc_frame *frame)
{
    sc_real x[3], y[3], len;
    const sc_real *z;
    sc_status st;
    if (frame == 0) {
        return SC_ERR_NULL_ARG;
    }
    SC_CLEAR(frame);
    st = sc_contact_check(contact);
    if (st != SC_OK) {
        return st;
    }
    if (x_hint != 0 && !v3_finite(x_hint)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    z = contact->normal;
    len = SC_ZERO;
    if (x_hint != 0) {
        const sc_real hn = sc_v3_norm(x_hint);
        if (SC_ISFINITE(hn) && hn > SC_ZERO) {
            sc_v3_axpy(x_hint, -sc_v3_dot(x_hint, z), z, x);
            len = sc_v3_norm(x);
            if (!(len > SC_TOL_SIN * hn)) {
                len = SC_ZERO; /* hint (nearly) along the normal */
            }
        }
    }
    if (len == SC_ZERO) {
        /* the world axis least aligned with the normal */
        sc_real axis[3] = {SC_ZERO, SC_ZERO, SC_ZERO};
        unsigned best = 0u, i;
        for (i = 1u; i < 3u; ++i) {
            if (SC_FABS(z[i]) < SC_FABS(z[best])) {
                best = i;
            }
        }
        axis[best] = SC_ONE;
        sc_v3_axpy(axis, -sc_v3_dot(axis, z), z, x);
        len = sc_v3_norm(x);
    }
    sc_v3_scale(x, SC_ONE / len, x);
    sc_v3_cross(z, x, y);
    m3_set_columns(frame->rot, x, y, z);
    sc_v3_copy(contact->point, frame->origin);
    return SC_OK;
}

/* The fast path's band of |e|^2: |e| within half of SC_TOL_UNIT of 1, so
 * that everything it accepts (its rounding is ~1e-7 relative) the exact
 * test |len - 1| <= SC_TOL_UNIT accepts too. */
#define UNIT2_LO ((SC_ONE - SC_TOL_UNIT / 2) * (SC_ONE - SC_TOL_UNIT / 2))
#define UNIT2_HI ((SC_ONE + SC_TOL_UNIT / 2) * (SC_ONE + SC_TOL_UNIT / 2))

sc_status sc_contact_check(const sc_contact *contact)
{
    sc_real len, n2;
    if (contact == 0) {
        return SC_ERR_NULL_ARG;
    }
    /* the common case first, without the square root: a point in range (so
     * finite) and a unit normal (NaN and infinities fail the band) */
    n2 = sc_v3_dot(contact->normal, contact->normal);
    if (sc_point_in_range(contact->point) && n2 >= UNIT2_LO && n2 <= UNIT2_HI) {
        return SC_OK;
    }
    /* else the checks in order, to name the first that fails */
    if (!v3_finite(contact->point) || !v3_finite(contact->normal)) {
        return SC_ERR_NONFINITE_INPUT;
    }
    if (!sc_point_in_range(contact->point)) {
        return SC_ERR_RANGE;
    }
    len = sc_v3_norm(contact->normal);
    if (!SC_ISFINITE(len)) {
        return SC_ERR_NONUNIT_NORMAL; /* finite but huge components: |e|^2 overflowed */
    }
    if (len < (sc_real)1e-3) {
        return SC_ERR_ZERO_NORMAL;
    }
    if (SC_FABS(len - SC_ONE) > SC_TOL_UNIT) {
        return SC_ERR_NONUNIT_NORMAL;
    }
    return SC_OK;
}

sc_status sc_contacts_check(const sc_contact *c, unsigned k)
{
    unsigned i;
    if (k > 0u && c == 0) {
        return SC_ERR_NULL_ARG;
    }
    for (i = 0; i < k && i < SC_MAX_CONTACTS; ++i) {
        const sc_status st = sc_contact_check(&c[i]);
        if (st != SC_OK) {
            return st;
        }
    }
    return SC_OK;
}
