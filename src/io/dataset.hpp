// The calibration dataset of docs/calibration.md, read and written:
//   DIR/target.json   {"inner_corners": [cols, rows], "square_m": s, "mount": "gripper"|"world"}
//                     (mount: robot datasets only; default gripper)
//   DIR/poses.csv     optional: index,r11,...,r33,tx,ty,tz: T_b_g per pose (rotation row-major,
//                     metres)
//   DIR/cam1/N.ext, DIR/cam2/N.ext   optional cam2; N a decimal number (any zero padding), ext
//                     pgm, png, jpg or jpeg (any case); the DatasetWriter writes NNN.pgm
// The files present choose the mode: poses.csv -> the robot modes (eye-to-hand for mount
// gripper, eye-in-hand for world; one or two cameras); else cam1 and cam2 -> stereo, views
// paired by N; cam1 alone -> camera.
// Bad input is an IoError naming the file and line (poses.csv) or key (target.json).
// The firmware's calibrate mission writes it through DatasetWriter; vgfc-calibrate reads it.
// Init-time and host code (allocates, blocks): never from the control loop.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "calib/rig.hpp"
#include "calib/target.hpp"
#include "io/pgm.hpp"
#include "math/types.hpp"

namespace vgfc::io {

struct DatasetPose {
  int index = 0;
  Pose T_b_g = Pose::Identity();
};

// One view: its number N and the image of each camera ("cam1/007.png"; empty: that camera has
// no image numbered N).
struct DatasetView {
  int index = 0;
  std::array<std::string, 2> image;
  Pose T_b_g = Pose::Identity();  // robot modes
};

struct Dataset {
  std::string dir;
  calib::ChessboardTarget target;
  calib::RigMode mode = calib::RigMode::kEyeToHand;
  int cameras = 2;
  std::vector<DatasetPose> poses;  // robot modes: poses.csv in file order
  std::vector<DatasetView> views;  // robot modes: poses.csv's order; else increasing N
};

extern const char* const kPosesHeader;  // "index,r11,r12,r13,r21,r22,r23,r31,r32,r33,tx,ty,tz"
constexpr int kMaxPoseIndex = 99999;
constexpr std::size_t kMaxPosesBytes = std::size_t{16} << 20;  // poses.csv: 100000 rows of 160 bytes
constexpr int kMinImageSide = 16;  // a calibration image smaller than this on a side is refused

calib::ChessboardTarget parseTargetJson(const std::string& text, const std::string& name);
std::vector<DatasetPose> parsePosesCsv(const std::string& text, const std::string& name);
std::string encodeTargetJson(const calib::ChessboardTarget& target);
std::string encodePosesCsv(const std::vector<DatasetPose>& poses);

// "cam1/007.pgm" (camera 0 or 1; at least three digits): the writer's names.
std::string datasetImageName(int camera, int index);

// Reads target.json and poses.csv and finds the images (does not read them). A robot pose
// without an image in a camera folder, two images with one number, or an image whose name is
// not a number is an IoError naming the file.
Dataset readDataset(const std::string& dir);
// The PGM image of view `index` from camera 0 or 1 (IoError for another format; at least
// kMinImageSide on a side).
PgmImage readDatasetImage(const Dataset& d, int camera, int index);
// IoError naming `path` when the image is smaller than kMinImageSide on a side.
void checkCalibrationImageSize(const PgmImage& img, const std::string& path);

// Writes a dataset into DIR.partial and renames it to DIR on commit(), so DIR is complete or
// absent. DIR must not exist yet.
class DatasetWriter {
 public:
  DatasetWriter(const std::string& dir, const calib::ChessboardTarget& target);
  ~DatasetWriter();  // removes DIR.partial if commit() was not called
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  void add(int index, const Pose& T_b_g, const GrayView& cam1, const GrayView& cam2);
  void commit();

 private:
  std::string dir_, partial_;
  calib::ChessboardTarget target_;
  std::vector<DatasetPose> poses_;
  bool committed_ = false;
};

}  // namespace vgfc::io
