// The arm kinematics (pipeline.h, steps 1 and 9) with Pinocchio, the
// reference for fast rigid-body kinematics, as its users write it: a
// pinocchio::Model of six revolute-Z joints built from sc_arm_ur5e()'s
// standard DH parameters, the tool point as an operational frame on the last
// joint, then computeFrameJacobian (forward kinematics up to the frame's
// joint and the frame Jacobian in one call) and updateFramePlacement (the
// frame's pose). The DLS that follows is the Eigen peer's own
// (bp_eigen_dls_solve, eigen.cpp), so that "Pinocchio + DLS" differs from the
// Eigen peer only in the kinematics.
//
// The model: standard DH T_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
// (the convention of sc_kin_fk). Pinocchio places joint i at
// parent * placement_i and then turns it by Rz(q_i), so
//   placement_1 = Rz(offset_1),
//   placement_i = Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) Rz(offset_i),
// and the tool frame sits on joint 6 at Tz(d_6) Tx(a_6) Rx(alpha_6) Trans(p),
// p the metric point in the flange frame; its rotation is the flange's.
//
// Reference frame: pinocchio::WORLD, whose Jacobian columns are the joints'
// unit twists in the base frame with the linear part at the base origin,
// [v; w]: ours is [w; v] with v at the base origin, so only the two halves
// swap (no shift). Pinocchio is PyPI's libpinocchio; its algorithms come
// from its shared library's explicit instantiations, as its CMake target
// links them (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION; they exist for
// q = VectorXd and J = Matrix6x, hence those types), or with BX_PIN_INST=0
// (bench/module.mk) are compiled here from its headers (-O2 -DNDEBUG, like
// the other peers).
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/multibody.hpp>

#include <new>
#include <string>

#include "pipeline.h"

namespace {

pinocchio::SE3 rot_z(double angle)
{
    return pinocchio::SE3(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                          Eigen::Vector3d::Zero());
}

// Tz(d) Tx(a) Rx(alpha): the constant part of a standard DH step
pinocchio::SE3 dh_link(double d, double a, double alpha)
{
    return pinocchio::SE3(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                          Eigen::Vector3d(a, 0.0, d));
}

}  // namespace

struct bp_pin {
    pinocchio::Model model;
    pinocchio::Data *data = nullptr;
    pinocchio::FrameIndex tool = 0;
    Eigen::VectorXd q;              // Pinocchio's configuration type (its instantiations take it)
    pinocchio::Data::Matrix6x jac;  // [v; w], WORLD
    const bp_eigen *dls = nullptr;  // the Eigen peer, for its DLS
};

bp_pin *bp_pin_create(const bp_config *cfg, const bp_eigen *dls)
{
    bp_pin *p = new (std::nothrow) bp_pin;
    if (p == nullptr || dls == nullptr) {
        delete p;
        return nullptr;
    }
    pinocchio::JointIndex parent = 0;
    pinocchio::SE3 place = rot_z(cfg->offset[0]);
    for (int i = 0; i < 6; ++i) {
        parent = p->model.addJoint(parent, pinocchio::JointModelRZ(), place, "joint" + std::to_string(i + 1));
        if (i + 1 < 6) {
            place = dh_link(cfg->d[i], cfg->a[i], cfg->alpha[i]) * rot_z(cfg->offset[i + 1]);
        }
    }
    const pinocchio::SE3 tool_in_flange(Eigen::Matrix3d::Identity(), Eigen::Vector3d(cfg->tool_point_flange));
    p->tool = p->model.addFrame(
        pinocchio::Frame("tool_point", parent, dh_link(cfg->d[5], cfg->a[5], cfg->alpha[5]) * tool_in_flange,
                         pinocchio::OP_FRAME));
    p->data = new (std::nothrow) pinocchio::Data(p->model);
    if (p->data == nullptr || p->model.nq != 6 || p->model.nv != 6) {
        bp_pin_destroy(p);
        return nullptr;
    }
    p->q = Eigen::VectorXd::Zero(6);
    p->jac = pinocchio::Data::Matrix6x::Zero(6, 6);
    p->dls = dls;
    return p;
}

void bp_pin_destroy(bp_pin *p)
{
    if (p != nullptr) {
        delete p->data;
        delete p;
    }
}

int bp_pin_fk_jacobian(bp_pin *p, const double q[6], bp_kin_output *out)
{
    for (int i = 0; i < 6; ++i) {
        p->q[i] = q[i];
    }
    pinocchio::computeFrameJacobian(p->model, *p->data, p->q, p->tool, pinocchio::WORLD, p->jac);
    const pinocchio::SE3 &tool = pinocchio::updateFramePlacement(p->model, *p->data, p->tool);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out->tool_rot[i][j] = tool.rotation()(i, j);
        }
        out->tool_point[i] = tool.translation()[i];
    }
    for (int c = 0; c < 6; ++c) {
        for (int r = 0; r < 3; ++r) {
            out->jac[c][r] = p->jac(3 + r, c);  // w
            out->jac[c][3 + r] = p->jac(r, c);  // v at the base origin
        }
    }
    return out->status = 0;  // Pinocchio reports nothing; the check compares every value
}

int bp_pin_kinematics(bp_pin *p, const double q[6], const double twist[6], bp_kin_output *out)
{
    if (bp_pin_fk_jacobian(p, q, out) != 0) {
        return out->status;
    }
    return out->status = bp_eigen_dls_solve(p->dls, out->jac, out->tool_point, twist, out->qd, &out->scale);
}
