// The draw mission's on-line calibration (docs/calibration.md, "On-line calibration"): every
// frame in which the gripper's four dots are seen, in any phase, is an observation of the rig
// (calib/online_calibration): the dots found where the current estimate and the forward
// kinematics put them, with T_b_g interpolated to the frame's exposure from the measured joints
// of the last ticks. The estimator refines T_c1_b and T_c1_c2 and tests every observation for a
// moved camera.
//
// The dots are found jointly: the common image offset of the four (searched on a pixel grid,
// +-3 px around the last one, +-14 px after a frame where they were not found) that puts the
// four darkest pixels under the predictions, then each dot's centroid (vision/blob, the dot
// tracker's settings) at its prediction plus that offset; the frame counts when all four are
// found within 1.5 px of one common offset. A jump of the camera (a bump) moves all four alike,
// so they are found again in the next frame and the change test sees the jump.
//
// The mission keeps its starting calibration (the batch calibration of the chessboard, more
// accurate than a few seconds of gripper frames) until the change test says a camera moved, or
// when it was told the start is rough (--calib-rough): from then on (4 observations after the
// alarm) the rig it servoes with is
// the on-line estimate (a rough start: the estimate at the end of the self-calibration, then
// held until a camera move). No allocation after init; bounded
// work per frame (the offset grid, four blobs, one LM iteration over the window).
#pragma once

#include <array>
#include <cstdint>

#include <nlohmann/json_fwd.hpp>

#include "calib/online_calibration.hpp"
#include "camera/stereo.hpp"
#include "mission/draw/camera_frames.hpp"
#include "vision/blob.hpp"

namespace vgfc::mission::draw {

// The rig of --calib-rough: each camera's pose moved by 2 deg about a random axis and 2 cm
// along a random direction (in its own frame), drawn from the seed. Init-time.
StereoRig roughRig(const StereoRig& rig, std::uint64_t seed);

class OnlineCalib {
 public:
  // Init: the starting rig, the gripper's dots in g, the dots' blob settings; rough: the start
  // is known to be rough (its prior wide, the estimate used from the start).
  void configure(const StereoRig& rig, const std::array<Vec3, 4>& dots_g, const BlobParams& blob, bool rough);
  void start();
  // Every tick: the measured gripper pose (for the frames' exposure instants).
  void sense(double t_s, const Pose& t_b_g);
  // Every tick after the frames are taken: each fresh frame an observation. *rig gets the
  // on-line estimate when it is in use. Returns true if a camera move was detected this tick.
  bool process(const CameraFrames& frames, StereoRig* rig);

  const calib::OnlineCalibration& estimator() const { return est_; }
  bool inUse() const { return in_use_; }
  // A camera may have moved: the change test holds evidence worth at least one outlier's
  // share (h / persistence, which unchanged frames reach about once in 10^7), or it fired and
  // the estimate is not yet in use. The mission holds its in-plane motion meanwhile.
  bool suspect() const;
  // The rig the mission servoes with stays where it is from now on (until a camera move is
  // detected): the self-calibration is over, and a rig that keeps changing under the plane's
  // estimate (2.51) would turn the estimate's wander into slope.
  void freeze() { in_use_ = false; }
  double firstAlarmS() const { return first_alarm_s_; }
  // calib.online in summary.json (docs/mission.md).
  void summarize(nlohmann::json* summary) const;

 private:
  bool poseAt(double t_s, Pose* t_b_g) const;
  bool slow(double t_s) const;  // the gripper moved slowly enough around t_s to be an observation
  // The four dots in camera k's frame: false if not all found consistently.
  bool measure(int k, const GrayView& image, const Pose& t_b_g, calib::OnlineObservation* o);

  struct Sample {
    double t_s;
    Pose t_b_g;
  };
  static constexpr int kHistory = 64;  // ticks of measured poses kept (0.25 s at 250 Hz)

  calib::OnlineCalibration est_;
  StereoRig start_rig_;
  std::array<Vec3, 4> dots_g_{};
  BlobParams blob_;
  bool rough_ = false;
  bool in_use_ = false;  // the mission's rig follows the estimate
  bool used_ = false;    // ... and has at some point
  bool reconverging_ = false;  // an alarm, the estimate not yet in use
  std::array<Sample, kHistory> history_{};
  int history_head_ = 0, history_count_ = 0;
  std::array<Vec2, 2> offset_px_{Vec2::Zero(), Vec2::Zero()};
  std::array<int, 2> radius_px_{};
  std::array<int, 2> frames_used_{};
  std::array<int, 2> frames_missed_{};
  double first_alarm_s_ = -1.0;
  int first_alarm_camera_ = 0;
};

}  // namespace vgfc::mission::draw
