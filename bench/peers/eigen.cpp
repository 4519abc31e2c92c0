// The two-point pipeline (pipeline.h) written the way an Eigen user would:
// fixed-size matrices throughout (Matrix<double,6,6>, Matrix<double,6,4>,
// Isometry3d), one pass of forward kinematics that also yields the Jacobian,
// ColPivHouseholderQR for the least squares of the forces, HouseholderQR
// for the least-norm force-controlled twists, an LLT for the damped least
// squares, reused for its refinement step (as the controller reuses its
// factorisation). The motion twist J2 * rates is in span(J2) by
// construction and is not projected (the controller stopped projecting it;
// this peer did so only because ours did). No heap, no dynamic sizes. Compiled with -O2 like
// the core (no -march: baseline x86-64, like the core).
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "pipeline.h"

namespace {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat64 = Eigen::Matrix<double, 6, 4>;
using Mat62 = Eigen::Matrix<double, 6, 2>;
using Iso3 = Eigen::Isometry3d;

// standard DH: Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)
Iso3 dh(double theta, double d, double a, double alpha)
{
    const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
    Iso3 t = Iso3::Identity();
    t.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
    t.translation() << a * ct, a * st, d;
    return t;
}

Mat3 skew(const Vec3 &v)
{
    Mat3 s;
    s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
    return s;
}

// metric coordinates about o with length L (core.h, sc_metric):
// twist [w; v] -> [L w; v + w x o], wrench [F; M] -> [F; (M - o x F) / L]
Mat6 twist_metric(const Vec3 &o, double length)
{
    Mat6 m = Mat6::Zero();
    m.topLeftCorner<3, 3>() = length * Mat3::Identity();
    m.bottomLeftCorner<3, 3>() = -skew(o);
    m.bottomRightCorner<3, 3>() = Mat3::Identity();
    return m;
}

Vec6 wrench_to_metric(const Vec6 &w, const Vec3 &o, double length)
{
    Vec6 s;
    s << w.head<3>(), (w.tail<3>() - o.cross(w.head<3>())) / length;
    return s;
}

}  // namespace

struct bp_eigen {
    double a[6], d[6], alpha[6], offset[6];
    Vec6 qd_max;
    Iso3 sensor_flange;
    Vec3 tool_point_flange, com_flange;
    Vec3 vertex_flange[2];
    double radius, mass, gravity, ft_sign, length, damping, speed_max, rate_max, joint_scale, gain, vmax;
    Vec4 rates;
};

namespace {

// flange pose and geometric Jacobian (columns [z_i; o_i x z_i]) in one pass
void fk_jacobian(const bp_eigen &e, const Vec6 &q, Iso3 &flange, Mat6 &jac)
{
    Iso3 t = Iso3::Identity();
    for (int i = 0; i < 6; ++i) {
        const Vec3 z = t.linear().col(2), o = t.translation();
        jac.col(i) << z, o.cross(z);
        t = t * dh(q[i] + e.offset[i], e.d[i], e.a[i], e.alpha[i]);
    }
    flange = t;
}

// one solve on a factored damped system: Cartesian limits on the twist,
// qd = Js^T (Js Js^T + lambda^2 I)^-1 ts, joint limits on the result
double dls_solve(const bp_eigen &e, const Mat6 &m, const Mat6 &js, const Eigen::LLT<Mat6> &llt, const Vec6 &twist,
                 Vec6 &qd)
{
    Vec6 ts = m * twist;
    double scale = 1.0;
    const double wn = twist.head<3>().norm(), vn = ts.tail<3>().norm();
    if (wn > e.rate_max) {
        scale = e.rate_max / wn;
    }
    if (vn * scale > e.speed_max) {
        scale = e.speed_max / vn;
    }
    ts *= scale;
    qd = js.transpose() * llt.solve(ts);
    const Vec6 lim = e.joint_scale * e.qd_max;
    const double jscale = std::min(1.0, (lim.array() / qd.array().abs()).minCoeff());
    qd *= jscale;
    return scale * jscale;
}

// damped least squares in metric coordinates about tp, with the limits;
// `refine`: one more solve for the residual twist on the same factorisation
int dls(const bp_eigen &e, const Mat6 &jac, const Vec3 &tp, const Vec6 &twist, bool refine, Vec6 &qd,
        double &scale_out)
{
    const Mat6 m = twist_metric(tp, e.length);
    const Mat6 js = m * jac;
    const Mat6 a = js * js.transpose() + e.damping * e.damping * Mat6::Identity();
    const Eigen::LLT<Mat6> llt(a);
    if (llt.info() != Eigen::Success) {
        qd.setZero();
        return 1;
    }
    scale_out = dls_solve(e, m, js, llt, twist, qd);
    if (refine && e.damping > 0.0) {
        Vec6 dq;
        const Vec6 res = scale_out * twist - jac * qd;
        (void)dls_solve(e, m, js, llt, res, dq);
        qd += dq;
        const Vec6 lim = e.joint_scale * e.qd_max;
        qd *= std::min(1.0, (lim.array() / qd.array().abs()).minCoeff());
    }
    return 0;
}

}  // namespace

bp_eigen *bp_eigen_create(const bp_config *cfg)
{
    bp_eigen *e = new bp_eigen;
    for (int i = 0; i < 6; ++i) {
        e->a[i] = cfg->a[i];
        e->d[i] = cfg->d[i];
        e->alpha[i] = cfg->alpha[i];
        e->offset[i] = cfg->offset[i];
        e->qd_max[i] = cfg->qd_max[i];
    }
    e->sensor_flange = Iso3::Identity();
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            e->sensor_flange.linear()(i, j) = cfg->sensor_rot[i][j];
        }
    }
    e->sensor_flange.translation() = Vec3(cfg->sensor_origin);
    e->tool_point_flange = Vec3(cfg->tool_point_flange);
    e->com_flange = Vec3(cfg->com_flange);
    e->vertex_flange[0] = Vec3(cfg->vertex_flange[0]);
    e->vertex_flange[1] = Vec3(cfg->vertex_flange[1]);
    e->radius = cfg->vertex_radius;
    e->mass = cfg->mass;
    e->gravity = cfg->gravity;
    e->ft_sign = cfg->ft_sign;
    e->length = cfg->metric_length;
    e->damping = cfg->damping;
    e->speed_max = cfg->speed_max;
    e->rate_max = cfg->rate_max;
    e->joint_scale = cfg->joint_speed_scale;
    e->gain = cfg->force_gain;
    e->vmax = cfg->force_speed_max;
    e->rates = Vec4(cfg->rates);
    return e;
}

void bp_eigen_destroy(bp_eigen *e)
{
    delete e;
}

int bp_eigen_pipeline(const bp_eigen *ep, const bp_input *in, bp_output *out)
{
    const bp_eigen &e = *ep;
    const Vec6 q = Eigen::Map<const Vec6>(in->q);
    Iso3 flange;
    Mat6 jac;
    fk_jacobian(e, q, flange, jac);
    const Vec6 twist_meas = jac * Eigen::Map<const Vec6>(in->qd);

    // sensor and tool point; the wrench of the environment in the base frame
    const Iso3 sensor = flange * e.sensor_flange;
    const Vec3 tp = flange * e.tool_point_flange;
    const Mat3 rs_t = sensor.linear().transpose();
    const Vec3 force_s = rs_t * Vec3(0.0, 0.0, -e.mass * e.gravity);
    const Vec3 com_s = rs_t * (flange * e.com_flange - sensor.translation());
    Vec6 gravity_s;
    gravity_s << force_s, com_s.cross(force_s);
    const Vec6 w_s = e.ft_sign * Eigen::Map<const Vec6>(in->wrench_sensor) - Eigen::Map<const Vec6>(in->bias) - gravity_s;
    Vec6 w_base;
    w_base.head<3>() = sensor.linear() * w_s.head<3>();
    w_base.tail<3>() = sensor.linear() * w_s.tail<3>() + sensor.translation().cross(w_base.head<3>());

    // contacts
    Vec3 p[2], n[2];
    Mat62 g;
    for (int k = 0; k < 2; ++k) {
        n[k] = Vec3(in->normal[k]);
        p[k] = flange * e.vertex_flange[k] - e.radius * n[k];
        g.col(k) << n[k], p[k].cross(n[k]);
    }

    // contact forces: least squares in the metric about the tool point
    Mat62 gs;
    for (int k = 0; k < 2; ++k) {
        gs.col(k) = wrench_to_metric(g.col(k), tp, e.length);
    }
    const Vec6 fs = wrench_to_metric(w_base, tp, e.length);
    const Eigen::ColPivHouseholderQR<Mat62> force_qr(gs);
    const Eigen::Vector2d lambda = force_qr.solve(fs);
    const double residual = (gs * lambda - fs).norm();

    // two-point basis from the seam geometry (seam.h, two_point.h)
    const Vec3 &e1 = n[0], &e2 = n[1];
    const double c12 = e1.dot(e2);
    const Vec3 cr = e2.cross(e1);
    const double s = cr.norm(), cs = -c12;
    Mat3 r1;  // parallel frame 1: X = -axis, Y = -(e2 - c12 e1) / s, Z = e1
    r1.col(0) = -cr / s;
    r1.col(1) = -(e2 - c12 * e1) / s;
    r1.col(2) = e1;
    const Vec3 pp = r1.transpose() * (p[1] - p[0]);
    Mat64 j_par = Mat64::Zero();
    j_par(0, 0) = 1.0;                             // Roll
    j_par(4, 0) = pp.z() - pp.y() * cs / s;
    j_par(1, 1) = -s;                              // Pitch
    j_par(2, 1) = -cs;
    j_par(3, 1) = pp.z() * s - pp.y() * cs;
    j_par(2, 2) = 1.0;                             // Yaw
    j_par(4, 2) = -pp.x();
    j_par(3, 3) = 1.0;                             // Slide
    Mat6 ad = Mat6::Zero();                        // adjoint of parallel frame 1
    ad.topLeftCorner<3, 3>() = r1;
    ad.bottomLeftCorner<3, 3>() = skew(p[0]) * r1;
    ad.bottomRightCorner<3, 3>() = r1;
    const Mat64 basis = ad * j_par;

    // force-controlled twists: least-norm (metric) solutions of A_s x = e_k,
    // A_s the contact constraints [p x e; e] as covectors in metric coordinates
    Mat62 as_t;
    for (int k = 0; k < 2; ++k) {
        as_t.col(k) << (p[k].cross(n[k]) - tp.cross(n[k])) / e.length, n[k];
    }
    const Eigen::HouseholderQR<Mat62> con_qr(as_t);
    const Eigen::Matrix2d r = con_qr.matrixQR().topLeftCorner<2, 2>().triangularView<Eigen::Upper>();
    Mat62 y = Mat62::Zero();
    y.topRows<2>() = r.transpose().triangularView<Eigen::Lower>().solve(Eigen::Matrix2d::Identity());
    const Mat62 xs = con_qr.householderQ() * y;
    Mat62 normal_twist;
    for (int k = 0; k < 2; ++k) {
        const Vec3 w = xs.col(k).head<3>() / e.length;
        normal_twist.col(k) << w, xs.col(k).tail<3>() - w.cross(tp);
    }

    // motion part J2 * rates (in span(J2) by construction); force loop
    const Vec4 rate = e.rates;
    const Vec6 twist_motion = basis * rate;
    Vec6 twist = twist_motion;
    for (int k = 0; k < 2; ++k) {
        const double coef = std::clamp(e.gain * (lambda[k] - in->force_sp[k]), -e.vmax, e.vmax);
        twist += coef * normal_twist.col(k);
    }

    Vec6 qd;
    double scale = 0.0;
    out->status = dls(e, jac, tp, twist, true, qd, scale);

    // results (copied out for the check)
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&out->flange_rot[0][0]) = flange.linear();
    Eigen::Map<Vec3>(out->flange_origin) = flange.translation();
    Eigen::Map<Mat6>(&out->jac[0][0]) = jac;  // column-major: out->jac[i] is column i
    Eigen::Map<Vec6>(out->twist_meas) = twist_meas;
    Eigen::Map<Vec3>(out->tool_point) = tp;
    Eigen::Map<Vec6>(out->wrench_env) = w_base;
    Eigen::Map<Vec3>(out->contact[0]) = p[0];
    Eigen::Map<Vec3>(out->contact[1]) = p[1];
    out->lambda[0] = lambda[0];
    out->lambda[1] = lambda[1];
    out->residual = residual;
    Eigen::Map<Mat64>(&out->basis[0][0]) = basis;
    Eigen::Map<Mat62>(&out->normal_twist[0][0]) = normal_twist;
    Eigen::Map<Vec6>(out->twist_motion) = twist_motion;
    Eigen::Map<Vec4>(out->rate) = rate;
    Eigen::Map<Vec6>(out->twist_cmd) = twist;
    Eigen::Map<Vec6>(out->qd_cmd) = qd;
    out->scale = scale;
    return out->status;
}

int bp_eigen_kinematics(const bp_eigen *ep, const double q_in[6], const double twist_in[6], bp_kin_output *out)
{
    const bp_eigen &e = *ep;
    Iso3 flange;
    Mat6 jac;
    fk_jacobian(e, Eigen::Map<const Vec6>(q_in), flange, jac);
    const Vec3 tp = flange * e.tool_point_flange;
    Vec6 qd;
    double scale = 0.0;
    out->status = dls(e, jac, tp, Eigen::Map<const Vec6>(twist_in), false, qd, scale);
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&out->tool_rot[0][0]) = flange.linear();
    Eigen::Map<Vec3>(out->tool_point) = tp;
    Eigen::Map<Mat6>(&out->jac[0][0]) = jac;
    Eigen::Map<Vec6>(out->qd) = qd;
    out->scale = scale;
    return out->status;
}

int bp_eigen_dls_solve(const bp_eigen *e, const double jac[6][6], const double tool_point[3], const double twist[6],
                       double qd_out[6], double *scale)
{
    Vec6 qd;
    *scale = 0.0;
    const int st = dls(*e, Eigen::Map<const Mat6>(&jac[0][0]), Eigen::Map<const Vec3>(tool_point),
                       Eigen::Map<const Vec6>(twist), false, qd, *scale);
    Eigen::Map<Vec6> out(qd_out);
    out = qd;
    return st;
}
