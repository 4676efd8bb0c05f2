// The features the mission servoes on, tracked in both cameras: the gripper's four dots (grasp)
// and the pen's band (transfer, approach, draw), each by its own Kalman tracker (vision/tracker,
// 2.34-2.39) with its own windows. A track starts where the kinematics and the calibration put
// the feature (acquireByPrediction), follows it with the image velocity of the screw actually
// sent (feed: J''_v r_dot of 2.34), and gives its position predicted to the control instant
// (predict: the cameras' delays compensated). A feature the tracker has lost is looked for
// again with every new frame (reacquire) where the kinematics put it plus the offset measured
// when it was first found. No allocation; bounded work.
#pragma once

#include <array>

#include "camera/stereo.hpp"
#include "mission/draw/acquire_view.hpp"
#include "mission/draw/camera_frames.hpp"
#include "mission/draw/note.hpp"
#include "mission/draw/tool_view.hpp"
#include "vision/tracker.hpp"

namespace vgfc::mission::draw {

class FeatureTracks {
 public:
  // Init: the trackers' settings (usable: checkConfig).
  void configure(const TrackerConfig& dots, const TrackerConfig& band);
  // The robot's lag as identified: both trackers' model time constant T of (2.34).
  void setRobotLag(double lag_s);
  const FeatureTracker& tracker(Tracked o) const { return o == Tracked::kGripperDots ? dots_ : band_; }

  // Stops every track of both objects.
  void reset();
  // Stops the object's tracks.
  void stop(Tracked o);
  // Every fresh frame corrects the tracks of its camera (both objects).
  void process(const CameraFrames& frames);

  // Each of the object's points in both cameras' latest frames: the dark blob nearest where the
  // kinematics (t_b_g) and the calibration put it, in a window around that prediction (a wider
  // one first, then the tracker's own if the wide one's threshold was taken by an edge), within
  // gate_px, no two points on one blob; then their tracks start there. False (*note says
  // which point, no track started) if one is not found. *view (if given) gets the gripper's
  // dots predicted and found (group kViewGripper).
  bool acquireByPrediction(Tracked o, const StereoRig& rig, const ToolView& tool, const Pose& t_b_g,
                           const CameraFrames& frames, double gate_px, Note* note, AcquireView* view = nullptr);
  // Every track of the object is tracking (or held across a missed frame).
  bool ok(Tracked o) const;
  // The lost tracks of the object looked for in this tick's fresh frames, within gate_px of
  // where the kinematics put them plus their offset at acquisition; true once all are tracked.
  bool reacquire(Tracked o, const StereoRig& rig, const ToolView& tool, const Pose& t_b_g,
                 const CameraFrames& frames, double gate_px);
  // The object's features predicted to the control instant t_s.
  void predict(Tracked o, double t_s, StereoFeatures* y) const;
  // The tracks' inputs from t_s on: the image velocity of each point under the screw sent.
  void feed(Tracked o, const StereoRig& rig, const ToolView& tool, const Pose& t_b_g, const Vec6& screw, double t_s);

 private:
  FeatureTracker& trackerOf(Tracked o) { return o == Tracked::kGripperDots ? dots_ : band_; }
  Vec2& bias(Tracked o, int k, int i);

  FeatureTracker dots_;
  FeatureTracker band_;
  // Measured minus predicted (kinematics through the calibration) image position of each
  // tracked point when it was first found: where to look for it again.
  std::array<std::array<Vec2, kGripperFeatures>, kCameras> dots_bias_{};
  std::array<Vec2, kCameras> band_bias_{};
};

}  // namespace vgfc::mission::draw
