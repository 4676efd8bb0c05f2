// calib.json (docs/calibration.md), the result of vgfc-calibrate and the firmware's --calib input:
//   { "mode": "camera" | "stereo" | "eye_to_hand" | "eye_in_hand",
//     "K1": 3x3, "dist1": [k1, k2] or [k1, k2, p1, p2, k3] (OpenCV's order),
//     "K2", "dist2" (two cameras), "T_c1_c2": 4x4 (camera 2 -> camera 1; two cameras),
//     "T_c1_b", "T_t_g" (eye-to-hand) | "T_c1_g", "T_b_t" (eye-in-hand),
//     "distortion_model": "none" | "k1k2" | "k1k2k3" | "plumb_bob", "image_size": [w, h],
//     "rms_px": r, "holdout_rms_px": h (robot modes), "poses_used": [numbers of the views used],
//     "view_rms_px": {"cam1": [...], "cam2": [...]} (-1 where the camera missed the target),
//     "target_scale": s (robot modes with the target's scale estimated),
//     "robot_error": { "model", "folds", "candidates": [{"model", "prior_deg", "holdout_rms_px",
//                      "chosen"}], "pose_error_sigma": {"rotation_rad": [3], "translation_m": [3]},
//                      first_order: "mean_pose": 4x4, "position_scale_m", "rotation_scale_rad",
//                      "gains": 6x6 },
//     "sigma": { "K1": {"alpha", "beta", "gamma", "u0", "v0", "k1", "k2", "p1", "p2", "k3"},
//                "K2": {...}, "<each transform>": {"rotation_rad": [3], "translation_m": [3]},
//                "target_scale": s } }
// Matrices row-major nested arrays. A file without "mode" is eye-to-hand with two cameras (the
// first format); everything but the mode's transforms, K1 (K2), rms_px and poses_used is
// optional on reading. sigma's rotations are of w in R = R_est Exp(w), radians.
// Init-time code (allocates).
#pragma once

#include <string>
#include <vector>

#include "calib/rig.hpp"
#include "calib/system.hpp"
#include "camera/stereo.hpp"

namespace vgfc::io {

struct CalibrationFile {
  calib::RigMode mode = calib::RigMode::kEyeToHand;
  int cameras = 2;
  StereoRig rig;  // K1, K2 (+ distortion), T_c1_b (eye-to-hand), T_c1_c2, image size
  calib::DistortionModel distortion_model = calib::DistortionModel::kK1K2;
  Pose T_t_g = Pose::Identity();   // eye-to-hand
  Pose T_c1_g = Pose::Identity();  // eye-in-hand
  Pose T_b_t = Pose::Identity();   // eye-in-hand
  double target_scale = 1.0;
  bool target_scale_fitted = false;
  double rms_px = 0.0;
  double holdout_rms_px = -1.0;  // -1: none
  std::vector<int> poses_used;
  std::array<std::vector<double>, 2> view_rms_px;
  calib::SystemSigma sigma;
  calib::RobotErrorModel robot_error = calib::RobotErrorModel::kExact;
  int folds = 0;
  std::vector<calib::CandidateScore> candidates;
  Mat6 pose_error_covariance = Mat6::Zero();
  calib::RobotPoseModel robot;  // first_order: the correction of the reported poses

  // The eye-to-hand stereo rig the draw mission needs (mode eye_to_hand, two cameras).
  bool isFixedStereoRig() const { return mode == calib::RigMode::kEyeToHand && cameras == 2; }
};

// The file of a calibration run.
CalibrationFile calibrationFile(const calib::SystemObservations& obs, const calib::SystemCalibration& cal,
                                const calib::CameraModel& model, const std::vector<int>& view_numbers);

std::string encodeCalibration(const CalibrationFile& c);
// Parses and checks (calibrationProblem): a file that parses is one the controller can use.
CalibrationFile parseCalibration(const std::string& text, const std::string& name);

// Why the calibration cannot guide the robot, naming the key ("T_c1_c2: the cameras are
// 0 m apart ..."), or "" when it can: focal lengths of 1 px to 1e6 px, skew below the focal
// length, the principal point in the image; a lens distortion that stays invertible over the
// whole image (the undistortion's fixed-point iteration contracts there, so it cannot divide by
// zero or overflow); a baseline of 1 mm to 100 m; translations within 100 m. A calibration
// that passes keeps every later computation finite: vgfc-calibrate refuses to write one that
// does not, and the firmware refuses to load it.
std::string calibrationProblem(const CalibrationFile& c);

// Atomic: a reader never sees half a file.
void writeCalibration(const std::string& path, const CalibrationFile& c);
CalibrationFile readCalibration(const std::string& path);

}  // namespace vgfc::io
