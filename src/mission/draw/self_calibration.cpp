#include "mission/draw/self_calibration.hpp"

#include <algorithm>
#include <cmath>

#include "base/units.hpp"
#include "camera/pinhole.hpp"
#include "cell/thesis_cell.hpp"

namespace vgfc::mission::draw {

namespace {

constexpr double kMarginPx = 40.0;       // the rough rig's 2 deg and 2 cm: up to ~36 px in the image
constexpr double kMinToolZ_m = 1.30;     // above the pen standing in its holder (its top: 1.28 m)
constexpr double kSpeedFraction = 0.25;  // of each joint's limit, as the mission's other joint moves
constexpr double kSettleS = 0.4;
constexpr double kDwellS = 0.5;          // 15 frames per camera at rest
constexpr int kMinPoses = 8;  // the covariance does not know the dots' and the kinematics' biases: visit most
constexpr double kTargetSigma_m = 0.001;                 // per axis, both cameras
constexpr double kTargetSigma_rad = 0.03 * kRadPerDeg;

}  // namespace

bool SelfCalibration::start(const StereoRig& rig, const std::array<Vec3, 4>& dots_g, ArmMotion& arm, double t_s,
                            const char** why) {
  // Candidates on a grid over the work area and the yaw; the visible and reachable ones.
  constexpr int kCandidates = 5 * 3 * 2 * 3;
  std::array<Vec4, kCandidates> c{};  // x, y, z, yaw
  std::array<Joints, kCandidates> q{};
  int n = 0;
  for (double x : {0.90, 0.98, 1.06, 1.14, 1.22})
    for (double y : {-0.09, 0.0, 0.09})
      for (double z : {kMinToolZ_m, kMinToolZ_m + 0.06})
        for (double yaw : {-0.35, 0.0, 0.35}) {
          const Pose p = cell::pointingDown(Vec3(x, y, z), yaw);
          bool seen = true;
          for (const Vec3& d : dots_g)
            for (int k = 0; k < 2 && seen; ++k) {
              const Vec3 x_c = rig.T_c_b(k) * (p * d);
              seen = inFront(x_c, 0.3) && rig.inImage(project(rig.cam[k], x_c), kMarginPx);
            }
          Joints qj;
          if (!seen || arm.robot().inverse(p, arm.command(), &qj) != IkStatus::kOk) continue;
          c[static_cast<std::size_t>(n)] = Vec4(x, y, z, yaw);
          q[static_cast<std::size_t>(n)] = qj;
          ++n;
        }
  if (n < kMinPoses) {
    *why = "--calib-rough: too few poses show the gripper's dots to both cameras";
    stage_ = Stage::kFailed;
    return false;
  }
  // Spread: the first nearest the candidates' mean, then each the farthest from those chosen
  // (position, and yaw at 0.2 m per rad).
  auto dist = [&](int a, int b) {
    const Vec4 d = c[static_cast<std::size_t>(a)] - c[static_cast<std::size_t>(b)];
    return std::sqrt(d.head<3>().squaredNorm() + 0.04 * d(3) * d(3));
  };
  Vec4 mean = Vec4::Zero();
  for (int i = 0; i < n; ++i) mean += c[static_cast<std::size_t>(i)] / n;
  std::array<int, kMaxPoses> chosen{};
  int first = 0;
  for (int i = 1; i < n; ++i)
    if ((c[static_cast<std::size_t>(i)] - mean).norm() < (c[static_cast<std::size_t>(first)] - mean).norm()) first = i;
  chosen[0] = first;
  count_ = 1;
  while (count_ < std::min(kMaxPoses, n)) {
    int best = -1;
    double best_d = -1.0;
    for (int i = 0; i < n; ++i) {
      double d = 1e9;
      for (int j = 0; j < count_; ++j) d = std::min(d, dist(i, chosen[static_cast<std::size_t>(j)]));
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    chosen[static_cast<std::size_t>(count_++)] = best;
  }
  for (int i = 0; i < count_; ++i) q_[static_cast<std::size_t>(i)] = q[static_cast<std::size_t>(chosen[static_cast<std::size_t>(i)])];
  index_ = 0;
  start_s_ = t_s;
  end_s_ = -1.0;
  beginMove(arm, t_s);
  return true;
}

void SelfCalibration::beginMove(ArmMotion& arm, double t_s) {
  arm.startJointMove(q_[static_cast<std::size_t>(index_)], kSpeedFraction);
  stage_ = Stage::kMove;
  stage_start_s_ = t_s;
}

SelfCalibration::Stage SelfCalibration::step(ArmMotion& arm, const OnlineCalib& online, double t_s) {
  switch (stage_) {
    case Stage::kMove:
      if (arm.stepJointMove(t_s - stage_start_s_)) {
        stage_ = Stage::kSettle;
        stage_start_s_ = t_s;
      }
      break;
    case Stage::kSettle:
      if (t_s - stage_start_s_ >= kSettleS) {
        stage_ = Stage::kDwell;
        stage_start_s_ = t_s;
      }
      break;
    case Stage::kDwell: {
      if (t_s - stage_start_s_ < kDwellS) break;
      ++index_;
      bool good = index_ >= kMinPoses;
      for (int k = 0; k < 2 && good; ++k) {
        const Mat6 cov = online.estimator().camera(k).covariance();
        good = std::sqrt(cov.diagonal().head<3>().maxCoeff()) < kTargetSigma_m &&
               std::sqrt(cov.diagonal().tail<3>().maxCoeff()) < kTargetSigma_rad;
      }
      if (good || index_ >= count_) {
        stage_ = Stage::kDone;
        end_s_ = t_s;
      } else {
        beginMove(arm, t_s);
      }
      break;
    }
    case Stage::kDone:
    case Stage::kFailed: break;
  }
  return stage_;
}

}  // namespace vgfc::mission::draw
