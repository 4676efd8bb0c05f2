#include "mission/draw/acquire_phase.hpp"

#include "mission/draw/contact_phase.hpp"

#include "camera/pinhole.hpp"
#include "cell/thesis_cell.hpp"
#include "mission/draw/arm_motion.hpp"
#include "mission/draw/camera_frames.hpp"
#include "mission/draw/feature_tracks.hpp"
#include "mission/draw/records.hpp"
#include "mission/draw/scene_survey.hpp"
#include "mission/draw/tool_view.hpp"

namespace vgfc::mission::draw {

void AcquirePhase::begin(DrawContext& c) {
  Joints q_park;
  if (c.arm.robot().inverse(cell::pointingDown(c.cfg.park_b, 0.0), c.arm.command(), &q_park) != IkStatus::kOk) {
    c.machine.fail(c.t_s, "the park pose is out of the arm's reach");
    return;
  }
  c.arm.startJointMove(q_park, c.cfg.joint_speed_fraction);
  clock_.enter(Stage::kPark, c.t_s);
}

void AcquirePhase::useRobotLag(DrawContext& c) {
  // The park move is the first motion: the lag its set-points and measured joints show is the
  // force law's (the gain and the contact speed) and the trackers' (the image velocity follows
  // the commanded one through it, 2.34).
  const LagEstimator& lag = c.arm.lagEstimator();
  if (!lag.identified()) return;
  c.contact.setRobotLag(lag.lag());
  c.tracks.setRobotLag(lag.lag());
}

void AcquirePhase::step(DrawContext& c, const TickInputs& in) {
  const double t = in.t_s;
  switch (clock_.stage()) {
    case Stage::kPark:
      if (c.arm.stepJointMove(clock_.time(t))) clock_.enter(Stage::kParkSettle, t);
      c.arm.observeLag();
      return;
    case Stage::kParkSettle:
      c.arm.observeLag();
      if (clock_.time(t) >= c.cfg.settle_s) {
        useRobotLag(c);
        clock_.enter(Stage::kScene, t);
      }
      return;
    case Stage::kScene:
      // Both cameras' latest frames, exposed since the arm settled; a new try with every frame,
      // until the search gives up saying what it could not find.
      if (c.frames.freshPairSince(clock_.start()) &&
          c.survey.detect(c.cfg, c.rig, c.frames, &c.records.note, &c.records.acquire_view)) {
        clock_.enter(Stage::kSceneAverage, t);
      } else if (clock_.time(t) > c.cfg.scene_timeout_s) {
        c.machine.abort(t, c.records.note.empty() ? "no frames from both cameras after the arm settled" : c.records.note.text);
      }
      return;
    case Stage::kSceneAverage: {
      for (int k = 0; k < kCameras; ++k)
        if (c.frames.fresh(k) && c.survey.framesAveraged(k) < c.cfg.scene_frames)
          c.survey.accumulate(c.cfg, k, c.frames.image(k));
      if (c.survey.framesAveraged(0) < c.cfg.scene_frames || c.survey.framesAveraged(1) < c.cfg.scene_frames) return;
      if (!c.survey.finish(c.cfg, c.rig, &c.records.note, &c.records.acquire_view)) {
        c.machine.abort(t, c.records.note.text);
        return;
      }
      c.records.reference("pregrasp", c.scene().y_r_pregrasp, t);
      c.records.reference("grasp", c.scene().y_r_grasp, t);
      Joints q_ready;
      if (!planReady(c, &q_ready)) {
        c.machine.abort(t, "no pose above the holder shows the gripper's dots to both cameras");
        return;
      }
      c.arm.startJointMove(q_ready, c.cfg.joint_speed_fraction);
      clock_.enter(Stage::kReady, t);
      return;
    }
    case Stage::kReady:
      if (c.arm.stepJointMove(clock_.time(t))) clock_.enter(Stage::kReadySettle, t);
      return;
    case Stage::kReadySettle:
      if (clock_.time(t) >= c.cfg.settle_s) clock_.enter(Stage::kGripperDots, t);
      return;
    case Stage::kGripperDots:
      if (c.frames.freshPairSince(clock_.start()) &&
          c.tracks.acquireByPrediction(Tracked::kGripperDots, c.rig, c.tool, c.arm.pose(), c.frames, c.cfg.label_gate_px,
                                       &c.records.note, &c.records.acquire_view))
        c.machine.next(t);
      return;
  }
}

bool AcquirePhase::planReady(const DrawContext& c, Joints* q_ready) const {
  Pose t_o_pre = cell::graspInHolder();
  t_o_pre.translation() += Vec3(0.0, -c.cfg.pregrasp_height_m, 0.0);
  const Pose pre = c.scene().holder_b * t_o_pre;
  const double yaw = yawOf(pre);
  for (double s : {1.0, 0.75, 0.5, 0.25, 0.0}) {
    const Pose ready =
        cell::pointingDown(pre.translation() + s * c.cfg.ready_offset_b, yaw + s * c.cfg.ready_yaw_offset_rad);
    bool seen = true;
    for (const Vec3& d : c.tool.gripperDots())
      for (int k = 0; k < kCameras && seen; ++k) {
        const Vec3 x_b = ready * d;
        seen = inFront(c.rig.T_c_b(k) * x_b, 0.3) && c.rig.inImage(c.rig.projectBase(k, x_b), c.cfg.view_margin_px);
      }
    if (seen && c.arm.robot().inverse(ready, c.arm.command(), q_ready) == IkStatus::kOk) return true;
  }
  return false;
}

}  // namespace vgfc::mission::draw
