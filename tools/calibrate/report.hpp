// vgfc-calibrate --report DIR: what a user checks a calibration by.
//   report.md            the mode and models, rms, the held-out figure and every robot error
//                        model's, the distortion and skew tests, and per view the RMS of each camera
//   residuals_cam1.png   each corner's residual (measured -> predicted) as an arrow from the
//   (cam2)               measured corner, magnified (the factor is printed on the plot)
//   overlays/cam1_N.png  each view's image with the detected corners (green circles), the
//                        corners the calibration predicts (red crosses; robot modes: through the
//                        robot's pose, (2.8)) and their difference magnified 10 times (yellow);
//                        images wider than 1280 px are scaled down
// IoError on failure. Host code (OpenCV).
#pragma once

#include <string>
#include <vector>

#include "calib/diagnostics.hpp"
#include "calib/system.hpp"
#include "io/dataset.hpp"

namespace vgfc::calib {

struct ReportInput {
  const io::Dataset* dataset = nullptr;
  const SystemObservations* obs = nullptr;
  const SystemCalibration* cal = nullptr;
  CameraModel model;
  std::vector<int> view_numbers;                    // obs view i is dataset view number view_numbers[i]
  std::vector<std::array<std::string, 2>> images;   // obs view i's image paths (relative to the dataset)
  std::vector<ModelTest> distortion;  // the score tests of diagnostics.hpp
  ModelTest skew;
  std::vector<std::string> notes;                   // warnings given on stderr
};

void writeReport(const std::string& dir, const ReportInput& in);

}  // namespace vgfc::calib
