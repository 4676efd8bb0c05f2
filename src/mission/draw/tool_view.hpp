// The tool as the calibrated cameras see it: the two objects the mission tracks (the gripper's
// four dots, the pen's band round its tip), where each appears for a gripper pose (the dots
// through the rig, the band through its area model, mission/band_model), and the band's
// geometry the drawing servo works with: where the band is when the tip is above a dot, its
// image reference y_r there, and the band's position from its two images (the inverse).
// Only the controller's own models (cell/thesis_cell, DrawConfig), never the simulator's
// truth. No allocation.
#pragma once

#include <array>
#include <cstdint>

#include "camera/stereo.hpp"
#include "math/types.hpp"
#include "mission/draw/draw_config.hpp"
#include "servo/jacobian.hpp"

namespace vgfc::mission::draw {

// What the mission tracks in both cameras.
enum class Tracked : std::uint8_t { kGripperDots, kTipMark };
constexpr int pointCount(Tracked o) { return o == Tracked::kGripperDots ? kGripperFeatures : 1; }

// The yaw of a gripper pointing down (cell::pointingDown): x_g = Rz(yaw) (-1, 0, 0).
double yawOf(const Pose& t_b_g);

class ToolView {
 public:
  ToolView();
  // Init: the pen's models from the settings (tip mark, tip, the pen in the gripper).
  void configure(const DrawConfig& config);

  // The object's points in g (what the Jacobians and the trackers' inputs use).
  const GripperPoints& points(Tracked o) const { return o == Tracked::kGripperDots ? gripper_points_ : band_point_; }
  Vec3 point(Tracked o, int i) const;
  const std::array<Vec3, kGripperFeatures>& gripperDots() const { return gripper_dots_g_; }
  // Where point i of the object appears in camera k (the band: its blob, not the pen's axis).
  Vec2 image(const StereoRig& rig, Tracked o, int i, int k, const Pose& t_b_g) const;
  Vec2 bandImage(const StereoRig& rig, int k, const Pose& t_b_g) const;

  // The pen's tip (undeformed) for the gripper at t_b_g.
  Vec3 tip(const Pose& t_b_g) const { return t_b_g * tip_g_; }
  // The pen's axis (base, unit), from the tip to the cap.
  Vec3 penAxis(const Pose& t_b_g) const { return t_b_g.linear() * pen_in_gripper_.linear().col(2); }
  // Where the tip mark is when the tip is height_above_m above the dot (base z; the orientation
  // held).
  Vec3 markTarget(const Pose& t_b_g, const Vec3& dot_b, double height_above_m) const;
  // The band's image with the gripper translated so that its mark is at target_mark_b.
  void bandReference(const StereoRig& rig, const Pose& t_b_g, const Vec3& target_mark_b, StereoFeatures* y_r) const;
  // The tip mark's position (base) that the band model puts at the measured images y (a
  // stereo triangulation through the model, Gauss-Newton from *mark_b); false (and *mark_b
  // unchanged) if it diverges.
  bool markFromImages(const StereoRig& rig, const Pose& t_b_g, const StereoFeatures& y, Vec3* mark_b) const;
  const Vec3& tipMark() const { return tip_mark_g_; }

 private:
  std::array<Vec3, kGripperFeatures> gripper_dots_g_{};
  GripperPoints gripper_points_;
  GripperPoints band_point_;
  Vec3 tip_mark_g_ = Vec3::Zero();
  Vec3 tip_g_ = Vec3::Zero();
  Pose pen_in_gripper_ = Pose::Identity();
};

}  // namespace vgfc::mission::draw
