// What the calibration estimates and from what, in every mode (docs/calibration.md):
//   camera     one camera, no robot: K1 (and distortion) and the target pose of each view;
//   stereo     two cameras, no robot: K1, K2, T_c1_c2 and the target pose of each view;
//   eye-to-hand the thesis' rig (2.8): cameras fixed, target on the gripper,
//                 x_c1 = T_c1_b T_b_g,i T_t_g^{-1} M;
//   eye-in-hand  target fixed in the cell, camera(s) on the gripper,
//                 x_c1 = T_c1_g T_b_g,i^{-1} T_b_t M;
// and with two cameras x_c2 = T_c1_c2^{-1} x_c1 (2.8).
// The robot's reported poses may be corrected by a first-order model of their error
// (RobotPoseModel): T_b_g,i -> T_b_g,i E(G z_i), z_i the pose's normalised deviation from the
// mean calibration pose (kinematic errors of an arm vary smoothly over its workspace).
// Host / init-time code (allocates).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/named_enum.hpp"
#include "calib/target.hpp"
#include "camera/pinhole.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

#define VGFC_RIG_MODES(X) X(kCamera, "camera") X(kStereo, "stereo") X(kEyeToHand, "eye_to_hand") X(kEyeInHand, "eye_in_hand")
VGFC_NAMED_ENUM(RigMode, std::uint8_t, VGFC_RIG_MODES)
inline bool hasRobot(RigMode m) { return m == RigMode::kEyeToHand || m == RigMode::kEyeInHand; }

// The first-order model of the robot's pose error: the true flange pose of a reported T_b_g is
// T_b_g E(d), d = G z (rotation 3, translation 3, in the flange frame; E(d) = (Exp(d_w), d_t)),
// z = ((p - p_mean) / s_p, Log(R_mean^T R) / s_r): the deviation of the pose from the mean
// calibration pose in units of the calibration poses' RMS deviation. Zero gains: poses exact.
struct RobotPoseModel {
  bool first_order = false;
  Pose mean = Pose::Identity();
  double position_scale_m = 1.0, rotation_scale_rad = 1.0;
  Mat6 gains = Mat6::Zero();

  Vec6 features(const Pose& T_b_g) const;
  Pose corrected(const Pose& T_b_g) const;
};
// The mean pose and scales of a set of poses (gains zero).
RobotPoseModel robotPoseFrame(const std::vector<Pose>& T_b_g);
// E(d): (Exp(d_w), d_t).
Pose poseIncrement(const Vec6& d);

struct SystemObservations {
  RigMode mode = RigMode::kEyeToHand;
  int cameras = 2;
  std::vector<Vec3> model;                          // M_j, target frame
  std::vector<Pose> T_b_g;                          // robot pose of view i (robot modes)
  std::array<std::vector<ViewCorners>, 2> corners;  // [camera][view]
  int width = 0, height = 0;  // image size, if known (conditions step 1's closed form)

  int views() const { return static_cast<int>(corners[0].size()); }
  bool seen(int k, int i) const { return !corners[k][i].empty(); }
};

struct SystemParameters {
  std::array<Camera, 2> cam;
  Pose T_c1_c2 = Pose::Identity();  // camera 2 -> camera 1 (stereo, two-camera robot modes)
  Pose T_c1_b = Pose::Identity();   // eye-to-hand: base -> camera 1
  Pose T_t_g = Pose::Identity();    // eye-to-hand: gripper -> target
  Pose T_c1_g = Pose::Identity();   // eye-in-hand: gripper -> camera 1
  Pose T_b_t = Pose::Identity();    // eye-in-hand: target -> base
  std::vector<Pose> T_c1_t;         // camera modes: each view's target -> camera 1
  double target_scale = 1.0;        // the true square size over target.json's (robot modes)
  RobotPoseModel robot;

  // The target's pose in camera 1 at view i of `obs`.
  Pose targetInCamera1(const SystemObservations& obs, int i) const;
  Pose cameraFromCamera1(int k) const { return k == 0 ? Pose::Identity() : Pose(T_c1_c2.inverse()); }
};

// The pixel of model point M in camera k (0, 1) at view i, by (2.8).
Vec2 predictCorner(const SystemParameters& p, const SystemObservations& obs, int i, int k, const Vec3& M);
// The same for a robot pose that is not in `obs` (robot modes).
Vec2 predictCorner(const SystemParameters& p, RigMode mode, const Pose& T_b_g, int k, const Vec3& M);

}  // namespace vgfc::calib
