// The acquire phase (docs/mission.md, Acquire): park the arm out of the cameras' way, survey
// the scene (mission/scene_survey: the holder, the board's dots, the grasp references), move
// above the holder offset from the pre-grasp, find the gripper's dots there by prediction and
// start their tracks.
//   park, settle      a joint move to the park pose; 0.6 s before frames count
//   scene, average    the survey's search with every frame (for scene_timeout_s at most: then
//                     the phase gives up with the survey's note), then ten frames averaged
//   ready, settle     a joint move above the holder (less offset if the dots would leave an image)
//   gripper dots      the dots where the kinematics put them: their tracks start; the grasp follows
#pragma once

#include <cstdint>

#include "mission/draw/phase_context.hpp"
#include "mission/mission.hpp"

namespace vgfc::mission::draw {

class AcquirePhase {
 public:
  enum class Stage : std::uint8_t { kPark, kParkSettle, kScene, kSceneAverage, kReady, kReadySettle, kGripperDots };

  void begin(DrawContext& c);
  void step(DrawContext& c, const TickInputs& in);
  Stage stage() const { return clock_.stage(); }

 private:
  void useRobotLag(DrawContext& c);
  // A pose above the holder from which the grasp servo starts: the pre-grasp as the
  // calibration sees it, offset by DrawConfig::ready_offset_b and ready_yaw_offset_rad (less
  // and less) until the gripper's dots are inside both images and the arm reaches it.
  bool planReady(const DrawContext& c, Joints* q_ready) const;

  StageClock<Stage> clock_;  // frames exposed before a search stage began (the arm moving) do not count
};

}  // namespace vgfc::mission::draw
