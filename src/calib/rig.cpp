#include "calib/rig.hpp"

#include <cmath>

#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

Pose poseIncrement(const Vec6& d) { return makePose(rotationFromAngleAxis(d.head<3>()), d.tail<3>()); }

Vec6 RobotPoseModel::features(const Pose& T_b_g) const {
  Vec6 z;
  z.head<3>() = (T_b_g.translation() - mean.translation()) / position_scale_m;
  z.tail<3>() = angleAxisFromRotation(mean.linear().transpose() * T_b_g.linear()) / rotation_scale_rad;
  return z;
}

Pose RobotPoseModel::corrected(const Pose& T_b_g) const {
  if (!first_order) return T_b_g;
  return T_b_g * poseIncrement(gains * features(T_b_g));
}

RobotPoseModel robotPoseFrame(const std::vector<Pose>& T_b_g) {
  RobotPoseModel m;
  if (T_b_g.empty()) return m;
  Mat3 rs = Mat3::Zero();
  Vec3 ts = Vec3::Zero();
  for (const Pose& p : T_b_g) {
    rs += p.linear();
    ts += p.translation();
  }
  m.mean = makePose(projectToRotation(rs), ts / static_cast<double>(T_b_g.size()));
  double sp = 0.0, sr = 0.0;
  for (const Pose& p : T_b_g) {
    sp += (p.translation() - m.mean.translation()).squaredNorm();
    sr += angleAxisFromRotation(m.mean.linear().transpose() * p.linear()).squaredNorm();
  }
  const double n = static_cast<double>(T_b_g.size());
  m.position_scale_m = std::max(std::sqrt(sp / (3.0 * n)), 1e-3);
  m.rotation_scale_rad = std::max(std::sqrt(sr / (3.0 * n)), 1e-3);
  return m;
}

Pose SystemParameters::targetInCamera1(const SystemObservations& obs, int i) const {
  switch (obs.mode) {
    case RigMode::kCamera:
    case RigMode::kStereo: return T_c1_t[i];
    case RigMode::kEyeToHand: return T_c1_b * robot.corrected(obs.T_b_g[i]) * T_t_g.inverse();
    case RigMode::kEyeInHand: return T_c1_g * robot.corrected(obs.T_b_g[i]).inverse() * T_b_t;
  }
  return Pose::Identity();
}

Vec2 predictCorner(const SystemParameters& p, const SystemObservations& obs, int i, int k, const Vec3& M) {
  return project(p.cam[k], p.cameraFromCamera1(k) * (p.targetInCamera1(obs, i) * (p.target_scale * M)));
}

Vec2 predictCorner(const SystemParameters& p, RigMode mode, const Pose& T_b_g, int k, const Vec3& M) {
  const Pose T_b_g_true = p.robot.corrected(T_b_g);
  const Pose T_c1_t = mode == RigMode::kEyeInHand ? Pose(p.T_c1_g * T_b_g_true.inverse() * p.T_b_t)
                                                  : Pose(p.T_c1_b * T_b_g_true * p.T_t_g.inverse());
  return project(p.cam[k], p.cameraFromCamera1(k) * (T_c1_t * (p.target_scale * M)));
}

}  // namespace vgfc::calib
