#include "math/pose.hpp"

#include <cmath>

#include "math/rotation.hpp"

namespace vgfc {

Pose translationPose(const Vec3& t) { return makePose(Mat3::Identity(), t); }

Pose makePose(const Mat3& r, const Vec3& t) {
  Pose p = Pose::Identity();
  p.linear() = r;
  p.translation() = t;
  return p;
}

bool poseFromMatrix(const Mat4& m, Pose* out, double tol) {
  if (!m.allFinite()) return false;
  const Mat3 r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff() > tol) return false;
  if (std::abs(r.determinant() - 1.0) > tol) return false;
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tol) return false;
  *out = makePose(projectToRotation(r), m.topRightCorner<3, 1>());
  return true;
}

Mat6 twistTransform(const Mat3& r, const Vec3& t) {
  Mat6 m = Mat6::Zero();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 3>() = skew(t) * r;
  m.bottomRightCorner<3, 3>() = r;
  return m;
}

Pose applyScrew(const Pose& t_b_g, const Vec6& screw, double h) {
  const Mat3 r_omega = rotationFromAngleAxis(h * screw.tail<3>());  // (2.26)-(2.27)
  return makePose(r_omega * t_b_g.linear(), t_b_g.translation() + h * screw.head<3>());  // (2.28)-(2.30)
}

Vec6 screwBetween(const Pose& from, const Pose& to, double h) {
  Vec6 s;
  s.head<3>() = (to.translation() - from.translation()) / h;
  s.tail<3>() = angleAxisFromRotation(to.linear() * from.linear().transpose()) / h;
  return s;
}

PoseDistance poseDistance(const Pose& a, const Pose& b) {
  return {(a.translation() - b.translation()).norm(),
          rotationAngle(a.linear().transpose() * b.linear())};
}

}  // namespace vgfc
