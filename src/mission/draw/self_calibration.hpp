// The draw mission's start from a rough calibration (--calib-rough, docs/calibration.md
// section 7): before the acquisition, the arm shows the gripper's dots to both cameras at a
// few poses spread over the work area and its yaw, so that the on-line calibration
// (mission/online_calib) sees the dots at positions spread in a volume (one pose fixes a camera
// poorly along its line of sight; the spread is what makes T_ck_b observable). At each pose: a
// joint move, a settle, then a dwell while the frames are observations. Done after the last
// pose, or earlier once both cameras' estimates are within their target sigmas. The poses are
// planned at start() from the rough rig: the dots inside both images with a margin that covers
// the rough rig's error, the tool point above the pen standing in its holder, reachable by IK.
// No allocation.
#pragma once

#include <array>
#include <cstdint>

#include "camera/stereo.hpp"
#include "math/types.hpp"
#include "mission/draw/arm_motion.hpp"
#include "mission/draw/online_calib.hpp"

namespace vgfc::mission::draw {

class SelfCalibration {
 public:
  static constexpr int kMaxPoses = 10;
  enum class Stage : std::uint8_t { kMove, kSettle, kDwell, kDone, kFailed };

  // Plans the poses from the rig and the arm's set-point; false (and why) if too few pass.
  bool start(const StereoRig& rig, const std::array<Vec3, 4>& dots_g, ArmMotion& arm, double t_s, const char** why);
  // One tick; returns the stage after it.
  Stage step(ArmMotion& arm, const OnlineCalib& online, double t_s);
  Stage stage() const { return stage_; }
  int poses() const { return count_; }
  int visited() const { return index_; }
  double startS() const { return start_s_; }
  double endS() const { return end_s_; }

 private:
  void beginMove(ArmMotion& arm, double t_s);

  std::array<Joints, kMaxPoses> q_{};
  int count_ = 0;
  int index_ = 0;
  Stage stage_ = Stage::kDone;
  double stage_start_s_ = 0.0;
  double start_s_ = -1.0, end_s_ = -1.0;
};

}  // namespace vgfc::mission::draw
