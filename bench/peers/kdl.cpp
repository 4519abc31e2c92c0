// The arm-kinematics part of the pipeline (pipeline.h, steps 1 and 9) with
// Orocos KDL, as its users write it: a KDL::Chain of six revolute segments
// (Joint::RotZ, Frame::DH(a, alpha, d, offset): the same standard DH
// convention as sc_kin_fk) plus a fixed segment to the tool point, then
// ChainFkSolverPos_recursive (pose), ChainJntToJacSolver (Jacobian, at the
// tool point) and ChainIkSolverVel_wdls (weighted damped least squares).
//
// The weights make wdls solve exactly our problem: the task-space weight
// Mx = diag(1, 1, 1, L, L, L) on KDL's [v; w] at the tool point is our
// metric (|t|^2 = |v_tp|^2 + (L |w|)^2), the joint weight is the identity,
// lambda is our damping. KDL damps only the singular values below eps
// (default 1e-5: pure pseudo-inverse away from singularities); eps = 1e6,
// far above every singular value, damps all of them with
// sqrt(1 - (sigma_min / eps)^2) lambda = lambda (1 - O(1e-12)): the same
// S / (S^2 + lambda^2) as sc_kin_dls_solve. The Cartesian and joint speed limits
// are applied around CartToJnt as sc_kin_dls_solve applies them. KDL itself is
// Debian's liborocos-kdl build (shared library); this file is -O2.
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <algorithm>
#include <cmath>

#include "pipeline.h"

struct bp_kdl {
    KDL::Chain chain;
    KDL::ChainFkSolverPos_recursive *fk;
    KDL::ChainJntToJacSolver *jac_solver;
    KDL::ChainIkSolverVel_wdls *ik;
    KDL::JntArray q, qd;
    KDL::Frame tool;
    KDL::Jacobian jac;
    double qd_max[6], joint_scale, speed_max, rate_max, length;
};

bp_kdl *bp_kdl_create(const bp_config *cfg)
{
    bp_kdl *k = new bp_kdl;
    for (int i = 0; i < 6; ++i) {
        k->chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                         KDL::Frame::DH(cfg->a[i], cfg->alpha[i], cfg->d[i], cfg->offset[i])));
        k->qd_max[i] = cfg->qd_max[i];
    }
    k->chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None),
                                     KDL::Frame(KDL::Vector(cfg->tool_point_flange[0], cfg->tool_point_flange[1],
                                                            cfg->tool_point_flange[2]))));
    k->fk = new KDL::ChainFkSolverPos_recursive(k->chain);
    k->jac_solver = new KDL::ChainJntToJacSolver(k->chain);
    k->ik = new KDL::ChainIkSolverVel_wdls(k->chain, 1e6);
    Eigen::MatrixXd mx = Eigen::MatrixXd::Identity(6, 6);
    for (int i = 3; i < 6; ++i) {
        mx(i, i) = cfg->metric_length;
    }
    k->ik->setWeightTS(mx);
    k->ik->setLambda(cfg->damping);
    k->q = KDL::JntArray(6);
    k->qd = KDL::JntArray(6);
    k->jac = KDL::Jacobian(6);
    k->joint_scale = cfg->joint_speed_scale;
    k->speed_max = cfg->speed_max;
    k->rate_max = cfg->rate_max;
    k->length = cfg->metric_length;
    return k;
}

void bp_kdl_destroy(bp_kdl *k)
{
    delete k->ik;
    delete k->jac_solver;
    delete k->fk;
    delete k;
}

int bp_kdl_kinematics(bp_kdl *k, const double q[6], const double twist[6], bp_kin_output *out)
{
    for (int i = 0; i < 6; ++i) {
        k->q(i) = q[i];
    }
    int st = k->fk->JntToCart(k->q, k->tool);
    if (st >= 0) {
        st = k->jac_solver->JntToJac(k->q, k->jac);
    }
    // our twist [w; v at the base origin] as KDL's Twist at the tool point,
    // clamped to the Cartesian limits as a whole
    const KDL::Vector w(twist[0], twist[1], twist[2]);
    const KDL::Vector v = KDL::Vector(twist[3], twist[4], twist[5]) + w * k->tool.p;
    double scale = 1.0;
    const double wn = w.Norm(), vn = v.Norm();
    if (wn > k->rate_max) {
        scale = k->rate_max / wn;
    }
    if (vn * scale > k->speed_max) {
        scale = k->speed_max / vn;
    }
    if (st >= 0) {
        st = k->ik->CartToJnt(k->q, KDL::Twist(v * scale, w * scale), k->qd);
    }
    double jscale = 1.0;
    for (int i = 0; i < 6; ++i) {
        const double lim = k->joint_scale * k->qd_max[i];
        if (std::fabs(k->qd(i)) * jscale > lim) {
            jscale = lim / std::fabs(k->qd(i));
        }
    }
    for (int i = 0; i < 6; ++i) {
        out->qd[i] = k->qd(i) * jscale;
    }
    out->scale = scale * jscale;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out->tool_rot[i][j] = k->tool.M(i, j);
        }
        out->tool_point[i] = k->tool.p(i);
    }
    for (int c = 0; c < 6; ++c) {
        for (int r = 0; r < 6; ++r) {
            out->jac[c][r] = k->jac(r, c);
        }
    }
    return out->status = (st < 0) ? 1 : 0;
}
