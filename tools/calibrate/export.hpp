// vgfc-calibrate --export-opencv DIR: the calibration in the formats other tools read.
//   cam1.yaml, cam2.yaml    cv::FileStorage YAML: camera_matrix (3x3), distortion_coefficients
//                           (1x5, OpenCV's k1 k2 p1 p2 k3), image_width, image_height,
//                           distortion_model (vgfc's name of the fitted model)
//   stereo.yaml             two cameras: image_width, image_height, camera_matrix_1/2,
//                           distortion_coefficients_1/2, R and T (camera 1 -> camera 2:
//                           x_c2 = R x_c1 + T, i.e. T_c1_c2^{-1}, stereoCalibrate's), E = [T]x R,
//                           F = K2^{-T} E K1^{-1}, and stereoRectify's R1, R2, P1, P2, Q
//   hand_eye.yaml           robot modes, calibrateHandEye's conventions: eye-in-hand
//                           R_cam2gripper, t_cam2gripper (T_g_c1) and R_target2base,
//                           t_target2base (T_b_t); eye-to-hand R_cam2base, t_cam2base (T_b_c1)
//                           and R_target2gripper, t_target2gripper (T_g_t)
//   cam1_camera_info.yaml,  ROS camera_info (camera_calibration_parsers' YAML): camera_name,
//   cam2_camera_info.yaml   image_width, image_height, camera_matrix, distortion_model plumb_bob,
//                           distortion_coefficients (5), rectification_matrix and
//                           projection_matrix (stereo: stereoRectify's R1/R2, P1/P2; one
//                           camera: I and [K | 0])
// Every file is written atomically; DIR is created if missing. IoError on failure. Host code.
#pragma once

#include <string>

#include "io/calib_file.hpp"

namespace vgfc::calib {

void exportCalibration(const std::string& dir, const io::CalibrationFile& c);

}  // namespace vgfc::calib
