// vgfc-calibrate DATASET -o calib.json [options] (docs/calibration.md): reads the dataset
// (io/dataset.hpp; its files choose the mode), finds the chessboard in every image
// (calib/chessboard.hpp), calibrates (calib/system.hpp), checks the result
// (calib/diagnostics.hpp) and writes calib.json atomically (io/calib_file.hpp), and on request a
// report (report.hpp) and OpenCV / ROS files (export.hpp). Progress and warnings go to `log`
// (stderr), --help to `out`. Exit 0 on success; 2 for a bad command line or bad input (a
// missing or corrupt file: the message names it and, for poses.csv, the line, for target.json
// the key), a target found in too few images, too few views for the mode, degenerate motion,
// or an implausible result; nothing is written then. Host code (OpenCV).
#pragma once

#include <array>
#include <ostream>
#include <string>
#include <vector>

#include "calib/chessboard.hpp"
#include "calib/rig.hpp"
#include "io/dataset.hpp"

namespace vgfc::calib {

// The detected corners of every view of a dataset. Views where no camera found the target are
// left out. Throws io::IoError naming the image that cannot be read or has another size.
struct Detections {
  SystemObservations obs;
  std::vector<int> numbers;                        // obs view -> dataset view number
  std::vector<std::array<std::string, 2>> images;  // obs view -> image paths
  std::array<int, 2> found{0, 0}, images_per_camera{0, 0};
  bool ambiguous = false;
};
Detections detectDataset(const io::Dataset& d, const ChessboardOptions& chess, std::ostream& log);

int runCalibrateCommand(int argc, const char* const* argv, std::ostream& out, std::ostream& log);

}  // namespace vgfc::calib
