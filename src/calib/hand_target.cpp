#include "calib/hand_target.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <string>

#include "base/units.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

namespace {

// 2 sin(theta/2) n of a rotation (Tsai-Lenz's modified Rodrigues vector).
Vec3 modifiedRodrigues(const Mat3& r) {
  const Vec3 k = angleAxisFromRotation(r);
  const double th = k.norm();
  return th > 0.0 ? Vec3(2.0 * std::sin(0.5 * th) * k / th) : Vec3::Zero();
}

std::string degrees(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f deg", rad * kDegPerRad);
  return buf;
}

}  // namespace

Pose solveAxXb(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  const int n = static_cast<int>(a.size());
  Eigen::MatrixXd m(3 * n, 3);
  Eigen::VectorXd rhs(3 * n);
  for (int k = 0; k < n; ++k) {
    const Vec3 pa = modifiedRodrigues(a[k].linear()), pb = modifiedRodrigues(b[k].linear());
    m.block<3, 3>(3 * k, 0) = skew(pa + pb);
    rhs.segment<3>(3 * k) = pb - pa;
  }
  const Vec3 g = m.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(rhs);  // tan(theta/2) n
  // The Cayley transform of g: R = (I - [g]x)^{-1} (I + [g]x).
  const Mat3 sg = skew(g);
  const Mat3 rx = projectToRotation((Mat3::Identity() - sg).inverse() * (Mat3::Identity() + sg));
  for (int k = 0; k < n; ++k) {
    m.block<3, 3>(3 * k, 0) = a[k].linear() - Mat3::Identity();
    rhs.segment<3>(3 * k) = rx * b[k].translation() - a[k].translation();
  }
  const Vec3 tx = m.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(rhs);
  return makePose(rx, tx);
}

Pose meanPose(const std::vector<Pose>& poses) {
  Mat3 rs = Mat3::Zero();
  Vec3 ts = Vec3::Zero();
  for (const Pose& p : poses) {
    rs += p.linear();
    ts += p.translation();
  }
  return makePose(projectToRotation(rs), ts / static_cast<double>(poses.size()));
}

HandTarget handTargetCalibration(const std::vector<Pose>& T_c_t, const std::vector<Pose>& T_b_g, TargetMount mount) {
  const bool in_hand = mount == TargetMount::kWorld;
  const int n = static_cast<int>(T_c_t.size());
  if (static_cast<int>(T_b_g.size()) != n) throw CalibError("hand-target calibration: pose counts differ");
  if (n < 3)
    throw CalibError("hand-target calibration needs at least 3 robot poses (2 motions about "
                     "different axes), got " + std::to_string(n));
  std::vector<Pose> a, b;
  std::vector<Vec3> axes;
  double largest = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Pose bij = T_b_g[j].inverse() * T_b_g[i];
      const Vec3 k = angleAxisFromRotation(bij.linear());
      largest = std::max(largest, k.norm());
      if (k.norm() < kMinPairRotationRad) continue;
      a.push_back(in_hand ? Pose(T_c_t[j] * T_c_t[i].inverse()) : Pose(T_c_t[j].inverse() * T_c_t[i]));
      b.push_back(bij);
      axes.push_back(k.normalized());
    }
  if (a.size() < 2)
    throw CalibError("hand-target calibration: the robot rotations are too small (the largest "
                     "rotation between two poses is " + degrees(largest) + ", need at least two pairs above " +
                     degrees(kMinPairRotationRad) + "): turn the target more between poses");
  double spread = 0.0;
  for (std::size_t p = 0; p < axes.size(); ++p)
    for (std::size_t q = p + 1; q < axes.size(); ++q)
      spread = std::max(spread, std::asin(std::min(1.0, axes[p].cross(axes[q]).norm())));
  if (spread < kMinAxisSpreadRad)
    throw CalibError("hand-target calibration: the rotation axes between poses are parallel (the "
                     "widest angle between two of them is " + degrees(spread) + ", need " +
                     degrees(kMinAxisSpreadRad) + "): rotate the target about at least two different axes");
  HandTarget out;
  out.pairs_used = static_cast<int>(a.size());
  std::vector<Pose> ends;
  if (in_hand) {
    out.T_c_g = solveAxXb(a, b);
    for (int i = 0; i < n; ++i) ends.push_back(T_b_g[i] * out.T_c_g.inverse() * T_c_t[i]);
    out.T_b_t = meanPose(ends);
  } else {
    out.T_t_g = solveAxXb(a, b);
    for (int i = 0; i < n; ++i) ends.push_back(T_c_t[i] * out.T_t_g * T_b_g[i].inverse());
    out.T_c_b = meanPose(ends);
  }
  return out;
}

}  // namespace vgfc::calib
