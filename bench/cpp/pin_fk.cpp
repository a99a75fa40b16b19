// Pinocchio timing of the arm's forward kinematics + end-effector Jacobian, from
// C++ (no binding overhead). The wheel ships no urdfdom headers, so the model is
// built here joint by joint exactly as tests/arm4.urdf says (q1: revolute about
// +z; q2..q4: revolute about -y; offsets l1 up, l2, l3 along x; frame "ee" l4
// further); compare.py checks that its h and J equal those of the URDF loaded
// by Pinocchio's Python parser. The same call sequence a C++ user
// would write (forwardKinematics + updateFramePlacement + computeFrameJacobian,
// LOCAL_WORLD_ALIGNED). Prints "fk_jac_ns median min max" over repeated batches,
// and h, J at one q for the cross-check. Built by bench/python/compare.py.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

int main(int argc, char** argv) {
  (void)argc;
  (void)argv;
  using namespace pinocchio;
  Model model;
  const Eigen::Vector3d ny(0, -1, 0);
  const Inertia I = Inertia::FromBox(1.0, 0.05, 0.05, 0.05);
  JointIndex j1 = model.addJoint(0, JointModelRZ(), SE3::Identity(), "q1");
  model.appendBodyToJoint(j1, I);
  JointIndex j2 = model.addJoint(j1, JointModelRevoluteUnaligned(ny),
                                 SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.10)), "q2");
  model.appendBodyToJoint(j2, I);
  JointIndex j3 = model.addJoint(j2, JointModelRevoluteUnaligned(ny),
                                 SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.35, 0, 0)), "q3");
  model.appendBodyToJoint(j3, I);
  JointIndex j4 = model.addJoint(j3, JointModelRevoluteUnaligned(ny),
                                 SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.30, 0, 0)), "q4");
  model.appendBodyToJoint(j4, I);
  model.addFrame(Frame("ee", j4, 0, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.10, 0, 0)),
                       OP_FRAME));
  pinocchio::Data data(model);
  const auto fid = model.getFrameId("ee");
  Eigen::VectorXd q(4);
  q << 0.1, 0.6, -0.9, 0.3;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 4);
  double sink = 0;
  const int inner = 20000;
  std::vector<double> per;
  for (int rep = 0; rep < 41; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < inner; ++i) {
      q[0] += 1e-9;
      pinocchio::forwardKinematics(model, data, q);
      pinocchio::updateFramePlacement(model, data, fid);
      J.setZero();
      pinocchio::computeFrameJacobian(model, data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
      sink += data.oMf[fid].translation()[0] + J(0, 1);
    }
    auto t1 = std::chrono::steady_clock::now();
    per.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / inner);
  }
  std::sort(per.begin(), per.end());
  std::printf("fk_jac_ns %.2f %.2f %.2f\n", per[per.size() / 2], per.front(), per.back());
  q << 0.1, 0.6, -0.9, 0.3;
  pinocchio::forwardKinematics(model, data, q);
  pinocchio::updateFramePlacement(model, data, fid);
  J.setZero();
  pinocchio::computeFrameJacobian(model, data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
  auto h = data.oMf[fid].translation();
  std::printf("h %.17g %.17g %.17g\n", h[0], h[1], h[2]);
  for (int r = 0; r < 3; ++r)
    std::printf("J %.17g %.17g %.17g %.17g\n", J(r, 0), J(r, 1), J(r, 2), J(r, 3));
  std::fprintf(stderr, "sink %g\n", sink);
  return 0;
}
