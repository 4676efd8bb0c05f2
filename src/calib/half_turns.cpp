#include "calib/half_turns.hpp"

#include <array>
#include <cmath>
#include <vector>

#include "calib/chessboard.hpp"
#include "calib/hand_target.hpp"
#include "calib/zhang.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {
namespace {

// T_c_t of each view of one camera from the closed form (its K does not depend on half turns).
std::vector<Pose> roughViewPoses(const SystemObservations& obs, const std::vector<int>& views, int k) {
  std::vector<ViewCorners> v;
  for (int i : views) v.push_back(obs.corners[k][i]);
  const Vec2 centre(0.5 * (obs.width - 1), 0.5 * (obs.height - 1));
  return calibrateCameraClosedForm(obs.model, v, obs.width > 0 ? &centre : nullptr).T_c_t;
}

}  // namespace

void resolveHalfTurns(SystemObservations* obs, const ChessboardTarget& target) {
  if (!hasRobot(obs->mode)) return;
  std::array<std::vector<int>, 2> views;
  for (int k = 0; k < obs->cameras; ++k)
    for (int i = 0; i < obs->views(); ++i)
      if (obs->seen(k, i)) views[k].push_back(i);
  for (int k = 0; k < obs->cameras; ++k)
    if (views[k].size() < 3) return;
  try {
    // (The relative rotation of two views has the robot's angle in both mounts: eye-in-hand's
    // R_j R_i^T and eye-to-hand's R_j^T R_i are conjugate.)
    for (int k = 0; k < obs->cameras; ++k) {
      // Relative to the first view: of the two orders of view i, the one whose rotation from
      // the first view turns by the robot's angle.
      const std::vector<Pose> as_is = roughViewPoses(*obs, views[k], k);
      const int ref = views[k][0];
      for (std::size_t v = 1; v < views[k].size(); ++v) {
        const int i = views[k][v];
        const double robot = rotationAngle((obs->T_b_g[ref].inverse() * obs->T_b_g[i]).linear());
        const Mat3 a = (as_is[0].inverse() * as_is[v]).linear();
        const Mat3 turn = rotationFromAngleAxis(Vec3(0, 0, M_PI));  // a half turn about the target's z
        const double keep = std::abs(rotationAngle(a) - robot), flip = std::abs(rotationAngle(a * turn) - robot);
        if (flip < keep) obs->corners[k][i] = halfTurn(obs->corners[k][i], target);
      }
    }
    if (obs->cameras < 2) return;
    // Between the cameras: camera 2's whole set turned or not, whichever target end (T_t_g or
    // T_b_t) agrees with camera 1's.
    const bool in_hand = obs->mode == RigMode::kEyeInHand;
    auto handTarget = [&](int k) {
      std::vector<Pose> robot;
      for (int i : views[k]) robot.push_back(obs->T_b_g[i]);
      const HandTarget h =
          handTargetCalibration(roughViewPoses(*obs, views[k], k), robot, in_hand ? TargetMount::kWorld : TargetMount::kGripper);
      return in_hand ? h.T_b_t : h.T_t_g;
    };
    const Pose x1 = handTarget(0), x2 = handTarget(1);
    for (int i : views[1]) obs->corners[1][i] = halfTurn(obs->corners[1][i], target);
    const Pose x2_turned = handTarget(1);
    const PoseDistance keep = poseDistance(x1, x2), turned = poseDistance(x1, x2_turned);
    if (keep.rotation_rad <= turned.rotation_rad)
      for (int i : views[1]) obs->corners[1][i] = halfTurn(obs->corners[1][i], target);
  } catch (const CalibError&) {
    // Too few or degenerate views: calibrateSystem reports what is missing.
  }
}

}  // namespace vgfc::calib
